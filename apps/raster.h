/* raster.h - a small 8-bit RGB canvas for the tools' pictures: filled and outlined
 * rectangles, thick lines, nearest-neighbour blits of images scaled by an integer, and
 * text in the built-in bitmap font (font.h) at an integer scale. Everything clips to
 * the canvas, so callers may draw partly outside it. Row 0 is the top. */
#ifndef PTPB_APPS_RASTER_H
#define PTPB_APPS_RASTER_H

#include <stdint.h>

typedef struct color8 {
    uint8_t r, g, b;
} color8;

struct raster {
    int w, h;
    uint8_t *rgb; /* w * h * 3, owned */
};

/* Allocate a w x h canvas filled with bg. Returns 0, or -1 when out of memory (the
 * raster is then empty and raster_fini is still safe). */
int raster_init(struct raster *r, int w, int h, color8 bg);
void raster_fini(struct raster *r);

void raster_fill(struct raster *r, int x, int y, int w, int h, color8 c);
/* The 1-pixel outline of the rectangle [x, x + w) x [y, y + h). */
void raster_outline(struct raster *r, int x, int y, int w, int h, color8 c);
/* A line from (x0, y0) to (x1, y1) (pixel centres at integer + 0.5 are not assumed:
 * coordinates are pixel indices), `thick` pixels wide. */
void raster_line(struct raster *r, double x0, double y0, double x1, double y1, int thick, color8 c);
/* Where and how large raster_blit draws: top-left (x, y), each source pixel a kx x ky
 * block. */
struct raster_place {
    int x, y, kx, ky;
};

/* Copy src (src_w x src_h RGB bytes, rows from the top) into r at `at`. */
void raster_blit(struct raster *r, const uint8_t *src, int src_w, int src_h, struct raster_place at);

/* Draw s with its top-left at (x, y), each font pixel a scale x scale block; returns the
 * horizontal advance in pixels (the next character's x - x). Stops at a newline. */
int raster_text(struct raster *r, int x, int y, const char *s, int scale, color8 c);
/* Width and height in pixels of s drawn at scale (one line). */
int raster_text_width(const char *s, int scale);
int raster_text_height(int scale);

#endif
