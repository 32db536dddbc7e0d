/* fog_over_my_scene: a small engine of its own that adds tyndall's single scattering and
 * volumetric shadows to the frame it draws (docs/embedding.md).
 *
 *   cc fog_over_my_scene.c -o fog $(pkg-config --cflags --libs tyndall glfw3 epoxy)
 *   ./fog [--frames N]
 *
 * The application owns the window, the shaders, the camera and the geometry:
 * - its camera: a view matrix and a reversed-Z projection with an infinite far plane
 *   (glClipControl(GL_LOWER_LEFT, GL_ZERO_TO_ONE), a 32-bit float depth texture), jittered
 *   by a sub-pixel offset every frame as a TAA renderer's is;
 * - its geometry: one interleaved vertex buffer (position, normal: 24 bytes a vertex)
 *   holding a floor, a pillar that turns, and a crate. It hands tyndall the floor and
 *   the pillar as shadow casters straight from that buffer (tyn_renderer_add_mesh, no
 *   repacking) with their model matrices (add_instance, set_instance every frame); the
 *   crate it draws but does not hand over: it casts no volumetric shadow, but it still
 *   hides the glow behind it, through the application's depth;
 * - resizing: the window's size is the frame's; tyn_renderer_resize keeps the tables.
 * tyndall gets no scene: the medium, its phase function and the light
 * (tyn_renderer_create_effect), and every frame the light and the
 * frame (tyn_view: matrices, depth texture, colour target); tyn_renderer_composite_view
 * then blends the medium over the application's image: colour = in-scattered + colour x T. */
#include <epoxy/gl.h>
#include <GLFW/glfw3.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <tyndall/gl.h>

/* what tyndall needs of the world beyond the casters: the medium and the light */
static const tyn_medium medium = {.extinction = {0.18, 0.18, 0.18}, .albedo = {0.9, 0.9, 0.9},
                                  .ambient = {0.002, 0.002, 0.002}};
static const tyn_light lamp = {.type = TYN_LIGHT_POINT, .position = {0, 2.5f, -1.5f}, .intensity = {30, 24, 16}};

/* the application's vertex buffer: floor (6 vertices), pillar (36), crate (36) */
enum { FLOOR_FIRST = 0, FLOOR_COUNT = 6, PILLAR_FIRST = 6, BOX_COUNT = 36, CRATE_FIRST = 42, NUM_VERTICES = 78 };
typedef struct vertex { float pos[3], normal[3]; } vertex;

static int add_box(vertex *v, const float lo[3], const float hi[3])
{
    static const int tri[6] = {0, 1, 2, 0, 2, 3};
    int n = 0;
    for (int axis = 0; axis < 3; axis++)
        for (int side = 0; side < 2; side++) {
            int a = (axis + 1) % 3, b = (axis + 2) % 3;
            float q[4][3];
            for (int k = 0; k < 4; k++) {
                q[k][axis] = side ? hi[axis] : lo[axis];
                q[k][a] = (k == 1 || k == 2) ? hi[a] : lo[a];
                q[k][b] = k >= 2 ? hi[b] : lo[b];
            }
            for (int i = 0; i < 6; i++, n++) {
                int k = side ? tri[i] : tri[5 - i]; /* counter-clockwise seen from outside */
                memcpy(v[n].pos, q[k], sizeof q[k]);
                memset(v[n].normal, 0, sizeof v[n].normal);
                v[n].normal[axis] = side ? 1.0f : -1.0f;
            }
        }
    return n;
}

static void build_vertices(vertex *v)
{
    const float P = 10;
    const float floor_q[4][3] = {{-P, 0, -P}, {-P, 0, P}, {P, 0, P}, {P, 0, -P}};
    const int tri[6] = {0, 1, 2, 0, 2, 3};
    for (int i = 0; i < FLOOR_COUNT; i++) {
        memcpy(v[FLOOR_FIRST + i].pos, floor_q[tri[i]], sizeof floor_q[0]);
        v[FLOOR_FIRST + i].normal[0] = v[FLOOR_FIRST + i].normal[2] = 0;
        v[FLOOR_FIRST + i].normal[1] = 1;
    }
    add_box(v + PILLAR_FIRST, (const float[3]){-0.4f, 0, -0.4f}, (const float[3]){0.4f, 1.8f, 0.4f});
    add_box(v + CRATE_FIRST, (const float[3]){-0.35f, 0, -0.35f}, (const float[3]){0.35f, 0.7f, 0.35f});
}

