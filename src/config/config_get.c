/* config_get.c - the typed lookups of a loaded config: each names the
 * section, key and line of a bad value, and what is allowed; a key read
 * is marked used, so that cfg_check_unused can name the rest. */
#include "config.h"

#include "grow.h"

#include <assert.h>
#include <errno.h>
#include <float.h>
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static void note_section(cfg_file *cf, const char *sec)
{
    for (int i = 0; i < cf->nsections; i++)
        if (strcmp(cf->sections[i], sec) == 0)
            return;
    char(*grown)[64] = RC_GROW(cf->sections, cf->nsections, cf->capsections, 16);
    if (!grown)
        return; /* an unknown-section report may follow: no worse than that */
    cf->sections = grown;
    snprintf(cf->sections[cf->nsections++], sizeof cf->sections[0], "%s", sec);
}

/* Finds and consumes an entry. Returns 1 if found, 0 if absent (after
 * reporting a missing required key). */
static int lookup(cfg_file *cf, const char *sec, const char *key, int required,
                  cfg_entry **out, rc_err *err, int *failed)
{
    note_section(cf, sec);
    *failed = 0;
    cfg_entry *e = (cfg_entry *)cfg_peek(cf, sec, key);
    if (!e) {
        if (required) {
            rc_fail(err, "%s: [%s] %s: missing (this key is required)", cf->path, sec, key);
            *failed = 1;
        }
        return 0;
    }
    e->used = 1;
    *out = e;
    return 1;
}

/* A number the whole string spells, finite: 0, or -1 for no number, -2
 * for one too small to hold (under DBL_MIN in size, but not 0), -3 for
 * one too large. */
static int parse_double(const char *s, double *out)
{
    char *end;
    errno = 0;
    double v = strtod(s, &end);
    if (end == s)
        return -1;
    int range = errno == ERANGE ? (fabs(v) < 1 ? -2 : -3) : !isfinite(v) ? -1 : 0;
    while (*end == ' ' || *end == '\t')
        end++;
    if (*end)
        return -1;
    *out = v;
    return range;
}

/* v in as few digits as give it back: a range printed is the range
 * checked (%g printed 1.0000001 as 1). */
static const char *exact(double v, char *buf, size_t n)
{
    for (int digits = 6; digits <= 17; digits++) {
        snprintf(buf, n, "%.*g", digits, v);
        if (strtod(buf, NULL) == v)
            break;
    }
    return buf;
}

int cfg_long(cfg_file *cf, const char *sec, const char *key, int required, long def, long lo,
             long hi, long *out, rc_err *err)
{
    cfg_entry *e;
    int failed;
    if (!lookup(cf, sec, key, required, &e, err, &failed)) {
        *out = def;
        return failed ? -1 : 0;
    }
    char *end;
    errno = 0;
    long v = strtol(e->value, &end, 10);
    if (end == e->value || *end || errno == ERANGE)
        return cfg_bad(cf, e, err, "not an integer (allowed: integer %ld..%ld)", lo, hi);
    if (v < lo || v > hi)
        return cfg_bad(cf, e, err, "out of range (allowed: integer %ld..%ld)", lo, hi);
    *out = v;
    return 0;
}

static int get_double(cfg_file *cf, const char *sec, const char *key, int required, double def,
                      double lo, double hi, int open, double *out, rc_err *err)
{
    cfg_entry *e;
    int failed;
    if (!lookup(cf, sec, key, required, &e, err, &failed)) {
        *out = def;
        return failed ? -1 : 0;
    }
    char what[128], a[32], b[32];
    snprintf(what, sizeof what, open ? "number in (%s, %s)" : "number in [%s, %s]",
             exact(lo, a, sizeof a), exact(hi, b, sizeof b));
    double v;
    int parsed = parse_double(e->value, &v);
    if (parsed == -2)
        return cfg_bad(cf, e, err, "too small to hold: a number other than 0 must be at least "
                                   "%g in size (allowed: %s)",
                       DBL_MIN, what);
    if (parsed == -3)
        return cfg_bad(cf, e, err, "too large to hold (allowed: %s)", what);
    if (parsed)
        return cfg_bad(cf, e, err, "not a finite number (allowed: %s)", what);
    if (open ? !(v > lo && v < hi) : !(v >= lo && v <= hi))
        return cfg_bad(cf, e, err, "out of range (allowed: %s)", what);
    *out = v;
    return 0;
}

int cfg_double(cfg_file *cf, const char *sec, const char *key, int required, double def,
               double lo, double hi, double *out, rc_err *err)
{
    return get_double(cf, sec, key, required, def, lo, hi, 0, out, err);
}

int cfg_double_open(cfg_file *cf, const char *sec, const char *key, int required, double def,
                    double lo, double hi, double *out, rc_err *err)
{
    return get_double(cf, sec, key, required, def, lo, hi, 1, out, err);
}

