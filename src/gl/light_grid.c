/* What the light types share on the C side (internal.h): the CPU tables' threads, and
 * the ISS correction grids over the box of a medium that ends, for point, spot and sun
 * lights alike (tyn_point_iss_grid_build, tyn_sun_iss_grid_build; docs/lights.md). */
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "gl/internal.h"

void tyn__gl_parallel_items(void (*fn)(void *ctx, int first, int step), void *ctx, int items)
{
    long cores = sysconf(_SC_NPROCESSORS_ONLN);
    int nt = cores < 1 ? 1 : cores > TYN__GRID_THREADS ? TYN__GRID_THREADS : (int)cores;
    if (nt > items) nt = items < 1 ? 1 : items;
    tyn__parallel_for(nt, fn, ctx);
}

/* a correction grid's build, its z-slices shared by threads */
typedef struct grid_job {
    const tyn_medium *m;
    const tyn_gamma_table *tab;
    tyn_iss_grid *g;
    const float *light;
    double w[3];
    bool sun;
} grid_job;

static void grid_part(void *ctx, int first, int step)
{
    const grid_job *j = ctx;
    if (j->sun) tyn_sun_iss_grid_fill(j->m, j->w, j->tab, j->g, first, step);
    else tyn_point_iss_grid_fill(j->m, j->light, j->tab, j->g, first, step);
}

/* a point or spot light's grid on the GPU (iss_grid_point.comp, tyn_point_iss_grid_build's
 * twin in float): its program, linked on first use; false if it does not link (the CPU
 * builds the grid then, and the failure is kept, not retried) */
static bool point_grid_program(tyn__gl_light_pass *p)
{
    if (p->point_grid.id) return true;
    static const tyn__uniform u[] = {TYN__U_LIGHT_POS, TYN__U_GRID};
    const tyn__gl_program_desc d = {NULL, "iss_grid_point.comp", NULL, NULL, u, 2};
    tyn_error err;
    return tyn__gl_program_link_kept(&d, &p->point_grid, &p->point_grid_failed, &err);
}

/* fills tex (g's nodes, one layer) with light's grid for the frame's medium and phase: the
 * Frame block, the Gamma and phase tables as tyn__gl_frame_begin uploaded and bound them */
static void point_grid_dispatch(tyn__gl_light_pass *p, const tyn_light *light, const tyn_iss_grid *g, GLuint tex)
{
    const tyn__gl_program *prog = &p->point_grid;
    glUseProgram(prog->id);
    tyn__gl_set_3fv(prog, TYN__U_LIGHT_POS, light->position);
    tyn__gl_set_3iv(prog, TYN__U_GRID, g->n);
    glBindImageTexture(TYN__IMAGE_GRID, tex, 0, GL_TRUE, 0, GL_WRITE_ONLY, GL_RGBA32F);
    glDispatchCompute((GLuint)(g->n[0] * g->n[1] * g->n[2] + 63) / 64, 1, 1);
    glMemoryBarrier(GL_TEXTURE_FETCH_BARRIER_BIT);
}

/* the variants that read a grid: ISS on the surfaces, in a box, the light inside it */
static bool reads_grid(int variant)
{
    return (variant & TYN__V_ISS) && (variant & TYN__V_SURFACE) && (variant & TYN__V_BOUNDED) &&
           !(variant & TYN__V_OUTSIDE);
}

void tyn__gl_light_iss_grid(tyn__gl_light_pass *p, const tyn__gl_frame *f, int variant, int index,
                            const tyn_light *light)
{
    if (!reads_grid(variant)) return;
    if (p->iss_grids < f->num_lights) {
        p->iss_grid = tyn__xrealloc(p->iss_grid, sizeof *p->iss_grid * (size_t)f->num_lights);
        memset(p->iss_grid + p->iss_grids, 0, sizeof *p->iss_grid * (size_t)(f->num_lights - p->iss_grids));
        p->iss_grids = f->num_lights;
    }
    struct tyn__gl_iss_grid *k = &p->iss_grid[index];
    const tyn_medium *m = f->medium;
    bool sun = tyn__gl_type_of(light)->at_infinity;
    const float *key = sun ? light->direction : light->position;
    bool same = k->tex && k->phase_serial == f->phase_serial && k->sun == sun;
    for (int i = 0; i < 3 && same; i++)
        same = k->dir[i] == key[i] && k->ext[i] == m->extinction[i] && k->lo[i] == m->bounds_min[i] &&
               k->hi[i] == m->bounds_max[i];
    if (!same) {
        tyn_iss_grid g = {.data = NULL};
        /* the nodes per axis, and for a sun the data, on the CPU */
        tyn_iss_grid_alloc(m, sun ? TYN_SUN_GRID_MAX : TYN_POINT_GRID_MAX, sun ? tyn_sun_iss_grid_layers(m) : 1, &g);
        bool gpu = !sun && p->grids_on_gpu && point_grid_program(p);
        if (!gpu) {
            grid_job job = {.m = m, .tab = &f->gamma, .g = &g, .light = light->position, .sun = sun};
            for (int i = 0; sun && i < 3; i++) job.w[i] = -light->direction[i]; /* unit (the renderer's lights) */
            tyn__gl_parallel_items(grid_part, &job, g.n[2]);
        }
        int depth = g.layers * TYN_ISS_GRID_FACES * g.n[2];
        if (!k->tex || k->n[0] != g.n[0] || k->n[1] != g.n[1] || k->n[2] != g.n[2] || k->layers != g.layers) {
            glDeleteTextures(1, &k->tex);
            glCreateTextures(GL_TEXTURE_3D, 1, &k->tex);
            glTextureStorage3D(k->tex, 1, GL_RGBA32F, g.n[0], g.n[1], depth);
            tyn__gl_texture_linear(k->tex, false);
        }
        if (gpu) point_grid_dispatch(p, light, &g, k->tex);
        else glTextureSubImage3D(k->tex, 0, 0, 0, 0, g.n[0], g.n[1], depth, GL_RGBA, GL_FLOAT, g.data);
        k->layers = g.layers;
        for (int i = 0; i < 3; i++) {
            k->n[i] = g.n[i];
            k->dir[i] = key[i];
            k->ext[i] = m->extinction[i];
            k->lo[i] = m->bounds_min[i];
            k->hi[i] = m->bounds_max[i];
        }
        k->phase_serial = f->phase_serial;
        k->sun = sun;
        tyn_iss_grid_release(&g);
    }
}

void tyn__gl_light_iss_grid_bind(const tyn__gl_light_pass *p, int variant, int index)
{
    if (reads_grid(variant)) glBindTextureUnit(TYN__UNIT_ISS_GRID, p->iss_grid[index].tex);
}
