/* scene.c - scene configs read into Embree scenes.
 *
 * Every key is validated here; an error names the config file, line,
 * section and key. Geometry errors from the patch file name that file. */
#include "scene.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bezier_geom.h"
#include "config.h"
#include "grow.h"
#include "patch_io.h"
#include "room.h"
#include "scene_keys.h"

#define COORD_MAX SCENE_COORD_MAX

static int load_material(cfg_file *cf, const char *sec, material *m, rc_err *err)
{
    snprintf(m->name, sizeof m->name, "%s", sec + strlen("material "));
    if (skey_vec3(cf, sec, "diffuse", &m->diffuse, err) ||
        skey_vec3(cf, sec, "specular", &m->specular, err) ||
        skey_double(cf, sec, "shininess", &m->shininess, err) ||
        skey_double(cf, sec, "reflect", &m->reflect, err))
        return -1;
    return 0;
}

static int load_materials(cfg_file *cf, scene *s, rc_err *err)
{
    int cur = 0;
    const char *sec;
    while ((sec = cfg_next_section(cf, "material ", &cur))) {
        if (s->nmaterials == SCENE_MAX_MATERIALS)
            return rc_fail(err, "%s: more than %d materials", cf->path, SCENE_MAX_MATERIALS);
        if (load_material(cf, sec, &s->materials[s->nmaterials], err))
            return -1;
        s->nmaterials++;
    }
    return 0;
}

static int find_material(const scene *s, const char *name)
{
    for (int i = 0; i < s->nmaterials; i++)
        if (strcmp(s->materials[i].name, name) == 0)
            return i;
    return -1;
}

/* The material a geometry section names, as an index. */
static int material_key(cfg_file *cf, const char *sec, const scene *s, int *out, rc_err *err)
{
    const char *name;
    if (skey_string(cf, sec, "material", &name, err))
        return -1;
    *out = find_material(s, name);
    if (*out < 0)
        return cfg_bad(cf, cfg_peek(cf, sec, "material"), err,
                       "no [material %s] section in this file", name);
    return 0;
}

static int load_bezier(cfg_file *cf, scene *s, double scale, rc_err *err)
{
    char path[CFG_PATH_MAX];
    long expect, depth;
    if (skey_path(cf, "bezier", "patch_file", path, sizeof path, err) ||
        skey_long(cf, "bezier", "patch_count", &expect, err) ||
        skey_long(cf, "bezier", "subdivision_depth", &depth, err) ||
        material_key(cf, "bezier", s, &s->bezier_material, err))
        return -1;
    bezier_patch *patches = NULL; /* set by patch_load (initialised for the */
    int n = 0;                    /* optimising link, which cannot tell) */
    if (patch_load(path, &patches, &n, err))
        return -1;
    int rc = 0;
    for (int k = 0; k < n && !rc; k++)
        for (int i = 0; i < 16 && !rc; i++) {
            vec3 p = patches[k].p[i / 4][i % 4];
            if (fabs(p.x) > COORD_MAX || fabs(p.y) > COORD_MAX || fabs(p.z) > COORD_MAX)
                rc = rc_fail(err, "%s: patch %d has a coordinate beyond %g", path, k + 1,
                             COORD_MAX);
        }
    if (!rc && n != expect)
        rc = cfg_bad(cf, cfg_peek(cf, "bezier", "patch_count"), err,
                     "the patch file %s holds %d patches", path, n);
    for (int k = 0; k < n && !rc; k++)
        for (int i = 0; i < 16; i++)
            patches[k].p[i / 4][i % 4] = v_mul(patches[k].p[i / 4][i % 4], scale);
    if (!rc)
        rc = bezier_build(patches, n, (int)depth, &s->bezier, err);
    free(patches);
    s->patch_count = n;
    return rc;
}

