// The fast GGX path against the reference quadrature on a captured probe
// (forest.exr, reduced): relative RMS <= 1% (the accuracy target) at
// p = 0.05, 0.3 and 1 on outputs where the fast path filters (the split,
// with every band summed at the texels for p = 0.05 and on coarse cubes for
// p = 0.3; the rings for p = 1), and p = 0.05 at ~1:1, narrower than a
// texel: the conversion, against the texel's area average (its definition
// there). Measured by the report at 48 random texels.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>

#include "ibl/convert.h"
#include "ibl/filter.h"
#include "ibl/io.h"
#include "test_util.h"

namespace ibl {
namespace {

// Forest reduced to a latlong of this width; an empty image when the test
// is skipped (probe missing).
Image forestAt(int width) {
    const std::string forest = test::probePath("forest");
    if (forest.empty()) return Image();
    auto loaded = readImage(forest);
    EXPECT_TRUE(loaded.ok());
    if (!loaded.ok()) return Image();
    auto small = convert(loaded->image, Layout::latlong, Layout::latlong, width);
    EXPECT_TRUE(small.ok());
    return small.ok() ? std::move(small).value() : Image();
}

struct Case {
    double roughness;
    int sourceWidth;  // latlong
    int face;         // vstrip output
    const char* path;
};

TEST(FilterGgxFast, WithinOnePercentOfReference) {
    // p = 0.05 on a 460^2 cube from a 128 x 64 probe: the split with every
    // band summed at the output texels (their grids would be finer than the
    // output) and 2 x 2 texel averages; p = 0.3: bands on coarse grids;
    // p = 1: the rings (the lobe is too wide to split); p = 0.05 on a 32^2
    // cube from the same 128 x 64 probe (~1:1): narrower than a texel, the
    // conversion, within 1% of the texel's area average (one bilinear tap
    // per texel was ~9% on forest at 1:1).
    const Case cases[] = {{0.05, 128, 460, "split"},
                          {0.3, 256, 128, "split"},
                          {1.0, 256, 32, "quadrature"},
                          {0.05, 128, 32, "convert"}};
    for (const Case& c : cases) {
        Image src = forestAt(c.sourceWidth);
        if (IsSkipped()) return;
        ASSERT_FALSE(src.empty());
        FilterOptions o;
        o.kernel = FilterKernel::ggx;
        o.roughness = c.roughness;
        auto r = filterProbeMeasured(src, Layout::latlong, Layout::vstrip, c.face, o, true, 48);
        ASSERT_TRUE(r.ok()) << r.error().message;
        ASSERT_TRUE(r->report.has_value());
        const FilterReport& rep = *r->report;
        std::printf("ggx p=%g %dx%d -> %d^2: %s\n", c.roughness, src.width, src.height, c.face, rep.toJson().c_str());
        EXPECT_EQ(rep.path, c.path) << c.roughness;
        // every texel up to 64^2 faces; beyond, 48 random + a grid of >= 2048 + the hardest
        if (c.face <= 64)
            EXPECT_EQ(rep.directions, 6 * c.face * c.face);
        else
            EXPECT_GE(rep.directions, 2048);
        EXPECT_LE(rep.rmsRelError, 1e-2) << "p=" << c.roughness;
        int bad = 0;
        for (std::size_t k = 0; k < r->image.pixelCount() * r->image.channels; ++k)
            bad += !(std::isfinite(r->image.pixels[k]) && r->image.pixels[k] >= 0);
        EXPECT_EQ(bad, 0);
    }
}

// Compact lights (the case behind the centroid nodes, the exact ring
// partition and the light entries of filter_quadrature.h / filter_fast.h): a dim sky with a
// gradient, a 3 x 2 texel lamp 1.5e5 times brighter and a lone texel 5e5
// brighter, placed off the pyramid's block grid. Every texel of the fast
// result against an independent exhaustive quadrature written here from
// filter.h's weights: rms <= 0.2%, max <= 1%, for irradiance, ggx 0.3 / 0.6
// and phong 16; at the texels with a light within 0.2 rad of their horizon
// (the kink of max(0, n.l)) also the error against the lights' energy
// times a coarse texel radius, <= 1%. (With texel centres as nodes and
// rings tested on each texel's own centre: irradiance 2.8% rms, ggx 0.3
// 8.7%; with centroids but no light entries a light straddling the horizon
// inside one coarse texel was counted whole or not at all: 3.4% of that
// bound, ggx 0.6 0.47% rms.)
double weightOf(FilterKernel k, double c, double param) {
    if (c <= 0) return 0.0;
    switch (k) {
        case FilterKernel::irradiance: return c;
        case FilterKernel::phong: return std::pow(c, param);
        case FilterKernel::gauss: return std::exp(param * (c - 1));  // vMF G_k, k = param
        case FilterKernel::ggx: {
            const double a2 = std::pow(param, 4), nh2 = 0.5 * (1 + c), d = nh2 * (a2 - 1) + 1;
            return a2 / (d * d) * c;
        }
        default: return 0.0;
    }
}

TEST(FilterCompactLight, FastMatchesIndependentQuadratureEveryTexel) {
    const int W = 256, H = 128;
    Image src(W, H, 3);
    for (int j = 0; j < H; ++j)
        for (int i = 0; i < W; ++i) {
            float* p = src.at(i, j);
            p[0] = 0.02f + 0.01f * j / H, p[1] = 0.02f, p[2] = 0.03f - 0.01f * i / W;
        }
    std::vector<std::pair<int, int>> lights;
    for (int j = 37; j < 39; ++j)
        for (int i = 101; i < 104; ++i) {
            src.at(i, j)[0] = src.at(i, j)[1] = src.at(i, j)[2] = 3000.0f;
            lights.push_back({i, j});
        }
    src.at(190, 83)[0] = 1e4f, src.at(190, 83)[1] = 8e3f, src.at(190, 83)[2] = 6e3f;
    lights.push_back({190, 83});
    struct C { FilterKernel k; double param; int face; };
    // ggx 0.3 on a 32^2 cube: at 16^2 it is under 2 texels wide, so a texel
    // average (filter.h), which this centre-value reference is not
    const C cases[] = {{FilterKernel::irradiance, 0, 8}, {FilterKernel::ggx, 0.3, 32}, {FilterKernel::ggx, 0.6, 16},
                       {FilterKernel::phong, 16, 16}, {FilterKernel::gauss, 24, 16}};
    LayoutMap sm(Layout::latlong, W, H);
    std::vector<dvec3> dirs(std::size_t(W) * H);
    std::vector<double> sr(dirs.size());
    double lightEnergy = 0;
    for (int j = 0; j < H; ++j)
        for (int i = 0; i < W; ++i) {
            sm.texelDirection(i, j, dirs[std::size_t(j) * W + i]);
            dirs[std::size_t(j) * W + i] = glm::normalize(dirs[std::size_t(j) * W + i]);
            sr[std::size_t(j) * W + i] = sm.texelSolidAngle(i, j);
        }
    for (auto [i, j] : lights) lightEnergy += src.at(i, j)[0] * sr[std::size_t(j) * W + i];
    for (const C& c : cases) {
        FilterOptions o;
        o.kernel = c.k;
        o.roughness = c.k == FilterKernel::ggx ? c.param : 0.3;
        o.exponent = c.k == FilterKernel::phong ? c.param : 64;
        o.sharpness = c.k == FilterKernel::gauss ? c.param : 100;
        auto r = filterProbe(src, Layout::latlong, Layout::vstrip, c.face, o);
        ASSERT_TRUE(r.ok()) << r.error().message;
        LayoutMap om(Layout::vstrip, r->width, r->height);
        double sum2 = 0, worst = 0, worstStraddle = 0;
        int count = 0, straddling = 0;
        for (int j = 0; j < r->height; ++j)
            for (int i = 0; i < r->width; ++i) {
                dvec3 m;
                ASSERT_TRUE(om.texelDirection(i, j, m));
                m = glm::normalize(m);
                double num[3] = {0, 0, 0}, den = 0;
                for (std::size_t t = 0; t < dirs.size(); ++t) {
                    const double w = weightOf(c.k, glm::dot(m, dirs[t]), c.param) * sr[t];
                    if (w == 0) continue;
                    const float* p = src.pixels.data() + 3 * t;
                    for (int ch = 0; ch < 3; ++ch) num[ch] += w * p[ch];
                    den += w;
                }
                const double scale = c.k == FilterKernel::irradiance ? test::kPi : 1.0;
                double d2 = 0, r2 = 0;
                for (int ch = 0; ch < 3; ++ch) {
                    const double want = scale * num[ch] / den, got = r->at(i, j)[ch];
                    ASSERT_TRUE(std::isfinite(got) && got >= 0);
                    d2 += (got - want) * (got - want), r2 += want * want;
                }
                const double rel = std::sqrt(d2 / r2);
                bool nearHorizon = false;
                for (auto [li, lj] : lights)
                    nearHorizon |= std::abs(glm::dot(m, dirs[std::size_t(lj) * W + li])) < std::sin(0.2);
                if (nearHorizon) {
                    // a light within 0.2 rad of the horizon: also its error
                    // against the light's energy times a coarse texel radius
                    worstStraddle = std::max(worstStraddle, std::sqrt(d2 / 3) / (lightEnergy * 0.1));
                    ++straddling;
                }
                sum2 += rel * rel, worst = std::max(worst, rel), ++count;
            }
        const double rms = std::sqrt(sum2 / count);
        std::printf("%s %g face %d: rms %.3g max %.3g over %d texels", filterKernelName(c.k), c.param, c.face, rms,
                    worst, count);
        if (straddling) std::printf("; %d with a light at the horizon: error / bound %.3g", straddling, worstStraddle);
        std::printf("\n");
        EXPECT_LE(rms, 2e-3) << filterKernelName(c.k) << " " << c.param;
        EXPECT_LE(worst, 1e-2) << filterKernelName(c.k) << " " << c.param;
        EXPECT_LE(worstStraddle, 1e-2);
    }
}

}  // namespace
}  // namespace ibl
