// `ibl filter IN OUT --kernel phong|gauss|ggx|irradiance|chrome [--exponent E]
//  [--sharpness K] [--roughness R] [--threshold T --sky RGB --ground RGB
//  --horizon-width DEG] [--to LAYOUT] [--size N]
//  [--mips M [--mip-mapping linear|filament]]
//  [--method fast|reference] [--report] [--format F] [--quiet]`:
// a prefiltered probe (library: ibl/filter.h). --report prints one JSON line
// on stdout measuring the result against the reference quadrature where
// its error is largest: every texel of maps up to 64^2 faces, else random,
// stratified and hardest texels (FilterReport::sampling).
// chrome (filter.h): the lights (luminance >= T x mean), blurred by the vMF
// lobe of sharpness K (default 8: ~20 degrees), plus the horizon gradient
// from --ground to --sky over +-DEG around the horizon.
// --mips M: a chain of M levels, level k of size N >> k, its roughness from
// --mip-mapping (default linear; filter.h has the mappings and the phong /
// gauss parameter of a level); --roughness, --exponent and --sharpness are
// then refused (the chain sets them), and so are irradiance and chrome. OUT
// with %d: one file per level; else one multi-part EXR, a part per level, or
// with --tiled one tiled MIP-mapped EXR (io.h, WriteOptions::exrTiled: the
// chain's levels, then averages down to 1 x 1). Each level's metadata: the
// ibl:* keys of a single map plus ibl:mipLevel, ibl:mipLevels, ibl:roughness,
// ibl:mipMapping. --report prints one JSON line per level (level 0 first),
// each with "mip_level", "roughness" and "parameter".
// --max-error E (with --report): exit 1, writing nothing, when a measured
// rms relative error is above E (the report lines are still printed).
#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <vector>
#include <algorithm>

#include "cli_common.h"
#include "cli_probe.h"
#include "ibl/convert.h"
#include "ibl/filter.h"

