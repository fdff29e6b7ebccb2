/* test_patch_io.c - .bpt and POV-Ray patch readers. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <cmocka.h>

#include "helpers.h"
#include "patch_io.h"

#define POV_TEAPOT "/usr/share/doc/povray/examples/advanced/teapot/teapot.inc"

static void pov_teapot_has_32_patches(void **state)
{
    (void)state;
    bezier_patch *p;
    int n;
    rc_err err;
    assert_int_equal(patch_load(POV_TEAPOT, &p, &n, &err), 0);
    assert_int_equal(n, 32);
    /* first patch, first and last control points, as in the file */
    assert_true(p[0].p[0][0].x == 1.4 && p[0].p[0][0].y == 0.0 && p[0].p[0][0].z == 2.4);
    assert_true(p[0].p[3][3].x == 0.0 && p[0].p[3][3].y == -1.5 && p[0].p[3][3].z == 2.4);
    free(p);
}

/* Writing .bpt and reading it back gives the same patches, bit for bit. */
static void bpt_round_trip(void **state)
{
    (void)state;
    bezier_patch *p, *q;
    int n, m;
    rc_err err;
    assert_int_equal(patch_load(POV_TEAPOT, &p, &n, &err), 0);
    char path[256];
    snprintf(path, sizeof path, "%s/teapot.bpt", test_dir());
    assert_int_equal(patch_write_bpt(path, p, n, &err), 0);
    assert_int_equal(patch_load(path, &q, &m, &err), 0);
    assert_int_equal(m, n);
    assert_memory_equal(p, q, sizeof *p * (size_t)n);
    free(p);
    free(q);
}

static const char *one_patch =
    "1\n3 3\n"
    "0 0 0\n1 0 0\n2 0 0\n3 0 0\n"
    "0 1 0\n1 1 1\n2 1 1\n3 1 0\n"
    "0 2 0\n1 2 1\n2 2 1\n3 2 0\n"
    "0 3 0\n1 3 0\n2 3 0\n3 3 0\n";

static void bpt_small(void **state)
{
    (void)state;
    bezier_patch *p;
    int n;
    rc_err err;
    assert_int_equal(patch_load(write_text("one.bpt", one_patch), &p, &n, &err), 0);
    assert_int_equal(n, 1);
    assert_true(p[0].p[1][1].z == 1 && p[0].p[3][3].x == 3);
    free(p);
}

static void expect_error(const char *name, const char *text, size_t len, const char *want)
{
    bezier_patch *p = NULL;
    int n = 0;
    rc_err err = {""};
    const char *path = write_test_file(name, text, len);
    assert_int_equal(patch_load(path, &p, &n, &err), -1);
    if (!strstr(err.msg, want))
        fail_msg("%s: message '%s' lacks '%s'", name, err.msg, want);
}

static void bad_patch_files(void **state)
{
    (void)state;
    char truncated[512];
    snprintf(truncated, sizeof truncated, "%.*s", (int)(strlen(one_patch) - 20), one_patch);
    expect_error("trunc.bpt", truncated, strlen(truncated), "truncated");
    expect_error("count.bpt", "2\n3 3\n0 0 0\n", 12, "truncated");
    expect_error("degree.bpt", "1\n2 3\n", 6, "degrees 2 3");
    expect_error("zero.bpt", "0\n", 2, "patch count");
    /* found by fuzz_patch: a count beyond long's range was cast before the
     * range check (undefined behaviour; UBSan stops the ASan build here) */
    expect_error("huge.bpt", "5.5e46\n", 7, "patch count");
    expect_error("half.bpt", "1.5\n", 4, "patch count");
    expect_error("junk.bpt", "hello world\n", 12, "expected the patch count");
    expect_error("empty.bpt", "", 0, "empty");
    expect_error("binary.bpt", "1\n3 3\n\0\0\0", 9, "binary");
    char extra[600];
    snprintf(extra, sizeof extra, "%s1 2 3\n", one_patch);
    expect_error("extra.bpt", extra, strlen(extra), "text after the 1 patches");
    const char *pov_short = "bicubic_patch { type 1 <0,0,0> <1,0,0> }";
    expect_error("short.inc", pov_short, strlen(pov_short), "has 2 control points");
    const char *pov_open = "bicubic_patch { type 1 <0,0,0> <1,0,0>";
    expect_error("open.inc", pov_open, strlen(pov_open), "not closed");
    const char *pov_badvec = "bicubic_patch { <0,0;0> }";
    expect_error("vec.inc", pov_badvec, strlen(pov_badvec), "expected ','");
    bezier_patch *p;
    int n;
    rc_err err;
    assert_int_equal(patch_load("/nonexistent.bpt", &p, &n, &err), -1);
    assert_non_null(strstr(err.msg, "cannot open"));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(pov_teapot_has_32_patches),
        cmocka_unit_test(bpt_round_trip),
        cmocka_unit_test(bpt_small),
        cmocka_unit_test(bad_patch_files),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
