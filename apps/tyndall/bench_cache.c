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
    k = fnv_num(k, 3); /* the key's version (3: the lit intervals from the wedges) */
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

/* a 32-bit mix of a block's coordinates and a salt (splitmix64's finaliser) */
static uint32_t block_hash(uint32_t bx, uint32_t by, uint32_t salt)
{
    uint64_t z = ((uint64_t)bx << 32 | by) + 0x9e3779b97f4a7c15ull * (salt + 1);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return (uint32_t)((z ^ (z >> 31)) >> 32);
}

void ref_sample_release(ref_sample *s)
{
    free(s->mask);
    free(s->weight);
    memset(s, 0, sizeof *s);
}

bool ref_sample_needed(const options *o, int w, int h) { return o->ref_pixels > 0 && (long)w * h > o->ref_pixels; }

/* the pixels of block b (of n) along a side of size w */
static int block_extent(int w, int b, int n) { return w - b * n < n ? w - b * n : n; }

bool ref_sample_make(const options *o, int w, int h, const tyn_image *pilot, ref_sample *out)
{
    int n = 1;
    memset(out, 0, sizeof *out);
    out->width = w;
    out->height = h;
    out->stride = 1;
    out->pixels = (long)w * h;
    if (!ref_sample_needed(o, w, h)) return true;
    while (n < 64 && (long)((w + n - 1) / n) * ((h + n - 1) / n) > o->ref_pixels) n++;
    size_t np = (size_t)w * h;
    out->stride = n;
    out->mask = calloc(np, 1);
    out->weight = calloc(np, sizeof *out->weight);
    if (!out->mask || !out->weight) {
        ref_sample_release(out);
        return false;
    }
    /* the bright blocks: a pixel over K times the pilot's mean, K from 4 doubled until they
     * hold at most ref_pixels pixels (the glow around a light: a few pixels hold most of a
     * whole image's L1, which a sparse sample would catch or miss by chance) */
    int bw = (w + n - 1) / n, bh = (h + n - 1) / n;
    float *peak = calloc((size_t)bw * bh, sizeof *peak);
    if (!peak) {
        ref_sample_release(out);
        return false;
    }
    double mean = 0;
    for (size_t i = 0; i < np; i++) {
        float v = fabsf(pilot->data[3 * i]) + fabsf(pilot->data[3 * i + 1]) + fabsf(pilot->data[3 * i + 2]);
        if (!isfinite(v)) v = 0;
        mean += v / (double)np;
        float *pk = &peak[(i / w / n) * bw + (i % w) / n];
        if (v > *pk) *pk = v;
    }
    double k = 4;
    for (;;) {
        long dense = 0;
        for (int by = 0; by < bh; by++)
            for (int bx = 0; bx < bw; bx++)
                if (peak[by * bw + bx] > k * mean) dense += (long)block_extent(w, bx, n) * block_extent(h, by, n);
        if (dense <= o->ref_pixels || !(mean > 0)) break;
        k *= 2;
    }
    out->pixels = out->dense_pixels = 0;
    for (int by = 0; by < bh; by++)
        for (int bx = 0; bx < bw; bx++) {
            int cw = block_extent(w, bx, n), ch = block_extent(h, by, n);
            bool dense = mean > 0 && peak[by * bw + bx] > k * mean;
            int sx = (int)(block_hash((uint32_t)bx, (uint32_t)by, 0) % (uint32_t)cw);
            int sy = (int)(block_hash((uint32_t)bx, (uint32_t)by, 1) % (uint32_t)ch);
            for (int y = 0; y < ch; y++)
                for (int x = 0; x < cw; x++) {
                    size_t i = (size_t)(by * n + y) * w + bx * n + x;
                    if (dense) out->weight[i] = 1;
                    else if (x == sx && y == sy) out->weight[i] = (float)(cw * ch);
                    else continue;
                    out->mask[i] = 1;
                    out->pixels++;
                    out->dense_pixels += dense;
                }
        }
    free(peak);
    return true;
}

bool reference_image(const options *o, const tyn_scene *s, const char *label, const ref_sample *sample, tyn_image *out)
{
    char path[2048], tmp[2100], part[32] = "";
    int w = sample->width, h = sample->height;
    uint64_t key = scene_key(s, w, h, o->reference);
    if (sample->mask) { /* the sample's pixels too */
        key = fnv(key, sample->mask, (size_t)w * h);
        snprintf(part, sizeof part, "-1in%d", sample->stride * sample->stride);
    }
    snprintf(path, sizeof path, "%s/ref-%s-%dx%d%s-%s-%016llx.pfm", o->cache, label, w, h, part, ref_name(o->reference),
             (unsigned long long)key);
    tyn_error err;
    FILE *probe = fopen(path, "rb");
    if (probe) {
        fclose(probe);
        if (tyn_image_read_pfm(path, out, &err) && out->width == w && out->height == h) {
            fprintf(stderr, "tyndall bench: reference %s %dx%d%s (%s): %s\n", label, w, h, part, ref_name(o->reference),
                    path);
            return true;
        }
        if (out->data) tyn_image_release(out);
        fprintf(stderr, "tyndall bench: %s: unreadable cached reference, rendering it again\n", path);
    }
    if (!tyn_cli_make_dirs(o->cache)) {
        fprintf(stderr, "tyndall bench: --cache %s: cannot create the directory (%s)\n", o->cache, strerror(errno));
        return false;
    }
    fprintf(stderr, "tyndall bench: reference %s %dx%d%s (%s) ...\n", label, w, h,
            sample->mask ? " (a sample of its pixels)" : "", ref_name(o->reference));
    tyn_ref_desc d = {.iss = o->reference, .width = w, .height = h, .threads = o->threads, .progress = true,
                      .pixel_mask = sample->mask};
    tyn_ref_stats st;
    if (!tyn_ref_render(s, &d, out, &st, &err)) {
        fprintf(stderr, "tyndall bench: reference of %s: %s\n", label, err.msg);
        return false;
    }
    fprintf(stderr, "tyndall bench: reference %s %dx%d%s: %ld pixels (%ld in bright blocks), %.1f s, largest error "
                    "estimate %.2g of its pixel\n", label, w, h, part, sample->pixels, sample->dense_pixels, st.seconds,
            st.max_rel_error);
    snprintf(tmp, sizeof tmp, "%s.tmp%ld", path, (long)getpid());
    if (!tyn_image_write_pfm(out, tmp, &err) || rename(tmp, path)) {
        fprintf(stderr, "tyndall bench: cannot write the cached reference %s: %s\n", path, err.msg);
        remove(tmp);
    }
    return true;
}
