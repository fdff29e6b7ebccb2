/* run_config.c - a run's configuration: the experiment file, the values
 * a sweep picks and the user's --set, every key checked (with the file,
 * line and key of a bad one), and the run's identity: the full effective
 * configuration as text, whose hash a sweep skips when it is done. */
#include "run_keys.h"

#include <assert.h>
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdlib.h>
#include <string.h>

#include "config.h"
#include "grow.h"
#include "hash.h"
#include "machine.h"
#include "readfile.h"

static int apply_set(cfg_file *cf, const char *set, rc_err *err)
{
    const char *eq = strchr(set, '=');
    if (!eq)
        return rc_fail(err, "--set '%s': expected KEY=VALUE", set);
    char key[128];
    size_t klen = (size_t)(eq - set);
    if (klen == 0)
        return rc_fail(err, "--set '%s': expected KEY=VALUE (the key is empty)", set);
    if (klen >= sizeof key)
        return rc_fail(err, "--set '%.40s...': key too long (at most %zu characters)", set,
                       sizeof key - 1);
    memcpy(key, set, klen);
    key[klen] = '\0';
    /* a sweep splits its lists before a run's values get here */
    if (strchr(eq + 1, ','))
        return rc_fail(err, "--set %s: a run takes one value; rcsim sweep takes a list (a,b,...)",
                       set);
    char *dot = strchr(key, '.');
    if (dot) {
        *dot = '\0';
        return cfg_set_named(cf, key, dot + 1, eq + 1, 1, err);
    }
    const run_key *k = run_key_named(key);
    if (k)
        return cfg_set(cf, k->section, key, eq + 1, err);
    return rc_fail(err, "--set %s: unknown key (see the README for the run keys)", key);
}

/* A sweep lists values with commas; a run takes the first. */
static void first_values(cfg_file *cf)
{
    for (int i = 0; i < cf->count; i++) {
        char *comma = strchr(cf->entries[i].value, ',');
        if (comma) {
            *comma = '\0';
            for (char *e = comma - 1; e >= cf->entries[i].value && (*e == ' ' || *e == '\t'); e--)
                *e = '\0';
        }
    }
}

/* The machine's name and size, for the checks that combine it with the
 * run; the run itself loads the machine again (run_execute). */
static int load_machine(run_config *rc, rc_err *err)
{
    run_machine *m = machine_load(rc->machine_path, err);
    if (!m)
        return -1;
    snprintf(rc->machine_name, sizeof rc->machine_name, "%s", machine_name(m));
    rc->machine_cpus = machine_cpus(m);
    rc->machine_model_bytes = machine_model_bytes(m, 1);
    machine_free(m);
    return 0;
}

/* One key of the table into its field. */
static int load_key(cfg_file *cf, const run_key *k, run_config *rc, rc_err *err)
{
    char *at = (char *)rc + k->at;
    int req = k->required == RK_UNLESS_SIZE ? !cfg_peek(cf, "run", "size")
                                            : k->required == RK_REQUIRED;
    long l;
    switch (k->type) {
    case RK_INT:
    case RK_LONG:
        if (cfg_long(cf, k->section, k->key, req, (long)k->def, (long)k->lo, (long)k->hi, &l,
                     err))
            return -1;
        if (k->type == RK_INT)
            *(int *)at = (int)l;
        else
            *(long *)at = l;
        return 0;
    case RK_DOUBLE:
        return cfg_double(cf, k->section, k->key, req, k->def, k->lo, k->hi, (double *)at, err);
    case RK_DOUBLE_OPEN:
        return cfg_double_open(cf, k->section, k->key, req, k->def, k->lo, k->hi, (double *)at,
                               err);
    case RK_CHOICE:
        return cfg_choice(cf, k->section, k->key, req, (int)k->def, k->names, (int *)at, err);
    case RK_PATH:
        return cfg_path(cf, k->section, k->key, req, at, CFG_PATH_MAX, err);
    case RK_VEC3:
        return cfg_vec3(cf, k->section, k->key, req, v3(k->def, k->def, k->def), k->lo, k->hi,
                        (vec3 *)at, err);
    }
    assert(0 && "a run key of no known type");
    return -1;
}

