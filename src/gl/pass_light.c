/* Step 3 per light, full screen, added into the float target: the pixel's crossings
 * sorted, the lit stretches of its view ray integrated with the robust segment kernel,
 * the surface's direct light masked by the count at the surface, and the indirect
 * single scattering from the surface tables (light.frag).
 *
 * One program per variant: light.frag's paths (medium, volumetric shadows, ISS, shadow
 * volumes present, surface terms, the sorted order) are compile-time constants, because
 * llvmpipe pays for every path behind a uniform branch whether or not it is taken. The
 * variants of the renderer's mode are linked at create; any other on first use. */
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gl/internal.h"

static const tyn__gl_pass_state state = {.no_depth_write = true, .blend = TYN__BLEND_ADD};

/* the type-free bits from the frame and the flags, then the light type's own */
static int variant_key(const tyn__gl_frame *f, const tyn__gl_light_type *type, tyn__gl_light_flags flags)
{
    int k = 0;
    if (f->medium)
        k |= TYN__V_MEDIUM | (flags.volumetric ? TYN__V_VOLUMETRIC : 0) | (flags.iss ? TYN__V_ISS : 0) |
             (flags.table ? TYN__V_TABLE : 0);
    if (flags.shadows && !flags.stencil) k |= TYN__V_SHADOWS | (flags.sorted ? TYN__V_SORTED : 0);
    if (f->surface_terms) k |= TYN__V_SURFACE;
    if (f->medium && f->medium->bounded) k |= TYN__V_BOUNDED | (flags.outside ? TYN__V_OUTSIDE : 0);
    if (isfinite(flags.reach.radius)) k |= TYN__V_REACH;
    if (flags.map) k |= TYN__V_MAP;
    if (flags.occluded && (k & TYN__V_ISS) && (k & TYN__V_SURFACE)) k |= TYN__V_OCCLUDED;
    /* the surfaces alone: the medium only on the light's way to them (light_flags leave out
     * the volumetric shadows and the table; their shadows are in the stencil: no lists) */
    if (f->surfaces_alone && (k & TYN__V_MEDIUM) && (k & TYN__V_SURFACE)) k |= TYN__V_ALONE;
    return type->variant(f, k);
}

