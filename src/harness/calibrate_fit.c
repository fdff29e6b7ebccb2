/* calibrate_fit.c - the operation costs fitted to native runs of the
 * calibration cases (calibrate_fit, see calibrate.h). */
#include "calibrate.h"

#include <assert.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

/* Op counts of component c in a run, summed over its vCPUs. */
static double op_count(const run_result *sim, int c, int op)
{
    double n = 0;
    for (int v = 0; v < sim->nvcpus; v++)
        n += (double)sim->vcpu[v].region_ops[c][op];
    return n;
}

/* For each op, the component where it costs the most over all cases. */
static void op_homes(const calib_case *cases, int ncases, const uint64_t *cycles, int nops,
                     int *home)
{
    for (int op = 0; op < nops; op++) {
        double best = 0;
        home[op] = -1;
        for (int c = 0; c < C_COUNT; c++) {
            double n = 0;
            for (int k = 0; k < ncases; k++)
                n += op_count(cases[k].sim, c, op);
            if (n * (double)cycles[op] > best)
                best = n * (double)cycles[op], home[op] = c;
        }
    }
}

static double clamp_scale(double k) { return !isfinite(k) ? 1 : k < 0.01 ? 0.01 : k > 100 ? 100 : k; }

/* Solves the n x n system a x = b in place (a symmetric positive
 * definite: a Cholesky factorisation); returns -1 if it is not. */
static int solve_spd(double *a, double *b, int n)
{
    for (int j = 0; j < n; j++) {
        double d = a[j * n + j];
        for (int k = 0; k < j; k++)
            d -= a[j * n + k] * a[j * n + k];
        if (!(d > 0))
            return -1;
        a[j * n + j] = sqrt(d);
        for (int i = j + 1; i < n; i++) {
            double v = a[i * n + j];
            for (int k = 0; k < j; k++)
                v -= a[i * n + k] * a[j * n + k];
            a[i * n + j] = v / a[j * n + j];
        }
    }
    for (int i = 0; i < n; i++) { /* L y = b */
        for (int k = 0; k < i; k++)
            b[i] -= a[i * n + k] * b[k];
        b[i] /= a[i * n + i];
    }
    for (int i = n - 1; i >= 0; i--) { /* L^T x = y */
        for (int k = i + 1; k < n; k++)
            b[i] -= a[k * n + i] * b[k];
        b[i] /= a[i * n + i];
    }
    return 0;
}

/* How strongly a fitted op is held to the value it had, in units of its
 * share of the time (an op that takes 1% of a component's time is held
 * by its change of that 1%, not of its own value): small, so that what
 * the cases determine they determine, while what no case tells apart
 * (two ops always used in one ratio) moves together instead of running
 * off in opposite directions. */
#define FIT_PRIOR 1e-3

/* Component c's ops (those whose home it is) fitted to every calibration
 * case at once: with s[j] the scale of op j, each case asks that
 * sum_j a[k][j] s[j] = b[k], where a[k][j] is op j's time over the
 * measured time of case k, and b[k] what the ops must take of it (the
 * measured time less what the model holds: memory, waiting, other
 * components' ops). Least squares in
 * those relative terms (each case's error over its measured time), held
 * lightly (FIT_PRIOR) to the table the
 * passes started from, so that passes do not wander where the cases say
 * nothing; a scale that would
 * fall below the floor is held there and the rest fitted again (an
 * active set, so the fit never asks an op for negative time). Per-call
 * and per-event ops are told apart by cases with different tiles. */
static void fit_component(const calib_case *cases, int ncases, int c, const int *home,
                          double clock_hz, int nops, const calib_costs *start, calib_costs *cc)
{
    int ops[SIM_MAX_OPS], n = 0;
    for (int op = 0; op < nops; op++)
        if (home[op] == c)
            ops[n++] = op;
    double a[CALIB_MAX_CASES][SIM_MAX_OPS], b[CALIB_MAX_CASES];
    int rows = 0;
    for (int k = 0; k < ncases; k++) {
        const run_result *native = cases[k].native, *sim = cases[k].sim;
        if (!native->events[c] || !sim->events[c])
            continue;
        double ev = (double)sim->events[c], mine = 0;
        for (int j = 0; j < n; j++)
            mine += a[rows][j] = op_count(sim, c, ops[j]) * (double)cc->cycles[ops[j]] / ev;
        if (!(mine > 0))
            continue;
        /* relative to the measured time: a case whose memory alone takes
         * longer than the host did asks the ops for less than nothing, and
         * weighs no more than any other case for it */
        double want = native->seconds[c] / (double)native->events[c] * clock_hz;
        double held = sim->seconds[c] / ev * clock_hz - mine;
        if (!(want > 0))
            continue;
        for (int j = 0; j < n; j++)
            a[rows][j] /= want;
        b[rows] = (want - held) / want;
        rows++;
    }
    if (!rows)
        return;
    double s[SIM_MAX_OPS], prior[SIM_MAX_OPS];
    for (int j = 0; j < n; j++) { /* FIT_PRIOR x the op's mean square share */
        prior[j] = 0;
        for (int k = 0; k < rows; k++)
            prior[j] += a[k][j] * a[k][j] / rows;
        prior[j] = FIT_PRIOR * (prior[j] > 0 ? prior[j] : 1);
    }
    int floored[SIM_MAX_OPS] = {0};
    for (int round = 0; round <= n; round++) {
        double m[SIM_MAX_OPS * SIM_MAX_OPS] = {0}, rhs[SIM_MAX_OPS];
        for (int i = 0; i < n; i++) {
            /* held to the start's value: s = start / now */
            rhs[i] = floored[i] ? 0.01
                                : prior[i] * (double)start->cycles[ops[i]] / (double)cc->cycles[ops[i]];
            m[i * n + i] = floored[i] ? 1 : prior[i];
            for (int k = 0; k < rows && !floored[i]; k++) {
                double left = b[k]; /* what the free ops must make up */
                for (int j = 0; j < n; j++)
                    if (floored[j])
                        left -= a[k][j] * 0.01;
                rhs[i] += a[k][i] * left;
                for (int j = 0; j < n; j++)
                    if (!floored[j])
                        m[i * n + j] += a[k][i] * a[k][j];
            }
        }
        if (solve_spd(m, rhs, n))
            return; /* cannot happen with the prior on the diagonal */
        int worst = -1;
        for (int i = 0; i < n; i++) {
            s[i] = rhs[i];
            if (!floored[i] && s[i] < 0.01 && (worst < 0 || s[i] < s[worst]))
                worst = i;
        }
        if (worst < 0)
            break;
        floored[worst] = 1;
    }
    for (int j = 0; j < n; j++) {
        double scaled = round((double)cc->cycles[ops[j]] * clamp_scale(s[j]));
        cc->cycles[ops[j]] = scaled < 1 ? 1 : (uint64_t)scaled;
    }
}

void calibrate_fit(const calib_case *cases, int ncases, double clock_hz, int nops,
                   const calib_costs *start, calib_costs *cc)
{
    assert(ncases >= 1 && ncases <= CALIB_MAX_CASES);
    int home[SIM_MAX_OPS];
    op_homes(cases, ncases, cc->cycles, nops, home);
    for (int c = 0; c < C_COUNT; c++)
        fit_component(cases, ncases, c, home, clock_hz, nops, start, cc);
}
