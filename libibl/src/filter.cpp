// Prefiltering: the public API of ibl/filter.h, --report, chrome maps and
// mip chains over the quadrature of filter_quadrature.h (design notes
// there) and the split path of filter_fast.h.
#include "ibl/filter.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
#include <optional>
#include <random>
#include <span>
#include <vector>

#include <tbb/task_group.h>

#include "ibl/convert.h"
#include "ibl/memory.h"
#include "ibl/stats.h"
#include "area_reference.h"
#include "maps.h"
#include "parallel.h"
#include "sampler.h"
#include "filter_fast.h"

namespace ibl {

namespace {

using namespace fq;

Status validate(const Image& src, Layout from, const FilterOptions& o) {
    if (src.empty() || src.channels < 3) return makeError("filter: empty source image");
    if (auto s = checkLayoutSize(from, src.width, src.height); !s) return s.error();
    auto bad = [](const std::string& what, double v) {
        char buf[160];
        std::snprintf(buf, sizeof buf, "filter: %s %.9g is out of range", what.c_str(), v);
        return makeError(buf);
    };
    const FilterKernelRow& row = filterKernelRow(o.kernel);
    if (row.parameter && !filterParameterInRange(row, o.*row.parameter))
        return bad(std::string(row.name) + " " + row.parameterText + " (" + filterParameterRangeText(row) + ")",
                   o.*row.parameter);
    if (o.kernel == FilterKernel::chrome) {
        const ChromeOptions& c = o.chrome;
        if (!(c.lightThreshold > 0 && std::isfinite(c.lightThreshold)))
            return bad("chrome light threshold (> 0)", c.lightThreshold);
        if (!(c.horizon.widthDeg > 0 && c.horizon.widthDeg <= 90))
            return bad("chrome horizon width (0, 90] degrees", c.horizon.widthDeg);
        for (double v : {c.horizon.sky[0], c.horizon.sky[1], c.horizon.sky[2], c.horizon.ground[0],
                         c.horizon.ground[1], c.horizon.ground[2]})
            if (!(v >= 0 && std::isfinite(v))) return bad("chrome horizon colour value (>= 0)", v);
    }
    if (!(o.levelFraction > 0)) return bad("levelFraction", o.levelFraction);
    // NaN/Inf texels are skipped; a source with nothing else would give an
    // all-zero map that reads as a black probe.
    if (const PixelScan scan = scanPixels(src); scan.nan + scan.inf == 3 * src.pixelCount())
        return makeError("filter: every value of the source is NaN or Inf; nothing to filter");
    return okStatus();
}

// The zero-width limit (a kernel narrower than the output texel, p > 0):
// the area average of every texel wider than half a source texel, on a
// grid of 4 sub-samples per source texel, no single-tap shortcut
// (ConvertOptions). It averages the bilinear reconstruction, which near
// 1:1 is not the average of the source texels the report measures against
// (figures: docs/filtering.md, "What a texel holds").
ConvertOptions zeroWidthConvertOptions(const ExecOptions& exec) {
    ConvertOptions co;
    co.exec = exec;
    co.singleTap = 0.5;
    co.smoothSingleTap = 0.5;
    co.oversample = 4.0;
    return co;
}

// The fast path converts (the zero-width limit, the texel's area average)
// a lobe narrower than this many mean output texels, and filters wider ones
// with texel averages (referenceSubsamples). At a lobe ~1 texel wide the
// zero-width limit is no longer close: a chain's p = 0.25 at 16^2 (0.89
// texels) was 27% of a texel's luminance off next to sunrise's sun, since
// the lobe spreads the sun over its neighbours and the area average does not.
constexpr double kConvertBelowTexels = 0.75;

// The texel average the report measures against (CONVENTIONS.md: a texel
// holds the filtered function averaged over it): the centre value when the
// kernel is at least 2 mean output texels wide (the average then differs
// from it by ~ (h / w)^2 / 24 of the curvature term), else the average over
// sub x sub sub-texels of spacing <= w / 2 (at most 4 x 4).
int referenceSubsamples(double widthRad, double texelRad) {
    if (widthRad >= 2.0 * texelRad) return 1;
    return std::clamp(static_cast<int>(std::ceil(2.0 * texelRad / widthRad)), 2, 4);
}

double meanTexelRad(const LayoutMap& map) {
    long long valid = 0;
    if (!hasEmptyTexels(map.layout())) {  // every texel holds data (cubes, latlong, octahedral)
        valid = static_cast<long long>(map.width()) * map.height();
    } else {
        for (int j = 0; j < map.height(); ++j)
            for (int i = 0; i < map.width(); ++i) valid += map.texelValid(i, j) ? 1 : 0;
    }
    return std::sqrt(4.0 * kPiD / static_cast<double>(std::max<long long>(valid, 1)));
}

// The average of f (f(w, rgb): 3 values at unit direction w) over output
// texel (i, j): sub x sub midpoints weighted by the layout's Jacobian;
// sub-samples where f is not finite are left out.
template <class Fn>
void texelAverage(const LayoutMap& out, int i, int j, int sub, Fn&& f, double* rgb) {
    double num[3] = {0, 0, 0}, den = 0;
    for (int b = 0; b < sub; ++b)
        for (int a = 0; a < sub; ++a) {
            const double u = (i + (a + 0.5) / sub) / out.width(), v = (j + (b + 0.5) / sub) / out.height();
            dvec3 w;
            if (!out.toDirection(u, v, w)) continue;
            const double jw = out.jacobian(u, v);
            if (!(jw > 0)) continue;
            double value[3];
            f(glm::normalize(w), value);
            if (!(std::isfinite(value[0]) && std::isfinite(value[1]) && std::isfinite(value[2]))) continue;
            for (int c = 0; c < 3; ++c) num[c] += jw * value[c];
            den += jw;
        }
    for (int c = 0; c < 3; ++c) rgb[c] = den > 0 ? num[c] / den : 0.0;
}

// The quadrature averaged over output texel (i, j).
void quadratureTexelAverage(const std::vector<Ring>& rings, const LayoutMap& out, int i, int j, int sub,
                            const Kernel& kern, double* rgb) {
    texelAverage(out, i, j, sub, [&](const dvec3& w, double* f) { quadrature(rings, w, kern, f); }, rgb);
}

// Phong and Gauss take the split (see filter_fast.h) only where the rings
// cost more than its accuracy: more than kSplitMinEvaluations quadratures
// (valid output texels x texel-average sub-samples; 6 x 64^2: a 64^2 cube
// keeps the rings' 0.03-0.11% rms), and a probe whose texels are at most
// half the lobe wide (the parts are not normalised per direction like the
// rings' weights, which a lobe far narrower than the texels would
// underflow). Measured from the 1024 x 512 Blender probes: phong 64 at
// 256^2 15 s -> 2 s (forest, 0.08% rms), gauss 100 8.7 s -> 0.9 s (0.11%);
// at 128^2 on all eight phong 16 <= 0.51% rms, phong 64 <= 0.40%, gauss 100
// <= 0.18% (studio and night the worst), phong 1000 3.2 s -> 2.4 s.
constexpr double kSplitMinEvaluations = 6.0 * 64 * 64;
bool splitPaysForPhongGauss(const Image& src, Layout from, const FilterOptions& o, double width, double outTexelRad) {
    const KernelWeight form = filterKernelRow(o.kernel).weight;
    if (form != KernelWeight::power && form != KernelWeight::exponential) return false;
    const int sub = referenceSubsamples(width, outTexelRad);
    const double evaluations = 4.0 * kPiD / (outTexelRad * outTexelRad) * sub * sub;
    return evaluations > kSplitMinEvaluations && maxTexelRad(src, from) <= 0.5 * width;
}

// The memory a filter needs, estimated before any of it is allocated (an
// upper bound): the output, and unless a shared cache already holds them the
// source's pyramid (4/3 of the source image) and a quadrature level at the
// source's resolution (kLevelBytesPerTexel: x, y, z, solid angle, r, g, b
// in double, the texel index).
constexpr double kLevelBytesPerTexel = 7 * sizeof(double) + sizeof(int);
Status checkFilterMemory(const Image& src, const ImageSize& out, Layout to, bool cached) {
    const double outBytes = double(out.width) * out.height * (hasEmptyTexels(to) ? 4 : 3) * sizeof(float);
    const double srcTexels = double(src.width) * src.height;
    const double sourceBytes = cached ? 0.0 : srcTexels * (4.0 / 3.0 * src.channels * sizeof(float) + kLevelBytesPerTexel);
    return checkAllocation(outBytes + sourceBytes,
                           "filter: the " + std::to_string(out.width) + " x " + std::to_string(out.height) + " " +
                               layoutName(to) + " output and the source's pyramid",
                           "a smaller output (--size) or a smaller probe lowers it");
}

// shared: the source's pyramid cache (fast method; null = a local one), so
// the levels of a mip chain build it once.
Result<Image> filterImpl(const Image& src, Layout from, Layout to, long long n, const FilterOptions& o, Plan& plan,
                         LevelCache* shared = nullptr) {
    if (auto s = validate(src, from, o); !s) return s.error();
    if (n == 0) n = defaultSizeParameter(from, src.width, src.height, to);
    auto size = layoutImageSize(to, n);
    if (!size) return size.error();
    if (Status s = checkFilterMemory(src, *size, to, shared != nullptr); !s) return s.error();
    LayoutMap outMap(to, size->width, size->height);
    const double width = filterKernelWidthRad(o);
    const double outTexelRad = meanTexelRad(outMap);
    if (o.method == FilterMethod::fast) {
        // kernel narrower than kConvertBelowTexels output texels (mean
        // angular size): the area average
        if (width < kConvertBelowTexels * outTexelRad) {
            plan.path = "convert";
            return convert(src, from, to, n, zeroWidthConvertOptions(o.exec));
        }
    }
    if (o.method == FilterMethod::fast && kCoreWidths * width <= kMaxSplitRad &&
        (filterKernelRow(o.kernel).weight == KernelWeight::ggx ||
         splitPaysForPhongGauss(src, from, o, width, outTexelRad))) {
        std::optional<LevelCache> local;
        LevelCache& cache = shared ? *shared : local.emplace(src, from, o.exec);
        return filterSplit(cache, outMap, hasEmptyTexels(to) ? 4 : 3, o, width, outTexelRad,
                           referenceSubsamples(width, outTexelRad), plan);
    }
    std::vector<Level> levels;
    std::optional<LevelCache> local;
    std::vector<Ring> rings;
    const Kernel kern = makeKernel(o);
    if (o.method == FilterMethod::fast) {
        const double support = std::acos(std::clamp(supportCos(o), -1.0, 1.0));
        LevelCache& cache = shared ? *shared : local.emplace(src, from, o.exec);
        rings = fastRings(cache, width, support, o);
        plan.level = cache.indexOf(rings.front().level);
        plan.rings = static_cast<int>(rings.size());
    } else {
        levels.push_back(buildLevel(src, from, false, o.exec));
        rings = referenceRings(levels.front());
    }
    // a kernel under 2 output texels wide: texel averages (referenceSubsamples)
    const int sub = referenceSubsamples(width, outTexelRad);
    if (sub > 1) plan.subsamples = sub;
    Image dst(size->width, size->height, hasEmptyTexels(to) ? 4 : 3);
    detail::parallelEachRow(size->height, o.exec, [&](int j) {
        for (int i = 0; i < size->width; ++i) {
            dvec3 m;
            float* p = dst.at(i, j);
            if (!outMap.texelValid(i, j) || !outMap.texelDirection(i, j, m)) continue;
            double v[3];
            if (sub == 1) quadrature(rings, glm::normalize(m), kern, v);
            else quadratureTexelAverage(rings, outMap, i, j, sub, kern, v);
            for (int c = 0; c < 3; ++c) p[c] = static_cast<float>(v[c]);
            if (dst.channels == 4) p[3] = 1.0f;
        }
    });
    return dst;
}

FilterReport startReport(const FilterOptions& opt, const Plan& plan, double filterSeconds) {
    FilterReport rep;
    rep.kernel = opt.kernel;
    rep.method = opt.method;
    rep.path = plan.path;
    rep.level = plan.level;
    rep.rings = plan.rings;
    rep.seconds = filterSeconds;
    return rep;
}

// Where the report measures: every valid texel of maps up to
// kReportEveryTexel texels (a 64^2-face cube); on larger maps, `directions`
// random texels (fixed seed), a stratified grid of about kReportGrid texels,
// and the texels where the result is hardest to get right: the brightest
// (next to lights) and those of the largest relative step to a neighbour
// (edges of bright regions, where the fast path's rings and split change).
constexpr long long kReportEveryTexel = 6LL * 64 * 64;
constexpr int kReportGrid = 2048;
constexpr int kReportHardest = 128;

std::vector<std::pair<int, int>> reportTexels(const Image& img, const LayoutMap& outMap, int directions,
                                               std::string& sampling) {
    std::vector<std::pair<int, int>> texels;
    long long valid = 0;
    // measurable: holds data and has a centre direction (a disc rim texel
    // whose centre lies outside the disc has none)
    auto measurable = [&](int i, int j) {
        dvec3 m;
        return outMap.texelValid(i, j) && outMap.texelDirection(i, j, m);
    };
    for (int j = 0; j < img.height; ++j)
        for (int i = 0; i < img.width; ++i) valid += measurable(i, j);
    if (valid <= kReportEveryTexel) {
        sampling = "every texel";
        for (int j = 0; j < img.height; ++j)
            for (int i = 0; i < img.width; ++i)
                if (measurable(i, j)) texels.push_back({i, j});
        return texels;
    }
    sampling = "random, stratified and hardest texels";
    std::mt19937_64 rng(0x1b1f17e5ULL);
    std::uniform_int_distribution<int> ui(0, img.width - 1), uj(0, img.height - 1);
    for (int got = 0, tries = 0; got < directions && tries < directions * 1000; ++tries) {
        const int i = ui(rng), j = uj(rng);
        if (measurable(i, j)) texels.push_back({i, j}), ++got;
    }
    const int stride = std::max(1, static_cast<int>(std::sqrt(double(valid) / kReportGrid)));
    for (int j = stride / 2; j < img.height; j += stride)
        for (int i = stride / 2; i < img.width; i += stride)
            if (measurable(i, j)) texels.push_back({i, j});
    // brightest and steepest texels of the result
    auto lum = [&](int i, int j) { return detail::luminance(img.at(i, j)); };
    std::vector<std::pair<double, int>> bright, steep;
    for (int j = 0; j < img.height; ++j)
        for (int i = 0; i < img.width; ++i) {
            if (!measurable(i, j)) continue;
            const double l = lum(i, j);
            double step = 0;
            if (i + 1 < img.width && outMap.texelValid(i + 1, j)) step = std::max(step, std::fabs(lum(i + 1, j) - l));
            if (j + 1 < img.height && outMap.texelValid(i, j + 1)) step = std::max(step, std::fabs(lum(i, j + 1) - l));
            const int k = j * img.width + i;
            bright.push_back({l, k});
            steep.push_back({step / std::max(l, 1e-30), k});
        }
    for (auto* v : {&bright, &steep}) {
        const std::size_t n = std::min<std::size_t>(kReportHardest, v->size());
        std::partial_sort(v->begin(), v->begin() + n, v->end(), std::greater<>());
        for (std::size_t k = 0; k < n; ++k) texels.push_back({(*v)[k].second % img.width, (*v)[k].second / img.width});
    }
    std::sort(texels.begin(), texels.end());
    texels.erase(std::unique(texels.begin(), texels.end()), texels.end());
    return texels;
}

// Relative errors of img at the report's texels against ref(i, j, m, rgb)
// (evaluated in parallel; ref must be thread-safe); fills the error fields
// of rep. Relative to max(|ref|, floor) with floor = 1e-4 of the rms |ref|
// over the measured texels: where the reference is ~0 (a black sky beside a
// light, where the fast path's support ends) an absolute error of a
// ten-thousandth of the map's level is not a 100% error. The per-channel
// maximum is relative to the texel's luminance, floored at 1e-4 of the mean
// luminance over the measured texels.
template <class RefFn>
void measure(const Image& img, Layout to, int directions, const ExecOptions& exec, FilterReport& rep, RefFn&& ref) {
    const auto t1 = std::chrono::steady_clock::now();
    const LayoutMap outMap(to, img.width, img.height);
    const std::vector<std::pair<int, int>> texels = reportTexels(img, outMap, directions, rep.sampling);
    const int n = static_cast<int>(texels.size());
    std::vector<std::array<double, 3>> want(texels.size());
    ExecOptions quiet = exec;
    quiet.progress = nullptr;  // the filter's progress has already reached 1
    detail::parallelEachRow(n, quiet, [&](int k) {
        dvec3 m;
        outMap.texelDirection(texels[k].first, texels[k].second, m);
        ref(texels[k].first, texels[k].second, glm::normalize(m), want[k].data());
    });
    double norm2 = 0, lumSum = 0;
    for (const auto& w : want) {
        norm2 += w[0] * w[0] + w[1] * w[1] + w[2] * w[2];
        lumSum += std::fabs(detail::luminance(w.data()));
    }
    const double floorNorm = n > 0 ? 1e-4 * std::sqrt(norm2 / n) : 0.0;
    const double floorLum = n > 0 ? 1e-4 * lumSum / n : 0.0;
    double sum2 = 0;
    for (int k = 0; k < n; ++k) {
        const float* p = img.at(texels[k].first, texels[k].second);
        const auto& w = want[k];
        double dn = 0, rn = 0, dmax = 0;
        for (int c = 0; c < 3; ++c) {
            dn += (p[c] - w[c]) * (p[c] - w[c]);
            rn += w[c] * w[c];
            dmax = std::max(dmax, std::fabs(p[c] - w[c]));
        }
        const double denom = std::max(std::sqrt(rn), floorNorm);
        const double rel = denom > 0 ? std::sqrt(dn) / denom : (dn > 0 ? 1.0 : 0.0);
        const double lumW = std::max(std::fabs(detail::luminance(w.data())), floorLum);
        const double relC = lumW > 0 ? dmax / lumW : (dmax > 0 ? 1.0 : 0.0);
        sum2 += rel * rel;
        if (rel > rep.maxRelError) {
            rep.maxRelError = rel;
            rep.maxAt = {texels[k].first, texels[k].second};
        }
        rep.maxChannelRelError = std::max(rep.maxChannelRelError, relC);
    }
    rep.directions = n;
    rep.rmsRelError = n > 0 ? std::sqrt(sum2 / n) : 0.0;
    rep.referenceSeconds = seconds(t1);
}

// The sub-sample grid (per axis) of the midpoint area-average reference:
// at most half a mean source texel apart, at least 16 and at most 128 (a
// 16^2 cube texel from a 1024 x 512 latlong spans ~24 source texels: a
// fixed 16 x 16 grid aliased the reference). Computed once per map
// (meanTexelRad scans layouts with empty texels).
int areaAverageGrid(const Image& src, Layout from, const LayoutMap& out) {
    const double ratio = meanTexelRad(out) / meanTexelRad(LayoutMap(from, src.width, src.height));
    return std::clamp(static_cast<int>(std::ceil(2.0 * ratio)), 16, 128);
}

// The area average of the piecewise-constant source (each source texel
// constant over its own solid angle, CONVENTIONS.md's box filter) over
// output texel (i, j) by a grid x grid midpoint rule: each sub-sample takes
// the source texel that holds its direction, weighted by the output
// layout's Jacobian. For the layout pairs area_reference.h does not do
// exactly; a source texel edge along a grid row puts up to half a row of
// the texel on the wrong side.
void nearestTexelAverage(const Image& src, const LayoutMap& in, const LayoutMap& out, int i, int j, int grid,
                         double* rgb) {
    texelAverage(
        out, i, j, grid,
        [&](const dvec3& w, double* v) {
            const dvec2 uv = in.toUv(w);
            const int x = std::clamp(static_cast<int>(std::floor(uv.x * in.width())), 0, in.width() - 1);
            const int y = std::clamp(static_cast<int>(std::floor(uv.y * in.height())), 0, in.height() - 1);
            const float* p = src.at(x, y);
            for (int c = 0; c < 3; ++c) v[c] = p[c];
        },
        rgb);
}

// Measures a conversion img (layout `to`, from src of layout `from`, no
// rotation) against its definition, the area average of the
// piecewise-constant source: exact where area_reference.h supports the
// pair (cube outputs from latlong or cube sources), else the midpoint
// rule above. rep.reference says which.
void measureConversion(const Image& src, Layout from, const Image& img, Layout to, int directions,
                       const ExecOptions& exec, FilterReport& rep) {
    const LayoutMap inMap(from, src.width, src.height), outMap(to, img.width, img.height);
    const int grid = areaAverageGrid(src, from, outMap);
    const bool exact = detail::exactBoxSupported(from, to);
    rep.reference = exact ? std::string("exact area average of the source texels")
                          : "area average, " + std::to_string(grid) + "x" + std::to_string(grid) + " midpoint grid";
    measure(img, to, directions, exec, rep, [&](int i, int j, const dvec3&, double* ref) {
        if (exact && detail::exactBoxTexelAverage(src, from, to, img.width, img.height, dmat3(1.0), i, j, ref))
            return;
        nearestTexelAverage(src, inMap, outMap, i, j, grid, ref);
    });
}

}  // namespace

std::optional<FilterKernel> parseFilterKernel(std::string_view s) {
    for (const FilterKernelRow& row : kFilterKernels)
        if (s == row.name) return row.kernel;
    return std::nullopt;
}
const char* filterKernelName(FilterKernel k) { return filterKernelRow(k).name; }

bool filterParameterInRange(const FilterKernelRow& row, double v) {
    return v > 0 && std::isfinite(v) && v <= row.parameterMax;
}
std::string filterParameterRangeText(const FilterKernelRow& row) {
    if (row.parameterMax == kUnboundedParameter) return "> 0";
    char buf[64];
    std::snprintf(buf, sizeof buf, "(0, %g]", row.parameterMax);
    return buf;
}

namespace {
// "a", "a or b", "a, b or c"
std::string joinNames(const std::vector<const char*>& names) {
    std::string s;
    for (std::size_t k = 0; k < names.size(); ++k) {
        if (k > 0) s += k + 1 == names.size() ? " or " : ", ";
        s += names[k];
    }
    return s;
}
}  // namespace

std::string filterKernelNameList(const std::function<bool(const FilterKernelRow&)>& keep) {
    std::vector<const char*> names;
    for (const FilterKernelRow& row : kFilterKernels)
        if (!keep || keep(row)) names.push_back(row.name);
    return joinNames(names);
}
std::string mipChainKernelList() {
    std::vector<const char*> names;
    for (KernelMip mip : {KernelMip::roughness, KernelMip::matchedWidth})
        for (const FilterKernelRow& row : kFilterKernels)
            if (row.mip == mip) names.push_back(row.name);
    return joinNames(names);
}
std::optional<FilterMethod> parseFilterMethod(std::string_view s) { return parseEnum(kFilterMethodNames, s); }
const char* filterMethodName(FilterMethod m) { return enumName(kFilterMethodNames, m); }

double filterKernelWidthRad(const FilterOptions& o) {
    const FilterKernelRow& row = filterKernelRow(o.kernel);
    switch (row.weight) {
        case KernelWeight::power:
        case KernelWeight::exponential: return 1.0 / std::sqrt(o.*row.parameter);
        case KernelWeight::ggx: {
            const double p = o.*row.parameter;
            return 2.0 * p * p * std::sqrt(std::sqrt(2.0) - 1.0);
        }
        case KernelWeight::cosine: return 1.0;
    }
    return 1.0;
}

std::string filterParameterText(const FilterOptions& o) {
    const FilterKernelRow& row = filterKernelRow(o.kernel);
    if (!row.parameter) return "";
    char buf[64];
    std::snprintf(buf, sizeof buf, "%s=%.9g", row.parameterKey, o.*row.parameter);
    std::string text = buf;
    if (o.kernel != FilterKernel::chrome) return text;
    const ChromeHorizon& h = o.chrome.horizon;
    std::snprintf(buf, sizeof buf, " threshold=%.9g", o.chrome.lightThreshold);
    text += buf;
    if (h.sky != h.ground || h.sky != std::array<double, 3>{0, 0, 0}) {
        char more[160];
        std::snprintf(more, sizeof more, " sky=%g,%g,%g ground=%g,%g,%g width=%g", h.sky[0], h.sky[1], h.sky[2],
                      h.ground[0], h.ground[1], h.ground[2], h.widthDeg);
        text += more;
    }
    return text;
}

std::string FilterReport::toJson() const {
    char buf[512];
    std::snprintf(buf, sizeof buf,
                  "{\"kernel\": \"%s\", \"rms_rel_error\": %.6g, \"max_rel_error\": %.6g, \"directions\": %d, "
                  "\"seconds\": %.6g, \"method\": \"%s\", \"path\": \"%s\", \"level\": %d, "
                  "\"reference_seconds\": %.6g, \"rings\": %d",
                  filterKernelName(kernel), rmsRelError, maxRelError, directions, seconds, filterMethodName(method),
                  path.c_str(), level, referenceSeconds, rings);
    std::string json = buf;
    std::snprintf(buf, sizeof buf, ", \"max_channel_rel_error\": %.6g, \"max_at\": [%d, %d]", maxChannelRelError,
                  maxAt.first, maxAt.second);
    json += buf;
    if (!sampling.empty()) json += ", \"sampling\": \"" + sampling + "\"";
    if (!reference.empty()) json += ", \"reference\": \"" + reference + "\"";
    if (mipLevel >= 0) {
        std::snprintf(buf, sizeof buf, ", \"mip_level\": %d, \"roughness\": %.9g, \"parameter\": \"%s\"", mipLevel,
                      roughness, parameter.c_str());
        json += buf;
    }
    return json + "}";
}

struct FilterReference::Impl {
    Level all;  // every texel, or the picked pyramid level (the rings point here)
    std::vector<Ring> rings;
    Kernel kern;
    bool chrome = false;
    ChromeHorizon horizon;
    int level = 0;
};

Result<FilterReference> FilterReference::create(const Image& src, Layout from, const FilterOptions& opt,
                                                double texelFraction) {
    if (auto s = validate(src, from, opt); !s) return s.error();
    if (!(texelFraction >= 0 && texelFraction <= 1)) return makeError("filter: texel fraction must be in [0, 1]");
    auto impl = std::make_shared<Impl>();
    FilterOptions blur = opt;
    std::optional<Image> lights;  // chrome: the lights the blur reads
    if (opt.kernel == FilterKernel::chrome) {
        auto l = chromeLights(src, from, opt.chrome.lightThreshold);
        if (!l) return l.error();
        lights = std::move(l.value());
        blur.kernel = FilterKernel::gauss;
        impl->chrome = true;
        impl->horizon = opt.chrome.horizon;
    }
    const Image& source = lights ? *lights : src;
    if (texelFraction > 0) {
        // the level is self-contained once built: keep it, drop the pyramid
        LevelCache cache(source, from, opt.exec);
        const Level* lv = cache.pick(texelFraction * filterKernelWidthRad(blur));
        impl->level = cache.indexOf(lv);
        impl->all = std::move(cache.own(lv));
    } else {
        impl->all = buildLevel(source, from, false, opt.exec);
    }
    impl->rings = referenceRings(impl->all);  // the shared Impl never moves
    impl->kern = makeKernel(blur);
    FilterReference r;
    r.impl_ = std::move(impl);
    return r;
}

int FilterReference::level() const { return impl_->level; }

void FilterReference::at(const dvec3& m, double* rgb) const {
    const dvec3 u = glm::normalize(m);
    quadrature(impl_->rings, u, impl_->kern, rgb);
    if (impl_->chrome) {
        const std::array<double, 3> g = chromeHorizonRadiance(impl_->horizon, u);
        for (int c = 0; c < 3; ++c) rgb[c] += g[c];
    }
}

Status filterReferenceAt(const Image& src, Layout from, const dvec3& m, const FilterOptions& opt, double* rgb) {
    auto ref = FilterReference::create(src, from, opt);
    if (!ref) return ref.error();
    ref.value().at(m, rgb);
    return okStatus();
}

// ---- chrome -----------------------------------------------------------------

std::array<double, 3> chromeHorizonRadiance(const ChromeHorizon& h, const dvec3& w) {
    const double y = glm::length(w) > 0 ? w.y / glm::length(w) : 0.0;
    const double t = std::clamp(0.5 + 0.5 * y / std::sin(h.widthDeg * kPiD / 180.0), 0.0, 1.0);
    const double s = t * t * (3.0 - 2.0 * t);
    return {h.ground[0] + (h.sky[0] - h.ground[0]) * s, h.ground[1] + (h.sky[1] - h.ground[1]) * s,
            h.ground[2] + (h.sky[2] - h.ground[2]) * s};
}

Result<Image> chromeLights(const Image& src, Layout from, double threshold, double* energyFraction) {
    if (src.empty() || src.channels < 3) return makeError("filter: empty source image");
    if (auto s = checkLayoutSize(from, src.width, src.height); !s) return s.error();
    if (!(threshold > 0 && std::isfinite(threshold))) return makeError("filter: chrome light threshold must be > 0");
    LayoutMap map(from, src.width, src.height);
    using detail::luminance;
    auto usable = [](const float* p) { return std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]); };
    double total = 0, area = 0;
    for (int j = 0; j < src.height; ++j)
        for (int i = 0; i < src.width; ++i) {
            const double sr = map.texelSolidAngle(i, j);
            if (!(sr > 0) || !usable(src.at(i, j))) continue;
            total += sr * luminance(src.at(i, j));
            area += sr;
        }
    const double cut = threshold * (area > 0 ? total / area : 0.0);
    Image lights(src.width, src.height, src.channels, 0.0f);
    double kept = 0;
    for (int j = 0; j < src.height; ++j)
        for (int i = 0; i < src.width; ++i) {
            const float* p = src.at(i, j);
            const double sr = map.texelSolidAngle(i, j);
            if (src.channels == 4) lights.at(i, j)[3] = p[3];
            if (!(sr > 0) || !usable(p) || !(luminance(p) >= cut) || !(cut > 0)) continue;
            std::copy_n(p, 3, lights.at(i, j));
            kept += sr * luminance(p);
        }
    if (energyFraction) *energyFraction = total > 0 ? kept / total : 0.0;
    return lights;
}

