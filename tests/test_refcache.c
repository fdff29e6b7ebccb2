/* test_refcache.c - reference images kept on disk: an image comes back
 * whole, only for its own scene and camera, never when its file is
 * damaged; and runs that read kept images record the same frame errors as
 * runs that trace them. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <cmocka.h>

#include <dirent.h>
#include <sys/stat.h>
#include <limits.h>
#include <stdlib.h>

#include "helpers.h"
#include "record.h"
#include "refcache.h"

static char refs[PATH_MAX];

static int count_refs(char *first, size_t n)
{
    DIR *d = opendir(refs);
    int count = 0;
    struct dirent *e;
    while (d && (e = readdir(d)))
        if (strncmp(e->d_name, "ref-", 4) == 0) {
            if (count++ == 0 && first)
                snprintf(first, n, "%s/%s", refs, e->d_name);
        }
    if (d)
        closedir(d);
    return count;
}

static void fill(image *im, double seed)
{
    for (int p = 0; p < im->width * im->height; p++)
        im->px[p] = v3(seed + p, seed * p, 1.0 / (p + seed));
}

/* A run of the given scene, as a config file loads it (its patch file
 * resolved). */
static void run_of(const char *scene_path, const char *name, run_config *rc)
{
    char machine[PATH_MAX], text[3 * PATH_MAX];
    assert_non_null(scene_path);
    assert_non_null(realpath("configs/machines/origin3800-32.ini", machine));
    snprintf(text, sizeof text,
             "[run]\nscene = %s\nmethod = parallel_rc\nvcpus = 1\nwidth = 16\nheight = 12\n"
             "tile_size = 4\nmachine = %s\nduration = 0.1\n",
             scene_path, machine);
    rc_err err;
    if (run_config_load(write_text(name, text), NULL, 0, rc, &err))
        fail_msg("%s", err.msg);
    assert_true(rc->patch_path[0] != '\0');
}

static void a_kept_image_comes_back_only_for_its_key(void **state)
{
    (void)state;
    snprintf(refs, sizeof refs, "%s/refs-unit", test_dir());
    run_config rc, other;
    run_of(fast_teapot(), "refs-unit.ini", &rc);
    camera c = camera_look(v3(0, 1, 5), v3(0, 0, 0), v3(0, 1, 0), 40, 0.01, 16, 12);
    camera moved = camera_look(v3(0, 1, 5.001), v3(0, 0, 0), v3(0, 1, 0), 40, 0.01, 16, 12);
    image im, back;
    rc_err err;
    assert_int_equal(image_alloc(&im, 16, 12, &err), 0);
    assert_int_equal(image_alloc(&back, 16, 12, &err), 0);
    fill(&im, 3);

    refcache_use_dir(NULL); /* no folder: nothing kept, nothing found */
    refcache_store(&rc, &c, &im);
    assert_int_equal(refcache_load(&rc, &c, &back), 0);
    assert_int_equal(count_refs(NULL, 0), 0);

    refcache_use_dir(refs);
    assert_int_equal(refcache_load(&rc, &c, &back), 0);
    refcache_store(&rc, &c, &im);
    char file[PATH_MAX + 300];
    assert_int_equal(count_refs(file, sizeof file), 1);
    assert_int_equal(refcache_load(&rc, &c, &back), 1);
    assert_memory_equal(back.px, im.px, 16 * 12 * sizeof *im.px);
    assert_int_equal(refcache_load(&rc, &moved, &back), 0);

    /* the same scene with one more comment line is another scene */
    char *text = read_all(rc.scene_path);
    assert_non_null(text);
    size_t len = strlen(text);
    char *changed = malloc(len + 32);
    memcpy(changed, text, len);
    strcpy(changed + len, "\n; changed\n");
    char changed_path[PATH_MAX];
    snprintf(changed_path, sizeof changed_path, "%s", write_text("teapot-changed.ini", changed));
    run_of(changed_path, "refs-changed.ini", &other);
    assert_int_equal(refcache_load(&other, &c, &back), 0);
    free(changed);
    free(text);

    /* a flipped byte, then a file cut short: found neither time */
    size_t n = 0;
    char *bytes = read_bytes(file, &n);
    assert_non_null(bytes);
    bytes[n - 5] ^= 0x10;
    FILE *f = fopen(file, "wb");
    assert_true(f && fwrite(bytes, 1, n, f) == n && fclose(f) == 0);
    assert_int_equal(refcache_load(&rc, &c, &back), 0);
    bytes[n - 5] ^= 0x10;
    f = fopen(file, "wb");
    assert_true(f && fwrite(bytes, 1, n - 8, f) == n - 8 && fclose(f) == 0);
    assert_int_equal(refcache_load(&rc, &c, &back), 0);
    /* a FIFO in its place is not read (opening one would block) */
    assert_int_equal(remove(file), 0);
    assert_int_equal(mkfifo(file, 0600), 0);
    assert_int_equal(refcache_load(&rc, &c, &back), 0);
    refcache_store(&rc, &c, &im); /* kept again, whole, in its place */
    assert_int_equal(refcache_load(&rc, &c, &back), 1);
    free(bytes);
    image_free(&im);
    image_free(&back);
    refcache_use_dir(NULL);
}

