// Real SH: the CONVENTIONS table, orthonormality, Lambert coefficients;
// zonal kernels against quadrature, windows, rotation, JSON and the engine
// export forms.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include <glm/matrix.hpp>
#include <nlohmann/json.hpp>

#include "ibl/orient.h"
#include "ibl/sh.h"
#include "test_util.h"

using namespace ibl;

namespace {
constexpr double kPi = std::numbers::pi;
using test::gaussLegendre;
using test::legendreP;

dvec3 randomDirection(std::mt19937_64& rng) {
    std::uniform_real_distribution<double> u(-1.0, 1.0), p(0.0, 2.0 * kPi);
    double z = u(rng), phi = p(rng), s = std::sqrt(1.0 - z * z);
    return {s * std::cos(phi), s * std::sin(phi), z};
}

// Bands 0-2 as a function of the constant set: the literal 6-digit table
// or the exact constants it rounds.
struct Band2 {
    double c0, c1, c2, c20, c22;
};
constexpr Band2 kTable{0.282095, 0.488603, 1.092548, 0.315392, 0.546274};
const Band2 kExact{0.5 * std::sqrt(1.0 / kPi), std::sqrt(3.0 / (4.0 * kPi)), 0.5 * std::sqrt(15.0 / kPi),
                   0.25 * std::sqrt(5.0 / kPi), 0.25 * std::sqrt(15.0 / kPi)};

std::vector<double> band2(const Band2& c, const dvec3& w) {
    double x = w.x, y = w.y, z = w.z;
    return {c.c0,         c.c1 * y,    c.c1 * z, c.c1 * x, c.c2 * x * y, c.c2 * y * z, c.c20 * (3 * z * z - 1),
            c.c2 * x * z, c.c22 * (x * x - y * y)};
}

}  // namespace

TEST(SH, CountAndIndex) {
    EXPECT_EQ(shCount(0), 1);
    EXPECT_EQ(shCount(2), 9);
    EXPECT_EQ(shCount(8), 81);
    EXPECT_EQ(shIndex(1, -1), 1);
    EXPECT_EQ(shIndex(2, 2), 8);
    EXPECT_EQ(shEvaluate(3, dvec3(0, 0, 1)).size(), 16u);
}

// The table has 6 significant digits: its constants are within 5e-7 of
// the exact ones and |polynomial| <= 3, so 2e-6 bounds the table's own error.
TEST(SH, Bands012MatchConventionsTable) {
    std::mt19937_64 rng(7);
    for (int n = 0; n < 1000; ++n) {
        dvec3 w = randomDirection(rng);
        std::vector<double> y = shEvaluate(2, w);
        std::vector<double> table = band2(kTable, w), exact = band2(kExact, w);
        for (int k = 0; k < 9; ++k) {
            EXPECT_NEAR(y[k], table[k], 2e-6) << "k=" << k;
            EXPECT_NEAR(y[k], exact[k], 1e-12) << "k=" << k;
        }
    }
}

TEST(SH, SignConventionAtAxes) {
    std::vector<double> px = shEvaluate(2, {1, 0, 0}), py = shEvaluate(2, {0, 1, 0}), pz = shEvaluate(2, {0, 0, 1});
    EXPECT_GT(px[shIndex(1, 1)], 0.48);
    EXPECT_GT(py[shIndex(1, -1)], 0.48);
    EXPECT_GT(pz[shIndex(1, 0)], 0.48);
    EXPECT_NEAR(py[shIndex(1, 0)], 0.0, 1e-15);  // +Y up, yet Y10 follows z
    EXPECT_NEAR(px[shIndex(2, 2)], kExact.c22, 1e-12);
    EXPECT_NEAR(py[shIndex(2, 2)], -kExact.c22, 1e-12);
}

