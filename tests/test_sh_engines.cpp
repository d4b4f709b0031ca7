// Engine SH forms (ibl/sh_engines.h) evaluated by each engine's own shader
// formula, written here from the engine's shader source:
//   Filament  Irradiance_SphericalHarmonics (shaders/src/light_indirect.fs):
//             iblSH[0] + iblSH[1] n.y + iblSH[2] n.z + iblSH[3] n.x
//             + iblSH[4] n.y n.x + iblSH[5] n.y n.z + iblSH[6] (3 n.z^2 - 1)
//             + iblSH[7] n.z n.x + iblSH[8] (n.x^2 - n.y^2)     = E / pi
//   Unity     ShadeSH9 (UnityCG.cginc): SHEvalLinearL0L1 + SHEvalLinearL2,
//             dot(SHAr, (n, 1)) + dot(SHBr, n.xyzz * n.yzzx) + SHC.r (x^2 - y^2)
//             at Unity's world normal                                = E / pi
//   glTF      EXT_lights_image_based as Babylon.js reads it
//             (EXT_lights_image_based.ts: SphericalHarmonics.FromArray,
//             scaleInPlace(intensity), convertIrradianceToLambertianRadiance
//             = 1/pi; sphericalPolynomial.ts SH3ylmBasisConstants with the
//             Condon-Shortley signs and SH3ylmBasisTrigonometricTerms):
//             sum g_k B_k(n)                                        = E
// against the library's irradiance of the same probe, E(w) / pi with Unity's
// d = (-w.x, w.y, w.z), and against the closed form of a linear probe
// (CONVENTIONS.md: E(n) = pi a + (2 pi / 3) b.n).
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <numbers>
#include <random>

#include <nlohmann/json.hpp>

#include "ibl/sh.h"
#include "ibl/sh_engines.h"
#include "ibl/synth.h"

using namespace ibl;

