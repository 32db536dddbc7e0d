// Step 2 of the paper, without surface shadows yet: direct Phong attenuated by
// e^{-k l}, indirect single scattering from the surface tables, the ambient term, all
// attenuated by e^{-k d} towards the eye. Also writes the distance d for the DSS pass.
#define MAX_LIGHTS 16
in vec3 vPos;
in vec3 vNormal;
uniform vec3 uEye;
uniform int uNumLights;
uniform vec3 uLightPos[MAX_LIGHTS];
uniform vec3 uLightI[MAX_LIGHTS];
uniform vec3 uDiffuse, uSpecular;
uniform float uShininess;
uniform bool uMedium, uIss;
uniform vec3 uExt, uScat, uAmbient;
layout(location = 0) out vec4 oColor;
layout(location = 1) out float oDist;

void main()
{
    vec3 n = normalize(vNormal);
    if (!gl_FrontFacing) n = -n;
    vec3 v = vPos - uEye;
    float d = length(v);
    vec3 u = v / d;
    vec3 R = u - 2.0 * dot(u, n) * n;
    vec3 ext = uMedium ? uExt : vec3(0.0);
    vec3 L = uMedium ? uDiffuse * uAmbient : vec3(0.0);
    for (int i = 0; i < uNumLights; i++) {
        vec3 ld = uLightPos[i] - vPos;
        float l = length(ld);
        ld /= l;
        float ndl = dot(n, ld), rdl = dot(R, ld);
        if (ndl > 0.0) {
            float spec = rdl > 0.0 ? (uShininess + 1.0) / (2.0 * PI_F) * pow(rdl, uShininess) : 0.0;
            L += uLightI[i] / (l * l) * exp(-ext * l) * (uDiffuse / PI_F * ndl + uSpecular * spec);
        }
        if (uMedium && uIss) {
            float phi = acos(clamp(ndl, -1.0, 1.0)), phir = acos(clamp(rdl, -1.0, 1.0));
            for (int c = 0; c < 3; c++) {
                float mu = ext[c] * l, g = 0.0;
                if (uDiffuse[c] > 0.0) g += uDiffuse[c] / PI_F * surface_lambert(mu, phi);
                if (uSpecular[c] > 0.0) g += uSpecular[c] * surface_phong(max(uShininess, 1.0), mu, phir);
                L[c] += uScat[c] * uLightI[i][c] / (4.0 * PI_F * l) * g;
            }
        }
    }
    oColor = vec4(exp(-ext * d) * L, 1.0);
    oDist = d;
}
