/* readfile.h - one whole-file reader for every input rcsim reads (config
 * files, patch files, the files a run's identity includes), and the one
 * maker of scratch folders. */
#ifndef RC_READFILE_H
#define RC_READFILE_H

#include <stddef.h>

#include "err.h"

/* Reads all of path, at most max_bytes, into a NUL-terminated malloc'ed
 * buffer (*out, *len without the NUL). Refuses at once what is not a
 * regular file (a folder, a FIFO, a device: reading one could block for
 * ever), and a file larger than max_bytes; what names the file's role in
 * the messages ("config file", "patch file"). */
int read_file(const char *path, size_t max_bytes, const char *what, char **out, size_t *len,
              rc_err *err);

/* Makes a private folder under TMPDIR (or /tmp) for a command's scratch
 * files, named rcsim-STEM-XXXXXX; its path in dir. 0, or -1 with err
 * (dir then empty). */
int scratch_dir(char *dir, size_t n, const char *stem, rc_err *err);

#endif
