/* order.c - keeping interactions in virtual-time order, deterministically.
 *
 * The rule (conservative synchronisation): a vCPU at a blocking
 * interaction at clock t may go on only when no other vCPU can still make
 * an interaction it should see. Clocks only grow, so in exact mode that is
 * "every other vCPU is later than (t, id)"; in quantum mode it is "every
 * other vCPU has reached the start of t's window", and interactions become
 * visible only from the next window on. Non-blocking interactions (posts,
 * board writes, lock releases) never wait: they carry their time stamp and
 * readers sort by it. What a vCPU sees therefore depends only on virtual
 * times and ids, never on how the host scheduled the threads.
 *
 * At most host_threads vCPUs hold a token (run on the host) at once. A
 * vCPU that must wait gives its token to the waiting or ready vCPU with
 * the smallest (clock, id), which can always go on: no deadlock, except
 * on locks that are never released, which is reported. */
#include "sim_internal.h"

#include <assert.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

static uint64_t window_start(const sim_machine *m, uint64_t t)
{
    return t - t % m->cfg.quantum;
}

static int key_less(uint64_t ta, int ia, uint64_t tb, int ib)
{
    return ta < tb || (ta == tb && ia < ib);
}

int order_visible(const sim_machine *m, uint64_t t, int from, uint64_t rt, int reader)
{
    if (!m || !m->simulated || reader < 0 || from < 0)
        return 1;
    if (m->cfg.sync == SIM_QUANTUM)
        return t / m->cfg.quantum < rt / m->cfg.quantum;
    return key_less(t, from, rt, reader);
}

/* ---- the scheduler's state ----
 *
 * Every vCPU not done is in m->running (it holds a token) or parked in
 * one heap by kind (ready, waiting in window order, waiting in exact
 * order, waiting for a lock), each by (clock, id). A parked vCPU's clock
 * does not move, except at a lock's grant (order_set_clock). Running
 * vCPUs are at most the host threads, so "the smallest clock of the
 * others" is the heaps' tops and a short scan: each scheduling step costs
 * O(log P), not O(P) per vCPU considered. */

int order_init(sim_machine *m)
{
    m->running = calloc((size_t)m->n, sizeof *m->running);
    m->summary_running = calloc((size_t)m->n, sizeof *m->summary_running);
    int bad = !m->running || !m->summary_running;
    for (int k = 0; k < PARK_KINDS; k++)
        bad |= vheap_init(&m->parked[k], m->n) != 0;
    if (bad) {
        order_free(m);
        return -1;
    }
    atomic_init(&m->summary_seq, 0);
    atomic_init(&m->summary_nrunning, 0);
    for (int i = 0; i < m->n; i++) {
        vcpu *v = &m->v[i];
        v->park = PARK_READY;
        v->watching = -1;
        v->watch_pos = -1;
        vheap_init_watchers(&v->watchers);
        atomic_init(&v->poke_at, UINT64_MAX);
        vheap_push(&m->parked[PARK_READY], v);
    }
    atomic_init(&m->parked_min_clock, 0);
    atomic_init(&m->parked_min_id, 0);
    return 0;
}

void order_free(sim_machine *m)
{
    for (int k = 0; k < PARK_KINDS; k++)
        vheap_free(&m->parked[k]);
    for (int i = 0; m->v && i < m->n; i++)
        vheap_free(&m->v[i].watchers);
    free(m->running);
    free(m->summary_running);
    m->running = NULL;
    m->summary_running = NULL;
}

static uint64_t clock_of(const vcpu *v) { return atomic_load(&v->clock); }

/* The smaller of two (clock, id) keys into (*c, *id); a NULL vCPU is none. */
static void key_min(const vcpu *v, uint64_t *c, int *id)
{
    if (!v)
        return;
    uint64_t vc = clock_of(v);
    if (key_less(vc, v->id, *c, *id))
        *c = vc, *id = v->id;
}

/* Under m->lock: republishes what running vCPUs read without it. */
static void publish(sim_machine *m)
{
    uint64_t c = UINT64_MAX;
    int id = INT32_MAX;
    for (int k = 0; k < PARK_KINDS; k++)
        key_min(vheap_top(&m->parked[k]), &c, &id);
    uint64_t s = atomic_load_explicit(&m->summary_seq, memory_order_relaxed);
    atomic_store_explicit(&m->summary_seq, s + 1, memory_order_relaxed);
    atomic_thread_fence(memory_order_release);
    atomic_store_explicit(&m->parked_min_clock, c, memory_order_relaxed);
    atomic_store_explicit(&m->parked_min_id, id, memory_order_relaxed);
    for (int k = 0; k < m->nrunning; k++)
        atomic_store_explicit(&m->summary_running[k], m->running[k]->id, memory_order_relaxed);
    atomic_store_explicit(&m->summary_nrunning, m->nrunning, memory_order_relaxed);
    atomic_store_explicit(&m->summary_seq, s + 2, memory_order_release);
}

