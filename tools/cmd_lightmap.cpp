// `ibl lightmap SCENE OUT_DIR`: bakes the light maps of a scene's diffuse
// objects (ibl::reference bakeLightmap: the probe and the lights, with
// occlusion by the scene, at each texel of the object's atlas), writes one
// EXR per object and a copy of the scene that reads them
// (docs/render.md "Light maps").
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>

#include <nlohmann/json.hpp>

#include "bench_common.h"
#include "cli_common.h"
#include "ibl/reference/reference.h"
#include "ibl/scene/lightmap.h"
#include "render_setup.h"
#include "scene_input.h"

namespace ibl::cli {
namespace {

namespace fs = std::filesystem;

struct LightmapArgs {
    std::string scene, outDir, objects, method = "mis";
    int size = 64, samples = 1024, threads = 0;
    std::uint64_t seed = 1;
    bool quiet = false, json = false;
};

int runLightmap(const LightmapArgs& a) {
    if (a.size < 8 || a.size > 4096) usageError("--size: " + std::to_string(a.size) + " out of range [8, 4096]");
    if (a.samples < 1 || a.samples > (1 << 20))
        usageError("--samples: " + std::to_string(a.samples) + " out of range [1, 1048576]");
    const auto method = parseIntegrateMethod(a.method);
    if (!method || !isMonteCarlo(*method))
        usageError("--method: '" + a.method + "' is not a Monte Carlo method (uniform, cosine, brdf, env, mis)");
    scene::Scene sc = unwrap(scene::loadScene(a.scene));
    // Which objects: the listed ones, else every object with a diffuse material.
    std::vector<int> which;
    if (!a.objects.empty()) {
        for (int k : parseCountList("--objects", a.objects, 0, static_cast<int>(sc.objects.size()) - 1)) {
            const scene::Object& o = sc.objects[k];
            if (o.material.empty() || sc.materials.at(o.material).type != scene::MaterialType::diffuse)
                usageError("--objects: objects[" + std::to_string(k) + "] has no 'diffuse' material (light maps hold "
                           "the irradiance of diffuse surfaces)");
            which.push_back(k);
        }
    } else {
        for (std::size_t k = 0; k < sc.objects.size(); ++k) {
            const scene::Object& o = sc.objects[k];
            if (!o.material.empty() && sc.materials.at(o.material).type == scene::MaterialType::diffuse)
                which.push_back(static_cast<int>(k));
        }
    }
    if (which.empty()) inputError(a.scene + ": no object has a 'diffuse' material: nothing to bake");
    std::error_code ec;
    fs::create_directories(a.outDir, ec);
    if (ec || !fs::is_directory(a.outDir)) inputError(a.outDir + ": cannot create the folder (" + ec.message() + ")");

    SceneProbe sp = readSceneProbe(sc, BadPixelPolicy::error, a.quiet);
    // The sun as a light: its shadow is baked with the rest, and the probe's
    // integral is taken over the probe without it (not counted twice).
    const std::optional<SunSplit> sun = applySunAuto(sc, sp, a.quiet || a.json);
    const Image& probe = sun ? sun->remainder : sp.in.loaded.image;
    std::vector<std::unique_ptr<scene::Mesh>> meshes;
    std::vector<reference::Object> objects;
    for (std::size_t k = 0; k < sc.objects.size(); ++k) {
        const scene::Object& o = sc.objects[k];
        meshes.push_back(std::make_unique<scene::Mesh>(objectMesh(sc, o, static_cast<int>(k))));
        objects.push_back({meshes.back().get(), scene::objectWorldFromObject(o),
                           o.material.empty() ? nullptr : &sc.materials.at(o.material)});
    }
    const auto setup = setupOf<reference::Setup>(sc, sp.worldFromFile);
    const std::vector<scene::Light>& lights = sc.lights;  // as the GL draws them (exposure scales the probe only)

    nlohmann::json report = nlohmann::json::array();
    nlohmann::json doc = nlohmann::json::parse(std::ifstream(a.scene), nullptr, false);
    if (doc.is_discarded()) inputError(a.scene + ": cannot read the scene again");
    for (int k : which) {
        Progress progress("ibl lightmap: objects[" + std::to_string(k) + "]", a.quiet || a.json);
        reference::LightmapOptions lo;
        lo.size = a.size;
        lo.method = *method;
        lo.samples = a.samples;
        lo.seed = a.seed;
        lo.exec.threads = a.threads;
        lo.exec.progress = progress.callback();
        const reference::Lightmap map = unwrap(
            reference::bakeLightmap(setup, probe, sp.in.layout, objects, lights, k, lo), kExitFailure,
            a.scene + ": objects[" + std::to_string(k) + "]");
        progress.finish();
        double maxRel = 0.0, sumRel = 0.0;
        int n = 0;
        for (std::size_t t = 0; t < map.irradiance.pixelCount(); ++t) {
            const float* e = &map.irradiance.pixels[3 * t];
            const float* se = &map.stderror.pixels[3 * t];
            const double lum = 0.2126 * e[0] + 0.7152 * e[1] + 0.0722 * e[2];
            const double seLum = 0.2126 * se[0] + 0.7152 * se[1] + 0.0722 * se[2];
            if (seLum <= 0.0 || lum <= 0.0) continue;
            maxRel = std::max(maxRel, seLum / lum);
            sumRel += seLum / lum;
            ++n;
        }
        const std::string name = "lightmap_" + std::to_string(k) + ".exr";
        const std::string path = (fs::path(a.outDir) / name).string();
        WriteOptions wo;
        wo.format = FileFormat::exr;
        wo.metadata["ibl:lightmap"] = "irradiance E (linear) over the atlas of objects[" + std::to_string(k) + "] of " +
                                      a.scene + " (docs/render.md \"Light maps\")";
        wo.metadata["ibl:lightmapCharts"] = std::to_string(map.charts);
        char buf[160];
        std::snprintf(buf, sizeof buf, "%s, %d samples per texel, seed %llu; relative standard error mean %.3g, max %.3g",
                      integrateMethodName(*method), a.samples, static_cast<unsigned long long>(a.seed),
                      n ? sumRel / n : 0.0, maxRel);
        wo.metadata["ibl:lightmapEstimate"] = buf;
        wo.metadata["ibl:probe"] = sc.probe.path;
        auto wr = writeImage(path, map.irradiance, wo);
        if (!wr) inputError(wr.error().message);
        doc["objects"][k]["lightmap"] = fs::absolute(path).lexically_normal().string();
        nlohmann::json r = {{"object", k},         {"file", path},       {"size", a.size},
                            {"charts", map.charts}, {"texels", map.texels}, {"seconds", map.seconds},
                            {"mean_rel_stderror", n ? sumRel / n : 0.0}, {"max_rel_stderror", maxRel}};
        report.push_back(r);
        if (!a.quiet && !a.json)
            std::fprintf(stderr, "ibl lightmap: %s: objects[%d], %d^2, %d charts, %d texels in %.2f s, "
                                 "relative standard error mean %.2g%%, max %.2g%%\n",
                         path.c_str(), k, a.size, map.charts, map.texels, map.seconds, 100.0 * (n ? sumRel / n : 0.0),
                         100.0 * maxRel);
    }
    // The scene that reads them: paths made absolute (the copy lives elsewhere).
    doc["probe"]["path"] = sc.probe.path;
    for (std::size_t k = 0; k < sc.objects.size(); ++k)
        if (sc.objects[k].shape == scene::ShapeKind::mesh) doc["objects"][k]["path"] = sc.objects[k].meshPath;
    const std::string sceneName = fs::path(a.scene).filename().string();
    writeTextFile(a.outDir, sceneName, doc.dump(2) + "\n");
    const std::string scenePath = (fs::path(a.outDir) / sceneName).string();
    if (a.json) {
        nlohmann::json j = {{"scene", scenePath}, {"lightmaps", report}};
        std::printf("%s\n", j.dump().c_str());
    } else if (!a.quiet) {
        std::fprintf(stderr, "ibl lightmap: %s reads them (ibl render %s OUT.png)\n", scenePath.c_str(),
                     scenePath.c_str());
    }
    return kExitOk;
}

}  // namespace

Action setupLightmap(CLI::App& sub) {
    auto a = std::make_shared<LightmapArgs>();
    sub.add_option("SCENE", a->scene, "scene file (JSON, docs/scene.md)")->required();
    sub.add_option("OUT_DIR", a->outDir, "folder for lightmap_K.exr (one per object) and the scene that reads them")
        ->required();
    sub.add_option("--size", a->size, "texels per side of each light map (default 64)")->type_name("N");
    sub.add_option("--samples", a->samples, "Monte Carlo samples of the probe per texel (default 1024)")
        ->type_name("N");
    sub.add_option("--method", a->method, "Monte Carlo method of the probe's integral (default mis)")
        ->type_name("METHOD");
    sub.add_option("--objects", a->objects, "indices of the objects to bake (default: every diffuse object)")
        ->type_name("K,K,...");
    sub.add_option("--seed", a->seed, "seed (the maps are the same for a seed at any thread count)")->type_name("N");
    sub.add_option("--threads", a->threads, "worker threads (default 0 = all cores)")->type_name("N");
    sub.add_flag("--json", a->json, "print one JSON line: the maps, their sizes, times and standard errors");
    sub.add_flag("--quiet,-q", a->quiet, "no progress line and no summary");
    return [a] { return runLightmap(*a); };
}

}  // namespace ibl::cli
