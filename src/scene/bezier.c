/* bezier.c - bicubic Bezier patch math and Newton ray intersection.
 *
 * Why leaves: Newton iteration converges quadratically only near the root.
 * Splitting each patch by de Casteljau until the pieces are small gives every
 * ray that enters a leaf's box a starting point (the leaf centre) close to
 * the answer, and the box tells Embree's BVH which leaves a ray can hit.
 *
 * Why it is careful: the teapot's lid top and bottom centre are degenerate
 * (a whole control row collapses to a point), so the Jacobian is singular
 * there. The step below is a damped least-squares step (Levenberg-Marquardt
 * with a tiny damping), which equals Newton where J is well conditioned and
 * stays bounded where it is not. */
#include "bezier.h"

#include <assert.h>
#include "grow.h"

#include <stdlib.h>
#include <string.h>

static void bernstein(double t, double b[4], double db[4])
{
    double s = 1.0 - t;
    b[0] = s * s * s;
    b[1] = 3.0 * t * s * s;
    b[2] = 3.0 * t * t * s;
    b[3] = t * t * t;
    db[0] = -3.0 * s * s;
    db[1] = 3.0 * s * s - 6.0 * t * s;
    db[2] = 6.0 * t * s - 3.0 * t * t;
    db[3] = 3.0 * t * t;
}

void bezier_eval(const bezier_patch *bp, double u, double v, vec3 *s, vec3 *su, vec3 *sv)
{
    /* Newton may step up to half a leaf outside it, never far */
    assert(u > -2 && u < 3 && v > -2 && v < 3);
    double bu[4], dbu[4], bv[4], dbv[4];
    bernstein(u, bu, dbu);
    bernstein(v, bv, dbv);
    vec3 S = v3(0, 0, 0), Su = S, Sv = S;
    for (int i = 0; i < 4; i++)
        for (int j = 0; j < 4; j++) {
            vec3 p = bp->p[i][j];
            S = v_add(S, v_mul(p, bv[i] * bu[j]));
            Su = v_add(Su, v_mul(p, bv[i] * dbu[j]));
            Sv = v_add(Sv, v_mul(p, dbv[i] * bu[j]));
        }
    *s = S;
    if (su)
        *su = Su;
    if (sv)
        *sv = Sv;
}

/* de Casteljau split of a cubic at 1/2 into left and right halves. */
static void split_curve(const vec3 c[4], vec3 l[4], vec3 r[4])
{
    vec3 a = v_lerp(c[0], c[1], 0.5), b = v_lerp(c[1], c[2], 0.5), d = v_lerp(c[2], c[3], 0.5);
    vec3 ab = v_lerp(a, b, 0.5), bd = v_lerp(b, d, 0.5);
    vec3 m = v_lerp(ab, bd, 0.5);
    l[0] = c[0], l[1] = a, l[2] = ab, l[3] = m;
    r[0] = m, r[1] = bd, r[2] = d, r[3] = c[3];
}

/* Splits along u (columns) into lo/hi halves. */
static void split_u(const bezier_patch *in, bezier_patch *lo, bezier_patch *hi)
{
    for (int i = 0; i < 4; i++)
        split_curve(in->p[i], lo->p[i], hi->p[i]);
}

static void split_v(const bezier_patch *in, bezier_patch *lo, bezier_patch *hi)
{
    for (int j = 0; j < 4; j++) {
        vec3 c[4], l[4], r[4];
        for (int i = 0; i < 4; i++)
            c[i] = in->p[i][j];
        split_curve(c, l, r);
        for (int i = 0; i < 4; i++)
            lo->p[i][j] = l[i], hi->p[i][j] = r[i];
    }
}

/* How far the patch strays from the bilinear patch through its corners:
 * the bilinear patch raised to degree 3 has the control points B(j/3, i/3),
 * so S - B is a Bezier patch with control points P_ij - B_ij and, by the
 * convex hull property, |S - B| <= the largest of them. */
static double bilinear_deviation(const bezier_patch *bp)
{
    vec3 q00 = bp->p[0][0], q10 = bp->p[0][3], q01 = bp->p[3][0], q11 = bp->p[3][3];
    double worst = 0;
    for (int i = 0; i < 4; i++)
        for (int j = 0; j < 4; j++) {
            double s = j / 3.0, t = i / 3.0;
            vec3 b = v_add(v_add(v_mul(q00, (1 - s) * (1 - t)), v_mul(q10, s * (1 - t))),
                           v_add(v_mul(q01, (1 - s) * t), v_mul(q11, s * t)));
            worst = fmax(worst, v_len(v_sub(bp->p[i][j], b)));
        }
    return worst;
}

