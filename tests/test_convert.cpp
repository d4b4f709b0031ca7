// Conversion: constants exact, energy kept with a real-size sun, no aliasing
// on a fine checker, smooth probes within 0.2% of the analytic texel
// average, seamless upsampling, and the orientation applied as documented.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <functional>
#include <random>

#include "ibl/convert.h"
#include "ibl/io.h"
#include "ibl/orient.h"
#include "maps.h"
#include "sampler.h"
#include "test_util.h"

using namespace ibl;
using namespace ibl::test;

namespace {

long long smallSize(Layout l) { return isCubeLayout(l) ? 12 : 40; }

Image make(Layout l, long long n, const RadianceFn& f) {
    auto s = layoutImageSize(l, n);
    EXPECT_TRUE(s.ok());
    return pointSampled(l, s->width, s->height, f);
}

// 4096 x 2048 latlong: sky of 1 and a 0.27-degree sun of 1e5 at `sunDir`,
// the sun's texels holding their exact coverage (16 x 16 sub-samples).
Image sunProbe(int W, const dvec3& sunDir, double halfAngle) {
    int H = W / 2;
    Image img(W, H, 3, 1.0f);
    LayoutMap m(Layout::latlong, W, H);
    double cosT = std::cos(halfAngle);
    dvec2 c = m.toUv(sunDir);
    int ci = int(c.x * W), cj = int(c.y * H);
    int r = int(std::ceil(halfAngle / (kPi / H))) + 3;
    for (int j = std::max(0, cj - r); j < std::min(H, cj + r + 1); ++j)
        for (int i = ci - 4 * r; i <= ci + 4 * r; ++i) {
            int ii = ((i % W) + W) % W;
            const int n = 16;
            int in = 0;
            for (int b = 0; b < n; ++b)
                for (int a = 0; a < n; ++a) {
                    dvec3 w;
                    m.toDirection((ii + (a + 0.5) / n) / W, (j + (b + 0.5) / n) / H, w);
                    in += glm::dot(w, sunDir) >= cosT;
                }
            float v = float(1.0 + (1e5 - 1.0) * in / double(n * n));
            float* p = img.at(ii, j);
            p[0] = p[1] = p[2] = v;
        }
    return img;
}

bool crossesRim(const LayoutMap& m, int i, int j) {
    for (int k = 0; k < 4; ++k) {
        dvec3 w;
        if (!m.toDirection((i + (k & 1) * 0.999999) / m.width(), (j + (k >> 1) * 0.999999) / m.height(), w))
            return true;
    }
    return false;
}

// A W x W/2 latlong checker of cell x cell texels, 0 and 1.
Image checker(int W, int cell) {
    Image src(W, W / 2, 3);
    for (int j = 0; j < src.height; ++j)
        for (int i = 0; i < W; ++i) {
            float v = ((i / cell + j / cell) % 2) ? 1.0f : 0.0f;
            float* p = src.at(i, j);
            p[0] = p[1] = p[2] = v;
        }
    return src;
}

// The latlong's texel value in direction w (its piecewise-constant function).
std::function<double(const dvec3&)> nearestTexel(const Image& src) {
    return [&src, sm = LayoutMap(Layout::latlong, src.width, src.height)](const dvec3& w) {
        dvec2 uv = sm.toUv(w);
        int i = std::min(src.width - 1, int(uv.x * src.width)), j = std::min(src.height - 1, int(uv.y * src.height));
        return double(src.at(i, j)[0]);
    };
}

}  // namespace

TEST(Convert, ConstantIsExactEveryPair) {
    auto one = [](const dvec3&, double* v) { v[0] = 0.25, v[1] = 1.5, v[2] = 3.0; };
    for (Layout from : kAllLayouts) {
        Image src = make(from, smallSize(from), one);
        for (Layout to : kAllLayouts) {
            for (long long n : {smallSize(to) / 4 * 2, smallSize(to) * 4}) {  // down and up
                auto out = convert(src, from, to, n);
                ASSERT_TRUE(out.ok()) << out.error().message;
                LayoutMap m(to, out->width, out->height);
                for (int j = 0; j < out->height; ++j)
                    for (int i = 0; i < out->width; ++i) {
                        const float* p = out->at(i, j);
                        if (m.texelSolidAngle(i, j) == 0) {
                            ASSERT_EQ(p[0], 0.0f);
                            ASSERT_EQ(p[3], 0.0f) << "empty texel alpha";
                            continue;
                        }
                        ASSERT_NEAR(p[0], 0.25, 1e-6) << layoutName(from) << "->" << layoutName(to) << " " << i << "," << j;
                        ASSERT_NEAR(p[1], 1.5, 1e-6);
                        ASSERT_NEAR(p[2], 3.0, 1e-6);
                        if (out->channels == 4) {
                            ASSERT_EQ(p[3], 1.0f);
                        }
                    }
            }
        }
    }
}

