/* refcache.c - reference images on disk, found by what they depend on. */
#include "refcache.h"

#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <pthread.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "hash.h"
#include "readfile.h"

/* A kept image: this header, then width x height pixels as they are in
 * memory (three doubles each: the error is computed against doubles). */
typedef struct {
    char magic[8];
    uint64_t key;
    int32_t width, height;
    uint64_t sum; /* of the pixel bytes */
} ref_header;

static const char ref_magic[8] = "rcref01";

static pthread_mutex_t ref_mu = PTHREAD_MUTEX_INITIALIZER;
static char ref_dir[PATH_MAX]; /* "" : none */
static uint64_t exe_key;       /* 0 until read */
static char memo_path[PATH_MAX];
static uint64_t memo_key;

void refcache_use_dir(const char *dir)
{
    pthread_mutex_lock(&ref_mu);
    if (!dir || snprintf(ref_dir, sizeof ref_dir, "%s", dir) >= (int)sizeof ref_dir)
        ref_dir[0] = '\0';
    pthread_mutex_unlock(&ref_mu);
}

/* The running binary's bytes, hashed once: the tracer is part of it. */
static uint64_t binary_key(void)
{
    if (exe_key)
        return exe_key;
    FILE *f = fopen("/proc/self/exe", "rb");
    if (!f)
        return 0;
    uint64_t h = HASH_SEED;
    unsigned char buf[1 << 16];
    size_t n;
    while ((n = fread(buf, 1, sizeof buf, f)) > 0)
        h = hash_bytes(h, buf, n);
    int bad = ferror(f);
    fclose(f);
    exe_key = bad ? 0 : h | 1;
    return exe_key;
}

static uint64_t hash_file(uint64_t h, const char *path, int *ok)
{
    char *text;
    size_t len;
    rc_err err;
    if (read_file(path, RUN_MAX_INPUT_BYTES, "scene file", &text, &len, &err)) {
        *ok = 0;
        return h;
    }
    h = hash_bytes(h, text, len);
    free(text);
    return h;
}

/* The scene config and the patch file it names (as the run resolved
 * it), as this process first read them (0: unreadable). */
static uint64_t scene_key(const run_config *rc)
{
    if (memo_key && strcmp(memo_path, rc->scene_path) == 0)
        return memo_key;
    int ok = 1;
    uint64_t h = hash_file(HASH_SEED, rc->scene_path, &ok);
    if (rc->patch_path[0])
        h = hash_file(hash_bytes(h, "\n", 1), rc->patch_path, &ok);
    if (!ok || snprintf(memo_path, sizeof memo_path, "%s", rc->scene_path) >= (int)sizeof memo_path)
        return 0;
    memo_key = h | 1;
    return memo_key;
}

static uint64_t hash_vec(uint64_t h, vec3 v)
{
    double d[3] = {v.x, v.y, v.z};
    return hash_bytes(h, d, sizeof d);
}

/* Under ref_mu: the image's key, or 0 when it cannot be known. */
static uint64_t image_key(const run_config *rc, const camera *c)
{
    uint64_t b = binary_key(), s = scene_key(rc);
    if (!b || !s)
        return 0;
    uint64_t h = hash_bytes(HASH_SEED, ref_magic, sizeof ref_magic);
    h = hash_bytes(h, &b, sizeof b);
    h = hash_bytes(h, &s, sizeof s);
    h = hash_vec(hash_vec(hash_vec(hash_vec(h, c->pos), c->fwd), c->right), c->up);
    double d[2] = {c->tan_half, c->near};
    int32_t size[2] = {c->width, c->height};
    h = hash_bytes(h, d, sizeof d);
    return hash_bytes(h, size, sizeof size);
}

static void ref_path(char *out, size_t n, uint64_t key, const char *suffix)
{
    snprintf(out, n, "%s/ref-%016llx%s", ref_dir, (unsigned long long)key, suffix);
}

/* path for reading if it is a regular file: anything else (a FIFO put
 * there) could block the open or the reads for ever. */
static FILE *open_regular(const char *path)
{
    int fd = open(path, O_RDONLY | O_NONBLOCK | O_CLOEXEC);
    struct stat st;
    if (fd < 0)
        return NULL;
    FILE *f = fstat(fd, &st) == 0 && S_ISREG(st.st_mode) ? fdopen(fd, "rb") : NULL;
    if (!f)
        close(fd);
    return f;
}

int refcache_load(const run_config *rc, const camera *c, image *im)
{
    pthread_mutex_lock(&ref_mu);
    uint64_t key = ref_dir[0] ? image_key(rc, c) : 0;
    char path[PATH_MAX + 64];
    if (key)
        ref_path(path, sizeof path, key, "");
    pthread_mutex_unlock(&ref_mu);
    if (!key || im->width != c->width || im->height != c->height)
        return 0;
    FILE *f = open_regular(path);
    if (!f)
        return 0;
    ref_header hd;
    size_t npix = (size_t)im->width * im->height;
    int found = fread(&hd, sizeof hd, 1, f) == 1 && memcmp(hd.magic, ref_magic, 8) == 0 &&
                hd.key == key && hd.width == im->width && hd.height == im->height &&
                fread(im->px, sizeof *im->px, npix, f) == npix && fgetc(f) == EOF &&
                hash_bytes(HASH_SEED, im->px, npix * sizeof *im->px) == hd.sum;
    fclose(f);
    return found;
}

void refcache_store(const run_config *rc, const camera *c, const image *im)
{
    pthread_mutex_lock(&ref_mu);
    uint64_t key = ref_dir[0] ? image_key(rc, c) : 0;
    char path[PATH_MAX + 64], tmp[PATH_MAX + 96];
    if (key) {
        ref_path(path, sizeof path, key, "");
        char suffix[32];
        snprintf(suffix, sizeof suffix, ".tmp.%ld", (long)getpid());
        ref_path(tmp, sizeof tmp, key, suffix);
        if (mkdir(ref_dir, 0777) != 0 && errno != EEXIST)
            key = 0;
    }
    pthread_mutex_unlock(&ref_mu);
    if (!key || im->width != c->width || im->height != c->height)
        return;
    size_t npix = (size_t)im->width * im->height;
    ref_header hd = {{0}, key, im->width, im->height,
                     hash_bytes(HASH_SEED, im->px, npix * sizeof *im->px)};
    memcpy(hd.magic, ref_magic, sizeof hd.magic);
    FILE *f = fopen(tmp, "wb");
    if (!f)
        return;
    int bad = fwrite(&hd, sizeof hd, 1, f) != 1 || fwrite(im->px, sizeof *im->px, npix, f) != npix;
    bad |= fclose(f) != 0;
    /* rename makes it appear whole: a reader never sees it half written */
    if (bad || rename(tmp, path) != 0)
        remove(tmp);
}