static void box_of(const bezier_patch *bp, vec3 *lo, vec3 *hi)
{
    *lo = *hi = bp->p[0][0];
    for (int i = 0; i < 4; i++)
        for (int j = 0; j < 4; j++) {
            *lo = v_min(*lo, bp->p[i][j]);
            *hi = v_max(*hi, bp->p[i][j]);
        }
}

/* A leaf is flat enough when its bilinear deviation is at most
 * BEZIER_FLATNESS of its box diagonal (or it is at BEZIER_MAX_DEPTH). */
static int flat_enough(const bezier_patch *bp, int depth)
{
    if (depth >= BEZIER_MAX_DEPTH)
        return 1;
    vec3 lo, hi;
    box_of(bp, &lo, &hi);
    return bilinear_deviation(bp) <= BEZIER_FLATNESS * v_len(v_sub(hi, lo));
}

static int grow_leaves(bezier_set *set)
{
    bezier_leaf *grown = RC_GROW(set->leaves, set->nleaves, set->cap, 256);
    if (!grown)
        return -1;
    set->leaves = grown;
    return 0;
}

/* Splits into four until at least min_depth deep and flat enough. */
static int add_leaves(bezier_set *set, const bezier_patch *bp, int patch, int depth, int min_depth,
                      double u0, double u1, double v0, double v1)
{
    if (depth >= min_depth && flat_enough(bp, depth)) {
        if (grow_leaves(set))
            return -1;
        bezier_leaf *lf = &set->leaves[set->nleaves++];
        lf->cp = *bp;
        box_of(bp, &lf->lo, &lf->hi);
        lf->size = v_len(v_sub(lf->hi, lf->lo));
        lf->deviation = bilinear_deviation(bp);
        lf->u0 = u0, lf->u1 = u1, lf->v0 = v0, lf->v1 = v1;
        lf->patch = patch;
        lf->depth = depth;
        return 0;
    }
    bezier_patch a, b, aa, ab, ba, bb;
    double um = 0.5 * (u0 + u1), vm = 0.5 * (v0 + v1);
    split_u(bp, &a, &b);
    split_v(&a, &aa, &ab);
    split_v(&b, &ba, &bb);
    return add_leaves(set, &aa, patch, depth + 1, min_depth, u0, um, v0, vm) ||
           add_leaves(set, &ab, patch, depth + 1, min_depth, u0, um, vm, v1) ||
           add_leaves(set, &ba, patch, depth + 1, min_depth, um, u1, v0, vm) ||
           add_leaves(set, &bb, patch, depth + 1, min_depth, um, u1, vm, v1);
}

int bezier_build(const bezier_patch *patches, int count, int depth, bezier_set *set,
                 rc_err *err)
{
    memset(set, 0, sizeof *set);
    if (depth < 0 || depth > BEZIER_MAX_DEPTH)
        return rc_fail(err, "bezier subdivision depth %d outside 0..%d", depth,
                       BEZIER_MAX_DEPTH);
    for (int k = 0; k < count; k++)
        if (add_leaves(set, &patches[k], k, 0, depth, 0.0, 1.0, 0.0, 1.0)) {
            bezier_free(set);
            return rc_fail(err, "out of memory for the Bezier leaves of %d patches", count);
        }
    set->npatches = count;
    set->depth = depth;
    return 0;
}

void bezier_free(bezier_set *set)
{
    free(set->leaves);
    memset(set, 0, sizeof *set);
}

/* Two planes whose intersection is the ray: F(s,t) = 0 there. */
typedef struct {
    vec3 n1, n2;
    double d1, d2;
} ray_planes;

static ray_planes planes_of(vec3 o, vec3 d)
{
    ray_planes rp;
    vec3 dn = v_norm(d);
    vec3 a = fabs(dn.x) > fabs(dn.y) && fabs(dn.x) > fabs(dn.z) ? v3(dn.y, -dn.x, 0)
                                                                  : v3(0, dn.z, -dn.y);
    rp.n1 = v_norm(a);
    rp.n2 = v_norm(v_cross(rp.n1, dn));
    rp.d1 = -v_dot(rp.n1, o);
    rp.d2 = -v_dot(rp.n2, o);
    return rp;
}

