/* counts.c - the model's misses beside Valgrind's (see counts.h). */
/* nftw */
#define _XOPEN_SOURCE 700
#include "counts.h"

#include <assert.h>
#include <errno.h>
#include <ftw.h>
#include <fcntl.h>
#include <math.h>
#include <limits.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#include "calibrate.h"
#include "grow.h"
#include "machine.h"
#include "readfile.h"
#include "results_db.h"
#include "sensitivity.h"
#include "sweep.h"

/* ---- callgrind's output format (Valgrind's manual, "Callgrind Format
 * Specification") ---- */

/* The component a function name is, or -1: "rc_clear_tile",
 * "rc_add_points.constprop.0" (a clone keeps its name before the dot). */
static int component_of_function(const char *name, size_t len)
{
    if (len < 3 || strncmp(name, "rc_", 3) != 0)
        return -1;
    const char *dot = memchr(name, '.', len);
    size_t n = (dot ? (size_t)(dot - name) : len) - 3;
    for (int c = 0; c < C_COUNT; c++)
        if (strlen(component_names[c]) == n && strncmp(name + 3, component_names[c], n) == 0)
            return c;
    return -1;
}

/* Names are compressed: "(id) name" the first time, "(id)" after. */
typedef struct {
    int *component; /* by id; -1: not a component */
    size_t cap;
} fn_names;

static int fn_component(fn_names *f, const char *spec)
{
    const char *name = spec;
    long id = -1;
    if (*spec == '(') {
        char *end;
        id = strtol(spec + 1, &end, 10);
        if (*end != ')' || id < 0 || id > INT_MAX / 2)
            return -1;
        name = end + 1;
        while (*name == ' ')
            name++;
    }
    size_t len = strcspn(name, "\n");
    int c = len ? component_of_function(name, len) : -1;
    if (id < 0)
        return c;
    size_t old = f->cap;
    int *grown = rc_grow(f->component, sizeof *grown, (size_t)id + 1, &f->cap, 1024);
    if (!grown)
        abort();
    f->component = grown;
    for (size_t k = old; k < f->cap; k++)
        f->component[k] = -1;
    if (len)
        f->component[id] = c;
    return f->component[id];
}

enum { EV_D1MR, EV_D1MW, EV_DLMR, EV_DLMW, EV_WANTED };

int counts_read_callgrind(FILE *in, const char *name, counts_misses *out, rc_err *err)
{
    static const char *const wanted[EV_WANTED] = {"D1mr", "D1mw", "DLmr", "DLmw"};
    memset(out, 0, sizeof *out);
    int column[EV_WANTED] = {-1, -1, -1, -1}, positions = 1, fn = -1, callee = -1, call = 0;
    fn_names names = {NULL, 0};
    char *line = NULL;
    size_t cap = 0;
    long lineno = 0;
    int status = 0, seen_events = 0;
    while (!status && getline(&line, &cap, in) >= 0) {
        lineno++;
        if (lineno == 1 && strncmp(line, "# callgrind format", 18) != 0) {
            status = rc_fail(err, "%s: not a callgrind output file", name);
        } else if (strncmp(line, "positions:", 10) == 0) {
            positions = strstr(line, "instr") && strstr(line, "line") ? 2 : 1;
        } else if (strncmp(line, "events:", 7) == 0) {
            seen_events = 1;
            int k = 0;
            for (char *tok = strtok(line + 7, " \n"); tok; tok = strtok(NULL, " \n"), k++)
                for (int w = 0; w < EV_WANTED; w++)
                    if (strcmp(tok, wanted[w]) == 0)
                        column[w] = k;
            for (int w = 0; w < EV_WANTED && !status; w++)
                if (column[w] < 0)
                    status = rc_fail(err, "%s:%ld: no %s events: run callgrind with "
                                     "--cache-sim=yes", name, lineno, wanted[w]);
        } else if (strncmp(line, "fn=", 3) == 0) {
            fn = fn_component(&names, line + 3);
        } else if (strncmp(line, "cfn=", 4) == 0) {
            callee = fn_component(&names, line + 4);
        } else if (strncmp(line, "calls=", 6) == 0) {
            call = 1;
        } else if (call) {
            /* the call's inclusive cost: positions, then the events */
            call = 0;
            if (callee < 0 || callee == fn)
                continue;
            uint64_t v[EV_WANTED] = {0};
            char *p = line;
            for (int k = 0; k < positions; k++) /* "0x1f", "+3", "*": skipped */
                p += strspn(p, " "), p += strcspn(p, " \n");
            for (int k = 0;; k++) {
                char *end;
                unsigned long long x = strtoull(p, &end, 10);
                if (end == p)
                    break; /* the line's end: the events left out are 0 */
                for (int w = 0; w < EV_WANTED; w++)
                    if (k == column[w])
                        v[w] = x;
                p = end;
            }
            out->l1[callee] += v[EV_D1MR] + v[EV_D1MW];
            out->l2[callee] += v[EV_DLMR] + v[EV_DLMW];
        }
    }
    free(line);
    free(names.component);
    if (!status && !seen_events)
        status = rc_fail(err, "%s: no events line: not a callgrind output file", name);
    return status ? -1 : 0;
}

