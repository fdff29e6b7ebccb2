/* tile_sched.h - static and dynamic tile scheduling. The scheduler keeps its
 * own state; the methods only ask it for tiles. */
#ifndef RC_TILE_SCHED_H
#define RC_TILE_SCHED_H

#include <stdint.h>

#include "sim.h"

typedef struct {
    int ntiles, renderers;
    /* static: renderer r works on tiles order[r], order[r+R], ... */
    int *order;
    /* dynamic: the global tile list, behind its lock */
    sim_lock *list_lock;
    uint8_t *busy;
    uint64_t *stamp;
    uint64_t list_clock;
} tile_sched;

int tsched_init(tile_sched *ts, int ntiles, int renderers, uint64_t seed);
void tsched_free(tile_sched *ts);
/* Static: how many tiles renderer r owns, and its k-th visit's tile. */
int tsched_static_count(const tile_sched *ts, int renderer);
int tsched_static_tile(const tile_sched *ts, int renderer, uint64_t k);
/* Dynamic: the free tile that waited longest (-1 if all are taken), and
 * giving it back. */
int tsched_dynamic_take(tile_sched *ts);
void tsched_dynamic_return(tile_sched *ts, int tile);

#endif
