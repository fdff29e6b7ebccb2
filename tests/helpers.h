/* helpers.h - small test utilities: temporary folders and files. */
#ifndef RC_TEST_HELPERS_H
#define RC_TEST_HELPERS_H

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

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

/* The whole file as a NUL-terminated malloc'ed string. */
static inline char *read_all(const char *path)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        return NULL;
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    fseek(f, 0, SEEK_SET);
    char *s = malloc((size_t)n + 1);
    if (fread(s, 1, (size_t)n, f) != (size_t)n) {
        fclose(f);
        free(s);
        return NULL;
    }
    fclose(f);
    s[n] = '\0';
    return s;
}

#endif
