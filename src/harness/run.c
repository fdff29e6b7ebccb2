/* run.c - one run on a sim backend (native or simulated), from its
 * configuration to its results: the method's vCPUs on the machine the
 * config names, the error of every recorded frame against a full ray
 * trace, the summary it prints. */
#include "run.h"

#include <assert.h>
#include <errno.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "machine.h"
#include "refcache.h"
#include "render.h"

/* Frame i as the display showed it, frame_NNNN_tTIME.png, and the
 * reference it was measured against beside it, ref_NNNN_tTIME.png: what
 * --frames-dir writes, and plots/movie.sh puts side by side. */
static int write_frame(const char *dir, int i, const recorded_frame *f, const image *ref,
                       rc_err *err)
{
    image shown;
    if (image_alloc(&shown, ref->width, ref->height, err))
        return -1;
    size_t npix = (size_t)ref->width * ref->height;
    for (size_t p = 0; p < npix; p++)
        shown.px[p] = v3(f->rgb[3 * p], f->rgb[3 * p + 1], f->rgb[3 * p + 2]);
    char path[CFG_PATH_MAX + 64];
    snprintf(path, sizeof path, "%s/frame_%04d_t%07.3f.png", dir, i, f->time);
    int bad = image_write_png(&shown, path, err);
    image_free(&shown);
    snprintf(path, sizeof path, "%s/ref_%04d_t%07.3f.png", dir, i, f->time);
    return bad || image_write_png(ref, path, err) ? -1 : 0;
}

/* frames.tsv: each frame's time and PSNR, after a line with the image's
 * size and the frames' interval (the movie's rate). */
static int write_frame_table(const char *dir, const run_config *rc, const run_result *out,
                             rc_err *err)
{
    char path[CFG_PATH_MAX + 64];
    snprintf(path, sizeof path, "%s/frames.tsv", dir);
    FILE *f = fopen(path, "w");
    if (!f)
        return rc_fail(err, "%s: %s", path, strerror(errno));
    fprintf(f, "# width %d height %d interval %.17g\n", rc->width, rc->height,
            rc->frame_interval);
    for (int i = 0; i < out->nframes; i++)
        fprintf(f, "%d\t%.6f\t%.6f\n", i, out->frames[i].time, out->frames[i].psnr);
    int bad = ferror(f);
    if (fclose(f) != 0 || bad)
        return rc_fail(err, "%s: %s", path, strerror(errno));
    return 0;
}

/* Error of every recorded frame against the full ray-traced image of the
 * camera at that moment (the same code as `rcsim render`). References
 * are reused while the camera holds still, and kept for other runs of
 * the same scene, size and camera (refcache.c). */
static int frame_errors(const run_config *rc, const scene *s, const method_run *mr,
                        const char *frames_dir, run_result *out, rc_err *err)
{
    out->frames = calloc((size_t)(mr->nframes ? mr->nframes : 1), sizeof *out->frames);
    image ref;
    if (!out->frames || image_alloc(&ref, rc->width, rc->height, err))
        return -1;
    camera last;
    int have = 0;
    size_t npix = (size_t)rc->width * rc->height;
    for (int i = 0; i < mr->nframes; i++) {
        const recorded_frame *f = &mr->frames[i];
        camera c = camera_at(mr->path, f->time, rc->width, rc->height);
        if (!have || !camera_equal(&c, &last)) {
            if (!refcache_load(rc, &c, &ref)) {
                render_image(s, &c, &ref, render_host_cores(), NULL);
                refcache_store(rc, &c, &ref);
            }
            last = c;
            have = 1;
        }
        frame_error *fe = &out->frames[out->nframes++];
        fe->time = f->time;
        fe->rmse = image_rmse(f->rgb, ref.px, npix);
        fe->psnr = rmse_to_psnr(fe->rmse);
        if (frames_dir && write_frame(frames_dir, i, f, &ref, err)) {
            image_free(&ref);
            return -1;
        }
    }
    image_free(&ref);
    return frames_dir ? write_frame_table(frames_dir, rc, out, err) : 0;
}

