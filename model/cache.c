/* cache.c - tags-only set-associative LRU cache. */
#include "cache.h"

#include <assert.h>
#include <stdlib.h>
#include <string.h>

static int pow2(uint64_t x) { return x && !(x & (x - 1)); }

/* A way's tag: the line without its set's bits, plus one (0 is empty). */
static uint32_t tag_of(const cache *c, uint64_t line)
{
    assert(line <= c->max_line);
    return (uint32_t)(line >> c->set_shift) + 1;
}

static uint32_t key_tag(uint32_t key) { return key >> 1; }

uint64_t cache_addr_limit(uint64_t size_bytes, uint32_t ways, uint32_t line_bytes)
{
    if (!pow2(size_bytes) || !pow2(ways) || !pow2(line_bytes) ||
        size_bytes < (uint64_t)ways * line_bytes)
        return 0;
    /* a tag plus one and the dirty bit fill at most a way's 32 bits: tags
     * up to 2^31 - 2, each naming sets x line_bytes = size / ways bytes */
    uint64_t span = size_bytes / ways, tags = (UINT32_MAX >> 1);
    return span > UINT64_MAX / tags ? UINT64_MAX : tags * span;
}

int cache_init(cache *c, uint64_t size_bytes, uint32_t ways, uint32_t line_bytes,
               uint64_t addr_limit)
{
    memset(c, 0, sizeof *c);
    /* the geometry's checks are cache_addr_limit's: 0 for a bad one */
    if (addr_limit == 0 || addr_limit > cache_addr_limit(size_bytes, ways, line_bytes))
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
    c->max_line = (addr_limit - 1) >> c->line_shift;
    assert((c->max_line >> c->set_shift) + 1 <= UINT32_MAX >> 1);
    /* calloc, not an aligned allocation and a memset: untouched sets stay
     * untouched pages. One set more, to start at a set's alignment (up to
     * a 64-byte line). */
    size_t n = (size_t)c->sets * ways, set_bytes = (size_t)ways * sizeof *c->way;
    size_t align = set_bytes < 64 ? set_bytes : 64;
    c->mem = calloc(n + ways, sizeof *c->way);
    if (!c->mem)
        return -1;
    uintptr_t p = ((uintptr_t)c->mem + align - 1) & ~(uintptr_t)(align - 1);
    c->way = (uint32_t *)p;
    return 0;
}

void cache_free(cache *c)
{
    free(c->mem);
    c->mem = NULL;
    c->way = NULL;
}

static uint32_t *set_of(const cache *c, uint64_t line)
{
    return &c->way[(size_t)(line & (c->sets - 1)) * c->ways];
}

/* Puts key at the front of a set (most recently used), moving the ways
 * before position w one back; what was at w is overwritten. */
static void to_front(uint32_t *way, uint32_t w, uint32_t key)
{
    for (; w > 0; w--)
        way[w] = way[w - 1];
    way[0] = key;
}

cache_result cache_access(cache *c, uint64_t addr, int write)
{
    cache_result r = {0, 0, 0, 0};
    uint64_t line = addr >> c->line_shift;
    uint32_t tag = tag_of(c, line), dirty = (uint32_t)(write != 0);
    uint32_t *way = set_of(c, line);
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
        uint32_t old = way[--w];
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
static int holding_way(const uint32_t *way, uint32_t ways, uint32_t tag)
{
    for (uint32_t w = 0; w < ways && way[w]; w++)
        if (key_tag(way[w]) == tag)
            return (int)w;
    return -1;
}

int cache_invalidate(cache *c, uint64_t line)
{
    uint32_t *way = set_of(c, line);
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
