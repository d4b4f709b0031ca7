// The exact box average of a piecewise-constant source (area_reference.h)
// against oracles of its own: the texel solid angles of LayoutMap (the
// closed forms of CONVENTIONS.md), a dense nearest-texel midpoint rule
// through the layouts' public maps, constants, and rotations that are
// texel permutations.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "area_reference.h"
#include "ibl/layout.h"
#include "ibl/orient.h"
#include "test_util.h"

namespace ibl {
namespace {

using detail::exactBoxTexelAreas;
using detail::exactBoxTexelAverage;
using detail::makeAreaVisitor;
using test::randomTexels;

// Sum of the visited areas of output texel (i, j) (and how many texels).
double overlapSum(Layout from, int sw, int sh, Layout to, int w, int h, const dmat3& m, int i, int j,
                  int* visited = nullptr) {
    double sum = 0;
    int n = 0;
    auto add = [&](int x, int y, double sr) {
        EXPECT_TRUE(x >= 0 && x < sw && y >= 0 && y < sh) << x << " " << y;
        sum += sr;
        ++n;
    };
    EXPECT_TRUE(exactBoxTexelAreas(from, sw, sh, to, w, h, m, i, j, makeAreaVisitor(add)));
    if (visited) *visited = n;
    return sum;
}

struct Texel {
    const char* what;
    int i, j;
};

// Texel (fi, fj) of face f in a vstrip of face size N.
Texel faceTexel(const char* what, int f, int fi, int fj, int N) { return {what, fi, f * N + fj}; }

// The texels of (a): a face centre, a face corner, the latlong seam (the
// -Z face's middle column: the seam is its a = 0 line) and the poles (the
// +Y and -Y face centres: inside a texel for odd N, on a corner for even N).
std::vector<Texel> hardTexels(int N) {
    return {faceTexel("+Z centre", 4, N / 2, N / 2, N), faceTexel("+X corner", 0, 0, 0, N),
            faceTexel("+Z corner", 4, N - 1, N - 1, N), faceTexel("-Z seam", 5, N / 2, N / 2, N),
            faceTexel("-Z seam, left", 5, N / 2 - 1, N / 4, N), faceTexel("+Y pole", 2, N / 2, N / 2, N),
            faceTexel("+Y pole, corner", 2, N / 2 - 1, N / 2 - 1, N), faceTexel("-Y pole", 3, N / 2, N / 2, N),
            faceTexel("-Y pole, corner", 3, N / 2 - 1, N / 2, N)};
}

const dmat3 kIdentity(1.0);
// A rotation with no symmetry of the grids (e)
const dmat3 kTilted = rotationYawPitchRollDeg(17.0, 31.0, 5.0);

// (a) The overlaps of an output texel sum to its solid angle (the closed
// form of CONVENTIONS.md via LayoutMap::texelSolidAngle), 1e-12 relative:
// rounding is ~1e-16 sr per clipped edge and an output texel of these sizes
// is >= 4e-4 sr, so 1e-12 leaves a margin of ~1e3 and still catches a
// formula off by 1e-9.
TEST(AreaReference, OverlapsSumToTheOutputTexel) {
    for (int N : {15, 16}) {
        const LayoutMap out(Layout::vstrip, N, 6 * N);
        for (const dmat3* m : {&kIdentity, &kTilted})
            for (const Texel& t : hardTexels(N)) {
                const double want = out.texelSolidAngle(t.i, t.j);
                int n = 0;
                const double ll = overlapSum(Layout::latlong, 1024, 512, Layout::vstrip, N, 6 * N, *m, t.i, t.j, &n);
                EXPECT_NEAR(ll / want, 1.0, 1e-12) << "latlong, N " << N << " " << t.what << (m == &kTilted ? " tilted" : "");
                EXPECT_GT(n, 4) << t.what;
                const double cube = overlapSum(Layout::vstrip, 37, 6 * 37, Layout::vstrip, N, 6 * N, *m, t.i, t.j);
                EXPECT_NEAR(cube / want, 1.0, 1e-12) << "cube, N " << N << " " << t.what << (m == &kTilted ? " tilted" : "");
            }
    }
    // every texel of a small cross (empty cells visit nothing), tilted: the
    // whole sphere
    const int N = 5;
    const LayoutMap out(Layout::hcross, 4 * N, 3 * N);
    double total = 0;
    for (int j = 0; j < 3 * N; ++j)
        for (int i = 0; i < 4 * N; ++i) {
            int n = 0;
            const double s = overlapSum(Layout::latlong, 64, 32, Layout::hcross, 4 * N, 3 * N, kTilted, i, j, &n);
            if (out.texelSolidAngle(i, j) == 0) {
                EXPECT_EQ(n, 0) << i << " " << j;
                continue;
            }
            EXPECT_NEAR(s / out.texelSolidAngle(i, j), 1.0, 1e-12) << i << " " << j;
            total += s;
        }
    EXPECT_NEAR(total / (4 * test::kPi), 1.0, 1e-13);
}

// (b) The overlaps of a source texel over every output texel sum to the
// source texel's own solid angle (every texel of the source: the pole rows,
// the seam columns, face edges and corners), to 1e-12 of max(its solid
// angle, 1e-3 sr): the rounding is absolute, ~1e-16 sr per overlap (its
// terms are O(1) longitudes and arcsines, differenced), so a 128 x 64
// latlong's polar texels (5.9e-5 sr) sum to within ~4e-16 sr, 7e-12 of
// themselves; a formula off by 1e-9 of an area is still 1e3 x over.
TEST(AreaReference, OverlapsSumToTheSourceTexel) {
    struct Case {
        Layout from;
        int sw, sh;
        Layout to;
        int N;
        const dmat3* m;
    };
    const Case cases[] = {{Layout::latlong, 128, 64, Layout::vstrip, 12, &kIdentity},
                          {Layout::latlong, 128, 64, Layout::vcross, 11, &kTilted},
                          {Layout::hcross, 36, 27, Layout::vstrip, 12, &kIdentity},
                          {Layout::vstrip, 9, 54, Layout::hstrip, 10, &kTilted}};
    for (const Case& c : cases) {
        const auto size = layoutImageSize(c.to, c.N).value();
        std::vector<double> got(std::size_t(c.sw) * c.sh, 0.0);
        auto add = [&](int x, int y, double sr) { got[std::size_t(y) * c.sw + x] += sr; };
        for (int j = 0; j < size.height; ++j)
            for (int i = 0; i < size.width; ++i)
                ASSERT_TRUE(exactBoxTexelAreas(c.from, c.sw, c.sh, c.to, size.width, size.height, *c.m, i, j,
                                               makeAreaVisitor(add)));
        const LayoutMap src(c.from, c.sw, c.sh);
        double worst = 0;
        int checked = 0;
        for (int y = 0; y < c.sh; ++y)
            for (int x = 0; x < c.sw; ++x) {
                const double want = src.texelSolidAngle(x, y);
                if (want == 0) {
                    EXPECT_EQ(got[std::size_t(y) * c.sw + x], 0.0);  // a cross's empty cell
                    continue;
                }
                worst = std::max(worst, std::fabs(got[std::size_t(y) * c.sw + x] - want) / std::max(want, 1e-3));
                ++checked;
            }
        EXPECT_LT(worst, 1e-12) << layoutName(c.from) << " -> " << layoutName(c.to) << " " << c.N;
        const int face = c.from == Layout::latlong ? 0 : cubeFaceSize(c.from, c.sw, c.sh);
        EXPECT_EQ(checked, c.from == Layout::latlong ? c.sw * c.sh : 6 * face * face);
        std::printf("%s %dx%d -> %s %d: max |sum - solid angle| / max(solid angle, 1e-3) = %.2g\n",
                    layoutName(c.from), c.sw, c.sh, layoutName(c.to), c.N, worst);
    }
}

// The average over output texel (i, j) of the nearest source texel's
// channel 0, by n x n stratified sub-samples (one at a random point of each
// cell of the texel's (u, v) square, weighted by the output Jacobian there),
// through the public LayoutMap maps only; lines = the distinct source
// columns plus rows the sub-samples met.
double denseNearestAverage(const Image& src, const LayoutMap& in, const LayoutMap& out, const dmat3& fileFromWorld,
                           int i, int j, int n, int& lines) {
    std::mt19937_64 rng(11);
    std::uniform_real_distribution<double> jitter(0.0, 1.0);
    std::vector<char> xs(src.width, 0), ys(src.height, 0);
    double num = 0, den = 0;
    for (int b = 0; b < n; ++b)
        for (int a = 0; a < n; ++a) {
            const double u = (i + (a + jitter(rng)) / n) / out.width(), v = (j + (b + jitter(rng)) / n) / out.height();
            dvec3 w;
            if (!out.toDirection(u, v, w)) continue;
            const dvec2 uv = in.toUv(fileFromWorld * glm::normalize(w));
            const int x = std::clamp(static_cast<int>(uv.x * src.width), 0, src.width - 1);
            const int y = std::clamp(static_cast<int>(uv.y * src.height), 0, src.height - 1);
            xs[x] = ys[y] = 1;
            const double jw = out.jacobian(u, v);
            num += jw * src.at(x, y)[0];
            den += jw;
        }
    lines = 0;
    for (char c : xs) lines += c;
    for (char c : ys) lines += c;
    return num / den;
}

// (c) Against that dense average (n = 2000). Only the sub-samples of cells
// a source texel edge cuts can be wrong: each is a Bernoulli draw of the
// side, variance <= 1/4 times the contrast (<= 1 here) squared, and a
// source line crosses at most ~2n cells; so the dense average's error has
// sigma <= 0.5 sqrt(2 n lines) / n^2 of the texel (the Jacobian's spread
// within a cell is O(1/n) and averages out). Tolerance 6 sigma.
TEST(AreaReference, MatchesADenseNearestTexelAverage) {
    const int n = 2000;
    struct Case {
        const char* what;
        Layout from;
        int sw, sh;
        int N, i, j;
        const dmat3* m;
    };
    const int N = 15;
    const Case cases[] = {
        {"latlong, +Z face", Layout::latlong, 1024, 512, N, 3, 4 * N + 5, &kIdentity},
        {"latlong, +Y pole (inside)", Layout::latlong, 1024, 512, N, 7, 2 * N + 7, &kIdentity},
        {"latlong, -Z seam, tilted", Layout::latlong, 1024, 512, N, 7, 5 * N + 2, &kTilted},
        {"cube 37, +X corner, tilted", Layout::vstrip, 37, 6 * 37, N, 0, 0, &kTilted},
    };
    for (const Case& c : cases) {
        const Image src = randomTexels(c.from, c.sw, c.sh, 7);
        double exact[3];
        ASSERT_TRUE(exactBoxTexelAverage(src, c.from, Layout::vstrip, N, 6 * N, *c.m, c.i, c.j, exact));
        const LayoutMap out(Layout::vstrip, N, 6 * N), in(c.from, c.sw, c.sh);
        int lines = 0;
        const double dense = denseNearestAverage(src, in, out, glm::transpose(*c.m), c.i, c.j, n, lines);
        const double tol = 6.0 * 0.5 * std::sqrt(2.0 * n * lines) / (double(n) * n);
        std::printf("%s: exact %.9f dense %.9f (%d source lines, tolerance %.2g)\n", c.what, exact[0], dense, lines,
                    tol);
        EXPECT_NEAR(exact[0], dense, tol) << c.what;
        EXPECT_GT(lines, 4) << c.what;
    }
}

// The face-plane rectangle of a cube texel through the public maps (its
// centre's face; the corners' face-plane coordinates, inset by 1e-9 texel).
struct FaceRect {
    int face;
    double a0, a1, b0, b1;
};
FaceRect faceRectOf(const LayoutMap& m, int x, int y) {
    dvec3 w;
    EXPECT_TRUE(m.texelDirection(x, y, w));
    double a, b;
    FaceRect r{cubeDirectionToFace(w, a, b), 1, -1, 1, -1};
    for (int k = 0; k < 4; ++k) {
        const double e = 1e-9, u = (x + ((k & 1) ? 1 - e : e)) / m.width(), v = (y + ((k & 2) ? 1 - e : e)) / m.height();
        EXPECT_TRUE(m.toDirection(u, v, w));
        EXPECT_EQ(cubeDirectionToFace(w, a, b), r.face);
        r.a0 = std::min(r.a0, a), r.a1 = std::max(r.a1, a), r.b0 = std::min(r.b0, b), r.b1 = std::max(r.b1, b);
    }
    // snap the inset corners onto the grid lines 2k / N - 1
    const int N = m.width() / layoutInfo(m.layout()).aspectWidth;
    for (double* c : {&r.a0, &r.a1, &r.b0, &r.b1}) *c = 2.0 * std::round((*c + 1.0) * 0.5 * N) / N - 1.0;
    return r;
}

// Solid angle of [x0,x1] x [y0,y1] on a face plane (CONVENTIONS.md, cube).
double faceRectSr(double x0, double y0, double x1, double y1) {
    auto A = [](double x, double y) { return std::atan2(x * y, std::sqrt(x * x + y * y + 1.0)); };
    return A(x0, y0) - A(x0, y1) - A(x1, y0) + A(x1, y1);
}

// (c, exact) Cube to cube without rotation: every overlap is a rectangle of
// one face plane, its solid angle CONVENTIONS.md's closed form. 1e-14 of the
// output texel (both are a few O(1) atan2 terms differenced).
TEST(AreaReference, CubeOverlapsAreFaceRectangles) {
    for (Layout to : {Layout::vstrip, Layout::hcross})
        for (int N : {5, 8}) {
            const Layout from = Layout::vcross;
            const int Ns = 12;
            const auto os = layoutImageSize(to, N).value(), ss = layoutImageSize(from, Ns).value();
            const LayoutMap out(to, os.width, os.height), in(from, ss.width, ss.height);
            double worst = 0;
            for (int j = 0; j < os.height; ++j)
                for (int i = 0; i < os.width; ++i) {
                    if (out.texelSolidAngle(i, j) == 0) continue;
                    const FaceRect t = faceRectOf(out, i, j);
                    auto check = [&](int x, int y, double sr) {
                        const FaceRect s = faceRectOf(in, x, y);
                        double want = 0;
                        const double a0 = std::max(t.a0, s.a0), a1 = std::min(t.a1, s.a1);
                        const double b0 = std::max(t.b0, s.b0), b1 = std::min(t.b1, s.b1);
                        if (s.face == t.face && a1 > a0 && b1 > b0) want = faceRectSr(a0, b0, a1, b1);
                        worst = std::max(worst, std::fabs(sr - want) / out.texelSolidAngle(i, j));
                    };
                    ASSERT_TRUE(exactBoxTexelAreas(from, ss.width, ss.height, to, os.width, os.height, kIdentity, i,
                                                   j, makeAreaVisitor(check)));
                }
            EXPECT_LT(worst, 1e-14) << layoutName(to) << " " << N;
            std::printf("vcross 12 -> %s %d: max |area - face rectangle| / texel = %.2g\n", layoutName(to), N, worst);
        }
}

// |s n T| for latlong texel (x, y) of a W x H latlong and the cube texel
// T = {w : n_k . w >= 0, k < 4} (inward normals and corners in the source's
// frame), by Gauss-Legendre in longitude over the column with the exact
// colatitude interval of T on each meridian: a plane n gives
// n.y cos(theta) + g sin(theta) >= 0, g = n.x sin(phi) + n.z cos(phi), i.e.
// theta in [max(0, -gamma), min(pi, pi - gamma)], gamma = atan2(n.y, g).
// The integrand cos(max(lo, theta0)) - cos(min(hi, theta1)) is smooth
// between the corners' longitudes and the longitudes where a plane's bound
// crosses theta0 or theta1 (g = -n.y cot(theta_c)); 20 nodes on each of 4
// parts of every piece between them.
double meridianQuadrature(const dvec3 n[4], const dvec3 corner[4], int W, int H, int x, int y) {
    static std::vector<double> gx, gw;
    if (gx.empty()) test::gaussLegendre(20, gx, gw);
    const double la = test::kPi * (1.0 - 2.0 * (x + 1) / W), lb = test::kPi * (1.0 - 2.0 * x / W);
    const double t0 = test::kPi * y / H, t1 = test::kPi * (y + 1) / H;
    std::vector<double> cuts = {la, lb};
    auto addCut = [&](double phi) {
        phi = la + std::remainder(phi - la - test::kPi, 2 * test::kPi) + test::kPi;  // into [la, la + 2 pi)
        if (phi > la && phi < lb) cuts.push_back(phi);
    };
    for (int k = 0; k < 4; ++k) {
        addCut(std::atan2(corner[k].x, corner[k].z));
        const double rho = std::hypot(n[k].x, n[k].z), phig = std::atan2(n[k].x, n[k].z);
        for (double tc : {t0, t1}) {
            if (tc <= 0 || tc >= test::kPi || rho == 0) continue;
            const double c = -n[k].y * std::cos(tc) / std::sin(tc) / rho;
            if (std::fabs(c) > 1) continue;
            addCut(phig + std::acos(c));
            addCut(phig - std::acos(c));
        }
    }
    std::sort(cuts.begin(), cuts.end());
    auto f = [&](double phi) {
        double lo = 0, hi = test::kPi;
        for (int k = 0; k < 4; ++k) {
            const double g = n[k].x * std::sin(phi) + n[k].z * std::cos(phi), gamma = std::atan2(n[k].y, g);
            lo = std::max(lo, -gamma), hi = std::min(hi, test::kPi - gamma);
        }
        const double L = std::max(lo, t0), U = std::min(hi, t1);
        return U > L ? 2.0 * std::sin(0.5 * (L + U)) * std::sin(0.5 * (U - L)) : 0.0;
    };
    double sum = 0;
    for (std::size_t k = 0; k + 1 < cuts.size(); ++k)
        for (int part = 0; part < 4; ++part) {
            const double p0 = cuts[k] + (cuts[k + 1] - cuts[k]) * part / 4, p1 = cuts[k] + (cuts[k + 1] - cuts[k]) * (part + 1) / 4;
            const double h = 0.5 * (p1 - p0), m = 0.5 * (p1 + p0);
            for (std::size_t q = 0; q < gx.size(); ++q) sum += h * gw[q] * f(m + h * gx[q]);
        }
    return sum;
}

// (c, exact) Latlong to cube: every overlap the exact code visits against
// the per-meridian quadrature above, at the hard texels, with and without a
// rotation, to 1e-12 of the output texel (the quadrature is exact to ~1e-15
// on its smooth pieces); and the visited overlaps leave nothing out (their
// quadratures sum to the texel's solid angle).
TEST(AreaReference, LatlongOverlapsMatchAPerMeridianQuadrature) {
    // CONVENTIONS.md's face table: axis, right, down
    const dvec3 table[6][3] = {{{1, 0, 0}, {0, 0, 1}, {0, -1, 0}},  {{-1, 0, 0}, {0, 0, -1}, {0, -1, 0}},
                               {{0, 1, 0}, {1, 0, 0}, {0, 0, -1}},  {{0, -1, 0}, {1, 0, 0}, {0, 0, 1}},
                               {{0, 0, 1}, {-1, 0, 0}, {0, -1, 0}}, {{0, 0, -1}, {1, 0, 0}, {0, -1, 0}}};
    const int W = 1024, H = 512;
    double worstAll = 0;
    for (int N : {15, 16})
        for (const dmat3* m : {&kIdentity, &kTilted})
            for (const Texel& t : hardTexels(N)) {
                const LayoutMap out(Layout::vstrip, N, 6 * N);
                const int f = t.j / N, fi = t.i, fj = t.j - f * N;
                const dvec3 &X = table[f][0], &R = table[f][1], &D = table[f][2];
                const double a0 = 2.0 * fi / N - 1, a1 = 2.0 * (fi + 1) / N - 1;
                const double b0 = 2.0 * fj / N - 1, b1 = 2.0 * (fj + 1) / N - 1;
                const dmat3 back = glm::transpose(*m);
                const dvec3 n[4] = {back * (R - a0 * X), back * (a1 * X - R), back * (D - b0 * X), back * (b1 * X - D)};
                const dvec3 corner[4] = {back * (X + a0 * R + b0 * D), back * (X + a1 * R + b0 * D),
                                         back * (X + a1 * R + b1 * D), back * (X + a0 * R + b1 * D)};
                const double sr = out.texelSolidAngle(t.i, t.j);
                double worst = 0, quadSum = 0;
                auto check = [&](int x, int y, double area) {
                    const double q = meridianQuadrature(n, corner, W, H, x, y);
                    quadSum += q;
                    worst = std::max(worst, std::fabs(area - q) / sr);
                };
                ASSERT_TRUE(exactBoxTexelAreas(Layout::latlong, W, H, Layout::vstrip, N, 6 * N, *m, t.i, t.j,
                                               makeAreaVisitor(check)));
                const char* tilt = m == &kTilted ? " tilted" : "";
                EXPECT_LT(worst, 1e-12) << "N " << N << " " << t.what << tilt;
                EXPECT_NEAR(quadSum / sr, 1.0, 1e-12) << "N " << N << " " << t.what << tilt;
                worstAll = std::max(worstAll, worst);
            }
    std::printf("latlong 1024 x 512 -> vstrip 15, 16: max |area - quadrature| / texel = %.2g\n", worstAll);
}

// (d) A constant source gives the constant (1e-12: the average's weights
// are the areas themselves), on every texel; an empty cross texel gives 0.
TEST(AreaReference, ConstantIsExact) {
    const float value[3] = {0.25f, 3.0f, 1e4f};
    for (Layout from : {Layout::latlong, Layout::vcross}) {
        const auto ssize = layoutImageSize(from, from == Layout::latlong ? 200 : 13).value();
        Image src(ssize.width, ssize.height, 3);
        for (std::size_t k = 0; k < src.pixelCount(); ++k) std::copy_n(value, 3, src.pixels.data() + 3 * k);
        for (const dmat3* m : {&kIdentity, &kTilted}) {
            const int N = 7;
            const LayoutMap out(Layout::hcross, 4 * N, 3 * N);
            double worst = 0;
            for (int j = 0; j < 3 * N; ++j)
                for (int i = 0; i < 4 * N; ++i) {
                    double rgb[3] = {-1, -1, -1};
                    ASSERT_TRUE(exactBoxTexelAverage(src, from, Layout::hcross, 4 * N, 3 * N, *m, i, j, rgb));
                    for (int c = 0; c < 3; ++c) {
                        if (out.texelSolidAngle(i, j) == 0) EXPECT_EQ(rgb[c], 0.0);
                        else worst = std::max(worst, std::fabs(rgb[c] / value[c] - 1.0));
                    }
                }
            EXPECT_LT(worst, 1e-12) << layoutName(from);
        }
    }
}

// (e) Rotations that are texel permutations of a latlong: a yaw of 90
// degrees is a shift by W / 4 columns (orient.h: the image shifts left),
// a mirror in x reverses the columns. The rotated geometry is clipped
// along other planes than the shifted source's, so agreement to 1e-12
// tests the frame change.
TEST(AreaReference, RotationsThatPermuteTexels) {
    const int W = 256, H = 128, N = 16;
    const Image src = randomTexels(Layout::latlong, W, H, 3);
    Image shifted(W, H, 3), mirrored(W, H, 3);
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            std::copy_n(src.at((x + W / 4) % W, y), 3, shifted.at(x, y));
            std::copy_n(src.at(W - 1 - x, y), 3, mirrored.at(x, y));
        }
    const dmat3 yaw = rotationYawPitchRollDeg(90.0, 0.0, 0.0);
    const dmat3 mirror = mirrorMatrix("x").value();
    double worst = 0;
    for (int j = 0; j < 6 * N; j += 3)
        for (int i = 0; i < N; ++i) {
            double a[3], b[3], c[3], d[3];
            ASSERT_TRUE(exactBoxTexelAverage(src, Layout::latlong, Layout::vstrip, N, 6 * N, yaw, i, j, a));
            ASSERT_TRUE(exactBoxTexelAverage(shifted, Layout::latlong, Layout::vstrip, N, 6 * N, kIdentity, i, j, b));
            ASSERT_TRUE(exactBoxTexelAverage(src, Layout::latlong, Layout::vstrip, N, 6 * N, mirror, i, j, c));
            ASSERT_TRUE(exactBoxTexelAverage(mirrored, Layout::latlong, Layout::vstrip, N, 6 * N, kIdentity, i, j, d));
            for (int k = 0; k < 3; ++k)
                worst = std::max({worst, std::fabs(a[k] - b[k]) / b[k], std::fabs(c[k] - d[k]) / d[k]});
        }
    EXPECT_LT(worst, 1e-12);
}

TEST(AreaReference, UnsupportedReturnsFalse) {
    const Image src = randomTexels(Layout::latlong, 64, 32, 1);
    double rgb[3] = {7, 7, 7};
    EXPECT_FALSE(exactBoxTexelAverage(src, Layout::latlong, Layout::latlong, 64, 32, kIdentity, 0, 0, rgb));
    EXPECT_FALSE(exactBoxTexelAverage(src, Layout::octahedral, Layout::vstrip, 8, 48, kIdentity, 0, 0, rgb));
    EXPECT_FALSE(exactBoxTexelAverage(src, Layout::latlong, Layout::vstrip, 8, 40, kIdentity, 0, 0, rgb));  // size
    dmat3 scaled(1.0);
    scaled[0][0] = 2.0;
    EXPECT_FALSE(exactBoxTexelAverage(src, Layout::latlong, Layout::vstrip, 8, 48, scaled, 0, 0, rgb));
    EXPECT_EQ(rgb[0], 7.0);
    EXPECT_TRUE(detail::exactBoxSupported(Layout::faces, Layout::vcross));
    EXPECT_FALSE(detail::exactBoxSupported(Layout::sphere, Layout::vstrip));
}

}  // namespace
}  // namespace ibl
