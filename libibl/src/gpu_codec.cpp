// GPU containers (codec.h): a cube map and its mip chain in one KTX 1.1,
// KTX 2.0 or DDS (DX10) file, written by hand from the specifications (no
// Debian package writes KTX):
//   * KTX 1.1 (Khronos, "KTX File Format Specification" 1.1): identifier,
//     endianness 0x04030201, GL type / format / internal format, 6 faces;
//     per level imageSize (the bytes of one face of a non-array cube map),
//     then the six faces, each padded to 4 bytes (cubePadding), then the
//     level padded to 4 (mipPadding). Every texel of ours is 4, 8 or 16
//     bytes, so rows need no GL_UNPACK_ALIGNMENT padding.
//   * KTX 2.0 (Khronos, "KTX 2.0 Specification"): identifier, vkFormat,
//     typeSize, faceCount 6, the level index (level 0 first), a Data Format
//     Descriptor with one basic block (Khronos Data Format Specification
//     1.3: RGBSDA, BT709 primaries, linear transfer, one sample per channel
//     with its bit offset and length, FLOAT / SIGNED / EXPONENT qualifiers,
//     sampleLower / sampleUpper), key/value data sorted by key (each entry
//     padded to 4), no supercompression, no supercompression global data;
//     level data placed smallest level first (the spec's order), each level
//     at a multiple of lcm(texel size, 4).
//   * DDS: "DDS " magic, DDS_HEADER with the cube-map caps (all six faces),
//     the DX10 header (DXGI format, TEXTURE2D, TEXTURECUBE flag, one cube);
//     data face-major: each face with its whole mip chain.
// A 2D texture (a data table written without a layout) is the same file
// with one face and one level: rows in memory order, the first row at t = 0.
// Faces are in the GL / Vulkan / D3D order and orientation: slot s holds
// our face cubeFaceOfGlSlot(s) as it is (layout.h), the mapping the GL
// front end's cube upload is tested with.
// Every integer is little-endian. The file is written face by face at
// offsets computed up front (one face buffer at a time), through CheckedFd.
#include <algorithm>
#include <cstring>
#include <numeric>

#include "codec.h"
#include "ibl/layout.h"

#ifndef IBL_VERSION
#define IBL_VERSION "unknown"
#endif

