/* test_rcache.c - the render cache components, driven one visit at a time
 * on the calling thread (no vCPUs, so the interface calls only count):
 * exact reprojection for a still camera, points crossing tile borders
 * without loss, the accounting of every point, and projection of points
 * that must never become a pixel index. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "rcache.h"
#include "rng.h"

static scene sc;

static int setup(void **state)
{
    (void)state;
    rc_err err;
    if (scene_load("configs/scenes/teapot.ini", &sc, &err)) {
        fprintf(stderr, "%s\n", err.msg);
        return -1;
    }
    return 0;
}

static int teardown(void **state)
{
    (void)state;
    scene_free(&sc);
    return 0;
}

static rc_params params(void)
{
    rc_params p = {0};
    p.age_hidden_factor = 2;
    p.trace_fraction = 0.5;
    p.depth_threshold = 0.1;
    p.capacity_factor = 1.25;
    p.hole_keep = 1;
    p.display_batch = 256;
    p.seed = 3;
    return p;
}

/* Publishes c as the display would; moving as the display's flag. */
static void set_camera(rc_shared *sh, const camera *c, int moving)
{
    camera_state st = {.cam = *c, .time = 0, .moving = moving};
    sim_board_write(sh->camera_board, &st);
}

/* Visits every tile once, in order. */
static void visit_all(rc_shared *sh, display_buffer *db)
{
    for (int i = 0; i < sh->ntiles; i++)
        rc_visit_tile(sh, &sh->tiles[i], db);
}

typedef struct {
    uint64_t traced, held, in_flight, evicted, sent, added;
} totals;

static totals count(rc_shared *sh)
{
    totals t = {0};
    for (int i = 0; i < sh->ntiles; i++) {
        rc_tile *tl = &sh->tiles[i];
        t.traced += tl->traced;
        t.held += (uint64_t)tl->npoints;
        t.in_flight += sim_mailbox_pending_bytes(tl->inbox) / sizeof(rc_point);
        for (int e = 0; e < EV_COUNT; e++)
            t.evicted += tl->evicted[e];
        t.sent += tl->sent;
        t.added += tl->added;
    }
    return t;
}

static void drain_display(rc_shared *sh)
{
    sim_msg *m = sim_take_all(sh->display_inbox);
    while (m) {
        sim_msg *n = m->next;
        sim_msg_free(m);
        m = n;
    }
}

/* With a camera that does not move, every held point projects into the
 * pixel it was traced for: inside its own tile, inside the middle half of
 * its pixel where the jitter put it. */
static void still_camera_reprojects_exactly(void **state)
{
    (void)state;
    rc_shared sh;
    rc_params p = params();
    assert_int_equal(rc_shared_init(&sh, &sc, 96, 64, 16, &p), 0);
    camera c = camera_at(&sc.path, 0, 96, 64);
    set_camera(&sh, &c, 0);
    display_buffer db;
    display_buffer_init(&db, sh.display_inbox, p.display_batch);
    for (int round = 0; round < 6; round++) {
        visit_all(&sh, &db);
        drain_display(&sh);
    }
    long checked = 0;
    for (int i = 0; i < sh.ntiles; i++) {
        rc_tile *t = &sh.tiles[i];
        assert_int_equal(t->sent, 0); /* nothing ever left its tile */
        for (int k = 0; k < t->npoints; k++) {
            double px, py, z;
            int why;
            assert_true(rc_project(&c, t->points[k].pos, &px, &py, &z, &why));
            assert_true(px >= t->x0 && px < t->x0 + t->w && py >= t->y0 && py < t->y0 + t->h);
            double fx = px - floor(px), fy = py - floor(py);
            assert_true(fx > 0.25 - 1e-3 && fx < 0.75 + 1e-3);
            assert_true(fy > 0.25 - 1e-3 && fy < 0.75 + 1e-3);
            checked++;
        }
    }
    assert_true(checked >= 96 * 64); /* every pixel has its point */
    totals tt = count(&sh);
    assert_int_equal(tt.traced, tt.held + tt.in_flight + tt.evicted);
    display_buffer_free(&db);
    rc_shared_free(&sh);
}

/* A camera step moves points across tile borders. Nothing is lost: after
 * every visit traced = held + in flight + evicted, and once the receiving
 * tiles have been visited no point is left in flight. */
