/* record.c - one run from its configuration to its rows in the results
 * database: skipped when its config hash is there already, copied when
 * a twin is (db_merge.c), else executed, printed and written in one
 * transaction (see results_db.c). */
#include "record.h"

#include <assert.h>
#include <libgen.h>
#include <limits.h>
#include <stdlib.h>
#include <string.h>

#include "methods.h"
#include "refcache.h"

void record_hash_hex(const char *config_text, char hash[20])
{
    snprintf(hash, 20, "%016llx", (unsigned long long)run_config_hash(config_text));
}

void record_run_hash(const run_config *rc, int native, char hash[20])
{
    char *text = run_config_text(rc, native);
    record_hash_hex(text, hash);
    free(text);
}

/* A run as the findings name it when it is missing. */
static char *run_words(const run_config *rc)
{
    const char *name = strrchr(rc->scene_path, '/');
    name = name ? name + 1 : rc->scene_path;
    int sl = (int)strcspn(name, ".");
    return sqlite3_mprintf("%.*s %s vcpus=%d %dx%d tile %d %s %s migration %s, %s, %g s", sl,
                           name, method_names[rc->method], rc->vcpus, rc->width, rc->height,
                           rc->tile_size, scheduling_names[rc->scheduling],
                           placement_names[rc->placement], rc->migration ? "on" : "off",
                           rc->machine_name, rc->duration);
}

int record_plan(const char *db_path, const run_config *rcs, int n, int native, rc_err *err)
{
    assert(n >= 1);
    sqlite3 *db = NULL;
    char (*hash)[20] = calloc((size_t)n, sizeof *hash);
    char **words = calloc((size_t)n, sizeof *words);
    int status = !hash || !words ? rc_fail(err, "out of memory for the sweep's plan") : 0;
    for (int i = 0; !status && i < n; i++) {
        record_run_hash(&rcs[i], native, hash[i]);
        words[i] = run_words(&rcs[i]);
        if (!words[i])
            status = rc_fail(err, "out of memory for the sweep's plan");
    }
    if (!status)
        status = db_open(db_path, &db, err);
    if (!status)
        status = db_set_plan(db, rcs[0].experiment, n, (const char (*)[20])hash, words, err);
    db_close(db);
    for (int i = 0; words && i < n; i++)
        sqlite3_free(words[i]);
    free(words);
    free(hash);
    return status;
}

/* Reference images are kept in refcache/ beside a database file (not an
 * in-memory one): the runs written there, and a parallel sweep's shards,
 * share them. */
static void use_refcache_beside(sqlite3 *db)
{
    const char *file = db ? sqlite3_db_filename(db, "main") : NULL;
    char copy[PATH_MAX], dir[PATH_MAX + 16];
    if (!file || !*file || snprintf(copy, sizeof copy, "%s", file) >= (int)sizeof copy) {
        refcache_use_dir(NULL);
        return;
    }
    snprintf(dir, sizeof dir, "%s/refcache", dirname(copy));
    refcache_use_dir(dir);
}

/* Whether db holds the run (text, hash) already: 1 if it does, else 0
 * with *twin (unless twin is NULL: not looked for) the id of a twin to
 * copy, 0 if none; -1 on error. */
static int lookup(const run_config *rc, sqlite3 *db, const char *text, const char *hash,
                  long *twin, rc_err *err)
{
    int done = db_has_run(db, hash, err);
    if (done == 0 && twin && (*twin = db_find_twin(db, rc, text, err)) < 0)
        done = -1;
    return done;
}

int record_settled(const run_config *rc, int native, sqlite3 *db, rc_err *err)
{
    char *text = run_config_text(rc, native);
    char hash[20];
    record_hash_hex(text, hash);
    long twin = 0;
    int done = lookup(rc, db, text, hash, &twin, err);
    free(text);
    return done < 0 ? -1 : done || twin > 0;
}

int record_run(const run_config *rc, scene *given, int native, sqlite3 *db,
                  const char *frames_dir, FILE *out, record_outcome *how, rc_err *err)
{
    char *text = run_config_text(rc, native);
    char hash[20];
    record_hash_hex(text, hash);
    *how = RECORD_RAN;
    long twin = 0;
    /* a run asked for its frames runs: a copy would write none */
    int done = db ? lookup(rc, db, text, hash, frames_dir ? NULL : &twin, err) : 0;
    if (done == 1)
        *how = RECORD_SKIPPED;
    else if (done == 0 && twin > 0) {
        /* copied in its place; 0: another process wrote the run meanwhile */
        long id = db_copy_twin(db, twin, rc->experiment, text, hash, err);
        done = id < 0 ? -1 : 1;
        *how = id == 0 ? RECORD_SKIPPED : RECORD_COPIED;
    }
    if (done != 0) {
        free(text);
        return done < 0 ? -1 : 0;
    }
    scene own, *s = given ? given : &own;
    if (!given && scene_load(rc->scene_path, &own, err)) {
        free(text);
        return -2; /* bad input */
    }
    use_refcache_beside(db);
    run_result r;
    int rc_run = run_execute(rc, s, native, frames_dir, &r, err);
    if (rc_run == 0) {
        if (out)
            run_print(rc, &r, out);
        long id = db ? db_write_run(db, rc, s, &r, native, text, hash, err) : 1;
        if (id < 0)
            rc_run = -1;
        else if (id == 0)
            *how = RECORD_SKIPPED; /* another process wrote this run meanwhile */
    }
    run_result_free(&r);
    if (!given)
        scene_free(&own);
    free(text);
    return rc_run;
}
