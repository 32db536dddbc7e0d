/* The GL renderer: headless EGL context, table and mesh upload, the deferred surface pass
 * (step 2), per light the shadow volumes (steps 1, 4), the per-pixel crossing lists
 * (step 5) and the light pass (step 3 over the lit stretches, the surface terms).
 * docs/gl-renderer.md. The only files that include GL are under src/gl. */
#include "tyndall/gl.h"

#include <epoxy/egl.h>
#include <epoxy/gl.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gl/internal.h"
#include "tyndall/geom.h"

/* shaders embedded at build time from src/gl/shaders (cmake/embed.cmake) */
typedef struct tyn__embedded { const char *name; const char *text; } tyn__embedded;
extern const tyn__embedded tyn__shaders[];

static const char *shader_text(const char *name)
{
    for (const tyn__embedded *e = tyn__shaders; e->name; e++)
        if (!strcmp(e->name, name)) return e->text;
    return NULL;
}

/* ---------------------------------------------------------------------------------- */

struct tyn_gl_headless { EGLDisplay display; EGLContext context; };

tyn_gl_headless *tyn_gl_headless_create(tyn_error *err)
{
    PFNEGLGETPLATFORMDISPLAYEXTPROC get_display = (PFNEGLGETPLATFORMDISPLAYEXTPROC)eglGetProcAddress("eglGetPlatformDisplayEXT");
    EGLDisplay d = EGL_NO_DISPLAY;
    if (get_display) d = get_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, NULL);
    EGLint major, minor;
    if (d == EGL_NO_DISPLAY || !eglInitialize(d, &major, &minor)) {
        /* GPU drivers: the first EGL device */
        PFNEGLQUERYDEVICESEXTPROC query = (PFNEGLQUERYDEVICESEXTPROC)eglGetProcAddress("eglQueryDevicesEXT");
        EGLDeviceEXT dev[4];
        EGLint n = 0;
        if (get_display && query && query(4, dev, &n) && n > 0) d = get_display(EGL_PLATFORM_DEVICE_EXT, dev[0], NULL);
        if (d == EGL_NO_DISPLAY || !eglInitialize(d, &major, &minor)) {
            tyn__set_error(err, "no headless OpenGL: neither EGL_PLATFORM_SURFACELESS_MESA nor an EGL device could be "
                                "initialised (EGL error 0x%x); install Mesa (libegl-mesa0, libgl1-mesa-dri)", eglGetError());
            return NULL;
        }
    }
    if (!eglBindAPI(EGL_OPENGL_API)) {
        tyn__set_error(err, "EGL: desktop OpenGL is not available (error 0x%x)", eglGetError());
        eglTerminate(d);
        return NULL;
    }
    static const EGLint attrs[] = {EGL_CONTEXT_MAJOR_VERSION, 4, EGL_CONTEXT_MINOR_VERSION, 5,
                                   EGL_CONTEXT_OPENGL_PROFILE_MASK, EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT,
                                   EGL_CONTEXT_OPENGL_DEBUG, EGL_TRUE, EGL_NONE};
    EGLContext c = eglCreateContext(d, EGL_NO_CONFIG_KHR, EGL_NO_CONTEXT, attrs);
    if (c == EGL_NO_CONTEXT || !eglMakeCurrent(d, EGL_NO_SURFACE, EGL_NO_SURFACE, c)) {
        tyn__set_error(err, "EGL: cannot create an OpenGL 4.5 core context without a surface (error 0x%x)", eglGetError());
        eglTerminate(d);
        return NULL;
    }
    tyn_gl_headless *h = tyn__xmalloc(sizeof *h);
    h->display = d;
    h->context = c;
    return h;
}

