/* counts.h - the model's cache misses beside those of Valgrind's cache
 * simulation of the same code (`rcsim validate --counts`, `make
 * validate-counts`). Times drift with the host's speed; counts do not.
 *
 * Each case of the experiment (configs/experiments/validate-counts.ini)
 * runs natively under Valgrind's callgrind, its cache simulation given
 * the case's machine's L1 and L2 geometry, and simulated on that machine
 * with the clock slowed as much as Valgrind slowed the native run: so
 * both make about the same tile visits over the same span of the camera's
 * path. A component's misses are those of its function's calls, callees
 * included (rcache.h keeps each out of line); both are compared per
 * event, in the table validation_counts. */
#ifndef RC_COUNTS_H
#define RC_COUNTS_H

#include <stdint.h>
#include <stdio.h>

#include "err.h"
#include "rcache.h"

/* Fewer misses than this in a component's native run say nothing about a
 * rate: its error is left empty (NULL) and out of the summary. */
#define COUNTS_MIN_MISSES 1000
/* Nor does a component whose native and simulated runs made events more
 * than this many times apart (a turn's still visits fall at other
 * moments): they did not do comparable work. */
#define COUNTS_MAX_EVENT_RATIO 4

typedef struct {
    uint64_t l1[C_COUNT], l2[C_COUNT]; /* data misses, reads and writes */
} counts_misses;

/* Reads a callgrind output file (name for messages): per component, the
 * D1 and LL data misses (D1mr + D1mw, DLmr + DLmw) of every call of the
 * function "rc_" + the component's name (a compiler's ".suffix" of it
 * too), callees included. 0, or -1 with err: not callgrind's format, or
 * without the cache simulation's events. */
int counts_read_callgrind(FILE *in, const char *name, counts_misses *out, rc_err *err);

/* Every case of config, checked as above, into db_path's table
 * validation_counts (replaced whole); progress and the summary to out.
 * Returns 0, 2 for bad input (nothing run or written), 1 on a failure. */
int counts_validate(const char *config, const char *db_path, FILE *out, rc_err *err);

#endif