static int load_keys(cfg_file *cf, run_config *rc, rc_err *err)
{
    for (size_t i = 0; i < run_nkeys; i++)
        if (load_key(cf, &run_keys[i], rc, err))
            return -1;
    /* size sets both sides; scale shrinks an experiment for a quick look */
    if (rc->size > 0)
        rc->width = rc->height = rc->size;
    rc->width = (int)fmax(1.0, floor((double)rc->width * rc->scale + 0.5));
    rc->height = (int)fmax(1.0, floor((double)rc->height * rc->scale + 0.5));
    /* Tiles keep their size (a tiny tile is a different experiment, and a
     * slow one); only a tile larger than the shrunk image is cut to it. */
    int side = rc->width > rc->height ? rc->width : rc->height;
    if (rc->scale < 1.0 && rc->tile_size > side)
        rc->tile_size = side;
    rc->rc.seed = (uint64_t)rc->seed;
    return 0;
}

/* The run's own arrays (methods.h), bounded before anything is made or
 * written: the tile count, the points one tile's int counts, and their
 * host bytes, each refused at the key that grows it. Regression test:
 * test_hostile3 arrays_too_large_are_refused_first. */
static int run_arrays_check(cfg_file *cf, const run_config *rc, rc_err *err)
{
    method_run mr;
    memset(&mr, 0, sizeof mr);
    mr.method = rc->method;
    mr.renderers = rc->vcpus;
    mr.sh.width = rc->width, mr.sh.height = rc->height, mr.sh.tile_size = rc->tile_size;
    mr.sh.p = rc->rc;
    mr.serial_policy = rc->serial_policy;
    mr.serial_batch = rc->serial_batch;
    const char *key;
    double most_points, bytes = method_host_bytes(&mr, &key, &most_points);
    double ntiles = ceil((double)rc->width / rc->tile_size) * ceil((double)rc->height / rc->tile_size);
    if (ntiles > METHOD_MAX_TILES)
        return cfg_bad_key(cf, "run", "tile_size", err,
                       "cuts %dx%d into %.0f tiles, more than the %d a run may have (each has "
                       "its own arrays in the simulated address space): a larger tile_size",
                       rc->width, rc->height, ntiles, METHOD_MAX_TILES);
    if (most_points > INT_MAX)
        return cfg_bad_key(cf, "render_cache", "capacity_factor", err,
                       "%s would hold %.0f points, more than a count can hold (%d): a smaller "
                       "capacity_factor%s",
                       rc->method == M_SERIAL_RC ? "serial_rc's one image-sized cache"
                                                 : "one tile",
                       most_points, INT_MAX,
                       rc->method == M_SERIAL_RC ? " or image" : " or tile_size");
    if (bytes > RUN_MAX_MODEL_BYTES) {
        const char *sec = strcmp(key, "display_batch") == 0 ? "render_cache"
                          : strcmp(key, "batch") == 0       ? "serial_rc"
                                                            : "run";
        if (strcmp(key, "width") == 0 && cfg_peek(cf, "run", "size"))
            key = "size";
        return cfg_bad_key(cf, sec, key, err,
                       "the run's arrays (%dx%d, %.0f tiles, %d renderers, capacity_factor %g) "
                       "need %.1f GB of host memory (at most %.0f GB); this key adds the most",
                       rc->width, rc->height, ntiles, rc->vcpus, rc->rc.capacity_factor,
                       bytes / 1e9, RUN_MAX_MODEL_BYTES / 1e9);
    }
    return 0;
}

