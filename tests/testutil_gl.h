/* What the GL tests share: the headless context, test scenes by name, and comparing an
 * image with its reference, writing both and an error map when it fails. */
#ifndef TYN_TESTUTIL_GL_H
#define TYN_TESTUTIL_GL_H

#include "testutil.h"
#include "tyndall/gl.h"

/* cmocka group setup and teardown: a headless GL context (prints GL_RENDERER) */
int tyn_test_gl_setup(void **state);
int tyn_test_gl_teardown(void **state);
/* tests/scenes/NAME.json, else the built-in scene NAME; fails the test if neither loads */
void tyn_test_load_scene(const char *name, tyn_scene *out);
/* got against ref: prints the metrics under label; true if no value is NaN or infinite,
 * the relative L1 is at most max_rel_l1 and at most max_over_5 of the pixels are over
 * 5 % (a negative limit: not checked). Otherwise writes LABEL-gl.pfm, LABEL-ref.pfm and
 * LABEL-error.png into TYN_TEST_OUT (or .) and returns false. m: the metrics, or NULL. */
bool tyn_test_expect_image(const char *label, const tyn_image *got, const tyn_image *ref, double max_rel_l1,
                           double max_over_5, tyn_image_metrics *m);

#endif
