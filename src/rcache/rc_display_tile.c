/* rc_display_tile.c - display_tile: a tile's pixels to the display, a
 * hole filled from its neighbours (the seed, section 3). */
#include "rc_internal.h"

#include <math.h>
#include <string.h>

/* The entries of 16 bytes pad_tile lays out for a w x h tile: a cell a
 * padded pixel, four counts or holes, half a hole's colour. */
double rc_pad_entries(double w, double h)
{
    const double W = w + 2, ncell = W * (h + 2);
    const double ncount = (W + 1) * (h + 2), nmixed = w * h + 4;
    return ncell + ceil(ncount / 4) + ceil(nmixed / 4) + 2 * nmixed;
}

/* The tile's pixels with a border, in host scratch, one cell a pixel:
 * the point's colour and 1, or 0 0 0 0 for a pixel (or border) without a
 * point. A hole's eight neighbours are then fixed offsets, none outside
 * the tile, and the fourth lane of a weighted sum of cells is the sum of
 * the weights. */
typedef struct {
    v4f *cell;     /* (h + 2) rows of W = w + 2 */
    int32_t *left; /* (h + 2) rows of W + 1: a row's points left of each column */
    int32_t *mixed; /* the cells of the holes that have a neighbour, scan order */
    double (*mix)[4]; /* their colours (not v4d: the scratch is 16-byte aligned) */
} rc_padded;

static rc_padded pad_tile(const rc_shared *sh, const rc_tile *t, rc_scratch **sp)
{
    const int w = t->w, h = t->h, W = w + 2, ncell = W * (h + 2);
    const int ncount = (W + 1) * (h + 2), nmixed = w * h + 4;
    /* 16 bytes a scratch entry: a cell, four counts or holes, half a colour */
    rc_scratch *s = *sp = rc_scratch_for(sh, (int)rc_pad_entries(w, h));
    int32_t *block = s->code;
    rc_padded pd;
    pd.cell = (v4f *)(void *)block;
    pd.left = block + 4 * (size_t)ncell;
    pd.mixed = pd.left + 4 * (size_t)((ncount + 3) / 4);
    pd.mix = (double(*)[4])(void *)(pd.mixed + 4 * (size_t)((nmixed + 3) / 4));
    const v4f none = {0, 0, 0, 0};
    for (int q = 0; q < W; q++)
        pd.cell[q] = pd.cell[(h + 1) * W + q] = none;
    for (int c = 0; c <= W; c++) /* the border rows hold no point */
        pd.left[c] = pd.left[(h + 1) * (W + 1) + c] = 0;
    /* Without a branch on whether a pixel has a point: which pixels do is
     * a pattern the host's predictor does not learn. */
    static const float no_rgb[3] = {0, 0, 0};
    for (int y = 0; y < h; y++) {
        v4f *row = &pd.cell[(y + 1) * W];
        int32_t *cnt = &pd.left[(y + 1) * (W + 1)];
        const int32_t *pix = &t->pix_point[y * w];
        row[0] = row[W - 1] = none;
        cnt[0] = cnt[1] = 0;
        int32_t count = 0;
        for (int x = 0; x < w; x++) {
            const int has = pix[x] >= 0;
            const float *c = has ? t->points[pix[x]].rgb : no_rgb;
            row[x + 1] = (v4f){c[0], c[1], c[2], (float)has};
            count += has;
            cnt[x + 2] = count;
        }
        cnt[W] = count;
    }
    return pd;
}

/* Whether the tile's row y and both its neighbours hold no point: then
 * every pixel of it is a hole with no neighbour. */
static int row_alone(const rc_padded *pd, int W, int y)
{
    const int32_t *last = &pd->left[y * (W + 1) + W]; /* padded row y's total */
    return last[0] == 0 && last[W + 1] == 0 && last[2 * (W + 1)] == 0;
}

/* The holes with a neighbour, in scan order, into pd->mixed; returns how
 * many. Inside an empty region, the common case while the camera moves,
 * three subtractions of row counts say that no neighbour has a point. */
static int find_mixed(const rc_tile *t, rc_padded *pd)
{
    const int w = t->w, h = t->h, W = w + 2;
    int n = 0;
    for (int y = 0; y < h; y++) {
        const int32_t *above = &pd->left[y * (W + 1)], *here = above + W + 1,
                      *below = here + W + 1;
        if (row_alone(pd, W, y) || here[W] == w)
            continue; /* no point near any hole, or no hole */
        for (int x = 0; x < w; x++) {
            int q = (y + 1) * W + x + 1;
            /* window columns x..x+2 of the padded rows y..y+2 */
            int any = above[x + 3] - above[x] + here[x + 3] - here[x] + below[x + 3] - below[x];
            pd->mixed[n] = q; /* kept only if a hole with a neighbour (no branch) */
            n += (pd->cell[q][3] == 0) & (any != 0);
        }
    }
    return n;
}

/* A hole's colour: the 3x3 weighted average of the neighbours that have a
 * point, in the order dy = -1..1, dx = -1..1 without the centre (edge
 * neighbours weigh 2, corners 1). A missing neighbour adds colour 0 and
 * weight 0, which leaves the sums as they were (x + 0 is x for all x but
 * -0, and no sum starts at or reaches -0: colours are >= 0), so they are
 * those of a loop over the present neighbours alone. Four holes at a time,
 * each its own chain of additions, so that they overlap. Inlined into a
 * plain and an AVX2 copy (mix_holes chooses). */
