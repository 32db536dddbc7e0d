/* tyndall bench's reference images (bench.h): rendered once per scene, size and mode and
 * kept in the cache folder under a key of a canonical serialisation of everything that
 * decides them. */
#include <errno.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "bench.h"
#include "cli.h"

const char *ref_name(tyn_ref_iss m)
{
    return m == TYN_REF_ISS_OCCLUDED ? "occluded" : m == TYN_REF_ISS_UNOCCLUDED ? "unoccluded" : "no-iss";
}

/* FNV-1a over everything that decides the reference image, field by field (a canonical
 * serialisation: numbers as doubles, never a struct's raw bytes, whose padding and the
 * bytes after a name's end are whatever memory held) */
static uint64_t fnv(uint64_t h, const void *data, size_t n)
{
    const unsigned char *p = data;
    for (size_t i = 0; i < n; i++) h = (h ^ p[i]) * 1099511628211ull;
    return h;
}

static uint64_t fnv_num(uint64_t h, double v)
{
    if (v == 0) v = 0; /* -0 and 0 alike */
    return fnv(h, &v, sizeof v);
}

static uint64_t fnv_nums(uint64_t h, const float *v, size_t n)
{
    for (size_t i = 0; i < n; i++) h = fnv_num(h, v[i]);
    return h;
}

static uint64_t fnv_dnums(uint64_t h, const double *v, size_t n)
{
    for (size_t i = 0; i < n; i++) h = fnv_num(h, v[i]);
    return h;
}

static uint64_t scene_key(const tyn_scene *s, int w, int h, tyn_ref_iss mode)
{
    uint64_t k = 1469598103934665603ull;
    k = fnv_num(k, 2); /* the key's version */
    k = fnv_num(k, w);
    k = fnv_num(k, h);
    k = fnv_num(k, (double)mode);
    const tyn_camera *cam = &s->camera;
    k = fnv_nums(k, cam->position, 3);
    k = fnv_nums(k, cam->target, 3);
    k = fnv_nums(k, cam->up, 3);
    k = fnv_num(fnv_num(fnv_num(k, cam->fov_y), cam->near_plane), cam->far_plane);
    const tyn_medium *me = &s->medium;
    k = fnv_num(k, s->has_medium);
    k = fnv_dnums(k, me->extinction, 3);
    k = fnv_dnums(k, me->albedo, 3);
    k = fnv_dnums(k, me->ambient, 3);
    k = fnv_num(k, me->bounded);
    k = fnv_dnums(k, me->bounds_min, 3);
    k = fnv_dnums(k, me->bounds_max, 3);
    for (int i = 0; i <= 64; i++) k = fnv_num(k, tyn_phase_eval(&s->phase, BENCH_PI * i / 64));
    /* the lights and transforms at time 0 (what the reference renders) */
    tyn_light *lights = malloc(sizeof *lights * (size_t)(s->num_lights + 1));
    tyn_transform *tr = malloc(sizeof *tr * (size_t)(s->num_objects + 1));
    tyn_medium m;
    tyn_scene_at_time(s, 0.0f, lights, &m, tr);
    for (int i = 0; i < s->num_lights; i++) {
        const tyn_light *l = &lights[i];
        k = fnv_num(k, (double)l->type);
        k = fnv_nums(k, l->position, 3);
        k = fnv_nums(k, l->direction, 3);
        k = fnv_nums(k, l->intensity, 3);
        k = fnv_num(fnv_num(k, l->inner_cone_deg), l->outer_cone_deg);
    }
    for (int i = 0; i < s->num_materials; i++) {
        const tyn_material *mt = &s->materials[i];
        k = fnv_num(fnv_nums(fnv_nums(k, mt->diffuse, 3), mt->specular, 3), mt->shininess);
    }
    for (int i = 0; i < s->num_objects; i++) {
        const tyn_object *o = &s->objects[i];
        k = fnv_nums(fnv_nums(fnv_nums(k, tr[i].translate, 3), tr[i].rotate_deg, 3), tr[i].scale, 3);
        k = fnv_num(fnv_num(k, o->material), o->casts_shadows);
        k = fnv(k, o->mesh.positions, sizeof(float) * 3 * (size_t)o->mesh.num_vertices);
        k = fnv(k, o->mesh.indices, sizeof *o->mesh.indices * 3 * (size_t)o->mesh.num_triangles);
        k = fnv(k, o->mesh.normals, sizeof(float) * 9 * (size_t)o->mesh.num_triangles);
    }
    free(lights);
    free(tr);
    return k;
}

void label_of(const char *scene, char *out, size_t n)
{
    const char *b = strrchr(scene, '/');
    b = b ? b + 1 : scene;
    snprintf(out, n, "%s", b);
    char *dot = strrchr(out, '.');
    if (dot && dot != out) *dot = 0;
    for (char *p = out; *p; p++)
        if (!((*p >= 'a' && *p <= 'z') || (*p >= 'A' && *p <= 'Z') || (*p >= '0' && *p <= '9') || *p == '-' || *p == '_'))
            *p = '_';
}

bool reference_image(const options *o, const tyn_scene *s, const char *label, int w, int h, tyn_image *out)
{
    char path[2048], tmp[2100];
    uint64_t key = scene_key(s, w, h, o->reference);
    snprintf(path, sizeof path, "%s/ref-%s-%dx%d-%s-%016llx.pfm", o->cache, label, w, h, ref_name(o->reference),
             (unsigned long long)key);
    tyn_error err;
    FILE *probe = fopen(path, "rb");
    if (probe) {
        fclose(probe);
        if (tyn_image_read_pfm(path, out, &err) && out->width == w && out->height == h) {
            fprintf(stderr, "tyndall bench: reference %s %dx%d (%s): %s\n", label, w, h, ref_name(o->reference), path);
            return true;
        }
        if (out->data) tyn_image_release(out);
        fprintf(stderr, "tyndall bench: %s: unreadable cached reference, rendering it again\n", path);
    }
    if (!tyn_cli_make_dirs(o->cache)) {
        fprintf(stderr, "tyndall bench: --cache %s: cannot create the directory (%s)\n", o->cache, strerror(errno));
        return false;
    }
    fprintf(stderr, "tyndall bench: reference %s %dx%d (%s) ...\n", label, w, h, ref_name(o->reference));
    tyn_ref_desc d = {.iss = o->reference, .width = w, .height = h, .threads = o->threads, .progress = true};
    tyn_ref_stats st;
    if (!tyn_ref_render(s, &d, out, &st, &err)) {
        fprintf(stderr, "tyndall bench: reference of %s: %s\n", label, err.msg);
        return false;
    }
    fprintf(stderr, "tyndall bench: reference %s %dx%d: %.1f s, largest error estimate %.2g of its pixel\n", label, w, h,
            st.seconds, st.max_rel_error);
    snprintf(tmp, sizeof tmp, "%s.tmp%ld", path, (long)getpid());
    if (!tyn_image_write_pfm(out, tmp, &err) || rename(tmp, path)) {
        fprintf(stderr, "tyndall bench: cannot write the cached reference %s: %s\n", path, err.msg);
        remove(tmp);
    }
    return true;
}
