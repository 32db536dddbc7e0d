/* The effect's meshes and their instances (effect.h): the scene layer's objects and the
 * caller's casters (tyn_renderer_add_mesh, _add_instance, _set_instance,
 * _remove_instance), packed into the frame's objects and model matrices for the passes. */
#include "tyndall/gl.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gl/effect.h"

int tyn__effect_add_mesh(tyn_renderer *r, const tyn_mesh *m, bool owned)
{
    if (r->num_meshes == r->meshes_cap) {
        r->meshes_cap = 2 * r->meshes_cap + 4;
        r->meshes = tyn__xrealloc(r->meshes, sizeof *r->meshes * (size_t)r->meshes_cap);
    }
    r->meshes[r->num_meshes] = (tyn__effect_mesh){.mesh = *m, .owned = owned};
    tyn__gl_frame_add_mesh(&r->frame, m); /* the same index */
    return r->num_meshes++;
}

int tyn__effect_add_instance(tyn_renderer *r, int mesh, const float model[16], int material, bool casts_shadows,
                             bool drawn)
{
    int id = r->base; /* a removed instance's id is given again */
    while (id < r->num_instances && r->instances[id].live) id++;
    if (id == r->instances_cap) {
        r->instances_cap = 2 * r->instances_cap + 4;
        r->instances = tyn__xrealloc(r->instances, sizeof *r->instances * (size_t)r->instances_cap);
    }
    if (id == r->num_instances) r->num_instances++;
    /* its matrix at a new last object, for objects_changed to copy */
    int n = r->num_objects;
    r->models = tyn__xrealloc(r->models, 16 * sizeof(float) * ((size_t)n + 1));
    memcpy(r->models + 16 * (size_t)n, model, 16 * sizeof(float));
    r->num_objects = n + 1;
    r->frame.models = r->models; /* (the frame's objects are the packed ones until objects_changed) */
    r->instances[id] = (tyn__effect_instance){.mesh = mesh, .material = material, .casts_shadows = casts_shadows,
                                              .drawn = drawn, .live = true, .object = n};
    return id;
}

void tyn__effect_objects_changed(tyn_renderer *r)
{
    int live = 0;
    for (int i = 0; i < r->num_instances; i++) live += r->instances[i].live;
    float *models = tyn__xcalloc(16 * ((size_t)live + 1), sizeof *models);
    tyn__gl_object *objects = tyn__xcalloc((size_t)live + 1, sizeof *objects);
    int k = 0;
    for (int i = 0; i < r->num_instances; i++) {
        tyn__effect_instance *in = &r->instances[i];
        if (!in->live) continue;
        memcpy(models + 16 * (size_t)k, r->models + 16 * (size_t)in->object, 16 * sizeof(float));
        objects[k] = (tyn__gl_object){.mesh = r->meshes[in->mesh].mesh, .gl_mesh = in->mesh, .material = in->material,
                                      .casts_shadows = in->casts_shadows, .drawn = in->drawn};
        in->object = k++;
    }
    free(r->models);
    free(r->objects);
    r->models = models;
    r->objects = objects;
    r->num_objects = k;
    r->frame.objects = objects;
    r->frame.num_objects = k;
    r->frame.models = models;
    tyn__gl_caller_state saved;
    tyn__effect_enter(r, &saved);
    tyn__gl_shadow_objects_changed(&r->shadow, &r->frame);
    tyn__gl_cube_maps_forget(&r->baselines.cubes); /* the shadow maps drawn again */
    tyn__gl_cube_maps_forget(&r->map.cubes);
    tyn__effect_leave(r, &saved, "instances", NULL);
}

void tyn__effect_place(tyn_renderer *r, int instance, const float model[16])
{
    memcpy(r->models + 16 * (size_t)r->instances[instance].object, model, 16 * sizeof(float));
}

