/* help.c - every command's usage, options and example, written once: the
 * dispatch in main.c, `rcsim help [COMMAND]`, `rcsim COMMAND --help`, the
 * usage printed after a bad argument, the suggestion for a misspelt
 * command or option, and the man page (`rcsim help --man`) all read this
 * table. */
#include "cli.h"

#include <string.h>

static const cli_option render_opts[] = {
    {"--scene", "FILE", "the scene config (configs/scenes/teapot.ini, room.ini)"},
    {"--width", "W", "the image's width in pixels (1 to 16384)"},
    {"--height", "H", "the image's height in pixels (1 to 16384)"},
    {"--out", "FILE.png", "the image to write, 8-bit RGB PNG"},
    {"--time", "T", "the time on the scene's camera path, in seconds (default 0)"},
    {"--stats", NULL, "print what the tracer counted (rays, patch and leaf tests)"},
    {NULL, NULL, NULL}};

static const cli_option run_opts[] = {
    {"--set", "KEY=VALUE", "a run key (or SECTION.KEY) for this run, over the config's; repeatable"},
    {"--db", "FILE", "the results database (default results/results.db)"},
    {"--native", NULL, "run on host threads and the wall clock, not the simulated machine"},
    {"--frames-dir", "DIR", "write every recorded frame there as a PNG, its reference beside it, "
                            "and frames.tsv (time, PSNR): what make movie encodes"},
    {NULL, NULL, NULL}};

static const cli_option sweep_opts[] = {
    {"--set", "KEY=VALUE[,VALUE...]", "over the config's; a list sweeps too; repeatable"},
    {"--db", "FILE", "the results database (default results/results.db)"},
    {"--jobs", "N", "worker processes (1 to 64, default 1)"},
    {"--native", NULL, "every run natively (host threads, wall clock)"},
    {"--emit-jobs", NULL, "print one shell command per run not yet in the database, for GNU "
                          "parallel or Slurm"},
    {"--shard-dir", "DIR", "with --emit-jobs: where each job writes its shard (default "
                           "results/shards)"},
    {"--only", "HASH", "only the run with this config hash (as emitted jobs run)"},
    {NULL, NULL, NULL}};

static const cli_option calibrate_opts[] = {
    {"--out", "FILE", "the machine file to write (default: the one the config names, "
                      "configs/machines/host.ini)"},
    {"--config", "FILE", "the experiment whose first case is fitted (default "
                         "configs/experiments/validate.ini)"},
    {NULL, NULL, NULL}};

static const cli_option report_opts[] = {
    {"--db", "FILE", "the results database (default results/results.db)"},
    {"--where", "SQL", "a condition on the runs table (one, read only)"},
    {NULL, NULL, NULL}};

static const cli_option keys_opts[] = {
    {"--markdown", NULL, "as configs/README.md: a table of each kind of file"},
    {"--machine", "FILE", "instead: that machine file's estimates, each with its range"},
    {NULL, NULL, NULL}};

static const cli_option findings_opts[] = {
    {"--db", "FILE", "the results database (default results/results.db)"},
    {"--ranges", NULL, "each finding at both ends of every estimate's range (from the "
                       "sensitivity table)"},
    {NULL, NULL, NULL}};

static const cli_option sensitivity_opts[] = {
    {"--params", "KEY,KEY,...", "the ranged machine values to vary (default: all)"},
    {"--set", "KEY=VALUE", "over the config's; repeatable"},
    {"--db", "FILE", "the results database (default results/results.db)"},
    {"--jobs", "N", "worker processes (1 to 64)"},
    {"--emit-jobs", NULL, "print the runs as shell commands instead (then run the same command "
                          "again for the table)"},
    {"--shard-dir", "DIR", "with --emit-jobs: where each job writes its shard"},
    {NULL, NULL, NULL}};

static const cli_option validate_opts[] = {
    {"--db", "FILE", "the results database (default results/results.db)"},
    {"--repeats", "N", "native rounds, every case once a round (1 to 100, default 3)"},
    {"--counts", NULL, "instead: the model's cache misses against Valgrind's cache simulation of "
                       "the same native runs, per component (validate-counts.ini by default), "
                       "into the table validation_counts"},
    {NULL, NULL, NULL}};

static const cli_option no_opts[] = {{NULL, NULL, NULL}};

static const cli_option help_opts[] = {
    {"--man", NULL, "print the manual page (roff) instead"},
    {NULL, NULL, NULL}};

