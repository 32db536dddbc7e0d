/* libFuzzer target for the mesh-file path (glTF, GLB, OBJ through assimp): any bytes in,
 * a scene or a clean error out, never a crash, a leak or undefined behaviour. The first
 * byte picks the file's extension (g: .gltf, b: .glb, anything else: .obj); the rest is
 * written to a file in a private folder and opened with tyn_scene_load, as a user's
 * `tyndall render model.glb` would. The seed corpus is made by `make fuzz` from the
 * repository's and assimp-testmodels' small glTF and OBJ files. */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "tyndall/scene.h"

int LLVMFuzzerInitialize(int *argc, char ***argv);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static char dir[64];

int LLVMFuzzerInitialize(int *argc, char ***argv)
{
    (void)argc;
    (void)argv;
    snprintf(dir, sizeof dir, "/tmp/tyn-fuzz-mesh-XXXXXX");
    if (!mkdtemp(dir)) {
        perror("fuzz_mesh: mkdtemp");
        abort();
    }
    return 0;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size < 1) return 0;
    const char *ext = data[0] == 'g' ? "gltf" : data[0] == 'b' ? "glb" : "obj";
    char path[128];
    snprintf(path, sizeof path, "%s/in.%s", dir, ext);
    FILE *f = fopen(path, "wb");
    if (!f) abort();
    if (size > 1 && fwrite(data + 1, 1, size - 1, f) != size - 1) abort();
    if (fclose(f) != 0) abort();
    tyn_scene s;
    tyn_error err;
    if (tyn_scene_load(path, &s, &err)) {
        tyn_light lights[64];
        tyn_medium m;
        if (s.num_lights <= 64) tyn_scene_at_time(&s, 0.0f, lights, &m, NULL);
        tyn_scene_release(&s);
    } else if (!memchr(err.msg, '\0', sizeof err.msg)) {
        __builtin_trap(); /* the message must be a terminated string */
    }
    unlink(path);
    return 0;
}
