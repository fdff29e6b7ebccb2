/* cmd_calibrate.c - `rcsim calibrate [--out FILE] [--config FILE]`: this
 * host as a machine config. The calibration cases are the first run of the
 * validate experiment (configs/experiments/validate.ini) and the same run
 * on its other scenes and with other tiles (validation.h), each measured natively 3 times; the
 * other runs of that experiment are what the calibration then predicts. */
#include <errno.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "calibrate.h"
#include "cli.h"
#include "readfile.h"
#include "config.h"
#include "machine.h"
#include "rcache.h"
#include "sweep.h"
#include "validation.h"


/* The machine config the experiment names (resolved against its folder):
 * what calibrate writes, unless --out says otherwise. */
static int named_machine(const char *config, char *out, int outsz, rc_err *err)
{
    cfg_file cf;
    if (cfg_load(config, &cf, err))
        return -1;
    int rc = cfg_path(&cf, "run", "machine", 1, out, outsz, err);
    cfg_free(&cf);
    return rc;
}

/* The Origin's machine file, which sits beside the machine the
 * experiment names, wherever rcsim runs from. */
static void origin_beside(const char *machine, char *out, size_t n)
{
    const char *slash = strrchr(machine, '/');
    snprintf(out, n, "%.*sorigin3800-32.ini", slash ? (int)(slash - machine + 1) : 0, machine);
}

/* The calibration cases (validation.h) on the machine file at path. */
static int load_cases(const char *config, const char *path, run_config **cases, int *n,
                      rc_err *err)
{
    char abs[PATH_MAX], set[PATH_MAX + 16];
    if (!realpath(path, abs))
        return rc_fail(err, "%s: cannot find it: %s", path, strerror(errno));
    snprintf(set, sizeof set, "machine=%s", abs);
    char *sets[] = {set};
    run_config *all;
    int nall;
    if (sweep_load_runs(config, sets, 1, &all, &nall, err))
        return -1;
    *n = 0;
    for (int i = 0; i < nall && *n < CALIB_MAX_CASES; i++)
        if (val_is_calibration(&all[0], &all[i]))
            all[(*n)++] = all[i];
    *cases = all;
    return 0;
}

/* A case natively, REPEATS times, pooled: seconds and events summed, so
 * the fit meets their mean time per event. A first run goes before them,
 * unrecorded: the first run in a process takes page faults for every tile
 * array it touches (the kernel zeroing pages counts as the thread's CPU
 * time), which the runs after it, reusing the heap, do not. */
#define REPEATS 3
static int run_native(const run_config *rc, scene *s, run_result *pooled, rc_err *err)
{
    for (int r = -1; r < REPEATS; r++) {
        run_result one;
        if (run_execute(rc, s, 1, NULL, r ? &one : pooled, err))
            return -1;
        if (r < 0) {
            run_result_free(&one);
            continue;
        }
        if (!r)
            continue;
        for (int c = 0; c < C_COUNT; c++) {
            pooled->events[c] += one.events[c];
            pooled->seconds[c] += one.seconds[c];
        }
        run_result_free(&one);
    }
    for (int c = 0; c < C_COUNT; c++) /* as run.c has it, over the pool */
        pooled->rate[c] = pooled->seconds[c] > 0 ? (double)pooled->events[c] / pooled->seconds[c] : 0;
    return 0;
}

/* The cases measured natively, then the fit's passes on the provisional
 * machine file at prov, into cc. */
static int fit_cases(run_config *cases, int n, scene *s, const char *prov, calib_costs *cc,
                     rc_err *err)
{
    run_result native[CALIB_MAX_CASES];
    scene *scenes[CALIB_MAX_CASES];
    int measured = 0, bad = 0;
    calibrate_print_header(stdout);
    for (; measured < n && !bad; measured++) {
        fprintf(stderr, "calibrate: calibration case %d of %d (%s) natively, %d times...\n",
                measured + 1, n, cases[measured].scene_path, REPEATS);
        scenes[measured] = &s[measured];
        bad = run_native(&cases[measured], &s[measured], &native[measured], err) != 0;
        if (!bad) {
            char what[32];
            snprintf(what, sizeof what, "case %d measured", measured + 1);
            calibrate_print_rates(stdout, what, &native[measured]);
        }
    }
    if (bad)
        measured--;
    else
        bad = calibrate_passes(cases, scenes, native, n, prov, cc, stdout, err) != 0;
    for (int k = 0; k < measured; k++)
        run_result_free(&native[k]);
    return bad ? -1 : 0;
}