const cli_command cli_commands[] = {
    {"render", "--scene FILE --width W --height H --out FILE.png [--time T] [--stats]",
     "trace the full image of a scene's camera at a time of its path", render_opts,
     "rcsim render --scene configs/scenes/teapot.ini --width 512 --height 512 --out teapot.png",
     cmd_render},
    {"run", "CONFIG [--set KEY=VALUE]... [--db FILE] [--native] [--frames-dir DIR]",
     "one experiment run (a config's first values), simulated or native, into the database",
     run_opts, "rcsim run configs/experiments/quickstart.ini --set vcpus=8", cmd_run},
    {"sweep",
     "CONFIG [--set KEY=VALUE]... [--db FILE] [--jobs N] [--native]\n"
     "CONFIG... [--set KEY=VALUE]... [--db FILE] --emit-jobs [--shard-dir DIR]",
     "every run an experiment config lists (its cross product), recorded as the experiment's "
     "plan; runs already done are skipped",
     sweep_opts, "rcsim sweep configs/experiments/fig4.ini --jobs 2", cmd_sweep},
    {"merge", "OUT.db [SHARD.db...]", "shard databases merged into OUT, runs deduplicated by "
                                      "config hash; with no shard, OUT is brought up to this "
                                      "rcsim's schema and run identities",
     no_opts, "rcsim merge results/results.db results/shards/paper/*.db", cmd_merge},
    {"calibrate", "[--out FILE] [--config FILE]",
     "this host measured and fitted into a machine config", calibrate_opts, "rcsim calibrate",
     cmd_calibrate},
    {"report", "[--db FILE] [--where SQL]", "the runs of a results database as a table",
     report_opts, "rcsim report --where \"experiment = 'quickstart'\"", cmd_report},
    {"findings", "[--db FILE] [--ranges]",
     "each of the seed's findings checked from the runs of its experiments' latest sweeps "
     "(matched by config hash), one line each",
     findings_opts, "rcsim findings --db results/results.db", cmd_findings},
    {"sensitivity",
     "CONFIG [--params KEY,KEY,...] [--set KEY=VALUE]... [--db FILE] [--jobs N]\n"
     "CONFIG [--params ...] [--set ...] [--db FILE] --emit-jobs [--shard-dir DIR]",
     "an experiment again with each estimate at both ends of its range: the machine file's "
     "ranged values, and the run keys with a range (the ray budget trace_fraction, 1% to 10%, "
     "and the render cache's other estimates)",
     sensitivity_opts,
     "rcsim sensitivity configs/experiments/sensitivity.ini --params local_ns,hop_ns --jobs 2",
     cmd_sensitivity},
    {"validate", "[CONFIG] [--db FILE] [--repeats N]\n[CONFIG] --counts [--db FILE]",
     "the validate experiment natively in rounds, the costs fitted to them, every case simulated, "
     "and the table of errors",
     validate_opts, "rcsim validate --db results/results.db", cmd_validate},
    {"keys", "[--markdown]\n--machine FILE",
     "every key an experiment, scene or machine file may set: section, type, default, limits, "
     "unit, and what it is with its source or estimate",
     keys_opts, "rcsim keys --markdown > configs/README.md", cmd_keys},
    {"help", "[COMMAND] [--man]", "this help, a command's, or the manual page", help_opts,
     "rcsim help sweep", cmd_help},
    {NULL, NULL, NULL, NULL, NULL, NULL},
};

const cli_command *cli_command_named(const char *name)
{
    for (const cli_command *c = cli_commands; c->name; c++)
        if (strcmp(c->name, name) == 0)
            return c;
    return NULL;
}

/* Edit distance between a and b (the first 63 characters), for
 * suggestions. */
static int distance(const char *a, const char *b)
{
    int la = (int)strnlen(a, 63), lb = (int)strnlen(b, 63), d[64][64];
    for (int i = 0; i <= la; i++)
        d[i][0] = i;
    for (int j = 0; j <= lb; j++)
        d[0][j] = j;
    for (int i = 1; i <= la; i++)
        for (int j = 1; j <= lb; j++) {
            int sub = d[i - 1][j - 1] + (a[i - 1] != b[j - 1]);
            int del = d[i - 1][j] + 1, ins = d[i][j - 1] + 1;
            d[i][j] = sub < del ? (sub < ins ? sub : ins) : (del < ins ? del : ins);
        }
    return d[la][lb];
}

const char *cli_nearest(const char *word, const char *const *choices, int n)
{
    const char *best = NULL;
    int best_d = 0, len = (int)strlen(word);
    for (int i = 0; i < n; i++) {
        int d = distance(word, choices[i]);
        if (!best || d < best_d)
            best = choices[i], best_d = d;
    }
    /* a suggestion only where the word is more like it than not */
    return best && best_d <= (len < 6 ? 2 : len / 3) ? best : NULL;
}

