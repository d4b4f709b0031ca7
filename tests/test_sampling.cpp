// Samplers of ibl/sampling.h against independent oracles: chi-square
// goodness of fit of every warp against its own density (expected counts by
// quadrature of the density, not from the sampler), densities that integrate
// to 1, pdf(w) of a sampled w equal to the sample's pdf, Sobol net
// properties, and the GGX identities.
//
// Chi-square: samples from fixed seeds are binned on a polar grid around a
// lobe axis, with polar coordinate r = (1 - z) / ((1 - z) + a^2 (1 + z)),
// i.e. tan^2(theta/2) / (tan^2(theta/2) + a^2) (the GGX CDF in the half
// angle, so that cells follow a lobe of width a), uniform cells in r and phi.
// Expected counts integrate the density over each cell with midpoints on
// sub-cells of exact solid angle dz dphi (finer where a cell straddles a
// zero of the density). Cells expected under 5 are pooled; a sample in a
// cell of exactly zero expectation fails outright. p-values come from the
// regularised incomplete gamma function; a case fails when p < 1e-4.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <functional>
#include <limits>
#include <map>
#include <vector>

#include "sobol_keys.h"

#include "ibl/sampling.h"
#include "test_util.h"

using namespace ibl;
using ibl::test::kPi;

namespace {

constexpr double kMinP = 1e-4;
constexpr int kChiSamples = 200000;

using test::ChiSquare;
using test::chiSquare;
using test::gammaQ;
void expectFit(const char* name, const ChiSquare& c) { test::expectFit(name, c, kMinP); }

dvec2 nextPoint(Pcg32& rng) {
    const double x = rng.next01();
    return {x, rng.next01()};
}

// ---- polar grid around a lobe axis -----------------------------------------
using SampleFn = std::function<dvec3(const dvec2&)>;
using PdfFn = std::function<double(const dvec3&)>;
const std::vector<dvec3> kHorizon = {{0, 0, 1}};

struct PolarGrid {
    Frame frame;
    double a2;
    int nR, nPhi;
    PolarGrid(const dvec3& axis, double a, int nr = 32, int nphi = 32)
        : frame(Frame::fromNormal(glm::normalize(axis))), a2(a * a), nR(nr), nPhi(nphi) {}
    int cells() const { return nR * nPhi; }
    double den(double r) const { return 1.0 - r + r * a2; }
    double oneMinusZ(double r) const { return 2.0 * r * a2 / den(r); }
    dvec3 dirAt(double r, double phi) const {
        const double z = 1.0 - oneMinusZ(r);
        const double s = 2.0 * std::sqrt(a2 * r * (1.0 - r)) / den(r);
        return frame.toWorld({s * std::cos(phi), s * std::sin(phi), z});
    }
    int cellOf(const dvec3& w) const {
        const dvec3 l = frame.toLocal(w);
        const double q = l.x * l.x + l.y * l.y;
        const double omz = l.z > 0 ? q / (1.0 + l.z) : 1.0 - l.z;
        const double opz = l.z > 0 ? 1.0 + l.z : q / (1.0 - l.z);
        const double r = omz / (omz + a2 * opz);
        double phi = std::atan2(l.y, l.x);
        if (phi < 0) phi += 2.0 * kPi;
        const int ir = std::clamp(static_cast<int>(r * nR), 0, nR - 1);
        const int ip = std::clamp(static_cast<int>(phi / (2.0 * kPi) * nPhi), 0, nPhi - 1);
        return ir * nPhi + ip;
    }
    // Integral of f over cell c: sub x sub midpoints in (r, phi), each
    // weighted by its exact solid angle. Where one of the planes (through
    // the origin, given by their normals) on which f drops to 0 crosses the
    // cell (a sign change over a 3 x 3 pattern of points), the cell is split
    // into quarters recursively down to depth levels, with 3 x 3 midpoints
    // on the pieces.
    double integrate(int c, const PdfFn& f, const std::vector<dvec3>& planes, int sub, int depth) const {
        const double dr = 1.0 / nR, dp = 2.0 * kPi / nPhi;
        const int ir = c / nPhi, ip = c % nPhi;
        return integrateRect(f, planes, ir * dr, (ir + 1) * dr, ip * dp, (ip + 1) * dp, sub, depth);
    }
    double integrateRect(const PdfFn& f, const std::vector<dvec3>& planes, double r0, double r1, double p0,
                         double p1, int n, int depth) const {
        bool cut = false;
        for (const dvec3& plane : planes) {
            int pos = 0, neg = 0;
            for (int a = 0; a < 3; ++a)
                for (int b = 0; b < 3; ++b)
                    (glm::dot(dirAt(r0 + 0.5 * a * (r1 - r0), p0 + 0.5 * b * (p1 - p0)), plane) > 0 ? pos : neg)++;
            cut |= pos > 0 && neg > 0;
        }
        if (cut && depth > 0) {
            const double rm = 0.5 * (r0 + r1), pm = 0.5 * (p0 + p1);
            return integrateRect(f, planes, r0, rm, p0, pm, 3, depth - 1) +
                   integrateRect(f, planes, rm, r1, p0, pm, 3, depth - 1) +
                   integrateRect(f, planes, r0, rm, pm, p1, 3, depth - 1) +
                   integrateRect(f, planes, rm, r1, pm, p1, 3, depth - 1);
        }
        double sum = 0.0;
        const double dr = (r1 - r0) / n, dphi = (p1 - p0) / n;
        for (int a = 0; a < n; ++a) {
            const double ra = r0 + a * dr, rb = ra + dr;
            const double dz = oneMinusZ(rb) - oneMinusZ(ra);
            double ring = 0.0;
            for (int b = 0; b < n; ++b) ring += f(dirAt(0.5 * (ra + rb), p0 + (b + 0.5) * dphi));
            sum += ring * dz * dphi;
        }
        return sum;
    }
    std::vector<double> masses(const PdfFn& f, const std::vector<dvec3>& planes, int sub, int depth) const {
        std::vector<double> m(cells());
        for (int c = 0; c < cells(); ++c) m[c] = integrate(c, f, planes, sub, depth);
        return m;
    }
};

// Chi-square of directions (in the sampler's local frame) against pdf. With
// allowBelow, samples with z <= 0 form their own bin of expectation
// 1 - integral(pdf); otherwise they are forbidden.
// A fixed seed per case (FNV-1a of its name): cases draw unrelated points.
std::uint64_t seedOf(const char* name) {
    std::uint64_t h = 0xcbf29ce484222325ULL;
    for (const char* c = name; *c; ++c) h = (h ^ static_cast<unsigned char>(*c)) * 0x100000001b3ULL;
    return h;
}

ChiSquare fitDirections(const char* name, const SampleFn& sample, const PdfFn& pdf, const PolarGrid& grid,
                        bool allowBelow, double* belowFraction = nullptr) {
    std::vector<double> observed(grid.cells() + 1, 0.0);
    Pcg32 rng(seedOf(name), 7);
    for (int k = 0; k < kChiSamples; ++k) {
        const dvec3 w = sample(nextPoint(rng));
        if (!(w.z > 0.0))
            observed[grid.cells()] += 1;
        else
            observed[grid.cellOf(w)] += 1;
    }
    std::vector<double> expected = grid.masses(pdf, kHorizon, 6, 6);
    double mass = 0.0;
    for (double& e : expected) {
        mass += e;
        e *= kChiSamples;
    }
    expected.push_back(allowBelow ? std::max(0.0, 1.0 - mass) * kChiSamples : 0.0);
    if (belowFraction) *belowFraction = observed.back() / kChiSamples;
    return chiSquare(expected, observed);
}

double integrateSphere(const PolarGrid& grid, const PdfFn& pdf, const std::vector<dvec3>& planes = kHorizon) {
    double sum = 0.0;
    for (double m : grid.masses(pdf, planes, 12, 8)) sum += m;
    return sum;
}

dvec3 viewAt(double degrees) {
    const double t = degrees * kPi / 180.0;
    return {std::sin(t) * std::cos(0.3), std::sin(t) * std::sin(0.3), std::cos(t)};
}

// ---- environment images -------------------------------------------------------
Image randomImage(Layout l, int W, int H, std::uint64_t seed) {
    Image img(W, H, hasEmptyTexels(l) ? 4 : 3);
    Pcg32 rng(seed);
    for (int j = 0; j < H; ++j)
        for (int i = 0; i < W; ++i) {
            float* p = img.at(i, j);
            for (int c = 0; c < 3; ++c) p[c] = static_cast<float>(0.05 + rng.next01());
            if (img.channels == 4) p[3] = 1.0f;
        }
    return img;
}

EnvDistribution buildOrDie(const Image& img, Layout l) {
    auto d = EnvDistribution::build(img, l);
    EXPECT_TRUE(d.ok()) << (d.ok() ? "" : d.error().message);
    if (!d.ok()) std::abort();
    return std::move(d).value();
}

// Samples the distribution and checks it three ways: texel frequencies
// against texelProbability, positions inside texels (sub x sub cells of each
// texel, found from toUv of the direction) against the quadrature of pdf(w)
// times the layout Jacobian, and pdf(w) of every sample against its pdf.
void checkEnvironment(const char* name, const Image& img, Layout l, int sub = 4) {
    SCOPED_TRACE(name);
    const EnvDistribution d = buildOrDie(img, l);
    const int W = img.width, H = img.height;
    const LayoutMap m(l, W, H);
    std::vector<double> texelObs(static_cast<std::size_t>(W) * H, 0.0), texelExp(texelObs.size(), 0.0);
    std::vector<double> subObs(texelObs.size() * sub * sub, 0.0), subExp(subObs.size(), 0.0);
    Pcg32 rng(seedOf(name), 3);
    int badTexel = 0, badPdf = 0;
    double worstRel = 0.0;
    for (int k = 0; k < kChiSamples; ++k) {
        const EnvDistribution::Sample s = d.sample(nextPoint(rng));
        ASSERT_TRUE(s.i >= 0 && s.i < W && s.j >= 0 && s.j < H);
        texelObs[static_cast<std::size_t>(s.j) * W + s.i] += 1;
        const dvec2 uv = m.toUv(s.w);
        const double fu = uv.x * W, fv = uv.y * H;
        const int i = std::clamp(int(std::floor(fu)), 0, W - 1), j = std::clamp(int(std::floor(fv)), 0, H - 1);
        if (i != s.i || j != s.j) ++badTexel;
        const int a = std::clamp(int((fu - i) * sub), 0, sub - 1), b = std::clamp(int((fv - j) * sub), 0, sub - 1);
        subObs[((static_cast<std::size_t>(j) * W + i) * sub + b) * sub + a] += 1;
        const double p = d.pdf(s.w);
        const double rel = std::fabs(p - s.pdf) / s.pdf;
        if (!(s.pdf > 0.0) || !std::isfinite(s.pdf) || !(rel <= 1e-9)) ++badPdf;
        if (std::isfinite(rel)) worstRel = std::max(worstRel, rel);
    }
    EXPECT_EQ(badTexel, 0) << "samples whose direction lies in another texel";
    EXPECT_EQ(badPdf, 0) << "pdf(w) differs from the sample's pdf; worst relative " << worstRel;

    for (int j = 0; j < H; ++j)
        for (int i = 0; i < W; ++i) {
            const std::size_t t = static_cast<std::size_t>(j) * W + i;
            texelExp[t] = d.texelProbability(i, j) * kChiSamples;
            if (texelExp[t] == 0.0) continue;
            // rim texels of disc layouts: a much finer rule for the in-disc part
            bool rim = false;
            for (int c = 0; c < 4; ++c) {
                dvec3 w;
                rim |= !m.toDirection((i + (c & 1)) / double(W), (j + (c >> 1)) / double(H), w);
            }
            const int q = rim ? 24 : 3;
            for (int b = 0; b < sub; ++b)
                for (int a = 0; a < sub; ++a) {
                    double sum = 0.0;
                    for (int y = 0; y < q; ++y)
                        for (int x = 0; x < q; ++x) {
                            const double u = (i + (a + (x + 0.5) / q) / sub) / W;
                            const double v = (j + (b + (y + 0.5) / q) / sub) / H;
                            dvec3 w;
                            if (!m.toDirection(u, v, w)) continue;
                            sum += d.pdf(w) * m.jacobian(u, v);
                        }
                    subExp[(t * sub + b) * sub + a] = sum / (double(q) * q * sub * sub * W * H) * kChiSamples;
                }
        }
    char label[96];
    std::snprintf(label, sizeof label, "env %s texels", name);
    expectFit(label, chiSquare(texelExp, texelObs));
    std::snprintf(label, sizeof label, "env %s in-texel", name);
    expectFit(label, chiSquare(subExp, subObs));
}

// Integral of pdf(w) over the sphere on a (theta, phi) midpoint grid around
// +Y, weighted by sin(theta): a quadrature that knows nothing of the layout
// (the latlong density has a 1/cos(latitude) singularity at the poles, which
// the sin(theta) weight cancels).
double integrateEnvPdf(const EnvDistribution& d, int nt, int nphi) {
    double sum = 0.0;
    for (int a = 0; a < nt; ++a) {
        const double t = (a + 0.5) * kPi / nt, s = std::sin(t), y = std::cos(t);
        double row = 0.0;
        for (int b = 0; b < nphi; ++b) {
            const double phi = (b + 0.5) * 2.0 * kPi / nphi;
            row += d.pdf({s * std::cos(phi), y, s * std::sin(phi)});
        }
        sum += row * s;
    }
    return sum * (kPi / nt) * (2.0 * kPi / nphi);
}

}  // namespace

