// The file codecs behind io.cpp (ibl::io), and the interface of the
// OpenImageIO plugin.
//
// io.cpp owns everything that is not a file format: the checks before a
// read, the memory budget, colour (OpenColorIO), temporary files, renames,
// signals. A codec turns a file into pixels and pixels into bytes:
//   * exr_codec.cpp: OpenEXR through its own API, linked into ibl::io
//     (exr_mips.cpp: the levels a tiled MIP-mapped EXR adds below a chain);
//   * gpu_codec.cpp, gpu_read.cpp: KTX 1.1, KTX 2.0 and DDS, written and
//     read by hand from their specifications;
//   * io_oiio/oiio_codec.cpp: every other format through OpenImageIO, built
//     as the plugin libibl_oiio.so and opened on first use (dlopen), so a
//     process that reads and writes only EXR never loads OpenImageIO and
//     its ~260 shared libraries (0.44 s of start-up on the project VM).
// The plugin is built in this tree with the same compiler and headers; its
// interface is C++ (std::string, Result) behind one extern "C" entry point
// with an ABI number checked at load.
#pragma once
#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "ibl/compare.h"
#include "ibl/error.h"
#include "ibl/image.h"
#include "ibl/io.h"
#include "ibl/pixel_format.h"

namespace ibl::detail {

// ---- messages ---------------------------------------------------------------

// Library messages on one line (OpenImageIO's and OpenEXR's may hold
// several), at most 300 characters; "unknown error" for an empty one.
std::string oneLine(std::string s);
// "path: problem", the problem on one line.
Error fileError(const std::string& path, const std::string& problem);
std::string lowerCase(std::string s);

// ---- reading ----------------------------------------------------------------

// Which file channel goes to which Image channel: rgb[0..2] are the file
// channels of R, G, B (the same channel three times for luminance), alpha
// is -1 when there is none.
struct ChannelPlan {
    std::array<int, 3> rgb{-1, -1, -1};
    int alpha = -1;
    bool luminance() const { return rgb[0] == rgb[1] && rgb[1] == rgb[2]; }
};

// The channel plan of a file whose channels are `names` (in file order);
// `alphaHint` is the format's own alpha channel (-1: none known). R, G, B by
// name (case-insensitive; failing that "<layer>.r", first layer wins), else
// Y, else one channel as grey, or two as grey + alpha when the other is the
// alpha. Any other set is an error naming the channels.
Result<ChannelPlan> planChannels(const std::string& path, const std::vector<std::string>& names, int alphaHint);

// Parts listed in LoadedImage::parts (a mip chain has at most 31).
inline constexpr int kMaxListedParts = 1024;
// An error naming the file when `part` is not one of its `count` parts.
Status checkPart(const std::string& path, int part, int count);

// What a header claims, for the checks before any pixel buffer exists
// (io.cpp, checkClaimedSize).
struct ClaimedSize {
    std::string format;       // "openexr", "png", "hdr", "tiff", ...
    std::string compression;  // lower case, without a level ("zip:4" -> "zip"); "" = unknown
    long long width = 0, height = 0;
    double nativeBytes = 0.0;  // decoded bytes of every channel in the file's own types
    int tileWidth = 0, tileHeight = 0;  // 0: scanline file
    int channels = 3;          // float channels of the Image to allocate (3 or 4)
};

// Services of ibl::io the codecs call (the plugin has no copy of io.cpp's
// state: the memory budget and the claimed-size rules live there).
struct CodecHost {
    Status (*checkClaimedSize)(const std::string& path, const ClaimedSize& claim);
};

// What a codec read: the image and its description; `integer` when the
// colour channels are integer data (display-encoded: io.cpp linearises).
struct Decoded {
    LoadedImage loaded;
    bool integer = false;
};

// ---- writing ----------------------------------------------------------------

// A view of rows of an Image (a face of a vstrip is one: its rows are contiguous).
struct ImageView {
    int width = 0, height = 0, channels = 3;
    const float* pixels = nullptr;
    const float* row(int j) const { return pixels + static_cast<std::size_t>(j) * width * channels; }
    std::size_t valueCount() const { return static_cast<std::size_t>(width) * height * channels; }
};

// Raw sums behind WriteReport, so several files (faces) can be combined.
struct WriteStats {
    std::uint64_t halfOverflow = 0;     // values clamped to the format's largest (half, or a GPU texel format)
    std::uint64_t negativeClamped = 0;  // negatives of an unsigned GPU texel format, clamped to 0
    double removedAbs = 0.0, totalAbs = 0.0;
    std::uint64_t ldrClipped = 0;
    bool alphaDropped = false;
    double overflowLimit = 65504.0;  // the largest value of the format written
    void add(const WriteStats& o) {
        halfOverflow += o.halfOverflow;
        negativeClamped += o.negativeClamped;
        removedAbs += o.removedAbs;
        totalAbs += o.totalAbs;
        ldrClipped += o.ldrClipped;
        alphaDropped = alphaDropped || o.alphaDropped;
    }
};

// One image of a file as the codec writes it: a whole file, or one part of
// a multi-part EXR.
struct EncodePart {
    ImageView view;        // float pixels (EXR, HDR)
    int fileChannels = 3;  // channels stored (HDR drops alpha)
    const std::uint8_t* bytes = nullptr;  // PNG: display-encoded values, view.channels per pixel
    const std::uint16_t* words = nullptr; // 16-bit PNG (png16): linear values, view.channels per pixel
    std::vector<std::pair<std::string, std::string>> attributes;  // string attributes, ibl tags included
    const char* envmap = nullptr;  // EXR: "latlong" or "cube" (OpenEXR's envmap attribute)
    std::string name;              // part name (multi-part EXR)
    int fullWidth = 0, fullHeight = 0;  // display window (multi-part EXR: level 0's size)
};

// The bytes a codec writes go through this sink (codec_common.cpp, compiled
// into ibl::io and into the plugin): positioned writes on the
// temporary file's descriptor, every failure recorded (short writes from a
// full disk or a file size limit), whatever the library underneath checks.
class CheckedFd {
public:
    explicit CheckedFd(int fd) : fd_(fd) {}
    // Writes all of buf at offset; false (and the errno kept) on failure.
    bool pwrite(const void* buf, std::size_t size, std::uint64_t offset);
    std::size_t pread(void* buf, std::size_t size, std::uint64_t offset) const;
    std::uint64_t fileSize() const;
    int failure() const { return errno_; }  // the first errno, 0 when every write succeeded
    std::uint64_t bytesReached() const { return end_; }
    int fd() const { return fd_; }

private:
    int fd_;
    int errno_ = 0;
    std::uint64_t end_ = 0;
};

// Rows per write call: about 2 MB of output, a multiple of 32 (the largest
// lossless OpenEXR block, PIZ) so OpenEXR gets several whole blocks to
// compress in parallel. Measured: 32 to 320 rows write at the same speed; a
// whole-image call is slower (a full-size conversion buffer).
inline int chunkRows(int bytesPerRow) { return std::max(32, (2 << 20) / std::max(1, bytesPerRow)) / 32 * 32; }

// ---- the codecs -------------------------------------------------------------

// OpenEXR (exr_codec.cpp). `threads` as ExecOptions::threads.
bool isExrFile(const std::string& path);  // the file starts with OpenEXR's magic number
Result<Decoded> readExr(const std::string& path, const ReadOptions& opt, const CodecHost& host);
Status writeExr(CheckedFd& out, const std::vector<EncodePart>& parts, bool half, int threads, WriteStats& stats);
// One single-part tiled file (kExrTileSize square tiles) with OpenEXR's MIP
// levels (MIPMAP_LEVELS, ROUND_DOWN): levels[k] is level k, every level of
// the pyramid given, each of OpenEXR's size for level 0's (an error
// otherwise); the header (attributes, envmap) is levels[0]'s.
inline constexpr int kExrTileSize = 64;
Status writeExrTiled(CheckedFd& out, const std::vector<EncodePart>& levels, bool half, int threads, WriteStats& stats);

// OpenEXR's ROUND_DOWN MIP pyramid of a width x height level 0 (exr_mips.cpp):
// floor(log2(max(width, height))) + 1 levels, level k max(1, width >> k) x
// max(1, height >> k).
int exrMipLevelCount(int width, int height);
std::pair<int, int> exrMipLevelSize(int width, int height, int level);
// The levels after `last` (level `lastLevel` of the pyramid of a width0 x
// height0 level 0, an image of `layout`) down to 1 x 1: each texel the
// exact-solid-angle-weighted average of the texels of the level above it
// covers, the weights carried down (exr_mips.cpp has the derivation).
std::vector<Image> exrMipTail(const Image& last, Layout layout, int lastLevel, int width0, int height0);

// GPU containers (gpu_codec.cpp): one cube map with its mip chain, levels[k]
// a vstrip of face size N >> k, in `format`; or, when !cube, one 2D texture
// of one level (levels[0], rows in memory order); `keyValues` are written as
// KTX key/value data (KTXwriter and KTXorientation added; DDS has none).
Status writeGpuContainer(CheckedFd& out, FileFormat container, PixelFormat format, const std::vector<ImageView>& levels,
                         std::vector<std::pair<std::string, std::string>> keyValues, WriteStats& stats, bool cube = true);

// Reading them (gpu_read.cpp): the file starts with the KTX 1.1 or KTX 2.0
// identifier or "DDS "; ReadOptions::part is the mip level, decoded into a
// vstrip (cube maps) or the 2D image, with LoadedImage::gpuTexture.
bool isGpuContainerFile(const std::string& path);
Result<Decoded> readGpuContainer(const std::string& path, const ReadOptions& opt, const CodecHost& host);

// The OpenImageIO plugin's entry point returns this table.
inline constexpr int kOiioCodecAbi = 2;
struct OiioCodec {
    int abi = kOiioCodecAbi;
    Result<Decoded> (*read)(const std::string& path, const ReadOptions& opt, const CodecHost& host);
    // format: "png" (8-bit `bytes`, or 16-bit linear `words` when set) or "hdr"; one part.
    Status (*write)(CheckedFd& out, const std::string& format, const EncodePart& part, const std::string& displayColorspace,
                    int threads);
    // Draws labels (black) into a linear RGB image; a missing font draws nothing.
    void (*drawLabels)(Image& img, const std::vector<TextLabel>& labels);
};

// The plugin, opened on first use: an error naming the file tried when it
// cannot be loaded.
Result<const OiioCodec*> oiioCodec();

}  // namespace ibl::detail

extern "C" const ibl::detail::OiioCodec* ibl_oiio_codec();
