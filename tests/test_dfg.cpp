// The split-sum DFG terms and table (ibl/dfg.h) against independent oracles:
// the exact mirror limit, bounds, a brute-force integral over l written here
// from the BRDF definition, closed forms at NoV = 1, p = 1, the white furnace
// as p -> 0, the table's texel-centre and sampler contract, determinism over
// thread counts and the size check.
//
// Written against dfg.h only: the oracle below integrates f NoL = D G F /
// (4 NoV) over l directly (no half vector, no Jacobian, Lambda as the header
// writes it), independently of libibl/src/dfg.cpp's quadrature over h. Every
// tolerance says where it comes from.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <climits>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <initializer_list>
#include <iterator>
#include <limits>
#include <numbers>
#include <vector>

#include <Imath/half.h>
#include <OpenImageIO/imageio.h>

#include "ibl/dfg.h"
#include "ibl/io.h"
#include "test_scratch.h"

using namespace ibl;

namespace {

constexpr double kPi = std::numbers::pi;

// ---------------------------------------------------------------- oracle
// A and B by the midpoint rule on a (theta_l, phi_l) grid over the rectangle
// [t0, t1] x [p0, p1], v = (sin theta_v, 0, NoV); the integrand is even in
// phi, so phi covers [0, pi] and the sum is doubled. Per cell:
//   D(h) G(v, l) (1 - Fc, Fc) / (4 NoV) sin(theta_l) dtheta dphi,
// h = normalize(v + l), D = alpha^2 / (pi ((n.h)^2 (alpha^2 - 1) + 1)^2),
// G = 1 / (1 + Lambda(v) + Lambda(l)), Fc = (1 - v.h)^5.
std::array<double, 2> midpointRect(double NoV, double p, double t0, double t1, int nt, double p0, double p1, int np) {
    const double alpha = p * p, a2 = alpha * alpha;
    const double vx = std::sqrt(1.0 - NoV * NoV), vz = NoV;
    auto lambda = [&](double c) {
        const double tan2 = (1.0 - c * c) / (c * c);
        return 0.5 * (-1.0 + std::sqrt(1.0 + a2 * tan2));
    };
    const double lambdaV = lambda(NoV), dt = (t1 - t0) / nt, dp = (p1 - p0) / np;
    std::vector<double> cosPhi(np), sinPhi(np);
    for (int k = 0; k < np; ++k) {
        cosPhi[k] = std::cos(p0 + (k + 0.5) * dp);
        sinPhi[k] = std::sin(p0 + (k + 0.5) * dp);
    }
    double sumA = 0.0, sumB = 0.0;
    for (int j = 0; j < nt; ++j) {
        const double theta = t0 + (j + 0.5) * dt, st = std::sin(theta), ct = std::cos(theta);
        const double G = 1.0 / (1.0 + lambdaV + lambda(ct));
        double rowA = 0.0, rowB = 0.0;
        for (int k = 0; k < np; ++k) {
            double hx = vx + st * cosPhi[k], hy = st * sinPhi[k], hz = vz + ct;
            const double inv = 1.0 / std::sqrt(hx * hx + hy * hy + hz * hz);
            hx *= inv;
            hy *= inv;
            hz *= inv;
            const double voh = vx * hx + vz * hz, q = hz * hz * (a2 - 1.0) + 1.0;
            const double D = a2 / (kPi * q * q), fc = std::pow(1.0 - voh, 5.0);
            const double f = D * G / (4.0 * NoV);
            rowA += f * (1.0 - fc);
            rowB += f * fc;
        }
        sumA += rowA * st;
        sumB += rowB * st;
    }
    return {2.0 * sumA * dt * dp, 2.0 * sumB * dt * dp};
}

// The hemisphere with n x n cells per rectangle. For p < 0.2 the lobe around
// the mirror direction (theta_v, phi = pi) is narrow: ~2 alpha in theta_l and
// ~2 alpha VoH / sin(theta_l) across the plane of incidence (0.00025 rad at
// NoV = 0.05, p = 0.05), so a box of +-40 alpha in theta and 20 alpha in phi
// gets its own n x n grid. Each rectangle is still a plain midpoint rule.
std::array<double, 2> bruteForce(double NoV, double p, int n) {
    std::vector<double> thetaCuts{0.0, 0.5 * kPi}, phiCuts{0.0, kPi};
    if (p < 0.2) {
        const double alpha = p * p, thetaV = std::acos(NoV);
        thetaCuts = {0.0};
        for (double t : {thetaV - 40.0 * alpha, thetaV + 40.0 * alpha})
            if (t > 0.0 && t < 0.5 * kPi) thetaCuts.push_back(t);
        thetaCuts.push_back(0.5 * kPi);
        phiCuts = {0.0, kPi - 20.0 * alpha, kPi};
    }
    std::array<double, 2> sum{0.0, 0.0};
    for (std::size_t i = 0; i + 1 < thetaCuts.size(); ++i)
        for (std::size_t k = 0; k + 1 < phiCuts.size(); ++k) {
            const auto r = midpointRect(NoV, p, thetaCuts[i], thetaCuts[i + 1], n, phiCuts[k], phiCuts[k + 1], n);
            sum[0] += r[0];
            sum[1] += r[1];
        }
    return sum;
}

double schlickFc(double voh) { return std::pow(1.0 - voh, 5.0); }

// Composite Simpson of f over [0, 1] with n (even) intervals.
template <class F>
double simpson01(F f, int n) {
    double s = f(0.0) + f(1.0);
    for (int i = 1; i < n; ++i) s += (i % 2 ? 4.0 : 2.0) * f(double(i) / n);
    return s / (3.0 * n);
}

}  // namespace

