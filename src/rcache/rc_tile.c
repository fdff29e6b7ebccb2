/* rc_tile.c - the six render cache components on one tile (the seed,
 * section 3; Walter et al. 1999 and 2002 for the cache itself).
 *
 * A tile's data is touched only by the renderer working on it; everything
 * that crosses to another tile or to the display is a mailbox post. */
#include "rcache.h"

#include <assert.h>
#include <stddef.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>

#include "rng.h"
#include "grow.h"

void rc_region_begin(int c)
{
    assert(c >= 0 && c < C_COUNT);
    sim_region_begin(c);
    sim_compute(OP_CALL + c, 1);
}


rc_projector rc_projector_of(const camera *c)
{
    rc_projector pj;
    double aspect = (double)c->width / (double)c->height;
    double sa = 0.5 * c->width / (c->tan_half * aspect), sb = -0.5 * c->height / c->tan_half;
    vec3 a = v_mul(c->right, sa), b = v_mul(c->up, sb);
    pj.f[0] = c->fwd.x, pj.f[1] = c->fwd.y, pj.f[2] = c->fwd.z;
    pj.a[0] = a.x, pj.a[1] = a.y, pj.a[2] = a.z;
    pj.b[0] = b.x, pj.b[1] = b.y, pj.b[2] = b.z;
    pj.f0 = -v_dot(c->fwd, c->pos);
    pj.a0 = -v_dot(a, c->pos);
    pj.b0 = -v_dot(b, c->pos);
    pj.cx = 0.5 * c->width;
    pj.cy = 0.5 * c->height;
    pj.near = c->near;
    pj.wmax = c->width;
    pj.hmax = c->height;
    return pj;
}

int rc_project(const camera *c, const float pos[3], double *px, double *py, double *z, int *why)
{
    rc_projector pj = rc_projector_of(c);
    return rc_project_with(&pj, pos, px, py, z, why);
}

void rc_charge_trace(const trace_counts *tc)
{
    sim_compute(OP_PRIMARY_RAY, tc->primary);
    sim_compute(OP_SHADOW_RAY, tc->shadow);
    sim_compute(OP_REFLECT_RAY, tc->reflect);
    sim_compute(OP_NEWTON_ITER, tc->newton);
    sim_compute(OP_LEAF_TEST, tc->leaf_tests);
    sim_compute(OP_SHADE_LIGHT, tc->shaded);
}

int rc_current_camera(rc_shared *sh, camera *c)
{
    camera_state st;
    sim_board_read(sh->camera_board, &st);
    *c = st.cam;
    return st.moving;
}

/* ---- a host thread's work space ---- */

/* One entry a point of the cloud being worked on: what a loop over the
 * cloud keeps beside it. One a vCPU, not one a tile, so that it stays in
 * the vCPU's cache: reserved for it in set-up through sim_alloc (the
 * model charges its lines as the vCPU's own memory), or else, for calls
 * outside a run and for vCPUs without one, one a host thread in host
 * memory that grows to the largest cloud met and is never charged. */
struct rc_scratch {
    int cap;
    int charged;       /* 1: sim_alloc'd, the model sees its accesses */
    int32_t *code;     /* projection: pixel in the tile, or a PJ_ outcome;
                        * compaction: a point's new index; display: the
                        * whole block, as rc_padded's cells and counts
                        * (no two of these nest) */
    float *depth;      /* projection: the depth the z-buffer would store */
    int32_t *x, *y;    /* projection: the image pixel of a leaving point */
};

/* one block: code, depth, x, y, each cap entries of 4 bytes */
static void scratch_lay_out(rc_scratch *s, int32_t *block, int cap)
{
    s->cap = cap;
    s->code = block;
    s->depth = (float *)(block + cap);
    s->x = block + 2 * (size_t)cap;
    s->y = block + 3 * (size_t)cap;
}

static pthread_key_t scratch_key;
static pthread_once_t scratch_once = PTHREAD_ONCE_INIT;

static void scratch_free(void *p)
{
    rc_scratch *s = p;
    free(s->code);
    free(s);
}

static void scratch_key_make(void)
{
    if (pthread_key_create(&scratch_key, scratch_free))
        abort();
}

/* This host thread's uncharged work space, with room for n points. */
static rc_scratch *thread_scratch(int n)
{
    pthread_once(&scratch_once, scratch_key_make);
    rc_scratch *s = pthread_getspecific(scratch_key);
    if (!s) {
        s = calloc(1, sizeof *s);
        if (!s || pthread_setspecific(scratch_key, s))
            abort();
    }
    if (n > s->cap) {
        int cap = n > 2 * s->cap ? n : 2 * s->cap;
        int32_t *block = realloc(s->code, (size_t)cap * 16);
        if (!block)
            abort();
        scratch_lay_out(s, block, cap);
    }
    return s;
}

