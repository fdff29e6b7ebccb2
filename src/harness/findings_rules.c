/* findings_rules.c - the seed's findings, each a rule over the runs of
 * the experiments it names (findings_all), read with findings_query.c.
 *
 * The runs of an experiment are found by what varies in it (scene,
 * method, renderers, duration), never by absolute sizes, so `make
 * findings SCALE=0.25` checks the same rules on smaller images. */
#include "findings_internal.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

static int components_scale(sqlite3 *db, numbers *n)
{
    static const char *const comps[] = {"project_points", "depth_test", "trace_rays"};
    int most = fq_most_above(db, n, "fig4", "teapot", "parallel_rc", 1), ok = 1;
    for (int i = 0; i < 3; i++) {
        double one = fq_need(n, fq_rate(db, (sel){"fig4", "teapot", "parallel_rc", 1, 0, 0, NULL},
                                  comps[i]));
        double many = fq_need(n, fq_rate(db, (sel){"fig4", "teapot", "parallel_rc", most, 0, 0, NULL},
                                   comps[i]));
        double x = fq_ratio(n, many, one);
        fq_say(n, "%s%s %.3g at 1, %.3g at %d (x%.2f)", i ? "; " : "", comps[i], one, many, most, x);
        ok &= x >= 0.8 && x <= 1.25;
    }
    return fq_verdict(n, ok);
}

/* One component's rate at the most renderers against 1 renderer. */
static double fig4_ratio(sqlite3 *db, numbers *n, const char *comp)
{
    int most = fq_most_above(db, n, "fig4", "teapot", "parallel_rc", 1);
    double one = fq_need(n, fq_rate(db, (sel){"fig4", "teapot", "parallel_rc", 1, 0, 0, NULL}, comp));
    double many = fq_need(n, fq_rate(db, (sel){"fig4", "teapot", "parallel_rc", most, 0, 0, NULL}, comp));
    double x = fq_ratio(n, many, one);
    fq_say(n, "%s %.3g at 1, %.3g at %d (x%.2f)", comp, one, many, most, x);
    return x;
}

static int clear_tile_superlinear(sqlite3 *db, numbers *n)
{
    return fq_verdict(n, fig4_ratio(db, n, "clear_tile") > 1.05);
}

static int add_points_sublinear(sqlite3 *db, numbers *n)
{
    return fq_verdict(n, fig4_ratio(db, n, "add_points") < 0.95);
}

static int larger_tiles_cheaper(sqlite3 *db, numbers *n)
{
    int ok = 1;
    static const char *const comps[] = {"add_points", "clear_tile"};
    for (int i = 0; i < 2; i++) {
        const char *sql = "SELECT c.events_per_s_per_proc FROM runs r JOIN components c ON "
                          "c.run_id = r.id WHERE r.experiment = 'fig6' AND r.status = 'done' "
                          "AND c.component = %Q AND r.tile_size = %d ORDER BY r.id DESC LIMIT 1";
        double small = fq_need(n, fq_q(db, sql, comps[i], 8)), mid = fq_need(n, fq_q(db, sql, comps[i], 32));
        fq_say(n, "%s%s %.3g at 8x8, %.3g at 32x32 (x%.2f)", i ? "; " : "", comps[i], small, mid,
            fq_ratio(n, mid, small));
        ok &= mid > small;
    }
    return fq_verdict(n, ok);
}

/* Trace share at 31 renderers in the findings experiment: the still span
 * (duration 1) and the whole path (3). */
static void shares(sqlite3 *db, numbers *n, const char *scene, double *still, double *whole)
{
    int most = fq_most_vcpus(db, "findings", scene, "parallel_rc");
    *still = fq_need(n, fq_trace_share(db, fq_run_id(db, (sel){"findings", scene, "parallel_rc", most, 0,
                                                      1.0, NULL})));
    *whole = fq_need(n, fq_trace_share(db, fq_run_id(db, (sel){"findings", scene, "parallel_rc", most, 0,
                                                      3.0, NULL})));
    fq_say(n, "%s, %d renderers: trace_rays %.1f%% of component time over the still first "
           "second, %.1f%% over the 3 s path",
        scene, most, 100 * *still, 100 * *whole);
}

