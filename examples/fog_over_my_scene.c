/* fog_over_my_scene: an application that draws its own scene with its own GL code and
 * adds tyndall's single scattering and volumetric shadows to it.
 *
 *   cc fog_over_my_scene.c -o fog $(pkg-config --cflags --libs tyndall glfw3 epoxy)
 *   ./fog [--frames N]
 *
 * The application owns the window, the shaders and the geometry. tyndall gets the same
 * geometry once (as a scene: it needs the occluders for the shadow volumes and the
 * depth of the visible surfaces) and, every frame, the light's position; then
 * tyn_renderer_composite blends the medium over the application's image:
 * colour = in-scattered light + colour x e^{-k d}. */
#include <epoxy/gl.h>
#include <GLFW/glfw3.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <tyndall/gl.h>

/* the geometry, said once for tyndall ... */
static const char scene_json[] =
    "{\"camera\": {\"position\": [0, 2.2, 7], \"target\": [0, 0.8, 0], \"fov_y\": 50, \"near\": 0.1, \"far\": 100},"
    " \"image\": {\"width\": 960, \"height\": 540},"
    " \"medium\": {\"extinction\": 0.18, \"albedo\": 0.9, \"phase\": {\"type\": \"henyey-greenstein\", \"g\": 0.35},"
    "            \"ambient\": 0.002},"
    " \"lights\": [{\"position\": [0, 2.5, -1.5], \"intensity\": [30, 24, 16]}],"
    " \"objects\": [{\"type\": \"plane\", \"size\": 20},"
    "             {\"type\": \"box\", \"min\": [-0.6, 0, -0.6], \"max\": [0.6, 1.6, 0.6]}]}";

/* ... and drawn by the application's own code: 2 + 12 triangles, position + normal */
static int build_vertices(float *v)
{
    int n = 0;
    const float P = 10, lo[3] = {-0.6f, 0, -0.6f}, hi[3] = {0.6f, 1.6f, 0.6f};
    const float floor_q[4][3] = {{-P, 0, -P}, {-P, 0, P}, {P, 0, P}, {P, 0, -P}};
    const int tri[6] = {0, 1, 2, 0, 2, 3};
    for (int i = 0; i < 6; i++, n++) {
        memcpy(v + 6 * n, floor_q[tri[i]], sizeof(float) * 3);
        v[6 * n + 3] = 0; v[6 * n + 4] = 1; v[6 * n + 5] = 0;
    }
    for (int axis = 0; axis < 3; axis++)
        for (int side = 0; side < 2; side++) {
            int a = (axis + 1) % 3, b = (axis + 2) % 3;
            float q[4][3];
            for (int k = 0; k < 4; k++) {
                q[k][axis] = side ? hi[axis] : lo[axis];
                q[k][a] = (k == 1 || k == 2) ? hi[a] : lo[a];
                q[k][b] = (k >= 2) ? hi[b] : lo[b];
            }
            for (int i = 0; i < 6; i++, n++) {
                memcpy(v + 6 * n, q[tri[i]], sizeof(float) * 3);
                float nn[3] = {0, 0, 0};
                nn[axis] = side ? 1.0f : -1.0f;
                memcpy(v + 6 * n + 3, nn, sizeof nn);
            }
        }
    return n;
}

static const char *vs_src =
    "#version 450 core\n"
    "layout(location = 0) in vec3 aPos; layout(location = 1) in vec3 aNormal;\n"
    "uniform mat4 uViewProj; out vec3 vPos; out vec3 vNormal;\n"
    "void main() { vPos = aPos; vNormal = aNormal; gl_Position = uViewProj * vec4(aPos, 1.0); }\n";
/* the application's own shading: Lambert from a point light, no shadows, no fog */
static const char *fs_src =
    "#version 450 core\n"
    "in vec3 vPos; in vec3 vNormal; uniform vec3 uLight, uIntensity; out vec4 oColor;\n"
    "void main() { vec3 l = uLight - vPos; float r2 = dot(l, l); vec3 n = normalize(vNormal);\n"
    "  float c = max(dot(n, l * inversesqrt(r2)), 0.0);\n"
    "  oColor = vec4(0.6 / 3.14159265 * uIntensity * c / r2, 1.0); }\n";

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

/* the same camera convention as tyndall: look-at, vertical field of view, near/far */
static void view_proj(const tyn_camera *c, float aspect, float out[16])
{
    float f[3], r[3], u[3], len = 0;
    for (int i = 0; i < 3; i++) { f[i] = c->target[i] - c->position[i]; len += f[i] * f[i]; }
    for (int i = 0; i < 3; i++) f[i] /= sqrtf(len);
    r[0] = f[1] * c->up[2] - f[2] * c->up[1]; r[1] = f[2] * c->up[0] - f[0] * c->up[2]; r[2] = f[0] * c->up[1] - f[1] * c->up[0];
    len = sqrtf(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]);
    for (int i = 0; i < 3; i++) r[i] /= len;
    u[0] = r[1] * f[2] - r[2] * f[1]; u[1] = r[2] * f[0] - r[0] * f[2]; u[2] = r[0] * f[1] - r[1] * f[0];
    float t = tanf(0.5f * c->fov_y * 3.14159265f / 180), n = c->near_plane, fa = c->far_plane;
    float V[16] = {r[0], u[0], -f[0], 0, r[1], u[1], -f[1], 0, r[2], u[2], -f[2], 0, 0, 0, 0, 1};
    for (int i = 0; i < 3; i++) {
        V[12 + i] = -(V[i] * c->position[0] + V[4 + i] * c->position[1] + V[8 + i] * c->position[2]);
    }
    float Pm[16] = {1 / (t * aspect), 0, 0, 0, 0, 1 / t, 0, 0, 0, 0, -(fa + n) / (fa - n), -1, 0, 0, -2 * fa * n / (fa - n), 0};
    for (int i = 0; i < 4; i++)
        for (int j = 0; j < 4; j++) {
            float s = 0;
            for (int k = 0; k < 4; k++) s += Pm[k * 4 + j] * V[i * 4 + k];
            out[i * 4 + j] = s;
        }
}

