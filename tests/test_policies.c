/* test_policies.c - the render cache's policies as the papers describe
 * them, each computed by hand on small tiles: the ray budget and which
 * pixels are worth a ray, no rays while the camera moves (the tile's rule
 * and the display's flag in a whole simulated run), serial_rc's fixed
 * requests a frame, and frameless's estimate of who last wrote a line of
 * the display's array. Ageing is in test_rcache. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <cmocka.h>

#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "helpers.h"
#include "methods.h"
#include "run.h"
#include "sim_internal.h"
#include "tile_sched.h"

static scene sc;
static char scene_path[PATH_MAX], machine_path[PATH_MAX];

static int setup(void **state)
{
    (void)state;
    rc_err err;
    if (!realpath("configs/scenes/teapot.ini", scene_path) ||
        !realpath("configs/machines/origin3800-32.ini", machine_path))
        return -1;
    if (scene_load(scene_path, &sc, &err)) {
        fprintf(stderr, "%s\n", err.msg);
        return -1;
    }
    return 0;
}

/* Locality lists by hand: 6 tiles dealt as static deals them (order[i]
 * to renderer i % 3), renderers 0 and 1 on node 0, renderer 2 on node 1.
 * Node 1's list is order[2], order[5]; all stamps start equal, so the
 * first free position goes first. When node 1's tiles are both taken, a
 * renderer there takes node 0's first free one; a tile given back goes
 * back to its own list. */
static void locality_lists_by_hand(void **state)
{
    (void)state;
    tile_sched ts;
    uint64_t peeks = 0;
    const int node[3] = {0, 0, 1}, hops[4] = {0, 2, 2, 0};
    assert_int_equal(tsched_init(&ts, 6, 3, 5), 0);
    assert_int_equal(tsched_locality_init(&ts, 2, node, hops), 0);
    const int *o = ts.order;
    assert_int_equal(tsched_take(&ts, 1, 0, INFINITY, &peeks), o[2]);
    assert_int_equal(tsched_take(&ts, 1, 0, INFINITY, &peeks), o[5]);
    assert_int_equal(tsched_take(&ts, 1, 0, INFINITY, &peeks), o[0]); /* stolen from node 0 */
    assert_int_equal(tsched_take(&ts, 0, 0, INFINITY, &peeks), o[1]); /* node 0's next: o[0] is taken */
    tsched_return(&ts, o[2], 0);
    assert_int_equal(tsched_take(&ts, 1, 0, INFINITY, &peeks), o[2]);
    /* node 0's list: o[0], o[1], o[3], o[4]; two left */
    assert_int_equal(tsched_take(&ts, 0, 0, INFINITY, &peeks), o[3]);
    assert_int_equal(tsched_take(&ts, 1, 0, INFINITY, &peeks), o[4]);
    assert_int_equal(tsched_take(&ts, 0, 0, INFINITY, &peeks), -1);
    /* given back at the same list clock, the first position goes first;
     * one given back a take earlier has waited longer and goes before an
     * earlier position */
    tsched_return(&ts, o[4], 0);
    tsched_return(&ts, o[3], 0);
    assert_int_equal(tsched_take(&ts, 0, 0, INFINITY, &peeks), o[3]);
    tsched_return(&ts, o[1], 0);
    assert_int_equal(tsched_take(&ts, 0, 0, INFINITY, &peeks), o[4]);
    tsched_free(&ts);

    /* three nodes, a tile each; from node 0, node 2 is nearer (2 hops)
     * than node 1 (3): it is robbed first */
    const int node3[3] = {0, 1, 2}, hops3[9] = {0, 3, 2, 3, 0, 2, 2, 2, 0};
    assert_int_equal(tsched_init(&ts, 3, 3, 9), 0);
    assert_int_equal(tsched_locality_init(&ts, 3, node3, hops3), 0);
    assert_int_equal(tsched_take(&ts, 0, 0, INFINITY, &peeks), ts.order[0]);
    assert_int_equal(tsched_take(&ts, 0, 0, INFINITY, &peeks), ts.order[2]);
    assert_int_equal(tsched_take(&ts, 0, 0, INFINITY, &peeks), ts.order[1]);
    assert_int_equal(tsched_take(&ts, 0, 0, INFINITY, &peeks), -1);
    tsched_free(&ts);
}

