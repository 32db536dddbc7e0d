/* The base layer below the model: errors, allocation, the clock, the one fork-join,
 * embedded text files, small matrix helpers (base.h). */
#include "base/base.h"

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

int tyn__name_find(const char *const *names, int n, const char *name)
{
    for (int i = 0; name && i < n; i++)
        if (names[i] && !strcmp(names[i], name)) return i;
    return -1;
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

const char *tyn__embedded_find(const tyn__embedded *table, const char *name)
{
    for (const tyn__embedded *e = table; e->name; e++)
        if (!strcmp(e->name, name)) return e->text;
    return NULL;
}

void tyn__affine_inverse(const float m[16], float o[16])
{
    double a = m[0], b = m[4], c = m[8], d = m[1], e = m[5], g = m[9], h = m[2], i = m[6], k = m[10];
    double det = a * (e * k - g * i) - b * (d * k - g * h) + c * (d * i - e * h);
    double r[9] = {(e * k - g * i) / det, (c * i - b * k) / det, (b * g - c * e) / det,
                   (g * h - d * k) / det, (a * k - c * h) / det, (c * d - a * g) / det,
                   (d * i - e * h) / det, (b * h - a * i) / det, (a * e - b * d) / det}; /* rows */
    memset(o, 0, 16 * sizeof(float));
    for (int row = 0; row < 3; row++) {
        double t = 0;
        for (int col = 0; col < 3; col++) {
            o[col * 4 + row] = (float)r[row * 3 + col];
            t -= r[row * 3 + col] * m[12 + col];
        }
        o[12 + row] = (float)t;
    }
    o[15] = 1;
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
