/* findings.c - the seed's findings checked from a results database.
 *
 * Each finding names the experiment whose runs it reads and states its
 * rule in its own output, so a reader can redo it with sqlite3. A finding
 * whose runs are missing says no-data; it never guesses. The rules are
 * in findings_rules.c; here they are evaluated, on the runs of their
 * experiments' sweeps and over the estimates' ranges. */
#include "findings_internal.h"

#include <assert.h>
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <string.h>

const char *const finding_verdicts[4] = {"holds", "fails", "no-data", NULL};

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
    return fq_q(db, "SELECT count(*) FROM main.sqlite_master WHERE type = 'table' AND name = %Q",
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
                             ? fq_q(db, "SELECT count(*) FROM main.plans WHERE experiment = %Q", e)
                             : 0;
        int k;
        if (!(planned > 0)) {
            k = snprintf(out + len, n - len, "; %s: no sweep of it recorded (rcsim sweep "
                                             "configs/experiments/%s.ini)", e, e);
        } else {
            double absent = fq_q(db, "SELECT count(*) FROM main.plans p WHERE experiment = %Q AND "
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
    int count = N_FINDINGS;
    if (restrict_to_plans(db))
        return -1;
    for (int i = 0; i < count; i++) {
        numbers n;
        memset(&n, 0, sizeof n);
        int v = findings_all[i].eval(db, &n);
        /* without its runs a finding has no numbers to show (only NaN),
         * so it says what it lacks instead */
        char lacks[1024];
        if (v == FINDING_NO_DATA)
            say_missing_runs(db, findings_all[i].exps, lacks, sizeof lacks);
        if (v == FINDING_NO_DATA)
            fprintf(out, "finding: %s %s  %s  (%s%s)\n", findings_all[i].id, finding_verdicts[v],
                    findings_all[i].rule, n.why, lacks);
        else
            fprintf(out, "finding: %s %s  %s  %s\n", findings_all[i].id, finding_verdicts[v], findings_all[i].rule,
                    n.text);
    }
    unrestrict(db);
    return count;
}


static int evaluate_all(sqlite3 *db, const char *which, int *verdicts)
{
    if (restrict_to(db, which))
        return -1;
    for (size_t i = 0; i < N_FINDINGS; i++) {
        numbers n;
        memset(&n, 0, sizeof n);
        verdicts[i] = findings_all[i].eval(db, &n);
    }
    return 0;
}

int findings_count(void) { return (int)N_FINDINGS; }

const char *findings_id(int i)
{
    assert(i >= 0 && i < (int)N_FINDINGS);
    return findings_all[i].id;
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
                    findings_all[i].id);
        else if (!nturns[i])
            fprintf(out, "finding: %s over the ranges: %s at the base and over every range (%d "
                         "estimates with runs)\n",
                    findings_all[i].id, finding_verdicts[base[i]], ranges[i]);
        else
            fprintf(out, "finding: %s over the ranges: %s at the base; %s\n", findings_all[i].id,
                    finding_verdicts[base[i]], said[i]);
    }
    return (int)N_FINDINGS;
}
