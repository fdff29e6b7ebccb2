/* rc_project.c - project_points: every point of a tile's cloud to the
 * current camera, in a vector pass bit for bit the scalar rule's, then
 * the tile's z-buffer; points that leave the tile are sent to theirs. */
#include "rc_internal.h"

#include <assert.h>
#include <string.h>

#include "grow.h"

static out_buffer *out_for(rc_tile *t, int dest)
{
    /* Points leaving together mostly go the same way: try the last first. */
    if (t->last_out < t->nout && t->out[t->last_out].dest == dest)
        return &t->out[t->last_out];
    for (int i = 0; i < t->nout; i++)
        if (t->out[i].dest == dest) {
            t->last_out = i;
            return &t->out[i];
        }
    t->last_out = t->nout;
    RC_GROW_OR_ABORT(t->out, t->nout, t->capout, 8);
    out_buffer *o = &t->out[t->nout++];
    o->dest = dest;
    o->count = 0;
    o->cap = 0;
    o->points = NULL;
    return o;
}

static void out_push(out_buffer *o, const rc_point *pt)
{
    RC_GROW_OR_ABORT(o->points, o->count, o->cap, 64);
    rc_point *q = &o->points[o->count++];
    *q = *pt;
    q->hidden = 0; /* its new tile has not z-tested it yet */
    q->fresh = 0;  /* and was not traced there */
}

/* Sends every non-empty outgoing buffer as one message. */
static void flush_out(rc_shared *sh, rc_tile *t)
{
    for (int i = 0; i < t->nout; i++) {
        out_buffer *o = &t->out[i];
        if (o->count == 0)
            continue;
        sim_post(sh->tiles[o->dest].inbox, o->points, (size_t)o->count * sizeof(rc_point));
        t->sent += (uint64_t)o->count;
        o->count = 0;
    }
}

/* What projection makes of a point that does not land in its own tile
 * (project_outcomes' codes; a point that lands has its pixel, >= 0). */
enum { PJ_LEAVES = -1, PJ_AGED = -2, PJ_BEHIND = -3, PJ_OFFSCREEN = -4 };

/* How a projection ages its points: the step of a visible and of a
 * hidden point, and whether a point stays fresh (rc_project_points). */
typedef struct {
    unsigned step, hidden_step;
    int same_camera;
} rc_ageing;

/* The state bytes of a point (age, dead, hidden, fresh) as one word, as
 * projection reads and writes them. */
_Static_assert(offsetof(rc_point, age) == 12 && offsetof(rc_point, dead) == 13 &&
                   offsetof(rc_point, hidden) == 14 && offsetof(rc_point, fresh) == 15,
               "projection loads a point's position and state as 16 bytes");
_Static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__, "state word: age in its low byte");
#define STATE_AGE 0x000000ffu
#define STATE_HIDDEN 0x00ff0000u
#define STATE_FRESH 0xff000000u

/* What project_block needs, each value in every lane. */
typedef struct {
    v4d f0, f1, f2, fc, a0, a1, a2, ac, b0, b1, b2, bc, cx, cy, near, wmax, hmax;
    v4i x0, y0;
    v4u w, h, step, hidden_step, keep;
} pj_lanes;

/* The outcome of four points: code, depth and image pixel as the
 * scratch arrays hold them, and each point's state after ageing. */
typedef struct {
    v4i code, x, y;
    v4f depth;
    v4u state;
} pj_block;

typedef int32_t v8i __attribute__((vector_size(32)));

/* A lane mask of doubles (all ones or zero in 64 bits) as 32-bit lanes. */
static inline __attribute__((always_inline)) v4i narrow_mask(const v4q *m)
{
    v8i wide = __builtin_shuffle((v8i)*m, (v8i){0, 2, 4, 6, 0, 2, 4, 6});
    v4i low;
    memcpy(&low, &wide, sizeof low);
    return low;
}

/* Floats to doubles, exactly. Written lane by lane: GCC 12 turns this
 * into one AVX conversion, but __builtin_convertvector into three. */
static inline __attribute__((always_inline)) void widen(v4u bits, v4d *out)
{
    v4f f = (v4f)bits;
    *out = (v4d){f[0], f[1], f[2], f[3]};
}

