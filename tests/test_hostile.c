/* test_hostile.c - rcsim as a hostile user drives it, round two: machines
 * no hardware could be, a run that would record without bound, a machine
 * on which time cannot advance, rates over the span a run covered, every
 * input file in the config hash, commands that must not write, foreign
 * databases, sweeps that fail late or lose runs, over-long paths and
 * keys, misleading messages, and files that are not regular files. Every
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

/* ---- crashes and hangs ---- */

static void machines_no_hardware_could_be(void **state)
{
    (void)state;
    /* the 2^32-set L2: lines of one byte are refused, and so is a
     * cache of 2^25 sets of real lines */
    char *sets = kept(machine_with("sets.ini", "l2_bytes = 8388608", "l2_bytes = 4294967296"));
    sets = kept(variant("sets.ini", kept(read_all(sets)), "l2_ways = 2", "l2_ways = 1"));
    char *m = variant("l2.ini", kept(read_all(sets)), "line_bytes = 128", "line_bytes = 1");
    run_refused(kept(base_config("e1.ini", m, NULL)), NULL, "line_bytes", "8..4096");
    free(m);
    run_refused(kept(base_config("e2.ini", sets, NULL)), NULL, "l2_bytes", "2^24 sets");
    struct {
        const char *from, *to, *key, *why;
    } cases[] = {
        {"page_bytes = 16384", "page_bytes = 64", "page_bytes", "512"},
        {"page_bytes = 16384", "page_bytes = 1024\nline_bytes_x = 1", "line_bytes_x", "unknown"},
        {"clock_mhz = 400", "clock_mhz = 1e-300", "clock_mhz", "1"},
        {"node_bandwidth_gbs = 3.2", "node_bandwidth_gbs = 1e-300", "node_bandwidth_gbs",
         "0.001"},
        {"local_ns = 300", "local_ns = 0", "local_ns", "1"},
        {"l2_ways = 2", "l2_ways = 3", "l2_ways", "power of two"},
        {"outstanding_misses = 4", "outstanding_misses = 1000", "outstanding_misses", "64"},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        m = machine_with("bad.ini", cases[i].from, cases[i].to);
        run_refused(kept(base_config("e3.ini", m, NULL)), NULL, cases[i].key, cases[i].why);
        free(m);
    }
    /* pages against lines: a page smaller than a line */
    m = machine_with("pl.ini", "line_bytes = 128", "line_bytes = 4096");
    char *m2 = variant("pl2.ini", kept(read_all(m)), "page_bytes = 16384", "page_bytes = 2048");
    run_refused(kept(base_config("e4.ini", m2, NULL)), NULL, "page_bytes", "smaller than a line");
    free(m);
    free(m2);
    /* the L2 holds all the L1 does: an L1 larger than the L2, or with
     * lines longer than the L2's, is no such pair */
    m = machine_with("l1a.ini", "l1_bytes = 32768", "l1_bytes = 16777216");
    run_refused(kept(base_config("e5.ini", m, NULL)), NULL, "l1_bytes", "larger than the L2");
    free(m);
    m = machine_with("l1b.ini", "l1_line_bytes = 32", "l1_line_bytes = 256");
    run_refused(kept(base_config("e6.ini", m, NULL)), NULL, "l1_line_bytes",
                "larger than the L2's line");
    free(m);
    m = machine_with("l1c.ini", "l1_ways = 2", "l1_ways = 3");
    run_refused(kept(base_config("e7.ini", m, NULL)), NULL, "l1_ways", "power of two");
    free(m);
}

static void recording_is_bounded(void **state)
{
    (void)state;
    char *m = machine_with("dp.ini", "display_pixel = 6 [4, 9]", "display_pixel = 0");
    char *c = base_config("frames.ini", m,
                          "[display]\nfps = 9999\nframe_interval = 1e-9\n");
    char set1[] = "size=512", set2[] = "duration=2";
    char *db = tmp_path("frames.db");
    unlink(db);
    const char *args[] = {"run", c, "--db", db, "--set", set1, "--set", set2, NULL};
    rcsim_outcome o;
    rcsim_exec(&o, NULL, 60, args);
    expect(&o, 2, "frame_interval", "GB of host memory");
    assert_false(exists(db));
    free(m);
    free(c);
}

