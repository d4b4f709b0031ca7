// The Utah teapot (mesh.h): Newell's 32 bicubic Bezier patches evaluated on
// a grid per patch.
//
// A patch with control points P_ij (teapot_data.h) is
//   P(s, t) = sum_ij B_i(s) B_j(t) P_ij,   B_i the cubic Bernstein polynomials,
//   dP/ds = sum_ij B_i'(s) B_j(t) P_ij,   dP/dt = sum_ij B_i(s) B_j'(t) P_ij,
// with B_0 = (1-t)^3, B_1 = 3t(1-t)^2, B_2 = 3t^2(1-t), B_3 = t^3 and
// B' = (-3(1-t)^2, 3(1-t)^2 - 6t(1-t), 6t(1-t) - 3t^2, 3t^2).
//
// Orientation. Every patch of the published table is oriented alike:
// cross(dP/dt, dP/ds) points out of the teapot (checked per patch when the
// table was written: the flux of that normal away from the body's centre is
// positive on all 32 patches, and per patch by the tests, which probe both
// sides of each patch with rays). So the outward normal is
// cross(dP/dt, dP/ds) everywhere, and the grid is laid out as seen from
// outside: column c along +t (u = c / n, the tangent), row r along -s
// (v = r / n, s = 1 - v), which makes addGridTriangles' triangles CCW.
//
// Degenerate points. The lid's top patches and the bottom patches have an
// edge (s = 0) collapsed to one point on the axis (the knob's apex, the
// bottom's centre): there dP/dt = 0 and the cross product vanishes. Such a
// point takes the derivatives a little inside the patch (the neighbouring
// non-degenerate ones) for its tangent, and the axis direction (+Y at the
// apex, -Y at the bottom, the sign from that neighbouring normal) as its
// normal: both surfaces are of revolution with a horizontal tangent plane
// there, so the axis is the exact limit. The grid keeps its n + 1 vertices
// on the collapsed edge (each with its own tangent), so each of those 8
// patches has n zero-area triangles there; the triangle count stays
// 32 * n * n * 2.
//
// Frame. z-up data (x, y, z) become +Y up (x, z, -y) (a rotation: the spout
// stays on +X), scaled by 1 / 3.15: the apex is a corner control point of
// the lid (z = 3.15 exactly, the highest point) and the bottom's lowest
// control points are at z = 0, so the mesh spans y in [0, 1] exactly.
#include <algorithm>
#include <cmath>

#include <glm/geometric.hpp>

#include "ibl/scene/mesh.h"
#include "teapot_data.h"

