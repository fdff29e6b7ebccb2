/* dbq.h - one-value queries on a results database for the tests: the
 * first column of the first row, a failed test when the SQL is bad.
 * Include after cmocka.h. */
#ifndef RC_TEST_DBQ_H
#define RC_TEST_DBQ_H

#include <math.h>
#include <sqlite3.h>

/* -1 when there is no row */
static inline long dbq_long(sqlite3 *db, const char *sql)
{
    sqlite3_stmt *st;
    if (sqlite3_prepare_v2(db, sql, -1, &st, NULL) != SQLITE_OK)
        fail_msg("%s: %s", sql, sqlite3_errmsg(db));
    long v = sqlite3_step(st) == SQLITE_ROW ? (long)sqlite3_column_int64(st, 0) : -1;
    sqlite3_finalize(st);
    return v;
}

/* NaN when there is no row */
static inline double dbq_double(sqlite3 *db, const char *sql)
{
    sqlite3_stmt *st;
    if (sqlite3_prepare_v2(db, sql, -1, &st, NULL) != SQLITE_OK)
        fail_msg("%s: %s", sql, sqlite3_errmsg(db));
    double v = sqlite3_step(st) == SQLITE_ROW ? sqlite3_column_double(st, 0) : NAN;
    sqlite3_finalize(st);
    return v;
}

#endif