static const char *vs_src =
    "#version 450 core\n"
    "layout(location = 0) in vec3 aPos; layout(location = 1) in vec3 aNormal;\n"
    "uniform mat4 uViewProj, uModel; out vec3 vPos; out vec3 vNormal;\n"
    "void main() { vec4 w = uModel * vec4(aPos, 1.0); vPos = w.xyz; vNormal = mat3(uModel) * aNormal;\n"
    "  gl_Position = uViewProj * w; }\n";
/* the application's own shading: Lambert from a point light, no shadows, no fog */
static const char *fs_src =
    "#version 450 core\n"
    "in vec3 vPos; in vec3 vNormal; uniform vec3 uLight, uIntensity, uAlbedo; out vec4 oColor;\n"
    "void main() { vec3 l = uLight - vPos; float r2 = dot(l, l); vec3 n = normalize(vNormal);\n"
    "  float c = max(dot(n, l * inversesqrt(r2)), 0.0);\n"
    "  oColor = vec4(uAlbedo / 3.14159265 * uIntensity * c / r2, 1.0); }\n";

static GLuint compile(GLenum type, const char *src)
{
    GLuint s = glCreateShader(type);
    glShaderSource(s, 1, &src, NULL);
    glCompileShader(s);
    GLint ok;
    glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
    if (!ok) {
        char log[1024];
        glGetShaderInfoLog(s, sizeof log, NULL, log);
        fprintf(stderr, "fog_over_my_scene: shader: %s\n", log);
        exit(1);
    }
    return s;
}

/* column-major 4x4 helpers */
static void mul(const float a[16], const float b[16], float out[16])
{
    for (int i = 0; i < 4; i++)
        for (int j = 0; j < 4; j++) {
            float s = 0;
            for (int k = 0; k < 4; k++) s += a[k * 4 + j] * b[i * 4 + k];
            out[i * 4 + j] = s;
        }
}

static void look_at(const float eye[3], const float target[3], float V[16])
{
    float f[3], r[3], u[3], len = 0;
    for (int i = 0; i < 3; i++) { f[i] = target[i] - eye[i]; len += f[i] * f[i]; }
    for (int i = 0; i < 3; i++) f[i] /= sqrtf(len);
    r[0] = -f[2]; r[1] = 0; r[2] = f[0]; /* f x (0, 1, 0) */
    len = sqrtf(r[0] * r[0] + r[2] * r[2]);
    r[0] /= len; r[2] /= len;
    u[0] = r[1] * f[2] - r[2] * f[1]; u[1] = r[2] * f[0] - r[0] * f[2]; u[2] = r[0] * f[1] - r[1] * f[0];
    float m[16] = {r[0], u[0], -f[0], 0, r[1], u[1], -f[1], 0, r[2], u[2], -f[2], 0,
                   -(r[0] * eye[0] + r[1] * eye[1] + r[2] * eye[2]), -(u[0] * eye[0] + u[1] * eye[1] + u[2] * eye[2]),
                   f[0] * eye[0] + f[1] * eye[1] + f[2] * eye[2], 1};
    memcpy(V, m, sizeof m);
}

/* reversed Z, infinite far plane (depth = near / z), shifted by (jx, jy) pixels */
static void projection(float fov_y_deg, int w, int h, float near_plane, float jx, float jy, float P[16])
{
    float t = tanf(0.5f * fov_y_deg * 3.14159265f / 180), aspect = (float)w / (float)h;
    float m[16] = {1 / (t * aspect), 0, 0, 0, 0, 1 / t, 0, 0, -2 * jx / w, -2 * jy / h, 0, -1, 0, 0, near_plane, 0};
    memcpy(P, m, sizeof m);
}

static void translate_rotate_y(float x, float z, float angle, float M[16])
{
    float c = cosf(angle), s = sinf(angle);
    float m[16] = {c, 0, -s, 0, 0, 1, 0, 0, s, 0, c, 0, x, 0, z, 1};
    memcpy(M, m, sizeof m);
}

/* the application's frame targets: linear colour and a float depth texture */
typedef struct targets { GLuint fbo, color, depth; int w, h; } targets;

static void targets_make(targets *t, int w, int h)
{
    if (t->fbo) {
        glDeleteFramebuffers(1, &t->fbo);
        glDeleteTextures(1, &t->color);
        glDeleteTextures(1, &t->depth);
    }
    t->w = w;
    t->h = h;
    glCreateTextures(GL_TEXTURE_2D, 1, &t->color);
    glTextureStorage2D(t->color, 1, GL_RGBA16F, w, h);
    glCreateTextures(GL_TEXTURE_2D, 1, &t->depth);
    glTextureStorage2D(t->depth, 1, GL_DEPTH_COMPONENT32F, w, h);
    glCreateFramebuffers(1, &t->fbo);
    glNamedFramebufferTexture(t->fbo, GL_COLOR_ATTACHMENT0, t->color, 0);
    glNamedFramebufferTexture(t->fbo, GL_DEPTH_ATTACHMENT, t->depth, 0);
}

