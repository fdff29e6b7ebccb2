/* memmap.c - host allocations mapped to deterministic virtual addresses.
 *
 * Why: a cache model indexes sets by address, and host addresses change
 * from run to run (ASLR, malloc's history), which would change the results.
 * Each sim_alloc gets the next virtual range, aligned to 16 KB, the
 * Origin's page under IRIX, so allocations never share a page and dplace-
 * style placement can put each on its own node (a model with larger pages
 * would see allocations share them); sim_access finds the range by the
 * host pointer. Within its first page an allocation starts at one of 128
 * offsets of 128 bytes, a different one each time (a colour, as a
 * malloc that packs small arrays together spreads them over a cache's
 * sets): aligned to 16 KB, the first lines of a run's thousands of tile
 * arrays all fell in 8 of a 1 MB 8-way cache's 2,048 sets, and in one of
 * a 32 KB L1's, missing where the host hits. */
#include <assert.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdlib.h>
#include <string.h>

#include "sim_internal.h"
#include "grow.h"

#define VA_ALIGN (16u << 10)
#define VA_BASE (1ull << 32)
#define VA_COLOUR_BYTES 128u /* the largest line a machine here has */
#define VA_COLOURS (VA_ALIGN / VA_COLOUR_BYTES)
#define VA_COLOUR_STEP 37u   /* odd: the colours of 128 allocations in a row differ */

typedef memmap_entry mapping;

static pthread_rwlock_t map_lock = PTHREAD_RWLOCK_INITIALIZER;
static mapping *maps; /* sorted by host address */
static int nmaps, capmaps;
/* Entries released but still in maps, with bytes 0: find() passes over
 * them (their old ranges are disjoint from every live one, as long as no
 * allocation has come since), and they are dropped in one pass before the
 * next allocation, or when they are half the map. A release that closed
 * the gap at once moved the rest of the map each time: the 4 million
 * arrays of a million tiles, freed in order, took hours. Regression test:
 * test_engine many_releases_are_linear. */
static int ndead;
static uint64_t next_va = VA_BASE;
static uint64_t nallocs; /* since the last reset: the next allocation's colour */

/* Each vCPU keeps its last few lookups (memmap_recent), so that a
 * component's accesses find its arrays without the lock and a search of
 * every allocation (16,384 tiles make 65,536): at 511 renderers one
 * host thread's cache of them missed 18% of the time, the vCPUs it ran
 * in turn pushing each other's out. Valid while map_gen is what it was
 * when they were taken: every change to the map counts it up, under the
 * write lock. A lookup that sees an old generation while a change is
 * under way gets the map of just before it, as a reader that took the
 * lock first would. */
static _Atomic uint64_t map_gen = 1;

/* Counts a change to the map (with map_lock held for writing). */
static void map_changed(void) { atomic_fetch_add(&map_gen, 1); }

/* Drops the released entries (with map_lock held for writing). */
static void compact(void)
{
    if (!ndead)
        return;
    int k = 0;
    for (int i = 0; i < nmaps; i++)
        if (maps[i].bytes)
            maps[k++] = maps[i];
    assert(nmaps - k == ndead);
    nmaps = k;
    ndead = 0;
    map_changed();
}

static uint64_t arena_next[SIM_MAX_VCPUS];

/* Mailboxes' header lines (their lock and queue, which every post and
 * take writes) live in the last MAILBOX_AREA bytes below vCPU 0's arena,
 * one 128-byte line each in the order the boxes were made, apart from
 * sim_alloc's addresses so that they move none of them. */
#define MAILBOX_AREA (1ull << 30)
static uint64_t mailboxes_made;

void sim_memory_reset(void)
{
    pthread_rwlock_wrlock(&map_lock);
    next_va = VA_BASE;
    nallocs = 0;
    memset(arena_next, 0, sizeof arena_next);
    mailboxes_made = 0;
    map_changed();
    pthread_rwlock_unlock(&map_lock);
}

void *sim_alloc(size_t bytes, int owner)
{
    /* Zeroed by hand, not by calloc: the writes fault every page in now,
     * before the run, so that no region's native time holds the kernel's
     * first touch of a page (calloc's fresh pages fault on their first
     * use, in the first clear of a tile or the first points of a cloud). */
    void *p = malloc(bytes ? bytes : 1);
    if (!p)
        return NULL;
    memset(p, 0, bytes ? bytes : 1);
    pthread_rwlock_wrlock(&map_lock);
    compact(); /* a new range may overlap a released one's */
    mapping *grown = RC_GROW(maps, nmaps, capmaps, 256);
    if (!grown) {
        pthread_rwlock_unlock(&map_lock);
        free(p);
        return NULL;
    }
    maps = grown;
    int i = nmaps++;
    while (i > 0 && maps[i - 1].host > (uintptr_t)p) {
        maps[i] = maps[i - 1];
        i--;
    }
    uint64_t colour = (nallocs++ * VA_COLOUR_STEP) % VA_COLOURS * VA_COLOUR_BYTES;
    maps[i] = (mapping){(uintptr_t)p, bytes ? bytes : 1, next_va + colour, owner, -1};
    next_va += (colour + (bytes ? bytes : 1) + VA_ALIGN - 1) / VA_ALIGN * VA_ALIGN;
    assert(next_va <= SIM_ARENA_BASE(0) - MAILBOX_AREA); /* below the mailboxes' lines */
    map_changed();
    pthread_rwlock_unlock(&map_lock);
    return p;
}

