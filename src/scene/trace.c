/* trace.c - Whitted shading over Embree. */
#include "trace.h"

#include <assert.h>
#include <float.h>

#include "bezier_geom.h"

/* Embree's ray distance is a float. */
static float to_tfar(double t) { return t < FLT_MAX ? (float)t : FLT_MAX; }

static void make_ray(struct RTCRay *r, vec3 o, vec3 d, double tnear, double tfar)
{
    r->org_x = (float)o.x, r->org_y = (float)o.y, r->org_z = (float)o.z;
    r->dir_x = (float)d.x, r->dir_y = (float)d.y, r->dir_z = (float)d.z;
    r->tnear = (float)tnear;
    r->tfar = to_tfar(tfar);
    r->time = 0;
    r->mask = 0xFFFFFFFFu;
    r->id = 0;
    r->flags = 0;
}

void trace_counts_add(trace_counts *a, const trace_counts *b)
{
    a->primary += b->primary;
    a->shadow += b->shadow;
    a->reflect += b->reflect;
    a->shaded += b->shaded;
    a->newton += b->newton;
    a->leaf_tests += b->leaf_tests;
    a->primary_hits += b->primary_hits;
    a->patch_hits += b->patch_hits;
    if (b->newton_max > a->newton_max)
        a->newton_max = b->newton_max;
}

/* One ray's Bezier work into the counts. */
static void count_leaves(trace_counts *c, const trace_context *tc, int patch_hit)
{
    c->newton += tc->newton_iterations;
    c->leaf_tests += tc->leaf_tests;
    c->patch_hits += (uint64_t)patch_hit;
    if (tc->newton_iterations > c->newton_max)
        c->newton_max = tc->newton_iterations;
}

/* Lane i of an N-wide ray or hit: rtcore_ray.h's accessors are C++
 * only; these read the same structure-of-arrays words (the ray's id is
 * word 10, the hit's primID 5 and geomID 6). */
static unsigned ray_id(const struct RTCRayN *r, unsigned N, unsigned i)
{
    return ((const unsigned *)r)[10 * N + i];
}
static unsigned hit_word(const struct RTCHitN *h, unsigned N, unsigned i, unsigned word)
{
    return ((const unsigned *)h)[word * N + i];
}

/* Which triangle stopped each lane of a shadow packet, for the scene
 * proxy: Embree calls a context's filter with every hit it would accept,
 * and an occlusion ray stops at its first. (The Bezier callback notes its
 * own leaf: a user geometry's hits do not pass the filter.) */
static void note_blocker(const struct RTCFilterFunctionNArguments *a)
{
    trace_context *tc = (trace_context *)a->context;
    for (unsigned i = 0; i < a->N; i++) {
        unsigned id = ray_id(a->ray, a->N, i);
        if (a->valid[i] == -1 && id < TRACE_PACKET && tc->blocker[id] < 0) {
            tc->blocker[id] = (long)hit_word(a->hit, a->N, i, 5);
            tc->blocker_geom[id] = hit_word(a->hit, a->N, i, 6);
        }
    }
}

static void occlusion_context(trace_context *tc, long from_leaf)
{
    trace_context_init(tc);
    tc->rtc.filter = note_blocker;
    tc->skip_leaf = from_leaf;
}

/* A scene of triangles alone sends its shadow rays as one packet of 8
 * (rtcOccluded8): the room's point lights come 16 to a fixture, so a
 * point's rays to them are nearly parallel, and a packet took about a
 * fifth less host time for a room image than one ray at a time, with the
 * same image and counts. With Bezier patches each ray goes alone: a
 * packet would test leaves in another order, and a ray's Newton
 * iterations and leaf tests (charged as work) would change. */
