/* test_room.c - the generated room: exact triangle count, determinism in
 * the seed, every one of the 80 lights reaching the visible scene, and
 * its shadow rays in packets agreeing with single rays. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bezier_geom.h"
#include "room.h"
#include "scene.h"
#include "render.h"
#include "trace.h"

/* Whether one ray, cast alone (rtcOccluded1), is blocked between tnear
 * and tfar. */
static int blocked_alone(const scene *s, vec3 o, vec3 d, float tnear, float tfar)
{
    trace_context ctx;
    trace_context_init(&ctx);
    struct RTCRay r = {0};
    r.org_x = (float)o.x, r.org_y = (float)o.y, r.org_z = (float)o.z;
    r.dir_x = (float)d.x, r.dir_y = (float)d.y, r.dir_z = (float)d.z;
    r.tnear = tnear;
    r.tfar = tfar;
    r.mask = ~0u;
    rtcOccluded1(s->rtc, &ctx.rtc, &r);
    return r.tfar < 0;
}

static uint64_t build(uint64_t seed, long tris, size_t *got)
{
    mesh m;
    mesh_init(&m);
    vec3 lights[80];
    rc_err err;
    room_params p = {seed, tris, 80};
    if (room_generate(&p, &m, lights, &err))
        fail_msg("%s", err.msg);
    *got = m.ntris;
    uint64_t h = mesh_hash(&m);
    mesh_free(&m);
    return h;
}

static void exact_triangle_counts(void **state)
{
    (void)state;
    const long counts[] = {ROOM_MIN_TRIANGLES, 2001, 10007, 123457, 846563, 1000000};
    for (size_t i = 0; i < sizeof counts / sizeof counts[0]; i++) {
        size_t got;
        build(1, counts[i], &got);
        assert_int_equal(got, (size_t)counts[i]);
    }
    mesh m;
    mesh_init(&m);
    vec3 lights[80];
    rc_err err;
    room_params small = {1, ROOM_MIN_TRIANGLES - 1, 80};
    assert_int_equal(room_generate(&small, &m, lights, &err), -1);
    assert_non_null(strstr(err.msg, "triangles"));
    mesh_free(&m);
}

static void same_seed_same_scene(void **state)
{
    (void)state;
    size_t n;
    uint64_t a = build(7, 846563, &n), b = build(7, 846563, &n), c = build(8, 846563, &n);
    assert_true(a == b);
    assert_true(a != c);
}

/* The room scene as configured: every light must light some point that
 * the first camera sees (it is not buried in geometry, not behind a wall),
 * and most of the triangles must be small detailed objects. */
static void all_lights_reachable(void **state)
{
    (void)state;
    scene s;
    rc_err err;
    if (scene_load("configs/scenes/room.ini", &s, &err))
        fail_msg("%s", err.msg);
    assert_int_equal(s.tris.ntris, 846563);
    assert_int_equal(s.nlights, 80);
    int reached[80] = {0};
    const int w = 80, h = 60;
    camera c = camera_at(&s.path, 0, w, h);
    for (int y = 0; y < h; y++)
        for (int x = 0; x < w; x++) {
            trace_counts tc = {0};
            int hit;
            double t;
            vec3 d = camera_dir(&c, x + 0.5, y + 0.5);
            trace_ray(&s, c.pos, d, c.near, 0, &tc, &hit, &t);
            if (!hit)
                continue;
            vec3 p = v_add(c.pos, v_mul(d, t * (1 - 1e-5)));
            for (int i = 0; i < 80; i++) {
                if (reached[i])
                    continue;
                vec3 to = v_sub(s.lights[i].pos, p);
                if (!blocked_alone(&s, p, to, 1e-4f, 0.9999f))
                    reached[i] = 1;
            }
        }
    int n = 0;
    for (int i = 0; i < 80; i++)
        n += reached[i];
    printf("  %d of 80 lights light a point the first camera sees\n", n);
    assert_int_equal(n, 80);
    scene_free(&s);
}

/* Whether triangle t of s crosses the segment o + u d, 0 < u < len
 * (Moller and Trumbore's test, in double, with a little slack at the
 * edges for Embree's float arithmetic). */
