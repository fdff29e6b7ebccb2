/* test_hostile3.c - rcsim as a hostile user drives it, round three: inputs
 * that hung it (a frame_interval under an ulp, a runaway --where),
 * results that were silently wrong (findings without their runs, a
 * display rate above the configured one), commands that wrote before they
 * checked (sensitivity's variants, calibrate's output), allocations no
 * check bounded, read-only commands that left files, paths cut or not
 * carried, machines too small for one renderer, values read back from a
 * hand-edited database, and messages that named the wrong cause. Every
 * case runs build/rcsim as a user would and checks the exit code, the
 * message and what was (not) written. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <cmocka.h>

#include <dirent.h>
#include <errno.h>
#include <limits.h>
#include <math.h>
#include <sqlite3.h>
#include <sys/stat.h>

#include "helpers.h"
#include "hostile.h"
#include "dbq.h"

/* How many entries a folder holds (not . and ..), -1 if it cannot be read. */
static int entries_in(const char *dir)
{
    DIR *d = opendir(dir);
    if (!d)
        return -1;
    int n = 0;
    struct dirent *e;
    while ((e = readdir(d)))
        n += strcmp(e->d_name, ".") != 0 && strcmp(e->d_name, "..") != 0;
    closedir(d);
    return n;
}

/* A fresh folder under the test folder. */
static char *fresh_dir(const char *name)
{
    char *p = strdup(tmp_path(name));
    char cmd[PATH_MAX + 16];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", p);
    assert_int_equal(system(cmd), 0);
    assert_int_equal(mkdir(p, 0755), 0);
    return p;
}

/* rcsim run CONFIG --db DB [--set A] [--set B]: exits 0 and the run is in DB. */
static void command_ok(const char *command, const char *config, const char *db,
                       const char *set1, const char *set2)
{
    const char *args[] = {command, config, "--db", db, set1 ? "--set" : NULL, set1,
                          set2 ? "--set" : NULL, set2, NULL};
    if (!set1)
        args[4] = NULL;
    else if (!set2)
        args[6] = NULL;
    rcsim_outcome o;
    rcsim_exec(&o, NULL, 60, args);
    expect(&o, 0, NULL, NULL);
}

static void run_ok(const char *config, const char *db, const char *set1, const char *set2)
{
    command_ok("run", config, db, set1, set2);
}

/* A sweep: the experiment's plan, which the findings read. */
static void sweep_ok(const char *config, const char *db, const char *set1, const char *set2)
{
    command_ok("sweep", config, db, set1, set2);
}

static double db_value(const char *db, const char *query)
{
    sqlite3 *h;
    assert_int_equal(sqlite3_open_v2(db, &h, SQLITE_OPEN_READONLY, NULL), SQLITE_OK);
    double v = dbq_double(h, query);
    sqlite3_close(h);
    return v;
}

/* ---- hangs ---- */

/* frame_interval = 1e-17 added nothing to a next record time of 0.1, and
 * the display's loop never ended (1e-300 at once; 1e-9 took 1.7 s for a
 * 0.2 s run). Each ends now, recording a frame a tick. */
static void tiny_frame_interval_ends(void **state)
{
    (void)state;
    static const char *const steps[] = {"[display]\nframe_interval = 1e-17\n",
                                        "[display]\nframe_interval = 1e-300\n",
                                        "[display]\nframe_interval = 1e-9\n"};
    for (int i = 0; i < 3; i++) {
        char *c = base_config("tiny.ini", NULL, steps[i]);
        char *db = strdup(tmp_path("tiny.db"));
        unlink(db);
        const char *args[] = {"run", c, "--db", db, NULL};
        rcsim_outcome o;
        rcsim_exec(&o, NULL, 60, args);
        expect(&o, 0, NULL, NULL);
        /* 0.2 s at 30 frames/s: a frame recorded at each of its 6 ticks */
        assert_int_equal((long)db_value(db, "SELECT count(*) FROM frames"), 6);
        free(c);
        free(db);
    }
}

