#include "testutil.h"

#include <math.h>
#include <stdlib.h>

#include "tyndall/ref.h"

double tyn_rng_uniform(tyn_rng *r)
{
    r->s = r->s * 6364136223846793005ULL + 1442695040888963407ULL;
    uint64_t x = r->s;
    x ^= x >> 33;
    x *= 0xff51afd7ed558ccdULL;
    x ^= x >> 33;
    return (double)(x >> 11) * (1.0 / 9007199254740992.0);
}

double tyn_rng_range(tyn_rng *r, double lo, double hi) { return lo + (hi - lo) * tyn_rng_uniform(r); }

double tyn_rng_log(tyn_rng *r, double lo, double hi) { return exp(tyn_rng_range(r, log(lo), log(hi))); }

/* a made-up measured phase function: forward peak, side dip, small back bump */
static const double tabulated_samples[] = {9.0, 7.5, 4.8, 2.6, 1.3, 0.7, 0.45, 0.35, 0.3, 0.3, 0.32, 0.36, 0.42, 0.5, 0.55, 0.6};

const tyn_test_phase tyn_test_phases[] = {
    {"isotropic", {.type = TYN_PHASE_ISOTROPIC}},
    {"henyey-greenstein g=0.3", {.type = TYN_PHASE_HENYEY_GREENSTEIN, .g = 0.3}},
    {"henyey-greenstein g=0.9", {.type = TYN_PHASE_HENYEY_GREENSTEIN, .g = 0.9}},
    {"henyey-greenstein g=-0.7", {.type = TYN_PHASE_HENYEY_GREENSTEIN, .g = -0.7}},
    {"schlick k=0.6", {.type = TYN_PHASE_SCHLICK, .k = 0.6}},
    {"rayleigh", {.type = TYN_PHASE_RAYLEIGH}},
    {"mie-hazy", {.type = TYN_PHASE_MIE_HAZY}},
    {"mie-murky", {.type = TYN_PHASE_MIE_MURKY}},
    {"lobes hg 0.8 + hg -0.4 + rayleigh",
     {.type = TYN_PHASE_LOBES,
      .num_lobes = 3,
      .lobes = {{TYN_PHASE_HENYEY_GREENSTEIN, 0.8, 0.6}, {TYN_PHASE_HENYEY_GREENSTEIN, -0.4, 0.3}, {TYN_PHASE_RAYLEIGH, 0, 0.1}}}},
    {"tabulated 16 samples",
     {.type = TYN_PHASE_TABULATED, .num_samples = 16, .samples = tabulated_samples}},
};
const int tyn_test_phase_count = (int)(sizeof tyn_test_phases / sizeof tyn_test_phases[0]);

void tyn_test_filter_from_env(void)
{
    const char *f = getenv("TYN_TEST_FILTER");
    if (f && *f) cmocka_set_test_filter(f);
}

int tyn_test_env_int(const char *name, int def)
{
    const char *v = getenv(name);
    if (!v || !*v) return def;
    return atoi(v);
}

static tyn_ref_cache *shared_ref_cache;
static void release_ref_cache(void) { tyn_ref_cache_destroy(shared_ref_cache); }

tyn_ref_cache *tyn_test_ref_cache(void)
{
    if (!shared_ref_cache) {
        shared_ref_cache = tyn_ref_cache_create();
        atexit(release_ref_cache);
    }
    return shared_ref_cache;
}