static int teapot_reprojection_bound(sqlite3 *db, numbers *n)
{
    double still, whole;
    shares(db, n, "teapot", &still, &whole);
    return fq_verdict(n, still < 0.5 && whole < 0.5);
}

static int room_trace_bound(sqlite3 *db, numbers *n)
{
    double still, whole;
    shares(db, n, "room", &still, &whole);
    fq_say(n, " (while the camera moves nothing is traced, so the path's share is that of its "
           "still part)");
    return fq_verdict(n, still > 0.5);
}

static int no_rays_while_moving(sqlite3 *db, numbers *n)
{
    static const char *const scenes[] = {"teapot", "room"};
    int ok = 1;
    for (int i = 0; i < 2; i++) {
        int most = fq_most_vcpus(db, "findings", scenes[i], "parallel_rc");
        double at[3];
        const double dur[3] = {1.0, 1.1, 3.0};
        for (int k = 0; k < 3; k++)
            at[k] = fq_need(n, fq_column(db, fq_run_id(db, (sel){"findings", scenes[i], "parallel_rc",
                                                         most, 0, dur[k], NULL}),
                                   "points_traced"));
        double growth = fq_ratio(n, at[2], at[1]) - 1, lag = fq_ratio(n, at[1], at[0]) - 1;
        fq_say(n, "%s%s: traced %.0f by 1.0 s, %.0f by 1.1 s, %.0f by 3.0 s (+%.2f%% while "
               "moving; +%.1f%% in the display's first frame of motion)",
            i ? "; " : "", scenes[i], at[0], at[1], at[2], 100 * growth, 100 * lag);
        ok &= growth < 0.01;
    }
    return fq_verdict(n, ok);
}

static int ray_budget(sqlite3 *db, numbers *n)
{
    static const char *const scenes[] = {"teapot", "room"};
    int ok = 1;
    for (int i = 0; i < 2; i++) {
        long id = fq_run_id(db, (sel){"findings", scenes[i], "parallel_rc",
                                   fq_most_vcpus(db, "findings", scenes[i], "parallel_rc"), 0, 1.0,
                                   NULL});
        double rays = fq_need(n, fq_component(db, id, "events", "trace_rays"));
        double pixels = fq_need(n, fq_component(db, id, "events", "depth_test"));
        double share = fq_ratio(n, rays, pixels);
        fq_say(n, "%s%s: %.2f%% of depth-tested pixels traced over the still span", i ? "; " : "",
            scenes[i], 100 * share);
        ok &= share >= 0.01 && share <= 0.10;
    }
    return fq_verdict(n, ok);
}

static double samples(sqlite3 *db, const char *exp, const char *scene, const char *method,
                      int vcpus)
{
    return fq_column(db, fq_run_id(db, (sel){exp, scene, method, vcpus, 0, 0, NULL}), "samples_per_s");
}

/* rtrt > parallel_rc and rtrt > frameless (ok_rtrt), parallel_rc >
 * frameless (ok_prc), in fig7 and fig8 at 8, 16 and 31 renderers. */
static void method_order(sqlite3 *db, numbers *n, int *ok_rtrt, int *ok_prc)
{
    static const char *const exps[2] = {"fig7", "fig8"}, *const scenes[2] = {"teapot", "room"};
    static const int counts[3] = {8, 16, 31};
    *ok_rtrt = *ok_prc = 1;
    for (int e = 0; e < 2; e++)
        for (int k = 0; k < 3; k++) {
            double rt = fq_need(n, samples(db, exps[e], scenes[e], "rtrt", counts[k]));
            double prc = fq_need(n, samples(db, exps[e], scenes[e], "parallel_rc", counts[k]));
            double fl = fq_need(n, samples(db, exps[e], scenes[e], "frameless", counts[k]));
            fq_say(n, "%s%s %d: rtrt %.3g, parallel_rc %.3g, frameless %.3g", e || k ? "; " : "",
                scenes[e], counts[k], rt, prc, fl);
            *ok_rtrt &= rt > prc && rt > fl;
            *ok_prc &= prc > fl;
        }
}

