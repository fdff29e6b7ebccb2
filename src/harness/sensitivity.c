/* sensitivity.c - machine-file ranges, one-at-a-time variants and the
 * sensitivity table (see sensitivity.h). */
#include "sensitivity.h"

#include <assert.h>

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "config.h"
#include "grow.h"
#include "machine.h"
#include "readfile.h"
#include "sweep.h"

int sens_machine_read(const char *path, sens_machine *m, rc_err *err)
{
    memset(m, 0, sizeof *m);
    size_t len;
    if (read_file(path, CFG_MAX_BYTES, "machine file", &m->text, &len, err))
        return -1;
    /* the loader checks every range where it reads the value */
    run_machine *rm = machine_load(path, err);
    if (!rm) {
        sens_machine_free(m);
        return -1;
    }
    m->nparams = machine_range_count(rm);
    m->params = rc_or_abort(calloc((size_t)(m->nparams ? m->nparams : 1), sizeof *m->params));
    for (int i = 0; i < m->nparams; i++) {
        const machine_range *r = machine_range_at(rm, i);
        sens_param *p = &m->params[i];
        snprintf(p->section, sizeof p->section, "%s", r->section);
        snprintf(p->key, sizeof p->key, "%s", r->key);
        p->line = r->line;
        p->base = r->value, p->low = r->lo, p->high = r->hi;
    }
    machine_free(rm);
    return 0;
}

void sens_machine_free(sens_machine *m)
{
    free(m->text);
    free(m->params);
    memset(m, 0, sizeof *m);
}

const sens_param *sens_find(const sens_machine *m, const char *key)
{
    for (int i = 0; i < m->nparams; i++)
        if (strcmp(m->params[i].key, key) == 0)
            return &m->params[i];
    return NULL;
}

char *sens_variant_text(const sens_machine *m, const sens_param *p, double value)
{
    /* the line's start, then its value between '=' and the next blank or ';' */
    const char *line = m->text;
    for (int k = 1; k < p->line; k++)
        line = strchr(line, '\n') + 1;
    const char *v = strchr(line, '=') + 1;
    while (*v == ' ' || *v == '\t')
        v++;
    const char *vend = cfg_past_value(v);
    char num[40];
    snprintf(num, sizeof num, "%.17g", value);
    size_t head = (size_t)(v - m->text), tail = strlen(vend);
    char *out = rc_or_abort(malloc(head + strlen(num) + tail + 1));
    memcpy(out, m->text, head);
    strcpy(out + head, num);
    strcpy(out + head + strlen(num), vend);
    return out;
}

int sens_write_file(const char *path, const char *text, rc_err *err)
{
    char *old = NULL;
    size_t len;
    rc_err ignore;
    if (read_file(path, CFG_MAX_BYTES, "machine file", &old, &len, &ignore) == 0) {
        int same = strcmp(old, text) == 0;
        free(old);
        if (same)
            return 0;
    }
    char tmp[4096];
    if (snprintf(tmp, sizeof tmp, "%s.tmp", path) >= (int)sizeof tmp)
        return rc_fail(err, "%s: path too long", path);
    FILE *f = fopen(tmp, "w");
    if (!f)
        return rc_fail(err, "%s: cannot write: %s", tmp, strerror(errno));
    int bad = fputs(text, f) < 0;
    if (fclose(f) != 0 || bad || rename(tmp, path) != 0) {
        remove(tmp);
        return rc_fail(err, "%s: cannot write", path);
    }
    return 0;
}

/* path's text with every `from` replaced by `to`, in msg. */
static void replace_all(char *msg, size_t n, const char *from, const char *to)
{
    char out[sizeof ((rc_err *)0)->msg] = "";
    size_t len = 0, flen = strlen(from);
    for (const char *s = msg; *s && len + 1 < sizeof out;) {
        if (flen && strncmp(s, from, flen) == 0) {
            len += (size_t)snprintf(out + len, sizeof out - len, "%s", to);
            s += flen;
        } else {
            out[len++] = *s++;
        }
        if (len >= sizeof out)
            len = sizeof out - 1;
    }
    out[len] = '\0';
    snprintf(msg, n, "%s", out);
}

