// SH projection of images (ibl/sh.h shProject) against analytic oracles:
// white furnace on every layout, band-limited probes, an independent texel
// quadrature, irradiance closed forms, rotation against re-projection,
// deringing windows, and a report on real probes.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include <glm/matrix.hpp>

#include "ibl/io.h"
#include "ibl/orient.h"
#include "ibl/sh.h"
#include "ibl/synth.h"
#include "test_util.h"

using namespace ibl;
using ibl::test::kPi;

namespace {

// A layout at a modest size: cube faces of 48, other widths of 192.
Image synthAt(SynthKind kind, const SynthParams& p, Layout l, long long cubeN = 48, long long otherN = 192) {
    Result<Image> r = synthesize(kind, p, l, isCubeLayout(l) ? cubeN : otherN);
    EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.error().message);
    return r.ok() ? std::move(r).value() : Image();
}

ShProjection project(const Image& img, Layout l, int order, const ExecOptions& exec = {}) {
    Result<ShProjection> r = shProject(img, l, order, exec);
    EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.error().message);
    return r.ok() ? std::move(r).value() : ShProjection{};
}

// The largest angular extent of a texel, squared, estimated as twice its
// largest solid angle (the squared diagonal of a square texel): the h^2 of
// the second-order quadrature error bounds below.
double texelH2(const Image& img, Layout l) {
    LayoutMap m(l, img.width, img.height);
    double mx = 0.0;
    for (int j = 0; j < img.height; ++j)
        for (int i = 0; i < img.width; ++i) mx = std::max(mx, m.texelSolidAngle(i, j));
    return 2.0 * mx;
}

dvec3 fibonacci(int i, int n) {
    double z = 1.0 - (2.0 * i + 1.0) / n, s = std::sqrt(1.0 - z * z), phi = i * kPi * (3.0 - std::sqrt(5.0));
    return {s * std::cos(phi), s * std::sin(phi), z};
}

}  // namespace

// White furnace: sum Omega_t = 4 pi exactly, so L00 = Y00 * 4 pi c =
// sqrt(4 pi) c to rounding on every layout (1e-9 relative). The other
// coefficients are sum Omega_t Y_k(w_t), a midpoint rule for integral Y_k = 0:
// second order, |error| <= 4 pi c (h^2 / 24) max|Laplacian Y_k| with
// Laplacian Y_l = -l(l+1) Y_l and |Y_l| <= sqrt((2l+1)/4pi); at l <= 4 that
// is 4 pi c h^2 / 24 * 20 * 0.85.
TEST(SHProject, WhiteFurnaceEveryLayout) {
    SynthParams p = synthDefaults(SynthKind::constant);
    p.value = {0.5, 1.0, 2.0};
    const int order = 4;
    for (Layout l : kAllLayouts) {
        Image img = synthAt(SynthKind::constant, p, l);
        ShProjection s = project(img, l, order);
        ASSERT_EQ(s.coefficients.size(), 25u);
        const double h2 = texelH2(img, l);
        for (int ch = 0; ch < 3; ++ch) {
            double c = p.value[ch];
            EXPECT_NEAR(s.coefficients[0][ch], std::sqrt(4 * kPi) * c, 1e-9 * std::sqrt(4 * kPi) * c) << layoutName(l);
            for (int k = 1; k < 25; ++k)
                EXPECT_NEAR(s.coefficients[k][ch], 0.0, 4 * kPi * c * h2 / 24.0 * 20.0 * 0.85)
                    << layoutName(l) << " k=" << k;
        }
        EXPECT_NEAR(s.solidAngleSr, 4 * kPi, 1e-9) << layoutName(l);
        EXPECT_EQ(s.skippedTexels, 0u);
    }
}

