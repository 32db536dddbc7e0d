/* Claim: tyn_cone_intervals gives exactly the parts of a ray segment inside a spot's cone
 * (its forward nappe, closed): against membership tested point by point on 2000 random
 * rays and cones and on the degenerate cases (through the apex, along the axis, along a
 * generator, from inside, a 90 degree cone); and tyn_spot_falloff is KHR_lights_punctual's
 * s^2, 1 inside the inner cone, 0 outside the outer one, continuous between; and the
 * spot ISS factor table is its definition, integrated independently around the receiver. */
#include "testutil.h"

#include <math.h>
#include <stdlib.h>

#include "tyndall/model.h"

static bool inside(const double o[3], const double u[3], const double apex[3], const double axis[3], double c, double x)
{
    double w[3], wl = 0, wa = 0;
    for (int i = 0; i < 3; i++) {
        w[i] = o[i] + x * u[i] - apex[i];
        wl += w[i] * w[i];
        wa += w[i] * axis[i];
    }
    return wa >= c * sqrt(wl);
}

static void unit(tyn_rng *g, double v[3])
{
    double l;
    do {
        l = 0;
        for (int i = 0; i < 3; i++) { v[i] = tyn_rng_range(g, -1, 1); l += v[i] * v[i]; }
    } while (l < 1e-4 || l > 1);
    for (int i = 0; i < 3; i++) v[i] /= sqrt(l);
}

/* every sample's membership agrees with the intervals, but within tol of an end */
static int check_case(const double o[3], const double u[3], const double apex[3], const double axis[3], double c,
                      double x0, double x1, const char *what)
{
    double iv[4];
    int n = tyn_cone_intervals(o, u, apex, axis, c, x0, x1, iv);
    assert_true(n >= 0 && n <= 2);
    for (int k = 0; k < n; k++) {
        assert_true(iv[2 * k] >= x0 && iv[2 * k + 1] <= x1 && iv[2 * k] < iv[2 * k + 1]);
        if (k) assert_true(iv[2 * k] > iv[2 * k - 1]);
    }
    double end = isinf(x1) ? x0 + 60 : x1, tol = 1e-6 * (1 + fabs(end));
    int bad = 0;
    for (int i = 0; i <= 4000; i++) {
        double x = x0 + (end - x0) * i / 4000.0;
        bool in_iv = false, near_end = false;
        for (int k = 0; k < n; k++) {
            in_iv |= x >= iv[2 * k] && x <= iv[2 * k + 1];
            near_end |= fabs(x - iv[2 * k]) < tol || fabs(x - iv[2 * k + 1]) < tol;
        }
        if (in_iv != inside(o, u, apex, axis, c, x) && !near_end) {
            if (!bad) print_message("  %s: x = %.9g inside %d, intervals %d\n", what, x, inside(o, u, apex, axis, c, x), n);
            bad++;
        }
    }
    return bad;
}

static void cone_intervals_are_the_cone(void **state)
{
    tyn_rng g = {0x5b07u};
    int bad = 0, nonempty = 0;
    for (int r = 0; r < 2000; r++) {
        double o[3], u[3], apex[3], axis[3];
        for (int i = 0; i < 3; i++) { o[i] = tyn_rng_range(&g, -5, 5); apex[i] = tyn_rng_range(&g, -5, 5); }
        unit(&g, u);
        unit(&g, axis);
        if (r % 5 == 0) /* aim the ray near the apex */
            for (int i = 0; i < 3; i++) u[i] = apex[i] - o[i] + tyn_rng_range(&g, -0.3, 0.3);
        double l = sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
        for (int i = 0; i < 3; i++) u[i] /= l;
        double half = r % 97 == 0 ? 90.0 : tyn_rng_range(&g, 1, 89);
        double c = cos(half * M_PI / 180), x0 = tyn_rng_range(&g, 0, 2);
        double x1 = r % 3 == 0 ? INFINITY : x0 + tyn_rng_range(&g, 0.01, 30);
        double iv[4];
        nonempty += tyn_cone_intervals(o, u, apex, axis, c, x0, x1, iv) > 0;
        bad += check_case(o, u, apex, axis, c, x0, x1, "random") > 0;
    }
    print_message("2000 random rays: %d cross their cone, %d disagree\n", nonempty, bad);
    assert_true(nonempty > 400);
    assert_int_equal(bad, 0);

    const double apex[3] = {0, 3, 0}, down[3] = {0, -1, 0}, c25 = cos(25 * M_PI / 180);
    double iv[4];
    /* along the axis from above the apex: inside from the apex on */
    const double o1[3] = {0, 5, 0};
    assert_int_equal(tyn_cone_intervals(o1, down, apex, down, c25, 0, INFINITY, iv), 1);
    assert_true(fabs(iv[0] - 2) < 1e-9 && isinf(iv[1]));
    assert_int_equal(check_case(o1, down, apex, down, c25, 0, INFINITY, "axis"), 0);
    /* from inside, outwards across the side */
    const double o2[3] = {0, 1, 0}, side[3] = {1, 0, 0};
    assert_int_equal(tyn_cone_intervals(o2, side, apex, down, c25, 0, INFINITY, iv), 1);
    assert_true(iv[0] == 0 && fabs(iv[1] - 2 * tan(25 * M_PI / 180)) < 1e-9);
    /* along a generator, just inside: the linear case */
    double gdir[3] = {sin(25 * M_PI / 180), -cos(25 * M_PI / 180), 0};
    const double o3[3] = {-0.01, 3, 0};
    assert_int_equal(check_case(o3, gdir, apex, down, c25, 0, 20, "generator"), 0);
    assert_int_equal(tyn_cone_intervals(o3, gdir, apex, down, c25, 0, 20, iv), 1);
    /* the mirror nappe is not the cone: a ray through the space above the apex */
    const double o4[3] = {-3, 5, 0};
    assert_int_equal(tyn_cone_intervals(o4, side, apex, down, c25, 0, INFINITY, iv), 0);
    /* a 90 degree cone is the half-space below the apex */
    const double o5[3] = {0, 5, 0.5}, slant[3] = {0, -0.6, 0.8};
    assert_int_equal(tyn_cone_intervals(o5, slant, apex, down, 0.0, 0, 10, iv), 1);
    assert_true(fabs(iv[0] - 2 / 0.6) < 1e-9 && iv[1] == 10);
    /* an empty segment */
    assert_int_equal(tyn_cone_intervals(o1, down, apex, down, c25, 3, 3, iv), 0);
}

