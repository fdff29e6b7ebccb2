/* db_merge.c - copying runs between results databases: shards merged
 * into one, and twins (below).
 *
 * A shard is an ordinary results database written by one job of a sweep
 * that ran elsewhere (GNU parallel, a Slurm array task). Each finished run
 * of the shard whose config hash the target lacks is copied with all its
 * rows and provenance (config text, version, host, time); runs the target
 * already has are left alone, so merging a shard twice changes nothing.
 *
 * Why the column lists come from the target's own schema: the copy then
 * follows the schema as it grows, and a shard written by an rcsim with a
 * different schema is refused instead of being copied column-shifted. */
#include "db_internal.h"
#include "grow.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

static const char *const child_tables[] = {"components", "frames", "vcpus"};
#define NCHILD 3

/* Whether name is one of the NULL-terminated names (none if NULL). */
static int listed(const char *name, const char *const *names)
{
    for (; names && *names; names++)
        if (strcmp(name, *names) == 0)
            return 1;
    return 0;
}

/* The comma-separated column names of schema.table, leaving out those
 * skip lists (NULL-terminated; NULL: none). Returns the number of
 * columns, or -1. */
static int column_list(sqlite3 *db, const char *schema, const char *table,
                       const char *const *skip, char *out, size_t n)
{
    char sql[200];
    snprintf(sql, sizeof sql, "PRAGMA %s.table_info(%s)", schema, table);
    sqlite3_stmt *st;
    if (sqlite3_prepare_v2(db, sql, -1, &st, NULL) != SQLITE_OK)
        return -1;
    int count = 0;
    size_t used = 0;
    out[0] = '\0';
    while (sqlite3_step(st) == SQLITE_ROW) {
        const char *name = (const char *)sqlite3_column_text(st, 1);
        if (listed(name, skip))
            continue;
        int w = snprintf(out + used, n - used, "%s%s", count ? ", " : "", name);
        if (w < 0 || (size_t)w >= n - used) {
            sqlite3_finalize(st);
            return -1;
        }
        used += (size_t)w;
        count++;
    }
    sqlite3_finalize(st);
    return count;
}

/* The shard must hold the same four tables with the same columns. */
static int same_schema(sqlite3 *db, const char *shard_path, rc_err *err)
{
    const char *tables[] = {"runs", "components", "frames", "vcpus"};
    for (int t = 0; t < 4; t++) {
        char mine[2048], theirs[2048];
        int a = column_list(db, "main", tables[t], NULL, mine, sizeof mine);
        int b = column_list(db, "shard", tables[t], NULL, theirs, sizeof theirs);
        if (b <= 0)
            return rc_fail(err, "%s: not an rcsim results database (no table '%s')", shard_path,
                           tables[t]);
        if (a != b || strcmp(mine, theirs) != 0)
            return rc_fail(err, "%s: table '%s' has other columns than this rcsim writes "
                                "(written by another version?)", shard_path, tables[t]);
    }
    /* a shard's hashes are compared with ours: they must be made alike */
    if (!db_identity_current(db, "shard"))
        return rc_fail(err, "%s: made by an older rcsim, whose run identities came from its "
                            "files' text: re-key it first (rcsim merge %s, with no shard)",
                       shard_path, shard_path);
    return 0;
}

static int exec_ids(sqlite3 *db, const char *sql, sqlite3_int64 a, sqlite3_int64 b)
{
    sqlite3_stmt *st;
    if (sqlite3_prepare_v2(db, sql, -1, &st, NULL) != SQLITE_OK)
        return -1;
    sqlite3_bind_int64(st, 1, a);
    if (b >= 0)
        sqlite3_bind_int64(st, 2, b);
    int rc = sqlite3_step(st);
    sqlite3_finalize(st);
    return rc == SQLITE_DONE ? 0 : -1;
}

/* Copies the child rows of run old_id in schema from to run new_id. */
static int copy_children(sqlite3 *db, const char *from, sqlite3_int64 old_id,
                         sqlite3_int64 new_id, rc_err *err)
{
    char sql[8192];
    for (int t = 0; t < NCHILD; t++) {
        char cols[2048];
        if (column_list(db, "main", child_tables[t], (const char *const[]){"run_id", NULL}, cols,
                        sizeof cols) <= 0)
            return rc_fail(err, "reading the columns of %s", child_tables[t]);
        snprintf(sql, sizeof sql,
                 "INSERT INTO main.%s (run_id, %s) SELECT ?, %s FROM %s.%s WHERE run_id = ?",
                 child_tables[t], cols, cols, from, child_tables[t]);
        if (exec_ids(db, sql, new_id, old_id))
            return rc_fail(err, "copying %s of run %lld: %s", child_tables[t],
                           (long long)old_id, sqlite3_errmsg(db));
    }
    return 0;
}