// A probe built from bands 0..2 (texel-averaged by synth) comes back from an
// order-2 projection. The error, sum_t integral_t L (Y(w_t) - Y(w)) dw, is
// second order in the texel size h (the texel centre is the solid-angle
// centroid up to O(h^2)): per texel Omega_t h^2 / 12 (|grad L| |grad Y| +
// |L| |Hess Y| / 2), summed to <= 4 pi h^2 / 12 max|L| (2.2 * 2.2 + 6.6 / 2)
// for unit-gradient L (max |grad Y_2| ~ 2.2, |Hess Y_2| <= 6.6), with h^2
// taken as twice the largest texel solid angle. That bound holds with a wide
// margin (errors cancel between texels), so we also check the order: doubling
// the resolution must divide the error by about 4 (<= 0.35).
TEST(SHProject, Band2ProbeIsReproduced) {
    ShRgb c = {{2.0, 1.5, 1.0}, {0.3, -0.2, 0.1}, {-0.4, 0.2, 0.0}, {0.25, 0.1, -0.3}, {0.2, -0.1, 0.05},
               {-0.15, 0.1, 0.2}, {0.1, 0.3, -0.2}, {0.05, -0.25, 0.1}, {-0.2, 0.1, 0.15}};
    SynthParams p = synthDefaults(SynthKind::sh);
    p.sh = c;
    double maxL = 0.0;
    for (int n = 0; n < 2000; ++n)
        for (double v : shEvaluateRadiance(c, 2, fibonacci(n, 2000))) maxL = std::max(maxL, std::fabs(v));
    for (Layout l : {Layout::latlong, Layout::vstrip, Layout::octahedral}) {
        double prev = 0.0;
        for (int scale : {1, 2}) {
            Image img = synthAt(SynthKind::sh, p, l, 32 * scale, 128 * scale);
            ShProjection s = project(img, l, 2);
            const double tol = 4 * kPi * texelH2(img, l) / 12.0 * maxL * (2.2 * 2.2 + 3.3);
            double worst = 0.0;
            for (int k = 0; k < 9; ++k)
                for (int ch = 0; ch < 3; ++ch) {
                    EXPECT_NEAR(s.coefficients[k][ch], c[k][ch], tol) << layoutName(l) << " k=" << k;
                    worst = std::max(worst, std::fabs(s.coefficients[k][ch] - c[k][ch]));
                }
            std::printf("  %-10s %4dx%-4d band-2 probe: max coefficient error %.3g (bound %.3g)\n", layoutName(l),
                        img.width, img.height, worst, tol);
            if (scale == 2) {
                EXPECT_LE(worst, 0.35 * prev) << layoutName(l) << ": not second order";
            }
            prev = worst;
        }
    }
}

// The projection is the plain texel sum, whatever path computes it: an
// exhaustive loop over texels here (shEvaluate at each centre, weights from
// texelSolidAngle) agrees per coefficient to 1e-10 of its own size (plus
// 1e-13 of |L00| for coefficients that vanish by symmetry; the two sums
// agree to ~5e-14, and a basis constant off by 5e-6 shows), on
// the latlong fast path (order 2) and the general path (order 5), on
// layouts with empty texels, and independently of the thread count.
TEST(SHProject, EqualsExhaustiveTexelQuadrature) {
    SynthParams p = synthDefaults(SynthKind::axes);
    for (Layout l : {Layout::latlong, Layout::hcross, Layout::octahedral, Layout::vstrip}) {
        Image img = synthAt(SynthKind::axes, p, l, 32, 128);
        for (int order : {2, 5}) {
            const int n = shCount(order);
            std::vector<double> ref(3 * n, 0.0), y(n);
            LayoutMap m(l, img.width, img.height);
            for (int j = 0; j < img.height; ++j)
                for (int i = 0; i < img.width; ++i) {
                    dvec3 w;
                    double sr = m.texelSolidAngle(i, j);
                    if (sr <= 0 || !m.texelDirection(i, j, w)) continue;
                    shEvaluate(order, w, y.data());
                    for (int k = 0; k < n; ++k)
                        for (int ch = 0; ch < 3; ++ch) ref[3 * k + ch] += sr * y[k] * img.at(i, j)[ch];
                }
            ShProjection s = project(img, l, order);
            ShProjection serial = project(img, l, order, ExecOptions{1, {}});
            const double scale = std::fabs(ref[0]) + std::fabs(ref[1]) + std::fabs(ref[2]);
            for (int k = 0; k < n; ++k)
                for (int ch = 0; ch < 3; ++ch) {
                    EXPECT_NEAR(s.coefficients[k][ch], ref[3 * k + ch], 1e-10 * std::fabs(ref[3 * k + ch]) + 1e-13 * scale)
                        << layoutName(l) << " k=" << k;
                    EXPECT_EQ(s.coefficients[k][ch], serial.coefficients[k][ch]) << "thread-count dependence";
                }
        }
    }
}