namespace ibl::scene {
namespace {

using dvec3 = glm::dvec3;
constexpr double kHeight = 3.15;  // z of the lid's apex in the data

struct Basis {
    double b[4], d[4];  // B_i(t), B_i'(t)
};

Basis bernstein(double t) {
    const double s = 1.0 - t;
    return {{s * s * s, 3 * t * s * s, 3 * t * t * s, t * t * t},
            {-3 * s * s, 3 * s * s - 6 * t * s, 6 * t * s - 3 * t * t, 3 * t * t}};
}

struct PatchPoint {
    dvec3 p{0.0}, ds{0.0}, dt{0.0};
};

// The patch at a fixed t, as the two cubic curves in s it reduces to:
// row_i = sum_j B_j(t) P_ij and rowDt_i = sum_j B_j'(t) P_ij. A grid column
// computes them once; each point then costs 3 x 4 terms instead of 3 x 16.
struct Column {
    dvec3 row[4], rowDt[4];
};

Column column(const dvec3 (&cp)[16], const Basis& bt) {
    Column c;
    for (int i = 0; i < 4; ++i) {
        c.row[i] = c.rowDt[i] = dvec3(0.0);
        for (int j = 0; j < 4; ++j) {
            c.row[i] += bt.b[j] * cp[4 * i + j];
            c.rowDt[i] += bt.d[j] * cp[4 * i + j];
        }
    }
    return c;
}

PatchPoint evaluate(const Column& c, const Basis& bs) {
    PatchPoint r;
    for (int i = 0; i < 4; ++i) {
        r.p += bs.b[i] * c.row[i];
        r.ds += bs.d[i] * c.row[i];
        r.dt += bs.b[i] * c.rowDt[i];
    }
    return r;
}

PatchPoint evaluate(const dvec3 (&cp)[16], const Basis& bs, const Basis& bt) { return evaluate(column(cp, bt), bs); }

bool degenerate(const PatchPoint& q) {
    const dvec3 n = glm::cross(q.dt, q.ds);
    return glm::dot(n, n) <= 1e-24 * std::max(1.0, glm::dot(q.ds, q.ds) + glm::dot(q.dt, q.dt));
}

struct Frame {
    dvec3 normal, tangent;
    float w;
};

// Outward unit normal, unit tangent along +t orthogonal to it, and the
// handedness w with w * cross(N, T) along +s (towards decreasing v).
Frame frameAt(const dvec3 (&cp)[16], const PatchPoint& q, double s, double t) {
    PatchPoint d = q;
    dvec3 normal;
    if (!degenerate(q)) {
        normal = glm::normalize(glm::cross(q.dt, q.ds));
    } else {
        constexpr double kInside = 1e-3;  // in parameter units
        d = evaluate(cp, bernstein(s < 0.5 ? s + kInside : s - kInside),
                     bernstein(t < 0.5 ? t + kInside : t - kInside));
        normal = glm::normalize(glm::cross(d.dt, d.ds));
        if (std::fabs(q.p.x) + std::fabs(q.p.y) <= 1e-9) normal = dvec3(0, 0, normal.z >= 0 ? 1 : -1);
    }
    dvec3 tangent = d.dt - glm::dot(d.dt, normal) * normal;
    tangent = glm::normalize(tangent);
    const float w = glm::dot(glm::cross(normal, tangent), d.ds) >= 0 ? 1.0f : -1.0f;
    return {normal, tangent, w};
}

dvec3 yUp(const dvec3& v) { return {v.x, v.z, -v.y}; }

}  // namespace

Mesh makeTeapot(int subdivisions) {
    using detail::kTeapotPatches;
    using detail::kTeapotPoints;
    const int n = std::max(1, subdivisions);
    std::vector<Basis> basis(n + 1);
    for (int k = 0; k <= n; ++k) basis[k] = bernstein(double(k) / n);

    Mesh m;
    const std::size_t perPatch = static_cast<std::size_t>(n + 1) * (n + 1);
    m.positions.reserve(perPatch * kTeapotPatches.size());
    m.normals.reserve(perPatch * kTeapotPatches.size());
    m.uv0.reserve(perPatch * kTeapotPatches.size());
    m.tangents.reserve(perPatch * kTeapotPatches.size());
    m.indices.reserve(static_cast<std::size_t>(6) * n * n * kTeapotPatches.size());
    for (const auto& patch : kTeapotPatches) {
        dvec3 cp[16];
        for (int k = 0; k < 16; ++k) {
            const auto& q = kTeapotPoints[patch[k]];
            cp[k] = dvec3(q[0], q[1], q[2]);
        }
        std::vector<Column> columns(n + 1);
        for (int c = 0; c <= n; ++c) columns[c] = column(cp, basis[c]);
        const auto first = static_cast<std::uint32_t>(m.positions.size());
        for (int r = 0; r <= n; ++r)
            for (int c = 0; c <= n; ++c) {
                const PatchPoint q = evaluate(columns[c], basis[n - r]);
                const Frame f = frameAt(cp, q, double(n - r) / n, double(c) / n);
                m.positions.emplace_back(yUp(q.p) / kHeight);
                m.normals.emplace_back(yUp(f.normal));
                m.uv0.emplace_back(double(c) / n, double(r) / n);
                m.tangents.emplace_back(glm::vec3(yUp(f.tangent)), f.w);
            }
        for (int r = 0; r < n; ++r)
            for (int c = 0; c < n; ++c) {
                const auto at = [&](int cc, int rr) { return first + static_cast<std::uint32_t>(rr * (n + 1) + cc); };
                const std::uint32_t tl = at(c, r), tr = at(c + 1, r), bl = at(c, r + 1), br = at(c + 1, r + 1);
                m.indices.insert(m.indices.end(), {tl, bl, br, tl, br, tr});
            }
    }
    m.parts = {MeshPart{0, static_cast<std::uint32_t>(m.indices.size()), -1}};
    return m;
}

}  // namespace ibl::scene
