// pbr: glTF 2.0 metallic-roughness under the probe (after sh_irradiance.glsl).
//   base = base_color (x texture), metallic, p = roughness (x texture G, B)
//   c_diff = base (1 - metallic),  F0 = mix(0.04, base, metallic)
//   (A, B) = DFG(n.v, p): the library's table (ibl/dfg.h, docs/dfg.md):
//     the split-sum scale and bias of F0 for GGX D, height-correlated
//     Smith G and Schlick F, so F0 A + B = integral f (n.l) dl
//   S_p(r) = the library's GGX chain read at r = 2 (n.v) n - v, lod p (M - 1)
//   E(n) = the SH irradiance (order 2)
//   FssEss = F0 A + B
//   multiscatter on (Fdez-Aguera 2019, eqs. for IBL):
//     Ess = A + B, Ems = 1 - Ess, Favg = F0 + (1 - F0) / 21,
//     Fms = FssEss Favg / (1 - Ems Favg),  kD = c_diff (1 - FssEss - Fms Ems)
//     Lo = FssEss S_p(r) + (Fms Ems + kD) E(n) / pi
//   multiscatter off: Lo = FssEss S_p(r) + c_diff (1 - FssEss) E(n) / pi
//     (the energy the single-scattering specular reflects is not diffused)
//   then Lo = mix(Lo, Lo * ao, occlusion_strength) + emissive.
// specular "fis" (IBL_PBR_FIS) replaces the split product FssEss S_p(r) by
// the single-scattering integral itself, I = integral D V F L(l) (n.l) dl
// (V = G / (4 n.l n.v), height-correlated Smith; F Schlick with F0),
// estimated per pixel by filtered importance sampling (Krivanek & Colbert,
// GPU Gems 3 ch. 20, 2007; Filament's FIS): N Hammersley points u_i,
//   h_i ~ D(h) (n.h): cos t = sqrt((1 - u1) / (1 + (a^2 - 1) u1)), phi = 2 pi u2
//   l_i = 2 (v.h_i) h_i - v,  pdf_i = D(h_i) (n.h_i) / (4 v.h_i)
//   I ~ (1/N) sum over n.l_i > 0 of L_lod(l_i) F 4 V (n.l_i) (v.h_i) / (n.h_i)
//   L_lod: the radiance cube's area-averaged mip chain (the library's
//   products, no GL mipmap generation) at lod_i = 0.5 log2(O_s / O_p) + 0.5,
//   O_s = 1 / (N pdf_i) the sample's solid angle, O_p = 4 pi / (6 N0^2)
//   level 0's mean texel: each sample reads the radiance averaged over about
//   twice its share of the lobe, so few samples give a smooth, slightly
//   blurred estimate (that blur is the mode's bias; it falls as N grows).
//   The bias 0.5 (a footprint of 2 O_s) was measured against the reference
//   (copper, p = 0.5, forest / sunrise / studio, relMSE at N = 64, 256,
//   1024): +0 gives 3.1e-3 / 1.6e-3 / 5.8e-4 on forest but 1.2e-2 at 1024
//   on sunrise's sun; +1 (Colbert & Krivanek's, Filament's) 1.1e-2 / 3.6e-3
//   / 9.2e-4 and 1.1e-2; +0.5 4.9e-3 / 1.9e-3 / 5.2e-4 and 9.7e-3.
// The diffuse and multiscatter terms are those above (FssEss from the table).
// A normal with n.v < 1e-4 is first bent towards v to n.v = 2e-4 (both
// modes; the reference renderer's rule, reference.cpp bend).
// A white metal (F0 = 1) in a constant probe 1 gives FssEss + Fms Ems =
// Ess + (1 - Ess) = 1 with multiscatter: the white furnace.
#ifndef IBL_PBR_FIS
uniform samplerCube uGgxChain;
uniform float uChainMaxLod;  // levels - 1
#endif
uniform sampler2D uDfg;
uniform vec3 uBaseColor;
uniform float uMetallic;
uniform float uRoughness;
uniform bool uMultiscatter;  // both sides are cheap arithmetic
uniform vec3 uEmissive;
uniform float uNormalScale;
uniform float uOcclusionStrength;
// The glTF textures a draw has are compile-time choices (IBL_BASE_COLOR_TEX,
// IBL_METAL_ROUGH_TEX, IBL_NORMAL_TEX, IBL_OCCLUSION_TEX, IBL_EMISSIVE_TEX):
// llvmpipe runs both sides of a branch on a uniform under a mask, so an
// absent texture behind `if (uniform)` would still be sampled.
uniform sampler2D uBaseColorTex, uMetalRoughTex, uNormalTex, uOcclusionTex, uEmissiveTex;

