/* cmd_sweep.c - `rcsim sweep CONFIG [--set KEY=VALUE]... [--db FILE]
 * [--jobs N] [--native]`: every run the config lists, skipping those
 * already done, with progress on stderr when it is a terminal.
 * `--emit-jobs` prints the pending runs as commands instead, and
 * `--only HASH` runs the one run with that config hash (what an emitted
 * command does). */
#include <errno.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "cli.h"
#include "scene.h"
#include "sweep.h"


/* SIGINT: the run under way finishes (its transaction commits, or a kill
 * rolls it back), then the sweep stops and says how far it got. */
static volatile sig_atomic_t interrupted;
/* The forked workers, to pass a SIGINT or SIGTERM on to (a SIGINT from a
 * terminal reaches them too; a SIGTERM sent to the sweep alone would not). */
static pid_t worker_pids[64];
static volatile sig_atomic_t nworkers;

static void on_signal(int sig)
{
    (void)sig;
    interrupted = 1;
    for (int k = 0; k < nworkers; k++)
        kill(worker_pids[k], SIGINT); /* async-signal-safe */
}

/* The scenes of a sweep, each loaded once: every run's scene is checked
 * before the first run starts, and a sequential sweep reuses them. */
typedef struct {
    const char *path;
    scene s;
} loaded_scene;

typedef struct {
    loaded_scene *at;
    int n;
} scene_set;

static void scenes_free(scene_set *ss)
{
    for (int i = 0; i < ss->n; i++)
        scene_free(&ss->at[i].s);
    free(ss->at);
    memset(ss, 0, sizeof *ss);
}

static scene *scene_of(scene_set *ss, const char *path)
{
    for (int i = 0; ss && i < ss->n; i++)
        if (strcmp(ss->at[i].path, path) == 0)
            return &ss->at[i].s;
    return NULL;
}

/* The scene at path, loaded now if it is not yet in ss (which has room
 * for every run's); NULL with err set if it does not load. */
static scene *scene_keep(scene_set *ss, const char *path, rc_err *err)
{
    scene *s = scene_of(ss, path);
    if (s)
        return s;
    loaded_scene *ls = &ss->at[ss->n];
    ls->path = path;
    if (scene_load(path, &ls->s, err))
        return NULL;
    ss->n++;
    return &ls->s;
}

/* Loads each distinct scene of runs first to end-1 (of n) into ss, which
 * has room for cap scenes (made on the first call), but those of runs
 * settled (if not NULL) says need none; on a bad one reports which run
 * names it and returns -1. */
static int scenes_load(scene_set *ss, const run_config *rcs, int first, int end, int n, int cap,
                       const char *settled, rc_err *err)
{
    if (!ss->at && !(ss->at = calloc((size_t)cap, sizeof *ss->at)))
        return rc_fail(err, "out of memory");
    for (int p = first; p < end; p++)
        if (!(settled && settled[p]) && !scene_keep(ss, rcs[p].scene_path, err)) {
            char why[sizeof err->msg];
            snprintf(why, sizeof why, "%s", err->msg);
            return rc_fail(err, "run %d of %d: %s", p + 1, n, why);
        }
    return 0;
}

static double now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

/* What a sweep has done so far, for its progress line and summary. */
typedef struct {
    int total, ran, skipped, copied, failed;
    double t0;
} tally;

static void count(tally *t, char outcome)
{
    if (outcome == 'r')
        t->ran++;
    else if (outcome == 's')
        t->skipped++;
    else if (outcome == 'c')
        t->copied++;
    else
        t->failed++;
    if (!isatty(2))
        return;
    int done = t->ran + t->skipped + t->copied + t->failed;
    double left = t->ran ? (now() - t->t0) / t->ran * (t->total - done) : 0;
    fprintf(stderr, "\rsweep: %d/%d runs (%d skipped, %d copied, %d failed), about %.0f s left   ",
            done, t->total, t->skipped, t->copied, t->failed, left);
    if (done == t->total)
        fprintf(stderr, "\n");
}

/* Runs the points k, k+step, ... below end. Each outcome ('r' ran, 's'
 * skipped, 'c' copied from a twin, 'f' failed) goes to the tally, or
 * down report_fd from a forked worker to the parent that keeps the
 * tally. A forked worker (scenes NULL) loads each scene the first time
 * one of its unsettled runs needs it and keeps it: the room's BVH takes
 * 1.5 s to build. */
