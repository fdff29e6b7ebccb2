/* test_display.c - display_tile: a hole filled from its neighbours, and
 * the work it is charged for, counted by a simulated vCPU as the code
 * does it (each pixel laid out, each hole with a neighbour mixed, each
 * row not skipped pushed). */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <cmocka.h>

#include <math.h>
#include <string.h>

#include "rcache.h"
#include "engine_config.h"

static scene sc;

static int setup(void **state)
{
    (void)state;
    rc_err err;
    return scene_load("configs/scenes/teapot.ini", &sc, &err) ? -1 : 0;
}

static int teardown(void **state)
{
    (void)state;
    scene_free(&sc);
    return 0;
}

/* What display_tile reads of the render cache's parameters; hole_keep 1
 * keeps a hole with no neighbour (nothing is sent for it). */
static rc_params display_params(int hole_keep)
{
    rc_params p = {.age_hidden_factor = 2, .trace_fraction = 0.5, .depth_threshold = 0.1,
                   .capacity_factor = 1.25, .display_batch = 1000, .seed = 3};
    p.hole_keep = hole_keep;
    return p;
}

/* A point of colour rgb in pixel q of tile t (a cleared tile's cloud). */
static void put_point(rc_tile *t, int q, const float rgb[3])
{
    rc_point *pt = &t->points[t->npoints];
    memset(pt, 0, sizeof *pt);
    memcpy(pt->rgb, rgb, sizeof pt->rgb);
    t->pix_point[q] = t->npoints++;
}

/* A hole with point-holding neighbours gets their 2/1-weighted average;
 * an isolated hole keeps its old colour (nothing is sent for it). */
static void hole_filling(void **state)
{
    (void)state;
    rc_shared sh;
    rc_params p = display_params(1);
    assert_int_equal(rc_shared_init(&sh, &sc, 3, 3, 3, &p), 0);
    rc_tile *t = &sh.tiles[0];
    rc_clear_tile(t);
    /* points at the left-middle (edge of the centre) and top-left corner */
    const float red[3] = {1, 0, 0}, blue[3] = {0, 0, 1};
    put_point(t, 3, red);
    put_point(t, 0, blue);
    display_buffer db;
    display_buffer_init(&db, sh.display_inbox, 1000);
    rc_display_tile(&sh, t, &db);
    /* the centre pixel (index 4): red weight 2, blue weight 1 */
    int found = 0, sent = db.count;
    for (int i = 0; i < db.count; i++)
        if (db.px[i].index == 4) {
            found = 1;
            assert_true(fabsf(db.px[i].rgb[0] - 2.0f / 3) < 1e-6f);
            assert_true(fabsf(db.px[i].rgb[2] - 1.0f / 3) < 1e-6f);
        }
    assert_true(found);
    /* the right column (2, 5, 8) touches only column 1, which holds no
     * point: those three keep their colour; the other six are sent */
    assert_int_equal(sent, 9 - 3);
    display_buffer_free(&db);
    rc_shared_free(&sh);
}

static void display_one_tile(int vcpu, void *arg)
{
    (void)vcpu;
    rc_shared *sh = arg;
    display_buffer db;
    display_buffer_init(&db, sh->display_inbox, 1000);
    rc_display_tile(sh, &sh->tiles[0], &db);
    display_buffer_free(&db);
}

/* A 6x6 tile with points at (0, 0) and (1, 0) only. Every one of its 36
 * pixels is laid out; the holes with a neighbour are (2, 0), (0, 1),
 * (1, 1) and (2, 1): 4 mixed; rows 2 to 5 have no point within a row of
 * them, so with hole_keep they are skipped and 2 rows of 6 pixels are
 * pushed, and without it all 36 (the holes in the hole colour). One
 * call. */
static void display_charged_for_what_it_does(void **state)
{
    (void)state;
    for (int keep = 0; keep < 2; keep++) {
        sim_memory_reset();
        rc_shared sh;
        rc_params p = display_params(keep);
        assert_int_equal(rc_shared_init(&sh, &sc, 6, 6, 6, &p), 0);
        rc_tile *t = &sh.tiles[0];
        rc_clear_tile(t);
        const float red[3] = {1, 0, 0};
        put_point(t, 0, red);
        put_point(t, 1, red);
        /* the engine's test machine, counting the render cache's ops */
        sim_config c = config(1, 1, 1.0);
        c.region_names = component_names, c.op_names = op_names;
        sim_machine *m = sim_simulated_new(&c);
        assert_non_null(m);
        assert_int_equal(sim_run(m, display_one_tile, &sh), 0);
        const uint64_t *n = sim_result_of(m)->per_vcpu[0].region_ops[C_DISPLAY_TILE];
        assert_int_equal(n[OP_PIXEL_PAD], 36);
        assert_int_equal(n[OP_PIXEL_FILTER], 4);
        assert_int_equal(n[OP_PIXEL_SEND], keep ? 12 : 36);
        assert_int_equal(n[OP_CALL + C_DISPLAY_TILE], 1);
        sim_free(m);
        rc_shared_free(&sh);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(hole_filling),
        cmocka_unit_test(display_charged_for_what_it_does),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
