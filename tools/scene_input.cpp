// Scene inputs shared by `ibl render` and `ibl lightmap` (scene_input.h).
#include "scene_input.h"

#include <cmath>
#include <cstdio>
#include <string>

#include <glm/geometric.hpp>

#include "cli_common.h"
#include "ibl/orient.h"

namespace ibl::cli {

using glm::dmat3;

SceneProbe readSceneProbe(const scene::Scene& sc, BadPixelPolicy badPixels, bool quiet) {
    SceneProbe sp;
    InputProbe& in = sp.in;
    try {
        in = readCheckedProbe(sc.probe.path, sc.probe.from, ReadOptions{}, badPixels, quiet);
    } catch (const CliError& e) {
        throw CliError(e.exitCode(), sc.path + ": probe.path: " + e.what());
    }
    dmat3 conventionM(1.0);
    if (!sc.probe.convention.empty()) {
        const Convention c = unwrap(findConvention(sc.probe.convention), kExitFailure, sc.path + ": probe.convention");
        if (isCubeLayout(in.layout))
            applyCubeFaceOrder(in.loaded.image, in.layout, c);
        else if (c.cubeOnly)
            inputError(sc.path + ": probe.convention: " + c.name + " applies to cube layouts only, but " +
                       sc.probe.path + " is " + layoutName(in.layout));
        conventionM = c.worldFromFile;
    }
    sp.worldFromFile =
        rotationYawPitchRollDeg(sc.probe.rotateDeg.x, sc.probe.rotateDeg.y, sc.probe.rotateDeg.z) * conventionM;
    return sp;
}

std::optional<SunSplit> applySunAuto(scene::Scene& sc, const SceneProbe& sp, bool quiet) {
    std::optional<SunSplit> sun;
    for (std::size_t k = 0; k < sc.lights.size(); ++k) {
        scene::Light& l = sc.lights[k];
        if (!l.sunAuto) continue;
        const PreparedProbe prepared =
            unwrap(PreparedProbe::create(sp.in.loaded.image, sp.in.layout), kExitFailure, sc.probe.path);
        sun = splitSun(prepared);
        if (!sun)
            inputError(sc.path + ": lights[" + std::to_string(k) + "].sun: " + sc.probe.path +
                       " has no sun (no isolated cluster of texels over 100x the mean luminance within 3 degrees)");
        l.direction = -glm::normalize(sp.worldFromFile * sun->cap.direction);
        const double scale = std::exp2(sc.probe.exposure);
        l.color = {sun->irradiance[0] * scale, sun->irradiance[1] * scale, sun->irradiance[2] * scale};
        l.intensity = 1.0;
        if (!quiet)
            std::fprintf(stderr,
                         "%s: sun: direction (%.4f, %.4f, %.4f) (world, the light travels the other way), "
                         "irradiance (%.4g, %.4g, %.4g), %.2f%% of the probe's energy, %d texels\n",
                         commandName().c_str(), -l.direction.x, -l.direction.y, -l.direction.z, l.color[0],
                         l.color[1], l.color[2], 100.0 * sun->cap.energyFraction, sun->cap.texels);
    }
    return sun;
}

// The mesh of an object (built-in shapes tessellated, files loaded).
scene::Mesh objectMesh(const scene::Scene& sc, const scene::Object& o, int index) {
    switch (o.shape) {
        case scene::ShapeKind::sphere: return scene::makeSphere(o.radius);
        case scene::ShapeKind::teapot: return scene::makeTeapot(o.subdivisions);
        case scene::ShapeKind::torus: return scene::makeTorus(o.major, o.minor);
        case scene::ShapeKind::plane: return scene::makePlane(o.size);
        case scene::ShapeKind::cube: return scene::makeCube(o.size);
        case scene::ShapeKind::mesh: {
            auto m = scene::loadMesh(o.meshPath);
            if (!m) inputError(sc.path + ": objects[" + std::to_string(index) + "].path: " + m.error().message);
            return std::move(m.value());
        }
    }
    return {};
}

}  // namespace ibl::cli
