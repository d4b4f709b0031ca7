// Integrators (ibl/integrate.h) against independent oracles: the exhaustive
// reference against a quadrature written here, every method against closed
// forms (CONVENTIONS.md "Analytic probes"), unbiasedness and honest standard
// errors of the Monte Carlo methods, the sun caps, capIrradiance and the DFG
// table, extreme inputs and determinism.
//
// Written against integrate.h and CONVENTIONS.md only: every expected value
// comes from a closed form or from the oracle section below (own BRDFs, own
// texel quadrature, own GGX albedo quadrature, own cap quadrature). Every
// tolerance says where it comes from; "measured" figures were measured with
// the oracle of this file on the same probes (not with the code under test).
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <limits>
#include <numbers>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "ibl/integrate.h"
#include "ibl/io.h"
#include "ibl/sh.h"
#include "ibl/synth.h"
#include "test_util.h"

namespace ibl {
namespace {

using test::kPi;

// ---------------------------------------------------------------- oracle
// Everything in this section is written from CONVENTIONS.md and the comment
// of integrate.h only: the BRDFs, the texel quadrature, the GGX directional
// albedo and the cap irradiance are re-derived here, independently of
// libibl/src/integrate*.cpp.

constexpr double kDeg = kPi / 180.0;

Image mustSynth(SynthKind kind, const SynthParams& p, Layout layout, long long n) {
    auto r = synthesize(kind, p, layout, n);
    EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.error().message);
    return r.ok() ? std::move(r).value() : Image();
}

double luminance(const double* rgb) { return 0.2126 * rgb[0] + 0.7152 * rgb[1] + 0.0722 * rgb[2]; }

// Smith Lambda for GGX of a direction making cosine c with n:
// (-1 + sqrt(1 + alpha^2 tan^2)) / 2, tan^2 = (1 - c^2) / c^2.
double ownLambda(double c, double alpha) {
    const double tan2 = std::max(0.0, 1.0 - c * c) / (c * c);
    return 0.5 * (-1.0 + std::sqrt(1.0 + alpha * alpha * tan2));
}

// f(l, v) max(0, n.l) of the integrate.h BRDFs, per channel.
Rgb ownBrdfCos(const Brdf& b, const dvec3& n, const dvec3& v, const dvec3& l) {
    const double nl = glm::dot(n, l), nv = glm::dot(n, v);
    if (nl <= 0.0 || nv <= 0.0) return {0, 0, 0};
    switch (b.kind) {
        case BrdfKind::lambert:
            return {b.albedo[0] / kPi * nl, b.albedo[1] / kPi * nl, b.albedo[2] / kPi * nl};
        case BrdfKind::phong: {
            const dvec3 r = 2.0 * nv * n - v;
            const double k = (b.exponent + 2.0) / (2.0 * kPi) * std::pow(std::max(0.0, glm::dot(r, l)), b.exponent) * nl;
            return {b.albedo[0] * k, b.albedo[1] * k, b.albedo[2] * k};
        }
        case BrdfKind::ggx: {
            const double alpha = std::max(1e-7, b.roughness * b.roughness), a2 = alpha * alpha;
            const dvec3 h = glm::normalize(v + l);
            const double nh = glm::dot(n, h), vh = glm::dot(v, h);
            if (nh <= 0.0) return {0, 0, 0};
            const double d0 = nh * nh * (a2 - 1.0) + 1.0;
            const double D = a2 / (kPi * d0 * d0);
            const double G2 = 1.0 / (1.0 + ownLambda(nv, alpha) + ownLambda(nl, alpha));
            const double s = std::pow(1.0 - std::max(0.0, vh), 5.0);
            Rgb out;
            for (int c = 0; c < 3; ++c) out[c] = D * G2 * (b.f0[c] + (1.0 - b.f0[c]) * s) / (4.0 * nl * nv) * nl;
            return out;
        }
    }
    return {0, 0, 0};
}

// Every texel with data and a finite RGB value: fn(i, j, solid angle, pixel).
template <class Fn>
void forEachFiniteTexel(const Image& img, const LayoutMap& map, Fn&& fn) {
    for (int j = 0; j < img.height; ++j)
        for (int i = 0; i < img.width; ++i) {
            const double sr = map.texelSolidAngle(i, j);
            const float* px = img.at(i, j);
            if (sr <= 0.0 || !std::isfinite(px[0]) || !std::isfinite(px[1]) || !std::isfinite(px[2])) continue;
            fn(i, j, sr, px);
        }
}

// The exhaustive texel quadrature of integrate.h ("reference"):
// sum over texels s of L_s f(w_s, v) max(0, n.w_s) Omega_s, texel-centre
// directions, exact solid angles, non-finite texels as 0, in double.
Rgb ownQuadrature(const Image& img, Layout layout, const Brdf& b, dvec3 n, dvec3 v) {
    n = glm::normalize(n);
    v = glm::normalize(v);
    const LayoutMap map(layout, img.width, img.height);
    Rgb sum{0, 0, 0};
    forEachFiniteTexel(img, map, [&](int i, int j, double sr, const float* px) {
        dvec3 w;
        if (!map.texelDirection(i, j, w)) return;
        const Rgb f = ownBrdfCos(b, n, v, glm::normalize(w));
        for (int c = 0; c < 3; ++c) sum[c] += double(px[c]) * f[c] * sr;
    });
    return sum;
}

// The reference exactly as integrate.h specifies it ("reference" and the
// kReference* constants), written from the header's text: the midpoint sum,
// then, for phong and ggx lobes narrow against the texels, every texel whose
// midpoint weight (f cos with F = 1) is >= kReferenceCandidate of the largest
// gets s x s sub-texel samples, s = ceil(16 sqrt(Omega) / width) in [1, 32],
// width 1/sqrt(e+1) (phong) or 2.6 alpha n.v (ggx).
Rgb ownReference(const Image& img, Layout layout, const Brdf& b, dvec3 n, dvec3 v) {
    n = glm::normalize(n);
    v = glm::normalize(v);
    Rgb sum = ownQuadrature(img, layout, b, n, v);
    if (b.kind == BrdfKind::lambert) return sum;
    const double alpha = std::max(1e-7, b.roughness * b.roughness);
    const double width = b.kind == BrdfKind::phong ? 1.0 / std::sqrt(b.exponent + 1.0) : 2.6 * alpha * glm::dot(n, v);
    Brdf unitF = b;
    unitF.f0 = {1, 1, 1};
    unitF.albedo = {1, 1, 1};
    const LayoutMap map(layout, img.width, img.height);
    double maxW = 0.0, maxLen = 0.0;
    forEachFiniteTexel(img, map, [&](int i, int j, double sr, const float* px) {
        dvec3 w;
        if ((px[0] == 0.0f && px[1] == 0.0f && px[2] == 0.0f) || !map.texelDirection(i, j, w)) return;
        maxW = std::max(maxW, ownBrdfCos(unitF, n, v, glm::normalize(w))[0]);
        maxLen = std::max(maxLen, std::sqrt(sr));
    });
    auto subs = [&](double len) { return std::clamp(static_cast<int>(std::ceil(16.0 * len / width)), 1, 32); };
    if (maxW <= 0.0 || subs(maxLen) <= 1) return sum;
    forEachFiniteTexel(img, map, [&](int i, int j, double sr, const float* px) {
        dvec3 w;
        if ((px[0] == 0.0f && px[1] == 0.0f && px[2] == 0.0f) || !map.texelDirection(i, j, w)) return;
        w = glm::normalize(w);
        const int k = subs(std::sqrt(sr));
        if (k <= 1 || ownBrdfCos(unitF, n, v, w)[0] < 1e-5 * maxW) return;
        const Rgb mid = ownBrdfCos(b, n, v, w);
        Rgb acc{0, 0, 0};
        double jsum = 0.0;
        for (int bb = 0; bb < k; ++bb)
            for (int a = 0; a < k; ++a) {
                const double u = (i + (a + 0.5) / k) / img.width, vv = (j + (bb + 0.5) / k) / img.height;
                dvec3 d;
                if (!map.toDirection(u, vv, d)) continue;
                const double jw = map.jacobian(u, vv);
                const Rgb f = ownBrdfCos(b, n, v, glm::normalize(d));
                for (int c = 0; c < 3; ++c) acc[c] += f[c] * jw;
                jsum += jw;
            }
        if (jsum <= 0.0) return;
        for (int c = 0; c < 3; ++c) sum[c] += double(px[c]) * sr * (acc[c] / jsum - mid[c]);
    });
    return sum;
}

// The integral of the piecewise-constant probe itself (what every MC method
// estimates): each texel's value times the integral of f cos over the texel,
// by a k x k midpoint rule in (u, v) weighted by the layout's Jacobian (the
// mean of f cos over the texel, times its exact solid angle).
Rgb ownPiecewiseIntegral(const Image& img, Layout layout, const Brdf& b, dvec3 n, dvec3 v, int k) {
    n = glm::normalize(n);
    v = glm::normalize(v);
    const LayoutMap map(layout, img.width, img.height);
    Rgb sum{0, 0, 0};
    forEachFiniteTexel(img, map, [&](int i, int j, double sr, const float* px) {
        Rgb acc{0, 0, 0};
        double jsum = 0.0;
        for (int bb = 0; bb < k; ++bb)
            for (int a = 0; a < k; ++a) {
                const double u = (i + (a + 0.5) / k) / img.width, vv = (j + (bb + 0.5) / k) / img.height;
                dvec3 w;
                if (!map.toDirection(u, vv, w)) continue;
                const double jw = map.jacobian(u, vv);
                const Rgb f = ownBrdfCos(b, n, v, glm::normalize(w));
                for (int c = 0; c < 3; ++c) acc[c] += f[c] * jw;
                jsum += jw;
            }
        if (jsum <= 0.0) return;
        for (int c = 0; c < 3; ++c) sum[c] += double(px[c]) * acc[c] / jsum * sr;
    });
    return sum;
}

// GGX directional albedo split into the DFG terms of integrate.h, by my own
// deterministic quadrature. With l = reflect(v, h), dl = 4 (v.h) dh, so
//   integral f (n.l) dl = integral D(h) G2 F (v.h) / (n.v) dh,
// and with tan(theta_h) = alpha tan(psi) the NDF measure becomes
// D(h) (n.h) dh = sin(2 psi) dpsi dphi / (2 pi) (psi in [0, pi/2]; this is the
// NDF CDF u = sin^2 psi), a smooth map even at theta_h -> 90 deg:
//   = integral G2 F (v.h) / ((n.v)(n.h)) sin(2 psi) dpsi dphi / (2 pi)
// restricted to v.h > 0 and n.l > 0. The integrand is continuous (G2 -> 0 at
// the horizon of l, v.h -> 0 at the other edge), so a midpoint grid converges
// as O(h^2); v in the x-z plane makes it even in phi (integrate [0, pi], x 2).
Dfg ownDfg(double nDotV, double roughness, int npsi = 1024, int nphi = 1024) {
    const double alpha = std::max(1e-7, roughness * roughness), a2 = alpha * alpha;
    const dvec3 v{std::sqrt(std::max(0.0, 1.0 - nDotV * nDotV)), 0.0, nDotV};
    const double lv = ownLambda(nDotV, alpha);
    double A = 0.0, B = 0.0, measure = 0.0;
    for (int ip = 0; ip < npsi; ++ip) {
        const double psi = 0.5 * kPi * (ip + 0.5) / npsi;
        const double cp = std::cos(psi), sp = std::sin(psi), r = std::sqrt(cp * cp + a2 * sp * sp);
        const double ct = cp / r, st = alpha * sp / r, jac = 2.0 * sp * cp;
        measure += jac * nphi;
        for (int ia = 0; ia < nphi; ++ia) {
            const double phi = kPi * (ia + 0.5) / nphi;
            const dvec3 h{st * std::cos(phi), st * std::sin(phi), ct};
            const double vh = glm::dot(v, h);
            if (vh <= 0.0) continue;
            const double nl = 2.0 * vh * ct - nDotV;  // l = 2 (v.h) h - v
            if (nl <= 0.0) continue;
            const double G2 = 1.0 / (1.0 + lv + ownLambda(nl, alpha));
            const double w = G2 * vh / (nDotV * ct) * jac;
            const double s = std::pow(1.0 - vh, 5.0);
            A += w * (1.0 - s);
            B += w * s;
        }
    }
    // normalised by the grid's own total NDF measure (exactly 1 in the
    // limit), so that the midpoint error of the measure itself cancels
    return {A / measure, B / measure};
}

// Irradiance of a unit-radiance cap of half-angle t whose centre makes angle
// theta with n, the part below the horizon clipped. In cap polar coordinates
// (alpha from the cap centre, azimuth phi measured from the plane of n and d):
//   n.w = cos(alpha) cos(theta) + sin(alpha) sin(theta) cos(phi) = P + Q cos(phi)
//   E = integral_0^t sin(alpha) g(alpha) d alpha, g = integral_0^{2 pi} max(0, P + Q cos phi) dphi,
// and g in closed form: 2 pi P when P >= |Q|, 0 when P <= -|Q|, else with
// phi0 = acos(-P / |Q|): 2 (P phi0 + |Q| sin phi0). The outer integral is
// adaptive Simpson to ~1e-15 absolute (its integrand has square-root kinks
// where P = |Q|, which adaptivity resolves).
double capInner(double alpha, double cosTheta, double sinTheta) {
    const double P = std::cos(alpha) * cosTheta, Q = std::abs(std::sin(alpha) * sinTheta);
    if (P >= Q) return 2.0 * kPi * P;
    if (P <= -Q) return 0.0;
    const double phi0 = std::acos(std::clamp(-P / Q, -1.0, 1.0));
    return 2.0 * (P * phi0 + Q * std::sin(phi0));
}

template <class F>
double adaptiveSimpson(const F& f, double a, double b, double fa, double fm, double fb, double whole, double eps, int depth) {
    const double m = 0.5 * (a + b), lm = 0.5 * (a + m), rm = 0.5 * (m + b);
    const double flm = f(lm), frm = f(rm);
    const double left = (m - a) / 6.0 * (fa + 4.0 * flm + fm), right = (b - m) / 6.0 * (fm + 4.0 * frm + fb);
    if (depth <= 0 || std::abs(left + right - whole) <= 15.0 * eps) return left + right + (left + right - whole) / 15.0;
    return adaptiveSimpson(f, a, m, fa, flm, fm, left, 0.5 * eps, depth - 1) +
           adaptiveSimpson(f, m, b, fm, frm, fb, right, 0.5 * eps, depth - 1);
}

double ownCapIrradiance(double cosTheta, double halfAngle) {
    const double sinTheta = std::sqrt(std::max(0.0, 1.0 - cosTheta * cosTheta));
    auto f = [&](double a) { return std::sin(a) * capInner(a, cosTheta, sinTheta); };
    // split the range into 16 pieces so that a kink never hides between samples
    double sum = 0.0;
    const int pieces = 16;
    for (int k = 0; k < pieces; ++k) {
        const double a = halfAngle * k / pieces, b = halfAngle * (k + 1) / pieces;
        const double fa = f(a), fm = f(0.5 * (a + b)), fb = f(b);
        sum += adaptiveSimpson(f, a, b, fa, fm, fb, (b - a) / 6.0 * (fa + 4.0 * fm + fb), 1e-17, 40);
    }
    return sum;
}
// ---------------------------------------------------------------- end oracle

// ---------------------------------------------------------------- helpers

// An orthonormal tangent of unit n (my own, not sampling.h's Frame).
dvec3 tangentOf(const dvec3& n) {
    const dvec3 a = std::abs(n.x) < 0.8 ? dvec3(1, 0, 0) : dvec3(0, 1, 0);
    return glm::normalize(glm::cross(n, a));
}
// The view at cosine cosNV from unit n, turned by azimuth az about n.
dvec3 viewAt(const dvec3& n, double cosNV, double az = 0.3) {
    const dvec3 t = tangentOf(n), b = glm::cross(n, t);
    const double s = std::sqrt(std::max(0.0, 1.0 - cosNV * cosNV));
    return glm::normalize(cosNV * n + s * (std::cos(az) * t + std::sin(az) * b));
}
// count directions spread evenly over the sphere (Fibonacci lattice).
std::vector<dvec3> fibonacciSphere(int count) {
    std::vector<dvec3> out;
    const double golden = kPi * (3.0 - std::sqrt(5.0));
    for (int k = 0; k < count; ++k) {
        const double z = 1.0 - (2.0 * k + 1.0) / count, r = std::sqrt(std::max(0.0, 1.0 - z * z));
        out.push_back({r * std::cos(golden * k), z, r * std::sin(golden * k)});
    }
    return out;
}
// count directions spread evenly over the cone of half-angle maxAngle about d.
std::vector<dvec3> fibonacciCone(const dvec3& d, double maxAngle, int count) {
    std::vector<dvec3> out;
    const dvec3 t = tangentOf(d), b = glm::cross(d, t);
    const double golden = kPi * (3.0 - std::sqrt(5.0));
    for (int k = 0; k < count; ++k) {
        const double c = 1.0 - (1.0 - std::cos(maxAngle)) * (k + 0.5) / count, s = std::sqrt(1.0 - c * c);
        out.push_back(glm::normalize(c * d + s * (std::cos(golden * k) * t + std::sin(golden * k) * b)));
    }
    return out;
}

PreparedProbe mustPrepare(const Image& img, Layout layout, const SunOptions& sun = {}) {
    auto r = PreparedProbe::create(img, layout, sun);
    EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.error().message);
    return std::move(r).value();  // throws (a reported test failure) when it failed
}