/* ---- running ---- */

static void account_points(const method_run *mr, run_result *out)
{
    const rc_shared *sh = &mr->sh;
    int n = sh->ntiles;
    for (int i = -1; i < n; i++) {
        const rc_tile *t = i < 0 ? mr->front : &sh->tiles[i];
        if (!t)
            continue;
        out->traced += t->traced;
        out->held += (uint64_t)t->npoints;
        out->in_flight += sim_mailbox_pending_bytes(t->inbox) / sizeof(rc_point);
        for (int j = 0; j < t->nout; j++)
            out->in_flight += (uint64_t)t->out[j].count;
        for (int e = 0; e < EV_COUNT; e++)
            out->evicted[e] += t->evicted[e];
    }
    for (int r = 0; mr->serial_traced && r <= mr->renderers; r++)
        out->traced += mr->serial_traced[r];
}

static void summarise(const sim_result *sr, const method_run *mr, run_result *out)
{
    out->elapsed = sr->elapsed;
    out->host_seconds = sr->host_seconds;
    out->measured = sr->measured;
    double busy_max = 0, busy_sum = 0;
    for (int v = 0; v < mr->renderers; v++) {
        const sim_vcpu_stats *st = &sr->per_vcpu[v];
        for (int c = 0; c < C_COUNT; c++) {
            out->events[c] += st->events[c];
            out->seconds[c] += st->seconds[c];
        }
        busy_max = fmax(busy_max, st->busy_seconds);
        busy_sum += st->busy_seconds;
    }
    for (int c = 0; c < C_COUNT; c++)
        out->rate[c] = out->seconds[c] > 0 ? (double)out->events[c] / out->seconds[c] : 0;
    double el = out->elapsed > 0 ? out->elapsed : 1;
    out->samples_per_s = (double)out->events[C_TRACE_RAYS] / el;
    out->points_per_s = (double)out->events[C_PROJECT_POINTS] / el;
    out->frames_shown = mr->frames_shown;
    /* Frames a second from t = 0 to the last frame: a span that ends
     * between two frames would otherwise count one frame too many, and a
     * span from a first frame that came late (native) one gap too few.
     * The display ticks at multiples of its period, so frame k is shown at
     * k periods or later and this is never above the configured rate.
     * Fewer than two frames measure no rate: the configured one is
     * recorded (the display ticks at it). Regression test: test_hostile3
     * short_runs_show_no_more_than_the_rate. */
    out->display_fps = mr->frames_shown >= 2 && mr->last_shown > 0
                           ? (double)(mr->frames_shown - 1) / mr->last_shown
                           : mr->display_fps;
    out->load_imbalance = busy_sum > 0 ? busy_max / (busy_sum / mr->renderers) : 1;
    /* a render cache never idles, so uneven work shows as tiles refreshed
     * less often, not as idle time */
    out->longest_tile_wait = rc_tiles_longest_wait(mr->sh.tiles, mr->sh.ntiles, out->elapsed);
}

/* The longest name frame_errors gives a frame inside the folder:
 * "/frame_" + a count of up to 10 digits + "_t" + a time of up to 11
 * characters (1e6 s, %07.3f) + ".png". */
#define FRAME_NAME_MAX 34

