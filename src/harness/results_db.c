/* results_db.c - the SQLite schema and the writes and reads on it.
 *
 * Why one transaction per run: a run killed or failed half way must leave
 * no rows, so a sweep can resume by config hash; SQLite's atomic commit
 * gives exactly that. */
#include "results_db.h"

#include "machine.h"

#include <assert.h>
#include <errno.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/utsname.h>
#include <time.h>
#include <unistd.h>

#ifndef RCSIM_VERSION
#define RCSIM_VERSION "unknown"
#endif

static const char *schema =
    "BEGIN IMMEDIATE;"
    "CREATE TABLE IF NOT EXISTS runs ("
    " id INTEGER PRIMARY KEY, experiment TEXT,"
    " scene TEXT NOT NULL, scene_path TEXT, method TEXT NOT NULL, vcpus INTEGER NOT NULL,"
    " width INTEGER, height INTEGER, tile_size INTEGER, scheduling TEXT, placement TEXT,"
    " migration TEXT, sync TEXT, quantum INTEGER, seed INTEGER, machine TEXT,"
    " duration REAL, mode TEXT, config_hash TEXT NOT NULL UNIQUE,"
    " virtual_seconds REAL, host_seconds REAL, samples_per_s REAL, points_per_s REAL,"
    " display_fps REAL, load_imbalance REAL, frames_shown INTEGER,"
    " points_traced INTEGER, points_held INTEGER, points_in_flight INTEGER,"
    " evicted_age INTEGER, evicted_behind INTEGER, evicted_offscreen INTEGER,"
    " evicted_occluded INTEGER, evicted_replaced INTEGER, evicted_capacity INTEGER,"
    " status TEXT NOT NULL, config_text TEXT, rcsim_version TEXT, host TEXT,"
    " created_at TEXT, path_start REAL, repetition INTEGER, longest_tile_wait REAL);"
    "CREATE TABLE IF NOT EXISTS components ("
    " run_id INTEGER NOT NULL REFERENCES runs(id), component TEXT NOT NULL,"
    " events INTEGER, virtual_seconds REAL, events_per_s_per_proc REAL,"
    " PRIMARY KEY (run_id, component));"
    "CREATE TABLE IF NOT EXISTS frames ("
    " run_id INTEGER NOT NULL REFERENCES runs(id), frame INTEGER NOT NULL,"
    " virtual_time REAL, rmse REAL, psnr REAL, PRIMARY KEY (run_id, frame));"
    "CREATE TABLE IF NOT EXISTS vcpus ("
    " run_id INTEGER NOT NULL REFERENCES runs(id), vcpu INTEGER NOT NULL, role TEXT,"
    " busy_seconds REAL, messages_sent INTEGER, lock_acquires INTEGER,"
    " bytes_read INTEGER, bytes_written INTEGER, l2_hits INTEGER, local_misses INTEGER,"
    " remote_misses_1hop INTEGER, remote_misses_2hops INTEGER, remote_misses_3hops INTEGER,"
    " remote_misses_4hops INTEGER, migrations INTEGER, memory_cycles INTEGER,"
    " invalidations INTEGER, interventions INTEGER, bandwidth_stall_cycles INTEGER,"
    " involuntary_switches INTEGER, cpu_share REAL, PRIMARY KEY (run_id, vcpu));"
    /* what the latest sweep of each experiment ran: its points' hashes,
     * which the findings read (and no other run of the experiment) */
    "CREATE TABLE IF NOT EXISTS plans ("
    " experiment TEXT NOT NULL, point INTEGER NOT NULL, config_hash TEXT NOT NULL,"
    " run TEXT NOT NULL, PRIMARY KEY (experiment, point));"
    "CREATE VIEW IF NOT EXISTS run_memory AS SELECT run_id, sum(l2_hits) AS l2_hits,"
    " sum(local_misses) AS local_misses, sum(remote_misses_1hop + remote_misses_2hops"
    " + remote_misses_3hops + remote_misses_4hops) AS remote_misses,"
    " sum(invalidations) AS invalidations, sum(interventions) AS interventions,"
    " sum(migrations) AS migrations, sum(bandwidth_stall_cycles) AS bandwidth_stall_cycles,"
    " sum(memory_cycles) AS memory_cycles FROM vcpus GROUP BY run_id;"
    "COMMIT;";

/* SQLite's message, and the system's when there is one: "disk I/O error"
 * alone does not say that the disk is full. */
