// The GL front end's lights, shadows and transparency against geometric
// and radiometric ground truth: the shadow of a sphere over a plane (each
// technique, directional, point and spot lights) against the exact one, a
// ray from each ground pixel to the light against the analytic sphere; the
// direct term of each material against its formula, evaluated here; the
// blend of overlapping transparent quads against the analytic compositing.
// Images are small; the probe is black, so every pixel is the lights' alone.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include <glm/geometric.hpp>
#include <glm/trigonometric.hpp>

#include "ibl/gl/renderer.h"
#include "ibl/integrate.h"
#include "ibl/reference/reference.h"
#include "ibl/scene/mesh.h"
#include "ibl/scene/products.h"
#include "ibl/scene/shadows.h"
#include "ibl/synth.h"
#include "test_gl_context.h"
#include "test_util.h"

namespace ibl::test {
namespace {

using scene::Light;
using scene::LightType;
using scene::Material;
using scene::MaterialType;
using scene::ShadowTechnique;

// One object of a test scene: its mesh, placement and material.
struct Thing {
    scene::Mesh mesh;
    glm::dmat4 worldFromObject{1.0};
    Material material;
    bool plane = false, closed = true, castShadow = true;
};

struct TestScene {
    scene::Camera camera;
    int size = 128;
    std::vector<Thing> things;
    std::vector<Light> lights;
    scene::TransparencyMode transparency = scene::TransparencyMode::sorted;
    scene::Background background{scene::BackgroundKind::color, 0.0, {0, 0, 0}};
};

struct Output {
    gl::Frame frame;
    std::vector<std::string> passes;
};

Output render(const TestScene& s) {
    Output out;
    // A black probe: the lights alone light the scene.
    const Image probe = pointSampled(Layout::latlong, 32, 16, [](const dvec3&, double* v) { v[0] = v[1] = v[2] = 0; });
    scene::Scene sc;
    sc.camera = s.camera;
    sc.image = {s.size, s.size, 1};
    sc.background = s.background;
    for (std::size_t k = 0; k < s.things.size(); ++k) {
        Material m = s.things[k].material;
        m.name = "m" + std::to_string(k);
        sc.materials[m.name] = m;
        scene::Object o;
        o.material = m.name;
        sc.objects.push_back(o);
    }
    const scene::ProductPlan plan = scene::planProducts(sc, {Layout::latlong, probe.width, probe.height}, false);
    auto prods = scene::computeProducts(plan, probe, Layout::latlong, dmat3(1.0), sc.camera, {});
    if (!prods) {
        ADD_FAILURE() << prods.error().message;
        return out;
    }
    std::vector<gl::DrawItem> items;
    for (std::size_t k = 0; k < s.things.size(); ++k) {
        gl::DrawItem it;
        it.mesh = &s.things[k].mesh;
        it.worldFromObject = s.things[k].worldFromObject;
        it.material = &sc.materials.at("m" + std::to_string(k));
        it.cullBackFaces = s.things[k].closed;
        it.receiverPlane = s.things[k].plane;
        it.castShadow = s.things[k].castShadow;
        items.push_back(it);
    }
    gl::RenderSetup rs;
    rs.camera = s.camera;
    rs.width = rs.height = s.size;
    rs.background = s.background;
    rs.lights = s.lights;
    rs.transparency = s.transparency;
    out.frame = renderFrame(rs, prods.value(), items, &out.passes);
    return out;
}

Material diffuse(double albedo) {
    Material m;
    m.type = MaterialType::diffuse;
    m.albedo = {albedo, albedo, albedo};
    return m;
}

Material flat(const Rgb& c, double opacity = 1.0) {
    Material m;
    m.type = MaterialType::flat;
    m.color = c;
    m.opacity = opacity;
    return m;
}

glm::dmat4 translate(const dvec3& t) {
    glm::dmat4 m(1.0);
    m[3] = glm::dvec4(t, 1.0);
    return m;
}

// The camera ray through the centre of pixel (i, j) (the scene file's
// pinhole: row 0 at the top).
struct Ray {
    dvec3 o, d;
};
Ray pixelRay(const scene::Camera& c, int W, int H, int i, int j) {
    const dvec3 f = glm::normalize(c.target - c.position);
    const dvec3 r = glm::normalize(glm::cross(f, c.up));
    const dvec3 u = glm::cross(r, f);
    const double t = std::tan(c.fovYDeg * kPi / 360.0);
    const double x = 2.0 * (i + 0.5) / W - 1.0, y = 1.0 - 2.0 * (j + 0.5) / H;
    return {c.position, glm::normalize(f + r * (x * t * W / H) + u * (y * t))};
}

// The nearest positive root of |o + t d - c| = r, or -1.
double hitSphere(const Ray& ray, const dvec3& c, double r) {
    const dvec3 oc = ray.o - c;
    const double b = glm::dot(oc, ray.d);
    const dvec3 q = oc - b * ray.d;
    const double h = r * r - glm::dot(q, q);
    if (h < 0) return -1;
    const double t0 = -b - std::sqrt(h), t1 = -b + std::sqrt(h);
    return t0 > 0 ? t0 : t1 > 0 ? t1 : -1;
}

// ---------------------------------------------------------------- shadows

// A sphere of radius 0.5 at (0, 1, 0) over the plane y = 0 (side 6), seen
// from above; the sphere's mesh is fine (256 segments) so that what is
// measured is the technique, not the tessellation.
constexpr double kRadius = 0.5;
const dvec3 kCentre(0.0, 1.0, 0.0);

TestScene sphereOverPlane(const Light& light, int size) {
    TestScene s;
    s.size = size;
    s.camera.position = {0.0, 5.0, 2.5};
    s.camera.target = {0.3, 0.0, -0.3};
    s.camera.fovYDeg = 40;
    Thing ground{scene::makePlane(6.0), glm::dmat4(1.0), diffuse(1.0)};
    ground.plane = true;
    ground.closed = false;
    s.things.push_back(std::move(ground));
    s.things.push_back({scene::makeSphere(kRadius, 256), translate(kCentre), diffuse(0.5)});
    s.lights = {light};
    return s;
}

// Calls fn(i, j, g, ray) for each pixel whose camera ray meets the ground
// (y = 0, |x|, |z| < 2.9) at g before the sphere (when `sphere`).
template <class Fn>
void forGroundPixels(const TestScene& s, bool sphere, Fn&& fn) {
    for (int j = 0; j < s.size; ++j)
        for (int i = 0; i < s.size; ++i) {
            const Ray ray = pixelRay(s.camera, s.size, s.size, i, j);
            if ((sphere && hitSphere(ray, kCentre, kRadius) > 0) || ray.d.y >= 0) continue;
            const dvec3 g = ray.o + (-ray.o.y / ray.d.y) * ray.d;
            if (std::abs(g.x) > 2.9 || std::abs(g.z) > 2.9) continue;
            fn(i, j, g, ray);
        }
}

// Shadowed ground pixels: rendered (value 0 where the light reaches the
// ground pixel's point: nothing else lights it) and exact (the ray from the
// ground point to the light meets the sphere); pixels whose camera ray meets
// the sphere first, misses the ground, or whose ground point the light's
// cone does not reach are left out.
struct Masks {
    std::vector<char> rendered, exact;
    double iou() const {
        long inter = 0, uni = 0;
        for (std::size_t k = 0; k < exact.size(); ++k) {
            inter += rendered[k] && exact[k];
            uni += rendered[k] || exact[k];
        }
        return uni ? double(inter) / uni : 1.0;
    }
    long exactCount() const { return std::count(exact.begin(), exact.end(), 1); }
};

bool inCone(const Light& l, const dvec3& p) {
    if (l.type != LightType::spot) return true;
    const double c = glm::dot(glm::normalize(p - l.position), l.direction);
    return c > std::cos(glm::radians(l.outerDeg)) + 1e-3;
}

Masks shadowMasks(const TestScene& s, const gl::Frame& f) {
    Masks m;
    const Light& l = s.lights[0];
    forGroundPixels(s, true, [&](int i, int j, const dvec3& g, const Ray&) {
        if (!inCone(l, g)) return;
        const dvec3 toLight = l.type == LightType::directional ? -l.direction : glm::normalize(l.position - g);
        const double t = hitSphere({g, toLight}, kCentre, kRadius);
        m.exact.push_back(t > 0 && (l.type == LightType::directional || t < glm::length(l.position - g)));
        m.rendered.push_back(f.color.at(i, j)[1] <= 0.0f);
    });
    return m;
}

Light directionalLight(ShadowTechnique t) {
    Light l;
    l.type = LightType::directional;
    l.direction = glm::normalize(dvec3(0.45, -1.0, 0.3));
    l.intensity = 2.0;
    l.shadow = t;
    l.pcf = 1;
    l.mapSize = 2048;
    return l;
}

Light pointLight(ShadowTechnique t) {
    Light l;
    l.type = LightType::point;
    l.position = {-0.4, 2.6, 0.3};
    l.intensity = 4.0;
    l.shadow = t;
    l.pcf = 1;
    l.mapSize = 1024;
    return l;
}

Light spotLight(ShadowTechnique t) {
    Light l = pointLight(t);
    l.type = LightType::spot;
    l.direction = glm::normalize(dvec3(0.3, -1.0, -0.1));
    l.innerDeg = 35;
    l.outerDeg = 55;
    l.mapSize = 2048;
    return l;
}

struct ShadowCase {
    const char* name;
    Light light;
};

TEST(GlShadows, EachTechniqueGivesTheExactShadowOfASphere) {
    const ShadowCase cases[] = {
        {"directional planar", directionalLight(ShadowTechnique::planar)},
        {"directional map", directionalLight(ShadowTechnique::map)},
        {"directional volume", directionalLight(ShadowTechnique::volume)},
        {"point planar", pointLight(ShadowTechnique::planar)},
        {"point map", pointLight(ShadowTechnique::map)},
        {"point volume", pointLight(ShadowTechnique::volume)},
        {"spot map", spotLight(ShadowTechnique::map)},
        {"spot volume", spotLight(ShadowTechnique::volume)},
    };
    for (const ShadowCase& c : cases) {
        const TestScene s = sphereOverPlane(c.light, 192);
        const Output o = render(s);
        ASSERT_FALSE(o.frame.color.empty()) << c.name;
        const Masks m = shadowMasks(s, o.frame);
        // the shadow is large in the image (a disc of some 2,000 pixels), so
        // 0.98 allows about a third of a pixel of error along its outline
        ASSERT_GT(m.exactCount(), 1000) << c.name;
        EXPECT_GE(m.iou(), 0.98) << c.name << ": intersection over union with the exact shadow";
        std::printf("[ shadows  ] %-20s IoU %.4f (%ld exact shadow pixels)\n", c.name, m.iou(), m.exactCount());
        RecordProperty(std::string(c.name) + " IoU", std::to_string(m.iou()));
    }
}

// Z-fail counts right with the camera inside a shadow volume: the camera
// between the sphere and the ground, in its shadow, looking down.
TEST(GlShadows, VolumeWithTheCameraInsideIt) {
    for (const Light& l : {directionalLight(ShadowTechnique::volume), pointLight(ShadowTechnique::volume)}) {
        TestScene s = sphereOverPlane(l, 128);
        const dvec3 ray = scene::rayDirection(l, kCentre);
        const dvec3 eye = kCentre + ray * ((kCentre.y - 0.3) / -ray.y);
        s.camera.position = eye;
        s.camera.target = {eye.x + 0.4, 0.0, eye.z + 0.2};
        s.camera.up = {0, 0, -1};
        s.camera.fovYDeg = 70;
        const Output o = render(s);
        ASSERT_FALSE(o.frame.color.empty());
        const Masks m = shadowMasks(s, o.frame);
        ASSERT_GT(m.exactCount(), 1000);
        EXPECT_GE(m.iou(), 0.98) << scene::lightTypeName(l.type);
    }
}

TEST(GlShadows, ShadowMapAndShadowVolumeAgree) {
    for (const Light& base : {directionalLight(ShadowTechnique::map), pointLight(ShadowTechnique::map)}) {
        Light vol = base;
        vol.shadow = ShadowTechnique::volume;
        const TestScene a = sphereOverPlane(base, 160), b = sphereOverPlane(vol, 160);
        const Output oa = render(a), ob = render(b);
        const Masks ma = shadowMasks(a, oa.frame), mb = shadowMasks(b, ob.frame);
        Masks both{ma.rendered, mb.rendered};
        EXPECT_GE(both.iou(), 0.98) << scene::lightTypeName(base.type);
    }
}

TEST(GlShadows, ShadowsCostNothingWhenOff) {
    Light l = directionalLight(ShadowTechnique::none);
    const Output lit = render(sphereOverPlane(l, 48));
    EXPECT_EQ(lit.passes, (std::vector<std::string>{"objects (2)"}));
    TestScene dark = sphereOverPlane(l, 48);
    dark.lights.clear();
    EXPECT_EQ(render(dark).passes, (std::vector<std::string>{"objects (2)"}));
    l.shadow = ShadowTechnique::volume;
    const Output v = render(sphereOverPlane(l, 48));
    ASSERT_EQ(v.passes.size(), 2u);
    EXPECT_EQ(v.passes[1].rfind("shadow volume light 0", 0), 0u) << v.passes[1];
}

// A plane under a light with PCF: the penumbra is a ramp between 0 and 1
// whose width is the filter's; visibility stays within [0, 1] and is
// monotone across the shadow's edge (no acne on the lit ground).
TEST(GlShadows, PcfGivesAPenumbraAndNoAcne) {
    Light l = directionalLight(ShadowTechnique::map);
    l.pcf = 5;
    l.mapSize = 256;
    const TestScene s = sphereOverPlane(l, 128);
    const Output o = render(s);
    // the lit ground far from the shadow is fully lit: E cos / pi exactly
    const double full = 2.0 * std::abs(l.direction.y) / kPi;
    long partial = 0, acne = 0;
    forGroundPixels(s, true, [&](int i, int j, const dvec3& g, const Ray&) {
        const double v = o.frame.color.at(i, j)[1] / full;
        EXPECT_LE(v, 1.0 + 1e-4);
        EXPECT_GE(v, 0.0);
        if (v > 0.01 && v < 0.99) ++partial;
        // far from the sphere's shadow (the ray to the light passes the sphere by > 0.3): lit
        const dvec3 toLight = -l.direction, oc = g - kCentre;
        const double b = glm::dot(oc, toLight);
        const double miss = glm::length(oc - b * toLight) - kRadius;
        if (b < 0 && miss > 0.3 && v < 0.999) ++acne;
    });
    EXPECT_GT(partial, 20) << "PCF 5x5 gives a penumbra";
    EXPECT_EQ(acne, 0) << "lit ground shadowed by its own map";
}

// ---------------------------------------------------------------- direct terms

// The ground's pixels against E max(0, n.l) f evaluated here: Lambert for
// every light type (the spot's cone and the point's 1/d^2), with no shadow.
TEST(GlLights, LambertUnderEachLightType) {
    for (const Light& base : {directionalLight(ShadowTechnique::none), pointLight(ShadowTechnique::none),
                              spotLight(ShadowTechnique::none)}) {
        TestScene s = sphereOverPlane(base, 64);
        s.things.pop_back();  // the ground alone
        s.things[0].material = diffuse(0.6);
        const Output o = render(s);
        ASSERT_FALSE(o.frame.color.empty());
        const Light& l = s.lights[0];
        int checked = 0;
        double worst = 0;
        forGroundPixels(s, false, [&](int i, int j, const dvec3& g, const Ray&) {
            double E = l.intensity, cosT = -l.direction.y;
            if (l.type != LightType::directional) {
                const dvec3 d = l.position - g;
                E = l.intensity / glm::dot(d, d);
                cosT = glm::normalize(d).y;
                if (l.type == LightType::spot) {
                    const double co = std::cos(glm::radians(l.outerDeg)), ci = std::cos(glm::radians(l.innerDeg));
                    const double k = std::clamp((glm::dot(-glm::normalize(d), l.direction) - co) / (ci - co), 0.0, 1.0);
                    E *= k * k;
                }
            }
            const double expect = 0.6 / kPi * E * std::max(0.0, cosT);
            const double got = o.frame.color.at(i, j)[0];
            worst = std::max(worst, std::abs(got - expect) / std::max(expect, 1e-3));
            ++checked;
        });
        EXPECT_GT(checked, 1000);
        EXPECT_LT(worst, 2e-4) << scene::lightTypeName(l.type);
    }
}

// glTF's BRDF, written here from the specification (Appendix B), for a
// plane of pbr material under a point light; and the glossy Phong lobe.
double ggxD(double NoH, double a) {
    const double a2 = a * a, q = NoH * NoH * (a2 - 1) + 1;
    return a2 / (kPi * q * q);
}
double smithV(double NoL, double NoV, double a) {
    const double a2 = a * a;
    return 0.5 / (NoL * std::sqrt(NoV * NoV * (1 - a2) + a2) + NoV * std::sqrt(NoL * NoL * (1 - a2) + a2));
}

TEST(GlLights, PbrAndGlossyDirectTermsAreTheirFormulas) {
    TestScene s = sphereOverPlane(pointLight(ShadowTechnique::none), 64);
    s.things.pop_back();
    struct Case {
        const char* name;
        Material m;
    };
    Material pbr;
    pbr.type = MaterialType::pbr;
    pbr.baseColor = {0.8, 0.5, 0.2};
    pbr.metallic = 0.3;
    pbr.roughness = 0.6;
    Material phong;
    phong.type = MaterialType::glossy;
    phong.kernel = scene::GlossyKernel::phong;
    phong.exponent = 8;
    phong.tint = {0.9, 0.7, 0.5};
    for (const Case& c : {Case{"pbr", pbr}, Case{"glossy phong", phong}}) {
        s.things[0].material = c.m;
        const Output o = render(s);
        ASSERT_FALSE(o.frame.color.empty());
        const Light& l = s.lights[0];
        double worst = 0;
        int checked = 0;
        forGroundPixels(s, false, [&](int i, int j, const dvec3& g, const Ray& ray) {
            const dvec3 n(0, 1, 0), v = -ray.d, d = l.position - g, L = glm::normalize(d);
            const double E = l.intensity / glm::dot(d, d);
            for (int ch = 0; ch < 3; ++ch) {
                double expect;
                if (c.m.type == MaterialType::pbr) {
                    const double a = c.m.roughness * c.m.roughness;
                    const dvec3 h = glm::normalize(L + v);
                    const double f0 = 0.04 + (c.m.baseColor[ch] - 0.04) * c.m.metallic;
                    const double F = f0 + (1 - f0) * std::pow(1 - glm::dot(v, h), 5);
                    const double NoL = glm::dot(n, L), NoV = glm::dot(n, v);
                    const double f = (1 - F) * c.m.baseColor[ch] * (1 - c.m.metallic) / kPi +
                                     F * ggxD(glm::dot(n, h), a) * smithV(NoL, NoV, a);
                    expect = f * E * NoL;
                } else {
                    const dvec3 r = 2.0 * glm::dot(n, v) * n - v;
                    expect = c.m.tint[ch] * E * (c.m.exponent + 1) / (2 * kPi) *
                             std::pow(std::max(0.0, glm::dot(r, L)), c.m.exponent);
                }
                const double got = o.frame.color.at(i, j)[ch];
                worst = std::max(worst, std::abs(got - expect) / std::max(expect, 1e-2));
            }
            ++checked;
        });
        EXPECT_GT(checked, 1000);
        EXPECT_LT(worst, 1e-3) << c.name;
    }
}

// ---------------------------------------------------------------- the sun as a light

// "sun": "auto": a diffuse sphere lit by the probe without its sun (its
// irradiance map) plus the sun as a directional light matches the
// reference integrator on the whole probe (the library's exact texel
// quadrature with the sun), pixel by pixel inside the silhouette.
TEST(GlLights, SunAsALightMatchesTheWholeProbe) {
    const SynthParams p = synthDefaults(SynthKind::sunsky);
    auto probe = synthesize(SynthKind::sunsky, p, Layout::latlong, 256);
    ASSERT_TRUE(probe) << probe.error().message;
    auto prepared = PreparedProbe::create(probe.value(), Layout::latlong);
    ASSERT_TRUE(prepared) << prepared.error().message;
    const std::optional<SunSplit> split = splitSun(prepared.value());
    ASSERT_TRUE(split.has_value());

    scene::Scene sc;
    sc.camera.position = {0, 0, 4};
    sc.image = {64, 64, 1};
    sc.background = {scene::BackgroundKind::color, 0.0, {0, 0, 0}};
    Material m = diffuse(0.8);
    m.name = "m";
    m.irradiance = scene::IrradianceMode::map;
    sc.materials["m"] = m;
    scene::Object o;
    o.material = "m";
    sc.objects.push_back(o);
    const scene::ProductPlan plan =
        scene::planProducts(sc, {Layout::latlong, probe->width, probe->height}, false);
    auto prods = scene::computeProducts(plan, probe.value(), Layout::latlong, dmat3(1.0), sc.camera, {},
                                        &split->remainder);
    ASSERT_TRUE(prods) << prods.error().message;
    const scene::Mesh sphere = scene::makeSphere(1.0);
    gl::DrawItem it;
    it.mesh = &sphere;
    it.material = &sc.materials.at("m");
    gl::RenderSetup rs;
    rs.camera = sc.camera;
    rs.width = rs.height = 64;
    rs.background = sc.background;
    Light sun;
    sun.type = LightType::directional;
    sun.direction = -split->cap.direction;
    sun.color = split->irradiance;
    rs.lights = {sun};
    const gl::Frame f = renderFrame(rs, prods.value(), {it});
    ASSERT_FALSE(f.color.empty());

    // the reference: Lo = albedo / pi E(n) on the whole probe, at each pixel's exact hit
    std::vector<Query> queries;
    std::vector<std::pair<int, int>> pixels;
    for (int j = 0; j < 64; ++j)
        for (int i = 0; i < 64; ++i) {
            const Ray ray = pixelRay(sc.camera, 64, 64, i, j);
            const double t = hitSphere(ray, dvec3(0.0), 1.0);
            if (t < 0) continue;
            const dvec3 n = glm::normalize(ray.o + t * ray.d);
            if (glm::dot(n, -ray.d) < 0.2) continue;  // > 2 pixels inside the silhouette
            queries.push_back({n, -ray.d});
            pixels.push_back({i, j});
        }
    Brdf lambert;
    lambert.albedo = {0.8, 0.8, 0.8};
    IntegrateOptions io;
    io.method = IntegrateMethod::reference;
    auto ref = integrate(prepared.value(), lambert, io, queries);
    ASSERT_TRUE(ref) << ref.error().message;
    double sum2 = 0, worst = 0;
    for (std::size_t k = 0; k < queries.size(); ++k) {
        const float* g = f.color.at(pixels[k].first, pixels[k].second);
        for (int c = 0; c < 3; ++c) {
            const double r = ref->results[k].value[c];
            const double e = (g[c] - r) / r;
            sum2 += e * e;
            worst = std::max(worst, std::abs(e));
        }
    }
    const double rms = std::sqrt(sum2 / (3.0 * queries.size()));
    std::printf("[ sun      ] probe without its sun + the sun as a light vs the whole probe: rms %.4f%%, max %.4f%%\n",
                100 * rms, 100 * worst);
    EXPECT_LT(rms, 0.01);
    EXPECT_LT(worst, 0.02);
}

// ---------------------------------------------------------------- light maps

// A cube's light map baked in a constant probe (radiance 1, cosine
// sampling: E = pi exactly, the convex cube hides no sky from itself) and
// drawn: every pixel of every face is albedo, the faces' edges included,
// where bilinear reads reach into the gutters (undilated, they would be
// black and the edges dark).
TEST(GlLightmap, CubeHasNoSeams) {
    const Image probe = pointSampled(Layout::latlong, 64, 32, [](const dvec3&, double* v) { v[0] = v[1] = v[2] = 1; });
    const scene::Mesh cube = scene::makeCube(1.0);
    reference::LightmapOptions lo;
    lo.size = 48;
    lo.method = IntegrateMethod::cosine;
    lo.samples = 16;
    auto map = reference::bakeLightmap({}, probe, Layout::latlong, {{&cube, glm::dmat4(1.0), nullptr}}, {}, 0, lo);
    ASSERT_TRUE(map) << map.error().message;
    EXPECT_EQ(map->charts, 6);
    // E of a constant probe is pi in each chart's cell (its texels and gutters); the
    // three cells of the 3 x 3 grid no chart uses are 0 but where the dilation reached
    for (int j = 0; j < lo.size; ++j)
        for (int i = 0; i < lo.size; ++i) {
            const int cell = i / (lo.size / 3) + 3 * (j / (lo.size / 3));
            const float v = map->irradiance.at(i, j)[0];
            if (cell < 6 || v != 0.0f) {
                ASSERT_NEAR(v, kPi, 1e-4) << i << "," << j;
            }
        }

    scene::Scene sc;
    sc.camera.position = {2.2, 1.7, 2.6};
    sc.image = {96, 96, 1};
    Material m = diffuse(0.7);
    m.name = "m";
    sc.materials["m"] = m;
    gl::DrawItem it;
    it.mesh = &cube;
    it.material = &sc.materials.at("m");
    it.lightmap = &map->irradiance;
    gl::RenderSetup rs;
    rs.camera = sc.camera;
    rs.width = rs.height = 96;
    rs.background = {scene::BackgroundKind::color, 0.0, {0, 0, 0}};
    rs.aovs = true;
    const gl::Frame f = renderFrame(rs, scene::Products{}, {it});
    ASSERT_FALSE(f.color.empty());
    int covered = 0;
    for (int j = 0; j < 96; ++j)
        for (int i = 0; i < 96; ++i) {
            if (f.mask.at(i, j)[0] < 1.0f) continue;  // the silhouette's pixels blend with the background
            ++covered;
            for (int c = 0; c < 3; ++c) ASSERT_NEAR(f.color.at(i, j)[c], 0.7, 1e-4) << i << "," << j;
        }
    EXPECT_GT(covered, 2000);
}

// ---------------------------------------------------------------- transparency

// Three overlapping quads of known colours and opacities in front of an
// opaque one, seen head-on: each pixel is the analytic blend of the quads
// its ray crosses, far to near, C = k C_quad + (1 - k) C_behind.
struct Quad {
    dvec3 centre;
    double half;
    Rgb color;
    double opacity;
};
const Quad kQuads[] = {
    {{0.0, 0.0, -1.0}, 1.6, {0.2, 0.3, 0.9}, 1.0},   // the opaque back quad
    {{-0.35, 0.25, 0.0}, 0.7, {1.0, 0.1, 0.1}, 0.5},
    {{0.3, 0.2, 0.4}, 0.7, {0.1, 1.0, 0.2}, 0.35},
    {{0.0, -0.3, 0.8}, 0.7, {0.9, 0.9, 0.1}, 0.7},
};

TestScene quadScene(const std::vector<int>& order, scene::TransparencyMode mode) {
    TestScene s;
    s.size = 96;
    s.camera.position = {0, 0, 5};
    s.camera.target = {0, 0, 0};
    s.transparency = mode;
    for (int k : order) {
        const Quad& q = kQuads[k];
        // makePlane lies in y = 0 facing +Y: pitch it to face +Z
        glm::dmat4 m(1.0);
        m[1] = glm::dvec4(0, 0, 1, 0);
        m[2] = glm::dvec4(0, -1, 0, 0);
        m = translate(q.centre) * m;
        Thing t{scene::makePlane(2.0 * q.half), m, flat(q.color, q.opacity)};
        t.closed = false;
        s.things.push_back(std::move(t));
    }
    return s;
}

// The expected colour of pixel (i, j) and how many transparent layers it
// has; -1 layers when the ray passes within 1% of a quad's edge.
int expectedBlend(const TestScene& s, int i, int j, double* rgb) {
    const Ray ray = pixelRay(s.camera, s.size, s.size, i, j);
    double c[3] = {0, 0, 0};
    int layers = 0;
    for (const Quad& q : kQuads) {  // far to near
        const double t = (q.centre.z - ray.o.z) / ray.d.z;
        const dvec3 p = ray.o + t * ray.d;
        const double u = std::abs(p.x - q.centre.x) / q.half, v = std::abs(p.y - q.centre.y) / q.half;
        if (std::abs(u - 1) < 0.02 || std::abs(v - 1) < 0.02) return -1;
        if (u > 1 || v > 1) continue;
        for (int ch = 0; ch < 3; ++ch) c[ch] = q.opacity * q.color[ch] + (1 - q.opacity) * c[ch];
        if (q.opacity < 1) ++layers;
    }
    for (int ch = 0; ch < 3; ++ch) rgb[ch] = c[ch];
    return layers;
}

TEST(GlTransparency, SortedBlendIsTheAnalyticCompositeInAnyFileOrder) {
    const TestScene s = quadScene({0, 1, 2, 3}, scene::TransparencyMode::sorted);
    const Output o = render(s);
    ASSERT_FALSE(o.frame.color.empty());
    int counts[4] = {0, 0, 0, 0};
    for (int j = 0; j < s.size; ++j)
        for (int i = 0; i < s.size; ++i) {
            double e[3];
            const int layers = expectedBlend(s, i, j, e);
            if (layers < 0) continue;
            ++counts[layers];
            for (int ch = 0; ch < 3; ++ch) ASSERT_NEAR(o.frame.color.at(i, j)[ch], e[ch], 1e-5) << i << "," << j;
        }
    for (int k = 1; k < 4; ++k) EXPECT_GT(counts[k], 20) << k << " layers";
    // the file's order does not matter: sorting is the renderer's
    const Output shuffled = render(quadScene({3, 1, 0, 2}, scene::TransparencyMode::sorted));
    EXPECT_EQ(shuffled.frame.color.pixels, o.frame.color.pixels);
    EXPECT_EQ(o.passes.back(), "transparent sorted (3 objects)");
}

// Weighted blended OIT is exact where one transparent layer covers a pixel
// and approximate where several do; the error there is reported.
TEST(GlTransparency, OitIsExactForOneLayerAndReportsItsErrorForMore) {
    const TestScene s = quadScene({2, 0, 3, 1}, scene::TransparencyMode::oit);
    const Output o = render(s);
    ASSERT_FALSE(o.frame.color.empty());
    double worst[4] = {0, 0, 0, 0};
    for (int j = 0; j < s.size; ++j)
        for (int i = 0; i < s.size; ++i) {
            double e[3];
            const int layers = expectedBlend(s, i, j, e);
            if (layers < 0) continue;
            for (int ch = 0; ch < 3; ++ch)
                worst[layers] = std::max(worst[layers], std::abs(double(o.frame.color.at(i, j)[ch]) - e[ch]));
        }
    EXPECT_LT(worst[0], 1e-6);
    EXPECT_LT(worst[1], 1e-5) << "one layer: exact";
    EXPECT_GT(worst[2] + worst[3], 1e-3) << "several layers: the weights stand in for the order";
    std::printf("[ oit      ] max abs error against the sorted composite: 2 layers %.4f, 3 layers %.4f\n", worst[2],
                worst[3]);
    RecordProperty("oit error 2 layers", std::to_string(worst[2]));
    RecordProperty("oit error 3 layers", std::to_string(worst[3]));
}

}  // namespace
}  // namespace ibl::test