/* ---- one case ---- */

typedef struct {
    int case_id;
    char scene[64], machine[64];
    const run_config *rc;
    double slowdown; /* the simulated clock was divided by it */
    uint64_t native_events[C_COUNT], model_events[C_COUNT];
    counts_misses valgrind, model;
} counts_case;

/* Runs argv (argv[0] found on PATH) with stdout and stderr to log; its
 * exit status (128 + the signal that killed it), 127 when argv[0] could
 * not be run, -1 when no process could be made. */
static int spawn(char *const argv[], const char *log)
{
    pid_t pid = fork();
    if (pid < 0)
        return -1;
    if (pid == 0) {
        int fd = open(log, O_WRONLY | O_CREAT | O_TRUNC, 0600);
        if (fd >= 0) {
            dup2(fd, 1);
            dup2(fd, 2);
            close(fd);
        }
        execvp(argv[0], argv);
        _exit(127);
    }
    int st;
    while (waitpid(pid, &st, 0) < 0)
        if (errno != EINTR)
            return -1;
    return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
}

/* The component events of the one run in a results database. */
static int native_events(const char *path, uint64_t events[C_COUNT], rc_err *err)
{
    sqlite3 *db = NULL;
    if (db_open_readonly(path, &db, err))
        return -1;
    sqlite3_stmt *st = NULL;
    int status = sqlite3_prepare_v2(db, "SELECT component, events FROM components", -1, &st,
                                    NULL) != SQLITE_OK;
    while (!status && sqlite3_step(st) == SQLITE_ROW) {
        const char *name = (const char *)sqlite3_column_text(st, 0);
        for (int c = 0; c < C_COUNT && name; c++)
            if (strcmp(name, component_names[c]) == 0)
                events[c] = (uint64_t)sqlite3_column_int64(st, 1);
    }
    sqlite3_finalize(st);
    db_close(db);
    return status ? rc_fail(err, "%s: no components table", path) : 0;
}

