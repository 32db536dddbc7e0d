// A point or spot light's ISS correction grid over the box of a medium that ends
// (light_grid.c; the GPU twin of tyn_point_iss_grid_build, model/grid.c: the same nodes,
// directions and sums, in float). At each node p (dense towards the faces: Chebyshev-
// Lobatto), TYN_POINT_GRID_DIRS backward directions by a midpoint rule in the angle psi to
// the direction towards the light and the azimuth (weight sin psi dpsi dphi), each
// carrying the DSS kernel of its ray beyond where it leaves the box (dss_kernel, as
// tyn_dss_kernel), summed for the six axis normals (max(0, w . n)) and the three mixed
// degree 2 harmonics, over pi. One invocation per node; out: face-major depth layers,
// [face][z][y][x], RGB. The medium's box and extinction from the Frame block.
layout(local_size_x = 64) in;
layout(binding = 5, rgba32f) uniform writeonly image3D uGridOut;
uniform vec3 uLightPos;
uniform ivec3 uGrid;          // nodes per axis

void main()
{
    int id = int(gl_GlobalInvocationID.x), nx = uGrid.x, ny = uGrid.y, nz = uGrid.z;
    if (id >= nx * ny * nz) return;
    ivec3 idx = ivec3(id % nx, (id / nx) % ny, id / (nx * ny));
    vec3 p = uMediumLo + (uMediumHi - uMediumLo) * (0.5 - 0.5 * cos(PI_F * vec3(idx) / vec3(uGrid - 1)));
    // the frame (t, b, c) with c towards the light
    vec3 c = vec3(0.0, 0.0, 1.0), t = vec3(1.0, 0.0, 0.0), b = vec3(0.0, 1.0, 0.0), a = uLightPos - p;
    float lc = length(a);
    if (lc > 0.0) {
        c = a / lc;
        t = normalize(cross(c, abs(c.x) < 0.9 ? vec3(1.0, 0.0, 0.0) : vec3(0.0, 1.0, 0.0)));
        b = cross(c, t);
    }
    const int NP = 16, NA = TYN_POINT_GRID_DIRS / NP;
    vec3 acc[TYN_ISS_GRID_FACES];
    for (int f = 0; f < TYN_ISS_GRID_FACES; f++) acc[f] = vec3(0.0);
    for (int j = 0; j < TYN_POINT_GRID_DIRS; j++) {
        float psi = (float(j / NA) + 0.5) * PI_F / float(NP), phi = (float(j % NA) + 0.5) * 2.0 * PI_F / float(NA);
        vec3 w = cos(psi) * c + sin(psi) * (cos(phi) * t + sin(phi) * b);
        float wt = sin(psi) * (PI_F / float(NP)) * (2.0 * PI_F / float(NA));
        // beyond where the backward ray leaves the box (p is inside)
        float hi = max(medium_span(p, w).y, 0.0), tt = dot(a, w), h = length(cross(a, w));
        vec3 d;  // a channel of the same extinction as the one before: its value
        d.r = dss_kernel(uExt.r, tt, h, hi, 1.0 / 0.0);
        d.g = uExt.g == uExt.r ? d.r : dss_kernel(uExt.g, tt, h, hi, 1.0 / 0.0);
        d.b = uExt.b == uExt.g ? d.g : dss_kernel(uExt.b, tt, h, hi, 1.0 / 0.0);
        for (int f = 0; f < 6; f++) {
            float cn = ((f & 1) == 1 ? -1.0 : 1.0) * w[f >> 1];
            if (cn > 0.0) acc[f] += wt * cn * d;
        }
        for (int f = 0; f < 3; f++) acc[6 + f] += wt * 0.298416 * w[f] * w[(f + 1) % 3] * d;
    }
    for (int f = 0; f < TYN_ISS_GRID_FACES; f++)
        imageStore(uGridOut, ivec3(idx.x, idx.y, f * nz + idx.z), vec4(acc[f] * (1.0 / PI_F), 0.0));
}