// Energy (integral of L over the sphere) within 0.1% for a real-size sun,
// at several sun positions (face centre, near a cube edge, near the pole).
TEST(Convert, EnergyKeptWithRealSizeSun) {
    const int W = 4096;
    const double half = 0.135 * kPi / 180;
    struct Target {
        Layout l;
        long long n;
    } targets[] = {{Layout::vstrip, 32}, {Layout::vstrip, 128}, {Layout::latlong, 256}, {Layout::sphere, 512},
                   {Layout::angular, 512}, {Layout::octahedral, 512}, {Layout::paraboloid, 512}, {Layout::hcross, 64},
                   // a quarter of the source's resolution (cube: the exact area average; latlong: the separable box)
                   {Layout::vstrip, 256}, {Layout::latlong, 1024},
                   // mild downsampling (1 to 2 source texels per output texel) and the default size
                   {Layout::vstrip, 1024}, {Layout::vstrip, 700}, {Layout::latlong, 2900}};
    for (dvec3 sun : {glm::normalize(dvec3(0.3, 0.5, 0.8)), glm::normalize(dvec3(1, 0.999, 0.2)),
                      glm::normalize(dvec3(0.05, 1, 0.02))}) {
        Image src = sunProbe(W, sun, half);
        double e0 = energy(src, Layout::latlong);
        for (const Target& t : targets) {
            auto t0 = std::chrono::steady_clock::now();
            auto out = convert(src, Layout::latlong, t.l, t.n);
            double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
            ASSERT_TRUE(out.ok());
            double e1 = energy(*out, t.l);
            std::printf("  sun (%.2f,%.2f,%.2f) -> %s %lld: energy error %+.5f%% (%.2f s)\n", sun.x, sun.y, sun.z,
                        layoutName(t.l), t.n, 100 * (e1 / e0 - 1), secs);
            EXPECT_NEAR(e1 / e0, 1.0, 1e-3) << layoutName(t.l) << " " << t.n;
        }
    }
}

// A 4096 x 2048 checker of 16-pixel cells to a 16 and a 32 cube: every texel
// within 1% of the contrast of its true average, computed independently by
// a dense nearest-texel integration of the source over the output texel.
TEST(Convert, CheckerDoesNotAlias) {
    const Image src = checker(4096, 16);
    const std::function<double(const dvec3&)> lookup = nearestTexel(src);
    for (long long n : {16LL, 32LL}) {
        auto out = convert(src, Layout::latlong, Layout::vstrip, n);
        ASSERT_TRUE(out.ok());
        LayoutMap m(Layout::vstrip, out->width, out->height);
        double worst = 0;
        int ref = n == 16 ? 160 : 96;
        for (int j = 0; j < out->height; ++j)
            for (int i = 0; i < out->width; ++i) {
                double truth = texelAverage(m, i, j, ref, lookup);
                worst = std::max(worst, std::fabs(out->at(i, j)[0] - truth));
            }
        std::printf("  checker -> %lld cube: worst texel error %.4f of the contrast\n", n, worst);
        EXPECT_LT(worst, 0.01) << "cube " << n;
    }
}

// The checker at a quarter of its resolution (a 256 cube, 4.6 source texels
// per output texel: the exact area average, convert_area.h), where each
// texel at a cell edge or a face edge takes its exact share: every texel
// of a staggered fifth within 1% of the contrast of the dense integral
// (96 x 96 midpoint samples: the oracle's own resolution is ~0.5%).
TEST(Convert, CheckerDoesNotAliasAtAQuarter) {
    const Image src = checker(4096, 16);
    const std::function<double(const dvec3&)> lookup = nearestTexel(src);
    const int N = 256;
    auto out = convert(src, Layout::latlong, Layout::vstrip, N);
    ASSERT_TRUE(out.ok());
    LayoutMap m(Layout::vstrip, out->width, out->height);
    double worst = 0;
    int count = 0;
    for (int j = 0; j < out->height; j += 5)
        for (int i = (j / 5) % 5; i < out->width; i += 5) {
            worst = std::max(worst, std::fabs(out->at(i, j)[0] - texelAverage(m, i, j, 96, lookup)));
            ++count;
        }
    std::printf("  checker -> 256 cube: worst of %d texels %.4f of the contrast\n", count, worst);
    EXPECT_LT(worst, 0.01);
}

