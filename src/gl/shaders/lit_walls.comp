// --shadows map (docs/shadow-map-volumes.md): the walls of a light's lit region, from its
// cube map of radial distance. Each texel T is a pyramid from the light, lit up to its
// top: the plane through the caster the texel saw, s(q) = |q| / r(q) linear in q (q a
// direction in lattice units: half a texel, unnormalised), at the texel's centre value
// with the gradient of its neighbours on the face (minmod: the flatter side, 0 at a
// ridge); s = 0 where the texel saw no caster (its top is at infinity). Where two
// adjacent texels' tops differ along their shared edge, the radial quad between them is a
// wall of the lit region (a shadow volume's side, a texel's staircase of it), appended
// with its outward winding; where they agree the surface is continuous and there is none.
// The tops themselves are not drawn: they lie on the casters, which the view rays end at.
// One invocation per texel (a tile of 16 x 16 per work group): its walls with the texel after it along each axis of its face,
// and across the face's far and near edges those with a texel of a face of higher index.
#ifndef TYN_WALLS_SUN
#define TYN_WALLS_SUN 0
#endif
#if TYN_WALLS_SUN
// A sun's map (pass_shadow_map.c): orthographic over the fog box, one layer per light, its
// texels' depth d in [0, 1] from the side towards the sun; s = 1 - d, affine across a
// plane; a texel that saw nothing has its top at the box's far side (s = 0, finite). The
// lattice is one face's (k = 0), its points mapped back to the world through uSunInv.
layout(binding = 17) uniform sampler2DArray uSunRaw; // nearest, no comparison
uniform mat4 uSunInv;
#else
layout(binding = 15) uniform samplerCubeArray uCubeRaw; // nearest, no comparison
uniform vec3 uLightPos;
uniform float uShadowFar;
#endif
layout(std430, binding = 6) buffer Walls {
    uint count, instances, first, base_instance; // glDrawArraysIndirect's command
    int eye_inside;                              // the eye in the lit region (its count)
    uint used, wanted, pad;                      // vertices appended, and wanted beyond capacity
    vec4 wv[];                                   // the walls' vertices (homogeneous, w = 0 at infinity)
};
uniform int uLattice, uMapLayer;
uniform uint uCapacity; // vertices wv holds

const float TAU = 1e-2;     // tops that differ by less (relative, in s) are one surface
const float TAU_SUN = 1e-3; // a sun's: in depth over the box

#ifndef TYN_WALLS_FINISH
layout(local_size_x = 16, local_size_y = 16) in;
#define M uLattice

float s_at(ivec3 c)
{
#if TYN_WALLS_SUN
    return 1.0 - texelFetch(uSunRaw, ivec3((c.y + M - 1) / 2, (c.z + M - 1) / 2, uMapLayer), 0).r;
#else
    float v = textureLod(uCubeRaw, vec4(vec3(c), float(uMapLayer)), 0.0).r;
    return v < 1.0 ? length(vec3(c)) / (max(v, 1e-7) * uShadowFar) : 0.0;
#endif
}

ivec3 centre(int face, ivec2 ab)
{
    int k = face >> 1;
    ivec3 c;
    c[k] = (face & 1) != 0 ? -M : M;
    c[(k + 1) % 3] = 2 * ab.x + 1 - M;
    c[(k + 2) % 3] = 2 * ab.y + 1 - M;
    return c;
}

/* a texel's plane from s at its centre (s0) and at its neighbours along the face's two
 * axes (n: +a, -a, +b, -b; -1 where there is none on the face): s0, and its change per
 * lattice unit along each axis */
vec3 plane_of(float s0, vec4 n)
{
    if (s0 == 0.0) return vec3(0.0);
    vec2 g = vec2(0.0);
    for (int i = 0; i < 2; i++) {
        float sp = n[2 * i], sm = n[2 * i + 1];
        bool hp = sp >= 0.0, hm = sm >= 0.0;
        float gp = sp - s0, gm = s0 - sm, gi = 0.0;
        if (hp && hm) gi = gp * gm > 0.0 ? (abs(gp) < abs(gm) ? gp : gm) : 0.0;
        /* one side only (the face's edge): its slope unless it is a jump */
        else if (hp || hm) gi = abs(hp ? gp : gm) < 0.5 * s0 ? (hp ? gp : gm) : 0.0;
        g[i] = 0.5 * gi; /* centres are 2 lattice units apart */
    }
    return vec3(s0, g);
}

