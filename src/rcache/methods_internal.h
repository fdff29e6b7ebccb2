/* methods_internal.h - the vCPU programs of frameless (frameless.c) and
 * of the serial render cache (serial_rc.c), which methods.c dispatches to
 * (method_vcpu) and sets up (method_init). */
#ifndef METHODS_INTERNAL_H
#define METHODS_INTERNAL_H

#include "methods.h"

/* How long an idle renderer waits before it looks for work again. */
#define IDLE_WAIT 1e-4

/* frameless, each renderer down its own share of the permutation */
void frameless_renderer(method_run *mr, int r);
/* frameless as the seed has it: vCPU 0 hands out tasks, the rest trace */
void frameless_master(method_run *mr);
void frameless_tracer(method_run *mr, int r);
/* Which renderer most likely wrote each pixel's line last, for the model
 * (mr->pixel_order laid out first); -1 where memory runs out. */
int frameless_predecessors(method_run *mr);

/* the serial render cache: vCPU 0 is the front end, the rest trace */
void serial_front_end(method_run *mr);
void serial_tracer(method_run *mr, int r);

#endif
