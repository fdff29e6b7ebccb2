/* cmd_sweep.c - `rcsim sweep CONFIG [--set KEY=VALUE]... [--db FILE]
 * [--jobs N] [--native]`: every run the config lists, skipping those
 * already done, with progress on stderr when it is a terminal.
 * `--emit-jobs` prints the pending runs as commands instead, and
 * `--only HASH` runs the one run with that config hash (what an emitted
 * command does). The runs go through the harness's pool (sweep_pool.h);
 * sensitivity and validate ask for their sweeps through sweep_config. */
#include <assert.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "sweep.h"
#include "sweep_pool.h"


/* The index of the run whose config hash is hash, or -1. */
static int find_hash(const run_config *rcs, int n, int native, const char *hash)
{
    for (int p = 0; p < n; p++) {
        char h[20];
        record_run_hash(&rcs[p], native, h);
        if (strcmp(h, hash) == 0)
            return p;
    }
    return -1;
}

static int is_hash(const char *s)
{
    return strlen(s) == 16 && strspn(s, "0123456789abcdef") == 16;
}

/* Experiments one --emit-jobs can list (make paper has a dozen). */
#define MAX_CONFIGS 64

/* --emit-jobs: every config's runs loaded and their scenes checked before
 * anything is printed, then one job list for all (a run twin to an earlier
 * one joins its line). Returns the exit code. */
static int emit_jobs(sweep_job_list *jl, const char *const *configs)
{
    rc_err err = {""};
    int n = 0, total = 0, status = 2;
    while (configs[n])
        n++;
    jl->plans = calloc((size_t)n, sizeof *jl->plans);
    run_config **rcs = calloc((size_t)n, sizeof *rcs);
    sweep_scenes scenes = {NULL, 0, 0};
    if (!jl->plans || !rcs)
        goto out;
    for (int k = 0; k < n; k++, jl->nplans++) {
        sweep_experiment *pl = &jl->plans[k];
        pl->config = configs[k];
        if (sweep_load_runs(configs[k], jl->sets, jl->nsets, &rcs[k], &pl->npoints, &err)) {
            fprintf(stderr, "rcsim sweep: %s%s%s\n", n > 1 ? configs[k] : "", n > 1 ? ": " : "",
                    err.msg);
            goto out;
        }
        pl->rcs = rcs[k];
        total += pl->npoints;
    }
    for (int k = 0; k < n; k++) {
        const sweep_experiment *pl = &jl->plans[k];
        if (sweep_scenes_load(&scenes, pl->rcs, 0, pl->npoints, pl->npoints, total, NULL, &err)) {
            fprintf(stderr, "rcsim sweep: %s%s%s\n", n > 1 ? pl->config : "", n > 1 ? ": " : "",
                    err.msg);
            goto out;
        }
    }
    int bad = sweep_emit_jobs(jl, stdout, &err);
    if (bad) {
        fprintf(stderr, "rcsim sweep: %s\n", err.msg);
        status = bad == -2 ? 2 : 1;
        goto out;
    }
    for (int k = 0; k < n; k++) {
        const sweep_experiment *pl = &jl->plans[k];
        fprintf(stderr, "sweep: %s: %d runs, %d jobs emitted, %d joined to an earlier job (the "
                        "same run or its twin), %d already in %s\n", pl->config, pl->npoints,
                pl->pending, pl->twins, pl->npoints - pl->pending - pl->twins, jl->db_path);
    }
    status = 0;
out:
    sweep_scenes_free(&scenes);
    for (int k = 0; rcs && k < jl->nplans; k++)
        free(rcs[k]);
    free(rcs);
    free(jl->plans);
    return status;
}