// The same checker splatted into an octahedral map and a paraboloid pair
// (strong downsamples: their texels mostly splatted, the rim's and the
// seams' gathered), against the same dense integration: every texel within
// 1% of the contrast, rim texels included. (Sphere and angular maps miss it
// near their rims, where texels are gathered: docs/performance.md, conversion.)
TEST(Convert, CheckerDoesNotAliasIntoOctahedralAndParaboloid) {
    const Image src = checker(4096, 16);
    const std::function<double(const dvec3&)> lookup = nearestTexel(src);
    for (auto [to, n] : {std::pair{Layout::octahedral, 32LL}, {Layout::paraboloid, 64LL}}) {
        auto out = convert(src, Layout::latlong, to, n);
        ASSERT_TRUE(out.ok());
        LayoutMap m(to, out->width, out->height);
        double worst = 0, worstRim = 0;
        for (int j = 0; j < out->height; ++j)
            for (int i = 0; i < out->width; ++i) {
                if (m.texelSolidAngle(i, j) == 0) continue;
                const double e = std::fabs(out->at(i, j)[0] - texelAverage(m, i, j, 192, lookup));
                double& w = crossesRim(m, i, j) ? worstRim : worst;
                w = std::max(w, e);
            }
        std::printf("  checker -> %s %lld: worst texel error %.4f of the contrast (rim texels %.4f)\n", layoutName(to), n,
                    worst, worstRim);
        EXPECT_LT(worst, 0.01) << layoutName(to);
        EXPECT_LT(worstRim, 0.01) << layoutName(to);
    }
}

// Smooth probes: every texel within 0.2% of the analytic texel average, for
// every target layout, downsampling and upsampling.
TEST(Convert, SmoothProbeMatchesAnalyticAverage) {
    auto L = [](const dvec3& w) { return 1.0 + 0.6 * w.y + 0.3 * w.x * w.z - 0.2 * w.z; };
    auto f = [&](const dvec3& w, double* v) { v[0] = v[1] = v[2] = L(w); };
    for (Layout from : {Layout::latlong, Layout::vstrip, Layout::octahedral, Layout::angular}) {
        // octahedral: bilinear across its creases is first order, so a finer source
        Image src = make(from, isCubeLayout(from) ? 128 : from == Layout::octahedral ? 1024 : 512, f);
        for (Layout to : kAllLayouts) {
            for (long long n : {isCubeLayout(to) ? 24LL : 96LL, isCubeLayout(to) ? 256LL : 1024LL}) {
                auto out = convert(src, from, to, n);
                ASSERT_TRUE(out.ok());
                LayoutMap m(to, out->width, out->height);
                double worst = 0;
                int step = n > 200 ? 7 : 1;  // subsample the big outputs
                for (int j = 0; j < out->height; j += step)
                    for (int i = 0; i < out->width; i += step) {
                        if (m.texelSolidAngle(i, j) == 0) continue;
                        double truth = texelAverage(m, i, j, 12, L);
                        if (truth == 0) continue;  // a rim sliver the reference grid misses
                        double e = std::fabs(out->at(i, j)[0] / truth - 1);
                        // Texels across a disc rim: there the direction is a square-root
                        // function of the image position (d theta / dr ~ 1 / sqrt(1 - r^2)),
                        // so any midpoint rule (ours and the reference's) converges only as
                        // h^1.5; such texels are held to 1% and counted apart.
                        if (crossesRim(m, i, j)) {
                            EXPECT_LT(e, 1e-2) << layoutName(from) << " -> " << layoutName(to) << " rim texel " << i << "," << j;
                            continue;
                        }
                        worst = std::max(worst, e);
                    }
                EXPECT_LT(worst, 2e-3) << layoutName(from) << " -> " << layoutName(to) << " " << n;
            }
        }
    }
}

