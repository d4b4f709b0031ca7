// Light-map atlases (lightmap.h).
#include "ibl/scene/lightmap.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <string>

#include <glm/geometric.hpp>
#include <glm/gtc/matrix_inverse.hpp>

namespace ibl::scene {

namespace {

// Union-find over vertices: triangles join their three vertices.
struct Components {
    std::vector<std::uint32_t> parent;
    explicit Components(std::size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0u); }
    std::uint32_t find(std::uint32_t x) {
        while (parent[x] != x) x = parent[x] = parent[parent[x]];
        return x;
    }
    void join(std::uint32_t a, std::uint32_t b) { parent[find(a)] = find(b); }
};

}  // namespace

Result<LightmapAtlas> lightmapAtlas(const Mesh& mesh, int size) {
    if (mesh.uv0.size() != mesh.positions.size() || mesh.positions.empty())
        return makeError("light map: the mesh has no texture coordinates to make charts from");
    const std::size_t nv = mesh.positions.size();
    Components comp(nv);
    for (std::size_t t = 0; t + 2 < mesh.indices.size(); t += 3) {
        comp.join(mesh.indices[t], mesh.indices[t + 1]);
        comp.join(mesh.indices[t], mesh.indices[t + 2]);
    }
    // charts in order of their first vertex; vertices used by no triangle get none
    std::vector<char> used(nv, 0);
    for (std::uint32_t i : mesh.indices) used[i] = 1;
    std::vector<int> chartOfRoot(nv, -1), chart(nv, -1);
    int charts = 0;
    for (std::size_t v = 0; v < nv; ++v) {
        if (!used[v]) continue;
        const std::uint32_t r = comp.find(static_cast<std::uint32_t>(v));
        if (chartOfRoot[r] < 0) chartOfRoot[r] = charts++;
        chart[v] = chartOfRoot[r];
    }
    std::vector<glm::dvec2> lo(charts, glm::dvec2(1e300)), hi(charts, glm::dvec2(-1e300));
    for (std::size_t v = 0; v < nv; ++v) {
        if (chart[v] < 0) continue;
        lo[chart[v]] = glm::min(lo[chart[v]], glm::dvec2(mesh.uv0[v]));
        hi[chart[v]] = glm::max(hi[chart[v]], glm::dvec2(mesh.uv0[v]));
    }
    const int g = std::max(1, static_cast<int>(std::ceil(std::sqrt(double(charts)))));
    const double cell = double(size) / g;  // texels
    if (cell - 2 * kLightmapGutter < 2.0)
        return makeError("light map: " + std::to_string(size) + "^2 texels leave charts of under 2 texels (" +
                         std::to_string(charts) + " charts in a " + std::to_string(g) + "x" + std::to_string(g) +
                         " grid with " + std::to_string(kLightmapGutter) + "-texel gutters): raise the size");
    LightmapAtlas a;
    a.size = size;
    a.charts = charts;
    a.uv.assign(nv, glm::vec2(0.0f));
    for (std::size_t v = 0; v < nv; ++v) {
        const int c = chart[v];
        if (c < 0) continue;
        const glm::dvec2 ext = glm::max(hi[c] - lo[c], glm::dvec2(1e-12));
        const glm::dvec2 local = (glm::dvec2(mesh.uv0[v]) - lo[c]) / ext;  // [0, 1]^2
        // cell (c % g, c / g); the chart's texels span [gutter, cell - gutter]
        const glm::dvec2 origin(std::floor((c % g) * cell), std::floor((c / g) * cell));
        const double inner = std::floor(cell) - 2.0 * kLightmapGutter;
        a.uv[v] = glm::vec2((origin + double(kLightmapGutter) + local * inner) / double(size));
    }
    return a;
}

