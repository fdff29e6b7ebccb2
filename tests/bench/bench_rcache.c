/* bench_rcache.c - render cache throughput, native.
 *
 * reprojection: project_points alone on one host thread, the teapot at
 *   1024x1024 with every pixel holding a point, the camera turning a
 *   a little more every pass (points cross tile borders as in motion);
 *   after 2 warm-up passes, the median and the mean of 12 passes; beside
 *   it, in the same passes, a plain scalar loop (transform, divide,
 *   bounds and z-test on 16-byte copies of the same points) and the loop
 *   it can really reach: x, y and z in float arrays, the same rule in
 *   double precision, a z-buffer of depths, nothing else (the ideal
 *   loop), and the ratios to both. Target: 0.7 of the ideal loop.
 * frame time: for each method, the host seconds to deliver one full
 *   1024x1024 image to the display (pixels sent / pixels per second),
 *   native, 2 renderers on the 2 host cores, first 2 s of the camera path
 *   (the camera is still for its first second, then starts moving). */
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bench.h"
#include "rcache.h"
#include "run.h"

static void set_camera(rc_shared *sh, const camera *c)
{
    camera_state st = {.cam = *c, .time = 0, .moving = 0};
    sim_board_write(sh->camera_board, &st);
}

static void drain(sim_mailbox *mb)
{
    sim_msg *m = sim_take_all(mb);
    while (m) {
        sim_msg *n = m->next;
        sim_msg_free(m);
        m = n;
    }
}

/* The reference the issue sets: a plain scalar loop doing the same
 * transform, divide, bounds test and z-test on a 16-byte point, with
 * nothing else (no ageing, no flags, no points leaving the tile). */
typedef struct {
    float x, y, z, pad;
} ref_point;

__attribute__((noinline)) static uint64_t ref_loop(const rc_projector *pj, const ref_point *pt, int n, float *depth,
                         int x0, int y0, unsigned w, unsigned h)
{
    uint64_t hits = 0;
    for (int i = 0; i < n; i++) {
        double x = pt[i].x, y = pt[i].y, z = pt[i].z;
        double wz = pj->f[0] * x + pj->f[1] * y + pj->f[2] * z + pj->f0;
        if (!(wz > pj->near))
            continue;
        double inv = 1.0 / wz;
        double fx = (pj->a[0] * x + pj->a[1] * y + pj->a[2] * z + pj->a0) * inv + pj->cx;
        double fy = (pj->b[0] * x + pj->b[1] * y + pj->b[2] * z + pj->b0) * inv + pj->cy;
        if (!(fx >= 0.0 && fx < pj->wmax && fy >= 0.0 && fy < pj->hmax))
            continue;
        unsigned lx = (unsigned)((int)fx - x0), ly = (unsigned)((int)fy - y0);
        if (lx >= w || ly >= h)
            continue;
        float zf = (float)wz, *d = &depth[ly * w + lx];
        *d = zf < *d ? zf : *d;
        hits++;
    }
    return hits;
}

/* The ideal loop: the points as three float arrays, the same rule, a
 * z-buffer of depths, and nothing else: no state bytes, no ageing, no
 * outcomes kept for points that leave, no record of which point won
 * (keeping it, who[p] = i, takes a third more here). The rule is written
 * out here as in ref_loop, not shared through an inline helper: with one,
 * gcc made this loop 8% to 10% slower (177 against 190 to 196 M points/s)
 * and the ratio would have flattered reprojection. */
