/* raster.c - drawing on an RGB canvas (raster.h). Lines are stepped one pixel at a time
 * along their longer extent (a DDA) and stamped with a thick x thick square, which is
 * plenty for plot curves and axes; text stamps each set font pixel as a block. */
#include "raster.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "font.h"

int raster_init(struct raster *r, int w, int h, color8 bg)
{
    r->w = r->h = 0;
    r->rgb = w > 0 && h > 0 ? malloc((size_t)w * (size_t)h * 3) : NULL;
    if (!r->rgb)
        return -1;
    r->w = w;
    r->h = h;
    raster_fill(r, 0, 0, w, h, bg);
    return 0;
}

void raster_fini(struct raster *r)
{
    free(r->rgb);
    r->rgb = NULL;
    r->w = r->h = 0;
}

static void put(struct raster *r, int x, int y, color8 c)
{
    if (x < 0 || y < 0 || x >= r->w || y >= r->h)
        return;
    uint8_t *p = r->rgb + ((size_t)y * (size_t)r->w + (size_t)x) * 3;
    p[0] = c.r;
    p[1] = c.g;
    p[2] = c.b;
}

void raster_fill(struct raster *r, int x, int y, int w, int h, color8 c)
{
    int x0 = x < 0 ? 0 : x, y0 = y < 0 ? 0 : y;
    int x1 = x + w > r->w ? r->w : x + w, y1 = y + h > r->h ? r->h : y + h;
    for (int j = y0; j < y1; j++)
        for (int i = x0; i < x1; i++)
            put(r, i, j, c);
}

void raster_outline(struct raster *r, int x, int y, int w, int h, color8 c)
{
    raster_fill(r, x, y, w, 1, c);
    raster_fill(r, x, y + h - 1, w, 1, c);
    raster_fill(r, x, y, 1, h, c);
    raster_fill(r, x + w - 1, y, 1, h, c);
}

void raster_line(struct raster *r, double x0, double y0, double x1, double y1, int thick, color8 c)
{
    if (!isfinite(x0) || !isfinite(y0) || !isfinite(x1) || !isfinite(y1))
        return;
    double dx = x1 - x0, dy = y1 - y0;
    double len = fmax(fabs(dx), fabs(dy));
    if (len > 1e5)
        return; /* far off the canvas: a caller's mistake, not worth a million stamps */
    int steps = (int)ceil(len);
    int half = (thick - 1) / 2;
    for (int s = 0; s <= steps; s++) {
        double t = steps ? (double)s / steps : 0.0;
        int x = (int)lround(x0 + t * dx), y = (int)lround(y0 + t * dy);
        raster_fill(r, x - half, y - half, thick, thick, c);
    }
}

void raster_blit(struct raster *r, const uint8_t *src, int src_w, int src_h, struct raster_place at)
{
    for (int j = 0; j < src_h * at.ky; j++) {
        int ty = at.y + j;
        if (ty < 0 || ty >= r->h)
            continue;
        const uint8_t *row = src + (size_t)(j / at.ky) * (size_t)src_w * 3;
        for (int i = 0; i < src_w * at.kx; i++) {
            int tx = at.x + i;
            if (tx >= 0 && tx < r->w)
                memcpy(r->rgb + ((size_t)ty * (size_t)r->w + (size_t)tx) * 3, row + (size_t)(i / at.kx) * 3, 3);
        }
    }
}

static void glyph(struct raster *r, int x, int y, unsigned char ch, int scale, color8 c)
{
    for (int row = 0; row < FONT_H; row++)
        for (int col = 0; col < FONT_W; col++)
            if (font_pixel(ch, col, row))
                raster_fill(r, x + col * scale, y + row * scale, scale, scale, c);
}

int raster_text(struct raster *r, int x, int y, const char *s, int scale, color8 c)
{
    int x_start = x;
    for (; *s && *s != '\n'; s++) {
        glyph(r, x, y, (unsigned char)*s, scale, c);
        x += FONT_ADVANCE * scale;
    }
    return x - x_start;
}

int raster_text_width(const char *s, int scale)
{
    size_t n = strcspn(s, "\n");
    return n ? (int)((n * FONT_ADVANCE - (FONT_ADVANCE - FONT_W)) * (size_t)scale) : 0;
}

int raster_text_height(int scale)
{
    return FONT_H * scale;
}
