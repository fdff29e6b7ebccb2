/* test_simulated.c - whole render cache runs on the simulated Origin:
 * bit-for-bit determinism whatever host_threads is, and the paper's
 * qualitative findings at a small resolution. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <cmocka.h>

#include <limits.h>
#include <stdlib.h>

#include "helpers.h"
#include "run.h"

static scene teapot;
static char config_path[300];

static int setup(void **state)
{
    (void)state;
    char scene_path[PATH_MAX], machine[PATH_MAX], machine64[PATH_MAX];
    if (!realpath("configs/scenes/teapot.ini", scene_path) ||
        !realpath("configs/machines/origin3800-32.ini", machine) ||
        !realpath("configs/machines/origin3800-64.ini", machine64))
        return -1;
    char text[4 * PATH_MAX];
    /* the path: still for 1 s, then turning; 64x64 keeps runs short */
    snprintf(text, sizeof text,
             "[run]\nscene = %s\nmethod = parallel_rc\nvcpus = 4\nwidth = 64\nheight = 64\n"
             "tile_size = 16\nmachine = %s\nduration = 1.6\n"
             "[display]\nframe_interval = 0.4\n",
             scene_path, machine);
    snprintf(config_path, sizeof config_path, "%s", write_text("sim.ini", text));
    rc_err err;
    return scene_load(scene_path, &teapot, &err);
}

static int teardown(void **state)
{
    (void)state;
    scene_free(&teapot);
    return 0;
}

static void run(run_result *r, char **sets, int nsets)
{
    run_config rc;
    rc_err err;
    if (run_config_load(config_path, sets, nsets, &rc, &err))
        fail_msg("%s", err.msg);
    if (run_execute(&rc, &teapot, 0, NULL, r, &err))
        fail_msg("%s", err.msg);
}

/* Every column but host time. */
static void assert_same(const run_result *a, const run_result *b, size_t npix)
{
    assert_memory_equal(a->events, b->events, sizeof a->events);
    assert_memory_equal(a->seconds, b->seconds, sizeof a->seconds);
    assert_true(a->elapsed == b->elapsed && a->samples_per_s == b->samples_per_s &&
                a->points_per_s == b->points_per_s && a->display_fps == b->display_fps &&
                a->load_imbalance == b->load_imbalance);
    assert_int_equal(a->traced, b->traced);
    assert_int_equal(a->held, b->held);
    assert_memory_equal(a->evicted, b->evicted, sizeof a->evicted);
    assert_int_equal(a->nframes, b->nframes);
    for (int i = 0; i < a->nframes; i++)
        assert_true(a->frames[i].time == b->frames[i].time &&
                    a->frames[i].rmse == b->frames[i].rmse);
    assert_memory_equal(a->last_frame, b->last_frame, npix * 3 * sizeof(float));
}

static void deterministic_for_any_host_threads(void **state)
{
    (void)state;
    const char *methods[] = {"method=parallel_rc", "method=serial_rc", "method=rtrt",
                             "method=frameless"};
    const char *scheds[] = {"scheduling=static", "scheduling=dynamic"};
    const char *syncs[] = {"sync=exact", "sync=quantum"};
    int light = getenv("RCSIM_TSAN_PASS") != NULL; /* see main */
    for (int mth = 0; mth < 4; mth++)
        for (int s = 0; s < 2; s++) {
            if (s == 1 && mth != 0)
                continue; /* dynamic lists matter for the tiled cache */
            for (int y = 0; y < 2 - light; y++) {
                run_result a, b, c;
                /* 0.15 s of camera motion: points cross tiles */
                char *base[] = {(char *)methods[mth], (char *)scheds[s], (char *)syncs[y],
                                "host_threads=1", "vcpus=6", "width=40", "height=40",
                                "tile_size=8", "duration=1.15"};
                run(&a, base, 9);
                base[3] = "host_threads=2";
                run(&b, base, 9);
                run(&c, base, 9);
                assert_same(&a, &b, 40 * 40);
                assert_same(&a, &c, 40 * 40);
                assert_false(a.measured);
                assert_true(a.events[C_TRACE_RAYS] > 0);
                run_result_free(&a);
                run_result_free(&b);
                run_result_free(&c);
            }
        }
}

/* A component that never ran has rate 0, never NaN. */
static void idle_components_have_rate_zero(void **state)
{
    (void)state;
    run_result r;
    char *sets[] = {"method=rtrt"};
    run(&r, sets, 1);
    assert_int_equal(r.events[C_PROJECT_POINTS], 0);
    assert_true(r.rate[C_PROJECT_POINTS] == 0.0);
    for (int c = 0; c < C_COUNT; c++)
        assert_true(isfinite(r.rate[c]));
    run_result_free(&r);
}