int tyn_renderer_add_mesh(tyn_renderer *r, const tyn_mesh_data *d, tyn_error *err)
{
    if (!tyn__have(r, "renderer", err) || !tyn__have(d, "mesh data", err)) return -1;
    if (!d->positions || d->num_vertices < 3 || d->stride < 3 * sizeof(float)) {
        tyn__set_error(err, "mesh: expected positions, num_vertices >= 3 and a stride of at least 12 bytes (got %s, %d, %zu)",
                       d->positions ? "positions" : "NULL", d->num_vertices, d->stride);
        return -1;
    }
    if (d->indices && d->index_size != 2 && d->index_size != 4) {
        tyn__set_error(err, "mesh: index_size: expected 2 or 4 bytes, got %d", d->index_size);
        return -1;
    }
    int ni = d->indices ? d->num_indices : d->num_vertices;
    if (ni < 3 || ni % 3) {
        tyn__set_error(err, "mesh: expected a positive multiple of 3 %s, got %d", d->indices ? "indices" : "vertices", ni);
        return -1;
    }
    float *pos = tyn__xmalloc(sizeof(float) * 3 * (size_t)d->num_vertices);
    for (int i = 0; i < d->num_vertices; i++) /* the caller's interleaved vertices, unaligned */
        memcpy(pos + 3 * (size_t)i, (const char *)d->positions + (size_t)i * d->stride, 3 * sizeof(float));
    uint32_t *idx = NULL;
    if (d->indices) {
        idx = tyn__xmalloc(sizeof(uint32_t) * (size_t)ni);
        for (int i = 0; i < ni; i++) {
            if (d->index_size == 2) {
                uint16_t v;
                memcpy(&v, (const char *)d->indices + 2 * (size_t)i, 2);
                idx[i] = v;
            } else {
                memcpy(&idx[i], (const char *)d->indices + 4 * (size_t)i, 4);
            }
        }
    }
    char name[32];
    snprintf(name, sizeof name, "mesh %d", r->num_meshes - r->base);
    tyn_mesh_desc md = {.positions = pos, .num_vertices = d->num_vertices, .indices = idx, .num_triangles = ni / 3,
                        .name = name};
    tyn_mesh m;
    bool ok = tyn_mesh_build(&md, &m, err);
    free(pos);
    free(idx);
    if (!ok) return -1;
    tyn__gl_caller_state saved;
    tyn__effect_enter(r, &saved);
    int id = tyn__effect_add_mesh(r, &m, true);
    tyn__effect_leave(r, &saved, "add_mesh", NULL);
    return id - r->base;
}

static bool model_ok(const float *m, const char *what, tyn_error *err)
{
    if (!tyn__have(m, what, err)) return false;
    for (int i = 0; i < 16; i++)
        if (!isfinite(m[i]) || fabsf(m[i]) > TYN_COORD_MAX) {
            tyn__set_error(err, "%s: element %d is not a finite number within +-%g", what, i, TYN_COORD_MAX);
            return false;
        }
    if (m[3] != 0 || m[7] != 0 || m[11] != 0 || m[15] != 1 || !(fabs(tyn__det3(m)) > 1e-30)) {
        tyn__set_error(err, "%s: expected an affine, invertible matrix (last row 0 0 0 1)", what);
        return false;
    }
    return true;
}

int tyn_renderer_add_instance(tyn_renderer *r, int mesh, const float model[16], tyn_error *err)
{
    if (!tyn__have(r, "renderer", err) || !model_ok(model, "instance: model", err)) return -1;
    if (mesh < 0 || mesh >= r->num_meshes - r->base) {
        tyn__set_error(err, "instance: mesh %d: no such mesh (%d added)", mesh, r->num_meshes - r->base);
        return -1;
    }
    /* the caller's: it casts shadows, the caller draws it */
    int id = tyn__effect_add_instance(r, r->base + mesh, model, 0, true, false);
    tyn__effect_objects_changed(r);
    return id - r->base;
}

static tyn__effect_instance *live_instance(tyn_renderer *r, int id, tyn_error *err)
{
    if (!tyn__have(r, "renderer", err)) return NULL;
    if (id < 0 || id >= r->num_instances - r->base || !r->instances[r->base + id].live) {
        tyn__set_error(err, "instance %d: no such instance", id);
        return NULL;
    }
    return &r->instances[r->base + id];
}

bool tyn_renderer_set_instance(tyn_renderer *r, int id, const float model[16], tyn_error *err)
{
    tyn__effect_instance *in = live_instance(r, id, err);
    if (!in || !model_ok(model, "instance: model", err)) return false;
    tyn__effect_place(r, r->base + id, model); /* its volumes rebuilt at the next draw */
    return true;
}

bool tyn_renderer_remove_instance(tyn_renderer *r, int id, tyn_error *err)
{
    tyn__effect_instance *in = live_instance(r, id, err);
    if (!in) return false;
    in->live = false;
    tyn__effect_objects_changed(r);
    return true;
}