static int park_kind(const sim_machine *m, const vcpu *v, int state)
{
    switch (state) {
    case V_READY:
        return PARK_READY;
    case V_WAIT_ORDER:
        return m->cfg.sync == SIM_EXACT || v->wait_exact ? PARK_EXACT : PARK_QUANTUM;
    case V_WAIT_LOCK:
        return PARK_LOCK;
    case V_WAIT_SET:
        return PARK_SET;
    default:
        return -1;
    }
}

static void release_watchers(sim_machine *m, vcpu *s);

void order_set_state(sim_machine *m, vcpu *v, int state)
{
    assert(v->state != state);
    if (v->state == V_WAIT_SET && v->watching >= 0) {
        vheap_remove(&m->v[v->watching].watchers, v);
        v->watching = -1;
    }
    if (v->park >= 0) {
        vheap_remove(&m->parked[v->park], v);
    } else if (v->state == V_RUNNING) {
        assert(m->running[v->heap_pos] == v);
        vcpu *last = m->running[--m->nrunning];
        m->running[v->heap_pos] = last;
        last->heap_pos = v->heap_pos;
    }
    v->park = park_kind(m, v, state);
    if (v->park >= 0) {
        vheap_push(&m->parked[v->park], v);
    } else if (state == V_RUNNING) {
        v->heap_pos = m->nrunning;
        m->running[m->nrunning++] = v;
    } else {
        assert(state == V_DONE);
        m->ndone++;
    }
    int was_running = v->state == V_RUNNING;
    v->state = state;
    publish(m);
    /* its clock stops here (or is at the end, done): the watchers it
     * passed while it ran may go on */
    if (was_running)
        release_watchers(m, v);
}

void order_set_clock(sim_machine *m, vcpu *v, uint64_t c)
{
    assert(v->park >= 0 && c >= clock_of(v));
    atomic_store(&v->clock, c);
    vheap_fix(&m->parked[v->park], v);
    publish(m);
    release_watchers(m, v);
}

/* The smallest (clock, id) of every vCPU but self (NULL: of all), read
 * without the lock: the published parked minimum and the running vCPUs'
 * clocks, retried while the lock's holder changes them. Clocks only
 * grow, so the answer is a lower bound that stays one. */
static void others_min(const sim_machine *m, const vcpu *self, uint64_t *c, int *id)
{
    for (int tries = 0; tries < 8; tries++) {
        uint64_t s = atomic_load_explicit(&m->summary_seq, memory_order_acquire);
        if (s & 1)
            continue;
        uint64_t bc = atomic_load_explicit(&m->parked_min_clock, memory_order_relaxed);
        int bi = atomic_load_explicit(&m->parked_min_id, memory_order_relaxed);
        int nr = atomic_load_explicit(&m->summary_nrunning, memory_order_relaxed);
        for (int k = 0; k < nr && k < m->n; k++) {
            int i = atomic_load_explicit(&m->summary_running[k], memory_order_relaxed);
            if (self && i == self->id)
                continue;
            uint64_t ci = clock_of(&m->v[i]);
            if (key_less(ci, i, bc, bi))
                bc = ci, bi = i;
        }
        atomic_thread_fence(memory_order_acquire);
        if (atomic_load_explicit(&m->summary_seq, memory_order_relaxed) == s) {
            *c = bc, *id = bi;
            return;
        }
    }
    /* the holder keeps changing them: every clock, as the slow way */
    uint64_t bc = UINT64_MAX;
    int bi = INT32_MAX;
    for (int i = 0; i < m->n; i++)
        if (!self || i != self->id) {
            uint64_t ci = clock_of(&m->v[i]);
            if (key_less(ci, i, bc, bi))
                bc = ci, bi = i;
        }
    *c = bc, *id = bi;
}

uint64_t order_min_clock(const sim_machine *m)
{
    uint64_t c;
    int id;
    others_min(m, NULL, &c, &id);
    return c;
}

uint64_t order_seen_by_all(const sim_machine *m)
{
    uint64_t lo = order_min_clock(m);
    /* in quantum mode a stamp is seen only from the next window on */
    return m->cfg.sync == SIM_QUANTUM && lo != UINT64_MAX ? window_start(m, lo) : lo;
}

/* Whether a vCPU at a blocking interaction at t may go on, given the
 * smallest (clock, id) of all the others. */
