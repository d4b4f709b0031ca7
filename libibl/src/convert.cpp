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
#include <string>

#include "ibl/convert.h"
#include "maps.h"
#include "parallel.h"
#include "sampler.h"

namespace ibl {
using namespace detail;

namespace {

constexpr double kHotRatio = 8.0;
constexpr int kRefine = 4;

bool isDiscLayout(Layout l) { return l == Layout::sphere || l == Layout::angular || l == Layout::paraboloid; }

// Does texel (i, j) of a disc layout straddle a disc rim?
bool straddlesRim(Layout to, int W, int H, int i, int j) {
    int D = H;
    int ii = (to == Layout::paraboloid && i >= D) ? i - D : i;
    double x0 = 2.0 * ii / D - 1, x1 = 2.0 * (ii + 1) / D - 1;
    double y0 = 2.0 * j / D - 1, y1 = 2.0 * (j + 1) / D - 1;
    double nx = std::clamp(0.0, x0, x1), ny = std::clamp(0.0, y0, y1);
    double fx = std::max(std::fabs(x0), std::fabs(x1)), fy = std::max(std::fabs(y0), std::fabs(y1));
    (void)W;
    return nx * nx + ny * ny < 1.0 && fx * fx + fy * fy > 1.0;
}

struct TexelJob {
    const LayoutMap* dst;
    dmat3 fileFromWorld;
    bool rotate;
    double oversample;
    int maxSub;
};

inline dvec3 toFile(const TexelJob& job, const dvec3& w) { return job.rotate ? job.fileFromWorld * w : w; }

// Average of the reconstruction over texel (i, j) on an nu x nv grid.
// Returns the weight sum (0 = no data) and the largest tap luminance.
template <class Sampler>
double averageTexel(const Sampler& s, const TexelJob& job, int i, int j, int nu, int nv, double* acc,
                    double& maxLum) {
    const double W = job.dst->width(), H = job.dst->height();
    double wsum = 0.0;
    acc[0] = acc[1] = acc[2] = 0.0;
    maxLum = 0.0;
    float rgb[3];
    double sr;
    for (int b = 0; b < nv; ++b) {
        double v = (j + (b + 0.5) / nv) / H;
        for (int a = 0; a < nu; ++a) {
            double u = (i + (a + 0.5) / nu) / W;
            dvec3 w;
            if (!job.dst->toDirection(u, v, w)) continue;
            double jw = job.dst->jacobian(u, v);
            if (!(jw > 0)) continue;
            s.sample(toFile(job, w), rgb, sr);
            acc[0] += jw * rgb[0];
            acc[1] += jw * rgb[1];
            acc[2] += jw * rgb[2];
            wsum += jw;
            maxLum = std::max(maxLum, 0.2126 * rgb[0] + 0.7152 * rgb[1] + 0.0722 * rgb[2]);
        }
    }
    return wsum;
}

// Angular extent (radians) of the texel along u and v, from its edge midpoints.
void texelExtents(const LayoutMap& m, int i, int j, const dvec3& wc, double& lenU, double& lenV) {
    const double W = m.width(), H = m.height();
    double uc = texelCentre(i, m.width()), vc = texelCentre(j, m.height());
    dvec3 a, b;
    bool okU = m.toDirection(uc - 0.5 / W, vc, a) && m.toDirection(uc + 0.5 / W, vc, b);
    lenU = okU ? glm::length(b - a) : -1;
    bool okV = m.toDirection(uc, vc - 0.5 / H, a) && m.toDirection(uc, vc + 0.5 / H, b);
    lenV = okV ? glm::length(b - a) : -1;
    (void)wc;
}

template <class Sampler>
void convertTexel(const Sampler& s, const TexelJob& job, Layout to, int i, int j, float* out, int outC) {
    const LayoutMap& dm = *job.dst;
    const int W = dm.width(), H = dm.height();
    const double uc = texelCentre(i, W), vc = texelCentre(j, H);
    dvec3 wc;
    bool centre = dm.toDirection(uc, vc, wc);
    bool rim = isDiscLayout(to) && straddlesRim(to, W, H, i, j);
    if (!centre && !rim) {  // no data here (cross cell, outside the disc)
        for (int c = 0; c < outC; ++c) out[c] = 0.0f;
        return;
    }
    float rgb[3] = {0, 0, 0};
    double srcSr = 0.0;
    double lenU = -1, lenV = -1;
    if (centre) {
        s.sample(toFile(job, wc), rgb, srcSr);
        double dstSr = dm.jacobian(uc, vc) / (double(W) * H);
        if (!rim && dstSr <= srcSr) {  // upsampling: one bilinear tap
            out[0] = rgb[0], out[1] = rgb[1], out[2] = rgb[2];
            if (outC == 4) out[3] = 1.0f;
            return;
        }
        texelExtents(dm, i, j, wc, lenU, lenV);
    }
    double srcLen = std::sqrt(std::max(srcSr, 1e-300));
    double isoLen = centre ? std::sqrt(dm.jacobian(uc, vc) / (double(W) * H)) : 0.0;
    if (lenU <= 0) lenU = isoLen;
    if (lenV <= 0) lenV = isoLen;
    auto count = [&](double len) {
        if (!(srcSr > 0)) return 4;
        double n = std::ceil(job.oversample * len / srcLen);
        return static_cast<int>(std::clamp(n, 1.0, double(job.maxSub)));
    };
    int nu = count(lenU), nv = count(lenV);
    if (rim) nu = std::max(nu, 8), nv = std::max(nv, 8);
    double acc[3], maxLum;
    double wsum = averageTexel(s, job, i, j, nu, nv, acc, maxLum);
    if (wsum > 0 && nu * nv > 1) {
        // hot texel (a sun): the largest tap dominates the texel mean
        double meanLum = (0.2126 * acc[0] + 0.7152 * acc[1] + 0.0722 * acc[2]) / wsum;
        if (maxLum > 0 && maxLum > kHotRatio * meanLum) {
            int ru = std::min(job.maxSub * 2, nu * kRefine), rv = std::min(job.maxSub * 2, nv * kRefine);
            wsum = averageTexel(s, job, i, j, ru, rv, acc, maxLum);
        }
    }
    if (!(wsum > 0)) {
        for (int c = 0; c < outC; ++c) out[c] = 0.0f;
        return;
    }
    for (int c = 0; c < 3; ++c) out[c] = static_cast<float>(acc[c] / wsum);
    if (outC == 4) out[3] = 1.0f;
}

double angularResolution(Layout l, int W, int H) {
    switch (l) {
        case Layout::latlong: return kTwoPi / W;
        case Layout::sphere: return 4.0 / W;
        case Layout::angular: return kTwoPi / W;
        case Layout::octahedral: return std::sqrt(4.0 * kPi) / W;
        case Layout::paraboloid: return 8.0 / W;
        default: return (kPi / 2) / cubeFaceSize(l, W, H);
    }
}

}  // namespace

long long defaultSizeParameter(Layout from, int width, int height, Layout to) {
    double res = angularResolution(from, width, height);
    double n;
    switch (to) {
        case Layout::latlong: n = kTwoPi / res; break;
        case Layout::sphere: n = 4.0 / res; break;
        case Layout::angular: n = kTwoPi / res; break;
        case Layout::octahedral: n = std::sqrt(4.0 * kPi) / res; break;
        case Layout::paraboloid: n = 8.0 / res; break;
        default: n = (kPi / 2) / res; break;
    }
    long long k = std::max(1LL, std::llround(n));
    if ((to == Layout::latlong || to == Layout::paraboloid) && (k % 2)) ++k;
    return k;
}

void sampleBilinear(const Image& src, Layout from, const dvec3& w, float* rgb) {
    double sr;
    withSampler(src, from, [&](const auto& s) { s.sample(w, rgb, sr); });
}

Status convertInto(const Image& src, Layout from, Image& dst, Layout to, const ConvertOptions& opt) {
    if (Status st = checkLayoutSize(from, src.width, src.height); !st) return st;
    if (Status st = checkLayoutSize(to, dst.width, dst.height); !st) return st;
    if (src.channels < 3 || dst.channels < 3 || &src == &dst)
        return makeError("convert: source and destination must be distinct RGB(A) images");
    if (!(opt.oversample > 0) || opt.maxSubsamples < 1) return makeError("convert: bad sampling options");
    LayoutMap dm(to, dst.width, dst.height);
    TexelJob job{&dm, glm::transpose(opt.worldFromFile), opt.worldFromFile != dmat3(1.0), opt.oversample,
                 opt.maxSubsamples};
    const int outC = dst.channels;
    // rough cost per row: one tap per texel, more when downsampling
    double ratio = std::max(1.0, double(src.pixelCount()) / double(dst.pixelCount()));
    withSampler(src, from, [&](const auto& s) {
        parallelRows(dst.height, dst.width * ratio * 2.0, opt.exec, [&](int j0, int j1) {
            for (int j = j0; j < j1; ++j) {
                float* row = dst.row(j);
                for (int i = 0; i < dst.width; ++i) convertTexel(s, job, to, i, j, row + i * outC, outC);
            }
        });
    });
    return okStatus();
}

Result<Image> convert(const Image& src, Layout from, Layout to, long long n, const ConvertOptions& opt) {
    if (Status st = checkLayoutSize(from, src.width, src.height); !st) return st.error();
    if (n == 0) n = defaultSizeParameter(from, src.width, src.height, to);
    Result<ImageSize> size = layoutImageSize(to, n);
    if (!size) return size.error();
    Image dst(size->width, size->height, hasEmptyTexels(to) ? 4 : 3);
    if (Status st = convertInto(src, from, dst, to, opt); !st) return st.error();
    return dst;
}

}  // namespace ibl