// ================================================================== helpers
TEST(Sampling, ChiSquarePValueKnownValues) {
    // Q(1, x) = exp(-x); Q(1/2, x) = erfc(sqrt(x)); Q(a, 0) = 1
    EXPECT_NEAR(gammaQ(1.0, 3.0), std::exp(-3.0), 1e-14);
    EXPECT_NEAR(gammaQ(1.0, 0.2), std::exp(-0.2), 1e-14);
    EXPECT_NEAR(gammaQ(0.5, 2.0), std::erfc(std::sqrt(2.0)), 1e-14);
    EXPECT_NEAR(gammaQ(0.5, 0.1), std::erfc(std::sqrt(0.1)), 1e-14);
    EXPECT_EQ(gammaQ(3.0, 0.0), 1.0);
    // chi-square, 500 dof: the median is near dof (1 - 2/(9 dof))^3
    EXPECT_NEAR(gammaQ(250.0, 0.5 * 500.0 * std::pow(1.0 - 2.0 / 4500.0, 3)), 0.5, 2e-3);
}

// ================================================================== points
TEST(Sampling, Pcg32ReferenceOutput) {
    // pcg32_srandom_r(42, 54) of the PCG reference implementation (pcg32-demo)
    Pcg32 rng(42u, 54u);
    const std::uint32_t want[6] = {0xa15c02b7u, 0x7b47f409u, 0xba1d3330u, 0x83d2f293u, 0xbfa4784bu, 0xcbed606eu};
    for (std::uint32_t w : want) EXPECT_EQ(rng.nextU32(), w);
}

