// Pixel scan and repair, sphere integrals and probe statistics.
#include <gtest/gtest.h>

#include <atomic>
#include <cstring>
#include <cmath>
#include <limits>
#include <numbers>

#include "ibl/stats.h"

using namespace ibl;

namespace {
constexpr double kPi = std::numbers::pi;
constexpr float kNaNf = std::numeric_limits<float>::quiet_NaN();
constexpr float kInff = std::numeric_limits<float>::infinity();

void setRgb(Image& img, int i, int j, float r, float g, float b) {
    float* p = img.at(i, j);
    p[0] = r;
    p[1] = g;
    p[2] = b;
}

// 4x3 RGBA image with, per RGB value: NaN at (2,1).r, (0,2).g, (0,2).b;
// +Inf at (3,1).b, -Inf at (1,2).r; negatives -0.5 (0,0).g, -2 (3,2).r and
// the negative denormal -1e-41 (2,2).r; the denormal 1e-40 at (1,0).b; -0
// at (2,0).r (not negative). Alpha holds a NaN that must be ignored.
Image dirtyImage() {
    Image img(4, 3, 4, 1.0f);
    img.at(2, 1)[0] = kNaNf;
    img.at(0, 2)[1] = kNaNf;
    img.at(0, 2)[2] = kNaNf;
    img.at(3, 1)[2] = kInff;
    img.at(1, 2)[0] = -kInff;
    img.at(0, 0)[1] = -0.5f;
    img.at(3, 2)[0] = -2.0f;
    img.at(2, 2)[0] = -1e-41f;
    img.at(1, 0)[2] = 1e-40f;
    img.at(2, 0)[0] = -0.0f;
    img.at(0, 0)[3] = kNaNf;
    return img;
}

Image constantImage(Layout layout, long long n, float r, float g, float b) {
    Result<ImageSize> size = layoutImageSize(layout, n);
    EXPECT_TRUE(size.ok());
    Image img(size->width, size->height, 3, 0.0f);
    LayoutMap map(layout, img.width, img.height);
    for (int j = 0; j < img.height; ++j)
        for (int i = 0; i < img.width; ++i)
            if (map.texelValid(i, j)) setRgb(img, i, j, r, g, b);
    return img;
}
}  // namespace

TEST(Stats, ScanCountsAndFirstPosition) {
    Image img = dirtyImage();
    PixelScan s = scanPixels(img);
    EXPECT_EQ(s.nan, 3u);
    EXPECT_EQ(s.inf, 2u);
    EXPECT_EQ(s.negative, 3u);
    EXPECT_EQ(s.denormal, 2u);
    EXPECT_EQ(s.firstNonFiniteI, 2);
    EXPECT_EQ(s.firstNonFiniteJ, 1);
    EXPECT_EQ(s.mostNegative, -2.0);
    EXPECT_FALSE(s.clean());
}

TEST(Stats, ScanCleanImage) {
    Image img(5, 4, 3, 0.25f);
    PixelScan s = scanPixels(img);
    EXPECT_TRUE(s.clean());
    EXPECT_EQ(s.negative + s.denormal, 0u);
    EXPECT_EQ(s.firstNonFiniteI, -1);
    EXPECT_EQ(s.mostNegative, 0.0);
}

TEST(Stats, ScanIsThreadIndependent) {
    Image img(64, 300, 3, 1.0f);
    img.at(10, 250)[1] = kNaNf;
    img.at(63, 299)[0] = kInff;
    img.at(5, 17)[2] = -3.0f;
    ExecOptions serial;
    serial.threads = 1;
    std::atomic<int> calls{0};
    ExecOptions two;
    two.threads = 2;
    two.progress = [&](double f) {
        EXPECT_GE(f, 0.0);
        EXPECT_LE(f, 1.0);
        ++calls;
    };
    PixelScan a = scanPixels(img, serial), b = scanPixels(img, two);
    EXPECT_EQ(a.nan, 1u);
    EXPECT_EQ(b.nan, 1u);
    EXPECT_EQ(b.inf, 1u);
    EXPECT_EQ(b.firstNonFiniteI, 10);
    EXPECT_EQ(b.firstNonFiniteJ, 250);
    EXPECT_EQ(b.mostNegative, -3.0);
    EXPECT_GT(calls.load(), 0);
}

TEST(Stats, ParsePolicy) {
    EXPECT_EQ(parseBadPixelPolicy("error"), BadPixelPolicy::error);
    EXPECT_EQ(parseBadPixelPolicy("black"), BadPixelPolicy::black);
    EXPECT_EQ(parseBadPixelPolicy("abs"), BadPixelPolicy::abs);
    EXPECT_EQ(parseBadPixelPolicy("box3"), BadPixelPolicy::box3);
    EXPECT_FALSE(parseBadPixelPolicy("zero").has_value());
}

