// Meshes (ibl/scene/mesh.h): built-in shapes against closed forms (area,
// divergence-theorem volume, enclosure of the exact sphere), winding and
// tangent frames, the Utah teapot (size, orientation of every patch), and the
// glTF / OBJ loaders on files written by the tests.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <numbers>
#include <string>
#include <vector>

#include <glm/geometric.hpp>
#include <nlohmann/json.hpp>

#include "ibl/scene/mesh.h"
#ifndef IBL_TEST_TMP  // CMake defines it; a standalone build of this file uses /tmp
#define IBL_TEST_TMP "/tmp/ibl_test_tmp"
#endif
#include "test_scratch.h"

using namespace ibl;
using namespace ibl::scene;

namespace {
constexpr double kPi = std::numbers::pi;
using dvec3 = glm::dvec3;

dvec3 vertex(const Mesh& m, std::size_t tri, int corner) { return dvec3(m.positions[m.indices[3 * tri + corner]]); }

// cross(b - a, c - a): twice the area along the CCW normal.
dvec3 doubleAreaNormal(const Mesh& m, std::size_t t) {
    const dvec3 a = vertex(m, t, 0);
    return glm::cross(vertex(m, t, 1) - a, vertex(m, t, 2) - a);
}

double surfaceArea(const Mesh& m) {
    double sum = 0;
    for (std::size_t t = 0; t < m.triangleCount(); ++t) sum += 0.5 * glm::length(doubleAreaNormal(m, t));
    return sum;
}

// Divergence theorem with F = x / 3: V = sum over triangles of
// dot(p0, cross(p1, p2)) / 6, positive when the triangles wind CCW seen from
// outside (and independent of the origin only for a closed surface).
double enclosedVolume(const Mesh& m) {
    double sum = 0;
    for (std::size_t t = 0; t < m.triangleCount(); ++t)
        sum += glm::dot(vertex(m, t, 0), glm::cross(vertex(m, t, 1), vertex(m, t, 2))) / 6.0;
    return sum;
}

// The point of triangle abc closest to p (Voronoi regions of the vertices,
// edges and face, in barycentric terms).
dvec3 closestPoint(const dvec3& p, const dvec3& a, const dvec3& b, const dvec3& c) {
    const dvec3 ab = b - a, ac = c - a, ap = p - a;
    const double d1 = glm::dot(ab, ap), d2 = glm::dot(ac, ap);
    if (d1 <= 0 && d2 <= 0) return a;
    const dvec3 bp = p - b;
    const double d3 = glm::dot(ab, bp), d4 = glm::dot(ac, bp);
    if (d3 >= 0 && d4 <= d3) return b;
    const double vc = d1 * d4 - d3 * d2;
    if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + (d1 / (d1 - d3)) * ab;
    const dvec3 cp = p - c;
    const double d5 = glm::dot(ab, cp), d6 = glm::dot(ac, cp);
    if (d6 >= 0 && d5 <= d6) return c;
    const double vb = d5 * d2 - d1 * d6;
    if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + (d2 / (d2 - d6)) * ac;
    const double va = d3 * d6 - d5 * d4;
    if (va <= 0 && d4 - d3 >= 0 && d5 - d6 >= 0) return b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b);
    const double den = 1.0 / (va + vb + vc);
    return a + ab * (vb * den) + ac * (vc * den);
}

// Checks every built-in shape shares: valid, one part with the scene's
// material, uv0 and tangents present, tangent frames orthonormal with
// w = +-1, every vertex normal on the outer side of its triangle
// (dot > 0 with the CCW geometric normal), and the tangent frame agreeing
// with uv0 (T along +u, w * cross(N, T) along -v, i.e. image up). Returns
// the number of zero-area triangles (skipped by the per-triangle checks).
std::size_t checkShape(const Mesh& m) {
    const Status valid = validateMesh(m);
    EXPECT_TRUE(valid.ok()) << (valid.ok() ? "" : valid.error().message);
    EXPECT_EQ(m.parts.size(), 1u);
    if (!m.parts.empty()) {
        EXPECT_EQ(m.parts[0].firstIndex, 0u);
        EXPECT_EQ(m.parts[0].indexCount, m.indices.size());
        EXPECT_EQ(m.parts[0].material, -1);
    }
    EXPECT_EQ(m.uv0.size(), m.positions.size());
    EXPECT_EQ(m.tangents.size(), m.positions.size());
    if (m.uv0.size() != m.positions.size() || m.tangents.size() != m.positions.size()) return 0;
    int badFrames = 0;
    for (std::size_t k = 0; k < m.positions.size(); ++k) {
        const dvec3 n(m.normals[k]), t(m.tangents[k]);
        if (std::fabs(glm::dot(n, t)) > 1e-5 || std::fabs(glm::length(t) - 1) > 1e-5 ||
            std::fabs(m.tangents[k].w) != 1.0f)
            ++badFrames;
    }
    EXPECT_EQ(badFrames, 0);
    std::size_t degenerate = 0, inward = 0, badTangent = 0;
    for (std::size_t t = 0; t < m.triangleCount(); ++t) {
        const dvec3 g = doubleAreaNormal(m, t);
        if (glm::length(g) < 1e-12) {
            ++degenerate;
            continue;
        }
        // uv gradients of the triangle: dP/du and dP/dv
        const auto uv = [&](int c) { return glm::dvec2(m.uv0[m.indices[3 * t + c]]); };
        const glm::dvec2 d1 = uv(1) - uv(0), d2 = uv(2) - uv(0);
        const dvec3 e1 = vertex(m, t, 1) - vertex(m, t, 0), e2 = vertex(m, t, 2) - vertex(m, t, 0);
        const double det = d1.x * d2.y - d1.y * d2.x;
        for (int c = 0; c < 3; ++c) {
            const std::uint32_t v = m.indices[3 * t + c];
            const dvec3 n(m.normals[v]), tan(m.tangents[v]);
            if (glm::dot(n, g) <= 0) ++inward;
            if (std::fabs(det) < 1e-12) continue;
            const dvec3 dPdu = (e1 * d2.y - e2 * d1.y) / det, dPdv = (e2 * d1.x - e1 * d2.x) / det;
            const dvec3 bitangent = double(m.tangents[v].w) * glm::cross(n, tan);
            if (glm::dot(tan, dPdu) <= 0 || glm::dot(bitangent, -dPdv) <= 0) ++badTangent;
        }
    }
    EXPECT_EQ(inward, 0u) << "vertex normals against their triangle's winding";
    EXPECT_EQ(badTangent, 0u) << "tangent frames disagreeing with uv0";
    return degenerate;
}

}  // namespace