// ---------------------------------------------------------------- dfgIntegrate

// p = 0: D is a delta at h = n, so VoH = NoV, G = 1 and the integral is F.
// Exact up to the rounding of (1 - NoV)^5 (std::pow here, products there:
// a few ulp, magnified by 1 - Fc to < 1e-15 absolute).
TEST(Dfg, MirrorLimitIsExact) {
    for (double nv : {1e-4, 0.01, 0.05, 0.2, 0.5, 0.77, 1.0}) {
        const auto ab = dfgIntegrate(nv, 0.0);
        EXPECT_NEAR(ab[0], 1.0 - schlickFc(nv), 1e-15) << nv;
        EXPECT_NEAR(ab[1], schlickFc(nv), 1e-15) << nv;
    }
    EXPECT_EQ(dfgIntegrate(1.0, 0.0)[0], 1.0);
    EXPECT_EQ(dfgIntegrate(1.0, 0.0)[1], 0.0);
    // Clamping, documented in dfg.h: NoV to [1e-4, 1], p to [0, 1].
    EXPECT_EQ(dfgIntegrate(0.0, 0.0), dfgIntegrate(1e-4, 0.0));
    EXPECT_EQ(dfgIntegrate(-3.0, 0.4), dfgIntegrate(1e-4, 0.4));
    EXPECT_EQ(dfgIntegrate(7.0, 0.4), dfgIntegrate(1.0, 0.4));
    EXPECT_EQ(dfgIntegrate(0.3, -1.0), dfgIntegrate(0.3, 0.0));
    EXPECT_EQ(dfgIntegrate(0.3, 2.0), dfgIntegrate(0.3, 1.0));
    const double nan = std::numeric_limits<double>::quiet_NaN();
    EXPECT_TRUE(std::isnan(dfgIntegrate(nan, 0.5)[0]));
    EXPECT_TRUE(std::isnan(dfgIntegrate(0.5, nan)[1]));
}

