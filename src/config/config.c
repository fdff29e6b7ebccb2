/* config.c - INI loading through inih, with line numbers, duplicate and
 * unknown-key detection, canonical text, and the errors that name a
 * file, line and key (the typed lookups are config_get.c's). */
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
