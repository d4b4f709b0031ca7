// Light maps (ibl/scene/lightmap.h atlases, ibl::reference bakeLightmap)
// against ground truth: the atlas maps every chart into its own cell; a
// baked texel of a plane under a sphere is the occluded irradiance the
// library's integrator gives at that texel's point, the point and the
// occlusion (a ray against the analytic sphere) computed here; the lights'
// terms are their closed forms; the gutters are filled.
#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include <glm/geometric.hpp>

#include "ibl/integrate.h"
#include "ibl/io.h"
#include "ibl/reference/reference.h"
#include "ibl/scene/lightmap.h"
#include "ibl/scene/mesh.h"
#include "ibl/synth.h"
#include "test_util.h"

namespace ibl::test {
namespace {

TEST(LightmapAtlas, ChartsGetTheirOwnCells) {
    struct Case {
        const char* name;
        scene::Mesh mesh;
        int charts;
    };
    const Case cases[] = {{"plane", scene::makePlane(2.0, 4), 1},
                          {"cube", scene::makeCube(1.0), 6},
                          {"sphere", scene::makeSphere(1.0, 32), 1},
                          {"teapot", scene::makeTeapot(4), 32}};
    for (const Case& c : cases) {
        auto a = scene::lightmapAtlas(c.mesh, 128);
        ASSERT_TRUE(a) << c.name << ": " << a.error().message;
        EXPECT_EQ(a->charts, c.charts) << c.name;
        const std::vector<scene::LightmapTexel> t = scene::lightmapTexels(c.mesh, *a, glm::dmat4(1.0));
        std::set<std::pair<int, int>> seen;
        for (const auto& x : t) {
            EXPECT_TRUE(seen.insert({x.i, x.j}).second) << c.name << ": texel twice";
            // every texel is at least a gutter away from the image's edges
            EXPECT_GE(x.i, scene::kLightmapGutter) << c.name;
            EXPECT_LT(x.i, 128 - scene::kLightmapGutter) << c.name;
        }
        EXPECT_GT(t.size(), 128u * 128u / 4) << c.name << ": the charts fill the atlas";
    }
    EXPECT_FALSE(scene::lightmapAtlas(scene::makeTeapot(2), 16));  // 32 charts in 16^2 texels
}

// The plane's one chart: texel (i, j) of an N^2 map is the point
// x = ((i + 1/2 - g) / (N - 2g) - 1/2) size, z likewise with j (the plane's
// uv0 runs from (-x, -z) to (+x, +z), lightmap.h's inset of g texels).
TEST(LightmapAtlas, PlaneTexelsAreTheirPoints) {
    const double size = 3.0;
    const int N = 32, g = scene::kLightmapGutter;
    const scene::Mesh plane = scene::makePlane(size, 3);
    auto a = scene::lightmapAtlas(plane, N);
    ASSERT_TRUE(a);
    const auto texels = scene::lightmapTexels(plane, *a, glm::dmat4(1.0));
    EXPECT_EQ(texels.size(), std::size_t((N - 2 * g) * (N - 2 * g)));
    for (const auto& t : texels) {
        EXPECT_NEAR(t.p.x, ((t.i + 0.5 - g) / (N - 2 * g) - 0.5) * size, 1e-6);
        EXPECT_NEAR(t.p.z, ((t.j + 0.5 - g) / (N - 2 * g) - 0.5) * size, 1e-6);
        EXPECT_NEAR(t.p.y, 0.0, 1e-9);
        EXPECT_NEAR(t.n.y, 1.0, 1e-9);
    }
}

double hitSphere(const dvec3& o, const dvec3& d, const dvec3& c, double r) {
    const dvec3 oc = o - c;
    const double b = glm::dot(oc, d);
    const dvec3 q = oc - b * d;
    const double h = r * r - glm::dot(q, q);
    if (h < 0) return -1;
    const double t0 = -b - std::sqrt(h), t1 = -b + std::sqrt(h);
    return t0 > 0 ? t0 : t1 > 0 ? t1 : -1;
}

// A plane (side 3) under a sphere (radius 0.5 at height 0.8), the forest
// probe (sunsky when the Blender probes are not installed), a point light.
TEST(Lightmap, TexelsAreTheOccludedIrradianceAtTheirPoints) {
    Image probe;
    std::string probeName = "forest";
    if (const std::string path = probePath("forest"); !path.empty()) {
        auto img = readProbe(path, Layout::latlong);
        ASSERT_TRUE(img) << img.error().message;
        probe = std::move(img->image);
        for (float& v : probe.pixels) v = std::max(v, 0.0f);  // forest has a few tiny negatives
    } else {
        probeName = "sunsky";
        probe = synthesize(SynthKind::sunsky, synthDefaults(SynthKind::sunsky), Layout::latlong, 256).value();
    }
    const scene::Mesh plane = scene::makePlane(3.0);
    const scene::Mesh sphere = scene::makeSphere(0.5);
    const dvec3 centre(0.2, 0.8, -0.1);
    glm::dmat4 place(1.0);
    place[3] = glm::dvec4(centre, 1.0);
    std::vector<reference::Object> objects = {{&plane, glm::dmat4(1.0), nullptr}, {&sphere, place, nullptr}};
    scene::Light point;
    point.type = scene::LightType::point;
    point.position = {-0.6, 2.0, 0.4};
    point.intensity = 3.0;
    point.shadow = scene::ShadowTechnique::map;
    reference::Setup setup;
    reference::LightmapOptions lo;
    lo.size = 24;
    lo.samples = 1024;
    auto map = reference::bakeLightmap(setup, probe, Layout::latlong, objects, {point}, 0, lo);
    ASSERT_TRUE(map) << map.error().message;
    EXPECT_EQ(map->charts, 1);

    // the oracle at a few texels: its point from the plane's formula, the
    // probe's integral with this file's own occlusion test, the light's closed form
    auto prepared = PreparedProbe::create(probe, Layout::latlong);
    ASSERT_TRUE(prepared);
    const int N = lo.size, g = scene::kLightmapGutter;
    std::vector<Query> queries;
    std::vector<std::pair<int, int>> where;
    std::vector<dvec3> points;
    for (int j = g + 1; j < N - g; j += 4)
        for (int i = g + 2; i < N - g; i += 5) {
            points.push_back({((i + 0.5 - g) / (N - 2 * g) - 0.5) * 3.0, 0.0, ((j + 0.5 - g) / (N - 2 * g) - 0.5) * 3.0});
            queries.push_back({dvec3(0, 1, 0), dvec3(0, 1, 0)});
            where.push_back({i, j});
        }
    IntegrateOptions io;
    io.method = IntegrateMethod::mis;
    io.samples = 16384;
    io.sun = SunMode::off;
    io.replicates = 32;
    io.visibility = [&](std::size_t k, const dvec3& l) {
        return hitSphere(points[k] + dvec3(0, 1e-4, 0), l, centre, 0.5) > 0 ? 0.0 : 1.0;
    };
    auto ref = integrate(prepared.value(), Brdf{}, io, queries);
    ASSERT_TRUE(ref) << ref.error().message;
    int shadowed = 0, occludedSky = 0;
    for (std::size_t k = 0; k < queries.size(); ++k) {
        const dvec3 p = points[k];
        const dvec3 d = point.position - p;
        const double dist = glm::length(d);
        const bool inShadow = hitSphere(p + dvec3(0, 1e-4, 0), d / dist, centre, 0.5) > 0;
        shadowed += inShadow;
        const double eLight = inShadow ? 0.0 : point.intensity / (dist * dist) * (d.y / dist);
        const float* got = map->irradiance.at(where[k].first, where[k].second);
        const float* gotSe = map->stderror.at(where[k].first, where[k].second);
        for (int c = 0; c < 3; ++c) {
            const double expect = kPi * ref->results[k].value[c] + eLight;
            const double se = std::hypot(kPi * ref->results[k].stderror[c], double(gotSe[c]));
            EXPECT_NEAR(got[c], expect, 0.01 * expect + 3.0 * se)
                << probeName << " texel " << where[k].first << "," << where[k].second << " channel " << c;
        }
        // the sphere darkens the sky under it
        const double open = hitSphere(p + dvec3(0, 1e-4, 0), glm::normalize(centre - p), centre, 0.5);
        occludedSky += open > 0 && glm::length(centre - p) < 1.2;
    }
    EXPECT_GT(shadowed, 0) << "some checked texels lie in the light's shadow";
    EXPECT_GT(occludedSky, 0);
    // the gutter is filled: no black texel in the image
    for (float v : map->irradiance.pixels) EXPECT_GT(v, 0.0f);
}

}  // namespace
}  // namespace ibl::test
