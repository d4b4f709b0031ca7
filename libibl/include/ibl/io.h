// Probe image I/O (ibl::io): OpenEXR through its own API, every other
// format through OpenImageIO, colour through OpenColorIO.
//
// OpenImageIO is a plugin (libibl_oiio.so, installed in <libdir>/ibl, or
// named by $IBL_OIIO_PLUGIN) opened the first time a file that is not EXR
// is read or written, or text is drawn: a process that only reads and
// writes EXR never loads it (its ~260 shared libraries cost 0.44 s of
// start-up). Which codec reads a file is decided by its first bytes
// (OpenEXR's magic number; the KTX 1.1, KTX 2.0 identifiers and "DDS "),
// not by its name.
//
// Reading: everything OpenImageIO reads; EXR (scanline, tiled, multi-part,
// tiled MIP-mapped: ReadOptions::part is then the level) and the GPU
// containers ktx, ktx2, dds of the texel formats written (pixel_format.h)
// by our own codecs, without OpenImageIO. Float and half data are taken as
// linear; 8/16-bit integer data are linearised from `colorspace` (default
// "sRGB") through OpenColorIO ($OCIO when set, else a small config built in
// code). RGB is taken by channel name (R, G, B), else Y (luminance,
// replicated); a file with neither is read only when it has one channel
// (grey, replicated) or two whose second is the alpha (grey + alpha); any
// other set (a 2-channel R, G EXR) is refused, naming its channels.
// Alpha is kept as channel 3 and never applied to colour: RGB is radiance
// as stored, unassociated (an 8-bit PNG pixel of RGB 128 and alpha 128
// reads as the sRGB decode of 128, 0.216, with alpha 0.502), for every
// format.
// Size: before any pixel buffer exists, the header's claim is checked
// against the file (the coder's largest compression ratio, and for EXR the
// offset table and chunk headers, 16 bytes a chunk) and the decoded float
// image against the memory budget (memory.h); the buffer is then filled by
// the read itself, never zero-filled first. Before the reader parses an EXR
// or PNG header, each header attribute (EXR) or chunk (PNG) length is
// checked against the bytes the file has after it (the readers allocate at
// the claimed length).
// Writing: EXR (float or half), Radiance HDR, PNG (display-encoded through
// OpenColorIO, with exposure). Outputs go to a temporary name in the target
// folder and are renamed into place: a failed write leaves nothing behind and
// never clobbers an existing file.
//
// Outputs (every write function):
//   * Only regular files are replaced. A folder, device, FIFO or socket at
//     the output path is refused before anything is written.
//   * A symbolic link is followed: the file it points to (which must exist
//     and be a regular file) is replaced atomically, and the link stays. A
//     link to a missing file or to a special file is refused.
//   * The temporary file is ".<name>.tmp.<pid>.<6 random characters>" in the
//     folder of the file replaced. Every byte the writer hands over is
//     checked (a full disk or a file size limit fails the write; a
//     multi-part EXR, which OpenEXR writes by name, is read back), the file
//     is fsync'ed and its size checked before the rename; a failure removes
//     it and leaves the old file untouched.
//   * Stale temporaries: before writing NAME, temporaries of NAME whose
//     process (the <pid> in the name) is not alive, and which no process
//     holds locked (the writer holds an flock on its temporary while it
//     writes; this covers writers on other hosts of a shared folder), are
//     removed. Temporaries without a pid (older versions) are left alone.
//   * Signals: removeWriteTemporaries() removes the temporaries being
//     written; the CLI calls it from its SIGINT/SIGTERM/SIGHUP/SIGXFSZ
//     handler (the library installs no handler).
#pragma once
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "ibl/enum_names.h"
#include "ibl/error.h"
#include "ibl/image.h"
#include "ibl/layout.h"
#include "ibl/pixel_format.h"