static const tyn__gl_program *variant(tyn__gl_light_pass *p, int key, tyn_error *err)
{
    for (int i = 0; i < p->num_variants; i++) /* a few dozen at most: the combinations in use */
        if (p->variants[i].key == key) return p->variants[i].prog;
    char defines[1024];
    snprintf(defines, sizeof defines,
             "%s#define TYN_LIGHT_MEDIUM %d\n#define TYN_LIGHT_VOLUMETRIC %d\n#define TYN_LIGHT_ISS %d\n"
             "#define TYN_LIGHT_SHADOWS %d\n#define TYN_LIGHT_SURFACE %d\n#define TYN_LIGHT_SORTED %d\n"
             "#define TYN_LIGHT_TABLE %d\n#define TYN_LIGHT_SPOT %d\n#define TYN_LIGHT_BOUNDED %d\n"
             "#define TYN_LIGHT_OUTSIDE %d\n#define TYN_LIGHT_SUN %d\n#define TYN_LIGHT_LOBE_MIX %d\n"
             "#define TYN_LIGHT_REACH %d\n#define TYN_LIGHT_MAP %d\n#define TYN_LIGHT_MESH %d\n#define TYN_LIGHT_DENSE %d\n"
             "#define TYN_LIGHT_OCCLUDED %d\n#define TYN_LIGHT_DEFICIT %d\n#define TYN_LIGHT_MANY %d\n"
             "#define TYN_LIGHT_ALONE %d\n",
             tyn__gl_slots_define, !!(key & TYN__V_MEDIUM), !!(key & TYN__V_VOLUMETRIC), !!(key & TYN__V_ISS),
             !!(key & TYN__V_SHADOWS), !!(key & TYN__V_SURFACE), !!(key & TYN__V_SORTED), !!(key & TYN__V_TABLE),
             !!(key & TYN__V_SPOT), !!(key & TYN__V_BOUNDED), !!(key & TYN__V_OUTSIDE), !!(key & TYN__V_SUN),
             !!(key & TYN__V_LOBE_MIX), !!(key & TYN__V_REACH), !!(key & TYN__V_MAP), !!(key & TYN__V_MESH),
             !!(key & TYN__V_DENSE), !!(key & TYN__V_OCCLUDED), !!(key & TYN__V_DEFICIT), !!(key & TYN__V_MANY),
             !!(key & TYN__V_ALONE));
    /* a variant with neither the medium nor the surfaces adds nothing and reads no light */
    tyn__uniform uniforms[16];
    int nu = 0;
    if (key & (TYN__V_MEDIUM | TYN__V_SURFACE)) {
        uniforms[nu++] = TYN__U_LIGHT_POS;
        if (!(key & TYN__V_DEFICIT)) uniforms[nu++] = TYN__U_LIGHT_I; /* the probes: per unit intensity */
    }
    if (key & TYN__V_SPOT) { uniforms[nu++] = TYN__U_SPOT_DIR; uniforms[nu++] = TYN__U_SPOT_COS; }
    if ((key & TYN__V_SPOT) && (key & TYN__V_ISS) && (key & TYN__V_SURFACE)) {
        uniforms[nu++] = TYN__U_SPOT_LAYER;
        uniforms[nu++] = TYN__U_SPOT_BINS;
    }
    if ((key & TYN__V_SHADOWS) && (key & (TYN__V_SURFACE | TYN__V_VOLUMETRIC))) uniforms[nu++] = TYN__U_EYE_COUNT;
    if (key & TYN__V_SURFACE) uniforms[nu++] = TYN__U_DIRECT;
    if ((key & TYN__V_REACH) && (key & (TYN__V_MEDIUM | TYN__V_SURFACE))) uniforms[nu++] = TYN__U_REACH;
    bool vol = (key & TYN__V_VOLUMETRIC) && (key & TYN__V_MEDIUM);
    bool deficit = key & TYN__V_DEFICIT; /* the occluded ISS's probes: the map's visibility */
    if ((key & TYN__V_MAP) && (key & TYN__V_SUN) && ((key & TYN__V_SURFACE) || vol || deficit)) {
        /* a sun's map: the surfaces' shadows, the count's start at the box's entry */
        uniforms[nu++] = TYN__U_SUN_SPACE;
        uniforms[nu++] = TYN__U_SUN_FOOT;
        uniforms[nu++] = TYN__U_MAP_LAYER;
        if (deficit) uniforms[nu++] = TYN__U_SUN_INV; /* the probes' points in its lit volume */
    } else if ((key & TYN__V_MAP) && ((key & TYN__V_SURFACE) || deficit)) { /* the surfaces' shadows from the map */
        uniforms[nu++] = TYN__U_SHADOW_FAR;
        uniforms[nu++] = TYN__U_SHADOW_TEXEL;
        uniforms[nu++] = TYN__U_MAP_LAYER;
    }
    if (key & TYN__V_MESH) uniforms[nu++] = TYN__U_VIEW_PROJ;
    if (key & (TYN__V_DEFICIT | TYN__V_OCCLUDED)) uniforms[nu++] = TYN__U_PROBE;
    const tyn__gl_program_desc d = {key & TYN__V_MESH ? "lit_mesh.vert" : "fullscreen.vert", "light.frag",
                                    "cube_map.glsl light_common.glsl light_spot.glsl light_sun.glsl light_point.glsl light_occluded.glsl",
                                    defines, uniforms, nu};
    tyn__gl_program *v = tyn__xcalloc(1, sizeof *v);
    if (!tyn__gl_program_link_kept(&d, v, &p->kept, err)) {
        free(v);
        return NULL;
    }
    if (p->num_variants == p->variants_cap) {
        p->variants_cap = 2 * p->variants_cap + 8;
        p->variants = tyn__xrealloc(p->variants, sizeof *p->variants * (size_t)p->variants_cap);
    }
    p->variants[p->num_variants++] = (struct tyn__gl_light_variant){key, v};
    return v;
}

