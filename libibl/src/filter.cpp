// Prefiltering by exhaustive quadrature (reference) and over a pyramid level
// restricted to the kernel's support (fast). See ibl/filter.h.
//
// Fast path, the level rule. Level k of the source pyramid (sampler.h) is the
// exact solid-angle box average of level 0, so it holds the same energy, and
// the quadrature over it computes the kernel applied to L blurred by a box of
// the level's texel size h. For a lobe of angular width s (filterKernelWidthRad)
// that adds a variance of ~h^2/12 to the lobe's s^2, and the midpoint rule of
// the weight over a texel errs by O((h/s)^2 / 24) relatively: with the
// coarsest level whose largest texel has h <= s/8 both are ~1e-3 of the
// lobe's curvature term, i.e. a relative error well under 1e-3 on smooth
// probes and at most ~1% next to a feature as sharp as a texel (a sun).
// Support: texels whose weight is under supportCutoff (1e-6) of the peak are
// skipped; they hold under 1e-6 * (4 pi / lobe solid angle) of the weight.
// The texels of the level are stored once, sorted into latitude bands of
// their centre direction, and an output direction visits only the bands its
// support cone crosses.
//
// Stability: phong and gauss weights are computed relative to the texel
// nearest to m (log-domain difference), so e = 1e5 or k = 1e6 do not
// underflow to 0 / 0.
#include "ibl/filter.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "ibl/convert.h"
#include "parallel.h"
#include "sampler.h"

namespace ibl {

namespace {

constexpr double kPiD = 3.14159265358979323846;

struct Level {
    std::vector<double> x, y, z, sr;
    std::vector<float> rgb;  // 3 per texel
    std::vector<int> bandStart;  // bands + 1 offsets into the arrays
    int bands = 1;
    double maxTexelRad = 0.0;
    std::size_t size() const { return sr.size(); }
};

int bandOf(double y, int bands) {
    double b = (std::asin(std::clamp(y, -1.0, 1.0)) + kPiD / 2) / kPiD * bands;
    return std::clamp(static_cast<int>(b), 0, bands - 1);
}

// Directions, solid angles and values of every valid texel of img, sorted by band.
Level buildLevel(const Image& img, Layout layout, int bands) {
    LayoutMap map(layout, img.width, img.height);
    struct T { int band; dvec3 w; double sr; const float* p; };
    std::vector<T> ts;
    ts.reserve(img.pixelCount());
    Level lv;
    lv.bands = bands;
    double maxSr = 0.0;
    for (int j = 0; j < img.height; ++j)
        for (int i = 0; i < img.width; ++i) {
            double sr = map.texelSolidAngle(i, j);
            dvec3 w;
            if (!(sr > 0) || !map.texelDirection(i, j, w)) continue;
            const float* p = img.at(i, j);
            if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2])) continue;
            maxSr = std::max(maxSr, sr);
            ts.push_back({bandOf(w.y, bands), w, sr, p});
        }
    std::stable_sort(ts.begin(), ts.end(), [](const T& a, const T& b) { return a.band < b.band; });
    lv.x.resize(ts.size()), lv.y.resize(ts.size()), lv.z.resize(ts.size()), lv.sr.resize(ts.size());
    lv.rgb.resize(ts.size() * 3);
    lv.bandStart.assign(bands + 1, 0);
    for (std::size_t t = 0; t < ts.size(); ++t) {
        lv.x[t] = ts[t].w.x, lv.y[t] = ts[t].w.y, lv.z[t] = ts[t].w.z, lv.sr[t] = ts[t].sr;
        for (int c = 0; c < 3; ++c) lv.rgb[3 * t + c] = ts[t].p[c];
        lv.bandStart[ts[t].band + 1]++;
    }
    for (int b = 0; b < bands; ++b) lv.bandStart[b + 1] += lv.bandStart[b];
    lv.maxTexelRad = std::sqrt(maxSr);
    return lv;
}