static int add_light(scene *s, vec3 pos, vec3 color, rc_err *err)
{
    size_t room = (size_t)s->nlights; /* at least: the array grows here alone */
    point_light *l = rc_grow(s->lights, sizeof *l, (size_t)s->nlights + 1, &room, 4);
    if (!l)
        return rc_fail(err, "out of memory for lights");
    s->lights = l;
    s->lights[s->nlights].pos = pos;
    s->lights[s->nlights].color = color;
    s->nlights++;
    return 0;
}

static int load_room(cfg_file *cf, scene *s, double scale, rc_err *err)
{
    long seed, tris, nlights;
    vec3 color, offset;
    if (skey_long(cf, "room", "seed", &seed, err) ||
        skey_long(cf, "room", "triangles", &tris, err) ||
        skey_long(cf, "room", "lights", &nlights, err) ||
        skey_vec3(cf, "room", "light_color", &color, err) ||
        skey_vec3(cf, "room", "light_offset", &offset, err))
        return -1;
    for (int r = 0; r < RM_COUNT; r++) {
        char sec[64];
        snprintf(sec, sizeof sec, "material %s", room_material_names[r]);
        s->role_material[r] = find_material(s, room_material_names[r]);
        if (s->role_material[r] < 0)
            return rc_fail(err, "%s: [room] needs a [%s] section", cf->path, sec);
    }
    vec3 *pos = malloc((size_t)nlights * sizeof *pos);
    if (!pos)
        return rc_fail(err, "out of memory for lights");
    room_params rp = {(uint64_t)seed, tris, (int)nlights};
    int rc = room_generate(&rp, &s->tris, pos, err);
    for (size_t i = 0; !rc && i < 3 * s->tris.nverts; i++)
        s->tris.verts[i] = (float)(s->tris.verts[i] * scale);
    for (int i = 0; i < nlights && !rc; i++)
        rc = add_light(s, v_mul(v_add(pos[i], offset), scale), color, err);
    free(pos);
    s->hash = rc ? 0 : mesh_hash(&s->tris);
    return rc;
}

static int load_lights(cfg_file *cf, scene *s, rc_err *err)
{
    int cur = 0;
    const char *sec;
    while ((sec = cfg_next_section(cf, "light ", &cur))) {
        vec3 pos, color;
        if (skey_vec3(cf, sec, "position", &pos, err) || skey_vec3(cf, sec, "color", &color, err) ||
            add_light(s, pos, color, err))
            return -1;
    }
    return 0;
}

/* keyN = time  px py pz  lx ly lz  fov */
static int parse_key(cfg_file *cf, const cfg_entry *e, camera_key *k, rc_err *err)
{
    double v[8];
    const char *p = e->value;
    for (int i = 0; i < 8; i++) {
        char *end;
        v[i] = strtod(p, &end);
        if (end == p || !isfinite(v[i]) || fabs(v[i]) > COORD_MAX)
            return cfg_bad(cf, e, err, "expected 8 finite numbers: time px py pz lx ly lz fov");
        p = end;
    }
    while (*p == ' ' || *p == '\t')
        p++;
    if (*p)
        return cfg_bad(cf, e, err, "expected exactly 8 numbers: time px py pz lx ly lz fov");
    k->time = v[0];
    k->pos = v3(v[1], v[2], v[3]);
    k->look = v3(v[4], v[5], v[6]);
    k->fov = v[7];
    if (k->time < 0)
        return cfg_bad(cf, e, err, "time must be >= 0 seconds");
    const key_doc *row = skey_keyframe_row("camera", "keyN");
    if (!(k->fov > row->lo && k->fov < row->hi))
        return cfg_bad(cf, e, err, "field of view %g out of range (allowed: (%g, %g) degrees)",
                       k->fov, row->lo, row->hi);
    if (v_len(v_sub(k->look, k->pos)) == 0)
        return cfg_bad(cf, e, err, "look-at point equals the camera position");
    return 0;
}

