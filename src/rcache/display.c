/* display.c - the display buffers of display.h. */
#include "display.h"

#include <assert.h>
#include <stdlib.h>

/* An empty batch: a message the pixels are written into (rc_pixel needs
 * no more than the 8-byte alignment of a message's data). */
static void new_batch(display_buffer *db)
{
    db->msg = sim_msg_alloc((size_t)db->cap * sizeof *db->px);
    db->px = (rc_pixel *)(void *)db->msg->data;
}

void display_buffer_init(display_buffer *db, sim_mailbox *to, int cap)
{
    db->cap = cap > 0 ? cap : 1;
    db->count = 0;
    db->to = to;
    db->frame = NULL;
    new_batch(db);
}

void display_buffer_flush(display_buffer *db)
{
    if (db->count == 0)
        return;
    /* A batch is rows of tiles: each run of consecutive pixels is one
     * contiguous write into the frame, 12 bytes a pixel. */
    for (int i = 0; db->frame && i < db->count;) {
        int j = i + 1;
        while (j < db->count && db->px[j].index == db->px[j - 1].index + 1)
            j++;
        sim_access(&db->frame[(size_t)db->px[i].index * 3], (size_t)(j - i) * 3 * sizeof(float),
                   1);
        i = j;
    }
    sim_post_msg(db->to, db->msg, (size_t)db->count * sizeof *db->px);
    new_batch(db);
    db->count = 0;
    sim_syscall(); /* handing pixels to the display is where IRIX may migrate */
}

void display_buffer_push_cells(display_buffer *db, uint32_t index, const float (*cell)[4], int n,
                               const float *fill)
{
    /* Locals: a store of a pixel may alias the buffer's fields. Each cell
     * is written to the next slot, and counted only if it is sent, so
     * that a tile's holes cost no branch. */
    rc_pixel *px = db->px;
    const int cap = db->cap;
    int count = db->count;
    assert(count < cap);
    for (int x = 0; x < n; x++) {
        const int shown = cell[x][3] != 0;
        const float *rgb = shown || !fill ? cell[x] : fill;
        px[count].index = index + (uint32_t)x;
        px[count].rgb[0] = rgb[0], px[count].rgb[1] = rgb[1], px[count].rgb[2] = rgb[2];
        count += shown || fill;
        if (count == cap) {
            db->count = count;
            display_buffer_flush(db);
            count = db->count;
            px = db->px;
        }
    }
    db->count = count;
}

void display_buffer_free(display_buffer *db)
{
    sim_msg_free(db->msg);
    db->msg = NULL;
    db->px = NULL;
}
