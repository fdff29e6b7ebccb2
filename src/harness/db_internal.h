/* db_internal.h - what results_db.c (the schema, opening) and db_write.c
 * (a run's rows) share. */
#ifndef RC_DB_INTERNAL_H
#define RC_DB_INTERNAL_H

#include "results_db.h"

/* Fails with err: "results database FILE: what: SQLite's message" (and
 * the system's, where there is one); returns -1. */
int db_fail(sqlite3 *db, rc_err *err, const char *what);

/* 1 when schema_name's run identities are made as this rcsim makes them
 * (or it has no runs): its hashes can be compared with a new run's. */
int db_identity_current(sqlite3 *db, const char *schema_name);

#endif