/* The starvation bound by hand: 4 tiles dealt as static deals them
 * (order[i] to renderer i % 2), renderer 0 on node 0 and renderer 1 on
 * node 1, which has migrated to node 0: every take comes from node 0.
 * With visits of 0.25 s the bound is 4 x 0.25 / 2 = 0.5 s (dynamic's
 * round). Node 1's tiles, o[1] and o[3], are taken once they have waited
 * past it (at 0.6 s, never given back: waiting since 0), before node 0's
 * own; o[1] given back at 0.7 s has not waited long enough at 1.1 s.
 * Without a bound node 1's list is never robbed while node 0 has a free
 * tile. */
static void locality_starvation_bound_by_hand(void **state)
{
    (void)state;
    tile_sched ts;
    const int node[2] = {0, 1}, hops[4] = {0, 1, 1, 0};
    assert_int_equal(tsched_init(&ts, 4, 2, 3), 0);
    assert_int_equal(tsched_locality_init(&ts, 2, node, hops), 0);
    assert_true(tsched_starvation_bound(&ts, 0.25) == 0.5);
    assert_true(isinf(tsched_starvation_bound(&ts, 0)));
    const int *o = ts.order;
    const double bound = 0.5;
    uint64_t peeks = 0;
    assert_int_equal(tsched_take(&ts, 0, 0.0, bound, &peeks), o[0]);
    assert_int_equal(tsched_take(&ts, 0, 0.0, bound, &peeks), o[2]);
    tsched_return(&ts, o[0], 0.25);
    tsched_return(&ts, o[2], 0.25);
    assert_int_equal(tsched_take(&ts, 0, 0.25, bound, &peeks), o[0]);
    tsched_return(&ts, o[0], 0.5);
    assert_int_equal(tsched_take(&ts, 0, 0.6, bound, &peeks), o[1]); /* overdue */
    assert_int_equal(tsched_take(&ts, 0, 0.6, bound, &peeks), o[3]); /* overdue */
    assert_int_equal(tsched_take(&ts, 0, 0.6, bound, &peeks), o[2]); /* node 0's, longest */
    tsched_return(&ts, o[1], 0.7);
    assert_int_equal(tsched_take(&ts, 0, 1.1, bound, &peeks), o[0]);
    assert_int_equal(peeks, 7); /* one other list looked at a take */
    tsched_free(&ts);
    /* no bound: node 0's own tiles go round, node 1's wait for ever */
    assert_int_equal(tsched_init(&ts, 4, 2, 3), 0);
    assert_int_equal(tsched_locality_init(&ts, 2, node, hops), 0);
    peeks = 0;
    for (int k = 0; k < 8; k++) {
        int t = tsched_take(&ts, 0, 10.0 * k, INFINITY, &peeks);
        assert_true(t == ts.order[0] || t == ts.order[2]);
        tsched_return(&ts, t, 10.0 * k + 1);
    }
    assert_int_equal(peeks, 0);
    tsched_free(&ts);
}

static rc_params params(double fraction);

/* Locality pins each tile's memory to the node whose list holds it: 16
 * tiles of 16x16 dealt as static deals them (order[i] to renderer i % 4),
 * renderers 0 and 1 on node 0, 2 and 3 on node 1, so node 1's list holds
 * order[2], order[3], order[6], ... and each of those tiles' points,
 * depths and pixel maps are owned by renderer i % 4, on node 1. Dynamic
 * tiles have no owner (-1): placement decides. */
