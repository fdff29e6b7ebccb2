/* db_write.c - a run's rows, a sweep's plan and the report, on a
 * database results_db.c opened.
 *
 * Why one transaction per run: a run killed or failed half way must leave
 * no rows, so a sweep can resume by config hash; SQLite's atomic commit
 * gives exactly that. */
#include "db_internal.h"

#include "machine.h"

#include <assert.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/utsname.h>
#include <time.h>
#include <unistd.h>

int db_has_run(sqlite3 *db, const char *hash_hex, rc_err *err)
{
    sqlite3_stmt *st;
    if (sqlite3_prepare_v2(db, "SELECT 1 FROM runs WHERE config_hash = ? AND status = 'done'",
                           -1, &st, NULL) != SQLITE_OK)
        return db_fail(db, err, "query");
    sqlite3_bind_text(st, 1, hash_hex, -1, SQLITE_STATIC);
    int rc = sqlite3_step(st);
    sqlite3_finalize(st);
    if (rc != SQLITE_ROW && rc != SQLITE_DONE)
        return db_fail(db, err, "query");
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
        return db_fail(db, err, "prepare");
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
    return rc == SQLITE_DONE ? 0 : db_fail(db, err, "write");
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
        T(db_rcsim_version()), T(host), T(when), D(r->longest_tile_wait)};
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
        return db_fail(db, err, "begin");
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
            db_fail(db, err, "commit");
        sqlite3_exec(db, "ROLLBACK", NULL, NULL, NULL);
        return -1;
    }
    return id;
}

/* A --where is the user's SQL, and a recursive CTE in it can run for
 * ever or fill memory: the report stops after REPORT_MAX_STEPS of
 * SQLite's virtual machine (about 2.5 s on the 2-core development host; a
 * report of 100,000 runs takes about 10^7) and past REPORT_MAX_HEAP.
 * Regression test: test_hostile3 runaway_where_is_stopped. */
#define REPORT_MAX_STEPS 100000000LL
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
        return db_fail(db, err, "cannot start the plan's transaction");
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
        int r = db_fail(db, err, "cannot record the sweep's plan");
        sqlite3_exec(db, "ROLLBACK", NULL, NULL, NULL);
        return r;
    }
    return 0;
}
