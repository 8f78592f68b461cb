/* params.h - typed access to a cJSON object that remembers which keys were read, so the
 * loader can warn about unknown keys, and reports errors of meaning with the JSON path
 * (e.g. "primitives[3].bsdf") and the offending value. */
#ifndef PTPB_CORE_PARAMS_H
#define PTPB_CORE_PARAMS_H

#include <cjson/cJSON.h>

#include "core/spectrum.h"
#include "core/vec.h"
#include "ptpb.h"

struct params {
    const cJSON *obj;    /* borrowed */
    char path[256];      /* JSON path of obj, e.g. "media[0]" ("" for the root) */
    const char *file;    /* scene file name for messages */
    unsigned long long used; /* bit i: the i-th member was read (first 64 members) */
};

void params_init(struct params *p, const cJSON *obj, const char *file, const char *path);
/* Each getter: if the key is missing, stores the default and returns PTPB_OK; if present
 * but of the wrong type or out of range, sets the error (file: path.key: message, value)
 * and returns PTPB_ERR_SCENE. */
ptpb_status params_double(struct params *p, const char *key, double def, double *out);
ptpb_status params_double_min(struct params *p, const char *key, double def, double min, double *out);
ptpb_status params_int(struct params *p, const char *key, int def, int min, int *out);
ptpb_status params_bool(struct params *p, const char *key, int def, int *out);
ptpb_status params_string(struct params *p, const char *key, const char *def, const char **out);
/* Scalar (broadcast) or [r, g, b]; every component finite and >= min. */
ptpb_status params_rgb(struct params *p, const char *key, rgb def, double min, rgb *out);
ptpb_status params_vec3(struct params *p, const char *key, vec3 def, vec3 *out);
/* The member itself (or NULL), marked as used. */
const cJSON *params_get(struct params *p, const char *key);
int params_has(const struct params *p, const char *key);
/* Warn (not fail) about every member that was never read. */
void params_warn_unused(const struct params *p);
/* Error helper: "file: path.key: expected <expected>, got <value>" (value printed compactly,
 * truncated to about 60 characters). key may be NULL (the object itself). */
ptpb_status params_type_error(const struct params *p, const char *key, const char *expected,
                              const cJSON *value);
/* Error helper: "file: path.key: msg". */
ptpb_status params_error(const struct params *p, const char *key, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));

#endif