void cli_usage(FILE *f, const cli_command *c)
{
    fprintf(f, "usage: ");
    for (const char *line = c->synopsis; *line;) {
        size_t n = strcspn(line, "\n");
        fprintf(f, "%srcsim %s %.*s\n", line == c->synopsis ? "" : "       ", c->name, (int)n,
                line);
        line += n + (line[n] == '\n');
    }
    fprintf(f, "(rcsim %s --help: every option)\n", c->name);
}

void cli_help(FILE *f, const cli_command *c)
{
    cli_usage(f, c);
    fprintf(f, "\n%s.\n\noptions:\n", c->summary);
    for (const cli_option *o = c->options; o->flag; o++) {
        char left[64];
        snprintf(left, sizeof left, "%s%s%s", o->flag, o->arg ? " " : "", o->arg ? o->arg : "");
        fprintf(f, "  %-28s %s\n", left, o->what);
    }
    fprintf(f, "  %-28s %s\n", "--help", "print this help");
    fprintf(f, "\nexample:\n  %s\n", c->example);
}

void cli_help_all(FILE *f)
{
    fprintf(f, "usage: rcsim COMMAND [options]   (rcsim help COMMAND: its options)\n"
               "exit codes: 0 success, 2 bad input (nothing written), 1 a failure while "
               "running\n\ncommands:\n");
    for (const cli_command *c = cli_commands; c->name; c++)
        fprintf(f, "  %-12s %s\n", c->name, c->summary);
}

/* s with roff's special characters escaped (a backslash, a leading dot
 * or quote). */
static void roff(FILE *f, const char *s)
{
    if (*s == '.' || *s == '\'')
        fputs("\\&", f);
    for (; *s; s++)
        if (*s == '\\')
            fputs("\\e", f);
        else if (*s == '-')
            fputs("\\-", f);
        else
            fputc(*s, f);
}

void cli_man(FILE *f)
{
    fputs(".TH RCSIM 1 \"\" \"rcsim\" \"User Commands\"\n.ad l\n.SH NAME\nrcsim \\- the parallel "
          "render cache on a simulated SGI Origin 3800\n.SH SYNOPSIS\n.B rcsim\n.I COMMAND\n"
          "[options]\n.SH DESCRIPTION\nrcsim runs the render cache of Reinhard, Shirley and "
          "Hansen's Parallel Point Reprojection on real threads inside a discrete-event "
          "simulation of the Origin 3800, records its runs in an SQLite results database, and "
          "checks the paper's findings from them. Exit codes: 0 success, 2 bad input (nothing "
          "written), 1 a failure while running.\n.SH COMMANDS\n",
          f);
    for (const cli_command *c = cli_commands; c->name; c++) {
        fprintf(f, ".SS %s\n", c->name);
        for (const char *line = c->synopsis; *line;) {
            size_t n = strcspn(line, "\n");
            char buf[512];
            snprintf(buf, sizeof buf, "rcsim %s %.*s", c->name, (int)n, line);
            fputs(".PP\n.B ", f);
            roff(f, buf);
            fputc('\n', f);
            line += n + (line[n] == '\n');
        }
        fputs(".PP\n", f);
        roff(f, c->summary);
        fputs(".\n", f);
        for (const cli_option *o = c->options; o->flag; o++) {
            fputs(".TP\n.B ", f);
            roff(f, o->flag);
            if (o->arg) {
                fputs(" ", f);
                roff(f, o->arg);
            }
            fputc('\n', f);
            roff(f, o->what);
            fputc('\n', f);
        }
        fputs(".PP\nExample:\n.PP\n.RS\n", f);
        roff(f, c->example);
        fputs("\n.RE\n", f);
    }
}

int cmd_help(int argc, char **argv)
{
    int man = 0;
    const char *name = NULL;
    const cli_opt opts[] = {{"--man", CLI_SWITCH, &man}, {NULL, 0, NULL}};
    int p = cli_parse("help", argc, argv, opts, &name, 1);
    if (p)
        return cli_exit(p);
    if (man) {
        cli_man(stdout);
        return 0;
    }
    if (!name) {
        cli_help_all(stdout);
        return 0;
    }
    const cli_command *c = cli_command_named(name);
    if (!c) {
        cli_unknown_command(name);
        return 2;
    }
    cli_help(stdout, c);
    return 0;
}

void cli_unknown_command(const char *name)
{
    const char *names[64];
    int n = 0;
    for (const cli_command *c = cli_commands; c->name && n < 64; c++)
        names[n++] = c->name;
    const char *near = cli_nearest(name, names, n);
    fprintf(stderr, "rcsim: unknown command '%s'", name);
    if (near)
        fprintf(stderr, "; did you mean '%s'?", near);
    fprintf(stderr, "\n");
    cli_help_all(stderr);
}