/* Copies one shard run (old id) and its child rows. */
static int copy_run(sqlite3 *db, sqlite3_int64 old_id, const char *run_cols, rc_err *err)
{
    char sql[8192];
    snprintf(sql, sizeof sql, "INSERT INTO main.runs (%s) SELECT %s FROM shard.runs WHERE id = ?",
             run_cols, run_cols);
    if (exec_ids(db, sql, old_id, -1))
        return rc_fail(err, "copying run %lld: %s", (long long)old_id, sqlite3_errmsg(db));
    return copy_children(db, "shard", old_id, sqlite3_last_insert_rowid(db), err);
}

/* Copies the shard's missing runs in its id order, in one transaction. */
static int copy_missing(sqlite3 *db, int *added, int *present, rc_err *err)
{
    char run_cols[2048];
    if (column_list(db, "main", "runs", (const char *const[]){"id", NULL}, run_cols,
                    sizeof run_cols) <= 0)
        return rc_fail(err, "reading the columns of runs");
    sqlite3_stmt *st;
    if (sqlite3_prepare_v2(db,
                           "SELECT s.id, EXISTS (SELECT 1 FROM main.runs m"
                           " WHERE m.config_hash = s.config_hash) FROM shard.runs s"
                           " WHERE s.status = 'done' ORDER BY s.id",
                           -1, &st, NULL) != SQLITE_OK)
        return rc_fail(err, "reading runs: %s", sqlite3_errmsg(db));
    /* the ids are read first: inserting while stepping would see new rows */
    sqlite3_int64 *ids = NULL;
    int n = 0, cap = 0, rc;
    while ((rc = sqlite3_step(st)) == SQLITE_ROW) {
        if (sqlite3_column_int(st, 1)) {
            (*present)++;
            continue;
        }
        RC_GROW_OR_ABORT(ids, n, cap, 64);
        ids[n++] = sqlite3_column_int64(st, 0);
    }
    sqlite3_finalize(st);
    int status = rc == SQLITE_DONE ? 0 : rc_fail(err, "reading runs: %s", sqlite3_errmsg(db));
    for (int k = 0; k < n && !status; k++)
        status = copy_run(db, ids[k], run_cols, err);
    if (!status)
        *added += n;
    free(ids);
    return status;
}

static int attach(sqlite3 *db, const char *shard_path, rc_err *err)
{
    /* ATTACH would create a missing file: check first */
    if (access(shard_path, R_OK) != 0)
        return rc_fail(err, "%s: no such shard database", shard_path);
    /* a shard is input: attached read-only, so that a folder we may not
     * write is no obstacle and nothing appears beside it; one in a WAL
     * journal that mode=ro cannot open there is read immutable */
    int rc = SQLITE_ERROR;
    char why[512] = "";
    for (int immutable = 0; immutable < 2 && rc != SQLITE_DONE; immutable++) {
        char *uri = db_readonly_uri(shard_path, immutable);
        sqlite3_stmt *st;
        if (!uri ||
            sqlite3_prepare_v2(db, "ATTACH DATABASE ? AS shard", -1, &st, NULL) != SQLITE_OK) {
            sqlite3_free(uri);
            return rc_fail(err, "%s: %s", shard_path, uri ? sqlite3_errmsg(db) : "out of memory");
        }
        sqlite3_bind_text(st, 1, uri, -1, SQLITE_TRANSIENT);
        rc = sqlite3_step(st);
        sqlite3_finalize(st);
        sqlite3_free(uri);
        /* the ATTACH itself succeeds; a file it cannot read shows here */
        if (rc == SQLITE_DONE &&
            sqlite3_exec(db, "SELECT count(*) FROM shard.sqlite_master", NULL, NULL, NULL) !=
                SQLITE_OK) {
            rc = sqlite3_errcode(db);
            snprintf(why, sizeof why, "%s", sqlite3_errmsg(db));
            sqlite3_exec(db, "DETACH DATABASE shard", NULL, NULL, NULL);
        } else if (rc != SQLITE_DONE) {
            snprintf(why, sizeof why, "%s", sqlite3_errmsg(db));
        }
    }
    if (rc != SQLITE_DONE)
        return rc_fail(err, "%s: cannot open the shard: %s", shard_path, why);
    if (same_schema(db, shard_path, err)) {
        sqlite3_exec(db, "DETACH DATABASE shard", NULL, NULL, NULL);
        return -1;
    }
    return 0;
}