static void the_falloff_is_khr_lights_punctual(void **state)
{
    double ci = cos(10 * M_PI / 180), co = cos(25 * M_PI / 180);
    assert_true(tyn_spot_falloff(1.0, ci, co) == 1.0);
    assert_true(tyn_spot_falloff(ci, ci, co) == 1.0);
    assert_true(tyn_spot_falloff(co, ci, co) == 0.0);
    assert_true(tyn_spot_falloff(cos(40 * M_PI / 180), ci, co) == 0.0);
    double c = cos(17.5 * M_PI / 180), s = (c - co) / (ci - co);
    assert_true(fabs(tyn_spot_falloff(c, ci, co) - s * s) < 1e-15);
    /* continuous: no step larger than the slope allows across the shell */
    double prev = tyn_spot_falloff(cos(30 * M_PI / 180), ci, co);
    for (int i = 1; i <= 3000; i++) {
        double a = (30 - 30.0 * i / 3000) * M_PI / 180, v = tyn_spot_falloff(cos(a), ci, co);
        assert_true(v >= prev - 1e-15 && v - prev < 0.01);
        prev = v;
    }
    /* inner = 0 (the falloff over the whole cone), inner close to outer, equal cones */
    assert_true(tyn_spot_falloff(1.0, 1.0, co) == 1.0);
    assert_true(tyn_spot_falloff(cos(12.5 * M_PI / 180), 1.0, co) > 0.0);
    double near = cos(24.999 * M_PI / 180);
    assert_true(tyn_spot_falloff(cos(24.9995 * M_PI / 180), near, co) > 0.2);
    assert_true(tyn_spot_falloff(co, co, co) == 1.0 && tyn_spot_falloff(co - 1e-9, co, co) == 0.0);
}

/* F by its definition around the receiving point P (the table integrates around the
 * light): the light at the origin, its axis z, P at distance 1 and angle chi from it, the
 * normal at nu from the direction to the light and at azimuth dphi from the axis around
 * the line from the light to P; directions w from P in (psi from the direction to the
 * light, phi), each in-scattering ray in the angle th between it and the light (dx / r^2 =
 * dth / h, h = sin psi cancelling the solid angle's), the lobe max(0, cos)^r around the
 * normal (r = 1: Lambert) or the mirror direction (a Phong lobe), midpoint rules. */
static double factor_by_definition(const tyn_phase *ph, double ci, double co, double chi, double mu, double nu,
                                   double dphi, double r)
{
    enum { NPSI = 192, NPHI = 128, NTH = 256 };
    double P[3] = {sin(chi), 0, cos(chi)}, nn[3] = {-P[0], -P[1], -P[2]};
    double e1[3] = {-cos(chi), 0, sin(chi)}, e2[3] = {0, 1, 0}; /* e1: the axis' side */
    double n[3];
    for (int k = 0; k < 3; k++) n[k] = cos(nu) * nn[k] + sin(nu) * (cos(dphi) * e1[k] + sin(dphi) * e2[k]);
    double num = 0, den = 0;
    for (int i = 0; i < NPSI; i++) {
        double psi = (i + 0.5) * (M_PI / NPSI), t = cos(psi), h = sin(psi);
        for (int j = 0; j < NPHI; j++) {
            double phi = (j + 0.5) * (2 * M_PI / NPHI), w[3], cn = 0;
            for (int k = 0; k < 3; k++) {
                w[k] = t * nn[k] + h * (cos(phi) * e1[k] + sin(phi) * e2[k]);
                cn += w[k] * n[k];
            }
            if (!(cn > 0)) continue;
            double lobe = r == 1 ? cn : pow(cn, r), dth = (M_PI - psi) / NTH;
            for (int q = 0; q < NTH; q++) {
                double th = psi + (q + 0.5) * dth, x = t - h / tan(th), Q[3], ql = 0;
                for (int k = 0; k < 3; k++) { Q[k] = P[k] + x * w[k]; ql += Q[k] * Q[k]; }
                double f = dth * lobe * tyn_phase_eval(ph, th) * exp(-mu * (t + h * tan(0.5 * th) - 1));
                num += f * tyn_spot_falloff(Q[2] / sqrt(ql), ci, co);
                den += f;
            }
        }
    }
    return num / den;
}

