/* machine.c - a run's vCPUs: their lives, clocks, costs and regions.
 *
 * Natively, time is the host's wall clock and the calls only count.
 * Simulated, each vCPU's clock is an integer count of target cycles that
 * grows only by what the cost table charges for what the vCPU reports
 * (sim_compute, sim_access, interactions) and by sleeping: never from the
 * host's clock, so a run is the same on any host and at any host_threads. */
#define _GNU_SOURCE /* RUSAGE_THREAD */
#include "sim_internal.h"

#include <assert.h>
#include <sys/resource.h>

#include <math.h>
#include <sched.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

static _Thread_local vcpu *self;

vcpu *sim_self(void) { return self; }

void sim_set_self(vcpu *v) { self = v; }

double sim_wall(const sim_machine *m)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)(t.tv_sec - m->t0.tv_sec) + 1e-9 * (double)(t.tv_nsec - m->t0.tv_nsec);
}

/* The calling thread's CPU time (user and system). */
static double thread_cpu_seconds(void)
{
    struct timespec t;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

/* What reading the wall clock adds to a region: the median gap between
 * two readings in a row, one reading's cost from its sample to the next
 * one's (about 20 ns through the vDSO). Each region takes it off. */
static double wall_clock_cost(const sim_machine *m)
{
    enum { N = 31 };
    double gap[N];
    for (int i = 0; i < N; i++) {
        double a = sim_wall(m);
        gap[i] = sim_wall(m) - a;
    }
    for (int i = 1; i < N; i++) /* insertion sort: 31 values */
        for (int j = i; j > 0 && gap[j] < gap[j - 1]; j--) {
            double t = gap[j];
            gap[j] = gap[j - 1];
            gap[j - 1] = t;
        }
    return gap[N / 2];
}

/* Natively a region's time is meant to be the thread's CPU time: a thread
 * the host deschedules (2 renderers and the display on 2 cores) would
 * otherwise be charged for time no model predicts. Reading the thread's
 * CPU clock is a system call, though, 1.4 us on the 2-core VM the README
 * quotes, more than a clear_tile of an 8x8 tile takes, and what it adds
 * varies by more than such a region lasts. So regions read the wall clock
 * (through the vDSO), and at the thread's end every region's time is
 * scaled by the share of its busy wall time the thread actually ran: its
 * CPU time over its busy time, from CLOCK_THREAD_CPUTIME_ID read twice.
 * A region thus loses its part of the descheduled time in proportion,
 * not the very interval it lost; over thousands of regions that is the
 * same total. */
static void native_cpu_share(vcpu *v)
{
    double busy = v->st->busy_seconds, cpu = thread_cpu_seconds() - v->cpu_s0;
    double share = busy > 0 && cpu > 0 && cpu < busy ? cpu / busy : 1;
    v->st->cpu_share = share;
    for (int r = 0; r < SIM_MAX_REGIONS; r++)
        v->st->seconds[r] *= share;
}

static sim_machine *machine_new(const sim_config *cfg, int simulated)
{
    if (cfg->vcpus < 1 || cfg->vcpus > SIM_MAX_VCPUS)
        return NULL;
    if (simulated && (!(cfg->clock_hz > 0) || (cfg->sync == SIM_QUANTUM && cfg->quantum == 0)))
        return NULL;
    sim_machine *m = calloc(1, sizeof *m);
    if (!m)
        return NULL;
    m->cfg = *cfg;
    m->simulated = simulated;
    m->n = cfg->vcpus;
    /* a cast of a double past 2^64 is undefined: clamp first */
    double dc = simulated ? cfg->duration * cfg->clock_hz : 0;
    m->duration_cycles = dc < 1.8e19 ? (uint64_t)dc : UINT64_MAX - 1;
    m->v = calloc((size_t)m->n, sizeof *m->v);
    m->result.per_vcpu = calloc((size_t)m->n, sizeof *m->result.per_vcpu);
    if (!m->v || !m->result.per_vcpu) {
        free(m->v);
        free(m->result.per_vcpu);
        free(m);
        return NULL;
    }
    m->result.vcpus = m->n;
    m->result.measured = !simulated;
    pthread_mutex_init(&m->lock, NULL);
    for (int i = 0; i < m->n; i++) {
        vcpu *v = &m->v[i];
        v->m = m;
        v->id = i;
        atomic_init(&v->clock, 0);
        v->state = V_READY;
        v->st = &m->result.per_vcpu[i];
        v->region = -1;
    }
    if (order_init(m)) {
        sim_free(m);
        return NULL;
    }
    int threads = cfg->host_threads > 0 ? cfg->host_threads : (int)sysconf(_SC_NPROCESSORS_ONLN);
    m->host_threads = threads > 0 ? threads : 1;
    m->tokens_free = m->host_threads;
    return m;
}

sim_machine *sim_native_new(const sim_config *cfg) { return machine_new(cfg, 0); }
sim_machine *sim_simulated_new(const sim_config *cfg) { return machine_new(cfg, 1); }

static void finish(vcpu *v)
{
    sim_machine *m = v->m;
    if (m->simulated) {
        uint64_t c = atomic_load(&v->clock);
        v->st->busy_seconds = (double)(c - v->idle_cycles) / m->cfg.clock_hz;
        v->st->cpu_share = 1;
        pthread_mutex_lock(&m->lock);
        if (c > m->result.end_cycles)
            m->result.end_cycles = c;
        if (v->locks_held && !m->failed)
            order_fail(m, "vCPU %d finished while holding a lock", v->id);
        atomic_store(&v->clock, UINT64_MAX);
        order_set_state(m, v, V_DONE);
        m->tokens_free++;
        order_schedule(m);
        host_unlock(m);
    } else {
        v->st->busy_seconds = sim_wall(m) - v->idle_seconds;
        native_cpu_share(v);
        struct rusage ru;
        if (getrusage(RUSAGE_THREAD, &ru) == 0)
            v->st->involuntary_switches = (uint64_t)ru.ru_nivcsw;
    }
}

void vcpu_live(vcpu *v)
{
    sim_machine *m = v->m;
    if (m->simulated) {
        pthread_mutex_lock(&m->lock);
        order_sleep(v);
        host_unlock(m);
    } else {
        v->clock_cost = wall_clock_cost(m);
        v->cpu_s0 = thread_cpu_seconds();
    }
    if (!m->failed && setjmp(v->abort_to) == 0)
        m->fn(v->id, m->arg);
    if (!m->failed || !m->simulated)
        finish(v);
}

_Atomic uint64_t sim_runs_started, sim_last_grant;
static _Atomic double progress_hz, progress_duration;

void sim_progress(uint64_t *runs, uint64_t *cycles)
{
    *runs = atomic_load(&sim_runs_started);
    *cycles = atomic_load(&sim_last_grant);
}

void sim_progress_seconds(double *reached, double *duration)
{
    double hz = atomic_load(&progress_hz);
    *reached = hz > 0 ? (double)atomic_load(&sim_last_grant) / hz : 0;
    *duration = atomic_load(&progress_duration);
}

int sim_run(sim_machine *m, sim_vcpu_fn fn, void *arg)
{
    m->fn = fn;
    m->arg = arg;
    clock_gettime(CLOCK_MONOTONIC, &m->t0);
    if (m->simulated) {
        atomic_fetch_add(&sim_runs_started, 1);
        atomic_store(&sim_last_grant, 0);
        atomic_store(&progress_hz, m->cfg.clock_hz);
        atomic_store(&progress_duration, m->cfg.duration);
    }
    int rc = host_run(m, m->host_threads);
    m->result.host_seconds = sim_wall(m);
    m->result.elapsed = m->simulated ? (double)m->result.end_cycles / m->cfg.clock_hz
                                     : m->result.host_seconds;
    return rc || m->failed ? -1 : 0;
}

const sim_result *sim_result_of(const sim_machine *m) { return &m->result; }

void sim_free(sim_machine *m)
{
    if (!m)
        return;
    host_free(m);
    order_free(m);
    pthread_mutex_destroy(&m->lock);
    for (int i = 0; i < m->n; i++)
        msgpool_free(&m->v[i]);
    free(m->v);
    free(m->result.per_vcpu);
    free(m);
}

/* ---- clocks ---- */

void clock_advance(vcpu *v, uint64_t cycles)
{
    /* A clock only moves forward and never wraps: it stops at the end of
     * 64 bits (centuries of any clock; sleeps stop far below, SIM_MAX_SLEEP) */
    uint64_t c0 = atomic_load(&v->clock), c = c0 + cycles;
    if (c < c0)
        c = UINT64_MAX;
    atomic_store(&v->clock, c);
    if (c >= atomic_load(&v->poke_at)) {
        pthread_mutex_lock(&v->m->lock);
        order_schedule(v->m);
        host_unlock(v->m);
    }
}


int sim_node(void)
{
    if (!self || !self->m->simulated)
        return 0;
    const sim_memory_model *mm = self->m->cfg.memory;
    return mm && mm->node_of ? mm->node_of(mm->state, self->id) : 0;
}

int sim_vcpu_id(void) { return self ? self->id : -1; }

double sim_now(void)
{
    if (!self)
        return 0.0;
    if (self->m->simulated)
        return (double)atomic_load(&self->clock) / self->m->cfg.clock_hz;
    return sim_wall(self->m);
}

int sim_running(void)
{
    if (!self)
        return 0;
    if (self->m->simulated)
        return atomic_load(&self->clock) < self->m->duration_cycles;
    return sim_wall(self->m) < self->m->cfg.duration;
}

/* Natively, the shortest wait nanosleep is asked for (seconds). */
#define NATIVE_SHORTEST_SLEEP 50e-6

void sim_sleep_until(double t)
{
    vcpu *v = self;
    if (!v)
        return;
    if (v->m->simulated) {
        double target = t * v->m->cfg.clock_hz;
        uint64_t now = atomic_load(&v->clock);
        /* !(a > b) also refuses NaN; the bound keeps the cast defined */
        if (!(target > (double)now))
            return;
        /* round up, so that sim_now() afterwards is not below t; a sleep
         * past what the clock can hold ends at SIM_MAX_SLEEP, so that the
         * work after it still counts */
        uint64_t to = target < (double)SIM_MAX_SLEEP ? (uint64_t)ceil(target) : SIM_MAX_SLEEP;
        if (to <= now)
            return;
        v->idle_cycles += to - now;
        clock_advance(v, to - now);
        return;
    }
    double now = sim_wall(v->m);
    if (!(t > now))
        return;
    double d = t - now;
    if (d < NATIVE_SHORTEST_SLEEP) {
        /* shorter than the kernel's timer slack (50 us by default): a
         * nanosleep would last that long whatever it asks, so a vCPU
         * polling a queue every microsecond would wait 50 times too long;
         * it gives the core away until the time has passed instead */
        while (sim_wall(v->m) < t)
            sched_yield();
    } else {
        struct timespec ts = {(time_t)d, (long)((d - (double)(time_t)d) * 1e9)};
        nanosleep(&ts, NULL);
    }
    v->idle_seconds += sim_wall(v->m) - now;
}

void charge_memory(vcpu *v, uint64_t cycles)
{
    v->st->memory_cycles += cycles;
    if (v->region >= 0 && v->region < SIM_MAX_REGIONS)
        v->st->region_memory_cycles[v->region] += cycles;
    clock_advance(v, cycles);
}

/* A region is one loop, as a component is: an out-of-order CPU runs its
 * work while the lines behind an access's first are in flight, so the
 * model may hide those lines under the work charged before them in the
 * region (sim.h). What one access hides no later access hides again. */
uint64_t model_access(vcpu *v, const sim_mem_op *op)
{
    const sim_memory_model *mm = v->m->cfg.memory;
    uint64_t hidden = 0;
    uint64_t cycles = mm->access(mm->state, v->id, op, v->work_ahead, &hidden);
    assert(hidden <= v->work_ahead);
    v->work_ahead -= hidden;
    return cycles;
}

void sim_compute(int op, uint64_t n)
{
    vcpu *v = self;
    if (!v || op < 0 || op >= SIM_MAX_OPS)
        return;
    int in_region = v->region >= 0 && v->region < SIM_MAX_REGIONS;
    if (in_region)
        v->st->region_ops[v->region][op] += n;
    if (v->m->simulated && n) {
        uint64_t per = v->m->cfg.op_cycles[op];
        uint64_t cycles = per && n > UINT64_MAX / per ? UINT64_MAX : per * n;
        if (in_region)
            v->work_ahead = cycles > UINT64_MAX - v->work_ahead ? UINT64_MAX : v->work_ahead + cycles;
        clock_advance(v, cycles);
    }
}

void sim_access(const void *addr, size_t bytes, int write)
{
    vcpu *v = self;
    if (!v)
        return;
    if (write)
        v->st->bytes_written += bytes;
    else
        v->st->bytes_read += bytes;
    if (!v->m->simulated || !bytes)
        return;
    const sim_memory_model *mm = v->m->cfg.memory;
    sim_mem_op op = {.vaddr = 0, .bytes = bytes, .write = write, .owner = -1, .home = -1,
                     .writer = -1, .locked = v->locks_held > 0, .reader = -1, .now = 0,
                     .region = v->region};
    uint64_t cycles;
    if (mm && memmap_lookup(&v->recent, addr, &op.vaddr, &op.owner, &op.reader)) {
        op.now = atomic_load(&v->clock);
        cycles = model_access(v, &op);
    } else {
        cycles = flat_cycles(v->m, bytes); /* not sim_alloc'd, or no model */
    }
    charge_memory(v, cycles);
}

void sim_prefetch(const void *addr)
{
    vcpu *v = self;
    if (!v || !v->m->simulated)
        return;
    const sim_memory_model *mm = v->m->cfg.memory;
    uint64_t va;
    int owner, reader;
    if (mm && mm->prefetch && memmap_lookup(&v->recent, addr, &va, &owner, &reader))
        mm->prefetch(mm->state, v->id, va);
}

void sim_access_dirty(const void *addr, size_t bytes, int owner)
{
    vcpu *v = self;
    if (!v)
        return;
    v->st->bytes_written += bytes;
    if (!v->m->simulated || !bytes)
        return;
    const sim_memory_model *mm = v->m->cfg.memory;
    sim_mem_op op = {.vaddr = 0, .bytes = bytes, .write = 1, .owner = -1, .home = -1,
                     .writer = owner, .locked = v->locks_held > 0, .reader = -1, .now = 0,
                     .region = v->region};
    uint64_t cycles;
    if (mm && memmap_lookup(&v->recent, addr, &op.vaddr, &op.owner, &op.reader)) {
        op.now = atomic_load(&v->clock);
        cycles = model_access(v, &op);
    } else {
        cycles = flat_cycles(v->m, bytes);
    }
    charge_memory(v, cycles);
}

void sim_syscall(void)
{
    vcpu *v = self;
    if (v && v->m->simulated && v->m->cfg.memory && v->m->cfg.memory->syscall)
        v->m->cfg.memory->syscall(v->m->cfg.memory->state, v->id);
}

void sim_region_begin(int region)
{
    vcpu *v = self;
    if (!v)
        return;
    /* regions do not nest (sim.h): one ends before the next begins */
    assert(v->region < 0 && region >= 0 && region < SIM_MAX_REGIONS);
    v->region = region;
    v->work_ahead = 0;
    if (v->m->simulated)
        v->region_c0 = atomic_load(&v->clock);
    else
        v->region_s0 = sim_wall(v->m);
}

void sim_region_end(int region, uint64_t events)
{
    vcpu *v = self;
    if (!v || v->region != region || region < 0 || region >= SIM_MAX_REGIONS)
        return;
    if (v->m->simulated) {
        /* A region takes at least one cycle: a call and its loop are never
         * free, and so the clock advances with every piece of work even on
         * a machine whose costs are all zero (which would otherwise spin
         * at time 0 for ever). */
        if (atomic_load(&v->clock) == v->region_c0)
            clock_advance(v, 1);
        v->st->seconds[region] +=
            (double)(atomic_load(&v->clock) - v->region_c0) / v->m->cfg.clock_hz;
    } else
        v->st->seconds[region] += fmax(0, sim_wall(v->m) - v->region_s0 - v->clock_cost);
    v->st->events[region] += events;
    v->st->invocations[region]++;
    v->region = -1;
    v->work_ahead = 0;
}

