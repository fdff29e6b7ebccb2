/* cmd_keys.c - `rcsim keys [--markdown]`: every key an experiment, a
 * scene or a machine file may set, from the tables the loaders read
 * (run_config.c, scene_keys.c, machine.c). With --markdown it prints
 * configs/README.md, which a test holds to it. */
#include <stdio.h>
#include <string.h>

#include "cli.h"
#include "keydoc.h"
#include "machine.h"
#include "scene.h"

enum { KEYS_MAX = 256 };

typedef struct {
    const char *title, *folder, *intro;
    int (*docs)(key_doc *out, int max);
} key_group;

static const key_group groups[] = {
    {"Experiment keys", "configs/experiments/",
     "An experiment file's `[run]` section and its optional `[render_cache]`, `[display]`, "
     "`[frameless]` and `[serial_rc]` sections. A key may list several values (`vcpus = 1, 2, 4`): "
     "that is a sweep over their cross product, and `rcsim run` takes the first; a `[sweep]` "
     "section with `zip = section.key, ...` reads the lists side by side instead. `--set "
     "KEY=VALUE` overrides a key by its bare name or as `section.key`. An estimate's range is what "
     "`rcsim sensitivity` and `rcsim findings --ranges` vary.",
     run_key_docs},
    {"Scene keys", "configs/scenes/",
     "A scene names its geometry (`[bezier]` patches or a generated `[room]`), its materials "
     "(`[material NAME]`), lights (`[light NAME]`) and camera path. Only what it names is built.",
     scene_key_docs},
    {"Machine keys", "configs/machines/",
     "A machine file describes the simulated machine: its CPUs and nodes, its caches and memory, "
     "and the cycles of every operation the render cache reports (`[costs]`). Every key is "
     "required but `intervention_ns` and `intervention_line_ns`. Each value's comment gives its "
     "source, or says it is an estimate; an estimate's range is written after its value, `VALUE "
     "[LOW, HIGH]`, inside the key's limits, and is what `rcsim sensitivity` varies.",
     machine_key_docs},
};

static const char *const kind_names[] = {"integer", "number",    "number", "choice",
                                         "path",    "3 numbers", "word",   "keyframe"};

static void print_default(FILE *f, const key_doc *k)
{
    if (k->required == 1) {
        fputs("required", f);
    } else if (k->required == 2) {
        fputs("required (or size)", f);
    } else if (k->kind == KD_CHOICE) {
        fputs(k->names[(int)k->def], f);
    } else if (k->kind == KD_VEC3) {
        for (int i = 0; i < 3; i++)
            fprintf(f, "%s%.10g", i ? " " : "", k->def3 ? k->def3[i] : k->def);
    } else if (k->kind == KD_INT || k->kind == KD_REAL || k->kind == KD_REAL_OPEN) {
        fprintf(f, "%.10g", k->def);
    }
}

static void print_range(FILE *f, const key_doc *k)
{
    switch (k->kind) {
    case KD_INT:
    case KD_REAL:
        fprintf(f, "%.10g to %.10g", k->lo, k->hi);
        break;
    case KD_REAL_OPEN:
        fprintf(f, "over %.10g, under %.10g", k->lo, k->hi);
        break;
    case KD_VEC3:
        fprintf(f, "each %.10g to %.10g", k->lo, k->hi);
        break;
    case KD_KEYFRAME:
        fprintf(f, "time >= 0, fov over %.10g, under %.10g", k->lo, k->hi);
        break;
    case KD_CHOICE:
        for (int i = 0; k->names[i]; i++)
            fprintf(f, "%s%s", i ? ", " : "", k->names[i]);
        break;
    default:
        break;
    }
    if (k->estimate)
        fprintf(f, "; estimate %.10g to %.10g", k->est_lo, k->est_hi);
}

static void print_about(FILE *f, const key_doc *k)
{
    fputs(k->about, f);
    if (k->source)
        fprintf(f, " (%s)", k->source);
}

/* text as lines of at most width characters, broken at spaces. */
static void print_wrapped(FILE *f, const char *text, int width)
{
    while (*text) {
        int n = (int)strlen(text), cut = n;
        if (n > width) {
            cut = width;
            while (cut > 0 && text[cut] != ' ')
                cut--;
            if (cut == 0) /* one word longer than a line */
                for (cut = width; text[cut] && text[cut] != ' '; cut++)
                    ;
        }
        fprintf(f, "%.*s\n", cut, text);
        text += cut;
        while (*text == ' ')
            text++;
    }
}

