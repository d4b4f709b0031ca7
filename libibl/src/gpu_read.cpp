// Reading GPU containers (codec.h): KTX 1.1, KTX 2.0 and DDS files of the
// uncompressed texel formats gpu_codec.cpp writes (pixel_format.h), from
// the same specifications, checked against the file before any pixel buffer:
//   * KTX 2.0: identifier; vkFormat, pixelWidth/Height, pixelDepth 0,
//     layerCount 0, faceCount 1 or 6, levelCount (0 = one level),
//     supercompressionScheme 0; the level index (level 0 first), each
//     level's byteLength = faceCount x its face's bytes and inside the file;
//     key/value data (length, key NUL value, padding to 4) inside the file.
//   * KTX 1.1: identifier, endianness 0x04030201 (a byte-swapped file is
//     refused), glType / glFormat / glInternalFormat, numberOfFaces 1 or 6,
//     no array; per level imageSize (one face of a cube), each face padded
//     to 4 bytes. Rows are whole 4-byte words for every format read (4, 8
//     or 16 bytes a texel), so GL_UNPACK_ALIGNMENT adds nothing.
//   * DDS: "DDS ", DDS_HEADER (dwSize 124), then either the DX10 header
//     (DXGI format, TEXTURE2D, TEXTURECUBE flag, arraySize 1) or a legacy
//     pixel format whose FourCC is D3DFMT_A16B16G16R16F (113) or
//     D3DFMT_A32B32G32R32F (116); a cube has all six DDSCAPS2_CUBEMAP face
//     bits; data face-major (each face with its whole mip chain).
// The 8-bit RGBA texels of RGBM and RGBD have one container format
// (R8G8B8A8_UNORM / GL_RGBA8): the file's ibl:pixelFormat key says which;
// without it the file is refused. Slot s of a cube holds our face
// cubeFaceOfGlSlot(s) as it is (layout.h): the level read is a vstrip.
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cstring>

#include "codec.h"
#include "ibl/layout.h"

