/* findings.c - the seed's findings checked from a results database.
 *
 * Each finding names the experiment whose runs it reads and states its
 * rule in its own output, so a reader can redo it with sqlite3. A finding
 * whose runs are missing says no-data; it never guesses. The runs of an
 * experiment are found by what varies in it (scene, method, renderers,
 * duration), never by absolute sizes, so `make findings SCALE=0.25`
 * checks the same rules on smaller images. */
#include "findings.h"

#include <assert.h>
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <string.h>

const char *const finding_verdicts[4] = {"holds", "fails", "no-data", NULL};

/* ---- queries ---- */

/* The first column of the first row of a query, NaN without one. */
static double q(sqlite3 *db, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    char *sql = sqlite3_vmprintf(fmt, ap);
    va_end(ap);
    double v = NAN;
    sqlite3_stmt *st = NULL;
    if (sql && sqlite3_prepare_v2(db, sql, -1, &st, NULL) == SQLITE_OK &&
        sqlite3_step(st) == SQLITE_ROW && sqlite3_column_type(st, 0) != SQLITE_NULL)
        v = sqlite3_column_double(st, 0);
    sqlite3_finalize(st);
    sqlite3_free(sql);
    return v;
}

/* A run's selection: experiment, scene and method, and optionally the
 * renderers, width (0: the experiment's smallest) and duration (0: any). */
typedef struct {
    const char *exp, *scene, *method;
    int vcpus, width;
    double duration;
    const char *extra; /* more SQL conditions on runs r, or NULL */
} sel;

/* A count or an id read back from the database as an int, or -1 when it
 * is not a whole number in [0, INT_MAX]: a hand-edited database may hold
 * 1e300 or NaN there, and a cast of that is undefined. Regression test:
 * test_hostile3 findings_on_a_hand_edited_database. */
static int as_int(double v)
{
    return v >= 0 && v <= INT_MAX && v == floor(v) ? (int)v : -1;
}

static int smallest_width(sqlite3 *db, const sel *s)
{
    int w = as_int(q(db, "SELECT min(width) FROM runs WHERE experiment = %Q AND scene = %Q AND "
                         "method = %Q AND status = 'done'",
                     s->exp, s->scene, s->method));
    return w < 0 ? 0 : w;
}

/* The newest finished run matching s, or -1. */
static long run_id(sqlite3 *db, sel s)
{
    if (s.width == 0)
        s.width = smallest_width(db, &s);
    char dur[64] = "";
    if (s.duration > 0)
        snprintf(dur, sizeof dur, " AND abs(duration - %.17g) < 1e-9", s.duration);
    double id = q(db,
                  "SELECT max(id) FROM runs r WHERE experiment = %Q AND scene = %Q AND "
                  "method = %Q AND vcpus = %d AND width = %d AND status = 'done'%s%s%s",
                  s.exp, s.scene, s.method, s.vcpus, s.width, dur, s.extra ? " AND " : "",
                  s.extra ? s.extra : "");
    return as_int(id);
}

static double component(sqlite3 *db, long id, const char *what, const char *comp)
{
    return id < 0 ? NAN
                  : q(db, "SELECT %s FROM components WHERE run_id = %ld AND component = %Q",
                      what, id, comp);
}

static double rate(sqlite3 *db, sel s, const char *comp)
{
    return component(db, run_id(db, s), "events_per_s_per_proc", comp);
}

static double column(sqlite3 *db, long id, const char *col)
{
    return id < 0 ? NAN : q(db, "SELECT %s FROM runs WHERE id = %ld", col, id);
}

static double trace_share(sqlite3 *db, long id)
{
    return id < 0 ? NAN
                  : q(db, "SELECT sum(CASE WHEN component = 'trace_rays' THEN virtual_seconds "
                          "ELSE 0 END) / sum(virtual_seconds) FROM components WHERE run_id = %ld",
                      id);
}

static double remote_share(sqlite3 *db, long id)
{
    return id < 0 ? NAN
                  : q(db, "SELECT 1.0 * sum(remote_misses_1hop + remote_misses_2hops + "
                          "remote_misses_3hops + remote_misses_4hops) / sum(local_misses + "
                          "remote_misses_1hop + remote_misses_2hops + remote_misses_3hops + "
                          "remote_misses_4hops) FROM vcpus WHERE run_id = %ld",
                      id);
}

static int most_vcpus(sqlite3 *db, const char *exp, const char *scene, const char *method)
{
    int v = as_int(q(db, "SELECT max(vcpus) FROM runs WHERE experiment = %Q AND scene = %Q AND "
                         "method = %Q AND status = 'done'",
                     exp, scene, method));
    return v < 0 ? 0 : v;
}

/* ---- the verdict and its numbers ---- */

typedef struct {
    char text[1024];
    size_t len;
    int missing;    /* a number the rule needs is not in the database */
    char why[256];  /* the first thing found missing */
} numbers;

static void missing(numbers *n, const char *fmt, ...) __attribute__((format(printf, 2, 3)));