// ---------------------------------------------------------------------------
// Sphere

TEST(Sphere, Structure) {
    for (int n : {8, 10, 64}) {
        SCOPED_TRACE(n);
        const Mesh m = makeSphere(1.5, n);
        const int rings = n / 2;
        EXPECT_EQ(m.positions.size(), std::size_t((rings - 1) * (n + 1) + 2 * n));
        EXPECT_EQ(m.triangleCount(), std::size_t(2 * n * (rings - 1)));
        ASSERT_TRUE(m.analyticSphere.has_value());
        EXPECT_EQ(*m.analyticSphere, 1.5);
        EXPECT_EQ(checkShape(m), 0u);  // no degenerate triangles at the poles
        // normals exact: the unit direction of the position
        double worst = 0;
        for (std::size_t k = 0; k < m.positions.size(); ++k)
            worst = std::max(worst, glm::length(dvec3(m.normals[k]) - glm::normalize(dvec3(m.positions[k]))));
        EXPECT_LT(worst, 1e-6);
    }
    EXPECT_EQ(makeSphere(1.0, 3).triangleCount(), makeSphere(1.0, 8).triangleCount());   // raised to 8
    EXPECT_EQ(makeSphere(1.0, 9).triangleCount(), makeSphere(1.0, 10).triangleCount());  // rounded up to even
}

// Every point of every triangle is at distance >= r from the centre (the
// closest point of each triangle, not only its vertices). When n / 2 is odd
// a ring of cells straddles the equator and touches the sphere (the bound is
// tight); when it is even a vertex ring lies on the equator and the nearest
// cells clear it by O(h^2). Tolerance 1e-6 r: float positions carry a
// relative rounding of 6e-8.
TEST(Sphere, TrianglesEncloseTheExactSphere) {
    for (double r : {1.0, 2.5})
        for (int n : {8, 10, 16, 18, 64, 66, 128}) {
            SCOPED_TRACE(std::to_string(r) + " " + std::to_string(n));
            const Mesh m = makeSphere(r, n);
            double nearest = 1e300;
            for (std::size_t t = 0; t < m.triangleCount(); ++t)
                nearest = std::min(
                    nearest, glm::length(closestPoint(dvec3(0.0), vertex(m, t, 0), vertex(m, t, 1), vertex(m, t, 2))));
            EXPECT_GE(nearest, r * (1 - 1e-6));
            if ((n / 2) % 2 == 1) {
                EXPECT_LE(nearest, r * (1 + 1e-6));
            }
        }
}

// The mesh is convex (no vertex in front of any face plane) and lies between
// the exact sphere (radius r, enclosed) and the sphere of its vertices
// (radius k r, k = 1 / cos(pi / n)^2, inscribed), so by monotonicity of area
// and volume for nested convex bodies:
//   4 pi r^2 <= A <= 4 pi (k r)^2,   4/3 pi r^3 <= V <= 4/3 pi (k r)^3,
// with 1e-6 relative slack for float positions. Both bounds tend to the
// exact values as (pi / n)^2.
TEST(Sphere, AreaAndVolumeBetweenNestedSpheres) {
    for (int n : {8, 16, 32, 64}) {
        SCOPED_TRACE(n);
        const double r = 1.25, k = 1.0 / std::pow(std::cos(kPi / n), 2);
        const Mesh m = makeSphere(r, n);
        if (n <= 32) {
            std::size_t inFront = 0;
            for (std::size_t t = 0; t < m.triangleCount(); ++t) {
                const dvec3 g = glm::normalize(doubleAreaNormal(m, t));
                const double d = glm::dot(g, vertex(m, t, 0));
                for (const glm::vec3& p : m.positions)
                    if (glm::dot(g, dvec3(p)) > d + 1e-6) ++inFront;
            }
            EXPECT_EQ(inFront, 0u);
        }
        const double a = surfaceArea(m), v = enclosedVolume(m);
        EXPECT_GE(a, 4 * kPi * r * r * (1 - 1e-6));
        EXPECT_LE(a, 4 * kPi * std::pow(k * r, 2) * (1 + 1e-6));
        EXPECT_GE(v, 4.0 / 3.0 * kPi * std::pow(r, 3) * (1 - 1e-6));
        EXPECT_LE(v, 4.0 / 3.0 * kPi * std::pow(k * r, 3) * (1 + 1e-6));
    }
}

// ---------------------------------------------------------------------------
// Plane, cube, torus

