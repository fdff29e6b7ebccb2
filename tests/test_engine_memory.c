/* test_engine_memory.c - what the engine hands the memory model: a
 * buffer freed by another vCPU than its sender, empty takes, buffers that
 * go back to their sender, the address map's lookups, allocations'
 * colours, and the work that hides lines in flight. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <cmocka.h>

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "rng.h"
#include "sim.h"
#include "helpers.h"
#include "engine_config.h"
#include "sim_internal.h" /* the address map, tested on its own */

static double took[4];

/* Allocations start at a different 128-byte colour of their first 16 KB
 * page each, 128 in a row all different, and still never share a page:
 * 128 arrays of 1 KB, each from its own page on, at 128 distinct offsets
 * (a 1 MB 8-way cache of 64-byte lines then sees their first lines in
 * 128 sets, not in 8). */
static void allocations_take_colours(void **state)
{
    (void)state;
    sim_memory_reset();
    enum { N = 128 };
    char *p[N];
    int colour_seen[N] = {0};
    uint64_t last_end = 0;
    memmap_recent r = {0};
    for (int i = 0; i < N; i++) {
        p[i] = sim_alloc(1024, -1);
        assert_non_null(p[i]);
        uint64_t va;
        int owner, reader;
        assert_true(memmap_lookup(&r, p[i], &va, &owner, &reader));
        uint64_t offset = va % (16u << 10);
        assert_int_equal(offset % 128, 0);
        assert_int_equal(colour_seen[offset / 128]++, 0);
        assert_true(va / (16u << 10) > last_end / (16u << 10) || i == 0); /* its own page */
        last_end = va + 1024 - 1;
    }
    for (int i = 0; i < N; i++)
        sim_release(p[i]);
}

/* ---- a buffer freed by another vCPU than its sender ---- */

typedef struct {
    uint64_t va, bytes;
    int id, write, writer, kind; /* kind 0: access, 1: written_by */
} model_call;
static model_call calls[32];
static int ncalls;

static uint64_t logging_access(void *state, int id, const sim_mem_op *op, uint64_t work_ahead,
                               uint64_t *hidden)
{
    (void)state, (void)work_ahead;
    *hidden = 0;
    if (ncalls < 32)
        calls[ncalls++] = (model_call){op->vaddr, op->bytes, id, op->write, op->writer, 0};
    return 1000; /* every access: 1000 cycles */
}

static void logging_written_by(void *state, int id, uint64_t va, uint64_t bytes, int writer,
                               int node)
{
    (void)state, (void)node;
    if (ncalls < 32)
        calls[ncalls++] = (model_call){va, bytes, id, 0, writer, 1};
}

static int node_of_zero(void *state, int id)
{
    (void)state, (void)id;
    return 0;
}

static sim_mailbox *free_box;

static void post_take_free(int id, void *arg)
{
    (void)arg;
    const char text[40] = "points";
    if (id == 0) {
        sim_post(free_box, text, sizeof text); /* to vCPU 1, which frees it */
        return;
    }
    sim_sleep_until(100000);
    double t0 = sim_now();
    sim_msg *m = sim_take_all(free_box);
    assert_non_null(m);
    double t1 = sim_now();
    sim_msg_free(m);
    double t2 = sim_now();
    assert_null(sim_take_all(free_box)); /* empty now */
    took[1] = t2 - t1;
    took[2] = t1 - t0;
    took[3] = sim_now() - t2;
}

/* vCPU 1 takes the message vCPU 0 posted: the box's header line (below
 * vCPU 0's arena, in the mailboxes' area) was written last by the post,
 * so it is declared written by vCPU 0 and then written by the take, one
 * access of 1000 cycles here. vCPU 1 frees the buffer: the sender's
 * allocator line (the first line of its arena, SIM_ARENA_BASE(0)) is
 * declared written by vCPU 0 and then written, 1000 cycles, and the
 * lock's 77: 1077 cycles by hand. A second take finds the box empty and
 * its line last written by vCPU 1 itself: a read, 1000 cycles, nothing
 * declared. The post wrote the buffer after the allocator's line. */
