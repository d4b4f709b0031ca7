// `ibl dfg OUT [--size N] [--multiscatter] [--layout gltf|filament]
//  [--format exr|exr-half|png16|ktx|ktx2|dds|header] [--pixel-format rgba16f|rgba32f]`:
// the split-sum DFG table of ibl/dfg.h in the forms engines read (dfg.h,
// "engine forms"; docs/cli.md, "ibl dfg").
#include <cstdio>
#include <memory>
#include <string>

#include "cli_common.h"
#include "ibl/dfg.h"
#include "ibl/text.h"

namespace ibl::cli {
namespace {

struct DfgArgs {
    std::string out, format, layout = "gltf", pixelFormat;
    int size = 128;
    bool multiscatter = false, quiet = false;
};

bool isHeaderName(const std::string& path) {
    for (const char* ext : {".h", ".hpp", ".hh", ".inc", ".c", ".cpp"})
        if (path.size() > std::string_view(ext).size() && path.ends_with(ext)) return true;
    return false;
}

int runDfg(const DfgArgs& a) {
    if (a.size < 2 || a.size > 1024) usageError("--size: " + std::to_string(a.size) + " is outside [2, 1024]");
    if (a.layout != "gltf" && a.layout != "filament")
        usageError("--layout: unknown layout '" + a.layout + "' (expected gltf or filament)");
    const DfgRowOrder order = a.layout == "gltf" ? DfgRowOrder::gltf : DfgRowOrder::filament;
    const DfgChannels channels = a.multiscatter ? DfgChannels::multiscatter : DfgChannels::scaleBias;
    const bool header = a.format == "header" || (a.format.empty() && isHeaderName(a.out));
    FileFormat format = FileFormat::exr;
    if (!header) {
        if (a.out.empty()) usageError("OUT: the output file name is empty");
        // A table is data: .png means the 16-bit linear PNG, never the display-encoded 8-bit one.
        format = a.format.empty() && formatOfExtension(a.out) == FileFormat::png ? FileFormat::png16
                                                                                  : outputFormat(a.out, a.format);
        if (format == FileFormat::png || format == FileFormat::hdr)
            usageError(a.out + ": the DFG table is data in [0, 1]: " + enumName(kFileFormatNames, format) +
                       " would encode it for display; use png16, exr, ktx, ktx2, dds or header");
    } else if (isGpuContainer(formatOfExtension(a.out).value_or(FileFormat::automatic))) {
        usageError(a.out + ": --format header contradicts the extension");
    }
    const PixelFormat pixelFormat = header ? PixelFormat::rgba16f : parsePixelFormatOption(a.pixelFormat, format);
    if (pixelFormat != PixelFormat::rgba16f && pixelFormat != PixelFormat::rgba32f)
        usageError("--pixel-format: the DFG table is written as rgba16f or rgba32f");
    if (header && !a.pixelFormat.empty()) usageError("--pixel-format applies to .ktx, .ktx2 and .dds outputs");
    checkOutputFolder(a.out, Layout::latlong);

    Progress progress("ibl dfg", a.quiet);
    const DfgTable table = unwrap(dfgTable(a.size, ExecOptions{0, progress.callback()}));
    progress.finish();
    if (header) {
        check(writeTextFile(a.out, dfgHeader(table, channels, commandLine())));
        return kExitOk;
    }
    // KTX, KTX 2 and DDS are uploaded row 0 at t = 0: always GL order.
    const bool gpu = isGpuContainer(format);
    const Image img = dfgImage(table, channels, gpu ? DfgRowOrder::gltf : order);
    WriteOptions opt;
    opt.format = format;
    opt.pixelFormat = pixelFormat;
    opt.metadata["ibl:commandLine"] = commandLine();
    opt.metadata["ibl:dfg"] = "split-sum GGX, height-correlated Smith, Schlick (docs/dfg.md)";
    opt.metadata["ibl:dfgChannels"] = a.multiscatter ? "R = B, G = A + B, B = 0 (Filament multiscatter)"
                                                     : "R = A, G = B, B = 0 (specular albedo F0 A + B)";
    const bool flipped = !gpu && order == DfgRowOrder::filament;
    opt.metadata["ibl:dfgAxes"] = std::string("x: NoV = (i + 0.5) / N; y: perceptual roughness p = (j + 0.5) / N, ") +
                                  (flipped ? "the top row is j = N - 1 (Filament's image)" : "the first row is j = 0");
    opt.metadata["ibl:dfgSize"] = std::to_string(a.size);
    const WriteReport r = unwrap(writeImage(a.out, img, opt));
    if (r.ldrClipped > 0) warn(a.out + ": " + std::to_string(r.ldrClipped) + " values outside [0, 1] were clamped");
    if (r.halfOverflow > 0) warn(a.out + ": " + std::to_string(r.halfOverflow) + " values overflowed");
    return kExitOk;
}

}  // namespace

Action setupDfg(CLI::App& sub) {
    auto a = std::make_shared<DfgArgs>();
    sub.add_option("OUT", a->out, "output: .exr, .png (16-bit linear), .ktx, .ktx2, .dds, or a C/C++ header (.h, .hpp, .inc)")
        ->required();
    sub.add_option("--size", a->size, "table size N x N (2-1024; default 128)")->type_name("N");
    sub.add_flag("--multiscatter", a->multiscatter,
                 "Filament's multiscatter form: R = B, G = A + B (default R = A, G = B: F0 A + B)");
    sub.add_option("--layout", a->layout,
                   "row order of image files: gltf (default: the first row is roughness 0, the glTF Sample Viewer's "
                   "lut_ggx.png) or filament (flipped: cmgen's image); KTX, DDS and headers are always in GL order")
        ->type_name("L");
    sub.add_option("--format", a->format, "exr, exr-half, png16, ktx, ktx2, dds or header (default: from OUT's extension)")
        ->type_name("F");
    sub.add_option("--pixel-format", a->pixelFormat, "texels of a .ktx, .ktx2 or .dds output: rgba16f (default) or rgba32f")
        ->type_name("FORMAT");
    sub.add_flag("--quiet,-q", a->quiet, "no progress line");
    return [a] { return runDfg(*a); };
}

}  // namespace ibl::cli