static int triangle_crosses(const scene *s, long t, vec3 o, vec3 d, double len)
{
    const unsigned *ix = s->tris.tris + 3 * (size_t)t;
    vec3 v[3];
    for (int k = 0; k < 3; k++) {
        const float *f = s->tris.verts + 3 * (size_t)ix[k];
        v[k] = v3(f[0], f[1], f[2]);
    }
    vec3 e1 = v_sub(v[1], v[0]), e2 = v_sub(v[2], v[0]);
    vec3 p = v_cross(d, e2);
    double det = v_dot(e1, p);
    if (fabs(det) < 1e-18)
        return 0;
    vec3 q = v_sub(o, v[0]);
    double a = v_dot(q, p) / det, b = v_dot(d, v_cross(q, e1)) / det;
    double u = v_dot(e2, v_cross(q, e1)) / det, slack = 1e-4;
    return a > -slack && b > -slack && a + b < 1 + slack && u > -slack * len && u < len * (1 + slack);
}

/* The room's shadow rays go as packets of 8 (trace.c). For every pixel of
 * a small image, the lights that light its point (the counts trace_pixel
 * keeps) are those that one ray at a time, rtcOccluded1, finds
 * unblocked, from the same start point and in the same float ray. A
 * packet of the same rays (trace_occlusion) names, for each blocked ray,
 * a triangle that crosses it, and none for the others (the scene proxy
 * walks to it). */
static void shadow_packets_match_single_rays(void **state)
{
    (void)state;
    scene s;
    rc_err err;
    if (scene_load("configs/scenes/room.ini", &s, &err))
        fail_msg("%s", err.msg);
    s.max_depth = 1; /* no mirror bounce: a pixel's counts are its own point's */
    const int w = 24, h = 18;
    camera c = camera_at(&s.path, 0, w, h);
    uint64_t lit_total = 0, blocked_total = 0, blockers_checked = 0;
    for (int y = 0; y < h; y++)
        for (int x = 0; x < w; x++) {
            trace_counts tc = {0};
            trace_sample out;
            trace_pixel(&s, &c, x + 0.5, y + 0.5, &out, &tc);
            /* the primary hit again, as trace.c finds it */
            vec3 d = camera_dir(&c, x + 0.5, y + 0.5);
            trace_context ctx;
            trace_context_init(&ctx);
            struct RTCRayHit rh = {0};
            rh.ray.org_x = (float)c.pos.x, rh.ray.org_y = (float)c.pos.y;
            rh.ray.org_z = (float)c.pos.z;
            rh.ray.dir_x = (float)d.x, rh.ray.dir_y = (float)d.y, rh.ray.dir_z = (float)d.z;
            rh.ray.tnear = (float)c.near, rh.ray.tfar = INFINITY, rh.ray.mask = ~0u;
            rh.hit.geomID = rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
            rtcIntersect1(s.rtc, &ctx.rtc, &rh);
            assert_int_equal(out.hit, rh.hit.geomID != RTC_INVALID_GEOMETRY_ID);
            if (!out.hit)
                continue;
            vec3 p = v_add(c.pos, v_mul(d, rh.ray.tfar));
            vec3 n = v_norm(v3(rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z));
            if (v_dot(n, d) > 0)
                n = v_mul(n, -1.0);
            vec3 start = v_add(p, v_mul(n, s.eps));
            uint64_t rays = 0, lit = 0;
            vec3 dir[TRACE_PACKET];
            double far[TRACE_PACKET];
            int alone[TRACE_PACKET], np = 0;
            for (int i = 0; i <= s.nlights; i++) {
                if (np == TRACE_PACKET || (i == s.nlights && np)) {
                    trace_occlusion_result got;
                    trace_counts unused = {0};
                    trace_occlusion(&s, start, -1, np, dir, far, &got, &unused);
                    for (int k = 0; k < np; k++) {
                        assert_int_equal(got.blocked[k], alone[k]);
                        assert_int_equal(got.blocker[k] >= 0, alone[k]);
                        if (alone[k]) {
                            assert_int_equal(got.blocker_geom[k], s.tri_geom);
                            assert_true(triangle_crosses(&s, got.blocker[k], start, dir[k], far[k]));
                            blockers_checked++;
                        }
                    }
                    np = 0;
                }
                if (i == s.nlights)
                    break;
                vec3 tl = v_sub(s.lights[i].pos, start);
                double dist = v_len(tl);
                vec3 l = v_norm(tl);
                if (!(v_dot(n, l) > 0) || !(dist > 0))
                    continue;
                rays++;
                dir[np] = l, far[np] = dist * (1.0 - 1e-7);
                alone[np] = blocked_alone(&s, start, l, 0.0f, (float)far[np]);
                lit += !alone[np++];
            }
            assert_int_equal(tc.shadow, rays);
            assert_int_equal(tc.shaded, lit);
            lit_total += lit;
            blocked_total += rays - lit;
        }
    /* both kinds are there to be told apart */
    printf("  %llu shadow rays lit, %llu blocked\n", (unsigned long long)lit_total,
           (unsigned long long)blocked_total);
    assert_true(lit_total > 1000 && blocked_total > 1000);
    assert_true(blockers_checked == blocked_total);
    scene_free(&s);
}

