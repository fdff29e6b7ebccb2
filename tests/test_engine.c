/* test_engine.c - the discrete-event engine on small synthetic programs:
 * a hand-computed case, ties at one cycle, free regions, determinism
 * whatever host_threads is, and the declared parties of a lookahead. */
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

/* ---- a case computed by hand ---- */

static sim_mailbox *box[64];
static double end_clock[64];
static int seen[64][4];
static uint64_t seen_stamp[64][4];
static size_t seen_bytes[64][4]; /* of the last message taken, and its first word */
static uint64_t seen_word[64][4];

static int take_count(int id, int slot)
{
    int n = 0;
    sim_msg *m = sim_take_all(box[id]);
    while (m) {
        sim_msg *next = m->next;
        seen_stamp[id][slot] = m->stamp;
        seen_bytes[id][slot] = m->bytes;
        if (m->bytes >= 8)
            memcpy(&seen_word[id][slot], m->data, 8);
        n++;
        sim_msg_free(m);
        m = next;
    }
    seen[id][slot] = n;
    return n;
}

static void three(int id, void *arg)
{
    (void)arg;
    uint64_t x = 42;
    if (id == 0) {
        sim_compute(0, 100);       /* 100 */
        sim_post(box[1], &x, 8);   /* stamped 100, then 110 */
        sim_compute(0, 50);        /* 160 */
    } else if (id == 1) {
        sim_compute(0, 30);        /* 30 */
        take_count(1, 0);          /* at 30: the post of 100 is not visible */
        sim_sleep_until(200);      /* 200 */
        take_count(1, 1);          /* at 200: it is */
        sim_region_begin(0);
        sim_compute(0, 5);         /* 205 */
        sim_region_end(0, 5);
        /* filled in place, in room for more than it sends: posted and
         * charged as sim_post's copy would be */
        sim_msg *out = sim_msg_alloc(64);
        memcpy(out->data, &x, 8);
        sim_post_msg(box[2], out, 8); /* stamped 205, then 215 */
    } else {
        sim_sleep_until(300);      /* 300 */
        take_count(2, 0);          /* the post of 205 */
        sim_compute(0, 7);         /* 307 */
    }
    end_clock[id] = sim_now();
}

/* Three vCPUs with a mailbox each, on ht host threads: the machine after
 * the run (the caller frees it and the boxes with end_three). */
static sim_machine *run_three(int ht, sim_vcpu_fn fn)
{
    for (int i = 0; i < 3; i++)
        box[i] = sim_mailbox_new();
    memset(seen, 0, sizeof seen);
    sim_config c = config(3, ht, 1e9);
    sim_machine *m = sim_simulated_new(&c);
    assert_int_equal(sim_run(m, fn, NULL), 0);
    return m;
}

static void end_three(sim_machine *m)
{
    sim_free(m);
    for (int i = 0; i < 3; i++)
        sim_mailbox_free(box[i]);
}

static void hand_computed_clocks(void **state)
{
    (void)state;
    for (int ht = 1; ht <= 3; ht++) {
        sim_machine *m = run_three(ht, three);
        const sim_result *r = sim_result_of(m);
        assert_true(end_clock[0] == 160 && end_clock[1] == 215 && end_clock[2] == 307);
        assert_int_equal(seen[1][0], 0);
        assert_int_equal(seen[1][1], 1);
        assert_int_equal(seen_stamp[1][1], 100);
        assert_int_equal(seen[2][0], 1);
        assert_int_equal(seen_stamp[2][0], 205);
        assert_int_equal(seen_bytes[2][0], 8);
        assert_int_equal(seen_word[2][0], 42);
        assert_int_equal(seen_bytes[1][1], 8);
        assert_int_equal(seen_word[1][1], 42);
        assert_int_equal(r->end_cycles, 307);
        assert_true(r->elapsed == 307);
        assert_true(r->per_vcpu[1].busy_seconds == 215 - 170); /* slept 30 -> 200 */
        assert_true(r->per_vcpu[2].busy_seconds == 7);
        assert_true(r->per_vcpu[1].seconds[0] == 5 && r->per_vcpu[1].events[0] == 5);
        assert_int_equal(r->per_vcpu[0].messages_sent, 1);
        end_three(m);
    }
}