namespace {

// The chrome kernel: the lights, blurred by the normalised vMF lobe, plus
// the horizon gradient at each texel centre (see filter.h). The lights are
// few (texels >= threshold x mean), so the blur is the exact sum over them
// at full resolution, with the lobe's analytic normalisation
//     B(m) = sum_s L_s Omega_s k / (2 pi (1 - exp(-2k))) exp(k (m.w_s - 1)),
// whose integral over the sphere is exactly the lights' energy sum L_s Omega_s
// (a pyramid level would move a hot texel by up to half a coarse texel,
// a relative error of k sin(theta) h / 2 in the lobe's tail). Cost: output
// texels x light texels.
Result<FilterResult> filterChrome(const Image& src, Layout from, Layout to, long long n, const FilterOptions& opt,
                                  bool report, int directions) {
    if (auto s = validate(src, from, opt); !s) return s.error();
    const auto t0 = std::chrono::steady_clock::now();
    auto lights = chromeLights(src, from, opt.chrome.lightThreshold);
    if (!lights) return lights.error();
    if (n == 0) n = defaultSizeParameter(from, src.width, src.height, to);
    auto size = layoutImageSize(to, n);
    if (!size) return size.error();
    struct Light {
        dvec3 w;
        double rgbSr[3];
    };
    std::vector<Light> list;
    LayoutMap srcMap(from, lights->width, lights->height);
    for (int j = 0; j < lights->height; ++j)
        for (int i = 0; i < lights->width; ++i) {
            const float* p = lights->at(i, j);
            const double sr = srcMap.texelSolidAngle(i, j);
            dvec3 w;
            if (!(p[0] > 0 || p[1] > 0 || p[2] > 0) || !(sr > 0) || !srcMap.texelDirection(i, j, w)) continue;
            list.push_back({glm::normalize(w), {p[0] * sr, p[1] * sr, p[2] * sr}});
        }
    const double k = opt.sharpness, norm = k / (2.0 * kPiD * -std::expm1(-2.0 * k));
    Image img(size->width, size->height, hasEmptyTexels(to) ? 4 : 3);
    LayoutMap map(to, img.width, img.height);
    detail::parallelEachRow(img.height, opt.exec, [&](int j) {
        for (int i = 0; i < img.width; ++i) {
            dvec3 m;
            if (!map.texelValid(i, j) || !map.texelDirection(i, j, m)) continue;
            m = glm::normalize(m);
            double sum[3] = {0, 0, 0};
            for (const Light& l : list) {
                const double w = std::exp(k * (glm::dot(m, l.w) - 1.0));
                for (int c = 0; c < 3; ++c) sum[c] += w * l.rgbSr[c];
            }
            const std::array<double, 3> g = chromeHorizonRadiance(opt.chrome.horizon, m);
            float* p = img.at(i, j);
            for (int c = 0; c < 3; ++c) p[c] = static_cast<float>(norm * sum[c] + g[c]);
            if (img.channels == 4) p[3] = 1.0f;
        }
    });
    FilterResult r{std::move(img), std::nullopt};
    if (!report) return r;
    Plan plan;
    plan.path = "lights";
    FilterReport rep = startReport(opt, plan, seconds(t0));
    // against the reference quadrature of the same blur over every texel of
    // the lights image (discrete normalisation), plus the same gradient
    FilterOptions blur = opt;
    blur.kernel = FilterKernel::gauss;
    const Level all = buildLevel(*lights, from, false, opt.exec);
    const std::vector<Ring> reference = referenceRings(all);
    const Kernel kern = makeKernel(blur);
    measure(r.image, to, directions, opt.exec, rep, [&](int, int, const dvec3& m, double* ref) {
        quadrature(reference, m, kern, ref);
        const std::array<double, 3> g = chromeHorizonRadiance(opt.chrome.horizon, m);
        for (int c = 0; c < 3; ++c) ref[c] += g[c];
    });
    r.report = rep;
    return r;
}

}  // namespace

