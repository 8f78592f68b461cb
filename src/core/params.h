/* params.h - typed access to a cJSON object that remembers which keys were read, so the
 * loader can warn about unknown keys, and reports errors of meaning with the JSON path
 * (e.g. "primitives[3].bsdf") and the offending value. */
#ifndef PTPB_CORE_PARAMS_H
#define PTPB_CORE_PARAMS_H

#include <cjson/cJSON.h>

#include "core/spectrum.h"
#include "core/vec.h"
#include "ptpb.h"

/* The most distinct keys one object's parser looks up (a property of the code, not of the
 * input: every key comes from a parser's literal or key table). */
#define PARAMS_READ_MAX 96

struct params {
    const cJSON *obj;    /* borrowed */
    char path[256];      /* JSON path of obj, e.g. "media[0]" ("" for the root) */
    const char *file;    /* scene file name for messages */
    const char *read[PARAMS_READ_MAX]; /* the keys looked up (borrowed: literals, static tables) */
    int n_read;          /* entries of read; PARAMS_READ_MAX + 1 once it overflowed */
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
/* The member itself (or NULL), marked as used. key must outlive p (a literal). */
const cJSON *params_get(struct params *p, const char *key);
int params_has(const struct params *p, const char *key);
/* Warn (not fail) about every member that was never read and every repeated key, however
 * many members the object has; keys are shown cut to PARAMS_KEY_SHOW characters with
 * control bytes as '?', and after PARAMS_WARN_MAX warnings one line counts the rest. */
#define PARAMS_KEY_SHOW 60
#define PARAMS_WARN_MAX 16
void params_warn_unused(const struct params *p);
/* key as params shows it in messages: at most PARAMS_KEY_SHOW characters ("..." appended
 * when cut), control bytes replaced by '?'. buf holds PARAMS_KEY_SHOW + 4 bytes. */
const char *params_show_key(const char *key, char *buf, size_t size);
/* Error helper: "file: path.key: expected <expected>, got <value>" (value printed compactly,
 * truncated to about 60 characters). key may be NULL (the object itself). */
ptpb_status params_type_error(const struct params *p, const char *key, const char *expected,
                              const cJSON *value);
/* Error helper: "file: path.key: msg". */
ptpb_status params_error(const struct params *p, const char *key, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));

#endif
