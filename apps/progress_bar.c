/* progress_bar.c - see progress_bar.h. */
#define _POSIX_C_SOURCE 200809L
#include "progress_bar.h"

#include <stdio.h>
#include <time.h>

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

void progress_bar_start(struct progress_bar *b)
{
    b->start_s = now_s();
    b->drawn = 0;
}

void progress_bar_report(void *user, double done, double total, const char *unit)
{
    struct progress_bar *b = user;
    double el = now_s() - b->start_s, frac = total > 0 ? done / total : 1.0;
    double rate = el > 0 ? done / el : 0.0, eta = rate > 0 ? (total - done) / rate : 0.0;
    if (frac < 0)
        frac = 0;
    if (frac > 1)
        frac = 1;
    int w = 30, fill = (int)(frac * w + 0.5);
    char bar[64];
    for (int i = 0; i < w; i++)
        bar[i] = i < fill ? '#' : '.';
    bar[w] = 0;
    int final = total > 0 && done >= total;
    fprintf(stderr, "\r[%s] %5.1f%%  %.3g %s/s  %s %.0fs   ", bar, 100.0 * frac, rate, unit ? unit : "units",
            final ? "took" : "ETA", final ? el : eta);
    fflush(stderr);
    b->drawn = 1;
}

void progress_bar_end(struct progress_bar *b)
{
    if (b->drawn)
        fputc('\n', stderr);
    b->drawn = 0;
}
