/* run_config.c - a run's configuration: the experiment file, the values
 * a sweep picks and the user's --set, every key checked (with the file,
 * line and key of a bad one), and the run's identity: the full effective
 * configuration as text, whose hash a sweep skips when it is done. */
#include "run.h"

#include <assert.h>
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdlib.h>
#include <string.h>

#include "config.h"
#include "grow.h"
#include "hash.h"
#include "machine.h"
#include "readfile.h"

const char *const placement_names[4] = {"first_touch", "round_robin", "pinned", NULL};
const char *const sync_names[3] = {"exact", "quantum", NULL};
static const char *const off_on[3] = {"off", "on", NULL};
static const char *const hole_modes[3] = {"color", "keep", NULL};

/* The run keys: one row each, the one place a key's section, type,
 * default and range are written. The table drives the parsing
 * (load_keys), --set by bare key (apply_set), the identity text that is
 * hashed (run_config_text) and the runs table's columns (run_key_columns).
 * Rows are in the order the text prints them; the text leaves out what
 * results do not depend on (host_threads) and what it prints otherwise
 * (the scene and machine files, as read). */
enum { RK_INT, RK_LONG, RK_DOUBLE, RK_DOUBLE_OPEN, RK_CHOICE, RK_PATH, RK_VEC3 };
enum { RK_OPTIONAL, RK_REQUIRED, RK_UNLESS_SIZE };
/* RK_TEXT_IF_SET: in the text only away from its default, for a key added
 * after runs were recorded, so that those runs keep their identity. */
/* RK_TEXT_IF_FRAMELESS: in the text of frameless runs alone; the other
 * methods never read it. */
enum { RK_NO_TEXT, RK_TEXT, RK_TEXT_IF_QUANTUM, RK_TEXT_IF_SET, RK_COLUMN_ONLY,
       RK_TEXT_IF_FRAMELESS };

typedef struct {
    const char *section, *key;
    int type, required;
    double def, lo, hi; /* RK_DOUBLE_OPEN: the interval (lo, hi) */
    const char *const *names; /* RK_CHOICE */
    size_t at;                /* offsetof(run_config, ...) */
    int text;                 /* RK_TEXT ...: in the identity text */
    int column;               /* 1: a column of the runs table */
    const char *unit, *about; /* for rcsim keys: its unit, meaning and source */
} run_key;

