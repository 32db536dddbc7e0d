/* The caller's GL state around every tyndall call that touches GL.
 *
 * An engine calls tyndall in the middle of its own frame, with whatever state it left:
 * depth writes off, a reversed depth test, a zero-to-one clip range, colour writes
 * masked, wireframe, a scissor box, a pixel buffer bound... Each of those would corrupt
 * tyndall's passes (a masked clear leaves last frame's depth; GL_ZERO_TO_ONE clips the
 * near half of the frustum). So every entry point saves what follows, puts a known
 * neutral state in place (the passes then set only what they need on top of it), and
 * puts the caller's back on the way out.
 *
 * The debug callback is installed the same way, for the duration of the call only, with
 * the renderer making the call as its user data: errors are counted for that renderer
 * and that call (tyn_renderer_gl_errors), messages are passed on to the caller's own
 * callback when it had one and debug output on, and the caller's callback is back in
 * place afterwards.
 *
 * Inside a call the passes change the fixed-function state only through
 * tyn__gl_apply: each declares a tyn__gl_pass_state, and only what differs from the
 * state in place is set. */
#include <stdio.h>
#include <string.h>

#include "gl/internal.h"

/* the enables tyndall wants off unless a pass turns them on */
static const GLenum neutral_off[] = {
    GL_DEPTH_TEST,     GL_BLEND,           GL_CULL_FACE,          GL_DEPTH_CLAMP,          GL_STENCIL_TEST,
    GL_SCISSOR_TEST,   GL_POLYGON_OFFSET_FILL, GL_POLYGON_OFFSET_LINE, GL_POLYGON_OFFSET_POINT, GL_RASTERIZER_DISCARD,
    GL_PRIMITIVE_RESTART, GL_PRIMITIVE_RESTART_FIXED_INDEX, GL_SAMPLE_ALPHA_TO_COVERAGE, GL_SAMPLE_ALPHA_TO_ONE,
    GL_SAMPLE_COVERAGE, GL_SAMPLE_MASK, GL_SAMPLE_SHADING, GL_COLOR_LOGIC_OP, GL_FRAMEBUFFER_SRGB,
    GL_CLIP_DISTANCE0, GL_CLIP_DISTANCE1, GL_CLIP_DISTANCE2, GL_CLIP_DISTANCE3, GL_CLIP_DISTANCE4,
    GL_CLIP_DISTANCE5, GL_CLIP_DISTANCE6, GL_CLIP_DISTANCE7,
};
enum { N_OFF = sizeof neutral_off / sizeof neutral_off[0] };
_Static_assert((int)N_OFF <= (int)TYN__GL_MAX_ENABLES, "tyn__gl_caller_state holds every saved enable");

/* pixel transfer parameters, neutral 0 but for the alignments (4) */
static const GLenum pixel_params[] = {
    GL_PACK_ROW_LENGTH,   GL_PACK_SKIP_ROWS,   GL_PACK_SKIP_PIXELS,   GL_PACK_ALIGNMENT,   GL_PACK_IMAGE_HEIGHT,
    GL_PACK_SKIP_IMAGES,  GL_UNPACK_ROW_LENGTH, GL_UNPACK_SKIP_ROWS, GL_UNPACK_SKIP_PIXELS, GL_UNPACK_ALIGNMENT,
    GL_UNPACK_IMAGE_HEIGHT, GL_UNPACK_SKIP_IMAGES,
};
enum { N_PIXEL = sizeof pixel_params / sizeof pixel_params[0] };
_Static_assert((int)N_PIXEL <= (int)TYN__GL_MAX_PIXEL, "tyn__gl_caller_state holds every pixel parameter");

static void GLAPIENTRY on_debug(GLenum source, GLenum type, GLuint id, GLenum severity, GLsizei length,
                                const GLchar *message, const void *user)
{
    tyn__gl_debug *d = (tyn__gl_debug *)user;
    if (type == GL_DEBUG_TYPE_ERROR || severity == GL_DEBUG_SEVERITY_HIGH) {
        d->errors++;
        fprintf(stderr, "tyndall: GL error: %s\n", message);
    }
    if (d->forward) d->forward(source, type, id, severity, length, message, d->forward_user);
}

static void enable_if(GLenum cap, GLboolean on)
{
    if (on) glEnable(cap);
    else glDisable(cap);
}

/* The stencil functions and operations are left as the caller had them (the stencil test
 * is off) unless a pass turns the test on, which sets them all; a call whose passes may do
 * so saves them first. GL reports a stencil reference clamped to the bits of the bound
 * draw framebuffer's stencil, so they are read with `fbo` (8 bits) bound. */
