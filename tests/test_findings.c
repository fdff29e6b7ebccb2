/* test_findings.c - `rcsim findings` on databases made by hand: each rule
 * says holds for numbers that satisfy it and fails for numbers that do
 * not, a finding whose runs are missing says no-data, and the command
 * reads only, exits 0 whatever the verdicts and 2 on bad arguments or a
 * file that is not a results database. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <cmocka.h>

#include <sqlite3.h>

#include "helpers.h"
#include "results_db.h"

static sqlite3 *fresh_db(const char *name, char *path, size_t n)
{
    snprintf(path, n, "%s/%s", test_dir(), name);
    unlink(path);
    sqlite3 *db;
    rc_err err;
    if (db_open(path, &db, &err))
        fail_msg("%s", err.msg);
    return db;
}

/* A finished run; planned: one of its experiment's sweep points (the
 * plans table), the only runs a finding reads. */
static long add_any_run(sqlite3 *db, int planned, const char *exp, const char *scene_name,
                        const char *method, int vcpus, int width, double duration,
                        const char *extra_cols, const char *extra_vals)
{
    static int serial;
    if (planned) {
        char *plan = sqlite3_mprintf("INSERT INTO plans VALUES (%Q, %d, 'h%d', '%q %q %d')", exp,
                                     serial, serial, scene_name, method, vcpus);
        char *msg = NULL;
        if (sqlite3_exec(db, plan, NULL, NULL, &msg) != SQLITE_OK)
            fail_msg("%s: %s", plan, msg);
        sqlite3_free(plan);
    }
    char *sql = sqlite3_mprintf(
        "INSERT INTO runs (experiment, scene, method, vcpus, width, height, duration, "
        "config_hash, status, scheduling, placement, migration%s%s) VALUES (%Q, %Q, %Q, %d, %d, "
        "%d, %.17g, 'h%d', 'done', 'static', 'first_touch', 'off'%s%s)",
        extra_cols ? ", " : "", extra_cols ? extra_cols : "", exp, scene_name, method, vcpus, width,
        width, duration, serial++, extra_vals ? ", " : "", extra_vals ? extra_vals : "");
    char *msg = NULL;
    if (sqlite3_exec(db, sql, NULL, NULL, &msg) != SQLITE_OK)
        fail_msg("%s: %s", sql, msg);
    sqlite3_free(sql);
    return (long)sqlite3_last_insert_rowid(db);
}

static long add_run(sqlite3 *db, const char *exp, const char *scene_name, const char *method,
                    int vcpus, int width, double duration, const char *extra_cols,
                    const char *extra_vals)
{
    return add_any_run(db, 1, exp, scene_name, method, vcpus, width, duration, extra_cols,
                       extra_vals);
}

static void add_component(sqlite3 *db, long id, const char *comp, double events,
                          double seconds)
{
    char *sql = sqlite3_mprintf("INSERT INTO components VALUES (%ld, %Q, %.17g, %.17g, %.17g)",
                                id, comp, events, seconds, seconds > 0 ? events / seconds : 0);
    char *msg = NULL;
    if (sqlite3_exec(db, sql, NULL, NULL, &msg) != SQLITE_OK)
        fail_msg("%s: %s", sql, msg);
    sqlite3_free(sql);
}

/* The verdict `rcsim findings` gives finding id on db. */
static const char *verdict_of(const char *db, const char *id)
{
    const char *args[] = {"findings", "--db", db, NULL};
    static rcsim_outcome o;
    rcsim_exec(&o, NULL, 60, args);
    assert_int_equal(o.code, 0);
    char key[128];
    snprintf(key, sizeof key, "finding: %s ", id);
    const char *at = strstr(o.out, key);
    if (!at)
        fail_msg("no line for %s in:\n%s", id, o.out);
    static char v[16];
    sscanf(at + strlen(key), "%15s", v);
    return v;
}

/* Trace shares of the still second and of the path, for the teapot's and
 * the room's bottleneck rules: a component's seconds are what the rule
 * adds up. */
