/* The GL tests' shared helpers (testutil_gl.h). */
#include "testutil_gl.h"

#include <stdio.h>
#include <stdlib.h>

static tyn_gl_headless *context;

int tyn_test_gl_setup(void **state)
{
    (void)state;
    tyn_error err;
    context = tyn_gl_headless_create(&err);
    if (!context) { fprintf(stderr, "GL test: %s\n", err.msg); return -1; }
    print_message("GL renderer: %s\n", tyn_gl_renderer_string());
    return 0;
}

int tyn_test_gl_teardown(void **state)
{
    (void)state;
    tyn_gl_headless_destroy(context);
    context = NULL;
    return 0;
}

void tyn_test_load_scene(const char *name, tyn_scene *out)
{
    char path[1024];
    snprintf(path, sizeof path, "%s/tests/scenes/%s.json", TYN_TEST_SOURCE_DIR, name);
    tyn_error err;
    FILE *probe = fopen(path, "r");
    if (probe) fclose(probe);
    if (!(probe ? tyn_scene_load(path, out, &err) : tyn_scene_builtin(name, out, &err))) fail_msg("%s", err.msg);
}

static void save(const char *label, const char *what, const tyn_image *img)
{
    const char *dir = getenv("TYN_TEST_OUT");
    char path[1024];
    snprintf(path, sizeof path, "%s/%s-%s", dir ? dir : ".", label, what);
    tyn_image_write(img, path, 1.0f, NULL);
}

bool tyn_test_expect_image(const char *label, const tyn_image *got, const tyn_image *ref, double max_rel_l1,
                           double max_over_5, tyn_image_metrics *out)
{
    tyn_image_metrics m;
    tyn_error err;
    if (!tyn_image_compare(got, ref, &m, &err)) fail_msg("%s: %s", label, err.msg);
    if (out) *out = m;
    print_message("%-34s %dx%d: rel L1 %.2e, over 5%% %.4f, p99 %.2e, max %.2e\n", label, got->width, got->height,
                  m.rel_l1, m.frac_over_5, m.p99_rel, m.max_abs);
    bool ok = m.nan_or_inf == 0 && (max_rel_l1 < 0 || m.rel_l1 <= max_rel_l1) &&
              (max_over_5 < 0 || m.frac_over_5 <= max_over_5);
    if (!ok) {
        save(label, "gl.pfm", got);
        save(label, "ref.pfm", ref);
        tyn_image e;
        if (tyn_image_error_map(got, ref, 0.05f, &e, NULL)) {
            save(label, "error.png", &e);
            tyn_image_release(&e);
        }
        print_message("%s: outside rel L1 %.2g / over 5%% %.2g; images in TYN_TEST_OUT\n", label, max_rel_l1, max_over_5);
    }
    return ok;
}
