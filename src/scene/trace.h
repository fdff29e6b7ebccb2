/* trace.h - Whitted-style ray tracing of a scene: primary rays, hard shadows
 * to every point light, Phong specular and optional mirror reflection.
 *
 * Every ray cast is counted, so that later the cost model can charge the
 * work by counts (primary rays, shadow rays, Newton iterations). */
#ifndef RC_TRACE_H
#define RC_TRACE_H

#include <stdint.h>

#include "bezier_geom.h"
#include "camera.h"
#include "scene.h"

typedef struct {
    uint64_t primary;  /* camera rays */
    uint64_t shadow;   /* occlusion rays toward lights */
    uint64_t reflect;  /* mirror rays */
    uint64_t shaded;   /* light contributions evaluated */
    uint64_t newton;   /* Newton iterations in Bezier leaves */
    uint64_t leaf_tests;   /* Bezier leaf boxes a ray reached (a guess each) */
    uint64_t primary_hits; /* camera rays that hit a surface */
    uint64_t patch_hits;   /* rays of any kind that found a Bezier surface */
    uint64_t newton_max;   /* most Newton iterations one ray took */
} trace_counts;

/* Adds b's counts to a (newton_max: the larger). */
void trace_counts_add(trace_counts *a, const trace_counts *b);

/* What one primary ray found: enough for the render cache to store a
 * point (position, colour) and for the depth test (distance). */
typedef struct {
    int hit;
    double t;  /* distance along the unit primary direction */
    vec3 pos;  /* hit point, world space */
    vec3 color;
} trace_sample;

void trace_pixel(const scene *s, const camera *c, double px, double py, trace_sample *out,
                 trace_counts *counts);

/* What shadow rays found: ray k was blocked, by primitive blocker[k] of
 * geometry blocker_geom[k] (-1: it reached its end). */
typedef struct {
    int blocked[TRACE_PACKET];
    long blocker[TRACE_PACKET];
    unsigned blocker_geom[TRACE_PACKET];
} trace_occlusion_result;

/* Shadow rays from o along unit dir[k] to distance tfar[k], k < n <=
 * TRACE_PACKET, starting on Bezier leaf from_leaf (-1: none), which they
 * do not test; counted into counts. */
void trace_occlusion(const scene *s, vec3 o, long from_leaf, int n, const vec3 *dir,
                     const double *tfar, trace_occlusion_result *out, trace_counts *counts);

/* Radiance along o + t d, t > tnear; d need not be unit. */
vec3 trace_ray(const scene *s, vec3 o, vec3 d, double tnear, int depth, trace_counts *counts,
               int *hit, double *t_hit);

#endif
