/* Programs: the embedded shader files (cmake/embed.cmake), compile and link, and the
 * uniform table. Uniforms are named by one enum; their locations are looked up once,
 * at link, and a program must have exactly the plain uniforms its desc lists, so a
 * misspelt or forgotten uniform is an error at link, not a silent location -1. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gl/internal.h"

extern const tyn__embedded tyn__shaders[];

const char *tyn__gl_fail_shader;
long tyn__gl_programs_linked;

static const char *const uniform_names[TYN__U_COUNT] = {
    [TYN__U_VIEW_PROJ] = "uViewProj",       [TYN__U_MODEL] = "uModel",
    [TYN__U_NORMAL_MAT] = "uNormalMat",     [TYN__U_DIFFUSE] = "uDiffuse",
    [TYN__U_SPECULAR] = "uSpecular",        [TYN__U_SHININESS] = "uShininess", [TYN__U_ISS_LAYER] = "uIssLayer",
    [TYN__U_SURFACE_TERMS] = "uSurfaceTerms", [TYN__U_CAPACITY] = "uCapacity",
    [TYN__U_LIGHT_POS] = "uLightPos",
    [TYN__U_LIGHT_I] = "uLightI",           [TYN__U_ISS] = "uIss",
    [TYN__U_VOLUMETRIC] = "uVolumetric",    [TYN__U_SHADOWS] = "uShadows",
    [TYN__U_SORTED_ORDER] = "uSortedOrder", [TYN__U_MODE] = "uMode",
    [TYN__U_EXPOSURE] = "uExposure",        [TYN__U_ORIGIN] = "uOrigin",
    [TYN__U_SCALE] = "uScale",              [TYN__U_SHADOW_FAR] = "uShadowFar",
    [TYN__U_NUM_LIGHTS] = "uNumLights",     [TYN__U_SHADOW_TEXEL] = "uShadowTexel",
    [TYN__U_BOX_LO] = "uBoxLo",             [TYN__U_BOX_HI] = "uBoxHi",
    [TYN__U_Z0] = "uZ0",                    [TYN__U_ZFAR] = "uZFar",
    [TYN__U_GRID] = "uGrid",                [TYN__U_STEPS] = "uSteps",
    [TYN__U_FRAME] = "uFrame",              [TYN__U_EYE_COUNT] = "uEyeCount",
    [TYN__U_SPOT_DIR] = "uSpotDir",         [TYN__U_SPOT_COS] = "uSpotCos",
    [TYN__U_SPOT_LAYER] = "uSpotLayer",     [TYN__U_SPOT_BINS] = "uSpotBins",
    [TYN__U_DEPTH_MAP] = "uDepthMap",       [TYN__U_OUR_DEPTH] = "uOurDepth",
    [TYN__U_DIRECT] = "uDirect",            [TYN__U_CALLER_SURFACES] = "uCallerSurfaces",
    [TYN__U_DOWNSAMPLE] = "uDownsample",  [TYN__U_REACH] = "uReach",
    [TYN__U_JITTER] = "uJitter",           [TYN__U_PREV_VIEW_PROJ] = "uPrevViewProj",
    [TYN__U_PREV_SLICES] = "uPrevSlices",  [TYN__U_LATTICE] = "uLattice",
    [TYN__U_MAP_LAYER] = "uMapLayer",      [TYN__U_FACE] = "uFace",
    [TYN__U_IMPORT] = "uImport",           [TYN__U_SUN_SPACE] = "uSunSpace",
    [TYN__U_SUN_INV] = "uSunInv",          [TYN__U_SUN_FOOT] = "uSunFoot",
    [TYN__U_PROBE] = "uProbe",             [TYN__U_REFINE] = "uRefine",
};

/* a shader's compile status or a program's link status; on failure err gets the log
 * after the label and the object is deleted */
static bool status_ok(GLuint obj, bool program, const char *label, tyn_error *err)
{
    GLint ok;
    if (program) glGetProgramiv(obj, GL_LINK_STATUS, &ok);
    else glGetShaderiv(obj, GL_COMPILE_STATUS, &ok);
    if (ok) return true;
    char log[2048];
    if (program) glGetProgramInfoLog(obj, sizeof log, NULL, log);
    else glGetShaderInfoLog(obj, sizeof log, NULL, log);
    tyn__set_error(err, "%s: %s", label, log);
    if (program) glDeleteProgram(obj);
    else glDeleteShader(obj);
    return false;
}

static GLuint compile(GLenum type, const char *const *parts, int n, const char *name, tyn_error *err)
{
    GLuint s = glCreateShader(type);
    static const char *const broken[] = {"#version 450 core\n", "this does not compile;\n"};
    if (tyn__gl_fail_shader && !strcmp(name, tyn__gl_fail_shader)) parts = broken, n = 2;
    glShaderSource(s, n, parts, NULL);
    glCompileShader(s);
    char label[128];
    snprintf(label, sizeof label, "shader %s", name);
    return status_ok(s, false, label, err) ? s : 0;
}

