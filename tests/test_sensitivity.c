/* test_sensitivity.c - the sensitivity analysis: ranges read from a
 * machine file's comments (and refused with file, line and key when they
 * cannot be), a variant that differs from its file in one value only, and
 * `rcsim sensitivity` end to end: the runs at each end, the table that
 * names them, a second call that runs nothing, --emit-jobs, and bad input
 * that writes nothing. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <cmocka.h>

#include <limits.h>
#include <math.h>
#include <sqlite3.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "dbq.h"
#include "helpers.h"
#include "run.h"
#include "sensitivity.h"

static char machine32[PATH_MAX], teapot[PATH_MAX];

static int setup(void **state)
{
    (void)state;
    if (!realpath("configs/machines/origin3800-32.ini", machine32) ||
        !realpath("configs/scenes/teapot.ini", teapot))
        return -1;
    return 0;
}

/* The shipped machine files: every estimate has a range around its value. */
static void shipped_ranges(void **state)
{
    (void)state;
    const char *files[] = {"configs/machines/origin3800-32.ini",
                           "configs/machines/origin3800-64.ini"};
    for (int f = 0; f < 2; f++) {
        sens_machine m;
        rc_err err;
        if (sens_machine_read(files[f], &m, &err))
            fail_msg("%s", err.msg);
        /* the list, at least */
        const char *need[] = {"local_ns",       "remote_factor",     "hop_ns",
                              "l2_hit_cycles",  "message_cycles",    "lock_cycles",
                              "node_bandwidth_gbs", "outstanding_misses", "primary_ray",
                              "shadow_ray",     "newton_iter",       "point_transform",
                              "ztest",          "migration_probability"};
        for (size_t i = 0; i < sizeof need / sizeof need[0]; i++) {
            const sens_param *p = sens_find(&m, need[i]);
            if (!p)
                fail_msg("%s: %s has no range", files[f], need[i]);
            assert_true(p->low <= p->base && p->base <= p->high && p->low < p->high);
        }
        const sens_param *l = sens_find(&m, "local_ns");
        assert_string_equal(l->section, "memory");
        assert_true(l->base == 300 && l->low == 250 && l->high == 350);
        assert_string_equal(sens_find(&m, "newton_iter")->section, "costs");
        assert_null(sens_find(&m, "cpus")); /* from a source, no range */
        sens_machine_free(&m);
    }
}

/* origin3800-32.ini with the line of `key = ` replaced by line, as m.ini;
 * *lineno is that line's number. */
static const char *machine_line(const char *key, const char *line, int *lineno)
{
    char *text = read_all("configs/machines/origin3800-32.ini");
    assert_non_null(text);
    char head[80];
    snprintf(head, sizeof head, "\n%s = ", key);
    char *at = strstr(text, head);
    assert_non_null(at);
    at++;
    *lineno = 1;
    for (const char *p = text; p < at; p++)
        *lineno += *p == '\n';
    const char *end = strchr(at, '\n');
    size_t room = strlen(text) + strlen(line) + 1;
    char *out = malloc(room);
    assert_non_null(out);
    snprintf(out, room, "%.*s%s%s", (int)(at - text), text, line, end);
    const char *path = write_text("m.ini", out);
    free(out);
    free(text);
    return path;
}

/* A range is a value of the file ("VALUE [LOW, HIGH]"), read where the
 * loader reads the value; a variant is the file with that value replaced
 * and its range gone, nothing else. */
static void variant_changes_one_value(void **state)
{
    (void)state;
    int line;
    const char *path = machine_line("local_ns", "local_ns = 300\t[250 , 350.5]   ; estimate: why",
                                    &line);
    sens_machine m;
    rc_err err;
    if (sens_machine_read(path, &m, &err))
        fail_msg("%s", err.msg);
    const sens_param *p = sens_find(&m, "local_ns");
    assert_non_null(p);
    assert_true(p->line == line && p->base == 300 && p->low == 250 && p->high == 350.5);
    assert_string_equal(p->section, "memory");
    /* the params come in file order */
    for (int i = 1; i < m.nparams; i++)
        assert_true(m.params[i - 1].line < m.params[i].line);
    char *v = sens_variant_text(&m, p, 250);
    char *want = read_all(machine_line("local_ns", "local_ns = 250   ; estimate: why", &line));
    assert_string_equal(v, want);
    free(v);
    free(want);
    sens_machine_free(&m);
}