static int load_camera(cfg_file *cf, scene *s, rc_err *err)
{
    camera_path *p = &s->path;
    if (skey_vec3(cf, "camera", "up", &p->up, err) ||
        skey_double(cf, "camera", "near", &p->near, err))
        return -1;
    if (v_len(p->up) == 0)
        return cfg_bad_key(cf, "camera", "up", err, "up vector has zero length");
    p->nkeys = 0;
    for (int i = 0; i < CAMERA_MAX_KEYS; i++) {
        char key[16];
        snprintf(key, sizeof key, "key%d", i);
        const cfg_entry *e = cfg_peek(cf, "camera", key);
        if (!e)
            break;
        ((cfg_entry *)e)->used = 1;
        camera_key *k = &p->keys[p->nkeys];
        if (parse_key(cf, e, k, err))
            return -1;
        if (p->nkeys > 0 && !(k->time > p->keys[p->nkeys - 1].time))
            return cfg_bad(cf, e, err, "keyframe times must increase");
        p->nkeys++;
    }
    /* what the loop left: a key past the limit, or one after a gap */
    for (int i = 0; i < cf->count; i++) {
        const cfg_entry *e = &cf->entries[i];
        int n, used = 0;
        if (e->used || strcmp(e->section, "camera") != 0 ||
            sscanf(e->key, "key%d%n", &n, &used) != 1 || e->key[used] != '\0')
            continue;
        if (n >= CAMERA_MAX_KEYS)
            return cfg_bad(cf, e, err, "at most %d keyframes (key0 to key%d)", CAMERA_MAX_KEYS,
                           CAMERA_MAX_KEYS - 1);
        return cfg_bad(cf, e, err, "key%d is missing: keyframes are numbered from key0 without "
                                   "gaps",
                       p->nkeys);
    }
    if (p->nkeys == 0)
        return rc_fail(err, "%s: [camera] key0: missing (a camera path needs at least one "
                       "keyframe 'key0 = time px py pz lx ly lz fov')", cf->path);
    return 0;
}

static void device_error(void *user, enum RTCError code, const char *str)
{
    (void)user;
    fprintf(stderr, "rcsim: embree error %d: %s\n", (int)code, str ? str : "");
}

static void add_bounds(scene *s, vec3 lo, vec3 hi, int *first)
{
    s->lo = *first ? lo : v_min(s->lo, lo);
    s->hi = *first ? hi : v_max(s->hi, hi);
    *first = 0;
}

static int build_bvh(scene *s, rc_err *err)
{
    s->dev = rtcNewDevice(NULL);
    if (!s->dev)
        return rc_fail(err, "cannot create an Embree device");
    rtcSetDeviceErrorFunction(s->dev, device_error, NULL);
    s->rtc = rtcNewScene(s->dev);
    /* the context filter: trace.c learns a shadow ray's occluder from it */
    rtcSetSceneFlags(s->rtc, RTC_SCENE_FLAG_ROBUST | RTC_SCENE_FLAG_CONTEXT_FILTER_FUNCTION);
    int first = 1;
    if (s->bezier.nleaves) {
        RTCGeometry g = bezier_geom_new(s->dev, &s->bezier);
        s->bezier_geom = rtcAttachGeometry(s->rtc, g);
        rtcReleaseGeometry(g);
        for (int i = 0; i < s->bezier.nleaves; i++)
            add_bounds(s, s->bezier.leaves[i].lo, s->bezier.leaves[i].hi, &first);
    }
    if (s->tris.ntris) {
        RTCGeometry g = rtcNewGeometry(s->dev, RTC_GEOMETRY_TYPE_TRIANGLE);
        rtcSetSharedGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                   s->tris.verts, 0, 3 * sizeof(float), s->tris.nverts);
        rtcSetSharedGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, s->tris.tris,
                                   0, 3 * sizeof(unsigned), s->tris.ntris);
        rtcCommitGeometry(g);
        s->tri_geom = rtcAttachGeometry(s->rtc, g);
        rtcReleaseGeometry(g);
        for (size_t i = 0; i < s->tris.nverts; i++) {
            const float *v = s->tris.verts + 3 * i;
            vec3 p = v3(v[0], v[1], v[2]);
            add_bounds(s, p, p, &first);
        }
    }
    rtcCommitScene(s->rtc);
    if (rtcGetDeviceError(s->dev) != RTC_ERROR_NONE)
        return rc_fail(err, "Embree failed to build the scene");
    /* Self-intersection offset: relative to the scene's size, so that a
     * scene scaled by 1e-6 or 1e6 behaves the same. */
    s->eps = 1e-6 * v_len(v_sub(s->hi, s->lo));
    if (!(s->eps > 0))
        s->eps = 1e-9;
    return 0;
}

