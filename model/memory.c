/* memory.c - caches, page homes and migration for the Origin model.
 *
 * Every vCPU's state here (its L2, its CPU, its random stream, its
 * counters) is touched only by that vCPU's own thread, so the model adds
 * no ordering of its own: results stay deterministic.
 *
 * Page homes: round_robin spreads pages over the nodes by page number;
 * pinned puts an allocation on its owner's node (dplace), or round robin
 * where no owner is known; first_touch is IRIX's default with the render
 * cache's single-threaded set-up: the thread that allocates and clears the
 * tiles first touches every page, so all of them live on CPU 0's node.
 * Message buffers are written by their sender and live on its node. */
#include "memory.h"

#include <stdlib.h>
#include <string.h>

#include "rng.h"

struct mem_model {
    mem_params p;
    int vcpus;
    cache *l2;
    int *cpu;   /* the physical CPU each vCPU runs on now */
    rng *mig;   /* each vCPU's migration stream */
    mem_stats *st;
};

mem_model *mem_model_new(const mem_params *p, int vcpus)
{
    mem_model *m = calloc(1, sizeof *m);
    if (!m)
        return NULL;
    m->p = *p;
    m->vcpus = vcpus;
    m->l2 = calloc((size_t)vcpus, sizeof *m->l2);
    m->cpu = calloc((size_t)vcpus, sizeof *m->cpu);
    m->mig = calloc((size_t)vcpus, sizeof *m->mig);
    m->st = calloc((size_t)vcpus, sizeof *m->st);
    if (!m->l2 || !m->cpu || !m->mig || !m->st) {
        mem_model_free(m);
        return NULL;
    }
    for (int v = 0; v < vcpus; v++) {
        if (cache_init(&m->l2[v], p->l2_bytes, p->l2_ways, p->line_bytes)) {
            mem_model_free(m);
            return NULL;
        }
        m->cpu[v] = v % p->cpus; /* vCPU v starts on CPU v, as dplace would put it */
        m->mig[v].state = p->seed * 0x9E3779B97F4A7C15ULL + (uint64_t)v * 7919 + 1;
    }
    return m;
}

void mem_model_free(mem_model *m)
{
    if (!m)
        return;
    for (int v = 0; m->l2 && v < m->vcpus; v++)
        cache_free(&m->l2[v]);
    free(m->l2);
    free(m->cpu);
    free(m->mig);
    free(m->st);
    free(m);
}

int mem_home(const mem_model *m, uint64_t vaddr, int owner)
{
    int nodes = m->p.topo.nodes;
    if (m->p.placement == PLACE_FIRST_TOUCH)
        return 0;
    if (m->p.placement == PLACE_PINNED && owner >= 0)
        return topo_node_of_cpu(&m->p.topo, owner % m->p.cpus);
    /* round robin, and pinned memory whose owner is not known */
    return (int)((vaddr / m->p.page_bytes) % (uint64_t)nodes);
}

static uint64_t access(void *state, int vcpu, uint64_t vaddr, uint64_t bytes, int write,
                       int owner, int home)
{
    mem_model *m = state;
    cache *c = &m->l2[vcpu];
    mem_stats *st = &m->st[vcpu];
    int here = topo_node_of_cpu(&m->p.topo, m->cpu[vcpu]);
    uint64_t shift = c->line_shift, cycles = 0;
    uint64_t first = vaddr >> shift, last = (vaddr + bytes - 1) >> shift;
    for (uint64_t line = first; line <= last; line++) {
        cache_result r = cache_access(c, line << shift, write);
        if (r.hit) {
            st->l2_hits++;
            cycles += m->p.l2_hit_cycles;
            continue;
        }
        int at = home >= 0 ? home : mem_home(m, line << shift, owner);
        int hops = topo_hops(&m->p.topo, here, at);
        if (hops == 0)
            st->local_misses++;
        else
            st->remote_misses[hops > 4 ? 3 : hops - 1]++;
        cycles += topo_miss_cycles(&m->p.topo, here, at);
    }
    return cycles;
}

static void syscall_point(void *state, int vcpu)
{
    mem_model *m = state;
    if (!m->p.migration || m->p.cpus < 2)
        return;
    if (rng_uniform(&m->mig[vcpu]) >= m->p.migrate_probability)
        return;
    /* another CPU, uniformly; the cache left behind is lost */
    int to = (int)(rng_next(&m->mig[vcpu]) % (uint64_t)(m->p.cpus - 1));
    m->cpu[vcpu] = to >= m->cpu[vcpu] ? to + 1 : to;
    cache_flush(&m->l2[vcpu]);
    m->st[vcpu].migrations++;
}

static int node_of(void *state, int vcpu)
{
    mem_model *m = state;
    return topo_node_of_cpu(&m->p.topo, m->cpu[vcpu]);
}

sim_memory_model mem_model_hooks(mem_model *m)
{
    sim_memory_model h = {m, access, syscall_point, node_of};
    return h;
}

const mem_stats *mem_model_stats(const mem_model *m, int vcpu) { return &m->st[vcpu]; }