void tyn_gl_headless_destroy(tyn_gl_headless *h)
{
    if (!h) return;
    eglMakeCurrent(h->display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    eglDestroyContext(h->display, h->context);
    eglTerminate(h->display);
    free(h);
}

const char *tyn_gl_renderer_string(void) { return (const char *)glGetString(GL_RENDERER); }

/* ---------------------------------------------------------------------------------- */


void tyn__gl_stamp(tyn_renderer *r, int tag)
{
    if (r->nq == r->query_cap) {
        int cap = 2 * r->query_cap + 16;
        r->queries = tyn__xrealloc(r->queries, sizeof *r->queries * (size_t)cap);
        r->query_tag = tyn__xrealloc(r->query_tag, sizeof *r->query_tag * (size_t)cap);
        glGenQueries(cap - r->query_cap, r->queries + r->query_cap);
        r->query_cap = cap;
    }
    glQueryCounter(r->queries[r->nq], GL_TIMESTAMP);
    r->query_tag[r->nq++] = tag;
}

/* after glFinish: the GPU time of each kind of pass */
static void read_stamps(tyn_renderer *r)
{
    double ms[5] = {0, 0, 0, 0, 0};
    GLuint64 prev = 0;
    for (int i = 0; i < r->nq; i++) {
        GLuint64 t = 0;
        glGetQueryObjectui64v(r->queries[i], GL_QUERY_RESULT, &t);
        if (i > 0) ms[r->query_tag[i]] += 1e-6 * (double)(t - prev);
        prev = t;
    }
    r->timing.gpu_surface_ms = ms[STAMP_SURFACE];
    r->timing.gpu_shadow_ms = ms[STAMP_SHADOW];
    r->timing.gpu_light_ms = ms[STAMP_LIGHT];
}

const char *tyn__gl_fail_shader;
long tyn__gl_programs_linked;

static GLuint compile(GLenum type, const char *const *parts, int n, const char *name, tyn_error *err)
{
    GLuint s = glCreateShader(type);
    static const char *const broken[] = {"#version 450 core\n", "this does not compile;\n"};
    if (tyn__gl_fail_shader && !strcmp(name, tyn__gl_fail_shader)) parts = broken, n = 2;
    glShaderSource(s, n, parts, NULL);
    glCompileShader(s);
    GLint ok;
    glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
    if (!ok) {
        char log[2048];
        glGetShaderInfoLog(s, sizeof log, NULL, log);
        tyn__set_error(err, "shader %s: %s", name, log);
        glDeleteShader(s);
        return 0;
    }
    return s;
}

/* A program from embedded shader files: vs_name (NULL for a compute program) and the
 * fragment or compute shader main_name, which gets model.glsl and, if extra_name is not
 * NULL, that file (shared code) prepended. */
GLuint tyn__gl_program(const char *vs_name, const char *main_name, const char *extra_name, tyn_error *err)
{
    static const char *header = "#version 450 core\n";
    const char *model = shader_text("model.glsl"), *vs = vs_name ? shader_text(vs_name) : "",
               *fs = shader_text(main_name), *extra = extra_name ? shader_text(extra_name) : "";
    if (!model || !vs || !fs || !extra) {
        tyn__set_error(err, "missing embedded shader (%s, %s, %s)", vs_name ? vs_name : "-", main_name,
                       extra_name ? extra_name : "-");
        return 0;
    }
    GLuint p = glCreateProgram();
    if (vs_name) {
        const char *vparts[] = {header, vs};
        GLuint v = compile(GL_VERTEX_SHADER, vparts, 2, vs_name, err);
        if (!v) { glDeleteProgram(p); return 0; }
        glAttachShader(p, v);
        glDeleteShader(v);
    }
    const char *fparts[] = {header, model, extra, fs};
    GLuint f = compile(vs_name ? GL_FRAGMENT_SHADER : GL_COMPUTE_SHADER, fparts, 4, main_name, err);
    if (!f) { glDeleteProgram(p); return 0; }
    glAttachShader(p, f);
    glDeleteShader(f);
    glLinkProgram(p);
    GLint ok;
    glGetProgramiv(p, GL_LINK_STATUS, &ok);
    if (!ok) {
        char log[2048];
        glGetProgramInfoLog(p, sizeof log, NULL, log);
        tyn__set_error(err, "program %s + %s: %s", vs_name ? vs_name : "-", main_name, log);
        glDeleteProgram(p);
        return 0;
    }
    tyn__gl_programs_linked++;
    return p;
}

static GLuint texture_array(int w, int h, int layers, const float *data)
{
    GLuint t;
    glCreateTextures(GL_TEXTURE_2D_ARRAY, 1, &t);
    glTextureStorage3D(t, 1, GL_R32F, w, h, layers);
    glTextureSubImage3D(t, 0, 0, 0, 0, w, h, layers, GL_RED, GL_FLOAT, data);
    glTextureParameteri(t, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTextureParameteri(t, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    return t;
}

/* (Re)builds the Gamma and surface tables for a phase function and uploads them; on
 * failure the old tables stay. */
static bool build_tables(tyn_renderer *r, const tyn_phase *phase, tyn_error *err)
{
    tyn_gamma_table g;
    tyn_surface_tables sf;
    if (!tyn_gamma_build(phase, &g, err)) return false;
    if (!tyn_surface_build(&g, &sf, err)) { tyn_gamma_release(&g); return false; }
    if (r->tex_gamma) {
        glDeleteTextures(1, &r->tex_gamma);
        glDeleteTextures(1, &r->tex_surface);
        glDeleteTextures(1, &r->tex_phase);
        tyn_gamma_release(&r->gamma);
        tyn_surface_release(&r->surf);
    }
    r->gamma = g;
    r->surf = sf;
    r->tex_gamma = texture_array(r->gamma.n_angle, r->gamma.n_lambda, 2, r->gamma.data);
    r->tex_surface = texture_array(r->surf.n_phi, r->surf.n_mu, r->surf.n_layers, r->surf.data);
    glCreateTextures(GL_TEXTURE_2D, 1, &r->tex_phase);
    glTextureStorage2D(r->tex_phase, 1, GL_R32F, r->gamma.n_phase, 1);
    glTextureSubImage2D(r->tex_phase, 0, 0, 0, r->gamma.n_phase, 1, GL_RED, GL_FLOAT, r->gamma.phase);
    return true;
}

static bool create_objects(tyn_renderer *r, tyn_error *err);

tyn_renderer *tyn_renderer_create(const tyn_scene *s, const tyn_renderer_desc *desc, tyn_error *err)
{
    if (!tyn__baseline_check(&desc->baseline, err)) return NULL;
    tyn_renderer *r = tyn__xcalloc(1, sizeof *r);
    r->scene = s;
    r->desc = *desc;
    r->width = desc->width > 0 ? desc->width : s->width;
    r->height = desc->height > 0 ? desc->height : s->height;
    GLint max_size = 0;
    glGetIntegerv(GL_MAX_TEXTURE_SIZE, &max_size);
    if (r->width < 1 || r->height < 1 || r->width > max_size || r->height > max_size) {
        tyn__set_error(err, "renderer: width and height must be 1..%d (GL_MAX_TEXTURE_SIZE of %s), got %dx%d", max_size,
                       tyn_gl_renderer_string(), r->width, r->height);
        free(r);
        return NULL;
    }
    tyn__gl_caller_state saved;
    tyn__gl_enter(r, &saved);
    if (!create_objects(r, err)) {
        tyn__gl_leave(r, &saved, "renderer", NULL);
        tyn_renderer_destroy(r);
        return NULL;
    }
    if (!tyn__gl_leave(r, &saved, "renderer: creating", err)) {
        tyn_renderer_destroy(r);
        return NULL;
    }
    tyn_renderer_set_time(r, 0.0f);
    return r;
}

/* the GL objects of a renderer whose scene, desc and size are set */
static bool create_objects(tyn_renderer *r, tyn_error *err)
{
    const tyn_scene *s = r->scene;
    if (!build_tables(r, &s->phase, err)) return false;
    r->prog_surface = tyn__gl_program("surface.vert", "gbuffer.frag", NULL, err);
    r->prog_shadow = r->prog_surface ? tyn__gl_program("shadow.vert", "shadow.frag", NULL, err) : 0;
    r->prog_light = r->prog_shadow ? tyn__gl_program("fullscreen.vert", "light.frag", NULL, err) : 0;
    r->prog_present = r->prog_light ? tyn__gl_program("fullscreen.vert", "present.frag", NULL, err) : 0;
    if (!r->prog_present) return false;
    /* the float target: radiance, distance to the visible surface, depth */
    glCreateFramebuffers(1, &r->fbo);
    glCreateTextures(GL_TEXTURE_2D, 1, &r->tex_color);
    glTextureStorage2D(r->tex_color, 1, GL_RGBA32F, r->width, r->height);
    glCreateTextures(GL_TEXTURE_2D, 1, &r->tex_dist);
    glTextureStorage2D(r->tex_dist, 1, GL_R32F, r->width, r->height);
    GLuint *gb[3] = {&r->tex_normal, &r->tex_diffuse, &r->tex_specular};
    for (int i = 0; i < 3; i++) {
        glCreateTextures(GL_TEXTURE_2D, 1, gb[i]);
        glTextureStorage2D(*gb[i], 1, GL_RGBA32F, r->width, r->height);
        glNamedFramebufferTexture(r->fbo, GL_COLOR_ATTACHMENT2 + i, *gb[i], 0);
    }
    glCreateRenderbuffers(1, &r->rb_depth);
    glNamedRenderbufferStorage(r->rb_depth, GL_DEPTH24_STENCIL8, r->width, r->height);
    glNamedFramebufferTexture(r->fbo, GL_COLOR_ATTACHMENT0, r->tex_color, 0);
    glNamedFramebufferTexture(r->fbo, GL_COLOR_ATTACHMENT1, r->tex_dist, 0);
    /* per-pixel lists of shadow-volume crossings */
    glCreateTextures(GL_TEXTURE_2D, 1, &r->tex_heads);
    glTextureStorage2D(r->tex_heads, 1, GL_R32UI, r->width, r->height);
    r->capacity = (GLuint)((size_t)r->width * r->height * 8);
    glCreateBuffers(1, &r->ssbo_nodes);
    glNamedBufferData(r->ssbo_nodes, 16 + 16 * (GLsizeiptr)r->capacity, NULL, GL_DYNAMIC_DRAW);
    size_t maxv = 0;
    for (int i = 0; i < s->num_objects; i++)
        if (s->objects[i].casts_shadows) maxv += tyn_shadow_volume_max_vertices(&s->objects[i].mesh);
    int maxt = 1, maxvert = 1;
    for (int i = 0; i < s->num_objects; i++) {
        if (s->objects[i].mesh.num_triangles > maxt) maxt = s->objects[i].mesh.num_triangles;
        if (s->objects[i].mesh.num_vertices > maxvert) maxvert = s->objects[i].mesh.num_vertices;
    }
    r->volume_cap = maxv ? maxv : 1;
    r->volume = tyn__xmalloc(sizeof(float) * 4 * r->volume_cap);
    r->facing = tyn__xmalloc(sizeof(bool) * (size_t)maxt);
    r->world = tyn__xmalloc(sizeof(float) * 3 * (size_t)maxvert);
    if (r->desc.shadows == TYN_SHADOWS_SORTED) {
        size_t nt = r->volume_cap / 3 + 1;
        r->ranks = tyn__xmalloc(sizeof(float) * nt);
        r->rank_key = tyn__xmalloc(sizeof(float) * nt);
        r->rank_index = tyn__xmalloc(sizeof(int) * nt);
        glCreateBuffers(1, &r->ssbo_ranks);
        glNamedBufferData(r->ssbo_ranks, (GLsizeiptr)(sizeof(float) * nt), NULL, GL_STREAM_DRAW);
    }
    glCreateBuffers(1, &r->vbo_volume);
    glNamedBufferData(r->vbo_volume, (GLsizeiptr)(sizeof(float) * 4 * r->volume_cap), NULL, GL_STREAM_DRAW);
    glCreateVertexArrays(1, &r->vao_volume);
    glVertexArrayVertexBuffer(r->vao_volume, 0, r->vbo_volume, 0, 4 * sizeof(float));
    glEnableVertexArrayAttrib(r->vao_volume, 0);
    glVertexArrayAttribFormat(r->vao_volume, 0, 4, GL_FLOAT, GL_FALSE, 0);
    glVertexArrayAttribBinding(r->vao_volume, 0, 0);
    glNamedFramebufferRenderbuffer(r->fbo, GL_DEPTH_STENCIL_ATTACHMENT, GL_RENDERBUFFER, r->rb_depth);
    if (glCheckNamedFramebufferStatus(r->fbo, GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) {
        tyn__set_error(err, "render: the float render target is not supported by %s", tyn_gl_renderer_string());
        return false;
    }
    glCreateVertexArrays(1, &r->vao_empty);
    /* meshes, expanded per corner (positions and shading normals), object space */
    r->meshes = tyn__xcalloc((size_t)s->num_objects + 1, sizeof *r->meshes);
    for (int i = 0; i < s->num_objects; i++) {
        const tyn_mesh *m = &s->objects[i].mesh;
        size_t nc = 3 * (size_t)m->num_triangles;
        float *v = tyn__xmalloc(sizeof(float) * 6 * nc);
        for (size_t k = 0; k < nc; k++) {
            memcpy(v + 6 * k, m->positions + 3 * (size_t)m->indices[k], 3 * sizeof(float));
            memcpy(v + 6 * k + 3, m->normals + 3 * k, 3 * sizeof(float));
        }
        gpu_mesh *g = &r->meshes[i];
        glCreateBuffers(1, &g->vbo);
        glNamedBufferStorage(g->vbo, (GLsizeiptr)(sizeof(float) * 6 * nc), v, 0);
        free(v);
        glCreateVertexArrays(1, &g->vao);
        glVertexArrayVertexBuffer(g->vao, 0, g->vbo, 0, 6 * sizeof(float));
        glEnableVertexArrayAttrib(g->vao, 0);
        glEnableVertexArrayAttrib(g->vao, 1);
        glVertexArrayAttribFormat(g->vao, 0, 3, GL_FLOAT, GL_FALSE, 0);
        glVertexArrayAttribFormat(g->vao, 1, 3, GL_FLOAT, GL_FALSE, 3 * sizeof(float));
        glVertexArrayAttribBinding(g->vao, 0, 0);
        glVertexArrayAttribBinding(g->vao, 1, 0);
        g->count = (GLsizei)nc;
    }
    r->lights_cap = s->num_lights + 4;
    r->lights = tyn__xcalloc((size_t)r->lights_cap, sizeof *r->lights);
    r->transforms = tyn__xcalloc((size_t)s->num_objects + 1, sizeof *r->transforms);
    r->vcache = tyn__xcalloc((size_t)r->lights_cap, sizeof *r->vcache);
    r->vcache_transforms = tyn__xcalloc((size_t)s->num_objects + 1, sizeof *r->vcache_transforms);
    return true;
}

/* ---------------------------------------------------------------------------------- */
/* The per-frame state                                                                 */

static void grow_lights(tyn_renderer *r, int cap)
{
    r->lights = tyn__xrealloc(r->lights, sizeof *r->lights * (size_t)cap);
    r->vcache = tyn__xrealloc(r->vcache, sizeof *r->vcache * (size_t)cap);
    memset(r->vcache + r->lights_cap, 0, sizeof *r->vcache * (size_t)(cap - r->lights_cap));
    r->lights_cap = cap;
}

void tyn_renderer_set_time(tyn_renderer *r, float time)
{
    const tyn_scene *s = r->scene;
    if (r->lights_cap < s->num_lights + 1) grow_lights(r, s->num_lights + 4);
    tyn_scene_at_time(s, time, r->lights, &r->medium, r->transforms);
    r->num_lights = s->num_lights;
    r->camera = s->camera;
    r->has_medium = s->has_medium;
}

void tyn_renderer_set_camera(tyn_renderer *r, const tyn_camera *camera) { r->camera = *camera; }
void tyn_renderer_set_mode(tyn_renderer *r, tyn_render_mode mode, bool no_iss)
{
    r->desc.mode = mode;
    r->desc.no_iss = no_iss;
}
int tyn_renderer_width(const tyn_renderer *r) { return r->width; }
int tyn_renderer_height(const tyn_renderer *r) { return r->height; }
const tyn_camera *tyn_renderer_camera(const tyn_renderer *r) { return &r->camera; }
int tyn_renderer_num_lights(const tyn_renderer *r) { return r->num_lights; }
const tyn_light *tyn_renderer_light(const tyn_renderer *r, int index)
{
    return index >= 0 && index < r->num_lights ? &r->lights[index] : NULL;
}

static bool light_ok(const tyn_light *l, tyn_error *err)
{
    for (int i = 0; i < 3; i++)
        if (!isfinite(l->position[i]) || !isfinite(l->intensity[i]) || l->intensity[i] < 0) {
            tyn__set_error(err, "light: position must be finite and intensity finite and >= 0 (channel %d)", i);
            return false;
        }
    return true;
}

int tyn_renderer_add_light(tyn_renderer *r, const tyn_light *light, tyn_error *err)
{
    if (!light_ok(light, err)) return -1;
    if (r->num_lights == r->lights_cap) grow_lights(r, 2 * r->lights_cap + 4);
    r->lights[r->num_lights] = *light;
    free(r->vcache[r->num_lights].v);
    memset(&r->vcache[r->num_lights], 0, sizeof *r->vcache);
    return r->num_lights++;
}

bool tyn_renderer_set_light(tyn_renderer *r, int index, const tyn_light *light, tyn_error *err)
{
    if (index < 0 || index >= r->num_lights) {
        tyn__set_error(err, "light %d: no such light (the renderer has %d)", index, r->num_lights);
        return false;
    }
    if (!light_ok(light, err)) return false;
    r->lights[index] = *light;
    return true;
}

bool tyn_renderer_remove_light(tyn_renderer *r, int index, tyn_error *err)
{
    if (index < 0 || index >= r->num_lights) {
        tyn__set_error(err, "light %d: no such light (the renderer has %d)", index, r->num_lights);
        return false;
    }
    memmove(&r->lights[index], &r->lights[index + 1], sizeof *r->lights * (size_t)(r->num_lights - index - 1));
    struct volume_cache gone = r->vcache[index];
    memmove(&r->vcache[index], &r->vcache[index + 1], sizeof *r->vcache * (size_t)(r->lights_cap - index - 1));
    gone.valid = false;
    r->vcache[r->lights_cap - 1] = gone; /* keeps its buffer for reuse */
    r->num_lights--;
    return true;
}

bool tyn_renderer_set_transform(tyn_renderer *r, int object, const tyn_transform *t, tyn_error *err)
{
    if (object < 0 || object >= r->scene->num_objects) {
        tyn__set_error(err, "object %d: no such object (the scene has %d)", object, r->scene->num_objects);
        return false;
    }
    for (int i = 0; i < 3; i++)
        if (!isfinite(t->translate[i]) || !isfinite(t->rotate_deg[i]) || !isfinite(t->scale[i]) || t->scale[i] == 0) {
            tyn__set_error(err, "object %d: transform must be finite with non-zero scale", object);
            return false;
        }
    r->transforms[object] = *t;
    return true;
}

bool tyn_renderer_set_medium(tyn_renderer *r, const tyn_medium *m, tyn_error *err)
{
    if (m && !tyn_medium_validate(m, err)) return false;
    r->has_medium = m != NULL;
    if (m) r->medium = *m;
    return true;
}

const tyn_medium *tyn_renderer_medium(const tyn_renderer *r) { return r->has_medium ? &r->medium : NULL; }

bool tyn_renderer_set_phase(tyn_renderer *r, const tyn_phase_desc *desc, tyn_error *err)
{
    tyn_phase ph;
    if (!tyn_phase_init(desc, &ph, err)) return false;
    tyn__gl_caller_state saved;
    tyn__gl_enter(r, &saved);
    bool ok = build_tables(r, &ph, err);
    ok = tyn__gl_leave(r, &saved, "set_phase", ok ? err : NULL) && ok;
    tyn_phase_release(&ph);
    return ok;
}

void tyn__gl_camera_frame(const tyn_camera *c, float f[3], float rt[3], float up[3])
{
    double F[3], R[3], U[3];
    tyn_camera_basis(c, F, R, U);
    for (int i = 0; i < 3; i++) { f[i] = (float)F[i]; rt[i] = (float)R[i]; up[i] = (float)U[i]; }
}

void tyn__gl_set_common(GLuint p, const tyn_renderer *r, const tyn_medium *m, bool medium)
{
    glUniform1i(glGetUniformLocation(p, "uGamma"), 0);
    glUniform1i(glGetUniformLocation(p, "uPhase"), 1);
    glUniform1i(glGetUniformLocation(p, "uSurface"), 2);
    glUniform1f(glGetUniformLocation(p, "uLambdaScale"), r->gamma.lambda_scale);
    glUniform1f(glGetUniformLocation(p, "uAngleScale"), r->gamma.angle_scale);
    glUniform1f(glGetUniformLocation(p, "uMuScale"), r->surf.mu_scale);
    float ext[3], scat[3], amb[3];
    for (int c = 0; c < 3; c++) {
        ext[c] = medium ? (float)m->extinction[c] : 0.0f;
        scat[c] = medium ? (float)(m->extinction[c] * m->albedo[c]) : 0.0f;
        amb[c] = medium ? (float)m->ambient[c] : 0.0f;
    }
    glUniform3fv(glGetUniformLocation(p, "uExt"), 1, ext);
    glUniform3fv(glGetUniformLocation(p, "uScat"), 1, scat);
    glUniform3fv(glGetUniformLocation(p, "uAmbient"), 1, amb);
    glUniform1i(glGetUniformLocation(p, "uMedium"), medium);
}

bool tyn_renderer_render(tyn_renderer *r, float time, tyn_error *err)
{
    tyn_renderer_set_time(r, time);
    return tyn_renderer_draw(r, err);
}

static bool draw_passes(tyn_renderer *r, bool medium_only, tyn_error *err);

bool tyn_renderer_draw(tyn_renderer *r, tyn_error *err) { return draw_passes(r, false, err); }

void tyn__gl_view_proj(const float eye[3], const float f[3], const float rt[3], const float up[3], float th,
                       float aspect, float n, float fa, float vp[16])
{
    float view[16] = {rt[0], up[0], -f[0], 0, rt[1], up[1], -f[1], 0, rt[2], up[2], -f[2], 0,
                      -(rt[0] * eye[0] + rt[1] * eye[1] + rt[2] * eye[2]),
                      -(up[0] * eye[0] + up[1] * eye[1] + up[2] * eye[2]),
                      f[0] * eye[0] + f[1] * eye[1] + f[2] * eye[2], 1};
    float proj[16] = {1 / (th * aspect), 0, 0, 0, 0, 1 / th, 0, 0, 0, 0, -(fa + n) / (fa - n), -1, 0, 0, -2 * fa * n / (fa - n), 0};
    for (int i = 0; i < 4; i++)
        for (int j = 0; j < 4; j++) {
            float sum = 0;
            for (int k = 0; k < 4; k++) sum += proj[k * 4 + j] * view[i * 4 + k];
            vp[i * 4 + j] = sum;
        }
}

void tyn__gl_bind_gbuffer(const tyn_renderer *r, GLuint p)
{
    glBindTextureUnit(3, r->tex_dist);
    glBindTextureUnit(4, r->tex_normal);
    glBindTextureUnit(5, r->tex_diffuse);
    glBindTextureUnit(6, r->tex_specular);
    glUniform1i(glGetUniformLocation(p, "uDist"), 3);
    glUniform1i(glGetUniformLocation(p, "uNormal"), 4);
    glUniform1i(glGetUniformLocation(p, "uDiffuseT"), 5);
    glUniform1i(glGetUniformLocation(p, "uSpecularT"), 6);
}

void tyn__gl_draw_objects(tyn_renderer *r, GLuint p, bool casters_only)
{
    const tyn_scene *s = r->scene;
    for (int i = 0; i < s->num_objects; i++) {
        if (casters_only && !s->objects[i].casts_shadows) continue;
        float M[16], N[9];
        tyn_transform_matrix(&r->transforms[i], M);
        /* normal matrix: cofactors of the upper 3x3 (column-major) */
        const float a = M[0], b = M[4], cc = M[8], d = M[1], e = M[5], ff = M[9], g = M[2], h = M[6], k = M[10];
        float cof[9] = {e * k - ff * h, cc * h - b * k, b * ff - cc * e, ff * g - d * k, a * k - cc * g, cc * d - a * ff,
                        d * h - e * g, b * g - a * h, a * e - b * d};
        float det = a * cof[0] + b * cof[3] + cc * cof[6];
        for (int q = 0; q < 9; q++) N[q] = det < 0 ? -cof[q] : cof[q];
        const tyn_material *mt = &s->materials[s->objects[i].material];
        glUniformMatrix4fv(glGetUniformLocation(p, "uModel"), 1, GL_FALSE, M);
        glUniformMatrix3fv(glGetUniformLocation(p, "uNormalMat"), 1, GL_FALSE, N);
        glUniform3fv(glGetUniformLocation(p, "uDiffuse"), 1, mt->diffuse);
        glUniform3fv(glGetUniformLocation(p, "uSpecular"), 1, mt->specular);
        glUniform1f(glGetUniformLocation(p, "uShininess"), mt->shininess);
        glBindVertexArray(r->meshes[i].vao);
        glDrawArrays(GL_TRIANGLES, 0, r->meshes[i].count);
    }
}

/* --shadows sorted, the paper's step 4: every shadow-volume triangle ranked by the
 * distance of its centroid from the eye, back to front (a vertex at infinity stands at
 * the far plane's distance from the light); the light pass then takes each pixel's
 * crossings in that global order instead of its own distances */
static const float *rank_key_of;
static int cmp_rank(const void *a, const void *b)
{
    float x = rank_key_of[*(const int *)a], y = rank_key_of[*(const int *)b];
    return (x < y) - (x > y); /* far first */
}

static void rank_triangles(tyn_renderer *r, size_t nv, const float light[3])
{
    size_t nt = nv / 3;
    const float *eye = r->camera.position, far = r->camera.far_plane;
    for (size_t t = 0; t < nt; t++) {
        float c[3] = {0, 0, 0};
        for (int k = 0; k < 3; k++) {
            const float *v = r->volume + 4 * (3 * t + (size_t)k);
            for (int i = 0; i < 3; i++) c[i] += (v[3] != 0 ? v[i] / v[3] : light[i] + far * v[i]) / 3;
        }
        float d = 0;
        for (int i = 0; i < 3; i++) d += (c[i] - eye[i]) * (c[i] - eye[i]);
        r->rank_key[t] = d;
        r->rank_index[t] = (int)t;
    }
    rank_key_of = r->rank_key;
    qsort(r->rank_index, nt, sizeof(int), cmp_rank);
    for (size_t i = 0; i < nt; i++) r->ranks[r->rank_index[i]] = (float)(nt - 1 - i); /* nearest first in the walk */
    glNamedBufferSubData(r->ssbo_ranks, 0, (GLsizeiptr)(sizeof(float) * (nt ? nt : 1)), r->ranks);
}

/* per light: steps 1 and 4 (shadow volumes from the silhouettes, on the CPU), step 5
 * (every crossing of every view ray into a per-pixel list, sorted in the light pass:
 * exact where the paper's global sort is not), then the light's terms, added; returns
 * the CPU seconds of steps 1 and 4 */
static double volume_passes(tyn_renderer *r, const float vp[16], bool medium, const tyn_medium *m, bool medium_only)
{
    const tyn_scene *s = r->scene;
    const tyn_camera *c = &r->camera;
    float f[3], rt[3], up[3];
    tyn__gl_camera_frame(c, f, rt, up);
    float aspect = (float)r->width / r->height, th = tanf(0.5f * c->fov_y * TYN__PI_F / 180.0f);
    static const GLenum gbuf[1] = {GL_COLOR_ATTACHMENT0};
    double t_cpu = 0;
    glDisable(GL_DEPTH_TEST);
    glDepthMask(GL_FALSE);
    bool casters_moved = false;
    for (int i = 0; i < s->num_objects; i++)
        if (s->objects[i].casts_shadows && memcmp(&r->transforms[i], &r->vcache_transforms[i], sizeof *r->transforms))
            casters_moved = true;
    if (casters_moved) {
        for (int li = 0; li < r->lights_cap; li++) r->vcache[li].valid = false;
        memcpy(r->vcache_transforms, r->transforms, sizeof *r->transforms * (size_t)s->num_objects);
    }
    r->timing.volumes_rebuilt = r->timing.volumes_reused = 0;
    for (int li = 0; li < r->num_lights; li++) {
        const tyn_light *lt = &r->lights[li];
        if (lt->type != TYN_LIGHT_POINT) continue;
        struct volume_cache *vc = &r->vcache[li];
        size_t nv = 0;
        if (vc->valid && !memcmp(vc->light, lt->position, sizeof vc->light)) {
            nv = vc->nv;
            memcpy(r->volume, vc->v, sizeof(float) * 4 * nv);
            r->timing.volumes_reused++;
        } else {
            double t0 = tyn__now_seconds();
            for (int i = 0; i < s->num_objects; i++) {
                if (!s->objects[i].casts_shadows) continue;
                float M[16];
                tyn_transform_matrix(&r->transforms[i], M);
                nv += tyn_shadow_volume(&s->objects[i].mesh, M, lt->position, r->volume + 4 * nv, r->facing, r->world);
            }
            vc->v = tyn__xrealloc(vc->v, sizeof(float) * 4 * (nv ? nv : 1));
            memcpy(vc->v, r->volume, sizeof(float) * 4 * nv);
            vc->nv = nv;
            memcpy(vc->light, lt->position, sizeof vc->light);
            vc->valid = true;
            r->timing.volumes_rebuilt++;
            t_cpu += tyn__now_seconds() - t0;
        }
        tyn__gl_stamp(r, STAMP_GAP);
        for (int attempt = 0; attempt < 4; attempt++) {
            static const GLuint zero = 0;
            glClearTexImage(r->tex_heads, 0, GL_RED_INTEGER, GL_UNSIGNED_INT, &zero);
            glClearNamedBufferSubData(r->ssbo_nodes, GL_R32UI, 0, 4, GL_RED_INTEGER, GL_UNSIGNED_INT, &zero);
            if (nv == 0) break;
            glNamedBufferSubData(r->vbo_volume, 0, (GLsizeiptr)(sizeof(float) * 4 * nv), r->volume);
            bool sorted = r->desc.shadows == TYN_SHADOWS_SORTED;
            if (sorted && attempt == 0) {
                double t1 = tyn__now_seconds();
                rank_triangles(r, nv, lt->position);
                t_cpu += tyn__now_seconds() - t1;
            }
            if (sorted) glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 2, r->ssbo_ranks);
            glDrawBuffers(0, NULL);
            glEnable(GL_DEPTH_CLAMP);
            glUseProgram(r->prog_shadow);
            glUniformMatrix4fv(glGetUniformLocation(r->prog_shadow, "uViewProj"), 1, GL_FALSE, vp);
            glUniform3fv(glGetUniformLocation(r->prog_shadow, "uEye"), 1, c->position);
            glUniform1ui(glGetUniformLocation(r->prog_shadow, "uCapacity"), r->capacity);
            glUniform1i(glGetUniformLocation(r->prog_shadow, "uSorted"), sorted);
            glBindImageTexture(0, r->tex_heads, 0, GL_FALSE, 0, GL_READ_WRITE, GL_R32UI);
            glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 1, r->ssbo_nodes);
            glBindVertexArray(r->vao_volume);
            glDrawArrays(GL_TRIANGLES, 0, (GLsizei)nv);
            glDisable(GL_DEPTH_CLAMP);
            glMemoryBarrier(GL_SHADER_IMAGE_ACCESS_BARRIER_BIT | GL_SHADER_STORAGE_BARRIER_BIT | GL_BUFFER_UPDATE_BARRIER_BIT);
            GLuint used = 0;
            glGetNamedBufferSubData(r->ssbo_nodes, 0, 4, &used);
            if (used <= r->capacity) break;
            /* more crossings than room: grow and draw this light's volumes again */
            r->capacity = used + used / 2;
            glNamedBufferData(r->ssbo_nodes, 16 + 16 * (GLsizeiptr)r->capacity, NULL, GL_DYNAMIC_DRAW);
        }
        tyn__gl_stamp(r, STAMP_SHADOW);
        glDrawBuffers(1, gbuf);
        glEnable(GL_BLEND);
        glBlendFunc(GL_ONE, GL_ONE);
        glUseProgram(r->prog_light);
        tyn__gl_set_common(r->prog_light, r, m, medium);
        glMemoryBarrier(GL_TEXTURE_FETCH_BARRIER_BIT);
        GLuint p = r->prog_light;
        tyn__gl_bind_gbuffer(r, p);
        glBindImageTexture(0, r->tex_heads, 0, GL_FALSE, 0, GL_READ_WRITE, GL_R32UI);
        glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 1, r->ssbo_nodes);
        glUniform3fv(glGetUniformLocation(p, "uCamPos"), 1, c->position);
        glUniform3fv(glGetUniformLocation(p, "uCamF"), 1, f);
        glUniform3fv(glGetUniformLocation(p, "uCamR"), 1, rt);
        glUniform3fv(glGetUniformLocation(p, "uCamU"), 1, up);
        glUniform1f(glGetUniformLocation(p, "uTanHalf"), th);
        glUniform1f(glGetUniformLocation(p, "uAspect"), aspect);
        glUniform2f(glGetUniformLocation(p, "uSize"), (float)r->width, (float)r->height);
        glUniform3fv(glGetUniformLocation(p, "uLightPos"), 1, lt->position);
        glUniform3fv(glGetUniformLocation(p, "uLightI"), 1, lt->intensity);
        glUniform1i(glGetUniformLocation(p, "uIss"), medium && !r->desc.no_iss);
        glUniform1i(glGetUniformLocation(p, "uVolumetric"), r->desc.mode == TYN_MODE_FULL);
        glUniform1i(glGetUniformLocation(p, "uShadows"), nv > 0);
        glUniform1i(glGetUniformLocation(p, "uSurfaceTerms"), !medium_only);
        glUniform1i(glGetUniformLocation(p, "uSortedOrder"), r->desc.shadows == TYN_SHADOWS_SORTED);
        glBindVertexArray(r->vao_empty);
        glDrawArrays(GL_TRIANGLES, 0, 3);
        glDisable(GL_BLEND);
        tyn__gl_stamp(r, STAMP_LIGHT);
    }
    return t_cpu;
}

static bool draw_passes(tyn_renderer *r, bool medium_only, tyn_error *err)
{
    double t_start = tyn__now_seconds(), t_cpu = 0;
    tyn_medium m = r->medium;
    bool medium = r->has_medium && r->desc.mode != TYN_MODE_CLASSIC;
    if (medium && !tyn_medium_validate(&m, err)) return false;
    tyn__gl_caller_state saved;
    tyn__gl_enter(r, &saved);
    r->nq = 0;
    tyn__gl_stamp(r, STAMP_START);
    glBindFramebuffer(GL_FRAMEBUFFER, r->fbo);
    static const GLenum bufs[2] = {GL_COLOR_ATTACHMENT0, GL_COLOR_ATTACHMENT1};
    glDrawBuffers(2, bufs);
    glViewport(0, 0, r->width, r->height);
    /* pixels that see no surface: the ambient fog of a ray to infinity, L_a */
    const float sky[4] = {medium ? (float)m.ambient[0] : 0.0f, medium ? (float)m.ambient[1] : 0.0f,
                          medium ? (float)m.ambient[2] : 0.0f, 0.0f};
    static const float far_away[4] = {INFINITY, 0, 0, 0};
    glClearBufferfv(GL_COLOR, 0, sky);
    glClearBufferfv(GL_COLOR, 1, far_away);
    glClearBufferfi(GL_DEPTH_STENCIL, 0, 1.0f, 0);
    glBindTextureUnit(0, r->tex_gamma);
    glBindTextureUnit(1, r->tex_phase);
    glBindTextureUnit(2, r->tex_surface);

    /* step 2: the surfaces */
    const tyn_camera *c = &r->camera;
    float f[3], rt[3], up[3];
    tyn__gl_camera_frame(c, f, rt, up);
    float aspect = (float)r->width / r->height, th = tanf(0.5f * c->fov_y * TYN__PI_F / 180.0f);
    float vp[16];
    tyn__gl_view_proj(c->position, f, rt, up, th, aspect, c->near_plane, c->far_plane, vp);
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LESS);
    glDisable(GL_BLEND);
    glDisable(GL_CULL_FACE);
    static const GLenum gbuf[5] = {GL_COLOR_ATTACHMENT0, GL_COLOR_ATTACHMENT1, GL_COLOR_ATTACHMENT2,
                                   GL_COLOR_ATTACHMENT3, GL_COLOR_ATTACHMENT4};
    glDrawBuffers(5, gbuf);
    static const float zero4[4] = {0, 0, 0, 0};
    for (int i = 2; i < 5; i++) glClearBufferfv(GL_COLOR, i, zero4);
    glUseProgram(r->prog_surface);
    tyn__gl_set_common(r->prog_surface, r, &m, medium);
    glUniformMatrix4fv(glGetUniformLocation(r->prog_surface, "uViewProj"), 1, GL_FALSE, vp);
    glUniform3fv(glGetUniformLocation(r->prog_surface, "uEye"), 1, c->position);
    glUniform1i(glGetUniformLocation(r->prog_surface, "uSurfaceTerms"), !medium_only);
    tyn__gl_draw_objects(r, r->prog_surface, false);
    tyn__gl_stamp(r, STAMP_SURFACE);

    bool ok = true;
    if (r->desc.mode == TYN_MODE_RAYMARCH || r->desc.mode == TYN_MODE_FROXEL)
        ok = tyn__baseline_draw(r, medium, medium_only, err);
    else
        t_cpu = volume_passes(r, vp, medium, &m, medium_only);
    glFinish();
    r->timing.frame_ms = 1e3 * (tyn__now_seconds() - t_start);
    read_stamps(r);
    r->timing.cpu_volumes_ms = 1e3 * t_cpu;
    return tyn__gl_leave(r, &saved, "render", ok ? err : NULL) && ok;
}

