// Analytic probes (ibl/synth.h): the radiance functions, and their images
// with every texel holding the average of L over its solid angle.
//
// Texel average. For texel T with layout map (u, v) -> w and Jacobian
// J = dOmega / (du dv),
//     L_T = integral_T L(w(u,v)) J du dv / integral_T J du dv.
// Every quadrature below is normalised by its own sum of J-weights, so a
// constant is reproduced exactly whatever the rule.
//
// Smooth L (constant, linear, sh, the skies): 2 x 2 Gauss-Legendre in (u, v)
// per texel; the integrand L J is smooth inside a texel, so the error is
// O(h^4) in the texel size h (about 1e-8 relative on a 64-texel cube face).
//
// Hard edges (cap, sun, axes caps). Each texel gets a bounding cone: centre
// c (latlong: the texel centre; else the normalised mean of its samples),
// radius rho = 1.25 * the largest angle from c to its four corners and
// Gauss points (the farthest point of a small texel is a corner; the factor
// covers the curved edges of the distorted maps; in latlong rho is the same
// along a row). A cap of half-angle t around d with theta = angle(c, d)
//   - misses the texel when theta - rho > t, covers it when theta + rho < t:
//     the smooth rule plus the cap's constant is then exact;
//   - otherwise straddles it: the texel is resampled on an nu x nv midpoint
//     grid with n = clamp(8 extent / t, 8, 2048) along each of u and v
//     (extent = the texel's mean edge chord that way), so the cap is at
//     least ~8 sub-cells across even when it is much smaller than the texel
//     (the 0.27-degree sun in a 2.8-degree texel of a 32 cube gets ~170 x 170).
// Each sub-sample takes the cap's exact coverage of its sub-cell for a
// locally straight edge (capCoverage: the sub-cell's edge vectors from the
// bilinear interpolation of the texel's corner chords; a trapezoid CDF),
// with the edge moved to t' so that the curvature bias cancels; measured
// cap energies are within ~1e-4 for caps of 0.135 to 10 degrees.
// Texels cut by a disc rim (some fixed samples off the disc) are always
// resampled (16 x 16, more near a cap, at most 512 x 512) with an isotropic
// footprint; a rim sliver no sub-sample hits takes L at the nearest disc point.
//
// Checker cells are tested at nine points of the texel; a texel whose
// points fall in different cells is averaged on a 16 x 16 grid.
//
// Latlong is separable: its directions at the fixed sample positions come
// from per-column and per-row sine tables, so a 4096 x 2048 sunsky costs a
// few multiplications per Gauss point.
#include "ibl/synth.h"
#include "ibl/memory.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <iterator>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <tbb/blocked_range.h>
#include "parallel.h"
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "ibl/filter.h"
#include "ibl/sh.h"
#include "maps.h"

