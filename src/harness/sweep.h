/* sweep.h - an experiment config's cross product of key values, each
 * point a run (recorded by record.h). */
#ifndef RC_SWEEP_H
#define RC_SWEEP_H

#include "record.h"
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
 * file order, then the --set keys; the last key varies fastest. The keys
 * a [sweep] zip names vary together, as one (a --set of one of them takes
 * it out of the zip). */
int sweep_expand(const char *path, char *const *sets, int nsets, sweep_plan *plan, rc_err *err);
void sweep_plan_free(sweep_plan *plan);

/* The plan's runs loaded and checked, in plan order (*rcs malloc'ed, *n
 * of them); on a bad value anywhere, -1 with the run's number in err. */
int sweep_load_runs(const char *path, char *const *sets, int nsets, run_config **rcs, int *n,
                    rc_err *err);

#endif