static void missing(numbers *n, const char *fmt, ...)
{
    if (!n->missing) {
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(n->why, sizeof n->why, fmt, ap);
        va_end(ap);
    }
    n->missing = 1;
}

/* The most renderers of exp's runs, which a rule compares with `base`
 * renderers: with no run above base there is nothing to compare (a
 * database whose largest count is 1 would compare a run with itself).
 * Regression test: test_hostile3 findings_without_their_runs_say_no_data. */
static int most_above(sqlite3 *db, numbers *n, const char *exp, const char *scene,
                      const char *method, int base)
{
    int most = most_vcpus(db, exp, scene, method);
    if (most <= base)
        missing(n, "%s has no %s %s run with more than %d renderer%s", exp, scene, method, base,
                base == 1 ? "" : "s");
    return most;
}

static void say(numbers *n, const char *fmt, ...) __attribute__((format(printf, 2, 3)));

static void say(numbers *n, const char *fmt, ...)
{
    if (n->len >= sizeof n->text - 1)
        return;
    va_list ap;
    va_start(ap, fmt);
    int k = vsnprintf(n->text + n->len, sizeof n->text - n->len, fmt, ap);
    va_end(ap);
    if (k > 0)
        n->len += (size_t)k < sizeof n->text - n->len ? (size_t)k : sizeof n->text - 1 - n->len;
}

/* Notes every value the rule needs; one NaN (or infinity) makes the
 * finding no-data. */
static double need(numbers *n, double v)
{
    if (!isfinite(v))
        missing(n, "its runs are not in the database");
    return v;
}

/* a / b, a ratio the rule needs: 0/0 or x/0 is no ratio, and no-data. */
static double ratio(numbers *n, double a, double b)
{
    if (!(b != 0) || !isfinite(a / b))
        missing(n, "a ratio its rule needs has no value (%g / %g)", a, b);
    return a / b;
}

static int verdict(const numbers *n, int holds)
{
    return n->missing ? FINDING_NO_DATA : holds ? FINDING_HOLDS : FINDING_FAILS;
}

/* ---- the findings ---- */

static int components_scale(sqlite3 *db, numbers *n)
{
    static const char *const comps[] = {"project_points", "depth_test", "trace_rays"};
    int most = most_above(db, n, "fig4", "teapot", "parallel_rc", 1), ok = 1;
    for (int i = 0; i < 3; i++) {
        double one = need(n, rate(db, (sel){"fig4", "teapot", "parallel_rc", 1, 0, 0, NULL},
                                  comps[i]));
        double many = need(n, rate(db, (sel){"fig4", "teapot", "parallel_rc", most, 0, 0, NULL},
                                   comps[i]));
        double x = ratio(n, many, one);
        say(n, "%s%s %.3g at 1, %.3g at %d (x%.2f)", i ? "; " : "", comps[i], one, many, most, x);
        ok &= x >= 0.8 && x <= 1.25;
    }
    return verdict(n, ok);
}

/* One component's rate at the most renderers against 1 renderer. */
static double fig4_ratio(sqlite3 *db, numbers *n, const char *comp)
{
    int most = most_above(db, n, "fig4", "teapot", "parallel_rc", 1);
    double one = need(n, rate(db, (sel){"fig4", "teapot", "parallel_rc", 1, 0, 0, NULL}, comp));
    double many = need(n, rate(db, (sel){"fig4", "teapot", "parallel_rc", most, 0, 0, NULL}, comp));
    double x = ratio(n, many, one);
    say(n, "%s %.3g at 1, %.3g at %d (x%.2f)", comp, one, many, most, x);
    return x;
}

static int clear_tile_superlinear(sqlite3 *db, numbers *n)
{
    return verdict(n, fig4_ratio(db, n, "clear_tile") > 1.05);
}

static int add_points_sublinear(sqlite3 *db, numbers *n)
{
    return verdict(n, fig4_ratio(db, n, "add_points") < 0.95);
}

static int larger_tiles_cheaper(sqlite3 *db, numbers *n)
{
    int ok = 1;
    static const char *const comps[] = {"add_points", "clear_tile"};
    for (int i = 0; i < 2; i++) {
        const char *sql = "SELECT c.events_per_s_per_proc FROM runs r JOIN components c ON "
                          "c.run_id = r.id WHERE r.experiment = 'fig6' AND r.status = 'done' "
                          "AND c.component = %Q AND r.tile_size = %d ORDER BY r.id DESC LIMIT 1";
        double small = need(n, q(db, sql, comps[i], 8)), mid = need(n, q(db, sql, comps[i], 32));
        say(n, "%s%s %.3g at 8x8, %.3g at 32x32 (x%.2f)", i ? "; " : "", comps[i], small, mid,
            ratio(n, mid, small));
        ok &= mid > small;
    }
    return verdict(n, ok);
}

/* Trace share at 31 renderers in the findings experiment: the still span
 * (duration 1) and the whole path (3). */