IntegrateRun mustIntegrate(const PreparedProbe& probe, const Brdf& brdf, const IntegrateOptions& opt,
                           const std::vector<Query>& queries) {
    auto r = integrate(probe, brdf, opt, queries);
    EXPECT_TRUE(r.ok()) << integrateMethodName(opt.method) << ": " << (r.ok() ? "" : r.error().message);
    IntegrateRun run = std::move(r).value();
    EXPECT_EQ(run.results.size(), queries.size());
    return run;
}

IntegrateOptions methodOptions(IntegrateMethod m, int samples = 256, SamplerKind s = SamplerKind::random,
                               std::uint64_t seed = 1) {
    IntegrateOptions o;
    o.method = m;
    o.samples = samples;
    o.sampler = s;
    o.seed = seed;
    return o;
}

Brdf lambert(Rgb rho = {0.8, 0.8, 0.8}) { return Brdf{.kind = BrdfKind::lambert, .albedo = rho}; }
Brdf phong(double e, Rgb rho = {0.8, 0.8, 0.8}) { return Brdf{.kind = BrdfKind::phong, .albedo = rho, .exponent = e}; }
Brdf ggx(double p, Rgb f0 = {0.04, 0.5, 1.0}) { return Brdf{.kind = BrdfKind::ggx, .roughness = p, .f0 = f0}; }

std::string describe(IntegrateMethod m, const Brdf& b, Layout l, const Query& q) {
    std::ostringstream s;
    s << integrateMethodName(m) << " " << brdfDescription(b) << " " << layoutName(l) << " n=(" << q.n.x << ","
      << q.n.y << "," << q.n.z << ") n.v=" << glm::dot(glm::normalize(q.n), glm::normalize(q.v));
    return s.str();
}

// One query's result against an expected value, per channel. Monte Carlo:
// |estimate - exact| <= max(4 stderr, disc |exact|): disc is the
// discretisation of the probe (the MC methods estimate the integral of the
// piecewise-constant probe, which differs from the closed form by O(h^2)).
// Deterministic methods: |value - exact| <= disc |exact| + absTol.
void expectNear(const QueryResult& r, const Rgb& exact, bool mc, double disc, double absTol, const std::string& what) {
    for (int c = 0; c < 3; ++c) {
        const double err = std::abs(r.value[c] - exact[c]);
        const double tol = mc ? std::max(4.0 * r.stderror[c], disc * std::abs(exact[c]) + absTol)
                              : disc * std::abs(exact[c]) + absTol;
        EXPECT_LE(err, tol) << what << " channel " << c << ": got " << r.value[c] << " +- " << r.stderror[c]
                            << ", want " << exact[c] << " (rel err " << err / std::abs(exact[c]) << ")";
    }
}

