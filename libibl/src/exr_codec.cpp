// OpenEXR through its own API (codec.h): the EXR reader and writer of
// ibl::io, with no OpenImageIO in the process.
//
// Reading: the header is parsed once (MultiPartInputFile), the claimed size
// checked by io.cpp before any buffer exists, and the pixels decoded
// straight into the Image's float buffer (one FrameBuffer slice per wanted
// channel, strided: no intermediate copy; half and uint are converted by
// OpenEXR as it decodes). Peak memory is the image plus OpenEXR's line
// buffers.
// Writing: float rows are handed to OpenEXR as they are (slices into the
// Image); half rows go through a chunk-sized conversion buffer that clamps
// to +-65504 and counts what it clamps. Bytes go to the temporary file's
// descriptor through CheckedFd, so every short write is seen, including
// the offset tables OpenEXR writes from its destructors.
// Threads: OpenEXR decodes and compresses blocks on its global thread pool.
// Each call sets that pool to the call's thread count (ExecOptions rule:
// 0 = every core, 1 = serial) and restores the previous count when the last
// concurrent call ends, so a host's own OpenEXR setting is left as found.
#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstring>
#include <mutex>
#include <thread>
#include <vector>

#include <Iex.h>
#include <Imath/half.h>
#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfEnvmap.h>
#include <OpenEXR/ImfEnvmapAttribute.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfIO.h>
#include <OpenEXR/ImfInputPart.h>
#include <OpenEXR/ImfMultiPartInputFile.h>
#include <OpenEXR/ImfMultiPartOutputFile.h>
#include <OpenEXR/ImfOutputFile.h>
#include <OpenEXR/ImfOutputPart.h>
#include <OpenEXR/ImfPartType.h>
#include <OpenEXR/ImfStandardAttributes.h>
#include <OpenEXR/ImfStringAttribute.h>
#include <OpenEXR/ImfThreading.h>
#include <OpenEXR/ImfTileDescriptionAttribute.h>
#include <OpenEXR/ImfTiledInputPart.h>
#include <OpenEXR/ImfTiledOutputFile.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_reduce.h>

#include "codec.h"

namespace ibl::detail {
namespace {

// ---- threads ------------------------------------------------------------------

class ScopedExrThreads {
public:
    explicit ScopedExrThreads(int threads) {
        // OpenEXR: 0 = decode in the calling thread, n = n worker threads.
        const int n = threads == 1 ? 0
                      : threads > 1 ? threads
                                    : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
        std::lock_guard<std::mutex> lock(mutex());
        if (active()++ == 0) saved() = Imf::globalThreadCount();
        if (Imf::globalThreadCount() != n) Imf::setGlobalThreadCount(n);
    }
    ~ScopedExrThreads() {
        std::lock_guard<std::mutex> lock(mutex());
        if (--active() == 0 && Imf::globalThreadCount() != saved()) Imf::setGlobalThreadCount(saved());
    }
    ScopedExrThreads(const ScopedExrThreads&) = delete;
    ScopedExrThreads& operator=(const ScopedExrThreads&) = delete;

private:
    static std::mutex& mutex() {
        static std::mutex m;
        return m;
    }
    static int& active() {
        static int n = 0;
        return n;
    }
    static int& saved() {
        static int n = 0;
        return n;
    }
};

// ---- reading ------------------------------------------------------------------

const char* compressionName(Imf::Compression c) {
    switch (c) {
        case Imf::NO_COMPRESSION: return "none";
        case Imf::RLE_COMPRESSION: return "rle";
        case Imf::ZIPS_COMPRESSION: return "zips";
        case Imf::ZIP_COMPRESSION: return "zip";
        case Imf::PIZ_COMPRESSION: return "piz";
        case Imf::PXR24_COMPRESSION: return "pxr24";
        case Imf::B44_COMPRESSION: return "b44";
        case Imf::B44A_COMPRESSION: return "b44a";
        case Imf::DWAA_COMPRESSION: return "dwaa";
        case Imf::DWAB_COMPRESSION: return "dwab";
        case Imf::NUM_COMPRESSION_METHODS: break;
    }
    return "";
}

int bytesOf(Imf::PixelType t) { return t == Imf::HALF ? 2 : 4; }

int channelCount(const Imf::Header& h) {
    int n = 0;
    for (auto it = h.channels().begin(); it != h.channels().end(); ++it) ++n;
    return n;
}

// A tiled file with OpenEXR's MIP levels (RIPMAP files are read at level 0).
bool isMipMapped(const Imf::Header& h) {
    return h.hasTileDescription() && (!h.hasType() || Imf::isTiled(h.type())) &&
           h.tileDescription().mode == Imf::MIPMAP_LEVELS;
}

// Header attributes that describe the file, not the image: never metadata.
bool isStructural(const std::string& name) { return name == "name" || name == "type"; }

}  // namespace

bool isExrFile(const std::string& path) {
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) return false;
    unsigned char magic[4] = {};
    const ssize_t n = ::read(fd, magic, 4);
    ::close(fd);
    return n == 4 && magic[0] == 0x76 && magic[1] == 0x2f && magic[2] == 0x31 && magic[3] == 0x01;
}

