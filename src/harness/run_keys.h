/* run_keys.h - the run keys' table (run_keys.c), which the loader and
 * the identity text (run_config.c) and rcsim keys read. */
#ifndef RC_RUN_KEYS_H
#define RC_RUN_KEYS_H

#include <stddef.h>

#include "run.h"

/* The run keys: one row each, the one place a key's section, type,
 * default and range are written. The table drives the parsing
 * (load_keys), --set by bare key (apply_set), the identity text that is
 * hashed (run_config_text) and the runs table's columns (run_key_columns).
 * Rows are in the order the text prints them; the text leaves out what
 * results do not depend on (host_threads) and what it prints otherwise
 * (the scene and machine files, as read). */
enum { RK_INT, RK_LONG, RK_DOUBLE, RK_DOUBLE_OPEN, RK_CHOICE, RK_PATH, RK_VEC3 };
enum { RK_OPTIONAL, RK_REQUIRED, RK_UNLESS_SIZE };
/* RK_TEXT_IF_SET: in the text only away from its default, for a key added
 * after runs were recorded, so that those runs keep their identity. */
/* RK_TEXT_IF_FRAMELESS: in the text of frameless runs alone; the other
 * methods never read it. */
enum { RK_NO_TEXT, RK_TEXT, RK_TEXT_IF_QUANTUM, RK_TEXT_IF_SET, RK_COLUMN_ONLY,
       RK_TEXT_IF_FRAMELESS };

typedef struct {
    const char *section, *key;
    int type, required;
    double def, lo, hi; /* RK_DOUBLE_OPEN: the interval (lo, hi) */
    const char *const *names; /* RK_CHOICE */
    size_t at;                /* offsetof(run_config, ...) */
    int text;                 /* RK_TEXT ...: in the identity text */
    int column;               /* 1: a column of the runs table */
    const char *unit, *about; /* for rcsim keys: its unit, meaning and source */
} run_key;

extern const run_key run_keys[];
extern const size_t run_nkeys;
/* The row of a key, by its bare name; NULL for none. */
const run_key *run_key_named(const char *key);

#endif
