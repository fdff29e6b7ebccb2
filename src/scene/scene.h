/* scene.h - a scene as its config file describes it: geometry in an Embree
 * BVH, materials, point lights and a camera path.
 *
 * Only what the config names is built: a [bezier] section makes Bezier
 * leaves, a [room] section makes the generated room; lights exist only if
 * a [light NAME] section or the room makes them. */
#ifndef RC_SCENE_H
#define RC_SCENE_H

#include <embree3/rtcore.h>
#include <stdint.h>

#include "bezier.h"
#include "camera.h"
#include "err.h"
#include "keydoc.h"
#include "mesh.h"

#define SCENE_MAX_MATERIALS 32

typedef struct {
    char name[32];
    vec3 diffuse, specular;
    double shininess; /* Phong exponent */
    double reflect;   /* mirror weight in [0,1] */
} material;

typedef struct {
    vec3 pos, color;
} point_light;

/* The scene proxy's levels above its leaf nodes, at most (scene_proxy.c). */
#define SCENE_PROXY_MAX_LEVELS 64

typedef struct {
    char name[64];
    RTCDevice dev;
    RTCScene rtc;

    bezier_set bezier; /* nleaves == 0 when the scene has no patches */
    unsigned bezier_geom;
    int bezier_material;
    int patch_count;

    mesh tris; /* ntris == 0 when the scene has no triangles */
    unsigned tri_geom;
    int role_material[16]; /* room material role -> index in materials */

    material materials[SCENE_MAX_MATERIALS];
    int nmaterials;
    point_light *lights;
    int nlights;

    camera_path path;
    vec3 background;
    double ambient;
    int max_depth; /* rays per path: 1 = no reflection */

    vec3 lo, hi;   /* bounds of all geometry */
    double eps;    /* offset against self-intersection, from the bounds */
    uint64_t hash; /* identity of the generated triangles (0 without) */

    /* A stand-in for the scene's memory, so that the machine model sees
     * ray tracing's accesses (scene_proxy.c). NULL outside simulated runs. */
    unsigned char *proxy;
    uint64_t proxy_prims;           /* primitives: Bezier leaves, then triangles */
    uint64_t proxy_record_bytes;    /* where the BVH nodes start */
    int proxy_levels; /* inner levels above the leaf nodes, at most the maximum */
    /* first node of each level, root first; then the leaves */
    uint64_t proxy_level_start[SCENE_PROXY_MAX_LEVELS + 2];
    /* per light: the proxy index of the primitive nearest it, -1 none */
    long *proxy_light_target;
} scene;

int scene_load(const char *path, scene *s, rc_err *err);

/* The file other than itself that the scene config at path names (the
 * patch file of [bezier], resolved as scene_load resolves it) into out, or
 * "" when it names none. For the run's identity: every file a run reads
 * is in its config hash. */
int scene_input_file(const char *path, char *out, int outsz, rc_err *err);
void scene_free(scene *s);
/* Every key of a scene file as rcsim keys prints it, into out (at most
 * max); returns how many there are. */
int scene_key_docs(key_doc *out, int max);

/* Allocates the proxy through sim_alloc (call after sim_memory_reset) and
 * frees it; trace.c reports a ray's accesses to it. */
int scene_proxy_attach(scene *s);
void scene_proxy_detach(scene *s);
/* The accesses of one ray that hit primitive prim of geometry geom (or
 * missed: prim < 0): the BVH nodes on the way down and the primitive. */
void scene_proxy_touch(const scene *s, unsigned geom, long prim);
/* The accesses of n shadow rays traversed together (one ray, or a
 * packet): ray k toward light[k] was stopped by primitive prim[k] of
 * geom[k], or reached its light (prim[k] < 0). */
void scene_proxy_touch_shadows(const scene *s, const int *light, const unsigned *geom,
                               const long *prim, int n);

#endif
