// Reading and writing probes for the subcommands (see cli_probe.h).
#include "cli_probe.h"

#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "cli_common.h"
#include "ibl/convert.h"

namespace ibl::cli {

namespace {
std::string sizeText(int w, int h) { return std::to_string(w) + "x" + std::to_string(h); }

// The layout a file attribute names, checked against the image size.
Layout attributeLayout(const std::string& path, const Image& img, Layout l, const char* attribute) {
    Status fits = checkLayoutSize(l, img.width, img.height);
    if (!fits)
        inputError(path + ": the " + attribute + " says " + layoutName(l) + ", but " + fits.error().message +
                   "; give --from LAYOUT");
    return l;
}

// The layout implied by the aspect ratio; square and other ratios are errors.
Layout aspectLayout(const std::string& path, int w, int h, std::string& how) {
    struct Ratio {
        int w, h;
        Layout layout;
    };
    static const Ratio kRatios[] = {{2, 1, Layout::latlong}, {1, 6, Layout::vstrip}, {6, 1, Layout::hstrip},
                                    {4, 3, Layout::hcross},  {3, 4, Layout::vcross}};
    for (const Ratio& r : kRatios)
        if (static_cast<long long>(w) * r.h == static_cast<long long>(h) * r.w) {
            how = "aspect ratio " + std::to_string(r.w) + ":" + std::to_string(r.h);
            return r.layout;
        }
    if (w == h)
        inputError(path + ": a square " + sizeText(w, h) +
                   " image may be sphere, angular or octahedral (nothing in the file says which); "
                   "give --from LAYOUT");
    inputError(path + ": cannot tell the layout of a " + sizeText(w, h) + " image; give --from LAYOUT");
}

std::string countText(std::uint64_t n, const char* what) { return std::to_string(n) + " " + what; }

// libpng prints its own lines on stderr ("libpng error: IDAT: CRC error")
// besides the error OpenImageIO returns, which says the same. A read runs
// with stderr (fd 2) in a memory file: on failure the captured lines are
// dropped, so the error stays one line; after a successful read each line
// is repeated as a warning naming the file. Nothing else writes to stderr
// during a read (the progress line starts after it).
class StderrCapture {
public:
    StderrCapture() {
        std::fflush(stderr);
        file_ = ::memfd_create("ibl-stderr", MFD_CLOEXEC);
        if (file_ >= 0) saved_ = ::dup(2);
        if (saved_ >= 0 && ::dup2(file_, 2) < 0) {
            ::close(saved_);
            saved_ = -1;
        }
    }
    ~StderrCapture() { (void)release(); }
    StderrCapture(const StderrCapture&) = delete;
    StderrCapture& operator=(const StderrCapture&) = delete;

