/* test_model_parts.c - the memory model's parts on their own, against
 * hand-computed cases: an access stream with known hits, misses and LRU
 * evictions (and LRU against time stamps on long streams), geometry that
 * is refused, caches made together kept apart, miss latency at 0 to 4
 * router hops, and the line map against a plain table. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <cmocka.h>

#include <string.h>

#include "cache.h"
#include "linemap.h"
#include "sim.h"
#include "topology.h"

/* 2 sets x 2 ways x 128-byte lines = 512 bytes. Lines 0, 2, 4 map to set
 * 0; lines 1, 3 to set 1. */
static void lru_stream(void **state)
{
    (void)state;
    cache c;
    assert_int_equal(cache_init(&c, 1, 512, 2, 128), 0);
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
    /* a 2-set cache's tags name every address sim/ gives out: the last
     * line of 1023 vCPUs' arenas and the first are told apart */
    uint64_t top = SIM_VADDR_LIMIT(SIM_MAX_VCPUS) - 128;
    assert_int_equal(cache_access(&c, top, 0).hit, 0);
    assert_int_equal(cache_access(&c, top - 2 * 128 * ((uint64_t)1 << 40), 0).hit, 0);
    assert_int_equal(cache_access(&c, top, 0).hit, 1);
    assert_true(cache_holds(&c, top >> 7));
    cache_free(&c);
}

/* A reference LRU with a 64-bit time stamp a use, for a long stream. */
typedef struct {
    uint64_t line[8], used[8];
    int valid[8], dirty[8];
} ref_set;

static void ref_access(ref_set *set, int ways, uint64_t line, int write, uint64_t now,
                       cache_result *r)
{
    *r = (cache_result){0, 0, 0, 0};
    int victim = -1;
    for (int w = 0; w < ways; w++)
        if (set->valid[w] && set->line[w] == line) {
            set->used[w] = now;
            set->dirty[w] |= write;
            r->hit = 1;
            return;
        }
    for (int w = 0; w < ways && victim < 0; w++)
        if (!set->valid[w])
            victim = w;
    for (int w = 0; w < ways && victim < 0; w++) {
        int least = 1;
        for (int o = 0; o < ways; o++)
            least &= set->used[o] >= set->used[w];
        if (least)
            victim = w;
    }
    if (set->valid[victim]) {
        r->evicted = 1;
        r->evicted_line = set->line[victim];
        r->evicted_dirty = set->dirty[victim];
    }
    set->line[victim] = line, set->used[victim] = now;
    set->valid[victim] = 1, set->dirty[victim] = write;
}

/* 50,000 accesses to 4 sets, far past the 255 uses a set's recencies
 * hold before they are renumbered, with invalidations and a flush: every
 * outcome as a time-stamped LRU gives it, for 1 to 8 ways. */
static void lru_matches_time_stamps_on_long_streams(void **state)
{
    (void)state;
    for (int ways = 1; ways <= 8; ways *= 2) {
        cache c;
        uint64_t bytes = (uint64_t)4 * ways * 128;
        assert_int_equal(cache_init(&c, 1, bytes, (uint32_t)ways, 128), 0);
        ref_set ref[4] = {0};
        uint64_t x = 12345;
        for (uint64_t now = 1; now <= 50000; now++) {
            x = x * 6364136223846793005ULL + 1442695040888963407ULL;
            uint64_t line = (x >> 33) % (uint64_t)(4 * ways + 3), op = (x >> 20) % 64;
            ref_set *set = &ref[line % 4];
            if (op == 0) { /* another cache wrote it */
                int held = 0;
                for (int w = 0; w < ways; w++)
                    if (set->valid[w] && set->line[w] == line)
                        set->valid[w] = 0, held = 1;
                assert_int_equal(cache_invalidate(&c, line), held);
                continue;
            }
            if (now == 30000) { /* a migration */
                cache_flush(&c);
                memset(ref, 0, sizeof ref);
            }
            cache_result got = cache_access(&c, line * 128, (int)(op & 1)), want;
            ref_access(set, ways, line, (int)(op & 1), now, &want);
            assert_int_equal(got.hit, want.hit);
            assert_int_equal(got.evicted, want.evicted);
            if (want.evicted) {
                assert_int_equal(got.evicted_line, want.evicted_line);
                assert_int_equal(got.evicted_dirty, want.evicted_dirty);
            }
        }
        cache_free(&c);
    }
}

static void bad_geometry(void **state)
{
    (void)state;
    cache c;
    assert_int_equal(cache_init(&c, 1, 3 << 20, 2, 128), -1); /* size not a power of two */
    assert_int_equal(cache_init(&c, 1, 1 << 20, 3, 128), -1); /* ways */
    assert_int_equal(cache_init(&c, 1, 1 << 20, 2, 100), -1); /* line */
    assert_int_equal(cache_init(&c, 1, 128, 2, 128), -1);     /* smaller than one set */
    assert_int_equal(cache_init(&c, 1, 1 << 10, 2, 4), -1);   /* a line below 8 bytes */
    assert_int_equal(cache_init(&c, 1, 8 << 20, 2, 128), 0); /* the R12000's L2 */
    assert_int_equal(c.sets, 32768);
    cache_free(&c);
}

