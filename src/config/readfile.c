/* readfile.c - see readfile.h. */
#include "readfile.h"

#include <assert.h>

#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

static const char *kind_of(mode_t m)
{
    return S_ISDIR(m)    ? "a folder"
           : S_ISFIFO(m) ? "a FIFO"
           : S_ISCHR(m)  ? "a character device"
           : S_ISBLK(m)  ? "a block device"
           : S_ISSOCK(m) ? "a socket"
                         : "not a regular file";
}

int read_file(const char *path, size_t max_bytes, const char *what, char **out, size_t *len,
              rc_err *err)
{
    *out = NULL;
    *len = 0;
    /* O_NONBLOCK: opening a FIFO for reading would wait for a writer */
    int fd = open(path, O_RDONLY | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0)
        return rc_fail(err, "%s: cannot open the %s: %s", path, what, strerror(errno));
    struct stat st;
    if (fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
        int e = errno;
        close(fd);
        return rc_fail(err, "%s: the %s is %s", path, what,
                       S_ISREG(st.st_mode) ? strerror(e) : kind_of(st.st_mode));
    }
    if ((unsigned long long)st.st_size > max_bytes) {
        close(fd);
        return rc_fail(err, "%s: larger than %zu bytes: not a %s", path, max_bytes, what);
    }
    char *buf = malloc((size_t)st.st_size + 1);
    if (!buf) {
        close(fd);
        return rc_fail(err, "%s: out of memory", path);
    }
    size_t n = 0;
    for (;;) {
        ssize_t got = read(fd, buf + n, (size_t)st.st_size - n);
        if (got < 0 && errno == EINTR)
            continue;
        if (got < 0) {
            int e = errno;
            close(fd);
            free(buf);
            return rc_fail(err, "%s: read error: %s", path, strerror(e));
        }
        if (got == 0 || (n += (size_t)got) == (size_t)st.st_size)
            break;
    }
    close(fd);
    /* a file that grew while read is cut at its size then; one that shrank
     * ends where it ended */
    assert(n <= (size_t)st.st_size);
    buf[n] = '\0';
    *out = buf;
    *len = n;
    return 0;
}

int scratch_dir(char *dir, size_t n, const char *stem, rc_err *err)
{
    const char *tmpdir = getenv("TMPDIR");
    if (snprintf(dir, n, "%s/rcsim-%s-XXXXXX", tmpdir && *tmpdir ? tmpdir : "/tmp", stem) >=
            (int)n ||
        !mkdtemp(dir)) {
        int e = errno;
        rc_fail(err, "%s: cannot make a scratch folder: %s", dir, strerror(e));
        dir[0] = '\0';
        return -1;
    }
    return 0;
}