// NaN/Inf texels are skipped and counted; the rest is summed as before.
TEST(SHProject, SkipsNonFiniteTexelsAndValidates) {
    SynthParams p = synthDefaults(SynthKind::constant);
    Image img = synthAt(SynthKind::constant, p, Layout::latlong, 0, 64);
    img.at(5, 7)[1] = std::nanf("");
    img.at(9, 20)[0] = INFINITY;
    ShProjection s = project(img, Layout::latlong, 1);
    ShProjection g = project(img, Layout::latlong, 3);  // general path
    EXPECT_EQ(s.skippedTexels, 2u);
    EXPECT_EQ(g.skippedTexels, 2u);
    LayoutMap m(Layout::latlong, img.width, img.height);
    double missing = m.texelSolidAngle(5, 7) + m.texelSolidAngle(9, 20);
    EXPECT_NEAR(s.solidAngleSr, 4 * kPi - missing, 1e-12);
    EXPECT_NEAR(s.coefficients[0][2], (4 * kPi - missing) * 0.5 / std::sqrt(kPi), 1e-12);
    EXPECT_NEAR(g.coefficients[0][2], s.coefficients[0][2], 1e-12);
    EXPECT_FALSE(shProject(img, Layout::latlong, -1).ok());
    EXPECT_FALSE(shProject(img, Layout::latlong, kShMaxOrder + 1).ok());
    EXPECT_FALSE(shProject(img, Layout::vstrip, 2).ok());  // 64 x 32 is not a vstrip
    EXPECT_FALSE(shProject(Image(), Layout::latlong, 2).ok());
}

// ---------------------------------------------------------------- irradiance

// Constant: E = pi c from the projected coefficients (band 0 exact; higher
// bands are the furnace residuals above times A_l <= 2pi/3, times |Y| <= 1).
TEST(SHIrradiance, ConstantIsPiC) {
    SynthParams p = synthDefaults(SynthKind::constant);
    p.value = {0.25, 1.0, 3.0};
    for (Layout l : {Layout::latlong, Layout::hcross, Layout::sphere}) {
        Image img = synthAt(SynthKind::constant, p, l);
        for (int order : {0, 2, 8}) {
            ShProjection s = project(img, l, order);
            const double tol = 1e-9 + 2.0 * shCount(order) * 4 * kPi * 3.0 * texelH2(img, l) / 24.0 * 90.0 * 1.0;
            for (int n = 0; n < 64; ++n) {
                Rgb e = shEvaluateIrradiance(s.coefficients, order, fibonacci(n, 64));
                for (int ch = 0; ch < 3; ++ch) EXPECT_NEAR(e[ch], kPi * p.value[ch], tol) << layoutName(l);
            }
        }
    }
}

// Linear L = a + b.w: E(n) = pi a + 2pi/3 b.n with no truncation error at
// any order >= 1 (bands >= 2 of L vanish). What remains is the projection
// error, second order: |dL_1m| <= 4 pi |b| h^2 * 2, times A_1 |Y_1| summed.
TEST(SHIrradiance, LinearIsExactFromOrderOne) {
    SynthParams p = synthDefaults(SynthKind::linear);
    p.value = {1.0, 2.0, 0.8};
    p.gradient = {0.5, -1.0, 0.6};
    p.direction = glm::normalize(dvec3(0.3, 0.8, -0.5));
    Image img = synthAt(SynthKind::linear, p, Layout::latlong, 0, 256);
    const double h2 = texelH2(img, Layout::latlong);
    for (int order : {1, 2, 4}) {
        ShProjection s = project(img, Layout::latlong, order);
        double worst = 0.0;
        for (int n = 0; n < 100; ++n) {
            dvec3 nn = fibonacci(n, 100);
            Rgb e = shEvaluateIrradiance(s.coefficients, order, nn);
            for (int ch = 0; ch < 3; ++ch) {
                double exact = kPi * p.value[ch] + 2.0 * kPi / 3.0 * p.gradient[ch] * glm::dot(p.direction, nn);
                double tol = 4 * kPi * 2.0 * h2 * (std::fabs(p.gradient[ch]) + p.value[ch]) * 3.0;
                EXPECT_NEAR(e[ch], exact, tol) << "order " << order;
                worst = std::max(worst, std::fabs(e[ch] - exact) / exact);
            }
        }
        std::printf("  linear probe, order %d: max relative irradiance error %.3g\n", order, worst);
    }
}

