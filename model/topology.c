/* topology.c - router hops and miss latency. */
#include "topology.h"

#include <math.h>

int topo_node_of_cpu(const topology *t, int cpu) { return cpu / t->cpus_per_node; }

/* Up to 128 CPUs the Origin 3800's routers form a hypercube (at most 8
 * routers, three dimensions); larger systems join such 128-CPU cubes by
 * metarouters into a "fat hypercube" (SGI's Origin 3000 descriptions;
 * Mashey's NUMAflex essay, 2000). We take metarouter k to link router k of
 * every cube: a miss to another cube crosses the cube to the right router,
 * then the metarouter and the far cube's router, two more routers (an
 * estimate of the wiring; SGI's exact cabling is not in our sources). */
int topo_hops(const topology *t, int a, int b)
{
    if (a == b)
        return 0;
    int ra = a / t->nodes_per_router, rb = b / t->nodes_per_router;
    int cube = ra / TOPO_CUBE_ROUTERS != rb / TOPO_CUBE_ROUTERS;
    unsigned ka = (unsigned)(ra % TOPO_CUBE_ROUTERS), kb = (unsigned)(rb % TOPO_CUBE_ROUTERS);
    return 1 + __builtin_popcount(ka ^ kb) + 2 * cube;
}

uint64_t topo_miss_cycles(const topology *t, int from, int home)
{
    int h = topo_hops(t, from, home);
    double ns = h == 0 ? t->local_ns : t->local_ns * t->remote_factor + (h - 1) * t->hop_ns;
    return (uint64_t)llround(ns * 1e-9 * t->clock_hz);
}

/* The Origin protocol's three legs for a line dirty in another cache: the
 * request goes to the home as for any miss, the home forwards it to the
 * owner, and the owner replies to the requester directly. Each forward leg
 * costs its network part, the clean latency between the two nodes less the
 * memory access. Within one node that is a local miss; across nodes about
 * 1.5x to 2x a clean remote miss (an estimate; see the machine config).
 * Where the machine says what a hand-off between two caches of one node
 * costs (intervention_ns: the host's cores, measured by rcsim calibrate),
 * a line dirty on the requester's own node costs that instead. The host
 * has two figures: a line inside a buffer the other core wrote comes at
 * its prefetchers' streaming rate, a line alone takes a whole round trip
 * (intervention_line_ns), some 10x more. The model overlaps every line of
 * an access after its first, so the first pays the round trip and the
 * rest the stream. The Origin files give neither: the R12000 has no
 * prefetcher that would tell the two apart (MIPS R10000 user's manual). */
uint64_t topo_dirty_cycles(const topology *t, int from, int home, int owner, int first)
{
    if (t->intervention_ns > 0 && owner == from && home == from) {
        double ns = first && t->intervention_line_ns > 0 ? t->intervention_line_ns
                                                         : t->intervention_ns;
        return (uint64_t)llround(ns * 1e-9 * t->clock_hz);
    }
    uint64_t local = topo_miss_cycles(t, from, from);
    uint64_t net_home_owner = topo_miss_cycles(t, home, owner) - local;
    uint64_t net_owner_from = topo_miss_cycles(t, owner, from) - local;
    return topo_miss_cycles(t, from, home) + net_home_owner + net_owner_from;
}
