// Shared helpers of the `ibl` subcommands: errors and exit codes, option
// parsing, progress, and the subcommand table.
//
// Error mechanism of the CLI layer: a subcommand throws CliError (exit code
// and one-line message); main() catches it and prints
// "ibl <subcommand>: <message>" on stderr. Library errors (Result<T>) are
// turned into CliError by unwrap().
#pragma once
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstdint>
#include <functional>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include <sys/resource.h>

#include <CLI/CLI.hpp>

#include "ibl/error.h"
#include "ibl/exec.h"
#include "ibl/io.h"
#include "ibl/layout.h"
#include "ibl/orient.h"
#include "ibl/synth.h"

namespace ibl::cli {

// Exit codes.
inline constexpr int kExitOk = 0;
inline constexpr int kExitFailure = 1;  // bad input, I/O failure, refused data
inline constexpr int kExitUsage = 2;    // bad command line

class CliError : public std::runtime_error {
public:
    CliError(int exitCode, const std::string& message) : std::runtime_error(message), exitCode_(exitCode) {}
    int exitCode() const { return exitCode_; }

private:
    int exitCode_;
};

// IBL_TIMING=1 prints the time of each phase on stderr (for benchmarks):
// "ibl <command>: <phase> <seconds> s".
// With the page faults of each phase (minor faults: first touches of fresh
// memory, ~10 us each on the project VM, so they show up in the times).
struct PhaseTimes {
    explicit PhaseTimes(const char* command) : command(command) {}
    const char* command;
    bool on = std::getenv("IBL_TIMING") != nullptr;
    std::chrono::steady_clock::time_point last = std::chrono::steady_clock::now();
    long lastFaults = faults();
    static long faults() {
        rusage u{};
        getrusage(RUSAGE_SELF, &u);
        return u.ru_minflt + u.ru_majflt;
    }
    void mark(const char* phase) {
        auto now = std::chrono::steady_clock::now();
        const long f = faults();
        if (on)
            std::fprintf(stderr, "ibl %s: %-8s %.3f s  %ld page faults\n", command, phase,
                         std::chrono::duration<double>(now - last).count(), f - lastFaults);
        last = now;
        lastFaults = f;
    }
};

[[noreturn]] void usageError(const std::string& message);
[[noreturn]] void inputError(const std::string& message);

// The value of r, or a CliError with its message (prefixed with `prefix` when
// not empty, e.g. the file name) and the exit code.
template <class T>
T unwrap(Result<T> r, int exitCode = kExitFailure, const std::string& prefix = {}) {
    if (!r) throw CliError(exitCode, prefix.empty() ? r.error().message : prefix + ": " + r.error().message);
    return std::move(r).value();
}
void check(const Status& s, int exitCode = kExitFailure, const std::string& prefix = {});

// A warning on stderr: "ibl <subcommand>: warning: <message>".
void warn(const std::string& message);
// The name of the running subcommand, for messages ("convert").
void setCommandName(std::string name);
const std::string& commandName();

// The whole command line, shell-quoted, for the output's metadata.
void setCommandLine(int argc, char** argv);
const std::string& commandLine();

// ---- option values (all failures are usage errors naming the option) ----
Layout parseLayoutOption(const std::string& option, const std::string& text);
ibl::FileFormat parseFormatOption(const std::string& text);
// The format of an output: --format when given, else from the extension.
ibl::FileFormat outputFormat(const std::string& path, const std::string& formatOption);
bool isHalfFormat(ibl::FileFormat f);
// The layout written to OUT: a GPU container (.ktx, .ktx2, .dds) holds a
// cube map (vstrip) and --to may only repeat it; otherwise --to, or
// `fallback` when it is not given (none: --to is required).
ibl::Layout outputLayoutOption(const std::string& path, ibl::FileFormat format, const std::string& to,
                               std::optional<ibl::Layout> fallback);
// --pixel-format (the texels of a GPU container), the same on every
// subcommand that writes probes; a usage error for another output.
void addPixelFormatOption(CLI::App& sub, std::string& pixelFormat);
ibl::PixelFormat parsePixelFormatOption(const std::string& text, ibl::FileFormat format);
// --tiled (WriteOptions::exrTiled): usage errors for a non-EXR output, a
// layout other than latlong and vstrip, and an OUT with %d.
void addTiledOption(CLI::App& sub, bool& tiled);
void checkTiledOption(bool tiled, const std::string& out, ibl::FileFormat format, ibl::Layout to);
// --part N (alias --level N): the part of a multi-part input to read (ReadOptions::part).
void addPartOption(CLI::App& sub, int& part);
// --exposure EV (stops, display encoding): PNG outputs only; 0 when not given.
double parseExposureOption(const std::string& text, ibl::FileFormat format);
// A 64-bit size; accepts "512", "4000000000" and integral "4e9"; range is
// left to layoutImageSize.
long long parseSizeOption(const std::string& option, const std::string& text);
// "r,g,b" or a single number (grey).
ibl::Rgb parseRgbOption(const std::string& option, const std::string& text);
ibl::dvec3 parseVec3Option(const std::string& option, const std::string& text);
double parseNumberOption(const std::string& option, const std::string& text);
// A fraction in (0, 1): "0.005" or "0.5%".
double parseFractionOption(const std::string& option, const std::string& text);
std::vector<double> parseNumberList(const std::string& option, const std::string& text);

// A 3 x 3 matrix as 9 numbers, row by row (for metadata).
std::string matrixText(const dmat3& m);

// ---- files ----
// The six face file names of a `faces` pattern, or {path} for other layouts.
std::vector<std::string> probeFiles(const std::string& path, Layout layout);
bool hasFacePattern(const std::string& path);
// Usage error when an output file would be (or be reached through) an input.
void checkNotSameFile(const std::string& in, Layout inLayout, const std::string& out, Layout outLayout);
// Refuses an output before heavy work. Usage errors: an empty name, and any
// '%' in it except "%s" for a faces output and "%d" for a mip chain written
// one file per level (mipLevels > 0; then every level's files are checked).
// Failures (exit 1): a missing or unwritable folder, a folder, device, FIFO
// or socket at the output, a symbolic link to a missing or special file (a
// link to a regular file is followed: io.h, "Outputs").
void checkOutputFolder(const std::string& out, Layout outLayout, int mipLevels = 0);

// ---- process ----
// Flushes stdout and fails (exit 1, "cannot write to standard output (...)")
// when anything written to it was lost: a full disk, /dev/full, a closed
// pipe. main() calls it after every subcommand.
void flushStdout();
// SIGINT, SIGTERM, SIGHUP and SIGXFSZ remove the temporary files of writes in
// progress (ibl::removeWriteTemporaries), then end the process with the
// signal's default action. Signals ignored at start (nohup, trap '' XFSZ)
// stay ignored: a write past a file size limit then fails with EFBIG.
void installSignalCleanup();

// ---- progress ----
// A "\r label  42%" line on stderr for work that lasts over ~1 s, throttled to
// ~10 updates a second; off when stderr is not a terminal or when quiet.
// Thread-safe: the ExecOptions callback may be called from workers.
class Progress {
public:
    Progress(std::string label, bool quiet);
    ~Progress();
    Progress(const Progress&) = delete;
    Progress& operator=(const Progress&) = delete;

