// Shared helpers for the unit tests: analytic images built directly (not
// through the code under test) and exact integrals.
#pragma once
#include <cmath>
#include <cstdlib>
#include <functional>
#include <numbers>

#include "ibl/image.h"
#include "ibl/layout.h"

namespace ibl::test {

inline constexpr double kPi = std::numbers::pi;

// True under the sanitizer run: heavy fixtures shrink there.
inline bool fastMode() { return std::getenv("IBL_TEST_FAST") != nullptr; }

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

}  // namespace ibl::test
