/* sweep_emit.c - a sweep as a list of shell commands, one per run not yet
 * in the target database, for GNU parallel or a Slurm job array.
 *
 * Each command is `rcsim sweep CONFIG [--set ...] --only HASH --db SHARD`:
 * the job expands the same sweep and runs the one point with that config
 * hash into a shard database of its own. Naming the run by hash rather
 * than by index means a config edited after the jobs were emitted gives a
 * clear error instead of running some other point.
 *
 * A run whose twin (the same run under another experiment's name,
 * db_merge.c) is pending too is not run twice: its command follows the
 * twin's on the same line, `A && B`, with the same shard, where B finds A
 * done and copies it. */
#include "cli.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "grow.h"
#include "record.h"
#include "results_db.h"

/* Writes s to out, in single quotes unless it is plainly safe. */
static void put_quoted(FILE *out, const char *s)
{
    if (*s && strspn(s, "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789"
                        "_./=,:+-@%") == strlen(s)) {
        fputs(s, out);
        return;
    }
    fputc('\'', out);
    for (; *s; s++)
        if (*s == '\'')
            fputs("'\\''", out);
        else
            fputc(*s, out);
    fputc('\'', out);
}

/* The config's file name without folder and .ini, for shard names. */
static void config_stem(const char *config, char *out, size_t n)
{
    const char *base = strrchr(config, '/');
    snprintf(out, n, "%s", base ? base + 1 : config);
    char *dot = strrchr(out, '.');
    if (dot && strcmp(dot, ".ini") == 0)
        *dot = '\0';
}

/* The target database, read only, or NULL if it does not exist yet (then
 * every run is pending). */
static int open_target(const char *db_path, sqlite3 **db, rc_err *err)
{
    *db = NULL;
    int bad = db_check_target(db_path, err); /* refuses another program's file */
    if (bad)
        return bad;
    if (db_open_readonly(db_path, db, err)) /* absent, or no runs yet: all pending */
        *db = NULL;
    return 0;
}

/* A pending run: its plan, index and hash, its config text, and the part
 * of it its twins share (NULL: a native run, never a twin). */
typedef struct {
    int plan, p;
    char hash[20];
    char *text;
    const char *twin; /* in text (db_twin_text) */
    int joined;       /* already on an earlier run's line */
} pending_run;

/* The command of one run, without a line end. */
static void put_command(const sweep_job_list *jl, const pending_run *r, const char *shard,
                        FILE *out)
{
    put_quoted(out, cli_program);
    fputs(" sweep ", out);
    put_quoted(out, jl->plans[r->plan].config);
    for (int k = 0; k < jl->nsets; k++) {
        fputs(" --set ", out);
        put_quoted(out, jl->sets[k]);
    }
    if (jl->native)
        fputs(" --native", out);
    fprintf(out, " --only %s --db ", r->hash);
    put_quoted(out, shard);
}

/* The runs of every plan that db does not hold yet, in order. */
static int collect_pending(const sweep_job_list *jl, sqlite3 *db, pending_run **out, int *n,
                           rc_err *err)
{
    int cap = 0;
    *out = NULL;
    *n = 0;
    for (int k = 0; k < jl->nplans; k++)
        for (int p = 0; p < jl->plans[k].npoints; p++) {
            char *text = run_config_text(&jl->plans[k].rcs[p], jl->native);
            char hash[20];
            record_hash_hex(text, hash);
            int done = db ? db_has_run(db, hash, err) : 0;
            if (done < 0 && strstr(err->msg, "no such table"))
                done = 0; /* a target without the schema yet holds no runs */
            if (done) {
                free(text);
                if (done < 0)
                    return -1;
                continue;
            }
            RC_GROW_OR_ABORT(*out, *n, cap, 64);
            pending_run *r = &(*out)[(*n)++];
            r->plan = k, r->p = p, r->joined = 0;
            memcpy(r->hash, hash, sizeof hash);
            r->text = text;
            r->twin = db_twin_text(text);
        }
    return 0;
}

int sweep_emit_jobs(sweep_job_list *jl, FILE *out, rc_err *err)
{
    sqlite3 *db;
    int bad = open_target(jl->db_path, &db, err);
    if (bad)
        return bad;
    pending_run *runs;
    int n;
    int status = collect_pending(jl, db, &runs, &n, err);
    for (int i = 0; !status && i < n; i++) {
        if (runs[i].joined)
            continue;
        char stem[256], shard[1024];
        config_stem(jl->plans[runs[i].plan].config, stem, sizeof stem);
        snprintf(shard, sizeof shard, "%s/%s-%06d-%s.db", jl->shard_dir, stem, runs[i].p + 1,
                 runs[i].hash);
        put_command(jl, &runs[i], shard, out);
        jl->plans[runs[i].plan].pending++;
        /* a twin runs after it, in the same shard, and copies it there */
        for (int j = i + 1; runs[i].twin && j < n; j++) {
            if (runs[j].joined || !runs[j].twin || strcmp(runs[j].twin, runs[i].twin) != 0)
                continue;
            fputs(" && ", out);
            put_command(jl, &runs[j], shard, out);
            runs[j].joined = 1;
            jl->plans[runs[j].plan].twins++;
        }
        fputc('\n', out);
    }
    for (int i = 0; i < n; i++)
        free(runs[i].text);
    free(runs);
    sqlite3_close(db);
    return status;
}