/* Everything is loaded and checked before the first measurement: the
 * output path, the experiment, its calibration cases and their scenes
 * (bad input: exit 2, nothing written). The fit works on a provisional
 * file in a private scratch folder; the output is written once, whole,
 * at the end, so a SIGINT, a kill or a failure mid-way leaves it as it
 * was. Regression test: test_hostile3 calibrate_writes_once_at_the_end. */
int cmd_calibrate(int argc, char **argv)
{
    char found[PATH_MAX + 64];
    const char *out = NULL, *config = cli_experiment_config("validate.ini", found, sizeof found);
    const cli_opt opts[] = {{"--out", CLI_VALUE, &out}, {"--config", CLI_VALUE, &config},
                            {NULL, 0, NULL}};
    int parsed = cli_parse("calibrate", argc, argv, opts, NULL, 0);
    if (parsed)
        return cli_exit(parsed);
    rc_err err = {""};
    host_memory hm;
    calib_costs cc;
    char machine[CFG_PATH_MAX], origin[CFG_PATH_MAX + 32];
    run_config *cases = NULL;
    int n = 0, loaded = 0, status = 2;
    scene s[CALIB_MAX_CASES];
    char dir[4096] = "", prov[4200] = "";
    if (named_machine(config, machine, sizeof machine, &err) || !(out = out ? out : machine) ||
        cli_output_path("--out", out, &err))
        goto fail;
    origin_beside(machine, origin, sizeof origin);
    /* the cost table to start from (and the ratios a fit keeps where its
     * cases cannot tell two ops apart): the Origin's (calibrate_start_costs) */
    if (load_cases(config, origin, &cases, &n, &err) ||
        calibrate_costs_of(cases[0].machine_path, &cc, NULL, &err))
        goto fail;
    calibrate_start_costs(&cc);
    for (; loaded < n; loaded++)
        if (scene_load(cases[loaded].scene_path, &s[loaded], &err))
            goto fail;
    if (scratch_dir(dir, sizeof dir, "calibrate", &err)) {
        status = 1;
        goto fail;
    }
    snprintf(prov, sizeof prov, "%s/host.ini", dir);
    status = 1;
    fprintf(stderr, "calibrate: measuring memory...\n");
    if (calibrate_memory(&hm)) {
        rc_fail(&err, "a memory measurement failed");
        goto fail;
    }
    printf("calibrate: beyond L2 %.1f ns (DRAM %.1f ns), L1 hit %.2f ns (%ld KB, %ld-way, %ld B "
           "lines), L2 hit %.2f ns (%ld KB, %ld-way, %ld B lines), %.2f GB/s (one core %.2f), "
           "lock %.1f ns, message %.1f ns, a line between cores %.1f ns, a message from the other "
           "core %.1f ns, 64 KB from the other core %.2f ns a line\n",
           hm.local_ns, hm.dram_ns, hm.l1_hit_ns, hm.l1_bytes >> 10, hm.l1_ways,
           hm.l1_line_bytes, hm.l2_hit_ns, hm.l2_bytes >> 10, hm.l2_ways, hm.line_bytes,
           hm.bandwidth_gbs, hm.stream_gbs, hm.lock_ns, hm.message_ns, hm.handoff_ns, hm.cross_message_ns,
           hm.cross_bulk_line_ns);
    if (calibrate_write(prov, &hm, &cc, op_names, OP_COUNT, &err))
        goto fail;
    /* the same cases on this host's machine: a host too small for them is
     * bad input too, found before any case runs */
    free(cases);
    cases = NULL;
    if (load_cases(config, prov, &cases, &n, &err)) {
        status = 2;
        goto fail;
    }
    if (fit_cases(cases, n, s, prov, &cc, &err) ||
        calibrate_write(out, &hm, &cc, op_names, OP_COUNT, &err))
        goto fail;
    printf("calibrate: wrote %s\n", out);
    status = 0;
fail:
    if (status)
        fprintf(stderr, "rcsim calibrate: %s\n", err.msg);
    for (int k = 0; k < loaded; k++)
        scene_free(&s[k]);
    free(cases);
    if (prov[0])
        unlink(prov);
    if (dir[0])
        rmdir(dir);
    return status;
}
