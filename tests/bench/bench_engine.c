/* bench_engine.c - what simulation costs on the host, and what lax sync
 * buys and loses.
 *
 * overhead_1vcpu: host seconds per tile visit, simulated / native, the
 *   parallel render cache with 1 renderer on the teapot (128x128, still
 *   camera). Target <= 2. This and the next: the median of 7 rounds.
 * scaling_64_over_1: host seconds per tile visit, simulated, 63 renderers
 *   (64 vCPUs on origin3800-64) / 1 renderer. Target <= 1.5.
 * scaling_511_over_31: the same, 511 renderers on origin3800-512 over 31 on
 *   origin3800-32, about two 8x8 tiles a renderer each; the median of 7
 *   pairs, the 31-renderer side of each repeated 16 times around the
 *   511-renderer run (see below).
 *   Target <= 1.3.
 * quantum_*: every metric's relative error in quantum sync against exact,
 *   at several quanta, beside the host seconds each took (8 renderers,
 *   128x128, 2 s of the path: still, then turning).
 * engine_speedup_N_threads: host seconds of a simulated run on 1 host
 *   thread over the same run on N (N = 2, 4, 8, ... up to the host's
 *   cores), 255 renderers on origin3800-256 (the teapot at 256x256, 8x8
 *   tiles, 0.05 s), exact sync and quantum sync at 10^5 cycles; the
 *   median of 7 pairs, each pair's two runs in turns (which goes first
 *   alternates). Target: 1.8 at N = 2. The two runs' results must be the
 *   same, bit for bit. */
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "bench.h"
#include "run.h"

static char bench_cfg[] = "/tmp/rcsim-bench-engine.ini";

static int write_config(void)
{
    char scene_path[PATH_MAX], m32[PATH_MAX], text[4 * PATH_MAX];
    if (!realpath("configs/scenes/teapot.ini", scene_path) ||
        !realpath("configs/machines/origin3800-32.ini", m32))
        return -1;
    snprintf(text, sizeof text,
             "[run]\nscene = %s\nmethod = parallel_rc\nvcpus = 1\nwidth = 128\nheight = 128\n"
             "tile_size = 32\nmachine = %s\nduration = 0.9\n[display]\nframe_interval = 1000\n",
             scene_path, m32);
    FILE *f = fopen(bench_cfg, "w");
    if (!f)
        return -1;
    fputs(text, f);
    return fclose(f);
}

static int run(scene *s, int native, char **sets, int nsets, run_result *r)
{
    run_config rc;
    rc_err err;
    if (run_config_load(bench_cfg, sets, nsets, &rc, &err) ||
        run_execute(&rc, s, native, NULL, r, &err)) {
        fprintf(stderr, "bench: %s\n", err.msg);
        return -1;
    }
    return 0;
}

/* A run's tile visits (each clears its tile once), at least 1. */
static double visits_of(const run_result *r)
{
    return (double)(r->events[C_CLEAR_TILE] ? r->events[C_CLEAR_TILE] : 1);
}

static double per_visit(const run_result *r) { return r->host_seconds / visits_of(r); }

/* Runs sets n times, adding their host seconds and tile visits. */
static int repeat(scene *s, char **sets, int nsets, int n, double *seconds, double *visits)
{
    for (int k = 0; k < n; k++) {
        run_result r;
        if (run(s, 0, sets, nsets, &r))
            return -1;
        *seconds += r.host_seconds;
        *visits += visits_of(&r);
        run_result_free(&r);
    }
    return 0;
}

static double rel(double a, double b) { return b != 0 ? fabs(a - b) / fabs(b) : fabs(a); }

