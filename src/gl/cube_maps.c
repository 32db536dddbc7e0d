/* The point and spot lights' cube shadow maps of radial distance (the baselines' and
 * --shadows map's, docs/shadow-map-volumes.md): one cube-map array, six layers per light
 * index, each texel the distance to the nearest caster over the maps' range (1: none
 * within it). Kept for lights that did not move, as engines cache static lights' maps:
 * all redrawn when a caster moved, the range or the size changed. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "gl/internal.h"

void tyn__gl_cube_maps_destroy(tyn__gl_cube_maps *cm)
{
    tyn__gl_program_release(&cm->prog);
    tyn__gl_program_release(&cm->import);
    glDeleteSamplers(1, &cm->sampler);
    free(cm->source);
    glDeleteTextures(1, &cm->tex);
    glDeleteFramebuffers(1, &cm->fbo);
    free(cm->pos);
    free(cm->models);
    free(cm->stamp);
    memset(cm, 0, sizeof *cm);
}

void tyn__gl_cube_maps_forget(tyn__gl_cube_maps *cm) { cm->models_n = -1; }

/* light li's six faces from the engine's map em (cube_import.frag) */
static bool import(tyn__gl_cube_maps *cm, tyn__gl_frame *f, int li, const tyn_light_shadow_map *em, tyn_error *err)
{
    if (!cm->import.id) {
        static const tyn__uniform u[] = {TYN__U_FACE, TYN__U_IMPORT, TYN__U_SHADOW_FAR, TYN__U_SHADOW_TEXEL};
        const tyn__gl_program_desc d = {"fullscreen.vert", "cube_import.frag", NULL, NULL, u, 4};
        if (!tyn__gl_program_link_kept(&d, &cm->import, &cm->kept, err)) return false;
        cm->sampler = tyn__gl_sampler_nearest();
    }
    enum { UNIT_ENGINE = 16 }; /* cube_import.frag's uEngineMap */
    const tyn__gl_program *g = &cm->import;
    static const tyn__gl_pass_state state = {.depth_test = true, .depth_lequal = true};
    tyn__gl_apply(&f->state, &state);
    glUseProgram(g->id);
    glBindTextureUnit(UNIT_ENGINE, em->texture);
    glBindSampler(UNIT_ENGINE, cm->sampler);
    float im[4] = {(float)em->encoding, em->near_plane, em->far_plane, em->scale > 0 ? em->scale : 1.0f};
    tyn__gl_set_4fv(g, TYN__U_IMPORT, im);
    tyn__gl_set_1f(g, TYN__U_SHADOW_FAR, cm->range_now);
    tyn__gl_set_1f(g, TYN__U_SHADOW_TEXEL, 2.0f / (float)cm->size);
    for (int face = 0; face < 6; face++) {
        glNamedFramebufferTextureLayer(cm->fbo, GL_DEPTH_ATTACHMENT, cm->tex, 0, 6 * li + face);
        glClearBufferfv(GL_DEPTH, 0, (const float[]){1.0f}); /* every texel passes LEQUAL */
        tyn__gl_set_1i(g, TYN__U_FACE, face);
        tyn__gl_frame_fullscreen(f);
    }
    glBindSampler(UNIT_ENGINE, 0);
    glBindTextureUnit(UNIT_ENGINE, 0);
    return true;
}