namespace {

constexpr double kPi = std::numbers::pi;

dvec3 fibonacciDirection(int k, int n) {
    const double z = 1.0 - (2.0 * k + 1.0) / n, r = std::sqrt(1.0 - z * z), phi = k * kPi * (3.0 - std::sqrt(5.0));
    return {r * std::cos(phi), r * std::sin(phi), z};
}

// Babylon.js' basis B_k(n) = SH3ylmBasisConstants[k] * SH3ylmBasisTrigonometricTerms[k](n),
// written from its source, not from ours.
Rgb babylonIrradiance(const std::array<Rgb, 9>& g, const dvec3& n) {
    const double c[9] = {std::sqrt(1 / (4 * kPi)),   -std::sqrt(3 / (4 * kPi)),  std::sqrt(3 / (4 * kPi)),
                         -std::sqrt(3 / (4 * kPi)),  std::sqrt(15 / (4 * kPi)),  -std::sqrt(15 / (4 * kPi)),
                         std::sqrt(5 / (16 * kPi)),  -std::sqrt(15 / (4 * kPi)), std::sqrt(15 / (16 * kPi))};
    const double t[9] = {1.0,       n.y,       n.z, n.x, n.x * n.y, n.y * n.z, 3.0 * n.z * n.z - 1.0,
                         n.x * n.z, n.x * n.x - n.y * n.y};
    Rgb r{0, 0, 0};
    for (int k = 0; k < 9; ++k)
        for (int ch = 0; ch < 3; ++ch) r[ch] += g[k][ch] * c[k] * t[k];
    return r;
}

Rgb filamentIrradiance(const std::array<Rgb, 9>& sh, const dvec3& n) {
    const double b[9] = {1.0,       n.y,       n.z, n.x, n.y * n.x, n.y * n.z, 3.0 * n.z * n.z - 1.0,
                         n.z * n.x, n.x * n.x - n.y * n.y};
    Rgb r{0, 0, 0};
    for (int k = 0; k < 9; ++k)
        for (int ch = 0; ch < 3; ++ch) r[ch] += sh[k][ch] * b[k];
    return r;
}

double dot4(const std::array<double, 4>& a, double x, double y, double z, double w) {
    return a[0] * x + a[1] * y + a[2] * z + a[3] * w;
}
Rgb shadeSH9(const UnitySh& u, const dvec3& d) {
    const double bx = d.x * d.y, by = d.y * d.z, bz = d.z * d.z, bw = d.z * d.x, c = d.x * d.x - d.y * d.y;
    const std::array<double, 4>* a[3] = {&u.SHAr, &u.SHAg, &u.SHAb};
    const std::array<double, 4>* b[3] = {&u.SHBr, &u.SHBg, &u.SHBb};
    Rgb r{};
    for (int ch = 0; ch < 3; ++ch)
        r[ch] = dot4(*a[ch], d.x, d.y, d.z, 1.0) + dot4(*b[ch], bx, by, bz, bw) + u.SHC[ch] * c;
    return r;
}

// Order-2 radiance SH of a smooth synthetic probe: `ibl synth sh` with a
// random band 0-2 function (positive enough to be a radiance), projected.
ShRgb smoothProbeSh() {
    std::mt19937_64 rng(5);
    std::uniform_real_distribution<double> u(-0.3, 0.3);
    SynthParams p = synthDefaults(SynthKind::sh);
    p.sh.assign(9, Rgb{});
    for (int k = 0; k < 9; ++k)
        for (int ch = 0; ch < 3; ++ch) p.sh[k][ch] = k == 0 ? 2.0 + 0.5 * ch : u(rng);
    const Image img = synthesize(SynthKind::sh, p, Layout::latlong, 256).value();
    return shProject(img, Layout::latlong, 2).value().coefficients;
}

// L = a + b.w with b along our +X (Unity's -X), and its projected SH.
SynthParams linearProbe() {
    SynthParams p = synthDefaults(SynthKind::linear);
    p.value = {1.0, 1.0, 1.0};
    p.gradient = {0.5, 0.25, 0.1};
    p.direction = {1, 0, 0};
    return p;
}
ShRgb linearProbeSh(const SynthParams& p) {
    const Image img = synthesize(SynthKind::linear, p, Layout::latlong, 512).value();
    return shProject(img, Layout::latlong, 2).value().coefficients;
}

void expectRelNear(const Rgb& got, const Rgb& want, double rel, const char* what, int k) {
    for (int ch = 0; ch < 3; ++ch)
        EXPECT_NEAR(got[ch], want[ch], rel * std::fabs(want[ch])) << what << " direction " << k << " channel " << ch;
}

}  // namespace

TEST(ShEngines, FilamentShaderGivesIrradianceOverPi) {
    const ShRgb c = smoothProbeSh();
    const std::array<Rgb, 9> f = shToFilament(c, 2);
    for (int k = 0; k < 50; ++k) {
        const dvec3 n = fibonacciDirection(k, 50);
        Rgb e = shEvaluateIrradiance(c, 2, n);
        for (double& v : e) v /= kPi;
        expectRelNear(filamentIrradiance(f, n), e, 1e-4, "filament", k);
    }
    // The JSON carries the same numbers.
    const nlohmann::json j = nlohmann::json::parse(shToFilamentJson(c, 2));
    ASSERT_EQ(j["coefficients"].size(), 9u);
    EXPECT_EQ(j["coefficients"][6][1].get<double>(), f[6][1]);
}

TEST(ShEngines, UnityShadeSH9GivesIrradianceOverPiInUnityAxes) {
    const ShRgb c = smoothProbeSh();
    const UnitySh u = shToUnity(c, 2);
    EXPECT_EQ(u.SHC[3], 1.0);
    for (int k = 0; k < 50; ++k) {
        const dvec3 w = fibonacciDirection(k, 50), d{-w.x, w.y, w.z};  // Unity's direction of our w
        Rgb e = shEvaluateIrradiance(c, 2, w);
        for (double& v : e) v /= kPi;
        expectRelNear(shadeSH9(u, d), e, 1e-4, "unity", k);
    }
}

