/* sim_native.c - the native backend: one host thread per vCPU, wall-clock
 * time, and the interface calls only count.
 *
 * Times here are measured, so they depend on the host and its load: a
 * native run is not deterministic, and its results say so (measured = 1). */
#include "sim.h"

#include <pthread.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

struct sim_machine {
    sim_config cfg;
    sim_result result;
    struct timespec t0;
    sim_vcpu_fn fn;
    void *arg;
};

typedef struct {
    sim_machine *m;
    int id;
    sim_vcpu_stats *st;
    int region;
    double region_t0;
    double idle;
} vcpu_ctx;

static _Thread_local vcpu_ctx *self;

static double wall_since(const struct timespec *t0)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)(t.tv_sec - t0->tv_sec) + 1e-9 * (double)(t.tv_nsec - t0->tv_nsec);
}

sim_machine *sim_native_new(const sim_config *cfg)
{
    if (cfg->vcpus < 1 || cfg->vcpus > SIM_MAX_VCPUS)
        return NULL;
    sim_machine *m = calloc(1, sizeof *m);
    if (!m)
        return NULL;
    m->cfg = *cfg;
    m->result.vcpus = cfg->vcpus;
    m->result.measured = 1;
    m->result.per_vcpu = calloc((size_t)cfg->vcpus, sizeof *m->result.per_vcpu);
    if (!m->result.per_vcpu) {
        free(m);
        return NULL;
    }
    return m;
}

typedef struct {
    sim_machine *m;
    int id;
} thread_arg;

static void *vcpu_main(void *p)
{
    thread_arg *ta = p;
    vcpu_ctx ctx = {ta->m, ta->id, &ta->m->result.per_vcpu[ta->id], -1, 0, 0};
    self = &ctx;
    ta->m->fn(ta->id, ta->m->arg);
    ctx.st->busy_seconds = wall_since(&ta->m->t0) - ctx.idle;
    self = NULL;
    return NULL;
}

int sim_run(sim_machine *m, sim_vcpu_fn fn, void *arg)
{
    int n = m->cfg.vcpus;
    pthread_t *tid = calloc((size_t)n, sizeof *tid);
    thread_arg *ta = calloc((size_t)n, sizeof *ta);
    if (!tid || !ta) {
        free(tid);
        free(ta);
        return -1;
    }
    m->fn = fn;
    m->arg = arg;
    clock_gettime(CLOCK_MONOTONIC, &m->t0);
    int started = 0, rc = 0;
    for (int i = 0; i < n; i++) {
        ta[i].m = m;
        ta[i].id = i;
        if (pthread_create(&tid[i], NULL, vcpu_main, &ta[i]) != 0) {
            rc = -1;
            break;
        }
        started++;
    }
    for (int i = 0; i < started; i++)
        pthread_join(tid[i], NULL);
    m->result.elapsed = wall_since(&m->t0);
    m->result.host_seconds = m->result.elapsed;
    free(tid);
    free(ta);
    return rc;
}

const sim_result *sim_result_of(const sim_machine *m) { return &m->result; }

void sim_free(sim_machine *m)
{
    if (!m)
        return;
    free(m->result.per_vcpu);
    free(m);
}

int sim_vcpu(void) { return self ? self->id : -1; }

double sim_now(void) { return self ? wall_since(&self->m->t0) : 0.0; }

int sim_running(void) { return self && sim_now() < self->m->cfg.duration; }

void sim_sleep_until(double t)
{
    if (!self)
        return;
    double now = sim_now();
    if (t <= now)
        return;
    double d = t - now;
    struct timespec ts = {(time_t)d, (long)((d - (double)(time_t)d) * 1e9)};
    nanosleep(&ts, NULL);
    self->idle += sim_now() - now;
}

void sim_compute(int op, uint64_t n)
{
    if (self && op >= 0 && op < SIM_MAX_OPS)
        self->st->ops[op] += n;
}

void sim_access(const void *addr, size_t bytes, int write)
{
    (void)addr;
    if (!self)
        return;
    if (write)
        self->st->bytes_written += bytes;
    else
        self->st->bytes_read += bytes;
}

void sim_region_begin(int region)
{
    if (!self)
        return;
    self->region = region;
    self->region_t0 = sim_now();
}

