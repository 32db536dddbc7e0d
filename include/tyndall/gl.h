/* tyndall/gl.h: the real-time renderer (OpenGL 4.5 core, through libepoxy).
 *
 * The paper's five steps per light with exact volumetric shadows (docs/gl-renderer.md).
 * Modes: `full` (everything), `scatter` (the medium without volumetric shadows),
 * `classic` (no medium; surface shadows). The renderer draws on the GL context current
 * when it is created (the caller's, to embed it in an engine, or tyn_gl_headless's),
 * into its own float target. Not built yet: rendering into the caller's framebuffer,
 * per-frame scene edits (add/remove lights, medium changes without a rebuild).
 * Images read back as linear float RGB, rows top to bottom, W/(m^2 sr). */
#ifndef TYNDALL_GL_H
#define TYNDALL_GL_H

#include "tyndall/image.h"
#include "tyndall/scene.h"

#ifdef __cplusplus
extern "C" {
#endif

/* A headless context: EGL_PLATFORM_SURFACELESS_MESA (llvmpipe), else EGL_EXT_platform_device. */
typedef struct tyn_gl_headless tyn_gl_headless;
tyn_gl_headless *tyn_gl_headless_create(tyn_error *err); /* made current on this thread */
void tyn_gl_headless_destroy(tyn_gl_headless *ctx);
const char *tyn_gl_renderer_string(void);                /* GL_RENDERER of the current context */

typedef enum tyn_render_mode { TYN_MODE_FULL = 0, TYN_MODE_CLASSIC, TYN_MODE_SCATTER } tyn_render_mode;

typedef struct tyn_renderer_desc {
    int width, height;              /* 0 = the scene's */
    tyn_render_mode mode;
    bool no_iss;                    /* indirect single scattering off */
} tyn_renderer_desc;

typedef struct tyn_renderer tyn_renderer;
/* Builds the tables for the scene's phase function, uploads meshes and tables. The scene
 * must outlive the renderer. */
tyn_renderer *tyn_renderer_create(const tyn_scene *scene, const tyn_renderer_desc *desc, tyn_error *err);
bool tyn_renderer_render(tyn_renderer *r, float time, tyn_error *err);      /* into its float target */
bool tyn_renderer_read(tyn_renderer *r, tyn_image *out, tyn_error *err);    /* linear float RGB */
long tyn_renderer_gl_errors(const tyn_renderer *r);  /* GL errors seen by the debug callback */

/* Wall times of the last tyn_renderer_render, glFinish included: the whole frame, and
 * the CPU's steps 1 and 4 (shadow volumes from the silhouettes) of all lights. */
typedef struct tyn_frame_timing { double frame_ms, cpu_volumes_ms; } tyn_frame_timing;
tyn_frame_timing tyn_renderer_timing(const tyn_renderer *r);
void tyn_renderer_destroy(tyn_renderer *r);

#ifdef __cplusplus
}
#endif
#endif