/* Every cost and latency that may be 0 is 0: time still advances (each
 * piece of work takes a cycle), so the run ends. A machine whose L2 hit
 * took no time at all is refused. */
static void time_always_advances(void **state)
{
    (void)state;
    char *text = strdup(machine_text);
    const char *zero_keys[] = {"line_cycles", "message_cycles", "lock_cycles", "hop_ns",
                               "pixel_clear", "point_copy", "point_transform", "ztest",
                               "depth_test_pixel", "primary_ray", "shadow_ray", "reflect_ray",
                               "newton_iter", "leaf_test", "shade_light", "pixel_filter",
                               "pixel_send", "display_pixel", "bandwidth_window_us"};
    for (size_t i = 0; i < sizeof zero_keys / sizeof zero_keys[0]; i++) {
        char *at = strstr(text, zero_keys[i]);
        assert_non_null(at);
        char *eq = strchr(at, '=');
        /* "= 0" over the value and its range, keeping the line's length */
        for (char *p = eq + 2; *p && *p != '\n' && *p != ';'; p++)
            *p = p == eq + 2 ? '0' : ' ';
    }
    char *m = variant("zero.ini", text, "l2_hit_cycles = 11 [10, 12]", "l2_hit_cycles = 1");
    char *m0 = variant("zero0.ini", text, "l2_hit_cycles = 11 [10, 12]", "l2_hit_cycles = 0");
    run_refused(kept(base_config("z0.ini", m0, NULL)), NULL, "l2_hit_cycles", "1..10000");
    char *c = base_config("z.ini", m, NULL);
    char *db = tmp_path("zero.db");
    unlink(db);
    const char *args[] = {"run", c, "--db", db, NULL};
    rcsim_outcome o;
    rcsim_exec(&o, NULL, 120, args);
    expect(&o, 0, NULL, NULL);
    assert_non_null(strstr(o.out, "elapsed 0.2"));
    free(text);
    free(m);
    free(m0);
    free(c);
}

/* ---- results that are wrong without a word ---- */

/* virtual_seconds and a rate from the database of one run */
static void run_numbers(const char *db, double *virt, double *samples, double *fps)
{
    sqlite3 *h;
    assert_int_equal(sqlite3_open_v2(db, &h, SQLITE_OPEN_READONLY, NULL), SQLITE_OK);
    sqlite3_stmt *st;
    assert_int_equal(sqlite3_prepare_v2(h, "SELECT virtual_seconds, samples_per_s, display_fps "
                                           "FROM runs ORDER BY id DESC LIMIT 1",
                                        -1, &st, NULL),
                     SQLITE_OK);
    assert_int_equal(sqlite3_step(st), SQLITE_ROW);
    *virt = sqlite3_column_double(st, 0);
    *samples = sqlite3_column_double(st, 1);
    *fps = sqlite3_column_double(st, 2);
    sqlite3_finalize(st);
    sqlite3_close(h);
}

static void measure(const char *set, double *virt, double *samples, double *fps)
{
    char *c = base_config("span.ini", NULL, NULL);
    char *db = tmp_path("span.db");
    unlink(db);
    const char *args[] = {"run", c, "--db", db, "--set", set, NULL};
    rcsim_outcome o;
    rcsim_exec(&o, NULL, 120, args);
    expect(&o, 0, NULL, NULL);
    run_numbers(db, virt, samples, fps);
    free(c);
}

/* Rates divide by the span the run covered: to the renderers' last work,
 * a visit past the duration at most, never to a display tick after it. */
