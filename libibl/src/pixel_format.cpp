// GPU texel encoders and decoders (pixel_format.h), written from the
// formats' specifications: IEEE 754 binary16, the unsigned 10/11-bit floats
// of the Vulkan specification ("Unsigned 11-Bit Floating-Point Numbers"),
// EXT_texture_shared_exponent's RGB9E5 algorithm, and RGBM / RGBD.
#include "ibl/pixel_format.h"

#include <algorithm>
#include <bit>
#include <cassert>
#include <cctype>
#include <cmath>
#include <cstring>
#include <string>

namespace ibl {
namespace {

// The identifiers: Vulkan (vulkan_core.h VkFormat), GL (glcorearb.h), DXGI
// (dxgiformat.h).
constexpr std::uint32_t kGlUnsignedByte = 0x1401, kGlFloat = 0x1406, kGlHalfFloat = 0x140B;
constexpr std::uint32_t kGlRgb = 0x1907, kGlRgba = 0x1908;
constexpr std::uint32_t kGlRgba8 = 0x8058, kGlRgba16f = 0x881A, kGlRgba32f = 0x8814;
constexpr std::uint32_t kGlR11fG11fB10f = 0x8C3A, kGlUnsignedInt10f11f11fRev = 0x8C3B;
constexpr std::uint32_t kGlRgb9E5 = 0x8C3D, kGlUnsignedInt5999Rev = 0x8C3E;

constexpr PixelFormatRow kRows[] = {
    {PixelFormat::rgba16f, 8, true, true, 65504.0f, 97, 2, kGlHalfFloat, 2, kGlRgba, kGlRgba16f, 10,
     "RGBA16F: 4 x binary16"},
    {PixelFormat::rgba32f, 16, true, true, 3.402823466e38f, 109, 4, kGlFloat, 4, kGlRgba, kGlRgba32f, 2,
     "RGBA32F: 4 x binary32"},
    {PixelFormat::r11g11b10f, 4, false, true, 65024.0f, 122, 4, kGlUnsignedInt10f11f11fRev, 4, kGlRgb,
     kGlR11fG11fB10f, 26, "R11G11B10F: unsigned 11/11/10-bit floats"},
    {PixelFormat::rgb9e5, 4, false, false, 65408.0f, 123, 4, kGlUnsignedInt5999Rev, 4, kGlRgb, kGlRgb9E5, 0,
     "RGB9E5: 9-bit mantissas, shared 5-bit exponent"},
    {PixelFormat::rgbm, 4, false, false, kRgbmRange, 37, 1, kGlUnsignedByte, 1, kGlRgba, kGlRgba8, 0,
     "RGBM in RGBA8: value = rgb * a * 16 (linear)"},
    {PixelFormat::rgbd, 4, false, false, kRgbdRange, 37, 1, kGlUnsignedByte, 1, kGlRgba, kGlRgba8, 0,
     "RGBD in RGBA8: value = rgb / a (linear, range 255)"},
};

// Clamps one colour value to [lowest, largest] and records what it loses.
float clampCounted(float x, float lowest, float largest, PackStats& s) {
    assert(!std::isnan(x) && "NaN reached a texel encoder");
    if (std::isnan(x)) x = 0.0f;
    const double ax = std::fabs(static_cast<double>(x));
    s.totalAbs += ax;
    if (x > largest) {
        ++s.overflow;
        s.removedAbs += static_cast<double>(x) - largest;
        return largest;
    }
    if (x < -largest) {
        ++s.overflow;
        s.removedAbs += -static_cast<double>(x) - largest;
        return -largest;
    }
    if (x < lowest) {
        ++s.negative;
        s.removedAbs += ax;
        return lowest;
    }
    return x;
}

// A finite x with 0 <= x <= the format's largest value, as a small float
// with 5 exponent bits (bias 15) and M mantissa bits, without its sign:
// the code (exponent << M | mantissa), rounded to nearest, ties to even.
// Below 2^-14 the code is the denormal x * 2^(14 + M) rounded; a carry out
// of the mantissa moves into the exponent, which is the correct next value.
template <int M>
std::uint32_t smallFloatCode(float x) {
    if (x < 0x1p-14f) {
        const float scaled = x * std::ldexp(1.0f, 14 + M);  // exact: a power of two
        return static_cast<std::uint32_t>(std::nearbyint(scaled));  // default rounding: ties to even
    }
    const std::uint32_t bits = std::bit_cast<std::uint32_t>(x);
    const int exponent = static_cast<int>(bits >> 23) - 127;  // x is normal here
    const std::uint32_t mantissa = bits & 0x7FFFFFu;
    constexpr int drop = 23 - M;
    std::uint32_t code = (static_cast<std::uint32_t>(exponent + 15) << M) | (mantissa >> drop);
    const std::uint32_t rest = mantissa & ((1u << drop) - 1), half = 1u << (drop - 1);
    if (rest > half || (rest == half && (code & 1u))) ++code;
    return code;
}

template <int M>
float smallFloatValue(std::uint32_t code) {
    const int e = static_cast<int>(code >> M);
    const float m = static_cast<float>(code & ((1u << M) - 1));
    if (e == 0) return std::ldexp(m, -14 - M);
    if (e == 31) return m == 0.0f ? INFINITY : NAN;  // never written
    return std::ldexp(1.0f + m / static_cast<float>(1u << M), e - 15);
}

constexpr float kR11Largest = 65024.0f, kB10Largest = 64512.0f, kRgb9e5Largest = 65408.0f;

}  // namespace

std::optional<PixelFormat> parsePixelFormat(std::string_view name) {
    std::string lower(name);
    for (char& c : lower) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return parseEnum(kPixelFormatNames, lower);
}

const PixelFormatRow& pixelFormatRow(PixelFormat f) {
    for (const PixelFormatRow& r : kRows)
        if (r.format == f) return r;
    assert(false && "pixel format without a row");
    return kRows[0];
}

std::uint16_t packHalf(float x, PackStats& stats) {
    x = clampCounted(x, -65504.0f, 65504.0f, stats);
    const std::uint16_t sign = std::signbit(x) ? 0x8000u : 0u;
    return static_cast<std::uint16_t>(sign | smallFloatCode<10>(std::fabs(x)));
}

float unpackHalf(std::uint16_t h) {
    const float v = smallFloatValue<10>(h & 0x7FFFu);
    return (h & 0x8000u) ? -v : v;
}

std::uint32_t packR11G11B10(const float* rgb, PackStats& stats) {
    const std::uint32_t r = smallFloatCode<6>(clampCounted(rgb[0], 0.0f, kR11Largest, stats));
    const std::uint32_t g = smallFloatCode<6>(clampCounted(rgb[1], 0.0f, kR11Largest, stats));
    const std::uint32_t b = smallFloatCode<5>(clampCounted(rgb[2], 0.0f, kB10Largest, stats));
    return r | (g << 11) | (b << 22);
}

void unpackR11G11B10(std::uint32_t v, float* rgb) {
    rgb[0] = smallFloatValue<6>(v & 0x7FFu);
    rgb[1] = smallFloatValue<6>((v >> 11) & 0x7FFu);
    rgb[2] = smallFloatValue<5>(v >> 22);
}

// EXT_texture_shared_exponent, "Encoding": with N = 9 mantissa bits, bias
// B = 15, Emax = 31 and sharedexp_max = (2^N - 1) / 2^N * 2^(Emax - B):
//   c' = clamp(c, 0, sharedexp_max) per channel, maxc = max(c'),
//   exp_p = max(-B - 1, floor(log2(maxc))) + 1 + B,
//   max_s = floor(maxc / 2^(exp_p - B - N) + 1/2),
//   exp = exp_p + 1 when max_s == 2^N, else exp_p,
//   c_s = floor(c' / 2^(exp - B - N) + 1/2).
// floor(log2(maxc)) is taken from the float's own exponent (frexp), exact
// where a computed log2 could round across an integer.
std::uint32_t packRgb9e5(const float* rgb, PackStats& stats) {
    constexpr int N = 9, B = 15;
    double c[3];
    for (int k = 0; k < 3; ++k) c[k] = clampCounted(rgb[k], 0.0f, kRgb9e5Largest, stats);
    const double maxc = std::max({c[0], c[1], c[2]});
    int floorLog2 = -B - 1;
    if (maxc > 0.0) {
        int e = 0;
        std::frexp(maxc, &e);  // maxc = f * 2^e, f in [0.5, 1)
        floorLog2 = std::max(-B - 1, e - 1);
    }
    int exp = floorLog2 + 1 + B;
    const double maxs = std::floor(maxc / std::ldexp(1.0, exp - B - N) + 0.5);
    if (maxs == double(1 << N)) ++exp;
    std::uint32_t out = static_cast<std::uint32_t>(exp) << 27;
    for (int k = 0; k < 3; ++k) {
        const double s = std::floor(c[k] / std::ldexp(1.0, exp - B - N) + 0.5);
        out |= static_cast<std::uint32_t>(std::min(s, 511.0)) << (9 * k);
    }
    return out;
}

void unpackRgb9e5(std::uint32_t v, float* rgb) {
    const int exp = static_cast<int>(v >> 27);
    for (int k = 0; k < 3; ++k) rgb[k] = std::ldexp(static_cast<float>((v >> (9 * k)) & 0x1FFu), exp - 15 - 9);
}

// RGBM: a = ceil(max / R * 255) / 255 (the smallest multiplier that holds
// the largest channel), rgb = round(c / (a R) * 255) / 255.
std::array<std::uint8_t, 4> packRgbm(const float* rgb, PackStats& stats) {
    double c[3];
    for (int k = 0; k < 3; ++k) c[k] = clampCounted(rgb[k], 0.0f, kRgbmRange, stats);
    const double maxc = std::max({c[0], c[1], c[2]});
    // (1 - 2^-20): a value that is exactly a8 * 16 / 255 in float keeps that
    // a8 although float rounding put it a hair above; its largest channel
    // then clamps to 255, an error below 2^-20 of it.
    const double a = std::min(255.0, std::ceil(maxc / kRgbmRange * 255.0 * (1.0 - 0x1p-20)));
    std::array<std::uint8_t, 4> out{0, 0, 0, static_cast<std::uint8_t>(a)};
    if (a == 0.0) return out;
    for (int k = 0; k < 3; ++k)
        out[k] = static_cast<std::uint8_t>(std::min(255.0, std::floor(c[k] * 255.0 * 255.0 / (a * kRgbmRange) + 0.5)));
    return out;
}

void unpackRgbm(const std::uint8_t* v, float* rgb) {
    for (int k = 0; k < 3; ++k) rgb[k] = static_cast<float>(double(v[k]) * v[3] * kRgbmRange / (255.0 * 255.0));
}

// RGBD (Babylon.js): D = max(255 / max, 1), a = floor(D) / 255 (so a holds
// k / 255 for an integer k in [1, 255]), rgb = round(c * a * 255) / 255:
// the decoded value rgb / a is rgb8 / k.
std::array<std::uint8_t, 4> packRgbd(const float* rgb, PackStats& stats) {
    double c[3];
    for (int k = 0; k < 3; ++k) c[k] = clampCounted(rgb[k], 0.0f, kRgbdRange, stats);
    const double maxc = std::max({c[0], c[1], c[2]});
    // (1 + 2^-20): as for RGBM, a value that is exactly m / k in float keeps
    // its k although float rounding put it a hair above.
    const double d = maxc > 0.0 ? std::clamp(std::floor(kRgbdRange / maxc * (1.0 + 0x1p-20)), 1.0, 255.0) : 255.0;
    std::array<std::uint8_t, 4> out{0, 0, 0, static_cast<std::uint8_t>(d)};
    for (int k = 0; k < 3; ++k) out[k] = static_cast<std::uint8_t>(std::min(255.0, std::floor(c[k] * d + 0.5)));
    return out;
}

void unpackRgbd(const std::uint8_t* v, float* rgb) {
    for (int k = 0; k < 3; ++k) rgb[k] = v[3] == 0 ? 0.0f : static_cast<float>(double(v[k]) / v[3]);
}

namespace {
void put32(std::uint8_t* p, std::uint32_t v) {
    for (int k = 0; k < 4; ++k) p[k] = static_cast<std::uint8_t>(v >> (8 * k));
}
std::uint32_t get32(const std::uint8_t* p) {
    return std::uint32_t(p[0]) | std::uint32_t(p[1]) << 8 | std::uint32_t(p[2]) << 16 | std::uint32_t(p[3]) << 24;
}
}  // namespace

void packPixels(PixelFormat f, const float* pixels, int channels, std::size_t count, std::uint8_t* out,
                PackStats& stats) {
    for (std::size_t i = 0; i < count; ++i) {
        const float* p = pixels + i * channels;
        const float alpha = channels == 4 ? p[3] : 1.0f;
        switch (f) {
            case PixelFormat::rgba16f: {
                PackStats alphaStats;  // alpha is not energy: clamped like colour, not counted
                for (int k = 0; k < 4; ++k) {
                    const std::uint16_t h = k < 3 ? packHalf(p[k], stats) : packHalf(alpha, alphaStats);
                    out[8 * i + 2 * k] = static_cast<std::uint8_t>(h);
                    out[8 * i + 2 * k + 1] = static_cast<std::uint8_t>(h >> 8);
                }
                break;
            }
            case PixelFormat::rgba32f:
                for (int k = 0; k < 4; ++k) {
                    float x = k < 3 ? p[k] : alpha;
                    if (k < 3) stats.totalAbs += std::fabs(static_cast<double>(x));
                    assert(!std::isnan(x) && "NaN reached a texel encoder");
                    if (std::isnan(x)) x = 0.0f;
                    put32(out + 16 * i + 4 * k, std::bit_cast<std::uint32_t>(x));
                }
                break;
            case PixelFormat::r11g11b10f: put32(out + 4 * i, packR11G11B10(p, stats)); break;
            case PixelFormat::rgb9e5: put32(out + 4 * i, packRgb9e5(p, stats)); break;
            case PixelFormat::rgbm: std::memcpy(out + 4 * i, packRgbm(p, stats).data(), 4); break;
            case PixelFormat::rgbd: std::memcpy(out + 4 * i, packRgbd(p, stats).data(), 4); break;
        }
    }
}

void unpackPixels(PixelFormat f, const std::uint8_t* texels, std::size_t count, float* rgba) {
    for (std::size_t i = 0; i < count; ++i) {
        float* o = rgba + 4 * i;
        o[3] = 1.0f;
        switch (f) {
            case PixelFormat::rgba16f:
                for (int k = 0; k < 4; ++k)
                    o[k] = unpackHalf(static_cast<std::uint16_t>(texels[8 * i + 2 * k] | texels[8 * i + 2 * k + 1] << 8));
                break;
            case PixelFormat::rgba32f:
                for (int k = 0; k < 4; ++k) o[k] = std::bit_cast<float>(get32(texels + 16 * i + 4 * k));
                break;
            case PixelFormat::r11g11b10f: unpackR11G11B10(get32(texels + 4 * i), o); break;
            case PixelFormat::rgb9e5: unpackRgb9e5(get32(texels + 4 * i), o); break;
            case PixelFormat::rgbm: unpackRgbm(texels + 4 * i, o); break;
            case PixelFormat::rgbd: unpackRgbd(texels + 4 * i, o); break;
        }
    }
}

}  // namespace ibl