static void shares(sqlite3 *db, numbers *n, const char *scene, double *still, double *whole)
{
    int most = most_vcpus(db, "findings", scene, "parallel_rc");
    *still = need(n, trace_share(db, run_id(db, (sel){"findings", scene, "parallel_rc", most, 0,
                                                      1.0, NULL})));
    *whole = need(n, trace_share(db, run_id(db, (sel){"findings", scene, "parallel_rc", most, 0,
                                                      3.0, NULL})));
    say(n, "%s, %d renderers: trace_rays %.1f%% of component time over the still first "
           "second, %.1f%% over the 3 s path",
        scene, most, 100 * *still, 100 * *whole);
}

static int teapot_reprojection_bound(sqlite3 *db, numbers *n)
{
    double still, whole;
    shares(db, n, "teapot", &still, &whole);
    return verdict(n, still < 0.5 && whole < 0.5);
}

static int room_trace_bound(sqlite3 *db, numbers *n)
{
    double still, whole;
    shares(db, n, "room", &still, &whole);
    say(n, " (while the camera moves nothing is traced, so the path's share is that of its "
           "still part)");
    return verdict(n, still > 0.5);
}

static int no_rays_while_moving(sqlite3 *db, numbers *n)
{
    static const char *const scenes[] = {"teapot", "room"};
    int ok = 1;
    for (int i = 0; i < 2; i++) {
        int most = most_vcpus(db, "findings", scenes[i], "parallel_rc");
        double at[3];
        const double dur[3] = {1.0, 1.1, 3.0};
        for (int k = 0; k < 3; k++)
            at[k] = need(n, column(db, run_id(db, (sel){"findings", scenes[i], "parallel_rc",
                                                         most, 0, dur[k], NULL}),
                                   "points_traced"));
        double growth = ratio(n, at[2], at[1]) - 1, lag = ratio(n, at[1], at[0]) - 1;
        say(n, "%s%s: traced %.0f by 1.0 s, %.0f by 1.1 s, %.0f by 3.0 s (+%.2f%% while "
               "moving; +%.1f%% in the display's first frame of motion)",
            i ? "; " : "", scenes[i], at[0], at[1], at[2], 100 * growth, 100 * lag);
        ok &= growth < 0.01;
    }
    return verdict(n, ok);
}

static int ray_budget(sqlite3 *db, numbers *n)
{
    static const char *const scenes[] = {"teapot", "room"};
    int ok = 1;
    for (int i = 0; i < 2; i++) {
        long id = run_id(db, (sel){"findings", scenes[i], "parallel_rc",
                                   most_vcpus(db, "findings", scenes[i], "parallel_rc"), 0, 1.0,
                                   NULL});
        double rays = need(n, component(db, id, "events", "trace_rays"));
        double pixels = need(n, component(db, id, "events", "depth_test"));
        double share = ratio(n, rays, pixels);
        say(n, "%s%s: %.2f%% of depth-tested pixels traced over the still span", i ? "; " : "",
            scenes[i], 100 * share);
        ok &= share >= 0.01 && share <= 0.10;
    }
    return verdict(n, ok);
}

static double samples(sqlite3 *db, const char *exp, const char *scene, const char *method,
                      int vcpus)
{
    return column(db, run_id(db, (sel){exp, scene, method, vcpus, 0, 0, NULL}), "samples_per_s");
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
            double rt = need(n, samples(db, exps[e], scenes[e], "rtrt", counts[k]));
            double prc = need(n, samples(db, exps[e], scenes[e], "parallel_rc", counts[k]));
            double fl = need(n, samples(db, exps[e], scenes[e], "frameless", counts[k]));
            say(n, "%s%s %d: rtrt %.3g, parallel_rc %.3g, frameless %.3g", e || k ? "; " : "",
                scenes[e], counts[k], rt, prc, fl);
            *ok_rtrt &= rt > prc && rt > fl;
            *ok_prc &= prc > fl;
        }
}

static int rtrt_most_samples(sqlite3 *db, numbers *n)
{
    int ok_rtrt, ok_prc;
    method_order(db, n, &ok_rtrt, &ok_prc);
    return verdict(n, ok_rtrt);
}

static int parallel_rc_beats_frameless(sqlite3 *db, numbers *n)
{
    int ok_rtrt, ok_prc;
    method_order(db, n, &ok_rtrt, &ok_prc);
    return verdict(n, ok_prc);
}

static int serial_rc_reprojection_flat(sqlite3 *db, numbers *n)
{
    int most = most_above(db, n, "fig7", "teapot", "serial_rc", 4);
    static const char *const methods[] = {"serial_rc", "parallel_rc"};
    double growth[2];
    for (int i = 0; i < 2; i++) {
        double few = need(n, column(db, run_id(db, (sel){"fig7", "teapot", methods[i], 4, 0, 0,
                                                          NULL}),
                                    "points_per_s"));
        double many = need(n, column(db, run_id(db, (sel){"fig7", "teapot", methods[i], most, 0,
                                                           0, NULL}),
                                     "points_per_s"));
        growth[i] = ratio(n, many, few);
        say(n, "%s%s points reprojected/s %.3g at 4, %.3g at %d (x%.2f)", i ? "; " : "",
            methods[i], few, many, most, growth[i]);
    }
    return verdict(n, growth[0] < 1.3 && growth[1] > 3);
}