TEST(Sampling, Pcg32UnitInterval) {
    Pcg32 rng(7, 11);
    double sum = 0.0, lo = 1.0, hi = 0.0;
    const int n = 100000;
    for (int k = 0; k < n; ++k) {
        const double x = rng.next01();
        ASSERT_GE(x, 0.0);
        ASSERT_LT(x, 1.0);
        sum += x;
        lo = std::min(lo, x);
        hi = std::max(hi, x);
    }
    EXPECT_NEAR(sum / n, 0.5, 4.0 * std::sqrt(1.0 / 12.0 / n));
    EXPECT_LT(lo, 1e-3);
    EXPECT_GT(hi, 1.0 - 1e-3);
    // 53 bits: values are multiples of 2^-53, not of 2^-32
    bool fine = false;
    for (int k = 0; k < 16; ++k) fine |= std::ldexp(rng.next01(), 32) != std::floor(std::ldexp(rng.next01(), 32));
    EXPECT_TRUE(fine);
}

TEST(Sampling, SamplerKindNames) {
    for (SamplerKind k : {SamplerKind::random, SamplerKind::sobol}) {
        auto p = parseSamplerKind(samplerKindName(k));
        ASSERT_TRUE(p.has_value());
        EXPECT_EQ(*p, k);
    }
    EXPECT_FALSE(parseSamplerKind("halton").has_value());
    EXPECT_FALSE(parseSamplerKind("").has_value());
}

TEST(Sampling, RandomPointsUniform) {
    const int n = 100000, g = 16;
    auto pts = generatePoints2D(SamplerKind::random, 3, 0, n);
    ASSERT_EQ(pts.size(), std::size_t(n));
    std::vector<double> obs(g * g, 0.0), expc(g * g, double(n) / (g * g));
    for (const dvec2& p : pts) {
        ASSERT_TRUE(p.x >= 0 && p.x < 1 && p.y >= 0 && p.y < 1);
        obs[int(p.y * g) * g + int(p.x * g)] += 1;
    }
    expectFit("random points 16x16", chiSquare(expc, obs));
    EXPECT_NE(pts[0], generatePoints2D(SamplerKind::random, 3, 1, 1)[0]);
    EXPECT_NE(pts[0], generatePoints2D(SamplerKind::random, 4, 0, 1)[0]);
    EXPECT_EQ(pts[5], generatePoints2D(SamplerKind::random, 3, 0, 6)[5]);  // deterministic
}

TEST(Sampling, SobolStratifiedPerDimension) {
    // The API gives scrambled points only; Owen scrambling keeps the
    // stratification of the underlying sequence, so this is the same
    // property checked on each independent randomisation.
    for (std::uint64_t seed : {0ull, 1ull, 0xfeedull})
        for (std::uint32_t stream : {0u, 1u, 977u}) {
            auto pts = generatePoints2D(SamplerKind::sobol, seed, stream, 1 << 12);
            for (int k = 1; k <= 12; ++k) {
                const int n = 1 << k;
                std::vector<int> cx(n, 0), cy(n, 0);
                for (int s = 0; s < n; ++s) {
                    ASSERT_TRUE(pts[s].x >= 0 && pts[s].x < 1 && pts[s].y >= 0 && pts[s].y < 1);
                    ++cx[int(pts[s].x * n)];
                    ++cy[int(pts[s].y * n)];
                }
                EXPECT_EQ(*std::min_element(cx.begin(), cx.end()), 1) << "x, 2^" << k << " seed " << seed;
                EXPECT_EQ(*std::max_element(cx.begin(), cx.end()), 1) << "x, 2^" << k << " seed " << seed;
                EXPECT_EQ(*std::min_element(cy.begin(), cy.end()), 1) << "y, 2^" << k << " seed " << seed;
                EXPECT_EQ(*std::max_element(cy.begin(), cy.end()), 1) << "y, 2^" << k << " seed " << seed;
            }
        }
}