static void rates_use_the_span_covered(void **state)
{
    (void)state;
    double v0, s0, f0, v1, s1, f1;
    measure("duration=0.2", &v0, &s0, &f0);
    measure("duration=0.201", &v1, &s1, &f1);
    printf("  duration 0.2: %.4f s, %.4g samples/s, %.2f fps; 0.201: %.4f s, %.4g, %.2f\n", v0, s0,
           f0, v1, s1, f1);
    assert_true(v0 >= 0.2 && v0 < 0.205);
    assert_true(v1 >= 0.201 && v1 < 0.206); /* was 0.2333, the next tick */
    assert_true(fabs(s1 / s0 - 1) < 0.03);  /* was 14% fewer */
    assert_true(f0 > 28 && f0 < 32 && f1 > 28 && f1 < 32);
    measure("fps=0.001", &v1, &s1, &f1);
    assert_true(v1 < 0.21); /* was 1000 */
    measure("duration=1e-12", &v1, &s1, &f1);
    assert_true(v1 < 0.01); /* was 0.033 */
    assert_true(isfinite(s1) && isfinite(f1));
}

/* Every file a run reads is in its hash: edit the patch file's geometry
 * and the same config runs again. */
static void patch_file_in_the_hash(void **state)
{
    (void)state;
    char *patches = read_all("/usr/share/doc/povray/examples/advanced/teapot/teapot.inc");
    assert_non_null(patches);
    char *copy = strdup(write_text("teapot.inc", patches));
    char from[] = "patch_file = /usr/share/doc/povray/examples/advanced/teapot/teapot.inc";
    char to[PATH_MAX + 32];
    snprintf(to, sizeof to, "patch_file = %s", copy);
    char *scene = variant("myteapot.ini", teapot_text, from, to);
    char set[PATH_MAX + 16];
    snprintf(set, sizeof set, "scene=%s", scene);
    char *c = base_config("hash.ini", NULL, NULL);
    char *db = tmp_path("hash.db");
    unlink(db);
    const char *args[] = {"run", c, "--db", db, "--set", set, NULL};
    rcsim_outcome o;
    rcsim_exec(&o, NULL, 60, args);
    expect(&o, 0, NULL, NULL);
    rcsim_exec(&o, NULL, 60, args);
    assert_non_null(strstr(o.out, "already in"));
    /* one control point moves */
    char *moved = strstr(patches, "<1.40000, 0.00000, 2.40000>");
    assert_non_null(moved);
    memcpy(moved, "<1.40000, 0.00000, 2.40100>", 27);
    write_text("teapot.inc", patches);
    rcsim_exec(&o, NULL, 60, args);
    expect(&o, 0, NULL, NULL);
    assert_null(strstr(o.out, "already in"));
    /* and the machine file: a copy under another name, with the same
     * values, is the same run (a run's identity is its values, not its
     * files' names); one cost changes, the run is another */
    char *m = machine_with("hashm.ini", "pixel_clear = 4", "pixel_clear = 4 ");
    char mset[PATH_MAX + 16];
    snprintf(mset, sizeof mset, "machine=%s", m);
    const char *margs[] = {"run", c, "--db", db, "--set", set, "--set", mset, NULL};
    rcsim_exec(&o, NULL, 60, margs);
    expect(&o, 0, NULL, NULL);
    assert_non_null(strstr(o.out, "already in"));
    free(m);
    m = machine_with("hashm.ini", "pixel_clear = 4", "pixel_clear = 5");
    rcsim_exec(&o, NULL, 60, margs);
    expect(&o, 0, NULL, NULL);
    assert_null(strstr(o.out, "already in"));
    free(m);
    free(patches);
    free(copy);
    free(scene);
    free(c);
}

/* ---- files that must not change ---- */

/* The command leaves path byte for byte as it was, and exits code. */
static void leaves_file_alone(const char *path, int code, const char *want,
                              const char *const *args)
{
    size_t n0, n1;
    unsigned char *before = (unsigned char *)read_bytes(path, &n0);
    rcsim_outcome o;
    rcsim_exec(&o, NULL, 60, args);
    expect(&o, code, want, NULL);
    unsigned char *after = (unsigned char *)read_bytes(path, &n1);
    assert_non_null(after);
    assert_int_equal(n0, n1);
    assert_memory_equal(before, after, n0);
    char wal[PATH_MAX + 8];
    snprintf(wal, sizeof wal, "%s-wal", path);
    assert_false(exists(wal));
    free(before);
    free(after);
}

