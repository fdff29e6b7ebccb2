/* test_extremes.c - numerical extremes end to end: each case is a whole
 * `rcsim run` (trace, reproject, fill, display, rates, frames written as
 * PNG, the database), and afterwards no number in the database may be
 * NULL, which is what NaN or infinity would have become. The sanitizer
 * builds run the same cases, so an undefined float-to-int conversion or an
 * overflow anywhere on the way fails them too. Cases: a camera flying
 * through the teapot, a half turn in one frame, a path that never moves,
 * the teapot scaled by 1e-6 and by 1e6, 1x1 tiles at 16x16 with 1 and 63
 * renderers, and the room with all 80 lights above its ceiling. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <cmocka.h>

#include <limits.h>
#include <math.h>
#include <sqlite3.h>
#include <sys/wait.h>
#include <unistd.h>

#include "dbq.h"
#include "helpers.h"

static char machine32[PATH_MAX], machine64[PATH_MAX];

static const char *rcsim(void)
{
    const char *p = getenv("RCSIM");
    return p ? p : "build/rcsim";
}

static int setup(void **state)
{
    (void)state;
    if (!realpath("configs/machines/origin3800-32.ini", machine32) ||
        !realpath("configs/machines/origin3800-64.ini", machine64))
        return -1;
    return 0;
}

/* The teapot with the given [scene] extra lines and camera keys. */
static void teapot_scene(const char *name, const char *scene_extra, const char *keys,
                         char *path, size_t n)
{
    char text[2048];
    snprintf(text, sizeof text,
             "[scene]\nname = teapot\n%s\n[bezier]\n"
             "patch_file = /usr/share/doc/povray/examples/advanced/teapot/teapot.inc\n"
             "patch_count = 32\nmaterial = teapot\n"
             "[material teapot]\ndiffuse = 0.75 0.32 0.18\nspecular = 0.6 0.6 0.6\n"
             "shininess = 60\n[light key]\nposition = 6 -8 10\ncolor = 1 1 1\n"
             "[camera]\nup = 0 0 1\n%s",
             scene_extra, keys);
    snprintf(path, n, "%s", write_text(name, text));
}

/* Runs the config made of scene, machine and run lines, with its frames
 * written as PNG, and checks the database it wrote. */
static void run_case(const char *name, const char *scene, const char *machine,
                     const char *run_lines)
{
    char text[4 * PATH_MAX], cfg_name[80], db[PATH_MAX], frames[PATH_MAX], cmd[4 * PATH_MAX];
    snprintf(text, sizeof text,
             "[run]\nscene = %s\nmachine = %s\n%s\n[display]\nframe_interval = 0.1\n", scene,
             machine, run_lines);
    snprintf(cfg_name, sizeof cfg_name, "run-%s.ini", name);
    char cfg[PATH_MAX];
    snprintf(cfg, sizeof cfg, "%s", write_text(cfg_name, text));
    snprintf(db, sizeof db, "%s/%s.db", test_dir(), name);
    snprintf(frames, sizeof frames, "%s/%s-frames", test_dir(), name);
    unlink(db);
    snprintf(cmd, sizeof cmd, "%s run %s --db %s --frames-dir %s > %s/%s.out 2>&1", rcsim(),
             cfg, db, frames, test_dir(), name);
    int st = system(cmd);
    if (!WIFEXITED(st) || WEXITSTATUS(st) != 0) {
        char out[PATH_MAX];
        snprintf(out, sizeof out, "%s/%s.out", test_dir(), name);
        char *said = read_all(out);
        fail_msg("case %s: rcsim run failed:\n%s", name, said ? said : "");
    }
    sqlite3 *h;
    assert_int_equal(sqlite3_open_v2(db, &h, SQLITE_OPEN_READONLY, NULL), SQLITE_OK);
    assert_int_equal(dbq_long(h, "SELECT count(*) FROM runs"), 1);
    long nulls = dbq_long(h, "SELECT count(*) FROM runs WHERE virtual_seconds IS NULL OR "
                          "samples_per_s IS NULL OR points_per_s IS NULL OR display_fps IS NULL "
                          "OR load_imbalance IS NULL OR longest_tile_wait IS NULL OR duration IS NULL")
               + dbq_long(h, "SELECT count(*) FROM components WHERE virtual_seconds IS NULL OR "
                          "events_per_s_per_proc IS NULL OR events IS NULL")
               + dbq_long(h, "SELECT count(*) FROM frames WHERE virtual_time IS NULL OR rmse IS "
                          "NULL OR psnr IS NULL")
               + dbq_long(h, "SELECT count(*) FROM vcpus WHERE busy_seconds IS NULL");
    if (nulls)
        fail_msg("case %s: %ld numbers were not finite", name, nulls);
    assert_true(dbq_long(h, "SELECT count(*) FROM frames") >= 2);
    assert_true(dbq_long(h, "SELECT count(*) FROM components") > 0);
    /* every recorded frame was written as a PNG */
    char png[PATH_MAX + 32];
    snprintf(png, sizeof png, "%s/frame_0000_t000.000.png", frames);
    if (access(png, R_OK) != 0)
        fail_msg("case %s: no %s", name, png);
    sqlite3_close(h);
}

