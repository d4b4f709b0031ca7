// Light and shadow geometry (shadows.h).
#include "ibl/scene/shadows.h"

#include <algorithm>
#include <cmath>
#include <unordered_map>

#include <glm/geometric.hpp>
#include <glm/gtc/matrix_inverse.hpp>
#include <glm/gtc/matrix_transform.hpp>

namespace ibl::scene {

using glm::dmat4;
using glm::dvec3;
using glm::dvec4;

dvec3 rayDirection(const Light& l, const dvec3& p) {
    if (l.type == LightType::directional) return l.direction;
    const dvec3 d = p - l.position;
    const double len = glm::length(d);
    if (len > 0.0) return d / len;
    return l.type == LightType::spot ? l.direction : dvec3(0, 1, 0);
}

void Bounds::add(const dvec3& p) {
    lo = glm::min(lo, p);
    hi = glm::max(hi, p);
}
void Bounds::add(const Bounds& b) {
    if (b.empty()) return;
    add(b.lo);
    add(b.hi);
}

double Bounds::radius() const { return 0.5 * glm::length(hi - lo); }
double Bounds::distanceTo(const dvec3& p) const {
    return glm::length(glm::max(glm::max(lo - p, p - hi), dvec3(0.0)));
}

Bounds worldBounds(const Mesh& m, const dmat4& M) {
    Bounds object;
    for (const auto& p : m.positions) object.add(dvec3(p));
    Bounds w;
    if (object.empty()) return w;
    for (int k = 0; k < 8; ++k) w.add(dvec3(M * dvec4(object.corner(k), 1.0)));
    return w;
}

dvec4 worldPlane(const dmat4& M) {
    const dvec3 n = glm::normalize(glm::inverseTranspose(glm::dmat3(M)) * dvec3(0, 1, 0));
    const dvec3 p(M * dvec4(0, 0, 0, 1));
    return {n, -glm::dot(n, p)};
}

namespace {
dvec4 homogeneousLight(const Light& l) {
    return l.type == LightType::directional ? dvec4(-l.direction, 0.0) : dvec4(l.position, 1.0);
}
}  // namespace

dmat4 planarShadowMatrix(const dvec4& plane, const Light& l) {
    const dvec4 L = homogeneousLight(l);
    const double dot = glm::dot(plane, L);
    dmat4 M(0.0);
    // M[col][row] = dot delta(row, col) - L[row] plane[col]
    for (int c = 0; c < 4; ++c)
        for (int r = 0; r < 4; ++r) M[c][r] = (r == c ? dot : 0.0) - L[r] * plane[c];
    return M;
}

PlanarClip planarClip(const dvec4& plane, const Light& l) {
    PlanarClip c;
    const double h = glm::dot(plane, homogeneousLight(l));  // light's height (w = 1) or n.(-direction)
    const double s = h >= 0.0 ? 1.0 : -1.0;
    c.side = s * plane;
    c.light = l.type == LightType::directional ? dvec4(0, 0, 0, 1) : dvec4(-s * dvec3(plane), s * (h - plane.w));
    return c;
}

ShadowMapFrame shadowMapFrame(const Light& l, const Bounds& receivers, int size) {
    ShadowMapFrame f;
    const double n = std::max(1, size);
    if (l.type == LightType::directional) {
        // Axes u, v perpendicular to the direction; the box's corners give
        // the extent (+1 texel of margin so PCF taps at the rim stay inside).
        const dvec3 d = l.direction;
        const dvec3 helper = std::abs(d.y) < 0.9 ? dvec3(0, 1, 0) : dvec3(1, 0, 0);
        const dvec3 u = glm::normalize(glm::cross(helper, d));
        const dvec3 v = glm::cross(d, u);
        double lo[3] = {1e300, 1e300, 1e300}, hi[3] = {-1e300, -1e300, -1e300};
        for (int k = 0; k < 8; ++k) {
            const dvec3 p = receivers.corner(k);
            const double q[3] = {glm::dot(p, u), glm::dot(p, v), glm::dot(p, d)};
            for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], q[a]), hi[a] = std::max(hi[a], q[a]);
        }
        const double extent = std::max({hi[0] - lo[0], hi[1] - lo[1], 1e-9});
        const double margin = 2.0 * extent / n;
        const double cu = 0.5 * (lo[0] + hi[0]), cv = 0.5 * (lo[1] + hi[1]);
        const double half = 0.5 * extent + margin;
        f.texelAt1 = 2.0 * half / n;
        const double dz = std::max(hi[2] - lo[2], 1e-9);
        f.nearT = lo[2] - 0.01 * dz;
        f.farT = hi[2] + 0.01 * dz;
        // view: x = u, y = v, looking along d (view -z = d)
        dmat4 view(1.0);
        view[0] = dvec4(u.x, v.x, -d.x, 0);
        view[1] = dvec4(u.y, v.y, -d.y, 0);
        view[2] = dvec4(u.z, v.z, -d.z, 0);
        view[3] = dvec4(0, 0, 0, 1);
        const dmat4 proj = glm::ortho(cu - half, cu + half, cv - half, cv + half, f.nearT, f.farT);
        f.clipFromWorld = proj * view;
        return f;
    }
    // Point and spot: the range of distances from the light.
    double nearT = 1e300, farT = 0.0;
    for (int k = 0; k < 8; ++k) farT = std::max(farT, glm::length(receivers.corner(k) - l.position));
    {
        const dvec3 q = glm::clamp(l.position, receivers.lo, receivers.hi);
        nearT = glm::length(q - l.position);
    }
    farT = std::max(farT * 1.01, 1e-6);
    nearT = std::max(0.5 * nearT, farT * 1e-4);
    f.nearT = nearT;
    f.farT = farT;
    f.perspective = true;
    if (l.type == LightType::spot) {
        const double halfAngle = std::min(glm::radians(l.outerDeg) * 1.02, glm::radians(85.0));
        const dvec3 d = l.direction;
        const dvec3 up = std::abs(d.y) < 0.9 ? dvec3(0, 1, 0) : dvec3(1, 0, 0);
        const dmat4 view = glm::lookAt(l.position, l.position + d, up);
        f.clipFromWorld = glm::perspective(2.0 * halfAngle, 1.0, nearT, farT) * view;
        f.texelAt1 = 2.0 * std::tan(halfAngle) / n;
        return f;
    }
    f.cube = true;
    // GL's cube faces: the view of face k looks along its axis with the
    // up vector that makes GL's (s, t) of that face window (x, y).
    const dvec3 axes[6] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
    const dvec3 ups[6] = {{0, -1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}, {0, -1, 0}, {0, -1, 0}};
    const dmat4 proj = glm::perspective(glm::radians(90.0), 1.0, nearT, farT);
    for (int k = 0; k < 6; ++k) f.faceClipFromWorld[k] = proj * glm::lookAt(l.position, l.position + axes[k], ups[k]);
    f.texelAt1 = 2.0 / n;
    return f;
}