/* a Henyey-Greenstein phase function of asymmetry g and its tables */
static void hg_tables(double g, tyn_phase *ph, tyn_gamma_table *tab)
{
    tyn_error err;
    tyn_phase_desc d = {.type = TYN_PHASE_HENYEY_GREENSTEIN, .g = g};
    if (!tyn_phase_init(&d, ph, &err)) fail_msg("%s", err.msg);
    if (!tyn_gamma_build(ph, tab, &err)) fail_msg("%s", err.msg);
}

/* the table against its definition for normals facing the light, tilted towards the
 * axis, away from it and across it, and turned from the light, inside the inner cone, in
 * the shell, at the outer edge and outside, near the light and a few mean free paths off;
 * then Phong lobes around the mirror direction: r = 8 (a bin of the GL renderer's) and
 * r = 12 between the bins 8 and 16, linear in log2 r as light.frag reads them (within
 * 2e-3 of F on the bins, 5e-3 between them) */
static void the_spot_iss_factor_is_its_definition(void **state)
{
    (void)state;
    tyn_phase ph;
    tyn_gamma_table tab;
    hg_tables(0.4, &ph, &tab);
    tyn_spot_iss_basis basis[3];
    const float exps[3] = {1.0f, 8.0f, 16.0f};
    tyn_spot_iss_table *t[3];
    double ci = cos(10 * M_PI / 180), co = cos(30 * M_PI / 180);
    for (int e = 0; e < 3; e++) {
        tyn_spot_iss_basis_build(&tab, exps[e], &basis[e]);
        t[e] = malloc(sizeof *t[e]);
        tyn_spot_iss_build(&basis[e], ci, co, t[e]);
    }
    const double cases[][5] = {/* chi, mu, nu, dphi, r */
                               {0.0, 0.0, 0.0, 0.0, 1},   {0.3, 0.45, 0.0, 0.0, 1},  {0.5236, 3.0, 0.0, 0.0, 1},
                               {0.9, 0.45, 0.0, 0.0, 1},  {2.0, 3.0, 0.0, 0.0, 1},   {0.3, 0.45, 1.2, 0.0, 1},
                               {0.3, 0.45, 1.2, M_PI, 1}, {0.5236, 0.45, 1.0, 1.3, 1}, {0.9, 0.45, 1.4, 0.0, 1},
                               {0.9, 3.0, 0.8, 2.5, 1},   {0.6, 0.02, 2.4, 0.7, 1},  {1.3, 0.45, 0.6, 0.0, 1},
                               {0.0, 0.45, 1.0, 0.0, 1},  {0.3, 0.5, 2.0, 0.3, 8},   {0.5, 0.6, 2.4, 2.8, 8},
                               {0.45, 0.6, 1.2, 0.0, 8},  {0.3, 0.5, 2.0, 0.3, 12},  {0.5, 0.6, 2.4, 2.8, 12},
                               {0.6, 1.5, 0.9, 1.0, 12}};
    double worst = 0, between = 0;
    for (size_t a = 0; a < sizeof cases / sizeof *cases; a++) {
        const double *c = cases[a];
        double want = factor_by_definition(&ph, ci, co, c[0], c[1], c[2], c[3], c[4]), got;
        float args[4] = {(float)c[0], (float)c[1], (float)c[2], (float)cos(c[3])};
        if (c[4] == 1) got = tyn_spot_iss_factor(t[0], args[0], args[1], args[2], args[3]);
        else if (c[4] == 8) got = tyn_spot_iss_factor(t[1], args[0], args[1], args[2], args[3]);
        else {
            double w = log2(c[4]) - 3;
            got = (1 - w) * tyn_spot_iss_factor(t[1], args[0], args[1], args[2], args[3]) +
                  w * tyn_spot_iss_factor(t[2], args[0], args[1], args[2], args[3]);
        }
        if (c[4] == 12) between = fmax(between, fabs(got - want));
        else worst = fmax(worst, fabs(got - want));
        print_message("  r %g chi %.4f mu %.2f nu %.2f dphi %.2f: table %.6f definition %.6f\n", c[4], c[0], c[1], c[2],
                      c[3], got, want);
    }
    print_message("spot ISS factor: largest difference from its definition %.2e on the bins, %.2e between them\n",
                  worst, between);
    assert_true(worst < 2e-3);
    assert_true(between < 5e-3);
    for (int e = 0; e < 3; e++) {
        free(t[e]);
        tyn_spot_iss_basis_release(&basis[e]);
    }
    tyn_gamma_release(&tab);
    tyn_phase_release(&ph);
}

