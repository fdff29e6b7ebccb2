/* test_identity.c - a run's identity from its values: a comment or a
 * reordering in any input file leaves its hash alone, a changed value
 * moves it; a database an older rcsim made, whose hashes came from its
 * files' text, is re-keyed on its first open for writing, or refused
 * where its texts cannot be re-keyed. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <cmocka.h>

#include <sqlite3.h>

#include "dbq.h"
#include "helpers.h"
#include "record.h"
#include "results_db.h"
#include "run.h"

/* A copy of a shipped config in the test folder, with `before` put ahead
 * of its text and `after` behind it (each may be ""). Returns its path. */
static const char *copy_with(const char *from, const char *name, const char *before,
                             const char *after)
{
    size_t n = 0;
    char *text = read_bytes(from, &n);
    assert_non_null(text);
    size_t room = strlen(before) + n + strlen(after) + 1;
    char *out = malloc(room);
    assert_non_null(out);
    snprintf(out, room, "%s%s%s", before, text, after);
    static char path[300];
    snprintf(path, sizeof path, "%s", write_text(name, out));
    free(out);
    free(text);
    return path;
}

/* An experiment on the scene and machine files given, with the [run]
 * lines extra; the hash a simulated run of it has. */
static void hash_of(const char *scene_file, const char *machine_file, const char *extra,
                    char hash[20])
{
    char text[2048];
    snprintf(text, sizeof text,
             "[run]\nscene = %s\nmachine = %s\nsize = 32\nmethod = parallel_rc\nvcpus = 2\nduration = 0.1\n%s"
             "\n[display]\nframe_interval = 0.3\n",
             scene_file, machine_file, extra);
    const char *cfg = write_text("exp.ini", text);
    run_config rc;
    rc_err err;
    if (run_config_load(cfg, NULL, 0, &rc, &err))
        fail_msg("%s", err.msg);
    record_run_hash(&rc, 0, hash);
}

static void comments_and_order_change_no_hash(void **state)
{
    (void)state;
    char scene_file[300], machine[300], base[20], h[20];
    snprintf(scene_file, sizeof scene_file, "%s",
             copy_with("configs/scenes/teapot.ini", "scene.ini", "", ""));
    snprintf(machine, sizeof machine, "%s",
             copy_with("configs/machines/origin3800-32.ini", "machine.ini", "", ""));
    hash_of(scene_file, machine, "", base);
    /* a comment line in each of the three files */
    copy_with("configs/machines/origin3800-32.ini", "machine.ini", "; a note\n\n", "\n; end\n");
    copy_with("configs/scenes/teapot.ini", "scene.ini", "# about the teapot\n", "; more\n");
    hash_of(scene_file, machine, "; the experiment's own comment\n", h);
    assert_string_equal(h, base);
    /* the same keys in another order: the experiment's, and a section of
     * the machine file moved to its end */
    hash_of(scene_file, machine, "", h);
    assert_string_equal(h, base);
    char *m = read_all("configs/machines/origin3800-32.ini");
    assert_non_null(m);
    char *costs = strstr(m, "\n[costs]");
    assert_non_null(costs);
    char *moved = malloc(strlen(m) + 2);
    assert_non_null(moved);
    snprintf(moved, strlen(m) + 2, "%s\n%.*s", costs + 1, (int)(costs - m), m);
    write_text("machine.ini", moved);
    free(moved);
    free(m);
    hash_of(scene_file, machine, "", h);
    assert_string_equal(h, base);
    /* a value changes it: in the machine file, the scene_file, the experiment */
    char *text = read_all("configs/machines/origin3800-32.ini");
    char *at = strstr(text, "\nl2_hit_cycles = ");
    assert_non_null(at);
    /* a range is the sensitivity's, not the run's: another one changes
     * no hash */
    char *range = strstr(at, "[10, 12]");
    assert_non_null(range);
    memcpy(range, "[ 9, 13]", 8);
    snprintf(machine, sizeof machine, "%s", write_text("machine2.ini", text));
    hash_of(scene_file, machine, "", h);
    assert_string_equal(h, base);
    at[strlen("\nl2_hit_cycles = 1")] = '2'; /* another hit time, 12 */
    write_text("machine2.ini", text);
    free(text);
    hash_of(scene_file, machine, "", h);
    assert_string_not_equal(h, base);
    snprintf(machine, sizeof machine, "%s/machine.ini", test_dir());
    text = read_all("configs/scenes/teapot.ini");
    at = strstr(text, "ambient = 0.06");
    assert_non_null(at);
    at[strlen("ambient = 0.0")] = '7';
    write_text("scene.ini", text);
    free(text);
    hash_of(scene_file, machine, "", h);
    assert_string_not_equal(h, base);
    copy_with("configs/scenes/teapot.ini", "scene.ini", "", "");
    hash_of(scene_file, machine, "seed = 2\n", h);
    assert_string_not_equal(h, base);
}

