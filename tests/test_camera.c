/* test_camera.c - camera paths: holds are still, motion is smooth and
 * continuous, and the pixel mapping is where it should be. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <cmocka.h>

#include "camera.h"

static camera_path two_holds(void)
{
    camera_path p = {0};
    p.up = v3(0, 1, 0);
    p.near = 1e-3;
    camera_key k0 = {0, v3(0, 0, 5), v3(0, 0, 0), 40};
    camera_key k2 = {3, v3(5, 0, 5), v3(0, 0, 0), 60};
    p.keys[0] = k0;
    p.keys[1] = k0, p.keys[1].time = 1;
    p.keys[2] = k2;
    p.keys[3] = k2, p.keys[3].time = 4;
    p.nkeys = 4;
    return p;
}

static void holds_are_still_and_motion_moves(void **state)
{
    (void)state;
    camera_path p = two_holds();
    assert_false(camera_moving(&p, 0.5));
    assert_true(camera_moving(&p, 1.5));
    assert_true(camera_moving(&p, 2.9));
    assert_false(camera_moving(&p, 3.5));
    assert_false(camera_moving(&p, 10)); /* past the end */
    camera a = camera_at(&p, 0.2, 64, 64), b = camera_at(&p, 0.9, 64, 64);
    assert_true(a.pos.x == b.pos.x && a.pos.z == b.pos.z);
    camera e = camera_at(&p, 3.0, 64, 64);
    assert_true(fabs(e.pos.x - 5) < 1e-12);
    assert_true(fabs(e.tan_half - tan(30 * M_PI / 180)) < 1e-12);
}

/* Eased motion: position is continuous and its speed goes to zero at the
 * keyframes, so there are no jumps for the render cache to see. */
static void motion_is_smooth(void **state)
{
    (void)state;
    camera_path p = two_holds();
    double prev = camera_at(&p, 1.0, 8, 8).pos.x, maxstep = 0;
    for (int i = 1; i <= 2000; i++) {
        double t = 1.0 + 2.0 * i / 2000;
        double x = camera_at(&p, t, 8, 8).pos.x;
        assert_true(x >= prev - 1e-12); /* monotone along the segment */
        maxstep = fmax(maxstep, x - prev);
        prev = x;
    }
    assert_true(maxstep < 5.0 * 1.5 / 2000 * 1.01); /* peak speed of smoothstep: 1.5x mean */
    double near_start = camera_at(&p, 1.001, 8, 8).pos.x;
    assert_true(near_start < 1e-4); /* eases in */
}

static void pixel_mapping(void **state)
{
    (void)state;
    camera c = camera_look(v3(0, 0, 5), v3(0, 0, 0), v3(0, 1, 0), 90, 1e-3, 200, 100);
    vec3 mid = camera_dir(&c, 100, 50);
    assert_true(fabs(mid.z + 1) < 1e-12);
    vec3 top = camera_dir(&c, 100, 0); /* top edge: 45 degrees up */
    assert_true(fabs(top.y - sqrt(0.5)) < 1e-12);
    vec3 left = camera_dir(&c, 0, 50); /* aspect 2: tan = 2 to the left */
    assert_true(left.x < 0 && fabs(left.x / left.z - 2) < 1e-12);
    /* looking straight along up still gives an orthonormal basis */
    camera d = camera_look(v3(0, 5, 0), v3(0, 0, 0), v3(0, 1, 0), 60, 1e-3, 8, 8);
    assert_true(fabs(v_len(d.right) - 1) < 1e-12 && fabs(v_dot(d.right, d.fwd)) < 1e-12);
}

/* Regression: a half turn between two keys put the interpolated look-at
 * point on the eye half way, and the view direction became the zero
 * vector; every ray of that frame had no direction. */
static void half_turn_keeps_a_direction(void **state)
{
    (void)state;
    camera_path p = {0};
    p.up = v3(0, 0, 1);
    p.near = 1e-4;
    p.nkeys = 2;
    p.keys[0] = (camera_key){0, v3(0, 0, 1), v3(1, 0, 1), 40};
    p.keys[1] = (camera_key){1, v3(0, 0, 1), v3(-1, 0, 1), 40};
    for (int i = 0; i <= 100; i++) {
        camera c = camera_at(&p, i / 100.0, 16, 16);
        assert_true(fabs(v_len(c.fwd) - 1) < 1e-12);
        assert_true(fabs(v_len(c.right) - 1) < 1e-12);
        vec3 d = camera_dir(&c, 8, 8);
        assert_true(v_finite(d) && fabs(v_len(d) - 1) < 1e-12);
    }
    /* exactly half way the nearer key's direction is kept (the second) */
    camera mid = camera_at(&p, 0.5, 16, 16);
    assert_true(mid.fwd.x < -0.99);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(holds_are_still_and_motion_moves),
        cmocka_unit_test(motion_is_smooth),
        cmocka_unit_test(pixel_mapping),
        cmocka_unit_test(half_turn_keeps_a_direction),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
