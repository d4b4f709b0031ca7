// The gnuplot side of `ibl bench` (bench_plot.cpp): each bench writes its
// error_vs_time.png as a gnuplot script (log-log panels on a grid, data as
// inline datablocks), run here and renamed into place.
#pragma once
#include <filesystem>
#include <string>

namespace ibl::cli {

std::string gpQuote(const std::string& s);  // a gnuplot single-quoted string

// A grid of rows x cols panels, in pixels: each panel panelW x panelH, gapX
// and gapY between panels (tic and axis labels), the margins around them
// (the figure title on top, the key on the right).
struct PlotGrid {
    int rows = 1, cols = 1;
    int panelW = 400, panelH = 320, gapX = 70, gapY = 95;
    int left = 85, right = 200, top = 75, bottom = 60;
    int width() const { return left + cols * panelW + (cols - 1) * gapX + right; }
    int height() const { return top + rows * panelH + (rows - 1) * gapY + bottom; }
    std::string fx(double px) const;  // a fraction of the width, "%.4f"
    std::string fy(double px) const;  // a fraction of the height
};

// The lines that start every bench plot: the pngcairo terminal of the grid's
// size writing `png`, log-log axes labelled 10^n, a light grid, and offsets
// of offsetX, offsetY (fractions of each panel) around the data.
std::string plotPreamble(const PlotGrid& g, const std::string& png, double offsetX, double offsetY);
// "set multiplot layout ..." with the grid's margins and spacing and a title.
std::string multiplotLine(const PlotGrid& g, const std::string& title);

// An input error unless gnuplot with the pngcairo terminal runs.
void checkGnuplot();
// Runs gnuplot on `script` (which writes the PNG to `tmp`), then renames tmp
// to DIR/error_vs_time.png.
void writePlot(const std::filesystem::path& dir, const std::string& script, const std::filesystem::path& tmp);

}  // namespace ibl::cli
