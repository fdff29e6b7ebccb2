/* cmd_sweep.c - `rcsim sweep CONFIG [--set KEY=VALUE]... [--db FILE]
 * [--jobs N] [--native]`: every run the config lists, skipping those
 * already done, with progress on stderr when it is a terminal. */
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "cli.h"
#include "sweep.h"

static const char *usage =
    "usage: rcsim sweep CONFIG [--set KEY=VALUE]... [--db FILE] [--jobs N] [--native]\n";

/* SIGINT: the run under way finishes (its transaction commits, or a kill
 * rolls it back), then the sweep stops and says how far it got. */
static volatile sig_atomic_t interrupted;

static void on_sigint(int sig)
{
    (void)sig;
    interrupted = 1;
}

static double now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

/* Runs the points k, k+jobs, ... of the plan; returns the failures. */
static int worker(const char *config, const sweep_plan *plan, const run_config *rcs, int k,
                  int jobs, int native, const char *db_path, int *ran, int *skipped_n)
{
    rc_err err = {""};
    sqlite3 *db;
    if (db_open(db_path, &db, &err)) {
        fprintf(stderr, "rcsim sweep: %s\n", err.msg);
        return 1;
    }
    int failures = 0, tty = isatty(2);
    double t0 = now();
    int mine = 0, done = 0;
    for (int p = k; p < plan->npoints; p += jobs)
        mine++;
    for (int p = k; p < plan->npoints && !interrupted; p += jobs) {
        int skipped;
        if (sweep_run_one(&rcs[p], NULL, native, db, NULL, NULL, &skipped, &err)) {
            fprintf(stderr, "rcsim sweep: %s: run %d: %s\n", config, p + 1, err.msg);
            failures++;
        } else if (skipped) {
            (*skipped_n)++;
        } else {
            (*ran)++;
        }
        done++;
        if (tty) {
            double el = now() - t0, left = (*ran ? el / *ran : 0) * (mine - done);
            fprintf(stderr, "\rsweep%s: %d/%d runs (%d skipped), about %.0f s left   ",
                    jobs > 1 ? " worker" : "", done, mine, *skipped_n, left);
        }
    }
    if (tty)
        fprintf(stderr, "\n");
    db_close(db);
    return failures;
}

int cmd_sweep(int argc, char **argv)
{
    const char *config = NULL, *db_path = DB_DEFAULT_PATH;
    int native = 0, nsets = 0;
    long jobs = 1;
    char **sets = calloc((size_t)argc + 1, sizeof *sets);
    rc_err err = {""};
    int status = 2;
    sweep_plan plan = {0};
    run_config *rcs = NULL;
    if (!sets)
        return 1;
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_sigint;
    sigaction(SIGINT, &sa, NULL);
    for (int i = 0; i < argc; i++) {
        const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
        if (strcmp(a, "--set") == 0 && v)
            sets[nsets++] = argv[++i];
        else if (strcmp(a, "--native") == 0)
            native = 1;
        else if (strcmp(a, "--db") == 0 && v)
            db_path = argv[++i];
        else if (strcmp(a, "--jobs") == 0) {
            if (cli_long(a, v, 1, 64, &jobs, &err)) {
                fprintf(stderr, "rcsim sweep: %s\n", err.msg);
                goto out;
            }
            i++;
        } else if (a[0] != '-' && !config)
            config = a;
        else {
            fprintf(stderr, "rcsim sweep: unknown or incomplete option '%s'\n%s", a, usage);
            goto out;
        }
    }
    if (!config) {
        fprintf(stderr, "rcsim sweep: CONFIG is required\n%s", usage);
        goto out;
    }
    if (sweep_expand(config, sets, nsets, &plan, &err)) {
        fprintf(stderr, "rcsim sweep: %s\n", err.msg);
        goto out;
    }
    /* Every run is checked before the first one starts: a bad value
     * anywhere writes nothing. */
    rcs = calloc((size_t)plan.npoints, sizeof *rcs);
    if (!rcs)
        goto out;
    for (int p = 0; p < plan.npoints; p++)
        if (run_config_load_sweep(config, plan.points[p].file_values, plan.points[p].nfile,
                                  plan.points[p].sets, plan.points[p].nsets, &rcs[p], &err)) {
            fprintf(stderr, "rcsim sweep: run %d of %d: %s\n", p + 1, plan.npoints, err.msg);
            goto out;
        }
    int ran = 0, skipped = 0, failures = 0;
    if (jobs == 1) {
        failures = worker(config, &plan, rcs, 0, 1, native, db_path, &ran, &skipped);
    } else {
        pid_t pids[64];
        int started = 0;
        for (int k = 0; k < jobs; k++) {
            pid_t pid = fork();
            if (pid == 0) {
                int r = 0, s = 0;
                _exit(worker(config, &plan, rcs, k, (int)jobs, native, db_path, &r, &s) ? 1 : 0);
            }
            if (pid > 0)
                pids[started++] = pid;
        }
        for (int k = 0; k < started; k++) {
            int st;
            waitpid(pids[k], &st, 0);
            failures += !(WIFEXITED(st) && WEXITSTATUS(st) == 0);
        }
        ran = -1;
    }
    if (interrupted) {
        if (ran >= 0)
            fprintf(stderr, "rcsim sweep: interrupted: %d of %d runs done (%d now, %d before); "
                            "run the same sweep again to finish it\n",
                    ran + skipped, plan.npoints, ran, skipped);
        else
            fprintf(stderr, "rcsim sweep: interrupted: each of the %ld jobs finished its run "
                            "under way; run the same sweep again to finish it\n",
                    jobs);
        status = 130;
        goto out;
    }
    if (ran >= 0)
        printf("sweep: %s: %d runs, %d run now, %d already done, %d failed\n", config,
               plan.npoints, ran, skipped, failures);
    else
        printf("sweep: %s: %d runs over %ld jobs, %d jobs failed\n", config, plan.npoints, jobs,
               failures);
    status = failures ? 1 : 0;
out:
    sweep_plan_free(&plan);
    free(rcs);
    free(sets);
    return status;
}
