/* scene_proxy.c - where ray tracing's memory traffic goes, for the model.
 *
 * Embree's BVH and the scene's arrays are not allocated through sim_alloc,
 * and their layout is Embree's own, so the machine cannot watch them. The
 * proxy stands in deterministically for the data a ray touches on its way
 * to a hit: a binary BVH over the primitives in index order (which is
 * close to how a BVH groups nearby primitives), ceil(log2(primitives))
 * inner nodes from the root, then the leaf node, then the primitive's own
 * record. Parker et al. (1999) traverse such a hierarchy; the node and
 * record sizes are estimates:
 *   - a node is one 64-byte line (two child boxes of 24 bytes and their
 *     links; range 32 to 128 bytes: Embree's 4-wide nodes are 128),
 *   - a Bezier leaf's record is 6 lines (16 double control points and its
 *     box, 384 bytes), a triangle's 1 line (three vertices and an index).
 * The teapot's 31,145 leaves give 15 levels, the room's 846,563 triangles
 * 20. A ray that misses touches the top two levels. Coherent rays (a
 * tile's) share paths and hit in cache; incoherent ones (frameless's
 * random pixels) do not, which is the cost the seed names.
 *
 * A shadow ray walks the path to what stopped it (Embree tells the
 * occluder through the context's filter, or the Bezier callback), or,
 * when it reached its light, to the primitive nearest that light: the
 * nearest hit of six axis rays from the light, found once at attach
 * (none: the top two levels, as a miss). The rays of one packet
 * (rtcOccluded8, the room's) are traversed together, a node once for
 * all its lanes (Embree's packet traversal): a packet reads each node on
 * the union of its lanes' paths once, and each record once. What a shadow ray also touches on its way, the boxes of
 * the objects it passes, an index-order tree does not know. */
#include "scene.h"

#include <assert.h>
#include <math.h>
#include <stdlib.h>

#include "bezier_geom.h"
#include "sim.h"

#define PROXY_LINE 64
#define LEAF_LINES 6 /* a Bezier leaf: 16 double control points + box */

/* The proxy's index of primitive prim of geometry geom, -1 for none. */
static long proxy_index(const scene *s, unsigned geom, long prim)
{
    if (prim < 0)
        return -1;
    int bez = s->bezier.nleaves && geom == s->bezier_geom;
    return bez ? prim : (long)s->bezier.nleaves + prim;
}

