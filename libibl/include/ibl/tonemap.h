// Display tone curves applied to linear radiance before display encoding
// (PNG output of renders). The curve maps exposed linear values x = 2^EV L
// to display-linear values in [0, 1]; the sRGB (or other) encoding follows
// in the writer (io.h).
//   none  x (clipped to [0, 1] by the writer, which counts the clipped values)
//   aces  Narkowicz's fit of the ACES filmic curve ("ACES Filmic Tone Mapping
//         Curve", 2015), on x' = 0.6 x (his exposure match):
//         f(x') = x' (2.51 x' + 0.03) / (x' (2.43 x' + 0.59) + 0.14), clamped to [0, 1]
// Alpha is left as it is. NaN stays NaN (the writer refuses or counts it).
#pragma once
#include <optional>
#include <string_view>

#include "ibl/enum_names.h"
#include "ibl/image.h"

namespace ibl {

enum class Tonemap { none, aces };
inline constexpr auto kTonemapNames = std::to_array<EnumName<Tonemap>>({{Tonemap::none, "none"}, {Tonemap::aces, "aces"}});
std::optional<Tonemap> parseTonemap(std::string_view name);
const char* tonemapName(Tonemap t);

// In place: img's RGB becomes f(2^exposureStops * RGB).
void applyTonemap(Image& img, Tonemap curve, double exposureStops);
// The curve on one linear value (applyTonemap applies it to each channel
// of the image scaled by 2^exposureStops); aces in [0, 1], none the identity.
double tonemapValue(Tonemap curve, double x);

// IEC 61966-2-1 sRGB encoding of clamp(x, 0, 1) and its inverse (the
// standard's curve: compare's display metrics, glTF's sRGB textures; PNG
// output goes through OpenColorIO, color.cpp).
double srgbEncode(double linear);
double srgbDecode(double encoded);

}  // namespace ibl
