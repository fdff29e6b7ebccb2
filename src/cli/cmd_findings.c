/* cmd_findings.c - `rcsim findings [--db FILE] [--ranges]`: each of the
 * seed's findings checked from a results database, one line each; with
 * --ranges, each checked again at both ends of every estimate's range
 * (from the sensitivity table). Reads only;
 * exits 0 whatever the verdicts, 2 on bad arguments or a file that is not
 * a results database. */
#include <stdio.h>
#include <string.h>

#include "cli.h"
#include "findings.h"
#include "results_db.h"

int cmd_findings(int argc, char **argv)
{
    const char *db_path = DB_DEFAULT_PATH;
    int ranges = 0;
    const cli_opt opts[] = {{"--db", CLI_VALUE, &db_path}, {"--ranges", CLI_SWITCH, &ranges},
                            {NULL, 0, NULL}};
    int parsed = cli_parse("findings", argc, argv, opts, NULL, 0);
    if (parsed)
        return cli_exit(parsed);
    rc_err err = {""};
    sqlite3 *db;
    if (db_open_readonly(db_path, &db, &err)) {
        fprintf(stderr, "rcsim findings: %s\n", err.msg);
        return 2;
    }
    int status = 0;
    if (!ranges) {
        if (findings_print(db, stdout) < 0) {
            fprintf(stderr, "rcsim findings: %s: %s\n", db_path, sqlite3_errmsg(db));
            status = 1;
        }
    } else if (findings_over_ranges(db, stdout, &err) < 0) {
        fprintf(stderr, "rcsim findings: %s: %s\n", db_path, err.msg);
        status = 1;
    }
    db_close(db);
    return status;
}