void tyn__gl_save_stencil(tyn__gl_caller_state *g, GLuint fbo)
{
    static const GLenum q[2][6] = {
        {GL_STENCIL_FUNC, GL_STENCIL_REF, GL_STENCIL_VALUE_MASK, GL_STENCIL_FAIL, GL_STENCIL_PASS_DEPTH_FAIL,
         GL_STENCIL_PASS_DEPTH_PASS},
        {GL_STENCIL_BACK_FUNC, GL_STENCIL_BACK_REF, GL_STENCIL_BACK_VALUE_MASK, GL_STENCIL_BACK_FAIL,
         GL_STENCIL_BACK_PASS_DEPTH_FAIL, GL_STENCIL_BACK_PASS_DEPTH_PASS}};
    glBindFramebuffer(GL_DRAW_FRAMEBUFFER, fbo);
    for (int i = 0; i < 2; i++)
        for (int k = 0; k < 3; k++) {
            glGetIntegerv(q[i][k], &g->stencil_func[i][k]);
            glGetIntegerv(q[i][3 + k], &g->stencil_op[i][k]);
        }
    g->stencil_saved = true;
}

void tyn__gl_enter(tyn__gl_debug *d, tyn__gl_caller_state *g, tyn__gl_pass_state *cache)
{
    memset(g, 0, sizeof *g);
    /* the debug scope first, so that what follows is counted for r */
    g->has_debug = epoxy_gl_version() >= 43 || epoxy_has_gl_extension("GL_KHR_debug");
    if (g->has_debug) {
        g->debug_output = glIsEnabled(GL_DEBUG_OUTPUT);
        g->debug_sync = glIsEnabled(GL_DEBUG_OUTPUT_SYNCHRONOUS);
        void *fn = NULL, *user = NULL;
        glGetPointerv(GL_DEBUG_CALLBACK_FUNCTION, &fn);
        glGetPointerv(GL_DEBUG_CALLBACK_USER_PARAM, &user);
        _Static_assert(sizeof fn == sizeof g->debug_fn, "GL returns the callback as a data pointer");
        memcpy(&g->debug_fn, &fn, sizeof fn); /* ISO C has no cast from void * to a function */
        g->debug_user = user;
        d->forward = g->debug_output ? g->debug_fn : NULL;
        d->forward_user = user;
        glDebugMessageCallback(on_debug, d);
        glEnable(GL_DEBUG_OUTPUT);
        glEnable(GL_DEBUG_OUTPUT_SYNCHRONOUS);
    }
    d->errors = 0;

    glGetIntegerv(GL_DRAW_FRAMEBUFFER_BINDING, &g->draw_fbo);
    glGetIntegerv(GL_READ_FRAMEBUFFER_BINDING, &g->read_fbo);
    glGetIntegerv(GL_VIEWPORT, g->viewport);
    glGetIntegerv(GL_SCISSOR_BOX, g->scissor_box);
    glGetIntegerv(GL_CURRENT_PROGRAM, &g->program);
    glGetIntegerv(GL_VERTEX_ARRAY_BINDING, &g->vao);
    glGetIntegerv(GL_PIXEL_PACK_BUFFER_BINDING, &g->pack_buffer);
    glGetIntegerv(GL_PIXEL_UNPACK_BUFFER_BINDING, &g->unpack_buffer);
    glGetIntegerv(GL_DRAW_INDIRECT_BUFFER_BINDING, &g->indirect_buffer);
    glGetIntegeri_v(GL_UNIFORM_BUFFER_BINDING, TYN__FRAME_BINDING, &g->ubo);
    glGetIntegeri_v(GL_UNIFORM_BUFFER_START, TYN__FRAME_BINDING, &g->ubo_start);
    glGetIntegeri_v(GL_UNIFORM_BUFFER_SIZE, TYN__FRAME_BINDING, &g->ubo_size);
    glGetIntegerv(GL_BLEND_SRC_RGB, &g->blend_src);
    glGetIntegerv(GL_BLEND_DST_RGB, &g->blend_dst);
    glGetIntegerv(GL_BLEND_SRC_ALPHA, &g->blend_src_a);
    glGetIntegerv(GL_BLEND_DST_ALPHA, &g->blend_dst_a);
    glGetIntegerv(GL_BLEND_EQUATION_RGB, &g->blend_eq);
    glGetIntegerv(GL_BLEND_EQUATION_ALPHA, &g->blend_eq_a);
    glGetIntegerv(GL_DEPTH_FUNC, &g->depth_func);
    glGetBooleanv(GL_DEPTH_WRITEMASK, &g->depth_mask);
    glGetFloatv(GL_DEPTH_RANGE, g->depth_range);
    glGetIntegerv(GL_CLIP_ORIGIN, &g->clip_origin);
    glGetIntegerv(GL_CLIP_DEPTH_MODE, &g->clip_depth);
    glGetIntegerv(GL_STENCIL_WRITEMASK, &g->stencil_mask);
    glGetIntegerv(GL_STENCIL_BACK_WRITEMASK, &g->stencil_mask_back);
    glGetIntegerv(GL_POLYGON_MODE, g->polygon_mode);
    glGetIntegerv(GL_FRONT_FACE, &g->front_face); /* the shaders read gl_FrontFacing */
    glGetIntegerv(GL_PROVOKING_VERTEX, &g->provoking);
    for (int i = 0; i < TYN__GL_COLOR_MASKS; i++) glGetBooleani_v(GL_COLOR_WRITEMASK, (GLuint)i, g->color_mask[i]);
    for (int i = 0; i < N_OFF; i++) g->enables[i] = glIsEnabled(neutral_off[i]);
    for (int i = 0; i < N_PIXEL; i++) glGetIntegerv(pixel_params[i], &g->pixel[i]);

    /* the neutral state */
    for (int i = 0; i < N_OFF; i++) glDisable(neutral_off[i]);
    glBindBuffer(GL_PIXEL_PACK_BUFFER, 0);
    glBindBuffer(GL_PIXEL_UNPACK_BUFFER, 0);
    for (int i = 0; i < N_PIXEL; i++)
        glPixelStorei(pixel_params[i], pixel_params[i] == GL_PACK_ALIGNMENT || pixel_params[i] == GL_UNPACK_ALIGNMENT ? 4 : 0);
    glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
    glDepthMask(GL_TRUE);
    glDepthFunc(GL_LESS);
    glDepthRange(0.0, 1.0);
    glClipControl(GL_LOWER_LEFT, GL_NEGATIVE_ONE_TO_ONE);
    glStencilMask(~0u);
    glPolygonMode(GL_FRONT_AND_BACK, GL_FILL);
    glFrontFace(GL_CCW);
    glProvokingVertex(GL_LAST_VERTEX_CONVENTION);
    glBlendEquation(GL_FUNC_ADD);
    glBlendFunc(GL_ONE, GL_ZERO);
    *cache = (tyn__gl_pass_state){0};
}

