/* status.h - the sticky first error of this thread, and warnings.
 * error_set() records a message only if none is pending (the first error wins, as in
 * Embree's C API) and returns the status so callers can `return error_set(...)`. */
#ifndef PTPB_CORE_STATUS_H
#define PTPB_CORE_STATUS_H

#include "ptpb.h"

ptpb_status error_set(ptpb_status status, const char *fmt, ...)
    __attribute__((format(printf, 2, 3)));
int error_pending(void);
/* Where warnings go (default stderr); set by the scene loader's caller. */
void warn_set_stream(FILE *stream);
void warn(const char *fmt, ...) __attribute__((format(printf, 1, 2)));

#endif
