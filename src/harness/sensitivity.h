/* sensitivity.h - how far a prediction moves within what is not known:
 * the ranges a machine file gives its values, a machine file with one of
 * them at an end of its range, and the sensitivity table that says which
 * run had which.
 *
 * A range is written once, after its value in the machine file
 * ("local_ns = 300 [250, 350] ; estimate: why"); machine_load parses and
 * checks it, and this module takes the ranges from there. */
#ifndef RC_SENSITIVITY_H
#define RC_SENSITIVITY_H

#include <sqlite3.h>

#include "err.h"

typedef struct {
    char section[32];
    char key[64];
    int line;                /* 1-based line of the machine file; 0: a run key */
    double base, low, high;  /* the value and its range */
} sens_param;

typedef struct {
    char *text;              /* the machine file as read */
    sens_param *params;
    int nparams;
} sens_machine;

/* Reads path and every estimate's range, a value of the file ("VALUE
 * [LOW, HIGH]", checked by machine_load: a range that does not hold its
 * value is an error naming the file, line and key). */
int sens_machine_read(const char *path, sens_machine *m, rc_err *err);
void sens_machine_free(sens_machine *m);

/* The parameter named key, or NULL. */
const sens_param *sens_find(const sens_machine *m, const char *key);

/* The machine file's text with p's value replaced by value (the rest,
 * comments included, as it was). Caller frees. */
char *sens_variant_text(const sens_machine *m, const sens_param *p, double value);

/* Writes text to path whole (a temporary file renamed into place), unless
 * path already holds exactly that text. */
int sens_write_file(const char *path, const char *text, rc_err *err);

/* Every variant of m (each of the np keys ps at each end of its range),
 * loaded with config and the user's sets as its runs would be, before any
 * run starts or any variant is written: a range end can break a rule that
 * joins keys (cpus = nodes x cpus_per_node, a power of two, pages against
 * lines, the tag limit) which its own range does not see. Each is checked
 * from a scratch copy in a private folder under TMPDIR, removed after. On
 * an error, the range's own line (machine:LINE: KEY) leads the message.
 * Regression test: test_hostile3 sensitivity_checks_every_variant_first. */
int sens_check_variants(const char *config, char *const *sets, int nsets, const char *machine,
                        const sens_machine *m, const sens_param *const *ps, int np, rc_err *err);

/* Where a verdict turns between a (verdict va) and b (verdict vb): the
 * midpoint judged (judge returns its verdict, or -1 on an error) and the
 * bracket halved until it spans at most step, a whole-number range in
 * whole numbers. *lo_side and *hi_side: the last values with va and vb.
 * Stops early where a midpoint has neither verdict (no-data). Returns 0,
 * or -1 if judge failed. */
int sens_bisect(double a, double b, int va, int vb, double step, int integral,
                int (*judge)(double value, void *ctx), void *ctx, double *a_side,
                double *b_side);

/* The sensitivity table, made if missing. */
int sens_table_create(sqlite3 *db, rc_err *err);

/* Records that the run with config hash hash_hex had parameter at level
 * ("low", "base" or "high") with value, in the sensitivity table. 0 on
 * success, 1 when no such run is in the database, -1 on error. */
int sens_record(sqlite3 *db, const char *parameter, const char *level, double value,
                const char *hash_hex, rc_err *err);

#endif