bool tyn__gl_leave(tyn__gl_debug *d, const tyn__gl_caller_state *g, const char *what, tyn_error *err)
{
    glBindFramebuffer(GL_DRAW_FRAMEBUFFER, (GLuint)g->draw_fbo);
    glBindFramebuffer(GL_READ_FRAMEBUFFER, (GLuint)g->read_fbo);
    glViewport(g->viewport[0], g->viewport[1], g->viewport[2], g->viewport[3]);
    glScissor(g->scissor_box[0], g->scissor_box[1], g->scissor_box[2], g->scissor_box[3]);
    glUseProgram((GLuint)g->program);
    glBindVertexArray((GLuint)g->vao);
    glBindBuffer(GL_PIXEL_PACK_BUFFER, (GLuint)g->pack_buffer);
    glBindBuffer(GL_PIXEL_UNPACK_BUFFER, (GLuint)g->unpack_buffer);
    glBindBuffer(GL_DRAW_INDIRECT_BUFFER, (GLuint)g->indirect_buffer);
    if (g->ubo_size > 0)
        glBindBufferRange(GL_UNIFORM_BUFFER, TYN__FRAME_BINDING, (GLuint)g->ubo, g->ubo_start, g->ubo_size);
    else
        glBindBufferBase(GL_UNIFORM_BUFFER, TYN__FRAME_BINDING, (GLuint)g->ubo);
    glBlendFuncSeparate((GLenum)g->blend_src, (GLenum)g->blend_dst, (GLenum)g->blend_src_a, (GLenum)g->blend_dst_a);
    glBlendEquationSeparate((GLenum)g->blend_eq, (GLenum)g->blend_eq_a);
    glDepthFunc((GLenum)g->depth_func);
    glDepthMask(g->depth_mask);
    glDepthRange(g->depth_range[0], g->depth_range[1]);
    glClipControl((GLenum)g->clip_origin, (GLenum)g->clip_depth);
    glStencilMaskSeparate(GL_FRONT, (GLuint)g->stencil_mask);
    glStencilMaskSeparate(GL_BACK, (GLuint)g->stencil_mask_back);
    for (int i = 0; i < 2 && g->stencil_saved; i++) {
        GLenum face = i ? GL_BACK : GL_FRONT;
        glStencilFuncSeparate(face, (GLenum)g->stencil_func[i][0], g->stencil_func[i][1], (GLuint)g->stencil_func[i][2]);
        glStencilOpSeparate(face, (GLenum)g->stencil_op[i][0], (GLenum)g->stencil_op[i][1], (GLenum)g->stencil_op[i][2]);
    }
    glPolygonMode(GL_FRONT_AND_BACK, (GLenum)g->polygon_mode[0]);
    glFrontFace((GLenum)g->front_face);
    glProvokingVertex((GLenum)g->provoking);
    for (int i = 0; i < TYN__GL_COLOR_MASKS; i++)
        glColorMaski((GLuint)i, g->color_mask[i][0], g->color_mask[i][1], g->color_mask[i][2], g->color_mask[i][3]);
    for (int i = 0; i < N_OFF; i++) enable_if(neutral_off[i], g->enables[i]);
    for (int i = 0; i < N_PIXEL; i++) glPixelStorei(pixel_params[i], g->pixel[i]);
    long errors = d->errors;
    if (g->has_debug) {
        glDebugMessageCallback(g->debug_fn, g->debug_user);
        enable_if(GL_DEBUG_OUTPUT, g->debug_output);
        enable_if(GL_DEBUG_OUTPUT_SYNCHRONOUS, g->debug_sync);
        d->forward = NULL;
    }
    if (errors) {
        tyn__set_error(err, "%s: %ld GL error%s (see the messages above)", what, errors, errors == 1 ? "" : "s");
        return false;
    }
    return true;
}

