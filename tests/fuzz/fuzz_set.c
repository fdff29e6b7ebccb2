/* fuzz_set.c - libFuzzer target: any bytes as the --set options of a run.
 *
 * Each line of the input is one --set argument, applied on top of a valid
 * config (tests/fuzz/base.ini, found next to this program's corpus or in
 * RCSIM_FUZZ_BASE): the key=value split, section.key names, the key table,
 * and then every lookup on the values they set. A loaded config or an
 * error message is fine; anything else is a bug. */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "run.h"

#define MAX_SETS 16

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    const char *base = getenv("RCSIM_FUZZ_BASE");
    if (!base)
        base = "tests/fuzz/base.ini";
    char *text = malloc(size + 1);
    if (!text)
        abort();
    memcpy(text, data, size);
    text[size] = '\0';
    char *sets[MAX_SETS];
    int nsets = 0;
    for (char *line = text; line && nsets < MAX_SETS;) {
        char *nl = strchr(line, '\n');
        if (nl)
            *nl = '\0';
        sets[nsets++] = line;
        line = nl ? nl + 1 : NULL;
    }
    run_config rc;
    rc_err err = {""};
    if (run_config_load(base, sets, nsets, &rc, &err) != 0 && !err.msg[0])
        abort();
    free(text);
    return 0;
}
