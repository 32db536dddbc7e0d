/* Images: PFM round trip (standard layout), the error metrics of `tyndall compare`. */
#include "testutil.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "tyndall/image.h"

static const char *out_path(const char *name)
{
    static char buf[1024];
    const char *dir = getenv("TYN_TEST_OUT");
    snprintf(buf, sizeof buf, "%s/%s", dir ? dir : ".", name);
    return buf;
}

static void pfm_round_trips_with_rows_bottom_to_top(void **state)
{
    tyn_image a, b;
    assert_true(tyn_image_alloc(&a, 3, 2, NULL));
    for (int i = 0; i < 18; i++) a.data[i] = (float)i * 0.5f - 2.0f;
    const char *p = out_path("roundtrip.pfm");
    tyn_error err;
    if (!tyn_image_write_pfm(&a, p, &err)) fail_msg("%s", err.msg);
    assert_true(tyn_image_read_pfm(p, &b, &err));
    assert_int_equal(b.width, 3);
    assert_int_equal(b.height, 2);
    assert_memory_equal(a.data, b.data, sizeof(float) * 18);
    /* on disk: header, then the bottom row (y = 1) first */
    FILE *f = fopen(p, "rb");
    char hdr[64];
    assert_non_null(fgets(hdr, sizeof hdr, f));
    assert_string_equal(hdr, "PF\n");
    assert_non_null(fgets(hdr, sizeof hdr, f));
    assert_non_null(fgets(hdr, sizeof hdr, f));
    assert_string_equal(hdr, "-1.0\n");
    float first;
    assert_int_equal(fread(&first, sizeof first, 1, f), 1);
    fclose(f);
    assert_true(first == a.data[9]);
    tyn_image_release(&a);
    tyn_image_release(&b);
}

static void bad_pfm_files_are_refused(void **state)
{
    const char *p = out_path("bad.pfm");
    FILE *f = fopen(p, "wb");
    fputs("PF\n4 4\n-1.0\n", f);
    fwrite("abc", 1, 3, f); /* truncated */
    fclose(f);
    tyn_image img;
    tyn_error err;
    assert_false(tyn_image_read_pfm(p, &img, &err));
    assert_non_null(strstr(err.msg, "truncated"));
    f = fopen(p, "wb");
    fputs("P6\n4 4\n255\n", f);
    fclose(f);
    assert_false(tyn_image_read_pfm(p, &img, &err));
    assert_non_null(strstr(err.msg, "not a PFM file"));
}

static void compare_metrics_follow_their_definitions(void **state)
{
    tyn_image a, b;
    assert_true(tyn_image_alloc(&a, 10, 10, NULL));
    assert_true(tyn_image_alloc(&b, 10, 10, NULL));
    for (int i = 0; i < 300; i++) b.data[i] = a.data[i] = 1.0f;
    for (int c = 0; c < 3; c++) a.data[3 * 7 + c] = 1.3f; /* one pixel 30% off */
    a.data[3 * 8] = 1.02f;                                /* one channel 2% off */
    tyn_image_metrics m;
    assert_true(tyn_image_compare(&a, &b, &m, NULL));
    assert_true(fabs(m.rel_l1 - (0.9 + 0.02) / 300.0) < 1e-6);
    assert_true(fabs(m.frac_over_5 - 0.01) < 1e-12);
    assert_true(fabs(m.max_abs - 0.3) < 1e-6);
    assert_true(fabs(m.rmse - sqrt((3 * 0.09 + 0.0004) / 300.0)) < 1e-6);
    assert_true(m.p99_rel < 0.01); /* 98 exact pixels, one at 0.67%, one at 30% */
    tyn_image e;
    assert_true(tyn_image_error_map(&a, &b, 0.05f, &e, NULL));
    assert_true(e.data[3 * 7] > 0.9f && e.data[3 * 0] < 0.1f);
    tyn_image_release(&e);
    tyn_image c;
    assert_true(tyn_image_alloc(&c, 5, 10, NULL));
    tyn_error err;
    assert_false(tyn_image_compare(&a, &c, &m, &err));
    assert_non_null(strstr(err.msg, "differ in size"));
    tyn_image_release(&a);
    tyn_image_release(&b);
    tyn_image_release(&c);
}

static void writers_choose_the_format_by_extension(void **state)
{
    tyn_image a;
    assert_true(tyn_image_alloc(&a, 4, 4, NULL));
    for (int i = 0; i < 48; i++) a.data[i] = 0.25f;
    tyn_error err;
    assert_true(tyn_image_write(&a, out_path("w.png"), 1.0f, &err));
    assert_true(tyn_image_write(&a, out_path("w.hdr"), 1.0f, &err));
    assert_true(tyn_image_write(&a, out_path("w.pfm"), 1.0f, &err));
    assert_false(tyn_image_write(&a, out_path("w.bmp"), 1.0f, &err));
    assert_non_null(strstr(err.msg, "unknown image format"));
    FILE *f = fopen(out_path("w.hdr"), "rb");
    char magic[11] = {0};
    assert_int_equal(fread(magic, 1, 10, f), 10);
    fclose(f);
    assert_memory_equal(magic, "#?RADIANCE", 10);
    tyn_image_release(&a);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(pfm_round_trips_with_rows_bottom_to_top),
        cmocka_unit_test(bad_pfm_files_are_refused),
        cmocka_unit_test(compare_metrics_follow_their_definitions),
        cmocka_unit_test(writers_choose_the_format_by_extension),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
