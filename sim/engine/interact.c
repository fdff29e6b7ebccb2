/* interact.c - boards and locks, with mailboxes (mailbox.c) every way
 * one vCPU affects another, and the stamps and sets the three share
 * (interact.h). Each interaction carries its time stamp (clock, vCPU, sequence);
 * readers see exactly what order_visible allows, sorted by stamp, so the
 * outcome depends on virtual time only (see order.c). Natively the stamps
 * are kept but every interaction is visible at once. */
#include "interact.h"
#include "grow.h"

#include <assert.h>
#include <stdlib.h>
#include <string.h>

stamp stamp_now(vcpu *v)
{
    stamp s = {0, -1, 0};
    if (v) {
        s.t = v->m->simulated ? atomic_load(&v->clock) : 0;
        s.from = v->id;
        s.seq = v->seq++;
    }
    return s;
}

int stamp_less(const stamp *a, const stamp *b)
{
    if (a->t != b->t)
        return a->t < b->t;
    if (a->from != b->from)
        return a->from < b->from;
    return a->seq < b->seq;
}

/* The reader's view: whether a stamp is visible to the calling vCPU now. */
int stamp_visible(const vcpu *r, uint64_t t, int from)
{
    if (!r)
        return 1;
    return order_visible(r->m, t, from, atomic_load(&r->clock), r->id);
}

void vcpu_charge(vcpu *v, uint64_t cycles)
{
    if (!v || !v->m->simulated)
        return;
    /* a lock or a message is a synchronisation, whatever it costs: the CPU
     * waits for the loads and stores before it (the R10000's SYNC, x86's
     * locked instructions), so no line after it hides under work before it */
    v->work_ahead = 0;
    if (cycles)
        clock_advance(v, cycles);
}



static int int_cmp(const void *a, const void *b)
{
    int x = *(const int *)a, y = *(const int *)b;
    return (x > y) - (x < y);
}

int set_declare(vcpu_set *s, const int *ids, int n)
{
    if (n < 1 || n > SIM_MAX_VCPUS)
        return -1;
    for (int i = 0; i < n; i++)
        if (ids[i] < 0 || ids[i] >= SIM_MAX_VCPUS)
            return -1;
    int *copy = malloc((size_t)n * sizeof *copy);
    if (!copy)
        return -1;
    memcpy(copy, ids, (size_t)n * sizeof *copy);
    qsort(copy, (size_t)n, sizeof *copy, int_cmp);
    int k = 0;
    for (int i = 0; i < n; i++)
        if (k == 0 || copy[k - 1] != copy[i])
            copy[k++] = copy[i];
    free(s->ids);
    s->ids = copy;
    s->n = k;
    return 0;
}

int set_has(const vcpu_set *s, int id)
{
    return s->n == 0 || bsearch(&id, s->ids, (size_t)s->n, sizeof id, int_cmp) != NULL;
}

/* A simulated v may use the object only if it is in s. */
void set_check_member(vcpu *v, const vcpu_set *s, const char *what)
{
    if (v && v->m->simulated && !set_has(s, v->id))
        order_refuse(v, "vCPU %d used a %s that it was not declared to use", v->id, what);
}

/* ---- boards ---- */

typedef struct {
    stamp at;
    unsigned char *data;
} version;

struct sim_board {
    pthread_mutex_t mu;
    size_t bytes;
    version *ver; /* sorted by stamp */
    int nver, capver;
    uint64_t dropped; /* versions pruned, for the version numbers */
    vcpu_set writers;
};

sim_board *sim_board_new(size_t bytes)
{
    sim_board *b = calloc(1, sizeof *b);
    if (b) {
        pthread_mutex_init(&b->mu, NULL);
        b->bytes = bytes;
    }
    return b;
}

void sim_board_free(sim_board *b)
{
    if (!b)
        return;
    for (int i = 0; i < b->nver; i++)
        free(b->ver[i].data);
    free(b->ver);
    free(b->writers.ids);
    pthread_mutex_destroy(&b->mu);
    free(b);
}

int sim_board_writers(sim_board *b, const int *ids, int n)
{
    return set_declare(&b->writers, ids, n);
}

void sim_board_write(sim_board *b, const void *data)
{
    vcpu *v = sim_self();
    set_check_member(v, &b->writers, "board");
    version nv = {stamp_now(v), malloc(b->bytes)};
    if (!nv.data)
        abort();
    memcpy(nv.data, data, b->bytes);
    pthread_mutex_lock(&b->mu);
    if (!v || !v->m->simulated) { /* natively only the latest counts */
        for (int i = 0; i < b->nver; i++)
            free(b->ver[i].data);
        b->dropped += (uint64_t)b->nver;
        b->nver = 0;
    }
    RC_GROW_OR_ABORT(b->ver, b->nver, b->capver, 8);
    int i = b->nver++;
    while (i > 0 && stamp_less(&nv.at, &b->ver[i - 1].at)) {
        b->ver[i] = b->ver[i - 1];
        i--;
    }
    b->ver[i] = nv;
    pthread_mutex_unlock(&b->mu);
}

