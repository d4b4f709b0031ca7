// What `ibl render` and `ibl lightmap` read from a scene besides the file
// itself: its probe (as `ibl convert` reads it, with the scene's convention
// and rotation), the probe's sun for "sun": "auto" lights, and the objects'
// meshes.
#pragma once
#include <optional>

#include <glm/mat3x3.hpp>

#include "cli_probe.h"
#include "ibl/integrate.h"
#include "ibl/scene/mesh.h"
#include "ibl/scene/scene.h"

namespace ibl::cli {

struct SceneProbe {
    InputProbe in;
    glm::dmat3 worldFromFile{1.0};  // R(rotate) * C(convention)
};
// Errors name the scene and its key ("scene.json: probe.path: ...").
SceneProbe readSceneProbe(const scene::Scene& sc, BadPixelPolicy badPixels, bool quiet);

// Resolves the scene's "sun": "auto" light (at most one) from the probe
// (ibl::splitSun): its direction, colour (the irradiance times
// 2^exposure) and intensity 1; says what it found unless quiet. Returns the
// split (its remainder is the probe for the lit maps), or nullopt when no
// light asks for the sun. A probe without a sun is a one-line error.
std::optional<SunSplit> applySunAuto(scene::Scene& sc, const SceneProbe& probe, bool quiet);

// The mesh of an object (built-in shapes tessellated, files loaded).
scene::Mesh objectMesh(const scene::Scene& sc, const scene::Object& o, int index);

}  // namespace ibl::cli
