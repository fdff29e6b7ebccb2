/* cmd_merge.c - `rcsim merge OUT.db SHARD.db...`: the shards of a sweep
 * that ran as separate jobs, merged into one results database. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "cli.h"
#include "results_db.h"


/* Every shard is checked against the schema, in a database held in
 * memory, before OUT is created or touched: a bad shard writes nothing. */
static int check_all(int nshards, char **shards)
{
    rc_err err = {""};
    sqlite3 *mem;
    if (db_open_scratch(&mem, &err)) {
        fprintf(stderr, "rcsim merge: %s\n", err.msg);
        return 1;
    }
    int status = 0;
    for (int i = 0; i < nshards && !status; i++)
        if (db_check_shard(mem, shards[i], &err)) {
            fprintf(stderr, "rcsim merge: %s\n", err.msg);
            status = 2;
        }
    db_close(mem);
    return status;
}

int cmd_merge(int argc, char **argv)
{
    /* the paths in order, through the one parser (for --help and a
     * misspelt option); argv keeps them as they were given */
    const char **words = calloc((size_t)argc + 1, sizeof *words);
    const cli_opt opts[] = {{NULL, 0, NULL}};
    int parsed = words ? cli_parse("merge", argc, argv, opts, words, argc) : 1;
    free(words);
    if (parsed)
        return cli_exit(parsed);
    if (argc < 1) {
        fprintf(stderr, "rcsim merge: an output database is required\n");
        cli_usage(stderr, cli_command_named("merge"));
        return 2;
    }
    /* OUT named again as a shard would wait on its own lock: refused at
     * once. (A shard named twice is merged once: the second adds nothing.) */
    struct stat out_st, sh;
    for (int i = 1; i < argc && stat(argv[0], &out_st) == 0; i++)
        if (stat(argv[i], &sh) == 0 && sh.st_dev == out_st.st_dev && sh.st_ino == out_st.st_ino) {
            fprintf(stderr, "rcsim merge: %s and %s are the same file (the output cannot be one "
                            "of its shards)\n",
                    argv[0], argv[i]);
            return 2;
        }
    int status = check_all(argc - 1, argv + 1);
    if (status)
        return status;
    rc_err err = {""};
    sqlite3 *db;
    int rc_open = db_open(argv[0], &db, &err);
    if (rc_open) {
        fprintf(stderr, "rcsim merge: %s\n", err.msg);
        return rc_open == -2 ? 2 : 1;
    }
    int added = 0, present = 0;
    for (int i = 1; i < argc && !status; i++)
        if (db_merge_shard(db, argv[i], &added, &present, &err)) {
            fprintf(stderr, "rcsim merge: %s\n", err.msg);
            status = 1;
        }
    db_close(db);
    printf("merge: %s: %d runs added from %d shards, %d already there\n", argv[0], added,
           argc - 1, present);
    return status;
}