/* The calling vCPU's work space, with room for n points. */
static rc_scratch *scratch_for(const rc_shared *sh, int n)
{
    int v = sim_vcpu_id();
    if (v >= 0 && v < sh->nscratch && sh->scratch[v].cap >= n)
        return &sh->scratch[v];
    return thread_scratch(n);
}

/* An access to the work space, charged when the model sees it. */
static void scratch_access(const rc_scratch *s, const void *p, size_t bytes, int write)
{
    assert(!s->charged || ((const char *)p >= (const char *)s->code &&
                           (const char *)p + bytes <= (const char *)s->code + (size_t)s->cap * 16));
    if (s->charged)
        sim_access(p, bytes, write);
}

/* The entries of 16 bytes pad_tile lays out for a w x h tile: a cell a
 * padded pixel, four counts or holes, half a hole's colour. */
static double pad_entries(double w, double h)
{
    const double W = w + 2, ncell = W * (h + 2);
    const double ncount = (W + 1) * (h + 2), nmixed = w * h + 4;
    return ncell + ceil(ncount / 4) + ceil(nmixed / 4) + 2 * nmixed;
}

/* in double: the host-memory check asks before any size is known to fit */
static double scratch_entries(double w, double h, double cap) { return fmax(cap, pad_entries(w, h)); }

double rc_scratch_bytes(double w, double h, double cap) { return 16 * scratch_entries(w, h, cap); }

int rc_scratch_reserve(rc_shared *sh, int vcpus, int v, const rc_tile *t)
{
    assert(v >= 0 && v < vcpus && (!sh->scratch || sh->nscratch == vcpus));
    if (!sh->scratch) {
        sh->scratch = calloc((size_t)vcpus, sizeof *sh->scratch);
        if (!sh->scratch)
            return -1;
        sh->nscratch = vcpus;
    }
    int cap = (int)scratch_entries(t->w, t->h, t->cap); /* the run's check kept it small */
    int32_t *block = sim_alloc((size_t)cap * 16, v);
    if (!block)
        return -1;
    assert(!sh->scratch[v].code);
    scratch_lay_out(&sh->scratch[v], block, cap);
    sh->scratch[v].charged = 1;
    return 0;
}

/* ---- cloud maintenance ---- */

/* Drops dead points and keeps the pixel -> point map pointing right. */
static void compact(const rc_shared *sh, rc_tile *t)
{
    /* Locals: a store of a point (it has byte fields) may alias the tile
     * itself, and would make the compiler reload t's fields. */
    rc_point *restrict pts = t->points;
    int32_t *restrict pix = t->pix_point;
    const int npoints = t->npoints, npix = t->w * t->h;
    int first = 0; /* points before the first dead one keep their index */
    while (first < npoints && !pts[first].dead)
        first++;
    if (first < npoints) {
        rc_scratch *sc = scratch_for(sh, npoints);
        int32_t *restrict map = sc->code; /* a point's index after, or -1 */
        for (int i = 0; i < first; i++)
            map[i] = i;
        int n = first;
        for (int i = first; i < npoints; i++) {
            if (pts[i].dead) {
                map[i] = -1;
                continue;
            }
            map[i] = n;
            pts[n++] = pts[i];
        }
        for (int p = 0; p < npix; p++)
            if (pix[p] >= 0) {
                /* a pixel whose point died has none now (map gives -1) */
                assert(pix[p] < npoints);
                pix[p] = map[pix[p]];
            }
        t->npoints = n;
        scratch_access(sc, map, (size_t)npoints * sizeof *map, 1);
        sim_access(pix, (size_t)npix * sizeof *pix, 1);
    }
    sim_access(pts, (size_t)npoints * sizeof *pts, 1);
}

static void evict(rc_tile *t, int i, int why)
{
    if (!t->points[i].dead) {
        t->points[i].dead = 1;
        t->evicted[why]++;
    }
}

/* Makes room for n more points by evicting the oldest live ones. */
static void make_room(const rc_shared *sh, rc_tile *t, int n)
{
    int need = t->npoints + n - t->cap;
    if (need <= 0)
        return;
    int hist[256] = {0};
    for (int i = 0; i < t->npoints; i++)
        if (!t->points[i].dead)
            hist[t->points[i].age]++;
    int above = 0, a = 255;
    while (a > 0 && above + hist[a] < need)
        above += hist[a--];
    int at_a = need - above; /* how many of age a go */
    for (int i = 0; i < t->npoints; i++) {
        rc_point *pt = &t->points[i];
        if (pt->dead)
            continue;
        if (pt->age > a || (pt->age == a && at_a-- > 0))
            evict(t, i, EV_CAPACITY);
    }
    compact(sh, t);
}

/* ---- the components ---- */