int run_frames_dir(const char *dir, int create, rc_err *err)
{
    /* a folder whose frames' paths would be longer than the system takes
     * is refused before the run, not at its first frame */
    if (strlen(dir) >= CFG_PATH_MAX - FRAME_NAME_MAX)
        return rc_fail(err, "--frames-dir: path too long (at most %d characters, so that its "
                            "frames' paths are at most %d)",
                       CFG_PATH_MAX - FRAME_NAME_MAX - 1, CFG_PATH_MAX - 1), -2;
    struct stat st;
    if (stat(dir, &st) == 0) {
        if (!S_ISDIR(st.st_mode))
            return rc_fail(err, "--frames-dir %s: not a folder", dir), -2;
        if (access(dir, W_OK) != 0)
            return rc_fail(err, "--frames-dir %s: cannot write in it: %s", dir, strerror(errno)),
                   -2;
        return 0;
    }
    /* a new folder: checked by its parent until the run makes it, so that
     * a run refused or skipped leaves none */
    char parent[CFG_PATH_MAX];
    snprintf(parent, sizeof parent, "%s", dir);
    char *slash = strrchr(parent, '/');
    while (slash && slash > parent && slash[1] == '\0') { /* "a/b/" names a/b */
        *slash = '\0';
        slash = strrchr(parent, '/');
    }
    if (!slash)
        snprintf(parent, sizeof parent, ".");
    else if (slash == parent)
        parent[1] = '\0';
    else
        *slash = '\0';
    if (stat(parent, &st) != 0 || !S_ISDIR(st.st_mode))
        return rc_fail(err, "--frames-dir %s: cannot create the folder: %s is not a folder", dir,
                       parent),
               -2;
    if (access(parent, W_OK) != 0)
        return rc_fail(err, "--frames-dir %s: cannot create the folder in %s: %s", dir, parent,
                       strerror(errno)),
               -2;
    if (create && mkdir(dir, 0755) != 0 && errno != EEXIST) {
        int e = errno;
        rc_fail(err, "--frames-dir %s: cannot create the folder: %s", dir, strerror(e));
        /* a full disk is a failure; a name that cannot be a folder is bad input */
        return e == ENOSPC || e == EIO || e == EDQUOT ? -1 : -2;
    }
    return 0;
}

