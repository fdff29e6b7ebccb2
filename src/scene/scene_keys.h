/* scene_keys.h - a scene file's keys, from the one table (scene_keys.c)
 * that gives each its type, default, limits, unit and meaning. The
 * getters read section sec's key by its row; sec may be a named section
 * ("material floor") of a row written "material NAME". */
#ifndef RC_SCENE_KEYS_H
#define RC_SCENE_KEYS_H

#include "config.h"

/* Coordinates beyond this are surely a mistake, and float overflow would
 * follow in Embree's boxes. */
#define SCENE_COORD_MAX 1e15

#include "keydoc.h"

/* The row of a keyframe key (its limits are the field of view's). */
const key_doc *skey_keyframe_row(const char *sec, const char *key);
int skey_long(cfg_file *cf, const char *sec, const char *key, long *out, rc_err *err);
int skey_double(cfg_file *cf, const char *sec, const char *key, double *out, rc_err *err);
int skey_vec3(cfg_file *cf, const char *sec, const char *key, vec3 *out, rc_err *err);
int skey_string(cfg_file *cf, const char *sec, const char *key, const char **out, rc_err *err);
int skey_path(cfg_file *cf, const char *sec, const char *key, char *out, int outsz, rc_err *err);

#endif
