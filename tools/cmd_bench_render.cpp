// `ibl bench render [--quick] [--probes A,B,...] --out DIR [--size W]
//  [--materials mirror,glossy,pbr,diffuse] [--cube-sizes 32,64,...]
//  [--frames N] [--target-error E] [--threads N] [--quiet]`:
// the GL renderer's error against the CPU reference versus its run time, for
// every mode the GL offers, on one sphere per (probe, material). Writes
// DIR/results.csv, DIR/error_vs_time.png (gnuplot) and DIR/summary.md, and
// caches the references in DIR/reference/ (reruns reuse them).
//
// Measurement rules (also written into summary.md):
//   * Scene: a unit sphere at the origin seen from (0, 0, 4), fov_y 34
//     degrees (the sphere fills 85% of the image height), W x W pixels, one
//     sample per pixel, transparent background: only pixels whose alpha is
//     above 0.5 in both images are compared (compare.h coverage), so the
//     background never counts. The probe file as read (no rotation).
//   * Reference: ibl::reference::render, method mis, 256 samples per
//     integral in the first round, then doubled rounds until every pixel's
//     relative standard error is under --target-error (default 0.5%) or
//     65536 samples; mirror and glossy are deterministic (the probe's
//     reconstruction, the filter quadrature). Its relMSE floor is then about
//     target^2 = 2.5e-5, far below the GL errors measured.
//   * Modes: the product plan (scene::planProducts) of the material, with the
//     product the mode varies resized (PlannedProduct::size, ::levels are the
//     plan's public fields; nothing else changes), then computeProducts and
//     gl::Renderer, exactly as `ibl render` runs them:
//       mirror   radiance cube face edge (--cube-sizes)
//       glossy   GGX 0.3 prefiltered cube face edge (--cube-sizes up to 256)
//       pbr      GGX chain level-0 face edge (--cube-sizes up to 256) x
//                chain levels (3, 4, 6: level k at roughness k / (M - 1));
//                and the plan's default chain with multiscatter off, measured
//                against the multiscatter reference (the material's own
//                setting), so its error is the energy the single-scatter
//                split leaves out
//       diffuse  SH irradiance order 2 (the shader's 9 coefficients) and 4
//                (baked to a 64^2 cube), the irradiance cube map 16^2, 32^2
//   * Time: frame_seconds = the median of --frames renders (after one
//     warm-up) of gl::Renderer::render (draw and read back); setup_seconds =
//     computeProducts (every map the material reads), upload_seconds the
//     renderer's upload. llvmpipe (OSMesa) on the CPU: frame times are CPU
//     times, not a GPU's.
//   * Error: compare.h relmse (eps 1e-2), PSNR (HDR, peak of the
//     reference), LDR-FLIP, over the covered pixels.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <unistd.h>

#include <nlohmann/json.hpp>

#include "bench_common.h"
#include "bench_plot.h"
#include "cli_common.h"
#include "cli_probe.h"
#include "ibl/compare.h"
#include "ibl/filter.h"
#include "ibl/gl/context.h"
#include "ibl/gl/renderer.h"
#include "ibl/reference/reference.h"
#include "ibl/scene/mesh.h"
#include "ibl/scene/products.h"
#include "ibl/scene/scene.h"
#include "render_setup.h"