static void report_never_writes(void **state)
{
    (void)state;
    /* an rcsim database in rollback-journal mode stays so */
    char *c = base_config("rep.ini", NULL, NULL);
    char *db = strdup(tmp_path("rollback.db"));
    unlink(db);
    const char *runargs[] = {"run", c, "--db", db, NULL};
    rcsim_outcome o;
    rcsim_exec(&o, NULL, 60, runargs);
    expect(&o, 0, NULL, NULL);
    sql(db, "PRAGMA journal_mode=DELETE;");
    const char *rep[] = {"report", "--db", db, NULL};
    leaves_file_alone(db, 0, NULL, rep);
    /* another program's SQLite file, and a file of 0 bytes */
    char *other = strdup(tmp_path("other.db"));
    unlink(other);
    sql(other, "CREATE TABLE notes (id INTEGER, text TEXT); INSERT INTO notes VALUES (1, 'x');");
    const char *rep2[] = {"report", "--db", other, NULL};
    leaves_file_alone(other, 2, "not an rcsim results database", rep2);
    const char *empty = write_text("empty.db", "");
    const char *rep3[] = {"report", "--db", empty, NULL};
    leaves_file_alone(empty, 2, "not an rcsim results database", rep3);
    /* a read-only database, read by another user (as root: as nobody) */
    if (geteuid() == 0) {
        char shared[] = "/tmp/rcsim-ro-XXXXXX";
        assert_non_null(mkdtemp(shared));
        chmod(shared, 0755); /* nobody may read here, not write */
        char moved[PATH_MAX];
        snprintf(moved, sizeof moved, "%s/results.db", shared);
        assert_int_equal(rename(db, moved), 0);
        free(db);
        db = strdup(moved);
        sql(db, "PRAGMA journal_mode=WAL;");
        chmod(db, 0444);
        const char *args[] = {"report", "--db", db, NULL};
        int st = rcsim_as_nobody(args, NULL);
        if (st == -1)
            printf("  skipped the other-user case: cannot become nobody\n");
        else
            assert_true(WIFEXITED(st) && WEXITSTATUS(st) == 0);
        chmod(db, 0644);
        unlink(db);
        rmdir(dirname_of(db));
    } else {
        printf("  skipped the other-user case: not root\n");
    }
    free(c);
    free(db);
    free(other);
}

/* A file with a foreign `runs` table: run and merge refuse it, exit 2,
 * and the file stays as it was; merge blames the output, not the shard. */
static void foreign_schema_untouched(void **state)
{
    (void)state;
    char *foreign = strdup(tmp_path("foreign.db"));
    unlink(foreign);
    sql(foreign, "CREATE TABLE runs (who TEXT, score REAL); INSERT INTO runs VALUES ('a', 1);");
    char *c = base_config("for.ini", NULL, NULL);
    const char *run[] = {"run", c, "--db", foreign, NULL};
    leaves_file_alone(foreign, 2, "not rcsim's", run);
    /* a good shard to merge */
    char *shard = strdup(tmp_path("shard.db"));
    unlink(shard);
    const char *mk[] = {"run", c, "--db", shard, NULL};
    rcsim_outcome o;
    rcsim_exec(&o, NULL, 60, mk);
    expect(&o, 0, NULL, NULL);
    const char *merge[] = {"merge", foreign, shard, NULL};
    leaves_file_alone(foreign, 2, "foreign.db", merge);
    free(foreign);
    free(shard);
    free(c);
}

static void databases_that_lose_results(void **state)
{
    (void)state;
    char *c = base_config("mem.ini", NULL, NULL);
    const char *targets[] = {"", ":memory:"};
    for (int i = 0; i < 2; i++) {
        const char *run[] = {"run", c, "--db", targets[i], NULL};
        rcsim_outcome o;
        rcsim_exec(&o, NULL, 60, run);
        expect(&o, 2, "--db", NULL);
        const char *sweep[] = {"sweep", c, "--db", targets[i], NULL};
        rcsim_exec(&o, NULL, 60, sweep);
        expect(&o, 2, "--db", NULL);
    }
    free(c);
}