void tyn__gl_apply(tyn__gl_pass_state *cache, const tyn__gl_pass_state *want)
{
    if (cache->depth_test != want->depth_test) enable_if(GL_DEPTH_TEST, want->depth_test);
    if (cache->reversed_z != want->reversed_z)
        glClipControl(GL_LOWER_LEFT, want->reversed_z ? GL_ZERO_TO_ONE : GL_NEGATIVE_ONE_TO_ONE);
    if (cache->depth_lequal != want->depth_lequal || cache->reversed_z != want->reversed_z)
        glDepthFunc(want->reversed_z ? (want->depth_lequal ? GL_GEQUAL : GL_GREATER) : (want->depth_lequal ? GL_LEQUAL : GL_LESS));
    if (cache->no_depth_write != want->no_depth_write) glDepthMask(want->no_depth_write ? GL_FALSE : GL_TRUE);
    if (cache->depth_clamp != want->depth_clamp) enable_if(GL_DEPTH_CLAMP, want->depth_clamp);
    if (cache->stencil != want->stencil || (want->stencil >= TYN__STENCIL_EQUAL && cache->stencil_ref != want->stencil_ref)) {
        enable_if(GL_STENCIL_TEST, want->stencil != TYN__STENCIL_OFF);
        if (want->stencil == TYN__STENCIL_COUNT) {
            glStencilFunc(GL_ALWAYS, 0, 0xff);
            glStencilOpSeparate(GL_FRONT, GL_KEEP, GL_KEEP, GL_INCR_WRAP);
            glStencilOpSeparate(GL_BACK, GL_KEEP, GL_KEEP, GL_DECR_WRAP);
        } else if (want->stencil == TYN__STENCIL_MARK) {
            glStencilFunc(GL_ALWAYS, want->stencil_ref & 0xff, 0xff);
            glStencilOp(GL_KEEP, GL_KEEP, GL_REPLACE);
        } else {
            glStencilFunc(want->stencil == TYN__STENCIL_EQUAL       ? GL_EQUAL
                          : want->stencil == TYN__STENCIL_NOT_EQUAL ? GL_NOTEQUAL
                                                                    : GL_ALWAYS,
                          want->stencil_ref & 0xff, 0xff);
            glStencilOp(GL_KEEP, GL_KEEP, GL_KEEP);
        }
    }
    if (cache->blend != want->blend) {
        enable_if(GL_BLEND, want->blend != TYN__BLEND_NONE);
        if (want->blend == TYN__BLEND_ADD) glBlendFunc(GL_ONE, GL_ONE);
        if (want->blend == TYN__BLEND_COMPOSITE) glBlendFuncSeparate(GL_ONE, GL_SRC1_COLOR, GL_ZERO, GL_ONE);
    }
    if (cache->scissor != want->scissor) enable_if(GL_SCISSOR_TEST, want->scissor);
    if (want->scissor && (!cache->scissor || memcmp(cache->scissor_box, want->scissor_box, sizeof want->scissor_box)))
        glScissor(want->scissor_box[0], want->scissor_box[1], want->scissor_box[2], want->scissor_box[3]);
    *cache = *want;
}