static void worker(const char *config, int end, const run_config *rcs, const char *settled,
                   int k, int step, int native, const char *db_path, int report_fd,
                   scene_set *scenes, tally *t)
{
    rc_err err = {""};
    sqlite3 *db;
    if (db_open(db_path, &db, &err)) {
        fprintf(stderr, "rcsim sweep: %s\n", err.msg);
        db = NULL;
    }
    scene_set own = {NULL, 0};
    if (db && !scenes && !(own.at = calloc((size_t)end, sizeof *own.at))) {
        fprintf(stderr, "rcsim sweep: out of memory\n");
        db_close(db);
        db = NULL; /* every run fails, as without a database */
    }
    for (int p = k; p < end && !interrupted; p += step) {
        record_outcome how;
        char outcome = 'f';
        /* the preloaded scenes hold every unsettled run's; a settled run
         * needs none (record_run loads it if it has to run after all) */
        scene *s = !db || settled[p] ? NULL
                   : scenes          ? scene_of(scenes, rcs[p].scene_path)
                                     : scene_keep(&own, rcs[p].scene_path, &err);
        if (!db)
            ;
        else if ((!s && !settled[p]) || record_run(&rcs[p], s, native, db, NULL, NULL, &how, &err))
            fprintf(stderr, "\nrcsim sweep: %s: run %d: %s\n", config, p + 1, err.msg);
        else
            outcome = how == RECORD_SKIPPED ? 's' : how == RECORD_COPIED ? 'c' : 'r';
        if (report_fd >= 0) {
            if (write(report_fd, &outcome, 1) != 1)
                break;
        } else {
            count(t, outcome);
        }
    }
    scenes_free(&own);
    db_close(db);
}

/* jobs forked workers share the points round robin; the parent keeps the
 * tally from what they report through one pipe. */
static void fork_workers(const char *config, int first, int end, const run_config *rcs,
                         const char *settled, int jobs, int native, const char *db_path,
                         tally *t)
{
    int fds[2];
    if (pipe(fds) != 0) {
        perror("rcsim sweep: pipe");
        t->failed = t->total;
        return;
    }
    int started = 0;
    for (int k = 0; k < jobs; k++) {
        pid_t pid = fork();
        if (pid == 0) {
            close(fds[0]);
            nworkers = 0;
            worker(config, end, rcs, settled, first + k, jobs, native, db_path, fds[1], NULL, t);
            _exit(0);
        }
        if (pid > 0) {
            worker_pids[started++] = pid;
            nworkers = started;
        }
    }
    close(fds[1]);
    char outcome;
    ssize_t n;
    while ((n = read(fds[0], &outcome, 1)) != 0)
        if (n == 1)
            count(t, outcome);
        else if (errno != EINTR)
            break;
    close(fds[0]);
    for (int k = 0; k < started; k++) {
        int st;
        while (waitpid(worker_pids[k], &st, 0) < 0 && errno == EINTR)
            ;
        if (WIFSIGNALED(st) && !interrupted)
            fprintf(stderr, "\nrcsim sweep: worker %d was killed by signal %d\n", k + 1,
                    WTERMSIG(st));
    }
    nworkers = 0;
}

/* Marks in settled the runs first to end-1 that the database at db_path
 * (if it is one yet) holds already or holds a twin of. */
static int sweep_settled(const char *db_path, const run_config *rcs, int first, int end,
                         int native, char *settled, rc_err *err)
{
    sqlite3 *db;
    if (db_open_readonly(db_path, &db, err)) {
        err->msg[0] = '\0'; /* absent or empty: nothing settled (a bad file is
                            * refused before any write, by db_check_target) */
        return 0;
    }
    int status = 0;
    for (int p = first; p < end && !status; p++) {
        int s = record_settled(&rcs[p], native, db, err);
        status = s < 0 ? -1 : 0;
        settled[p] = (char)(s == 1);
    }
    db_close(db);
    return status;
}

/* The index of the run whose config hash is hash, or -1. */
static int find_hash(const run_config *rcs, int n, int native, const char *hash)
{
    for (int p = 0; p < n; p++) {
        char h[20];
        record_run_hash(&rcs[p], native, h);
        if (strcmp(h, hash) == 0)
            return p;
    }
    return -1;
}