/* Ages points p[0..3] and works out where each projects. */
static inline __attribute__((always_inline)) pj_block project_block(const pj_lanes *k,
                                                                   const rc_point *p)
{
    /* four rows (x, y, z, state), one a point, turned into columns;
     * as integers: a move of bits, never a float operation on them */
    v4u r0, r1, r2, r3;
    memcpy(&r0, &p[0], sizeof r0), memcpy(&r1, &p[1], sizeof r1);
    memcpy(&r2, &p[2], sizeof r2), memcpy(&r3, &p[3], sizeof r3);
    v4u t0 = __builtin_shuffle(r0, r1, (v4u){0, 4, 1, 5}); /* x0 x1 y0 y1 */
    v4u t1 = __builtin_shuffle(r2, r3, (v4u){0, 4, 1, 5}); /* x2 x3 y2 y3 */
    v4u t2 = __builtin_shuffle(r0, r1, (v4u){2, 6, 3, 7}); /* z0 z1 s0 s1 */
    v4u t3 = __builtin_shuffle(r2, r3, (v4u){2, 6, 3, 7}); /* z2 z3 s2 s3 */
    v4d x, y, z;
    widen(__builtin_shuffle(t0, t1, (v4u){0, 1, 4, 5}), &x);
    widen(__builtin_shuffle(t0, t1, (v4u){2, 3, 6, 7}), &y);
    widen(__builtin_shuffle(t2, t3, (v4u){0, 1, 4, 5}), &z);
    v4u state = __builtin_shuffle(t2, t3, (v4u){2, 3, 6, 7});
    pj_block out;
    /* ageing: no sum wraps (ages and steps are at most 255 and 510) */
    v4u hidden = (v4u)((state & STATE_HIDDEN) != 0);
    v4u age = (state & STATE_AGE) + ((k->hidden_step & hidden) | (k->step & ~hidden));
    v4i aged = (v4i)(age >= POINT_MAX_AGE);
    age = (age & ~(v4u)aged) | ((v4u)aged & POINT_MAX_AGE);
    out.state = (state & k->keep) | age;
    /* the same IEEE operations in the same order as rc_project_with */
    v4d wz = k->f0 * x + k->f1 * y + k->f2 * z + k->fc;
    v4q front = wz > k->near; /* NaN fails, as in rc_project_with */
    v4d inv = 1.0 / wz;
    v4d fx = (k->a0 * x + k->a1 * y + k->a2 * z + k->ac) * inv + k->cx;
    v4d fy = (k->b0 * x + k->b1 * y + k->b2 * z + k->bc) * inv + k->cy;
    v4q on = front & (fx >= 0.0) & (fx < k->wmax) & (fy >= 0.0) & (fy < k->hmax);
    /* only lanes on screen are converted: no lane converts a NaN */
    out.x = __builtin_convertvector((v4d)((v4q)fx & on), v4i);
    out.y = __builtin_convertvector((v4d)((v4q)fy & on), v4i);
    v4i lx = out.x - k->x0, ly = out.y - k->y0;
    v4i inside = (v4i)(((v4u)lx < k->w) & ((v4u)ly < k->h));
    v4i pix = (v4i)((v4u)ly * k->w + (v4u)lx);
    v4i on4 = narrow_mask(&on), front4 = narrow_mask(&front);
    v4i code = (pix & inside) | (PJ_LEAVES & ~inside);
    code = (code & on4) | (PJ_OFFSCREEN & front4 & ~on4) | (PJ_BEHIND & ~front4);
    out.code = (code & ~aged) | (PJ_AGED & aged);
    out.depth = __builtin_convertvector(wz, v4f);
    return out;
}

/* Ages points 0..n-1 and works out where each projects, before any
 * z-test: a point's age and outcome depend on the point alone. Ageing
 * first, as Walter et al. age a cache before its frame: a point too old
 * is evicted (PJ_AGED) wherever it projects. Writes the points' state
 * and out's arrays. Inlined into a plain and an AVX2 copy
 * (project_outcomes chooses). */