/* ---- ties at one cycle ---- */

/* Two vCPUs at the same cycle: the lower id goes first (order.c's key is
 * (time, vCPU)). vCPU 1 posts to 0 and 2 at cycle 100 (the second post
 * stamped 110, after the first one's message_cycles); vCPU 0 takes at
 * 100 and must not see a post of (100, 1); vCPU 2 takes at 110 and sees
 * the one of (110, 1). */
static void same_cycle(int id, void *arg)
{
    (void)arg;
    uint64_t x = 7;
    sim_compute(0, 100);
    if (id == 1) {
        sim_post(box[0], &x, 8);
        sim_post(box[2], &x, 8);
    } else if (id == 0) {
        take_count(0, 0);
        sim_sleep_until(200);
        take_count(0, 1);
    } else {
        sim_compute(0, 10);
        take_count(2, 0);
    }
}

static void ties_at_one_cycle_go_by_id(void **state)
{
    (void)state;
    for (int ht = 1; ht <= 3; ht++) {
        sim_machine *m = run_three(ht, same_cycle);
        assert_int_equal(seen[0][0], 0); /* (100, 1) is after (100, 0) */
        assert_int_equal(seen[0][1], 1);
        assert_int_equal(seen[2][0], 1); /* (110, 1) is before (110, 2) */
        assert_int_equal(seen_stamp[2][0], 110);
        end_three(m);
    }
}

/* ---- time always advances ---- */

/* On a machine where everything is free, a region still takes a cycle
 * (machine.c): a loop of regions moves the clock, so a run whose work is
 * all free cannot spin at time 0. */
static double free_clock;

static void free_work(int id, void *arg)
{
    (void)id;
    (void)arg;
    for (int i = 0; i < 1000; i++) {
        sim_region_begin(0);
        sim_compute(0, 3);
        sim_region_end(0, 1);
    }
    free_clock = sim_now();
}

static void free_regions_take_a_cycle(void **state)
{
    (void)state;
    sim_config c = config(1, 1, 1e9);
    c.op_cycles[0] = 0;
    c.message_cycles = 0;
    sim_machine *m = sim_simulated_new(&c);
    assert_int_equal(sim_run(m, free_work, NULL), 0);
    assert_true(free_clock == 1000);
    assert_true(sim_result_of(m)->per_vcpu[0].seconds[0] == 1000);
    sim_free(m);
}

/* ---- determinism under load ---- */

static uint64_t digest[64];
static int nv;

/* Takes vCPU id's box and folds what came into its digest. */
static void digest_taken(int id)
{
    sim_msg *m = sim_take_all(box[id]);
    while (m) {
        sim_msg *next = m->next;
        uint64_t x;
        memcpy(&x, m->data, 8);
        digest[id] = digest[id] * 31 + x + (uint64_t)m->from + m->stamp;
        sim_msg_free(m);
        m = next;
    }
}

static void chatter(int id, void *arg)
{
    (void)arg;
    rng r = {(uint64_t)id * 7919 + 1};
    while (sim_running()) {
        sim_compute(0, 100 + rng_next(&r) % 1000);
        int dest = (int)(rng_next(&r) % (uint64_t)nv);
        uint64_t val = rng_next(&r);
        sim_post(box[dest], &val, sizeof val);
        if (rng_next(&r) % 5 == 0)
            sim_sleep_until(sim_now() + (double)(rng_next(&r) % 3000));
        digest_taken(id);
    }
    digest[id] = digest[id] * 31 + (uint64_t)sim_now();
}

static sim_board *cam_board;

/* Runs fn on n vCPUs, each with its box (and one board), in sync mode
 * sync; declare: the boxes' parties are the pairs (2k, 2k + 1) and vCPU 0
 * alone writes the board. The end clock and every digest, hashed. */