TEST(Sampling, SobolZeroTwoNet) {
    // Every elementary interval [i 2^-a, (i+1) 2^-a) x [j 2^-b, (j+1) 2^-b)
    // with a + b = k holds exactly one of the first 2^k points, and also of
    // the prefix of a longer, non-power-of-two request.
    for (std::uint32_t stream : {0u, 5u, 123456u}) {
        const auto longer = generatePoints2D(SamplerKind::sobol, 42, stream, 1000);
        for (int k : {4, 8}) {
            const int n = 1 << k;
            const auto pts = generatePoints2D(SamplerKind::sobol, 42, stream, n);
            for (int s = 0; s < n; ++s) ASSERT_EQ(pts[s], longer[s]);
            for (int a = 0; a <= k; ++a) {
                const int nx = 1 << a, ny = 1 << (k - a);
                std::vector<int> count(n, 0);
                for (const dvec2& p : pts) ++count[int(p.y * ny) * nx + int(p.x * nx)];
                EXPECT_EQ(*std::max_element(count.begin(), count.end()), 1) << "k " << k << " a " << a;
            }
        }
    }
}

TEST(Sampling, SobolStreamsDiffer) {
    std::map<std::pair<double, double>, int> firsts;
    for (std::uint32_t stream = 0; stream < 64; ++stream) {
        const auto pts = generatePoints2D(SamplerKind::sobol, 9, stream, 4);
        ++firsts[{pts[0].x, pts[0].y}];
        EXPECT_EQ(pts, generatePoints2D(SamplerKind::sobol, 9, stream, 4));  // deterministic
    }
    EXPECT_EQ(firsts.size(), 64u);
    EXPECT_NE(generatePoints2D(SamplerKind::sobol, 9, 0, 1)[0], generatePoints2D(SamplerKind::sobol, 10, 0, 1)[0]);
}

// The two dimensions (and two streams) of a scrambled point are jointly
// uniform over seeds: over 4096 seeds, the first point's (x, y), and the x
// of streams 0 and 1, fall in an 8 x 8 grid of cells uniformly
// (chi-square, 63 degrees of freedom, p > 1e-4); both dimensions drawn
// from one sequence, or two streams keyed alike, fail it. (One Owen key
// shared by the two dimensions passes: a nested scramble keeps the
// one-point statistics of independent ones: the next test checks the keys.)
TEST(Sampling, SobolScramblesOfDimensionsAndStreamsAreIndependent) {
    const int seeds = 4096, g = 8;
    std::vector<double> dims(g * g, 0.0), streams(g * g, 0.0);
    for (int s = 0; s < seeds; ++s) {
        const dvec2 a = generatePoints2D(SamplerKind::sobol, 1000 + s, 0, 1)[0];
        const dvec2 b = generatePoints2D(SamplerKind::sobol, 1000 + s, 1, 1)[0];
        dims[int(a.y * g) * g + int(a.x * g)] += 1;
        streams[int(b.x * g) * g + int(a.x * g)] += 1;
    }
    for (const auto* counts : {&dims, &streams}) {
        const double expected = double(seeds) / (g * g);
        double chi2 = 0;
        for (double c : *counts) chi2 += (c - expected) * (c - expected) / expected;
        const double pValue = gammaQ(0.5 * (g * g - 1), 0.5 * chi2);
        EXPECT_GT(pValue, 1e-4) << (counts == &dims ? "x against y" : "stream 0 against stream 1") << ": chi2 " << chi2;
    }
}

// The scrambling keys of the index and of each dimension are independent:
// over 20000 (seed, stream) pairs no two of a pair's keys are equal (a
// chance of 3 in 2^32 each), and each bit of dim0 XOR dim1 (and of index
// XOR dim0) is set in half the pairs, within 5 standard deviations
// (0.5 +- 0.018). One key for both dimensions gives XOR 0 in every pair.
TEST(Sampling, SobolKeysOfTheDimensionsAreIndependent) {
    const int n = 20000;
    int equal = 0;
    int setBits[2][32] = {};
    for (int s = 0; s < n; ++s) {
        const detail::SobolKeys k = detail::sobolKeys(77 + s / 4, static_cast<std::uint32_t>(s % 4));
        equal += (k.dim0 == k.dim1) + (k.index == k.dim0) + (k.index == k.dim1);
        for (int b = 0; b < 32; ++b) {
            setBits[0][b] += ((k.dim0 ^ k.dim1) >> b) & 1u;
            setBits[1][b] += ((k.index ^ k.dim0) >> b) & 1u;
        }
    }
    EXPECT_EQ(equal, 0);
    const double sd = std::sqrt(0.25 / n);
    for (int w = 0; w < 2; ++w)
        for (int b = 0; b < 32; ++b)
            EXPECT_NEAR(double(setBits[w][b]) / n, 0.5, 5 * sd) << (w == 0 ? "dim0 ^ dim1" : "index ^ dim0") << " bit " << b;
}

TEST(Sampling, SobolUnbiasedAndLowVariance) {
    // f(x, y) = x y exp(x + y): exact integral (integral_0^1 x e^x dx)^2 = 1.
    auto f = [](const dvec2& p) { return p.x * p.y * std::exp(p.x + p.y); };
    const int n = 1024, streams = 64;
    auto stats = [&](SamplerKind kind, double& mean, double& var) {
        std::vector<double> est(streams);
        for (int s = 0; s < streams; ++s) {
            double sum = 0.0;
            for (const dvec2& p : generatePoints2D(kind, 2024, s, n)) sum += f(p);
            est[s] = sum / n;
        }
        mean = 0.0;
        for (double e : est) mean += e / streams;
        var = 0.0;
        for (double e : est) var += (e - mean) * (e - mean) / (streams - 1);
    };
    double ms, vs, mr, vr;
    stats(SamplerKind::sobol, ms, vs);
    stats(SamplerKind::random, mr, vr);
    std::printf("[ sobol    ] mean %.9f (se %.2e), random mean %.6f (se %.2e), variance ratio %.3g\n", ms,
                std::sqrt(vs / streams), mr, std::sqrt(vr / streams), vr / vs);
    EXPECT_LT(std::fabs(ms - 1.0), 4.0 * std::sqrt(vs / streams));
    EXPECT_LT(std::fabs(mr - 1.0), 4.0 * std::sqrt(vr / streams));
    EXPECT_GT(vs, 0.0);                // scrambles differ
    EXPECT_LT(vs * 1000.0, vr);        // Owen-scrambled Sobol: ~n^-3 against n^-1
}