/* A step shorter than this (in the leaf's (s,t)) ends the iteration. */
#define NEWTON_STEP_DONE 1e-3

/* Newton from (s,t). Returns 1 when |F| fell below tol inside the widened
 * domain; *s,*t hold the root. Gives up (0) as soon as the iterate lies
 * outside the leaf by more than twice its last step: Newton converges
 * quadratically near a root, so the root is then outside too, and the
 * neighbouring leaf that holds it finds it. */
static int newton(const bezier_leaf *lf, const ray_planes *rp, double *s, double *t, double tol,
                  int *iterations)
{
    double ss = *s, tt = *t;
    for (int it = 0; it < BEZIER_MAX_ITER; it++) {
        vec3 S, Su, Sv;
        bezier_eval(&lf->cp, ss, tt, &S, &Su, &Sv);
        (*iterations)++;
        double f1 = v_dot(rp->n1, S) + rp->d1, f2 = v_dot(rp->n2, S) + rp->d2;
        if (fabs(f1) + fabs(f2) < tol) {
            *s = ss, *t = tt;
            return 1;
        }
        double j11 = v_dot(rp->n1, Su), j12 = v_dot(rp->n1, Sv);
        double j21 = v_dot(rp->n2, Su), j22 = v_dot(rp->n2, Sv);
        /* (J^T J + lambda I) step = -J^T F */
        double a = j11 * j11 + j21 * j21, b = j11 * j12 + j21 * j22, c = j12 * j12 + j22 * j22;
        double lambda = 1e-12 * (a + c) + 1e-300;
        a += lambda, c += lambda;
        double g1 = j11 * f1 + j21 * f2, g2 = j12 * f1 + j22 * f2;
        double det = a * c - b * b;
        if (!(det > 0.0) || !isfinite(det))
            return 0;
        double ds = -(c * g1 - b * g2) / det, dt = -(a * g2 - b * g1) / det;
        /* A step longer than the leaf means the root is not here. */
        double len = fabs(ds) + fabs(dt);
        if (!isfinite(len))
            return 0;
        if (len > 1.0) {
            ds /= len;
            dt /= len;
            len = 1.0;
        }
        ss += ds, tt += dt;
        double out = fmax(fmax(-ss, ss - 1.0), fmax(-tt, tt - 1.0));
        if (out > 0.5 || (out > 1e-3 && out > 2.0 * len))
            return 0;
        /* Converged: near a root Newton's error after a step is about the
         * step squared (quadratic convergence), here about 1e-6 of the
         * leaf, far below a pixel; no evaluation is needed to confirm it.
         * This saves the last of the usual three evaluations. */
        if (len < NEWTON_STEP_DONE) {
            *s = ss, *t = tt;
            return 1;
        }
    }
    return 0;
}

/* Unit normal at (s,t); where the patch is degenerate (a collapsed row
 * makes Su or Sv vanish) the normal is taken a little toward the centre. */
static vec3 leaf_normal(const bezier_leaf *lf, double s, double t)
{
    for (int k = 0; k < 8; k++) {
        vec3 S, Su, Sv;
        bezier_eval(&lf->cp, s, t, &S, &Su, &Sv);
        vec3 n = v_cross(Su, Sv);
        double ln = v_len(n);
        if (ln > 1e-12 * (v_dot(Su, Su) + v_dot(Sv, Sv)) && isfinite(ln))
            return v_mul(n, 1.0 / ln);
        s += (0.5 - s) * 0.05;
        t += (0.5 - t) * 0.05;
    }
    return v3(0, 0, 1);
}

/* The leaf's corners in the ray's frame: their signed distances from
 * the two planes (f1, f2), which are zero on the ray. */
typedef struct {
    double f[4][2]; /* corners (0,0), (1,0), (0,1), (1,1) in (s,t) */
} ray_frame;

/* Whether the ray certainly misses the leaf, from its four corners and
 * its bilinear deviation alone. A bilinear patch lies in the convex hull
 * of its corners, and the leaf lies within `deviation` of its bilinear
 * patch (bilinear_deviation), so the leaf lies within `deviation` of the
 * corners' hull: in the ray's frame the ray is the origin, and it misses
 * if the origin is farther than that from the hull of the four projected
 * corners, or if the hull's span along the ray, widened as much, misses
 * (tnear, tfar). Exact and conservative: no hit is ever rejected. */