// Cap of half-angle t around d, radiance c: above the horizon of n,
// E(n) = pi c sin^2 t (n.d). The order-L truncation error has a closed form
// bound: the cap is zonal with L_l0 = 2 pi sqrt((2l+1)/4pi) c (P_{l-1}(mu) -
// P_{l+1}(mu)) / (2l+1), mu = cos t, so the omitted bands contribute
//   sum_{l > L} A_l / 2 c (P_{l-1}(mu) - P_{l+1}(mu)) P_l(n.d),
// bounded by the sum of |A_l| / 2 |P_{l-1}(mu) - P_{l+1}(mu)| (|P_l| <= 1).
TEST(SHIrradiance, CapApproachesClosedForm) {
    SynthParams p = synthDefaults(SynthKind::cap);
    p.halfAngleDeg = 25.0;
    p.radiance = {1.0, 1.0, 1.0};
    p.direction = glm::normalize(dvec3(0.2, 1.0, 0.3));
    Image img = synthAt(SynthKind::cap, p, Layout::latlong, 0, 512);
    const double t = p.halfAngleDeg * kPi / 180.0, mu = std::cos(t);
    double prevErr = 1e30;
    for (int order : {2, 4, 8}) {
        double tail = 0.0;
        for (int l = order + 1; l <= 400; ++l)
            tail += std::fabs(shLambertA(l)) / 2.0 * std::fabs(test::legendreP(l - 1, mu) - test::legendreP(l + 1, mu));
        ShProjection s = project(img, Layout::latlong, order);
        double worst = 0.0;
        for (int n = 0; n < 400; ++n) {
            dvec3 nn = fibonacci(n, 400);
            double cosGamma = glm::dot(nn, p.direction);
            if (std::acos(std::clamp(cosGamma, -1.0, 1.0)) + t > kPi / 2 - 1e-9) continue;  // cap not above horizon
            double exact = kPi * std::sin(t) * std::sin(t) * cosGamma;
            worst = std::max(worst, std::fabs(shEvaluateIrradiance(s.coefficients, order, nn)[0] - exact));
        }
        const double proj = 1e-4;  // projection error of the 512 x 256 image (edge texels are averaged)
        std::printf("  cap t=25 deg, order %d: max |E_sh - E| = %.4g (truncation bound %.4g), pi sin^2 t = %.4g\n",
                    order, worst, tail, kPi * std::sin(t) * std::sin(t));
        EXPECT_LE(worst, tail + proj) << "order " << order;
        EXPECT_LT(worst, prevErr);
        prevErr = worst;
    }
    EXPECT_LT(prevErr, 0.01 * kPi * std::sin(t) * std::sin(t));  // order 8: within 1% of the peak
}

// ---------------------------------------------------------------- rotation