static int serial_rc_simple_scenes(sqlite3 *db, numbers *n)
{
    static const char *const exps[2] = {"fig7", "fig8"}, *const scenes[2] = {"teapot", "room"};
    double x[2];
    for (int e = 0; e < 2; e++) {
        int most = most_vcpus(db, exps[e], scenes[e], "serial_rc");
        double s = need(n, samples(db, exps[e], scenes[e], "serial_rc", most));
        double p = need(n, samples(db, exps[e], scenes[e], "parallel_rc", most));
        x[e] = ratio(n, s, p);
        say(n, "%s%s %d: serial_rc %.3g samples/s, parallel_rc %.3g (x%.2f)", e ? "; " : "",
            scenes[e], most, s, p, x[e]);
    }
    return verdict(n, x[0] < 0.5 && x[1] >= 0.7);
}

static int display_rate_constant(sqlite3 *db, numbers *n)
{
    double lo = need(n, q(db, "SELECT min(display_fps) FROM runs WHERE experiment IN ('fig4', "
                              "'fig5', 'fig7', 'fig8') AND method = 'parallel_rc' AND status = "
                              "'done'"));
    double hi = need(n, q(db, "SELECT max(display_fps) FROM runs WHERE experiment IN ('fig4', "
                              "'fig5', 'fig7', 'fig8') AND method = 'parallel_rc' AND status = "
                              "'done'"));
    say(n, "parallel_rc display %.2f to %.2f frames/s over every run of fig4, fig5, fig7 and "
           "fig8",
        lo, hi);
    return verdict(n, lo >= 0.95 * hi);
}

static int smooth_motion_from_4(sqlite3 *db, numbers *n)
{
    static const char *const scenes[] = {"teapot", "room"};
    int ok = 1;
    for (int i = 0; i < 2; i++) {
        long a = run_id(db, (sel){"findings", scenes[i], "parallel_rc", 4, 0, 1.1, NULL});
        long b = run_id(db, (sel){"findings", scenes[i], "parallel_rc", 4, 0, 3.0, NULL});
        /* clear_tile counts every pixel of every visit: per pixel and
         * displayed frame it is the visits a tile gets per frame */
        double pa = need(n, component(db, a, "events", "clear_tile"));
        double pb = need(n, component(db, b, "events", "clear_tile"));
        double px = need(n, column(db, b, "width * height")), fps = need(n, column(db, b, "display_fps"));
        double per_frame = ratio(n, (pb - pa) / 1.9, fps * px);
        say(n, "%s%s, 4 renderers: each tile reprojected %.2f times a displayed frame while "
               "moving",
            i ? "; " : "", scenes[i], per_frame);
        ok &= per_frame >= 1;
    }
    return verdict(n, ok);
}

/* Seconds after the stop at 3 s until the image comes within 3 dB of the
 * PSNR the most renderers reach by the end of the still span (its last
 * frame): the same goal for every renderer count; NaN if not reached. */
static double recovery(sqlite3 *db, const char *scene, int vcpus, double *goal)
{
    long best = run_id(db, (sel){"recovery", scene, "parallel_rc",
                                 most_vcpus(db, "recovery", scene, "parallel_rc"), 0, 0, NULL});
    long id = run_id(db, (sel){"recovery", scene, "parallel_rc", vcpus, 0, 0, NULL});
    if (id < 0 || best < 0)
        return NAN;
    *goal = q(db, "SELECT psnr FROM frames WHERE run_id = %ld ORDER BY virtual_time DESC LIMIT 1",
              best) - 3.0;
    double t = q(db, "SELECT min(virtual_time) FROM frames WHERE run_id = %ld AND "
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
        need(n, goal);
        need(n, many);
        if (isnan(few)) {
            /* not reached by the last frame: the time is at least that */
            double last = q(db, "SELECT max(virtual_time) FROM frames WHERE run_id = %ld",
                            run_id(db, (sel){"recovery", scenes[i], "parallel_rc", 4, 0, 0, NULL}));
            few = need(n, last) - 3.0;
            say(n, "%s%s: %.1f dB not reached with 4 renderers by %.2f s after the stop, "
                   "after %.2f s with 16 (x%.1f or more; linear is 4)",
                i ? "; " : "", scenes[i], goal, few, many, ratio(n, few, many));
        } else {
            say(n, "%s%s: %.1f dB after %.2f s with 4 renderers, %.2f s with 16 (x%.1f; linear "
                   "is 4)",
                i ? "; " : "", scenes[i], goal, few, many, ratio(n, few, many));
        }
        ok &= ratio(n, few, many) >= 2;
    }
    return verdict(n, ok);
}

