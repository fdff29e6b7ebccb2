/* methods.h - the four ways to put a picture on the screen (the seed,
 * section 5.3), as vCPU programs: parallel render cache, serial render
 * cache, brute-force rtrt and frameless rtrt; plus the display vCPU. */
#ifndef RC_METHODS_H
#define RC_METHODS_H

#include "rcache.h"
#include "tile_sched.h"

enum { M_SERIAL_RC, M_PARALLEL_RC, M_RTRT, M_FRAMELESS, M_COUNT };
extern const char *const method_names[M_COUNT + 1];
enum { S_STATIC, S_DYNAMIC, S_LOCALITY };
enum { SERIAL_FIXED, SERIAL_ADAPTIVE };
extern const char *const serial_policy_names[3];
/* frameless: a master vCPU hands out tasks of task_pixels pixels (the
 * seed), or each renderer walks its share of the permutation */
enum { FRAMELESS_MASTER, FRAMELESS_SELF };
extern const char *const frameless_task_names[3];
extern const char *const scheduling_names[4];

typedef struct {
    double time;
    float *rgb; /* width * height * 3, linear */
} recorded_frame;

typedef struct {
    rc_shared sh;
    const camera_path *path;
    int method, scheduling;
    int renderers; /* vCPUs 0..renderers-1; the display is vCPU `renderers` */
    double duration;
    double display_fps, frame_interval;
    double frameless_update; /* share of its pixels after which frameless re-reads the camera */
    int frameless_tasks;     /* FRAMELESS_MASTER or FRAMELESS_SELF */
    int task_pixels;         /* pixels in one of the master's tasks */
    int serial_policy;       /* SERIAL_FIXED or SERIAL_ADAPTIVE requests */
    int serial_batch;        /* the adaptive policy's first request size */
    tile_sched sched; /* the tiled methods' scheduler (tile_sched.c's) */
    /* locality: the machine's nodes, each renderer's node at the start
     * and the router hops between two nodes (nodes x nodes); one node
     * natively */
    int nodes;
    const int *renderer_node, *node_hops;
    /* frameless: a seeded permutation of all pixels; for each pixel, the
     * renderer that wrote its line of the display array last before it
     * and how many pixels of a renderer's round earlier (see
     * frameless_predecessors) */
    uint32_t *pixel_order;
    int32_t *prev_writer;
    uint32_t *prev_gap;
    /* serial_rc: the front end's one image-sized tile and tracer mailboxes
     * (frameless with a master: its tasks to tracer i + 1 in requests[i],
     * and the tracers' reports of a task done in task_done) */
    rc_tile *front;
    sim_mailbox **requests;
    sim_mailbox *task_done;
    uint64_t *serial_traced;
    /* display */
    float *frame;
    recorded_frame *frames;
    int nframes, cap_frames;
    uint64_t frames_shown;
    double last_shown; /* when the display showed its last frame */
} method_run;

/* The most tiles a run may cut its image into: each has four arrays of
 * its own in the simulated address space (16 KiB-aligned, below the
 * vCPUs' arenas) and a mailbox, so 2^20 tiles take 64 GiB of that space
 * and about 0.5 GB of host memory before a pixel. */
#define METHOD_MAX_TILES (1 << 20)

/* What a run's own arrays need, before it starts (for the up-front
 * checks): the host bytes of the tiles, their point clouds, serial_rc's
 * image-sized front end and its requests, frameless's pixel order, the
 * display array and every renderer's display buffer, for a method_run
 * whose method, renderers, sh.width, sh.height, sh.tile_size, sh.p,
 * serial_policy and serial_batch are set. *key: the run key whose term is
 * the largest ("tile_size", "display_batch", "batch" or "width": the
 * image's pixels, their points included), to name in a refusal. *most_points: the most points one
 * tile (or the front end) holds, which its int must count. */
double method_host_bytes(const method_run *mr, const char **key, double *most_points);

/* Sets up scheduling and method state after rc_shared_init. */
int method_init(method_run *mr);
void method_free(method_run *mr);
/* The program of every vCPU of a run (sim_vcpu_fn). */
void method_vcpu(int vcpu, void *arg);

#endif
