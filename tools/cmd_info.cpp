// `ibl info IN [--from LAYOUT] [--json]`: what a probe file holds; for a
// GPU container (.ktx, .ktx2, .dds) also its container, texel format, face
// size, faces, levels and key/value data; the levels of a tiled MIP-mapped
// EXR or a container, the parts of a multi-part EXR.
// Works on files with NaN/Inf (it reports them rather than refusing).
#include <cmath>
#include <cstdio>
#include <memory>

#include <nlohmann/json.hpp>

#include "cli_common.h"
#include "cli_probe.h"
#include "ibl/stats.h"

namespace ibl::cli {
namespace {

using nlohmann::ordered_json;
constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = 180.0 / kPi;

struct InfoArgs {
    std::string in, from;
    int part = 0;
    bool json = false;
};

// The brightest direction in the forms a user types elsewhere.
struct DirectionForms {
    dvec3 w;
    dvec2 latlongUv;
    double azimuthDeg;    // 0 at +Z (latlong centre), +90 at +X (latlong u = 0.25)
    double elevationDeg;  // +90 at +Y
};

DirectionForms directionForms(const dvec3& w) {
    DirectionForms d;
    d.w = w;
    d.latlongUv = LayoutMap(Layout::latlong, 2, 1).toUv(w);
    d.azimuthDeg = std::atan2(w.x, w.z) * kDeg;
    d.elevationDeg = std::asin(std::clamp(w.y, -1.0, 1.0)) * kDeg;
    return d;
}

std::string sampleType(const LoadedImage& img) {
    if (img.linearised) return std::to_string(img.bitsPerChannel) + "-bit integer, linearised";
    if (img.format == "hdr") return "RGBE";
    if (img.bitsPerChannel == 16) return "16-bit half float";
    if (img.bitsPerChannel == 32) return "32-bit float";
    return std::to_string(img.bitsPerChannel) + "-bit";
}

double stops(double range) { return range > 0 ? std::log2(range) : 0.0; }

ordered_json infoJson(const InputProbe& in, const ProbeInfo& info) {
    const Image& im = in.loaded.image;
    DirectionForms d = directionForms(info.brightestDirection);
    ordered_json j;
    j["file"] = in.path;
    j["format"] = in.loaded.format;
    j["bitsPerChannel"] = in.loaded.bitsPerChannel;
    j["linearised"] = in.loaded.linearised;
    j["width"] = im.width;
    j["height"] = im.height;
    j["channels"] = im.channels;
    j["layout"] = layoutName(in.layout);
    j["layoutSource"] = in.layoutSource;
    j["sizeParameter"] = layoutSizeParameter(in.layout, im.width, im.height);
    j["min"] = info.min;
    j["max"] = info.max;
    j["mean"] = info.mean;
    j["integral"] = info.integral;
    j["luminanceIntegral"] = info.luminanceIntegral;
    j["solidAngleSum"] = info.solidAngleSum;
    const PixelScan& s = info.scan;
    j["nan"] = s.nan;
    j["inf"] = s.inf;
    j["negative"] = s.negative;
    j["denormal"] = s.denormal;
    j["mostNegative"] = s.mostNegative;
    j["firstNonFinite"] = s.firstNonFiniteI >= 0 ? ordered_json::array({s.firstNonFiniteI, s.firstNonFiniteJ})
                                                 : ordered_json(nullptr);
    j["dynamicRange"] = info.dynamicRange;
    j["dynamicRangeStops"] = stops(info.dynamicRange);
    j["brightest"] = {{"direction", {d.w.x, d.w.y, d.w.z}},
                      {"latlongUv", {d.latlongUv.x, d.latlongUv.y}},
                      {"azimuthDeg", d.azimuthDeg},
                      {"elevationDeg", d.elevationDeg},
                      {"solidAngleSr", info.brightestSolidAngle},
                      {"energyFraction", info.brightestEnergyFraction}};
    j["metadata"] = in.loaded.metadata;
    return j;
}

// What a GPU container says about its texture.
ordered_json containerJson(const GpuTextureInfo& t) {
    ordered_json j;
    j["container"] = t.container;
    j["pixelFormat"] = enumName(kPixelFormatNames, t.pixelFormat);
    j["formatName"] = t.formatName;
    j["width"] = t.width;
    j["height"] = t.height;
    j["faces"] = t.faces;
    j["levels"] = t.levels;
    ordered_json kv = ordered_json::object();
    for (const auto& [key, value] : t.keyValues) kv[key] = value;
    j["keyValues"] = kv;
    return j;
}

void printContainer(const GpuTextureInfo& t) {
    std::printf("container:     %s, %s (%s), %s %d x %d, %d mip level%s\n", t.container.c_str(), t.formatName.c_str(),
                enumName(kPixelFormatNames, t.pixelFormat), t.faces == 6 ? "cube map of 6 faces" : "2D texture",
                t.width, t.height, t.levels, t.levels == 1 ? "" : "s");
    bool header = false;
    for (const auto& [key, value] : t.keyValues) {
        std::printf("%s%s = %s\n", header ? "               " : "key/value:     ", key.c_str(), value.c_str());
        header = true;
    }
    if (!header) std::printf("key/value:     none (the container has no key/value data)\n");
}

void printChannels(const ProbeInfo& info) {
    static const char* kNames[3] = {"R", "G", "B"};
    std::printf("  %-8s %13s %13s %13s %13s\n", "channel", "min", "max", "mean", "integral");
    for (int c = 0; c < 3; ++c)
        std::printf("  %-8s %13.6g %13.6g %13.6g %13.6g\n", kNames[c], info.min[c], info.max[c], info.mean[c],
                    info.integral[c]);
}

void printHuman(const InputProbe& in, const ProbeInfo& info) {
    const Image& im = in.loaded.image;
    const PixelScan& s = info.scan;
    std::printf("file:          %s (%s, %s, %d channels)\n", in.path.c_str(), in.loaded.format.c_str(),
                sampleType(in.loaded).c_str(), im.channels);
    std::printf("layout:        %s (%s)\n", layoutName(in.layout), in.layoutSource.c_str());
    std::printf("size:          %dx%d (size parameter %lld)\n", im.width, im.height,
                layoutSizeParameter(in.layout, im.width, im.height));
    printChannels(info);
    std::printf("luminance:     integral %.6g (over %.6f sr; 4 pi = %.6f)\n", info.luminanceIntegral,
                info.solidAngleSum, 4 * kPi);
    std::printf("bad values:    %llu NaN, %llu Inf, %llu negative (down to %g), %llu denormal",
                static_cast<unsigned long long>(s.nan), static_cast<unsigned long long>(s.inf),
                static_cast<unsigned long long>(s.negative), s.mostNegative,
                static_cast<unsigned long long>(s.denormal));
    if (s.firstNonFiniteI >= 0) std::printf("; first NaN/Inf at pixel (%d, %d)", s.firstNonFiniteI, s.firstNonFiniteJ);
    std::printf("\n");
    std::printf("dynamic range: %.6g (%.1f stops)\n", info.dynamicRange, stops(info.dynamicRange));
    DirectionForms d = directionForms(info.brightestDirection);
    std::printf("brightest:     direction (%.4f, %.4f, %.4f) = latlong (u, v) (%.4f, %.4f)\n", d.w.x, d.w.y, d.w.z,
                d.latlongUv.x, d.latlongUv.y);
    std::printf("               azimuth %.2f deg (0 = +Z, 90 = +X), elevation %.2f deg\n", d.azimuthDeg,
                d.elevationDeg);
    std::printf("               solid angle %.6g sr, %.2f%% of the luminance integral\n", info.brightestSolidAngle,
                100.0 * info.brightestEnergyFraction);
    bool header = false;
    for (const auto& [key, value] : in.loaded.metadata) {
        if (key.rfind("ibl:", 0) != 0) continue;
        std::printf("%s%s = %s\n", header ? "               " : "metadata:      ", key.c_str(), value.c_str());
        header = true;
    }
}

// A 2D texture in a GPU container (a data table such as `ibl dfg`'s) is no
// probe: its container, size and key/value data are printed; nullopt when
// the file is not one.
std::optional<int> describeTexture(const InfoArgs& a) {
    auto r = readImage(a.in, ReadOptions{.part = a.part});
    if (!r || !r->gpuTexture || r->gpuTexture->faces != 1) return std::nullopt;
    const GpuTextureInfo& t = *r->gpuTexture;
    if (a.json) {
        ordered_json j;
        j["file"] = a.in;
        j["format"] = r->format;
        j["width"] = r->image.width;
        j["height"] = r->image.height;
        j["channels"] = r->image.channels;
        j["layout"] = nullptr;
        j["container"] = containerJson(t);
        std::printf("%s\n", j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace).c_str());
    } else {
        printContainer(t);
        std::printf("file:          %s (%s, %d channels; a 2D texture, not a probe: --from LAYOUT reads it as one)\n",
                    a.in.c_str(), r->format.c_str(), r->image.channels);
    }
    return kExitOk;
}

int runInfo(const InfoArgs& a) {
    std::optional<Layout> from;
    if (!a.from.empty()) from = parseLayoutOption("--from", a.from);
    InputProbe in;
    try {
        in = readInputProbe(a.in, from, ReadOptions{.part = a.part});
    } catch (const CliError&) {
        if (!from)
            if (auto done = describeTexture(a)) return *done;
        throw;
    }
    ProbeInfo info = analyzeProbe(in.loaded.image, in.layout);
    // every part of a multi-part file (a mip chain): which one was analysed
    std::vector<ImagePart> parts;
    if (in.loaded.parts.size() > 1) parts = in.loaded.parts;
    // a tiled MIP-mapped EXR or a GPU container: the parts are its levels
    const bool levels = in.loaded.partsAreMipLevels;
    if (a.json) {
        ordered_json j = infoJson(in, info);
        if (in.loaded.gpuTexture) j["container"] = containerJson(*in.loaded.gpuTexture);
        if (!parts.empty()) {
            j[levels ? "level" : "part"] = in.loaded.part;
            for (const ImagePart& p : parts)
                j[levels ? "levels" : "parts"].push_back(
                    {{"name", p.name}, {"width", p.width}, {"height", p.height}, {"channels", p.channels}});
        }
        std::printf("%s\n", j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace).c_str());
    } else {
        if (in.loaded.gpuTexture) printContainer(*in.loaded.gpuTexture);
        if (!parts.empty()) {
            const char* what = levels ? "level" : "part";
            std::printf("%ss:%s       %zu (this is %s %d; --%s N describes another)\n", what, levels ? "" : " ",
                        parts.size(), what, in.loaded.part, what);
            for (std::size_t k = 0; k < parts.size(); ++k)
                std::printf("  %s %-3zu%s   %d x %d, %d channels%s%s\n", what, k, levels ? "" : " ", parts[k].width,
                            parts[k].height, parts[k].channels, parts[k].name.empty() ? "" : ", ",
                            parts[k].name.c_str());
        }
        printHuman(in, info);
    }
    return kExitOk;
}

}  // namespace

Action setupInfo(CLI::App& sub) {
    auto a = std::make_shared<InfoArgs>();
    sub.add_option("IN", a->in, "probe file (a pattern with %s for --from faces)")->required();
    sub.add_option("--from", a->from, "layout (default: from the file's attributes, else its aspect ratio)")
        ->type_name("LAYOUT");
    addPartOption(sub, a->part);
    sub.add_flag("--json", a->json,
                 "print one JSON object instead of text (with \"parts\" for multi-part files, \"levels\" for tiled "
                 "MIP-mapped EXRs and GPU containers, \"container\" for .ktx, .ktx2 and .dds)");
    return [a] { return runInfo(*a); };
}

}  // namespace ibl::cli
