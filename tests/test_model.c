/* test_model.c - the machine model's parts against hand-computed cases:
 * an access stream with known hits, misses and LRU evictions, and miss
 * latency at 0, 1 and 3 router hops. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <cmocka.h>

#include "cache.h"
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

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(lru_stream),
        cmocka_unit_test(bad_geometry),
        cmocka_unit_test(hops_and_latency),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
