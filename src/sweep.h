/* sweep.h - an experiment config's cross product of key values, and
 * running it into the results database with resume by config hash. */
#ifndef RC_SWEEP_H
#define RC_SWEEP_H

#include "results_db.h"
#include "run.h"

typedef struct {
    char **file_values; /* section.key=value picks from the file's own lists */
    int nfile;
    char **sets;        /* the user's --set KEY=VALUE, one value each */
    int nsets;
} sweep_point;

typedef struct {
    sweep_point *points;
    int npoints;
} sweep_plan;

/* Every combination of the listed values of path's keys and of --set
 * values (a --set value may list values too), in a fixed order: keys in
 * file order, then the --set keys; the last key varies fastest. */
int sweep_expand(const char *path, char *const *sets, int nsets, sweep_plan *plan, rc_err *err);
void sweep_plan_free(sweep_plan *plan);

/* The run's config hash as 16 hex digits, the key of resume and merge. */
void sweep_hash_hex(const char *config_text, char hash[20]);
void sweep_run_hash(const run_config *rc, int native, char hash[20]);

/* Runs one configuration and writes it to db (if db is not NULL) unless
 * its hash is already done there. *skipped says which happened. Prints
 * the run's table to out when out is not NULL. s is the run's scene if the
 * caller has loaded it already, or NULL to load it here. */
int sweep_run_one(const run_config *rc, scene *s, int native, sqlite3 *db, const char *frames_dir,
                  FILE *out, int *skipped, rc_err *err);

/* What a sweep needs to print its runs as separate jobs. */
typedef struct {
    const char *config;
    char *const *sets; /* the user's --set arguments, repeated in each job */
    int nsets;
    const run_config *rcs; /* the loaded runs of the plan, in plan order */
    int npoints;
    int native;
    const char *db_path;   /* runs already here are not emitted */
    const char *shard_dir; /* each job writes shard_dir/STEM-NNNNNN-HASH.db */
} sweep_job_list;

/* Prints one shell command per pending run; counts them in *pending. */
int sweep_emit_jobs(const sweep_job_list *jl, FILE *out, int *pending, rc_err *err);

#endif
