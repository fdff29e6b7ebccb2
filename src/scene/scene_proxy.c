/* scene_proxy.c - where ray tracing's memory traffic goes, for the model.
 *
 * Embree's BVH and the scene's arrays are not allocated through sim_alloc,
 * and their layout is Embree's own, so the machine cannot watch them. The
 * proxy stands in deterministically for the data a ray touches: a binary
 * BVH over the primitives' boxes, built once a scene, traversed by every
 * ray Embree casts (primary, mirror and shadow, for every method) as a
 * traversal visits it, so that a ray reads the boxes beside its path as
 * well as the one it hits. Parker et al. (1999) traverse such a hierarchy.
 *
 * The tree: Embree's own SAH builder (rtcBuildBVH, binned, binary, one
 * primitive a leaf) over the primitives' boxes, the same kind of build
 * as the scene's, flattened depth first. An inner node is one line
 * holding its two children's boxes; a child is a node or a primitive,
 * whose record is read when its box is entered.
 *
 * A traversal: the root's line, then, nearer child first, every inner node
 * whose box the ray enters before its end, and the record of every
 * primitive whose box it enters. A ray's end is its hit (Embree found it:
 * an ordered traversal shrinks to it early), a shadow ray's its light, or
 * the occluder that stopped it, where the walk ends (an occlusion
 * traversal stops at its first hit). The rays of one packet (rtcOccluded8,
 * the room's) go together: a node is read once for all the lanes that
 * reach it (Embree's packet traversal).
 *
 * Sizes, estimates (no source gives Embree's layout in the model's terms):
 *   - an inner node is one 64-byte line (two child boxes of 24 bytes and
 *     their links; range 32 to 128: Embree's 4-wide nodes are 128),
 *   - a triangle's record is 1 line (three vertices and an index; range 1
 *     to 2: Embree packs four triangles in 176 bytes).
 * A Bezier leaf's record is no estimate: Embree calls bezier_geom.c with
 * the leaf, which reads its bezier_leaf (the control points, box and
 * bounds: sizeof(bezier_leaf) bytes, 488 on x86-64), from an array laid
 * out as the records are. */
#include "scene.h"

#include <assert.h>
#include <math.h>
#include <stdatomic.h>
#include <stdlib.h>

#include "bezier_geom.h"
#include "sim.h"

#define PROXY_LINE 64
#define PROXY_NONE INT64_MAX /* an inner node's missing second child */

/* The Bezier leaves' records: the array bezier_leaf_intersect reads, laid
 * out as it is (sizeof(bezier_leaf) bytes a leaf), to a whole line. */
static uint64_t leaf_bytes(const scene *s)
{
    uint64_t b = (uint64_t)s->bezier.nleaves * sizeof(bezier_leaf);
    return (b + PROXY_LINE - 1) / PROXY_LINE * PROXY_LINE;
}

/* The proxy's index of primitive prim of geometry geom, -1 for none. */
static long proxy_index(const scene *s, unsigned geom, long prim)
{
    if (prim < 0)
        return -1;
    int bez = s->bezier.nleaves && geom == s->bezier_geom;
    return bez ? prim : (long)s->bezier.nleaves + prim;
}

/* Primitive p's box, widened outward to floats. */
static void prim_box(const scene *s, uint64_t p, float *b)
{
    if (p < (uint64_t)s->bezier.nleaves) {
        const bezier_leaf *lf = &s->bezier.leaves[p];
        const double lo[3] = {lf->lo.x, lf->lo.y, lf->lo.z}, hi[3] = {lf->hi.x, lf->hi.y, lf->hi.z};
        for (int a = 0; a < 3; a++) {
            b[a] = nextafterf((float)lo[a], -INFINITY);
            b[3 + a] = nextafterf((float)hi[a], INFINITY);
        }
        return;
    }
    const unsigned *t = &s->tris.tris[3 * (p - (uint64_t)s->bezier.nleaves)];
    for (int a = 0; a < 3; a++) {
        float v0 = s->tris.verts[3 * t[0] + a], v1 = s->tris.verts[3 * t[1] + a],
              v2 = s->tris.verts[3 * t[2] + a];
        b[a] = fminf(v0, fminf(v1, v2));
        b[3 + a] = fmaxf(v0, fmaxf(v1, v2));
    }
}

