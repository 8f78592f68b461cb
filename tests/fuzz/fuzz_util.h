/* fuzz_util.h - shared by the libFuzzer targets of tests/fuzz: a private scratch
 * directory (in /dev/shm when there is one) and writing bytes to a file in it. */
#ifndef PTPB_FUZZ_UTIL_H
#define PTPB_FUZZ_UTIL_H

#include <stddef.h>
#include <stdint.h>

/* The scratch directory of this process, made on the first call (aborts if it cannot). */
const char *fuzz_scratch_dir(void);
/* dir/name holding data[0 .. size); the path is written to path (PATH_MAX bytes). */
void fuzz_write_file(const char *name, const uint8_t *data, size_t size, char *path);
/* The position of the first NUL in data[0 .. size), or size. */
size_t fuzz_split(const uint8_t *data, size_t size);
/* Abort unless msg (an error message) is non-empty and has no control character. */
void fuzz_check_message(const char *msg);

#endif
