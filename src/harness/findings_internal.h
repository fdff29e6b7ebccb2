/* findings_internal.h - what the findings' rules (findings_rules.c) are
 * written in: queries of the results database and a verdict's numbers
 * (findings_query.c); and the rules' table, which findings.c evaluates. */
#ifndef RC_FINDINGS_INTERNAL_H
#define RC_FINDINGS_INTERNAL_H

#include "findings.h"

/* A run's selection: experiment, scene and method, and optionally the
 * renderers, width (0: the experiment's smallest) and duration (0: any). */
typedef struct {
    const char *exp, *scene, *method;
    int vcpus, width;
    double duration;
    const char *extra; /* more SQL conditions on runs r, or NULL */
} sel;

/* What a rule says: its numbers, and whether one it needs is missing. */
typedef struct {
    char text[1024];
    size_t len;
    int missing;    /* a number the rule needs is not in the database */
    char why[256];  /* the first thing found missing */
} numbers;

/* The first column of the first row of a query, NaN without one. */
double fq_q(sqlite3 *db, const char *fmt, ...);
/* A count or an id read back from the database as an int, or -1 when it
 * is not a whole number in [0, INT_MAX]: a hand-edited database may hold
 * 1e300 or NaN there, and a cast of that is undefined. Regression test:
 * test_hostile3 findings_on_a_hand_edited_database. */
int fq_as_int(double v);
int fq_smallest_width(sqlite3 *db, const sel *s);
/* The newest finished run matching s, or -1. */
long fq_run_id(sqlite3 *db, sel s);
double fq_component(sqlite3 *db, long id, const char *what, const char *comp);
double fq_rate(sqlite3 *db, sel s, const char *comp);
double fq_column(sqlite3 *db, long id, const char *col);
double fq_trace_share(sqlite3 *db, long id);
double fq_remote_share(sqlite3 *db, long id);
int fq_most_vcpus(sqlite3 *db, const char *exp, const char *scene, const char *method);
void fq_missing(numbers *n, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
/* The most renderers of exp's runs, which a rule compares with `base`
 * renderers: with no run above base there is nothing to compare (a
 * database whose largest count is 1 would compare a run with itself).
 * Regression test: test_hostile3 findings_without_their_runs_say_no_data. */
int fq_most_above(sqlite3 *db, numbers *n, const char *exp, const char *scene,
                  const char *method, int base);
void fq_say(numbers *n, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
/* Notes every value the rule needs; one NaN (or infinity) makes the
 * finding no-data. */
double fq_need(numbers *n, double v);
/* a / b, a ratio the rule needs: 0/0 or x/0 is no ratio, and no-data. */
double fq_ratio(numbers *n, double a, double b);
int fq_verdict(const numbers *n, int holds);

typedef struct {
    const char *id, *rule;
    int (*eval)(sqlite3 *db, numbers *n);
    const char *exps; /* the experiments whose runs it reads */
} finding;

/* every finding, in the order they print; the count is checked against
 * the table where it is written (findings_rules.c) */
#define N_FINDINGS 23
extern const finding findings_all[N_FINDINGS];

#endif