static void points_cross_borders_without_loss(void **state)
{
    (void)state;
    rc_shared sh;
    rc_params p = params();
    assert_int_equal(rc_shared_init(&sh, &sc, 80, 80, 8, &p), 0);
    camera c = camera_at(&sc.path, 0, 80, 80);
    set_camera(&sh, &c, 0);
    display_buffer db;
    display_buffer_init(&db, sh.display_inbox, p.display_batch);
    for (int round = 0; round < 4; round++)
        visit_all(&sh, &db);
    totals before = count(&sh);
    assert_int_equal(before.sent, 0);
    /* turn the camera a little: the image shifts by a few pixels */
    camera moved = camera_look(c.pos, v_add(v_add(c.pos, c.fwd), v_mul(c.right, 0.04)),
                               sc.path.up, 35, c.near, 80, 80);
    for (int step = 0; step < 3; step++) {
        set_camera(&sh, &moved, 1);
        for (int i = 0; i < sh.ntiles; i++) {
            rc_visit_tile(&sh, &sh.tiles[i], &db);
            totals t = count(&sh);
            assert_int_equal(t.traced, t.held + t.in_flight + t.evicted);
        }
        moved = camera_look(moved.pos, v_add(v_add(moved.pos, moved.fwd), v_mul(moved.right, 0.04)),
                            sc.path.up, 35, c.near, 80, 80);
    }
    totals after = count(&sh);
    assert_true(after.sent > 1000);
    assert_int_equal(after.traced, before.traced); /* no tracing while moving */
    /* one more round with the camera still: everything in flight lands */
    set_camera(&sh, &moved, 0);
    for (int round = 0; round < 2; round++)
        visit_all(&sh, &db);
    totals end = count(&sh);
    assert_int_equal(end.in_flight, 0);
    assert_int_equal(end.sent, end.added);
    assert_int_equal(end.traced, end.held + end.evicted);
    drain_display(&sh);
    display_buffer_free(&db);
    rc_shared_free(&sh);
}

/* Points behind the camera, on its eye plane, at 1e30 or with NaN never
 * become a pixel index; they are dropped with a reason. */
static void hostile_points_never_index(void **state)
{
    (void)state;
    camera c = camera_look(v3(0, 0, 5), v3(0, 0, 0), v3(0, 1, 0), 60, 1e-4, 64, 64);
    struct {
        float pos[3];
        int ok, why;
    } cases[] = {
        {{0, 0, 10}, 0, EV_BEHIND},           /* behind */
        {{0.5f, 0.3f, 5}, 0, EV_BEHIND},      /* on the eye plane */
        {{1e30f, 0, 0}, 0, EV_OFFSCREEN},     /* far off to the side */
        {{0, 0, -1e30f}, 1, -1},              /* far ahead: the image centre */
        {{1e30f, 1e30f, -1e-30f}, 0, EV_OFFSCREEN},
        {{NAN, 0, 0}, 0, EV_BEHIND},
        {{0, INFINITY, 0}, 0, EV_BEHIND},
        {{0, 0, 0}, 1, -1},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        double px = -1, py = -1, z = -1;
        int why = -1;
        int ok = rc_project(&c, cases[i].pos, &px, &py, &z, &why);
        assert_int_equal(ok, cases[i].ok);
        if (ok) {
            assert_true(px >= 0 && px < 64 && py >= 0 && py < 64);
        } else {
            assert_int_equal(why, cases[i].why);
        }
    }
    /* the same points inside a tile's cloud, through project_points */
    rc_shared sh;
    rc_params p = params();
    assert_int_equal(rc_shared_init(&sh, &sc, 64, 64, 64, &p), 0);
    set_camera(&sh, &c, 0);
    rc_tile *t = &sh.tiles[0];
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        rc_point *pt = &t->points[t->npoints++];
        memset(pt, 0, sizeof *pt);
        memcpy(pt->pos, cases[i].pos, sizeof pt->pos);
    }
    t->traced = (uint64_t)t->npoints;
    rc_clear_tile(t);
    rc_project_points(&sh, t, &c);
    assert_int_equal(t->npoints, 2);
    assert_int_equal(t->evicted[EV_BEHIND], 4);
    assert_int_equal(t->evicted[EV_OFFSCREEN], 2);
    rc_shared_free(&sh);
}