// Gauss-Legendre in z with 24 nodes (exact for polynomials of degree 47 in
// z) times 64 uniform phi nodes (exact for trigonometric degree < 64): the
// products Y_a Y_b of orders <= 8 are integrated exactly, so the Gram
// matrix must be the identity to rounding (1e-10 is generous).
TEST(SH, OrthonormalToOrder8) {
    const int order = 8, nk = shCount(order), nz = 24, nphi = 64;
    std::vector<double> zs, zw;
    gaussLegendre(nz, zs, zw);
    std::vector<double> gram(static_cast<size_t>(nk) * nk, 0.0), y(nk);
    for (int a = 0; a < nz; ++a) {
        double s = std::sqrt(1.0 - zs[a] * zs[a]);
        for (int b = 0; b < nphi; ++b) {
            double phi = 2.0 * kPi * (b + 0.5) / nphi, wgt = zw[a] * 2.0 * kPi / nphi;
            shEvaluate(order, {s * std::cos(phi), s * std::sin(phi), zs[a]}, y.data());
            for (int i = 0; i < nk; ++i)
                for (int j = 0; j <= i; ++j) gram[i * nk + j] += wgt * y[i] * y[j];
        }
    }
    for (int i = 0; i < nk; ++i)
        for (int j = 0; j <= i; ++j) EXPECT_NEAR(gram[i * nk + j], i == j ? 1.0 : 0.0, 1e-10) << i << "," << j;
}

// Zonal functions Y_l0(z) = sqrt((2l+1)/4pi) P_l(z) at high order: checks
// the recurrence against the plain Legendre recurrence up to order 32.
TEST(SH, ZonalMatchesLegendreToOrder32) {
    const int order = kShMaxOrder;
    for (double z : {-0.97, -0.3, 0.0, 0.41, 0.999}) {
        double s = std::sqrt(1 - z * z);
        std::vector<double> y = shEvaluate(order, {s * 0.6, s * 0.8, z});
        for (int l = 0; l <= order; ++l)
            EXPECT_NEAR(y[shIndex(l, 0)], std::sqrt((2.0 * l + 1) / (4 * kPi)) * legendreP(l, z), 1e-12) << "l=" << l;
    }
}

// Sectoral Y_ll = sqrt(2) K_ll (2l-1)!! sin^l cos(l phi), here at phi = 0
// on the equator: sqrt(2) sqrt((2l+1)/(4pi) / (2l)!) (2l-1)!!.
TEST(SH, SectoralMatchesClosedForm) {
    std::vector<double> y = shEvaluate(16, {1, 0, 0});
    for (int l = 1; l <= 16; ++l) {
        double df = 1.0, fact = 1.0;
        for (int k = 1; k <= 2 * l - 1; k += 2) df *= k;
        for (int k = 2; k <= 2 * l; ++k) fact *= k;
        double expected = std::sqrt(2.0 * (2.0 * l + 1) / (4 * kPi) / fact) * df;
        EXPECT_NEAR(y[shIndex(l, l)], expected, 1e-12 * expected) << "l=" << l;
        EXPECT_NEAR(y[shIndex(l, -l)], 0.0, 1e-12);
    }
}

TEST(SH, LambertCoefficients) {
    EXPECT_NEAR(shLambertA(0), kPi, 1e-15);
    EXPECT_NEAR(shLambertA(1), 2 * kPi / 3, 1e-15);
    EXPECT_NEAR(shLambertA(2), kPi / 4, 1e-15);
    EXPECT_EQ(shLambertA(3), 0.0);
    EXPECT_NEAR(shLambertA(4), -kPi / 24, 1e-15);
    EXPECT_EQ(shLambertA(5), 0.0);
    EXPECT_NEAR(shLambertA(6), kPi / 64, 1e-15);  // 2pi / 40 * 5/16
}

// ---------------------------------------------------------------- zonal kernels

namespace {
// 2 pi integral_a^b K(t) P_l(t) dt by 200-point Gauss-Legendre on each of
// the given sub-intervals (a kernel peaked at t = 1 gets a short last piece).
double funkHecke(const std::function<double(double)>& K, int l, const std::vector<double>& cuts) {
    std::vector<double> x, w;
    gaussLegendre(200, x, w);
    double sum = 0.0;
    for (size_t s = 0; s + 1 < cuts.size(); ++s) {
        double a = cuts[s], b = cuts[s + 1], h = 0.5 * (b - a), c = 0.5 * (a + b);
        for (size_t i = 0; i < x.size(); ++i) sum += w[i] * h * K(c + h * x[i]) * legendreP(l, c + h * x[i]);
    }
    return 2.0 * kPi * sum;
}

std::vector<double> peakedCuts(double lo, double width) {
    std::vector<double> cuts{lo};
    for (double d = 64.0; d >= 1.0 / 64.0; d *= 0.5)
        if (1.0 - d * width > lo) cuts.push_back(1.0 - d * width);
    cuts.push_back(1.0);
    return cuts;
}
}  // namespace