/* The case's own native run under callgrind, its caches as the machine's. */
static int run_under_callgrind(const char *config, const sweep_point *pt, const run_machine *m,
                               const char *dir, counts_case *cc, rc_err *err)
{
    char exe[PATH_MAX], d1[96], ll[96], cg[PATH_MAX + 64], out[PATH_MAX + 96], db[PATH_MAX + 64],
        log[PATH_MAX + 64];
    ssize_t len = readlink("/proc/self/exe", exe, sizeof exe - 1);
    if (len <= 0)
        return rc_fail(err, "cannot find rcsim's own binary: %s", strerror(errno));
    exe[len] = '\0';
    uint64_t bytes;
    uint32_t ways, line;
    machine_cache_geometry(m, 1, &bytes, &ways, &line);
    snprintf(d1, sizeof d1, "--D1=%llu,%u,%u", (unsigned long long)bytes, ways, line);
    machine_cache_geometry(m, 2, &bytes, &ways, &line);
    snprintf(ll, sizeof ll, "--LL=%llu,%u,%u", (unsigned long long)bytes, ways, line);
    snprintf(cg, sizeof cg, "%s/callgrind.out", dir);
    snprintf(out, sizeof out, "--callgrind-out-file=%s", cg);
    snprintf(db, sizeof db, "%s/native.db", dir);
    snprintf(log, sizeof log, "%s/run.log", dir);
    /* the file's paths are relative to it, a --set's to where rcsim runs */
    char scene_set[CFG_PATH_MAX + 16], machine_set[CFG_PATH_MAX + 16];
    snprintf(scene_set, sizeof scene_set, "scene=%s", cc->rc->scene_path);
    snprintf(machine_set, sizeof machine_set, "machine=%s", cc->rc->machine_path);
    int nargs = 17 + 2 * pt->nfile;
    char **argv = rc_or_abort(calloc((size_t)nargs + 1, sizeof *argv));
    int k = 0;
    argv[k++] = "valgrind";
    argv[k++] = "--tool=callgrind";
    argv[k++] = "--cache-sim=yes";
    argv[k++] = d1;
    argv[k++] = ll;
    argv[k++] = out;
    argv[k++] = exe;
    argv[k++] = "run";
    argv[k++] = (char *)config;
    argv[k++] = "--native";
    argv[k++] = "--db";
    argv[k++] = db;
    for (int i = 0; i < pt->nfile; i++) {
        argv[k++] = "--set";
        argv[k++] = pt->file_values[i];
    }
    argv[k++] = "--set";
    argv[k++] = scene_set;
    argv[k++] = "--set";
    argv[k++] = machine_set;
    argv[k] = NULL;
    unlink(db);
    int rc = spawn(argv, log);
    free(argv);
    if (rc == 127 || rc < 0)
        return rc_fail(err, "cannot run valgrind: %s (Debian's valgrind: make deps)",
                       rc < 0 ? strerror(errno) : "not found");
    if (rc != 0)
        return rc_fail(err, "case %d: the native run under callgrind failed (exit %d): see %s",
                       cc->case_id, rc, log);
    if (native_events(db, cc->native_events, err))
        return -1;
    FILE *f = fopen(cg, "r");
    if (!f)
        return rc_fail(err, "%s: %s", cg, strerror(errno));
    int st = counts_read_callgrind(f, cg, &cc->valgrind, err);
    fclose(f);
    return st;
}

/* The machine file with its clock divided by slowdown, at path. */
static int slowed_machine(const char *machine, double slowdown, const char *path, rc_err *err)
{
    sens_machine sm;
    if (sens_machine_read(machine, &sm, err))
        return -1;
    sens_param p = {"machine", "clock_mhz", 0, 0, 0, 0};
    const char *l = sm.text;
    for (int line = 1; l; line++) {
        const char *key = l + strspn(l, " \t");
        if (strncmp(key, "clock_mhz", 9) == 0 && strchr(" \t=", key[9])) {
            p.line = line;
            break;
        }
        l = strchr(l, '\n');
        l = l ? l + 1 : NULL;
    }
    int status = -1;
    if (!p.line)
        rc_fail(err, "%s: no clock_mhz", machine);
    else {
        double mhz = strtod(strchr(l, '=') + 1, NULL);
        char *text = sens_variant_text(&sm, &p, fmax(1, floor(mhz / slowdown)));
        status = sens_write_file(path, text, err);
        free(text);
    }
    sens_machine_free(&sm);
    return status;
}