TEST(Plane, AreaNormalsAndUv) {
    for (int cells : {1, 3}) {
        const Mesh m = makePlane(2.0, cells);
        EXPECT_EQ(m.positions.size(), std::size_t((cells + 1) * (cells + 1)));
        EXPECT_EQ(m.triangleCount(), std::size_t(2 * cells * cells));
        EXPECT_EQ(checkShape(m), 0u);
        EXPECT_NEAR(surfaceArea(m), 4.0, 1e-12);
        for (std::size_t t = 0; t < m.triangleCount(); ++t) {
            const dvec3 g = glm::normalize(doubleAreaNormal(m, t));
            EXPECT_NEAR(g.y, 1.0, 1e-12);
        }
        for (std::size_t k = 0; k < m.positions.size(); ++k) {
            EXPECT_EQ(m.positions[k].y, 0.0f);
            EXPECT_EQ(m.normals[k], glm::vec3(0, 1, 0));
            // uv (0, 0) at (-x, -z), (1, 1) at (+x, +z)
            EXPECT_FLOAT_EQ(m.uv0[k].x, (m.positions[k].x + 1.0f) / 2.0f);
            EXPECT_FLOAT_EQ(m.uv0[k].y, (m.positions[k].z + 1.0f) / 2.0f);
        }
    }
}

TEST(Cube, TwentyFourVerticesAreaVolumeFlatNormals) {
    const double s = 1.5;
    const Mesh m = makeCube(s);
    EXPECT_EQ(m.positions.size(), 24u);
    EXPECT_EQ(m.triangleCount(), 12u);
    EXPECT_EQ(checkShape(m), 0u);
    EXPECT_NEAR(surfaceArea(m), 6 * s * s, 1e-12);
    EXPECT_NEAR(enclosedVolume(m), s * s * s, 1e-12);
    for (std::size_t t = 0; t < m.triangleCount(); ++t) {
        const dvec3 g = glm::normalize(doubleAreaNormal(m, t));
        for (int c = 0; c < 3; ++c) EXPECT_NEAR(glm::dot(g, dvec3(m.normals[m.indices[3 * t + c]])), 1.0, 1e-12);
        // flat faces at distance s / 2 from the centre
        EXPECT_NEAR(glm::dot(g, vertex(m, t, 0)), s / 2, 1e-12);
    }
}

// The torus mesh is inscribed (vertices on the exact surface, planar
// trapezoid cells), so it loses area and volume at second order in the
// angular steps dphi = 2 pi / n (around Y) and dpsi = 2 pi / (n / 2) (around
// the tube): chord factors sin(x / 2) / (x / 2) ~ 1 - x^2 / 24 on both edge
// families and the cos(dphi / 2) tilt of the cells give a relative loss below
// (dphi^2 + dpsi^2) / 8 (area) and (dphi^2 + dpsi^2) / 4 (volume, which also
// loses the profile polygon's segments). The tests check those bounds and the
// second-order rate: doubling n divides the error by 4 (within 10 %).
TEST(Torus, AreaAndVolumeConvergeToClosedForms) {
    const double R = 1.0, r = 0.3;
    const double area0 = 4 * kPi * kPi * R * r, volume0 = 2 * kPi * kPi * R * r * r;
    double lastArea = 0, lastVolume = 0;
    for (int n : {48, 96, 192}) {
        SCOPED_TRACE(n);
        const Mesh m = makeTorus(R, r, n);
        EXPECT_EQ(m.triangleCount(), std::size_t(n * (n / 2) * 2));
        EXPECT_EQ(checkShape(m), 0u);
        const double dphi = 2 * kPi / n, dpsi = 4 * kPi / n, step2 = dphi * dphi + dpsi * dpsi;
        const double areaErr = surfaceArea(m) / area0 - 1, volumeErr = enclosedVolume(m) / volume0 - 1;
        EXPECT_LT(areaErr, 0);
        EXPECT_GT(areaErr, -step2 / 8);
        EXPECT_LT(volumeErr, 0);
        EXPECT_GT(volumeErr, -step2 / 4);
        if (lastArea != 0) {
            EXPECT_NEAR(lastArea / areaErr, 4.0, 0.4);
            EXPECT_NEAR(lastVolume / volumeErr, 4.0, 0.4);
        }
        lastArea = areaErr;
        lastVolume = volumeErr;
    }
    // around +Y: y within the tube, x and z out to major + minor
    const Mesh m = makeTorus(R, r, 64);
    float maxY = 0, maxX = 0;
    for (const glm::vec3& p : m.positions) {
        maxY = std::max(maxY, std::fabs(p.y));
        maxX = std::max(maxX, std::fabs(p.x));
    }
    EXPECT_NEAR(maxY, r, 1e-6);
    EXPECT_NEAR(maxX, R + r, 1e-6);
}

// ---------------------------------------------------------------------------
// Teapot

namespace {
struct Box {
    glm::vec3 lo{1e30f}, hi{-1e30f};
};
Box bounds(const Mesh& m) {
    Box b;
    for (const glm::vec3& p : m.positions) {
        b.lo = glm::min(b.lo, p);
        b.hi = glm::max(b.hi, p);
    }
    return b;
}

// Any hit of the ray o + t d (t > 1e-9) with the mesh (Moller-Trumbore).
bool hitsMesh(const Mesh& m, const dvec3& o, const dvec3& d) {
    for (std::size_t t = 0; t < m.triangleCount(); ++t) {
        const dvec3 a = vertex(m, t, 0), e1 = vertex(m, t, 1) - a, e2 = vertex(m, t, 2) - a;
        const dvec3 p = glm::cross(d, e2);
        const double det = glm::dot(e1, p);
        if (std::fabs(det) < 1e-18) continue;
        const dvec3 s = o - a;
        const double u = glm::dot(s, p) / det;
        if (u < 0 || u > 1) continue;
        const dvec3 q = glm::cross(s, e1);
        const double v = glm::dot(d, q) / det;
        if (v < 0 || u + v > 1) continue;
        if (glm::dot(e2, q) / det > 1e-9) return true;
    }
    return false;
}

// Directions of the hemisphere around n: a Fibonacci spiral in cos(theta).
std::vector<dvec3> hemisphere(const dvec3& n, int count) {
    const dvec3 a = std::fabs(n.x) < 0.9 ? dvec3(1, 0, 0) : dvec3(0, 1, 0);
    const dvec3 t = glm::normalize(glm::cross(a, n)), b = glm::cross(n, t);
    std::vector<dvec3> out;
    const double golden = kPi * (3 - std::sqrt(5.0));
    for (int k = 0; k < count; ++k) {
        const double z = (k + 0.5) / count, s = std::sqrt(1 - z * z), phi = golden * k;
        out.push_back(s * std::cos(phi) * t + s * std::sin(phi) * b + z * n);
    }
    return out;
}
}  // namespace