// Phong (e+1)/(2pi) max(0,t)^e: the recurrence against quadrature on pieces
// of width ~1/e near t = 1 (200 nodes each: exact to ~1e-15 for these smooth
// pieces); 1e-12 absolute on band scales that are <= 1.
TEST(SHKernel, PhongMatchesQuadrature) {
    const int order = 16;
    for (double e : {0.0, 1.0, 4.5, 64.0, 1000.0}) {
        std::vector<double> k = shPhongZonal(e, order);
        auto K = [e](double t) { return t <= 0 ? 0.0 : (e + 1.0) / (2.0 * kPi) * std::pow(t, e); };
        for (int l = 0; l <= order; ++l) {
            double expected = funkHecke(K, l, peakedCuts(0.0, 1.0 / (e + 1.0)));
            EXPECT_NEAR(shZonalBandScale(l, k[l]), expected, 1e-12) << "e=" << e << " l=" << l;
        }
    }
}

// e = 1 is the clamped cosine divided by pi.
TEST(SHKernel, PhongExponentOneIsLambertOverPi) {
    std::vector<double> p = shPhongZonal(1.0, 12), lam = shLambertZonal(12);
    for (int l = 0; l <= 12; ++l) EXPECT_NEAR(p[l], lam[l] / kPi, 1e-15) << l;
}

// vMF k/(2pi(1-exp(-2k))) exp(k(t-1)): continued fraction against quadrature
// (the kernel is below exp(-64) outside the pieces' range for the large k).
TEST(SHKernel, VmfMatchesQuadrature) {
    const int order = 16;
    for (double kap : {0.0, 0.3, 5.0, 50.0, 2000.0}) {
        std::vector<double> k = shVmfZonal(kap, order);
        auto K = [kap](double t) {
            return kap == 0.0 ? 1.0 / (4.0 * kPi) : kap / (2.0 * kPi * -std::expm1(-2.0 * kap)) * std::exp(kap * (t - 1.0));
        };
        for (int l = 0; l <= order; ++l) {
            double expected = funkHecke(K, l, peakedCuts(-1.0, 1.0 / std::max(kap, 1.0)));
            EXPECT_NEAR(shZonalBandScale(l, k[l]), expected, 1e-12) << "k=" << kap << " l=" << l;
        }
    }
}

// Large sharpness tends to the identity: Lambda_l ~ exp(-l(l+1)/(2k)).
TEST(SHKernel, VmfLargeSharpnessAsymptotics) {
    const double kap = 1e6;
    std::vector<double> k = shVmfZonal(kap, 8);
    for (int l = 0; l <= 8; ++l)
        EXPECT_NEAR(shZonalBandScale(l, k[l]), std::exp(-l * (l + 1.0) / (2.0 * kap)), 1e-9) << l;
}

// The zonal convolution of a linear function a + b.w by a normalised lobe is
// a + Lambda_1 b.m (band 0 kept, band 1 scaled).
TEST(SHKernel, ConvolveZonalScalesBands) {
    ShRgb c(4, Rgb{0, 0, 0});
    c[0] = {2.0, 2.0, 2.0};
    c[3] = {0.5, 0.0, -0.5};
    std::vector<double> k = shVmfZonal(3.0, 1);
    ShRgb r = shConvolveZonal(c, 1, k);
    EXPECT_DOUBLE_EQ(r[0][0], 2.0);
    EXPECT_NEAR(r[3][0], 0.5 * shZonalBandScale(1, k[1]), 1e-15);
    // irradiance = Lambert convolution: A_0, A_1
    ShRgb e = shIrradiance(c, 1);
    EXPECT_NEAR(e[0][1], kPi * 2.0, 1e-14);
    EXPECT_NEAR(e[3][0], 2.0 * kPi / 3.0 * 0.5, 1e-14);
}

// ---------------------------------------------------------------- windows

