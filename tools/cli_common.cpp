// Shared helpers of the `ibl` subcommands (see cli_common.h).
#include "cli_common.h"

#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <system_error>

namespace ibl::cli {
namespace fs = std::filesystem;

namespace {
std::string gCommandName = "ibl";
std::string gCommandLine;

std::string_view trim(std::string_view s) {
    while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
    while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
    return s;
}

std::optional<double> toDouble(std::string_view s) {
    s = trim(s);
    if (!s.empty() && s.front() == '+') s.remove_prefix(1);
    if (s.empty()) return std::nullopt;
    double x = 0;
    auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), x);
    if (ec != std::errc() || end != s.data() + s.size()) return std::nullopt;
    return x;
}

std::string shellQuote(const std::string& arg) {
    static const std::string_view safe =
        "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_./:=,+-%@";
    if (!arg.empty() && arg.find_first_not_of(safe) == std::string::npos) return arg;
    std::string q = "'";
    for (char c : arg) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
    return q + "'";
}

std::string extensionOf(const std::string& path) {
    std::string ext = fs::path(path).extension().string();
    for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return ext;
}
}  // namespace

void usageError(const std::string& message) { throw CliError(kExitUsage, message); }
void inputError(const std::string& message) { throw CliError(kExitFailure, message); }

void check(const Status& s, int exitCode, const std::string& prefix) {
    if (!s) throw CliError(exitCode, prefix.empty() ? s.error().message : prefix + ": " + s.error().message);
}

void warn(const std::string& message) {
    std::fprintf(stderr, "%s: warning: %s\n", gCommandName.c_str(), message.c_str());
}
void setCommandName(std::string name) { gCommandName = std::move(name); }
const std::string& commandName() { return gCommandName; }

void setCommandLine(int argc, char** argv) {
    gCommandLine.clear();
    for (int k = 0; k < argc; ++k) {
        if (k) gCommandLine += ' ';
        gCommandLine += k == 0 ? std::string("ibl") : shellQuote(argv[k]);
    }
}
const std::string& commandLine() { return gCommandLine; }

// ---- option values ----

Layout parseLayoutOption(const std::string& option, const std::string& text) {
    if (auto l = parseLayout(text)) return *l;
    usageError(option + ": unknown layout '" + text + "' (expected one of: " + layoutNameList() + ")");
}

FileFormat parseFormatOption(const std::string& text) {
    auto f = parseFileFormat(text);
    if (!f || *f == FileFormat::automatic) usageError("--format: unknown format '" + text + "' (expected " + enumNameList(kFileFormatNames, ", ", " or ") + ")");
    return *f;
}

FileFormat outputFormat(const std::string& path, const std::string& formatOption) {
    if (path.empty()) usageError("OUT: the output file name is empty");
    const std::optional<FileFormat> named = formatOfExtension(path);
    if (!formatOption.empty()) {
        const FileFormat f = parseFormatOption(formatOption);
        const auto family = [](FileFormat x) {
            return x == FileFormat::exrHalf ? FileFormat::exr : x == FileFormat::png16 ? FileFormat::png : x;
        };
        if (named && family(*named) != family(f))
            usageError(path + ": --format " + formatOption + " contradicts the extension '" + extensionOf(path) +
                       "', which names " + enumName(kFileFormatNames, *named) + "; nothing written");
        return f;
    }
    if (named) return *named;
    usageError(path + ": cannot tell the output format from the extension '" + extensionOf(path) +
               "' (use .exr, .hdr, .png, .ktx, .ktx2 or .dds, or give --format " +
               enumNameList(kFileFormatNames, "|", "|") + ")");
}

