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
 * Shadow rays (80 a shaded point in the room, one on the teapot) are
 * walked too: a ray from a point to a light crosses the tree from the
 * leaf it starts in (the path the ray that found the point has just
 * walked) to the leaves near the light, so each walks down to the
 * primitive nearest its light, the least a traversal toward it touches.
 * The nodes of other objects' boxes it passes on the way are not walked
 * (an estimate that errs low: a segment across the room meets more).
 * Rays to lights that share that primitive (a fixture's 16 points) walk
 * it once a point, as a packet of them does. */
#include <math.h>
#include <stdlib.h>

#include "scene.h"

#include "sim.h"

#define PROXY_LINE 64
#define LEAF_LINES 6 /* a Bezier leaf: 16 double control points + box */

/* Where a primitive of the proxy is: a Bezier leaf's box centre, a
 * triangle's centroid. */
static vec3 prim_centre(const scene *s, uint64_t p)
{
    if (p < (uint64_t)s->bezier.nleaves) {
        const bezier_leaf *l = &s->bezier.leaves[p];
        return v_mul(v_add(l->lo, l->hi), 0.5);
    }
    const unsigned *t = &s->tris.tris[(p - (uint64_t)s->bezier.nleaves) * 3];
    vec3 c = v3(0, 0, 0);
    for (int k = 0; k < 3; k++) {
        const float *v = &s->tris.verts[(size_t)t[k] * 3];
        c = v_add(c, v3(v[0], v[1], v[2]));
    }
    return v_mul(c, 1.0 / 3.0);
}

/* Each light's nearest primitive, by brute force once a scene (80 lights
 * over the room's 846,563 triangles: a fraction of a second). */
static int find_light_prims(scene *s, uint64_t prims)
{
    if (s->light_prim || s->nlights == 0)
        return 0;
    s->light_prim = malloc((size_t)s->nlights * sizeof *s->light_prim);
    double *best = malloc((size_t)s->nlights * sizeof *best);
    if (!s->light_prim || !best) {
        free(best);
        free(s->light_prim);
        s->light_prim = NULL;
        return -1;
    }
    for (int i = 0; i < s->nlights; i++)
        best[i] = INFINITY, s->light_prim[i] = 0;
    for (uint64_t p = 0; p < prims; p++) {
        vec3 c = prim_centre(s, p);
        for (int i = 0; i < s->nlights; i++) {
            vec3 d = v_sub(c, s->lights[i].pos);
            double d2 = v_dot(d, d);
            if (d2 < best[i]) /* the first of equals: the lowest index */
                best[i] = d2, s->light_prim[i] = p;
        }
    }
    free(best);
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
    if (find_light_prims(s, prims))
        return -1;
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

/* The path of a ray down to proxy primitive p: the nodes from the root
 * to its leaf node, then its record (rec: its first line). */
static void walk_to(const scene *s, uint64_t p)
{
    const unsigned char *tree = s->proxy + s->proxy_record_bytes;
    int L = s->proxy_levels;
    int bez = p < (uint64_t)s->bezier.nleaves;
    uint64_t rec = bez ? p * LEAF_LINES : (uint64_t)s->bezier.nleaves * (LEAF_LINES - 1) + p;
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

void scene_proxy_touch(const scene *s, unsigned geom, long prim)
{
    if (!s->proxy)
        return;
    if (prim < 0) { /* a miss: the root and its children */
        const unsigned char *tree = s->proxy + s->proxy_record_bytes;
        for (int k = 0; k <= s->proxy_levels && k < 2; k++)
            sim_access(tree + s->proxy_level_start[k] * PROXY_LINE, PROXY_LINE, 0);
        return;
    }
    int bez = s->bezier.nleaves && geom == s->bezier_geom;
    walk_to(s, bez ? (uint64_t)prim : (uint64_t)s->bezier.nleaves + (uint64_t)prim);
}

void scene_proxy_shadows(const scene *s, const int *light, int n)
{
    if (!s->proxy)
        return;
    uint64_t last = UINT64_MAX;
    for (int k = 0; k < n; k++) {
        uint64_t p = s->light_prim[light[k]];
        if (p != last)
            walk_to(s, p);
        last = p;
    }
}