static void bad_ranges_name_line_and_key(void **state)
{
    (void)state;
    struct {
        const char *key, *line, *said;
    } cases[] = {
        {"local_ns", "local_ns = 400 [250, 350] ; estimate", "[memory] local_ns = '400': the range [250, 350] does not hold the value 400"},
        {"local_ns", "local_ns = 300 [250] ; estimate", "local_ns = '300 [250]': a range is written after the value as [LOW, HIGH], two numbers"},
        {"hop_ns", "hop_ns = 50 [25, nope]", "hop_ns = '50 [25, nope]': a range is written"},
        {"hop_ns", "hop_ns = 50 [25, 100] 7", "hop_ns = '50 [25, 100] 7': a range is written"},
        {"local_ns", "local_ns = fast [250, 350]", "[memory] local_ns = 'fast': not a finite number"},
        {"l2_ways", "l2_ways = 2 [1.5, 4]", "[memory] l2_ways = '2': the range [1.5, 4] leaves what the key allows (whole numbers, 1 to 64)"},
        {"ztest", "ztest = 8 [-1, 12]", "[costs] ztest = '8': the range [-1, 12] leaves what the key allows"},
        {"name", "name = origin [1, 2]", "[machine] name = 'origin': a range [LOW, HIGH] is only for"},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        int line;
        const char *path = machine_line(cases[i].key, cases[i].line, &line);
        sens_machine m;
        rc_err err = {""};
        assert_int_equal(sens_machine_read(path, &m, &err), -1);
        char where[64];
        snprintf(where, sizeof where, "m.ini:%d: ", line);
        if (!strstr(err.msg, cases[i].said) || !strstr(err.msg, where))
            fail_msg("case %zu: said '%s', expected '%s%s'", i, err.msg, where, cases[i].said);
    }
    /* prose that says "range" is not a range, as a range in a comment was */
    int line;
    const char *path = machine_line("local_ns", "local_ns = 300 ; estimate, range 250 350", &line);
    sens_machine m;
    rc_err err;
    if (sens_machine_read(path, &m, &err))
        fail_msg("%s", err.msg);
    assert_null(sens_find(&m, "local_ns"));
    assert_non_null(sens_find(&m, "hop_ns"));
    sens_machine_free(&m);
    /* a range on a run key is refused at its line as well */
    char text[2 * PATH_MAX + 128];
    snprintf(text, sizeof text,
             "[run]\nscene = %s\nvcpus = 4 [1, 8]\nmachine = %s\nsize = 32\n"
             "method = parallel_rc\nduration = 0.1\n",
             teapot, machine32);
    const char *exp = write_text("e.ini", text);
    run_config rc;
    assert_int_equal(run_config_load(exp, NULL, 0, &rc, &err), -1);
    if (!strstr(err.msg, "e.ini:3: [run] vcpus = '4': a range [LOW, HIGH] is only for"))
        fail_msg("said '%s'", err.msg);
}

/* Two parameters over a two-run experiment: 2 base runs and 2 x 2 x 2
 * variant runs; 2 x 3 x 2 rows, each level's value as the file says; a
 * dearer miss or Newton step makes fewer samples a second. */