// Upsampling a small cube is seamless: across face edges the result follows
// the smooth probe (a seam would show as a jump of a texel's gradient).
// Cube sources: a tap past a face edge is the neighbour's edge texel (GL's
// rule, continuous across the edge: Convert.BilinearIsContinuousAcrossEverySeam),
// whose centre lies up to half a texel further along the edge than the tap
// it stands for (at the face corners), an O(h) term: measured 0.17 / N
// (1.08% at N = 16, 0.51% at 32, 0.24% at 64); bound 0.2 / N at N = 16 and
// 32. Other layouts: 1% (bilinear's O(h^2) away from seams).
TEST(Convert, UpsamplingIsSeamless) {
    auto L = [](const dvec3& w) { return 2.0 + w.x + 0.5 * w.y - 0.7 * w.z; };
    auto f = [&](const dvec3& w, double* v) { v[0] = v[1] = v[2] = L(w); };
    struct Case {
        Layout from;
        int n;
        double bound;
    };
    // Paraboloid: at its seam the bilinear taps of both halves are one-sided
    // (texels past each rim hold no data), an O(h) term: 1.3% at 64 texels
    // per half, 0.48% at 128; dropping the other half's taps (a real seam)
    // shows ~7%. Hence 256 wide for it.
    const Case cases[] = {{Layout::vstrip, 16, 0.2 / 16},    {Layout::vstrip, 32, 0.2 / 32},
                          {Layout::hcross, 16, 0.2 / 16},    {Layout::octahedral, 128, 0.01},
                          {Layout::latlong, 128, 0.01},      {Layout::paraboloid, 256, 0.01}};
    double vstripWorst[2] = {0, 0};  // N = 16, 32
    for (const Case& c : cases) {
        Image src = make(c.from, c.n, f);
        auto out = convert(src, c.from, Layout::latlong, 512);
        ASSERT_TRUE(out.ok());
        LayoutMap m(Layout::latlong, 512, 256);
        double worst = 0;
        for (int j = 0; j < 256; ++j)
            for (int i = 0; i < 512; ++i) {
                dvec3 w;
                m.texelDirection(i, j, w);
                worst = std::max(worst, std::fabs(out->at(i, j)[0] - L(w)) / L(w));
            }
        std::printf("  upsampled %s %d: worst %.4g (bound %.4g)\n", layoutName(c.from), c.n, worst, c.bound);
        EXPECT_LT(worst, c.bound) << layoutName(c.from) << " " << c.n;
        if (c.from == Layout::vstrip) vstripWorst[c.n == 32] = worst;
    }
    // the cube term is O(h): halving the texel halves it (measured 2.10)
    EXPECT_NEAR(vstripWorst[0] / vstripWorst[1], 2.0, 0.3);
}

// worldFromFile: the content at file direction d appears at world M d.
TEST(Convert, AppliesWorldFromFile) {
    dvec3 d = glm::normalize(dvec3(0.2, 0.3, 0.9));
    auto cap = [&](const dvec3& w, double* v) { v[0] = v[1] = v[2] = glm::dot(w, d) > std::cos(0.2) ? 10.0 : 0.0; };
    Image src = make(Layout::latlong, 256, cap);
    ConvertOptions opt;
    // Ry(90) written out (GLM is column-major): +Z -> +X, +X -> -Z
    opt.worldFromFile = dmat3(dvec3(0, 0, -1), dvec3(0, 1, 0), dvec3(1, 0, 0));
    auto out = convert(src, Layout::latlong, Layout::vstrip, 32, opt);
    ASSERT_TRUE(out.ok());
    LayoutMap m(Layout::vstrip, out->width, out->height);
    dvec3 centroid(0);
    for (int j = 0; j < out->height; ++j)
        for (int i = 0; i < out->width; ++i) {
            dvec3 w;
            m.texelDirection(i, j, w);
            centroid += w * double(out->at(i, j)[0]) * m.texelSolidAngle(i, j);
        }
    dvec3 want = opt.worldFromFile * d;
    EXPECT_GT(glm::dot(glm::normalize(centroid), want), 0.9999);
    EXPECT_NEAR(want.x, d.z, 1e-12);  // Ry(90) takes +Z to +X
}

// Strong downsampling (8x and more per axis, convert_splat.h) of a latlong
// to a latlong a power of two smaller: every source texel lies in one output
// texel, so each output texel is exactly the solid-angle-weighted mean of its
// block of source texels (computed here directly, in double). Random texels
// with a few hot ones (a sun in one texel), at 8x, 16x (level 0) and 64x
// (pyramid level 2).
TEST(Convert, StrongDownsampleOfNestedLatlongIsTheBlockMean) {
    const int W = 1024, H = 512;
    Image src(W, H, 3);
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    for (float& v : src.pixels) v = u(rng);
    for (int k = 0; k < 20; ++k) src.at(int(u(rng) * W), int(u(rng) * H))[1] = 3e4f;
    const LayoutMap sm(Layout::latlong, W, H);
    for (int n : {128, 64, 16}) {
        auto out = convert(src, Layout::latlong, Layout::latlong, n);
        ASSERT_TRUE(out.ok()) << out.error().message;
        const int f = W / n;
        double worst = 0;
        for (int j = 0; j < out->height; ++j)
            for (int i = 0; i < out->width; ++i)
                for (int c = 0; c < 3; ++c) {
                    double sum = 0, wsum = 0;
                    for (int b = j * f; b < (j + 1) * f; ++b)
                        for (int a = i * f; a < (i + 1) * f; ++a) {
                            const double sr = sm.texelSolidAngle(a, b);
                            sum += sr * src.at(a, b)[c];
                            wsum += sr;
                        }
                    const double want = sum / wsum;
                    worst = std::max(worst, std::fabs(out->at(i, j)[c] - want) / want);
                }
        std::printf("  latlong %d -> %d: worst relative error against the block mean %.2e\n", W, n, worst);
        EXPECT_LT(worst, 1e-5) << n;
    }
}