/* The identity text an older rcsim stored for the run whose text is now
 * `now`: its files as written, comments and all, named by path. */
static char *old_text_of(const char *now, const char *scene_file, const char *machine_file,
                         const char *comment)
{
    const char *scene_part = strstr(now, "\n# scene\n");
    const char *patch = strstr(now, "\n# patch file: ");
    assert_non_null(scene_part);
    assert_non_null(patch);
    char *scene_text = read_all(scene_file), *machine = read_all(machine_file);
    assert_non_null(scene_text);
    assert_non_null(machine);
    size_t room = strlen(now) + strlen(scene_text) + strlen(machine) + 4096;
    char *old = malloc(room);
    assert_non_null(old);
    snprintf(old, room, "%.*s\n# scene: %s\n%s\n# machine: %s\n%s%s\n# patch file: /x/y.inc, %s",
             (int)(scene_part - now), now, scene_file, scene_text, machine_file, comment, machine,
             patch + strlen("\n# patch file: "));
    free(scene_text);
    free(machine);
    return old;
}

static void exec_ok(sqlite3 *db, const char *sql)
{
    char *msg = NULL;
    if (sqlite3_exec(db, sql, NULL, NULL, &msg) != SQLITE_OK)
        fail_msg("%s: %s", sql, msg);
}

/* A database holding one run (a short one) and its plan, as this rcsim
 * writes it; *text_out is its identity text, hash its hash. */
static void one_run_database(const char *path, char **text_out, char hash[20], run_config *rc)
{
    char text[2048];
    snprintf(text, sizeof text,
             "[run]\nscene = configs/scenes/teapot.ini\nmachine = "
             "configs/machines/origin3800-32.ini\nsize = 32\nmethod = parallel_rc\nvcpus = 1\n"
             "duration = 0.05\n[display]\nframe_interval = 0.3\n");
    char cwd[PATH_MAX], cfg[PATH_MAX + 64];
    assert_non_null(getcwd(cwd, sizeof cwd));
    /* relative paths of a config resolve against its folder: write it here */
    snprintf(cfg, sizeof cfg, "%s/identity-exp.ini", cwd);
    FILE *f = fopen(cfg, "w");
    assert_non_null(f);
    fputs(text, f);
    fclose(f);
    rc_err err;
    int bad = run_config_load(cfg, NULL, 0, rc, &err);
    unlink(cfg);
    if (bad)
        fail_msg("%s", err.msg);
    scene s;
    assert_int_equal(scene_load(rc->scene_path, &s, &err), 0);
    run_result r;
    assert_int_equal(run_execute(rc, &s, 0, NULL, &r, &err), 0);
    unlink(path);
    sqlite3 *db;
    assert_int_equal(db_open(path, &db, &err), 0);
    *text_out = run_config_text(rc, 0);
    record_hash_hex(*text_out, hash);
    assert_true(db_write_run(db, rc, &s, &r, 0, *text_out, hash, &err) > 0);
    db_close(db);
    run_result_free(&r);
    scene_free(&s);
}

