// Built-in shapes (sphere, plane, cube, torus) and validateMesh (mesh.h).
//
// Every shape is laid out as grids of vertices seen from outside with the
// grid column c to the right and the row r downwards, which is also uv0
// (u right, v down as glTF). Then:
//   * the two triangles of a cell, (top-left, bottom-left, bottom-right) and
//     (top-left, bottom-right, top-right), wind counter-clockwise seen from
//     outside (addGridTriangles);
//   * the tangent is the unit direction of increasing u and w = +1: the
//     bitangent w * cross(N, T) then points to decreasing v (image "up"),
//     which is glTF's tangent-space convention for normal maps.
#include <algorithm>
#include <cassert>
#include <cmath>
#include <numbers>
#include <string>

#include <glm/geometric.hpp>

#include "ibl/scene/mesh.h"

namespace ibl::scene {
namespace {

using dvec3 = glm::dvec3;
constexpr double kPi = std::numbers::pi;

// Two CCW triangles per cell of a (cols + 1) x (rows + 1) vertex grid whose
// vertex (c, r) is first + r * (cols + 1) + c.
void addGridTriangles(std::vector<std::uint32_t>& indices, std::uint32_t first, int cols, int rows) {
    const auto at = [&](int c, int r) { return first + static_cast<std::uint32_t>(r * (cols + 1) + c); };
    for (int r = 0; r < rows; ++r)
        for (int c = 0; c < cols; ++c) {
            const std::uint32_t tl = at(c, r), tr = at(c + 1, r), bl = at(c, r + 1), br = at(c + 1, r + 1);
            indices.insert(indices.end(), {tl, bl, br, tl, br, tr});
        }
}

void addVertex(Mesh& m, const dvec3& p, const dvec3& n, double u, double v, const dvec3& t) {
    m.positions.emplace_back(p);
    m.normals.emplace_back(n);
    m.uv0.emplace_back(u, v);
    m.tangents.emplace_back(glm::vec3(t), 1.0f);
}

void finish(Mesh& m) { m.parts = {MeshPart{0, static_cast<std::uint32_t>(m.indices.size()), -1}}; }

// Even and at least `minimum`.
int evenAtLeast(int n, int minimum) { return std::max(minimum, n + (n & 1)); }

}  // namespace

std::optional<WorldSphere> analyticWorldSphere(const Mesh& mesh, const glm::dmat4& worldFromObject) {
    if (!mesh.analyticSphere) return std::nullopt;
    const double sx = glm::length(glm::dvec3(worldFromObject[0])), sy = glm::length(glm::dvec3(worldFromObject[1])),
                 sz = glm::length(glm::dvec3(worldFromObject[2]));
    if (!(std::abs(sx - sy) <= 1e-9 * sx && std::abs(sx - sz) <= 1e-9 * sx)) return std::nullopt;
    return WorldSphere{glm::dvec3(worldFromObject[3]), *mesh.analyticSphere * sx};
}

// The UV sphere, parametrised as seen from outside: u = phi / (2 pi) to the
// right (u = 0.5 faces +Z, 0.75 faces +X), v = theta / pi down from +Y:
//   dir(u, v) = (-sin(theta) sin(phi), cos(theta), -sin(theta) cos(phi)).
//
// Enclosing the exact sphere. With n segments the steps are
// dphi = 2 pi / n and dtheta = pi / (n / 2) = 2 pi / n, half-steps
// h = pi / n both. A ring cell's four corners (two parallels, two meridians)
// form a planar isosceles trapezoid inscribed in the sphere of radius R, so
// its plane is at distance R cos(psi), psi the angular radius of the circle
// through the corners. The widest cell is the one centred on the equator,
// corners at latitude +-h and longitude +-h: its plane x = R cos(h)^2, so
// cos(psi) = cos(h)^2; cells away from the equator have shorter parallels and
// smaller psi, and a pole cap triangle has tan(psi) = tan(h) / cos(h), also
// smaller. Taking R = r / cos(h)^2 puts every face plane at distance >= r:
// the triangles enclose the sphere. When n / 2 is odd a ring of cells
// straddles the equator and touches the sphere at their centres; when it is
// even a vertex ring lies on the equator and the nearest cells clear the
// sphere by O(h^2) (the tests check every triangle's closest point).
//
// At the poles each segment has its own pole vertex (u at the segment's
// middle, so the tangent is defined) and one triangle: no degenerate
// triangles.
Mesh makeSphere(double radius, int segments) {
    assert(radius > 0);
    const int nu = evenAtLeast(segments, 8), nv = nu / 2;
    const double h = kPi / nu;
    const double pushed = radius / (std::cos(h) * std::cos(h));
    Mesh m;
    const auto vertex = [&](double u, double v) {
        const double phi = 2 * kPi * u, theta = kPi * v;
        const dvec3 dir(-std::sin(theta) * std::sin(phi), std::cos(theta), -std::sin(theta) * std::cos(phi));
        const dvec3 east(-std::cos(phi), 0.0, std::sin(phi));  // d dir / d u, normalised
        addVertex(m, pushed * dir, dir, u, v, east);           // normal: the exact unit direction
    };
    // rings 1 .. nv - 1, nu + 1 vertices each (the seam column twice)
    for (int r = 1; r < nv; ++r)
        for (int c = 0; c <= nu; ++c) vertex(double(c) / nu, double(r) / nv);
    const auto topPole = static_cast<std::uint32_t>(m.positions.size());
    for (int c = 0; c < nu; ++c) vertex((c + 0.5) / nu, 0.0);
    const auto bottomPole = static_cast<std::uint32_t>(m.positions.size());
    for (int c = 0; c < nu; ++c) vertex((c + 0.5) / nu, 1.0);

    const auto ring = [&](int r, int c) { return static_cast<std::uint32_t>((r - 1) * (nu + 1) + c); };
    m.indices.reserve(static_cast<std::size_t>(6) * nu * (nv - 1));
    for (int c = 0; c < nu; ++c) m.indices.insert(m.indices.end(), {topPole + c, ring(1, c), ring(1, c + 1)});
    addGridTriangles(m.indices, 0, nu, nv - 2);
    for (int c = 0; c < nu; ++c)
        m.indices.insert(m.indices.end(), {ring(nv - 1, c), bottomPole + c, ring(nv - 1, c + 1)});
    finish(m);
    m.analyticSphere = radius;
    return m;
}

// Seen from above (+Y) with the screen's up towards -Z: u = +X is right,
// v = +Z is down.
Mesh makePlane(double size, int cells) {
    assert(size > 0);
    const int n = std::max(1, cells);
    Mesh m;
    for (int r = 0; r <= n; ++r)
        for (int c = 0; c <= n; ++c) {
            const double u = double(c) / n, v = double(r) / n;
            addVertex(m, dvec3((u - 0.5) * size, 0.0, (v - 0.5) * size), dvec3(0, 1, 0), u, v, dvec3(1, 0, 0));
        }
    addGridTriangles(m.indices, 0, n, n);
    finish(m);
    return m;
}

// Each face as its own 2 x 2 vertex grid, seen from outside: `right` and
// `up` with cross(right, up) = the face normal.
Mesh makeCube(double size) {
    assert(size > 0);
    struct Face {
        dvec3 normal, right, up;
    };
    static constexpr Face kFaces[6] = {
        {{1, 0, 0}, {0, 0, -1}, {0, 1, 0}}, {{-1, 0, 0}, {0, 0, 1}, {0, 1, 0}}, {{0, 1, 0}, {1, 0, 0}, {0, 0, -1}},
        {{0, -1, 0}, {1, 0, 0}, {0, 0, 1}}, {{0, 0, 1}, {1, 0, 0}, {0, 1, 0}},  {{0, 0, -1}, {-1, 0, 0}, {0, 1, 0}},
    };
    const double half = 0.5 * size;
    Mesh m;
    for (const Face& f : kFaces) {
        assert(glm::dot(glm::cross(f.right, f.up), f.normal) > 0);
        const auto first = static_cast<std::uint32_t>(m.positions.size());
        for (int r = 0; r <= 1; ++r)
            for (int c = 0; c <= 1; ++c)
                addVertex(m, half * (f.normal + (2.0 * c - 1) * f.right - (2.0 * r - 1) * f.up), f.normal, c, r,
                          f.right);
        addGridTriangles(m.indices, first, 1, 1);
    }
    finish(m);
    return m;
}

// u = phi / (2 pi) around +Y as for the sphere (u = 0.5 faces +Z); v runs
// over the tube from the top, down the outside, under and up the inside:
// psi = pi / 2 - 2 pi v. With e(phi) = (-sin(phi), 0, -cos(phi)),
//   P = (major + minor cos(psi)) e + minor sin(psi) Y,  N = cos(psi) e + sin(psi) Y.
// The parametrisation keeps its orientation over the whole torus (u right,
// v down seen from outside everywhere), so one grid covers it.
Mesh makeTorus(double major, double minor, int segments) {
    assert(major > minor && minor > 0);
    const int nu = evenAtLeast(segments, 8), nv = nu / 2;
    Mesh m;
    for (int r = 0; r <= nv; ++r)
        for (int c = 0; c <= nu; ++c) {
            const double u = double(c) / nu, v = double(r) / nv;
            const double phi = 2 * kPi * u, psi = kPi / 2 - 2 * kPi * v;
            const dvec3 e(-std::sin(phi), 0.0, -std::cos(phi)), east(-std::cos(phi), 0.0, std::sin(phi));
            const dvec3 n = std::cos(psi) * e + std::sin(psi) * dvec3(0, 1, 0);
            addVertex(m, major * e + minor * n, glm::normalize(n), u, v, east);
        }
    addGridTriangles(m.indices, 0, nu, nv);
    finish(m);
    return m;
}

// ---------------------------------------------------------------------------
// Checks.

namespace {
bool finite(const glm::vec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }
std::string str(std::size_t n) { return std::to_string(n); }
}  // namespace

Status validateMesh(const Mesh& m) {
    const std::size_t nv = m.positions.size();
    if (nv == 0 || m.indices.empty()) return makeError("mesh has no triangles");
    if (m.indices.size() % 3 != 0) return makeError("index count " + str(m.indices.size()) + " is not a multiple of 3");
    for (std::size_t k = 0; k < nv; ++k)
        if (!finite(m.positions[k])) return makeError("position " + str(k) + " is not finite");
    for (std::size_t k = 0; k < m.indices.size(); ++k)
        if (m.indices[k] >= nv)
            return makeError("index " + str(k) + " (triangle " + str(k / 3) + ") is " + str(m.indices[k]) +
                             ", past the " + str(nv) + " positions");
    if (m.normals.size() != nv) return makeError(str(m.normals.size()) + " normals for " + str(nv) + " positions");
    for (std::size_t k = 0; k < nv; ++k) {
        const glm::vec3& n = m.normals[k];
        const double len = std::sqrt(double(n.x) * n.x + double(n.y) * n.y + double(n.z) * n.z);
        if (!finite(n) || std::fabs(len - 1.0) > 1e-4)
            return makeError("normal " + str(k) + " has length " + std::to_string(len) + " (must be unit within 1e-4)");
    }
    if (!m.uv0.empty() && m.uv0.size() != nv)
        return makeError(str(m.uv0.size()) + " uv0 for " + str(nv) + " positions (must be 0 or one per position)");
    for (std::size_t k = 0; k < m.uv0.size(); ++k)
        if (!std::isfinite(m.uv0[k].x) || !std::isfinite(m.uv0[k].y))
            return makeError("uv0 " + str(k) + " is not finite");
    if (!m.tangents.empty() && m.tangents.size() != nv)
        return makeError(str(m.tangents.size()) + " tangents for " + str(nv) +
                         " positions (must be 0 or one per position)");
    for (std::size_t k = 0; k < m.tangents.size(); ++k) {
        const glm::vec4& t = m.tangents[k];
        if (!finite(glm::vec3(t)) || std::fabs(std::fabs(t.w) - 1.0f) > 1e-6f)
            return makeError("tangent " + str(k) + " is not finite or its w is not +-1");
    }
    if (m.parts.empty()) return makeError("mesh has no parts");
    std::size_t next = 0;
    for (std::size_t k = 0; k < m.parts.size(); ++k) {
        const MeshPart& p = m.parts[k];
        if (p.firstIndex != next || p.indexCount % 3 != 0 || p.indexCount == 0)
            return makeError("part " + str(k) + " covers indices [" + str(p.firstIndex) + ", " +
                             str(std::size_t(p.firstIndex) + p.indexCount) + "), expected to start at " + str(next) +
                             " with a non-zero multiple of 3");
        if (p.material < -1 || p.material >= static_cast<int>(m.materials.size()))
            return makeError("part " + str(k) + " names material " + std::to_string(p.material) + " of " +
                             str(m.materials.size()));
        next += p.indexCount;
    }
    if (next != m.indices.size())
        return makeError("parts cover " + str(next) + " of " + str(m.indices.size()) + " indices");
    for (std::size_t k = 0; k < m.materials.size(); ++k) {
        const MeshMaterial& mat = m.materials[k];
        for (int t : {mat.baseColorTexture, mat.metallicRoughnessTexture, mat.normalTexture, mat.occlusionTexture,
                      mat.emissiveTexture})
            if (t < -1 || t >= static_cast<int>(m.textures.size()))
                return makeError("material " + str(k) + " names texture " + std::to_string(t) + " of " +
                                 str(m.textures.size()));
    }
    for (std::size_t k = 0; k < m.textures.size(); ++k) {
        const Image& img = m.textures[k];
        if (img.empty() || img.channels != 4 || img.pixels.size() != img.pixelCount() * 4)
            return makeError("texture " + str(k) + " is not a non-empty 4-channel image");
    }
    return okStatus();
}

}  // namespace ibl::scene
