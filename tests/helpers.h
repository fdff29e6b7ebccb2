/* helpers.h - small test utilities: temporary folders and files. */
#ifndef RC_TEST_HELPERS_H
#define RC_TEST_HELPERS_H

#include <fcntl.h>
#include <limits.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

/* Set in the ASan+UBSan and TSan builds, several times slower: a test
 * runs its long cases in the plain pass and smaller ones there. */
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define UNDER_SANITIZER 1
#else
#define UNDER_SANITIZER 0
#endif
/* The plain pass's case, or the smaller one for the sanitizer passes:
 * the same code paths, less of them (every assertion still runs in the
 * plain pass at full size). */
#define SAN_SMALL(plain, small) (UNDER_SANITIZER ? (small) : (plain))

/* A fresh folder under /tmp, made once per test program. */
static inline const char *test_dir(void)
{
    static char dir[64];
    if (!dir[0]) {
        snprintf(dir, sizeof dir, "/tmp/rcsim-test-XXXXXX");
        if (!mkdtemp(dir)) {
            perror("mkdtemp");
            exit(1);
        }
    }
    return dir;
}

/* Writes n bytes of text to dir/name and returns the full path (static
 * storage, overwritten by the next call). */
static inline const char *write_test_file(const char *name, const char *text, size_t n)
{
    static char path[256];
    snprintf(path, sizeof path, "%s/%s", test_dir(), name);
    FILE *f = fopen(path, "wb");
    if (!f || fwrite(text, 1, n, f) != n || fclose(f) != 0) {
        perror(path);
        exit(1);
    }
    return path;
}

static inline const char *write_text(const char *name, const char *text)
{
    return write_test_file(name, text, strlen(text));
}

/* The whole file as a NUL-terminated malloc'ed buffer, its length in *len
 * (may be NULL); NULL if it cannot be read. */
static inline char *read_bytes(const char *path, size_t *len)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        return NULL;
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    fseek(f, 0, SEEK_SET);
    char *s = n >= 0 ? malloc((size_t)n + 1) : NULL;
    if (!s || fread(s, 1, (size_t)n, f) != (size_t)n) {
        fclose(f);
        free(s);
        return NULL;
    }
    fclose(f);
    s[n] = '\0';
    if (len)
        *len = (size_t)n;
    return s;
}

/* The whole file as a NUL-terminated malloc'ed string. */
static inline char *read_all(const char *path) { return read_bytes(path, NULL); }

/* A copy of the teapot scene whose camera path runs ten times faster:
 * still until 0.1 s, turning until 0.3 s, still until 0.5 s. Simulated
 * tests cover a still and a moving span in a tenth of the virtual time
 * (and host time) that the real path takes. Returns its absolute path. */
static inline const char *fast_teapot(void)
{
    static char path[4096];
    if (path[0])
        return path;
    char *text = read_all("configs/scenes/teapot.ini");
    if (!text)
        return NULL;
    size_t n = strlen(text) + 256;
    char *out = malloc(n), *o = out;
    for (char *line = text; *line;) {
        char *end = strchr(line, '\n');
        size_t len = end ? (size_t)(end - line + 1) : strlen(line);
        int k;
        double t;
        int used = 0;
        if (sscanf(line, "key%d = %lf%n", &k, &t, &used) == 2) {
            o += sprintf(o, "key%d = %g", k, t / 10);
            memcpy(o, line + used, len - (size_t)used);
            o += len - (size_t)used;
        } else {
            memcpy(o, line, len);
            o += len;
        }
        line += len;
    }
    *o = '\0';
    char *abs = realpath(write_text("teapot_fast.ini", out), NULL);
    free(out);
    free(text);
    if (!abs)
        return NULL;
    snprintf(path, sizeof path, "%s", abs);
    free(abs);
    return path;
}

/* An 8-bit RGB PNG read with libpng into a malloc'ed w*h*3 buffer (NULL
 * when it cannot be read); tests decode what rcsim wrote. */
