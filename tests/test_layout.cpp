// Layout maps: known directions, round trips, seams, exact solid angles.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "ibl/layout.h"
#include "maps.h"
#include "test_util.h"

using namespace ibl;
using ibl::test::kPi;

namespace {

dvec3 dirAt(Layout l, int W, int H, double u, double v) {
    LayoutMap m(l, W, H);
    dvec3 w;
    EXPECT_TRUE(m.toDirection(u, v, w)) << layoutName(l) << " u=" << u << " v=" << v;
    return w;
}

void expectDir(const dvec3& got, const dvec3& want, double tol = 1e-12) {
    EXPECT_NEAR(got.x, want.x, tol);
    EXPECT_NEAR(got.y, want.y, tol);
    EXPECT_NEAR(got.z, want.z, tol);
}

ImageSize sizeOf(Layout l, long long n) {
    auto s = layoutImageSize(l, n);
    EXPECT_TRUE(s.ok());
    return s.ok() ? s.value() : ImageSize{};
}

}  // namespace

TEST(Layout, NamesParseBack) {
    for (Layout l : kAllLayouts) {
        auto p = parseLayout(layoutName(l));
        ASSERT_TRUE(p.has_value());
        EXPECT_EQ(*p, l);
    }
    EXPECT_FALSE(parseLayout("cubemapz").has_value());
}

TEST(Layout, TableAliasesAndList) {
    EXPECT_EQ(parseLayout("equirect"), Layout::latlong);
    EXPECT_EQ(parseLayout("latlon"), Layout::latlong);
    EXPECT_EQ(parseLayout("cube"), Layout::vstrip);
    EXPECT_EQ(parseLayout("chrome-ball"), Layout::sphere);
    EXPECT_EQ(parseLayout("octa"), Layout::octahedral);
    EXPECT_STREQ(layoutName(Layout::vstrip), "vstrip");  // an alias is never the name
    EXPECT_EQ(layoutNameList(), "latlong, faces, vstrip, hstrip, hcross, vcross, sphere, angular, octahedral, paraboloid");
    // the octahedral resolution is a literal (std::sqrt is not constexpr): the same double
    EXPECT_EQ(layoutInfo(Layout::octahedral).resolution, std::sqrt(4.0 * kPi));
    for (Layout l : kAllLayouts) {
        const LayoutInfo& info = layoutInfo(l);
        const ImageSize s = sizeOf(l, 8);
        EXPECT_EQ(s.width * info.aspectHeight, s.height * info.aspectWidth) << info.name;
        EXPECT_EQ(layoutSizeParameter(l, s.width, s.height), 8) << info.name;
    }
}

TEST(Layout, KnownDirectionsLatlong) {
    expectDir(dirAt(Layout::latlong, 64, 32, 0.5, 0.5), {0, 0, 1});
    expectDir(dirAt(Layout::latlong, 64, 32, 0.25, 0.5), {1, 0, 0});
    expectDir(dirAt(Layout::latlong, 64, 32, 0.75, 0.5), {-1, 0, 0});
    expectDir(dirAt(Layout::latlong, 64, 32, 0.0, 0.5), {0, 0, -1});
    expectDir(dirAt(Layout::latlong, 64, 32, 0.3, 0.0), {0, 1, 0});
}

TEST(Layout, KnownDirectionsCubeFaces) {
    // face centres are the axes; a = +1 is the face's right, b = +1 its down
    const dvec3 axis[6] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
    const dvec3 right[6] = {{0, 0, 1}, {0, 0, -1}, {1, 0, 0}, {1, 0, 0}, {-1, 0, 0}, {1, 0, 0}};
    const dvec3 down[6] = {{0, -1, 0}, {0, -1, 0}, {0, 0, -1}, {0, 0, 1}, {0, -1, 0}, {0, -1, 0}};
    for (int f = 0; f < 6; ++f) {
        expectDir(cubeFaceToDirection(f, 0, 0), axis[f]);
        expectDir(cubeFaceToDirection(f, 1, 0), glm::normalize(axis[f] + right[f]));
        expectDir(cubeFaceToDirection(f, 0, 1), glm::normalize(axis[f] + down[f]));
        // vstrip: face f occupies rows [f N, (f+1) N)
        expectDir(dirAt(Layout::vstrip, 8, 48, 0.5, (f + 0.5) / 6), axis[f]);
        expectDir(dirAt(Layout::hstrip, 48, 8, (f + 0.5) / 6, 0.5), axis[f]);
    }
}