/* fn on two simulated vCPUs, free_box their mailbox, every memory access
 * logged to calls[] (1000 cycles each), a lock lock_cycles. */
static void run_modelled(sim_config c, const sim_memory_model *model, sim_vcpu_fn fn)
{
    c.memory = model;
    free_box = sim_mailbox_new();
    sim_machine *m = sim_simulated_new(&c);
    assert_non_null(m);
    assert_int_equal(sim_run(m, fn, NULL), 0);
    sim_free(m);
    sim_mailbox_free(free_box);
}

static void run_logged(sim_vcpu_fn fn, uint64_t lock_cycles)
{
    sim_config c = config(2, 1, 1e6);
    c.lock_cycles = lock_cycles;
    sim_memory_model logger = {NULL, logging_access, logging_written_by, NULL, node_of_zero, NULL};
    ncalls = 0;
    run_modelled(c, &logger, fn);
}

static void free_of_anothers_buffer_by_hand(void **state)
{
    (void)state;
    run_logged(post_take_free, 77);
    assert_int_equal(ncalls, 6);
    /* the post: vCPU 0 writes its buffer, past the allocator's line */
    assert_int_equal(calls[0].kind, 0);
    assert_int_equal(calls[0].id, 0);
    assert_true(calls[0].va >= SIM_ARENA_BASE(0) + 128 && calls[0].write);
    /* the take, on vCPU 1: the box's line from vCPU 0 */
    uint64_t box_line = calls[1].va;
    assert_true(box_line >= SIM_ARENA_BASE(0) - (1ull << 30) && box_line < SIM_ARENA_BASE(0));
    assert_int_equal(calls[1].kind, 1);
    assert_int_equal(calls[1].id, 1);
    assert_int_equal(calls[1].writer, 0);
    assert_int_equal(calls[2].kind, 0);
    assert_true(calls[2].va == box_line && calls[2].write == 1 && calls[2].id == 1);
    assert_true(took[2] == 1000.0);
    /* the free, on vCPU 1 */
    assert_int_equal(calls[3].kind, 1);
    assert_int_equal(calls[3].id, 1);
    assert_int_equal(calls[3].va, SIM_ARENA_BASE(0));
    assert_int_equal(calls[3].writer, 0);
    assert_int_equal(calls[4].kind, 0);
    assert_int_equal(calls[4].va, SIM_ARENA_BASE(0));
    assert_int_equal(calls[4].write, 1);
    assert_true(took[1] == 1077.0);
    /* the empty take: its own line, read */
    assert_true(calls[5].kind == 0 && calls[5].va == box_line && calls[5].write == 0);
    assert_true(took[3] == 1000.0);
}

static void empty_takes_after_anothers(int id, void *arg)
{
    (void)arg;
    const char text[8] = "point";
    if (id == 1) {
        sim_post(free_box, text, sizeof text); /* taken by vCPU 0 */
        sim_sleep_until(200000);
        assert_null(sim_take_all(free_box)); /* the line from vCPU 0's cache */
        sim_sleep_until(300000);
        assert_null(sim_take_all(free_box)); /* shared in ours now: a hit */
        return;
    }
    sim_sleep_until(100000);
    sim_msg *m = sim_take_all(free_box);
    assert_non_null(m);
    sim_msg_free(m);
}

/* vCPU 0 takes what vCPU 1 posted, writing the box's header line; vCPU
 * 1's first empty take after that reads the line from vCPU 0's cache (it
 * is declared written by vCPU 0, then read); its second reads the copy
 * it holds since, shared: a read alone, nothing declared, as a native
 * empty take reads a shared line. Before, every empty take paid the
 * transfer again (on the 128x128 room turning with two renderers and
 * dynamic tiles, add_points predicted 0.19 M points/s, measured 2.4 M). */
