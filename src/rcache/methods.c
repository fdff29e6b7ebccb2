/* methods.c - the vCPU programs of the display and the tiled methods
 * (parallel_rc, rtrt), the dispatch to frameless.c and serial_rc.c, and
 * a run's set-up.
 *
 * vCPUs 0..R-1 are renderers, vCPU R is the display. Every method ends
 * when its vCPU's clock reaches the run's duration. */
#include "methods_internal.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "rng.h"
#include "tile_sched.h"
#include "grow.h"

const char *const method_names[M_COUNT + 1] = {"serial_rc", "parallel_rc", "rtrt", "frameless",
                                               NULL};
const char *const scheduling_names[4] = {"static", "dynamic", "locality", NULL};
const char *const serial_policy_names[3] = {"fixed", "adaptive", NULL};
const char *const frameless_task_names[3] = {"master", "self", NULL};

/* ---- the display ---- */

static void record_frame(method_run *mr, double t)
{
    size_t n = (size_t)mr->sh.width * mr->sh.height * 3;
    RC_GROW_OR_ABORT(mr->frames, mr->nframes, mr->cap_frames, 16);
    recorded_frame *f = &mr->frames[mr->nframes++];
    f->time = t;
    f->rgb = malloc(n * sizeof(float));
    if (!f->rgb)
        abort();
    memcpy(f->rgb, mr->frame, n * sizeof(float));
}

/* Applies every pixel batch the renderers have sent: in the seed the
 * renderers write the global array and the display only reads it, so the
 * display's cost does not grow with the renderers. */
static void apply_pixels(method_run *mr)
{
    sim_msg *m = sim_take_all(mr->sh.display_inbox);
    while (m) {
        sim_msg *next = m->next;
        const rc_pixel *px = (const rc_pixel *)m->data;
        size_t n = m->bytes / sizeof *px;
        /* the same runs of the array the renderer was charged for writing */
        for (size_t i = 0; i < n;) {
            size_t j = i + 1;
            while (j < n && px[j].index == px[j - 1].index + 1)
                j++;
            sim_access_written_by(&mr->frame[(size_t)px[i].index * 3], (j - i) * 3 * sizeof(float),
                                  m);
            i = j;
        }
        for (size_t i = 0; i < n; i++) {
            float *dst = &mr->frame[(size_t)px[i].index * 3];
            dst[0] = px[i].rgb[0], dst[1] = px[i].rgb[1], dst[2] = px[i].rgb[2];
        }
        /* Not charged here: the renderer paid for writing these pixels
         * into the global array when it flushed them. */
        sim_msg_free(m);
        m = next;
    }
}

/* The camera at t, and whether it differs from the one of the display's
 * previous frame (*prev; *have_prev is 0 before the first). */
static void publish_camera(method_run *mr, double t, camera *prev, int *have_prev)
{
    camera_state st;
    st.cam = camera_at(mr->path, t, mr->sh.width, mr->sh.height);
    st.time = t;
    st.moving = *have_prev && !camera_equal(&st.cam, prev);
    sim_board_write(mr->sh.camera_board, &st);
    *prev = st.cam;
    *have_prev = 1;
}

/* The first of next, next + step, next + 2 step ... (summed, as a clock
 * adds its ticks) that is past t. Past 64 steps at once (a step far under
 * a display tick) it is found in closed form instead, since the sum would
 * take t / step additions, and none at all adds anything once step is
 * under half an ulp of t (1e-17 added to 0.3). Regression test:
 * test_hostile3 tiny_frame_interval_ends. */
static double step_past(double next, double t, double step)
{
    for (int k = 0; k < 64 && next <= t; k++)
        next += step;
    if (next <= t) {
        next = step * floor(t / step);
        while (next <= t) {
            double after = next + step;
            next = after > next ? after : nextafter(t, INFINITY);
        }
    }
    return next;
}

/* Shows the global pixel array at its own fixed rate and follows the
 * scripted camera path, as the seed's display thread followed the keyboard. */