// A, B >= 0 and A + B = E_ss <= 1 (a white single-scattering surface cannot
// reflect more than it receives); the slack is rounding of the sum (a few ulp).
TEST(Dfg, NonNegativeAndAlbedoAtMostOne) {
    std::vector<double> views{1e-4, 1e-3, 0.005};
    for (int i = 1; i <= 60; ++i) views.push_back(i / 60.0);
    int checked = 0;
    for (int j = 0; j <= 60; ++j)
        for (double nv : views) {
            const double p = j / 60.0;
            const auto ab = dfgIntegrate(nv, p);
            ASSERT_GE(ab[0], 0.0) << nv << " " << p;
            ASSERT_GE(ab[1], 0.0) << nv << " " << p;
            ASSERT_LE(ab[0] + ab[1], 1.0 + 1e-15) << nv << " " << p;
            ++checked;
        }
    EXPECT_EQ(checked, 61 * 63);
}

// The independent estimate. The oracle is bruteForce at n = 512 and 1024
// cells per rectangle side, Richardson-extrapolated (4 M(2n) - M(n)) / 3:
// the integrand is smooth on each closed rectangle (G -> 0 linearly at the
// horizon), so the midpoint error is c h^2 + O(h^4) and the extrapolation
// leaves O(h^4). Measured: this extrapolation is within 3e-7 of the same
// one from 2048 and 4096 cells at every case below (within 2e-8 except at
// NoV = p = 0.05, whose lobe is 0.00025 rad across). The tolerance 1e-6 is
// dfgIntegrate's stated accuracy, which the oracle error leaves room for.
// The oracle must also be converged itself: |M(2n) - M(n)| < 2e-4 (measured
// <= 1e-4; a grid that misses the lobe changes by ~1e-3).
TEST(Dfg, AgreesWithBruteForceOverL) {
    struct Case {
        double nv, p;
    };
    const Case cases[] = {{1.0, 1.0}, {0.5, 1.0},  {0.05, 1.0}, {0.5, 0.5},   {0.05, 0.5},
                          {0.9, 0.25}, {1.0, 0.15}, {0.2, 0.1},  {0.5, 0.05}, {0.05, 0.05}, {1.0, 0.05}};
    for (const Case& c : cases) {
        const auto m1 = bruteForce(c.nv, c.p, 512), m2 = bruteForce(c.nv, c.p, 1024);
        const auto q = dfgIntegrate(c.nv, c.p);
        for (int k = 0; k < 2; ++k) {
            ASSERT_LT(std::fabs(m2[k] - m1[k]), 2e-4) << "oracle not converged at NoV " << c.nv << " p " << c.p;
            const double oracle = (4.0 * m2[k] - m1[k]) / 3.0;
            EXPECT_NEAR(q[k], oracle, 1e-6) << (k ? "B" : "A") << " at NoV " << c.nv << " p " << c.p;
        }
    }
}

// NoV = 1, p = 1 in closed form: alpha = 1 makes D = 1 / pi, Lambda(v) = 0,
// Lambda(l) = (1 / NoL - 1) / 2 so G = 2 NoL / (1 + NoL), and VoH = cos(theta_l
// / 2) = sqrt((1 + NoL) / 2). With mu = NoL, d omega = d mu d phi:
//   A + B = integral_0^1 mu / (1 + mu) d mu = 1 - ln 2 = 0.30685...,
//   B = integral_0^1 mu / (1 + mu) (1 - sqrt((1 + mu) / 2))^5 d mu
// (Simpson, 2000 intervals: error < 1e-14 on this smooth integrand).
// So E_ss(1, 1) = 0.307; the 0.43-0.47 one may remember for rough GGX is
// E_ss near NoV = 0.5 (0.4507, also a brute-force case above).
TEST(Dfg, ClosedFormAtNormalIncidenceRoughnessOne) {
    const auto ab = dfgIntegrate(1.0, 1.0);
    EXPECT_NEAR(ab[0] + ab[1], 1.0 - std::log(2.0), 1e-7);
    auto integrandB = [](double mu) { return mu / (1.0 + mu) * schlickFc(std::sqrt(0.5 * (1.0 + mu))); };
    const double b = simpson01(integrandB, 2000);
    EXPECT_NEAR(ab[1], b, 1e-9);  // B is ~3.4e-5 here; relative 3e-5
    const auto half = dfgIntegrate(0.5, 1.0);
    EXPECT_GT(half[0] + half[1], 0.43);
    EXPECT_LT(half[0] + half[1], 0.47);
}

