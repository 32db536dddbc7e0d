/* Shared helpers for the unit tests: a seeded generator and phase function fixtures. */
#ifndef TYN_TESTUTIL_H
#define TYN_TESTUTIL_H

#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "tyndall/model.h"

typedef struct tyn_rng { uint64_t s; } tyn_rng;
double tyn_rng_uniform(tyn_rng *r);                 /* [0, 1) */
double tyn_rng_range(tyn_rng *r, double lo, double hi);
double tyn_rng_log(tyn_rng *r, double lo, double hi); /* log-uniform */

/* The phase functions every model test runs over. */
typedef struct tyn_test_phase { const char *name; tyn_phase_desc desc; } tyn_test_phase;
extern const tyn_test_phase tyn_test_phases[];
extern const int tyn_test_phase_count;

/* An int from the environment (for smaller counts under sanitizers), else def. */
int tyn_test_env_int(const char *name, int def);
/* TYN_TEST_FILTER=pattern: only the tests whose names match run (cmocka's wildcards) */
void tyn_test_filter_from_env(void);
/* the reference renderer's ISS tables shared by every context of this test program
 * (tyn_ref_desc.cache: seconds each to build), released at exit */
struct tyn_ref_cache *tyn_test_ref_cache(void);

#endif