static void bottleneck_rules(void **state)
{
    (void)state;
    char path[512];
    sqlite3 *db = fresh_db("bottleneck.db", path, sizeof path);
    const double shares[2][2] = {{0.40, 0.14}, {0.96, 0.33}}; /* teapot, room: still, path */
    const char *scenes[2] = {"teapot", "room"};
    for (int s = 0; s < 2; s++)
        for (int d = 0; d < 2; d++) {
            long id = add_run(db, "findings", scenes[s], "parallel_rc", 31, 512, d ? 3.0 : 1.0,
                              NULL, NULL);
            add_component(db, id, "trace_rays", 100, shares[s][d]);
            add_component(db, id, "project_points", 100, 1 - shares[s][d]);
        }
    sqlite3_close(db);
    assert_string_equal(verdict_of(path, "teapot_reprojection_bound"), "holds");
    assert_string_equal(verdict_of(path, "room_trace_bound"), "holds");
    /* the teapot traces 60% of its still second: the rule fails */
    db = fresh_db("bottleneck2.db", path, sizeof path);
    for (int d = 0; d < 2; d++) {
        long id = add_run(db, "findings", "teapot", "parallel_rc", 31, 512, d ? 3.0 : 1.0, NULL,
                          NULL);
        add_component(db, id, "trace_rays", 100, d ? 0.2 : 0.6);
        add_component(db, id, "project_points", 100, d ? 0.8 : 0.4);
    }
    sqlite3_close(db);
    assert_string_equal(verdict_of(path, "teapot_reprojection_bound"), "fails");
    assert_string_equal(verdict_of(path, "room_trace_bound"), "no-data");
}

/* --ranges: the findings again on each end's runs of the sensitivity
 * table. The teapot's still-second trace share is 40% at the base and at
 * local_ns low, 60% at local_ns high (the rule fails there), 45% at
 * shadow_ray high; the room is recorded at the base only. */
static void rules_over_ranges(void **state)
{
    (void)state;
    char path[512];
    sqlite3 *db = fresh_db("ranges.db", path, sizeof path);
    assert_int_equal(sqlite3_exec(db, "CREATE TABLE sensitivity (parameter TEXT, level TEXT, "
                                      "value REAL, run_id INTEGER)",
                                  NULL, NULL, NULL),
                     SQLITE_OK);
    struct {
        const char *param, *level;
        double value, still;
    } ends[] = {{"local_ns", "base", 0.02, 0.40},   {"shadow_ray", "base", 1800, 0.40},
                {"local_ns", "low", 0.01, 0.40},    {"local_ns", "high", 0.1, 0.60},
                {"shadow_ray", "high", 2700, 0.45}, {"local_ns", "probe", 0.06, 0.55},
                {"local_ns", "probe", 0.04, 0.45}};
    for (size_t e = 0; e < sizeof ends / sizeof ends[0]; e++)
        for (int d = 0; d < 2; d++) {
            long id = add_run(db, "findings", "teapot", "parallel_rc", 31, 512, d ? 3.0 : 1.0,
                              NULL, NULL);
            double share = d ? 0.14 : ends[e].still;
            add_component(db, id, "trace_rays", 100, share);
            add_component(db, id, "project_points", 100, 1 - share);
            char *sql = sqlite3_mprintf("INSERT INTO sensitivity VALUES (%Q, %Q, %.17g, %ld)",
                                        ends[e].param, ends[e].level, ends[e].value, id);
            assert_int_equal(sqlite3_exec(db, sql, NULL, NULL, NULL), SQLITE_OK);
            sqlite3_free(sql);
        }
    /* runs outside the sensitivity table do not count: a failing one */
    long stray = add_run(db, "findings", "teapot", "parallel_rc", 31, 512, 1.0, NULL, NULL);
    add_component(db, stray, "trace_rays", 100, 0.9);
    add_component(db, stray, "project_points", 100, 0.1);
    sqlite3_close(db);
    const char *args[] = {"findings", "--db", path, "--ranges", NULL};
    rcsim_outcome o;
    rcsim_exec(&o, NULL, 60, args);
    assert_int_equal(o.code, 0);
    const char *line = strstr(o.out, "finding: teapot_reprojection_bound over the ranges: ");
    if (!line)
        fail_msg("%s", o.out);
    char text[512];
    sscanf(line, "%511[^\n]", text);
    /* the base holds; local_ns high fails, and of the probes between (as
     * rcsim sensitivity bisects) 0.04 holds and 0.06 fails (values that
     * SQLite's reading of 17 digits need not give back exactly);
     * shadow_ray holds at both of its values */
    if (!strstr(text, "holds at the base; fails for local_ns >= 0.06 (holds at 0.04; of 0.01 to "
                      "0.1)"))
        fail_msg("%s", text);
    assert_null(strstr(text, "shadow_ray"));
    assert_non_null(strstr(o.out, "finding: room_trace_bound over the ranges: no-data"));
    /* the views were temporary: the plain command still sees every run
     * (the newest still-second run is the stray one, which fails) */
    assert_string_equal(verdict_of(path, "teapot_reprojection_bound"), "fails");
    /* a database without the table says so */
    db = fresh_db("noranges.db", path, sizeof path);
    sqlite3_close(db);
    rcsim_exec(&o, NULL, 60, args);
    assert_int_equal(o.code, 0);
    assert_non_null(strstr(o.out, "no sensitivity table"));
}