void rc_clear_tile(rc_tile *t)
{
    int n = t->w * t->h;
    rc_region_begin(C_CLEAR_TILE);
    /* through a local: a store through t->priority (bytes) may alias the
     * tile itself, and would make the compiler reload t's pointers */
    float *restrict depth = t->depth;
    for (int p = 0; p < n; p++)
        depth[p] = INFINITY;
    memset(t->pix_point, 0xff, (size_t)n * sizeof *t->pix_point); /* -1 */
    memset(t->priority, 0, (size_t)n);
    sim_compute(OP_PIXEL_CLEAR, (uint64_t)n);
    sim_access(t->depth, (size_t)n * sizeof *t->depth, 1);
    sim_access(t->pix_point, (size_t)n * sizeof *t->pix_point, 1);
    sim_access(t->priority, (size_t)n, 1);
    sim_region_end(C_CLEAR_TILE, (uint64_t)n);
}

void rc_add_points(rc_shared *sh, rc_tile *t)
{
    rc_region_begin(C_ADD_POINTS);
    uint64_t added = 0, messages = 0;
    sim_msg *m = sim_take_all(t->inbox);
    for (; m; messages++) {
        sim_msg *next = m->next;
        int n = (int)(m->bytes / sizeof(rc_point));
        make_room(sh, t, n);
        int fit = n <= t->cap - t->npoints ? n : t->cap - t->npoints;
        memcpy(&t->points[t->npoints], m->data, (size_t)fit * sizeof(rc_point));
        /* A message bigger than the whole cloud: the surplus is the
         * oldest-first overflow of a full cloud. */
        t->evicted[EV_CAPACITY] += (uint64_t)(n - fit);
        sim_access_msg(m);
        sim_access(&t->points[t->npoints], (size_t)fit * sizeof(rc_point), 1);
        t->npoints += fit;
        added += (uint64_t)n;
        sim_msg_free(m);
        m = next;
    }
    /* each message is a list step, a copy's set-up and a free(); points
     * mostly arrive one or two to a message, so this is most of the cost */
    sim_compute(OP_ADD_MESSAGE, messages);
    sim_compute(OP_POINT_COPY, added);
    t->added += added;
    sim_region_end(C_ADD_POINTS, added);
}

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

/* Four lanes of doubles, as GCC's vector extension: the same IEEE
 * operations in the same order as rc_project_with, so the outcome of
 * every point is bit for bit the scalar one on any x86-64 (-ffp-contract
 * = off keeps out fused multiply-adds); two SSE2 registers a vector, or
 * one AVX2 register. */
typedef double v4d __attribute__((vector_size(32)));
typedef int64_t v4q __attribute__((vector_size(32)));
typedef int32_t v4i __attribute__((vector_size(16)));
typedef uint32_t v4u __attribute__((vector_size(16)));
typedef float v4f __attribute__((vector_size(16)));

/* A loop with vectors has two copies, one compiled for AVX2, the other
 * for the baseline; both do the same IEEE operations in the same order
 * (no fused multiply-adds either way), so the same results. The AVX2 one
 * runs where the CPU has it: a test of the CPU, not an ifunc, which
 * sanitizers' runtimes refuse. Elsewhere the "AVX2" copy is a second
 * plain one, never called. */
#if defined(__x86_64__) && defined(__GNUC__)
#define AVX2_TARGET target("avx2")
static int use_avx2(void) { return __builtin_cpu_supports("avx2"); }
#else
#define AVX2_TARGET used
static int use_avx2(void) { return 0; }
#endif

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
    rc_scratch *sc = scratch_for(sh, n);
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
    scratch_access(sc, sc->code, (size_t)processed * sizeof *sc->code, 1);
    scratch_access(sc, sc->depth, (size_t)processed * sizeof *sc->depth, 1);
    scratch_access(sc, sc->x, (size_t)processed * sizeof *sc->x, 1);
    scratch_access(sc, sc->y, (size_t)processed * sizeof *sc->y, 1);
    sim_access(t->depth, (size_t)t->w * t->h * sizeof(float), 1);
    sim_access(t->pix_point, (size_t)t->w * t->h * sizeof *t->pix_point, 1);
    sim_region_end(C_PROJECT_POINTS, (uint64_t)processed);
}

/* The nearest depth in each pixel's 3x3 window inside the tile, as a
 * minimum of the rows' minima of three (a minimum of depths, which are
 * never NaN, does not depend on its order). Writes near[0..w*h-1]; row is
 * w floats of work space. */
