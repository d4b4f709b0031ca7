// The geometry of the scene's lights and shadows, computed on the CPU for
// the GL front end to draw (docs/render.md "Lights and shadows"): where a
// light's rays go, the planar projection onto a receiver plane, the frames of
// shadow maps, and shadow volumes.
//
// Common principles
//   * World space, double precision; a light's rays travel along
//     rayDirection(light, p) (the scene's "direction" for directional
//     lights, from the position through p for point and spot lights).
//   * Pure functions of the scene's data: nothing here touches GL.
#pragma once
#include <cstdint>
#include <optional>
#include <vector>

#include <glm/mat4x4.hpp>
#include <glm/vec3.hpp>
#include <glm/vec4.hpp>

#include "ibl/scene/mesh.h"
#include "ibl/scene/scene.h"

namespace ibl::scene {

// The unit direction a light's ray travels at p (towards p for point and
// spot lights; p at the light's position gives the spot's direction, or +Y
// for a point light).
glm::dvec3 rayDirection(const Light& l, const glm::dvec3& p);

// A world box (conservative: the transformed corners of the object box).
struct Bounds {
    glm::dvec3 lo{1e300}, hi{-1e300};
    bool empty() const { return lo.x > hi.x; }
    void add(const glm::dvec3& p);
    void add(const Bounds& b);
    glm::dvec3 corner(int k) const { return {(k & 1) ? hi.x : lo.x, (k & 2) ? hi.y : lo.y, (k & 4) ? hi.z : lo.z}; }
    glm::dvec3 centre() const { return 0.5 * (lo + hi); }
    double radius() const;                          // of the enclosing sphere about centre()
    double distanceTo(const glm::dvec3& p) const;  // 0 inside
};
Bounds worldBounds(const Mesh& m, const glm::dmat4& worldFromObject);

// The world plane of a "plane" object, (n, d) with n.x + d = 0 and n its
// unit +Y side.
glm::dvec4 worldPlane(const glm::dmat4& worldFromObject);

// Planar ("fake") shadow: the 4x4 matrix projecting world points onto
// `plane` along the light's rays (Blinn 1988, "Me and my (fake) shadow"):
// with the light as a homogeneous point L (position, 1) or direction at
// infinity (-direction, 0), M = (plane . L) I - L plane^T. A point x maps to
// M x, on the plane. It is meaningful for points between the light and the
// plane; planarClip gives two clip distances that are >= 0 exactly there
// (on the light's side of the plane; for point lights, nearer the plane
// than the light).
glm::dmat4 planarShadowMatrix(const glm::dvec4& plane, const Light& l);
// (s (n.x + d), s (h_light - (n.x + d)) or 1): s = the light side's sign.
struct PlanarClip {
    glm::dvec4 side;   // clip distance 0 = dot(side, (x, 1))
    glm::dvec4 light;  // clip distance 1 = dot(light, (x, 1)); (0, 0, 0, 1) for directional lights
};
PlanarClip planarClip(const glm::dvec4& plane, const Light& l);

// A shadow map's frame. Directional lights: an orthographic map whose
// axes are perpendicular to the light's direction, fitted to `receivers`;
// spots: a perspective map around the spot's axis with half-angle
// outer_angle (+2%); point lights: a cube map (six 90-degree faces, GL's
// cube orientation) centred at the light. The stored value is the
// light-space distance t (directional: dot(x, direction); else |x - light|).
struct ShadowMapFrame {
    bool cube = false;
    glm::dmat4 clipFromWorld{1.0};  // 2D maps
    std::array<glm::dmat4, 6> faceClipFromWorld{};  // cube: GL face order +X, -X, +Y, -Y, +Z, -Z
    // The world size of one texel at the fragment: texelAt1 for an
    // orthographic map, texelAt1 * t for perspective and cube maps (t the
    // distance from the light).
    double texelAt1 = 0.0;
    bool perspective = false;
    double nearT = 0.0, farT = 0.0;  // the range of t the map covers
};
ShadowMapFrame shadowMapFrame(const Light& l, const Bounds& receivers, int size);

// Adjacency of a mesh's triangles through welded positions (vertices
// within 1e-6 of the bounding box's diagonal are one).
struct EdgeMesh {
    std::vector<std::uint32_t> weld;  // per vertex: the welded vertex id
    bool closed = false;  // every welded edge is shared by exactly two triangles, in opposite directions
};
EdgeMesh buildEdgeMesh(const Mesh& m);

// A shadow volume: triangles (counter-clockwise seen from outside) as
// world-space homogeneous points; w = 0 are points at infinity (the far caps
// and the far edges of the sides) unless `extrude` > 0 gives them a finite
// length along the rays (for drawing the volume as a wireframe and for
// tests of its closure).
//
// Construction (z-fail ready: the volume is closed). Each selected triangle
// T, oriented so that its normal faces away from the light, casts the prism
// of points T + s r, s >= 0, along the rays r: the near cap T (reversed), the
// far cap T at infinity, a side quad per edge. Sides shared by two selected
// triangles traversing the edge in opposite directions cancel and are left
// out; what remains are the silhouette edges. For a closed mesh the selected
// triangles are those facing away from the light (its dark side: the lit side
// never lies inside its own volume, whatever the tessellation); for an open
// mesh (the teapot, a plane) every triangle, turned away from the light (a
// two-sided surface's shadow). A point's stencil count is the number of
// prisms holding it: > 0 in shadow. The near caps start `offset` along the
// ray (against self-shadowing of open meshes' lit side).
struct ShadowVolume {
    std::vector<glm::vec4> vertices;  // 3 per triangle
    std::size_t capTriangles = 0, sideTriangles = 0;
};
ShadowVolume shadowVolume(const Mesh& m, const EdgeMesh& edges, const glm::dmat4& worldFromObject, const Light& l,
                          double offset, double extrude = 0.0);

// The normalisation of the glossy GGX kernel's lobe (CONVENTIONS.md
// "Integrals", split sum with n = v = m): integral over the hemisphere of
// W(l) = D(h) / 4 max(0, m.l), h = normalize(m + l), for perceptual
// roughness p in (0, 1]. A light of irradiance E in direction l adds
// tint E W(l) / that integral to a glossy ggx material.
double ggxLobeIntegral(double p);

}  // namespace ibl::scene
