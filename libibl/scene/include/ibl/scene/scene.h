// The scene file of `ibl render` (JSON, version 1): what it says, validated.
//
// The schema, every key with its type, default and range, is documented in
// docs/scene.md; this header is its C++ form. Field names here follow the
// JSON keys (fov_y -> fovYDeg: the unit is in the name).
//
// Common principles
//   * Directions and rotations are those of CONVENTIONS.md and of the CLI:
//     probe.from / convention / rotate mean what `ibl convert`'s --from,
//     --convention and --rotate mean (worldFromFile = R(rotate) * C).
//   * Paths in the file are relative to the scene file's folder (absolute
//     paths as given); Scene holds them resolved.
//   * Validation is complete: unknown keys, wrong types, out-of-range values,
//     NaN/Inf (JSON cannot hold them; numbers that overflow a double, such
//     as 1e999, are refused with their JSON path), unknown material names,
//     unknown layout/convention/type/kernel/shape names and missing
//     required keys are
//     each one error line "FILE: JSON.PATH: problem", e.g.
//     "scene.json: objects[2].material: unknown material 'mirorr'".
//     Keys that belong to another material type or shape are errors naming
//     the type ("materials.m.exponent: not a key of a 'mirror' material
//     (keys: type, tint)"); a key an object names twice is an error (JSON
//     parsers would keep the last value silently). Integers are required
//     where the header says int (512.0 is one, 512.5 is not).
//     Files named by the scene (probe, meshes) are checked to exist and be
//     regular files when the scene is loaded; their contents are read later
//     (meshes by loadMesh, the probe by the CLI's probe reader).
#pragma once
#include <array>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <glm/mat4x4.hpp>
#include <glm/vec3.hpp>

#include "ibl/error.h"
#include "ibl/layout.h"