// From 6 quads per patch side on, every vertex normal is on the outer side of
// its triangles (coarser, the spout's rolled mouth folds flat triangles over).
TEST(Teapot, FramesAndWinding) {
    for (int s : {6, 10, 16}) {
        SCOPED_TRACE(s);
        // the collapsed edges of the 4 lid-top and 4 bottom patches: s zero-area triangles each
        EXPECT_EQ(checkShape(makeTeapot(s)), std::size_t(8 * s));
    }
}

TEST(Teapot, CountsSizeAndSpout) {
    for (int s : {1, 4, 10}) {
        SCOPED_TRACE(s);
        const Mesh m = makeTeapot(s);
        EXPECT_EQ(m.triangleCount(), std::size_t(32 * s * s * 2));
        EXPECT_EQ(m.positions.size(), std::size_t(32 * (s + 1) * (s + 1)));  // a grid per patch
        EXPECT_TRUE(validateMesh(m).ok());
        const Box b = bounds(m);
        EXPECT_EQ(b.lo.y, 0.0f);
        EXPECT_EQ(b.hi.y, 1.0f);
        EXPECT_GT(b.hi.x, -b.lo.x);  // the spout (+X) reaches further than the handle
        // Patch corners lie on the surface, and a Bezier patch lies in its control points' hull: the
        // spout's mouth has the corner (3.3, 0, 2.4) and no control point beyond x = 3.525; the
        // handle's outer corner is at x = -3 with no control point beyond; the body's widest ring
        // (radius 2 on the axes, a patch edge) bounds z.
        EXPECT_GE(b.hi.x, float(3.3 / 3.15));
        EXPECT_LE(b.hi.x, float(3.525 / 3.15));
        EXPECT_FLOAT_EQ(b.lo.x, float(-3.0 / 3.15));
        EXPECT_FLOAT_EQ(b.hi.z, float(2.0 / 3.15));
        EXPECT_FLOAT_EQ(b.lo.z, float(-2.0 / 3.15));
    }
    EXPECT_EQ(makeTeapot(0).triangleCount(), makeTeapot(1).triangleCount());  // raised to 1
}

// The knob's apex and the bottom's centre: the axis normal.
TEST(Teapot, PolesGetTheAxisNormal) {
    const Mesh m = makeTeapot(6);
    int top = 0, bottom = 0;
    for (std::size_t k = 0; k < m.positions.size(); ++k) {
        const glm::vec3& p = m.positions[k];
        if (p.x != 0 || p.z != 0) continue;
        if (p.y == 1.0f) {
            EXPECT_EQ(m.normals[k], glm::vec3(0, 1, 0));
            ++top;
        } else if (p.y == 0.0f) {
            EXPECT_EQ(m.normals[k], glm::vec3(0, -1, 0));
            ++bottom;
        }
    }
    EXPECT_EQ(top, 4 * 7);  // the collapsed edge of each of 4 patches, 7 vertices each
    EXPECT_EQ(bottom, 4 * 7);
}

// Each patch faces outwards: from a point just off the surface on the
// normal's side, more rays (of a hemisphere around the normal) escape to
// infinity than from the point on the other side, at most of 9 samples per
// patch. An independent oracle of orientation (no use of the data's patch
// order or of any reference point).
TEST(Teapot, EveryPatchFacesOutwards) {
    const int s = 6, side = s + 1;
    const Mesh m = makeTeapot(s);
    for (int patch = 0; patch < 32; ++patch) {
        int outward = 0;
        for (int r : {1, 3, 5})
            for (int c : {1, 3, 5}) {
                const std::size_t k = std::size_t(patch) * side * side + r * side + c;
                const dvec3 p(m.positions[k]), n(m.normals[k]);
                int escaped[2] = {0, 0};
                for (int sign : {0, 1}) {
                    const dvec3 dir = sign == 0 ? n : -n;
                    for (const dvec3& d : hemisphere(dir, 24))
                        if (!hitsMesh(m, p + 1e-4 * dir, d)) ++escaped[sign];
                }
                if (escaped[0] > escaped[1]) ++outward;
            }
        EXPECT_GE(outward, 5) << "patch " << patch;
    }
}