/* Caches made together (one per vCPU) share a mapping but not their tags:
 * a line in one is in no other, each keeps its own LRU, and each flush
 * empties only its own. Geometries whose tags span huge pages and whose
 * tags are smaller than a 64-byte line both lay out apart. */
static void caches_made_together_are_apart(void **state)
{
    (void)state;
    const uint64_t sizes[2] = {8 << 20, 256};
    for (int g = 0; g < 2; g++) {
        enum { N = 5 };
        cache c[N];
        assert_int_equal(cache_init(c, N, sizes[g], 2, 128), 0);
        for (int i = 0; i < N; i++) {
            assert_int_equal(c[i].sets, c[0].sets);
            assert_int_equal((uintptr_t)c[i].way % 8, 0); /* a set is aligned */
            cache_access(&c[i], (uint64_t)i << 7, 1); /* line i in cache i */
        }
        for (int i = 0; i < N; i++)
            for (int l = 0; l < N; l++)
                assert_int_equal(cache_holds(&c[i], (uint64_t)l), l == i);
        cache_flush(&c[2]);
        assert_false(cache_holds(&c[2], 2));
        assert_true(cache_holds(&c[1], 1) && cache_holds(&c[3], 3));
        assert_null(c[1].mem); /* the first cache holds the mapping */
        cache_free(c);
    }
}

/* 16 nodes, 4 to a router: routers 0..3 in a hypercube (2 dimensions). */
static void hops_and_latency(void **state)
{
    (void)state;
    topology t = {16, 4, 4, 300.0, 1.5, 50.0, 400e6, 0, 0};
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

/* 128 nodes (512 CPUs), 4 to a router: four cubes of 8 routers joined by
 * metarouters. Nodes 0 and 31 share cube 0 (routers 0 and 7, three
 * dimensions apart); node 32 is router 8, the first of cube 1: the same
 * place in its cube as router 0, two routers (metarouter, far router)
 * away; node 127 is router 31, position 7 of cube 3. */
static void hops_through_metarouters(void **state)
{
    (void)state;
    topology t = {128, 4, 4, 300.0, 1.5, 50.0, 400e6, 0, 0};
    assert_int_equal(topo_hops(&t, 0, 31), 4);
    assert_int_equal(topo_hops(&t, 0, 32), 3);
    assert_int_equal(topo_hops(&t, 4, 32), 4);  /* router 1 to router 8: one dimension, then across */
    assert_int_equal(topo_hops(&t, 0, 127), 6); /* the farthest: 3 dimensions and a metarouter */
    assert_int_equal(topo_hops(&t, 127, 0), 6);
    /* 450 + 5 * 50 ns = 700 ns at 400 MHz */
    assert_int_equal(topo_miss_cycles(&t, 0, 127), 280);
}

/* The line map against a plain table: keys in runs (a pixel array's
 * lines), runs a multiple of the table's size apart (where a hash that
 * kept only the low bits would pile them up), scattered keys, values
 * overwritten, zero values, and the table doubling under all of it. */
static void linemap_matches_a_plain_table(void **state)
{
    (void)state;
    enum { N = 6000 };
    static uint64_t keys[N], vals[N];
    int n = 0;
    for (int i = 0; i < 2000; i++) /* one run of lines */
        keys[n++] = 1000000 + (uint64_t)i;
    for (int r = 1; r <= 4; r++) /* runs 2^16 and 2^20 lines apart */
        for (int i = 0; i < 500; i++)
            keys[n++] = 1000000 + (uint64_t)r * ((uint64_t)1 << (r % 2 ? 16 : 20)) + (uint64_t)i;
    uint64_t x = 12345;
    while (n < N) { /* scattered, line 0 and the largest line among them */
        x = x * 6364136223846793005ULL + 1442695040888963407ULL;
        keys[n] = n == 4000 ? 0 : n == 4001 ? UINT64_MAX - 1 : x >> 7;
        n++;
    }
    linemap m;
    linemap_init(&m);
    uint64_t v;
    assert_int_equal(linemap_get(&m, 5, &v), 0); /* empty */
    for (int round = 0; round < 3; round++)
        for (int i = 0; i < N; i++) {
            vals[i] = round == 1 && i % 3 == 0 ? 0 : (uint64_t)i * 7 + (uint64_t)round;
            linemap_put(&m, keys[i], vals[i]);
            if (i % 97 == 0) /* every entry so far is there with its value */
                for (int j = 0; j <= i; j += 13) {
                    assert_int_equal(linemap_get(&m, keys[j], &v), 1);
                    assert_int_equal(v, vals[j]);
                }
        }
    assert_int_equal(m.count, N);
    for (int i = 0; i < N; i++) {
        assert_int_equal(linemap_get(&m, keys[i], &v), 1);
        assert_int_equal(v, vals[i]);
        /* a neighbour of a run's key that was never put is absent */
        if (i < 2000)
            assert_int_equal(linemap_get(&m, keys[i] + 2000, &v), 0);
    }
    linemap_free(&m);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(lru_stream),
        cmocka_unit_test(linemap_matches_a_plain_table),
        cmocka_unit_test(lru_matches_time_stamps_on_long_streams),
        cmocka_unit_test(bad_geometry),
        cmocka_unit_test(caches_made_together_are_apart),
        cmocka_unit_test(hops_and_latency),
        cmocka_unit_test(hops_through_metarouters),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
