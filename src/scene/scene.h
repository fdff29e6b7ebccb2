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

/* The scene proxy's tree depth, at most (scene_proxy.c). */
#define SCENE_PROXY_MAX_DEPTH 64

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
    uint64_t proxy_record_bytes;    /* where the BVH nodes start */
    /* The tree, host memory, built at the first attach and kept until
     * scene_free: per inner node (depth first, its line the i-th after
     * the records) two children, a node's index or -1 - a primitive, and
     * their two boxes of 6 floats. */
    int64_t *proxy_child;
    float *proxy_box;
    int64_t proxy_root; /* a node, or -1 - the one primitive */
    uint64_t proxy_nodes;
    int proxy_depth; /* inner nodes on the longest path */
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

/* Allocates the proxy through sim_alloc (call after sim_memory_reset),
 * building its tree at the first call, and releases it; trace.c reports a
 * ray's accesses to it. scene_proxy_free frees the tree (scene_free
 * calls it). */
int scene_proxy_attach(scene *s);
void scene_proxy_detach(scene *s);
void scene_proxy_free(scene *s);
/* The accesses of the ray o + t d, tnear < t < tfar (its hit, or
 * INFINITY for a miss): the BVH's nodes and primitives it enters. */
void scene_proxy_touch(const scene *s, vec3 o, vec3 d, double tnear, double tfar);
/* The accesses of n shadow rays from o traversed together (one ray, or a
 * packet): ray k along dir[k] to tfar[k], stopped by primitive prim[k]
 * of geom[k], or reaching its light (prim[k] < 0). */
void scene_proxy_touch_shadows(const scene *s, vec3 o, const vec3 *dir, const double *tfar,
                               const unsigned *geom, const long *prim, int n);

#endif