#include <png.h>
static inline unsigned char *png_rgb(const char *path, int *w, int *h)
{
    png_image im;
    memset(&im, 0, sizeof im);
    *w = *h = 0;
    im.version = PNG_IMAGE_VERSION;
    if (!png_image_begin_read_from_file(&im, path))
        return NULL;
    im.format = PNG_FORMAT_RGB;
    unsigned char *buf = malloc(PNG_IMAGE_SIZE(im));
    if (!buf || !png_image_finish_read(&im, NULL, buf, 0, NULL)) {
        free(buf);
        png_image_free(&im);
        return NULL;
    }
    *w = (int)im.width, *h = (int)im.height;
    return buf;
}

/* Pixels of an RGB8 image farther than 2 levels from colour bg in some
 * channel: what shows something other than the background. */
static inline long lit_count(const unsigned char *rgb, int w, int h, const unsigned char bg[3])
{
    long n = 0;
    for (long i = 0; i < (long)w * h; i++)
        for (int c = 0; c < 3; c++)
            if (abs((int)rgb[3 * i + c] - (int)bg[c]) > 2) {
                n++;
                break;
            }
    return n;
}

/* Pixels of an RGB8 figure in colour (channels more than 60 apart): the
 * data of a plot, whose axes and labels are black and grey. */
static inline long colour_count(const unsigned char *rgb, int w, int h)
{
    long n = 0;
    for (long k = 0; k < (long)w * h; k++) {
        int mx = rgb[3 * k], mn = rgb[3 * k];
        for (int c = 1; c < 3; c++) {
            mx = rgb[3 * k + c] > mx ? rgb[3 * k + c] : mx;
            mn = rgb[3 * k + c] < mn ? rgb[3 * k + c] : mn;
        }
        n += mx - mn > 60;
    }
    return n;
}

/* The binary under test: $RCSIM, or build/rcsim. */
static inline const char *rcsim_path(void)
{
    const char *p = getenv("RCSIM");
    return p ? p : "build/rcsim";
}

/* What rcsim_exec saw: the exit code (128 + signal when killed, 124 when
 * it ran past its time), stdout and stderr, and the seconds it took. */
typedef struct {
    int code;
    char out[65536], err[16384];
    double seconds;
} rcsim_outcome;

/* Runs rcsim with args (NULL-terminated) in folder cwd (NULL: here),
 * killing it after timeout_s seconds: a hang is an outcome, not a hung
 * test. */
static inline void rcsim_exec(rcsim_outcome *o, const char *cwd, int timeout_s,
                              const char *const *args)
{
    char outpath[256], errpath[256], exe[4096];
    snprintf(outpath, sizeof outpath, "%s/exec.out", test_dir());
    snprintf(errpath, sizeof errpath, "%s/exec.err", test_dir());
    const char *bin = rcsim_path();
    if (bin[0] != '/' && realpath(bin, exe))
        bin = exe;
    struct timespec t0, t1;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    pid_t pid = fork();
    if (pid == 0) {
        int out = open(outpath, O_WRONLY | O_CREAT | O_TRUNC, 0644);
        int err = open(errpath, O_WRONLY | O_CREAT | O_TRUNC, 0644);
        dup2(out, 1);
        dup2(err, 2);
        if (cwd && chdir(cwd) != 0)
            _exit(126);
        const char *argv[64];
        int n = 0;
        argv[n++] = bin;
        for (; args[n - 1] && n < 63; n++)
            argv[n] = args[n - 1];
        argv[n] = NULL;
        execv(argv[0], (char *const *)argv);
        _exit(127);
    }
    int st = 0, waited = 0;
    for (int ms = 0; !waited; ms += 10) {
        if (waitpid(pid, &st, WNOHANG) == pid)
            waited = 1;
        else if (ms >= timeout_s * 1000) {
            kill(pid, SIGKILL);
            waitpid(pid, &st, 0);
            o->code = 124;
            break;
        } else {
            usleep(10000);
        }
    }
    clock_gettime(CLOCK_MONOTONIC, &t1);
    o->seconds = (double)(t1.tv_sec - t0.tv_sec) + 1e-9 * (double)(t1.tv_nsec - t0.tv_nsec);
    if (waited)
        o->code = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
    char *so = read_all(outpath), *se = read_all(errpath);
    snprintf(o->out, sizeof o->out, "%s", so ? so : "");
    snprintf(o->err, sizeof o->err, "%s", se ? se : "");
    free(so);
    free(se);
}

#endif