static int hull_misses(const bezier_leaf *lf, const ray_planes *rp, vec3 o, vec3 d, double dd,
                       double tnear, double tfar, ray_frame *rf)
{
    const vec3 c[4] = {lf->cp.p[0][0], lf->cp.p[0][3], lf->cp.p[3][0], lf->cp.p[3][3]};
    double tlo = INFINITY, thi = -INFINITY;
    for (int k = 0; k < 4; k++) {
        rf->f[k][0] = v_dot(rp->n1, c[k]) + rp->d1;
        rf->f[k][1] = v_dot(rp->n2, c[k]) + rp->d2;
        double t = v_dot(v_sub(c[k], o), d) / dd;
        tlo = fmin(tlo, t), thi = fmax(thi, t);
    }
    /* a hair more than the bound, for rounding */
    double dev = lf->deviation * (1 + 1e-9) + 1e-12 * lf->size;
    double dt = dev / sqrt(dd);
    if (thi + dt <= tnear || tlo - dt >= tfar)
        return 1;
    /* A line through two corners with the other two on one side is an edge
     * of the hull; the origin beyond it by more than dev is outside. */
    for (int a = 0; a < 4; a++)
        for (int b = a + 1; b < 4; b++) {
            double ex = rf->f[b][0] - rf->f[a][0], ey = rf->f[b][1] - rf->f[a][1];
            double len = sqrt(ex * ex + ey * ey);
            if (!(len > 0))
                continue;
            double side[2];
            int m = 0;
            for (int k = 0; k < 4; k++)
                if (k != a && k != b)
                    side[m++] = -ey * (rf->f[k][0] - rf->f[a][0]) + ex * (rf->f[k][1] - rf->f[a][1]);
            double origin = -ey * (-rf->f[a][0]) + ex * (-rf->f[a][1]);
            if (side[0] >= 0 && side[1] >= 0 && origin < -dev * len)
                return 1;
            if (side[0] <= 0 && side[1] <= 0 && origin > dev * len)
                return 1;
        }
    return 0;
}

/* The ray against the bilinear patch through the leaf's four corners,
 * which lie on the surface: each plane's F_k is then a + b s + c t + e s t,
 * and eliminating s leaves a quadratic in t (Ramsey, Potter and Hansen's
 * ray-bilinear patch intersection, Utah 2004). Writes up to two (s,t)
 * guesses, nearest along the ray first; returns how many. */
static int bilinear_guesses(const bezier_leaf *lf, const ray_frame *rf, vec3 o, vec3 d,
                            double st[2][2])
{
    double a[2], b[2], c[2], e[2];
    for (int k = 0; k < 2; k++) {
        double f00 = rf->f[0][k], f10 = rf->f[1][k], f01 = rf->f[2][k], f11 = rf->f[3][k];
        a[k] = f00, b[k] = f10 - f00, c[k] = f01 - f00, e[k] = f00 - f10 - f01 + f11;
    }
    double A = c[0] * e[1] - c[1] * e[0];
    double B = a[0] * e[1] + c[0] * b[1] - a[1] * e[0] - c[1] * b[0];
    double C = a[0] * b[1] - a[1] * b[0];
    double ts[2];
    int nt = 0;
    double scale = fabs(A) + fabs(B) + fabs(C);
    if (!(scale > 0) || !isfinite(scale))
        return 0;
    if (fabs(A) <= 1e-12 * scale) {
        if (fabs(B) > 1e-12 * scale)
            ts[nt++] = -C / B;
    } else {
        double disc = B * B - 4 * A * C;
        if (disc < 0)
            return 0;
        double q = -0.5 * (B + copysign(sqrt(disc), B));
        ts[nt++] = q / A;
        if (q != 0)
            ts[nt++] = C / q;
    }
    const vec3 q00 = lf->cp.p[0][0], q10 = lf->cp.p[0][3], q01 = lf->cp.p[3][0],
               q11 = lf->cp.p[3][3];
    int ng = 0;
    double along[2];
    for (int i = 0; i < nt; i++) {
        double t = ts[i];
        /* s from the plane whose s coefficient is larger: better conditioned */
        double d0 = b[0] + e[0] * t, d1 = b[1] + e[1] * t;
        double s = fabs(d0) >= fabs(d1) ? -(a[0] + c[0] * t) / d0 : -(a[1] + c[1] * t) / d1;
        if (!isfinite(s) || !isfinite(t))
            continue;
        vec3 p = v_add(v_add(v_mul(q00, (1 - s) * (1 - t)), v_mul(q10, s * (1 - t))),
                       v_add(v_mul(q01, (1 - s) * t), v_mul(q11, s * t)));
        double l = v_dot(v_sub(p, o), d);
        int at = ng;
        if (ng == 1 && l < along[0]) {
            st[1][0] = st[0][0], st[1][1] = st[0][1], along[1] = along[0];
            at = 0;
        }
        st[at][0] = s, st[at][1] = t, along[at] = l;
        ng++;
    }
    return ng;
}

