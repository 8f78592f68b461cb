/* font.h - a built-in 5 x 8 bitmap font for burning text into images (axis labels,
 * "t = 7.25 ns", legends). Covers printable ASCII (32 .. 126); other bytes draw as a
 * hollow box. Capitals and digits are 7 rows tall with the baseline on row 6; row 7 holds
 * the descenders of g, j, p, q, y and the underscore. */
#ifndef PTPB_APPS_FONT_H
#define PTPB_APPS_FONT_H

#define FONT_W 5       /* glyph width in font pixels */
#define FONT_H 8       /* glyph height in font pixels */
#define FONT_ADVANCE 6 /* horizontal step from one character to the next */
#define FONT_LINE 10   /* vertical step from one line to the next */

/* Is font pixel (col, row) of character c set? col < FONT_W, row < FONT_H. */
int font_pixel(unsigned char c, int col, int row);

#endif