void sim_region_end(int region, uint64_t events)
{
    if (!self || self->region != region || region < 0 || region >= SIM_MAX_REGIONS)
        return;
    self->st->seconds[region] += sim_now() - self->region_t0;
    self->st->events[region] += events;
    self->st->invocations[region]++;
    self->region = -1;
}

void *sim_alloc(size_t bytes, int owner)
{
    (void)owner;
    return calloc(1, bytes ? bytes : 1);
}

void sim_release(void *p) { free(p); }

/* ---- mailboxes ---- */

struct sim_mailbox {
    pthread_mutex_t lock;
    sim_msg *head, *tail;
    size_t pending;
};

sim_mailbox *sim_mailbox_new(void)
{
    sim_mailbox *mb = calloc(1, sizeof *mb);
    if (mb)
        pthread_mutex_init(&mb->lock, NULL);
    return mb;
}

void sim_mailbox_free(sim_mailbox *mb)
{
    if (!mb)
        return;
    sim_msg *m = mb->head;
    while (m) {
        sim_msg *next = m->next;
        free(m);
        m = next;
    }
    pthread_mutex_destroy(&mb->lock);
    free(mb);
}

void sim_post(sim_mailbox *mb, const void *data, size_t bytes)
{
    sim_msg *m = malloc(sizeof *m + bytes);
    if (!m)
        abort(); /* a lost message would silently lose points */
    m->next = NULL;
    m->from = sim_vcpu();
    m->bytes = bytes;
    memcpy(m->data, data, bytes);
    if (self)
        self->st->messages_sent++;
    pthread_mutex_lock(&mb->lock);
    if (mb->tail)
        mb->tail->next = m;
    else
        mb->head = m;
    mb->tail = m;
    mb->pending += bytes;
    pthread_mutex_unlock(&mb->lock);
}

sim_msg *sim_take_all(sim_mailbox *mb)
{
    pthread_mutex_lock(&mb->lock);
    sim_msg *m = mb->head;
    mb->head = mb->tail = NULL;
    mb->pending = 0;
    pthread_mutex_unlock(&mb->lock);
    return m;
}

void sim_msg_free(sim_msg *msg) { free(msg); }

size_t sim_mailbox_pending_bytes(sim_mailbox *mb)
{
    pthread_mutex_lock(&mb->lock);
    size_t n = mb->pending;
    pthread_mutex_unlock(&mb->lock);
    return n;
}

/* ---- boards ---- */

struct sim_board {
    pthread_mutex_t lock;
    uint64_t version;
    size_t bytes;
    unsigned char data[];
};

sim_board *sim_board_new(size_t bytes)
{
    sim_board *b = calloc(1, sizeof *b + bytes);
    if (b) {
        pthread_mutex_init(&b->lock, NULL);
        b->bytes = bytes;
    }
    return b;
}

void sim_board_free(sim_board *b)
{
    if (!b)
        return;
    pthread_mutex_destroy(&b->lock);
    free(b);
}

void sim_board_write(sim_board *b, const void *data)
{
    pthread_mutex_lock(&b->lock);
    memcpy(b->data, data, b->bytes);
    b->version++;
    pthread_mutex_unlock(&b->lock);
}

uint64_t sim_board_read(sim_board *b, void *data)
{
    pthread_mutex_lock(&b->lock);
    memcpy(data, b->data, b->bytes);
    uint64_t v = b->version;
    pthread_mutex_unlock(&b->lock);
    return v;
}

/* ---- locks ---- */

struct sim_lock {
    pthread_mutex_t mutex;
};

sim_lock *sim_lock_new(void)
{
    sim_lock *l = calloc(1, sizeof *l);
    if (l)
        pthread_mutex_init(&l->mutex, NULL);
    return l;
}

void sim_lock_free(sim_lock *l)
{
    if (!l)
        return;
    pthread_mutex_destroy(&l->mutex);
    free(l);
}

void sim_lock_acquire(sim_lock *l)
{
    pthread_mutex_lock(&l->mutex);
    if (self)
        self->st->lock_acquires++;
}

void sim_lock_release(sim_lock *l) { pthread_mutex_unlock(&l->mutex); }
