/* topology.c - router hops and miss latency. */
#include "topology.h"

#include <math.h>

int topo_node_of_cpu(const topology *t, int cpu) { return cpu / t->cpus_per_node; }

int topo_hops(const topology *t, int a, int b)
{
    if (a == b)
        return 0;
    int ra = a / t->nodes_per_router, rb = b / t->nodes_per_router;
    return 1 + __builtin_popcount((unsigned)(ra ^ rb));
}

uint64_t topo_miss_cycles(const topology *t, int from, int home)
{
    int h = topo_hops(t, from, home);
    double ns = h == 0 ? t->local_ns : t->local_ns * t->remote_factor + (h - 1) * t->hop_ns;
    return (uint64_t)llround(ns * 1e-9 * t->clock_hz);
}
