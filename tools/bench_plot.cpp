// The gnuplot side of `ibl bench`: the plot grid's script lines, the check
// that gnuplot runs, and the run itself (script and PNG written to hidden
// temporary names, the PNG renamed into place).
#include "bench_plot.h"

#include <cstdio>
#include <cstdlib>
#include <sstream>

#include "bench_common.h"
#include "cli_common.h"

namespace ibl::cli {

namespace fs = std::filesystem;

std::string gpQuote(const std::string& s) {
    std::string q = "'";
    for (char c : s) q += c == '\'' ? std::string("''") : std::string(1, c);
    return q + "'";
}

std::string PlotGrid::fx(double px) const { return format("%.4f", px / width()); }
std::string PlotGrid::fy(double px) const { return format("%.4f", px / height()); }

std::string plotPreamble(const PlotGrid& g, const std::string& png, double offsetX, double offsetY) {
    std::ostringstream s;
    s << "set terminal pngcairo size " << g.width() << "," << g.height()
      << " enhanced font 'DejaVu Sans,11' linewidth 1.5\n"
      << "set output " << gpQuote(png) << "\n"
      << "set logscale xy\nset format x '10^{%L}'\nset format y '10^{%L}'\n"
      << "set grid xtics ytics lc rgb '#dddddd'\nset offsets graph " << format("%g", offsetX) << ", graph "
      << format("%g", offsetX) << ", graph " << format("%g", offsetY) << ", graph " << format("%g", offsetY) << "\n";
    return s.str();
}

std::string multiplotLine(const PlotGrid& g, const std::string& title) {
    std::ostringstream s;
    s << "set multiplot layout " << g.rows << "," << g.cols << " margins " << g.fx(g.left) << ","
      << g.fx(g.width() - g.right) << "," << g.fy(g.bottom) << "," << g.fy(g.height() - g.top) << " spacing "
      << g.fx(g.gapX) << "," << g.fy(g.gapY) << " title " << gpQuote(title) << " noenhanced\n";
    return s.str();
}

void checkGnuplot() {
    if (std::system("gnuplot -e 'set terminal pngcairo' </dev/null >/dev/null 2>&1") != 0)
        inputError(
            "gnuplot with the pngcairo terminal is needed for error_vs_time.png (Debian: apt-get install gnuplot-nox)");
}

// Runs gnuplot on the script (written to a hidden temporary file); the
// script writes the PNG to DIR/.error_vs_time.png.tmp, renamed into place.
void writePlot(const fs::path& dir, const std::string& script, const fs::path& tmp) {
    const fs::path gp = dir / ".error_vs_time.gp.tmp", dst = dir / "error_vs_time.png";
    std::error_code ec;
    auto cleanUp = [&] {
        fs::remove(gp, ec);
        fs::remove(tmp, ec);
    };
    if (!writeWhole(gp, script)) inputError(gp.string() + ": cannot write the gnuplot script");
    std::string output;
    int status = -1;
    if (FILE* pipe = ::popen(("gnuplot " + shellQuote(gp.string()) + " 2>&1").c_str(), "r")) {
        char buf[512];
        while (std::fgets(buf, sizeof buf, pipe)) output += buf;
        status = ::pclose(pipe);
    }
    if (status != 0 || !fs::exists(tmp)) {
        cleanUp();
        const std::string first = output.substr(0, output.find('\n'));
        inputError(dst.string() + ": gnuplot failed" + (first.empty() ? "" : ": " + first));
    }
    fs::remove(gp, ec);
    renameIntoPlace(tmp, dst);
}

}  // namespace ibl::cli
