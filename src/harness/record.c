/* record.c - one run from its configuration to its rows in the results
 * database: skipped when its config hash is there already, executed,
 * printed and written in one transaction (see results_db.c). */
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

int record_run(const run_config *rc, scene *given, int native, sqlite3 *db,
                  const char *frames_dir, FILE *out, int *skipped, rc_err *err)
{
    char *text = run_config_text(rc, native);
    char hash[20];
    record_hash_hex(text, hash);
    *skipped = 0;
    int done = db ? db_has_run(db, hash, err) : 0;
    if (done < 0 || done == 1) {
        *skipped = done == 1;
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
            *skipped = 1; /* another process wrote this run meanwhile */
    }
    run_result_free(&r);
    if (!given)
        scene_free(&own);
    free(text);
    return rc_run;
}
