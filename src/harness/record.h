/* record.h - a run recorded in the results database, resumable by its
 * config hash. */
#ifndef RC_RECORD_H
#define RC_RECORD_H

#include <stdio.h>

#include "results_db.h"
#include "run.h"

/* The run's config hash as 16 hex digits, the key of resume and merge. */
void record_hash_hex(const char *config_text, char hash[20]);
void record_run_hash(const run_config *rc, int native, char hash[20]);

/* Records the n runs rcs (one experiment's sweep, in plan order) as that
 * experiment's plan in the database at db_path (db_set_plan). */
int record_plan(const char *db_path, const run_config *rcs, int n, int native, rc_err *err);

typedef enum {
    RECORD_RAN,     /* executed and written */
    RECORD_SKIPPED, /* its config hash was done in db already */
    RECORD_COPIED   /* a twin in db was copied (db_find_twin) */
} record_outcome;

/* 1 if db holds the run already, or a twin of it to copy: recording it
 * then needs no scene; 0 if not; -1 on error. */
int record_settled(const run_config *rc, int native, sqlite3 *db, rc_err *err);

/* Runs one configuration and writes it to db (if db is not NULL) unless
 * its hash is already done there, or copies a twin found there instead of
 * running (not when frames_dir asks for its frames). *how says which
 * happened. Prints the run's table to out when out is not NULL and it
 * ran. s is the run's scene if the caller has loaded it already, or NULL
 * to load it here. */
int record_run(const run_config *rc, scene *s, int native, sqlite3 *db, const char *frames_dir,
               FILE *out, record_outcome *how, rc_err *err);

#endif