int run_execute(const run_config *rc, scene *s, int native, const char *frames_dir,
                run_result *out, rc_err *err)
{
    memset(out, 0, sizeof *out);
    if (frames_dir && run_frames_dir(frames_dir, 1, err))
        return -1;
    run_machine *machine = machine_load(rc->machine_path, err);
    if (!machine)
        return -1;
    method_run mr;
    memset(&mr, 0, sizeof mr);
    const camera_path path = camera_path_from(&s->path, rc->path_start);
    mr.path = &path;
    mr.method = rc->method;
    mr.scheduling = rc->scheduling;
    mr.renderers = rc->vcpus;
    mr.duration = rc->duration;
    mr.display_fps = rc->display_fps;
    mr.frame_interval = rc->frame_interval;
    mr.frameless_update = rc->frameless_update;
    mr.frameless_tasks = rc->frameless_tasks;
    mr.task_pixels = rc->frameless_task_pixels;
    mr.serial_batch = rc->serial_batch;
    mr.serial_policy = rc->serial_policy;
    /* locality scheduling: the nodes natively are one */
    int *renderer_node = NULL, *hops = NULL;
    if (rc->scheduling == S_LOCALITY) {
        int nodes = native ? 1 : machine_nodes(machine);
        renderer_node = calloc((size_t)rc->vcpus, sizeof *renderer_node);
        hops = calloc((size_t)nodes * (size_t)nodes, sizeof *hops);
        if (!renderer_node || !hops) {
            free(renderer_node), free(hops);
            machine_free(machine);
            return rc_fail(err, "out of memory setting up the run");
        }
        for (int r = 0; !native && r < rc->vcpus; r++)
            renderer_node[r] = machine_node_of_vcpu(machine, r);
        for (int a = 0; a < nodes; a++)
            for (int b = 0; b < nodes; b++)
                hops[a * nodes + b] = native ? 0 : machine_hops(machine, a, b);
        mr.nodes = nodes;
        mr.renderer_node = renderer_node;
        mr.node_hops = hops;
    }
    sim_memory_reset(); /* the same virtual addresses in every run */
    if (!native && scene_proxy_attach(s)) {
        free(renderer_node), free(hops);
        machine_free(machine);
        return rc_fail(err, "out of memory for the scene's memory proxy");
    }
    if (rc_shared_init(&mr.sh, s, rc->width, rc->height, rc->tile_size, &rc->rc) ||
        method_init(&mr)) {
        method_free(&mr);
        rc_shared_free(&mr.sh);
        scene_proxy_detach(s);
        free(renderer_node), free(hops);
        machine_free(machine);
        return rc_fail(err, "out of memory setting up the run");
    }
    /* The camera the renderers see before the display's first frame. */
    camera_state st = {.cam = camera_at(&path, 0, rc->width, rc->height), .time = 0, .moving = 0};
    sim_board_write(mr.sh.camera_board, &st);
    sim_config sc;
    machine_sim_config(machine, &sc);
    sc.vcpus = rc->vcpus + 1;
    sc.host_threads = rc->host_threads;
    sc.duration = rc->duration;
    sc.region_names = component_names;
    sc.op_names = op_names;
    sc.sync = rc->sync == 0 ? SIM_EXACT : SIM_QUANTUM;
    sc.quantum = (uint64_t)rc->quantum;
    machine_run *mem = native ? NULL
                              : machine_attach(machine, rc->placement, rc->migration,
                                               (uint64_t)rc->seed, &sc);
    sim_machine *m = (!native && !mem) ? NULL
                     : native          ? sim_native_new(&sc)
                                       : sim_simulated_new(&sc);
    int bad = 0;
    if (!m)
        bad = rc_fail(err, "cannot set up the machine");
    else if (sim_run(m, method_vcpu, &mr))
        bad = rc_fail(err, "run failed: %s", sim_result_of(m)->error);
    else {
        const sim_result *sr = sim_result_of(m);
        summarise(sr, &mr, out);
        account_points(&mr, out);
        out->nvcpus = sr->vcpus;
        out->vcpu = malloc((size_t)sr->vcpus * sizeof *out->vcpu);
        if (out->vcpu)
            memcpy(out->vcpu, sr->per_vcpu, (size_t)sr->vcpus * sizeof *out->vcpu);
        out->nmachine_stats = machine_stat_count();
        out->machine_stats = calloc((size_t)sr->vcpus * (size_t)out->nmachine_stats,
                                    sizeof *out->machine_stats);
        for (int v = 0; mem && out->machine_stats && v < sr->vcpus; v++) {
            machine_stats(mem, v, out->machine_stats + (size_t)v * (size_t)out->nmachine_stats);
            for (int c = 0; c < C_COUNT; c++) {
                uint64_t l1, l2;
                machine_region_misses(mem, v, c, &l1, &l2);
                out->l1_misses[c] += l1;
                out->l2_misses[c] += l2;
            }
        }
        if (!out->vcpu || !out->machine_stats)
            bad = rc_fail(err, "out of memory");
        size_t n = (size_t)rc->width * rc->height * 3;
        out->last_frame = malloc(n * sizeof(float));
        if (bad)
            ;
        else if (!out->last_frame)
            bad = rc_fail(err, "out of memory");
        else
            memcpy(out->last_frame, mr.frame, n * sizeof(float));
        if (!bad)
            bad = frame_errors(rc, s, &mr, frames_dir, out, err);
    }
    sim_free(m);
    machine_detach(mem);
    machine_free(machine);
    scene_proxy_detach(s);
    method_free(&mr);
    rc_shared_free(&mr.sh);
    free(renderer_node);
    free(hops);
    return bad ? -1 : 0;
}

void run_result_free(run_result *r)
{
    free(r->frames);
    free(r->last_frame);
    free(r->vcpu);
    free(r->machine_stats);
    memset(r, 0, sizeof *r);
}