bool tyn__gl_cube_maps_draw(tyn__gl_cube_maps *cm, tyn__gl_frame *f, int size, float range, tyn_error *err)
{
    if (!cm->prog.id) {
        static const tyn__uniform u[] = {TYN__U_VIEW_PROJ, TYN__U_MODEL, TYN__U_LIGHT_POS, TYN__U_SHADOW_FAR};
        const tyn__gl_program_desc d = {"surface.vert", "shadowmap.frag", NULL, NULL, u, 4};
        if (!tyn__gl_program_link_kept(&d, &cm->prog, &cm->kept, err)) return false;
        glCreateFramebuffers(1, &cm->fbo);
        glNamedFramebufferDrawBuffer(cm->fbo, GL_NONE);
        glNamedFramebufferReadBuffer(cm->fbo, GL_NONE);
    }
    int nl = f->num_lights > 0 ? f->num_lights : 1;
    bool all = cm->range != range || cm->models_n != f->num_objects ||
               memcmp(cm->models, f->models, sizeof(float) * 16 * (size_t)f->num_objects);
    if (cm->lights < nl || cm->size != size) {
        all = true;
        cm->pos = tyn__xrealloc(cm->pos, sizeof(float) * 3 * (size_t)nl);
        cm->stamp = tyn__xrealloc(cm->stamp, sizeof(unsigned) * (size_t)nl);
        cm->source = tyn__xrealloc(cm->source, sizeof *cm->source * (size_t)nl);
        glDeleteTextures(1, &cm->tex);
        glCreateTextures(GL_TEXTURE_CUBE_MAP_ARRAY, 1, &cm->tex);
        glTextureStorage3D(cm->tex, 1, GL_DEPTH_COMPONENT32F, size, size, 6 * nl);
        tyn__gl_texture_linear(cm->tex, true);
        cm->lights = nl;
        cm->size = size;
    }
    /* the GL cube-map faces: +X, -X, +Y, -Y, +Z, -Z, each with the up that makes the
     * rendered image match the face's (s, t) orientation */
    static const float dirs[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
    static const float ups[6][3] = {{0, -1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}, {0, -1, 0}, {0, -1, 0}};
    static const tyn__gl_pass_state state = {.depth_test = true};
    glBindFramebuffer(GL_FRAMEBUFFER, cm->fbo);
    glViewport(0, 0, size, size);
    tyn__gl_apply(&f->state, &state);
    const tyn__gl_program *p = &cm->prog;
    cm->range_now = range;
    glUseProgram(p->id);
    tyn__gl_set_1f(p, TYN__U_SHADOW_FAR, range);
    cm->redrawn = 0;
    cm->redrawn_all = all;
    for (int li = 0; li < f->num_lights; li++) {
        if (tyn__gl_type_of(&f->lights[li])->at_infinity) { /* an orthographic map instead */
            cm->pos[3 * li] = NAN;
            continue;
        }
        const float *L = f->lights[li].position;
        const tyn_light_shadow_map *em = f->light_maps && f->light_maps[li].texture ? &f->light_maps[li] : NULL;
        struct tyn__gl_cube_source src = {em ? em->texture : 0, em ? em->version : 0};
        if (!all && !memcmp(cm->pos + 3 * li, L, sizeof(float) * 3) && !memcmp(&cm->source[li], &src, sizeof src))
            continue; /* as drawn last */
        memcpy(cm->pos + 3 * li, L, sizeof(float) * 3);
        cm->source[li] = src;
        cm->redrawn++;
        cm->stamp[li] = ++cm->clock;
        if (em) {
            if (!import(cm, f, li, em, err)) return false;
            tyn__gl_apply(&f->state, &state);
            glUseProgram(p->id);
            continue;
        }
        tyn__gl_set_3fv(p, TYN__U_LIGHT_POS, L);
        for (int face = 0; face < 6; face++) {
            const float *d = dirs[face], *up = ups[face];
            float rt[3] = {d[1] * up[2] - d[2] * up[1], d[2] * up[0] - d[0] * up[2], d[0] * up[1] - d[1] * up[0]};
            float vp[16];
            tyn__gl_view_proj(L, d, rt, up, 1.0f, 1.0f, 0.01f, range, vp);
            glNamedFramebufferTextureLayer(cm->fbo, GL_DEPTH_ATTACHMENT, cm->tex, 0, 6 * li + face);
            glClearBufferfv(GL_DEPTH, 0, (const float[]){1.0f});
            tyn__gl_set_mat4(p, TYN__U_VIEW_PROJ, vp);
            tyn__gl_frame_draw_objects(f, p, true);
        }
    }
    if (all) { /* what they were drawn with */
        cm->range = range;
        cm->models_n = f->num_objects;
        cm->models = tyn__xrealloc(cm->models, sizeof(float) * 16 * ((size_t)f->num_objects + 1));
        memcpy(cm->models, f->models, sizeof(float) * 16 * (size_t)f->num_objects);
    }
    return true;
}