static void print_markdown(FILE *f)
{
    fputs("# configs/ — experiments, machines and scenes\n\n", f);
    print_wrapped(
        f,
        "Every input rcsim reads is a file here: an experiment (`experiments/`, the runs of one "
        "study), a machine (`machines/`: the Origin 3800 at 32 to 512 CPUs, and this host as "
        "`rcsim calibrate` measured it), a scene (`scenes/`), and the Slurm batch script "
        "(`slurm/`). What the experiments reproduce is in the top README; how the scenes are "
        "built, in `src/README.md`; where the machine's numbers come from, in `model/README.md`.",
        74);
    fputc('\n', f);
    print_wrapped(f,
                  "This file is the output of `rcsim keys --markdown`, made from the tables the "
                  "loaders read, and a test fails when the two differ.",
                  74);
    fputc('\n', f);
    print_wrapped(f,
                  "A key's limits are what its loader accepts; a value outside them is refused "
                  "with the file, line and key.",
                  74);
    for (size_t g = 0; g < sizeof groups / sizeof groups[0]; g++) {
        key_doc d[KEYS_MAX];
        int n = groups[g].docs(d, KEYS_MAX);
        fprintf(f, "\n## %s (`%s`)\n\n", groups[g].title, groups[g].folder);
        print_wrapped(f, groups[g].intro, 74);
        fputc('\n', f);
        fputs("| section | key | type | default | limits | unit | what it is "
              "|\n|---|---|---|---|---|---|---|\n",
              f);
        for (int i = 0; i < n && i < KEYS_MAX; i++) {
            fprintf(f, "| %s | `%s` | %s | ", d[i].section, d[i].key, kind_names[d[i].kind]);
            print_default(f, &d[i]);
            fputs(" | ", f);
            print_range(f, &d[i]);
            fprintf(f, " | %s | ", d[i].unit);
            print_about(f, &d[i]);
            fputs(" |\n", f);
        }
    }
}

static void print_plain(FILE *f)
{
    for (size_t g = 0; g < sizeof groups / sizeof groups[0]; g++) {
        key_doc d[KEYS_MAX];
        int n = groups[g].docs(d, KEYS_MAX);
        fprintf(f, "%s%s (%s):\n", g ? "\n" : "", groups[g].title, groups[g].folder);
        for (int i = 0; i < n && i < KEYS_MAX; i++) {
            char name[160];
            snprintf(name, sizeof name, "[%s] %s", d[i].section, d[i].key);
            fprintf(f, "  %-36s %-9s default ", name, kind_names[d[i].kind]);
            print_default(f, &d[i]);
            fputs("; ", f);
            print_range(f, &d[i]);
            if (d[i].unit[0])
                fprintf(f, " %s", d[i].unit);
            fputs("\n      ", f);
            print_about(f, &d[i]);
            fputc('\n', f);
        }
    }
}

/* The estimates of one machine file with their ranges, as its loader
 * read and checked them. */
static int print_ranges(FILE *f, const char *path)
{
    rc_err err;
    run_machine *m = machine_load(path, &err);
    if (!m) {
        fprintf(stderr, "rcsim keys: %s\n", err.msg);
        return 2;
    }
    fprintf(f, "%s: %d estimates with a range (what rcsim sensitivity varies):\n", path,
            machine_range_count(m));
    for (int i = 0; i < machine_range_count(m); i++) {
        const machine_range *r = machine_range_at(m, i);
        char name[80];
        snprintf(name, sizeof name, "[%s] %s", r->section, r->key);
        fprintf(f, "  %-36s %.10g, range %.10g to %.10g (line %d)\n", name, r->value, r->lo,
                r->hi, r->line);
    }
    machine_free(m);
    return 0;
}

int cmd_keys(int argc, char **argv)
{
    int markdown = 0;
    const char *machine = NULL;
    const cli_opt opts[] = {{"--markdown", CLI_SWITCH, &markdown},
                            {"--machine", CLI_VALUE, &machine},
                            {NULL, 0, NULL}};
    int parsed = cli_parse("keys", argc, argv, opts, NULL, 0);
    if (parsed)
        return cli_exit(parsed);
    if (machine && markdown) {
        fprintf(stderr, "rcsim keys: --machine and --markdown: one at a time\n");
        return 2;
    }
    if (machine) {
        int st = print_ranges(stdout, machine);
        if (st)
            return st;
    } else if (markdown)
        print_markdown(stdout);
    else
        print_plain(stdout);
    return fflush(stdout) == 0 && !ferror(stdout) ? 0 : 1;
}