// A latlong downsampled by a ratio that does not nest (256 x 128 -> 30 x 15):
// still the exact area average of the piecewise-constant source. Oracle:
// the common refinement of both grids (LCM 3840 x 1920 cells), each cell
// inside one source and one output texel, weighted by its exact solid angle
// (cos a - cos b times its azimuth length): the integral is a finite sum.
TEST(Convert, StrongDownsampleOfLatlongIsExactForAnySize) {
    const int SW = 256, SH = 128, W = 30, H = 15, CW = 3840, CH = 1920;
    Image src(SW, SH, 3);
    std::mt19937 rng(11);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    for (float& v : src.pixels) v = u(rng);
    for (int k = 0; k < 8; ++k) src.at(int(u(rng) * SW), int(u(rng) * SH))[0] = 2e4f;
    for (int threads : {1, 0}) {
        ConvertOptions opt;
        opt.exec.threads = threads;
        auto out = convert(src, Layout::latlong, Layout::latlong, W, opt);
        ASSERT_TRUE(out.ok()) << out.error().message;
        ASSERT_EQ(out->height, H);
        std::vector<double> sum(std::size_t(W) * H * 3, 0.0), wsum(std::size_t(W) * H, 0.0);
        for (int b = 0; b < CH; ++b) {
            const double cellSr = std::cos(kPi * b / CH) - std::cos(kPi * (b + 1) / CH);  // per unit azimuth
            const int j = b / (CH / SH), J = b / (CH / H);
            for (int a = 0; a < CW; ++a) {
                const int i = a / (CW / SW), I = a / (CW / W);
                const std::size_t t = std::size_t(J) * W + I;
                for (int c = 0; c < 3; ++c) sum[t * 3 + c] += cellSr * src.at(i, j)[c];
                wsum[t] += cellSr;
            }
        }
        double worst = 0;
        for (int J = 0; J < H; ++J)
            for (int I = 0; I < W; ++I)
                for (int c = 0; c < 3; ++c) {
                    const std::size_t t = std::size_t(J) * W + I;
                    const double want = sum[t * 3 + c] / wsum[t];
                    worst = std::max(worst, std::fabs(out->at(I, J)[c] - want) / want);
                }
        std::printf("  latlong %d -> %d (threads %d): worst relative error against the exact average %.2e\n", SW, W,
                    threads, worst);
        EXPECT_LT(worst, 1e-6);
    }
}

// The splatting path's sums are cut into bands fixed by the sizes: the same
// bits for any thread count.
TEST(Convert, StrongDownsampleIsTheSameForAnyThreadCount) {
    auto f = [](const dvec3& w, double* v) {
        v[0] = 1 + w.x, v[1] = 1 + w.y * w.z, v[2] = glm::dot(w, dvec3(0, 1, 0)) > 0.999 ? 500.0 : 0.5;
    };
    Image src = make(Layout::latlong, 1024, f);
    for (Layout to : {Layout::vstrip, Layout::latlong, Layout::octahedral}) {
        ConvertOptions one, all;
        one.exec.threads = 1;
        all.exec.threads = 0;
        const long long n = isCubeLayout(to) ? 16 : 64;
        auto a = convert(src, Layout::latlong, to, n, one), b = convert(src, Layout::latlong, to, n, all);
        ASSERT_TRUE(a.ok() && b.ok());
        ASSERT_EQ(a->pixels.size(), b->pixels.size());
        EXPECT_EQ(std::memcmp(a->pixels.data(), b->pixels.data(), a->pixels.size() * sizeof(float)), 0) << layoutName(to);
    }
}

