/* Errors, allocation, clocks and quadrature rules for the model layer. */
#include "internal.h"

#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

void tyn__set_error(tyn_error *err, const char *fmt, ...)
{
    if (!err) return;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(err->msg, sizeof err->msg, fmt, ap);
    va_end(ap);
}

bool tyn__has_suffix(const char *s, const char *suffix)
{
    size_t n = strlen(s), m = strlen(suffix);
    if (m > n) return false;
    for (size_t i = 0; i < m; i++)
        if ((s[n - m + i] | 0x20) != (suffix[i] | 0x20)) return false;
    return true;
}

bool tyn__have(const void *p, const char *what, tyn_error *err)
{
    if (p) return true;
    tyn__set_error(err, "%s: NULL", what);
    return false;
}

void *tyn__xmalloc(size_t bytes)
{
    void *p = malloc(bytes ? bytes : 1);
    if (!p) {
        fprintf(stderr, "tyndall: out of memory allocating %zu bytes (%s:%d)\n", bytes, __FILE__, __LINE__);
        abort();
    }
    return p;
}

void *tyn__xcalloc(size_t n, size_t size)
{
    void *p = calloc(n ? n : 1, size ? size : 1);
    if (!p) {
        fprintf(stderr, "tyndall: out of memory allocating %zu x %zu bytes (%s:%d)\n", n, size, __FILE__, __LINE__);
        abort();
    }
    return p;
}

void *tyn__xrealloc(void *old, size_t bytes)
{
    void *p = realloc(old, bytes ? bytes : 1);
    if (!p) {
        fprintf(stderr, "tyndall: out of memory reallocating %zu bytes (%s:%d)\n", bytes, __FILE__, __LINE__);
        abort();
    }
    return p;
}

typedef struct part_job {
    void (*fn)(void *ctx, int part, int parts);
    void *ctx;
    int part, parts;
} part_job;

static void *part_main(void *arg)
{
    const part_job *j = arg;
    j->fn(j->ctx, j->part, j->parts);
    return NULL;
}

void tyn__parallel_for(int parts, void (*fn)(void *ctx, int part, int parts), void *ctx)
{
    if (parts < 1) parts = 1;
    if (parts > TYN__PARALLEL_MAX) parts = TYN__PARALLEL_MAX;
    part_job jobs[TYN__PARALLEL_MAX];
    pthread_t th[TYN__PARALLEL_MAX];
    bool started[TYN__PARALLEL_MAX] = {false};
    for (int t = 0; t < parts; t++) jobs[t] = (part_job){fn, ctx, t, parts};
    for (int t = 1; t < parts; t++) started[t] = pthread_create(&th[t], NULL, part_main, &jobs[t]) == 0;
    part_main(&jobs[0]);
    for (int t = 1; t < parts; t++)
        if (!started[t]) part_main(&jobs[t]); /* its thread did not start: here */
    for (int t = 1; t < parts; t++)
        if (started[t]) pthread_join(th[t], NULL);
}