static void an_empty_take_reads_a_shared_line_once(void **state)
{
    (void)state;
    run_logged(empty_takes_after_anothers, 0);
    uint64_t box_line = 0;
    int declared = 0, reads = 0;
    for (int i = 0; i < ncalls; i++) {
        if (calls[i].kind == 0 && calls[i].id == 0 && calls[i].write && !box_line &&
            calls[i].va < SIM_ARENA_BASE(0) && calls[i].va >= SIM_ARENA_BASE(0) - (1ull << 30))
            box_line = calls[i].va; /* vCPU 0's take wrote it */
        if (box_line && calls[i].id == 1 && calls[i].va == box_line) {
            declared += calls[i].kind == 1;
            reads += calls[i].kind == 0 && !calls[i].write;
        }
    }
    assert_true(box_line != 0);
    assert_int_equal(reads, 2);    /* both empty takes read the line */
    assert_int_equal(declared, 1); /* only the first took it from vCPU 0 */
}

/* Natively, as simulated: a buffer vCPU 0 sent goes back to vCPU 0 when
 * vCPU 1 frees it, and vCPU 0's next message of its size reuses it, so
 * the two threads never free each other's malloc chunks (whose cost,
 * glibc's arena lock and lines, doubled add_points' native time with two
 * renderers). A buffer of another size class is another block. */
static sim_mailbox *reuse_box[2];
static void *reuse_sent, *reuse_again, *reuse_other, *reuse_returned;

static sim_msg *take_one(sim_mailbox *mb)
{
    sim_msg *m;
    while (!(m = sim_take_all(mb)) && sim_running()) {
        sim_compute(0, 100); /* simulated: time passes to the post */
        sched_yield();       /* natively a take does not wait */
    }
    return m;
}

static void give_back(int id, void *arg)
{
    (void)arg;
    if (id == 1) {
        sim_msg_free(take_one(reuse_box[1])); /* vCPU 0's buffer */
        sim_post(reuse_box[0], "back", 4);
        return;
    }
    sim_msg *m = sim_msg_alloc(40);
    reuse_sent = m;
    sim_post_msg(reuse_box[1], m, 40);
    sim_msg *back = take_one(reuse_box[0]); /* posted after the free */
    reuse_returned = atomic_load(&sim_self()->pool.returned);
    sim_msg_free(back); /* vCPU 1's, back to vCPU 1 */
    sim_msg *again = sim_msg_alloc(50), *other = sim_msg_alloc(4000);
    reuse_again = again;
    reuse_other = other;
    sim_msg_free(again);
    sim_msg_free(other);
}

static void buffers_go_back_to_their_sender(void **state)
{
    (void)state;
    /* glibc reuses a freed chunk too, as a rule: the returned list is
     * what tells the pool's way from free()'s */
    for (int native = 1; native >= 0; native--) {
        sim_config c = config(2, native ? 0 : 1, native ? 10.0 : 1e6);
        reuse_box[0] = sim_mailbox_new();
        reuse_box[1] = sim_mailbox_new();
        sim_machine *m = native ? sim_native_new(&c) : sim_simulated_new(&c);
        assert_non_null(m);
        assert_int_equal(sim_run(m, give_back, NULL), 0);
        sim_free(m);
        sim_mailbox_free(reuse_box[0]);
        sim_mailbox_free(reuse_box[1]);
        assert_non_null(reuse_sent);
        assert_ptr_equal(reuse_returned, reuse_sent); /* given back, not to malloc */
        assert_ptr_equal(reuse_again, reuse_sent);
        assert_ptr_not_equal(reuse_other, reuse_sent);
    }
}

/* memmap_lookup keeps a vCPU's recent lookups: each change to the map
 * (placement, sharing, release, a new allocation) must be seen by the
 * next lookup of the same address, never the remembered mapping. */
