/* cmd_calibrate.c - `rcsim calibrate [--out FILE] [--config FILE]`: this
 * host as a machine config. The calibration case is the first run of the
 * validate experiment (configs/experiments/validate.ini); the other runs of
 * that experiment are what the calibration then predicts. */
#include <errno.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "calibrate.h"
#include "cli.h"
#include "config.h"
#include "machine.h"
#include "rcache.h"

static const char *usage = "usage: rcsim calibrate [--out FILE] [--config FILE]\n";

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

/* The cost table to start from: the Origin's, one cycle read as 1 ns. It
 * sits beside the machine the experiment names, wherever rcsim runs from. */
static int start_costs(const char *config, const char *machine, calib_costs *cc, rc_err *err)
{
    run_config rc;
    char set[CFG_PATH_MAX + 32];
    const char *slash = strrchr(machine, '/');
    snprintf(set, sizeof set, "machine=%.*sorigin3800-32.ini", slash ? (int)(slash - machine + 1) : 0,
             machine);
    char *sets[] = {set};
    if (run_config_load(config, sets, 1, &rc, err))
        return -1;
    run_machine *m = machine_load(rc.machine_path, err);
    if (!m)
        return -1;
    sim_config sc;
    machine_sim_config(m, &sc);
    machine_free(m);
    for (int i = 0; i < OP_COUNT; i++)
        cc->cycles[i] = sc.op_cycles[i] ? sc.op_cycles[i] : 1;
    return 0;
}

static int load_case(const char *config, const char *out, run_config *rc, rc_err *err)
{
    char abs[PATH_MAX], set[PATH_MAX + 16];
    if (!realpath(out, abs))
        return rc_fail(err, "%s: cannot find the file just written", out);
    snprintf(set, sizeof set, "machine=%s", abs);
    char *sets[] = {set};
    return run_config_load(config, sets, 1, rc, err);
}

static void print_rates(const char *what, const run_result *r)
{
    printf("%-22s", what);
    for (int c = 0; c < C_COUNT; c++)
        printf(" %12.4g", r->rate[c]);
    printf("\n");
}

int cmd_calibrate(int argc, char **argv)
{
    char found[PATH_MAX + 64];
    const char *out = NULL, *config = cli_validate_config(found, sizeof found);
    const cli_opt opts[] = {{"--out", CLI_VALUE, &out}, {"--config", CLI_VALUE, &config},
                            {NULL, 0, NULL}};
    if (cli_parse("calibrate", usage, argc, argv, opts, NULL, 0))
        return 2;
    rc_err err = {""};
    host_memory hm;
    calib_costs cc;
    char machine[CFG_PATH_MAX];
    if (named_machine(config, machine, sizeof machine, &err) || !(out = out ? out : machine) ||
        cli_output_path("--out", out, &err) || start_costs(config, machine, &cc, &err)) {
        fprintf(stderr, "rcsim calibrate: %s\n", err.msg);
        return 2;
    }
    fprintf(stderr, "calibrate: measuring memory...\n");
    if (calibrate_memory(&hm)) {
        fprintf(stderr, "rcsim calibrate: a memory measurement failed\n");
        return 1;
    }
    printf("calibrate: beyond L2 %.1f ns (DRAM %.1f ns), L2 hit %.2f ns (%ld KB, %ld-way, %ld B lines), %.2f GB/s, "
           "lock %.1f ns, message %.1f ns, a line between cores %.1f ns, a message from the other "
           "core %.1f ns\n",
           hm.local_ns, hm.dram_ns, hm.l2_hit_ns, hm.l2_bytes >> 10, hm.l2_ways, hm.line_bytes,
           hm.bandwidth_gbs, hm.lock_ns, hm.message_ns, hm.handoff_ns, hm.cross_message_ns);
    if (calibrate_write(out, &hm, &cc, op_names, OP_COUNT, &err)) {
        fprintf(stderr, "rcsim calibrate: %s\n", err.msg);
        return 1;
    }
    run_config rc;
    scene s;
    if (load_case(config, out, &rc, &err) || scene_load(rc.scene_path, &s, &err)) {
        fprintf(stderr, "rcsim calibrate: %s\n", err.msg);
        return 2;
    }
    /* the clock calibrate wrote (the passes below change only costs) */
    run_machine *m = machine_load(rc.machine_path, &err);
    if (!m) {
        fprintf(stderr, "rcsim calibrate: %s\n", err.msg);
        scene_free(&s);
        return 1;
    }
    sim_config sc;
    machine_sim_config(m, &sc);
    machine_free(m);
    double clock_hz = sc.clock_hz;
    run_result native, sim;
    fprintf(stderr, "calibrate: the calibration case natively...\n");
    int bad = run_execute(&rc, &s, 1, NULL, &native, &err);
    printf("%-22s", "component");
    for (int c = 0; c < C_COUNT; c++)
        printf(" %12s", component_names[c]);
    printf("\n");
    if (!bad)
        print_rates("measured (events/s)", &native);
    for (int pass = 0; pass < 3 && !bad; pass++) {
        if (load_case(config, out, &rc, &err) || run_execute(&rc, &s, 0, NULL, &sim, &err)) {
            bad = 1;
            break;
        }
        char what[32];
        snprintf(what, sizeof what, "predicted, pass %d", pass + 1);
        print_rates(what, &sim);
        if (pass < 2) {
            calibrate_fit(&native, &sim, clock_hz, OP_COUNT, &cc);
            bad = calibrate_write(out, &hm, &cc, op_names, OP_COUNT, &err) != 0;
        }
        run_result_free(&sim);
    }
    if (!bad)
        run_result_free(&native);
    scene_free(&s);
    if (bad) {
        fprintf(stderr, "rcsim calibrate: %s\n", err.msg);
        return 1;
    }
    printf("calibrate: wrote %s\n", out);
    return 0;
}