TEST(Stats, ErrorPolicyRefusesNonFinite) {
    Image img = dirtyImage();
    Image before = img;
    Status st = repairPixels(img, BadPixelPolicy::error, scanPixels(img));
    ASSERT_FALSE(st.ok());
    EXPECT_EQ(st.error().message, "3 NaN and 2 Inf values, first at pixel (2, 1)");
    EXPECT_EQ(std::memcmp(img.pixels.data(), before.pixels.data(), img.pixels.size() * sizeof(float)), 0);

    Image neg(2, 1, 3, 1.0f);
    neg.at(1, 0)[2] = -0.25f;
    EXPECT_TRUE(repairPixels(neg, BadPixelPolicy::error, scanPixels(neg)).ok());
    EXPECT_EQ(neg.at(1, 0)[2], -0.25f);  // small negatives are kept (and reported by the scan)
}

// 3x1 RGB: [1, -3, NaN | Inf, 5, -Inf | 2, 0.5, 7]; largest finite |x| = 7.
TEST(Stats, BlackAndAbsPolicies) {
    Image src(3, 1, 3);
    setRgb(src, 0, 0, 1, -3, kNaNf);
    setRgb(src, 1, 0, kInff, 5, -kInff);
    setRgb(src, 2, 0, 2, 0.5f, 7);
    Image black = src, abs = src;
    ASSERT_TRUE(repairPixels(black, BadPixelPolicy::black, scanPixels(black)).ok());
    ASSERT_TRUE(repairPixels(abs, BadPixelPolicy::abs, scanPixels(abs)).ok());
    const float expectBlack[9] = {1, 0, 0, 0, 5, 0, 2, 0.5f, 7};
    const float expectAbs[9] = {1, 3, 0, 7, 5, 7, 2, 0.5f, 7};
    for (int k = 0; k < 9; ++k) {
        EXPECT_EQ(black.pixels[k], expectBlack[k]) << k;
        EXPECT_EQ(abs.pixels[k], expectAbs[k]) << k;
    }
    EXPECT_TRUE(scanPixels(abs).clean());
}

// Red channel of a 3x3 image:   1   2   3
//                               4  NaN  6
//                               7   8  -1
// centre -> mean(1,2,3,4,6,7,8) = 31/7; corner (2,2) -> mean(6, 8) = 7
// (its other neighbour, the NaN, is bad). Green and blue stay 1.
TEST(Stats, Box3Policy) {
    Image img(3, 3, 3, 1.0f);
    const float red[9] = {1, 2, 3, 4, kNaNf, 6, 7, 8, -1};
    for (int k = 0; k < 9; ++k) img.pixels[3 * k] = red[k];
    ASSERT_TRUE(repairPixels(img, BadPixelPolicy::box3, scanPixels(img)).ok());
    EXPECT_FLOAT_EQ(img.at(1, 1)[0], 31.0f / 7.0f);
    EXPECT_FLOAT_EQ(img.at(2, 2)[0], 7.0f);
    EXPECT_EQ(img.at(0, 0)[0], 1.0f);
    for (int k = 0; k < 9; ++k) {
        EXPECT_EQ(img.pixels[3 * k + 1], 1.0f);
        EXPECT_EQ(img.pixels[3 * k + 2], 1.0f);
    }
}

TEST(Stats, Box3WithoutGoodNeighboursGivesZero) {
    Image img(1, 1, 3, kNaNf);
    ASSERT_TRUE(repairPixels(img, BadPixelPolicy::box3, scanPixels(img)).ok());
    EXPECT_EQ(img.pixels[0], 0.0f);
}

// Exact texel solid angles sum to 4 pi to rounding (each texel ~1e-16
// relative, a few thousand texels): 1e-9 relative is safe.
double solidAngleTolerance(Layout) { return 1e-9; }