/* ---- sweeps and jobs ---- */

static void sweep_checks_every_scene_first(void **state)
{
    (void)state;
    char *bad = variant("badscene.ini", teapot_text, "shininess = 60", "shininess = -1");
    char extra[PATH_MAX * 2];
    snprintf(extra, sizeof extra, "[render_cache]\ndepth_threshold = 0.1\n");
    char *c = base_config("two.ini", NULL, extra);
    char set[2 * PATH_MAX + 16];
    snprintf(set, sizeof set, "scene=%s, %s", teapot_ini, bad);
    char *db = tmp_path("scenes.db");
    unlink(db);
    const char *sweep[] = {"sweep", c, "--db", db, "--set", set, NULL};
    rcsim_outcome o;
    rcsim_exec(&o, NULL, 60, sweep);
    expect(&o, 2, "run 2 of 2", "shininess");
    assert_false(exists(db)); /* the good run before it did not commit */
    const char *emit[] = {"sweep", c, "--db", db, "--set", set, "--emit-jobs", NULL};
    rcsim_exec(&o, NULL, 60, emit);
    expect(&o, 2, "shininess", NULL);
    assert_string_equal(o.out, "");
    free(bad);
    free(c);
}

/* The children of pid, from the parent field of every /proc/N/stat. */
static int children_of(pid_t pid, pid_t *out, int max)
{
    DIR *d = opendir("/proc");
    int n = 0;
    struct dirent *e;
    while (d && (e = readdir(d)) && n < max) {
        char path[300];
        if (e->d_name[0] < '0' || e->d_name[0] > '9')
            continue;
        snprintf(path, sizeof path, "/proc/%s/stat", e->d_name);
        char text[1024] = ""; /* /proc files have no size: read, not seek */
        FILE *f = fopen(path, "r");
        if (f) {
            if (!fgets(text, sizeof text, f))
                text[0] = '\0';
            fclose(f);
        }
        char *close = strrchr(text, ')');
        char state;
        int ppid;
        if (close && sscanf(close + 1, " %c %d", &state, &ppid) == 2 && ppid == (int)pid)
            out[n++] = (pid_t)atoi(e->d_name);
    }
    if (d)
        closedir(d);
    return n;
}

/* Starts a sweep of 6 runs with --jobs 2 in the background. */
static pid_t start_sweep(const char *config, const char *db, const char *err_path)
{
    pid_t pid = fork();
    if (pid == 0) {
        int e = open(err_path, O_WRONLY | O_CREAT | O_TRUNC, 0644);
        int null = open("/dev/null", O_WRONLY);
        dup2(null, 1);
        dup2(e, 2);
        execl(realpath(rcsim_path(), NULL), "rcsim", "sweep", config, "--db", db, "--jobs", "2",
              "--set", "seed=1, 2, 3, 4, 5, 6", (char *)NULL);
        _exit(127);
    }
    return pid;
}

static long count_runs(const char *db)
{
    sqlite3 *h;
    if (sqlite3_open_v2(db, &h, SQLITE_OPEN_READONLY, NULL) != SQLITE_OK)
        return -1;
    sqlite3_stmt *st;
    long n = -1;
    if (sqlite3_prepare_v2(h, "SELECT count(*) FROM runs", -1, &st, NULL) == SQLITE_OK &&
        sqlite3_step(st) == SQLITE_ROW)
        n = sqlite3_column_int64(st, 0);
    sqlite3_finalize(st);
    sqlite3_close(h);
    return n;
}