/* Embree's builder's nodes while it builds (rtcBuildBVH's callbacks).
 * Embree may run the callbacks on a TBB worker even on a device of one
 * thread, and hands the nodes back through TBB's synchronisation, which
 * is not instrumented. Each callback ends with a release on `written`,
 * and the caller acquires it before it reads a node: the hand-over is
 * stated in this file, where ThreadSanitizer can see it. */
typedef struct {
    atomic_ulong written;
} build_sync;

static void build_written(void *user)
{
    atomic_fetch_add_explicit(&((build_sync *)user)->written, 1, memory_order_release);
}

typedef struct build_node {
    int leaf;
    uint32_t prim;               /* a leaf's primitive */
    struct build_node *child[2]; /* an inner node's; child[1] NULL for one */
    float box[2][6];
} build_node;

static void *make_node(RTCThreadLocalAllocator a, unsigned n, void *user)
{
    assert(n <= 2);
    build_node *b = rtcThreadLocalAlloc(a, sizeof *b, 16);
    b->leaf = 0, b->child[0] = b->child[1] = NULL;
    build_written(user);
    return b;
}

static void set_children(void *node, void **child, unsigned n, void *user)
{
    for (unsigned i = 0; i < n; i++)
        ((build_node *)node)->child[i] = child[i];
    build_written(user);
}

static void set_bounds(void *node, const struct RTCBounds **b, unsigned n, void *user)
{
    build_node *d = node;
    for (unsigned i = 0; i < n; i++) {
        const float c[6] = {b[i]->lower_x, b[i]->lower_y, b[i]->lower_z,
                            b[i]->upper_x, b[i]->upper_y, b[i]->upper_z};
        for (int k = 0; k < 6; k++)
            d->box[i][k] = c[k];
    }
    build_written(user);
}

static void *make_leaf(RTCThreadLocalAllocator a, const struct RTCBuildPrimitive *p, size_t n,
                       void *user)
{
    assert(n == 1);
    build_node *b = rtcThreadLocalAlloc(a, sizeof *b, 16);
    b->leaf = 1, b->prim = p[0].primID;
    build_written(user);
    return b;
}

/* A built tree flattened depth first, near child first as built: inner
 * node i's line is the i-th, its children are node indices (>= 0) or
 * primitives (-1 - p). */
typedef struct {
    scene *s;
    uint64_t n;
    int depth;
} flat;

static int64_t flatten(flat *f, const build_node *b, int depth)
{
    if (b->leaf)
        return -1 - (int64_t)b->prim;
    const uint64_t i = f->n++;
    if (depth + 1 > f->depth)
        f->depth = depth + 1;
    for (int c = 0; c < 2; c++) {
        int64_t k = b->child[c] ? flatten(f, b->child[c], depth + 1) : PROXY_NONE;
        f->s->proxy_child[2 * i + c] = k;
        for (int a = 0; a < 6; a++)
            f->s->proxy_box[12 * i + 6 * c + a] = b->child[c] ? b->box[c][a] : 0;
    }
    return (int64_t)i;
}

/* The tree over the primitives' boxes, by Embree's SAH builder
 * (RTC_BUILD_QUALITY_MEDIUM, binary, a primitive a leaf), on a device of
 * its own with one thread. */
static int build_tree(scene *s, uint64_t prims)
{
    struct RTCBuildPrimitive *bp = aligned_alloc(32, (size_t)prims * sizeof *bp);
    s->proxy_child = malloc((size_t)prims * 2 * sizeof(int64_t));
    s->proxy_box = malloc((size_t)prims * 12 * sizeof(float));
    /* one thread: the tree is the same whatever the host's cores */
    RTCDevice dev = rtcNewDevice("threads=1");
    RTCBVH bvh = dev ? rtcNewBVH(dev) : NULL;
    if (!bp || !s->proxy_child || !s->proxy_box || !bvh) {
        free(bp);
        if (bvh)
            rtcReleaseBVH(bvh);
        if (dev)
            rtcReleaseDevice(dev);
        return -1;
    }
    for (uint64_t p = 0; p < prims; p++) {
        float b[6];
        prim_box(s, p, b);
        bp[p] = (struct RTCBuildPrimitive){b[0], b[1], b[2], 0, b[3], b[4], b[5], (unsigned)p};
    }
    struct RTCBuildArguments a = rtcDefaultBuildArguments();
    a.buildQuality = RTC_BUILD_QUALITY_MEDIUM;
    a.maxBranchingFactor = 2;
    a.maxDepth = SCENE_PROXY_MAX_DEPTH;
    a.minLeafSize = a.maxLeafSize = 1;
    a.bvh = bvh;
    a.primitives = bp;
    a.primitiveCount = a.primitiveArrayCapacity = (size_t)prims;
    a.createNode = make_node, a.setNodeChildren = set_children;
    a.setNodeBounds = set_bounds, a.createLeaf = make_leaf;
    build_sync sync = {0};
    a.userPtr = &sync;
    const build_node *root = rtcBuildBVH(&a);
    const unsigned long written = atomic_load_explicit(&sync.written, memory_order_acquire);
    free(bp);
    int rc = -1;
    if (root && rtcGetDeviceError(dev) == RTC_ERROR_NONE) {
        assert(written >= prims); /* a leaf a primitive at least */
        (void)written;
        flat f = {s, 0, 0};
        s->proxy_root = flatten(&f, root, 0);
        s->proxy_nodes = f.n;
        s->proxy_depth = f.depth;
        rc = 0;
    }
    rtcReleaseBVH(bvh);
    rtcReleaseDevice(dev);
    return rc;
}