bool tyn_renderer_read(tyn_renderer *r, tyn_image *out, tyn_error *err)
{
    if (!tyn_image_alloc(out, r->width, r->height, err)) return false;
    float *rgba = tyn__xmalloc(sizeof(float) * 4 * (size_t)r->width * r->height);
    tyn__gl_caller_state saved;
    tyn__gl_enter(r, &saved);
    glGetTextureImage(r->tex_color, 0, GL_RGBA, GL_FLOAT, (GLsizei)(sizeof(float) * 4 * (size_t)r->width * r->height), rgba);
    if (!tyn__gl_leave(r, &saved, "read", err)) {
        free(rgba);
        tyn_image_release(out);
        return false;
    }
    for (int y = 0; y < r->height; y++) /* GL rows run bottom to top */
        for (int x = 0; x < r->width; x++)
            memcpy(out->data + 3 * ((size_t)y * r->width + x), rgba + 4 * ((size_t)(r->height - 1 - y) * r->width + x),
                   3 * sizeof(float));
    free(rgba);
    return true;
}

unsigned tyn_renderer_texture(const tyn_renderer *r) { return r->tex_color; }

/* one full-screen triangle from the float target into the caller's framebuffer */
static bool present_pass(tyn_renderer *r, unsigned framebuffer, int x, int y, int w, int h, float exposure, int mode,
                         tyn_error *err)
{
    if (w <= 0 || h <= 0 || !isfinite(exposure) || exposure < 0) {
        tyn__set_error(err, "present: expected a positive viewport and a finite exposure >= 0 (got %dx%d, %g)", w, h,
                       (double)exposure);
        return false;
    }
    tyn__gl_caller_state saved;
    tyn__gl_enter(r, &saved);
    glBindFramebuffer(GL_DRAW_FRAMEBUFFER, framebuffer);
    glViewport(x, y, w, h);
    glDepthMask(GL_FALSE);
    if (mode == 2) { /* dst = medium + dst * transmittance, per channel (dual-source blending) */
        glEnable(GL_BLEND);
        glBlendFuncSeparate(GL_ONE, GL_SRC1_COLOR, GL_ZERO, GL_ONE);
    } else {
        glDisable(GL_BLEND);
    }
    GLuint p = r->prog_present;
    glUseProgram(p);
    glBindTextureUnit(0, r->tex_color);
    glBindTextureUnit(1, r->tex_dist);
    glUniform1i(glGetUniformLocation(p, "uColor"), 0);
    glUniform1i(glGetUniformLocation(p, "uDistT"), 1);
    glUniform1i(glGetUniformLocation(p, "uMode"), mode);
    glUniform1f(glGetUniformLocation(p, "uExposure"), exposure);
    glUniform2f(glGetUniformLocation(p, "uOrigin"), (float)x, (float)y);
    glUniform2f(glGetUniformLocation(p, "uScale"), (float)r->width / (float)w, (float)r->height / (float)h);
    float ext[3];
    for (int c = 0; c < 3; c++) ext[c] = r->has_medium && r->desc.mode != TYN_MODE_CLASSIC ? (float)r->medium.extinction[c] : 0.0f;
    glUniform3fv(glGetUniformLocation(p, "uExt"), 1, ext);
    glBindVertexArray(r->vao_empty);
    glDrawArrays(GL_TRIANGLES, 0, 3);
    return tyn__gl_leave(r, &saved, "present", err);
}