/* The frames' errors of one run recorded into db_name (beside which the
 * images are kept). */
static void record_frames(const char *config, const char *db_name, frame_error *fe, int *nfe)
{
    char dbp[PATH_MAX];
    snprintf(dbp, sizeof dbp, "%s/%s", test_dir(), db_name);
    run_config rc;
    sqlite3 *db;
    rc_err err;
    record_outcome how;
    if (run_config_load(config, NULL, 0, &rc, &err) || db_open(dbp, &db, &err) ||
        record_run(&rc, NULL, 0, db, NULL, NULL, &how, &err))
        fail_msg("%s", err.msg);
    assert_int_equal(how, RECORD_RAN);
    *nfe = 0;
    sqlite3_stmt *st;
    assert_int_equal(sqlite3_prepare_v2(db, "select virtual_time, rmse, psnr from frames order by frame",
                                        -1, &st, NULL),
                     SQLITE_OK);
    while (sqlite3_step(st) == SQLITE_ROW && *nfe < 16) {
        fe[*nfe].time = sqlite3_column_double(st, 0);
        fe[*nfe].rmse = sqlite3_column_double(st, 1);
        fe[*nfe].psnr = sqlite3_column_double(st, 2);
        (*nfe)++;
    }
    sqlite3_finalize(st);
    sqlite3_close(db);
}

static void assert_same_frames(const frame_error *a, int na, const frame_error *b, int nb)
{
    assert_int_equal(na, nb);
    assert_true(na >= 3);
    for (int i = 0; i < na; i++)
        assert_true(a[i].time == b[i].time && a[i].rmse == b[i].rmse && a[i].psnr == b[i].psnr);
}

/* Three runs into three databases in one folder: the first traces and
 * keeps its references, the second reads them, the third finds one
 * damaged and traces it again. All three record the same errors. */
static void runs_reading_kept_images_record_the_same_errors(void **state)
{
    (void)state;
    char machine[PATH_MAX], text[3 * PATH_MAX];
    assert_non_null(realpath("configs/machines/origin3800-32.ini", machine));
    snprintf(text, sizeof text,
             "[run]\nscene = %s\nmethod = parallel_rc\nvcpus = 2\nwidth = 32\nheight = 32\n"
             "tile_size = 16\nmachine = %s\nduration = 0.3\n[display]\nframe_interval = 0.1\n",
             fast_teapot(), machine);
    char config[PATH_MAX];
    snprintf(config, sizeof config, "%s", write_text("refs.ini", text));
    snprintf(refs, sizeof refs, "%s/refcache", test_dir());
    frame_error a[16], b[16], c[16];
    int na, nb, nc;
    record_frames(config, "first.db", a, &na);
    char file[PATH_MAX + 300];
    int kept = count_refs(file, sizeof file);
    assert_true(kept >= 2); /* a still camera and a turning one at least */
    record_frames(config, "second.db", b, &nb);
    assert_int_equal(count_refs(NULL, 0), kept);
    assert_same_frames(a, na, b, nb);
    size_t n = 0, n2 = 0;
    char *whole = read_bytes(file, &n), *bytes = read_bytes(file, &n2);
    assert_true(whole && bytes && n == n2);
    bytes[n / 2] ^= 1;
    FILE *f = fopen(file, "wb");
    assert_true(f && fwrite(bytes, 1, n, f) == n && fclose(f) == 0);
    free(bytes);
    record_frames(config, "third.db", c, &nc);
    assert_same_frames(a, na, c, nc);
    bytes = read_bytes(file, &n2); /* traced again and kept whole */
    assert_true(bytes && n2 == n);
    assert_memory_equal(bytes, whole, n);
    free(bytes);
    free(whole);
    refcache_use_dir(NULL);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(a_kept_image_comes_back_only_for_its_key),
        cmocka_unit_test(runs_reading_kept_images_record_the_same_errors),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