static void lookups_see_map_changes(void **state)
{
    (void)state;
    char *a = sim_alloc(4096, 1), *b = sim_alloc(4096, 2);
    assert_non_null(a);
    assert_non_null(b);
    uint64_t va_a, va_b, va;
    int owner, reader;
    memmap_recent r = {0};
    assert_true(memmap_lookup(&r, a + 100, &va_a, &owner, &reader));
    assert_int_equal(owner, 1);
    assert_int_equal(reader, -1);
    assert_true(memmap_lookup(&r, b, &va_b, &owner, &reader));
    assert_int_equal(owner, 2);
    assert_true(va_b >= va_a + 4096);
    assert_true(memmap_lookup(&r, a + 100, &va, &owner, &reader)); /* remembered */
    assert_int_equal(va, va_a);
    sim_place(a, 5);
    assert_true(memmap_lookup(&r, a + 100, &va, &owner, &reader));
    assert_int_equal(owner, 5);
    assert_int_equal(va, va_a);
    sim_share(a, 7);
    assert_true(memmap_lookup(&r, a, &va, &owner, &reader));
    assert_int_equal(reader, 7);
    /* released: no mapping, though the thread looked it up just before */
    uintptr_t freed = (uintptr_t)a;
    sim_release(a);
    char *c = sim_alloc(4096, 3);
    assert_non_null(c);
    assert_true(memmap_lookup(&r, c, &va, &owner, &reader));
    assert_int_equal(owner, 3);
    assert_true(va > va_b); /* a new range, even at a reused host address */
    if (freed - (uintptr_t)c >= 4096) { /* not inside c, had malloc reused it */
        int unused_owner;
        assert_false(memmap_lookup(&r, (const void *)freed, &va, &unused_owner, &reader));
    }
    sim_release(b);
    sim_release(c);
}

/* A vCPU's remembered lookups answer as the map does: more arrays than
 * it remembers (so entries are replaced, the last one found among them),
 * each looked up at its first byte, inside, and one past its end (another
 * array or none), in runs on one array and in turns over all of them. */
static void lookups_remembered_answer_as_the_map(void **state)
{
    (void)state;
    enum { N = MEMMAP_RECENT + 5, BYTES = 1000 };
    char *p[N];
    uint64_t va[N];
    for (int k = 0; k < N; k++) {
        p[k] = sim_alloc(BYTES, k);
        assert_non_null(p[k]);
        memmap_recent fresh = {0};
        int owner, reader;
        assert_true(memmap_lookup(&fresh, p[k], &va[k], &owner, &reader));
    }
    memmap_recent r = {0};
    for (int step = 0; step < 6 * N; step++) {
        /* a run of three on one array, then the next in a stride of 7 */
        int k = (step / 3) * 7 % N;
        const size_t at[] = {0, 1 + (size_t)step * 37 % (BYTES - 1), BYTES};
        uintptr_t h = (uintptr_t)p[k] + at[step % 3];
        uint64_t got, want_va = 0;
        int owner, reader, want = -1;
        for (int j = 0; j < N; j++)
            if (h - (uintptr_t)p[j] < BYTES)
                want = j, want_va = va[j] + (h - (uintptr_t)p[j]);
        assert_int_equal(memmap_lookup(&r, (const void *)h, &got, &owner, &reader), want >= 0);
        if (want >= 0) {
            assert_true(got == want_va);
            assert_int_equal(owner, want);
        }
    }
    for (int k = 0; k < N; k++)
        sim_release(p[k]);
}

/* The map's search against a plain scan: 300 live allocations of 1 to
 * 2,999 bytes, each looked up at its first and last byte and just
 * outside both ends (where the answer is another allocation or none),
 * with no remembered lookups to answer for it; then again after every
 * other one is released. */
static int scan_owner(char *const *p, const size_t *bytes, const int *live, int n,
                      uintptr_t h)
{
    for (int k = 0; k < n; k++)
        if (live[k] && h - (uintptr_t)p[k] < bytes[k])
            return k;
    return -1;
}

