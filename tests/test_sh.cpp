// Real SH: the CONVENTIONS table, orthonormality, Lambert coefficients.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "ibl/sh.h"

using namespace ibl;

namespace {
constexpr double kPi = std::numbers::pi;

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

// n-point Gauss-Legendre nodes and weights on [-1, 1] (Newton on P_n).
void gaussLegendre(int n, std::vector<double>& x, std::vector<double>& wt) {
    x.assign(n, 0.0);
    wt.assign(n, 0.0);
    for (int i = 0; i < n; ++i) {
        double t = std::cos(kPi * (i + 0.75) / (n + 0.5)), dp = 1.0;
        for (int it = 0; it < 100; ++it) {
            double p0 = 1.0, p1 = t;
            for (int k = 2; k <= n; ++k) {
                double p2 = ((2.0 * k - 1.0) * t * p1 - (k - 1.0) * p0) / k;
                p0 = p1;
                p1 = p2;
            }
            dp = n * (t * p1 - p0) / (t * t - 1.0);
            double dt = p1 / dp;
            t -= dt;
            if (std::fabs(dt) < 1e-16) break;
        }
        x[i] = t;
        wt[i] = 2.0 / ((1.0 - t * t) * dp * dp);
    }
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
        double p0 = 1.0, p1 = z;
        for (int l = 0; l <= order; ++l) {
            double pl = l == 0 ? 1.0 : p1;
            EXPECT_NEAR(y[shIndex(l, 0)], std::sqrt((2.0 * l + 1) / (4 * kPi)) * pl, 1e-12) << "l=" << l;
            if (l >= 1) {
                double p2 = ((2.0 * l + 1) * z * p1 - l * p0) / (l + 1);
                p0 = p1;
                p1 = p2;
            }
        }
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