static void nearest_depths(const rc_tile *t, float *restrict row, float *restrict near)
{
    const int w = t->w, h = t->h;
    const float *restrict depth = t->depth;
    for (int y = 0; y < h; y++) {
        float *out = &near[y * w];
        const float *d = &depth[y * w];
        for (int x = 0; x < w; x++) {
            float m = d[x];
            if (x > 0)
                m = d[x - 1] < m ? d[x - 1] : m; /* not fminf: a libm call */
            if (x + 1 < w)
                m = d[x + 1] < m ? d[x + 1] : m;
            out[x] = m;
        }
    }
    /* then down the columns, one row of the row minima kept aside */
    for (int y = 0; y < h; y++) {
        float *here = &near[y * w];
        const float *below = y + 1 < h ? &near[(y + 1) * w] : here;
        for (int x = 0; x < w; x++) {
            float m = here[x] < below[x] ? here[x] : below[x];
            if (y > 0)
                m = row[x] < m ? row[x] : m;
            row[x] = here[x];
            here[x] = m;
        }
    }
}

void rc_depth_test(rc_shared *sh, rc_tile *t)
{
    rc_region_begin(C_DEPTH_TEST);
    int w = t->w, h = t->h;
    float thr = (float)(1.0 + sh->p.depth_threshold);
    /* depths do not change below: evicting a point leaves its pixel's depth */
    rc_scratch *sc = scratch_for(sh, w * h);
    float *near = sc->depth;
    const int npoints = t->npoints;
    nearest_depths(t, (float *)(void *)sc->x, near);
    uint64_t holes = 0;
    for (int p = 0; p < w * h; p++) {
        int idx = t->pix_point[p];
        if (idx < 0) {
            t->priority[p] = 255; /* a hole: trace here first */
            holes++;
            continue;
        }
        if (t->depth[p] > near[p] * thr && !t->points[idx].fresh) {
            /* Seen through a gap in a nearer surface: drop it. A
             * fresh point is exempt: its own ray found it the nearest
             * surface through this pixel (beside a silhouette the sky
             * is farther than its neighbours and still visible). */
            evict(t, idx, EV_OCCLUDED);
            t->pix_point[p] = -1;
            t->priority[p] = 255;
        } else {
            /* Older samples are refreshed first (Walter et al. 2002). */
            t->priority[p] = t->points[idx].age;
        }
    }
    compact(sh, t); /* occluded points go now, whatever runs next */
    /* a hole stores its priority and goes on; a covered pixel compares its
     * depth with its neighbourhood's and reads its point's state */
    sim_compute(OP_DEPTH_TEST_PIXEL, (uint64_t)w * h - holes);
    sim_compute(OP_DEPTH_TEST_HOLE, holes);
    sim_access(t->depth, (size_t)w * h * sizeof(float), 0);
    /* the 3x3 minima and a row of them, written, then read */
    scratch_access(sc, near, (size_t)w * h * sizeof *near, 1);
    scratch_access(sc, sc->x, (size_t)w * sizeof *sc->x, 1);
    sim_access(t->pix_point, (size_t)w * h * sizeof *t->pix_point, 0);
    /* a covered pixel reads its point's age and freshness: the cloud,
     * read once (each point has at most one pixel) */
    sim_access(t->points, (size_t)npoints * sizeof *t->points, 0);
    sim_access(t->priority, (size_t)w * h, 1);
    sim_region_end(C_DEPTH_TEST, (uint64_t)w * h);
}

void rc_make_point(const rc_shared *sh, const camera *c, const trace_sample *smp, vec3 dir,
                   rc_point *pt)
{
    vec3 p = smp->hit ? smp->pos : v_add(c->pos, v_mul(dir, sh->far_dist));
    pt->pos[0] = (float)p.x, pt->pos[1] = (float)p.y, pt->pos[2] = (float)p.z;
    pt->rgb[0] = (float)smp->color.x, pt->rgb[1] = (float)smp->color.y;
    pt->rgb[2] = (float)smp->color.z;
    pt->age = 0;
    pt->dead = 0;
    pt->hidden = 0;
    pt->fresh = 1;
}

/* Jitter inside the middle half of a pixel, seeded by tile, visit and
 * pixel, so samples differ from visit to visit but never from run to run. */
static void jitter(uint64_t seed, const rc_tile *t, int p, double *jx, double *jy)
{
    rng r = {seed ^ ((uint64_t)t->id << 40) ^ (t->visits << 20) ^ (uint64_t)p};
    *jx = 0.25 + 0.5 * rng_uniform(&r);
    *jy = 0.25 + 0.5 * rng_uniform(&r);
}

/* The budget highest-priority pixels, in scan order from a start that
 * moves every visit (fair among equal priorities). */
unsigned rc_age_step(rc_tile *t)
{
    uint64_t frac = (uint64_t)AGE_TARGET * 256 * (uint64_t)t->new_points / (uint64_t)t->cap;
    frac += t->age_frac;
    t->age_frac = (uint32_t)(frac & 255);
    uint64_t whole = frac >> 8;
    return whole < POINT_MAX_AGE ? (unsigned)whole : POINT_MAX_AGE;
}