/* A recursive query in --where ran for ever; it is stopped, and says so. */
static void runaway_where_is_stopped(void **state)
{
    (void)state;
    char *c = base_config("where.ini", NULL, "[display]\nframe_interval = 10\n");
    char *db = strdup(tmp_path("where.db"));
    unlink(db);
    run_ok(c, db, NULL, NULL);
    static const char *const wheres[] = {
        "1 = (WITH RECURSIVE c(x) AS (SELECT 1 UNION ALL SELECT x + 1 FROM c) "
        "SELECT count(*) FROM c)",
        "id IN (WITH RECURSIVE c(x) AS (SELECT 1 UNION ALL SELECT x + 1 FROM c) SELECT x FROM c)"};
    for (int i = 0; i < 2; i++) {
        const char *args[] = {"report", "--db", db, "--where", wheres[i], NULL};
        rcsim_outcome o;
        rcsim_exec(&o, NULL, 60, args);
        expect(&o, 2, "--where: stopped", "the most a report may take");
    }
    /* an ordinary condition still works */
    const char *ok[] = {"report", "--db", db, "--where", "vcpus = 2", NULL};
    rcsim_outcome o;
    rcsim_exec(&o, NULL, 60, ok);
    expect(&o, 0, NULL, NULL);
    assert_non_null(strstr(o.out, "parallel_rc"));
    free(c);
    free(db);
}

/* ---- silently wrong results ---- */

/* A run under an experiment's name: a config file called NAME.ini. */
static char *named_config(const char *name, const char *lines)
{
    char file[64];
    snprintf(file, sizeof file, "%s.ini", name);
    return base_config(file, NULL, lines);
}

/* findings' line for id in out, or a failed test. */
static const char *finding_line(const char *out, const char *id, char *line, size_t n)
{
    char key[128];
    snprintf(key, sizeof key, "finding: %s ", id);
    const char *at = strstr(out, key);
    if (!at)
        fail_msg("no line for %s in:\n%s", id, out);
    const char *end = strchr(at, '\n');
    snprintf(line, n, "%.*s", (int)(end ? end - at : (long)strlen(at)), at);
    return line;
}

/* A database whose largest fig4 run has 1 renderer compared that run with
 * itself ("components_scale holds"); rates of 0 gave 0/0, printed x-nan
 * and judged "fails"; the largest serial_rc run at 4 did the same for
 * serial_rc_reprojection_flat. Each is no-data now, with its reason, and
 * no NaN is printed anywhere. */
static void findings_without_their_runs_say_no_data(void **state)
{
    (void)state;
    char *db = strdup(tmp_path("nodata.db"));
    unlink(db);
    char *fig4 = named_config("fig4", "[display]\nframe_interval = 10\n");
    sweep_ok(fig4, db, "vcpus=1", NULL);
    char *fig7 = named_config("fig7", "[display]\nframe_interval = 10\n");
    sweep_ok(fig7, db, "vcpus=4", "method=serial_rc, parallel_rc");
    const char *args[] = {"findings", "--db", db, NULL};
    rcsim_outcome o;
    rcsim_exec(&o, NULL, 60, args);
    expect(&o, 0, NULL, NULL);
    char line[2048];
    static const char *const ids[] = {"components_scale", "clear_tile_superlinear",
                                      "add_points_sublinear", "serial_rc_reprojection_flat"};
    for (int i = 0; i < 4; i++) {
        finding_line(o.out, ids[i], line, sizeof line);
        if (!strstr(line, " no-data ") || !strstr(line, "with more than"))
            fail_msg("%s", line);
    }
    assert_null(strstr(o.out, "nan"));
    /* a run at 2 renderers too, with every rate 0: no ratio, no verdict */
    sweep_ok(fig4, db, "vcpus=1, 2", NULL);
    sql(db, "UPDATE components SET events_per_s_per_proc = 0");
    rcsim_exec(&o, NULL, 60, args);
    expect(&o, 0, NULL, NULL);
    for (int i = 0; i < 3; i++) {
        finding_line(o.out, ids[i], line, sizeof line);
        if (!strstr(line, " no-data ") || !strstr(line, "no value"))
            fail_msg("%s", line);
    }
    assert_null(strstr(o.out, "nan"));
    assert_null(strstr(o.out, "inf"));
    free(fig4);
    free(fig7);
    free(db);
}

/* Values read back are range-checked before a cast (UBSan stopped
 * findings on width = 1e300), and an error from SQLite is printed as it
 * is, never "not an error". */