static uint64_t run_boxes(sim_vcpu_fn fn, int n, int ht, int sync, int declare)
{
    nv = n;
    memset(digest, 0, sizeof digest);
    cam_board = sim_board_new(sizeof(uint64_t));
    int writer = 0;
    assert_true(!declare || sim_board_writers(cam_board, &writer, 1) == 0);
    for (int i = 0; i < n; i++) {
        box[i] = sim_mailbox_new();
        int both[2] = {i, i ^ 1};
        assert_true(!declare || sim_mailbox_parties(box[i], both, 2) == 0);
    }
    sim_config c = config(n, ht, 200000);
    c.sync = sync;
    c.quantum = 5000;
    sim_machine *m = sim_simulated_new(&c);
    assert_int_equal(sim_run(m, fn, NULL), 0);
    uint64_t h = sim_result_of(m)->end_cycles;
    for (int i = 0; i < n; i++)
        h = h * 1000003 + digest[i];
    sim_free(m);
    for (int i = 0; i < n; i++)
        sim_mailbox_free(box[i]);
    sim_board_free(cam_board);
    return h;
}

static uint64_t run_chatter(int n, int ht, int sync) { return run_boxes(chatter, n, ht, sync, 0); }

/* A regression test too: posts once moved the clock before the message
 * was in the box, and a reader could slip past it with 2 host threads. */
static void same_results_for_any_host_threads(void **state)
{
    (void)state;
    const int sizes[] = {1, 8, 64};
    for (int k = 0; k < 3; k++)
        for (int sync = SIM_EXACT; sync <= SIM_QUANTUM; sync++) {
            uint64_t ref = run_chatter(sizes[k], 1, sync);
            for (int rep = 0; rep < 4; rep++)
                assert_true(run_chatter(sizes[k], 2, sync) == ref);
            assert_true(run_chatter(sizes[k], 3, sync) == ref);
        }
}

/* ---- declared parties and writers: a lookahead, the same results ---- */

/* vCPUs in pairs (2k, 2k + 1) talk only to each other; vCPU 0 alone
 * writes the board that all read. */
static void pairs(int id, void *arg)
{
    (void)arg;
    rng r = {(uint64_t)id * 7919 + 1};
    int partner = id ^ 1;
    while (sim_running()) {
        sim_compute(0, 100 + rng_next(&r) % 1000);
        uint64_t val = rng_next(&r);
        sim_post(box[rng_next(&r) % 2 ? partner : id], &val, sizeof val);
        if (id == 0 && rng_next(&r) % 3 == 0)
            sim_board_write(cam_board, &val);
        if (rng_next(&r) % 5 == 0)
            sim_sleep_until(sim_now() + (double)(rng_next(&r) % 3000));
        uint64_t b = 0, ver = sim_board_read(cam_board, &b);
        digest[id] = digest[id] * 31 + b + ver;
        if (rng_next(&r) % 7 == 0)
            digest[id] = digest[id] * 31 + sim_mailbox_pending_bytes(box[partner]);
        digest_taken(id);
    }
    digest[id] = digest[id] * 31 + (uint64_t)sim_now();
}

static uint64_t run_pairs(int n, int ht, int sync, int declare)
{
    return run_boxes(pairs, n, ht, sync, declare);
}

static void declared_parties_give_the_same_results(void **state)
{
    (void)state;
    const int sizes[] = {2, 8, 64};
    for (int k = 0; k < 3; k++)
        for (int sync = SIM_EXACT; sync <= SIM_QUANTUM; sync++) {
            uint64_t ref = run_pairs(sizes[k], 1, sync, 0);
            for (int ht = 1; ht <= 3; ht++)
                assert_true(run_pairs(sizes[k], ht, sync, 1) == ref);
            assert_true(run_pairs(sizes[k], 2, sync, 0) == ref);
        }
}

/* What vCPU 1 saw of vCPU 2's progress (host memory, outside the
 * machine) at its board read and at its take. */
static int laggard_steps, steps_seen[2];