static int rtrt_most_samples(sqlite3 *db, numbers *n)
{
    int ok_rtrt, ok_prc;
    method_order(db, n, &ok_rtrt, &ok_prc);
    return fq_verdict(n, ok_rtrt);
}

static int parallel_rc_beats_frameless(sqlite3 *db, numbers *n)
{
    int ok_rtrt, ok_prc;
    method_order(db, n, &ok_rtrt, &ok_prc);
    return fq_verdict(n, ok_prc);
}

static int serial_rc_reprojection_flat(sqlite3 *db, numbers *n)
{
    int most = fq_most_above(db, n, "fig7", "teapot", "serial_rc", 4);
    static const char *const methods[] = {"serial_rc", "parallel_rc"};
    double growth[2];
    for (int i = 0; i < 2; i++) {
        double few = fq_need(n, fq_column(db, fq_run_id(db, (sel){"fig7", "teapot", methods[i], 4, 0, 0,
                                                          NULL}),
                                    "points_per_s"));
        double many = fq_need(n, fq_column(db, fq_run_id(db, (sel){"fig7", "teapot", methods[i], most, 0,
                                                           0, NULL}),
                                     "points_per_s"));
        growth[i] = fq_ratio(n, many, few);
        fq_say(n, "%s%s points reprojected/s %.3g at 4, %.3g at %d (x%.2f)", i ? "; " : "",
            methods[i], few, many, most, growth[i]);
    }
    return fq_verdict(n, growth[0] < 1.3 && growth[1] > 3);
}

static int serial_rc_simple_scenes(sqlite3 *db, numbers *n)
{
    static const char *const exps[2] = {"fig7", "fig8"}, *const scenes[2] = {"teapot", "room"};
    double x[2];
    for (int e = 0; e < 2; e++) {
        int most = fq_most_vcpus(db, exps[e], scenes[e], "serial_rc");
        double s = fq_need(n, samples(db, exps[e], scenes[e], "serial_rc", most));
        double p = fq_need(n, samples(db, exps[e], scenes[e], "parallel_rc", most));
        x[e] = fq_ratio(n, s, p);
        fq_say(n, "%s%s %d: serial_rc %.3g samples/s, parallel_rc %.3g (x%.2f)", e ? "; " : "",
            scenes[e], most, s, p, x[e]);
    }
    return fq_verdict(n, x[0] < 0.5 && x[1] >= 0.7);
}

static int display_rate_constant(sqlite3 *db, numbers *n)
{
    double lo = fq_need(n, fq_q(db, "SELECT min(display_fps) FROM runs WHERE experiment IN ('fig4', "
                              "'fig5', 'fig7', 'fig8') AND method = 'parallel_rc' AND status = "
                              "'done'"));
    double hi = fq_need(n, fq_q(db, "SELECT max(display_fps) FROM runs WHERE experiment IN ('fig4', "
                              "'fig5', 'fig7', 'fig8') AND method = 'parallel_rc' AND status = "
                              "'done'"));
    fq_say(n, "parallel_rc display %.2f to %.2f frames/s over every run of fig4, fig5, fig7 and "
           "fig8",
        lo, hi);
    return fq_verdict(n, lo >= 0.95 * hi);
}

static int smooth_motion_from_4(sqlite3 *db, numbers *n)
{
    static const char *const scenes[] = {"teapot", "room"};
    int ok = 1;
    for (int i = 0; i < 2; i++) {
        long a = fq_run_id(db, (sel){"findings", scenes[i], "parallel_rc", 4, 0, 1.1, NULL});
        long b = fq_run_id(db, (sel){"findings", scenes[i], "parallel_rc", 4, 0, 3.0, NULL});
        /* clear_tile counts every pixel of every visit: per pixel and
         * displayed frame it is the visits a tile gets per frame */
        double pa = fq_need(n, fq_component(db, a, "events", "clear_tile"));
        double pb = fq_need(n, fq_component(db, b, "events", "clear_tile"));
        double px = fq_need(n, fq_column(db, b, "width * height")), fps = fq_need(n, fq_column(db, b, "display_fps"));
        double per_frame = fq_ratio(n, (pb - pa) / 1.9, fps * px);
        fq_say(n, "%s%s, 4 renderers: each tile reprojected %.2f times a displayed frame while "
               "moving",
            i ? "; " : "", scenes[i], per_frame);
        ok &= per_frame >= 1;
    }
    return fq_verdict(n, ok);
}