static int is_hash(const char *s)
{
    return strlen(s) == 16 && strspn(s, "0123456789abcdef") == 16;
}

/* Experiments one --emit-jobs can list (make paper has a dozen). */
#define MAX_CONFIGS 64

/* --emit-jobs: every config's runs loaded and their scenes checked before
 * anything is printed, then one job list for all (a run twin to an earlier
 * one joins its line). Returns the exit code. */
static int emit_jobs(sweep_job_list *jl, const char *const *configs)
{
    rc_err err = {""};
    int n = 0, total = 0, status = 2;
    while (configs[n])
        n++;
    jl->plans = calloc((size_t)n, sizeof *jl->plans);
    run_config **rcs = calloc((size_t)n, sizeof *rcs);
    scene_set scenes = {0};
    if (!jl->plans || !rcs)
        goto out;
    for (int k = 0; k < n; k++, jl->nplans++) {
        sweep_experiment *pl = &jl->plans[k];
        pl->config = configs[k];
        if (sweep_load_runs(configs[k], jl->sets, jl->nsets, &rcs[k], &pl->npoints, &err)) {
            fprintf(stderr, "rcsim sweep: %s%s%s\n", n > 1 ? configs[k] : "", n > 1 ? ": " : "",
                    err.msg);
            goto out;
        }
        pl->rcs = rcs[k];
        total += pl->npoints;
    }
    for (int k = 0; k < n; k++) {
        const sweep_experiment *pl = &jl->plans[k];
        if (scenes_load(&scenes, pl->rcs, 0, pl->npoints, pl->npoints, total, NULL, &err)) {
            fprintf(stderr, "rcsim sweep: %s%s%s\n", n > 1 ? pl->config : "", n > 1 ? ": " : "",
                    err.msg);
            goto out;
        }
    }
    int bad = sweep_emit_jobs(jl, stdout, &err);
    if (bad) {
        fprintf(stderr, "rcsim sweep: %s\n", err.msg);
        status = bad == -2 ? 2 : 1;
        goto out;
    }
    for (int k = 0; k < n; k++) {
        const sweep_experiment *pl = &jl->plans[k];
        fprintf(stderr, "sweep: %s: %d runs, %d jobs emitted, %d joined to an earlier job (the "
                        "same run or its twin), %d already in %s\n", pl->config, pl->npoints,
                pl->pending, pl->twins, pl->npoints - pl->pending - pl->twins, jl->db_path);
    }
    status = 0;
out:
    scenes_free(&scenes);
    for (int k = 0; rcs && k < jl->nplans; k++)
        free(rcs[k]);
    free(rcs);
    free(jl->plans);
    return status;
}

int cmd_sweep(int argc, char **argv) { return sweep_command(argc, argv, 1); }

