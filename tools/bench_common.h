// Helpers shared by the benches of `ibl bench` (bench_common.cpp; the
// gnuplot side: bench_plot.h).
#pragma once
#include <chrono>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

namespace ibl::cli {

// The eight Blender studio-light worlds (1024 x 512 latlong EXR), the real
// probes of the benches.
inline constexpr const char* kBenchProbeFolder = "/usr/share/blender/datafiles/studiolights/world";
inline constexpr const char* kBenchRealProbes[] = {"city",  "courtyard", "forest",  "interior",
                                                   "night", "studio",    "sunrise", "sunset"};

inline double secondsSince(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

double median(std::vector<double> v);                   // of a non-empty list
std::string format(const char* fmt, double x);          // snprintf of one number
std::string humanSeconds(double s);                     // "12.3 ms", "-" when not finite
// Writes the whole text to `path`; false (and no file left) on failure.
bool writeWhole(const std::filesystem::path& path, const std::string& text);
// Renames tmp to dst (an input error, tmp removed, on failure).
void renameIntoPlace(const std::filesystem::path& tmp, const std::filesystem::path& dst);
// Writes DIR/.NAME.tmp, then renames it to DIR/NAME.
void writeTextFile(const std::filesystem::path& dir, const std::string& name, const std::string& text);
std::string shellQuote(const std::string& s);  // a POSIX shell single-quoted string

// "a, b,c" -> {"a", "b", "c"} (spaces around items trimmed, empty items dropped).
std::vector<std::string> splitList(const std::string& text);
// Whole numbers in [lo, hi], sorted, duplicates removed; a usage error naming
// the option otherwise.
std::vector<int> parseCountList(const std::string& option, const std::string& text, int lo, int hi);
// Creates the --out folder (and its parents); an input error when it cannot
// be made or written.
std::filesystem::path makeOutputFolder(const std::string& out);

// The benches, each in its own file: adds the subcommand to `bench`; the
// action returns -1 when it was not the one parsed.
std::function<int()> addBenchIntegrate(CLI::App& bench);  // cmd_bench_integrate.cpp
std::function<int()> addBenchRender(CLI::App& bench);     // cmd_bench_render.cpp, with IBL_HAVE_GL

}  // namespace ibl::cli
