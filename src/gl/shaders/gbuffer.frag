// Deferred path: the ambient terms (the surface's rho_d L_a attenuated towards the eye,
// plus the ambient fog L_a (1 - e^{-k d}); pixels that see no surface keep the clear
// value L_a; sky.frag's in a medium that ends), the distance d, and what the per-light
// pass needs of the surface.
in vec3 vPos;
in vec3 vNormal;
uniform vec3 uDiffuse, uSpecular;
uniform float uShininess;
uniform float uIssLayer;     // the material's Phong layer of the surface tables (frame.c)
uniform int uSurfaceTerms;   // 0: the medium's terms only (composite); 1: the surfaces' and the
                             // medium's; 2: the surfaces' alone as they leave them (no ambient
                             // fog, no attenuation: a downsampled medium's full-resolution half)
layout(location = 0) out vec4 oColor;
layout(location = 1) out float oDist;
layout(location = 2) out vec4 oNormal;
layout(location = 3) out vec4 oDiffuse;   // rgb, shininess
layout(location = 4) out vec4 oSpecular;  // rgb, the Phong layer

void main()
{
    vec3 n = normalize(vNormal);
    if (!gl_FrontFacing) n = -n;
    float d = length(vPos - uCamPos);
    vec3 ext = uMedium ? uExt : vec3(0.0);
    vec3 tr = exp(-ext * medium_length(uCamPos, (vPos - uCamPos) / d, d)); /* medium.bounds: the box's part */
    vec3 surf = uSurfaceTerms != 0 ? tr * uDiffuse * uAmbient : vec3(0.0);
    oColor = vec4(uMedium ? surf + uAmbient * (1.0 - tr) : vec3(0.0), 1.0);
    if (uSurfaceTerms == 2) oColor = vec4(uMedium ? uDiffuse * uAmbient : vec3(0.0), 1.0);
    oDist = d;
    oNormal = vec4(n, 0.0);
    oDiffuse = vec4(uDiffuse, uShininess);
    oSpecular = vec4(uSpecular, uIssLayer);
}