static void findings_on_a_hand_edited_database(void **state)
{
    (void)state;
    char *db = strdup(tmp_path("edited.db"));
    unlink(db);
    char *fig4 = named_config("fig4", "[display]\nframe_interval = 10\n");
    run_ok(fig4, db, "vcpus=1", NULL);
    run_ok(fig4, db, "vcpus=2", NULL);
    char *scale = named_config("scale512", "[display]\nframe_interval = 10\n");
    run_ok(scale, db, "vcpus=2", NULL);
    sql(db, "UPDATE runs SET width = 1e300, vcpus = 1e300 WHERE vcpus = 2");
    const char *args[] = {"findings", "--db", db, NULL};
    rcsim_outcome o;
    rcsim_exec(&o, NULL, 60, args);
    expect(&o, 0, NULL, NULL);
    assert_null(strstr(o.out, "nan"));
    /* a sensitivity table without its columns */
    sql(db, "CREATE TABLE sensitivity (x INTEGER)");
    const char *ranges[] = {"findings", "--ranges", "--db", db, NULL};
    rcsim_exec(&o, NULL, 60, ranges);
    if (o.code != 1 || strstr(o.err, "not an error") || !strstr(o.err, "no such column"))
        fail_msg("exit %d, stderr:\n%s", o.code, o.err);
    free(fig4);
    free(scale);
    free(db);
}

/* duration = 0.01 recorded 98.9 frames/s with fps = 30 (one frame over
 * 0.0101 s); 0.02 gave 47.9. */
static void short_runs_show_no_more_than_the_rate(void **state)
{
    (void)state;
    static const char *const durations[] = {"duration=0.01", "duration=0.02", "duration=0.07"};
    for (int i = 0; i < 3; i++) {
        char *c = base_config("short.ini", NULL, NULL);
        char *db = strdup(tmp_path("short.db"));
        unlink(db);
        run_ok(c, db, durations[i], NULL);
        double fps = db_value(db, "SELECT display_fps FROM runs");
        if (!(fps > 29.999 && fps <= 30.0 * (1 + 1e-12)))
            fail_msg("%s: display_fps %.17g with fps = 30", durations[i], fps);
        free(c);
        free(db);
    }
    /* natively, the span starts at t = 0, not at a first frame that came late */
    char *c = base_config("short_native.ini", NULL, NULL);
    char *db = strdup(tmp_path("short_native.db"));
    unlink(db);
    const char *args[] = {"run", c, "--db", db, "--native", "--set", "duration=0.3", NULL};
    rcsim_outcome o;
    rcsim_exec(&o, NULL, 60, args);
    expect(&o, 0, NULL, NULL);
    double fps = db_value(db, "SELECT display_fps FROM runs");
    if (!(fps > 0 && fps <= 30.0 * (1 + 1e-9)))
        fail_msg("native: display_fps %.17g with fps = 30", fps);
    free(c);
    free(db);
}

/* ---- commands that wrote before they checked ---- */

/* A range end that breaks a rule joining keys (cpus = nodes x
 * cpus_per_node) exited 2 only when its variant ran: after the base and
 * low runs were committed and the variant files written, with a message
 * naming a generated file. Every variant is checked first now, and the
 * message names the range's own line. */
static void sensitivity_checks_every_variant_first(void **state)
{
    (void)state;
    char *dir = fresh_dir("sens");
    char *m = machine_with("sens_machine.ini", "cpus_per_node = 4        ;",
                           "cpus_per_node = 4 [4, 8] ;");
    char *c = base_config("sens.ini", m, "[display]\nframe_interval = 10\n");
    char db[PATH_MAX];
    snprintf(db, sizeof db, "%s/s.db", dir);
    const char *args[] = {"sensitivity", c, "--db", db, "--params", "cpus_per_node", NULL};
    rcsim_outcome o;
    rcsim_exec(&o, NULL, 60, args);
    /* the line of cpus_per_node in the machine file */
    char *text = read_all(m);
    int line = 1;
    for (const char *p = text; p <= strstr(text, "\ncpus_per_node"); p++)
        line += *p == '\n';
    char want[PATH_MAX + 64];
    snprintf(want, sizeof want, "%s:%d: cpus_per_node: its range's high end", m, line);
    expect(&o, 2, want, "nodes x cpus_per_node");
    assert_null(strstr(o.err, "variant.ini"));
    assert_int_equal(entries_in(dir), 0); /* no database, no sensitivity/ folder */
    /* missing folders, and an empty list */
    const char *deep[] = {"sensitivity", c, "--db", "/nonexistent-rcsim/a/b/s.db", NULL};
    rcsim_exec(&o, NULL, 60, deep);
    expect(&o, 2, "does not exist", NULL);
    const char *empty[] = {"sensitivity", c, "--db", db, "--params", "", NULL};
    rcsim_exec(&o, NULL, 60, empty);
    expect(&o, 2, "--params '': the list is empty", NULL);
    assert_int_equal(entries_in(dir), 0);
    free(text);
    free(m);
    free(c);
    free(dir);
}