Layout outputLayoutOption(const std::string& path, FileFormat format, const std::string& to,
                          std::optional<Layout> fallback) {
    if (isGpuContainer(format)) {
        if (!to.empty() && parseLayoutOption("--to", to) != Layout::vstrip)
            usageError(path + ": a " + enumName(kFileFormatNames, format) +
                       " file holds a cube map in its own face order; --to " + to +
                       " does not apply (leave --to out)");
        return Layout::vstrip;
    }
    if (to.empty()) {
        if (!fallback) usageError("--to is required (the output layout: " + layoutNameList() + ")");
        return *fallback;
    }
    return parseLayoutOption("--to", to);
}

void addPixelFormatOption(CLI::App& sub, std::string& pixelFormat) {
    sub.add_option("--pixel-format", pixelFormat,
                   "texels of a .ktx, .ktx2 or .dds output: " + enumNameList(kPixelFormatNames, ", ", " or ") +
                       " (default rgba16f; rgbm: value = rgb * a * 16, rgbd: value = rgb / a, up to 255; DDS: "
                       "rgba16f, rgba32f or r11g11b10f)")
        ->type_name("FORMAT");
}

PixelFormat parsePixelFormatOption(const std::string& text, FileFormat format) {
    if (text.empty()) return PixelFormat::rgba16f;
    auto f = parsePixelFormat(text);
    if (!f) usageError("--pixel-format: unknown format '" + text + "' (expected " +
                       enumNameList(kPixelFormatNames, ", ", " or ") + ")");
    if (!isGpuContainer(format))
        usageError("--pixel-format applies only to .ktx, .ktx2 and .dds outputs (EXR: --format exr|exr-half)");
    if (format == FileFormat::dds && !pixelFormatRow(*f).dds)
        usageError("--pixel-format " + text + ": DDS holds rgba16f, rgba32f or r11g11b10f (use .ktx or .ktx2)");
    return *f;
}

bool isHalfFormat(FileFormat f) { return f == FileFormat::exrHalf; }

void addTiledOption(CLI::App& sub, bool& tiled) {
    sub.add_flag("--tiled", tiled,
                 "EXR: one tiled MIP-mapped file (OpenEXR MIPMAP_LEVELS, ROUND_DOWN, 64 x 64 tiles, envmap set; "
                 "latlong or vstrip); levels below the chain (all but level 0 without --mips) are solid-angle "
                 "averages");
}

void checkTiledOption(bool tiled, const std::string& out, FileFormat format, Layout to) {
    if (!tiled) return;
    if (format != FileFormat::exr && format != FileFormat::exrHalf)
        usageError("--tiled applies only to EXR outputs (a tiled MIP-mapped EXR), not " +
                   std::string(enumName(kFileFormatNames, format)));
    if (to != Layout::latlong && to != Layout::vstrip)
        usageError(std::string("--tiled: a tiled MIP-mapped EXR holds a latlong or a vstrip (OpenEXR's envmap latlong "
                               "and cube), not ") + layoutName(to));
    if (out.find("%d") != std::string::npos)
        usageError("--tiled writes every level into one file: OUT takes no %d");
}

void addPartOption(CLI::App& sub, int& part) {
    sub.add_option("--part,--level", part,
                   "part of a multi-part input to read, from 0 (default 0; --level: the same, for a mip chain)")
        ->type_name("N");
}

double parseExposureOption(const std::string& text, FileFormat format) {
    if (text.empty()) return 0.0;
    if (format != FileFormat::png) usageError("--exposure applies only to PNG output");
    return parseNumberOption("--exposure", text);
}

long long parseSizeOption(const std::string& option, const std::string& text) {
    std::string_view s = trim(text);
    long long n = 0;
    auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), n);
    if (ec == std::errc() && end == s.data() + s.size() && !s.empty()) return n;
    // Integral values in scientific notation ("4e9"); 9.2e18 keeps the cast defined.
    if (auto x = toDouble(s); x && std::isfinite(*x) && std::trunc(*x) == *x && std::fabs(*x) < 9.2e18)
        return static_cast<long long>(*x);
    usageError(option + ": '" + text + "' is not a whole number");
}

