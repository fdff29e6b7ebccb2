/* refcache.h - the reference images of frame errors, kept on disk for the
 * runs after.
 *
 * A frame's error needs the full ray-traced image of the camera at that
 * moment, and the runs of a sweep share those cameras: the same scene,
 * size and path, many processor counts. Tracing the room at 1024x1024 is
 * seconds a frame, more than many runs take, so each image is traced
 * once and read back by the runs (and the processes of a parallel sweep)
 * after it. An image is found by a key over everything it depends on:
 * the scene's files (as this process first read them), the camera, the
 * size, and the rcsim binary itself (other code may trace another
 * image). */
#ifndef RC_REFCACHE_H
#define RC_REFCACHE_H

#include "image.h"
#include "run.h"

/* Images are kept in dir (made when first needed) from now on in this
 * process; NULL keeps none. */
void refcache_use_dir(const char *dir);

/* The kept image of camera c of run rc's scene into im (allocated at c's
 * size by the caller): 1 if there is one, whole and checked, else 0 (im
 * then undefined). */
int refcache_load(const run_config *rc, const camera *c, image *im);

/* Keeps im as camera c's image, if a folder is in use; a file appears
 * whole or not at all. Keeping is best effort: a full disk costs only
 * the tracing again. */
void refcache_store(const run_config *rc, const camera *c, const image *im);

#endif
