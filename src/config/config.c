/* config.c - INI loading through inih, with line numbers, duplicate and
 * unknown-key detection, and typed lookups that name what is allowed. */
#include "config.h"

#include "readfile.h"
#include "grow.h"

#include <ini.h>
#include <assert.h>
#include <errno.h>
#include <float.h>
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* inih reads lines through this reader so that we know which line the
 * handler is looking at: the Debian build of inih does not pass line
 * numbers to handlers. */
typedef struct {
    const char *text;
    size_t pos, len;
    int line;     /* line number of the text returned by the last read */
    int too_long; /* first line that did not fit inih's buffer, or 0 */
    cfg_file *cf;
    rc_err *err;
    int failed;
} cfg_reader;

static char *read_line(char *str, int num, void *stream)
{
    cfg_reader *r = stream;
    if (r->pos >= r->len)
        return NULL;
    size_t n = 0;
    while (r->pos + n < r->len && r->text[r->pos + n] != '\n')
        n++;
    r->line++;
    if (n + 1 >= (size_t)num) {
        if (!r->too_long)
            r->too_long = r->line;
        n = (size_t)num - 2;
    }
    memcpy(str, r->text + r->pos, n);
    str[n] = '\n';
    str[n + 1] = '\0';
    /* Skip the rest of an over-long line together with its newline. */
    while (r->pos < r->len && r->text[r->pos] != '\n')
        r->pos++;
    if (r->pos < r->len)
        r->pos++;
    return str;
}

const cfg_entry *cfg_peek(const cfg_file *cf, const char *sec, const char *key)
{
    for (int i = 0; i < cf->count; i++)
        if (strcmp(cf->entries[i].section, sec) == 0 && strcmp(cf->entries[i].key, key) == 0)
            return &cf->entries[i];
    return NULL;
}

static cfg_entry *append(cfg_file *cf)
{
    cfg_entry *grown = RC_GROW(cf->entries, cf->count, cf->cap, 32);
    if (!grown)
        return NULL;
    cf->entries = grown;
    cfg_entry *e = &cf->entries[cf->count++];
    memset(e, 0, sizeof *e);
    return e;
}

/* A number at *s (spaces before it skipped), *s moved past it. */
static int range_number(const char **s, double *out)
{
    char *end;
    errno = 0;
    *out = strtod(*s, &end);
    if (end == *s || errno || !isfinite(*out))
        return -1;
    *s = end;
    while (**s == ' ' || **s == '\t')
        (*s)++;
    return 0;
}

/* "VALUE [LOW, HIGH]": the range moved out of e's value; -1 when a '['
 * after a blank opens something that is not a range. */
static int split_range(cfg_entry *e)
{
    char *open = strstr(e->value, " [");
    if (!open)
        open = strstr(e->value, "\t[");
    if (!open)
        return 0;
    const char *s = open + 2;
    if (range_number(&s, &e->range_lo) || *s++ != ',' || range_number(&s, &e->range_hi) ||
        *s++ != ']')
        return -1;
    while (*s == ' ' || *s == '\t')
        s++;
    if (*s)
        return -1;
    e->has_range = 1;
    while (open > e->value && (open[-1] == ' ' || open[-1] == '\t'))
        open--;
    *open = '\0';
    return 0;
}

static int handle(void *user, const char *section, const char *name, const char *value)
{
    cfg_reader *r = user;
    cfg_file *cf = r->cf;
    if (r->failed)
        return 0;
    const cfg_entry *old = cfg_peek(cf, section, name);
    if (old) {
        r->failed = 1;
        rc_fail(r->err, "%s:%d: [%s] %s: duplicate key (first set on line %d)", cf->path, r->line,
                section, name, old->line);
        return 0;
    }
    if (strlen(section) >= sizeof old->section || strlen(name) >= sizeof old->key ||
        strlen(value) >= sizeof old->value) {
        r->failed = 1;
        rc_fail(r->err, "%s:%d: [%s] %s: section, key or value too long", cf->path, r->line,
                section, name);
        return 0;
    }
    cfg_entry *e = append(cf);
    if (!e) {
        r->failed = 1;
        rc_fail(r->err, "%s: out of memory", cf->path);
        return 0;
    }
    strcpy(e->section, section);
    strcpy(e->key, name);
    strcpy(e->value, value);
    e->line = r->line;
    if (split_range(e)) {
        r->failed = 1;
        rc_fail(r->err, "%s:%d: [%s] %s = '%s': a range is written after the value as "
                "[LOW, HIGH], two numbers",
                cf->path, r->line, section, name, value);
        return 0;
    }
    return 1;
}