int rc_choose_pixels(rc_tile *t, int budget, int *chosen)
{
    int n = t->w * t->h, hist[256] = {0};
    for (int p = 0; p < n; p++)
        hist[t->priority[p]]++;
    /* priority 0 (a sample traced since the last age step) is not worth a
     * ray: budget goes to holes, depth-culled pixels, then the oldest */
    int above = 0, thr = 255;
    while (thr > 1 && above + hist[thr] < budget)
        above += hist[thr--];
    int at_thr = budget - above < hist[thr] ? budget - above : hist[thr], k = 0;
    int start = (int)((t->visits * 7919u) % (uint64_t)n);
    for (int q = 0; q < n && k < budget; q++) {
        int p = (start + q) % n;
        int pr = t->priority[p];
        if (pr > thr || (pr == thr && at_thr-- > 0))
            chosen[k++] = p;
    }
    return k;
}

void rc_trace_rays(rc_shared *sh, rc_tile *t, const camera *c)
{
    rc_region_begin(C_TRACE_RAYS);
    int n = t->w * t->h;
    int budget = (int)ceil(sh->p.trace_fraction * n);
    if (budget < 1)
        budget = 1;
    if (budget > n)
        budget = n;
    int *chosen = malloc((size_t)budget * sizeof *chosen);
    if (!chosen)
        abort();
    int k = rc_choose_pixels(t, budget, chosen);
    t->new_points = k;
    make_room(sh, t, k);
    const rc_projector pj = rc_projector_of(c); /* once, not once a sample */
    trace_counts tc = {0};
    for (int i = 0; i < k; i++) {
        int p = chosen[i];
        double jx, jy;
        jitter(sh->p.seed, t, p, &jx, &jy);
        double fx = t->x0 + p % t->w + jx, fy = t->y0 + p / t->w + jy;
        trace_sample smp;
        trace_pixel(sh->s, c, fx, fy, &smp, &tc);
        rc_point *pt = &t->points[t->npoints];
        rc_make_point(sh, c, &smp, camera_dir(c, fx, fy), pt);
        if (t->pix_point[p] >= 0)
            evict(t, t->pix_point[p], EV_REPLACED);
        double px, py, z;
        int why;
        t->depth[p] = rc_project_with(&pj, pt->pos, &px, &py, &z, &why) ? (float)z : 0.0f;
        t->pix_point[p] = t->npoints++;
        t->traced++;
    }
    compact(sh, t);
    free(chosen);
    rc_charge_trace(&tc);
    sim_access(t->points, (size_t)k * sizeof(rc_point), 1);
    sim_region_end(C_TRACE_RAYS, (uint64_t)k);
}

/* ---- display ---- */

/* The tile's pixels with a border, in host scratch, one cell a pixel:
 * the point's colour and 1, or 0 0 0 0 for a pixel (or border) without a
 * point. A hole's eight neighbours are then fixed offsets, none outside
 * the tile, and the fourth lane of a weighted sum of cells is the sum of
 * the weights. */
typedef struct {
    v4f *cell;     /* (h + 2) rows of W = w + 2 */
    int32_t *left; /* (h + 2) rows of W + 1: a row's points left of each column */
    int32_t *mixed; /* the cells of the holes that have a neighbour, scan order */
    double (*mix)[4]; /* their colours (not v4d: the scratch is 16-byte aligned) */
} rc_padded;

static rc_padded pad_tile(const rc_shared *sh, const rc_tile *t, rc_scratch **sp)
{
    const int w = t->w, h = t->h, W = w + 2, ncell = W * (h + 2);
    const int ncount = (W + 1) * (h + 2), nmixed = w * h + 4;
    /* 16 bytes a scratch entry: a cell, four counts or holes, half a colour */
    rc_scratch *s = *sp = scratch_for(sh, (int)pad_entries(w, h));
    int32_t *block = s->code;
    rc_padded pd;
    pd.cell = (v4f *)(void *)block;
    pd.left = block + 4 * (size_t)ncell;
    pd.mixed = pd.left + 4 * (size_t)((ncount + 3) / 4);
    pd.mix = (double(*)[4])(void *)(pd.mixed + 4 * (size_t)((nmixed + 3) / 4));
    const v4f none = {0, 0, 0, 0};
    for (int q = 0; q < W; q++)
        pd.cell[q] = pd.cell[(h + 1) * W + q] = none;
    for (int c = 0; c <= W; c++) /* the border rows hold no point */
        pd.left[c] = pd.left[(h + 1) * (W + 1) + c] = 0;
    /* Without a branch on whether a pixel has a point: which pixels do is
     * a pattern the host's predictor does not learn. */
    static const float no_rgb[3] = {0, 0, 0};
    for (int y = 0; y < h; y++) {
        v4f *row = &pd.cell[(y + 1) * W];
        int32_t *cnt = &pd.left[(y + 1) * (W + 1)];
        const int32_t *pix = &t->pix_point[y * w];
        row[0] = row[W - 1] = none;
        cnt[0] = cnt[1] = 0;
        int32_t count = 0;
        for (int x = 0; x < w; x++) {
            const int has = pix[x] >= 0;
            const float *c = has ? t->points[pix[x]].rgb : no_rgb;
            row[x + 1] = (v4f){c[0], c[1], c[2], (float)has};
            count += has;
            cnt[x + 2] = count;
        }
        cnt[W] = count;
    }
    return pd;
}

