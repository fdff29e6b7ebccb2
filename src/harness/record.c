/* record.c - one run from its configuration to its rows in the results
 * database: skipped when its config hash is there already, copied when
 * a twin is (db_merge.c), else executed, printed and written in one
 * transaction (see results_db.c). */
#include "record.h"

#include <libgen.h>
#include <limits.h>
#include <stdlib.h>
#include <string.h>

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

int record_settled(const run_config *rc, int native, sqlite3 *db, rc_err *err)
{
    char *text = run_config_text(rc, native);
    char hash[20];
    record_hash_hex(text, hash);
    int done = db_has_run(db, hash, err);
    if (done == 0) {
        long twin = db_find_twin(db, rc, text, err);
        done = twin < 0 ? -1 : twin > 0;
    }
    free(text);
    return done;
}

/* A twin of the run in db copied in its place: 1 if one was, 0 if there
 * is none, -1 on error. */
static int copy_twin(const run_config *rc, sqlite3 *db, const char *text, const char *hash,
                     record_outcome *how, rc_err *err)
{
    long twin = db_find_twin(db, rc, text, err);
    if (twin <= 0)
        return (int)twin;
    long id = db_copy_twin(db, twin, rc->experiment, text, hash, err);
    if (id < 0)
        return -1;
    *how = id == 0 ? RECORD_SKIPPED : RECORD_COPIED; /* 0: written meanwhile */
    return 1;
}

int record_run(const run_config *rc, scene *given, int native, sqlite3 *db,
                  const char *frames_dir, FILE *out, record_outcome *how, rc_err *err)
{
    char *text = run_config_text(rc, native);
    char hash[20];
    record_hash_hex(text, hash);
    *how = RECORD_RAN;
    int done = db ? db_has_run(db, hash, err) : 0;
    if (done == 0 && db && !frames_dir)
        done = copy_twin(rc, db, text, hash, how, err);
    else if (done == 1)
        *how = RECORD_SKIPPED;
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
