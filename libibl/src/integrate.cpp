// The integrators of integrate.h: the prepared probe (texel table, sun caps,
// environment distributions, SH, prefiltered maps, each built on first use),
// the exhaustive reference, the Monte Carlo estimators and the two
// precomputed approximations (sh, prefiltered).
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <cstdio>
#include <map>
#include <mutex>
#include <numeric>
#include <variant>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "ibl/filter.h"
#include "ibl/integrate.h"
#include "ibl/memory.h"
#include "ibl/sh.h"
#include "integrate_internal.h"
#include "maps.h"
#include "parallel.h"
#include "sampler.h"

namespace ibl {

using detail::kPi;
using detail::kTwoPi;

// ------------------------------------------------------------------ names
std::optional<IntegrateMethod> parseIntegrateMethod(std::string_view name) {
    return parseEnum(kIntegrateMethodNames, name);
}
const char* integrateMethodName(IntegrateMethod m) { return enumName(kIntegrateMethodNames, m); }

bool isMonteCarlo(IntegrateMethod m) {
    return m == IntegrateMethod::uniform || m == IntegrateMethod::cosine || m == IntegrateMethod::brdf ||
           m == IntegrateMethod::env || m == IntegrateMethod::mis || m == IntegrateMethod::product;
}

std::optional<MisHeuristic> parseMisHeuristic(std::string_view name) { return parseEnum(kMisHeuristicNames, name); }
const char* misHeuristicName(MisHeuristic h) { return enumName(kMisHeuristicNames, h); }

std::optional<SunMode> parseSunMode(std::string_view name) { return parseEnum(kSunModeNames, name); }
const char* sunModeName(SunMode m) { return enumName(kSunModeNames, m); }

bool sunEnabled(const IntegrateOptions& opt) {
    if (opt.method == IntegrateMethod::reference) return false;
    if (opt.sun == SunMode::automatic)
        return opt.method == IntegrateMethod::env || opt.method == IntegrateMethod::mis ||
               opt.method == IntegrateMethod::product;
    return opt.sun == SunMode::on;
}

double referenceLobeWidth(const Brdf& brdf, double nDotV) {
    switch (brdf.kind) {
        case BrdfKind::lambert: return 0.0;
        case BrdfKind::phong: return 1.0 / std::sqrt(brdf.exponent + 1.0);
        case BrdfKind::ggx: return 2.6 * brdf.alpha() * std::clamp(nDotV, 0.0, 1.0);
    }
    return 0.0;
}

using detail::kTexelTableBytes;
using detail::TexelTable;

namespace {

using detail::luminance;
using detail::mix64;

using Clock = std::chrono::steady_clock;
double secondsSince(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

}  // namespace

// ------------------------------------------------------------------ prepared probe
struct PreparedProbe::Impl {
    Impl(Layout l, int w, int h) : layout(l), width(w), height(h), map(l, w, h) {}
    Layout layout;
    int width, height;
    LayoutMap map;
    SunOptions sunOptions;
    Image clean;     // RGB; non-finite values and texels without data are 0

    std::once_flag tableOnce;
    TexelTable table;
    std::atomic<bool> tableBuilt{false};

    std::once_flag sunOnce;
    std::vector<SunCap> suns;
    std::vector<TexelTable> sunTexels;  // the texels of each cap (glossy BRDFs sum them)
    std::vector<std::vector<std::pair<int, int>>> sunTexelIj;  // the same texels' (i, j)
    Image remainder;  // clean with the cap texels set to 0

    std::once_flag envOnce[2];
    std::optional<EnvDistribution> env[2];
    std::once_flag cellOnce[2][detail::kProductLevels];
    std::optional<detail::CellLevel> cells[2][detail::kProductLevels];  // (sun, log2 B)

    std::mutex cacheMutex;
    std::map<std::pair<int, bool>, std::shared_ptr<const ShRgb>> sh;       // (order, sun)
    std::map<std::string, std::shared_ptr<const Image>> prefiltered;      // key -> vstrip cube

