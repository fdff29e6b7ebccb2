/* run_keys.c - the run keys, one row each (see run_keys.h), and the
 * estimates among them, with the ranges rcsim sensitivity varies. */
#include "run_keys.h"

#include <assert.h>
#include <math.h>
#include <string.h>

const char *const placement_names[4] = {"first_touch", "round_robin", "pinned", NULL};
const char *const sync_names[3] = {"exact", "quantum", NULL};
static const char *const off_on[3] = {"off", "on", NULL};
static const char *const hole_modes[3] = {"color", "keep", NULL};

#define AT(f) offsetof(run_config, f)
const run_key run_keys[] = {
    {"run", "scene", RK_PATH, RK_REQUIRED, 0, 0, 0, NULL, AT(scene_path), RK_NO_TEXT, 0,
     "",
     "the scene config (configs/scenes/)"},
    {"run", "method", RK_CHOICE, RK_REQUIRED, 0, 0, 0, method_names, AT(method), RK_TEXT, 1,
     "",
     "parallel_rc: the seed's, a render cache a tile; serial_rc: one cache, a front end and "
     "tracers (Walter et al. 1999); rtrt: every pixel traced (Parker et al. 1999); frameless: "
     "pixels traced and shown at once (the seed, Parker et al. 1999)"},
    {"run", "vcpus", RK_INT, RK_REQUIRED, 0, 1, SIM_MAX_VCPUS, NULL, AT(vcpus), RK_TEXT, 1,
     "renderers",
     "renderers; the display is one more CPU of the machine"},
    {"run", "width", RK_INT, RK_UNLESS_SIZE, 0, 1, 16384, NULL, AT(width), RK_TEXT, 1,
     "pixels",
     "the image width"},
    {"run", "height", RK_INT, RK_UNLESS_SIZE, 0, 1, 16384, NULL, AT(height), RK_TEXT, 1,
     "pixels",
     "the image height"},
    {"run", "tile_size", RK_INT, RK_OPTIONAL, 32, 1, 16384, NULL, AT(tile_size), RK_TEXT, 1,
     "pixels",
     "a tile's side"},
    {"run", "scheduling", RK_CHOICE, RK_OPTIONAL, S_STATIC, 0, 0, scheduling_names,
     AT(scheduling), RK_TEXT, 1,
     "",
     "static: the seed's seeded permutation of tiles dealt over the renderers; dynamic: one list "
     "behind a lock; locality: a list a node (rcsim's, in no paper)"},
    {"run", "placement", RK_CHOICE, RK_OPTIONAL, 0, 0, 0, placement_names, AT(placement),
     RK_TEXT, 1,
     "",
     "where pages go: first touch, round robin over nodes, or pinned to the owner's node "
     "(dplace, SGI)"},
    {"run", "migration", RK_CHOICE, RK_OPTIONAL, 0, 0, 0, off_on, AT(migration), RK_TEXT, 1,
     "",
     "whether the OS moves renderers between CPUs (the machine's migration_probability)"},
    {"run", "sync", RK_CHOICE, RK_OPTIONAL, 0, 0, 0, sync_names, AT(sync), RK_TEXT, 1,
     "",
     "exact: every interaction in virtual-time order; quantum: vCPUs within quantum cycles of "
     "each other"},
    {"run", "seed", RK_LONG, RK_OPTIONAL, 1, 0, 2147483647.0, NULL, AT(seed), RK_TEXT, 1,
     "",
     "the seed of every random choice a run makes"},
    {"run", "machine", RK_PATH, RK_REQUIRED, 0, 0, 0, NULL, AT(machine_path), RK_NO_TEXT, 0,
     "",
     "the machine config (configs/machines/)"},
    {"run", "duration", RK_DOUBLE_OPEN, RK_REQUIRED, 0, 0, 1e6, NULL, AT(duration), RK_TEXT, 1,
     "s",
     "virtual seconds of the camera path (native: wall seconds)"},
    {"run", "path_start", RK_DOUBLE, RK_OPTIONAL, 0, 0, 1e6, NULL, AT(path_start), RK_TEXT_IF_SET,
     1,
     "s",
     "where on the camera path the run begins"},
    {"run", "repetition", RK_INT, RK_OPTIONAL, 0, 0, 1000, NULL, AT(repetition), RK_TEXT_IF_SET,
     1,
     "",
     "a native measurement's number: the same run measured again"},
    /* the quantum means nothing in exact sync: the same run whatever it is */
    {"run", "quantum", RK_LONG, RK_OPTIONAL, 10000, 1, 1e12, NULL, AT(quantum),
     RK_TEXT_IF_QUANTUM, 1,
     "cycles",
     "the window of quantum sync"},
    {"run", "host_threads", RK_INT, RK_OPTIONAL, 0, 0, SIM_MAX_VCPUS, NULL, AT(host_threads),
     RK_NO_TEXT, 0,
     "threads",
     "host threads that run vCPUs; 0: one a core. Results do not depend on it"},
    {"run", "size", RK_INT, RK_OPTIONAL, 0, 1, 16384, NULL, AT(size), RK_NO_TEXT, 0,
     "pixels",
     "width and height at once (0: not given)"},
    {"run", "scale", RK_DOUBLE, RK_OPTIONAL, 1.0, 1e-3, 1.0, NULL, AT(scale), RK_NO_TEXT, 0,
     "",
     "the image and the duration scaled down together, for a quick look"},
    {"render_cache", "trace_fraction", RK_DOUBLE_OPEN, RK_OPTIONAL, 0.02, 0, 1.0000001, NULL,
     AT(rc.trace_fraction), RK_TEXT, 0,
     "of pixels",
     "rays a still visit may trace, a share of the tile's pixels"},
    {"render_cache", "depth_threshold", RK_DOUBLE_OPEN, RK_OPTIONAL, 0.1, 0, 100, NULL,
     AT(rc.depth_threshold), RK_TEXT, 0,
     "relative",
     "a relative depth step this large marks a discontinuity"},
    {"render_cache", "capacity_factor", RK_DOUBLE, RK_OPTIONAL, 1.25, 1, 16, NULL,
     AT(rc.capacity_factor), RK_TEXT, 0,
     "points a pixel",
     "points a tile may hold, per pixel"},
    {"render_cache", "age_hidden_factor", RK_INT, RK_OPTIONAL, 2, 1, 16, NULL,
     AT(rc.age_hidden_factor), RK_TEXT_IF_SET, 0,
     "x",
     "how much faster a point that is not visible ages"},
    {"render_cache", "trace_during_motion", RK_CHOICE, RK_OPTIONAL, 0, 0, 0, off_on,
     AT(rc.trace_during_motion), RK_TEXT, 0,
     "",
     "off: no tracing while the camera moves, as the seed"},
    {"render_cache", "hole_fill", RK_CHOICE, RK_OPTIONAL, 1, 0, 0, hole_modes, AT(rc.hole_keep),
     RK_TEXT, 0,
     "",
     "keep: an isolated hole keeps its old colour; color: it takes hole_color"},
    {"render_cache", "hole_color", RK_VEC3, RK_OPTIONAL, 0, 0, 1, NULL, AT(rc.hole_color),
     RK_TEXT, 0,
     "RGB",
     "the colour of a hole with hole_fill = color"},
    {"render_cache", "display_batch", RK_INT, RK_OPTIONAL, 1024, 1, 1 << 24, NULL,
     AT(rc.display_batch), RK_TEXT, 0,
     "pixels",
     "pixels buffered before a flush to the display"},
    {"display", "fps", RK_DOUBLE_OPEN, RK_OPTIONAL, 30, 0, 10000, NULL, AT(display_fps),
     RK_TEXT, 0,
     "Hz",
     "the display thread's rate"},
    {"display", "frame_interval", RK_DOUBLE_OPEN, RK_OPTIONAL, 0.25, 0, 1e6, NULL,
     AT(frame_interval), RK_TEXT, 0,
     "s",
     "virtual seconds between frames whose error is measured"},
    {"frameless", "camera_update", RK_DOUBLE_OPEN, RK_OPTIONAL, 0.1, 0, 1.0000001, NULL,
     AT(frameless_update), RK_TEXT, 0,
     "s",
     "frameless: how often a renderer reads the camera"},
    /* the seed's frameless: a master hands out pixel tasks; self: each
     * renderer walks its own share of the permutation (Parker et al.) */
    {"frameless", "tasks", RK_CHOICE, RK_OPTIONAL, FRAMELESS_MASTER, 0, 0, frameless_task_names,
     AT(frameless_tasks), RK_TEXT_IF_FRAMELESS, 0,
     "",
     "frameless: master (the seed's: vCPU 0 hands out pixel tasks) or self (each renderer walks "
     "its share of the permutation)"},
    {"frameless", "task_pixels", RK_INT, RK_OPTIONAL, 1, 1, 4096, NULL, AT(frameless_task_pixels),
     RK_TEXT_IF_FRAMELESS, 0,
     "pixels",
     "frameless: pixels in one task of the master"},
    {"serial_rc", "requests", RK_CHOICE, RK_OPTIONAL, SERIAL_FIXED, 0, 0, serial_policy_names,
     AT(serial_policy), RK_TEXT, 0,
     "",
     "serial_rc: fixed: trace_fraction of the image a frame, split over the tracers (Walter et "
     "al. 1999, 2002); adaptive: a request that doubles and halves (rcsim's earlier)"},
    {"serial_rc", "batch", RK_INT, RK_OPTIONAL, 256, 1, 1 << 20, NULL, AT(serial_batch), RK_TEXT,
     0,
     "pixels",
     "serial_rc: the first request of the adaptive policy"},
};
const size_t run_nkeys = sizeof run_keys / sizeof run_keys[0];