/* T(mu, chi) straight from its definition: the sphere of directions w on a uniform grid
 * in (polar angle from the normal, azimuth), the exact phase function at w's angle to the
 * sun, the slab's backward-ray integral in closed form, its own Lambert cosine */
static double sun_table_by_definition(const tyn_phase *ph, double chi, double mu)
{
    enum { NT = 1200, NF = 600 };
    double sun[3] = {sin(chi), 0, cos(chi)}, s = 0; /* the normal along z */
    for (int i = 0; i < NT; i++) {
        double th = (i + 0.5) * (M_PI / 2) / NT, st = sin(th), ct = cos(th);
        for (int j = 0; j < NF; j++) {
            double f = (j + 0.5) * 2 * M_PI / NF, w[3] = {st * cos(f), st * sin(f), ct};
            double c = w[0] * sun[0] + w[1] * sun[1] + w[2] * sun[2];
            c = fmax(-1.0, fmin(1.0, c));
            s += tyn_phase_eval(ph, acos(c)) * tyn_sun_slab_g(mu, c) * ct / M_PI * st;
        }
    }
    return s * (M_PI / 2 / NT) * (2 * M_PI / NF);
}

/* the slab's integral G against a direct quadrature along the backward ray, and the
 * table T against its definition on and between its nodes, for a peaked phase function */
static void the_sun_iss_table_is_its_definition(void **state)
{
    (void)state;
    const double cs[] = {-0.7, 0.0, 0.3, 0.999999, 1.0}, ms[] = {0.0, 0.02, 1.5, 12.0};
    for (size_t a = 0; a < 5; a++)
        for (size_t b = 0; b < 4; b++) {
            /* G = k e^{k l} int_0^{s_max} e^{-k s} e^{-k (l - s c)} ds, k = 1, l = mu */
            double c = cs[a], mu = ms[b], smax = c > 0 ? mu / c : 60.0, n = 200000, q = 0;
            for (int i = 0; i < n; i++) q += exp(-(i + 0.5) * smax / n * (1 - c)) * smax / n;
            double g = tyn_sun_slab_g(mu, c);
            if (fabs(g - q) > 1e-6 * fmax(1.0, q)) fail_msg("G(%g, %g) = %.9g, quadrature %.9g", mu, c, g, q);
        }
    tyn_phase ph;
    tyn_gamma_table tab;
    hg_tables(0.7, &ph, &tab);
    tyn_sun_iss_table *t = malloc(sizeof *t);
    tyn_sun_iss_build(&tab, t);
    const double chis[] = {0.0, 0.4, 1.2, 1.6, 2.5}, mus[] = {0.0, 0.3, 2.0, 9.0};
    double worst = 0;
    for (size_t a = 0; a < sizeof chis / sizeof *chis; a++)
        for (size_t b = 0; b < sizeof mus / sizeof *mus; b++) {
            double want = sun_table_by_definition(&ph, chis[a], mus[b]);
            double got = tyn_sun_iss_value(t, (float)chis[a], (float)mus[b]);
            double e = fabs(got - want) / fmax(want, 1e-3);
            worst = fmax(worst, e);
            if (e > 5e-3) print_message("  chi %.4f mu %.2f: table %.6f definition %.6f\n", chis[a], mus[b], got, want);
        }
    print_message("sun ISS table: largest difference from its definition %.2e (relative)\n", worst);
    assert_true(worst < 5e-3);
    free(t);
    tyn_gamma_release(&tab);
    tyn_phase_release(&ph);
}

/* where the ray p + x u (x >= 0) is inside the medium's box: [*lo, *hi], empty if !(hi > lo) */
static void box_span(const tyn_medium *m, const double p[3], const double u[3], double *lo, double *hi)
{
    *lo = 0;
    *hi = INFINITY;
    for (int k = 0; k < 3; k++)
        if (u[k] != 0) {
            double x0 = (m->bounds_min[k] - p[k]) / u[k], x1 = (m->bounds_max[k] - p[k]) / u[k];
            *lo = fmax(*lo, fmin(x0, x1));
            *hi = fmin(*hi, fmax(x0, x1));
        }
}

/* The sun's unoccluded ISS per unit sigma_s E at p (normal n) straight from its definition:
 * the hemisphere on a fine grid, the exact phase function, the box's closed form along
 * every backward ray (tyn_sun_stretch) */
