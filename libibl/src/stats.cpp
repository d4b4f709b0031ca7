// Pixel validation and repair, and probe statistics (ibl/stats.h).
//
// Every reduction runs over rows in parallel (TBB), keeps one partial result
// per row in double precision and combines the rows in row order at the end,
// so results do not depend on the thread count and no float is ever
// accumulated atomically.
#include "ibl/stats.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <tbb/blocked_range.h>
#include "parallel.h"
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "maps.h"

namespace ibl {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();


bool isBad(float x) { return !std::isfinite(x) || x < 0.0f; }
using detail::luminance;
bool finiteRgb(const float* p) { return std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]); }

// ---- scan -------------------------------------------------------------------

PixelScan scanRow(const Image& img, int j) {
    PixelScan s;
    const float* p = img.row(j);
    for (int i = 0; i < img.width; ++i, p += img.channels) {
        bool nonFinite = false;
        for (int c = 0; c < 3; ++c) {
            float x = p[c];
            if (std::isnan(x)) {
                ++s.nan;
                nonFinite = true;
            } else if (std::isinf(x)) {
                ++s.inf;
                nonFinite = true;
            } else {
                if (x < 0.0f) {
                    ++s.negative;
                    s.mostNegative = std::min(s.mostNegative, double(x));
                }
                if (std::fpclassify(x) == FP_SUBNORMAL) ++s.denormal;
            }
        }
        if (nonFinite && s.firstNonFiniteI < 0) {
            s.firstNonFiniteI = i;
            s.firstNonFiniteJ = j;
        }
    }
    return s;
}

// Combines b (a later row) into a.
void mergeScan(PixelScan& a, const PixelScan& b) {
    a.nan += b.nan;
    a.inf += b.inf;
    a.negative += b.negative;
    a.denormal += b.denormal;
    a.mostNegative = std::min(a.mostNegative, b.mostNegative);
    if (a.firstNonFiniteI < 0 && b.firstNonFiniteI >= 0) {
        a.firstNonFiniteI = b.firstNonFiniteI;
        a.firstNonFiniteJ = b.firstNonFiniteJ;
    }
}

// ---- repair -----------------------------------------------------------------

// Largest finite |x| over the RGB values (0 if there is none).
double largestFiniteMagnitude(const Image& img, const ExecOptions& exec) {
    std::vector<double> rowMax(img.height, 0.0);
    detail::parallelEachRow(img.height, exec, [&](int j) {
        const float* p = img.row(j);
        double m = 0.0;
        for (int i = 0; i < img.width; ++i, p += img.channels)
            for (int c = 0; c < 3; ++c)
                if (std::isfinite(p[c])) m = std::max(m, double(std::fabs(p[c])));
        rowMax[j] = m;
    });
    return *std::max_element(rowMax.begin(), rowMax.end());
}

// Mean of the good (finite, non-negative) values of channel c in the 3x3
// neighbourhood of (i, j), clamped at the image border; 0 if none is good.
float box3Mean(const Image& src, int i, int j, int c) {
    double sum = 0.0;
    int n = 0;
    for (int y = std::max(0, j - 1); y <= std::min(src.height - 1, j + 1); ++y)
        for (int x = std::max(0, i - 1); x <= std::min(src.width - 1, i + 1); ++x) {
            float v = src.at(x, y)[c];
            if (!isBad(v)) {
                sum += v;
                ++n;
            }
        }
    return n > 0 ? float(sum / n) : 0.0f;
}

void repairValues(Image& img, BadPixelPolicy policy, const ExecOptions& exec) {
    const float largest = policy == BadPixelPolicy::abs ? float(largestFiniteMagnitude(img, exec)) : 0.0f;
    Image src;
    if (policy == BadPixelPolicy::box3) src = img;  // neighbours are read before any repair
    detail::parallelEachRow(img.height, exec, [&](int j) {
        float* p = img.row(j);
        for (int i = 0; i < img.width; ++i, p += img.channels)
            for (int c = 0; c < 3; ++c) {
                float& x = p[c];
                if (!isBad(x)) continue;
                switch (policy) {
                    case BadPixelPolicy::black: x = 0.0f; break;
                    case BadPixelPolicy::abs: x = std::isnan(x) ? 0.0f : std::isinf(x) ? largest : -x; break;
                    case BadPixelPolicy::box3: x = box3Mean(src, i, j, c); break;
                    case BadPixelPolicy::error: break;
                }
            }
    });
}