static void lookups_find_every_mapping(void **state)
{
    (void)state;
    enum { N = 300 };
    char *p[N];
    size_t bytes[N];
    uint64_t va[N];
    int live[N];
    for (int k = 0; k < N; k++) {
        bytes[k] = 1 + (size_t)(k * 7919 % 2999);
        p[k] = sim_alloc(bytes[k], k % 5);
        assert_non_null(p[k]);
        memmap_recent r = {0};
        int owner, reader;
        assert_true(memmap_lookup(&r, p[k], &va[k], &owner, &reader));
        live[k] = 1;
    }
    for (int round = 0; round < 2; round++) {
        for (int k = 0; k < N; k++) {
            if (!live[k])
                continue;
            uintptr_t at[] = {(uintptr_t)p[k], (uintptr_t)p[k] + bytes[k] - 1,
                              (uintptr_t)p[k] - 1, (uintptr_t)p[k] + bytes[k]};
            for (int a = 0; a < 4; a++) {
                memmap_recent r = {0};
                uint64_t got;
                int owner, reader, want = scan_owner(p, bytes, live, N, at[a]);
                assert_int_equal(memmap_lookup(&r, (const void *)at[a], &got, &owner, &reader),
                                 want >= 0);
                if (want >= 0) {
                    assert_true(got == va[want] + (at[a] - (uintptr_t)p[want]));
                    assert_int_equal(owner, want % 5);
                }
            }
        }
        for (int k = 0; k < N; k += 2)
            if (live[k]) {
                sim_release(p[k]);
                live[k] = 0;
            }
    }
    for (int k = 0; k < N; k++)
        if (live[k])
            sim_release(p[k]);
}

/* Releases in the order of the allocations, as a run frees its tiles:
 * each used to move the rest of the map, and the 4 million arrays of a
 * million tiles took hours (issue 35's 1x1 tiles). Released entries now
 * wait in the map and go in one pass; a lookup meanwhile, and one after
 * new allocations that reuse the freed memory (ranges that overlap the
 * released ones), answers as the map does. */
static void releases_in_order_keep_the_map_right(void **state)
{
    (void)state;
    enum { N = SAN_SMALL(200000, 10000), NEW = 2000 };
    char **p = malloc(N * sizeof *p);
    uint64_t *va = malloc(N * sizeof *va);
    assert_non_null(p);
    assert_non_null(va);
    for (int k = 0; k < N; k++) {
        p[k] = sim_alloc(48 + (size_t)(k % 3) * 16, k % 7);
        assert_non_null(p[k]);
        memmap_recent r = {0};
        int owner, reader;
        assert_true(memmap_lookup(&r, p[k], &va[k], &owner, &reader));
    }
    for (int k = 0; k < N / 2; k++)
        sim_release(p[k]);
    /* the live half, at their first byte and inside */
    for (int k = N / 2; k < N; k += 97) {
        memmap_recent r = {0};
        uint64_t got;
        int owner, reader;
        assert_true(memmap_lookup(&r, p[k] + 40, &got, &owner, &reader));
        assert_true(got == va[k] + 40);
        assert_int_equal(owner, k % 7);
    }
    /* new arrays in the freed memory, of other sizes */
    char *q[NEW];
    for (int j = 0; j < NEW; j++) {
        q[j] = sim_alloc(24 + (size_t)(j % 5) * 40, 3);
        assert_non_null(q[j]);
    }
    for (int j = 0; j < NEW; j++) {
        memmap_recent r = {0};
        uint64_t first, last;
        int owner, reader;
        size_t bytes = 24 + (size_t)(j % 5) * 40;
        assert_true(memmap_lookup(&r, q[j], &first, &owner, &reader));
        assert_true(memmap_lookup(&r, q[j] + bytes - 1, &last, &owner, &reader));
        assert_true(last == first + bytes - 1);
        assert_int_equal(owner, 3);
    }
    for (int k = N / 2; k < N; k += 89) {
        memmap_recent r = {0};
        uint64_t got;
        int owner, reader;
        assert_true(memmap_lookup(&r, p[k], &got, &owner, &reader));
        assert_true(got == va[k]);
    }
    for (int j = 0; j < NEW; j++)
        sim_release(q[j]);
    for (int k = N / 2; k < N; k++)
        sim_release(p[k]);
    /* Arrays too large for the allocator's per-size caches: freed side by
     * side they merge, and a larger one made after them starts at one
     * released range and covers the starts of the next. Found at every
     * 1 KiB of it, as the map would have it. */
    enum { BIG = 600, FREED = 299, LARGE = 60 };
    for (int k = 0; k < BIG; k++)
        p[k] = sim_alloc(2048, 1);
    for (int k = 0; k < FREED; k++)
        sim_release(p[k]);
    for (int j = 0; j < LARGE; j++) {
        q[j] = sim_alloc(6000, 2);
        assert_non_null(q[j]);
    }
    for (int j = 0; j < LARGE; j++) {
        memmap_recent r = {0};
        uint64_t first, at;
        int owner, reader;
        assert_true(memmap_lookup(&r, q[j], &first, &owner, &reader));
        for (size_t off = 1024; off < 6000; off += 1024) {
            memmap_recent fresh = {0};
            assert_true(memmap_lookup(&fresh, q[j] + off, &at, &owner, &reader));
            assert_true(at == first + off);
            assert_int_equal(owner, 2);
        }
    }
    for (int j = 0; j < LARGE; j++)
        sim_release(q[j]);
    for (int k = FREED; k < BIG; k++)
        sim_release(p[k]);
    free(p);
    free(va);
}

