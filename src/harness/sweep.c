/* sweep.c - expanding an experiment's value lists into runs. */
#include "sweep.h"

#include <stdlib.h>
#include <string.h>

#include "config.h"
#include "grow.h"

typedef struct {
    char key[160]; /* section.key for the file's lists, the user's spelling for --set */
    char **values;
    int nvalues;
    int from_file;
    int dim; /* axes of one [sweep] zip share a dimension; others have their own */
} axis;

/* Splits "a, b, c" into trimmed values. */
static int split_values(const char *list, char ***out)
{
    int n = 1;
    for (const char *p = list; *p; p++)
        n += *p == ',';
    char **v = calloc((size_t)n, sizeof *v);
    if (!v)
        abort();
    const char *p = list;
    for (int i = 0; i < n; i++) {
        const char *end = strchr(p, ',');
        if (!end)
            end = p + strlen(p);
        while (p < end && (*p == ' ' || *p == '\t'))
            p++;
        const char *e = end;
        while (e > p && (e[-1] == ' ' || e[-1] == '\t'))
            e--;
        v[i] = strndup(p, (size_t)(e - p));
        p = *end ? end + 1 : end;
    }
    *out = v;
    return n;
}

static void add_axis(axis **axes, int *n, const char *key, const char *values, int from_file)
{
    for (int i = 0; i < *n; i++)
        if (strcmp((*axes)[i].key, key) == 0) { /* a --set replaces the file's list */
            for (int k = 0; k < (*axes)[i].nvalues; k++)
                free((*axes)[i].values[k]);
            free((*axes)[i].values);
            (*axes)[i].nvalues = split_values(values, &(*axes)[i].values);
            return;
        }
    size_t room = (size_t)*n; /* at least: the array grows here alone */
    axis *a = *axes = rc_or_abort(rc_grow(*axes, sizeof **axes, (size_t)*n + 1, &room, 4));
    snprintf(a[*n].key, sizeof a[*n].key, "%s", key);
    a[*n].nvalues = split_values(values, &a[*n].values);
    a[*n].from_file = from_file;
    a[*n].dim = -1;
    (*n)++;
}

static void axes_free(axis *axes, int naxes)
{
    for (int k = 0; k < naxes; k++) {
        for (int j = 0; j < axes[k].nvalues; j++)
            free(axes[k].values[j]);
        free(axes[k].values);
    }
    free(axes);
}

/* [sweep] zip = section.key, ...: those lists are read side by side, one
 * run per position, instead of crossed (a designed set of cases, such as
 * the validate experiment's). They must list the same number of values. */
static int zip_axes(cfg_file *cf, axis *axes, int naxes, rc_err *err)
{
    const cfg_entry *z = cfg_peek(cf, "sweep", "zip");
    if (!z)
        return 0;
    char **keys;
    int nkeys = split_values(z->value, &keys), bad = 0, first = -1;
    for (int i = 0; i < nkeys && !bad; i++) {
        int k = 0;
        while (k < naxes && strcmp(axes[k].key, keys[i]) != 0)
            k++;
        if (k == naxes)
            bad = cfg_bad(cf, z, err, "'%s' lists no values in this file", keys[i]);
        else if (axes[k].dim >= 0)
            bad = cfg_bad(cf, z, err, "'%s' is named twice", keys[i]);
        else if (first >= 0 && axes[k].nvalues != axes[first].nvalues)
            bad = cfg_bad(cf, z, err, "'%s' lists %d values, '%s' %d: zipped lists must be as long",
                          keys[i], axes[k].nvalues, axes[first].key, axes[first].nvalues);
        else
            axes[k].dim = first = first < 0 ? k : first;
    }
    for (int i = 0; i < nkeys; i++)
        free(keys[i]);
    free(keys);
    return bad;
}

