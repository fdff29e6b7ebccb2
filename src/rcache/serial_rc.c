/* serial_rc.c - the serial render cache (Walter et al. 1999): one front
 * end keeps the whole image's cloud and asks the tracers for samples. */
#include "methods_internal.h"

#include <math.h>
#include <stdlib.h>

#include "rng.h"

typedef struct {
    camera cam;
    int n;
    int pad;
} request_head; /* followed by n (x, y) float pairs in image pixels */

/* How many samples tracer k is asked for this frame (0: none). A tracer
 * whose queue still holds work gets nothing new. Walter et al.'s policy
 * (2002: "a target number of rendering sample requests" a frame) gives
 * each idle tracer its share of trace_fraction x the image's pixels; the
 * adaptive policy doubles a tracer's request when it ran dry and halves
 * it while work was still queued, starting at `batch`, at most a quarter
 * of the image. */
static int serial_request_size(method_run *mr, int k, int *batch, int max_batch)
{
    int busy = sim_mailbox_pending_bytes(mr->requests[k]) > 0;
    if (mr->serial_policy == SERIAL_FIXED)
        return busy ? 0 : max_batch;
    if (busy) {
        batch[k] = batch[k] / 2 > mr->serial_batch ? batch[k] / 2 : mr->serial_batch;
        return 0;
    }
    batch[k] = batch[k] * 2 < max_batch ? batch[k] * 2 : max_batch;
    return batch[k];
}

/* The largest request serial_request_size may make. */
static int serial_max_request(const method_run *mr)
{
    int npix = mr->front->w * mr->front->h, tracers = mr->renderers - 1;
    if (mr->serial_policy == SERIAL_FIXED) {
        int per = (int)ceil(mr->sh.p.trace_fraction * npix / tracers);
        return per < 1 ? 1 : per > npix ? npix : per;
    }
    return npix / 4 > mr->serial_batch ? npix / 4 : mr->serial_batch;
}

/* vCPU 0: projects the whole cloud, fills holes, builds the priority
 * image and requests samples; the results come back as points. */
void serial_front_end(method_run *mr)
{
    rc_shared *sh = &mr->sh;
    rc_tile *t = mr->front;
    int tracers = mr->renderers - 1;
    int max_batch = serial_max_request(mr);
    int *batch = malloc((size_t)tracers * sizeof *batch);
    int *chosen = malloc((size_t)max_batch * sizeof *chosen);
    size_t req_bytes = sizeof(request_head) + (size_t)max_batch * 2 * sizeof(float);
    unsigned char *req = malloc(req_bytes);
    if (!batch || !chosen || !req)
        abort();
    for (int k = 0; k < tracers; k++)
        batch[k] = mr->serial_batch;
    display_buffer db;
    display_buffer_init(&db, sh->display_inbox, sh->p.display_batch);
    db.frame = mr->frame;
    while (sim_running()) {
        camera c;
        rc_current_camera(sh, &c);
        t->visits++;
        rc_clear_tile(t);
        rc_take_points(sh, t);
        rc_project_points(sh, t, &c);
        rc_depth_test(sh, t);
        rc_display_tile(sh, t, &db);
        display_buffer_flush(&db);
        /* Chosen pixels lose their priority, so the next tracer is asked
         * for others. */
        rng jr = {sh->p.seed ^ (t->visits << 16)};
        int requested = 0;
        for (int k = 0; k < tracers; k++) {
            int want = serial_request_size(mr, k, batch, max_batch);
            if (want == 0)
                continue;
            int n = rc_choose_pixels(t, want, chosen);
            if (n == 0)
                continue;
            request_head *h = (request_head *)req;
            float *xy = (float *)(req + sizeof *h);
            for (int i = 0; i < n; i++) {
                int p = chosen[i];
                t->priority[p] = 0;
                xy[2 * i] = (float)(p % t->w + 0.25 + 0.5 * rng_uniform(&jr));
                xy[2 * i + 1] = (float)(p / t->w + 0.25 + 0.5 * rng_uniform(&jr));
            }
            h->cam = c;
            h->n = n;
            h->pad = 0;
            sim_post(mr->requests[k], req, sizeof *h + (size_t)n * 2 * sizeof(float));
            requested += n;
        }
        t->new_points = requested; /* the ageing counts what this frame asked for */
    }
    display_buffer_flush(&db);
    display_buffer_free(&db);
    free(batch);
    free(chosen);
    free(req);
}

/* vCPUs 1..R-1: trace what the front end asked for, send back points. */
void serial_tracer(method_run *mr, int r)
{
    rc_shared *sh = &mr->sh;
    sim_mailbox *in = mr->requests[r - 1];
    rc_point *out = malloc((size_t)serial_max_request(mr) * sizeof *out);
    if (!out)
        abort();
    while (sim_running()) {
        sim_msg *m = sim_take_all(in);
        if (!m) {
            sim_sleep_until(sim_now() + IDLE_WAIT);
            continue;
        }
        while (m) {
            sim_msg *next = m->next;
            const request_head *h = (const request_head *)m->data;
            const float *xy = (const float *)(m->data + sizeof *h);
            rc_region_begin(C_TRACE_RAYS);
            trace_counts tc = {0};
            for (int i = 0; i < h->n; i++) {
                trace_sample smp;
                trace_pixel(sh->s, &h->cam, xy[2 * i], xy[2 * i + 1], &smp, &tc);
                rc_make_point(sh, &h->cam, &smp, camera_dir(&h->cam, xy[2 * i], xy[2 * i + 1]),
                              &out[i]);
            }
            rc_charge_trace(&tc);
            /* fresh only if the front end still has the request's camera */
            camera now;
            rc_current_camera(sh, &now);
            for (int i = 0; i < h->n; i++)
                out[i].fresh = (uint8_t)camera_equal(&now, &h->cam);
            mr->serial_traced[r] += (uint64_t)h->n;
            sim_region_end(C_TRACE_RAYS, (uint64_t)h->n);
            sim_post(mr->front->inbox, out, (size_t)h->n * sizeof *out);
            sim_msg_free(m);
            m = next;
        }
    }
    free(out);
}