    const Image& lookupImage(bool sun) {
        if (!sun) return clean;
        ensureSuns();
        return remainder;
    }
    void ensureTable();
    void ensureSuns();
    const EnvDistribution& envDistribution(bool sun);
    const detail::CellLevel& cellLevel(bool sun, int log2Block, const ExecOptions& exec);
    std::shared_ptr<const ShRgb> shCoefficients(int order, bool sun, const ExecOptions& exec);
    std::shared_ptr<const Image> prefilteredCube(const FilterOptions& f, int face, bool sun);
};

Result<PreparedProbe> PreparedProbe::create(const Image& img, Layout layout, const SunOptions& sun) {
    if (img.empty()) return makeError("empty probe");
    if (img.channels < 3) return makeError("probe needs 3 or 4 channels, has " + std::to_string(img.channels));
    if (layout == Layout::faces) layout = Layout::vstrip;
    if (Status s = checkLayoutSize(layout, img.width, img.height); !s) return s.error();
    if (!(sun.threshold > 1.0) || !(sun.maxHalfAngleDeg > 0.0) || sun.maxHalfAngleDeg > 45.0 || sun.maxCaps < 0)
        return makeError("sun options out of range (threshold > 1, max half-angle in (0, 45] degrees)");
    PreparedProbe p;
    p.impl_ = std::make_shared<Impl>(layout, img.width, img.height);
    Impl& m = *p.impl_;
    m.sunOptions = sun;
    m.clean.allocate(img.width, img.height, 3);
    detail::parallelRows(img.height, img.width, {}, [&](int b, int e) {
        for (int j = b; j < e; ++j)
            for (int i = 0; i < img.width; ++i) {
                const float* s = img.at(i, j);
                float* d = m.clean.at(i, j);
                const bool ok = std::isfinite(s[0]) && std::isfinite(s[1]) && std::isfinite(s[2]) &&
                                (!hasEmptyTexels(layout) || m.map.texelValid(i, j));
                for (int c = 0; c < 3; ++c) d[c] = ok ? s[c] : 0.0f;
            }
    });
    return p;
}

Layout PreparedProbe::layout() const { return impl_->layout; }
int PreparedProbe::width() const { return impl_->width; }
int PreparedProbe::height() const { return impl_->height; }
const std::vector<SunCap>& PreparedProbe::suns() const {
    impl_->ensureSuns();
    return impl_->suns;
}

// Two passes over the rows, so the table is allocated once at its exact
// size: kTexelTableBytes per non-zero texel (7 doubles, 2 ints). Per-row
// tables grown by push_back and then appended peaked at ~152 bytes per
// texel (1.41 GB for 4096 x 2048).
void PreparedProbe::Impl::ensureTable() {
    std::call_once(tableOnce, [this] {
        auto entry = [&](int i, int j, double& sr, dvec3& w) {
            const float* p = clean.at(i, j);
            if (p[0] == 0.0f && p[1] == 0.0f && p[2] == 0.0f) return false;
            sr = map.texelSolidAngle(i, j);
            return sr > 0.0 && map.texelDirection(i, j, w);
        };
        std::vector<std::size_t> start(height + 1, 0);
        detail::parallelRows(height, width, {}, [&](int b, int e) {
            for (int j = b; j < e; ++j) {
                double sr;
                dvec3 w;
                for (int i = 0; i < width; ++i) start[j + 1] += entry(i, j, sr, w) ? 1 : 0;
            }
        });
        std::partial_sum(start.begin(), start.end(), start.begin());
        const std::size_t n = start[height];
        for (auto* v : {&table.x, &table.y, &table.z, &table.r, &table.g, &table.b, &table.sr}) v->resize(n);
        table.i.resize(n);
        table.j.resize(n);
        std::vector<double> rowMaxLen(height, 0.0);
        detail::parallelRows(height, width, {}, [&](int b, int e) {
            for (int j = b; j < e; ++j) {
                std::size_t k = start[j];
                for (int i = 0; i < width; ++i) {
                    double sr;
                    dvec3 w;
                    if (!entry(i, j, sr, w)) continue;
                    const float* p = clean.at(i, j);
                    table.x[k] = w.x, table.y[k] = w.y, table.z[k] = w.z;
                    table.r[k] = p[0] * sr, table.g[k] = p[1] * sr, table.b[k] = p[2] * sr;
                    table.sr[k] = sr, table.i[k] = i, table.j[k] = j;
                    rowMaxLen[j] = std::max(rowMaxLen[j], std::sqrt(sr));
                    ++k;
                }
            }
        });
        for (double l : rowMaxLen) table.maxTexelLen = std::max(table.maxTexelLen, l);
        tableBuilt.store(true);
    });
}

// Sun detection (integrate.h SunOptions): hot texels, brightest first; each
// unassigned hot texel seeds a cluster of the unassigned hot texels within
// maxHalfAngle of it; the cluster is a cap unless hot texels it did not take
// lie within twice that angle of its centre (a wide bright region, not a
// sun: it stays in the probe).
void PreparedProbe::Impl::ensureSuns() {
    std::call_once(sunOnce, [this] {
        remainder = clean;
        struct Hot {
            int i, j;
            double lum, sr;
            dvec3 w;
        };
        double sumLum = 0.0, sumSr = 0.0;
        for (int j = 0; j < height; ++j)
            for (int i = 0; i < width; ++i) {
                const double sr = map.texelSolidAngle(i, j);
                if (sr <= 0.0) continue;
                sumLum += luminance(clean.at(i, j)) * sr;
                sumSr += sr;
            }
        if (sumLum <= 0.0 || sumSr <= 0.0 || sunOptions.maxCaps == 0) return;
        const double cut = sunOptions.threshold * sumLum / sumSr;
        std::vector<Hot> hot;
        for (int j = 0; j < height; ++j)
            for (int i = 0; i < width; ++i) {
                const double lum = luminance(clean.at(i, j));
                if (lum <= cut) continue;
                const double sr = map.texelSolidAngle(i, j);
                dvec3 w;
                if (sr <= 0.0 || !map.texelDirection(i, j, w)) continue;
                hot.push_back({i, j, lum, sr, w});
            }
        std::sort(hot.begin(), hot.end(), [](const Hot& a, const Hot& b) { return a.lum > b.lum; });
        const double cosMax = std::cos(sunOptions.maxHalfAngleDeg * kPi / 180.0);
        const double cosIso = std::cos(2.0 * sunOptions.maxHalfAngleDeg * kPi / 180.0);
        std::vector<char> taken(hot.size(), 0);  // 0 free, 1 in a cap, 2 rejected, 3 being judged
        int tried = 0;
        for (std::size_t s = 0; s < hot.size() && int(suns.size()) < sunOptions.maxCaps && tried < 4 * sunOptions.maxCaps;
             ++s) {
            if (taken[s]) continue;
            ++tried;
            std::vector<std::size_t> members;
            for (std::size_t k = s; k < hot.size(); ++k)
                if (!taken[k] && glm::dot(hot[k].w, hot[s].w) >= cosMax) members.push_back(k);
            dvec3 c(0.0);
            double sr = 0.0, lumSr = 0.0;
            Rgb energy{0, 0, 0};
            for (std::size_t k : members) {
                const Hot& h = hot[k];
                c += h.lum * h.sr * h.w;
                sr += h.sr;
                lumSr += h.lum * h.sr;
                const float* p = clean.at(h.i, h.j);
                for (int ch = 0; ch < 3; ++ch) energy[ch] += p[ch] * h.sr;
            }
            c = glm::normalize(c);
            for (std::size_t k : members) taken[k] = 3;  // in the cluster being judged
            bool isolated = true;
            for (std::size_t k = 0; k < hot.size() && isolated; ++k) {
                if (taken[k] == 1 || taken[k] == 3) continue;
                if (glm::dot(hot[k].w, c) >= cosIso) isolated = false;
            }
            for (std::size_t k : members) taken[k] = isolated ? 1 : 2;
            if (!isolated) continue;
            SunCap cap;
            cap.direction = c;
            cap.solidAngle = sr;
            cap.halfAngle = 2.0 * std::asin(std::min(1.0, std::sqrt(sr / (4.0 * kPi))));
            for (int ch = 0; ch < 3; ++ch) cap.radiance[ch] = energy[ch] / sr;
            cap.texels = static_cast<int>(members.size());
            cap.energyFraction = lumSr / sumLum;
            suns.push_back(cap);
            TexelTable t;
            std::vector<std::pair<int, int>> ij;
            for (std::size_t k : members) {
                const Hot& h = hot[k];
                ij.push_back({h.i, h.j});
                float* p = remainder.at(h.i, h.j);
                t.x.push_back(h.w.x), t.y.push_back(h.w.y), t.z.push_back(h.w.z);
                t.r.push_back(p[0] * h.sr), t.g.push_back(p[1] * h.sr), t.b.push_back(p[2] * h.sr);
                p[0] = p[1] = p[2] = 0.0f;
            }
            sunTexels.push_back(std::move(t));
            sunTexelIj.push_back(std::move(ij));
        }
    });
}

std::optional<SunSplit> splitSun(const PreparedProbe& probe) {
    PreparedProbe::Impl& I = *probe.impl();
    I.ensureSuns();
    if (I.suns.empty()) return std::nullopt;
    SunSplit out;
    out.cap = I.suns[0];
    const auto& texels = I.sunTexelIj[0];
    // in any cap: those texels are not surroundings
    std::vector<char> inCap(static_cast<std::size_t>(I.width) * I.height, 0);
    for (const auto& list : I.sunTexelIj)
        for (const auto& [i, j] : list) inCap[static_cast<std::size_t>(j) * I.width + i] = 1;
    double texelAngle = 0.0;
    for (const auto& [i, j] : texels) texelAngle = std::max(texelAngle, std::sqrt(I.map.texelSolidAngle(i, j)));
    const double reach = 2.0 * (out.cap.halfAngle + texelAngle);
    const double cosReach = std::cos(std::min(reach, kPi));
    double sum[3] = {0, 0, 0}, sumSr = 0.0;
    for (int j = 0; j < I.height; ++j)
        for (int i = 0; i < I.width; ++i) {
            if (inCap[static_cast<std::size_t>(j) * I.width + i]) continue;
            const double sr = I.map.texelSolidAngle(i, j);
            dvec3 w;
            if (sr <= 0.0 || !I.map.texelDirection(i, j, w) || glm::dot(w, out.cap.direction) < cosReach) continue;
            const float* p = I.clean.at(i, j);
            for (int c = 0; c < 3; ++c) sum[c] += p[c] * sr;
            sumSr += sr;
        }
    // the fill never exceeds a cap texel (per channel), so every texel gives
    // the light a non-negative part and remainder + light is the probe exactly
    for (int c = 0; c < 3; ++c) {
        out.fill[c] = sumSr > 0.0 ? sum[c] / sumSr : 0.0;
        for (const auto& [i, j] : texels) out.fill[c] = std::min(out.fill[c], double(I.clean.at(i, j)[c]));
        out.fill[c] = std::max(out.fill[c], 0.0);
    }
    out.remainder = I.clean;
    double e[3] = {0, 0, 0};
    for (const auto& [i, j] : texels) {
        const double sr = I.map.texelSolidAngle(i, j);
        float* p = out.remainder.at(i, j);
        for (int c = 0; c < 3; ++c) {
            e[c] += (double(p[c]) - out.fill[c]) * sr;
            p[c] = static_cast<float>(out.fill[c]);
        }
    }
    for (int c = 0; c < 3; ++c) out.irradiance[c] = std::max(0.0, e[c]);
    return out;
}

const EnvDistribution& PreparedProbe::Impl::envDistribution(bool sun) {
    const int k = sun ? 1 : 0;
    std::call_once(envOnce[k], [&] {
        Result<EnvDistribution> d = EnvDistribution::build(lookupImage(sun), layout);
        env[k].emplace(std::move(d).value());  // the image is valid: checked by create()
    });
    return *env[k];
}

const detail::CellLevel& PreparedProbe::Impl::cellLevel(bool sun, int log2Block, const ExecOptions& exec) {
    const int k = sun ? 1 : 0;
    std::call_once(cellOnce[k][log2Block], [&] {
        cells[k][log2Block].emplace(detail::buildCellLevel(envDistribution(sun), map, 1 << log2Block, exec));
    });
    return *cells[k][log2Block];
}

std::shared_ptr<const ShRgb> PreparedProbe::Impl::shCoefficients(int order, bool sun, const ExecOptions& exec) {
    {
        std::lock_guard<std::mutex> lock(cacheMutex);
        auto it = sh.find({order, sun});
        if (it != sh.end()) return it->second;
    }
    Result<ShProjection> p = shProject(lookupImage(sun), layout, order, exec);
    auto c = std::make_shared<const ShRgb>(std::move(p.value().coefficients));
    std::lock_guard<std::mutex> lock(cacheMutex);
    return sh.emplace(std::make_pair(order, sun), c).first->second;
}

std::shared_ptr<const Image> PreparedProbe::Impl::prefilteredCube(const FilterOptions& f, int face, bool sun) {
    const std::string key = std::string(filterKernelName(f.kernel)) + " " + filterParameterText(f) + " " +
                            std::to_string(face) + (sun ? " sun" : "");
    {
        std::lock_guard<std::mutex> lock(cacheMutex);
        auto it = prefiltered.find(key);
        if (it != prefiltered.end()) return it->second;
    }
    Result<Image> img = filterProbe(lookupImage(sun), layout, Layout::vstrip, face, f);
    auto c = std::make_shared<const Image>(std::move(img).value());
    std::lock_guard<std::mutex> lock(cacheMutex);
    return prefiltered.emplace(key, c).first->second;
}

// ------------------------------------------------------------------ per-query context
namespace detail {

QueryCtx makeCtx(const Query& q) {
    QueryCtx c;
    c.n = glm::normalize(q.n);
    c.v = glm::normalize(q.v);
    c.nv = glm::dot(c.n, c.v);
    c.r = glm::normalize(reflectDir(c.v, c.n));
    c.frame = Frame::fromNormal(c.n);
    c.rFrame = Frame::fromNormal(c.r);
    c.vLocal = c.frame.toLocal(c.v);
    return c;
}

}  // namespace detail

namespace {

using detail::makeCtx;
using detail::QueryCtx;
using detail::referenceQuery;
using detail::referenceSum;
using detail::McEstimate;
using detail::Moments;

// ------------------------------------------------------------------ caps
// Lambert: the cap in closed form, clipped by the horizon (capIrradiance).
// Phong and ggx: the cap's own texels, summed as the reference sums them
// (their lobes can be narrower than the cap, where a uniform cap would
// misplace the light; the texel sum has no noise and matches the reference
// exactly on those texels).
Rgb capsContribution(const std::vector<SunCap>& caps, const std::vector<TexelTable>& texels, const Brdf& brdf,
                     const QueryCtx& q) {
    Rgb out{0, 0, 0};
    for (std::size_t k = 0; k < caps.size(); ++k) {
        const SunCap& cap = caps[k];
        if (brdf.kind == BrdfKind::lambert) {
            const double e = capIrradiance(glm::dot(q.n, cap.direction), cap.halfAngle) / kPi;
            for (int c = 0; c < 3; ++c) out[c] += brdf.albedo[c] * e * cap.radiance[c];
        } else {
            const Rgb g = referenceSum(texels[k], brdf, q);
            for (int c = 0; c < 3; ++c) out[c] += g[c];
        }
    }
    return out;
}

// ------------------------------------------------------------------ Monte Carlo
enum class Technique { uniform, cosine, brdf, env };

// mis: samples / 2 brdf + the rest env, MIS-weighted; else every sample
// from `technique`.
struct McSetup {
    const Image* img = nullptr;
    const LayoutMap* map = nullptr;
    const EnvDistribution* env = nullptr;
    const Brdf* brdf = nullptr;
    const IntegrateOptions* opt = nullptr;
    Technique technique = Technique::uniform;
    bool mis = false;
};

inline Rgb lookup(const McSetup& s, const dvec3& w) { return detail::texelValue(*s.img, *s.map, w); }

double techniquePdf(Technique t, const McSetup& s, const QueryCtx& q, const dvec3& l) {
    switch (t) {
        case Technique::uniform: return uniformHemispherePdf(q.frame.toLocal(l));
        case Technique::cosine: return cosineHemispherePdf(q.frame.toLocal(l));
        case Technique::env: return s.env->pdf(l);
        case Technique::brdf: return detail::brdfPdf(*s.brdf, q, l);
    }
    return 0.0;
}

// Draws a direction; pdf 0 means a wasted (zero) sample.
dvec3 techniqueSample(Technique t, const McSetup& s, const QueryCtx& q, const dvec2& u, double& pdf) {
    switch (t) {
        case Technique::uniform: {
            const dvec3 l = sampleUniformHemisphere(u);
            pdf = uniformHemispherePdf(l);
            return q.frame.toWorld(l);
        }
        case Technique::cosine: {
            const dvec3 l = sampleCosineHemisphere(u);
            pdf = cosineHemispherePdf(l);
            return q.frame.toWorld(l);
        }
        case Technique::env: {
            const EnvDistribution::Sample e = s.env->sample(u);
            pdf = e.pdf;
            return e.w;
        }
        case Technique::brdf: return detail::sampleBrdf(*s.brdf, q, u, pdf);
    }
    pdf = 0.0;
    return q.n;
}

// One technique's samples, each weighted by the MIS weight against `other`
// (count nOther; 0 = no MIS).
Moments runTechnique(Technique t, const McSetup& s, const QueryCtx& q, const dvec2* pts, int n, Technique other,
                     int nOther) {
    Moments m;
    m.n = n;
    for (int k = 0; k < n; ++k) {
        double pdf = 0.0;
        const dvec3 l = techniqueSample(t, s, q, pts[k], pdf);
        if (!(pdf > 0.0) || !std::isfinite(pdf)) continue;
        const Rgb f = brdfEvalCos(*s.brdf, q.n, q.v, l);
        if (f[0] == 0.0 && f[1] == 0.0 && f[2] == 0.0) continue;
        const Rgb L = lookup(s, l);
        if (L[0] == 0.0 && L[1] == 0.0 && L[2] == 0.0) continue;  // no light: no shadow ray either
        const double vis = s.opt->visibility ? s.opt->visibility(q.index, l) : 1.0;
        if (vis == 0.0) continue;
        double w = 1.0 / pdf;
        if (nOther > 0) {
            const double a = n * pdf, b = nOther * techniquePdf(other, s, q, l);
            w = misWeight(s.opt->heuristic, a, b) / pdf;
        }
        w *= vis;
        m.add({L[0] * f[0] * w, L[1] * f[1] * w, L[2] * f[2] * w});
    }
    return m;
}

// One estimate with `samples` points (one replicate).
McEstimate mcOnce(const McSetup& s, const QueryCtx& q, int samples, std::uint64_t streamBase,
                  std::vector<dvec2>& buf) {
    const IntegrateOptions& opt = *s.opt;
    McEstimate e;
    if (s.mis) {
        const int nb = samples / 2, ne = samples - nb;
        if (nb > 0) e.add(runTechnique(Technique::brdf, s, q, detail::techniquePoints(opt, streamBase, 0, nb, buf), nb, Technique::env, ne));
        if (ne > 0) e.add(runTechnique(Technique::env, s, q, detail::techniquePoints(opt, streamBase, 1, ne, buf), ne, Technique::brdf, nb));
        return e;
    }
    e.add(runTechnique(s.technique, s, q, detail::techniquePoints(opt, streamBase, 0, samples, buf), samples, s.technique, 0));
    return e;
}

QueryResult mcQuery(const McSetup& s, const QueryCtx& q, std::size_t queryIndex) {
    thread_local std::vector<dvec2> buf;
    return detail::replicatedEstimate(*s.opt, queryIndex,
                                      [&](int n, std::uint64_t base) { return mcOnce(s, q, n, base, buf); });
}

// ------------------------------------------------------------------ sh and prefiltered
// Phong through a Phong-filtered value P_e(r): with l = (r.l) r + l_perp, the
// lobe's mean of n.l is (n.r) E[r.l] = (n.r) (e + 1) / (e + 2) when the
// horizon does not clip it, so integral (e+2)/(2pi) (r.l)^e (n.l) L dl
// ~ (n.r) P_e(r): exact for a constant probe, unclipped.
double phongScale(const QueryCtx& q) { return std::max(0.0, glm::dot(q.n, q.r)); }
double ggxPhongExponent(const Brdf& b) { return std::max(0.0, 2.0 / (b.alpha() * b.alpha()) - 2.0); }

// The lobe angular width (radians) that sizes the prefiltered cube.
int prefilteredFace(const Brdf& b, const IntegrateOptions& opt) {
    if (opt.prefilteredSize > 0) return opt.prefilteredSize;
    if (b.kind == BrdfKind::lambert) return 32;
    FilterOptions f;
    f.kernel = b.kind == BrdfKind::phong ? FilterKernel::phong : FilterKernel::ggx;
    f.exponent = std::max(b.exponent, 1e-3);
    f.roughness = std::max(b.roughness, 1e-3);
    const double width = filterKernelWidthRad(f);
    // The mean cube texel, sqrt(4 pi / (6 N^2)) = 1.447 / N, at most half the
    // lobe width, so the filter integrates the lobe (a lobe narrower than a
    // texel is stored as the texel's area average: filter.h) and bilinear
    // lookups between texel centres stay within the lobe's curvature.
    return std::clamp(static_cast<int>(std::ceil(2.0 * 1.447 / width)), 16, 128);
}

FilterOptions prefilterOptions(const Brdf& b, const IntegrateOptions& opt) {
    FilterOptions f;
    f.exec = opt.exec;
    switch (b.kind) {
        case BrdfKind::lambert: f.kernel = FilterKernel::irradiance; break;
        case BrdfKind::phong:
            f.kernel = FilterKernel::phong;
            f.exponent = std::max(b.exponent, 1e-6);
            break;
        case BrdfKind::ggx:
            f.kernel = FilterKernel::ggx;
            f.roughness = std::max(b.roughness, 1e-3);
            break;
    }
    return f;
}

// ------------------------------------------------------------------ strategies
// Each method is a strategy: its setup builds the tables it needs (once per
// call, inside the run's arena) and writes what it did into the run's
// detail; the evaluator it returns integrates one query, const and
// thread-safe. integrate chooses the strategy once (setupMethod) and runs
// the query loop as a template on its type (runQueries under std::visit),
// so no query or sample dispatches on the method again.
struct MethodSetup {
    PreparedProbe::Impl& P;
    const Brdf& brdf;
    const IntegrateOptions& opt;
    bool sun;
};

// The reference's texel table, estimated before it is built: every texel
// counted (an upper bound of the non-zero ones).
Status checkTexelTable(const PreparedProbe::Impl& P) {
    if (P.tableBuilt.load()) return okStatus();
    const double bytes = double(P.width) * P.height * kTexelTableBytes;
    return checkAllocation(bytes,
                           "the reference's texel table (" + std::to_string(P.width) + " x " +
                               std::to_string(P.height) + " texels, " + std::to_string(kTexelTableBytes) +
                               " bytes each)",
                           "a smaller probe lowers it (ibl convert --size N), or a method without the table");
}

struct ReferenceMethod {
    const TexelTable* table;
    const LayoutMap* map;
    const Brdf* brdf;
    QueryResult operator()(const QueryCtx& q) const {
        QueryResult r;
        r.value = referenceQuery(*table, *map, *brdf, q);
        return r;
    }
};
Result<ReferenceMethod> setupReference(const MethodSetup& s, std::string& detail) {
    if (Status st = checkTexelTable(s.P); !st) return st.error();
    s.P.ensureTable();
    char buf[64];
    std::snprintf(buf, sizeof buf, "reference, %zu texels", s.P.table.size());
    detail = buf;
    return ReferenceMethod{&s.P.table, &s.P.map, &s.brdf};
}

struct McMethod {
    McSetup mc;
    QueryResult operator()(const QueryCtx& q) const { return mcQuery(mc, q, q.index); }
};
// ", random" or ", sobol xR replicates": the end of a Monte Carlo run's detail.
std::string samplerDetail(const IntegrateOptions& opt) {
    return opt.sampler == SamplerKind::random
               ? ", random"
               : ", sobol x" + std::to_string(std::min(opt.replicates, opt.samples)) + " replicates";
}

// mis: technique is ignored (brdf + env).
McMethod setupMonteCarlo(const MethodSetup& s, Technique technique, bool mis, std::string& detail) {
    const IntegrateOptions& opt = s.opt;
    McMethod m;
    m.mc.img = &s.P.lookupImage(s.sun);
    m.mc.map = &s.P.map;
    m.mc.brdf = &s.brdf;
    m.mc.opt = &opt;
    m.mc.technique = technique;
    m.mc.mis = mis;
    if (mis || technique == Technique::env) m.mc.env = &s.P.envDistribution(s.sun);
    detail = integrateMethodName(opt.method);
    if (mis) {
        char buf[160];
        std::snprintf(buf, sizeof buf, " %s, %d brdf + %d env", misHeuristicName(opt.heuristic), opt.samples / 2,
                      opt.samples - opt.samples / 2);
        detail += buf;
    } else {
        detail += ", " + std::to_string(opt.samples) + " samples";
    }
    detail += samplerDetail(opt);
    return m;
}

// Product sampling MIS-combined with BRDF sampling (integrate_product.cpp).
struct ProductMethod {
    detail::ProductInputs in;
    QueryResult operator()(const QueryCtx& q) const { return detail::productQuery(in, q); }
};
ProductMethod setupProduct(const MethodSetup& s, std::string& detail) {
    const IntegrateOptions& opt = s.opt;
    ProductMethod m;
    const int level = detail::productLevel(s.brdf, s.P.width, s.P.height);
    m.in = {&s.P.lookupImage(s.sun), &s.P.map, &s.P.envDistribution(s.sun), &s.P.cellLevel(s.sun, level, opt.exec),
            &s.P.cellLevel(s.sun, detail::kProductCoarseLog2, opt.exec), &s.brdf, &opt};
    char buf[160];
    std::snprintf(buf, sizeof buf, "product %s, %d samples (%.0f%% brdf), cells %dx%d and %dx%d texels",
                  misHeuristicName(opt.heuristic), opt.samples, 100.0 * detail::kProductBrdfShare, 1 << level,
                  1 << level, 1 << detail::kProductCoarseLog2, 1 << detail::kProductCoarseLog2);
    detail = buf;
    detail += samplerDetail(opt);
    return m;
}

// Lambert: the exact convolution of the truncated expansion at n; phong and
// ggx: the zonal Phong lobe's convolution read at r (integrate.h, "sh").
struct ShMethod {
    std::shared_ptr<const ShRgb> c;  // convolved for phong and ggx
    int order;
    const Brdf* brdf;
    QueryResult operator()(const QueryCtx& q) const {
        QueryResult r;
        if (brdf->kind == BrdfKind::lambert) {
            const Rgb e = shEvaluateIrradiance(*c, order, q.n);
            for (int k = 0; k < 3; ++k) r.value[k] = brdf->albedo[k] / kPi * std::max(0.0, e[k]);
            return r;
        }
        Rgb p = shEvaluateRadiance(*c, order, q.r);
        for (double& x : p) x = std::max(0.0, x);  // truncation rings below 0
        if (brdf->kind == BrdfKind::phong) {
            const double sc = phongScale(q);
            for (int k = 0; k < 3; ++k) r.value[k] = brdf->albedo[k] * sc * p[k];
        } else {
            const Dfg d = dfgLookup(q.nv, brdf->roughness);
            for (int k = 0; k < 3; ++k) r.value[k] = p[k] * (brdf->f0[k] * d.a + d.b);
        }
        return r;
    }
};
ShMethod setupSh(const MethodSetup& s, std::string& detail) {
    ShRgb c = *s.P.shCoefficients(s.opt.shOrder, s.sun, s.opt.exec);
    if (s.brdf.kind != BrdfKind::lambert) {
        const double e = s.brdf.kind == BrdfKind::phong ? s.brdf.exponent : ggxPhongExponent(s.brdf);
        c = shConvolveZonal(c, s.opt.shOrder, shPhongZonal(e, s.opt.shOrder));
    }
    detail = "sh order " + std::to_string(s.opt.shOrder);
    return ShMethod{std::make_shared<const ShRgb>(std::move(c)), s.opt.shOrder, &s.brdf};
}

// The prefiltered cube read bilinearly at n (lambert) or r, times the BRDF's
// factor: rho / pi, rho (n.r) (phong), F0 A + B (ggx).
struct PrefilteredMethod {
    std::shared_ptr<const Image> cube;  // owns what sampler reads
    detail::CubeSampler sampler;
    const Brdf* brdf;
    QueryResult operator()(const QueryCtx& q) const {
        QueryResult r;
        float px[3];
        double sr;
        sampler.sample(brdf->kind == BrdfKind::lambert ? q.n : q.r, px, sr);
        for (int c = 0; c < 3; ++c) {
            double v = px[c];
            if (brdf->kind == BrdfKind::lambert) v *= brdf->albedo[c] / kPi;
            if (brdf->kind == BrdfKind::phong) v *= brdf->albedo[c] * phongScale(q);
            if (brdf->kind == BrdfKind::ggx) {
                const Dfg d = dfgLookup(q.nv, brdf->roughness);
                v *= brdf->f0[c] * d.a + d.b;
            }
            r.value[c] = v;
        }
        return r;
    }
};
PrefilteredMethod setupPrefiltered(const MethodSetup& s, std::string& detail) {
    const int face = prefilteredFace(s.brdf, s.opt);
    const FilterOptions f = prefilterOptions(s.brdf, s.opt);
    std::shared_ptr<const Image> cube = s.P.prefilteredCube(f, face, s.sun);
    char buf[160];
    std::snprintf(buf, sizeof buf, "prefiltered %s %s cube %d", filterKernelName(f.kernel),
                  filterParameterText(f).c_str(), face);
    detail = buf;
    const detail::CubeSampler sampler(*cube, Layout::vstrip);
    return PrefilteredMethod{std::move(cube), sampler, &s.brdf};
}

using Strategy = std::variant<ReferenceMethod, McMethod, ProductMethod, ShMethod, PrefilteredMethod>;

// The one place a method is mapped to its strategy.
Result<Strategy> setupMethod(const MethodSetup& s, std::string& detail) {
    switch (s.opt.method) {
        case IntegrateMethod::reference: {
            Result<ReferenceMethod> r = setupReference(s, detail);
            if (!r) return r.error();
            return Strategy(std::move(r).value());
        }
        case IntegrateMethod::uniform: return Strategy(setupMonteCarlo(s, Technique::uniform, false, detail));
        case IntegrateMethod::cosine: return Strategy(setupMonteCarlo(s, Technique::cosine, false, detail));
        case IntegrateMethod::brdf: return Strategy(setupMonteCarlo(s, Technique::brdf, false, detail));
        case IntegrateMethod::env: return Strategy(setupMonteCarlo(s, Technique::env, false, detail));
        case IntegrateMethod::mis: return Strategy(setupMonteCarlo(s, Technique::brdf, true, detail));
        case IntegrateMethod::product: return Strategy(setupProduct(s, detail));
        case IntegrateMethod::sh: return Strategy(setupSh(s, detail));
        case IntegrateMethod::prefiltered: return Strategy(setupPrefiltered(s, detail));
    }
    return makeError("unknown integration method");
}

// Every query through `method`, plus the caps (when sun handling is on),
// threaded over queries.
template <class Method>
void runQueries(const Method& method, const std::vector<QueryCtx>& ctx, const PreparedProbe::Impl& P, bool sun,
                const Brdf& brdf, const ExecOptions& exec, std::vector<QueryResult>& results) {
    std::atomic<std::size_t> done{0};
    using Range = tbb::blocked_range<std::size_t>;
    tbb::parallel_for(Range(0, ctx.size(), 1), [&](const Range& rg) {
        for (std::size_t k = rg.begin(); k < rg.end(); ++k) {
            QueryResult r = method(ctx[k]);
            if (sun) {
                const Rgb cv = capsContribution(P.suns, P.sunTexels, brdf, ctx[k]);
                for (int c = 0; c < 3; ++c) r.value[c] += cv[c];
            }
            results[k] = r;
            const std::size_t d = done.fetch_add(1) + 1;
            if (exec.progress) exec.progress(double(d) / ctx.size());
        }
    });
}

}  // namespace

// ------------------------------------------------------------------ integrate
Result<IntegrateRun> integrate(const PreparedProbe& probe, const Brdf& brdf, const IntegrateOptions& opt,
                               const std::vector<Query>& queries) {
    if (!probe.impl()) return makeError("probe not prepared");
    if (Status s = validateBrdf(brdf); !s) return s.error();
    if (isMonteCarlo(opt.method) && (opt.samples < 1 || opt.samples > (1 << 26)))
        return makeError("samples must be in [1, 2^26]");
    if (opt.replicates < 2 || opt.replicates > 64) return makeError("replicates must be in [2, 64]");
    if (opt.method == IntegrateMethod::sh && (opt.shOrder < 0 || opt.shOrder > kShMaxOrder))
        return makeError("sh order must be in [0, " + std::to_string(kShMaxOrder) + "]");
    if (opt.prefilteredSize < 0 || opt.prefilteredSize > 4096) return makeError("prefiltered size must be in [0, 4096]");
    if (opt.visibility && (!isMonteCarlo(opt.method) || sunEnabled(opt)))
        return makeError("visibility needs a Monte Carlo method with sun handling off");
    std::vector<QueryCtx> ctx(queries.size());
    for (std::size_t k = 0; k < queries.size(); ++k) {
        const Query& q = queries[k];
        const std::optional<dvec3> n = normalizeDirection(q.n), v = normalizeDirection(q.v);
        if (!n || !v) return makeError("query " + std::to_string(k) + ": zero or non-finite direction");
        ctx[k] = makeCtx({*n, *v});
        ctx[k].index = k;
        if (!(ctx[k].nv > 0.0)) {
            char buf[64];
            std::snprintf(buf, sizeof buf, "%.6g", ctx[k].nv);
            return makeError("query " + std::to_string(k) + ": view below the horizon (n.v = " + buf + ")");
        }
    }

    PreparedProbe::Impl& P = *probe.impl();
    IntegrateRun run;
    run.results.resize(queries.size());
    const bool sun = sunEnabled(opt);
    Status status = okStatus();
    auto body = [&] {
        const auto t0 = Clock::now();
        if (sun) {
            P.ensureSuns();
            run.suns = P.suns;
        }
        Result<Strategy> strategy = setupMethod({P, brdf, opt, sun}, run.detail);
        if (!strategy) {
            status = strategy.error();
            return;
        }
        if (sun) {
            char buf[64];
            std::snprintf(buf, sizeof buf, "; sun: %zu cap%s", P.suns.size(), P.suns.size() == 1 ? "" : "s");
            run.detail += buf;
        }
        run.setupSeconds = secondsSince(t0);
        const auto t1 = Clock::now();
        std::visit([&](const auto& method) { runQueries(method, ctx, P, sun, brdf, opt.exec, run.results); },
                   strategy.value());
        run.querySeconds = secondsSince(t1);
    };
    if (opt.exec.threads > 0) {
        tbb::task_arena arena(opt.exec.threads);
        arena.execute(body);
    } else {
        body();
    }
    if (!status) return status.error();
    return run;
}

}  // namespace ibl