static void end_to_end(void **state)
{
    (void)state;
    char text[4 * PATH_MAX];
    snprintf(text, sizeof text,
             "[run]\nscene = %s\nmachine = %s\nmethod = parallel_rc\nvcpus = 2, 3\nsize = 32\n"
             "tile_size = 8\nduration = 0.3\n[display]\nframe_interval = 1\n",
             teapot, machine32);
    const char *cfg = write_text("tiny.ini", text);
    char db[PATH_MAX], shards[PATH_MAX];
    snprintf(db, sizeof db, "%s/out/sens.db", test_dir());
    snprintf(shards, sizeof shards, "%s/shards", test_dir());
    /* bad input first: nothing is written, not even the folder */
    rcsim_outcome o;
    const char *bad[] = {"sensitivity", cfg, "--params", "local_ns,warp", "--db", db, NULL};
    rcsim_exec(&o, NULL, 60, bad);
    assert_int_equal(o.code, 2);
    assert_non_null(strstr(o.err, "warp has no range in"));
    const char *bad_jobs[] = {"sensitivity", cfg, "--jobs", "0", "--db", db, NULL};
    rcsim_exec(&o, NULL, 60, bad_jobs);
    assert_int_equal(o.code, 2);
    assert_non_null(strstr(o.err, "--jobs"));
    char outdir[PATH_MAX];
    snprintf(outdir, sizeof outdir, "%s/out", test_dir());
    struct stat st;
    assert_int_equal(stat(outdir, &st), -1);
    /* the jobs, one per run not yet done: 2 + 2 x 2 x 2 */
    const char *emit[] = {"sensitivity", cfg, "--params", "local_ns,newton_iter", "--db", db,
                          "--emit-jobs", "--shard-dir", shards, NULL};
    rcsim_exec(&o, NULL, 60, emit);
    assert_int_equal(o.code, 0);
    int lines = 0;
    for (const char *p = o.out; (p = strchr(p, '\n')); p++)
        lines++;
    assert_int_equal(lines, 10);
    assert_non_null(strstr(o.out, "origin3800-32.newton_iter.high.ini --only "));
    /* then the runs themselves */
    const char *args[] = {"sensitivity", cfg, "--params", "local_ns,newton_iter", "--db", db, NULL};
    rcsim_exec(&o, NULL, 300, args);
    if (o.code != 0)
        fail_msg("exit %d: %s", o.code, o.err);
    assert_non_null(strstr(o.out, "12 rows in the sensitivity table"));
    sqlite3 *h;
    assert_int_equal(sqlite3_open_v2(db, &h, SQLITE_OPEN_READONLY, NULL), SQLITE_OK);
    assert_int_equal(dbq_long(h, "SELECT count(*) FROM runs"), 10);
    assert_int_equal(dbq_long(h, "SELECT count(*) FROM sensitivity"), 12);
    assert_int_equal(dbq_long(h, "SELECT count(DISTINCT run_id) FROM sensitivity"), 10);
    /* a variant is not the experiment's sweep: no plan, so the findings
     * never judge one as the experiment's run */
    assert_int_equal(dbq_long(h, "SELECT count(*) FROM plans"), 0);
    assert_true(dbq_double(h, "SELECT value FROM sensitivity WHERE parameter = 'local_ns' AND "
                                "level = 'low' LIMIT 1") == 250);
    assert_true(dbq_double(h, "SELECT value FROM sensitivity WHERE parameter = 'newton_iter' "
                                "AND level = 'high' LIMIT 1") == 375);
    /* the base runs are the experiment's own, shared by both parameters */
    assert_int_equal(dbq_long(h, "SELECT count(*) FROM sensitivity WHERE level = 'base'"), 4);
    assert_int_equal(dbq_long(h, "SELECT count(DISTINCT run_id) FROM sensitivity WHERE level = "
                              "'base'"),
                     2);
    for (int v = 2; v <= 3; v++) {
        char sql[512];
        const char *keys[] = {"local_ns", "newton_iter"};
        for (int k = 0; k < 2; k++) {
            double y[3];
            const char *levels[] = {"low", "base", "high"};
            for (int l = 0; l < 3; l++) {
                snprintf(sql, sizeof sql,
                         "SELECT r.samples_per_s FROM sensitivity s JOIN runs r ON r.id = "
                         "s.run_id WHERE s.parameter = '%s' AND s.level = '%s' AND r.vcpus = %d",
                         keys[k], levels[l], v);
                y[l] = dbq_double(h, sql);
            }
            assert_true(y[0] > y[1] && y[1] > y[2]);
        }
    }
    sqlite3_close(h);
    /* the tornado plots (one per renderer count) and the band draw data */
    char cmd[3 * PATH_MAX], png[2 * PATH_MAX];
    snprintf(cmd, sizeof cmd, "sh plots/draw.sh %s %s/plots > /dev/null", db, test_dir());
    assert_int_equal(system(cmd), 0);
    const char *figs[] = {"tiny_teapot_2_tornado", "tiny_teapot_3_tornado", "tiny_teapot_band"};
    for (int f = 0; f < 3; f++) {
        snprintf(png, sizeof png, "%s/plots/%s.png", test_dir(), figs[f]);
        int w, hh;
        unsigned char *rgb = png_rgb(png, &w, &hh);
        if (!rgb)
            fail_msg("%s missing or not a PNG", png);
        long colour = colour_count(rgb, w, hh); /* bars and lines, not the axes */
        free(rgb);
        if (colour < 500)
            fail_msg("%s: %ld coloured pixels: no data drawn", png, colour);
    }
    /* everything is done: a second call runs nothing, and writes the same table */
    rcsim_exec(&o, NULL, 300, args);
    assert_int_equal(o.code, 0);
    assert_non_null(strstr(o.out, "12 rows in the sensitivity table"));
    assert_null(strstr(o.out, " 1 run now"));
    assert_null(strstr(o.out, " 2 run now"));
}

