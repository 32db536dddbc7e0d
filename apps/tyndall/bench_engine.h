/* tyndall bench's classic+effect: what an engine embedding tyndall pays per frame: its
 * own frame (here tyndall's classic render, presented into the engine's own float
 * target) and its own depth pass of the scene's triangles (reversed Z, infinite far
 * plane, a 32-bit float depth texture), then the medium by tyn_renderer_composite_view
 * (docs/embedding.md, docs/bench.md). */
#ifndef TYNDALL_BENCH_ENGINE_H
#define TYNDALL_BENCH_ENGINE_H

#include <epoxy/gl.h>
#include <stdbool.h>

#include "tyndall/gl.h"

typedef struct tyn_bench_engine {
    GLuint fbo, color, depth, prog, vao, vbo;
    int n, w, h;
    tyn_view view;
} tyn_bench_engine;

/* the engine's targets, program and the scene's triangles for cam at w x h; false if GL refused them */
bool tyn_bench_engine_create(tyn_bench_engine *e, const tyn_scene *s, int w, int h, const tyn_camera *cam);
void tyn_bench_engine_destroy(tyn_bench_engine *e);
/* one engine frame: r's classic image as the engine's colour, the engine's depth pass,
 * the effect over both (r left in full mode without ISS); glFinish'ed */
bool tyn_bench_engine_frame(tyn_bench_engine *e, tyn_renderer *r, tyn_error *err);
/* the engine's colour target as an image (rows top to bottom) */
bool tyn_bench_engine_read(const tyn_bench_engine *e, tyn_image *img, tyn_error *err);

#endif