static int may_go_past(const sim_machine *m, const vcpu *v, uint64_t t, int exact, uint64_t oc,
                       int oid)
{
    return exact ? key_less(t, v->id, oc, oid) : oc >= window_start(m, t);
}

/* May the running v, at a blocking interaction at t, go on? Lock-free:
 * clocks only grow, so a yes stays a yes. */
static int may_go(const sim_machine *m, const vcpu *v, uint64_t t, int exact)
{
    uint64_t oc;
    int oid;
    others_min(m, v, &oc, &oid);
    return may_go_past(m, v, t, exact, oc, oid);
}

/* Under m->lock: the smallest (clock, id) of every vCPU but u, which is
 * the top of its heap. */
static void others_min_locked(const sim_machine *m, const vcpu *u, uint64_t *c, int *id)
{
    uint64_t bc = UINT64_MAX;
    int bi = INT32_MAX;
    for (int k = 0; k < PARK_KINDS; k++)
        key_min(k == u->park ? vheap_second(&m->parked[k]) : vheap_top(&m->parked[k]), &bc,
                &bi);
    for (int k = 0; k < m->nrunning; k++)
        key_min(m->running[k], &bc, &bi);
    *c = bc, *id = bi;
}

/* Under m->lock: the waiter at the top of heap kind, if it may go on.
 * Within one heap, if its smallest may not go, none may: something
 * (running or waiting for a lock) is earlier than it, hence than all. */
static vcpu *waiter_that_may_go(const sim_machine *m, int kind)
{
    vcpu *u = vheap_top(&m->parked[kind]);
    if (!u)
        return NULL;
    assert(u->wait_t == clock_of(u));
    uint64_t oc;
    int oid;
    others_min_locked(m, u, &oc, &oid);
    return may_go_past(m, u, u->wait_t, kind == PARK_EXACT, oc, oid) ? u : NULL;
}

/* ---- waits for a set of vCPUs (a mailbox's parties, a board's writers) ----
 *
 * Such a waiter u at (t, u) may go on once every member of its set but
 * itself is past it, by the rule above. It is parked in the PARK_SET heap
 * (so that the others count it, at t, as they count every vCPU) and in
 * the watchers heap of one member: the earliest when it was bound. Only
 * that member's clock can hold it, so only that member's moves are
 * looked at: when it stops running, when its clock is set, and while it
 * runs (its poke_at). Once that member is past, u binds to the next
 * earliest or, with all of them past, becomes ready. */

/* The earliest (clock, id) of ids but self, among the machine's vCPUs. */
static void set_min(const sim_machine *m, const vcpu *self, const int *ids, int n, uint64_t *c,
                    int *id)
{
    uint64_t bc = UINT64_MAX;
    int bi = INT32_MAX;
    for (int k = 0; k < n; k++)
        if (ids[k] != self->id && ids[k] >= 0 && ids[k] < m->n)
            key_min(&m->v[ids[k]], &bc, &bi);
    *c = bc, *id = bi;
}

/* Under m->lock: the parked set waiter u watches its earliest member, or
 * becomes ready if every one is past it. */
static void watch_or_release(sim_machine *m, vcpu *u)
{
    assert(u->state == V_WAIT_SET && u->watching < 0);
    uint64_t c;
    int id;
    set_min(m, u, u->wait_ids, u->wait_nids, &c, &id);
    if (may_go_past(m, u, u->wait_t, u->wait_exact, c, id)) {
        order_set_state(m, u, V_READY);
        return;
    }
    u->watching = id;
    vheap_push(&m->v[id].watchers, u);
}

/* Under m->lock: the watchers of s whose wait s's clock no longer holds.
 * The watchers heap is by (time, id): if s holds its earliest, it holds
 * them all. */
static void release_watchers(sim_machine *m, vcpu *s)
{
    vcpu *u;
    while ((u = vheap_top(&s->watchers)) &&
           may_go_past(m, u, u->wait_t, u->wait_exact, clock_of(s), s->id)) {
        vheap_remove(&s->watchers, u);
        u->watching = -1;
        watch_or_release(m, u);
    }
}

/* The clock at which running s may let a watcher go on (UINT64_MAX: none). */
static uint64_t watch_threshold(const sim_machine *m, const vcpu *s)
{
    const vcpu *u = vheap_top(&s->watchers);
    if (!u)
        return UINT64_MAX;
    return u->wait_exact ? u->wait_t : window_start(m, u->wait_t);
}

static void fail_v(sim_machine *m, const char *fmt, va_list ap)
{
    if (!m->failed)
        vsnprintf(m->result.error, sizeof m->result.error, fmt, ap);
    m->failed = 1;
    host_fail(m);
}

void order_fail(sim_machine *m, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    fail_v(m, fmt, ap);
    va_end(ap);
}