int cfg_vec3(cfg_file *cf, const char *sec, const char *key, int required, vec3 def, double lo,
             double hi, vec3 *out, rc_err *err)
{
    cfg_entry *e;
    int failed;
    if (!lookup(cf, sec, key, required, &e, err, &failed)) {
        *out = def;
        return failed ? -1 : 0;
    }
    double c[3];
    const char *p = e->value;
    for (int i = 0; i < 3; i++) {
        char *end;
        errno = 0;
        c[i] = strtod(p, &end);
        char a[32], b[32];
        if (end == p || errno == ERANGE || !isfinite(c[i]))
            return cfg_bad(cf, e, err, "expected three finite numbers 'x y z' in [%s, %s]%s",
                           exact(lo, a, sizeof a), exact(hi, b, sizeof b),
                           errno == ERANGE && fabs(c[i]) < 1 ? " (one is too small to hold)" : "");
        if (c[i] < lo || c[i] > hi)
            return cfg_bad(cf, e, err, "component %d out of range (allowed: [%s, %s])", i + 1,
                           exact(lo, a, sizeof a), exact(hi, b, sizeof b));
        p = end;
    }
    while (*p == ' ' || *p == '\t')
        p++;
    if (*p)
        return cfg_bad(cf, e, err, "expected exactly three numbers 'x y z'");
    *out = v3(c[0], c[1], c[2]);
    return 0;
}

int cfg_string(cfg_file *cf, const char *sec, const char *key, int required, const char *def,
               const char **out, rc_err *err)
{
    cfg_entry *e;
    int failed;
    if (!lookup(cf, sec, key, required, &e, err, &failed)) {
        *out = def;
        return failed ? -1 : 0;
    }
    if (!e->value[0])
        return cfg_bad(cf, e, err, "empty value");
    *out = e->value;
    return 0;
}

int cfg_choice(cfg_file *cf, const char *sec, const char *key, int required, int def,
               const char *const *choices, int *out, rc_err *err)
{
    cfg_entry *e;
    int failed;
    if (!lookup(cf, sec, key, required, &e, err, &failed)) {
        *out = def;
        return failed ? -1 : 0;
    }
    char allowed[256] = "";
    for (int i = 0; choices[i]; i++) {
        if (strcmp(e->value, choices[i]) == 0) {
            *out = i;
            return 0;
        }
        size_t n = strlen(allowed);
        snprintf(allowed + n, sizeof allowed - n, "%s%s", i ? ", " : "", choices[i]);
    }
    return cfg_bad(cf, e, err, "unknown value (allowed: %s)", allowed);
}

int cfg_path(cfg_file *cf, const char *sec, const char *key, int required, char *out, int outsz,
             rc_err *err)
{
    const char *s;
    if (cfg_string(cf, sec, key, required, NULL, &s, err))
        return -1;
    out[0] = '\0';
    if (!s)
        return 0;
    /* A path given with --set is relative to where the user stands. */
    int from_cli = cfg_peek(cf, sec, key)->line == 0;
    int n = s[0] == '/' || from_cli ? snprintf(out, (size_t)outsz, "%s", s)
                                    : snprintf(out, (size_t)outsz, "%s%s", cf->dir, s);
    if (n >= outsz)
        return cfg_bad(cf, cfg_peek(cf, sec, key), err, "path too long");
    return 0;
}

const char *cfg_next_section(const cfg_file *cf, const char *prefix, int *cursor)
{
    size_t plen = strlen(prefix);
    for (int i = *cursor; i < cf->count; i++) {
        const char *sec = cf->entries[i].section;
        if (strncmp(sec, prefix, plen) != 0)
            continue;
        int seen = 0;
        for (int j = 0; j < i && !seen; j++)
            seen = strcmp(cf->entries[j].section, sec) == 0;
        if (!seen) {
            *cursor = i + 1;
            return sec;
        }
    }
    *cursor = cf->count;
    return NULL;
}

const char *cfg_past_value(const char *v)
{
    const char *end = v + strcspn(v, " \t;\n");
    const char *after = end + strspn(end, " \t");
    if (*after == '[') {
        const char *close = after + strcspn(after, "]\n");
        if (*close == ']')
            return close + 1;
    }
    return end;
}

int cfg_range(cfg_file *cf, const char *sec, const char *key, double *lo, double *hi)
{
    cfg_entry *e = (cfg_entry *)cfg_peek(cf, sec, key);
    if (!e || !e->has_range)
        return 0;
    e->range_used = 1;
    *lo = e->range_lo, *hi = e->range_hi;
    return 1;
}

int cfg_check_unused(const cfg_file *cf, rc_err *err)
{
    for (int i = 0; i < cf->count; i++) {
        const cfg_entry *e = &cf->entries[i];
        if (e->used && e->has_range && !e->range_used)
            return cfg_bad(cf, e, err, "a range [LOW, HIGH] is only for an estimate of a "
                                       "machine file, and this key takes none");
        if (e->used)
            continue;
        int known = 0;
        for (int j = 0; j < cf->nsections && !known; j++)
            known = strcmp(cf->sections[j], e->section) == 0;
        if (known)
            return cfg_bad(cf, e, err, "unknown key in section [%s]", e->section);
        return cfg_bad(cf, e, err, "unknown section [%s]", e->section);
    }
    return 0;
}
