/* --shadows map (docs/shadow-map-volumes.md): a point or spot light's volumetric shadows
 * from its cube shadow map. The maps (cube_maps.c) are drawn where a light or a caster
 * moved; per light, the walls of its lit region are appended from its map
 * (lit_walls.comp) and drawn through the light pass's program for them
 * (tyn__gl_light_mesh_draw), which adds their share of the in-scattering and counts
 * them per pixel for the light pass. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "gl/internal.h"

enum { UNIT_MAP = 15, WALLS_BINDING = 6, HEADER = 32 }; /* light_common.glsl's uMapShadow; lit_walls.comp's */

void tyn__gl_map_destroy(tyn__gl_map_pass *mp)
{
    tyn__gl_cube_maps_destroy(&mp->cubes);
    tyn__gl_program_release(&mp->walls);
    tyn__gl_program_release(&mp->finish);
    for (int i = 0; i < mp->lw_cap; i++) glDeleteBuffers(1, &mp->lw[i].ssbo);
    free(mp->lw);
    glDeleteBuffers(1, &mp->log);
    glDeleteSamplers(1, &mp->raw);
    memset(mp, 0, sizeof *mp);
}

static void make_buffer(struct tyn__gl_map_walls *w, GLuint capacity)
{
    w->capacity = capacity;
    w->stamp = 0;
    glNamedBufferData(w->ssbo, HEADER + 16 * (GLsizeiptr)capacity, NULL, GL_DYNAMIC_COPY);
}

