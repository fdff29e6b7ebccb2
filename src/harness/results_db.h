/* results_db.h - the results database (SQLite): runs, components, frames
 * and per-vCPU rows, each run written in one transaction. */
#ifndef RC_RESULTS_DB_H
#define RC_RESULTS_DB_H

#include <sqlite3.h>

#include "run.h"

#define DB_DEFAULT_PATH "results/results.db"

/* Opens (creating folder, file and schema as needed) with a rollback journal and a
 * busy timeout, so several processes can write one database. Checks first,
 * writing nothing, that path can hold results: not empty, not in memory,
 * and, if it exists, an SQLite file with no tables or with rcsim's; those
 * are bad input and return -2 (other failures -1). */
int db_open(const char *path, sqlite3 **db, rc_err *err);
/* db_open's checks alone, writing nothing: 0 when path may hold results,
 * -2 (bad input, the message in err) when not. */
int db_check_target(const char *path, rc_err *err);
/* A database with rcsim's schema in memory (merge checks shards on it). */
int db_open_scratch(sqlite3 **db, rc_err *err);
/* Opens an existing results database read-only, for commands that must
 * never write; refuses a file that is not one (no rcsim tables). */
int db_open_readonly(const char *path, sqlite3 **db, rc_err *err);
/* A file: URI that opens path read-only and makes no file beside it (for
 * ATTACH on a connection db_open made): immutable when asked, or when it
 * is a WAL database no connection has open. Caller sqlite3_free()s. */
char *db_readonly_uri(const char *path, int immutable);
void db_close(sqlite3 *db);
/* The rcsim version every row written records (git describe). */
const char *db_rcsim_version(void);

/* 1 if a finished run with this config hash is in the database. */
int db_has_run(sqlite3 *db, const char *hash_hex, rc_err *err);

/* Writes the run and everything under it in one transaction; on any
 * error nothing of it stays. Returns the new run id, 0 when the database
 * already holds a run with this hash (another process wrote it since the
 * caller looked), or -1. */
long db_write_run(sqlite3 *db, const run_config *rc, const scene *s, const run_result *r,
                  int native, const char *config_text, const char *hash_hex, rc_err *err);

/* Copies the finished runs of the shard database at shard_path whose
 * config hash db lacks, with all their rows, in one transaction; counts
 * them in *added and the runs db already had in *present. */
int db_merge_shard(sqlite3 *db, const char *shard_path, int *added, int *present, rc_err *err);

/* The part of a run's config text that its twins share: all but the
 * first line of [run], the experiment's name; NULL for a native run
 * (never a twin: it measures the host each time). */
const char *db_twin_text(const char *config_text);
/* The id of a finished simulated run whose config text is config_text
 * (rc's) but for the experiment's name (a twin, db_merge.c), 0 if none,
 * -1 on error. */
long db_find_twin(sqlite3 *db, const run_config *rc, const char *config_text, rc_err *err);
/* Copies run twin with all its rows as a run of experiment, with its own
 * config text and hash, in one transaction; returns the new id, 0 if
 * that hash is there already, -1 on error. */
long db_copy_twin(sqlite3 *db, long twin, const char *experiment, const char *config_text,
                  const char *hash_hex, rc_err *err);

/* 0 if shard_path is a results database with db's schema. */
int db_check_shard(sqlite3 *db, const char *shard_path, rc_err *err);

/* Records experiment's sweep plan, replacing the one before: point i is
 * the run of config hash hash[i], described by run[i]. The findings read
 * only the runs of their experiments' plans. One transaction. */
int db_set_plan(sqlite3 *db, const char *experiment, int n, const char (*hash)[20],
                char *const *run, rc_err *err);

/* Prints runs as a table; where_sql (may be NULL) filters them. */
int db_report(sqlite3 *db, const char *where_sql, FILE *out, rc_err *err);

#endif
