/* fuzz_config.c - libFuzzer target: any bytes as an experiment config.
 *
 * The input is written to build/fuzz/ (the loader reads files, with the
 * line numbers and relative paths that come with them; from there
 * "../../configs/..." reaches the repository's configs, as from
 * tests/fuzz/, so seeds can name real machine files) and loaded as a run
 * config, which runs inih, every typed and ranged lookup, the unknown-key
 * check and the machine file it names. The only acceptable outcomes are a
 * loaded config or an error message; a crash, leak or sanitizer report is
 * a bug. */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <unistd.h>

#include "run.h"

static char path[64];

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (!path[0])
        snprintf(path, sizeof path, "build/fuzz/input-%d.ini", (int)getpid());
    FILE *f = fopen(path, "wb");
    if (!f || fwrite(data, 1, size, f) != size || fclose(f) != 0)
        abort();
    run_config rc;
    rc_err err = {""};
    if (run_config_load(path, NULL, 0, &rc, &err) != 0 && !err.msg[0])
        abort(); /* a refusal must say why */
    return 0;
}
