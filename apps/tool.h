/* tool.h - what the look-at-a-render subcommands (video, profile, streak, view) share
 * for their command lines: option scanning in the style of apps/ptpb.c (a value after
 * '=' or as the next argument, "--" ends the options), one-line error messages with
 * their exit codes, number parsing, and reading a whole file.
 *
 * Exit codes: TOOL_EXIT_USAGE (2) for a bad option or input, with ONE message line
 * "ptpb: CMD: ..." (usage errors add the pointer "see 'ptpb CMD --help'"); 1 for any
 * other failure (I/O while writing, out of memory, a helper program that failed). */
#ifndef PTPB_APPS_TOOL_H
#define PTPB_APPS_TOOL_H

#include <stddef.h>

#define TOOL_EXIT_USAGE 2

/* One option a subcommand accepts; id > 0, unique within the table, which ends with
 * an entry whose name is NULL. */
struct tool_option {
    const char *name;       /* "--fps" */
    const char *short_name; /* "-o" or NULL */
    int takes_value;
    int id;
};

struct tool_args {
    const char *cmd; /* "video", ... for the messages */
    int argc, i;
    char **argv;
    int options_done;
};

enum { TOOL_END = 0, TOOL_POSITIONAL = -1, TOOL_ERROR = -2 };

/* argv: the arguments after the subcommand name. */
void tool_args_init(struct tool_args *a, const char *cmd, int argc, char **argv);
/* The next argument: an option id (> 0, *value = its value or NULL for a flag),
 * TOOL_POSITIONAL (*value = the argument), TOOL_END, or TOOL_ERROR (the message has been
 * printed; exit with TOOL_EXIT_USAGE). */
int tool_next(struct tool_args *a, const struct tool_option *opts, const char **value);

/* Called by tool_parse_all for each option (value NULL for a flag) and each positional
 * argument; ctx is the caller's. Return 0, or an exit code (after the message) to stop. */
typedef int (*tool_option_fn)(void *ctx, int id, const char *value);
typedef int (*tool_positional_fn)(void *ctx, const char *arg);
/* Scan all the arguments with tool_next, handing each to take or positional, until the
 * end, the first non-zero return of a callback (returned as is), or a scan error
 * (TOOL_EXIT_USAGE). With stop_flag non-NULL, the scan also stops, returning 0, as soon
 * as *stop_flag is non-zero (e.g. set by --help: later arguments are not looked at). */
int tool_parse_all(struct tool_args *a, const struct tool_option *opts, tool_option_fn take,
                   tool_positional_fn positional, void *ctx, const int *stop_flag);

/* After a command's parse: prints usage on stdout when help was asked for. Returns 1 if
 * the command should return its parse status now (an error, or help), 0 to go on. */
int tool_parsed(int rc, int help, const char *usage);
/* The positional render directory of a tool: stores v in *dir, or (a second one) a usage
 * error of cmd. */
int tool_take_dir(const char *cmd, const char **dir, const char *v);

/* "ptpb: CMD: message" + "see 'ptpb CMD --help'"; returns TOOL_EXIT_USAGE. */
int tool_usage_error(const char *cmd, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
/* "ptpb: CMD: message"; returns code. */
int tool_fail(const char *cmd, int code, const char *fmt, ...) __attribute__((format(printf, 3, 4)));
/* The library's pending error message as "ptpb: CMD: message"; returns code. */
int tool_library_error(const char *cmd, int code);

/* Whole-string parses; 0 on a malformed or out-of-range value. */
int tool_parse_int(const char *s, long min, long max, int *out);
int tool_parse_double(const char *s, double *out);
/* "x,y" with 0 <= x, y <= INT_MAX. */
int tool_parse_pair(const char *s, int *x, int *y);

/* Read a whole file; *data (malloc'ed, NUL-terminated, caller frees) and *size.
 * Returns 0, or errno of the failure. */
int tool_read_file(const char *path, char **data, size_t *size);

/* A growing text buffer; a failed allocation sets `failed` and later appends do
 * nothing. Zero-initialise, free data when done. */
struct tool_buf {
    char *data;
    size_t len, cap;
    int failed;
};

void tool_buf_append(struct tool_buf *b, const char *s, size_t n);
void tool_buf_puts(struct tool_buf *b, const char *s);
void tool_buf_printf(struct tool_buf *b, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
/* Append the base64 encoding (RFC 4648, with padding) of n bytes. */
void tool_buf_base64(struct tool_buf *b, const void *data, size_t n);

#endif
