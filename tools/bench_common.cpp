// Helpers shared by the benches of `ibl bench` (cmd_bench_integrate.cpp,
// cmd_bench_render.cpp): number formatting, files written to a temporary
// name and renamed into place, option lists (the gnuplot run: bench_plot.cpp).
#include "bench_common.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <unistd.h>
#include <sstream>

#include "cli_common.h"

namespace ibl::cli {

namespace fs = std::filesystem;

double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    const std::size_t n = v.size();
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

std::string format(const char* fmt, double x) {
    char buf[64];
    std::snprintf(buf, sizeof buf, fmt, x);
    return buf;
}

std::string humanSeconds(double s) {
    if (!std::isfinite(s)) return "-";
    if (s < 1e-3) return format("%.3g us", s * 1e6);
    if (s < 1.0) return format("%.3g ms", s * 1e3);
    return format("%.3g s", s);
}

// Writes the whole text to `path`; false (and no file left) on failure.
bool writeWhole(const fs::path& path, const std::string& text) {
    std::ofstream f(path, std::ios::binary | std::ios::trunc);
    f << text;
    f.close();
    if (f) return true;
    std::error_code ec;
    fs::remove(path, ec);
    return false;
}

void renameIntoPlace(const fs::path& tmp, const fs::path& dst) {
    std::error_code ec;
    fs::rename(tmp, dst, ec);
    if (!ec) return;
    fs::remove(tmp, ec);
    inputError(dst.string() + ": cannot rename the temporary file into place");
}

// Writes DIR/.NAME.tmp, then renames it to DIR/NAME.
void writeTextFile(const fs::path& dir, const std::string& name, const std::string& text) {
    const fs::path tmp = dir / ("." + name + ".tmp");
    if (!writeWhole(tmp, text)) inputError((dir / name).string() + ": cannot write");
    renameIntoPlace(tmp, dir / name);
}

std::string shellQuote(const std::string& s) {
    std::string q = "'";
    for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
    return q + "'";
}

std::vector<std::string> splitList(const std::string& text) {
    std::vector<std::string> items;
    std::stringstream s(text);
    for (std::string item; std::getline(s, item, ',');) {
        item.erase(0, item.find_first_not_of(" \t"));
        item.erase(item.find_last_not_of(" \t") + 1);
        if (!item.empty()) items.push_back(item);
    }
    return items;
}

std::vector<int> parseCountList(const std::string& option, const std::string& text, int lo, int hi) {
    std::vector<int> counts;
    for (double x : parseNumberList(option, text)) {
        if (x != std::floor(x) || x < lo || x > hi)
            usageError(option + ": " + text + " must hold whole numbers in [" + std::to_string(lo) + ", " +
                       std::to_string(hi) + "]");
        counts.push_back(static_cast<int>(x));
    }
    std::sort(counts.begin(), counts.end());
    counts.erase(std::unique(counts.begin(), counts.end()), counts.end());
    return counts;
}

std::filesystem::path makeOutputFolder(const std::string& out) {
    const std::filesystem::path dir = out;
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    if (!std::filesystem::is_directory(dir, ec)) inputError(out + ": cannot create the folder");
    if (::access(dir.c_str(), W_OK) != 0) inputError(out + ": the folder is not writable");
    return dir;
}

}  // namespace ibl::cli
