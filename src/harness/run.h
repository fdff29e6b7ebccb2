/* run.h - one experiment run: its configuration (an experiment INI file
 * plus --set overrides), its execution on a sim backend, and its results. */
#ifndef RC_RUN_H
#define RC_RUN_H

#include <stdio.h>

#include "config.h"
#include "keydoc.h"
#include "machine.h"
#include "methods.h"
#include "scene.h"
#include "sim.h"

typedef struct {
    char config_path[CFG_PATH_MAX];
    char experiment[64]; /* the config file's name without folder and .ini */
    char scene_path[CFG_PATH_MAX];
    char patch_path[CFG_PATH_MAX]; /* the scene's patch file, "" for none */
    char machine_path[CFG_PATH_MAX];
    char machine_name[64]; /* the machine file's, for checks and reports; */
    int machine_cpus;      /* a run loads the machine itself (machine.h) */
    double machine_model_bytes; /* host bytes of the model's caches a vCPU */
    int method, vcpus, width, height, tile_size, scheduling, placement, migration, sync;
    long quantum;
    long seed;
    double duration;
    double path_start; /* seconds into the scene's camera path at time 0 */
    int repetition;    /* a native measurement's number: the same run again */
    int host_threads;
    rc_params rc;
    double display_fps, frame_interval, frameless_update;
    int frameless_tasks, frameless_task_pixels; /* FRAMELESS_MASTER or _SELF; pixels a task */
    int serial_policy, serial_batch;
    int size;     /* as given: both sides at once (0: none) */
    double scale; /* as given: the image (and a larger tile) shrunk by it */
} run_config;

/* The run keys that are columns of the runs table, as typed values (text
 * for a choice). Returns how many, at most RUN_KEY_COLUMNS_MAX. */
#define RUN_KEY_COLUMNS_MAX 16
typedef struct {
    const char *name; /* the key, which is also the column's name */
    const char *text; /* a choice's name, or NULL */
    int is_real;
    long long integer;
    double real;
} run_key_value;
int run_key_columns(const run_config *rc, run_key_value *out);

/* Host memory a run may use for what it models and records. */
#define RUN_MAX_MODEL_BYTES MACHINE_MAX_MODEL_BYTES
/* The largest input file a run's identity reads (a patch file). */
#define RUN_MAX_INPUT_BYTES (64u << 20)

/* A run key whose value is an estimate, with the range that rcsim
 * sensitivity varies and its source (the one table: run_keys.c). */
typedef struct {
    const char *section, *key;
    double lo, hi;
    const char *why;
} run_estimate;
/* Every run key as rcsim keys prints it, into out (at most max); returns
 * how many there are. An estimate's about is its source. */
int run_key_docs(key_doc *out, int max);
/* The estimates into out (at most max); returns how many there are. */
int run_estimates(run_estimate *out, int max);
/* rc's value of estimate key (a key run_estimates lists). */
double run_estimate_value(const run_config *rc, const char *key);

extern const char *const placement_names[4];
extern const char *const sync_names[3];

/* Reads CONFIG and applies "KEY=VALUE" settings. A key may list several
 * values (a sweep); a run takes the first. Every key is checked. */
int run_config_load(const char *path, char *const *sets, int nsets, run_config *rc,
                    rc_err *err);
/* As run_config_load, with "section.key=value" picks from the file's own
 * lists first (a sweep point), then the user's settings. */
int run_config_load_sweep(const char *path, char *const *file_values, int nfile,
                          char *const *sets, int nsets, run_config *rc, rc_err *err);

typedef struct {
    double time, rmse, psnr;
} frame_error;

typedef struct {
    /* per component, summed over vCPUs */
    uint64_t events[C_COUNT];
    double seconds[C_COUNT];
    double rate[C_COUNT]; /* events per second per processor; 0 if it never ran */
    double elapsed, host_seconds;
    int measured; /* 1: seconds are host wall-clock (native) */
    double samples_per_s, points_per_s, display_fps, load_imbalance;
    double longest_tile_wait; /* seconds: the longest a tile went unvisited */
    uint64_t frames_shown;
    frame_error *frames;
    int nframes;
    /* point accounting: traced = held + in_flight + sum(evicted) */
    uint64_t traced, held, in_flight, evicted[EV_COUNT];
    float *last_frame; /* the displayed image at the end, width*height*3 */
    sim_vcpu_stats *vcpu; /* per vCPU, renderers first, the display last */
    int nvcpus;
    /* the memory model's statistics (machine.h), nvcpus x nmachine_stats,
     * zero for native runs */
    uint64_t *machine_stats;
    int nmachine_stats;
    /* per component, summed over vCPUs: the model's L1 and L2 misses
     * (machine_region_misses), zero for native runs */
    uint64_t l1_misses[C_COUNT], l2_misses[C_COUNT];
} run_result;

/* The run's full effective configuration as text: every key with the value
 * it took (defaults included), then the scene and (simulated) machine
 * files by their values (sorted, without comments: cfg_canonical) and a
 * patch file by its size and content hash, none by its name. Its hash
 * identifies the run: a sweep skips hashes already done.
 * Returns a malloc'ed string. */
char *run_config_text(const run_config *rc, int native);
/* The identity text of a run an older rcsim recorded, whose text held its
 * scene and machine files as written (comments and all) and named them
 * by path, made as run_config_text makes it now; NULL when it cannot be
 * (a file it could not read then, or not such a text). Caller frees. */
char *run_config_rekey(const char *old_text);
uint64_t run_config_hash(const char *text);
/* The keys of the identity text with their values, a line a section. */
void run_config_print(const run_config *rc, FILE *f);

/* Checks that dir can hold the frames (a writable folder, or one its
 * writable parent can make, with room in a path for every frame's name)
 * and, with create, makes it: checked before a run so that a bad folder
 * costs nothing and a refused run makes none. Returns 0, -2 for a name
 * that cannot be a writable folder (bad input) or -1 when the disk fails
 * (full). */
int run_frames_dir(const char *dir, int create, rc_err *err);

/* Runs natively (host threads, wall clock) or simulated (virtual clocks
 * and the machine's cost table). frames_dir may be NULL. */
int run_execute(const run_config *rc, scene *s, int native, const char *frames_dir,
                run_result *out, rc_err *err);
void run_result_free(run_result *r);
/* vCPU v's memory statistics whose names begin with prefix, summed
 * ("remote_misses" sums the misses of every hop count); over all vCPUs. */
uint64_t run_stat(const run_result *r, int v, const char *prefix);
uint64_t run_stat_total(const run_result *r, const char *prefix);
void run_print(const run_config *rc, const run_result *r, FILE *f);


#endif