// ================================================================== frames
TEST(Sampling, FrameOrthonormalRightHanded) {
    std::vector<dvec3> normals = {{0, 0, 1}, {0, 0, -1}, {1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0},
                                  glm::normalize(dvec3(1e-9, 2e-9, -1)), glm::normalize(dvec3(-3e-9, 1e-9, 1))};
    Pcg32 rng(5);
    for (int k = 0; k < 200; ++k) normals.push_back(sampleUniformHemisphere(nextPoint(rng)) * (k % 2 ? 1.0 : -1.0));
    for (const dvec3& n : normals) {
        const Frame f = Frame::fromNormal(n);
        EXPECT_NEAR(glm::length(f.t), 1.0, 1e-12);
        EXPECT_NEAR(glm::length(f.b), 1.0, 1e-12);
        EXPECT_NEAR(glm::dot(f.t, f.b), 0.0, 1e-12);
        EXPECT_NEAR(glm::dot(f.t, n), 0.0, 1e-12);
        EXPECT_NEAR(glm::dot(f.b, n), 0.0, 1e-12);
        EXPECT_NEAR(glm::length(glm::cross(f.t, f.b) - n), 0.0, 1e-12);
        const dvec3 p(0.3, -0.5, 0.8);
        EXPECT_NEAR(glm::length(f.toLocal(f.toWorld(p)) - p), 0.0, 1e-12);
        EXPECT_NEAR(glm::length(f.toWorld({0, 0, 1}) - n), 0.0, 1e-15);
    }
    const dvec3 v(0.6, 0, 0.8);
    EXPECT_NEAR(glm::length(reflectDir(v, {0, 0, 1}) - dvec3(-0.6, 0, 0.8)), 0.0, 1e-15);
}

// ================================================================== hemisphere
TEST(Sampling, HemisphereChiSquare) {
    const dvec3 n(0, 0, 1);
    expectFit("uniform hemisphere", fitDirections("uniform hemisphere", sampleUniformHemisphere,
                                                  uniformHemispherePdf, PolarGrid(n, 1.0), false));
    expectFit("cosine hemisphere", fitDirections("cosine hemisphere", sampleCosineHemisphere, cosineHemispherePdf,
                                                 PolarGrid(n, 1.0), false));
    for (double e : {1.0, 20.0, 500.0}) {
        char name[64];
        std::snprintf(name, sizeof name, "phong e=%g", e);
        expectFit(name, fitDirections(name, [e](const dvec2& u) { return samplePhongLobe(u, e); },
                                      [e](const dvec3& w) { return phongLobePdf(w, e); },
                                      PolarGrid(n, std::sqrt(1.0 / (2.0 * (e + 1.0)))), false));
    }
}

TEST(Sampling, HemispherePdfsIntegrateToOne) {
    const dvec3 n(0, 0, 1);
    EXPECT_NEAR(integrateSphere(PolarGrid(n, 1.0, 64, 64), uniformHemispherePdf), 1.0, 1e-6);
    EXPECT_NEAR(integrateSphere(PolarGrid(n, 1.0, 64, 64), cosineHemispherePdf), 1.0, 1e-6);
    for (double e : {0.0, 1.0, 20.0, 500.0, 1e5}) {
        const double a = std::sqrt(1.0 / (2.0 * (e + 1.0)));
        EXPECT_NEAR(integrateSphere(PolarGrid(n, a, 64, 16), [e](const dvec3& w) { return phongLobePdf(w, e); }), 1.0,
                    1e-5)
            << "e " << e;
    }
}

TEST(Sampling, PhongStableForHugeExponents) {
    for (double e : {1e5, 1e7, 1e12}) {
        const dvec3 w = samplePhongLobe({0.5, 0.25}, e);
        ASSERT_TRUE(std::isfinite(w.x) && std::isfinite(w.y) && std::isfinite(w.z));
        EXPECT_NEAR(glm::length(w), 1.0, 1e-15);
        // 1 - z^2 = 1 - 2^(-2/(e+1)) = 2 ln2/(e+1) - 2 ln2^2/(e+1)^2 + ...
        const double L = std::log(2.0), want = 2.0 * L / (e + 1.0) * (1.0 - L / (e + 1.0));
        EXPECT_NEAR((w.x * w.x + w.y * w.y) / want, 1.0, 1e-9) << "e " << e;
        EXPECT_TRUE(std::isfinite(phongLobePdf(w, e)));
        EXPECT_GT(phongLobePdf(w, e), 0.0);
    }
    EXPECT_EQ(phongLobePdf({0, 0, -1}, 5.0), 0.0);
    EXPECT_EQ(phongLobePdf({1, 0, 0}, 5.0), 0.0);
    const dvec3 horizon = samplePhongLobe({0.0, 0.0}, 3.0);  // u.x = 0: the axis, not the horizon
    EXPECT_NEAR(horizon.z, 1.0, 1e-15);
}

// ================================================================== GGX terms
TEST(Sampling, GgxLambdaAndMasking) {
    EXPECT_EQ(ggxLambda({0, 0, 1}, 0.5), 0.0);
    EXPECT_EQ(ggxG1({0, 0, 1}, 0.5), 1.0);
    // alpha = 1, 45 degrees: tan^2 = 1, Lambda = (sqrt(2) - 1) / 2
    const dvec3 w45 = glm::normalize(dvec3(1, 0, 1));
    EXPECT_NEAR(ggxLambda(w45, 1.0), (std::sqrt(2.0) - 1.0) / 2.0, 1e-15);
    // alpha = 0.5, 60 degrees: alpha^2 tan^2 = 0.75
    const dvec3 w60(std::sin(kPi / 3) * std::cos(1.0), std::sin(kPi / 3) * std::sin(1.0), 0.5);
    const double l60 = (std::sqrt(1.75) - 1.0) / 2.0;
    EXPECT_NEAR(ggxLambda(w60, 0.5), l60, 1e-14);
    EXPECT_NEAR(ggxG1(w60, 0.5), 1.0 / (1.0 + l60), 1e-14);
    EXPECT_NEAR(ggxG2(w60, w45, 0.5), 1.0 / (1.0 + l60 + ggxLambda(w45, 0.5)), 1e-14);
    // tiny alpha: Lambda ~ alpha^2 tan^2 / 4 with full relative precision
    EXPECT_NEAR(ggxLambda(w45, 1e-7) / (1e-14 / 4.0), 1.0, 1e-6);
    // below the horizon: no masking function value
    EXPECT_EQ(ggxG1({0.3, 0, -0.5}, 0.3), 0.0);
    EXPECT_EQ(ggxG2(w60, {0.3, 0, -0.5}, 0.3), 0.0);
    EXPECT_EQ(ggxG2({0.3, 0, -0.5}, w60, 0.3), 0.0);
    EXPECT_EQ(ggxG1({1, 0, 0}, 0.3), 0.0);
}