int main(int argc, char **argv)
{
    int frames = -1;
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--frames") && i + 1 < argc) frames = atoi(argv[++i]);
        else if (!strcmp(argv[i], "--help")) {
            printf("usage: fog_over_my_scene [--frames N]\n"
                   "Draws a floor, a turning pillar and a crate with its own GL code (reversed Z, a jittered\n"
                   "projection), hands the floor and the pillar to tyndall as shadow casters from its own\n"
                   "vertex buffer, and adds tyndall's fog with volumetric shadows over its frame at its\n"
                   "depth; the light circles the pillar; the window resizes. Esc quits.\n");
            return 0;
        } else {
            fprintf(stderr, "fog_over_my_scene: unknown option '%s' (try --help)\n", argv[i]);
            return 2;
        }
    }
    if (!glfwInit()) {
        fprintf(stderr, "fog_over_my_scene: no display (GLFW could not start); for headless images use "
                        "`tyndall render`\n");
        return 2;
    }
    glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 4);
    glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 5);
    glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
    GLFWwindow *win = glfwCreateWindow(960, 540, "tyndall: fog over my scene", NULL, NULL);
    if (!win) {
        fprintf(stderr, "fog_over_my_scene: no OpenGL 4.5 core window\n");
        glfwTerminate();
        return 2;
    }
    glfwMakeContextCurrent(win);
    glfwSwapInterval(1);

    tyn_error err;
    int W, H;
    glfwGetFramebufferSize(win, &W, &H);
    /* the effect alone: no scene, the medium, its phase function and the light */
    tyn_renderer *fog = tyn_renderer_create_effect(&(tyn_effect_desc){.width = W, .height = H, .medium = &medium,
        .phase = {.type = TYN_PHASE_HENYEY_GREENSTEIN, .g = 0.35}, .lights = &lamp, .num_lights = 1}, &err);
    if (!fog) { fprintf(stderr, "fog_over_my_scene: %s\n", err.msg); return 1; }

    /* the application's own resources */
    targets tg = {0};
    targets_make(&tg, W, H);
    GLuint vbo, vao, prog = glCreateProgram();
    glAttachShader(prog, compile(GL_VERTEX_SHADER, vs_src));
    glAttachShader(prog, compile(GL_FRAGMENT_SHADER, fs_src));
    glLinkProgram(prog);
    static vertex verts[NUM_VERTICES];
    build_vertices(verts);
    glCreateBuffers(1, &vbo);
    glNamedBufferStorage(vbo, sizeof verts, verts, 0);
    glCreateVertexArrays(1, &vao);
    glVertexArrayVertexBuffer(vao, 0, vbo, 0, sizeof(vertex));
    for (GLuint a = 0; a < 2; a++) {
        glEnableVertexArrayAttrib(vao, a);
        glVertexArrayAttribFormat(vao, a, 3, GL_FLOAT, GL_FALSE, a * 3 * sizeof(float));
        glVertexArrayAttribBinding(vao, a, 0);
    }

    /* the casters, from the same interleaved vertices (consecutive triangles, no indices) */
    int floor_mesh = tyn_renderer_add_mesh(fog, &(tyn_mesh_data){.positions = verts[FLOOR_FIRST].pos, .stride = sizeof(vertex),
                                                                  .num_vertices = FLOOR_COUNT}, &err);
    int pillar_mesh = tyn_renderer_add_mesh(fog, &(tyn_mesh_data){.positions = verts[PILLAR_FIRST].pos, .stride = sizeof(vertex),
                                                                   .num_vertices = BOX_COUNT}, &err);
    static const float identity[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
    float pillar_model[16], crate_model[16];
    translate_rotate_y(0, 0, 0, pillar_model);
    translate_rotate_y(1.2f, 0.9f, 0.4f, crate_model); /* drawn, not handed over */
    int pillar = -1;
    if (floor_mesh < 0 || pillar_mesh < 0 || tyn_renderer_add_instance(fog, floor_mesh, identity, &err) < 0 ||
        (pillar = tyn_renderer_add_instance(fog, pillar_mesh, pillar_model, &err)) < 0) {
        fprintf(stderr, "fog_over_my_scene: %s\n", err.msg);
        return 1;
    }
    static const float eye[3] = {0, 2.2f, 7}, target[3] = {0, 0.8f, 0};
    static const float halton[8][2] = {{0.5f, 0.333f}, {0.25f, 0.667f}, {0.75f, 0.111f}, {0.125f, 0.444f},
                                       {0.625f, 0.778f}, {0.375f, 0.222f}, {0.875f, 0.556f}, {0.0625f, 0.889f}};
    tyn_light light = *tyn_renderer_light(fog, 0);
    int rc = 0;
    for (int frame = 0; !glfwWindowShouldClose(win) && frame != frames; frame++) {
        double t = glfwGetTime();
        int fw, fh;
        glfwGetFramebufferSize(win, &fw, &fh);
        if (fw > 0 && fh > 0 && (fw != tg.w || fh != tg.h)) { /* the window was resized */
            targets_make(&tg, fw, fh);
            if (!tyn_renderer_resize(fog, fw, fh, &err)) { fprintf(stderr, "%s\n", err.msg); rc = 1; break; }
        }
        light.position[0] = (float)(2.0 * cos(0.7 * t));
        light.position[2] = (float)(2.0 * sin(0.7 * t));
        translate_rotate_y(0, 0, (float)(0.3 * t), pillar_model);
        if (!tyn_renderer_set_light(fog, 0, &light, &err) || !tyn_renderer_set_instance(fog, pillar, pillar_model, &err)) {
            fprintf(stderr, "%s\n", err.msg);
            rc = 1;
            break;
        }
        /* the camera, jittered by a sub-pixel offset (a TAA resolve would average them) */
        tyn_view view = {.viewport = {0, 0, tg.w, tg.h}, .depth_zero_to_one = true, .depth_texture = tg.depth,
                         .framebuffer = tg.fbo};
        look_at(eye, target, view.view);
        projection(50, tg.w, tg.h, 0.05f, halton[frame % 8][0] - 0.5f, halton[frame % 8][1] - 0.5f, view.proj);
        float vp[16];
        mul(view.proj, view.view, vp);

        /* 1. the application draws its scene its own way: reversed Z */
        glBindFramebuffer(GL_FRAMEBUFFER, tg.fbo);
        glViewport(0, 0, tg.w, tg.h);
        glClipControl(GL_LOWER_LEFT, GL_ZERO_TO_ONE);
        glEnable(GL_DEPTH_TEST);
        glDepthFunc(GL_GREATER);
        glClearColor(0, 0, 0, 1);
        glClearDepth(0.0);
        glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
        glUseProgram(prog);
        glUniformMatrix4fv(glGetUniformLocation(prog, "uViewProj"), 1, GL_FALSE, vp);
        glUniform3fv(glGetUniformLocation(prog, "uLight"), 1, light.position);
        glUniform3fv(glGetUniformLocation(prog, "uIntensity"), 1, light.intensity);
        glBindVertexArray(vao);
        const struct { int first, count; const float *model, albedo[3]; } draws[3] = {
            {FLOOR_FIRST, FLOOR_COUNT, identity, {0.6f, 0.6f, 0.6f}},
            {PILLAR_FIRST, BOX_COUNT, pillar_model, {0.7f, 0.6f, 0.5f}},
            {CRATE_FIRST, BOX_COUNT, crate_model, {0.5f, 0.35f, 0.2f}}};
        for (int i = 0; i < 3; i++) {
            glUniformMatrix4fv(glGetUniformLocation(prog, "uModel"), 1, GL_FALSE, draws[i].model);
            glUniform3fv(glGetUniformLocation(prog, "uAlbedo"), 1, draws[i].albedo);
            glDrawArrays(GL_TRIANGLES, draws[i].first, draws[i].count);
        }
        glDepthFunc(GL_LESS);
        glClipControl(GL_LOWER_LEFT, GL_NEGATIVE_ONE_TO_ONE);

        /* 2. tyndall adds the fog at the application's depth: glow, shafts, volumetric shadows */
        if (!tyn_renderer_composite_view(fog, &view, &err)) { fprintf(stderr, "%s\n", err.msg); rc = 1; break; }

        /* 3. to the window (linear to sRGB by the default framebuffer) */
        glEnable(GL_FRAMEBUFFER_SRGB);
        glBlitNamedFramebuffer(tg.fbo, 0, 0, 0, tg.w, tg.h, 0, 0, fw, fh, GL_COLOR_BUFFER_BIT, GL_LINEAR);
        glDisable(GL_FRAMEBUFFER_SRGB);
        glfwSwapBuffers(win);
        glfwPollEvents();
        if (glfwGetKey(win, GLFW_KEY_ESCAPE) == GLFW_PRESS) break;
    }
    tyn_renderer_destroy(fog);
    glfwDestroyWindow(win);
    glfwTerminate();
    return rc;
}
