/* keydoc.h - a config key as `rcsim keys` prints it.
 *
 * Each layer that reads keys (the scene loader, the machine loader, the
 * run's keys) describes them from the table its loader reads, so that a
 * key's type, default and limits are written once: the description is
 * made from that row, never retyped. */
#ifndef RC_KEYDOC_H
#define RC_KEYDOC_H

enum {
    KD_INT,       /* an integer in [lo, hi] */
    KD_REAL,      /* a number in [lo, hi] */
    KD_REAL_OPEN, /* a number in (lo, hi) */
    KD_CHOICE,    /* one of names */
    KD_PATH,      /* a file, relative to the config's folder */
    KD_VEC3,      /* three numbers, each in [lo, hi] */
    KD_TEXT,      /* a word */
    KD_KEYFRAME   /* time px py pz lx ly lz fov, the field of view in (lo, hi) */
};

typedef struct {
    const char *section, *key;
    int kind;
    int required;              /* 1: no default; 2: none unless another key stands in */
    double def, lo, hi;        /* the default (of each part of a KD_VEC3) and limits */
    const char *const *names;  /* KD_CHOICE: the values, NULL-terminated */
    const double *def3;        /* KD_VEC3 whose parts differ: its default (NULL: def) */
    const char *unit;          /* "" where a value has none */
    const char *about;         /* what it means */
    const char *source;        /* where its value comes from (NULL: in about) */
    int estimate;              /* 1: an estimate, varied over [est_lo, est_hi] */
    double est_lo, est_hi;
} key_doc;

#endif