namespace ibl::detail {
namespace {

constexpr std::uint8_t kKtx2Id[12] = {0xAB, 'K', 'T', 'X', ' ', '2', '0', 0xBB, '\r', '\n', 0x1A, '\n'};
constexpr std::uint8_t kKtx1Id[12] = {0xAB, 'K', 'T', 'X', ' ', '1', '1', 0xBB, '\r', '\n', 0x1A, '\n'};

// The container's own names of a format.
struct FormatNames {
    const char* vk;
    const char* gl;
    const char* dxgi;
};
FormatNames formatNames(PixelFormat f) {
    switch (f) {
        case PixelFormat::rgba16f: return {"VK_FORMAT_R16G16B16A16_SFLOAT", "GL_RGBA16F", "DXGI_FORMAT_R16G16B16A16_FLOAT"};
        case PixelFormat::rgba32f: return {"VK_FORMAT_R32G32B32A32_SFLOAT", "GL_RGBA32F", "DXGI_FORMAT_R32G32B32A32_FLOAT"};
        case PixelFormat::r11g11b10f:
            return {"VK_FORMAT_B10G11R11_UFLOAT_PACK32", "GL_R11F_G11F_B10F", "DXGI_FORMAT_R11G11B10_FLOAT"};
        case PixelFormat::rgb9e5: return {"VK_FORMAT_E5B9G9R9_UFLOAT_PACK32", "GL_RGB9_E5", "DXGI_FORMAT_R9G9B9E5_SHAREDEXP"};
        case PixelFormat::rgbm:
        case PixelFormat::rgbd: return {"VK_FORMAT_R8G8B8A8_UNORM", "GL_RGBA8", "DXGI_FORMAT_R8G8B8A8_UNORM"};
    }
    return {"", "", ""};
}

// The file, read by ranges that are checked against its size.
class InFile {
public:
    explicit InFile(const std::string& path) : fd_(::open(path.c_str(), O_RDONLY | O_CLOEXEC)) {
        struct stat st {};
        if (fd_ >= 0 && ::fstat(fd_, &st) == 0) size_ = static_cast<std::uint64_t>(st.st_size);
    }
    ~InFile() {
        if (fd_ >= 0) ::close(fd_);
    }
    InFile(const InFile&) = delete;
    InFile& operator=(const InFile&) = delete;
    bool open() const { return fd_ >= 0; }
    std::uint64_t size() const { return size_; }
    bool has(std::uint64_t offset, std::uint64_t length) const { return offset <= size_ && length <= size_ - offset; }
    // false when the range is not in the file or cannot be read
    bool read(void* out, std::uint64_t offset, std::uint64_t length) const {
        if (!has(offset, length)) return false;
        auto* p = static_cast<char*>(out);
        while (length > 0) {
            const ssize_t n = ::pread(fd_, p, length, static_cast<off_t>(offset));
            if (n < 0 && errno == EINTR) continue;
            if (n <= 0) return false;
            p += n;
            offset += static_cast<std::uint64_t>(n);
            length -= static_cast<std::uint64_t>(n);
        }
        return true;
    }

private:
    int fd_ = -1;
    std::uint64_t size_ = 0;
};

std::uint32_t le32(const std::uint8_t* p) {
    return std::uint32_t(p[0]) | std::uint32_t(p[1]) << 8 | std::uint32_t(p[2]) << 16 | std::uint32_t(p[3]) << 24;
}
std::uint64_t le64(const std::uint8_t* p) { return le32(p) | std::uint64_t(le32(p + 4)) << 32; }

// What a container says: the texture, where each face of each level is.
struct ParsedContainer {
    GpuTextureInfo info;
    std::vector<std::vector<std::uint64_t>> faceOffset;  // [level][slot]
};

std::string bytesText(std::uint64_t n) { return std::to_string(n) + (n == 1 ? " byte" : " bytes"); }

std::uint64_t faceBytes(const GpuTextureInfo& t, int level) {
    return std::uint64_t(std::max(1, t.width >> level)) * std::max(1, t.height >> level) *
           pixelFormatRow(t.pixelFormat).bytesPerTexel;
}

// Key/value data (KTX 1 and 2): entries of a length, "key\0value" (the
// value's own NUL optional), padding to 4.
Result<std::vector<std::pair<std::string, std::string>>> parseKeyValues(const std::vector<std::uint8_t>& b) {
    std::vector<std::pair<std::string, std::string>> out;
    std::size_t at = 0;
    while (at + 4 <= b.size()) {
        const std::uint32_t length = le32(b.data() + at);
        at += 4;
        if (length > b.size() - at)
            return makeError("a key/value entry of " + bytesText(length) + " runs past the key/value data");
        const char* entry = reinterpret_cast<const char*>(b.data() + at);
        const char* nul = static_cast<const char*>(std::memchr(entry, 0, length));
        if (!nul) return makeError("a key/value entry has no NUL after its key");
        std::string value(nul + 1, entry + length);
        if (!value.empty() && value.back() == '\0') value.pop_back();
        out.emplace_back(std::string(entry, nul), std::move(value));
        at += (std::size_t(length) + 3) / 4 * 4;
    }
    return out;
}

// RGBM and RGBD share their container format: the ibl:pixelFormat key says which.
Result<PixelFormat> eightBitFormat(const std::vector<std::pair<std::string, std::string>>& kv) {
    for (const auto& [key, value] : kv)
        if (key == "ibl:pixelFormat") {
            if (value.starts_with("rgbm")) return PixelFormat::rgbm;
            if (value.starts_with("rgbd")) return PixelFormat::rgbd;
        }
    return makeError("8-bit RGBA texels without an ibl:pixelFormat key saying rgbm or rgbd are not read");
}

template <typename Match>
std::optional<PixelFormat> findFormat(Match match) {
    for (const auto& n : kPixelFormatNames)
        if (match(pixelFormatRow(n.value))) return n.value;
    return std::nullopt;
}

// A header count clamped into [lo, hi] (an absurd value stays absurd
// enough for checkShape to name it, without overflowing an int).
int headerCount(std::uint32_t v, std::uint32_t lo, std::uint32_t hi) {
    return static_cast<int>(std::min(std::max(v, lo), hi));
}

// The key/value data of a KTX file (`length` bytes at `offset`) into t.
Status readKeyValues(const InFile& f, std::uint64_t offset, std::uint32_t length, GpuTextureInfo& t) {
    if (!f.has(offset, length))  // checked before anything is allocated
        return makeError("the key/value data (" + bytesText(length) + " at offset " + std::to_string(offset) +
                         ") runs past the end of the file; truncated");
    std::vector<std::uint8_t> kvd(length);
    if (!f.read(kvd.data(), offset, length)) return makeError("cannot read the key/value data");
    auto kv = parseKeyValues(kvd);
    if (!kv) return kv.error();
    t.keyValues = std::move(*kv);
    return okStatus();
}

// The texel format a KTX row matched (`format`, nullopt: none), the RGBA8
// one resolved by the ibl:pixelFormat key; `unknown` is the error otherwise.
Status setKtxFormat(GpuTextureInfo& t, std::optional<PixelFormat> format, const std::string& unknown, bool vulkanName) {
    if (!format) return makeError(unknown + " is not one of the formats read (" + enumNameList(kPixelFormatNames, ", ", " or ") + ")");
    if (*format == PixelFormat::rgbm) {
        auto eight = eightBitFormat(t.keyValues);
        if (!eight) return eight.error();
        format = *eight;
    }
    t.pixelFormat = *format;
    t.formatName = vulkanName ? formatNames(*format).vk : formatNames(*format).gl;
    return okStatus();
}

Status checkShape(const GpuTextureInfo& t) {
    if (t.width <= 0 || t.height <= 0) return makeError("the texture has no texels (" + std::to_string(t.width) + " x " + std::to_string(t.height) + ")");
    if (t.faces != 1 && t.faces != 6) return makeError(std::to_string(t.faces) + " faces (1 or 6 are read)");
    if (t.faces == 6 && t.width != t.height)
        return makeError("cube faces of " + std::to_string(t.width) + " x " + std::to_string(t.height) + " are not square");
    if (std::uint64_t(t.width) * t.height * t.faces > (1ull << 31))
        return makeError(std::to_string(t.width) + " x " + std::to_string(t.height) + " faces are larger than 2^31 texels");
    int most = 1;
    for (int m = std::max(t.width, t.height); m > 1; m >>= 1) ++most;
    if (t.levels < 1 || t.levels > most)
        return makeError(std::to_string(t.levels) + " mip levels for " + std::to_string(t.width) + " x " +
                         std::to_string(t.height) + " (at most " + std::to_string(most) + ")");
    return okStatus();
}

Status checkLevelRange(const InFile& f, int level, std::uint64_t offset, std::uint64_t length) {
    if (!f.has(offset, length))
        return makeError("level " + std::to_string(level) + " (" + bytesText(length) + " at offset " +
                         std::to_string(offset) + ") runs past the end of the " + bytesText(f.size()) +
                         " file; truncated");
    return okStatus();
}

Result<ParsedContainer> parseKtx2(const InFile& f) {
    std::uint8_t h[80];
    if (!f.read(h, 0, sizeof h)) return makeError("the KTX 2 header is truncated (" + bytesText(f.size()) + ")");
    ParsedContainer c;
    GpuTextureInfo& t = c.info;
    t.container = "KTX 2.0";
    // vkFormat, typeSize, pixelWidth, pixelHeight, pixelDepth, layerCount,
    // faceCount, levelCount, supercompressionScheme from byte 12
    const std::uint32_t vkFormat = le32(h + 12), depth = le32(h + 28), layers = le32(h + 32);
    t.width = headerCount(le32(h + 20), 0, 1u << 30);
    t.height = headerCount(le32(h + 24), 1, 1u << 30);
    t.faces = headerCount(le32(h + 36), 0, 1000);
    t.levels = headerCount(le32(h + 40), 1, 1000);  // 0: one level (the file asks for generated mips)
    if (le32(h + 44) != 0) return makeError("supercompressed KTX 2 (scheme " + std::to_string(le32(h + 44)) + ") is not read");
    if (depth != 0) return makeError("a 3D texture (pixelDepth " + std::to_string(depth) + ") is not read");
    if (layers != 0) return makeError("a texture array (layerCount " + std::to_string(layers) + ") is not read");
    if (auto s = checkShape(t); !s) return s.error();
    if (auto s = readKeyValues(f, le32(h + 56), le32(h + 60), t); !s) return s.error();
    if (auto s = setKtxFormat(t, findFormat([&](const PixelFormatRow& r) { return r.vkFormat == vkFormat; }),
                              "vkFormat " + std::to_string(vkFormat), true);
        !s)
        return s.error();
    std::vector<std::uint8_t> index(std::size_t(t.levels) * 24);  // levels <= 31 (checkShape)
    if (!f.read(index.data(), 80, index.size())) return makeError("the level index is truncated");
    for (int k = 0; k < t.levels; ++k) {
        const std::uint64_t offset = le64(index.data() + 24 * k), length = le64(index.data() + 24 * k + 8);
        const std::uint64_t want = faceBytes(t, k) * t.faces;
        if (length != want)
            return makeError("level " + std::to_string(k) + " has " + bytesText(length) + ", not the " + bytesText(want) +
                             " of its " + std::to_string(t.faces) + (t.faces == 1 ? " image" : " faces"));
        if (auto s = checkLevelRange(f, k, offset, length); !s) return s.error();
        std::vector<std::uint64_t> faces;
        for (int s = 0; s < t.faces; ++s) faces.push_back(offset + s * faceBytes(t, k));
        c.faceOffset.push_back(std::move(faces));
    }
    return c;
}

Result<ParsedContainer> parseKtx1(const InFile& f) {
    std::uint8_t h[64];
    if (!f.read(h, 0, sizeof h)) return makeError("the KTX header is truncated (" + bytesText(f.size()) + ")");
    if (le32(h + 12) != 0x04030201)
        return makeError("endianness " + std::to_string(le32(h + 12)) + " is not 0x04030201 (big-endian KTX is not read)");
    ParsedContainer c;
    GpuTextureInfo& t = c.info;
    t.container = "KTX 1.1";
    const std::uint32_t glType = le32(h + 16), glFormat = le32(h + 24), glInternal = le32(h + 28);
    t.width = headerCount(le32(h + 36), 0, 1u << 30);
    t.height = headerCount(le32(h + 40), 1, 1u << 30);
    if (le32(h + 44) != 0) return makeError("a 3D texture (pixelDepth " + std::to_string(le32(h + 44)) + ") is not read");
    if (le32(h + 48) != 0) return makeError("a texture array (" + std::to_string(le32(h + 48)) + " elements) is not read");
    t.faces = headerCount(le32(h + 52), 0, 1000);
    t.levels = headerCount(le32(h + 56), 1, 1000);
    if (auto s = checkShape(t); !s) return s.error();
    const std::uint32_t kvdLength = le32(h + 60);
    if (auto s = readKeyValues(f, 64, kvdLength, t); !s) return s.error();
    if (auto s = setKtxFormat(t, findFormat([&](const PixelFormatRow& r) {
                                  return r.glInternalFormat == glInternal && r.glFormat == glFormat && r.glType == glType;
                              }),
                              "glInternalFormat " + std::to_string(glInternal) + " (glFormat " + std::to_string(glFormat) +
                                  ", glType " + std::to_string(glType) + ")",
                              false);
        !s)
        return s.error();
    std::uint64_t at = 64 + std::uint64_t(kvdLength);
    for (int k = 0; k < t.levels; ++k) {
        std::uint8_t size[4];
        if (!f.read(size, at, 4))
            return makeError("level " + std::to_string(k) + "'s imageSize is past the end of the " + bytesText(f.size()) +
                             " file; truncated");
        at += 4;
        const std::uint64_t face = faceBytes(t, k);
        if (le32(size) != face)
            return makeError("level " + std::to_string(k) + " has imageSize " + std::to_string(le32(size)) + ", not the " +
                             bytesText(face) + " of one " + (t.faces == 1 ? "image" : "face"));
        const std::uint64_t padded = (face + 3) / 4 * 4;
        if (auto s = checkLevelRange(f, k, at, padded * t.faces); !s) return s.error();
        std::vector<std::uint64_t> faces;
        for (int s = 0; s < t.faces; ++s) faces.push_back(at + s * padded);
        c.faceOffset.push_back(std::move(faces));
        at += padded * t.faces;
    }
    return c;
}

Result<ParsedContainer> parseDds(const InFile& f) {
    std::uint8_t h[148] = {};
    if (!f.read(h, 0, 128)) return makeError("the DDS header is truncated (" + bytesText(f.size()) + ")");
    if (le32(h + 4) != 124) return makeError("DDS_HEADER.dwSize is " + std::to_string(le32(h + 4)) + ", not 124");
    ParsedContainer c;
    GpuTextureInfo& t = c.info;
    constexpr std::uint32_t kMipMapCount = 0x20000, kFourCc = 0x4, kCubeMap = 0x200, kAllFaces = 0xFC00;
    const std::uint32_t flags = le32(h + 8), caps2 = le32(h + 112);
    t.height = headerCount(le32(h + 12), 0, 1u << 30);
    t.width = headerCount(le32(h + 16), 0, 1u << 30);
    t.levels = (flags & kMipMapCount) ? headerCount(le32(h + 28), 1, 1000) : 1;
    if ((le32(h + 80) & kFourCc) == 0) return makeError("a DDS pixel format without a FourCC (RGB masks) is not read");
    const std::uint32_t fourCc = le32(h + 84);
    std::uint64_t data = 128;
    std::optional<PixelFormat> format;
    bool cube = (caps2 & kCubeMap) != 0;
    if (cube && (caps2 & kAllFaces) != kAllFaces) return makeError("a DDS cube map without all six faces is not read");
    if (std::memcmp(h + 84, "DX10", 4) == 0) {
        if (!f.read(h + 128, 128, 20)) return makeError("the DDS DX10 header is truncated");
        data = 148;
        const std::uint32_t dxgi = le32(h + 128), dimension = le32(h + 132), misc = le32(h + 136), array = le32(h + 140);
        if (dimension != 3) return makeError("resource dimension " + std::to_string(dimension) + " is not TEXTURE2D (3)");
        if (array != 1) return makeError("a texture array (arraySize " + std::to_string(array) + ") is not read");
        cube = cube || (misc & 0x4) != 0;
        format = findFormat([&](const PixelFormatRow& r) { return r.dds && r.dxgiFormat == dxgi; });
        if (!format) return makeError("DXGI format " + std::to_string(dxgi) + " is not rgba16f, rgba32f or r11g11b10f");
        t.container = "DDS (DX10)";
        t.formatName = formatNames(*format).dxgi;
    } else {
        if (fourCc == 113) format = PixelFormat::rgba16f;  // D3DFMT_A16B16G16R16F
        if (fourCc == 116) format = PixelFormat::rgba32f;  // D3DFMT_A32B32G32R32F
        if (!format) return makeError("DDS FourCC " + std::to_string(fourCc) + " is not read (DX10, 113 or 116)");
        t.container = "DDS";
        t.formatName = fourCc == 113 ? "D3DFMT_A16B16G16R16F" : "D3DFMT_A32B32G32R32F";
    }
    t.pixelFormat = *format;
    t.faces = cube ? 6 : 1;
    if (auto s = checkShape(t); !s) return s.error();
    c.faceOffset.assign(std::size_t(t.levels), std::vector<std::uint64_t>(std::size_t(t.faces)));
    std::uint64_t at = data;
    for (int s = 0; s < t.faces; ++s)
        for (int k = 0; k < t.levels; ++k) {
            c.faceOffset[std::size_t(k)][std::size_t(s)] = at;
            at += faceBytes(t, k);
        }
    if (at > f.size())
        return makeError("the texels need " + bytesText(at) + " with the header, more than the " + bytesText(f.size()) +
                         " file; truncated");
    return c;
}

}  // namespace

bool isGpuContainerFile(const std::string& path) {
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) return false;
    std::uint8_t magic[12] = {};
    const ssize_t n = ::read(fd, magic, sizeof magic);
    ::close(fd);
    if (n >= 4 && std::memcmp(magic, "DDS ", 4) == 0) return true;
    return n == 12 && (std::memcmp(magic, kKtx2Id, 12) == 0 || std::memcmp(magic, kKtx1Id, 12) == 0);
}