/* Whether the leaf turns its back to the ray somewhere: the sign of
 * (Su x Sv) . d differs between two corners (the corner tangents are the
 * control net's edges there). Such a leaf sits on a silhouette and a ray
 * can cross it twice, in and out; Newton finds one of the two roots. */
static int folds_for(const bezier_patch *bp, vec3 d)
{
    const vec3(*p)[4] = bp->p;
    vec3 su[4] = {v_sub(p[0][1], p[0][0]), v_sub(p[0][3], p[0][2]), v_sub(p[3][1], p[3][0]),
                  v_sub(p[3][3], p[3][2])};
    vec3 sv[4] = {v_sub(p[1][0], p[0][0]), v_sub(p[1][3], p[0][3]), v_sub(p[3][0], p[2][0]),
                  v_sub(p[3][3], p[2][3])};
    int pos = 0, neg = 0;
    for (int k = 0; k < 4; k++) {
        double x = v_dot(v_cross(su[k], sv[k]), d);
        pos |= x > 0, neg |= x < 0;
    }
    return pos && neg;
}

/* A sub-leaf of lf, as a leaf of its own (quadrant q: bit 0 the upper
 * half in s, bit 1 in t). */
static void quarter(const bezier_leaf *lf, int q, bezier_leaf *out)
{
    bezier_patch a, b;
    if (q & 1)
        split_u(&lf->cp, &a, &out->cp);
    else
        split_u(&lf->cp, &out->cp, &b);
    a = out->cp;
    if (q & 2)
        split_v(&a, &b, &out->cp);
    else
        split_v(&a, &out->cp, &b);
    box_of(&out->cp, &out->lo, &out->hi);
    out->size = v_len(v_sub(out->hi, out->lo));
    out->deviation = bilinear_deviation(&out->cp);
    double um = 0.5 * (lf->u0 + lf->u1), vm = 0.5 * (lf->v0 + lf->v1);
    out->u0 = q & 1 ? um : lf->u0, out->u1 = q & 1 ? lf->u1 : um;
    out->v0 = q & 2 ? vm : lf->v0, out->v1 = q & 2 ? lf->v1 : vm;
    out->patch = lf->patch;
    out->depth = lf->depth + 1;
}

/* Splits of a silhouette leaf searched for the nearer of two roots. */
#define FOLD_SPLITS 2

static int leaf_hit(const bezier_leaf *lf, const ray_planes *rp, vec3 o, vec3 d, double dd,
                    double tnear, double tfar, int splits, bezier_hit *hit, int *iterations)
{
    ray_frame rf;
    if (hull_misses(lf, rp, o, d, dd, tnear, tfar, &rf))
        return 0;
    if (splits > 0 && folds_for(&lf->cp, d)) {
        int got = 0;
        for (int q = 0; q < 4; q++) {
            bezier_leaf sub;
            quarter(lf, q, &sub);
            if (leaf_hit(&sub, rp, o, d, dd, tnear, tfar, splits - 1, hit, iterations)) {
                tfar = hit->t; /* only a nearer root counts from here on */
                got = 1;
            }
        }
        return got;
    }
    /* |F| is the distance of S from the ray; 1e-7 of the leaf size is far
     * below a pixel and far above double rounding. */
    double tol = 1e-7 * lf->size + 1e-300;
    double starts[2][2];
    int nstarts = bilinear_guesses(lf, &rf, o, d, starts);
    if (nstarts == 0) /* a ray tangent to the bilinear patch: from the centre */
        starts[0][0] = starts[0][1] = 0.5, nstarts = 1;
    for (int k = 0; k < nstarts; k++) {
        /* A guess outside the leaf starts from the nearest point inside:
         * the root, if the leaf holds one, is close to the border there. */
        double s = fmin(fmax(starts[k][0], 0.0), 1.0), t = fmin(fmax(starts[k][1], 0.0), 1.0);
        if (!newton(lf, rp, &s, &t, tol, iterations))
            continue;
        /* Leaves share their borders exactly, so a root just outside this
         * leaf is found by the neighbour; a sliver of overlap avoids cracks. */
        const double edge = 1e-6;
        if (s < -edge || s > 1 + edge || t < -edge || t > 1 + edge)
            continue;
        s = fmin(fmax(s, 0.0), 1.0);
        t = fmin(fmax(t, 0.0), 1.0);
        vec3 S;
        bezier_eval(&lf->cp, s, t, &S, NULL, NULL);
        double th = v_dot(v_sub(S, o), d) / dd;
        if (!(th > tnear && th < tfar))
            continue;
        hit->t = th;
        hit->u = lf->u0 + s * (lf->u1 - lf->u0);
        hit->v = lf->v0 + t * (lf->v1 - lf->v0);
        hit->n = leaf_normal(lf, s, t);
        return 1;
    }
    return 0;
}