float s_of(int face, ivec2 ab) { return ab.x >= 0 && ab.y >= 0 && ab.x < M && ab.y < M ? s_at(centre(face, ab)) : -1.0; }

/* the plane of texel ab of the face, from the map (the tile's are from shared memory) */
vec3 plane(int face, ivec2 ab)
{
    return plane_of(s_of(face, ab), vec4(s_of(face, ab + ivec2(1, 0)), s_of(face, ab - ivec2(1, 0)),
                                         s_of(face, ab + ivec2(0, 1)), s_of(face, ab - ivec2(0, 1))));
}

/* the plane's s at the lattice point p of the texel's face (or its edge) */
float s_on(vec3 pl, int face, ivec2 ab, ivec3 p)
{
    if (pl.x == 0.0) return 0.0;
    int k = face >> 1;
    ivec3 c = centre(face, ab);
    float s = pl.x + pl.y * float(p[(k + 1) % 3] - c[(k + 1) % 3]) + pl.z * float(p[(k + 2) % 3] - c[(k + 2) % 3]);
#if TYN_WALLS_SUN
    return clamp(s, 0.0, 1.0); /* within the box */
#else
    return max(s, 0.25 * pl.x); /* a grazing plane: at most 4 times as far */
#endif
}

#if TYN_WALLS_SUN
/* the point of the map's lattice point p at depth 1 - s */
vec4 vert(vec3 p, float s) { return uSunInv * vec4(p.y / float(M), p.z / float(M), 1.0 - 2.0 * s, 1.0); }
vec3 rel(vec3 p, float s) { return vert(p, s).xyz; }
#else
/* the point at s along p (relative to the light; far along p where s = 0) */
vec3 rel(vec3 p, float s) { return s > 0.0 ? p / s : p * (1e3 * uShadowFar / length(p)); }
vec4 vert(vec3 p, float s) { return s > 0.0 ? vec4(uLightPos + p / s, 1.0) : vec4(normalize(p), 0.0); }
#endif

/* one triangle of a wall, wound so that its normal points to `out` (away from the lit side) */
void triangle(vec3 p0, float s0, vec3 p1, float s1, vec3 p2, float s2, vec3 outward)
{
    vec3 n = cross(rel(p1, s1) - rel(p0, s0), rel(p2, s2) - rel(p0, s0));
    uint at = atomicAdd(used, 3u);
    if (at + 3u > uCapacity) {
        atomicMax(wanted, at + 3u);
        return;
    }
    wv[at] = vert(p0, s0);
    bool flip = dot(n, outward) < 0.0;
    wv[at + 1u] = flip ? vert(p2, s2) : vert(p1, s1);
    wv[at + 2u] = flip ? vert(p1, s1) : vert(p2, s2);
}

/* the wall's edge along the corner ray of sa to sb, with the other texels' tops at that
 * corner (o: -1 where none) that lie between them as vertices too, in order from sa: so
 * that the walls meeting along a corner ray share its pieces edge for edge (no T-junction
 * for the rasteriser to leave a crack at); n of them in c */
int chain(float sa, float sb, vec2 o, out float c[4])
{
    c[0] = sa;
    int n = 1;
    float lo = min(sa, sb), hi = max(sa, sb);
    bool in0 = o.x > lo && o.x < hi, in1 = o.y > lo && o.y < hi && o.y != o.x;
    if (in0 && in1 && (abs(o.y - sa) < abs(o.x - sa))) o = o.yx; /* nearer sa first */
    if (in0 || (in1 && !in0)) c[n++] = in0 ? o.x : o.y;
    if (in0 && in1) c[n++] = o.y;
    c[n++] = sb;
    return n;
}

/* the wall between texels A and B (faces fa, fb; planes pa, pb) along their shared edge
 * p1 p2; o1, o2: the tops at p1 and p2 of the corners' other texels (-1: none) */