Result<Decoded> readExr(const std::string& path, const ReadOptions& opt, const CodecHost& host) {
    ScopedExrThreads threads(opt.threads);
    std::unique_ptr<Imf::MultiPartInputFile> file;
    try {
        file = std::make_unique<Imf::MultiPartInputFile>(path.c_str(), Imf::globalThreadCount());
    } catch (const std::exception& e) {
        return fileError(path, std::string("not a readable image file (") + e.what() + ")");
    }
    Decoded d;
    LoadedImage& out = d.loaded;
    const int parts = file->parts();
    // A single-part tiled MIP-mapped file: its levels are what `part` picks.
    const bool mipLevels = parts == 1 && isMipMapped(file->header(0));
    if (mipLevels) {
        out.partsAreMipLevels = true;
        try {
            Imf::TiledInputPart tiled(*file, 0);
            for (int k = 0; k < tiled.numLevels() && k < kMaxListedParts; ++k)
                out.parts.push_back({"level" + std::to_string(k), tiled.levelWidth(k), tiled.levelHeight(k),
                                     channelCount(file->header(0))});
        } catch (const std::exception& e) {
            return fileError(path, std::string("not a readable tiled image (") + e.what() + ")");
        }
    }
    for (int k = 0; k < parts && k < kMaxListedParts && !mipLevels; ++k) {
        const Imf::Header& h = file->header(k);
        const Imath::Box2i dw = h.dataWindow();
        out.parts.push_back({h.hasName() ? h.name() : std::string(), dw.max.x - dw.min.x + 1, dw.max.y - dw.min.y + 1,
                             channelCount(h)});
    }
    const int part = opt.part;
    if (auto s = checkPart(path, part, static_cast<int>(out.parts.size())); !s) return s.error();
    const Imf::Header& header = file->header(mipLevels ? 0 : part);
    if (header.hasType() && Imf::isDeepData(header.type())) return fileError(path, "deep images are not supported");
    Imath::Box2i dw = header.dataWindow();
    if (mipLevels) {
        const Imath::V2i size(out.parts[static_cast<std::size_t>(part)].width, out.parts[static_cast<std::size_t>(part)].height);
        dw = Imath::Box2i(dw.min, dw.min + size - Imath::V2i(1, 1));  // OpenEXR's dataWindowForLevel
    }
    const long long width = static_cast<long long>(dw.max.x) - dw.min.x + 1;
    const long long height = static_cast<long long>(dw.max.y) - dw.min.y + 1;
    if (width <= 0 || height <= 0) return fileError(path, "image has no pixels");
    // The library's size limit (layout.h): 2^31 texels.
    if (width * height > (1LL << 31))
        return fileError(path, std::to_string(width) + " x " + std::to_string(height) + " is larger than 2^31 texels");

    // OpenEXR lists channels alphabetically (A, B, G, R); they are taken in
    // the order people name them: R, G, B, A, then the others as listed
    // (messages then say "R, G"; "first layer wins" follows the file).
    std::vector<std::string> names;
    std::vector<Imf::Channel> info;
    for (const char* first : {"R", "G", "B", "A"})
        if (const Imf::Channel* c = header.channels().findChannel(first)) {
            names.emplace_back(first);
            info.push_back(*c);
        }
    for (auto it = header.channels().begin(); it != header.channels().end(); ++it) {
        const std::string n = it.name();
        if (n == "R" || n == "G" || n == "B" || n == "A") continue;
        names.push_back(n);
        info.push_back(it.channel());
    }
    auto plan = planChannels(path, names, -1);
    if (!plan) return plan.error();
    std::vector<std::pair<int, int>> wanted;  // (file channel, Image channel)
    for (int s = 0; s < (plan->luminance() ? 1 : 3); ++s) wanted.emplace_back(plan->rgb[s], s);
    if (plan->alpha >= 0) wanted.emplace_back(plan->alpha, 3);
    for (const auto& [c, slot] : wanted)
        if (info[c].xSampling != 1 || info[c].ySampling != 1)
            return fileError(path, "channel " + names[c] + " is subsampled (" + std::to_string(info[c].xSampling) + " x " +
                                       std::to_string(info[c].ySampling) + "); only full-resolution channels are read");

    ClaimedSize claim;
    claim.format = "openexr";
    claim.compression = compressionName(header.compression());
    claim.width = width;
    claim.height = height;
    double pixelBytes = 0.0;
    for (const Imf::Channel& c : info) pixelBytes += bytesOf(c.type);
    claim.nativeBytes = pixelBytes * double(width) * double(height);
    if (header.hasTileDescription() && (!header.hasType() || Imf::isTiled(header.type()))) {
        claim.tileWidth = static_cast<int>(header.tileDescription().xSize);
        claim.tileHeight = static_cast<int>(header.tileDescription().ySize);
    }
    claim.channels = plan->alpha >= 0 ? 4 : 3;
    if (auto s = host.checkClaimedSize(path, claim); !s) return s.error();

    Image& img = out.image;
    img.allocateForOverwrite(static_cast<int>(width), static_cast<int>(height), claim.channels);  // every value is read
    const std::size_t xs = sizeof(float) * img.channels, ys = xs * img.width;
    Imf::FrameBuffer fb;
    for (const auto& [c, slot] : wanted)
        fb.insert(names[c], Imf::Slice::Make(Imf::FLOAT, img.pixels.data() + slot, dw, xs, ys));
    try {
        if (mipLevels) {
            Imf::TiledInputPart in(*file, 0);
            in.setFrameBuffer(fb);
            in.readTiles(0, in.numXTiles(part) - 1, 0, in.numYTiles(part) - 1, part);
        } else {
            Imf::InputPart in(*file, part);
            in.setFrameBuffer(fb);
            in.readPixels(dw.min.y, dw.max.y);
        }
    } catch (const std::exception& e) {
        return fileError(path, std::string("cannot read pixels (") + e.what() + ")");
    }
    const std::size_t n = img.pixelCount();
    if (plan->luminance())
        for (std::size_t p = 0; p < n; ++p) {
            float* px = img.pixels.data() + p * img.channels;
            px[1] = px[2] = px[0];
        }
    // 32-bit unsigned channels are integer data: normalised to [0, 1] (as
    // any integer format) and, for colour, linearised by io.cpp.
    for (const auto& [c, slot] : wanted) {
        if (info[c].type != Imf::UINT) continue;
        const int last = slot == 0 && plan->luminance() ? 2 : slot;
        for (std::size_t p = 0; p < n; ++p)
            for (int k = slot; k <= last; ++k) img.pixels[p * img.channels + k] /= 4294967295.0f;
    }
    d.integer = info[plan->rgb[0]].type == Imf::UINT;

    for (auto it = header.begin(); it != header.end(); ++it) {
        const auto* s = dynamic_cast<const Imf::StringAttribute*>(&it.attribute());
        if (s && !isStructural(it.name())) out.metadata[it.name()] = s->value();
    }
    // One header for every level: a key whose value differs between levels
    // is stored as "<key>[<level>]"; the level read also gets it as <key>.
    if (mipLevels) {
        const std::string suffix = "[" + std::to_string(part) + "]";
        Metadata own;
        for (const auto& [key, value] : out.metadata)
            if (key.size() > suffix.size() && key.ends_with(suffix)) own[key.substr(0, key.size() - suffix.size())] = value;
        for (auto& [key, value] : own) out.metadata[key] = std::move(value);
    }
    out.part = part;
    out.format = "openexr";
    out.bitsPerChannel = bytesOf(info[plan->rgb[0]].type) * 8;
    if (Imf::hasEnvmap(header))
        out.envmapLayout = Imf::envmap(header) == Imf::ENVMAP_CUBE ? Layout::vstrip : Layout::latlong;
    if (auto it = out.metadata.find("ibl:layout"); it != out.metadata.end()) out.iblLayout = parseLayout(it->second);
    return d;
}