/* calibrate replaced its output with an unfitted file, headed "Fitted",
 * before it loaded the scenes; a bad scene (or a SIGINT) left it there. It
 * checks everything first now and replaces the output once, at the end;
 * validate's bad scene is exit 2 as in run. */
static void calibrate_writes_once_at_the_end(void **state)
{
    (void)state;
    char *dir = fresh_dir("calib");
    char *scene = variant("bad_scene.ini", teapot_text, "[scene]", "[scene]\nno_such_key = 1");
    char cfg_text[8192];
    snprintf(cfg_text, sizeof cfg_text,
             "[run]\nscene = %s\nmethod = parallel_rc\nvcpus = 1\nwidth = 32\nheight = 32\n"
             "tile_size = 16\nmachine = %s/host.ini\nduration = 0.05\n",
             scene, dir);
    char *cfg = strdup(write_text("calib.ini", cfg_text));
    /* the machine the config names: the Origin's beside it is where the
     * costs start from */
    char origin[PATH_MAX + 32], cmd[3 * PATH_MAX];
    snprintf(origin, sizeof origin, "%s/origin3800-32.ini", dir);
    snprintf(cmd, sizeof cmd, "cp '%s' '%s'", machine_ini, origin);
    assert_int_equal(system(cmd), 0);
    char out[PATH_MAX + 32];
    snprintf(out, sizeof out, "%s/host.ini", dir);
    const char *before = "; a machine file the user keeps\n";
    FILE *f = fopen(out, "w");
    assert_non_null(f);
    fputs(before, f);
    fclose(f);
    const char *args[] = {"calibrate", "--config", cfg, NULL};
    rcsim_outcome o;
    rcsim_exec(&o, NULL, 60, args);
    expect(&o, 2, "no_such_key", NULL);
    assert_null(strstr(o.out, "calibrate: beyond L2")); /* nothing measured */
    char *after = read_all(out);
    assert_string_equal(after, before);
    free(after);
    assert_int_equal(entries_in(dir), 2); /* host.ini and the Origin's, nothing else */
    /* validate: the same bad scene is bad input */
    char *vdb = strdup(tmp_path("calib_validate.db"));
    unlink(vdb);
    char *vcfg = base_config("calib_validate.ini", NULL, NULL);
    char *vcfg2 = variant("calib_validate.ini", kept(read_all(vcfg)), teapot_ini, scene);
    const char *vargs[] = {"validate", vcfg2, "--db", vdb, NULL};
    rcsim_exec(&o, NULL, 60, vargs);
    expect(&o, 2, "no_such_key", NULL);
    assert_false(exists(vdb));
    free(vdb);
    free(vcfg);
    free(vcfg2);
    free(scene);
    free(cfg);
    free(dir);
}

/* An output that is a folder was found only when the result was written. */
static void folders_as_outputs_refused_first(void **state)
{
    (void)state;
    char *dir = fresh_dir("outdir");
    const char *render[] = {"render", "--scene", teapot_ini, "--width", "64", "--height", "64",
                            "--out", dir, NULL};
    rcsim_outcome o;
    rcsim_exec(&o, NULL, 60, render);
    expect(&o, 2, "a folder, not a file", NULL);
    assert_true(o.seconds < 5); /* refused before tracing */
    const char *calib[] = {"calibrate", "--out", dir, NULL};
    rcsim_exec(&o, NULL, 60, calib);
    expect(&o, 2, "a folder, not a file", NULL);
    assert_null(strstr(o.out, "calibrate: beyond L2"));
    assert_int_equal(entries_in(dir), 0);
    free(dir);
}

/* A config of the base run's scene and machine with these [run] lines
 * (renderers, size, tiles) and extra sections. */
static char *sized_config(const char *name, const char *machine, const char *run_lines,
                          const char *extra)
{
    char text[16384];
    snprintf(text, sizeof text,
             "[run]\nscene = %s\nmachine = %s\nduration = 0.2\n%s%s",
             teapot_ini, machine, run_lines, extra ? extra : "");
    return strdup(write_text(name, text));
}