int sweep_command(int argc, char **argv, int plan)
{
    const char *config = NULL, *db_path = DB_DEFAULT_PATH;
    const char *shard_dir = "results/shards", *only = NULL;
    int native = 0, nsets = 0, emit = 0;
    long jobs = 1;
    char **sets = calloc((size_t)argc + 1, sizeof *sets);
    rc_err err = {""};
    int status = 2;
    run_config *rcs = NULL;
    char *settled = NULL; /* a run's: done in the database, or a twin there */
    if (!sets)
        return 1;
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
    scene_set scenes = {0};
    const char *jobs_text = NULL;
    cli_list set = {sets, 0};
    const cli_opt opts[] = {{"--set", CLI_LIST, &set},         {"--native", CLI_SWITCH, &native},
                            {"--db", CLI_VALUE, &db_path},     {"--emit-jobs", CLI_SWITCH, &emit},
                            {"--shard-dir", CLI_VALUE, &shard_dir}, {"--only", CLI_VALUE, &only},
                            {"--jobs", CLI_VALUE, &jobs_text}, {NULL, 0, NULL}};
    const char *configs[MAX_CONFIGS + 1] = {NULL};
    int parsed = cli_parse("sweep", argc, argv, opts, configs, MAX_CONFIGS);
    if (parsed) {
        status = cli_exit(parsed);
        goto out;
    }
    nsets = set.n;
    if (only && !is_hash(only)) {
        fprintf(stderr, "rcsim sweep: --only '%s': not a config hash (allowed: 16 "
                        "lower-case hex digits, as --emit-jobs prints)\n", only);
        goto out;
    }
    if (jobs_text && cli_long("--jobs", jobs_text, 1, 64, &jobs, &err)) {
        fprintf(stderr, "rcsim sweep: %s\n", err.msg);
        goto out;
    }
    if (!configs[0]) {
        fprintf(stderr, "rcsim sweep: CONFIG is required\n");
        cli_usage(stderr, cli_command_named("sweep"));
        goto out;
    }
    if (emit && jobs_text) {
        fprintf(stderr, "rcsim sweep: --jobs is not used with --emit-jobs: the jobs run as GNU "
                        "parallel runs them (its --jobs, or make's JOBS=)\n");
        goto out;
    }
    if (emit) {
        sweep_job_list jl = {NULL, 0, sets, nsets, native, db_path, shard_dir};
        status = emit_jobs(&jl, configs);
        goto out;
    }
    if (configs[1]) {
        fprintf(stderr, "rcsim sweep: '%s': one CONFIG only, unless with --emit-jobs\n",
                configs[1]);
        cli_usage(stderr, cli_command_named("sweep"));
        goto out;
    }
    config = configs[0];
    /* Every run is checked before the first one starts: a bad value
     * anywhere writes nothing. */
    int npoints;
    if (sweep_load_runs(config, sets, nsets, &rcs, &npoints, &err)) {
        fprintf(stderr, "rcsim sweep: %s\n", err.msg);
        goto out;
    }
    int first = 0, end = npoints;
    if (only) {
        first = find_hash(rcs, npoints, native, only);
        if (first < 0) {
            fprintf(stderr, "rcsim sweep: %s: no run has config hash %s (was the config or a "
                            "--set changed after the jobs were emitted?)\n", config, only);
            goto out;
        }
        end = first + 1;
    }
    /* and every scene they name, before anything is written (an emitted
     * job loads only its own run's: the emitting sweep checked them all),
     * but for runs that are done or have a twin to copy */
    settled = calloc((size_t)npoints, 1);
    if (!settled || sweep_settled(db_path, rcs, first, end, native, settled, &err) ||
        scenes_load(&scenes, rcs, first, end, npoints, npoints, settled, &err)) {
        fprintf(stderr, "rcsim sweep: %s\n", err.msg);
        goto out;
    }
    int bad_db = db_check_target(db_path, &err);
    if (bad_db) {
        fprintf(stderr, "rcsim sweep: %s\n", err.msg);
        status = 2;
        goto out;
    }
    /* the experiment's plan: the whole sweep's, also in an emitted job's
     * shard (--only), which merge carries over (emitting writes nothing) */
    if (plan && record_plan(db_path, rcs, npoints, native, &err)) {
        fprintf(stderr, "rcsim sweep: %s\n", err.msg);
        goto out;
    }
    tally t = {end - first, 0, 0, 0, 0, now()};
    if (jobs == 1) {
        worker(config, end, rcs, settled, first, 1, native, db_path, -1, &scenes, &t);
    } else {
        scenes_free(&scenes); /* Embree's threads do not survive a fork */
        fork_workers(config, first, end, rcs, settled, (int)jobs, native, db_path, &t);
    }
    int unfinished = t.total - t.ran - t.skipped - t.copied - t.failed;
    if (interrupted) {
        fprintf(stderr, "\nrcsim sweep: interrupted: %d of %d runs done (%d now, %d before); "
                        "run the same sweep again to finish it\n",
                t.ran + t.skipped + t.copied, t.total, t.ran + t.copied, t.skipped);
        status = 130;
        goto out;
    }
    if (unfinished > 0)
        fprintf(stderr, "rcsim sweep: %s: %d of %d runs did not finish (a worker died); run the "
                        "same sweep again to finish them\n",
                config, unfinished, t.total);
    printf("sweep: %s: %d runs, %d run now, %d already done, %d copied from a twin, %d failed, "
           "%d unfinished\n",
           config, t.total, t.ran, t.skipped, t.copied, t.failed, unfinished);
    status = t.failed || unfinished ? 1 : 0;
out:
    scenes_free(&scenes);
    free(settled);
    free(rcs);
    free(sets);
    return status;
}