// White furnace as p -> 0: the single-scattering loss 1 - E_ss shrinks with
// the lobe (like (alpha / NoV)^2 for small alpha) and the terms tend to the
// mirror's. At p = 1e-3 (alpha = 1e-6) and NoV >= 0.05 the loss is
// below (alpha / NoV)^2 = 4e-10; asserted < 1e-8. (The loss is monotone in p
// only for small p: at grazing views it peaks at middle roughness, e.g.
// 0.093 at NoV = 0.05, p = 0.3 against 0.067 at p = 0.5.)
TEST(Dfg, WhiteFurnaceAsRoughnessVanishes) {
    for (double nv : {0.05, 0.2, 0.5, 1.0}) {
        double previousLoss = 1.0;
        for (double p : {0.1, 0.03, 0.01, 0.003, 1e-3}) {
            const auto ab = dfgIntegrate(nv, p);
            const double loss = 1.0 - (ab[0] + ab[1]);
            EXPECT_LT(loss, previousLoss) << "NoV " << nv << " p " << p;
            previousLoss = loss;
        }
        EXPECT_LT(previousLoss, 1e-8) << nv;
        const auto ab = dfgIntegrate(nv, 1e-3), mirror = dfgIntegrate(nv, 0.0);
        EXPECT_NEAR(ab[0], mirror[0], 1e-8) << nv;
        EXPECT_NEAR(ab[1], mirror[1], 1e-8) << nv;
    }
}

// ---------------------------------------------------------------- table

// Texels are float(dfgIntegrate) at their centres ((i + 0.5) / size), for a
// power-of-two and an odd size.
TEST(DfgTable, TexelsAreIntegralsAtCentres) {
    for (int size : {5, 16}) {
        const Result<DfgTable> t = dfgTable(size);
        ASSERT_TRUE(t.ok()) << t.error().message;
        ASSERT_EQ(t->size, size);
        ASSERT_EQ(t->ab.size(), std::size_t(2 * size * size));
        for (int j = 0; j < size; ++j)
            for (int i = 0; i < size; ++i) {
                const auto ab = dfgIntegrate((i + 0.5) / size, (j + 0.5) / size);
                const auto texel = t->at(i, j);
                ASSERT_EQ(texel[0], static_cast<float>(ab[0])) << size << " " << i << "," << j;
                ASSERT_EQ(texel[1], static_cast<float>(ab[1])) << size << " " << i << "," << j;
            }
    }
}

