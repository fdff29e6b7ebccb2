/* cmd_report.c - `rcsim report [--db FILE] [--where SQL]`: the runs in a
 * results database as a table. */
#include <stdio.h>
#include <string.h>

#include "cli.h"
#include "results_db.h"

int cmd_report(int argc, char **argv)
{
    const char *db_path = DB_DEFAULT_PATH, *where = NULL;
    const cli_opt opts[] = {{"--db", CLI_VALUE, &db_path}, {"--where", CLI_VALUE, &where},
                            {NULL, 0, NULL}};
    int parsed = cli_parse("report", argc, argv, opts, NULL, 0);
    if (parsed)
        return cli_exit(parsed);
    rc_err err = {""};
    sqlite3 *db;
    if (db_open_readonly(db_path, &db, &err)) { /* a report never writes */
        fprintf(stderr, "rcsim report: %s\n", err.msg);
        return 2;
    }
    int rc = db_report(db, where, stdout, &err);
    db_close(db);
    if (rc) {
        fprintf(stderr, "rcsim report: %s\n", err.msg);
        return 2;
    }
    return 0;
}