static void display_main(method_run *mr)
{
    double period = 1.0 / mr->display_fps, next_tick = 0, next_record = 0;
    uint64_t npix = (uint64_t)mr->sh.width * mr->sh.height;
    camera prev;
    int have_prev = 0;
    for (;;) {
        /* Never past the duration: the span a run covers, which its rates
         * divide by, ends with the renderers' last work, not with a frame
         * the display would have shown after it. */
        int past = !(next_tick < mr->duration);
        sim_sleep_until(past ? mr->duration : next_tick);
        double t = sim_now();
        if (past || t >= mr->duration)
            break;
        publish_camera(mr, t, &prev, &have_prev);
        apply_pixels(mr);
        sim_compute(OP_DISPLAY_PIXEL, npix);
        sim_access(mr->frame, npix * 3 * sizeof(float), 0);
        mr->frames_shown++;
        mr->last_shown = t;
        if (t >= next_record) {
            record_frame(mr, t);
            next_record = step_past(next_record, t, mr->frame_interval);
        }
        next_tick = step_past(next_tick, t, period);
    }
}

/* ---- parallel render cache and rtrt: tiles as tasks ---- */

/* Brute force: every pixel of the tile traced at its centre, every visit. */
static void rtrt_tile(method_run *mr, rc_tile *t, display_buffer *db)
{
    camera c;
    rc_current_camera(&mr->sh, &c);
    int n = t->w * t->h;
    vec3 *rgb = malloc((size_t)n * sizeof *rgb);
    if (!rgb)
        abort();
    rc_region_begin(C_TRACE_RAYS);
    trace_counts tc = {0};
    for (int p = 0; p < n; p++) {
        trace_sample smp;
        trace_pixel(mr->sh.s, &c, t->x0 + p % t->w + 0.5, t->y0 + p / t->w + 0.5, &smp, &tc);
        rgb[p] = smp.color;
    }
    rc_charge_trace(&tc);
    t->visits++;
    sim_region_end(C_TRACE_RAYS, (uint64_t)n);
    rc_region_begin(C_DISPLAY_TILE);
    for (int p = 0; p < n; p++)
        display_buffer_push(db, (uint32_t)((t->y0 + p / t->w) * mr->sh.width + t->x0 + p % t->w),
                            rgb[p]);
    sim_compute(OP_PIXEL_SEND, (uint64_t)n);
    sim_region_end(C_DISPLAY_TILE, (uint64_t)n);
    free(rgb);
}

static void work_tile(method_run *mr, int tile, display_buffer *db, int r)
{
    rc_tile *t = &mr->sh.tiles[tile];
    rc_tile_visit_begins(t, sim_now());
    if (mr->method == M_RTRT) {
        rtrt_tile(mr, t, db); /* keeps nothing in the tile */
        return;
    }
    rc_tile_visit_by(t, r);
    rc_visit_tile(&mr->sh, t, db);
    rc_tile_visit_ends(t, r);
}

static void tiled_renderer(method_run *mr, int r)
{
    display_buffer db;
    display_buffer_init(&db, mr->sh.display_inbox, mr->sh.p.display_batch);
    db.frame = mr->frame;
    uint64_t k = 0, peeks = 0, visits = 0;
    double visiting = 0; /* seconds in this renderer's visits so far */
    while (sim_running()) {
        if (mr->scheduling == S_STATIC) {
            if (tsched_static_count(&mr->sched, r) == 0) {
                sim_sleep_until(mr->duration); /* more renderers than tiles */
                break;
            }
            work_tile(mr, tsched_static_tile(&mr->sched, r, k++), &db, r);
        } else {
            /* locality: the list of the node this renderer runs on now
             * (it may have migrated); dynamic ignores the node */
            double bound = tsched_starvation_bound(&mr->sched, visits ? visiting / visits : 0);
            int tile = tsched_take(&mr->sched, sim_node(), sim_now(), bound, &peeks);
            if (tile < 0) {
                sim_sleep_until(sim_now() + IDLE_WAIT);
                continue;
            }
            double t0 = sim_now();
            work_tile(mr, tile, &db, r);
            visiting += sim_now() - t0, visits++;
            tsched_return(&mr->sched, tile, sim_now());
        }
    }
    display_buffer_flush(&db);
    display_buffer_free(&db);
}