/* Seconds after the stop at 3 s until the image comes within 3 dB of the
 * PSNR the most renderers reach by the end of the still span (its last
 * frame): the same goal for every renderer count; NaN if not reached. */
static double recovery(sqlite3 *db, const char *scene, int vcpus, double *goal)
{
    long best = fq_run_id(db, (sel){"recovery", scene, "parallel_rc",
                                 fq_most_vcpus(db, "recovery", scene, "parallel_rc"), 0, 0, NULL});
    long id = fq_run_id(db, (sel){"recovery", scene, "parallel_rc", vcpus, 0, 0, NULL});
    if (id < 0 || best < 0)
        return NAN;
    *goal = fq_q(db, "SELECT psnr FROM frames WHERE run_id = %ld ORDER BY virtual_time DESC LIMIT 1",
              best) - 3.0;
    double t = fq_q(db, "SELECT min(virtual_time) FROM frames WHERE run_id = %ld AND "
                     "virtual_time >= 3.0 - 1e-9 AND psnr >= %.17g",
                 id, *goal);
    return t - 3.0;
}

static int convergence_linear(sqlite3 *db, numbers *n)
{
    static const char *const scenes[] = {"teapot", "room"};
    int ok = 1;
    for (int i = 0; i < 2; i++) {
        double goal = NAN;
        double few = recovery(db, scenes[i], 4, &goal), many = recovery(db, scenes[i], 16, &goal);
        fq_need(n, goal);
        fq_need(n, many);
        if (isnan(few)) {
            /* not reached by the last frame: the time is at least that */
            double last = fq_q(db, "SELECT max(virtual_time) FROM frames WHERE run_id = %ld",
                            fq_run_id(db, (sel){"recovery", scenes[i], "parallel_rc", 4, 0, 0, NULL}));
            few = fq_need(n, last) - 3.0;
            fq_say(n, "%s%s: %.1f dB not reached with 4 renderers by %.2f s after the stop, "
                   "after %.2f s with 16 (x%.1f or more; linear is 4)",
                i ? "; " : "", scenes[i], goal, few, many, fq_ratio(n, few, many));
        } else {
            fq_say(n, "%s%s: %.1f dB after %.2f s with 4 renderers, %.2f s with 16 (x%.1f; linear "
                   "is 4)",
                i ? "; " : "", scenes[i], goal, few, many, fq_ratio(n, few, many));
        }
        ok &= fq_ratio(n, few, many) >= 2;
    }
    return fq_verdict(n, ok);
}

static long sched_run(sqlite3 *db, const char *sched, const char *placement, const char *mig)
{
    char extra[256];
    snprintf(extra, sizeof extra, "scheduling = '%s' AND placement = '%s' AND migration = '%s'",
             sched, placement, mig);
    return fq_run_id(db, (sel){"sched", "teapot", "parallel_rc",
                            fq_most_vcpus(db, "sched", "teapot", "parallel_rc"), 0, 0, extra});
}

static int static_beats_dynamic(sqlite3 *db, numbers *n)
{
    long st = sched_run(db, "static", "first_touch", "off");
    long dy = sched_run(db, "dynamic", "first_touch", "off");
    double ss = fq_need(n, fq_column(db, st, "samples_per_s")), sd = fq_need(n, fq_column(db, dy, "samples_per_s"));
    double rs = fq_need(n, fq_remote_share(db, st)), rd = fq_need(n, fq_remote_share(db, dy));
    fq_say(n, "first touch: static %.3g samples/s, %.1f%% remote misses; dynamic %.3g, %.1f%%", ss,
        100 * rs, sd, 100 * rd);
    return fq_verdict(n, ss >= sd && rs < rd);
}