namespace ibl {
using detail::kPi;
using detail::kTwoPi;

namespace {

constexpr double kDeg = kPi / 180.0;
// 2-point Gauss-Legendre nodes on [0, 1] (weights 1/2 each).
constexpr double kGauss[2] = {0.5 - 0.5 * std::numbers::inv_sqrt3, 0.5 + 0.5 * std::numbers::inv_sqrt3};
// Texel corners are taken this fraction inside the texel, so that a corner
// on a cube cell border maps through its own face.
constexpr double kInset = 1e-7;
constexpr double kCorner[2] = {kInset, 1.0 - kInset};
constexpr double kConeSafety = 1.25;
constexpr int kMinCapSamples = 8, kMaxSamples = 2048, kCheckerSamples = 16, kRimSamples = 16, kMaxRimSamples = 512;
constexpr int kMaxUserSupersample = 1024;

dvec3 toVec(const Rgb& c) { return {c[0], c[1], c[2]}; }
double dot3(const dvec3& a, const dvec3& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
double length3(const dvec3& a) { return std::sqrt(dot3(a, a)); }
dvec3 cross3(const dvec3& a, const dvec3& b) {
    return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
// Angle between unit vectors from their chord, accurate for small angles
// (unlike acos) and cheaper than atan2.
double chordAngle(double chord) { return 2.0 * std::asin(std::min(1.0, 0.5 * chord)); }
double angleBetween(const dvec3& a, const dvec3& b) { return chordAngle(length3(a - b)); }


// ---- the radiance functions -------------------------------------------------

struct Cap {
    dvec3 centre;
    double halfAngle;  // radians
    dvec3 colour;
    bool additive;     // sun: added to the sky; others replace the background
};

// The extent of one sub-cell: its edge vectors on the sphere (chords along
// u and along v), or, where those are unknown, an isotropic angular size.
struct Footprint {
    dvec3 du{0.0}, dv{0.0};
    double iso = 0.0;
};

// P(X <= x) for X = U1 + U2, U1 uniform of width a, U2 of width b (a
// trapezoidal density): the exact fraction of a parallelogram cell with
// edge projections a, b that lies on the near side of a straight edge at
// signed distance x from the cell centre.
double trapezoidCdf(double x, double a, double b) {
    if (a < b) std::swap(a, b);
    double ax = std::fabs(x), half = 0.5 * (a + b);
    if (ax >= half) return x > 0 ? 1.0 : 0.0;
    double g = ax <= 0.5 * (a - b) ? ax / a : 0.5 - (half - ax) * (half - ax) / (2.0 * a * b);
    return x >= 0 ? 0.5 + g : 0.5 - g;
}

// Mean coverage of a sub-cell by a cap of half-angle t around d, for the
// sub-cell centre w. Across the sub-cell theta = angle(w, d) varies
// linearly, by A = |d.du_t| / sin(theta) along du and B = |d.dv_t| / sin(theta)
// along dv (from d(cos theta) = -sin(theta) d(theta) = d.dw; du_t, dv_t are
// the edge vectors' parts tangent to the sphere at w), so for a
// locally straight edge the covered fraction is trapezoidCdf(t - theta, A, B).
// The edge's curvature biases that by the kernel variance: a disc of radius
// r blurred radially by a kernel of variance s^2 has area pi (r^2 + s^2), so
// the edge is placed at t' = sqrt(t^2 - (A^2 + B^2) / 12), which keeps the
// cap's area to O(cell^3). Without the cell's edge vectors (iso) the cell
// is a square of that size cut at 45 degrees.
double capCoverage(const dvec3& w, const Cap& cap, const Footprint* fp) {
    if (cap.halfAngle >= kPi) return 1.0;
    double theta = angleBetween(w, cap.centre);
    if (!fp) return theta <= cap.halfAngle ? 1.0 : 0.0;
    double a = fp->iso * std::numbers::sqrt2 * 0.5, b = a;
    if (fp->iso == 0.0) {
        // The edge vectors are chords of the texel: only their part tangent
        // at w moves theta, d.(dw - (w.dw) w) = d.dw - (w.dw) cos(theta).
        double sinTheta = length3(cross3(w, cap.centre)), cosTheta = dot3(w, cap.centre);
        double extent = length3(fp->du) + length3(fp->dv);  // bounds both, also as theta -> 0
        double gu = dot3(cap.centre, fp->du) - dot3(w, fp->du) * cosTheta;
        double gv = dot3(cap.centre, fp->dv) - dot3(w, fp->dv) * cosTheta;
        a = std::min(std::fabs(gu) / sinTheta, extent);
        b = std::min(std::fabs(gv) / sinTheta, extent);
        if (!(a >= 0.0 && b >= 0.0)) a = b = extent;  // sinTheta = 0: the cap centre itself
    }
    double t = cap.halfAngle, te = std::sqrt(std::max(0.0, t * t - (a * a + b * b) / 12.0));
    if (a + b <= 0.0) return theta <= t ? 1.0 : 0.0;
    return trapezoidCdf(te - theta, a, b);
}

// sunsky's sky: zenith s, 0.75 s at the horizon, 0.5 s over the ground.
dvec3 skyModel(const dvec3& s, double y) {
    double h = 1.0 - std::fabs(y), h2 = h * h, h4 = h2 * h2;
    return s * (0.5 + 0.5 * std::max(0.0, y) + 0.25 * h4 * h4);
}

int largestShOrder(size_t count) {
    int order = -1;
    while (order < kShMaxOrder && size_t(shCount(order + 1)) <= count) ++order;
    return order;
}

class Probe {
public:
    Probe(SynthKind kind, const SynthParams& p) : kind_(kind), p_(p) {
        dir_ = detail::normalizeSafe(p.direction);
        value_ = toVec(p.value);
        gradient_ = toVec(p.gradient);
        sky_ = toVec(p.sky);
        dark_ = toVec(p.checkerDark);
        shOrder_ = kind == SynthKind::sh ? largestShOrder(p.sh.size()) : -1;
        for (int k = 0; k < shCount(shOrder_); ++k) sh_.push_back(toVec(p.sh[k]));
        if (kind == SynthKind::cap || kind == SynthKind::sunsky)
            caps_.push_back({dir_, p.halfAngleDeg * kDeg, toVec(p.radiance), kind == SynthKind::sunsky});
        if (kind == SynthKind::axes) addAxesCaps();
        if (kind == SynthKind::chrome) addBlotches();
    }

    SynthKind kind() const { return kind_; }
    const std::vector<Cap>& caps() const { return caps_; }

    // L without the caps (for the checker: the hard checker).
    dvec3 smooth(const dvec3& w) const {
        switch (kind_) {
            case SynthKind::constant: return value_;
            case SynthKind::linear: return value_ + gradient_ * dot3(dir_, w);
            case SynthKind::sunsky: return skyModel(sky_, w.y);
            case SynthKind::checker: return checker(w);
            case SynthKind::sh: return shSum(w);
            case SynthKind::chrome: return chrome(w);
            case SynthKind::cap:
            case SynthKind::axes: return sky_;
        }
        return {};
    }

    // L with cap edges anti-aliased over a sub-cell footprint (null = exact L).
    dvec3 eval(const dvec3& w, const Footprint* fp) const {
        dvec3 L = smooth(w);
        for (const Cap& c : caps_) {
            double cov = capCoverage(w, c, fp);
            if (cov <= 0.0) continue;
            L = c.additive ? L + cov * c.colour : L + cov * (c.colour - L);
        }
        return L;
    }

private:
    void addAxesCaps() {
        const double r = 25.0 * kDeg;
        caps_.push_back({{+1, 0, 0}, r, {1, 0, 0}, false});
        caps_.push_back({{-1, 0, 0}, r, {0, 1, 1}, false});
        caps_.push_back({{0, +1, 0}, r, {0, 1, 0}, false});
        caps_.push_back({{0, -1, 0}, r, {1, 0, 1}, false});
        caps_.push_back({{0, 0, +1}, r, {0, 0, 1}, false});
        caps_.push_back({{0, 0, -1}, r, {1, 1, 0}, false});
        // The marker is 11.7 degrees from the +Z cap: 36.7 - 25 > 6.
        caps_.push_back({detail::normalizeSafe({1, 2, 3}), 6.0 * kDeg, {1, 1, 1}, false});
    }

    // chrome: seeded blotches (synth.h)
    struct Blotch {
        dvec3 direction, energy;
        double sharpness, norm;
    };
    void addBlotches() {
        std::mt19937_64 rng(p_.seed);
        auto uniform = [&] { return static_cast<double>(rng() >> 11) * 0x1.0p-53; };
        for (int b = 0; b < p_.blotchCount; ++b) {
            const double y = uniform(), phi = kTwoPi * uniform(), r = std::sqrt(std::max(0.0, 1.0 - y * y));
            const double scale = 0.5 + uniform(), k = p_.blotchSharpness * std::exp2(uniform() - 0.5);
            blotches_.push_back({{r * std::sin(phi), y, r * std::cos(phi)}, scale * toVec(p_.radiance), k,
                                 k / (kTwoPi * -std::expm1(-2.0 * k))});
        }
        horizon_.sky = p_.sky;
        horizon_.ground = p_.ground;
        horizon_.widthDeg = p_.horizonWidthDeg;
    }
    dvec3 chrome(const dvec3& w) const {
        const Rgb g = chromeHorizonRadiance(horizon_, w);
        dvec3 L(g[0], g[1], g[2]);
        for (const Blotch& b : blotches_) L += b.energy * (b.norm * std::exp(b.sharpness * (dot3(w, b.direction) - 1.0)));
        return L;
    }

    dvec3 checker(const dvec3& w) const {
        dvec2 uv = detail::dirToLatlong(w);
        int cells = p_.checkerCells;
        int a = std::clamp(int(std::floor(uv.x * cells)), 0, cells - 1);
        int b = std::clamp(int(std::floor(uv.y * (cells / 2))), 0, cells / 2 - 1);
        return (a + b) % 2 == 0 ? value_ : dark_;
    }

    dvec3 shSum(const dvec3& w) const {
        if (shOrder_ < 0) return dvec3(0.0);
        double y[shCount(kShMaxOrder)];
        shEvaluate(shOrder_, w, y);
        dvec3 L(0.0);
        for (size_t k = 0; k < sh_.size(); ++k) L += y[k] * sh_[k];
        return L;
    }

    SynthKind kind_;
    const SynthParams& p_;
    dvec3 dir_, value_, gradient_, sky_, dark_;
    int shOrder_;
    std::vector<dvec3> sh_;
    std::vector<Cap> caps_;
    std::vector<Blotch> blotches_;
    ChromeHorizon horizon_;
};

// ---- texel integration ------------------------------------------------------

// The fixed samples of one texel: the 2 x 2 Gauss points (direction and J)
// and the four inset corners. regular = all of them hold data.
struct TexelSamples {
    dvec3 gauss[4];
    double jac[4];
    dvec3 corner[4];
    bool gaussOk[4] = {true, true, true, true}, cornerOk[4] = {true, true, true, true};
    bool regular = true;
    dvec3 centre{0.0};  // latlong: the texel centre direction (for the row's cone)
};

// Bounding cone of a texel from those of its fixed samples that hold data.
struct Cone {
    dvec3 centre{0, 0, 1};
    double radius = -1.0;  // < 0: no sample holds data
};
// Radius around centre of the texel's samples that hold data, with the safety factor.
double coneRadius(const dvec3& centre, const TexelSamples& ts) {
    double chord2 = 0.0;
    for (int k = 0; k < 4; ++k) {
        if (ts.gaussOk[k]) chord2 = std::max(chord2, dot3(centre - ts.gauss[k], centre - ts.gauss[k]));
        if (ts.cornerOk[k]) chord2 = std::max(chord2, dot3(centre - ts.corner[k], centre - ts.corner[k]));
    }
    return kConeSafety * chordAngle(std::sqrt(chord2)) + 1e-12;
}
Cone boundingCone(const TexelSamples& ts) {
    Cone cone;
    dvec3 sum(0.0);
    for (int k = 0; k < 4; ++k) {
        if (ts.gaussOk[k]) sum += ts.gauss[k];
        if (ts.cornerOk[k]) sum += ts.corner[k];
    }
    if (length3(sum) == 0.0) return cone;
    cone.centre = detail::normalizeSafe(sum);
    cone.radius = coneRadius(cone.centre, ts);
    return cone;
}

// sin/cos at the five fixed offsets (corner 0, corner 1, Gauss 0, Gauss 1,
// centre) of one latlong column (longitude) or row (latitude).
constexpr int kOffsetCount = 5;
constexpr double kOffsets[kOffsetCount] = {kCorner[0], kCorner[1], kGauss[0], kGauss[1], 0.5};
struct Trig5 {
    double s[kOffsetCount], c[kOffsetCount];
};
struct Grid {
    int nu, nv;  // sub-samples along u and v
};

// Per-row data: latitude sines and, for latlong, the bounding-cone radius,
// which is the same for every texel of a row (they are rotations of each
// other about +Y).
struct RowContext {
    Trig5 trig{};
    double coneRadius = -1.0;
};

class TexelIntegrator {
public:
    TexelIntegrator(const Probe& probe, const LayoutMap& map, int fixedSamples)
        : probe_(probe), map_(map), W_(map.width()), H_(map.height()), fixed_(fixedSamples),
          latlong_(map.layout() == Layout::latlong) {
        if (latlong_) {
            cols_.resize(W_);
            for (int i = 0; i < W_; ++i)
                for (int k = 0; k < kOffsetCount; ++k) {
                    double lambda = kTwoPi * (0.5 - (i + kOffsets[k]) / W_);
                    cols_[i].s[k] = std::sin(lambda);
                    cols_[i].c[k] = std::cos(lambda);
                }
        }
    }

    // Fills one image row (channels 3 or 4).
    void row(int j, float* out, int channels) const {
        RowContext rc;
        if (latlong_) {
            for (int k = 0; k < kOffsetCount; ++k) {
                double beta = kPi * (0.5 - (j + kOffsets[k]) / H_);
                rc.trig.s[k] = std::sin(beta);
                rc.trig.c[k] = std::cos(beta);
            }
            TexelSamples first;
            latlongSamples(0, rc, first);
            rc.coneRadius = coneRadius(first.centre, first);
        }
        const bool mayBeEmpty = hasEmptyTexels(map_.layout());
        for (int i = 0; i < W_; ++i, out += channels) {
            bool valid = !mayBeEmpty || map_.texelSolidAngle(i, j) > 0.0;
            dvec3 L = valid ? texel(i, j, rc) : dvec3(0.0);
            out[0] = float(L.x);
            out[1] = float(L.y);
            out[2] = float(L.z);
            if (channels == 4) out[3] = valid ? 1.0f : 0.0f;
        }
    }

private:
    dvec3 texel(int i, int j, const RowContext& rc) const {
        if (probe_.kind() == SynthKind::constant) return probe_.smooth({0, 0, 1});
        if (fixed_ > 0) return supersample(i, j, Grid{fixed_, fixed_}, false, nullptr);
        TexelSamples ts;
        if (latlong_) latlongSamples(i, rc, ts);
        else genericSamples(i, j, ts);
        if (!ts.regular) return rimTexel(i, j, ts);

        if (probe_.kind() == SynthKind::checker && !checkerUniform(i, j)) return supersample(i, j, Grid{kCheckerSamples, kCheckerSamples}, false, nullptr);
        dvec3 sum(0.0);
        double wsum = 0.0;
        for (int g = 0; g < 4; ++g) {
            sum += ts.jac[g] * probe_.smooth(ts.gauss[g]);
            wsum += ts.jac[g];
        }
        dvec3 L = sum / wsum;
        if (probe_.caps().empty()) return L;
        Cone cone = latlong_ ? Cone{ts.centre, rc.coneRadius} : boundingCone(ts);
        return applyCaps(i, j, ts, cone, L);
    }

    // Caps that miss or cover the texel whole are applied to the smooth
    // average; one that straddles it sends the texel to the sub-sampler.
    // The sub-grid follows the texel's extent along u and along v (its mean
    // edge chords), so strongly anisotropic texels (mirror ball near the rim,
    // latlong near the poles) are not over-sampled in their short direction.
    dvec3 applyCaps(int i, int j, const TexelSamples& ts, const Cone& cone, dvec3 L) const {
        const dvec3* c = ts.corner;
        double extentU = 0.5 * (length3(c[1] - c[0]) + length3(c[3] - c[2]));
        double extentV = 0.5 * (length3(c[2] - c[0]) + length3(c[3] - c[1]));
        Grid grid{0, 0};
        for (const Cap& cap : probe_.caps()) {
            double theta = angleBetween(cone.centre, cap.centre);
            if (theta - cone.radius > cap.halfAngle) continue;
            if (theta + cone.radius < cap.halfAngle || cap.halfAngle >= kPi) {
                L = cap.additive ? L + cap.colour : cap.colour;
                continue;
            }
            grid.nu = std::max(grid.nu, capSamples(extentU, cap.halfAngle, kMaxSamples));
            grid.nv = std::max(grid.nv, capSamples(extentV, cap.halfAngle, kMaxSamples));
        }
        return grid.nu > 0 ? supersample(i, j, grid, true, &ts) : L;
    }

    // Rim texels of the disc layouts (some fixed samples off the disc): always
    // sub-sampled. Their images can be long thin wedges (the mirror ball near
    // +Z), so the cone of the samples on the disc is doubled and at least a
    // generous texel angle before it is tested against the caps.
    dvec3 rimTexel(int i, int j, const TexelSamples& ts) const {
        Cone cone = boundingCone(ts);
        if (cone.radius < 0.0) return supersample(i, j, Grid{kRimSamples, kRimSamples}, true, nullptr);
        double radius = std::max(2.0 * cone.radius, kTwoPi / std::min(W_, H_));
        int n = kRimSamples;
        for (const Cap& cap : probe_.caps()) {
            double theta = angleBetween(cone.centre, cap.centre);
            if (theta - radius > cap.halfAngle || theta + radius < cap.halfAngle) continue;
            n = std::max(n, capSamples(radius, cap.halfAngle, kMaxRimSamples));
        }
        return supersample(i, j, Grid{n, n}, true, nullptr);
    }

    // Sub-samples along an extent so that a cap of that half-angle is at
    // least ~8 sub-cells across.
    static int capSamples(double extent, double halfAngle, int most) {
        double n = std::ceil(8.0 * extent / halfAngle);
        return int(std::clamp(n, double(kMinCapSamples), double(most)));
    }

    void latlongSamples(int i, const RowContext& rc, TexelSamples& ts) const {
        const Trig5& col = cols_[i];
        const Trig5& r = rc.trig;
        auto dir = [&](int ku, int kv) {
            return dvec3(col.s[ku] * r.c[kv], r.s[kv], col.c[ku] * r.c[kv]);
        };
        for (int b = 0; b < 2; ++b)
            for (int a = 0; a < 2; ++a) {
                ts.corner[2 * b + a] = dir(a, b);
                ts.gauss[2 * b + a] = dir(2 + a, 2 + b);
                ts.jac[2 * b + a] = 2.0 * kPi * kPi * r.c[2 + b];  // J = 2 pi^2 cos(beta)
            }
        ts.centre = dir(4, 4);
    }

    void genericSamples(int i, int j, TexelSamples& ts) const {
        for (int b = 0; b < 2; ++b)
            for (int a = 0; a < 2; ++a) {
                int k = 2 * b + a;
                double gu = (i + kGauss[a]) / W_, gv = (j + kGauss[b]) / H_;
                ts.cornerOk[k] = map_.toDirection((i + kCorner[a]) / W_, (j + kCorner[b]) / H_, ts.corner[k]);
                ts.gaussOk[k] = map_.toDirection(gu, gv, ts.gauss[k]);
                ts.jac[k] = map_.jacobian(gu, gv);
                if (!(ts.jac[k] > 0.0)) ts.gaussOk[k] = false;
                if (!ts.cornerOk[k] || !ts.gaussOk[k]) ts.regular = false;
            }
    }

    // Nine points of the texel (inset corners, edge midpoints, centre) in one cell.
    bool checkerUniform(int i, int j) const {
        const double f[3] = {kCorner[0], 0.5, kCorner[1]};
        dvec3 first(0.0);
        for (int b = 0; b < 3; ++b)
            for (int a = 0; a < 3; ++a) {
                dvec3 w;
                if (!map_.toDirection((i + f[a]) / W_, (j + f[b]) / H_, w)) return false;
                dvec3 L = probe_.smooth(w);
                if (a + b == 0) first = L;
                else if (L != first) return false;
            }
        return true;
    }

    // nu x nv midpoint rule in the texel, J-weighted; soft = anti-aliased
    // caps. With the texel's corners (ts), the sub-cell edge vectors are the
    // bilinear interpolation of the texel's edge chords divided by nu, nv;
    // without, the footprint is isotropic, sqrt(J du dv).
    dvec3 supersample(int i, int j, Grid g, bool soft, const TexelSamples* ts) const {
        const double du = 1.0 / (double(g.nu) * W_), dv = 1.0 / (double(g.nv) * H_);
        dvec3 sum(0.0);
        double wsum = 0.0;
        Footprint fp;
        for (int b = 0; b < g.nv; ++b) {
            double v = (j + (b + 0.5) / g.nv) / H_, r = (b + 0.5) / g.nv;
            for (int a = 0; a < g.nu; ++a) {
                double u = (i + (a + 0.5) / g.nu) / W_, s = (a + 0.5) / g.nu;
                dvec3 w;
                if (!map_.toDirection(u, v, w)) continue;
                double J = map_.jacobian(u, v);
                if (!(J > 0.0)) continue;
                if (soft && ts) {
                    const dvec3* c = ts->corner;  // (0,0), (1,0), (0,1), (1,1)
                    fp.du = ((1 - r) * (c[1] - c[0]) + r * (c[3] - c[2])) / double(g.nu);
                    fp.dv = ((1 - s) * (c[2] - c[0]) + s * (c[3] - c[1])) / double(g.nv);
                } else if (soft) {
                    fp.iso = std::sqrt(J * du * dv);
                }
                sum += J * probe_.eval(w, soft ? &fp : nullptr);
                wsum += J;
            }
        }
        return wsum > 0.0 ? sum / wsum : sliverValue(i, j);
    }

    // A disc-layout texel whose data is a sliver no sub-sample hit: L at the
    // disc point nearest its centre (bisection towards the disc centre).
    dvec3 sliverValue(int i, int j) const {
        double u = texelCentre(i, W_), v = texelCentre(j, H_);
        double cu = map_.layout() == Layout::paraboloid ? (u < 0.5 ? 0.25 : 0.75) : 0.5, cv = 0.5;
        dvec3 w(0, 0, 1), probe;
        for (int it = 0; it < 60; ++it) {
            double mu = 0.5 * (u + cu), mv = 0.5 * (v + cv);
            if (map_.toDirection(mu, mv, probe)) {
                cu = mu;
                cv = mv;
                w = probe;
            } else {
                u = mu;
                v = mv;
            }
        }
        return probe_.eval(w, nullptr);
    }

    const Probe& probe_;
    const LayoutMap& map_;
    int W_, H_, fixed_;
    bool latlong_;
    std::vector<Trig5> cols_;
};

// ---- validation ---------------------------------------------------------------

std::string num(double x) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%g", x);
    return buf;
}
std::string rgbText(const Rgb& c) {
    std::string s = "(";  // built by appends: GCC 12 warns falsely (-Wrestrict) on "(" + std::string
    s += num(c[0]);
    s += ", ";
    s += num(c[1]);
    s += ", ";
    s += num(c[2]);
    s += ")";
    return s;
}
// A radiance the float image can hold: finite, >= 0 and at most FLT_MAX
// (1e39 would be written as Inf).
bool nonNegativeRgb(const Rgb& c) {
    return std::all_of(c.begin(), c.end(), [](double x) {
        return std::isfinite(x) && x >= 0.0 && x <= std::numeric_limits<float>::max();
    });
}

Status checkRadiance(const char* kind, const char* what, const Rgb& c) {
    if (nonNegativeRgb(c)) return okStatus();
    return makeError(std::string("synth ") + kind + ": " + what + " " + rgbText(c) +
                     " must be finite, non-negative and fit a float (at most 3.40282e+38)");
}

Status checkCapLike(SynthKind kind, const SynthParams& p) {
    const char* name = synthKindName(kind);
    double a = p.halfAngleDeg;
    if (!(a > 0.0 && a <= 180.0))
        return makeError(std::string("synth ") + name + ": half-angle " + num(a) + " degrees is outside (0, 180]");
    if (Status s = checkRadiance(name, "radiance", p.radiance); !s) return s;
    return checkRadiance(name, "sky", p.sky);
}

Status checkParams(SynthKind kind, const SynthParams& p) {
    const char* name = synthKindName(kind);
    if (!normalizeDirection(p.direction))
        return makeError(std::string("synth ") + name + ": direction must be a finite non-zero vector");
    if (p.supersample < 0 || p.supersample > kMaxUserSupersample)
        return makeError(std::string("synth ") + name + ": supersample " + std::to_string(p.supersample) +
                         " is outside [0, " + std::to_string(kMaxUserSupersample) + "] (0 = automatic)");
    switch (kind) {
        case SynthKind::constant: return checkRadiance(name, "value", p.value);
        case SynthKind::linear:
            for (int c = 0; c < 3; ++c)
                if (!(std::isfinite(p.gradient[c]) && p.value[c] >= std::fabs(p.gradient[c])))
                    return makeError("synth linear: value " + rgbText(p.value) + " must be >= |gradient| " +
                                     rgbText(p.gradient) + " per channel (L = a + b.w >= 0)");
            return okStatus();
        case SynthKind::cap:
        case SynthKind::sunsky: return checkCapLike(kind, p);
        case SynthKind::checker:
            if (p.checkerCells < 2 || p.checkerCells % 2 != 0)
                return makeError("synth checker: cells " + std::to_string(p.checkerCells) +
                                 " must be even and >= 2 (cells / 2 rows of cells)");
            if (Status s = checkRadiance(name, "value", p.value); !s) return s;
            return checkRadiance(name, "dark value", p.checkerDark);
        case SynthKind::sh: {
            int order = largestShOrder(p.sh.size());
            if (p.sh.empty() || size_t(shCount(order)) != p.sh.size())
                return makeError("synth sh: " + std::to_string(p.sh.size()) +
                                 " coefficients is not a perfect square (order L needs (L+1)^2, at most " +
                                 std::to_string(shCount(kShMaxOrder)) + ")");
            for (const Rgb& c : p.sh)
                if (!std::all_of(c.begin(), c.end(), [](double x) { return std::isfinite(x); }))
                    return makeError("synth sh: coefficients must be finite");
            return okStatus();
        }
        case SynthKind::axes: return checkRadiance(name, "background (sky)", p.sky);
        case SynthKind::chrome:
            if (p.blotchCount < 0 || p.blotchCount > 1000)
                return makeError("synth chrome: count " + std::to_string(p.blotchCount) + " is outside [0, 1000]");
            if (!(p.blotchSharpness > 0 && std::isfinite(p.blotchSharpness)))
                return makeError("synth chrome: sharpness " + num(p.blotchSharpness) + " must be > 0");
            if (!(p.horizonWidthDeg > 0 && p.horizonWidthDeg <= 90))
                return makeError("synth chrome: horizon width " + num(p.horizonWidthDeg) + " degrees is outside (0, 90]");
            if (Status s = checkRadiance(name, "radiance", p.radiance); !s) return s;
            if (Status s = checkRadiance(name, "sky", p.sky); !s) return s;
            return checkRadiance(name, "ground", p.ground);
    }
    return okStatus();
}

}  // namespace

// ---- public -------------------------------------------------------------------

std::optional<SynthKind> parseSynthKind(std::string_view name) { return parseEnum(kSynthKindNames, name); }
const char* synthKindName(SynthKind k) { return enumName(kSynthKindNames, k); }

SynthParams synthDefaults(SynthKind kind) {
    SynthParams p;
    if (kind == SynthKind::sunsky) {
        const double elevation = 30.0 * kDeg, azimuth = 40.0 * kDeg;
        p.direction = {std::cos(elevation) * std::sin(azimuth), std::sin(elevation),
                       std::cos(elevation) * std::cos(azimuth)};
        p.halfAngleDeg = 0.135;
        p.radiance = {1e5, 1e5, 1e5};
        p.sky = {0.4, 0.6, 1.0};
    }
    if (kind == SynthKind::chrome) {
        p.radiance = {0.5, 0.5, 0.5};
        p.sky = {0.2, 0.25, 0.35};
        p.ground = {0.02, 0.02, 0.02};
    }
    return p;
}

Rgb synthRadiance(SynthKind kind, const SynthParams& p, const dvec3& w) {
    dvec3 L = Probe(kind, p).eval(detail::normalizeSafe(w), nullptr);
    return {L.x, L.y, L.z};
}

Status checkSynthParams(SynthKind kind, const SynthParams& p) { return checkParams(kind, p); }

Result<Image> synthesize(SynthKind kind, const SynthParams& p, Layout layout, long long n, const ExecOptions& exec) {
    Result<ImageSize> size = layoutImageSize(layout, n);
    if (!size) return size.error();
    if (Status s = checkParams(kind, p); !s) return s.error();
    const int channels = hasEmptyTexels(layout) ? 4 : 3;
    const double bytes = double(size->width) * size->height * channels * sizeof(float);
    if (Status s = checkAllocation(bytes,
                                   std::string("synth ") + synthKindName(kind) + ": the " +
                                       std::to_string(size->width) + " x " + std::to_string(size->height) + " " +
                                       layoutName(layout) + " probe",
                                   "a smaller size lowers it (--size)");
        !s)
        return s.error();
    Image img(size->width, size->height, channels, 0.0f);
    LayoutMap map(layout, img.width, img.height);
    SynthParams q = p;
    q.direction = *normalizeDirection(p.direction);  // robust for huge or tiny components
    Probe probe(kind, q);
    TexelIntegrator integrator(probe, map, p.supersample);
    std::atomic<bool> overflow{false};
    detail::parallelEachRow(img.height, exec, [&](int j) {
        float* row = img.row(j);
        integrator.row(j, row, img.channels);
        for (int k = 0; k < img.width * img.channels; ++k)
            if (!std::isfinite(row[k])) overflow.store(true, std::memory_order_relaxed);
    });
    if (overflow.load())
        return makeError(std::string("synth ") + synthKindName(kind) +
                         ": the probe's values overflow a float (sums of radiances above 3.40282e+38)");
    return img;
}

}  // namespace ibl
