// LDR-FLIP and HDR-FLIP (compare.h), written from the papers:
//   [F20] Andersson, Nilsson, Akenine-Moller, Oskarsson, Astrom, Fairchild,
//         "FLIP: A Difference Evaluator for Alternating Images", Proc. ACM
//         Comput. Graph. Interact. Tech. 3(2) (HPG 2020), article 15.
//   [F21] Andersson, Nilsson, Shirley, Akenine-Moller, "Visualizing Errors
//         in Rendered High Dynamic Range Images", Eurographics 2021 (short).
// References name the papers' parts (colour pipeline, feature pipeline,
// final difference; HDR-FLIP's exposure range). The paper text could not be
// consulted here, so no equation numbers are cited; every formula is
// written out below instead, and each constant was checked against the
// authors' reference implementation (NVlabs/flip, FLIP.h); no code was
// taken from it.
//
// LDR-FLIP of a test image T against a reference R, both linear RGB in
// [0, 1] (here clamp(x, 0, 1) of our linear values; [F20] takes sRGB input
// and linearises it first, which gives the same values):
//
// Colour pipeline ([F20], colour pipeline):
//   1. Linear RGB -> XYZ (Rec.709 primaries, D65) -> YyCxCz, the linearised
//      CIELAB opponent space: with x = X/Xn, y = Y/Yn, z = Z/Zn,
//        Yy = 116 y - 16,  Cx = 500 (x - y),  Cz = 200 (y - z).
//   2. Spatial filtering by the contrast sensitivity of each channel, a sum
//      of Gaussians whose spatial form is ([F20], spatial filtering)
//        h(r) = a1 sqrt(pi/b1) exp(-pi^2 r^2 / b1) + a2 sqrt(pi/b2) exp(-pi^2 r^2 / b2),
//      r in degrees of visual angle (pixel offset / ppd), normalised to sum 1:
//        achromatic  a1 = 1,    b1 = 0.0047, a2 = 0
//        red-green   a1 = 1,    b1 = 0.0053, a2 = 0
//        blue-yellow a1 = 34.1, b1 = 0.04,   a2 = 13.5, b2 = 0.025
//      over a square of radius ceil(3 sqrt(b_max / (2 pi^2)) ppd) pixels
//      (three standard deviations of the widest Gaussian, b_max = 0.04).
//   3. Back to linear RGB, clamped to [0, 1], then CIELAB (D65), and the
//      Hunt adjustment a* <- 0.01 L* a*, b* <- 0.01 L* b*.
//   4. HyAB distance: |dL*| + sqrt(da*^2 + db*^2).
//   5. Error redistribution: dE = HyAB^qc, qc = 0.7, against
//      cmax = HyAB(green, blue)^qc (the two Hunt-adjusted primaries farthest
//      apart); with pc = 0.4, pt = 0.95:
//        dEc = dE pt / (pc cmax)                                 dE < pc cmax
//        dEc = pt + (dE - pc cmax) / (cmax - pc cmax) (1 - pt)   otherwise.
// Feature pipeline ([F20], feature pipeline), on the achromatic y = (Yy + 16) / 116
// of the unfiltered images:
//   6. Edges: first derivative of a Gaussian, points: second derivative,
//      sigma = 0.5 w ppd pixels, w = 0.082 degrees, radius ceil(3 sigma).
//      The Gaussian sums to 1; the positive and negative weights of each
//      derivative sum to +1 and -1. Along x: d/dx g(x) g(y); along y the
//      transpose; |edge| = sqrt(ex^2 + ey^2), |point| likewise.
//   7. dEf = (max(| |edge_R| - |edge_T| |, | |point_R| - |point_T| |) / sqrt(2))^qf,
//      qf = 0.5 (in [0, 1]: each filtered component lies in [-1, 1]).
// Final difference ([F20]): FLIP = dEc^(1 - dEf), per pixel, in [0, 1].
// Borders: taps outside the image read the nearest edge pixel.
//
// HDR-FLIP ([F21], exposure range and maximum): exposures c_k from start = log2(x85 / Ymax) to
// stop = log2(x85 / Ymedian) of the reference's luminance, where the tone
// curve reaches 0.85 at x85; n = max(2, ceil(stop - start)) exposures,
// evenly spaced; each image is scaled by 2^c_k, tone-mapped by the ACES fit
// [F21] uses (Narkowicz's curve with its 0.6 pre-exposure, tonemap.h) and
// clamped; HDR-FLIP is the per-pixel maximum of LDR-FLIP over exposures.
#include <algorithm>
#include <cmath>
#include <numbers>

