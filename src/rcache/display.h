/* display.h - pixels on their way from a renderer to the display: each
 * renderer buffers the pixels it finishes and flushes them in batches (the
 * seed: "a local buffer flushed in batches"), so the cost of handing them
 * over is paid per batch, not per pixel. */
#ifndef RC_DISPLAY_H
#define RC_DISPLAY_H

#include <stdint.h>

#include "sim.h"
#include "vec.h"

typedef struct {
    uint32_t index; /* y * width + x */
    float rgb[3];
} rc_pixel;

/* Per-vCPU buffer of pixels on their way to the display. */
typedef struct {
    sim_msg *msg; /* the next batch, filled in place and posted as it is */
    rc_pixel *px; /* its data */
    int count, cap;
    sim_mailbox *to;
    /* The global pixel array the flush writes (the seed's renderers write
     * it themselves), for the cost; NULL: not charged. The post to the
     * display is only how the pixels travel in virtual-time order. */
    const float *frame;
} display_buffer;

void display_buffer_init(display_buffer *db, sim_mailbox *to, int cap);
/* Writes the batch into the frame (charged per run of pixels) and posts it. */
void display_buffer_flush(display_buffer *db);
/* Inline: a tile's display pushes every pixel of the tile. */
static inline void display_buffer_push(display_buffer *db, uint32_t index, vec3 rgb)
{
    rc_pixel *p = &db->px[db->count++];
    p->index = index;
    p->rgb[0] = (float)rgb.x, p->rgb[1] = (float)rgb.y, p->rgb[2] = (float)rgb.z;
    if (db->count == db->cap)
        display_buffer_flush(db);
}
/* A run of n pixels from index on, from cells of colour and a fourth lane:
 * a cell whose fourth lane is 0 is a hole, sent with the colour fill, or
 * not sent if fill is NULL. */
void display_buffer_push_cells(display_buffer *db, uint32_t index, const float (*cell)[4], int n,
                               const float *fill);
void display_buffer_free(display_buffer *db);

#endif