void method_vcpu(int vcpu, void *arg)
{
    method_run *mr = arg;
    if (vcpu == mr->renderers)
        display_main(mr);
    else if (mr->method == M_FRAMELESS && mr->frameless_tasks == FRAMELESS_SELF)
        frameless_renderer(mr, vcpu);
    else if (mr->method == M_FRAMELESS)
        vcpu == 0 ? frameless_master(mr) : frameless_tracer(mr, vcpu);
    else if (mr->method == M_SERIAL_RC)
        vcpu == 0 ? serial_front_end(mr) : serial_tracer(mr, vcpu);
    else
        tiled_renderer(mr, vcpu);
}

/* A tile's own bytes beside its pixels': the struct, its mailbox, the
 * scheduler's entries and the allocator's and address map's share of
 * its four arrays (an estimate within a factor of two). */
#define TILE_FIXED_BYTES (sizeof(rc_tile) + 512)

double method_host_bytes(const method_run *mr, const char **key, double *most_points)
{
    const rc_shared *sh = &mr->sh;
    double npix = (double)sh->width * sh->height, ts = sh->tile_size;
    double ntiles = ceil(sh->width / ts) * ceil(sh->height / ts);
    double tile_px = fmin(ts, sh->width) * fmin(ts, sh->height);
    /* rc_tile_init: capacity, depth, pixel-to-point and priority */
    double per_pixel = sh->p.capacity_factor * sizeof(rc_point) + sizeof(float) +
                       sizeof(int32_t) + 1;
    double terms[5] = {
        ntiles * TILE_FIXED_BYTES,                                        /* tile_size */
        npix * per_pixel,                                                 /* capacity_factor */
        (double)(mr->renderers + 1) * sh->p.display_batch * sizeof(rc_pixel), /* display_batch */
        0,                                                                /* batch */
        npix * 6 * 3 * sizeof(float) /* width: the display array, the last frame, the
                                      * reference and shown images, slack */
    };
    /* the points grow with capacity_factor, but with the image first */
    static const char *const keys[5] = {"tile_size", "width", "display_batch", "batch", "width"};
    *most_points = ceil(sh->p.capacity_factor * tile_px) + 1;
    if (mr->method == M_PARALLEL_RC) /* each renderer's work space */
        terms[0] += mr->renderers *
                    rc_scratch_bytes(fmin(ts, sh->width), fmin(ts, sh->height), *most_points);
    if (mr->method == M_SERIAL_RC) {
        terms[1] += npix * per_pixel; /* the front end: one tile the size of the image */
        *most_points = ceil(sh->p.capacity_factor * npix) + 1;
        terms[1] += rc_scratch_bytes(sh->width, sh->height, *most_points);
        /* serial_max_request's largest, for every tracer and the front end */
        double request = fmax(npix / 4, mr->serial_batch);
        terms[3] = (double)mr->renderers * request * (sizeof(rc_point) + 3 * sizeof(float));
    }
    if (mr->method == M_FRAMELESS)
        terms[4] += npix * (sizeof(uint32_t) * 3 + sizeof(int32_t));
    double sum = 0;
    int largest = 0;
    for (int i = 0; i < 5; i++) {
        sum += terms[i];
        if (terms[i] > terms[largest])
            largest = i;
    }
    *key = keys[largest];
    return sum;
}