TEST(Layout, KnownDirectionsCrosses) {
    // hcross 4x3: (0,1) +X, (1,1) +Z, (2,1) -X, (3,1) -Z, (1,0) +Y, (1,2) -Y
    expectDir(dirAt(Layout::hcross, 32, 24, 0.5 / 4, 1.5 / 3), {1, 0, 0});
    expectDir(dirAt(Layout::hcross, 32, 24, 1.5 / 4, 1.5 / 3), {0, 0, 1});
    expectDir(dirAt(Layout::hcross, 32, 24, 2.5 / 4, 1.5 / 3), {-1, 0, 0});
    expectDir(dirAt(Layout::hcross, 32, 24, 3.5 / 4, 1.5 / 3), {0, 0, -1});
    expectDir(dirAt(Layout::hcross, 32, 24, 1.5 / 4, 0.5 / 3), {0, 1, 0});
    expectDir(dirAt(Layout::hcross, 32, 24, 1.5 / 4, 2.5 / 3), {0, -1, 0});
    // +Y cell: right -X, down +Z; -Y cell: right -X, down -Z
    expectDir(dirAt(Layout::hcross, 32, 24, 2.0 / 4 - 1e-12, 0.5 / 3), glm::normalize(dvec3(-1, 1, 0)), 1e-9);
    expectDir(dirAt(Layout::hcross, 32, 24, 1.5 / 4, 1.0 / 3 - 1e-12), glm::normalize(dvec3(0, 1, 1)), 1e-9);
    expectDir(dirAt(Layout::hcross, 32, 24, 1.5 / 4, 3.0 / 3 - 1e-12), glm::normalize(dvec3(0, -1, -1)), 1e-9);
    // vcross 3x4: -Z at (1,3) with right -X, down +Y
    expectDir(dirAt(Layout::vcross, 24, 32, 1.5 / 3, 3.5 / 4), {0, 0, -1});
    expectDir(dirAt(Layout::vcross, 24, 32, 2.0 / 3 - 1e-12, 3.5 / 4), glm::normalize(dvec3(-1, 0, -1)), 1e-9);
    expectDir(dirAt(Layout::vcross, 24, 32, 1.5 / 3, 4.0 / 4 - 1e-12), glm::normalize(dvec3(0, 1, -1)), 1e-9);
    // empty cells hold no data
    LayoutMap m(Layout::hcross, 32, 24);
    dvec3 w;
    EXPECT_FALSE(m.toDirection(0.1, 0.1, w));
    EXPECT_EQ(m.texelSolidAngle(0, 0), 0.0);
}

TEST(Layout, KnownDirectionsDiscsAndOctahedral) {
    expectDir(dirAt(Layout::sphere, 64, 64, 0.5, 0.5), {0, 0, -1});
    // sphere: x = 1/sqrt2 on the horizontal axis reflects to -X... w = (-2 x s, 2 y s, 2 r^2 - 1)
    double x = std::sqrt(0.5);
    expectDir(dirAt(Layout::sphere, 64, 64, 0.5 * (x + 1), 0.5), {-1, 0, 0});
    expectDir(dirAt(Layout::sphere, 64, 64, 0.5, 0.5 * (1 - x)), {0, 1, 0});
    expectDir(dirAt(Layout::angular, 64, 64, 0.5, 0.5), {0, 0, 1});
    expectDir(dirAt(Layout::angular, 64, 64, 0.75, 0.5), {-1, 0, 0});  // image right is -X
    expectDir(dirAt(Layout::angular, 64, 64, 0.5, 0.25), {0, 1, 0});
    expectDir(dirAt(Layout::octahedral, 64, 64, 0.5, 0.5), {0, 1, 0});
    expectDir(dirAt(Layout::octahedral, 64, 64, 1.0, 0.5), {1, 0, 0});
    expectDir(dirAt(Layout::octahedral, 64, 64, 0.5, 0.0), {0, 0, 1});
    expectDir(dirAt(Layout::octahedral, 64, 64, 0.5, 1.0), {0, 0, -1});
    expectDir(dirAt(Layout::octahedral, 64, 64, 0.0, 0.0), {0, -1, 0});
    expectDir(dirAt(Layout::paraboloid, 128, 64, 0.25, 0.5), {0, 0, 1});
    expectDir(dirAt(Layout::paraboloid, 128, 64, 0.75, 0.5), {0, 0, -1});
    expectDir(dirAt(Layout::paraboloid, 128, 64, 0.5 - 1e-12, 0.5), {-1, 0, 0}, 1e-9);
    expectDir(dirAt(Layout::paraboloid, 128, 64, 1.0 - 1e-12, 0.5), {1, 0, 0}, 1e-9);
}

