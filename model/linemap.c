/* linemap.c - open-addressing hash map of cache lines (see linemap.h).
 * Linear probing on a multiplicative hash; the table doubles at 1/2 full,
 * so probes stay short. */
#include "linemap.h"

#include <stdlib.h>

static uint64_t slot_of(uint64_t line, uint64_t cap)
{
    return (line * 0x9E3779B97F4A7C15ULL >> 17) & (cap - 1);
}

void linemap_init(linemap *m)
{
    m->keys = m->vals = NULL;
    m->cap = m->count = 0;
}

void linemap_free(linemap *m)
{
    free(m->keys);
    free(m->vals);
    linemap_init(m);
}

int linemap_get(const linemap *m, uint64_t line, uint64_t *val)
{
    if (!m->cap)
        return 0;
    for (uint64_t i = slot_of(line, m->cap);; i = (i + 1) & (m->cap - 1)) {
        if (m->keys[i] == 0)
            return 0;
        if (m->keys[i] == line + 1) {
            *val = m->vals[i];
            return 1;
        }
    }
}

static void insert(uint64_t *keys, uint64_t *vals, uint64_t cap, uint64_t key, uint64_t val)
{
    uint64_t i = slot_of(key - 1, cap);
    while (keys[i] != 0 && keys[i] != key)
        i = (i + 1) & (cap - 1);
    keys[i] = key;
    vals[i] = val;
}

static void grow(linemap *m)
{
    uint64_t cap = m->cap ? 2 * m->cap : 1024;
    uint64_t *keys = calloc(cap, sizeof *keys), *vals = calloc(cap, sizeof *vals);
    if (!keys || !vals)
        abort();
    for (uint64_t i = 0; i < m->cap; i++)
        if (m->keys[i])
            insert(keys, vals, cap, m->keys[i], m->vals[i]);
    free(m->keys);
    free(m->vals);
    m->keys = keys;
    m->vals = vals;
    m->cap = cap;
}

void linemap_put(linemap *m, uint64_t line, uint64_t val)
{
    uint64_t old;
    if (linemap_get(m, line, &old)) {
        insert(m->keys, m->vals, m->cap, line + 1, val);
        return;
    }
    if (2 * (m->count + 1) > m->cap)
        grow(m);
    insert(m->keys, m->vals, m->cap, line + 1, val);
    m->count++;
}