double parseNumberOption(const std::string& option, const std::string& text) {
    auto x = toDouble(text);
    if (!x || !std::isfinite(*x)) usageError(option + ": '" + text + "' is not a finite number");
    return *x;
}

double parseFractionOption(const std::string& option, const std::string& text) {
    std::string t = text;
    const bool percent = !t.empty() && t.back() == '%';
    if (percent) t.pop_back();
    const double v = parseNumberOption(option, t) * (percent ? 0.01 : 1.0);
    if (!(v > 0 && v < 1)) usageError(option + " must be in (0, 1) (or (0%, 100%)), not " + text);
    return v;
}

std::vector<double> parseNumberList(const std::string& option, const std::string& text) {
    std::vector<double> values;
    std::string_view rest = text;
    while (true) {
        std::size_t comma = rest.find(',');
        std::string_view item = rest.substr(0, comma);
        auto x = toDouble(item);
        if (!x || !std::isfinite(*x))
            usageError(option + ": '" + std::string(trim(item)) + "' in '" + text + "' is not a finite number");
        values.push_back(*x);
        if (comma == std::string_view::npos) break;
        rest.remove_prefix(comma + 1);
    }
    return values;
}

Rgb parseRgbOption(const std::string& option, const std::string& text) {
    std::vector<double> v = parseNumberList(option, text);
    if (v.size() == 1) return {v[0], v[0], v[0]};
    if (v.size() == 3) return {v[0], v[1], v[2]};
    usageError(option + ": expected r,g,b or one number, got '" + text + "'");
}

dvec3 parseVec3Option(const std::string& option, const std::string& text) {
    std::vector<double> v = parseNumberList(option, text);
    if (v.size() != 3) usageError(option + ": expected x,y,z, got '" + text + "'");
    dvec3 d{v[0], v[1], v[2]};
    if (d.x == 0 && d.y == 0 && d.z == 0) usageError(option + ": the direction must not be zero");
    return d;
}

// ---- files ----

bool hasFacePattern(const std::string& path) { return path.find("%s") != std::string::npos; }

std::vector<std::string> probeFiles(const std::string& path, Layout layout) {
    if (layout != Layout::faces) return {path};
    std::vector<std::string> files;
    std::size_t at = path.find("%s");
    if (at == std::string::npos) return {path};
    for (int f = 0; f < kCubeFaceCount; ++f)
        files.push_back(path.substr(0, at) + cubeFaceName(f) + path.substr(at + 2));
    return files;
}

void checkNotSameFile(const std::string& in, Layout inLayout, const std::string& out, Layout outLayout) {
    for (const std::string& i : probeFiles(in, inLayout))
        for (const std::string& o : probeFiles(out, outLayout)) {
            std::error_code ec;
            if (fs::equivalent(i, o, ec) && !ec)
                usageError(o + ": is the input file; refusing to overwrite it");
        }
}

void checkOutputFolder(const std::string& out, Layout outLayout, int mipLevels) {
    if (out.empty()) usageError("OUT: the output file name is empty");
    const bool faces = outLayout == Layout::faces;
    const bool levels = mipLevels > 0;
    if (faces && !hasFacePattern(out))
        usageError(out + ": a faces output needs a name pattern with %s (replaced by px nx py ny pz nz)");
    check(checkOutputPattern(out, faces, levels), kExitUsage);
    std::vector<std::string> names;
    if (levels && out.find("%d") != std::string::npos) {
        for (int k = 0; k < mipLevels; ++k) names.push_back(mipLevelPath(out, k));
    } else {
        names.push_back(out);
    }
    for (const std::string& name : names)
        for (const std::string& o : probeFiles(name, outLayout)) {
            fs::path parent = fs::path(o).parent_path();
            if (parent.empty()) parent = ".";
            std::error_code ec;
            if (!fs::is_directory(parent, ec)) inputError(o + ": the folder '" + parent.string() + "' does not exist");
            if (fs::is_directory(o, ec)) inputError(o + ": is a folder");
            const std::string target = unwrap(outputTarget(o));
            parent = fs::path(target).parent_path();
            if (parent.empty()) parent = ".";
            if (::access(parent.c_str(), W_OK) != 0)
                inputError(o + ": the folder '" + parent.string() + "' is not writable");
        }
}

