/* bandwidth.c - the per-vCPU mean-field estimate of memory queueing (see
 * bandwidth.h). Everything here is the calling vCPU's own state. */
#include "bandwidth.h"

#include <assert.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

int bw_init(bw_state *s, int nodes)
{
    *s = (bw_state){0};
    s->count = calloc((size_t)nodes, sizeof *s->count);
    s->wait = calloc((size_t)nodes, sizeof *s->wait);
    s->fetched = calloc((size_t)nodes, sizeof *s->fetched);
    s->waiting = calloc((size_t)nodes, sizeof *s->waiting);
    return s->count && s->wait && s->fetched && s->waiting ? 0 : -1;
}

void bw_free(bw_state *s)
{
    free(s->count);
    free(s->wait);
    free(s->fetched);
    free(s->waiting);
    *s = (bw_state){0};
}

/* The M/D/1 wait of a node that mine of this vCPU's fetches went to, in
 * cycles: rounded once here, not at every fetch; the machine config's
 * ranges keep a wait far below the bound, which keeps the conversion
 * defined whatever a caller passes. */
static uint64_t wait_of(const bw_params *p, double mine)
{
    double service = (double)p->line_bytes / p->bytes_per_cycle;
    double rho = (double)p->vcpus * mine * service / (double)p->window;
    rho = rho < 0.95 ? rho : 0.95;
    double w = service * rho / (2.0 * (1.0 - rho));
    return w < 1e15 ? (uint64_t)llround(w) : (uint64_t)1e15;
}

/* No waits: the nodes that had one lose it. */
static void clear_waits(bw_state *s)
{
    for (int i = 0; i < s->nwaiting; i++)
        s->wait[s->waiting[i]] = 0;
    s->nwaiting = 0;
    s->even_wait = 0;
}

/* The waits of the window that just ended, from its fetch counts. A node
 * not fetched from has no wait when the load is concentrated (its rho is
 * 0); spread, every node has the wait of the mean count. */
static void estimate(bw_state *s, const bw_params *p)
{
    clear_waits(s);
    uint64_t total = 0;
    for (int i = 0; i < s->nfetched; i++)
        total += s->count[s->fetched[i]];
    if (!p->concentrated) {
        s->even_wait = wait_of(p, (double)total / p->nodes);
        return;
    }
    for (int i = 0; i < s->nfetched; i++) {
        int k = s->fetched[i];
        s->wait[k] = wait_of(p, (double)s->count[k]);
        s->waiting[s->nwaiting++] = k;
    }
}

uint64_t bw_fetch(bw_state *s, const bw_params *p, int node, uint64_t now)
{
    if (p->window == 0 || !(p->bytes_per_cycle > 0))
        return 0;
    if (now >= s->start + p->window) {
        if (now < s->start + 2 * p->window)
            estimate(s, p);
        else /* a window without fetches went by */
            clear_waits(s);
        for (int i = 0; i < s->nfetched; i++)
            s->count[s->fetched[i]] = 0;
        s->nfetched = 0;
        s->start = now - now % p->window;
    }
    assert(node >= 0 && node < p->nodes);
    if (s->count[node]++ == 0)
        s->fetched[s->nfetched++] = node;
    return p->concentrated ? s->wait[node] : s->even_wait;
}