static int read_text(const char *path, char **out, size_t *len, rc_err *err)
{
    char *buf;
    size_t n;
    if (read_file(path, CFG_MAX_BYTES, "config file", &buf, &n, err))
        return -1;
    int line = 1;
    for (size_t i = 0; i < n; i++) {
        unsigned char c = (unsigned char)buf[i];
        if (c == '\n')
            line++;
        else if (c < 0x20 && c != '\t' && c != '\r') {
            free(buf);
            return rc_fail(err, "%s:%d: binary data (byte 0x%02x): not a text config file", path,
                           line, c);
        }
    }
    buf[n] = '\0';
    *out = buf;
    *len = n;
    return 0;
}

static void set_dir(cfg_file *cf, const char *path)
{
    snprintf(cf->path, sizeof cf->path, "%s", path);
    snprintf(cf->dir, sizeof cf->dir, "%s", path);
    char *slash = strrchr(cf->dir, '/');
    if (slash)
        slash[1] = '\0';
    else
        strcpy(cf->dir, "./");
}

/* Parses text (len bytes) into cf, whose path is set; messages name it. */
static int parse(const char *path, const char *text, size_t len, cfg_file *cf, rc_err *err)
{
    assert(strcmp(cf->path, path) == 0 && cf->count == 0);
    cfg_reader r = {.text = text, .len = len, .cf = cf, .err = err};
    int rc = ini_parse_stream(read_line, &r, handle, &r);
    int empty = cf->count == 0;
    if (r.failed) {
        cfg_free(cf);
        return -1;
    }
    if (r.too_long) {
        cfg_free(cf);
        return rc_fail(err, "%s:%d: line too long (at most %d characters)", path, r.too_long,
                       INI_MAX_LINE - 2);
    }
    if (rc != 0) {
        cfg_free(cf);
        return rc_fail(err, "%s:%d: syntax error: expected '[section]' or 'key = value'", path,
                       rc);
    }
    if (empty) {
        cfg_free(cf);
        return rc_fail(err, "%s: empty: no settings in the file", path);
    }
    return 0;
}

int cfg_load(const char *path, cfg_file *cf, rc_err *err)
{
    memset(cf, 0, sizeof *cf);
    if (strlen(path) >= sizeof cf->path)
        return rc_fail(err, "%.60s...: path too long (at most %d characters)", path,
                       CFG_PATH_MAX - 1);
    set_dir(cf, path);
    char *text = NULL;
    size_t len = 0;
    if (read_text(path, &text, &len, err))
        return -1;
    int rc = parse(path, text, len, cf, err);
    free(text);
    return rc;
}

int cfg_load_text(const char *name, const char *text, cfg_file *cf, rc_err *err)
{
    memset(cf, 0, sizeof *cf);
    if (strlen(name) >= sizeof cf->path)
        return rc_fail(err, "%.60s...: name too long (at most %d characters)", name,
                       CFG_PATH_MAX - 1);
    set_dir(cf, name);
    return parse(name, text, strlen(text), cf, err);
}

static int by_section_and_key(const void *a, const void *b)
{
    const cfg_entry *x = *(const cfg_entry *const *)a, *y = *(const cfg_entry *const *)b;
    int c = strcmp(x->section, y->section);
    return c ? c : strcmp(x->key, y->key);
}

