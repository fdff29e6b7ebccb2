/* test_stress.c - the engine at 64 vCPUs (63 renderers and the display on
 * origin3800-64), host_threads 1 and 2, both sync modes and both tile
 * schedulers, each case repeated: every repeat must give the same results
 * bit for bit, and none may hang. A watchdog thread ends the program with
 * a message if virtual time stops advancing, so a deadlock fails CI
 * instead of stalling it. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <cmocka.h>

#include <limits.h>
#include <pthread.h>
#include <stdlib.h>
#include <unistd.h>

#include "helpers.h"
#include "run.h"
#include "sim.h"

/* Longer than any gap between two scheduling grants of a healthy run,
 * even under ThreadSanitizer on a loaded 2-core host. */
#define STALL_SECONDS 120

static scene teapot;
static char config_path[300];
static const char *current_case = "setup";

static void *watchdog(void *arg)
{
    (void)arg;
    uint64_t runs, cycles, last_runs = UINT64_MAX, last_cycles = UINT64_MAX;
    int still = 0;
    for (;;) {
        sleep(1);
        sim_progress(&runs, &cycles);
        if (runs != last_runs || cycles != last_cycles) {
            last_runs = runs, last_cycles = cycles, still = 0;
            continue;
        }
        if (++still >= STALL_SECONDS) {
            fprintf(stderr, "watchdog: virtual time has not advanced for %d s (case %s, "
                            "run %llu, clock %llu cycles): the engine is stuck\n",
                    STALL_SECONDS, current_case, (unsigned long long)runs,
                    (unsigned long long)cycles);
            _exit(3);
        }
    }
    return NULL;
}

static int setup(void **state)
{
    (void)state;
    char machine[PATH_MAX];
    if (!realpath("configs/machines/origin3800-64.ini", machine))
        return -1;
    /* the teapot, still for 0.2 s and then turning, so that a short run
     * has both still visits and points crossing tiles */
    char scene_path[300];
    snprintf(scene_path, sizeof scene_path, "%s",
             write_text("fast-teapot.ini",
                        "[scene]\nname = teapot\n[bezier]\n"
                        "patch_file = /usr/share/doc/povray/examples/advanced/teapot/teapot.inc\n"
                        "patch_count = 32\nmaterial = teapot\n"
                        "[material teapot]\ndiffuse = 0.75 0.32 0.18\n"
                        "[light key]\nposition = 6 -8 10\ncolor = 1 1 1\n"
                        "[camera]\nup = 0 0 1\n"
                        "key0 = 0.0  7.0 -5.0 4.5  0.2 0.0 1.4  35\n"
                        "key1 = 0.2  7.0 -5.0 4.5  0.2 0.0 1.4  35\n"
                        "key2 = 1.2  8.4  1.0 4.0  0.2 0.0 1.4  35\n"));
    char text[4 * PATH_MAX];
    /* 64 tiles of 16x16 for 63 renderers */
    snprintf(text, sizeof text,
             "[run]\nscene = %s\nmethod = parallel_rc\nvcpus = 63\nwidth = 128\n"
             "height = 128\ntile_size = 16\nmachine = %s\nduration = 0.3\nquantum = 20000\n"
             "[display]\nframe_interval = 0.1\n",
             scene_path, machine);
    snprintf(config_path, sizeof config_path, "%s", write_text("stress.ini", text));
    pthread_t t;
    if (pthread_create(&t, NULL, watchdog, NULL) != 0)
        return -1;
    pthread_detach(t);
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
        fail_msg("%s: %s", current_case, err.msg);
}

