/* vheap.c - parked vCPUs by (clock, id), smallest first: a binary heap
 * with each vCPU's position kept in it, so that a vCPU leaves or moves in
 * O(log P). The scheduler keeps one heap per kind of parked vCPU (see
 * order.c), and one per vCPU of the vCPUs that watch its clock; only
 * it changes them, under the machine's lock. A parked
 * vCPU's clock does not change except through vheap_fix. */
#include "sim_internal.h"
#include "grow.h"

#include <assert.h>
#include <stdlib.h>

static int key_less(const vcpu *a, const vcpu *b)
{
    uint64_t ca = atomic_load_explicit(&a->clock, memory_order_relaxed);
    uint64_t cb = atomic_load_explicit(&b->clock, memory_order_relaxed);
    return ca < cb || (ca == cb && a->id < b->id);
}

static int *pos_of(const vheap *h, vcpu *v) { return h->watchers ? &v->watch_pos : &v->heap_pos; }

static void put(vheap *h, int i, vcpu *v)
{
    h->at[i] = v;
    *pos_of(h, v) = i;
}

static void sift_up(vheap *h, int i)
{
    vcpu *v = h->at[i];
    while (i > 0 && key_less(v, h->at[(i - 1) / 2])) {
        put(h, i, h->at[(i - 1) / 2]);
        i = (i - 1) / 2;
    }
    put(h, i, v);
}

static void sift_down(vheap *h, int i)
{
    vcpu *v = h->at[i];
    for (;;) {
        int c = 2 * i + 1;
        if (c >= h->n)
            break;
        if (c + 1 < h->n && key_less(h->at[c + 1], h->at[c]))
            c++;
        if (!key_less(h->at[c], v))
            break;
        put(h, i, h->at[c]);
        i = c;
    }
    put(h, i, v);
}

int vheap_init(vheap *h, int cap)
{
    h->at = calloc((size_t)(cap > 0 ? cap : 1), sizeof *h->at);
    h->n = 0;
    h->cap = cap;
    h->watchers = 0;
    return h->at ? 0 : -1;
}

void vheap_init_watchers(vheap *h) { *h = (vheap){NULL, 0, 0, 1}; }

void vheap_free(vheap *h)
{
    free(h->at);
    h->at = NULL;
    h->n = h->cap = 0;
}

void vheap_push(vheap *h, vcpu *v)
{
    if (h->watchers)
        RC_GROW_OR_ABORT(h->at, h->n, h->cap, 4);
    assert(h->n < h->cap);
    put(h, h->n++, v);
    sift_up(h, h->n - 1);
}

void vheap_remove(vheap *h, vcpu *v)
{
    int i = *pos_of(h, v);
    assert(i >= 0 && i < h->n && h->at[i] == v);
    vcpu *last = h->at[--h->n];
    *pos_of(h, v) = -1;
    if (last == v)
        return;
    put(h, i, last);
    sift_up(h, i);
    sift_down(h, *pos_of(h, last));
}

void vheap_fix(vheap *h, vcpu *v)
{
    assert(*pos_of(h, v) >= 0 && *pos_of(h, v) < h->n && h->at[*pos_of(h, v)] == v);
    sift_up(h, *pos_of(h, v));
    sift_down(h, *pos_of(h, v));
}

vcpu *vheap_top(const vheap *h) { return h->n ? h->at[0] : NULL; }

vcpu *vheap_second(const vheap *h)
{
    if (h->n < 2)
        return NULL;
    if (h->n == 2)
        return h->at[1];
    return key_less(h->at[2], h->at[1]) ? h->at[2] : h->at[1];
}
