/* main.c - rcsim's command dispatch. Exit codes: 0 success, 2 bad input,
 * 1 failure while running. */
#include <stdio.h>
#include <string.h>

#include "cli.h"

static const char *usage =
    "usage: rcsim COMMAND [options]\n"
    "commands:\n"
    "  render --scene FILE --width W --height H --out FILE.png [--time T] [--stats]\n"
    "         trace the full image of the scene's camera at time T (default 0)\n"
    "  run CONFIG [--set KEY=VALUE]... [--db FILE] [--native] [--frames-dir DIR]\n"
    "         one experiment run, simulated (or --native: host threads, wall clock)\n"
    "  sweep CONFIG [--set KEY=VALUE]... [--db FILE] [--jobs N] [--native]\n"
    "         every run an experiment config lists; runs already done are skipped\n"
    "  sweep CONFIG --emit-jobs [--db FILE] [--shard-dir DIR] ...\n"
    "         one command per run not yet in FILE, each writing its own shard\n"
    "  merge OUT.db SHARD.db...\n"
    "         shards merged into OUT, runs deduplicated by config hash\n"
    "  calibrate [--out FILE] [--config FILE]\n"
    "         this host measured into a machine config (configs/machines/host.ini)\n"
    "  report [--db FILE] [--where SQL]\n"
    "         the runs in a results database (default results/results.db)\n"
    "  findings [--db FILE] [--ranges]\n"
    "         each of the seed's findings checked from the runs in the database\n"
    "  sensitivity CONFIG [--params KEY,...] [--db FILE] [--jobs N | --emit-jobs ...]\n"
    "         the runs again with each machine value at the ends of its range\n"
    "  validate [CONFIG] [--db FILE] [--repeats N]\n"
    "         the validate experiment natively and simulated, and the table of errors\n";

static const struct {
    const char *name;
    int (*run)(int argc, char **argv);
} commands[] = {
    {"render", cmd_render}, {"run", cmd_run},       {"sweep", cmd_sweep},
    {"calibrate", cmd_calibrate}, {"merge", cmd_merge}, {"report", cmd_report},
    {"findings", cmd_findings}, {"sensitivity", cmd_sensitivity},
    {"validate", cmd_validate},
};

int main(int argc, char **argv)
{
    cli_program = argv[0];
    if (argc < 2) {
        fputs(usage, stderr);
        return 2;
    }
    for (size_t i = 0; i < sizeof commands / sizeof commands[0]; i++)
        if (strcmp(argv[1], commands[i].name) == 0)
            return commands[i].run(argc - 2, argv + 2);
    if (strcmp(argv[1], "--help") == 0 || strcmp(argv[1], "help") == 0) {
        fputs(usage, stdout);
        return 0;
    }
    fprintf(stderr, "rcsim: unknown command '%s'\n%s", argv[1], usage);
    return 2;
}