TEST(Sampling, GgxDNormalisedProjectedArea) {
    // integral D(h) h.z dh = 1, in x = ln(tan(theta) / alpha) (Simpson on
    // [-25, 25]: the mass outside is below e^-50), D evaluated at a non-unit,
    // azimuthally rotating h
    for (double alpha : {1e-3, 0.1, 1.0}) {
        const int n = 4000;
        const double x0 = -25.0, x1 = 25.0, hx = (x1 - x0) / n;
        double sum = 0.0, pdfSum = 0.0;
        for (int k = 0; k <= n; ++k) {
            const double x = x0 + k * hx, t = alpha * std::exp(x);
            const double c = 1.0 / std::sqrt(1.0 + t * t), s = t * c, phi = 0.7 * x;
            const dvec3 h = 2.5 * dvec3(s * std::cos(phi), s * std::sin(phi), c);
            const double jac = 2.0 * kPi * s * t / (1.0 + t * t);  // dh = sin dtheta dphi, dtheta = t dx / (1 + t^2)
            const double simpson = k == 0 || k == n ? 1.0 : (k % 2 ? 4.0 : 2.0);
            sum += ggxD(h, alpha) * c * jac * simpson;
            pdfSum += ggxNdfPdfHalf(h, alpha) * jac * simpson;  // the sampler's density: the same integral
        }
        EXPECT_NEAR(sum * hx / 3.0, 1.0, 1e-9) << "alpha " << alpha;
        EXPECT_NEAR(pdfSum * hx / 3.0, 1.0, 1e-9) << "alpha " << alpha;
    }
    // the closed form at a few points, and the scale invariance in h
    for (double alpha : {1e-7, 1e-3, 0.3, 1.0}) {
        EXPECT_NEAR(ggxD({0, 0, 1}, alpha) * kPi * alpha * alpha, 1.0, 1e-12);
        const dvec3 h = glm::normalize(dvec3(0.2, -0.1, 0.9));
        const double c2 = h.z * h.z, q = c2 * (alpha * alpha - 1.0) + 1.0;
        EXPECT_NEAR(ggxD(h, alpha) / (alpha * alpha / (kPi * q * q)), 1.0, 1e-9) << alpha;
        EXPECT_NEAR(ggxD(7.0 * h, alpha) / ggxD(h, alpha), 1.0, 1e-13);
    }
    EXPECT_EQ(ggxD({0.1, 0, -0.5}, 0.3), 0.0);
}

TEST(Sampling, GgxVisibleNormalsNormalised) {
    // integral over h of G1(v) max(0, v.h) D(h) dh / v.z = 1 (Heitz 2014),
    // with the same x substitution in theta and a midpoint rule in phi
    for (double alpha : {0.1, 0.5, 1.0})
        for (double deg : {0.0, 45.0, 85.0, 89.94}) {
            const dvec3 v = viewAt(deg);
            const int n = 1600, nphi = 256;
            const double x0 = -20.0, x1 = 20.0, hx = (x1 - x0) / n, g1 = ggxG1(v, alpha);
            double sum = 0.0, pdfSum = 0.0;
            for (int k = 0; k <= n; ++k) {
                const double x = x0 + k * hx, t = alpha * std::exp(x);
                const double c = 1.0 / std::sqrt(1.0 + t * t), s = t * c;
                double ring = 0.0, pdfRing = 0.0;
                for (int b = 0; b < nphi; ++b) {
                    const double phi = (b + 0.5) * 2.0 * kPi / nphi;
                    const dvec3 h(s * std::cos(phi), s * std::sin(phi), c);
                    ring += g1 * std::max(0.0, glm::dot(v, h)) * ggxD(h, alpha) / v.z;
                    pdfRing += ggxVndfPdfHalf(v, h, alpha);
                }
                const double w = (2.0 * kPi / nphi) * s * t / (1.0 + t * t) * (k == 0 || k == n ? 1.0 : (k % 2 ? 4.0 : 2.0));
                sum += ring * w;
                pdfSum += pdfRing * w;
            }
            EXPECT_NEAR(sum * hx / 3.0, 1.0, 2e-4) << "alpha " << alpha << " theta_v " << deg;
            EXPECT_NEAR(pdfSum * hx / 3.0, 1.0, 2e-4) << "VNDF pdf, alpha " << alpha << " theta_v " << deg;
        }
}

TEST(Sampling, GgxFiniteAtTinyAlphaAndGrazing) {
    const dvec3 grazing = glm::normalize(dvec3(std::sqrt(1.0 - 1e-6), 0, 1e-3));
    EXPECT_EQ(ggxD({0.1, 0.2, 0.9}, 0.0), ggxD({0.1, 0.2, 0.9}, kMinGgxAlpha));  // alpha clamped
    EXPECT_EQ(ggxD({0.1, 0.2, 0.9}, -1.0), ggxD({0.1, 0.2, 0.9}, kMinGgxAlpha));
    for (double alpha : {kMinGgxAlpha, 1e-4, 1.0})
        for (const dvec3& v : {grazing, dvec3(0, 0, 1), viewAt(60)}) {
            EXPECT_TRUE(std::isfinite(ggxLambda(v, alpha)));
            EXPECT_GT(ggxG1(v, alpha), 0.0);
            Pcg32 rng(17);
            for (int k = 0; k < 200; ++k) {
                const dvec2 u = k == 0 ? dvec2(0, 0) : k == 1 ? dvec2(0.9999999, 0.9999999) : nextPoint(rng);
                for (bool visible : {false, true}) {
                    const dvec3 h = visible ? sampleGgxVndf(v, u, alpha) : sampleGgxNdf(u, alpha);
                    ASSERT_TRUE(std::isfinite(h.x) && std::isfinite(h.y) && std::isfinite(h.z));
                    EXPECT_NEAR(glm::length(h), 1.0, 1e-12);
                    EXPECT_GE(h.z, 0.0);
                    const double ph = visible ? ggxVndfPdfHalf(v, h, alpha) : ggxNdfPdfHalf(h, alpha);
                    EXPECT_TRUE(std::isfinite(ph));
                    const dvec3 l = reflectDir(v, h);
                    const double pl = visible ? ggxVndfPdf(v, l, alpha) : ggxNdfPdf(v, l, alpha);
                    EXPECT_TRUE(std::isfinite(pl) && pl >= 0.0);
                    if (alpha == kMinGgxAlpha && k > 1) {
                        // a near mirror: l within ~4 alpha of the mirror direction
                        EXPECT_LT(glm::length(l - reflectDir(v, {0, 0, 1})), 1e-4);
                        if (l.z > 0) {
                            EXPECT_GT(pl, 0.0);
                        }
                    }
                }
            }
        }
}

