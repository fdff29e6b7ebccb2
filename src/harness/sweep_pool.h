/* sweep_pool.h - running a sweep's runs: the scenes they name loaded
 * once and checked first, the runs a database holds already (or holds a
 * twin of) skipped or copied, the rest run by one process or by N forked
 * workers, each run in its own transaction. rcsim sweep, sensitivity and
 * validate all run their runs through it. */
#ifndef RC_SWEEP_POOL_H
#define RC_SWEEP_POOL_H

#include "run.h"
#include "scene.h"

/* Scenes loaded once each, by path. */
typedef struct {
    struct sweep_scene *at;
    int n, cap;
} sweep_scenes;

/* Loads each distinct scene of rcs[first..end) (n runs in all) into ss,
 * which holds up to cap scenes (room made on the first call), but those of
 * runs that settled says need none (settled may be NULL); on a bad scene,
 * -1 with the run that names it in err. */
int sweep_scenes_load(sweep_scenes *ss, const run_config *rcs, int first, int end, int n,
                      int cap, const char *settled, rc_err *err);
void sweep_scenes_free(sweep_scenes *ss);

/* What to run. */
typedef struct {
    const char *config;    /* the experiment file, for messages */
    const run_config *rcs; /* its runs, as sweep_load_runs gives them */
    int npoints;
    int first, end; /* the runs to do: rcs[first..end) */
    int native;
    const char *db_path;
    int jobs; /* worker processes, 1 to 64 (1: this process) */
    int plan; /* record the experiment's plan (the table plans) */
} sweep_request;

/* How it went. */
typedef struct {
    int total, ran, skipped, copied, failed;
    int unfinished;  /* runs no worker reported: a worker died */
    int interrupted; /* a SIGINT or SIGTERM stopped it after a run */
} sweep_outcome;

/* Runs rq. Every scene and the database are checked before the first
 * run: -2 with err on bad input (nothing written), -1 with err on
 * another error, else 0 with *out filled (failed runs are counted there,
 * and each said on stderr). While it runs, SIGINT and SIGTERM let the run
 * under way finish, then stop it. */
int sweep_pool_run(const sweep_request *rq, sweep_outcome *out, rc_err *err);

#endif