// ================================================================ 1. reference
// The reference is defined (integrate.h) as the texel-centre midpoint
// quadrature in double with narrow lobes refined inside their texels, which
// ownReference computes independently from that text: the two sums have the same
// terms, so they agree to accumulated rounding (~1e-13 relative for 3e4
// non-negative terms); 1e-6 relative leaves room for a different summation
// order, a different but equivalent form of D (CONVENTIONS' form vs the
// cancellation-free one of sampling.h: ~1e-12 relative at alpha = 0.01) and
// float directions would not pass it (1e-7 per component, amplified by the
// lobe's slope e = 50 / alpha^-2 = 1e4 to > 1e-4).
TEST(Integrate, ReferenceEqualsOwnQuadrature) {
    const Image sunsky = mustSynth(SynthKind::sunsky, synthDefaults(SynthKind::sunsky), Layout::latlong, 256);
    SynthParams lp;
    lp.value = {1.0, 0.8, 0.6};
    lp.gradient = {0.7, -0.5, 0.3};
    lp.direction = glm::normalize(dvec3(0.2, 0.9, -0.4));
    const Image linearCube = mustSynth(SynthKind::linear, lp, Layout::vstrip, 32);
    const Image sunskyCube = mustSynth(SynthKind::sunsky, synthDefaults(SynthKind::sunsky), Layout::vstrip, 32);
    const std::vector<Brdf> brdfs = {lambert({0.9, 0.5, 0.2}), phong(50, {0.7, 0.6, 0.5}), ggx(0.1, {0.04, 0.5, 0.95}),
                                     ggx(0.3, {0.04, 0.5, 0.95}), ggx(0.7, {0.04, 0.5, 0.95})};
    std::vector<Query> queries;
    const dvec3 sunDir = synthDefaults(SynthKind::sunsky).direction;
    for (auto [n, cosNV] : std::vector<std::pair<dvec3, double>>{
             {{0, 1, 0}, 1.0}, {{0.3, 0.8, -0.5}, 0.7}, {{-0.7, 0.1, 0.7}, 0.3}, {{0.2, -0.9, 0.4}, 0.05}})
        queries.push_back({glm::normalize(n), viewAt(glm::normalize(n), cosNV)});
    // a mirror-like view of the sun: r = the sun direction (the hardest lobe)
    {
        const dvec3 n = glm::normalize(sunDir + dvec3(0, 1, 0));
        queries.push_back({n, reflectDir(glm::normalize(sunDir), n)});
    }
    const std::pair<const Image*, Layout> probes[] = {
        {&sunsky, Layout::latlong}, {&sunskyCube, Layout::vstrip}, {&linearCube, Layout::vstrip}};
    for (auto [img, layout] : probes) {
        const PreparedProbe probe = mustPrepare(*img, layout);
        for (const Brdf& b : brdfs) {
            IntegrateOptions o = methodOptions(IntegrateMethod::reference);
            o.sun = SunMode::off;
            const IntegrateRun run = mustIntegrate(probe, b, o, queries);
            for (size_t q = 0; q < queries.size() && q < run.results.size(); ++q) {
                const Rgb want = ownReference(*img, layout, b, queries[q].n, queries[q].v);
                for (int c = 0; c < 3; ++c) {
                    ASSERT_GT(want[c], 0.0) << "the oracle must see light: " << describe(IntegrateMethod::reference, b, layout, queries[q]);
                    EXPECT_NEAR(run.results[q].value[c], want[c], 1e-6 * want[c])
                        << describe(IntegrateMethod::reference, b, layout, queries[q]) << " channel " << c;
                    EXPECT_EQ(run.results[q].stderror[c], 0.0);
                }
            }
        }
    }
}

// Why the reference refines narrow lobes: on a 128 x 64 sunsky latlong
// (texels 2.8 degrees) a ggx 0.1 lobe (~0.9 degrees) falls between texel
// centres, and the plain midpoint rule misses the integral of the
// piecewise-constant probe (the quantity every MC method estimates) by
// percents, while the refined reference matches a dense 32 x 32 sub-texel
// integral of every texel. Tolerance 2e-3: the refinement resolves the lobe
// with >= 16 sub-samples per width (midpoint error ~ (1/16)^2 / 24 = 1.6e-4
// for a Gaussian lobe, GGX's heavier tails a few times that), the dense
// oracle at 32 per texel side likewise.
TEST(Integrate, ReferenceResolvesNarrowLobes) {
    const Image img = mustSynth(SynthKind::sunsky, synthDefaults(SynthKind::sunsky), Layout::latlong, 128);
    const PreparedProbe probe = mustPrepare(img, Layout::latlong);
    const dvec3 sunDir = glm::normalize(synthDefaults(SynthKind::sunsky).direction);
    // views that put the sky's horizon gradient and the sun into the lobe
    std::vector<Query> queries;
    for (double tilt : {0.3, 0.9}) {
        const dvec3 n = glm::normalize(dvec3(0.1, 1.0, 0.2));
        queries.push_back({n, viewAt(n, std::cos(tilt), 1.1)});
    }
    const Brdf b = ggx(0.1, {0.04, 0.5, 0.95});
    IntegrateOptions o = methodOptions(IntegrateMethod::reference);
    const IntegrateRun run = mustIntegrate(probe, b, o, queries);
    double worstMid = 0.0;
    for (size_t q = 0; q < queries.size(); ++q) {
        const Rgb dense = ownPiecewiseIntegral(img, Layout::latlong, b, queries[q].n, queries[q].v, 32);
        const Rgb mid = ownQuadrature(img, Layout::latlong, b, queries[q].n, queries[q].v);
        for (int c = 0; c < 3; ++c) {
            EXPECT_NEAR(run.results[q].value[c], dense[c], 2e-3 * dense[c]) << "query " << q << " channel " << c;
            worstMid = std::max(worstMid, std::abs(mid[c] - dense[c]) / dense[c]);
        }
    }
    (void)sunDir;
    std::cout << "ggx 0.1 on 128x64: plain midpoint off by " << worstMid * 100 << "% of the piecewise integral\n";
    EXPECT_GT(worstMid, 1e-2) << "the midpoint rule resolves this lobe: the test no longer shows the refinement's need";
}

// ================================================================ 2. closed forms
// Constant L = c (0.75, exact in float). Every MC method then integrates
// exactly c times the BRDF's cosine-weighted integral (no discretisation:
// every texel holds c), so the MC tolerance is 4 stderr with a 1e-6 floor for
// rounding. Closed forms:
//   lambert   Lo = rho c
//   phong, v = n (so r = n): Lo = rho c (e+2)/(2 pi) integral (n.l)^(e+1) dl = rho c
//   ggx       Lo = c (F0 A + B), A, B from ownDfg (whose error at 1024^2 is
//             <= 4e-5 absolute, measured against 2048^2) and checked against
//             dfgIntegrate(2^16 samples) here.
// Deterministic methods, each with its own budget:
//   reference   the midpoint rule on 128 x 64 latlong / 32^2 cube; the error
//               of my own identical quadrature, measured on these queries:
//               lambert 3.2e-4, phong-50 5.2e-3 (latlong; 8.6e-4 cube),
//               ggx 0.7 1.8e-3 (ggx 0.3 reached 8e-2: not tested here, the
//               lobe is ~2 texels wide). Tolerances ~2-3x those. (Measured
//               with the plain midpoint rule, before the reference refined
//               narrow lobes inside their texels; the refinement only
//               replaces midpoint terms by better texel integrals.)
//   sh          order 8: L00 = c sqrt(4 pi) exactly (the solid angles sum to
//               4 pi), but the texel-centre projection leaks into bands 1-8:
//               sum over l >= 1 of |L_lm Y_lm(n)| / c <= 4.4e-3 on the latlong
//               (measured with shProject). Lambert damps it (A_l, measured
//               error 9.5e-5): tolerance 1e-3; phong and ggx (zonal factors
//               <= 1) 5e-3, plus for ggx the DFG table (1.5e-3 c absolute,
//               test 7's budget).
//   prefiltered the split sum is exact for a constant probe: the filtered
//               cube is c to float rounding (1e-6, filter.h normalises by its
//               own weights), lambert pi c rho / pi; so 1e-5, plus the DFG
//               table's 1.5e-3 c for ggx.
// Samples: 256, except where the technique does not follow the lobe
// (uniform, cosine and env on phong 50 and ggx): those lobes cover ~1-2% of
// the hemisphere, so 256 samples put O(1) points in them, the estimate is
// far from Gaussian and its sample stderr is no 4-sigma bound (measured:
// 5-40 sigma low at ggx 0.3, n.v 0.25). 16384 samples put >= 100 in the lobe.
int closedFormSamples(IntegrateMethod m, const Brdf& b) {
    const bool followsLobe = b.kind == BrdfKind::lambert || m == IntegrateMethod::brdf || m == IntegrateMethod::mis;
    return followsLobe ? 256 : 16384;
}

// (Caught by this test at 8633b83: sh and prefiltered phong returned
// rho c (e+2)/(e+1); fixed by scaling P_e(r) by n.r alone.)
TEST(Integrate, ClosedFormsConstantProbe) {
    SynthParams p;
    p.value = {0.75, 0.75, 0.75};
    const double c = 0.75;
    const std::vector<dvec3> normals = {{0, 1, 0}, {0.3, 0.8, -0.5}, {-0.7, 0.1, 0.7}, {0.2, -0.9, 0.4}, {1, 0, 0}, {0, 0, -1}};
    // the GGX expectation from two independent integrals of the albedo
    const double kViews[] = {1.0, 0.6, 0.25}, kRough[] = {0.3, 0.7};
    Dfg albedo[3][2];
    for (int iv = 0; iv < 3; ++iv)
        for (int ir = 0; ir < 2; ++ir) {
            albedo[iv][ir] = ownDfg(kViews[iv], kRough[ir]);
            const Dfg sobol = dfgIntegrate(kViews[iv], kRough[ir], 1 << 16);
            EXPECT_NEAR(sobol.a, albedo[iv][ir].a, 2e-4) << "n.v " << kViews[iv] << " p " << kRough[ir];
            EXPECT_NEAR(sobol.b, albedo[iv][ir].b, 2e-4) << "n.v " << kViews[iv] << " p " << kRough[ir];
        }
    for (auto [layout, size] : std::vector<std::pair<Layout, int>>{{Layout::latlong, 128}, {Layout::vstrip, 32}}) {
        const Image img = mustSynth(SynthKind::constant, p, layout, size);
        const PreparedProbe probe = mustPrepare(img, layout);
        for (IntegrateMethod m : kAllIntegrateMethods) {
            const bool mc = isMonteCarlo(m);
            // lambert: any view
            {
                const Brdf b = lambert({0.8, 0.5, 0.25});
                std::vector<Query> qs;
                for (const dvec3& n : normals) qs.push_back({glm::normalize(n), viewAt(glm::normalize(n), 0.4)});
                const IntegrateRun run = mustIntegrate(probe, b, methodOptions(m), qs);
                const double disc = mc ? 1e-6 : m == IntegrateMethod::reference ? 1e-3 : m == IntegrateMethod::sh ? 1e-3 : 1e-5;
                for (size_t q = 0; q < run.results.size(); ++q)
                    expectNear(run.results[q], {0.8 * c, 0.5 * c, 0.25 * c}, mc, disc, 0.0, describe(m, b, layout, qs[q]));
            }
            // phong with v = n
            {
                const Brdf b = phong(50, {0.8, 0.5, 0.25});
                std::vector<Query> qs;
                for (const dvec3& n : normals) qs.push_back({glm::normalize(n), glm::normalize(n)});
                const IntegrateRun run = mustIntegrate(probe, b, methodOptions(m, closedFormSamples(m, b)), qs);
                const double disc = mc ? 1e-6 : m == IntegrateMethod::reference ? 1e-2 : m == IntegrateMethod::sh ? 5e-3 : 1e-5;
                for (size_t q = 0; q < run.results.size(); ++q)
                    expectNear(run.results[q], {0.8 * c, 0.5 * c, 0.25 * c}, mc, disc, 0.0, describe(m, b, layout, qs[q]));
            }
            // ggx
            for (int ir = 0; ir < 2; ++ir) {
                if (m == IntegrateMethod::reference && kRough[ir] < 0.5) continue;  // see the budget above
                const Brdf b = ggx(kRough[ir]);
                for (int iv = 0; iv < 3; ++iv) {
                    std::vector<Query> qs;
                    for (const dvec3& n : normals) qs.push_back({glm::normalize(n), viewAt(glm::normalize(n), kViews[iv])});
                    const IntegrateRun run = mustIntegrate(probe, b, methodOptions(m, closedFormSamples(m, b)), qs);
                    const Dfg d = albedo[iv][ir];
                    Rgb want;
                    for (int k = 0; k < 3; ++k) want[k] = c * (b.f0[k] * d.a + d.b);
                    const double disc = m == IntegrateMethod::reference ? 5e-3 : m == IntegrateMethod::sh ? 5e-3 : 1e-5;
                    // own albedo error 4e-5 (x 2.5); the DFG table's 1.5e-3 c for sh / prefiltered
                    const double abs = mc || m == IntegrateMethod::reference ? 1e-4 * c : 1.5e-3 * c;
                    for (size_t q = 0; q < run.results.size(); ++q)
                        expectNear(run.results[q], want, mc, mc ? 0.0 : disc, abs, describe(m, b, layout, qs[q]));
                }
            }
        }
    }
}