static double sun_iss_by_definition(const tyn_medium *m, const tyn_phase *ph, const double w[3], const double p[3],
                                    const double n[3])
{
    enum { NT = 400, NF = 400 };
    double t[3], b[3], a[3] = {fabs(n[0]) < 0.9 ? 1.0 : 0.0, fabs(n[0]) < 0.9 ? 0.0 : 1.0, 0}, s = 0;
    t[0] = n[1] * a[2] - n[2] * a[1]; t[1] = n[2] * a[0] - n[0] * a[2]; t[2] = n[0] * a[1] - n[1] * a[0];
    double l = sqrt(t[0] * t[0] + t[1] * t[1] + t[2] * t[2]);
    for (int i = 0; i < 3; i++) t[i] /= l;
    b[0] = n[1] * t[2] - n[2] * t[1]; b[1] = n[2] * t[0] - n[0] * t[2]; b[2] = n[0] * t[1] - n[1] * t[0];
    for (int i = 0; i < NT; i++) {
        double th = (i + 0.5) * (M_PI / 2) / NT, st = sin(th), ct = cos(th);
        for (int j = 0; j < NF; j++) {
            double f = (j + 0.5) * 2 * M_PI / NF, u[3], lo, hi;
            for (int k = 0; k < 3; k++) u[k] = st * cos(f) * t[k] + st * sin(f) * b[k] + ct * n[k];
            box_span(m, p, u, &lo, &hi);
            if (!(hi > lo)) continue;
            double c = fmax(-1.0, fmin(1.0, u[0] * w[0] + u[1] * w[1] + u[2] * w[2]));
            s += tyn_phase_eval(ph, acos(c)) * tyn_sun_stretch(m, p, u, w, m->extinction[0], lo, lo, hi) * ct / M_PI * st;
        }
    }
    return s * (M_PI / 2 / NT) * (2 * M_PI / NF);
}

/* the slab's table plus the box's correction grid (what light.frag computes) against the
 * definition, in a room-sized box with the sun entering through its top and a side: on
 * the floor, the ceiling, the walls (axis normals: within 1.5e-2) and with tilted normals
 * (the grid's faces combined as model.h says) mid-room and half a metre from the walls
 * (within 2.5e-2; the axes blended by n_a^2 gave 3.8e-2 mid-room) and on the floor and
 * under the ceiling (within 0.15: measured 1.1e-1 on the floor facing from the sun, 4.5e-2
 * under the ceiling; by n_a^2 3.9e-3 and 2.0e-1) */
static void the_sun_iss_is_its_definition_in_a_box(void **state)
{
    (void)state;
    tyn_phase ph;
    tyn_gamma_table tab;
    hg_tables(0.6, &ph, &tab);
    tyn_medium m = {.extinction = {0.15, 0.15, 0.15}, .albedo = {0.95, 0.95, 0.95}, .bounded = true,
                    .bounds_min = {-3, 0, -3}, .bounds_max = {3, 3, 3}};
    double w[3] = {1, 0.6, -0.15}, lw = sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
    for (int i = 0; i < 3; i++) w[i] /= lw;
    tyn_sun_iss_table *t = malloc(sizeof *t);
    tyn_sun_iss_build(&tab, t);
    tyn_iss_grid g = {.data = NULL};
    tyn_sun_iss_grid_build(&m, w, &tab, &g);
    const double pts[][6] = {{0.3, 0, 0.7, 0, 1, 0},   {-2.2, 0, -1.4, 0, 1, 0}, {0.5, 3, -0.2, 0, -1, 0},
                             {-2.7, 3, 2.5, 0, -1, 0}, {3, 1.7, 0.4, -1, 0, 0},  {-3, 1.2, 0.9, 1, 0, 0},
                             {0.1, 1.3, -3, 0, 0, 1},  {0.2, 1.5, 0.3, 0.6, 0.8, 0}, {-2.5, 0.5, 2.4, 0.577, 0.577, -0.577},
                             {2.6, 0.2, -2.5, -0.3, 0.9, 0.316}, {0, 0.01, 0, 0.5, 0.866, 0},
                             {0, 0.01, 1, -0.5, 0.866, 0}, {-1, 2.9, -1, 0.2, -0.9, 0.387}};
    double worst = 0, tilted = 0, tilted_face = 0;
    for (size_t i = 0; i < sizeof pts / sizeof *pts; i++) {
        const double *p = pts[i], *n = pts[i] + 3;
        double want = sun_iss_by_definition(&m, &ph, w, p, n), got[3];
        tyn_sun_iss_at(t, &g, &m, w, p, n, got);
        double e = fabs(got[0] - want) / want;
        bool axis = fabs(n[0]) == 1 || fabs(n[1]) == 1 || fabs(n[2]) == 1, at_face = p[1] < 0.1 || p[1] > 2.8;
        if (axis) worst = fmax(worst, e);
        else if (at_face) tilted_face = fmax(tilted_face, e);
        else tilted = fmax(tilted, e);
        print_message("  p (%.1f %.1f %.1f) n (%.1f %.1f %.1f): table + grid %.6f, definition %.6f (%.2e)\n", p[0], p[1],
                      p[2], n[0], n[1], n[2], got[0], want, e);
    }
    print_message("sun ISS in a box: largest difference from its definition %.2e (relative) with axis normals, "
                  "%.2e tilted, %.2e tilted at the floor and the ceiling\n", worst, tilted, tilted_face);
    tyn_iss_grid_release(&g);
    free(t);
    tyn_gamma_release(&tab);
    tyn_phase_release(&ph);
    assert_true(worst < 1.5e-2);
    assert_true(tilted < 2.5e-2);
    assert_true(tilted_face < 0.15);
}

