/* frameless.c - frameless rendering (Parker et al. 1999; the seed,
 * section 2): pixels traced in a random order and shown at once, with no
 * frames. */
#include "methods_internal.h"

#include <assert.h>
#include <math.h>
#include <stdlib.h>

#include "grow.h"

/* Frameless writes each pixel into the display's array on its own, and the
 * line it lands in was most likely written last by another renderer: the
 * pixels of one 128-byte line belong to random renderers. The permutation
 * goes out in tasks of B pixels dealt to the S tracers in turn (self: B =
 * 1 and tracer r takes every S-th pixel; with a master, tracers 1..S ask
 * for their next task as they finish one, and all trace at about the same
 * rate, so the turn holds). Task t goes to tracer t mod S in its round t
 * div S, and its pixels follow one another: a write's moment is its round
 * times B plus its place in the task, tracers in order within a moment.
 * The write before pixel p's in p's line is the pixel of that line next
 * before p in that order, cyclically over the rounds. For each pixel:
 * that pixel's tracer and the gap, in a tracer's pixels. An estimate of
 * who holds the line that needs no view of the other tracers' clocks, so
 * results stay deterministic. */
static int frameless_writers(const method_run *mr, uint64_t *S, uint64_t *B, int *first)
{
    int master = mr->frameless_tasks == FRAMELESS_MASTER;
    *S = (uint64_t)(master ? mr->renderers - 1 : mr->renderers);
    *B = master ? (uint64_t)mr->task_pixels : 1;
    *first = master;
    return master;
}

int frameless_predecessors(method_run *mr)
{
    uint64_t npix = (uint64_t)mr->sh.width * mr->sh.height, S, B;
    int first;
    frameless_writers(mr, &S, &B, &first);
    assert(S >= 1 && B >= 1);
    const uint64_t rounds = (npix + B * S - 1) / (B * S), T = rounds * B * S;
    uint64_t *ord = malloc(npix * sizeof *ord);
    mr->prev_writer = malloc(npix * sizeof *mr->prev_writer);
    mr->prev_gap = malloc(npix * sizeof *mr->prev_gap);
    if (!ord || !mr->prev_writer || !mr->prev_gap) {
        free(ord);
        return -1;
    }
    /* a pixel's place in the order of writes: moment x S + tracer */
    for (uint64_t q = 0; q < npix; q++)
        ord[mr->pixel_order[q]] = ((q / (B * S)) * B + q % B) * S + (q / B) % S;
    const uint64_t px_bytes = 3 * sizeof(float), line = 128;
    for (uint64_t lo = 0; lo < npix;) {
        uint64_t l = lo * px_bytes / line, end = lo;
        while (end < npix && end * px_bytes / line == l)
            end++;
        for (uint64_t i = lo; i < end; i++) {
            uint64_t oi = ord[i], best = UINT64_MAX;
            mr->prev_writer[i] = -1;
            mr->prev_gap[i] = 0;
            for (uint64_t j = lo; j < end; j++) {
                if (j == i)
                    continue;
                uint64_t back = (oi + T - ord[j]) % T; /* steps before */
                if (back < best) {
                    best = back;
                    mr->prev_writer[i] = (int32_t)(first + ord[j] % S);
                    mr->prev_gap[i] = (uint32_t)(oi / S - ord[j] / S + (ord[j] > oi ? T / S : 0));
                }
            }
        }
        lo = end;
    }
    free(ord);
    return 0;
}

/* Writes pixel idx's colour into the display's array: from the cache of
 * the renderer that wrote the line last, unless the display has read the
 * array since (it reads all of it at each of its frames, at multiples of
 * 1/fps), when the line comes from memory as for any shared write. done:
 * pixels this renderer wrote before; t0: when it started. */
static void frameless_write(method_run *mr, uint32_t idx, uint64_t done, double t0)
{
    const float *dst = &mr->frame[(size_t)idx * 3];
    size_t bytes = 3 * sizeof(float);
    int32_t owner = mr->prev_writer[idx];
    uint64_t gap = mr->prev_gap[idx];
    double now = sim_now();
    if (owner < 0 || done == 0 || gap > done) { /* the line's first write of the run */
        sim_access(dst, bytes, 1);
        return;
    }
    double per_pixel = (now - t0) / (double)done, before = now - (double)gap * per_pixel;
    int read_since = floor(now * mr->display_fps) > floor(before * mr->display_fps);
    if (read_since)
        sim_access(dst, bytes, 1);
    else
        sim_access_dirty(dst, bytes, owner);
}

/* One pixel: traced, written into the display's array and sent to the
 * display at once (the seed: "whenever a renderer finishes tracing its
 * pixel, it is displayed directly"). done: pixels this tracer wrote. */
static void frameless_pixel(method_run *mr, const camera *c, uint32_t idx, uint64_t done,
                            double t0, display_buffer *db)
{
    rc_region_begin(C_TRACE_RAYS);
    trace_counts tc = {0};
    trace_sample smp;
    trace_pixel(mr->sh.s, c, idx % (uint32_t)mr->sh.width + 0.5,
                idx / (uint32_t)mr->sh.width + 0.5, &smp, &tc);
    rc_charge_trace(&tc);
    sim_region_end(C_TRACE_RAYS, 1);
    rc_region_begin(C_DISPLAY_TILE);
    frameless_write(mr, idx, done, t0);
    display_buffer_push(db, idx, smp.color);
    sim_compute(OP_PIXEL_SEND, 1);
    sim_region_end(C_DISPLAY_TILE, 1);
}