#ifdef IBL_PBR_FIS
uniform samplerCube uRadianceChain;
uniform float uRadianceMaxLod;    // levels - 1
uniform float uTexelSolidAngle;   // O_p = 4 pi / (6 N0^2)
uniform int uFisSamples;          // N

vec3 fisSpecular(vec3 n, vec3 v, float NoV, vec3 F0, float p) {
    const float kPi = 3.14159265358979;
    float a = max(p * p, 1e-3);  // alpha = p^2; the floor keeps D finite (a mirror's samples all give h = n)
    float a2 = a * a;
    vec3 up = abs(n.z) < 0.999 ? vec3(0.0, 0.0, 1.0) : vec3(1.0, 0.0, 0.0);
    vec3 tx = normalize(cross(up, n));
    vec3 ty = cross(n, tx);
    uint count = uint(uFisSamples);
    float invN = 1.0 / float(count);
    float visV = NoV * NoV * (1.0 - a2) + a2;
    vec3 sum = vec3(0.0);
    for (uint i = 0u; i < count; ++i) {
        vec2 u = vec2((float(i) + 0.5) * invN, float(bitfieldReverse(i)) * 2.3283064365386963e-10);
        float cosT = sqrt((1.0 - u.x) / (1.0 + (a2 - 1.0) * u.x));
        float sinT = sqrt(max(0.0, 1.0 - cosT * cosT));
        float phi = 2.0 * kPi * u.y;
        vec3 h = tx * (sinT * cos(phi)) + ty * (sinT * sin(phi)) + n * cosT;
        float VoH = dot(v, h);
        vec3 l = 2.0 * VoH * h - v;
        float NoL = dot(n, l);
        if (NoL <= 0.0 || VoH <= 0.0) continue;
        // D(h) from u1 directly: (n.h)^2 (a^2 - 1) + 1 = a^2 / q, q = 1 + (a^2 - 1) u1,
        // so D = q^2 / (pi a^2), without the cancellation of the first form at tiny a
        float q = 1.0 + (a2 - 1.0) * u.x;
        float pdf = q * q * cosT / (kPi * a2 * 4.0 * VoH);
        float lod = clamp(0.5 * log2(invN / (pdf * uTexelSolidAngle)) + 0.5, 0.0, uRadianceMaxLod);
        float vis = 0.5 / (NoV * sqrt(NoL * NoL * (1.0 - a2) + a2) + NoL * sqrt(visV));
        vec3 F = F0 + (1.0 - F0) * pow(1.0 - VoH, 5.0);
        sum += envCubeLod(uRadianceChain, l, lod) * F * (4.0 * vis * NoL * VoH / cosT);
    }
    return sum * invN;
}
#endif

// The material's inputs at a fragment (textures applied, normal bent).
struct PbrInputs {
    vec3 base;
    float metallic, p;
    vec3 n;
    float NoV;
};
PbrInputs pbrInputs(Surface s) {
    PbrInputs q;
    q.base = uBaseColor;
    q.metallic = uMetallic;
    q.p = uRoughness;
#ifdef IBL_BASE_COLOR_TEX
    q.base *= texture(uBaseColorTex, s.uv).rgb;
#endif
#ifdef IBL_METAL_ROUGH_TEX
    vec4 mr = texture(uMetalRoughTex, s.uv);
    q.p *= mr.g;
    q.metallic *= mr.b;
#endif
    q.n = s.N;
#ifdef IBL_NORMAL_TEX
    if (s.T != vec3(0.0)) {
        vec3 t = texture(uNormalTex, s.uv).xyz * 2.0 - 1.0;
        t.xy *= uNormalScale;
        q.n = normalize(mat3(s.T, s.B, s.N) * t);
    }
#endif
    q.p = clamp(q.p, 0.0, 1.0);
    // a normal facing away from the viewer (interpolated or mapped normals at
    // silhouettes) is bent towards v to n.v = 2e-4, as the reference does
    float nv0 = dot(q.n, s.V);
    if (nv0 < 1e-4) q.n = normalize(q.n + (2e-4 - nv0) * s.V);
    q.NoV = clamp(dot(q.n, s.V), 1e-4, 1.0);
    return q;
}

