// `ibl render SCENE.json OUT.exr|OUT.png`: renders a scene's objects lit by
// its probe with the GL front end (OSMesa). A thin layer: the scene file is
// read and validated by ibl::scene, the maps its materials need are planned
// and computed by ibl::scene / ibl::ibl, ibl::gl draws them.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <string_view>
#include <utility>

#include <nlohmann/json.hpp>

#include "cli_common.h"
#include "cli_probe.h"
#include "ibl/gl/context.h"
#include "ibl/gl/renderer.h"
#include "ibl/integrate.h"
#include "ibl/orient.h"
#include "ibl/reference/reference.h"
#include "ibl/scene/lightmap.h"
#include "ibl/scene/mesh.h"
#include "ibl/scene/products.h"
#include "ibl/scene/scene.h"
#include "ibl/tonemap.h"
#include "render_setup.h"
#include "scene_input.h"

namespace ibl::cli {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

// The methods --reference takes: the exhaustive quadrature and the Monte
// Carlo methods, in the enum's order ("reference, uniform, ... or product").
std::string referenceMethodList(std::string_view last = " or ") {
    std::string s;
    std::vector<const char*> names;
    for (IntegrateMethod m : kAllIntegrateMethods)
        if (m == IntegrateMethod::reference || isMonteCarlo(m)) names.push_back(integrateMethodName(m));
    for (std::size_t k = 0; k < names.size(); ++k) {
        if (k) s += k + 1 == names.size() ? last : std::string_view(", ");
        s += names[k];
    }
    return s;
}

struct RenderArgs {
    std::string scene, out;
    std::optional<int> width, height, samples;
    int repeat = 1;
    std::string exposure, tonemap = "none", aov;
    bool json = false, quiet = false, showVolumes = false;
    std::string lightmapFilter = "bilinear";
    // --reference: the CPU ground truth (ibl::reference)
    bool reference = false;
    std::string method = "mis", targetError, sun = "auto", occlusion = "off", badPixels = "error";
    int mcSamples = 256, maxSamples = 1 << 16, threads = 0;
    std::uint64_t seed = 1;
};

double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

struct Aovs {
    bool normal = false, depth = false, mask = false;
    bool any() const { return normal || depth || mask; }
};

Aovs parseAovs(const std::string& text) {
    Aovs a;
    if (text.empty()) return a;
    std::size_t b = 0;
    while (b <= text.size()) {
        std::size_t e = text.find(',', b);
        if (e == std::string::npos) e = text.size();
        const std::string w = text.substr(b, e - b);
        if (w == "normal")
            a.normal = true;
        else if (w == "depth")
            a.depth = true;
        else if (w == "mask")
            a.mask = true;
        else
            usageError("--aov: unknown output '" + w + "' (expected normal, depth, mask, comma-separated)");
        b = e + 1;
    }
    return a;
}

// OUT.exr -> OUT.normal.exr
std::string aovPath(const std::string& out, const char* name) {
    fs::path p(out);
    return (p.parent_path() / (p.stem().string() + "." + name + ".exr")).string();
}


// The frame's colour as written: RGB unless the background is transparent
// (RGBA, straight alpha for PNG), the PNG display curve applied.
Image outputColor(Image color, bool transparent, FileFormat format, Tonemap tonemap, double exposure,
                  WriteOptions& wo) {
    if (!transparent) {
        Image rgb(color.width, color.height, 3);
        for (std::size_t k = 0; k < color.pixelCount(); ++k)
            for (int c = 0; c < 3; ++c) rgb.pixels[3 * k + c] = color.pixels[4 * k + c];
        color = std::move(rgb);
    }
    if (format == FileFormat::png && color.channels == 4) {
        // The resolved colour is premultiplied by coverage; PNG stores straight alpha.
        for (std::size_t k = 0; k < color.pixelCount(); ++k) {
            float* p = &color.pixels[4 * k];
            if (p[3] > 0.0f)
                for (int c = 0; c < 3; ++c) p[c] /= p[3];
        }
    }
    if (format == FileFormat::png) {
        wo.metadata["ibl:tonemap"] = tonemapName(tonemap);
        if (tonemap != Tonemap::none) {
            applyTonemap(color, tonemap, exposure);
        } else {
            wo.exposure = exposure;
        }
    }
    return color;
}

// The --reference options (usage errors before any work); without
// --reference its options are refused.
reference::Options referenceOptions(const RenderArgs& a, const Aovs& aovs) {
    reference::Options ro;
    if (!a.reference) {
        for (const auto& [given, name] :
             {std::pair{a.method != "mis", "--method"}, {!a.targetError.empty(), "--target-error"},
              {a.mcSamples != 256, "--mc-samples"}, {a.sun != "auto", "--sun"}, {a.occlusion != "off", "--occlusion"}})
            if (given) usageError(std::string(name) + ": only with --reference");
        return ro;
    }
    if (aovs.any()) usageError("--aov: not with --reference (it writes OUT.stderr.exr beside OUT)");
    if (a.repeat != 1) usageError("--repeat: not with --reference");
    const auto m = parseIntegrateMethod(a.method);
    if (!m || (*m != IntegrateMethod::reference && !isMonteCarlo(*m)))
        usageError("--method: '" + a.method + "' is not " + referenceMethodList());
    ro.method = *m;
    if (a.mcSamples < 1 || a.mcSamples > (1 << 20)) usageError("--mc-samples must be in [1, 1048576]");
    if (a.maxSamples < a.mcSamples || a.maxSamples > (1 << 24))
        usageError("--max-samples must be in [--mc-samples, 16777216]");
    ro.samples = a.mcSamples;
    ro.maxSamples = a.maxSamples;
    ro.seed = a.seed;
    const auto sun = parseSunMode(a.sun);
    if (!sun) usageError("--sun: '" + a.sun + "' is not " + enumNameList(kSunModeNames, ", ", " or "));
    ro.sun = *sun;
    if (!a.targetError.empty()) {
        ro.targetError = parseFractionOption("--target-error", a.targetError);
        if (ro.method == IntegrateMethod::reference)
            usageError("--target-error: the reference method is deterministic (no error to target)");
    }
    if (a.occlusion != "on" && a.occlusion != "off") usageError("--occlusion: '" + a.occlusion + "' is not on or off");
    ro.occlusion = a.occlusion == "on";
    if (ro.occlusion && ro.method == IntegrateMethod::reference)
        usageError("--occlusion on: needs a Monte Carlo --method (a shadow ray per sample)");
    if (a.threads < 0) usageError("--threads must be >= 0");
    ro.exec.threads = a.threads;
    return ro;
}

// The metadata both renderers write.
void commonMetadata(Metadata& md, const RenderArgs& a, const scene::Scene& sc, const dmat3& worldFromFile) {
    md["ibl:scene"] = a.scene;
    md["ibl:probe"] = sc.probe.path;
    md["ibl:worldFromFile"] = matrixText(worldFromFile);
    md["ibl:commandLine"] = commandLine();
    md["ibl:samples"] = std::to_string(sc.image.samples);
    md["ibl:pixel"] = "box average of samples x samples regular supersamples, linear radiance";
}

// --reference: the scene on the CPU (ibl::reference), written as OUT and
// its per-pixel standard error OUT.stderr.exr (stderr first, OUT last; a
// failed write removes what this run wrote).
int runReference(const RenderArgs& a, const scene::Scene& sc, const InputProbe& in, const dmat3& worldFromFile,
                 const std::vector<reference::Object>& objects, reference::Options ro, FileFormat format,
                 Tonemap tonemap, double exposure, Clock::time_point t0) {
    const auto setup = setupOf<reference::Setup>(sc, worldFromFile);
    Progress progress("ibl render --reference", a.quiet);
    ro.exec.progress = progress.callback();
    reference::Frame frame =
        unwrap(reference::render(setup, in.loaded.image, in.layout, objects, ro), kExitFailure, a.scene);
    progress.finish();
    const reference::Stats& st = frame.stats;

    WriteOptions wo;
    wo.format = format;
    Metadata& md = wo.metadata;
    commonMetadata(md, a, sc, worldFromFile);
    md["ibl:renderer"] = "ibl reference (CPU): " + st.detail;
    char buf[256];
    std::snprintf(buf, sizeof buf, "%s, %d MC samples first round, target %.4g, max %d, seed %llu",
                  integrateMethodName(ro.method), ro.samples, ro.targetError, ro.maxSamples,
                  static_cast<unsigned long long>(ro.seed));
    md["ibl:reference"] = buf;
    std::snprintf(buf, sizeof buf, "total %.4f s, setup %.4f s", st.seconds, st.setupSeconds);
    md["ibl:timings"] = buf;
    std::snprintf(buf, sizeof buf, "max %.4g, mean %.4g, pixels over target %lld", st.maxRelError, st.meanRelError,
                  st.pixelsOverTarget);
    md["ibl:relativeStandardError"] = buf;
    const std::string errPath = aovPath(a.out, "stderr");
    WriteOptions eo;
    eo.format = FileFormat::exr;
    eo.metadata = md;
    eo.metadata["ibl:aov"] = "stderr";
    if (auto r = writeImage(errPath, frame.stderror, eo); !r) inputError(r.error().message);
    Image color = outputColor(std::move(frame.color), sc.background.kind == scene::BackgroundKind::transparent,
                              format, tonemap, exposure, wo);
    if (auto r = writeImage(a.out, color, wo); !r) {
        std::error_code ec;
        fs::remove(errPath, ec);
        inputError(r.error().message);
    }
    if (a.json) {
        nlohmann::json j;
        j["width"] = sc.image.width;
        j["height"] = sc.image.height;
        j["samples"] = sc.image.samples;
        j["method"] = integrateMethodName(ro.method);
        j["mc_samples"] = ro.samples;
        j["target_error"] = ro.targetError;
        j["occlusion"] = ro.occlusion;
        j["seconds"] = st.seconds;
        j["setup_seconds"] = st.setupSeconds;
        j["rays"] = st.rays;
        j["integrals"] = st.integrals;
        j["mc_samples_total"] = st.mcSamples;
        j["rounds"] = st.rounds;
        j["pixels_over_target"] = st.pixelsOverTarget;
        j["max_rel_error"] = st.maxRelError;
        j["mean_rel_error"] = st.meanRelError;
        j["total_seconds"] = since(t0);
        j["output"] = a.out;
        j["stderr_output"] = errPath;
        std::printf("%s\n", j.dump().c_str());
    } else if (!a.quiet) {
        std::fprintf(stderr,
                     "ibl render: %s: reference %dx%d (%s), %lld integrals in %.2f s; relative standard error "
                     "max %.3g, mean %.3g; %s\n",
                     a.out.c_str(), sc.image.width, sc.image.height, st.detail.c_str(), st.integrals, st.seconds,
                     st.maxRelError, st.meanRelError, errPath.c_str());
    }
    return kExitOk;
}

int runRender(const RenderArgs& a) {
    const auto t0 = Clock::now();
    PhaseTimes times("render");
    // Everything the command line says, before any work.
    const FileFormat format = outputFormat(a.out, "");
    if (format != FileFormat::exr && format != FileFormat::png)
        usageError(a.out + ": render writes .exr (linear float) or .png (display-encoded)");
    for (const auto& [name, v] : {std::pair{"--width", a.width}, {"--height", a.height}, {"--samples", a.samples}})
        if (v && (*v < 1 || *v > (std::string_view(name) == "--samples" ? 16 : 16384)))
            usageError(std::string(name) + " must be in [1, " +
                       (std::string_view(name) == "--samples" ? "16" : "16384") + "], not " + std::to_string(*v));
    if (a.repeat < 1 || a.repeat > 1000) usageError("--repeat must be in [1, 1000]");
    const auto tonemap = parseTonemap(a.tonemap);
    if (!tonemap) usageError("--tonemap: unknown curve '" + a.tonemap + "' (expected " + enumNameList(kTonemapNames, ", ", " or ") + ")");
    double exposure = 0.0;
    if (!a.exposure.empty()) exposure = parseNumberOption("--exposure", a.exposure);
    if ((!a.exposure.empty() || *tonemap != Tonemap::none) && format != FileFormat::png)
        usageError("--exposure and --tonemap apply to PNG output only (EXR is linear radiance)");
    const Aovs aovs = parseAovs(a.aov);
    const reference::Options ro = referenceOptions(a, aovs);
    const BadPixelPolicy badPixels = parseBadPixelsOption(a.badPixels);
    checkOutputFolder(a.out, Layout::latlong);
    if (a.reference) checkOutputFolder(aovPath(a.out, "stderr"), Layout::latlong);
    for (const auto& [on, name] : {std::pair{aovs.normal, "normal"}, {aovs.depth, "depth"}, {aovs.mask, "mask"}})
        if (on) checkOutputFolder(aovPath(a.out, name), Layout::latlong);

    scene::Scene sc = unwrap(scene::loadScene(a.scene));
    if (a.width) sc.image.width = *a.width;
    if (a.height) sc.image.height = *a.height;
    if (a.samples) sc.image.samples = *a.samples;
    times.mark("scene");

    SceneProbe sp = readSceneProbe(sc, badPixels, a.quiet);
    InputProbe& in = sp.in;
    const dmat3 worldFromFile = sp.worldFromFile;
    std::optional<SunSplit> sun;
    if (!a.reference) sun = applySunAuto(sc, sp, a.quiet || a.json);
    times.mark("probe");

    // Meshes and draws.
    std::vector<std::unique_ptr<scene::Mesh>> meshes;
    std::vector<gl::DrawItem> items;
    std::vector<std::unique_ptr<Image>> lightmaps;
    bool meshMaterials = false;
    for (std::size_t k = 0; k < sc.objects.size(); ++k) {
        const scene::Object& o = sc.objects[k];
        meshes.push_back(std::make_unique<scene::Mesh>(objectMesh(sc, o, static_cast<int>(k))));
        gl::DrawItem it;
        it.mesh = meshes.back().get();
        it.worldFromObject = scene::objectWorldFromObject(o);
        it.material = o.material.empty() ? nullptr : &sc.materials.at(o.material);
        // Closed shapes are culled; the plane and the teapot (open at the
        // spout: Newell's patches) are not, nor OBJ files (no sidedness);
        // glTF meshes are, part by part, unless doubleSided (glTF 2.0 3.9.5).
        it.cullBackFaces = o.shape == scene::ShapeKind::sphere || o.shape == scene::ShapeKind::cube ||
                           o.shape == scene::ShapeKind::torus ||
                           (o.shape == scene::ShapeKind::mesh && fs::path(o.meshPath).extension() != ".obj");
        it.castShadow = o.castShadow;
        it.receiverPlane = o.shape == scene::ShapeKind::plane;
        if (!o.lightmapPath.empty()) {
            const std::string at = sc.path + ": objects[" + std::to_string(k) + "].lightmap: ";
            auto lm = readImage(o.lightmapPath);
            if (!lm) inputError(at + lm.error().message);
            const Image& img = lm->image;
            if (img.width != img.height || img.channels < 3)
                inputError(at + o.lightmapPath + " is not a square RGB light map (" + std::to_string(img.width) + "x" +
                           std::to_string(img.height) + ")");
            const auto atlas = scene::lightmapAtlas(*meshes.back(), img.width);
            if (!atlas) inputError(at + atlas.error().message);
            const auto charts = lm->metadata.find("ibl:lightmapCharts");
            if (charts == lm->metadata.end() || charts->second != std::to_string(atlas->charts))
                inputError(at + o.lightmapPath + " was not baked for this object (" +
                           (charts == lm->metadata.end() ? std::string("no ibl:lightmapCharts")
                                                         : charts->second + " charts") +
                           ", the object has " + std::to_string(atlas->charts) + "; bake it with ibl lightmap)");
            Image rgb(img.width, img.height, 3);
            for (std::size_t t = 0; t < img.pixelCount(); ++t)
                for (int c = 0; c < 3; ++c) rgb.pixels[3 * t + c] = img.pixels[img.channels * t + c];
            lightmaps.push_back(std::make_unique<Image>(std::move(rgb)));
            it.lightmap = lightmaps.back().get();
        }
        if (!it.material) meshMaterials = true;
        items.push_back(it);
    }
    times.mark("meshes");
    if (a.reference) {
        // The reference draws the probe's light only: refuse what it would drop.
        if (!sc.lights.empty())
            inputError(sc.path + ": lights: the reference renderer (--reference) draws the probe's light only; "
                       "remove the lights to compare against it");
        for (const auto& [name, m] : sc.materials)
            if (m.opacity < 1.0)
                inputError(sc.path + ": materials." + name +
                           ".opacity: the reference renderer (--reference) draws opaque surfaces only");
        std::vector<reference::Object> objects;
        for (const gl::DrawItem& it : items) objects.push_back({it.mesh, it.worldFromObject, it.material});
        return runReference(a, sc, in, worldFromFile, objects, ro, format, *tonemap, exposure, t0);
    }

    // The maps the materials read, and only those.
    const auto tMaps = Clock::now();
    const Image& probe = in.loaded.image;
    const scene::ProductPlan plan =
        scene::planProducts(sc, {in.layout, probe.width, probe.height}, meshMaterials);
    Progress progress("ibl render: maps", a.quiet);
    ExecOptions exec;
    exec.progress = progress.callback();
    const scene::Products products =
        unwrap(scene::computeProducts(plan, probe, in.layout, worldFromFile, sc.camera, exec,
                                      sun ? &sun->remainder : nullptr),
               kExitFailure, sc.probe.path);
    progress.finish();
    const double setupSeconds = since(tMaps);
    times.mark("maps");

    auto ctx = unwrap(gl::Context::create());
    auto setup = setupOf<gl::RenderSetup>(sc, worldFromFile);
    setup.aovs = aovs.any();
    setup.lights = sc.lights;
    setup.transparency = sc.transparency;
    setup.showVolumes = a.showVolumes;
    if (a.lightmapFilter != "bilinear" && a.lightmapFilter != "nearest")
        usageError("--lightmap-filter: unknown filter '" + a.lightmapFilter + "' (expected bilinear or nearest)");
    setup.lightmapNearest = a.lightmapFilter == "nearest";
    if (setup.lightmapNearest && lightmaps.empty())
        warn(sc.path + ": --lightmap-filter: no object has a light map; nothing to filter");
    if (a.showVolumes &&
        std::none_of(sc.lights.begin(), sc.lights.end(),
                     [](const scene::Light& l) { return l.shadow == scene::ShadowTechnique::volume; }))
        warn(sc.path + ": --show-volumes: no light has \"shadow\": \"volume\"; nothing to show");
    auto renderer = unwrap(gl::Renderer::create(*ctx, setup, products, items));
    times.mark("upload");
    std::vector<double> frameTimes;
    gl::Frame frame;
    for (int r = 0; r < a.repeat; ++r) {
        const auto tf = Clock::now();
        frame = unwrap(renderer->render());
        frameTimes.push_back(since(tf));
    }
    std::vector<double> sorted = frameTimes;
    std::sort(sorted.begin(), sorted.end());
    const double frameSeconds = sorted[sorted.size() / 2];
    times.mark("frames");

    // Outputs.
    WriteOptions wo;
    wo.format = format;
    Metadata& md = wo.metadata;
    commonMetadata(md, a, sc, worldFromFile);
    md["ibl:renderer"] = ctx->renderer();
    std::string labels;
    for (const auto& p : products.items) labels += (labels.empty() ? "" : "; ") + p.plan.label();
    md["ibl:products"] = labels;
    std::string passList;
    for (const auto& p : renderer->passes()) passList += (passList.empty() ? "" : "; ") + p;
    md["ibl:passes"] = passList;
    char tbuf[128];
    std::snprintf(tbuf, sizeof tbuf, "maps %.4f s, upload %.4f s, frame %.4f s", setupSeconds,
                  renderer->uploadSeconds(), frameSeconds);
    md["ibl:timings"] = tbuf;
    Image color = outputColor(std::move(frame.color), sc.background.kind == scene::BackgroundKind::transparent,
                              format, *tonemap, exposure, wo);
    // AOVs first, the main output last; a failed write removes the AOVs
    // this run wrote (each write is temp + rename: nothing half-written).
    std::vector<std::string> written;
    auto undo = [&] {
        for (const auto& w : written) {
            std::error_code ec;
            fs::remove(w, ec);
        }
    };
    auto writeAov = [&](bool on, const char* name, const Image& img) {
        if (!on) return;
        WriteOptions ao;
        ao.format = FileFormat::exr;
        ao.metadata = md;
        ao.metadata["ibl:aov"] = name;
        auto r = writeImage(aovPath(a.out, name), img, ao);
        if (!r) {
            undo();
            inputError(r.error().message);
        }
        written.push_back(aovPath(a.out, name));
    };
    writeAov(aovs.normal, "normal", frame.normal);
    writeAov(aovs.depth, "depth", frame.depth);
    writeAov(aovs.mask, "mask", frame.mask);
    auto wr = writeImage(a.out, color, wo);
    if (!wr) {
        undo();
        inputError(wr.error().message);
    }
    const WriteReport rep = wr.value();
    if (rep.ldrClipped && !a.quiet && *tonemap == Tonemap::none)
        warn(a.out + ": " + std::to_string(rep.ldrClipped) +
             " values outside [0, 1] after encoding were clipped (try --tonemap aces or --exposure)");
    times.mark("write");

    if (a.json) {
        nlohmann::json j;
        j["width"] = sc.image.width;
        j["height"] = sc.image.height;
        j["samples"] = sc.image.samples;
        j["triangles"] = renderer->triangles();
        j["setup_seconds"] = setupSeconds;
        j["upload_seconds"] = renderer->uploadSeconds();
        j["frame_seconds"] = frameSeconds;
        j["frame_seconds_min"] = sorted.front();
        j["frames"] = frameTimes.size();
        j["total_seconds"] = since(t0);
        nlohmann::json maps = nlohmann::json::array();
        for (const auto& p : products.items) {
            nlohmann::json m;
            m["product"] = p.plan.label();
            m["size"] = p.plan.size;
            m["levels"] = p.plan.levels;
            m["seconds"] = p.seconds;
            m["readers"] = p.plan.readers;
            maps.push_back(m);
        }
        j["maps"] = maps;
        j["passes"] = renderer->passes();
        if (sun) {
            const auto it = std::find_if(sc.lights.begin(), sc.lights.end(), [](const scene::Light& l) { return l.sunAuto; });
            j["sun"] = {{"direction", {-it->direction.x, -it->direction.y, -it->direction.z}},
                        {"irradiance", it->color},
                        {"energy_fraction", sun->cap.energyFraction},
                        {"texels", sun->cap.texels}};
        }
        j["renderer"] = ctx->renderer();
        j["output"] = a.out;
        std::printf("%s\n", j.dump().c_str());
    } else if (!a.quiet) {
        std::fprintf(stderr, "ibl render: %s: %dx%d, %zu triangles, %zu maps in %.2f s, frame %.3f s\n",
                     a.out.c_str(), sc.image.width, sc.image.height, renderer->triangles(), products.items.size(),
                     setupSeconds, frameSeconds);
    }
    return kExitOk;  // main() flushes and checks stdout (flushStdout)
}

}  // namespace