static void locality_pins_tiles_to_their_lists_node(void **state)
{
    (void)state;
    const int node[4] = {0, 0, 1, 1}, hops[4] = {0, 1, 1, 0};
    for (int sched = S_DYNAMIC; sched <= S_LOCALITY; sched++) {
        method_run mr;
        memset(&mr, 0, sizeof mr);
        mr.method = M_PARALLEL_RC;
        mr.scheduling = sched;
        mr.renderers = 4;
        mr.nodes = 2;
        mr.renderer_node = node;
        mr.node_hops = hops;
        rc_params p = params(0.02);
        sim_memory_reset();
        assert_int_equal(rc_shared_init(&mr.sh, &sc, 64, 64, 16, &p), 0);
        assert_int_equal(method_init(&mr), 0);
        assert_int_equal(mr.sh.ntiles, 16);
        for (int i = 0; i < 16; i++) {
            int tile = mr.sched.order[i], want = sched == S_LOCALITY ? i % 4 : -1;
            const rc_tile *t = &mr.sh.tiles[tile];
            const void *parts[] = {t->points, t->depth, t->pix_point, t->priority};
            for (int k = 0; k < 4; k++) {
                uint64_t va;
                int owner, reader;
                memmap_recent r = {0};
                assert_true(memmap_lookup(&r, parts[k], &va, &owner, &reader));
                assert_int_equal(owner, want);
            }
            if (sched == S_LOCALITY)
                assert_int_equal(mr.sched.list_of[tile], 1 + node[i % 4]); /* list 0: global */
        }
        method_free(&mr);
        rc_shared_free(&mr.sh);
    }
}

static int teardown(void **state)
{
    (void)state;
    scene_free(&sc);
    return 0;
}

static rc_params params(double fraction)
{
    rc_params p = {0};
    p.age_hidden_factor = 2;
    p.trace_fraction = fraction;
    p.depth_threshold = 0.1;
    p.capacity_factor = 1.25;
    p.hole_keep = 1;
    p.display_batch = 1 << 20; /* nothing reaches the display: no one drains it */
    p.seed = 5;
    return p;
}

static void publish(rc_shared *sh, const camera *c, int moving)
{
    camera_state st = {.cam = *c, .time = 0, .moving = moving};
    sim_board_write(sh->camera_board, &st);
}

/* A 10x10 tile with trace_fraction 0.1 traces ceil(0.1 x 100) = 10 rays a
 * still visit: holes first (priority 255), so ten visits fill it, one
 * sample per pixel, and the eleventh replaces the oldest. */
static void budget_is_a_share_of_the_tile(void **state)
{
    (void)state;
    rc_shared sh;
    rc_params p = params(0.1);
    assert_int_equal(rc_shared_init(&sh, &sc, 10, 10, 10, &p), 0);
    camera c = camera_at(&sc.path, 0, 10, 10);
    publish(&sh, &c, 0);
    display_buffer db;
    display_buffer_init(&db, sh.display_inbox, p.display_batch);
    rc_tile *t = &sh.tiles[0];
    for (int v = 1; v <= 10; v++) {
        rc_visit_tile(&sh, t, &db);
        assert_int_equal(t->traced, 10 * v);
        assert_int_equal(t->new_points, 10);
        assert_int_equal(t->evicted[EV_REPLACED], 0); /* only holes so far */
    }
    for (int q = 0; q < 100; q++)
        assert_true(t->pix_point[q] >= 0);
    rc_visit_tile(&sh, t, &db);
    assert_int_equal(t->traced, 110);
    assert_int_equal(t->evicted[EV_REPLACED], 10);
    /* the smallest budget is one ray */
    rc_shared tiny;
    rc_params pt = params(1e-9);
    assert_int_equal(rc_shared_init(&tiny, &sc, 10, 10, 10, &pt), 0);
    publish(&tiny, &c, 0);
    rc_visit_tile(&tiny, &tiny.tiles[0], &db);
    assert_int_equal(tiny.tiles[0].traced, 1);
    rc_shared_free(&tiny);
    display_buffer_free(&db);
    rc_shared_free(&sh);
}

/* Worth a ray: holes and depth-culled pixels (255), then points by age;
 * priority 0 (a sample since the last age step) never. */