/* Whether the tile's row y and both its neighbours hold no point: then
 * every pixel of it is a hole with no neighbour. */
static int row_alone(const rc_padded *pd, int W, int y)
{
    const int32_t *last = &pd->left[y * (W + 1) + W]; /* padded row y's total */
    return last[0] == 0 && last[W + 1] == 0 && last[2 * (W + 1)] == 0;
}

/* The holes with a neighbour, in scan order, into pd->mixed; returns how
 * many. Inside an empty region, the common case while the camera moves,
 * three subtractions of row counts say that no neighbour has a point. */
static int find_mixed(const rc_tile *t, rc_padded *pd)
{
    const int w = t->w, h = t->h, W = w + 2;
    int n = 0;
    for (int y = 0; y < h; y++) {
        const int32_t *above = &pd->left[y * (W + 1)], *here = above + W + 1,
                      *below = here + W + 1;
        if (row_alone(pd, W, y) || here[W] == w)
            continue; /* no point near any hole, or no hole */
        for (int x = 0; x < w; x++) {
            int q = (y + 1) * W + x + 1;
            /* window columns x..x+2 of the padded rows y..y+2 */
            int any = above[x + 3] - above[x] + here[x + 3] - here[x] + below[x + 3] - below[x];
            pd->mixed[n] = q; /* kept only if a hole with a neighbour (no branch) */
            n += (pd->cell[q][3] == 0) & (any != 0);
        }
    }
    return n;
}

/* A hole's colour: the 3x3 weighted average of the neighbours that have a
 * point, in the order dy = -1..1, dx = -1..1 without the centre (edge
 * neighbours weigh 2, corners 1). A missing neighbour adds colour 0 and
 * weight 0, which leaves the sums as they were (x + 0 is x for all x but
 * -0, and no sum starts at or reaches -0: colours are >= 0), so they are
 * those of a loop over the present neighbours alone. Four holes at a time,
 * each its own chain of additions, so that they overlap. Inlined into a
 * plain and an AVX2 copy (mix_holes chooses). */
static inline __attribute__((always_inline)) void mix_holes_body(rc_padded *pd, int n, int W)
{
    const int off[8] = {-W - 1, -W, -W + 1, -1, 1, W - 1, W, W + 1};
    static const double weight[8] = {1, 2, 1, 2, 2, 1, 2, 1};
    for (int i = n; i < n + 3; i++)
        pd->mixed[i] = pd->mixed[n - 1]; /* a short last group repeats its last */
    for (int i = 0; i < n; i += 4) {
        const v4f *a = &pd->cell[pd->mixed[i]], *b = &pd->cell[pd->mixed[i + 1]];
        const v4f *c = &pd->cell[pd->mixed[i + 2]], *d = &pd->cell[pd->mixed[i + 3]];
        v4d sa = {0, 0, 0, 0}, sb = sa, sc = sa, sd = sa;
        for (int k = 0; k < 8; k++) {
            sa = sa + __builtin_convertvector(a[off[k]], v4d) * weight[k];
            sb = sb + __builtin_convertvector(b[off[k]], v4d) * weight[k];
            sc = sc + __builtin_convertvector(c[off[k]], v4d) * weight[k];
            sd = sd + __builtin_convertvector(d[off[k]], v4d) * weight[k];
        }
        const v4d inv = 1.0 / (v4d){sa[3], sb[3], sc[3], sd[3]}; /* weights: all > 0 */
        const v4d ma = sa * inv[0], mb = sb * inv[1], mc = sc * inv[2], md = sd * inv[3];
        memcpy(pd->mix[i], &ma, sizeof ma);
        memcpy(pd->mix[i + 1], &mb, sizeof mb);
        memcpy(pd->mix[i + 2], &mc, sizeof mc);
        memcpy(pd->mix[i + 3], &md, sizeof md);
    }
}

__attribute__((noinline)) static void mix_holes_plain(rc_padded *pd, int n, int W)
{
    mix_holes_body(pd, n, W);
}

__attribute__((AVX2_TARGET, noinline)) static void mix_holes_avx2(rc_padded *pd, int n, int W)
{
    mix_holes_body(pd, n, W);
}