int sweep_expand(const char *path, char *const *sets, int nsets, sweep_plan *plan, rc_err *err)
{
    memset(plan, 0, sizeof *plan);
    cfg_file cf;
    if (cfg_load(path, &cf, err))
        return -1;
    axis *axes = NULL;
    int naxes = 0;
    for (int i = 0; i < cf.count; i++)
        if (strchr(cf.entries[i].value, ',') && strcmp(cf.entries[i].section, "sweep") != 0) {
            char key[160];
            snprintf(key, sizeof key, "%s.%s", cf.entries[i].section, cf.entries[i].key);
            add_axis(&axes, &naxes, key, cf.entries[i].value, 1);
        }
    int zbad = zip_axes(&cf, axes, naxes, err);
    cfg_free(&cf);
    if (zbad) {
        axes_free(axes, naxes);
        return -1;
    }
    /* --set keys are bare or section.key; run_config_load resolves them,
     * so axes from --set keep the user's spelling */
    for (int i = 0; i < nsets; i++) {
        const char *eq = strchr(sets[i], '=');
        if (!eq) {
            axes_free(axes, naxes);
            return rc_fail(err, "--set '%s': expected KEY=VALUE", sets[i]);
        }
        char key[160];
        snprintf(key, sizeof key, "%.*s", (int)(eq - sets[i]), sets[i]);
        /* the file's list of the same key gives way to the --set */
        for (int k = 0; k < naxes; k++) {
            const char *dot = strchr(axes[k].key, '.');
            if (strcmp(axes[k].key, key) == 0 || (dot && strcmp(dot + 1, key) == 0)) {
                for (int j = 0; j < axes[k].nvalues; j++)
                    free(axes[k].values[j]);
                free(axes[k].values);
                axes[k] = axes[--naxes];
                k--;
            }
        }
        add_axis(&axes, &naxes, key, eq + 1, 0);
    }
    if (naxes > 256) {
        axes_free(axes, naxes);
        return rc_fail(err, "%s: more than 256 keys list values", path);
    }
    /* the dimensions: each zip group once (its label is its first axis's
     * index in the file), every other axis alone */
    int dim_of[256], dim_n[256], ndims = 0;
    for (int k = 0; k < naxes; k++) {
        int d = 0;
        while (d < k && !(axes[k].dim >= 0 && axes[d].dim == axes[k].dim))
            d++;
        if (d == k) {
            dim_n[ndims] = axes[k].nvalues;
            dim_of[k] = ndims++;
        } else
            dim_of[k] = dim_of[d];
    }
    long total = 1;
    for (int d = 0; d < ndims; d++) {
        total *= dim_n[d];
        if (total > 1000000) {
            axes_free(axes, naxes);
            return rc_fail(err, "%s: the sweep has more than a million runs", path);
        }
    }
    plan->points = calloc((size_t)total, sizeof *plan->points);
    if (!plan->points)
        abort();
    for (long p = 0; p < total; p++) {
        sweep_point *pt = &plan->points[p];
        pt->file_values = calloc((size_t)(naxes ? naxes : 1), sizeof *pt->file_values);
        pt->sets = calloc((size_t)(naxes ? naxes : 1), sizeof *pt->sets);
        if (!pt->file_values || !pt->sets)
            abort();
        int idx_of[256];
        long rest = p;
        for (int d = ndims - 1; d >= 0; d--) {
            idx_of[d] = (int)(rest % dim_n[d]);
            rest /= dim_n[d];
        }
        for (int k = 0; k < naxes; k++) {
            const char *val = axes[k].values[idx_of[dim_of[k]]];
            size_t n = strlen(axes[k].key) + strlen(val) + 2;
            char *kv = malloc(n);
            if (!kv)
                abort();
            snprintf(kv, n, "%s=%s", axes[k].key, val);
            if (axes[k].from_file)
                pt->file_values[pt->nfile++] = kv;
            else
                pt->sets[pt->nsets++] = kv;
        }
    }
    plan->npoints = (int)total;
    axes_free(axes, naxes);
    return 0;
}

void sweep_plan_free(sweep_plan *plan)
{
    for (int p = 0; p < plan->npoints; p++) {
        for (int k = 0; k < plan->points[p].nsets; k++)
            free(plan->points[p].sets[k]);
        for (int k = 0; k < plan->points[p].nfile; k++)
            free(plan->points[p].file_values[k]);
        free(plan->points[p].sets);
        free(plan->points[p].file_values);
    }
    free(plan->points);
    memset(plan, 0, sizeof *plan);
}

int sweep_load_runs(const char *path, char *const *sets, int nsets, run_config **rcs, int *n,
                    rc_err *err)
{
    sweep_plan plan = {0};
    *rcs = NULL;
    *n = 0;
    if (sweep_expand(path, sets, nsets, &plan, err))
        return -1;
    run_config *r = calloc((size_t)plan.npoints, sizeof *r);
    if (!r) {
        sweep_plan_free(&plan);
        return rc_fail(err, "out of memory");
    }
    for (int p = 0; p < plan.npoints; p++)
        if (run_config_load_sweep(path, plan.points[p].file_values, plan.points[p].nfile,
                                  plan.points[p].sets, plan.points[p].nsets, &r[p], err)) {
            char why[sizeof err->msg];
            snprintf(why, sizeof why, "%s", err->msg);
            rc_fail(err, "run %d of %d: %s", p + 1, plan.npoints, why);
            free(r);
            sweep_plan_free(&plan);
            return -1;
        }
    *rcs = r;
    *n = plan.npoints;
    sweep_plan_free(&plan);
    return 0;
}
