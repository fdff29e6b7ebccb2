/* sweep_pool.c - running a sweep's runs in this process or in forked
 * workers (see sweep_pool.h). */
#include "sweep_pool.h"

#include <assert.h>
#include <errno.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "record.h"
#include "results_db.h"

struct sweep_scene {
    const char *path;
    scene s;
};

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

void sweep_scenes_free(sweep_scenes *ss)
{
    for (int i = 0; i < ss->n; i++)
        scene_free(&ss->at[i].s);
    free(ss->at);
    memset(ss, 0, sizeof *ss);
}

static scene *scene_of(sweep_scenes *ss, const char *path)
{
    for (int i = 0; ss && i < ss->n; i++)
        if (strcmp(ss->at[i].path, path) == 0)
            return &ss->at[i].s;
    return NULL;
}

/* The scene at path, loaded now if it is not yet in ss (which has room
 * for every run's); NULL with err set if it does not load. */
static scene *scene_keep(sweep_scenes *ss, const char *path, rc_err *err)
{
    scene *s = scene_of(ss, path);
    if (s)
        return s;
    assert(ss->n < ss->cap);
    struct sweep_scene *ls = &ss->at[ss->n];
    ls->path = path;
    if (scene_load(path, &ls->s, err))
        return NULL;
    ss->n++;
    return &ls->s;
}

int sweep_scenes_load(sweep_scenes *ss, const run_config *rcs, int first, int end, int n,
                      int cap, const char *settled, rc_err *err)
{
    if (!ss->at) {
        if (!(ss->at = calloc((size_t)(cap > 0 ? cap : 1), sizeof *ss->at)))
            return rc_fail(err, "out of memory");
        ss->cap = cap;
    }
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

/* The outcome so far, with its progress line on a terminal. */
static void count(sweep_outcome *t, double t0, char outcome)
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
    double left = t->ran ? (now() - t0) / t->ran * (t->total - done) : 0;
    fprintf(stderr, "\rsweep: %d/%d runs (%d skipped, %d copied, %d failed), about %.0f s left   ",
            done, t->total, t->skipped, t->copied, t->failed, left);
    if (done == t->total)
        fprintf(stderr, "\n");
}

/* Runs the points k, k+step, ... below rq->end. Each outcome ('r' ran,
 * 's' skipped, 'c' copied from a twin, 'f' failed) goes to the outcome,
 * or down report_fd from a forked worker to the parent that keeps it. A
 * forked worker (scenes NULL) loads each scene the first time one of its
 * unsettled runs needs it and keeps it: the room's BVH takes 1.5 s to
 * build. */
static void worker(const sweep_request *rq, const char *settled, int k, int step, int report_fd,
                   sweep_scenes *scenes, sweep_outcome *t, double t0)
{
    rc_err err = {""};
    sqlite3 *db;
    if (db_open(rq->db_path, &db, &err)) {
        fprintf(stderr, "rcsim sweep: %s\n", err.msg);
        db = NULL;
    }
    sweep_scenes own = {NULL, 0, rq->end};
    if (db && !scenes && !(own.at = calloc((size_t)rq->end, sizeof *own.at))) {
        fprintf(stderr, "rcsim sweep: out of memory\n");
        db_close(db);
        db = NULL; /* every run fails, as without a database */
    }
    for (int p = k; p < rq->end && !interrupted; p += step) {
        record_outcome how;
        char outcome = 'f';
        /* the preloaded scenes hold every unsettled run's; a settled run
         * needs none (record_run loads it if it has to run after all) */
        scene *s = !db || settled[p] ? NULL
                   : scenes          ? scene_of(scenes, rq->rcs[p].scene_path)
                                     : scene_keep(&own, rq->rcs[p].scene_path, &err);
        if (!db)
            ;
        else if ((!s && !settled[p]) ||
                 record_run(&rq->rcs[p], s, rq->native, db, NULL, NULL, &how, &err))
            fprintf(stderr, "\nrcsim sweep: %s: run %d: %s\n", rq->config, p + 1, err.msg);
        else
            outcome = how == RECORD_SKIPPED ? 's' : how == RECORD_COPIED ? 'c' : 'r';
        if (report_fd >= 0) {
            if (write(report_fd, &outcome, 1) != 1)
                break;
        } else {
            count(t, t0, outcome);
        }
    }
    sweep_scenes_free(&own);
    db_close(db);
}