TEST(SHWindow, KnownValues) {
    ShWindow h{ShWindowKind::hanning, 4.0}, z{ShWindowKind::lanczos, 4.0};
    EXPECT_DOUBLE_EQ(shWindowFactor(h, 8, 0), 1.0);
    EXPECT_NEAR(shWindowFactor(h, 8, 1), 0.5 * (1.0 + std::sqrt(0.5)), 1e-15);  // cos(pi/4)
    EXPECT_NEAR(shWindowFactor(h, 8, 2), 0.5, 1e-15);
    EXPECT_NEAR(shWindowFactor(h, 8, 3), 0.5 * (1.0 - std::sqrt(0.5)), 1e-15);
    EXPECT_EQ(shWindowFactor(h, 8, 4), 0.0);
    EXPECT_EQ(shWindowFactor(h, 8, 7), 0.0);
    EXPECT_DOUBLE_EQ(shWindowFactor(z, 8, 0), 1.0);
    EXPECT_NEAR(shWindowFactor(z, 8, 2), 2.0 / kPi, 1e-15);                      // sin(pi/2)/(pi/2)
    EXPECT_NEAR(shWindowFactor(z, 8, 1), std::sqrt(0.5) / (kPi / 4.0), 1e-15);   // sin(pi/4)/(pi/4)
    EXPECT_EQ(shWindowFactor(z, 8, 5), 0.0);
    // default width order + 1; none is 1 everywhere
    EXPECT_NEAR(shWindowFactor({ShWindowKind::hanning, 0.0}, 2, 1), 0.75, 1e-15);  // (1 + cos(pi/3)) / 2
    EXPECT_EQ(shWindowFactor({ShWindowKind::none, 0.0}, 2, 2), 1.0);
    EXPECT_EQ(parseShWindowKind("auto"), ShWindowKind::automatic);
    EXPECT_FALSE(parseShWindowKind("hamming"));
}

// ---------------------------------------------------------------- rotation

namespace {
ShRgb randomCoefficients(int order, std::mt19937_64& rng) {
    std::normal_distribution<double> g;
    ShRgb c(shCount(order));
    for (Rgb& v : c) v = {g(rng), g(rng), g(rng)};
    return c;
}

double maxAbs(const ShRgb& c) {
    double m = 0.0;
    for (const Rgb& v : c)
        for (double x : v) m = std::max(m, std::fabs(x));
    return m;
}
}  // namespace

// The definition: L'(w) = L(R^T w) evaluated directly, at every order up to
// 32; the recurrence is orthogonal so rounding stays ~1e-13 per band at order
// 8 and ~1e-10 at order 32 (values are O(sqrt(order)) sums of O(1) terms).
TEST(SHRotate, MatchesEvaluationAtRotatedDirections) {
    std::mt19937_64 rng(11);
    for (int order : {0, 1, 2, 3, 5, 8, 16, 32}) {
        ShRgb c = randomCoefficients(order, rng);
        dmat3 R = rotationYawPitchRollDeg(37.0, -71.0, 123.0);
        ShRgb r = shRotate(c, order, R);
        const double tol = (order <= 8 ? 1e-11 : 1e-9) * (order + 1);
        for (int n = 0; n < 50; ++n) {
            dvec3 w = randomDirection(rng);
            Rgb a = shEvaluateRadiance(r, order, w), b = shEvaluateRadiance(c, order, glm::transpose(R) * w);
            for (int ch = 0; ch < 3; ++ch) EXPECT_NEAR(a[ch], b[ch], tol) << "order " << order;
        }
    }
}

TEST(SHRotate, IdentityFullTurnAndComposition) {
    std::mt19937_64 rng(3);
    const int order = 8;
    ShRgb c = randomCoefficients(order, rng);
    ShRgb id = shRotate(c, order, dmat3(1.0));
    for (int k = 0; k < shCount(order); ++k)
        for (int ch = 0; ch < 3; ++ch) EXPECT_EQ(id[k][ch], c[k][ch]) << k;  // exact
    ShRgb full = shRotate(c, order, rotationYawPitchRollDeg(360.0, 360.0, 360.0));
    for (int k = 0; k < shCount(order); ++k)
        for (int ch = 0; ch < 3; ++ch) EXPECT_NEAR(full[k][ch], c[k][ch], 1e-12) << k;
    dmat3 r1 = rotationYawPitchRollDeg(10, 20, 30), r2 = rotationYawPitchRollDeg(-50, 5, 80);
    ShRgb two = shRotate(shRotate(c, order, r2), order, r1), one = shRotate(c, order, r1 * r2);
    for (int k = 0; k < shCount(order); ++k)
        for (int ch = 0; ch < 3; ++ch) EXPECT_NEAR(two[k][ch], one[k][ch], 1e-12) << k;
    // inverse: R^T undoes R
    ShRgb back = shRotate(shRotate(c, order, r1), order, glm::transpose(r1));
    for (int k = 0; k < shCount(order); ++k)
        for (int ch = 0; ch < 3; ++ch) EXPECT_NEAR(back[k][ch], c[k][ch], 1e-12) << k;
}

