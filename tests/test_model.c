/* test_model.c - the machine model's parts against hand-computed cases:
 * an access stream with known hits, misses and LRU evictions, and miss
 * latency at 0, 1 and 3 router hops. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <cmocka.h>

#include "cache.h"
#include "memory.h"
#include "topology.h"

/* 2 sets x 2 ways x 128-byte lines = 512 bytes. Lines 0, 2, 4 map to set
 * 0; lines 1, 3 to set 1. */
static void lru_stream(void **state)
{
    (void)state;
    cache c;
    assert_int_equal(cache_init(&c, 512, 2, 128), 0);
    assert_int_equal(c.sets, 2);
    struct {
        uint64_t addr;
        int write, hit, evicted;
        uint64_t evicted_line;
        int dirty;
    } steps[] = {
        {0 * 128, 0, 0, 0, 0, 0},      /* line 0: miss, set 0 = {0} */
        {2 * 128 + 5, 1, 0, 0, 0, 0},  /* line 2: miss, set 0 = {0, 2}, 2 dirty */
        {0 * 128 + 64, 0, 1, 0, 0, 0}, /* line 0 again: hit, 2 is now LRU */
        {4 * 128, 0, 0, 1, 2, 1},      /* line 4: miss, evicts dirty 2 */
        {1 * 128, 0, 0, 0, 0, 0},      /* line 1: miss in set 1, no eviction */
        {2 * 128, 0, 0, 1, 0, 0},      /* line 2: miss, evicts clean 0 (LRU) */
        {4 * 128 + 127, 0, 1, 0, 0, 0}, /* line 4: hit */
    };
    for (size_t i = 0; i < sizeof steps / sizeof steps[0]; i++) {
        cache_result r = cache_access(&c, steps[i].addr, steps[i].write);
        assert_int_equal(r.hit, steps[i].hit);
        assert_int_equal(r.evicted, steps[i].evicted);
        if (r.evicted) {
            assert_int_equal(r.evicted_line, steps[i].evicted_line);
            assert_int_equal(r.evicted_dirty, steps[i].dirty);
        }
    }
    assert_int_equal(c.hits, 2);
    assert_int_equal(c.misses, 5);
    assert_int_equal(c.evictions, 2);
    assert_int_equal(c.writebacks, 1);
    /* another cache wrote line 4: it is gone from this one */
    assert_int_equal(cache_invalidate(&c, 4), 1);
    assert_false(cache_holds(&c, 4));
    assert_int_equal(cache_invalidate(&c, 4), 0);
    /* a migration empties everything */
    assert_true(cache_holds(&c, 1));
    cache_flush(&c);
    assert_false(cache_holds(&c, 1) || cache_holds(&c, 2));
    cache_free(&c);
}

static void bad_geometry(void **state)
{
    (void)state;
    cache c;
    assert_int_equal(cache_init(&c, 3 << 20, 2, 128), -1);  /* size not a power of two */
    assert_int_equal(cache_init(&c, 1 << 20, 3, 128), -1);  /* ways */
    assert_int_equal(cache_init(&c, 1 << 20, 2, 100), -1);  /* line */
    assert_int_equal(cache_init(&c, 128, 2, 128), -1);      /* smaller than one set */
    assert_int_equal(cache_init(&c, 8 << 20, 2, 128), 0);   /* the R12000's L2 */
    assert_int_equal(c.sets, 32768);
    cache_free(&c);
}

/* 16 nodes, 4 to a router: routers 0..3 in a hypercube (2 dimensions). */
static void hops_and_latency(void **state)
{
    (void)state;
    topology t = {16, 4, 4, 300.0, 1.5, 50.0, 400e6};
    assert_int_equal(topo_node_of_cpu(&t, 0), 0);
    assert_int_equal(topo_node_of_cpu(&t, 7), 1);
    assert_int_equal(topo_hops(&t, 2, 2), 0);
    assert_int_equal(topo_hops(&t, 0, 3), 1);   /* same router */
    assert_int_equal(topo_hops(&t, 0, 4), 2);   /* routers 0 and 1: neighbours */
    assert_int_equal(topo_hops(&t, 0, 12), 3);  /* routers 0 and 3: two dimensions apart */
    /* 300 ns at 400 MHz = 120 cycles; nearest remote 450 ns = 180; two
     * routers further 550 ns = 220 */
    assert_int_equal(topo_miss_cycles(&t, 5, 5), 120);
    assert_int_equal(topo_miss_cycles(&t, 0, 3), 180);
    assert_int_equal(topo_miss_cycles(&t, 0, 12), 220);
}

