/* Images: PFM round trip (standard layout), the error metrics of `tyndall compare`,
 * automatic exposure and its adaptation. */
#include "testutil.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "tyndall/image.h"

#include <stb_image.h>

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

/* a pixel of weight k counts as k copies of it, and a pixel of weight 0 (NaN here: a
 * sampled reference's unrendered pixel) is left out */
static void weighted_compare_counts_a_pixel_as_its_weight_in_copies(void **state)
{
    enum { N = 7 };
    const int weight[N] = {1, 3, 0, 2, 5, 0, 1};
    int copies = 0;
    for (int i = 0; i < N; i++) copies += weight[i];
    tyn_image a, b, ea, eb;
    assert_true(tyn_image_alloc(&a, N, 1, NULL) && tyn_image_alloc(&b, N, 1, NULL));
    assert_true(tyn_image_alloc(&ea, copies, 1, NULL) && tyn_image_alloc(&eb, copies, 1, NULL));
    float w[N];
    for (int i = 0, k = 0; i < N; i++) {
        w[i] = (float)weight[i];
        for (int c = 0; c < 3; c++) {
            b.data[3 * i + c] = weight[i] ? 0.5f + 0.3f * i + 0.1f * c : NAN;
            a.data[3 * i + c] = weight[i] ? b.data[3 * i + c] * (1 + 0.04f * (i - 3)) + 0.01f * c : 7;
        }
        for (int j = 0; j < weight[i]; j++, k++) {
            memcpy(ea.data + 3 * k, a.data + 3 * i, 3 * sizeof(float));
            memcpy(eb.data + 3 * k, b.data + 3 * i, 3 * sizeof(float));
        }
    }
    tyn_image_metrics mw, me;
    tyn_error err;
    assert_true(tyn_image_compare_weighted(&a, &b, w, &mw, &err));
    assert_true(tyn_image_compare(&ea, &eb, &me, &err));
    assert_int_equal(mw.nan_or_inf, 0);
    assert_true(mw.rel_l1 > 0.01);
    assert_float_equal(mw.rel_l1, me.rel_l1, 1e-12 + 1e-9 * me.rel_l1);
    assert_float_equal(mw.rmse, me.rmse, 1e-9 * me.rmse);
    assert_float_equal(mw.frac_over_5, me.frac_over_5, 1e-12);
    assert_true(mw.frac_over_5 > 0 && mw.frac_over_5 < 1);
    assert_float_equal(mw.max_abs, me.max_abs, 1e-7);
    /* NULL weights: the plain compare */
    tyn_image_metrics mn, mp;
    assert_true(tyn_image_compare_weighted(&ea, &eb, NULL, &mn, &err) && tyn_image_compare(&ea, &eb, &mp, &err));
    assert_memory_equal(&mn, &mp, sizeof mn);
    tyn_image_release(&a);
    tyn_image_release(&b);
    tyn_image_release(&ea);
    tyn_image_release(&eb);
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
    /* the one format an exposure changes */
    assert_true(tyn_image_format_is_png("a/b.png") && tyn_image_format_is_png("B.PNG"));
    assert_false(tyn_image_format_is_png("b.pfm") || tyn_image_format_is_png("png") || tyn_image_format_is_png(NULL));
    tyn_image_release(&a);
}

/* a light's glow in fog: a bright core falling off as 1/r^2 over a dark background, a
 * black corner and one NaN pixel, times s */
static void glow(tyn_image *img, float s)
{
    assert_true(tyn_image_alloc(img, 96, 64, NULL));
    for (int y = 0; y < 64; y++)
        for (int x = 0; x < 96; x++) {
            float dx = (float)x - 40, dy = (float)y - 30, r2 = dx * dx + dy * dy;
            float v = x < 8 && y < 8 ? 0.0f : 2e-3f + 5.0f / (1.0f + r2);
            float *p = img->data + 3 * (y * 96 + x);
            p[0] = s * v * 1.0f;
            p[1] = s * v * 0.9f;
            p[2] = s * v * 0.7f;
        }
    img->data[3 * (50 * 96 + 90)] = NAN;
}

