/* params.c - typed access to the members of one JSON object of a scene file.
 *
 * Every getter looks its key up among the object's members (case-sensitive, first match
 * wins), marks the member as read and checks its type and range. Errors of meaning are
 * reported once through error_set as "file: path.key: expected <what>, got <value>", the
 * value printed compactly (numbers that cJSON turned into inf print as inf) and cut to
 * about 60 characters. params_warn_unused then names every member nobody read.
 * A member counts as read when its key was looked up (the parsers' keys are literals, so
 * the list of keys read is bounded by the code, not by the input); any number of members is
 * checked, duplicates are found by sorting the names (O(n log n)), and the warnings are
 * capped at PARAMS_WARN_MAX per object. */
#include "core/params.h"

#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/status.h"

#define VALUE_MAX_CHARS 60

/* A bounded string builder: appends stop silently when the buffer is full. */
struct sbuf {
    char *s;
    size_t cap, len;
};

static void put(struct sbuf *b, const char *t)
{
    while (*t && b->len + 1 < b->cap)
        b->s[b->len++] = *t++;
    b->s[b->len] = 0;
}

static void put_number(struct sbuf *b, double v)
{
    char tmp[40];
    if (isnan(v))
        snprintf(tmp, sizeof tmp, "nan");
    else if (isinf(v))
        snprintf(tmp, sizeof tmp, v > 0 ? "inf" : "-inf");
    else {
        snprintf(tmp, sizeof tmp, "%.15g", v);
        if (strtod(tmp, NULL) != v)
            snprintf(tmp, sizeof tmp, "%.17g", v);
    }
    put(b, tmp);
}

static void put_value(struct sbuf *b, const cJSON *v);

static void put_children(struct sbuf *b, const cJSON *v, int object)
{
    put(b, object ? "{" : "[");
    for (const cJSON *c = v->child; c && b->len + 1 < b->cap; c = c->next) {
        if (c != v->child)
            put(b, ", ");
        if (object) {
            put(b, "\"");
            put(b, c->string ? c->string : "");
            put(b, "\": ");
        }
        put_value(b, c);
    }
    put(b, object ? "}" : "]");
}

static void put_value(struct sbuf *b, const cJSON *v)
{
    if (!v) {
        put(b, "nothing");
    } else if (cJSON_IsNumber(v)) {
        put_number(b, v->valuedouble);
    } else if (cJSON_IsArray(v) || cJSON_IsObject(v)) {
        put_children(b, v, cJSON_IsObject(v));
    } else {
        char *text = cJSON_PrintUnformatted(v); /* strings come back quoted and escaped */
        put(b, text ? text : "?");
        free(text);
    }
}

/* The value as it reads in the file, cut to about VALUE_MAX_CHARS characters. */
static const char *format_value(const cJSON *v, char *buf, size_t size)
{
    char tmp[256];
    struct sbuf b = {tmp, sizeof tmp, 0};
    tmp[0] = 0;
    put_value(&b, v);
    if (strlen(tmp) > VALUE_MAX_CHARS)
        strcpy(tmp + VALUE_MAX_CHARS - 3, "...");
    snprintf(buf, size, "%s", tmp);
    return buf;
}

static void full_path(const struct params *p, const char *key, char *out, size_t n)
{
    if (!key || !*key)
        snprintf(out, n, "%s", p->path);
    else if (!p->path[0])
        snprintf(out, n, "%s", key);
    else
        snprintf(out, n, key[0] == '[' ? "%s%s" : "%s.%s", p->path, key);
}

void params_init(struct params *p, const cJSON *obj, const char *file, const char *path)
{
    p->obj = obj;
    p->file = file ? file : "";
    snprintf(p->path, sizeof p->path, "%s", path ? path : "");
    p->n_read = 0;
}

static void mark_read(struct params *p, const char *key)
{
    for (int i = 0; i < p->n_read && i < PARAMS_READ_MAX; i++)
        if (p->read[i] == key || strcmp(p->read[i], key) == 0)
            return;
    if (p->n_read < PARAMS_READ_MAX)
        p->read[p->n_read++] = key;
    else
        p->n_read = PARAMS_READ_MAX + 1; /* overflowed: params_warn_unused stays silent */
}

static int was_read(const struct params *p, const char *key)
{
    for (int i = 0; i < p->n_read && i < PARAMS_READ_MAX; i++)
        if (strcmp(p->read[i], key) == 0)
            return 1;
    return 0;
}

