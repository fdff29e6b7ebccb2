/* linemap.h - a hash map from cache-line numbers to 64-bit values, for the
 * model's per-line coherence state. Open addressing; entries are never
 * removed (a caller that is done with a line stores its own "none"). */
#ifndef RC_LINEMAP_H
#define RC_LINEMAP_H

#include <stdint.h>

typedef struct {
    uint64_t key; /* line + 1; 0 marks an empty slot */
    uint64_t val;
} linemap_slot;

typedef struct {
    linemap_slot *slot;
    uint64_t cap, count; /* cap is a power of two */
} linemap;

void linemap_init(linemap *m);
void linemap_free(linemap *m);
/* 1 and *val if the line has an entry, else 0. */
int linemap_get(const linemap *m, uint64_t line, uint64_t *val);
/* Sets the line's value, adding the entry if needed. */
void linemap_put(linemap *m, uint64_t line, uint64_t val);

#endif
