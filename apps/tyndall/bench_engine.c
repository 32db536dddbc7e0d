/* tyndall bench's classic+effect (bench_engine.h). */
#include "bench_engine.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

bool tyn_bench_engine_create(tyn_bench_engine *e, const tyn_scene *s, int w, int h, const tyn_camera *cam)
{
    memset(e, 0, sizeof *e);
    e->w = w;
    e->h = h;
    long nt = 0;
    for (int i = 0; i < s->num_objects; i++) nt += s->objects[i].mesh.num_triangles;
    float *v = malloc(sizeof(float) * 9 * (size_t)(nt + 1));
    if (!v) return false;
    for (int i = 0; i < s->num_objects; i++) {
        const tyn_mesh *m = &s->objects[i].mesh;
        float M[16];
        tyn_transform_matrix(&s->objects[i].transform, M);
        for (int t = 0; t < m->num_triangles; t++, e->n++)
            for (int k = 0; k < 3; k++) {
                const float *p = m->positions + 3 * (size_t)m->indices[3 * (size_t)t + k];
                for (int c = 0; c < 3; c++)
                    v[9 * (size_t)e->n + 3 * k + c] = M[c] * p[0] + M[4 + c] * p[1] + M[8 + c] * p[2] + M[12 + c];
            }
    }
    glCreateBuffers(1, &e->vbo);
    glNamedBufferStorage(e->vbo, (GLsizeiptr)(sizeof(float) * 9 * (size_t)(e->n + 1)), v, 0);
    free(v);
    glCreateVertexArrays(1, &e->vao);
    glVertexArrayVertexBuffer(e->vao, 0, e->vbo, 0, 3 * sizeof(float));
    glEnableVertexArrayAttrib(e->vao, 0);
    glVertexArrayAttribFormat(e->vao, 0, 3, GL_FLOAT, GL_FALSE, 0);
    glVertexArrayAttribBinding(e->vao, 0, 0);
    static const char *vs = "#version 450 core\nlayout(location = 0) in vec3 aPos; uniform mat4 uViewProj;\n"
                            "void main() { gl_Position = uViewProj * vec4(aPos, 1.0); }\n";
    static const char *fs = "#version 450 core\nvoid main() {}\n";
    GLuint sh[2] = {glCreateShader(GL_VERTEX_SHADER), glCreateShader(GL_FRAGMENT_SHADER)};
    glShaderSource(sh[0], 1, &vs, NULL);
    glShaderSource(sh[1], 1, &fs, NULL);
    e->prog = glCreateProgram();
    for (int i = 0; i < 2; i++) {
        glCompileShader(sh[i]);
        glAttachShader(e->prog, sh[i]);
    }
    glLinkProgram(e->prog);
    for (int i = 0; i < 2; i++) glDeleteShader(sh[i]);
    GLint linked = 0;
    glGetProgramiv(e->prog, GL_LINK_STATUS, &linked);
    glCreateTextures(GL_TEXTURE_2D, 1, &e->color);
    glTextureStorage2D(e->color, 1, GL_RGBA32F, w, h);
    glCreateTextures(GL_TEXTURE_2D, 1, &e->depth);
    glTextureStorage2D(e->depth, 1, GL_DEPTH_COMPONENT32F, w, h);
    glCreateFramebuffers(1, &e->fbo);
    glNamedFramebufferTexture(e->fbo, GL_COLOR_ATTACHMENT0, e->color, 0);
    glNamedFramebufferTexture(e->fbo, GL_DEPTH_ATTACHMENT, e->depth, 0);
    /* the camera as matrices: the view, and a reversed-Z projection with an infinite far plane */
    double f[3], rt[3], u[3];
    tyn_camera_basis(cam, f, rt, u);
    const float *p = cam->position;
    float V[16] = {(float)rt[0], (float)u[0], (float)-f[0], 0, (float)rt[1], (float)u[1], (float)-f[1], 0,
                   (float)rt[2], (float)u[2], (float)-f[2], 0,
                   (float)-(rt[0] * p[0] + rt[1] * p[1] + rt[2] * p[2]), (float)-(u[0] * p[0] + u[1] * p[1] + u[2] * p[2]),
                   (float)(f[0] * p[0] + f[1] * p[1] + f[2] * p[2]), 1};
    float th = tanf(0.5f * cam->fov_y * 3.14159265f / 180.0f);
    float P[16] = {1 / (th * (float)w / (float)h), 0, 0, 0, 0, 1 / th, 0, 0, 0, 0, 0, -1, 0, 0, cam->near_plane, 0};
    e->view = (tyn_view){.viewport = {0, 0, w, h}, .depth_zero_to_one = true, .depth_texture = e->depth, .framebuffer = e->fbo};
    memcpy(e->view.view, V, sizeof V);
    memcpy(e->view.proj, P, sizeof P);
    return linked && glCheckNamedFramebufferStatus(e->fbo, GL_FRAMEBUFFER) == GL_FRAMEBUFFER_COMPLETE;
}