// Weight as a function of c = m.w, relative to its value at cRef (phong,
// gauss) so narrow lobes do not underflow; callers pass cRef = the largest c.
struct Kernel {
    FilterKernel kind;
    double e = 1, k = 1, a2 = 1;
    double cRef = 1.0, logRef = 0.0;
    void setRef(double c) {
        cRef = c;
        logRef = kind == FilterKernel::phong && c > 0 ? std::log(c) : 0.0;
    }
    double operator()(double c) const {
        switch (kind) {
            case FilterKernel::phong: return c > 0 ? std::exp(e * (std::log(c) - logRef)) : 0.0;
            case FilterKernel::gauss: return std::exp(k * (c - cRef));
            case FilterKernel::ggx: {
                if (c <= 0) return 0.0;
                double nh2 = 0.5 * (1.0 + c), d = nh2 * (a2 - 1.0) + 1.0;
                return a2 / (kPiD * d * d) * 0.25 * c;
            }
            case FilterKernel::irradiance: return c > 0 ? c : 0.0;
        }
        return 0.0;
    }
    bool needsRef() const { return kind == FilterKernel::phong || kind == FilterKernel::gauss; }
};

Kernel makeKernel(const FilterOptions& o) {
    Kernel k{o.kernel};
    k.e = o.exponent;
    k.k = o.sharpness;
    double alpha = o.roughness * o.roughness;
    k.a2 = alpha * alpha;
    return k;
}

// Smallest c with W(c) >= cutoff * W(1) (W increases with c for every kernel).
double supportCos(const FilterOptions& o) {
    if (o.kernel == FilterKernel::irradiance) return 0.0;
    Kernel k = makeKernel(o);
    k.setRef(1.0);
    const double peak = k(1.0), target = o.supportCutoff * peak;
    double lo = -1.0, hi = 1.0;
    if (k(0.0) >= target && o.kernel != FilterKernel::gauss) return 0.0;
    if (k(-1.0) >= target) return -1.0;
    for (int it = 0; it < 100; ++it) {
        double mid = 0.5 * (lo + hi);
        (k(mid) >= target ? hi : lo) = mid;
    }
    return lo;
}

// One output direction over a level: sum L W sr / sum W sr (irradiance times pi).
void quadrature(const Level& lv, const dvec3& m, Kernel kern, double cosMin, bool restrict, double* out) {
    int b0 = 0, b1 = lv.bands - 1;
    if (restrict && cosMin > -1.0) {
        const double psi = std::acos(std::clamp(cosMin, -1.0, 1.0));
        const double beta = std::asin(std::clamp(m.y, -1.0, 1.0));
        b0 = bandOf(std::sin(std::max(beta - psi, -kPiD / 2)), lv.bands);
        b1 = bandOf(std::sin(std::min(beta + psi, kPiD / 2)), lv.bands);
    }
    const std::size_t t0 = lv.bandStart[b0], t1 = lv.bandStart[b1 + 1];
    const double* X = lv.x.data();
    const double* Y = lv.y.data();
    const double* Z = lv.z.data();
    if (kern.needsRef()) {
        double best = -2.0;
        for (std::size_t t = t0; t < t1; ++t) best = std::max(best, m.x * X[t] + m.y * Y[t] + m.z * Z[t]);
        kern.setRef(best);
    }
    double num[3] = {0, 0, 0}, den = 0;
    const double lim = restrict ? cosMin : -2.0;
    for (std::size_t t = t0; t < t1; ++t) {
        const double c = m.x * X[t] + m.y * Y[t] + m.z * Z[t];
        if (c < lim) continue;
        const double w = kern(c) * lv.sr[t];
        if (!(w > 0)) continue;
        const float* p = &lv.rgb[3 * t];
        num[0] += w * p[0], num[1] += w * p[1], num[2] += w * p[2];
        den += w;
    }
    const double scale = kern.kind == FilterKernel::irradiance ? kPiD : 1.0;
    for (int c = 0; c < 3; ++c) out[c] = den > 0 ? scale * num[c] / den : 0.0;
}