/* rq->jobs forked workers share the points round robin; the parent keeps
 * the outcome from what they report through one pipe. */
static void fork_workers(const sweep_request *rq, const char *settled, sweep_outcome *t,
                         double t0)
{
    int fds[2];
    if (pipe(fds) != 0) {
        perror("rcsim sweep: pipe");
        t->failed = t->total;
        return;
    }
    int started = 0;
    for (int k = 0; k < rq->jobs; k++) {
        pid_t pid = fork();
        if (pid == 0) {
            close(fds[0]);
            nworkers = 0;
            worker(rq, settled, rq->first + k, rq->jobs, fds[1], NULL, t, t0);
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
            count(t, t0, outcome);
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

/* Marks in settled the runs of rq that its database (if it is one yet)
 * holds already or holds a twin of. */
static int mark_settled(const sweep_request *rq, char *settled, rc_err *err)
{
    sqlite3 *db;
    if (db_open_readonly(rq->db_path, &db, err)) {
        err->msg[0] = '\0'; /* absent or empty: nothing settled (a bad file is
                            * refused before any write, by db_check_target) */
        return 0;
    }
    int status = 0;
    for (int p = rq->first; p < rq->end && !status; p++) {
        int s = record_settled(&rq->rcs[p], rq->native, db, err);
        status = s < 0 ? -1 : 0;
        settled[p] = (char)(s == 1);
    }
    db_close(db);
    return status;
}

int sweep_pool_run(const sweep_request *rq, sweep_outcome *out, rc_err *err)
{
    assert(rq->first >= 0 && rq->first <= rq->end && rq->end <= rq->npoints);
    assert(rq->jobs >= 1 && rq->jobs <= (int)(sizeof worker_pids / sizeof worker_pids[0]));
    memset(out, 0, sizeof *out);
    /* every scene the runs name, before anything is written (an emitted
     * job loads only its own run's: the emitting sweep checked them all),
     * but for runs that are done or have a twin to copy */
    sweep_scenes scenes = {NULL, 0, 0};
    char *settled = calloc((size_t)(rq->npoints > 0 ? rq->npoints : 1), 1);
    int status = -2;
    if (!settled) {
        rc_fail(err, "out of memory");
        goto out;
    }
    if (mark_settled(rq, settled, err) ||
        sweep_scenes_load(&scenes, rq->rcs, rq->first, rq->end, rq->npoints, rq->npoints,
                          settled, err) ||
        db_check_target(rq->db_path, err))
        goto out;
    /* the experiment's plan: the whole sweep's, also in an emitted job's
     * shard (one run), which merge carries over */
    if (rq->plan && record_plan(rq->db_path, rq->rcs, rq->npoints, rq->native, err))
        goto out;
    struct sigaction sa, old_int, old_term;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    interrupted = 0;
    sigaction(SIGINT, &sa, &old_int);
    sigaction(SIGTERM, &sa, &old_term);
    out->total = rq->end - rq->first;
    double t0 = now();
    if (rq->jobs == 1) {
        worker(rq, settled, rq->first, 1, -1, &scenes, out, t0);
    } else {
        sweep_scenes_free(&scenes); /* Embree's threads do not survive a fork */
        fork_workers(rq, settled, out, t0);
    }
    sigaction(SIGINT, &old_int, NULL);
    sigaction(SIGTERM, &old_term, NULL);
    out->interrupted = interrupted;
    out->unfinished = out->total - out->ran - out->skipped - out->copied - out->failed;
    status = 0;
out:
    sweep_scenes_free(&scenes);
    free(settled);
    return status;
}