/* The case simulated on its machine with the clock slowed by the ratio of
 * its tile visits (cleared pixels) simulated at full speed to Valgrind's. */
static int run_slowed(const run_config *rc, scene *s, const char *dir, counts_case *cc,
                      rc_err *err)
{
    run_result full;
    if (run_execute(rc, s, 0, NULL, &full, err))
        return -1;
    uint64_t native = cc->native_events[C_CLEAR_TILE];
    cc->slowdown = native ? fmax(1, (double)full.events[C_CLEAR_TILE] / (double)native) : 1;
    run_result_free(&full);
    run_config slow = *rc;
    if (snprintf(slow.machine_path, sizeof slow.machine_path, "%s/machine.ini", dir) >=
        (int)sizeof slow.machine_path)
        return rc_fail(err, "%s: path too long", dir);
    run_result r;
    if (slowed_machine(rc->machine_path, cc->slowdown, slow.machine_path, err) ||
        run_execute(&slow, s, 0, NULL, &r, err))
        return -1;
    memcpy(cc->model_events, r.events, sizeof cc->model_events);
    memcpy(cc->model.l1, r.l1_misses, sizeof cc->model.l1);
    memcpy(cc->model.l2, r.l2_misses, sizeof cc->model.l2);
    run_result_free(&r);
    unlink(slow.machine_path);
    return 0;
}

/* ---- the table ---- */

static const char *counts_schema =
    "DROP TABLE IF EXISTS validation_counts;"
    "CREATE TABLE validation_counts (case_id INTEGER NOT NULL, scene TEXT, machine TEXT,"
    " width INTEGER, height INTEGER, tile_size INTEGER, path_start REAL, trace_fraction REAL,"
    " component TEXT NOT NULL, level TEXT NOT NULL, slowdown REAL, native_events INTEGER,"
    " model_events INTEGER, valgrind_misses INTEGER, model_misses INTEGER,"
    " valgrind_per_event REAL, model_per_event REAL, rel_error REAL, rcsim_version TEXT,"
    " host TEXT, PRIMARY KEY (case_id, component, level));";

static uint64_t level_misses(const counts_misses *m, int c, int level)
{
    return level == 1 ? m->l1[c] : m->l2[c];
}

static double per_event(uint64_t misses, uint64_t events)
{
    return events ? (double)misses / (double)events : NAN;
}

/* The model's misses per event against Valgrind's, or NaN when Valgrind
 * counted too few to tell a rate, the component never ran, or the two
 * runs made events too far apart (counts.h). */
static double counts_error(const counts_case *cc, int c, int level)
{
    uint64_t vg = level_misses(&cc->valgrind, c, level), mo = level_misses(&cc->model, c, level);
    double native = (double)cc->native_events[c], model = (double)cc->model_events[c];
    double want = per_event(vg, cc->native_events[c]), got = per_event(mo, cc->model_events[c]);
    if (vg < COUNTS_MIN_MISSES || !isfinite(want) || !isfinite(got) || want <= 0 ||
        native > COUNTS_MAX_EVENT_RATIO * model || model > COUNTS_MAX_EVENT_RATIO * native)
        return NAN;
    return got / want - 1;
}