Result<Decoded> readGpuContainer(const std::string& path, const ReadOptions& opt, const CodecHost& host) {
    InFile f(path);
    if (!f.open()) return fileError(path, std::string("cannot open (") + std::strerror(errno) + ")");
    std::uint8_t magic[12] = {};
    (void)f.read(magic, 0, std::min<std::uint64_t>(12, f.size()));
    const bool ktx2 = std::memcmp(magic, kKtx2Id, 12) == 0, ktx1 = std::memcmp(magic, kKtx1Id, 12) == 0;
    Result<ParsedContainer> parsed = ktx2 ? parseKtx2(f) : ktx1 ? parseKtx1(f) : parseDds(f);
    if (!parsed) return fileError(path, parsed.error().message);
    const GpuTextureInfo& t = parsed->info;
    Decoded d;
    LoadedImage& out = d.loaded;
    out.format = ktx2 ? "ktx2" : ktx1 ? "ktx" : "dds";
    out.partsAreMipLevels = true;
    const PixelFormatRow& row = pixelFormatRow(t.pixelFormat);
    const int channels = row.hasAlpha ? 4 : 3;
    for (int k = 0; k < t.levels; ++k) {
        const int w = std::max(1, t.width >> k), h = std::max(1, t.height >> k);
        out.parts.push_back({"level" + std::to_string(k), w, h * t.faces, channels});
    }
    const int level = opt.part;
    if (auto s = checkPart(path, level, t.levels); !s) return s.error();
    const int w = std::max(1, t.width >> level), h = std::max(1, t.height >> level);

    ClaimedSize claim;
    claim.format = out.format;
    claim.compression = "none";
    claim.width = w;
    claim.height = std::int64_t(h) * t.faces;
    claim.nativeBytes = double(faceBytes(t, level)) * t.faces;
    claim.channels = channels;
    if (auto s = host.checkClaimedSize(path, claim); !s) return s.error();

    Image& img = out.image;
    img.allocateForOverwrite(w, h * t.faces, channels);  // every face is decoded into it
    const std::uint64_t bytes = faceBytes(t, level);
    std::vector<std::uint8_t> texels(bytes);
    std::vector<float> rgba(std::size_t(w) * h * 4);
    for (int s = 0; s < t.faces; ++s) {
        if (!f.read(texels.data(), parsed->faceOffset[std::size_t(level)][std::size_t(s)], bytes))
            return fileError(path, "cannot read level " + std::to_string(level) + " (" + std::strerror(errno) + ")");
        unpackPixels(t.pixelFormat, texels.data(), std::size_t(w) * h, rgba.data());
        const int face = t.faces == 6 ? cubeFaceOfGlSlot(s) : 0;
        float* dst = img.row(face * h);
        for (std::size_t p = 0; p < std::size_t(w) * h; ++p) std::copy_n(rgba.data() + 4 * p, channels, dst + p * channels);
    }
    for (const auto& [key, value] : t.keyValues) out.metadata[key] = value;
    const std::string suffix = "[" + std::to_string(level) + "]";
    for (const auto& [key, value] : t.keyValues)
        if (key.size() > suffix.size() && key.ends_with(suffix)) out.metadata[key.substr(0, key.size() - suffix.size())] = value;
    out.part = level;
    out.bitsPerChannel = t.pixelFormat == PixelFormat::rgba32f ? 32 : t.pixelFormat == PixelFormat::rgba16f ? 16 : 8;
    if (t.faces == 6) out.iblLayout = Layout::vstrip;
    out.gpuTexture = t;
    return d;
}

}  // namespace ibl::detail