const char *params_show_key(const char *key, char *buf, size_t size)
{
    size_t i = 0, o = 0;
    if (!size)
        return "";
    for (; key && key[i] && i < PARAMS_KEY_SHOW && o + 1 < size; i++) {
        unsigned char ch = (unsigned char)key[i];
        buf[o++] = ch < 0x20 || ch == 0x7f ? '?' : (char)ch;
    }
    if (key && key[i] && o + 4 <= size)
        memcpy(buf + o, "...", 3), o += 3;
    buf[o] = 0;
    return buf;
}

ptpb_status params_error(const struct params *p, const char *key, const char *fmt, ...)
{
    char msg[1024], where[512];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    full_path(p, key, where, sizeof where);
    if (!where[0])
        return error_set(PTPB_ERR_SCENE, "%s: %s", p->file, msg);
    return error_set(PTPB_ERR_SCENE, "%s: %s: %s", p->file, where, msg);
}

ptpb_status params_type_error(const struct params *p, const char *key, const char *expected,
                              const cJSON *value)
{
    char text[VALUE_MAX_CHARS + 8];
    return params_error(p, key, "expected %s, got %s", expected, format_value(value, text, sizeof text));
}

/* The first member named key, and its position among the members. */
static const cJSON *find(const struct params *p, const char *key, int *index)
{
    int i = 0;
    if (!cJSON_IsObject(p->obj))
        return NULL;
    for (const cJSON *c = p->obj->child; c; c = c->next, i++)
        if (c->string && strcmp(c->string, key) == 0) {
            *index = i;
            return c;
        }
    return NULL;
}

const cJSON *params_get(struct params *p, const char *key)
{
    int i;
    const cJSON *v = find(p, key, &i);
    if (v)
        mark_read(p, key);
    return v;
}

int params_has(const struct params *p, const char *key)
{
    int i;
    return find(p, key, &i) != NULL;
}

ptpb_status params_double(struct params *p, const char *key, double def, double *out)
{
    const cJSON *v = params_get(p, key);
    if (!v) {
        *out = def;
        return PTPB_OK;
    }
    if (!cJSON_IsNumber(v))
        return params_type_error(p, key, "a number", v);
    if (!isfinite(v->valuedouble))
        return params_type_error(p, key, "a finite number", v);
    *out = v->valuedouble;
    return PTPB_OK;
}

ptpb_status params_double_min(struct params *p, const char *key, double def, double min, double *out)
{
    const cJSON *v = params_get(p, key);
    if (!v) {
        *out = def;
        return PTPB_OK;
    }
    if (!cJSON_IsNumber(v) || !isfinite(v->valuedouble) || v->valuedouble < min) {
        char what[64];
        snprintf(what, sizeof what, "a number >= %g", min);
        return params_type_error(p, key, what, v);
    }
    *out = v->valuedouble;
    return PTPB_OK;
}

ptpb_status params_int(struct params *p, const char *key, int def, int min, int *out)
{
    const cJSON *v = params_get(p, key);
    if (!v) {
        *out = def;
        return PTPB_OK;
    }
    double d = cJSON_IsNumber(v) ? v->valuedouble : NAN;
    if (!isfinite(d) || d != floor(d) || d < min || d > INT_MAX) {
        char what[64];
        snprintf(what, sizeof what, "an integer >= %d", min);
        return params_type_error(p, key, what, v);
    }
    *out = (int)d;
    return PTPB_OK;
}

ptpb_status params_bool(struct params *p, const char *key, int def, int *out)
{
    const cJSON *v = params_get(p, key);
    if (!v) {
        *out = def;
        return PTPB_OK;
    }
    if (!cJSON_IsBool(v))
        return params_type_error(p, key, "true or false", v);
    *out = cJSON_IsTrue(v);
    return PTPB_OK;
}

ptpb_status params_string(struct params *p, const char *key, const char *def, const char **out)
{
    const cJSON *v = params_get(p, key);
    if (!v) {
        *out = def;
        return PTPB_OK;
    }
    if (!cJSON_IsString(v))
        return params_type_error(p, key, "a string", v);
    *out = v->valuestring;
    return PTPB_OK;
}