namespace ibl {

inline constexpr const char* kConventionsVersion = "ibl-conventions-v1";

struct ReadOptions {
    std::string colorspace = "sRGB";  // for 8/16-bit integer files
    // Multi-part files (EXR parts, OpenImageIO subimages: a mip chain of
    // `ibl filter --mips`): the part to read, 0 first; in a single-part
    // tiled MIP-mapped EXR or a GPU container (ktx, ktx2, dds), the MIP
    // level. A part the file does not have is an error naming how many it has.
    int part = 0;
    int threads = 0;  // decoding threads, as ExecOptions::threads (0 = every core, 1 = serial)
};

// One part of a file (EXR parts, OpenImageIO subimages): name ("" when
// unnamed), size and channel count.
struct ImagePart {
    std::string name;
    int width = 0, height = 0, channels = 0;
};

// The description of a GPU container's texture (ktx, ktx2, dds).
struct GpuTextureInfo {
    std::string container;         // "KTX 1.1", "KTX 2.0", "DDS (DX10)"
    PixelFormat pixelFormat = PixelFormat::rgba16f;
    std::string formatName;        // the container's own name: "VK_FORMAT_R16G16B16A16_SFLOAT", ...
    int width = 0, height = 0;     // level 0's face (cube) or image (2D) size
    int faces = 1;                 // 6: a cube map, 1: a 2D texture
    int levels = 1;
    // key/value data in file order (KTX; DDS has none)
    std::vector<std::pair<std::string, std::string>> keyValues;
};

struct LoadedImage {
    Image image;
    Metadata metadata;                   // string attributes of the file
    std::optional<Layout> envmapLayout;  // from the EXR envmap attribute (latlong / vstrip)
    std::optional<Layout> iblLayout;     // from our own "ibl:layout" attribute
    std::string format;                  // "openexr", "hdr", "png", ...
    int bitsPerChannel = 32;
    bool linearised = false;             // integer data went through OpenColorIO
    std::vector<ImagePart> parts;        // every part of the file, in order (up to 1024); one for most files
    int part = 0;                        // the part read
    // parts are the MIP levels of one image (a tiled MIP-mapped EXR, a GPU
    // container's mip chain), ReadOptions::part the level read
    bool partsAreMipLevels = false;
    std::optional<GpuTextureInfo> gpuTexture;  // what a KTX, KTX 2 or DDS file says about its texture
};

// Reads one image. Errors name the file: "in.exr: not an image file (...)".
Result<LoadedImage> readImage(const std::string& path, const ReadOptions& opt = {});
// Reads a probe whose layout may be `faces`: then `path` is a pattern with
// "%s" replaced by px nx py ny pz nz, and the six faces are stacked into a
// vstrip image.
Result<LoadedImage> readProbe(const std::string& path, std::optional<Layout> layoutHint, const ReadOptions& opt = {});

// ktx, ktx2 and dds are GPU containers: one cube map (written from a vstrip)
// with its whole mip chain in one file, faces in the GL / Vulkan / D3D
// order and orientation (layout.h, cubeFaceOfGlSlot), texels in
// WriteOptions::pixelFormat (pixel_format.h; DDS: rgba16f, rgba32f or
// r11g11b10f). KTX files carry the metadata as key/value data (KTXwriter,
// KTXorientation, and each metadata key; a key whose value differs between
// mip levels is written once per level as "<key>[<level>]"); DDS has none.
// An image written without a layout (writeImage, WriteOptions::layout unset)
// into ktx, ktx2 or dds is one 2D texture of one level instead (a data table
// such as the DFG table: rows in memory order, first row at t = 0).
// png16 is a 16-bit PNG of linear data (no display encoding, no exposure):
// round(65535 x) of x clamped to [0, 1], values outside counted in
// WriteReport::ldrClipped; for data textures, not pictures.
enum class FileFormat { automatic, exr, exrHalf, hdr, png, png16, ktx, ktx2, dds };
// automatic (from the file name's extension) is what no --format gives: not listed.
inline constexpr auto kFileFormatNames = std::to_array<EnumName<FileFormat>>({
    {FileFormat::automatic, "auto", false},
    {FileFormat::automatic, "automatic", false},
    {FileFormat::exr, "exr"},
    {FileFormat::exrHalf, "exr-half"},
    {FileFormat::hdr, "hdr"},
    {FileFormat::png, "png"},
    {FileFormat::png16, "png16"},
    {FileFormat::ktx, "ktx"},
    {FileFormat::ktx2, "ktx2"},
    {FileFormat::dds, "dds"},
});
// The format an output file name's extension names (.exr, .hdr/.rgbe/.pic,
// .png, .ktx, .ktx2, .dds; any case), nullopt for another extension.
std::optional<FileFormat> formatOfExtension(const std::string& path);
bool isGpuContainer(FileFormat f);
std::optional<FileFormat> parseFileFormat(std::string_view name);  // any case

struct WriteOptions {
    FileFormat format = FileFormat::automatic;  // automatic: from the extension (.exr = float); a
                                                // format the extension contradicts is an error
    PixelFormat pixelFormat = PixelFormat::rgba16f;  // texels of ktx, ktx2 and dds (ignored otherwise)
    double exposure = 0.0;                      // stops, for PNG only
    std::string displayColorspace = "sRGB";     // PNG encoding
    Metadata metadata;                          // written as string attributes
    std::optional<Layout> layout;               // sets ibl:layout, envmap, face size
                                                // (faces: the file is one square face of a set)
    bool envmapAttribute = true;  // false: no OpenEXR envmap attribute (a file laid out for
                                  // another tool's convention does not claim OpenEXR's)
    int threads = 0;  // compression threads, as ExecOptions::threads (0 = every core, 1 = serial)
    // EXR only: one single-part tiled file (64 x 64 tiles) with OpenEXR's MIP
    // levels (MIPMAP_LEVELS, ROUND_DOWN: level k is max(1, W >> k) x
    // max(1, H >> k), down to 1 x 1), for renderers that read one file per
    // probe (exrenvmap -m). Layouts latlong and vstrip (OpenEXR's envmap
    // latlong and cube) only. writeImage / writeProbe: level 0 is the image;
    // writeProbeMips: levels 0..M-1 are the chain's, which must have
    // OpenEXR's sizes (an error naming the first level that does not: a face
    // size divisible by 2^(M-1) has them). The levels OpenEXR needs beyond
    // (all when M = 1) are solid-angle averages of the last given level
    // (each texel the exact-solid-angle-weighted mean of the texels it
    // covers, the weights carried down), recorded in ibl:mipTail. Metadata
    // is one header: a key whose value differs between the chain's levels
    // is written per level as "<key>[<k>]" (readImage of level k gives it
    // back as <key>).
    bool exrTiled = false;
};

struct WriteReport {
    std::uint64_t halfOverflow = 0;     // values above 65504 clamped (half EXR), or above the
                                        // largest value of a GPU texel format (overflowLimit)
    double overflowLimit = 65504.0;     // the largest value of the format written
    std::uint64_t negativeClamped = 0;  // negatives clamped to 0 (unsigned GPU texel formats)
    double clippedEnergyFraction = 0.0; // share of the sum of |values| removed by clamping
    std::uint64_t ldrClipped = 0;       // PNG values outside [0, 1] after encoding
    bool alphaDropped = false;          // the format (HDR) cannot store the image's alpha
};

// The file a write to `path` replaces: `path` itself, or for a symbolic
// link the file it points to; an error naming `path` when the output is
// refused (empty name, missing folder, a folder, a special file, a link to
// a missing or special file). Writes check this themselves; callers use it
// to refuse an output before heavy work.
Result<std::string> outputTarget(const std::string& path);
// Checks the %-sequences of an output name: "%s" only when `faces` (face
// names), "%d" only when `levels` (mip level numbers); any other '%'
// ("%%", "%5d", "%05d", "%x", a trailing '%') is an error naming the file.
// Writes of faces and mip chains check their patterns with this.
Status checkOutputPattern(const std::string& path, bool faces, bool levels);
// Removes every temporary file this process is writing (async-signal-safe:
// unlink() only, no allocation or lock), for a fatal-signal handler. The
// write functions keep a fixed table of 256 temporary names (of at most
// PATH_MAX bytes); a temporary beyond it is not removed on a signal, and a
// later write of the same name removes it as stale.
void removeWriteTemporaries() noexcept;

Result<WriteReport> writeImage(const std::string& path, const Image& img, const WriteOptions& opt = {});
// Writes a probe; for `faces`, `path` is a pattern with "%s" and img is a vstrip.
Result<WriteReport> writeProbe(const std::string& path, const Image& img, Layout layout, const WriteOptions& opt = {});
// Writes a mip chain, levels[k] = level k, each an image of `layout`; level k
// gets opt.metadata with levelMetadata[k] (when given) added over it.
//   * `path` with "%d": one file per level, every "%d" replaced by the level
//     number (and "%s" by the face names for `faces`).
//   * otherwise one multi-part EXR, part k = level k (named "level<k>", its
//     own header, so per-level metadata; display window = level 0's);
//     readImage reads part 0. With WriteOptions::exrTiled, one tiled
//     MIP-mapped EXR instead (its levels run down to 1 x 1: those beyond the
//     chain are averages of its last level; see exrTiled).
// Everything is written to temporary names first and renamed at the end, as
// writeProbe: a failure leaves no file behind.
// The file name of level k of a "%d" pattern (every "%d" replaced by k).
std::string mipLevelPath(const std::string& pattern, int level);
Result<WriteReport> writeProbeMips(const std::string& path, const std::vector<Image>& levels, Layout layout,
                                   const WriteOptions& opt = {}, const std::vector<Metadata>& levelMetadata = {});

// Writes `text` (a C header, a JSON file) to `path` like every output
// above: a temporary name, every byte checked, fsync'ed, renamed into place.
Status writeTextFile(const std::string& path, const std::string& text);

// Draws text labels (heatmapImage's legend, compare.h) in black into a
// linear RGB(A) image, with the DejaVu Sans font (fonts-dejavu-core);
// without the font, or without the OpenImageIO plugin, nothing is drawn.
void drawLabels(Image& img, const std::vector<TextLabel>& labels);

}  // namespace ibl
