/* The model layer's numerical helpers: Gauss-Legendre rules, the tables' cubic lookups. */
#include "internal.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* Gauss-Legendre rules mapped to [0, 1]: x = (1 + xi)/2, w = w_xi/2. */
static const double gl4_x[4] = {0.069431844202973714, 0.33000947820757187, 0.66999052179242813, 0.93056815579702623};
static const double gl4_w[4] = {0.17392742256872687, 0.32607257743127305, 0.32607257743127305, 0.17392742256872687};
static const double gl6_x[6] = {0.033765242898423975, 0.1693953067668677, 0.38069040695840151, 0.61930959304159849, 0.83060469323313235, 0.96623475710157603};
static const double gl6_w[6] = {0.085662246189585248, 0.1803807865240693, 0.23395696728634563, 0.23395696728634563, 0.1803807865240693, 0.085662246189585248};
static const double gl8_x[8] = {0.019855071751231856, 0.10166676129318658, 0.2372337950418355, 0.40828267875217511, 0.59171732124782495, 0.7627662049581645, 0.89833323870681348, 0.9801449282487682};
static const double gl8_w[8] = {0.050614268145188088, 0.11119051722668723, 0.15685332293894369, 0.181341891689181, 0.181341891689181, 0.15685332293894369, 0.11119051722668723, 0.050614268145188088};
static const double gl12_x[12] = {0.0092196828766403782, 0.047941371814762601, 0.11504866290284765, 0.20634102285669126, 0.31608425050090994, 0.43738329574426554, 0.5626167042557344, 0.68391574949909006, 0.79365897714330869, 0.88495133709715235, 0.95205862818523745, 0.99078031712335957};
static const double gl12_w[12] = {0.023587668193255917, 0.053469662997659088, 0.080039164271673166, 0.10158371336153292, 0.11674626826917739, 0.12457352290670144, 0.12457352290670144, 0.11674626826917739, 0.10158371336153292, 0.080039164271673166, 0.053469662997659088, 0.023587668193255917};

const double *tyn__gauss_nodes(int n)
{
    switch (n) {
    case 4: return gl4_x;
    case 6: return gl6_x;
    case 8: return gl8_x;
    case 12: return gl12_x;
    default: abort();
    }
}

const double *tyn__gauss_weights(int n)
{
    switch (n) {
    case 4: return gl4_w;
    case 6: return gl6_w;
    case 8: return gl8_w;
    case 12: return gl12_w;
    default: abort();
    }
}

/* ---------------------------------------------------------------------------------- */
/* Table lookups shared by the Gamma and surface tables (float32, as the shaders do).   */

/* Catmull-Rom weights for the four samples around a fractional position w in [0, 1). */
void tyn__catmull_rom(float w, float out[4])
{
    float w2 = w * w, w3 = w2 * w;
    out[0] = 0.5f * (-w3 + 2.0f * w2 - w);
    out[1] = 0.5f * (3.0f * w3 - 5.0f * w2 + 2.0f);
    out[2] = 0.5f * (-3.0f * w3 + 4.0f * w2 + w);
    out[3] = 0.5f * (w3 - w2);
}

/* Table lookup: cubic (Catmull-Rom) along both axes from 4 x 4 texelFetch values.
 * Past an edge the missing sample is extrapolated linearly (2 f[0] - f[1]), which keeps
 * the interpolant third-order there too; the result is clamped at 0 (tables are >= 0). */
static float fetch_row(const float *layer, int ncol, int r, const float wc[4], int c0)
{
    const float *row = layer + (size_t)r * ncol;
    float v[4];
    for (int j = 0; j < 4; j++) {
        int c = c0 - 1 + j;
        if (c < 0) v[j] = 2.0f * row[0] - row[1];
        else if (c > ncol - 1) v[j] = 2.0f * row[ncol - 1] - row[ncol - 2];
        else v[j] = row[c];
    }
    return v[0] * wc[0] + v[1] * wc[1] + v[2] * wc[2] + v[3] * wc[3];
}

float tyn__table_cubic(const float *layer, int nrow, int ncol, float fr, float fc)
{
    fr = fminf(fmaxf(fr, 0.0f), (float)(nrow - 1));
    fc = fminf(fmaxf(fc, 0.0f), (float)(ncol - 1));
    int r0 = (int)fr, c0 = (int)fc;
    if (r0 > nrow - 2) r0 = nrow - 2;
    if (c0 > ncol - 2) c0 = ncol - 2;
    float wr[4], wc[4];
    tyn__catmull_rom(fr - (float)r0, wr);
    tyn__catmull_rom(fc - (float)c0, wc);
    float v[4];
    for (int i = 0; i < 4; i++) {
        int r = r0 - 1 + i;
        if (r >= 0 && r <= nrow - 1) v[i] = fetch_row(layer, ncol, r, wc, c0);
    }
    if (r0 == 0) v[0] = 2.0f * v[1] - v[2];
    if (r0 + 2 > nrow - 1) v[3] = 2.0f * v[2] - v[1];
    float sum = v[0] * wr[0] + v[1] * wr[1] + v[2] * wr[2] + v[3] * wr[3];
    return fmaxf(sum, 0.0f);
}