// sample(): exactly the texel at each centre; the bilinear mix of the four
// neighbours between centres; clamp to edge outside the centres' square.
// Size 11 has centres where (i + 0.5) / n * n - 0.5 is not exactly i (i = 7),
// the case dfg.h's 1e-9-texel rule is for.
TEST(DfgTable, SamplerIsBilinearWithClampToEdge) {
    for (int size : {5, 11, 16}) {
        const Result<DfgTable> r = dfgTable(size);
        ASSERT_TRUE(r.ok());
        const DfgTable& t = r.value();
        auto texel = [&](int i, int j, int c) { return double(t.at(i, j)[c]); };
        for (int j = 0; j < size; ++j)
            for (int i = 0; i < size; ++i) {
                const auto s = t.sample((i + 0.5) / size, (j + 0.5) / size);
                ASSERT_EQ(s[0], texel(i, j, 0)) << size << " " << i << "," << j;
                ASSERT_EQ(s[1], texel(i, j, 1)) << size << " " << i << "," << j;
            }
        for (int j = 0; j + 1 < size; ++j)
            for (int i = 0; i + 1 < size; ++i)
                for (double fx : {0.25, 0.5}) {
                    const double fy = 1.0 - fx;
                    const auto s = t.sample((i + 0.5 + fx) / size, (j + 0.5 + fy) / size);
                    for (int c = 0; c < 2; ++c) {
                        const double top = (1 - fx) * texel(i, j, c) + fx * texel(i + 1, j, c);
                        const double bottom = (1 - fx) * texel(i, j + 1, c) + fx * texel(i + 1, j + 1, c);
                        // coordinates (x + 0.5) / size * size - 0.5 carry ~1e-16 rounding
                        ASSERT_NEAR(s[c], (1 - fy) * top + fy * bottom, 1e-12) << size << " " << i << "," << j;
                    }
                }
        // Clamp to edge: below the first centre and above the last one the
        // edge texel (row or column) is read.
        for (int j = 0; j < size; ++j) {
            const double p = (j + 0.5) / size;
            EXPECT_EQ(t.sample(0.0, p)[0], texel(0, j, 0));
            EXPECT_EQ(t.sample(-2.0, p)[1], texel(0, j, 1));
            EXPECT_EQ(t.sample(1.0, p)[0], texel(size - 1, j, 0));
            EXPECT_EQ(t.sample(0.25 / size, p)[1], texel(0, j, 1));
            EXPECT_EQ(t.sample(1.0 - 0.25 / size, p)[0], texel(size - 1, j, 0));
        }
        EXPECT_EQ(t.sample(0.0, 0.0)[0], texel(0, 0, 0));
        EXPECT_EQ(t.sample(1.0, 1.0)[1], texel(size - 1, size - 1, 1));
        EXPECT_EQ(t.sample(0.0, 5.0)[0], texel(0, size - 1, 0));
    }
}

// A 64 x 64 table read bilinearly stays close to the integral between
// centres: the curvature of A and B over one texel (1/64) bounds it. The
// worst place measured on this grid is 4.5e-3 (NoV 0.009, p 0.064: grazing,
// small p, where B rises steeply); 1e-2 leaves 2x and still catches a
// half-texel shift of the lookup (0.044 on the same grid).
TEST(DfgTable, BilinearReadIsCloseToIntegral) {
    const Result<DfgTable> t = dfgTable(64);
    ASSERT_TRUE(t.ok());
    double worst = 0.0;
    for (int j = 0; j <= 40; ++j)
        for (int i = 0; i <= 40; ++i) {
            const double nv = (i + 0.37) / 41.0, p = (j + 0.61) / 41.0;
            const auto s = t->sample(nv, p), q = dfgIntegrate(nv, p);
            worst = std::max({worst, std::fabs(s[0] - q[0]), std::fabs(s[1] - q[1])});
        }
    EXPECT_LT(worst, 1e-2);
}

TEST(DfgTable, DeterministicForAnyThreadCount) {
    ExecOptions one, two, all;
    one.threads = 1;
    two.threads = 2;
    all.threads = 0;
    double lastProgress = 0.0;
    two.progress = [&](double f) { lastProgress = std::max(lastProgress, f); };
    const Result<DfgTable> a = dfgTable(64, one), b = dfgTable(64, two), c = dfgTable(64, all);
    ASSERT_TRUE(a.ok() && b.ok() && c.ok());
    ASSERT_EQ(a->ab.size(), b->ab.size());
    ASSERT_EQ(a->ab.size(), c->ab.size());
    EXPECT_EQ(0, std::memcmp(a->ab.data(), b->ab.data(), a->ab.size() * sizeof(float)));
    EXPECT_EQ(0, std::memcmp(a->ab.data(), c->ab.data(), a->ab.size() * sizeof(float)));
    EXPECT_EQ(lastProgress, 1.0);
}

TEST(DfgTable, SizeOutsideRangeIsRefused) {
    for (int size : {0, 1, -5, 1025, INT_MAX, INT_MIN}) {
        const Result<DfgTable> t = dfgTable(size);
        ASSERT_FALSE(t.ok()) << size;
        EXPECT_EQ(t.error().message, "dfg table: size " + std::to_string(size) + " outside [2, 1024]");
    }
    EXPECT_EQ(dfgTable(0).error().message, "dfg table: size 0 outside [2, 1024]");
    const Result<DfgTable> smallest = dfgTable(2);
    ASSERT_TRUE(smallest.ok());
    EXPECT_EQ(smallest->ab.size(), 8u);
}

