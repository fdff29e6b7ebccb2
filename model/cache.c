/* cache.c - tags-only set-associative LRU cache. */
#include "cache.h"

#include <assert.h>
#include <stdlib.h>
#include <string.h>

static int pow2(uint64_t x) { return x && !(x & (x - 1)); }

static uint64_t key_line(uint64_t key) { return key >> 1; } /* line + 1, or 0 */

int cache_init(cache *c, uint64_t size_bytes, uint32_t ways, uint32_t line_bytes)
{
    memset(c, 0, sizeof *c);
    if (!pow2(size_bytes) || !pow2(ways) || !pow2(line_bytes) ||
        size_bytes < (uint64_t)ways * line_bytes)
        return -1;
    c->ways = ways;
    c->sets = (uint32_t)(size_bytes / ((uint64_t)ways * line_bytes));
    while ((1u << c->line_shift) < line_bytes)
        c->line_shift++;
    /* sets x ways x line = size, and sets a power of two (the set index
     * is the line's low bits) */
    assert(pow2(c->sets) && (uint64_t)c->sets * ways * line_bytes == size_bytes);
    /* calloc, not an aligned allocation and a memset: untouched sets stay
     * untouched pages. One set more, to start at a set's alignment (up to
     * a 64-byte line). */
    size_t n = (size_t)c->sets * ways, set_bytes = (size_t)ways * sizeof *c->way;
    size_t align = set_bytes < 64 ? set_bytes : 64;
    c->mem = calloc(n + ways, sizeof(uint64_t));
    if (!c->mem)
        return -1;
    uintptr_t p = ((uintptr_t)c->mem + align - 1) & ~(uintptr_t)(align - 1);
    c->way = (uint64_t *)p;
    return 0;
}

void cache_free(cache *c)
{
    free(c->mem);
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
    uint64_t line = addr >> c->line_shift, dirty = (uint64_t)(write != 0);
    uint64_t *way = set_of(c, line);
    uint32_t w = 0;
    for (; w < c->ways && way[w]; w++)
        if (key_line(way[w]) == line + 1) {
            c->hits++;
            r.hit = 1;
            to_front(way, w, way[w] | dirty);
            return r;
        }
    c->misses++;
    if (w == c->ways) { /* no empty way: the last is the least recently used */
        uint64_t old = way[--w];
        r.evicted = 1;
        r.evicted_line = key_line(old) - 1;
        r.evicted_dirty = (int)(old & 1);
        c->evictions++;
        c->writebacks += old & 1;
    }
    to_front(way, w, (line + 1) << 1 | dirty);
    /* a line is held in one way only */
    assert(c->ways < 2 || key_line(way[0]) != key_line(way[1]));
    return r;
}

/* The way of a set holding line, or -1 (valid ways come first). */
static int holding_way(const uint64_t *way, uint32_t ways, uint64_t line)
{
    for (uint32_t w = 0; w < ways && way[w]; w++)
        if (key_line(way[w]) == line + 1)
            return (int)w;
    return -1;
}

int cache_invalidate(cache *c, uint64_t line)
{
    uint64_t *way = set_of(c, line);
    int w = holding_way(way, c->ways, line);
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
    return holding_way(set_of(c, line), c->ways, line) >= 0;
}

void cache_flush(cache *c)
{
    memset(c->way, 0, (size_t)c->sets * c->ways * sizeof *c->way);
}