/* the same at the box's extremes, within 1 % of the definition: the middle of a haze box
 * 100 km wide and 50 km tall (k 1e-4), where three sunlit faces are equally near (the
 * grid scaled by the nearest face's term alone was 7 % low there: a kink at the nodes'
 * midpoint); a box of 1 cm in the same haze (the slab's term unweighted, 1/k, had to be
 * cancelled by the grid to 1e-11: GL put 1500 times the glow into the shade); and the
 * floor of a 100 m box of k 1, 20 to 90 mean free paths from the sunlit faces (one scale
 * for the faces' sum: 0.8 to 1.45 of the definition, the faces' parts decaying with
 * different factors) */
static void the_sun_iss_is_its_definition_in_vast_tiny_and_dense_boxes(void **state)
{
    (void)state;
    tyn_phase ph;
    tyn_gamma_table tab;
    hg_tables(0.6, &ph, &tab);
    double w[3] = {0.5, 0.7, 0.3}, lw = sqrt(0.83);
    for (int i = 0; i < 3; i++) w[i] /= lw;
    tyn_sun_iss_table *t = malloc(sizeof *t);
    tyn_sun_iss_build(&tab, t);
    const double sides[] = {1e5, 1e-2, 100}, ks[] = {1e-4, 1e-4, 1.0};
    const double pts[][2][6] = {{{0, 0, 0, 0, 1, 0}, {3000, 0, 0, 0, 1, 0}},
                                {{0.0015, 0, 0, 0, 1, 0}, {0.001, 0.002, 0.002, 1, 0, 0}},
                                {{0, 0, 0, 0, 1, 0}, {5, 0, 3, 0, 1, 0}}};
    double worst = 0;
    for (int b = 0; b < 3; b++) {
        double side = sides[b], h = side / 2, k = ks[b];
        tyn_medium m = {.extinction = {k, k, k}, .albedo = {0.9, 0.9, 0.9}, .bounded = true,
                        .bounds_min = {-side / 2, -0.01 * h, -side / 2}, .bounds_max = {side / 2, h, side / 2}};
        tyn_iss_grid g = {.data = NULL};
        tyn_sun_iss_grid_build(&m, w, &tab, &g);
        for (int i = 0; i < 2; i++) {
            const double *p = pts[b][i], *n = pts[b][i] + 3;
            double want = sun_iss_by_definition(&m, &ph, w, p, n), got[3];
            tyn_sun_iss_at(t, &g, &m, w, p, n, got);
            double e = fabs(got[0] - want) / want;
            worst = fmax(worst, e);
            print_message("  box %g m, k %g, p (%g %g %g): table + grid %.6g, definition %.6g (%.2e)\n", side, k, p[0],
                          p[1], p[2], got[0], want, e);
        }
        tyn_iss_grid_release(&g);
    }
    print_message("sun ISS in a vast, a tiny and a dense box: largest difference from its definition %.2e\n", worst);
    free(t);
    tyn_gamma_release(&tab);
    tyn_phase_release(&ph);
    assert_true(worst < 1e-2);
}

/* a point light's correction grid in a box (the unbounded tables' in-scattering beyond
 * where each backward ray leaves the box) against its definition: the hemisphere on a
 * fine grid, the kernel beyond the exit (tyn_dss_kernel), at nodes' neighbourhoods on the
 * floor, a wall, the ceiling, mid-room */
