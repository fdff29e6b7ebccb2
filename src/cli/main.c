/* main.c - rcsim's command dispatch. Exit codes: 0 success, 2 bad input,
 * 1 failure while running. */
#include <string.h>

#include "cli.h"

int main(int argc, char **argv)
{
    cli_program = argv[0];
    if (argc < 2) {
        cli_help_all(stderr);
        return 2;
    }
    if (strcmp(argv[1], "--help") == 0 || strcmp(argv[1], "-h") == 0) {
        cli_help_all(stdout);
        return 0;
    }
    const cli_command *c = cli_command_named(argv[1]);
    if (c)
        return c->run(argc - 2, argv + 2);
    cli_unknown_command(argv[1]);
    return 2;
}