/* Checks that need more than one key. */
static int cross_checks(cfg_file *cf, run_config *rc, rc_err *err)
{
    int side = rc->width > rc->height ? rc->width : rc->height;
    if (rc->tile_size > side)
        return cfg_bad_key(cf, "run", "tile_size", err,
                       "larger than the image (%dx%d)", rc->width, rc->height);
    if (rc->vcpus + 1 > rc->machine_cpus)
        return cfg_bad_key(cf, "run", "vcpus", err,
                       "the display needs one more CPU: at most %d renderers on %s (%d CPUs)",
                       rc->machine_cpus - 1, rc->machine_name, rc->machine_cpus);
    /* the model's caches, for every vCPU */
    double tag_bytes = (double)(rc->vcpus + 1) * rc->machine_model_bytes;
    if (tag_bytes > RUN_MAX_MODEL_BYTES)
        return cfg_bad_key(cf, "run", "vcpus", err,
                       "%d vCPUs with the caches of %s need %.1f GB of host memory for the "
                       "model (at most %.0f GB)",
                       rc->vcpus + 1, rc->machine_name, tag_bytes / 1e9, RUN_MAX_MODEL_BYTES / 1e9);
    /* every recorded frame is kept whole until the run ends; the display
     * records at most one a tick, at most one a frame_interval */
    double per = fmax(1.0 / rc->display_fps, rc->frame_interval);
    double frames = floor(fmin(rc->duration / per, 1e15)) + 2;
    double frame_bytes = frames * (double)rc->width * rc->height * 3 * sizeof(float);
    if (frame_bytes > RUN_MAX_MODEL_BYTES)
        return cfg_bad_key(cf, "display", "frame_interval", err,
                       "%.0f frames of %dx%d to keep need %.1f GB of host memory (at most %.0f "
                       "GB): record fewer (a longer frame_interval or a shorter duration)",
                       frames, rc->width, rc->height, frame_bytes / 1e9, RUN_MAX_MODEL_BYTES / 1e9);
    if (rc->method == M_SERIAL_RC && rc->vcpus < 2)
        return cfg_bad_key(cf, "run", "vcpus", err,
                       "serial_rc needs at least 2 (a front end and a tracer)");
    if (rc->method == M_FRAMELESS && rc->frameless_tasks == FRAMELESS_MASTER && rc->vcpus < 2)
        return cfg_bad_key(cf, "run", "vcpus", err,
                       "frameless needs at least 2 (a master and a tracer; [frameless] tasks = "
                       "self runs on 1)");
    return run_arrays_check(cf, rc, err);
}

/* A value the file itself lists (a sweep picks one): it keeps its line,
 * so errors point there and paths stay relative to the file. */
static int apply_file_value(cfg_file *cf, const char *set, rc_err *err)
{
    const char *eq = strchr(set, '='), *dot = strchr(set, '.');
    if (!eq || !dot || dot > eq)
        return rc_fail(err, "internal: bad sweep value '%s'", set);
    char sec[64], key[64];
    snprintf(sec, sizeof sec, "%.*s", (int)(dot - set), set);
    snprintf(key, sizeof key, "%.*s", (int)(eq - dot - 1), dot + 1);
    cfg_entry *e = (cfg_entry *)cfg_peek(cf, sec, key);
    if (!e || strlen(eq + 1) >= sizeof e->value)
        return rc_fail(err, "internal: sweep value '%s' not in the file", set);
    strcpy(e->value, eq + 1);
    return 0;
}

int run_config_load(const char *path, char *const *sets, int nsets, run_config *rc,
                    rc_err *err)
{
    return run_config_load_sweep(path, NULL, 0, sets, nsets, rc, err);
}

int run_config_load_sweep(const char *path, char *const *file_values, int nfile,
                          char *const *sets, int nsets, run_config *rc, rc_err *err)
{
    memset(rc, 0, sizeof *rc);
    if (strlen(path) >= sizeof rc->config_path)
        return rc_fail(err, "%.60s...: path too long (at most %d characters)", path,
                       CFG_PATH_MAX - 1);
    snprintf(rc->config_path, sizeof rc->config_path, "%s", path);
    const char *base = strrchr(path, '/');
    snprintf(rc->experiment, sizeof rc->experiment, "%s", base ? base + 1 : path);
    char *dot = strrchr(rc->experiment, '.');
    if (dot && strcmp(dot, ".ini") == 0)
        *dot = '\0';
    cfg_file cf;
    if (cfg_load(path, &cf, err))
        return -1;
    first_values(&cf);
    /* [sweep] is the sweep's (sweep.h), not a run's: consumed here unread */
    const char *zip;
    int bad = cfg_string(&cf, "sweep", "zip", 0, "", &zip, err);
    for (int i = 0; i < nfile && !bad; i++)
        bad = apply_file_value(&cf, file_values[i], err);
    for (int i = 0; i < nsets && !bad; i++)
        bad = apply_set(&cf, sets[i], err);
    if (!bad)
        bad = load_keys(&cf, rc, err) || cfg_check_unused(&cf, err) || load_machine(rc, err) ||
              cross_checks(&cf, rc, err) ||
              scene_input_file(rc->scene_path, rc->patch_path, sizeof rc->patch_path, err);
    cfg_free(&cf);
    return bad ? -1 : 0;
}

/* ---- identity ---- */

static void append(char **buf, size_t *len, size_t *cap, const char *fmt, ...)
    __attribute__((format(printf, 4, 5)));