static int pinned_beats_default(sqlite3 *db, numbers *n)
{
    double rp = fq_need(n, fq_remote_share(db, sched_run(db, "static", "pinned", "off")));
    double rf = fq_need(n, fq_remote_share(db, sched_run(db, "static", "first_touch", "off")));
    double rr = fq_need(n, fq_remote_share(db, sched_run(db, "static", "round_robin", "off")));
    fq_say(n, "static tiles: remote share of misses %.1f%% pinned, %.1f%% first touch, %.1f%% "
           "round robin",
        100 * rp, 100 * rf, 100 * rr);
    return fq_verdict(n, rp < rf && rp < rr);
}

static int migration_hurts(sqlite3 *db, numbers *n)
{
    long off = sched_run(db, "static", "pinned", "off"), on = sched_run(db, "static", "pinned", "on");
    double r0 = fq_need(n, fq_remote_share(db, off)), r1 = fq_need(n, fq_remote_share(db, on));
    double s0 = fq_need(n, fq_column(db, off, "samples_per_s")), s1 = fq_need(n, fq_column(db, on, "samples_per_s"));
    fq_say(n, "static tiles, pinned: remote share %.1f%% without migration, %.1f%% with; samples/s "
           "%.3g and %.3g",
        100 * r0, 100 * r1, s0, s1);
    return fq_verdict(n, r1 > r0);
}

/* ---- uneven work: imbalance.ini ---- */

static const int imbalance_counts[3] = {31, 63, 255};
static const char *const schedulers[3] = {"static", "dynamic", "locality"};

static long imbalance_run(sqlite3 *db, const char *sched, int vcpus)
{
    char extra[128];
    snprintf(extra, sizeof extra, "scheduling = '%s' AND placement = 'first_touch'", sched);
    return fq_run_id(db, (sel){"imbalance", "room", "parallel_rc", vcpus, 0, 0, extra});
}

/* The runs' col at each count, static's, dynamic's and locality's. */
static void imbalance_columns(sqlite3 *db, numbers *n, const char *col, double v[3][3])
{
    for (int i = 0; i < 3; i++)
        for (int k = 0; k < 3; k++)
            v[i][k] = fq_need(n, fq_column(db, imbalance_run(db, schedulers[k], imbalance_counts[i]),
                                     col));
}

/* Dynamic beats static on uneven work (the expectation): a
 * shorter longest wait of a tile, or more samples/s. */
static int dynamic_beats_static_in(sqlite3 *db, numbers *n, const char *col, const char *what,
                                   int lower_is_better)
{
    double v[3][3];
    imbalance_columns(db, n, col, v);
    int holds = 1;
    for (int i = 0; i < 3; i++) {
        fq_say(n, "%s%d: %s static %.4g, dynamic %.4g", i ? "; " : "", imbalance_counts[i], what,
            v[i][0], v[i][1]);
        holds &= lower_is_better ? v[i][1] < v[i][0] : v[i][1] > v[i][0];
    }
    return fq_verdict(n, holds);
}

static int dynamic_evens_uneven_work(sqlite3 *db, numbers *n)
{
    return dynamic_beats_static_in(db, n, "longest_tile_wait", "longest tile wait (s)", 1);
}

static int dynamic_more_samples_uneven(sqlite3 *db, numbers *n)
{
    return dynamic_beats_static_in(db, n, "samples_per_s", "samples/s", 0);
}

/* Locality as good as the better of static and dynamic, within 5%: in
 * samples/s on even work (sched), in the longest tile wait on uneven work. */
