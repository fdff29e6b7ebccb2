/* calibrate_host.c - this host's memory, measured for host.ini
 * (calibrate.c writes it).
 *
 * Memory: latency by chasing pointers through a random cycle much larger
 * than the caches, the L2 hit time the same way inside half the L2, the
 * L2's geometry from the C library, streaming read bandwidth (one core's,
 * and every core's at once), and the host
 * costs of a lock and of a message hand-off. One node, so no remote terms;
 * but its cores hand lines to each other, and that is measured too: a line
 * bounced between two cores pinned apart (ping-pong), and a message that
 * the other core has just written. The model charges a line dirty in
 * another vCPU's cache (exchanged points, the display's pixel array) the
 * hand-off: intervention_line_ns for a line alone, intervention_ns in a
 * stream. */
#define _GNU_SOURCE /* pthread_setaffinity_np */
#include "calibrate.h"

#include <math.h>
#include <pthread.h>
#include <sched.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "rng.h"

static double now_s(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

/* sixteen instructions that need nothing: work an out-of-order core can
 * run while a load waits */
#define NOP4 "nop\n\tnop\n\tnop\n\tnop\n\t"
#define NOP16() __asm__ volatile(NOP4 NOP4 NOP4 NOP4)

/* ns per dependent load through a random cycle over bytes of memory;
 * with store_bytes, each step also stores to a line of that much other
 * memory, picked by the load (a store a step, never waited for by the
 * next load unless the core waits for a store's line); with fill, each
 * step also runs fill x 16 instructions that do not need the load. */
static double chase_ns(size_t bytes, long steps, size_t store_bytes, int fill)
{
    size_t n = bytes / sizeof(size_t), lines = store_bytes / 64;
    size_t *next = malloc(n * sizeof *next), *order = malloc(n * sizeof *order);
    size_t *st = lines ? calloc(lines, 64) : NULL;
    if (!next || !order || (lines && !st)) {
        free(next);
        free(order);
        free(st);
        return -1;
    }
    /* one cycle through all: the slots in a random order, each pointing
     * to the next */
    for (size_t i = 0; i < n; i++)
        order[i] = i;
    rng r = {12345};
    rng_shuffle(&r, order, n, sizeof *order);
    for (size_t i = 0; i < n; i++)
        next[order[i]] = order[(i + 1) % n];
    free(order);
    size_t p = 0;
    for (long k = 0; k < steps / 4; k++) /* warm the caches and the TLB */
        p = next[p];
    const size_t stride = 64 / sizeof(size_t);
    double t0 = now_s();
    if (lines)
        for (long k = 0; k < steps; k++) {
            p = next[p];
            st[(p * 7919 % lines) * stride] = p;
        }
    else if (fill)
        for (long k = 0; k < steps; k++) {
            p = next[p];
            for (int f = 0; f < fill; f++)
                NOP16();
        }
    else
        for (long k = 0; k < steps; k++)
            p = next[p];
    double ns = (now_s() - t0) * 1e9 / (double)steps;
    volatile size_t sink = p + (lines ? st[0] : 0);
    (void)sink;
    free(next);
    free(st);
    return ns;
}

/* The work the core runs past a load that waits, in ns of instructions
 * that issue at its full width: the most of fill instructions that a
 * chase over 8 MB (where local_ns is measured) hides under its misses,
 * over fills from 64 to 2048 instructions a load (the window is full
 * where the rest no longer hides). */
static double window_ns(void)
{
    const size_t mem = (size_t)8 << 20, l1 = 8192;
    const long steps = 1000000;
    double mem0 = chase_ns(mem, steps, 0, 0), l1_0 = chase_ns(l1, steps, 0, 0), best = 0;
    for (int fill = 4; fill <= 128; fill *= 2) {
        double work = chase_ns(l1, steps, 0, fill) - l1_0;
        double added = chase_ns(mem, steps, 0, fill) - mem0;
        best = fmax(best, work - added);
    }
    return best;
}

/* GB/s of a streaming read over bytes (best of three passes). */
static double lock_ns(void)
{
    pthread_mutex_t mu = PTHREAD_MUTEX_INITIALIZER;
    const long n = 2000000;
    double t0 = now_s();
    for (long i = 0; i < n; i++) {
        pthread_mutex_lock(&mu);
        pthread_mutex_unlock(&mu);
    }
    return (now_s() - t0) * 1e9 / (double)n;
}

/* A message hand-off: a buffer made, filled, linked and freed. */
static double message_ns(void)
{
    const long n = 500000;
    unsigned char data[256];
    memset(data, 7, sizeof data);
    double t0 = now_s();
    for (long i = 0; i < n; i++) {
        unsigned char *b = malloc(sizeof data);
        if (!b)
            return -1;
        memcpy(b, data, sizeof data);
        volatile unsigned char sink = b[i % sizeof data];
        (void)sink;
        free(b);
    }
    return (now_s() - t0) * 1e9 / (double)n;
}

/* Two threads on CPUs 0 and 1 take turns on one line: each waits for the
 * other's number and answers with the next. The answering thread writes
 * bytes of msg each turn, and the other times reading them: 256 bytes (a
 * message), or 64 KB (a tile's arrays that the other core worked on). */
enum { BULK_BYTES = 64 << 10 };
typedef struct {
    _Alignas(64) _Atomic long turn;
    _Alignas(64) unsigned char msg[BULK_BYTES];
    size_t bytes;
    long rounds;
} pingpong;

static int pin_to(int cpu)
{
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(cpu, &set);
    return pthread_setaffinity_np(pthread_self(), sizeof set, &set);
}

/* Streaming reads: each core its own array, every line read, with four
 * sums apart so that the loop's adds are not the bound (one sum of every
 * word measures the adds, about 30 GB/s here at any size). The passes
 * start together, once every array is made; a core's rate is its bytes
 * over the time of all its passes. */
enum { STREAM_PASSES = 5 };
typedef struct {
    size_t bytes;
    int cpu; /* pinned there if it can be, or -1 */
    atomic_int *ready, *go; /* NULL: alone */
    double gbs; /* <= 0: failed */
} stream_job;

static void *stream_read(void *arg)
{
    stream_job *j = arg;
    j->gbs = -1;
    size_t n = j->bytes / sizeof(uint64_t) / 8 * 8;
    if (j->cpu >= 0)
        (void)pin_to(j->cpu); /* where it cannot be (a narrower CPU set), unpinned */
    uint64_t *a = n ? malloc(n * sizeof *a) : NULL;
    for (size_t i = 0; a && i < n; i++)
        a[i] = i;
    if (j->go) {
        atomic_fetch_add(j->ready, 1);
        while (!atomic_load(j->go))
            sched_yield();
    }
    if (!a)
        return NULL;
    uint64_t s0 = 0, s1 = 0, s2 = 0, s3 = 0;
    double t0 = now_s();
    for (int pass = 0; pass < STREAM_PASSES; pass++)
        for (size_t i = 0; i < n; i += 8) {
            s0 += a[i];
            s1 += a[i + 2];
            s2 += a[i + 4];
            s3 += a[i + 6];
        }
    double t = now_s() - t0;
    volatile uint64_t sink = s0 + s1 + s2 + s3;
    (void)sink;
    free(a);
    j->gbs = t > 0 ? (double)(n * sizeof *a) * STREAM_PASSES / t / 1e9 : -1;
    return NULL;
}

/* One core's streaming rate over arrays of bytes, and the node's: one
 * stream on every core at once, summed (what all of a node's CPUs share).
 * Returns the node's, or -1. */
static double stream_gbs(size_t bytes, double *one_core)
{
    stream_job alone = {bytes, -1, NULL, NULL, 0};
    stream_read(&alone);
    *one_core = alone.gbs;
    long cores = sysconf(_SC_NPROCESSORS_ONLN);
    cores = cores < 1 ? 1 : cores > 64 ? 64 : cores;
    if (cores == 1)
        return alone.gbs;
    stream_job jobs[64];
    pthread_t t[64];
    atomic_int ready = 0, go = 0;
    long made = 0;
    for (; made < cores; made++) {
        jobs[made] = (stream_job){bytes, (int)made, &ready, &go, 0};
        if (pthread_create(&t[made], NULL, stream_read, &jobs[made]))
            break;
    }
    while (atomic_load(&ready) < made)
        sched_yield();
    atomic_store(&go, 1);
    double sum = 0;
    for (long i = 0; i < made; i++) {
        pthread_join(t[i], NULL);
        sum = jobs[i].gbs > 0 && sum >= 0 ? sum + jobs[i].gbs : -1;
    }
    return made == cores && sum > 0 ? sum : -1;
}

static void *pingpong_answer(void *arg)
{
    pingpong *pp = arg;
    if (pin_to(1) != 0)
        return NULL;
    for (long i = 0; i < pp->rounds; i++) {
        while (atomic_load_explicit(&pp->turn, memory_order_acquire) != 2 * i + 1)
            ;
        memset(pp->msg, (int)(i & 0xff), pp->bytes);
        atomic_store_explicit(&pp->turn, 2 * i + 2, memory_order_release);
    }
    return NULL;
}

/* Turns of pp between this thread (on CPU 0) and another (on CPU 1);
 * every time_every-th turn the read of the other's fresh bytes is timed.
 * Returns the seconds of all turns, *reading those of the timed reads;
 * -1 where threads cannot be pinned. */
static double take_turns(pingpong *pp, long time_every, double *reading)
{
    atomic_store(&pp->turn, 0);
    pthread_t t;
    cpu_set_t old;
    pthread_getaffinity_np(pthread_self(), sizeof old, &old);
    if (pin_to(0) != 0 || pthread_create(&t, NULL, pingpong_answer, pp) != 0)
        return -1;
    double t0 = now_s();
    unsigned sum = 0;
    *reading = 0;
    for (long i = 0; i < pp->rounds; i++) {
        atomic_store_explicit(&pp->turn, 2 * i + 1, memory_order_release);
        while (atomic_load_explicit(&pp->turn, memory_order_acquire) != 2 * i + 2)
            ;
        if (i % time_every == 0) { /* timing every round would time the clock */
            double r0 = now_s();
            for (size_t b = 0; b < pp->bytes; b += 8)
                sum += pp->msg[b];
            *reading += now_s() - r0;
        }
    }
    double total = now_s() - t0;
    pthread_join(t, NULL);
    pthread_setaffinity_np(pthread_self(), sizeof old, &old);
    volatile unsigned sink = sum;
    (void)sink;
    return total;
}

/* Half the round trip of one line between two cores, in ns; *msg_ns: the
 * read of the other core's fresh 256 bytes (the round trip's own line
 * aside); *bulk_line_ns: a line of 64 KB the other core has just written,
 * read in one pass. -1 with one core, or where threads cannot be pinned. */
static double handoff_ns(double *msg_ns, double *bulk_line_ns)
{
    *msg_ns = *bulk_line_ns = -1;
    if (sysconf(_SC_NPROCESSORS_ONLN) < 2)
        return -1;
    static pingpong pp;
    double reading;
    pp.bytes = 256, pp.rounds = 200000;
    double total = take_turns(&pp, 16, &reading);
    if (total < 0)
        return -1;
    *msg_ns = reading * 1e9 / (double)(pp.rounds / 16);
    double one = (total - reading) * 1e9 / (double)pp.rounds / 2;
    pp.bytes = BULK_BYTES, pp.rounds = 2000;
    if (take_turns(&pp, 1, &reading) < 0)
        return -1;
    *bulk_line_ns = reading * 1e9 / (double)pp.rounds / (double)(BULK_BYTES / 64);
    return one;
}

int calibrate_handoff(double *line_ns, double *bulk_line_ns)
{
    double msg;
    *line_ns = handoff_ns(&msg, bulk_line_ns);
    return *line_ns > 0 && *bulk_line_ns > 0 ? 0 : -1;
}

static long pow2_below(long v)
{
    long p = 1;
    while (p * 2 <= v)
        p *= 2;
    return p;
}

/* A cache level's geometry from the C library (powers of two at or
 * below what it says; guesses where it says nothing), kept within what
 * a machine file may say. Returns whether the library reported it. */
static int cache_geometry(int size_name, int ways_name, int line_name, long guess, long *bytes,
                          long *ways, long *line)
{
    long b = sysconf(size_name), w = sysconf(ways_name), l = sysconf(line_name);
    *bytes = pow2_below(b > 0 ? b : guess);
    *ways = pow2_below(w > 0 ? w : 8);
    *line = pow2_below(l > 0 ? l : 64);
    if (*bytes < *ways * *line)
        *ways = *bytes / *line;
    return b > 0 && w > 0 && l > 0;
}

int calibrate_memory(host_memory *hm)
{
    /* The model has two cache levels; the host's L1 and L2 stand for them
     * (the last level's size is often misreported inside virtual
     * machines). Its misses are charged what a miss costs for a working
     * set of 8 MB: mostly the host's L3, which is where the validate runs'
     * data lives; DRAM (256 MB) is measured and reported beside it. */
    hm->l2_from_libc = cache_geometry(_SC_LEVEL2_CACHE_SIZE, _SC_LEVEL2_CACHE_ASSOC,
                                      _SC_LEVEL2_CACHE_LINESIZE, 1 << 20, &hm->l2_bytes,
                                      &hm->l2_ways, &hm->line_bytes);
    hm->l1_from_libc = cache_geometry(_SC_LEVEL1_DCACHE_SIZE, _SC_LEVEL1_DCACHE_ASSOC,
                                      _SC_LEVEL1_DCACHE_LINESIZE, 32 << 10, &hm->l1_bytes,
                                      &hm->l1_ways, &hm->l1_line_bytes);
    /* the model's L2 holds whole L1 lines and is the larger (machine.c) */
    if (hm->l1_line_bytes > hm->line_bytes)
        hm->l1_line_bytes = hm->line_bytes;
    if (hm->l1_bytes > hm->l2_bytes / 2)
        hm->l1_bytes = hm->l2_bytes / 2;
    if (hm->l1_bytes < hm->l1_ways * hm->l1_line_bytes)
        hm->l1_ways = hm->l1_bytes / hm->l1_line_bytes;
    hm->page_bytes = pow2_below(sysconf(_SC_PAGESIZE) > 0 ? sysconf(_SC_PAGESIZE) : 4096);
    hm->local_ns = chase_ns((size_t)8 << 20, 4000000, 0, 0);
    hm->dram_ns = chase_ns((size_t)256 << 20, 4000000, 0, 0);
    hm->l2_hit_ns = chase_ns((size_t)hm->l2_bytes / 2, 4000000, 0, 0);
    hm->l1_hit_ns = chase_ns((size_t)hm->l1_bytes / 2, 4000000, 0, 0);
    /* a store a step to lines that miss the L1 (L2 hits): what it adds to
     * a chase inside the L1 is what a store waits for its line */
    hm->store_wait_ns =
        chase_ns((size_t)hm->l1_bytes / 4, 4000000, (size_t)hm->l2_bytes / 2, 0) -
        chase_ns((size_t)hm->l1_bytes / 4, 4000000, 0, 0);
    /* where local_ns is measured: the level beyond the L2 that the model
     * calls memory */
    hm->bandwidth_gbs = stream_gbs((size_t)8 << 20, &hm->stream_gbs);
    hm->window_ns = window_ns();
    hm->lock_ns = lock_ns();
    hm->message_ns = message_ns();
    hm->handoff_ns = handoff_ns(&hm->cross_message_ns, &hm->cross_bulk_line_ns);
    return hm->local_ns > 0 && hm->dram_ns > 0 && hm->l1_hit_ns > 0 && hm->l2_hit_ns > 0 && hm->bandwidth_gbs > 0 && hm->stream_gbs > 0 &&
                   hm->message_ns > 0
               ? 0
               : -1;
}

void calibrate_host_description(char *out, size_t n)
{
    char model[256] = "unknown CPU", line[512];
    FILE *f = fopen("/proc/cpuinfo", "r");
    while (f && fgets(line, sizeof line, f))
        if (strncmp(line, "model name", 10) == 0) {
            const char *v = strchr(line, ':');
            if (v) {
                v += 1 + strspn(v + 1, " \t");
                snprintf(model, sizeof model, "%.*s", (int)strcspn(v, "\n"), v);
            }
            break;
        }
    if (f)
        fclose(f);
    long kb[3] = {sysconf(_SC_LEVEL1_DCACHE_SIZE), sysconf(_SC_LEVEL2_CACHE_SIZE),
                  sysconf(_SC_LEVEL3_CACHE_SIZE)};
    snprintf(out, n, "%s, %ld cores, L1d %ld KB, L2 %ld KB, L3 %ld KB", model,
             sysconf(_SC_NPROCESSORS_ONLN), kb[0] > 0 ? kb[0] >> 10 : 0,
             kb[1] > 0 ? kb[1] >> 10 : 0, kb[2] > 0 ? kb[2] >> 10 : 0);
}