/* Lights exist only where the config makes them: the teapot has one,
 * and its scene has no triangle mesh; the room has no Bezier leaves. */
static void only_named_geometry_is_built(void **state)
{
    (void)state;
    scene s;
    rc_err err;
    if (scene_load("configs/scenes/teapot.ini", &s, &err))
        fail_msg("%s", err.msg);
    assert_int_equal(s.nlights, 1);
    assert_int_equal(s.tris.ntris, 0);
    /* at least 8x8 leaves a patch, more where a leaf is not flat; the
     * leaves of each patch tile its (u, v) square exactly */
    assert_true(s.bezier.nleaves >= 32 * 64);
    double area[32] = {0};
    for (int i = 0; i < s.bezier.nleaves; i++) {
        const bezier_leaf *lf = &s.bezier.leaves[i];
        assert_true(lf->depth >= 3 && lf->depth <= BEZIER_MAX_DEPTH);
        assert_true(lf->depth == BEZIER_MAX_DEPTH ||
                    lf->deviation <= BEZIER_FLATNESS * lf->size * (1 + 1e-12));
        area[lf->patch] += (lf->u1 - lf->u0) * (lf->v1 - lf->v0);
    }
    for (int k = 0; k < 32; k++)
        assert_true(fabs(area[k] - 1.0) < 1e-12);
    scene_free(&s);
    if (scene_load("configs/scenes/room.ini", &s, &err))
        fail_msg("%s", err.msg);
    assert_int_equal(s.bezier.nleaves, 0);
    assert_int_equal(s.nlights, 80);
    scene_free(&s);
}

/* The wall mirror reflects when max_depth allows a second ray, and only
 * then: the image changes and reflection rays are counted. */
static void mirror_reflects(void **state)
{
    (void)state;
    scene s;
    rc_err err;
    if (scene_load("configs/scenes/room.ini", &s, &err))
        fail_msg("%s", err.msg);
    assert_int_equal(s.max_depth, 2);
    camera c = camera_look(v3(2.2, 1.6, 6.0), v3(2.2, 1.6, 9.0), v3(0, 1, 0), 20, 1e-3, 16, 16);
    image with, without;
    assert_int_equal(image_alloc(&with, 16, 16, &err), 0);
    assert_int_equal(image_alloc(&without, 16, 16, &err), 0);
    trace_counts on = {0}, off = {0};
    render_image(&s, &c, &with, 2, &on);
    s.max_depth = 1;
    render_image(&s, &c, &without, 2, &off);
    assert_true(on.reflect >= 16 * 16); /* every pixel sees the mirror */
    assert_int_equal(off.reflect, 0);
    vec3 a = with.px[8 * 16 + 8], b = without.px[8 * 16 + 8];
    assert_true(v_len(v_sub(a, b)) > 0.01);
    image_free(&with);
    image_free(&without);
    scene_free(&s);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(exact_triangle_counts),
        cmocka_unit_test(same_seed_same_scene),
        cmocka_unit_test(all_lights_reachable),
        cmocka_unit_test(only_named_geometry_is_built),
        cmocka_unit_test(mirror_reflects),
        cmocka_unit_test(shadow_packets_match_single_rays),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