int sens_check_variants(const char *config, char *const *sets, int nsets, const char *machine,
                        const sens_machine *m, const sens_param *const *ps, int np, rc_err *err)
{
    char dir[4096], file[4200], mset[4300];
    if (scratch_dir(dir, sizeof dir, "variant", err))
        return -1;
    snprintf(file, sizeof file, "%s/variant.ini", dir);
    snprintf(mset, sizeof mset, "machine=%s", file);
    char **s = rc_or_abort(calloc((size_t)nsets + 2, sizeof *s));
    for (int i = 0; i < nsets; i++)
        s[i] = sets[i];
    s[nsets] = mset;
    int status = 0;
    for (int k = 0; k < np && !status; k++)
        for (int e = 0; e < 2 && !status; e++) {
            double value = e ? ps[k]->high : ps[k]->low;
            char *text = sens_variant_text(m, ps[k], value);
            run_config *rcs = NULL;
            int n = 0;
            status = sens_write_file(file, text, err) ||
                     sweep_load_runs(config, s, nsets + 1, &rcs, &n, err);
            free(text);
            free(rcs);
            if (status && strstr(err->msg, file)) {
                /* the variant's lines are the machine file's: name those */
                char why[sizeof err->msg];
                snprintf(why, sizeof why, "%s", err->msg);
                replace_all(why, sizeof why, file, machine);
                rc_fail(err, "%s:%d: %s: its range's %s end, %g, makes a machine a run refuses: %s",
                        machine, ps[k]->line, ps[k]->key, e ? "high" : "low", value, why);
            }
        }
    free(s);
    unlink(file);
    rmdir(dir);
    return status ? -1 : 0;
}

/* level 'probe': a value between the base and an end, where a
 * finding's verdict was bisected (rcsim sensitivity) */
static const char *sens_schema =
    "CREATE TABLE IF NOT EXISTS sensitivity ("
    " parameter TEXT NOT NULL,"
    " level TEXT NOT NULL CHECK (level IN ('low', 'base', 'high', 'probe')),"
    " value REAL NOT NULL, run_id INTEGER NOT NULL REFERENCES runs(id),"
    " PRIMARY KEY (parameter, level, run_id));";

int sens_table_create(sqlite3 *db, rc_err *err)
{
    sqlite3_stmt *st = NULL;
    int old = sqlite3_prepare_v2(db, "SELECT count(*) FROM sqlite_master WHERE name = "
                                     "'sensitivity' AND sql NOT LIKE '%''probe''%'",
                                 -1, &st, NULL) == SQLITE_OK &&
              sqlite3_step(st) == SQLITE_ROW && sqlite3_column_int(st, 0) > 0;
    sqlite3_finalize(st);
    /* a table an older rcsim made, whose levels check has no probe:
     * copied into the new one (the caller's transaction holds it whole) */
    if (old && sqlite3_exec(db, "ALTER TABLE sensitivity RENAME TO sensitivity_before_probes",
                            NULL, NULL, NULL) != SQLITE_OK)
        return rc_fail(err, "sensitivity table: %s", sqlite3_errmsg(db));
    if (sqlite3_exec(db, sens_schema, NULL, NULL, NULL) != SQLITE_OK ||
        (old && sqlite3_exec(db, "INSERT INTO sensitivity SELECT * FROM "
                                 "sensitivity_before_probes; DROP TABLE "
                                 "sensitivity_before_probes;",
                             NULL, NULL, NULL) != SQLITE_OK))
        return rc_fail(err, "sensitivity table: %s", sqlite3_errmsg(db));
    return 0;
}

int sens_record(sqlite3 *db, const char *parameter, const char *level, double value,
                const char *hash_hex, rc_err *err)
{
    sqlite3_stmt *st;
    const char *sql = "INSERT OR REPLACE INTO sensitivity (parameter, level, value, run_id) "
                      "SELECT ?1, ?2, ?3, id FROM runs WHERE config_hash = ?4";
    if (sqlite3_prepare_v2(db, sql, -1, &st, NULL) != SQLITE_OK)
        return rc_fail(err, "sensitivity table: %s", sqlite3_errmsg(db));
    sqlite3_bind_text(st, 1, parameter, -1, SQLITE_STATIC);
    sqlite3_bind_text(st, 2, level, -1, SQLITE_STATIC);
    sqlite3_bind_double(st, 3, value);
    sqlite3_bind_text(st, 4, hash_hex, -1, SQLITE_STATIC);
    int rc = sqlite3_step(st);
    sqlite3_finalize(st);
    if (rc != SQLITE_DONE)
        return rc_fail(err, "sensitivity table: %s", sqlite3_errmsg(db));
    return sqlite3_changes(db) ? 0 : 1;
}

int sens_bisect(double a, double b, int va, int vb, double step, int integral,
                int (*judge)(double value, void *ctx), void *ctx, double *a_side,
                double *b_side)
{
    assert(va != vb && step > 0);
    while (fabs(b - a) > step) {
        double mid = integral ? round((a + b) / 2) : (a + b) / 2;
        if (mid == a || mid == b)
            break;
        int v = judge(mid, ctx);
        if (v < 0)
            return -1;
        if (v == va)
            a = mid;
        else if (v == vb)
            b = mid;
        else
            break;
    }
    *a_side = a, *b_side = b;
    return 0;
}
