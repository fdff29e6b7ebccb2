/* bezier_geom.c - Embree callbacks for Bezier leaves.
 *
 * Embree's BVH holds the leaf boxes; when a ray reaches a box, Embree calls
 * these functions and we run Newton in double precision. Only the single-ray
 * API (rtcIntersect1/rtcOccluded1) is used, so N is always 1. */
#include "bezier_geom.h"

#include <math.h>

void trace_context_init(trace_context *tc)
{
    rtcInitIntersectContext(&tc->rtc);
    tc->newton_iterations = 0;
    tc->leaf_tests = 0;
    tc->leaf_hits = 0;
    tc->skip_leaf = -1;
    for (int k = 0; k < TRACE_PACKET; k++)
        tc->blocker[k] = -1, tc->blocker_geom[k] = 0;
}

static void leaf_bounds(const struct RTCBoundsFunctionArguments *args)
{
    const bezier_set *set = args->geometryUserPtr;
    const bezier_leaf *lf = &set->leaves[args->primID];
    struct RTCBounds *b = args->bounds_o;
    /* Round outward so the float box still contains the double leaf. */
    b->lower_x = nextafterf((float)lf->lo.x, -INFINITY);
    b->lower_y = nextafterf((float)lf->lo.y, -INFINITY);
    b->lower_z = nextafterf((float)lf->lo.z, -INFINITY);
    b->upper_x = nextafterf((float)lf->hi.x, INFINITY);
    b->upper_y = nextafterf((float)lf->hi.y, INFINITY);
    b->upper_z = nextafterf((float)lf->hi.z, INFINITY);
}

static int test_leaf(const bezier_set *set, unsigned prim, const struct RTCRay *r, trace_context *tc,
                     bezier_hit *hit)
{
    if ((long)prim == tc->skip_leaf)
        return 0;
    int iters = 0;
    vec3 o = v3(r->org_x, r->org_y, r->org_z), d = v3(r->dir_x, r->dir_y, r->dir_z);
    int got = bezier_leaf_intersect(&set->leaves[prim], o, d, r->tnear, r->tfar, hit, &iters);
    tc->newton_iterations += (uint64_t)iters;
    tc->leaf_tests++;
    tc->leaf_hits += (uint64_t)got;
    return got;
}

static void leaf_intersect(const struct RTCIntersectFunctionNArguments *args)
{
    if (!args->valid[0])
        return;
    struct RTCRayHit *rh = (struct RTCRayHit *)args->rayhit;
    bezier_hit hit;
    if (!test_leaf(args->geometryUserPtr, args->primID, &rh->ray,
                   (trace_context *)args->context, &hit))
        return;
    rh->ray.tfar = (float)hit.t;
    rh->hit.Ng_x = (float)hit.n.x;
    rh->hit.Ng_y = (float)hit.n.y;
    rh->hit.Ng_z = (float)hit.n.z;
    rh->hit.u = (float)hit.u;
    rh->hit.v = (float)hit.v;
    rh->hit.primID = args->primID;
    rh->hit.geomID = args->geomID;
    rh->hit.instID[0] = args->context->instID[0];
}

static void leaf_occluded(const struct RTCOccludedFunctionNArguments *args)
{
    if (!args->valid[0])
        return;
    struct RTCRay *r = (struct RTCRay *)args->ray;
    bezier_hit hit;
    trace_context *tc = (trace_context *)args->context;
    if (!test_leaf(args->geometryUserPtr, args->primID, r, tc, &hit))
        return;
    r->tfar = -INFINITY;
    if (r->id < TRACE_PACKET)
        tc->blocker[r->id] = (long)args->primID, tc->blocker_geom[r->id] = args->geomID;
}

RTCGeometry bezier_geom_new(RTCDevice dev, const bezier_set *set)
{
    RTCGeometry g = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_USER);
    rtcSetGeometryUserPrimitiveCount(g, (unsigned)set->nleaves);
    rtcSetGeometryUserData(g, (void *)set);
    rtcSetGeometryBoundsFunction(g, leaf_bounds, NULL);
    rtcSetGeometryIntersectFunction(g, leaf_intersect);
    rtcSetGeometryOccludedFunction(g, leaf_occluded);
    rtcCommitGeometry(g);
    return g;
}