int main(int argc, char **argv)
{
    int frames = -1;
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--frames") && i + 1 < argc) frames = atoi(argv[++i]);
        else if (!strcmp(argv[i], "--help")) {
            printf("usage: fog_over_my_scene [--frames N]\n"
                   "Draws a floor and a pillar with its own GL code, then adds tyndall's fog with\n"
                   "volumetric shadows; the light circles the pillar. Esc quits.\n");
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
    tyn_scene scene;
    if (!tyn_scene_parse_json(scene_json, sizeof scene_json - 1, "fog_over_my_scene", &scene, &err)) {
        fprintf(stderr, "fog_over_my_scene: %s\n", err.msg);
        return 1;
    }
    int W = 960, H = 540;
    tyn_renderer_desc desc = {.width = W, .height = H, .mode = TYN_MODE_FULL};
    tyn_renderer *fog = tyn_renderer_create(&scene, &desc, &err); /* on the application's context */
    if (!fog) { fprintf(stderr, "fog_over_my_scene: %s\n", err.msg); return 1; }

    /* the application's own resources: a float colour target with depth, a program, a mesh */
    GLuint color, depth, fbo, vbo, vao, prog = glCreateProgram();
    glCreateTextures(GL_TEXTURE_2D, 1, &color);
    glTextureStorage2D(color, 1, GL_RGBA16F, W, H);
    glCreateRenderbuffers(1, &depth);
    glNamedRenderbufferStorage(depth, GL_DEPTH_COMPONENT24, W, H);
    glCreateFramebuffers(1, &fbo);
    glNamedFramebufferTexture(fbo, GL_COLOR_ATTACHMENT0, color, 0);
    glNamedFramebufferRenderbuffer(fbo, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, depth);
    glAttachShader(prog, compile(GL_VERTEX_SHADER, vs_src));
    glAttachShader(prog, compile(GL_FRAGMENT_SHADER, fs_src));
    glLinkProgram(prog);
    float verts[6 * 42];
    int nverts = build_vertices(verts);
    glCreateBuffers(1, &vbo);
    glNamedBufferStorage(vbo, sizeof verts, verts, 0);
    glCreateVertexArrays(1, &vao);
    glVertexArrayVertexBuffer(vao, 0, vbo, 0, 6 * sizeof(float));
    for (GLuint a = 0; a < 2; a++) {
        glEnableVertexArrayAttrib(vao, a);
        glVertexArrayAttribFormat(vao, a, 3, GL_FLOAT, GL_FALSE, a * 3 * sizeof(float));
        glVertexArrayAttribBinding(vao, a, 0);
    }
    float vp[16];
    view_proj(tyn_renderer_camera(fog), (float)W / H, vp);

    for (int frame = 0; !glfwWindowShouldClose(win) && frame != frames; frame++) {
        double t = glfwGetTime();
        tyn_light light = *tyn_renderer_light(fog, 0);
        light.position[0] = (float)(2.0 * cos(0.7 * t));
        light.position[2] = (float)(2.0 * sin(0.7 * t));
        if (!tyn_renderer_set_light(fog, 0, &light, &err)) { fprintf(stderr, "%s\n", err.msg); break; }

        /* 1. the application draws its scene its own way */
        glBindFramebuffer(GL_FRAMEBUFFER, fbo);
        glViewport(0, 0, W, H);
        glEnable(GL_DEPTH_TEST);
        glClearColor(0, 0, 0, 1);
        glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
        glUseProgram(prog);
        glUniformMatrix4fv(glGetUniformLocation(prog, "uViewProj"), 1, GL_FALSE, vp);
        glUniform3fv(glGetUniformLocation(prog, "uLight"), 1, light.position);
        glUniform3fv(glGetUniformLocation(prog, "uIntensity"), 1, light.intensity);
        glBindVertexArray(vao);
        glDrawArrays(GL_TRIANGLES, 0, nverts);

        /* 2. tyndall adds the fog: glow, shafts and volumetric shadows */
        if (!tyn_renderer_composite(fog, fbo, 0, 0, W, H, &err)) { fprintf(stderr, "%s\n", err.msg); break; }

        /* 3. to the window (linear to sRGB by the default framebuffer) */
        int fw, fh;
        glfwGetFramebufferSize(win, &fw, &fh);
        glEnable(GL_FRAMEBUFFER_SRGB);
        glBlitNamedFramebuffer(fbo, 0, 0, 0, W, H, 0, 0, fw, fh, GL_COLOR_BUFFER_BIT, GL_LINEAR);
        glDisable(GL_FRAMEBUFFER_SRGB);
        glfwSwapBuffers(win);
        glfwPollEvents();
        if (glfwGetKey(win, GLFW_KEY_ESCAPE) == GLFW_PRESS) break;
    }
    tyn_renderer_destroy(fog);
    tyn_scene_release(&scene);
    glfwDestroyWindow(win);
    glfwTerminate();
    return 0;
}