void trace_occlusion(const scene *s, vec3 o, long from_leaf, int n, const vec3 *dir,
                     const double *tfar, trace_occlusion_result *out, trace_counts *c)
{
    assert(n >= 0 && n <= TRACE_PACKET);
    trace_context tc;
    if (s->bezier.nleaves) {
        for (int k = 0; k < n; k++) {
            occlusion_context(&tc, from_leaf);
            struct RTCRay r;
            make_ray(&r, o, dir[k], 0.0, tfar[k]);
            rtcOccluded1(s->rtc, &tc.rtc, &r);
            c->shadow++;
            count_leaves(c, &tc, tc.leaf_hits > 0);
            out->blocked[k] = r.tfar < 0.0f;
            out->blocker[k] = tc.blocker[0], out->blocker_geom[k] = tc.blocker_geom[0];
        }
        return;
    }
    occlusion_context(&tc, from_leaf);
    struct RTCRay8 r __attribute__((aligned(32)));
    int valid[TRACE_PACKET] __attribute__((aligned(32)));
    for (int k = 0; k < TRACE_PACKET; k++) {
        const int on = k < n;
        const vec3 d = on ? dir[k] : v3(0, 0, 1);
        valid[k] = on ? -1 : 0;
        r.org_x[k] = (float)o.x, r.org_y[k] = (float)o.y, r.org_z[k] = (float)o.z;
        r.dir_x[k] = (float)d.x, r.dir_y[k] = (float)d.y, r.dir_z[k] = (float)d.z;
        r.tnear[k] = 0.0f;
        r.tfar[k] = on ? to_tfar(tfar[k]) : 0.0f;
        r.time[k] = 0;
        r.mask[k] = 0xFFFFFFFFu;
        r.id[k] = (unsigned)k;
        r.flags[k] = 0;
    }
    rtcOccluded8(valid, s->rtc, &tc.rtc, &r);
    for (int k = 0; k < n; k++) {
        out->blocked[k] = r.tfar[k] < 0.0f;
        out->blocker[k] = tc.blocker[k], out->blocker_geom[k] = tc.blocker_geom[k];
    }
    c->shadow += (uint64_t)n;
}

static const material *material_of(const scene *s, const struct RTCHit *h)
{
    if (h->geomID == s->bezier_geom && s->bezier.nleaves)
        return &s->materials[s->bezier_material];
    return &s->materials[s->role_material[s->tris.tri_mat[h->primID]]];
}

/* The Bezier leaf a hit lies on, or -1. */
static long leaf_of(const scene *s, const struct RTCHit *h)
{
    return s->bezier.nleaves && h->geomID == s->bezier_geom ? (long)h->primID : -1;
}

static vec3 trace_from(const scene *s, vec3 o, vec3 d, double tnear, long from_leaf, int depth,
                       trace_counts *c, int *hit, double *t_hit);

/* The shadow rays of one shaded point toward up to SHADOW_BATCH lights. */
enum { SHADOW_BATCH = TRACE_PACKET };
typedef struct {
    int n;
    int light[SHADOW_BATCH];  /* which light */
    vec3 dir[SHADOW_BATCH];   /* unit vector toward it */
    double ndl[SHADOW_BATCH]; /* n . dir, > 0 */
    double tfar[SHADOW_BATCH];
    trace_occlusion_result got;
} shadow_batch;

/* Which of the batch's rays something blocks, and their accesses: a
 * packet's rays traversed together, single rays one by one. */
static void shadow_test(const scene *s, vec3 o, long from_leaf, shadow_batch *b,
                        trace_counts *c)
{
    if (b->n == 0)
        return;
    trace_occlusion(s, o, from_leaf, b->n, b->dir, b->tfar, &b->got, c);
    const int together = s->bezier.nleaves ? 1 : b->n;
    for (int k = 0; k < b->n; k += together)
        scene_proxy_touch_shadows(s, o, &b->dir[k], &b->tfar[k], &b->got.blocker_geom[k],
                                  &b->got.blocker[k], together);
}

