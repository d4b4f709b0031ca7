// Private: seamless bilinear reconstruction of a source probe, one struct per
// layout family, so conversion and filtering loops are instantiated per
// source layout (no virtual call or layout switch per tap).
//
// Each sampler offers
//   void sample(const dvec3& w, float rgb[3], double& texelSr) const
// giving the bilinear reconstruction of L at w and the solid angle of one
// source texel there (the local resolution, used to size footprints).
// Seams: latlong wraps in longitude and continues across the poles (row -1 is
// row 0 half a turn away); cube taps beyond a face edge are the neighbouring
// face's texel across it (GL's seamless rule; corners the mean of three); disc layouts (sphere, angular,
// paraboloid) give zero weight to texels that do not touch the disc and
// renormalise; octahedral folds across its edges (the point (-1-e, b) is
// (-1+e, -b)).
#pragma once
#include <cmath>
#include <vector>

#include "ibl/exec.h"

#include "ibl/image.h"
#include "ibl/layout.h"
#include "maps.h"

namespace ibl::detail {

inline void blend4(const float* p[4], const double w[4], float* out) {
    for (int c = 0; c < 3; ++c)
        out[c] = static_cast<float>(w[0] * p[0][c] + w[1] * p[1][c] + w[2] * p[2][c] + w[3] * p[3][c]);
}

// floor to int; NaN and values beyond +-2^30 are clamped (no UB on bad input).
inline int floorToInt(double x) {
    if (!(x > -1073741824.0 && x < 1073741824.0)) return x > 0 ? 1073741823 : -1073741824;
    const int t = static_cast<int>(x);  // towards zero, then down for negative non-integers
    return t - (x < t);
}

// Texel (i, j) of a D x D disc holds trusted data when its centre is inside
// the disc (files from other tools often hold black or junk in rim texels
// whose centre is outside). Samplers and pyramids use this one rule.
inline bool discTexelHasData(int i, int j, int D) {
    double x = 2.0 * (i + 0.5) / D - 1, y = 2.0 * (j + 0.5) / D - 1;
    return x * x + y * y <= 1.0;
}

struct LatlongSampler {
    const Image* img;
    int W, H;
    LatlongSampler(const Image& im, Layout) : img(&im), W(im.width), H(im.height) {}
    const float* fetch(int i, int j) const {
        if (j < 0) {
            j = -1 - j;
            i += W / 2;
        } else if (j >= H) {
            j = 2 * H - 1 - j;
            i += W / 2;
        }
        if (i >= W) i -= W;  // taps are at most one texel past an edge
        if (i >= W) i -= W;
        if (i < 0) i += W;
        return img->at(i, j);
    }
    // Continuous texel coordinates of w. fastAtan2 (maps.h) is within 2e-8
    // rad everywhere (latitude from atan2(y, |(x, z)|), not asin, which is
    // ill-conditioned at the poles), so a tap lands within ~1e-4 texels
    // even on a 16K latlong; cheaper than std::atan2f (10% less CPU for a
    // whole 4K latlong to 1024 cube conversion).
    // Also gives cos(latitude) = |(x, z)| (for unit w).
    void texelCoords(const dvec3& w, double& x, double& y, double& cosBeta) const {
        cosBeta = std::sqrt(w.x * w.x + w.z * w.z);
        const double lambda = fastAtan2(w.x, w.z);
        const double beta = fastAtan2(w.y, cosBeta);
        x = (0.5 - lambda * (1.0 / kTwoPi)) * W - 0.5;
        y = (0.5 - beta * (1.0 / kPi)) * H - 0.5;
    }
    void sample(const dvec3& w, float* out, double& texelSr) const {
        const Point p = locate(w);
        bilinear(p, out);
        texelSr = p.texelSr;
    }
    // sample() in two steps, for loops that locate a batch of directions
    // first, then tap them: the inverse maps run back to back and the
    // taps' loads overlap instead of each waiting at the end of its own
    // dependency chain.
    struct Point {
        double x, y;     // continuous texel coordinates
        double texelSr;  // texelSolidAngleAt
    };
    Point locate(const dvec3& w) const {
        Point p;
        double cosBeta;
        texelCoords(w, p.x, p.y, cosBeta);
        p.texelSr = texelSolidAngleFromCos(cosBeta);
        return p;
    }
    void bilinear(const Point& pt, float* out) const {
        const int i0 = floorToInt(pt.x), j0 = floorToInt(pt.y);
        const double fx = pt.x - i0, fy = pt.y - j0;
        const double wt[4] = {(1 - fx) * (1 - fy), fx * (1 - fy), (1 - fx) * fy, fx * fy};
        if (i0 >= 0 && j0 >= 0 && i0 + 1 < W && j0 + 1 < H) {  // no wrap: one address
            const float* p0 = img->at(i0, j0);
            const float* p1 = img->at(i0, j0 + 1);
            const float* p[4] = {p0, p0 + img->channels, p1, p1 + img->channels};
            blend4(p, wt, out);
        } else {
            const float* p[4] = {fetch(i0, j0), fetch(i0 + 1, j0), fetch(i0, j0 + 1), fetch(i0 + 1, j0 + 1)};
            blend4(p, wt, out);
        }
    }
    // Texel size for footprints. Towards the poles latlong texels become
    // wedges, oversampled in longitude by 1 / cos(latitude) by
    // construction; rows within 30 degrees of a pole count as no finer
    // than at 60 degrees. (Sizing footprints by the wedges would cost
    // ~35 taps per output texel there, for longitudinal detail that a
    // captured probe does not hold.)
    double texelSolidAngleAt(const dvec3& w) const {
        return texelSolidAngleFromCos(std::sqrt(std::max(0.0, 1.0 - w.y * w.y)));
    }
    double texelSolidAngleFromCos(double cosBeta) const {
        return (kTwoPi / W) * (kPi / H) * std::max(cosBeta, 0.5);
    }
    static constexpr bool kHasTexelCoords = true;  // locate() gives the texel coordinates
    // The true (unfloored) smaller extent of the texel at w, radians: what a
    // hot feature near a pole must be sampled at.
    double minTexelLen(const dvec3& w) const {
        return std::min((kTwoPi / W) * std::sqrt(std::max(0.0, 1.0 - w.y * w.y)), kPi / H);
    }
};

struct CubeSampler {
    const Image* img;
    const CubeGrid* grid;
    int N;
    CubeSampler(const Image& im, Layout l) : img(&im), grid(&cubeGrid(l)), N(cubeFaceSize(l, im.width, im.height)) {}
    const float* texel(int f, int i, int j) const {
        const CubeCell& c = grid->cells[f];
        if (c.rotated180) {
            i = N - 1 - i;
            j = N - 1 - j;
        }
        return img->at(c.col * N + i, c.row * N + j);
    }
    // The texel of the neighbouring face across an edge (GL's seamless cube
    // rule, OpenGL 4.5 section 8.13.1): the point of the edge texel's row or
    // column just past the edge lands on the neighbour's edge texel at the
    // same place along the edge. Both sides of an edge then blend the same
    // two texels, so the reconstruction is continuous across it.
    const float* acrossEdge(int f, int i, int j) const {
        const double a = i < 0 ? -1.0 - 1e-9 : i >= N ? 1.0 + 1e-9 : 2.0 * (i + 0.5) / N - 1.0;
        const double b = j < 0 ? -1.0 - 1e-9 : j >= N ? 1.0 + 1e-9 : 2.0 * (j + 0.5) / N - 1.0;
        double ga, gb;
        const int g = dirToFace(faceToDir(f, a, b), ga, gb);
        const int gi = std::clamp(floorToInt((ga + 1) * 0.5 * N), 0, N - 1);
        const int gj = std::clamp(floorToInt((gb + 1) * 0.5 * N), 0, N - 1);
        return texel(g, gi, gj);
    }
    // A tap beyond a face edge: the neighbour's texel across it; beyond a
    // corner (both edges): the mean of the three texels meeting there (GL).
    void fetchAcross(int f, int i, int j, float* out) const {
        const bool outI = i < 0 || i >= N, outJ = j < 0 || j >= N;
        const int ci = std::clamp(i, 0, N - 1), cj = std::clamp(j, 0, N - 1);
        if (outI && outJ) {
            const float* p0 = texel(f, ci, cj);
            const float* p1 = acrossEdge(f, i, cj);
            const float* p2 = acrossEdge(f, ci, j);
            for (int c = 0; c < 3; ++c) out[c] = (p0[c] + p1[c] + p2[c]) * (1.0f / 3.0f);
            return;
        }
        const float* p = acrossEdge(f, i, j);
        for (int c = 0; c < 3; ++c) out[c] = p[c];
    }
    void sample(const dvec3& w, float* out, double& texelSr) const {
        double a, b;
        int f = dirToFace(w, a, b);
        double x = (a + 1) * 0.5 * N - 0.5, y = (b + 1) * 0.5 * N - 0.5;
        int i0 = floorToInt(x), j0 = floorToInt(y);
        double fx = x - i0, fy = y - j0;
        double wt[4] = {(1 - fx) * (1 - fy), fx * (1 - fy), (1 - fx) * fy, fx * fy};
        if (i0 >= 0 && j0 >= 0 && i0 + 1 < N && j0 + 1 < N) {
            const float* p[4] = {texel(f, i0, j0), texel(f, i0 + 1, j0), texel(f, i0, j0 + 1), texel(f, i0 + 1, j0 + 1)};
            blend4(p, wt, out);
        } else {  // near a face edge: taps beyond it come from the neighbour
            float tap[4][3];
            const float* p[4];
            for (int k = 0; k < 4; ++k) {
                int i = i0 + (k & 1), j = j0 + (k >> 1);
                if (i >= 0 && i < N && j >= 0 && j < N) {
                    p[k] = texel(f, i, j);
                } else {
                    fetchAcross(f, i, j, tap[k]);
                    p[k] = tap[k];
                }
            }
            blend4(p, wt, out);
        }
        texelSr = (4.0 / (double(N) * N)) * faceJacobian(a, b);
    }
};

// Sphere, angular and paraboloid: one or two discs, each D x D texels.
// kind: 0 sphere, 1 angular, 2 paraboloid.
template <int kind>
struct DiscSampler {
    const Image* img;
    int W, H, D;
    DiscSampler(const Image& im, Layout) : img(&im), W(im.width), H(im.height), D(im.height) {}
    // Is the centre of texel (i, j) inside the disc? Only such texels are
    // trusted: files from other tools often hold black or junk in rim
    // texels whose centre is outside.
    bool touches(int i, int j) const { return discTexelHasData(i, j, D); }
    // Paraboloid: the bilinear value, in the other half, at the direction of
    // the virtual texel (ti, tj) beyond this half's rim (taps with data only).
    void acrossRim(int ti, int tj, bool back, float* out) const {
        double x = 2.0 * (ti + 0.5) / D - 1, y = 1 - 2.0 * (tj + 0.5) / D;
        double r2 = x * x + y * y, inv = 1.0 / (1.0 + r2);
        dvec3 w = back ? dvec3(2 * x * inv, 2 * y * inv, -(1 - r2) * inv) : dvec3(-2 * x * inv, 2 * y * inv, (1 - r2) * inv);
        double px, py;
        const int off = dirToParaboloid(w, px, py) ? D : 0;
        double tx = (px + 1) * 0.5 * D - 0.5, ty = (1 - py) * 0.5 * D - 0.5;
        int i0 = floorToInt(tx), j0 = floorToInt(ty);
        double fx = tx - i0, fy = ty - j0;
        double wt[4] = {(1 - fx) * (1 - fy), fx * (1 - fy), (1 - fx) * fy, fx * fy}, sum = 0;
        const float* p[4];
        for (int k = 0; k < 4; ++k) {
            int i = std::clamp(i0 + (k & 1), 0, D - 1), j = std::clamp(j0 + (k >> 1), 0, D - 1);
            if (!touches(i, j)) wt[k] = 0.0;
            p[k] = img->at(i + off, j);
            sum += wt[k];
        }
        if (sum > 0) {
            for (double& v : wt) v /= sum;
            blend4(p, wt, out);
            return;
        }
        const float* q = img->at(std::clamp(floorToInt(tx + 0.5), 0, D - 1) + off, std::clamp(floorToInt(ty + 0.5), 0, D - 1));
        out[0] = q[0], out[1] = q[1], out[2] = q[2];
    }
    void sample(const dvec3& w, float* out, double& texelSr) const {
        double x, y;
        int offset = 0;
        double density;
        if constexpr (kind == 0) {
            dvec2 p = dirToSphere(w);
            x = p.x;
            y = p.y;
            density = 4.0;
        } else if constexpr (kind == 1) {
            dvec2 p = dirToAngular(w);
            x = p.x;
            y = p.y;
            density = angularDensity(std::sqrt(x * x + y * y));
        } else {
            // Within one rim texel of the equator (|z| < 2 / D: dz/dr = -1 at
            // r = 1) both halves' reconstructions are blended, the front's
            // weight going from 1 to 0 linearly in z: the value at z = 0 is
            // then the same seen from either side, so the map is continuous
            // across its seam (each half alone, its taps past the rim read
            // from the other half, is continuous but not equal to the other).
            const double band = 2.0 / D;
            if (std::fabs(w.z) < band) {
                float front[3], back[3];
                halfSample(w, false, front);
                halfSample(w, true, back);
                const double s = 0.5 + 0.5 * w.z / band;
                for (int c = 0; c < 3; ++c) out[c] = static_cast<float>(s * front[c] + (1.0 - s) * back[c]);
            } else {
                halfSample(w, w.z < 0, out);
            }
            dirToParaboloid(w, x, y);
            texelSr = std::max(paraboloidDensity(x * x + y * y), 1e-3) * 4.0 / (double(D) * D);
            return;
        }
        reconstruct(x, y, offset, out);
        // 4 / D^2 is the (x, y) area of one texel.
        texelSr = std::max(density, 1e-3) * 4.0 / (double(D) * D);
    }
    // Paraboloid: the bilinear value of one half at w, also a little past its
    // rim (the half's map extends smoothly beyond r = 1).
    void halfSample(const dvec3& w, bool back, float* out) const {
        const double d = back ? 1.0 - w.z : 1.0 + w.z;
        reconstruct(back ? w.x / d : -w.x / d, w.y / d, back ? D : 0, out);
    }
    // The bilinear value at disc coordinates (x, y) of the disc at column offset.
    void reconstruct(double x, double y, int offset, float* out) const {
        // disc coordinates -> texel coordinates within the disc's D x D square
        double tx = (x + 1) * 0.5 * D - 0.5, ty = (1 - y) * 0.5 * D - 0.5;
        int i0 = floorToInt(tx), j0 = floorToInt(ty);
        double fx = tx - i0, fy = ty - j0;
        double wt[4] = {(1 - fx) * (1 - fy), fx * (1 - fy), (1 - fx) * fy, fx * fy};
        const float* p[4];
        float across[4][3];
        double sum = 0.0;
        for (int k = 0; k < 4; ++k) {
            int ti = i0 + (k & 1), tj = j0 + (k >> 1);
            int i = std::clamp(ti, 0, D - 1), j = std::clamp(tj, 0, D - 1);
            if constexpr (kind == 2) {
                // Paraboloid: a tap past the rim continues into the other
                // hemisphere (the map extends smoothly beyond r = 1), so
                // fetch that direction's texel from the other half: seamless.
                if (!discTexelHasData(ti, tj, D)) {
                    acrossRim(ti, tj, offset != 0, across[k]);
                    p[k] = across[k];
                    sum += wt[k];
                    continue;
                }
            }
            if (!touches(i, j)) wt[k] = 0.0;
            p[k] = img->at(i + offset, j);
            sum += wt[k];
        }
        if (sum > 0) {
            for (double& v : wt) v /= sum;
            blend4(p, wt, out);
        } else {  // just outside every data texel: nearest texel
            int i = std::clamp(floorToInt(tx + 0.5), 0, D - 1), j = std::clamp(floorToInt(ty + 0.5), 0, D - 1);
            const float* q = img->at(i + offset, j);
            out[0] = q[0];
            out[1] = q[1];
            out[2] = q[2];
        }
    }
};

struct OctaSampler {
    const Image* img;
    int N;
    OctaSampler(const Image& im, Layout) : img(&im), N(im.width) {}
    const float* fetch(int i, int j) const {
        // fold across edges: (i = -1, j) is (0, N-1-j), and likewise for each edge
        if (i < 0) { i = -1 - i; j = N - 1 - j; }
        else if (i >= N) { i = 2 * N - 1 - i; j = N - 1 - j; }
        if (j < 0) { j = -1 - j; i = N - 1 - i; }
        else if (j >= N) { j = 2 * N - 1 - j; i = N - 1 - i; }
        return img->at(std::clamp(i, 0, N - 1), std::clamp(j, 0, N - 1));
    }
    void sample(const dvec3& w, float* out, double& texelSr) const {
        dvec2 uv = dirToOcta(w);
        double x = uv.x * N - 0.5, y = uv.y * N - 0.5;
        int i0 = floorToInt(x), j0 = floorToInt(y);
        double fx = x - i0, fy = y - j0;
        const float* p[4] = {fetch(i0, j0), fetch(i0 + 1, j0), fetch(i0, j0 + 1), fetch(i0 + 1, j0 + 1)};
        double wt[4] = {(1 - fx) * (1 - fy), fx * (1 - fy), (1 - fx) * fy, fx * fy};
        blend4(p, wt, out);
        texelSr = 4.0 * kPi / (double(N) * N);
    }
};

// Calls fn(sampler) with the sampler for the source layout.
template <class Fn>
auto withSampler(const Image& src, Layout from, Fn&& fn) {
    switch (from) {
        case Layout::latlong: return fn(LatlongSampler(src, from));
        case Layout::sphere: return fn(DiscSampler<0>(src, from));
        case Layout::angular: return fn(DiscSampler<1>(src, from));
        case Layout::paraboloid: return fn(DiscSampler<2>(src, from));
        case Layout::octahedral: return fn(OctaSampler(src, from));
        case Layout::faces:
        case Layout::vstrip:
        case Layout::hstrip:
        case Layout::hcross:
        case Layout::vcross: break;
    }
    return fn(CubeSampler(src, from));  // the cube layouts
}

// Hot blocks: blocks of kHotBlock x kHotBlock source texels holding a texel
// brighter than kHotRatio times the block's mean luminance (a sun, a lamp,
// a star), dilated by one block. Where no block is hot the source is smooth
// at the texel scale, and a single bilinear tap on an output texel up to two
// source texels wide keeps its energy (the tent's aliasing acts only on
// texel-scale features); hot blocks take the footprint or sub-sample path.
struct HotMask {
    static constexpr int kHotBlock = 8;
    int bw = 0, bh = 0;
    std::vector<unsigned char> hot;
    bool any = false;
    bool at(double x, double y) const {  // continuous texel coordinates
        if (!any) return false;
        int bi = std::clamp(floorToInt(x) / kHotBlock, 0, bw - 1), bj = std::clamp(floorToInt(y) / kHotBlock, 0, bh - 1);
        return hot[std::size_t(bj) * bw + bi] != 0;
    }
};
// The hot mask in two steps: the per-block luminance peaks and means (one
// read of the source), then the mask at a ratio (blocks only), so masks at
// several ratios read the source once.
struct BlockStats {
    int width = 0, height = 0, bw = 0, bh = 0;
    std::vector<double> max, mean;
};
BlockStats blockStats(const Image& src, const ExecOptions& exec);
HotMask buildHotMask(const BlockStats& stats, double hotRatio, bool latlong);

// A source mip pyramid: level k + 1 is the exact solid-angle-weighted box
// average of 2 x 2 texels of level k, in the same layout (the texels of
// every layout nest under halving), so each level holds exactly the energy
// of level 0. Level 0 is the source itself (not copied).
struct Pyramid {
    Layout layout;
    const Image* base;
    std::vector<Image> upper;  // levels 1, 2, ...
    int levels() const { return 1 + static_cast<int>(upper.size()); }
    const Image& level(int k) const { return k == 0 ? *base : upper[k - 1]; }
};
// Builds levels while the image halves exactly, up to maxLevel.
Pyramid buildPyramid(const Image& src, Layout layout, int maxLevel, const ExecOptions& exec);

}  // namespace ibl::detail
