/* cmd_render.c - `rcsim render`: the fully ray-traced reference image. */
#include <stdio.h>
#include <string.h>

#include "cli.h"
#include "render.h"

#define MAX_SIDE 16384


/* What --stats prints: the tracer's work for the image, one "stat: NAME
 * VALUE" line each (the cost model charges these counts). */
static void print_stats(const trace_counts *c)
{
    double per_hit = c->patch_hits ? (double)c->newton / (double)c->patch_hits : 0.0;
    printf("stat: primary_rays %llu\n", (unsigned long long)c->primary);
    printf("stat: shadow_rays %llu\n", (unsigned long long)c->shadow);
    printf("stat: reflection_rays %llu\n", (unsigned long long)c->reflect);
    printf("stat: primary_hits %llu\n", (unsigned long long)c->primary_hits);
    printf("stat: patch_hits %llu\n", (unsigned long long)c->patch_hits);
    printf("stat: leaf_tests %llu\n", (unsigned long long)c->leaf_tests);
    printf("stat: newton_iterations %llu\n", (unsigned long long)c->newton);
    printf("stat: newton_iterations_per_hit %.3f\n", per_hit);
    printf("stat: newton_iterations_max %llu\n", (unsigned long long)c->newton_max);
}

int cmd_render(int argc, char **argv)
{
    const char *scene_path = NULL, *out = NULL, *wt = NULL, *ht = NULL, *tt = NULL;
    long w = 0, h = 0;
    double t = 0;
    rc_err err = {""};
    int stats = 0;
    const cli_opt opts[] = {{"--scene", CLI_VALUE, &scene_path}, {"--out", CLI_VALUE, &out},
                            {"--width", CLI_VALUE, &wt},         {"--height", CLI_VALUE, &ht},
                            {"--time", CLI_VALUE, &tt},          {"--stats", CLI_SWITCH, &stats},
                            {NULL, 0, NULL}};
    int parsed = cli_parse("render", argc, argv, opts, NULL, 0);
    if (parsed)
        return cli_exit(parsed);
    if ((wt && cli_long("--width", wt, 1, MAX_SIDE, &w, &err)) ||
        (ht && cli_long("--height", ht, 1, MAX_SIDE, &h, &err)) ||
        (tt && cli_double("--time", tt, 0, 1e9, &t, &err))) {
        fprintf(stderr, "rcsim render: %s\n", err.msg);
        return 2;
    }
    if (!scene_path || !out || !wt || !ht) {
        fprintf(stderr, "rcsim render: --scene, --width, --height and --out are required\n");
        cli_usage(stderr, cli_command_named("render"));
        return 2;
    }
    if (cli_output_path("--out", out, &err)) { /* before the tracing, not after */
        fprintf(stderr, "rcsim render: %s\n", err.msg);
        return 2;
    }
    scene s;
    if (scene_load(scene_path, &s, &err)) {
        fprintf(stderr, "rcsim render: %s\n", err.msg);
        return 2;
    }
    image im;
    if (image_alloc(&im, (int)w, (int)h, &err)) {
        fprintf(stderr, "rcsim render: %s\n", err.msg);
        scene_free(&s);
        return 1;
    }
    camera cam = camera_at(&s.path, t, (int)w, (int)h);
    trace_counts counts;
    render_image(&s, &cam, &im, render_host_cores(), &counts);
    int rc = image_write_png(&im, out, &err);
    if (rc)
        fprintf(stderr, "rcsim render: %s\n", err.msg);
    else
        printf("rendered %s: %ldx%ld, %llu primary rays, %llu shadow rays, %llu reflection "
               "rays\n",
               out, w, h, (unsigned long long)counts.primary, (unsigned long long)counts.shadow,
               (unsigned long long)counts.reflect);
    if (!rc && stats)
        print_stats(&counts);
    image_free(&im);
    scene_free(&s);
    return rc ? 1 : 0;
}
