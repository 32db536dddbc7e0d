/* Point lights on the C side (internal.h's light types; light.frag's side:
 * light_point.glsl): the paper's light, from its position, integrated from the frame's
 * in-scattering table (TYN_LIGHT_TABLE) or the exact kernel; in a medium that ends, the
 * box's ISS grid, and outside the box a mean per stretch (TYN_LIGHT_OUTSIDE, a type-free
 * bit: spots share it). */
#include <string.h>

#include "gl/internal.h"

static int point_variant(const tyn__gl_frame *f, int k)
{
    (void)f;
    return k;
}

static void point_tables(tyn__gl_light_pass *p, const tyn__gl_frame *f, int key, int index, const tyn_light *l)
{
    tyn__gl_light_iss_grid(p, f, key, index, l);
}

static void point_bind(const tyn__gl_light_pass *p, const tyn__gl_program *g, int key, int index, const tyn_light *l)
{
    (void)g;
    (void)l;
    tyn__gl_light_iss_grid_bind(p, key, index);
}

/* the position; -2 marks no cone */
static void point_baseline(const tyn_light *l, const tyn__gl_baseline_inputs *in, float *o)
{
    (void)in;
    memcpy(o, l->position, 3 * sizeof(float));
    memcpy(o + 4, l->intensity, 3 * sizeof(float));
    o[11] = -2.0f;
}

const tyn__gl_light_type tyn__gl_light_point = {.name = "point", .variant = point_variant, .tables = point_tables,
                                                .bind = point_bind, .baseline = point_baseline};