// Rotate-then-project equals project-then-rotate for a smooth, asymmetric
// probe L(w) = exp(2 a.w) + 0.5 exp(3 b.w) (point-sampled at texel centres,
// so both projections are the same midpoint rule on the same grid): the
// difference is two quadrature errors, second order, ~4 pi max|L| h^2 l(l+1)
// / 24 each at band l <= 8 (72 / 24 = 3), measured ~100x smaller.
TEST(SHRotate, RotateThenProjectEqualsProjectThenRotate) {
    const dvec3 a = glm::normalize(dvec3(0.3, 0.5, -0.8)), b = glm::normalize(dvec3(-0.6, -0.2, 0.4));
    auto L = [&](const dvec3& w) { return std::exp(2.0 * glm::dot(a, w)) + 0.5 * std::exp(3.0 * glm::dot(b, w)); };
    const dmat3 R = rotationYawPitchRollDeg(63.0, -24.0, 151.0);
    test::RadianceFn f = [&](const dvec3& w, double* v) { v[0] = v[1] = v[2] = L(w); };
    test::RadianceFn fr = [&](const dvec3& w, double* v) { v[0] = v[1] = v[2] = L(glm::transpose(R) * w); };
    Image img = test::pointSampled(Layout::latlong, 512, 256, f);
    Image rot = test::pointSampled(Layout::latlong, 512, 256, fr);
    const double maxL = std::exp(2.0) + 0.5 * std::exp(3.0), h2 = texelH2(img, Layout::latlong);
    ShProjection p0 = project(img, Layout::latlong, 8), p1 = project(rot, Layout::latlong, 8);
    for (int order = 0; order <= 8; ++order) {
        ShRgb c(p0.coefficients.begin(), p0.coefficients.begin() + shCount(order));
        ShRgb turned = shRotate(c, order, R);
        const double tol = 2.0 * 4 * kPi * maxL * h2 * 3.0;
        for (int k = 0; k < shCount(order); ++k) EXPECT_NEAR(turned[k][0], p1.coefficients[k][0], tol) << order << " " << k;
    }
}

// ---------------------------------------------------------------- windows

namespace {
double gridMinIrradiance(const ShRgb& c, int order) {
    double mn = 1e300;
    ShRgb e = shIrradiance(c, order);
    for (int j = 0; j < 181; ++j)
        for (int i = 0; i < 360; ++i) {
            double th = kPi * j / 180.0, ph = 2 * kPi * i / 360.0;
            dvec3 w(std::sin(th) * std::cos(ph), std::cos(th), std::sin(th) * std::sin(ph));
            for (double v : shEvaluateRadiance(e, order, w)) mn = std::min(mn, v);
        }
    return mn;
}
}  // namespace

// A strong small sun over a dim sky rings into negative irradiance at order
// 2 and above; auto picks a window that makes it non-negative (checked on
// an independent 1-degree grid), and none leaves it negative.
TEST(SHWindow, AutoDeringsAStrongSun) {
    SynthParams p = synthDefaults(SynthKind::sunsky);
    p.sky = {0.02, 0.03, 0.05};
    p.radiance = {2e5, 1.8e5, 1.5e5};
    p.halfAngleDeg = 0.5;
    Image img = synthAt(SynthKind::sunsky, p, Layout::latlong, 0, 512);
    for (int order : {2, 4, 8}) {
        ShProjection s = project(img, Layout::latlong, order);
        ShWindowChoice ch = shChooseWindow(s.coefficients, order);
        ShRgb windowed = shApplyWindow(s.coefficients, order, ch.window);
        double before = gridMinIrradiance(s.coefficients, order), after = gridMinIrradiance(windowed, order);
        std::printf("  sun, order %d: min E none %.4g, auto (%s, width %.4g) %.4g; mean E %.4g\n", order, before,
                    shWindowName(ch.window.kind), ch.window.width, after, s.coefficients[0][0] * 0.5 / std::sqrt(kPi) * kPi);
        EXPECT_LT(before, 0.0);
        EXPECT_LT(ch.minIrradianceBefore, 0.0);
        EXPECT_NE(ch.window.kind, ShWindowKind::none);
        EXPECT_TRUE(ch.nonNegative);
        EXPECT_GE(after, 0.0);
        EXPECT_GE(ch.minIrradianceAfter, 0.0);
        EXPECT_LE(ch.minIrradianceBefore, before + 1e-9);  // the refined minimum is at least as low as the grid's
    }
    // a probe that needs no window keeps none
    SynthParams q = synthDefaults(SynthKind::constant);
    ShProjection s = project(synthAt(SynthKind::constant, q, Layout::latlong, 0, 64), Layout::latlong, 2);
    EXPECT_EQ(shChooseWindow(s.coefficients, 2).window.kind, ShWindowKind::none);
}