static void sweep_workers_that_die(void **state)
{
    (void)state;
    char *c = base_config("jobs.ini", NULL, "[display]\nframe_interval = 10\n");
    char *db = strdup(tmp_path("jobs.db")), *errp = strdup(tmp_path("jobs.err"));
    /* a worker killed: the parent says so and exits non-zero */
    unlink(db);
    pid_t pid = start_sweep(c, db, errp);
    pid_t kids[8];
    int n = 0;
    for (int i = 0; i < 500 && n < 2; i++) {
        usleep(10000);
        n = children_of(pid, kids, 8);
    }
    assert_int_equal(n, 2);
    kill(kids[0], SIGKILL);
    int st;
    waitpid(pid, &st, 0);
    char *err = read_all(errp);
    assert_true(WIFEXITED(st) && WEXITSTATUS(st) == 1);
    assert_non_null(strstr(err, "did not finish"));
    free(err);
    /* SIGTERM to the sweep alone: the workers stop after their run */
    unlink(db);
    pid = start_sweep(c, db, errp);
    n = 0;
    for (int i = 0; i < 500 && n < 2; i++) {
        usleep(10000);
        n = children_of(pid, kids, 8);
    }
    assert_int_equal(n, 2);
    kill(pid, SIGTERM);
    waitpid(pid, &st, 0);
    assert_true(WIFEXITED(st) && WEXITSTATUS(st) == 130);
    usleep(300000); /* a worker that carried on would commit more */
    long runs = count_runs(db);
    assert_true(runs >= 0 && runs < 6);
    usleep(2000000);
    assert_int_equal(count_runs(db), runs);
    free(c);
    free(db);
    free(errp);
}

static void same_config_twice_is_a_skip(void **state)
{
    (void)state;
    char *c = base_config("twice.ini", NULL, "[display]\nframe_interval = 10\n");
    char *db = tmp_path("twice.db");
    unlink(db);
    const char *sweep[] = {"sweep", c, "--db", db, "--jobs", "2", "--set", "seed=1, 1", NULL};
    rcsim_outcome o;
    rcsim_exec(&o, NULL, 120, sweep);
    expect(&o, 0, NULL, NULL);
    assert_null(strstr(o.err, "UNIQUE"));
    assert_int_equal(count_runs(db), 1);
    free(c);
}

static void merge_into_itself(void **state)
{
    (void)state;
    char *c = base_config("self.ini", NULL, NULL);
    char *db = strdup(tmp_path("self.db"));
    unlink(db);
    const char *mk[] = {"run", c, "--db", db, NULL};
    rcsim_outcome o;
    rcsim_exec(&o, NULL, 60, mk);
    const char *m1[] = {"merge", db, db, NULL};
    rcsim_exec(&o, NULL, 60, m1);
    expect(&o, 2, "same file", NULL);
    assert_true(o.seconds < 5); /* not a wait on its own lock */
    free(c);
    free(db);
}

static void report_where(void **state)
{
    (void)state;
    char *c = base_config("where.ini", NULL, NULL);
    char *db = strdup(tmp_path("where.db"));
    unlink(db);
    const char *mk[] = {"run", c, "--db", db, NULL};
    rcsim_outcome o;
    rcsim_exec(&o, NULL, 60, mk);
    /* 6 KB of conditions, the last one false: no row */
    size_t n = 6000;
    char *where = malloc(n + 64);
    where[0] = '\0';
    while (strlen(where) < n)
        strcat(where, "vcpus > 0 AND ");
    strcat(where, "vcpus > 99");
    const char *r1[] = {"report", "--db", db, "--where", where, NULL};
    rcsim_exec(&o, NULL, 60, r1);
    expect(&o, 0, NULL, NULL);
    assert_null(strstr(o.out, "parallel_rc")); /* was cut, and printed every row */
    const char *r2[] = {"report", "--db", db, "--where", "1=1; DROP TABLE runs", NULL};
    rcsim_exec(&o, NULL, 60, r2);
    expect(&o, 2, "more than one statement", NULL);
    assert_int_equal(count_runs(db), 1);
    free(where);
    free(c);
    free(db);
}

/* ---- paths and messages ---- */