/* ---- work that hides lines in flight ---- */

/* A model whose every access has 600 cycles of lines in flight behind a
 * first line of 400, and hides what it may of them under the work it is
 * told of; it notes the work it was told of. */
static uint64_t seen_ahead[8];
static int nseen;

static uint64_t hiding_access(void *state, int id, const sim_mem_op *op, uint64_t work_ahead,
                              uint64_t *hidden)
{
    (void)state, (void)id, (void)op;
    if (nseen < 8)
        seen_ahead[nseen++] = work_ahead;
    *hidden = work_ahead < 600 ? work_ahead : 600;
    return 400 + 600 - *hidden;
}

static void work_then_access(int id, void *arg)
{
    (void)id, (void)arg;
    static char buf[256];
    char *p = sim_alloc(sizeof buf, -1);
    double t0 = sim_now();
    sim_region_begin(0);
    sim_compute(0, 1000);     /* 1000 cycles of work */
    sim_access(p, 8, 0);      /* hides 600 of it: 400 */
    sim_access(p, 8, 0);      /* 400 left ahead: 400 + 200 */
    sim_compute(0, 1000);
    sim_post(free_box, buf, 8); /* its copy hides 600; then a synchronisation:
                                 * the 400 left stay behind it */
    sim_access(p, 8, 0);      /* 1000 */
    sim_compute(0, 50);
    sim_region_end(0, 1);
    sim_region_begin(0);      /* a new region starts with nothing ahead */
    sim_access(p, 8, 0);      /* 1000 */
    sim_region_end(0, 1);
    sim_compute(0, 700);      /* outside a region: */
    sim_access(p, 8, 0);      /* hides nothing, 1000 */
    took[0] = sim_now() - t0;
    sim_msg_free(sim_take_all(free_box));
    sim_release(p);
}

/* Work charged in a region runs while the lines behind an access's first
 * are in flight, as on an out-of-order CPU. By hand: 1000 of work, 400,
 * 600, 1000 of work, the post's copy into its buffer (made with 1000
 * ahead: 400) and its 10, 1000, 50 of work, 1000, 700 of work, 1000: 7160
 * cycles; the model was told of 1000, 400, 1000, 0, 0 and 0 ahead. */
static void work_hides_lines_in_flight(void **state)
{
    (void)state;
    sim_memory_model hider = {NULL, hiding_access, NULL, NULL, node_of_zero, NULL};
    nseen = 0;
    run_modelled(config(1, 1, 1e9), &hider, work_then_access);
    assert_true(took[0] == 7160.0);
    const uint64_t told[] = {1000, 400, 1000, 0, 0, 0};
    assert_true(nseen >= 6); /* the take after the clock was read adds more */
    for (int i = 0; i < 6; i++)
        assert_int_equal(seen_ahead[i], told[i]);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(allocations_take_colours),
        cmocka_unit_test(free_of_anothers_buffer_by_hand),
        cmocka_unit_test(an_empty_take_reads_a_shared_line_once),
        cmocka_unit_test(buffers_go_back_to_their_sender),
        cmocka_unit_test(lookups_see_map_changes),
        cmocka_unit_test(lookups_remembered_answer_as_the_map),
        cmocka_unit_test(lookups_find_every_mapping),
        cmocka_unit_test(releases_in_order_keep_the_map_right),
        cmocka_unit_test(work_hides_lines_in_flight),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
