/* cmd_validate.c - `rcsim validate [CONFIG] [--db FILE] [--repeats N]`:
 * the validate experiment (configs/experiments/validate.ini by default)
 * natively, each case repeated, and simulated on the machine it names,
 * then the validation table (validation.h) and its summary. Run after
 * `rcsim calibrate`, which fits that machine to the first case. */
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "cli.h"
#include "results_db.h"
#include "sweep.h"
#include "validation.h"

static const char *usage = "usage: rcsim validate [CONFIG] [--db FILE] [--repeats N]\n";

/* One sweep of config through cmd_sweep: natively with repetitions
 * 1..repeats ("1,2,3"), or simulated once. */
static int sweep_mode(const char *config, const char *db, int native, const char *reps)
{
    char *argv[8];
    int argc = 0;
    argv[argc++] = (char *)config;
    argv[argc++] = "--db";
    argv[argc++] = (char *)db;
    if (native) {
        argv[argc++] = "--native";
        argv[argc++] = "--set";
        argv[argc++] = (char *)reps;
    }
    argv[argc] = NULL;
    return cmd_sweep(argc, argv);
}

int cmd_validate(int argc, char **argv)
{
    char found[PATH_MAX + 64];
    const char *config = NULL, *db_path = DB_DEFAULT_PATH, *repeats_text = "3";
    const cli_opt opts[] = {{"--db", CLI_VALUE, &db_path}, {"--repeats", CLI_VALUE, &repeats_text},
                            {NULL, 0, NULL}};
    if (cli_parse("validate", usage, argc, argv, opts, &config, 1))
        return 2;
    if (!config)
        config = cli_validate_config(found, sizeof found);
    rc_err err = {""};
    long repeats;
    run_config *cases = NULL;
    int n = 0;
    if (cli_long("--repeats", repeats_text, 1, 100, &repeats, &err) ||
        db_check_target(db_path, &err) || sweep_load_runs(config, NULL, 0, &cases, &n, &err)) {
        fprintf(stderr, "rcsim validate: %s\n", err.msg);
        return 2;
    }
    char reps[640] = "repetition=1";
    for (long k = 2; k <= repeats; k++)
        snprintf(reps + strlen(reps), sizeof reps - strlen(reps), ",%ld", k);
    /* The first case once natively, unrecorded, before the measured runs:
     * the first run in a process takes page faults for every tile array
     * it touches, which the runs after it, reusing the heap, do not (the
     * same warm-up calibrate makes). */
    scene s;
    run_result warm;
    if (scene_load(cases[0].scene_path, &s, &err)) { /* bad input, as in run */
        fprintf(stderr, "rcsim validate: %s\n", err.msg);
        free(cases);
        return 2;
    }
    if (run_execute(&cases[0], &s, 1, NULL, &warm, &err)) {
        fprintf(stderr, "rcsim validate: %s\n", err.msg);
        scene_free(&s);
        free(cases);
        return 1;
    }
    run_result_free(&warm);
    scene_free(&s);
    int status = 0;
    for (int native = 1; native >= 0; native--) {
        int rc = sweep_mode(config, db_path, native, reps);
        if (rc == 130 || rc == 2) {
            free(cases);
            return rc;
        }
        status |= rc != 0;
    }
    sqlite3 *db;
    if (db_open(db_path, &db, &err)) {
        fprintf(stderr, "rcsim validate: %s\n", err.msg);
        free(cases);
        return 1;
    }
    long cores = sysconf(_SC_NPROCESSORS_ONLN);
    int ncal = 0;
    int t = val_table_write(db, cases, n, (int)repeats, cores > 0 ? (int)cores : 1, stdout, &ncal,
                            &err);
    db_close(db);
    if (t < 0)
        fprintf(stderr, "rcsim validate: %s\n", err.msg);
    else {
        printf("validate: %d cases (%d calibration, %d predictions) in the validation table of "
               "%s%s\n",
               n, ncal, n - ncal, db_path, t ? "; some runs are missing: run the same command again" : "");
    }
    free(cases);
    return status || t ? 1 : 0;
}
