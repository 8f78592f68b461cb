/* status.c - per-thread first-error message and warnings. A message never holds a control
 * character (each becomes '?'): values quoted from a file cannot drive the terminal. */
#include "core/status.h"

#include <stdarg.h>
#include <stdio.h>
#include <string.h>

static _Thread_local char message[2048];
static _Thread_local int pending;
static FILE *warn_stream;

/* printf writes a NaN with its sign bit as "-nan"; messages say "nan" (issue 14). */
static void drop_nan_sign(char *s)
{
    for (char *p = s; (p = strstr(p, "-nan")) != NULL;)
        memmove(p, p + 1, strlen(p + 1) + 1);
}

ptpb_status error_set(ptpb_status status, const char *fmt, ...)
{
    if (pending)
        return status;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(message, sizeof message, fmt, ap);
    va_end(ap);
    drop_nan_sign(message);
    for (char *c = message; *c; c++) /* a value quoted from input may hold control characters */
        if ((unsigned char)*c < 0x20 || *c == 0x7f)
            *c = '?';
    pending = 1;
    return status;
}

int error_pending(void) { return pending; }

const char *ptpb_error_message(void) { return pending ? message : ""; }

void ptpb_error_clear(void)
{
    pending = 0;
    message[0] = 0;
}

void warn_set_stream(FILE *stream) { warn_stream = stream; }

void warn(const char *fmt, ...)
{
    FILE *f = warn_stream ? warn_stream : stderr;
    char text[2048];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(text, sizeof text, fmt, ap);
    va_end(ap);
    drop_nan_sign(text);
    fprintf(f, "ptpb: warning: %s\n", text);
}
