/* sched.h - static and dynamic tile scheduling. */
#ifndef RC_SCHED_H
#define RC_SCHED_H

#include <stdlib.h>

#include "methods.h"

int sched_init(method_run *mr);
void sched_free(method_run *mr);
/* Static: how many tiles renderer r owns, and its k-th visit's tile. */
int sched_static_count(const method_run *mr, int renderer);
int sched_static_tile(const method_run *mr, int renderer, uint64_t k);
/* Dynamic: the free tile that waited longest (-1 if all are taken), and
 * giving it back. */
int sched_dynamic_take(method_run *mr);
void sched_dynamic_return(method_run *mr, int tile);

#endif