namespace ibl::cli {

namespace {

struct FilterArgs {
    std::string in, out, kernel, to, from, size, method = "fast", format, pixelFormat, mips, mipMapping;
    std::string exponent, sharpness, roughness, threshold, sky, ground, horizonWidth, maxError;
    std::string badPixels = "error", exposure, toConvention, sunTo, sunFrom;
    int part = 0;
    bool report = false, quiet = false, tiled = false;
};

// The kernel parameters' options, --exponent ...: each sets the parameter of
// the kernels whose row names it (kFilterKernels' parameterText).
struct ParameterOption {
    const char* name;
    std::string FilterArgs::*text;
};
constexpr ParameterOption kParameterOptions[] = {
    {"exponent", &FilterArgs::exponent}, {"sharpness", &FilterArgs::sharpness}, {"roughness", &FilterArgs::roughness}};

// --mips and --mip-mapping, checked before any work (the level count against
// the size once the size is known).
struct MipArgs {
    int levels = 0;  // 0: no chain
    MipMapping mapping = MipMapping::linear;
};
MipArgs parseMipArgs(const FilterArgs& a, FilterKernel kernel, Layout to, FileFormat format) {
    MipArgs m;
    if (a.mips.empty()) {
        if (!a.mipMapping.empty()) usageError("--mip-mapping applies only with --mips");
        return m;
    }
    const long long levels = parseSizeOption("--mips", a.mips);
    if (levels < 1) usageError("--mips must be at least 1, not " + a.mips);
    m.levels = static_cast<int>(std::min<long long>(levels, 64));
    if (!a.mipMapping.empty()) {
        auto mapping = parseMipMapping(a.mipMapping);
        if (!mapping) usageError("--mip-mapping: unknown mapping '" + a.mipMapping + "' (expected " +
                                 enumNameList(kMipMappingNames, ", ", " or ") + ")");
        m.mapping = *mapping;
    }
    const FilterKernelRow& row = filterKernelRow(kernel);
    if (row.mip == KernelMip::none)
        usageError(std::string("--mips: kernel ") + row.name + " has no mip chain (" + mipChainKernelList() + ")");
    // only the kernel's own parameter option can be given here (runFilter
    // refused the others)
    for (const ParameterOption& p : kParameterOptions)
        if (!(a.*p.text).empty())
            usageError(std::string("--") + p.name +
                       " does not apply with --mips (--mip-mapping sets each level's parameter)");
    const bool perLevel = a.out.find("%d") != std::string::npos;
    if (!perLevel && to == Layout::faces)
        usageError("--mips with --to faces needs OUT with %d (one set of six faces per level)");
    if (!perLevel && format != FileFormat::exr && format != FileFormat::exrHalf && !isGpuContainer(format))
        usageError("--mips: one file holds a mip chain only as EXR, KTX, KTX 2 or DDS; use OUT with %d for one file "
                   "per level");
    return m;
}

// --max-error: when a report is above it, prints every report line and fails
// before anything is written.
void checkMaxError(const FilterArgs& a, const std::vector<const FilterReport*>& reports) {
    if (a.maxError.empty()) return;
    const double limit = parseNumberOption("--max-error", a.maxError);
    for (const FilterReport* r : reports) {
        if (!(r->rmsRelError > limit)) continue;
        for (const FilterReport* p : reports) std::printf("%s\n", p->toJson().c_str());
        char buf[160];
        std::snprintf(buf, sizeof buf, "rms relative error %.3g against the reference is above --max-error %s",
                      r->rmsRelError, a.maxError.c_str());
        const std::string where = r->mipLevel >= 0 ? " (mip level " + std::to_string(r->mipLevel) + ")" : "";
        inputError(a.out + ": " + buf + where + "; nothing written");
    }
}

// The input of both filter paths: read, checked, and turned by --sun-to
// (resampled at its own layout and size; the filter's blur follows).
InputProbe readFilterInput(const FilterArgs& a, const std::optional<Layout>& from) {
    InputProbe in = readCheckedProbe(a.in, from, ReadOptions{.part = a.part}, parseBadPixelsOption(a.badPixels), a.quiet);
    const SunMove sun = parseSunOptions(a.sunTo, a.sunFrom);
    if (!sun.to) return in;
    ConvertOptions c;
    c.worldFromFile = sunRotation(sun, in, dmat3(1.0), a.quiet);
    const Image& src = in.loaded.image;
    in.loaded.image = unwrap(convert(src, in.layout, in.layout, defaultSizeParameter(in.layout, src.width, src.height, in.layout), c),
                             kExitFailure, a.in);
    return in;
}

// The output of both filter paths and the metadata they share.
OutputProbe filterOutput(const FilterArgs& a, const FilterOptions& o, const InputProbe& in, Layout to, FileFormat format,
                         double exposure) {
    OutputProbe out;
    out.path = a.out;
    out.layout = to;
    out.format = format;
    out.pixelFormat = parsePixelFormatOption(a.pixelFormat, format);
    out.exposure = exposure;
    out.quiet = a.quiet;
    out.exrTiled = a.tiled;
    out.metadata["ibl:source"] = a.in;
    out.metadata["ibl:sourceLayout"] = layoutName(in.layout);
    out.metadata["ibl:commandLine"] = commandLine();
    out.metadata["ibl:filterKernel"] = filterKernelName(o.kernel);
    out.metadata["ibl:filterMethod"] = filterMethodName(o.method);
    addSunMetadata(a.sunTo, a.sunFrom, out.metadata);
    return out;
}

int runFilterChain(const FilterArgs& a, const FilterOptions& o, const MipArgs& mips, Layout to, FileFormat format,
                   double exposure, const std::optional<Layout>& from, const std::optional<long long>& size,
                   const std::optional<Convention>& toConv) {
    PhaseTimes times("filter");
    InputProbe in = readFilterInput(a, from);
    times.mark("read");
    const Image& src = in.loaded.image;
    const long long n = size.value_or(defaultSizeParameter(in.layout, src.width, src.height, to));
    const int most = maxMipLevels(to, n);
    if (mips.levels > most)
        usageError("--mips " + std::to_string(mips.levels) + ": " + layoutName(to) + " of size " + std::to_string(n) +
                   " has at most " + std::to_string(most) + " levels (log2(" + std::to_string(n) + ") + 1)");
    for (int k = 0; k < mips.levels; ++k) checkNotSameFile(a.in, in.layout, mipLevelPath(a.out, k), to);
    Progress progress("ibl filter: " + a.out, a.quiet);
    FilterOptions opt = o;
    opt.exec.progress = progress.callback();
    std::vector<FilterResult> chain =
        unwrap(filterMipChainMeasured(src, in.layout, to, n, mips.levels, mips.mapping, opt, a.report), kExitFailure,
               a.in);
    progress.finish();
    times.mark("filter");

    OutputProbe out = filterOutput(a, o, in, to, format, exposure);
    out.toConvention = toConv;
    out.metadata["ibl:mipMapping"] = mipMappingName(mips.mapping);
    out.metadata["ibl:mipLevels"] = std::to_string(mips.levels);
    std::vector<Image> images;
    std::vector<Metadata> levelMetadata;
    for (int k = 0; k < mips.levels; ++k) {
        const double p = mipRoughness(k, mips.levels, mips.mapping);
        char text[32];
        std::snprintf(text, sizeof text, "%.9g", p);
        Metadata md;
        md["ibl:mipLevel"] = std::to_string(k);
        md["ibl:roughness"] = text;
        md["ibl:filterParameter"] = p > 0 ? filterParameterText(mipLevelOptions(o, p)) : "none (conversion)";
        levelMetadata.push_back(md);
        images.push_back(toConv ? toOutputConvention(chain[k].image, to, *toConv, mipLevelPath(a.out, k), a.quiet)
                                : std::move(chain[k].image));
    }
    if (a.report) {
        std::vector<const FilterReport*> reports;
        for (const FilterResult& r : chain) reports.push_back(&*r.report);
        checkMaxError(a, reports);
    }
    writeOutputProbeMips(images, out, levelMetadata);
    times.mark("write");
    if (a.report)
        for (const FilterResult& r : chain) std::printf("%s\n", r.report->toJson().c_str());
    return kExitOk;
}

int runFilter(const FilterArgs& a) {
    auto kernel = parseFilterKernel(a.kernel);
    if (!kernel) usageError("--kernel: unknown kernel '" + a.kernel + "' (expected " + filterKernelNameList() + ")");
    auto method = parseFilterMethod(a.method);
    if (!method) usageError("--method: unknown method '" + a.method + "' (expected " + enumNameList(kFilterMethodNames, ", ", " or ") + ")");
    FilterOptions o;
    o.kernel = *kernel;
    o.method = *method;
    const FilterKernelRow& row = filterKernelRow(o.kernel);
    if (o.kernel == FilterKernel::chrome) o.sharpness = kChromeSharpness;
    // a kernel's parameter option given to another kernel is a usage error
    for (const ParameterOption& p : kParameterOptions) {
        const std::string& text = a.*p.text;
        if (text.empty()) continue;
        const std::string option = std::string("--") + p.name;
        auto owns = [&](const FilterKernelRow& r) { return std::string_view(r.parameterText) == p.name; };
        if (!owns(row)) usageError(option + " applies only to --kernel " + filterKernelNameList(owns));
        o.*row.parameter = parseNumberOption(option, text);
    }
    // so are the chrome options
    auto chromeOption = [&](const char* name, const std::string& text) {
        if (text.empty()) return false;
        if (o.kernel != FilterKernel::chrome) usageError(std::string(name) + " applies only to --kernel chrome");
        return true;
    };
    if (chromeOption("--threshold", a.threshold))
        o.chrome.lightThreshold = parseNumberOption("--threshold", a.threshold);
    if (chromeOption("--horizon-width", a.horizonWidth))
        o.chrome.horizon.widthDeg = parseNumberOption("--horizon-width", a.horizonWidth);
    if (chromeOption("--sky", a.sky)) o.chrome.horizon.sky = parseRgbOption("--sky", a.sky);
    if (chromeOption("--ground", a.ground)) o.chrome.horizon.ground = parseRgbOption("--ground", a.ground);
    if (row.parameter && !filterParameterInRange(row, o.*row.parameter))
        usageError("--" + std::string(row.parameterText) + " must be " +
                   (row.parameterMax == kUnboundedParameter ? "" : "in ") + filterParameterRangeText(row));
    if (o.kernel == FilterKernel::phong && o.method == FilterMethod::fast && o.exponent < kPhongFastMinExponent) {
        char buf[200];
        std::snprintf(buf, sizeof buf,
                      ": the fast method is accurate for exponents >= %g only (filter.h kPhongFastMinExponent); use "
                      "--method reference (exact quadrature)",
                      kPhongFastMinExponent);
        usageError("--exponent " + a.exponent + buf);
    }
    if (o.kernel == FilterKernel::chrome && !(o.chrome.lightThreshold > 0)) usageError("--threshold must be > 0");
    if (o.kernel == FilterKernel::chrome && !(o.chrome.horizon.widthDeg > 0 && o.chrome.horizon.widthDeg <= 90))
        usageError("--horizon-width must be in (0, 90] degrees");
    for (const auto& c : {o.chrome.horizon.sky, o.chrome.horizon.ground})
        for (double v : c)
            if (!(v >= 0)) usageError("--sky and --ground must be non-negative");

    const FileFormat format = outputFormat(a.out, a.format);
    (void)parsePixelFormatOption(a.pixelFormat, format);
    const Layout to = outputLayoutOption(a.out, format, a.to, Layout::vstrip);
    std::optional<Layout> from;
    if (!a.from.empty()) from = parseLayoutOption("--from", a.from);
    std::optional<long long> size;
    if (!a.size.empty()) {
        size = parseSizeOption("--size", a.size);
        (void)unwrap(layoutImageSize(to, *size), kExitUsage, "--size");
    }
    if (!a.maxError.empty()) {
        if (!a.report) usageError("--max-error needs --report (the error is measured by the report)");
        if (!(parseNumberOption("--max-error", a.maxError) >= 0)) usageError("--max-error must be >= 0");
    }
    const double exposure = parseExposureOption(a.exposure, format);
    const std::optional<Convention> toConv = parseToConventionOption(a.toConvention, to, format);
    (void)parseSunOptions(a.sunTo, a.sunFrom);  // usage errors before any read
    checkTiledOption(a.tiled, a.out, format, to);
    const MipArgs mips = parseMipArgs(a, o.kernel, to, format);
    if (mips.levels > 0) {
        checkOutputFolder(a.out, to, mips.levels);
        return runFilterChain(a, o, mips, to, format, exposure, from, size, toConv);
    }
    Layout inGuess = from.value_or(hasFacePattern(a.in) ? Layout::faces : Layout::latlong);
    checkOutputFolder(a.out, to);
    checkNotSameFile(a.in, inGuess, a.out, to);

    InputProbe in = readFilterInput(a, from);
    const Image& src = in.loaded.image;
    const long long n = size.value_or(defaultSizeParameter(in.layout, src.width, src.height, to));
    Progress progress("ibl filter: " + a.out, a.quiet);
    o.exec.progress = progress.callback();
    FilterResult r = unwrap(filterProbeMeasured(src, in.layout, to, n, o, a.report), kExitFailure, a.in);
    progress.finish();
    if (r.report) checkMaxError(a, {&*r.report});

    OutputProbe out = filterOutput(a, o, in, to, format, exposure);
    out.metadata["ibl:filterParameter"] = row.parameter ? filterParameterText(o) : "none";
    out.toConvention = toConv;
    writeOutputProbe(toConv ? toOutputConvention(r.image, to, *toConv, a.out, a.quiet) : r.image, out);
    if (r.report) std::printf("%s\n", r.report->toJson().c_str());
    return kExitOk;
}

}  // namespace

Action setupFilter(CLI::App& sub) {
    auto a = std::make_shared<FilterArgs>();
    sub.add_option("IN", a->in, "input probe (a pattern with %s for --from faces)")->required();
    sub.add_option("OUT", a->out, "output probe")->required();
    sub.add_option("--kernel", a->kernel, filterKernelNameList())->required()->type_name("KERNEL");
    sub.add_option("--exponent", a->exponent, "phong exponent e > 0 (default 64)")->type_name("E");
    sub.add_option("--sharpness", a->sharpness, "gauss (vMF) sharpness k > 0 (default 100; chrome: the blotch blur, "
                   "default 8)")->type_name("K");
    sub.add_option("--threshold", a->threshold,
                   "chrome: a texel is a light when its luminance is >= T times the mean (default 8)")
        ->type_name("T");
    sub.add_option("--sky", a->sky, "chrome: horizon gradient colour above (default 0: no gradient)")
        ->type_name("R,G,B");
    sub.add_option("--ground", a->ground, "chrome: horizon gradient colour below (default 0)")->type_name("R,G,B");
    sub.add_option("--horizon-width", a->horizonWidth,
                   "chrome: half-width of the gradient band around the horizon, degrees (default 15)")
        ->type_name("DEG");
    sub.add_option("--roughness", a->roughness, "ggx perceptual roughness in (0, 1] (default 0.3)")->type_name("R");
    sub.add_option("--to", a->to, "output layout (default vstrip; .ktx, .ktx2 and .dds outputs are cube maps in the container's own face order): " + layoutNameList())->type_name("LAYOUT");
    sub.add_option("--from", a->from, "input layout (default: from the file's attributes, else its aspect ratio)")
        ->type_name("LAYOUT");
    sub.add_option("--size", a->size, "output size parameter (cube face edge, or width)")->type_name("N");
    sub.add_option("--method", a->method, "fast (default; pyramid level and support cone) or reference (exhaustive)")
        ->type_name("METHOD");
    sub.add_flag("--report", a->report, "print a JSON line: error against the reference (every texel up to 64^2 faces; larger maps: random, stratified and the hardest texels): rms, max and where, max per channel relative to luminance, time");
    sub.add_option("--max-error", a->maxError,
                   "with --report: fail (exit 1, nothing written) when the rms relative error is above E")
        ->type_name("E");
    sub.add_option("--exposure", a->exposure, "exposure in stops for PNG output")->type_name("EV");
    sub.add_option("--format", a->format, "output format: " + enumNameList(kFileFormatNames, ", ", " or ") + " (default: from the extension)")
        ->type_name("FORMAT");
    addPixelFormatOption(sub, a->pixelFormat);
    sub.add_option("--mips", a->mips,
                   "mip chain of M levels, level k of size N >> k (OUT with %d: a file per level; else a "
                   "multi-part EXR, or with --tiled a tiled MIP-mapped EXR); --report prints a line per level")
        ->type_name("M");
    sub.add_option("--mip-mapping", a->mipMapping,
                   "roughness per level: linear (k / (M-1), default), filament (cmgen: k / (M-1) = p (2 - p)) or unity "
                   "(k / (M-1) = p (1.7 - 0.7 p))")
        ->type_name("MAPPING");
    addToConventionOption(sub, a->toConvention);
    addTiledOption(sub, a->tiled);
    addSunOptions(sub, a->sunTo, a->sunFrom);
    addBadPixelsOption(sub, a->badPixels);
    addPartOption(sub, a->part);
    sub.add_flag("--quiet,-q", a->quiet, "no progress line and no notes");
    return [a] { return runFilter(*a); };
}

}  // namespace ibl::cli
