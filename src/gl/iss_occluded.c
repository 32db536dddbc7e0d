/* The occluded ISS's probes (docs/occluded-iss.md): every object's triangles placed in the
 * world, in a hierarchy (tyn_bvh) the probes' backward rays walk in two shader storage
 * buffers, rebuilt on the CPU when an object moved; per light, the probes drawn into a
 * target of one texel per spacing x spacing pixels (light_occluded.glsl's
 * TYN_LIGHT_DEFICIT), which the light pass's occluded variant gathers. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "base/base.h"
#include "gl/internal.h"

void tyn__gl_occluded_init(tyn__gl_occluded *o)
{
    memset(o, 0, sizeof *o);
    o->models_n = -1;
}

void tyn__gl_occluded_destroy(tyn__gl_occluded *o)
{
    glDeleteBuffers(1, &o->ssbo_nodes);
    glDeleteBuffers(1, &o->ssbo_tris);
    glDeleteFramebuffers(1, &o->fbo);
    glDeleteTextures(4, o->tex);
    free(o->models);
    tyn__gl_occluded_init(o);
}

/* every object's triangles in world space, 9 floats each */
static float *world_triangles(const tyn__gl_frame *f, int *count)
{
    size_t n = 0;
    for (int i = 0; i < f->num_objects; i++) n += (size_t)f->objects[i].mesh.num_triangles;
    float *c = tyn__xmalloc(sizeof(float) * 9 * (n + 1));
    size_t k = 0;
    for (int i = 0; i < f->num_objects; i++) {
        const tyn_mesh *m = &f->objects[i].mesh;
        const float *M = f->models + 16 * (size_t)i;
        for (int t = 0; t < m->num_triangles; t++)
            for (int v = 0; v < 3; v++) {
                const float *p = m->positions + 3 * (size_t)m->indices[3 * t + v];
                for (int a = 0; a < 3; a++)
                    c[9 * k + 3 * v + a] = M[a] * p[0] + M[4 + a] * p[1] + M[8 + a] * p[2] + M[12 + a];
                if (v == 2) k++;
            }
    }
    *count = (int)n;
    return c;
}

static void upload(GLuint *buf, const void *data, size_t bytes)
{
    if (!*buf) glCreateBuffers(1, buf);
    glNamedBufferData(*buf, (GLsizeiptr)(bytes > 16 ? bytes : 16), NULL, GL_STATIC_DRAW);
    if (bytes) glNamedBufferSubData(*buf, 0, (GLsizeiptr)bytes, data);
}

void tyn__gl_occluded_begin(tyn__gl_occluded *o, tyn__gl_frame *f)
{
    bool same = o->models_n == f->num_objects &&
                !memcmp(o->models, f->models, sizeof(float) * 16 * (size_t)f->num_objects);
    if (!same) {
        double t0 = tyn__now_seconds();
        int n;
        float *c = world_triangles(f, &n);
        tyn_bvh bvh;
        if (!tyn_bvh_build(c, n, &bvh, NULL)) memset(&bvh, 0, sizeof bvh); /* n >= 0: cannot fail */
        upload(&o->ssbo_nodes, bvh.nodes, sizeof(float) * 8 * (size_t)bvh.num_nodes);
        upload(&o->ssbo_tris, bvh.triangles, sizeof(float) * 12 * (size_t)bvh.num_triangles);
        o->triangles = bvh.num_triangles;
        o->nodes = bvh.num_nodes;
        tyn_bvh_release(&bvh);
        free(c);
        o->models = tyn__xrealloc(o->models, sizeof(float) * 16 * ((size_t)f->num_objects + 1));
        memcpy(o->models, f->models, sizeof(float) * 16 * (size_t)f->num_objects);
        o->models_n = f->num_objects;
        o->build_ms = 1e3 * (tyn__now_seconds() - t0);
    }
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, TYN__BINDING_OCC_NODES, o->ssbo_nodes);
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, TYN__BINDING_OCC_TRIS, o->ssbo_tris);
    int sp = (int)lround(f->width / 160.0);
    sp = sp < 1 ? 1 : sp > TYN__ISS_PROBE_MAX ? TYN__ISS_PROBE_MAX : sp;
    o->spacing = sp;
    int w = (f->width + sp - 1) / sp, h = (f->height + sp - 1) / sp;
    if (o->size[0] != w || o->size[1] != h) {
        glDeleteFramebuffers(1, &o->fbo);
        glDeleteTextures(4, o->tex);
        glCreateTextures(GL_TEXTURE_2D, 4, o->tex);
        glCreateFramebuffers(1, &o->fbo);
        for (int i = 0; i < 4; i++) {
            glTextureStorage2D(o->tex[i], 1, GL_RGBA32F, w, h);
            glTextureParameteri(o->tex[i], GL_TEXTURE_MIN_FILTER, GL_NEAREST);
            glTextureParameteri(o->tex[i], GL_TEXTURE_MAG_FILTER, GL_NEAREST);
            glNamedFramebufferTexture(o->fbo, GL_COLOR_ATTACHMENT0 + (GLenum)i, o->tex[i], 0);
        }
        o->size[0] = w;
        o->size[1] = h;
    }
}

bool tyn__gl_occluded_draw(tyn__gl_occluded *o, tyn__gl_light_pass *lp, tyn__gl_frame *f, const tyn_light *light,
                           tyn__gl_light_flags flags, tyn_error *err)
{
    for (int i = 0; i < 4; i++) glBindTextureUnit(TYN__UNIT_DEFICIT + (GLuint)i, 0); /* not read while drawn */
    glBindFramebuffer(GL_FRAMEBUFFER, o->fbo);
    glViewport(0, 0, o->size[0], o->size[1]);
    bool ok = tyn__gl_light_deficit_draw(lp, f, light, flags, err);
    glBindFramebuffer(GL_FRAMEBUFFER, f->fbo);
    glViewport(0, 0, f->width, f->height);
    for (int i = 0; i < 4; i++) glBindTextureUnit(TYN__UNIT_DEFICIT + (GLuint)i, o->tex[i]);
    return ok;
}
