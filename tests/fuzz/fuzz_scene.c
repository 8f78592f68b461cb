/* fuzz_scene.c - libFuzzer target: the scene loader with --set overrides.
 * Input: the scene's JSON text, then (after a NUL byte) at most 8 override lines
 * "key.path=value", as `ptpb info SCENE --set ...` gets them (control characters
 * become '?': an argument's own text may be quoted in a message, the scene's may not). Relative mesh paths are
 * read from an empty scratch directory, and the default path policy refuses absolute
 * ones, so no file outside it is opened. A loaded scene is summarised (ptpb info); a
 * failure must leave one message. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fuzz_util.h"
#include "ptpb.h"

#define MAX_OVERRIDES 8
#define MAX_INPUT (1 << 16)

static FILE *devnull;

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size > MAX_INPUT)
        return 0;
    if (!devnull && !(devnull = fopen("/dev/null", "w")))
        abort();
    char *text = malloc(size + 1);
    memcpy(text, data, size);
    text[size] = 0;
    size_t n = fuzz_split(data, size);
    const char *overrides[MAX_OVERRIDES];
    int n_overrides = 0;
    for (char *p = text + n + (n < size); n < size && *p && n_overrides < MAX_OVERRIDES;) {
        overrides[n_overrides++] = p;
        char *nl = strchr(p, '\n');
        if (nl)
            *nl = 0;
        for (char *c = p; *c; c++) /* as typed on a command line: messages may quote them */
            if ((unsigned char)*c < 0x20 || *c == 0x7f)
                *c = '?';
        if (!nl)
            break;
        p = nl + 1;
    }
    ptpb_scene_text src = {text, "fuzz.json", fuzz_scratch_dir()};
    ptpb_scene *scene = NULL;
    ptpb_error_clear();
    if (ptpb_scene_load_text(&src, overrides, n_overrides, devnull, &scene) == PTPB_OK) {
        ptpb_scene_print_info(scene, devnull);
        (void)ptpb_scene_film_bytes(scene);
        ptpb_scene_destroy(scene);
    } else {
        fuzz_check_message(ptpb_error_message());
    }
    ptpb_error_clear();
    free(text);
    return 0;
}