// ---- writing ------------------------------------------------------------------

namespace {

// OpenEXR's output stream on the temporary file: positioned, checked writes.
// OpenEXR writes in pieces of 1 to a few thousand bytes (an uncompressed
// scanline chunk is its y, its size and one row), so contiguous bytes are
// gathered in a buffer and written with one pwrite when it is full, at a
// write elsewhere in the file (a seekp) and when the stream ends (the
// forest GGX chain, 6.35 MB: ~20,600 system calls -> ~10). A failed write
// throws (OpenEXR stops); the failure also stays in `fd` for the bytes
// OpenEXR writes from destructors, where it swallows errors, and for the
// last buffer, written by this stream's destructor (so an FdOStream must
// outlive the OpenEXR file objects on it, and `fd` is checked after it).
class FdOStream final : public Imf::OStream {
public:
    explicit FdOStream(CheckedFd& fd) : Imf::OStream("temporary file"), fd_(fd) { buffer_.reserve(kBufferBytes); }
    ~FdOStream() override { writeBuffer(); }
    FdOStream(const FdOStream&) = delete;
    FdOStream& operator=(const FdOStream&) = delete;
    void write(const char c[], int n) override {
        const auto size = static_cast<std::size_t>(n);
        if (pos_ != bufferStart_ + buffer_.size() || buffer_.size() + size > kBufferBytes) flush();
        if (buffer_.empty()) bufferStart_ = pos_;
        if (size >= kBufferBytes) {
            if (!fd_.pwrite(c, size, pos_)) fail();
        } else {
            buffer_.insert(buffer_.end(), c, c + size);
        }
        pos_ += static_cast<std::uint64_t>(n);
    }
    uint64_t tellp() override { return pos_; }
    void seekp(uint64_t pos) override { pos_ = pos; }

private:
    static constexpr std::size_t kBufferBytes = std::size_t(1) << 20;
    // The buffer to the file; false when the write failed (errno in fd_).
    bool writeBuffer() noexcept {
        const bool ok = buffer_.empty() || fd_.pwrite(buffer_.data(), buffer_.size(), bufferStart_);
        buffer_.clear();
        return ok;
    }
    void flush() {
        if (!writeBuffer()) fail();
    }
    [[noreturn]] void fail() { throw Iex::IoExc(std::strerror(fd_.failure())); }

