// BRDFs, the split-sum DFG table and the cap-light irradiance of integrate.h.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <mutex>
#include <vector>

#include "ibl/integrate.h"
#include "integrate_internal.h"
#include "maps.h"
#include "parallel.h"

namespace ibl {

namespace {

bool inUnit(double x) { return std::isfinite(x) && x >= 0.0 && x <= 1.0; }

std::string rgbText(const Rgb& c) {
    char buf[96];
    if (c[0] == c[1] && c[1] == c[2])
        std::snprintf(buf, sizeof buf, "%g", c[0]);
    else
        std::snprintf(buf, sizeof buf, "%g,%g,%g", c[0], c[1], c[2]);
    return buf;
}

}  // namespace

std::optional<BrdfKind> parseBrdfKind(std::string_view name) { return parseEnum(kBrdfKindNames, name); }
const char* brdfKindName(BrdfKind kind) { return enumName(kBrdfKindNames, kind); }

double Brdf::alpha() const { return std::max(kMinGgxAlpha, roughness * roughness); }

Status validateBrdf(const Brdf& b) {
    for (double a : b.albedo)
        if (!inUnit(a)) return makeError("albedo must be in [0, 1] per channel");
    for (double f : b.f0)
        if (!inUnit(f)) return makeError("f0 must be in [0, 1] per channel");
    if (!std::isfinite(b.exponent) || b.exponent < 0.0 || b.exponent > 1e7)
        return makeError("phong exponent must be in [0, 1e7]");
    if (!inUnit(b.roughness)) return makeError("roughness must be in [0, 1]");
    return okStatus();
}

std::string brdfDescription(const Brdf& b) {
    char buf[64];
    switch (b.kind) {
        case BrdfKind::lambert: return "lambert albedo=" + rgbText(b.albedo);
        case BrdfKind::phong:
            std::snprintf(buf, sizeof buf, "phong e=%g albedo=", b.exponent);
            return buf + rgbText(b.albedo);
        case BrdfKind::ggx:
            std::snprintf(buf, sizeof buf, "ggx p=%g f0=", b.roughness);
            return buf + rgbText(b.f0);
    }
    return "?";
}

Rgb brdfEvalCos(const Brdf& b, const dvec3& n, const dvec3& v, const dvec3& l) {
    const double nl = glm::dot(n, l), nv = glm::dot(n, v);
    if (nl <= 0.0 || nv <= 0.0) return {0, 0, 0};
    switch (b.kind) {
        case BrdfKind::lambert: {
            const double k = nl / detail::kPi;
            return {b.albedo[0] * k, b.albedo[1] * k, b.albedo[2] * k};
        }
        case BrdfKind::phong: {
            const double rl = glm::dot(reflectDir(v, n), l);
            if (rl <= 0.0) return {0, 0, 0};
            const double k = (b.exponent + 2.0) / (2.0 * detail::kPi) * std::pow(rl, b.exponent) * nl;
            return {b.albedo[0] * k, b.albedo[1] * k, b.albedo[2] * k};
        }
        case BrdfKind::ggx: {
            const Frame fr = Frame::fromNormal(n);
            const dvec3 vl = fr.toLocal(v), ll = fr.toLocal(l);
            const dvec3 h = vl + ll;
            const double hlen = glm::length(h);
            if (hlen <= 0.0) return {0, 0, 0};
            const double a = b.alpha();
            const double vh = std::clamp(glm::dot(vl, h) / hlen, 0.0, 1.0);
            const double k = ggxD(h, a) * ggxG2(vl, ll, a) / (4.0 * nv);  // f cos / F
            const double s = std::pow(1.0 - vh, 5.0);
            Rgb out;
            for (int c = 0; c < 3; ++c) out[c] = k * (b.f0[c] + (1.0 - b.f0[c]) * s);
            return out;
        }
    }
    return {0, 0, 0};
}

// ------------------------------------------------------------------ BRDF sampling
namespace detail {

dvec3 sampleBrdf(const Brdf& b, const QueryCtx& q, const dvec2& u, double& pdf) {
    switch (b.kind) {
        case BrdfKind::lambert: {
            const dvec3 l = sampleCosineHemisphere(u);
            pdf = cosineHemispherePdf(l);
            return q.frame.toWorld(l);
        }
        case BrdfKind::phong: {
            const dvec3 l = samplePhongLobe(u, b.exponent);
            pdf = phongLobePdf(l, b.exponent);
            return q.rFrame.toWorld(l);
        }
        case BrdfKind::ggx: {
            const double a = b.alpha();
            const dvec3 h = sampleGgxVndf(q.vLocal, u, a);
            const dvec3 l = 2.0 * glm::dot(q.vLocal, h) * h - q.vLocal;
            pdf = ggxVndfPdf(q.vLocal, l, a);
            return q.frame.toWorld(l);
        }
    }
    pdf = 0.0;
    return q.n;
}

double brdfPdf(const Brdf& b, const QueryCtx& q, const dvec3& l) {
    switch (b.kind) {
        case BrdfKind::lambert: return cosineHemispherePdf(q.frame.toLocal(l));
        case BrdfKind::phong: return phongLobePdf(q.rFrame.toLocal(l), b.exponent);
        case BrdfKind::ggx: return ggxVndfPdf(q.vLocal, q.frame.toLocal(l), b.alpha());
    }
    return 0.0;
}

}  // namespace detail

// ------------------------------------------------------------------ DFG
// A and B by VNDF sampling: with h drawn from the visible normals of v and
// l = reflect(v, h), f cos / pdf = F G2 / G1(v) (Heitz 2018, eq. 19), so
// A = E[(1 - Fc) G2 / G1], B = E[Fc G2 / G1], Fc = (1 - v.h)^5. The points
// are an Owen-scrambled Sobol set: the integrand is smooth in (u1, u2), and
// the error at 4096 points is ~1e-5 (measured against 2^20 points).
Dfg dfgIntegrate(double nDotV, double roughness, int samples) {
    const double nv = std::clamp(nDotV, 1e-6, 1.0);
    const dvec3 v{std::sqrt(std::max(0.0, 1.0 - nv * nv)), 0.0, nv};
    const double a = std::max(kMinGgxAlpha, roughness * roughness);
    std::vector<dvec2> pts(static_cast<std::size_t>(std::max(1, samples)));
    generatePoints2D(SamplerKind::sobol, 0x5d0f, 0, static_cast<int>(pts.size()), pts.data());
    const double g1v = ggxG1(v, a);
    double sa = 0.0, sb = 0.0;
    for (const dvec2& u : pts) {
        const dvec3 h = sampleGgxVndf(v, u, a);
        const double vh = glm::dot(v, h);
        const dvec3 l = 2.0 * vh * h - v;
        if (l.z <= 0.0 || vh <= 0.0) continue;
        const double w = ggxG2(v, l, a) / g1v;
        const double fc = std::pow(1.0 - std::min(1.0, vh), 5.0);
        sa += (1.0 - fc) * w;
        sb += fc * w;
    }
    const double inv = 1.0 / static_cast<double>(pts.size());
    return {sa * inv, sb * inv};
}

namespace {

constexpr int kDfgSize = 64;
constexpr int kDfgSamples = 1024;

// Grid point k of the n.v axis: n.v = k / (size - 1), the first clamped to
// 1e-3 (grazing; below that the table is extrapolated flat).
double dfgNv(int k) { return std::max(1e-3, double(k) / (kDfgSize - 1)); }

const std::vector<Dfg>& dfgTable() {
    static std::vector<Dfg> table;
    static std::once_flag once;
    std::call_once(once, [] {
        table.resize(kDfgSize * kDfgSize);
        ExecOptions exec;
        detail::parallelEachRow(kDfgSize, exec, [&](int r) {
            const double p = double(r) / (kDfgSize - 1);
            for (int k = 0; k < kDfgSize; ++k) table[r * kDfgSize + k] = dfgIntegrate(dfgNv(k), p, kDfgSamples);
        });
    });
    return table;
}

}  // namespace

Dfg dfgLookup(double nDotV, double roughness) {
    const std::vector<Dfg>& t = dfgTable();
    const double p = std::clamp(roughness, 0.0, 1.0) * (kDfgSize - 1);
    const double nv = std::clamp(nDotV, 0.0, 1.0);
    // n.v axis: uniform except the first point (1e-3 instead of 0).
    double x = nv * (kDfgSize - 1);
    if (nv < dfgNv(1)) x = (nv <= dfgNv(0)) ? 0.0 : (nv - dfgNv(0)) / (dfgNv(1) - dfgNv(0));
    const int i0 = std::min(kDfgSize - 2, static_cast<int>(x)), j0 = std::min(kDfgSize - 2, static_cast<int>(p));
    const double fx = std::clamp(x - i0, 0.0, 1.0), fy = std::clamp(p - j0, 0.0, 1.0);
    const Dfg& a = t[j0 * kDfgSize + i0];
    const Dfg& b = t[j0 * kDfgSize + i0 + 1];
    const Dfg& c = t[(j0 + 1) * kDfgSize + i0];
    const Dfg& d = t[(j0 + 1) * kDfgSize + i0 + 1];
    auto mix = [&](double pa, double pb, double pc, double pd) {
        return (1 - fy) * ((1 - fx) * pa + fx * pb) + fy * ((1 - fx) * pc + fx * pd);
    };
    return {mix(a.a, b.a, c.a, d.a), mix(a.b, b.b, c.b, d.b)};
}

// ------------------------------------------------------------------ caps
// Irradiance of a unit-radiance cap of half-angle s (sigma) whose centre is at
// angle theta from n. Wholly above the horizon (theta <= pi/2 - s): the
// projected solid angle pi sin^2(s) cos(theta). Straddling: Snyder's closed
// form ("Area light sources for real-time graphics", 1996; the sphere-light
// illuminance of Lagarde & de Rousiers 2014, eq. 46): with x = cot(s),
// y = -x cot(theta),
//   E = (cos(theta) acos(y) - x sin(theta) sqrt(1 - y^2)) sin^2(s)
//       + atan(sin(theta) sqrt(1 - y^2) / x).
double capIrradiance(double cosTheta, double halfAngle) {
    const double s = std::clamp(halfAngle, 0.0, detail::kPi);
    const double ct = std::clamp(cosTheta, -1.0, 1.0);
    if (s <= 0.0) return 0.0;
    const double theta = std::acos(ct);
    if (theta + s <= 0.5 * detail::kPi) {
        const double ss = std::sin(s);
        return detail::kPi * ss * ss * ct;
    }
    if (theta - s >= 0.5 * detail::kPi) return 0.0;
    if (s >= 0.5 * detail::kPi) {
        // A cap wider than a hemisphere: the complement (a cap of pi - s around
        // -d) subtracted from the full hemisphere's pi.
        return detail::kPi - capIrradiance(-ct, detail::kPi - s);
    }
    const double st = std::sin(theta), ss = std::sin(s), cs = std::cos(s);
    const double x = cs / ss;  // cot(s)
    const double y = std::clamp(-x * ct / std::max(st, 1e-300), -1.0, 1.0);
    const double q = st * std::sqrt(std::max(0.0, 1.0 - y * y));
    const double e = (ct * std::acos(y) - x * q) * ss * ss + std::atan2(q * ss, cs);
    return std::max(0.0, e);
}

}  // namespace ibl
