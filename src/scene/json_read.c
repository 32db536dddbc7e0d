/* The JSON scene reader's machinery (json_read.h): the path of the field being read, its
 * type and range checks, and the messages that name the file, the field and what was
 * expected. */
#include "json_read.h"

#include <errno.h>
#include <float.h>
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "base/base.h"

bool tyn__json_jfail(jctx *c, const char *fmt, ...)
{
    if (c->failed) return false;
    c->failed = true;
    char msg[400];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    if (c->path[0]) tyn__set_error(c->err, "%s: %s: %s", c->file, c->path, msg);
    else tyn__set_error(c->err, "%s: %s", c->file, msg);
    return false;
}

/* the result of a shared check (tyn_camera_validate, tyn_light_validate: their message
 * already starts with the JSON path they were given) as this reader's failure */
bool tyn__json_jcheck(jctx *c, bool ok, const tyn_error *e)
{
    if (ok || c->failed) return ok;
    c->failed = true;
    tyn__set_error(c->err, "%s: %s", c->file, e->msg);
    return false;
}

/* path handling: push a field or an index, pop by restoring the saved length */
size_t tyn__json_push_key(jctx *c, const char *key)
{
    size_t n = strlen(c->path);
    snprintf(c->path + n, sizeof c->path - n, "%s%s", n ? "." : "", key);
    return n;
}

size_t tyn__json_push_index(jctx *c, int i)
{
    size_t n = strlen(c->path);
    snprintf(c->path + n, sizeof c->path - n, "[%d]", i);
    return n;
}

void tyn__json_pop(jctx *c, size_t n) { c->path[n] = '\0'; }

const char *tyn__json_type_of(const cJSON *v)
{
    if (cJSON_IsNumber(v)) return "a number";
    if (cJSON_IsString(v)) return "a string";
    if (cJSON_IsBool(v)) return "a boolean";
    if (cJSON_IsNull(v)) return "null";
    if (cJSON_IsArray(v)) return "an array";
    if (cJSON_IsObject(v)) return "an object";
    return "something else";
}

/* Every field of obj must be in the NULL-terminated list. */
bool tyn__json_check_fields(jctx *c, const cJSON *obj, const char *const *allowed)
{
    for (const cJSON *f = obj->child; f; f = f->next) {
        bool ok = false;
        for (const char *const *a = allowed; *a; a++)
            if (!strcmp(f->string, *a)) { ok = true; break; }
        if (!ok) {
            char list[300] = "";
            for (const char *const *a = allowed; *a; a++) {
                size_t n = strlen(list);
                snprintf(list + n, sizeof list - n, "%s%s", a == allowed ? "" : ", ", *a);
            }
            size_t s = tyn__json_push_key(c, f->string);
            tyn__json_jfail(c, "unknown field (expected one of: %s)", list);
            tyn__json_pop(c, s);
            return false;
        }
        for (const cJSON *g = f->next; g; g = g->next)
            if (!strcmp(f->string, g->string)) {
                size_t s = tyn__json_push_key(c, f->string);
                tyn__json_jfail(c, "field given twice");
                tyn__json_pop(c, s);
                return false;
            }
    }
    return true;
}

bool tyn__json_want_object(jctx *c, const cJSON *v)
{
    if (!cJSON_IsObject(v)) return tyn__json_jfail(c, "expected an object, got %s", tyn__json_type_of(v));
    return true;
}

bool tyn__json_check_range(jctx *c, double v, range r)
{
    switch (r) {
    case R_POS: if (!(v > 0)) return tyn__json_jfail(c, "expected a number > 0, got %g", v); break;
    case R_NONNEG: if (!(v >= 0)) return tyn__json_jfail(c, "expected a number >= 0, got %g", v); break;
    case R_UNIT: if (!(v >= 0 && v <= 1)) return tyn__json_jfail(c, "expected a number in [0, 1], got %g", v); break;
    case R_ASYM: if (!(v > -1 && v < 1)) return tyn__json_jfail(c, "expected a number in (-1, 1), got %g", v); break;
    default: break;
    }
    return true;
}

/* cJSON turns NaN and Infinity literals into parse errors, but 1e999 becomes inf. */
bool tyn__json_num_value(jctx *c, const cJSON *v, double *out)
{
    if (!cJSON_IsNumber(v)) return tyn__json_jfail(c, "expected a number, got %s", tyn__json_type_of(v));
    if (!isfinite(v->valuedouble)) return tyn__json_jfail(c, "expected a finite number");
    if (fabs(v->valuedouble) > FLT_MAX) return tyn__json_jfail(c, "expected a number within float range, got %g", v->valuedouble);
    *out = v->valuedouble;
    return true;
}

bool tyn__json_get_num(jctx *c, const cJSON *obj, const char *key, bool required, double def, range r, double *out)
{
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(obj, key);
    size_t s = tyn__json_push_key(c, key);
    bool ok = true;
    if (!v) {
        if (required) ok = tyn__json_jfail(c, "missing (expected a number)");
        else *out = def;
    } else {
        ok = tyn__json_num_value(c, v, out) && tyn__json_check_range(c, *out, r);
    }
    tyn__json_pop(c, s);
    return ok;
}