// Tiny outputs keep the energy of a probe with a hot texel: a 1x1
// octahedral, a 1-texel cube face, a 2x1 latlong.
TEST(Convert, TinyOutputsKeepEnergy) {
    dvec3 d = glm::normalize(dvec3(0.3, 0.4, -0.8));
    auto f = [&](const dvec3& w, double* v) { v[0] = v[1] = v[2] = 1.0 + (glm::dot(w, d) > std::cos(0.05) ? 500.0 : 0.0); };
    Image src = make(Layout::latlong, 512, f);
    double e0 = energy(src, Layout::latlong);
    for (auto [l, n] : {std::pair{Layout::octahedral, 1LL}, {Layout::octahedral, 2LL}, {Layout::vstrip, 1LL},
                        {Layout::vstrip, 2LL}, {Layout::latlong, 2LL}, {Layout::latlong, 4LL}}) {
        auto out = convert(src, Layout::latlong, l, n);
        ASSERT_TRUE(out.ok());
        EXPECT_NEAR(energy(*out, l) / e0, 1.0, 5e-3) << layoutName(l) << " " << n;
    }
}

// The latlong sampler's inverse (fastAtan2) puts a direction where the
// convention's exact inverse (std::atan2 in double) does, to 1e-4 texels on
// a 16K latlong, at random directions and near the poles and the seam.
TEST(Convert, LatlongSamplerLocatesExactly) {
    // located on a 64-wide latlong; the position error scales with the width
    const int W = 64, H = W / 2;
    const double toTexels16k = 16384.0 / W;
    Image img(W, H, 3);
    detail::LatlongSampler s(img, Layout::latlong);
    std::mt19937_64 rng(3);
    std::normal_distribution<double> g;
    double worst = 0.0;
    auto check = [&](dvec3 w) {
        w = glm::normalize(w);
        double lambda = std::atan2(w.x, w.z), beta = std::atan2(w.y, std::sqrt(w.x * w.x + w.z * w.z));
        double x = (0.5 - lambda / (2 * kPi)) * W - 0.5, y = (0.5 - beta / kPi) * H - 0.5;
        auto p = s.locate(w);
        double dx = std::fabs(p.x - x);
        dx = std::min(dx, std::fabs(dx - W));  // the seam: x and x - W are the same column
        worst = std::max({worst, dx * toTexels16k, std::fabs(p.y - y) * toTexels16k});
    };
    for (int k = 0; k < 200000; ++k) check(dvec3(g(rng), g(rng), g(rng)));
    for (int k = 0; k < 20000; ++k) {
        check(dvec3(1e-4 * g(rng), 1.0, 1e-4 * g(rng)));   // at the poles
        check(dvec3(1e-4 * g(rng), -1.0, 1e-4 * g(rng)));
        check(dvec3(1e-6 * g(rng), g(rng), -1.0));          // at the seam (-Z)
    }
    std::printf("  latlong sampler: max position error %.3g texels at 16K\n", worst);
    EXPECT_LT(worst, 1e-4);
}

// A random image (texel values uniform in [0, 1)) in a layout at about 64
// texels around the equator.
Image randomLayoutImage(Layout l, std::uint64_t seed) {
    auto sz = layoutImageSize(l, isCubeLayout(l) ? 16 : 64);
    EXPECT_TRUE(sz.ok());
    Image img(sz->width, sz->height, 3);
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    for (float& v : img.pixels) v = u(rng);
    return img;
}

double sampleGap(const Image& img, Layout l, const dvec3& a, const dvec3& b) {
    float fa[3], fb[3];
    sampleBilinear(img, l, glm::normalize(a), fa);
    sampleBilinear(img, l, glm::normalize(b), fb);
    double d = 0;
    for (int c = 0; c < 3; ++c) d = std::max(d, double(std::fabs(fa[c] - fb[c])));
    return d;
}

// Through the latlong's poles the bilinear reconstruction is continuous
// between opposite meridians (a tap above the first row's centre reads the
// row half a turn away): on a random 64 x 32 latlong, samples at colatitude
// 1e-6 on meridians phi and phi + pi agree to 1e-4, at both poles (a field
// step between texels is up to 1; dropping the half-turn jumps by ~0.8).
TEST(Convert, LatlongBilinearIsContinuousThroughThePoles) {
    const Image img = randomLayoutImage(Layout::latlong, 11);
    const double t = 1e-6;
    double worst = 0;
    for (int k = 0; k < 720; ++k) {
        const double phi = 2 * kPi * (k + 0.37) / 720;
        for (double y : {1.0, -1.0}) {
            const dvec3 a(std::sin(t) * std::cos(phi), y * std::cos(t), std::sin(t) * std::sin(phi));
            const dvec3 b(-a.x, a.y, -a.z);
            worst = std::max(worst, sampleGap(img, Layout::latlong, a, b));
        }
    }
    EXPECT_LT(worst, 1e-4);
}

