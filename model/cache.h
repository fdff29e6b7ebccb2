/* cache.h - a set-associative cache of tags with LRU replacement: what a
 * vCPU's L1 or L2 holds, not the data itself. Pure and deterministic: the
 * same access stream gives the same hits, misses and evictions. */
#ifndef RC_CACHE_H
#define RC_CACHE_H

#include <stddef.h>
#include <stdint.h>

/* A set's ways lie together, most recently used first and empty ways
 * last, so LRU order is the order of the ways and a way is one 64-bit
 * word: (tag + 1) << 1 | dirty, or 0 when empty, where the tag is the line
 * number without the set's bits (the set gives those back). 64 bits name
 * every line of any address space sim/ gives out, whatever the geometry:
 * an L1 of a few sets too. A 2-way set is 16 bytes, four to a host cache
 * line: an access touches one host line for the model's state. */
typedef struct {
    uint64_t *way;       /* sets * ways, set by set */
    void *mem;           /* the mapping way lies in; set in the first cache of
                          * those cache_init made together, NULL in the rest */
    size_t mem_bytes;
    uint32_t sets, ways;
    uint32_t line_shift; /* log2 of the line size */
    uint32_t set_shift;  /* log2 of sets */
    uint64_t hits, misses, evictions, writebacks;
} cache;

/* Sets up n caches of one geometry, c[0] to c[n - 1], whose tags share one
 * mapping (one for each of n vCPUs). size, ways and line must be powers of
 * two with size >= ways * line and a line of at most 2^20 bytes. Returns
 * 0, or -1 if any of that fails (or memory ran out). */
int cache_init(cache *c, int n, uint64_t size_bytes, uint32_t ways, uint32_t line_bytes);
/* Frees the tags of the caches that cache_init made with c (the first). */
void cache_free(cache *c);

typedef struct {
    int hit;
    int evicted;          /* a valid line made room */
    uint64_t evicted_line; /* its line number */
    int evicted_dirty;    /* it must be written back */
} cache_result;

/* Touches the line holding byte address addr; write marks it dirty. */
cache_result cache_access(cache *c, uint64_t addr, int write);
/* Drops a line (another cache wrote it). Returns 1 if it was held. */
int cache_invalidate(cache *c, uint64_t line);
/* Whether the line is held, without touching LRU order. */
int cache_holds(const cache *c, uint64_t line);
/* Empties the cache (a process migrated to another CPU). */
void cache_flush(cache *c);
/* Asks the host to load the set addr falls in: a hint, no state changes. */
void cache_prefetch(const cache *c, uint64_t addr);

#endif
