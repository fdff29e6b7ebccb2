/* test_engine_sched.c - the engine's scheduling under the vCPUs: fibers
 * and the host threads they share, native threads pinned, a million
 * events at one virtual time, long runs and idle vCPUs, a vCPU blocked
 * forever, locks in virtual-time order, and the heap of parked vCPUs. */
#define _GNU_SOURCE /* pthread_getaffinity_np */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <cmocka.h>

#include <math.h>
#include <pthread.h>
#include <sched.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "rng.h"
#include "sim.h"
#include "helpers.h"
#include "engine_config.h"
#include "sim_internal.h" /* the scheduler's heap, tested on its own */

/* Each vCPU's mailbox and its clock at the end; a board the vCPUs read
 * where a wait is wanted. */
static sim_mailbox *box[64];
static double end_clock[64];
static sim_board *cam_board;

/* ---- fibers, and the host threads under the vCPUs ---- */

static fiber home, fa, fb;
static int trail[8], ntrail;

/* Each keeps a local across switches: its own stack survives the other's. */
static void fiber_a(void *arg)
{
    int local = *(int *)arg;
    trail[ntrail++] = local;
    fiber_switch(&fa, &fb);
    local += 10;
    trail[ntrail++] = local;
    fiber_switch(&fa, &fb);
    assert_true(0); /* b exits to home: never resumed */
}

static void fiber_b(void *arg)
{
    int local = *(int *)arg;
    trail[ntrail++] = local;
    fiber_switch(&fb, &fa);
    local += 20;
    trail[ntrail++] = local;
    fiber_exit(&fb, &home);
}

static void fibers_switch_and_keep_their_stacks(void **state)
{
    (void)state;
    int one = 1, two = 2;
    ntrail = 0;
    fiber_of_thread(&home);
    assert_int_equal(fiber_new(&fa, fiber_a, &one), 0);
    assert_int_equal(fiber_new(&fb, fiber_b, &two), 0);
    fiber_switch(&home, &fa);
    const int want[] = {1, 2, 11, 22};
    assert_int_equal(ntrail, 4);
    for (int i = 0; i < 4; i++)
        assert_int_equal(trail[i], want[i]);
    fiber_free(&fa);
    fiber_free(&fb);
}

#define HOP_VCPUS 64
static pthread_mutex_t hop_mu = PTHREAD_MUTEX_INITIALIZER;
static pthread_t hop_threads[HOP_VCPUS * 8];
static int hop_nthreads, hop_moved[HOP_VCPUS];

/* The host thread running the calling vCPU, noted among those seen. */
static pthread_t note_thread(void)
{
    pthread_t me = pthread_self();
    pthread_mutex_lock(&hop_mu);
    int known = 0;
    for (int i = 0; i < hop_nthreads; i++)
        known |= pthread_equal(hop_threads[i], me);
    if (!known && hop_nthreads < HOP_VCPUS * 8)
        hop_threads[hop_nthreads++] = me;
    pthread_mutex_unlock(&hop_mu);
    return me;
}

static void hopper(int id, void *arg)
{
    (void)arg;
    pthread_t first = note_thread();
    while (sim_running()) {
        sim_compute(0, 50 + (uint64_t)id);
        sim_msg *m = sim_take_all(box[id]); /* blocking: a hand-off */
        sim_msg_free(m);
        if (!pthread_equal(note_thread(), first))
            hop_moved[id] = 1;
    }
}

/* Simulated vCPUs run on at most host_threads host threads, not one
 * each (with a thread per vCPU, 64 threads were seen here). */
static void vcpus_share_the_host_threads(void **state)
{
    (void)state;
    for (int ht = 1; ht <= 2; ht++) {
        hop_nthreads = 0;
        memset(hop_moved, 0, sizeof hop_moved);
        for (int i = 0; i < HOP_VCPUS; i++)
            box[i] = sim_mailbox_new();
        sim_config c = config(HOP_VCPUS, ht, 100000);
        sim_machine *m = sim_simulated_new(&c);
        assert_int_equal(sim_run(m, hopper, NULL), 0);
        sim_free(m);
        for (int i = 0; i < HOP_VCPUS; i++)
            sim_mailbox_free(box[i]);
        int moved = 0;
        for (int i = 0; i < HOP_VCPUS; i++)
            moved += hop_moved[i];
        /* how many of them the host lets run, and which vCPU moves, is
         * the host's timing: only the bound is certain */
        assert_true(hop_nthreads >= 1 && hop_nthreads <= ht);
        if (ht == 1)
            assert_int_equal(moved, 0);
    }
}

/* Natively each vCPU's thread is pinned: vCPU i to the i-th CPU the
 * process may run on, cyclically (so that no two native runs differ in
 * which thread the kernel moved where). */
