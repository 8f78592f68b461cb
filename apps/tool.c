/* tool.c - command-line scanning, messages and small file helpers of the tools
 * (see tool.h). Options are matched by their whole name ("--fps" or "--fps=24");
 * a flag given a value ("--raw=1") and an unknown option are usage errors. */
#include "tool.h"

#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "ptpb.h"

void tool_args_init(struct tool_args *a, const char *cmd, int argc, char **argv)
{
    a->cmd = cmd;
    a->argc = argc;
    a->argv = argv;
    a->i = 0;
    a->options_done = 0;
}

static int matches(const char *arg, const struct tool_option *o)
{
    if (o->short_name && strcmp(arg, o->short_name) == 0)
        return 1;
    size_t n = strlen(o->name);
    return strncmp(arg, o->name, n) == 0 && (arg[n] == 0 || arg[n] == '=');
}

static int take_value(struct tool_args *a, const struct tool_option *o, const char *arg, const char **value)
{
    const char *eq = arg[1] == '-' ? strchr(arg, '=') : NULL;
    if (!o->takes_value) {
        if (eq)
            return tool_usage_error(a->cmd, "%s: takes no value", o->name), TOOL_ERROR;
        *value = NULL;
        return o->id;
    }
    if (eq) {
        *value = eq + 1;
        return o->id;
    }
    if (a->i >= a->argc)
        return tool_usage_error(a->cmd, "%s: missing value", o->name), TOOL_ERROR;
    *value = a->argv[a->i++];
    return o->id;
}

int tool_next(struct tool_args *a, const struct tool_option *opts, const char **value)
{
    if (a->i >= a->argc)
        return TOOL_END;
    const char *arg = a->argv[a->i++];
    if (!a->options_done && strcmp(arg, "--") == 0) {
        a->options_done = 1;
        return tool_next(a, opts, value);
    }
    if (a->options_done || arg[0] != '-' || arg[1] == 0) {
        *value = arg;
        return TOOL_POSITIONAL;
    }
    for (const struct tool_option *o = opts; o->name; o++)
        if (matches(arg, o))
            return take_value(a, o, arg, value);
    tool_usage_error(a->cmd, "unknown option '%s'", arg);
    return TOOL_ERROR;
}

int tool_parse_all(struct tool_args *a, const struct tool_option *opts, tool_option_fn take,
                   tool_positional_fn positional, void *ctx, const int *stop_flag)
{
    const char *v;
    int id, rc = 0;
    while (!rc && !(stop_flag && *stop_flag) && (id = tool_next(a, opts, &v)) != TOOL_END) {
        if (id == TOOL_ERROR)
            return TOOL_EXIT_USAGE;
        rc = id == TOOL_POSITIONAL ? positional(ctx, v) : take(ctx, id, v);
    }
    return rc;
}

int tool_parsed(int rc, int help, const char *usage)
{
    if (help)
        fputs(usage, stdout);
    return rc || help;
}

int tool_usage_error(const char *cmd, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    fprintf(stderr, "ptpb: %s: ", cmd);
    vfprintf(stderr, fmt, ap);
    fprintf(stderr, "\nsee 'ptpb %s --help'\n", cmd);
    va_end(ap);
    return TOOL_EXIT_USAGE;
}

int tool_fail(const char *cmd, int code, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    fprintf(stderr, "ptpb: %s: ", cmd);
    vfprintf(stderr, fmt, ap);
    fputc('\n', stderr);
    va_end(ap);
    return code;
}

int tool_library_error(const char *cmd, int code)
{
    const char *msg = ptpb_error_message();
    return tool_fail(cmd, code, "%s", *msg ? msg : "unknown error");
}

int tool_parse_int(const char *s, long min, long max, int *out)
{
    char *end;
    errno = 0;
    long v = strtol(s, &end, 10);
    if (errno || end == s || *end || v < min || v > max || v > INT_MAX || v < INT_MIN)
        return 0;
    *out = (int)v;
    return 1;
}