EdgeMesh buildEdgeMesh(const Mesh& m) {
    EdgeMesh e;
    Bounds b;
    for (const auto& p : m.positions) b.add(dvec3(p));
    const double cell = b.empty() ? 1.0 : std::max(glm::length(b.hi - b.lo), 1e-30) * 1e-6;
    struct Key {
        long long x, y, z;
        bool operator==(const Key& o) const { return x == o.x && y == o.y && z == o.z; }
    };
    struct KeyHash {
        std::size_t operator()(const Key& k) const {
            return std::hash<long long>()(k.x * 73856093LL ^ k.y * 19349663LL ^ k.z * 83492791LL);
        }
    };
    std::unordered_map<Key, std::uint32_t, KeyHash> ids;
    e.weld.resize(m.positions.size());
    for (std::size_t i = 0; i < m.positions.size(); ++i) {
        const dvec3 p(m.positions[i]);
        const Key k{std::llround(p.x / cell), std::llround(p.y / cell), std::llround(p.z / cell)};
        e.weld[i] = ids.emplace(k, static_cast<std::uint32_t>(ids.size())).first->second;
    }
    // Closed: every directed welded edge a->b has exactly one b->a partner.
    std::unordered_map<std::uint64_t, int> directed;
    auto key = [](std::uint32_t a, std::uint32_t b) { return (std::uint64_t(a) << 32) | b; };
    for (std::size_t t = 0; t + 2 < m.indices.size(); t += 3) {
        const std::uint32_t v[3] = {e.weld[m.indices[t]], e.weld[m.indices[t + 1]], e.weld[m.indices[t + 2]]};
        if (v[0] == v[1] || v[1] == v[2] || v[2] == v[0]) continue;  // degenerate once welded
        for (int k = 0; k < 3; ++k) ++directed[key(v[k], v[(k + 1) % 3])];
    }
    e.closed = !directed.empty();
    for (const auto& [k, count] : directed) {
        const std::uint64_t rev = (k << 32) | (k >> 32);
        auto it = directed.find(rev);
        if (count != 1 || it == directed.end() || it->second != 1) {
            e.closed = false;
            break;
        }
    }
    return e;
}

