/* results_db.c - the SQLite schema, and opening a results database: made
 * and brought up to date for writing, or read only as it is. The rows a
 * run writes are db_write.c's. */
#include "db_internal.h"

#include "machine.h"
#include "record.h"

#include <assert.h>
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#ifndef RCSIM_VERSION
#define RCSIM_VERSION "unknown"
#endif

static const char *const schema_head =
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
    " virtual_time REAL, rmse REAL, psnr REAL, PRIMARY KEY (run_id, frame));";

/* The vcpus table: the engine's columns, then the memory model's
 * statistics under the names the model gives them (machine_stat_name),
 * written nowhere else. */
static const char *const vcpus_head =
    "CREATE TABLE IF NOT EXISTS vcpus ("
    " run_id INTEGER NOT NULL REFERENCES runs(id), vcpu INTEGER NOT NULL, role TEXT,"
    " busy_seconds REAL, messages_sent INTEGER, lock_acquires INTEGER,"
    " bytes_read INTEGER, bytes_written INTEGER, memory_cycles INTEGER,"
    " involuntary_switches INTEGER, cpu_share REAL";

static const char *const schema_tail =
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

/* The whole schema, made once (sqlite3_mprintf's memory, kept). */
static const char *schema(void)
{
    static char *text;
    if (text)
        return text;
    char *cols = sqlite3_mprintf("%s", vcpus_head);
    for (int i = 0; cols && i < machine_stat_count(); i++) {
        char *more = sqlite3_mprintf("%s, %s INTEGER", cols, machine_stat_name(i));
        sqlite3_free(cols);
        cols = more;
    }
    text = cols ? sqlite3_mprintf("%s%s, PRIMARY KEY (run_id, vcpu));%s", schema_head, cols,
                                  schema_tail)
                : NULL;
    sqlite3_free(cols);
    return text;
}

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

int db_fail(sqlite3 *db, rc_err *err, const char *what)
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

/* The first column of the first row of sql as an int; -1 without one. */
static int query_int(sqlite3 *db, char *sql)
{
    sqlite3_stmt *st = NULL;
    int v = sql && sqlite3_prepare_v2(db, sql, -1, &st, NULL) == SQLITE_OK &&
                    sqlite3_step(st) == SQLITE_ROW
                ? sqlite3_column_int(st, 0)
                : -1;
    sqlite3_finalize(st);
    sqlite3_free(sql);
    return v;
}

/* Adds the columns of cols[0..n) (table, column, type) not there yet. */
static int add_columns(sqlite3 *db, const char *const (*cols)[3], size_t n)
{
    for (size_t i = 0; i < n; i++) {
        int have = query_int(db, sqlite3_mprintf("SELECT count(*) FROM pragma_table_info('%q') "
                                                 "WHERE name = '%q'",
                                                 cols[i][0], cols[i][1]));
        if (have < 0)
            return sqlite3_errcode(db) != SQLITE_OK ? sqlite3_errcode(db) : SQLITE_ERROR;
        if (have > 0)
            continue;
        char *alter = sqlite3_mprintf("ALTER TABLE %s ADD COLUMN %s %s", cols[i][0], cols[i][1],
                                      cols[i][2]);
        int rc = alter ? sqlite3_exec(db, alter, NULL, NULL, NULL) : SQLITE_NOMEM;
        sqlite3_free(alter);
        if (rc != SQLITE_OK)
            return rc;
    }
    return SQLITE_OK;
}

/* A run's identity (its config hash) is made from the values of its keys
 * and files since identity version 2 (run_config_text); before, from the
 * files' text, comments and all. The version is the database's
 * user_version. A database an older rcsim made has 0: its runs are
 * re-keyed from the text each stored (run_config_rekey) on its first
 * open for writing, its plans with them; a run the new identity makes a
 * twin of a newer one is dropped, as a sweep would have skipped it. One
 * whose text cannot be re-keyed is refused before anything is written
 * (db_check_target). Regression tests: test_db old_database_is_rekeyed,
 * old_database_that_cannot_be_rekeyed_is_refused. */
#define DB_IDENTITY_VERSION 2

static int user_version(sqlite3 *db, const char *schema_name)
{
    return query_int(db, sqlite3_mprintf("PRAGMA %s.user_version", schema_name));
}

int db_identity_current(sqlite3 *db, const char *schema_name)
{
    return user_version(db, schema_name) >= DB_IDENTITY_VERSION ||
           query_int(db, sqlite3_mprintf("SELECT count(*) FROM %s.runs", schema_name)) == 0;
}

/* The first run of an old database whose identity cannot be re-keyed
 * (0: every one can), with its id in *id. */
static int rekey_blocked(sqlite3 *db, long *id)
{
    sqlite3_stmt *st = NULL;
    int blocked = 0;
    if (sqlite3_prepare_v2(db, "SELECT id, config_text FROM runs ORDER BY id", -1, &st, NULL) !=
        SQLITE_OK)
        return -1;
    while (!blocked && sqlite3_step(st) == SQLITE_ROW) {
        const char *text = (const char *)sqlite3_column_text(st, 1);
        char *now = text ? run_config_rekey(text) : NULL;
        if (!now) {
            blocked = 1;
            *id = (long)sqlite3_column_int64(st, 0);
        }
        free(now);
    }
    sqlite3_finalize(st);
    return blocked;
}

