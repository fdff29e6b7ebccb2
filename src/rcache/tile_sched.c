/* tile_sched.c - tile scheduling: static (a seeded random permutation of the
 * tiles dealt over the renderers, the seed's choice for NUMA locality),
 * dynamic (a global list; a renderer that needs work takes the tile with
 * the highest priority, here the one waiting longest) and locality (a list
 * a node, stealing from the nearest node only when its own has no free
 * tile: none of the anchors has it; it aims at dynamic's balance with
 * static's locality). */
#include "tile_sched.h"

#include <assert.h>
#include <math.h>
#include <stdlib.h>

#include "rng.h"

/* A list of n tiles; its flags and stamps live where owner works (-1:
 * wherever the machine puts unowned memory). */
static int list_init(tile_list *l, int n, int owner)
{
    l->ntiles = n;
    l->clock = 0;
    l->tile = malloc((size_t)(n > 0 ? n : 1) * sizeof *l->tile);
    l->busy = sim_alloc((size_t)(n > 0 ? n : 1), owner);
    l->stamp = sim_alloc((size_t)(n > 0 ? n : 1) * sizeof *l->stamp, owner);
    l->back_at = sim_alloc((size_t)(n > 0 ? n : 1) * sizeof *l->back_at, owner);
    for (int i = 0; l->back_at && i < n; i++)
        l->back_at[i] = 0;
    l->lock = sim_lock_new();
    return l->tile && l->busy && l->stamp && l->back_at && l->lock ? 0 : -1;
}

static void list_free(tile_list *l)
{
    free(l->tile);
    sim_release(l->busy);
    sim_release(l->stamp);
    sim_release(l->back_at);
    sim_lock_free(l->lock);
}

/* Position best of l (its flags just read under its lock) marked busy,
 * the lock released: its tile, or -1 for best < 0. */
static int list_claim(tile_list *l, int best)
{
    if (best >= 0) {
        l->busy[best] = 1;
        l->clock++;
        sim_access(&l->busy[best], 1, 1);
    }
    sim_lock_release(l->lock);
    return best < 0 ? -1 : l->tile[best];
}

/* The free tile of l that waited longest, marked busy; -1 if none. */
static int list_take(tile_list *l)
{
    sim_lock_acquire(l->lock);
    int best = -1;
    uint64_t best_wait = 0;
    for (int i = 0; i < l->ntiles; i++) {
        if (l->busy[i])
            continue;
        uint64_t wait = l->clock - l->stamp[i] + 1;
        if (best < 0 || wait > best_wait) {
            best = i;
            best_wait = wait;
        }
    }
    sim_access(l->busy, (size_t)l->ntiles, 0);
    return list_claim(l, best);
}

/* The free tile of l that has waited longest past bound seconds at now,
 * marked busy; -1 if none has. */
static int list_take_overdue(tile_list *l, double now, double bound)
{
    sim_lock_acquire(l->lock);
    int best = -1;
    for (int i = 0; i < l->ntiles; i++)
        if (!l->busy[i] && now - l->back_at[i] > bound &&
            (best < 0 || l->back_at[i] < l->back_at[best]))
            best = i;
    sim_access(l->busy, (size_t)l->ntiles, 0);
    sim_access(l->back_at, (size_t)l->ntiles * sizeof *l->back_at, 0);
    return list_claim(l, best);
}

static void list_return(tile_list *l, int pos, double now)
{
    assert(pos >= 0 && pos < l->ntiles && l->busy[pos]);
    sim_lock_acquire(l->lock);
    l->busy[pos] = 0;
    l->stamp[pos] = l->clock;
    l->back_at[pos] = now;
    sim_access(&l->busy[pos], 1, 1);
    sim_access(&l->stamp[pos], sizeof *l->stamp, 1);
    sim_access(&l->back_at[pos], sizeof *l->back_at, 1);
    sim_lock_release(l->lock);
}

int tsched_init(tile_sched *ts, int ntiles, int renderers, uint64_t seed)
{
    assert(ntiles > 0 && renderers > 0);
    ts->ntiles = ntiles;
    ts->renderers = renderers;
    ts->order = malloc((size_t)ntiles * sizeof *ts->order);
    ts->lists = calloc(1, sizeof *ts->lists);
    ts->nlists = 1;
    ts->list_of = calloc((size_t)ntiles, sizeof *ts->list_of);
    ts->pos_of = malloc((size_t)ntiles * sizeof *ts->pos_of);
    ts->steal_order = calloc(1, sizeof *ts->steal_order);
    /* the global list, made whatever the scheduling: the memory laid out
     * after it has the same addresses in every run */
    if (!ts->order || !ts->lists || !ts->list_of || !ts->pos_of || !ts->steal_order ||
        list_init(&ts->lists[0], ntiles, -1))
        return -1;
    for (int i = 0; i < ntiles; i++)
        ts->lists[0].tile[i] = ts->pos_of[i] = i;
    rng r = {seed * 0x2545F4914F6CDD1DULL + 1};
    for (int i = 0; i < ntiles; i++)
        ts->order[i] = i;
    rng_shuffle(&r, ts->order, (size_t)ntiles, sizeof *ts->order);
    return 0;
}