static const char *db_why(sqlite3 *db, char *buf, size_t n)
{
    if (!db)
        return "out of memory";
    int code = sqlite3_errcode(db), e = sqlite3_system_errno(db);
    /* a rollback journal's full disk comes back as SQLITE_FULL without
     * the system's errno */
    if (!e && code == SQLITE_FULL)
        e = ENOSPC;
    if (e && (code == SQLITE_IOERR || code == SQLITE_FULL || code == SQLITE_CANTOPEN))
        snprintf(buf, n, "%s (%s)", sqlite3_errmsg(db), strerror(e));
    else
        snprintf(buf, n, "%s", sqlite3_errmsg(db));
    return buf;
}

static int fail_db(sqlite3 *db, rc_err *err, const char *what)
{
    char why[512];
    const char *file = db ? sqlite3_db_filename(db, "main") : NULL;
    return rc_fail(err, "results database %s: %s: %s", file && *file ? file : "", what,
                   db_why(db, why, sizeof why));
}

static int make_parent(const char *path, rc_err *err)
{
    char dir[CFG_PATH_MAX];
    snprintf(dir, sizeof dir, "%s", path); /* db_check_folder bounded it */
    char *slash = strrchr(dir, '/');
    if (!slash || slash == dir)
        return 0;
    *slash = '\0';
    /* one level is what rcsim itself needs (results/); deeper is the user's */
    if (mkdir(dir, 0755) != 0 && errno != EEXIST)
        return rc_fail(err, "%s: cannot create folder %s: %s", path, dir, strerror(errno));
    return 0;
}

/* Columns added after the first schema, for a database an older rcsim
 * made: CREATE TABLE IF NOT EXISTS leaves its tables as they were. They
 * close their tables in the schema too, so that a new database and an
 * updated one have the same columns in the same order (merge needs it). */
static const char *const added_columns[][3] = {{"runs", "path_start", "REAL"},
                                               {"runs", "repetition", "INTEGER"},
                                               {"runs", "longest_tile_wait", "REAL"},
                                               {"vcpus", "involuntary_switches", "INTEGER"},
                                               {"vcpus", "cpu_share", "REAL"}};

static int add_new_columns(sqlite3 *db)
{
    for (size_t i = 0; i < sizeof added_columns / sizeof added_columns[0]; i++) {
        char *q = sqlite3_mprintf("SELECT count(*) FROM pragma_table_info('%q') WHERE name = '%q'",
                                  added_columns[i][0], added_columns[i][1]);
        sqlite3_stmt *st = NULL;
        int rc = q ? sqlite3_prepare_v2(db, q, -1, &st, NULL) : SQLITE_NOMEM;
        sqlite3_free(q);
        int have = rc == SQLITE_OK && sqlite3_step(st) == SQLITE_ROW ? sqlite3_column_int(st, 0) : -1;
        int fin = sqlite3_finalize(st);
        if (have < 0)
            return rc != SQLITE_OK ? rc : fin != SQLITE_OK ? fin : SQLITE_ERROR;
        if (have)
            continue;
        char *alter = sqlite3_mprintf("ALTER TABLE %s ADD COLUMN %s %s", added_columns[i][0],
                                      added_columns[i][1], added_columns[i][2]);
        rc = alter ? sqlite3_exec(db, alter, NULL, NULL, NULL) : SQLITE_NOMEM;
        sqlite3_free(alter);
        if (rc != SQLITE_OK)
            return rc;
    }
    return SQLITE_OK;
}

/* A rollback journal and the schema. A reader of a WAL database makes
 * its -wal and -shm files beside it, and a read-only one cannot remove
 * them again, so `report` and `findings` would leave files in the folder;
 * in rollback mode a reader makes none (regression test: test_hostile3
 * readers_leave_no_files). A database an older rcsim made in WAL mode is
 * turned back on its next write. Two processes opening a new database at
 * once can find it locked while the other sets it up, and switching the
 * journal mode does not wait in the busy handler; so a busy or locked
 * answer is retried, for up to 20 s. Regression test: test_db
 * two_writers_at_once, which lost a whole sweep this way on a loaded
 * machine. */
static int set_up(sqlite3 *db)
{
    for (int attempt = 0; attempt < 200; attempt++) {
        int rc = sqlite3_exec(db, "PRAGMA journal_mode=DELETE;", NULL, NULL, NULL);
        if (rc == SQLITE_OK)
            rc = sqlite3_exec(db, schema, NULL, NULL, NULL);
        if (rc == SQLITE_OK)
            rc = add_new_columns(db);
        if (rc == SQLITE_OK)
            return 0;
        if (rc != SQLITE_BUSY && rc != SQLITE_LOCKED)
            return -1;
        sqlite3_exec(db, "ROLLBACK", NULL, NULL, NULL);
        usleep(100000);
    }
    return -1;
}