#define PIN_VCPUS 5
static int pinned_to[PIN_VCPUS], pinned_count[PIN_VCPUS];

static void report_pin(int id, void *arg)
{
    (void)arg;
    cpu_set_t mine;
    CPU_ZERO(&mine);
    if (pthread_getaffinity_np(pthread_self(), sizeof mine, &mine) != 0)
        return;
    pinned_count[id] = CPU_COUNT(&mine);
    for (int cpu = 0; cpu < CPU_SETSIZE; cpu++)
        if (CPU_ISSET(cpu, &mine))
            pinned_to[id] = cpu;
}

static void native_threads_are_pinned(void **state)
{
    (void)state;
    cpu_set_t allowed;
    CPU_ZERO(&allowed);
    assert_int_equal(sched_getaffinity(0, sizeof allowed, &allowed), 0);
    int cpus[CPU_SETSIZE], n = 0;
    for (int cpu = 0; cpu < CPU_SETSIZE; cpu++)
        if (CPU_ISSET(cpu, &allowed))
            cpus[n++] = cpu;
    sim_config c = config(PIN_VCPUS, 0, 0.01);
    sim_machine *m = sim_native_new(&c);
    assert_non_null(m);
    assert_int_equal(sim_run(m, report_pin, NULL), 0);
    sim_free(m);
    for (int i = 0; i < PIN_VCPUS; i++) {
        assert_int_equal(pinned_count[i], 1);
        assert_int_equal(pinned_to[i], cpus[i % n]);
    }
}

/* ---- a million events at one virtual time ---- */

#define SENDERS 4
#define PER_SENDER 250000

static int order_ok;
static long received;

static void flood(int id, void *arg)
{
    (void)arg;
    if (id > 0) {
        for (uint64_t i = 0; i < PER_SENDER; i++)
            sim_post(box[0], &i, sizeof i); /* message_cycles 0: all at t = 0 */
        return;
    }
    sim_sleep_until(1);
    sim_msg *m = sim_take_all(box[0]);
    int last_from = -1;
    uint64_t last_seq = 0;
    order_ok = 1;
    received = 0;
    while (m) {
        sim_msg *next = m->next;
        uint64_t i;
        memcpy(&i, m->data, 8);
        if (m->stamp != 0 || m->from < last_from ||
            (m->from == last_from && m->seq <= last_seq))
            order_ok = 0;
        if (m->from != last_from && i != 0)
            order_ok = 0; /* each sender's first message comes first */
        last_from = m->from;
        last_seq = m->seq;
        received++;
        sim_msg_free(m);
        m = next;
    }
}

static void million_ties_break_by_id_and_sequence(void **state)
{
    (void)state;
    for (int ht = 1; ht <= 2; ht++) {
        box[0] = sim_mailbox_new();
        sim_config c = config(SENDERS + 1, ht, 10);
        c.message_cycles = 0;
        sim_machine *m = sim_simulated_new(&c);
        assert_int_equal(sim_run(m, flood, NULL), 0);
        assert_int_equal(received, (long)SENDERS * PER_SENDER);
        assert_true(order_ok);
        sim_free(m);
        sim_mailbox_free(box[0]);
    }
}

/* Three senders whose posts interleave in virtual time, and (each waits on
 * a board before it posts) in host time too, 150 messages in all: enough
 * that a take merges the senders' runs instead of sorting them. The reader must get every message
 * once, in stamp order (time, then sender, then sequence), with each
 * sender's own messages in the order it sent them. */
#define MERGE_SENDERS 3
#define MERGE_EACH 50

static int merge_ok, merge_switches;
static long merge_got;

static void interleave(int id, void *arg)
{
    (void)arg;
    if (id > 0) {
        sim_compute(0, (uint64_t)id);
        for (uint64_t i = 0; i < MERGE_EACH; i++) {
            uint64_t val;
            sim_board_read(cam_board, &val); /* a wait: posts arrive interleaved */
            sim_post(box[0], &i, sizeof i);
            sim_compute(0, 7);
        }
        return;
    }
    sim_sleep_until(100000);
    sim_msg *m = sim_take_all(box[0]);
    uint64_t next_of[MERGE_SENDERS + 1] = {0}, last_t = 0, last_seq = 0;
    int last_from = -1;
    merge_ok = 1;
    merge_got = 0;
    merge_switches = 0;
    while (m) {
        sim_msg *next = m->next;
        uint64_t i;
        memcpy(&i, m->data, sizeof i);
        int later = m->stamp > last_t ||
                    (m->stamp == last_t && (m->from > last_from ||
                                            (m->from == last_from && m->seq > last_seq)));
        if ((merge_got > 0 && !later) || m->from < 1 || m->from > MERGE_SENDERS ||
            i != next_of[m->from]++)
            merge_ok = 0;
        merge_switches += merge_got > 0 && m->from != last_from;
        last_t = m->stamp, last_from = m->from, last_seq = m->seq;
        merge_got++;
        sim_msg_free(m);
        m = next;
    }
}

