// The GPU texel codecs (ibl/pixel_format.h) against closed forms: values a
// format represents exactly round-trip exactly, every other value lands
// within the format's stated precision (half a unit in the last place of
// its mantissa), and the clamping policy (overflow, negatives, Inf) is
// counted. Imath's half (OpenEXR's) is an independent binary16 encoder.
#include <Imath/half.h>

#include <bit>
#include <cmath>
#include <random>

#include "ibl/pixel_format.h"

namespace ibl {
namespace {

// ---- binary16 ---------------------------------------------------------------

TEST(PixelFormat, HalfExactValuesRoundTrip) {
    // every value k * 2^e with k < 2^11 inside the normal range, the
    // denormals (multiples of 2^-24 below 2^-14), zero and the extremes
    const float exact[] = {0.0f, 1.0f, -2.0f, 0.5f, 65504.0f, -65504.0f, 0x1p-14f, 0x1p-24f, 3.0f * 0x1p-24f,
                           1.0f + 0x1p-10f, 2047.0f, 1.5f * 0x1p-14f, 1023.0f * 0x1p-24f};
    for (float x : exact) {
        PackStats s;
        EXPECT_EQ(unpackHalf(packHalf(x, s)), x) << x;
        EXPECT_EQ(s.overflow, 0u);
    }
}

TEST(PixelFormat, HalfMatchesImathBitForBit) {
    // Imath rounds to nearest even as IEEE 754 does; every code's value and
    // 200,000 random floats over the whole range must give the same bits.
    for (std::uint32_t code = 0; code < 0x10000u; ++code) {
        const std::uint16_t h = static_cast<std::uint16_t>(code);
        if ((h & 0x7C00u) == 0x7C00u) continue;  // inf / NaN: never written
        Imath::half ref;
        ref.setBits(h);
        EXPECT_EQ(std::bit_cast<std::uint32_t>(unpackHalf(h)), std::bit_cast<std::uint32_t>(static_cast<float>(ref)))
            << code;
    }
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> exponent(-26.0f, 15.99f);
    for (int k = 0; k < 200000; ++k) {
        const float x = (k % 2 ? -1.0f : 1.0f) * std::exp2(exponent(rng));
        PackStats s;
        EXPECT_EQ(packHalf(x, s), Imath::half(x).bits()) << x;
    }
}

TEST(PixelFormat, HalfTiesToEvenAndPrecision) {
    PackStats s;
    EXPECT_EQ(unpackHalf(packHalf(1.0f + 0x1p-11f, s)), 1.0f);                   // tie, even below
    EXPECT_EQ(unpackHalf(packHalf(1.0f + 3.0f * 0x1p-11f, s)), 1.0f + 0x1p-9f);  // tie, even above
    std::mt19937 rng(3);
    std::uniform_real_distribution<float> u(0x1p-14f, 65504.0f);
    for (int k = 0; k < 10000; ++k) {
        const float x = u(rng);
        EXPECT_LE(std::fabs(unpackHalf(packHalf(x, s)) - x), std::ldexp(x, -11)) << x;  // 2^-11 relative
    }
}

TEST(PixelFormat, HalfOverflowIsClampedAndCounted) {
    PackStats s;
    EXPECT_EQ(unpackHalf(packHalf(1e6f, s)), 65504.0f);
    EXPECT_EQ(unpackHalf(packHalf(-INFINITY, s)), -65504.0f);
    EXPECT_EQ(s.overflow, 2u);
    EXPECT_TRUE(std::isinf(s.removedAbs));  // an infinite value loses an infinite amount
    PackStats t;
    packHalf(70000.0f, t);
    EXPECT_EQ(t.removedAbs, 70000.0 - 65504.0);
    EXPECT_EQ(t.totalAbs, 70000.0);
}

// ---- R11G11B10F ---------------------------------------------------------------

// The value of an unsigned small float with 5 exponent bits (bias 15) and M
// mantissa bits, from the Vulkan specification's definition.
double smallFloat(std::uint32_t code, int m) {
    const std::uint32_t e = code >> m, f = code & ((1u << m) - 1);
    if (e == 0) return std::ldexp(double(f), -14 - m);
    return std::ldexp(1.0 + double(f) / (1u << m), int(e) - 15);
}

TEST(PixelFormat, R11G11B10EveryCodeRoundTripsExactly) {
    // every finite code of each channel decodes to the closed form and
    // encodes back to itself
    for (int channel = 0; channel < 3; ++channel) {
        const int m = channel < 2 ? 6 : 5;
        const int shift = channel * 11;
        for (std::uint32_t code = 0; code < (31u << m); ++code) {
            float rgb[3] = {0, 0, 0};
            unpackR11G11B10(code << shift, rgb);
            ASSERT_EQ(double(rgb[channel]), smallFloat(code, m)) << channel << " " << code;
            PackStats s;
            EXPECT_EQ(packR11G11B10(rgb, s), code << shift) << channel << " " << code;
        }
    }
}

TEST(PixelFormat, R11G11B10PrecisionAndPolicy) {
    std::mt19937 rng(5);
    std::uniform_real_distribution<float> e(-14.0f, 15.9f);
    PackStats s;
    for (int k = 0; k < 10000; ++k) {
        const float in[3] = {std::exp2(e(rng)), std::exp2(e(rng)), std::exp2(std::min(e(rng), 15.95f))};
        float out[3];
        unpackR11G11B10(packR11G11B10(in, s), out);
        // half a unit in the last place: 2^-7 relative (6-bit mantissa), 2^-6 (5-bit)
        EXPECT_LE(std::fabs(out[0] - in[0]), std::ldexp(in[0], -7));
        EXPECT_LE(std::fabs(out[1] - in[1]), std::ldexp(in[1], -7));
        EXPECT_LE(std::fabs(out[2] - in[2]), std::ldexp(in[2], -6));
    }
    EXPECT_EQ(s.overflow + s.negative, 0u);
    PackStats p;
    const float bad[3] = {-1.0f, INFINITY, 1e9f};
    float out[3];
    unpackR11G11B10(packR11G11B10(bad, p), out);
    EXPECT_EQ(out[0], 0.0f);
    EXPECT_EQ(out[1], 65024.0f);  // largest 11-bit float (2 - 2^-6) 2^15
    EXPECT_EQ(out[2], 64512.0f);  // largest 10-bit float (2 - 2^-5) 2^15
    EXPECT_EQ(p.negative, 1u);
    EXPECT_EQ(p.overflow, 2u);
}

// ---- RGB9E5 ---------------------------------------------------------------------

TEST(PixelFormat, Rgb9e5ExactValuesAndEveryNormalisedCode) {
    // (1, 0.5, 0.25): mantissas 256, 128, 64 with exponent 16
    const float one[3] = {1.0f, 0.5f, 0.25f};
    PackStats s;
    const std::uint32_t v = packRgb9e5(one, s);
    EXPECT_EQ(v, (16u << 27) | 256u | (128u << 9) | (64u << 18));
    // Every code whose largest mantissa is at least 256 (the encoder's own
    // choice of exponent) decodes to m * 2^(e - 24) and encodes back to itself.
    std::mt19937 rng(11);
    for (int k = 0; k < 200000; ++k) {
        std::uint32_t m[3] = {std::uint32_t(rng() % 512), std::uint32_t(rng() % 512), std::uint32_t(rng() % 512)};
        m[k % 3] = 256 + std::uint32_t(rng() % 256);
        const std::uint32_t e = 1 + std::uint32_t(rng() % 31);
        const std::uint32_t code = m[0] | m[1] << 9 | m[2] << 18 | e << 27;
        float rgb[3];
        unpackRgb9e5(code, rgb);
        for (int c = 0; c < 3; ++c) ASSERT_EQ(double(rgb[c]), std::ldexp(double(m[c]), int(e) - 24));
        EXPECT_EQ(packRgb9e5(rgb, s), code);
    }
}

TEST(PixelFormat, Rgb9e5PrecisionIsRelativeToTheLargestChannel) {
    // The shared exponent quantises every channel in steps of
    // 2^(exp - 24) <= 2 max / 511: the error is at most max / 511 (and
    // 2^-25 in the denormal range).
    std::mt19937 rng(13);
    std::uniform_real_distribution<float> e(-20.0f, 15.99f);
    PackStats s;
    for (int k = 0; k < 20000; ++k) {
        const float in[3] = {std::exp2(e(rng)), std::exp2(e(rng)), std::exp2(e(rng))};
        const float maxc = std::max({in[0], in[1], in[2]});
        if (maxc > 65408.0f) continue;
        float out[3];
        unpackRgb9e5(packRgb9e5(in, s), out);
        for (int c = 0; c < 3; ++c)
            EXPECT_LE(std::fabs(out[c] - in[c]), std::max(maxc / 511.0f, 0x1p-25f)) << in[c] << " of " << maxc;
    }
    EXPECT_EQ(s.overflow + s.negative, 0u);
    PackStats p;
    const float bad[3] = {-3.0f, 1e6f, INFINITY};
    float out[3];
    unpackRgb9e5(packRgb9e5(bad, p), out);
    EXPECT_EQ(out[0], 0.0f);
    EXPECT_EQ(out[1], 65408.0f);  // sharedexp_max = 511 / 512 * 2^16
    EXPECT_EQ(out[2], 65408.0f);
    EXPECT_EQ(p.negative, 1u);
    EXPECT_EQ(p.overflow, 2u);
}

// ---- RGBM and RGBD ----------------------------------------------------------------

TEST(PixelFormat, RgbmEveryCodeTheEncoderChoosesRoundTrips) {
    // value = rgb8 / 255 * a8 / 255 * 16: a code whose largest channel is 255
    // is the encoder's own choice (the smallest multiplier) and comes back.
    PackStats s;
    for (int a = 1; a < 256; ++a)
        for (int r = 0; r < 256; r += 3) {
            const std::uint8_t code[4] = {255, static_cast<std::uint8_t>(r), static_cast<std::uint8_t>(255 - r),
                                          static_cast<std::uint8_t>(a)};
            float rgb[3];
            unpackRgbm(code, rgb);
            EXPECT_FLOAT_EQ(rgb[0], float(a * 16.0 / 255.0));
            const auto back = packRgbm(rgb, s);
            for (int c = 0; c < 4; ++c) ASSERT_EQ(back[c], code[c]) << a << " " << r << " " << c;
        }
}

TEST(PixelFormat, RgbmAndRgbdPrecision) {
    std::mt19937 rng(17);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    PackStats s;
    for (int k = 0; k < 20000; ++k) {
        const float scale = std::exp2(u(rng) * 12.0f - 8.0f);  // 2^-8 .. 2^4
        const float in[3] = {u(rng) * scale, u(rng) * scale, u(rng) * scale};
        const float maxc = std::max({in[0], in[1], in[2]});
        if (maxc > 16.0f) continue;
        const auto m = packRgbm(in, s);
        float out[3];
        unpackRgbm(m.data(), out);
        // the multiplier is the smallest that holds the largest channel,
        // every channel is within half a step a8 * 16 / 255^2 of it
        const double step = m[3] * 16.0 / (255.0 * 255.0);
        EXPECT_GE(m[3] * 16.0 / 255.0, maxc * (1 - 1e-6));
        EXPECT_LT((m[3] - 1) * 16.0 / 255.0, maxc);
        for (int c = 0; c < 3; ++c) EXPECT_LE(std::fabs(out[c] - in[c]), 0.5 * step + 1e-6 * maxc);

        const float big[3] = {in[0] * 15.0f, in[1] * 15.0f, in[2] * 15.0f};  // up to 240
        const auto d = packRgbd(big, s);
        unpackRgbd(d.data(), out);
        // the divisor k is the largest in [1, 255] with k max <= 255 (up to
        // the encoder's stated 2^-20 for values that are exactly m / k):
        // steps of 1 / k
        const double bigMax = std::max({big[0], big[1], big[2]});
        EXPECT_LE(d[3] * bigMax, 255.0 * (1.0 + 0x1p-20));
        if (d[3] < 255) {
            EXPECT_GT((d[3] + 1) * bigMax, 255.0);
        }
        for (int c = 0; c < 3; ++c) EXPECT_LE(std::fabs(out[c] - big[c]), 0.5 / d[3] + 1e-6 * bigMax);
    }
    EXPECT_EQ(s.overflow + s.negative, 0u);
}

TEST(PixelFormat, RgbdEveryCodeTheEncoderChoosesRoundTrips) {
    // value = rgb8 / k: a code is the encoder's choice when k = floor(255 / max)
    PackStats s;
    for (int k = 1; k < 256; ++k)
        for (int m = 1; m < 256; ++m) {
            if (std::min(255, 255 * k / m) != k) continue;
            const std::uint8_t code[4] = {static_cast<std::uint8_t>(m), static_cast<std::uint8_t>(m / 2), 0,
                                          static_cast<std::uint8_t>(k)};
            float rgb[3];
            unpackRgbd(code, rgb);
            EXPECT_FLOAT_EQ(rgb[0], float(double(m) / k));
            const auto back = packRgbd(rgb, s);
            for (int c = 0; c < 4; ++c) ASSERT_EQ(back[c], code[c]) << k << " " << m << " " << c;
        }
}

TEST(PixelFormat, RgbmRgbdClampPolicy) {
    PackStats s;
    const float bad[3] = {-1.0f, 100.0f, INFINITY};
    float out[3];
    unpackRgbm(packRgbm(bad, s).data(), out);
    EXPECT_EQ(out[0], 0.0f);
    EXPECT_EQ(out[1], 16.0f);
    EXPECT_EQ(out[2], 16.0f);
    EXPECT_EQ(s.negative, 1u);
    EXPECT_EQ(s.overflow, 2u);
    PackStats t;
    const float big[3] = {1000.0f, -0.5f, 255.0f};
    unpackRgbd(packRgbd(big, t).data(), out);
    EXPECT_EQ(out[0], 255.0f);
    EXPECT_EQ(out[1], 0.0f);
    EXPECT_EQ(out[2], 255.0f);
    EXPECT_EQ(t.overflow, 1u);
    EXPECT_EQ(t.negative, 1u);
}

TEST(PixelFormat, PackPixelsKeepsAlphaWhereTheFormatHasIt) {
    const float px[8] = {1.0f, 2.0f, 3.0f, 0.25f, 0.5f, 0.0f, 1.0f, 0.75f};
    for (PixelFormat f : {PixelFormat::rgba16f, PixelFormat::rgba32f, PixelFormat::r11g11b10f, PixelFormat::rgb9e5}) {
        const PixelFormatRow& row = pixelFormatRow(f);
        std::vector<std::uint8_t> bytes(2 * row.bytesPerTexel);
        PackStats s;
        packPixels(f, px, 4, 2, bytes.data(), s);
        float back[8];
        unpackPixels(f, bytes.data(), 2, back);
        for (int k = 0; k < 8; ++k) {
            const bool alpha = k % 4 == 3;
            EXPECT_EQ(back[k], alpha && !row.hasAlpha ? 1.0f : px[k]) << enumName(kPixelFormatNames, f) << " " << k;
        }
        EXPECT_EQ(s.totalAbs, 7.5);  // colour only: alpha is not energy
    }
}

}  // namespace
}  // namespace ibl