void flushStdout() {
    errno = 0;
    if (std::fflush(stdout) == 0 && !std::ferror(stdout)) return;
    const int e = errno;
    std::clearerr(stdout);
    inputError(std::string("cannot write to standard output") + (e ? std::string(" (") + std::strerror(e) + ")" : ""));
}

namespace {
constexpr int kCleanupSignals[] = {SIGINT, SIGTERM, SIGHUP, SIGXFSZ};

// Async-signal-safe: unlink() in removeWriteTemporaries, then raise(). With
// SA_RESETHAND the action is already the default one; the raised signal is
// blocked until the handler returns, then ends the process as the original
// would have (the shell sees 128 + signal).
void onFatalSignal(int sig) {
    const int saved = errno;
    ibl::removeWriteTemporaries();
    ::raise(sig);
    errno = saved;
}
}  // namespace

void installSignalCleanup() {
    for (int sig : kCleanupSignals) {
        struct sigaction old {};
        if (::sigaction(sig, nullptr, &old) != 0 || old.sa_handler == SIG_IGN) continue;
        struct sigaction sa {};
        sa.sa_handler = onFatalSignal;
        sigemptyset(&sa.sa_mask);
        sa.sa_flags = SA_RESETHAND;
        ::sigaction(sig, &sa, nullptr);
    }
}

// ---- progress ----

Progress::Progress(std::string label, bool quiet)
    : label_(std::move(label)), enabled_(!quiet && ::isatty(2) == 1), start_(Clock::now()), last_(start_) {}

Progress::~Progress() { finish(); }

std::function<void(double)> Progress::callback() {
    if (!enabled_) return {};
    return [this](double f) { update(f); };
}

void Progress::update(double fraction) {
    if (!enabled_) return;
    std::unique_lock lock(mutex_, std::try_to_lock);
    if (!lock.owns_lock()) return;  // another thread is printing; skip this update
    Clock::time_point now = Clock::now();
    if (now - start_ < std::chrono::seconds(1)) return;
    if (shown_ && now - last_ < std::chrono::milliseconds(100)) return;
    last_ = now;
    shown_ = true;
    const double f = std::clamp(fraction, 0.0, 1.0);
    const int percent = static_cast<int>(f * 100.0);
    // a 20-cell bar and the time left at the mean rate so far
    char bar[21];
    const int cells = static_cast<int>(f * 20.0);
    for (int k = 0; k < 20; ++k) bar[k] = k < cells ? '#' : '.';
    bar[20] = '\0';
    const double elapsed = std::chrono::duration<double>(now - start_).count();
    char left[32] = "";
    if (f > 0.01) {
        const long s = std::lround(elapsed * (1.0 - f) / f);
        std::snprintf(left, sizeof left, ", %ld:%02ld left", s / 60, s % 60);
    }
    std::fprintf(stderr, "\r%s [%s] %3d%%%s   ", label_.c_str(), bar, percent, left);
    std::fflush(stderr);
}

void Progress::finish() {
    std::lock_guard lock(mutex_);
    if (!shown_) return;
    std::fprintf(stderr, "\r%*s\r", static_cast<int>(label_.size()) + 48, "");
    std::fflush(stderr);
    shown_ = false;
}

std::string matrixText(const dmat3& m) {
    std::string s;
    for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) {
            char buf[32];
            std::snprintf(buf, sizeof buf, "%s%.9g", s.empty() ? "" : " ", m[c][r]);  // glm: m[col][row]
            s += buf;
        }
    return s;
}

}  // namespace ibl::cli