static const char *small = "method = parallel_rc\nvcpus = 4\nsize = 32\ntile_size = 8\n";

static void camera_through_geometry(void **state)
{
    (void)state;
    char scene[PATH_MAX];
    /* along the x axis straight through the body at z = 1.2 */
    teapot_scene("through.ini", "",
                 "key0 = 0.0  6.0 0 1.2  0 0 1.2  40\nkey1 = 0.1  6.0 0 1.2  0 0 1.2  40\n"
                 "key2 = 0.5  -6.0 0 1.2  -12 0 1.2  40\n",
                 scene, sizeof scene);
    char lines[512];
    snprintf(lines, sizeof lines, "%sduration = 0.6", small);
    run_case("through", scene, machine32, lines);
    run_case("through-frameless", scene, machine32,
             "method = frameless\nvcpus = 4\nsize = 32\ntile_size = 8\nduration = 0.6");
    run_case("through-serial", scene, machine32,
             "method = serial_rc\nvcpus = 3\nsize = 32\ntile_size = 8\nduration = 0.6");
}

static void half_turn_in_one_frame(void **state)
{
    (void)state;
    char scene[PATH_MAX];
    /* the look-at point jumps to the far side of the eye in 1/30 s: half
     * way, it passes through the eye */
    teapot_scene("halfturn.ini", "",
                 "key0 = 0.0  7 -5 4.5  0.2 0 1.4  35\nkey1 = 0.1  7 -5 4.5  0.2 0 1.4  35\n"
                 "key2 = 0.1333  7 -5 4.5  13.8 -10 7.6  35\n",
                 scene, sizeof scene);
    char lines[512];
    snprintf(lines, sizeof lines, "%sduration = 0.4", small);
    run_case("halfturn", scene, machine32, lines);
}

static void path_that_never_moves(void **state)
{
    (void)state;
    char scene[PATH_MAX], lines[512];
    snprintf(lines, sizeof lines, "%sduration = 0.3", small);
    teapot_scene("onekey.ini", "", "key0 = 0.0  7 -5 4.5  0.2 0 1.4  35\n", scene,
                 sizeof scene);
    run_case("onekey", scene, machine32, lines);
    teapot_scene("samekeys.ini", "",
                 "key0 = 0.0  7 -5 4.5  0.2 0 1.4  35\nkey1 = 0.2  7 -5 4.5  0.2 0 1.4  35\n",
                 scene, sizeof scene);
    run_case("samekeys", scene, machine32, lines);
}

/* The PSNR of every frame of a case's run. */
static int psnr_series(const char *name, double *out, int max)
{
    char db[PATH_MAX];
    snprintf(db, sizeof db, "%s/%s.db", test_dir(), name);
    sqlite3 *h;
    assert_int_equal(sqlite3_open_v2(db, &h, SQLITE_OPEN_READONLY, NULL), SQLITE_OK);
    sqlite3_stmt *st;
    assert_int_equal(sqlite3_prepare_v2(h, "SELECT psnr FROM frames ORDER BY frame", -1, &st,
                                        NULL),
                     SQLITE_OK);
    int n = 0;
    while (n < max && sqlite3_step(st) == SQLITE_ROW)
        out[n++] = sqlite3_column_double(st, 0);
    sqlite3_finalize(st);
    sqlite3_close(h);
    return n;
}

/* Pixels of a case's last frame (frame k) that show the teapot. */
static long lit_in_frame(const char *name, int k)
{
    char png[PATH_MAX + 64];
    snprintf(png, sizeof png, "%s/%s-frames/frame_%04d_t%07.3f.png", test_dir(), name, k,
             0.1 * k);
    int w, h;
    unsigned char *rgb = png_rgb(png, &w, &h);
    if (!rgb)
        fail_msg("cannot read %s", png);
    /* the teapot scene's background 0.08 0.09 0.12, in 8-bit sRGB-free levels */
    const unsigned char bg[3] = {rgb[0], rgb[1], rgb[2]}; /* a corner shows the sky */
    long n = lit_count(rgb, w, h, bg);
    free(rgb);
    return n;
}