/* The seed's findings, qualitatively: project_points scales (a flat
 * line), the serial front end's reprojection does not grow with renderers
 * while the parallel cache's grows about linearly, and the display's rate
 * does not depend on the renderer count. */
static void paper_findings(void **state)
{
    (void)state;
    const char *counts[] = {"vcpus=1", "vcpus=2", "vcpus=4", "vcpus=8", "vcpus=16", "vcpus=31"};
    double proj[6], par_pts[6], ser_pts[6], fps[6];
    for (int i = 0; i < 6; i++) {
        run_result r;
        char *p[] = {(char *)counts[i], "width=96", "height=96", "duration=0.5"};
        run(&r, p, 4);
        proj[i] = r.rate[C_PROJECT_POINTS];
        par_pts[i] = r.points_per_s;
        fps[i] = r.display_fps;
        run_result_free(&r);
        if (i == 0) {
            ser_pts[0] = 0;
            continue;
        }
        char *q[] = {(char *)counts[i], "width=96", "height=96", "duration=0.5",
                     "method=serial_rc"};
        run(&r, q, 5);
        ser_pts[i] = r.points_per_s;
        run_result_free(&r);
    }
    for (int i = 0; i < 6; i++)
        printf("  %-9s project_points %.3g/s/proc, points/s parallel %.3g serial %.3g, "
               "display %.2f fps\n",
               counts[i], proj[i], par_pts[i], ser_pts[i], fps[i]);
    for (int i = 1; i < 6; i++) {
        assert_true(fabs(proj[i] / proj[0] - 1) < 0.15);
        assert_true(fabs(fps[i] / fps[0] - 1) < 0.05);
    }
    assert_true(par_pts[4] / par_pts[2] > 3.0);  /* 16 vs 4 renderers */
    assert_true(ser_pts[4] / ser_pts[2] < 1.3);  /* the front end is the limit */
}

static uint64_t remote_misses(const run_result *r)
{
    uint64_t n = 0;
    for (int v = 0; v < r->nvcpus; v++)
        for (int h = 0; h < 4; h++)
            n += r->vcpu[v].remote_misses[h];
    return n;
}

enum { STAT_STALL, STAT_INVALIDATIONS, STAT_INTERVENTIONS };

static uint64_t total(const run_result *r, int what)
{
    uint64_t n = 0;
    for (int v = 0; v < r->nvcpus; v++)
        n += what == STAT_STALL           ? r->vcpu[v].bandwidth_stall_cycles
             : what == STAT_INVALIDATIONS ? r->vcpu[v].invalidations
                                          : r->vcpu[v].interventions;
    return n;
}

/* The seed's memory argument (sections 4 and 5.1), qualitatively, with
 * the memory model: pinned placement has fewer remote misses than round
 * robin; a global tile list with first-touch pages has more remote misses
 * than static tiles; add_points gets dearer per point as renderers grow
 * (neighbours on other nodes) while project_points stays flat. */