Status validate(const Image& src, Layout from, const FilterOptions& o) {
    if (src.empty() || src.channels < 3) return makeError("filter: empty source image");
    if (auto s = checkLayoutSize(from, src.width, src.height); !s) return s.error();
    auto bad = [](const char* what, double v) {
        char buf[160];
        std::snprintf(buf, sizeof buf, "filter: %s %.9g is out of range", what, v);
        return makeError(buf);
    };
    switch (o.kernel) {
        case FilterKernel::phong:
            if (!(o.exponent > 0 && std::isfinite(o.exponent))) return bad("exponent (> 0)", o.exponent);
            break;
        case FilterKernel::gauss:
            if (!(o.sharpness > 0 && std::isfinite(o.sharpness))) return bad("sharpness (> 0)", o.sharpness);
            break;
        case FilterKernel::ggx:
            if (!(o.roughness > 0 && o.roughness <= 1)) return bad("roughness (0, 1]", o.roughness);
            break;
        case FilterKernel::irradiance: break;
    }
    if (!(o.levelFraction > 0)) return bad("levelFraction", o.levelFraction);
    return okStatus();
}

double seconds(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

struct Plan {
    std::string path = "quadrature";
    int level = 0;
};

Result<Image> filterImpl(const Image& src, Layout from, Layout to, long long n, const FilterOptions& o, Plan& plan) {
    if (auto s = validate(src, from, o); !s) return s.error();
    if (n == 0) n = defaultSizeParameter(from, src.width, src.height, to);
    auto size = layoutImageSize(to, n);
    if (!size) return size.error();
    LayoutMap outMap(to, size->width, size->height);
    const double width = filterKernelWidthRad(o);
    if (o.method == FilterMethod::fast) {
        // kernel narrower than the output texel (mean angular size): area average
        const double validSr = 4.0 * kPiD;
        long long valid = 0;
        for (int j = 0; j < size->height; ++j)
            for (int i = 0; i < size->width; ++i) valid += outMap.texelValid(i, j) ? 1 : 0;
        const double outTexelRad = std::sqrt(validSr / std::max<long long>(valid, 1));
        if (width < outTexelRad) {
            plan.path = "convert";
            ConvertOptions co;
            co.exec = o.exec;
            return convert(src, from, to, n, co);
        }
    }
    const int bands = 256;
    Level lv;
    if (o.method == FilterMethod::fast) {
        const Level base = buildLevel(src, from, bands);
        // level k texels are ~2^k times larger
        int want = 0;
        while (base.maxTexelRad * std::ldexp(1.0, want + 1) <= o.levelFraction * width && want < 30) ++want;
        if (want == 0) {
            lv = base;
        } else {
            detail::Pyramid pyr = detail::buildPyramid(src, from, want, o.exec);
            plan.level = pyr.levels() - 1;
            lv = buildLevel(pyr.level(plan.level), from, bands);
        }
    } else {
        lv = buildLevel(src, from, 1);
    }
    const Kernel kern = makeKernel(o);
    const double cosMin = supportCos(o);
    const bool restrict = o.method == FilterMethod::fast;
    Image dst(size->width, size->height, hasEmptyTexels(to) ? 4 : 3);
    detail::parallelEachRow(size->height, o.exec, [&](int j) {
        for (int i = 0; i < size->width; ++i) {
            dvec3 m;
            float* p = dst.at(i, j);
            if (!outMap.texelValid(i, j) || !outMap.texelDirection(i, j, m)) continue;
            double v[3];
            quadrature(lv, glm::normalize(m), kern, cosMin, restrict, v);
            for (int c = 0; c < 3; ++c) p[c] = static_cast<float>(v[c]);
            if (dst.channels == 4) p[3] = 1.0f;
        }
    });
    return dst;
}

}  // namespace

std::optional<FilterKernel> parseFilterKernel(std::string_view s) {
    if (s == "phong") return FilterKernel::phong;
    if (s == "gauss") return FilterKernel::gauss;
    if (s == "ggx") return FilterKernel::ggx;
    if (s == "irradiance") return FilterKernel::irradiance;
    return std::nullopt;
}
const char* filterKernelName(FilterKernel k) {
    switch (k) {
        case FilterKernel::phong: return "phong";
        case FilterKernel::gauss: return "gauss";
        case FilterKernel::ggx: return "ggx";
        case FilterKernel::irradiance: return "irradiance";
    }
    return "?";
}
std::optional<FilterMethod> parseFilterMethod(std::string_view s) {
    if (s == "fast") return FilterMethod::fast;
    if (s == "reference") return FilterMethod::reference;
    return std::nullopt;
}
const char* filterMethodName(FilterMethod m) { return m == FilterMethod::fast ? "fast" : "reference"; }