static void only_pixels_worth_a_ray(void **state)
{
    (void)state;
    rc_shared sh;
    rc_params p = params(0.5);
    assert_int_equal(rc_shared_init(&sh, &sc, 4, 4, 4, &p), 0);
    rc_tile *t = &sh.tiles[0];
    /* 16 pixels: 3 holes, ages 9, 7, 7 and 0 elsewhere */
    memset(t->priority, 0, 16);
    t->priority[1] = t->priority[6] = t->priority[15] = 255;
    t->priority[3] = 9, t->priority[8] = 7, t->priority[12] = 7;
    int chosen[16];
    int k = rc_choose_pixels(t, 4, chosen);
    assert_int_equal(k, 4);
    int seen[16] = {0};
    for (int i = 0; i < k; i++)
        seen[chosen[i]] = 1;
    assert_true(seen[1] && seen[6] && seen[15] && seen[3]); /* the holes, then the oldest */
    k = rc_choose_pixels(t, 8, chosen); /* a budget larger than what is worth a ray */
    assert_int_equal(k, 6);
    for (int i = 0; i < k; i++)
        assert_true(t->priority[chosen[i]] > 0);
    memset(t->priority, 0, 16);
    assert_int_equal(rc_choose_pixels(t, 8, chosen), 0);
    rc_shared_free(&sh);
}

/* The depth test culls a point more than 10% farther than the nearest in
 * its 3x3 neighbourhood, unless it is fresh (traced with the camera that
 * projects it): then its own ray found it the nearest surface through its
 * pixel. The sky beside a silhouette is such a point; culling it made the
 * budget go to the same pixels at every visit. */
static void fresh_points_are_not_culled(void **state)
{
    (void)state;
    rc_shared sh;
    rc_params p = params(0.1);
    assert_int_equal(rc_shared_init(&sh, &sc, 3, 3, 3, &p), 0);
    rc_tile *t = &sh.tiles[0];
    for (int fresh = 1; fresh >= 0; fresh--) {
        rc_clear_tile(t);
        t->npoints = 9;
        for (int q = 0; q < 9; q++) {
            memset(&t->points[q], 0, sizeof t->points[q]);
            t->points[q].age = 7;
            t->points[q].fresh = (uint8_t)(q == 4 ? fresh : 0);
            t->pix_point[q] = q;
            t->depth[q] = q == 4 ? 1000.0f : 9.0f; /* the sky in the middle */
        }
        uint64_t culled = t->evicted[EV_OCCLUDED];
        rc_depth_test(&sh, t);
        if (fresh) {
            assert_int_equal(t->evicted[EV_OCCLUDED], culled);
            assert_int_equal(t->npoints, 9);
            assert_int_equal(t->priority[4], 7); /* by age, like its neighbours */
        } else {
            assert_int_equal(t->evicted[EV_OCCLUDED], culled + 1);
            assert_int_equal(t->npoints, 8);
            assert_int_equal(t->pix_point[4], -1);
            assert_int_equal(t->priority[4], 255); /* a hole: traced first */
        }
        for (int q = 0; q < 9; q++)
            if (q != 4)
                assert_int_equal(t->priority[q], 7);
    }
    rc_shared_free(&sh);
}

/* While the display says the camera moves, a visit projects but neither
 * depth-tests nor traces, and its points do not age. */
static void no_rays_while_the_display_says_moving(void **state)
{
    (void)state;
    rc_shared sh;
    rc_params p = params(0.25);
    assert_int_equal(rc_shared_init(&sh, &sc, 8, 8, 8, &p), 0);
    camera c = camera_at(&sc.path, 0, 8, 8);
    display_buffer db;
    display_buffer_init(&db, sh.display_inbox, p.display_batch);
    rc_tile *t = &sh.tiles[0];
    publish(&sh, &c, 0);
    rc_visit_tile(&sh, t, &db);
    assert_int_equal(t->traced, 16);
    publish(&sh, &c, 1); /* the same camera, but the display saw it move */
    for (int v = 0; v < 5; v++)
        rc_visit_tile(&sh, t, &db);
    assert_int_equal(t->traced, 16);
    assert_int_equal(t->new_points, 0);
    /* one age step, for the first visit's 16 new points in a cache of 81:
     * 128 x 256 x 16 / 81 = 6472/256, 25 whole; no new points after it */
    for (int i = 0; i < t->npoints; i++)
        assert_int_equal(t->points[i].age, 25);
    publish(&sh, &c, 0);
    rc_visit_tile(&sh, t, &db);
    assert_int_equal(t->traced, 32);
    display_buffer_free(&db);
    rc_shared_free(&sh);
}

