/* mesh.c - triangle mesh building blocks for generated scenes. */
#include "mesh.h"

#include <assert.h>

#include "grow.h"
#include "hash.h"

#include <stdlib.h>
#include <string.h>

void mesh_init(mesh *m) { memset(m, 0, sizeof *m); }

void mesh_free(mesh *m)
{
    free(m->verts);
    free(m->tris);
    free(m->tri_mat);
    mesh_init(m);
}

unsigned mesh_vertex(mesh *m, vec3 p)
{
    float *grown = m->failed ? NULL
                             : rc_grow(m->verts, 3 * sizeof(float), m->nverts + 1, &m->cap_verts,
                                       1024);
    if (!grown) {
        m->failed = 1;
        return 0;
    }
    m->verts = grown;
    float *v = m->verts + 3 * m->nverts;
    v[0] = (float)p.x, v[1] = (float)p.y, v[2] = (float)p.z;
    return (unsigned)m->nverts++;
}

void mesh_tri(mesh *m, unsigned a, unsigned b, unsigned c, int mat)
{
    /* a triangle of vertices already made (or of none, once memory ran out) */
    assert(m->failed || (a < m->nverts && b < m->nverts && c < m->nverts));
    size_t cap = m->cap_tris;
    unsigned *grown = m->failed ? NULL
                                : rc_grow(m->tris, 3 * sizeof(unsigned), m->ntris + 1,
                                          &m->cap_tris, 1024);
    if (!grown) {
        m->failed = 1;
        return;
    }
    m->tris = grown;
    if (m->cap_tris != cap) {
        uint8_t *q = realloc(m->tri_mat, m->cap_tris);
        if (!q) {
            m->failed = 1;
            return;
        }
        m->tri_mat = q;
    }
    unsigned *t = m->tris + 3 * m->ntris;
    t[0] = a, t[1] = b, t[2] = c;
    m->tri_mat[m->ntris++] = (uint8_t)mat;
}

void mesh_quad(mesh *m, vec3 a, vec3 b, vec3 c, vec3 d, int mat)
{
    unsigned ia = mesh_vertex(m, a), ib = mesh_vertex(m, b);
    unsigned ic = mesh_vertex(m, c), id = mesh_vertex(m, d);
    mesh_tri(m, ia, ib, ic, mat);
    mesh_tri(m, ia, ic, id, mat);
}

void mesh_box(mesh *m, vec3 lo, vec3 hi, int mat)
{
    vec3 c[8];
    for (int i = 0; i < 8; i++)
        c[i] = v3(i & 1 ? hi.x : lo.x, i & 2 ? hi.y : lo.y, i & 4 ? hi.z : lo.z);
    static const int faces[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                                    {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
    for (int f = 0; f < 6; f++)
        mesh_quad(m, c[faces[f][0]], c[faces[f][1]], c[faces[f][2]], c[faces[f][3]], mat);
}

uint64_t mesh_hash(const mesh *m)
{
    uint64_t h = HASH_SEED;
    h = hash_bytes(h, m->verts, m->nverts * 3 * sizeof(float));
    h = hash_bytes(h, m->tris, m->ntris * 3 * sizeof(unsigned));
    h = hash_bytes(h, m->tri_mat, m->ntris);
    return h;
}
