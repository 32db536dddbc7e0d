/* The frame every pass draws into and reads from: the float target and G-buffer, the
 * phase function's tables, the meshes, the Frame uniform block, object drawing
 * and the GPU timestamps. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "gl/internal.h"

#define MEMBER(glsl, field) {glsl, offsetof(tyn__gl_frame_block, field)}
const tyn__gl_block_member tyn__gl_frame_members[] = {
    MEMBER("uCamPos", cam_pos), MEMBER("uRaySX", ray_sx),             MEMBER("uCamF", cam_f),
    MEMBER("uRaySY", ray_sy),   MEMBER("uCamR", cam_r),               MEMBER("uLambdaScale", lambda_scale),
    MEMBER("uCamU", cam_u),     MEMBER("uAngleScale", angle_scale),   MEMBER("uExt", ext),
    MEMBER("uMuScale", mu_scale), MEMBER("uScat", scat),              MEMBER("uMedium", medium),
    MEMBER("uAmbient", ambient), MEMBER("uSize", size),               MEMBER("uRayOff", ray_off),
    MEMBER("uMediumLo", box_lo),
    MEMBER("uBounded", bounded), MEMBER("uMediumHi", box_hi),     MEMBER("uPhaseG", phase_g),
};
const int tyn__gl_frame_num_members = sizeof tyn__gl_frame_members / sizeof tyn__gl_frame_members[0];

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

static GLuint texture_2d(GLenum format, int w, int h)
{
    GLuint t;
    glCreateTextures(GL_TEXTURE_2D, 1, &t);
    glTextureStorage2D(t, 1, format, w, h);
    return t;
}

/* Indirect single scattering reads tex_surface: the Lambert layer, then one Phong layer per
 * material (the four exponent layers tyn_surface_phong combines for its exponent,
 * combined once here: tyn_surface_phong_layer; materials with the same exponent share
 * one), each resampled four times finer (tyn_surface_resample), so that the light pass
 * pays one bilinear fetch where the model's lookup is four bicubic ones of 16 texels
 * (docs/bench-results.md). */
static float iss_exponent_of(const tyn_material *m) { return fminf(fmaxf(m->shininess, 1.0f), 256.0f); }

void tyn__gl_frame_iss_layers(tyn__gl_frame *f)
{
    if (f->iss_layers >= 0) {
        bool same = true;
        for (int i = 0; i < f->num_materials && same; i++)
            same = iss_exponent_of(&f->materials[i]) == f->iss_exponent[f->iss_layer[i] - 1];
        if (same) return;
    }
    f->iss_exponent = tyn__xrealloc(f->iss_exponent, sizeof(float) * (size_t)(f->num_materials + 1));
    f->iss_layer = tyn__xrealloc(f->iss_layer, sizeof(int) * (size_t)(f->num_materials + 1));
    int n = 0;
    for (int i = 0; i < f->num_materials; i++) {
        float e = iss_exponent_of(&f->materials[i]);
        int j = 0;
        while (j < n && f->iss_exponent[j] != e) j++;
        if (j == n) f->iss_exponent[n++] = e;
        f->iss_layer[i] = 1 + j;
    }
    size_t texels = (size_t)f->surf.n_mu * (size_t)f->surf.n_phi;
    int rows = TYN_SURF_FINE_ROWS(&f->surf), cols = TYN_SURF_FINE_COLS(&f->surf);
    size_t fine = (size_t)rows * (size_t)cols;
    float *phong = tyn__xmalloc(sizeof(float) * texels), *data = tyn__xmalloc(sizeof(float) * fine * (size_t)(1 + n));
    tyn_surface_resample(&f->surf, f->surf.data, data); /* Lambert */
    for (int j = 0; j < n; j++) {
        tyn_surface_phong_layer(&f->surf, f->iss_exponent[j], phong);
        tyn_surface_resample(&f->surf, phong, data + fine * (size_t)(1 + j));
    }
    glDeleteTextures(1, &f->tex_surface);
    f->tex_surface = texture_array(cols, rows, 1 + n, data);
    tyn__gl_texture_linear(f->tex_surface, false);
    free(phong);
    free(data);
    f->iss_layers = n;
}