uint64_t run_stat(const run_result *r, int v, const char *prefix)
{
    assert(v >= 0 && v < r->nvcpus);
    uint64_t n = 0;
    size_t len = strlen(prefix);
    for (int i = 0; r->machine_stats && i < r->nmachine_stats; i++)
        if (strncmp(machine_stat_name(i), prefix, len) == 0)
            n += r->machine_stats[(size_t)v * (size_t)r->nmachine_stats + (size_t)i];
    return n;
}

uint64_t run_stat_total(const run_result *r, const char *prefix)
{
    uint64_t n = 0;
    for (int v = 0; v < r->nvcpus; v++)
        n += run_stat(r, v, prefix);
    return n;
}

void run_print(const run_config *rc, const run_result *r, FILE *f)
{
    fprintf(f, "run: %s, scene %s, %dx%d, tile %d, %d renderers + display, %s scheduling\n",
            method_names[rc->method], rc->scene_path, rc->width, rc->height, rc->tile_size,
            rc->vcpus, scheduling_names[rc->scheduling]);
    run_config_print(rc, f);
    if (r->measured)
        fprintf(f, "timing: native, measured on the host: wall-clock run, thread CPU time per component (not deterministic)\n");
    else
        fprintf(f, "timing: simulated on %s, %s sync, virtual seconds (deterministic); host "
                   "%.3f s\n",
                rc->machine_name, sync_names[rc->sync], r->host_seconds);
    fprintf(f, "%-16s %14s %12s %18s\n", "component", "events", "seconds", "events/s/proc");
    for (int c = 0; c < C_COUNT; c++)
        fprintf(f, "%-16s %14llu %12.4f %18.1f\n", component_names[c],
                (unsigned long long)r->events[c], r->seconds[c], r->rate[c]);
    fprintf(f, "elapsed %.3f s, samples/s %.1f, points reprojected/s %.1f, display %.2f "
               "frames/s, load imbalance %.3f, longest tile wait %.4f s\n",
            r->elapsed, r->samples_per_s, r->points_per_s, r->display_fps, r->load_imbalance,
            r->longest_tile_wait);
    uint64_t ev = 0;
    for (int e = 0; e < EV_COUNT; e++)
        ev += r->evicted[e];
    fprintf(f, "points: traced %llu = held %llu + in flight %llu + evicted %llu (",
            (unsigned long long)r->traced, (unsigned long long)r->held,
            (unsigned long long)r->in_flight, (unsigned long long)ev);
    for (int e = 0; e < EV_COUNT; e++)
        fprintf(f, "%s%s %llu", e ? ", " : "", evict_names[e], (unsigned long long)r->evicted[e]);
    fprintf(f, ")%s\n", r->traced == r->held + r->in_flight + ev ? "" : "  MISMATCH");
    uint64_t hits = run_stat_total(r, "l2_hits"), local = run_stat_total(r, "local_misses"),
             remote = run_stat_total(r, "remote_misses"), migr = run_stat_total(r, "migrations"),
             inval = run_stat_total(r, "invalidations"),
             interv = run_stat_total(r, "interventions"),
             stall = run_stat_total(r, "bandwidth_stall_cycles");
    if (!r->measured)
        fprintf(f, "memory: L2 hits %llu, local misses %llu, remote misses %llu (%.1f%% of "
                   "misses), migrations %llu\n"
                   "coherence: invalidations %llu, dirty reads from other caches %llu; "
                   "memory queueing %llu cycles\n",
                (unsigned long long)hits, (unsigned long long)local, (unsigned long long)remote,
                local + remote ? 100.0 * (double)remote / (double)(local + remote) : 0.0,
                (unsigned long long)migr, (unsigned long long)inval,
                (unsigned long long)interv, (unsigned long long)stall);
    fprintf(f, "%10s %10s %10s\n", "time_s", "rmse", "psnr_db");
    for (int i = 0; i < r->nframes; i++)
        fprintf(f, "%10.3f %10.5f %10.2f\n", r->frames[i].time, r->frames[i].rmse,
                r->frames[i].psnr);
}
