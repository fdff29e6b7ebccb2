/* msgpool.c - each vCPU's message buffers, kept for reuse.
 *
 * A message is allocated by its sender and released by its receiver.
 * With malloc and free that is a free of another thread's chunk: glibc
 * takes the sender's arena lock and writes the chunk's neighbours, lines
 * the sender keeps dirty, and the arena grows and shrinks as the two
 * threads' frees and mallocs interleave. On this host that doubled the
 * native cost of add_points with two renderers (410 against 225 ns a
 * point, 128x128 teapot turning, 32x32 tiles, dynamic; measured with the
 * free left out). That is the allocator's cost, not the render cache's,
 * and no memory model can know it.
 *
 * So a buffer stays its sender's: a receiver gives it back by one atomic
 * push onto the sender's returned list, and the sender reuses it. That is
 * what the memory model charges for a free elsewhere (interact.c,
 * free_elsewhere: one line taken from the sender's cache, and a lock's
 * worth of atomic work). Buffers come in power-of-two classes; only their
 * owner pops its lists (taking the returned ones all at once), so a push
 * races with nothing but other pushes and the take, and there is no ABA.
 * Every buffer is a malloc block, so free() is always a valid release: a
 * mailbox freed with messages in it, or a release outside any vCPU. */
#include "sim_internal.h"

#include <assert.h>
#include <stdlib.h>

enum {
    POOL_MIN_SHIFT = 6,  /* the smallest class holds 64 bytes */
    POOL_MAX_KEPT = 256, /* buffers a small class keeps; more go back to malloc */
    POOL_KEPT_BYTES = 1 << 20, /* and a large class, up to about a MB */
};

/* How many buffers class k keeps: a renderer's messages in flight at a
 * time (a tile's few points to each neighbour, a display batch or two),
 * with a megabyte's bound so that 511 vCPUs keep at most 511 MB. */
static int kept_max(int k)
{
    size_t bytes = (size_t)1 << (k + POOL_MIN_SHIFT);
    size_t n = POOL_KEPT_BYTES / bytes;
    return n > POOL_MAX_KEPT ? POOL_MAX_KEPT : n < 1 ? 1 : (int)n;
}

/* The class of room bytes: the smallest 2^(k + POOL_MIN_SHIFT) >= room,
 * or -1 past the largest class. */
static int class_of(size_t room)
{
    int k = 0;
    while (((size_t)1 << (k + POOL_MIN_SHIFT)) < room)
        if (++k >= MSGPOOL_CLASSES)
            return -1;
    return k;
}

static sim_msg *new_block(size_t room, int owner)
{
    sim_msg *m = malloc(sizeof *m + room);
    if (!m)
        abort(); /* a lost message would silently lose points */
    m->room = room;
    m->owner = owner;
    return m;
}

/* The owner files what others gave back into its class lists. */
static void take_returned(vcpu *v)
{
    sim_msg *m = atomic_exchange_explicit(&v->pool.returned, NULL, memory_order_acquire);
    while (m) {
        sim_msg *next = m->next;
        msgpool_keep(v, m);
        m = next;
    }
}

sim_msg *msgpool_get(vcpu *v, size_t room)
{
    int k = v ? class_of(room) : -1;
    if (k < 0)
        return new_block(room, -1);
    msgpool *p = &v->pool;
    if (!p->free[k])
        take_returned(v);
    sim_msg *m = p->free[k];
    if (!m)
        return new_block((size_t)1 << (k + POOL_MIN_SHIFT), v->id);
    p->free[k] = m->next;
    p->kept[k]--;
    assert(m->owner == v->id && m->room >= room);
    return m;
}

void msgpool_keep(vcpu *v, sim_msg *m)
{
    assert(m->owner == v->id);
    int k = class_of(m->room);
    msgpool *p = &v->pool;
    if (p->kept[k] >= kept_max(k)) {
        free(m);
        return;
    }
    m->next = p->free[k];
    p->free[k] = m;
    p->kept[k]++;
}

void msgpool_put(vcpu *v, sim_msg *m)
{
    if (m->owner < 0 || !v || m->owner >= v->m->n) {
        free(m);
        return;
    }
    if (m->owner == v->id) {
        msgpool_keep(v, m);
        return;
    }
    vcpu *o = &v->m->v[m->owner];
    sim_msg *head = atomic_load_explicit(&o->pool.returned, memory_order_relaxed);
    do
        m->next = head;
    while (!atomic_compare_exchange_weak_explicit(&o->pool.returned, &head, m,
                                                  memory_order_release, memory_order_relaxed));
}

void msgpool_free(vcpu *v)
{
    take_returned(v);
    for (int k = 0; k < MSGPOOL_CLASSES; k++) {
        for (sim_msg *m = v->pool.free[k], *next; m; m = next) {
            next = m->next;
            free(m);
        }
        v->pool.free[k] = NULL;
        v->pool.kept[k] = 0;
    }
}
