// Step 3 of the paper: direct single scattering along every view ray up to the visible
// surface (or to infinity), per light, from the Gamma tables; plus the ambient fog
// L_a (1 - e^{-k d}). Pixel centres and the camera frame are those of the reference
// renderer, so the two compare pixel for pixel.
#define MAX_LIGHTS 16
uniform sampler2D uDist;
uniform vec3 uCamPos, uCamF, uCamR, uCamU;
uniform float uTanHalf, uAspect;
uniform vec2 uSize;
uniform int uNumLights;
uniform vec3 uLightPos[MAX_LIGHTS];
uniform vec3 uLightI[MAX_LIGHTS];
uniform vec3 uExt, uScat, uAmbient;
out vec4 oColor;

float diff_of_products(float a, float b, float c, float d)
{
    float w = c * d;
    float e = fma(-c, d, w);
    float f = fma(a, b, -w);
    return f + e;
}

void main()
{
    vec2 px = vec2(gl_FragCoord.x, uSize.y - gl_FragCoord.y); /* from the top, like the images */
    float x = (px.x / uSize.x * 2.0 - 1.0) * uTanHalf * uAspect, y = (1.0 - px.y / uSize.y * 2.0) * uTanHalf;
    vec3 u = normalize(uCamF + x * uCamR + y * uCamU);
    float d = texelFetch(uDist, ivec2(gl_FragCoord.xy), 0).r;
    vec3 L = vec3(0.0);
    for (int i = 0; i < uNumLights; i++) {
        vec3 a = uLightPos[i] - uCamPos;
        float t = dot(a, u);
        vec3 cr = vec3(diff_of_products(a.y, u.z, a.z, u.y), diff_of_products(a.z, u.x, a.x, u.z),
                       diff_of_products(a.x, u.y, a.y, u.x));
        float h = length(cr);
        for (int c = 0; c < 3; c++) {
            float k = uExt[c];
            L[c] += uScat[c] * uLightI[i][c] * (1.0 / (4.0 * PI_F)) * dss_kernel(k, t, h, 0.0, d);
        }
    }
    vec3 fog = isinf(d) ? uAmbient : uAmbient * (1.0 - exp(-uExt * d));
    oColor = vec4(L + fog, 1.0);
}
