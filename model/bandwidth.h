/* bandwidth.h - queueing at a node's memory, estimated per vCPU.
 *
 * Contention is an effect between vCPUs, and letting each vCPU see the
 * others' accesses as the host happens to run them would make results
 * depend on host timing. So each vCPU estimates it alone (a mean-field
 * estimate): from its own line fetches in its last window of virtual time,
 * it assumes every vCPU of the run loads memory as it does. With
 * first-touch placement all of them hammer the same node(s) it does; with
 * round robin or pinned pages the load spreads evenly over the nodes. A
 * node's utilisation rho gives an M/D/1 wait of rho / (2 (1 - rho))
 * service times per fetch (rho capped at 0.95). */
#ifndef RC_BANDWIDTH_H
#define RC_BANDWIDTH_H

#include <stdint.h>

typedef struct {
    double bytes_per_cycle; /* a node's memory bandwidth */
    uint64_t line_bytes;
    uint64_t window;        /* cycles of the estimate's window; 0: no contention */
    int vcpus, nodes;
    int concentrated;       /* 1: every vCPU's pages sit where this one's do */
} bw_params;

/* A window's work is over the nodes it fetched from, not over all of them
 * (a 512-CPU Origin has 128 nodes, and a vCPU fetches from a few). */
typedef struct {
    uint64_t start;     /* the current window, aligned to multiples of window */
    uint64_t *count;    /* lines fetched from each node in it */
    int *fetched;       /* those nodes, nfetched of them, in first-fetch order */
    int nfetched;
    /* cycles of wait per fetch, from the last window: concentrated, each
     * node's in wait (nonzero only for the nwaiting nodes in waiting, the
     * last window's fetched); spread, every node's is even_wait */
    uint64_t *wait;
    int *waiting;
    int nwaiting;
    uint64_t even_wait;
} bw_state;

int bw_init(bw_state *s, int nodes);
void bw_free(bw_state *s);
/* A fetch from node's memory at virtual time now: its queueing cycles. */
uint64_t bw_fetch(bw_state *s, const bw_params *p, int node, uint64_t now);

#endif
