// The chrome kernel (ibl/filter.h) and `synth chrome` (ibl/synth.h):
// blotches where the lights are, their energy kept, nothing but the
// gradient without lights, seeded synthesis deterministic.
#include <gtest/gtest.h>

#include <cmath>

#include "ibl/filter.h"
#include "ibl/synth.h"
#include "test_util.h"

namespace ibl {
namespace {

using test::kPi;

FilterOptions chromeOptions() {
    FilterOptions o;
    o.kernel = FilterKernel::chrome;
    o.sharpness = kChromeSharpness;
    return o;
}

// Two 3-degree caps of radiance 200 (90 degrees apart) over a sky of 0.5,
// point sampled (independent of synth).
Image twoCaps(const dvec3& d1, const dvec3& d2) {
    const double cosCap = std::cos(3 * kPi / 180);
    return test::pointSampled(Layout::latlong, 256, 128, [&](const dvec3& w, double* v) {
        const dvec3 n = glm::normalize(w);
        const bool in = glm::dot(n, d1) >= cosCap || glm::dot(n, d2) >= cosCap;
        v[0] = v[1] = v[2] = in ? 200.0 : 0.5;
    });
}

// The brightest texel near each cap (within 45 degrees) lies within one
// output texel (16^2 cube: ~0.1 rad) of the cap's centre; the blotches'
// energy equals the extracted lights' energy within 0.5%; the sky is gone.
TEST(FilterChrome, BlotchesAtTheLightsWithTheirEnergy) {
    const dvec3 d1 = glm::normalize(dvec3(0.3, 0.8, 0.5)), d2 = glm::normalize(dvec3(-0.6, 0.2, -0.2));
    ASSERT_LT(std::abs(glm::dot(d1, d2)), 0.5);
    Image src = twoCaps(d1, d2);
    auto out = filterProbe(src, Layout::latlong, Layout::vstrip, 16, chromeOptions());
    ASSERT_TRUE(out.ok()) << out.error().message;
    LayoutMap map(Layout::vstrip, out->width, out->height);
    for (const dvec3& d : {d1, d2}) {
        double best = -1;
        dvec3 at(0.0);
        for (int j = 0; j < out->height; ++j)
            for (int i = 0; i < out->width; ++i) {
                dvec3 w;
                map.texelDirection(i, j, w);
                w = glm::normalize(w);
                if (glm::dot(w, d) < std::cos(kPi / 4) || out->at(i, j)[0] <= best) continue;
                best = out->at(i, j)[0];
                at = w;
            }
        EXPECT_LT(std::acos(std::min(1.0, glm::dot(at, d))), 0.1) << d.x << " " << d.y << " " << d.z;
    }
    double fraction = 0;
    Image lights = chromeLights(src, Layout::latlong, chromeOptions().chrome.lightThreshold, &fraction).value();
    const double lightEnergy = test::energy(lights, Layout::latlong);
    ASSERT_GT(lightEnergy, 0);
    // the caps' share of the light, closed form (point-sampled rims: 5%)
    const double capSr = 2 * 2 * kPi * (1 - std::cos(3 * kPi / 180));
    EXPECT_NEAR(fraction, 200 * capSr / (200 * capSr + 0.5 * (4 * kPi - capSr)), 0.05 * fraction);
    EXPECT_LT(lightEnergy, test::energy(src, Layout::latlong) * 0.99);  // the sky was discarded
    EXPECT_NEAR(test::energy(*out, Layout::vstrip) / lightEnergy, 1.0, 5e-3);
}

// No texel reaches 8x the mean: the output is the gradient alone.
TEST(FilterChrome, NoLightsGivesOnlyTheGradient) {
    SynthParams p;
    p.value = {1, 1, 1};
    p.gradient = {0.5, 0.5, 0.5};
    Image src = synthesize(SynthKind::linear, p, Layout::latlong, 64).value();
    FilterOptions o = chromeOptions();
    o.chrome.horizon.sky = {0.3, 0.4, 0.6};
    o.chrome.horizon.ground = {0.05, 0.05, 0.05};
    auto out = filterProbe(src, Layout::latlong, Layout::vstrip, 8, o);
    ASSERT_TRUE(out.ok()) << out.error().message;
    LayoutMap map(Layout::vstrip, out->width, out->height);
    double worst = 0, top = 0;
    for (int j = 0; j < out->height; ++j)
        for (int i = 0; i < out->width; ++i) {
            dvec3 w;
            map.texelDirection(i, j, w);
            const auto g = chromeHorizonRadiance(o.chrome.horizon, w);
            for (int c = 0; c < 3; ++c) worst = std::max(worst, std::abs(out->at(i, j)[c] - g[c]));
            top = std::max(top, double(out->at(i, j)[2]));
        }
    EXPECT_LT(worst, 1e-6);
    EXPECT_NEAR(top, 0.6, 1e-6);  // the texels above the band hold the sky colour
}

// Integral of the gradient: s(y) + s(-y) = 1, so G averages (sky + ground) / 2.
TEST(FilterChrome, SynthDeterministicPerSeed) {
    SynthParams p = synthDefaults(SynthKind::chrome);
    Image a = synthesize(SynthKind::chrome, p, Layout::latlong, 64).value();
    Image b = synthesize(SynthKind::chrome, p, Layout::latlong, 64).value();
    EXPECT_EQ(a.pixels, b.pixels);
    p.seed = 2;
    Image c = synthesize(SynthKind::chrome, p, Layout::latlong, 64).value();
    EXPECT_NE(a.pixels, c.pixels);
    // energies: E_i = radiance (0.5 + u) in [0.5, 1.5) radiance, each lobe normalised
    const double gradient = 4 * kPi * (p.sky[0] + p.ground[0]) / 2;
    const double total = test::energy(a, Layout::latlong);
    EXPECT_GT(total - gradient, 0.5 * p.radiance[0] * p.blotchCount * 0.99);
    EXPECT_LT(total - gradient, 1.5 * p.radiance[0] * p.blotchCount * 1.01);
    p.blotchCount = 0;
    Image g = synthesize(SynthKind::chrome, p, Layout::latlong, 64).value();
    EXPECT_NEAR(test::energy(g, Layout::latlong) / gradient, 1.0, 1e-4);
    p.blotchCount = -1;
    EXPECT_FALSE(synthesize(SynthKind::chrome, p, Layout::latlong, 64).ok());
}

}  // namespace
}  // namespace ibl