static inline __attribute__((always_inline)) void mix_holes_body(rc_padded *pd, int n, int W)
{
    const int off[8] = {-W - 1, -W, -W + 1, -1, 1, W - 1, W, W + 1};
    static const double weight[8] = {1, 2, 1, 2, 2, 1, 2, 1};
    for (int i = n; i < n + 3; i++)
        pd->mixed[i] = pd->mixed[n - 1]; /* a short last group repeats its last */
    for (int i = 0; i < n; i += 4) {
        const v4f *a = &pd->cell[pd->mixed[i]], *b = &pd->cell[pd->mixed[i + 1]];
        const v4f *c = &pd->cell[pd->mixed[i + 2]], *d = &pd->cell[pd->mixed[i + 3]];
        v4d sa = {0, 0, 0, 0}, sb = sa, sc = sa, sd = sa;
        for (int k = 0; k < 8; k++) {
            sa = sa + __builtin_convertvector(a[off[k]], v4d) * weight[k];
            sb = sb + __builtin_convertvector(b[off[k]], v4d) * weight[k];
            sc = sc + __builtin_convertvector(c[off[k]], v4d) * weight[k];
            sd = sd + __builtin_convertvector(d[off[k]], v4d) * weight[k];
        }
        const v4d inv = 1.0 / (v4d){sa[3], sb[3], sc[3], sd[3]}; /* weights: all > 0 */
        const v4d ma = sa * inv[0], mb = sb * inv[1], mc = sc * inv[2], md = sd * inv[3];
        memcpy(pd->mix[i], &ma, sizeof ma);
        memcpy(pd->mix[i + 1], &mb, sizeof mb);
        memcpy(pd->mix[i + 2], &mc, sizeof mc);
        memcpy(pd->mix[i + 3], &md, sizeof md);
    }
}

__attribute__((noinline)) static void mix_holes_plain(rc_padded *pd, int n, int W)
{
    mix_holes_body(pd, n, W);
}

__attribute__((AVX2_TARGET, noinline)) static void mix_holes_avx2(rc_padded *pd, int n, int W)
{
    mix_holes_body(pd, n, W);
}

static void mix_holes(rc_padded *pd, int n, int W)
{
    if (n == 0)
        return;
    if (use_avx2())
        mix_holes_avx2(pd, n, W);
    else
        mix_holes_plain(pd, n, W);
}

/* Each mix into its hole's cell, with a fourth lane of 1: from here on a
 * cell is shown as it is if that lane is not 0. (The mixes were all made
 * from the cells as they were.) */
static void place_mixes(rc_padded *pd, int n)
{
    for (int i = 0; i < n; i++) {
        const double *m = pd->mix[i];
        pd->cell[pd->mixed[i]] = (v4f){(float)m[0], (float)m[1], (float)m[2], 1};
    }
}

/* Every pixel of the tile to the display: a pixel with a point shows its
 * colour, a hole with a neighbour its mix, a hole without one the hole
 * colour (or nothing, keeping the old). */
void rc_display_tile(rc_shared *sh, rc_tile *t, display_buffer *db)
{
    rc_region_begin(C_DISPLAY_TILE);
    const int w = t->w, h = t->h, W = w + 2;
    rc_scratch *sc;
    rc_padded pd = pad_tile(sh, t, &sc);
    const int nmixed = find_mixed(t, &pd);
    mix_holes(&pd, nmixed, W);
    place_mixes(&pd, nmixed);
    const float hole[3] = {(float)sh->p.hole_color.x, (float)sh->p.hole_color.y,
                           (float)sh->p.hole_color.z};
    uint64_t pushed = 0;
    for (int y = 0; y < h; y++) {
        if (sh->p.hole_keep && row_alone(&pd, W, y))
            continue; /* nothing to send */
        pushed += (uint64_t)w;
        const uint32_t index = (uint32_t)((t->y0 + y) * sh->width + t->x0);
        const float(*row)[4] = (const float(*)[4])(const void *)&pd.cell[(y + 1) * W + 1];
        display_buffer_push_cells(db, index, row, w, sh->p.hole_keep ? NULL : hole);
    }
    /* What the code did: every pixel laid out, the holes with a neighbour
     * mixed (a hole without one takes the hole colour, or is kept), and
     * the pixels of each row not skipped pushed. Natively (this host, 9
     * cases of both scenes, 8x8 to 64x64 tiles, still and turning) the
     * time fits 161 ns a call, 0.67 ns a pixel, 5.8 ns a mixed hole and
     * 6.2 ns a pushed pixel within 9%; a charge per hole, all alike,
     * missed by up to 58% (src/README.md). */
    sim_compute(OP_PIXEL_PAD, (uint64_t)w * h);
    sim_compute(OP_PIXEL_FILTER, (uint64_t)nmixed);
    sim_compute(OP_PIXEL_SEND, pushed);
    /* the padded cells and row counts built from the pixel map and the
     * shown points' colours (the cloud, read once), then the holes that
     * have a neighbour and their mixes */
    sim_access(t->pix_point, (size_t)w * h * sizeof *t->pix_point, 0);
    sim_access(t->points, (size_t)t->npoints * sizeof *t->points, 0);
    rc_scratch_access(sc, pd.cell, (size_t)W * (h + 2) * sizeof *pd.cell, 1);
    rc_scratch_access(sc, pd.left, (size_t)(W + 1) * (h + 2) * sizeof *pd.left, 1);
    if (nmixed) {
        rc_scratch_access(sc, pd.mixed, (size_t)(nmixed + 3) * sizeof *pd.mixed, 1);
        rc_scratch_access(sc, pd.mix, (size_t)nmixed * sizeof *pd.mix, 1);
    }
    sim_region_end(C_DISPLAY_TILE, (uint64_t)w * h);
}