static void memory_findings(void **state)
{
    (void)state;
    run_result rr, pin, stat_ft, dyn_ft;
    char *a[] = {"vcpus=16", "width=128", "height=128", "duration=0.6", "placement=round_robin"};
    run(&rr, a, 5);
    a[4] = "placement=pinned";
    run(&pin, a, 5);
    a[4] = "placement=first_touch";
    run(&stat_ft, a, 5);
    char *b[] = {"vcpus=16", "width=128", "height=128", "duration=0.6", "placement=first_touch",
                 "scheduling=dynamic"};
    run(&dyn_ft, b, 6);
    printf("  remote misses: round_robin %llu, pinned %llu; first_touch static %llu, dynamic "
           "%llu\n",
           (unsigned long long)remote_misses(&rr), (unsigned long long)remote_misses(&pin),
           (unsigned long long)remote_misses(&stat_ft), (unsigned long long)remote_misses(&dyn_ft));
    assert_true(remote_misses(&pin) < remote_misses(&rr));
    assert_true(remote_misses(&dyn_ft) > remote_misses(&stat_ft));
    /* every page on one node queues longer than pages spread over all */
    printf("  memory queueing: first_touch %llu cycles, round_robin %llu\n",
           (unsigned long long)total(&stat_ft, STAT_STALL), (unsigned long long)total(&rr, STAT_STALL));
    assert_true(total(&stat_ft, STAT_STALL) > 2 * total(&rr, STAT_STALL));
    /* the global list is shared under its lock: its writes invalidate */
    assert_true(total(&dyn_ft, STAT_INVALIDATIONS) > total(&stat_ft, STAT_INVALIDATIONS));
    assert_true(total(&stat_ft, STAT_INTERVENTIONS) > 0); /* messages, the display array */
    run_result_free(&rr);
    run_result_free(&pin);
    run_result_free(&stat_ft);
    run_result_free(&dyn_ft);

    const char *counts[] = {"vcpus=1", "vcpus=4", "vcpus=16", "vcpus=31"};
    double add[4], proj[4];
    for (int i = 0; i < 4; i++) {
        run_result r;
        char *c[] = {(char *)counts[i], "width=128", "height=128", "duration=1.6"};
        run(&r, c, 4);
        add[i] = r.rate[C_ADD_POINTS];
        proj[i] = r.rate[C_PROJECT_POINTS];
        run_result_free(&r);
    }
    printf("  add_points %.3g %.3g %.3g %.3g, project_points %.3g %.3g %.3g %.3g /s/proc\n",
           add[0], add[1], add[2], add[3], proj[0], proj[1], proj[2], proj[3]);
    assert_true(add[3] < 0.8 * add[0]);
    assert_true(add[1] > add[2] && add[2] > add[3]);
    for (int i = 1; i < 4; i++)
        assert_true(fabs(proj[i] / proj[0] - 1) < 0.15);
}

static uint64_t misses(const run_result *r)
{
    uint64_t n = 0;
    for (int v = 0; v < r->nvcpus; v++) {
        n += r->vcpu[v].local_misses;
        for (int h = 0; h < 4; h++)
            n += r->vcpu[v].remote_misses[h];
    }
    return n;
}

/* Frameless rendering's random pixel order destroys the coherence of the
 * rays (the seed, section 5.3): through the scene-data proxy it misses
 * the cache far more often per sample than rtrt's tiles, and gets fewer
 * samples per second per processor. Also a regression test: with the
 * memory model the display once paid for every pixel message and its rate
 * fell with the renderer count; it must stay at its 30 frames/s. */
static void frameless_loses_coherence_and_display_keeps_its_rate(void **state)
{
    (void)state;
    run_result rt, fl, many;
    char *a[] = {"vcpus=4", "width=128", "height=128", "duration=0.5", "method=rtrt"};
    run(&rt, a, 5);
    a[4] = "method=frameless";
    run(&fl, a, 5);
    double rt_mps = (double)misses(&rt) / (double)rt.events[C_TRACE_RAYS];
    double fl_mps = (double)misses(&fl) / (double)fl.events[C_TRACE_RAYS];
    printf("  misses per sample: rtrt %.3f, frameless %.3f; samples/s/proc %.0f, %.0f\n",
           rt_mps, fl_mps, rt.rate[C_TRACE_RAYS], fl.rate[C_TRACE_RAYS]);
    assert_true(fl_mps > 3 * rt_mps);
    assert_true(fl.rate[C_TRACE_RAYS] < rt.rate[C_TRACE_RAYS]);
    run_result_free(&rt);
    run_result_free(&fl);
    /* a renderer's pixel output per virtual second does not depend on the
     * image size: 63 renderers load the display most at any size */
    char m64[PATH_MAX + 16], real[PATH_MAX];
    assert_non_null(realpath("configs/machines/origin3800-64.ini", real));
    snprintf(m64, sizeof m64, "machine=%s", real);
    char *b[] = {"vcpus=63", "width=64", "height=64", "tile_size=8", "duration=0.4", m64};
    run(&many, b, 6);
    printf("  display at 63 renderers: %.2f frames/s\n", many.display_fps);
    assert_true(fabs(many.display_fps - 30.0) < 1.5);
    run_result_free(&many);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(deterministic_for_any_host_threads),
        cmocka_unit_test(idle_components_have_rate_zero),
        cmocka_unit_test(paper_findings),
        cmocka_unit_test(memory_findings),
        cmocka_unit_test(frameless_loses_coherence_and_display_keeps_its_rate),
    };
    /* Under ThreadSanitizer (about 15x slower) only the threaded
     * determinism runs: the findings are single numbers that the plain and
     * ASan passes already check. */
    if (getenv("RCSIM_TSAN_PASS"))
        cmocka_set_test_filter("deterministic_for_any_host_threads");
    return cmocka_run_group_tests(tests, setup, teardown);
}
