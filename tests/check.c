/* check.c - counters and summary of the test harness. */
#include "check.h"

#include <stdlib.h>

int check_passed, check_failed;

int check_summary(const char *name)
{
    printf("%s: %d passed, %d failed\n", name, check_passed, check_failed);
    return check_failed ? 1 : 0;
}

int check_quick(void)
{
    const char *q = getenv("PTPB_QUICK");
    return q && *q && *q != '0';
}

const char *check_source_dir(void)
{
    const char *d = getenv("PTPB_SOURCE_DIR");
    return d && *d ? d : ".";
}