/* Memory and integer limits before anything is made: an int overflowed
 * in a tile's capacity (UBSan), and 268 M tiles of 1x1 ran out of memory,
 * each after the database was created. */
static void arrays_too_large_are_refused_first(void **state)
{
    (void)state;
    char big[PATH_MAX];
    assert_non_null(realpath("configs/machines/origin3800-512.ini", big));
    struct {
        const char *run, *extra, *key, *why;
    } cases[] = {
        {"method = parallel_rc\nvcpus = 1\nsize = 12000\ntile_size = 12000\n", "[render_cache]\ncapacity_factor = 16\n",
         "capacity_factor", "more than a count can hold"},
        {"method = parallel_rc\nvcpus = 1\nsize = 16384\ntile_size = 1\n", NULL, "tile_size", "more than the 1048576"},
        {"method = parallel_rc\nvcpus = 31\nsize = 256\n", "[render_cache]\ndisplay_batch = 16777216\n",
         "display_batch", "GB of host memory"},
        {"vcpus = 511\nsize = 256\nmethod = serial_rc\n",
         "[serial_rc]\nrequests = adaptive\nbatch = 1048576\n", "batch", "GB of host memory"},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        /* serial_rc's requests need renderers: the 512-CPU machine */
        char *cfg = sized_config("big.ini", i == 3 ? big : machine_ini, cases[i].run,
                                 cases[i].extra);
        run_refused(cfg, NULL, cases[i].key, cases[i].why);
        free(cfg);
    }
    /* what is allowed runs: 262,144 tiles of 1x1 (freeing their arrays in
     * order moved the engine's whole map each time: over 120 s, where
     * the limit of a hostile case is 60) */
    char *many = sized_config("many.ini", machine_ini,
                              SAN_SMALL("method = parallel_rc\nvcpus = 1\nsize = 512\n",
                                        "method = parallel_rc\nvcpus = 1\nsize = 128\n"),
                              "[display]\nframe_interval = 10\n");
    char *db = strdup(tmp_path("many.db"));
    unlink(db);
    run_ok(many, db, "tile_size=1", "duration=0.001");
    free(db);
    free(many);
}

/* ---- read-only commands leave no files ---- */

/* report, findings, findings --ranges, sweep --emit-jobs and merge's
 * reading of a shard left -shm and -wal files beside the database. */
static void readers_leave_no_files(void **state)
{
    (void)state;
    char *dir = fresh_dir("readers");
    char db[PATH_MAX], shard[PATH_MAX + 16], shards[PATH_MAX];
    snprintf(db, sizeof db, "%s/r.db", dir);
    snprintf(shards, sizeof shards, "%s/shards", dir);
    assert_int_equal(mkdir(shards, 0755), 0);
    snprintf(shard, sizeof shard, "%s/one.db", shards);
    char *c = base_config("readers.ini", NULL, "[display]\nframe_interval = 10\n");
    run_ok(c, db, NULL, NULL);
    run_ok(c, shard, "vcpus=1", NULL);
    int n0 = entries_in(dir), s0 = entries_in(shards);
    const char *report[] = {"report", "--db", db, NULL};
    const char *findings[] = {"findings", "--db", db, NULL};
    const char *ranges[] = {"findings", "--ranges", "--db", db, NULL};
    const char *emit[] = {"sweep", c, "--db", db, "--emit-jobs", "--shard-dir", shards, NULL};
    const char *const *readers[] = {report, findings, ranges, emit};
    for (int i = 0; i < 4; i++) {
        rcsim_outcome o;
        rcsim_exec(&o, NULL, 60, readers[i]);
        expect(&o, 0, NULL, NULL);
        assert_int_equal(entries_in(dir), n0);
    }
    /* merge writes its output, and only that */
    char out[PATH_MAX];
    snprintf(out, sizeof out, "%s/merged.db", dir);
    const char *merge[] = {"merge", out, shard, NULL};
    rcsim_outcome o;
    rcsim_exec(&o, NULL, 60, merge);
    expect(&o, 0, NULL, NULL);
    assert_int_equal(entries_in(shards), s0);
    assert_int_equal(entries_in(dir), n0 + 1);
    free(c);
    free(dir);
}

/* merge could not read shards in a folder the user cannot write ("attempt
 * to write a readonly database"): shards are attached read-only. As root,
 * the merge runs as nobody. */
