/* bandwidth.c - the per-vCPU mean-field estimate of memory queueing (see
 * bandwidth.h). Everything here is the calling vCPU's own state. */
#include "bandwidth.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

int bw_init(bw_state *s, int nodes)
{
    s->start = 0;
    s->count = calloc((size_t)nodes, sizeof *s->count);
    s->wait = calloc((size_t)nodes, sizeof *s->wait);
    return s->count && s->wait ? 0 : -1;
}

void bw_free(bw_state *s)
{
    free(s->count);
    free(s->wait);
    s->count = NULL;
    s->wait = NULL;
}

/* The waits of the window that just ended, from its fetch counts. */
static void estimate(bw_state *s, const bw_params *p)
{
    double service = (double)p->line_bytes / p->bytes_per_cycle, total = 0;
    for (int k = 0; k < p->nodes; k++)
        total += (double)s->count[k];
    for (int k = 0; k < p->nodes; k++) {
        double mine = p->concentrated ? (double)s->count[k] : total / p->nodes;
        double rho = (double)p->vcpus * mine * service / (double)p->window;
        rho = rho < 0.95 ? rho : 0.95;
        double w = service * rho / (2.0 * (1.0 - rho));
        /* rounded once here, not at every fetch; the machine config's
         * ranges keep a wait far below the bound, which keeps the
         * conversion defined whatever a caller passes */
        s->wait[k] = w < 1e15 ? (uint64_t)llround(w) : (uint64_t)1e15;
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
            memset(s->wait, 0, (size_t)p->nodes * sizeof *s->wait);
        memset(s->count, 0, (size_t)p->nodes * sizeof *s->count);
        s->start = now - now % p->window;
    }
    s->count[node]++;
    return s->wait[node];
}
