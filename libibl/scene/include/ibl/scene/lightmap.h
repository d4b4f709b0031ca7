// Light-map atlases: where each point of a mesh stores its baked irradiance
// (docs/render.md "Light maps").
//
// Common principles
//   * A chart is a connected piece of the mesh (triangles sharing vertex
//     indices) with its own texture coordinates uv0: the plane is one chart,
//     the cube six (one per face), the teapot 32 (one per Bezier patch), the
//     UV sphere one. Each chart's uv0 box is mapped onto its own square cell
//     of a g x g grid (g = ceil(sqrt(charts))), inset by kLightmapGutter
//     texels on every side, so no two charts share a texel and bilinear
//     reads at a chart's rim stay in its own (dilated) texels.
//   * Atlas coordinates uv1 are in [0, 1]^2 over a size x size image, (0, 0)
//     the top-left corner of texel (0, 0) (the row index grows with v).
//   * A texel belongs to the triangle that covers its centre (in uv1); its
//     world point and normal are that triangle's, interpolated.
#pragma once
#include <cstdint>
#include <vector>

#include <glm/mat4x4.hpp>
#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include "ibl/error.h"
#include "ibl/image.h"
#include "ibl/scene/mesh.h"

namespace ibl::scene {

inline constexpr int kLightmapGutter = 2;  // texels between a chart and its cell's edge

struct LightmapAtlas {
    int size = 0;                   // texels per side
    int charts = 0;
    std::vector<glm::vec2> uv;      // uv1 per vertex
};
// Fails when the mesh has no uv0 or the cells would hold fewer than
// 2 texels inside their gutters (size too small for the chart count).
Result<LightmapAtlas> lightmapAtlas(const Mesh& mesh, int size);

// The texels a mesh's triangles cover, with their world points and
// normals (worldFromObject applied; normals interpolated, normalised).
struct LightmapTexel {
    int i = 0, j = 0;  // column, row
    glm::dvec3 p{0.0}, n{0, 1, 0};
};
std::vector<LightmapTexel> lightmapTexels(const Mesh& mesh, const LightmapAtlas& atlas,
                                          const glm::dmat4& worldFromObject);

// Fills the texels not covered (covered[j * width + i] == 0) by the mean of
// their covered 8-neighbours, ring after ring, `rings` times (the gutter:
// bilinear reads across a chart's rim see the rim's values, not black).
void dilateLightmap(Image& img, std::vector<char>& covered, int rings);

}  // namespace ibl::scene
