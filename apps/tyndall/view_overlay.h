/* The viewer's text overlay: lines of ASCII text on a translucent panel over the window's
 * framebuffer, drawn with stb_easy_font's quads (OpenGL 4.5 core, on the current context). */
#ifndef TYN_VIEW_OVERLAY_H
#define TYN_VIEW_OVERLAY_H

#include <stdbool.h>

typedef struct tyn_overlay tyn_overlay;

/* NULL (a message on stderr) if its program or buffers cannot be made */
tyn_overlay *tyn_overlay_create(void);
void tyn_overlay_destroy(tyn_overlay *o);
/* text ('\n' between lines; characters outside ' '..'~' are drawn as '?') at (x, y)
 * pixels from the top-left of a framebuffer of fb_w x fb_h, each font pixel `scale`
 * pixels. Binds framebuffer 0; leaves blending, depth and stencil tests off and no
 * program, vertex array or buffer bound. */
void tyn_overlay_draw(tyn_overlay *o, const char *text, int x, int y, float scale, int fb_w, int fb_h);
/* the same with each line cut at character `split`: what lies before it in one column,
 * the rest in a second column beside the widest of the first (the font is proportional,
 * so spaces do not line columns up) */
void tyn_overlay_draw_columns(tyn_overlay *o, const char *text, int split, int x, int y, float scale, int fb_w, int fb_h);

#endif