// ================================================================== GGX samplers
TEST(Sampling, GgxNdfChiSquare) {
    for (double alpha : {0.05, 0.3, 1.0}) {
        char name[64];
        std::snprintf(name, sizeof name, "ggx ndf half alpha=%g", alpha);
        expectFit(name, fitDirections(name, [alpha](const dvec2& u) { return sampleGgxNdf(u, alpha); },
                                      [alpha](const dvec3& h) { return ggxNdfPdfHalf(h, alpha); },
                                      PolarGrid({0, 0, 1}, 0.5 * alpha), false));
    }
}

// Reflected directions: chi-square in a grid around the mirror direction,
// the directions below the horizon as their own bin; the density's integral
// over the upper hemisphere is 1 minus the below-horizon mass, which must
// agree with the sampled fraction.
TEST(Sampling, GgxReflectedChiSquare) {
    struct Case {
        double alpha, deg;
        bool visible;
    };
    std::vector<Case> cases;
    for (double alpha : {0.1, 0.5, 1.0})
        for (double deg : {0.0, 45.0, 85.0}) cases.push_back({alpha, deg, true});
    cases.push_back({0.3, 45.0, false});
    cases.push_back({0.5, 85.0, false});
    for (const Case& c : cases) {
        const dvec3 v = viewAt(c.deg);
        const double alpha = c.alpha;
        const bool vis = c.visible;
        auto sample = [&](const dvec2& u) {
            return reflectDir(v, vis ? sampleGgxVndf(v, u, alpha) : sampleGgxNdf(u, alpha));
        };
        auto pdf = [&](const dvec3& l) { return vis ? ggxVndfPdf(v, l, alpha) : ggxNdfPdf(v, l, alpha); };
        const dvec3 mirror = reflectDir(v, {0, 0, 1});
        char name[64];
        std::snprintf(name, sizeof name, "ggx %s refl a=%g v=%g", vis ? "vndf" : "ndf", alpha, c.deg);
        double below = 0.0;
        expectFit(name, fitDirections(name, sample, pdf, PolarGrid(mirror, alpha), true, &below));
        const double mass = integrateSphere(PolarGrid(mirror, alpha, 64, 64), pdf);
        const double se = std::sqrt(std::max(below * (1.0 - below), 1e-12) / kChiSamples);
        std::printf("[ below    ] %-34s sampled %.5f, 1 - integral %.5f\n", name, below, 1.0 - mass);
        EXPECT_LE(mass, 1.0 + 1e-4) << name;
        EXPECT_NEAR(1.0 - mass, below, 4.0 * se + 2e-4) << name;
    }
}

// ================================================================== environment
TEST(Sampling, EnvHotTexel) {
    // one texel of the top row (a polar wedge, strongly varying Jacobian)
    Image img(16, 8, 3, 0.0f);
    float* p = img.at(5, 0);
    p[0] = p[1] = p[2] = 100.0f;
    const EnvDistribution d = buildOrDie(img, Layout::latlong);
    EXPECT_EQ(d.texelProbability(5, 0), 1.0);
    EXPECT_EQ(d.texelProbability(4, 0), 0.0);
    EXPECT_EQ(d.texelProbability(5, 1), 0.0);
    checkEnvironment("hot latlong texel", img, Layout::latlong, 8);
    // a hot texel on the rim of a mirror ball: uniform over its in-disc part
    Image ball(12, 12, 4, 0.0f);
    for (int c = 0; c < 4; ++c) ball.at(1, 2)[c] = 1.0f;
    LayoutMap bm(Layout::sphere, 12, 12);
    ASSERT_GT(bm.texelSolidAngle(1, 2), 0.0);
    dvec3 corner;
    ASSERT_FALSE(bm.toDirection(1.0 / 12, 2.0 / 12, corner));  // the texel does straddle the rim
    ASSERT_TRUE(bm.toDirection(2.0 / 12, 3.0 / 12, corner));
    checkEnvironment("hot sphere rim texel", ball, Layout::sphere, 8);
}

TEST(Sampling, EnvConstant) {
    Image img(16, 8, 3, 1.0f);
    const EnvDistribution d = buildOrDie(img, Layout::latlong);
    LayoutMap m(Layout::latlong, 16, 8);
    for (int j = 0; j < 8; ++j) EXPECT_NEAR(d.texelProbability(3, j), m.texelSolidAngle(3, j) / (4.0 * kPi), 1e-15);
    // uniform in (u, v) inside a texel: pdf * jacobian / (W H) is the texel probability
    Pcg32 rng(8);
    for (int k = 0; k < 100; ++k) {
        const EnvDistribution::Sample s = d.sample(nextPoint(rng));
        const dvec2 uv = m.toUv(s.w);
        EXPECT_NEAR(s.pdf * m.jacobian(uv.x, uv.y) / (16 * 8), d.texelProbability(s.i, s.j), 1e-12);
    }
    EXPECT_NEAR(d.totalWeight(), 4.0 * kPi, 1e-12);
    checkEnvironment("constant latlong", img, Layout::latlong);
}

