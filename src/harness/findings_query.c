/* findings_query.c - the queries the findings' rules read the results
 * database with, and the numbers a verdict carries (findings_internal.h). */
#include "findings_internal.h"

#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <string.h>

/* The first column of the first row of a query, NaN without one. */
double fq_q(sqlite3 *db, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    char *sql = sqlite3_vmprintf(fmt, ap);
    va_end(ap);
    double v = NAN;
    sqlite3_stmt *st = NULL;
    if (sql && sqlite3_prepare_v2(db, sql, -1, &st, NULL) == SQLITE_OK &&
        sqlite3_step(st) == SQLITE_ROW && sqlite3_column_type(st, 0) != SQLITE_NULL)
        v = sqlite3_column_double(st, 0);
    sqlite3_finalize(st);
    sqlite3_free(sql);
    return v;
}


/* A count or an id read back from the database as an int, or -1 when it
 * is not a whole number in [0, INT_MAX]: a hand-edited database may hold
 * 1e300 or NaN there, and a cast of that is undefined. Regression test:
 * test_hostile3 findings_on_a_hand_edited_database. */
int fq_as_int(double v)
{
    return v >= 0 && v <= INT_MAX && v == floor(v) ? (int)v : -1;
}

int fq_smallest_width(sqlite3 *db, const sel *s)
{
    int w = fq_as_int(fq_q(db, "SELECT min(width) FROM runs WHERE experiment = %Q AND scene = %Q AND "
                         "method = %Q AND status = 'done'",
                     s->exp, s->scene, s->method));
    return w < 0 ? 0 : w;
}

/* The newest finished run matching s, or -1. */
long fq_run_id(sqlite3 *db, sel s)
{
    if (s.width == 0)
        s.width = fq_smallest_width(db, &s);
    char dur[64] = "";
    if (s.duration > 0)
        snprintf(dur, sizeof dur, " AND abs(duration - %.17g) < 1e-9", s.duration);
    double id = fq_q(db,
                  "SELECT max(id) FROM runs r WHERE experiment = %Q AND scene = %Q AND "
                  "method = %Q AND vcpus = %d AND width = %d AND status = 'done'%s%s%s",
                  s.exp, s.scene, s.method, s.vcpus, s.width, dur, s.extra ? " AND " : "",
                  s.extra ? s.extra : "");
    return fq_as_int(id);
}

double fq_component(sqlite3 *db, long id, const char *what, const char *comp)
{
    return id < 0 ? NAN
                  : fq_q(db, "SELECT %s FROM components WHERE run_id = %ld AND component = %Q",
                      what, id, comp);
}

double fq_rate(sqlite3 *db, sel s, const char *comp)
{
    return fq_component(db, fq_run_id(db, s), "events_per_s_per_proc", comp);
}

double fq_column(sqlite3 *db, long id, const char *col)
{
    return id < 0 ? NAN : fq_q(db, "SELECT %s FROM runs WHERE id = %ld", col, id);
}

double fq_trace_share(sqlite3 *db, long id)
{
    return id < 0 ? NAN
                  : fq_q(db, "SELECT sum(CASE WHEN component = 'trace_rays' THEN virtual_seconds "
                          "ELSE 0 END) / sum(virtual_seconds) FROM components WHERE run_id = %ld",
                      id);
}

double fq_remote_share(sqlite3 *db, long id)
{
    return id < 0 ? NAN
                  : fq_q(db, "SELECT 1.0 * sum(remote_misses_1hop + remote_misses_2hops + "
                          "remote_misses_3hops + remote_misses_4hops) / sum(local_misses + "
                          "remote_misses_1hop + remote_misses_2hops + remote_misses_3hops + "
                          "remote_misses_4hops) FROM vcpus WHERE run_id = %ld",
                      id);
}

int fq_most_vcpus(sqlite3 *db, const char *exp, const char *scene, const char *method)
{
    int v = fq_as_int(fq_q(db, "SELECT max(vcpus) FROM runs WHERE experiment = %Q AND scene = %Q AND "
                         "method = %Q AND status = 'done'",
                     exp, scene, method));
    return v < 0 ? 0 : v;
}

/* ---- the verdict and its numbers ---- */


void fq_missing(numbers *n, const char *fmt, ...)
{
    if (!n->missing) {
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(n->why, sizeof n->why, fmt, ap);
        va_end(ap);
    }
    n->missing = 1;
}

/* The most renderers of exp's runs, which a rule compares with `base`
 * renderers: with no run above base there is nothing to compare (a
 * database whose largest count is 1 would compare a run with itself).
 * Regression test: test_hostile3 findings_without_their_runs_say_no_data. */
int fq_most_above(sqlite3 *db, numbers *n, const char *exp, const char *scene,
                      const char *method, int base)
{
    int most = fq_most_vcpus(db, exp, scene, method);
    if (most <= base)
        fq_missing(n, "%s has no %s %s run with more than %d renderer%s", exp, scene, method, base,
                base == 1 ? "" : "s");
    return most;
}

void fq_say(numbers *n, const char *fmt, ...)
{
    if (n->len >= sizeof n->text - 1)
        return;
    va_list ap;
    va_start(ap, fmt);
    int k = vsnprintf(n->text + n->len, sizeof n->text - n->len, fmt, ap);
    va_end(ap);
    if (k > 0)
        n->len += (size_t)k < sizeof n->text - n->len ? (size_t)k : sizeof n->text - 1 - n->len;
}

/* Notes every value the rule needs; one NaN (or infinity) makes the
 * finding no-data. */
double fq_need(numbers *n, double v)
{
    if (!isfinite(v))
        fq_missing(n, "its runs are not in the database");
    return v;
}

/* a / b, a ratio the rule needs: 0/0 or x/0 is no ratio, and no-data. */
double fq_ratio(numbers *n, double a, double b)
{
    if (!(b != 0) || !isfinite(a / b))
        fq_missing(n, "a ratio its rule needs has no value (%g / %g)", a, b);
    return a / b;
}

int fq_verdict(const numbers *n, int holds)
{
    return n->missing ? FINDING_NO_DATA : holds ? FINDING_HOLDS : FINDING_FAILS;
}