// ---------------------------------------------------------------- real probes

// Order-2 SH irradiance against the exact convolution (direct quadrature
// over all texels at 100 Fibonacci directions) for Blender's studio-light
// worlds, with window none and auto. Prints the table; asserts only that
// everything is finite and that auto's irradiance is non-negative.
TEST(SHReport, RealProbes) {
    std::vector<std::filesystem::path> files;
    for (const test::ManifestProbe& p : test::manifestProbes()) {
        const std::string path = test::probePath(p.name);
        if (path.empty()) return;
        files.push_back(path);
    }
    ASSERT_FALSE(files.empty()) << "no real probes in " << IBL_PROBE_MANIFEST;
    const int nDirs = 100, order = 2;
    std::printf("  %-16s %-9s %9s | %8s %8s %10s | %8s %8s %10s\n", "probe", "auto", "width", "rms%", "max%",
                "minE", "rms%", "max%", "minE");
    std::printf("  %-16s %-9s %9s | %29s | %29s\n", "", "", "", "window none", "window auto");
    for (const auto& path : files) {
        Result<LoadedImage> li = readImage(path.string());
        ASSERT_TRUE(li.ok()) << li.error().message;
        const Image& img = li->image;
        ASSERT_EQ(img.width, 2 * img.height) << path;
        ShProjection s = project(img, Layout::latlong, order);
        ShWindowChoice ch = shChooseWindow(s.coefficients, order);
        ShRgb win = shApplyWindow(s.coefficients, order, ch.window);
        // exact irradiance (luminance-free: channel mean) by quadrature over texels
        LayoutMap m(Layout::latlong, img.width, img.height);
        std::vector<dvec3> texDir(img.pixelCount());
        for (int j = 0; j < img.height; ++j)
            for (int i = 0; i < img.width; ++i) (void)m.texelDirection(i, j, texDir[j * img.width + i]);
        double sumSq[2] = {}, maxErr[2] = {}, meanE = 0.0;
        for (int d = 0; d < nDirs; ++d) {
            dvec3 n = fibonacci(d, nDirs);
            double exact = 0.0;
            for (int j = 0; j < img.height; ++j) {
                double row = 0.0, sr = m.texelSolidAngle(0, j);
                for (int i = 0; i < img.width; ++i) {
                    double c = glm::dot(n, texDir[j * img.width + i]);
                    if (c <= 0) continue;
                    const float* px = img.at(i, j);
                    if (!std::isfinite(px[0]) || !std::isfinite(px[1]) || !std::isfinite(px[2])) continue;
                    row += c * (double(px[0]) + px[1] + px[2]) / 3.0;
                }
                exact += sr * row;
            }
            meanE += exact / nDirs;
            const ShRgb* sets[2] = {&s.coefficients, &win};
            for (int k = 0; k < 2; ++k) {
                Rgb e = shEvaluateIrradiance(*sets[k], order, n);
                double err = (e[0] + e[1] + e[2]) / 3.0 - exact;
                sumSq[k] += err * err / nDirs;
                maxErr[k] = std::max(maxErr[k], std::fabs(err));
            }
        }
        double minNone = shMinIrradiance(s.coefficients, order).value, minAuto = shMinIrradiance(win, order).value;
        std::printf("  %-16s %-9s %9.4g | %8.3f %8.3f %10.4g | %8.3f %8.3f %10.4g\n",
                    path.stem().string().c_str(), shWindowName(ch.window.kind), ch.window.width,
                    100 * std::sqrt(sumSq[0]) / meanE, 100 * maxErr[0] / meanE, minNone,
                    100 * std::sqrt(sumSq[1]) / meanE, 100 * maxErr[1] / meanE, minAuto);
        EXPECT_TRUE(std::isfinite(sumSq[0]) && std::isfinite(sumSq[1]) && std::isfinite(meanE)) << path;
        EXPECT_GE(minAuto, 0.0) << path;
        EXPECT_TRUE(ch.nonNegative) << path;
    }
    std::printf("  (errors in %% of the mean exact irradiance over the 100 directions; minE: minimum over the sphere\n"
                "   of the SH irradiance, any channel)\n");
}