static int locality_best_of_both(sqlite3 *db, numbers *n)
{
    int most = fq_most_vcpus(db, "sched", "teapot", "parallel_rc");
    double even[3];
    for (int k = 0; k < 3; k++)
        even[k] = fq_need(n, fq_column(db, sched_run(db, schedulers[k], "first_touch", "off"),
                                 "samples_per_s"));
    double best = fmax(even[0], even[1]);
    int holds = even[2] >= 0.95 * best;
    fq_say(n, "even (sched, %d): samples/s static %.4g, dynamic %.4g, locality %.4g (x%.3f of the "
           "better)",
        most, even[0], even[1], even[2], fq_ratio(n, even[2], best));
    double v[3][3];
    imbalance_columns(db, n, "longest_tile_wait", v);
    for (int i = 0; i < 3; i++) {
        best = fmin(v[i][0], v[i][1]);
        fq_say(n, "; uneven %d: longest tile wait (s) static %.4g, dynamic %.4g, locality %.4g "
               "(x%.3f)",
            imbalance_counts[i], v[i][0], v[i][1], v[i][2], fq_ratio(n, v[i][2], best));
        holds &= v[i][2] <= 1.05 * best;
    }
    /* migration on: a node's renderers may leave its list behind */
    double mig[3];
    for (int k = 0; k < 3; k++)
        mig[k] = fq_need(n, fq_column(db, sched_run(db, schedulers[k], "first_touch", "on"),
                                "longest_tile_wait"));
    best = fmin(mig[0], mig[1]);
    fq_say(n, "; migration on (sched, %d): longest tile wait (s) static %.4g, dynamic %.4g, "
           "locality %.4g (x%.3f)",
        most, mig[0], mig[1], mig[2], fq_ratio(n, mig[2], best));
    holds &= mig[2] <= 1.05 * best;
    return fq_verdict(n, holds);
}

/* Samples/s and points/s of the teapot at the most renderers of exp (on
 * machine, as its config says), at least 0.9x linear scaling from 31
 * renderers (width 0: the smallest). */
static int scaling_from_31(sqlite3 *db, numbers *n, const char *exp, const char *machine,
                           int width)
{
    int most = fq_most_above(db, n, exp, "teapot", "parallel_rc", 31);
    long i31 = fq_run_id(db, (sel){exp, "teapot", "parallel_rc", 31, width, 0, NULL});
    long im = fq_run_id(db, (sel){exp, "teapot", "parallel_rc", most, width, 0, NULL});
    double a = fq_need(n, fq_column(db, i31, "samples_per_s"));
    double b = fq_need(n, fq_column(db, im, "samples_per_s"));
    double pa = fq_need(n, fq_column(db, i31, "points_per_s"));
    double pb = fq_need(n, fq_column(db, im, "points_per_s"));
    double w = fq_need(n, fq_column(db, im, "width")), xs = fq_ratio(n, b, a), xp = fq_ratio(n, pb, pa);
    fq_say(n, "teapot at %.0fx%.0f on %s: samples/s %.3g at 31, %.3g at %d (x%.2f; linear x%.2f); "
           "points/s %.3g and %.3g (x%.2f)",
        w, w, machine, a, b, most, xs, most / 31.0, pa, pb, xp);
    return fq_verdict(n, xs >= 0.9 * most / 31.0 && xp >= 0.9 * most / 31.0);
}

static int scaling_beyond_31(sqlite3 *db, numbers *n)
{
    return scaling_from_31(db, n, "scale64", "origin3800-64", 0);
}

/* At 1024x1024 (the largest size), where there are tiles for every
 * renderer. */
static int scaling_to_511(sqlite3 *db, numbers *n)
{
    int w = fq_as_int(fq_q(db, "SELECT max(width) FROM runs WHERE experiment = 'scale512' AND scene = "
                         "'teapot' AND status = 'done'"));
    return scaling_from_31(db, n, "scale512", "origin3800-512", w);
}