static long sched_run(sqlite3 *db, const char *sched, const char *placement, const char *mig)
{
    char extra[256];
    snprintf(extra, sizeof extra, "scheduling = '%s' AND placement = '%s' AND migration = '%s'",
             sched, placement, mig);
    return run_id(db, (sel){"sched", "teapot", "parallel_rc",
                            most_vcpus(db, "sched", "teapot", "parallel_rc"), 0, 0, extra});
}

static int static_beats_dynamic(sqlite3 *db, numbers *n)
{
    long st = sched_run(db, "static", "first_touch", "off");
    long dy = sched_run(db, "dynamic", "first_touch", "off");
    double ss = need(n, column(db, st, "samples_per_s")), sd = need(n, column(db, dy, "samples_per_s"));
    double rs = need(n, remote_share(db, st)), rd = need(n, remote_share(db, dy));
    say(n, "first touch: static %.3g samples/s, %.1f%% remote misses; dynamic %.3g, %.1f%%", ss,
        100 * rs, sd, 100 * rd);
    return verdict(n, ss >= sd && rs < rd);
}

static int pinned_beats_default(sqlite3 *db, numbers *n)
{
    double rp = need(n, remote_share(db, sched_run(db, "static", "pinned", "off")));
    double rf = need(n, remote_share(db, sched_run(db, "static", "first_touch", "off")));
    double rr = need(n, remote_share(db, sched_run(db, "static", "round_robin", "off")));
    say(n, "static tiles: remote share of misses %.1f%% pinned, %.1f%% first touch, %.1f%% "
           "round robin",
        100 * rp, 100 * rf, 100 * rr);
    return verdict(n, rp < rf && rp < rr);
}

static int migration_hurts(sqlite3 *db, numbers *n)
{
    long off = sched_run(db, "static", "pinned", "off"), on = sched_run(db, "static", "pinned", "on");
    double r0 = need(n, remote_share(db, off)), r1 = need(n, remote_share(db, on));
    double s0 = need(n, column(db, off, "samples_per_s")), s1 = need(n, column(db, on, "samples_per_s"));
    say(n, "static tiles, pinned: remote share %.1f%% without migration, %.1f%% with; samples/s "
           "%.3g and %.3g",
        100 * r0, 100 * r1, s0, s1);
    return verdict(n, r1 > r0);
}

/* ---- uneven work: imbalance.ini ---- */

static const int imbalance_counts[3] = {31, 63, 255};
static const char *const schedulers[3] = {"static", "dynamic", "locality"};

static long imbalance_run(sqlite3 *db, const char *sched, int vcpus)
{
    char extra[128];
    snprintf(extra, sizeof extra, "scheduling = '%s' AND placement = 'first_touch'", sched);
    return run_id(db, (sel){"imbalance", "room", "parallel_rc", vcpus, 0, 0, extra});
}