/* the Frame block, if p has it, laid out as tyn__gl_frame_block */
static bool check_frame_block(GLuint p, const char *name, tyn_error *err)
{
    GLuint block = glGetUniformBlockIndex(p, "Frame");
    if (block == GL_INVALID_INDEX) return true;
    GLint size = 0;
    glGetActiveUniformBlockiv(p, block, GL_UNIFORM_BLOCK_DATA_SIZE, &size);
    if ((size_t)size != sizeof(tyn__gl_frame_block)) {
        tyn__set_error(err, "program %s: the Frame block has %d bytes, tyn__gl_frame_block %zu", name, size,
                       sizeof(tyn__gl_frame_block));
        return false;
    }
    for (int i = 0; i < tyn__gl_frame_num_members; i++) {
        const tyn__gl_block_member *m = &tyn__gl_frame_members[i];
        GLuint index = GL_INVALID_INDEX;
        glGetUniformIndices(p, 1, &m->name, &index);
        GLint offset = -1;
        if (index != GL_INVALID_INDEX) glGetActiveUniformsiv(p, 1, &index, GL_UNIFORM_OFFSET, &offset);
        if (index != GL_INVALID_INDEX && (size_t)offset != m->offset) {
            tyn__set_error(err, "program %s: Frame.%s is at offset %d, tyn__gl_frame_block has it at %zu", name, m->name,
                           offset, m->offset);
            return false;
        }
    }
    return true;
}

/* every listed uniform found, every plain uniform listed */
static bool fill_uniforms(tyn__gl_program *out, const tyn__gl_program_desc *d, tyn_error *err)
{
    bool listed[TYN__U_COUNT] = {false};
    for (int i = 0; i < d->num_uniforms; i++) {
        tyn__uniform u = d->uniforms[i];
        out->loc[u] = glGetUniformLocation(out->id, uniform_names[u]);
        listed[u] = true;
        if (out->loc[u] < 0) {
            tyn__set_error(err, "program %s: uniform %s is not in the linked program (misspelt, or unused)", out->name,
                           uniform_names[u]);
            return false;
        }
    }
    GLint n = 0;
    glGetProgramiv(out->id, GL_ACTIVE_UNIFORMS, &n);
    for (GLuint i = 0; i < (GLuint)n; i++) {
        GLint block = -1, type = 0;
        glGetActiveUniformsiv(out->id, 1, &i, GL_UNIFORM_BLOCK_INDEX, &block);
        glGetActiveUniformsiv(out->id, 1, &i, GL_UNIFORM_TYPE, &type);
        char name[128];
        glGetActiveUniformName(out->id, i, sizeof name, NULL, name);
        bool opaque;
        switch (type) { /* samplers and images: bound in the GLSL */
        case GL_SAMPLER_2D: case GL_SAMPLER_2D_ARRAY: case GL_SAMPLER_3D: case GL_SAMPLER_CUBE_MAP_ARRAY_SHADOW:
        case GL_SAMPLER_CUBE_MAP_ARRAY: case GL_SAMPLER_CUBE:
        case GL_SAMPLER_2D_ARRAY_SHADOW:
        case GL_UNSIGNED_INT_IMAGE_2D: case GL_IMAGE_2D: case GL_IMAGE_2D_ARRAY: case GL_IMAGE_3D: opaque = true; break;
        default: opaque = false;
        }
        if (block >= 0 || opaque) continue;
        bool known = false;
        for (int u = 0; u < TYN__U_COUNT; u++)
            if (listed[u] && !strcmp(name, uniform_names[u])) known = true;
        if (!known) {
            tyn__set_error(err, "program %s: uniform %s is not in its desc's list (it would never be set)", out->name,
                           name);
            return false;
        }
    }
    return true;
}