bool tyn__gl_light_create(tyn__gl_light_pass *p, tyn_render_mode mode, bool iss, bool sorted, bool table,
                          tyn_error *err)
{
    memset(p, 0, sizeof *p);
    /* a rasteriser on the CPU runs the grids' scalar C code faster than their compute pass
     * (docs/lights.md) */
    const char *dev = tyn_gl_renderer_string();
    p->grids_on_gpu = !strstr(dev, "llvmpipe") && !strstr(dev, "softpipe") && !strstr(dev, "SwiftShader");
    if (mode != TYN_MODE_CLASSIC && mode != TYN_MODE_SCATTER && mode != TYN_MODE_FULL) return true;
    int base = TYN__V_SURFACE |
               (mode != TYN_MODE_CLASSIC ? TYN__V_MEDIUM | (iss ? TYN__V_ISS : 0) | (table ? TYN__V_TABLE : 0) : 0) |
               (mode == TYN_MODE_FULL ? TYN__V_VOLUMETRIC : 0);
    return variant(p, base, err) && variant(p, base | TYN__V_SHADOWS | (sorted ? TYN__V_SORTED : 0), err);
}

void tyn__gl_light_destroy(tyn__gl_light_pass *p)
{
    for (int i = 0; i < p->num_variants; i++) {
        tyn__gl_program_release(p->variants[i].prog);
        free(p->variants[i].prog);
    }
    free(p->variants);
    tyn__gl_program_release(&p->build);
    tyn__gl_program_release(&p->point_grid);
    for (int i = 0; i < p->table_slots; i++) glDeleteTextures(1, &p->table[i].tex);
    glDeleteBuffers(1, &p->many_cmd);
    glDeleteTextures(1, &p->tex_spot_iss);
    glDeleteTextures(1, &p->tex_sun_iss);
    for (int i = 0; i < p->iss_grids; i++) glDeleteTextures(1, &p->iss_grid[i].tex);
    free(p->iss_grid);
    free(p->spot_key);
    for (int k = 0; k < TYN_SPOT_ISS_BINS; k++) tyn_spot_iss_basis_release(&p->spot_basis[k]);
}

void tyn__gl_light_frame_begin(tyn__gl_light_pass *p)
{
    p->table_frame = p->table_clock;
    p->tables_built = p->tables_kept = 0;
}

static bool same3(const float a[3], const float b[3]) { return a[0] == b[0] && a[1] == b[1] && a[2] == b[2]; }

/* the slot holding light's table for the frame f: a kept one built for the same light and
 * eye positions, extinction and phase function; else a new one while fewer than
 * TYN__TABLE_SLOTS are made, else the one least recently used before this frame began
 * (none: the last, rebuilt as often as it is needed: a frame of more lights than slots
 * keeps the first ones' for its later passes); *fresh: it must be built */