/* project_points works four points at a time; its outcome for each point
 * must be rc_project's, bit for bit: 1,003 points (a short last block)
 * around the middle tile of a 40x24 image with 16x16 tiles (edge tiles
 * 8 wide), some behind the camera or off screen. Checked: the kept count,
 * every pixel's depth bits and point, each reason's evictions and the
 * points sent to each neighbour. */
static void projection_agrees_with_the_scalar_rule(void **state)
{
    (void)state;
    rc_shared sh;
    rc_params p = params();
    p.capacity_factor = 4; /* room for all N in one tile's cloud */
    assert_int_equal(rc_shared_init(&sh, &sc, 40, 24, 16, &p), 0);
    camera c = camera_look(v3(0, 0, 5), v3(0, 0, 0), v3(0, 1, 0), 60, 1e-4, 40, 24);
    rc_tile *t = &sh.tiles[1]; /* x 16..31, y 0..15 */
    rng r = {7};
    enum { N = 1003 };
    assert_true(t->cap >= N);
    float want_depth[16 * 16];
    int kept = 0, behind = 0, offscreen = 0, to[6] = {0};
    for (int q = 0; q < 16 * 16; q++)
        want_depth[q] = INFINITY;
    for (int i = 0; i < N; i++) {
        rc_point *pt = &t->points[t->npoints++];
        memset(pt, 0, sizeof *pt);
        pt->pos[0] = (float)rng_range(&r, -4, 4);
        pt->pos[1] = (float)rng_range(&r, -3, 3);
        pt->pos[2] = (float)rng_range(&r, -6, 6);
        double px, py, z;
        int why;
        if (!rc_project(&c, pt->pos, &px, &py, &z, &why)) {
            behind += why == EV_BEHIND;
            offscreen += why == EV_OFFSCREEN;
            continue;
        }
        int x = (int)px, y = (int)py;
        if (x >= 16 && x < 32 && y < 16) {
            int q = y * 16 + x - 16;
            want_depth[q] = (float)z < want_depth[q] ? (float)z : want_depth[q];
            kept++;
        } else {
            to[rc_tile_of(&sh, x, y)]++;
        }
    }
    rc_clear_tile(t);
    rc_project_points(&sh, t, &c);
    assert_int_equal(t->npoints, kept);
    assert_int_equal(t->evicted[EV_BEHIND], behind);
    assert_int_equal(t->evicted[EV_OFFSCREEN], offscreen);
    assert_true(kept > 50 && behind > 50 && offscreen > 50);
    for (int q = 0; q < 16 * 16; q++) {
        assert_memory_equal(&t->depth[q], &want_depth[q], sizeof(float));
        int k = t->pix_point[q];
        assert_int_equal(k >= 0, want_depth[q] < INFINITY);
        if (k >= 0) {
            double px, py, z;
            int why;
            assert_true(rc_project(&c, t->points[k].pos, &px, &py, &z, &why));
            assert_int_equal((int)py * 16 + (int)px - 16, q);
            assert_true((float)z == want_depth[q]);
            assert_int_equal(t->points[k].hidden, 0);
        }
    }
    for (int d = 0; d < sh.ntiles; d++) {
        int got = 0;
        for (sim_msg *m = sim_take_all(sh.tiles[d].inbox), *next; m; m = next) {
            next = m->next;
            got += (int)(m->bytes / sizeof(rc_point));
            sim_msg_free(m);
        }
        assert_int_equal(got, to[d]);
    }
    rc_shared_free(&sh);
}

/* Puts a point into t's cloud at distance dist along the ray through
 * image position (px, py); returns it. */
static rc_point *add_point(rc_tile *t, const camera *c, double px, double py, double dist)
{
    rc_point *pt = &t->points[t->npoints++];
    memset(pt, 0, sizeof *pt);
    vec3 at = v_add(c->pos, v_mul(camera_dir(c, px, py), dist));
    pt->pos[0] = (float)at.x, pt->pos[1] = (float)at.y, pt->pos[2] = (float)at.z;
    return pt;
}

