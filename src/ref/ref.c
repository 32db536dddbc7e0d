/* The CPU reference renderer: Embree ray casting, exact lit intervals, adaptive
 * quadrature of the definitions (docs/reference-renderer.md). This file: the context
 * and the image loop; the rest is in scene.c, direct.c and iss.c. */
#include "ref/internal.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

/* ---------------------------------------------------------------------------------- */

tyn_ref_context *tyn_ref_create(const tyn_scene *s, const tyn_ref_desc *desc, tyn_error *err)
{
    /* the adaptive cubature's first level around a light takes 160 directions */
    if (desc->iss_directions != 0 && desc->iss_directions < TYN_REF_ISS_DIRECTIONS_MIN) {
        tyn__set_error(err, "reference renderer: iss_directions must be 0 (512) or at least %d, got %d",
                       TYN_REF_ISS_DIRECTIONS_MIN, desc->iss_directions);
        return NULL;
    }
    /* what is not computed yet is refused, not left out (docs/lights.md) */
    if (s->has_medium && !tyn_medium_validate(&s->medium, err)) return NULL;
    for (int i = 0; i < s->num_lights && s->has_medium && !s->medium.bounded; i++)
        if (s->lights[i].type == TYN_LIGHT_DIRECTIONAL) {
            tyn__set_error(err, "reference renderer: light %d is directional and the medium has no bounds: sunlight in "
                                "an unbounded medium never arrives (medium.bounds)", i);
            return NULL;
        }
    if (!(fabsf(desc->pixel_offset[0]) <= 1e6f && fabsf(desc->pixel_offset[1]) <= 1e6f)) {
        tyn__set_error(err, "reference renderer: pixel_offset: expected finite pixels, got %g %g",
                       (double)desc->pixel_offset[0], (double)desc->pixel_offset[1]);
        return NULL;
    }
    tyn_ref_context *c = tyn__xcalloc(1, sizeof *c);
    c->scene = s;
    c->desc = *desc;
    if (c->desc.spp <= 0) c->desc.spp = 1;
    if (c->desc.visibility_samples <= 0) c->desc.visibility_samples = 512;
    if (c->desc.visibility_samples < 2) c->desc.visibility_samples = 2;
    c->width = desc->width > 0 ? desc->width : s->width;
    c->height = desc->height > 0 ? desc->height : s->height;
    pthread_mutex_init(&c->lock, NULL);
    c->cache = desc->cache;
    if (!c->cache) {
        c->cache = tyn_ref_cache_create();
        c->own_cache = true;
    }
    c->device = rtcNewDevice(NULL);
    if (!c->device) {
        tyn__set_error(err, "reference renderer: cannot create an Embree device (error %d)", (int)rtcGetDeviceError(NULL));
        tyn_ref_destroy(c);
        return NULL;
    }
    c->rtc = rtcNewScene(c->device);
    c->shadow = rtcNewScene(c->device);
    rtcSetSceneBuildQuality(c->rtc, RTC_BUILD_QUALITY_HIGH);
    rtcSetSceneBuildQuality(c->shadow, RTC_BUILD_QUALITY_HIGH);
    /* watertight: a ray exactly through an edge or a vertex that triangles share hits
     * one of them (without it, rays through the seams of a wall of four boxes slipped
     * through: test_ref rays_through_shared_edges_and_vertices_are_stopped) */
    rtcSetSceneFlags(c->rtc, RTC_SCENE_FLAG_ROBUST);
    rtcSetSceneFlags(c->shadow, RTC_SCENE_FLAG_ROBUST);
    c->lights = tyn__xcalloc((size_t)s->num_lights + 1, sizeof *c->lights);
    tyn_transform *tr = tyn__xcalloc((size_t)s->num_objects + 1, sizeof *tr);
    tyn_scene_at_time(s, desc->time, c->lights, &c->medium, tr);
    c->normals = tyn__xcalloc((size_t)s->num_objects + 1, sizeof *c->normals);
    float lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    ref_edges edges = {0}; /* the casters', for the lights' wedges */
    for (int i = 0; i < s->num_objects; i++) {
        const tyn_mesh *me = &s->objects[i].mesh;
        float M[16];
        tyn_transform_matrix(&tr[i], M);
        RTCGeometry geom = rtcNewGeometry(c->device, RTC_GEOMETRY_TYPE_TRIANGLE);
        float *vb = rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float),
                                            (size_t)me->num_vertices);
        unsigned *ib = rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned),
                                               (size_t)me->num_triangles);
        if (!vb || !ib) {
            tyn__set_error(err, "reference renderer: Embree could not allocate buffers for object %d", i);
            rtcReleaseGeometry(geom);
            free(edges.v);
            free(edges.tris);
            free(tr);
            tyn_ref_destroy(c);
            return NULL;
        }
        for (int v = 0; v < me->num_vertices; v++) {
            tyn__ref_mat_point(M, me->positions + 3 * (size_t)v, vb + 3 * (size_t)v);
            for (int k = 0; k < 3; k++) { lo[k] = fminf(lo[k], vb[3 * v + k]); hi[k] = fmaxf(hi[k], vb[3 * v + k]); }
        }
        memcpy(ib, me->indices, sizeof(unsigned) * 3 * (size_t)me->num_triangles);
        c->normals[i] = tyn__xmalloc(sizeof(float) * 9 * (size_t)me->num_triangles);
        float NM[9];
        tyn__normal_matrix(M, NM);
        for (int k = 0; k < 3 * me->num_triangles; k++) tyn__ref_mat_normal(NM, me->normals + 3 * (size_t)k, c->normals[i] + 3 * (size_t)k);
        rtcCommitGeometry(geom);
        rtcAttachGeometryByID(c->rtc, geom, (unsigned)i);
        if (s->objects[i].casts_shadows) {
            rtcAttachGeometryByID(c->shadow, geom, (unsigned)i);
            tyn__ref_add_edges(&edges, vb, me->indices, me->num_triangles);
        }
        rtcReleaseGeometry(geom);
    }
    free(tr);
    rtcCommitScene(c->rtc);
    rtcCommitScene(c->shadow);
    c->span = 0;
    if (s->num_objects > 0)
        c->span = sqrt((double)(hi[0] - lo[0]) * (hi[0] - lo[0]) + (double)(hi[1] - lo[1]) * (hi[1] - lo[1]) +
                       (double)(hi[2] - lo[2]) * (hi[2] - lo[2]));
    if (!(c->span > 0)) c->span = 1.0;
    /* the wedges reach past every ray's far end (docs/reference-renderer.md): 32 times the
     * geometry's span and the eye's and the lights' distances from its middle (a view
     * ray's far end is at most 15 times that from the middle) */
    for (int k = 0; k < 3; k++) c->wedge_mid[k] = s->num_objects > 0 ? 0.5 * ((double)lo[k] + hi[k]) : 0.0;
    double reach = c->span;
    for (int i = -1; i < s->num_lights; i++) {
        const float *p = i < 0 ? s->camera.position : c->lights[i].position;
        if (i >= 0 && c->lights[i].type == TYN_LIGHT_DIRECTIONAL) continue;
        double dd = 0;
        for (int k = 0; k < 3; k++) dd += (p[k] - c->wedge_mid[k]) * (p[k] - c->wedge_mid[k]);
        reach = fmax(reach, c->span + sqrt(dd));
    }
    c->wedge_reach = reach;
    c->wedge_radius = 32.0 * reach;
    bool built = tyn__ref_build_wedges(c, &edges);
    free(edges.v);
    free(edges.tris);
    if (!built) {
        tyn__set_error(err, "reference renderer: Embree could not allocate the lights' wedges");
        tyn_ref_destroy(c);
        return NULL;
    }
    c->iss_budget = c->desc.iss_directions > 0 ? c->desc.iss_directions : 512;
    c->iss_tol = 1e-3;
    if (s->has_medium && c->desc.iss != TYN_REF_ISS_OFF) {
        c->n_psi = tyn__psi_quadrature(&c->psi, &c->psi_w);
        double lmax = c->span;
        for (int i = 0; i < s->num_lights; i++) {
            double dd = 0;
            for (int k = 0; k < 3; k++) {
                double e = fmax(fabs(c->lights[i].position[k] - lo[k]), fabs(c->lights[i].position[k] - hi[k]));
                dd += e * e;
            }
            lmax = fmax(lmax, sqrt(dd));
        }
        c->lobe = tyn__xcalloc((size_t)s->num_materials + 1, sizeof *c->lobe);
        for (int i = 0; i < s->num_materials; i++) {
            const tyn_material *mt = &s->materials[i];
            if (mt->specular[0] <= 0 && mt->specular[1] <= 0 && mt->specular[2] <= 0) continue;
            for (int k = 0; k < i && !c->lobe[i]; k++) /* share between equal exponents */
                if (c->lobe[k] && s->materials[k].shininess == mt->shininess) c->lobe[i] = c->lobe[k];
            if (!c->lobe[i]) c->lobe[i] = tyn__ref_build_lobe(c, fmax(mt->shininess, 0.0));
        }
        int nt = 0;
        for (int ch = 0; ch < 3; ch++) {
            int found = -1;
            for (int k = 0; k < nt; k++)
                if (c->iss[k].k == c->medium.extinction[ch]) found = k;
            if (found < 0) { tyn__ref_build_iss(c, &c->iss[nt], c->medium.extinction[ch], lmax * 1.01); found = nt++; }
            c->iss_of_channel[ch] = found;
        }
    }
    return c;
}