namespace ibl::detail {
namespace {

class Bytes {
public:
    void u8(std::uint32_t v) { b_.push_back(static_cast<std::uint8_t>(v)); }
    void u32(std::uint32_t v) {
        for (int k = 0; k < 4; ++k) u8(v >> (8 * k));
    }
    void u64(std::uint64_t v) {
        u32(static_cast<std::uint32_t>(v));
        u32(static_cast<std::uint32_t>(v >> 32));
    }
    void raw(const void* p, std::size_t n) {
        const auto* c = static_cast<const std::uint8_t*>(p);
        b_.insert(b_.end(), c, c + n);
    }
    void padTo(std::size_t multiple) {
        while (b_.size() % multiple) u8(0);
    }
    std::size_t size() const { return b_.size(); }
    const std::uint8_t* data() const { return b_.data(); }
    void set32(std::size_t at, std::uint32_t v) {
        for (int k = 0; k < 4; ++k) b_[at + k] = static_cast<std::uint8_t>(v >> (8 * k));
    }
    void set64(std::size_t at, std::uint64_t v) {
        set32(at, static_cast<std::uint32_t>(v));
        set32(at + 4, static_cast<std::uint32_t>(v >> 32));
    }

private:
    std::vector<std::uint8_t> b_;
};

// The texture's shape: a cube map (6 faces, each level a vstrip) or one 2D image.
struct Shape {
    int faces = 6;
    bool cube() const { return faces == 6; }
    int height(const ImageView& level) const { return cube() ? level.width : level.height; }
};

std::uint64_t faceBytes(const ImageView& level, const PixelFormatRow& row, Shape shape) {
    return std::uint64_t(level.width) * shape.height(level) * row.bytesPerTexel;
}

// Encodes GL slot `slot` of a vstrip level (or the whole 2D image) and writes it at `offset`.
void writeFace(CheckedFd& out, const ImageView& level, int slot, const PixelFormatRow& row, Shape shape,
               std::uint64_t offset, std::vector<std::uint8_t>& buffer, PackStats& stats) {
    const int n = level.width;
    buffer.resize(faceBytes(level, row, shape));
    const float* first = shape.cube() ? level.row(cubeFaceOfGlSlot(slot) * n) : level.row(0);
    packPixels(row.format, first, level.channels, std::size_t(n) * shape.height(level), buffer.data(), stats);
    out.pwrite(buffer.data(), buffer.size(), offset);
}

// ---- KTX 2 ----------------------------------------------------------------------

constexpr std::uint8_t kKtx2Identifier[12] = {0xAB, 'K', 'T', 'X', ' ', '2', '0', 0xBB, '\r', '\n', 0x1A, '\n'};
constexpr std::uint8_t kKtx1Identifier[12] = {0xAB, 'K', 'T', 'X', ' ', '1', '1', 0xBB, '\r', '\n', 0x1A, '\n'};

// Khronos Data Format Specification 1.3 constants.
constexpr std::uint32_t kDfModelRgbsda = 1, kDfPrimariesBt709 = 1, kDfTransferLinear = 1;
constexpr std::uint32_t kDfChannelR = 0, kDfChannelG = 1, kDfChannelB = 2, kDfChannelA = 15;
constexpr std::uint32_t kDfQualifierExponent = 0x20, kDfQualifierSigned = 0x40, kDfQualifierFloat = 0x80;
constexpr std::uint32_t kFloatOne = 0x3F800000u, kFloatMinusOne = 0xBF800000u;

struct DfSample {
    std::uint32_t bitOffset, bitLength, channel, qualifiers, lower, upper;
};

// The samples of a format's basic descriptor block, in bit order.
std::vector<DfSample> dfSamples(PixelFormat f) {
    const std::uint32_t sf = kDfQualifierFloat | kDfQualifierSigned;
    switch (f) {
        case PixelFormat::rgba16f:
            return {{0, 16, kDfChannelR, sf, kFloatMinusOne, kFloatOne}, {16, 16, kDfChannelG, sf, kFloatMinusOne, kFloatOne},
                    {32, 16, kDfChannelB, sf, kFloatMinusOne, kFloatOne}, {48, 16, kDfChannelA, sf, kFloatMinusOne, kFloatOne}};
        case PixelFormat::rgba32f:
            return {{0, 32, kDfChannelR, sf, kFloatMinusOne, kFloatOne}, {32, 32, kDfChannelG, sf, kFloatMinusOne, kFloatOne},
                    {64, 32, kDfChannelB, sf, kFloatMinusOne, kFloatOne}, {96, 32, kDfChannelA, sf, kFloatMinusOne, kFloatOne}};
        case PixelFormat::r11g11b10f:
            return {{0, 11, kDfChannelR, kDfQualifierFloat, 0, kFloatOne},
                    {11, 11, kDfChannelG, kDfQualifierFloat, 0, kFloatOne},
                    {22, 10, kDfChannelB, kDfQualifierFloat, 0, kFloatOne}};
        case PixelFormat::rgb9e5:
            // The Data Format Specification's shared-exponent form (as
            // Khronos' dfdutils writes it for this VkFormat): each channel is
            // a 9-bit mantissa sample (sampleUpper 8448) followed by an
            // EXPONENT sample of the shared bits 27-31 (bias 15 as
            // sampleLower, 31 as sampleUpper).
            return {{0, 9, kDfChannelR, 0, 0, 8448},  {27, 5, kDfChannelR, kDfQualifierExponent, 15, 31},
                    {9, 9, kDfChannelG, 0, 0, 8448},  {27, 5, kDfChannelG, kDfQualifierExponent, 15, 31},
                    {18, 9, kDfChannelB, 0, 0, 8448}, {27, 5, kDfChannelB, kDfQualifierExponent, 15, 31}};
        case PixelFormat::rgbm:
        case PixelFormat::rgbd:
            return {{0, 8, kDfChannelR, 0, 0, 255}, {8, 8, kDfChannelG, 0, 0, 255}, {16, 8, kDfChannelB, 0, 0, 255},
                    {24, 8, kDfChannelA, 0, 0, 255}};
    }
    return {};
}

void appendDfd(Bytes& b, const PixelFormatRow& row) {
    const std::vector<DfSample> samples = dfSamples(row.format);
    const std::uint32_t blockSize = 24 + 16 * static_cast<std::uint32_t>(samples.size());
    b.u32(4 + blockSize);               // dfdTotalSize
    b.u32(0);                           // vendorId 0 (Khronos), descriptorType 0 (basic)
    b.u32(2 | (blockSize << 16));       // versionNumber 2 (1.3), descriptorBlockSize
    b.u32(kDfModelRgbsda | (kDfPrimariesBt709 << 8) | (kDfTransferLinear << 16));  // flags 0: straight alpha
    b.u32(0);                           // texelBlockDimension 1 x 1 x 1 x 1 (stored minus one)
    b.u32(static_cast<std::uint32_t>(row.bytesPerTexel));  // bytesPlane0
    b.u32(0);                           // bytesPlane4..7
    for (const DfSample& s : samples) {
        b.u32(s.bitOffset | ((s.bitLength - 1) << 16) | ((s.channel | s.qualifiers) << 24));
        b.u32(0);  // samplePosition 0, 0, 0, 0
        b.u32(s.lower);
        b.u32(s.upper);
    }
}

// Key/value entries of KTX 1 and KTX 2 (the same form): length, key, NUL,
// value, NUL, padding to 4. Keys sorted by their bytes (KTX 2 requires it).
void appendKeyValues(Bytes& b, std::vector<std::pair<std::string, std::string>> kv) {
    std::sort(kv.begin(), kv.end());
    for (const auto& [key, value] : kv) {
        b.u32(static_cast<std::uint32_t>(key.size() + 1 + value.size() + 1));
        b.raw(key.c_str(), key.size() + 1);
        b.raw(value.c_str(), value.size() + 1);
        b.padTo(4);
    }
}

Status writeKtx2(CheckedFd& out, const std::vector<ImageView>& levels, const PixelFormatRow& row, Shape shape,
                 const std::vector<std::pair<std::string, std::string>>& kv, PackStats& stats) {
    const std::uint32_t levelCount = static_cast<std::uint32_t>(levels.size());
    Bytes b;
    b.raw(kKtx2Identifier, sizeof kKtx2Identifier);
    b.u32(row.vkFormat);
    b.u32(row.typeSize);
    b.u32(static_cast<std::uint32_t>(levels[0].width));             // pixelWidth
    b.u32(static_cast<std::uint32_t>(shape.height(levels[0])));     // pixelHeight
    b.u32(0);                                                       // pixelDepth
    b.u32(0);                                                       // layerCount (not an array)
    b.u32(static_cast<std::uint32_t>(shape.faces));                 // faceCount
    b.u32(levelCount);
    b.u32(0);  // supercompressionScheme: none
    const std::size_t index = b.size();
    for (int k = 0; k < 4; ++k) b.u32(0);  // dfd offset / length, kvd offset / length (set below)
    b.u64(0);                              // sgdByteOffset: no global data
    b.u64(0);                              // sgdByteLength
    const std::size_t levelIndex = b.size();
    for (std::uint32_t k = 0; k < levelCount; ++k) b.u64(0), b.u64(0), b.u64(0);
    const std::size_t dfd = b.size();
    appendDfd(b, row);
    const std::size_t kvd = b.size();
    appendKeyValues(b, kv);
    const std::size_t kvdEnd = b.size();
    b.set32(index, static_cast<std::uint32_t>(dfd));
    b.set32(index + 4, static_cast<std::uint32_t>(kvd - dfd));
    b.set32(index + 8, kvdEnd > kvd ? static_cast<std::uint32_t>(kvd) : 0);
    b.set32(index + 12, static_cast<std::uint32_t>(kvdEnd - kvd));
    // Levels: smallest first in the file, each at a multiple of lcm(texel size, 4).
    const std::uint64_t align = std::lcm<std::uint64_t>(static_cast<std::uint64_t>(row.bytesPerTexel), 4);
    std::uint64_t at = b.size();
    std::vector<std::uint64_t> offsets(levelCount);
    for (std::uint32_t k = levelCount; k-- > 0;) {
        at = (at + align - 1) / align * align;
        offsets[k] = at;
        const std::uint64_t length = shape.faces * faceBytes(levels[k], row, shape);
        b.set64(levelIndex + 24 * k, at);
        b.set64(levelIndex + 24 * k + 8, length);
        b.set64(levelIndex + 24 * k + 16, length);  // uncompressedByteLength: no supercompression
        at += length;
    }
    out.pwrite(b.data(), b.size(), 0);
    std::vector<std::uint8_t> buffer;
    for (std::uint32_t k = 0; k < levelCount; ++k)
        for (int slot = 0; slot < shape.faces; ++slot)
            writeFace(out, levels[k], slot, row, shape, offsets[k] + slot * faceBytes(levels[k], row, shape), buffer,
                      stats);
    return okStatus();
}

// ---- KTX 1 ----------------------------------------------------------------------

Status writeKtx1(CheckedFd& out, const std::vector<ImageView>& levels, const PixelFormatRow& row, Shape shape,
                 const std::vector<std::pair<std::string, std::string>>& kv, PackStats& stats) {
    Bytes kvd;
    appendKeyValues(kvd, kv);
    Bytes b;
    b.raw(kKtx1Identifier, sizeof kKtx1Identifier);
    b.u32(0x04030201);  // endianness
    b.u32(row.glType);
    b.u32(row.glTypeSize);
    b.u32(row.glFormat);
    b.u32(row.glInternalFormat);
    b.u32(row.glFormat);  // glBaseInternalFormat
    b.u32(static_cast<std::uint32_t>(levels[0].width));
    b.u32(static_cast<std::uint32_t>(shape.height(levels[0])));
    b.u32(0);  // pixelDepth
    b.u32(0);  // numberOfArrayElements
    b.u32(static_cast<std::uint32_t>(shape.faces));  // numberOfFaces
    b.u32(static_cast<std::uint32_t>(levels.size()));
    b.u32(static_cast<std::uint32_t>(kvd.size()));
    b.raw(kvd.data(), kvd.size());
    out.pwrite(b.data(), b.size(), 0);
    std::uint64_t at = b.size();
    std::vector<std::uint8_t> buffer;
    for (const ImageView& level : levels) {
        const std::uint64_t face = faceBytes(level, row, shape);  // a multiple of 4: no cube or mip padding
        std::uint8_t imageSize[4];
        for (int k = 0; k < 4; ++k) imageSize[k] = static_cast<std::uint8_t>(face >> (8 * k));
        out.pwrite(imageSize, 4, at);
        at += 4;
        for (int slot = 0; slot < shape.faces; ++slot, at += face) writeFace(out, level, slot, row, shape, at, buffer, stats);
    }
    return okStatus();
}

// ---- DDS ------------------------------------------------------------------------

Status writeDds(CheckedFd& out, const std::vector<ImageView>& levels, const PixelFormatRow& row, Shape shape,
                PackStats& stats) {
    constexpr std::uint32_t kCaps = 0x1, kHeight = 0x2, kWidth = 0x4, kPitch = 0x8, kPixelFormat = 0x1000,
                            kMipMapCount = 0x20000;
    constexpr std::uint32_t kFourCc = 0x4, kCapsComplex = 0x8, kCapsTexture = 0x1000, kCapsMipmap = 0x400000;
    constexpr std::uint32_t kCubeAllFaces = 0x200 | 0x400 | 0x800 | 0x1000 | 0x2000 | 0x4000 | 0x8000;
    const bool mips = levels.size() > 1;
    const std::uint32_t n = static_cast<std::uint32_t>(levels[0].width);
    Bytes b;
    b.raw("DDS ", 4);
    b.u32(124);  // dwSize
    b.u32(kCaps | kHeight | kWidth | kPitch | kPixelFormat | (mips ? kMipMapCount : 0));
    b.u32(static_cast<std::uint32_t>(shape.height(levels[0])));  // dwHeight
    b.u32(n);                                                     // dwWidth
    b.u32(n * static_cast<std::uint32_t>(row.bytesPerTexel));     // dwPitchOrLinearSize: row pitch
    b.u32(0);                                                     // dwDepth
    b.u32(static_cast<std::uint32_t>(levels.size()));             // dwMipMapCount
    for (int k = 0; k < 11; ++k) b.u32(0);                        // dwReserved1
    b.u32(32);                                                    // DDS_PIXELFORMAT.dwSize
    b.u32(kFourCc);
    b.raw("DX10", 4);
    for (int k = 0; k < 5; ++k) b.u32(0);  // bit count and masks
    b.u32(kCapsTexture | (shape.cube() || mips ? kCapsComplex : 0) | (mips ? kCapsMipmap : 0));
    b.u32(shape.cube() ? kCubeAllFaces : 0);  // dwCaps2
    b.u32(0);
    b.u32(0);
    b.u32(0);  // dwReserved2
    // DDS_HEADER_DXT10
    b.u32(row.dxgiFormat);
    b.u32(3);    // D3D10_RESOURCE_DIMENSION_TEXTURE2D
    b.u32(shape.cube() ? 0x4 : 0);  // DDS_RESOURCE_MISC_TEXTURECUBE
    b.u32(1);                       // arraySize: one cube or one image
    b.u32(0);    // miscFlags2: alpha mode unknown
    out.pwrite(b.data(), b.size(), 0);
    std::uint64_t at = b.size();
    std::vector<std::uint8_t> buffer;
    for (int slot = 0; slot < shape.faces; ++slot)
        for (const ImageView& level : levels) {
            writeFace(out, level, slot, row, shape, at, buffer, stats);
            at += faceBytes(level, row, shape);
        }
    return okStatus();
}

}  // namespace

Status writeGpuContainer(CheckedFd& out, FileFormat container, PixelFormat format, const std::vector<ImageView>& levels,
                         std::vector<std::pair<std::string, std::string>> keyValues, WriteStats& stats, bool cube) {
    const PixelFormatRow& row = pixelFormatRow(format);
    const Shape shape{cube ? 6 : 1};
    PackStats pack;
    keyValues.emplace_back("KTXwriter", std::string("ibl ") + IBL_VERSION);
    Status s = okStatus();
    switch (container) {
        case FileFormat::ktx2:
            keyValues.emplace_back("KTXorientation", "rd");
            s = writeKtx2(out, levels, row, shape, keyValues, pack);
            break;
        case FileFormat::ktx:
            keyValues.emplace_back("KTXorientation", "S=r,T=d");
            s = writeKtx1(out, levels, row, shape, keyValues, pack);
            break;
        case FileFormat::dds: s = writeDds(out, levels, row, shape, pack); break;
        case FileFormat::automatic:
        case FileFormat::exr:
        case FileFormat::exrHalf:
        case FileFormat::hdr:
        case FileFormat::png:
        case FileFormat::png16: return makeError("not a GPU container format");
    }
    stats.halfOverflow += pack.overflow;
    stats.negativeClamped += pack.negative;
    stats.removedAbs += pack.removedAbs;
    stats.totalAbs += pack.totalAbs;
    if (!s) return s;
    if (out.failure()) return makeError(std::string("cannot write (") + std::strerror(out.failure()) + ")");
    return okStatus();
}

}  // namespace ibl::detail