static void take_merges_senders_in_stamp_order(void **state)
{
    (void)state;
    for (int ht = 1; ht <= 2; ht++) {
        box[0] = sim_mailbox_new();
        cam_board = sim_board_new(sizeof(uint64_t));
        sim_config c = config(MERGE_SENDERS + 1, ht, 10);
        sim_machine *m = sim_simulated_new(&c);
        assert_int_equal(sim_run(m, interleave, NULL), 0);
        assert_int_equal(merge_got, (long)MERGE_SENDERS * MERGE_EACH);
        assert_true(merge_ok);
        /* interleaved, not one sender after another */
        assert_true(merge_switches > MERGE_EACH);
        sim_free(m);
        sim_mailbox_free(box[0]);
        sim_board_free(cam_board);
    }
}

/* ---- long runs and idle vCPUs ---- */

static void long_and_idle(int id, void *arg)
{
    (void)arg;
    if (id == 0) {
        sim_region_begin(0);
        sim_compute(0, 1000000000000ULL); /* 10^12 cycles in one go */
        sim_region_end(0, 1);
    } else {
        sim_sleep_until(999999999990.0 / 4e8); /* idle nearly all the run */
        sim_compute(0, 3);
    }
    end_clock[id] = sim_now();
}

static void trillion_cycles_and_idle_vcpus(void **state)
{
    (void)state;
    sim_config c = config(2, 2, 2e12);
    c.clock_hz = 4e8; /* 400 MHz: 2500 virtual seconds */
    sim_machine *m = sim_simulated_new(&c);
    assert_int_equal(sim_run(m, long_and_idle, NULL), 0);
    const sim_result *r = sim_result_of(m);
    assert_int_equal(r->end_cycles, 1000000000000ULL);
    assert_true(fabs(r->elapsed - 2500.0) < 1e-9);
    assert_true(fabs(r->per_vcpu[0].seconds[0] - 2500.0) < 1e-9);
    /* the idle vCPU woke 10 cycles before the end and worked 3 */
    assert_true(end_clock[1] * 4e8 == 1000000000000.0 - 10 + 3);
    assert_true(fabs(r->per_vcpu[1].busy_seconds - 3 / 4e8) < 1e-12);
    sim_free(m);
}

/* A sleep past what a clock can hold ends at 2^62 cycles, and the work
 * after it still counts; work past the end of 64 bits stops the clock
 * there: it never wraps to a small time. */
static int far_huge;

static void sleep_past_the_clock(int id, void *arg)
{
    (void)id;
    (void)arg;
    sim_sleep_until(1e300);
    sim_compute(0, 5);
    if (far_huge) {
        sim_compute(0, UINT64_MAX / 2);
        sim_compute(0, UINT64_MAX / 2);
        sim_compute(0, UINT64_MAX);
    }
}

static void clocks_never_wrap(void **state)
{
    (void)state;
    sim_config c = config(1, 1, 1e300);
    far_huge = 0;
    sim_machine *m = sim_simulated_new(&c);
    assert_int_equal(sim_run(m, sleep_past_the_clock, NULL), 0);
    assert_true(sim_result_of(m)->end_cycles == ((uint64_t)1 << 62) + 5);
    assert_true(sim_result_of(m)->per_vcpu[0].busy_seconds == 5);
    sim_free(m);
    far_huge = 1;
    m = sim_simulated_new(&c);
    assert_int_equal(sim_run(m, sleep_past_the_clock, NULL), 0);
    assert_int_equal(sim_result_of(m)->end_cycles, UINT64_MAX);
    sim_free(m);
}

/* ---- blocked forever ---- */

static sim_lock *lk;

static void hog(int id, void *arg)
{
    (void)arg;
    if (id == 0) {
        sim_lock_acquire(lk);
        sim_compute(0, 10);
        return; /* never releases */
    }
    sim_compute(0, 100);
    sim_lock_acquire(lk); /* would wait forever */
    sim_lock_release(lk);
}

static void hold_and_block(int id, void *arg)
{
    (void)arg;
    sim_lock_acquire(lk);
    sim_compute(0, 10 + (uint64_t)id);
    sim_msg *m = sim_take_all(box[0]); /* a blocking call while holding: misuse */
    (void)m;
    sim_lock_release(lk);
}