#define AT(f) offsetof(run_config, f)
static const run_key run_keys[] = {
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
#define N_RUN_KEYS (sizeof run_keys / sizeof run_keys[0])

static const run_key *run_key_named(const char *key)
{
    for (size_t i = 0; i < N_RUN_KEYS; i++)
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
    int n = (int)N_RUN_KEYS;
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

static int apply_set(cfg_file *cf, const char *set, rc_err *err)
{
    const char *eq = strchr(set, '=');
    if (!eq)
        return rc_fail(err, "--set '%s': expected KEY=VALUE", set);
    char key[128];
    size_t klen = (size_t)(eq - set);
    if (klen == 0)
        return rc_fail(err, "--set '%s': expected KEY=VALUE (the key is empty)", set);
    if (klen >= sizeof key)
        return rc_fail(err, "--set '%.40s...': key too long (at most %zu characters)", set,
                       sizeof key - 1);
    memcpy(key, set, klen);
    key[klen] = '\0';
    /* a sweep splits its lists before a run's values get here */
    if (strchr(eq + 1, ','))
        return rc_fail(err, "--set %s: a run takes one value; rcsim sweep takes a list (a,b,...)",
                       set);
    char *dot = strchr(key, '.');
    if (dot) {
        *dot = '\0';
        return cfg_set_named(cf, key, dot + 1, eq + 1, 1, err);
    }
    const run_key *k = run_key_named(key);
    if (k)
        return cfg_set(cf, k->section, key, eq + 1, err);
    return rc_fail(err, "--set %s: unknown key (see the README for the run keys)", key);
}

/* A sweep lists values with commas; a run takes the first. */
static void first_values(cfg_file *cf)
{
    for (int i = 0; i < cf->count; i++) {
        char *comma = strchr(cf->entries[i].value, ',');
        if (comma) {
            *comma = '\0';
            for (char *e = comma - 1; e >= cf->entries[i].value && (*e == ' ' || *e == '\t'); e--)
                *e = '\0';
        }
    }
}

/* The machine's name and size, for the checks that combine it with the
 * run; the run itself loads the machine again (run_execute). */
static int load_machine(run_config *rc, rc_err *err)
{
    run_machine *m = machine_load(rc->machine_path, err);
    if (!m)
        return -1;
    snprintf(rc->machine_name, sizeof rc->machine_name, "%s", machine_name(m));
    rc->machine_cpus = machine_cpus(m);
    rc->machine_model_bytes = machine_model_bytes(m, 1);
    machine_free(m);
    return 0;
}

/* One key of the table into its field. */
static int load_key(cfg_file *cf, const run_key *k, run_config *rc, rc_err *err)
{
    char *at = (char *)rc + k->at;
    int req = k->required == RK_UNLESS_SIZE ? !cfg_peek(cf, "run", "size")
                                            : k->required == RK_REQUIRED;
    long l;
    switch (k->type) {
    case RK_INT:
    case RK_LONG:
        if (cfg_long(cf, k->section, k->key, req, (long)k->def, (long)k->lo, (long)k->hi, &l,
                     err))
            return -1;
        if (k->type == RK_INT)
            *(int *)at = (int)l;
        else
            *(long *)at = l;
        return 0;
    case RK_DOUBLE:
        return cfg_double(cf, k->section, k->key, req, k->def, k->lo, k->hi, (double *)at, err);
    case RK_DOUBLE_OPEN:
        return cfg_double_open(cf, k->section, k->key, req, k->def, k->lo, k->hi, (double *)at,
                               err);
    case RK_CHOICE:
        return cfg_choice(cf, k->section, k->key, req, (int)k->def, k->names, (int *)at, err);
    case RK_PATH:
        return cfg_path(cf, k->section, k->key, req, at, CFG_PATH_MAX, err);
    case RK_VEC3:
        return cfg_vec3(cf, k->section, k->key, req, v3(k->def, k->def, k->def), k->lo, k->hi,
                        (vec3 *)at, err);
    }
    assert(0 && "a run key of no known type");
    return -1;
}

static int load_keys(cfg_file *cf, run_config *rc, rc_err *err)
{
    for (size_t i = 0; i < N_RUN_KEYS; i++)
        if (load_key(cf, &run_keys[i], rc, err))
            return -1;
    /* size sets both sides; scale shrinks an experiment for a quick look */
    if (rc->size > 0)
        rc->width = rc->height = rc->size;
    rc->width = (int)fmax(1.0, floor((double)rc->width * rc->scale + 0.5));
    rc->height = (int)fmax(1.0, floor((double)rc->height * rc->scale + 0.5));
    /* Tiles keep their size (a tiny tile is a different experiment, and a
     * slow one); only a tile larger than the shrunk image is cut to it. */
    int side = rc->width > rc->height ? rc->width : rc->height;
    if (rc->scale < 1.0 && rc->tile_size > side)
        rc->tile_size = side;
    rc->rc.seed = (uint64_t)rc->seed;
    return 0;
}

/* The run's own arrays (methods.h), bounded before anything is made or
 * written: the tile count, the points one tile's int counts, and their
 * host bytes, each refused at the key that grows it. Regression test:
 * test_hostile3 arrays_too_large_are_refused_first. */
static int run_arrays_check(cfg_file *cf, const run_config *rc, rc_err *err)
{
    method_run mr;
    memset(&mr, 0, sizeof mr);
    mr.method = rc->method;
    mr.renderers = rc->vcpus;
    mr.sh.width = rc->width, mr.sh.height = rc->height, mr.sh.tile_size = rc->tile_size;
    mr.sh.p = rc->rc;
    mr.serial_policy = rc->serial_policy;
    mr.serial_batch = rc->serial_batch;
    const char *key;
    double most_points, bytes = method_host_bytes(&mr, &key, &most_points);
    double ntiles = ceil((double)rc->width / rc->tile_size) * ceil((double)rc->height / rc->tile_size);
    if (ntiles > METHOD_MAX_TILES)
        return cfg_bad_key(cf, "run", "tile_size", err,
                       "cuts %dx%d into %.0f tiles, more than the %d a run may have (each has "
                       "its own arrays in the simulated address space): a larger tile_size",
                       rc->width, rc->height, ntiles, METHOD_MAX_TILES);
    if (most_points > INT_MAX)
        return cfg_bad_key(cf, "render_cache", "capacity_factor", err,
                       "%s would hold %.0f points, more than a count can hold (%d): a smaller "
                       "capacity_factor%s",
                       rc->method == M_SERIAL_RC ? "serial_rc's one image-sized cache"
                                                 : "one tile",
                       most_points, INT_MAX,
                       rc->method == M_SERIAL_RC ? " or image" : " or tile_size");
    if (bytes > RUN_MAX_MODEL_BYTES) {
        const char *sec = strcmp(key, "display_batch") == 0 ? "render_cache"
                          : strcmp(key, "batch") == 0       ? "serial_rc"
                                                            : "run";
        if (strcmp(key, "width") == 0 && cfg_peek(cf, "run", "size"))
            key = "size";
        return cfg_bad_key(cf, sec, key, err,
                       "the run's arrays (%dx%d, %.0f tiles, %d renderers, capacity_factor %g) "
                       "need %.1f GB of host memory (at most %.0f GB); this key adds the most",
                       rc->width, rc->height, ntiles, rc->vcpus, rc->rc.capacity_factor,
                       bytes / 1e9, RUN_MAX_MODEL_BYTES / 1e9);
    }
    return 0;
}

/* Checks that need more than one key. */
static int cross_checks(cfg_file *cf, run_config *rc, rc_err *err)
{
    int side = rc->width > rc->height ? rc->width : rc->height;
    if (rc->tile_size > side)
        return cfg_bad_key(cf, "run", "tile_size", err,
                       "larger than the image (%dx%d)", rc->width, rc->height);
    if (rc->vcpus + 1 > rc->machine_cpus)
        return cfg_bad_key(cf, "run", "vcpus", err,
                       "the display needs one more CPU: at most %d renderers on %s (%d CPUs)",
                       rc->machine_cpus - 1, rc->machine_name, rc->machine_cpus);
    /* the model's caches, for every vCPU */
    double tag_bytes = (double)(rc->vcpus + 1) * rc->machine_model_bytes;
    if (tag_bytes > RUN_MAX_MODEL_BYTES)
        return cfg_bad_key(cf, "run", "vcpus", err,
                       "%d vCPUs with the caches of %s need %.1f GB of host memory for the "
                       "model (at most %.0f GB)",
                       rc->vcpus + 1, rc->machine_name, tag_bytes / 1e9, RUN_MAX_MODEL_BYTES / 1e9);
    /* every recorded frame is kept whole until the run ends; the display
     * records at most one a tick, at most one a frame_interval */
    double per = fmax(1.0 / rc->display_fps, rc->frame_interval);
    double frames = floor(fmin(rc->duration / per, 1e15)) + 2;
    double frame_bytes = frames * (double)rc->width * rc->height * 3 * sizeof(float);
    if (frame_bytes > RUN_MAX_MODEL_BYTES)
        return cfg_bad_key(cf, "display", "frame_interval", err,
                       "%.0f frames of %dx%d to keep need %.1f GB of host memory (at most %.0f "
                       "GB): record fewer (a longer frame_interval or a shorter duration)",
                       frames, rc->width, rc->height, frame_bytes / 1e9, RUN_MAX_MODEL_BYTES / 1e9);
    if (rc->method == M_SERIAL_RC && rc->vcpus < 2)
        return cfg_bad_key(cf, "run", "vcpus", err,
                       "serial_rc needs at least 2 (a front end and a tracer)");
    if (rc->method == M_FRAMELESS && rc->frameless_tasks == FRAMELESS_MASTER && rc->vcpus < 2)
        return cfg_bad_key(cf, "run", "vcpus", err,
                       "frameless needs at least 2 (a master and a tracer; [frameless] tasks = "
                       "self runs on 1)");
    return run_arrays_check(cf, rc, err);
}

/* A value the file itself lists (a sweep picks one): it keeps its line,
 * so errors point there and paths stay relative to the file. */
static int apply_file_value(cfg_file *cf, const char *set, rc_err *err)
{
    const char *eq = strchr(set, '='), *dot = strchr(set, '.');
    if (!eq || !dot || dot > eq)
        return rc_fail(err, "internal: bad sweep value '%s'", set);
    char sec[64], key[64];
    snprintf(sec, sizeof sec, "%.*s", (int)(dot - set), set);
    snprintf(key, sizeof key, "%.*s", (int)(eq - dot - 1), dot + 1);
    cfg_entry *e = (cfg_entry *)cfg_peek(cf, sec, key);
    if (!e || strlen(eq + 1) >= sizeof e->value)
        return rc_fail(err, "internal: sweep value '%s' not in the file", set);
    strcpy(e->value, eq + 1);
    return 0;
}

int run_config_load(const char *path, char *const *sets, int nsets, run_config *rc,
                    rc_err *err)
{
    return run_config_load_sweep(path, NULL, 0, sets, nsets, rc, err);
}

int run_config_load_sweep(const char *path, char *const *file_values, int nfile,
                          char *const *sets, int nsets, run_config *rc, rc_err *err)
{
    memset(rc, 0, sizeof *rc);
    if (strlen(path) >= sizeof rc->config_path)
        return rc_fail(err, "%.60s...: path too long (at most %d characters)", path,
                       CFG_PATH_MAX - 1);
    snprintf(rc->config_path, sizeof rc->config_path, "%s", path);
    const char *base = strrchr(path, '/');
    snprintf(rc->experiment, sizeof rc->experiment, "%s", base ? base + 1 : path);
    char *dot = strrchr(rc->experiment, '.');
    if (dot && strcmp(dot, ".ini") == 0)
        *dot = '\0';
    cfg_file cf;
    if (cfg_load(path, &cf, err))
        return -1;
    first_values(&cf);
    /* [sweep] is the sweep's (sweep.h), not a run's: consumed here unread */
    const char *zip;
    int bad = cfg_string(&cf, "sweep", "zip", 0, "", &zip, err);
    for (int i = 0; i < nfile && !bad; i++)
        bad = apply_file_value(&cf, file_values[i], err);
    for (int i = 0; i < nsets && !bad; i++)
        bad = apply_set(&cf, sets[i], err);
    if (!bad)
        bad = load_keys(&cf, rc, err) || cfg_check_unused(&cf, err) || load_machine(rc, err) ||
              cross_checks(&cf, rc, err) ||
              scene_input_file(rc->scene_path, rc->patch_path, sizeof rc->patch_path, err);
    cfg_free(&cf);
    return bad ? -1 : 0;
}

/* ---- identity ---- */

static void append(char **buf, size_t *len, size_t *cap, const char *fmt, ...)
    __attribute__((format(printf, 4, 5)));

static void append(char **buf, size_t *len, size_t *cap, const char *fmt, ...)
{
    for (;;) {
        va_list ap;
        va_start(ap, fmt);
        int n = vsnprintf(*buf + *len, *cap - *len, fmt, ap);
        va_end(ap);
        if (n < 0)
            return;
        if ((size_t)n < *cap - *len) {
            *len += (size_t)n;
            return;
        }
        *buf = rc_or_abort(rc_grow(*buf, 1, *len + (size_t)n + 1, cap, 4096));
    }
}

/* An input file as read; a large one by its size and content hash. */
static void append_file(char **buf, size_t *len, size_t *cap, const char *what, const char *path,
                        int as_hash)
{
    char *text;
    size_t n;
    rc_err err;
    if (read_file(path, RUN_MAX_INPUT_BYTES, what, &text, &n, &err)) {
        append(buf, len, cap, "\n# %s: %s (unreadable)\n", what, path);
        return;
    }
    if (as_hash)
        append(buf, len, cap, "\n# %s: %s, %zu bytes, content hash %016llx\n", what, path, n,
               (unsigned long long)hash_bytes(HASH_SEED, text, n));
    else
        append(buf, len, cap, "\n# %s: %s\n%s", what, path, text);
    free(text);
}

/* A key's value as the identity text prints it (exact: 17 digits) or as
 * the summary does (9, for people). */
static void key_value(const run_key *k, const run_config *rc, int exact, char *out, size_t n)
{
    const char *real = exact ? "%.17g" : "%.9g";
    const char *at = (const char *)rc + k->at;
    switch (k->type) {
    case RK_INT:
        snprintf(out, n, "%d", *(const int *)at);
        return;
    case RK_LONG:
        snprintf(out, n, "%ld", *(const long *)at);
        return;
    case RK_DOUBLE:
    case RK_DOUBLE_OPEN:
        snprintf(out, n, real, *(const double *)at);
        return;
    case RK_CHOICE:
        snprintf(out, n, "%s", k->names[*(const int *)at]);
        return;
    case RK_VEC3: {
        const vec3 *v = (const vec3 *)at;
        snprintf(out, n, exact ? "%.17g %.17g %.17g" : "%.9g %.9g %.9g", v->x, v->y, v->z);
        return;
    }
    case RK_PATH:
        snprintf(out, n, "%s", at);
        return;
    }
    assert(0 && "a run key of no known type");
}

/* Whether the run's identity includes key k (the summary prints the same). */
static int key_in_text(const run_key *k, const run_config *rc)
{
    if (k->text == RK_TEXT_IF_SET) {
        const char *at = (const char *)rc + k->at;
        assert(k->type == RK_DOUBLE || k->type == RK_INT);
        return k->type == RK_INT ? *(const int *)at != (int)k->def : *(const double *)at != k->def;
    }
    return k->text == RK_TEXT || (k->text == RK_TEXT_IF_QUANTUM && rc->sync == 1) ||
           (k->text == RK_TEXT_IF_FRAMELESS && rc->method == M_FRAMELESS);
}

void run_config_print(const run_config *rc, FILE *f)
{
    const char *section = NULL;
    for (size_t i = 0; i < N_RUN_KEYS; i++) {
        const run_key *k = &run_keys[i];
        if (!key_in_text(k, rc))
            continue;
        if (!section || strcmp(k->section, section) != 0) {
            fprintf(f, "%sconfig [%s]:", section ? "\n" : "", k->section);
            section = k->section;
        }
        char value[160];
        key_value(k, rc, 0, value, sizeof value);
        fprintf(f, " %s=%s", k->key, value);
    }
    if (section)
        fprintf(f, "\n");
}

char *run_config_text(const run_config *rc, int native)
{
    size_t len = 0, cap = 4096;
    char *b = malloc(cap);
    if (!b)
        abort();
    b[0] = '\0';
    append(&b, &len, &cap, "[run]\nexperiment = %s\nmode = %s\n", rc->experiment,
           native ? "native" : "simulated");
    const char *section = "run";
    for (size_t i = 0; i < N_RUN_KEYS; i++) {
        const run_key *k = &run_keys[i];
        if (!key_in_text(k, rc))
            continue;
        if (strcmp(k->section, section) != 0)
            append(&b, &len, &cap, "[%s]\n", section = k->section);
        char value[160];
        key_value(k, rc, 1, value, sizeof value);
        append(&b, &len, &cap, "%s = %s\n", k->key, value);
    }
    append_file(&b, &len, &cap, "scene", rc->scene_path, 0);
    /* A native run runs on the host: the machine file is no input of it,
     * so a new fit of the host's costs (rcsim validate) finds the native
     * runs measured before it. */
    if (!native)
        append_file(&b, &len, &cap, "machine", rc->machine_path, 0);
    if (rc->patch_path[0])
        append_file(&b, &len, &cap, "patch file", rc->patch_path, 1);
    return b;
}

uint64_t run_config_hash(const char *text) { return hash_bytes(HASH_SEED, text, strlen(text)); }

int run_key_columns(const run_config *rc, run_key_value *out)
{
    int n = 0;
    for (size_t i = 0; i < N_RUN_KEYS; i++) {
        const run_key *k = &run_keys[i];
        if (!k->column)
            continue;
        assert(n < RUN_KEY_COLUMNS_MAX);
        run_key_value *v = &out[n++];
        const char *at = (const char *)rc + k->at;
        v->name = k->key;
        v->text = NULL;
        v->is_real = 0;
        if (k->type == RK_INT)
            v->integer = *(const int *)at;
        else if (k->type == RK_LONG)
            v->integer = *(const long *)at;
        else if (k->type == RK_CHOICE)
            v->text = k->names[*(const int *)at];
        else {
            assert(k->type == RK_DOUBLE || k->type == RK_DOUBLE_OPEN);
            v->is_real = 1;
            v->real = *(const double *)at;
        }
    }
    return n;
}