static void merge_reads_shards_it_cannot_write(void **state)
{
    (void)state;
    if (geteuid() != 0) {
        printf("  skipped: needs root to become another user\n");
        return;
    }
    char shards[] = "/tmp/rcsim-shards-XXXXXX", outdir[] = "/tmp/rcsim-merged-XXXXXX";
    assert_non_null(mkdtemp(shards));
    assert_non_null(mkdtemp(outdir));
    char shard[PATH_MAX], out[PATH_MAX];
    snprintf(shard, sizeof shard, "%s/one.db", shards);
    snprintf(out, sizeof out, "%s/merged.db", outdir);
    char *c = base_config("ro.ini", NULL, "[display]\nframe_interval = 10\n");
    run_ok(c, shard, NULL, NULL);
    int s0 = entries_in(shards);
    chmod(shard, 0444);
    chmod(shards, 0555);                 /* nobody may read the shard, not write beside it */
    assert_int_equal(chown(outdir, 65534, 65534), 0); /* the output's folder is nobody's */
    char log[PATH_MAX + 16];
    snprintf(log, sizeof log, "%s/merge.log", outdir);
    const char *args[] = {"merge", out, shard, NULL};
    int st = rcsim_as_nobody(args, log);
    if (st == -1) {
        printf("  skipped: cannot become nobody\n");
    } else {
        char *said = read_all(log);
        if (!WIFEXITED(st) || WEXITSTATUS(st) != 0)
            fail_msg("merge as nobody: status %d: %s", st, said ? said : "");
        free(said);
        unlink(log);
        assert_int_equal((long)db_value(out, "SELECT count(*) FROM runs"), 1);
        assert_int_equal(entries_in(shards), s0);
    }
    chmod(shards, 0755);
    unlink(shard);
    unlink(out);
    rmdir(shards);
    rmdir(outdir);
    free(c);
}

/* ---- paths, machines ---- */

/* A path of n characters: dir, then folders of 200 characters, then a
 * last part to make up n (its folders made, the last not). */
static char *long_path(const char *dir, size_t n)
{
    char *p = malloc(n + 1);
    size_t len = (size_t)snprintf(p, n + 1, "%s", dir);
    while (len + 202 < n) {
        p[len++] = '/';
        memset(p + len, 'd', 200);
        len += 200;
        p[len] = '\0';
        mkdir(p, 0755);
    }
    p[len++] = '/';
    while (len < n)
        p[len++] = 'f';
    p[len] = '\0';
    return p;
}

/* Every path rcsim writes or names is kept whole or refused with the
 * limit: a shard path was cut at 1023 characters in emitted jobs, a
 * frames folder's frames could pass the system's limit after the run, a
 * database's journal likewise, and a line end in a path broke a job's
 * one line. */
static void paths_kept_whole_or_refused(void **state)
{
    (void)state;
    char *dir = fresh_dir("paths");
    char *c = base_config("paths.ini", NULL, "[display]\nframe_interval = 10\n");
    rcsim_outcome o;
    /* shards: 2000 characters of folder are carried whole */
    char *shard_dir = long_path(dir, 2000);
    const char *emit[] = {"sweep", c, "--db", tmp_path("none.db"), "--emit-jobs", "--shard-dir",
                          shard_dir, NULL};
    rcsim_exec(&o, NULL, 60, emit);
    expect(&o, 0, NULL, NULL);
    assert_non_null(strstr(o.out, shard_dir));
    free(shard_dir);
    /* ... and 4080 are refused, with the limit, before a line is printed */
    shard_dir = long_path(dir, 4080);
    emit[6] = shard_dir;
    rcsim_exec(&o, NULL, 60, emit);
    expect(&o, 2, "--shard-dir", "at most 4095");
    assert_string_equal(o.out, "");
    free(shard_dir);
    /* a line end in a path cannot be carried on a job's line */
    char *nlc = base_config("line\nend.ini", NULL, "[display]\nframe_interval = 10\n");
    const char *nl[] = {"sweep", nlc, "--db", tmp_path("none.db"), "--emit-jobs", NULL};
    rcsim_exec(&o, NULL, 60, nl);
    expect(&o, 2, "control character", NULL);
    assert_string_equal(o.out, "");
    free(nlc);
    /* --jobs is GNU parallel's there */
    const char *jobs[] = {"sweep", c, "--emit-jobs", "--jobs", "2", NULL};
    rcsim_exec(&o, NULL, 60, jobs);
    expect(&o, 2, "--jobs is not used with --emit-jobs", NULL);
    /* a frames folder whose frames' paths would be too long */
    char *frames = long_path(dir, 4080);
    char *db = strdup(tmp_path("paths.db"));
    unlink(db);
    const char *fr[] = {"run", c, "--db", db, "--frames-dir", frames, NULL};
    rcsim_exec(&o, NULL, 60, fr);
    expect(&o, 2, "--frames-dir", "so that its frames' paths are at most 4095");
    assert_false(exists(db));
    free(frames);
    /* a database whose journal's path would be too long */
    char *longdb = long_path(dir, 4090);
    const char *ld[] = {"run", c, "--db", longdb, NULL};
    rcsim_exec(&o, NULL, 60, ld);
    expect(&o, 2, "--db", "journal");
    assert_false(exists(longdb));
    free(longdb);
    free(db);
    free(c);
    free(dir);
}

