/* view_page.h - the fixed HTML and script of the viewer page written by `ptpb view`
 * (see view_page.c for the data elements the script reads). */
#ifndef PTPB_APPS_VIEW_PAGE_H
#define PTPB_APPS_VIEW_PAGE_H

/* From <!DOCTYPE html> to the end of the page's static body. */
extern const char view_page_head[];
/* The viewer's JavaScript, without the <script> tags. */
extern const char view_page_script[];

#endif
