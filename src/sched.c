/* sched.c - tile scheduling: static (a seeded random permutation of the
 * tiles dealt over the renderers, the seed's choice for NUMA locality) and
 * dynamic (a global list; a renderer that needs work takes the tile with
 * the highest priority, here the one waiting longest). */
#include "sched.h"

#include "rng.h"

int sched_init(method_run *mr)
{
    int n = mr->sh.ntiles;
    mr->order = malloc((size_t)n * sizeof *mr->order);
    mr->busy = sim_alloc((size_t)n, -1);
    mr->stamp = sim_alloc((size_t)n * sizeof *mr->stamp, -1);
    mr->list_lock = sim_lock_new();
    if (!mr->order || !mr->busy || !mr->stamp || !mr->list_lock)
        return -1;
    rng r = {mr->sh.p.seed * 0x2545F4914F6CDD1DULL + 1};
    for (int i = 0; i < n; i++)
        mr->order[i] = i;
    for (int i = n - 1; i > 0; i--) { /* Fisher-Yates */
        int j = (int)(rng_next(&r) % (uint64_t)(i + 1));
        int tmp = mr->order[i];
        mr->order[i] = mr->order[j];
        mr->order[j] = tmp;
    }
    return 0;
}

void sched_free(method_run *mr)
{
    free(mr->order);
    sim_release(mr->busy);
    sim_release(mr->stamp);
    sim_lock_free(mr->list_lock);
}

int sched_static_count(const method_run *mr, int renderer)
{
    int n = mr->sh.ntiles, r = mr->renderers;
    return renderer < n ? (n - renderer + r - 1) / r : 0;
}

int sched_static_tile(const method_run *mr, int renderer, uint64_t k)
{
    int count = sched_static_count(mr, renderer);
    return mr->order[renderer + (int)(k % (uint64_t)count) * mr->renderers];
}

int sched_dynamic_take(method_run *mr)
{
    sim_lock_acquire(mr->list_lock);
    int best = -1;
    uint64_t best_wait = 0;
    for (int i = 0; i < mr->sh.ntiles; i++) {
        if (mr->busy[i])
            continue;
        uint64_t wait = mr->list_clock - mr->stamp[i] + 1;
        if (best < 0 || wait > best_wait) {
            best = i;
            best_wait = wait;
        }
    }
    sim_access(mr->busy, (size_t)mr->sh.ntiles, 0);
    if (best >= 0) {
        mr->busy[best] = 1;
        mr->list_clock++;
        sim_access(&mr->busy[best], 1, 1);
    }
    sim_lock_release(mr->list_lock);
    return best;
}

void sched_dynamic_return(method_run *mr, int tile)
{
    sim_lock_acquire(mr->list_lock);
    mr->busy[tile] = 0;
    mr->stamp[tile] = mr->list_clock;
    sim_access(&mr->busy[tile], 1, 1);
    sim_access(&mr->stamp[tile], sizeof *mr->stamp, 1);
    sim_lock_release(mr->list_lock);
}