static void old_database_is_rekeyed(void **state)
{
    (void)state;
    char path[300], hash[20];
    snprintf(path, sizeof path, "%s/old.db", test_dir());
    char *now;
    run_config rc;
    one_run_database(path, &now, hash, &rc);
    /* made old: the stored texts as an older rcsim wrote them, two runs
     * that differed only in a comment of the machine file (the newer
     * kept), a plan naming the first and one naming a run never made */
    char *old1 = old_text_of(now, rc.scene_path, rc.machine_path, "; first\n");
    char *old2 = old_text_of(now, rc.scene_path, rc.machine_path, "; second\n");
    sqlite3 *raw;
    assert_int_equal(sqlite3_open(path, &raw), SQLITE_OK);
    char *sql = sqlite3_mprintf(
        "UPDATE runs SET id = 7, config_text = %Q, config_hash = 'aaaaaaaaaaaaaaaa';"
        "UPDATE components SET run_id = 7; UPDATE vcpus SET run_id = 7;"
        "UPDATE frames SET run_id = 7;"
        "INSERT INTO runs SELECT 3, experiment, scene, scene_path, method, vcpus, width, height,"
        " tile_size, scheduling, placement, migration, sync, quantum, seed, machine, duration,"
        " mode, 'bbbbbbbbbbbbbbbb', virtual_seconds, host_seconds, samples_per_s, points_per_s,"
        " display_fps, load_imbalance, frames_shown, points_traced, points_held,"
        " points_in_flight, evicted_age, evicted_behind, evicted_offscreen, evicted_occluded,"
        " evicted_replaced, evicted_capacity, status, %Q, rcsim_version, host, created_at,"
        " path_start, repetition, longest_tile_wait FROM runs WHERE id = 7;"
        "INSERT INTO components SELECT 3, component, events, virtual_seconds,"
        " events_per_s_per_proc FROM components WHERE run_id = 7;"
        "INSERT INTO plans VALUES ('exp', 0, 'aaaaaaaaaaaaaaaa', 'vcpus=1');"
        "INSERT INTO plans VALUES ('gone', 0, 'cccccccccccccccc', 'vcpus=2');"
        "PRAGMA user_version = 0;",
        old1, old2);
    exec_ok(raw, sql);
    sqlite3_free(sql);
    sqlite3_close(raw);
    /* a read-only open changes nothing */
    sqlite3 *db;
    rc_err err;
    assert_int_equal(db_open_readonly(path, &db, &err), 0);
    assert_int_equal(dbq_long(db, "SELECT count(*) FROM runs"), 2);
    db_close(db);
    /* the first open for writing re-keys */
    assert_int_equal(db_open(path, &db, &err), 0);
    assert_int_equal(dbq_long(db, "SELECT count(*) FROM runs"), 1);
    assert_int_equal(dbq_long(db, "SELECT id FROM runs"), 7);
    assert_int_equal(dbq_long(db, "SELECT count(*) FROM components WHERE run_id = 3"), 0);
    assert_int_equal(dbq_long(db, "PRAGMA user_version"), 2);
    sqlite3_stmt *st;
    assert_int_equal(sqlite3_prepare_v2(db, "SELECT config_hash, config_text FROM runs", -1, &st,
                                        NULL),
                     SQLITE_OK);
    assert_int_equal(sqlite3_step(st), SQLITE_ROW);
    assert_string_equal((const char *)sqlite3_column_text(st, 0), hash);
    assert_string_equal((const char *)sqlite3_column_text(st, 1), now);
    sqlite3_finalize(st);
    /* the plan follows its run; the one with a missing run is dropped */
    assert_int_equal(dbq_long(db, "SELECT count(*) FROM plans"), 1);
    char q[200];
    snprintf(q, sizeof q, "SELECT count(*) FROM plans WHERE config_hash = '%s'", hash);
    assert_int_equal(dbq_long(db, q), 1);
    /* and the run is found by the hash this rcsim gives it */
    assert_int_equal(db_has_run(db, hash, &err), 1);
    db_close(db);
    free(old1);
    free(old2);
    free(now);
}

static void old_database_that_cannot_be_rekeyed_is_refused(void **state)
{
    (void)state;
    char path[300], hash[20];
    snprintf(path, sizeof path, "%s/stuck.db", test_dir());
    char *now;
    run_config rc;
    one_run_database(path, &now, hash, &rc);
    sqlite3 *raw;
    assert_int_equal(sqlite3_open(path, &raw), SQLITE_OK);
    exec_ok(raw, "UPDATE runs SET config_text = '[run]\nmethod = rtrt\n# scene: /gone.ini "
                 "(unreadable)\n'; PRAGMA user_version = 0;");
    sqlite3_close(raw);
    size_t before_len, after_len;
    char *before = read_bytes(path, &before_len);
    sqlite3 *db;
    rc_err err;
    assert_int_equal(db_open(path, &db, &err), -2);
    assert_non_null(strstr(err.msg, "older rcsim"));
    assert_non_null(strstr(err.msg, "nothing was written"));
    char *after = read_bytes(path, &after_len);
    assert_int_equal(before_len, after_len);
    assert_memory_equal(before, after, before_len);
    free(before);
    free(after);
    free(now);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(comments_and_order_change_no_hash),
        cmocka_unit_test(old_database_is_rekeyed),
        cmocka_unit_test(old_database_that_cannot_be_rekeyed_is_refused),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