void tyn_bench_engine_destroy(tyn_bench_engine *e)
{
    glDeleteFramebuffers(1, &e->fbo);
    GLuint t[2] = {e->color, e->depth};
    glDeleteTextures(2, t);
    glDeleteProgram(e->prog);
    glDeleteVertexArrays(1, &e->vao);
    glDeleteBuffers(1, &e->vbo);
}

/* one engine frame: tyndall's classic image as the engine's colour, the engine's depth
 * pass, the effect over both; glFinish'ed */
bool tyn_bench_engine_frame(tyn_bench_engine *e, tyn_renderer *r, tyn_error *err)
{
    tyn_renderer_set_mode(r, TYN_MODE_CLASSIC, true);
    if (!tyn_renderer_draw(r, err) || !tyn_renderer_present(r, e->fbo, 0, 0, e->w, e->h, 1.0f, false, err)) return false;
    float vp[16];
    for (int i = 0; i < 4; i++)
        for (int j = 0; j < 4; j++) {
            float s = 0;
            for (int k = 0; k < 4; k++) s += e->view.proj[k * 4 + j] * e->view.view[i * 4 + k];
            vp[i * 4 + j] = s;
        }
    glBindFramebuffer(GL_FRAMEBUFFER, e->fbo);
    glViewport(0, 0, e->w, e->h);
    glClipControl(GL_LOWER_LEFT, GL_ZERO_TO_ONE);
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_GREATER);
    glColorMask(GL_FALSE, GL_FALSE, GL_FALSE, GL_FALSE);
    glClearDepth(0.0);
    glClear(GL_DEPTH_BUFFER_BIT);
    glUseProgram(e->prog);
    glUniformMatrix4fv(glGetUniformLocation(e->prog, "uViewProj"), 1, GL_FALSE, vp);
    glBindVertexArray(e->vao);
    glDrawArrays(GL_TRIANGLES, 0, 3 * e->n);
    glBindVertexArray(0);
    glUseProgram(0);
    glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
    glDepthFunc(GL_LESS);
    glDisable(GL_DEPTH_TEST);
    glClipControl(GL_LOWER_LEFT, GL_NEGATIVE_ONE_TO_ONE);
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    tyn_renderer_set_mode(r, TYN_MODE_FULL, true);
    bool ok = tyn_renderer_composite_view(r, &e->view, err);
    glFinish();
    return ok;
}

bool tyn_bench_engine_read(const tyn_bench_engine *e, tyn_image *img, tyn_error *err)
{
    if (!tyn_image_alloc(img, e->w, e->h, err)) return false;
    float *px = malloc(sizeof(float) * 4 * (size_t)e->w * e->h);
    if (!px) return false;
    glGetTextureImage(e->color, 0, GL_RGBA, GL_FLOAT, (GLsizei)(sizeof(float) * 4 * (size_t)e->w * e->h), px);
    for (int y = 0; y < e->h; y++)
        for (int x = 0; x < e->w; x++)
            for (int c = 0; c < 3; c++)
                img->data[3 * ((size_t)y * e->w + x) + c] = px[4 * ((size_t)(e->h - 1 - y) * e->w + x) + c];
    free(px);
    return true;
}