/* A machine whose L2 has few sets ran out of tag bits and was refused
 * (at most N renderers, or none); the tags are 64 bits, so any geometry
 * names every address: a 1 KB L2 runs 31 renderers. */
static void tiny_caches_name_every_address(void **state)
{
    (void)state;
    char *m2 = machine_with("tiny_l2b.ini", "l1_bytes = 32768", "l1_bytes = 64");
    char *both = kept(variant("tiny_both.ini", kept(read_all(m2)), "l2_bytes = 8388608",
                              "l2_bytes = 1024"));
    char *c = base_config("tiny_l2_run.ini", both, NULL);
    rcsim_outcome o;
    char *db = tmp_path("tiny.db");
    const char *args[] = {"run", c, "--db", db, "--set", "vcpus=31", "--set", "tile_size=4",
                          "--set", "duration=0.1", NULL};
    rcsim_exec(&o, NULL, 120, args);
    if (o.code != 0)
        fail_msg("exit %d: %s", o.code, o.err);
    free(m2);
    free(c);
}

/* ---- messages ---- */

static void messages_name_the_cause(void **state)
{
    (void)state;
    char *c = base_config("msg.ini", NULL, NULL);
    run_refused(c, "vcpus=2,4", "a run takes one value", "sweep takes a list");
    run_refused(c, "trace_fraction=1e-310", "too small to hold", NULL);
    /* the range printed is the range checked: 1.0000001, not 1 */
    run_refused(c, "trace_fraction=2", "(0, 1.0000001)", NULL);
    const char *file = write_text("not_a_folder", "x");
    char *db = strdup(tmp_path("msg.db"));
    unlink(db);
    const char *fr[] = {"run", c, "--db", db, "--frames-dir", file, NULL};
    rcsim_outcome o;
    rcsim_exec(&o, NULL, 60, fr);
    expect(&o, 2, "not a folder", NULL);
    assert_false(exists(db));
    /* a frames folder that cannot be made is refused, and none is made
     * for a run that is refused later */
    char *dir = fresh_dir("frames_parent");
    char frames[PATH_MAX + 16];
    snprintf(frames, sizeof frames, "%s/frames", dir);
    const char *later[] = {"run", c, "--db", db, "--frames-dir", frames, "--set", "vcpus=0",
                           NULL};
    rcsim_exec(&o, NULL, 60, later);
    expect(&o, 2, "vcpus", NULL);
    assert_int_equal(entries_in(dir), 0);
    free(dir);
    free(db);
    free(c);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(tiny_frame_interval_ends),
        cmocka_unit_test(runaway_where_is_stopped),
        cmocka_unit_test(findings_without_their_runs_say_no_data),
        cmocka_unit_test(findings_on_a_hand_edited_database),
        cmocka_unit_test(short_runs_show_no_more_than_the_rate),
        cmocka_unit_test(sensitivity_checks_every_variant_first),
        cmocka_unit_test(calibrate_writes_once_at_the_end),
        cmocka_unit_test(folders_as_outputs_refused_first),
        cmocka_unit_test(arrays_too_large_are_refused_first),
        cmocka_unit_test(readers_leave_no_files),
        cmocka_unit_test(merge_reads_shards_it_cannot_write),
        cmocka_unit_test(paths_kept_whole_or_refused),
        cmocka_unit_test(tiny_caches_name_every_address),
        cmocka_unit_test(messages_name_the_cause),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