void wall(int fa, ivec2 a, vec3 pa, int fb, ivec2 b, vec3 pb, ivec3 p1, ivec3 p2, vec2 o1, vec2 o2)
{
    if (pa.x == 0.0 && pb.x == 0.0) return; /* both open */
    float a1 = s_on(pa, fa, a, p1), a2 = s_on(pa, fa, a, p2), b1 = s_on(pb, fb, b, p1), b2 = s_on(pb, fb, b, p2);
    float d1 = a1 - b1, d2 = a2 - b2;
#if TYN_WALLS_SUN
    if (abs(d1) <= TAU_SUN && abs(d2) <= TAU_SUN) return; /* one surface */
#else
    if (abs(d1) <= TAU * max(a1, b1) && abs(d2) <= TAU * max(a2, b2)) return; /* one surface */
#endif
    vec3 ab = vec3(centre(fb, b) - centre(fa, a)); /* from A's side to B's */
#if TYN_WALLS_SUN
    ab = mat3(uSunInv) * vec3(ab.y, ab.z, 0.0); /* in the world */
#endif
    vec3 q1 = vec3(p1), q2 = vec3(p2);
    float c1[4], c2[4];
    int n1 = chain(a1, b1, o1, c1), n2 = chain(a2, b2, o2, c2);
    /* where A's top is nearer (larger s), the lit side is B's beyond it: outward to A */
    if (d1 * d2 < 0.0) { /* the tops cross at x: a fan from it to each corner's edge */
        float l = d1 / (d1 - d2);
        vec3 qx = mix(q1, q2, l);
        float sx = mix(a1, a2, l);
        for (int i = 0; i + 1 < n1; i++) triangle(q1, c1[i], q1, c1[i + 1], qx, sx, d1 > 0.0 ? -ab : ab);
        for (int j = 0; j + 1 < n2; j++) triangle(qx, sx, q2, c2[j], q2, c2[j + 1], d2 > 0.0 ? -ab : ab);
    } else { /* a ladder between the two corners' edges */
        vec3 o = (abs(d1) > abs(d2) ? d1 : d2) > 0.0 ? -ab : ab;
        int i = 0, j = 0;
        while (i + 1 < n1 || j + 1 < n2) {
            if (i + 1 < n1 && (j + 1 >= n2 || i <= j)) {
                triangle(q1, c1[i], q2, c2[j], q1, c1[i + 1], o);
                i++;
            } else {
                triangle(q1, c1[i], q2, c2[j], q2, c2[j + 1], o);
                j++;
            }
        }
    }
}

/* the face and texel whose centre is c (|c|_inf = M on one axis) */
void texel_of(ivec3 c, out int face, out ivec2 ab)
{
    int k = abs(c.x) == M ? 0 : abs(c.y) == M ? 1 : 2;
    face = 2 * k + (c[k] < 0 ? 1 : 0);
    ab = ivec2((c[(k + 1) % 3] + M - 1) / 2, (c[(k + 2) % 3] + M - 1) / 2);
}

/* the tops at lattice point q of the texels around it other than A and B (face fa, a;
 * fb, b), by their planes from the map: at most two (-1: none), for a corner on a face's
 * edge, where the texels around it lie on two or three faces */
vec2 others(ivec3 q, int fa, ivec2 a, int fb, ivec2 b)
{
    vec2 o = vec2(-1.0);
    int n = 0;
    for (int ax = 0; ax < 3 && !bool(TYN_WALLS_SUN); ax++) { /* a sun's map has one face */
        if (abs(q[ax]) != M) continue;
        int a1 = (ax + 1) % 3, a2 = (ax + 2) % 3, face = 2 * ax + (q[ax] < 0 ? 1 : 0);
        for (int k = 0; k < 4; k++) {
            ivec3 c = q;
            c[a1] += (k & 1) != 0 ? 1 : -1;
            c[a2] += (k & 2) != 0 ? 1 : -1;
            if (abs(c[a1]) >= M || abs(c[a2]) >= M) continue;
            ivec2 t = ivec2((c[a1] + M - 1) / 2, (c[a2] + M - 1) / 2);
            if ((face == fa && t == a) || (face == fb && t == b) || n >= 2) continue;
            o[n++] = s_on(plane(face, t), face, t, q);
        }
    }
    return o;
}

/* a tile of T x T texels of one face per work group, with the s of a ring of 2 texels
 * around it and the planes of a ring of 1, in shared memory: a texel's s is fetched about
 * once, not once per plane of its neighbours' */
