/* scene_proxy.c - where ray tracing's memory traffic goes, for the model.
 *
 * Embree's BVH and the scene's arrays are not allocated through sim_alloc,
 * and their layout is Embree's own, so the machine cannot watch them. The
 * proxy stands in deterministically: one 64-byte record per primitive
 * (a triangle's vertices and indices; a Bezier leaf's record takes 6, its
 * 16 control points), and a 4-ary tree of 64-byte nodes over the
 * primitives in index order, which is close to how a BVH groups nearby
 * primitives. A ray that hits primitive p touches the nodes on the path
 * to p and p's record; a ray that misses touches the top two levels.
 * Coherent rays (a tile's) share paths and hit in cache; incoherent ones
 * (frameless's random pixels) do not, which is the cost the seed names. */
#include "scene.h"

#include "sim.h"

#define PROXY_LINE 64
#define LEAF_LINES 6 /* a Bezier leaf: 16 double control points + box */

static uint64_t tree_nodes(uint64_t prims, int *levels)
{
    uint64_t total = 0, n = prims;
    int l = 0;
    while (n > 1) {
        n = (n + 3) / 4;
        total += n;
        l++;
    }
    *levels = l;
    return total;
}

int scene_proxy_attach(scene *s)
{
    uint64_t prims = (uint64_t)s->bezier.nleaves * LEAF_LINES + s->tris.ntris;
    if (prims == 0)
        return 0;
    int levels;
    uint64_t nodes = tree_nodes(prims, &levels);
    s->proxy = sim_alloc((size_t)((prims + nodes) * PROXY_LINE), -1);
    if (!s->proxy)
        return -1;
    s->proxy_prims = prims;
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
    /* the record: Bezier leaves first, then triangles */
    uint64_t rec = 0, lines = 1;
    if (prim >= 0) {
        if (s->bezier.nleaves && geom == s->bezier_geom)
            rec = (uint64_t)prim * LEAF_LINES, lines = LEAF_LINES;
        else
            rec = (uint64_t)s->bezier.nleaves * LEAF_LINES + (uint64_t)prim;
    }
    /* the path from the root: level l (1 = just below the root) holds
     * ceil(prims / 4^(levels - l + 1)) nodes; they follow the records */
    const unsigned char *tree = s->proxy + s->proxy_prims * PROXY_LINE;
    uint64_t n = s->proxy_prims;
    uint64_t counts[64];
    int L = s->proxy_levels;
    for (int l = 0; l < L; l++) {
        n = (n + 3) / 4;
        counts[l] = n; /* level l from the bottom */
    }
    int depth = prim >= 0 ? L : (L < 2 ? L : 2);
    for (int k = 0; k < depth; k++) {
        int l = L - 1 - k; /* from the root down */
        uint64_t start = 0;
        for (int j = 0; j < l; j++)
            start += counts[j];
        uint64_t idx = prim >= 0 ? (rec >> (2 * (l + 1))) : 0;
        if (idx >= counts[l])
            idx = counts[l] - 1;
        sim_access(tree + (start + idx) * PROXY_LINE, PROXY_LINE, 0);
    }
    if (prim >= 0)
        sim_access(s->proxy + rec * PROXY_LINE, lines * PROXY_LINE, 0);
}
