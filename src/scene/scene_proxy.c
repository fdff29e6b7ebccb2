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
 * random pixels) do not, which is the cost the seed names. Shadow rays
 * are not walked (80 a point in the room): their traversal is in the
 * shadow_ray cost, and their paths start where the primary ray's ended,
 * in cache. */
#include "scene.h"

#include "sim.h"

#define PROXY_LINE 64
#define LEAF_LINES 6 /* a Bezier leaf: 16 double control points + box */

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
    s->proxy = sim_alloc((size_t)((records + nodes) * PROXY_LINE), -1);
    if (!s->proxy)
        return -1;
    s->proxy_prims = prims;
    s->proxy_record_bytes = records * PROXY_LINE;
    s->proxy_levels = levels;
    return 0;
}

void scene_proxy_detach(scene *s)
{
    sim_release(s->proxy);
    s->proxy = NULL;
}

void scene_proxy_touch(const scene *s, unsigned geom, long prim)
{
    if (!s->proxy)
        return;
    const unsigned char *tree = s->proxy + s->proxy_record_bytes;
    int L = s->proxy_levels;
    if (prim < 0) { /* a miss: the root and its children */
        for (int k = 0; k <= L && k < 2; k++)
            sim_access(tree + s->proxy_level_start[k] * PROXY_LINE, PROXY_LINE, 0);
        return;
    }
    int bez = s->bezier.nleaves && geom == s->bezier_geom;
    uint64_t p = bez ? (uint64_t)prim : (uint64_t)s->bezier.nleaves + (uint64_t)prim;
    uint64_t rec = bez ? (uint64_t)prim * LEAF_LINES
                       : (uint64_t)s->bezier.nleaves * LEAF_LINES + (uint64_t)prim;
    /* The path's lines are known before the first is touched: hinted all
     * first, the model's look-ups of them overlap on the host. */
    const unsigned char *path[SCENE_PROXY_MAX_LEVELS + 2];
    for (int k = 0; k <= L; k++)
        path[k] = tree + (s->proxy_level_start[k] + (p >> (L - k))) * PROXY_LINE;
    path[L + 1] = s->proxy + rec * PROXY_LINE;
    for (int k = 0; k <= L + 1; k++)
        sim_prefetch(path[k]);
    for (int k = 0; k <= L; k++)
        sim_access(path[k], PROXY_LINE, 0);
    sim_access(path[L + 1], (bez ? LEAF_LINES : 1) * PROXY_LINE, 0);
}
