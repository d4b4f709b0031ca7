// Probe image I/O (see io.h for the contract): the checks before a read,
// the memory budget, colour (OpenColorIO), temporary files and renames.
// Files are turned into pixels and back by the codecs of codec.h: OpenEXR
// (exr_codec.cpp) for EXR, the OpenImageIO plugin for every other format,
// opened here on first use.
//
// Every file is written under a temporary name in the target folder and
// renamed into place (rename() is atomic within one file system), so a
// failure never leaves a partial file or clobbers an existing one. The
// codecs write through CheckedFd on our own descriptor, so every short
// write (full disk, file size limit) is seen even where a format's library
// ignores it.
#include "ibl/io.h"

#include <dlfcn.h>
#include <fcntl.h>
#include <limits.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cassert>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <functional>
#include <mutex>
#include <random>
#include <thread>

#include "codec.h"
#include "color.h"
#include "header_sizes.h"
#include "ibl/memory.h"

#ifndef IBL_OIIO_PLUGIN_BUILD_PATH
#define IBL_OIIO_PLUGIN_BUILD_PATH ""
#endif
#ifndef IBL_OIIO_PLUGIN_INSTALL_PATH
#define IBL_OIIO_PLUGIN_INSTALL_PATH ""
#endif

namespace ibl {
namespace {

namespace fs = std::filesystem;
// ---- common helpers ---------------------------------------------------------

// glibc serves allocations above its mmap threshold (128 KB at start) with
// a fresh mmap each time, until the first such block is freed: then the
// threshold rises to that block's size (up to 32 MB) and freed memory is
// kept for reuse. OpenEXR's PIZ and ZIP coders allocate and free ~0.5-4 MB
// buffers per block, so before that first free every block pays fresh page
// faults; on the project VMs a fault costs ~20 us, and a process whose first
// EXR operation is a PIZ write took 1.8 s instead of 0.65 s (57,000 faults
// instead of 1,900; ZIPS: 9.3 s instead of 0.65 s). Allocating and freeing
// one 16 MB block puts glibc in the state it reaches by itself after its
// first large free; nothing is tuned permanently (no mallopt).
void warmUpAllocator() {
#ifdef __GLIBC__
    void* block = std::malloc(std::size_t(16) << 20);
    if (block) {
        static_cast<volatile char*>(block)[0] = 0;  // keep the pair from being elided
        std::free(block);
    }
#endif
}

// Once per process, before the first read or write (no setting is changed).
void ensureIoSetup() {
    static std::once_flag once;
    std::call_once(once, [] { warmUpAllocator(); });
}

using detail::fileError;
using detail::oneLine;
using detail::lowerCase;

// Replaces every "%s" of a faces pattern by the face name.
std::string facePath(const std::string& pattern, int face) {
    std::string out = pattern;
    for (std::size_t p = out.find("%s"); p != std::string::npos; p = out.find("%s", p))
        out.replace(p, 2, cubeFaceName(face));
    return out;
}

Status checkFacesPattern(const std::string& pattern) {
    if (pattern.find("%s") == std::string::npos)
        return fileError(pattern, "the faces layout needs a file name pattern with %s (replaced by px nx py ny pz nz)");
    return okStatus();
}

// ---- reading ----------------------------------------------------------------

Status checkReadable(const std::string& path) {
    std::error_code ec;
    const fs::file_status st = fs::status(path, ec);
    if (!fs::exists(st)) return fileError(path, "no such file");
    if (fs::is_directory(st)) return fileError(path, "is a folder, not an image file");
    // FIFOs and devices could block forever inside a reader.
    if (!fs::is_regular_file(st)) return fileError(path, "not a regular file");
    if (fs::file_size(path, ec) == 0 && !ec) return fileError(path, "empty file (0 bytes)");
    return okStatus();
}
// The largest ratio of decoded (native) bytes to file bytes a format's
// coder can reach, 0 when it has no useful bound (DWA, JPEG, LZW: a run of
// constant blocks costs almost nothing). From the coders' limits: deflate
// (zip, zips, PNG, TIFF deflate) at most 1032:1; EXR RLE 64:1 (a run of 128
// bytes in 2); pxr24 deflates 24 of each 32 bits; B44A stores a flat 4 x 4
// half block in 3 bytes of 32; PIZ (wavelet + Huffman with 8-bit run
// lengths) is taken with a wide margin over its ~450:1; Radiance RGBE is 4
// bytes per pixel decoded to 12, run-length coded at most 64:1. Measured on
// constant 2048 x 1024 images: zip 800, pxr24 565, piz 280, rle 58, b44a
// 10.7, float zip 902, PNG 847, HDR 61.
struct CoderBound {
    const char* format;       // OpenImageIO format name
    const char* compression;  // its "compression" attribute ("" = any)
    double maxRatio;          // 0: no bound
    int linesPerChunk;        // EXR scanline chunk height (0: not EXR)
};
constexpr CoderBound kCoderBounds[] = {
    {"openexr", "none", 1.0, 1},   {"openexr", "rle", 65.0, 1},     {"openexr", "zips", 1100.0, 1},
    {"openexr", "zip", 1100.0, 16}, {"openexr", "pxr24", 1500.0, 16}, {"openexr", "piz", 2000.0, 32},
    {"openexr", "b44", 11.0, 32},   {"openexr", "b44a", 11.0, 32},   {"openexr", "dwaa", 0.0, 32},
    {"openexr", "dwab", 0.0, 256},  {"png", "", 1100.0, 0},          {"hdr", "", 200.0, 0},
    {"tiff", "none", 1.0, 0},       {"tiff", "zip", 1100.0, 0},
};

// Checks what the header claims before any pixel buffer exists: the decoded
// float image against the memory budget, the native data against the file
// size and the coder's largest ratio, and for EXR the offset table and chunk
// headers (16 bytes per chunk) against the file size. A crafted 135 KB header
// claiming 32768 x 16384 is refused here instead of committing 6.4 GB.
Status checkClaimedSize(const std::string& path, const detail::ClaimedSize& spec) {
    const std::string claim = std::to_string(spec.width) + " x " + std::to_string(spec.height);
    std::error_code ec;
    const double fileBytes = static_cast<double>(fs::file_size(path, ec));
    if (ec) return fileError(path, "cannot tell the file size (" + ec.message() + ")");
    const std::string& format = spec.format;
    std::string compression = spec.compression;
    if (format == "openexr" && compression.empty()) compression = "none";
    // Formats and coders the table does not name (JPEG, camera RAW, ...):
    // 2000:1, above every bound measured or derived above (fuzz_probe: a
    // 955-byte file read as camera RAW claimed 28192 x 25970 and committed
    // 8.8 GB).
    const CoderBound* bound = nullptr;
    for (const CoderBound& b : kCoderBounds)
        if (format == b.format && (!*b.compression || compression == b.compression)) {
            bound = &b;
            break;
        }
    static constexpr CoderBound kUnknownCoder{"", "", 2000.0, 0};
    const CoderBound& b = bound ? *bound : kUnknownCoder;
    const double native = spec.nativeBytes;
    const std::string coder = compression == "none" ? std::string("uncompressed")
                              : compression.empty() ? format + "-coded"
                                                    : compression + "-compressed";
    if (b.maxRatio > 0 && native > fileBytes * b.maxRatio)
        return fileError(path, "the header claims " + claim + " pixels (" + byteSizeText(native) + " of " +
                                   coder + " data), more than a " + byteSizeText(fileBytes) +
                                   " file can hold; damaged or truncated");
    if (b.linesPerChunk > 0) {
        const double chunks = spec.tileWidth > 0
                                  ? std::ceil(double(spec.width) / spec.tileWidth) *
                                        std::ceil(double(spec.height) / std::max(1, spec.tileHeight))
                                  : std::ceil(double(spec.height) / b.linesPerChunk);
        if (chunks * 16.0 > fileBytes)
            return fileError(path, "the header claims " + claim + " pixels in " +
                                       std::to_string(static_cast<long long>(chunks)) +
                                       " chunks, whose offset table alone needs " + byteSizeText(chunks * 16.0) +
                                       ", more than the " + byteSizeText(fileBytes) + " file; damaged or truncated");
    }
    const double decoded = double(spec.width) * double(spec.height) * spec.channels * sizeof(float);
    return checkAllocation(decoded, path + ": the " + claim + " image (" + std::to_string(spec.channels) +
                                        " float channels)");
}

// The OpenImageIO plugin, opened once. Where it is looked for, in order:
// $IBL_OIIO_PLUGIN; <folder of the running program>/../<libdir>/ibl (an
// installed program); the build tree's copy; the install prefix's.
struct PluginState {
    const detail::OiioCodec* codec = nullptr;
    std::string error;
};

std::vector<std::string> pluginCandidates() {
    std::vector<std::string> out;
    if (const char* env = std::getenv("IBL_OIIO_PLUGIN"); env && *env) {
        out.emplace_back(env);
        return out;
    }
    std::error_code ec;
    const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
    if (!ec)
        for (const char* lib : {"lib", "lib64", "lib/x86_64-linux-gnu"})
            out.push_back((exe.parent_path().parent_path() / lib / "ibl" / "libibl_oiio.so").string());
    if (*IBL_OIIO_PLUGIN_BUILD_PATH) out.emplace_back(IBL_OIIO_PLUGIN_BUILD_PATH);
    if (*IBL_OIIO_PLUGIN_INSTALL_PATH) out.emplace_back(IBL_OIIO_PLUGIN_INSTALL_PATH);
    return out;
}

PluginState loadPlugin() {
    PluginState st;
    std::string tried;
    for (const std::string& path : pluginCandidates()) {
        if (::access(path.c_str(), R_OK) != 0) {
            tried += (tried.empty() ? "" : ", ") + path;
            continue;
        }
        void* handle = ::dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
        if (!handle) {
            const char* why = ::dlerror();
            st.error = path + ": cannot load the OpenImageIO plugin (" + (why ? why : "unknown error") + ")";
            return st;
        }
        using Entry = const detail::OiioCodec* (*)();
        auto entry = reinterpret_cast<Entry>(::dlsym(handle, "ibl_oiio_codec"));
        const detail::OiioCodec* codec = entry ? entry() : nullptr;
        if (!codec || codec->abi != detail::kOiioCodecAbi) {
            st.error = path + ": not the OpenImageIO plugin of this ibl (another version)";
            return st;
        }
        st.codec = codec;  // never closed: its code may be running in another thread
        return st;
    }
    st.error = "the OpenImageIO plugin libibl_oiio.so is not installed (looked for " + tried +
               "; $IBL_OIIO_PLUGIN names it)";
    return st;
}

}  // namespace

Result<const detail::OiioCodec*> detail::oiioCodec() {
    static const PluginState state = loadPlugin();
    if (!state.codec) return makeError(state.error);
    return state.codec;
}

namespace {

const detail::CodecHost kHost{&checkClaimedSize};

Result<LoadedImage> readImageUnguarded(const std::string& path, const ReadOptions& opt) {
    if (auto s = checkReadable(path); !s) return s.error();
    // Before OpenEXR or libpng sees the header: they allocate each
    // attribute or chunk at the size the file claims.
    if (auto problem = detail::exrAttributeSizeProblem(path)) return fileError(path, *problem);
    if (auto problem = detail::pngChunkSizeProblem(path)) return fileError(path, *problem);
    Result<detail::Decoded> decoded = makeError("");
    if (detail::isExrFile(path)) {
        decoded = detail::readExr(path, opt, kHost);
    } else if (detail::isGpuContainerFile(path)) {
        decoded = detail::readGpuContainer(path, opt, kHost);
    } else {
        auto codec = detail::oiioCodec();
        if (!codec) return fileError(path, "not an EXR file, and " + codec.error().message);
        decoded = (*codec)->read(path, opt, kHost);
    }
    if (!decoded) return decoded.error();
    LoadedImage out = std::move(decoded->loaded);
    if (decoded->integer) {
        // Integer data are display-encoded: decode to scene-linear.
        auto linearise = detail::ColorTransform::create(opt.colorspace, detail::sceneLinearColorspace());
        if (!linearise) return fileError(path, linearise.error().message);
        linearise->apply(out.image.pixels.data(), out.image.pixelCount(), out.image.channels);
        out.linearised = true;
    }
    return out;
}

// ---- writing: formats, folders, temporary files ------------------------------

using detail::ImageView;
using detail::WriteStats;

// What a written file says about its layout (all from WriteOptions::layout).
struct LayoutTags {
    std::string layout;         // "ibl:layout"; empty = no layout tags
    int faceSize = 0;           // "ibl:faceSize" for cube layouts
    std::string face;           // "ibl:face" for one file of a faces set
    const char* envmap = nullptr;  // OpenEXR's envmap attribute: "latlong", "cube" (EXR only)
};

WriteReport reportOf(const WriteStats& s) {
    WriteReport r;
    r.halfOverflow = s.halfOverflow;
    r.overflowLimit = s.overflowLimit;
    r.negativeClamped = s.negativeClamped;
    r.clippedEnergyFraction = s.totalAbs > 0.0 ? s.removedAbs / s.totalAbs : 0.0;
    r.ldrClipped = s.ldrClipped;
    r.alphaDropped = s.alphaDropped;
    return r;
}

Result<FileFormat> resolveFormat(const std::string& path, FileFormat requested) {
    const std::optional<FileFormat> named = formatOfExtension(path);
    const auto family = [](FileFormat f) {
        return f == FileFormat::exrHalf ? FileFormat::exr : f == FileFormat::png16 ? FileFormat::png : f;
    };
    if (requested != FileFormat::automatic) {
        if (named && family(*named) != family(requested))
            return fileError(path, std::string("the format ") + enumName(kFileFormatNames, requested) +
                                       " contradicts the extension '" + fs::path(path).extension().string() +
                                       "', which names " + enumName(kFileFormatNames, *named));
        return requested;
    }
    if (named) return *named;
    const std::string ext = lowerCase(fs::path(path).extension().string());
    return fileError(path, "cannot tell the output format from the extension '" + ext +
                               "' (use .exr, .hdr, .png, .ktx, .ktx2, .dds or a format: " +
                               enumNameList(kFileFormatNames) + ")");
}

// The OpenImageIO writer of a format that is not EXR.
const char* pluginName(FileFormat f) { return f == FileFormat::png || f == FileFormat::png16 ? "png" : "hdr"; }

bool isExr(FileFormat f) { return f == FileFormat::exr || f == FileFormat::exrHalf; }

constexpr const char* kEmptyOutputName = "the output file name is empty";

// What a non-regular file is, for messages.
const char* fileKind(mode_t mode) {
    if (S_ISDIR(mode)) return "a folder";
    if (S_ISCHR(mode)) return "a character device";
    if (S_ISBLK(mode)) return "a block device";
    if (S_ISFIFO(mode)) return "a FIFO";
    if (S_ISSOCK(mode)) return "a socket";
    if (S_ISLNK(mode)) return "a symbolic link";
    return "not a regular file";
}

// The folder a file name is in ("." for a bare name).
fs::path folderOf(const fs::path& p) { return p.parent_path().empty() ? fs::path(".") : p.parent_path(); }

// ---- the temporaries being written, for signal handlers ---------------------

// A fixed table (no allocation in the handler): state 0 free, 1 being
// filled, 2 holds a path the handler may unlink. std::atomic<int> is
// lock-free, so reading it in a handler is async-signal-safe. Constant-
// initialised (zero, in .bss): no start-up code touches its 1 MB (with a
// path left uninitialised, GCC zeroed each state at start-up, one page
// fault a slot: 256 of every command's ~800).
struct TempSlot {
    std::atomic<int> state{0};
    char path[PATH_MAX] = {};
};
constexpr int kTempSlots = 256;
constinit TempSlot gTempSlots[kTempSlots];

// The slot holding `path`, or -1 when the table is full or the name too long
// (the file is then left to the stale-temporary cleanup of a later run).
int registerTemp(const std::string& path) {
    if (path.size() >= PATH_MAX) return -1;
    for (int k = 0; k < kTempSlots; ++k) {
        int expected = 0;
        if (!gTempSlots[k].state.compare_exchange_strong(expected, 1)) continue;
        std::memcpy(gTempSlots[k].path, path.c_str(), path.size() + 1);
        gTempSlots[k].state.store(2, std::memory_order_release);
        return k;
    }
    return -1;
}

void unregisterTemp(int slot) {
    if (slot >= 0) gTempSlots[slot].state.store(0, std::memory_order_release);
}

}  // namespace

void removeWriteTemporaries() noexcept {
    for (TempSlot& s : gTempSlots)
        if (s.state.load(std::memory_order_acquire) == 2) ::unlink(s.path);
}

Result<std::string> outputTarget(const std::string& path) {
    if (path.empty()) return makeError(kEmptyOutputName);
    std::string target = path;
    struct stat st {};
    if (::lstat(path.c_str(), &st) == 0 && S_ISLNK(st.st_mode)) {
        // Followed to the file it names; that file is what gets replaced.
        std::error_code ec;
        const fs::path resolved = fs::canonical(path, ec);
        if (ec) return fileError(path, "is a symbolic link to a missing file (" + ec.message() + "); refusing to write through it");
        target = resolved.string();
        if (::stat(target.c_str(), &st) != 0 || !S_ISREG(st.st_mode))
            return fileError(path, "is a symbolic link to " + target + ", " + fileKind(st.st_mode) +
                                       "; only regular files are replaced");
        return target;
    }
    const fs::path folder = folderOf(fs::path(path));
    std::error_code ec;
    if (!fs::is_directory(folder, ec))
        return fileError(path, "output folder '" + folder.string() + "' does not exist");
    if (::lstat(path.c_str(), &st) == 0) {
        if (S_ISDIR(st.st_mode)) return fileError(path, "is a folder; cannot write an image over it");
        if (!S_ISREG(st.st_mode))
            return fileError(path, std::string("is ") + fileKind(st.st_mode) +
                                       ", not a regular file; only regular files are replaced");
    }
    return target;
}

Status checkOutputPattern(const std::string& path, bool faces, bool levels) {
    for (std::size_t p = path.find('%'); p != std::string::npos; p = path.find('%', p + 2)) {
        const char next = p + 1 < path.size() ? path[p + 1] : '\0';
        if (next == 's' && faces) continue;
        if (next == 'd' && levels) continue;
        const std::string seq = next ? path.substr(p, 2) : std::string("%");
        if (next == 's') return fileError(path, "'%s' (the face names) applies only to a faces output");
        if (next == 'd') return fileError(path, "'%d' (the level number) applies only to a mip chain written as one file per level");
        const char* allowed = faces && levels ? "only %s and %d are replaced; no widths, flags or literal %"
                              : faces         ? "only %s is replaced; no widths, flags or literal %"
                              : levels        ? "only %d is replaced; no widths, flags or literal %"
                                              : "this name takes no % sequences";
        return fileError(path, "unsupported '" + seq + "' in the file name (" + allowed + ")");
    }
    return okStatus();
}

namespace {

// True when `rest` (what follows ".<name>.tmp.") is "<pid>.<6 alnum>";
// sets pid.
bool parseTempSuffix(const std::string& rest, long& pid) {
    const std::size_t dot = rest.find('.');
    if (dot == 0 || dot == std::string::npos || dot > 10 || rest.size() != dot + 7) return false;
    pid = 0;
    for (std::size_t k = 0; k < dot; ++k) {
        if (!std::isdigit(static_cast<unsigned char>(rest[k]))) return false;
        pid = pid * 10 + (rest[k] - '0');
    }
    for (std::size_t k = dot + 1; k < rest.size(); ++k)
        if (!std::isalnum(static_cast<unsigned char>(rest[k]))) return false;
    return pid > 0;
}

// Removes the temporaries of `target` left by writers that died: the pid in
// the name is not a live process and no process holds the file's lock (io.h).
void removeStaleTemps(const fs::path& target) {
    const std::string prefix = "." + target.filename().string() + ".tmp.";
    std::error_code ec;
    for (fs::directory_iterator it(folderOf(target), ec), end; !ec && it != end; it.increment(ec)) {
        const std::string name = it->path().filename().string();
        long pid = 0;
        if (name.rfind(prefix, 0) != 0 || !parseTempSuffix(name.substr(prefix.size()), pid)) continue;
        if (pid > INT_MAX || ::kill(static_cast<pid_t>(pid), 0) == 0 || errno != ESRCH) continue;  // alive (or unknown)
        // O_NONBLOCK | O_NOFOLLOW: never wait on a FIFO, never follow a link.
        const int fd = ::open(it->path().c_str(), O_RDONLY | O_NONBLOCK | O_NOFOLLOW | O_CLOEXEC);
        if (fd < 0) continue;
        struct stat st {};
        if (::fstat(fd, &st) == 0 && S_ISREG(st.st_mode) && ::flock(fd, LOCK_EX | LOCK_NB) == 0)
            ::unlink(it->path().c_str());
        ::close(fd);
    }
}

// A uniquely named file ".<name>.tmp.<pid>.XXXXXX" next to the file it will
// replace, open and locked (flock) while it is written, listed for the signal
// handler; removed on destruction unless it was renamed onto its target.
class TempFile {
public:
    static Result<TempFile> create(const std::string& target);
    TempFile(TempFile&& o) noexcept
        : path_(std::exchange(o.path_, {})), fd_(std::exchange(o.fd_, -1)), slot_(std::exchange(o.slot_, -1)) {}
    TempFile& operator=(TempFile&&) = delete;
    ~TempFile() { discard(); }
    const std::string& path() const { return path_; }
    int fd() const { return fd_; }
    void discard() {
        closeFd();
        if (!path_.empty()) ::unlink(path_.c_str());
        path_.clear();
        unregisterTemp(std::exchange(slot_, -1));
    }
    // After the writer: fsync, a size of at least `bytesWritten` (> 0),
    // close. Errors have no file name.
    Status finish(std::uint64_t bytesWritten) {
        if (::fsync(fd_) != 0) return makeError(std::string("cannot flush the file to disk (") + std::strerror(errno) + ")");
        struct stat st {};
        if (::fstat(fd_, &st) != 0) return makeError(std::string("cannot check the written file (") + std::strerror(errno) + ")");
        if (bytesWritten == 0 || st.st_size == 0) return makeError("the writer produced an empty file");
        if (static_cast<std::uint64_t>(st.st_size) < bytesWritten)
            return makeError("the written file is " + std::to_string(st.st_size) + " bytes, " +
                             std::to_string(bytesWritten) + " were written");
        const int fd = std::exchange(fd_, -1);
        if (::close(fd) != 0) return makeError(std::string("cannot close the written file (") + std::strerror(errno) + ")");
        return okStatus();
    }
    Status renameTo(const std::string& target) {
        closeFd();
        std::error_code ec;
        fs::rename(path_, target, ec);
        if (ec) return fileError(target, "cannot rename the finished file into place (" + ec.message() + ")");
        path_.clear();
        unregisterTemp(std::exchange(slot_, -1));
        return okStatus();
    }

private:
    TempFile(std::string p, int fd, int slot) : path_(std::move(p)), fd_(fd), slot_(slot) {}
    void closeFd() {
        if (fd_ >= 0) ::close(std::exchange(fd_, -1));
    }
    std::string path_;
    int fd_ = -1;
    int slot_ = -1;
};

Result<TempFile> TempFile::create(const std::string& target) {
    std::error_code ec;
    const fs::path p = fs::absolute(target, ec);  // the signal handler may run after a chdir
    if (ec) return fileError(target, "cannot name a file in its folder (" + ec.message() + ")");
    removeStaleTemps(p);
    static std::atomic<unsigned> counter{0};
    std::mt19937_64 rng(std::random_device{}() ^ (static_cast<std::uint64_t>(::getpid()) << 32) ^
                        counter.fetch_add(1) ^
                        static_cast<std::uint64_t>(std::chrono::steady_clock::now().time_since_epoch().count()));
    constexpr char kAlnum[] = "abcdefghijklmnopqrstuvwxyz0123456789";
    int lastErrno = 0;
    for (int attempt = 0; attempt < 64; ++attempt) {
        std::string suffix(6, 'x');
        for (char& c : suffix) c = kAlnum[rng() % (sizeof(kAlnum) - 1)];
        // Appended piece by piece: GCC 12 warns falsely (-Wrestrict) on "." + str.
        std::string name(1, '.');
        name.append(p.filename().string()).append(".tmp.").append(std::to_string(::getpid())).append(".").append(suffix);
        const fs::path tmp = folderOf(p) / name;
        // Listed for the signal handler before the file exists: a signal
        // between open() and the listing would otherwise leave the file
        // behind (seen in CI). A signal before open() unlinks a name that
        // carries our pid, so it can only be ours or a dead process's.
        const int slot = registerTemp(tmp.string());
        // O_EXCL: never reuse another writer's file. Mode 0666 & ~umask, like
        // any new file (mkstemp would force 0600 on the final output).
        const int fd = ::open(tmp.c_str(), O_RDWR | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
        if (fd >= 0) {
            ::flock(fd, LOCK_EX | LOCK_NB);  // ours, just created: marks it owned (io.h)
            return TempFile(tmp.string(), fd, slot);
        }
        lastErrno = errno;
        unregisterTemp(slot);
        if (lastErrno != EEXIST) break;
    }
    return fileError(target, std::string("cannot create a file in its folder (") + std::strerror(lastErrno) + ")");
}

// ---- writing: pixels ---------------------------------------------------------

// PNG: scale by 2^exposure, encode scene-linear -> display through
// OpenColorIO, count colour values outside [0, 1] (NaN counts), quantise.
// Chunks of rows keep the float work buffer small; the bytes are a quarter
// of the image's size.
std::vector<std::uint8_t> encodePng(const ImageView& v, const detail::ColorTransform& encode, double exposure,
                                    WriteStats& stats) {
    const int rows = detail::chunkRows(v.width * v.channels);
    const std::size_t rowValues = static_cast<std::size_t>(v.width) * v.channels;
    const float scale = static_cast<float>(std::exp2(exposure));
    std::vector<float> work(rowValues * std::min(rows, v.height));
    std::vector<std::uint8_t> bytes(v.valueCount());
    for (int y = 0; y < v.height; y += rows) {
        const int y1 = std::min(v.height, y + rows);
        const std::size_t n = rowValues * (y1 - y);
        std::copy_n(v.row(y), n, work.data());
        if (scale != 1.0f)
            for (std::size_t k = 0; k < n; ++k)
                if (v.channels == 3 || k % 4 != 3) work[k] *= scale;
        encode.apply(work.data(), n / v.channels, v.channels);
        std::uint8_t* out = bytes.data() + rowValues * y;
        for (std::size_t k = 0; k < n; ++k) {
            float x = work[k];
            const bool alpha = v.channels == 4 && k % 4 == 3;
            if (!(x >= 0.0f && x <= 1.0f)) {
                if (!alpha) ++stats.ldrClipped;
                x = x > 1.0f ? 1.0f : (x >= 0.0f ? x : 0.0f);  // NaN -> 0
            }
            out[k] = static_cast<std::uint8_t>(std::lround(x * 255.0f));
        }
    }
    return bytes;
}
// png16: linear values to 16 bits, round(65535 x) of x clamped to [0, 1]
// (NaN to 0); colour values outside [0, 1] are counted.
std::vector<std::uint16_t> encodePng16(const ImageView& v, WriteStats& stats) {
    std::vector<std::uint16_t> words(v.valueCount());
    const float* in = v.row(0);
    for (std::size_t k = 0; k < words.size(); ++k) {
        float x = in[k];
        const bool alpha = v.channels == 4 && k % 4 == 3;
        if (!(x >= 0.0f && x <= 1.0f)) {
            if (!alpha) ++stats.ldrClipped;
            x = x > 1.0f ? 1.0f : (x >= 0.0f ? x : 0.0f);
        }
        words[k] = static_cast<std::uint16_t>(std::lround(x * 65535.0f));
    }
    return words;
}
// Attributes that describe a source file's encoding or our own layout tags:
// read metadata carries them, but writing them back would override this
// writer's choices (compression, envmap) or tag a converted probe with its
// source layout.
bool isReservedAttribute(const std::string& name) {
    static const char* const kExact[] = {"compression", "textureformat", "planarconfig", "wrapmodes",
                                         "ibl:layout",  "ibl:faceSize",  "ibl:face",     "ibl:conventions"};
    static const char* const kPrefix[] = {"oiio:", "openexr:", "png:", "tiff:", "jpeg:", "hdr:"};
    for (const char* e : kExact)
        if (name == e) return true;
    for (const char* p : kPrefix)
        if (name.starts_with(p)) return true;
    return false;
}
// One image of a file: a whole file, or one part of a multi-part EXR.
struct Part {
    ImageView view;
    std::size_t available = 0;  // values behind view.pixels
    WriteOptions opt;
    LayoutTags tags;
    std::string name;  // part name (multi-part EXR)
    bool mipTail = false;  // a tiled EXR level beyond the chain given (exrMipTail): no metadata of its own
};

// The string attributes a part's file gets: its metadata (less the reserved
// names) and its layout tags.
std::vector<std::pair<std::string, std::string>> attributesOf(const Part& p) {
    std::vector<std::pair<std::string, std::string>> out;
    for (const auto& [key, value] : p.opt.metadata)
        if (!isReservedAttribute(key)) out.emplace_back(key, value);
    if (!p.tags.layout.empty()) {
        out.emplace_back("ibl:layout", p.tags.layout);
        out.emplace_back("ibl:conventions", kConventionsVersion);
        if (p.tags.faceSize > 0) out.emplace_back("ibl:faceSize", std::to_string(p.tags.faceSize));
        if (!p.tags.face.empty()) out.emplace_back("ibl:face", p.tags.face);
    }
    return out;
}

// A GPU container of one image written without a layout is a 2D texture.
bool isTexture2d(const std::vector<Part>& parts) { return parts.size() == 1 && !parts.front().opt.layout; }

// The attributes of the levels of one file with one header (a GPU
// container, a tiled MIP-mapped EXR): level 0's, where a key whose value
// differs between levels is written per level as "<key>[<k>]". Levels
// beyond the chain (mipTail) have none of their own.
std::vector<std::pair<std::string, std::string>> mergedLevelAttributes(const std::vector<Part>& parts) {
    std::vector<std::vector<std::pair<std::string, std::string>>> levels;
    for (const Part& p : parts)
        if (!p.mipTail) levels.push_back(attributesOf(p));
    std::vector<std::pair<std::string, std::string>> out;
    for (const auto& [key, value] : levels.front()) {
        bool same = true;
        for (const auto& level : levels)
            same = same && std::find(level.begin(), level.end(), std::make_pair(key, value)) != level.end();
        if (same) {
            out.emplace_back(key, value);
            continue;
        }
        for (std::size_t k = 0; k < levels.size(); ++k)
            for (const auto& [lk, lv] : levels[k])
                if (lk == key) out.emplace_back(key + "[" + std::to_string(k) + "]", lv);
    }
    return out;
}

// The key/value data of a GPU container: the levels' attributes and the
// container's own description of its cube.
std::vector<std::pair<std::string, std::string>> containerKeyValues(const std::vector<Part>& parts) {
    std::vector<std::pair<std::string, std::string>> out = mergedLevelAttributes(parts);
    const PixelFormatRow& row = pixelFormatRow(parts.front().opt.pixelFormat);
    out.emplace_back("ibl:pixelFormat", std::string(enumName(kPixelFormatNames, row.format)) + " (" + row.description + ")");
    if (isTexture2d(parts)) return out;  // a data table: its own metadata describes it
    out.emplace_back("ibl:cubeFaces", "GL/Vulkan order +X -X +Y -Y +Z -Z, each face as ibl's (rows top down); "
                                      "the GL direction of ibl's direction (x, y, z) is (x, y, -z)");
    out.emplace_back("ibl:faceSize", std::to_string(parts.front().view.width));
    out.emplace_back("ibl:conventions", kConventionsVersion);
    return out;
}

// Checks the levels of a GPU container: cube maps (vstrip levels), level k
// of face size N >> k, a pixel format the container holds; or one image
// without a layout, a 2D texture.
Status checkContainer(const std::vector<Part>& parts, FileFormat fmt) {
    const PixelFormat pf = parts.front().opt.pixelFormat;
    if (fmt == FileFormat::dds && !pixelFormatRow(pf).dds)
        return makeError(std::string("DDS holds rgba16f, rgba32f or r11g11b10f, not ") + enumName(kPixelFormatNames, pf) +
                         " (use .ktx or .ktx2)");
    if (isTexture2d(parts)) return okStatus();
    const int n0 = parts.front().view.width;
    for (std::size_t k = 0; k < parts.size(); ++k) {
        const Part& p = parts[k];
        if (p.opt.layout != Layout::vstrip)
            return makeError(std::string("a ") + enumName(kFileFormatNames, fmt) +
                             " file holds a cube map: write it from a vstrip (got " +
                             (p.opt.layout ? layoutName(*p.opt.layout) : std::string("no layout")) + ")");
        if (p.view.width != std::max(1, n0 >> k) || p.view.height != 6 * p.view.width)
            return makeError("mip level " + std::to_string(k) + " has faces of " + std::to_string(p.view.width) +
                             ", not " + std::to_string(std::max(1, n0 >> k)) + " (level 0's " + std::to_string(n0) +
                             " halved " + std::to_string(k) + " times)");
    }
    if (parts.size() > 1 && (n0 >> (parts.size() - 1)) < 1)
        return makeError(std::to_string(parts.size()) + " mip levels for faces of " + std::to_string(n0));
    return okStatus();
}

// Writes the parts into the temporary file `tmp`; several parts make a
// multi-part EXR (unique part names, one display window: the first part's).
// Every write is checked (CheckedFd), then the file is flushed to disk and
// its size checked. Errors have no file name.
Status writePixels(TempFile& tmp, const std::vector<Part>& parts, FileFormat fmt,
                   const detail::ColorTransform* encode, WriteStats& stats) {
    // Radiance HDR has no alpha: the colour is written, the loss reported.
    auto fileChannels = [&](const Part& p) { return fmt == FileFormat::hdr ? 3 : p.view.channels; };
    std::vector<detail::EncodePart> encoded;
    for (const Part& p : parts) {
        stats.alphaDropped = stats.alphaDropped || fileChannels(p) < p.view.channels;
        detail::EncodePart e;
        e.view = p.view;
        e.fileChannels = fileChannels(p);
        e.attributes = attributesOf(p);
        e.envmap = p.tags.envmap;
        e.name = p.name;
        if (parts.size() > 1) {
            e.fullWidth = parts.front().view.width;
            e.fullHeight = parts.front().view.height;
        }
        encoded.push_back(std::move(e));
    }
    const WriteOptions& opt = parts.front().opt;
    detail::CheckedFd fd(tmp.fd());
    if (isGpuContainer(fmt)) {
        std::vector<ImageView> levels;
        for (const Part& p : parts) levels.push_back(p.view);
        stats.alphaDropped = levels.front().channels == 4 && !pixelFormatRow(opt.pixelFormat).hasAlpha;
        if (auto s = detail::writeGpuContainer(fd, fmt, opt.pixelFormat, levels, containerKeyValues(parts), stats,
                                               !isTexture2d(parts));
            !s)
            return s;
    } else if (isExr(fmt) && opt.exrTiled) {
        encoded.front().attributes = mergedLevelAttributes(parts);
        const std::size_t chain = std::count_if(parts.begin(), parts.end(), [](const Part& p) { return !p.mipTail; });
        if (chain < parts.size())
            encoded.front().attributes.emplace_back(
                "ibl:mipTail", "levels " + std::to_string(chain) + " to " + std::to_string(parts.size() - 1) +
                                   ": solid-angle averages of level " + std::to_string(chain - 1) +
                                   " (OpenEXR's ROUND_DOWN MIP pyramid runs down to 1 x 1)");
        if (auto s = detail::writeExrTiled(fd, encoded, fmt == FileFormat::exrHalf, opt.threads, stats); !s) return s;
    } else if (isExr(fmt)) {
        if (auto s = detail::writeExr(fd, encoded, fmt == FileFormat::exrHalf, opt.threads, stats); !s) return s;
    } else {
        auto codec = detail::oiioCodec();
        if (!codec) return codec.error();
        std::vector<std::uint8_t> bytes;
        std::vector<std::uint16_t> words;
        if (fmt == FileFormat::png) {
            bytes = encodePng(parts.front().view, *encode, opt.exposure, stats);
            encoded.front().bytes = bytes.data();
        }
        if (fmt == FileFormat::png16) {
            words = encodePng16(parts.front().view, stats);
            encoded.front().words = words.data();
        }
        if (auto s = (*codec)->write(fd, pluginName(fmt), encoded.front(), opt.displayColorspace, opt.threads); !s)
            return s;
    }
    if (fd.failure()) return makeError(std::string("cannot write (") + std::strerror(fd.failure()) + ")");
    return tmp.finish(fd.bytesReached());
}
Status checkView(const std::string& path, const ImageView& v, std::size_t available) {
    if (v.width <= 0 || v.height <= 0) return fileError(path, "cannot write an empty image");
    if (v.channels != 3 && v.channels != 4)
        return fileError(path, "images have 3 or 4 channels, not " + std::to_string(v.channels));
    if (available < v.valueCount()) return fileError(path, "image buffer is smaller than its size says");
    return okStatus();
}

// Validates everything, then writes the parts to a temporary file next to
// `path` (format and exposure from the first part). Nothing is created when
// validation fails.
Result<TempFile> writeTemp(const std::string& path, std::vector<Part> parts, WriteStats& stats) {
    for (const Part& p : parts)
        if (auto s = checkView(path, p.view, p.available); !s) return s.error();
    const WriteOptions& opt = parts.front().opt;
    auto fmt = resolveFormat(path, opt.format);
    if (!fmt) return fmt.error();
    if (opt.exposure != 0.0 && *fmt != FileFormat::png)
        return fileError(path, "exposure applies to PNG output only (HDR formats keep radiance as is)");
    if (opt.exrTiled && !isExr(*fmt))
        return fileError(path, std::string("tiled MIP-mapped output is EXR only, not ") + enumName(kFileFormatNames, *fmt));
    if (parts.size() > 1 && !isExr(*fmt) && !isGpuContainer(*fmt))
        return fileError(path, "only EXR, KTX, KTX 2 and DDS hold several images (parts, mip levels) in one file");
    if (isGpuContainer(*fmt)) {
        if (auto s = checkContainer(parts, *fmt); !s) return fileError(path, s.error().message);
        stats.overflowLimit = pixelFormatRow(opt.pixelFormat).largest;
        for (Part& p : parts) p.tags.layout.clear();  // the file is not a vstrip: containerKeyValues describes it
    }
    std::optional<detail::ColorTransform> encode;
    if (*fmt == FileFormat::png) {
        auto t = detail::ColorTransform::create(detail::sceneLinearColorspace(), opt.displayColorspace);
        if (!t) return fileError(path, t.error().message);
        encode = *t;
    }
    auto target = outputTarget(path);
    if (!target) return target.error();
    auto tmp = TempFile::create(*target);
    if (!tmp) return tmp.error();
    for (Part& p : parts)
        if (!isExr(*fmt) || !p.opt.envmapAttribute) p.tags.envmap = nullptr;
    if (auto s = writePixels(*tmp, parts, *fmt, encode ? &*encode : nullptr, stats); !s)
        return fileError(path, s.error().message);  // tmp removed by its destructor
    return std::move(*tmp);
}

Result<LayoutTags> layoutTags(const std::string& path, const Image& img, std::optional<Layout> layout) {
    LayoutTags tags;
    if (!layout) return tags;
    tags.layout = layoutName(*layout);
    if (*layout == Layout::faces) {
        // One file of a faces set (writeProbe writes the six).
        if (img.width != img.height) return fileError(path, "a faces file holds one square face");
        tags.faceSize = img.width;
        return tags;
    }
    if (auto s = checkLayoutSize(*layout, img.width, img.height); !s) return fileError(path, s.error().message);
    if (isCubeLayout(*layout)) tags.faceSize = cubeFaceSize(*layout, img.width, img.height);
    if (*layout == Layout::latlong) tags.envmap = "latlong";
    if (*layout == Layout::vstrip) tags.envmap = "cube";
    return tags;
}

ImageView viewOf(const Image& img) { return {img.width, img.height, img.channels, img.pixels.data()}; }

// A file to write: its path and its parts.
struct FileJob {
    std::string path;
    std::vector<Part> parts;
};

// The parts of a tiled MIP-mapped EXR (WriteOptions::exrTiled): the chain's
// levels, which must have OpenEXR's ROUND_DOWN sizes, then the levels
// OpenEXR needs beyond them, computed into `tail` (which the parts view).
Result<FileJob> tiledMipJob(const std::string& path, const std::vector<const Image*>& chain, Layout layout,
                            const std::function<WriteOptions(std::size_t)>& optOf, std::vector<Image>& tail) {
    if (layout != Layout::latlong && layout != Layout::vstrip)
        return fileError(path, std::string("a tiled MIP-mapped EXR holds a latlong or a vstrip (OpenEXR's envmap "
                                           "latlong and cube), not ") + layoutName(layout));
    const int w0 = chain.front()->width, h0 = chain.front()->height;
    const int count = detail::exrMipLevelCount(w0, h0);
    if (static_cast<int>(chain.size()) > count)
        return fileError(path, std::to_string(chain.size()) + " mip levels, but OpenEXR's pyramid of " +
                                   std::to_string(w0) + " x " + std::to_string(h0) + " has " + std::to_string(count));
    FileJob job{path, {}};
    for (std::size_t k = 0; k < chain.size(); ++k) {
        const Image& img = *chain[k];
        const auto [w, h] = detail::exrMipLevelSize(w0, h0, static_cast<int>(k));
        if (img.width != w || img.height != h)
            return fileError(path, "mip level " + std::to_string(k) + " is " + std::to_string(img.width) + " x " +
                                       std::to_string(img.height) + ", but OpenEXR's ROUND_DOWN level " +
                                       std::to_string(k) + " of " + std::to_string(w0) + " x " + std::to_string(h0) +
                                       " is " + std::to_string(w) + " x " + std::to_string(h) +
                                       "; a tiled MIP-mapped EXR needs level sizes that halve exactly (a size "
                                       "divisible by 2^" + std::to_string(chain.size() - 1) + ")");
        auto tags = layoutTags(path, img, layout);
        if (!tags) return tags.error();
        job.parts.push_back({viewOf(img), img.pixels.size(), optOf(k), *tags, {}});
    }
    tail = detail::exrMipTail(*chain.back(), layout, static_cast<int>(chain.size()) - 1, w0, h0);
    for (const Image& img : tail) job.parts.push_back({viewOf(img), img.pixels.size(), optOf(0), {}, {}, true});
    return job;
}

// Writes every file to a temporary name, then renames them all into place:
// all or nothing up to the renames.
Result<WriteReport> writeAll(const std::vector<FileJob>& jobs) {
    WriteStats stats;
    std::vector<TempFile> written;  // removed together on any failure
    for (const FileJob& job : jobs) {
        auto tmp = writeTemp(job.path, job.parts, stats);
        if (!tmp) return tmp.error();
        written.push_back(std::move(*tmp));
    }
    // Renames are the only step left; rename() fails for a folder in the
    // way and would replace a special file made meanwhile, so check the
    // targets again first to keep the set all-or-nothing.
    std::vector<std::string> targets;
    for (const FileJob& job : jobs) {
        auto target = outputTarget(job.path);
        if (!target) return target.error();
        targets.push_back(*target);
    }
    for (std::size_t k = 0; k < jobs.size(); ++k) {
        if (auto s = written[k].renameTo(targets[k]); !s) {
            if (k == 0) return s.error();
            return makeError(s.error().message + "; " + std::to_string(k) + " of " + std::to_string(jobs.size()) +
                             " files were already replaced");
        }
    }
    return reportOf(stats);
}

// The six face files of a vstrip image (pattern with %s).
Status addFaceJobs(const std::string& pattern, const Image& img, const WriteOptions& opt, std::vector<FileJob>& jobs) {
    if (auto s = checkFacesPattern(pattern); !s) return s;
    if (auto s = checkOutputPattern(pattern, true, false); !s) return s;
    if (auto s = checkLayoutSize(Layout::vstrip, img.width, img.height); !s)
        return fileError(pattern, "faces are written from a vstrip image: " + s.error().message);
    if (auto s = checkView(pattern, viewOf(img), img.pixels.size()); !s) return s;
    const int n = img.width;
    WriteOptions faceOpt = opt;
    faceOpt.layout = Layout::faces;
    for (int f = 0; f < kCubeFaceCount; ++f) {
        const ImageView face{n, n, img.channels, img.row(f * n)};
        LayoutTags tags{layoutName(Layout::faces), n, cubeFaceName(f), nullptr};
        jobs.push_back({facePath(pattern, f), {Part{face, face.valueCount(), faceOpt, tags, {}}}});
    }
    return okStatus();
}

// One file (or six faces) of a probe.
Status addProbeJobs(const std::string& path, const Image& img, Layout layout, const WriteOptions& opt,
                    std::vector<FileJob>& jobs) {
    if (layout == Layout::faces) return addFaceJobs(path, img, opt, jobs);
    WriteOptions o = opt;
    o.layout = layout;
    auto tags = layoutTags(path, img, layout);
    if (!tags) return tags.error();
    jobs.push_back({path, {Part{viewOf(img), img.pixels.size(), o, *tags, {}}}});
    return okStatus();
}

}  // namespace

// ---- public API -------------------------------------------------------------

Result<LoadedImage> readImage(const std::string& path, const ReadOptions& opt) {
    ensureIoSetup();
    try {
        return readImageUnguarded(path, opt);
    } catch (const std::bad_alloc&) {
        return fileError(path, "out of memory reading the image");
    } catch (const std::exception& e) {
        return fileError(path, std::string("cannot read (") + e.what() + ")");
    }
}

Result<LoadedImage> readProbe(const std::string& path, std::optional<Layout> layoutHint, const ReadOptions& opt) {
    if (!layoutHint || *layoutHint != Layout::faces) return readImage(path, opt);
    if (auto s = checkFacesPattern(path); !s) return s.error();
    LoadedImage strip;
    int n = 0;
    for (int f = 0; f < kCubeFaceCount; ++f) {
        const std::string name = facePath(path, f);
        auto face = readImage(name, opt);
        if (!face) return face.error();
        const Image& img = face->image;
        if (img.width != img.height)
            return fileError(name, "cube face is not square (" + std::to_string(img.width) + " x " +
                                       std::to_string(img.height) + ")");
        if (f == 0) {
            n = img.width;
            // The set is described by its first face (metadata, format, bits).
            strip.metadata = face->metadata;
            strip.iblLayout = face->iblLayout;
            strip.format = face->format;
            strip.bitsPerChannel = face->bitsPerChannel;
            strip.linearised = face->linearised;
            strip.image.allocateForOverwrite(n, kCubeFaceCount * n, img.channels);  // every face is copied in
        } else if (img.width != n) {
            return fileError(name, "cube face is " + std::to_string(img.width) + " x " + std::to_string(img.width) +
                                       ", the " + cubeFaceName(0) + " face is " + std::to_string(n) + " x " +
                                       std::to_string(n));
        }
        // Faces with and without alpha mix: widen to RGBA, opaque where absent.
        if (img.channels == 4 && strip.image.channels == 3) {
            Image wide(n, kCubeFaceCount * n, 4, 1.0f);
            for (std::size_t p = 0; p < wide.pixelCount(); ++p)
                std::copy_n(strip.image.pixels.data() + 3 * p, 3, wide.pixels.data() + 4 * p);
            strip.image = std::move(wide);
        }
        float* dst = strip.image.row(f * n);
        const int ch = strip.image.channels;
        for (std::size_t p = 0; p < img.pixelCount(); ++p) {
            std::copy_n(img.pixels.data() + p * img.channels, 3, dst + p * ch);
            if (ch == 4) dst[p * ch + 3] = img.channels == 4 ? img.pixels[p * 4 + 3] : 1.0f;
        }
    }
    return strip;
}

std::optional<FileFormat> formatOfExtension(const std::string& path) {
    const std::string ext = lowerCase(fs::path(path).extension().string());
    if (ext == ".exr") return FileFormat::exr;
    if (ext == ".hdr" || ext == ".rgbe" || ext == ".pic") return FileFormat::hdr;
    if (ext == ".png") return FileFormat::png;
    if (ext == ".ktx") return FileFormat::ktx;
    if (ext == ".ktx2") return FileFormat::ktx2;
    if (ext == ".dds") return FileFormat::dds;
    return std::nullopt;
}

bool isGpuContainer(FileFormat f) { return f == FileFormat::ktx || f == FileFormat::ktx2 || f == FileFormat::dds; }

std::optional<FileFormat> parseFileFormat(std::string_view name) {
    return parseEnum(kFileFormatNames, lowerCase(std::string(name)));
}

Result<WriteReport> writeImage(const std::string& path, const Image& img, const WriteOptions& opt) {
    if (path.empty()) return makeError(kEmptyOutputName);
    ensureIoSetup();
    try {
        if (opt.exrTiled) {
            if (!opt.layout) return fileError(path, "a tiled MIP-mapped EXR is written from a probe (a layout)");
            std::vector<Image> tail;
            auto job = tiledMipJob(path, {&img}, *opt.layout, [&](std::size_t) { return opt; }, tail);
            if (!job) return job.error();
            return writeAll({std::move(*job)});
        }
        auto tags = layoutTags(path, img, opt.layout);
        if (!tags) return tags.error();
        return writeAll({FileJob{path, {Part{viewOf(img), img.pixels.size(), opt, *tags, {}}}}});
    } catch (const std::bad_alloc&) {
        return fileError(path, "out of memory writing the image");
    } catch (const std::exception& e) {
        return fileError(path, std::string("cannot write (") + e.what() + ")");
    }
}

Result<WriteReport> writeProbe(const std::string& path, const Image& img, Layout layout, const WriteOptions& opt) {
    if (path.empty()) return makeError(kEmptyOutputName);
    if (opt.exrTiled && layout == Layout::faces)
        return fileError(path, "a tiled MIP-mapped EXR holds a latlong or a vstrip, not faces");
    if (layout != Layout::faces) {
        WriteOptions o = opt;
        o.layout = layout;
        return writeImage(path, img, o);
    }
    ensureIoSetup();
    try {
        std::vector<FileJob> jobs;
        if (auto s = addFaceJobs(path, img, opt, jobs); !s) return s.error();
        return writeAll(jobs);
    } catch (const std::exception& e) {
        return fileError(path, std::string("cannot write (") + e.what() + ")");
    }
}

Status writeTextFile(const std::string& path, const std::string& text) {
    if (path.empty()) return makeError(kEmptyOutputName);
    auto target = outputTarget(path);
    if (!target) return target.error();
    auto tmp = TempFile::create(*target);
    if (!tmp) return tmp.error();
    detail::CheckedFd fd(tmp->fd());
    fd.pwrite(text.data(), text.size(), 0);
    if (fd.failure()) return fileError(path, std::string("cannot write (") + std::strerror(fd.failure()) + ")");
    if (auto s = tmp->finish(fd.bytesReached()); !s) return fileError(path, s.error().message);
    return tmp->renameTo(*target);
}

std::string mipLevelPath(const std::string& pattern, int level) {
    std::string out = pattern;
    const std::string number = std::to_string(level);
    for (std::size_t p = out.find("%d"); p != std::string::npos; p = out.find("%d", p + number.size()))
        out.replace(p, 2, number);
    return out;
}

Result<WriteReport> writeProbeMips(const std::string& path, const std::vector<Image>& levels, Layout layout,
                                   const WriteOptions& opt, const std::vector<Metadata>& levelMetadata) {
    if (path.empty()) return makeError(kEmptyOutputName);
    ensureIoSetup();
    try {
        if (levels.empty()) return fileError(path, "no mip levels to write");
        if (!levelMetadata.empty() && levelMetadata.size() != levels.size())
            return fileError(path, std::to_string(levelMetadata.size()) + " metadata sets for " +
                                       std::to_string(levels.size()) + " mip levels");
        auto optOf = [&](std::size_t k) {
            WriteOptions o = opt;
            o.layout = layout;
            if (!levelMetadata.empty())
                for (const auto& [key, value] : levelMetadata[k]) o.metadata[key] = value;
            return o;
        };
        if (path.find('%') != std::string::npos)
            if (auto s = checkOutputPattern(path, layout == Layout::faces, true); !s) return s.error();
        std::vector<FileJob> jobs;
        if (opt.exrTiled && path.find("%d") != std::string::npos)
            return fileError(path, "a tiled MIP-mapped EXR holds every level in one file: no %d in its name");
        if (path.find("%d") != std::string::npos) {
            for (std::size_t k = 0; k < levels.size(); ++k)
                if (auto s = addProbeJobs(mipLevelPath(path, static_cast<int>(k)), levels[k], layout, optOf(k), jobs); !s)
                    return s.error();
            return writeAll(jobs);
        }
        if (layout == Layout::faces)
            return fileError(path, "a faces mip chain needs a name with %d (one set of six faces per level)");
        auto fmt = resolveFormat(path, opt.format);
        if (!fmt) return fmt.error();
        if (!isExr(*fmt) && !isGpuContainer(*fmt))
            return fileError(path, "one file holds a mip chain only as EXR (one part per level), KTX, KTX 2 or DDS; "
                                   "use a name with %d for one file per level");
        if (opt.exrTiled) {
            std::vector<const Image*> chain;
            for (const Image& img : levels) chain.push_back(&img);
            std::vector<Image> tail;
            auto job = tiledMipJob(path, chain, layout, optOf, tail);
            if (!job) return job.error();
            return writeAll({std::move(*job)});
        }
        FileJob job{path, {}};
        for (std::size_t k = 0; k < levels.size(); ++k) {
            auto tags = layoutTags(path, levels[k], layout);
            if (!tags) return tags.error();
            job.parts.push_back({viewOf(levels[k]), levels[k].pixels.size(), optOf(k), *tags, "level" + std::to_string(k)});
        }
        return writeAll({job});
    } catch (const std::bad_alloc&) {
        return fileError(path, "out of memory writing the mip chain");
    } catch (const std::exception& e) {
        return fileError(path, std::string("cannot write (") + e.what() + ")");
    }
}

}  // namespace ibl

namespace ibl {

void drawLabels(Image& img, const std::vector<TextLabel>& labels) {
    if (labels.empty()) return;
    if (auto codec = detail::oiioCodec()) (*codec)->drawLabels(img, labels);
}

}  // namespace ibl
