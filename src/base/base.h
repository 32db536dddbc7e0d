/* The base layer, below the model: what every layer of the library shares (tyn__
 * prefix, not installed): errors, allocation, the clock, the one fork-join, embedded
 * text files, small matrix helpers. */
#ifndef TYN_BASE_H
#define TYN_BASE_H

#include "tyndall/error.h"

#include <stdarg.h>
#include <stdbool.h>
#include <stddef.h>

#define TYN__PI 3.14159265358979323846
#define TYN__PI_F 3.14159265358979f

void tyn__set_error(tyn_error *err, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;

/* the index of name in names[0 .. n) (NULL entries skipped), -1 if absent or NULL */
int tyn__name_find(const char *const *names, int n, const char *name);
/* a NULL at the public boundary: false with "WHAT: NULL" in err, else true */
bool tyn__have(const void *p, const char *what, tyn_error *err);
/* whether s ends with suffix, ASCII letters in any case (file extensions) */
bool tyn__has_suffix(const char *s, const char *suffix);

void *tyn__xmalloc(size_t bytes);   /* aborts with a message on out-of-memory */
void *tyn__xcalloc(size_t n, size_t size);
void *tyn__xrealloc(void *old, size_t bytes);
double tyn__now_seconds(void);      /* monotonic wall clock */
/* The library's one fork-join: fn(ctx, t, parts) for every part t in [0, parts), part 0
 * on the calling thread and the others on threads of their own (at most
 * TYN__PARALLEL_MAX parts), joined before it returns. A part whose thread does not start
 * runs on the calling thread instead, so the work is done, and its result the same,
 * whatever starts. Parts split the items themselves: interleaved (first = t, step =
 * parts) when each item's cost is alike, or from a shared atomic counter. */
enum { TYN__PARALLEL_MAX = 64 };
void tyn__parallel_for(int parts, void (*fn)(void *ctx, int part, int parts), void *ctx);

/* Text files embedded at build time (cmake/embed.cmake): a table ending in {NULL, NULL}. */
typedef struct tyn__embedded { const char *name; const char *text; } tyn__embedded;
const char *tyn__embedded_find(const tyn__embedded *table, const char *name); /* NULL: none */

/* The normal matrix of an affine column-major 4x4 m: the cofactors of its upper 3x3
 * (proportional to the inverse transpose), negated if its determinant is negative so
 * that normals keep their side; column-major 3x3 */
void tyn__normal_matrix(const float m[16], float n[9]);
/* the determinant of a column-major 4x4's upper-left 3x3, in double */
double tyn__det3(const float m[16]);
/* o = m's inverse, m affine (its last row 0 0 0 1) and invertible, column-major, in double */
void tyn__affine_inverse(const float m[16], float o[16]);

#endif