uint64_t sim_board_read(sim_board *b, void *data)
{
    vcpu *v = sim_self();
    if (v && v->m->simulated)
        order_wait_among(v, b->writers.ids, b->writers.n);
    pthread_mutex_lock(&b->mu);
    int found = -1;
    for (int i = b->nver - 1; i >= 0 && found < 0; i--)
        if (stamp_visible(v, b->ver[i].at.t, b->ver[i].at.from))
            found = i;
    uint64_t version_no = 0;
    if (found >= 0) {
        memcpy(data, b->ver[found].data, b->bytes);
        version_no = b->dropped + (uint64_t)found + 1;
    }
    /* Versions older than one every vCPU can already see are dead. */
    if (v && v->m->simulated && b->nver > 4) {
        uint64_t lo = order_seen_by_all(v->m);
        int keep_from = 0;
        for (int i = 0; i < b->nver; i++)
            if (b->ver[i].at.t < lo || b->ver[i].at.from < 0)
                keep_from = i;
        for (int i = 0; i < keep_from; i++)
            free(b->ver[i].data);
        memmove(b->ver, b->ver + keep_from, (size_t)(b->nver - keep_from) * sizeof *b->ver);
        b->nver -= keep_from;
        b->dropped += (uint64_t)keep_from;
    }
    pthread_mutex_unlock(&b->mu);
    return version_no;
}

/* ---- locks ---- */

struct sim_lock {
    pthread_mutex_t native;
    int holder;
    uint64_t released_at; /* clock of the last release (simulated) */
    vcpu **queue; /* requests waiting, in (time, id) order */
    int nq, capq;
};

sim_lock *sim_lock_new(void)
{
    sim_lock *l = calloc(1, sizeof *l);
    if (l) {
        pthread_mutex_init(&l->native, NULL);
        l->holder = -1;
    }
    return l;
}

void sim_lock_free(sim_lock *l)
{
    if (!l)
        return;
    pthread_mutex_destroy(&l->native);
    free(l->queue);
    free(l);
}

void sim_lock_acquire(sim_lock *l)
{
    vcpu *v = sim_self();
    if (!v || !v->m->simulated) {
        pthread_mutex_lock(&l->native);
        if (v)
            v->st->lock_acquires++;
        return;
    }
    sim_machine *m = v->m;
    order_wait_exact(v);
    pthread_mutex_lock(&m->lock);
    if (l->holder < 0) {
        /* Free now, but maybe released later in virtual time than this
         * request (the holder ran ahead): then it is granted at release. */
        uint64_t c = atomic_load(&v->clock);
        if (l->released_at > c) {
            v->idle_cycles += l->released_at - c;
            atomic_store(&v->clock, l->released_at);
        }
        l->holder = v->id;
    } else {
        RC_GROW_OR_ABORT(l->queue, l->nq, l->capq, 8);
        /* requests arrive here in (time, id) order: each waited for it */
        l->queue[l->nq++] = v;
        order_set_state(m, v, V_WAIT_LOCK);
        v->waiting_for = l->holder;
        order_park(v);
    }
    host_unlock(m);
    v->locks_held++;
    v->st->lock_acquires++;
    vcpu_charge(v, m->cfg.lock_cycles);
}

void sim_lock_release(sim_lock *l)
{
    vcpu *v = sim_self();
    if (!v || !v->m->simulated) {
        pthread_mutex_unlock(&l->native);
        return;
    }
    sim_machine *m = v->m;
    pthread_mutex_lock(&m->lock);
    v->locks_held--;
    l->released_at = atomic_load(&v->clock);
    if (l->nq > 0) {
        vcpu *next = l->queue[0];
        memmove(l->queue, l->queue + 1, (size_t)(l->nq - 1) * sizeof *l->queue);
        l->nq--;
        /* granted when released: the wait is idle time */
        uint64_t now = atomic_load(&v->clock), c = atomic_load(&next->clock);
        if (now > c) {
            next->idle_cycles += now - c;
            order_set_clock(m, next, now);
        }
        l->holder = next->id;
        order_set_state(m, next, V_READY);
        order_schedule(m);
    } else {
        l->holder = -1;
    }
    host_unlock(m);
}