Result<Image> filterProbe(const Image& src, Layout from, Layout to, long long n, const FilterOptions& opt) {
    if (opt.kernel == FilterKernel::chrome) {
        auto r = filterProbeMeasured(src, from, to, n, opt, false);
        if (!r) return r.error();
        return std::move(r->image);
    }
    Plan plan;
    return filterImpl(src, from, to, n, opt, plan);
}

namespace {

Result<FilterResult> measuredImpl(const Image& src, Layout from, Layout to, long long n, const FilterOptions& opt,
                                  bool report, int directions, LevelCache* cache) {
    Plan plan;
    const auto t0 = std::chrono::steady_clock::now();
    auto img = filterImpl(src, from, to, n, opt, plan, cache);
    if (!img) return img.error();
    FilterResult r{std::move(img).value(), std::nullopt};
    if (!report) return r;
    FilterReport rep = startReport(opt, plan, seconds(t0));
    const LayoutMap outMap(to, r.image.width, r.image.height);
    if (plan.path == "convert") {
        // the kernel is narrower than an output texel: its zero-width limit
        measureConversion(src, from, r.image, to, directions, opt.exec, rep);
        r.report = rep;
        return r;
    }
    const Level all = buildLevel(src, from, false, opt.exec);
    const std::vector<Ring> reference = referenceRings(all);
    const Kernel kern = makeKernel(opt);
    const int sub = referenceSubsamples(filterKernelWidthRad(opt), meanTexelRad(outMap));
    rep.reference = sub == 1 ? "quadrature at texel centres" : "texel average of the quadrature, " +
                                                                   std::to_string(sub) + "x" + std::to_string(sub);
    measure(r.image, to, directions, opt.exec, rep, [&](int i, int j, const dvec3& m, double* ref) {
        if (sub == 1) quadrature(reference, m, kern, ref);
        else quadratureTexelAverage(reference, outMap, i, j, sub, kern, ref);
    });
    r.report = rep;
    return r;
}

}  // namespace