/* rcsim's tables, with the columns every reader relies on: 0 when db has
 * them all, -1 (with why) when it lacks one. */
static int has_rcsim_tables(sqlite3 *db, char *why, size_t n)
{
    static const char *const probes[] = {
        "SELECT id, experiment, scene, method, vcpus, config_hash, status, config_text FROM runs "
        "LIMIT 0",
        "SELECT run_id, component, events, virtual_seconds, events_per_s_per_proc FROM "
        "components LIMIT 0",
        "SELECT run_id, frame, virtual_time, rmse, psnr FROM frames LIMIT 0",
        "SELECT run_id, vcpu, role, local_misses, bandwidth_stall_cycles FROM vcpus LIMIT 0"};
    for (size_t i = 0; i < sizeof probes / sizeof probes[0]; i++) {
        sqlite3_stmt *stmt = NULL;
        int rc = sqlite3_prepare_v2(db, probes[i], -1, &stmt, NULL);
        sqlite3_finalize(stmt);
        if (rc != SQLITE_OK) {
            db_why(db, why, n);
            return -1;
        }
    }
    return 0;
}

/* sqlite3_open_v2 with the busy timeout every rcsim connection has: a
 * reader that finds another process setting the database up (or writing
 * it) waits for it instead of failing at once. Regression test: test_db
 * a_database_locked_by_another_is_waited_for (two_writers_at_once lost a
 * sweep to "database is locked" in the check before anything is written). */
static int open_waiting(const char *name, sqlite3 **db, int flags)
{
    if (sqlite3_open_v2(name, db, flags, NULL) != SQLITE_OK)
        return -1;
    sqlite3_busy_timeout(*db, 10000);
    return 0;
}

/* 1 when path is an SQLite file in WAL mode (an older rcsim's) with no
 * -wal file beside it: no connection has it open, and a read-only one
 * would make -wal and -shm files that it cannot remove. */
static int wal_at_rest(const char *path)
{
    unsigned char head[20];
    FILE *f = fopen(path, "rb");
    size_t n = f ? fread(head, 1, sizeof head, f) : 0;
    if (f)
        fclose(f);
    if (n < sizeof head || memcmp(head, "SQLite format 3", 16) != 0 || head[18] != 2)
        return 0;
    char wal[CFG_PATH_MAX + 8];
    snprintf(wal, sizeof wal, "%s-wal", path);
    return access(wal, F_OK) != 0;
}

char *db_readonly_uri(const char *path, int immutable)
{
    /* a file: URI of path: '%', '?' and '#' escaped, an absolute path
     * after an empty authority */
    size_t n = strlen(path);
    char *enc = sqlite3_malloc64(3 * (sqlite3_uint64)n + 1), *o = enc;
    if (!enc)
        return NULL;
    for (const char *c = path; *c; c++)
        if (*c == '%' || *c == '?' || *c == '#')
            o += sprintf(o, "%%%02x", (unsigned char)*c);
        else
            *o++ = *c;
    *o = '\0';
    char *uri = sqlite3_mprintf("file:%s%s?%s", path[0] == '/' ? "//" : "", enc,
                                immutable || wal_at_rest(path) ? "immutable=1" : "mode=ro");
    sqlite3_free(enc);
    return uri;
}

static int open_uri(const char *path, int immutable, sqlite3 **db)
{
    char *uri = db_readonly_uri(path, immutable);
    int rc = uri ? open_waiting(uri, db, SQLITE_OPEN_READONLY | SQLITE_OPEN_URI) : -1;
    sqlite3_free(uri);
    return rc;
}

/* Opens path read-only, making no file beside it; a WAL database whose
 * folder we may not write (another user's) is opened immutable. */
static int open_readonly(const char *path, sqlite3 **db)
{
    if (open_uri(path, 0, db) == 0 &&
        sqlite3_exec(*db, "SELECT count(*) FROM sqlite_master", NULL, NULL, NULL) == SQLITE_OK)
        return 0;
    int code = sqlite3_errcode(*db);
    sqlite3_close(*db);
    *db = NULL;
    return open_uri(path, code == SQLITE_CANTOPEN || code == SQLITE_READONLY, db);
}