bool tyn__gl_map_begin(tyn__gl_map_pass *mp, tyn__gl_frame *f, int size, tyn_error *err)
{
    if (!mp->walls.id) {
        static const tyn__uniform u[] = {TYN__U_LATTICE, TYN__U_MAP_LAYER, TYN__U_SHADOW_FAR, TYN__U_LIGHT_POS,
                                         TYN__U_CAPACITY};
        const tyn__gl_program_desc d = {NULL, "lit_walls.comp", NULL, NULL, u, 5};
        const tyn__gl_program_desc e = {NULL, "lit_walls.comp", NULL, "#define TYN_WALLS_FINISH 1\n", u + 1, 4};
        if (!tyn__gl_program_link_kept(&d, &mp->walls, &mp->kept, err)) return false;
        if (!tyn__gl_program_link_kept(&e, &mp->finish, &mp->kept, err)) return false;
        glCreateSamplers(1, &mp->raw);
        glSamplerParameteri(mp->raw, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
        glSamplerParameteri(mp->raw, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
        glSamplerParameteri(mp->raw, GL_TEXTURE_COMPARE_MODE, GL_NONE);
    }
    int nl = f->num_lights > 0 ? f->num_lights : 1;
    if (mp->lw_cap < nl) {
        mp->lw = tyn__xrealloc(mp->lw, sizeof *mp->lw * (size_t)nl);
        for (int i = mp->lw_cap; i < nl; i++) {
            glCreateBuffers(1, &mp->lw[i].ssbo);
            make_buffer(&mp->lw[i], 3 * 4096);
        }
        glDeleteBuffers(1, &mp->log);
        glCreateBuffers(1, &mp->log);
        glNamedBufferData(mp->log, (GLsizeiptr)(sizeof(GLuint) * (size_t)nl), NULL, GL_DYNAMIC_COPY);
        mp->lw_cap = nl;
    }
    mp->walls_built = 0;
    static const GLuint zero = 0;
    glClearNamedBufferData(mp->log, GL_R32UI, GL_RED_INTEGER, GL_UNSIGNED_INT, &zero);
    /* the range: past every caster from every light (twice the diagonal of their box) */
    float lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    mp->casters = false;
    for (int i = 0; i < f->num_objects; i++)
        if (f->objects[i].casts_shadows) {
            tyn_mesh_bounds_placed(&f->objects[i].mesh, f->models + 16 * (size_t)i, lo, hi);
            mp->casters = true;
        }
    if (!mp->casters) return true; /* nothing casts a shadow: the lights need no map */
    for (int li = 0; li < f->num_lights; li++)
        for (int i = 0; i < 3 && !tyn__gl_type_of(&f->lights[li])->at_infinity; i++) {
            lo[i] = fminf(lo[i], f->lights[li].position[i]);
            hi[i] = fmaxf(hi[i], f->lights[li].position[i]);
        }
    float diag = 0;
    for (int i = 0; i < 3; i++) diag += (hi[i] - lo[i]) * (hi[i] - lo[i]);
    mp->range = 2.0f * sqrtf(diag) + 1e-3f;
    mp->size = size;
    bool ok = tyn__gl_cube_maps_draw(&mp->cubes, f, size, mp->range, err);
    glMemoryBarrier(GL_ALL_BARRIER_BITS); /* the maps finished before the walls' fetches */
    glBindFramebuffer(GL_FRAMEBUFFER, f->fbo);
    glViewport(0, 0, f->width, f->height);
    glBindTextureUnit(UNIT_MAP, mp->cubes.tex);
    return ok;
}

bool tyn__gl_map_light(const tyn__gl_map_pass *mp, const tyn_light *l)
{
    return mp->casters && !tyn__gl_type_of(l)->at_infinity;
}

bool tyn__gl_map_draw(tyn__gl_map_pass *mp, tyn__gl_light_pass *lp, tyn__gl_shadow_pass *sp, tyn__gl_frame *f,
                      const tyn_light *light, tyn__gl_light_flags flags, tyn_error *err)
{
    struct tyn__gl_map_walls *w = &mp->lw[flags.index];
    /* the walls are kept while the light's map is (it and the casters did not move); the
     * eye's place and the draw's count are made again every frame */
    bool build = w->stamp != mp->cubes.stamp[flags.index];
    /* the last light's passes, which read the count image (and, built anew, a header),
     * finished before they are reset: llvmpipe otherwise let the second light of two start
     * on them early (gl-sixteen-lights' first two lights: 0.23 relative L1 without, 5.9e-4
     * with) */
    glMemoryBarrier(GL_ALL_BARRIER_BITS);
    static const GLuint zero[8] = {0};
    if (build) glNamedBufferSubData(w->ssbo, 0, HEADER, zero);
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, WALLS_BINDING, w->ssbo);
    glBindSampler(UNIT_MAP, mp->raw); /* the distances themselves, not compared */
    const tyn__gl_program *progs[2] = {&mp->walls, &mp->finish};
    for (int i = build ? 0 : 1; i < 2; i++) {
        const tyn__gl_program *g = progs[i];
        glUseProgram(g->id);
        if (i == 0) tyn__gl_set_1i(g, TYN__U_LATTICE, mp->size);
        tyn__gl_set_1i(g, TYN__U_MAP_LAYER, flags.index);
        tyn__gl_set_1f(g, TYN__U_SHADOW_FAR, mp->range);
        tyn__gl_set_3fv(g, TYN__U_LIGHT_POS, light->position);
        tyn__gl_set_1ui(g, TYN__U_CAPACITY, w->capacity);
        if (i == 0) glDispatchCompute((GLuint)(mp->size + 15) / 16, (GLuint)(mp->size + 15) / 16, 6);
        else glDispatchCompute(1, 1, 1);
        glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT | GL_COMMAND_BARRIER_BIT);
    }
    glBindSampler(UNIT_MAP, 0); /* the light pass compares (2 x 2 PCF) */
    if (build) {
        w->stamp = mp->cubes.stamp[flags.index];
        mp->walls_built++;
        /* the vertices it wanted beyond the capacity, into its place in the log, read once
         * after the frame (tyn__gl_map_overflowed): no wait for the GPU per light */
        glCopyNamedBufferSubData(w->ssbo, mp->log, 24, (GLintptr)(sizeof(GLuint) * (size_t)flags.index), sizeof(GLuint));
    }
    tyn__gl_shadow_count_image(sp, &flags.reach);
    glBindBuffer(GL_DRAW_INDIRECT_BUFFER, w->ssbo);
    bool ok = tyn__gl_light_mesh_draw(lp, f, light, flags, err);
    glBindBuffer(GL_DRAW_INDIRECT_BUFFER, 0);
    glMemoryBarrier(GL_SHADER_IMAGE_ACCESS_BARRIER_BIT);
    tyn__gl_frame_stamp(f, TYN__STAMP_SHADOW);
    return ok;
}

bool tyn__gl_map_overflowed(tyn__gl_map_pass *mp, int lights)
{
    if (!mp->log || lights <= 0 || !mp->walls_built) return false;
    int n = lights < mp->lw_cap ? lights : mp->lw_cap;
    GLuint *wanted = tyn__xmalloc(sizeof(GLuint) * (size_t)n);
    glGetNamedBufferSubData(mp->log, 0, (GLsizeiptr)(sizeof(GLuint) * (size_t)n), wanted);
    bool grew = false;
    for (int i = 0; i < n; i++)
        if (wanted[i] > mp->lw[i].capacity) { /* more walls than room: the frame is drawn again */
            make_buffer(&mp->lw[i], wanted[i] + wanted[i] / 4);
            grew = true;
        }
    free(wanted);
    return grew;
}