static int insert_case(sqlite3_stmt *st, const counts_case *cc, const char *host)
{
    for (int c = 0; c < C_COUNT; c++)
        for (int level = 1; level <= 2; level++) {
            uint64_t vg = level_misses(&cc->valgrind, c, level);
            uint64_t mo = level_misses(&cc->model, c, level);
            double e = counts_error(cc, c, level);
            double vpe = per_event(vg, cc->native_events[c]);
            double mpe = per_event(mo, cc->model_events[c]);
            int k = 1;
            sqlite3_reset(st);
            sqlite3_bind_int(st, k++, cc->case_id);
            sqlite3_bind_text(st, k++, cc->scene, -1, SQLITE_STATIC);
            sqlite3_bind_text(st, k++, cc->machine, -1, SQLITE_STATIC);
            sqlite3_bind_int(st, k++, cc->rc->width);
            sqlite3_bind_int(st, k++, cc->rc->height);
            sqlite3_bind_int(st, k++, cc->rc->tile_size);
            sqlite3_bind_double(st, k++, cc->rc->path_start);
            sqlite3_bind_double(st, k++, cc->rc->rc.trace_fraction);
            sqlite3_bind_text(st, k++, component_names[c], -1, SQLITE_STATIC);
            sqlite3_bind_text(st, k++, level == 1 ? "l1" : "l2", -1, SQLITE_STATIC);
            sqlite3_bind_double(st, k++, cc->slowdown);
            sqlite3_bind_int64(st, k++, (sqlite3_int64)cc->native_events[c]);
            sqlite3_bind_int64(st, k++, (sqlite3_int64)cc->model_events[c]);
            sqlite3_bind_int64(st, k++, (sqlite3_int64)vg);
            sqlite3_bind_int64(st, k++, (sqlite3_int64)mo);
            if (isfinite(vpe))
                sqlite3_bind_double(st, k++, vpe);
            else
                sqlite3_bind_null(st, k++);
            if (isfinite(mpe))
                sqlite3_bind_double(st, k++, mpe);
            else
                sqlite3_bind_null(st, k++);
            if (isfinite(e))
                sqlite3_bind_double(st, k++, e);
            else
                sqlite3_bind_null(st, k++);
            sqlite3_bind_text(st, k++, db_rcsim_version(), -1, SQLITE_STATIC);
            sqlite3_bind_text(st, k++, host, -1, SQLITE_STATIC);
            if (sqlite3_step(st) != SQLITE_DONE)
                return -1;
        }
    return 0;
}

/* The whole table in one transaction: a run cut short leaves the old one. */
static int write_table(const char *db_path, const counts_case *cases, int n, rc_err *err)
{
    char host[256];
    calibrate_host_description(host, sizeof host);
    sqlite3 *db = NULL;
    if (db_open(db_path, &db, err))
        return -1;
    sqlite3_stmt *st = NULL;
    int bad = sqlite3_exec(db, "BEGIN IMMEDIATE", NULL, NULL, NULL) != SQLITE_OK ||
              sqlite3_exec(db, counts_schema, NULL, NULL, NULL) != SQLITE_OK ||
              sqlite3_prepare_v2(db,
                                 "INSERT INTO validation_counts VALUES "
                                 "(?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?)",
                                 -1, &st, NULL) != SQLITE_OK;
    for (int i = 0; i < n && !bad; i++)
        bad = insert_case(st, &cases[i], host);
    sqlite3_finalize(st);
    if (bad || sqlite3_exec(db, "COMMIT", NULL, NULL, NULL) != SQLITE_OK) {
        rc_fail(err, "%s: validation_counts: %s", db_path, sqlite3_errmsg(db));
        sqlite3_exec(db, "ROLLBACK", NULL, NULL, NULL);
        bad = 1;
    }
    db_close(db);
    return bad ? -1 : 0;
}

static void print_case(FILE *out, const counts_case *cc)
{
    fprintf(out, "counts: case %d, %s on %s, %dx%d, %dx%d tiles, from %gs, clock / %.1f\n",
            cc->case_id, cc->scene, cc->machine, cc->rc->width, cc->rc->height,
            cc->rc->tile_size, cc->rc->tile_size, cc->rc->path_start, cc->slowdown);
    for (int c = 0; c < C_COUNT; c++) {
        fprintf(out, "  %-15s", component_names[c]);
        for (int level = 1; level <= 2; level++) {
            uint64_t vg = level_misses(&cc->valgrind, c, level);
            uint64_t mo = level_misses(&cc->model, c, level);
            double e = counts_error(cc, c, level);
            fprintf(out, "  L%d %8.4f valgrind %8.4f model a event", level,
                    per_event(vg, cc->native_events[c]), per_event(mo, cc->model_events[c]));
            if (isfinite(e))
                fprintf(out, " (%+6.1f%%)", 100 * e);
            else
                fprintf(out, " (   n/a )");
        }
        fputc('\n', out);
    }
}