/* A new database's folder exists, or is one level that make_parent can
 * create (results/ in a fresh clone); deeper is the user's to make, and
 * refused before anything is written. Regression test: test_hostile3
 * missing_folders_are_refused_first. */
static int db_check_folder(const char *path, rc_err *err)
{
    char dir[CFG_PATH_MAX], parent[CFG_PATH_MAX];
    snprintf(dir, sizeof dir, "%s", path); /* db_check_target bounded it */
    char *slash = strrchr(dir, '/');
    if (!slash || slash == dir)
        return 0; /* in the working folder or the root */
    *slash = '\0';
    struct stat st;
    if (stat(dir, &st) == 0)
        return S_ISDIR(st.st_mode) ? 0 : (rc_fail(err, "%s: %s is not a folder", path, dir), -2);
    snprintf(parent, sizeof parent, "%s", dir);
    slash = strrchr(parent, '/');
    if (!slash || slash == parent)
        return 0;
    *slash = '\0';
    if (stat(parent, &st) == 0 && S_ISDIR(st.st_mode))
        return 0;
    return rc_fail(err, "%s: the folder %s does not exist (rcsim makes the database's own "
                        "folder, not the folders above it)",
                   path, parent),
           -2;
}

/* Before anything is written: a path a database can be made at, and an
 * existing file that is either empty of tables or rcsim's. -2: bad input
 * (the file stays as it was), -1: it cannot be read. */
int db_check_target(const char *path, rc_err *err)
{
    if (!path[0])
        return rc_fail(err, "--db '': an empty path names no file"), -2;
    /* SQLite names its journal path + "-journal": a longer path would be
     * refused at the commit, after the run */
    if (strlen(path) >= CFG_PATH_MAX - 8)
        return rc_fail(err, "--db: path too long (at most %d characters: SQLite's journal beside "
                            "it adds 8)",
                       CFG_PATH_MAX - 9),
               -2;
    if (strcmp(path, ":memory:") == 0 || strncmp(path, "file:", 5) == 0)
        return rc_fail(err, "--db %s: results must go to a file (an in-memory database is lost "
                            "when rcsim exits)",
                       path),
               -2;
    struct stat st;
    if (stat(path, &st) != 0) /* a new database: its folder, or that folder's, must be there */
        return db_check_folder(path, err);
    if (!S_ISREG(st.st_mode))
        return rc_fail(err, "%s: not a regular file", path), -2;
    if (st.st_size == 0)
        return 0;
    sqlite3 *db = NULL;
    char why[512];
    if (open_readonly(path, &db)) { /* unreadable: a failure, not bad input */
        rc_fail(err, "%s: cannot open the results database: %s", path, db_why(db, why, sizeof why));
        sqlite3_close(db);
        return -1;
    }
    sqlite3_stmt *st_tables = NULL;
    int tables = -1;
    if (sqlite3_prepare_v2(db, "SELECT count(*) FROM sqlite_master", -1, &st_tables, NULL) ==
            SQLITE_OK &&
        sqlite3_step(st_tables) == SQLITE_ROW)
        tables = sqlite3_column_int(st_tables, 0);
    sqlite3_finalize(st_tables);
    int rc = 0;
    if (tables < 0) {
        int notadb = sqlite3_errcode(db) == SQLITE_NOTADB;
        rc_fail(err, "%s: %s (%s)", path,
                notadb ? "not an SQLite database" : "cannot read the results database",
                db_why(db, why, sizeof why));
        rc = notadb ? -2 : -1;
    } else if (tables > 0 && has_rcsim_tables(db, why, sizeof why)) {
        rc_fail(err, "%s: an SQLite database, but not rcsim's (%s); nothing was written", path,
                why);
        rc = -2;
    }
    sqlite3_close(db);
    return rc;
}

static int open_rw(const char *path, sqlite3 **db, rc_err *err)
{
    *db = NULL;
    if (make_parent(path, err))
        return -1;
    char why[512];
    /* URIs for the shards that merge attaches read-only (db_readonly_uri);
     * the database's own path cannot be one (db_check_target) */
    if (open_waiting(path, db, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_URI)) {
        int rc = rc_fail(err, "%s: cannot open the results database: %s", path,
                         db_why(*db, why, sizeof why));
        sqlite3_close(*db);
        *db = NULL;
        return rc;
    }
    if (set_up(*db)) {
        rc_fail(err, "%s: cannot set up the results database: %s", path,
                db_why(*db, why, sizeof why));
        sqlite3_close(*db);
        *db = NULL;
        return -1;
    }
    return 0;
}