/* Ageing as Walter et al. (2002): each visit adds 128 x new points /
 * capacity, the fraction carried; a point that lost its pixel's z-test
 * ages twice as fast; at 255 it is evicted. A 4x4 tile holds 21 points;
 * with 7 new points a visit the step is 128 * 256 * 7 / 21 = 10922/256
 * of an age: whole steps 42, 43, 42, 43, 43, 42 (fractions 170, 84, 254,
 * 168, 82, 252 carried). Two points in one pixel, the far one hidden
 * from the first visit on: the near one is 42, 85, 127, 170, 213 and goes
 * at the sixth visit; the far one 42, 128, 212 and goes at the fourth.
 * With age_hidden_factor 3 the far one is 42, 171 and goes at the third
 * (171 + 3 x 42 = 297). */
static void points_age_out(void **state)
{
    (void)state;
    for (int factor = 2; factor <= 3; factor++) {
        rc_shared sh;
        rc_params p = params();
        p.age_hidden_factor = factor;
        assert_int_equal(rc_shared_init(&sh, &sc, 4, 4, 4, &p), 0);
        camera c = camera_at(&sc.path, 0, 4, 4);
        rc_tile *t = &sh.tiles[0];
        assert_int_equal(t->cap, 21);
        add_point(t, &c, 2.5, 2.5, 1.0); /* near first, far second */
        add_point(t, &c, 2.5, 2.5, 2.0);
        t->new_points = 7;
        const int near_age[] = {42, 85, 127, 170, 213};
        const int far_age[] = {42, factor == 2 ? 128 : 171, 212};
        const int far_visits = factor == 2 ? 3 : 2;
        for (int v = 0; v < 6; v++) {
            rc_clear_tile(t);
            rc_project_points(&sh, t, &c);
            int want = (v < far_visits) + (v < 5);
            assert_int_equal(t->npoints, want);
            for (int k = 0; k < t->npoints; k++) {
                int is_far = t->points[k].hidden;
                /* the z-test: the near point holds the pixel, the far one lost */
                assert_int_equal(t->pix_point[2 * 4 + 2] == k, !is_far);
                assert_int_equal(t->points[k].age, is_far ? far_age[v] : near_age[v]);
            }
        }
        assert_int_equal(t->evicted[EV_AGE], 2);
        assert_int_equal(t->age_frac, 252);
        rc_shared_free(&sh);
    }
}

/* No new points, no ageing: while the camera moves nothing is traced,
 * and a cache that gets nothing new keeps what it has (Walter et al.'s
 * increment is proportional to the new points). */
static void no_new_points_no_ageing(void **state)
{
    (void)state;
    rc_shared sh;
    rc_params p = params();
    assert_int_equal(rc_shared_init(&sh, &sc, 4, 4, 4, &p), 0);
    camera c = camera_at(&sc.path, 0, 4, 4);
    rc_tile *t = &sh.tiles[0];
    add_point(t, &c, 1.5, 1.5, 1.0)->age = 100;
    for (int v = 0; v < 1000; v++) {
        rc_clear_tile(t);
        rc_project_points(&sh, t, &c);
    }
    assert_int_equal(t->npoints, 1);
    assert_int_equal(t->points[0].age, 100);
    rc_shared_free(&sh);
}

/* A point is fresh while the camera that traced it is the one that
 * projects it (its ray went through its pixel); a projection by any other
 * camera ends that. Five points: a block of four and a last one alone,
 * which projection handles apart. Their ages and other flags stay. */
static void fresh_until_the_camera_moves(void **state)
{
    (void)state;
    rc_shared sh;
    rc_params p = params();
    assert_int_equal(rc_shared_init(&sh, &sc, 4, 4, 4, &p), 0);
    camera c = camera_at(&sc.path, 0, 4, 4), moved = c;
    moved.near *= 1.0001; /* another camera, the same pixels */
    assert_false(camera_equal(&c, &moved));
    rc_tile *t = &sh.tiles[0];
    for (int k = 0; k < 5; k++)
        add_point(t, &c, 0.5 + k % 4, 0.5 + k / 4, 1.0)->age = (uint8_t)(10 + k);
    rc_clear_tile(t);
    rc_project_points(&sh, t, &c); /* the tile's first camera */
    for (int k = 0; k < 5; k++)
        t->points[k].fresh = 1; /* as if traced just now */
    const camera *cams[] = {&c, &c, &moved, &c};
    const int fresh_after[] = {1, 1, 0, 0};
    for (int v = 0; v < 4; v++) {
        rc_clear_tile(t);
        rc_project_points(&sh, t, cams[v]);
        assert_int_equal(t->npoints, 5);
        for (int k = 0; k < 5; k++) {
            assert_int_equal(t->points[k].fresh, fresh_after[v]);
            assert_int_equal(t->points[k].age, 10 + k); /* nothing new: no ageing */
            assert_int_equal(t->points[k].hidden, 0);
            assert_int_equal(t->points[k].dead, 0);
        }
    }
    rc_shared_free(&sh);
}

