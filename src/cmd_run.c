/* cmd_run.c - `rcsim run CONFIG [--set KEY=VALUE]... [--native]
 * [--frames-dir DIR]`: one experiment run, summary on stdout. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "run.h"

static const char *usage =
    "usage: rcsim run CONFIG [--set KEY=VALUE]... [--native] [--frames-dir DIR]\n";

int cmd_run(int argc, char **argv)
{
    const char *config = NULL, *frames_dir = NULL;
    int native = 0, nsets = 0;
    char **sets = calloc((size_t)argc + 1, sizeof *sets);
    if (!sets)
        return 1;
    int status = 2;
    for (int i = 0; i < argc; i++) {
        const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
        if (strcmp(a, "--set") == 0 && v) {
            sets[nsets++] = argv[++i];
        } else if (strcmp(a, "--native") == 0) {
            native = 1;
        } else if (strcmp(a, "--frames-dir") == 0 && v) {
            frames_dir = argv[++i];
        } else if (strcmp(a, "--db") == 0) {
            fprintf(stderr, "rcsim run: --db: the results database is not built yet; results "
                            "are printed on stdout\n");
            goto out;
        } else if (a[0] != '-' && !config) {
            config = a;
        } else {
            fprintf(stderr, "rcsim run: unknown or incomplete option '%s'\n%s", a, usage);
            goto out;
        }
    }
    if (!config) {
        fprintf(stderr, "rcsim run: CONFIG is required\n%s", usage);
        goto out;
    }
    rc_err err = {""};
    run_config rc;
    if (run_config_load(config, sets, nsets, &rc, &err)) {
        fprintf(stderr, "rcsim run: %s\n", err.msg);
        goto out;
    }
    scene s;
    if (scene_load(rc.scene_path, &s, &err)) {
        fprintf(stderr, "rcsim run: %s\n", err.msg);
        goto out;
    }
    run_result r;
    if (run_execute(&rc, &s, native, frames_dir, &r, &err)) {
        fprintf(stderr, "rcsim run: %s\n", err.msg);
        status = 1;
    } else {
        run_print(&rc, &r, stdout);
        status = 0;
    }
    run_result_free(&r);
    scene_free(&s);
out:
    free(sets);
    return status;
}