int db_open(const char *path, sqlite3 **db, rc_err *err)
{
    *db = NULL;
    int rc = db_check_target(path, err);
    return rc ? rc : open_rw(path, db, err);
}

int db_open_scratch(sqlite3 **db, rc_err *err) { return open_rw(":memory:", db, err); }

int db_open_readonly(const char *path, sqlite3 **db, rc_err *err)
{
    *db = NULL;
    struct stat st;
    if (stat(path, &st) != 0)
        return rc_fail(err, "%s: no such results database", path);
    if (!S_ISREG(st.st_mode))
        return rc_fail(err, "%s: not a regular file", path);
    char why[512];
    if (open_readonly(path, db)) {
        int rc = rc_fail(err, "%s: cannot open the results database: %s", path,
                         db_why(*db, why, sizeof why));
        sqlite3_close(*db);
        *db = NULL;
        return rc;
    }
    if (has_rcsim_tables(*db, why, sizeof why)) {
        rc_fail(err, "%s: not an rcsim results database (%s)", path, why);
        sqlite3_close(*db);
        *db = NULL;
        return -1;
    }
    return 0;
}

void db_close(sqlite3 *db) { sqlite3_close(db); }

const char *db_rcsim_version(void) { return RCSIM_VERSION; }

int db_has_run(sqlite3 *db, const char *hash_hex, rc_err *err)
{
    sqlite3_stmt *st;
    if (sqlite3_prepare_v2(db, "SELECT 1 FROM runs WHERE config_hash = ? AND status = 'done'",
                           -1, &st, NULL) != SQLITE_OK)
        return fail_db(db, err, "query");
    sqlite3_bind_text(st, 1, hash_hex, -1, SQLITE_STATIC);
    int rc = sqlite3_step(st);
    sqlite3_finalize(st);
    if (rc != SQLITE_ROW && rc != SQLITE_DONE)
        return fail_db(db, err, "query");
    return rc == SQLITE_ROW;
}

static void host_name(char *out, size_t n)
{
    struct utsname u;
    if (uname(&u) == 0)
        snprintf(out, n, "%s %s %s, %ld cores", u.nodename, u.sysname, u.machine,
                 sysconf(_SC_NPROCESSORS_ONLN));
    else
        snprintf(out, n, "unknown");
}

/* Binds one value per '?' from a list of typed values. */
typedef struct {
    char type; /* 'i' integer, 'd' double, 't' text */
    long long i;
    double d;
    const char *t;
} db_value;

/* A test-only fault: with RCSIM_TEST_DIE_AFTER_ROWS=N in the environment
 * the process kills itself right after the N-th row it writes, between
 * two inserts of one run (test_db, killed_runs_leave_no_rows: the
 * transaction must leave none of them). */
static void die_for_test(void)
{
    static long rows, limit = -1;
    if (limit < 0) {
        const char *v = getenv("RCSIM_TEST_DIE_AFTER_ROWS");
        limit = v ? atol(v) : 0;
    }
    if (limit > 0 && ++rows == limit)
        raise(SIGKILL);
}

static int exec_row(sqlite3 *db, const char *sql, const db_value *v, int n, rc_err *err)
{
    sqlite3_stmt *st;
    if (sqlite3_prepare_v2(db, sql, -1, &st, NULL) != SQLITE_OK)
        return fail_db(db, err, "prepare");
    for (int k = 0; k < n; k++) {
        if (v[k].type == 'i')
            sqlite3_bind_int64(st, k + 1, v[k].i);
        else if (v[k].type == 'd')
            /* NaN and infinity never reach the database: NULL instead */
            isfinite(v[k].d) ? sqlite3_bind_double(st, k + 1, v[k].d) : sqlite3_bind_null(st, k + 1);
        else
            sqlite3_bind_text(st, k + 1, v[k].t, -1, SQLITE_TRANSIENT);
    }
    int rc = sqlite3_step(st);
    sqlite3_finalize(st);
    die_for_test();
    return rc == SQLITE_DONE ? 0 : fail_db(db, err, "write");
}

#define I(x) {'i', (long long)(x), 0, NULL}
#define D(x) {'d', 0, (double)(x), NULL}
#define T(x) {'t', 0, 0, (x)}

/* The runs row: the run keys that are columns (the table in run_config.c),
 * then what the run measured and where it came from. */
