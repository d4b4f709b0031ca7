// `ibl bake PROBE --for ENGINE OUT_DIR [--size N] [--skybox-size N]
//  [--irradiance-size N] [--dfg-size N] [--threads T] [--measure] [--quiet]`
// and `ibl bake --manifest FILE [--only N] [--jobs J]` (cmd_bake_batch.cpp):
// everything a renderer needs for one probe (library: ibl/bake.h, the
// engine recipes; docs/bake.md). Each product goes through the CLI's one
// output path (temp + rename); OUT_DIR/manifest.json is written last and
// lists every file with its format, sizes, mapping, conventions and the
// measured errors of the GGX levels (--measure).
#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "bake_run.h"
#include "cli_common.h"
#include "cli_probe.h"
#include "ibl/convert.h"
#include "ibl/filter.h"
#include "ibl/sh.h"
#include "ibl/sh_engines.h"
#include "ibl/text.h"

namespace ibl::cli {

using nlohmann::ordered_json;

BakeEngine parseBakeEngineOption(const std::string& name) {
    if (auto e = parseBakeEngine(name)) return *e;
    std::vector<std::string_view> names;
    for (const auto& row : kBakeEngineNames) names.push_back(row.name);
    const auto near = nearestName(name, names);
    usageError("--for: unknown engine '" + name + "'" + (near ? " (did you mean " + std::string(*near) + "?)" : "") +
               " (expected " + bakeEngineNameList() + ")");
}

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

double secondsSince(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// Everything one bake shares between its products.
struct BakeContext {
    const BakeRequest& req;
    BakeEngine engine;
    InputProbe in;
    ExecOptions exec;
    std::optional<ShRgb> radianceSh;  // order 2, computed once (sh and gltf products)
    std::vector<std::string> files;   // every file written, relative to req.out
};

std::string outPath(const BakeContext& c, const std::string& file) { return (fs::path(c.req.out) / file).string(); }

Metadata baseMetadata(const BakeContext& c, const BakeProduct& p) {
    Metadata md;
    md["ibl:source"] = c.req.probe;
    md["ibl:sourceLayout"] = layoutName(c.in.layout);
    md["ibl:commandLine"] = commandLine();
    md["ibl:bakeEngine"] = bakeEngineName(c.engine);
    md["ibl:bakeProduct"] = bakeProductName(p.kind);
    return md;
}

std::optional<Convention> conventionOf(const BakeProduct& p) {
    if (p.convention.empty()) return std::nullopt;
    return unwrap(findConvention(p.convention));
}

// The output of an image product: its file, layout, container texels,
// metadata and convention (the one output path: writeOutputProbe*).
OutputProbe outputOf(const BakeContext& c, const BakeProduct& p) {
    OutputProbe out;
    out.path = outPath(c, p.file);
    out.layout = p.layout;
    out.format = p.format;
    out.pixelFormat = p.rgbd ? PixelFormat::rgba16f : p.pixelFormat;
    out.metadata = baseMetadata(c, p);
    out.toConvention = conventionOf(p);
    out.quiet = c.req.quiet;
    return out;
}

const ShRgb& radianceSh(BakeContext& c) {
    if (!c.radianceSh) {
        Progress progress("ibl bake: SH of " + c.req.probe, c.req.quiet);
        ExecOptions e = c.exec;
        e.progress = progress.callback();
        ShProjection p = unwrap(shProject(c.in.loaded.image, c.in.layout, 2, e), kExitFailure, c.req.probe);
        progress.finish();
        c.radianceSh = std::move(p.coefficients);
    }
    return *c.radianceSh;
}

void addFiles(BakeContext& c, const BakeProduct& p, ordered_json& entry) {
    ordered_json files = ordered_json::array();
    const bool perLevel = p.file.find("%d") != std::string::npos;
    for (int k = 0; k < (perLevel ? p.mipLevels : 1); ++k) {
        const std::string level = perLevel ? mipLevelPath(p.file, k) : p.file;
        for (const std::string& f : p.layout == Layout::faces ? probeFiles(level, Layout::faces)
                                                              : std::vector<std::string>{level}) {
            files.push_back(f);
            c.files.push_back(f);
        }
    }
    entry["files"] = files;
}

ordered_json describe(const BakeProduct& p) {
    ordered_json e;
    e["product"] = bakeProductName(p.kind);
    e["file"] = p.file;
    return e;
}

void describeImage(const BakeProduct& p, ordered_json& e) {
    e["format"] = enumName(kFileFormatNames, p.format);
    if (isGpuContainer(p.format) || p.rgbd) e["pixelFormat"] = enumName(kPixelFormatNames, p.pixelFormat);
    e["layout"] = isGpuContainer(p.format) ? "cube (the container's face order)" : layoutName(p.layout);
    e["convention"] = p.convention.empty() ? (isGpuContainer(p.format) ? "container (GL / Vulkan / D3D faces)" : "ibl")
                                           : p.convention;
    e[p.layout == Layout::latlong ? "width" : "faceSize"] = p.size;
}

void bakeSkybox(BakeContext& c, const BakeProduct& p, ordered_json& e) {
    Progress progress("ibl bake: " + outPath(c, p.file), c.req.quiet);
    ConvertOptions co;
    co.exec = c.exec;
    co.exec.progress = progress.callback();
    Image img = unwrap(convert(c.in.loaded.image, c.in.layout, p.layout, p.size, co), kExitFailure, c.req.probe);
    progress.finish();
    const OutputProbe out = outputOf(c, p);
    const std::optional<Convention>& conv = out.toConvention;
    writeOutputProbe(conv ? toOutputConvention(img, p.layout, *conv, out.path, true) : img, out);
    describeImage(p, e);
}

void bakeSpecular(BakeContext& c, const BakeProduct& p, ordered_json& e) {
    // the chain of `ibl filter --kernel ggx --mips M --size N` (its defaults)
    FilterOptions o;
    o.kernel = FilterKernel::ggx;
    o.exec = c.exec;
    const Layout chainLayout = p.layout == Layout::faces ? Layout::vstrip : p.layout;
    Progress progress("ibl bake: " + outPath(c, p.file), c.req.quiet);
    o.exec.progress = progress.callback();
    std::vector<FilterResult> chain = unwrap(filterMipChainMeasured(c.in.loaded.image, c.in.layout, chainLayout, p.size,
                                                                    p.mipLevels, p.mapping, o, c.req.measure),
                                             kExitFailure, c.req.probe);
    progress.finish();
    OutputProbe out = outputOf(c, p);
    const std::optional<Convention> conv = out.toConvention;
    out.metadata["ibl:filterKernel"] = "ggx";
    out.metadata["ibl:mipMapping"] = mipMappingName(p.mapping);
    out.metadata["ibl:mipLevels"] = std::to_string(p.mipLevels);
    if (c.engine == BakeEngine::filament) {
        // Filament's KTX1Loader reads the irradiance SH from the "sh" key (cmgen's form, 27 numbers)
        std::string sh;
        for (const Rgb& v : shToFilament(radianceSh(c), 2))
            for (double x : v) {
                char buf[32];
                std::snprintf(buf, sizeof buf, "%s%.9g", sh.empty() ? "" : " ", x);
                sh += buf;
            }
        out.metadata["sh"] = sh;
    }
    PackStats rgbdStats;
    std::vector<Image> images;
    std::vector<Metadata> levelMetadata;
    ordered_json errors = ordered_json::array();
    for (int k = 0; k < p.mipLevels; ++k) {
        char text[32];
        std::snprintf(text, sizeof text, "%.9g", p.roughness[k]);
        levelMetadata.push_back({{"ibl:mipLevel", std::to_string(k)}, {"ibl:roughness", text}});
        Image img = conv ? toOutputConvention(chain[k].image, chainLayout, *conv, out.path, true)
                         : std::move(chain[k].image);
        images.push_back(p.rgbd ? bakeRgbdEncode(img, rgbdStats) : std::move(img));
        if (const auto& r = chain[k].report)
            errors.push_back({{"mip_level", k},
                              {"roughness", p.roughness[k]},
                              {"rms_rel_error", r->rmsRelError},
                              {"max_rel_error", r->maxRelError},
                              {"directions", r->directions},
                              {"sampling", r->sampling},
                              {"reference", r->reference}});
    }
    if (p.rgbd) {
        out.colorspace = bakeRgbdWriteOptions().displayColorspace;
        if (rgbdStats.overflow > 0) {
            char share[32];
            std::snprintf(share, sizeof share, "%.3g%%",
                          rgbdStats.totalAbs > 0 ? 100.0 * rgbdStats.removedAbs / rgbdStats.totalAbs : 0.0);
            warn(out.path + ": " + std::to_string(rgbdStats.overflow) + " values above RGBD's range 255 were clamped, "
                 "removing " + share + " of the energy");
        }
    }
    writeOutputProbeMips(images, out, levelMetadata);
    describeImage(p, e);
    e["mipLevels"] = p.mipLevels;
    e["mipMapping"] = mipMappingName(p.mapping);
    e["roughness"] = p.roughness;
    if (p.rgbd) e["rgbd"] = "Babylon.js RGBD: color = (rgb^2.2) / a, a = k / 255";
    if (c.req.measure) e["errors"] = errors;
}

void bakeIrradiance(BakeContext& c, const BakeProduct& p, ordered_json& e) {
    FilterOptions o;
    o.kernel = FilterKernel::irradiance;
    o.exec = c.exec;
    Progress progress("ibl bake: " + outPath(c, p.file), c.req.quiet);
    o.exec.progress = progress.callback();
    FilterResult r = unwrap(filterProbeMeasured(c.in.loaded.image, c.in.layout, p.layout, p.size, o, c.req.measure),
                            kExitFailure, c.req.probe);
    progress.finish();
    OutputProbe out = outputOf(c, p);
    out.metadata["ibl:filterKernel"] = "irradiance";
    writeOutputProbe(r.image, out);
    describeImage(p, e);
    e["quantity"] = "irradiance E(n) (W m^-2 per unit radiance; a constant probe L gives pi L)";
    if (r.report) e["errors"] = {{"rms_rel_error", r.report->rmsRelError}, {"max_rel_error", r.report->maxRelError},
                                 {"directions", r.report->directions}, {"sampling", r.report->sampling}};
}

std::string shJson(const ShRgb& radiance, BakeShForm form) {
    switch (form) {
        case BakeShForm::ours: return shToJson(radiance, 2);
        case BakeShForm::filament: return shToFilamentJson(radiance, 2);
        case BakeShForm::three: return shToThreeJsJson(radiance, 2, ThreeJsFrame::world);
        case BakeShForm::unity: return shToUnityJson(radiance, 2);
        case BakeShForm::gltf: return shToGltfJson(radiance, 2);
    }
    return {};
}
const char* shFormName(BakeShForm form) {
    switch (form) {
        case BakeShForm::ours: return "ours (radiance L_lm, real-orthonormal-yup-v1)";
        case BakeShForm::filament: return "filament (cmgen --sh-shader: E/pi)";
        case BakeShForm::three: return "three (SphericalHarmonics3 radiance, world axes)";
        case BakeShForm::unity: return "unity (unity_SHAr..unity_SHC: E/pi, Unity axes)";
        case BakeShForm::gltf: return "gltf (EXT_lights_image_based irradianceCoefficients)";
    }
    return "";
}

void bakeSh(BakeContext& c, const BakeProduct& p, ordered_json& e) {
    const std::string text = shJson(radianceSh(c), p.shForm);
    check(writeTextFile(outPath(c, p.file), text + "\n"));
    e["form"] = shFormName(p.shForm);
    e["sh"] = ordered_json::parse(text);
}

void bakeDfg(BakeContext& c, const BakeProduct& p, ordered_json& e) {
    Progress progress("ibl bake: " + outPath(c, p.file), c.req.quiet);
    ExecOptions ex = c.exec;
    ex.progress = progress.callback();
    const DfgTable table = unwrap(dfgTable(static_cast<int>(p.size), ex));
    progress.finish();
    const bool gpu = isGpuContainer(p.format);  // uploaded row 0 at t = 0: GL order
    WriteOptions w;
    w.format = p.format;
    w.pixelFormat = p.pixelFormat;
    w.metadata = baseMetadata(c, p);
    w.metadata["ibl:dfgSize"] = std::to_string(p.size);
    const WriteReport r =
        unwrap(writeImage(outPath(c, p.file), dfgImage(table, p.dfgChannels, gpu ? DfgRowOrder::gltf : p.dfgRows), w));
    if (r.ldrClipped > 0) warn(outPath(c, p.file) + ": " + std::to_string(r.ldrClipped) + " values were clamped");
    e["format"] = enumName(kFileFormatNames, p.format);
    if (gpu) e["pixelFormat"] = enumName(kPixelFormatNames, p.pixelFormat);
    e["size"] = p.size;
    e["channels"] = p.dfgChannels == DfgChannels::scaleBias ? "R = A, G = B (F0 A + B)" : "R = B, G = A + B (multiscatter)";
    e["rows"] = gpu || p.dfgRows == DfgRowOrder::gltf ? "first row roughness 0.5 / N (GL order)"
                                                      : "top row roughness 1 - 0.5 / N (Filament's image)";
}

void bakeGltf(BakeContext& c, const BakeProduct& p, const std::vector<BakeProduct>& plan, ordered_json& e) {
    const BakeProduct* specular = nullptr;
    for (const BakeProduct& q : plan)
        if (q.kind == BakeProductKind::specular) specular = &q;
    if (!specular) throw CliError(kExitFailure, "internal error: a gltf product without a specular product");
    const std::string name = fs::path(c.req.probe).stem().string();
    check(writeTextFile(outPath(c, p.file), bakeGltfJson(*specular, shToGltf(radianceSh(c), 2), name)));
    e["extension"] = "EXT_lights_image_based";
    e["irradianceCoefficients"] = ordered_json::parse(shToGltfJson(radianceSh(c), 2))["irradianceCoefficients"];
}

std::uintmax_t totalBytes(const BakeRequest& req, const std::vector<std::string>& files) {
    std::uintmax_t n = 0;
    std::error_code ec;
    for (const std::string& f : files) n += fs::file_size(fs::path(req.out) / f, ec);
    return n;
}

}  // namespace

void runBakeOne(const BakeRequest& req) {
    const auto t0 = Clock::now();
    const BakeEngine engine = parseBakeEngineOption(req.engine);
    const std::vector<BakeProduct> plan = unwrap(bakePlan(engine, req.sizes), kExitUsage);
    if (req.out.empty()) usageError("OUT_DIR: the output folder name is empty");
    std::error_code ec;
    if (fs::exists(req.out, ec) && !fs::is_directory(req.out, ec))
        inputError(req.out + ": not a folder (OUT_DIR is the folder the bake writes into)");
    // a failed bake must not leave an earlier manifest describing new files
    const fs::path manifest = fs::path(req.out) / kBakeManifestName;
    InputProbe in = readCheckedProbe(req.probe, std::nullopt, ReadOptions{}, BadPixelPolicy::error, req.quiet);
    fs::create_directories(req.out, ec);
    if (ec) inputError(req.out + ": cannot create the folder (" + ec.message() + ")");
    fs::remove(manifest, ec);
    if (ec) inputError(manifest.string() + ": cannot remove the earlier manifest (" + ec.message() + ")");

    BakeContext c{req, engine, std::move(in), ExecOptions{req.threads, {}}, std::nullopt, {}};
    ordered_json products = ordered_json::array();
    for (const BakeProduct& p : plan) {
        const auto tp = Clock::now();
        ordered_json e = describe(p);
        switch (p.kind) {
            case BakeProductKind::skybox: bakeSkybox(c, p, e); break;
            case BakeProductKind::specular: bakeSpecular(c, p, e); break;
            case BakeProductKind::irradiance: bakeIrradiance(c, p, e); break;
            case BakeProductKind::sh: bakeSh(c, p, e); break;
            case BakeProductKind::dfg: bakeDfg(c, p, e); break;
            case BakeProductKind::gltf: bakeGltf(c, p, plan, e); break;
        }
        addFiles(c, p, e);
        e["seconds"] = secondsSince(tp);
        products.push_back(std::move(e));
    }
    const double seconds = secondsSince(t0);
    const BakeEngineRow& row = bakeEngineRow(engine);
    ordered_json m;
    m["format"] = "ibl-bake-v1";
    m["engine"] = row.name;
    m["summary"] = row.summary;
    m["conventions"] = row.reason;
    m["world"] = "right-handed, +Y up, forward +Z (CONVENTIONS.md); directions towards the environment";
    m["probe"] = req.probe;
    m["probeLayout"] = layoutName(c.in.layout);
    m["probeSize"] = {c.in.loaded.image.width, c.in.loaded.image.height};
    m["command"] = commandLine();
    m["products"] = products;
    m["seconds"] = seconds;
    check(writeTextFile(manifest.string(), m.dump(2) + "\n"));
    if (!req.quiet) {
        char buf[64];
        std::snprintf(buf, sizeof buf, "%.2f MB, %.2f s", totalBytes(req, c.files) / 1e6, seconds);
        std::printf("ibl bake: %s -> %s (%s): %zu files and %s, %s\n", req.probe.c_str(), req.out.c_str(), row.name,
                    c.files.size(), kBakeManifestName, buf);
    }
}

namespace {

struct BakeArgs {
    BakeRequest req;
    std::string size, skyboxSize, irradianceSize, dfgSize, manifest;
    int only = -1, jobs = 1;
    bool measure = false;
};

long long sizeOption(const char* option, const std::string& text) {
    return text.empty() ? 0 : parseSizeOption(option, text);
}

int runBake(BakeArgs& a) {
    a.req.measure = a.measure;
    if (a.req.threads < 0) usageError("--threads must be >= 0 (0: every core)");
    if (!a.manifest.empty()) {
        if (!a.req.probe.empty() || !a.req.out.empty() || !a.req.engine.empty())
            usageError("--manifest takes its probes, engines and folders from the file; leave PROBE, --for and OUT_DIR out");
        if (!a.size.empty() || !a.skyboxSize.empty() || !a.irradianceSize.empty() || !a.dfgSize.empty())
            usageError("--manifest: sizes are per entry in the file (\"size\", \"skybox_size\", ...)");
        if (a.jobs < 1) usageError("--jobs must be at least 1");
        return runBakeBatch(a.manifest, a.only, a.jobs, a.req.threads, a.req.measure, a.req.quiet);
    }
    if (a.only >= 0 || a.jobs != 1) usageError("--only and --jobs apply with --manifest");
    if (a.req.probe.empty() || a.req.out.empty()) usageError("PROBE and OUT_DIR are required (or --manifest FILE)");
    if (a.req.engine.empty()) usageError("--for ENGINE is required (" + bakeEngineNameList() + ")");
    a.req.sizes.specularSize = sizeOption("--size", a.size);
    a.req.sizes.skyboxSize = sizeOption("--skybox-size", a.skyboxSize);
    a.req.sizes.irradianceSize = sizeOption("--irradiance-size", a.irradianceSize);
    a.req.sizes.dfgSize = static_cast<int>(std::min<long long>(sizeOption("--dfg-size", a.dfgSize), 1 << 20));
    (void)parseBakeEngineOption(a.req.engine);
    (void)unwrap(bakePlan(*parseBakeEngine(a.req.engine), a.req.sizes), kExitUsage);
    runBakeOne(a.req);
    return kExitOk;
}

}  // namespace

Action setupBake(CLI::App& sub) {
    auto a = std::make_shared<BakeArgs>();
    sub.add_option("PROBE", a->req.probe, "input probe (any layout ibl reads)");
    sub.add_option("OUT_DIR", a->req.out, "output folder (created; manifest.json is written last)");
    sub.add_option("--for", a->req.engine, "engine: " + bakeEngineNameList() + " (docs/bake.md lists each one's files)")
        ->type_name("ENGINE");
    sub.add_option("--size", a->size, "face size of the specular level 0 (a power of two; default per engine)")
        ->type_name("N");
    sub.add_option("--skybox-size", a->skyboxSize, "skybox face size (unity: latlong width; default per engine)")
        ->type_name("N");
    sub.add_option("--irradiance-size", a->irradianceSize, "irradiance cube face size (generic; default 32)")
        ->type_name("N");
    sub.add_option("--dfg-size", a->dfgSize, "DFG table size (default 128)")->type_name("N");
    sub.add_option("--manifest", a->manifest,
                   "batch: a JSON file of probes, {\"probes\": [{\"probe\", \"for\", \"out\", sizes...}]}; finished "
                   "folders (with manifest.json) are skipped, failures reported, the rest completed")
        ->type_name("FILE");
    sub.add_option("--only", a->only, "batch: bake entry N only (0-based: SLURM_ARRAY_TASK_ID, JOB_COMPLETION_INDEX)")
        ->type_name("N");
    sub.add_option("--jobs", a->jobs, "batch: probes baked at a time (default 1, each with every core)")
        ->type_name("J");
    sub.add_option("--threads", a->req.threads, "worker threads per probe (default 0: every core)")->type_name("T");
    sub.add_flag("--measure", a->measure,
                 "measure every GGX level against the reference quadrature into the manifest's \"errors\" (ibl "
                 "filter --report; slow at the default sizes: minutes on a 1024 x 512 probe)");
    sub.add_flag("--quiet,-q", a->req.quiet, "no progress line, notes or summary line");
    return [a] { return runBake(*a); };
}

}  // namespace ibl::cli