/* A run of exp with the given scheduler, samples/s and longest tile wait. */
static void add_sched_run(sqlite3 *db, const char *exp, const char *sched, int vcpus,
                          double samples, double wait)
{
    const char *scene_name = strcmp(exp, "sched") == 0 ? "teapot" : "room";
    char vals[96];
    snprintf(vals, sizeof vals, "%.17g, %.17g", samples, wait);
    long id = add_run(db, exp, scene_name, "parallel_rc", vcpus, 512, 1.0,
                      "samples_per_s, longest_tile_wait", vals);
    char *sql = sqlite3_mprintf("UPDATE runs SET scheduling = %Q WHERE id = %ld", sched, id);
    assert_int_equal(sqlite3_exec(db, sql, NULL, NULL, NULL), SQLITE_OK);
    sqlite3_free(sql);
}

/* A sched run with migration on: its longest tile wait. */
static void add_migrating_run(sqlite3 *db, const char *sched, double wait)
{
    add_sched_run(db, "sched", sched, 31, 1.3e6, wait);
    char *sql = sqlite3_mprintf("UPDATE runs SET migration = 'on' WHERE id = %lld",
                                (long long)sqlite3_last_insert_rowid(db));
    assert_int_equal(sqlite3_exec(db, sql, NULL, NULL, NULL), SQLITE_OK);
    sqlite3_free(sql);
}

/* Uneven work (imbalance at 31, 63, 255) and even work (sched at 31):
 * dynamic against static, and locality against the better of the two. */