__attribute__((noinline)) static uint64_t ideal_loop(const rc_projector *pj, const float *restrict px,
                           const float *restrict py, const float *restrict pz, int n,
                           float *restrict depth, int x0, int y0, unsigned w, unsigned h)
{
    uint64_t hits = 0;
    for (int i = 0; i < n; i++) {
        double x = px[i], y = py[i], z = pz[i];
        double wz = pj->f[0] * x + pj->f[1] * y + pj->f[2] * z + pj->f0;
        if (!(wz > pj->near))
            continue;
        double inv = 1.0 / wz;
        double fx = (pj->a[0] * x + pj->a[1] * y + pj->a[2] * z + pj->a0) * inv + pj->cx;
        double fy = (pj->b[0] * x + pj->b[1] * y + pj->b[2] * z + pj->b0) * inv + pj->cy;
        if (!(fx >= 0.0 && fx < pj->wmax && fy >= 0.0 && fy < pj->hmax))
            continue;
        unsigned lx = (unsigned)((int)fx - x0), ly = (unsigned)((int)fy - y0);
        if (lx >= w || ly >= h)
            continue;
        /* the z-buffer without a branch: which point wins is unpredictable */
        unsigned p = ly * w + lx;
        float zf = (float)wz, old = depth[p];
        depth[p] = zf < old ? zf : old;
        hits++;
    }
    return hits;
}

static void bench_reprojection(const scene *s)
{
    const int side = 1024;
    rc_params p = {0};
    p.age_hidden_factor = 2;
    p.trace_fraction = 1.0;
    p.depth_threshold = 0.1;
    p.capacity_factor = 1.25;
    p.hole_keep = 1;
    p.display_batch = 4096;
    p.seed = 1;
    rc_shared sh;
    if (rc_shared_init(&sh, s, side, side, 32, &p))
        return;
    camera c = camera_at(&s->path, 0, side, side);
    set_camera(&sh, &c);
    display_buffer db;
    display_buffer_init(&db, sh.display_inbox, p.display_batch);
    for (int i = 0; i < sh.ntiles; i++) /* one still visit traces every pixel */
        rc_visit_tile(&sh, &sh.tiles[i], &db);
    drain(sh.display_inbox);
    /* Projection, not ageing, is measured: a visit that traced a tile's
     * every pixel would age its points by 128 a projection (Walter's
     * rule), and the cloud would be gone by the third pass. */
    for (int i = 0; i < sh.ntiles; i++)
        sh.tiles[i].new_points = 0;
    /* The median of the passes: a VM's noise hits single passes. */
    double rate[12], ref_rate[12];
    uint64_t points = 0, ref_hits = 0;
    int maxcap = 1;
    for (int i = 0; i < sh.ntiles; i++)
        maxcap = sh.tiles[i].cap > maxcap ? sh.tiles[i].cap : maxcap;
    ref_point *ref = malloc((size_t)maxcap * sizeof *ref); /* a tile holds at most cap */
    float *ref_depth = malloc(32 * 32 * sizeof *ref_depth);
    float *ix = malloc(3 * (size_t)maxcap * sizeof *ix), *iy = ix + maxcap, *iz = iy + maxcap;
    double ideal_rate[12];
    uint64_t ideal_hits = 0;
    if (!ref || !ref_depth || !ix)
        return;
    double total_time = 0;
    /* Two passes of warm-up first: the first moving passes grow the
     * outgoing buffers and fault in fresh pages, a cost paid once a run. */
    for (int pass = -2; pass < 12; pass++) {
        uint64_t pass_points = 0;
        double spent = 0, ref_spent = 0, ideal_spent = 0;
        camera m = camera_look(c.pos,
                               v_add(v_add(c.pos, c.fwd), v_mul(c.right, 0.002 * (pass + 3))),
                               s->path.up, 35, c.near, side, side);
        for (int i = 0; i < sh.ntiles; i++) {
            rc_tile *t = &sh.tiles[i];
            rc_clear_tile(t);
            rc_add_points(&sh, t);
            pass_points += (uint64_t)t->npoints;
            /* the reference first, on a copy of the same points */
            for (int k = 0; k < t->npoints; k++)
                ref[k] = (ref_point){t->points[k].pos[0], t->points[k].pos[1],
                                     t->points[k].pos[2], 0};
            for (int k = 0; k < t->w * t->h; k++)
                ref_depth[k] = INFINITY;
            rc_projector pj = rc_projector_of(&m);
            double r0 = bench_now();
            ref_hits += ref_loop(&pj, ref, t->npoints, ref_depth, t->x0, t->y0, (unsigned)t->w,
                                 (unsigned)t->h);
            ref_spent += bench_now() - r0;
            for (int k = 0; k < t->npoints; k++)
                ix[k] = ref[k].x, iy[k] = ref[k].y, iz[k] = ref[k].z;
            for (int k = 0; k < t->w * t->h; k++)
                ref_depth[k] = INFINITY;
            double i0 = bench_now();
            ideal_hits += ideal_loop(&pj, ix, iy, iz, t->npoints, ref_depth, t->x0, t->y0,
                                     (unsigned)t->w, (unsigned)t->h);
            ideal_spent += bench_now() - i0;
            double t0 = bench_now();
            rc_project_points(&sh, t, &m);
            spent += bench_now() - t0;
        }
        if (pass < 0)
            continue;
        rate[pass] = pass_points / spent;
        ref_rate[pass] = pass_points / ref_spent;
        ideal_rate[pass] = pass_points / ideal_spent;
        total_time += spent;
        points += pass_points;
    }
    double med = bench_median(rate, 12), ref_med = bench_median(ref_rate, 12);
    double ideal_med = bench_median(ideal_rate, 12);
    printf("bench: reprojection_points_per_s %.1f Mpoints/s\n", med * 1e-6);
    printf("bench: reprojection_scalar_loop_points_per_s %.1f Mpoints/s (%llu z-tests)\n",
           ref_med * 1e-6, (unsigned long long)ref_hits);
    printf("bench: reprojection_vs_scalar_loop %.2f x\n", med / ref_med);
    printf("bench: reprojection_ideal_loop_points_per_s %.1f Mpoints/s (%llu z-tests)\n",
           ideal_med * 1e-6, (unsigned long long)ideal_hits);
    printf("bench: reprojection_vs_ideal_loop %.2f x (target >= 0.7; medians of 12 passes)\n",
           med / ideal_med);
    free(ref);
    free(ref_depth);
    free(ix);
    printf("bench: reprojection_points_per_s_mean %.1f Mpoints/s\n", points / total_time * 1e-6);
    printf("bench: reprojection_points_per_pass %.0f points\n", (double)points / 12);
    display_buffer_free(&db);
    rc_shared_free(&sh);
}