int tool_parse_double(const char *s, double *out)
{
    char *end;
    errno = 0;
    double v = strtod(s, &end);
    if (errno || end == s || *end || !isfinite(v))
        return 0;
    *out = v;
    return 1;
}

int tool_parse_pair(const char *s, int *x, int *y)
{
    const char *comma = strchr(s, ',');
    char first[32];
    size_t n = comma ? (size_t)(comma - s) : 0;
    if (!comma || n == 0 || n >= sizeof first)
        return 0;
    memcpy(first, s, n);
    first[n] = 0;
    return tool_parse_int(first, 0, INT_MAX, x) && tool_parse_int(comma + 1, 0, INT_MAX, y);
}

int tool_read_file(const char *path, char **data, size_t *size)
{
    *data = NULL;
    *size = 0;
    FILE *f = fopen(path, "rb");
    if (!f)
        return errno;
    size_t cap = 1 << 16, n = 0;
    char *buf = malloc(cap + 1);
    while (buf) {
        n += fread(buf + n, 1, cap - n, f);
        if (n < cap)
            break;
        char *bigger = realloc(buf, 2 * cap + 1);
        if (!bigger) {
            free(buf);
            buf = NULL;
            break;
        }
        buf = bigger;
        cap *= 2;
    }
    int err = !buf ? ENOMEM : ferror(f) ? (errno ? errno : EIO) : 0;
    fclose(f);
    if (err) {
        free(buf);
        return err;
    }
    buf[n] = 0;
    *data = buf;
    *size = n;
    return 0;
}

/* ---------------------------------------------------------------------------------- */
/* Text buffer */

static int reserve(struct tool_buf *b, size_t extra)
{
    if (b->failed)
        return 0;
    if (b->len + extra + 1 <= b->cap)
        return 1;
    size_t cap = b->cap ? b->cap : 4096;
    while (cap < b->len + extra + 1)
        cap *= 2;
    char *p = realloc(b->data, cap);
    if (!p) {
        b->failed = 1;
        return 0;
    }
    b->data = p;
    b->cap = cap;
    return 1;
}

void tool_buf_append(struct tool_buf *b, const char *s, size_t n)
{
    if (!reserve(b, n))
        return;
    memcpy(b->data + b->len, s, n);
    b->len += n;
    b->data[b->len] = 0;
}

void tool_buf_puts(struct tool_buf *b, const char *s)
{
    tool_buf_append(b, s, strlen(s));
}

void tool_buf_printf(struct tool_buf *b, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    int n = vsnprintf(NULL, 0, fmt, ap);
    va_end(ap);
    if (n < 0 || !reserve(b, (size_t)n))
        return;
    va_start(ap, fmt);
    vsnprintf(b->data + b->len, (size_t)n + 1, fmt, ap);
    va_end(ap);
    b->len += (size_t)n;
}

void tool_buf_base64(struct tool_buf *b, const void *data, size_t n)
{
    static const char digits[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    if (!reserve(b, (n + 2) / 3 * 4))
        return;
    const unsigned char *p = data;
    char *out = b->data + b->len;
    for (size_t i = 0; i < n; i += 3) {
        unsigned v = (unsigned)p[i] << 16 | (i + 1 < n ? (unsigned)p[i + 1] << 8 : 0u) | (i + 2 < n ? p[i + 2] : 0u);
        *out++ = digits[v >> 18 & 63];
        *out++ = digits[v >> 12 & 63];
        *out++ = i + 1 < n ? digits[v >> 6 & 63] : '=';
        *out++ = i + 2 < n ? digits[v & 63] : '=';
    }
    b->len = (size_t)(out - b->data);
    b->data[b->len] = 0;
}

int tool_take_dir(const char *cmd, const char **dir, const char *v)
{
    if (*dir)
        return tool_usage_error(cmd, "unexpected argument '%s' (one render directory only)", v);
    *dir = v;
    return 0;
}