static mem_params origin16(int placement, int migration)
{
    mem_params p = {{16, 4, 4, 300.0, 1.5, 50.0, 400e6}, 64, 8u << 20, 2, 128, 11, 16384,
                    placement, migration, 1.0, 7};
    return p;
}

/* Page homes for a known pattern: pages 0..5 of an allocation, with and
 * without an owner. */
static void placement_homes(void **state)
{
    (void)state;
    mem_params p = origin16(PLACE_FIRST_TOUCH, 0);
    mem_model *m = mem_model_new(&p, 4);
    for (int page = 0; page < 6; page++)
        assert_int_equal(mem_home(m, (uint64_t)page * 16384, 9), 0); /* the set-up thread's node */
    mem_model_free(m);
    p = origin16(PLACE_ROUND_ROBIN, 0);
    m = mem_model_new(&p, 4);
    for (int page = 0; page < 40; page++)
        assert_int_equal(mem_home(m, (uint64_t)page * 16384 + 100, 9), page % 16);
    mem_model_free(m);
    p = origin16(PLACE_PINNED, 0);
    m = mem_model_new(&p, 4);
    assert_int_equal(mem_home(m, 5 * 16384, 9), 2);  /* vCPU 9 runs on CPU 9: node 2 */
    assert_int_equal(mem_home(m, 5 * 16384, 63), 15);
    assert_int_equal(mem_home(m, 5 * 16384, -1), 5); /* no owner: round robin */
    mem_model_free(m);
}

/* A remote miss at 1 and at 3 router hops, then hits. */
static void remote_latency_through_the_model(void **state)
{
    (void)state;
    mem_params p = origin16(PLACE_ROUND_ROBIN, 0);
    mem_model *m = mem_model_new(&p, 4);
    sim_memory_model h = mem_model_hooks(m);
    /* vCPU 0 is on CPU 0, node 0; node 3 shares its router, node 12 is two
     * hypercube dimensions away */
    assert_int_equal(h.node_of(h.state, 0), 0);
    assert_int_equal(h.access(h.state, 0, 1 << 20, 8, 0, -1, 3), 180);
    assert_int_equal(h.access(h.state, 0, 1 << 20, 8, 0, -1, 3), 11); /* now in L2 */
    assert_int_equal(h.access(h.state, 0, 2 << 20, 8, 0, -1, 12), 220);
    assert_int_equal(h.access(h.state, 0, 3 << 20, 8, 0, -1, 0), 120); /* local */
    /* 256 bytes from a line boundary + 64: three lines */
    assert_int_equal(h.access(h.state, 0, (4 << 20) + 64, 256, 0, -1, 0), 3 * 120);
    const mem_stats *st = mem_model_stats(m, 0);
    assert_int_equal(st->l2_hits, 1);
    assert_int_equal(st->local_misses, 4);
    assert_int_equal(st->remote_misses[0], 1);
    assert_int_equal(st->remote_misses[2], 1);
    mem_model_free(m);
}

/* A migration moves the vCPU to another CPU and empties its cache. */
static void migration_empties_the_cache(void **state)
{
    (void)state;
    mem_params p = origin16(PLACE_ROUND_ROBIN, 1); /* probability 1 */
    mem_model *m = mem_model_new(&p, 2);
    sim_memory_model h = mem_model_hooks(m);
    h.access(h.state, 1, 1 << 20, 8, 0, -1, 0);
    assert_int_equal(h.access(h.state, 1, 1 << 20, 8, 0, -1, 0), 11);
    h.syscall(h.state, 1);
    assert_int_equal(mem_model_stats(m, 1)->migrations, 1);
    assert_true(h.access(h.state, 1, 1 << 20, 8, 0, -1, 0) > 11); /* a miss again */
    p.migration = 0;
    mem_model_free(m);
    m = mem_model_new(&p, 2);
    h = mem_model_hooks(m);
    h.syscall(h.state, 1);
    assert_int_equal(mem_model_stats(m, 1)->migrations, 0); /* migration = off */
    mem_model_free(m);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(lru_stream),
        cmocka_unit_test(bad_geometry),
        cmocka_unit_test(hops_and_latency),
        cmocka_unit_test(placement_homes),
        cmocka_unit_test(remote_latency_through_the_model),
        cmocka_unit_test(migration_empties_the_cache),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