// Linear L = a + b.w (a = 1, b = (0.5, 0.3, 0.8) d per channel):
//   lambert      Lo = rho / pi (pi a + 2 pi / 3 b.n)
//   phong, v = n Lo = rho (a + (b.n) (e+2)/(e+3))   (b.w = (b.n)(n.w) + terms odd about n)
// Discretisation, measured with the oracle on these probes: the integral of
// the piecewise-constant probe (ownPiecewiseIntegral, 8 x 8 per texel) is off
// the closed form by <= 3.4e-4 (lambert) and 8.1e-4 (phong 50); the midpoint
// rule by 2.9e-4 and 5.1e-3. So: MC within max(4 stderr, 1e-3 | 2e-3),
// reference 1e-3 | 1e-2. sh (lambert only; a linear probe is bands 0 and 1):
// projection error measured 2.5e-4: 1e-3. prefiltered lambert on a 32^2
// irradiance cube read bilinearly: the texel holds the area average of the
// smooth E and the bilinear read adds its interpolation error; both are
// <= (1/24 + 1/8) h^2 max|E''| with h = 2/32 the face-plane texel size and
// |E''| <= 2 (2 pi / 3) |b| (second derivative of normalize(axis + x r + y d)
// in the face plane is <= ~1 per axis), i.e. 3.4e-3 of |b| = 0.8 against
// E >= pi (1 - 0.8 2/3): 2e-3 relative; plus the source discretisation
// (3e-4) and the fast filter's own error (filter.h: 2e-3 RMS on a real probe,
// less on a linear one). Tolerance 5e-3.
TEST(Integrate, ClosedFormsLinearProbe) {
    SynthParams p;
    p.value = {1, 1, 1};
    p.gradient = {0.5, 0.3, 0.8};
    p.direction = glm::normalize(dvec3(0.3, 0.8, -0.5));
    const Rgb rho{0.8, 0.5, 0.25};
    const double e = 50;
    const std::vector<dvec3> normals = {{0, 1, 0}, {0.3, 0.8, -0.5}, {-0.7, 0.1, 0.7}, {0.2, -0.9, 0.4}, {1, 0, 0}, {0, 0, -1}};
    for (auto [layout, size] : std::vector<std::pair<Layout, int>>{{Layout::latlong, 128}, {Layout::vstrip, 32}}) {
        const Image img = mustSynth(SynthKind::linear, p, layout, size);
        const PreparedProbe probe = mustPrepare(img, layout);
        // the MC budgets hold for the piecewise-constant probe itself
        for (const dvec3& n0 : normals) {
            const dvec3 n = glm::normalize(n0);
            const double bn = glm::dot(p.direction, n);
            const double lamb = rho[0] / kPi * (kPi + 2.0 * kPi / 3.0 * p.gradient[0] * bn);
            const double pho = rho[0] * (1.0 + p.gradient[0] * bn * (e + 2) / (e + 3));
            EXPECT_NEAR(ownPiecewiseIntegral(img, layout, lambert(rho), n, n, 8)[0], lamb, 0.5e-3 * lamb);
            EXPECT_NEAR(ownPiecewiseIntegral(img, layout, phong(e, rho), n, n, 8)[0], pho, 1e-3 * pho);
        }
        for (IntegrateMethod m : kAllIntegrateMethods) {
            const bool mc = isMonteCarlo(m);
            std::vector<Query> qs;
            for (const dvec3& n : normals) qs.push_back({glm::normalize(n), glm::normalize(n)});
            IntegrateOptions o = methodOptions(m);
            o.prefilteredSize = 32;
            const IntegrateRun run = mustIntegrate(probe, lambert(rho), o, qs);
            const double disc = mc ? 1e-3 : m == IntegrateMethod::prefiltered ? 5e-3 : 1e-3;
            for (size_t q = 0; q < run.results.size(); ++q) {
                const double bn = glm::dot(p.direction, qs[q].n);
                Rgb want;
                for (int k = 0; k < 3; ++k) want[k] = rho[k] / kPi * (kPi * p.value[k] + 2.0 * kPi / 3.0 * p.gradient[k] * bn);
                expectNear(run.results[q], want, mc, disc, 0.0, describe(m, lambert(rho), layout, qs[q]));
            }
            if (!mc && m != IntegrateMethod::reference) continue;  // sh / prefiltered phong: zonal approximations
            o.samples = closedFormSamples(m, phong(e, rho));
            const IntegrateRun prun = mustIntegrate(probe, phong(e, rho), o, qs);
            for (size_t q = 0; q < prun.results.size(); ++q) {
                const double bn = glm::dot(p.direction, qs[q].n);
                Rgb want;
                for (int k = 0; k < 3; ++k) want[k] = rho[k] * (p.value[k] + p.gradient[k] * bn * (e + 2) / (e + 3));
                expectNear(prun.results[q], want, mc, mc ? 2e-3 : 1e-2, 0.0, describe(m, phong(e, rho), layout, qs[q]));
            }
        }
    }
}

// Cap of half-angle t = 20 deg and radiance 5 around d, nothing elsewhere;
// normals within 65 deg of d keep it wholly above the horizon:
//   lambert Lo = rho 5 sin^2(t) (n.d).
// Discretisation measured with the oracle: piecewise-constant integral
// 3.9e-4, midpoint 1.9e-4 (the rim texels hold partial coverage). MC and
// reference 1e-3. prefiltered: E is linear in n here (the same bound as for
// the linear probe, |b| -> 5 sin^2 t against E >= 5 pi sin^2 t cos 65 deg:
// 3.4e-3 / 0.42 = 8e-3), tolerance 1e-2; the cube texels whose bilinear
// footprint reaches beyond 65 deg see the clipped (non-linear) irradiance, so
// normals stop at 55 deg (texels of 3.6 deg). sh is not exact on a cap (its
// truncated expansion rings): not tested here.
TEST(Integrate, ClosedFormsCapProbe) {
    SynthParams p;
    p.direction = glm::normalize(dvec3(0.3, 0.8, -0.5));
    p.halfAngleDeg = 20;
    p.radiance = {5, 5, 5};
    p.sky = {0, 0, 0};
    const double s2 = std::pow(std::sin(20 * kDeg), 2);
    const Rgb rho{0.8, 0.5, 0.25};
    const std::vector<dvec3> normals = fibonacciCone(p.direction, 55 * kDeg, 12);
    for (auto [layout, size] : std::vector<std::pair<Layout, int>>{{Layout::latlong, 128}, {Layout::vstrip, 32}}) {
        const Image img = mustSynth(SynthKind::cap, p, layout, size);
        const PreparedProbe probe = mustPrepare(img, layout);
        for (IntegrateMethod m : kAllIntegrateMethods) {
            if (m == IntegrateMethod::sh) continue;
            const bool mc = isMonteCarlo(m);
            std::vector<Query> qs;
            for (const dvec3& n : normals) qs.push_back({n, viewAt(n, 0.8)});
            IntegrateOptions o = methodOptions(m);
            o.prefilteredSize = 32;
            const IntegrateRun run = mustIntegrate(probe, lambert(rho), o, qs);
            for (size_t q = 0; q < run.results.size(); ++q) {
                const double nd = glm::dot(qs[q].n, p.direction);
                Rgb want;
                for (int k = 0; k < 3; ++k) want[k] = rho[k] * 5.0 * s2 * nd;
                expectNear(run.results[q], want, mc, m == IntegrateMethod::prefiltered ? 1e-2 : 1e-3, 0.0,
                           describe(m, lambert(rho), layout, qs[q]));
            }
        }
    }
}

// ================================================================ 3. unbiasedness
// Cap of 20 deg, radiance 5, over a sky of 0.1, latlong 512 x 256; 64
// normals within 65 deg of d (cap wholly above the horizon), views at random
// azimuths. Lambert rho = 1: Lo = 0.1 + 4.9 sin^2(t) (n.d). The probe's
// discretisation (piecewise-constant integral vs closed form, measured with
// the oracle: 2.1e-5 relative) is two orders below the 256-sample standard
// errors (> 5e-3 relative for every method), so the closed form is "exact".
// An honest 4-sigma interval covers >= 99.99% of Gaussian errors (and ~99.5%
// of Student-t with 7 degrees of freedom, the sobol replicate estimate):
// coverage must be >= 90%. The mean |error| / stderr of an honest estimator
// is ~0.8 (E|Z| for a normal Z); >= 0.3 rejects a stderr several times too
// large, which would pass the coverage test trivially.
// A 20-degree cap of 5 in a sky of 0.1 (the Monte Carlo tests' probe).
SynthParams capOnSky() {
    SynthParams p;
    p.direction = glm::normalize(dvec3(-0.4, 0.6, 0.7));
    p.halfAngleDeg = 20;
    p.radiance = {5, 5, 5};
    p.sky = {0.1, 0.1, 0.1};
    return p;
}