/* A run key with a range (the ray budget, Walter et al.'s 1% to 10%) is
 * varied like a machine value: a --set of it at each end, no machine
 * variant file, and the table's rows at 0.01, 0.02 (the experiment's)
 * and 0.10; a larger budget traces more points. An experiment whose runs
 * take two budgets cannot vary it: exit 2, nothing written. */
static void run_key_ranges(void **state)
{
    (void)state;
    char text[4 * PATH_MAX];
    snprintf(text, sizeof text,
             "[run]\nscene = %s\nmachine = %s\nmethod = parallel_rc\nvcpus = 2\nsize = 32\n"
             "tile_size = 8\nduration = 0.3\n[display]\nframe_interval = 1\n",
             teapot, machine32);
    const char *cfg = write_text("budget.ini", text);
    char db[PATH_MAX];
    snprintf(db, sizeof db, "%s/budget/sens.db", test_dir());
    rcsim_outcome o;
    const char *args[] = {"sensitivity", cfg, "--params", "trace_fraction", "--db", db, NULL};
    rcsim_exec(&o, NULL, 300, args);
    if (o.code != 0)
        fail_msg("exit %d: %s", o.code, o.err);
    sqlite3 *h;
    assert_int_equal(sqlite3_open_v2(db, &h, SQLITE_OPEN_READONLY, NULL), SQLITE_OK);
    assert_int_equal(dbq_long(h, "SELECT count(*) FROM sensitivity"), 3);
    const char *levels[] = {"low", "base", "high"};
    const double want[] = {0.01, 0.02, 0.10};
    double traced[3];
    for (int l = 0; l < 3; l++) {
        char sql[400];
        snprintf(sql, sizeof sql, "SELECT value FROM sensitivity WHERE parameter = "
                                  "'trace_fraction' AND level = '%s'", levels[l]);
        assert_true(dbq_double(h, sql) == want[l]);
        snprintf(sql, sizeof sql, "SELECT r.points_traced FROM sensitivity s JOIN runs r ON r.id "
                                  "= s.run_id WHERE s.level = '%s'", levels[l]);
        traced[l] = dbq_double(h, sql);
        snprintf(sql, sizeof sql, "SELECT count(*) FROM sensitivity s JOIN runs r ON r.id = "
                                  "s.run_id WHERE s.level = '%s' AND r.config_text LIKE "
                                  "'%%trace_fraction = %g%%'", levels[l], want[l]);
        assert_int_equal(dbq_long(h, sql), 1);
    }
    assert_true(traced[0] < traced[1] && traced[1] < traced[2]);
    sqlite3_close(h);
    char vdir[PATH_MAX + 32];
    snprintf(vdir, sizeof vdir, "%s/budget/sensitivity", test_dir());
    struct stat st;
    assert_int_equal(stat(vdir, &st), 0);
    char cmd[PATH_MAX + 64];
    snprintf(cmd, sizeof cmd, "test -z \"$(ls %s)\"", vdir);
    assert_int_equal(system(cmd), 0); /* no machine variant for a run key */
    snprintf(text + strlen(text), sizeof text - strlen(text),
             "[render_cache]\ntrace_fraction = 0.02, 0.05\n");
    const char *two = write_text("budget2.ini", text);
    char db2[PATH_MAX];
    snprintf(db2, sizeof db2, "%s/budget2.db", test_dir());
    const char *bad[] = {"sensitivity", two, "--params", "trace_fraction", "--db", db2, NULL};
    rcsim_exec(&o, NULL, 60, bad);
    assert_int_equal(o.code, 2);
    assert_non_null(strstr(o.err, "trace_fraction: the experiment's runs take more than one"));
    assert_int_equal(stat(db2, &st), -1);
}