int main(void)
{
    char path[PATH_MAX];
    scene s;
    rc_err err;
    if (write_config() || !realpath("configs/scenes/teapot.ini", path) ||
        scene_load(path, &s, &err)) {
        fprintf(stderr, "bench: set-up failed\n");
        return 1;
    }
    char *one[] = {"vcpus=1"};
    char m64[PATH_MAX], m64set[PATH_MAX + 16];
    if (!realpath("configs/machines/origin3800-64.ini", m64))
        return 1;
    snprintf(m64set, sizeof m64set, "machine=%s", m64);
    char *many[] = {"vcpus=63", m64set};
    /* The 1-renderer runs take about 0.1 s, so one pair of them moved
     * these ratios by a third from run to run: each figure is the median
     * of ROUNDS rounds of the three runs back to back. */
    enum { ROUNDS = 7 };
    double over[ROUNDS], scale[ROUNDS], h1[ROUNDS], h64[ROUNDS];
    for (int i = 0; i < ROUNDS; i++) {
        run_result nat, sim1, sim64;
        if (run(&s, 1, one, 1, &nat) || run(&s, 0, one, 1, &sim1) || run(&s, 0, many, 2, &sim64))
            return 1;
        over[i] = per_visit(&sim1) / per_visit(&nat);
        scale[i] = per_visit(&sim64) / per_visit(&sim1);
        h1[i] = sim1.host_seconds;
        h64[i] = sim64.host_seconds;
        run_result_free(&nat);
        run_result_free(&sim1);
        run_result_free(&sim64);
    }
    const double mover = bench_median(over, ROUNDS), mscale = bench_median(scale, ROUNDS);
    printf("bench: overhead_1vcpu %.3f x (median of %d rounds, %.3f to %.3f)\n", mover, ROUNDS,
           over[0], over[ROUNDS - 1]);
    printf("bench: scaling_64_over_1 %.3f x (median of %d rounds, %.3f to %.3f)\n", mscale,
           ROUNDS, scale[0], scale[ROUNDS - 1]);
    printf("bench: sim_host_seconds_1vcpu %.3f s (median)\n", bench_median(h1, ROUNDS));
    printf("bench: sim_host_seconds_64vcpu %.3f s (median)\n", bench_median(h64, ROUNDS));

    /* The engine at the Origin's full size: 511 renderers on
     * origin3800-512 against 31 on origin3800-32, about two 8x8 tiles a
     * renderer (256x256 and 64x64), host seconds per tile visit. */
    char m512[PATH_MAX], m512set[PATH_MAX + 16];
    if (!realpath("configs/machines/origin3800-512.ini", m512))
        return 1;
    snprintf(m512set, sizeof m512set, "machine=%s", m512);
    char *r31[] = {"vcpus=31", "width=64", "height=64", "tile_size=8", "duration=0.1"};
    char *r511[] = {"vcpus=511", "width=256", "height=256", "tile_size=8", "duration=0.1", m512set};
    /* This host's speed drifts by half from one second to the next, in
     * spells of seconds. So each pair is the 511-renderer run (about 5 to
     * 10 s) between two halves of R31 repetitions of the 31-renderer one
     * (about as long in all), host seconds per visit over all the
     * repetitions: both sides of a ratio then see about the same spells,
     * and a drift that is steady over the pair cancels. The figure is the
     * median of PAIRS such ratios. */
    enum { PAIRS = 7, R31 = 16 };
    double ratio[PAIRS], h31[PAIRS], h511[PAIRS];
    for (int i = 0; i < PAIRS; i++) {
        double s31 = 0, v31 = 0;
        run_result s511;
        if (repeat(&s, r31, 5, R31 / 2, &s31, &v31) || run(&s, 0, r511, 6, &s511) ||
            repeat(&s, r31, 5, R31 - R31 / 2, &s31, &v31))
            return 1;
        ratio[i] = per_visit(&s511) / (s31 / v31);
        h31[i] = s31 / R31;
        h511[i] = s511.host_seconds;
        run_result_free(&s511);
    }
    const double mratio = bench_median(ratio, PAIRS); /* sorted: ends are the range */
    printf("bench: scaling_511_over_31 %.3f x (target <= 1.3; median of %d pairs, %.3f to %.3f)\n",
           mratio, PAIRS, ratio[0], ratio[PAIRS - 1]);
    printf("bench: sim_host_seconds_31 %.3f s (median of the pairs' means)\n",
           bench_median(h31, PAIRS));
    printf("bench: sim_host_seconds_511 %.3f s (median)\n", bench_median(h511, PAIRS));

    /* the engine on host cores: the same run on 1 and on N host threads */
    char m256[PATH_MAX], m256set[PATH_MAX + 16];
    if (!realpath("configs/machines/origin3800-256.ini", m256))
        return 1;
    snprintf(m256set, sizeof m256set, "machine=%s", m256);
    long cores = sysconf(_SC_NPROCESSORS_ONLN);
    const char *syncs[][2] = {{"sync=exact", "quantum=1"}, {"sync=quantum", "quantum=100000"}};
    const char *sync_suffix[] = {"", "_quantum_1e5"};
    for (int q = 0; q < 2; q++)
        for (long nt = 2; nt <= cores; nt *= 2) {
            enum { SPEEDUP_PAIRS = 7 };
            double sp[SPEEDUP_PAIRS];
            char threads[32];
            snprintf(threads, sizeof threads, "host_threads=%ld", nt);
            char *one_t[] = {"vcpus=255", "width=256", "height=256", "tile_size=8",
                             "duration=0.05", m256set, (char *)syncs[q][0], (char *)syncs[q][1],
                             "host_threads=1"};
            char *n_t[] = {"vcpus=255", "width=256", "height=256", "tile_size=8",
                           "duration=0.05", m256set, (char *)syncs[q][0], (char *)syncs[q][1],
                           threads};
            for (int i = 0; i < SPEEDUP_PAIRS; i++) {
                run_result a, b;
                int first_one = i % 2 == 0;
                if (run(&s, 0, first_one ? one_t : n_t, 9, first_one ? &a : &b) ||
                    run(&s, 0, first_one ? n_t : one_t, 9, first_one ? &b : &a))
                    return 1;
                if (a.samples_per_s != b.samples_per_s || a.points_per_s != b.points_per_s)
                    fprintf(stderr, "bench: %ld host threads changed a result\n", nt);
                sp[i] = a.host_seconds / b.host_seconds;
                run_result_free(&a);
                run_result_free(&b);
            }
            double msp = bench_median(sp, SPEEDUP_PAIRS);
            printf("bench: engine_speedup_%ld_threads%s %.3f x (%smedian of %d pairs, %.3f to "
                   "%.3f)\n",
                   nt, sync_suffix[q], msp, nt == 2 && q == 0 ? "target >= 1.8; " : "",
                   SPEEDUP_PAIRS, sp[0], sp[SPEEDUP_PAIRS - 1]);
        }

    /* exact against quantum */
    char *base[] = {"vcpus=8", "duration=2.0", "sync=exact", "quantum=1"};
    run_result ex;
    if (run(&s, 0, base, 4, &ex))
        return 1;
    printf("bench: quantum_exact_host_seconds %.3f s\n", ex.host_seconds);
    const char *quanta[] = {"1000", "10000", "100000", "1000000"};
    for (int q = 0; q < 4; q++) {
        char qs[32];
        snprintf(qs, sizeof qs, "quantum=%s", quanta[q]);
        char *set[] = {"vcpus=8", "duration=2.0", "sync=quantum", qs};
        run_result r;
        if (run(&s, 0, set, 4, &r))
            return 1;
        double worst = 0;
        for (int c = 0; c < C_COUNT; c++)
            if (ex.rate[c] > 0)
                worst = fmax(worst, rel(r.rate[c], ex.rate[c]));
        printf("bench: quantum_%s_host_seconds %.3f s\n", quanta[q], r.host_seconds);
        printf("bench: quantum_%s_err_samples_per_s %.5f rel\n", quanta[q],
               rel(r.samples_per_s, ex.samples_per_s));
        printf("bench: quantum_%s_err_points_per_s %.5f rel\n", quanta[q],
               rel(r.points_per_s, ex.points_per_s));
        printf("bench: quantum_%s_err_display_fps %.5f rel\n", quanta[q],
               rel(r.display_fps, ex.display_fps));
        printf("bench: quantum_%s_err_add_points_rate %.5f rel\n", quanta[q],
               rel(r.rate[C_ADD_POINTS], ex.rate[C_ADD_POINTS]));
        printf("bench: quantum_%s_err_worst_component_rate %.5f rel\n", quanta[q], worst);
        run_result_free(&r);
    }
    run_result_free(&ex);
    scene_free(&s);
    remove(bench_cfg);
    return 0;
}