TEST(Integrate, MonteCarloUnbiasedWithHonestErrors) {
    const SynthParams p = capOnSky();
    const Image img = mustSynth(SynthKind::cap, p, Layout::latlong, 512);
    const PreparedProbe probe = mustPrepare(img, Layout::latlong);
    const double s2 = std::pow(std::sin(20 * kDeg), 2);
    std::vector<Query> qs;
    const std::vector<dvec3> normals = fibonacciCone(p.direction, 65 * kDeg, 64);
    for (size_t k = 0; k < normals.size(); ++k) qs.push_back({normals[k], viewAt(normals[k], 0.2 + 0.8 * ((k * 37) % 64) / 64.0, 0.7 * k)});
    // the claim that the closed form is the MC methods' target here
    for (size_t k = 0; k < normals.size(); k += 16) {
        const double want = 0.1 + 4.9 * s2 * glm::dot(normals[k], p.direction);
        EXPECT_NEAR(ownPiecewiseIntegral(img, Layout::latlong, lambert({1, 1, 1}), normals[k], normals[k], 4)[0], want, 1e-4 * want);
    }
    for (IntegrateMethod m : kAllIntegrateMethods) {
        if (!isMonteCarlo(m)) continue;
        for (SamplerKind s : {SamplerKind::random, SamplerKind::sobol}) {
            const IntegrateRun run = mustIntegrate(probe, lambert({1, 1, 1}), methodOptions(m, 256, s, 7), qs);
            int covered = 0, counted = 0;
            double ratioSum = 0.0, relErrSum = 0.0;
            for (size_t q = 0; q < run.results.size(); ++q) {
                const double want = 0.1 + 4.9 * s2 * glm::dot(qs[q].n, p.direction);
                const QueryResult& r = run.results[q];
                const double err = std::abs(r.value[0] - want);
                EXPECT_GT(r.stderror[0], 0.0) << integrateMethodName(m) << " " << samplerKindName(s) << " query " << q;
                if (!(r.stderror[0] > 0.0)) continue;
                ++counted;
                covered += err <= 4.0 * r.stderror[0];
                ratioSum += err / r.stderror[0];
                relErrSum += r.stderror[0] / want;
            }
            ASSERT_EQ(counted, 64);
            const double coverage = double(covered) / counted, meanRatio = ratioSum / counted;
            std::cout << "[ coverage ] " << integrateMethodName(m) << " " << samplerKindName(s) << ": 4-sigma coverage "
                      << coverage << ", mean |err|/stderr " << meanRatio << ", mean stderr/value " << relErrSum / counted << "\n";
            RecordProperty(std::string("coverage_") + integrateMethodName(m) + "_" + samplerKindName(s), std::to_string(coverage));
            EXPECT_GE(coverage, 0.9) << integrateMethodName(m) << " " << samplerKindName(s);
            EXPECT_GE(meanRatio, 0.3) << integrateMethodName(m) << " " << samplerKindName(s) << ": stderr too large";
        }
    }
}

// The MIS weights in closed form (Veach 1997, eqs. 9.4, 9.5), written out
// here, and the two heuristics giving different (both unbiased) estimates:
// swapping them is not invisible.
TEST(Integrate, MisHeuristicsAreVeachsFormulas) {
    const double pairs[][2] = {{1, 2}, {3, 1}, {0.25, 0.25}, {1e-3, 10}, {7, 0}};
    for (const auto& ab : pairs) {
        const double a = ab[0], b = ab[1];
        EXPECT_DOUBLE_EQ(misWeight(MisHeuristic::balance, a, b), a / (a + b));
        EXPECT_DOUBLE_EQ(misWeight(MisHeuristic::power, a, b), a * a / (a * a + b * b));
        for (MisHeuristic h : {MisHeuristic::balance, MisHeuristic::power})
            EXPECT_NEAR(misWeight(h, a, b) + misWeight(h, b, a), 1.0, 1e-15);
    }

    const SynthParams p = capOnSky();
    const Image img = mustSynth(SynthKind::cap, p, Layout::latlong, 256);
    const PreparedProbe probe = mustPrepare(img, Layout::latlong);
    const std::vector<dvec3> normals = fibonacciCone(p.direction, 65 * kDeg, 32);
    std::vector<Query> qs;
    for (size_t k = 0; k < normals.size(); ++k) qs.push_back({normals[k], viewAt(normals[k], 0.8, 0.7 * k)});
    IntegrateOptions balance = methodOptions(IntegrateMethod::mis, 256, SamplerKind::random, 7);
    balance.heuristic = MisHeuristic::balance;
    IntegrateOptions power = balance;
    power.heuristic = MisHeuristic::power;
    IntegrateOptions powerOtherSeed = power;
    powerOtherSeed.seed = 8;  // independent samples: the 5-sigma bound below assumes independent errors
    const IntegrateRun rb = mustIntegrate(probe, ggx(0.4), balance, qs), rp = mustIntegrate(probe, ggx(0.4), power, qs);
    const IntegrateRun rq = mustIntegrate(probe, ggx(0.4), powerOtherSeed, qs);
    int differ = 0;
    for (size_t q = 0; q < qs.size(); ++q) {
        // the same samples weighted by the other heuristic: another estimate
        differ += rb.results[q].value[0] != rp.results[q].value[0];
        // both unbiased: independent estimates within 5 standard errors of each other
        const double se = std::hypot(rb.results[q].stderror[0], rq.results[q].stderror[0]);
        EXPECT_LE(std::fabs(rb.results[q].value[0] - rq.results[q].value[0]), 5 * se) << "query " << q;
    }
    EXPECT_EQ(differ, static_cast<int>(qs.size()));
}

// ================================================================ 4. capIrradiance
// Against ownCapIrradiance (cap polar coordinates, inner azimuth integral in
// closed form, adaptive Simpson outside; it reproduces pi sin^2 t cos theta
// to 4e-16 where the cap is wholly above). Sweep of theta over [0, 180] deg
// plus points just inside, on and just outside both horizon tangencies
// (theta = 90 -+ t) and through the straddling band. Tolerance: 1e-6
// relative, plus an absolute 1e-9 of the cap's full irradiance pi sin^2 t
// (the 1e-9 absolute of the brief, scaled so that the 0.1-degree cap, whose
// irradiance is 1e-5, is held to the same standard as the others).
TEST(Integrate, CapIrradianceMatchesQuadrature) {
    for (double tDeg : {0.1, 5.0, 30.0, 80.0}) {
        const double t = tDeg * kDeg, full = kPi * std::sin(t) * std::sin(t);
        std::vector<double> thetas;
        for (int k = 0; k <= 24; ++k) thetas.push_back(7.5 * k * kDeg);
        for (double f : {-1.01, -1.0, -0.999, -0.9, -0.5, -0.1, 0.0, 0.1, 0.5, 0.9, 0.999, 1.0, 1.01})
            thetas.push_back(kPi / 2 + f * t);
        int straddling = 0;
        for (double th : thetas) {
            const double cosT = std::cos(th);
            const double want = ownCapIrradiance(cosT, t), got = capIrradiance(cosT, t);
            straddling += std::abs(th - kPi / 2) < t;
            EXPECT_NEAR(got, want, 1e-6 * std::abs(want) + 1e-9 * full)
                << "t " << tDeg << " deg, theta " << th / kDeg << " deg";
            if (std::abs(th - kPi / 2) > t + 1e-12) {
                EXPECT_NEAR(want, th < kPi / 2 ? full * cosT : 0.0, 1e-12 * full) << "oracle, theta " << th / kDeg;
            }
        }
        EXPECT_GE(straddling, 9);
    }
}

// ================================================================ 5. sun
// A 0.27-degree sun of 1e5 at elevation 37.3, azimuth 51.7 deg over a sky of
// 1, latlong 1024 x 512, twice: the cap kind (constant sky 1) and sunsky
// (sky 0.5 .. 1). The sun (1.7e-5 sr) is smaller than one texel (3.0e-5 sr
// there) and falls on 4 texels.
// The cap is checked against my own replay of the header's rule (texels with
// luminance > 100 x the solid-angle-weighted mean, one 8-connected cluster):
// texel count, solidAngle = sum Omega (1e-9), radiance = sum L Omega /
// solidAngle (1e-6), direction = the luminance-weighted mean (1e-4 rad: Y
// and Y Omega weights differ by 6e-6 rad here), energyFraction (1e-6).
// Against the true sun: direction within 0.2 deg (measured 0.023 deg);
// solid angle between the true one and the 4 texels: at this texel size the
// header's "sum of the texels' Omega" is ~7x the sun's 2 pi (1 - cos t), the
// 10% of the brief holds only for texels much smaller than the sun. Energy:
// cap radiance x solidAngle is the hot texels' energy, and with the rest of
// the probe (own sum) it is the probe's energy (1e-9); the sun's true energy
// 1e5 x 1.7441e-5 is in the cap to 1e-3 (synth's cap energies are within 1e-4,
// grazing texels below the threshold keep the rest).
// Then the headline: Lambert, 64 normals over the sphere, v = n, 256
// samples: mis (sun auto) <= 2% relative RMS against the reference, uniform
// >= 10x worse (it finds the sun with probability 3e-6 per sample), asserted
// for sobol points; for random points see below.
// The relative RMS error of the contract's mis done exactly (my own
// simulation, 4000 independent estimates): Lambert rho = 1 on a constant sky
// L = 1 with the sun removed (its cap is noise-free), 128 cosine samples
// (pdf cos / pi) and 128 env samples (env pdf proportional to L Omega: 1 / (4 pi)
// on a constant sky; half of them below the horizon), power heuristic.
double idealMisRms() {
    std::mt19937_64 rng(12345);
    std::uniform_real_distribution<double> u01(0.0, 1.0);
    const int n = 128, runs = 4000;
    const double pEnv = 1.0 / (4.0 * kPi);
    auto wPower = [](double a, double b) { return a * a / (a * a + b * b); };
    double sq = 0.0;
    for (int r = 0; r < runs; ++r) {
        double est = 0.0;
        for (int k = 0; k < n; ++k) {  // cosine: z = sqrt(1 - u) has density z / pi per solid angle
            const double z = std::sqrt(1.0 - u01(rng)), pCos = z / kPi;
            est += wPower(pCos, pEnv) * (z / kPi) / pCos / n;
        }
        for (int k = 0; k < n; ++k) {  // uniform on the sphere: z uniform in [-1, 1]
            const double z = 2.0 * u01(rng) - 1.0;
            if (z <= 0.0) continue;
            const double pCos = z / kPi;
            est += wPower(pEnv, pCos) * (z / kPi) / pEnv / n;
        }
        sq += (est - 1.0) * (est - 1.0);
    }
    return std::sqrt(sq / runs);
}