int method_init(method_run *mr)
{
    size_t npix = (size_t)mr->sh.width * mr->sh.height;
    /* Renderers write the array, the display reads it. It is not a tile's
     * data, so pinned placement (dplace of the tiles) leaves it to round
     * robin, as memory without an owner. */
    mr->frame = sim_alloc(npix * 3 * sizeof(float), -1);
    sim_share(mr->frame, mr->renderers);
    if (!mr->frame || tsched_init(&mr->sched, mr->sh.ntiles, mr->renderers, mr->sh.p.seed))
        return -1;
    /* Only the display moves the camera, so a renderer's look at it waits
     * for the display alone (set-up code writes the first one). */
    int display = mr->renderers;
    if (sim_board_writers(mr->sh.camera_board, &display, 1))
        return -1;
    if (mr->scheduling == S_LOCALITY &&
        tsched_locality_init(&mr->sched, mr->nodes, mr->renderer_node, mr->node_hops))
        return -1;
    /* Static tiles have a known owner: dplace can put them on its node.
     * So have the locality scheduler's: each lives with its node's list. */
    if (mr->scheduling == S_STATIC || mr->scheduling == S_LOCALITY)
        for (int r = 0; r < mr->renderers; r++)
            for (int k = 0; k < tsched_static_count(&mr->sched, r); k++)
                rc_tile_place(&mr->sh.tiles[tsched_static_tile(&mr->sched, r, (uint64_t)k)], r);
    /* Each renderer's work space (rc_scratch_reserve), its own memory:
     * parallel_rc's on tiles up to the first's size (the largest). */
    const int vcpus = mr->renderers + 1;
    for (int r = 0; mr->method == M_PARALLEL_RC && r < mr->renderers; r++)
        if (rc_scratch_reserve(&mr->sh, vcpus, r, &mr->sh.tiles[0]))
            return -1;
    if (mr->method == M_FRAMELESS) {
        mr->pixel_order = malloc(npix * sizeof *mr->pixel_order);
        if (!mr->pixel_order)
            return -1;
        rng r = {mr->sh.p.seed * 0x9E3779B97F4A7C15ULL + 7};
        for (size_t i = 0; i < npix; i++)
            mr->pixel_order[i] = (uint32_t)i;
        rng_shuffle(&r, mr->pixel_order, npix, sizeof *mr->pixel_order);
        if (frameless_predecessors(mr))
            return -1;
    }
    if (mr->method == M_FRAMELESS && mr->frameless_tasks == FRAMELESS_MASTER) {
        assert(mr->renderers >= 2 && mr->task_pixels >= 1);
        int *all = rc_or_abort(malloc((size_t)mr->renderers * sizeof *all));
        for (int v = 0; v < mr->renderers; v++)
            all[v] = v;
        mr->requests = calloc((size_t)mr->renderers, sizeof *mr->requests);
        int bad = !mr->requests || !(mr->task_done = sim_mailbox_new()) ||
                  sim_mailbox_parties(mr->task_done, all, mr->renderers);
        free(all);
        /* tracer i + 1's tasks: the master posts, the tracer takes */
        for (int i = 0; !bad && i < mr->renderers - 1; i++) {
            int parties[2] = {0, i + 1};
            bad = !(mr->requests[i] = sim_mailbox_new()) ||
                  sim_mailbox_parties(mr->requests[i], parties, 2);
        }
        if (bad)
            return -1;
    }
    if (mr->method == M_SERIAL_RC) {
        /* The front end's cache is one tile the size of the image. */
        mr->front = malloc(sizeof *mr->front);
        if (!mr->front || rc_tile_init(mr->front, 0, 0, 0, mr->sh.width, mr->sh.height,
                                       mr->sh.p.capacity_factor))
            return -1;
        rc_tile_place(mr->front, 0);
        if (rc_scratch_reserve(&mr->sh, vcpus, 0, mr->front))
            return -1;
        mr->requests = calloc((size_t)mr->renderers, sizeof *mr->requests);
        mr->serial_traced = calloc((size_t)mr->renderers + 1, sizeof *mr->serial_traced);
        if (!mr->requests || !mr->serial_traced)
            return -1;
        /* tracer i + 1's requests: the front end posts, the tracer takes */
        for (int i = 0; i < mr->renderers - 1; i++) {
            int parties[2] = {0, i + 1};
            if (!(mr->requests[i] = sim_mailbox_new()) ||
                sim_mailbox_parties(mr->requests[i], parties, 2))
                return -1;
        }
    }
    return 0;
}

void method_free(method_run *mr)
{
    sim_release(mr->frame);
    tsched_free(&mr->sched);
    free(mr->pixel_order);
    free(mr->prev_writer);
    free(mr->prev_gap);
    for (int i = 0; i < mr->nframes; i++)
        free(mr->frames[i].rgb);
    free(mr->frames);
    if (mr->front) {
        rc_tile_free(mr->front);
        free(mr->front);
    }
    for (int i = 0; mr->requests && i < mr->renderers - 1; i++)
        sim_mailbox_free(mr->requests[i]);
    free(mr->requests);
    if (mr->task_done)
        sim_mailbox_free(mr->task_done);
    free(mr->serial_traced);
}