static void append(char **buf, size_t *len, size_t *cap, const char *fmt, ...)
{
    for (;;) {
        va_list ap;
        va_start(ap, fmt);
        int n = vsnprintf(*buf + *len, *cap - *len, fmt, ap);
        va_end(ap);
        if (n < 0)
            return;
        if ((size_t)n < *cap - *len) {
            *len += (size_t)n;
            return;
        }
        *buf = rc_or_abort(rc_grow(*buf, 1, *len + (size_t)n + 1, cap, 4096));
    }
}

/* An input file by its values: an INI file as its canonical text (its
 * keys and values sorted, no comments: cfg_canonical), another by its size
 * and content hash. Never by its name: the same values under another
 * name are the same run. */
static void append_file(char **buf, size_t *len, size_t *cap, const char *what, const char *path,
                        int as_hash)
{
    rc_err err;
    if (!as_hash) {
        cfg_file cf;
        char *values = cfg_load(path, &cf, &err) ? NULL : cfg_canonical(&cf);
        if (values)
            cfg_free(&cf);
        append(buf, len, cap, "\n# %s\n%s", what, values ? values : "(unreadable)\n");
        free(values);
        return;
    }
    char *text;
    size_t n;
    if (read_file(path, RUN_MAX_INPUT_BYTES, what, &text, &n, &err)) {
        append(buf, len, cap, "\n# %s (unreadable)\n", what);
        return;
    }
    append(buf, len, cap, "\n# %s: %zu bytes, content hash %016llx\n", what, n,
           (unsigned long long)hash_bytes(HASH_SEED, text, n));
    free(text);
}

/* A key's value as the identity text prints it (exact: 17 digits) or as
 * the summary does (9, for people). */
static void key_value(const run_key *k, const run_config *rc, int exact, char *out, size_t n)
{
    const char *real = exact ? "%.17g" : "%.9g";
    const char *at = (const char *)rc + k->at;
    switch (k->type) {
    case RK_INT:
        snprintf(out, n, "%d", *(const int *)at);
        return;
    case RK_LONG:
        snprintf(out, n, "%ld", *(const long *)at);
        return;
    case RK_DOUBLE:
    case RK_DOUBLE_OPEN:
        snprintf(out, n, real, *(const double *)at);
        return;
    case RK_CHOICE:
        snprintf(out, n, "%s", k->names[*(const int *)at]);
        return;
    case RK_VEC3: {
        const vec3 *v = (const vec3 *)at;
        snprintf(out, n, exact ? "%.17g %.17g %.17g" : "%.9g %.9g %.9g", v->x, v->y, v->z);
        return;
    }
    case RK_PATH:
        snprintf(out, n, "%s", at);
        return;
    }
    assert(0 && "a run key of no known type");
}

/* Whether the run's identity includes key k (the summary prints the same). */
static int key_in_text(const run_key *k, const run_config *rc)
{
    if (k->text == RK_TEXT_IF_SET) {
        const char *at = (const char *)rc + k->at;
        assert(k->type == RK_DOUBLE || k->type == RK_INT);
        return k->type == RK_INT ? *(const int *)at != (int)k->def : *(const double *)at != k->def;
    }
    return k->text == RK_TEXT || (k->text == RK_TEXT_IF_QUANTUM && rc->sync == 1) ||
           (k->text == RK_TEXT_IF_FRAMELESS && rc->method == M_FRAMELESS);
}

void run_config_print(const run_config *rc, FILE *f)
{
    const char *section = NULL;
    for (size_t i = 0; i < run_nkeys; i++) {
        const run_key *k = &run_keys[i];
        if (!key_in_text(k, rc))
            continue;
        if (!section || strcmp(k->section, section) != 0) {
            fprintf(f, "%sconfig [%s]:", section ? "\n" : "", k->section);
            section = k->section;
        }
        char value[160];
        key_value(k, rc, 0, value, sizeof value);
        fprintf(f, " %s=%s", k->key, value);
    }
    if (section)
        fprintf(f, "\n");
}

