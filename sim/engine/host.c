/* host.c - the host threads that run vCPUs.
 *
 * Natively every vCPU is a host thread of its own: its time is the host's.
 *
 * Simulated, at most host_threads vCPUs hold a token at once (order.c), and
 * the others wait: a vCPU's waits are hand-offs, the token passed to the
 * vCPU earliest in virtual time, thousands of times a virtual second. With
 * a thread per vCPU each hand-off was a futex wake, a futex wait and two
 * kernel context switches, and that cost grew with the threads the kernel
 * kept (the largest share of a 511-renderer run's host time). So here the
 * vCPUs are fibers (fiber.c) and host_threads workers switch between them:
 * a vCPU that waits switches to its worker, which runs the vCPU granted
 * next, and a worker sleeps only when no granted vCPU is left to run. What
 * a vCPU computes and sees depends only on virtual times and ids (order.c),
 * never on which worker runs it when, so results are the same bit for bit
 * as with a thread per vCPU, at any host_threads. */
#define _GNU_SOURCE /* pthread_attr_setaffinity_np */
#include "sim_internal.h"

#include <assert.h>
#include <errno.h>
#include <sched.h>
#include <stdio.h>
#include <stdlib.h>

struct host_worker {
    sim_machine *m;
    fiber home;       /* the worker thread's own context */
    sem_t go;         /* posted when work is queued for an idle worker */
    pthread_t tid;
};

static _Thread_local host_worker *this_worker;

#ifndef HOST_SPINS
#define HOST_SPINS 64
#endif

/* The calling thread's worker. Not inlined: a fiber may leave one worker
 * and resume on another, and the thread-local's address must then be the
 * new thread's, not one the compiler kept from before the switch. */
static __attribute__((noipa)) host_worker *current_worker(void) { return this_worker; }

/* ---- the run queue (under m->lock) ---- */

static void queue_push(sim_machine *m, vcpu *v)
{
    assert(!v->queued && !v->active && !v->fiber_ended && m->runq_n < m->n);
    m->runq[(m->runq_head + m->runq_n) % m->n] = v;
    m->runq_n++;
    atomic_store_explicit(&m->runq_hint, m->runq_n, memory_order_relaxed);
    v->queued = 1;
}

static vcpu *queue_pop(sim_machine *m)
{
    if (m->runq_n == 0)
        return NULL;
    vcpu *v = m->runq[m->runq_head];
    m->runq_head = (m->runq_head + 1) % m->n;
    m->runq_n--;
    atomic_store_explicit(&m->runq_hint, m->runq_n, memory_order_relaxed);
    v->queued = 0;
    v->active = 1;
    return v;
}

void host_grant(sim_machine *m, vcpu *v)
{
    /* A vCPU granted while it runs is the caller, at a wait it need not
     * make after all: it goes on where it is. */
    if (m->simulated && !v->active)
        queue_push(m, v);
}

void host_fail(sim_machine *m)
{
    /* every vCPU that does not run wakes (or starts) and leaves */
    for (int i = 0; i < m->n; i++) {
        vcpu *v = &m->v[i];
        if (m->simulated && !v->queued && !v->active && !v->fiber_ended)
            queue_push(m, v);
    }
}

/* Idle workers one release of the lock wakes at the most; a worker that
 * runs looks at the queue again before it sleeps, so none is left out. */
#define HOST_MAX_WAKE 8

void host_unlock(sim_machine *m)
{
    /* as many idle workers as there is queued work for */
    host_worker *wake[HOST_MAX_WAKE];
    int n = 0;
    while (n < HOST_MAX_WAKE && n < m->runq_n && m->nidle > 0)
        wake[n++] = m->idle[--m->nidle];
    pthread_mutex_unlock(&m->lock);
    for (int i = 0; i < n; i++)
        sem_post(&wake[i]->go);
}

/* Under m->lock, from the vCPU v that leaves its worker w (for good, if
 * it ended): switches straight to the oldest queued vCPU if there is one,
 * else back to the worker, which then sleeps or finds work. */
static void leave(vcpu *v, host_worker *w, int for_good)
{
    sim_machine *m = v->m;
    v->active = 0;
    vcpu *next = queue_pop(m);
    host_unlock(m);
    sim_set_self(next);
    fiber *to = next ? &next->fib : &w->home;
    if (for_good)
        fiber_exit(&v->fib, to);
    fiber_switch(&v->fib, to);
}

void host_leave(vcpu *v)
{
    host_worker *w = current_worker();
    assert(w && v->active);
    leave(v, w, 0);
}

/* A simulated vCPU's whole life, on its own stack. */
static void vcpu_fiber(void *p)
{
    vcpu *v = p;
    sim_machine *m = v->m;
    vcpu_live(v);
    pthread_mutex_lock(&m->lock);
    v->fiber_ended = 1;
    if (++m->fibers_ended == m->n)
        while (m->nidle > 0) /* the run is over: every idle worker leaves */
            sem_post(&m->idle[--m->nidle]->go);
    leave(v, current_worker(), 1);
}

/* A worker that finds nothing to run looks again for a while before it
 * sleeps: in exact order the next grant often comes within microseconds
 * (the vCPU that runs reaches its next interaction), and a sleep and
 * wake-up through the kernel costs more than that. The wait yields, so a
 * host thread of another process that wants the core gets it. */
static int spin_for_work(sim_machine *m)
{
    for (int i = 0; i < HOST_SPINS; i++) {
        if (atomic_load_explicit(&m->runq_hint, memory_order_relaxed) > 0)
            return 1;
        sched_yield();
    }
    return 0;
}