static void scheduling_rules(void **state)
{
    (void)state;
    const int counts[3] = {31, 63, 255};
    for (int good = 0; good < 2; good++) {
        char path[512];
        sqlite3 *db = fresh_db(good ? "sched-good.db" : "sched-bad.db", path, sizeof path);
        for (int i = 0; i < 3; i++) {
            double c = counts[i];
            add_sched_run(db, "imbalance", "static", counts[i], 1e4 * c, 0.08);
            /* bad: at 255, dynamic's longest wait no shorter, its samples/s equal */
            add_sched_run(db, "imbalance", "dynamic", counts[i], good ? 1.01e4 * c : 1e4 * c,
                          good || i < 2 ? 0.06 : 0.08);
            /* locality 1.04x the shorter wait; bad: 1.06x at 63 */
            add_sched_run(db, "imbalance", "locality", counts[i], 1e4 * c,
                          !good && i == 1 ? 1.06 * 0.06 : 1.04 * 0.06);
        }
        add_sched_run(db, "sched", "static", 31, 1.35e6, 0.1);
        add_sched_run(db, "sched", "dynamic", 31, 1.19e6, 0.1);
        add_sched_run(db, "sched", "locality", 31, 1.30e6, 0.1); /* 0.963x */
        /* migration on: locality 1.02x dynamic's shorter wait */
        add_migrating_run(db, "static", 5.63e-3);
        add_migrating_run(db, "dynamic", 4.94e-3);
        add_migrating_run(db, "locality", 1.02 * 4.94e-3);
        sqlite3_close(db);
        const char *want = good ? "holds" : "fails";
        assert_string_equal(verdict_of(path, "dynamic_evens_uneven_work"), want);
        assert_string_equal(verdict_of(path, "dynamic_more_samples_uneven"), want);
        assert_string_equal(verdict_of(path, "locality_best_of_both"), want);
    }
    /* all as in the good case but with migration on, where locality's
     * tiles starve (109 ms, 22x dynamic's wait): it fails */
    {
        char mpath[512];
        sqlite3 *mdb = fresh_db("sched-mig.db", mpath, sizeof mpath);
        for (int i = 0; i < 3; i++) {
            double c = counts[i];
            add_sched_run(mdb, "imbalance", "static", counts[i], 1e4 * c, 0.08);
            add_sched_run(mdb, "imbalance", "dynamic", counts[i], 1.01e4 * c, 0.06);
            add_sched_run(mdb, "imbalance", "locality", counts[i], 1e4 * c, 1.04 * 0.06);
        }
        add_sched_run(mdb, "sched", "static", 31, 1.35e6, 0.1);
        add_sched_run(mdb, "sched", "dynamic", 31, 1.19e6, 0.1);
        add_sched_run(mdb, "sched", "locality", 31, 1.30e6, 0.1);
        add_migrating_run(mdb, "static", 5.63e-3);
        add_migrating_run(mdb, "dynamic", 4.94e-3);
        add_migrating_run(mdb, "locality", 109.3e-3);
        sqlite3_close(mdb);
        assert_string_equal(verdict_of(mpath, "locality_best_of_both"), "fails");
        assert_string_equal(verdict_of(mpath, "dynamic_evens_uneven_work"), "holds");
    }
    /* every wait the same, and the even case below 0.95x: locality fails,
     * and so does dynamic's shorter wait */
    char path[512];
    sqlite3 *db = fresh_db("sched-even.db", path, sizeof path);
    for (int i = 0; i < 3; i++)
        for (int k = 0; k < 3; k++)
            add_sched_run(db, "imbalance", k == 0 ? "static" : k == 1 ? "dynamic" : "locality",
                          counts[i], 1e4, 0.06);
    add_sched_run(db, "sched", "static", 31, 1.35e6, 0.1);
    add_sched_run(db, "sched", "dynamic", 31, 1.19e6, 0.1);
    add_sched_run(db, "sched", "locality", 31, 1.25e6, 0.1); /* 0.926x */
    for (int k = 0; k < 3; k++)
        add_migrating_run(db, k == 0 ? "static" : k == 1 ? "dynamic" : "locality", 0.06);
    sqlite3_close(db);
    assert_string_equal(verdict_of(path, "locality_best_of_both"), "fails");
    assert_string_equal(verdict_of(path, "dynamic_evens_uneven_work"), "fails");
    /* a run without its measure: no-data, not a verdict */
    db = fresh_db("sched-none.db", path, sizeof path);
    add_run(db, "imbalance", "room", "parallel_rc", 31, 512, 1.0, NULL, NULL);
    sqlite3_close(db);
    assert_string_equal(verdict_of(path, "dynamic_evens_uneven_work"), "no-data");
}

/* fig4's scaling rules on rates at 1 and at the most renderers. */
/* The predictions: scale64 from 31 to 63 renderers, scale512 from 31 to
 * 511 at its largest size (the smaller one, where tiles run out, is not
 * read). Linear from 31 is x2.03 and x16.48; the rules ask 0.9 of it. */
