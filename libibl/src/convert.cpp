// Conversion between layouts: see convert.h for the design.
//
// Derivation of the texel estimate. The output texel T is the box average
//     L_T = integral_T L dOmega / Omega_T.
// In the output's (u, v) coordinates dOmega = J(u, v) du dv, so with an
// nu x nv grid of sub-texel centres (u_s, v_s)
//     L_T ~= sum_s Lrec(w_s) J(u_s, v_s) / sum_s J(u_s, v_s),
// where Lrec is the bilinear reconstruction of the source. Dividing by the
// same quadrature of J (not by the exact Omega_T) makes constants exact.
// The grid spacing is at most 1/oversample source texels: bilinear taps at
// spacing 1/m of a texel sum exactly to the source value (partition of
// unity), so energy is kept and nothing aliases; the residual, for spacings
// that are not exact fractions of the local texel, is the sinc^2 side lobe
// of the tent kernel, up to a few percent on a single-texel feature. Texels
// holding such a feature (a sun: the largest tap more than kHotRatio times
// the texel mean) are resampled four times finer, which brings the side lobe
// under 0.2%. Upsampling (texel smaller than a source texel) takes one
// bilinear tap at the centre.
#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <string>
#include <type_traits>
#include <vector>

#include "ibl/convert.h"
#include "convert_area.h"
#include "convert_exact.h"
#include "convert_splat.h"
#include "ibl/memory.h"
#include "maps.h"
#include "parallel.h"
#include "sampler.h"