// ---------------------------------------------------------------- engine forms (ibl dfg)
// The files `ibl dfg` writes (dfgImage / dfgHeader through ibl::io), read
// back by readers written here from the file specifications (OpenImageIO for
// EXR and PNG; the KTX 1.1 and KTX 2.0 layouts by hand), compared with
// dfgTable's floats exactly, and a few entries with the brute-force oracle.
namespace {

class DfgExport : public ibl::test::ScratchDirTest {
protected:
    DfgExport() : ScratchDirTest("dfg_export") {}
    static const DfgTable& table() {
        static const DfgTable t = dfgTable(16).value();
        return t;
    }
};

std::vector<unsigned char> fileBytes(const std::string& path) {
    std::ifstream f(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}
std::uint32_t le32(const std::vector<unsigned char>& b, std::size_t at) {
    return b.at(at) | b.at(at + 1) << 8 | b.at(at + 2) << 16 | std::uint32_t(b.at(at + 3)) << 24;
}
std::uint64_t le64(const std::vector<unsigned char>& b, std::size_t at) {
    return le32(b, at) | std::uint64_t(le32(b, at + 4)) << 32;
}
// Header words of a file: (byte offset, expected little-endian value, name).
struct Word {
    std::size_t at;
    std::uint32_t value;
    const char* name;
};
void expectWords(const std::vector<unsigned char>& b, std::initializer_list<Word> words) {
    for (const Word& w : words) EXPECT_EQ(le32(b, w.at), w.value) << w.name;
}
float f32(const std::vector<unsigned char>& b, std::size_t at) {
    const std::uint32_t u = le32(b, at);
    float f;
    std::memcpy(&f, &u, 4);
    return f;
}

// What texel (i, j) of the table must hold in each channel form.
std::array<float, 2> expected(const DfgTable& t, int i, int j, bool multiscatter) {
    const auto [a, b] = t.at(i, j);
    return multiscatter ? std::array<float, 2>{b, a + b} : std::array<float, 2>{a, b};
}

}  // namespace

TEST_F(DfgExport, ExrInBothRowOrdersHoldsTheTable) {
    const DfgTable& t = table();
    for (const bool filament : {false, true})
        for (const bool ms : {false, true}) {
            const std::string out = path(std::string("dfg") + (filament ? "_f" : "_g") + (ms ? "_ms" : "") + ".exr");
            const Image img = dfgImage(t, ms ? DfgChannels::multiscatter : DfgChannels::scaleBias,
                                       filament ? DfgRowOrder::filament : DfgRowOrder::gltf);
            ASSERT_TRUE(writeImage(out, img));
            auto in = OIIO::ImageInput::open(out);
            ASSERT_TRUE(in) << out;
            const OIIO::ImageSpec spec = in->spec();
            ASSERT_EQ(spec.width, t.size);
            ASSERT_EQ(spec.height, t.size);
            ASSERT_EQ(spec.nchannels, 3);
            std::vector<float> px(std::size_t(t.size) * t.size * 3);
            ASSERT_TRUE(in->read_image(0, 0, 0, 3, OIIO::TypeFloat, px.data()));
            for (int y = 0; y < t.size; ++y)
                for (int i = 0; i < t.size; ++i) {
                    const int j = filament ? t.size - 1 - y : y;  // the file's top row is p near 1 for Filament
                    const auto e = expected(t, i, j, ms);
                    const float* p = px.data() + 3 * (std::size_t(y) * t.size + i);
                    ASSERT_EQ(p[0], e[0]) << out << " texel " << i << ", row " << y;
                    ASSERT_EQ(p[1], e[1]) << out << " texel " << i << ", row " << y;
                    ASSERT_EQ(p[2], 0.0f);
                }
        }
}

// Entries of the written file against the brute-force integral over l
// (oracle above; same tolerance as AgreesWithBruteForceOverL plus float
// rounding, 6e-8): the file's axes are the ones stated.
TEST_F(DfgExport, WrittenEntriesMatchAnIndependentQuadrature) {
    const DfgTable& t = table();
    const std::string out = path("dfg.exr");
    ASSERT_TRUE(writeImage(out, dfgImage(t, DfgChannels::scaleBias, DfgRowOrder::gltf)));
    auto in = OIIO::ImageInput::open(out);
    ASSERT_TRUE(in);
    std::vector<float> px(std::size_t(t.size) * t.size * 3);
    ASSERT_TRUE(in->read_image(0, 0, 0, 3, OIIO::TypeFloat, px.data()));
    for (const auto& [i, j] : {std::pair{0, 15}, {8, 8}, {15, 3}, {3, 12}, {15, 15}}) {
        const double nv = (i + 0.5) / t.size, p = (j + 0.5) / t.size;
        const auto m1 = bruteForce(nv, p, 512), m2 = bruteForce(nv, p, 1024);
        for (int k = 0; k < 2; ++k) {
            const double oracle = (4.0 * m2[k] - m1[k]) / 3.0;
            EXPECT_NEAR(px[3 * (std::size_t(j) * t.size + i) + k], oracle, 1e-6 + 6e-8)
                << (k ? "B" : "A") << " at column " << i << " (NoV " << nv << "), row " << j << " (p " << p << ")";
        }
    }
}

TEST_F(DfgExport, Png16HoldsTheTableIn16BitLinearSteps) {
    const DfgTable& t = table();
    const std::string out = path("dfg.png");
    WriteOptions opt;
    opt.format = FileFormat::png16;
    auto r = writeImage(out, dfgImage(t, DfgChannels::scaleBias, DfgRowOrder::gltf), opt);
    ASSERT_TRUE(r) << r.error().message;
    EXPECT_EQ(r->ldrClipped, 0u);
    auto in = OIIO::ImageInput::open(out);
    ASSERT_TRUE(in);
    ASSERT_EQ(in->spec().format, OIIO::TypeUInt16);
    std::vector<std::uint16_t> px(std::size_t(t.size) * t.size * 3);
    ASSERT_TRUE(in->read_image(0, 0, 0, 3, OIIO::TypeUInt16, px.data()));
    for (int j = 0; j < t.size; ++j)
        for (int i = 0; i < t.size; ++i)
            for (int k = 0; k < 2; ++k)
                ASSERT_EQ(px[3 * (std::size_t(j) * t.size + i) + k], std::lround(65535.0 * t.at(i, j)[k]))
                    << "texel " << i << ", " << j;
}

// KTX 2.0 (Khronos spec, section 3): a 2D texture, faceCount 1, one level;
// the level index at byte 80 points at the RGBA32F texels, row 0 first.
TEST_F(DfgExport, Ktx2IsA2dTextureInGlOrder) {
    const DfgTable& t = table();
    const std::string out = path("dfg.ktx2");
    WriteOptions opt;
    opt.pixelFormat = PixelFormat::rgba32f;
    ASSERT_TRUE(writeImage(out, dfgImage(t, DfgChannels::multiscatter, DfgRowOrder::gltf), opt));
    const auto b = fileBytes(out);
    ASSERT_GT(b.size(), 104u);
    const std::uint32_t n = t.size;
    expectWords(b, {{12, 109, "vkFormat R32G32B32A32_SFLOAT"}, {20, n, "pixelWidth"}, {24, n, "pixelHeight"},
                    {36, 1, "faceCount"}, {40, 1, "levelCount"}});
    const std::uint64_t offset = le64(b, 80), length = le64(b, 88);
    ASSERT_EQ(length, std::uint64_t(t.size) * t.size * 16);
    ASSERT_LE(offset + length, b.size());
    for (int j = 0; j < t.size; ++j)
        for (int i = 0; i < t.size; ++i) {
            const std::size_t at = offset + 16 * (std::size_t(j) * t.size + i);
            const auto e = expected(t, i, j, true);
            ASSERT_EQ(f32(b, at), e[0]);
            ASSERT_EQ(f32(b, at + 4), e[1]);
            ASSERT_EQ(f32(b, at + 8), 0.0f);
            ASSERT_EQ(f32(b, at + 12), 1.0f);
        }
}

// KTX 1.1: 64-byte header, key/value data, then imageSize and the RGBA16F
// texels (numberOfFaces 1: imageSize is the whole level).
TEST_F(DfgExport, Ktx1IsA2dTextureOfHalves) {
    const DfgTable& t = table();
    const std::string out = path("dfg.ktx");
    ASSERT_TRUE(writeImage(out, dfgImage(t, DfgChannels::scaleBias, DfgRowOrder::gltf)));
    const auto b = fileBytes(out);
    ASSERT_GT(b.size(), 68u);
    const std::uint32_t n = t.size;
    expectWords(b, {{28, 0x881A, "glInternalFormat GL_RGBA16F"}, {36, n, "pixelWidth"}, {40, n, "pixelHeight"},
                    {52, 1, "numberOfFaces"}, {56, 1, "numberOfMipmapLevels"}});
    const std::size_t data = 64 + le32(b, 60);
    ASSERT_EQ(le32(b, data), std::uint32_t(t.size) * t.size * 8);
    ASSERT_LE(data + 4 + std::size_t(t.size) * t.size * 8, b.size());
    for (int j = 0; j < t.size; ++j)
        for (int i = 0; i < t.size; ++i)
            for (int k = 0; k < 2; ++k) {
                const std::size_t at = data + 4 + 8 * (std::size_t(j) * t.size + i) + 2 * k;
                const std::uint16_t bits = static_cast<std::uint16_t>(b[at] | b[at + 1] << 8);
                ASSERT_EQ(bits, Imath::half(t.at(i, j)[k]).bits()) << "texel " << i << ", " << j;
            }
}

// The header compiles with the system's C++ compiler and its floats are the
// table's, bit for bit (printed as hexadecimal floats).
TEST_F(DfgExport, HeaderCompilesAndHoldsTheTable) {
    const DfgTable& t = table();
    for (const bool ms : {false, true}) {
        const std::string header = path(ms ? "dfg_ms.h" : "dfg.h");
        ASSERT_TRUE(writeTextFile(header, dfgHeader(t, ms ? DfgChannels::multiscatter : DfgChannels::scaleBias,
                                                    "the test")));
        const std::string main = path("main.cpp"), exe = path("print_dfg"), printed = path("printed.txt");
        {
            std::ofstream f(main);
            f << "#include <cstdio>\n#include \"" << header << "\"\n"
              << "int main() { std::printf(\"%d\\n\", kIblDfgSize);\n"
              << "  for (int k = 0; k < kIblDfgSize * kIblDfgSize * 2; ++k) std::printf(\"%a\\n\", kIblDfg[k]);\n"
              << "  return sizeof kIblDfg == sizeof(float) * 2 * kIblDfgSize * kIblDfgSize ? 0 : 1; }\n";
        }
        const std::string cmd = "c++ -std=c++17 -Wall -Werror -o '" + exe + "' '" + main + "' && '" + exe + "' > '" +
                                printed + "'";
        ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
        std::ifstream in(printed);
        int size = 0;
        in >> size;
        ASSERT_EQ(size, t.size);
        for (int j = 0; j < t.size; ++j)
            for (int i = 0; i < t.size; ++i)
                for (int k = 0; k < 2; ++k) {
                    std::string word;
                    ASSERT_TRUE(in >> word);
                    ASSERT_EQ(std::strtof(word.c_str(), nullptr), expected(t, i, j, ms)[k]) << "texel " << i << ", " << j;
                }
    }
}