static void run_sim(run_result *r, const char *extra, char **sets, int nsets)
{
    char text[4 * PATH_MAX];
    snprintf(text, sizeof text,
             "[run]\nscene = %s\nmethod = parallel_rc\nvcpus = 4\nwidth = 48\nheight = 48\n"
             "tile_size = 16\nmachine = %s\nduration = 1.0\n[display]\nframe_interval = 10\n%s",
             scene_path, machine_path, extra);
    run_config rc;
    rc_err err;
    if (run_config_load(write_text("policy.ini", text), sets, nsets, &rc, &err))
        fail_msg("%s", err.msg);
    if (run_execute(&rc, &sc, 0, NULL, r, &err))
        fail_msg("%s", err.msg);
}

/* The whole mechanism in a simulated run: the teapot's camera is still
 * until 1 s and turns until 3 s. The display sees the motion at its first
 * frame after 1 s (1/30 s later); from then until 3 s nothing is traced,
 * while points keep being reprojected. */
static void display_stops_tracing_while_moving(void **state)
{
    (void)state;
    run_result a, b, c;
    /* 48x48 with 16x16 tiles; 32x32 with 16x16 in the sanitizer passes */
    char *size_w = SAN_SMALL("width=48", "width=32"), *size_h = SAN_SMALL("height=48", "height=32");
    char *at_1[] = {"duration=1.0", size_w, size_h}, *at_11[] = {"duration=1.1", size_w, size_h};
    char *at_3[] = {"duration=3.0", size_w, size_h};
    run_sim(&a, "", at_1, 3);
    run_sim(&b, "", at_11, 3);
    run_sim(&c, "", at_3, 3);
    printf("  traced %llu by 1.0 s, %llu by 1.1 s, %llu by 3.0 s\n",
           (unsigned long long)a.traced, (unsigned long long)b.traced,
           (unsigned long long)c.traced);
    assert_true(a.traced > 0);
    assert_true(b.traced >= a.traced);
    assert_int_equal(c.traced, b.traced);
    assert_true(c.events[C_PROJECT_POINTS] > 2 * b.events[C_PROJECT_POINTS]);
    assert_int_equal(c.events[C_DEPTH_TEST], b.events[C_DEPTH_TEST]);
    /* trace_during_motion = on keeps tracing */
    run_result d;
    run_sim(&d, "[render_cache]\ntrace_during_motion = on\n", at_3, 3);
    assert_true(d.traced > 2 * c.traced);
    run_result_free(&a);
    run_result_free(&b);
    run_result_free(&c);
    run_result_free(&d);
}

/* serial_rc's fixed requests: each idle tracer gets ceil(0.02 x 48 x 48 /
 * 3) = 16 samples a frame with 3 tracers, so every request is 16, the
 * samples traced are a multiple of 16, and there are 3 x 16 of them a
 * front-end frame; the adaptive policy's requests start at `batch` and
 * double, so its count differs. */
static void serial_rc_fixed_requests(void **state)
{
    (void)state;
    run_result r, a;
    char *sets[] = {"method=serial_rc", "vcpus=4", "trace_fraction=0.02", "duration=0.5"};
    run_sim(&r, "", sets, 4);
    printf("  fixed: %llu samples traced (%llu requests of 16)\n",
           (unsigned long long)r.traced, (unsigned long long)(r.traced / 16));
    assert_true(r.traced >= 10 * 16);
    assert_int_equal(r.traced % 16, 0);
    /* the front end depth-tests the whole image once a frame, and the
     * tracers keep up (three of them have time to spare: a tracer whose
     * request outlasts a frame, or waits in its queue past one, is not
     * asked in the next, so a request takes well under half a frame; at
     * 5% and 3% of the image some did not): all are asked
     * for 16 in every frame but the last few, still in flight at the end:
     * a request is answered as many frames after it is made as the
     * tracers' 16 rays take front-end frames, and one more for the answer
     * to reach the front end */
    uint64_t frames = r.events[C_DEPTH_TEST] / (48 * 48);
    double per_request = r.seconds[C_TRACE_RAYS] / ((double)r.traced / 16);
    uint64_t lag = (uint64_t)ceil(per_request / (r.elapsed / (double)frames)) + 1;
    printf("  %llu front-end frames, %llu in flight: %llu to %llu samples expected\n",
           (unsigned long long)frames, (unsigned long long)lag,
           (unsigned long long)((frames - lag) * 3 * 16), (unsigned long long)(frames * 3 * 16));
    printf("  a request %.1f us, a frame %.1f us\n", 1e6 * per_request,
           1e6 * r.elapsed / (double)frames);
    assert_true(per_request < 0.5 * r.elapsed / (double)frames);
    assert_true(lag < frames / 4);
    assert_true(r.traced <= frames * 3 * 16 && r.traced >= (frames - lag) * 3 * 16);
    char *adaptive[] = {"method=serial_rc", "vcpus=4", "trace_fraction=0.02", "duration=0.5",
                        "requests=adaptive", "batch=50"};
    run_sim(&a, "", adaptive, 6);
    printf("  adaptive: %llu samples traced\n", (unsigned long long)a.traced);
    assert_true(a.traced != r.traced);
    run_result_free(&r);
    run_result_free(&a);
}