    std::function<void(double)> callback();
    void update(double fraction);
    void finish();  // clears the line if one was printed

private:
    using Clock = std::chrono::steady_clock;
    std::string label_;
    bool enabled_;
    bool shown_ = false;
    Clock::time_point start_, last_;
    std::mutex mutex_;
};

// ---- subcommand table ----
// Each subcommand file provides a setup function that declares its options on
// `sub` and returns the action main() runs after a successful parse.
using Action = std::function<int()>;
struct Subcommand {
    const char* name;
    const char* summary;  // one line for `ibl --help`
    Action (*setup)(CLI::App& sub);
};
Action setupConvert(CLI::App& sub);
Action setupInfo(CLI::App& sub);
Action setupSynth(CLI::App& sub);
Action setupSh(CLI::App& sub);
Action setupDfg(CLI::App& sub);
Action setupFilter(CLI::App& sub);
Action setupBake(CLI::App& sub);
Action setupIntegrate(CLI::App& sub);
Action setupBench(CLI::App& sub);
Action setupCompare(CLI::App& sub);
Action setupRender(CLI::App& sub);    // with IBL_HAVE_GL (cmd_render.cpp)
Action setupLightmap(CLI::App& sub);  // with IBL_HAVE_GL (cmd_lightmap.cpp)

}  // namespace ibl::cli