static void blocked_forever_is_an_error(void **state)
{
    (void)state;
    lk = sim_lock_new();
    sim_config c = config(2, 2, 1e6);
    sim_machine *m = sim_simulated_new(&c);
    assert_int_equal(sim_run(m, hog, NULL), -1);
    const char *e = sim_result_of(m)->error;
    if (!strstr(e, "vCPU 0 finished while holding a lock") && !strstr(e, "blocked forever"))
        fail_msg("unexpected error '%s'", e);
    sim_free(m);
    sim_lock_free(lk);

    lk = sim_lock_new();
    box[0] = sim_mailbox_new();
    m = sim_simulated_new(&c);
    assert_int_equal(sim_run(m, hold_and_block, NULL), -1);
    assert_non_null(strstr(sim_result_of(m)->error, "while holding a lock"));
    sim_free(m);
    sim_mailbox_free(box[0]);
    sim_lock_free(lk);
}

/* ---- locks are granted in virtual-time order ---- */

static int grant_order[8], ngrants;

static void contend(int id, void *arg)
{
    (void)arg;
    /* later ids ask earlier: vCPU 3 at t=10, 2 at 20, 1 at 30, 0 at 40 */
    sim_compute(0, (uint64_t)(40 - 10 * id));
    sim_lock_acquire(lk);
    grant_order[ngrants++] = id;
    sim_compute(0, 100);
    sim_lock_release(lk);
    end_clock[id] = sim_now();
}

static void locks_in_time_order(void **state)
{
    (void)state;
    for (int ht = 1; ht <= 3; ht++) {
        lk = sim_lock_new();
        ngrants = 0;
        sim_config c = config(4, ht, 1e6);
        c.lock_cycles = 0;
        sim_machine *m = sim_simulated_new(&c);
        assert_int_equal(sim_run(m, contend, NULL), 0);
        assert_int_equal(grant_order[0], 3);
        assert_int_equal(grant_order[1], 2);
        assert_int_equal(grant_order[2], 1);
        assert_int_equal(grant_order[3], 0);
        /* each waits for the one before: 10+100, then +100 ... */
        assert_true(end_clock[3] == 110 && end_clock[2] == 210 && end_clock[1] == 310 &&
                    end_clock[0] == 410);
        sim_free(m);
        sim_lock_free(lk);
    }
}

/* ---- the scheduler's heap of parked vCPUs ---- */

/* The smallest and the smallest but one (clock, id) of the vCPUs marked
 * in, by looking at every one. */
static void brute_two(vcpu *v, const int *in, int n, vcpu **a, vcpu **b)
{
    *a = *b = NULL;
    for (int i = 0; i < n; i++) {
        if (!in[i])
            continue;
        uint64_t c = atomic_load(&v[i].clock);
        if (!*a || c < atomic_load(&(*a)->clock)) /* ids ascend: ties keep the first */
            *b = *a, *a = &v[i];
        else if (!*b || c < atomic_load(&(*b)->clock))
            *b = &v[i];
    }
}

/* Random pushes, removals and clock rises, with many equal clocks: after
 * each, the heap's top and second are what a scan of all finds. */
static void heap_orders_by_clock_then_id(void **state)
{
    (void)state;
    enum { N = 40 };
    vcpu *v = calloc(N, sizeof *v);
    int in[N] = {0};
    vheap h;
    assert_int_equal(vheap_init(&h, N), 0);
    for (int i = 0; i < N; i++) {
        v[i].id = i;
        atomic_init(&v[i].clock, 0);
    }
    rng r = {7};
    for (int step = 0; step < 20000; step++) {
        int i = (int)(rng_next(&r) % N), op = (int)(rng_next(&r) % 3);
        if (!in[i]) {
            vheap_push(&h, &v[i]);
            in[i] = 1;
        } else if (op == 0) {
            vheap_remove(&h, &v[i]);
            in[i] = 0;
        } else {
            /* small steps: clocks often tie, and then the id decides */
            atomic_store(&v[i].clock, atomic_load(&v[i].clock) + rng_next(&r) % 3);
            vheap_fix(&h, &v[i]);
        }
        vcpu *a, *b;
        brute_two(v, in, N, &a, &b);
        assert_ptr_equal(vheap_top(&h), a);
        assert_ptr_equal(vheap_second(&h), b);
    }
    vheap_free(&h);
    free(v);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(fibers_switch_and_keep_their_stacks),
        cmocka_unit_test(vcpus_share_the_host_threads),
        cmocka_unit_test(native_threads_are_pinned),
        cmocka_unit_test(million_ties_break_by_id_and_sequence),
        cmocka_unit_test(take_merges_senders_in_stamp_order),
        cmocka_unit_test(trillion_cycles_and_idle_vcpus),
        cmocka_unit_test(clocks_never_wrap),
        cmocka_unit_test(blocked_forever_is_an_error),
        cmocka_unit_test(locks_in_time_order),
        cmocka_unit_test(heap_orders_by_clock_then_id),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