void checkSunProbe(SynthKind kind) {
    SynthParams p = synthDefaults(kind);
    const double el = 37.3 * kDeg, az = 51.7 * kDeg;
    p.direction = {std::cos(el) * std::sin(az), std::sin(el), std::cos(el) * std::cos(az)};
    p.halfAngleDeg = 0.135;
    p.radiance = {1e5, 1e5, 1e5};
    p.sky = {1, 1, 1};
    const Image img = mustSynth(kind, p, Layout::latlong, 1024);
    ASSERT_EQ(img.width, 1024);
    const LayoutMap map(Layout::latlong, img.width, img.height);
    // own replay of the detection
    double ySum = 0.0, srSum = 0.0;
    Rgb allEnergy{0, 0, 0};
    for (int j = 0; j < img.height; ++j)
        for (int i = 0; i < img.width; ++i) {
            const double rgb[3] = {img.at(i, j)[0], img.at(i, j)[1], img.at(i, j)[2]}, sr = map.texelSolidAngle(i, j);
            ySum += luminance(rgb) * sr;
            srSum += sr;
            for (int c = 0; c < 3; ++c) allEnergy[c] += rgb[c] * sr;
        }
    const double threshold = 100.0 * ySum / srSum;
    int hot = 0;
    double hotSr = 0.0, hotY = 0.0;
    Rgb hotEnergy{0, 0, 0};
    dvec3 hotDir{0, 0, 0};
    int iMin = img.width, iMax = -1, jMin = img.height, jMax = -1;
    for (int j = 0; j < img.height; ++j)
        for (int i = 0; i < img.width; ++i) {
            const double rgb[3] = {img.at(i, j)[0], img.at(i, j)[1], img.at(i, j)[2]}, sr = map.texelSolidAngle(i, j);
            if (luminance(rgb) <= threshold) continue;
            dvec3 w;
            ASSERT_TRUE(map.texelDirection(i, j, w));
            ++hot;
            hotSr += sr;
            hotY += luminance(rgb) * sr;
            hotDir += luminance(rgb) * sr * glm::normalize(w);
            for (int c = 0; c < 3; ++c) hotEnergy[c] += rgb[c] * sr;
            iMin = std::min(iMin, i), iMax = std::max(iMax, i), jMin = std::min(jMin, j), jMax = std::max(jMax, j);
        }
    ASSERT_EQ(hot, 4) << "the replay (own detection) should find the 2 x 2 texels of the sun";
    ASSERT_LE((iMax - iMin + 1) * (jMax - jMin + 1), 4) << "one compact cluster";
    const double sunSr = 2 * kPi * (1 - std::cos(0.135 * kDeg));

    const PreparedProbe probe = mustPrepare(img, Layout::latlong);
    const std::vector<SunCap>& suns = probe.suns();
    ASSERT_EQ(suns.size(), 1u);
    const SunCap& s = suns[0];
    EXPECT_EQ(s.texels, hot);
    EXPECT_NEAR(s.solidAngle, hotSr, 1e-9 * hotSr);
    EXPECT_GE(s.solidAngle, sunSr);
    EXPECT_LE(s.solidAngle, 4.0 * map.texelSolidAngle(0, jMin) * 1.01);
    EXPECT_NEAR(1.0 - std::cos(s.halfAngle), s.solidAngle / (2 * kPi), 1e-9 * s.solidAngle / (2 * kPi));
    const double dirErr = std::acos(std::min(1.0, glm::dot(glm::normalize(s.direction), p.direction)));
    EXPECT_LT(dirErr, 0.2 * kDeg) << "sun direction off by " << dirErr / kDeg << " deg";
    EXPECT_LT(std::acos(std::min(1.0, glm::dot(glm::normalize(s.direction), glm::normalize(hotDir)))), 1e-4);
    for (int c = 0; c < 3; ++c) {
        EXPECT_NEAR(s.radiance[c] * s.solidAngle, hotEnergy[c], 1e-6 * hotEnergy[c]) << "channel " << c;
        // energy kept: cap + what stays in the probe = the probe
        const double rest = allEnergy[c] - hotEnergy[c];
        EXPECT_NEAR(s.radiance[c] * s.solidAngle + rest, allEnergy[c], 1e-9 * allEnergy[c]);
        EXPECT_NEAR(s.radiance[c] * s.solidAngle, 1e5 * sunSr, 1e-3 * 1e5 * sunSr);
    }
    EXPECT_NEAR(s.energyFraction, hotY / ySum, 1e-6 * hotY / ySum);
    std::cout << "[ sun ] " << synthKindName(kind) << ": cap " << s.texels << " texels, " << s.solidAngle << " sr ("
              << s.solidAngle / sunSr << "x the sun's), direction off by " << dirErr / kDeg << " deg, energy fraction "
              << s.energyFraction << "\n";

    // Through the integrator, against the reference without sun handling
    // (the truth of the piecewise-constant probe).
    std::vector<Query> qs;
    for (const dvec3& n : fibonacciSphere(64)) qs.push_back({n, n});
    IntegrateOptions ro = methodOptions(IntegrateMethod::reference);
    ro.sun = SunMode::off;
    const IntegrateRun ref = mustIntegrate(probe, lambert({1, 1, 1}), ro, qs);
    // Energy kept, through the integrator: cosine sampling with the sun as a
    // cap (sun on; the reference ignores sun handling) against the reference
    // without it, where the cap is clear of the horizon (the 2 x 2 texels span
    // < 1 deg): the cap's closed form differs from its texels' sum by the
    // spread of their directions, 1 - |mean w| ~ (0.5 deg)^2 / 2 = 4e-5 of the
    // sun's part: within max(4 stderr, 1e-4). A sun counted twice or lost is
    // off by up to 50% (the sun is 12-18% of the probe's energy).
    IntegrateOptions co = methodOptions(IntegrateMethod::cosine, 256, SamplerKind::random, 5);
    co.sun = SunMode::on;
    const IntegrateRun cosSun = mustIntegrate(probe, lambert({1, 1, 1}), co, qs);
    EXPECT_EQ(cosSun.suns.size(), 1u);
    for (size_t q = 0; q < qs.size() && q < cosSun.results.size(); ++q) {
        if (std::abs(glm::dot(qs[q].n, p.direction)) > std::sin(2 * kDeg)) {
            const double want = ref.results[q].value[0];
            EXPECT_NEAR(cosSun.results[q].value[0], want, std::max(4.0 * cosSun.results[q].stderror[0], 1e-4 * want)) << "query " << q;
        }
    }
    auto rmsRel = [&](IntegrateMethod m, SamplerKind sampler) {
        IntegrateOptions o = methodOptions(m, 256, sampler, 3);
        const IntegrateRun run = mustIntegrate(probe, lambert({1, 1, 1}), o, qs);
        double sum = 0.0;
        for (size_t q = 0; q < qs.size() && q < run.results.size(); ++q) {
            const double rel = (run.results[q].value[0] - ref.results[q].value[0]) / ref.results[q].value[0];
            sum += rel * rel;
        }
        return std::sqrt(sum / qs.size());
    };
    for (SamplerKind sampler : {SamplerKind::sobol, SamplerKind::random}) {
        const double misRms = rmsRel(IntegrateMethod::mis, sampler), uniformRms = rmsRel(IntegrateMethod::uniform, sampler);
        const std::string tag = std::string(synthKindName(kind)) + "_" + samplerKindName(sampler);
        std::cout << "[ sun ] " << tag << ": lambert, 256 samples, 64 normals: relative RMS error mis (sun auto) "
                  << misRms << ", uniform " << uniformRms << " (" << uniformRms / misRms << "x)\n";
        ::testing::Test::RecordProperty("sun_mis_rms_" + tag, std::to_string(misRms));
        ::testing::Test::RecordProperty("sun_uniform_rms_" + tag, std::to_string(uniformRms));
        if (sampler == SamplerKind::sobol) {
            EXPECT_LE(misRms, 0.02) << tag;
            EXPECT_GE(uniformRms, 10.0 * misRms) << tag;
        } else if (kind == SynthKind::cap) {
            // Random points: the headline's 2% is out of reach of the
            // contract's estimator itself (see idealMisRms): 128 cosine +
            // 128 env samples under the power heuristic have an RMS error of
            // 2.26% on a constant sky even when done exactly. mis must be
            // within 25% of that ideal (the RMS over 64 queries is itself
            // uncertain by ~1 / sqrt(2 x 64) = 9%: 25% is ~2.7 of those), and
            // uniform still far worse (>= 5x).
            const double ideal = idealMisRms();
            std::cout << "[ sun ] ideal power-heuristic mis 128 + 128 on a constant sky: " << ideal << "\n";
            EXPECT_LE(misRms, 1.25 * ideal) << tag;
            EXPECT_GE(uniformRms, 5.0 * misRms) << tag;
        }
    }
}

TEST(Integrate, SunCapOnConstantSky) { checkSunProbe(SynthKind::cap); }

// The sky of sunsky varies (0.5 .. 1.25 with the horizon band), so the MC
// part has variance of its own: my own cosine-sampling estimator of this sky
// (sun removed, texel lookup, 48 normals) measures 1.5% relative RMS at 128
// samples and 1.1% at 256, so a mis that spends 128 samples on the BRDF can
// reach 2%.
TEST(Integrate, SunCapOnSunsky) { checkSunProbe(SynthKind::sunsky); }

// splitSun: the light carries exactly what the cap's texels held above the
// fill, so remainder + light is the probe per channel; the fill is the sky
// around the sun; a probe without a sun gives none.
void expectSplitKeepsEnergy(const Image& img, const std::string& what) {
    const PreparedProbe probe = mustPrepare(img, Layout::latlong);
    const std::optional<SunSplit> split = splitSun(probe);
    ASSERT_TRUE(split.has_value()) << what;
    const LayoutMap map(Layout::latlong, img.width, img.height);
    double before[3] = {0, 0, 0}, after[3] = {0, 0, 0};
    for (int j = 0; j < img.height; ++j)
        for (int i = 0; i < img.width; ++i) {
            const double sr = map.texelSolidAngle(i, j);
            for (int c = 0; c < 3; ++c) {
                before[c] += std::max(0.0f, img.at(i, j)[c]) * sr;
                after[c] += split->remainder.at(i, j)[c] * sr;
            }
        }
    for (int c = 0; c < 3; ++c) {
        EXPECT_NEAR(after[c] + split->irradiance[c], before[c], 2e-6 * before[c]) << what << " channel " << c;
        EXPECT_GT(split->irradiance[c], 0.0) << what;
    }
    // no texel of the remainder near the cap is as hot as a sun (SunOptions:
    // 100 x the mean luminance) any more
    const SunCap& cap = split->cap;
    double lumSr = 0, sr = 0;
    for (int j = 0; j < img.height; ++j)
        for (int i = 0; i < img.width; ++i) {
            const float* q = img.at(i, j);
            lumSr += (0.2126 * q[0] + 0.7152 * q[1] + 0.0722 * q[2]) * map.texelSolidAngle(i, j);
            sr += map.texelSolidAngle(i, j);
        }
    int near = 0;
    for (int j = 0; j < img.height; ++j)
        for (int i = 0; i < img.width; ++i) {
            dvec3 w;
            if (!map.texelDirection(i, j, w) || glm::dot(w, cap.direction) < std::cos(2 * cap.halfAngle)) continue;
            const float* q = split->remainder.at(i, j);
            EXPECT_LE(0.2126 * q[0] + 0.7152 * q[1] + 0.0722 * q[2], 100.0 * lumSr / sr) << what << " " << i << "," << j;
            ++near;
        }
    EXPECT_GT(near, 0) << what;
}