// The 32 patches nearly close the teapot (gaps: between lid and rim, the
// spout's mouth; the handle and spout ends sink into the body), so the
// divergence-theorem volume is nearly origin-independent and must be
// positive and plausible: above the cylinder of radius 1.4, z in [0.15, 2.4]
// the body certainly contains (data units), below the bounding box; and it
// converges at second order with the tessellation.
TEST(Teapot, VolumePositivePlausibleConverging) {
    std::vector<double> v;
    for (int s : {4, 8, 16, 32}) v.push_back(enclosedVolume(makeTeapot(s)));
    const double unit3 = std::pow(3.15, 3);
    const double inner = kPi * 1.4 * 1.4 * 2.25 / unit3, box = (3.525 + 3.0) * 4.0 * 3.15 / unit3;
    for (double x : v) {
        EXPECT_GT(x, inner);
        EXPECT_LT(x, box);
    }
    const double d1 = v[1] - v[0], d2 = v[2] - v[1], d3 = v[3] - v[2];
    EXPECT_GT(d1, 0);  // mostly convex with vertices on the surface: the volume grows with the tessellation
    EXPECT_GT(d2, 0);
    EXPECT_NEAR(d1 / d2, 4.0, 0.6);
    EXPECT_NEAR(d2 / d3, 4.0, 0.6);  // measured: 0.7982, 0.8216, 0.8276, 0.8291 (limit ~0.8295 height^3)
}

// ---------------------------------------------------------------------------
// Files

