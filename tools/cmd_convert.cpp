// `ibl convert IN OUT --to LAYOUT ...`: one probe into another layout,
// orientation, size and file format.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <memory>

#include "cli_common.h"
#include "cli_probe.h"
#include "ibl/convert.h"
#include "ibl/orient.h"
#include "ibl/stats.h"

namespace ibl::cli {
namespace {

struct ConvertArgs {
    std::string in, out, to, from, size, rotate, mirror, convention, toConvention, sunTo, sunFrom, format, pixelFormat;
    std::string badPixels = "error";
    std::string colorspace = "sRGB";
    bool colorspaceGiven = false;
    int part = 0;
    std::string exposure;
    bool quiet = false;
    bool tiled = false;
};

// Everything the command line says, validated before any file is read, so a
// usage error never costs a read or a conversion.
struct ConvertPlan {
    Layout to = Layout::latlong;
    std::optional<Layout> from;
    std::optional<long long> size;
    FileFormat format = FileFormat::exr;
    PixelFormat pixelFormat = PixelFormat::rgba16f;
    double exposure = 0.0;
    BadPixelPolicy badPixels = BadPixelPolicy::error;
    std::optional<Convention> convention, toConvention;
    dmat3 rotation{1.0}, mirror{1.0};
    SunMove sun;
    bool tiled = false;
};

ConvertPlan planConvert(const ConvertArgs& a) {
    ConvertPlan p;
    p.format = outputFormat(a.out, a.format);
    p.to = outputLayoutOption(a.out, p.format, a.to, std::nullopt);
    p.pixelFormat = parsePixelFormatOption(a.pixelFormat, p.format);
    if (!a.from.empty()) p.from = parseLayoutOption("--from", a.from);
    p.exposure = parseExposureOption(a.exposure, p.format);
    p.badPixels = parseBadPixelsOption(a.badPixels);
    if (!a.convention.empty()) p.convention = unwrap(findConvention(a.convention), kExitUsage, "--convention");
    p.toConvention = parseToConventionOption(a.toConvention, p.to, p.format);
    if (!a.rotate.empty()) p.rotation = unwrap(parseRotation(a.rotate), kExitUsage, "--rotate");
    if (!a.mirror.empty()) p.mirror = unwrap(mirrorMatrix(a.mirror), kExitUsage, "--mirror");
    p.sun = parseSunOptions(a.sunTo, a.sunFrom);
    checkTiledOption(a.tiled, a.out, p.format, p.to);
    p.tiled = a.tiled;
    if (!a.size.empty()) {
        p.size = parseSizeOption("--size", a.size);
        (void)unwrap(layoutImageSize(p.to, *p.size), kExitUsage, "--size");
    }
    return p;
}

// C of worldFromFile = R * S * C, with the face order of cube inputs applied.
dmat3 conventionMatrix(const ConvertPlan& p, InputProbe& in) {
    if (!p.convention) return dmat3(1.0);
    const Convention& c = *p.convention;
    if (isCubeLayout(in.layout)) {
        applyCubeFaceOrder(in.loaded.image, in.layout, c);
    } else if (c.cubeOnly) {
        usageError("--convention " + c.name + " applies to cube layouts only, but " + in.path + " is " +
                   layoutName(in.layout));
    }
    return c.worldFromFile;
}

Metadata outputMetadata(const ConvertArgs& a, const InputProbe& in, const dmat3& worldFromFile, bool exactCopy) {
    Metadata md;
    md["ibl:conversion"] = exactCopy ? "exact copy" : "resampled";
    md["ibl:source"] = a.in;
    md["ibl:sourceLayout"] = layoutName(in.layout);
    md["ibl:commandLine"] = commandLine();
    md["ibl:worldFromFile"] = matrixText(worldFromFile);
    if (!a.convention.empty()) md["ibl:convention"] = a.convention;
    if (!a.rotate.empty()) md["ibl:rotate"] = a.rotate;
    if (!a.mirror.empty()) md["ibl:mirror"] = a.mirror;
    if (a.badPixels != "error") md["ibl:badPixels"] = a.badPixels;
    return md;
}

int runConvert(const ConvertArgs& a) {
    PhaseTimes times("convert");
    ConvertPlan p = planConvert(a);
    Layout inGuess = p.from.value_or(hasFacePattern(a.in) ? Layout::faces : Layout::latlong);
    checkOutputFolder(a.out, p.to);
    checkNotSameFile(a.in, inGuess, a.out, p.to);

    ReadOptions ro;
    ro.colorspace = a.colorspace;
    ro.part = a.part;
    InputProbe in = readCheckedProbe(a.in, p.from, ro, p.badPixels, a.quiet, p.convention ? &*p.convention : nullptr);
    times.mark("read");
    // --colorspace names the encoding of integer data: it must touch the input or the output
    if (a.colorspaceGiven && !in.loaded.linearised && p.format != FileFormat::png)
        usageError("--colorspace " + a.colorspace + " has no effect: it names the encoding of 8/16-bit integer "
                   "files (an integer input, a PNG output), and " + a.in + " is " +
                   std::to_string(in.loaded.bitsPerChannel) + "-bit " + in.loaded.format + ", " + a.out +
                   " is not PNG (float outputs are linear Rec.709)");
    const dmat3 convention = conventionMatrix(p, in);  // first: it reorders the faces of cube inputs
    const dmat3 beforeSun = p.rotation * p.mirror * convention;
    const dmat3 worldFromFile = sunRotation(p.sun, in, beforeSun, a.quiet) * beforeSun;
    // an output for another tool: its file direction d holds our radiance from C_out d
    const dmat3 outFromIn = p.toConvention ? fileFromWorld(*p.toConvention) * worldFromFile : worldFromFile;

    const Image& src = in.loaded.image;
    long long n = p.size.value_or(defaultSizeParameter(in.layout, src.width, src.height, p.to));
    const ImageSize outSize = unwrap(layoutImageSize(p.to, n), kExitUsage, "--size");
    // texel-to-texel maps (identity, whole-column yaws, mirrors, cube turns and arrangements) are copies
    const bool exactCopy = isExactCopy(in.layout, src.width, src.height, p.to, outSize.width, outSize.height, outFromIn);
    if (exactCopy && !a.quiet)
        std::fprintf(stderr, "%s: %s: an exact copy (every output texel is a source texel: nothing resampled)\n",
                     commandName().c_str(), a.out.c_str());
    ConvertOptions opt;
    opt.worldFromFile = outFromIn;
    Progress progress("ibl convert: " + a.out, a.quiet);
    opt.exec.progress = progress.callback();
    Image dst = unwrap(convert(src, in.layout, p.to, n, opt), kExitFailure, a.in);
    progress.finish();
    if (p.toConvention) applyCubeFaceOrder(dst, p.to, *p.toConvention, FaceOrder::oursToFile);
    times.mark("convert");

    OutputProbe out;
    out.path = a.out;
    out.layout = p.to;
    out.format = p.format;
    out.pixelFormat = p.pixelFormat;
    out.exposure = p.exposure;
    out.colorspace = a.colorspace;
    out.metadata = outputMetadata(a, in, worldFromFile, exactCopy);
    out.toConvention = p.toConvention;
    out.exrTiled = p.tiled;
    addSunMetadata(a.sunTo, a.sunFrom, out.metadata);
    out.quiet = a.quiet;
    writeOutputProbe(dst, out);
    times.mark("write");
    return kExitOk;
}

}  // namespace

Action setupConvert(CLI::App& sub) {
    auto a = std::make_shared<ConvertArgs>();
    sub.add_option("IN", a->in, "input probe (a pattern with %s for --from faces)")->required();
    sub.add_option("OUT", a->out, "output probe (a pattern with %s for --to faces)")->required();
    sub.add_option("--to", a->to,
                   "output layout: " + layoutNameList() +
                       " (required, except for .ktx, .ktx2 and .dds outputs: a cube map in the container's own "
                       "face order)")
        ->type_name("LAYOUT");
    sub.add_option("--from", a->from, "input layout (default: from the file's attributes, else its aspect ratio)")
        ->type_name("LAYOUT");
    sub.add_option("--size", a->size,
                   "cube face edge for cube layouts, image width otherwise (default: keeps the source resolution)")
        ->type_name("N");
    sub.add_option("--rotate", a->rotate, "rotate the environment: yaw,pitch,roll in degrees")->type_name("Y,P,R");
    addSunOptions(sub, a->sunTo, a->sunFrom);
    sub.add_option("--mirror", a->mirror, "mirror the environment across the plane normal to AXIS (x, y or z)")
        ->type_name("AXIS");
    addConventionOption(sub, a->convention);
    addToConventionOption(sub, a->toConvention);
    addTiledOption(sub, a->tiled);
    sub.add_option("--format", a->format, "output format: " + enumNameList(kFileFormatNames, ", ", " or ") + " (default: from the extension)")
        ->type_name("FORMAT");
    addPixelFormatOption(sub, a->pixelFormat);
    addBadPixelsOption(sub, a->badPixels);
    addPartOption(sub, a->part);
    sub.add_option("--colorspace", a->colorspace,
                   "colour space of 8/16-bit integer files: linearises such inputs, encodes PNG output (default sRGB; "
                   "an error when neither the input nor the output is such a file)")
        ->type_name("NAME")
        ->each([a](const std::string&) { a->colorspaceGiven = true; });
    sub.add_option("--exposure", a->exposure, "exposure in stops for PNG output")->type_name("EV");
    sub.add_flag("--quiet,-q", a->quiet, "no progress line and no notes (warnings about lost data stay)");
    return [a] { return runConvert(*a); };
}

}  // namespace ibl::cli