/* How many pixels a tracer writes between two readings of the camera:
 * frameless_update of its share of the image. */
static uint64_t camera_every(const method_run *mr, uint64_t share)
{
    uint64_t every = (uint64_t)ceil(mr->frameless_update * (double)share);
    return every < 1 ? 1 : every;
}

/* Self-scheduled (Parker et al. 1999's static distribution): renderer r
 * owns pixels pixel_order[r], [r+R], ... in that random order. */
void frameless_renderer(method_run *mr, int r)
{
    uint64_t npix = (uint64_t)mr->sh.width * mr->sh.height, R = (uint64_t)mr->renderers;
    uint64_t mine = (uint64_t)r < npix ? (npix - (uint64_t)r + R - 1) / R : 0;
    if (mine == 0) {
        sim_sleep_until(mr->duration);
        return;
    }
    uint64_t every = camera_every(mr, mine);
    display_buffer db;
    display_buffer_init(&db, mr->sh.display_inbox, 1);
    db.frame = NULL; /* frameless_write charges the array, from the line's owner */
    camera c;
    rc_current_camera(&mr->sh, &c);
    double t0 = sim_now();
    for (uint64_t k = 0; sim_running(); k++) {
        if (k % every == 0)
            rc_current_camera(&mr->sh, &c);
        frameless_pixel(mr, &c, mr->pixel_order[(uint64_t)r + (k % mine) * R], k, t0, &db);
    }
    display_buffer_free(&db);
}

/* Tasks a tracer has at once: the one it traces and the next, so that it
 * never waits for the master's answer while there is work. */
#define TASKS_AHEAD 2
/* How often an idle master or tracer looks at its queue again: it spins
 * on the queue's line, which a post invalidates, so it sees a task about
 * one remote miss after it is posted (an estimate: 1 us, the Origin's
 * remote latency is 0.5 to 1 us; IDLE_WAIT's 100 us would make a
 * single-pixel task wait far longer than it takes to trace). */
#define TASK_POLL 1e-6

/* vCPU 0, the seed's master: deals the permutation out in tasks of
 * task_pixels pixels, one for every report of a task done, to the tracer
 * that made it. It takes each report (a message, freed), reads the next
 * task's entries of the permutation and posts them: OP_ADD_MESSAGE a
 * task, the messages' memory as the model charges any message. */
/* The messages waiting in mb, or NULL after a poll's wait. */
static sim_msg *take_or_poll(sim_mailbox *mb)
{
    sim_msg *m = sim_take_all(mb);
    if (!m)
        sim_sleep_until(sim_now() + TASK_POLL);
    return m;
}

/* The next task_pixels entries of the permutation (from *next, cyclic),
 * posted to tracer k + 1. */
static void deal_task(method_run *mr, int k, uint32_t *task, uint64_t *next)
{
    const uint64_t npix = (uint64_t)mr->sh.width * mr->sh.height, B = (uint64_t)mr->task_pixels;
    for (uint64_t i = 0; i < B; i++)
        task[i] = mr->pixel_order[(*next)++ % npix];
    sim_compute(OP_ADD_MESSAGE, 1);
    sim_post(mr->requests[k], task, B * sizeof *task);
}

void frameless_master(method_run *mr)
{
    const int S = mr->renderers - 1;
    uint32_t *task = rc_or_abort(malloc((size_t)mr->task_pixels * sizeof *task));
    uint64_t next = 0;
    for (int ahead = 0; ahead < TASKS_AHEAD; ahead++)
        for (int k = 0; k < S; k++)
            deal_task(mr, k, task, &next);
    while (sim_running())
        for (sim_msg *m = take_or_poll(mr->task_done), *after; m; m = after) {
            after = m->next;
            sim_access_msg(m);
            assert(m->from >= 1 && m->from <= S);
            deal_task(mr, m->from - 1, task, &next);
            sim_msg_free(m);
        }
    free(task);
}

/* vCPUs 1..S under a master: each task's pixels traced and displayed,
 * then reported done (one byte: the master knows the sender). */
void frameless_tracer(method_run *mr, int r)
{
    const uint64_t npix = (uint64_t)mr->sh.width * mr->sh.height;
    uint64_t every = camera_every(mr, npix / (uint64_t)(mr->renderers - 1) + 1);
    display_buffer db;
    display_buffer_init(&db, mr->sh.display_inbox, 1);
    db.frame = NULL;
    camera c;
    rc_current_camera(&mr->sh, &c);
    double t0 = sim_now();
    uint64_t done = 0;
    while (sim_running())
        for (sim_msg *m = take_or_poll(mr->requests[r - 1]), *after; m; m = after) {
            after = m->next;
            if (!sim_running()) { /* the run is over: a task not begun is not done */
                sim_msg_free(m);
                continue;
            }
            sim_access_msg(m);
            const uint32_t *px = (const uint32_t *)m->data;
            size_t n = m->bytes / sizeof *px;
            for (size_t i = 0; i < n && sim_running(); i++, done++) {
                if (done % every == 0)
                    rc_current_camera(&mr->sh, &c);
                frameless_pixel(mr, &c, px[i], done, t0, &db);
            }
            const unsigned char report = 1;
            sim_post(mr->task_done, &report, 1);
            sim_msg_free(m);
        }
    display_buffer_free(&db);
}