int db_check_shard(sqlite3 *db, const char *shard_path, rc_err *err)
{
    if (attach(db, shard_path, err))
        return -1;
    sqlite3_exec(db, "DETACH DATABASE shard", NULL, NULL, NULL);
    return 0;
}

/* The shard's sweep plans (an emitted job records its experiment's),
 * each replacing the experiment's plan in db. */
static int copy_plans(sqlite3 *db, rc_err *err)
{
    sqlite3_stmt *st = NULL;
    int has = sqlite3_prepare_v2(db, "SELECT count(*) FROM shard.sqlite_master WHERE type = "
                                     "'table' AND name = 'plans'", -1, &st, NULL) == SQLITE_OK &&
              sqlite3_step(st) == SQLITE_ROW && sqlite3_column_int(st, 0) > 0;
    sqlite3_finalize(st);
    if (!has) /* a shard an older rcsim made records none */
        return 0;
    if (sqlite3_exec(db,
                     "DELETE FROM main.plans WHERE experiment IN (SELECT experiment FROM "
                     "shard.plans); INSERT INTO main.plans SELECT * FROM shard.plans;",
                     NULL, NULL, NULL) != SQLITE_OK)
        return rc_fail(err, "copying the sweep plans: %s", sqlite3_errmsg(db));
    return 0;
}

int db_merge_shard(sqlite3 *db, const char *shard_path, int *added, int *present, rc_err *err)
{
    if (attach(db, shard_path, err))
        return -1;
    int status = 0, a = 0, p = 0;
    if (sqlite3_exec(db, "BEGIN IMMEDIATE", NULL, NULL, NULL) != SQLITE_OK)
        status = rc_fail(err, "%s: begin: %s", shard_path, sqlite3_errmsg(db));
    else if (copy_missing(db, &a, &p, err) || copy_plans(db, err) ||
             sqlite3_exec(db, "COMMIT", NULL, NULL, NULL) != SQLITE_OK) {
        char why[sizeof err->msg];
        snprintf(why, sizeof why, "%s", err->msg[0] ? err->msg : sqlite3_errmsg(db));
        status = rc_fail(err, "%s: %s", shard_path, why);
        sqlite3_exec(db, "ROLLBACK", NULL, NULL, NULL);
    } else {
        *added += a;
        *present += p;
    }
    sqlite3_exec(db, "DETACH DATABASE shard", NULL, NULL, NULL);
    return status;
}

/* ---- twins ----
 *
 * Two runs whose config texts differ only in the experiment's name are
 * the same run: the text holds every value and every input file's
 * content, and a simulated run is a function of it (DESIGN.md,
 * determinism). The seed's figures share runs (the teapot at 31
 * renderers is in figures 4 and 7 and the scheduling table), so the
 * second is copied from the first, with its own name, text and hash. A
 * native run measures the host each time and is never copied. */

const char *db_twin_text(const char *config_text)
{
    static const char head[] = "[run]\nexperiment = ", mode[] = "mode = simulated\n";
    if (!config_text || strncmp(config_text, head, sizeof head - 1) != 0)
        return NULL;
    const char *nl = strchr(config_text + sizeof head - 1, '\n');
    return nl && strncmp(nl + 1, mode, sizeof mode - 1) == 0 ? nl + 1 : NULL;
}

/* The finished simulated runs whose key columns (method, vCPUs, size,
 * scheduling, ...) are rc's: a twin has them all, and the texts of the
 * others are not read (a database may hold thousands of runs). */
