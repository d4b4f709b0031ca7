// The fast GGX path against the reference quadrature on a captured probe
// (forest.exr, reduced): relative RMS <= 1% (the issue's accuracy target) at
// p = 0.05, 0.3 and 1 on outputs where the fast path filters (the split,
// with every band summed at the texels for p = 0.05 and on coarse cubes for
// p = 0.3; the rings for p = 1), and p = 0.05 at ~1:1, narrower than a
// texel: the conversion, against the texel's area average (its definition
// there: the exact average of the piecewise-constant source texels).
// Measured by the report at 48 random texels.
#include <gtest/gtest.h>

#include <algorithm>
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
    double maxRms;    // the report's rms relative error
};

TEST(FilterGgxFast, WithinOnePercentOfReference) {
    // p = 0.05 on a 460^2 cube from a 128 x 64 probe: the split with every
    // band summed at the output texels (their grids would be finer than the
    // output) and 2 x 2 texel averages; p = 0.3: bands on coarse grids;
    // p = 1: the rings (the lobe is too wide to split); p = 0.05 on a 32^2
    // cube from the same 128 x 64 probe (~1:1): narrower than a texel, the
    // conversion, against the exact area average of the source texels, its
    // definition (a bilinear reconstruction was 13.2% rms here).
    const Case cases[] = {{0.05, 128, 460, "split", 1e-2},
                          {0.3, 256, 128, "split", 1e-2},
                          {1.0, 256, 32, "quadrature", 1e-2},
                          {0.05, 128, 32, "convert", 1e-3}};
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
        EXPECT_LE(rep.rmsRelError, c.maxRms) << "p=" << c.roughness;
        if (rep.path == "convert") {
            EXPECT_EQ(rep.reference, "exact area average of the source texels");
        }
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


// ---- the worst texel (issue 15 section 2) ----------------------------------
//
// The fast path's largest error, not its average: at a texel, the largest
// channel error relative to the texel's luminance (FilterReport's
// max_channel_rel_error) against an exhaustive sum written here, over every
// source texel with its exact solid angle and weightOf's GGX weight. Goal:
// <= 2% (the split's coarse parts read their lights bilinearly from a grid;
// a light near a texel's horizon or a lamp a lobe's tail away came out 3-6%
// off, up to 25% in a dark texel's blue).
struct BruteForce {
    const Image& src;
    std::vector<dvec3> dirs;
    std::vector<double> sr;
    explicit BruteForce(const Image& s) : src(s) {
        LayoutMap sm(Layout::latlong, s.width, s.height);
        dirs.resize(std::size_t(s.width) * s.height), sr.resize(dirs.size());
        for (int j = 0; j < s.height; ++j)
            for (int i = 0; i < s.width; ++i) {
                const std::size_t t = std::size_t(j) * s.width + i;
                sm.texelDirection(i, j, dirs[t]);
                dirs[t] = glm::normalize(dirs[t]);
                sr[t] = sm.texelSolidAngle(i, j);
            }
    }
    // sum L W Omega / sum W Omega at m (ggx: weightOf's form, alpha^2 hoisted)
    void at(const dvec3& m, FilterKernel k, double param, double* rgb) const {
        double num[3] = {0, 0, 0}, den = 0;
        const double a2 = std::pow(param, 4);
        for (std::size_t t = 0; t < dirs.size(); ++t) {
            const double c = glm::dot(m, dirs[t]);
            if (c <= 0) continue;
            double w;
            if (k == FilterKernel::ggx) {
                const double d = 0.5 * (1 + c) * (a2 - 1) + 1;
                w = a2 / (d * d) * c * sr[t];
            } else {
                w = weightOf(k, c, param) * sr[t];
            }
            if (w == 0) continue;
            const float* p = src.pixels.data() + std::size_t(src.channels) * t;
            for (int c = 0; c < 3; ++c) num[c] += w * p[c];
            den += w;
        }
        for (int c = 0; c < 3; ++c) rgb[c] = num[c] / den;
    }
};

double luminanceOf(const double* rgb) { return 0.2126 * rgb[0] + 0.7152 * rgb[1] + 0.0722 * rgb[2]; }

// The largest channel error of texel (i, j) of out (vstrip) relative to the
// reference's luminance.
double channelErrorAt(const Image& out, int i, int j, const BruteForce& ref, FilterKernel k, double param,
                      double* want = nullptr) {
    LayoutMap om(Layout::vstrip, out.width, out.height);
    dvec3 m;
    EXPECT_TRUE(om.texelDirection(i, j, m));
    double rgb[3];
    ref.at(glm::normalize(m), k, param, rgb);
    double worst = 0;
    for (int c = 0; c < 3; ++c) worst = std::max(worst, std::fabs(out.at(i, j)[c] - rgb[c]));
    if (want) std::copy_n(rgb, 3, want);
    return worst / luminanceOf(rgb);
}

TEST(FilterWorstTexel, IssueTexelsWithinTwoPercent) {
    // ggx 0.5 at 32^2 from the full 1024 x 512 probes: studio's +Y face
    // centre (its lamp 48 degrees away, in the lobe's tail) and sunrise's dark
    // ground at (15, 114) (the sun near that texel's horizon): 3.2% and 6.6%
    // before the lights of the coarse parts were summed at every texel
    struct Texel { const char* probe; int i, j; };
    const Texel texels[] = {{"studio", 16, 80}, {"studio", 15, 79}, {"sunrise", 15, 114}};
    for (const Texel& t : texels) {
        const std::string path = test::probePath(t.probe);
        if (path.empty()) return;
        auto loaded = readImage(path);
        ASSERT_TRUE(loaded.ok()) << loaded.error().message;
        const Image& src = loaded->image;
        ASSERT_EQ(src.width, 1024);
        FilterOptions o;
        o.kernel = FilterKernel::ggx;
        o.roughness = 0.5;
        auto r = filterProbe(src, Layout::latlong, Layout::vstrip, 32, o);
        ASSERT_TRUE(r.ok()) << r.error().message;
        const BruteForce ref(src);
        double want[3];
        const double err = channelErrorAt(*r, t.i, t.j, ref, FilterKernel::ggx, 0.5, want);
        std::printf("%s (%d, %d): fast %.4g %.4g %.4g, exhaustive %.4g %.4g %.4g: %.3g of the luminance\n", t.probe,
                    t.i, t.j, r->at(t.i, t.j)[0], r->at(t.i, t.j)[1], r->at(t.i, t.j)[2], want[0], want[1], want[2],
                    err);
        EXPECT_LE(err, 0.02) << t.probe << " (" << t.i << ", " << t.j << ")";
    }
}

TEST(FilterWorstTexel, SmallBrightCapBesideDarkGround) {
    // A dim sky over a darker ground and a cap of 1.5 degrees 3 degrees
    // above the horizon, 1e5 times the ground: the sun of a sunrise. Every
    // texel of ggx 0.5 at 32^2 (the split, its tail on a coarse grid) and
    // ggx 0.25 at 64^2 (core, bands and tail) against the exhaustive sum:
    // max channel error <= 2% of the luminance, rms <= 0.5%.
    const int W = 256, H = 128;
    Image src(W, H, 3);
    LayoutMap sm(Layout::latlong, W, H);
    const double elev = 3.0 * test::kPi / 180, az = 0.6;
    const dvec3 sun(std::sin(az) * std::cos(elev), std::sin(elev), std::cos(az) * std::cos(elev));
    int capTexels = 0;
    for (int j = 0; j < H; ++j)
        for (int i = 0; i < W; ++i) {
            dvec3 w;
            sm.texelDirection(i, j, w);
            w = glm::normalize(w);
            float* p = src.at(i, j);
            if (w.y < 0) p[0] = 0.012f, p[1] = 0.010f, p[2] = 0.002f;  // ground
            else p[0] = 0.05f + 0.05f * float(w.y), p[1] = 0.07f + 0.05f * float(w.y), p[2] = 0.1f + 0.1f * float(w.y);
            if (glm::dot(w, sun) > std::cos(1.5 * test::kPi / 180)) p[0] = p[1] = 1000.0f, p[2] = 800.0f, ++capTexels;
        }
    ASSERT_GE(capTexels, 2);
    const BruteForce ref(src);
    for (auto [roughness, face] : {std::pair{0.5, 32}, std::pair{0.25, 64}}) {
        FilterOptions o;
        o.kernel = FilterKernel::ggx;
        o.roughness = roughness;
        auto r = filterProbeMeasured(src, Layout::latlong, Layout::vstrip, face, o, false);
        ASSERT_TRUE(r.ok()) << r.error().message;
        const Image& out = r->image;
        double worst = 0, sum2 = 0;
        int count = 0, wi = 0, wj = 0;
        for (int j = 0; j < out.height; ++j)
            for (int i = 0; i < out.width; ++i) {
                const double e = channelErrorAt(out, i, j, ref, FilterKernel::ggx, roughness);
                sum2 += e * e, ++count;
                if (e > worst) worst = e, wi = i, wj = j;
            }
        const double rms = std::sqrt(sum2 / count);
        std::printf("ggx %g at %d^2: rms %.3g, max %.3g at (%d, %d), of the luminance per channel\n", roughness, face,
                    rms, worst, wi, wj);
        EXPECT_LE(worst, 0.02) << roughness;
        EXPECT_LE(rms, 0.005) << roughness;
    }
}

TEST(FilterWorstTexel, DarkRoofBesideABrightSkyOpening) {
    // courtyard at 128^2, p = 0.5 (ggx 0.5, phong at the chain's matched
    // exponent 1 / w^2 = 9.656): the +Y face texel (75, 315) sees the dark
    // roof in its core and the sky opening (bright, extended, under the
    // light threshold) in the parts read from the coarse grids. With
    // bilinear reads of those grids it was 2.4% (ggx) and 3.5% (phong) of
    // its luminance off; the parts' functions are smooth enough for a cubic
    // read (filter_split.cpp PartGrid).
    const std::string path = test::probePath("courtyard");
    if (path.empty()) return;
    auto loaded = readImage(path);
    ASSERT_TRUE(loaded.ok()) << loaded.error().message;
    const Image& src = loaded->image;
    const BruteForce ref(src);
    for (auto [kernel, param] : {std::pair{FilterKernel::ggx, 0.5}, std::pair{FilterKernel::phong, 9.656}}) {
        FilterOptions o;
        o.kernel = kernel;
        (kernel == FilterKernel::ggx ? o.roughness : o.exponent) = param;
        auto r = filterProbe(src, Layout::latlong, Layout::vstrip, 128, o);
        ASSERT_TRUE(r.ok()) << r.error().message;
        for (auto [i, j] : {std::pair{75, 315}, std::pair{74, 315}, std::pair{75, 316}}) {
            double want[3];
            const double err = channelErrorAt(*r, i, j, ref, kernel, param, want);
            std::printf("%s %g (%d, %d): fast %.4g %.4g %.4g, exhaustive %.4g %.4g %.4g: %.3g of the luminance\n",
                        kernel == FilterKernel::ggx ? "ggx" : "phong", param, i, j, r->at(i, j)[0],
                        r->at(i, j)[1], r->at(i, j)[2], want[0], want[1], want[2], err);
            EXPECT_LE(err, 0.02) << param << " (" << i << ", " << j << ")";
        }
    }
}

}  // namespace
}  // namespace ibl
