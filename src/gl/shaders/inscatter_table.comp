// The in-scattering table of one light for this frame (pass_light.c, docs/gl-passes.md).
// With the eye E, the light at distance D, a view ray at angle gamma from the eye-to-light
// direction and alpha the angle at the light between E and the point P of the ray (the
// law of sines: x = D sin(alpha) / sin(gamma + alpha), r = D sin(gamma) / sin(gamma + alpha),
// scattering angle gamma + alpha, dx / r^2 = d(alpha) / h with h = D sin(gamma)), the kernel
//   K(x0, x1) = int p~ e^{-k(x + r)} / r^2 dx = (G(gamma, alpha(x1)) - G(gamma, alpha(x0))) / h,
//   G(gamma, a) = int_0^a p~(gamma + b) exp(-k D (sin b + sin gamma) / sin(gamma + b)) db,
// bounded and smooth. Row j: gamma = pi c^2, c = j / (rows - 1) (dense where forward peaks
// are; a symmetric map, denser away from the light too, measured worse overall); column i: alpha = s (pi - gamma), s = i / (columns - 1). One invocation per row
// integrates along it, 4-point Gauss-Legendre per cell. RGB per channel's extinction.
layout(local_size_x = 16) in;
layout(binding = 4, rgba32f) uniform writeonly image2D uTable;
uniform vec3 uLightPos;

const float GL4_X[4] = float[4](0.069431844202973712, 0.33000947820757187, 0.66999052179242813, 0.93056815579702629);
const float GL4_W[4] = float[4](0.17392742256872693, 0.32607257743127307, 0.32607257743127307, 0.17392742256872693);

void main()
{
    ivec2 size = imageSize(uTable);
    int row = int(gl_GlobalInvocationID.x);
    if (row >= size.y) return;
    float D = length(uLightPos - uCamPos), c = float(row) / float(size.y - 1), gam = PI_F * c * c;
    float span = PI_F - gam, sg = sin(gam);
    bool grey = uExt.g == uExt.r && uExt.b == uExt.r;
    vec3 G = vec3(0.0);
    imageStore(uTable, ivec2(0, row), vec4(0.0));
    float da = span / float(size.x - 1);
    for (int i = 1; i < size.x; i++) {
        float a0 = float(i - 1) * da;
        vec3 cell = vec3(0.0);
        for (int q = 0; q < 4; q++) {
            float b = a0 + GL4_X[q] * da, den = sin(gam + b);
            float path = den > 0.0 ? D * (sin(b) + sg) / den : 3.0e38;  // x + r
            float p = phase_table(gam + b) * GL4_W[q];
            vec3 e = grey ? vec3(exp(-uExt.r * path)) : exp(-uExt * path);
            cell += p * e;
        }
        G += cell * da;
        imageStore(uTable, ivec2(i, row), vec4(G, 0.0));
    }
}
