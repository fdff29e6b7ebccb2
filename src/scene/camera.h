/* camera.h - pinhole cameras and scripted camera paths.
 *
 * A path is a list of keyframes (time, position, look-at, field of view)
 * with a shared up vector. Between keyframes the camera eases in and out
 * (smoothstep), so it is still exactly at each keyframe and moves smoothly
 * between; two equal keyframes in a row make a hold, where the camera is
 * still. The render cache needs both kinds of span. */
#ifndef RC_CAMERA_H
#define RC_CAMERA_H

#include "vec.h"

#define CAMERA_MAX_KEYS 64

typedef struct {
    double time; /* seconds */
    vec3 pos, look;
    double fov; /* vertical field of view, degrees, in (0,180) */
} camera_key;

typedef struct {
    camera_key keys[CAMERA_MAX_KEYS];
    int nkeys;
    vec3 up;
    double near; /* smallest ray distance, scene units */
} camera_path;

typedef struct {
    vec3 pos, fwd, right, up; /* orthonormal basis */
    double tan_half;          /* tan(fov / 2) */
    double near;
    int width, height;
} camera;

/* A camera at pos looking at look; fov in degrees, (0,180). */
camera camera_look(vec3 pos, vec3 look, vec3 up, double fov, double near, int width,
                   int height);

/* The path begun t0 seconds in: every key t0 earlier, so that time 0 of
 * the copy shows what time t0 of p does (a run that starts mid-path). */
camera_path camera_path_from(const camera_path *p, double t0);

/* The camera at time t (clamped to the path's span). */
camera camera_at(const camera_path *path, double t, int width, int height);

/* 1 when a and b are the same camera (every field equal). */
int camera_equal(const camera *a, const camera *b);

/* 1 when the camera is moving at time t: strictly inside a segment whose
 * two keyframes differ. */
int camera_moving(const camera_path *path, double t);

/* Unit direction through image position (px, py), pixel units, origin at
 * the top left corner; the centre of pixel (x, y) is (x + 0.5, y + 0.5). */
vec3 camera_dir(const camera *c, double px, double py);

#endif