// Every layout's seams: walking 400 random great circles in steps of 1e-3
// rad, wherever two consecutive points land more than 2 texels apart in the
// image (a seam: face edges, the latlong's -Z meridian, the octahedral
// folds, the paraboloid's equator), bisection brings them within 1e-8 rad
// of each other, and the bilinear samples there agree to 1e-4 (a random
// field: any tap read from the wrong side shows as a jump of order 1).
// Excluded: 0.01 rad around the latlong's poles (continuous only between
// opposite meridians, the test above) and around the sphere and angular
// maps' single singular rim direction.
TEST(Convert, BilinearIsContinuousAcrossEverySeam) {
    for (Layout l : kAllLayouts) {
        const Image img = randomLayoutImage(l, 5 + static_cast<int>(l));
        const LayoutMap map(l, img.width, img.height);
        auto texelGap = [&](const dvec3& a, const dvec3& b) {
            const dvec2 ua = map.toUv(glm::normalize(a)), ub = map.toUv(glm::normalize(b));
            return std::max(std::fabs(ua.x - ub.x) * img.width, std::fabs(ua.y - ub.y) * img.height);
        };
        auto excluded = [&](const dvec3& w) {
            if (l == Layout::latlong) return std::fabs(w.y) > std::cos(0.01);
            if (l == Layout::sphere) return w.z > std::cos(0.01);
            if (l == Layout::angular) return w.z < -std::cos(0.01);
            return false;
        };
        std::mt19937_64 rng(17);
        std::normal_distribution<double> g;
        int seams = 0;
        double worst = 0;
        for (int c = 0; c < 400; ++c) {
            const dvec3 e0 = glm::normalize(dvec3(g(rng), g(rng), g(rng)));
            const dvec3 e1 = glm::normalize(glm::cross(e0, dvec3(g(rng), g(rng), g(rng))));
            auto at = [&](double s) { return std::cos(s) * e0 + std::sin(s) * e1; };
            for (double s = 0; s < 2 * kPi; s += 1e-3) {
                if (excluded(at(s)) || excluded(at(s + 1e-3)) || texelGap(at(s), at(s + 1e-3)) <= 2.0) continue;
                double lo = s, hi = s + 1e-3;
                while (hi - lo > 1e-8) {
                    const double mid = 0.5 * (lo + hi);
                    if (texelGap(at(lo), at(mid)) >= texelGap(at(mid), at(hi)))
                        hi = mid;
                    else
                        lo = mid;
                }
                ++seams;
                worst = std::max(worst, sampleGap(img, l, at(lo), at(hi)));
            }
        }
        std::printf("  %-10s %5d seam crossings, max sample gap %.2g\n", layoutName(l), seams, worst);
        if (l != Layout::sphere && l != Layout::angular) {
            EXPECT_GT(seams, 100) << layoutName(l);
        }
        EXPECT_LT(worst, 1e-4) << layoutName(l);
    }
}

// Texel-to-texel transforms (exact copies): tests/test_convert_exact.cpp.

// A sun's neighbourhood through near-1:1 conversions between layouts that do
// not match: its peak texel, and the sun's energy (luminance above the sky
// around it, times exact texel solid angles) in the 5 x 5 texels around the
// peak against all of it (within 3 degrees of the sun; the sky level is the
// mean over the 3-5 degree ring).
struct SunFigures {
    double peak = 0, near = 0, total = 0;
};
SunFigures sunFigures(const Image& img, Layout l, const dvec3& sunDir) {
    const LayoutMap m(l, img.width, img.height);
    int pi = 0, pj = 0;
    SunFigures f;
    const double cos3 = std::cos(3.0 * kPi / 180), cos5 = std::cos(5.0 * kPi / 180);
    double ring = 0, ringSr = 0, disc = 0, discSr = 0;
    for (int j = 0; j < img.height; ++j)
        for (int i = 0; i < img.width; ++i) {
            dvec3 w;
            if (!m.texelDirection(i, j, w) || glm::dot(w, sunDir) < cos5) continue;
            const double y = detail::luminance(img.at(i, j)), sr = m.texelSolidAngle(i, j);
            if (glm::dot(w, sunDir) < cos3) {
                ring += y * sr, ringSr += sr;
                continue;
            }
            disc += y * sr, discSr += sr;
            if (y > f.peak) f.peak = y, pi = i, pj = j;
        }
    const double sky = ring / ringSr;
    f.total = disc - sky * discSr;
    for (int j = pj - 2; j <= pj + 2; ++j)
        for (int i = pi - 2; i <= pi + 2; ++i)  // (the sun is inside one face)
            f.near += (detail::luminance(img.at(i, j)) - sky) * m.texelSolidAngle(i, j);
    return f;
}

