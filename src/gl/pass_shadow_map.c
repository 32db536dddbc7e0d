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

enum { UNIT_MAP = 15, UNIT_SUN = 17, WALLS_BINDING = 6, HEADER = 32, LIT_IMAGE = 6 }; /* light_common.glsl's uMapShadow,
                                                                         * uSunMapShadow; lit_walls.comp's */

void tyn__gl_map_destroy(tyn__gl_map_pass *mp)
{
    tyn__gl_cube_maps_destroy(&mp->cubes);
    tyn__gl_program_release(&mp->walls);
    tyn__gl_program_release(&mp->finish);
    tyn__gl_program_release(&mp->smap_ortho);
    tyn__gl_program_release(&mp->walls_sun);
    tyn__gl_program_release(&mp->finish_sun);
    tyn__gl_program_release(&mp->sun_lit);
    glDeleteTextures(1, &mp->tex_sun);
    glDeleteTextures(1, &mp->tex_lit);
    glDeleteFramebuffers(1, &mp->fbo_sun);
    free(mp->suns);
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

/* sun li's lit volume from its map (sun_lit.comp), its mips made by the caller */
static void lit_volume_of(tyn__gl_map_pass *mp, int li, int size)
{
    glMemoryBarrier(GL_TEXTURE_FETCH_BARRIER_BIT);
    glUseProgram(mp->sun_lit.id);
    tyn__gl_set_mat4(&mp->sun_lit, TYN__U_SUN_INV, mp->suns[li].inv);
    tyn__gl_set_1i(&mp->sun_lit, TYN__U_LATTICE, size);
    tyn__gl_set_1i(&mp->sun_lit, TYN__U_MAP_LAYER, li);
    glBindTextureUnit(UNIT_SUN, mp->tex_sun);
    glBindSampler(UNIT_SUN, mp->raw);
    glBindImageTexture(LIT_IMAGE, mp->tex_lit, 0, GL_TRUE, 0, GL_WRITE_ONLY, GL_R32F);
    glDispatchCompute((GLuint)(mp->lit_side + 15) / 16, (GLuint)(mp->lit_side + 15) / 16, 1);
    glBindSampler(UNIT_SUN, 0);
}

/* every sun's orthographic map over the medium's box (a medium that ends: suns need one),
 * drawn again where it turned, the box changed, or the casters moved (the cube maps
 * were all drawn again); stamped on the cube maps' clock; with lit_volume, the lit
 * volume of each sun drawn again and of any not made yet */
static void sun_maps(tyn__gl_map_pass *mp, tyn__gl_frame *f, int size, bool lit_volume)
{
    mp->sun_maps = false;
    bool any = false;
    for (int li = 0; li < f->num_lights; li++) any |= tyn__gl_type_of(&f->lights[li])->at_infinity;
    if (!any || !f->medium || !f->medium->bounded) return;
    mp->sun_maps = true;
    int nl = f->num_lights;
    float box[6];
    for (int i = 0; i < 3; i++) {
        box[i] = (float)f->medium->bounds_min[i];
        box[3 + i] = (float)f->medium->bounds_max[i];
    }
    bool all = mp->cubes.redrawn_all || memcmp(box, mp->sun_box, sizeof box) || mp->sun_size != size;
    if (mp->sun_layers < nl || mp->sun_size != size) {
        glDeleteTextures(1, &mp->tex_sun);
        glCreateTextures(GL_TEXTURE_2D_ARRAY, 1, &mp->tex_sun);
        glTextureStorage3D(mp->tex_sun, 1, GL_DEPTH_COMPONENT32F, size, size, nl);
        tyn__gl_texture_linear(mp->tex_sun, true);
        mp->suns = tyn__xrealloc(mp->suns, sizeof *mp->suns * (size_t)nl);
        for (int i = 0; i < nl; i++) {
            mp->suns[i].dir[0] = NAN;
            mp->suns[i].lit_stamp = 0; /* the clock starts at 1 */
        }
        mp->sun_layers = nl;
        mp->sun_size = size;
        all = true;
    }
    memcpy(mp->sun_box, box, sizeof box);
    bool lit_all = false;
    if (lit_volume && (!mp->tex_lit || mp->lit_layers < nl || mp->lit_side < size)) {
        int side = 1, levels = 1;
        while (side < size) { side *= 2; levels++; }
        glDeleteTextures(1, &mp->tex_lit);
        glCreateTextures(GL_TEXTURE_2D_ARRAY, 1, &mp->tex_lit);
        glTextureStorage3D(mp->tex_lit, levels, GL_R32F, side, side, nl);
        mp->lit_side = side;
        mp->lit_layers = nl;
        lit_all = true;
    }
    if (!mp->fbo_sun) {
        glCreateFramebuffers(1, &mp->fbo_sun);
        glNamedFramebufferDrawBuffer(mp->fbo_sun, GL_NONE);
        glNamedFramebufferReadBuffer(mp->fbo_sun, GL_NONE);
    }
    static const tyn__gl_pass_state state = {.depth_test = true, .depth_clamp = true}; /* casters beyond the
                                                                                        * box towards the sun: 0 */
    glBindFramebuffer(GL_FRAMEBUFFER, mp->fbo_sun);
    glViewport(0, 0, size, size);
    tyn__gl_apply(&f->state, &state);
    bool made = false;
    for (int li = 0; li < nl; li++) {
        const tyn_light *l = &f->lights[li];
        struct tyn__gl_map_sun *sn = &mp->suns[li];
        if (!tyn__gl_type_of(l)->at_infinity || (!all && !memcmp(sn->dir, l->direction, sizeof sn->dir))) continue;
        memcpy(sn->dir, l->direction, sizeof sn->dir);
        tyn__gl_sun_space(l->direction, box, box + 3, size, sn->vp, &sn->foot, &sn->zscale);
        tyn__affine_inverse(sn->vp, sn->inv);
        mp->cubes.stamp[li] = ++mp->cubes.clock;
        glNamedFramebufferTextureLayer(mp->fbo_sun, GL_DEPTH_ATTACHMENT, mp->tex_sun, 0, li);
        glClearBufferfv(GL_DEPTH, 0, (const float[]){1.0f});
        tyn__gl_set_mat4(&mp->smap_ortho, TYN__U_VIEW_PROJ, sn->vp);
        tyn__gl_frame_draw_objects(f, &mp->smap_ortho, true);
    }
    for (int li = 0; li < nl && lit_volume; li++) { /* those whose map is newer than their volume */
        const tyn_light *l = &f->lights[li];
        if (!tyn__gl_type_of(l)->at_infinity || (!lit_all && mp->suns[li].lit_stamp == mp->cubes.stamp[li])) continue;
        lit_volume_of(mp, li, size);
        mp->suns[li].lit_stamp = mp->cubes.stamp[li];
        made = true;
    }
    if (made) {
        glMemoryBarrier(GL_TEXTURE_FETCH_BARRIER_BIT | GL_TEXTURE_UPDATE_BARRIER_BIT);
        glGenerateTextureMipmap(mp->tex_lit); /* the means of 2 x 2, up to the whole map's */
    }
}

bool tyn__gl_map_begin(tyn__gl_map_pass *mp, tyn__gl_frame *f, int size, bool lit_volume, tyn_error *err)
{
    if (!mp->walls.id) {
        static const tyn__uniform u[] = {TYN__U_LATTICE, TYN__U_MAP_LAYER, TYN__U_SHADOW_FAR, TYN__U_LIGHT_POS,
                                         TYN__U_CAPACITY};
        const tyn__gl_program_desc d = {NULL, "lit_walls.comp", NULL, NULL, u, 5};
        const tyn__gl_program_desc e = {NULL, "lit_walls.comp", NULL, "#define TYN_WALLS_FINISH 1\n", u + 1, 4};
        if (!tyn__gl_program_link_kept(&d, &mp->walls, &mp->kept, err)) return false;
        if (!tyn__gl_program_link_kept(&e, &mp->finish, &mp->kept, err)) return false;
        static const tyn__uniform us[] = {TYN__U_LATTICE, TYN__U_MAP_LAYER, TYN__U_CAPACITY, TYN__U_SUN_INV};
        static const tyn__uniform uo[] = {TYN__U_VIEW_PROJ, TYN__U_MODEL};
        const tyn__gl_program_desc ds = {NULL, "lit_walls.comp", NULL, "#define TYN_WALLS_SUN 1\n", us, 4};
        const tyn__gl_program_desc es = {NULL, "lit_walls.comp", NULL, "#define TYN_WALLS_SUN 1\n#define TYN_WALLS_FINISH 1\n",
                                         us + 2, 1};
        const tyn__gl_program_desc os = {"surface.vert", "shadowmap.frag", NULL, "#define TYN_SHADOW_ORTHO 1\n", uo, 2};
        if (!tyn__gl_program_link_kept(&ds, &mp->walls_sun, &mp->kept, err) ||
            !tyn__gl_program_link_kept(&es, &mp->finish_sun, &mp->kept, err) ||
            !tyn__gl_program_link_kept(&os, &mp->smap_ortho, &mp->kept, err))
            return false;
        mp->raw = tyn__gl_sampler_nearest();
    }
    if (lit_volume && !mp->sun_lit.id) {
        static const tyn__uniform ul[] = {TYN__U_SUN_INV, TYN__U_LATTICE, TYN__U_MAP_LAYER};
        const tyn__gl_program_desc dl = {NULL, "sun_lit.comp", NULL, NULL, ul, 3};
        if (!tyn__gl_program_link_kept(&dl, &mp->sun_lit, &mp->kept, err)) return false;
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
    if (ok) sun_maps(mp, f, size, lit_volume);
    glMemoryBarrier(GL_ALL_BARRIER_BITS); /* the maps finished before the walls' fetches */
    glBindFramebuffer(GL_FRAMEBUFFER, f->fbo);
    glViewport(0, 0, f->width, f->height);
    glBindTextureUnit(UNIT_MAP, mp->cubes.tex);
    if (mp->tex_sun) glBindTextureUnit(UNIT_SUN, mp->tex_sun);
    if (mp->tex_lit) glBindTextureUnit(TYN__UNIT_SUN_LIT, mp->tex_lit);
    return ok;
}

bool tyn__gl_map_light(const tyn__gl_map_pass *mp, const tyn_light *l)
{
    return mp->casters && (!tyn__gl_type_of(l)->at_infinity || mp->sun_maps);
}

const float *tyn__gl_map_sun(const tyn__gl_map_pass *mp, int li) { return mp->sun_maps ? mp->suns[li].vp : NULL; }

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
    bool sun = tyn__gl_type_of(light)->at_infinity;
    int unit = sun ? UNIT_SUN : UNIT_MAP;
    glBindSampler(unit, mp->raw); /* the distances themselves, not compared */
    const tyn__gl_program *progs[2] = {sun ? &mp->walls_sun : &mp->walls, sun ? &mp->finish_sun : &mp->finish};
    for (int i = build ? 0 : 1; i < 2; i++) {
        const tyn__gl_program *g = progs[i];
        glUseProgram(g->id);
        if (i == 0) tyn__gl_set_1i(g, TYN__U_LATTICE, mp->size);
        if (i == 0 || !sun) tyn__gl_set_1i(g, TYN__U_MAP_LAYER, flags.index);
        if (sun && i == 0) tyn__gl_set_mat4(g, TYN__U_SUN_INV, mp->suns[flags.index].inv);
        if (!sun) {
            tyn__gl_set_1f(g, TYN__U_SHADOW_FAR, mp->range);
            tyn__gl_set_3fv(g, TYN__U_LIGHT_POS, light->position);
        }
        tyn__gl_set_1ui(g, TYN__U_CAPACITY, w->capacity);
        if (i == 0) glDispatchCompute((GLuint)(mp->size + 15) / 16, (GLuint)(mp->size + 15) / 16, sun ? 1 : 6);
        else glDispatchCompute(1, 1, 1);
        glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT | GL_COMMAND_BARRIER_BIT);
    }
    glBindSampler(unit, 0); /* the light pass compares (2 x 2 PCF) */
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