static void prediction_rules(void **state)
{
    (void)state;
    for (int good = 0; good < 2; good++) {
        char path[512];
        sqlite3 *db = fresh_db(good ? "predict-good.db" : "predict-bad.db", path, sizeof path);
        const struct {
            const char *exp;
            int vcpus, width;
            double samples, points;
        } runs[] = {{"scale64", 31, 512, 1e6, 3e7},
                    {"scale64", 63, 512, good ? 1.9e6 : 1.7e6, 6e7},
                    {"scale512", 31, 1024, 1e6, 3e7},
                    {"scale512", 511, 1024, good ? 15e6 : 14e6, 4.9e8},
                    {"scale512", 31, 512, 1e6, 3e7},
                    {"scale512", 511, 512, 4e6, 1e8}};
        for (size_t i = 0; i < sizeof runs / sizeof runs[0]; i++) {
            char vals[96];
            snprintf(vals, sizeof vals, "%.17g, %.17g", runs[i].samples, runs[i].points);
            add_run(db, runs[i].exp, "teapot", "parallel_rc", runs[i].vcpus, runs[i].width, 1.0,
                    "samples_per_s, points_per_s", vals);
        }
        sqlite3_close(db);
        const char *want = good ? "holds" : "fails";
        assert_string_equal(verdict_of(path, "scaling_beyond_31"), want);
        assert_string_equal(verdict_of(path, "scaling_to_511"), want);
    }
}

static void scaling_rules(void **state)
{
    (void)state;
    char path[512];
    sqlite3 *db = fresh_db("scaling.db", path, sizeof path);
    long one = add_run(db, "fig4", "teapot", "parallel_rc", 1, 512, 3, NULL, NULL);
    long many = add_run(db, "fig4", "teapot", "parallel_rc", 31, 512, 3, NULL, NULL);
    /* a larger image the rules do not read: the smaller size is fig4's */
    long big = add_run(db, "fig4", "teapot", "parallel_rc", 1, 1024, 3, NULL, NULL);
    add_component(db, big, "project_points", 1, 1); /* would break flatness if read */
    const struct {
        const char *comp;
        double one, many;
    } rates[] = {{"project_points", 7e6, 7.5e6}, {"depth_test", 12e6, 11e6},
                 {"trace_rays", 1e5, 1.1e5},     {"clear_tile", 67e6, 83e6},
                 {"add_points", 18e6, 11e6}};
    for (size_t i = 0; i < sizeof rates / sizeof rates[0]; i++) {
        add_component(db, one, rates[i].comp, rates[i].one, 1);
        add_component(db, many, rates[i].comp, rates[i].many, 1);
    }
    sqlite3_close(db);
    assert_string_equal(verdict_of(path, "components_scale"), "holds");
    assert_string_equal(verdict_of(path, "clear_tile_superlinear"), "holds");
    assert_string_equal(verdict_of(path, "add_points_sublinear"), "holds");
    /* depth_test at 31 renderers half of 1 renderer's: not flat */
    db = fresh_db("scaling2.db", path, sizeof path);
    one = add_run(db, "fig4", "teapot", "parallel_rc", 1, 512, 3, NULL, NULL);
    many = add_run(db, "fig4", "teapot", "parallel_rc", 31, 512, 3, NULL, NULL);
    for (size_t i = 0; i < sizeof rates / sizeof rates[0]; i++) {
        add_component(db, one, rates[i].comp, rates[i].one, 1);
        add_component(db, many, rates[i].comp,
                      strcmp(rates[i].comp, "depth_test") == 0 ? rates[i].one / 2 : rates[i].one,
                      1);
    }
    sqlite3_close(db);
    assert_string_equal(verdict_of(path, "components_scale"), "fails");
    assert_string_equal(verdict_of(path, "clear_tile_superlinear"), "fails");
    assert_string_equal(verdict_of(path, "add_points_sublinear"), "fails");
}