namespace {

std::string base64(const std::vector<unsigned char>& bytes) {
    static constexpr char kDigits[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    std::string out;
    for (std::size_t k = 0; k < bytes.size(); k += 3) {
        const std::uint32_t b0 = bytes[k], b1 = k + 1 < bytes.size() ? bytes[k + 1] : 0,
                            b2 = k + 2 < bytes.size() ? bytes[k + 2] : 0;
        const std::uint32_t v = (b0 << 16) | (b1 << 8) | b2;
        out += kDigits[(v >> 18) & 63];
        out += kDigits[(v >> 12) & 63];
        out += k + 1 < bytes.size() ? kDigits[(v >> 6) & 63] : '=';
        out += k + 2 < bytes.size() ? kDigits[v & 63] : '=';
    }
    return out;
}

template <class T>
void append(std::vector<unsigned char>& out, const std::vector<T>& values) {
    const std::size_t at = out.size();
    out.resize(at + values.size() * sizeof(T));
    std::memcpy(out.data() + at, values.data(), values.size() * sizeof(T));
    while (out.size() % 4) out.push_back(0);
}

// A 2 x 1 24-bit BMP (bottom-up rows of BGR, padded to 4 bytes).
std::vector<unsigned char> bmp2x1(const std::array<unsigned char, 6>& rgbRgb) {
    std::vector<unsigned char> f(54 + 8, 0);
    const auto u32 = [&](std::size_t at, std::uint32_t v) { std::memcpy(&f[at], &v, 4); };
    f[0] = 'B';
    f[1] = 'M';
    u32(2, std::uint32_t(f.size()));
    u32(10, 54);
    u32(14, 40);
    u32(18, 2);  // width
    u32(22, 1);  // height
    f[26] = 1;   // planes
    f[28] = 24;  // bits per pixel
    u32(34, 8);  // image bytes
    for (int i = 0; i < 2; ++i)
        for (int c = 0; c < 3; ++c) f[54 + 3 * i + c] = rgbRgb[3 * i + (2 - c)];
    return f;
}

double srgbEotf(double c) { return c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4); }

constexpr std::array<unsigned char, 6> kTexels = {0, 128, 255, 255, 64, 10};

// A unit quad in z = 0 (CCW seen from +Z) as three primitives (ushort
// indices with NORMAL, TEXCOORD_0, TANGENT and material 0; ubyte indices,
// POSITION only, material 1; uint indices with NORMAL, no material), drawn
// by two nodes: node 1 (scale 2) under node 0 (translation (10, 0, 0)), and
// node 2 mirroring x (scale (-1, 1, 1), translation (0, 5, 0)).
struct GltfFixture {
    nlohmann::json doc;
    std::vector<unsigned char> bin;
};

GltfFixture quadGltf() {
    GltfFixture f;
    append(f.bin, std::vector<float>{0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0});              // 0: positions
    append(f.bin, std::vector<float>{0, 0, 1, 0, 0, 1, 0, 0, 1, 0, 0, 1});              // 48: normals
    append(f.bin, std::vector<float>{0, 1, 1, 1, 1, 0, 0, 0});                          // 96: uv (v down)
    append(f.bin, std::vector<float>{1, 0, 0, 1, 1, 0, 0, 1, 1, 0, 0, 1, 1, 0, 0, 1});  // 128: tangents
    append(f.bin, std::vector<std::uint16_t>{0, 1, 2, 0, 2, 3});                        // 192
    append(f.bin, std::vector<std::uint8_t>{0, 1, 2, 0, 2, 3});                         // 204
    append(f.bin, std::vector<std::uint32_t>{0, 1, 2, 0, 2, 3});                        // 212
    using nlohmann::json;
    const auto view = [](int offset, int length) {
        return json{{"buffer", 0}, {"byteOffset", offset}, {"byteLength", length}};
    };
    const auto accessor = [](int bufferView, int type, int count, const char* kind) {
        return json{{"bufferView", bufferView}, {"componentType", type}, {"count", count}, {"type", kind}};
    };
    f.doc = {
        {"asset", {{"version", "2.0"}}},
        {"scene", 0},
        {"scenes", {{{"nodes", {0, 2}}}}},
        {"nodes",
         {{{"translation", {10, 0, 0}}, {"children", {1}}},
          {{"mesh", 0}, {"scale", {2, 2, 2}}},
          {{"mesh", 0}, {"scale", {-1, 1, 1}}, {"translation", {0, 5, 0}}}}},
        {"meshes",
         {{{"name", "quad"},
           {"primitives",
            {{{"attributes", {{"POSITION", 0}, {"NORMAL", 1}, {"TEXCOORD_0", 2}, {"TANGENT", 3}}},
              {"indices", 4},
              {"material", 0}},
             {{"attributes", {{"POSITION", 0}}}, {"indices", 5}, {"material", 1}},
             {{"attributes", {{"POSITION", 0}, {"NORMAL", 1}}}, {"indices", 6}}}}}}},
        {"accessors",
         {accessor(0, 5126, 4, "VEC3"), accessor(1, 5126, 4, "VEC3"), accessor(2, 5126, 4, "VEC2"),
          accessor(3, 5126, 4, "VEC4"), accessor(4, 5123, 6, "SCALAR"), accessor(5, 5121, 6, "SCALAR"),
          accessor(6, 5125, 6, "SCALAR")}},
        {"bufferViews",
         {view(0, 48), view(48, 48), view(96, 32), view(128, 64), view(192, 12), view(204, 6), view(212, 24)}},
        {"buffers", {{{"byteLength", f.bin.size()}}}},
        {"materials",
         {{{"name", "red"},
           {"pbrMetallicRoughness",
            {{"baseColorFactor", {1.0, 0.5, 0.25, 1.0}},
             {"metallicFactor", 0.25},
             {"roughnessFactor", 0.75},
             {"baseColorTexture", {{"index", 0}}},
             {"metallicRoughnessTexture", {{"index", 1}}}}},
           {"emissiveFactor", {0.1, 0.2, 0.3}},
           {"doubleSided", true}},
          {{"name", "plain"}}}},
        {"textures", {{{"source", 0}}, {{"source", 0}}}},
        {"images", {{{"uri", "data:image/bmp;base64," + base64(bmp2x1(kTexels))}}}},
    };
    return f;
}

void writeText(const std::string& path, const std::string& text) {
    std::ofstream out(path, std::ios::binary);
    out << text;
}

std::string gltfText(GltfFixture f) {
    f.doc["buffers"][0]["uri"] = "data:application/octet-stream;base64," + base64(f.bin);
    return f.doc.dump();
}

std::string glbBytes(const GltfFixture& f) {
    std::string json = f.doc.dump();
    while (json.size() % 4) json += ' ';
    std::vector<unsigned char> bin = f.bin;
    while (bin.size() % 4) bin.push_back(0);
    std::string out;
    const auto u32 = [&](std::uint32_t v) { out.append(reinterpret_cast<const char*>(&v), 4); };
    out += "glTF";
    u32(2);
    u32(std::uint32_t(12 + 8 + json.size() + 8 + bin.size()));
    u32(std::uint32_t(json.size()));
    out += "JSON";
    out += json;
    u32(std::uint32_t(bin.size()));
    out += std::string("BIN\0", 4);
    out.append(reinterpret_cast<const char*>(bin.data()), bin.size());
    return out;
}

void expectOneLineError(const Result<Mesh>& r, const std::string& path, const std::string& part) {
    ASSERT_FALSE(r.ok()) << path;
    const std::string& msg = r.error().message;
    EXPECT_EQ(msg.rfind(path + ": ", 0), 0u) << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
    EXPECT_NE(msg.find(part), std::string::npos) << msg;
}

class MeshFiles : public test::ScratchDirTest {
protected:
    MeshFiles() : ScratchDirTest("mesh") {}
};

void checkQuadScene(const Mesh& m) {
    ASSERT_TRUE(validateMesh(m).ok());
    ASSERT_EQ(m.positions.size(), 24u);  // 2 nodes x 3 primitives x 4 vertices
    ASSERT_EQ(m.parts.size(), 6u);
    EXPECT_EQ(m.parts[0].material, 0);
    EXPECT_EQ(m.parts[1].material, 1);
    EXPECT_EQ(m.parts[2].material, -1);
    const glm::vec3 quad[4] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
    for (int prim = 0; prim < 3; ++prim)
        for (int k = 0; k < 4; ++k) {
            // node 1: translation (10, 0, 0) o scale 2; node 2: (-x, y + 5, z)
            EXPECT_EQ(m.positions[4 * prim + k], glm::vec3(10, 0, 0) + 2.0f * quad[k]);
            EXPECT_EQ(m.positions[12 + 4 * prim + k], glm::vec3(-quad[k].x, quad[k].y + 5, quad[k].z));
        }
    for (std::size_t k = 0; k < m.positions.size(); ++k)  // given or computed, through the inverse transpose
        EXPECT_NEAR(glm::distance(m.normals[k], glm::vec3(0, 0, 1)), 0, 1e-6) << k;
    for (std::size_t t = 0; t < m.triangleCount(); ++t)  // the mirrored node's triangles flipped to stay CCW
        EXPECT_GT(glm::normalize(doubleAreaNormal(m, t)).z, 0.999) << t;
    ASSERT_EQ(m.uv0.size(), 24u);  // one primitive has TEXCOORD_0: all vertices get uv0 (0 where absent)
    EXPECT_EQ(m.uv0[2], glm::vec2(1, 0));
    EXPECT_TRUE(m.tangents.empty());  // not every primitive has TANGENT
    ASSERT_EQ(m.materials.size(), 2u);
    const MeshMaterial& red = m.materials[0];
    EXPECT_EQ(red.name, "red");
    EXPECT_EQ(red.baseColorFactor, (std::array<double, 4>{1.0, 0.5, 0.25, 1.0}));
    EXPECT_EQ(red.metallicFactor, 0.25);
    EXPECT_EQ(red.roughnessFactor, 0.75);
    EXPECT_EQ(red.emissiveFactor, (std::array<double, 3>{0.1, 0.2, 0.3}));
    EXPECT_TRUE(red.doubleSided);
    EXPECT_EQ(m.materials[1].name, "plain");
    EXPECT_EQ(m.materials[1].baseColorTexture, -1);
    EXPECT_EQ(m.materials[1].metallicFactor, 1.0);
    // one image, used as sRGB base colour and as linear metallic-roughness: two textures
    ASSERT_EQ(m.textures.size(), 2u);
    ASSERT_GE(red.baseColorTexture, 0);
    ASSERT_GE(red.metallicRoughnessTexture, 0);
    const Image& srgb = m.textures[red.baseColorTexture];
    const Image& lin = m.textures[red.metallicRoughnessTexture];
    for (const Image* img : {&srgb, &lin}) {
        ASSERT_EQ(img->width, 2);
        ASSERT_EQ(img->height, 1);
        ASSERT_EQ(img->channels, 4);
    }
    for (int i = 0; i < 2; ++i) {
        for (int c = 0; c < 3; ++c) {
            const double e = kTexels[3 * i + c] / 255.0;
            EXPECT_NEAR(srgb.at(i, 0)[c], srgbEotf(e), 1e-7) << i << " " << c;
            EXPECT_NEAR(lin.at(i, 0)[c], e, 1e-7) << i << " " << c;
        }
        EXPECT_EQ(srgb.at(i, 0)[3], 1.0f);
        EXPECT_EQ(lin.at(i, 0)[3], 1.0f);
    }
}

}  // namespace