// sunrise (the strongest sun of the Blender probes: 32800, 53% of the
// luminance in 1.5e-4 sr) and sunset, 1024 x 512 -> 256^2 vstrip (the
// default size) -> 1024 x 512: the sun's energy is kept (CONVENTIONS:
// conversion conserves energy; 1% allowed for the sky level's estimate) and
// stays within 2 texels of the peak (90%, issue 15). The round trip's peak
// drops to 0.58 (sunrise) and 0.43 (sunset) of the source's: the sun is a
// texel or two, and each box average onto a grid that does not match
// spreads it over the texels it straddles (the same with every texel
// averaged: oversample 4, singleTap 0.5).
TEST(Convert, NearOneToOneKeepsHotTexels) {
    for (const char* name : {"sunrise", "sunset"}) {
        const std::string path = probePath(name);
        if (path.empty()) return;
        Result<LoadedImage> in = readImage(path);
        ASSERT_TRUE(in.ok());
        const Image& src = in->image;
        const LayoutMap sm(Layout::latlong, src.width, src.height);
        std::size_t peakAt = 0;
        for (std::size_t k = 0; k < src.pixelCount(); ++k)
            if (detail::luminance(&src.pixels[3 * k]) > detail::luminance(&src.pixels[3 * peakAt])) peakAt = k;
        dvec3 sun;
        ASSERT_TRUE(sm.texelDirection(int(peakAt % src.width), int(peakAt / src.width), sun));
        // near 1:1 upsampling (texels 0.5-1 source texels wide): one tap per
        // texel gained 0.4-9% of the sun's energy before sun blocks were
        // averaged (sunset at 320: +8.6%, sunrise +3.1%)
        const double sunEnergy = sunFigures(src, Layout::latlong, sun).total;
        for (int face : {320, 400}) {
            Result<Image> up = convert(src, Layout::latlong, Layout::vstrip, face);
            ASSERT_TRUE(up.ok());
            const double e = sunFigures(*up, Layout::vstrip, sun).total / sunEnergy;
            std::printf("  %s -> %d^2 vstrip: sun energy %.4f of the source's\n", name, face, e);
            EXPECT_NEAR(e, 1.0, 1e-2) << name << " " << face;
        }
        Result<Image> cube = convert(src, Layout::latlong, Layout::vstrip, src.width / 4);
        ASSERT_TRUE(cube.ok());
        Result<Image> back = convert(*cube, Layout::vstrip, Layout::latlong, src.width);
        ASSERT_TRUE(back.ok());
        const SunFigures a = sunFigures(src, Layout::latlong, sun), b = sunFigures(*cube, Layout::vstrip, sun),
                         c = sunFigures(*back, Layout::latlong, sun);
        std::printf("  %s\n", name);
        for (const auto& [what, f] : {std::pair{"source latlong", a}, {"256^2 vstrip", b}, {"back to latlong", c}}) {
            std::printf("    %-16s peak %8.1f (%.3f of the source's), within 2 texels %.4f of the sun's energy "
                        "(sun energy %.4f of the source's)\n",
                        what, f.peak, f.peak / a.peak, f.near / f.total, f.total / a.total);
            EXPECT_NEAR(f.total / a.total, 1.0, 1e-2) << name << " " << what;
            EXPECT_GT(f.near / f.total, 0.9) << name << " " << what;
        }
    }
}

TEST(Convert, DefaultSizes) {
    EXPECT_EQ(defaultSizeParameter(Layout::latlong, 4096, 2048, Layout::vstrip), 1024);
    EXPECT_EQ(defaultSizeParameter(Layout::latlong, 4096, 2048, Layout::latlong), 4096);
    EXPECT_EQ(defaultSizeParameter(Layout::vstrip, 256, 1536, Layout::latlong), 1024);
    EXPECT_EQ(defaultSizeParameter(Layout::angular, 512, 512, Layout::angular), 512);
}

TEST(Convert, RejectsBadInputs) {
    Image src(3, 7, 3);
    EXPECT_FALSE(convert(src, Layout::latlong, Layout::vstrip, 8).ok());
    Image ll(16, 8, 3, 1.0f);
    EXPECT_FALSE(convert(ll, Layout::latlong, Layout::vstrip, -3).ok());
    EXPECT_FALSE(convert(ll, Layout::latlong, Layout::latlong, 4000000000LL).ok());
}