// ---- statistics ---------------------------------------------------------------

struct RowStats {
    std::array<double, 3> min{}, max{}, integral{};
    double lum = 0.0, solidAngle = 0.0, peakLum = -1.0, minPositiveLum = 0.0;
    bool any = false;
};

RowStats statsRow(const Image& img, const LayoutMap& map, int j) {
    RowStats r;
    r.min.fill(std::numeric_limits<double>::infinity());
    r.max.fill(-std::numeric_limits<double>::infinity());
    r.minPositiveLum = std::numeric_limits<double>::infinity();
    // A latlong row shares one solid angle (computed once: sin per texel was
    // a fifth of `ibl info`'s time).
    const bool byRow = map.layout() == Layout::latlong;
    const double rowSr = byRow ? map.texelSolidAngle(0, j) : 0.0;
    for (int i = 0; i < img.width; ++i) {
        const double sr = byRow ? rowSr : map.texelSolidAngle(i, j);
        const float* p = img.at(i, j);
        if (!(sr > 0.0) || !finiteRgb(p)) continue;
        r.any = true;
        for (int c = 0; c < 3; ++c) {
            r.min[c] = std::min(r.min[c], double(p[c]));
            r.max[c] = std::max(r.max[c], double(p[c]));
            r.integral[c] += p[c] * sr;
        }
        double y = luminance(p);
        r.lum += y * sr;
        r.solidAngle += sr;
        r.peakLum = std::max(r.peakLum, y);
        if (y > 0.0) r.minPositiveLum = std::min(r.minPositiveLum, y);
    }
    return r;
}

void mergeStats(RowStats& a, const RowStats& b) {
    for (int c = 0; c < 3; ++c) {
        a.min[c] = std::min(a.min[c], b.min[c]);
        a.max[c] = std::max(a.max[c], b.max[c]);
        a.integral[c] += b.integral[c];
    }
    a.lum += b.lum;
    a.solidAngle += b.solidAngle;
    a.peakLum = std::max(a.peakLum, b.peakLum);
    a.minPositiveLum = std::min(a.minPositiveLum, b.minPositiveLum);
    a.any = a.any || b.any;
}

struct RowBright {
    dvec3 direction{0, 0, 0};  // sum of sr * w
    double solidAngle = 0.0, lum = 0.0;
};

// Texels with luminance >= threshold: their solid-angle-weighted direction
// sum, solid angle and luminance integral. A texel whose centre holds no
// data (a sliver at a disc rim) adds its energy but no direction.
RowBright brightRow(const Image& img, const LayoutMap& map, int j, double threshold) {
    RowBright r;
    for (int i = 0; i < img.width; ++i) {
        const float* p = img.at(i, j);
        if (!finiteRgb(p)) continue;
        double y = luminance(p);
        if (y < threshold) continue;
        double sr = map.texelSolidAngle(i, j);
        if (!(sr > 0.0)) continue;
        dvec3 w;
        if (map.texelDirection(i, j, w)) r.direction += sr * w;
        r.solidAngle += sr;
        r.lum += y * sr;
    }
    return r;
}

}  // namespace

// ---- public -------------------------------------------------------------------

PixelScan scanPixels(const Image& img) { return scanPixels(img, ExecOptions{}); }
PixelScan scanPixels(const Image& img, const ExecOptions& exec) {
    std::vector<PixelScan> rows(std::max(0, img.height));
    detail::parallelEachRow(img.height, exec, [&](int j) { rows[j] = scanRow(img, j); });
    PixelScan all;
    for (const PixelScan& r : rows) mergeScan(all, r);
    return all;
}

std::optional<BadPixelPolicy> parseBadPixelPolicy(std::string_view name) {
    return parseEnum(kBadPixelPolicyNames, name);
}

