/* fuzz_patch.c - libFuzzer target: any bytes as a patch file, read by both
 * parsers (.bpt and POV-Ray bicubic_patch). Each must return patches or a
 * message; a crash, leak or sanitizer report is a bug. */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "patch_io.h"

static void parse(int (*parser)(const char *, const char *, bezier_patch **, int *, rc_err *),
                  const char *text)
{
    bezier_patch *patches = NULL;
    int count = 0;
    rc_err err = {""};
    if (parser("fuzz", text, &patches, &count, &err) == 0) {
        if (count < 0 || (count > 0 && !patches))
            abort();
        free(patches);
    } else if (!err.msg[0]) {
        abort();
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    char *text = malloc(size + 1);
    if (!text)
        abort();
    memcpy(text, data, size);
    text[size] = '\0';
    parse(patch_parse_bpt, text);
    parse(patch_parse_pov, text);
    free(text);
    return 0;
}