static int write_run(sqlite3 *db, const run_config *rc, const scene *s, const run_result *r,
                     int native, const char *config_text, const char *hash_hex, rc_err *err)
{
    char host[256], when[32];
    host_name(host, sizeof host);
    time_t now = time(NULL);
    struct tm tm;
    gmtime_r(&now, &tm);
    strftime(when, sizeof when, "%Y-%m-%dT%H:%M:%SZ", &tm);
    enum { OWN_COLUMNS = 28, MAX_RUN_COLUMNS = RUN_KEY_COLUMNS_MAX + OWN_COLUMNS };
    db_value run[MAX_RUN_COLUMNS];
    char sql[2048] = "INSERT INTO runs (";
    run_key_value keys[RUN_KEY_COLUMNS_MAX];
    int nkeys = run_key_columns(rc, keys), n = 0;
    for (int k = 0; k < nkeys; k++) {
        snprintf(sql + strlen(sql), sizeof sql - strlen(sql), "%s, ", keys[k].name);
        run[n++] = keys[k].text      ? (db_value)T(keys[k].text)
                   : keys[k].is_real ? (db_value)D(keys[k].real)
                                     : (db_value)I(keys[k].integer);
    }
    const db_value own[OWN_COLUMNS] = {
        T(rc->experiment), T(s->name), T(rc->scene_path), T(rc->machine_name),
        T(native ? "native" : "simulated"), T(hash_hex), D(r->elapsed), D(r->host_seconds),
        D(r->samples_per_s), D(r->points_per_s), D(r->display_fps), D(r->load_imbalance),
        I(r->frames_shown), I(r->traced), I(r->held), I(r->in_flight), I(r->evicted[EV_AGE]),
        I(r->evicted[EV_BEHIND]), I(r->evicted[EV_OFFSCREEN]), I(r->evicted[EV_OCCLUDED]),
        I(r->evicted[EV_REPLACED]), I(r->evicted[EV_CAPACITY]), T("done"), T(config_text),
        T(RCSIM_VERSION), T(host), T(when), D(r->longest_tile_wait)};
    snprintf(sql + strlen(sql), sizeof sql - strlen(sql),
             "experiment, scene, scene_path, machine, mode, config_hash, virtual_seconds,"
             " host_seconds, samples_per_s, points_per_s, display_fps, load_imbalance,"
             " frames_shown, points_traced, points_held, points_in_flight, evicted_age,"
             " evicted_behind, evicted_offscreen, evicted_occluded, evicted_replaced,"
             " evicted_capacity, status, config_text, rcsim_version, host, created_at,"
             " longest_tile_wait) VALUES (");
    for (int k = 0; k < OWN_COLUMNS; k++)
        run[n++] = own[k];
    for (int k = 0; k < n; k++)
        snprintf(sql + strlen(sql), sizeof sql - strlen(sql), k ? ",?" : "?");
    snprintf(sql + strlen(sql), sizeof sql - strlen(sql), ")");
    if (exec_row(db, sql, run, n, err))
        return -1;
    return 0;
}

/* One row a vCPU: the engine's columns, then the memory model's
 * statistics by their names. */
static int write_vcpus(sqlite3 *db, long id, const run_result *r, rc_err *err)
{
    enum { SIM_COLUMNS = 11, MAX_COLUMNS = SIM_COLUMNS + MACHINE_STAT_MAX };
    int nstats = r->nmachine_stats;
    assert(nstats <= MACHINE_STAT_MAX);
    char sql[1024] = "INSERT INTO vcpus (run_id, vcpu, role, busy_seconds, messages_sent,"
                     " lock_acquires, bytes_read, bytes_written, memory_cycles, involuntary_switches,"
                     " cpu_share";
    for (int i = 0; i < nstats; i++)
        snprintf(sql + strlen(sql), sizeof sql - strlen(sql), ", %s", machine_stat_name(i));
    snprintf(sql + strlen(sql), sizeof sql - strlen(sql), ") VALUES (?");
    for (int i = 1; i < SIM_COLUMNS + nstats; i++)
        snprintf(sql + strlen(sql), sizeof sql - strlen(sql), ",?");
    snprintf(sql + strlen(sql), sizeof sql - strlen(sql), ")");
    for (int v = 0; v < r->nvcpus; v++) {
        const sim_vcpu_stats *st = &r->vcpu[v];
        db_value row[MAX_COLUMNS] = {I(id), I(v), T(v == r->nvcpus - 1 ? "display" : "renderer"),
                                     D(st->busy_seconds), I(st->messages_sent),
                                     I(st->lock_acquires), I(st->bytes_read),
                                     I(st->bytes_written), I(st->memory_cycles),
                                     I(st->involuntary_switches), D(st->cpu_share)};
        for (int i = 0; i < nstats; i++)
            row[SIM_COLUMNS + i] = (db_value)I(r->machine_stats[(size_t)v * (size_t)nstats + (size_t)i]);
        if (exec_row(db, sql, row, SIM_COLUMNS + nstats, err))
            return -1;
    }
    return 0;
}