/* The flip point by hand: a finding that holds below a ray budget of
 * 0.031 and fails from there, bisected from the base 0.02 (holds)
 * toward the high end 0.10 (fails) to 5% of the range 0.01 to 0.10
 * (0.0045): 0.06 fails, 0.04 fails, 0.03 holds, 0.035 fails, 0.0325
 * fails, and the bracket [0.03, 0.0325] spans 0.0025. In whole numbers
 * (a batch of 256 to 4096, base 1024, turning at 3000, step 192): 2560
 * holds, 3328 fails, 2944 holds, 3136 fails, and [2944, 3136] spans 192. */
static double judged[16];
static int njudged;

static int budget_rule(double v, void *ctx)
{
    judged[njudged++] = v;
    return v < *(const double *)ctx ? 0 : 1; /* 0 holds, 1 fails */
}

static void flip_point_by_hand(void **state)
{
    (void)state;
    double turn = 0.031, a, b;
    njudged = 0;
    assert_int_equal(sens_bisect(0.02, 0.10, 0, 1, 0.05 * (0.10 - 0.01), 0, budget_rule, &turn,
                                 &a, &b),
                     0);
    const double want[] = {0.06, 0.04, 0.03, 0.035, 0.0325};
    assert_int_equal(njudged, 5);
    for (int i = 0; i < 5; i++)
        assert_true(fabs(judged[i] - want[i]) < 1e-15);
    assert_true(fabs(a - 0.03) < 1e-15 && fabs(b - 0.0325) < 1e-15);
    turn = 3000;
    njudged = 0;
    assert_int_equal(sens_bisect(1024, 4096, 0, 1, 0.05 * (4096 - 256), 1, budget_rule, &turn, &a,
                                 &b),
                     0);
    const double whole[] = {2560, 3328, 2944, 3136};
    assert_int_equal(njudged, 4);
    for (int i = 0; i < 4; i++)
        assert_true(judged[i] == whole[i]);
    assert_true(a == 2944 && b == 3136);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(shipped_ranges),
        cmocka_unit_test(variant_changes_one_value),
        cmocka_unit_test(bad_ranges_name_line_and_key),
        cmocka_unit_test(end_to_end),
        cmocka_unit_test(run_key_ranges),
        cmocka_unit_test(flip_point_by_hand),
    };
    return cmocka_run_group_tests(tests, setup, NULL);
}