Result<FilterResult> filterProbeMeasured(const Image& src, Layout from, Layout to, long long n,
                                         const FilterOptions& opt, bool report, int directions) {
    if (opt.kernel == FilterKernel::chrome) return filterChrome(src, from, to, n, opt, report, directions);
    return measuredImpl(src, from, to, n, opt, report, directions, nullptr);
}

// ---- mip chains -------------------------------------------------------------

std::optional<MipMapping> parseMipMapping(std::string_view s) { return parseEnum(kMipMappingNames, s); }
const char* mipMappingName(MipMapping m) { return enumName(kMipMappingNames, m); }

double mipRoughness(int level, int levels, MipMapping mapping) {
    if (levels <= 1 || level <= 0) return 0.0;
    const double t = std::min(1.0, static_cast<double>(level) / (levels - 1));
    switch (mapping) {
        case MipMapping::linear: return t;
        case MipMapping::filament: return 1.0 - std::sqrt(1.0 - t);
        case MipMapping::unity: return std::min(1.0, (1.7 - std::sqrt(1.7 * 1.7 - 2.8 * t)) / 1.4);
    }
    return t;
}

int maxMipLevels(Layout to, long long n) {
    int levels = 0;
    while (levels < 63 && (n >> levels) >= 1 && layoutImageSize(to, n >> levels).ok()) ++levels;
    return levels;
}

