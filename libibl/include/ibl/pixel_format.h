// GPU texel formats of the container outputs (KTX, KTX 2, DDS): float ->
// texel encoders and their exact decoders, and one table row per format
// with the identifiers each container uses.
//
// Common rules of the encoders:
//   * Rounding is to nearest (ties to even for the small floats, half away
//     from zero for the 8-bit and shared-exponent integers, as their
//     specifications state).
//   * A value above the format's largest finite value is clamped to it
//     (never inf) and counted in PackStats with the |value| it loses, as
//     the half EXR writer does.
//   * Unsigned formats (R11G11B10F, RGB9E5, RGBM, RGBD) clamp negatives to
//     0 and count them. NaN never reaches an encoder (inputs are validated
//     upstream; debug builds assert, release builds write 0).
//   * Decoders are exact: every code maps to the float it stands for.
#pragma once
#include <array>
#include <cstdint>
#include <optional>
#include <string_view>

#include "ibl/enum_names.h"

namespace ibl {

enum class PixelFormat { rgba16f, rgba32f, r11g11b10f, rgb9e5, rgbm, rgbd };

inline constexpr auto kPixelFormatNames = std::to_array<EnumName<PixelFormat>>({
    {PixelFormat::rgba16f, "rgba16f"},
    {PixelFormat::rgba32f, "rgba32f"},
    {PixelFormat::r11g11b10f, "r11g11b10f"},
    {PixelFormat::rgb9e5, "rgb9e5"},
    {PixelFormat::rgbm, "rgbm"},
    {PixelFormat::rgbd, "rgbd"},
});
std::optional<PixelFormat> parsePixelFormat(std::string_view name);  // any case

// The range of the 8-bit encodings (linear values, not display-encoded):
//   RGBM: value = rgb * a * kRgbmRange, rgb and a in [0, 1] (8-bit unorm);
//   RGBD: value = rgb / a (Babylon.js' RGBD with its range 255; a = k/255).
inline constexpr float kRgbmRange = 16.0f;
inline constexpr float kRgbdRange = 255.0f;

// One row per format: its container identifiers and its texel size.
struct PixelFormatRow {
    PixelFormat format;
    int bytesPerTexel;
    bool hasAlpha;             // stores the image's alpha (1 where the image has none)
    bool dds;                  // DDS (DX10) can hold it
    float largest;             // largest finite value of a colour channel
    std::uint32_t vkFormat;    // KTX 2
    std::uint32_t typeSize;    // KTX 2 typeSize (bytes of the unit swapped for endianness)
    std::uint32_t glType, glTypeSize, glFormat, glInternalFormat;  // KTX 1 (glBaseInternalFormat = glFormat)
    std::uint32_t dxgiFormat;  // DDS DX10 header (0 when !dds)
    const char* description;   // for metadata and --help
};
const PixelFormatRow& pixelFormatRow(PixelFormat f);

// What clamping an encoder did (sums in double).
struct PackStats {
    std::uint64_t overflow = 0;   // values above the largest finite value, clamped to it
    std::uint64_t negative = 0;   // negative values of an unsigned format, clamped to 0
    double removedAbs = 0.0;      // sum of |value| removed by both clamps
    double totalAbs = 0.0;        // sum of |value| of every colour value encoded
    void add(const PackStats& o) {
        overflow += o.overflow;
        negative += o.negative;
        removedAbs += o.removedAbs;
        totalAbs += o.totalAbs;
    }
};

// IEEE 754 binary16 (sign, 5-bit exponent, 10-bit mantissa): largest 65504.
std::uint16_t packHalf(float x, PackStats& stats);
float unpackHalf(std::uint16_t h);
// Unsigned 11-bit (5-bit exponent, 6-bit mantissa, largest 65024) and 10-bit
// (5, 5, largest 64512) floats of GL_R11F_G11F_B10F / B10G11R11_UFLOAT_PACK32:
// R in bits 0-10, G in 11-21, B in 22-31 of a little-endian 32-bit word.
std::uint32_t packR11G11B10(const float* rgb, PackStats& stats);
void unpackR11G11B10(std::uint32_t v, float* rgb);
// GL_RGB9_E5 / E5B9G9R9_UFLOAT_PACK32 by the shared-exponent algorithm of
// EXT_texture_shared_exponent (N = 9, B = 15, Emax = 31; largest 65408):
// R in bits 0-8, G 9-17, B 18-26, the exponent in 27-31.
std::uint32_t packRgb9e5(const float* rgb, PackStats& stats);
void unpackRgb9e5(std::uint32_t v, float* rgb);
// RGBM and RGBD in four bytes (R, G, B, the multiplier / divisor), as above.
std::array<std::uint8_t, 4> packRgbm(const float* rgb, PackStats& stats);
void unpackRgbm(const std::uint8_t* rgbm, float* rgb);
std::array<std::uint8_t, 4> packRgbd(const float* rgb, PackStats& stats);
void unpackRgbd(const std::uint8_t* rgbd, float* rgb);

// Encodes `count` pixels of `channels` (3 or 4) floats into `out`
// (count * bytesPerTexel bytes, little-endian); the alpha of formats that
// store it is the image's, or 1.
void packPixels(PixelFormat f, const float* pixels, int channels, std::size_t count, std::uint8_t* out,
                PackStats& stats);
// Decodes `count` texels into RGBA floats (alpha 1 where the format has none).
void unpackPixels(PixelFormat f, const std::uint8_t* texels, std::size_t count, float* rgba);

}  // namespace ibl