/* One experiment's runs through the harness's pool, and its summary. */
static int run_config_sweep(const sweep_args *a, const char *config)
{
    rc_err err = {""};
    run_config *rcs = NULL;
    int npoints, status = 2;
    /* Every run is checked before the first one starts: a bad value
     * anywhere writes nothing. */
    if (sweep_load_runs(config, a->sets, a->nsets, &rcs, &npoints, &err)) {
        fprintf(stderr, "rcsim sweep: %s\n", err.msg);
        return 2;
    }
    sweep_request rq = {config, rcs, npoints, 0, npoints, a->native, a->db_path, a->jobs,
                        a->plan};
    if (a->only) {
        rq.first = find_hash(rcs, npoints, a->native, a->only);
        if (rq.first < 0) {
            fprintf(stderr, "rcsim sweep: %s: no run has config hash %s (was the config or a "
                            "--set changed after the jobs were emitted?)\n", config, a->only);
            goto out;
        }
        rq.end = rq.first + 1;
    }
    sweep_outcome t;
    if (sweep_pool_run(&rq, &t, &err)) {
        fprintf(stderr, "rcsim sweep: %s\n", err.msg);
        goto out;
    }
    if (t.interrupted) {
        fprintf(stderr, "\nrcsim sweep: interrupted: %d of %d runs done (%d now, %d before); "
                        "run the same sweep again to finish it\n",
                t.ran + t.skipped + t.copied, t.total, t.ran + t.copied, t.skipped);
        status = 130;
        goto out;
    }
    if (t.unfinished > 0)
        fprintf(stderr, "rcsim sweep: %s: %d of %d runs did not finish (a worker died); run the "
                        "same sweep again to finish them\n",
                config, t.unfinished, t.total);
    printf("sweep: %s: %d runs, %d run now, %d already done, %d copied from a twin, %d failed, "
           "%d unfinished\n",
           config, t.total, t.ran, t.skipped, t.copied, t.failed, t.unfinished);
    status = t.failed || t.unfinished ? 1 : 0;
out:
    free(rcs);
    return status;
}

int sweep_config(const sweep_args *a)
{
    if (a->emit) {
        sweep_job_list jl = {NULL, 0, a->sets, a->nsets, a->native, a->db_path, a->shard_dir};
        return emit_jobs(&jl, a->configs);
    }
    assert(a->configs[0] && !a->configs[1]);
    return run_config_sweep(a, a->configs[0]);
}

int cmd_sweep(int argc, char **argv)
{
    const char *db_path = DB_DEFAULT_PATH, *shard_dir = "results/shards", *only = NULL;
    int native = 0, emit = 0, status = 2;
    long jobs = 1;
    char **sets = calloc((size_t)argc + 1, sizeof *sets);
    rc_err err = {""};
    if (!sets)
        return 1;
    const char *jobs_text = NULL;
    cli_list set = {sets, 0};
    const cli_opt opts[] = {{"--set", CLI_LIST, &set},         {"--native", CLI_SWITCH, &native},
                            {"--db", CLI_VALUE, &db_path},     {"--emit-jobs", CLI_SWITCH, &emit},
                            {"--shard-dir", CLI_VALUE, &shard_dir}, {"--only", CLI_VALUE, &only},
                            {"--jobs", CLI_VALUE, &jobs_text}, {NULL, 0, NULL}};
    const char *configs[MAX_CONFIGS + 1] = {NULL};
    int parsed = cli_parse("sweep", argc, argv, opts, configs, MAX_CONFIGS);
    if (parsed) {
        status = cli_exit(parsed);
        goto out;
    }
    if (only && !is_hash(only)) {
        fprintf(stderr, "rcsim sweep: --only '%s': not a config hash (allowed: 16 "
                        "lower-case hex digits, as --emit-jobs prints)\n", only);
        goto out;
    }
    if (jobs_text && cli_long("--jobs", jobs_text, 1, 64, &jobs, &err)) {
        fprintf(stderr, "rcsim sweep: %s\n", err.msg);
        goto out;
    }
    if (!configs[0]) {
        fprintf(stderr, "rcsim sweep: CONFIG is required\n");
        cli_usage(stderr, cli_command_named("sweep"));
        goto out;
    }
    if (emit && jobs_text) {
        fprintf(stderr, "rcsim sweep: --jobs is not used with --emit-jobs: the jobs run as GNU "
                        "parallel runs them (its --jobs, or make's JOBS=)\n");
        goto out;
    }
    if (!emit && configs[1]) {
        fprintf(stderr, "rcsim sweep: '%s': one CONFIG only, unless with --emit-jobs\n",
                configs[1]);
        cli_usage(stderr, cli_command_named("sweep"));
        goto out;
    }
    sweep_args a = {configs, sets, set.n, native, db_path, shard_dir, only, (int)jobs, emit, 1};
    status = sweep_config(&a);
out:
    free(sets);
    return status;
}
