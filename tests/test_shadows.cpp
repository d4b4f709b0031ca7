// Light and shadow geometry (ibl/scene/shadows.h) against closed forms:
// shadow volumes are closed, outward surfaces whose volume is the
// projected area times the extrusion; planar projection lands on the plane
// along the light's ray; shadow maps cover their receivers; the GGX lobe's
// normalisation.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <random>
#include <tuple>

#include <glm/geometric.hpp>

#include "ibl/scene/mesh.h"
#include "ibl/scene/scene.h"
#include "ibl/scene/shadows.h"
#include "test_util.h"

namespace ibl::test {
namespace {

using scene::Light;
using scene::LightType;

// Signed volume (divergence theorem) of a closed triangle soup, and whether
// every directed edge has its reverse (positions rounded to 1e-5).
struct Closure {
    double volume = 0;
    bool closed = true;
};
Closure closure(const scene::ShadowVolume& v) {
    Closure c;
    using Key = std::tuple<long, long, long>;
    auto key = [](const glm::vec4& p) {
        return Key{std::lround(p.x * 1e5), std::lround(p.y * 1e5), std::lround(p.z * 1e5)};
    };
    std::map<std::pair<Key, Key>, int> edges;
    for (std::size_t t = 0; t + 2 < v.vertices.size(); t += 3) {
        const dvec3 a(v.vertices[t]), b(v.vertices[t + 1]), d(v.vertices[t + 2]);
        c.volume += glm::dot(a, glm::cross(b, d)) / 6.0;
        for (int k = 0; k < 3; ++k) {
            const Key p = key(v.vertices[t + k]), q = key(v.vertices[t + (k + 1) % 3]);
            if (p == q) continue;
            ++edges[{p, q}];
        }
    }
    for (const auto& [e, n] : edges) {
        auto it = edges.find({e.second, e.first});
        if (it == edges.end() || it->second != n) c.closed = false;
    }
    return c;
}

Light directional(const dvec3& d) {
    Light l;
    l.type = LightType::directional;
    l.direction = glm::normalize(d);
    return l;
}

TEST(ShadowVolume, ClosedMeshGivesAClosedVolumeOfProjectedAreaTimesLength) {
    const scene::Mesh cube = scene::makeCube(1.0);
    const scene::EdgeMesh e = scene::buildEdgeMesh(cube);
    EXPECT_TRUE(e.closed);
    const double L = 3.0;
    for (const dvec3& d : {dvec3(0, -1, 0), dvec3(0.3, -1, 0.2), dvec3(-0.7, -0.4, 0.5)}) {
        const Light l = directional(d);
        const scene::ShadowVolume v = scene::shadowVolume(cube, e, glm::dmat4(1.0), l, 0.0, L);
        const Closure c = closure(v);
        EXPECT_TRUE(c.closed);
        // a unit cube's shadow cross-section along unit d is |dx| + |dy| + |dz|
        const dvec3 u = l.direction;
        EXPECT_NEAR(c.volume, (std::abs(u.x) + std::abs(u.y) + std::abs(u.z)) * L, 1e-4);
    }
}

TEST(ShadowVolume, SphereAndOpenMeshes) {
    // the UV sphere is closed once its seam and pole vertices are welded
    const scene::Mesh sphere = scene::makeSphere(1.0, 32);
    const scene::EdgeMesh es = scene::buildEdgeMesh(sphere);
    EXPECT_TRUE(es.closed);
    const Light l = directional({0.2, -1, 0.1});
    const double L = 4.0;
    const Closure cs = closure(scene::shadowVolume(sphere, es, glm::dmat4(1.0), l, 0.0, L));
    EXPECT_TRUE(cs.closed);
    // the hull's projected area lies between the sphere's (pi) and its circumscribed radius'
    EXPECT_GT(cs.volume, kPi * L * 0.99);
    EXPECT_LT(cs.volume, kPi * L * 1.02);
    // an open plane: a two-sided surface, still a closed volume of area |n.d| L
    const scene::Mesh plane = scene::makePlane(2.0, 3);
    const scene::EdgeMesh ep = scene::buildEdgeMesh(plane);
    EXPECT_FALSE(ep.closed);
    for (const dvec3& d : {dvec3(0.3, -1, 0.2), dvec3(0.3, 1, 0.2)}) {
        const Light ld = directional(d);
        const Closure cp = closure(scene::shadowVolume(plane, ep, glm::dmat4(1.0), ld, 0.0, L));
        EXPECT_TRUE(cp.closed);
        EXPECT_NEAR(cp.volume, 4.0 * std::abs(ld.direction.y) * L, 1e-4);
    }
    // the teapot (open at the lid's rim and the spout) casts a closed volume too
    const scene::Mesh teapot = scene::makeTeapot(4);
    const scene::EdgeMesh et = scene::buildEdgeMesh(teapot);
    const Closure ct = closure(scene::shadowVolume(teapot, et, glm::dmat4(1.0), l, 0.0, L));
    EXPECT_TRUE(ct.closed);
    EXPECT_GT(ct.volume, 0.0);
}

TEST(ShadowVolume, PointLightRaysDiverge) {
    const scene::Mesh cube = scene::makeCube(1.0);
    const scene::EdgeMesh e = scene::buildEdgeMesh(cube);
    Light l;
    l.type = LightType::point;
    l.position = {0.2, 3.0, -0.1};
    const scene::ShadowVolume v = scene::shadowVolume(cube, e, glm::dmat4(1.0), l, 0.0, 2.0);
    EXPECT_TRUE(closure(v).closed);
    EXPECT_GT(closure(v).volume, 2.0);  // wider than the parallel prism of the bottom face
    // at infinity: every far point has w = 0 and points away from the light
    const scene::ShadowVolume inf = scene::shadowVolume(cube, e, glm::dmat4(1.0), l, 0.0, 0.0);
    int far = 0;
    for (const glm::vec4& p : inf.vertices)
        if (p.w == 0.0f) {
            ++far;
            EXPECT_LT(p.y, 0.0f);
        }
    EXPECT_GT(far, 0);
}

TEST(PlanarShadow, ProjectsAlongTheRayOntoThePlane) {
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u(-1, 1);
    glm::dmat4 tilt(1.0);
    tilt[1] = glm::dvec4(glm::normalize(dvec3(0.2, 1, -0.1)), 0);
    tilt[3] = glm::dvec4(0.3, -0.2, 0.1, 1);
    const glm::dvec4 plane = scene::worldPlane(tilt);
    Light point;
    point.type = LightType::point;
    point.position = {0.5, 4.0, 0.2};
    for (const Light& l : {point, directional({0.4, -1, 0.3})})
        for (int k = 0; k < 50; ++k) {
            const dvec3 x(u(rng), 1.5 + u(rng), u(rng));
            const glm::dvec4 y = scene::planarShadowMatrix(plane, l) * glm::dvec4(x, 1.0);
            const dvec3 p = dvec3(y) / y.w;
            EXPECT_NEAR(glm::dot(dvec3(plane), p) + plane.w, 0.0, 1e-9);
            const dvec3 ray = scene::rayDirection(l, x);
            EXPECT_NEAR(glm::length(glm::cross(p - x, ray)), 0.0, 1e-9);
            EXPECT_GT(glm::dot(p - x, ray), 0.0);  // beyond x, away from the light
            const scene::PlanarClip c = scene::planarClip(plane, l);
            EXPECT_GE(glm::dot(c.side, glm::dvec4(x, 1.0)), 0.0);
            EXPECT_GE(glm::dot(c.light, glm::dvec4(x, 1.0)), 0.0);
        }
    // a point below the plane is clipped
    const scene::PlanarClip c = scene::planarClip(plane, point);
    EXPECT_LT(glm::dot(c.side, glm::dvec4(0.3, -5.0, 0.1, 1.0)), 0.0);
    // and one above the point light
    EXPECT_LT(glm::dot(c.light, glm::dvec4(0.5, 6.0, 0.2, 1.0)), 0.0);
}

TEST(ShadowMapFrame, MapsCoverTheReceivers) {
    scene::Bounds b;
    b.add(dvec3(-3, 0, -3));
    b.add(dvec3(3, 1.5, 3));
    const Light d = directional({0.45, -1, 0.3});
    const scene::ShadowMapFrame f = scene::shadowMapFrame(d, b, 512);
    for (int k = 0; k < 8; ++k) {
        const glm::dvec4 c = f.clipFromWorld * glm::dvec4(b.corner(k), 1.0);
        for (int a = 0; a < 3; ++a) EXPECT_LE(std::abs(c[a] / c.w), 1.0) << k;
        const double t = glm::dot(b.corner(k), d.direction);
        EXPECT_GE(t, f.nearT);
        EXPECT_LE(t, f.farT);
    }
}

// integral over the hemisphere of D(h) / 4 max(0, m.l), by quadrature in
// (theta_l, phi) around m = +Z (written here, independent of the closed form)
double ggxLobeQuadrature(double p) {
    const double a = p * p;
    const int n = 20000;
    double s = 0;
    for (int k = 0; k < n; ++k) {
        // theta in [0, pi/2], with a substitution that packs samples near 0
        const double x = (k + 0.5) / n;
        const double th = 0.5 * kPi * x * x, dth = kPi * x / n;
        const dvec3 l(std::sin(th), 0, std::cos(th));
        const dvec3 h = glm::normalize(l + dvec3(0, 0, 1));
        const double a2 = a * a, q = h.z * h.z * (a2 - 1) + 1;
        s += a2 / (kPi * q * q) / 4 * l.z * std::sin(th) * dth * 2 * kPi;
    }
    return s;
}

TEST(GgxLobe, NormalisationMatchesQuadrature) {
    for (double p : {0.2, 0.3, 0.5, 0.7, 0.9, 0.999, 1.0})
        EXPECT_NEAR(scene::ggxLobeIntegral(p), ggxLobeQuadrature(p), 2e-4 * ggxLobeQuadrature(p)) << p;
}

}  // namespace
}  // namespace ibl::test
