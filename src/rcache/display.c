/* display.c - the display buffers of display.h. */
#include "display.h"

#include <stdlib.h>

void display_buffer_init(display_buffer *db, sim_mailbox *to, int cap)
{
    db->cap = cap > 0 ? cap : 1;
    db->count = 0;
    db->to = to;
    db->frame = NULL;
    db->px = malloc((size_t)db->cap * sizeof *db->px);
    if (!db->px)
        abort();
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
    sim_post(db->to, db->px, (size_t)db->count * sizeof *db->px);
    db->count = 0;
    sim_syscall(); /* handing pixels to the display is where IRIX may migrate */
}

void display_buffer_free(display_buffer *db)
{
    free(db->px);
    db->px = NULL;
}