static int write_rows(sqlite3 *db, const run_config *rc, const scene *s, const run_result *r,
                      int native, const char *config_text, const char *hash_hex, long *id,
                      rc_err *err)
{
    if (write_run(db, rc, s, r, native, config_text, hash_hex, err))
        return -1;
    *id = (long)sqlite3_last_insert_rowid(db);
    for (int c = 0; c < C_COUNT; c++) {
        const db_value row[] = {I(*id), T(component_names[c]), I(r->events[c]), D(r->seconds[c]),
                                D(r->rate[c])};
        if (exec_row(db, "INSERT INTO components VALUES (?,?,?,?,?)", row, 5, err))
            return -1;
    }
    for (int f = 0; f < r->nframes; f++) {
        const db_value row[] = {I(*id), I(f), D(r->frames[f].time), D(r->frames[f].rmse),
                                D(r->frames[f].psnr)};
        if (exec_row(db, "INSERT INTO frames VALUES (?,?,?,?,?)", row, 5, err))
            return -1;
    }
    return write_vcpus(db, *id, r, err);
}

long db_write_run(sqlite3 *db, const run_config *rc, const scene *s, const run_result *r,
                  int native, const char *config_text, const char *hash_hex, rc_err *err)
{
    if (sqlite3_exec(db, "BEGIN IMMEDIATE", NULL, NULL, NULL) != SQLITE_OK)
        return fail_db(db, err, "begin");
    /* Another process may have written the same run (the same config
     * twice in a parallel sweep, two sweeps at once) since we looked:
     * inside the transaction that is known for sure, and it is a skip. */
    int present = db_has_run(db, hash_hex, err);
    if (present != 0) {
        sqlite3_exec(db, "ROLLBACK", NULL, NULL, NULL);
        return present == 1 ? 0 : -1;
    }
    long id = -1;
    if (write_rows(db, rc, s, r, native, config_text, hash_hex, &id, err) ||
        sqlite3_exec(db, "COMMIT", NULL, NULL, NULL) != SQLITE_OK) {
        if (!err->msg[0])
            fail_db(db, err, "commit");
        sqlite3_exec(db, "ROLLBACK", NULL, NULL, NULL);
        return -1;
    }
    return id;
}

/* A --where is the user's SQL, and a recursive CTE in it can run for
 * ever or fill memory: the report stops after REPORT_MAX_STEPS of
 * SQLite's virtual machine (about 10 s on the 2-core development host; a
 * report of 100,000 runs takes about 10^7) and past REPORT_MAX_HEAP.
 * Regression test: test_hostile3 runaway_where_is_stopped. */
#define REPORT_MAX_STEPS 400000000LL
#define REPORT_STEPS_A_CALL 1000
#define REPORT_MAX_HEAP (512LL << 20)

static int report_budget(void *left) { return --*(long long *)left < 0; }

