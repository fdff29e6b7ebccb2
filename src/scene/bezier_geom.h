/* bezier_geom.h - Bezier leaves as Embree user geometry. */
#ifndef RC_BEZIER_GEOM_H
#define RC_BEZIER_GEOM_H

#include <embree3/rtcore.h>
#include <stdint.h>

#include "bezier.h"

/* What a trace passes to Embree: the standard context first, so Embree's
 * callbacks can cast back to it and count the work that the cost model
 * will charge (Newton iterations are a cost-table entry). */
/* The widest ray packet traced (rtcOccluded8). */
#define TRACE_PACKET 8

typedef struct {
    struct RTCIntersectContext rtc;
    uint64_t newton_iterations;
    uint64_t leaf_tests;
    uint64_t leaf_hits; /* leaf tests that found the surface */
    /* The leaf a shadow or mirror ray starts on, which it does not test
     * (-1: none). A flat leaf (BEZIER_FLATNESS) cannot shadow its own points
     * except for light within about a degree of its tangent plane, and
     * there the shading term n.l is already nearly zero; testing it costs
     * a Newton solve per ray that only finds the start point again. */
    long skip_leaf;
    /* Per ray id (a packet's lane): the primitive that stopped a shadow
     * ray and its geometry, for the scene proxy; -1 while nothing has. */
    long blocker[TRACE_PACKET];
    unsigned blocker_geom[TRACE_PACKET];
} trace_context;

void trace_context_init(trace_context *tc);

/* A user geometry with one primitive per leaf; set must outlive it. */
RTCGeometry bezier_geom_new(RTCDevice dev, const bezier_set *set);

#endif