const int T = 16, TS = T + 4, TP = T + 2;
shared float ts[TS * TS];
shared vec3 tp[TP * TP];

void main()
{
    int face = int(gl_WorkGroupID.z), k = face >> 1;
    ivec2 org = ivec2(gl_WorkGroupID.xy) * T, l = ivec2(gl_LocalInvocationID.xy);
    int li = l.y * T + l.x;
    for (int i = li; i < TS * TS; i += T * T) ts[i] = s_of(face, org - 2 + ivec2(i % TS, i / TS));
    barrier();
    for (int i = li; i < TP * TP; i += T * T) {
        ivec2 q = ivec2(i % TP, i / TP) + 1; /* in ts */
        tp[i] = plane_of(ts[q.y * TS + q.x], vec4(ts[q.y * TS + q.x + 1], ts[q.y * TS + q.x - 1],
                                                  ts[(q.y + 1) * TS + q.x], ts[(q.y - 1) * TS + q.x]));
    }
    barrier();
    ivec2 t = org + l;
    if (t.x >= M || t.y >= M) return;
    ivec3 c = centre(face, t);
    vec3 pl = tp[(l.y + 1) * TP + l.x + 1];
    for (int i = 0; i < 2; i++) { /* along the face's axis k + 1 + i */
        int ax = (k + 1 + i) % 3, other = (k + 2 - i) % 3;
        ivec3 p1 = c, p2 = c; /* the edge after the texel along ax */
        p1[ax] += 1; p2[ax] += 1;
        p1[other] -= 1; p2[other] += 1;
        if (t[i] + 1 < M) {
            ivec2 n = t, ln = l + 1, e = ivec2(0), f = ivec2(0);
            n[i] += 1;
            ln[i] += 1;
            e[1 - i] = 1; /* along other */
            f[i] = 1;
            vec3 pn = tp[ln.y * TP + ln.x];
            /* the corners' other texels: on this face, before and after along other */
            vec2 o1, o2; /* (on the face's edge: the other faces' texels there) */
            if (t[1 - i] > 0) {
                ivec2 la = l + 1 - e, lb = la + f;
                o1 = vec2(s_on(tp[la.y * TP + la.x], face, t - e, p1), s_on(tp[lb.y * TP + lb.x], face, n - e, p1));
            } else {
                o1 = others(p1, face, t, face, n);
            }
            if (t[1 - i] + 1 < M) {
                ivec2 la = l + 1 + e, lb = la + f;
                o2 = vec2(s_on(tp[la.y * TP + la.x], face, t + e, p2), s_on(tp[lb.y * TP + lb.x], face, n + e, p2));
            } else {
                o2 = others(p2, face, t, face, n);
            }
            wall(face, t, pl, face, n, pn, p1, p2, o1, o2);
        }
        for (int side = 0; side < 2 && !bool(TYN_WALLS_SUN); side++) { /* across the face's edges */
            if (side == 0 ? t[i] + 1 < M : t[i] > 0) continue;
            ivec3 q1 = c, q2 = c;
            int dir = side == 0 ? 1 : -1;
            q1[ax] += dir; q2[ax] += dir;
            q1[other] -= 1; q2[other] += 1;
            ivec3 cn = c; /* the texel over the edge: one step back from the face along k */
            cn[ax] += dir;
            cn[k] -= c[k] > 0 ? 1 : -1;
            int fn;
            ivec2 tn;
            texel_of(cn, fn, tn);
            if (fn > face) wall(face, t, pl, fn, tn, plane(fn, tn), q1, q2, others(q1, face, t, fn, tn), others(q2, face, t, fn, tn));
        }
    }
}
#else
/* after the walls: the draw's count within the capacity, and the eye's place */
layout(local_size_x = 1) in;
void main()
{
    count = min(used, uCapacity);
    instances = 1u;
    first = 0u;
    base_instance = 0u;
#if TYN_WALLS_SUN
    eye_inside = 0; /* the light pass looks the ray's entry into the box up itself */
#else
    vec3 e = uCamPos - uLightPos;
    float v = textureLod(uCubeRaw, vec4(e, float(uMapLayer)), 0.0).r;
    eye_inside = v >= 1.0 || length(e) < v * uShadowFar ? 1 : 0;
#endif
}
#endif