void tyn_ref_destroy(tyn_ref_context *c)
{
    if (!c) return;
    for (int i = 0; i < 3; i++)
        if (c->iss[i].e) tyn__ref_iss_cache_release(c->cache, c->iss[i].e);
    if (c->lobe)
        for (int i = 0; i < c->scene->num_materials; i++) {
            bool shared = false;
            for (int k = 0; k < i; k++) shared |= c->lobe[k] == c->lobe[i];
            if (!shared) free(c->lobe[i]);
        }
    free(c->lobe);
    if (c->normals)
        for (int i = 0; i < c->scene->num_objects; i++) free(c->normals[i]);
    free(c->normals);
    free(c->lights);
    if (c->rtc) rtcReleaseScene(c->rtc);
    if (c->shadow) rtcReleaseScene(c->shadow);
    for (int i = 0; c->wedges && i < c->scene->num_lights; i++)
        if (c->wedges[i]) rtcReleaseScene(c->wedges[i]);
    free(c->wedges);
    if (c->device) rtcReleaseDevice(c->device);
    if (c->own_cache) tyn_ref_cache_destroy(c->cache);
    pthread_mutex_destroy(&c->lock);
    free(c);
}

/* ---------------------------------------------------------------------------------- */

typedef struct render_job {
    tyn_ref_context *c;
    tyn_image *img;
    atomic_int next_row, rows_done;
    double t0;
} render_job;

