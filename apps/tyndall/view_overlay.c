/* The viewer's text overlay (view_overlay.h): stb_easy_font turns text into quads of
 * 16-byte vertices (x, y, z floats and an RGBA byte colour); one program draws them, and
 * a dark quad behind them, as indexed triangles in pixel coordinates. */
#include "view_overlay.h"

#include <epoxy/gl.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-function"
#pragma GCC diagnostic ignored "-Wsign-compare"
#pragma GCC diagnostic ignored "-Wshadow"
#include <stb_easy_font.h>
#pragma GCC diagnostic pop

enum { MAX_QUADS = 16384, VERTEX_BYTES = 16 };

struct tyn_overlay {
    GLuint prog, vao, vbo, ibo;
    GLint u_screen, u_scale, u_origin;
    unsigned char *verts;           /* MAX_QUADS * 4 vertices */
};

static const char *vs =
    "#version 450 core\n"
    "layout(location = 0) in vec2 aPos;\n"
    "layout(location = 1) in vec4 aColor;\n"
    "uniform vec2 uScreen, uOrigin;\n"
    "uniform float uScale;\n"
    "out vec4 vColor;\n"
    "void main() {\n"
    "    vec2 p = uOrigin + aPos * uScale;\n"
    "    gl_Position = vec4(2.0 * p.x / uScreen.x - 1.0, 1.0 - 2.0 * p.y / uScreen.y, 0.0, 1.0);\n"
    "    vColor = aColor;\n"
    "}\n";
static const char *fs =
    "#version 450 core\n"
    "in vec4 vColor;\n"
    "out vec4 oColor;\n"
    "void main() { oColor = vColor; }\n";

static GLuint compile(GLenum type, const char *src)
{
    GLuint s = glCreateShader(type);
    glShaderSource(s, 1, &src, NULL);
    glCompileShader(s);
    GLint ok = 0;
    glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
    if (!ok) {
        char log[1024];
        glGetShaderInfoLog(s, sizeof log, NULL, log);
        fprintf(stderr, "tyndall view: the overlay's shader does not compile: %s\n", log);
        glDeleteShader(s);
        return 0;
    }
    return s;
}

tyn_overlay *tyn_overlay_create(void)
{
    tyn_overlay *o = calloc(1, sizeof *o);
    if (!o) return NULL;
    o->verts = malloc((size_t)MAX_QUADS * 4 * VERTEX_BYTES);
    GLuint v = compile(GL_VERTEX_SHADER, vs), f = compile(GL_FRAGMENT_SHADER, fs);
    if (!o->verts || !v || !f) {
        if (v) glDeleteShader(v);
        if (f) glDeleteShader(f);
        free(o->verts);
        free(o);
        return NULL;
    }
    o->prog = glCreateProgram();
    glAttachShader(o->prog, v);
    glAttachShader(o->prog, f);
    glLinkProgram(o->prog);
    glDeleteShader(v);
    glDeleteShader(f);
    GLint ok = 0;
    glGetProgramiv(o->prog, GL_LINK_STATUS, &ok);
    if (!ok) {
        fprintf(stderr, "tyndall view: the overlay's program does not link\n");
        tyn_overlay_destroy(o);
        return NULL;
    }
    o->u_screen = glGetUniformLocation(o->prog, "uScreen");
    o->u_scale = glGetUniformLocation(o->prog, "uScale");
    o->u_origin = glGetUniformLocation(o->prog, "uOrigin");
    /* quads as two triangles each: one index buffer for the most quads a draw takes */
    unsigned *idx = malloc(sizeof *idx * 6 * MAX_QUADS);
    if (!idx) { tyn_overlay_destroy(o); return NULL; }
    for (unsigned q = 0; q < MAX_QUADS; q++) {
        unsigned b = 4 * q, *t = idx + 6 * q;
        t[0] = b; t[1] = b + 1; t[2] = b + 2; t[3] = b; t[4] = b + 2; t[5] = b + 3;
    }
    glCreateBuffers(1, &o->ibo);
    glNamedBufferStorage(o->ibo, sizeof *idx * 6 * MAX_QUADS, idx, 0);
    free(idx);
    glCreateBuffers(1, &o->vbo);
    glNamedBufferStorage(o->vbo, (GLsizeiptr)MAX_QUADS * 4 * VERTEX_BYTES, NULL, GL_DYNAMIC_STORAGE_BIT);
    glCreateVertexArrays(1, &o->vao);
    glVertexArrayVertexBuffer(o->vao, 0, o->vbo, 0, VERTEX_BYTES);
    glVertexArrayElementBuffer(o->vao, o->ibo);
    glEnableVertexArrayAttrib(o->vao, 0);
    glEnableVertexArrayAttrib(o->vao, 1);
    glVertexArrayAttribFormat(o->vao, 0, 2, GL_FLOAT, GL_FALSE, 0);
    glVertexArrayAttribFormat(o->vao, 1, 4, GL_UNSIGNED_BYTE, GL_TRUE, 12);
    glVertexArrayAttribBinding(o->vao, 0, 0);
    glVertexArrayAttribBinding(o->vao, 1, 0);
    return o;
}