int scene_proxy_attach(scene *s)
{
    uint64_t prims = (uint64_t)s->bezier.nleaves + s->tris.ntris;
    if (prims == 0)
        return 0;
    assert(prims <= UINT32_MAX);
    uint64_t records = leaf_bytes(s) + s->tris.ntris * PROXY_LINE;
    if (!s->proxy_box && build_tree(s, prims)) {
        scene_proxy_free(s);
        return -1;
    }
    s->proxy = sim_alloc((size_t)(records + s->proxy_nodes * PROXY_LINE), -1);
    if (!s->proxy)
        return -1;
    s->proxy_record_bytes = records;
    return 0;
}

void scene_proxy_detach(scene *s)
{
    sim_release(s->proxy);
    s->proxy = NULL;
}

void scene_proxy_free(scene *s)
{
    free(s->proxy_child), free(s->proxy_box);
    s->proxy_child = NULL;
    s->proxy_box = NULL;
}

/* Up to TRACE_PACKET rays traversed together. */
typedef struct {
    int n;
    float o[TRACE_PACKET][3], inv[TRACE_PACKET][3];
    float tnear[TRACE_PACKET], tfar[TRACE_PACKET];
    int64_t stop[TRACE_PACKET]; /* the primitive whose record ends the ray, -1 none */
    unsigned live;              /* lanes not yet stopped */
} rays;

static inline float min2(float a, float b) { return a < b ? a : b; }
static inline float max2(float a, float b) { return a > b ? a : b; }

/* The lanes of mask whose ray enters box b before its end; *first is the
 * first such lane's entry distance. No NaN arises: a zero direction's
 * inverse is finite (set_lane). */
static unsigned box_hits(const rays *r, const float *b, unsigned mask, float *first)
{
    unsigned hit = 0;
    *first = INFINITY;
    for (int i = 0; i < r->n; i++) {
        if (!(mask >> i & 1))
            continue;
        float t0 = r->tnear[i], t1 = r->tfar[i];
        for (int a = 0; a < 3; a++) {
            float u = (b[a] - r->o[i][a]) * r->inv[i][a];
            float v = (b[3 + a] - r->o[i][a]) * r->inv[i][a];
            t0 = max2(t0, min2(u, v));
            t1 = min2(t1, max2(u, v));
        }
        if (t0 <= t1) {
            if (!hit)
                *first = t0;
            hit |= 1u << i;
        }
    }
    return hit;
}

/* The lines a traversal reads, in order, given to the model in batches:
 * a batch's lines hinted first, so the model's look-ups overlap on the
 * host. */
enum { BATCH = 64 };
typedef struct {
    const unsigned char *line[BATCH];
    size_t bytes[BATCH];
    int n;
} reads;

static void flush(reads *rd)
{
    for (int j = 0; j < rd->n; j++)
        sim_prefetch(rd->line[j]);
    for (int j = 0; j < rd->n; j++)
        sim_access(rd->line[j], rd->bytes[j], 0);
    rd->n = 0;
}

static void read_line(reads *rd, const unsigned char *p, size_t bytes)
{
    if (rd->n == BATCH)
        flush(rd);
    rd->line[rd->n] = p, rd->bytes[rd->n++] = bytes;
}

static void read_record(const scene *s, reads *rd, uint64_t p)
{
    const uint64_t nb = (uint64_t)s->bezier.nleaves;
    const int bez = p < nb;
    read_line(rd, s->proxy + (bez ? p * sizeof(bezier_leaf) : leaf_bytes(s) + (p - nb) * PROXY_LINE),
              bez ? sizeof(bezier_leaf) : PROXY_LINE);
}