/* The primitive nearest p among the first hits of the six axis rays. */
static long nearest_primitive(const scene *s, vec3 p)
{
    static const float axis[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0},
                                     {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
    long best = -1;
    float best_t = INFINITY;
    for (int a = 0; a < 6; a++) {
        trace_context tc;
        trace_context_init(&tc);
        struct RTCRayHit rh = {0};
        rh.ray.org_x = (float)p.x, rh.ray.org_y = (float)p.y, rh.ray.org_z = (float)p.z;
        rh.ray.dir_x = axis[a][0], rh.ray.dir_y = axis[a][1], rh.ray.dir_z = axis[a][2];
        rh.ray.tfar = INFINITY;
        rh.ray.mask = 0xFFFFFFFFu;
        rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
        rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
        rtcIntersect1(s->rtc, &tc.rtc, &rh);
        if (rh.hit.geomID != RTC_INVALID_GEOMETRY_ID && rh.ray.tfar < best_t)
            best_t = rh.ray.tfar, best = proxy_index(s, rh.hit.geomID, (long)rh.hit.primID);
    }
    return best;
}

static int light_targets(scene *s)
{
    s->proxy_light_target = malloc((size_t)(s->nlights > 0 ? s->nlights : 1) * sizeof(long));
    if (!s->proxy_light_target)
        return -1;
    for (int i = 0; i < s->nlights; i++)
        s->proxy_light_target[i] = nearest_primitive(s, s->lights[i].pos);
    return 0;
}

int scene_proxy_attach(scene *s)
{
    uint64_t prims = (uint64_t)s->bezier.nleaves + s->tris.ntris;
    if (prims == 0)
        return 0;
    uint64_t records = (uint64_t)s->bezier.nleaves * LEAF_LINES + s->tris.ntris;
    int levels = 0;
    while (levels < SCENE_PROXY_MAX_LEVELS && (1ULL << levels) < prims)
        levels++;
    /* level k (k = 0 the root, k = levels the leaf nodes) holds the nodes
     * above ceil(prims / 2^(levels - k)) primitives */
    uint64_t nodes = 0;
    for (int k = 0; k <= levels; k++) {
        s->proxy_level_start[k] = nodes;
        nodes += (prims + (1ULL << (levels - k)) - 1) >> (levels - k);
    }
    if (light_targets(s))
        return -1;
    s->proxy = sim_alloc((size_t)((records + nodes) * PROXY_LINE), -1);
    if (!s->proxy) {
        free(s->proxy_light_target);
        s->proxy_light_target = NULL;
        return -1;
    }
    s->proxy_prims = prims;
    s->proxy_record_bytes = records * PROXY_LINE;
    s->proxy_levels = levels;
    return 0;
}

void scene_proxy_detach(scene *s)
{
    sim_release(s->proxy);
    s->proxy = NULL;
    free(s->proxy_light_target);
    s->proxy_light_target = NULL;
}

/* Adds x to the n distinct values of set unless there; returns n. */
static int add_distinct(uint64_t *set, int n, uint64_t x)
{
    for (int j = 0; j < n; j++)
        if (set[j] == x)
            return n;
    set[n] = x;
    return n + 1;
}

/* The rays toward proxy primitives p[0..n) (-1: a miss), traversed
 * together: each node on their paths once, then each record once. A miss
 * reads the root and the first node below it. */
static void walk(const scene *s, const long *p, int n)
{
    assert(n >= 1 && n <= TRACE_PACKET);
    const unsigned char *tree = s->proxy + s->proxy_record_bytes;
    const int L = s->proxy_levels;
    /* The lines are known before the first is touched: hinted all first,
     * the model's look-ups of them overlap on the host. */
    const unsigned char *line[(SCENE_PROXY_MAX_LEVELS + 2) * TRACE_PACKET];
    size_t bytes[(SCENE_PROXY_MAX_LEVELS + 2) * TRACE_PACKET];
    int nl = 0;
    for (int k = 0; k <= L; k++) {
        uint64_t node[TRACE_PACKET];
        int nn = 0;
        for (int i = 0; i < n; i++)
            if (p[i] >= 0 || k < 2)
                nn = add_distinct(node, nn, p[i] >= 0 ? (uint64_t)p[i] >> (L - k) : 0);
        for (int j = 0; j < nn; j++, nl++)
            line[nl] = tree + (s->proxy_level_start[k] + node[j]) * PROXY_LINE, bytes[nl] = PROXY_LINE;
    }
    uint64_t rec[TRACE_PACKET];
    int nr = 0;
    for (int i = 0; i < n; i++)
        if (p[i] >= 0)
            nr = add_distinct(rec, nr, (uint64_t)p[i]);
    for (int j = 0; j < nr; j++, nl++) {
        int bez = rec[j] < (uint64_t)s->bezier.nleaves;
        line[nl] = s->proxy + (bez ? rec[j] * LEAF_LINES
                                   : (uint64_t)s->bezier.nleaves * (LEAF_LINES - 1) + rec[j]) *
                                  PROXY_LINE;
        bytes[nl] = (bez ? LEAF_LINES : 1) * PROXY_LINE;
    }
    for (int j = 0; j < nl; j++)
        sim_prefetch(line[j]);
    for (int j = 0; j < nl; j++)
        sim_access(line[j], bytes[j], 0);
}

void scene_proxy_touch(const scene *s, unsigned geom, long prim)
{
    if (s->proxy) {
        long p = proxy_index(s, geom, prim);
        walk(s, &p, 1);
    }
}

void scene_proxy_touch_shadows(const scene *s, const int *light, const unsigned *geom,
                               const long *prim, int n)
{
    if (!s->proxy)
        return;
    assert(n <= TRACE_PACKET);
    long p[TRACE_PACKET];
    for (int k = 0; k < n; k++)
        p[k] = prim[k] >= 0 ? proxy_index(s, geom[k], prim[k]) : s->proxy_light_target[light[k]];
    walk(s, p, n);
}