double filterKernelWidthRad(const FilterOptions& o) {
    switch (o.kernel) {
        case FilterKernel::phong: return 1.0 / std::sqrt(o.exponent);
        case FilterKernel::gauss: return 1.0 / std::sqrt(o.sharpness);
        case FilterKernel::ggx: return 2.0 * o.roughness * o.roughness * std::sqrt(std::sqrt(2.0) - 1.0);
        case FilterKernel::irradiance: return 1.0;
    }
    return 1.0;
}

std::string filterParameterText(const FilterOptions& o) {
    char buf[64] = "";
    switch (o.kernel) {
        case FilterKernel::phong: std::snprintf(buf, sizeof buf, "e=%.9g", o.exponent); break;
        case FilterKernel::gauss: std::snprintf(buf, sizeof buf, "k=%.9g", o.sharpness); break;
        case FilterKernel::ggx: std::snprintf(buf, sizeof buf, "p=%.9g", o.roughness); break;
        case FilterKernel::irradiance: break;
    }
    return buf;
}

std::string FilterReport::toJson() const {
    char buf[512];
    std::snprintf(buf, sizeof buf,
                  "{\"kernel\": \"%s\", \"rms_rel_error\": %.6g, \"max_rel_error\": %.6g, \"directions\": %d, "
                  "\"seconds\": %.6g, \"method\": \"%s\", \"path\": \"%s\", \"level\": %d, "
                  "\"reference_seconds\": %.6g}",
                  filterKernelName(kernel), rmsRelError, maxRelError, directions, seconds, filterMethodName(method),
                  path.c_str(), level, referenceSeconds);
    return buf;
}

Status filterReferenceAt(const Image& src, Layout from, const dvec3& m, const FilterOptions& opt, double* rgb) {
    if (auto s = validate(src, from, opt); !s) return s;
    const Level lv = buildLevel(src, from, 1);
    quadrature(lv, glm::normalize(m), makeKernel(opt), -2.0, false, rgb);
    return okStatus();
}

Result<Image> filterProbe(const Image& src, Layout from, Layout to, long long n, const FilterOptions& opt) {
    Plan plan;
    return filterImpl(src, from, to, n, opt, plan);
}

Result<FilterResult> filterProbeMeasured(const Image& src, Layout from, Layout to, long long n,
                                         const FilterOptions& opt, bool report, int directions) {
    Plan plan;
    const auto t0 = std::chrono::steady_clock::now();
    auto img = filterImpl(src, from, to, n, opt, plan);
    if (!img) return img.error();
    FilterResult r{std::move(img).value(), std::nullopt};
    if (!report) return r;
    FilterReport rep;
    rep.kernel = opt.kernel;
    rep.method = opt.method;
    rep.path = plan.path;
    rep.level = plan.level;
    rep.seconds = seconds(t0);
    const auto t1 = std::chrono::steady_clock::now();
    LayoutMap outMap(to, r.image.width, r.image.height);
    const Level lv = buildLevel(src, from, 1);
    const Kernel kern = makeKernel(opt);
    std::mt19937_64 rng(0x1b1f17e5ULL);
    std::uniform_int_distribution<int> ui(0, r.image.width - 1), uj(0, r.image.height - 1);
    double sum2 = 0;
    int got = 0;
    for (int tries = 0; got < directions && tries < directions * 1000; ++tries) {
        int i = ui(rng), j = uj(rng);
        dvec3 m;
        if (!outMap.texelValid(i, j) || !outMap.texelDirection(i, j, m)) continue;
        double ref[3];
        quadrature(lv, glm::normalize(m), kern, -2.0, false, ref);
        const float* p = r.image.at(i, j);
        double dn = 0, rn = 0;
        for (int c = 0; c < 3; ++c) {
            dn += (p[c] - ref[c]) * (p[c] - ref[c]);
            rn += ref[c] * ref[c];
        }
        const double rel = rn > 0 ? std::sqrt(dn / rn) : (dn > 0 ? 1.0 : 0.0);
        sum2 += rel * rel;
        rep.maxRelError = std::max(rep.maxRelError, rel);
        ++got;
    }
    rep.directions = got;
    rep.rmsRelError = got > 0 ? std::sqrt(sum2 / got) : 0.0;
    rep.referenceSeconds = seconds(t1);
    r.report = rep;
    return r;
}

}  // namespace ibl