bool tyn__gl_frame_set_phase(tyn__gl_frame *f, const tyn_phase *phase, tyn_error *err)
{
    tyn_gamma_table g;
    tyn_surface_tables sf;
    if (!tyn_gamma_build(phase, &g, err)) return false;
    if (!tyn_surface_build(&g, &sf, err)) { tyn_gamma_release(&g); return false; }
    if (f->tex_gamma) {
        GLuint t[2] = {f->tex_gamma, f->tex_phase};
        glDeleteTextures(2, t);
        tyn_gamma_release(&f->gamma);
        tyn_surface_release(&f->surf);
    }
    f->gamma = g;
    f->surf = sf;
    f->reach_phase = tyn_reach_phase_of(phase);
    f->phase_serial++;
    double g_sum = 0; /* 2 pi int p cos sin dtheta, midpoint rule */
    for (int i = 0; i < 2048; i++) {
        double th = TYN__PI * (i + 0.5) / 2048;
        g_sum += tyn_phase_eval(phase, th) * cos(th) * sin(th);
    }
    f->phase_g = (float)(2 * TYN__PI * g_sum * TYN__PI / 2048);
    f->tex_gamma = texture_array(g.n_angle, g.n_lambda, 2, g.data);
    f->iss_layers = -1; /* tex_surface made by tyn__gl_frame_iss_layers */
    tyn__gl_frame_iss_layers(f);
    f->tex_phase = texture_2d(GL_R32F, g.n_phase, 1);
    glTextureSubImage2D(f->tex_phase, 0, 0, 0, g.n_phase, 1, GL_RED, GL_FLOAT, g.phase);
    return true;
}

/* the per-size state: the float target, the G-buffer and the depth-stencil buffer */
static void targets_destroy(tyn__gl_frame *f)
{
    GLuint tex[5] = {f->tex_color, f->tex_dist, f->tex_normal, f->tex_diffuse, f->tex_specular};
    glDeleteTextures(5, tex);
    glDeleteTextures(1, &f->tex_depth);
    glDeleteFramebuffers(1, &f->fbo);
    f->tex_color = f->tex_dist = f->tex_normal = f->tex_diffuse = f->tex_specular = f->tex_depth = f->fbo = 0;
}

