/* progress_bar.h - the CLI's progress bar on stderr (rate and ETA), drawn from the
 * library's ptpb_render_options.on_progress reports (the library itself prints nothing). */
#ifndef PTPB_APPS_PROGRESS_BAR_H
#define PTPB_APPS_PROGRESS_BAR_H

struct progress_bar {
    double start_s;
    int drawn; /* a line is open on stderr */
};

void progress_bar_start(struct progress_bar *b);
/* ptpb_render_options.on_progress with user = the bar: draws "[####....] 42.0%  1.2e+04
 * samples/s  ETA 12s". */
void progress_bar_report(void *user, double done, double total, const char *unit);
/* Ends the line (with the time taken) if one was drawn. */
void progress_bar_end(struct progress_bar *b);

#endif