static int find(uintptr_t h)
{
    int lo = 0, hi = nmaps - 1;
    while (lo <= hi) {
        int mid = (lo + hi) / 2;
        if (maps[mid].host + maps[mid].bytes <= h)
            lo = mid + 1;
        else if (maps[mid].host > h)
            hi = mid - 1;
        else
            return mid;
    }
    return -1;
}

void sim_release(void *p)
{
    if (!p)
        return;
    pthread_rwlock_wrlock(&map_lock);
    int i = find((uintptr_t)p);
    if (i >= 0) {
        maps[i].bytes = 0;
        if (++ndead > nmaps / 2)
            compact();
        map_changed();
    }
    pthread_rwlock_unlock(&map_lock);
    free(p);
}

void sim_place(void *p, int owner)
{
    pthread_rwlock_wrlock(&map_lock);
    int i = find((uintptr_t)p);
    if (i >= 0)
        maps[i].owner = owner;
    map_changed();
    pthread_rwlock_unlock(&map_lock);
}

void sim_share(void *p, int reader)
{
    pthread_rwlock_wrlock(&map_lock);
    int i = find((uintptr_t)p);
    if (i >= 0)
        maps[i].reader = reader;
    map_changed();
    pthread_rwlock_unlock(&map_lock);
}

static void found(const mapping *m, uintptr_t h, uint64_t *va, int *owner, int *reader)
{
    *va = m->va + (h - m->host);
    *owner = m->owner;
    *reader = m->reader;
}

int memmap_lookup(memmap_recent *r, const void *p, uint64_t *va, int *owner, int *reader)
{
    uintptr_t h = (uintptr_t)p;
    if (r->gen == atomic_load(&map_gen)) {
        /* from the entry found last round: the entries are disjoint (one
         * generation's mappings), so the order does not change the answer */
        assert(r->last >= 0 && r->last < MEMMAP_RECENT);
        for (int j = 0, k = r->last; j < MEMMAP_RECENT; j++, k = k + 1 < MEMMAP_RECENT ? k + 1 : 0)
            if (h - r->host[k] < r->bytes[k]) { /* bytes 0: an empty entry */
                r->last = k;
                found(&r->e[k], h, va, owner, reader);
                return 1;
            }
    }
    pthread_rwlock_rdlock(&map_lock);
    int i = find(h);
    if (i >= 0) {
        found(&maps[i], h, va, owner, reader);
        /* the generation cannot move while the read lock is held */
        uint64_t gen = atomic_load(&map_gen);
        if (r->gen != gen) {
            memset(r, 0, sizeof *r);
            r->gen = gen;
        }
        r->host[r->next] = maps[i].host;
        r->bytes[r->next] = maps[i].bytes;
        r->e[r->next] = maps[i];
        r->last = r->next;
        r->next = (r->next + 1) % MEMMAP_RECENT;
    }
    pthread_rwlock_unlock(&map_lock);
    return i >= 0;
}

/* Per-vCPU arenas for memory a vCPU makes during the run (message
 * buffers): vCPU v's addresses start at SIM_ARENA_BASE(v) (sim.h) and
 * follow only its own allocations, so they do not depend on how the host
 * interleaved the vCPUs. Line-aligned; never reused within a run. */
/* An arena's first line stands for its allocator's state (the free list
 * and lock a buffer's malloc and free touch); buffers follow it. */
#define ARENA_STATE_BYTES 128

uint64_t memmap_arena(int id, uint64_t bytes)
{
    uint64_t va = SIM_ARENA_BASE(id) + ARENA_STATE_BYTES + arena_next[id];
    arena_next[id] += (bytes + 127) / 128 * 128;
    /* below the next vCPU's arena, SIM_ARENA_BASE(id + 1) */
    assert(ARENA_STATE_BYTES + arena_next[id] <= SIM_ARENA_BYTES);
    return va;
}

uint64_t memmap_arena_state(int id) { return SIM_ARENA_BASE(id); }

uint64_t memmap_mailbox_line(void)
{
    pthread_rwlock_wrlock(&map_lock);
    uint64_t k = mailboxes_made++;
    pthread_rwlock_unlock(&map_lock);
    assert((k + 1) * 128 <= MAILBOX_AREA);
    return SIM_ARENA_BASE(0) - MAILBOX_AREA + k * 128;
}
