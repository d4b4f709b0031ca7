// The product sampler of integrate.h ("product", integrate_product.cpp)
// against independent checks: chi-square of its samples against its own
// density integrated over every texel (a quadrature in (u, v), not the
// sampler), the density integrating to 1, a sample's reported density equal
// to pdf(w); and the method unbiased with honest standard errors against the
// `reference` quadrature on real probes (a z-score over many seeds and
// 4-sigma coverage). Closed forms on analytic probes run for every method in
// test_integrate.cpp.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "ibl/integrate.h"
#include "ibl/io.h"
#include "integrate_internal.h"
#include "test_util.h"

namespace ibl {
namespace {

using test::kPi;

constexpr int kChiSamples = 200000;
constexpr double kMinP = 1e-4;

// A 64 x 32 latlong probe: values from a fixed PCG stream in [0, 1), a hot
// 2 x 2 cluster of 500 and a black band (texels of probability 0).
Image testProbe() {
    Image img;
    img.allocate(64, 32, 3);
    Pcg32 rng(7);
    for (int j = 0; j < img.height; ++j)
        for (int i = 0; i < img.width; ++i) {
            float* p = img.at(i, j);
            const bool black = j >= 20 && j < 23;
            for (int c = 0; c < 3; ++c) p[c] = black ? 0.0f : float(rng.next01());
        }
    for (int j = 9; j < 11; ++j)
        for (int i = 30; i < 32; ++i)
            for (int c = 0; c < 3; ++c) img.at(i, j)[c] = 500.0f;
    return img;
}

struct Fixture {
    Image img = testProbe();
    LayoutMap map{Layout::latlong, 64, 32};
    EnvDistribution env = EnvDistribution::build(img, Layout::latlong).value();
};

// Samples of the product distribution binned per texel against the density
// integrated over each texel (q x q midpoints in (u, v), weighted by the
// layout's Jacobian), for B = 2^level.
void checkProductSampler(const Fixture& fx, const Brdf& brdf, const Query& query, int level) {
    const detail::CellLevel fine = detail::buildCellLevel(fx.env, fx.map, 1 << level, {});
    const detail::CellLevel coarse = detail::buildCellLevel(fx.env, fx.map, 1 << detail::kProductCoarseLog2, {});
    IntegrateOptions opt;
    const detail::ProductInputs in{&fx.img, &fx.map, &fx.env, &fine, &coarse, &brdf, &opt};
    const detail::QueryCtx q = detail::makeCtx(query);
    detail::ProductBuffers buffers;
    const detail::ProductDistribution dist(in, q, buffers);
    ASSERT_GT(dist.total(), 0.0);
    const int W = fx.img.width, H = fx.img.height;
    std::vector<double> observed(std::size_t(W) * H, 0.0), expected(observed.size(), 0.0);
    Pcg32 rng(11 + level);
    int badPdf = 0, badTexel = 0;
    for (int k = 0; k < kChiSamples; ++k) {
        const double a = rng.next01();
        double pdf = 0.0;
        int si = -1, sj = -1;
        const dvec3 w = dist.sample({a, rng.next01()}, pdf, si, sj);
        ASSERT_TRUE(pdf > 0.0 && std::isfinite(pdf)) << "sample " << k;
        const dvec2 uv = fx.map.toUv(w);
        const int i = std::clamp(int(uv.x * W), 0, W - 1), j = std::clamp(int(uv.y * H), 0, H - 1);
        if (i != si || j != sj) ++badTexel;
        observed[std::size_t(j) * W + i] += 1;
        if (fx.img.at(i, j)[0] == 0.0f) ++badTexel;
        if (!(std::fabs(dist.pdf(w) - pdf) <= 1e-9 * pdf)) ++badPdf;
    }
    EXPECT_EQ(badPdf, 0) << "pdf(w) differs from the sample's pdf";
    EXPECT_EQ(badTexel, 0) << "samples in black texels (probability 0) or not in the texel reported";
    constexpr int kSub = 4;
    double total = 0.0;
    for (int j = 0; j < H; ++j)
        for (int i = 0; i < W; ++i) {
            double sum = 0.0;
            for (int b = 0; b < kSub; ++b)
                for (int a = 0; a < kSub; ++a) {
                    const double u = (i + (a + 0.5) / kSub) / W, v = (j + (b + 0.5) / kSub) / H;
                    dvec3 w;
                    if (fx.map.toDirection(u, v, w)) sum += dist.pdf(w) * fx.map.jacobian(u, v);
                }
            const double p = sum / (double(kSub) * kSub * W * H);
            expected[std::size_t(j) * W + i] = p * kChiSamples;
            total += p;
        }
    // the density is uniform in (u, v) inside a texel: the midpoints are exact up to rounding
    EXPECT_NEAR(total, 1.0, 1e-9) << "the density does not integrate to 1";
    char label[96];
    std::snprintf(label, sizeof label, "product %s B=%d texels", brdfKindName(brdf.kind), 1 << level);
    test::expectFit(label, test::chiSquare(expected, observed), kMinP);
}

Brdf ggx(double p) {
    Brdf b;
    b.kind = BrdfKind::ggx;
    b.roughness = p;
    return b;
}

// The cell weight's evaluator (ScalarLobe) is f cos: per channel against
// the oracle of this file's sibling, brdfEvalCos (itself tested against
// test_integrate.cpp's own BRDFs), and its scalar the mean over RGB.
TEST(ProductSampler, ScalarLobeIsBrdfEvalCos) {
    Pcg32 rng(3);
    Brdf phong;
    phong.kind = BrdfKind::phong;
    phong.exponent = 37.0;
    phong.albedo = {0.2, 0.5, 0.9};
    Brdf lambert;
    lambert.albedo = {0.9, 0.4, 0.1};
    Brdf metal = ggx(0.25);
    metal.f0 = {0.95, 0.64, 0.54};
    int checked = 0;
    for (const Brdf& b : {lambert, phong, ggx(0.0), ggx(0.1), metal, ggx(1.0)})
        for (int k = 0; k < 2000; ++k) {
            auto dir = [&] {
                const double z = 2.0 * rng.next01() - 1.0, phi = 2.0 * kPi * rng.next01(), s = std::sqrt(1 - z * z);
                return dvec3(s * std::cos(phi), s * std::sin(phi), z);
            };
            const dvec3 n = dir(), v0 = dir(), l = dir();
            const dvec3 v = glm::dot(n, v0) > 0.05 ? v0 : glm::normalize(v0 + 2.0 * n);
            if (!(glm::dot(n, v) > 0.01)) continue;
            const detail::QueryCtx q = detail::makeCtx({n, v});
            const detail::ScalarLobe f(b, q);
            const Rgb want = brdfEvalCos(b, q.n, q.v, l), got = f.rgb(l);
            for (int c = 0; c < 3; ++c)
                EXPECT_NEAR(got[c], want[c], 1e-9 * std::max(1.0, want[c])) << brdfDescription(b) << " sample " << k;
            EXPECT_NEAR(f(l), (got[0] + got[1] + got[2]) / 3.0, 1e-12 * std::max(1.0, f(l)));
            ++checked;
        }
    EXPECT_GT(checked, 10000);
}

TEST(ProductSampler, ChiSquareAndDensity) {
    const Fixture fx;
    const dvec3 n = glm::normalize(dvec3(0.3, 0.9, -0.2));
    const dvec3 v = glm::normalize(dvec3(-0.6, 0.5, 0.1));
    Brdf lambert;
    Brdf phong;
    phong.kind = BrdfKind::phong;
    phong.exponent = 20.0;
    for (int level : {0, 2, 3}) checkProductSampler(fx, ggx(0.5), {n, v}, level);
    checkProductSampler(fx, lambert, {n, n}, 4);
    checkProductSampler(fx, phong, {n, v}, 1);
}

// A lobe whose cone sees no light: straight up over a probe lit below the
// horizon only gives 0 (the product technique is empty, BRDF sampling
// alone); tilted so that only the lobe's tail reaches the light, the
// coarse cells of the tail carry it: the reference within 4.5 stderr.
TEST(ProductSampler, EmptyLobeAndTail) {
    Image img;
    img.allocate(64, 32, 3);
    for (int j = 0; j < 32; ++j)
        for (int i = 0; i < 64; ++i)
            for (int c = 0; c < 3; ++c) img.at(i, j)[c] = j < 16 ? 0.0f : 1.0f;  // lower half lit
    const PreparedProbe probe = PreparedProbe::create(img, Layout::latlong).value();
    IntegrateOptions opt;
    opt.method = IntegrateMethod::product;
    opt.samples = 4096;
    const Brdf b = ggx(0.05);
    const IntegrateRun run = integrate(probe, b, opt, {{{0, 1, 0}, {0, 1, 0}}}).value();
    EXPECT_EQ(run.results[0].value[0], 0.0);
    const dvec3 n = glm::normalize(dvec3(1, 0.2, 0));
    IntegrateOptions ro = opt;
    ro.method = IntegrateMethod::reference;
    const double want = integrate(probe, b, ro, {{n, n}}).value().results[0].value[0];
    const QueryResult got = integrate(probe, b, opt, {{n, n}}).value().results[0];
    ASSERT_GT(want, 0.0);
    EXPECT_LE(std::fabs(got.value[0] - want), 4.5 * got.stderror[0] + 1e-6 * want)
        << got.value[0] << " +- " << got.stderror[0] << " vs reference " << want;
}

// Unbiased with honest errors on real probes: for each query the estimates
// of S seeds (256 Sobol points, 8 replicates each) pooled,
//   Z = sum_s (x_s - ref) / sqrt(sum_s stderr_s^2),
// is a standard normal when the method is unbiased and its errors honest
// (S = 16 replicate spreads of 7 dof each: 112 dof in the pooled variance),
// so |Z| <= 4.5 for every one of the 4 x 12 x 2 queries fails by chance with
// probability ~3e-4. Coverage: |x_s - ref| <= 4 stderr_s for >= 95% of the
// (query, seed) pairs (Student t with 7 dof: 99.5%). The reference resolves
// narrow lobes (integrate.h) well within these errors.
TEST(ProductIntegrate, UnbiasedWithHonestErrorsOnRealProbes) {
    for (const char* name : {"forest", "interior"}) {
        const std::string path = test::probePath(name);
        if (path.empty()) return;
        Result<LoadedImage> loaded = readImage(path);
        ASSERT_TRUE(loaded.ok()) << path;
        const PreparedProbe probe = PreparedProbe::create(loaded.value().image, Layout::latlong).value();
        std::vector<Query> qs;
        for (int k = 0; k < 12; ++k) {
            const double y = 1.0 - (2.0 * k + 1.0) / 12.0, r = std::sqrt(1.0 - y * y), phi = 2.4 * k;
            const dvec3 n{r * std::cos(phi), y, r * std::sin(phi)};
            const double tilt = (k % 3) * 0.6;
            qs.push_back({n, Frame::fromNormal(n).toWorld({std::sin(tilt), 0.0, std::cos(tilt)})});
        }
        Brdf lambert, phong;
        phong.kind = BrdfKind::phong;
        phong.exponent = 50.0;
        for (const Brdf& b : {lambert, phong, ggx(0.1), ggx(0.3)}) {
            IntegrateOptions ro;
            ro.method = IntegrateMethod::reference;
            const IntegrateRun ref = integrate(probe, b, ro, qs).value();
            constexpr int kSeeds = 16;
            std::vector<double> dev(qs.size(), 0.0), var(qs.size(), 0.0);
            int covered = 0, counted = 0;
            for (int s = 0; s < kSeeds; ++s) {
                IntegrateOptions o;
                o.method = IntegrateMethod::product;
                o.samples = 256;
                o.seed = 100 + s;
                const IntegrateRun run = integrate(probe, b, o, qs).value();
                for (std::size_t q = 0; q < qs.size(); ++q) {
                    const double x = run.results[q].value[1], se = run.results[q].stderror[1];
                    const double want = ref.results[q].value[1];
                    dev[q] += x - want;
                    var[q] += se * se;
                    ++counted;
                    covered += std::fabs(x - want) <= 4.0 * se;
                }
            }
            double worst = 0.0;
            for (std::size_t q = 0; q < qs.size(); ++q) {
                if (ref.results[q].value[1] <= 0.0) continue;
                const double z = dev[q] / std::sqrt(var[q]);
                worst = std::max(worst, std::fabs(z));
                EXPECT_LE(std::fabs(z), 4.5) << name << " " << brdfDescription(b) << " query " << q << ": z " << z;
            }
            const double coverage = double(covered) / counted;
            std::printf("[ product  ] %s %s: worst |z| %.2f, 4-sigma coverage %.3f\n", name, brdfDescription(b).c_str(),
                        worst, coverage);
            EXPECT_GE(coverage, 0.95) << name << " " << brdfDescription(b);
        }
    }
}

}  // namespace
}  // namespace ibl