TEST(Sampling, EnvSmallMaps) {
    // The 3x2 map of Mitsuba's test cannot be held by any ibl layout (latlong
    // and paraboloid need W = 2H, cube layouts square faces, the rest square
    // images): build rejects it. The smallest valid maps stand in: a 4x2
    // latlong (two texels per pole) and a 6x1 hstrip cube (one texel a face).
    for (Layout l : kAllLayouts) {
        auto d = EnvDistribution::build(randomImage(l, 3, 2, 1), l);
        ASSERT_FALSE(d.ok()) << layoutName(l);
        EXPECT_EQ(d.error().message.find('\n'), std::string::npos);
        EXPECT_NE(d.error().message.find("3x2"), std::string::npos) << d.error().message;
    }
    checkEnvironment("latlong 4x2", randomImage(Layout::latlong, 4, 2, 2), Layout::latlong, 8);
    checkEnvironment("hstrip 6x1", randomImage(Layout::hstrip, 6, 1, 3), Layout::hstrip, 8);
}

TEST(Sampling, EnvLayouts) {
    struct Case {
        Layout l;
        int W, H;
    };
    const Case cases[] = {{Layout::latlong, 16, 8},  {Layout::vstrip, 3, 18},  {Layout::hcross, 12, 9},
                          {Layout::sphere, 12, 12},  {Layout::angular, 10, 10}, {Layout::octahedral, 8, 8},
                          {Layout::paraboloid, 16, 8}};
    for (const Case& c : cases) {
        const Image img = randomImage(c.l, c.W, c.H, 40 + static_cast<int>(c.l));
        checkEnvironment(layoutName(c.l), img, c.l);
        // the density integrates to 1 over the sphere (a layout-blind
        // quadrature: 512 x 1024 midpoints; texel edges cut cells, so the
        // rule is good to ~1e-3 here)
        const double total = integrateEnvPdf(buildOrDie(img, c.l), 512, 1024);
        std::printf("[ env pdf  ] %-12s integral %.6f\n", layoutName(c.l), total);
        EXPECT_NEAR(total, 1.0, 3e-3) << layoutName(c.l);
        // texel probabilities sum to 1 and follow Y(|rgb|) * Omega
        const EnvDistribution d = buildOrDie(img, c.l);
        LayoutMap m(c.l, c.W, c.H);
        double sum = 0.0;
        for (int j = 0; j < c.H; ++j)
            for (int i = 0; i < c.W; ++i) {
                sum += d.texelProbability(i, j);
                const float* p = img.at(i, j);
                const double want =
                    (0.2126 * p[0] + 0.7152 * p[1] + 0.0722 * p[2]) * m.texelSolidAngle(i, j) / d.totalWeight();
                EXPECT_NEAR(d.texelProbability(i, j), want, 1e-12 + 1e-9 * want) << i << "," << j;
            }
        EXPECT_NEAR(sum, 1.0, 1e-12);
    }
}

TEST(Sampling, EnvBadValuesAndZeroProbe) {
    // NaN and Inf texels weigh 0; a negative texel weighs its |value|
    Image img(8, 4, 3, 0.0f);
    img.at(1, 1)[0] = std::numeric_limits<float>::quiet_NaN();
    img.at(2, 1)[1] = std::numeric_limits<float>::infinity();
    for (int c = 0; c < 3; ++c) {
        img.at(3, 1)[c] = -2.0f;
        img.at(4, 1)[c] = 1.0f;
    }
    const EnvDistribution d = buildOrDie(img, Layout::latlong);
    EXPECT_EQ(d.texelProbability(1, 1), 0.0);
    EXPECT_EQ(d.texelProbability(2, 1), 0.0);
    EXPECT_NEAR(d.texelProbability(3, 1), 2.0 / 3.0, 1e-14);
    EXPECT_NEAR(d.texelProbability(4, 1), 1.0 / 3.0, 1e-14);
    EXPECT_TRUE(std::isfinite(d.totalWeight()));
    // never a zero-probability texel, even at the ends of [0, 1) and beyond
    const double ends[] = {0.0, 1e-300, 0.5, 1.0 - 1e-16, 0x1.fffffffffffffp-1, 1.0, -0.5, 2.0,
                           std::numeric_limits<double>::quiet_NaN()};
    for (double a : ends)
        for (double b : ends) {
            const EnvDistribution::Sample s = d.sample({a, b});
            EXPECT_GT(d.texelProbability(s.i, s.j), 0.0) << a << " " << b;
            EXPECT_TRUE(std::isfinite(s.pdf) && s.pdf > 0.0) << a << " " << b;
            EXPECT_NEAR(glm::length(s.w), 1.0, 1e-12);
        }
    EXPECT_EQ(d.pdf({0.0, 0.0, std::numeric_limits<double>::quiet_NaN()}), 0.0);

    // a zero probe: uniform in (u, v) over the texels with data (hcross: not the empty cells)
    const int N = 2;
    Image zero(4 * N, 3 * N, 4, 0.0f);
    const EnvDistribution z = buildOrDie(zero, Layout::hcross);
    EXPECT_EQ(z.totalWeight(), 0.0);
    LayoutMap m(Layout::hcross, 4 * N, 3 * N);
    for (int j = 0; j < 3 * N; ++j)
        for (int i = 0; i < 4 * N; ++i)
            EXPECT_NEAR(z.texelProbability(i, j), m.texelValid(i, j) ? 1.0 / (6 * N * N) : 0.0, 1e-15);
    Pcg32 rng(4);
    for (int k = 0; k < 1000; ++k) {
        const EnvDistribution::Sample s = z.sample(nextPoint(rng));
        ASSERT_TRUE(m.texelValid(s.i, s.j));
        EXPECT_NEAR(s.pdf / z.pdf(s.w), 1.0, 1e-9);
    }
}

TEST(Sampling, EnvBuildErrors) {
    auto empty = EnvDistribution::build(Image(), Layout::latlong);
    ASSERT_FALSE(empty.ok());
    EXPECT_NE(empty.error().message.find("empty"), std::string::npos) << empty.error().message;
    Image two(8, 4, 3, 1.0f);
    two.channels = 2;
    two.pixels.resize(8 * 4 * 2);
    auto ch = EnvDistribution::build(two, Layout::latlong);
    ASSERT_FALSE(ch.ok());
    EXPECT_NE(ch.error().message.find("channel"), std::string::npos) << ch.error().message;
    auto square = EnvDistribution::build(Image(8, 8, 3, 1.0f), Layout::latlong);
    ASSERT_FALSE(square.ok());
    EXPECT_NE(square.error().message.find("8x8"), std::string::npos) << square.error().message;
    for (const auto* r : {&empty, &ch, &square}) EXPECT_EQ(r->error().message.find('\n'), std::string::npos);
}