#include <glm/mat3x3.hpp>
#include <glm/matrix.hpp>

#include "ibl/compare.h"
#include "ibl/tonemap.h"
#include "maps.h"
#include "separable.h"

namespace ibl {

namespace {

using detail::Border;
using detail::Kernel;
using Plane = std::vector<float>;
constexpr double kPi = std::numbers::pi;

// [F20] constants (colour and feature pipelines).
constexpr double kQc = 0.7, kPc = 0.4, kPt = 0.95, kQf = 0.5, kFeatureWidthDeg = 0.082;
struct CsfTerm {
    double a, b;
};
struct CsfChannel {
    CsfTerm t1, t2;
};
constexpr CsfChannel kCsf[3] = {
    {{1.0, 0.0047}, {0.0, 1e-5}},   // achromatic
    {{1.0, 0.0053}, {0.0, 1e-5}},   // red-green
    {{34.1, 0.04}, {13.5, 0.025}},  // blue-yellow
};
constexpr double kCsfMaxB = 0.04;

// Linear Rec.709 (sRGB primaries, D65) to CIE XYZ; glm is column-major, so
// m[col][row]. The white point is the image of RGB (1, 1, 1), so that
// white has a* = b* = 0 exactly.
const glm::dmat3& xyzFromRgb() {
    static const glm::dmat3 m = glm::transpose(glm::dmat3(0.4123908, 0.3575843, 0.1804808,   //
                                                          0.2126390, 0.7151687, 0.0721923,   //
                                                          0.0193308, 0.1191948, 0.9505322));
    return m;
}
const glm::dmat3& rgbFromXyz() {
    static const glm::dmat3 m = glm::inverse(xyzFromRgb());
    return m;
}
glm::dvec3 whiteXyz() { return xyzFromRgb() * glm::dvec3(1.0); }

glm::dvec3 labFromRgb(const glm::dvec3& rgb) {
    const glm::dvec3 t = xyzFromRgb() * rgb / whiteXyz();
    constexpr double d = 6.0 / 29.0;
    auto f = [](double v) { return v > d * d * d ? std::cbrt(v) : v / (3 * d * d) + 4.0 / 29.0; };
    const double fx = f(t.x), fy = f(t.y), fz = f(t.z);
    return {116 * fy - 16, 500 * (fx - fy), 200 * (fy - fz)};
}
glm::dvec3 hunt(const glm::dvec3& lab) { return {lab.x, 0.01 * lab.x * lab.y, 0.01 * lab.x * lab.z}; }
double hyab(const glm::dvec3& p, const glm::dvec3& q) {
    return std::abs(p.x - q.x) + std::hypot(p.y - q.y, p.z - q.z);
}

// One image in YyCxCz, one plane per channel.
struct Opponent {
    Plane c[3];
};
Opponent opponentOf(const Image& img) {
    const std::size_t n = img.pixelCount();
    Opponent o;
    for (Plane& p : o.c) p.resize(n);
    const glm::dvec3 white = whiteXyz();
    for (std::size_t k = 0; k < n; ++k) {
        const float* px = img.pixels.data() + k * img.channels;
        const glm::dvec3 rgb(std::clamp(px[0], 0.0f, 1.0f), std::clamp(px[1], 0.0f, 1.0f),
                             std::clamp(px[2], 0.0f, 1.0f));
        const glm::dvec3 t = xyzFromRgb() * rgb / white;
        o.c[0][k] = float(116 * t.y - 16);
        o.c[1][k] = float(500 * (t.x - t.y));
        o.c[2][k] = float(200 * (t.y - t.z));
    }
    return o;
}

// The CSF filter of one channel applied to its plane (step 2): each
// Gaussian term is separable, and the 2D kernel is the weighted sum of the
// terms' 2D kernels, normalised as a whole.
Plane csfFilter(const Plane& src, int W, int H, const CsfChannel& ch, double ppd, const ExecOptions& exec) {
    const int r = static_cast<int>(std::ceil(3.0 * std::sqrt(kCsfMaxB / (2 * kPi * kPi)) * ppd));
    struct Term {
        Kernel k;
        double weight;  // share of the 2D kernel's sum
    };
    std::vector<Term> terms;
    double total = 0.0;
    for (const CsfTerm& t : {ch.t1, ch.t2}) {
        if (t.a == 0.0) continue;
        Kernel k(2 * r + 1);
        double sum = 0.0;
        for (int i = -r; i <= r; ++i) {
            const double x = i / ppd;  // degrees
            sum += k[i + r] = std::exp(-kPi * kPi * x * x / t.b);
        }
        for (double& v : k) v /= sum;
        const double weight = t.a * std::sqrt(kPi / t.b) * sum * sum;  // the 2D kernel's sum of this term
        terms.push_back({std::move(k), weight});
        total += weight;
    }
    Plane out(src.size(), 0.0f);
    for (const Term& t : terms) {
        const Plane f = detail::filter2d(src, W, H, t.k, t.k, Border::clamp, exec);
        const double s = t.weight / total;
        for (std::size_t k = 0; k < out.size(); ++k) out[k] += float(s * f[k]);
    }
    return out;
}

// Steps 3-5 for every pixel: the redistributed colour difference dEc.
Plane colorDifference(const Opponent& ref, const Opponent& test, int W, int H, double ppd, const ExecOptions& exec) {
    Opponent fr, ft;
    for (int c = 0; c < 3; ++c) {
        fr.c[c] = csfFilter(ref.c[c], W, H, kCsf[c], ppd, exec);
        ft.c[c] = csfFilter(test.c[c], W, H, kCsf[c], ppd, exec);
    }
    const glm::dvec3 white = whiteXyz();
    auto labOf = [&](const Opponent& o, std::size_t k) {
        const double y = (o.c[0][k] + 16.0) / 116.0;
        const glm::dvec3 xyz = glm::dvec3(y + o.c[1][k] / 500.0, y, y - o.c[2][k] / 200.0) * white;
        return hunt(labFromRgb(glm::clamp(rgbFromXyz() * xyz, 0.0, 1.0)));
    };
    const double cmax = std::pow(hyab(hunt(labFromRgb({0, 1, 0})), hunt(labFromRgb({0, 0, 1}))), kQc);
    const double pccmax = kPc * cmax;
    Plane out(std::size_t(W) * H);
    detail::parallelRows(H, W * 60.0, exec, [&](int j0, int j1) {
        for (std::size_t k = std::size_t(j0) * W; k < std::size_t(j1) * W; ++k) {
            const double e = std::pow(hyab(labOf(fr, k), labOf(ft, k)), kQc);
            const double d = e < pccmax ? e * kPt / pccmax : kPt + (e - pccmax) / (cmax - pccmax) * (1.0 - kPt);
            out[k] = float(std::min(d, 1.0));  // cmax is the largest distance in the RGB cube: never binds
        }
    });
    return out;
}

// Step 6: the Gaussian and its two derivatives, normalised.
struct FeatureKernels {
    Kernel g, dg, ddg;
};
FeatureKernels featureKernels(double ppd) {
    const double sigma = 0.5 * kFeatureWidthDeg * ppd;
    const int r = static_cast<int>(std::ceil(3.0 * sigma));
    FeatureKernels f{Kernel(2 * r + 1), Kernel(2 * r + 1), Kernel(2 * r + 1)};
    double gSum = 0, dPos = 0, dNeg = 0, ddPos = 0, ddNeg = 0;
    for (int i = -r; i <= r; ++i) {
        const double g = std::exp(-i * i / (2 * sigma * sigma));
        const double dg = -i * g, ddg = (i * i / (sigma * sigma) - 1.0) * g;
        f.g[i + r] = g;
        f.dg[i + r] = dg;
        f.ddg[i + r] = ddg;
        gSum += g;
        (dg > 0 ? dPos : dNeg) += std::abs(dg);
        (ddg > 0 ? ddPos : ddNeg) += std::abs(ddg);
    }
    for (std::size_t k = 0; k < f.g.size(); ++k) {
        f.g[k] /= gSum;
        f.dg[k] /= f.dg[k] > 0 ? dPos : (dNeg > 0 ? dNeg : 1.0);
        f.ddg[k] /= f.ddg[k] > 0 ? ddPos : (ddNeg > 0 ? ddNeg : 1.0);
    }
    return f;
}

// |edge| and |point| responses of the achromatic plane y = (Yy + 16) / 116.
struct Features {
    Plane edge, point;
};
Features featuresOf(const Plane& yy, int W, int H, const FeatureKernels& fk, const ExecOptions& exec) {
    Plane y(yy.size());
    for (std::size_t k = 0; k < y.size(); ++k) y[k] = float((yy[k] + 16.0) / 116.0);
    const Plane gx = detail::filterPass(y, W, H, fk.g, true, Border::clamp, exec);
    const Plane dx = detail::filterPass(y, W, H, fk.dg, true, Border::clamp, exec);
    const Plane ddx = detail::filterPass(y, W, H, fk.ddg, true, Border::clamp, exec);
    const Plane ex = detail::filterPass(dx, W, H, fk.g, false, Border::clamp, exec);
    const Plane ey = detail::filterPass(gx, W, H, fk.dg, false, Border::clamp, exec);
    const Plane px = detail::filterPass(ddx, W, H, fk.g, false, Border::clamp, exec);
    const Plane py = detail::filterPass(gx, W, H, fk.ddg, false, Border::clamp, exec);
    Features f{Plane(y.size()), Plane(y.size())};
    for (std::size_t k = 0; k < y.size(); ++k) {
        f.edge[k] = std::hypot(ex[k], ey[k]);
        f.point[k] = std::hypot(px[k], py[k]);
    }
    return f;
}

// x85: ACES(x85) = 0.85 (tonemap.h's curve), by bisection once (the curve
// rises monotonically to 1).
double acesX85() {
    static const double x85 = [] {
        double lo = 0.0, hi = 1.0;
        while (tonemapValue(Tonemap::aces, hi) < 0.85) hi *= 2.0;
        for (int it = 0; it < 100; ++it) {
            const double mid = 0.5 * (lo + hi);
            (tonemapValue(Tonemap::aces, mid) < 0.85 ? lo : hi) = mid;
        }
        return 0.5 * (lo + hi);
    }();
    return x85;
}

}  // namespace

std::vector<float> flipMap(const Image& test, const Image& reference, double ppd, const ExecOptions& exec) {
    const int W = reference.width, H = reference.height;
    const Opponent ref = opponentOf(reference), tst = opponentOf(test);
    Plane out = colorDifference(ref, tst, W, H, ppd, exec);
    const FeatureKernels fk = featureKernels(ppd);
    const Features fr = featuresOf(ref.c[0], W, H, fk, exec), ft = featuresOf(tst.c[0], W, H, fk, exec);
    for (std::size_t k = 0; k < out.size(); ++k) {
        const double de = std::abs(double(fr.edge[k]) - ft.edge[k]);
        const double dp = std::abs(double(fr.point[k]) - ft.point[k]);
        const double f = std::pow(std::min(1.0, std::max(de, dp) / std::sqrt(2.0)), kQf);
        out[k] = float(std::pow(double(out[k]), 1.0 - f));
    }
    return out;
}

HdrFlipExposures hdrFlipExposures(const Image& reference, const Coverage& coverage) {
    const double x85 = acesX85();
    std::vector<double> lum;
    lum.reserve(reference.pixelCount());
    double yMax = 0.0, yMinPositive = std::numeric_limits<double>::infinity();
    for (std::size_t k = 0; k < reference.pixelCount(); ++k) {
        if (!coverage.empty() && !coverage[k]) continue;
        const float* p = reference.pixels.data() + k * reference.channels;
        const double y = detail::luminance(p);
        lum.push_back(y);
        yMax = std::max(yMax, y);
        if (y > 0.0) yMinPositive = std::min(yMinPositive, y);
    }
    HdrFlipExposures e;
    if (lum.empty() || !(yMax > 0.0)) return e;  // black: one exposure range 0 .. 0
    std::nth_element(lum.begin(), lum.begin() + lum.size() / 2, lum.end());
    double yMedian = lum[lum.size() / 2];
    if (!(yMedian > 0.0)) yMedian = yMinPositive;
    e.start = std::log2(x85 / yMax);
    e.stop = std::log2(x85 / yMedian);
    e.count = std::max(2, static_cast<int>(std::ceil(e.stop - e.start)));
    return e;
}

std::vector<float> hdrFlipMap(const Image& test, const Image& reference, double ppd, const HdrFlipExposures& e,
                              const ExecOptions& exec) {
    std::vector<float> out(reference.pixelCount(), 0.0f);
    Image r, t;  // the exposed pair, two buffers for every exposure
    for (int k = 0; k < e.count; ++k) {
        const double c = e.count > 1 ? e.start + k * (e.stop - e.start) / (e.count - 1) : e.start;
        r = reference;  // copy-assignment reuses the buffers' capacity
        t = test;
        applyTonemap(r, Tonemap::aces, c);  // clamps to [0, 1]
        applyTonemap(t, Tonemap::aces, c);
        const std::vector<float> f = flipMap(t, r, ppd, exec);
        for (std::size_t p = 0; p < out.size(); ++p) out[p] = std::max(out[p], f[p]);
    }
    return out;
}

}  // namespace ibl