const run_key *run_key_named(const char *key)
{
    for (size_t i = 0; i < run_nkeys; i++)
        if (strcmp(run_keys[i].key, key) == 0)
            return &run_keys[i];
    return NULL;
}

/* The run keys whose values are estimates: the range rcsim sensitivity
 * varies, and its source. A key's type, limits and default are in
 * run_keys; its range is here alone. */
static const run_estimate estimates[] = {
    {"render_cache", "trace_fraction", 0.01, 0.10,
     "Walter et al. 2002: a frame traces 1% to 10% of its pixels; the seed gives no budget"},
    {"render_cache", "depth_threshold", 0.05, 0.2,
     "estimate: Walter et al. 1999 name a relative depth step, not its size; half to twice 10%"},
    {"render_cache", "capacity_factor", 1.1, 2.0,
     "estimate: Walter et al. 1999 keep somewhat more points than pixels, by no stated factor"},
    {"render_cache", "age_hidden_factor", 1, 4,
     "estimate: Walter et al. 2002 age points that are not visible faster, by no stated factor"},
    {"render_cache", "display_batch", 256, 4096,
     "estimate: the seed sends pixels to the display in batches of no stated size"},
    {"frameless", "camera_update", 0.05, 0.2,
     "estimate: Parker et al. 1999 update frameless's camera often, at no stated interval"},
};