FilterOptions mipLevelOptions(const FilterOptions& opt, double roughness) {
    FilterOptions o = opt;
    FilterOptions ggx = opt;
    ggx.kernel = FilterKernel::ggx;
    ggx.roughness = roughness;
    const double w = filterKernelWidthRad(ggx);
    const FilterKernelRow& row = filterKernelRow(o.kernel);
    switch (row.mip) {
        case KernelMip::none: break;
        case KernelMip::roughness: o.*row.parameter = roughness; break;
        case KernelMip::matchedWidth: o.*row.parameter = 1.0 / (w * w); break;
    }
    return o;
}

Result<std::vector<FilterResult>> filterMipChainMeasured(const Image& src, Layout from, Layout to, long long n,
                                                         int levels, MipMapping mapping, const FilterOptions& opt,
                                                         bool report, int directions) {
    if (filterKernelRow(opt.kernel).mip == KernelMip::none)
        return makeError("filter: a mip chain needs kernel " + mipChainKernelList() + ", not " +
                         filterKernelName(opt.kernel));
    if (src.empty() || src.channels < 3) return makeError("filter: empty source image");
    if (n == 0) n = defaultSizeParameter(from, src.width, src.height, to);
    const int most = maxMipLevels(to, n);
    if (most == 0) return layoutImageSize(to, n).error();
    if (levels < 1 || levels > most)
        return makeError("filter: " + std::to_string(levels) + " mip levels for " + layoutName(to) + " size " +
                         std::to_string(n) + " (expected 1 to " + std::to_string(most) + ")");
    // the largest level with the pyramid, checked before the shared pyramid
    // is built (the levels then count it as cached)
    if (Status s = checkFilterMemory(src, layoutImageSize(to, n).value(), to, false); !s) return s.error();
    // Progress: each level's fraction, weighted by its texels (level k has
    // 4^-k of level 0's), as one fraction of the chain.
    std::vector<std::atomic<double>> done(static_cast<std::size_t>(levels));
    double totalWeight = 0;
    for (int k = 0; k < levels; ++k) totalWeight += std::ldexp(1.0, -2 * k);
    auto levelExec = [&](int k) {
        ExecOptions e = opt.exec;
        if (!opt.exec.progress) return e;
        e.progress = [&, k](double f) {
            done[static_cast<std::size_t>(k)].store(f, std::memory_order_relaxed);
            double sum = 0;
            for (int j = 0; j < levels; ++j) sum += std::ldexp(done[static_cast<std::size_t>(j)].load(std::memory_order_relaxed), -2 * j);
            opt.exec.progress(sum / totalWeight);
        };
        return e;
    };
    std::optional<LevelCache> cache;  // one source pyramid (and its quadrature levels) for levels >= 1
    auto level = [&](int k) -> Result<FilterResult> {
        const double p = mipRoughness(k, levels, mapping);
        const long long nk = n >> k;
        FilterOptions o = p > 0 ? mipLevelOptions(opt, p) : opt;
        o.exec = levelExec(k);
        FilterResult r;
        if (p > 0) {
            auto m = measuredImpl(src, from, to, nk, o, report, directions, cache ? &*cache : nullptr);
            if (!m) return m.error();
            r = std::move(m).value();
            if (r.report) r.report->parameter = filterParameterText(o);
        } else {
            // p = 0: the zero-width limit, plain conversion
            const auto t0 = std::chrono::steady_clock::now();
            // p = 0: what `ibl convert` gives (its defaults: into a cube layout the
            // exact area average of the source texels)
            ConvertOptions co;
            co.exec = o.exec;
            auto img = convert(src, from, to, nk, co);
            if (!img) return img.error();
            r.image = std::move(img).value();
            if (report) {
                Plan plan;
                plan.path = "convert";
                FilterReport rep = startReport(opt, plan, seconds(t0));
                measureConversion(src, from, r.image, to, directions, o.exec, rep);
                r.report = rep;
            }
            if (r.report) r.report->parameter = "none (conversion)";
        }
        if (r.report) {
            r.report->mipLevel = k;
            r.report->roughness = p;
        }
        return r;
    };
    // Level 0 (p = 0, a conversion) reads only the source; the levels after
    // it share the cache. So level 0 runs as a task beside the cache's build
    // and levels 1.. in turn: the serial parts of either (the pyramid, a
    // level's set-up, a loop's last rows) leave a core to the other. Each
    // level computes what it computes alone (no state is shared), so the
    // chain does not depend on the schedule; threads == 1 runs in order.
    std::vector<std::optional<Result<FilterResult>>> results(static_cast<std::size_t>(levels));
    auto rest = [&] {
        if (opt.method == FilterMethod::fast && levels > 1) cache.emplace(src, from, opt.exec);
        for (int k = 1; k < levels; ++k) {
            results[static_cast<std::size_t>(k)] = level(k);
            if (!*results[static_cast<std::size_t>(k)]) break;
        }
    };
    if (opt.exec.threads == 1 || levels == 1) {
        results[0] = level(0);
        if (*results[0]) rest();
    } else {
        tbb::task_group group;
        group.run([&] { results[0] = level(0); });
        rest();
        group.wait();
    }
    std::vector<FilterResult> chain;
    for (auto& r : results) {
        if (!r) break;  // after a failed level
        if (!*r) return r->error();
        chain.push_back(std::move(*r).value());
    }
    return chain;
}

Result<std::vector<Image>> filterMipChain(const Image& src, Layout from, Layout to, long long n, int levels,
                                          MipMapping mapping, const FilterOptions& opt) {
    auto chain = filterMipChainMeasured(src, from, to, n, levels, mapping, opt, false);
    if (!chain) return chain.error();
    std::vector<Image> images;
    for (FilterResult& r : *chain) images.push_back(std::move(r.image));
    return images;
}

}  // namespace ibl
