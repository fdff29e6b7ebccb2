/* calibrate.c - a machine config for the host rcsim runs on, measured.
 *
 * The Origin's numbers cannot be checked on hardware we have, but the
 * method can: describe this host the way configs/machines/ describes the
 * Origin, simulate it, and compare with what --native measures (the
 * validate experiment). This file does the describing.
 *
 * Memory: latency by chasing pointers through a random cycle much larger
 * than the caches, the L2 hit time the same way inside half the L2, the
 * L2's geometry from the C library, streaming read bandwidth, and the host
 * costs of a lock and of a message hand-off. One node, so no remote terms;
 * but its cores hand lines to each other, and that is measured too: a line
 * bounced between two cores pinned apart (ping-pong), and a message that
 * the other core has just written. The model charges a line dirty in
 * another vCPU's cache (exchanged points, the display's pixel array) the
 * hand-off (intervention_ns).
 *
 * Operation costs: native runs of the calibration cases (one per scene)
 * measure each component's seconds per event; simulated runs of the same
 * cases with the current costs give their predicted seconds per event and
 * what they are made of (op counts and memory cycles per region). The ops
 * are scaled until prediction meets measurement (calibrate_fit says how
 * two cases share the work); three times, since memory and waiting do not
 * scale. The clock is nominal: 10 GHz, so a cycle is a tenth of a
 * nanosecond, fine enough for what the host does in under a nanosecond
 * (it clears a pixel in about 0.3 ns), which whole cycles of 1 ns could
 * not say. */
#define _GNU_SOURCE /* pthread_setaffinity_np */
#include "calibrate.h"

#include <assert.h>
#include <errno.h>
#include <math.h>
#include <pthread.h>
#include <sched.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/utsname.h>
#include <time.h>
#include <unistd.h>

#include "config.h"
#include "machine.h"
#include "readfile.h"
#include "sensitivity.h"
#include "rng.h"

/* The host's nominal clock (calibrate's machine files): cycles per ns. */
#define HOST_CYCLES_PER_NS 10

static double cycles_of(double ns) { return round(ns * HOST_CYCLES_PER_NS); }

