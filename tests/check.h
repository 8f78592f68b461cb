/* check.h - a minimal test harness: CHECK* macros count failures and print what differs;
 * check_summary() prints "N passed, N failed" and returns the exit code. Each test file
 * is one ctest executable. */
#ifndef PTPB_TESTS_CHECK_H
#define PTPB_TESTS_CHECK_H

#include <math.h>
#include <stdio.h>

extern int check_passed, check_failed;

#define CHECK(cond)                                                                      \
    do {                                                                                 \
        if (cond) {                                                                      \
            check_passed++;                                                              \
        } else {                                                                         \
            check_failed++;                                                              \
            fprintf(stderr, "%s:%d: CHECK failed: %s\n", __FILE__, __LINE__, #cond);     \
        }                                                                                \
    } while (0)

/* |a - b| <= tol */
#define CHECK_NEAR(a, b, tol)                                                            \
    do {                                                                                 \
        double a_ = (a), b_ = (b), t_ = (tol);                                           \
        if (fabs(a_ - b_) <= t_) {                                                       \
            check_passed++;                                                              \
        } else {                                                                         \
            check_failed++;                                                              \
            fprintf(stderr, "%s:%d: CHECK_NEAR failed: %s = %.9g, %s = %.9g, |diff| %.3g > %.3g\n", \
                    __FILE__, __LINE__, #a, a_, #b, b_, fabs(a_ - b_), t_);              \
        }                                                                                \
    } while (0)

int check_summary(const char *name);
/* 1 when PTPB_QUICK is set (sanitizer runs): tests may use fewer samples, with
 * tolerances recomputed from the counts. */
int check_quick(void);
/* Directory of the source tree (PTPB_SOURCE_DIR or "."). */
const char *check_source_dir(void);

#endif