// Random directions: forward(inverse(w)) == w, and inverse(forward(uv)) == uv
// at every texel centre away from the singular points.
TEST(Layout, RoundTripsEveryLayout) {
    std::mt19937_64 rng(7);
    std::normal_distribution<double> g;
    for (Layout l : kAllLayouts) {
        ImageSize s = sizeOf(l, 24);
        LayoutMap m(l, s.width, s.height);
        for (int k = 0; k < 20000; ++k) {
            dvec3 w = glm::normalize(dvec3(g(rng), g(rng), g(rng)));
            dvec2 uv = m.toUv(w);
            ASSERT_GE(uv.x, 0.0);
            ASSERT_LE(uv.x, 1.0);
            ASSERT_GE(uv.y, 0.0);
            ASSERT_LE(uv.y, 1.0);
            dvec3 back;
            ASSERT_TRUE(m.toDirection(uv.x, uv.y, back)) << layoutName(l);
            ASSERT_LT(glm::length(back - w), 1e-9) << layoutName(l) << " w=" << w.x << "," << w.y << "," << w.z;
        }
        for (int j = 0; j < s.height; ++j)
            for (int i = 0; i < s.width; ++i) {
                dvec3 w;
                if (!m.texelDirection(i, j, w)) continue;
                dvec2 uv = m.toUv(w);
                EXPECT_NEAR(uv.x, texelCentre(i, s.width), 1e-9) << layoutName(l) << " " << i << "," << j;
                EXPECT_NEAR(uv.y, texelCentre(j, s.height), 1e-9) << layoutName(l) << " " << i << "," << j;
            }
    }
}

// Exact texel solid angles sum to 4 pi (1e-9 relative), also for tiny and odd sizes.
TEST(Layout, SolidAnglesSumTo4Pi) {
    for (Layout l : kAllLayouts)
        for (long long n : {1LL, 2LL, 3LL, 7LL, 16LL, 33LL, 256LL}) {
            if ((l == Layout::latlong || l == Layout::paraboloid) && n % 2) continue;
            ImageSize s = sizeOf(l, n);
            LayoutMap m(l, s.width, s.height);
            double sum = 0.0;
            for (int j = 0; j < s.height; ++j)
                for (int i = 0; i < s.width; ++i) sum += m.texelSolidAngle(i, j);
            EXPECT_NEAR(sum / (4 * kPi), 1.0, 1e-9) << layoutName(l) << " n=" << n;
        }
}

// Each exact texel solid angle equals a fine midpoint integral of the Jacobian.
TEST(Layout, SolidAngleMatchesJacobian) {
    for (Layout l : kAllLayouts) {
        ImageSize s = sizeOf(l, 8);
        LayoutMap m(l, s.width, s.height);
        const int n = 64;
        for (int j = 0; j < s.height; ++j)
            for (int i = 0; i < s.width; ++i) {
                double sum = 0;
                for (int b = 0; b < n; ++b)
                    for (int a = 0; a < n; ++a)
                        sum += m.jacobian((i + (a + 0.5) / n) / s.width, (j + (b + 0.5) / n) / s.height);
                sum /= double(n) * n * s.width * s.height;
                double exact = m.texelSolidAngle(i, j);
                // rim texels: the midpoint rule resolves the disc edge to ~1/n
                EXPECT_NEAR(sum, exact, 2e-3 * 4 * kPi / (s.width * s.height) + 1e-4 * exact)
                    << layoutName(l) << " texel " << i << "," << j;
            }
    }
}

// Seams: in every cube arrangement, texels on either side of a shared cell
// edge look in neighbouring directions (one texel apart), and the
// directions at the two sides of every face edge coincide.
TEST(Layout, CubeSeams) {
    const int N = 16;
    for (Layout l : {Layout::vstrip, Layout::hstrip, Layout::hcross, Layout::vcross}) {
        ImageSize s = sizeOf(l, N);
        LayoutMap m(l, s.width, s.height);
        int checked = 0;
        for (int j = 0; j < s.height; ++j)
            for (int i = 0; i + 1 < s.width; ++i) {
                if ((i + 1) % N != 0) continue;  // a vertical cell boundary between i and i+1
                dvec3 a, b;
                if (!m.texelDirection(i, j, a) || !m.texelDirection(i + 1, j, b)) continue;
                double ang = std::acos(std::clamp(glm::dot(a, b), -1.0, 1.0));
                if (l == Layout::hstrip) continue;  // strips are not seamless images
                EXPECT_LT(ang, 2.5 * (kPi / 2) / N) << layoutName(l) << " at " << i << "," << j;
                ++checked;
            }
        if (l == Layout::hcross) {
            EXPECT_EQ(checked, 3 * N);
        }
        if (l == Layout::vcross) {
            EXPECT_EQ(checked, 2 * N);
        }
    }
    // every face edge point maps to the same direction from both faces
    for (int f = 0; f < 6; ++f)
        for (double t : {-0.9, -0.3, 0.0, 0.4, 0.99}) {
            for (auto [a, b] : {std::pair{1.0, t}, {-1.0, t}, {t, 1.0}, {t, -1.0}}) {
                dvec3 w = cubeFaceToDirection(f, a, b);
                double a2, b2;
                int g = cubeDirectionToFace(w, a2, b2);
                expectDir(cubeFaceToDirection(g, a2, b2), w, 1e-12);
            }
        }
}

