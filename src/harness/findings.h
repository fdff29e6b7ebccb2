/* findings.h - the seed's findings, each checked from the runs in a
 * results database by a rule it states (`rcsim findings`). */
#ifndef RC_FINDINGS_H
#define RC_FINDINGS_H

#include <sqlite3.h>
#include <stdio.h>

#include "err.h"

enum { FINDING_HOLDS, FINDING_FAILS, FINDING_NO_DATA };
extern const char *const finding_verdicts[4];

/* Evaluates every finding on db and prints one line each:
 * "finding: ID holds|fails|no-data  RULE  NUMBERS". A finding reads only
 * the runs of its experiments' recorded sweeps (the plans table, matched
 * by config hash); a no-data line names the planned runs that are
 * missing. Returns how many findings there are, -1 if the database
 * cannot be read. */
int findings_print(sqlite3 *db, FILE *out);

/* How many findings there are, and the id of finding i. */
int findings_count(void);
const char *findings_id(int i);

/* Every finding's verdict (verdicts[findings_count()]) on the runs of the
 * sensitivity table's rows that which (SQL over it) picks. Reads only. */
int findings_evaluate(sqlite3 *db, const char *which, int *verdicts);

/* The findings over the ranges of the machine file's estimates: each
 * evaluated on the base runs of the sensitivity table and again on the
 * runs of every parameter at each end (rcsim sensitivity run on the
 * experiments the findings read); one line each: whether it holds at
 * every end, or at which ends it flips. Reads only (temporary views).
 * Returns the number of findings, or -1 with SQLite's message in err on a
 * database error. */
int findings_over_ranges(sqlite3 *db, FILE *out, rc_err *err);

#endif