namespace ibl::cli {

namespace fs = std::filesystem;

namespace {

using Clock = std::chrono::steady_clock;

const char* const kQuickProbes[] = {"forest", "sunrise", "studio"};
const char* const kMaterialNames[] = {"mirror", "glossy", "pbr", "diffuse"};
constexpr double kTarget = 0.01;        // summary: the fastest mode under this relMSE
constexpr double kCameraFovYDeg = 34.0;  // 2 asin(1/4) = 28.96 degrees / 0.85
constexpr int kChainSizeMax = 256;
constexpr int kChainLevels[] = {3, 4, 6};
constexpr int kFisSamples[] = {16, 64, 256, 1024};
constexpr int kShOrders[] = {2, 4};
constexpr int kIrradianceSizes[] = {16, 32};
// Bump when the scene, a material or the reference options change: cached
// references with another version are recomputed.
constexpr int kCacheVersion = 2;  // 2: the key has the probe's mtime, the sidecar its stats object

struct RenderBenchArgs {
    std::string out, probes, materials, cubeSizes, targetError = "0.5%", badPixels = "error";
    bool quick = false, quiet = false;
    int size = 128, threads = 0, frames = 5;
};

struct ProbeCase {
    std::string name, path;
    InputProbe in;
};

struct MaterialCase {
    std::string name;
    scene::Material material;
    std::string description;  // for summary.md and the cache key
};

MaterialCase makeMaterial(const std::string& name) {
    MaterialCase c;
    c.name = name;
    scene::Material& m = c.material;
    m.name = name;
    if (name == "mirror") {
        m.type = scene::MaterialType::mirror;
        c.description = "mirror, tint 1";
    } else if (name == "glossy") {
        m.type = scene::MaterialType::glossy;
        m.kernel = scene::GlossyKernel::ggx;
        m.roughness = 0.3;
        c.description = "glossy ggx, roughness 0.3";
    } else if (name == "pbr") {
        m.type = scene::MaterialType::pbr;
        m.baseColor = {0.95, 0.64, 0.54};
        m.metallic = 1.0;
        m.roughness = 0.5;
        m.multiscatter = true;
        c.description = "pbr metal (copper base colour 0.95 0.64 0.54), roughness 0.5, multiscatter";
    } else {
        m.type = scene::MaterialType::diffuse;
        m.albedo = {0.8, 0.8, 0.8};
        c.description = "diffuse, albedo 0.8";
    }
    return c;
}

// One GL mode: the material as changed, and the product resized.
struct Mode {
    std::string curve;  // the plot's curve: "cube", "chain 6 levels", "sh", "map", "multiscatter off"
    std::string label;  // "cube 64", "chain 128 x 6", ...
    scene::ProductKind kind = scene::ProductKind::radianceCube;  // the product resized
    int size = 0;       // 0: the plan's
    int levels = 0;     // ggxChain; 0: the plan's
    std::optional<scene::IrradianceMode> irradiance;
    int shOrder = 2;
    bool multiscatterOff = false;
    int fisSamples = 0;  // > 0: pbr specular "fis" with this many samples per pixel
};

Mode makeMode(std::string curve, std::string label, scene::ProductKind kind, int size = 0, int levels = 0) {
    Mode m;
    m.curve = std::move(curve);
    m.label = std::move(label);
    m.kind = kind;
    m.size = size;
    m.levels = levels;
    return m;
}

struct Plan {
    std::vector<std::string> probes;
    std::vector<MaterialCase> materials;
    std::vector<int> cubeSizes;
    int size = 128, threads = 0, frames = 5;
    double targetError = 0.005;
    std::string badPixels = "error";  // the probes' repair policy: part of the reference cache key
    BadPixelPolicy badPixelPolicy = BadPixelPolicy::error;
};

Plan makePlan(const RenderBenchArgs& a) {
    Plan p;
    if (a.size < 8 || a.size > 1024) usageError("--size must be in [8, 1024], not " + std::to_string(a.size));
    if (a.frames < 1 || a.frames > 100) usageError("--frames must be in [1, 100]");
    if (a.threads < 0) usageError("--threads must be >= 0");
    p.size = a.size;
    p.frames = a.frames;
    p.threads = a.threads;
    p.targetError = parseFractionOption("--target-error", a.targetError);
    p.badPixels = a.badPixels;
    p.badPixelPolicy = parseBadPixelsOption(a.badPixels);
    if (!a.probes.empty())
        p.probes = splitList(a.probes);
    else if (a.quick)
        p.probes.assign(std::begin(kQuickProbes), std::end(kQuickProbes));
    else
        p.probes.assign(std::begin(kBenchRealProbes), std::end(kBenchRealProbes));
    if (p.probes.empty()) usageError("--probes: no probe given");
    std::vector<std::string> mats =
        a.materials.empty() ? std::vector<std::string>(std::begin(kMaterialNames), std::end(kMaterialNames))
                            : splitList(a.materials);
    for (const std::string& m : mats) {
        if (std::find(std::begin(kMaterialNames), std::end(kMaterialNames), m) == std::end(kMaterialNames))
            usageError("--materials: unknown material '" + m + "' (expected mirror, glossy, pbr, diffuse)");
        p.materials.push_back(makeMaterial(m));
    }
    if (p.materials.empty()) usageError("--materials: no material given");
    const std::string sizes = a.cubeSizes.empty() ? std::string("32,64,128,256,512") : a.cubeSizes;
    p.cubeSizes = parseCountList("--cube-sizes", sizes, 8, 1024);
    if (p.cubeSizes.empty()) usageError("--cube-sizes: no size given");
    return p;
}

std::vector<Mode> modesOf(const MaterialCase& mc, const Plan& plan) {
    using K = scene::ProductKind;
    std::vector<Mode> modes;
    switch (mc.material.type) {
        case scene::MaterialType::mirror:
            for (int s : plan.cubeSizes) modes.push_back(makeMode("cube", "cube " + std::to_string(s), K::radianceCube, s));
            break;
        case scene::MaterialType::glossy:
            for (int s : plan.cubeSizes)
                if (s <= 256) modes.push_back(makeMode("cube", "cube " + std::to_string(s), K::filteredCube, s));
            break;
        case scene::MaterialType::pbr:
            for (int levels : kChainLevels)
                for (int s : plan.cubeSizes)
                    if (s <= kChainSizeMax && levels <= maxMipLevels(Layout::vstrip, s))
                        modes.push_back(makeMode("chain " + std::to_string(levels) + " levels",
                                                 "chain " + std::to_string(s) + " x " + std::to_string(levels),
                                                 K::ggxChain, s, levels));
            {
                Mode off = makeMode("multiscatter off", "chain default, multiscatter off", K::ggxChain);
                off.multiscatterOff = true;
                modes.push_back(off);
            }
            for (int n : kFisSamples) {
                Mode m = makeMode("fis", "fis " + std::to_string(n) + " samples", K::radianceChain);
                m.fisSamples = n;
                modes.push_back(m);
            }
            break;
        case scene::MaterialType::diffuse:
            for (int order : kShOrders) {
                Mode m = makeMode("sh", "sh order " + std::to_string(order), K::irradianceSh);
                m.irradiance = scene::IrradianceMode::sh;
                m.shOrder = order;
                modes.push_back(m);
            }
            for (int s : kIrradianceSizes) {
                Mode m = makeMode("map", "irradiance map " + std::to_string(s), K::irradianceCube, s);
                m.irradiance = scene::IrradianceMode::map;
                modes.push_back(m);
            }
            break;
        case scene::MaterialType::spheremap:
        case scene::MaterialType::chrome:
        case scene::MaterialType::flat: break;
    }
    return modes;
}

// The bench scene of the header comment, with one material.
scene::Scene benchScene(const Plan& plan, const scene::Material& m) {
    scene::Scene sc;
    sc.path = "(ibl bench render)";
    sc.camera.position = {0, 0, 4};
    sc.camera.target = {0, 0, 0};
    sc.camera.fovYDeg = kCameraFovYDeg;
    sc.image.width = sc.image.height = plan.size;
    sc.image.samples = 1;
    sc.background.kind = scene::BackgroundKind::transparent;
    sc.materials[m.name] = m;
    scene::Object o;
    o.shape = scene::ShapeKind::sphere;
    o.radius = 1.0;
    o.material = m.name;
    sc.objects.push_back(o);
    return sc;
}


// ------------------------------------------------------------------ reference

struct Reference {
    Image color;
    reference::Stats stats;  // of the render, cached or not
    bool cached = false;
};

// The cached statistics (the sidecar JSON), one spelling for write and read.
nlohmann::json statsJson(const reference::Stats& st) {
    return {{"seconds", st.seconds},         {"setup_seconds", st.setupSeconds},
            {"mean_rel_error", st.meanRelError}, {"max_rel_error", st.maxRelError},
            {"integrals", st.integrals},     {"pixels_over_target", st.pixelsOverTarget},
            {"detail", st.detail}};
}
reference::Stats statsOf(const nlohmann::json& j) {
    reference::Stats st;
    st.seconds = j.at("seconds").get<double>();
    st.setupSeconds = j.at("setup_seconds").get<double>();
    st.meanRelError = j.at("mean_rel_error").get<double>();
    st.maxRelError = j.at("max_rel_error").get<double>();
    st.integrals = j.at("integrals").get<long long>();
    st.pixelsOverTarget = j.at("pixels_over_target").get<long long>();
    st.detail = j.at("detail").get<std::string>();
    return st;
}

std::string cacheKey(const Plan& plan, const ProbeCase& p, const MaterialCase& m) {
    // the probe by path, size and modification time (a probe rewritten in
    // place is a new probe)
    std::error_code ec, ec2;
    const auto bytes = fs::file_size(p.path, ec);
    const auto mtime = fs::last_write_time(p.path, ec2).time_since_epoch().count();
    return "v" + std::to_string(kCacheVersion) + "|" + fs::absolute(p.path).string() + "|" +
           std::to_string(ec ? 0 : bytes) + "|" + std::to_string(ec2 ? 0 : mtime) + "|" + m.description + "|" + std::to_string(plan.size) + "|mis 256 " +
           format("%.6g", plan.targetError) +
           (plan.badPixels == "error" ? std::string() : "|bad pixels " + plan.badPixels);  // keys before it: "error"
}

// The reference of (probe, material) from DIR/reference/ when its sidecar
// JSON holds the same key, else rendered and stored there.
Reference referenceOf(const Plan& plan, const ProbeCase& p, const MaterialCase& m, const fs::path& dir, bool quiet) {
    const fs::path base = dir / "reference" / (p.name + "-" + m.name + "-" + std::to_string(plan.size));
    const fs::path exr = base.string() + ".exr", sidecar = base.string() + ".json";
    const std::string key = cacheKey(plan, p, m);
    Reference ref;
    std::error_code ec;
    if (fs::exists(sidecar, ec) && fs::exists(exr, ec)) {
        try {
            std::ifstream f(sidecar);
            const nlohmann::json j = nlohmann::json::parse(f);
            if (j.at("key").get<std::string>() == key) {
                auto img = readImage(exr.string());
                if (img && img.value().image.channels == 4 && img.value().image.width == plan.size &&
                    img.value().image.height == plan.size) {
                    ref.color = std::move(img.value().image);
                    ref.stats = statsOf(j.at("stats"));
                    ref.cached = true;
                    return ref;
                }
            }
        } catch (const std::exception&) {
            // a broken cache entry is recomputed
        }
    }
    const scene::Scene sc = benchScene(plan, m.material);
    const scene::Mesh sphere = scene::makeSphere(1.0);
    const std::vector<reference::Object> objects{{&sphere, scene::objectWorldFromObject(sc.objects[0]), &m.material}};
    reference::Options ro;
    ro.method = IntegrateMethod::mis;
    ro.samples = 256;
    ro.targetError = plan.targetError;
    ro.exec.threads = plan.threads;
    Progress progress("ibl bench render: reference " + p.name + " " + m.name, quiet);
    ro.exec.progress = progress.callback();
    reference::Frame frame = unwrap(
        reference::render(setupOf<reference::Setup>(sc, dmat3(1.0)), p.in.loaded.image, p.in.layout, objects, ro), kExitFailure,
        p.path);
    progress.finish();
    ref.color = std::move(frame.color);
    ref.stats = frame.stats;

    fs::create_directories(dir / "reference", ec);
    WriteOptions wo;
    wo.format = FileFormat::exr;
    wo.metadata["ibl:reference"] = key;
    if (auto r = writeImage(exr.string(), ref.color, wo); !r) inputError(r.error().message);
    nlohmann::json j;
    j["key"] = key;
    j["stats"] = statsJson(ref.stats);
    writeTextFile(sidecar.parent_path(), sidecar.filename().string(), j.dump(2) + "\n");
    return ref;
}

// ------------------------------------------------------------------ GL modes

struct Row {
    std::string probe, material, curve, mode;
    int size = 0, levels = 0;
    double frameSeconds = 0, frameMinSeconds = 0, setupSeconds = 0, uploadSeconds = 0;
    double relmse = NAN, psnr = NAN, flip = NAN;
    std::uint64_t pixels = 0;
};

struct RefRow {
    std::string probe, material;
    Reference ref;
};

// The plan of the mode: the material changed, the varied product resized.
scene::ProductPlan modePlan(const scene::Scene& sc, const scene::ProbeShape& shape, const Mode& mode, int& size,
                            int& levels) {
    scene::ProductPlan plan = scene::planProducts(sc, {shape.layout, shape.width, shape.height}, false);
    size = levels = 0;
    for (scene::PlannedProduct& pp : plan.products) {
        if (pp.key.kind != mode.kind) continue;
        if (mode.size > 0) pp.size = mode.size;
        if (mode.levels > 0) pp.levels = mode.levels;
        size = pp.size;
        levels = pp.levels;
    }
    return plan;
}

Row measureMode(const Plan& plan, const ProbeCase& p, const MaterialCase& mc, const Mode& mode, const Reference& ref,
                gl::Context& ctx) {
    scene::Material m = mc.material;
    if (mode.irradiance) m.irradiance = *mode.irradiance;
    m.shOrder = mode.shOrder;
    if (mode.multiscatterOff) m.multiscatter = false;
    if (mode.fisSamples > 0) {
        m.specular = scene::PbrSpecular::fis;
        m.fisSamples = mode.fisSamples;
    }
    const scene::Scene sc = benchScene(plan, m);
    Row row{p.name, mc.name, mode.curve, mode.label};
    const Image& probe = p.in.loaded.image;
    const scene::ProductPlan pplan =
        modePlan(sc, {p.in.layout, probe.width, probe.height}, mode, row.size, row.levels);
    ExecOptions exec;
    exec.threads = plan.threads;
    const auto t0 = Clock::now();
    const scene::Products products =
        unwrap(scene::computeProducts(pplan, probe, p.in.layout, dmat3(1.0), sc.camera, exec), kExitFailure, p.path);
    row.setupSeconds = secondsSince(t0);

    const scene::Mesh sphere = scene::makeSphere(1.0);
    gl::DrawItem item;
    item.mesh = &sphere;
    item.worldFromObject = scene::objectWorldFromObject(sc.objects[0]);
    item.material = &sc.materials.at(m.name);
    auto renderer = unwrap(gl::Renderer::create(ctx, setupOf<gl::RenderSetup>(sc, dmat3(1.0)), products, {item}));
    row.uploadSeconds = renderer->uploadSeconds();
    gl::Frame frame = unwrap(renderer->render());  // warm-up
    std::vector<double> times;
    for (int k = 0; k < plan.frames; ++k) {
        const auto tf = Clock::now();
        frame = unwrap(renderer->render());
        times.push_back(secondsSince(tf));
    }
    row.frameSeconds = median(times);
    row.frameMinSeconds = *std::min_element(times.begin(), times.end());

    CompareOptions co;
    co.ssim = false;
    co.hdrflip = false;
    co.coverage = intersectCoverage(coverageFromAlpha(frame.color), coverageFromAlpha(ref.color));
    co.nameA = "GL " + mode.label;
    co.nameB = "reference";
    co.exec.threads = plan.threads;
    const CompareMetrics cm = unwrap(compareImages(frame.color, ref.color, co));
    row.relmse = cm.relmse;
    row.psnr = cm.psnr;
    row.flip = cm.flip;
    row.pixels = cm.pixels;
    return row;
}

// ------------------------------------------------------------------ outputs

std::string csvNumber(double v) { return std::isfinite(v) ? format("%.6g", v) : (std::isnan(v) ? "nan" : "inf"); }

std::string csvText(const std::vector<Row>& rows, const std::vector<RefRow>& refs) {
    std::string s =
        "probe,material,curve,mode,size,levels,frame_seconds,frame_min_seconds,setup_seconds,upload_seconds,relmse,"
        "psnr,flip,pixels\n";
    for (const Row& r : rows)
        s += r.probe + "," + r.material + "," + r.curve + "," + r.mode + "," + std::to_string(r.size) + "," +
             std::to_string(r.levels) + "," + csvNumber(r.frameSeconds) + "," + csvNumber(r.frameMinSeconds) + "," +
             csvNumber(r.setupSeconds) + "," + csvNumber(r.uploadSeconds) + "," + csvNumber(r.relmse) + "," +
             csvNumber(r.psnr) + "," + csvNumber(r.flip) + "," + std::to_string(r.pixels) + "\n";
    // The references: their render time in frame_seconds, their tables in
    // setup_seconds, no error (they are the comparison).
    for (const RefRow& r : refs)
        s += r.probe + "," + r.material + ",reference,reference (mis),0,0," + csvNumber(r.ref.stats.seconds) + "," +
             csvNumber(r.ref.stats.seconds) + "," + csvNumber(r.ref.stats.setupSeconds) + ",0,nan,nan,nan,0\n";
    return s;
}

// Per (material, mode) over the probes: geometric means of relMSE and times,
// arithmetic means of PSNR and FLIP, and the worst relMSE.
struct ModeSummary {
    std::string curve, mode;
    int probes = 0;
    double relmse = 0, worstRelmse = 0, psnr = 0, flip = 0, frameSeconds = 0, setupSeconds = 0;
};

std::vector<ModeSummary> summarise(const std::vector<Row>& rows, const std::string& material) {
    std::vector<ModeSummary> out;
    for (const Row& r : rows) {
        if (r.material != material) continue;
        auto it = std::find_if(out.begin(), out.end(), [&](const ModeSummary& m) { return m.mode == r.mode; });
        if (it == out.end()) {
            out.push_back({r.curve, r.mode});
            it = out.end() - 1;
        }
        it->probes++;
        it->relmse += std::log(std::max(r.relmse, 1e-12));
        it->worstRelmse = std::max(it->worstRelmse, r.relmse);
        it->psnr += r.psnr;
        it->flip += r.flip;
        it->frameSeconds += std::log(std::max(r.frameSeconds, 1e-9));
        it->setupSeconds += std::log(std::max(r.setupSeconds, 1e-9));
    }
    for (ModeSummary& m : out) {
        m.relmse = std::exp(m.relmse / m.probes);
        m.psnr /= m.probes;
        m.flip /= m.probes;
        m.frameSeconds = std::exp(m.frameSeconds / m.probes);
        m.setupSeconds = std::exp(m.setupSeconds / m.probes);
    }
    return out;
}

// The mode with the least setup + frame time whose relMSE is under the
// target on every probe.
const ModeSummary* fastestUnder(const std::vector<ModeSummary>& modes, double target) {
    const ModeSummary* best = nullptr;
    for (const ModeSummary& m : modes)
        if (m.worstRelmse <= target &&
            (!best || m.frameSeconds + m.setupSeconds < best->frameSeconds + best->setupSeconds))
            best = &m;
    return best;
}

struct RunInfo {
    double wallSeconds = 0;
    int threads = 1;
    std::string glRenderer;
};

std::string summaryText(const std::vector<Row>& rows, const std::vector<RefRow>& refs, const Plan& plan,
                        const std::vector<ProbeCase>& probes, const RunInfo& info) {
    std::ostringstream s;
    s << "# ibl bench render\n\n";
    s << "GL renderer against the CPU reference on one sphere, " << plan.size << "x" << plan.size
      << ", 1 sample per pixel. Probes:";
    for (const ProbeCase& p : probes) s << " " << p.name;
    s << ". Wall time " << humanSeconds(info.wallSeconds) << ", " << info.threads << " threads; GL: " << info.glRenderer
      << ".\n\n";
    s << "## Fastest mode under " << format("%g", kTarget * 100) << "% relMSE\n\n";
    s << "The mode with the least setup + frame time whose relMSE is under " << format("%g", kTarget * 100)
      << "% on every probe; errors and times are geometric means over the probes. Reference: the mean over the "
         "probes of its render time (mis, target "
      << format("%g", plan.targetError * 100) << "% relative standard error).\n\n";
    s << "| material | fastest mode | relMSE (worst) | PSNR dB | FLIP | frame | setup | reference |\n";
    s << "|---|---|---|---|---|---|---|---|\n";
    for (const MaterialCase& mc : plan.materials) {
        const auto modes = summarise(rows, mc.name);
        double refSeconds = 0;
        int n = 0;
        for (const RefRow& r : refs)
            if (r.material == mc.name) refSeconds += r.ref.stats.seconds, ++n;
        const std::string refText = n ? humanSeconds(refSeconds / n) : "-";
        const ModeSummary* m = fastestUnder(modes, kTarget);
        if (m)
            s << "| " << mc.name << " | " << m->mode << " | " << format("%.2e", m->relmse) << " ("
              << format("%.2e", m->worstRelmse) << ") | " << format("%.1f", m->psnr) << " | "
              << format("%.3f", m->flip) << " | " << humanSeconds(m->frameSeconds) << " | "
              << humanSeconds(m->setupSeconds) << " | " << refText << " |\n";
        else
            s << "| " << mc.name << " | none | - | - | - | - | - | " << refText << " |\n";
    }
    s << "\n## Every mode\n\n";
    for (const MaterialCase& mc : plan.materials) {
        s << "**" << mc.name << "** (" << mc.description << ")\n\n";
        s << "| mode | relMSE | worst | PSNR dB | FLIP | frame | setup |\n|---|---|---|---|---|---|---|\n";
        for (const ModeSummary& m : summarise(rows, mc.name))
            s << "| " << m.mode << " | " << format("%.2e", m.relmse) << " | " << format("%.2e", m.worstRelmse)
              << " | " << format("%.1f", m.psnr) << " | " << format("%.3f", m.flip) << " | "
              << humanSeconds(m.frameSeconds) << " | " << humanSeconds(m.setupSeconds) << " |\n";
        s << "\n";
    }
    s << "## References\n\n| probe | material | seconds | setup | integrals | mean rel. stderr | max | pixels over "
         "target | cached |\n";
    s << "|---|---|---|---|---|---|---|---|---|\n";
    for (const RefRow& r : refs)
        s << "| " << r.probe << " | " << r.material << " | " << humanSeconds(r.ref.stats.seconds) << " | "
          << humanSeconds(r.ref.stats.setupSeconds) << " | " << r.ref.stats.integrals << " | "
          << format("%.2e", r.ref.stats.meanRelError) << " | " << format("%.2e", r.ref.stats.maxRelError) << " | "
          << r.ref.stats.pixelsOverTarget << " | "
          << (r.ref.cached ? "yes" : "no") << " |\n";
    s << "\n## What is measured\n\n";
    s << "- **Scene**: a unit sphere at the origin seen from (0, 0, 4), fov_y " << kCameraFovYDeg
      << " degrees, transparent background; only pixels covered in both images (alpha > 0.5) are compared.\n";
    s << "- **Reference**: `ibl::reference::render`, method mis, 256 samples per integral, doubled until every "
         "pixel's relative standard error is under "
      << format("%g", plan.targetError * 100)
      << "% (or 65536 samples); mirror and glossy are deterministic. Cached in reference/ by (probe file, "
         "material, size, target).\n";
    s << "- **GL modes**: the material's product plan with one product resized (cube face edge; chain level-0 "
         "edge and levels; SH order; irradiance map size), computeProducts, gl::Renderer. pbr's `multiscatter off` "
         "is compared with the multiscatter reference; pbr `fis N` is specular \"fis\" (per-pixel filtered "
         "importance sampling of the radiance chain, N samples; its setup is the chain, its frame the sampling).\n";
    s << "- **Time**: frame = median of " << plan.frames
      << " renders after a warm-up (draw + read back, llvmpipe on the CPU); setup = computeProducts (every map "
         "the material reads).\n";
    s << "- **Error**: compare.h relMSE (eps 1e-2), HDR PSNR (peak of the reference), LDR-FLIP.\n";
    s << "- **error_vs_time.png**: relMSE (geometric mean over the probes) against frame time (top row) and "
         "setup time (bottom row), one column per material; the dotted line is 1%.\n";
    return s.str();
}

const char* const kColours[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#7f7f7f"};

std::string plotScript(const std::vector<Row>& rows, const Plan& plan, const std::string& png) {
    const int nRows = 2;  // frame time, setup time
    PlotGrid grid;
    grid.rows = nRows;
    grid.cols = static_cast<int>(plan.materials.size());
    grid.right = 220;
    std::ostringstream s;
    s << plotPreamble(grid, png, 0.05, 0.08)
      << multiplotLine(grid, "ibl bench render: GL relMSE against the reference (geometric mean over " +
                                 std::to_string(plan.probes.size()) +
                                 (plan.probes.size() == 1 ? " probe)" : " probes)"));
    int block = 0;
    for (int row = 0; row < nRows; ++row)
        for (const MaterialCase& mc : plan.materials) {
            const auto modes = summarise(rows, mc.name);
            std::vector<std::string> curves;
            for (const ModeSummary& m : modes)
                if (std::find(curves.begin(), curves.end(), m.curve) == curves.end()) curves.push_back(m.curve);
            std::string clauses = format("%g", kTarget) + " with lines dt 3 lc rgb '#444444' notitle";
            for (std::size_t c = 0; c < curves.size(); ++c) {
                const std::string name = "$d" + std::to_string(block++);
                s << name << " << EOD\n";
                for (const ModeSummary& m : modes)
                    if (m.curve == curves[c] && m.probes == static_cast<int>(plan.probes.size()))
                        s << format("%.6g ", row == 0 ? m.frameSeconds : m.setupSeconds)
                          << format("%.6g\n", std::max(m.relmse, 1e-9));
                s << "EOD\n";
                clauses += ", " + name + " using 1:2 with linespoints lc rgb '" + kColours[c % 7] +
                           "' pt 7 ps 0.8 title " + gpQuote(curves[c]);
            }
            s << "set title " << gpQuote(mc.name) << " noenhanced\n";
            s << "set xlabel " << gpQuote(row == 0 ? "frame seconds" : "setup seconds (maps)") << "\n";
            s << (&mc == &plan.materials.front() ? "set ylabel 'relMSE'\n" : "unset ylabel\n");
            s << "set key top right noenhanced box opaque samplen 2 font ',9'\n";
            s << "plot " << clauses << "\n";
        }
    s << "unset multiplot\nset output\n";
    return s.str();
}

// ------------------------------------------------------------------ the bench

ProbeCase loadProbe(const std::string& spec, BadPixelPolicy policy, bool quiet) {
    ProbeCase p;
    const bool isPath = spec.find('/') != std::string::npos || spec.find('.') != std::string::npos;
    p.path = isPath ? spec : std::string(kBenchProbeFolder) + "/" + spec + ".exr";
    p.name = fs::path(p.path).stem().string();
    p.in = readCheckedProbe(p.path, std::nullopt, ReadOptions{}, policy, quiet);
    return p;
}

int runBenchRender(const RenderBenchArgs& a) {
    setCommandName("ibl bench render");
    const auto t0 = Clock::now();
    const Plan plan = makePlan(a);
    checkGnuplot();
    std::vector<ProbeCase> probes;
    std::set<std::string> names;
    for (const std::string& spec : plan.probes) {
        probes.push_back(loadProbe(spec, plan.badPixelPolicy, a.quiet));
        ProbeCase& p = probes.back();
        const std::string base = p.name;
        for (int k = 2; names.count(p.name); ++k) p.name = base + "-" + std::to_string(k);
        names.insert(p.name);
    }
    const fs::path dir = makeOutputFolder(a.out);

    auto ctx = unwrap(gl::Context::create());
    std::vector<Row> rows;
    std::vector<RefRow> refs;
    for (const ProbeCase& p : probes)
        for (const MaterialCase& mc : plan.materials) {
            const auto tp = Clock::now();
            RefRow rr{p.name, mc.name, referenceOf(plan, p, mc, dir, a.quiet)};
            for (const Mode& mode : modesOf(mc, plan)) rows.push_back(measureMode(plan, p, mc, mode, rr.ref, *ctx));
            if (!a.quiet)
                std::fprintf(stderr, "%s: %s %s done (reference %s%s, %.1f s)\n", commandName().c_str(),
                             p.name.c_str(), mc.name.c_str(), humanSeconds(rr.ref.stats.seconds).c_str(),
                             rr.ref.cached ? ", cached" : "", secondsSince(tp));
            refs.push_back(std::move(rr));
        }
    RunInfo info;
    info.threads = plan.threads > 0 ? plan.threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
    info.glRenderer = ctx->renderer();
    writeTextFile(dir, "results.csv", csvText(rows, refs));
    const fs::path pngTmp = dir / ".error_vs_time.png.tmp";
    writePlot(dir, plotScript(rows, plan, pngTmp.string()), pngTmp);
    info.wallSeconds = secondsSince(t0);
    writeTextFile(dir, "summary.md", summaryText(rows, refs, plan, probes, info));
    if (!a.quiet)
        std::fprintf(stderr, "%s: %zu GL runs, %zu references in %.1f s; wrote %s/results.csv, error_vs_time.png, "
                     "summary.md\n",
                     commandName().c_str(), rows.size(), refs.size(), info.wallSeconds, a.out.c_str());
    return kExitOk;
}

}  // namespace

std::function<int()> addBenchRender(CLI::App& bench) {
    auto a = std::make_shared<RenderBenchArgs>();
    CLI::App* app = bench.add_subcommand(
        "render", "GL renderer error against the CPU reference vs frame and setup time, per material and mode "
                  "(results.csv, error_vs_time.png, summary.md)");
    app->footer("");
    app->add_option("--out", a->out,
                    "output folder (created): results.csv, error_vs_time.png, summary.md, reference/ (the cached "
                    "references; reruns reuse them)")
        ->required()
        ->type_name("DIR");
    app->add_option("--probes", a->probes,
                    "comma-separated probe files or names of the Blender studio-light worlds in " +
                        std::string(kBenchProbeFolder) + " (default all eight; --quick: forest, sunrise, studio)")
        ->type_name("LIST");
    app->add_flag("--quick", a->quick,
                  "three probes (forest, sunrise, studio); the references dominate the first run (at 128^2 on 2 "
                  "cores: glossy ~40 s, diffuse 1-6 min, pbr 2-14 min per probe), reruns reuse them");
    app->add_option("--materials", a->materials, "comma-separated: mirror, glossy, pbr, diffuse (default all)")
        ->type_name("LIST");
    app->add_option("--cube-sizes", a->cubeSizes,
                    "cube face edges of the mirror and glossy cubes and the pbr chain (default 32,64,128,256,512; "
                    "glossy and the chain stop at 256)")
        ->type_name("LIST");
    app->add_option("--size", a->size, "image width and height (default 128)")->type_name("W");
    app->add_option("--frames", a->frames, "timed GL frames per mode, the median is reported (default 5)")
        ->type_name("N");
    app->add_option("--target-error", a->targetError,
                    "the reference's relative standard error per pixel (default 0.5%)")
        ->type_name("E");
    app->add_option("--threads", a->threads, "threads of the reference and the maps (default 0 = all cores)")
        ->type_name("N");
    addBadPixelsOption(*app, a->badPixels);
    app->add_flag("--quiet,-q", a->quiet, "no progress line and no notes");
    return [a, app]() -> int { return app->parsed() ? runBenchRender(*a) : -1; };
}

}  // namespace ibl::cli