// A light of irradiance E from l: the glTF 2.0 BRDF (Appendix B),
//   f = (1 - F) c_diff / pi + F D V,  Lo = f E max(0, n.l),
//   F = F0 + (1 - F0) (1 - v.h)^5, D GGX with alpha = max(p^2, 1e-3),
//   V = 0.5 / (n.l sqrt((n.v)^2 (1 - a^2) + a^2) + n.v sqrt((n.l)^2 (1 - a^2) + a^2)).
vec3 direct(Surface s, vec3 l, vec3 E) {
    PbrInputs q = pbrInputs(s);
    float NoL = dot(q.n, l);
    if (NoL <= 0.0) return vec3(0.0);
    vec3 h = normalize(l + s.V);
    float NoH = max(dot(q.n, h), 0.0), VoH = max(dot(s.V, h), 0.0);
    float a = max(q.p * q.p, 1e-3), a2 = a * a;
    float dq = NoH * NoH * (a2 - 1.0) + 1.0;
    float D = a2 / (3.14159265358979 * dq * dq);
    float V = 0.5 / (NoL * sqrt(q.NoV * q.NoV * (1.0 - a2) + a2) + q.NoV * sqrt(NoL * NoL * (1.0 - a2) + a2));
    vec3 F0 = mix(vec3(0.04), q.base, q.metallic);
    vec3 F = F0 + (1.0 - F0) * pow(1.0 - VoH, 5.0);
    vec3 cDiff = q.base * (1.0 - q.metallic);
    return ((1.0 - F) * cDiff * (1.0 / 3.14159265358979) + F * D * V) * E * NoL;
}

vec3 shade(Surface s) {
    PbrInputs q = pbrInputs(s);
    vec3 base = q.base, n = q.n;
    float metallic = q.metallic, p = q.p, NoV = q.NoV;
    vec2 ab = texture(uDfg, vec2(NoV, p)).rg;
    vec3 F0 = mix(vec3(0.04), base, metallic);
    vec3 cDiff = base * (1.0 - metallic);
    vec3 irr = shIrradiance(n) * (1.0 / 3.14159265358979);
    vec3 FssEss = F0 * ab.x + ab.y;
#ifdef IBL_PBR_FIS
    vec3 specSs = fisSpecular(n, s.V, NoV, F0, p);
#else
    vec3 specSs = FssEss * envCubeLod(uGgxChain, reflect(-s.V, n), p * uChainMaxLod);
#endif
    vec3 lo;
    if (uMultiscatter) {
        float Ess = ab.x + ab.y;
        float Ems = 1.0 - Ess;
        vec3 Favg = F0 + (1.0 - F0) / 21.0;
        vec3 Fms = FssEss * Favg / (1.0 - Ems * Favg);
        vec3 kD = cDiff * (1.0 - FssEss - Fms * Ems);
        lo = specSs + (Fms * Ems + kD) * irr;
    } else {
        lo = specSs + cDiff * (1.0 - FssEss) * irr;
    }
#ifdef IBL_OCCLUSION_TEX
    lo = mix(lo, lo * texture(uOcclusionTex, s.uv).r, uOcclusionStrength);
#endif
    vec3 e = uEmissive;
#ifdef IBL_EMISSIVE_TEX
    e *= texture(uEmissiveTex, s.uv).rgb;
#endif
    return lo + e;
}