static void *worker_main(void *p)
{
    host_worker *w = p;
    sim_machine *m = w->m;
    this_worker = w;
    fiber_of_thread(&w->home);
    pthread_mutex_lock(&m->lock);
    while (m->fibers_ended < m->n) {
        vcpu *v = queue_pop(m);
        if (v) {
            /* runs v, and whatever v and its successors hand over to,
             * until one of them finds nothing queued */
            host_unlock(m);
            sim_set_self(v);
            fiber_switch(&w->home, &v->fib);
            sim_set_self(NULL);
            pthread_mutex_lock(&m->lock);
            continue;
        }
        pthread_mutex_unlock(&m->lock);
        int found = spin_for_work(m);
        pthread_mutex_lock(&m->lock);
        if (found || m->runq_n > 0 || m->fibers_ended == m->n)
            continue;
        m->idle[m->nidle++] = w;
        pthread_mutex_unlock(&m->lock);
        while (sem_wait(&w->go) != 0 && errno == EINTR)
            ;
        pthread_mutex_lock(&m->lock);
    }
    pthread_mutex_unlock(&m->lock);
    this_worker = NULL;
    return NULL;
}

static void *vcpu_thread(void *p)
{
    vcpu *v = p;
    sim_set_self(v);
    vcpu_live(v);
    sim_set_self(NULL);
    return NULL;
}

/* Natively: a thread per vCPU, vCPU i pinned to the i-th CPU the process
 * may run on (cyclically): a native run measures the host, and a thread
 * the kernel moves between cores mid-run takes its cache's contents cold
 * with it, which no model predicts and no two runs share. With as many
 * CPUs as vCPUs each has one of its own; with fewer, the sharing is the
 * same in every run. Where affinity cannot be had, a thread is unpinned. */
static void pin_attr(pthread_attr_t *attr, const cpu_set_t *allowed, int i)
{
    int n = CPU_COUNT(allowed);
    if (n < 1)
        return;
    int k = i % n;
    for (int cpu = 0; cpu < CPU_SETSIZE; cpu++)
        if (CPU_ISSET(cpu, allowed) && k-- == 0) {
            cpu_set_t one;
            CPU_ZERO(&one);
            CPU_SET(cpu, &one);
            pthread_attr_setaffinity_np(attr, sizeof one, &one);
            return;
        }
}

static int run_threads(sim_machine *m)
{
    pthread_t *tid = calloc((size_t)m->n, sizeof *tid);
    if (!tid)
        return -1;
    cpu_set_t allowed;
    CPU_ZERO(&allowed);
    if (sched_getaffinity(0, sizeof allowed, &allowed) != 0)
        CPU_ZERO(&allowed);
    int started = 0, rc = 0;
    for (; started < m->n; started++) {
        pthread_attr_t attr;
        int have_attr = pthread_attr_init(&attr) == 0;
        if (have_attr)
            pin_attr(&attr, &allowed, started);
        int made = pthread_create(&tid[started], have_attr ? &attr : NULL, vcpu_thread,
                                  &m->v[started]);
        if (have_attr)
            pthread_attr_destroy(&attr);
        if (made != 0) {
            pthread_mutex_lock(&m->lock);
            order_fail(m, "could not start a host thread for vCPU %d", started);
            host_unlock(m);
            rc = -1;
            break;
        }
    }
    for (int i = 0; i < started; i++)
        pthread_join(tid[i], NULL);
    free(tid);
    return rc;
}

/* Simulated: the vCPUs as fibers on min(host threads, vCPUs) workers. */
static int run_fibers(sim_machine *m, int threads)
{
    int nw = threads < m->n ? threads : m->n, rc = 0;
    m->runq = calloc((size_t)m->n, sizeof *m->runq);
    m->idle = calloc((size_t)nw, sizeof *m->idle);
    m->workers = calloc((size_t)nw, sizeof *m->workers);
    if (!m->runq || !m->idle || !m->workers)
        return -1;
    for (int i = 0; i < m->n; i++) {
        if (fiber_new(&m->v[i].fib, vcpu_fiber, &m->v[i]) != 0) {
            snprintf(m->result.error, sizeof m->result.error,
                     "could not map a stack for vCPU %d", i);
            m->failed = 1;
            return -1;
        }
    }
    pthread_mutex_lock(&m->lock);
    order_schedule(m);
    host_unlock(m);
    int started = 0;
    for (; started < nw; started++) {
        host_worker *w = &m->workers[started];
        w->m = m;
        sem_init(&w->go, 0, 0);
        if (pthread_create(&w->tid, NULL, worker_main, w) != 0) {
            sem_destroy(&w->go);
            break;
        }
    }
    if (started == 0) {
        /* no worker: nothing can run; the vCPUs' stacks are unmapped unrun */
        snprintf(m->result.error, sizeof m->result.error, "could not start a host thread");
        m->failed = 1;
        return -1;
    }
    /* fewer workers than asked only makes the run slower, not different */
    m->nworkers = started;
    for (int i = 0; i < started; i++) {
        pthread_join(m->workers[i].tid, NULL);
        sem_destroy(&m->workers[i].go);
    }
    return rc;
}

int host_run(sim_machine *m, int threads)
{
    return m->simulated ? run_fibers(m, threads) : run_threads(m);
}

void host_free(sim_machine *m)
{
    for (int i = 0; m->v && i < m->n; i++)
        fiber_free(&m->v[i].fib);
    free(m->runq);
    free(m->idle);
    free(m->workers);
    m->runq = NULL;
    m->idle = NULL;
    m->workers = NULL;
}