/* A scene scaled by 1e-6 or 1e6 (geometry, lights, camera) looks the same
 * as at scale 1: the same PSNR series frame by frame, and as many pixels
 * of the teapot. An unscaled camera would see nothing of a tiny teapot,
 * and blank frames score 100 dB against a blank reference: the lit count
 * catches that. */
static void scaled_scenes(void **state)
{
    (void)state;
    const char *keys = "key0 = 0.0  7 -5 4.5  0.2 0 1.4  35\nkey1 = 0.2  7 -5 4.5  0.2 0 1.4  35\n"
                       "key2 = 0.5  8.4 1 4  0.2 0 1.4  35\n";
    char scene[PATH_MAX], lines[512];
    snprintf(lines, sizeof lines, "%sduration = 0.5", small);
    teapot_scene("unit.ini", "", keys, scene, sizeof scene);
    run_case("unit", scene, machine32, lines);
    teapot_scene("tiny.ini", "scale = 1e-6", keys, scene, sizeof scene);
    run_case("tiny", scene, machine32, lines);
    teapot_scene("huge.ini", "scale = 1e6", keys, scene, sizeof scene);
    run_case("huge", scene, machine32, lines);
    double one[16], other[16];
    int n = psnr_series("unit", one, 16);
    long lit = lit_in_frame("unit", n - 1);
    printf("  scale 1: %d frames, %ld of 1024 pixels lit\n", n, lit);
    assert_true(n >= 4 && lit > 100);
    const char *names[] = {"tiny", "huge"};
    for (int c = 0; c < 2; c++) {
        assert_int_equal(psnr_series(names[c], other, 16), n);
        long l = lit_in_frame(names[c], n - 1);
        printf("  %s: last frame %.2f dB (scale 1: %.2f), %ld pixels lit\n", names[c],
               other[n - 1], one[n - 1], l);
        for (int i = 0; i < n; i++)
            if (fabs(other[i] - one[i]) > 1.0)
                fail_msg("%s: frame %d at %.2f dB, %.2f dB at scale 1", names[c], i, other[i],
                         one[i]);
        /* within 5%: Newton's iterations differ a little with the scale,
         * and so does when each pixel was traced (423 and 414 lit were
         * seen); a view of nothing lights none */
        assert_true(labs(l - lit) <= lit / 20);
    }
}

static void one_pixel_tiles(void **state)
{
    (void)state;
    char scene[PATH_MAX];
    teapot_scene("pixels.ini", "",
                 "key0 = 0.0  7 -5 4.5  0.2 0 1.4  35\nkey1 = 0.1  7 -5 4.5  0.2 0 1.4  35\n"
                 "key2 = 0.4  8.4 1 4  0.2 0 1.4  35\n",
                 scene, sizeof scene);
    /* still until 0.1 s, then turning: both kinds of visit */
    run_case("pixels-1", scene, machine32,
             "method = parallel_rc\nvcpus = 1\nsize = 16\ntile_size = 1\nduration = 0.15");
    /* the sanitizer passes: fewer renderers and pixels, the same visits */
    run_case("pixels-63", scene, machine64,
             SAN_SMALL("method = parallel_rc\nvcpus = 63\nsize = 16\ntile_size = 1\nduration = 0.12",
                       "method = parallel_rc\nvcpus = 15\nsize = 10\ntile_size = 1\nduration = 0.12"));
}

static void room_lit_from_behind_walls(void **state)
{
    (void)state;
    char text[16384];
    /* the room's own materials, a small triangle budget, and every light
     * moved 1 m up: above the ceiling slab (3.2 m to 3.4 m) */
    char *room = read_all("configs/scenes/room.ini");
    assert_non_null(room);
    char *tri = strstr(room, "triangles = 846563");
    assert_non_null(tri);
    memcpy(tri, "triangles =   20000", 19);
    char *lights = strstr(room, "lights = 80");
    assert_non_null(lights);
    snprintf(text, sizeof text, "%.*slight_offset = 0 1 0\n%s", (int)(lights - room), room,
             lights);
    free(room);
    char *full = malloc(strlen(text) + 1);
    strcpy(full, text);
    char scene[PATH_MAX];
    snprintf(scene, sizeof scene, "%s", write_text("dark-room.ini", full));
    free(full);
    run_case("dark-room", scene, machine32,
             "method = parallel_rc\nvcpus = 4\nsize = 32\ntile_size = 8\nduration = 0.3");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(camera_through_geometry),
        cmocka_unit_test(half_turn_in_one_frame),
        cmocka_unit_test(path_that_never_moves),
        cmocka_unit_test(scaled_scenes),
        cmocka_unit_test(one_pixel_tiles),
        cmocka_unit_test(room_lit_from_behind_walls),
    };
    return cmocka_run_group_tests(tests, setup, NULL);
}