Action setupRender(CLI::App& sub) {
    auto a = std::make_shared<RenderArgs>();
    sub.add_option("SCENE", a->scene, "scene file (JSON, docs/scene.md)")->required();
    sub.add_option("OUT", a->out, "output image: .exr (linear radiance, float) or .png (sRGB)")->required();
    sub.add_option("--width", a->width, "image width (overrides image.width)")->type_name("W");
    sub.add_option("--height", a->height, "image height (overrides image.height)")->type_name("H");
    sub.add_option("--samples", a->samples, "supersamples per pixel per axis (overrides image.samples)")
        ->type_name("S");
    sub.add_option("--exposure", a->exposure, "display exposure in stops, PNG only")->type_name("EV");
    sub.add_option("--tonemap", a->tonemap, "display curve for PNG: none (default) or aces")->type_name("CURVE");
    sub.add_option("--aov", a->aov, "extra EXR outputs OUT.<name>.exr: normal, depth, mask (comma-separated)")
        ->type_name("LIST");
    sub.add_option("--repeat", a->repeat, "render N frames, report the median frame time (default 1)")
        ->type_name("N");
    sub.add_option("--lightmap-filter", a->lightmapFilter,
                   "how light maps are read: bilinear (default) or nearest (the map's texels, unfiltered)")
        ->type_name("FILTER");
    sub.add_flag("--show-volumes", a->showVolumes,
                 "draw the shadow volumes of lights with \"shadow\": \"volume\" as a wireframe over the image");
    sub.add_flag("--json", a->json, "print one JSON line: sizes, triangles, timings, maps, GL renderer");
    sub.add_flag("--reference", a->reference,
                 "render the CPU ground truth instead of GL (Embree rays, exact integrals; also writes "
                 "OUT.stderr.exr, the per-pixel standard error)");
    sub.add_option("--method", a->method,
                   "--reference: " + referenceMethodList(", ") +
                       " (reference: the exhaustive quadrature, slow, exact; the others Monte Carlo; default mis)")
        ->type_name("M");
    sub.add_option("--mc-samples", a->mcSamples,
                   "--reference: Monte Carlo samples per integral in the first round (default 256); --samples "
                   "stays the pixel's supersampling, as for GL")
        ->type_name("N");
    sub.add_option("--target-error", a->targetError,
                   "--reference: add rounds of doubled samples to pixels whose relative standard error is above "
                   "E (e.g. 0.5% or 0.005)")
        ->type_name("E");
    sub.add_option("--max-samples", a->maxSamples, "--reference: most samples per integral (default 65536)")
        ->type_name("N");
    sub.add_option("--seed", a->seed, "--reference: seed (the image is the same for a seed at any thread count)")
        ->type_name("S");
    sub.add_option("--sun", a->sun, "--reference: sun caps integrated without noise: auto (default), on, off")
        ->type_name("MODE");
    sub.add_option("--occlusion", a->occlusion,
                   "--reference: on = shadow rays against the scene for every Monte Carlo sample (the GL ignores "
                   "self-occlusion; off, the default, is the GL's model)")
        ->type_name("on|off");
    sub.add_option("--threads", a->threads, "--reference: worker threads (default 0 = all cores)")->type_name("N");
    addBadPixelsOption(sub, a->badPixels);
    sub.add_flag("--quiet,-q", a->quiet, "no progress line and no summary");
    return [a] { return runRender(*a); };
}

}  // namespace ibl::cli