char *run_config_text(const run_config *rc, int native)
{
    size_t len = 0, cap = 4096;
    char *b = malloc(cap);
    if (!b)
        abort();
    b[0] = '\0';
    append(&b, &len, &cap, "[run]\nexperiment = %s\nmode = %s\n", rc->experiment,
           native ? "native" : "simulated");
    const char *section = "run";
    for (size_t i = 0; i < run_nkeys; i++) {
        const run_key *k = &run_keys[i];
        if (!key_in_text(k, rc))
            continue;
        if (strcmp(k->section, section) != 0)
            append(&b, &len, &cap, "[%s]\n", section = k->section);
        char value[160];
        key_value(k, rc, 1, value, sizeof value);
        append(&b, &len, &cap, "%s = %s\n", k->key, value);
    }
    append_file(&b, &len, &cap, "scene", rc->scene_path, 0);
    /* A native run runs on the host: the machine file is no input of it,
     * so a new fit of the host's costs (rcsim validate) finds the native
     * runs measured before it. */
    if (!native)
        append_file(&b, &len, &cap, "machine", rc->machine_path, 0);
    if (rc->patch_path[0])
        append_file(&b, &len, &cap, "patch file", rc->patch_path, 1);
    return b;
}

/* The next part of an old identity text at *p: "\n# WHAT: " then its
 * header line and its body up to the next such part, or NULL at the end. */
static const char *const old_parts[] = {"\n# scene: ", "\n# machine: ", "\n# patch file: "};

static const char *next_old_part(const char *p, int *which)
{
    const char *first = NULL;
    for (int i = 0; i < 3; i++) {
        const char *at = strstr(p, old_parts[i]);
        if (at && (!first || at < first))
            first = at, *which = i;
    }
    return first;
}

char *run_config_rekey(const char *old_text)
{
    int which = -1;
    const char *part = next_old_part(old_text, &which);
    if (!part || which != 0)
        return NULL; /* every run names its scene first */
    size_t len = 0, cap = 4096;
    char *b = rc_or_abort(malloc(cap));
    b[0] = '\0';
    append(&b, &len, &cap, "%.*s", (int)(part - old_text), old_text);
    while (part) {
        int kind = which;
        const char *head = part + strlen(old_parts[kind]), *eol = strchr(head, '\n');
        const char *next = next_old_part(head, &which);
        size_t header = eol ? (size_t)(eol - head) : strlen(head);
        if (header >= 13 && memcmp(head + header - 13, " (unreadable)", 13) == 0) {
            free(b);
            return NULL;
        }
        if (kind == 2) { /* "PATH, N bytes, content hash H": the path goes */
            const char *ch = strstr(head, " bytes, content hash "), *num = ch;
            while (num && num > head && num[-1] >= '0' && num[-1] <= '9')
                num--;
            if (!ch || !eol || ch > eol || num - head < 2 || memcmp(num - 2, ", ", 2) != 0) {
                free(b);
                return NULL;
            }
            append(&b, &len, &cap, "\n# patch file: %.*s\n", (int)(eol - num), num);
        } else {
            const char *body = eol ? eol + 1 : head + strlen(head);
            size_t n = (size_t)((next ? next : body + strlen(body)) - body);
            char *raw = rc_or_abort(malloc(n + 1));
            memcpy(raw, body, n);
            raw[n] = '\0';
            cfg_file cf;
            rc_err err;
            char *values = cfg_load_text(kind ? "machine" : "scene", raw, &cf, &err)
                               ? NULL
                               : cfg_canonical(&cf);
            if (values)
                cfg_free(&cf);
            free(raw);
            if (!values) {
                free(b);
                return NULL;
            }
            append(&b, &len, &cap, "\n# %s\n%s", kind ? "machine" : "scene", values);
            free(values);
        }
        part = next;
    }
    return b;
}

uint64_t run_config_hash(const char *text) { return hash_bytes(HASH_SEED, text, strlen(text)); }

int run_key_columns(const run_config *rc, run_key_value *out)
{
    int n = 0;
    for (size_t i = 0; i < run_nkeys; i++) {
        const run_key *k = &run_keys[i];
        if (!k->column)
            continue;
        assert(n < RUN_KEY_COLUMNS_MAX);
        run_key_value *v = &out[n++];
        const char *at = (const char *)rc + k->at;
        v->name = k->key;
        v->text = NULL;
        v->is_real = 0;
        if (k->type == RK_INT)
            v->integer = *(const int *)at;
        else if (k->type == RK_LONG)
            v->integer = *(const long *)at;
        else if (k->type == RK_CHOICE)
            v->text = k->names[*(const int *)at];
        else {
            assert(k->type == RK_DOUBLE || k->type == RK_DOUBLE_OPEN);
            v->is_real = 1;
            v->real = *(const double *)at;
        }
    }
    return n;
}