static void outputs_checked_before_the_work(void **state)
{
    (void)state;
    char *out = tmp_path("no/such/dir/x.png");
    const char *render[] = {"render", "--scene", teapot_ini, "--width", "512", "--height", "512",
                            "--out", out, NULL};
    rcsim_outcome o;
    rcsim_exec(&o, NULL, 60, render);
    expect(&o, 2, "--out", "no/such/dir");
    assert_true(o.seconds < 3); /* before the scene is built and traced */
    const char *cal[] = {"calibrate", "--out", out, NULL};
    rcsim_exec(&o, NULL, 60, cal);
    expect(&o, 2, "--out", NULL);
    assert_true(o.seconds < 3); /* before any measurement */
    char *c = base_config("fd.ini", NULL, NULL);
    char *db = strdup(tmp_path("fd.db"));
    unlink(db);
    const char *notdir = write_text("plainfile", "x");
    const char *run[] = {"run", c, "--db", db, "--frames-dir", notdir, NULL};
    rcsim_exec(&o, NULL, 60, run);
    expect(&o, 2, "--frames-dir", NULL);
    assert_false(exists(db));
    /* a run already in the database: --frames-dir is not silently dropped */
    const char *ok[] = {"run", c, "--db", db, NULL};
    rcsim_exec(&o, NULL, 60, ok);
    char *dir = tmp_path("frames");
    const char *again[] = {"run", c, "--db", db, "--frames-dir", dir, NULL};
    rcsim_exec(&o, NULL, 60, again);
    expect(&o, 0, "no frames written", NULL);
    free(c);
    free(db);
}

/* A config folder path of 600 characters: relative scene= and machine=
 * still resolve against it. */
static void long_paths_are_not_cut(void **state)
{
    (void)state;
    char dir[PATH_MAX];
    snprintf(dir, sizeof dir, "%s", test_dir());
    while (strlen(dir) < 600) {
        strcat(dir, "/a_folder_with_a_long_name_for_the_test");
        mkdir(dir, 0755);
    }
    char path[PATH_MAX + 32];
    snprintf(path, sizeof path, "%s/teapot.ini", dir);
    FILE *f = fopen(path, "w");
    fputs(teapot_text, f);
    fclose(f);
    snprintf(path, sizeof path, "%s/machine.ini", dir);
    f = fopen(path, "w");
    fputs(machine_text, f);
    fclose(f);
    snprintf(path, sizeof path, "%s/exp.ini", dir);
    f = fopen(path, "w");
    fputs("[run]\nscene = teapot.ini\nmethod = parallel_rc\nvcpus = 2\nwidth = 32\nheight = 32\n"
          "tile_size = 16\nmachine = machine.ini\nduration = 0.2\n",
          f);
    fclose(f);
    char *db = tmp_path("long.db");
    unlink(db);
    const char *run[] = {"run", path, "--db", db, NULL};
    rcsim_outcome o;
    rcsim_exec(&o, NULL, 60, run);
    expect(&o, 0, NULL, NULL);
}

static void messages_name_the_real_cause(void **state)
{
    (void)state;
    char *c = base_config("msg.ini", NULL, NULL);
    /* keyframes: 64 at most, and numbered without gaps */
    char keys[8192] = "";
    for (int i = 0; i <= 64; i++) {
        char line[96];
        snprintf(line, sizeof line, "key%d = %d.0   7.0 -5.0 4.5   0.2 0.0 1.4   35\n", i, i);
        strcat(keys, line);
    }
    char *t = strdup(teapot_text);
    char *k = strstr(t, "key0 =");
    *k = '\0';
    char text[16384];
    snprintf(text, sizeof text, "%s%s", t, keys);
    const char *scene64 = kept(strdup(write_text("k64.ini", text)));
    char set[PATH_MAX + 16];
    snprintf(set, sizeof set, "scene=%s", scene64);
    run_refused(c, set, "key64", "at most 64 keyframes");
    snprintf(text, sizeof text, "%skey0 = 0.0  7 -5 4.5  0.2 0 1.4  35\n"
                                "key1 = 1.0  7 -5 4.5  0.2 0 1.4  35\n"
                                "key3 = 3.0  8 1 4  0.2 0 1.4  35\n",
             t);
    const char *gap = kept(strdup(write_text("gap.ini", text)));
    snprintf(set, sizeof set, "scene=%s", gap);
    run_refused(c, set, "key3", "key2 is missing");
    /* 70 light sections are 70, not an unknown 65th */
    char mats[16384] = "";
    for (int i = 0; i < 70; i++) {
        char m[160];
        snprintf(m, sizeof m, "[light l%d]\nposition = %d -8 10\ncolor = 0.01 0.01 0.01\n", i,
                 i - 35);
        strcat(mats, m);
    }
    snprintf(text, sizeof text, "%s%s", teapot_text, mats);
    const char *scene70 = write_text("m70.ini", text);
    const char *render[] = {"render", "--scene", scene70, "--width", "8", "--height", "8",
                            "--out", tmp_path("m70.png"), NULL};
    rcsim_outcome o;
    rcsim_exec(&o, NULL, 60, render);
    expect(&o, 0, NULL, NULL);
    /* a patch_file that is a folder */
    char *pf = variant("dirpatch.ini", teapot_text,
                       "patch_file = /usr/share/doc/povray/examples/advanced/teapot/teapot.inc",
                       "patch_file = /tmp");
    snprintf(set, sizeof set, "scene=%s", pf);
    run_refused(c, set, "patch file is a folder", NULL);
    /* --set keys: too long, and a dotted key echoed whole */
    char longkey[200];
    memset(longkey, 'k', 150);
    snprintf(longkey + 150, sizeof longkey - 150, "=1");
    run_refused(c, longkey, "key too long", NULL);
    run_refused(c, "nosuch.key=1", "--set nosuch.key=1", "unknown section [nosuch]");
    free(t);
    free(pf);
    free(c);
}

