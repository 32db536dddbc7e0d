/* test_install.sh: a user of the model alone, linked with `pkg-config --libs tyndall`
 * (-ltyndall -lm): a phase function, nothing of GL, Embree or assimp. */
#include <stdio.h>
#include <tyndall/model.h>

int main(void)
{
    tyn_phase ph;
    tyn_error e;
    tyn_phase_desc d = {.type = TYN_PHASE_HENYEY_GREENSTEIN, .g = 0.5};
    if (!tyn_phase_init(&d, &ph, &e)) {
        puts(e.msg);
        return 1;
    }
    printf("p(0) = %g\n", tyn_phase_eval(&ph, 1.0));
    tyn_phase_release(&ph);
    return 0;
}