/* [scene] scale multiplies every length in the file: geometry (done as it
 * loads), the file's own lights, the camera path and the near distance.
 * It exists to check that nothing in the pipeline assumes a size. */
static void scale_lights_and_camera(scene *s, double scale, int nfile_lights)
{
    for (int i = 0; i < nfile_lights; i++)
        s->lights[i].pos = v_mul(s->lights[i].pos, scale);
    for (int i = 0; i < s->path.nkeys; i++) {
        s->path.keys[i].pos = v_mul(s->path.keys[i].pos, scale);
        s->path.keys[i].look = v_mul(s->path.keys[i].look, scale);
    }
    s->path.near *= scale;
}

static int load_all(cfg_file *cf, scene *s, rc_err *err)
{
    const char *name;
    long depth;
    if (skey_string(cf, "scene", "name", &name, err) ||
        skey_vec3(cf, "scene", "background", &s->background, err) ||
        skey_double(cf, "scene", "ambient", &s->ambient, err) ||
        skey_long(cf, "scene", "max_depth", &depth, err))
        return -1;
    snprintf(s->name, sizeof s->name, "%s", name);
    s->max_depth = (int)depth;
    double scale;
    if (skey_double(cf, "scene", "scale", &scale, err) ||
        load_materials(cf, s, err) || load_camera(cf, s, err) || load_lights(cf, s, err))
        return -1;
    int nfile_lights = s->nlights; /* the room's come scaled already */
    int has_bezier = cfg_peek(cf, "bezier", "patch_file") || cfg_peek(cf, "bezier", "patch_count");
    int has_room = cfg_next_section(cf, "room", &(int){0}) != NULL;
    if (!has_bezier && !has_room)
        return rc_fail(err, "%s: no geometry: add a [bezier] or a [room] section", cf->path);
    if (has_bezier && load_bezier(cf, s, scale, err))
        return -1;
    if (has_room && load_room(cf, s, scale, err))
        return -1;
    scale_lights_and_camera(s, scale, nfile_lights);
    if (cfg_check_unused(cf, err))
        return -1;
    return build_bvh(s, err);
}

int scene_input_file(const char *path, char *out, int outsz, rc_err *err)
{
    cfg_file cf;
    out[0] = '\0';
    if (cfg_load(path, &cf, err))
        return -1;
    int rc = cfg_peek(&cf, "bezier", "patch_file")
                 ? skey_path(&cf, "bezier", "patch_file", out, outsz, err)
                 : 0;
    cfg_free(&cf);
    return rc;
}

int scene_load(const char *path, scene *s, rc_err *err)
{
    memset(s, 0, sizeof *s);
    mesh_init(&s->tris);
    cfg_file cf;
    if (cfg_load(path, &cf, err))
        return -1;
    int rc = load_all(&cf, s, err);
    cfg_free(&cf);
    if (rc)
        scene_free(s);
    return rc;
}

void scene_free(scene *s)
{
    if (s->rtc)
        rtcReleaseScene(s->rtc);
    if (s->dev)
        rtcReleaseDevice(s->dev);
    bezier_free(&s->bezier);
    mesh_free(&s->tris);
    free(s->lights);
    scene_proxy_free(s);
    memset(s, 0, sizeof *s);
}
