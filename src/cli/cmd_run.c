/* cmd_run.c - `rcsim run CONFIG [--set KEY=VALUE]... [--db FILE]
 * [--native] [--frames-dir DIR]`: one experiment run, its table on stdout
 * and its rows in the results database; on a terminal, a progress line on
 * stderr while a simulated run runs. */
#include <pthread.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "cli.h"
#include "record.h"
#include "sim.h"

/* ---- the progress line: on a terminal only, never in a pipe or a file ---- */

typedef struct {
    pthread_t thread;
    atomic_int stop;
    struct timespec t0;
    int shown;
} progress;

static double since(const struct timespec *t0)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)(t.tv_sec - t0->tv_sec) + 1e-9 * (double)(t.tv_nsec - t0->tv_nsec);
}

/* Twice a second: the virtual time reached against the duration, the
 * host time so far, and the rest at the rate so far. */
static void *progress_main(void *arg)
{
    progress *p = arg;
    const struct timespec tick = {0, 500000000L};
    while (!atomic_load(&p->stop)) {
        nanosleep(&tick, NULL);
        double reached, duration, host = since(&p->t0);
        sim_progress_seconds(&reached, &duration);
        if (!(duration > 0) || atomic_load(&p->stop))
            continue;
        if (reached > duration)
            reached = duration;
        char left[40] = "";
        if (reached > 0)
            snprintf(left, sizeof left, ", about %.0f s left", host * (duration - reached) / reached);
        fprintf(stderr, "\rrun: %.3f of %.3f virtual s, %.0f host s so far%s   ", reached,
                duration, host, left);
        p->shown = 1;
    }
    return NULL;
}

static void progress_start(progress *p, int native)
{
    memset(p, 0, sizeof *p);
    atomic_init(&p->stop, 0);
    clock_gettime(CLOCK_MONOTONIC, &p->t0);
    if (native || !isatty(2) || pthread_create(&p->thread, NULL, progress_main, p) != 0)
        atomic_store(&p->stop, 1);
}

/* Ends the line, so that what follows starts on its own. */
static void progress_stop(progress *p)
{
    if (atomic_exchange(&p->stop, 1))
        return;
    pthread_join(p->thread, NULL);
    if (p->shown)
        fprintf(stderr, "\n");
}


int cmd_run(int argc, char **argv)
{
    const char *config = NULL, *frames_dir = NULL, *db_path = DB_DEFAULT_PATH;
    int native = 0;
    cli_list set = {calloc((size_t)argc + 1, sizeof(char *)), 0};
    if (!set.items)
        return 1;
    int status = 2;
    const cli_opt opts[] = {{"--set", CLI_LIST, &set},
                            {"--native", CLI_SWITCH, &native},
                            {"--frames-dir", CLI_VALUE, &frames_dir},
                            {"--db", CLI_VALUE, &db_path},
                            {NULL, 0, NULL}};
    int parsed = cli_parse("run", argc, argv, opts, &config, 1);
    if (parsed) {
        status = cli_exit(parsed);
        goto out;
    }
    if (!config) {
        fprintf(stderr, "rcsim run: CONFIG is required\n");
        cli_usage(stderr, cli_command_named("run"));
        goto out;
    }
    rc_err err = {""};
    run_config rc;
    if (run_config_load(config, set.items, set.n, &rc, &err)) {
        fprintf(stderr, "rcsim run: %s\n", err.msg);
        goto out;
    }
    /* The scene is loaded (and so checked) before the database is
     * touched: bad input writes nothing. The run uses this same load. */
    scene s;
    if (scene_load(rc.scene_path, &s, &err)) {
        fprintf(stderr, "rcsim run: %s\n", err.msg);
        goto out;
    }
    /* the frames' folder too, before the database is touched */
    int bad_dir = frames_dir ? run_frames_dir(frames_dir, 0, &err) : 0;
    if (bad_dir) {
        fprintf(stderr, "rcsim run: %s\n", err.msg);
        scene_free(&s);
        status = bad_dir == -2 ? 2 : 1;
        goto out;
    }
    sqlite3 *db;
    int rc_open = db_open(db_path, &db, &err);
    if (rc_open) {
        fprintf(stderr, "rcsim run: %s\n", err.msg);
        scene_free(&s);
        status = rc_open == -2 ? 2 : 1;
        goto out;
    }
    record_outcome how;
    /* With the progress line on, the run's table waits in memory until
     * the line has ended, so that the two never interleave. */
    progress pg;
    progress_start(&pg, native);
    char *table = NULL;
    size_t table_len = 0;
    FILE *out = atomic_load(&pg.stop) ? NULL : open_memstream(&table, &table_len);
    int rc_run = record_run(&rc, &s, native, db, frames_dir, out ? out : stdout, &how, &err);
    progress_stop(&pg);
    if (out) {
        fclose(out);
        fwrite(table, 1, table_len, stdout);
        free(table);
    }
    db_close(db);
    scene_free(&s);
    if (rc_run) {
        fprintf(stderr, "rcsim run: %s\n", err.msg);
        status = rc_run == -2 ? 2 : 1;
    } else {
        if (how == RECORD_SKIPPED)
            printf("run: already in %s (same config hash); nothing to do\n", db_path);
        if (how == RECORD_COPIED)
            printf("run: copied in %s from the same run under another experiment's name (a "
                   "twin: the same config text but for the name); nothing run\n", db_path);
        if (how == RECORD_SKIPPED && frames_dir)
            fprintf(stderr, "rcsim run: --frames-dir %s: no frames written, the run did not run "
                            "(it is in %s already; name another --db to run it again)\n",
                    frames_dir, db_path);
        status = 0;
    }
out:
    free(set.items);
    return status;
}