const finding findings_all[] = {
    {"components_scale", "fig4 teapot: project_points, depth_test and trace_rays events/s/proc "
                         "at the most renderers within 0.8x to 1.25x of 1 renderer's",
     components_scale, "fig4"},
    {"clear_tile_superlinear", "fig4 teapot: clear_tile rate at the most renderers over 1.05x "
                               "1 renderer's",
     clear_tile_superlinear, "fig4"},
    {"add_points_sublinear", "fig4 teapot: add_points rate at the most renderers under 0.95x "
                             "1 renderer's",
     add_points_sublinear, "fig4"},
    {"larger_tiles_cheaper", "fig6: add_points and clear_tile rates higher at 32x32 tiles than "
                             "at 8x8",
     larger_tiles_cheaper, "fig6"},
    {"teapot_reprojection_bound", "findings, teapot, 31 renderers: trace_rays under 50% of "
                                  "component time, over the still first second and the 3 s path",
     teapot_reprojection_bound, "findings"},
    {"room_trace_bound", "findings, room, 31 renderers: trace_rays over 50% of component time "
                         "over the still first second",
     room_trace_bound, "findings"},
    {"no_rays_while_moving", "findings, 31 renderers: points traced by 3.0 s (the next still "
                             "span) within 1% of those by 1.1 s (the display sees the camera "
                             "move from its first frame after 1.0 s)",
     no_rays_while_moving, "findings"},
    {"ray_budget", "findings, 31 renderers, still span: rays traced per depth-tested pixel "
                   "between 1% and 10% (Walter et al. 2002)",
     ray_budget, "findings"},
    {"rtrt_most_samples", "fig7 and fig8 at 8, 16 and 31 renderers: rtrt's samples/s above "
                          "parallel_rc's and frameless's",
     rtrt_most_samples, "fig7 fig8"},
    {"parallel_rc_beats_frameless", "fig7 and fig8 at 8, 16 and 31 renderers: parallel_rc's "
                                    "samples/s above frameless's",
     parallel_rc_beats_frameless, "fig7 fig8"},
    {"serial_rc_reprojection_flat", "fig7 teapot: serial_rc's points reprojected/s at the most "
                                    "renderers under 1.3x its rate at 4, parallel_rc's over 3x",
     serial_rc_reprojection_flat, "fig7"},
    {"serial_rc_simple_scenes", "fig7 and fig8 at the most renderers: serial_rc's samples/s "
                                "under 0.5x parallel_rc's for the teapot, at least 0.7x for the "
                                "room",
     serial_rc_simple_scenes, "fig7 fig8"},
    {"display_rate_constant", "fig4, fig5, fig7, fig8: parallel_rc's display frames/s within 5% "
                              "over every renderer count",
     display_rate_constant, "fig4 fig5 fig7 fig8"},
    {"smooth_motion_from_4", "findings, 4 renderers: while the camera moves (1.1 s to 3.0 s) "
                             "every tile reprojected at least once a displayed frame",
     smooth_motion_from_4, "findings"},
    {"convergence_linear", "recovery: seconds after the stop at 3 s to come within 3 dB of the "
                           "most renderers' final PSNR, 4 renderers over 16 at least 2 "
                           "(linear: 4)",
     convergence_linear, "recovery"},
    {"static_beats_dynamic", "sched, 31 renderers, first touch: static tiles give at least "
                             "dynamic's samples/s with a smaller remote share of misses",
     static_beats_dynamic, "sched"},
    {"pinned_beats_default", "sched, static tiles: pinned placement (dplace) gives a smaller "
                             "remote share of misses than first touch and round robin",
     pinned_beats_default, "sched"},
    {"migration_hurts", "sched, static, pinned: process migration raises the remote share of "
                        "misses",
     migration_hurts, "sched"},
    {"dynamic_evens_uneven_work", "imbalance, room, first touch, at 31, 63 and 255 renderers: "
                                  "the longest any tile waits between visits is shorter "
                                  "with dynamic tiles than with static",
     dynamic_evens_uneven_work, "imbalance"},
    {"dynamic_more_samples_uneven", "imbalance, room, first touch, at 31, 63 and 255 renderers: "
                                    "dynamic tiles give more samples/s than static",
     dynamic_more_samples_uneven, "imbalance"},
    {"locality_best_of_both", "sched and imbalance, first touch: locality within 5% of the "
                              "better of static and dynamic, in samples/s on even work and in "
                              "the longest tile wait on uneven work and with migration on",
     locality_best_of_both, "sched imbalance"},
    {"scaling_beyond_31", "prediction, scale64 teapot: samples/s and points/s at the most "
                          "renderers at least 0.9x linear from 31",
     scaling_beyond_31, "scale64"},
    {"scaling_to_511", "prediction, scale512 teapot at its largest size: samples/s and points/s "
                       "at the most renderers at least 0.9x linear from 31",
     scaling_to_511, "scale512"},
};

/* a finding added to the table without N_FINDINGS moved fails here */
_Static_assert(sizeof findings_all / sizeof findings_all[0] == N_FINDINGS,
               "N_FINDINGS is the table's length");