static bool targets_create(tyn__gl_frame *f, int width, int height, tyn_error *err)
{
    f->width = width;
    f->height = height;
    glCreateFramebuffers(1, &f->fbo);
    f->tex_color = texture_2d(GL_RGBA32F, width, height);
    f->tex_dist = texture_2d(GL_R32F, width, height);
    f->tex_normal = texture_2d(GL_RGBA32F, width, height);
    f->tex_diffuse = texture_2d(GL_RGBA32F, width, height);
    f->tex_specular = texture_2d(GL_RGBA32F, width, height);
    const GLuint attach[5] = {f->tex_color, f->tex_dist, f->tex_normal, f->tex_diffuse, f->tex_specular};
    for (int i = 0; i < 5; i++) glNamedFramebufferTexture(f->fbo, GL_COLOR_ATTACHMENT0 + (GLenum)i, attach[i], 0);
    /* reversed Z; a texture, so that a downsampled medium reads it (medium_downsample) */
    f->tex_depth = texture_2d(GL_DEPTH32F_STENCIL8, width, height);
    glNamedFramebufferTexture(f->fbo, GL_DEPTH_STENCIL_ATTACHMENT, f->tex_depth, 0);
    /* GL_OUT_OF_MEMORY (also the driver's "texture too large") leaves the textures empty
     * and the framebuffer incomplete: say which it was */
    if (glGetError() == GL_OUT_OF_MEMORY) {
        tyn__set_error(err, "render: out of memory for the %dx%d render targets (%.0f MiB; %s): render a smaller image",
                       width, height, (double)width * height * (4 * 16 + 4 + 4) / (1 << 20), tyn_gl_renderer_string());
        return false;
    }
    if (glCheckNamedFramebufferStatus(f->fbo, GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) {
        tyn__set_error(err, "render: the float render target is not supported by %s", tyn_gl_renderer_string());
        return false;
    }
    return true;
}

bool tyn__gl_frame_resize(tyn__gl_frame *f, int width, int height, tyn_error *err)
{
    targets_destroy(f);
    return targets_create(f, width, height, err);
}

#define SWAP(x, y)                                                                                                    \
    do {                                                                                                              \
        GLuint t_ = (x);                                                                                              \
        (x) = (y);                                                                                                    \
        (y) = t_;                                                                                                     \
    } while (0)

void tyn__gl_size_swap(tyn__gl_frame *f, tyn__gl_shadow_pass *p, tyn__gl_size_state *s)
{
    int w = f->width, h = f->height;
    f->width = s->width;
    f->height = s->height;
    s->width = w;
    s->height = h;
    SWAP(f->fbo, s->fbo);
    SWAP(f->tex_color, s->tex_color);
    SWAP(f->tex_dist, s->tex_dist);
    SWAP(f->tex_normal, s->tex_normal);
    SWAP(f->tex_diffuse, s->tex_diffuse);
    SWAP(f->tex_specular, s->tex_specular);
    SWAP(f->tex_depth, s->tex_depth);
    SWAP(p->tex_count, s->tex_count);
    SWAP(p->tex_overflow, s->tex_overflow);
    SWAP(p->ssbo_slots, s->ssbo_slots);
    SWAP(p->ssbo_slot_ranks, s->ssbo_slot_ranks);
    SWAP(p->ssbo_nodes, s->ssbo_nodes);
    SWAP(p->capacity, s->capacity);
}
#undef SWAP

void tyn__gl_size_release(tyn__gl_size_state *s)
{
    GLuint tex[7] = {s->tex_color, s->tex_dist, s->tex_normal, s->tex_diffuse, s->tex_specular, s->tex_count, s->tex_overflow};
    glDeleteTextures(7, tex);
    glDeleteTextures(1, &s->tex_depth);
    glDeleteFramebuffers(1, &s->fbo);
    GLuint b[3] = {s->ssbo_slots, s->ssbo_slot_ranks, s->ssbo_nodes};
    glDeleteBuffers(3, b);
    memset(s, 0, sizeof *s);
}

int tyn__gl_frame_add_mesh(tyn__gl_frame *f, const tyn_mesh *m)
{
    if (f->num_meshes == f->meshes_cap) {
        f->meshes_cap = 2 * f->meshes_cap + 4;
        f->meshes = tyn__xrealloc(f->meshes, sizeof *f->meshes * (size_t)f->meshes_cap);
    }
    size_t nc = 3 * (size_t)m->num_triangles;
    float *v = tyn__xmalloc(sizeof(float) * 6 * (nc ? nc : 1));
    for (size_t k = 0; k < nc; k++) {
        memcpy(v + 6 * k, m->positions + 3 * (size_t)m->indices[k], 3 * sizeof(float));
        memcpy(v + 6 * k + 3, m->normals + 3 * k, 3 * sizeof(float));
    }
    tyn__gl_mesh *g = &f->meshes[f->num_meshes];
    glCreateBuffers(1, &g->vbo);
    glNamedBufferStorage(g->vbo, (GLsizeiptr)(sizeof(float) * 6 * (nc ? nc : 1)), v, 0);
    free(v);
    glCreateVertexArrays(1, &g->vao);
    glVertexArrayVertexBuffer(g->vao, 0, g->vbo, 0, 6 * sizeof(float));
    for (GLuint a = 0; a < 2; a++) {
        glEnableVertexArrayAttrib(g->vao, a);
        glVertexArrayAttribFormat(g->vao, a, 3, GL_FLOAT, GL_FALSE, a * 3 * sizeof(float));
        glVertexArrayAttribBinding(g->vao, a, 0);
    }
    g->count = (GLsizei)nc;
    return f->num_meshes++;
}

bool tyn__gl_frame_create(tyn__gl_frame *f, const tyn_phase *phase, const tyn_material *materials, int num_materials,
                          int width, int height, tyn_error *err)
{
    memset(f, 0, sizeof *f);
    f->materials = materials;
    f->num_materials = num_materials;
    if (!tyn__gl_frame_set_phase(f, phase, err) || !targets_create(f, width, height, err)) return false;
    glCreateVertexArrays(1, &f->vao_empty);
    glCreateBuffers(1, &f->ubo);
    tyn__gl_frame_block zero;
    memset(&zero, 0, sizeof zero);
    glNamedBufferStorage(f->ubo, sizeof zero, &zero, GL_DYNAMIC_STORAGE_BIT);
    return true;
}

void tyn__gl_frame_destroy(tyn__gl_frame *f)
{
    for (int i = 0; i < f->num_meshes; i++) {
        glDeleteBuffers(1, &f->meshes[i].vbo);
        glDeleteVertexArrays(1, &f->meshes[i].vao);
    }
    free(f->meshes);
    GLuint tex[3] = {f->tex_gamma, f->tex_phase, f->tex_surface};
    glDeleteTextures(3, tex);
    targets_destroy(f);
    glDeleteVertexArrays(1, &f->vao_empty);
    glDeleteBuffers(1, &f->ubo);
    if (f->gamma.data) tyn_gamma_release(&f->gamma);
    if (f->surf.data) tyn_surface_release(&f->surf);
    free(f->iss_exponent);
    free(f->iss_layer);
    if (f->query_cap) glDeleteQueries(f->query_cap, f->queries);
    free(f->queries);
    free(f->query_tag);
    memset(f, 0, sizeof *f);
}

/* an eye's view matrix times the projection whose x and y rows invert its rays (clip x =
 * X / sx + (ox / sx) Z with w = -Z: NDC x = (X / -Z - ox) / sx) and whose depth row is
 * z_clip = A Z + B */
static void eye_proj(const tyn__gl_eye *e, float A, float B, float vp[16])
{
    float view[16] = {e->r[0], e->u[0], -e->f[0], 0, e->r[1], e->u[1], -e->f[1], 0, e->r[2], e->u[2], -e->f[2], 0,
                      -(e->r[0] * e->pos[0] + e->r[1] * e->pos[1] + e->r[2] * e->pos[2]),
                      -(e->u[0] * e->pos[0] + e->u[1] * e->pos[1] + e->u[2] * e->pos[2]),
                      e->f[0] * e->pos[0] + e->f[1] * e->pos[1] + e->f[2] * e->pos[2], 1};
    float proj[16] = {1 / e->sx, 0, 0, 0, 0, 1 / e->sy, 0, 0, e->ox / e->sx, e->oy / e->sy, A, -1, 0, 0, B, 0};
    for (int i = 0; i < 4; i++)
        for (int j = 0; j < 4; j++) {
            float sum = 0;
            for (int k = 0; k < 4; k++) sum += proj[k * 4 + j] * view[i * 4 + k];
            vp[i * 4 + j] = sum;
        }
}

void tyn__gl_view_proj(const float eye[3], const float f[3], const float rt[3], const float up[3], float th,
                       float aspect, float n, float fa, float vp[16])
{
    tyn__gl_eye e = {.sx = th * aspect, .sy = th, .near_plane = n, .far_plane = fa};
    for (int i = 0; i < 3; i++) {
        e.pos[i] = eye[i];
        e.f[i] = f[i];
        e.r[i] = rt[i];
        e.u[i] = up[i];
    }
    /* standard depth: n at -1, fa at 1 */
    eye_proj(&e, -(fa + n) / (fa - n), -2 * fa * n / (fa - n), vp);
}

void tyn__gl_frame_bind_block(const tyn__gl_frame *f) { glBindBufferBase(GL_UNIFORM_BUFFER, TYN__FRAME_BINDING, f->ubo); }

void tyn__gl_eye_depth_row(const tyn__gl_eye *e, float *A, float *B)
{
    float n = e->near_plane, fa = e->far_plane;
    *A = isinf(fa) ? 0.0f : n / (fa - n);
    *B = isinf(fa) ? n : fa * n / (fa - n);
}

void tyn__gl_eye_view_proj(const tyn__gl_eye *e, float vp[16])
{
    float A, B;
    tyn__gl_eye_depth_row(e, &A, &B);
    eye_proj(e, A, B, vp);
}

static void eye_of_camera(const tyn_camera *c, int width, int height, tyn__gl_eye *e)
{
    double F[3], R[3], U[3];
    tyn_camera_basis(c, F, R, U);
    for (int i = 0; i < 3; i++) {
        e->pos[i] = c->position[i];
        e->f[i] = (float)F[i];
        e->r[i] = (float)R[i];
        e->u[i] = (float)U[i];
    }
    e->sy = tanf(0.5f * c->fov_y * TYN__PI_F / 180.0f);
    e->sx = e->sy * (float)width / (float)height;
    e->ox = e->oy = 0.0f;
    e->near_plane = c->near_plane;
    e->far_plane = c->far_plane;
}

bool tyn__gl_view_from(const tyn_view *in, tyn__gl_view *v, tyn_error *err)
{
    memset(v, 0, sizeof *v);
    for (int i = 0; i < 16; i++)
        if (!isfinite(in->view[i]) || !isfinite(in->proj[i])) {
            tyn__set_error(err, "view: %s[%d] is not finite", isfinite(in->view[i]) ? "proj" : "view", i);
            return false;
        }
    /* view: rows of the rotation orthonormal, right-handed, last row (0, 0, 0, 1) */
    const float *V = in->view;
    double rows[3][3];
    for (int r = 0; r < 3; r++)
        for (int c = 0; c < 3; c++) rows[r][c] = V[4 * c + r];
    double det = tyn__det3(V);
    bool rigid = fabs(V[3]) < 1e-6 && fabs(V[7]) < 1e-6 && fabs(V[11]) < 1e-6 && fabs(V[15] - 1) < 1e-6 && det > 0;
    for (int a = 0; a < 3 && rigid; a++)
        for (int b = 0; b < 3; b++) {
            double d = rows[a][0] * rows[b][0] + rows[a][1] * rows[b][1] + rows[a][2] * rows[b][2];
            if (fabs(d - (a == b)) > 1e-3) rigid = false;
        }
    if (!rigid) {
        tyn__set_error(err, "view: expected a rigid view matrix (an orthonormal right-handed rotation and a translation, "
                            "last row 0 0 0 1)");
        return false;
    }
    /* proj: perspective, last row (0, 0, w, 0) with w < 0, no skew */
    const float *P = in->proj;
    double w = -(double)P[11];
    if (!(w > 0) || P[3] != 0 || P[7] != 0 || P[15] != 0 || P[1] != 0 || P[4] != 0 || P[2] != 0 || P[6] != 0 ||
        P[12] != 0 || P[13] != 0) {
        tyn__set_error(err, "view: proj: expected an OpenGL perspective projection (last row 0 0 -1 0, no skew; "
                            "orthographic projections are not supported)");
        return false;
    }
    double a = P[10] / w, b = P[14] / w, px = P[0] / w, py = P[5] / w;
    if (!(fabs(px) > 0) || !(fabs(py) > 0) || b == 0) {
        tyn__set_error(err, "view: proj: singular (proj[0], proj[5] and proj[14] must not be 0)");
        return false;
    }
    v->zero_to_one = in->depth_zero_to_one;
    v->a = (float)a;
    v->b = (float)b;
    /* the eye depth at the two ends of the depth range: B / (z_ndc + A); the near end is the
     * smaller positive one; a far end with z_ndc + A <= 0 is at infinity */
    double z0 = in->depth_zero_to_one ? 0.0 : -1.0, d0 = b / (z0 + a), d1 = b / (1.0 + a);
    bool ok0 = z0 + a != 0 && d0 > 0, ok1 = 1.0 + a != 0 && d1 > 0;
    if (!ok0 && !ok1) {
        tyn__set_error(err, "view: proj: its depth range holds no point in front of the eye");
        return false;
    }
    bool near_is_0 = ok0 && (!ok1 || d0 < d1);
    double n = near_is_0 ? d0 : d1, fa = near_is_0 ? (ok1 ? d1 : INFINITY) : (ok0 ? d0 : INFINITY);
    if (fa > 1e30) fa = INFINITY;
    v->sky_depth = near_is_0 ? 1.0f : 0.0f;
    tyn__gl_eye *e = &v->eye;
    for (int i = 0; i < 3; i++) {
        e->r[i] = (float)rows[0][i];
        e->u[i] = (float)rows[1][i];
        e->f[i] = (float)-rows[2][i];
        e->pos[i] = -(float)(rows[0][i] * V[12] + rows[1][i] * V[13] + rows[2][i] * V[14]);
    }
    /* NDC x = (px X + (P[8]/w) Z) / -Z: at Z = -1, X = (x + P[8]/w) / px */
    e->sx = (float)(1.0 / px);
    e->sy = (float)(1.0 / py);
    e->ox = (float)(P[8] / w / px);
    e->oy = (float)(P[9] / w / py);
    e->near_plane = (float)n;
    e->far_plane = (float)fa;
    if (!(in->max_fog_distance >= 0) || !isfinite(in->max_fog_distance)) {
        tyn__set_error(err, "view: max_fog_distance: expected a finite number >= 0 (0: none), got %g",
                       (double)in->max_fog_distance);
        return false;
    }
    v->max_fog_distance = in->max_fog_distance;
    v->depth_texture = in->depth_texture;
    if ((in->normal_texture != 0) != (in->albedo_texture != 0)) {
        tyn__set_error(err, "view: normal_texture and albedo_texture: expected both (the caller's surfaces) or neither, "
                            "got %u and %u", in->normal_texture, in->albedo_texture);
        return false;
    }
    v->normal_texture = in->normal_texture;
    v->albedo_texture = in->albedo_texture;
    v->normal_unsigned = in->normal_unsigned;
    memcpy(v->viewport, in->viewport, sizeof v->viewport);
    int ds = in->downsample ? in->downsample : 1;
    if (ds < 1 || ds > 4) {
        tyn__set_error(err, "view: downsample: expected 0 or 1 (every pixel), 2, 3 or 4, got %d", in->downsample);
        return false;
    }
    v->downsample = ds;
    tyn__gl_view_downsample(v);
    return true;
}

void tyn__gl_view_downsample(tyn__gl_view *v)
{
    /* the low grid's pixel i stands for the viewport's pixel ds i + ds / 2 (integer halves):
     * NDC X of that pixel's centre = alpha x + beta for the low grid's NDC x */
    int ds = v->downsample;
    tyn__gl_eye *e = &v->eye;
    for (int c = 0; c < 2; c++) {
        int W = v->viewport[2 + c], lo = W > 0 ? (W + ds - 1) / ds : 0;
        v->low[c] = lo;
        if (ds == 1 || W <= 0) continue;
        double alpha = (double)ds * lo / W, beta = alpha - 1 + (2.0 * (ds / 2) + 1 - ds) / W;
        float *s_ = c ? &e->sy : &e->sx, *o_ = c ? &e->oy : &e->ox;
        *o_ = (float)(beta * *s_ + *o_);
        *s_ = (float)(alpha * *s_);
    }
}

void tyn__gl_view_uniforms(const tyn__gl_program *g, const tyn__gl_view *v, const tyn__gl_eye *e)
{
    const float map[4] = {v->a, v->b, v->sky_depth, v->zero_to_one ? 1.0f : 0.0f};
    tyn__gl_set_4fv(g, TYN__U_DEPTH_MAP, map);
    float our[3] = {0, 0, v->max_fog_distance}; /* depth = B / z - A, as the volumes are rasterised */
    tyn__gl_eye_depth_row(e, &our[0], &our[1]);
    tyn__gl_set_3fv(g, TYN__U_OUR_DEPTH, our);
    const int ds[3] = {v->downsample, v->viewport[2] - 1, v->viewport[3] - 1};
    tyn__gl_set_3iv(g, TYN__U_DOWNSAMPLE, ds);
}

void tyn__gl_frame_begin(tyn__gl_frame *f)
{
    if (f->view) f->eye = f->view->eye;
    else eye_of_camera(f->camera, f->width, f->height, &f->eye);
    const tyn__gl_eye *e = &f->eye;
    tyn__gl_eye_view_proj(e, f->view_proj);
    tyn__gl_frame_block *b = &f->block;
    memset(b, 0, sizeof *b);
    memcpy(b->cam_pos, e->pos, sizeof b->cam_pos);
    memcpy(b->cam_f, e->f, sizeof b->cam_f);
    memcpy(b->cam_r, e->r, sizeof b->cam_r);
    memcpy(b->cam_u, e->u, sizeof b->cam_u);
    b->ray_sx = e->sx;
    b->ray_sy = e->sy;
    b->ray_off[0] = e->ox;
    b->ray_off[1] = e->oy;
    b->lambda_scale = f->gamma.lambda_scale;
    b->angle_scale = f->gamma.angle_scale;
    b->mu_scale = f->surf.mu_scale;
    const tyn_medium *m = f->medium;
    for (int i = 0; i < 3; i++) {
        b->ext[i] = m ? (float)m->extinction[i] : 0.0f;
        b->scat[i] = m ? (float)(m->extinction[i] * m->albedo[i]) : 0.0f;
        b->ambient[i] = m ? (float)m->ambient[i] : 0.0f;
    }
    b->medium = m != NULL;
    b->bounded = m && m->bounded;
    for (int i = 0; m && m->bounded && i < 3; i++) {
        b->box_lo[i] = (float)m->bounds_min[i];
        b->box_hi[i] = (float)m->bounds_max[i];
    }
    b->size[0] = (float)f->width;
    b->size[1] = (float)f->height;
    b->phase_g = f->phase_g;
    glNamedBufferSubData(f->ubo, 0, sizeof *b, b);
    tyn__gl_frame_iss_layers(f);
    tyn__gl_frame_bind_block(f);
    glBindTextureUnit(TYN__UNIT_GAMMA, f->tex_gamma);
    glBindTextureUnit(TYN__UNIT_PHASE, f->tex_phase);
    glBindTextureUnit(TYN__UNIT_SURFACE, f->tex_surface);
    f->nq = 0;
}

void tyn__gl_frame_stamp(tyn__gl_frame *f, int tag)
{
    if (f->nq == f->query_cap) {
        int cap = 2 * f->query_cap + 16;
        f->queries = tyn__xrealloc(f->queries, sizeof *f->queries * (size_t)cap);
        f->query_tag = tyn__xrealloc(f->query_tag, sizeof *f->query_tag * (size_t)cap);
        glGenQueries(cap - f->query_cap, f->queries + f->query_cap);
        f->query_cap = cap;
    }
    glQueryCounter(f->queries[f->nq], GL_TIMESTAMP);
    f->query_tag[f->nq++] = tag;
}

void tyn__gl_frame_read_stamps(const tyn__gl_frame *f, double *surface_ms, double *shadow_ms, double *light_ms)
{
    double ms[5] = {0, 0, 0, 0, 0};
    GLuint64 prev = 0;
    for (int i = 0; i < f->nq; i++) {
        GLuint64 t = 0;
        glGetQueryObjectui64v(f->queries[i], GL_QUERY_RESULT, &t);
        if (i > 0) ms[f->query_tag[i]] += 1e-6 * (double)(t - prev);
        prev = t;
    }
    *surface_ms = ms[TYN__STAMP_SURFACE];
    *shadow_ms = ms[TYN__STAMP_SHADOW];
    *light_ms = ms[TYN__STAMP_LIGHT];
}

void tyn__gl_frame_bind_gbuffer(const tyn__gl_frame *f)
{
    glBindTextureUnit(TYN__UNIT_DIST, f->tex_dist);
    glBindTextureUnit(TYN__UNIT_NORMAL, f->tex_normal);
    glBindTextureUnit(TYN__UNIT_DIFFUSE, f->tex_diffuse);
    glBindTextureUnit(TYN__UNIT_SPECULAR, f->tex_specular);
}

void tyn__gl_frame_draw_objects(const tyn__gl_frame *f, const tyn__gl_program *p, bool casters_only)
{
    glUseProgram(p->id);
    for (int i = 0; i < f->num_objects; i++) {
        const tyn__gl_object *o = &f->objects[i];
        if (casters_only ? !o->casts_shadows : !o->drawn) continue;
        const float *M = f->models + 16 * (size_t)i;
        float N[9];
        tyn__gl_set_mat4(p, TYN__U_MODEL, M);
        if (p->loc[TYN__U_NORMAL_MAT] >= 0) { /* the shadow maps' programs have no shading */
            const tyn_material *mt = &f->materials[o->material];
            tyn__normal_matrix(M, N);
            tyn__gl_set_mat3(p, TYN__U_NORMAL_MAT, N);
            tyn__gl_set_3fv(p, TYN__U_DIFFUSE, mt->diffuse);
            tyn__gl_set_3fv(p, TYN__U_SPECULAR, mt->specular);
            tyn__gl_set_1f(p, TYN__U_SHININESS, mt->shininess);
            tyn__gl_set_1f(p, TYN__U_ISS_LAYER, (float)f->iss_layer[o->material]);
        }
        glBindVertexArray(f->meshes[o->gl_mesh].vao);
        glDrawArrays(GL_TRIANGLES, 0, f->meshes[o->gl_mesh].count);
    }
}

void tyn__gl_frame_fullscreen(const tyn__gl_frame *f)
{
    glBindVertexArray(f->vao_empty);
    glDrawArrays(GL_TRIANGLES, 0, 3);
}