static inline __attribute__((always_inline)) void
project_outcomes_body(rc_tile *t, const rc_projector *pj, const rc_ageing *ag, int n,
                      rc_scratch *out)
{
    /* Everything in locals: a store through one of the tile's pointers
     * may alias the tile, and would make the compiler reload its fields. */
    rc_point *restrict pts = t->points;
    int32_t *restrict code_out = out->code, *restrict x_out = out->x, *restrict y_out = out->y;
    float *restrict depth_out = out->depth;
    const v4d zero = {0};
    const v4i izero = {0};
    const v4u uzero = {0};
    const pj_lanes k = {
        zero + pj->f[0], zero + pj->f[1], zero + pj->f[2], zero + pj->f0,
        zero + pj->a[0], zero + pj->a[1], zero + pj->a[2], zero + pj->a0,
        zero + pj->b[0], zero + pj->b[1], zero + pj->b[2], zero + pj->b0,
        zero + pj->cx,   zero + pj->cy,   zero + pj->near, zero + pj->wmax,
        zero + pj->hmax, izero + t->x0,   izero + t->y0,   uzero + (unsigned)t->w,
        uzero + (unsigned)t->h, uzero + ag->step, uzero + ag->hidden_step,
        /* the bits a projection keeps: not the age, and fresh only if same */
        uzero + (~STATE_AGE & (ag->same_camera ? ~0u : ~STATE_FRESH))};
    int i = 0;
    for (; i + 4 <= n; i += 4) {
        pj_block b = project_block(&k, &pts[i]);
        memcpy(&pts[i].age, &b.state[0], sizeof b.state[0]);
        memcpy(&pts[i + 1].age, &b.state[1], sizeof b.state[1]);
        memcpy(&pts[i + 2].age, &b.state[2], sizeof b.state[2]);
        memcpy(&pts[i + 3].age, &b.state[3], sizeof b.state[3]);
        memcpy(&code_out[i], &b.code, sizeof b.code);
        memcpy(&depth_out[i], &b.depth, sizeof b.depth);
        memcpy(&x_out[i], &b.x, sizeof b.x);
        memcpy(&y_out[i], &b.y, sizeof b.y);
    }
    if (i < n) { /* the last 1 to 3 points, padded with copies of the last */
        rc_point last[4];
        for (int j = 0; j < 4; j++)
            last[j] = pts[i + j < n ? i + j : n - 1];
        pj_block b = project_block(&k, last);
        for (int j = 0; i + j < n; j++) {
            memcpy(&pts[i + j].age, &b.state[j], sizeof b.state[j]);
            code_out[i + j] = b.code[j];
            depth_out[i + j] = b.depth[j];
            x_out[i + j] = b.x[j];
            y_out[i + j] = b.y[j];
        }
    }
}

/* Not inlined into rc_project_points: its vectors would take the
 * registers the z-buffer loop there needs. */
__attribute__((noinline)) static void project_outcomes_plain(rc_tile *t, const rc_projector *pj,
                                                             const rc_ageing *ag, int n,
                                                             rc_scratch *out)
{
    project_outcomes_body(t, pj, ag, n, out);
}

__attribute__((AVX2_TARGET, noinline)) static void
project_outcomes_avx2(rc_tile *t, const rc_projector *pj, const rc_ageing *ag, int n,
                      rc_scratch *out)
{
    project_outcomes_body(t, pj, ag, n, out);
}

static void project_outcomes(rc_tile *t, const rc_projector *pj, const rc_ageing *ag, int n,
                             rc_scratch *out)
{
    if (use_avx2())
        project_outcomes_avx2(t, pj, ag, n, out);
    else
        project_outcomes_plain(t, pj, ag, n, out);
}

/* Moves point src, with its outcome, to dst. */
static void move_point(rc_tile *t, rc_scratch *s, int dst, int src)
{
    t->points[dst] = t->points[src];
    s->code[dst] = s->code[src];
    s->depth[dst] = s->depth[src];
    s->x[dst] = s->x[src];
    s->y[dst] = s->y[src];
}

/* The tile of image pixel (x, y), for a point leaving tile t (column tx,
 * row ty): nearly all go to a neighbour, found without a division. */
static int tile_leaving_to(const rc_shared *sh, const rc_tile *t, int tx, int ty, int x, int y)
{
    int ts = sh->tile_size, lx = x - t->x0, ly = y - t->y0;
    if (lx < -ts || lx >= 2 * ts || ly < -ts || ly >= 2 * ts)
        return rc_tile_of(sh, x, y);
    int dx = (lx >= ts) - (lx < 0), dy = (ly >= ts) - (ly < 0);
    assert((ty + dy) * sh->ntx + tx + dx == rc_tile_of(sh, x, y));
    return (ty + dy) * sh->ntx + tx + dx;
}

/* Z-tests points i, i+1, ... while they land in the tile (code >= 0),
 * and returns the first that does not, or n. Apart from the rest of
 * rc_project_points, so that its few pointers stay in registers. */