void tsched_free(tile_sched *ts)
{
    free(ts->order);
    for (int k = 0; ts->lists && k < ts->nlists; k++)
        list_free(&ts->lists[k]);
    free(ts->lists);
    free(ts->list_of);
    free(ts->pos_of);
    free(ts->steal_order);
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


/* The renderer that static scheduling deals the tile to. */
static int static_renderer(const tile_sched *ts, int order_index)
{
    return order_index % ts->renderers;
}

int tsched_locality_init(tile_sched *ts, int nodes, const int *renderer_node, const int *hops)
{
    assert(nodes >= 1 && ts->nlists == 1);
    int n = ts->ntiles;
    int *count = calloc((size_t)nodes, sizeof *count), *first = malloc((size_t)nodes * sizeof *first);
    tile_list *grown = realloc(ts->lists, (size_t)(1 + nodes) * sizeof *ts->lists);
    int *steal = malloc((size_t)nodes * (size_t)nodes * sizeof *steal);
    if (grown)
        ts->lists = grown;
    if (!count || !first || !grown || !steal) {
        free(count), free(first), free(steal);
        return -1;
    }
    free(ts->steal_order);
    ts->steal_order = steal;
    for (int i = 0; i < nodes; i++)
        first[i] = -1;
    for (int i = 0; i < n; i++) {
        int r = static_renderer(ts, i), node = renderer_node[r];
        assert(node >= 0 && node < nodes);
        count[node]++;
        if (first[node] < 0)
            first[node] = r;
    }
    /* list k + 1 is node k's; the global list 0 stays as it was made */
    int bad = 0;
    for (int k = 0; k < nodes; k++, ts->nlists++)
        bad |= list_init(&ts->lists[1 + k], count[k], first[k]);
    for (int k = 0; k < nodes; k++)
        count[k] = 0;
    for (int i = 0; i < n && !bad; i++) {
        int tile = ts->order[i], node = renderer_node[static_renderer(ts, i)];
        ts->list_of[tile] = 1 + node;
        ts->pos_of[tile] = count[node];
        ts->lists[1 + node].tile[count[node]++] = tile;
    }
    /* each node's own list first, then the others by (hops, node) */
    for (int a = 0; a < nodes; a++) {
        int *o = &steal[a * nodes];
        for (int b = 0; b < nodes; b++)
            o[b] = b;
        o[0] = a, o[a] = 0;
        for (int i = 1; i < nodes; i++)
            for (int j = i; j > 1; j--) {
                int x = o[j - 1], y = o[j];
                int hx = hops[a * nodes + x], hy = hops[a * nodes + y];
                if (hy < hx || (hy == hx && y < x))
                    o[j - 1] = y, o[j] = x;
                else
                    break;
            }
    }
    free(count);
    free(first);
    return bad ? -1 : 0;
}

int tsched_take(tile_sched *ts, int node, double now, double bound, uint64_t *peeks)
{
    int nodes = ts->nlists - 1;
    if (nodes == 0) /* dynamic: the global list */
        return list_take(&ts->lists[0]);
    assert(node >= 0 && node < nodes);
    if (nodes > 1 && isfinite(bound)) {
        int other = ts->steal_order[node * nodes + 1 + (int)(*peeks % (uint64_t)(nodes - 1))];
        ++*peeks;
        int tile = list_take_overdue(&ts->lists[1 + other], now, bound);
        if (tile >= 0)
            return tile;
    }
    for (int k = 0; k < nodes; k++) {
        int tile = list_take(&ts->lists[1 + ts->steal_order[node * nodes + k]]);
        if (tile >= 0)
            return tile;
    }
    return -1;
}

void tsched_return(tile_sched *ts, int tile, double now)
{
    /* dynamic: list 0, at the tile's own index (tsched_init) */
    assert(tile >= 0 && tile < ts->ntiles);
    list_return(&ts->lists[ts->list_of[tile]], ts->pos_of[tile], now);
}

double tsched_starvation_bound(const tile_sched *ts, double mean_visit)
{
    return mean_visit > 0 ? (double)ts->ntiles * mean_visit / (double)ts->renderers : INFINITY;
}