std::vector<LightmapTexel> lightmapTexels(const Mesh& mesh, const LightmapAtlas& atlas, const glm::dmat4& M) {
    std::vector<LightmapTexel> out;
    const int n = atlas.size;
    std::vector<char> taken(static_cast<std::size_t>(n) * n, 0);
    const glm::dmat3 nrm = glm::inverseTranspose(glm::dmat3(M));
    for (std::size_t t = 0; t + 2 < mesh.indices.size(); t += 3) {
        const std::uint32_t id[3] = {mesh.indices[t], mesh.indices[t + 1], mesh.indices[t + 2]};
        glm::dvec2 q[3];
        for (int k = 0; k < 3; ++k) q[k] = glm::dvec2(atlas.uv[id[k]]) * double(n);  // texel units
        const double area = (q[1].x - q[0].x) * (q[2].y - q[0].y) - (q[2].x - q[0].x) * (q[1].y - q[0].y);
        if (std::abs(area) < 1e-18) continue;
        const int i0 = std::max(0, int(std::floor(std::min({q[0].x, q[1].x, q[2].x})))),
                  i1 = std::min(n - 1, int(std::ceil(std::max({q[0].x, q[1].x, q[2].x})))),
                  j0 = std::max(0, int(std::floor(std::min({q[0].y, q[1].y, q[2].y})))),
                  j1 = std::min(n - 1, int(std::ceil(std::max({q[0].y, q[1].y, q[2].y}))));
        for (int j = j0; j <= j1; ++j)
            for (int i = i0; i <= i1; ++i) {
                const glm::dvec2 c(i + 0.5, j + 0.5);
                // barycentrics of the texel centre; edges shared by two
                // triangles count once (the texel's first triangle keeps it)
                const double b1 = ((c.x - q[0].x) * (q[2].y - q[0].y) - (q[2].x - q[0].x) * (c.y - q[0].y)) / area;
                const double b2 = ((q[1].x - q[0].x) * (c.y - q[0].y) - (c.x - q[0].x) * (q[1].y - q[0].y)) / area;
                const double b0 = 1.0 - b1 - b2;
                const double eps = -1e-9;
                if (b0 < eps || b1 < eps || b2 < eps) continue;
                char& k = taken[static_cast<std::size_t>(j) * n + i];
                if (k) continue;
                k = 1;
                LightmapTexel x;
                x.i = i, x.j = j;
                const glm::dvec3 p = b0 * glm::dvec3(mesh.positions[id[0]]) + b1 * glm::dvec3(mesh.positions[id[1]]) +
                                     b2 * glm::dvec3(mesh.positions[id[2]]);
                const glm::dvec3 nn = b0 * glm::dvec3(mesh.normals[id[0]]) + b1 * glm::dvec3(mesh.normals[id[1]]) +
                                      b2 * glm::dvec3(mesh.normals[id[2]]);
                x.p = glm::dvec3(M * glm::dvec4(p, 1.0));
                x.n = glm::normalize(nrm * nn);
                out.push_back(x);
            }
    }
    return out;
}

void dilateLightmap(Image& img, std::vector<char>& covered, int rings) {
    const int W = img.width, H = img.height, C = img.channels;
    for (int r = 0; r < rings; ++r) {
        std::vector<char> next = covered;
        Image src = img;
        for (int j = 0; j < H; ++j)
            for (int i = 0; i < W; ++i) {
                if (covered[static_cast<std::size_t>(j) * W + i]) continue;
                double sum[4] = {0, 0, 0, 0};
                int count = 0;
                for (int dj = -1; dj <= 1; ++dj)
                    for (int di = -1; di <= 1; ++di) {
                        const int x = i + di, y = j + dj;
                        if ((di == 0 && dj == 0) || x < 0 || y < 0 || x >= W || y >= H) continue;
                        if (!covered[static_cast<std::size_t>(y) * W + x]) continue;
                        const float* p = src.at(x, y);
                        for (int c = 0; c < C; ++c) sum[c] += p[c];
                        ++count;
                    }
                if (!count) continue;
                float* d = img.at(i, j);
                for (int c = 0; c < C; ++c) d[c] = static_cast<float>(sum[c] / count);
                next[static_cast<std::size_t>(j) * W + i] = 1;
            }
        covered.swap(next);
    }
}

}  // namespace ibl::scene