/* Where a config or patch file is expected, a FIFO, a device or a folder
 * is refused at once: reading one could block for ever. */
static void files_that_are_not_files(void **state)
{
    (void)state;
    char *fifo = strdup(tmp_path("fifo.ini"));
    unlink(fifo);
    assert_int_equal(mkfifo(fifo, 0644), 0);
    const char *inputs[] = {fifo, "/dev/zero", "/tmp"};
    const char *kinds[] = {"a FIFO", "a character device", "a folder"};
    for (int i = 0; i < 3; i++) {
        const char *run[] = {"run", inputs[i], "--db", tmp_path("nf.db"), NULL};
        rcsim_outcome o;
        rcsim_exec(&o, NULL, 10, run);
        expect(&o, 2, kinds[i], NULL);
        assert_true(o.seconds < 3);
        const char *render[] = {"render", "--scene", inputs[i], "--width", "8", "--height", "8",
                                "--out", tmp_path("nf.png"), NULL};
        rcsim_exec(&o, NULL, 10, render);
        expect(&o, 2, kinds[i], NULL);
        char from[] = "patch_file = /usr/share/doc/povray/examples/advanced/teapot/teapot.inc";
        char to[PATH_MAX + 16];
        snprintf(to, sizeof to, "patch_file = %s", inputs[i]);
        char *scene = variant("nfscene.ini", teapot_text, from, to);
        const char *r2[] = {"render", "--scene", scene, "--width", "8", "--height", "8",
                            "--out", tmp_path("nf.png"), NULL};
        rcsim_exec(&o, NULL, 10, r2);
        expect(&o, 2, kinds[i], NULL);
        free(scene);
    }
    unlink(fifo);
    free(fifo);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(machines_no_hardware_could_be),
        cmocka_unit_test(recording_is_bounded),
        cmocka_unit_test(time_always_advances),
        cmocka_unit_test(rates_use_the_span_covered),
        cmocka_unit_test(patch_file_in_the_hash),
        cmocka_unit_test(report_never_writes),
        cmocka_unit_test(foreign_schema_untouched),
        cmocka_unit_test(databases_that_lose_results),
        cmocka_unit_test(sweep_checks_every_scene_first),
        cmocka_unit_test(sweep_workers_that_die),
        cmocka_unit_test(same_config_twice_is_a_skip),
        cmocka_unit_test(merge_into_itself),
        cmocka_unit_test(report_where),
        cmocka_unit_test(outputs_checked_before_the_work),
        cmocka_unit_test(long_paths_are_not_cut),
        cmocka_unit_test(messages_name_the_real_cause),
        cmocka_unit_test(files_that_are_not_files),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
