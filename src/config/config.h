/* config.h - INI files as a table of entries with typed, range-checked lookups.
 *
 * inih does the parsing. This layer adds what a simulator's users need from
 * their config files: every value is checked against its type and range, an
 * error names file, line, section, key, the bad value and what is allowed,
 * duplicate keys are errors, and a key nobody asked for is reported as
 * unknown instead of being silently ignored. */
#ifndef RC_CONFIG_H
#define RC_CONFIG_H

#include "err.h"
#include "vec.h"

/* The longest path rcsim takes (Linux's PATH_MAX); a longer one is
 * refused, never cut. */
#define CFG_PATH_MAX 4096
/* Config files are small; anything bigger is a mistake (a scene mesh or an
 * image passed where an INI file belongs). */
#define CFG_MAX_BYTES (1 << 20)

typedef struct {
    char section[64];
    char key[64];
    char value[256];
    int line;
    int used;   /* set when a lookup consumed the entry */
    int dotted; /* given as --set section.key (messages say it so) */
    /* "VALUE [LOW, HIGH]": an estimate's range, kept apart from the value
     * (which holds VALUE alone, and so does the canonical text) */
    int has_range, range_used;
    double range_lo, range_hi;
} cfg_entry;

typedef struct {
    char path[CFG_PATH_MAX];
    char dir[CFG_PATH_MAX]; /* folder of the file, for relative paths inside it */
    cfg_entry *entries;
    int count;
    int cap;
    char (*sections)[64]; /* sections some lookup asked about */
    int nsections, capsections;
} cfg_file;

/* Reads and parses path. Rejects a missing, empty or binary file, syntax
 * errors, over-long lines and duplicate keys. */
int cfg_load(const char *path, cfg_file *cf, rc_err *err);
/* As cfg_load, for text held in memory; messages name it as name. */
int cfg_load_text(const char *name, const char *text, cfg_file *cf, rc_err *err);
void cfg_free(cfg_file *cf);
/* The file's values as canonical text: "[section]" and "key = value"
 * lines, sections and keys sorted, no comments. Two files that differ
 * only in comments, blank lines or order give the same text. Caller
 * frees; NULL when memory runs out. */
char *cfg_canonical(const cfg_file *cf);

/* Adds or replaces an entry, as a --set on the command line does. */
int cfg_set(cfg_file *cf, const char *section, const char *key, const char *value, rc_err *err);
/* As cfg_set, for a --set the user wrote as section.key (dotted). */
int cfg_set_named(cfg_file *cf, const char *section, const char *key, const char *value,
                  int dotted, rc_err *err);

/* Lookups. When the key is absent: with required set it is an error,
 * otherwise *out = def and 0 is returned. Ranges are inclusive. */
int cfg_long(cfg_file *cf, const char *sec, const char *key, int required, long def,
             long lo, long hi, long *out, rc_err *err);
int cfg_double(cfg_file *cf, const char *sec, const char *key, int required, double def,
               double lo, double hi, double *out, rc_err *err);
/* As cfg_double, but the interval is open at both ends: (lo, hi). */
int cfg_double_open(cfg_file *cf, const char *sec, const char *key, int required, double def,
                    double lo, double hi, double *out, rc_err *err);
/* Three finite numbers separated by spaces, each within [lo, hi]. */
int cfg_vec3(cfg_file *cf, const char *sec, const char *key, int required, vec3 def,
             double lo, double hi, vec3 *out, rc_err *err);
/* out points into the table; valid until cfg_free. */
int cfg_string(cfg_file *cf, const char *sec, const char *key, int required, const char *def,
               const char **out, rc_err *err);
/* The index in choices (a NULL-terminated list) of the value. */
int cfg_choice(cfg_file *cf, const char *sec, const char *key, int required, int def,
               const char *const *choices, int *out, rc_err *err);
/* A path named in the file, resolved against the file's own folder. */
int cfg_path(cfg_file *cf, const char *sec, const char *key, int required, char *out,
             int outsz, rc_err *err);

/* The range written after sec/key's value ("VALUE [LOW, HIGH]"): 1 with
 * *lo and *hi set, 0 when the value has none or the key is not set. Only
 * a key whose loader asks for its range may have one (cfg_check_unused
 * refuses the others). */
int cfg_range(cfg_file *cf, const char *sec, const char *key, double *lo, double *hi);

/* For writers of a file's text: from the first character of a value in
 * a line, the first past the value and its range, if it has one. A value
 * rewritten loses its range with it (a fitted or varied value is not the
 * estimate the range was for). */
const char *cfg_past_value(const char *v);

/* The entry for sec/key without consuming it, or NULL. */
const cfg_entry *cfg_peek(const cfg_file *cf, const char *sec, const char *key);

/* Index of the first entry at or after *cursor whose section starts with
 * prefix; walks the distinct sections in file order. Returns the section
 * name or NULL at the end. */
const char *cfg_next_section(const cfg_file *cf, const char *prefix, int *cursor);

/* Reports the first entry no lookup consumed (an unknown key or section),
 * or a range on a key whose loader takes none. */
int cfg_check_unused(const cfg_file *cf, rc_err *err);

/* Formats "FILE:LINE: [sec] key = 'value': msg" into err, returns -1. */
int cfg_bad(const cfg_file *cf, const cfg_entry *e, rc_err *err, const char *fmt, ...)
    __attribute__((format(printf, 4, 5)));
/* As cfg_bad for the entry sec/key, or, when the file does not set it,
 * "FILE: [sec] key (its default): msg". */
int cfg_bad_key(const cfg_file *cf, const char *sec, const char *key, rc_err *err,
                const char *fmt, ...) __attribute__((format(printf, 5, 6)));

#endif