/* Reads a number or an array of exactly three numbers into c[3]; 0 if the shape is wrong. */
static int read_triple(const cJSON *v, double c[3])
{
    if (cJSON_IsNumber(v)) {
        c[0] = c[1] = c[2] = v->valuedouble;
        return 1;
    }
    if (!cJSON_IsArray(v) || cJSON_GetArraySize(v) != 3)
        return 0;
    int i = 0;
    for (const cJSON *e = v->child; e; e = e->next, i++) {
        if (!cJSON_IsNumber(e))
            return 0;
        c[i] = e->valuedouble;
    }
    return 1;
}

ptpb_status params_rgb(struct params *p, const char *key, rgb def, double min, rgb *out)
{
    const cJSON *v = params_get(p, key);
    double c[3] = {0, 0, 0};
    if (!v) {
        *out = def;
        return PTPB_OK;
    }
    int ok = read_triple(v, c), finite = 1;
    for (int i = 0; ok && i < 3; i++) {
        finite = finite && isfinite(c[i]);
        ok = isfinite(c[i]) && c[i] >= min;
    }
    if (!ok) {
        char what[96];
        if (isinf(min))
            snprintf(what, sizeof what, "a %snumber or [r, g, b]", finite ? "" : "finite ");
        else
            snprintf(what, sizeof what, "a %snumber >= %g or [r, g, b]", finite ? "" : "finite ", min);
        return params_type_error(p, key, what, v);
    }
    *out = rgb_make(c[0], c[1], c[2]);
    return PTPB_OK;
}

ptpb_status params_vec3(struct params *p, const char *key, vec3 def, vec3 *out)
{
    const cJSON *v = params_get(p, key);
    double c[3] = {0, 0, 0};
    if (!v) {
        *out = def;
        return PTPB_OK;
    }
    if (!read_triple(v, c) || !isfinite(c[0]) || !isfinite(c[1]) || !isfinite(c[2]))
        return params_type_error(p, key, "[x, y, z] (finite numbers)", v);
    *out = v3(c[0], c[1], c[2]);
    return PTPB_OK;
}

struct member {
    const char *name;
    int index;
};

static int by_name(const void *a, const void *b)
{
    const struct member *x = a, *y = b;
    int c = strcmp(x->name, y->name);
    return c ? c : (x->index > y->index) - (x->index < y->index);
}

/* dup[i] = 1 for every member i whose key an earlier member has; NULL if out of memory. */
static unsigned char *find_duplicates(const cJSON *obj, int n)
{
    struct member *m = malloc((size_t)(n ? n : 1) * sizeof *m);
    unsigned char *dup = calloc((size_t)(n ? n : 1), 1);
    if (!m || !dup) {
        free(m);
        free(dup);
        return NULL;
    }
    int i = 0;
    for (const cJSON *c = obj->child; c && i < n; c = c->next, i++)
        m[i].name = c->string ? c->string : "", m[i].index = i;
    qsort(m, (size_t)i, sizeof *m, by_name);
    for (int k = 1; k < i; k++)
        if (strcmp(m[k].name, m[k - 1].name) == 0)
            dup[m[k].index] = 1;
    free(m);
    return dup;
}

void params_warn_unused(const struct params *p)
{
    int n = 0, shown = 0, more = 0, i = 0;
    if (!cJSON_IsObject(p->obj) || p->n_read > PARAMS_READ_MAX)
        return;
    for (const cJSON *c = p->obj->child; c && n < INT_MAX; c = c->next)
        n++;
    unsigned char *dup = find_duplicates(p->obj, n);
    for (const cJSON *c = p->obj->child; c && i < n; c = c->next, i++) {
        const char *name = c->string ? c->string : "";
        int is_dup = dup && dup[i];
        if (!is_dup && was_read(p, name))
            continue;
        if (shown == PARAMS_WARN_MAX) {
            more++;
            continue;
        }
        char key[PARAMS_KEY_SHOW + 4];
        const char *what = is_dup ? "duplicate key" : "unknown key";
        params_show_key(name, key, sizeof key);
        if (p->path[0])
            warn("%s: %s: %s \"%s\" (ignored)", p->file, p->path, what, key);
        else
            warn("%s: %s \"%s\" at the top level (ignored)", p->file, what, key);
        shown++;
    }
    if (more)
        warn("%s: %s%s%d more unknown or duplicate keys (ignored)", p->file, p->path, p->path[0] ? ": " : "",
             more);
    free(dup);
}