static void the_point_iss_correction_is_its_definition(void **state)
{
    (void)state;
    tyn_phase ph;
    tyn_gamma_table tab;
    hg_tables(0.3, &ph, &tab);
    tyn_medium m = {.extinction = {0.2, 0.2, 0.2}, .albedo = {0.9, 0.9, 0.9}, .bounded = true,
                    .bounds_min = {-3, 0, -3}, .bounds_max = {3, 4, 3}};
    const float light[3] = {0.5f, 3.0f, 0.0f};
    tyn_iss_grid g = {.data = NULL};
    tyn_point_iss_grid_build(&m, light, &tab, &g);
    const double pts[][6] = {{0.3, 0, 0.7, 0, 1, 0}, {-2.2, 0, -1.4, 0, 1, 0}, {3, 1.7, 0.4, -1, 0, 0},
                             {0.5, 4, -0.2, 0, -1, 0}, {-1.0, 2.0, 1.0, 0, 0, 1}};
    double worst = 0;
    for (size_t i = 0; i < sizeof pts / sizeof *pts; i++) {
        const double *p = pts[i], *n = pts[i] + 3;
        double t[3], b[3], a[3] = {fabs(n[0]) < 0.9 ? 1.0 : 0.0, fabs(n[0]) < 0.9 ? 0.0 : 1.0, 0}, want = 0;
        t[0] = n[1] * a[2] - n[2] * a[1]; t[1] = n[2] * a[0] - n[0] * a[2]; t[2] = n[0] * a[1] - n[1] * a[0];
        double l = sqrt(t[0] * t[0] + t[1] * t[1] + t[2] * t[2]);
        for (int k = 0; k < 3; k++) t[k] /= l;
        b[0] = n[1] * t[2] - n[2] * t[1]; b[1] = n[2] * t[0] - n[0] * t[2]; b[2] = n[0] * t[1] - n[1] * t[0];
        enum { NT = 200, NF = 200 };
        for (int it = 0; it < NT; it++) {
            double th = (it + 0.5) * (M_PI / 2) / NT, st = sin(th), ct = cos(th);
            for (int j = 0; j < NF; j++) {
                double f = (j + 0.5) * 2 * M_PI / NF, u[3], hi = INFINITY, q[3];
                for (int k = 0; k < 3; k++) u[k] = st * cos(f) * t[k] + st * sin(f) * b[k] + ct * n[k];
                for (int k = 0; k < 3; k++) {
                    if (u[k] != 0) hi = fmin(hi, fmax((m.bounds_min[k] - p[k]) / u[k], (m.bounds_max[k] - p[k]) / u[k]));
                    q[k] = light[k] - p[k];
                }
                double tt = q[0] * u[0] + q[1] * u[1] + q[2] * u[2];
                double cx = q[1] * u[2] - q[2] * u[1], cy = q[2] * u[0] - q[0] * u[2], cz = q[0] * u[1] - q[1] * u[0];
                want += tyn_dss_kernel(&tab, 0.2f, (float)tt, (float)sqrt(cx * cx + cy * cy + cz * cz), (float)fmax(hi, 0.0),
                                       INFINITY) * ct / M_PI * st;
            }
        }
        want *= (M_PI / 2 / NT) * (2 * M_PI / NF);
        double got[3];
        tyn_point_iss_correction_at(&g, &m, p, n, got);
        double e = fabs(got[0] - want) / want;
        worst = fmax(worst, e);
        print_message("  p (%.1f %.1f %.1f) n (%.0f %.0f %.0f): grid %.6g, definition %.6g (%.2e)\n", p[0], p[1], p[2], n[0],
                      n[1], n[2], got[0], want, e);
    }
    print_message("point light's ISS correction in a box: largest difference from its definition %.2e (relative)\n", worst);
    tyn_iss_grid_release(&g);
    tyn_gamma_release(&tab);
    tyn_phase_release(&ph);
    assert_true(worst < 4e-2); /* measured 2.8e-2 at most (a wall point between nodes); it is a part of the ISS */
}

/* the sun's integrand along o + x u: e^{-k (x - b0)} e^{-k l(x)}, l(x) the path from the
 * point to the box's boundary towards the sun, found face by face (independent of the
 * closed form's pieces); in log space, so that it underflows only where the value does */
static double sun_log_integrand(const tyn_medium *m, const double o[3], const double u[3], const double w[3], double k,
                                double b0, double x)
{
    double l = INFINITY;
    for (int i = 0; i < 3; i++)
        if (w[i] != 0) l = fmin(l, ((w[i] > 0 ? m->bounds_max[i] : m->bounds_min[i]) - (o[i] + x * u[i])) / w[i]);
    return -k * (x - b0 + fmax(l, 0.0));
}

/* adaptive Simpson on [a, b] of e^{g(x) - shift}: the integrand is e^{-k (concave)}, so
 * its largest values are at the ends, which every level samples */
static double simpson(const tyn_medium *m, const double o[3], const double u[3], const double w[3], double k,
                      double b0, double shift, double a, double b, double fa, double fm, double fb, double whole,
                      double tol, int depth)
{
    double m1 = 0.5 * (a + b), l = 0.5 * (a + m1), r = 0.5 * (m1 + b);
    double fl = exp(sun_log_integrand(m, o, u, w, k, b0, l) - shift), fr = exp(sun_log_integrand(m, o, u, w, k, b0, r) - shift);
    double left = (m1 - a) / 6 * (fa + 4 * fl + fm), right = (b - m1) / 6 * (fm + 4 * fr + fb);
    if (depth <= 0 || fabs(left + right - whole) <= 15 * tol) return left + right + (left + right - whole) / 15;
    return simpson(m, o, u, w, k, b0, shift, a, m1, fa, fl, fm, left, tol / 2, depth - 1) +
           simpson(m, o, u, w, k, b0, shift, m1, b, fm, fr, fb, right, tol / 2, depth - 1);
}

/* tyn_sun_stretch over extinction 1e-4 to 1e3 per metre and boxes 1e-2 to 1e5 m on a
 * side (and one of 1e20), looking up, down and across, from inside the box and from
 * outside it, the sun high and grazing: finite everywhere and, up to 1e5 m, within 1e-3
 * of adaptive quadrature of its integrand (relative; 0 where that underflows). The closed form gave NaN where a piece
 * grows along the ray (lam < 0) and its start had underflowed: 0 * inf. */