// A mirror (det -1) through the same definition.
TEST(SHRotate, MirrorMatchesEvaluation) {
    std::mt19937_64 rng(5);
    const int order = 6;
    ShRgb c = randomCoefficients(order, rng);
    dmat3 M = rotationYawPitchRollDeg(20, 30, 40) * mirrorMatrix("x").value();
    ShRgb r = shRotate(c, order, M);
    for (int n = 0; n < 50; ++n) {
        dvec3 w = randomDirection(rng);
        Rgb a = shEvaluateRadiance(r, order, w), b = shEvaluateRadiance(c, order, glm::transpose(M) * w);
        for (int ch = 0; ch < 3; ++ch) EXPECT_NEAR(a[ch], b[ch], 1e-11);
    }
}

// ---------------------------------------------------------------- JSON and exports

TEST(SHJson, RoundTripIsExact) {
    std::mt19937_64 rng(9);
    ShRgb c = randomCoefficients(4, rng);
    c[3] = {1.0 / 3.0, -0.0, 1e-300};
    std::string text = shToJson(c, 4);
    nlohmann::json j = nlohmann::json::parse(text);
    ASSERT_EQ(j.size(), 3u);  // exactly order, basis, coefficients
    EXPECT_EQ(j["order"], 4);
    EXPECT_EQ(j["basis"], "real-orthonormal-yup-v1");
    EXPECT_EQ(j["coefficients"].size(), 25u);
    EXPECT_EQ(text.substr(0, 10), "{\"order\":4");  // key order as CONVENTIONS writes it
    Result<ShJson> back = shFromJson(text);
    ASSERT_TRUE(back.ok()) << back.error().message;
    EXPECT_EQ(back->order, 4);
    for (int k = 0; k < 25; ++k)
        for (int ch = 0; ch < 3; ++ch) EXPECT_EQ(back->coefficients[k][ch], c[k][ch]) << k;
}

TEST(SHJson, RejectsMalformed) {
    EXPECT_FALSE(shFromJson("not json").ok());
    EXPECT_FALSE(shFromJson(R"({"order":0,"basis":"other","coefficients":[[1,2,3]]})").ok());
    EXPECT_FALSE(shFromJson(R"({"order":1,"basis":"real-orthonormal-yup-v1","coefficients":[[1,2,3]]})").ok());
    EXPECT_FALSE(shFromJson(R"({"order":0,"basis":"real-orthonormal-yup-v1","coefficients":[[1,2]]})").ok());
    EXPECT_TRUE(shFromJson(R"({"order":0,"basis":"real-orthonormal-yup-v1","coefficients":[[1,2,3]]})").ok());
}

namespace {
// three.js r150+ src/math/SphericalHarmonics3.js, getAt and getIrradianceAt,
// re-implemented with its own 6-digit constants (coefficients as toArray()).
dvec3 threeCoeff(const std::vector<double>& a, int k) { return {a[3 * k], a[3 * k + 1], a[3 * k + 2]}; }
dvec3 threeGetAt(const std::vector<double>& a, const dvec3& n) {
    double x = n.x, y = n.y, z = n.z;
    dvec3 t = threeCoeff(a, 0) * 0.282095;
    t += threeCoeff(a, 1) * (0.488603 * y);
    t += threeCoeff(a, 2) * (0.488603 * z);
    t += threeCoeff(a, 3) * (0.488603 * x);
    t += threeCoeff(a, 4) * (1.092548 * (x * y));
    t += threeCoeff(a, 5) * (1.092548 * (y * z));
    t += threeCoeff(a, 6) * (0.315392 * (3.0 * z * z - 1.0));
    t += threeCoeff(a, 7) * (1.092548 * (x * z));
    t += threeCoeff(a, 8) * (0.546274 * (x * x - y * y));
    return t;
}
dvec3 threeGetIrradianceAt(const std::vector<double>& a, const dvec3& n) {
    double x = n.x, y = n.y, z = n.z;
    dvec3 t = threeCoeff(a, 0) * 0.886227;
    t += threeCoeff(a, 1) * (2.0 * 0.511664 * y);
    t += threeCoeff(a, 2) * (2.0 * 0.511664 * z);
    t += threeCoeff(a, 3) * (2.0 * 0.511664 * x);
    t += threeCoeff(a, 4) * (2.0 * 0.429043 * x * y);
    t += threeCoeff(a, 5) * (2.0 * 0.429043 * y * z);
    t += threeCoeff(a, 6) * (0.743125 * z * z - 0.247708);
    t += threeCoeff(a, 7) * (2.0 * 0.429043 * x * z);
    t += threeCoeff(a, 8) * (0.429043 * (x * x - y * y));
    return t;
}
}  // namespace

