/* The JSON scene reader's machinery (json_read.c), for json.c (tyn__json_ prefix): the
 * reading context (file, folder, the JSON path of the field being read, for messages),
 * typed getters that check each value's type and range, and the failure that names the
 * file and the path. */
#ifndef TYN_SCENE_JSON_READ_H
#define TYN_SCENE_JSON_READ_H

#include <cjson/cJSON.h>
#include <stdbool.h>
#include <stddef.h>

#include "tyndall/error.h"

typedef struct jctx {
    const char *file;
    char dir[1024];
    char path[512];
    tyn_error *err;
    bool failed;
} jctx;
/* what a number may be */
typedef enum { R_ANY, R_POS, R_NONNEG, R_UNIT, R_ASYM } range;

/* fails the read: "FILE: PATH: message" into the error, false */
bool tyn__json_jfail(jctx *c, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;
/* the result of a shared check (tyn_camera_validate, tyn_light_validate: their message
 * already starts with the JSON path they were given) as this reader's failure */
bool tyn__json_jcheck(jctx *c, bool ok, const tyn_error *e);
/* path handling: push a field or an index, pop by restoring the saved length */
size_t tyn__json_push_key(jctx *c, const char *key);
size_t tyn__json_push_index(jctx *c, int i);
void tyn__json_pop(jctx *c, size_t n);
const char *tyn__json_type_of(const cJSON *v);
/* Every field of obj must be in the NULL-terminated list. */
bool tyn__json_check_fields(jctx *c, const cJSON *obj, const char *const *allowed);
bool tyn__json_want_object(jctx *c, const cJSON *v);
bool tyn__json_check_range(jctx *c, double v, range r);
/* cJSON turns NaN and Infinity literals into parse errors, but 1e999 becomes inf. */
bool tyn__json_num_value(jctx *c, const cJSON *v, double *out);
bool tyn__json_get_num(jctx *c, const cJSON *obj, const char *key, bool required, double def, range r, double *out);
bool tyn__json_get_int(jctx *c, const cJSON *obj, const char *key, int def, int lo, int hi, int *out);
bool tyn__json_get_bool(jctx *c, const cJSON *obj, const char *key, bool def, bool *out);
bool tyn__json_get_string(jctx *c, const cJSON *obj, const char *key, bool required, const char **out);
bool tyn__json_vec_value(jctx *c, const cJSON *v, int n, float *out, range r);
bool tyn__json_get_vec(jctx *c, const cJSON *obj, const char *key, int n, bool required, const float *def, range r, float *out);
/* a number or an RGB triple */
bool tyn__json_rgb_value(jctx *c, const cJSON *v, range r, float out[3]);
bool tyn__json_get_rgb(jctx *c, const cJSON *obj, const char *key, bool required, float def, range r, float out[3]);
bool tyn__json_get_array(jctx *c, const cJSON *obj, const char *key, const cJSON **out);

#endif
