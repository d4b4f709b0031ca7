// Reading and writing probes for the subcommands: layout detection, the
// bad-pixel policy and the warnings of a write, all with file names.
#pragma once
#include <optional>
#include <string>

#include <CLI/CLI.hpp>

#include "ibl/image.h"
#include "ibl/io.h"
#include "ibl/layout.h"
#include "ibl/orient.h"
#include "ibl/stats.h"

namespace ibl::cli {

struct InputProbe {
    std::string path;
    LoadedImage loaded;
    Layout layout = Layout::latlong;
    std::string layoutSource;  // how the layout was decided, e.g. "aspect ratio 2:1"
};

// Decides the layout of a loaded image: --from, then the file's ibl:layout or
// EXR envmap attribute, then the aspect ratio. Errors name the file.
Layout detectLayout(const std::string& path, const LoadedImage& img, std::optional<Layout> from,
                    std::string& how);

// Reads one image file (no layout), the libraries' stderr lines captured
// into warnings as for probes; errors are input errors naming the file.
LoadedImage readImageFile(const std::string& path);

// Reads IN (a %s pattern for `faces`) and decides its layout.
InputProbe readInputProbe(const std::string& path, std::optional<Layout> from, const ReadOptions& opt);

// Applies the bad-pixel policy: refuses NaN/Inf for `error` with a message
// naming the file, and warns with counts about what was replaced (and, unless
// quiet, about negative values kept).
void applyBadPixelPolicy(InputProbe& in, BadPixelPolicy policy, bool quiet);

// The one bad-input option of every subcommand that computes from a probe
// (convert, filter, sh, integrate, bench integrate, bench render, render;
// README "Bad input"): --bad-pixels
// error (default) | black | abs | box3, the same help and messages
// everywhere. `info` reports bad pixels instead.
void addBadPixelsOption(CLI::App& sub, std::string& policy);
// A usage error (exit 2) for an unknown policy.
BadPixelPolicy parseBadPixelsOption(const std::string& text);
// readInputProbe, then applyBadPixelPolicy. A file written for another
// tool (ibl:toConvention, by --to-convention) and read otherwise than with
// that preset (readAs: the --convention given, nullptr for ours) gets a
// warning saying how to read it back.
InputProbe readCheckedProbe(const std::string& path, std::optional<Layout> from, const ReadOptions& opt,
                            BadPixelPolicy policy, bool quiet, const Convention* readAs = nullptr);

// --convention NAME (an input's tool) and --to-convention NAME (the output
// laid out for a tool: faces in its order, orientation and naming,
// panoramas with its centre and up axis; docs/conventions.md): the same
// help, listing every preset, on every subcommand that has them.
void addConventionOption(CLI::App& sub, std::string& name);
void addToConventionOption(CLI::App& sub, std::string& name);
// The --to-convention preset checked against the output (nullopt when not
// given). Usage errors: an unknown name, a cube-only preset (gl-cube,
// dx-cube) on another layout, a GPU container output (.ktx, .ktx2, .dds:
// always in the container's own GL/Vulkan face order).
std::optional<Convention> parseToConventionOption(const std::string& name, Layout to, FileFormat format);
// img, in our convention, laid out for c (ibl::toConvention); a note (unless
// quiet) when that is a resampling rather than a copy.
Image toOutputConvention(const Image& img, Layout layout, const Convention& c, const std::string& outPath, bool quiet);

// --sun-to DIR [--sun-from DIR] (convert, filter): rotate the environment
// so that its brightest region (ProbeInfo::brightestDirection, what `ibl
// info` reports), or --sun-from, lands at DIR, by the rotation of smallest
// angle (rotationBetween). Directions as parseDirection reads them.
struct SunMove {
    std::optional<dvec3> to, from;
};
void addSunOptions(CLI::App& sub, std::string& sunTo, std::string& sunFrom);
// Usage errors: a bad direction, --sun-from without --sun-to.
SunMove parseSunOptions(const std::string& sunTo, const std::string& sunFrom);
// The rotation, applied after worldFromFile (the input's convention, mirror
// and rotation: the brightest region is found in the file and mapped by
// it); the identity without --sun-to. A note on stderr unless quiet.
dmat3 sunRotation(const SunMove& sun, const InputProbe& in, const dmat3& worldFromFile, bool quiet);
// ibl:sunTo and ibl:sunFrom, as given.
void addSunMetadata(const std::string& sunTo, const std::string& sunFrom, Metadata& md);

struct OutputProbe {
    std::string path;
    Layout layout = Layout::latlong;
    FileFormat format = FileFormat::exr;
    PixelFormat pixelFormat = PixelFormat::rgba16f;  // texels of a GPU container (.ktx, .ktx2, .dds)
    double exposure = 0.0;
    std::string colorspace = "sRGB";
    Metadata metadata;
    // The image is laid out for this convention (--to-convention): recorded
    // as ibl:toConvention, and no OpenEXR envmap attribute unless the
    // preset is ours (openexr, mitsuba).
    std::optional<Convention> toConvention;
    bool exrTiled = false;  // --tiled: one tiled MIP-mapped EXR (WriteOptions::exrTiled)
    bool quiet = false;
};

// The CLI's one output path: writes through writeProbe (temp + rename) and
// warns about half overflow and LDR clipping with numbers.
void writeOutputProbe(const Image& img, const OutputProbe& out);
// The same for a mip chain (writeProbeMips: one multi-part EXR, or a file
// per level for a name with %d), level k getting out.metadata and
// levelMetadata[k].
void writeOutputProbeMips(const std::vector<Image>& levels, const OutputProbe& out,
                          const std::vector<Metadata>& levelMetadata);

}  // namespace ibl::cli
