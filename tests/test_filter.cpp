// Prefiltering (ibl/filter.h) against closed forms (CONVENTIONS.md,
// "Analytic probes"), fast against reference on a captured probe, and stiff
// inputs.
#include <gtest/gtest.h>

#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <random>

#include "filter_quadrature.h"
#include "ibl/convert.h"
#include "ibl/filter.h"
#include "ibl/io.h"
#include "ibl/synth.h"
#include "simd_math.h"
#include "test_util.h"

namespace ibl {
namespace {

using test::kPi;

FilterOptions kernelOptions(FilterKernel k, double param, FilterMethod m) {
    FilterOptions o;
    o.kernel = k;
    o.method = m;
    if (k == FilterKernel::phong) o.exponent = param;
    if (k == FilterKernel::gauss) o.sharpness = param;
    if (k == FilterKernel::ggx) o.roughness = param;
    return o;
}

Image mustFilter(const Image& src, Layout from, Layout to, long long n, const FilterOptions& o) {
    auto r = filterProbe(src, from, to, n, o);
    EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.error().message);
    return r.ok() ? std::move(r).value() : Image();
}

// Every texel of a cube output with its direction.
template <class Fn>
void eachTexel(const Image& img, Layout l, Fn&& fn) {
    LayoutMap m(l, img.width, img.height);
    for (int j = 0; j < img.height; ++j)
        for (int i = 0; i < img.width; ++i) {
            dvec3 w;
            if (m.texelValid(i, j) && m.texelDirection(i, j, w)) fn(glm::normalize(w), img.at(i, j));
        }
}

// Constant c: the quadrature is a ratio of the same weights, so every
// normalised kernel returns c to float rounding; irradiance pi c.
TEST(FilterConstant, EveryKernelBothMethods) {
    SynthParams p;
    p.value = {0.7, 0.7, 0.7};
    Image src = synthesize(SynthKind::constant, p, Layout::latlong, 64).value();
    const std::pair<FilterKernel, double> cases[] = {{FilterKernel::phong, 8},   {FilterKernel::phong, 1e4},
                                                     {FilterKernel::gauss, 20},  {FilterKernel::ggx, 0.5},
                                                     {FilterKernel::ggx, 0.05},  {FilterKernel::irradiance, 0}};
    for (auto [k, param] : cases)
        for (FilterMethod m : {FilterMethod::fast, FilterMethod::reference}) {
            Image out = mustFilter(src, Layout::latlong, Layout::vstrip, 8, kernelOptions(k, param, m));
            const double want = k == FilterKernel::irradiance ? kPi * 0.7 : 0.7;
            double worst = 0;
            eachTexel(out, Layout::vstrip, [&](const dvec3&, const float* v) {
                for (int c = 0; c < 3; ++c) worst = std::max(worst, std::abs(v[c] - want) / want);
            });
            EXPECT_LT(worst, 1e-6) << filterKernelName(k) << " " << param << " " << filterMethodName(m);
        }
}

// Linear L = a + b.w. Irradiance: E(n) = pi a + (2 pi / 3) b.n.
// Phong: by symmetry about m, the b.w term integrates as (b.m)(m.w), so
//   P_e(m) = a + (b.m) (e+1)/(2 pi) integral max(0, c)^(e+1) dw
//          = a + (b.m) (e+1)/(2 pi) * 2 pi / (e+2) = a + (b.m) (e+1)/(e+2).
// Tolerance 2e-3 of a: the source texels hold texel averages of the linear
// function (|mean w| = 1 - O(h^2), h ~ 0.05 rad: ~3e-4) and the midpoint
// rule of the lobe over 128 x 64 texels errs by O(h^2 / s^2) ~ 1e-3 for e = 8.
TEST(FilterLinear, IrradianceAndPhongClosedForms) {
    SynthParams p;
    p.value = {1, 1, 1};
    p.gradient = {0.5, 0.3, 0.8};
    p.direction = glm::normalize(dvec3(0.3, 0.8, 0.5));
    Image src = synthesize(SynthKind::linear, p, Layout::latlong, 128).value();
    for (FilterMethod m : {FilterMethod::fast, FilterMethod::reference}) {
        Image irr = mustFilter(src, Layout::latlong, Layout::vstrip, 12,
                               kernelOptions(FilterKernel::irradiance, 0, m));
        double worst = 0;
        eachTexel(irr, Layout::vstrip, [&](const dvec3& n, const float* v) {
            for (int c = 0; c < 3; ++c) {
                double want = kPi * p.value[c] + 2 * kPi / 3 * p.gradient[c] * glm::dot(p.direction, n);
                worst = std::max(worst, std::abs(v[c] - want) / (kPi * p.value[c]));
            }
        });
        EXPECT_LT(worst, 2e-3) << "irradiance " << filterMethodName(m);
        const double e = 8;
        Image ph = mustFilter(src, Layout::latlong, Layout::vstrip, 12, kernelOptions(FilterKernel::phong, e, m));
        worst = 0;
        eachTexel(ph, Layout::vstrip, [&](const dvec3& n, const float* v) {
            for (int c = 0; c < 3; ++c) {
                double want = p.value[c] + p.gradient[c] * glm::dot(p.direction, n) * (e + 1) / (e + 2);
                worst = std::max(worst, std::abs(v[c] - want) / p.value[c]);
            }
        });
        EXPECT_LT(worst, 2e-3) << "phong " << filterMethodName(m);
    }
}

// Cap of half-angle t around d, radiance c: E(n) = pi c sin^2 t (n.d) where
// the cap is above the horizon (angle(n, d) < 90 deg - t; we test < 60 deg
// for t = 20 deg). Tolerance 1% of the peak: the cap's rim is a
// discontinuity resolved only to the source texel (~0.05 rad, on a rim
// ~0.35 rad from the centre).
TEST(FilterCap, IrradianceClosedForm) {
    SynthParams p;
    p.direction = dvec3(0, 1, 0);
    p.halfAngleDeg = 20;
    p.radiance = {2, 2, 2};
    p.sky = {0, 0, 0};
    Image src = synthesize(SynthKind::cap, p, Layout::latlong, 128).value();
    const double t = p.halfAngleDeg * kPi / 180, peak = kPi * 2 * std::sin(t) * std::sin(t);
    for (FilterMethod m : {FilterMethod::fast, FilterMethod::reference}) {
        Image irr = mustFilter(src, Layout::latlong, Layout::vstrip, 12,
                               kernelOptions(FilterKernel::irradiance, 0, m));
        double worst = 0;
        int checked = 0;
        eachTexel(irr, Layout::vstrip, [&](const dvec3& n, const float* v) {
            double nd = glm::dot(n, p.direction);
            if (nd < std::cos(60 * kPi / 180)) return;
            ++checked;
            worst = std::max(worst, std::abs(v[0] - peak * nd) / peak);
        });
        EXPECT_GT(checked, 100);
        EXPECT_LT(worst, 1e-2) << filterMethodName(m);
    }
}

double relRms(const Image& a, const Image& b, Layout l) {
    double d2 = 0, r2 = 0;
    eachTexel(a, l, [&](const dvec3&, const float*) {});
    for (std::size_t t = 0; t < a.pixelCount(); ++t)
        for (int c = 0; c < 3; ++c) {
            double x = a.pixels[t * a.channels + c], y = b.pixels[t * b.channels + c];
            d2 += (x - y) * (x - y);
            r2 += y * y;
        }
    return std::sqrt(d2 / r2);
}

// Forest at 256 x 128; an empty image when the test is skipped (probe missing).
Image forestSource() {
    const std::string forest = test::probePath("forest");
    if (forest.empty()) return Image();
    auto loaded = readImage(forest);
    EXPECT_TRUE(loaded.ok()) << (loaded.ok() ? "" : loaded.error().message);
    if (!loaded.ok()) return Image();
    auto small = convert(loaded->image, Layout::latlong, Layout::latlong, 256);
    EXPECT_TRUE(small.ok());
    return small.ok() ? std::move(small).value() : Image();
}

// Fast against reference on a captured probe (256 x 128 latlong, 16^2 cube
// output): relative RMS over all texels <= 1% (irradiance 0.5%), and the
// mean radiance of a normalised blur is the probe's (band 0 of a zonal
// kernel is 1) within 0.5%.
TEST(FilterForest, FastMatchesReference) {
    Image src = forestSource();
    if (IsSkipped()) return;
    ASSERT_FALSE(src.empty());
    const double srcMean = test::energy(src, Layout::latlong) / (4 * kPi);
    const std::pair<FilterKernel, double> cases[] = {
        {FilterKernel::phong, 64}, {FilterKernel::gauss, 100}, {FilterKernel::ggx, 0.3}, {FilterKernel::irradiance, 0}};
    std::printf("kernel      fast_s   ref_s    rel_rms\n");
    for (auto [k, param] : cases) {
        auto t0 = std::chrono::steady_clock::now();
        Image fast = mustFilter(src, Layout::latlong, Layout::vstrip, 16, kernelOptions(k, param, FilterMethod::fast));
        auto t1 = std::chrono::steady_clock::now();
        Image ref =
            mustFilter(src, Layout::latlong, Layout::vstrip, 16, kernelOptions(k, param, FilterMethod::reference));
        auto t2 = std::chrono::steady_clock::now();
        const double rms = relRms(fast, ref, Layout::vstrip);
        std::printf("%-10s %7.3f %7.3f   %.3g\n", filterKernelName(k), std::chrono::duration<double>(t1 - t0).count(),
                    std::chrono::duration<double>(t2 - t1).count(), rms);
        EXPECT_LE(rms, k == FilterKernel::irradiance ? 5e-3 : 1e-2) << filterKernelName(k);
        if (k == FilterKernel::phong || k == FilterKernel::gauss) {
            const double mean = test::energy(fast, Layout::vstrip) / (4 * kPi);
            EXPECT_NEAR(mean / srcMean, 1.0, 5e-3) << filterKernelName(k);
        }
    }
}

// Phong and Gauss on outputs large enough for the split (filter.cpp
// splitPaysForPhongGauss: more than 6 x 64^2 quadratures): the same
// source, a 72^2 cube, the fast path's --report against the exhaustive
// quadrature at 48 random texels <= 1% rms; the map's mean radiance equals
// the probe's.
TEST(FilterForest, PhongGaussSplitOnLargeOutputs) {
    Image src = forestSource();
    if (IsSkipped()) return;
    ASSERT_FALSE(src.empty());
    const double srcMean = test::energy(src, Layout::latlong) / (4 * kPi);
    const std::pair<FilterKernel, double> cases[] = {{FilterKernel::phong, 64}, {FilterKernel::gauss, 100}};
    for (auto [k, param] : cases) {
        auto r = filterProbeMeasured(src, Layout::latlong, Layout::vstrip, 72,
                                     kernelOptions(k, param, FilterMethod::fast), true, 48);
        ASSERT_TRUE(r.ok()) << r.error().message;
        ASSERT_TRUE(r->report.has_value());
        std::printf("%s 72^2: %s\n", filterKernelName(k), r->report->toJson().c_str());
        EXPECT_EQ(r->report->path, "split") << filterKernelName(k);
        EXPECT_LE(r->report->rmsRelError, 1e-2) << filterKernelName(k);
        const double mean = test::energy(r->image, Layout::vstrip) / (4 * kPi);
        EXPECT_NEAR(mean / srcMean, 1.0, 5e-3) << filterKernelName(k);
    }
}

// The report's RMS and max against an independent measurement: the
// irradiance of every output texel computed here from the CONVENTIONS
// formula, sum L max(0, n.w) Omega over all source texels, with the
// report's discrete normalisation (times pi / sum max(0, n.w) Omega, the
// weights' own integral). A 16^2 cube is measured at every texel, so both
// are the rms and max over the same texels with the same reference: equal
// to 1e-9 (double sums in another order; the former 32-texel sample was
// held to a factor of 2). Without the normalisation the two differ by
// ~1e-5 relative, the discretisation of the cosine's integral.
TEST(FilterReport, RmsAgreesWithIndependentMeasurement) {
    Image src = forestSource();
    if (IsSkipped()) return;
    ASSERT_FALSE(src.empty());
    FilterOptions o = kernelOptions(FilterKernel::irradiance, 0, FilterMethod::fast);
    auto r = filterProbeMeasured(src, Layout::latlong, Layout::vstrip, 16, o, true, 32);
    ASSERT_TRUE(r.ok());
    ASSERT_TRUE(r->report.has_value());
    const FilterReport& rep = *r->report;
    EXPECT_EQ(rep.directions, 6 * 16 * 16);
    EXPECT_EQ(rep.sampling, "every texel");
    EXPECT_GT(rep.level, 0);  // irradiance uses a coarse level
    LayoutMap sm(Layout::latlong, src.width, src.height);
    double sum2 = 0, indepMax = 0;
    int count = 0;
    eachTexel(r->image, Layout::vstrip, [&](const dvec3& n, const float* v) {
        double e[3] = {0, 0, 0}, wsum = 0;
        for (int j = 0; j < src.height; ++j)
            for (int i = 0; i < src.width; ++i) {
                dvec3 w;
                sm.texelDirection(i, j, w);
                double c = glm::dot(glm::normalize(n), glm::normalize(w));
                if (c <= 0) continue;
                double wt = c * sm.texelSolidAngle(i, j);
                wsum += wt;
                for (int ch = 0; ch < 3; ++ch) e[ch] += wt * src.at(i, j)[ch];
            }
        for (double& x : e) x *= test::kPi / wsum;
        double d2 = 0, r2 = 0;
        for (int ch = 0; ch < 3; ++ch) d2 += (v[ch] - e[ch]) * (v[ch] - e[ch]), r2 += e[ch] * e[ch];
        sum2 += d2 / r2;
        indepMax = std::max(indepMax, std::sqrt(d2 / r2));
        ++count;
    });
    const double indep = std::sqrt(sum2 / count);
    EXPECT_NEAR(rep.maxRelError, indepMax, 1e-9) << "the report's max is the max over every texel";
    std::printf("%s\nindependent rms %.4g over %d texels\n", rep.toJson().c_str(), indep, count);
    EXPECT_NEAR(rep.rmsRelError, indep, 1e-9);
    EXPECT_NE(rep.toJson().find("\"rms_rel_error\""), std::string::npos);
}

// A cap on a black sky (the reference is ~1e-9 where the fast path's
// support ends and gives 0): relative to max(|reference|, 1e-4 of its rms)
// those texels count their absolute error, not 100% (the report said rms
// 35%, max 100% before the floor; measured now 0.2% and 1.1%).
TEST(FilterReport, BlackSkyDoesNotCountAsFullError) {
    SynthParams p = synthDefaults(SynthKind::cap);
    p.sky = {0, 0, 0};
    Image src = synthesize(SynthKind::cap, p, Layout::latlong, 128).value();
    auto r = filterProbeMeasured(src, Layout::latlong, Layout::vstrip, 16, kernelOptions(FilterKernel::phong, 9.66, FilterMethod::fast), true);
    ASSERT_TRUE(r.ok()) << r.error().message;
    std::printf("%s\n", r->report->toJson().c_str());
    EXPECT_EQ(r->report->sampling, "every texel");
    EXPECT_LT(r->report->rmsRelError, 5e-3);
    EXPECT_LT(r->report->maxRelError, 2e-2);
}

// Wide Phong lobes (a 5-level chain's last level, e = 0.60, and e = 0.5 and
// 1) next to a small bright cap near the horizon of many output texels:
// every texel of the fast path against the exhaustive reference, max
// channel error <= 2% of the texel's luminance, rms <= 0.5% (issue 15's
// goal). max(0, c)^e is steep at the horizon, so a coarse texel straddling
// it must not be dropped by a support cutoff just inside it (the cap's
// light entries with it): that left 4-8% at these texels.
TEST(FilterWorstTexel, WidePhongCapNearHorizon) {
    const int W = 128, H = 64;
    Image src(W, H, 3);
    LayoutMap sm(Layout::latlong, W, H);
    // a cap of 4 degrees at 10 degrees elevation, 2000 times the sky
    const double elev = 10.0 * kPi / 180, az = 0.4;
    const dvec3 cap(std::sin(az) * std::cos(elev), std::sin(elev), std::cos(az) * std::cos(elev));
    int capTexels = 0;
    for (int j = 0; j < H; ++j)
        for (int i = 0; i < W; ++i) {
            dvec3 w;
            ASSERT_TRUE(sm.texelDirection(i, j, w));
            w = glm::normalize(w);
            float* p = src.at(i, j);
            if (w.y < 0) p[0] = 0.02f, p[1] = 0.015f, p[2] = 0.01f;  // ground
            else p[0] = 0.1f, p[1] = 0.15f + 0.1f * float(w.y), p[2] = 0.3f + 0.2f * float(w.y);
            if (glm::dot(w, cap) > std::cos(4.0 * kPi / 180)) p[0] = 400.0f, p[1] = 360.0f, p[2] = 300.0f, ++capTexels;
        }
    ASSERT_GE(capTexels, 4);
    for (auto [e, face] : {std::pair{0.6, 16}, std::pair{0.6, 32}, std::pair{0.5, 16}, std::pair{1.0, 16}}) {
        const Image fast = mustFilter(src, Layout::latlong, Layout::vstrip, face,
                                      kernelOptions(FilterKernel::phong, e, FilterMethod::fast));
        const Image ref = mustFilter(src, Layout::latlong, Layout::vstrip, face,
                                     kernelOptions(FilterKernel::phong, e, FilterMethod::reference));
        ASSERT_EQ(fast.pixels.size(), ref.pixels.size());
        double worst = 0, sum2 = 0;
        int count = 0;
        for (int j = 0; j < ref.height; ++j)
            for (int i = 0; i < ref.width; ++i) {
                const float *a = fast.at(i, j), *b = ref.at(i, j);
                const double lum = 0.2126 * b[0] + 0.7152 * b[1] + 0.0722 * b[2];
                ASSERT_GT(lum, 0);
                double d2 = 0, r2 = 0;
                for (int c = 0; c < 3; ++c) {
                    worst = std::max(worst, std::fabs(double(a[c]) - b[c]) / lum);
                    d2 += (double(a[c]) - b[c]) * (double(a[c]) - b[c]), r2 += double(b[c]) * b[c];
                }
                sum2 += d2 / r2, ++count;
            }
        const double rms = std::sqrt(sum2 / count);
        std::printf("phong %g at %d^2: rms %.3g, max channel %.3g of the luminance\n", e, face, rms, worst);
        EXPECT_LE(worst, 0.02) << "e " << e << " face " << face;
        EXPECT_LE(rms, 0.005) << "e " << e << " face " << face;
    }
}

// A 0.27-degree sun of 1e5 over a sky of 0.5: every output finite and
// non-negative, for lobes far narrower than a source texel and for wide ones.
TEST(FilterStiff, SunOverSkyFiniteNonNegative) {
    SynthParams p = synthDefaults(SynthKind::sunsky);
    p.radiance = {1e5, 1e5, 1e5};
    p.sky = {0.5, 0.5, 0.5};
    Image src = synthesize(SynthKind::sunsky, p, Layout::latlong, 128).value();
    const std::pair<FilterKernel, double> cases[] = {
        {FilterKernel::phong, 1e5}, {FilterKernel::phong, 1}, {FilterKernel::ggx, 0.02}, {FilterKernel::ggx, 1}};
    for (auto [k, param] : cases)
        for (FilterMethod m : {FilterMethod::fast, FilterMethod::reference}) {
            Image out = mustFilter(src, Layout::latlong, Layout::vstrip, 16, kernelOptions(k, param, m));
            int bad = 0;
            eachTexel(out, Layout::vstrip, [&](const dvec3&, const float* v) {
                for (int c = 0; c < 3; ++c) bad += !(std::isfinite(v[c]) && v[c] >= 0);
            });
            EXPECT_EQ(bad, 0) << filterKernelName(k) << " " << param << " " << filterMethodName(m);
        }
}

// The stiff and extreme inputs through the fast path: a 0.27-degree
// sun of 1e5 over a sky of 0.5, an 8x4 latlong, a 1x1-face cube, a single hot
// texel (1e6 over 0.1); Phong 1e5 and 1, Gaussian 2000, GGX 0.02 and 1.
// Checks: finite and non-negative; no fireflies (every kernel is a
// normalised average of the source, so no output texel exceeds the largest
// source value); and for Phong and Gaussian, the solid-angle-weighted mean of
// the map equals the probe's within 0.5% (a normalised symmetric lobe moves
// light, never creates or loses it: integral over m of K(m.w) dm = 1).
// Known gap, not asserted: a kernel narrower than an output texel is plain
// conversion (filter.h), and conversion at 1:1 or upsampling reconstructs
// bilinearly, which does not keep a lone hot texel's energy exactly:
// measured +2.1% (single hot texel 64x32 -> 16^2), -0.6% (8x4 -> 16^2),
// -1.4% (1x1 face -> 16^2). The energy check covers the wide kernel on every
// probe and every kernel where the source is finer than the output.
TEST(FilterStiff, ExtremeInputsKeepEnergyWithoutFireflies) {
    struct Probe {
        const char* name;
        Image img;
        Layout layout;
    };
    std::vector<Probe> probes;
    {
        SynthParams p = synthDefaults(SynthKind::sunsky);
        p.radiance = {1e5, 1e5, 1e5};
        p.sky = {0.5, 0.5, 0.5};
        probes.push_back({"sun 1e5 over 0.5", synthesize(SynthKind::sunsky, p, Layout::latlong, 256).value(), Layout::latlong});
        probes.push_back({"8x4 sunsky", synthesize(SynthKind::sunsky, p, Layout::latlong, 8).value(), Layout::latlong});
        probes.push_back({"1x1-face cube", synthesize(SynthKind::sunsky, p, Layout::vstrip, 1).value(), Layout::vstrip});
    }
    {
        Image hot(64, 32, 3, 0.1f);
        float* t = hot.at(40, 9);
        t[0] = t[1] = t[2] = 1e6f;
        probes.push_back({"single hot texel", std::move(hot), Layout::latlong});
    }
    auto mean = [](const Image& img, Layout l) {
        LayoutMap m(l, img.width, img.height);
        double sum = 0.0, sr = 0.0;
        for (int j = 0; j < img.height; ++j)
            for (int i = 0; i < img.width; ++i) {
                const double o = m.texelSolidAngle(i, j);
                sum += o * img.at(i, j)[1];
                sr += o;
            }
        return sum / sr;
    };
    const std::pair<FilterKernel, double> cases[] = {{FilterKernel::phong, 1e5}, {FilterKernel::phong, 1},
                                                     {FilterKernel::gauss, 2000}, {FilterKernel::ggx, 0.02},
                                                     {FilterKernel::ggx, 1}};
    for (const Probe& pr : probes) {
        double maxSrc = 0.0;
        for (float v : pr.img.pixels) maxSrc = std::max(maxSrc, double(v));
        const double srcMean = mean(pr.img, pr.layout);
        for (auto [k, param] : cases) {
            const Image out = mustFilter(pr.img, pr.layout, Layout::vstrip, 16, kernelOptions(k, param, FilterMethod::fast));
            int bad = 0, fireflies = 0;
            eachTexel(out, Layout::vstrip, [&](const dvec3&, const float* v) {
                for (int c = 0; c < 3; ++c) {
                    bad += !(std::isfinite(v[c]) && v[c] >= 0);
                    fireflies += v[c] > maxSrc * (1 + 1e-6);
                }
            });
            EXPECT_EQ(bad, 0) << pr.name << " " << filterKernelName(k) << " " << param;
            EXPECT_EQ(fireflies, 0) << pr.name << " " << filterKernelName(k) << " " << param;
            const bool narrow = (k == FilterKernel::phong && param > 100) || k == FilterKernel::gauss;
            const bool finerSource = pr.img.width >= 128;
            if ((k == FilterKernel::phong || k == FilterKernel::gauss) && (!narrow || finerSource)) {
                const double m = mean(out, Layout::vstrip);
                EXPECT_NEAR(m, srcMean, 5e-3 * srcMean) << pr.name << " " << filterKernelName(k) << " " << param;
            }
        }
    }
}

// The four-lane exp and log behind the phong and gauss weights
// (simd_math.h) against std::exp / std::log: exp over the weights' range
// [-750, 1] (0 below -708), log over [1e-300, 10], relative 5e-16 (exp) and
// 4e-16 of max(1, |log x|) (log), and exact at the points that are exact.
TEST(SimdMath, ExpLogMatchStd) {
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> ux(-750.0, 1.0), ue(-690.0, 2.31);
    double worstExp = 0, worstLog = 0;
    for (int it = 0; it < 20000; ++it) {
        detail::v4d x, y;
        for (int k = 0; k < 4; ++k) x[k] = ux(rng), y[k] = std::exp(ue(rng));
        const detail::v4d ex = detail::vexp(x), ly = detail::vlog(y);
        for (int k = 0; k < 4; ++k) {
            if (x[k] < -708.0) {
                EXPECT_EQ(ex[k], 0.0) << x[k];
            } else {
                worstExp = std::max(worstExp, std::abs(ex[k] / std::exp(x[k]) - 1.0));
            }
            worstLog = std::max(worstLog, std::abs(ly[k] - std::log(y[k])) / std::max(1.0, std::abs(std::log(y[k]))));
        }
    }
    std::printf("vexp rel %.2e, vlog rel %.2e\n", worstExp, worstLog);
    EXPECT_LT(worstExp, 5e-16);
    EXPECT_LT(worstLog, 4e-16);
    const detail::v4d z = {0.0, -1.0, 1.0, -708.0}, o = {1.0, 0.5, 2.0, 10.0};
    const detail::v4d ez = detail::vexp(z), lo = detail::vlog(o);
    EXPECT_EQ(ez[0], 1.0);
    EXPECT_NEAR(ez[1], std::exp(-1.0), 1e-16);
    EXPECT_NEAR(ez[2], std::exp(1.0), 5e-16 * std::exp(1.0));
    EXPECT_NEAR(ez[3] / std::exp(-708.0), 1.0, 5e-16);  // the clamp's edge is not 0
    EXPECT_NEAR(lo[2], std::log(2.0), 4e-16);
    EXPECT_EQ(lo[0], 0.0);
    EXPECT_NEAR(lo[1], std::log(0.5), 4e-16);
    EXPECT_NEAR(lo[3], std::log(10.0), 4e-16 * std::log(10.0));
}

// The horizon band's texel average of max(0, c)^e for c linear on the
// square (filter_quadrature.h horizonTexelAverage) against an adaptive
// 2-D quadrature that knows nothing of its antiderivatives: a square whose
// c (its extremes are at the corners) stays farther from the horizon c = 0
// than c's spread over the square takes 4 x 4 Gauss-Legendre points (the
// integrand is analytic well around it), the others are halved down to
// depth 12, where a square the horizon crosses takes its centre. Those
// ~2^12 squares of area 4^-12 each err by ~ (2^-12)^e of the scale s^e
// (s = |c0| + |A| + |B|): 2^(-12 (1 + e)) ~ 2e-6 at e = 0.5; measured
// 3.5e-7 on a horizon along a grid line (1.8e-4 at depth 6, 7.7e-6 at 9),
// hence the tolerance 2e-6 s^e. Cases: e = 0.5, 0.6, 1; the horizon
// crossing the square at several offsets and angles, a square wholly above
// or below, and A or B near 0 (either side of the 1-D form's switch at
// 1e-4 s, and 0); the four-lane instance (v4d) against the scalar one on
// the same cases, lanes of mixed forms.
double bruteSquareAverage(double c0, double A, double B, double e) {
    std::vector<double> gx, gw;
    test::gaussLegendre(4, gx, gw);
    auto f = [&](double x, double y) {
        const double c = c0 + A * x + B * y;
        return c > 0 ? std::pow(c, e) : 0.0;
    };
    // integral over [x0, x0 + d] x [y0, y0 + d]
    std::function<double(double, double, double, int)> square = [&](double x0, double y0, double d, int depth) {
        const double cMid = c0 + A * (x0 + 0.5 * d) + B * (y0 + 0.5 * d);
        const double half = 0.5 * d * (std::fabs(A) + std::fabs(B));
        if (cMid + half <= 0) return 0.0;
        if (cMid - 2 * half > 0 || depth == 12) {
            if (cMid - half <= 0) return d * d * f(x0 + 0.5 * d, y0 + 0.5 * d);
            double sum = 0;
            for (std::size_t i = 0; i < gx.size(); ++i)
                for (std::size_t j = 0; j < gx.size(); ++j)
                    sum += gw[i] * gw[j] * f(x0 + 0.5 * d * (gx[i] + 1), y0 + 0.5 * d * (gx[j] + 1));
            return 0.25 * d * d * sum;
        }
        const double h = 0.5 * d;
        return square(x0, y0, h, depth + 1) + square(x0 + h, y0, h, depth + 1) + square(x0, y0 + h, h, depth + 1) +
               square(x0 + h, y0 + h, h, depth + 1);
    };
    return square(-1, -1, 2, 0) / 4.0;
}

TEST(FilterQuadHorizon, TexelAverageMatchesBruteForce) {
    struct Case {
        double c0, A, B, e;
    };
    std::vector<Case> cases;
    const double g = 0.05;  // |(A, B)|: a texel of ~0.1 rad with the lobe's axis ~90 degrees away
    for (double e : {0.5, 0.6, 1.0}) {
        for (double angle : {0.0, 0.3, kPi / 4, 1.2, 0.5 * kPi})
            for (double c0 : {-0.09, -0.05, -0.02, 0.0, 0.013, 0.05, 0.08, 0.3})
                cases.push_back({c0, g * std::cos(angle), g * std::sin(angle), e});
        // B near 0 either side of the switch (1e-4 s), B = 0, both 0
        for (double rel : {3e-4, 1.2e-4, 0.8e-4, 1e-7, 0.0})
            for (double c0 : {-0.03, 0.0, 0.02})
                cases.push_back({c0, -g, rel * (std::fabs(c0) + g), e});
        for (double c0 : {0.1, -0.1, 0.0}) cases.push_back({c0, 0.0, 0.0, e}), cases.push_back({c0, 2e-6, -1e-6, e});
    }
    double worst = 0;
    for (const Case& k : cases) {
        const double closed = fq::horizonTexelAverage(k.c0, k.A, k.B, k.e);
        const double brute = bruteSquareAverage(k.c0, k.A, k.B, k.e);
        const double scale = std::pow(std::fabs(k.c0) + std::fabs(k.A) + std::fabs(k.B), k.e);
        if (scale > 0) worst = std::max(worst, std::fabs(closed - brute) / scale);
        EXPECT_NEAR(closed, brute, 2e-6 * scale) << "c0 " << k.c0 << " A " << k.A << " B " << k.B << " e " << k.e;
        EXPECT_GE(closed, 0.0);
    }
    std::printf("worst |closed - brute| / s^e: %.2e over %zu cases\n", worst, cases.size());
    // the four-lane instance, cases in groups of four (mixed forms per
    // block): vexp / vlog differ from std::exp / std::log by ~5e-16, which
    // the second difference amplifies by s^2 / (hi lo) (the 1-D form by
    // s / hi), relative to s^e
    for (std::size_t q = 0; q + 4 <= cases.size(); q += 4) {
        detail::v4d c0, A, B;
        for (int l = 0; l < 4; ++l) c0[l] = cases[q + l].c0, A[l] = cases[q + l].A, B[l] = cases[q + l].B;
        if (cases[q].e != cases[q + 3].e) continue;
        const detail::v4d v = fq::horizonTexelAverage(c0, A, B, cases[q].e);
        for (int l = 0; l < 4; ++l) {
            const double s = fq::horizonTexelAverage(c0[l], A[l], B[l], cases[q].e);
            const double hi = std::max(std::fabs(A[l]), std::fabs(B[l])), lo = std::min(std::fabs(A[l]), std::fabs(B[l]));
            const double sum = std::fabs(c0[l]) + hi + lo;
            const double gain = sum > 0 ? std::max(sum * sum / std::max(hi * lo, 1e-8 * sum * sum), 1.0) : 1.0;
            EXPECT_NEAR(v[l], s, 4e-15 * gain * std::pow(sum, cases[q].e)) << "case " << q + l;
        }
    }
    // relative to a reference c: (c / cRef)^e, as Kernel::whole
    EXPECT_NEAR(fq::horizonTexelAverage(0.01, 0.03, 0.02, 0.6, std::log(0.5)),
                fq::horizonTexelAverage(0.01, 0.03, 0.02, 0.6) / std::pow(0.5, 0.6), 1e-15);
}

// The band's loop (ringSums with half-edges: BandCorners, each corner
// power a term of the sums of its own, those beyond the horizon dropped)
// against the per-texel texel averages times Omega L on the same cases:
// m = +z and nodes, half-edges along z, so c0, A and B are the cases';
// copied 4 times (~700 texels: the corner buffer fills and drains several
// times inside the call) with values and solid angles that vary per texel.
// Tolerance: each texel's average to the four-lane one's bound above,
// summed.
TEST(FilterQuadHorizon, BandSumsMatchTexelAverages) {
    std::vector<std::array<double, 3>> cases;  // c0, A, B
    const double g = 0.05;
    for (double angle : {0.0, 0.3, kPi / 4, 1.2, 0.5 * kPi})
        for (double c0 : {-0.09, -0.05, -0.02, 0.0, 0.013, 0.05, 0.08, 0.3})
            cases.push_back({c0, g * std::cos(angle), g * std::sin(angle)});
    for (double rel : {3e-4, 1.2e-4, 0.8e-4, 1e-7, 0.0})
        for (double c0 : {-0.03, 0.0, 0.02}) cases.push_back({c0, -g, rel * (std::fabs(c0) + g)});
    for (double c0 : {0.1, -0.1, 0.0}) cases.push_back({c0, 0.0, 0.0}), cases.push_back({c0, 2e-6, -1e-6});
    const std::size_t n = 4 * cases.size() + 3, st = n + fq::kPad;
    fq::Level lv;  // one cell, so the ring visits every texel
    lv.count = n;
    for (auto* v : {&lv.x, &lv.y, &lv.z, &lv.sr, &lv.r, &lv.g, &lv.b}) v->assign(st, 0.0);
    lv.cells.push_back({0, n, dvec3(0, 0, 1), kPi});
    std::vector<double>&Z = lv.z, &SR = lv.sr, &R = lv.r, &G = lv.g, &B = lv.b;
    std::vector<double> HE(6 * st, 0.0);
    fq::Ring band{&lv, 0.0, kPi};
    band.testOuter = false, band.halfEdges = HE.data();
    for (double e : {0.5, 0.6, 1.0}) {
        const double logRef = std::log(0.9);
        double want[4] = {0, 0, 0, 0}, bound = 0;
        for (std::size_t t = 0; t < n; ++t) {
            const auto& k = cases[t % cases.size()];
            Z[t] = k[0], HE[2 * st + t] = k[1], HE[5 * st + t] = k[2];
            SR[t] = 1e-3 * (1.0 + 0.37 * double(t % 7)), R[t] = 0.5 + 0.1 * double(t % 5);
            G[t] = 2.0 - 0.2 * double(t % 3), B[t] = 1.0 + 0.05 * double(t % 11);
            const double avg = fq::horizonTexelAverage(k[0], k[1], k[2], e, logRef) * SR[t];
            want[0] += avg * R[t], want[1] += avg * G[t], want[2] += avg * B[t], want[3] += avg;
            const double hi = std::max(std::fabs(k[1]), std::fabs(k[2])), lo = std::min(std::fabs(k[1]), std::fabs(k[2]));
            const double sum = std::fabs(k[0]) + hi + lo;
            const double gain = sum > 0 ? std::max(sum * sum / std::max(hi * lo, 1e-8 * sum * sum), 1.0) : 1.0;
            bound += 4e-15 * gain * std::pow(sum, e) / std::pow(0.9, e) * SR[t] * 2.0;
        }
        fq::SelectWeight w;
        w.form = KernelWeight::power, w.e = e, w.logRef = logRef;
        double acc[4] = {0, 0, 0, 0};
        fq::ringSums(band, dvec3(0, 0, 1), w, nullptr, acc);
        ASSERT_GT(want[3], 0.0);
        for (int c = 0; c < 4; ++c) EXPECT_NEAR(acc[c], want[c], bound) << "e " << e << " channel " << c;
    }
}

TEST(FilterErrors, BadParameters) {
    Image src = synthesize(SynthKind::constant, SynthParams{}, Layout::latlong, 16).value();
    FilterOptions o;
    o.exponent = -1;
    EXPECT_FALSE(filterProbe(src, Layout::latlong, Layout::vstrip, 4, o).ok());
    o = FilterOptions{};
    o.kernel = FilterKernel::ggx;
    o.roughness = 1.5;
    EXPECT_FALSE(filterProbe(src, Layout::latlong, Layout::vstrip, 4, o).ok());
    EXPECT_FALSE(filterProbe(src, Layout::latlong, Layout::vstrip, -3, FilterOptions{}).ok());
}

// The kernel table: every name parses back to its row, and the lists and
// ranges read as the CLI's messages print them.
TEST(FilterKernelTable, NamesListsAndRanges) {
    for (const FilterKernelRow& row : kFilterKernels) {
        EXPECT_EQ(parseFilterKernel(row.name), row.kernel);
        EXPECT_STREQ(filterKernelName(row.kernel), row.name);
        EXPECT_EQ(&filterKernelRow(row.kernel), &row);
        EXPECT_EQ(row.parameter == nullptr, *row.parameterText == 0) << row.name;
    }
    EXPECT_FALSE(parseFilterKernel("blur"));
    EXPECT_EQ(filterKernelNameList(), "phong, gauss, ggx, irradiance or chrome");
    EXPECT_EQ(filterKernelNameList([](const FilterKernelRow& r) { return r.weight == KernelWeight::exponential; }),
              "gauss or chrome");
    EXPECT_EQ(mipChainKernelList(), "ggx, phong or gauss");
    const FilterKernelRow& ggx = filterKernelRow(FilterKernel::ggx);
    EXPECT_EQ(filterParameterRangeText(ggx), "(0, 1]");
    EXPECT_EQ(filterParameterRangeText(filterKernelRow(FilterKernel::phong)), "> 0");
    EXPECT_TRUE(filterParameterInRange(ggx, 1.0));
    EXPECT_FALSE(filterParameterInRange(ggx, 1.5));
    EXPECT_FALSE(filterParameterInRange(filterKernelRow(FilterKernel::gauss), 0.0));
    EXPECT_FALSE(filterParameterInRange(filterKernelRow(FilterKernel::gauss), std::nan("")));
    FilterOptions o;
    o.kernel = FilterKernel::gauss;
    o.sharpness = 100;
    EXPECT_EQ(filterParameterText(o), "k=100");
    o.kernel = FilterKernel::irradiance;
    EXPECT_EQ(filterParameterText(o), "");
}

}  // namespace
}  // namespace ibl