/* The runs' col at each count, static's, dynamic's and locality's. */
static void imbalance_columns(sqlite3 *db, numbers *n, const char *col, double v[3][3])
{
    for (int i = 0; i < 3; i++)
        for (int k = 0; k < 3; k++)
            v[i][k] = need(n, column(db, imbalance_run(db, schedulers[k], imbalance_counts[i]),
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
        say(n, "%s%d: %s static %.4g, dynamic %.4g", i ? "; " : "", imbalance_counts[i], what,
            v[i][0], v[i][1]);
        holds &= lower_is_better ? v[i][1] < v[i][0] : v[i][1] > v[i][0];
    }
    return verdict(n, holds);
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
    int most = most_vcpus(db, "sched", "teapot", "parallel_rc");
    double even[3];
    for (int k = 0; k < 3; k++)
        even[k] = need(n, column(db, sched_run(db, schedulers[k], "first_touch", "off"),
                                 "samples_per_s"));
    double best = fmax(even[0], even[1]);
    int holds = even[2] >= 0.95 * best;
    say(n, "even (sched, %d): samples/s static %.4g, dynamic %.4g, locality %.4g (x%.3f of the "
           "better)",
        most, even[0], even[1], even[2], ratio(n, even[2], best));
    double v[3][3];
    imbalance_columns(db, n, "longest_tile_wait", v);
    for (int i = 0; i < 3; i++) {
        best = fmin(v[i][0], v[i][1]);
        say(n, "; uneven %d: longest tile wait (s) static %.4g, dynamic %.4g, locality %.4g "
               "(x%.3f)",
            imbalance_counts[i], v[i][0], v[i][1], v[i][2], ratio(n, v[i][2], best));
        holds &= v[i][2] <= 1.05 * best;
    }
    /* migration on: a node's renderers may leave its list behind */
    double mig[3];
    for (int k = 0; k < 3; k++)
        mig[k] = need(n, column(db, sched_run(db, schedulers[k], "first_touch", "on"),
                                "longest_tile_wait"));
    best = fmin(mig[0], mig[1]);
    say(n, "; migration on (sched, %d): longest tile wait (s) static %.4g, dynamic %.4g, "
           "locality %.4g (x%.3f)",
        most, mig[0], mig[1], mig[2], ratio(n, mig[2], best));
    holds &= mig[2] <= 1.05 * best;
    return verdict(n, holds);
}

/* Samples/s and points/s of the teapot at the most renderers of exp (on
 * machine, as its config says), at least 0.9x linear scaling from 31
 * renderers (width 0: the smallest). */
static int scaling_from_31(sqlite3 *db, numbers *n, const char *exp, const char *machine,
                           int width)
{
    int most = most_above(db, n, exp, "teapot", "parallel_rc", 31);
    long i31 = run_id(db, (sel){exp, "teapot", "parallel_rc", 31, width, 0, NULL});
    long im = run_id(db, (sel){exp, "teapot", "parallel_rc", most, width, 0, NULL});
    double a = need(n, column(db, i31, "samples_per_s"));
    double b = need(n, column(db, im, "samples_per_s"));
    double pa = need(n, column(db, i31, "points_per_s"));
    double pb = need(n, column(db, im, "points_per_s"));
    double w = need(n, column(db, im, "width")), xs = ratio(n, b, a), xp = ratio(n, pb, pa);
    say(n, "teapot at %.0fx%.0f on %s: samples/s %.3g at 31, %.3g at %d (x%.2f; linear x%.2f); "
           "points/s %.3g and %.3g (x%.2f)",
        w, w, machine, a, b, most, xs, most / 31.0, pa, pb, xp);
    return verdict(n, xs >= 0.9 * most / 31.0 && xp >= 0.9 * most / 31.0);
}

static int scaling_beyond_31(sqlite3 *db, numbers *n)
{
    return scaling_from_31(db, n, "scale64", "origin3800-64", 0);
}

/* At 1024x1024 (the largest size), where there are tiles for every
 * renderer. */
static int scaling_to_511(sqlite3 *db, numbers *n)
{
    int w = as_int(q(db, "SELECT max(width) FROM runs WHERE experiment = 'scale512' AND scene = "
                         "'teapot' AND status = 'done'"));
    return scaling_from_31(db, n, "scale512", "origin3800-512", w);
}

typedef struct {
    const char *id, *rule;
    int (*eval)(sqlite3 *db, numbers *n);
    const char *exps; /* the experiments whose runs it reads */
} finding;

static const finding all[] = {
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

/* ---- over the ranges ---- */

/* Points runs, components, vcpus and frames at the runs that runs_sql
 * selects from main.runs, by temporary views of the same names: SQLite
 * resolves a bare name in temp first, so every finding reads those runs
 * without a change, and nothing is written to the file. */
static int restrict_runs(sqlite3 *db, const char *runs_sql)
{
    static const char *const children[] = {"components", "vcpus", "frames"};
    char *sql = sqlite3_mprintf("DROP VIEW IF EXISTS temp.runs; CREATE TEMP VIEW runs AS %s;",
                                runs_sql);
    int rc = sql ? sqlite3_exec(db, sql, NULL, NULL, NULL) : SQLITE_NOMEM;
    sqlite3_free(sql);
    for (int i = 0; i < 3 && rc == SQLITE_OK; i++) {
        sql = sqlite3_mprintf("DROP VIEW IF EXISTS temp.%s; CREATE TEMP VIEW %s AS SELECT * FROM "
                              "main.%s WHERE run_id IN (SELECT id FROM temp.runs);",
                              children[i], children[i], children[i]);
        rc = sql ? sqlite3_exec(db, sql, NULL, NULL, NULL) : SQLITE_NOMEM;
        sqlite3_free(sql);
    }
    return rc == SQLITE_OK ? 0 : -1;
}

/* The runs of the sensitivity table that which (SQL over it) picks. */
static int restrict_to(sqlite3 *db, const char *which)
{
    char *sql = sqlite3_mprintf("SELECT * FROM main.runs WHERE id IN (SELECT run_id FROM "
                                "main.sensitivity WHERE %s)",
                                which);
    int rc = sql ? restrict_runs(db, sql) : -1;
    sqlite3_free(sql);
    return rc;
}

static int has_table(sqlite3 *db, const char *name)
{
    return q(db, "SELECT count(*) FROM main.sqlite_master WHERE type = 'table' AND name = %Q",
             name) > 0;
}

/* The runs of each experiment's latest sweep (the plans table), matched
 * by config hash: a run of the same experiment made otherwise (another
 * machine file, a --set, a sensitivity variant) is not one of them. */
static int restrict_to_plans(sqlite3 *db)
{
    return restrict_runs(db, has_table(db, "plans")
                                 ? "SELECT * FROM main.runs r WHERE EXISTS (SELECT 1 FROM "
                                   "main.plans p WHERE p.experiment = r.experiment AND "
                                   "p.config_hash = r.config_hash)"
                                 : "SELECT * FROM main.runs WHERE 0");
}

/* What a no-data finding lacks, experiment by experiment of exps: no
 * plan, or its planned runs that are not done (the first few named). */
static void say_missing_runs(sqlite3 *db, const char *exps, char *out, size_t n)
{
    size_t len = 0;
    out[0] = '\0';
    char list[128];
    snprintf(list, sizeof list, "%s", exps);
    for (char *e = strtok(list, " "); e && len < n; e = strtok(NULL, " ")) {
        double planned = has_table(db, "plans")
                             ? q(db, "SELECT count(*) FROM main.plans WHERE experiment = %Q", e)
                             : 0;
        int k;
        if (!(planned > 0)) {
            k = snprintf(out + len, n - len, "; %s: no sweep of it recorded (rcsim sweep "
                                             "configs/experiments/%s.ini)", e, e);
        } else {
            double absent = q(db, "SELECT count(*) FROM main.plans p WHERE experiment = %Q AND "
                                  "NOT EXISTS (SELECT 1 FROM main.runs r WHERE r.config_hash = "
                                  "p.config_hash AND r.status = 'done')", e);
            if (!(absent > 0))
                continue;
            char first[3][256] = {"", "", ""};
            sqlite3_stmt *st = NULL;
            char *sql = sqlite3_mprintf("SELECT run FROM main.plans p WHERE experiment = %Q AND "
                                        "NOT EXISTS (SELECT 1 FROM main.runs r WHERE "
                                        "r.config_hash = p.config_hash AND r.status = 'done') "
                                        "ORDER BY point LIMIT 3", e);
            if (sql && sqlite3_prepare_v2(db, sql, -1, &st, NULL) == SQLITE_OK)
                for (int i = 0; i < 3 && sqlite3_step(st) == SQLITE_ROW; i++)
                    snprintf(first[i], sizeof first[i], "%s", sqlite3_column_text(st, 0));
            sqlite3_finalize(st);
            sqlite3_free(sql);
            k = snprintf(out + len, n - len, "; %s: %.0f of %.0f planned runs missing: %s%s%s%s%s%s",
                         e, absent, planned, first[0], *first[1] ? "; " : "", first[1],
                         *first[2] ? "; " : "", first[2], absent > 3 ? "; ..." : "");
        }
        len += k > 0 ? (size_t)k : 0;
    }
    if (len >= n)
        out[n - 1] = '\0';
}

static void unrestrict(sqlite3 *db)
{
    sqlite3_exec(db, "DROP VIEW IF EXISTS temp.runs; DROP VIEW IF EXISTS temp.components; "
                     "DROP VIEW IF EXISTS temp.vcpus; DROP VIEW IF EXISTS temp.frames;",
                 NULL, NULL, NULL);
}

int findings_print(sqlite3 *db, FILE *out)
{
    int count = (int)(sizeof all / sizeof all[0]);
    if (restrict_to_plans(db))
        return -1;
    for (int i = 0; i < count; i++) {
        numbers n;
        memset(&n, 0, sizeof n);
        int v = all[i].eval(db, &n);
        /* without its runs a finding has no numbers to show (only NaN),
         * so it says what it lacks instead */
        char lacks[1024];
        if (v == FINDING_NO_DATA)
            say_missing_runs(db, all[i].exps, lacks, sizeof lacks);
        if (v == FINDING_NO_DATA)
            fprintf(out, "finding: %s %s  %s  (%s%s)\n", all[i].id, finding_verdicts[v],
                    all[i].rule, n.why, lacks);
        else
            fprintf(out, "finding: %s %s  %s  %s\n", all[i].id, finding_verdicts[v], all[i].rule,
                    n.text);
    }
    unrestrict(db);
    return count;
}

#define N_FINDINGS (sizeof all / sizeof all[0])

static int evaluate_all(sqlite3 *db, const char *which, int *verdicts)
{
    if (restrict_to(db, which))
        return -1;
    for (size_t i = 0; i < N_FINDINGS; i++) {
        numbers n;
        memset(&n, 0, sizeof n);
        verdicts[i] = all[i].eval(db, &n);
    }
    return 0;
}

int findings_count(void) { return (int)N_FINDINGS; }

const char *findings_id(int i)
{
    assert(i >= 0 && i < (int)N_FINDINGS);
    return all[i].id;
}

int findings_evaluate(sqlite3 *db, const char *which, int *verdicts)
{
    int rc = evaluate_all(db, which, verdicts);
    unrestrict(db);
    return rc;
}

/* The database's message for a failed step, kept before unrestrict()
 * runs statements that succeed and leave "not an error" in its place. */
static int ranges_failed(sqlite3 *db, rc_err *err)
{
    rc_fail(err, "%s", sqlite3_errcode(db) != SQLITE_OK ? sqlite3_errmsg(db)
                                                        : "the sensitivity table cannot be read");
    unrestrict(db);
    return -1;
}

/* One parameter's values with runs in the sensitivity table (its ends,
 * its base and the probes between), and every finding's verdict at each. */
enum { MAX_POINTS = 64 };
typedef struct {
    char param[64];
    int n, base; /* base: the index of the base's value */
    double value[MAX_POINTS];
    int verdict[MAX_POINTS][N_FINDINGS];
} param_points;

static int points_of(sqlite3 *db, const char *param, param_points *pp)
{
    memset(pp, 0, sizeof *pp);
    snprintf(pp->param, sizeof pp->param, "%s", param);
    pp->base = -1;
    sqlite3_stmt *st = NULL;
    char *sql = sqlite3_mprintf("SELECT value, max(level = 'base') FROM main.sensitivity WHERE "
                                "parameter = %Q GROUP BY value ORDER BY value",
                                param);
    int status = sql && sqlite3_prepare_v2(db, sql, -1, &st, NULL) == SQLITE_OK ? 0 : -1;
    sqlite3_free(sql);
    while (!status && pp->n < MAX_POINTS && sqlite3_step(st) == SQLITE_ROW) {
        pp->value[pp->n] = sqlite3_column_double(st, 0);
        if (sqlite3_column_int(st, 1))
            pp->base = pp->n;
        pp->n++;
    }
    sqlite3_finalize(st);
    for (int k = 0; k < pp->n && !status; k++) {
        /* within a part in 10^12: SQLite's reading of a 17-digit decimal
         * need not give back the very double */
        char *which = sqlite3_mprintf("parameter = %Q AND abs(value - %.17g) <= 1e-12 * abs(%.17g)",
                                      param, pp->value[k], pp->value[k]);
        status = which && !evaluate_all(db, which, pp->verdict[k]) ? 0 : -1;
        sqlite3_free(which);
    }
    return status;
}

/* Where finding i turns over pp's values, appended to text: "fails for
 * KEY >= x (holds at y; of lo to hi)", the side away from the base.
 * Returns how many turns. */
static int turns(const param_points *pp, size_t i, char *text, size_t n, int already)
{
    int found = 0, last = -1;
    for (int k = 0; k < pp->n; k++) {
        int v = pp->verdict[k][i];
        if (v == FINDING_NO_DATA)
            continue;
        if (last >= 0 && pp->verdict[last][i] != v) {
            int above = pp->base >= 0 && pp->base <= last; /* the base below the turn */
            int far = above ? k : last, near = above ? last : k;
            size_t len = strlen(text);
            snprintf(text + len, n - len, "%s%s for %s %s %.4g (%s at %.4g; of %.4g to %.4g)",
                     already + found ? ", " : "", finding_verdicts[pp->verdict[far][i]],
                     pp->param, above ? ">=" : "<=", pp->value[far],
                     finding_verdicts[pp->verdict[near][i]], pp->value[near], pp->value[0],
                     pp->value[pp->n - 1]);
            found++;
        }
        last = k;
    }
    return found;
}

int findings_over_ranges(sqlite3 *db, FILE *out, rc_err *err)
{
    if (!has_table(db, "sensitivity")) {
        fprintf(out, "findings over the ranges: no sensitivity table in the database (run "
                     "rcsim sensitivity on the experiments the findings read)\n");
        return 0;
    }
    int base[N_FINDINGS], nturns[N_FINDINGS] = {0}, ranges[N_FINDINGS] = {0};
    static char said[N_FINDINGS][1024];
    memset(said, 0, sizeof said);
    if (evaluate_all(db, "level = 'base'", base))
        return ranges_failed(db, err);
    sqlite3_stmt *st = NULL;
    int status = sqlite3_prepare_v2(db, "SELECT DISTINCT parameter FROM main.sensitivity ORDER BY "
                                        "parameter",
                                    -1, &st, NULL) == SQLITE_OK ? 0 : -1;
    static param_points pp;
    while (!status && sqlite3_step(st) == SQLITE_ROW) {
        char param[64];
        snprintf(param, sizeof param, "%s", (const char *)sqlite3_column_text(st, 0));
        status = points_of(db, param, &pp);
        for (size_t i = 0; i < N_FINDINGS && !status; i++) {
            int judged = 0;
            for (int k = 0; k < pp.n; k++)
                judged += pp.verdict[k][i] != FINDING_NO_DATA;
            if (base[i] == FINDING_NO_DATA || judged < 2)
                continue;
            ranges[i]++;
            nturns[i] += turns(&pp, i, said[i], sizeof said[i], nturns[i]);
        }
    }
    if (status) {
        int r = ranges_failed(db, err);
        sqlite3_finalize(st);
        return r;
    }
    sqlite3_finalize(st);
    unrestrict(db);
    for (size_t i = 0; i < N_FINDINGS; i++) {
        if (base[i] == FINDING_NO_DATA)
            fprintf(out, "finding: %s over the ranges: no-data (its runs are not in the "
                         "sensitivity table)\n",
                    all[i].id);
        else if (!nturns[i])
            fprintf(out, "finding: %s over the ranges: %s at the base and over every range (%d "
                         "estimates with runs)\n",
                    all[i].id, finding_verdicts[base[i]], ranges[i]);
        else
            fprintf(out, "finding: %s over the ranges: %s at the base; %s\n", all[i].id,
                    finding_verdicts[base[i]], said[i]);
    }
    return (int)N_FINDINGS;
}