/* The display's and the depth test's 3x3 windows, the plain way: every
 * neighbour inside the tile, in the order dy = -1..1, dx = -1..1. */
static int reference_hole(const rc_tile *t, int x, int y, float rgb[3])
{
    static const double weight[3][3] = {{1, 2, 1}, {2, 0, 2}, {1, 2, 1}};
    double sum[3] = {0, 0, 0}, wsum = 0;
    for (int dy = -1; dy <= 1; dy++)
        for (int dx = -1; dx <= 1; dx++) {
            int xx = x + dx, yy = y + dy;
            if ((dx || dy) && xx >= 0 && xx < t->w && yy >= 0 && yy < t->h &&
                t->pix_point[yy * t->w + xx] >= 0) {
                const float *c = t->points[t->pix_point[yy * t->w + xx]].rgb;
                for (int k = 0; k < 3; k++)
                    sum[k] += c[k] * weight[dy + 1][dx + 1];
                wsum += weight[dy + 1][dx + 1];
            }
        }
    for (int k = 0; k < 3; k++)
        rgb[k] = (float)(sum[k] * (1.0 / wsum));
    return wsum > 0;
}

static float reference_nearest(const rc_tile *t, int x, int y)
{
    float m = t->depth[y * t->w + x];
    for (int dy = -1; dy <= 1; dy++)
        for (int dx = -1; dx <= 1; dx++) {
            int xx = x + dx, yy = y + dy;
            if (xx >= 0 && xx < t->w && yy >= 0 && yy < t->h && t->depth[yy * t->w + xx] < m)
                m = t->depth[yy * t->w + xx];
        }
    return m;
}

/* Random clouds with empty regions on tiles of many shapes (1 x 1, a row,
 * widths that are and are not multiples of 4, the usual 32 x 32): every
 * pixel the display sends, and every cull of the depth test, bit for bit
 * as the plain windows give them. Points sit on every pixel of a random
 * rectangle and on scattered pixels, so holes are inside empty regions,
 * at their edges and among points. */
