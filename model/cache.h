/* cache.h - a set-associative cache of tags with LRU replacement: what a
 * vCPU's L1 or L2 holds, not the data itself. Pure and deterministic: the
 * same access stream gives the same hits, misses and evictions. */
#ifndef RC_CACHE_H
#define RC_CACHE_H

#include <stdint.h>

/* A set's ways lie together, most recently used first and empty ways
 * last, so LRU order is the order of the ways and a way is one word:
 * (line number + 1) << 1 | dirty, or 0 when empty. A 2-way set is 16
 * bytes, four to a host cache line: 511 vCPUs' caches (512 KiB each) are
 * far beyond the host's, and an access touches one host line for the
 * model's state, often one a neighbouring set has brought in. */
typedef struct {
    uint64_t *way;     /* sets * ways, set by set */
    void *mem;         /* what way lies in (aligned to a set) */
    uint32_t sets, ways;
    uint32_t line_shift; /* log2 of the line size */
    uint64_t hits, misses, evictions, writebacks;
} cache;

/* size, ways and line must be powers of two with size >= ways * line.
 * Returns 0, or -1 if they are not (or memory ran out). */
int cache_init(cache *c, uint64_t size_bytes, uint32_t ways, uint32_t line_bytes);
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

#endif
