/* validation.c - the validation table (see validation.h). */
#include "validation.h"

#include <assert.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "calibrate.h"
#include "machine.h"
#include "methods.h"
#include "rcache.h"
#include "record.h"
#include "results_db.h"
#include "readfile.h"
#include "sensitivity.h"

static const char *val_schema =
    "DROP TABLE IF EXISTS validation;"
    "CREATE TABLE validation (case_id INTEGER NOT NULL, kind TEXT NOT NULL, scene TEXT,"
    " width INTEGER, height INTEGER, renderers INTEGER, tile_size INTEGER, scheduling TEXT,"
    " path_start REAL, component TEXT NOT NULL, measured REAL, measured_spread REAL,"
    " predicted REAL, rel_error REAL, repeats INTEGER, involuntary_switches REAL, cpu_share REAL,"
    " display_shares_core INTEGER, sim_host_seconds REAL, native_host_seconds REAL,"
    " rcsim_version TEXT, host TEXT, PRIMARY KEY (case_id, component));";

/* One run as the table needs it. */
typedef struct {
    int found;
    double host_seconds, switches, cpu_share;
    double rate[C_COUNT]; /* events per second per processor; 0: no events */
    char scene[64];
} val_run;

static int step_one(sqlite3 *db, const char *sql, const char *hash, long id,
                    int (*take)(sqlite3_stmt *, void *), void *arg, rc_err *err)
{
    sqlite3_stmt *st = NULL;
    if (sqlite3_prepare_v2(db, sql, -1, &st, NULL) != SQLITE_OK)
        return rc_fail(err, "validation: %s", sqlite3_errmsg(db));
    if (hash)
        sqlite3_bind_text(st, 1, hash, -1, SQLITE_STATIC);
    else
        sqlite3_bind_int64(st, 1, id);
    int rc, status = 0;
    while ((rc = sqlite3_step(st)) == SQLITE_ROW)
        status |= take(st, arg);
    if (rc != SQLITE_DONE)
        status = rc_fail(err, "validation: %s", sqlite3_errmsg(db));
    sqlite3_finalize(st);
    return status;
}

static int take_run(sqlite3_stmt *st, void *arg)
{
    val_run *r = arg;
    r->found = (int)sqlite3_column_int64(st, 0);
    r->host_seconds = sqlite3_column_double(st, 1);
    const unsigned char *name = sqlite3_column_text(st, 2);
    snprintf(r->scene, sizeof r->scene, "%s", name ? (const char *)name : "");
    return 0;
}

static int take_component(sqlite3_stmt *st, void *arg)
{
    val_run *r = arg;
    const unsigned char *name = sqlite3_column_text(st, 0);
    for (int c = 0; c < C_COUNT && name; c++)
        if (strcmp((const char *)name, component_names[c]) == 0 && sqlite3_column_int64(st, 1) > 0)
            r->rate[c] = sqlite3_column_double(st, 2);
    return 0;
}

static int take_switches(sqlite3_stmt *st, void *arg)
{
    ((val_run *)arg)->switches = sqlite3_column_double(st, 0);
    ((val_run *)arg)->cpu_share = sqlite3_column_double(st, 1);
    return 0;
}

/* The run with rc's identity (native or not), if the database has it. */
static int load_run(sqlite3 *db, const run_config *rc, int native, val_run *r, rc_err *err)
{
    memset(r, 0, sizeof *r);
    char hash[20];
    record_run_hash(rc, native, hash);
    if (step_one(db, "SELECT id, host_seconds, scene FROM runs WHERE config_hash = ? AND status = 'done'",
                 hash, 0, take_run, r, err))
        return -1;
    if (!r->found)
        return 0;
    long id = r->found;
    return step_one(db, "SELECT component, events, events_per_s_per_proc FROM components WHERE run_id = ?",
                    NULL, id, take_component, r, err) ||
                   step_one(db, "SELECT coalesce(sum(involuntary_switches), 0), coalesce(min(cpu_share), 1) "
                            "FROM vcpus WHERE run_id = ?",
                            NULL, id, take_switches, r, err)
               ? -1
               : 0;
}