    CheckedFd& fd_;
    std::vector<char> buffer_;       // bytes [bufferStart_, bufferStart_ + size) of the file
    std::uint64_t bufferStart_ = 0;
    std::uint64_t pos_ = 0;
};

// Half conversion of one chunk. Values beyond the largest half (65504) are
// clamped to +-65504 instead of becoming inf, and counted with the |value|
// they lose. NaN never reaches the file (inputs are validated upstream;
// release builds write 0). Sums are double and the reduction deterministic.
WriteStats toHalfClamped(const float* src, std::size_t count, Imath::half* dst) {
    constexpr float kHalfMax = 65504.0f;
    return tbb::parallel_deterministic_reduce(
        tbb::blocked_range<std::size_t>(0, count, 1 << 16), WriteStats{},
        [&](const tbb::blocked_range<std::size_t>& r, WriteStats s) {
            for (std::size_t k = r.begin(); k != r.end(); ++k) {
                float x = src[k];
                assert(!std::isnan(x) && "NaN reached the half EXR writer");
                if (std::isnan(x)) x = 0.0f;
                const double ax = std::fabs(static_cast<double>(x));
                s.totalAbs += ax;
                if (ax > kHalfMax) {
                    ++s.halfOverflow;
                    s.removedAbs += ax - kHalfMax;
                    x = std::copysign(kHalfMax, x);
                }
                dst[k] = Imath::half(x);
            }
            return s;
        },
        [](WriteStats a, const WriteStats& b) {
            a.add(b);
            return a;
        });
}

constexpr const char* kChannelNames[4] = {"R", "G", "B", "A"};

// Default EXR compressions (all lossless), measured on the project VM
// (2 vCPUs, shared) writing a 1024 x 6144 RGB cube, wall s / MB:
//            half: noisy        smooth     | float: noisy     smooth
//   none     0.19 / 37.8   0.17 / 37.8     | 0.20 / 75.6   0.17 / 75.6
//   rle      0.17 / 25.5   0.19 / 25.5     | 0.65 / 75.6   0.26 / 75.6
//   zips     0.58 / 19.9   0.64 / 19.7     | 1.24 / 74.1   1.37 / 38.0
//   zip      1.17 / 18.8   0.57 / 16.2     | 2.08 / 69.0   1.42 / 26.4
//   piz      0.43 / 17.7   0.24 / 11.4     | 3.13 / 62.5   0.47 / 23.5
//   (dwaa is lossy: 0.4-1.1 s, 2-7 MB; never a default)
// ("noisy": 1% multiplicative noise, like a captured HDRI; "smooth": an
// upsampled probe.) Half: PIZ is both the fastest real compressor and the
// smallest file. Float: ZIP, the OpenEXR default every reader handles, and
// its worst case (noisy mantissas, which no lossless coder shrinks much)
// is 1.5x faster than PIZ's.
//
// Float ZIP only when it pays: filtered and converted probes have noisy
// mantissas, and ZIP then spends 3-4x the time of writing the bytes to save
// ~2% (the forest GGX chain, 6.35 MB: 0.13-0.17 s for 6.22 MB against 0.04 s
// uncompressed, 0.013 s since uncompressed writes are buffered and serial:
// FdOStream, writeThreads). So a band of kTrialRows rows from the middle of the largest
// part is compressed in memory first; the file is ZIP when that band shrinks
// to at most kZipWorthIt of its size, else uncompressed. The choice depends
// only on the pixels (any thread count gives the same file).
constexpr Imf::Compression kFloatCompression = Imf::ZIP_COMPRESSION;
constexpr Imf::Compression kHalfCompression = Imf::PIZ_COMPRESSION;
constexpr int kTrialRows = 32;  // two ZIP blocks of 16 rows
constexpr double kZipWorthIt = 0.9;

Imf::Header makeHeader(const EncodePart& p, bool half, bool multiPart,
                       Imf::Compression floatCompression = kFloatCompression) {
    const int fw = p.fullWidth > 0 ? p.fullWidth : p.view.width, fh = p.fullHeight > 0 ? p.fullHeight : p.view.height;
    Imf::Header h(fw, fh);
    h.dataWindow() = Imath::Box2i(Imath::V2i(0, 0), Imath::V2i(p.view.width - 1, p.view.height - 1));
    h.compression() = half ? kHalfCompression : floatCompression;
    for (int c = 0; c < p.fileChannels; ++c) h.channels().insert(kChannelNames[c], Imf::Channel(half ? Imf::HALF : Imf::FLOAT));
    for (const auto& [key, value] : p.attributes) {
        if (h.find(key) != h.end()) continue;  // a standard attribute of the header: the writer's
        h.insert(key, Imf::StringAttribute(value));
    }
    if (p.envmap) Imf::addEnvmap(h, std::strcmp(p.envmap, "cube") == 0 ? Imf::ENVMAP_CUBE : Imf::ENVMAP_LATLONG);
    if (multiPart) {
        h.setName(p.name);
        h.setType(Imf::SCANLINEIMAGE);
    }
    return h;
}

// Writes one image's rows through `out` (OutputFile, OutputPart or
// TiledOutputFile) in chunks of `rows` rows: flush(y, n) hands rows
// [y, y + n) to OpenEXR once the frame buffer holds them. Float rows are
// slices of the view itself; half rows go through a chunk-sized buffer.
template <typename Out, typename Flush>
void writeRowChunks(Out& out, const EncodePart& p, bool half, int rows, WriteStats& stats, Flush flush) {
    const ImageView& v = p.view;
    const std::size_t xs = (half ? sizeof(Imath::half) : sizeof(float)) * v.channels;
    const std::size_t ys = xs * v.width;
    if (!half) {
        Imf::FrameBuffer fb;
        for (int c = 0; c < p.fileChannels; ++c)
            fb.insert(kChannelNames[c], Imf::Slice::Make(Imf::FLOAT, v.pixels + c, Imath::V2i(0, 0), v.width, v.height, xs, ys));
        out.setFrameBuffer(fb);
        for (int y = 0; y < v.height; y += rows) flush(y, std::min(rows, v.height - y));
        return;
    }
    const std::size_t rowValues = static_cast<std::size_t>(v.width) * v.channels;
    std::vector<Imath::half> buffer(rowValues * std::min(rows, v.height));
    for (int y = 0; y < v.height; y += rows) {
        const int n = std::min(rows, v.height - y);
        stats.add(toHalfClamped(v.row(y), rowValues * n, buffer.data()));
        Imf::FrameBuffer fb;
        for (int c = 0; c < p.fileChannels; ++c)
            fb.insert(kChannelNames[c], Imf::Slice::Make(Imf::HALF, buffer.data() + c, Imath::V2i(0, y), v.width, n, xs, ys));
        out.setFrameBuffer(fb);
        flush(y, n);
    }
}

template <typename Out>
void writeRows(Out& out, const EncodePart& p, bool half, WriteStats& stats) {
    const int rows = chunkRows(p.view.width * (half ? p.view.channels * 2 : p.fileChannels * 4));
    writeRowChunks(out, p, half, rows, stats, [&](int, int n) { out.writePixels(n); });
}

// Counts the bytes an in-memory trial would write.
class CountingOStream final : public Imf::OStream {
public:
    CountingOStream() : Imf::OStream("trial") {}
    void write(const char[], int n) override {
        pos_ += static_cast<std::uint64_t>(n);
        end_ = std::max(end_, pos_);
    }
    uint64_t tellp() override { return pos_; }
    void seekp(uint64_t pos) override { pos_ = pos; }
    std::uint64_t size() const { return end_; }

private:
    std::uint64_t pos_ = 0, end_ = 0;
};

// The float compression of a file of `parts` (see kZipWorthIt); half files
// take kHalfCompression in makeHeader, so no trial.
Imf::Compression floatCompressionFor(const std::vector<EncodePart>& parts, bool half) {
    if (half) return kFloatCompression;
    const EncodePart* big = &parts.front();
    for (const EncodePart& p : parts)
        if (p.view.valueCount() > big->view.valueCount()) big = &p;
    EncodePart band;
    band.view = big->view;
    band.fileChannels = big->fileChannels;
    const int rows = std::min(kTrialRows, band.view.height);
    band.view.pixels = big->view.row((big->view.height - rows) / 2);
    band.view.height = rows;
    auto bytes = [&](Imf::Compression c) {
        CountingOStream os;
        WriteStats ignored;
        {
            Imf::OutputFile out(os, makeHeader(band, false, false, c), 0);
            writeRows(out, band, false, ignored);
        }
        return os.size();
    };
    const double none = double(bytes(Imf::NO_COMPRESSION)), zip = double(bytes(kFloatCompression));
    return zip <= kZipWorthIt * none ? kFloatCompression : Imf::NO_COMPRESSION;
}

Status writeFailure(const CheckedFd& fd, const char* what) {
    return makeError(std::string("cannot write (") + (fd.failure() ? std::strerror(fd.failure()) : what) + ")");
}

// The compression of a file (floatCompressionFor; half: kHalfCompression),
// chosen in the calling thread (the trial is one block at a time).
Imf::Compression compressionFor(const std::vector<EncodePart>& parts, bool half) {
    ScopedExrThreads serial(1);
    return half ? kHalfCompression : floatCompressionFor(parts, false);
}

// The threads of a write of compression c. OpenEXR hands every block to its
// pool's workers, a semaphore round trip each; an uncompressed block is one
// scanline (or tile) and only copied, so an uncompressed file is written by
// the calling thread: the forest GGX chain (6.35 MB, 2,976 blocks) in 13-15
// ms wall and 7 ms of CPU instead of 27-30 ms and 21-29 ms. The bytes are
// the same either way.
int writeThreads(Imf::Compression c, int threads) { return c == Imf::NO_COMPRESSION ? 1 : threads; }

}  // namespace