// three.js evaluates our coefficients as we do (to its 6-digit constants:
// relative 1e-6 of each term, |terms| summed <= 30 max|c|).
TEST(SHThreeJs, EvaluatesLikeOurs) {
    std::mt19937_64 rng(21);
    ShRgb c = randomCoefficients(2, rng);
    nlohmann::json j = nlohmann::json::parse(shToThreeJsJson(c, 2, ThreeJsFrame::world));
    ASSERT_EQ(j["sh"].size(), 27u);
    EXPECT_EQ(j["intensity"], 1);
    std::vector<double> a = j["sh"].get<std::vector<double>>();
    const double tol = 30.0 * maxAbs(c) * 2e-6;
    for (int n = 0; n < 200; ++n) {
        dvec3 w = randomDirection(rng);
        dvec3 t = threeGetAt(a, w), ti = threeGetIrradianceAt(a, w);
        Rgb o = shEvaluateRadiance(c, 2, w), oi = shEvaluateIrradiance(c, 2, w);
        for (int ch = 0; ch < 3; ++ch) {
            EXPECT_NEAR(t[ch], o[ch], tol);
            EXPECT_NEAR(ti[ch], oi[ch], 3.0 * tol);
        }
    }
}

// The equirect frame: three.js's equirectUv(d) of d = threeJsFromOurs * w is
// our latlong (u, 1 - v) of w (three.js textures have v up), and its getAt(d)
// with the exported coefficients is our radiance at w.
TEST(SHThreeJs, EquirectFrameMatchesItsTextureMapping) {
    std::mt19937_64 rng(23);
    LayoutMap ll(Layout::latlong, 2, 1);
    dmat3 T = threeJsFromOurs(ThreeJsFrame::equirect);
    for (int n = 0; n < 200; ++n) {
        dvec3 w = randomDirection(rng), d = T * w;
        double u = std::atan2(d.z, d.x) / (2.0 * kPi) + 0.5, v = std::asin(std::clamp(d.y, -1.0, 1.0)) / kPi + 0.5;
        dvec2 ours = ll.toUv(w);
        double du = std::fabs(u - ours.x);
        EXPECT_LT(std::min(du, 1.0 - du), 1e-12);
        EXPECT_NEAR(1.0 - v, ours.y, 1e-12);
    }
    ShRgb c = randomCoefficients(2, rng);
    std::array<Rgb, 9> t3 = shToThreeJs(c, 2, ThreeJsFrame::equirect);
    std::vector<double> a;
    for (const Rgb& v : t3) a.insert(a.end(), v.begin(), v.end());
    for (int n = 0; n < 100; ++n) {
        dvec3 w = randomDirection(rng);
        dvec3 t = threeGetAt(a, T * w);
        Rgb o = shEvaluateRadiance(c, 2, w);
        for (int ch = 0; ch < 3; ++ch) EXPECT_NEAR(t[ch], o[ch], 30.0 * maxAbs(c) * 2e-6);
    }
}

TEST(SHShader, FoldedConstantsEvaluateTheSame) {
    std::mt19937_64 rng(29);
    ShRgb c = randomCoefficients(3, rng);  // band 3 is dropped by the 9-term form
    std::array<Rgb, 9> se = shToShader(c, 3, true), sr = shToShader(c, 3, false);
    for (int n = 0; n < 100; ++n) {
        dvec3 w = randomDirection(rng);
        Rgb e = shEvaluateIrradiance(c, 2, w), r = shEvaluateRadiance(c, 2, w);
        Rgb fe = shEvaluateShader(se, w), fr = shEvaluateShader(sr, w);
        for (int ch = 0; ch < 3; ++ch) {
            EXPECT_NEAR(fe[ch], e[ch], 1e-13);
            EXPECT_NEAR(fr[ch], r[ch], 1e-13);
        }
    }
    nlohmann::json j = nlohmann::json::parse(shToShaderJson(c, 3, true));
    EXPECT_EQ(j["quantity"], "irradiance");
    EXPECT_EQ(j["coefficients"].size(), 9u);
    EXPECT_NE(j["glsl"].get<std::string>().find("vec3 iblSh9"), std::string::npos);
}
