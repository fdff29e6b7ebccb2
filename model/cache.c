/* cache.c - tags-only set-associative LRU cache. */
#include "cache.h"

#include <assert.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>

static int pow2(uint64_t x) { return x && !(x & (x - 1)); }

/* A way's tag: the line without its set's bits, plus one (0 is empty).
 * A line number is below 2^61 (a 64-bit address over a line of at least
 * 8 bytes), so the tag plus one, shifted past the dirty bit, fits. */
static uint64_t tag_of(const cache *c, uint64_t line) { return (line >> c->set_shift) + 1; }

static uint64_t key_tag(uint64_t key) { return key >> 1; }

/* One cache's geometry, without storage; -1 for a bad one. */
static int shape(cache *c, uint64_t size_bytes, uint32_t ways, uint32_t line_bytes)
{
    memset(c, 0, sizeof *c);
    if (!pow2(size_bytes) || !pow2(ways) || !pow2(line_bytes) || line_bytes < 8 ||
        line_bytes > (1u << 20) || size_bytes < (uint64_t)ways * line_bytes ||
        size_bytes / ((uint64_t)ways * line_bytes) > UINT32_MAX)
        return -1;
    c->ways = ways;
    c->sets = (uint32_t)(size_bytes / ((uint64_t)ways * line_bytes));
    while ((1u << c->line_shift) < line_bytes)
        c->line_shift++;
    while ((1u << c->set_shift) < c->sets)
        c->set_shift++;
    /* sets x ways x line = size, and sets a power of two (the set index
     * is the line's low bits) */
    assert(pow2(c->sets) && (uint64_t)c->sets * ways * line_bytes == size_bytes);
    return 0;
}

enum { HUGE_PAGE = 2 << 20 };

int cache_init(cache *c, int n, uint64_t size_bytes, uint32_t ways, uint32_t line_bytes)
{
    assert(n >= 1);
    if (shape(&c[0], size_bytes, ways, line_bytes))
        return -1;
    /* All n caches' tags in one anonymous mapping: its pages are zero, and
     * untouched ones cost nothing. Where it spans huge pages it asks for
     * them: an access looks up one set among 511 vCPUs' 256 KiB of tags,
     * which with 4 KiB pages is a TLB miss and a page walk as well as a
     * cache miss on the host. Each cache starts on a 64-byte boundary (a
     * set is at most that aligned: ways x 4 bytes, up to a 64-byte line). */
    size_t tags = (size_t)c[0].sets * ways * sizeof *c->way;
    size_t stride = (tags + 63) / 64 * 64, bytes = stride * (size_t)n;
    size_t pad = bytes >= HUGE_PAGE ? HUGE_PAGE : 0;
    void *map = mmap(NULL, bytes + pad, PROT_READ | PROT_WRITE,
                     MAP_PRIVATE | MAP_ANONYMOUS | MAP_NORESERVE, -1, 0);
    if (map == MAP_FAILED)
        return -1; /* c[0] as shape left it: no storage, nothing to free */
    uintptr_t base = (uintptr_t)map;
    if (pad) {
        base = (base + HUGE_PAGE - 1) & ~(uintptr_t)(HUGE_PAGE - 1);
#ifdef MADV_HUGEPAGE
        madvise((void *)base, bytes, MADV_HUGEPAGE); /* a hint: 4 KiB pages work too */
#endif
    }
    for (int i = 0; i < n; i++) {
        if (i > 0)
            c[i] = c[0];
        c[i].way = (uint64_t *)(base + (size_t)i * stride);
    }
    c[0].mem = map;
    c[0].mem_bytes = bytes + pad;
    return 0;
}

void cache_free(cache *c)
{
    if (c->mem)
        munmap(c->mem, c->mem_bytes);
    c->mem = NULL;
    c->way = NULL;
}

static uint64_t *set_of(const cache *c, uint64_t line)
{
    return &c->way[(size_t)(line & (c->sets - 1)) * c->ways];
}

/* Puts key at the front of a set (most recently used), moving the ways
 * before position w one back; what was at w is overwritten. */
static void to_front(uint64_t *way, uint32_t w, uint64_t key)
{
    for (; w > 0; w--)
        way[w] = way[w - 1];
    way[0] = key;
}

cache_result cache_access(cache *c, uint64_t addr, int write)
{
    cache_result r = {0, 0, 0, 0};
    uint64_t line = addr >> c->line_shift;
    uint64_t tag = tag_of(c, line), dirty = (uint64_t)(write != 0);
    uint64_t *way = set_of(c, line);
    uint32_t w = 0;
    for (; w < c->ways && way[w]; w++)
        if (key_tag(way[w]) == tag) {
            c->hits++;
            r.hit = 1;
            to_front(way, w, way[w] | dirty);
            return r;
        }
    c->misses++;
    if (w == c->ways) { /* no empty way: the last is the least recently used */
        uint64_t old = way[--w];
        r.evicted = 1;
        r.evicted_line = (uint64_t)(key_tag(old) - 1) << c->set_shift | (line & (c->sets - 1));
        r.evicted_dirty = (int)(old & 1);
        c->evictions++;
        c->writebacks += old & 1;
    }
    to_front(way, w, tag << 1 | dirty);
    /* a line is held in one way only */
    assert(c->ways < 2 || key_tag(way[0]) != key_tag(way[1]));
    return r;
}

/* The way of a set holding the line of tag, or -1 (valid ways come first). */
static int holding_way(const uint64_t *way, uint32_t ways, uint64_t tag)
{
    for (uint32_t w = 0; w < ways && way[w]; w++)
        if (key_tag(way[w]) == tag)
            return (int)w;
    return -1;
}

void cache_prefetch(const cache *c, uint64_t addr)
{
    __builtin_prefetch(set_of(c, addr >> c->line_shift), 1);
}

int cache_invalidate(cache *c, uint64_t line)
{
    uint64_t *way = set_of(c, line);
    int w = holding_way(way, c->ways, tag_of(c, line));
    if (w < 0)
        return 0;
    /* the ways after it move up, so that empty ways stay last */
    for (uint32_t k = (uint32_t)w; k + 1 < c->ways; k++)
        way[k] = way[k + 1];
    way[c->ways - 1] = 0;
    return 1;
}

int cache_holds(const cache *c, uint64_t line)
{
    return holding_way(set_of(c, line), c->ways, tag_of(c, line)) >= 0;
}

void cache_flush(cache *c)
{
    memset(c->way, 0, (size_t)c->sets * c->ways * sizeof *c->way);
}