int db_report(sqlite3 *db, const char *where_sql, FILE *out, rc_err *err)
{
    long long left = REPORT_MAX_STEPS / REPORT_STEPS_A_CALL;
    sqlite3_progress_handler(db, REPORT_STEPS_A_CALL, report_budget, &left);
    sqlite3_hard_heap_limit64(REPORT_MAX_HEAP);
    char *sql = sqlite3_mprintf(
        "SELECT id, experiment, scene, method, vcpus, width || 'x' || height, tile_size, scheduling,"
        " placement, sync, mode, virtual_seconds, host_seconds, samples_per_s,"
        " points_per_s, display_fps, load_imbalance FROM runs %s%s ORDER BY id",
        where_sql ? "WHERE " : "", where_sql ? where_sql : "");
    if (!sql)
        return rc_fail(err, "report: out of memory");
    sqlite3_stmt *st;
    const char *tail = NULL;
    int prc = sqlite3_prepare_v2(db, sql, -1, &st, &tail);
    /* one statement only: what follows the first must be blank */
    int extra = prc == SQLITE_OK && tail && tail[strspn(tail, " \t\r\n;")];
    sqlite3_free(sql);
    if (prc != SQLITE_OK)
        return rc_fail(err, "report: --where: %s", sqlite3_errmsg(db));
    if (extra) {
        sqlite3_finalize(st);
        return rc_fail(err, "report: --where: one condition, not more than one statement");
    }
    fprintf(out, "%5s %-11s %-7s %-12s %5s %-9s %4s %-8s %-11s %-7s %-9s %8s %8s %11s %11s %6s %6s\n",
            "id", "experiment", "scene", "method", "vcpus", "size", "tile", "sched", "placement", "sync",
            "mode", "virt_s", "host_s", "samples/s", "points/s", "fps", "imbal");
    int rc;
    while ((rc = sqlite3_step(st)) == SQLITE_ROW)
        fprintf(out,
                "%5lld %-11s %-7s %-12s %5d %-9s %4d %-8s %-11s %-7s %-9s %8.3f %8.3f %11.4g "
                "%11.4g %6.2f %6.3f\n",
                (long long)sqlite3_column_int64(st, 0), sqlite3_column_text(st, 1),
                sqlite3_column_text(st, 2), sqlite3_column_text(st, 3), sqlite3_column_int(st, 4),
                sqlite3_column_text(st, 5), sqlite3_column_int(st, 6),
                sqlite3_column_text(st, 7), sqlite3_column_text(st, 8),
                sqlite3_column_text(st, 9), sqlite3_column_text(st, 10),
                sqlite3_column_double(st, 11), sqlite3_column_double(st, 12),
                sqlite3_column_double(st, 13), sqlite3_column_double(st, 14),
                sqlite3_column_double(st, 15), sqlite3_column_double(st, 16));
    int code = sqlite3_errcode(db);
    sqlite3_finalize(st);
    sqlite3_progress_handler(db, 0, NULL, NULL);
    if (rc == SQLITE_INTERRUPT)
        return rc_fail(err, "report: --where: stopped after %lld of SQLite's steps, the most a "
                            "report may take (a recursive query without an end?)",
                       REPORT_MAX_STEPS);
    if (rc == SQLITE_NOMEM || code == SQLITE_NOMEM)
        return rc_fail(err, "report: --where: stopped at %lld MiB of memory, the most a report "
                            "may take (a recursive query without an end?)",
                       REPORT_MAX_HEAP >> 20);
    if (rc != SQLITE_DONE)
        return rc_fail(err, "report: %s", sqlite3_errmsg(db));
    return 0;
}

int db_set_plan(sqlite3 *db, const char *experiment, int n, const char (*hash)[20],
                char *const *run, rc_err *err)
{
    if (sqlite3_exec(db, "BEGIN IMMEDIATE", NULL, NULL, NULL) != SQLITE_OK)
        return fail_db(db, err, "cannot start the plan's transaction");
    sqlite3_stmt *del = NULL, *ins = NULL;
    int rc = sqlite3_prepare_v2(db, "DELETE FROM plans WHERE experiment = ?1", -1, &del, NULL);
    if (rc == SQLITE_OK)
        rc = sqlite3_prepare_v2(db, "INSERT INTO plans VALUES (?1, ?2, ?3, ?4)", -1, &ins, NULL);
    if (rc == SQLITE_OK) {
        sqlite3_bind_text(del, 1, experiment, -1, SQLITE_STATIC);
        rc = sqlite3_step(del) == SQLITE_DONE ? SQLITE_OK : SQLITE_ERROR;
    }
    for (int i = 0; i < n && rc == SQLITE_OK; i++) {
        sqlite3_reset(ins);
        sqlite3_bind_text(ins, 1, experiment, -1, SQLITE_STATIC);
        sqlite3_bind_int(ins, 2, i);
        sqlite3_bind_text(ins, 3, hash[i], -1, SQLITE_STATIC);
        sqlite3_bind_text(ins, 4, run[i], -1, SQLITE_STATIC);
        int step = sqlite3_step(ins);
        rc = step == SQLITE_DONE ? SQLITE_OK : SQLITE_ERROR;
    }
    sqlite3_finalize(del);
    sqlite3_finalize(ins);
    if (rc != SQLITE_OK || sqlite3_exec(db, "COMMIT", NULL, NULL, NULL) != SQLITE_OK) {
        int r = fail_db(db, err, "cannot record the sweep's plan");
        sqlite3_exec(db, "ROLLBACK", NULL, NULL, NULL);
        return r;
    }
    return 0;
}
