/* libFuzzer target for the scene reader: any bytes in, a scene or a clean error out,
 * never a crash, a leak or undefined behaviour. Mesh files are not read (the fuzzer
 * would otherwise open arbitrary paths) and tessellations are capped lower. */
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "scene/internal.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    tyn__scene_files_allowed = false;
    tyn__scene_max_triangles = 200000;
    tyn_scene s;
    tyn_error err;
    if (tyn_scene_parse_json((const char *)data, size, "fuzz.json", &s, &err)) {
        tyn_light lights[64];
        tyn_medium m;
        if (s.num_lights <= 64) tyn_scene_at_time(&s, 0.5f * s.duration, lights, &m, NULL);
        tyn_scene_release(&s);
    } else if (!memchr(err.msg, '\0', sizeof err.msg)) {
        __builtin_trap(); /* the message must be a terminated string */
    }
    return 0;
}