static vec3 shade(const scene *s, const material *m, vec3 p, vec3 n, vec3 d, long leaf,
                  int depth, trace_counts *c)
{
    vec3 col = v_mul(m->diffuse, s->ambient);
    vec3 view = v_mul(v_norm(d), -1.0);
    /* Offset along the normal on the side the ray came from, so that shadow
     * and reflection rays do not hit the surface they start on. */
    vec3 start = v_add(p, v_mul(n, s->eps));
    for (int i = 0; i < s->nlights;) {
        shadow_batch b;
        for (b.n = 0; i < s->nlights && b.n < SHADOW_BATCH; i++) {
            vec3 tl = v_sub(s->lights[i].pos, start);
            double dist = v_len(tl);
            vec3 l = v_norm(tl);
            double ndl = v_dot(n, l);
            if (!(ndl > 0) || !(dist > 0))
                continue;
            b.light[b.n] = i, b.dir[b.n] = l, b.ndl[b.n] = ndl;
            b.tfar[b.n++] = dist * (1.0 - 1e-7);
        }
        shadow_test(s, start, leaf, &b, c);
        /* in the lights' order, as one light at a time summed them */
        for (int k = 0; k < b.n; k++) {
            if (b.got.blocked[k])
                continue;
            c->shaded++;
            vec3 r = v_sub(v_mul(n, 2.0 * b.ndl[k]), b.dir[k]);
            /* Facing away, the highlight is 0 (pow(0, s) for s > 0, as
             * before): not worth pow's call, which the room's 80 lights
             * make often. */
            double rv = v_dot(r, view), spec = rv > 0 ? pow(rv, m->shininess) : 0.0;
            vec3 light = s->lights[b.light[k]].color;
            col = v_add(col, v_hadamard(light, v_add(v_mul(m->diffuse, b.ndl[k]),
                                                     v_mul(m->specular, spec))));
        }
    }
    if (m->reflect > 0 && depth + 1 < s->max_depth) {
        vec3 dn = v_norm(d);
        vec3 rd = v_sub(dn, v_mul(n, 2.0 * v_dot(dn, n)));
        int hit;
        double th;
        c->reflect++;
        vec3 rc = trace_from(s, start, rd, 0.0, leaf, depth + 1, c, &hit, &th);
        col = v_add(v_mul(col, 1.0 - m->reflect), v_mul(rc, m->reflect));
    }
    return col;
}

static vec3 trace_from(const scene *s, vec3 o, vec3 d, double tnear, long from_leaf, int depth,
                       trace_counts *c, int *hit, double *t_hit)
{
    trace_context tc;
    trace_context_init(&tc);
    tc.skip_leaf = from_leaf;
    struct RTCRayHit rh;
    make_ray(&rh.ray, o, d, tnear, INFINITY);
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(s->rtc, &tc.rtc, &rh);
    *hit = rh.hit.geomID != RTC_INVALID_GEOMETRY_ID;
    count_leaves(c, &tc, *hit && s->bezier.nleaves && rh.hit.geomID == s->bezier_geom);
    scene_proxy_touch(s, o, d, tnear, *hit ? (double)rh.ray.tfar : INFINITY);
    if (!*hit) {
        *t_hit = INFINITY;
        return s->background;
    }
    *t_hit = rh.ray.tfar;
    vec3 p = v_add(o, v_mul(d, rh.ray.tfar));
    vec3 n = v_norm(v3(rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z));
    if (v_dot(n, d) > 0) /* face forward: patch and mesh orientation vary */
        n = v_mul(n, -1.0);
    vec3 col = shade(s, material_of(s, &rh.hit), p, n, d, leaf_of(s, &rh.hit), depth, c);
    return v_finite(col) ? col : v3(0, 0, 0);
}

vec3 trace_ray(const scene *s, vec3 o, vec3 d, double tnear, int depth, trace_counts *c,
               int *hit, double *t_hit)
{
    return trace_from(s, o, d, tnear, -1, depth, c, hit, t_hit);
}

void trace_pixel(const scene *s, const camera *cam, double px, double py, trace_sample *out,
                 trace_counts *c)
{
    vec3 d = camera_dir(cam, px, py);
    c->primary++;
    double t;
    out->color = trace_ray(s, cam->pos, d, cam->near, 0, c, &out->hit, &t);
    c->primary_hits += (uint64_t)out->hit;
    out->t = out->hit ? t : INFINITY;
    out->pos = out->hit ? v_add(cam->pos, v_mul(d, t)) : cam->pos;
}