namespace ibl {
using namespace detail;

namespace {

constexpr double kHotRatio = 8.0;
constexpr int kRefine = 4;
constexpr double kRefineBudget = 65536.0;  // taps for one hot texel at most
// A source block is hot when its brightest texel exceeds this many times the
// block mean: a feature of up to 16 texels in an 8 x 8 block over a dark
// background (a checker's 2:1 is not hot).
constexpr double kHotMaskRatio = 4.0;
// A sun block: its brightest texel over this many times the block mean (a
// feature of up to 2 texels over a dark background; foliage against the sky
// is hot, rarely a sun).
constexpr double kSunMaskRatio = 24.0;
// Upsampling texels wider than this many source texels over a sun block are
// averaged, not tapped (see convertTexel).
constexpr double kSunTapMax = 0.5;
// Sub-samples over a sun block of a latlong are this many times denser.
constexpr double kSunOversample = 2.0;
// Downsampling reads the pyramid level whose texels are about 1/kLevelRatio
// of the output texel (then sub-samples at 1/oversample of those).
constexpr double kLevelRatio = 16.0;

using detail::isDiscLayout;

// Does texel (i, j) of a disc layout straddle a disc rim?
bool straddlesRim(Layout to, int H, int i, int j) {
    int D = H;
    int ii = (to == Layout::paraboloid && i >= D) ? i - D : i;
    double x0 = 2.0 * ii / D - 1, x1 = 2.0 * (ii + 1) / D - 1;
    double y0 = 2.0 * j / D - 1, y1 = 2.0 * (j + 1) / D - 1;
    double nx = std::clamp(0.0, x0, x1), ny = std::clamp(0.0, y0, y1);
    double fx = std::max(std::fabs(x0), std::fabs(x1)), fy = std::max(std::fabs(y0), std::fabs(y1));
    return nx * nx + ny * ny < 1.0 && fx * fx + fy * fy > 1.0;
}

// Direction of the point of texel (i, j) nearest the centre of its disc,
// pulled just inside the rim.
bool nearestDiscDirection(const LayoutMap& m, Layout to, int i, int j, dvec3& w) {
    const int D = m.height();
    const bool back = to == Layout::paraboloid && i >= D;
    const int ii = back ? i - D : i;
    double x0 = 2.0 * ii / D - 1, x1 = 2.0 * (ii + 1) / D - 1;
    double y0 = 2.0 * j / D - 1, y1 = 2.0 * (j + 1) / D - 1;  // y down here
    double x = std::clamp(0.0, x0, x1), y = std::clamp(0.0, y0, y1);
    double r = std::sqrt(x * x + y * y);
    if (r >= 1.0) return false;
    // move slightly into the texel from its nearest point, staying in the disc
    double cx = 0.5 * (x0 + x1), cy = 0.5 * (y0 + y1);
    double t = 0.01, px = x, py = y;
    for (int it = 0; it < 40; ++it, t *= 0.5) {
        px = x + t * (cx - x);
        py = y + t * (cy - y);
        if (px * px + py * py < 1.0) break;
    }
    if (px * px + py * py >= 1.0) return false;
    x = px;
    y = py;
    double u = (to == Layout::paraboloid) ? ((x + 1) * 0.25 + (back ? 0.5 : 0.0)) : 0.5 * (x + 1);
    double v = 0.5 * (y + 1);
    return m.toDirection(u, v, w);
}

// Solid angle the texel would have if its disc extended past the rim (the
// density continued outward), to measure a rim texel's in-disc fraction.
double fullTexelSolidAngle(Layout to, int H, int i, int j) {
    const int D = H;
    const int ii = (to == Layout::paraboloid && i >= D) ? i - D : i;
    double x = 2.0 * (ii + 0.5) / D - 1, y = 2.0 * (j + 0.5) / D - 1;
    double r2 = std::min(x * x + y * y, 1.0);
    double density = to == Layout::sphere ? 4.0
                     : to == Layout::angular ? angularDensity(std::sqrt(r2))
                                             : paraboloidDensity(r2);
    return std::max(density, 1e-3) * 4.0 / (double(D) * D);
}

struct TexelJob {
    const LayoutMap* dst;
    const HotMask* hot;
    const HotMask* sun;  // blocks far hotter than hot (kSunMaskRatio)
    dmat3 fileFromWorld;
    bool rotate;
    double oversample;
    int maxSub;
    double singleTap, smoothSingleTap;  // ConvertOptions
};

inline dvec3 toFile(const TexelJob& job, const dvec3& w) { return job.rotate ? job.fileFromWorld * w : w; }

// Average of the reconstruction over texel (i, j) on an nu x nv grid.
// Returns the weight sum (0 = no data) and the largest tap luminance.
// centres.subSamples gives the grid's directions and Jacobians.
template <class Sampler, class Centres>
double averageTexel(const Sampler& s, const TexelJob& job, const Centres& centres, int i, int j, int nu, int nv,
                    double* acc, double& maxLum) {
    double wsum = 0.0;
    acc[0] = acc[1] = acc[2] = 0.0;
    maxLum = 0.0;
    float rgb[3];
    double sr;
    centres.subSamples(i, j, nu, nv, [&](const dvec3& w, double jw) {
        s.sample(toFile(job, w), rgb, sr);
        acc[0] += jw * rgb[0];
        acc[1] += jw * rgb[1];
        acc[2] += jw * rgb[2];
        wsum += jw;
        maxLum = std::max(maxLum, luminance(rgb));
    });
    return wsum;
}

// Angular extent (radians) of texel (i, j) along u and v, from the
// directions of its four corners (pulled 1e-6 of a texel inside, and for
// texels across a disc rim, towards the texel's innermost point until they
// hold data). Negative when no corner holds data.
void texelExtents(const LayoutMap& m, Layout to, int i, int j, double& lenU, double& lenV) {
    const double W = m.width(), H = m.height(), e = 1e-6;
    dvec3 inner;
    bool haveInner = isDiscLayout(to) && nearestDiscDirection(m, to, i, j, inner);
    dvec2 innerUv = haveInner ? m.toUv(inner) : dvec2(texelCentre(i, m.width()), texelCentre(j, m.height()));
    dvec3 c[4];
    for (int k = 0; k < 4; ++k) {
        dvec2 uv((i + ((k & 1) ? 1 - e : e)) / W, (j + ((k >> 1) ? 1 - e : e)) / H);
        bool ok = m.toDirection(uv.x, uv.y, c[k]);
        for (int it = 0; !ok && haveInner && it < 30; ++it) {  // bisect towards the inner point
            uv = 0.5 * (uv + innerUv);
            ok = m.toDirection(uv.x, uv.y, c[k]);
        }
        if (!ok) {
            lenU = lenV = -1;
            return;
        }
    }
    lenU = std::max(glm::length(c[1] - c[0]), glm::length(c[3] - c[2]));
    lenV = std::max(glm::length(c[2] - c[0]), glm::length(c[3] - c[1]));
}

// Angular extent (radians) of a texel with data at its centre wc, along u
// and v, from each layout's metric (|dw/du| / W, |dw/dv| / H), taken at the
// texel's worst point where it matters (latlong rows: the edge nearer the
// equator; discs: the outer edge).
void texelExtentsAnalytic(Layout to, int W, int H, int j, const dvec3& wc, double& lenU, double& lenV) {
    switch (to) {
        case Layout::latlong: {
            double b0 = kPi * (0.5 - double(j) / H), b1 = kPi * (0.5 - double(j + 1) / H);
            double cosMax = (b0 > 0 && b1 < 0) ? 1.0 : std::max(std::cos(b0), std::cos(b1));
            lenU = kTwoPi / W * cosMax;
            lenV = kPi / H;
            return;
        }
        case Layout::sphere:
        case Layout::angular: {
            // radial and tangential scales of the map, projected on the image axes
            dvec2 p = to == Layout::sphere ? dirToSphere(wc) : dirToAngular(wc);
            double r = std::sqrt(p.x * p.x + p.y * p.y);
            double radial, tangential;
            if (to == Layout::sphere) {
                // radial: the exact angle spanned between the texel's inner and
                // outer radius (theta = 2 asin r is steep at the rim), per texel width
                double hw = std::sqrt(2.0) / W;
                double ri = std::max(0.0, r - hw), ro = std::min(1.0, r + hw);
                radial = 2.0 * (std::asin(ro) - std::asin(ri)) / (2.0 * hw);
                tangential = 2.0 * std::sqrt(std::max(0.0, 1.0 - r * r));
            } else {
                radial = kPi;
                tangential = r > 1e-9 ? std::sin(kPi * r) / r : kPi;
            }
            double cx = r > 1e-12 ? p.x / r : 1.0, cy = r > 1e-12 ? p.y / r : 0.0;
            lenU = (2.0 / W) * std::hypot(radial * cx, tangential * cy);
            lenV = (2.0 / W) * std::hypot(radial * cy, tangential * cx);
            return;
        }
        case Layout::octahedral: lenU = lenV = -1; return;  // no closed form: measured from the corners
        case Layout::paraboloid: {
            double x, y;
            dirToParaboloid(wc, x, y);
            double r2 = x * x + y * y;
            lenU = lenV = (2.0 / H) * 2.0 / (1.0 + r2 * 0.8);  // conformal scale 2 / (1 + r^2), slack for the texel
            return;
        }
        case Layout::faces:
        case Layout::vstrip:
        case Layout::hstrip:
        case Layout::hcross:
        case Layout::vcross: {
            double a, b;
            dirToFace(wc, a, b);
            int N = cubeFaceSize(to, W, H);
            double q = 1.0 + a * a + b * b;
            lenU = (2.0 / N) * std::sqrt(1.0 + b * b) / q;
            lenV = (2.0 / N) * std::sqrt(1.0 + a * a) / q;
            return;
        }
    }
}

// Centre direction and angular extents (lenU, lenV, radians) of output
// texel (i, j); false where the texel holds no data (extents left at -1).
// Any layout: through LayoutMap and texelExtentsAnalytic.
struct MapCentres {
    static constexpr bool kMayHaveRim = true;
    const LayoutMap* map;
    Layout to;
    bool at(int i, int j, dvec3& w, double& lenU, double& lenV) const {
        const int W = map->width(), H = map->height();
        if (!map->toDirection(texelCentre(i, W), texelCentre(j, H), w)) return false;
        texelExtentsAnalytic(to, W, H, j, w, lenU, lenV);
        return true;
    }
    // fn(w, J) at the nu x nv sub-texel midpoints of texel (i, j) that hold
    // data (J: the layout's Jacobian there, > 0)
    template <class Fn>
    void subSamples(int i, int j, int nu, int nv, Fn&& fn) const {
        const double W = map->width(), H = map->height();
        for (int b = 0; b < nv; ++b) {
            const double v = (j + (b + 0.5) / nv) / H;
            for (int a = 0; a < nu; ++a) {
                const double u = (i + (a + 0.5) / nu) / W;
                dvec3 w;
                if (!map->toDirection(u, v, w)) continue;
                const double jw = map->jacobian(u, v);
                if (jw > 0) fn(w, jw);
            }
        }
    }
};

// Cube layouts: texel (li, lj) of every face is at the same face-plane point
// (a, b), the face only permuting and signing the axes (kFaceBasis), so the
// direction and the extents come straight from (a, b): no layout switch per
// texel and no face lookup from the direction. Same formulas as
// LayoutMap::toDirection and texelExtentsAnalytic (equal up to rounding).
struct CubeCentres {
    static constexpr bool kMayHaveRim = false;
    const CubeGrid* grid;
    int N;
    double invN;
    const CubeCellFaces* faceOf;  // face in grid cell [row][col]
    CubeCentres(Layout to, int W, int H)
        : grid(&cubeGrid(to)), N(cubeFaceSize(to, W, H)), invN(1.0 / N), faceOf(&cubeCellFaces(*grid)) {}
    bool at(int i, int j, dvec3& w, double& lenU, double& lenV) const {
        const int col = i / N, row = j / N;
        const int f = faceOf->face[row][col];
        if (f < 0) return false;
        int li = i - col * N, lj = j - row * N;
        if (grid->cells[f].rotated180) {
            li = N - 1 - li;
            lj = N - 1 - lj;
        }
        const double a = (2 * li + 1) * invN - 1.0, b = (2 * lj + 1) * invN - 1.0;
        const double invLen = 1.0 / std::sqrt(1.0 + a * a + b * b);
        const FaceBasis& fb = kFaceBasis[f];
        w = (fb.axis + a * fb.right + b * fb.down) * invLen;
        const double scale = 2.0 * invN * (invLen * invLen);
        lenU = scale * std::sqrt(1.0 + b * b);
        lenV = scale * std::sqrt(1.0 + a * a);
        return true;
    }
    // MapCentres::subSamples from the face plane: the texel lies on one face,
    // so every sub-sample shares its basis; J = (1 + a^2 + b^2)^(-3/2) up to
    // the layout's constant factor, which the average divides out.
    template <class Fn>
    void subSamples(int i, int j, int nu, int nv, Fn&& fn) const {
        const int col = i / N, row = j / N;
        const int f = faceOf->face[row][col];
        if (f < 0) return;
        const bool flip = grid->cells[f].rotated180;
        const int li = i - col * N, lj = j - row * N;
        const FaceBasis& fb = kFaceBasis[f];
        for (int y = 0; y < nv; ++y) {
            // position across the texel, mirrored for a face stored rotated
            const double fy = (y + 0.5) / nv, b = 2.0 * (flip ? N - lj - fy : lj + fy) * invN - 1.0;
            for (int x = 0; x < nu; ++x) {
                const double fx = (x + 0.5) / nu, a = 2.0 * (flip ? N - li - fx : li + fx) * invN - 1.0;
                const double q = 1.0 + a * a + b * b, invLen = 1.0 / std::sqrt(q);
                fn((fb.axis + a * fb.right + b * fb.down) * invLen, invLen * invLen * invLen);
            }
        }
    }
};

int wantedLevel(double texelLen, double srcLen) {
    double k = std::floor(std::log2(texelLen / (kLevelRatio * srcLen)));
    return static_cast<int>(std::clamp(k, 0.0, 30.0));
}

// The deepest pyramid level any output texel wants, estimated on every 4th
// texel of every 4th row (a texel that wants more later uses the deepest
// built level with more sub-samples: slower, never wrong).
template <class Sampler>
int estimateMaxLevel(const Sampler& s, const TexelJob& job, Layout to) {
    const LayoutMap& dm = *job.dst;
    const int W = dm.width(), H = dm.height();
    int best = 0;
    float rgb[3];
    for (int j = 0; j < H; j += (H > 8 ? 4 : 1))
        for (int i = 0; i < W; i += (W > 8 ? 4 : 1)) {
            dvec3 wc;
            if (!dm.toDirection(texelCentre(i, W), texelCentre(j, H), wc)) continue;
            double srcSr, lenU, lenV;
            s.sample(toFile(job, wc), rgb, srcSr);
            texelExtentsAnalytic(to, W, H, j, wc, lenU, lenV);
            if (lenU < 0) texelExtents(dm, to, i, j, lenU, lenV);
            if (srcSr > 0) best = std::max(best, wantedLevel(std::max(lenU, lenV), std::sqrt(srcSr)));
        }
    return best;
}

// What a first pass over a row of a tile finds for each texel's centre
// (see convertInto): its direction and extents and, for samplers that
// locate in a separate step, where the centre falls in the source.
template <class Sampler>
struct SourcePoint {
    struct type {};
};
template <class Sampler>
    requires requires { typename Sampler::Point; }
struct SourcePoint<Sampler> {
    using type = typename Sampler::Point;
};
template <class Sampler>
struct TexelCentre {
    static constexpr bool kLocated = requires { typename Sampler::Point; };
    bool valid = false;
    dvec3 w;
    double lenU = -1, lenV = -1;
    typename SourcePoint<Sampler>::type src{};
};

template <class Sampler, class Centres>
void findCentre(const Sampler& s, const TexelJob& job, const Centres& centres, int i, int j, TexelCentre<Sampler>& c) {
    c.valid = centres.at(i, j, c.w, c.lenU, c.lenV);
    if constexpr (TexelCentre<Sampler>::kLocated)
        if (c.valid) c.src = s.locate(toFile(job, c.w));
}

template <class Sampler, class Centres>
void convertTexel(const std::vector<Sampler>& levels, const TexelJob& job, const Centres& centres,
                  const TexelCentre<Sampler>& tc, Layout to, int i, int j, float* out, int outC) {
    // the hot mask is read at the texel coordinates the located centre gives
    static_assert(TexelCentre<Sampler>::kLocated || !requires { Sampler::kHasTexelCoords; });
    const Sampler& s = levels[0];
    const LayoutMap& dm = *job.dst;
    const int W = dm.width(), H = dm.height();
    const dvec3 wc = tc.w;
    double lenU = tc.lenU, lenV = tc.lenV;
    const bool centre = tc.valid;
    bool rim = Centres::kMayHaveRim && isDiscLayout(to) && straddlesRim(to, H, i, j);
    if (!centre && !rim) {  // no data here (cross cell, outside the disc)
        for (int c = 0; c < outC; ++c) out[c] = 0.0f;
        return;
    }
    float rgb[3] = {0, 0, 0};
    double srcSr = 0.0;
    bool hot = true;  // over a hot source block (or a source without a mask)
    if (centre) {
        double sx = 0, sy = 0;
        if constexpr (TexelCentre<Sampler>::kLocated) {
            s.bilinear(tc.src, rgb);
            srcSr = tc.src.texelSr;
            sx = tc.src.x;
            sy = tc.src.y;
        } else {
            s.sample(toFile(job, wc), rgb, srcSr);
        }
        if (lenU < 0) {  // octahedral: measured from the corners, floored by the mean texel size
            texelExtents(dm, to, i, j, lenU, lenV);
            const double mean = std::sqrt(4.0 * kPi) / W;
            lenU = std::max(lenU, mean);
            lenV = std::max(lenV, mean);
        }
        const double lenMax = std::max(lenU, lenV), srcLenC = std::sqrt(srcSr);
        // up to singleTap source texels (upsampling), or smoothSingleTap where
        // the source is smooth (no hot block): one bilinear tap
        const bool upsampling = lenMax <= job.singleTap * srcLenC;
        bool oneTap = upsampling;
        if constexpr (requires { Sampler::kHasTexelCoords; }) {
            if (!upsampling) hot = job.hot->at(sx, sy);  // only read when it decides
            // Near 1:1 over a sun, taps spaced at no fraction of a source
            // texel miss the partition of unity: a one-texel sun gains up to
            // 9% of its energy (sunset into a 320^2 cube). Averaged instead.
            if (upsampling && lenMax > kSunTapMax * srcLenC && job.sun->at(sx, sy)) {
                oneTap = false;
                hot = true;
            }
        }
        if (!rim && (oneTap || (!hot && lenMax <= job.smoothSingleTap * srcLenC))) {
            out[0] = rgb[0], out[1] = rgb[1], out[2] = rgb[2];
            if (outC == 4) out[3] = 1.0f;
            return;
        }
    } else {
        texelExtents(dm, to, i, j, lenU, lenV);
    }
    if (!(srcSr > 0) && lenU > 0) {  // rim texel without a centre: source resolution at a corner
        dvec3 w;
        if (nearestDiscDirection(dm, to, i, j, w)) s.sample(toFile(job, w), rgb, srcSr);
    }
    double srcLen = std::sqrt(std::max(srcSr, 1e-300));
    double isoLen = centre ? std::sqrt(dm.jacobian(texelCentre(i, W), texelCentre(j, H)) / (double(W) * H)) : 0.0;
    if (lenU <= 0) lenU = isoLen;
    if (lenV <= 0) lenV = isoLen;
    // Source level: texels about 1/kLevelRatio of the output texel, so the
    // sub-sample count stays bounded however strong the downsampling.
    int level = 0;
    if (levels.size() > 1 && srcSr > 0 && !rim) {  // rim texels: level 0 (no blur across the rim)
        level = std::min(wantedLevel(std::max(lenU, lenV), srcLen), static_cast<int>(levels.size()) - 1);
        srcLen *= double(1 << level);
    }
    const Sampler& sl = levels[level];
    const double srcLen0 = srcLen / double(1 << level);
    auto countAt = [&](double len, double unit) {
        double n = std::ceil(job.oversample * len / unit);  // clamped below: no int overflow
        return static_cast<int>(std::clamp(n, 1.0, double(job.maxSub)));
    };
    // Over a hot block of a latlong at level 0, sub-samples are sized by the
    // true texel (polar wedges), not the floored footprint size; over a sun
    // block kSunOversample times denser: near 1:1 a texel the sun fills is
    // not refined below (its largest tap is near its mean), and 2 taps per
    // source texel at a spacing that is no fraction of it lose 1.2% of the
    // sunrise probe's sun into a 256^2 cube (0.2% with 4).
    double countUnit = srcLen;
    if constexpr (requires { Sampler::kHasTexelCoords; })
        if (centre && hot && level == 0)
            countUnit = std::max(1e-3 * srcLen, std::min(srcLen, s.minTexelLen(toFile(job, wc)))) /
                        (job.sun->at(tc.src.x, tc.src.y) ? kSunOversample : 1.0);
    auto count = [&](double len) { return srcSr > 0 ? countAt(len, countUnit) : 4; };
    int nu = count(lenU), nv = count(lenV);
    if (rim) {
        // a texel across the rim: enough sub-samples that ~64 land on its
        // in-disc part (directions change fastest there)
        double fraction = dm.texelSolidAngle(i, j) / fullTexelSolidAngle(to, H, i, j);
        int nr = static_cast<int>(std::ceil(8.0 / std::sqrt(std::clamp(fraction, 1e-6, 1.0))));
        nu = std::max(nu, std::min(nr, 64));
        nv = std::max(nv, std::min(nr, 64));
    }
    double acc[3], maxLum;
    double wsum = averageTexel(sl, job, centres, i, j, nu, nv, acc, maxLum);
    if (wsum > 0 && nu * nv > 1) {
        // Hot texel (a sun): the largest tap dominates the texel mean. Redo
        // it from level 0, kRefine times finer than level 0 needs, so the
        // tent's side lobes and any level blur stay out of its energy.
        double meanLum = luminance(acc) / wsum;
        if (maxLum > 0 && maxLum > kHotRatio * meanLum) {
            // At the true texel size (latlong polar wedges are narrower than
            // the floored footprint size), kRefine times finer than that
            // needs, bounded by 2 maxSub per axis and kRefineBudget taps in
            // all (no performance cliff on sparse probes: away from the
            // poles this is ~16x the base count).
            double unit = srcLen0;
            if constexpr (requires { Sampler::kHasTexelCoords; })
                if (centre) unit = std::max(1e-3 * srcLen0, std::min(srcLen0, s.minTexelLen(toFile(job, wc))));
            int ru = std::min(2 * job.maxSub, kRefine * countAt(lenU, unit));
            int rv = std::min(2 * job.maxSub, kRefine * countAt(lenV, unit));
            if (double(ru) * rv > kRefineBudget) {
                double k = std::sqrt(kRefineBudget / (double(ru) * rv));
                ru = std::max(1, int(ru * k));
                rv = std::max(1, int(rv * k));
            }
            wsum = averageTexel(levels[0], job, centres, i, j, std::max(ru, nu), std::max(rv, nv), acc, maxLum);
        }
    }
    if (!(wsum > 0) && rim) {
        // a rim texel whose in-disc sliver no sub-sample hit: sample the
        // direction of its point nearest the disc centre
        dvec3 w;
        if (nearestDiscDirection(dm, to, i, j, w)) {
            s.sample(toFile(job, w), rgb, srcSr);
            for (int c = 0; c < 3; ++c) acc[c] = rgb[c];
            wsum = 1.0;
        }
    }
    if (!(wsum > 0)) {
        for (int c = 0; c < outC; ++c) out[c] = 0.0f;
        return;
    }
    for (int c = 0; c < 3; ++c) out[c] = static_cast<float>(acc[c] / wsum);
    if (outC == 4) out[3] = 1.0f;
}

// Converts every texel of dst, in tiles of kTile x kTile output texels
// (bands of kTile rows across threads): a tile's source footprint is
// compact, so taps hit the cache even where output rows sweep across source
// rows (cube faces over a latlong's poles). cost: inner iterations per texel.
// `only` (when given): the texels to convert (1), the others left as they are.
template <class Sampler, class Centres>
void convertTiles(const std::vector<Sampler>& levels, const TexelJob& job, const Centres& centres, Layout to,
                  double cost, const ExecOptions& exec, Image& dst, const std::vector<std::uint8_t>* only = nullptr) {
    constexpr int kTile = 16;
    const int outC = dst.channels;
    const int bands = (dst.height + kTile - 1) / kTile;
    parallelRows(bands, double(kTile) * dst.width * cost, exec, [&](int b0, int b1) {
        for (int b = b0; b < b1; ++b) {
            const int j0 = b * kTile, j1 = std::min(dst.height, j0 + kTile);
            for (int i0 = 0; i0 < dst.width; i0 += kTile) {
                const int i1 = std::min(dst.width, i0 + kTile);
                for (int j = j0; j < j1; ++j) {
                    // Two passes over the row: all centres first (the inverse
                    // maps back to back), then the taps (their loads overlap):
                    // 1.3x faster than texel by texel.
                    const std::uint8_t* mask = only ? only->data() + std::size_t(j) * dst.width : nullptr;
                    TexelCentre<Sampler> tc[kTile];
                    for (int i = i0; i < i1; ++i)
                        if (!mask || mask[i]) findCentre(levels[0], job, centres, i, j, tc[i - i0]);
                    float* row = dst.row(j);
                    for (int i = i0; i < i1; ++i)
                        if (!mask || mask[i])
                            convertTexel<Sampler, Centres>(levels, job, centres, tc[i - i0], to, i, j, row + i * outC, outC);
                }
            }
        }
    });
}

// Radians per texel near the map's centre (LayoutInfo::resolution).
double angularResolution(Layout l, int W, int H) {
    return layoutInfo(l).resolution / static_cast<double>(layoutSizeParameter(l, W, H));
}

}  // namespace

long long defaultSizeParameter(Layout from, int width, int height, Layout to) {
    double res = angularResolution(from, width, height);
    double n = layoutInfo(to).resolution / res;
    long long k = std::max(1LL, std::llround(n));
    if (hasHalfHeight(to) && (k % 2)) ++k;
    return k;
}

void sampleBilinear(const Image& src, Layout from, const dvec3& w, float* rgb) {
    if (!std::isfinite(w.x) || !std::isfinite(w.y) || !std::isfinite(w.z) || glm::length(w) < 1e-12) {
        rgb[0] = rgb[1] = rgb[2] = std::numeric_limits<float>::quiet_NaN();
        return;
    }
    double sr;
    withSampler(src, from, [&](const auto& s) { s.sample(w, rgb, sr); });
}

bool isExactCopy(Layout from, int srcWidth, int srcHeight, Layout to, int dstWidth, int dstHeight,
                 const dmat3& worldFromFile) {
    return findTexelPermutation(from, srcWidth, srcHeight, to, dstWidth, dstHeight, glm::transpose(worldFromFile))
        .has_value();
}

Status convertInto(const Image& src, Layout from, Image& dst, Layout to, const ConvertOptions& opt) {
    if (Status st = checkLayoutSize(from, src.width, src.height); !st) return st;
    if (Status st = checkLayoutSize(to, dst.width, dst.height); !st) return st;
    if (src.channels < 3 || dst.channels < 3 || &src == &dst)
        return makeError("convert: source and destination must be distinct RGB(A) images");
    if (!(opt.oversample > 0 && opt.oversample <= 64) || opt.maxSubsamples < 1 || opt.maxSubsamples > 4096 ||
        !(opt.singleTap > 0 && opt.singleTap <= 1) ||
        !(opt.smoothSingleTap >= opt.singleTap && opt.smoothSingleTap <= 64))
        return makeError(
            "convert: bad sampling options (oversample in (0, 64], maxSubsamples in [1, 4096], singleTap in (0, 1], "
            "smoothSingleTap in [singleTap, 64])");
    {
        const dmat3& m = opt.worldFromFile;
        dmat3 g = glm::transpose(m) * m;
        for (int a = 0; a < 3; ++a)
            for (int b = 0; b < 3; ++b)
                if (!std::isfinite(m[a][b]) || std::fabs(g[a][b] - (a == b ? 1.0 : 0.0)) > 1e-6)
                    return makeError("convert: worldFromFile must be a finite orthogonal matrix (a rotation or mirror)");
    }
    // texel-to-texel maps are copies (convert_exact.h)
    if (const std::optional<TexelPermutation> copy = findTexelPermutation(
            from, src.width, src.height, to, dst.width, dst.height, glm::transpose(opt.worldFromFile))) {
        copyTexelPermutation(*copy, src, dst, opt.exec);
        return okStatus();
    }
    LayoutMap dm(to, dst.width, dst.height);
    // Only the latlong sampler reports texel coordinates, so only it reads the
    // mask; other sources treat every texel as hot (the careful path).
    // (built once it is known that some texel is gathered)
    HotMask hotMask, sunMask;
    TexelJob job{&dm,
                 &hotMask,
                 &sunMask,
                 glm::transpose(opt.worldFromFile),
                 opt.worldFromFile != dmat3(1.0),
                 opt.oversample,
                 opt.maxSubsamples,
                 opt.singleTap,
                 opt.smoothSingleTap};
    // texels with data per axis (a cross's empty quarters are not output)
    auto dataTexels = [](Layout l, const Image& im) {
        if (isCubeLayout(l)) {
            const double f = cubeFaceSize(l, im.width, im.height);
            return 6.0 * f * f;
        }
        return double(im.pixelCount());
    };
    double linearRatio = std::sqrt(dataTexels(from, src) / dataTexels(to, dst));
    // Latlong to latlong, unrotated, downsampled: exact and separable
    // (convert_splat.h boxLatlong).
    if (from == Layout::latlong && to == Layout::latlong && opt.worldFromFile == dmat3(1.0) &&
        dst.width <= src.width && dst.height <= src.height) {
        boxLatlong(src, dst, opt.exec);
        if (opt.exec.progress) opt.exec.progress(1.0);
        return okStatus();
    }
    // Downsampling into a cube layout: the exact area average of the source
    // texels (convert_area.h), from the pyramid level of texels 1/16 to 1/32
    // of the output's when the ratio is 16 or more.
    const bool area = linearRatio >= kAreaMinRatio && areaAverageSupported(from, src.width, src.height, to);
    // Strong downsampling into the other layouts: splatted from that pyramid
    // level (convert_splat.h); the texels the splat flags are gathered below.
    // (A cube output the area average does not serve, from a latlong under
    // 16 x 8, is gathered.)
    const bool splat = !area && linearRatio >= kSplatMinRatio && splatSupported(from, to);
    // The level follows the output's texel size over the source's; a disc
    // layout's texels shrink towards its rim (an angular map's outer ring by
    // ~20x in solid angle), so there its smallest texel off the rim sets it.
    double levelRatio = linearRatio;
    if (splat && isDiscLayout(to)) {
        const LayoutMap dm0(to, dst.width, dst.height);
        const int D = dst.height;
        double smallest = std::numeric_limits<double>::infinity();
        for (int i = 0; i < D / 2; ++i)  // along a radius (the density depends on r only)
            if (!straddlesRim(to, D, i, D / 2)) smallest = std::min(smallest, dm0.texelSolidAngle(i, D / 2));
        if (std::isfinite(smallest))
            levelRatio = std::sqrt(smallest * dataTexels(from, src) / (4.0 * kPi));
    }
    const int splatLevel =
        (splat || area) ? std::max(0, static_cast<int>(std::floor(std::log2(levelRatio / kSplatLevelRatio)))) : 0;
    std::vector<std::uint8_t> gather;
    withSampler(src, from, [&](const auto& s0) {
        using S = std::decay_t<decltype(s0)>;
        // Pyramid levels only as deep as some output texel needs (none for
        // upsampling or mild downsampling: no extra memory then).
        // (the area average needs its own level only: the texels it leaves
        // to the gather, if any, take the deepest level built)
        Pyramid pyr = buildPyramid(src, from, area ? splatLevel : std::max(estimateMaxLevel(s0, job, to), splatLevel),
                                   opt.exec);
        BlockStats stats;  // of a latlong source, for its hot and sun masks
        if (area) {
            const int level = std::min(splatLevel, pyr.levels() - 1);
            areaAverageToCube(pyr.level(level), from, dst, to, opt.worldFromFile, opt.exec, gather);
        } else if (splat) {
            if (from == Layout::latlong) {
                stats = blockStats(src, opt.exec);
                sunMask = buildHotMask(stats, kSunMaskRatio, true);
            }
            const int level = std::min(splatLevel, pyr.levels() - 1);
            const SplatSums sums = splatTexels(pyr.level(level), from, to, dst.width, dst.height, opt.worldFromFile,
                                               &sunMask, 1 << level, opt.exec);
            gather.assign(dst.pixelCount(), 0);
            const bool disc = isDiscLayout(to);
            for (int j = 0; j < dst.height; ++j)
                for (int i = 0; i < dst.width; ++i) {
                    float* out = dst.at(i, j);
                    const double sr = sums.solidAngles[std::size_t(j) * dst.width + i];
                    const double* q = sums.at(i, j);
                    if (!(sr > 0.0)) {
                        for (int c = 0; c < dst.channels; ++c) out[c] = 0.0f;
                    } else if ((disc && straddlesRim(to, dst.height, i, j)) || q[4] > 0.0 || q[3] < 0.75 * sr) {
                        gather[std::size_t(j) * dst.width + i] = 1;
                    } else {
                        for (int c = 0; c < 3; ++c) out[c] = static_cast<float>(q[c] / q[3]);
                        if (dst.channels == 4) out[3] = 1.0f;
                    }
                }
        }
        const bool splatted = splat || area;
        if (splatted && std::find(gather.begin(), gather.end(), std::uint8_t(1)) == gather.end()) return;
        if (from == Layout::latlong) {
            if (!splat) stats = blockStats(src, opt.exec);  // the splat read them
            hotMask = buildHotMask(stats, kHotMaskRatio, true);
            if (!splat) sunMask = buildHotMask(stats, kSunMaskRatio, true);
        }
        std::vector<S> levels;
        for (int k = 0; k < pyr.levels(); ++k) levels.emplace_back(pyr.level(k), from);
        double cost = std::min(double(kLevelRatio * kLevelRatio * 4), linearRatio * linearRatio * 4) + 1;
        ExecOptions gatherExec = opt.exec;
        if (splatted) gatherExec.progress = nullptr;  // the splat reported (the flagged texels are few)
        const std::vector<std::uint8_t>* only = splatted ? &gather : nullptr;
        // texel centres: cube layouts straight from the face table, others through LayoutMap
        if (isCubeLayout(to))
            convertTiles(levels, job, CubeCentres(to, dst.width, dst.height), to, cost, gatherExec, dst, only);
        else
            convertTiles(levels, job, MapCentres{&dm, to}, to, cost, gatherExec, dst, only);
    });
    if ((splat || area) && opt.exec.progress) opt.exec.progress(1.0);
    return okStatus();
}

Result<Image> convert(const Image& src, Layout from, Layout to, long long n, const ConvertOptions& opt) {
    if (Status st = checkLayoutSize(from, src.width, src.height); !st) return st.error();
    if (n == 0) n = defaultSizeParameter(from, src.width, src.height, to);
    Result<ImageSize> size = layoutImageSize(to, n);
    if (!size) return size.error();
    const int channels = hasEmptyTexels(to) ? 4 : 3;
    if (Status st = checkAllocation(double(size->width) * size->height * channels * sizeof(float),
                                    "the " + std::to_string(size->width) + " x " + std::to_string(size->height) +
                                        " " + layoutName(to) + " output",
                                    "a smaller size lowers it (--size)");
        !st)
        return st.error();
    Image dst(size->width, size->height, channels);
    if (Status st = convertInto(src, from, dst, to, opt); !st) return st.error();
    return dst;
}

Result<Image> toConvention(const Image& img, Layout layout, const Convention& c, const ExecOptions& exec,
                           bool* exactCopy) {
    if (Status st = checkLayoutSize(layout, img.width, img.height); !st) return st.error();
    if (c.cubeOnly && !isCubeLayout(layout))
        return makeError("convention " + c.name + " applies to cube layouts only, not " + layoutName(layout));
    ConvertOptions opt;
    opt.worldFromFile = fileFromWorld(c);
    opt.exec = exec;
    const long long n = defaultSizeParameter(layout, img.width, img.height, layout);
    if (exactCopy) *exactCopy = isExactCopy(layout, img.width, img.height, layout, img.width, img.height, opt.worldFromFile);
    Result<Image> out = convert(img, layout, layout, n, opt);
    if (!out) return out;
    if (out->width != img.width || out->height != img.height)
        return makeError(std::string("toConvention: the ") + layoutName(layout) + " size changed");  // defaultSizeParameter keeps it
    applyCubeFaceOrder(*out, layout, c, FaceOrder::oursToFile);
    return out;
}

}  // namespace ibl