static void assert_same(const run_result *a, const run_result *b, size_t npix)
{
    assert_memory_equal(a->events, b->events, sizeof a->events);
    assert_memory_equal(a->seconds, b->seconds, sizeof a->seconds);
    assert_true(a->elapsed == b->elapsed && a->samples_per_s == b->samples_per_s &&
                a->points_per_s == b->points_per_s && a->display_fps == b->display_fps &&
                a->load_imbalance == b->load_imbalance &&
                a->longest_tile_wait == b->longest_tile_wait);
    assert_int_equal(a->traced, b->traced);
    assert_int_equal(a->held, b->held);
    assert_memory_equal(a->evicted, b->evicted, sizeof a->evicted);
    /* every per-vCPU counter, not a sample of them */
    assert_int_equal(a->nvcpus, b->nvcpus);
    assert_memory_equal(a->vcpu, b->vcpu, (size_t)a->nvcpus * sizeof *a->vcpu);
    assert_int_equal(a->nmachine_stats, b->nmachine_stats);
    assert_memory_equal(a->machine_stats, b->machine_stats,
                        (size_t)a->nvcpus * (size_t)a->nmachine_stats * sizeof *a->machine_stats);
    assert_int_equal(a->nframes, b->nframes);
    for (int i = 0; i < a->nframes; i++)
        assert_true(a->frames[i].time == b->frames[i].time &&
                    a->frames[i].rmse == b->frames[i].rmse);
    assert_memory_equal(a->last_frame, b->last_frame, npix * 3 * sizeof(float));
}

/* Each case: one run on one host thread, then a repeat on two (the same
 * results whatever the threads' timing: a second repeat on two found
 * nothing the first did not, and cost a fifth of make test's plain pass). */
static void sixty_four_vcpus_repeat_exactly(void **state)
{
    (void)state;
    const char *scheds[] = {"scheduling=static", "scheduling=dynamic"};
    const char *syncs[] = {"sync=exact", "sync=quantum"};
    /* the sanitizer builds are several times slower: only the case with
     * the most freedom (a global tile list, quantum sync) */
    char name[64];
    for (int s = 0; s < 2; s++)
        for (int y = 0; y < 2; y++) {
            if (UNDER_SANITIZER && (s != 1 || y != 1))
                continue;
            snprintf(name, sizeof name, "%s %s", scheds[s], syncs[y]);
            current_case = name;
            char *sets[] = {(char *)scheds[s], (char *)syncs[y], "host_threads=1"};
            run_result first;
            run(&first, sets, 3);
            assert_int_equal(first.nvcpus, 64);
            assert_true(first.elapsed >= 0.3);
            assert_true(first.events[C_ADD_POINTS] > 0 && first.frames_shown > 0);
            sets[2] = "host_threads=2";
            run_result again;
            run(&again, sets, 3);
            assert_same(&first, &again, 128 * 128);
            run_result_free(&again);
            run_result_free(&first);
        }
}

#if !UNDER_SANITIZER
/* 255 renderers and the display on origin3800-256 (issue 17), 256 tiles
 * of 8x8, 0.08 s of the turn from 0.06 s after it begins: the same
 * results on one host thread and on two. Locality scheduling with pinned
 * pages, so that lists run dry and renderers rob other nodes; the plain
 * pass only (the sanitizer passes run the same engine at 64 vCPUs above). */
static void two_hundred_fifty_five_renderers_on_one_and_two_threads(void **state)
{
    (void)state;
    char machine[PATH_MAX + 16], real[PATH_MAX];
    assert_non_null(realpath("configs/machines/origin3800-256.ini", real));
    snprintf(machine, sizeof machine, "machine=%s", real);
    current_case = "255 renderers";
    char *sets[] = {machine,          "vcpus=255",           "tile_size=8",
                    "path_start=0.26", "duration=0.08",       "scheduling=locality",
                    "placement=pinned", "host_threads=1"};
    run_result one, two;
    run(&one, sets, 8);
    assert_int_equal(one.nvcpus, 256);
    assert_true(one.elapsed >= 0.08 && one.frames_shown > 0);
    assert_true(one.events[C_ADD_POINTS] > 0 && one.events[C_TRACE_RAYS] > 0);
    sets[7] = "host_threads=2";
    run(&two, sets, 8);
    assert_same(&one, &two, 128 * 128);
    printf("  255 renderers: host %.1f s on 1 thread, %.1f s on 2\n", one.host_seconds,
           two.host_seconds);
    run_result_free(&one);
    run_result_free(&two);
}
#endif

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(sixty_four_vcpus_repeat_exactly),
#if !UNDER_SANITIZER
        cmocka_unit_test(two_hundred_fifty_five_renderers_on_one_and_two_threads),
#endif
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
