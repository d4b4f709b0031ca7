// The CPU reference renderer (ibl/reference/reference.h) against oracles:
// the library's integrator at each pixel's normal and view, the probe's
// reconstruction for mirrors, closed forms for diffuse spheres under
// analytic probes, honest standard errors, and determinism.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include <glm/gtc/matrix_transform.hpp>

#include "ibl/convert.h"
#include "ibl/filter.h"
#include "ibl/integrate.h"
#include "ibl/io.h"
#include "ibl/reference/reference.h"
#include "ibl/sh.h"
#include "ibl/synth.h"
#include "test_util.h"

namespace ibl {
namespace {

using reference::Object;
using reference::Setup;

constexpr double kPi = 3.14159265358979323846;

struct SphereScene {
    scene::Mesh mesh = scene::makeSphere(1.0);
    scene::Material material;
    Setup setup;
    std::vector<Object> objects;
    explicit SphereScene(scene::MaterialType type, int size = 9) {
        material.type = type;
        material.name = "m";
        setup.camera.position = {0, 0, 4};
        setup.camera.fovYDeg = 35.0;
        setup.width = setup.height = size;
        setup.samples = 1;
        setup.background.kind = scene::BackgroundKind::color;
        setup.background.color = {0.25, 0.5, 0.75};
        objects.push_back({&mesh, glm::dmat4(1.0), &material});
    }
};

// The exact hit of pixel (x, y)'s centre ray with the unit sphere at the origin.
bool sphereHit(const Setup& s, int x, int y, dvec3& n, dvec3& v) {
    const dvec3 o = s.camera.position;
    const dvec3 d = reference::cameraRay(s.camera, s.width, s.height, x + 0.5, y + 0.5);
    const double b = glm::dot(o, d), h = 1.0 - glm::dot(o - b * d, o - b * d);
    if (h < 0) return false;
    const dvec3 p = o + (-b - std::sqrt(h)) * d;
    n = glm::normalize(p);
    v = -d;
    return true;
}

Image synthProbe(SynthKind k, const SynthParams& p, int w = 128) {
    auto r = synthesize(k, p, Layout::latlong, w);
    EXPECT_TRUE(r.ok());
    return std::move(r.value());
}

TEST(ReferenceRender, PixelsEqualTheIntegratorAtTheirNormalAndView) {
    SynthParams p = synthDefaults(SynthKind::chrome);
    const Image probe = synthProbe(SynthKind::chrome, p, 64);
    SphereScene sc(scene::MaterialType::diffuse);
    sc.material.albedo = {0.9, 0.5, 0.25};
    reference::Options opt;
    opt.method = IntegrateMethod::reference;
    auto fr = reference::render(sc.setup, probe, Layout::latlong, sc.objects, opt);
    ASSERT_TRUE(fr.ok()) << fr.error().message;
    auto prepared = PreparedProbe::create(probe, Layout::latlong);
    ASSERT_TRUE(prepared.ok());
    int hits = 0;
    for (int y = 0; y < 9; ++y)
        for (int x = 0; x < 9; ++x) {
            dvec3 n, v;
            const float* px = fr.value().color.at(x, y);
            if (!sphereHit(sc.setup, x, y, n, v)) {
                EXPECT_FLOAT_EQ(px[0], 0.25f) << x << "," << y;  // the background colour
                continue;
            }
            IntegrateOptions io;
            io.method = IntegrateMethod::reference;
            auto run = integrate(prepared.value(), Brdf{}, io, {Query{n, n}});
            ASSERT_TRUE(run.ok());
            for (int c = 0; c < 3; ++c)
                EXPECT_NEAR(px[c], sc.material.albedo[c] * run.value().results[0].value[c],
                            2e-6 * std::abs(px[c]) + 1e-9)
                    << x << "," << y << " channel " << c;
            ++hits;
        }
    EXPECT_GT(hits, 20);
    for (float e : fr.value().stderror.pixels) EXPECT_EQ(e, 0.0f);  // deterministic: no error
}

TEST(ReferenceRender, MirrorPixelsAreTheProbeAtTheReflectedDirection) {
    const Image probe = synthProbe(SynthKind::axes, synthDefaults(SynthKind::axes), 128);
    SphereScene sc(scene::MaterialType::mirror, 11);
    sc.material.tint = {1.0, 0.5, 2.0};
    const glm::dmat3 R = glm::dmat3(glm::rotate(glm::dmat4(1.0), 0.7, dvec3(0.3, 1, 0.2)));
    sc.setup.fileFromWorld = glm::transpose(R);
    auto fr = reference::render(sc.setup, probe, Layout::latlong, sc.objects, reference::Options{});
    ASSERT_TRUE(fr.ok()) << fr.error().message;
    for (int y = 0; y < 11; ++y)
        for (int x = 0; x < 11; ++x) {
            dvec3 n, v;
            if (!sphereHit(sc.setup, x, y, n, v)) continue;
            const dvec3 r = 2.0 * glm::dot(n, v) * n - v;
            float expect[3];
            sampleBilinear(probe, Layout::latlong, glm::transpose(R) * r, expect);
            for (int c = 0; c < 3; ++c)
                EXPECT_NEAR(fr.value().color.at(x, y)[c], sc.material.tint[c] * expect[c], 1e-5) << x << "," << y;
        }
}

// Diffuse spheres under the analytic probes: Lo = albedo E(n) / pi with E in
// closed form, within 0.1% (the probes are texel averages, the reference
// their midpoint quadrature).
TEST(ReferenceRender, DiffuseSphereMatchesClosedForms) {
    struct Case {
        SynthKind kind;
        SynthParams p;
    };
    std::vector<Case> cases;
    {
        SynthParams p;
        p.value = {0.7, 1.3, 2.0};
        cases.push_back({SynthKind::constant, p});
    }
    {
        SynthParams p;
        p.value = {1, 1, 1};
        p.gradient = {0.9, -0.5, 0.3};
        p.direction = glm::normalize(dvec3(0.2, 1, 0.4));
        cases.push_back({SynthKind::linear, p});
    }
    {
        SynthParams p;
        p.halfAngleDeg = 20.0;
        p.radiance = {5, 4, 3};
        p.sky = {0.2, 0.3, 0.4};
        p.direction = glm::normalize(dvec3(0.3, 0.8, 0.5));
        cases.push_back({SynthKind::cap, p});
    }
    {
        SynthParams p;
        p.sh.assign(9, Rgb{0, 0, 0});
        const double c[9] = {2.0, 0.4, 0.6, -0.3, 0.2, -0.1, 0.15, 0.05, -0.2};
        for (int k = 0; k < 9; ++k) p.sh[k] = {c[k], 0.8 * c[k], 0.5 * c[k]};
        cases.push_back({SynthKind::sh, p});
    }
    for (const Case& cs : cases) {
        const Image probe = synthProbe(cs.kind, cs.p, 256);
        SphereScene sc(scene::MaterialType::diffuse, 9);
        sc.material.albedo = {0.8, 0.6, 0.4};
        reference::Options opt;
        opt.method = IntegrateMethod::reference;
        opt.sun = SunMode::off;
        auto fr = reference::render(sc.setup, probe, Layout::latlong, sc.objects, opt);
        ASSERT_TRUE(fr.ok()) << fr.error().message;
        for (int y = 0; y < 9; ++y)
            for (int x = 0; x < 9; ++x) {
                dvec3 n, v;
                if (!sphereHit(sc.setup, x, y, n, v)) continue;
                for (int c = 0; c < 3; ++c) {
                    double e = 0;  // E(n)
                    switch (cs.kind) {
                        case SynthKind::constant: e = kPi * cs.p.value[c]; break;
                        case SynthKind::linear:
                            e = kPi * cs.p.value[c] + 2 * kPi / 3 * cs.p.gradient[c] * glm::dot(cs.p.direction, n);
                            break;
                        case SynthKind::cap:
                            e = kPi * cs.p.sky[c] + (cs.p.radiance[c] - cs.p.sky[c]) *
                                                        capIrradiance(glm::dot(n, cs.p.direction),
                                                                      cs.p.halfAngleDeg * kPi / 180);
                            break;
                        case SynthKind::sh: {
                            ShRgb s(9);
                            for (int k = 0; k < 9; ++k) s[k] = cs.p.sh[k];
                            e = shEvaluateIrradiance(s, 2, n)[c];
                            break;
                        }
                        default: break;
                    }
                    const double expect = sc.material.albedo[c] * e / kPi;
                    EXPECT_NEAR(fr.value().color.at(x, y)[c], expect, 1e-3 * expect)
                        << synthKindName(cs.kind) << " pixel " << x << "," << y << " channel " << c;
                }
            }
    }
}

// Over 256 pixels of a glossy (pbr) sphere, the share of Monte Carlo pixels
// within 3 standard errors of the exhaustive answer is >= 98%.
TEST(ReferenceRender, StandardErrorsAreHonest) {
    SynthParams p = synthDefaults(SynthKind::chrome);
    p.blotchCount = 12;
    const Image probe = synthProbe(SynthKind::chrome, p, 128);
    SphereScene sc(scene::MaterialType::pbr, 24);
    sc.setup.camera.fovYDeg = 30.0;
    sc.material.baseColor = {0.9, 0.6, 0.3};
    sc.material.metallic = 0.5;
    sc.material.roughness = 0.35;
    reference::Options exact;
    exact.method = IntegrateMethod::reference;
    auto ex = reference::render(sc.setup, probe, Layout::latlong, sc.objects, exact);
    ASSERT_TRUE(ex.ok()) << ex.error().message;
    reference::Options mc;
    mc.samples = 256;
    mc.sun = SunMode::off;
    auto fr = reference::render(sc.setup, probe, Layout::latlong, sc.objects, mc);
    ASSERT_TRUE(fr.ok());
    int n = 0, within = 0;
    for (int y = 0; y < 24; ++y)
        for (int x = 0; x < 24; ++x) {
            dvec3 nn, v;
            if (!sphereHit(sc.setup, x, y, nn, v)) continue;
            for (int c = 0; c < 3; ++c) {
                const double se = fr.value().stderror.at(x, y)[c];
                const double d = std::abs(fr.value().color.at(x, y)[c] - ex.value().color.at(x, y)[c]);
                ASSERT_GT(se, 0.0);
                ++n;
                if (d <= 3 * se) ++within;
            }
        }
    ASSERT_GE(n, 256 * 3);
    EXPECT_GE(double(within) / n, 0.98) << within << " of " << n;
}

TEST(ReferenceRender, SameImageForASeedAtAnyThreadCount) {
    const Image probe = synthProbe(SynthKind::chrome, synthDefaults(SynthKind::chrome), 64);
    SphereScene sc(scene::MaterialType::pbr, 40);
    reference::Options a;
    a.samples = 16;
    a.targetError = 0.05;
    a.exec.threads = 1;
    reference::Options b = a;
    b.exec.threads = 2;
    auto fa = reference::render(sc.setup, probe, Layout::latlong, sc.objects, a);
    auto fb = reference::render(sc.setup, probe, Layout::latlong, sc.objects, b);
    ASSERT_TRUE(fa.ok() && fb.ok());
    EXPECT_EQ(fa.value().color.pixels, fb.value().color.pixels);
    EXPECT_EQ(fa.value().stderror.pixels, fb.value().stderror.pixels);
    reference::Options c = a;
    c.seed = 2;
    auto fc = reference::render(sc.setup, probe, Layout::latlong, sc.objects, c);
    ASSERT_TRUE(fc.ok());
    EXPECT_NE(fa.value().color.pixels, fc.value().color.pixels);
}

TEST(ReferenceRender, TargetErrorIsReached) {
    const Image probe = synthProbe(SynthKind::chrome, synthDefaults(SynthKind::chrome), 64);
    SphereScene sc(scene::MaterialType::diffuse, 16);
    reference::Options opt;
    opt.samples = 8;
    opt.targetError = 0.01;
    auto fr = reference::render(sc.setup, probe, Layout::latlong, sc.objects, opt);
    ASSERT_TRUE(fr.ok());
    const reference::Stats& st = fr.value().stats;
    EXPECT_GT(st.rounds, 1);
    EXPECT_EQ(st.pixelsOverTarget, 0);
    EXPECT_LE(st.maxRelError, 0.01);
    EXPECT_GT(st.maxRelError, 0.0);
    reference::Options one = opt;
    one.targetError = 0;
    auto f1 = reference::render(sc.setup, probe, Layout::latlong, sc.objects, one);
    ASSERT_TRUE(f1.ok());
    EXPECT_GT(f1.value().stats.maxRelError, 0.01);  // one round of 8 samples is not enough
}

TEST(ReferenceRender, TransparentBackgroundGivesCoverage) {
    const Image probe = synthProbe(SynthKind::constant, SynthParams{}, 32);
    SphereScene sc(scene::MaterialType::flat, 9);
    sc.material.color = {2, 2, 2};
    sc.setup.background.kind = scene::BackgroundKind::transparent;
    sc.setup.samples = 4;
    auto fr = reference::render(sc.setup, probe, Layout::latlong, sc.objects, reference::Options{});
    ASSERT_TRUE(fr.ok());
    bool partial = false;
    for (int y = 0; y < 9; ++y)
        for (int x = 0; x < 9; ++x) {
            const float* p = fr.value().color.at(x, y);
            EXPECT_NEAR(p[0], 2.0f * p[3], 1e-6);  // premultiplied flat colour
            if (p[3] > 0 && p[3] < 1) partial = true;
        }
    EXPECT_TRUE(partial);
    EXPECT_FLOAT_EQ(fr.value().color.at(4, 4)[3], 1.0f);
    EXPECT_FLOAT_EQ(fr.value().color.at(0, 0)[3], 0.0f);
}

// The prepared kernel quadrature on a coarse pyramid level against every
// texel (what the reference renderer's glossy materials and blurred
// background use, FilterReference at 1/16 of the kernel width): the measured
// bound on a probe with a sun.
TEST(ReferenceRender, CoarseKernelQuadratureIsCloseToEveryTexel) {
    const std::string path = test::probePath("sunrise");
    if (path.empty()) return;
    auto img = readImage(path);
    ASSERT_TRUE(img.ok());
    for (FilterKernel k : {FilterKernel::ggx, FilterKernel::gauss, FilterKernel::chrome}) {
        FilterOptions o;
        o.kernel = k;
        o.roughness = 0.6;
        o.sharpness = k == FilterKernel::chrome ? kChromeSharpness : 10.0;
        auto all = FilterReference::create(img.value().image, Layout::latlong, o, 0.0);
        auto coarse = FilterReference::create(img.value().image, Layout::latlong, o, 1.0 / 16);
        ASSERT_TRUE(all.ok() && coarse.ok());
        EXPECT_GT(coarse.value().level(), 0) << filterKernelName(k);
        for (const dvec3& m : {dvec3(0, 1, 0), dvec3(0.6, 0.3, -0.7), dvec3(-0.2, -0.9, 0.3), dvec3(1, 0.1, 0.2)}) {
            double a[3], b[3];
            all.value().at(m, a);
            coarse.value().at(m, b);
            double na = 0, nd = 0;
            for (int c = 0; c < 3; ++c) na += a[c] * a[c], nd += (a[c] - b[c]) * (a[c] - b[c]);
            EXPECT_LT(std::sqrt(nd / na), 2.5e-3) << filterKernelName(k);
        }
    }
}

// Occlusion against a closed form: on a white diffuse plane under a
// constant probe L = 1, the point below a sphere of radius R whose centre is
// at height h sees the sky minus a cap of half-angle t = asin(R / h) at the
// zenith: Lo = (pi - pi sin^2 t) / pi = 1 - (R / h)^2 = 0.75 for R = 1, h = 2.
TEST(ReferenceRender, OcclusionMatchesTheClosedFormUnderASphere) {
    SynthParams cp;
    cp.value = {1, 1, 1};
    const Image probe = synthProbe(SynthKind::constant, cp, 64);
    scene::Mesh plane = scene::makePlane(20.0), sphere = scene::makeSphere(1.0);
    scene::Material white;
    white.type = scene::MaterialType::diffuse;
    white.albedo = {1, 1, 1};
    glm::dmat4 up(1.0);
    up[3] = glm::dvec4(0, 2, 0, 1);
    const std::vector<Object> objects{{&plane, glm::dmat4(1.0), &white}, {&sphere, up, &white}};
    reference::Setup s;
    s.camera.position = {0, 1, 6};  // sees the origin under the sphere (the ray passes 1.97 from its centre)
    s.camera.target = {0, 0, 0};
    s.camera.fovYDeg = 2.0;
    s.width = s.height = 3;
    s.background.kind = scene::BackgroundKind::color;
    reference::Options opt;
    opt.samples = 4096;
    opt.occlusion = true;
    auto fr = reference::render(s, probe, Layout::latlong, objects, opt);
    ASSERT_TRUE(fr.ok()) << fr.error().message;
    const double v = fr.value().color.at(1, 1)[0], se = fr.value().stderror.at(1, 1)[0];
    EXPECT_GT(se, 0.0);
    EXPECT_LT(se, 0.02);
    EXPECT_NEAR(v, 0.75, 4 * se + 1e-3) << "se " << se;
    opt.occlusion = false;
    auto open = reference::render(s, probe, Layout::latlong, objects, opt);
    ASSERT_TRUE(open.ok());
    // the GL's model: no shadow
    EXPECT_NEAR(open.value().color.at(1, 1)[0], 1.0, 4 * open.value().stderror.at(1, 1)[0] + 1e-6);
    opt.occlusion = true;
    opt.method = IntegrateMethod::reference;
    EXPECT_FALSE(reference::render(s, probe, Layout::latlong, objects, opt).ok());
}

}  // namespace
}  // namespace ibl