static void bench_frame_times(scene *s, const char *scene_path)
{
    char machine[PATH_MAX], text[3 * PATH_MAX];
    if (!realpath("configs/machines/origin3800-32.ini", machine))
        return;
    snprintf(text, sizeof text,
             "[run]\nscene = %s\nmethod = parallel_rc\nvcpus = 2\nwidth = 1024\n"
             "height = 1024\nmachine = %s\nduration = 2.0\n[display]\nframe_interval = 1000\n",
             scene_path, machine);
    const char *cfg = "/tmp/rcsim-bench-frame.ini";
    FILE *f = fopen(cfg, "w");
    if (!f)
        return;
    fputs(text, f);
    fclose(f);
    for (int m = 0; m < M_COUNT; m++) {
        char set[64];
        snprintf(set, sizeof set, "method=%s", method_names[m]);
        char *sets[] = {set};
        run_config rc;
        run_result r;
        rc_err err;
        if (run_config_load(cfg, sets, 1, &rc, &err) || run_execute(&rc, s, 1, NULL, &r, &err)) {
            fprintf(stderr, "bench: %s\n", err.msg);
            continue;
        }
        double px_per_s = (double)r.events[C_DISPLAY_TILE] / r.elapsed;
        printf("bench: frame_time_1024_%s %.4f s\n", method_names[m],
               px_per_s > 0 ? 1024.0 * 1024.0 / px_per_s : 0.0);
        run_result_free(&r);
    }
    remove(cfg);
}

int main(void)
{
    char path[PATH_MAX];
    scene s;
    rc_err err;
    if (!realpath("configs/scenes/teapot.ini", path) || scene_load(path, &s, &err)) {
        fprintf(stderr, "bench: cannot load the teapot\n");
        return 1;
    }
    bench_reprojection(&s);
    bench_frame_times(&s, path);
    scene_free(&s);
    return 0;
}