double tyn__now_seconds(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* Gauss-Legendre rules mapped to [0, 1]: x = (1 + xi)/2, w = w_xi/2. */
static const double gl4_x[4] = {0.069431844202973714, 0.33000947820757187, 0.66999052179242813, 0.93056815579702623};
static const double gl4_w[4] = {0.17392742256872687, 0.32607257743127305, 0.32607257743127305, 0.17392742256872687};
static const double gl6_x[6] = {0.033765242898423975, 0.1693953067668677, 0.38069040695840151, 0.61930959304159849, 0.83060469323313235, 0.96623475710157603};
static const double gl6_w[6] = {0.085662246189585248, 0.1803807865240693, 0.23395696728634563, 0.23395696728634563, 0.1803807865240693, 0.085662246189585248};
static const double gl8_x[8] = {0.019855071751231856, 0.10166676129318658, 0.2372337950418355, 0.40828267875217511, 0.59171732124782495, 0.7627662049581645, 0.89833323870681348, 0.9801449282487682};
static const double gl8_w[8] = {0.050614268145188088, 0.11119051722668723, 0.15685332293894369, 0.181341891689181, 0.181341891689181, 0.15685332293894369, 0.11119051722668723, 0.050614268145188088};
static const double gl12_x[12] = {0.0092196828766403782, 0.047941371814762601, 0.11504866290284765, 0.20634102285669126, 0.31608425050090994, 0.43738329574426554, 0.5626167042557344, 0.68391574949909006, 0.79365897714330869, 0.88495133709715235, 0.95205862818523745, 0.99078031712335957};
static const double gl12_w[12] = {0.023587668193255917, 0.053469662997659088, 0.080039164271673166, 0.10158371336153292, 0.11674626826917739, 0.12457352290670144, 0.12457352290670144, 0.11674626826917739, 0.10158371336153292, 0.080039164271673166, 0.053469662997659088, 0.023587668193255917};

const double *tyn__gl_nodes(int n)
{
    switch (n) {
    case 4: return gl4_x;
    case 6: return gl6_x;
    case 8: return gl8_x;
    case 12: return gl12_x;
    default: abort();
    }
}

const double *tyn__gl_weights(int n)
{
    switch (n) {
    case 4: return gl4_w;
    case 6: return gl6_w;
    case 8: return gl8_w;
    case 12: return gl12_w;
    default: abort();
    }
}

/* ---------------------------------------------------------------------------------- */
/* Table lookups shared by the Gamma and surface tables (float32, as the shaders do).   */

/* Catmull-Rom weights for the four samples around a fractional position w in [0, 1). */
void tyn__catmull_rom(float w, float out[4])
{
    float w2 = w * w, w3 = w2 * w;
    out[0] = 0.5f * (-w3 + 2.0f * w2 - w);
    out[1] = 0.5f * (3.0f * w3 - 5.0f * w2 + 2.0f);
    out[2] = 0.5f * (-3.0f * w3 + 4.0f * w2 + w);
    out[3] = 0.5f * (w3 - w2);
}

/* Table lookup: cubic (Catmull-Rom) along both axes from 4 x 4 texelFetch values.
 * Past an edge the missing sample is extrapolated linearly (2 f[0] - f[1]), which keeps
 * the interpolant third-order there too; the result is clamped at 0 (tables are >= 0). */
static float fetch_row(const float *layer, int ncol, int r, const float wc[4], int c0)
{
    const float *row = layer + (size_t)r * ncol;
    float v[4];
    for (int j = 0; j < 4; j++) {
        int c = c0 - 1 + j;
        if (c < 0) v[j] = 2.0f * row[0] - row[1];
        else if (c > ncol - 1) v[j] = 2.0f * row[ncol - 1] - row[ncol - 2];
        else v[j] = row[c];
    }
    return v[0] * wc[0] + v[1] * wc[1] + v[2] * wc[2] + v[3] * wc[3];
}

float tyn__table_cubic(const float *layer, int nrow, int ncol, float fr, float fc)
{
    fr = fminf(fmaxf(fr, 0.0f), (float)(nrow - 1));
    fc = fminf(fmaxf(fc, 0.0f), (float)(ncol - 1));
    int r0 = (int)fr, c0 = (int)fc;
    if (r0 > nrow - 2) r0 = nrow - 2;
    if (c0 > ncol - 2) c0 = ncol - 2;
    float wr[4], wc[4];
    tyn__catmull_rom(fr - (float)r0, wr);
    tyn__catmull_rom(fc - (float)c0, wc);
    float v[4];
    for (int i = 0; i < 4; i++) {
        int r = r0 - 1 + i;
        if (r >= 0 && r <= nrow - 1) v[i] = fetch_row(layer, ncol, r, wc, c0);
    }
    if (r0 == 0) v[0] = 2.0f * v[1] - v[2];
    if (r0 + 2 > nrow - 1) v[3] = 2.0f * v[2] - v[1];
    float sum = v[0] * wr[0] + v[1] * wr[1] + v[2] * wr[2] + v[3] * wr[3];
    return fmaxf(sum, 0.0f);
}


const char *tyn__embedded_find(const tyn__embedded *table, const char *name)
{
    for (const tyn__embedded *e = table; e->name; e++)
        if (!strcmp(e->name, name)) return e->text;
    return NULL;
}

double tyn__det3(const float m[16])
{
    return (double)m[0] * ((double)m[5] * m[10] - (double)m[9] * m[6]) -
           (double)m[4] * ((double)m[1] * m[10] - (double)m[9] * m[2]) +
           (double)m[8] * ((double)m[1] * m[6] - (double)m[5] * m[2]);
}

void tyn__normal_matrix(const float m[16], float n[9])
{
    const float a = m[0], b = m[4], c = m[8], d = m[1], e = m[5], f = m[9], g = m[2], h = m[6], k = m[10];
    const float cof[9] = {e * k - f * h, c * h - b * k, b * f - c * e, f * g - d * k, a * k - c * g,
                          c * d - a * f, d * h - e * g, b * g - a * h, a * e - b * d};
    float det = a * cof[0] + b * cof[3] + c * cof[6];
    for (int q = 0; q < 9; q++) n[q] = det < 0 ? -cof[q] : cof[q];
}