static void the_sun_stretch_is_finite_and_exact_over_extreme_media(void **state)
{
    (void)state;
    const double ks[] = {1e-4, 1e-2, 1.0, 50.0, 1e3}, sides[] = {1e-2, 1.0, 100.0, 1e4, 1e5, 1e20};
    const double dirs[][3] = {{0, 1, 0}, {0, -1, 0}, {0.8, 0.1, 0.59}, {-0.3, 0.5, -0.8}, {1, 0, 0}};
    const double suns[][3] = {{0.3, 0.9, 0.3}, {-0.99, 0.1, 0.1}, {0, 1, 0}};
    int cases = 0, nonfinite = 0;
    double worst = 0;
    for (size_t a = 0; a < sizeof ks / sizeof *ks; a++)
        for (size_t b = 0; b < sizeof sides / sizeof *sides; b++)
            for (size_t d = 0; d < sizeof dirs / sizeof *dirs; d++)
                for (size_t s = 0; s < sizeof suns / sizeof *suns; s++)
                    for (int outside = 0; outside < 2; outside++) {
                        double h = sides[b], k = ks[a], u[3], w[3], lu = 0, lw = 0;
                        for (int i = 0; i < 3; i++) { lu += dirs[d][i] * dirs[d][i]; lw += suns[s][i] * suns[s][i]; }
                        for (int i = 0; i < 3; i++) { u[i] = dirs[d][i] / sqrt(lu); w[i] = suns[s][i] / sqrt(lw); }
                        /* a box h wide and h / 2 tall over the ground, the eye 1.7 % of its
                         * height above the ground, or 0.3 h beyond its x = -h / 2 side */
                        tyn_medium m = {.extinction = {k, k, k}, .bounded = true, .bounds_min = {-h / 2, 0, -h / 2},
                                        .bounds_max = {h / 2, h / 2, h / 2}};
                        double o[3] = {outside ? -0.8 * h : 0.01 * h, 0.017 * h / 2, 0.1 * h}, lo, hi;
                        box_span(&m, o, u, &lo, &hi);
                        if (!(hi > lo) || o[1] < m.bounds_min[1] || o[1] > m.bounds_max[1]) continue;
                        double b0 = lo, got = tyn_sun_stretch(&m, o, u, w, k, b0, lo, hi);
                        cases++;
                        if (!isfinite(got) || got < 0) {
                            if (!nonfinite++)
                                print_message("  k %g side %g dir %zu sun %zu outside %d: %g\n", k, h, d, s, outside, got);
                            continue;
                        }
                        double ga = sun_log_integrand(&m, o, u, w, k, b0, lo), gb = sun_log_integrand(&m, o, u, w, k, b0, hi);
                        double shift = fmax(ga, gb);
                        double fa = exp(ga - shift), fb = exp(gb - shift);
                        double fm = exp(sun_log_integrand(&m, o, u, w, k, b0, 0.5 * (lo + hi)) - shift);
                        double whole = (hi - lo) / 6 * (fa + 4 * fm + fb);
                        double q = simpson(&m, o, u, w, k, b0, shift, lo, hi, fa, fm, fb, whole, 1e-9 * (hi - lo), 60);
                        /* both in units of e^shift; where e^shift underflows the closed form
                         * must be 0 (or as small) */
                        double want = q * exp(shift), scale = fmax(q, 1e-300) * exp(shift);
                        double e = isfinite(exp(shift)) && exp(shift) > 1e-290 ? fabs(got - want) / scale
                                                                             : (got <= 1e-280 ? 0.0 : 1.0);
                        if (h > 1e6) continue; /* 1e20: doubles there are 1e4 apart, no quadrature
                                                * resolves 1 / k; finite is the claim */
                        if (e > 1e-3 && e > worst)
                            print_message("  k %g side %g dir %zu sun %zu outside %d: closed form %.9g quadrature %.9g\n", k,
                                          h, d, s, outside, got, want);
                        worst = fmax(worst, e);
                    }
    print_message("sun's closed form: %d cases, %d not finite or negative, largest difference from quadrature %.2e\n",
                  cases, nonfinite, worst);
    assert_int_equal(nonfinite, 0);
    assert_true(worst < 1e-3);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(cone_intervals_are_the_cone),
        cmocka_unit_test(the_falloff_is_khr_lights_punctual),
        cmocka_unit_test(the_spot_iss_factor_is_its_definition),
        cmocka_unit_test(the_sun_iss_table_is_its_definition),
        cmocka_unit_test(the_sun_iss_is_its_definition_in_a_box),
        cmocka_unit_test(the_sun_iss_is_its_definition_in_vast_tiny_and_dense_boxes),
        cmocka_unit_test(the_sun_stretch_is_finite_and_exact_over_extreme_media),
        cmocka_unit_test(the_point_iss_correction_is_its_definition),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