bool tyn__json_get_int(jctx *c, const cJSON *obj, const char *key, int def, int lo, int hi, int *out)
{
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(obj, key);
    size_t s = tyn__json_push_key(c, key);
    bool ok = true;
    if (!v) *out = def;
    else if (!cJSON_IsNumber(v) || v->valuedouble != floor(v->valuedouble) || !isfinite(v->valuedouble))
        ok = tyn__json_jfail(c, "expected an integer, got %s", cJSON_IsNumber(v) ? "a fraction" : tyn__json_type_of(v));
    else if (v->valuedouble < lo || v->valuedouble > hi)
        ok = tyn__json_jfail(c, "expected an integer in [%d, %d], got %.0f", lo, hi, v->valuedouble);
    else *out = (int)v->valuedouble;
    tyn__json_pop(c, s);
    return ok;
}

bool tyn__json_get_bool(jctx *c, const cJSON *obj, const char *key, bool def, bool *out)
{
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(obj, key);
    size_t s = tyn__json_push_key(c, key);
    bool ok = true;
    if (!v) *out = def;
    else if (!cJSON_IsBool(v)) ok = tyn__json_jfail(c, "expected true or false, got %s", tyn__json_type_of(v));
    else *out = cJSON_IsTrue(v);
    tyn__json_pop(c, s);
    return ok;
}

bool tyn__json_get_string(jctx *c, const cJSON *obj, const char *key, bool required, const char **out)
{
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(obj, key);
    size_t s = tyn__json_push_key(c, key);
    bool ok = true;
    if (!v) {
        if (required) ok = tyn__json_jfail(c, "missing (expected a string)");
        else *out = NULL;
    } else if (!cJSON_IsString(v)) ok = tyn__json_jfail(c, "expected a string, got %s", tyn__json_type_of(v));
    else *out = v->valuestring;
    tyn__json_pop(c, s);
    return ok;
}

bool tyn__json_vec_value(jctx *c, const cJSON *v, int n, float *out, range r)
{
    if (!cJSON_IsArray(v)) return tyn__json_jfail(c, "expected an array of %d numbers, got %s", n, tyn__json_type_of(v));
    if (cJSON_GetArraySize(v) != n)
        return tyn__json_jfail(c, "expected an array of %d numbers, got %d elements", n, cJSON_GetArraySize(v));
    int i = 0;
    for (const cJSON *e = v->child; e; e = e->next, i++) {
        size_t s = tyn__json_push_index(c, i);
        double d;
        bool ok = tyn__json_num_value(c, e, &d) && tyn__json_check_range(c, d, r);
        tyn__json_pop(c, s);
        if (!ok) return false;
        out[i] = (float)d;
    }
    return true;
}

bool tyn__json_get_vec(jctx *c, const cJSON *obj, const char *key, int n, bool required, const float *def, range r,
                    float *out)
{
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(obj, key);
    size_t s = tyn__json_push_key(c, key);
    bool ok = true;
    if (!v) {
        if (required) ok = tyn__json_jfail(c, "missing (expected an array of %d numbers)", n);
        else memcpy(out, def, sizeof(float) * (size_t)n);
    } else {
        ok = tyn__json_vec_value(c, v, n, out, r);
    }
    tyn__json_pop(c, s);
    return ok;
}

/* a number or an RGB triple */
bool tyn__json_rgb_value(jctx *c, const cJSON *v, range r, float out[3])
{
    if (cJSON_IsNumber(v)) {
        double d;
        if (!tyn__json_num_value(c, v, &d) || !tyn__json_check_range(c, d, r)) return false;
        out[0] = out[1] = out[2] = (float)d;
        return true;
    }
    if (!cJSON_IsArray(v)) return tyn__json_jfail(c, "expected a number or an array of 3 numbers, got %s", tyn__json_type_of(v));
    return tyn__json_vec_value(c, v, 3, out, r);
}

bool tyn__json_get_rgb(jctx *c, const cJSON *obj, const char *key, bool required, float def, range r, float out[3])
{
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(obj, key);
    size_t s = tyn__json_push_key(c, key);
    bool ok = true;
    if (!v) {
        if (required) ok = tyn__json_jfail(c, "missing (expected a number or an array of 3 numbers)");
        else out[0] = out[1] = out[2] = def;
    } else {
        ok = tyn__json_rgb_value(c, v, r, out);
    }
    tyn__json_pop(c, s);
    return ok;
}

bool tyn__json_get_array(jctx *c, const cJSON *obj, const char *key, const cJSON **out)
{
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(obj, key);
    *out = v;
    if (v && !cJSON_IsArray(v)) {
        size_t s = tyn__json_push_key(c, key);
        tyn__json_jfail(c, "expected an array, got %s", tyn__json_type_of(v));
        tyn__json_pop(c, s);
        return false;
    }
    return true;
}
