/* camera.c - keyframe interpolation and primary ray directions. */
#include "camera.h"

#include <assert.h>

static double smoothstep(double s) { return s * s * (3.0 - 2.0 * s); }

static int keys_equal(const camera_key *a, const camera_key *b)
{
    return a->pos.x == b->pos.x && a->pos.y == b->pos.y && a->pos.z == b->pos.z &&
           a->look.x == b->look.x && a->look.y == b->look.y && a->look.z == b->look.z &&
           a->fov == b->fov;
}

/* Index i of the segment [keys[i], keys[i+1]] holding t, and the eased
 * fraction along it; -1 before the first key or after the last. */
static int segment_of(const camera_path *p, double t, double *frac)
{
    if (p->nkeys < 2 || !(t > p->keys[0].time) || !(t < p->keys[p->nkeys - 1].time))
        return -1;
    int i = 0;
    while (i + 2 < p->nkeys && t >= p->keys[i + 1].time)
        i++;
    double span = p->keys[i + 1].time - p->keys[i].time;
    /* the loader keeps key times increasing: t is inside a segment */
    assert(span > 0 && t >= p->keys[i].time && t < p->keys[i + 1].time);
    *frac = smoothstep((t - p->keys[i].time) / span);
    return i;
}

camera camera_look(vec3 pos, vec3 look, vec3 up_hint, double fov, double near, int w, int h)
{
    camera c;
    c.pos = pos;
    c.fwd = v_norm(v_sub(look, pos));
    c.right = v_norm(v_cross(c.fwd, up_hint));
    if (v_len(c.right) == 0.0) /* looking along up: any perpendicular will do */
        c.right = v_norm(v_cross(c.fwd, fabs(c.fwd.x) < 0.9 ? v3(1, 0, 0) : v3(0, 1, 0)));
    c.up = v_cross(c.right, c.fwd);
    c.tan_half = tan(fov * M_PI / 360.0);
    /* an orthonormal frame, whatever the keys: right and up unit length */
    assert(fabs(v_len(c.right) - 1) < 1e-9 && fabs(v_dot(c.right, c.fwd)) < 1e-9);
    c.near = near;
    c.width = w;
    c.height = h;
    return c;
}

camera_path camera_path_from(const camera_path *p, double t0)
{
    camera_path q = *p;
    for (int i = 0; i < q.nkeys; i++)
        q.keys[i].time -= t0;
    return q;
}

camera camera_at(const camera_path *p, double t, int width, int height)
{
    double s;
    int i = segment_of(p, t, &s);
    const camera_key *k;
    if (i < 0) {
        k = !(t > p->keys[0].time) ? &p->keys[0] : &p->keys[p->nkeys - 1];
        return camera_look(k->pos, k->look, p->up, k->fov, p->near, width, height);
    }
    const camera_key *a = &p->keys[i], *b = &p->keys[i + 1];
    vec3 pos = v_lerp(a->pos, b->pos, s), look = v_lerp(a->look, b->look, s);
    /* A half turn between two keys passes the look-at point through the
     * eye; there the view has no direction, so the nearer key's is kept. */
    if (!(v_len(v_sub(look, pos)) > 0)) {
        const camera_key *nearer = s < 0.5 ? a : b;
        look = v_add(pos, v_sub(nearer->look, nearer->pos));
    }
    return camera_look(pos, look, p->up, a->fov + (b->fov - a->fov) * s, p->near, width,
                       height);
}

int camera_moving(const camera_path *p, double t)
{
    double s;
    int i = segment_of(p, t, &s);
    return i >= 0 && !keys_equal(&p->keys[i], &p->keys[i + 1]);
}

vec3 camera_dir(const camera *c, double px, double py)
{
    assert(c->width > 0 && c->height > 0);
    double aspect = (double)c->width / (double)c->height;
    double sx = (2.0 * px / c->width - 1.0) * c->tan_half * aspect;
    double sy = (1.0 - 2.0 * py / c->height) * c->tan_half;
    return v_norm(v_add(c->fwd, v_add(v_mul(c->right, sx), v_mul(c->up, sy))));
}

static int vec_equal(vec3 a, vec3 b) { return a.x == b.x && a.y == b.y && a.z == b.z; }

int camera_equal(const camera *a, const camera *b)
{
    return vec_equal(a->pos, b->pos) && vec_equal(a->fwd, b->fwd) &&
           vec_equal(a->right, b->right) && vec_equal(a->up, b->up) &&
           a->tan_half == b->tan_half && a->near == b->near && a->width == b->width &&
           a->height == b->height;
}