static struct tyn__gl_table_slot *table_for(tyn__gl_light_pass *p, const tyn__gl_frame *f, const tyn_light *light,
                                            bool *fresh)
{
    const float *eye = f->block.cam_pos, *ext = f->block.ext;
    struct tyn__gl_table_slot *pick = NULL;
    for (int i = 0; i < p->table_slots; i++) {
        struct tyn__gl_table_slot *t = &p->table[i];
        if (same3(t->light, light->position) && same3(t->eye, eye) && same3(t->ext, ext) &&
            t->phase_serial == f->phase_serial) {
            *fresh = false;
            return t;
        }
        if (t->used < p->table_frame && (!pick || t->used < pick->used)) pick = t;
    }
    *fresh = true;
    if (p->table_slots < TYN__TABLE_SLOTS) {
        pick = &p->table[p->table_slots++];
        glCreateTextures(GL_TEXTURE_2D, 1, &pick->tex);
        glTextureStorage2D(pick->tex, 1, GL_RGBA32F, TYN__TABLE_COLUMNS, TYN__TABLE_ROWS);
        tyn__gl_texture_linear(pick->tex, false);
    }
    if (!pick) pick = &p->table[TYN__TABLE_SLOTS - 1];
    memcpy(pick->light, light->position, sizeof pick->light);
    memcpy(pick->eye, eye, sizeof pick->eye);
    memcpy(pick->ext, ext, sizeof pick->ext);
    pick->phase_serial = f->phase_serial;
    return pick;
}

/* this light's G(gamma, alpha) for the frame (inscatter_table.comp), kept or built, bound;
 * the program and the textures are made on first use (classic, --dss exact and the
 * baselines never need them) */
static bool build_table(tyn__gl_light_pass *p, const tyn__gl_frame *f, const tyn_light *light, tyn_error *err)
{
    if (!p->build.id) {
        static const tyn__uniform build[] = {TYN__U_LIGHT_POS};
        const tyn__gl_program_desc d = {NULL, "inscatter_table.comp", NULL, NULL, build, 1};
        if (!tyn__gl_program_link_kept(&d, &p->build, &p->kept, err)) return false;
    }
    bool fresh;
    struct tyn__gl_table_slot *t = table_for(p, f, light, &fresh);
    t->used = ++p->table_clock;
    if (fresh) {
        glUseProgram(p->build.id);
        tyn__gl_set_3fv(&p->build, TYN__U_LIGHT_POS, light->position);
        glBindImageTexture(TYN__IMAGE_TABLE, t->tex, 0, GL_FALSE, 0, GL_WRITE_ONLY, GL_RGBA32F);
        glDispatchCompute((TYN__TABLE_ROWS + 15) / 16, 1, 1);
        glMemoryBarrier(GL_TEXTURE_FETCH_BARRIER_BIT);
        p->tables_built++;
    } else {
        p->tables_kept++;
    }
    glBindTextureUnit(TYN__UNIT_TABLE, t->tex);
    return true;
}

void tyn__gl_light_tables(tyn__gl_light_pass *p, const tyn__gl_frame *f, const tyn_light *light,
                          tyn__gl_light_flags flags)
{
    const tyn__gl_light_type *type = tyn__gl_type_of(light);
    type->tables(p, f, variant_key(f, type, flags), flags.index, light);
}