/* The order of the methods in samples per second. */
static void method_order_rules(void **state)
{
    (void)state;
    char path[512];
    sqlite3 *db = fresh_db("order.db", path, sizeof path);
    const char *exps[2] = {"fig7", "fig8"}, *scenes[2] = {"teapot", "room"};
    const int counts[3] = {8, 16, 31};
    for (int e = 0; e < 2; e++)
        for (int k = 0; k < 3; k++) {
            const char *methods[3] = {"rtrt", "parallel_rc", "frameless"};
            const double per[3] = {3e5, 2e5, 1e5}; /* the seed's order */
            for (int m = 0; m < 3; m++) {
                char v[64];
                snprintf(v, sizeof v, "%.17g", per[m] * counts[k]);
                add_run(db, exps[e], scenes[e], methods[m], counts[k], 512, 3, "samples_per_s", v);
            }
        }
    sqlite3_close(db);
    assert_string_equal(verdict_of(path, "rtrt_most_samples"), "holds");
    assert_string_equal(verdict_of(path, "parallel_rc_beats_frameless"), "holds");
    /* frameless ahead of the render cache at one count: the rule fails */
    db = fresh_db("order.db", path, sizeof path); /* the same file, anew */
    for (int e = 0; e < 2; e++)
        for (int k = 0; k < 3; k++) {
            const char *methods[3] = {"rtrt", "parallel_rc", "frameless"};
            double per[3] = {3e5, 2e5, 1e5};
            if (e == 1 && k == 2)
                per[2] = 2.5e5;
            for (int m = 0; m < 3; m++) {
                char v[64];
                snprintf(v, sizeof v, "%.17g", per[m] * counts[k]);
                add_run(db, exps[e], scenes[e], methods[m], counts[k], 512, 3, "samples_per_s", v);
            }
        }
    sqlite3_close(db);
    assert_string_equal(verdict_of(path, "rtrt_most_samples"), "holds");
    assert_string_equal(verdict_of(path, "parallel_rc_beats_frameless"), "fails");
}

/* The whole output of `rcsim findings` on db (malloc'ed). */
static char *findings_text(const char *db)
{
    const char *args[] = {"findings", "--db", db, NULL};
    rcsim_outcome o;
    rcsim_exec(&o, NULL, 60, args);
    assert_int_equal(o.code, 0);
    return strdup(o.out);
}

static void exec_sql(sqlite3 *db, const char *sql)
{
    char *msg = NULL;
    if (sqlite3_exec(db, sql, NULL, NULL, &msg) != SQLITE_OK)
        fail_msg("%s: %s", sql, msg);
}

/* A finding reads exactly its experiments' planned runs. Every run of
 * the databases above gets a newer variant (same experiment, another
 * config hash, as another machine file or a --set would give) whose
 * numbers would turn the verdicts: trace_rays 50 times slower, every
 * rate a hundredth, remote misses and tile waits up 100 times. Not one
 * line of the output changes. Then a planned run deleted makes its
 * finding no-data, naming it. */