/* Child c (a node index, or -1 - a primitive) was entered by the lanes of
 * m: a primitive's record is read (and the rays it stops end), a node is
 * pushed. */
static void enter(const scene *s, rays *r, reads *rd, int64_t c, unsigned m, uint64_t *stack,
                  int *top)
{
    if (c >= 0) {
        assert(*top < SCENE_PROXY_MAX_DEPTH + 2);
        stack[(*top)++] = (uint64_t)m << 56 | (uint64_t)c;
        return;
    }
    const int64_t p = -1 - c;
    read_record(s, rd, (uint64_t)p);
    for (int i = 0; i < r->n; i++)
        if ((m >> i & 1) && r->stop[i] == p)
            r->live &= ~(1u << i);
}

static void traverse(const scene *s, rays *r)
{
    const unsigned char *tree = s->proxy + s->proxy_record_bytes;
    reads rd = {.n = 0};
    if (s->proxy_root < 0) { /* one primitive: its box is the scene's */
        read_record(s, &rd, (uint64_t)(-1 - s->proxy_root));
        flush(&rd);
        return;
    }
    /* a node: lanes (8 bits), index (56) */
    uint64_t stack[SCENE_PROXY_MAX_DEPTH + 2];
    int top = 0;
    stack[top++] = (uint64_t)r->live << 56 | (uint64_t)s->proxy_root;
    while (top > 0) {
        const uint64_t e = stack[--top];
        const uint64_t i = e & ((1ULL << 56) - 1);
        const unsigned mask = (unsigned)(e >> 56) & r->live;
        if (!mask)
            continue;
        read_line(&rd, tree + i * PROXY_LINE, PROXY_LINE);
        const int64_t *ch = &s->proxy_child[2 * i];
        float ta, tb = INFINITY;
        unsigned ma = box_hits(r, &s->proxy_box[12 * i], mask, &ta), mb = 0;
        if (ch[1] != PROXY_NONE)
            mb = box_hits(r, &s->proxy_box[12 * i + 6], mask, &tb);
        /* the nearer child first: pushed last, or entered first */
        const int b_first = tb < ta;
        const int64_t near = ch[b_first], far = ch[!b_first];
        const unsigned mn = b_first ? mb : ma, mf = b_first ? ma : mb;
        if (far >= 0 && mf)
            enter(s, r, &rd, far, mf, stack, &top);
        if (mn)
            enter(s, r, &rd, near, mn, stack, &top);
        if (far < 0 && (mf & r->live))
            enter(s, r, &rd, far, mf & r->live, stack, &top);
    }
    flush(&rd);
}

static void set_lane(rays *r, int i, vec3 o, vec3 d, double tnear, double tfar, int64_t stop)
{
    const double od[3] = {o.x, o.y, o.z}, dd[3] = {d.x, d.y, d.z};
    for (int a = 0; a < 3; a++) {
        r->o[i][a] = (float)od[a];
        /* a zero component: a slab it never leaves, or never enters */
        r->inv[i][a] = dd[a] != 0 ? (float)(1.0 / dd[a]) : copysignf(1e30f, (float)dd[a]);
    }
    r->tnear[i] = (float)tnear;
    /* a little past the end, so that the box of what it hit is entered;
     * relative, as a scene's scale must change nothing */
    r->tfar[i] = tfar < 1e30 ? (float)(tfar * (1 + 1e-4)) : INFINITY;
    r->stop[i] = stop;
    r->live |= 1u << i;
}

void scene_proxy_touch(const scene *s, vec3 o, vec3 d, double tnear, double tfar)
{
    if (!s->proxy)
        return;
    rays r = {.n = 1, .live = 0};
    set_lane(&r, 0, o, d, tnear, tfar, -1);
    traverse(s, &r);
}

void scene_proxy_touch_shadows(const scene *s, vec3 o, const vec3 *dir, const double *tfar,
                               const unsigned *geom, const long *prim, int n)
{
    if (!s->proxy)
        return;
    assert(n >= 1 && n <= TRACE_PACKET);
    rays r = {.n = n, .live = 0};
    for (int k = 0; k < n; k++) {
        long p = proxy_index(s, geom[k], prim[k]);
        set_lane(&r, k, o, dir[k], 0.0, tfar[k], p);
    }
    traverse(s, &r);
}
