/* scene_keys.c - every key of a scene file, one row each: the loader
 * (scene.c) reads a key by its row, and rcsim keys prints the rows. */
#include "scene_keys.h"

#include <assert.h>
#include <string.h>

#include "room.h"
#include "scene.h"

static const double up_default[3] = {0, 1, 0};

#define ROW(sec_, key_, kind_, req, def_, lo_, hi_, unit_, about_)                                 \
    {                                                                                              \
        .section = sec_, .key = key_, .kind = kind_, .required = req, .def = def_, .lo = lo_,      \
        .hi = hi_, .unit = unit_, .about = about_                                                  \
    }

static const key_doc scene_keys[] = {
    ROW("scene", "name", KD_TEXT, 1, 0, 0, 0, "", "the scene's name in tables and figures"),
    ROW("scene", "background", KD_VEC3, 0, 0, 0, 100, "RGB", "what a ray that hits nothing sees"),
    ROW("scene", "ambient", KD_REAL, 0, 0.05, 0, 1, "", "the ambient term of every material"),
    ROW("scene", "max_depth", KD_INT, 0, 1, 1, 16, "rays",
        "rays in one path: 1, no mirror ray; 2, one bounce"),
    ROW("scene", "scale", KD_REAL, 0, 1, 1e-9, 1e9, "x",
        "geometry, lights and camera scaled by it"),
    ROW("material NAME", "diffuse", KD_VEC3, 1, 0, 0, 1, "RGB", "the diffuse colour"),
    ROW("material NAME", "specular", KD_VEC3, 0, 0, 0, 1, "RGB", "the specular colour (Phong)"),
    ROW("material NAME", "shininess", KD_REAL, 0, 20, 1, 10000, "", "the Phong exponent"),
    ROW("material NAME", "reflect", KD_REAL, 0, 0, 0, 1, "",
        "the share of a mirror ray's colour (the room's mirror)"),
    ROW("light NAME", "position", KD_VEC3, 1, 0, -SCENE_COORD_MAX, SCENE_COORD_MAX, "",
        "a point light's place"),
    ROW("light NAME", "color", KD_VEC3, 1, 0, 0, 100, "RGB", "its colour"),
    {.section = "camera",
     .key = "up",
     .kind = KD_VEC3,
     .lo = -1e6,
     .hi = 1e6,
     .def3 = up_default,
     .unit = "",
     .about = "the camera's up direction, for every keyframe"},
    ROW("camera", "near", KD_REAL, 0, 1e-4, 1e-12, 1e12, "",
        "points nearer the eye plane are behind the camera"),
    ROW("camera", "keyN", KD_KEYFRAME, 1, 0, 0, 180, "s, position, look-at, degrees",
        "keyframes key0, key1, ... at increasing times; the camera eases between them "
        "(smoothstep), still at each"),
    ROW("bezier", "patch_file", KD_PATH, 1, 0, 0, 0, "",
        "bicubic Bezier patches: POV-Ray bicubic_patch blocks or a .bpt file (Debian's "
        "povray-examples has the Utah teapot)"),
    ROW("bezier", "patch_count", KD_INT, 1, 0, 1, 1000000, "patches",
        "how many the file must hold (the teapot: 32)"),
    ROW("bezier", "subdivision_depth", KD_INT, 0, 3, 0, 8, "levels",
        "each patch split into at least 2^d x 2^d leaves, and further until flat (Martin et al. "
        "2000)"),
    ROW("bezier", "material", KD_TEXT, 1, 0, 0, 0, "", "the [material NAME] of the patches"),
    ROW("room", "seed", KD_INT, 0, 1, 0, 2147483647.0, "", "the generated room's seed"),
    ROW("room", "triangles", KD_INT, 0, 846563, ROOM_MIN_TRIANGLES, ROOM_MAX_TRIANGLES, "triangles",
        "the seed's room: 846,563 primitives, met exactly"),
    ROW("room", "lights", KD_INT, 0, 80, 1, ROOM_MAX_LIGHTS, "lights",
        "point lights, 16 a fixture; the seed's room: 80, approximating area lights"),
    ROW("room", "light_color", KD_VEC3, 1, 0, 0, 100, "RGB", "each light's colour"),
    ROW("room", "light_offset", KD_VEC3, 0, 0, -1e6, 1e6, "m",
        "every light moved by it from its fixture"),
};
#define N_SCENE_KEYS (sizeof scene_keys / sizeof scene_keys[0])

int scene_key_docs(key_doc *out, int max)
{
    for (size_t i = 0; i < N_SCENE_KEYS && (int)i < max; i++)
        out[i] = scene_keys[i];
    return (int)N_SCENE_KEYS;
}

/* sec's row of key: by name, or a named section by its row's prefix. */
static const key_doc *row_of(const char *sec, const char *key, int kind)
{
    for (size_t i = 0; i < N_SCENE_KEYS; i++) {
        const key_doc *k = &scene_keys[i];
        const char *name = strstr(k->section, " NAME");
        size_t n = name ? (size_t)(name - k->section) + 1 : strlen(k->section) + 1;
        if (strcmp(k->key, key) == 0 &&
            (name ? strncmp(k->section, sec, n) == 0 : strcmp(k->section, sec) == 0)) {
            assert(k->kind == kind);
            return k;
        }
    }
    assert(!"not a scene key");
    return NULL;
}

const key_doc *skey_keyframe_row(const char *sec, const char *key)
{
    return row_of(sec, key, KD_KEYFRAME);
}

int skey_long(cfg_file *cf, const char *sec, const char *key, long *out, rc_err *err)
{
    const key_doc *k = row_of(sec, key, KD_INT);
    return cfg_long(cf, sec, key, k->required, (long)k->def, (long)k->lo, (long)k->hi, out, err);
}

int skey_double(cfg_file *cf, const char *sec, const char *key, double *out, rc_err *err)
{
    const key_doc *k = row_of(sec, key, KD_REAL);
    return cfg_double(cf, sec, key, k->required, k->def, k->lo, k->hi, out, err);
}

int skey_vec3(cfg_file *cf, const char *sec, const char *key, vec3 *out, rc_err *err)
{
    const key_doc *k = row_of(sec, key, KD_VEC3);
    vec3 def = k->def3 ? v3(k->def3[0], k->def3[1], k->def3[2]) : v3(k->def, k->def, k->def);
    return cfg_vec3(cf, sec, key, k->required, def, k->lo, k->hi, out, err);
}

int skey_string(cfg_file *cf, const char *sec, const char *key, const char **out, rc_err *err)
{
    const key_doc *k = row_of(sec, key, KD_TEXT);
    return cfg_string(cf, sec, key, k->required, NULL, out, err);
}

int skey_path(cfg_file *cf, const char *sec, const char *key, char *out, int outsz, rc_err *err)
{
    const key_doc *k = row_of(sec, key, KD_PATH);
    return cfg_path(cf, sec, key, k->required, out, outsz, err);
}