static void auto_exposure_writes_the_same_png_for_radiance_times_1000(void **state)
{
    tyn_image a, b;
    glow(&a, 1.0f);
    glow(&b, 1000.0f);
    float ea = tyn_image_auto_exposure(&a, 0), eb = tyn_image_auto_exposure(&b, 0);
    assert_true(ea > 0 && eb > 0);
    assert_float_equal(ea / eb, 1000.0f, 1000.0f * 0.011f); /* 1/64 stop */
    tyn_error err;
    char pa[1024], pb[1024];
    snprintf(pa, sizeof pa, "%s", out_path("auto-x1.png"));
    snprintf(pb, sizeof pb, "%s", out_path("auto-x1000.png"));
    if (!tyn_image_write_png(&a, pa, ea, &err) || !tyn_image_write_png(&b, pb, eb, &err)) fail_msg("%s", err.msg);
    int w, h, c, w2, h2, c2;
    unsigned char *ia = stbi_load(pa, &w, &h, &c, 3), *ib = stbi_load(pb, &w2, &h2, &c2, 3);
    assert_non_null(ia);
    assert_non_null(ib);
    assert_true(w == w2 && h == h2);
    int worst = 0, mid = 0;
    for (int i = 0; i < 3 * w * h; i++) worst = abs(ia[i] - ib[i]) > worst ? abs(ia[i] - ib[i]) : worst;
    mid = ia[3 * (30 * 96 + 70) + 1];
    assert_true(worst <= 1); /* within one 8-bit level */
    assert_true(mid > 10 && mid < 250); /* and the image is neither black nor white there */
    stbi_image_free(ia);
    stbi_image_free(ib);
    tyn_image_release(&a);
    tyn_image_release(&b);
}

static void auto_exposure_maps_the_log_average_to_middle_grey(void **state)
{
    /* half the pixels at 0.01, half at 0.04 (log-average 0.02), none clip: 0.18 / 0.02 = 9 */
    tyn_image a;
    assert_true(tyn_image_alloc(&a, 10, 10, NULL));
    for (int i = 0; i < 100; i++)
        for (int c = 0; c < 3; c++) a.data[3 * i + c] = i % 2 ? 0.04f : 0.01f;
    assert_float_equal(tyn_image_auto_exposure(&a, 0), 9.0f, 9.0f * 1e-5f);
    assert_float_equal(tyn_image_auto_exposure(&a, 0.36f), 18.0f, 18.0f * 1e-5f);
    /* all black, or not finite: 1 */
    memset(a.data, 0, sizeof(float) * 300);
    assert_float_equal(tyn_image_auto_exposure(&a, 0), 1.0f, 0.0f);
    for (int i = 0; i < 300; i++) a.data[i] = INFINITY;
    assert_float_equal(tyn_image_auto_exposure(&a, 0), 1.0f, 0.0f);
    tyn_image_release(&a);
}

static void auto_exposure_keeps_the_brightest_percent_from_clipping(void **state)
{
    /* 95 % of the pixels at 0.01, 5 % at 10: the log-average (0.0141) would put the
     * bright ones at 128x white; the exposure holds the top 1 % at white instead */
    tyn_image a;
    assert_true(tyn_image_alloc(&a, 20, 10, NULL));
    for (int i = 0; i < 200; i++)
        for (int c = 0; c < 3; c++) a.data[3 * i + c] = i % 20 == 0 ? 10.0f : 0.01f;
    float e = tyn_image_auto_exposure(&a, 0);
    assert_true(e <= 0.1f && e >= 0.1f * 0.989f);
    tyn_image_release(&a);
}

static void adaptation_moves_toward_the_target_in_stops(void **state)
{
    assert_float_equal(tyn_exposure_adapt(0, 4.0f, 0.1f), 4.0f, 0.0f);          /* none yet: jump */
    assert_float_equal(tyn_exposure_adapt(1.0f, 4.0f, 0.0f), 1.0f, 1e-6f);       /* no time: stay */
    /* one time constant: 1 - 1/e of the two stops */
    float e = tyn_exposure_adapt(1.0f, 4.0f, TYN_EXPOSURE_ADAPT_S);
    assert_float_equal(log2f(e), 2.0f * (1.0f - expf(-1.0f)), 1e-5f);
    assert_float_equal(tyn_exposure_adapt(1.0f, 4.0f, 100.0f), 4.0f, 1e-4f);     /* long after: there */
    assert_float_equal(tyn_exposure_adapt(2.0f, NAN, 0.1f), 2.0f, 0.0f);          /* a bad target: stay */
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(pfm_round_trips_with_rows_bottom_to_top),
        cmocka_unit_test(bad_pfm_files_are_refused),
        cmocka_unit_test(compare_metrics_follow_their_definitions),
        cmocka_unit_test(weighted_compare_counts_a_pixel_as_its_weight_in_copies),
        cmocka_unit_test(writers_choose_the_format_by_extension),
        cmocka_unit_test(auto_exposure_writes_the_same_png_for_radiance_times_1000),
        cmocka_unit_test(auto_exposure_maps_the_log_average_to_middle_grey),
        cmocka_unit_test(auto_exposure_keeps_the_brightest_percent_from_clipping),
        cmocka_unit_test(adaptation_moves_toward_the_target_in_stops),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