namespace ibl {
namespace {

// Other source layouts through the fast path's pyramid levels (irradiance
// picks a coarse level): a constant stays exact, so every level's valid
// texels and solid angles agree with its values (disc rims included).
TEST(FilterConstant, OtherSourceLayoutsThroughPyramid) {
    SynthParams p;
    p.value = {0.25, 0.5, 2.0};
    for (Layout from : {Layout::vstrip, Layout::hcross, Layout::sphere, Layout::octahedral, Layout::paraboloid}) {
        Image src = synthesize(SynthKind::constant, p, from, from == Layout::vstrip || from == Layout::hcross ? 32 : 128).value();
        for (Layout to : {Layout::latlong, Layout::angular}) {
            FilterOptions o;
            o.kernel = FilterKernel::irradiance;
            auto r = filterProbeMeasured(src, from, to, 32, o, true, 8);
            ASSERT_TRUE(r.ok()) << r.error().message;
            EXPECT_GT(r->report->level, 0) << layoutName(from);
            double worst = 0;
            eachTexel(r->image, to, [&](const dvec3&, const float* v) {
                for (int c = 0; c < 3; ++c) worst = std::max(worst, std::abs(v[c] / (test::kPi * p.value[c]) - 1));
            });
            EXPECT_LT(worst, 1e-6) << layoutName(from) << " -> " << layoutName(to);
            EXPECT_LT(r->report->maxRelError, 1e-6) << layoutName(from);
        }
    }
}

}  // namespace
}  // namespace ibl