static sqlite3_stmt *twin_candidates(sqlite3 *db, const run_config *rc)
{
    run_key_value keys[RUN_KEY_COLUMNS_MAX];
    int n = run_key_columns(rc, keys);
    char sql[2048] = "SELECT id, config_text FROM runs WHERE status = 'done' AND "
                     "mode = 'simulated'";
    for (int k = 0; k < n; k++)
        snprintf(sql + strlen(sql), sizeof sql - strlen(sql), " AND %s = ?", keys[k].name);
    snprintf(sql + strlen(sql), sizeof sql - strlen(sql), " ORDER BY id");
    sqlite3_stmt *st;
    if (sqlite3_prepare_v2(db, sql, -1, &st, NULL) != SQLITE_OK)
        return NULL;
    for (int k = 0; k < n; k++)
        if (keys[k].text)
            sqlite3_bind_text(st, k + 1, keys[k].text, -1, SQLITE_TRANSIENT);
        else if (keys[k].is_real)
            sqlite3_bind_double(st, k + 1, keys[k].real); /* a NaN matches none */
        else
            sqlite3_bind_int64(st, k + 1, keys[k].integer);
    return st;
}

long db_find_twin(sqlite3 *db, const run_config *rc, const char *config_text, rc_err *err)
{
    const char *mine = db_twin_text(config_text);
    if (!mine)
        return 0;
    sqlite3_stmt *st = twin_candidates(db, rc);
    if (!st)
        return rc_fail(err, "results database: looking for a twin: %s", sqlite3_errmsg(db));
    long id = 0;
    int step;
    while (!id && (step = sqlite3_step(st)) == SQLITE_ROW) {
        const char *theirs = db_twin_text((const char *)sqlite3_column_text(st, 1));
        if (theirs && strcmp(theirs, mine) == 0)
            id = (long)sqlite3_column_int64(st, 0);
    }
    if (!id && step != SQLITE_DONE)
        id = rc_fail(err, "results database: looking for a twin: %s", sqlite3_errmsg(db));
    sqlite3_finalize(st);
    return id;
}

long db_copy_twin(sqlite3 *db, long twin, const char *experiment, const char *config_text,
                  const char *hash_hex, rc_err *err)
{
    /* the twin's own three columns from parameters 1 to 3, the rest as they are */
    static const char *const own[] = {"id", "experiment", "config_text", "config_hash", NULL};
    char cols[2048], sql[8192];
    if (column_list(db, "main", "runs", own, cols, sizeof cols) <= 0)
        return rc_fail(err, "results database: reading the columns of runs");
    if (sqlite3_exec(db, "BEGIN IMMEDIATE", NULL, NULL, NULL) != SQLITE_OK)
        return rc_fail(err, "results database: begin: %s", sqlite3_errmsg(db));
    int present = db_has_run(db, hash_hex, err); /* written meanwhile: a skip */
    if (present != 0) {
        sqlite3_exec(db, "ROLLBACK", NULL, NULL, NULL);
        return present == 1 ? 0 : -1;
    }
    snprintf(sql, sizeof sql,
             "INSERT INTO main.runs (experiment, config_text, config_hash, %s)"
             " SELECT ?1, ?2, ?3, %s FROM main.runs WHERE id = ?4", cols, cols);
    sqlite3_stmt *st;
    int ok = sqlite3_prepare_v2(db, sql, -1, &st, NULL) == SQLITE_OK;
    if (ok) {
        sqlite3_bind_text(st, 1, experiment, -1, SQLITE_STATIC);
        sqlite3_bind_text(st, 2, config_text, -1, SQLITE_STATIC);
        sqlite3_bind_text(st, 3, hash_hex, -1, SQLITE_STATIC);
        sqlite3_bind_int64(st, 4, twin);
        ok = sqlite3_step(st) == SQLITE_DONE && sqlite3_changes(db) == 1;
        sqlite3_finalize(st);
    }
    long id = ok ? (long)sqlite3_last_insert_rowid(db) : -1;
    if (!ok)
        rc_fail(err, "results database: copying run %ld: %s", twin, sqlite3_errmsg(db));
    else if (copy_children(db, "main", twin, id, err) ||
             sqlite3_exec(db, "COMMIT", NULL, NULL, NULL) != SQLITE_OK)
        id = -1;
    if (id < 0) {
        if (!err->msg[0])
            rc_fail(err, "results database: commit: %s", sqlite3_errmsg(db));
        sqlite3_exec(db, "ROLLBACK", NULL, NULL, NULL);
    }
    return id;
}
