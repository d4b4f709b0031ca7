// Shared helpers for the unit tests: the real probes of probes/manifest.json,
// analytic images built directly (not through the code under test), exact
// integrals and the quadrature oracles (Legendre polynomials, Gauss-Legendre).
#pragma once
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <numbers>
#include <random>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "ibl/image.h"
#include "ibl/layout.h"

#ifndef IBL_PROBE_MANIFEST  // tests/CMakeLists.txt defines it
#define IBL_PROBE_MANIFEST "probes/manifest.json"
#endif

namespace ibl::test {

inline constexpr double kPi = std::numbers::pi;

// ---------------------------------------------------------------- real probes

struct ManifestProbe {
    std::string name, path;
};

// The "real" probes of probes/manifest.json, in its order (empty when the
// manifest cannot be read).
inline const std::vector<ManifestProbe>& manifestProbes() {
    static const std::vector<ManifestProbe> probes = [] {
        std::vector<ManifestProbe> out;
        std::ifstream in(IBL_PROBE_MANIFEST);
        if (!in) return out;
        const nlohmann::json doc = nlohmann::json::parse(in, nullptr, false);
        if (doc.is_discarded() || !doc.contains("real")) return out;
        for (const auto& p : doc["real"]) out.push_back({p.value("name", ""), p.value("path", "")});
        return out;
    }();
    return probes;
}

inline void skipMissingProbe(const std::string& path) {
    GTEST_SKIP() << path << " is missing (`make setup` installs it: blender-data, probes/manifest.json)";
}

// The path of the real probe `name` ("forest", "sunrise", ...) from
// probes/manifest.json. One policy for a missing file, in every test: the
// test is skipped (GTEST_SKIP, naming the file and `make setup`) and "" is
// returned, so the caller ends the test:
//     const std::string forest = test::probePath("forest");
//     if (forest.empty()) return;
// (after a helper that calls it: `if (IsSkipped()) return;`). A name the
// manifest does not list is a test failure, also returning "".
inline std::string probePath(std::string_view name) {
    for (const ManifestProbe& p : manifestProbes())
        if (p.name == name) {
            if (std::filesystem::exists(p.path)) return p.path;
            skipMissingProbe(p.path);
            return {};
        }
    ADD_FAILURE() << "probe '" << name << "' is not listed in " << IBL_PROBE_MANIFEST;
    return {};
}

// ---------------------------------------------------------------- quadrature oracles

// The Legendre polynomial P_l(t) by the three-term recurrence
// (k + 1) P_{k+1} = (2k + 1) t P_k - k P_{k-1}.
inline double legendreP(int l, double t) {
    double p0 = 1.0, p1 = t;
    if (l == 0) return 1.0;
    for (int k = 1; k < l; ++k) {
        double p2 = ((2.0 * k + 1.0) * t * p1 - k * p0) / (k + 1.0);
        p0 = p1;
        p1 = p2;
    }
    return p1;
}

// n-point Gauss-Legendre nodes and weights on [-1, 1] (Newton on P_n, with
// P_n' = n (t P_n - P_{n-1}) / (t^2 - 1); weights 2 / ((1 - t^2) P_n'^2)).
inline void gaussLegendre(int n, std::vector<double>& x, std::vector<double>& wt) {
    x.assign(n, 0.0);
    wt.assign(n, 0.0);
    for (int i = 0; i < n; ++i) {
        double t = std::cos(kPi * (i + 0.75) / (n + 0.5)), dp = 1.0;
        for (int it = 0; it < 100; ++it) {
            double p0 = 1.0, p1 = t;
            for (int k = 2; k <= n; ++k) {
                double p2 = ((2.0 * k - 1.0) * t * p1 - (k - 1.0) * p0) / k;
                p0 = p1;
                p1 = p2;
            }
            dp = n * (t * p1 - p0) / (t * t - 1.0);
            double dt = p1 / dp;
            t -= dt;
            if (std::fabs(dt) < 1e-16) break;
        }
        x[i] = t;
        wt[i] = 2.0 / ((1.0 - t * t) * dp * dp);
    }
}

// ---------------------------------------------------------------- analytic images

using RadianceFn = std::function<void(const dvec3&, double*)>;

// Point-sampled image of an analytic radiance (texel centres), alpha 1 where
// the texel holds data, for layouts with empty texels.
inline Image pointSampled(Layout l, int W, int H, const RadianceFn& f) {
    LayoutMap m(l, W, H);
    Image img(W, H, hasEmptyTexels(l) ? 4 : 3);
    for (int j = 0; j < H; ++j)
        for (int i = 0; i < W; ++i) {
            dvec3 w;
            float* p = img.at(i, j);
            if (!m.texelDirection(i, j, w)) continue;
            double v[3];
            f(w, v);
            for (int c = 0; c < 3; ++c) p[c] = static_cast<float>(v[c]);
            if (img.channels == 4) p[3] = 1.0f;
        }
    return img;
}

// Integral of L over the sphere (channel c) with exact texel solid angles.
inline double energy(const Image& img, Layout l, int c = 0) {
    LayoutMap m(l, img.width, img.height);
    double sum = 0.0;
    for (int j = 0; j < img.height; ++j)
        for (int i = 0; i < img.width; ++i) {
            double sr = m.texelSolidAngle(i, j);
            if (sr > 0) sum += sr * img.at(i, j)[c];
        }
    return sum;
}

// Average of f over texel (i, j) by an n x n midpoint rule weighted by the
// layout's Jacobian (independent of the converter's own sampling).
inline double texelAverage(const LayoutMap& m, int i, int j, int n, const std::function<double(const dvec3&)>& f) {
    double num = 0, den = 0;
    // texels across a disc rim: a much finer grid (directions change fast there)
    for (int k = 0; k < 4; ++k) {
        dvec3 w;
        if (!m.toDirection((i + (k & 1) * 0.999999) / m.width(), (j + (k >> 1) * 0.999999) / m.height(), w) &&
            m.texelSolidAngle(i, j) > 0) {
            // ~1000 reference points on the in-disc part
            double full = m.jacobian(texelCentre(i, m.width()), texelCentre(j, m.height()));
            full = full > 0 ? full / (double(m.width()) * m.height()) : m.texelSolidAngle(i, j);
            double frac = std::clamp(m.texelSolidAngle(i, j) / full, 1e-6, 1.0);
            n = std::max(n, std::min(256, int(32 / std::sqrt(frac))));
            break;
        }
    }
    for (int b = 0; b < n; ++b)
        for (int a = 0; a < n; ++a) {
            double u = (i + (a + 0.5) / n) / m.width(), v = (j + (b + 0.5) / n) / m.height();
            dvec3 w;
            if (!m.toDirection(u, v, w)) continue;
            double jw = m.jacobian(u, v);
            num += jw * f(w);
            den += jw;
        }
    return den > 0 ? num / den : 0.0;
}

// ---------------------------------------------------------------- chi-square
// Regularised upper incomplete gamma Q(a, x): series for x < a + 1, else the
// continued fraction (modified Lentz).
inline double gammaQ(double a, double x) {
    if (!(x > 0)) return 1.0;
    const double logPrefix = -x + a * std::log(x) - std::lgamma(a);
    if (x < a + 1.0) {
        double ap = a, term = 1.0 / a, sum = term;
        for (int n = 0; n < 100000 && std::fabs(term) > std::fabs(sum) * 1e-16; ++n) {
            ap += 1.0;
            term *= x / ap;
            sum += term;
        }
        return std::max(0.0, 1.0 - sum * std::exp(logPrefix));
    }
    const double tiny = 1e-300;
    double b = x + 1.0 - a, c = 1.0 / tiny, d = 1.0 / b, h = d;
    for (int i = 1; i < 100000; ++i) {
        const double an = -i * (i - a);
        b += 2.0;
        d = an * d + b;
        if (std::fabs(d) < tiny) d = tiny;
        c = b + an / c;
        if (std::fabs(c) < tiny) c = tiny;
        d = 1.0 / d;
        const double delta = d * c;
        h *= delta;
        if (std::fabs(delta - 1.0) < 1e-16) break;
    }
    return std::exp(logPrefix) * h;
}

struct ChiSquare {
    double stat = 0.0;
    int dof = 0;
    double p = 0.0;
    double forbidden = 0.0;  // samples in cells of zero expectation
    std::string worst;       // cells off by more than 4 sigma
};

// Pearson's statistic of observed against expected counts: cells expected
// under 5 pooled (into the smallest cell when the pool stays under 5).
inline ChiSquare chiSquare(const std::vector<double>& expected, const std::vector<double>& observed) {
    ChiSquare r;
    std::vector<std::pair<double, double>> cells;
    double poolE = 0.0, poolO = 0.0;
    for (std::size_t k = 0; k < expected.size(); ++k) {
        if (!(expected[k] > 0.0)) {
            r.forbidden += observed[k];
        } else if (expected[k] < 5.0) {
            poolE += expected[k];
            poolO += observed[k];
        } else {
            cells.emplace_back(expected[k], observed[k]);
        }
    }
    if (poolE > 0.0) {
        if (poolE >= 5.0 || cells.empty()) {
            cells.emplace_back(poolE, poolO);
        } else {
            auto smallest = std::min_element(cells.begin(), cells.end());
            smallest->first += poolE;
            smallest->second += poolO;
        }
    }
    for (auto [e, o] : cells) r.stat += (o - e) * (o - e) / e;
    for (std::size_t k = 0; k < expected.size(); ++k) {  // the worst cells, for a failure message
        const double e = expected[k], o = observed[k];
        if (e > 0 && (o - e) * (o - e) / e > 16.0 && r.worst.size() < 400)
            r.worst += " cell " + std::to_string(k) + ": " + std::to_string(o) + " vs " + std::to_string(e) + ";";
    }
    r.dof = static_cast<int>(cells.size()) - 1;
    // one cell (a single-texel distribution): nothing to compare but the forbidden cells
    r.p = r.forbidden > 0 ? 0.0 : r.dof < 1 ? 1.0 : gammaQ(0.5 * r.dof, 0.5 * r.stat);
    return r;
}

// A fit passes when no sample fell where the density is 0 and p > minP.
inline void expectFit(const char* name, const ChiSquare& c, double minP) {
    std::printf("[ chi2     ] %-34s p = %.4f  (stat %.1f, dof %d)\n", name, c.p, c.stat, c.dof);
    EXPECT_EQ(c.forbidden, 0.0) << name << ": samples where the density is 0";
    EXPECT_GT(c.p, minP) << name << ": stat " << c.stat << " dof " << c.dof << ";" << c.worst;
}

// Random texel values in [0, 1) (fixed seed; alpha 1 for layouts with empty
// texels), and `hot` texels of 1e4 among them.
inline Image randomTexels(Layout l, int w, int h, unsigned seed, int hot = 0) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    Image img(w, h, hasEmptyTexels(l) ? 4 : 3);
    for (std::size_t k = 0; k < img.pixelCount(); ++k) {
        float* p = img.pixels.data() + k * img.channels;
        for (int c = 0; c < 3; ++c) p[c] = u(rng);
        if (img.channels == 4) p[3] = 1.0f;
    }
    std::uniform_int_distribution<int> x(0, w - 1), y(0, h - 1);
    for (int k = 0; k < hot; ++k) {
        float* p = img.at(x(rng), y(rng));
        p[0] = p[1] = p[2] = 1e4f;
    }
    return img;
}

}  // namespace ibl::test