// A linear probe L = a + b.w, b along our +X (Unity's -X): ShadeSH9 at Unity's
// d gives a + (2/3) b.(-d.x, d.y, d.z), the closed form over pi. The probe
// is synthesized (texel averages) and projected: the SH of a linear function
// is exact to the midpoint rule, O(1e-5) at 512 x 256.
TEST(ShEngines, UnityAndFilamentOnALinearProbeMatchTheClosedForm) {
    const SynthParams p = linearProbe();
    const ShRgb c = linearProbeSh(p);
    const UnitySh u = shToUnity(c, 2);
    const std::array<Rgb, 9> f = shToFilament(c, 2);
    for (int k = 0; k < 50; ++k) {
        const dvec3 w = fibonacciDirection(k, 50), d{-w.x, w.y, w.z};
        Rgb want{};
        for (int ch = 0; ch < 3; ++ch) want[ch] = p.value[ch] + (2.0 / 3.0) * p.gradient[ch] * w.x;
        expectRelNear(shadeSH9(u, d), want, 1e-4, "unity", k);
        expectRelNear(filamentIrradiance(f, w), want, 1e-4, "filament", k);
    }
}

// glTF: Babylon.js' evaluation of irradianceCoefficients at 50 normals is
// the library's irradiance of the same SH (glTF's axes are ours).
TEST(ShEngines, GltfIrradianceCoefficientsEvaluateToIrradianceInBabylonsBasis) {
    const ShRgb c = smoothProbeSh();
    const std::array<Rgb, 9> g = shToGltf(c, 2);
    for (int k = 0; k < 50; ++k) {
        const dvec3 n = fibonacciDirection(k, 50);
        expectRelNear(babylonIrradiance(g, n), shEvaluateIrradiance(c, 2, n), 1e-9, "gltf", k);
    }
    const nlohmann::json j = nlohmann::json::parse(shToGltfJson(c, 2));
    ASSERT_EQ(j["irradianceCoefficients"].size(), 9u);
    EXPECT_EQ(j["irradianceCoefficients"][3][2].get<double>(), g[3][2]);
}

// The closed forms: a linear probe along +X (E = pi a + (2 pi / 3) b.n, at
// 60 normals, 1e-4 as for the other engines) and a constant probe
// (E = pi c: only g0 = pi c sqrt(4 pi), every other coefficient zero).
TEST(ShEngines, GltfOnLinearAndConstantProbesMatchTheClosedForm) {
    const SynthParams p = linearProbe();
    const std::array<Rgb, 9> g = shToGltf(linearProbeSh(p), 2);
    for (int k = 0; k < 60; ++k) {
        const dvec3 n = fibonacciDirection(k, 60);
        Rgb want{};
        for (int ch = 0; ch < 3; ++ch) want[ch] = kPi * p.value[ch] + (2.0 * kPi / 3.0) * p.gradient[ch] * n.x;
        expectRelNear(babylonIrradiance(g, n), want, 1e-4, "gltf linear", k);
    }
    // +X gradient: Babylon's l11 term is -sqrt(3/(4pi)) x, so its coefficient is negative
    EXPECT_LT(g[3][0], 0.0);
    ShRgb constant(9, Rgb{0, 0, 0});
    constant[0] = {2.0 * std::sqrt(4 * kPi), 0, 0};  // L = 2: L00 = sqrt(4 pi) L
    const std::array<Rgb, 9> gc = shToGltf(constant, 2);
    EXPECT_NEAR(gc[0][0], kPi * 2.0 * std::sqrt(4 * kPi), 1e-12);
    EXPECT_NEAR(babylonIrradiance(gc, {0, 1, 0})[0], 2.0 * kPi, 1e-12);
}