/* light's program for key linked, its tables bound, its uniforms set */
static const tyn__gl_program *use_variant(tyn__gl_light_pass *p, tyn__gl_frame *f, const tyn_light *light,
                                          const tyn__gl_light_flags *flags, int key, tyn_error *err)
{
    const tyn__gl_program *g = variant(p, key, err);
    if (!g) return NULL;
    /* (the TYN__V_MANY pass draws right after its light's own: the same table) */
    if ((key & TYN__V_TABLE) && !(key & TYN__V_MANY) && !build_table(p, f, light, err)) return NULL;
    glMemoryBarrier(GL_TEXTURE_FETCH_BARRIER_BIT);
    tyn__gl_frame_bind_gbuffer(f);
    glUseProgram(g->id);
    if (key & (TYN__V_MEDIUM | TYN__V_SURFACE)) { /* a directional light: the direction towards it */
        float l4[4];
        tyn__gl_light4(light, l4);
        tyn__gl_set_3fv(g, TYN__U_LIGHT_POS, l4);
        if (!(key & TYN__V_DEFICIT)) tyn__gl_set_3fv(g, TYN__U_LIGHT_I, light->intensity);
    }
    tyn__gl_type_of(light)->bind(p, g, key, flags->index, light); /* the type's tables (tyn__gl_light_tables) and uniforms */
    if (g->loc[TYN__U_EYE_COUNT] >= 0) tyn__gl_set_1i(g, TYN__U_EYE_COUNT, flags->eye_count);
    if (g->loc[TYN__U_DIRECT] >= 0) tyn__gl_set_1f(g, TYN__U_DIRECT, flags->in_shadow ? -1.0f : flags->direct ? 1.0f : 0.0f);
    if (g->loc[TYN__U_REACH] >= 0) tyn__gl_set_1f(g, TYN__U_REACH, flags->reach.radius);
    if (g->loc[TYN__U_PROBE] >= 0) tyn__gl_set_1i(g, TYN__U_PROBE, flags->probe);
    if (g->loc[TYN__U_MAP_LAYER] >= 0) tyn__gl_set_1i(g, TYN__U_MAP_LAYER, flags->index);
    if (g->loc[TYN__U_SHADOW_FAR] >= 0) tyn__gl_set_1f(g, TYN__U_SHADOW_FAR, flags->map_range);
    if (g->loc[TYN__U_SHADOW_TEXEL] >= 0) tyn__gl_set_1f(g, TYN__U_SHADOW_TEXEL, 2.0f / (float)flags->map_size);
    if (g->loc[TYN__U_SUN_SPACE] >= 0) {
        tyn__gl_set_mat4(g, TYN__U_SUN_SPACE, flags->map_sun);
        tyn__gl_set_2f(g, TYN__U_SUN_FOOT, flags->map_sun[16], flags->map_sun[17]);
    }
    if (g->loc[TYN__U_SUN_INV] >= 0)
        tyn__gl_set_mat4(g, TYN__U_SUN_INV, flags->map_sun + offsetof(struct tyn__gl_map_sun, inv) / sizeof(float));
    return g;
}

bool tyn__gl_light_draw(tyn__gl_light_pass *p, tyn__gl_frame *f, const tyn_light *light, tyn__gl_light_flags flags,
                        tyn_error *err)
{
    int key = variant_key(f, tyn__gl_type_of(light), flags);
    static const GLenum color[1] = {GL_COLOR_ATTACHMENT0};
    glDrawBuffers(1, color);
    tyn__gl_pass_state st = state;
    if (flags.stencil && (flags.shadows || flags.in_shadow)) { /* lit where the count, the eye's included, is 0 */
        st.stencil = flags.in_shadow ? TYN__STENCIL_NOT_EQUAL : TYN__STENCIL_EQUAL;
        st.stencil_ref = (256 - flags.eye_count % 256) % 256;
    }
    if (f->refine) { /* only the pixels to refine */
        st.stencil = TYN__STENCIL_EQUAL;
        st.stencil_ref = 1;
    }
    tyn__gl_scissor_to(&st, &flags.reach); /* only where the light's reach can be seen */
    tyn__gl_apply(&f->state, &st);
    /* with the crossings' lists, the pixels with more than the pass sorts at once are left
     * to a second pass of their own (TYN__V_MANY), drawn only where the first found one:
     * the common pass carries none of their code, which llvmpipe would run for every
     * pixel (fig1 640x360 without ISS: the heap in the one pass made a frame 12 % slower;
     * split, 69 ms against 70 for the n^2 walk it replaced, one sitting) */
    bool lists = key & TYN__V_SHADOWS;
    if (lists) {
        static const GLuint none[4] = {3, 0, 0, 0}; /* vertices, instances, first, base instance */
        if (!p->many_cmd) {
            glCreateBuffers(1, &p->many_cmd);
            glNamedBufferData(p->many_cmd, sizeof none, NULL, GL_DYNAMIC_DRAW);
        }
        glNamedBufferSubData(p->many_cmd, 0, sizeof none, none);
        glBindBufferBase(GL_SHADER_STORAGE_BUFFER, TYN__BINDING_MANY, p->many_cmd);
    }
    if (!use_variant(p, f, light, &flags, key, err)) return false;
    tyn__gl_frame_fullscreen(f);
    if (lists) {
        glMemoryBarrier(GL_COMMAND_BARRIER_BIT);
        if (!use_variant(p, f, light, &flags, key | TYN__V_MANY, err)) return false;
        glBindVertexArray(f->vao_empty);
        glBindBuffer(GL_DRAW_INDIRECT_BUFFER, p->many_cmd);
        glDrawArraysIndirect(GL_TRIANGLES, NULL);
        glBindBuffer(GL_DRAW_INDIRECT_BUFFER, 0);
    }
    tyn__gl_frame_stamp(f, TYN__STAMP_LIGHT);
    return true;
}