static int zbuffer_run(const int32_t *restrict code, const float *restrict pj_depth,
                       float *restrict depth, int32_t *restrict pix, int i, int n)
{
    for (; i < n; i++) {
        int32_t p = code[i];
        if (p < 0)
            break;
        /* Branch-free z-buffer: which point wins is unpredictable while
         * the camera moves. Depths are positive (w > near > 0, cleared to
         * +inf), so they order as their bit patterns do, and the test is
         * integer work gcc cannot turn into a jump. */
        int32_t zf, old, cur = pix[p];
        memcpy(&zf, &pj_depth[i], sizeof zf);
        memcpy(&old, &depth[p], sizeof old);
        int32_t nearer = -(int32_t)(zf < old);
        old ^= (old ^ zf) & nearer;
        memcpy(&depth[p], &old, sizeof old);
        pix[p] = cur ^ ((cur ^ i) & nearer);
        /* the tile was cleared first: a pixel holds a point kept this pass */
        assert(cur < i);
    }
    return i;
}

void rc_project_points(rc_shared *sh, rc_tile *t, const camera *c)
{
    rc_region_begin(C_PROJECT_POINTS);
    int n = t->npoints, processed = n;
    uint64_t evicted[EV_COUNT] = {0};
    const rc_projector pj = rc_projector_of(c);
    const unsigned step = rc_age_step(t);
    /* A point stays fresh while the camera it was traced with is the one
     * projecting it: then its ray went through this very pixel. */
    assert(sh->p.age_hidden_factor >= 1);
    const rc_ageing ag = {step, (unsigned)sh->p.age_hidden_factor * step,
                          t->projected && camera_equal(c, &t->proj_cam)};
    const int tx = t->x0 / sh->tile_size, ty = t->y0 / sh->tile_size;
    t->proj_cam = *c;
    t->projected = 1;
    rc_scratch *sc = rc_scratch_for(sh, n);
    project_outcomes(t, &pj, &ag, n, sc);
    /* Locals, not t->...: the byte stores below may alias anything. */
    rc_point *pts = t->points;
    float *depth = t->depth;
    int32_t *pix = t->pix_point;
    const int32_t *code = sc->code;
    const float *pj_depth = sc->depth;
    int i = 0;
    while ((i = zbuffer_run(code, pj_depth, depth, pix, i, n)) < n) {
        rc_point *pt = &pts[i];
        int32_t p = code[i];
        if (p == PJ_LEAVES)
            out_push(out_for(t, tile_leaving_to(sh, t, tx, ty, sc->x[i], sc->y[i])), pt);
        else
            evicted[p == PJ_AGED ? EV_AGE : p == PJ_BEHIND ? EV_BEHIND : EV_OFFSCREEN]++;
        /* Remove by moving the last, not yet processed, point here. */
        move_point(t, sc, i, --n);
    }
    /* The losers of the z-test are hidden: they age faster. A kept point
     * lost if its pixel ended with another point (kept points never move
     * in the loop above; a loser never wins later), so one pass after it
     * sets every flag, where the loop would store to a second point. */
    for (int k = 0; k < n; k++)
        pts[k].hidden = (uint8_t)(pix[code[k]] != k);
    t->npoints = n;
    for (int e = 0; e < EV_COUNT; e++)
        t->evicted[e] += evicted[e];
    flush_out(sh, t);
    sim_compute(OP_POINT_TRANSFORM, (uint64_t)processed);
    sim_compute(OP_ZTEST, (uint64_t)n); /* every point kept was z-tested, and only those */
    sim_access(t->points, (size_t)processed * sizeof(rc_point), 1);
    /* each point's outcome, depth and image pixel, written, then read */
    rc_scratch_access(sc, sc->code, (size_t)processed * sizeof *sc->code, 1);
    rc_scratch_access(sc, sc->depth, (size_t)processed * sizeof *sc->depth, 1);
    rc_scratch_access(sc, sc->x, (size_t)processed * sizeof *sc->x, 1);
    rc_scratch_access(sc, sc->y, (size_t)processed * sizeof *sc->y, 1);
    sim_access(t->depth, (size_t)t->w * t->h * sizeof(float), 1);
    sim_access(t->pix_point, (size_t)t->w * t->h * sizeof *t->pix_point, 1);
    sim_region_end(C_PROJECT_POINTS, (uint64_t)processed);
}