static void mix_holes(rc_padded *pd, int n, int W)
{
    if (n == 0)
        return;
    if (use_avx2())
        mix_holes_avx2(pd, n, W);
    else
        mix_holes_plain(pd, n, W);
}

/* Each mix into its hole's cell, with a fourth lane of 1: from here on a
 * cell is shown as it is if that lane is not 0. (The mixes were all made
 * from the cells as they were.) */
static void place_mixes(rc_padded *pd, int n)
{
    for (int i = 0; i < n; i++) {
        const double *m = pd->mix[i];
        pd->cell[pd->mixed[i]] = (v4f){(float)m[0], (float)m[1], (float)m[2], 1};
    }
}

/* The pixels of the tile holding a point, from its padded rows' counts. */
static int64_t points_shown(const rc_padded *pd, int W, int h)
{
    int64_t n = 0;
    for (int y = 1; y <= h; y++)
        n += pd->left[y * (W + 1) + W];
    return n;
}

/* Every pixel of the tile to the display: a pixel with a point shows its
 * colour, a hole with a neighbour its mix, a hole without one the hole
 * colour (or nothing, keeping the old). */
void rc_display_tile(rc_shared *sh, rc_tile *t, display_buffer *db)
{
    rc_region_begin(C_DISPLAY_TILE);
    const int w = t->w, h = t->h, W = w + 2;
    rc_scratch *sc;
    rc_padded pd = pad_tile(sh, t, &sc);
    const int nmixed = find_mixed(t, &pd);
    mix_holes(&pd, nmixed, W);
    place_mixes(&pd, nmixed);
    const float hole[3] = {(float)sh->p.hole_color.x, (float)sh->p.hole_color.y,
                           (float)sh->p.hole_color.z};
    for (int y = 0; y < h; y++) {
        if (sh->p.hole_keep && row_alone(&pd, W, y))
            continue; /* nothing to send */
        const uint32_t index = (uint32_t)((t->y0 + y) * sh->width + t->x0);
        const float(*row)[4] = (const float(*)[4])(const void *)&pd.cell[(y + 1) * W + 1];
        display_buffer_push_cells(db, index, row, w, sh->p.hole_keep ? NULL : hole);
    }
    /* every hole is filtered, whether it is then sent or kept */
    const uint64_t filtered = (uint64_t)((int64_t)w * h - points_shown(&pd, W, h));
    sim_compute(OP_PIXEL_FILTER, filtered);
    sim_compute(OP_PIXEL_SEND, (uint64_t)w * h);
    /* the padded cells and row counts built from the pixel map and the
     * shown points' colours (the cloud, read once), then the holes that
     * have a neighbour and their mixes */
    sim_access(t->pix_point, (size_t)w * h * sizeof *t->pix_point, 0);
    sim_access(t->points, (size_t)t->npoints * sizeof *t->points, 0);
    scratch_access(sc, pd.cell, (size_t)W * (h + 2) * sizeof *pd.cell, 1);
    scratch_access(sc, pd.left, (size_t)(W + 1) * (h + 2) * sizeof *pd.left, 1);
    if (nmixed) {
        scratch_access(sc, pd.mixed, (size_t)(nmixed + 3) * sizeof *pd.mixed, 1);
        scratch_access(sc, pd.mix, (size_t)nmixed * sizeof *pd.mix, 1);
    }
    sim_region_end(C_DISPLAY_TILE, (uint64_t)w * h);
}

void rc_visit_tile(rc_shared *sh, rc_tile *t, display_buffer *db)
{
    camera c;
    /* "If the camera is moving ... No new rays are traced" (the seed,
     * section 3): while the display says the camera moves, only clear,
     * add, project and display run. */
    int moving = rc_current_camera(sh, &c);
    t->visits++;
    /* The tile's arrays are hinted at once: each is touched in turn below,
     * and on a many-vCPU run the model's state for each is cold. */
    sim_prefetch(t->depth);
    sim_prefetch(t->pix_point);
    sim_prefetch(t->priority);
    sim_prefetch(t->points);
    rc_clear_tile(t);
    rc_add_points(sh, t);
    rc_project_points(sh, t, &c);
    if (!moving || sh->p.trace_during_motion) {
        rc_depth_test(sh, t);
        rc_trace_rays(sh, t, &c);
    } else {
        t->new_points = 0; /* no new points: the cache does not age */
    }
    rc_display_tile(sh, t, db);
}

/* ---- layout ---- */