/* Deletes run id and its rows. */
static int drop_run(sqlite3 *db, sqlite3_int64 id)
{
    static const char *const tables[] = {"components", "frames", "vcpus", "runs"};
    int rc = SQLITE_OK;
    for (int i = 0; i < 4 && rc == SQLITE_OK; i++) {
        char *q = sqlite3_mprintf("DELETE FROM %s WHERE %s = %lld", tables[i],
                                  i == 3 ? "id" : "run_id", (long long)id);
        rc = q ? sqlite3_exec(db, q, NULL, NULL, NULL) : SQLITE_NOMEM;
        sqlite3_free(q);
    }
    return rc;
}

/* Every run's text and hash made anew, newest first; the plans' hashes
 * follow their runs', and an experiment's plan with a point that has no
 * run is dropped (its next sweep records it again). */
static int rekey_runs(sqlite3 *db)
{
    sqlite3_stmt *sel = NULL, *upd = NULL, *taken = NULL;
    int rc = sqlite3_exec(db, "CREATE TEMP TABLE rekeyed (old TEXT PRIMARY KEY, new TEXT)", NULL,
                          NULL, NULL);
    if (rc == SQLITE_OK)
        rc = sqlite3_prepare_v2(db, "SELECT id, config_text, config_hash FROM runs ORDER BY id DESC",
                                -1, &sel, NULL);
    if (rc == SQLITE_OK)
        rc = sqlite3_prepare_v2(db, "UPDATE runs SET config_text = ?1, config_hash = ?2 WHERE id = ?3",
                                -1, &upd, NULL);
    if (rc == SQLITE_OK)
        rc = sqlite3_prepare_v2(db, "SELECT 1 FROM runs WHERE config_hash = ?1 AND id > ?2", -1,
                                &taken, NULL);
    while (rc == SQLITE_OK && sqlite3_step(sel) == SQLITE_ROW) {
        sqlite3_int64 id = sqlite3_column_int64(sel, 0);
        const char *text = (const char *)sqlite3_column_text(sel, 1);
        char *now = text ? run_config_rekey(text) : NULL;
        if (!now) {
            rc = SQLITE_CONSTRAINT; /* db_check_target refused it before */
            break;
        }
        char hash[20];
        record_hash_hex(now, hash);
        char *q = sqlite3_mprintf("INSERT OR REPLACE INTO temp.rekeyed VALUES (%Q, %Q)",
                                  (const char *)sqlite3_column_text(sel, 2), hash);
        rc = q ? sqlite3_exec(db, q, NULL, NULL, NULL) : SQLITE_NOMEM;
        sqlite3_free(q);
        sqlite3_reset(taken);
        sqlite3_bind_text(taken, 1, hash, -1, SQLITE_TRANSIENT);
        sqlite3_bind_int64(taken, 2, id);
        int twin = sqlite3_step(taken) == SQLITE_ROW;
        if (rc == SQLITE_OK && twin) {
            rc = drop_run(db, id);
        } else if (rc == SQLITE_OK) {
            sqlite3_reset(upd);
            sqlite3_bind_text(upd, 1, now, -1, SQLITE_TRANSIENT);
            sqlite3_bind_text(upd, 2, hash, -1, SQLITE_TRANSIENT);
            sqlite3_bind_int64(upd, 3, id);
            rc = sqlite3_step(upd) == SQLITE_DONE ? SQLITE_OK : sqlite3_errcode(db);
        }
        free(now);
    }
    sqlite3_finalize(sel);
    sqlite3_finalize(upd);
    sqlite3_finalize(taken);
    if (rc == SQLITE_OK)
        rc = sqlite3_exec(db,
                          "DELETE FROM plans WHERE experiment IN (SELECT experiment FROM plans "
                          "WHERE config_hash NOT IN (SELECT old FROM temp.rekeyed));"
                          "UPDATE plans SET config_hash = (SELECT new FROM temp.rekeyed WHERE "
                          "old = plans.config_hash);",
                          NULL, NULL, NULL);
    sqlite3_exec(db, "DROP TABLE IF EXISTS temp.rekeyed", NULL, NULL, NULL);
    return rc;
}

/* Brings a database's identities to DB_IDENTITY_VERSION, in one
 * transaction. */
static int update_identity(sqlite3 *db)
{
    if (user_version(db, "main") >= DB_IDENTITY_VERSION)
        return SQLITE_OK;
    int rc = sqlite3_exec(db, "BEGIN IMMEDIATE", NULL, NULL, NULL);
    if (rc != SQLITE_OK)
        return rc;
    rc = rekey_runs(db);
    char *set = sqlite3_mprintf("PRAGMA user_version = %d", DB_IDENTITY_VERSION);
    if (rc == SQLITE_OK)
        rc = set ? sqlite3_exec(db, set, NULL, NULL, NULL) : SQLITE_NOMEM;
    sqlite3_free(set);
    if (rc == SQLITE_OK)
        rc = sqlite3_exec(db, "COMMIT", NULL, NULL, NULL);
    if (rc != SQLITE_OK)
        sqlite3_exec(db, "ROLLBACK", NULL, NULL, NULL);
    return rc;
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
            rc = schema() ? sqlite3_exec(db, schema(), NULL, NULL, NULL) : SQLITE_NOMEM;
        if (rc == SQLITE_OK)
            rc = add_columns(db, added_columns, sizeof added_columns / sizeof added_columns[0]);
        if (rc == SQLITE_OK)
            rc = update_identity(db);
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
    } else if (tables > 0 && !db_identity_current(db, "main")) {
        long id = 0;
        if (rekey_blocked(db, &id) != 0) {
            rc_fail(err, "%s: made by an older rcsim, whose run identities came from its files' "
                         "text, and run %ld's cannot be made again from the text it stored; "
                         "nothing was written: give a new --db (or delete that run)",
                    path, id);
            rc = -2;
        }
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
