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
    size_t n = (size_t)c->sets * ways, set_bytes = (size_t)ways * sizeof(cache_way);
    size_t align = set_bytes < 64 ? set_bytes : 64;
    c->mem = calloc(n + ways, sizeof(cache_way));
    if (!c->mem)
        return -1;
    uintptr_t p = ((uintptr_t)c->mem + align - 1) & ~(uintptr_t)(align - 1);
    c->way = (cache_way *)p;
    return 0;
}

void cache_free(cache *c)
{
    free(c->mem);
    c->mem = NULL;
    c->way = NULL;
}

cache_result cache_access(cache *c, uint64_t addr, int write)
{
    cache_result r = {0, 0, 0, 0};
    uint64_t line = addr >> c->line_shift;
    uint32_t set = (uint32_t)(line & (c->sets - 1));
    cache_way *way = &c->way[(size_t)set * c->ways];
    c->clock++;
    uint32_t victim = 0;
    for (uint32_t w = 0; w < c->ways; w++) {
        if (key_line(way[w].key) == line + 1) {
            way[w].age = c->clock;
            way[w].key |= (uint64_t)(write != 0);
            c->hits++;
            r.hit = 1;
            return r;
        }
        /* an empty way first, else the least recently used */
        if (way[victim].key != 0 && (way[w].key == 0 || way[w].age < way[victim].age))
            victim = w;
    }
    c->misses++;
    if (way[victim].key != 0) {
        r.evicted = 1;
        r.evicted_line = key_line(way[victim].key) - 1;
        r.evicted_dirty = (int)(way[victim].key & 1);
        c->evictions++;
        c->writebacks += way[victim].key & 1;
    }
    way[victim].key = (line + 1) << 1 | (uint64_t)(write != 0);
    way[victim].age = c->clock;
    return r;
}

static cache_way *find(const cache *c, uint64_t line)
{
    uint32_t set = (uint32_t)(line & (c->sets - 1));
    cache_way *way = &c->way[(size_t)set * c->ways];
    for (uint32_t w = 0; w < c->ways; w++)
        if (key_line(way[w].key) == line + 1)
            return &way[w];
    return NULL;
}

int cache_invalidate(cache *c, uint64_t line)
{
    cache_way *w = find(c, line);
    if (!w)
        return 0;
    w->key = 0;
    return 1;
}

int cache_holds(const cache *c, uint64_t line) { return find(c, line) != NULL; }

void cache_flush(cache *c)
{
    size_t n = (size_t)c->sets * c->ways;
    for (size_t i = 0; i < n; i++)
        c->way[i].key = 0;
}
