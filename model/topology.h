/* topology.h - where CPUs and memory sit on an Origin 3000-class machine:
 * nodes (C-bricks) of a few CPUs and one memory, nodes on routers
 * (R-bricks), routers in hypercubes of up to 8 joined by metarouters. Gives the router hops between two
 * nodes and the latency of a miss served by a node. */
#ifndef RC_TOPOLOGY_H
#define RC_TOPOLOGY_H

#include <stdint.h>

typedef struct {
    int nodes, cpus_per_node, nodes_per_router;
    double local_ns;      /* a miss served by the CPU's own node */
    double remote_factor; /* nearest remote node : local */
    double hop_ns;        /* each router hop past the first */
    double clock_hz;
    double intervention_ns; /* a line dirty in another cache of the same
                             * node, within a stream of them; 0: as a
                             * local miss */
    double intervention_line_ns; /* the same, for the first line of an
                                  * access, which no stream hides; 0: as
                                  * intervention_ns */
} topology;

int topo_node_of_cpu(const topology *t, int cpu);
/* Routers in one hypercube; beyond, cubes are joined by metarouters. */
#define TOPO_CUBE_ROUTERS 8

/* Routers between the nodes: 0 for the same node, 1 through a shared
 * router, 1 + the hypercube distance between different routers of one
 * cube, and 2 more through a metarouter to another cube. */
int topo_hops(const topology *t, int node_a, int node_b);
/* Cycles of a miss by a CPU on node `from` to memory on node `home`. */
uint64_t topo_miss_cycles(const topology *t, int from, int home);
/* Cycles of a miss by a CPU on node `from` to a line whose home is `home`
 * and which a cache on node `owner` holds dirty (three legs); `first`: the
 * first line of an access. */
uint64_t topo_dirty_cycles(const topology *t, int from, int home, int owner, int first);

#endif