void tyn_overlay_destroy(tyn_overlay *o)
{
    if (!o) return;
    if (o->prog) glDeleteProgram(o->prog);
    if (o->vao) glDeleteVertexArrays(1, &o->vao);
    if (o->vbo) glDeleteBuffers(1, &o->vbo);
    if (o->ibo) glDeleteBuffers(1, &o->ibo);
    free(o->verts);
    free(o);
}

static void put_vertex(unsigned char *v, float x, float y, const unsigned char rgba[4])
{
    float p[3] = {x, y, 0};
    memcpy(v, p, sizeof p);
    memcpy(v + 12, rgba, 4);
}

/* the text's quads after the panel's, into o->verts; the number of quads in all */
static int put_text(tyn_overlay *o, int quads, float x, float y, char *t)
{
    static const unsigned char ink[4] = {255, 255, 255, 255};
    return quads + stb_easy_font_print(x, y, t, (unsigned char *)ink, o->verts + (size_t)quads * 4 * VERTEX_BYTES,
                                       (MAX_QUADS - quads) * 4 * VERTEX_BYTES);
}

/* a copy with the characters the font has */
static char *printable(const char *text, size_t n)
{
    char *t = malloc(n + 1);
    if (!t) return NULL;
    for (size_t i = 0; i < n; i++) t[i] = text[i] == '\n' || (text[i] >= ' ' && text[i] <= '~') ? text[i] : '?';
    t[n] = '\0';
    return t;
}

static void draw(tyn_overlay *o, char *left, char *right, int x, int y, float scale, int fb_w, int fb_h)
{
    /* the panel: the text's box with a margin, dark and translucent, drawn first */
    float gap = right ? 12.0f : 0.0f, wl = (float)stb_easy_font_width(left), m = 4;
    float w = wl + (right ? gap + (float)stb_easy_font_width(right) : 0.0f), h = (float)stb_easy_font_height(left);
    static const unsigned char panel[4] = {0, 0, 0, 170};
    put_vertex(o->verts + 0 * VERTEX_BYTES, -m, -m, panel);
    put_vertex(o->verts + 1 * VERTEX_BYTES, w + m, -m, panel);
    put_vertex(o->verts + 2 * VERTEX_BYTES, w + m, h + m, panel);
    put_vertex(o->verts + 3 * VERTEX_BYTES, -m, h + m, panel);
    int quads = put_text(o, 1, 0, 0, left);
    if (right) quads = put_text(o, quads, wl + gap, 0, right);
    glNamedBufferSubData(o->vbo, 0, (GLsizeiptr)quads * 4 * VERTEX_BYTES, o->verts);
    glBindFramebuffer(GL_DRAW_FRAMEBUFFER, 0);
    glViewport(0, 0, fb_w, fb_h);
    glDisable(GL_DEPTH_TEST);
    glDisable(GL_STENCIL_TEST);
    glDisable(GL_CULL_FACE);
    glEnable(GL_BLEND);
    glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
    glUseProgram(o->prog);
    glUniform2f(o->u_screen, (float)fb_w, (float)fb_h);
    glUniform2f(o->u_origin, (float)x + m * scale, (float)y + m * scale);
    glUniform1f(o->u_scale, scale);
    glBindVertexArray(o->vao);
    glDrawElements(GL_TRIANGLES, 6 * quads, GL_UNSIGNED_INT, NULL);
    glBindVertexArray(0);
    glUseProgram(0);
    glDisable(GL_BLEND);
}

void tyn_overlay_draw(tyn_overlay *o, const char *text, int x, int y, float scale, int fb_w, int fb_h)
{
    if (!o || !text || fb_w <= 0 || fb_h <= 0) return;
    char *t = printable(text, strlen(text));
    if (t) draw(o, t, NULL, x, y, scale, fb_w, fb_h);
    free(t);
}

void tyn_overlay_draw_columns(tyn_overlay *o, const char *text, int split, int x, int y, float scale, int fb_w, int fb_h)
{
    if (!o || !text || fb_w <= 0 || fb_h <= 0 || split < 0) return;
    size_t n = strlen(text);
    char *t = printable(text, n), *left = malloc(n + 2), *right = malloc(n + 2);
    if (t && left && right) {
        size_t nl = 0, nr = 0;
        for (char *line = t; *line;) {
            size_t len = strcspn(line, "\n"), cut = len < (size_t)split ? len : (size_t)split;
            memcpy(left + nl, line, cut);
            nl += cut;
            left[nl++] = '\n';
            const char *r = line + cut;
            size_t rl = len - cut, skip = strspn(r, " ");
            memcpy(right + nr, r + (skip < rl ? skip : rl), rl - (skip < rl ? skip : rl));
            nr += rl - (skip < rl ? skip : rl);
            right[nr++] = '\n';
            line += len + (line[len] == '\n');
        }
        left[nl] = right[nr] = '\0';
        draw(o, left, right, x, y, scale, fb_w, fb_h);
    }
    free(t);
    free(left);
    free(right);
}