bool tyn_renderer_present(tyn_renderer *r, unsigned framebuffer, int x, int y, int w, int h, float exposure, bool srgb,
                          tyn_error *err)
{
    return present_pass(r, framebuffer, x, y, w, h, exposure, srgb ? 1 : 0, err);
}

bool tyn_renderer_composite(tyn_renderer *r, unsigned framebuffer, int x, int y, int w, int h, tyn_error *err)
{
    return draw_passes(r, true, err) && present_pass(r, framebuffer, x, y, w, h, 1.0f, 2, err);
}

long tyn_renderer_gl_errors(const tyn_renderer *r) { return r->gl_errors; }

tyn_frame_timing tyn_renderer_timing(const tyn_renderer *r) { return r->timing; }

void tyn_renderer_destroy(tyn_renderer *r)
{
    if (!r) return;
    if (r->meshes)
        for (int i = 0; i < r->scene->num_objects; i++) {
            glDeleteBuffers(1, &r->meshes[i].vbo);
            glDeleteVertexArrays(1, &r->meshes[i].vao);
        }
    free(r->meshes);
    tyn__baseline_release(r);
    glDeleteTextures(1, &r->tex_gamma);
    glDeleteTextures(1, &r->tex_phase);
    glDeleteTextures(1, &r->tex_surface);
    glDeleteTextures(1, &r->tex_color);
    glDeleteTextures(1, &r->tex_dist);
    glDeleteRenderbuffers(1, &r->rb_depth);
    glDeleteFramebuffers(1, &r->fbo);
    glDeleteVertexArrays(1, &r->vao_empty);
    if (r->prog_surface) glDeleteProgram(r->prog_surface);
    if (r->prog_shadow) glDeleteProgram(r->prog_shadow);
    if (r->prog_light) glDeleteProgram(r->prog_light);
    glDeleteProgram(r->prog_present);
    glDeleteTextures(1, &r->tex_normal);
    glDeleteTextures(1, &r->tex_diffuse);
    glDeleteTextures(1, &r->tex_specular);
    glDeleteTextures(1, &r->tex_heads);
    glDeleteBuffers(1, &r->ssbo_nodes);
    glDeleteBuffers(1, &r->vbo_volume);
    if (r->ssbo_ranks) glDeleteBuffers(1, &r->ssbo_ranks);
    free(r->ranks);
    free(r->rank_key);
    free(r->rank_index);
    glDeleteVertexArrays(1, &r->vao_volume);
    free(r->volume);
    free(r->facing);
    free(r->world);
    tyn_gamma_release(&r->gamma);
    tyn_surface_release(&r->surf);
    if (r->vcache)
        for (int i = 0; i < r->lights_cap; i++) free(r->vcache[i].v);
    free(r->vcache);
    free(r->vcache_transforms);
    if (r->query_cap) glDeleteQueries(r->query_cap, r->queries);
    free(r->queries);
    free(r->query_tag);
    free(r->lights);
    free(r->transforms);
    free(r);
}