static double now_s(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

/* ns per dependent load through a random cycle over bytes of memory. */
static double chase_ns(size_t bytes, long steps)
{
    size_t n = bytes / sizeof(size_t);
    size_t *next = malloc(n * sizeof *next), *order = malloc(n * sizeof *order);
    if (!next || !order) {
        free(next);
        free(order);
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
    double t0 = now_s();
    for (long k = 0; k < steps; k++)
        p = next[p];
    double ns = (now_s() - t0) * 1e9 / (double)steps;
    volatile size_t sink = p;
    (void)sink;
    free(next);
    return ns;
}

/* GB/s of a streaming read over bytes (best of three passes). */
static double read_gbs(size_t bytes)
{
    size_t n = bytes / sizeof(uint64_t);
    uint64_t *a = malloc(n * sizeof *a);
    if (!a)
        return -1;
    for (size_t i = 0; i < n; i++)
        a[i] = i;
    double best = 0;
    uint64_t sum = 0;
    for (int pass = 0; pass < 3; pass++) {
        double t0 = now_s();
        for (size_t i = 0; i < n; i++)
            sum += a[i];
        double gbs = (double)bytes / (now_s() - t0) / 1e9;
        best = gbs > best ? gbs : best;
    }
    volatile uint64_t sink = sum;
    (void)sink;
    free(a);
    return best;
}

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
    hm->local_ns = chase_ns((size_t)8 << 20, 4000000);
    hm->dram_ns = chase_ns((size_t)256 << 20, 4000000);
    hm->l2_hit_ns = chase_ns((size_t)hm->l2_bytes / 2, 4000000);
    hm->l1_hit_ns = chase_ns((size_t)hm->l1_bytes / 2, 4000000);
    hm->bandwidth_gbs = read_gbs((size_t)256 << 20);
    hm->lock_ns = lock_ns();
    hm->message_ns = message_ns();
    hm->handoff_ns = handoff_ns(&hm->cross_message_ns, &hm->cross_bulk_line_ns);
    return hm->local_ns > 0 && hm->dram_ns > 0 && hm->l1_hit_ns > 0 && hm->l2_hit_ns > 0 && hm->bandwidth_gbs > 0 && hm->message_ns > 0
               ? 0
               : -1;
}

/* A measured [memory] value within the range the machine loader allows,
 * so calibrate never writes a file rcsim refuses. */
static double clamped(const char *key, double v) { return machine_key_clamp("memory", key, v); }

int calibrate_write(const char *path, const host_memory *hm, const calib_costs *cc,
                    const char *const *names, int nops, rc_err *err)
{
    char tmp[CFG_PATH_MAX + 8];
    if (snprintf(tmp, sizeof tmp, "%s.tmp", path) >= (int)sizeof tmp)
        return rc_fail(err, "%s: path too long (at most %d characters)", path, CFG_PATH_MAX - 5);
    FILE *f = fopen(tmp, "w");
    if (!f)
        return rc_fail(err, "%s: cannot write: %s", tmp, strerror(errno));
    struct utsname u;
    char host[300] = "unknown";
    if (uname(&u) == 0)
        snprintf(host, sizeof host, "%s %s %s", u.nodename, u.sysname, u.machine);
    long cores = sysconf(_SC_NPROCESSORS_ONLN);
    time_t t = time(NULL);
    char when[32];
    strftime(when, sizeof when, "%Y-%m-%d", gmtime(&t));
    fprintf(f, "; This host, measured by `rcsim calibrate` on %s (%s, %ld cores).\n"
               "; One node; the clock is nominal (%d MHz: a cycle is 1/%d ns).\n"
               "; Regenerate it on your machine; it describes the machine it ran on.\n"
               "; cpus is one more than the cores: natively the display thread, asleep\n"
               "; between its frames, shares a core with as many renderers as cores.\n"
               "[machine]\nname = host\ncpus = %ld\nnodes = 1\ncpus_per_node = %ld\n"
               "nodes_per_router = 1\nclock_mhz = %d\n\n[memory]\n",
            when, host, cores, 1000 * HOST_CYCLES_PER_NS, HOST_CYCLES_PER_NS, cores + 1, cores + 1,
            1000 * HOST_CYCLES_PER_NS);
    fprintf(f, "; the model's two cache levels stand for the host's L1 data cache and L2\n");
    fprintf(f, "l1_bytes = %ld           ; %s\n", hm->l1_bytes,
            hm->l1_from_libc ? "sysconf, power of two below" : "not reported: a guess");
    fprintf(f, "l1_ways = %ld\nl1_line_bytes = %ld\n", hm->l1_ways, hm->l1_line_bytes);
    fprintf(f, "l1_hit_cycles = %.0f         ; pointer chase inside half of it: %.2f ns\n",
            clamped("l1_hit_cycles", cycles_of(hm->l1_hit_ns)), hm->l1_hit_ns);
    fprintf(f, "l2_bytes = %ld           ; %s\n", hm->l2_bytes,
            hm->l2_from_libc ? "sysconf, power of two below" : "not reported: a guess");
    fprintf(f, "l2_ways = %ld\nline_bytes = %ld\n", hm->l2_ways, hm->line_bytes);
    fprintf(f, "l2_hit_cycles = %.0f         ; pointer chase inside half of it: %.2f ns\n",
            clamped("l2_hit_cycles", cycles_of(hm->l2_hit_ns)), hm->l2_hit_ns);
    fprintf(f, "local_ns = %.1f             ; pointer chase over 8 MB (256 MB, DRAM: %.1f ns)\n",
            clamped("local_ns", hm->local_ns), hm->dram_ns);
    fprintf(f, "remote_factor = 1\nhop_ns = 0\npage_bytes = %ld\nmigration_probability = 0\n",
            hm->page_bytes);
    fprintf(f, "node_bandwidth_gbs = %.2f    ; streaming read, best of 3 over 256 MB\n",
            clamped("node_bandwidth_gbs", hm->bandwidth_gbs));
    fprintf(f, "bandwidth_window_us = 50\n");
    /* as many misses in flight as cover the latency at the streaming rate,
     * within what a machine file may say (a loaded host measures a long
     * latency: 66 was seen, over the range) */
    double per_line_ns = (double)hm->line_bytes / hm->bandwidth_gbs;
    double outstanding = clamped("outstanding_misses", round(hm->local_ns / per_line_ns));
    fprintf(f, "outstanding_misses = %.0f      ; latency / line time at the streaming rate "
               "(%.2f ns a line), within the key's range\n",
            outstanding, per_line_ns);
    fprintf(f, "line_cycles = %.0f           ; memory not placed by the model: a local miss\n",
            clamped("line_cycles", cycles_of(hm->local_ns)));
    fprintf(f, "message_cycles = %.0f        ; malloc + copy + free of a 256-byte buffer\n",
            clamped("message_cycles", fmax(1, cycles_of(hm->message_ns))));
    fprintf(f, "lock_cycles = %.0f           ; an uncontended mutex lock and unlock\n",
            clamped("lock_cycles", fmax(1, cycles_of(hm->lock_ns))));
    /* The model overlaps a contiguous access's lines after its first,
     * outstanding_misses at a time. The host's cores move a buffer one
     * has written to the other at bulk_line_ns a line (its prefetchers),
     * some 50x faster than one line alone, which takes a round trip: the
     * first line of an access pays that (a tile's inbox, a one-point
     * message), the lines after it the stream (a tile's arrays, a batch) */
    if (hm->handoff_ns > 0 && hm->cross_bulk_line_ns > 0)
        fprintf(f, "intervention_ns = %.1f ; in one read, %.2f ns a line of 64 KB the other "
                   "core wrote x outstanding_misses (256 bytes: %.1f ns)\n"
                   "intervention_line_ns = %.1f ; one line the other core wrote: half a "
                   "round trip of turns on one flag\n\n",
                clamped("intervention_ns", hm->cross_bulk_line_ns * outstanding),
                hm->cross_bulk_line_ns, hm->cross_message_ns,
                clamped("intervention_line_ns", hm->handoff_ns));
    else
        fprintf(f, "; one core: no line passes between cores (intervention_ns left out)\n\n");
    fprintf(f, "[costs]\n; Fitted to a native run of the calibration case (see rcsim "
               "calibrate):\n; each component's ops scaled until its predicted seconds per "
               "event met\n; the measured ones.\n");
    for (int i = 0; i < nops; i++)
        fprintf(f, "%s = %llu\n", names[i], (unsigned long long)cc->cycles[i]);
    if (fclose(f) != 0 || rename(tmp, path) != 0) {
        remove(tmp);
        return rc_fail(err, "%s: cannot write", path);
    }
    return 0;
}

int calibrate_costs_of(const char *path, calib_costs *cc, double *clock_hz, rc_err *err)
{
    run_machine *m = machine_load(path, err);
    if (!m)
        return -1;
    sim_config sc;
    machine_sim_config(m, &sc);
    machine_free(m);
    for (int i = 0; cc && i < OP_COUNT; i++)
        cc->cycles[i] = sc.op_cycles[i] ? sc.op_cycles[i] : 1;
    if (clock_hz)
        *clock_hz = sc.clock_hz;
    return 0;
}

void calibrate_print_header(FILE *out)
{
    fprintf(out, "%-22s", "component");
    for (int c = 0; c < C_COUNT; c++)
        fprintf(out, " %12s", component_names[c]);
    fprintf(out, "\n");
}

void calibrate_print_rates(FILE *out, const char *what, const run_result *r)
{
    fprintf(out, "%-22s", what);
    for (int c = 0; c < C_COUNT; c++)
        fprintf(out, " %12.4g", r->rate[c]);
    fprintf(out, "\n");
}

int calibrate_passes(const run_config *cases, scene *const *scenes, const run_result *native,
                     int n, const char *path, calib_costs *cc, FILE *out, rc_err *err)
{
    assert(n >= 1 && n <= CALIB_MAX_CASES);
    /* the clock of the file (the passes change only its costs) */
    double clock_hz;
    char *text;
    size_t len;
    if (calibrate_costs_of(path, NULL, &clock_hz, err) ||
        read_file(path, CFG_MAX_BYTES, "machine file", &text, &len, err))
        return -1;
    run_result sim[CALIB_MAX_CASES];
    calib_case fit[CALIB_MAX_CASES];
    const calib_costs start = *cc;
    int status = 0;
    for (int pass = 0; pass < 4 && !status; pass++) {
        int ran = 0;
        for (; ran < n && !status; ran++) {
            /* run_execute reads the machine file as the last pass wrote it */
            status = run_execute(&cases[ran], scenes[ran], 0, NULL, &sim[ran], err);
            if (status)
                break;
            char what[40];
            snprintf(what, sizeof what, "case %d, pass %d", ran + 1, pass + 1);
            calibrate_print_rates(out, what, &sim[ran]);
            fit[ran] = (calib_case){&native[ran], &sim[ran]};
        }
        if (!status && pass < 3) {
            calibrate_fit(fit, n, clock_hz, OP_COUNT, &start, cc);
            char *fitted = calibrate_costs_text(text, cc, op_names, OP_COUNT);
            status = !fitted ? rc_fail(err, "%s: a cost of the table is not in its [costs]", path)
                             : sens_write_file(path, fitted, err);
            free(fitted);
        }
        for (int k = 0; k < ran; k++)
            run_result_free(&sim[k]);
    }
    free(text);
    return status ? -1 : 0;
}

char *calibrate_costs_text(const char *machine_text, const calib_costs *cc,
                           const char *const *names, int nops)
{
    size_t cap = strlen(machine_text) + (size_t)nops * 24 + 1, len = 0;
    char *out = malloc(cap);
    if (!out)
        return NULL;
    int in_costs = 0, replaced = 0;
    for (const char *line = machine_text; *line;) {
        const char *end = strchr(line, '\n');
        size_t n = end ? (size_t)(end - line + 1) : strlen(line);
        const char *s = line + strspn(line, " \t");
        if (*s == '[')
            in_costs = strncmp(s, "[costs]", 7) == 0;
        int op = -1;
        for (int i = 0; in_costs && i < nops && op < 0; i++) {
            size_t k = strlen(names[i]);
            if (strncmp(s, names[i], k) == 0 && s[k + strspn(s + k, " \t")] == '=')
                op = i;
        }
        if (op < 0) {
            memcpy(out + len, line, n);
            len += n;
        } else {
            /* the value, then what followed it (a comment) as it was */
            const char *v = strchr(s, '=') + 1;
            v += strspn(v, " \t");
            const char *rest = v + strcspn(v, " \t;\n");
            len += (size_t)snprintf(out + len, cap - len, "%.*s%llu", (int)(v - line), line,
                                    (unsigned long long)cc->cycles[op]);
            size_t tail = n - (size_t)(rest - line);
            memcpy(out + len, rest, tail);
            len += tail;
            replaced++;
        }
        line += n;
    }
    out[len] = '\0';
    if (replaced != nops) {
        free(out);
        return NULL;
    }
    return out;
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

/* Op counts of component c in a run, summed over its vCPUs. */
static double op_count(const run_result *sim, int c, int op)
{
    double n = 0;
    for (int v = 0; v < sim->nvcpus; v++)
        n += (double)sim->vcpu[v].region_ops[c][op];
    return n;
}

/* For each op, the component where it costs the most over all cases. */
static void op_homes(const calib_case *cases, int ncases, const uint64_t *cycles, int nops,
                     int *home)
{
    for (int op = 0; op < nops; op++) {
        double best = 0;
        home[op] = -1;
        for (int c = 0; c < C_COUNT; c++) {
            double n = 0;
            for (int k = 0; k < ncases; k++)
                n += op_count(cases[k].sim, c, op);
            if (n * (double)cycles[op] > best)
                best = n * (double)cycles[op], home[op] = c;
        }
    }
}

static double clamp_scale(double k) { return !isfinite(k) ? 1 : k < 0.01 ? 0.01 : k > 100 ? 100 : k; }

/* Solves the n x n system a x = b in place (a symmetric positive
 * definite: a Cholesky factorisation); returns -1 if it is not. */
static int solve_spd(double *a, double *b, int n)
{
    for (int j = 0; j < n; j++) {
        double d = a[j * n + j];
        for (int k = 0; k < j; k++)
            d -= a[j * n + k] * a[j * n + k];
        if (!(d > 0))
            return -1;
        a[j * n + j] = sqrt(d);
        for (int i = j + 1; i < n; i++) {
            double v = a[i * n + j];
            for (int k = 0; k < j; k++)
                v -= a[i * n + k] * a[j * n + k];
            a[i * n + j] = v / a[j * n + j];
        }
    }
    for (int i = 0; i < n; i++) { /* L y = b */
        for (int k = 0; k < i; k++)
            b[i] -= a[i * n + k] * b[k];
        b[i] /= a[i * n + i];
    }
    for (int i = n - 1; i >= 0; i--) { /* L^T x = y */
        for (int k = i + 1; k < n; k++)
            b[i] -= a[k * n + i] * b[k];
        b[i] /= a[i * n + i];
    }
    return 0;
}

/* How strongly a fitted op is held to the value it had, in units of its
 * share of the time (an op that takes 1% of a component's time is held
 * by its change of that 1%, not of its own value): small, so that what
 * the cases determine they determine, while what no case tells apart
 * (two ops always used in one ratio) moves together instead of running
 * off in opposite directions. */
#define FIT_PRIOR 1e-3

/* Component c's ops (those whose home it is) fitted to every calibration
 * case at once: with s[j] the scale of op j, each case asks that
 * sum_j a[k][j] s[j] = b[k], where a[k][j] is op j's time over the
 * measured time of case k, and b[k] what the ops must take of it (the
 * measured time less what the model holds: memory, waiting, other
 * components' ops). Least squares in
 * those relative terms (each case's error over its measured time), held
 * lightly (FIT_PRIOR) to the table the
 * passes started from, so that passes do not wander where the cases say
 * nothing; a scale that would
 * fall below the floor is held there and the rest fitted again (an
 * active set, so the fit never asks an op for negative time). Per-call
 * and per-event ops are told apart by cases with different tiles. */
static void fit_component(const calib_case *cases, int ncases, int c, const int *home,
                          double clock_hz, int nops, const calib_costs *start, calib_costs *cc)
{
    int ops[SIM_MAX_OPS], n = 0;
    for (int op = 0; op < nops; op++)
        if (home[op] == c)
            ops[n++] = op;
    double a[CALIB_MAX_CASES][SIM_MAX_OPS], b[CALIB_MAX_CASES];
    int rows = 0;
    for (int k = 0; k < ncases; k++) {
        const run_result *native = cases[k].native, *sim = cases[k].sim;
        if (!native->events[c] || !sim->events[c])
            continue;
        double ev = (double)sim->events[c], mine = 0;
        for (int j = 0; j < n; j++)
            mine += a[rows][j] = op_count(sim, c, ops[j]) * (double)cc->cycles[ops[j]] / ev;
        if (!(mine > 0))
            continue;
        /* relative to the measured time: a case whose memory alone takes
         * longer than the host did asks the ops for less than nothing, and
         * weighs no more than any other case for it */
        double want = native->seconds[c] / (double)native->events[c] * clock_hz;
        double held = sim->seconds[c] / ev * clock_hz - mine;
        if (!(want > 0))
            continue;
        for (int j = 0; j < n; j++)
            a[rows][j] /= want;
        b[rows] = (want - held) / want;
        rows++;
    }
    if (!rows)
        return;
    double s[SIM_MAX_OPS], prior[SIM_MAX_OPS];
    for (int j = 0; j < n; j++) { /* FIT_PRIOR x the op's mean square share */
        prior[j] = 0;
        for (int k = 0; k < rows; k++)
            prior[j] += a[k][j] * a[k][j] / rows;
        prior[j] = FIT_PRIOR * (prior[j] > 0 ? prior[j] : 1);
    }
    int floored[SIM_MAX_OPS] = {0};
    for (int round = 0; round <= n; round++) {
        double m[SIM_MAX_OPS * SIM_MAX_OPS] = {0}, rhs[SIM_MAX_OPS];
        for (int i = 0; i < n; i++) {
            /* held to the start's value: s = start / now */
            rhs[i] = floored[i] ? 0.01
                                : prior[i] * (double)start->cycles[ops[i]] / (double)cc->cycles[ops[i]];
            m[i * n + i] = floored[i] ? 1 : prior[i];
            for (int k = 0; k < rows && !floored[i]; k++) {
                double left = b[k]; /* what the free ops must make up */
                for (int j = 0; j < n; j++)
                    if (floored[j])
                        left -= a[k][j] * 0.01;
                rhs[i] += a[k][i] * left;
                for (int j = 0; j < n; j++)
                    if (!floored[j])
                        m[i * n + j] += a[k][i] * a[k][j];
            }
        }
        if (solve_spd(m, rhs, n))
            return; /* cannot happen with the prior on the diagonal */
        int worst = -1;
        for (int i = 0; i < n; i++) {
            s[i] = rhs[i];
            if (!floored[i] && s[i] < 0.01 && (worst < 0 || s[i] < s[worst]))
                worst = i;
        }
        if (worst < 0)
            break;
        floored[worst] = 1;
    }
    for (int j = 0; j < n; j++) {
        double scaled = round((double)cc->cycles[ops[j]] * clamp_scale(s[j]));
        cc->cycles[ops[j]] = scaled < 1 ? 1 : (uint64_t)scaled;
    }
}

void calibrate_fit(const calib_case *cases, int ncases, double clock_hz, int nops,
                   const calib_costs *start, calib_costs *cc)
{
    assert(ncases >= 1 && ncases <= CALIB_MAX_CASES);
    int home[SIM_MAX_OPS];
    op_homes(cases, ncases, cc->cycles, nops, home);
    for (int c = 0; c < C_COUNT; c++)
        fit_component(cases, ncases, c, home, clock_hz, nops, start, cc);
}