    // Restores stderr and returns the captured lines.
    std::vector<std::string> release() {
        std::vector<std::string> lines;
        if (saved_ >= 0) {
            std::fflush(stderr);
            ::dup2(saved_, 2);
            ::close(saved_);
            saved_ = -1;
            std::string text;
            char buf[4096];
            ssize_t got;
            ::lseek(file_, 0, SEEK_SET);
            while ((got = ::read(file_, buf, sizeof buf)) > 0) text.append(buf, static_cast<std::size_t>(got));
            for (std::size_t b = 0; b < text.size();) {
                std::size_t e = text.find('\n', b);
                if (e == std::string::npos) e = text.size();
                if (e > b) lines.push_back(text.substr(b, e - b));
                b = e + 1;
            }
        }
        if (file_ >= 0) ::close(file_);
        file_ = -1;
        return lines;
    }

private:
    int file_ = -1, saved_ = -1;
};
}  // namespace

Layout detectLayout(const std::string& path, const LoadedImage& img, std::optional<Layout> from,
                    std::string& how) {
    const Image& im = img.image;
    if (from) {
        check(checkLayoutSize(*from, im.width, im.height), kExitFailure, path);
        how = "given with --from";
        return *from;
    }
    if (img.iblLayout == Layout::faces && im.width == im.height)
        inputError(path + ": is one face of a faces probe; give the name pattern with %s (px nx py ny pz nz)");
    if (img.gpuTexture && img.gpuTexture->faces == 6) {
        how = img.gpuTexture->container + " cube map";
        return attributeLayout(path, im, Layout::vstrip, how.c_str());
    }
    if (img.iblLayout) {
        how = "ibl:layout attribute";
        return attributeLayout(path, im, *img.iblLayout, "ibl:layout attribute");
    }
    if (img.envmapLayout) {
        how = "EXR envmap attribute";
        return attributeLayout(path, im, *img.envmapLayout, "EXR envmap attribute");
    }
    return aspectLayout(path, im.width, im.height, how);
}

// A read with the libraries' own stderr lines captured: a failure's lines
// are dropped (the error says it), a success's become warnings naming the file.
template <class Read>
LoadedImage readCaptured(const std::string& path, Read&& read) {
    StderrCapture capture;
    Result<LoadedImage> loaded = read();
    const std::vector<std::string> libraryLines = capture.release();
    LoadedImage img = unwrap(std::move(loaded));
    for (const std::string& line : libraryLines) warn(path + ": " + line);
    return img;
}

LoadedImage readImageFile(const std::string& path) {
    return readCaptured(path, [&] { return readImage(path); });
}

InputProbe readInputProbe(const std::string& path, std::optional<Layout> from, const ReadOptions& opt) {
    if (from == Layout::faces && !hasFacePattern(path))
        usageError(path + ": a faces input needs a name pattern with %s (replaced by px nx py ny pz nz)");
    bool fromPattern = !from && hasFacePattern(path);
    if (fromPattern) from = Layout::faces;
    InputProbe in;
    in.path = path;
    in.loaded = readCaptured(path, [&] { return readProbe(path, from, opt); });
    if (in.loaded.image.empty()) inputError(path + ": the image is empty");
    if (in.loaded.parts.size() > 1 && in.loaded.partsAreMipLevels)
        warn(path + ": read mip level " + std::to_string(in.loaded.part) + " of its " +
             std::to_string(in.loaded.parts.size()) + " levels (--level N reads another, `ibl info` lists them)");
    else if (in.loaded.parts.size() > 1)
        warn(path + ": read part " + std::to_string(in.loaded.part) + " of its " + std::to_string(in.loaded.parts.size()) +
             " parts (a multi-part file such as a mip chain; --part N reads another, `ibl info` lists them)");
    in.layout = detectLayout(path, in.loaded, from, in.layoutSource);
    if (fromPattern) in.layoutSource = "file name pattern with %s";
    return in;
}

void applyBadPixelPolicy(InputProbe& in, BadPixelPolicy policy, bool quiet) {
    PixelScan scan = scanPixels(in.loaded.image);
    if (policy == BadPixelPolicy::error) {
        Status refused = repairPixels(in.loaded.image, policy, scan);
        if (!refused) inputError(in.path + ": " + refused.error().message + "; use --bad-pixels black|abs|box3");
        if (!scan.clean())  // a library that did not refuse: refuse here
            inputError(in.path + ": " + countText(scan.nan, "NaN") + " and " + countText(scan.inf, "Inf") +
                       " values; use --bad-pixels black|abs|box3");
        if (scan.negative > 0 && !quiet)
            warn(in.path + ": " + countText(scan.negative, "negative values") + " (down to " +
                 std::to_string(scan.mostNegative) + ") kept; --bad-pixels black|abs|box3 replaces them");
        return;
    }
    if (scan.clean() && scan.negative == 0) return;
    check(repairPixels(in.loaded.image, policy, scan), kExitFailure, in.path);
    warn(in.path + ": replaced " + countText(scan.nan, "NaN") + ", " + countText(scan.inf, "Inf") + " and " +
         countText(scan.negative, "negative values") + " (--bad-pixels policy)");
}

void addBadPixelsOption(CLI::App& sub, std::string& policy) {
    sub.add_option("--bad-pixels", policy,
                   "NaN/Inf/negative pixels: error (default: refuse NaN/Inf, keep negatives with a warning), "
                   "black (bad values become 0), abs (|x|, NaN 0, Inf the largest finite value) or box3 (mean "
                   "of the good 3x3 neighbours)")
        ->type_name("POLICY");
}

BadPixelPolicy parseBadPixelsOption(const std::string& text) {
    auto policy = parseBadPixelPolicy(text);
    if (!policy) usageError("--bad-pixels: unknown policy '" + text + "' (expected " +
                            enumNameList(kBadPixelPolicyNames, ", ", " or ") + ")");
    return *policy;
}

InputProbe readCheckedProbe(const std::string& path, std::optional<Layout> from, const ReadOptions& opt,
                            BadPixelPolicy policy, bool quiet, const Convention* readAs) {
    InputProbe in = readInputProbe(path, from, opt);
    if (auto it = in.loaded.metadata.find("ibl:toConvention"); it != in.loaded.metadata.end()) {
        const std::string& written = it->second;
        auto c = findConvention(written);
        const bool ours = c && isIdentityConvention(*c);
        if (!ours && (readAs ? readAs->name != written : true))
            warn(path + ": was written for " + written + " (ibl:toConvention) but is read " +
                 (readAs ? "with --convention " + readAs->name : std::string("as ours")) + "; `ibl convert " + path +
                 " OUT --convention " + written + "` gives the probe back");
    }
    applyBadPixelPolicy(in, policy, quiet);
    return in;
}

namespace {
std::string conventionNameList() {
    std::string list;
    for (const Convention& c : conventions()) list += (list.empty() ? "" : ", ") + c.name;
    return list;
}
}  // namespace

void addConventionOption(CLI::App& sub, std::string& name) {
    sub.add_option("--convention", name,
                   "the input's tool convention: " + conventionNameList() +
                       " (gl-cube and dx-cube: cube layouts only; docs/conventions.md)")
        ->type_name("NAME");
}

void addToConventionOption(CLI::App& sub, std::string& name) {
    sub.add_option("--to-convention", name,
                   "write the output for a tool: " + conventionNameList() +
                       " (cube faces in its order and turns, panoramas with its centre and up axis; read back "
                       "with --convention NAME; gl-cube and dx-cube: cube layouts only)")
        ->type_name("NAME");
}

std::optional<Convention> parseToConventionOption(const std::string& name, Layout to, FileFormat format) {
    if (name.empty()) return std::nullopt;
    Convention c = unwrap(findConvention(name), kExitUsage, "--to-convention");
    if (isGpuContainer(format))
        usageError("--to-convention " + c.name + ": a " + enumName(kFileFormatNames, format) +
                   " output is always in the container's own face order (GL/Vulkan); write EXR for another tool's "
                   "layout");
    if (c.cubeOnly && !isCubeLayout(to))
        usageError("--to-convention " + c.name + " applies to cube layouts only, not --to " + layoutName(to));
    return c;
}

Image toOutputConvention(const Image& img, Layout layout, const Convention& c, const std::string& outPath, bool quiet) {
    bool exact = false;
    Image out = unwrap(toConvention(img, layout, c, {}, &exact), kExitFailure, outPath);
    if (!exact && !quiet)
        warn(outPath + ": --to-convention " + c.name + " resampled the " + std::to_string(img.width) + "x" +
             std::to_string(img.height) + " " + layoutName(layout) +
             " (its texels do not map onto texels; a latlong width that is a multiple of 4 is copied exactly)");
    return out;
}

void addSunOptions(CLI::App& sub, std::string& sunTo, std::string& sunFrom) {
    sub.add_option("--sun-to", sunTo,
                   "rotate the environment so that its brightest region (as `ibl info` reports it; on convert after "
                   "--convention, --mirror, --rotate) lands at this direction: x,y,z or azimuth,elevation in "
                   "degrees (the rotation of smallest angle, applied last)")
        ->type_name("DIR");
    sub.add_option("--sun-from", sunFrom,
                   "with --sun-to: move this direction (x,y,z or azimuth,elevation; on convert after --convention, "
                   "--mirror, --rotate) instead of the brightest region")
        ->type_name("DIR");
}

SunMove parseSunOptions(const std::string& sunTo, const std::string& sunFrom) {
    SunMove m;
    if (!sunTo.empty()) m.to = unwrap(parseDirection(sunTo), kExitUsage, "--sun-to");
    if (!sunFrom.empty()) {
        if (!m.to) usageError("--sun-from needs --sun-to (the direction it is moved to)");
        m.from = unwrap(parseDirection(sunFrom), kExitUsage, "--sun-from");
    }
    return m;
}

dmat3 sunRotation(const SunMove& sun, const InputProbe& in, const dmat3& worldFromFile, bool quiet) {
    if (!sun.to) return dmat3(1.0);
    dvec3 from;
    if (sun.from) {
        from = *sun.from;
    } else {
        const ProbeInfo info = analyzeProbe(in.loaded.image, in.layout);
        if (!(info.brightestSolidAngle > 0))
            inputError(in.path + ": has no brightest region to move (no texel holds data); give --sun-from");
        from = glm::normalize(worldFromFile * info.brightestDirection);
    }
    if (!quiet) {
        constexpr double kDeg = 180.0 / 3.14159265358979323846;
        const double deg = std::acos(std::clamp(glm::dot(from, *sun.to), -1.0, 1.0)) * kDeg;
        char buf[200];
        std::snprintf(buf, sizeof buf, "%s (%.4f, %.4f, %.4f) moved to (%.4f, %.4f, %.4f): a rotation of %.2f degrees",
                      sun.from ? "--sun-from" : "brightest region", from.x, from.y, from.z, sun.to->x, sun.to->y,
                      sun.to->z, deg);
        std::fprintf(stderr, "%s: %s\n", commandName().c_str(), buf);
    }
    return rotationBetween(from, *sun.to);
}

void addSunMetadata(const std::string& sunTo, const std::string& sunFrom, Metadata& md) {
    if (!sunTo.empty()) md["ibl:sunTo"] = sunTo;
    if (!sunFrom.empty()) md["ibl:sunFrom"] = sunFrom;
}

namespace {

WriteOptions writeOptionsOf(const OutputProbe& out) {
    WriteOptions w;
    w.format = out.format;
    w.pixelFormat = out.pixelFormat;
    w.exposure = out.exposure;
    w.displayColorspace = out.colorspace;
    w.metadata = out.metadata;
    w.layout = out.layout;
    w.exrTiled = out.exrTiled;
    if (out.toConvention) {
        w.metadata["ibl:toConvention"] = out.toConvention->name;
        w.envmapAttribute = isIdentityConvention(*out.toConvention);
    }
    return w;
}

void warnAboutReport(const WriteReport& report, const OutputProbe& out) {
    char share[64];
    std::snprintf(share, sizeof share, "%.3g%%", 100.0 * report.clippedEnergyFraction);
    const bool container = isGpuContainer(out.format);
    if (report.halfOverflow > 0 && !container)
        warn(out.path + ": " + countText(report.halfOverflow, "values") +
             " above the half maximum 65504 were clamped, removing " + share +
             " of the energy; use --format exr for float");
    if (report.halfOverflow > 0 && container) {
        char limit[32];
        std::snprintf(limit, sizeof limit, "%.9g", report.overflowLimit);
        warn(out.path + ": " + countText(report.halfOverflow, "values") + " above the " +
             enumName(kPixelFormatNames, out.pixelFormat) + " maximum " + limit + " were clamped, removing " + share +
             " of the energy" + (out.pixelFormat == PixelFormat::rgba32f ? "" : "; use --pixel-format rgba32f for float"));
    }
    if (report.negativeClamped > 0)
        warn(out.path + ": " + countText(report.negativeClamped, "negative values") + " were clamped to 0 (" +
             enumName(kPixelFormatNames, out.pixelFormat) + " is unsigned; --pixel-format rgba16f keeps them)");
    if (report.ldrClipped > 0 && !out.quiet)
        warn(out.path + ": " + countText(report.ldrClipped, "values") +
             " outside [0, 1] after display encoding were clipped (use --exposure, or EXR/HDR to keep them)");
}

}  // namespace

void writeOutputProbe(const Image& img, const OutputProbe& out) {
    warnAboutReport(unwrap(writeProbe(out.path, img, out.layout, writeOptionsOf(out))), out);
}

void writeOutputProbeMips(const std::vector<Image>& levels, const OutputProbe& out,
                          const std::vector<Metadata>& levelMetadata) {
    warnAboutReport(unwrap(writeProbeMips(out.path, levels, out.layout, writeOptionsOf(out), levelMetadata)), out);
}

}  // namespace ibl::cli