/* A case: its simulated run and its native repetitions, summarised. */
typedef struct {
    val_run sim;
    int reps;                       /* native repetitions found */
    /* the median over the repetitions (one slow spell of the host moves
     * it less than a mean), the least and the most */
    double median[C_COUNT], lo[C_COUNT], hi[C_COUNT];
    int nrate[C_COUNT];             /* repetitions with events */
    double native_host, switches;   /* means over the repetitions */
    double cpu_share;               /* the least a vCPU ran of its busy time, mean */
} val_case;

static int by_value(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* The median of v[0..n), n > 0 (v is sorted in place). */
static double val_median(double *v, int n)
{
    qsort(v, (size_t)n, sizeof *v, by_value);
    return n % 2 ? v[n / 2] : (v[n / 2 - 1] + v[n / 2]) / 2;
}

static int load_case(sqlite3 *db, const run_config *rc, int repeats, val_case *vc, rc_err *err)
{
    memset(vc, 0, sizeof *vc);
    if (load_run(db, rc, 0, &vc->sim, err))
        return -1;
    double *rates = calloc((size_t)repeats * C_COUNT, sizeof *rates);
    if (!rates)
        return rc_fail(err, "validation: out of memory");
    run_config rep = *rc;
    for (int k = 1; k <= repeats; k++) {
        rep.repetition = k;
        val_run n;
        if (load_run(db, &rep, 1, &n, err)) {
            free(rates);
            return -1;
        }
        if (!n.found)
            continue;
        vc->reps++;
        vc->native_host += n.host_seconds;
        vc->switches += n.switches;
        vc->cpu_share += n.cpu_share;
        for (int c = 0; c < C_COUNT; c++) {
            if (!(n.rate[c] > 0))
                continue;
            if (!vc->nrate[c] || n.rate[c] < vc->lo[c])
                vc->lo[c] = n.rate[c];
            if (!vc->nrate[c] || n.rate[c] > vc->hi[c])
                vc->hi[c] = n.rate[c];
            rates[c * repeats + vc->nrate[c]++] = n.rate[c];
        }
    }
    if (vc->reps) {
        vc->native_host /= vc->reps;
        vc->switches /= vc->reps;
        vc->cpu_share /= vc->reps;
    }
    for (int c = 0; c < C_COUNT; c++)
        if (vc->nrate[c])
            vc->median[c] = val_median(&rates[c * repeats], vc->nrate[c]);
    free(rates);
    return 0;
}

/* The per-component error of a case, or NAN where either side had no
 * events (nothing is traced while the camera moves). */
static double case_error(const val_case *vc, int c)
{
    if (!vc->sim.found || !vc->nrate[c] || !(vc->sim.rate[c] > 0))
        return NAN;
    return vc->sim.rate[c] / vc->median[c] - 1;
}

static int insert_rows(sqlite3 *db, int id, const char *kind, const run_config *rc,
                       const val_case *vc, int host_cores, const char *host, rc_err *err)
{
    sqlite3_stmt *st = NULL;
    if (sqlite3_prepare_v2(db,
                           "INSERT INTO validation VALUES "
                           "(?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?)",
                           -1, &st, NULL) != SQLITE_OK)
        return rc_fail(err, "validation: %s", sqlite3_errmsg(db));
    int status = 0;
    for (int c = 0; c < C_COUNT && !status; c++) {
        double e = case_error(vc, c);
        if (isnan(e))
            continue;
        int k = 1;
        sqlite3_reset(st);
        sqlite3_bind_int(st, k++, id);
        sqlite3_bind_text(st, k++, kind, -1, SQLITE_STATIC);
        sqlite3_bind_text(st, k++, vc->sim.scene, -1, SQLITE_STATIC);
        sqlite3_bind_int(st, k++, rc->width);
        sqlite3_bind_int(st, k++, rc->height);
        sqlite3_bind_int(st, k++, rc->vcpus);
        sqlite3_bind_int(st, k++, rc->tile_size);
        sqlite3_bind_text(st, k++, scheduling_names[rc->scheduling], -1, SQLITE_STATIC);
        sqlite3_bind_double(st, k++, rc->path_start);
        sqlite3_bind_text(st, k++, component_names[c], -1, SQLITE_STATIC);
        sqlite3_bind_double(st, k++, vc->median[c]);
        sqlite3_bind_double(st, k++, (vc->hi[c] - vc->lo[c]) / 2);
        sqlite3_bind_double(st, k++, vc->sim.rate[c]);
        sqlite3_bind_double(st, k++, e);
        sqlite3_bind_int(st, k++, vc->nrate[c]);
        sqlite3_bind_double(st, k++, vc->switches);
        sqlite3_bind_double(st, k++, vc->cpu_share);
        sqlite3_bind_int(st, k++, rc->vcpus + 1 > host_cores);
        sqlite3_bind_double(st, k++, vc->sim.host_seconds);
        sqlite3_bind_double(st, k++, vc->native_host);
        sqlite3_bind_text(st, k++, db_rcsim_version(), -1, SQLITE_STATIC);
        sqlite3_bind_text(st, k++, host, -1, SQLITE_STATIC);
        assert(k == 23);
        if (sqlite3_step(st) != SQLITE_DONE)
            status = rc_fail(err, "validation: %s", sqlite3_errmsg(db));
    }
    sqlite3_finalize(st);
    return status;
}

static void print_case(FILE *out, int id, const char *kind, const run_config *rc,
                       const val_case *vc, int host_cores)
{
    fprintf(out, "%4d %-11s %-7s %4d %4d %d %-7s %5.2g", id, kind, vc->sim.scene, rc->width,
            rc->tile_size, rc->vcpus, scheduling_names[rc->scheduling], rc->path_start);
    for (int c = 0; c < C_COUNT; c++) {
        double e = case_error(vc, c);
        if (isnan(e))
            fprintf(out, " %14s", "-");
        else
            fprintf(out, " %+8.0f%%(%2.0f)", 100 * e,
                    vc->median[c] > 0 ? 100 * (vc->hi[c] - vc->lo[c]) / 2 / vc->median[c] : 0);
    }
    fprintf(out, " %6.2f %6.2f %5.0f %4.2f%s\n", vc->sim.host_seconds, vc->native_host,
            vc->switches, vc->cpu_share, rc->vcpus + 1 > host_cores ? " shared" : "");
}

static void print_summary(FILE *out, const double *sum, const double *worst, const int *worst_case,
                          const int *count)
{
    fprintf(out, "\nover the prediction cases: mean |error|, worst |error| (case)\n");
    for (int c = 0; c < C_COUNT; c++)
        if (count[c])
            fprintf(out, "  %-15s %3d cases  mean %5.1f%%  worst %6.1f%% (case %d)\n",
                    component_names[c], count[c], 100 * sum[c] / count[c], 100 * worst[c],
                    worst_case[c]);
}

int val_is_calibration(const run_config *first, const run_config *rc)
{
    run_config same = *rc;
    memcpy(same.scene_path, first->scene_path, sizeof same.scene_path);
    memcpy(same.patch_path, first->patch_path, sizeof same.patch_path);
    same.tile_size = first->tile_size;
    same.path_start = first->path_start;
    char *a = run_config_text(first, 0), *b = run_config_text(&same, 0);
    int equal = strcmp(a, b) == 0;
    free(a);
    free(b);
    return equal;
}

int val_table_write(sqlite3 *db, const run_config *cases, int n, int repeats, int host_cores,
                    FILE *out, int *ncalibration, rc_err *err)
{
    *ncalibration = 0;
    if (sqlite3_exec(db, "BEGIN IMMEDIATE", NULL, NULL, NULL) != SQLITE_OK ||
        sqlite3_exec(db, val_schema, NULL, NULL, NULL) != SQLITE_OK) {
        rc_fail(err, "validation: %s", sqlite3_errmsg(db));
        sqlite3_exec(db, "ROLLBACK", NULL, NULL, NULL);
        return -1;
    }
    char host[512];
    calibrate_host_description(host, sizeof host);
    fprintf(out, "host: %s; rcsim %s\n", host, db_rcsim_version());
    fprintf(out, "case kind        scene   size tile r sched   start");
    for (int c = 0; c < C_COUNT; c++)
        fprintf(out, " %14.14s", component_names[c]);
    fprintf(out, "  sim_s native_s switches ran\n");
    double sum[C_COUNT] = {0}, worst[C_COUNT] = {0};
    int count[C_COUNT] = {0}, worst_case[C_COUNT] = {0}, missing = 0, status = 0;
    for (int i = 0; i < n && !status; i++) {
        val_case vc;
        int calibration = val_is_calibration(&cases[0], &cases[i]);
        *ncalibration += calibration;
        const char *kind = calibration ? "calibration" : "prediction";
        if (load_case(db, &cases[i], repeats, &vc, err))
            status = -1;
        else if (!vc.sim.found || vc.reps < repeats) {
            fprintf(out, "%4d missing: %s simulated run, %d of %d native repetitions\n", i + 1,
                    vc.sim.found ? "the" : "no", vc.reps, repeats);
            missing++;
        } else {
            print_case(out, i + 1, kind, &cases[i], &vc, host_cores);
            status = insert_rows(db, i + 1, kind, &cases[i], &vc, host_cores, host, err);
            for (int c = 0; c < C_COUNT && !calibration; c++) {
                double e = fabs(case_error(&vc, c));
                if (isnan(e))
                    continue;
                sum[c] += e;
                count[c]++;
                if (e > worst[c]) {
                    worst[c] = e;
                    worst_case[c] = i + 1;
                }
            }
        }
    }
    if (status || sqlite3_exec(db, "COMMIT", NULL, NULL, NULL) != SQLITE_OK) {
        if (!status)
            rc_fail(err, "validation: %s", sqlite3_errmsg(db));
        sqlite3_exec(db, "ROLLBACK", NULL, NULL, NULL);
        return -1;
    }
    fprintf(out, "(error: predicted / measured - 1, per component; in brackets the native "
                 "spread, half the range over the repetitions, in %%)\n");
    print_summary(out, sum, worst, worst_case, count);
    return missing ? 1 : 0;
}

/* A calibration case's native side for the fit: the median time per
 * event of each component over its repetitions (as events and seconds). */
static int native_medians(sqlite3 *db, const run_config *rc, int repeats, run_result *r,
                          rc_err *err)
{
    val_case vc;
    if (load_case(db, rc, repeats, &vc, err))
        return -1;
    if (vc.reps < repeats)
        return rc_fail(err, "validation: calibration case %s: %d of %d native repetitions in the "
                            "database",
                       vc.sim.scene[0] ? vc.sim.scene : rc->scene_path, vc.reps, repeats);
    memset(r, 0, sizeof *r);
    for (int c = 0; c < C_COUNT; c++)
        if (vc.nrate[c]) {
            r->events[c] = 1000000;
            r->seconds[c] = 1e6 / vc.median[c];
            r->rate[c] = vc.median[c];
        }
    return 0;
}

/* The hand-off between the cores of each round, measured just after the
 * round's native runs and kept, so that validate run again (every run
 * there) fits the same file and finds its simulated runs done. */
static const char *rounds_schema =
    "CREATE TABLE IF NOT EXISTS validation_rounds (repetition INTEGER PRIMARY KEY,"
    " line_ns REAL, bulk_line_ns REAL)";

int val_round_handoff(sqlite3 *db, int round, rc_err *err)
{
    if (sqlite3_exec(db, rounds_schema, NULL, NULL, NULL) != SQLITE_OK)
        return rc_fail(err, "validation: %s", sqlite3_errmsg(db));
    char *q = sqlite3_mprintf("SELECT count(*) FROM validation_rounds WHERE repetition = %d",
                              round);
    sqlite3_stmt *st = NULL;
    int have = q && sqlite3_prepare_v2(db, q, -1, &st, NULL) == SQLITE_OK &&
               sqlite3_step(st) == SQLITE_ROW && sqlite3_column_int(st, 0) > 0;
    sqlite3_finalize(st);
    sqlite3_free(q);
    double line, bulk;
    if (have || calibrate_handoff(&line, &bulk) != 0)
        return 0; /* kept, or one core */
    q = sqlite3_mprintf("INSERT INTO validation_rounds VALUES (%d, %.17g, %.17g)", round, line,
                        bulk);
    int rc = q ? sqlite3_exec(db, q, NULL, NULL, NULL) : SQLITE_NOMEM;
    sqlite3_free(q);
    return rc == SQLITE_OK ? 0 : rc_fail(err, "validation: %s", sqlite3_errmsg(db));
}

int val_handoff_medians(sqlite3 *db, int repeats, double *line_ns, double *bulk_line_ns)
{
    *line_ns = *bulk_line_ns = 0;
    double line[100], bulk[100];
    int n = 0;
    char *q = sqlite3_mprintf("SELECT line_ns, bulk_line_ns FROM validation_rounds WHERE "
                              "repetition BETWEEN 1 AND %d",
                              repeats);
    sqlite3_stmt *st = NULL;
    if (q && sqlite3_prepare_v2(db, q, -1, &st, NULL) == SQLITE_OK)
        while (n < 100 && sqlite3_step(st) == SQLITE_ROW) {
            line[n] = sqlite3_column_double(st, 0);
            bulk[n++] = sqlite3_column_double(st, 1);
        }
    sqlite3_finalize(st);
    sqlite3_free(q);
    if (n) {
        *line_ns = val_median(line, n);
        *bulk_line_ns = val_median(bulk, n);
    }
    return n;
}

/* text with its two hand-off figures set from the rounds' medians, the
 * stream's as a line's share times the misses the model overlaps; text
 * itself where it has none (one core) or nothing was measured. */
static char *with_handoff(char *text, double line_ns, double bulk_line_ns)
{
    cfg_file cf;
    rc_err err;
    if (!(line_ns > 0 && bulk_line_ns > 0) || cfg_load_text("machine", text, &cf, &err))
        return text;
    const cfg_entry *o = cfg_peek(&cf, "memory", "outstanding_misses");
    double outstanding = o ? atof(o->value) : 0;
    int has = cfg_peek(&cf, "memory", "intervention_ns") != NULL;
    cfg_free(&cf);
    if (!(outstanding >= 1) || !has)
        return text;
    char *a = calibrate_memory_text(
        text, "intervention_ns",
        machine_key_clamp("memory", "intervention_ns", bulk_line_ns * outstanding),
        "the median over validate's rounds of a line of 64 KB the other core wrote, x "
        "outstanding_misses");
    char *b = a ? calibrate_memory_text(
                      a, "intervention_line_ns",
                      machine_key_clamp("memory", "intervention_line_ns", line_ns),
                      "the median over validate's rounds of one line the other core wrote")
                : NULL;
    free(a);
    if (!b)
        return text;
    free(text);
    return b;
}

int val_fit_machine(sqlite3 *db, const run_config *cases, int n, int repeats, scene *scenes,
                    double line_ns, double bulk_line_ns, const char *out_path, FILE *out,
                    rc_err *err)
{
    run_config cal[CALIB_MAX_CASES];
    run_result native[CALIB_MAX_CASES];
    scene *cal_scene[CALIB_MAX_CASES];
    int ncal = 0;
    for (int i = 0; i < n && ncal < CALIB_MAX_CASES; i++)
        if (val_is_calibration(&cases[0], &cases[i])) {
            cal[ncal] = cases[i];
            cal_scene[ncal] = &scenes[i];
            if (native_medians(db, &cases[i], repeats, &native[ncal], err))
                return -1;
            if (snprintf(cal[ncal].machine_path, sizeof cal[ncal].machine_path, "%s", out_path) >=
                (int)sizeof cal[ncal].machine_path)
                return rc_fail(err, "%s: path too long", out_path);
            ncal++;
        }
    /* the costs to start from: the machine the cases name, as it is, copied
     * to out_path for the passes to rewrite */
    calib_costs cc;
    char *text;
    size_t len;
    if (calibrate_costs_of(cases[0].machine_path, &cc, NULL, err) ||
        read_file(cases[0].machine_path, CFG_MAX_BYTES, "machine file", &text, &len, err))
        return -1;
    text = with_handoff(text, line_ns, bulk_line_ns);
    char *start = calibrate_costs_text(text, &cc, op_names, OP_COUNT);
    free(text);
    int status = !start ? rc_fail(err, "%s: a cost of the table is not in its [costs]",
                                  cases[0].machine_path)
                        : sens_write_file(out_path, start, err);
    free(start);
    if (status)
        return -1;
    calibrate_print_header(out);
    for (int k = 0; k < ncal; k++) {
        char what[40];
        snprintf(what, sizeof what, "case %d median", k + 1);
        calibrate_print_rates(out, what, &native[k]);
    }
    return calibrate_passes(cal, cal_scene, native, ncal, out_path, &cc, out, err);
}