namespace ibl::scene {

using Rgb = std::array<double, 3>;
using dvec3 = glm::dvec3;

struct ProbeSpec {
    std::string path;             // resolved; required
    std::optional<Layout> from;   // "from": a layout name; absent = detect as the CLI does
    std::string convention;       // "convention": a preset name of findConvention; "" = ours
    dvec3 rotateDeg{0, 0, 0};     // "rotate": [yaw, pitch, roll] degrees
    double exposure = 0.0;        // "exposure": stops, [-64, 64]; the probe is scaled by 2^exposure
};

struct Camera {
    dvec3 position{0, 0, 4};  // "position"
    dvec3 target{0, 0, 0};    // "target" (!= position)
    dvec3 up{0, 1, 0};        // "up" (not parallel to target - position)
    double fovYDeg = 30.0;    // "fov_y": vertical field of view, degrees, in (0, 180)
};

struct ImageSpec {
    int width = 512;   // "width"  [1, 16384]
    int height = 512;  // "height" [1, 16384]
    int samples = 1;   // "samples": per pixel per axis, [1, 16]; pixel = box average
};

enum class BackgroundKind { probe, blurred, color, transparent };
struct Background {
    BackgroundKind kind = BackgroundKind::probe;  // "probe" | {"blurred": p} | [r, g, b] | "transparent"
    double roughness = 0.0;                       // blurred: GGX perceptual roughness in (0, 1]
    Rgb color{0, 0, 0};                           // color: radiance, finite, >= 0
};

// Material types: the table in docs/scene.md gives each one's formula.
// Names are the JSON spellings ("mirror", ...); parse* returns nullopt for
// any other text (no aliases).
enum class MaterialType { mirror, spheremap, glossy, chrome, diffuse, pbr, flat };
inline constexpr int kMaterialTypeCount = 7;
const char* materialTypeName(MaterialType t);
std::optional<MaterialType> parseMaterialType(std::string_view name);

enum class GlossyKernel { phong, gauss, ggx };
inline constexpr int kGlossyKernelCount = 3;
const char* glossyKernelName(GlossyKernel k);
std::optional<GlossyKernel> parseGlossyKernel(std::string_view name);

enum class IrradianceMode { sh, map };
inline constexpr int kIrradianceModeCount = 2;
const char* irradianceModeName(IrradianceMode m);
std::optional<IrradianceMode> parseIrradianceMode(std::string_view name);

// pbr specular: "split_sum" (the prefiltered GGX chain times the DFG
// table, one lookup) or "fis" (filtered importance sampling per pixel:
// fis_samples GGX half vectors, each read from the radiance cube's
// area-averaged mip chain at the level its sample density selects; the
// single-scattering integral itself instead of its split approximation).
enum class PbrSpecular { splitSum, fis };
inline constexpr int kPbrSpecularCount = 2;
inline constexpr int kMaxFisSamples = 4096;
const char* pbrSpecularName(PbrSpecular m);
std::optional<PbrSpecular> parsePbrSpecular(std::string_view name);

struct Material {
    std::string name;  // its key in "materials" (not empty)
    MaterialType type = MaterialType::diffuse;  // "type", required
    // mirror, spheremap, glossy, chrome: "tint" [r, g, b] >= 0, default [1, 1, 1]
    Rgb tint{1, 1, 1};
    // glossy: "kernel" phong | gauss | ggx (default ggx) with its parameter:
    // "exponent" (phong, > 0, default 64), "sharpness" (gauss, > 0, default
    // 100), "roughness" (ggx, (0, 1], default 0.3)
    GlossyKernel kernel = GlossyKernel::ggx;
    double exponent = 64.0;
    double sharpness = 100.0;
    // glossy ggx and pbr: perceptual roughness (pbr: [0, 1], default 0.5)
    double roughness = 0.3;
    // diffuse: "albedo" [r, g, b] in [0, 1] (default [0.8, 0.8, 0.8]),
    // "irradiance" sh | map (default sh), "sh_order" [0, 16] (default 2; sh only)
    Rgb albedo{0.8, 0.8, 0.8};
    IrradianceMode irradiance = IrradianceMode::sh;
    int shOrder = 2;
    // pbr: "base_color" [r, g, b] in [0, 1] (default [1, 1, 1]), "metallic"
    // [0, 1] (default 0), "roughness" (above), "multiscatter" bool (default
    // true), "specular" split_sum | fis (default split_sum), "fis_samples"
    // [1, 4096] (default 64; fis only)
    Rgb baseColor{1, 1, 1};
    double metallic = 0.0;
    bool multiscatter = true;
    PbrSpecular specular = PbrSpecular::splitSum;
    int fisSamples = 64;
    // flat: "color" [r, g, b] >= 0 (default [1, 1, 1]): Lo = color, unlit
    // (the raster baseline of the benchmarks)
    Rgb color{1, 1, 1};
    // every type: "opacity" k in [0, 1] (default 1). Below 1 the object is
    // drawn after the opaque ones, blended C = k C_object + (1 - k) C_behind
    // (scene "transparency" says how: sorted back to front, or weighted
    // blended order-independent).
    double opacity = 1.0;
};

enum class ShapeKind { sphere, teapot, torus, plane, cube, mesh };
inline constexpr int kShapeKindCount = 6;
const char* shapeKindName(ShapeKind k);
std::optional<ShapeKind> parseShapeKind(std::string_view name);

struct Object {
    ShapeKind shape = ShapeKind::sphere;  // "shape", required
    double radius = 1.0;                  // sphere: "radius" > 0
    int subdivisions = 10;                // teapot: "subdivisions" [1, 128] per patch side
    double major = 1.0, minor = 0.25;     // torus: "major" > "minor" > 0
    double size = 1.0;                    // plane (side, default 10) and cube (edge, default 1): "size" > 0
    std::string meshPath;                 // mesh: "path" (resolved), .gltf, .glb or .obj; required
    dvec3 position{0, 0, 0};              // "position"
    dvec3 rotateDeg{0, 0, 0};             // "rotate": [yaw, pitch, roll] degrees, R = Ry Rx Rz
    dvec3 scale{1, 1, 1};                 // "scale": a number or [x, y, z], each > 0
    std::string material;                 // "material": a key of "materials"; required except
                                          // for meshes (then "" = the file's own materials)
    bool castShadow = true;               // "cast_shadow": occludes the scene's lights (shadow != none)
    std::string lightmapPath;             // "lightmap": a light map (EXR) baked by `ibl lightmap`, resolved;
                                          // "" = none; only for a "diffuse" material
};

// Lights besides the probe (docs/scene.md "lights"). Radiometry: E is the
// irradiance the light gives a surface facing it, colour * intensity for a
// directional light, colour * intensity / d^2 for point and spot lights (d
// the distance; intensity is then a radiant intensity), times the spot's
// cone factor; a material's direct term is its BRDF f: Lo = f(l, v) E
// max(0, n.l) (the glossy kernels: Lo = tint K(r.l) E).
enum class LightType { directional, point, spot };
inline constexpr int kLightTypeCount = 3;
const char* lightTypeName(LightType t);
std::optional<LightType> parseLightType(std::string_view name);

// How a light's shadows are drawn (docs/render.md "Shadows"): none, planar
// projection onto the plane objects, a shadow map (depth from the light,
// percentage-closer filtered), or stencil shadow volumes (z-fail).
enum class ShadowTechnique { none, planar, map, volume };
inline constexpr int kShadowTechniqueCount = 4;
const char* shadowTechniqueName(ShadowTechnique t);
std::optional<ShadowTechnique> parseShadowTechnique(std::string_view name);

inline constexpr int kMaxLights = 4;

struct Light {
    LightType type = LightType::directional;  // "type", required
    dvec3 direction{0, -1, 0};  // directional, spot: "direction" the light travels (unit once read; not zero)
    dvec3 position{0, 0, 0};    // point, spot: "position"
    Rgb color{1, 1, 1};         // "color" >= 0
    double intensity = 1.0;     // "intensity" >= 0 (directional: irradiance; point, spot: radiant intensity)
    // spot: "inner_angle" and "outer_angle", half-angles in degrees,
    // 0 <= inner < outer <= 90 (defaults 0 and 30); the cone factor is
    // glTF's KHR_lights_punctual: clamp((cos a - cos outer) / (cos inner - cos outer), 0, 1)^2
    double innerDeg = 0.0, outerDeg = 30.0;
    // directional: "sun": "auto" takes direction, colour and irradiance from
    // the probe's brightest cap (ibl/integrate.h splitSun), and the maps of
    // the materials that light lights are made from the probe without it;
    // "direction", "color" and "intensity" are then not allowed. At most one.
    bool sunAuto = false;
    ShadowTechnique shadow = ShadowTechnique::none;  // "shadow"
    int mapSize = 1024;  // map: "map_size", texels per side [16, 8192]
    int pcf = 3;         // map: "pcf", percentage-closer filter taps per axis, odd in [1, 9] (1 = off)
};

// How transparent objects (opacity < 1) are composited.
enum class TransparencyMode { sorted, oit };
inline constexpr int kTransparencyModeCount = 2;
const char* transparencyModeName(TransparencyMode m);
std::optional<TransparencyMode> parseTransparencyMode(std::string_view name);

struct Scene {
    std::string path;  // the scene file (as given)
    int version = 1;   // "version": optional, must be 1 when present
    ProbeSpec probe;
    Camera camera;
    ImageSpec image;
    Background background;
    std::map<std::string, Material> materials;
    std::vector<Object> objects;  // at least one
    std::vector<Light> lights;    // "lights": at most kMaxLights
    TransparencyMode transparency = TransparencyMode::sorted;  // "transparency"
};

// Reads and validates a scene file. Errors: "FILE: JSON.PATH: problem" (or
// "FILE: cannot read (reason)" for unreadable files and "FILE: JSON syntax
// error at line L, column C: ..." for text that is not JSON). Resolved paths
// are absolute and lexically normalised (relative ones through the current
// directory when the scene path itself is relative).
Result<Scene> loadScene(const std::string& path);
// The same for text already in memory; `path` names it in messages and is
// the base of relative paths.
Result<Scene> parseScene(std::string_view jsonText, const std::string& path);

// An object's placement: world = T(position) R(rotate) S(scale) object
// (R = Ry Rx Rz of CONVENTIONS.md), the same for every renderer.
glm::dmat4 objectWorldFromObject(const Object& o);

}  // namespace ibl::scene
