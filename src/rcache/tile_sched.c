/* tile_sched.c - tile scheduling: static (a seeded random permutation of the
 * tiles dealt over the renderers, the seed's choice for NUMA locality) and
 * dynamic (a global list; a renderer that needs work takes the tile with
 * the highest priority, here the one waiting longest). */
#include "tile_sched.h"

#include <assert.h>
#include <stdlib.h>

#include "rng.h"

int tsched_init(tile_sched *ts, int ntiles, int renderers, uint64_t seed)
{
    assert(ntiles > 0 && renderers > 0);
    ts->ntiles = ntiles;
    ts->renderers = renderers;
    ts->list_clock = 0;
    ts->order = malloc((size_t)ntiles * sizeof *ts->order);
    ts->busy = sim_alloc((size_t)ntiles, -1);
    ts->stamp = sim_alloc((size_t)ntiles * sizeof *ts->stamp, -1);
    ts->list_lock = sim_lock_new();
    if (!ts->order || !ts->busy || !ts->stamp || !ts->list_lock)
        return -1;
    rng r = {seed * 0x2545F4914F6CDD1DULL + 1};
    for (int i = 0; i < ntiles; i++)
        ts->order[i] = i;
    rng_shuffle(&r, ts->order, (size_t)ntiles, sizeof *ts->order);
    return 0;
}

void tsched_free(tile_sched *ts)
{
    free(ts->order);
    sim_release(ts->busy);
    sim_release(ts->stamp);
    sim_lock_free(ts->list_lock);
}

int tsched_static_count(const tile_sched *ts, int renderer)
{
    int n = ts->ntiles, r = ts->renderers;
    return renderer < n ? (n - renderer + r - 1) / r : 0;
}

int tsched_static_tile(const tile_sched *ts, int renderer, uint64_t k)
{
    int count = tsched_static_count(ts, renderer);
    assert(count > 0);
    return ts->order[renderer + (int)(k % (uint64_t)count) * ts->renderers];
}

int tsched_dynamic_take(tile_sched *ts)
{
    sim_lock_acquire(ts->list_lock);
    int best = -1;
    uint64_t best_wait = 0;
    for (int i = 0; i < ts->ntiles; i++) {
        if (ts->busy[i])
            continue;
        uint64_t wait = ts->list_clock - ts->stamp[i] + 1;
        if (best < 0 || wait > best_wait) {
            best = i;
            best_wait = wait;
        }
    }
    sim_access(ts->busy, (size_t)ts->ntiles, 0);
    if (best >= 0) {
        ts->busy[best] = 1;
        ts->list_clock++;
        sim_access(&ts->busy[best], 1, 1);
    }
    sim_lock_release(ts->list_lock);
    return best;
}

void tsched_dynamic_return(tile_sched *ts, int tile)
{
    assert(tile >= 0 && tile < ts->ntiles && ts->busy[tile]);
    sim_lock_acquire(ts->list_lock);
    ts->busy[tile] = 0;
    ts->stamp[tile] = ts->list_clock;
    sim_access(&ts->busy[tile], 1, 1);
    sim_access(&ts->stamp[tile], sizeof *ts->stamp, 1);
    sim_lock_release(ts->list_lock);
}