TEST(SplitSun, KeepsTheEnergyOnSunsky) {
    SynthParams p = synthDefaults(SynthKind::sunsky);
    auto img = synthesize(SynthKind::sunsky, p, Layout::latlong, 512);
    ASSERT_TRUE(img) << img.error().message;
    expectSplitKeepsEnergy(img.value(), "sunsky");
    const std::optional<SunSplit> split = splitSun(mustPrepare(img.value(), Layout::latlong));
    // the sun's energy: radiance x the disc's solid angle, less the sky the fill puts back
    const double disc = 2 * kPi * (1 - std::cos(p.halfAngleDeg * kDeg));
    EXPECT_NEAR(split->irradiance[0], p.radiance[0] * disc, 0.02 * p.radiance[0] * disc);
    // the fill is the sky next to the sun (synthRadiance a degree away)
    const dvec3 beside = glm::normalize(glm::normalize(p.direction) + dvec3(0, 0.02, 0));
    const Rgb sky = synthRadiance(SynthKind::sunsky, p, beside);
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(split->fill[c], sky[c], 0.05 * sky[c]);
    const double dirErr = std::acos(std::min(1.0, glm::dot(split->cap.direction, glm::normalize(p.direction))));
    EXPECT_LT(dirErr, 0.5 * kDeg);
}

TEST(SplitSun, KeepsTheEnergyOfRealProbes) {
    for (const char* name : {"sunrise", "sunset", "city"}) {
        const std::string path = test::probePath(name);
        if (path.empty()) GTEST_SKIP() << "probe " << name << " not installed (scripts/setup.sh installs blender-data)";
        auto img = readProbe(path, Layout::latlong);
        ASSERT_TRUE(img) << img.error().message;
        expectSplitKeepsEnergy(img->image, name);
    }
}

TEST(SplitSun, NoneWithoutASun) {
    const Image flat = test::pointSampled(Layout::latlong, 64, 32, [](const dvec3& w, double* v) {
        v[0] = v[1] = v[2] = 1.0 + 0.5 * w.y;
    });
    EXPECT_FALSE(splitSun(mustPrepare(flat, Layout::latlong)).has_value());
}

// ================================================================ 6. extreme inputs
bool allFinite(const Rgb& v) { return std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]); }

// Finite, non-negative results for every method on small, odd probes and
// stiff BRDFs, with grazing views; non-finite texels count as 0 everywhere
// (the same result as the probe with them set to 0: 1e-9 relative, the
// two runs see the same numbers); views at or below the horizon fail with
// the query's index.
// (Caught by this test at 8633b83: sh rang below 0 under near-mirror zonal
// lobes, down to -2.76; sh now clamps its reconstruction at 0.)
TEST(Integrate, ExtremeInputsStayFinite) {
    SynthParams sp = synthDefaults(SynthKind::sunsky);
    struct P {
        Image img;
        Layout layout;
        const char* name;
        bool nonNegative;
    };
    std::vector<P> probes;
    probes.push_back({mustSynth(SynthKind::sunsky, sp, Layout::latlong, 64), Layout::latlong, "sunsky 64x32", true});
    probes.push_back({mustSynth(SynthKind::sunsky, sp, Layout::vstrip, 1), Layout::vstrip, "sunsky cube 1x6", true});
    probes.push_back({mustSynth(SynthKind::sunsky, sp, Layout::latlong, 2), Layout::latlong, "sunsky 2x1", true});
    ASSERT_EQ(probes[1].img.width, 1);
    ASSERT_EQ(probes[1].img.height, 6);
    ASSERT_EQ(probes[2].img.width, 2);
    ASSERT_EQ(probes[2].img.height, 1);
    SynthParams cp;
    cp.value = {1, 1, 1};
    Image bad = mustSynth(SynthKind::constant, cp, Layout::latlong, 32);
    Image sanitized = bad;
    const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
    const int spots[][3] = {{3, 2, 0}, {10, 7, 1}, {20, 12, 2}, {5, 9, 0}, {30, 4, 1}};
    const float values[] = {nan, inf, -inf, -0.5f, -3.0f};
    // a texel with a non-finite channel counts as 0 in all three channels
    for (int k = 0; k < 5; ++k) {
        bad.at(spots[k][0], spots[k][1])[spots[k][2]] = values[k];
        float* z = sanitized.at(spots[k][0], spots[k][1]);
        if (std::isfinite(values[k]))
            z[spots[k][2]] = values[k];
        else
            z[0] = z[1] = z[2] = 0.0f;
    }
    bad.at(7, 8)[0] = bad.at(7, 8)[1] = bad.at(7, 8)[2] = nan;  // a whole NaN texel
    sanitized.at(7, 8)[0] = sanitized.at(7, 8)[1] = sanitized.at(7, 8)[2] = 0.0f;
    probes.push_back({bad, Layout::latlong, "constant with NaN, Inf, negative", false});

    const std::vector<Brdf> brdfs = {lambert(), phong(50), phong(1e4), ggx(1e-3), ggx(0.0), ggx(1.0)};
    std::vector<Query> qs;
    for (const dvec3& n : {dvec3(0, 1, 0), glm::normalize(dvec3(0.6, -0.8, 0.1)), dvec3(0, 0, -1)})
        for (double cosNV : {1.0, 0.5, 1e-3}) qs.push_back({n, viewAt(n, cosNV)});
    for (const P& pr : probes) {
        const PreparedProbe probe = mustPrepare(pr.img, pr.layout);
        for (IntegrateMethod m : kAllIntegrateMethods)
            for (const Brdf& b : brdfs)
                for (int samples : {1, 3, 64})
                    for (SamplerKind s : {SamplerKind::random, SamplerKind::sobol}) {
                        if (!isMonteCarlo(m) && (samples != 64 || s != SamplerKind::random)) continue;
                        const IntegrateRun run = mustIntegrate(probe, b, methodOptions(m, samples, s), qs);
                        for (size_t q = 0; q < run.results.size(); ++q) {
                            const QueryResult& r = run.results[q];
                            const std::string what = std::string(pr.name) + " " + describe(m, b, pr.layout, qs[q]) +
                                                     " samples " + std::to_string(samples) + " " + samplerKindName(s);
                            EXPECT_TRUE(allFinite(r.value)) << what;
                            for (int c = 0; c < 3; ++c) {
                                // NaN (unknown) only with too few samples for an estimate (integrate.h)
                                EXPECT_TRUE(r.stderror[c] >= 0.0 || (std::isnan(r.stderror[c]) && samples < 4))
                                    << what << ": stderr " << r.stderror[c];
                                if (pr.nonNegative) {
                                    EXPECT_GE(r.value[c], 0.0) << what;
                                }
                            }
                        }
                    }
    }
    // non-finite texels as zeros, every method
    const PreparedProbe badProbe = mustPrepare(bad, Layout::latlong), zeroProbe = mustPrepare(sanitized, Layout::latlong);
    for (IntegrateMethod m : kAllIntegrateMethods)
        for (const Brdf& b : {lambert(), ggx(0.5)}) {
            const IntegrateRun x = mustIntegrate(badProbe, b, methodOptions(m, 64), qs);
            const IntegrateRun y = mustIntegrate(zeroProbe, b, methodOptions(m, 64), qs);
            for (size_t q = 0; q < std::min(x.results.size(), y.results.size()); ++q)
                for (int c = 0; c < 3; ++c)
                    EXPECT_NEAR(x.results[q].value[c], y.results[q].value[c], 1e-9 * std::abs(y.results[q].value[c]) + 1e-12)
                        << "non-finite texels must count as 0: " << describe(m, b, Layout::latlong, qs[q]) << " channel " << c;
        }
    // views at or below the horizon
    const PreparedProbe probe = mustPrepare(probes[0].img, Layout::latlong);
    const dvec3 n{0, 1, 0};
    for (IntegrateMethod m : kAllIntegrateMethods) {
        const std::vector<Query> below = {{n, n}, {n, viewAt(n, 0.5)}, {n, viewAt(n, -0.3)}};
        auto r = integrate(probe, ggx(0.3), methodOptions(m, 16), below);
        ASSERT_FALSE(r.ok()) << integrateMethodName(m);
        EXPECT_NE(r.error().message.find("query 2"), std::string::npos) << r.error().message;
        const std::vector<Query> grazing = {{n, dvec3(1, 0, 0)}, {n, n}};
        auto g = integrate(probe, lambert(), methodOptions(m, 16), grazing);
        ASSERT_FALSE(g.ok()) << integrateMethodName(m) << ": n.v = 0";
        EXPECT_NE(g.error().message.find("query 0"), std::string::npos) << g.error().message;
    }
}

