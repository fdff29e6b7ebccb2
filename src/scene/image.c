/* image.c - float images and PNG output through libpng. */
#include "image.h"

#include <assert.h>

#include <errno.h>
#include <math.h>
#include <png.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

int image_alloc(image *im, int width, int height, rc_err *err)
{
    im->width = width;
    im->height = height;
    im->px = calloc((size_t)width * (size_t)height, sizeof *im->px);
    if (!im->px)
        return rc_fail(err, "out of memory for a %dx%d image", width, height);
    return 0;
}

void image_free(image *im)
{
    free(im->px);
    im->px = NULL;
}

unsigned char image_byte(double c)
{
    if (!(c > 0.0)) /* also NaN */
        return 0;
    if (c >= 1.0)
        return 255;
    return (unsigned char)(c * 255.0 + 0.5);
}

static int write_rows(FILE *f, const image *im)
{
    png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, NULL, NULL, NULL);
    png_infop info = png ? png_create_info_struct(png) : NULL;
    unsigned char *row = malloc((size_t)im->width * 3);
    if (!png || !info || !row) {
        png_destroy_write_struct(&png, &info);
        free(row);
        return -1;
    }
    if (setjmp(png_jmpbuf(png))) {
        png_destroy_write_struct(&png, &info);
        free(row);
        return -1;
    }
    png_init_io(png, f);
    png_set_IHDR(png, info, (png_uint_32)im->width, (png_uint_32)im->height, 8,
                 PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT,
                 PNG_FILTER_TYPE_DEFAULT);
    png_write_info(png, info);
    for (int y = 0; y < im->height; y++) {
        for (int x = 0; x < im->width; x++) {
            vec3 c = im->px[(size_t)y * im->width + x];
            row[3 * x] = image_byte(c.x);
            row[3 * x + 1] = image_byte(c.y);
            row[3 * x + 2] = image_byte(c.z);
        }
        png_write_row(png, row);
    }
    png_write_end(png, NULL);
    png_destroy_write_struct(&png, &info);
    free(row);
    return 0;
}

int image_write_png(const image *im, const char *path, rc_err *err)
{
    char tmp[4096];
    if (snprintf(tmp, sizeof tmp, "%s.tmp.%ld", path, (long)getpid()) >= (int)sizeof tmp)
        return rc_fail(err, "%s: path too long", path);
    FILE *f = fopen(tmp, "wb");
    if (!f)
        return rc_fail(err, "%s: cannot create: %s", path, strerror(errno));
    errno = 0;
    int bad = write_rows(f, im);
    bad |= fflush(f) != 0 || fsync(fileno(f)) != 0;
    int e = errno;
    bad |= fclose(f) != 0;
    e = e ? e : errno;
    if (bad) {
        unlink(tmp);
        return rc_fail(err, "%s: write failed: %s", path, e ? strerror(e) : "PNG encoding error");
    }
    if (rename(tmp, path) != 0) {
        e = errno;
        unlink(tmp);
        return rc_fail(err, "%s: write failed: %s", path, strerror(e));
    }
    return 0;
}

/* ---- error against a reference ---- */

static double clamp01(double c) { return c > 0 ? (c < 1 ? c : 1) : 0; }

double image_rmse(const float *a, const vec3 *ref, size_t npix)
{
    assert(npix == 0 || (a && ref));
    double sum = 0;
    for (size_t i = 0; i < npix; i++) {
        double d0 = clamp01(a[3 * i]) - clamp01(ref[i].x);
        double d1 = clamp01(a[3 * i + 1]) - clamp01(ref[i].y);
        double d2 = clamp01(a[3 * i + 2]) - clamp01(ref[i].z);
        sum += d0 * d0 + d1 * d1 + d2 * d2;
    }
    return npix ? sqrt(sum / (3.0 * (double)npix)) : 0;
}

double rmse_to_psnr(double rmse)
{
    if (!(rmse > 1e-5))
        return 100.0;
    double psnr = 20.0 * log10(1.0 / rmse);
    assert(isfinite(psnr)); /* no NaN or infinity reaches a frame's row */
    return psnr;
}
