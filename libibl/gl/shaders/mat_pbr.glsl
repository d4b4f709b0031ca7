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
// A white metal (F0 = 1) in a constant probe 1 gives FssEss + Fms Ems =
// Ess + (1 - Ess) = 1 with multiscatter: the white furnace.
uniform samplerCube uGgxChain;
uniform float uChainMaxLod;  // levels - 1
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

vec3 shade(Surface s) {
    vec3 base = uBaseColor;
    float metallic = uMetallic, p = uRoughness;
#ifdef IBL_BASE_COLOR_TEX
    base *= texture(uBaseColorTex, s.uv).rgb;
#endif
#ifdef IBL_METAL_ROUGH_TEX
    vec4 mr = texture(uMetalRoughTex, s.uv);
    p *= mr.g;
    metallic *= mr.b;
#endif
    vec3 n = s.N;
#ifdef IBL_NORMAL_TEX
    if (s.T != vec3(0.0)) {
        vec3 t = texture(uNormalTex, s.uv).xyz * 2.0 - 1.0;
        t.xy *= uNormalScale;
        n = normalize(mat3(s.T, s.B, s.N) * t);
    }
#endif
    p = clamp(p, 0.0, 1.0);
    float NoV = clamp(dot(n, s.V), 1e-4, 1.0);
    vec3 r = reflect(-s.V, n);
    vec2 ab = texture(uDfg, vec2(NoV, p)).rg;
    vec3 F0 = mix(vec3(0.04), base, metallic);
    vec3 cDiff = base * (1.0 - metallic);
    vec3 spec = envCubeLod(uGgxChain, r, p * uChainMaxLod);
    vec3 irr = shIrradiance(n) * (1.0 / 3.14159265358979);
    vec3 FssEss = F0 * ab.x + ab.y;
    vec3 lo;
    if (uMultiscatter) {
        float Ess = ab.x + ab.y;
        float Ems = 1.0 - Ess;
        vec3 Favg = F0 + (1.0 - F0) / 21.0;
        vec3 Fms = FssEss * Favg / (1.0 - Ems * Favg);
        vec3 kD = cDiff * (1.0 - FssEss - Fms * Ems);
        lo = FssEss * spec + (Fms * Ems + kD) * irr;
    } else {
        lo = FssEss * spec + cDiff * (1.0 - FssEss) * irr;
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