char *cfg_canonical(const cfg_file *cf)
{
    const cfg_entry **order = malloc(((size_t)cf->count + 1) * sizeof *order);
    size_t cap = 64;
    for (int i = 0; i < cf->count; i++)
        cap += strlen(cf->entries[i].section) + strlen(cf->entries[i].key) +
               strlen(cf->entries[i].value) + 8;
    char *out = malloc(cap);
    if (!order || !out) {
        free(order);
        free(out);
        return NULL;
    }
    for (int i = 0; i < cf->count; i++)
        order[i] = &cf->entries[i];
    qsort(order, (size_t)cf->count, sizeof *order, by_section_and_key);
    size_t len = 0;
    out[0] = '\0';
    for (int i = 0; i < cf->count; i++) {
        const cfg_entry *e = order[i];
        /* duplicates were refused when the file was read */
        assert(i == 0 || by_section_and_key(&order[i - 1], &order[i]) < 0);
        if (i == 0 || strcmp(order[i - 1]->section, e->section) != 0)
            len += (size_t)snprintf(out + len, cap - len, "[%s]\n", e->section);
        len += (size_t)snprintf(out + len, cap - len, "%s = %s\n", e->key, e->value);
        assert(len < cap);
    }
    free(order);
    return out;
}

void cfg_free(cfg_file *cf)
{
    free(cf->entries);
    free(cf->sections);
    cf->entries = NULL;
    cf->sections = NULL;
    cf->count = cf->cap = cf->nsections = cf->capsections = 0;
}

int cfg_set_named(cfg_file *cf, const char *section, const char *key, const char *value,
                  int dotted, rc_err *err)
{
    cfg_entry *e = (cfg_entry *)cfg_peek(cf, section, key);
    if (!e) {
        if (strlen(section) >= sizeof e->section)
            return rc_fail(err, "--set %s.%s: section name too long (at most %zu characters)",
                           section, key, sizeof e->section - 1);
        if (strlen(key) >= sizeof e->key)
            return rc_fail(err, "--set %s: key too long (at most %zu characters)", key,
                           sizeof e->key - 1);
        e = append(cf);
        if (!e)
            return rc_fail(err, "out of memory");
        strcpy(e->section, section);
        strcpy(e->key, key);
    }
    if (strlen(value) >= sizeof e->value)
        return rc_fail(err, "--set %s: value too long (at most %zu characters)", key,
                       sizeof e->value - 1);
    strcpy(e->value, value);
    e->line = 0;
    e->dotted = dotted;
    e->has_range = e->range_used = 0;
    if (split_range(e))
        return rc_fail(err, "--set %s=%s: a range is written after the value as [LOW, HIGH], "
                       "two numbers", key, value);
    return 0;
}

int cfg_set(cfg_file *cf, const char *section, const char *key, const char *value, rc_err *err)
{
    return cfg_set_named(cf, section, key, value, 0, err);
}

static int bad_entry(const cfg_file *cf, const cfg_entry *e, rc_err *err, const char *why)
{
    if (e->line > 0)
        return rc_fail(err, "%s:%d: [%s] %s = '%s': %s", cf->path, e->line, e->section, e->key,
                       e->value, why);
    return rc_fail(err, "%s: --set %s%s%s=%s: %s", cf->path, e->dotted ? e->section : "",
                   e->dotted ? "." : "", e->key, e->value, why);
}

int cfg_bad(const cfg_file *cf, const cfg_entry *e, rc_err *err, const char *fmt, ...)
{
    char why[512];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(why, sizeof why, fmt, ap);
    va_end(ap);
    return bad_entry(cf, e, err, why);
}

int cfg_bad_key(const cfg_file *cf, const char *sec, const char *key, rc_err *err,
                const char *fmt, ...)
{
    char why[512];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(why, sizeof why, fmt, ap);
    va_end(ap);
    const cfg_entry *e = cfg_peek(cf, sec, key);
    if (e)
        return bad_entry(cf, e, err, why);
    return rc_fail(err, "%s: [%s] %s (its default): %s", cf->path, sec, key, why);
}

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