/* Mean and worst |error| per machine, level and component. */
static void print_summary(FILE *out, const counts_case *cases, int n)
{
    fprintf(out, "counts: model against valgrind, misses per event, mean / worst |error| over "
                 "the cases with at least %d valgrind misses and events within %dx (target: "
                 "10%% on every case)\n",
            COUNTS_MIN_MISSES, COUNTS_MAX_EVENT_RATIO);
    for (int i = 0; i < n; i++) {
        int first = 1;
        for (int j = 0; j < i; j++)
            first &= strcmp(cases[j].machine, cases[i].machine) != 0;
        if (!first)
            continue;
        for (int level = 1; level <= 2; level++)
            for (int c = 0; c < C_COUNT; c++) {
                double sum = 0, worst = 0;
                int k = 0;
                for (int j = i; j < n; j++) {
                    double e = strcmp(cases[j].machine, cases[i].machine) == 0
                                   ? counts_error(&cases[j], c, level)
                                   : NAN;
                    if (isfinite(e)) {
                        sum += fabs(e);
                        worst = fmax(worst, fabs(e));
                        k++;
                    }
                }
                if (k)
                    fprintf(out, "  %-14s L%d %-15s %6.1f%% / %6.1f%% (%d cases)\n",
                            cases[i].machine, level, component_names[c], 100 * sum / k,
                            100 * worst, k);
            }
    }
}

static int remove_one(const char *path, const struct stat *st, int flag, struct FTW *ftw)
{
    (void)st, (void)flag, (void)ftw;
    remove(path);
    return 0;
}

int counts_validate(const char *config, const char *db_path, FILE *out, rc_err *err)
{
    sweep_plan plan = {NULL, 0};
    run_config *rcs = NULL;
    int n = 0;
    if (db_check_target(db_path, err) || sweep_expand(config, NULL, 0, &plan, err) ||
        sweep_load_runs(config, NULL, 0, &rcs, &n, err)) {
        sweep_plan_free(&plan);
        return 2;
    }
    assert(plan.npoints == n);
    counts_case *cases = rc_or_abort(calloc((size_t)n, sizeof *cases));
    char dir[4096];
    int status = scratch_dir(dir, sizeof dir, "counts", err) ? 1 : 0;
    for (int i = 0; i < n && !status; i++) {
        counts_case *cc = &cases[i];
        cc->case_id = i + 1;
        cc->rc = &rcs[i];
        scene s;
        run_machine *m = machine_load(rcs[i].machine_path, err);
        if (!m || scene_load(rcs[i].scene_path, &s, err)) {
            machine_free(m);
            status = 2;
            break;
        }
        snprintf(cc->scene, sizeof cc->scene, "%s", s.name);
        snprintf(cc->machine, sizeof cc->machine, "%s", machine_name(m));
        fprintf(out, "counts: case %d of %d: under callgrind...\n", i + 1, n);
        fflush(out);
        status = run_under_callgrind(config, &plan.points[i], m, dir, cc, err) ||
                         run_slowed(&rcs[i], &s, dir, cc, err)
                     ? 1
                     : 0;
        machine_free(m);
        scene_free(&s);
        if (!status)
            print_case(out, cc);
    }
    if (!status) {
        print_summary(out, cases, n);
        status = write_table(db_path, cases, n, err) ? 1 : 0;
    }
    /* kept after a failure: the message names its run.log */
    if (dir[0] && status != 1)
        nftw(dir, remove_one, 8, FTW_DEPTH | FTW_PHYS);
    free(cases);
    free(rcs);
    sweep_plan_free(&plan);
    return status;
}
