/* bench_trace.c - ray throughput of rcsim's tracer against a bare Embree
 * loop over the same rays, one host thread, both scenes.
 *
 * rcsim's path: camera ray, nearest hit, then per light a shadow ray and
 * Phong shading, with counting (trace.c). The bare loop casts the same
 * primary rays and the same shadow rays (same origins, offsets and lights)
 * one at a time and does nothing else. The ratio of the two times is the
 * overhead of shading and bookkeeping, less for the room what rcsim's
 * packets of 8 shadow rays gain over single rays; the target for the room
 * is at most 1.3. Each figure is a median over rounds of the four passes
 * run back to back. */
#include <stdio.h>
#include <string.h>

#include "bench.h"
#include "bezier_geom.h"
#include "render.h"
#include "scene.h"

static void set_ray(struct RTCRay *r, vec3 o, vec3 d, float tnear, float tfar)
{
    memset(r, 0, sizeof *r);
    r->org_x = (float)o.x, r->org_y = (float)o.y, r->org_z = (float)o.z;
    r->dir_x = (float)d.x, r->dir_y = (float)d.y, r->dir_z = (float)d.z;
    r->tnear = tnear;
    r->tfar = tfar;
    r->mask = ~0u;
}

typedef struct {
    double primary_s, shadow_s;
    long primary, shadow;
} bare_result;

/* The bare loop. Shadow rays are timed apart from primary ones by
 * running the primary pass alone first. */
static bare_result bare_embree(const scene *s, const camera *c, int with_shadows)
{
    bare_result r = {0, 0, 0, 0};
    double t0 = bench_now();
    for (int y = 0; y < c->height; y++)
        for (int x = 0; x < c->width; x++) {
            trace_context tc;
            trace_context_init(&tc);
            struct RTCRayHit rh;
            vec3 d = camera_dir(c, x + 0.5, y + 0.5);
            set_ray(&rh.ray, c->pos, d, (float)c->near, INFINITY);
            rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
            rtcIntersect1(s->rtc, &tc.rtc, &rh);
            r.primary++;
            if (!with_shadows || rh.hit.geomID == RTC_INVALID_GEOMETRY_ID)
                continue;
            vec3 n = v_norm(v3(rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z));
            if (v_dot(n, d) > 0)
                n = v_mul(n, -1.0);
            vec3 start = v_add(v_add(c->pos, v_mul(d, rh.ray.tfar)), v_mul(n, s->eps));
            /* as trace.c: a shadow ray does not test the leaf it starts on */
            tc.skip_leaf = s->bezier.nleaves && rh.hit.geomID == s->bezier_geom
                               ? (long)rh.hit.primID
                               : -1;
            for (int i = 0; i < s->nlights; i++) {
                vec3 tl = v_sub(s->lights[i].pos, start);
                double dist = v_len(tl);
                vec3 l = v_norm(tl);
                if (!(v_dot(n, l) > 0))
                    continue;
                struct RTCRay sr;
                set_ray(&sr, start, l, 0.0f, (float)(dist * (1.0 - 1e-7)));
                rtcOccluded1(s->rtc, &tc.rtc, &sr);
                r.shadow++;
            }
        }
    r.primary_s = bench_now() - t0;
    return r;
}

static double rcsim_render(const scene *s, const camera *c, image *im, trace_counts *tc)
{
    double t0 = bench_now();
    render_image(s, c, im, 1, tc);
    return bench_now() - t0;
}

static void bench_scene(const char *name, const char *path, int side)
{
    scene s;
    rc_err err;
    if (scene_load(path, &s, &err)) {
        fprintf(stderr, "%s\n", err.msg);
        return;
    }
    camera c = camera_at(&s.path, 0, side, side);
    image im;
    image_alloc(&im, side, side, &err);
    trace_counts full = {0}, prim = {0};
    /* warm up caches and Embree's lazy state */
    rcsim_render(&s, &c, &im, &full);
    /* This host's speed drifts by up to half in spells of seconds, so the
     * four passes of a round run back to back and each figure is a median
     * of per-round values: a time, a difference of two times (the shadow
     * rays' share) or a ratio. A shadow share is only a difference of two
     * noisy times: where the median of the differences is not above 0,
     * the rate is not measurable here, and is printed as such. */
    enum { ROUNDS = 5 };
    double tp[ROUNDS], ts[ROUNDS], bp[ROUNDS], bs[ROUNDS], ratio[ROUNDS];
    bare_result br = {0, 0, 0, 0};
    const int nl = s.nlights;
    for (int i = 0; i < ROUNDS; i++) {
        double t_full = rcsim_render(&s, &c, &im, &full);
        s.nlights = 0; /* rcsim's path without shadow rays: primary cost only */
        tp[i] = rcsim_render(&s, &c, &im, &prim);
        s.nlights = nl;
        bare_result p = bare_embree(&s, &c, 0);
        br = bare_embree(&s, &c, 1);
        bp[i] = p.primary_s;
        ts[i] = t_full - tp[i];
        bs[i] = br.primary_s - p.primary_s;
        ratio[i] = t_full / br.primary_s;
    }
    if ((long)full.shadow != br.shadow)
        fprintf(stderr, "bench: warning: %s shadow rays differ: rcsim %llu, bare %ld\n", name,
                (unsigned long long)full.shadow, br.shadow);
    printf("bench: %s_primary_rcsim %.3f Mrays/s\n", name,
           full.primary / bench_median(tp, ROUNDS) * 1e-6);
    printf("bench: %s_primary_embree %.3f Mrays/s\n", name,
           br.primary / bench_median(bp, ROUNDS) * 1e-6);
    if (full.shadow) {
        const char *who[2] = {"rcsim", "embree"};
        double share[2] = {bench_median(ts, ROUNDS), bench_median(bs, ROUNDS)};
        for (int k = 0; k < 2; k++) {
            if (share[k] > 0)
                printf("bench: %s_shadow_%s %.3f Mrays/s\n", name, who[k],
                       full.shadow / share[k] * 1e-6);
            else
                printf("bench: %s_shadow_%s n/a Mrays/s (full pass minus primary pass: %.1f ms, "
                       "median of %d; below this host's noise)\n",
                       name, who[k], share[k] * 1e3, ROUNDS);
        }
    }
    printf("bench: %s_rays_per_pixel %.2f rays\n", name,
           (double)(full.primary + full.shadow) / full.primary);
    printf("bench: %s_overhead_ratio %.3f x (median of %d rounds)\n", name,
           bench_median(ratio, ROUNDS), ROUNDS);
    image_free(&im);
    scene_free(&s);
}

int main(void)
{
    bench_scene("teapot", "configs/scenes/teapot.ini", 512);
    bench_scene("room", "configs/scenes/room.ini", 256);
    return 0;
}