ShadowVolume shadowVolume(const Mesh& m, const EdgeMesh& edges, const dmat4& M, const Light& l, double offset,
                          double extrude) {
    ShadowVolume vol;
    const std::size_t nv = m.positions.size();
    std::vector<dvec3> world(nv), ray(nv);
    for (std::size_t i = 0; i < nv; ++i) {
        world[i] = dvec3(M * dvec4(dvec3(m.positions[i]), 1.0));
        ray[i] = rayDirection(l, world[i]);
    }
    auto nearPoint = [&](std::uint32_t i) { return glm::vec4(glm::vec3(world[i] + offset * ray[i]), 1.0f); };
    auto farPoint = [&](std::uint32_t i) {
        return extrude > 0.0 ? glm::vec4(glm::vec3(world[i] + (offset + extrude) * ray[i]), 1.0f)
                             : glm::vec4(glm::vec3(ray[i]), 0.0f);
    };
    // Net traversal of each welded edge by the selected, away-oriented
    // triangles: key (min, max) -> (+1 per min->max, -1 per max->min), with
    // one representative pair of unwelded vertices for each direction.
    struct EdgeUse {
        int net = 0;
        std::uint32_t fwdA = 0, fwdB = 0;  // a traversal min->max (unwelded ids)
        std::uint32_t revA = 0, revB = 0;  // a traversal max->min
    };
    std::unordered_map<std::uint64_t, EdgeUse> uses;
    auto emit = [&](glm::vec4 a, glm::vec4 b, glm::vec4 c) { vol.vertices.insert(vol.vertices.end(), {a, b, c}); };
    for (std::size_t t = 0; t + 2 < m.indices.size(); t += 3) {
        std::uint32_t i[3] = {m.indices[t], m.indices[t + 1], m.indices[t + 2]};
        const std::uint32_t w[3] = {edges.weld[i[0]], edges.weld[i[1]], edges.weld[i[2]]};
        if (w[0] == w[1] || w[1] == w[2] || w[2] == w[0]) continue;
        const dvec3 n = glm::cross(world[i[1]] - world[i[0]], world[i[2]] - world[i[0]]);
        const dvec3 centre = (world[i[0]] + world[i[1]] + world[i[2]]) / 3.0;
        const double facing = glm::dot(n, rayDirection(l, centre));  // > 0: faces away from the light
        if (!(std::abs(facing) > 0.0)) continue;                      // edge-on or degenerate: an empty prism
        if (edges.closed && facing < 0.0) continue;                   // closed: the dark side only
        if (facing < 0.0) std::swap(i[1], i[2]);                      // turned away from the light
        // near cap reversed (faces the light), far cap as is
        emit(nearPoint(i[0]), nearPoint(i[2]), nearPoint(i[1]));
        emit(farPoint(i[0]), farPoint(i[1]), farPoint(i[2]));
        vol.capTriangles += 2;
        for (int k = 0; k < 3; ++k) {
            const std::uint32_t a = i[k], b = i[(k + 1) % 3];
            const std::uint32_t wa = edges.weld[a], wb = edges.weld[b];
            const bool fwd = wa < wb;
            EdgeUse& u = uses[(std::uint64_t(std::min(wa, wb)) << 32) | std::max(wa, wb)];
            if (fwd) {
                ++u.net;
                u.fwdA = a, u.fwdB = b;
            } else {
                --u.net;
                u.revA = a, u.revB = b;
            }
        }
    }
    // Sides: edge a->b of an away-facing triangle bounds its prism with the
    // quad (a, b, b', a') (outward), once per unit of net traversal.
    for (const auto& [k, u] : uses) {
        const int count = std::abs(u.net);
        const std::uint32_t a = u.net > 0 ? u.fwdA : u.revA, b = u.net > 0 ? u.fwdB : u.revB;
        for (int c = 0; c < count; ++c) {
            emit(nearPoint(a), nearPoint(b), farPoint(b));
            emit(nearPoint(a), farPoint(b), farPoint(a));
            vol.sideTriangles += 2;
        }
    }
    return vol;
}

double ggxLobeIntegral(double p) {
    // In u = (m.h)^2 (l = 2 (m.h) h - m, dl = 4 (m.h) dh, m.l = 2u - 1):
    //   integral = pi integral_{1/2}^{1} D(u) (2u - 1) du,
    //   D(u) = a^2 / (pi (k u + 1)^2), k = a^2 - 1, a = p^2;
    // with q = k u + 1: a^2 / k^2 [2 ln q + (2 + k) / q] from q = 1 + k/2 to a^2.
    const double a = p * p, a2 = a * a, k = a2 - 1.0;
    if (std::abs(k) < 1e-3) {
        // near a = 1 the closed form cancels: Simpson on the smooth integrand
        const int n = 64;
        double s = 0.0;
        for (int j = 0; j <= n; ++j) {
            const double u = 0.5 + 0.5 * j / n;
            const double q = k * u + 1.0;
            const double f = a2 * (2.0 * u - 1.0) / (q * q);
            s += f * (j == 0 || j == n ? 1.0 : (j % 2 ? 4.0 : 2.0));
        }
        return s * (0.5 / n) / 3.0;
    }
    const double q1 = 1.0 + 0.5 * k, q2 = a2;
    return a2 / (k * k) * (2.0 * std::log(q2 / q1) + (2.0 + k) * (1.0 / q2 - 1.0 / q1));
}

}  // namespace ibl::scene