TEST(Stats, ConstantProbeIntegral) {
    const float c[3] = {0.5f, 1.0f, 2.0f};
    for (Layout layout : {Layout::latlong, Layout::vstrip, Layout::hcross, Layout::sphere, Layout::angular,
                          Layout::octahedral, Layout::paraboloid}) {
        long long n = isCubeLayout(layout) ? 32 : 128;
        Image img = constantImage(layout, n, c[0], c[1], c[2]);
        ProbeInfo info = analyzeProbe(img, layout);
        std::array<double, 3> integral = sphereIntegral(img, layout);
        SCOPED_TRACE(layoutName(layout));
        const double tol = solidAngleTolerance(layout);
        EXPECT_NEAR(info.solidAngleSum, 4 * kPi, 4 * kPi * tol);
        for (int k = 0; k < 3; ++k) {
            EXPECT_NEAR(info.integral[k], 4 * kPi * c[k], 4 * kPi * c[k] * tol);
            EXPECT_NEAR(info.integral[k], c[k] * info.solidAngleSum, 1e-12 * info.integral[k]);
            EXPECT_NEAR(integral[k], info.integral[k], 1e-12 * info.integral[k]);
            EXPECT_EQ(info.min[k], c[k]);
            EXPECT_EQ(info.max[k], c[k]);
            EXPECT_NEAR(info.mean[k], c[k], 1e-9 * c[k]);
        }
        double y = 0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2];
        EXPECT_NEAR(info.luminanceIntegral, 4 * kPi * y, 4 * kPi * y * tol);
        EXPECT_NEAR(info.dynamicRange, 1.0, 1e-12);
        EXPECT_EQ(info.brightestSolidAngle, info.solidAngleSum);
        EXPECT_NEAR(info.brightestEnergyFraction, 1.0, 1e-9);
    }
}

TEST(Stats, HotTexelGivesBrightestDirection) {
    struct Case {
        Layout layout;
        long long n;
        int i, j;
    };
    for (Case cs : {Case{Layout::latlong, 64, 40, 9}, Case{Layout::vstrip, 16, 3, 5 * 16 + 11},
                    Case{Layout::sphere, 64, 20, 41}}) {
        SCOPED_TRACE(layoutName(cs.layout));
        Image img = constantImage(cs.layout, cs.n, 0.01f, 0.01f, 0.01f);
        setRgb(img, cs.i, cs.j, 1000, 1000, 1000);
        LayoutMap map(cs.layout, img.width, img.height);
        dvec3 w;
        ASSERT_TRUE(map.texelDirection(cs.i, cs.j, w));
        ProbeInfo info = analyzeProbe(img, cs.layout);
        EXPECT_NEAR(info.brightestDirection.x, w.x, 1e-12);
        EXPECT_NEAR(info.brightestDirection.y, w.y, 1e-12);
        EXPECT_NEAR(info.brightestDirection.z, w.z, 1e-12);
        double sr = map.texelSolidAngle(cs.i, cs.j);
        EXPECT_NEAR(info.brightestSolidAngle, sr, 1e-15);
        double hot = 1000.0 * sr, rest = 0.01 * (4 * kPi - sr);
        EXPECT_NEAR(info.brightestEnergyFraction, hot / (hot + rest), 1e-6);
        EXPECT_NEAR(info.dynamicRange, 1000.0 / 0.01, 1e-2);
        EXPECT_EQ(info.max[0], 1000.0);
    }
}

TEST(Stats, NonFiniteHandling) {
    Image img = constantImage(Layout::latlong, 32, 1, 1, 1);
    img.at(3, 4)[1] = kNaNf;
    EXPECT_TRUE(std::isnan(sphereIntegral(img, Layout::latlong)[1]));  // propagates
    ProbeInfo info = analyzeProbe(img, Layout::latlong);                // skips, reports
    EXPECT_EQ(info.scan.nan, 1u);
    EXPECT_TRUE(std::isfinite(info.integral[1]));
    LayoutMap map(Layout::latlong, 32, 16);
    EXPECT_NEAR(info.solidAngleSum, 4 * kPi - map.texelSolidAngle(3, 4), 1e-12);
    // A size the layout cannot hold gives NaN, never a plausible number.
    Image bad(30, 16, 3, 1.0f);
    EXPECT_TRUE(std::isnan(sphereIntegral(bad, Layout::latlong)[0]));
    EXPECT_TRUE(std::isnan(analyzeProbe(bad, Layout::latlong).solidAngleSum));
}

TEST(Stats, ResultsDoNotDependOnThreads) {
    Image img = constantImage(Layout::octahedral, 256, 1, 2, 3);
    for (int j = 0; j < img.height; ++j)
        for (int i = 0; i < img.width; ++i) img.at(i, j)[0] = float(std::sin(0.1 * i) + std::cos(0.07 * j) + 3);
    ExecOptions one, two;
    one.threads = 1;
    two.threads = 2;
    ProbeInfo a = analyzeProbe(img, Layout::octahedral, one), b = analyzeProbe(img, Layout::octahedral, two);
    EXPECT_EQ(a.integral, b.integral);
    EXPECT_EQ(a.luminanceIntegral, b.luminanceIntegral);
    EXPECT_EQ(a.brightestDirection, b.brightestDirection);
}
