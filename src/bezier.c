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

static void add_leaves(bezier_set *set, const bezier_patch *bp, int patch, int depth, double u0,
                       double u1, double v0, double v1)
{
    if (depth == 0) {
        bezier_leaf *lf = &set->leaves[set->nleaves++];
        lf->cp = *bp;
        lf->lo = lf->hi = bp->p[0][0];
        for (int i = 0; i < 4; i++)
            for (int j = 0; j < 4; j++) {
                lf->lo = v_min(lf->lo, bp->p[i][j]);
                lf->hi = v_max(lf->hi, bp->p[i][j]);
            }
        lf->size = v_len(v_sub(lf->hi, lf->lo));
        lf->u0 = u0, lf->u1 = u1, lf->v0 = v0, lf->v1 = v1;
        lf->patch = patch;
        return;
    }
    bezier_patch a, b, aa, ab, ba, bb;
    double um = 0.5 * (u0 + u1), vm = 0.5 * (v0 + v1);
    split_u(bp, &a, &b);
    split_v(&a, &aa, &ab);
    split_v(&b, &ba, &bb);
    add_leaves(set, &aa, patch, depth - 1, u0, um, v0, vm);
    add_leaves(set, &ab, patch, depth - 1, u0, um, vm, v1);
    add_leaves(set, &ba, patch, depth - 1, um, u1, v0, vm);
    add_leaves(set, &bb, patch, depth - 1, um, u1, vm, v1);
}

int bezier_build(const bezier_patch *patches, int count, int depth, bezier_set *set,
                 rc_err *err)
{
    memset(set, 0, sizeof *set);
    if (depth < 0 || depth > 8)
        return rc_fail(err, "bezier subdivision depth %d outside 0..8", depth);
    long per = 1L << (2 * depth);
    set->leaves = malloc((size_t)count * (size_t)per * sizeof *set->leaves);
    if (!set->leaves)
        return rc_fail(err, "out of memory for %ld Bezier leaves", count * per);
    for (int k = 0; k < count; k++)
        add_leaves(set, &patches[k], k, depth, 0.0, 1.0, 0.0, 1.0);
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

/* Newton from (s,t). Returns 1 when |F| fell below tol inside the widened
 * domain; *s,*t hold the root. */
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
        }
        ss += ds, tt += dt;
        if (ss < -0.5 || ss > 1.5 || tt < -0.5 || tt > 1.5)
            return 0;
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

int bezier_leaf_intersect(const bezier_leaf *lf, vec3 o, vec3 d, double tnear, double tfar,
                          bezier_hit *hit, int *iterations)
{
    ray_planes rp = planes_of(o, d);
    double dd = v_dot(d, d);
    if (!(dd > 0.0) || !isfinite(dd))
        return 0;
    /* |F| is the distance of S from the ray; 1e-7 of the leaf size is far
     * below a pixel and far above double rounding. */
    double tol = 1e-7 * lf->size + 1e-300;
    static const double starts[5][2] = {
        {0.5, 0.5}, {0.25, 0.25}, {0.75, 0.25}, {0.25, 0.75}, {0.75, 0.75}};
    for (int k = 0; k < 5; k++) {
        double s = starts[k][0], t = starts[k][1];
        if (!newton(lf, &rp, &s, &t, tol, iterations))
            continue;
        /* Leaves share their borders exactly, so a root just outside this
         * leaf is found by the neighbour; a sliver of overlap avoids cracks. */
        const double edge = 1e-6;
        if (s < -edge || s > 1 + edge || t < -edge || t > 1 + edge)
            return 0;
        s = fmin(fmax(s, 0.0), 1.0);
        t = fmin(fmax(t, 0.0), 1.0);
        vec3 S;
        bezier_eval(&lf->cp, s, t, &S, NULL, NULL);
        double th = v_dot(v_sub(S, o), d) / dd;
        if (!(th > tnear && th < tfar))
            return 0;
        hit->t = th;
        hit->u = lf->u0 + s * (lf->u1 - lf->u0);
        hit->v = lf->v0 + t * (lf->v1 - lf->v0);
        hit->n = leaf_normal(lf, s, t);
        return 1;
    }
    return 0;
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