int rc_tile_init(rc_tile *t, int id, int x0, int y0, int w, int h, double capacity_factor)
{
    memset(t, 0, sizeof *t);
    t->id = id;
    t->x0 = x0, t->y0 = y0, t->w = w, t->h = h;
    t->last_visitor = t->last_node = -1;
    int n = w * h;
    /* "slightly more than the pixel count" (Walter et al.); at least one
     * point more, so a 1x1 tile can hold a new sample beside an old one */
    t->cap = (int)ceil(capacity_factor * n) + 1;
    t->points = sim_alloc((size_t)t->cap * sizeof *t->points, -1);
    t->depth = sim_alloc((size_t)n * sizeof *t->depth, -1);
    t->pix_point = sim_alloc((size_t)n * sizeof *t->pix_point, -1);
    t->priority = sim_alloc((size_t)n, -1);
    t->inbox = sim_mailbox_new();
    if (!t->points || !t->depth || !t->pix_point || !t->priority || !t->inbox)
        return -1;
    for (int q = 0; q < n; q++)
        t->pix_point[q] = -1;
    return 0;
}

void rc_tile_visit_by(rc_tile *t, int visitor)
{
    if (t->last_visitor < 0 || t->last_visitor == visitor)
        return;
    /* The previous visitor wrote all four arrays (the clear writes every
     * pixel; the points it kept were compacted in place): each line the
     * new visitor touches is read from that cache, a three-leg read, not
     * from memory. Ordered by the tile list's lock, so deterministic. */
    const size_t n = (size_t)t->w * t->h;
    sim_lines_written_by(t->points, (size_t)t->npoints * sizeof *t->points, t->last_visitor,
                         t->last_node);
    sim_lines_written_by(t->depth, n * sizeof *t->depth, t->last_visitor, t->last_node);
    sim_lines_written_by(t->pix_point, n * sizeof *t->pix_point, t->last_visitor, t->last_node);
    sim_lines_written_by(t->priority, n, t->last_visitor, t->last_node);
}

void rc_tile_visit_ends(rc_tile *t, int visitor)
{
    t->last_visitor = visitor;
    t->last_node = sim_node();
}

void rc_tile_visit_begins(rc_tile *t, double now)
{
    t->longest_wait_s = fmax(t->longest_wait_s, now - t->last_visit_s);
    t->last_visit_s = now;
}

double rc_tiles_longest_wait(const rc_tile *tiles, int n, double end)
{
    double longest = 0;
    uint64_t visits = 0;
    for (int i = 0; i < n; i++) {
        longest = fmax(longest, fmax(tiles[i].longest_wait_s, end - tiles[i].last_visit_s));
        visits += tiles[i].visits;
    }
    return visits > 0 ? longest : 0;
}

void rc_tile_place(rc_tile *t, int owner)
{
    sim_place(t->points, owner);
    sim_place(t->depth, owner);
    sim_place(t->pix_point, owner);
    sim_place(t->priority, owner);
}

void rc_tile_free(rc_tile *t)
{
    sim_release(t->points);
    sim_release(t->depth);
    sim_release(t->pix_point);
    sim_release(t->priority);
    sim_mailbox_free(t->inbox);
    for (int j = 0; j < t->nout; j++)
        free(t->out[j].points);
    free(t->out);
    memset(t, 0, sizeof *t);
}

int rc_shared_init(rc_shared *sh, const scene *s, int width, int height, int tile_size,
                   const rc_params *p)
{
    memset(sh, 0, sizeof *sh);
    sh->s = s;
    sh->width = width, sh->height = height, sh->tile_size = tile_size;
    sh->p = *p;
    sh->ntx = (width + tile_size - 1) / tile_size;
    sh->nty = (height + tile_size - 1) / tile_size;
    sh->ntiles = sh->ntx * sh->nty;
    sh->far_dist = 1e3 * fmax(v_len(v_sub(s->hi, s->lo)), 1e-9);
    sh->tiles = calloc((size_t)sh->ntiles, sizeof *sh->tiles);
    sh->camera_board = sim_board_new(sizeof(camera_state));
    sh->display_inbox = sim_mailbox_new();
    if (!sh->tiles || !sh->camera_board || !sh->display_inbox)
        return -1;
    for (int i = 0; i < sh->ntiles; i++) {
        int x0 = (i % sh->ntx) * tile_size, y0 = (i / sh->ntx) * tile_size;
        int w = width - x0 < tile_size ? width - x0 : tile_size;
        int h = height - y0 < tile_size ? height - y0 : tile_size;
        if (rc_tile_init(&sh->tiles[i], i, x0, y0, w, h, p->capacity_factor))
            return -1;
    }
    return 0;
}

void rc_shared_free(rc_shared *sh)
{
    for (int v = 0; sh->scratch && v < sh->nscratch; v++)
        if (sh->scratch[v].code)
            sim_release(sh->scratch[v].code);
    free(sh->scratch);
    for (int i = 0; sh->tiles && i < sh->ntiles; i++)
        rc_tile_free(&sh->tiles[i]);
    free(sh->tiles);
    sim_board_free(sh->camera_board);
    sim_mailbox_free(sh->display_inbox);
    memset(sh, 0, sizeof *sh);
}