static void render_worker(void *arg, int part, int parts)
{
    (void)part;
    (void)parts;
    render_job *j = arg;
    tyn_ref_context *c = j->c;
    int n = c->desc.spp;
    double worst = 0;
    for (;;) {
        int y = atomic_fetch_add(&j->next_row, 1);
        if (y >= c->height) break;
        for (int x = 0; x < c->width; x++) {
            float *px = j->img->data + 3 * ((size_t)y * c->width + x);
            if (c->desc.pixel_mask && !c->desc.pixel_mask[(size_t)y * c->width + x]) {
                px[0] = px[1] = px[2] = NAN; /* not in the sample */
                continue;
            }
            double acc[3] = {0, 0, 0};
            for (int sy = 0; sy < n; sy++)
                for (int sx = 0; sx < n; sx++) {
                    float o[3], d[3];
                    double rgb[3], e;
                    tyn_ref_camera_ray(c->scene, c->width, c->height, x + c->desc.pixel_offset[0] + (sx + 0.5) / n,
                                       y + c->desc.pixel_offset[1] + (sy + 0.5) / n, o, d);
                    tyn__ref_radiance(c, o, d, 0, rgb, &e);
                    double tot = rgb[0] + rgb[1] + rgb[2];
                    if (tot > 0 && e / tot > worst) worst = e / tot;
                    for (int k = 0; k < 3; k++) acc[k] += rgb[k];
                }
            for (int k = 0; k < 3; k++) px[k] = (float)(acc[k] / (n * n));
        }
        int done = atomic_fetch_add(&j->rows_done, 1) + 1;
        if (c->desc.progress && isatty(2)) {
            double el = tyn__now_seconds() - j->t0, eta = el / done * (c->height - done);
            int bar = 30 * done / c->height;
            pthread_mutex_lock(&c->lock);
            fprintf(stderr, "\r[%.*s%*s] %3d%%  %4.0f s left ", bar, "##############################", 30 - bar, "",
                    100 * done / c->height, eta);
            if (done == c->height) fprintf(stderr, "\n");
            pthread_mutex_unlock(&c->lock);
        }
    }
    pthread_mutex_lock(&c->lock);
    if (worst > c->max_rel_error) c->max_rel_error = worst;
    pthread_mutex_unlock(&c->lock);
}

bool tyn_ref_render(const tyn_scene *s, const tyn_ref_desc *desc, tyn_image *out, tyn_ref_stats *stats, tyn_error *err)
{
    memset(out, 0, sizeof *out);
    double t0 = tyn__now_seconds();
    tyn_ref_context *c = tyn_ref_create(s, desc, err);
    if (!c) return false;
    if (!tyn_image_alloc(out, c->width, c->height, err)) { tyn_ref_destroy(c); return false; }
    render_job j = {c, out, 0, 0, tyn__now_seconds()};
    tyn__parallel_for(tyn__ref_thread_count(desc), render_worker, &j); /* the rows from a shared counter */
    if (stats) {
        stats->seconds = tyn__now_seconds() - t0;
        stats->shadow_rays = atomic_load(&c->shadow_rays);
        stats->intervals = atomic_load(&c->intervals);
        stats->unconverged = atomic_load(&c->unconverged);
        stats->max_rel_error = c->max_rel_error;
        stats->iss_directions = atomic_load(&c->iss_evals);
    }
    tyn_ref_destroy(c);
    return true;
}
