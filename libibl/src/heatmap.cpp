// Colour-mapped error images with a legend bar (compare.h, heatmapImage).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "ibl/compare.h"

namespace ibl {

namespace {

// matplotlib's magma (CC0): entries 0, 16, ..., 240 and 255 of its 256-entry
// table, sRGB-encoded. Linear interpolation between these knots stays
// within 0.01 of the full table.
constexpr float kMagmaKnots[17][3] = {
    {0.001462f, 0.000466f, 0.013866f}, {0.039608f, 0.031090f, 0.133515f}, {0.113094f, 0.065492f, 0.276784f},
    {0.211718f, 0.061992f, 0.418647f}, {0.316654f, 0.071690f, 0.485380f}, {0.414709f, 0.110431f, 0.504662f},
    {0.512831f, 0.148179f, 0.507648f}, {0.613617f, 0.181811f, 0.498536f}, {0.716387f, 0.214982f, 0.475290f},
    {0.816914f, 0.255895f, 0.436461f}, {0.904281f, 0.319610f, 0.388137f}, {0.960949f, 0.418323f, 0.359630f},
    {0.986700f, 0.535582f, 0.382210f}, {0.996096f, 0.653659f, 0.446213f}, {0.996898f, 0.769591f, 0.534892f},
    {0.992440f, 0.884330f, 0.640099f}, {0.987053f, 0.991438f, 0.749504f}};
constexpr double kKnotIndex[17] = {0, 16, 32, 48, 64, 80, 96, 112, 128, 144, 160, 176, 192, 208, 224, 240, 255};

// Layout of the legend below the map, in pixels.
constexpr int kMargin = 10, kBarHeight = 16, kTickLength = 5, kFontSize = 13, kMinWidth = 360;

void setDisplay(Image& img, int i, int j, const float srgb[3]) {
    float* p = img.at(i, j);
    for (int c = 0; c < 3; ++c) p[c] = static_cast<float>(srgbDecode(srgb[c]));
}

std::string tickText(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.2g", v);  // short: five labels share the bar
    return buf;
}

}  // namespace

void magmaColor(double t, float rgb[3]) {
    const double x = std::clamp(std::isnan(t) ? 0.0 : t, 0.0, 1.0) * 255.0;
    int k = 0;
    while (k < 15 && x > kKnotIndex[k + 1]) ++k;
    const double f = (x - kKnotIndex[k]) / (kKnotIndex[k + 1] - kKnotIndex[k]);
    for (int c = 0; c < 3; ++c)
        rgb[c] = static_cast<float>(kMagmaKnots[k][c] + f * (kMagmaKnots[k + 1][c] - kMagmaKnots[k][c]));
}

Image heatmapImage(const std::vector<float>& values, int width, int height, double maxValue,
                   const std::string& title, const Coverage& coverage, std::vector<TextLabel>* labels) {
    const double scale = maxValue > 0.0 ? 1.0 / maxValue : 0.0;
    const int canvasW = std::max(width, kMinWidth);
    const int barTop = height + kMargin;
    const int labelBase = barTop + kBarHeight + kTickLength + kFontSize + 2;
    const int canvasH = labelBase + kFontSize + 2 * kMargin;
    Image img(canvasW, canvasH, 3, 1.0f);  // white background
    const float grey[3] = {0.5f, 0.5f, 0.5f}, black[3] = {0.0f, 0.0f, 0.0f};
    float rgb[3];
    for (int j = 0; j < height; ++j)
        for (int i = 0; i < width; ++i) {
            const std::size_t k = std::size_t(j) * width + i;
            if (!coverage.empty() && !coverage[k]) {
                setDisplay(img, i, j, grey);
                continue;
            }
            magmaColor(values[k] * scale, rgb);
            setDisplay(img, i, j, rgb);
        }
    // The bar spans the canvas less the margins, 0 at the left.
    const int barX0 = kMargin, barX1 = canvasW - kMargin;  // [barX0, barX1)
    for (int i = barX0; i < barX1; ++i) {
        magmaColor((i - barX0 + 0.5) / (barX1 - barX0), rgb);
        for (int j = barTop; j < barTop + kBarHeight; ++j) setDisplay(img, i, j, rgb);
    }
    std::vector<int> tickX;
    for (int t = 0; t <= 4; ++t) {
        const int x = std::min(barX1 - 1, barX0 + (barX1 - barX0) * t / 4);
        tickX.push_back(x);
        for (int j = barTop + kBarHeight; j < barTop + kBarHeight + kTickLength; ++j) setDisplay(img, x, j, black);
    }
    if (labels) {
        for (int t = 0; t <= 4; ++t) {
            const auto align = t == 0 ? TextLabel::Align::left : t == 4 ? TextLabel::Align::right : TextLabel::Align::center;
            labels->push_back({tickX[t], labelBase, tickText(maxValue * t / 4.0), kFontSize, align});
        }
        labels->push_back({kMargin, labelBase + kFontSize + kMargin / 2, title, kFontSize, TextLabel::Align::left});
    }
    return img;
}

}  // namespace ibl