// ================================================================ 7. DFG
// dfgLookup (a 64 x 64 bilinear table) against dfgIntegrate with 2^16
// samples and against ownDfg (error <= 4e-5) at points off any regular grid:
// 1e-3 absolute. What a table of that size allows, measured: a 64 x 64
// bilinear table of ownDfg itself (nodes at i/63 or at (i + 0.5)/64) errs by
// <= 6.6e-4 at these points (n.v = 0.052), <= 3.3e-4 from n.v = 0.1 on.
// (Caught by this test at 8633b83: the 32x32 table was off by up to 4e-3;
// the 64x64 table meets 1e-3.) dfgIntegrate against ownDfg: 2e-4 (Owen-scrambled Sobol on
// a bounded 2-D integrand with kinks at 2^16 points: ~N^-1, plus the own
// quadrature's 4e-5). Energy: with F0 = 1 the albedo is A + B <= 1 (every VNDF
// sample weighs G2 / G1 <= 1). Roughness 0 at n.v = 1 is a mirror: A + B = 1, B = 0.
TEST(Integrate, DfgTableAndIntegral) {
    for (double nv : {0.052, 0.113, 0.287, 0.5013, 0.733, 0.951})
        for (double r : {0.071, 0.263, 0.517, 0.809, 0.983}) {
            const Dfg own = ownDfg(nv, r), mc = dfgIntegrate(nv, r, 1 << 16), tab = dfgLookup(nv, r);
            EXPECT_NEAR(mc.a, own.a, 2e-4) << "dfgIntegrate n.v " << nv << " p " << r;
            EXPECT_NEAR(mc.b, own.b, 2e-4) << "dfgIntegrate n.v " << nv << " p " << r;
            EXPECT_NEAR(tab.a, mc.a, 1e-3) << "dfgLookup n.v " << nv << " p " << r;
            EXPECT_NEAR(tab.b, mc.b, 1e-3) << "dfgLookup n.v " << nv << " p " << r;
            EXPECT_NEAR(tab.a, own.a, 1e-3) << "dfgLookup vs own n.v " << nv << " p " << r;
            EXPECT_NEAR(tab.b, own.b, 1e-3) << "dfgLookup vs own n.v " << nv << " p " << r;
        }
    for (int i = 0; i <= 20; ++i)
        for (int k = 0; k <= 20; ++k) {
            const double nv = std::max(1e-3, i / 20.0), r = k / 20.0;
            const Dfg tab = dfgLookup(nv, r), mc = dfgIntegrate(nv, r, 1024);
            for (const Dfg& d : {tab, mc}) {
                EXPECT_GE(d.a, -1e-9) << nv << " " << r;
                EXPECT_GE(d.b, -1e-9) << nv << " " << r;
                EXPECT_LE(d.a + d.b, 1.0 + 1e-6) << "albedo above 1 at n.v " << nv << " p " << r;
            }
        }
    const Dfg mirror = dfgIntegrate(1.0, 0.0, 1024);
    EXPECT_NEAR(mirror.a + mirror.b, 1.0, 1e-6);
    EXPECT_NEAR(mirror.b, 0.0, 1e-6);
    const Dfg mirrorTab = dfgLookup(1.0, 0.0);
    EXPECT_NEAR(mirrorTab.a + mirrorTab.b, 1.0, 1e-3);
    // towards the limit: the own albedo is 1 - 5e-6 at p = 0.05
    for (double r : {0.05, 0.02, 0.01}) {
        EXPECT_GE(dfgLookup(1.0, r).a + dfgLookup(1.0, r).b, 1.0 - 1e-3) << r;
        EXPECT_GE(dfgIntegrate(1.0, r, 4096).a + dfgIntegrate(1.0, r, 4096).b, 1.0 - 1e-4) << r;
    }
}

// ================================================================ 8. determinism
// Same seed, same bits; another seed, other numbers (MC); and the same bits
// whatever the thread count, every method (each run on a fresh
// PreparedProbe so that the tables are built with that thread count too).
TEST(Integrate, DeterministicAndThreadIndependent) {
    const Image img = mustSynth(SynthKind::sunsky, synthDefaults(SynthKind::sunsky), Layout::latlong, 64);
    std::vector<Query> qs;
    for (const dvec3& n : fibonacciSphere(16)) qs.push_back({n, viewAt(n, 0.6, n.x * 5)});
    auto runWith = [&](IntegrateMethod m, SamplerKind s, std::uint64_t seed, int threads, const Brdf& b) {
        const PreparedProbe probe = mustPrepare(img, Layout::latlong);
        IntegrateOptions o = methodOptions(m, 64, s, seed);
        o.exec.threads = threads;
        return mustIntegrate(probe, b, o, qs);
    };
    for (IntegrateMethod m : kAllIntegrateMethods)
        for (SamplerKind s : {SamplerKind::random, SamplerKind::sobol})
            for (const Brdf& b : {lambert(), ggx(0.4)}) {
                if (!isMonteCarlo(m) && s == SamplerKind::sobol) continue;
                const std::string what = std::string(integrateMethodName(m)) + " " + samplerKindName(s) + " " + brdfDescription(b);
                const IntegrateRun a = runWith(m, s, 11, 1, b), a2 = runWith(m, s, 11, 1, b), t2 = runWith(m, s, 11, 2, b);
                ASSERT_EQ(a.results.size(), qs.size());
                ASSERT_EQ(t2.results.size(), qs.size());
                ASSERT_EQ(a2.results.size(), qs.size());
                for (size_t q = 0; q < qs.size(); ++q)
                    for (int c = 0; c < 3; ++c) {
                        EXPECT_EQ(a.results[q].value[c], a2.results[q].value[c]) << what << " same seed, query " << q;
                        EXPECT_EQ(a.results[q].value[c], t2.results[q].value[c]) << what << " threads 1 vs 2, query " << q;
                        EXPECT_EQ(a.results[q].stderror[c], t2.results[q].stderror[c]) << what << " threads 1 vs 2, query " << q;
                    }
                if (!isMonteCarlo(m)) continue;
                const IntegrateRun other = runWith(m, s, 12, 2, b);
                ASSERT_EQ(other.results.size(), qs.size());
                int differ = 0;
                for (size_t q = 0; q < qs.size(); ++q) differ += other.results[q].value[0] != a.results[q].value[0];
                EXPECT_GE(differ, int(qs.size()) / 2) << what << ": seeds 11 and 12 give the same estimates";
            }
}

// Eval/pdf consistency: for each BRDF sampler the weight f cos / pdf of a
// drawn direction equals its closed form: cosine sampling of Lambert gives
// rho; the Phong lobe around r gives rho (e+2)/(e+1) max(0, n.l); GGX visible
// normals give F G2(v, l) / G1(v) (Heitz 2018, eq. 19). brdfEvalCos and the
// sampling densities are written independently, so any mismatch in a D, G or
// Jacobian factor shows here (1e-9 relative: the same double arithmetic).
TEST(Integrate, SampleWeightsEqualClosedForms) {
    const dvec3 n = glm::normalize(dvec3(0.2, 1.0, -0.3));
    const Frame fr = Frame::fromNormal(n);
    const std::vector<dvec2> pts = generatePoints2D(SamplerKind::random, 7, 0, 512);
    for (double tilt : {0.0, 0.7, 1.45, 1.5698}) {
        const dvec3 v = fr.toWorld({std::sin(tilt), 0.0, std::cos(tilt)});
        const dvec3 vl = fr.toLocal(v);
        Brdf lam;
        lam.albedo = {0.5, 0.7, 0.9};
        Brdf ph;
        ph.kind = BrdfKind::phong;
        ph.exponent = 37.0;
        ph.albedo = {0.8, 0.8, 0.8};
        const dvec3 r = glm::normalize(2.0 * glm::dot(n, v) * n - v);
        const Frame rf = Frame::fromNormal(r);
        for (const dvec2& u : pts) {
            const dvec3 lc = fr.toWorld(sampleCosineHemisphere(u));
            const double pc = cosineHemispherePdf(fr.toLocal(lc));
            if (pc > 1e-12) {
                const Rgb f = brdfEvalCos(lam, n, v, lc);
                for (int c = 0; c < 3; ++c) EXPECT_NEAR(f[c] / pc, lam.albedo[c], 1e-9 * lam.albedo[c]);
            }
            const dvec3 lp = rf.toWorld(samplePhongLobe(u, ph.exponent));
            const double pp = phongLobePdf(rf.toLocal(lp), ph.exponent);
            if (pp > 1e-12) {
                const double want = 0.8 * (ph.exponent + 2.0) / (ph.exponent + 1.0) * std::max(0.0, glm::dot(n, lp));
                EXPECT_NEAR(brdfEvalCos(ph, n, v, lp)[0] / pp, want, 1e-9 * std::max(want, 1e-12));
            }
        }
        for (double p : {1e-3, 0.1, 0.3, 0.7, 1.0}) {
            Brdf g;
            g.kind = BrdfKind::ggx;
            g.roughness = p;
            g.f0 = {0.04, 0.5, 1.0};
            const double a = g.alpha();
            for (const dvec2& u : pts) {
                const dvec3 h = sampleGgxVndf(vl, u, a);
                const double vh = glm::dot(vl, h);
                const dvec3 ll = 2.0 * vh * h - vl;
                if (ll.z <= 1e-9 || vh <= 0.0) continue;
                const double pdf = ggxVndfPdf(vl, ll, a);
                ASSERT_GT(pdf, 0.0);
                const Rgb f = brdfEvalCos(g, n, v, fr.toWorld(ll));
                const double w = ggxG2(vl, ll, a) / ggxG1(vl, a);
                // brdfEvalCos rebuilds h from v + l, two unit vectors that
                // nearly cancel at grazing (|v + l| = 2 v.h ~ 2 n.v): h's
                // components carry ~eps / n.v absolute error, i.e. eps /
                // (n.v alpha) relative to the lobe width, and D (fourth power
                // of the angle scale) 4x that. Measured 2e-7 at n.v = 1e-3,
                // alpha = 1e-6 (bound 4.4e-7); elsewhere ~1e-12.
                const double tol = 1e-9 + 4.0 * 2.3e-16 / (vl.z * a);
                for (int c = 0; c < 3; ++c) {
                    const double F = g.f0[c] + (1.0 - g.f0[c]) * std::pow(1.0 - std::min(1.0, vh), 5.0);
                    EXPECT_NEAR(f[c] / pdf, F * w, tol * F * w + 1e-12) << "p " << p << " tilt " << tilt;
                }
            }
        }
    }
}

}  // namespace
}  // namespace ibl

namespace ibl {
namespace {

// A visibility of 1/2 in every direction halves Lo with every Monte Carlo
// method, MIS included (its weight must multiply the visibility, not
// replace it): the same sample points with and without it, so exactly half
// to rounding. A visibility with sun handling on is refused.
TEST(Integrate, VisibilityScalesTheIntegrand) {
    auto img = synthesize(SynthKind::chrome, synthDefaults(SynthKind::chrome), Layout::latlong, 64);
    ASSERT_TRUE(img.ok());
    auto probe = PreparedProbe::create(img.value(), Layout::latlong);
    ASSERT_TRUE(probe.ok());
    const std::vector<Query> q{Query{{0, 1, 0}, glm::normalize(dvec3(0.3, 1, 0))}};
    Brdf ggx;
    ggx.kind = BrdfKind::ggx;
    for (const Brdf& brdf : {Brdf{}, ggx})
        for (IntegrateMethod m : {IntegrateMethod::cosine, IntegrateMethod::env, IntegrateMethod::mis}) {
            IntegrateOptions o;
            o.method = m;
            o.sun = SunMode::off;
            o.samples = 256;
            auto open = integrate(probe.value(), brdf, o, q);
            o.visibility = [](std::size_t, const dvec3&) { return 0.5; };
            auto half = integrate(probe.value(), brdf, o, q);
            ASSERT_TRUE(open.ok() && half.ok());
            for (int c = 0; c < 3; ++c)
                EXPECT_NEAR(half.value().results[0].value[c], 0.5 * open.value().results[0].value[c],
                            1e-12 * open.value().results[0].value[c])
                    << brdfKindName(brdf.kind) << " " << integrateMethodName(m);
        }
    IntegrateOptions on;
    on.sun = SunMode::on;
    on.visibility = [](std::size_t, const dvec3&) { return 1.0; };
    EXPECT_FALSE(integrate(probe.value(), Brdf{}, on, q).ok());
}

}  // namespace
}  // namespace ibl