static const run_estimate *estimate_of(const char *key)
{
    for (size_t i = 0; i < sizeof estimates / sizeof estimates[0]; i++)
        if (strcmp(estimates[i].key, key) == 0)
            return &estimates[i];
    return NULL;
}

int run_key_docs(key_doc *out, int max)
{
    static const int kinds[] = {[RK_INT] = KD_INT,       [RK_LONG] = KD_INT,
                                [RK_DOUBLE] = KD_REAL,   [RK_DOUBLE_OPEN] = KD_REAL_OPEN,
                                [RK_CHOICE] = KD_CHOICE, [RK_PATH] = KD_PATH,
                                [RK_VEC3] = KD_VEC3};
    int n = (int)run_nkeys;
    for (int i = 0; i < n && i < max; i++) {
        const run_key *k = &run_keys[i];
        const run_estimate *e = estimate_of(k->key);
        out[i] = (key_doc){.section = k->section, .key = k->key, .kind = kinds[k->type],
                           .required = k->required == RK_OPTIONAL   ? 0
                                       : k->required == RK_REQUIRED ? 1
                                                                    : 2,
                           .def = k->def, .lo = k->lo,
                           .hi = k->hi, .names = k->names, .unit = k->unit, .about = k->about,
                           .source = e ? e->why : NULL, .estimate = e != NULL,
                           .est_lo = e ? e->lo : 0, .est_hi = e ? e->hi : 0};
    }
    return n;
}

int run_estimates(run_estimate *out, int max)
{
    int n = (int)(sizeof estimates / sizeof estimates[0]);
    for (int i = 0; i < n; i++) {
        const run_key *k = run_key_named(estimates[i].key);
        /* a range of a number, inside the key's own limits, holding its
         * default */
        assert(k && (k->type == RK_DOUBLE || k->type == RK_DOUBLE_OPEN || k->type == RK_INT));
        assert(estimates[i].lo >= k->lo && estimates[i].hi <= k->hi);
        assert(k->def >= estimates[i].lo && k->def <= estimates[i].hi);
        if (i < max)
            out[i] = estimates[i];
    }
    return n;
}

double run_estimate_value(const run_config *rc, const char *key)
{
    const run_key *k = run_key_named(key);
    assert(k && (k->type == RK_DOUBLE || k->type == RK_DOUBLE_OPEN || k->type == RK_INT));
    const char *at = (const char *)rc + k->at;
    return k->type == RK_INT ? (double)*(const int *)at : *(const double *)at;
}