TEST_F(MeshFiles, GltfEmbeddedBuffer) {
    writeText(path("quad.gltf"), gltfText(quadGltf()));
    const Result<Mesh> m = loadMesh(path("quad.gltf"));
    ASSERT_TRUE(m.ok()) << m.error().message;
    checkQuadScene(m.value());
}

TEST_F(MeshFiles, GlbBinaryChunk) {
    writeText(path("quad.glb"), glbBytes(quadGltf()));
    const Result<Mesh> m = loadMesh(path("quad.glb"));
    ASSERT_TRUE(m.ok()) << m.error().message;
    checkQuadScene(m.value());
}

// Every primitive with TANGENT: tangents kept, w flipped by the mirroring node.
TEST_F(MeshFiles, GltfTangentsThroughAMirror) {
    GltfFixture f = quadGltf();
    auto& prims = f.doc["meshes"][0]["primitives"];
    prims = nlohmann::json::array({prims[0]});  // the first primitive only
    writeText(path("t.gltf"), gltfText(f));
    const Result<Mesh> m = loadMesh(path("t.gltf"));
    ASSERT_TRUE(m.ok()) << m.error().message;
    ASSERT_EQ(m->tangents.size(), 8u);
    for (int k = 0; k < 4; ++k) {
        EXPECT_EQ(m->tangents[k], glm::vec4(1, 0, 0, 1));
        EXPECT_EQ(m->tangents[4 + k], glm::vec4(-1, 0, 0, -1));
    }
}

TEST_F(MeshFiles, ObjWithMtlAndComputedNormals) {
    writeText(path("quad.mtl"), "newmtl paint\nKd 0.5 0.25 0.125\nPr 0.3\n\nnewmtl metal\nKd 0.9 0.9 0.9\nPm 1\n");
    writeText(path("quad.obj"),
              "mtllib quad.mtl\n"
              "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 -1\nv 1 0 -1\n"
              "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n"
              "usemtl paint\nf 1/1 2/2 3/3\nf 1/1 3/3 4/4\n"
              "usemtl metal\nf 1/1 2/2 6/3\n");
    const Result<Mesh> r = loadMesh(path("quad.obj"));
    ASSERT_TRUE(r.ok()) << r.error().message;
    const Mesh& m = r.value();
    EXPECT_EQ(m.triangleCount(), 3u);
    ASSERT_EQ(m.parts.size(), 2u);
    EXPECT_EQ(m.parts[0].indexCount, 6u);
    ASSERT_EQ(m.materials.size(), 2u);
    EXPECT_EQ(m.materials[m.parts[0].material].name, "paint");
    const MeshMaterial& paint = m.materials[m.parts[0].material];
    EXPECT_NEAR(paint.baseColorFactor[0], 0.5, 1e-7);
    EXPECT_NEAR(paint.baseColorFactor[1], 0.25, 1e-7);
    EXPECT_NEAR(paint.baseColorFactor[2], 0.125, 1e-7);
    EXPECT_EQ(paint.baseColorFactor[3], 1.0);
    EXPECT_NEAR(paint.roughnessFactor, 0.3, 1e-7);
    EXPECT_EQ(paint.metallicFactor, 0.0);  // no Pm: a dielectric
    const MeshMaterial& metal = m.materials[m.parts[1].material];
    EXPECT_EQ(metal.metallicFactor, 1.0);
    EXPECT_EQ(metal.roughnessFactor, 1.0);  // no Pr
    ASSERT_EQ(m.uv0.size(), m.positions.size());
    EXPECT_TRUE(m.tangents.empty());
    for (std::size_t k = 0; k < m.positions.size(); ++k) {
        const glm::vec3& p = m.positions[k];
        if (p == glm::vec3(1, 1, 0)) {
            EXPECT_EQ(m.uv0[k], glm::vec2(1, 0));  // vt 1 1, v flipped
        }
        if (p.z == 0 && p.y > 0) {
            EXPECT_NEAR(glm::distance(m.normals[k], glm::vec3(0, 0, 1)), 0, 1e-6);
        }
    }
    // area-weighted over the faces sharing a position: the origin is in both quad triangles (+Z, area
    // 1/2 each) and the metal one (+Y, area 1/2); (1, 0, 0) in one quad triangle and the metal one
    int shared = 0;
    for (std::size_t k = 0; k < m.positions.size(); ++k) {
        if (m.positions[k] == glm::vec3(0, 0, 0)) {
            EXPECT_NEAR(glm::distance(m.normals[k], glm::normalize(glm::vec3(0, 1, 2))), 0, 1e-6);
            ++shared;
        }
        if (m.positions[k] == glm::vec3(1, 0, 0)) {
            EXPECT_NEAR(glm::distance(m.normals[k], glm::normalize(glm::vec3(0, 1, 1))), 0, 1e-6);
            ++shared;
        }
    }
    EXPECT_EQ(shared, 2);  // welded: one vertex each (same position, uv and computed normal)
}

