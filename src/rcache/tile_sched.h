/* tile_sched.h - static, dynamic and locality tile scheduling. The
 * scheduler keeps its own state; the methods only ask it for tiles. */
#ifndef RC_TILE_SCHED_H
#define RC_TILE_SCHED_H

#include <stdint.h>

#include "sim.h"

/* A list of tiles behind its lock: the dynamic scheduler's one global
 * list, or the locality scheduler's list of one node. */
typedef struct {
    sim_lock *lock;
    int ntiles;
    int *tile;       /* the tiles it holds */
    uint8_t *busy;   /* by position in tile[] */
    uint64_t *stamp; /* the list's clock when each was given back */
    double *back_at; /* and when (virtual seconds), for the starvation bound */
    uint64_t clock;
} tile_list;

typedef struct {
    int ntiles, renderers;
    /* static: renderer r works on tiles order[r], order[r+R], ... */
    int *order;
    /* dynamic: one list; locality: one a node (list_of[tile] holds the
     * tile, at position pos_of[tile]), tried in steal_order[node * nlists
     * + k] order: its own first, then by router hops */
    tile_list *lists;
    int nlists;
    int *list_of, *pos_of;
    int *steal_order;
} tile_sched;

int tsched_init(tile_sched *ts, int ntiles, int renderers, uint64_t seed);
void tsched_free(tile_sched *ts);
/* Static: how many tiles renderer r owns, and its k-th visit's tile. */
int tsched_static_count(const tile_sched *ts, int renderer);
int tsched_static_tile(const tile_sched *ts, int renderer, uint64_t k);
/* Dynamic, and locality once tsched_locality_init has made its lists: the
 * free tile that waited longest (-1 if all are taken) of the global list,
 * or of the list of node (a renderer's node now) and then the nearest
 * others; and giving it back, at now, to the list that holds it.
 * Locality first looks at one other list (the next of the caller's
 * *peeks, in steal order) for a free tile that has waited longer than
 * bound seconds, which it takes wherever it lives: a list whose renderers
 * have migrated away is served all the same. bound = INFINITY: never. */
int tsched_take(tile_sched *ts, int node, double now, double bound, uint64_t *peeks);
void tsched_return(tile_sched *ts, int tile, double now);
/* The bound that keeps locality's longest wait near dynamic's: dynamic's
 * one list, served longest-waiting first by R renderers, takes a tile
 * again once the others free have been, about ntiles / R visits after it
 * was given back, ntiles x visit / R seconds for a mean visit of visit
 * seconds (INFINITY before the first). */
double tsched_starvation_bound(const tile_sched *ts, double mean_visit);

/* Locality: one list a node, each holding the tiles that static
 * scheduling deals to the renderers of that node (renderer_node[r]; hops
 * is nodes x nodes, the router hops between two). A renderer on node n
 * takes the free tile that waited longest in n's list; only when that
 * list has none free does it try the other nodes' lists, nearest first
 * (ties: the lower node). A tile stays in its list wherever it is
 * rendered. */
int tsched_locality_init(tile_sched *ts, int nodes, const int *renderer_node, const int *hops);

#endif