Status repairPixels(Image& img, BadPixelPolicy policy, const PixelScan& scan) {
    return repairPixels(img, policy, scan, ExecOptions{});
}
Status repairPixels(Image& img, BadPixelPolicy policy, const PixelScan& scan, const ExecOptions& exec) {
    if (policy == BadPixelPolicy::error) {
        if (scan.clean()) return okStatus();
        return makeError(std::to_string(scan.nan) + " NaN and " + std::to_string(scan.inf) +
                         " Inf values, first at pixel (" + std::to_string(scan.firstNonFiniteI) + ", " +
                         std::to_string(scan.firstNonFiniteJ) + ")");
    }
    if (scan.clean() && scan.negative == 0) return okStatus();
    repairValues(img, policy, exec);
    return okStatus();
}

std::array<double, 3> sphereIntegral(const Image& img, Layout layout) {
    return sphereIntegral(img, layout, ExecOptions{});
}
std::array<double, 3> sphereIntegral(const Image& img, Layout layout, const ExecOptions& exec) {
    if (img.channels < 3 || !checkLayoutSize(layout, img.width, img.height).ok()) return {kNaN, kNaN, kNaN};
    LayoutMap map(layout, img.width, img.height);
    std::vector<std::array<double, 3>> rows(img.height);
    detail::parallelEachRow(img.height, exec, [&](int j) {
        std::array<double, 3> s{};
        for (int i = 0; i < img.width; ++i) {
            double sr = map.texelSolidAngle(i, j);
            if (!(sr > 0.0)) continue;
            const float* p = img.at(i, j);
            for (int c = 0; c < 3; ++c) s[c] += p[c] * sr;
        }
        rows[j] = s;
    });
    std::array<double, 3> all{};
    for (const auto& r : rows)
        for (int c = 0; c < 3; ++c) all[c] += r[c];
    return all;
}

ProbeInfo analyzeProbe(const Image& img, Layout layout) { return analyzeProbe(img, layout, ExecOptions{}); }
ProbeInfo analyzeProbe(const Image& img, Layout layout, const ExecOptions& exec) {
    ExecOptions quiet = exec;  // only the main pass reports progress
    quiet.progress = nullptr;
    ProbeInfo info;
    info.scan = scanPixels(img, quiet);
    if (img.channels < 3 || !checkLayoutSize(layout, img.width, img.height).ok()) {
        info.integral = info.mean = info.min = info.max = {kNaN, kNaN, kNaN};
        info.luminanceIntegral = info.solidAngleSum = kNaN;
        return info;
    }
    LayoutMap map(layout, img.width, img.height);
    std::vector<RowStats> rows(img.height);
    detail::parallelEachRow(img.height, exec, [&](int j) { rows[j] = statsRow(img, map, j); });
    RowStats all = rows[0];
    for (int j = 1; j < img.height; ++j) mergeStats(all, rows[j]);
    if (!all.any) return info;

    info.min = all.min;
    info.max = all.max;
    info.integral = all.integral;
    for (int c = 0; c < 3; ++c) info.mean[c] = all.integral[c] / all.solidAngle;
    info.luminanceIntegral = all.lum;
    info.solidAngleSum = all.solidAngle;
    if (all.peakLum <= 0.0) return info;
    info.dynamicRange = all.peakLum / all.minPositiveLum;

    std::vector<RowBright> bright(img.height);
    const double threshold = 0.5 * all.peakLum;
    detail::parallelEachRow(img.height, quiet, [&](int j) { bright[j] = brightRow(img, map, j, threshold); });
    RowBright b;
    for (const RowBright& r : bright) {
        b.direction += r.direction;
        b.solidAngle += r.solidAngle;
        b.lum += r.lum;
    }
    double len = std::sqrt(b.direction.x * b.direction.x + b.direction.y * b.direction.y +
                           b.direction.z * b.direction.z);
    if (len > 0.0) info.brightestDirection = b.direction / len;
    info.brightestSolidAngle = b.solidAngle;
    info.brightestEnergyFraction = all.lum > 0.0 ? b.lum / all.lum : 0.0;
    return info;
}

}  // namespace ibl