TEST_F(MeshFiles, ObjPolygonsTriangulated) {
    writeText(path("poly.obj"), "v 0 0 0\nv 2 0 0\nv 2 1 0\nv 1 2 0\nv 0 1 0\nf 1 2 3 4 5\nf 1 2 3 4\n");
    const Result<Mesh> r = loadMesh(path("poly.obj"));
    ASSERT_TRUE(r.ok()) << r.error().message;
    EXPECT_EQ(r->triangleCount(), 3u + 2u);
    EXPECT_NEAR(surfaceArea(r.value()), 3.0 + 2.5, 1e-6);  // shoelace areas of the pentagon and the quad
    for (std::size_t t = 0; t < r->triangleCount(); ++t) EXPECT_GT(doubleAreaNormal(r.value(), t).z, 0);
}

TEST_F(MeshFiles, ObjWithNormalsNoMtl) {
    writeText(path("n.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 2\nf 1//1 2//1 3//1\n");
    const Result<Mesh> r = loadMesh(path("n.obj"));
    ASSERT_TRUE(r.ok()) << r.error().message;
    EXPECT_EQ(r->triangleCount(), 1u);
    EXPECT_TRUE(r->materials.empty());
    EXPECT_EQ(r->parts[0].material, -1);
    EXPECT_TRUE(r->uv0.empty());
    for (const glm::vec3& n : r->normals) EXPECT_EQ(n, glm::vec3(0, 0, 1));  // normalised
}

TEST_F(MeshFiles, BadFilesGiveOneLineErrors) {
    EXPECT_EQ(loadMesh("x.ply").error().message,
              "x.ply: unsupported mesh format '.ply' (expected .gltf, .glb or .obj)");
    expectOneLineError(loadMesh(path("none.gltf")), path("none.gltf"), "cannot open");
    expectOneLineError(loadMesh(path("none.obj")), path("none.obj"), "cannot open");

    const std::string text = gltfText(quadGltf());
    writeText(path("truncated.gltf"), text.substr(0, text.size() / 2));
    expectOneLineError(loadMesh(path("truncated.gltf")), path("truncated.gltf"), "");

    GltfFixture missing = quadGltf();
    missing.doc["buffers"][0]["uri"] = "missing.bin";
    writeText(path("missing.gltf"), missing.doc.dump());
    expectOneLineError(loadMesh(path("missing.gltf")), path("missing.gltf"), "missing.bin");

    GltfFixture lines = quadGltf();
    lines.doc["meshes"][0]["primitives"][0]["mode"] = 1;
    writeText(path("lines.gltf"), gltfText(lines));
    expectOneLineError(loadMesh(path("lines.gltf")), path("lines.gltf"), "mesh 'quad' primitive 0 has mode LINES");

    GltfFixture far = quadGltf();
    far.doc["accessors"][4]["count"] = 100;  // past its bufferView
    writeText(path("far.gltf"), gltfText(far));
    expectOneLineError(loadMesh(path("far.gltf")), path("far.gltf"), "indices (accessor 4)");

    GltfFixture cycle = quadGltf();
    cycle.doc["nodes"][1]["children"] = {0};
    writeText(path("cycle.gltf"), gltfText(cycle));
    expectOneLineError(loadMesh(path("cycle.gltf")), path("cycle.gltf"), "node 0 is its own ancestor");

    writeText(path("junk.glb"), std::string("glTF\2\0\0\0\xff\xff\0\0junkjunk", 20));
    expectOneLineError(loadMesh(path("junk.glb")), path("junk.glb"), "");

    writeText(path("bad.obj"), "v 0 0 0\nv 1 0 0\nf 1 2 9\n");
    expectOneLineError(loadMesh(path("bad.obj")), path("bad.obj"), "");
    writeText(path("empty.obj"), "# nothing\n");
    expectOneLineError(loadMesh(path("empty.obj")), path("empty.obj"), "no faces");
}

// Every prefix of a valid .glb and of a valid .gltf either loads or gives a
// one-line error naming the file (no crash, no exception).
TEST_F(MeshFiles, TruncatedFilesNeverCrash) {
    const std::string glb = glbBytes(quadGltf()), gltf = gltfText(quadGltf());
    for (const auto& [name, bytes] : {std::pair{std::string("cut.glb"), glb}, std::pair{std::string("cut.gltf"), gltf}})
        for (std::size_t n = 0; n < bytes.size(); n += 13) {
            writeText(path(name), bytes.substr(0, n));
            const Result<Mesh> r = loadMesh(path(name));
            if (!r.ok()) expectOneLineError(r, path(name), "");
        }
}

TEST_F(MeshFiles, UnsupportedTextureSetIsAnError) {
    GltfFixture f = quadGltf();
    f.doc["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"]["texCoord"] = 1;
    writeText(path("uv1.gltf"), gltfText(f));
    expectOneLineError(loadMesh(path("uv1.gltf")), path("uv1.gltf"),
                       "material 'red' baseColorTexture uses TEXCOORD_1 (only TEXCOORD_0 is supported)");
}
