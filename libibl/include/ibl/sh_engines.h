// Order-2 SH irradiance in the exact forms engines read (`ibl sh --format
// filament|unity`; three.js is sh.h's shToThreeJs), each documented with the
// engine's own shader formula. Input: radiance coefficients in ibl's basis
// (sh.h, CONVENTIONS.md); bands above 2 are dropped, missing ones are zero.
//
// Axes. Filament's world is right-handed with +Y up, as ours: its shader
// evaluates the coefficients at world normals, so they are ours (no
// rotation; a probe authored in Filament world directions). Unity's world is
// left-handed with +Y up, +Z forward and +X right, where ours has right = -X
// (CONVENTIONS.md: F = +Z, U = +Y, R = -X): the same forward, up and right
// are Unity's d = (-x, y, z), a mirror of x, applied to the SH
// (shRotate with diag(-1, 1, 1)) before the constants are folded in.
#pragma once
#include <array>
#include <string>

#include "ibl/sh.h"

namespace ibl {

// Filament: cmgen --sh-shader (CubemapSH::computeSH with the truncated
// cosine, then preprocessSHForShader), what IndirectLight::Builder::
// irradiance(3, sh) takes; the shader (Irradiance_SphericalHarmonics) gives
// the diffuse irradiance divided by pi,
//   E(n) / pi = f0 + f1 y + f2 z + f3 x + f4 y x + f5 y z + f6 (3 z^2 - 1)
//               + f7 z x + f8 (x^2 - y^2),
// so f_k = c_k A_l L_lm / pi with Sloan's polynomial constants c = 1/(2
// sqrt(pi)), sqrt(3)/(2 sqrt(pi)) x3, sqrt(15)/(2 sqrt(pi)) x2, sqrt(5)/(4
// sqrt(pi)), sqrt(15)/(2 sqrt(pi)), sqrt(15)/(4 sqrt(pi)). Filament's basis
// carries the Condon-Shortley phase (its Y1-1 = -sqrt(3/(4pi)) y, and the
// same sign on Y11, Y2-1, Y21) and preprocessSHForShader multiplies by the
// same signed constants, so the signs cancel and f is in terms of ours.
std::array<Rgb, 9> shToFilament(const ShRgb& c, int order);
// {"format": "filament-sh-shader", "quantity": ..., "evaluates": ...,
//  "coefficients": [[r,g,b] x 9]}
std::string shToFilamentJson(const ShRgb& c, int order, int indent = -1);

// Unity: the seven float4 shader constants unity_SHAr, SHAg, SHAb, SHBr,
// SHBg, SHBb, SHC (SphericalHarmonicsL2 as the engine uploads it), which
// UnityCG.cginc's ShadeSH9 evaluates at a unit Unity world normal d,
// d4 = (d.x, d.y, d.z, 1):
//   ShadeSH9(d).r = dot(SHAr, d4) + dot(SHBr, d.xyzz * d.yzzx) + SHC.r (d.x^2 - d.y^2)
// (g, b alike) = the diffuse irradiance divided by pi at our w = (-d.x, d.y,
// d.z). SHC.w is 1 (unused by ShadeSH9).
struct UnitySh {
    std::array<double, 4> SHAr, SHAg, SHAb, SHBr, SHBg, SHBb, SHC;
};
glm::dmat3 unityFromOurs();  // diag(-1, 1, 1): Unity's direction of our w (its own inverse)
UnitySh shToUnity(const ShRgb& c, int order);
// {"format": "unity-sh-constants", "evaluates": ..., "axes": ...,
//  "unity_SHAr": [x, y, z, w], ..., "unity_SHC": [r, g, b, 1]}
std::string shToUnityJson(const ShRgb& c, int order, int indent = -1);

// glTF EXT_lights_image_based `irradianceCoefficients` (9 x 3). The
// extension's README only says "spherical harmonic coefficients for
// irradiance up to l=2"; the implementation that ships it, Babylon.js
// (loaders/glTF/2.0/Extensions/EXT_lights_image_based.ts), reads the array
// with SphericalHarmonics.FromArray, scales it by `intensity`, divides it by
// pi (convertIrradianceToLambertianRadiance) and evaluates Babylon's basis
// (Maths/sphericalPolynomial.ts: SH3ylmBasisConstants, which carry the
// Condon-Shortley sign on l1_1, l11, l2_1 and l21), so the array is the
// irradiance E_lm = A_l L_lm in that signed orthonormal basis:
//   E(n) = sum_k g_k B_k(n),
//   B = 1/(2 sqrt(pi)), -sqrt(3/(4pi)) y, sqrt(3/(4pi)) z, -sqrt(3/(4pi)) x,
//       sqrt(15/(4pi)) x y, -sqrt(15/(4pi)) y z, sqrt(5/(16pi)) (3 z^2 - 1),
//       -sqrt(15/(4pi)) x z, sqrt(15/(16pi)) (x^2 - y^2),
// and the renderer's diffuse light is intensity E(n) / pi. So g_k = s_k A_l
// L_lm with s_k = -1 for k = 1, 3, 5, 7 (ours has no Condon-Shortley
// phase), in glTF's world axes, which are ours (right-handed, +Y up; light
// `rotation` identity). Babylon's default left-handed scene mirrors the
// glTF root by x -> -x, cube maps and SH alike; a right-handed Babylon scene
// (useRightHandedSystem) evaluates at glTF normals as written.
std::array<Rgb, 9> shToGltf(const ShRgb& c, int order);
// {"format": "gltf-EXT_lights_image_based", "evaluates": ...,
//  "irradianceCoefficients": [[r,g,b] x 9]}
std::string shToGltfJson(const ShRgb& c, int order, int indent = -1);

}  // namespace ibl
