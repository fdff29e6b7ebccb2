/* linemap.c - open-addressing hash map of cache lines (see linemap.h).
 * Linear probing; the table doubles at 1/2 full, so probes stay short.
 *
 * The hash keeps runs of 64 consecutive lines in consecutive slots and
 * scatters the runs: the display reads the whole pixel array every
 * frame, line after line, and so walks the table in order instead of
 * missing the host's cache at every line, while two regions a multiple
 * of the table size apart still land in different places. */
#include "linemap.h"

#include <stdlib.h>

enum { RUN_LINES = 64 };

static uint64_t slot_of(uint64_t line, uint64_t cap)
{
    uint64_t run = line / RUN_LINES;
    return ((run * 0x9E3779B97F4A7C15ULL >> 17) * RUN_LINES + line % RUN_LINES) & (cap - 1);
}

void linemap_init(linemap *m)
{
    m->slot = NULL;
    m->cap = m->count = 0;
}

void linemap_free(linemap *m)
{
    free(m->slot);
    linemap_init(m);
}

/* The slot holding line's entry, or the empty one where it would go. */
static linemap_slot *find(linemap_slot *slot, uint64_t cap, uint64_t line)
{
    for (uint64_t i = slot_of(line, cap);; i = (i + 1) & (cap - 1))
        if (slot[i].key == 0 || slot[i].key == line + 1)
            return &slot[i];
}

int linemap_get(const linemap *m, uint64_t line, uint64_t *val)
{
    if (!m->cap)
        return 0;
    const linemap_slot *s = find(m->slot, m->cap, line);
    if (s->key == 0)
        return 0;
    *val = s->val;
    return 1;
}

static void grow(linemap *m)
{
    uint64_t cap = m->cap ? 2 * m->cap : 1024;
    linemap_slot *slot = calloc(cap, sizeof *slot);
    if (!slot)
        abort();
    for (uint64_t i = 0; i < m->cap; i++)
        if (m->slot[i].key)
            *find(slot, cap, m->slot[i].key - 1) = m->slot[i];
    free(m->slot);
    m->slot = slot;
    m->cap = cap;
}

void linemap_put(linemap *m, uint64_t line, uint64_t val)
{
    if (2 * (m->count + 1) > m->cap)
        grow(m);
    linemap_slot *s = find(m->slot, m->cap, line);
    if (s->key == 0) {
        s->key = line + 1;
        m->count++;
    }
    s->val = val;
}