/* Frameless's estimate of a line's last writer, against a replay: tasks
 * of B pixels of the permutation dealt to S tracers in turn (self: B = 1,
 * the R renderers; with a master: B = 2, tracers 1..R-1), each tracer
 * writing its task's pixels one a moment, tracers in order within a
 * moment, two rounds over the image; in the second round the last writer
 * of each pixel's line, and how many of a tracer's pixels back, is what
 * method_init computed. */
static void frameless_line_owners(void **state)
{
    (void)state;
    const int w = 13, h = 7, R = 4;
    for (int mode = 0; mode < 2; mode++) {
        method_run mr;
        memset(&mr, 0, sizeof mr);
        rc_params p = params(0.02);
        assert_int_equal(rc_shared_init(&mr.sh, &sc, w, h, 4, &p), 0);
        mr.method = M_FRAMELESS;
        mr.renderers = R;
        mr.frameless_tasks = mode ? FRAMELESS_MASTER : FRAMELESS_SELF;
        mr.task_pixels = 2;
        assert_int_equal(method_init(&mr), 0);
        const int S = mode ? R - 1 : R, B = mode ? 2 : 1, first = mode;
        int npix = w * h, rounds = (npix + B * S - 1) / (B * S);
        int lines = (npix * 12 + 127) / 128;
        int *last = malloc((size_t)lines * sizeof *last);
        int *last_moment = malloc((size_t)lines * sizeof(int));
        for (int l = 0; l < lines; l++)
            last[l] = -1;
        int checked = 0;
        for (int pass = 0; pass < 2; pass++)
            for (int k = 0; k < rounds; k++)
                for (int m = 0; m < B; m++)
                    for (int t = 0; t < S; t++) {
                        int q = (k * S + t) * B + m;
                        if (q >= npix)
                            continue;
                        int px = (int)mr.pixel_order[q], line = px * 12 / 128;
                        if (pass == 1) {
                            int alone = 1;
                            for (int j = 0; j < npix; j++)
                                alone &= j == px || j * 12 / 128 != line;
                            if (alone) {
                                assert_int_equal(mr.prev_writer[px], -1);
                            } else {
                                assert_int_equal(mr.prev_writer[px], last[line]);
                                assert_int_equal((int)mr.prev_gap[px],
                                                 rounds * B + k * B + m - last_moment[line]);
                            }
                            checked++;
                        }
                        last[line] = first + t;
                        last_moment[line] = (pass * rounds + k) * B + m;
                    }
        assert_int_equal(checked, npix);
        free(last);
        free(last_moment);
        method_free(&mr);
        rc_shared_free(&mr.sh);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(budget_is_a_share_of_the_tile),
        cmocka_unit_test(only_pixels_worth_a_ray),
        cmocka_unit_test(fresh_points_are_not_culled),
        cmocka_unit_test(no_rays_while_the_display_says_moving),
        cmocka_unit_test(display_stops_tracing_while_moving),
        cmocka_unit_test(serial_rc_fixed_requests),
        cmocka_unit_test(frameless_line_owners),
        cmocka_unit_test(locality_lists_by_hand),
        cmocka_unit_test(locality_starvation_bound_by_hand),
        cmocka_unit_test(locality_pins_tiles_to_their_lists_node),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