TEST(Layout, LatlongWrapAndPoles) {
    LayoutMap m(Layout::latlong, 64, 32);
    dvec3 a, b;
    ASSERT_TRUE(m.toDirection(1e-12, 0.4, a));
    ASSERT_TRUE(m.toDirection(1 - 1e-12, 0.4, b));
    EXPECT_LT(glm::length(a - b), 1e-9);
}

// fastAtan2 (maps.h, the latlong inverse of the samplers) against
// std::atan2 over the whole plane: a dense sweep of the circle at several
// radii, random points, the axes and signed zeros. The documented bound is
// 2e-8 rad (Abramowitz & Stegun 4.4.49; 1.4e-8 measured).
TEST(Layout, FastAtan2WithinBound) {
    double worst = 0.0;
    auto check = [&](double y, double x) {
        double e = std::fabs(detail::fastAtan2(y, x) - std::atan2(y, x));
        if (e > kPi) e = std::fabs(e - 2 * kPi);  // +pi and -pi are the same angle
        worst = std::max(worst, e);
    };
    const int n = 2000000;
    for (double r : {1e-30, 1e-3, 1.0, 7.0, 1e12})
        for (int k = 0; k < n; ++k) {
            double a = 2 * kPi * (k + 0.5) / n;
            check(r * std::sin(a), r * std::cos(a));
        }
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    for (int k = 0; k < 1000000; ++k) check(u(rng), u(rng));
    for (double y : {0.0, -0.0, 1.0, -1.0})
        for (double x : {1.0, -1.0, 0.5, -0.5}) check(y, x);
    for (double y : {1.0, -1.0}) check(y, 0.0);
    std::printf("  fastAtan2: max |error| %.3g rad\n", worst);
    EXPECT_LT(worst, 2e-8);
    // the signs at the branch cut follow std::atan2
    EXPECT_EQ(std::signbit(detail::fastAtan2(0.0, -1.0)), false);
    EXPECT_EQ(std::signbit(detail::fastAtan2(-0.0, -1.0)), true);
    EXPECT_NEAR(detail::fastAtan2(-0.0, -1.0), -kPi, 1e-15);
}

TEST(Layout, SizesAndErrors) {
    EXPECT_EQ(sizeOf(Layout::latlong, 256).height, 128);
    EXPECT_EQ(sizeOf(Layout::vstrip, 32).height, 192);
    EXPECT_EQ(sizeOf(Layout::hcross, 32).width, 128);
    EXPECT_EQ(sizeOf(Layout::vcross, 32).height, 128);
    EXPECT_EQ(sizeOf(Layout::paraboloid, 64).height, 32);
    EXPECT_FALSE(layoutImageSize(Layout::latlong, 0).ok());
    EXPECT_FALSE(layoutImageSize(Layout::latlong, -5).ok());
    EXPECT_FALSE(layoutImageSize(Layout::latlong, 4000000000LL).ok());
    EXPECT_FALSE(layoutImageSize(Layout::latlong, 33).ok());
    EXPECT_FALSE(layoutImageSize(Layout::vstrip, 100000).ok());
    EXPECT_FALSE(layoutImageSize(Layout::hcross, (1LL << 62) + 1).ok());  // no overflow into a small image
    EXPECT_NE(layoutImageSize(Layout::latlong, 0).error().message.find("size 0"), std::string::npos);
    EXPECT_TRUE(checkLayoutSize(Layout::latlong, 64, 32).ok());
    EXPECT_FALSE(checkLayoutSize(Layout::latlong, 3, 7).ok());
    EXPECT_FALSE(checkLayoutSize(Layout::vstrip, 8, 47).ok());
    EXPECT_FALSE(checkLayoutSize(Layout::sphere, 8, 9).ok());
    EXPECT_TRUE(checkLayoutSize(Layout::hcross, 4, 3).ok());
}