void order_sleep(vcpu *v)
{
    sim_machine *m = v->m;
    while (v->state != V_RUNNING && !m->failed) {
        host_leave(v);
        pthread_mutex_lock(&m->lock);
    }
}

void order_schedule(sim_machine *m)
{
    /* running clocks moved without the lock: their watchers first */
    for (int k = 0; k < m->nrunning && m->tokens_free > 0; k++)
        release_watchers(m, m->running[k]);
    while (m->tokens_free > 0 && !m->failed) {
        /* the ready and the waiters that may go on, smallest (clock, id) */
        vcpu *best = vheap_top(&m->parked[PARK_READY]);
        const int kinds[2] = {PARK_QUANTUM, PARK_EXACT};
        for (int k = 0; k < 2; k++) {
            vcpu *w = waiter_that_may_go(m, kinds[k]);
            if (w && (!best || key_less(clock_of(w), w->id, clock_of(best), best->id)))
                best = w;
        }
        if (!best)
            break;
        uint64_t bc = clock_of(best);
        order_set_state(m, best, V_RUNNING);
        atomic_store(&sim_last_grant, bc);
        m->tokens_free--;
        host_grant(m, best);
    }
    if (m->nrunning == 0 && m->ndone < m->n && !m->failed) {
        for (int i = 0; i < m->n; i++)
            if (m->v[i].state == V_WAIT_LOCK) {
                order_fail(m, "vCPU %d is blocked forever: it waits for a lock that vCPU %d "
                              "holds and will never release",
                           i, m->v[i].waiting_for);
                return;
            }
        order_fail(m, "no vCPU can run (engine bug)");
        return;
    }
    /* With a token free, a running vCPU whose clock passes the earliest
     * waiting time may let that waiter go on: it pokes the scheduler. */
    uint64_t th = UINT64_MAX;
    if (m->tokens_free > 0) {
        const vcpu *x = vheap_top(&m->parked[PARK_EXACT]), *q = vheap_top(&m->parked[PARK_QUANTUM]);
        if (x)
            th = x->wait_t;
        if (q && window_start(m, q->wait_t) < th)
            th = window_start(m, q->wait_t);
    }
    for (int k = 0; k < m->nrunning; k++) {
        vcpu *r = m->running[k];
        uint64_t w = m->tokens_free > 0 ? watch_threshold(m, r) : UINT64_MAX;
        atomic_store(&r->poke_at, w < th ? w : th);
    }
}

void order_park(vcpu *v)
{
    sim_machine *m = v->m;
    m->tokens_free++;
    order_schedule(m);
    order_sleep(v);
    if (m->failed) {
        host_unlock(m);
        longjmp(v->abort_to, 1);
    }
}

void order_refuse(vcpu *v, const char *fmt, ...)
{
    sim_machine *m = v->m;
    va_list ap;
    va_start(ap, fmt);
    pthread_mutex_lock(&m->lock);
    fail_v(m, fmt, ap);
    host_unlock(m);
    va_end(ap);
    longjmp(v->abort_to, 1);
}

/* What every blocking interaction checks first (simulated runs). */
static void may_block(vcpu *v)
{
    if (v->m->failed)
        longjmp(v->abort_to, 1);
    if (v->locks_held)
        order_refuse(v, "vCPU %d made a blocking interaction while holding a lock", v->id);
}

/* Blocks v at its clock until the others may no longer make an
 * interaction it must see: all of them (ids NULL), or the n of ids, for
 * an object only they change (V_WAIT_SET, watched through one of them). */
static void wait_for(vcpu *v, int exact, const int *ids, int n)
{
    sim_machine *m = v->m;
    if (!m->simulated)
        return;
    may_block(v);
    uint64_t t = atomic_load(&v->clock), c;
    int id;
    if (ids)
        set_min(m, v, ids, n, &c, &id);
    if (ids ? may_go_past(m, v, t, exact, c, id) : may_go(m, v, t, exact))
        return;
    pthread_mutex_lock(&m->lock);
    v->wait_t = t;
    v->wait_exact = exact;
    v->wait_ids = ids;
    v->wait_nids = n;
    order_set_state(m, v, ids ? V_WAIT_SET : V_WAIT_ORDER);
    if (ids)
        watch_or_release(m, v);
    order_park(v);
    host_unlock(m);
}

void order_wait(vcpu *v) { wait_for(v, v->m->cfg.sync == SIM_EXACT, NULL, 0); }

void order_wait_exact(vcpu *v) { wait_for(v, 1, NULL, 0); }

void order_wait_among(vcpu *v, const int *ids, int n)
{
    wait_for(v, v->m->cfg.sync == SIM_EXACT, n > 0 ? ids : NULL, n);
}