static void sender_reader_laggard(int id, void *arg)
{
    (void)arg;
    uint64_t val = 42;
    if (id == 0) {
        sim_post(box[0], &val, sizeof val);
        sim_board_write(cam_board, &val);
        sim_compute(0, 1000000);
    } else if (id == 1) {
        sim_compute(0, 1000);
        sim_board_read(cam_board, &val);
        steps_seen[0] = laggard_steps;
        sim_msg *m = sim_take_all(box[0]);
        steps_seen[1] = laggard_steps;
        assert_non_null(m);
        sim_msg_free(m);
    } else {
        for (int i = 0; i < 1000; i++) {
            sim_compute(0, 10);
            laggard_steps++;
        }
    }
}

/* One host thread runs vCPU 0 to its end, then vCPU 1 (the smaller id
 * at clock 0). vCPU 1's board read and take at cycle 1,000 need only
 * vCPU 0 to be past them when declared, so they do not wait for vCPU 2,
 * which has not run yet; undeclared, vCPU 1 waits until vCPU 2 (which
 * never blocks) has run to its end. */
static void a_wait_is_for_the_declared_only(void **state)
{
    (void)state;
    for (int declare = 0; declare < 2; declare++) {
        cam_board = sim_board_new(sizeof(uint64_t));
        box[0] = sim_mailbox_new();
        int zero = 0, both[2] = {0, 1};
        if (declare) {
            assert_int_equal(sim_board_writers(cam_board, &zero, 1), 0);
            assert_int_equal(sim_mailbox_parties(box[0], both, 2), 0);
        }
        laggard_steps = 0;
        sim_config c = config(3, 1, 1e7);
        sim_machine *m = sim_simulated_new(&c);
        assert_int_equal(sim_run(m, sender_reader_laggard, NULL), 0);
        assert_int_equal(laggard_steps, 1000);
        assert_int_equal(steps_seen[0], declare ? 0 : 1000);
        assert_int_equal(steps_seen[1], declare ? 0 : 1000);
        sim_free(m);
        sim_mailbox_free(box[0]);
        sim_board_free(cam_board);
    }
}

static void trespass(int id, void *arg)
{
    (void)arg;
    uint64_t val = 7;
    sim_compute(0, 10);
    if (id == *(const int *)arg)
        sim_post(box[0], &val, sizeof val);
    if (id == 1)
        sim_board_write(cam_board, &val);
}

static void undeclared_use_fails_the_run(void **state)
{
    (void)state;
    int both[2] = {0, 1}, zero = 0, bad[2] = {0, -1};
    cam_board = sim_board_new(sizeof(uint64_t));
    box[0] = sim_mailbox_new();
    assert_int_equal(sim_mailbox_parties(box[0], both, 0), -1);
    assert_int_equal(sim_mailbox_parties(box[0], bad, 2), -1);
    assert_int_equal(sim_mailbox_parties(box[0], both, 2), 0);
    assert_int_equal(sim_board_writers(cam_board, &zero, 1), 0);
    sim_config c = config(3, 2, 1e6);
    int poster = 2; /* not a party */
    sim_machine *m = sim_simulated_new(&c);
    assert_int_equal(sim_run(m, trespass, &poster), -1);
    const char *e = sim_result_of(m)->error;
    if (!strstr(e, "vCPU 2 used a mailbox") && !strstr(e, "vCPU 1 used a board"))
        fail_msg("unexpected error '%s'", e);
    sim_free(m);
    poster = 1; /* a party: only the board write is wrong */
    m = sim_simulated_new(&c);
    assert_int_equal(sim_run(m, trespass, &poster), -1);
    assert_non_null(strstr(sim_result_of(m)->error, "vCPU 1 used a board that it was not declared"));
    sim_free(m);
    sim_mailbox_free(box[0]);
    sim_board_free(cam_board);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(hand_computed_clocks),
        cmocka_unit_test(ties_at_one_cycle_go_by_id),
        cmocka_unit_test(free_regions_take_a_cycle),
        cmocka_unit_test(same_results_for_any_host_threads),
        cmocka_unit_test(declared_parties_give_the_same_results),
        cmocka_unit_test(a_wait_is_for_the_declared_only),
        cmocka_unit_test(undeclared_use_fails_the_run),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