bool tyn__gl_light_mesh_draw(tyn__gl_light_pass *p, tyn__gl_frame *f, const tyn_light *light,
                             tyn__gl_light_flags flags, tyn_error *err)
{
    /* the medium's terms alone, as its type integrates them, of the mesh's fragments */
    int key = variant_key(f, tyn__gl_type_of(light), flags);
    key &= ~(TYN__V_SURFACE | TYN__V_ISS | TYN__V_SHADOWS | TYN__V_SORTED | TYN__V_LOBE_MIX | TYN__V_MAP | TYN__V_OCCLUDED);
    key |= TYN__V_MESH;
    static const GLenum color[1] = {GL_COLOR_ATTACHMENT0};
    glDrawBuffers(1, color);
    /* the walls in front of the surfaces, those at infinity where no surface is (depth-clamped) */
    tyn__gl_pass_state st = {.depth_test = true, .depth_lequal = true, .no_depth_write = true, .blend = TYN__BLEND_ADD,
                             .depth_clamp = true, .reversed_z = true};
    tyn__gl_scissor_to(&st, &flags.reach);
    tyn__gl_apply(&f->state, &st);
    const tyn__gl_program *g = use_variant(p, f, light, &flags, key, err);
    if (!g) return false;
    tyn__gl_set_mat4(g, TYN__U_VIEW_PROJ, f->view_proj);
    glBindVertexArray(f->vao_empty);
    glDrawArraysIndirect(GL_TRIANGLES, NULL);
    return true;
}

bool tyn__gl_light_deficit_draw(tyn__gl_light_pass *p, tyn__gl_frame *f, const tyn_light *light,
                                tyn__gl_light_flags flags, tyn_error *err)
{
    /* the type's bits and the medium's; the ray's own stretches, not the eye's table */
    int key = variant_key(f, tyn__gl_type_of(light), flags);
    key &= TYN__V_MEDIUM | TYN__V_SPOT | TYN__V_BOUNDED | TYN__V_OUTSIDE | TYN__V_SUN | TYN__V_REACH;
    key |= TYN__V_DEFICIT | (flags.deficit_map ? TYN__V_MAP : 0);
    /* only the probes the light pass gathers inside the light's reach: its rectangle in
     * probes, and the gather's two more on each side */
    tyn__gl_pass_state st = {.no_depth_write = true};
    if (isfinite(flags.reach.radius)) {
        const int *r = flags.reach.rect, sp = flags.probe > 0 ? flags.probe : 1;
        int x0 = r[0] / sp - 2, y0 = r[1] / sp - 2, x1 = (r[0] + r[2] + sp - 1) / sp + 2, y1 = (r[1] + r[3] + sp - 1) / sp + 2;
        x0 = x0 < 0 ? 0 : x0;
        y0 = y0 < 0 ? 0 : y0;
        st.scissor = true;
        st.scissor_box[0] = x0;
        st.scissor_box[1] = y0;
        st.scissor_box[2] = x1 - x0;
        st.scissor_box[3] = y1 - y0;
    }
    tyn__gl_apply(&f->state, &st);
    if (!use_variant(p, f, light, &flags, key, err)) return false;
    tyn__gl_frame_fullscreen(f);
    return true;
}