bool tyn__gl_program_link(const tyn__gl_program_desc *d, tyn__gl_program *out, tyn_error *err)
{
    memset(out, 0, sizeof *out);
    for (int u = 0; u < TYN__U_COUNT; u++) out->loc[u] = -1;
    out->name = d->main;
    static const char *header = "#version 450 core\n";
    const char *defines = tyn__embedded_find(tyn__shaders, "model_defines.glsl"),
               *frame = tyn__embedded_find(tyn__shaders, "frame.glsl"),
               *model = tyn__embedded_find(tyn__shaders, "model.glsl"),
               *vs = d->vs ? tyn__embedded_find(tyn__shaders, d->vs) : "",
               *fs = tyn__embedded_find(tyn__shaders, d->main);
    /* the extra files, by name, in their order */
    enum { MAX_EXTRA = 8 };
    const char *extra[MAX_EXTRA];
    int nextra = 0;
    bool found = true;
    for (const char *e = d->extra; e && *e && found;) {
        size_t n = strcspn(e, " ");
        char name[64];
        found = n > 0 && n < sizeof name && nextra < MAX_EXTRA;
        if (found) {
            memcpy(name, e, n);
            name[n] = '\0';
            found = (extra[nextra++] = tyn__embedded_find(tyn__shaders, name)) != NULL;
        }
        e += n + strspn(e + n, " ");
    }
    if (!defines || !frame || !model || !vs || !fs || !found) {
        tyn__set_error(err, "missing embedded shader (%s, %s, %s)", d->vs ? d->vs : "-", d->main, d->extra ? d->extra : "-");
        return false;
    }
    GLuint p = glCreateProgram();
    if (d->vs) {
        const char *vparts[] = {header, d->defines ? d->defines : "", vs}; /* the desc's defines too */
        GLuint v = compile(GL_VERTEX_SHADER, vparts, 3, d->vs, err);
        if (!v) { glDeleteProgram(p); return false; }
        glAttachShader(p, v);
        glDeleteShader(v);
    }
    const char *fparts[6 + MAX_EXTRA] = {header, d->defines ? d->defines : "", defines, frame, model};
    int nparts = 5;
    for (int i = 0; i < nextra; i++) fparts[nparts++] = extra[i];
    fparts[nparts++] = fs;
    GLuint f = compile(d->vs ? GL_FRAGMENT_SHADER : GL_COMPUTE_SHADER, fparts, nparts, d->main, err);
    if (!f) { glDeleteProgram(p); return false; }
    glAttachShader(p, f);
    glDeleteShader(f);
    glLinkProgram(p);
    char label[128];
    snprintf(label, sizeof label, "program %s + %s", d->vs ? d->vs : "-", d->main);
    if (!status_ok(p, true, label, err)) return false;
    out->id = p;
    if (!fill_uniforms(out, d, err) || !check_frame_block(p, d->main, err)) {
        tyn__gl_program_release(out);
        return false;
    }
    tyn__gl_programs_linked++;
    return true;
}

bool tyn__gl_program_link_kept(const tyn__gl_program_desc *d, tyn__gl_program *out, tyn__gl_link_failure *kept,
                               tyn_error *err)
{
    if (!kept->failed) {
        tyn_error e = {{0}};
        if (tyn__gl_program_link(d, out, &e)) return true;
        kept->failed = true;
        memcpy(kept->error, e.msg, sizeof kept->error);
    }
    tyn__set_error(err, "%s", kept->error);
    return false;
}

void tyn__gl_program_release(tyn__gl_program *p)
{
    if (p->id) glDeleteProgram(p->id);
    p->id = 0;
}

GLint tyn__gl_loc(const tyn__gl_program *p, tyn__uniform u)
{
    if (p->loc[u] < 0) {
        fprintf(stderr, "tyndall: %s:%d: program %s has no uniform %s in its desc\n", __FILE__, __LINE__, p->name,
                uniform_names[u]);
        abort();
    }
    return p->loc[u];
}

void tyn__gl_set_1i(const tyn__gl_program *p, tyn__uniform u, int v) { glProgramUniform1i(p->id, tyn__gl_loc(p, u), v); }
void tyn__gl_set_1ui(const tyn__gl_program *p, tyn__uniform u, unsigned v) { glProgramUniform1ui(p->id, tyn__gl_loc(p, u), v); }
void tyn__gl_set_1f(const tyn__gl_program *p, tyn__uniform u, float v) { glProgramUniform1f(p->id, tyn__gl_loc(p, u), v); }
void tyn__gl_set_2f(const tyn__gl_program *p, tyn__uniform u, float a, float b) { glProgramUniform2f(p->id, tyn__gl_loc(p, u), a, b); }
void tyn__gl_set_3fv(const tyn__gl_program *p, tyn__uniform u, const float v[3]) { glProgramUniform3fv(p->id, tyn__gl_loc(p, u), 1, v); }
void tyn__gl_set_4fv(const tyn__gl_program *p, tyn__uniform u, const float v[4]) { glProgramUniform4fv(p->id, tyn__gl_loc(p, u), 1, v); }
void tyn__gl_set_3iv(const tyn__gl_program *p, tyn__uniform u, const int v[3]) { glProgramUniform3iv(p->id, tyn__gl_loc(p, u), 1, v); }
void tyn__gl_set_mat3(const tyn__gl_program *p, tyn__uniform u, const float m[9])
{
    glProgramUniformMatrix3fv(p->id, tyn__gl_loc(p, u), 1, GL_FALSE, m);
}
void tyn__gl_set_mat4(const tyn__gl_program *p, tyn__uniform u, const float m[16])
{
    glProgramUniformMatrix4fv(p->id, tyn__gl_loc(p, u), 1, GL_FALSE, m);
}