static void variant_runs_change_nothing(void **state)
{
    (void)state;
    static const char *const files[] = {"bottleneck.db", "bottleneck2.db", "sched-even.db",
                                        "scaling.db", "scaling2.db", "order.db"};
    for (size_t f = 0; f < sizeof files / sizeof files[0]; f++) {
        char path[512];
        snprintf(path, sizeof path, "%s/%s", test_dir(), files[f]);
        char *before = findings_text(path);
        sqlite3 *db;
        assert_int_equal(sqlite3_open(path, &db), SQLITE_OK);
        exec_sql(db,
                 "CREATE TEMP TABLE v AS SELECT * FROM runs;"
                 "UPDATE v SET id = id + 100000, config_hash = config_hash || 'v',"
                 " samples_per_s = samples_per_s * 0.01, points_per_s = points_per_s * 0.01,"
                 " display_fps = display_fps * 0.5, longest_tile_wait = longest_tile_wait * 100;"
                 "INSERT INTO runs SELECT * FROM v;"
                 "CREATE TEMP TABLE c AS SELECT * FROM components;"
                 "UPDATE c SET run_id = run_id + 100000, events_per_s_per_proc ="
                 " events_per_s_per_proc * 0.01, virtual_seconds = virtual_seconds *"
                 " CASE component WHEN 'trace_rays' THEN 50 ELSE 1 END;"
                 "INSERT INTO components SELECT * FROM c;"
                 "CREATE TEMP TABLE p AS SELECT * FROM vcpus;"
                 "UPDATE p SET run_id = run_id + 100000, remote_misses_1hop ="
                 " 100 * (remote_misses_1hop + 1);"
                 "INSERT INTO vcpus SELECT * FROM p;");
        sqlite3_close(db);
        char *after = findings_text(path);
        assert_string_equal(after, before);
        free(before);
        free(after);
    }
    char path[512];
    snprintf(path, sizeof path, "%s/bottleneck.db", test_dir());
    sqlite3 *db;
    assert_int_equal(sqlite3_open(path, &db), SQLITE_OK);
    exec_sql(db, "DELETE FROM components WHERE run_id IN (SELECT id FROM runs WHERE scene = "
                 "'teapot' AND duration = 1.0 AND id < 100000);"
                 "DELETE FROM runs WHERE scene = 'teapot' AND duration = 1.0 AND id < 100000;");
    sqlite3_close(db);
    assert_string_equal(verdict_of(path, "teapot_reprojection_bound"), "no-data");
    assert_string_equal(verdict_of(path, "room_trace_bound"), "holds");
    char *text = findings_text(path);
    const char *line = strstr(text, "finding: teapot_reprojection_bound ");
    assert_non_null(line);
    const char *end = strchr(line, '\n');
    char *missing = strstr(line, "findings: 1 of 4 planned runs missing: teapot parallel_rc 31");
    assert_true(missing && missing < end);
    free(text);
}

/* The command itself: an empty results database gives every finding
 * no-data with exit 0; bad arguments and foreign files exit 2; the file
 * is never written. */
static void command_reads_only(void **state)
{
    (void)state;
    char path[512];
    sqlite3 *db = fresh_db("empty.db", path, sizeof path);
    sqlite3_close(db);
    const char *args[] = {"findings", "--db", path, NULL};
    rcsim_outcome o;
    rcsim_exec(&o, NULL, 60, args);
    assert_int_equal(o.code, 0);
    int lines = 0, nodata = 0;
    for (const char *p = o.out; (p = strstr(p, "finding: ")); p++, lines++)
        nodata += strncmp(strchr(p + 9, ' ') + 1, "no-data", 7) == 0;
    assert_true(lines >= 19);
    assert_int_equal(nodata, lines);
    /* no NaN reaches the output: a finding without runs shows no numbers */
    assert_null(strstr(o.out, "nan"));
    const char *bad[] = {"findings", "--nonsense", NULL};
    rcsim_exec(&o, NULL, 60, bad);
    assert_int_equal(o.code, 2);
    const char *missing[] = {"findings", "--db", "/nonexistent/x.db", NULL};
    rcsim_exec(&o, NULL, 60, missing);
    assert_int_equal(o.code, 2);
    const char *text = write_text("notadb.db", "plain text, not SQLite\n");
    const char *foreign[] = {"findings", "--db", text, NULL};
    rcsim_exec(&o, NULL, 60, foreign);
    assert_int_equal(o.code, 2);
    char *after = read_all(text);
    assert_string_equal(after, "plain text, not SQLite\n");
    free(after);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(bottleneck_rules),
        cmocka_unit_test(rules_over_ranges),
        cmocka_unit_test(scaling_rules),
        cmocka_unit_test(prediction_rules),
        cmocka_unit_test(scheduling_rules),
        cmocka_unit_test(method_order_rules),
        cmocka_unit_test(command_reads_only),
        cmocka_unit_test(variant_runs_change_nothing),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