Status writeExr(CheckedFd& fd, const std::vector<EncodePart>& parts, bool half, int threads, WriteStats& stats) {
    try {
        const Imf::Compression c = compressionFor(parts, half);
        ScopedExrThreads pool(writeThreads(c, threads));
        FdOStream os(fd);
        if (parts.size() == 1) {
            Imf::OutputFile out(os, makeHeader(parts.front(), half, false, c), Imf::globalThreadCount());
            writeRows(out, parts.front(), half, stats);
        } else {
            std::vector<Imf::Header> headers;
            for (const EncodePart& p : parts) headers.push_back(makeHeader(p, half, true, c));
            Imf::MultiPartOutputFile out(os, headers.data(), static_cast<int>(headers.size()), false,
                                         Imf::globalThreadCount());
            for (std::size_t k = 0; k < parts.size(); ++k) {
                Imf::OutputPart part(out, static_cast<int>(k));
                writeRows(part, parts[k], half, stats);
            }
        }
        // The destructors above wrote the offset tables; their failures are in fd.
    } catch (const std::exception& e) {
        return writeFailure(fd, e.what());
    }
    if (fd.failure()) return writeFailure(fd, "");
    return okStatus();
}

Status writeExrTiled(CheckedFd& fd, const std::vector<EncodePart>& levels, bool half, int threads, WriteStats& stats) {
    try {
        const Imf::Compression c = compressionFor(levels, half);
        ScopedExrThreads pool(writeThreads(c, threads));
        FdOStream os(fd);
        Imf::Header h = makeHeader(levels.front(), half, false, c);
        h.setTileDescription(Imf::TileDescription(kExrTileSize, kExrTileSize, Imf::MIPMAP_LEVELS, Imf::ROUND_DOWN));
        Imf::TiledOutputFile out(os, h, Imf::globalThreadCount());
        if (out.numLevels() != static_cast<int>(levels.size()))
            return makeError("OpenEXR's MIP pyramid has " + std::to_string(out.numLevels()) + " levels, not " +
                             std::to_string(levels.size()));
        for (int k = 0; k < out.numLevels(); ++k) {
            const EncodePart& p = levels[static_cast<std::size_t>(k)];
            if (p.view.width != out.levelWidth(k) || p.view.height != out.levelHeight(k))
                return makeError("level " + std::to_string(k) + " is " + std::to_string(p.view.width) + " x " +
                                 std::to_string(p.view.height) + ", OpenEXR's is " + std::to_string(out.levelWidth(k)) +
                                 " x " + std::to_string(out.levelHeight(k)));
            // whole rows of tiles per chunk
            const int rows = (chunkRows(p.view.width * p.view.channels * 4) + kExrTileSize - 1) / kExrTileSize * kExrTileSize;
            writeRowChunks(out, p, half, rows, stats, [&](int y, int n) {
                out.writeTiles(0, out.numXTiles(k) - 1, y / kExrTileSize, (y + n - 1) / kExrTileSize, k);
            });
        }
    } catch (const std::exception& e) {
        return writeFailure(fd, e.what());
    }
    if (fd.failure()) return writeFailure(fd, "");
    return okStatus();
}

}  // namespace ibl::detail
