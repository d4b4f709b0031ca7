// Display tone curves (tonemap.h).
#include "ibl/tonemap.h"

#include <algorithm>
#include <cmath>

namespace ibl {

namespace {
double aces(double x) {
    x *= 0.6;
    return std::clamp(x * (2.51 * x + 0.03) / (x * (2.43 * x + 0.59) + 0.14), 0.0, 1.0);
}
}  // namespace

std::optional<Tonemap> parseTonemap(std::string_view name) { return parseEnum(kTonemapNames, name); }

double tonemapValue(Tonemap curve, double x) { return curve == Tonemap::aces ? aces(x) : x; }

double srgbEncode(double x) {
    x = std::clamp(x, 0.0, 1.0);
    return x <= 0.0031308 ? 12.92 * x : 1.055 * std::pow(x, 1.0 / 2.4) - 0.055;
}

double srgbDecode(double e) {
    e = std::clamp(e, 0.0, 1.0);
    return e <= 0.04045 ? e / 12.92 : std::pow((e + 0.055) / 1.055, 2.4);
}

const char* tonemapName(Tonemap t) { return enumName(kTonemapNames, t); }

void applyTonemap(Image& img, Tonemap curve, double exposureStops) {
    const double scale = std::exp2(exposureStops);
    const std::size_t n = img.pixelCount();
    for (std::size_t k = 0; k < n; ++k) {
        float* p = img.pixels.data() + k * img.channels;
        for (int c = 0; c < 3; ++c) {
            const double x = scale * p[c];
            switch (curve) {
                case Tonemap::none: p[c] = static_cast<float>(x); break;
                case Tonemap::aces: p[c] = std::isnan(x) ? p[c] : static_cast<float>(aces(x)); break;
            }
        }
    }
}

}  // namespace ibl