static void windows_match_the_plain_loops(void **state)
{
    (void)state;
    static const int shapes[][2] = {{1, 1}, {1, 7}, {7, 1}, {2, 2}, {3, 5}, {4, 4},
                                    {5, 9}, {8, 3}, {9, 9}, {13, 6}, {32, 32}};
    rng r = {99};
    for (size_t s = 0; s < sizeof shapes / sizeof shapes[0]; s++)
        for (int round = 0; round < 20; round++) {
            int w = shapes[s][0], h = shapes[s][1];
            rc_shared sh;
            rc_params p = params();
            p.hole_keep = round % 2;
            p.hole_color = v3(0.25, 0.5, 0.75);
            assert_int_equal(rc_shared_init(&sh, &sc, w, h, w > h ? w : h, &p), 0);
            rc_tile *t = &sh.tiles[0];
            rc_clear_tile(t);
            int x0 = (int)(rng_uniform(&r) * w), x1 = x0 + (int)(rng_uniform(&r) * (w - x0));
            int y0 = (int)(rng_uniform(&r) * h), y1 = y0 + (int)(rng_uniform(&r) * (h - y0));
            double scatter = round < 10 ? 0.1 : 0.5;
            for (int y = 0; y < h; y++)
                for (int x = 0; x < w; x++) {
                    int inside = x >= x0 && x <= x1 && y >= y0 && y <= y1 && round % 4 != 3;
                    if (!inside && rng_uniform(&r) >= scatter)
                        continue;
                    rc_point *pt = &t->points[t->npoints];
                    memset(pt, 0, sizeof *pt);
                    for (int k = 0; k < 3; k++)
                        pt->rgb[k] = (float)rng_uniform(&r);
                    pt->age = (uint8_t)(rng_uniform(&r) * 50);
                    pt->fresh = rng_uniform(&r) < 0.2;
                    t->depth[y * w + x] = (float)(1 + 9 * rng_uniform(&r));
                    t->pix_point[y * w + x] = t->npoints++;
                }
            display_buffer db;
            display_buffer_init(&db, sh.display_inbox, w * h + 1);
            rc_display_tile(&sh, t, &db);
            int sent = 0;
            for (int y = 0; y < h; y++)
                for (int x = 0; x < w; x++) {
                    int idx = t->pix_point[y * w + x];
                    float want[3];
                    if (idx >= 0)
                        memcpy(want, t->points[idx].rgb, sizeof want);
                    else if (!reference_hole(t, x, y, want)) {
                        if (p.hole_keep)
                            continue;
                        want[0] = 0.25f, want[1] = 0.5f, want[2] = 0.75f;
                    }
                    assert_true(sent < db.count);
                    assert_int_equal(db.px[sent].index, (uint32_t)(y * w + x));
                    assert_memory_equal(db.px[sent].rgb, want, sizeof want);
                    sent++;
                }
            assert_int_equal(sent, db.count);
            display_buffer_free(&db);
            /* the depth test: which points go, and every priority */
            int gone[32 * 32], prio[32 * 32];
            float thr = (float)(1.0 + p.depth_threshold);
            for (int q = 0; q < w * h; q++) {
                int idx = t->pix_point[q];
                gone[q] = idx >= 0 && !t->points[idx].fresh &&
                          t->depth[q] > reference_nearest(t, q % w, q / w) * thr;
                prio[q] = idx < 0 || gone[q] ? 255 : t->points[idx].age;
            }
            uint64_t culled = t->evicted[EV_OCCLUDED];
            int expect_culled = 0;
            rc_depth_test(&sh, t);
            for (int q = 0; q < w * h; q++) {
                expect_culled += gone[q];
                assert_int_equal(t->priority[q], prio[q]);
                if (gone[q])
                    assert_int_equal(t->pix_point[q], -1);
            }
            assert_int_equal(t->evicted[EV_OCCLUDED] - culled, (uint64_t)expect_culled);
            rc_shared_free(&sh);
        }
}

/* The longest wait by hand: tile 0 visited at 0.1, 0.15, 0.5 and 0.55 s
 * (its longest gap 0.15 -> 0.5), tile 1 at 0.3 alone (0.3 from the start,
 * then 0.4 to the end at 0.7), tile 2 never (the whole run, 0.7). */
static void longest_wait_by_hand(void **state)
{
    (void)state;
    rc_tile t[3];
    memset(t, 0, sizeof t);
    const double at0[] = {0.1, 0.15, 0.5, 0.55};
    for (int k = 0; k < 4; k++) {
        rc_tile_visit_begins(&t[0], at0[k]);
        t[0].visits++;
    }
    assert_true(fabs(rc_tiles_longest_wait(t, 1, 0.7) - 0.35) < 1e-12);
    rc_tile_visit_begins(&t[1], 0.3);
    t[1].visits++;
    assert_true(fabs(rc_tiles_longest_wait(t, 2, 0.7) - 0.4) < 1e-12);
    assert_true(fabs(rc_tiles_longest_wait(t, 2, 0.9) - 0.6) < 1e-12); /* a later end */
    assert_true(fabs(rc_tiles_longest_wait(t, 3, 0.7) - 0.7) < 1e-12);
    /* no tile visited: 0, not the run's length */
    assert_true(rc_tiles_longest_wait(&t[2], 1, 0.7) == 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(still_camera_reprojects_exactly),
        cmocka_unit_test(longest_wait_by_hand),
        cmocka_unit_test(points_cross_borders_without_loss),
        cmocka_unit_test(hostile_points_never_index),
        cmocka_unit_test(projection_agrees_with_the_scalar_rule),
        cmocka_unit_test(points_age_out),
        cmocka_unit_test(no_new_points_no_ageing),
        cmocka_unit_test(fresh_until_the_camera_moves),
        cmocka_unit_test(windows_match_the_plain_loops),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