int bezier_leaf_intersect(const bezier_leaf *lf, vec3 o, vec3 d, double tnear, double tfar,
                          bezier_hit *hit, int *iterations)
{
    ray_planes rp = planes_of(o, d);
    double dd = v_dot(d, d);
    if (!(dd > 0.0) || !isfinite(dd))
        return 0;
    return leaf_hit(lf, &rp, o, d, dd, tnear, tfar, FOLD_SPLITS, hit, iterations);
}

void bezier_tessellate(const bezier_patch *patches, int count, int n, float *verts,
                       unsigned *tris)
{
    size_t nv = (size_t)(n + 1) * (size_t)(n + 1);
    for (int k = 0; k < count; k++) {
        float *vp = verts + (size_t)k * nv * 3;
        for (int i = 0; i <= n; i++)
            for (int j = 0; j <= n; j++) {
                vec3 S;
                bezier_eval(&patches[k], (double)j / n, (double)i / n, &S, NULL, NULL);
                float *p = vp + ((size_t)i * (n + 1) + j) * 3;
                p[0] = (float)S.x, p[1] = (float)S.y, p[2] = (float)S.z;
            }
        unsigned *tp = tris + (size_t)k * n * n * 6;
        unsigned base = (unsigned)((size_t)k * nv);
        for (int i = 0; i < n; i++)
            for (int j = 0; j < n; j++) {
                unsigned a = base + (unsigned)(i * (n + 1) + j), b = a + 1;
                unsigned c = a + (unsigned)(n + 1), e = c + 1;
                unsigned *q = tp + ((size_t)i * n + j) * 6;
                q[0] = a, q[1] = b, q[2] = e;
                q[3] = a, q[4] = e, q[5] = c;
            }
    }
}

static double dist_to_segment(vec3 p, vec3 a, vec3 b)
{
    vec3 ab = v_sub(b, a);
    double l2 = v_dot(ab, ab);
    double t = l2 > 0 ? fmin(fmax(v_dot(v_sub(p, a), ab) / l2, 0.0), 1.0) : 0.0;
    return v_len(v_sub(p, v_add(a, v_mul(ab, t))));
}

double bezier_tessellation_error(const bezier_patch *patches, int count, int n)
{
    double worst = 0.0;
    for (int k = 0; k < count; k++)
        for (int i = 0; i < n; i++)
            for (int j = 0; j < n; j++) {
                double u0 = (double)j / n, u1 = (double)(j + 1) / n;
                double v0 = (double)i / n, v1 = (double)(i + 1) / n;
                vec3 a, b, c, e, m, mu, mv;
                bezier_eval(&patches[k], u0, v0, &a, NULL, NULL);
                bezier_eval(&patches[k], u1, v0, &b, NULL, NULL);
                bezier_eval(&patches[k], u0, v1, &c, NULL, NULL);
                bezier_eval(&patches[k], u1, v1, &e, NULL, NULL);
                bezier_eval(&patches[k], 0.5 * (u0 + u1), 0.5 * (v0 + v1), &m, NULL, NULL);
                bezier_eval(&patches[k], 0.5 * (u0 + u1), v0, &mu, NULL, NULL);
                bezier_eval(&patches[k], u0, 0.5 * (v0 + v1), &mv, NULL, NULL);
                /* the diagonal a-e carries the centre; edges carry midpoints */
                worst = fmax(worst, dist_to_segment(m, a, e));
                worst = fmax(worst, dist_to_segment(mu, a, b));
                worst = fmax(worst, dist_to_segment(mv, a, c));
            }
    return worst;
}
