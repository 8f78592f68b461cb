/* fuzz_util.c - scratch files for the libFuzzer targets (fuzz_util.h). */
#include "fuzz_util.h"

#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#define MAX_NAMES 8

static char scratch[PATH_MAX];
static const char *names[MAX_NAMES];
static int n_names;

static void remove_scratch(void)
{
    char path[PATH_MAX];
    for (int i = 0; i < n_names; i++) {
        snprintf(path, sizeof path, "%s/%s", scratch, names[i]);
        unlink(path);
    }
    rmdir(scratch);
}

const char *fuzz_scratch_dir(void)
{
    if (scratch[0])
        return scratch;
    const char *base = access("/dev/shm", W_OK) == 0 ? "/dev/shm" : "/tmp";
    snprintf(scratch, sizeof scratch, "%s/ptpb-fuzz-XXXXXX", base);
    if (!mkdtemp(scratch)) {
        perror("fuzz: mkdtemp");
        abort();
    }
    atexit(remove_scratch);
    return scratch;
}

void fuzz_write_file(const char *name, const uint8_t *data, size_t size, char *path)
{
    int known = 0;
    for (int i = 0; i < n_names; i++)
        known |= strcmp(names[i], name) == 0;
    if (!known && n_names < MAX_NAMES)
        names[n_names++] = name;
    snprintf(path, PATH_MAX, "%s/%s", fuzz_scratch_dir(), name);
    FILE *f = fopen(path, "wb");
    if (!f || (size && fwrite(data, 1, size, f) != size) || fclose(f) != 0) {
        perror(path);
        abort();
    }
}

size_t fuzz_split(const uint8_t *data, size_t size)
{
    const uint8_t *nul = memchr(data, 0, size);
    return nul ? (size_t)(nul - data) : size;
}

void fuzz_check_message(const char *msg)
{
    size_t n = strlen(msg);
    if (n == 0) {
        fprintf(stderr, "fuzz: a failure without a message\n");
        abort();
    }
    for (size_t i = 0; i < n; i++)
        if ((unsigned char)msg[i] < 0x20 && msg[i] != '\t') {
            fprintf(stderr, "fuzz: a control character in the message: %s\n", msg);
            abort();
        }
}
