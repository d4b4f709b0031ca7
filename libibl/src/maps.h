// Private inline layout maps for hot loops (no virtual calls, no switch per
// sample when instantiated per layout). The public LayoutMap in layout.h
// dispatches to these. Formulas: CONVENTIONS.md, "Layouts".
#pragma once
#include <algorithm>
#include <cmath>
#include <vector>
#include <numbers>

#include "ibl/layout.h"

namespace ibl::detail {

// The layouts whose image is a disc (texels outside it hold no data).
constexpr bool isDiscLayout(Layout l) { return layoutInfo(l).family == LayoutFamily::disc; }

// Rec.709 / sRGB primaries (D65) relative luminance Y: the one definition
// every luminance weight, threshold and hot-texel test of libibl uses.
inline constexpr double kLumR = 0.2126, kLumG = 0.7152, kLumB = 0.0722;
template <class T>
inline double luminance(const T* rgb) {
    return kLumR * rgb[0] + kLumG * rgb[1] + kLumB * rgb[2];
}

inline constexpr double kPi = std::numbers::pi;
inline constexpr double kTwoPi = 2.0 * std::numbers::pi;

inline double safeSqrt(double x) { return std::sqrt(std::max(0.0, x)); }
inline double safeAsin(double x) { return std::asin(std::clamp(x, -1.0, 1.0)); }
inline double safeAcos(double x) { return std::acos(std::clamp(x, -1.0, 1.0)); }
inline dvec3 normalizeSafe(const dvec3& w) {
    double l2 = w.x * w.x + w.y * w.y + w.z * w.z;
    return l2 > 0 ? w * (1.0 / std::sqrt(l2)) : dvec3(0, 0, 1);
}

// atan2 for the hot inverse maps (the latlong sampler takes two per tap).
// One division gives t = min(|x|, |y|) / max(|x|, |y|) in [0, 1]; atan(t) is
// the degree-17 odd polynomial of Abramowitz & Stegun 4.4.49 (Hastings),
// |error| <= 2e-8 rad on [0, 1] (1.4e-8 measured, in double); the octant
// reflections (pi/2 - r, pi - r, sign of y) are exact up to one rounding.
// Whole plane: |fastAtan2(y, x) - std::atan2(y, x)| < 2e-8 rad (tested in
// test_layout.cpp), 3x tighter than single-precision atan2f. atan2(0, 0)
// gives 0 (+-0 by the sign of y); with x = -0 it gives +-0, not +-pi (a
// latlong pole, where the longitude is arbitrary). Inputs must not be NaN.
inline double fastAtan2(double y, double x) {
    const double ax = std::fabs(x), ay = std::fabs(y);
    const double hi = ax > ay ? ax : ay, lo = ax > ay ? ay : ax;
    const double t = hi > 0.0 ? lo / hi : 0.0;
    // p(z) = sum c_k z^k, z = t^2, by Estrin's scheme (half the dependency
    // depth of Horner's: the latency is what a tap waits for)
    const double z = t * t, z2 = z * z, z4 = z2 * z2;
    const double p01 = -0.3333314528 + 0.1999355085 * z, p23 = -0.1420889944 + 0.1065626393 * z;
    const double p45 = -0.0752896400 + 0.0429096138 * z, p67 = -0.0161657367 + 0.0028662257 * z;
    const double p = (p01 + z2 * p23) + z4 * (p45 + z2 * p67);
    double r = t + t * z * p;
    if (ay > ax) r = 0.5 * std::numbers::pi - r;
    if (x < 0.0) r = std::numbers::pi - r;
    return std::copysign(r, y);
}

// ---- cube face table (OpenEXR orientation) --------------------------------
// The face shown in each cell of a cube layout's grid, [row][col], -1 for
// none (a table built once per grid).
struct CubeCellFaces {
    int face[6][6];
    explicit CubeCellFaces(const CubeGrid& g) {
        for (auto& r : face)
            for (int& f : r) f = -1;
        for (int f = 0; f < 6; ++f) face[g.cells[f].row][g.cells[f].col] = f;
    }
};
const CubeCellFaces& cubeCellFaces(const CubeGrid& g);

struct FaceBasis {
    dvec3 axis, right, down;
};
inline constexpr FaceBasis kFaceBasis[6] = {
    {{+1, 0, 0}, {0, 0, +1}, {0, -1, 0}},  // +X
    {{-1, 0, 0}, {0, 0, -1}, {0, -1, 0}},  // -X
    {{0, +1, 0}, {+1, 0, 0}, {0, 0, -1}},  // +Y
    {{0, -1, 0}, {+1, 0, 0}, {0, 0, +1}},  // -Y
    {{0, 0, +1}, {-1, 0, 0}, {0, -1, 0}},  // +Z
    {{0, 0, -1}, {+1, 0, 0}, {0, -1, 0}},  // -Z
};

inline dvec3 faceToDir(int f, double a, double b) {
    const FaceBasis& fb = kFaceBasis[f];
    return normalizeSafe(fb.axis + a * fb.right + b * fb.down);
}

// The face of a direction: its largest component's axis and sign. Ties go
// to the lower face index in x, y, z order; either face gives the same point.
inline int dirFace(const dvec3& w) {
    const double ax = std::fabs(w.x), ay = std::fabs(w.y), az = std::fabs(w.z);
    if (ax >= ay && ax >= az) return w.x >= 0 ? 0 : 1;
    if (ay >= az) return w.y >= 0 ? 2 : 3;
    return w.z >= 0 ? 4 : 5;
}

// Face and face-plane (a, b) of a direction (dirFace's face).
inline int dirToFace(const dvec3& w, double& a, double& b) {
    const int f = dirFace(w);
    const double m = std::fabs(w[f / 2]);
    const FaceBasis& fb = kFaceBasis[f];
    double inv = m > 0 ? 1.0 / m : 0.0;
    a = std::clamp((w.x * fb.right.x + w.y * fb.right.y + w.z * fb.right.z) * inv, -1.0, 1.0);
    b = std::clamp((w.x * fb.down.x + w.y * fb.down.y + w.z * fb.down.z) * inv, -1.0, 1.0);
    return f;
}

// dOmega / (da db) on a face plane.
inline double faceJacobian(double a, double b) {
    double q = 1.0 + a * a + b * b;
    return 1.0 / (q * std::sqrt(q));
}

// Exact solid angle of [x0,x1] x [y0,y1] on a face plane.
inline double faceAreaElement(double x, double y) { return std::atan2(x * y, std::sqrt(x * x + y * y + 1.0)); }
inline double faceRectSolidAngle(double x0, double y0, double x1, double y1) {
    return faceAreaElement(x0, y0) - faceAreaElement(x0, y1) - faceAreaElement(x1, y0) +
           faceAreaElement(x1, y1);
}

// Solid angles of one cube face's N x N texels, row-major in the face's own
// texel coordinates (every face the same).
inline std::vector<double> faceTexelSolidAngles(int N) {
    std::vector<double> sr(std::size_t(N) * N);
    for (int j = 0; j < N; ++j)
        for (int i = 0; i < N; ++i)
            sr[std::size_t(j) * N + i] =
                faceRectSolidAngle(2.0 * i / N - 1, 2.0 * j / N - 1, 2.0 * (i + 1) / N - 1, 2.0 * (j + 1) / N - 1);
    return sr;
}

// ---- latlong ---------------------------------------------------------------
inline dvec3 latlongToDir(double u, double v) {
    double lambda = kTwoPi * (0.5 - u);
    double beta = kPi * (0.5 - v);
    double cb = std::cos(beta);
    return {std::sin(lambda) * cb, std::sin(beta), std::cos(lambda) * cb};
}
inline dvec2 dirToLatlong(const dvec3& w) {
    double lambda = std::atan2(w.x, w.z);
    double beta = safeAsin(w.y);
    return {0.5 - lambda / kTwoPi, 0.5 - beta / kPi};
}
inline double latlongJacobian(double /*u*/, double v) {
    return 2.0 * kPi * kPi * std::cos(kPi * (0.5 - v));
}
// Exact solid angle of one texel of row j of a W x H latlong, computed
// without cancellation: cos(a) - cos(b) = 2 sin((a+b)/2) sin((b-a)/2).
inline double latlongRowSolidAngle(int j, int W, int H) {
    double mid = kPi * (j + 0.5) / H;
    double half = kPi * 0.5 / H;
    return (kTwoPi / W) * 2.0 * std::sin(mid) * std::sin(half);
}

// ---- mirror ball -----------------------------------------------------------
inline bool sphereToDir(double x, double y, dvec3& w) {
    double r2 = x * x + y * y;
    if (r2 > 1.0) return false;
    double s = std::sqrt(1.0 - r2);
    w = {-2.0 * x * s, 2.0 * y * s, 2.0 * r2 - 1.0};
    return true;
}
inline dvec2 dirToSphere(const dvec3& w) {
    dvec3 n(w.x, w.y, w.z - 1.0);
    double l = std::sqrt(n.x * n.x + n.y * n.y + n.z * n.z);
    if (l < 1e-300) return {1.0, 0.0};  // w = +Z: the singular rim
    return {-n.x / l, n.y / l};
}

// ---- angular ---------------------------------------------------------------
inline bool angularToDir(double x, double y, dvec3& w) {
    double r2 = x * x + y * y;
    if (r2 > 1.0) return false;
    double r = std::sqrt(r2);
    double theta = kPi * r;
    double sr = r > 1e-12 ? std::sin(theta) / r : kPi;
    w = {-sr * x, sr * y, std::cos(theta)};
    return true;
}
inline dvec2 dirToAngular(const dvec3& w) {
    double theta = safeAcos(w.z);
    double r = theta / kPi;
    double s = std::sqrt(w.x * w.x + w.y * w.y);
    if (s < 1e-300) return {r, 0.0};  // centre, or the rim point -Z
    return {-w.x / s * r, w.y / s * r};
}
// dOmega / (dx dy) = pi sin(pi r) / r
inline double angularDensity(double r) { return r > 1e-12 ? kPi * std::sin(kPi * r) / r : kPi * kPi; }

// ---- paraboloid (one hemisphere per half) -----------------------------------
inline bool paraboloidToDir(double x, double y, bool back, dvec3& w) {
    double r2 = x * x + y * y;
    if (r2 > 1.0) return false;
    double inv = 1.0 / (1.0 + r2);
    w = back ? dvec3(2 * x * inv, 2 * y * inv, -(1 - r2) * inv)
             : dvec3(-2 * x * inv, 2 * y * inv, (1 - r2) * inv);
    return true;
}
// Returns the half (false = front, z >= 0) and disc coordinates.
inline bool dirToParaboloid(const dvec3& w, double& x, double& y) {
    if (w.z >= 0) {
        double d = 1.0 + w.z;
        x = -w.x / d;
        y = w.y / d;
        return false;
    }
    double d = 1.0 - w.z;
    x = w.x / d;
    y = w.y / d;
    return true;
}
inline double paraboloidDensity(double r2) {
    double q = 1.0 + r2;
    return 4.0 / (q * q);
}

// ---- octahedral (equal-area, Clarberg 2008 / pbrt-v4) ------------------------
// p in [-1,1]^2 (a = 2u - 1, b = 2v - 1) -> pbrt sphere point, then w = (px, pz, -py).
inline dvec3 octaToDir(double a, double b) {
    double ua = std::fabs(a), va = std::fabs(b);
    double sd = 1.0 - (ua + va);
    double d = std::fabs(sd);
    double r = 1.0 - d;
    double phi = (r == 0 ? 1.0 : (va - ua) / r + 1.0) * (kPi / 4);
    double z = std::copysign(1.0 - r * r, sd);
    double cp = std::copysign(std::cos(phi), a);
    double sp = std::copysign(std::sin(phi), b);
    double k = r * safeSqrt(2.0 - r * r);
    dvec3 p(cp * k, sp * k, z);
    return normalizeSafe(dvec3(p.x, p.z, -p.y));
}
// atanRatio(lo, hi) = atan(lo / hi) for 0 <= lo <= hi (0 when hi = 0):
// std::atan by default, fastAtan2 (2e-8 rad) where speed matters (the
// splat's inner loop, convert_splat.cpp).
struct StdAtanRatio {
    double operator()(double lo, double hi) const { return hi == 0 ? 0.0 : std::atan(lo / hi); }
};
struct FastAtanRatio {
    double operator()(double lo, double hi) const { return fastAtan2(lo, hi); }
};
template <class AtanRatio = StdAtanRatio>
inline dvec2 dirToOcta(const dvec3& w, AtanRatio atanRatio = {}) {
    // back to pbrt's frame: p = (w.x, -w.z, w.y)
    double px = w.x, py = -w.z, pz = w.y;
    double x = std::fabs(px), y = std::fabs(py), z = std::fabs(pz);
    double r = safeSqrt(1.0 - z);
    double amax = std::max(x, y), amin = std::min(x, y);
    double phi = atanRatio(amin, amax) * (2.0 / kPi);
    if (x < y) phi = 1.0 - phi;
    double v = phi * r;
    double u = r - v;
    if (pz < 0) {
        std::swap(u, v);
        u = 1.0 - u;
        v = 1.0 - v;
    }
    u = std::copysign(u, px);
    v = std::copysign(v, py);
    return {0.5 * (u + 1.0), 0.5 * (v + 1.0)};
}

// Gauss-Legendre nodes and weights on [-1, 1] (positive half; the rule is
// symmetric), computed once by Newton's method on P_n.
template <int n>
struct GaussLegendre {
    double x[(n + 1) / 2], w[(n + 1) / 2];
    GaussLegendre() {
        for (int k = 0; k < (n + 1) / 2; ++k) {
            double z = std::cos(kPi * (k + 0.75) / (n + 0.5)), dp = 1.0;
            for (int it = 0; it < 100; ++it) {
                double p0 = 1.0, p1 = z;
                for (int l = 2; l <= n; ++l) {
                    double p2 = ((2.0 * l - 1) * z * p1 - (l - 1.0) * p0) / l;
                    p0 = p1;
                    p1 = p2;
                }
                dp = n * (z * p1 - p0) / (z * z - 1.0);
                double dz = p1 / dp;
                z -= dz;
                if (std::fabs(dz) < 1e-16) break;
            }
            x[k] = z;
            w[k] = 2.0 / ((1.0 - z * z) * dp * dp);
        }
    }
};

// ---- Green's-theorem solid angle of a texel of a disc layout ----------------
// For a radially symmetric density g(r) on the unit disc, with
// H(r) = integral_0^r g(s) s ds (and H(r) = H(1) for r > 1, where g = 0),
// the integral of g over a region R is the boundary integral of H(r) dphi.
// Along a straight edge P(t) = P0 + t D, dphi = (P0 x D) / r^2 dt, so
// the texel solid angle is a sum of smooth 1-D integrals of
// (H(r)/r^2) (P0 x D), split where the edge crosses r = 1 (the kink), each
// done with 10-point Gauss-Legendre (error ~1e-15 for texel-sized edges).
// HOverR2(r2) must be H(r)/r^2 (smooth in r^2), and H1 = H(1).
template <class HOverR2>
double discRectSolidAngle(double x0, double y0, double x1, double y1, HOverR2 hOverR2, double H1) {
    // a texel that does not reach into the disc holds no data (exactly 0, not round-off)
    double nx = std::clamp(0.0, std::min(x0, x1), std::max(x0, x1));
    double ny = std::clamp(0.0, std::min(y0, y1), std::max(y0, y1));
    if (nx * nx + ny * ny >= 1.0) return 0.0;
    static const GaussLegendre<10> gl;
    const double* gx = gl.x;
    const double* gw = gl.w;
    auto edge = [&](double ax, double ay, double bx, double by) {
        double dx = bx - ax, dy = by - ay;
        double cross = ax * dy - ay * dx;
        if (cross == 0.0) return 0.0;
        // split points where |P(t)| = 1: |D|^2 t^2 + 2 (P0.D) t + |P0|^2 - 1 = 0
        double ts[4] = {0.0, 0.0, 0.0, 1.0};
        int nt = 1;
        double A = dx * dx + dy * dy, B = ax * dx + ay * dy, C = ax * ax + ay * ay - 1.0;
        double disc = B * B - A * C;
        if (disc > 0) {
            double sq = std::sqrt(disc);
            double t1 = (-B - sq) / A, t2 = (-B + sq) / A;
            if (t1 > 0 && t1 < 1) ts[nt++] = t1;
            if (t2 > 0 && t2 < 1) ts[nt++] = t2;
        }
        ts[nt++] = 1.0;
        double sum = 0.0;
        for (int s = 0; s + 1 < nt; ++s) {
            double ta = ts[s], tb = ts[s + 1];
            double hm = 0.5 * (tb - ta), cm = 0.5 * (tb + ta);
            double mx = ax + cm * dx, my = ay + cm * dy;
            if (mx * mx + my * my >= 1.0) {
                // outside the disc H = H(1): exactly H(1) times the swept angle
                double px = ax + ta * dx, py = ay + ta * dy, qx = ax + tb * dx, qy = ay + tb * dy;
                sum += H1 * std::atan2(px * qy - py * qx, px * qx + py * qy);
                continue;
            }
            double part = 0.0;
            for (int k = 0; k < 5; ++k) {
                for (int sg = -1; sg <= 1; sg += 2) {
                    double t = cm + sg * hm * gx[k];
                    double px = ax + t * dx, py = ay + t * dy;
                    part += gw[k] * hOverR2(std::min(1.0, px * px + py * py));
                }
            }
            sum += part * hm * cross;
        }
        return sum;
    };
    double s = edge(x0, y0, x1, y0) + edge(x1, y0, x1, y1) + edge(x1, y1, x0, y1) + edge(x0, y1, x0, y0);
    return std::fabs(s);
}

// H(r)/r^2 for each disc layout (dOmega = g(r) dx dy):
// sphere: g = 4, H = 2 r^2; angular: g = pi sin(pi r)/r, H = 1 - cos(pi r);
// paraboloid: g = 4/(1+r^2)^2, H = 2 r^2 / (1 + r^2).
inline double sphereHOverR2(double) { return 2.0; }
inline double angularHOverR2(double r2) {
    if (r2 < 1e-8) return kPi * kPi * 0.5 * (1.0 - kPi * kPi * r2 / 12.0);
    double r = std::sqrt(r2);
    double s = std::sin(0.5 * kPi * r);
    return 2.0 * s * s / r2;  // 1 - cos(x) = 2 sin^2(x/2), no cancellation
}
inline double paraboloidHOverR2(double r2) { return 2.0 / (1.0 + r2); }

}  // namespace ibl::detail
