// Tests of ibl/io.h and the private colour helpers (color.h).
//
// Oracles: exact float round trips; half and RGBE precision bounds derived
// from their mantissas; the closed-form sRGB curve (IEC 61966-2-1); the
// published ACES AP1 -> Rec.709 (Bradford) matrix; the EXR header bytes
// for the envmap attribute. Every test writes under a fresh folder in
// the build tree and checks that no temporary file is left there.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <sys/file.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <unistd.h>

#include <algorithm>
#include <csignal>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <optional>
#include <random>
#include <set>
#include <cstring>
#include <tuple>

#include <OpenImageIO/imageio.h>

#include "color.h"
#include "ibl/convert.h"
#include "ibl/io.h"
#include "test_scratch.h"

namespace fs = std::filesystem;
using namespace ibl;

namespace {

// Closed-form sRGB (IEC 61966-2-1), computed in double.
double srgbDecode(double v) { return v <= 0.04045 ? v / 12.92 : std::pow((v + 0.055) / 1.055, 2.4); }
double srgbEncode(double l) { return l <= 0.0031308 ? 12.92 * l : 1.055 * std::pow(l, 1.0 / 2.4) - 0.055; }

class Io : public test::ScratchDirTest {
protected:
    Io() : ScratchDirTest("io") {}
    std::set<std::string> listing() const {
        std::set<std::string> names;
        for (const auto& e : fs::directory_iterator(dir_)) names.insert(e.path().filename().string());
        return names;
    }
};

// Deterministic values spread over many magnitudes and both signs.
Image randomImage(int w, int h, int c, float lo, float hi, unsigned seed = 1) {
    Image img(w, h, c);
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(lo, hi);
    for (float& v : img.pixels) v = u(rng);
    return img;
}

std::string readBytes(const std::string& p) {
    std::ifstream f(p, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(f), {});
}

void writeBytes(const std::string& p, const std::string& bytes) {
    std::ofstream f(p, std::ios::binary);
    f << bytes;
}

// The OpenEXR "envmap" header attribute, parsed from the file bytes as the
// OpenEXR file-layout document defines the header (magic, version, then
// name\0 type\0 int32 size value ... terminated by an empty name): an
// oracle independent of OpenImageIO. -1 = absent, 0 = latlong, 1 = cube.
int exrEnvmapAttribute(const std::string& bytes) {
    std::size_t pos = 8;  // magic number and version field
    auto cstr = [&](std::string& out) {
        const std::size_t end = bytes.find('\0', pos);
        if (end == std::string::npos) return false;
        out = bytes.substr(pos, end - pos);
        pos = end + 1;
        return true;
    };
    std::string name, type;
    while (cstr(name) && !name.empty() && cstr(type) && pos + 4 <= bytes.size()) {
        std::uint32_t size = 0;
        for (int b = 0; b < 4; ++b) size |= std::uint32_t(std::uint8_t(bytes[pos + b])) << (8 * b);
        pos += 4;
        if (name == "envmap" && type == "envmap" && size == 1) return std::uint8_t(bytes[pos]);
        pos += size;
    }
    return -1;
}

bool isOneLine(const std::string& s) { return s.find('\n') == std::string::npos && !s.empty(); }

// Writes an image through OpenImageIO directly with the given channel names.
void writeRaw(const std::string& p, int w, int h, const std::vector<std::string>& names, OIIO::TypeDesc type,
              const std::vector<float>& values) {
    OIIO::ImageSpec spec(w, h, static_cast<int>(names.size()), type);
    spec.channelnames = names;
    spec.alpha_channel = -1;
    for (int c = 0; c < spec.nchannels; ++c)
        if (names[c] == "A") spec.alpha_channel = c;
    auto out = OIIO::ImageOutput::create(p);
    ASSERT_TRUE(out && out->open(p, spec)) << OIIO::geterror();
    ASSERT_TRUE(out->write_image(OIIO::TypeFloat, values.data()));
    ASSERT_TRUE(out->close());
}

}  // namespace

// ---- colour ----------------------------------------------------------------

TEST(Color, SrgbMatchesClosedForm) {
    auto decode = detail::ColorTransform::create("sRGB", "linear");
    auto encode = detail::ColorTransform::create("linear", "sRGB");
    ASSERT_TRUE(decode) << decode.error().message;
    ASSERT_TRUE(encode) << encode.error().message;
    for (double v : {0.0, 0.001, 0.02, 0.04045, 0.05, 0.1, 0.25, 0.5, 0.73, 0.9, 1.0}) {
        float px[3] = {float(v), float(v), float(v)};
        decode->apply(px, 1, 3);
        // OpenColorIO's ExponentWithLinearTransform has the exact sRGB power
        // segment but derives its toe from continuity: slope 12.9232 from
        // 0.03929 instead of 12.92 from 0.04045. The curves differ by at
        // most 7.6e-7 linear (2.5e-4 relative, toe only) and 1.1e-5 encoded
        // (0.003 of an 8-bit code); float evaluation adds ~1e-7 relative.
        EXPECT_NEAR(px[0], srgbDecode(v), 8e-7 + 1e-6 * srgbDecode(v)) << "decode " << v;
        float lin[3] = {float(v), float(v), float(v)};
        encode->apply(lin, 1, 3);
        EXPECT_NEAR(lin[0], srgbEncode(v), 1.2e-5) << "encode " << v;
    }
}

TEST(Color, AlphaIsNeverConverted) {
    auto decode = detail::ColorTransform::create("sRGB", "linear");
    ASSERT_TRUE(decode);
    float px[4] = {0.5f, 0.5f, 0.5f, 0.5f};
    decode->apply(px, 1, 4);
    EXPECT_NEAR(px[0], srgbDecode(0.5), 1e-6);
    EXPECT_EQ(px[3], 0.5f);
}

TEST(Color, AcesCgToRec709IsTheBradfordMatrix) {
    // ACES AP1 -> linear Rec.709 with Bradford D60 -> D65 (first column):
    // 1.70505, -0.13026, -0.02400; white stays white.
    auto t = detail::ColorTransform::create("ACEScg", "Linear Rec.709");
    ASSERT_TRUE(t) << t.error().message;
    float px[6] = {1, 0, 0, 1, 1, 1};
    t->apply(px, 2, 3);
    EXPECT_NEAR(px[0], 1.70505, 1e-3);
    EXPECT_NEAR(px[1], -0.13026, 1e-3);
    EXPECT_NEAR(px[2], -0.02400, 1e-3);
    for (int c = 3; c < 6; ++c) EXPECT_NEAR(px[c], 1.0, 1e-3);
}

TEST(Color, UnknownColorspaceListsKnownOnes) {
    auto t = detail::ColorTransform::create("bogus-space", "linear");
    ASSERT_FALSE(t);
    const std::string& m = t.error().message;
    EXPECT_NE(m.find("bogus-space"), std::string::npos) << m;
    for (const char* known : {"sRGB", "Linear Rec.709", "ACEScg"}) EXPECT_NE(m.find(known), std::string::npos) << m;
}

TEST(Color, NamesAreCaseInsensitiveAndLinearIsIdentity) {
    auto t = detail::ColorTransform::create("SRGB", "srgb");
    ASSERT_TRUE(t) << t.error().message;
    EXPECT_TRUE(t->isIdentity());
    EXPECT_EQ(detail::sceneLinearColorspace(), "Linear Rec.709");
}

// ---- formats -----------------------------------------------------------------

TEST_F(Io, ParseFileFormat) {
    EXPECT_EQ(parseFileFormat("exr"), FileFormat::exr);
    EXPECT_EQ(parseFileFormat("exr-half"), FileFormat::exrHalf);
    EXPECT_EQ(parseFileFormat("hdr"), FileFormat::hdr);
    EXPECT_EQ(parseFileFormat("png"), FileFormat::png);
    EXPECT_FALSE(parseFileFormat("jpeg"));
    EXPECT_FALSE(parseFileFormat(""));
}

TEST_F(Io, ExrFloatRoundTripIsExact) {
    Image img = randomImage(37, 19, 3, -1e4f, 1e4f);
    img.pixels[0] = 1e-30f;   // denormal-ish magnitudes survive too
    img.pixels[1] = 3e38f;
    auto w = writeImage(path("a.exr"), img);
    ASSERT_TRUE(w) << w.error().message;
    auto r = readImage(path("a.exr"));
    ASSERT_TRUE(r) << r.error().message;
    EXPECT_EQ(r->format, "openexr");
    EXPECT_EQ(r->bitsPerChannel, 32);
    EXPECT_FALSE(r->linearised);
    ASSERT_EQ(r->image.width, 37);
    ASSERT_EQ(r->image.height, 19);
    ASSERT_EQ(r->image.channels, 3);
    EXPECT_EQ(r->image.pixels, img.pixels);
    EXPECT_EQ(listing(), std::set<std::string>{"a.exr"});
}

TEST_F(Io, ExrAlphaIsPreserved) {
    Image img = randomImage(8, 4, 4, 0.0f, 1.0f);
    for (auto fmt : {FileFormat::exr, FileFormat::exrHalf}) {
        WriteOptions o;
        o.format = fmt;
        ASSERT_TRUE(writeImage(path("a.exr"), img, o));
        auto r = readImage(path("a.exr"));
        ASSERT_TRUE(r) << r.error().message;
        ASSERT_EQ(r->image.channels, 4);
        for (std::size_t k = 3; k < img.pixels.size(); k += 4)
            EXPECT_NEAR(r->image.pixels[k], img.pixels[k], fmt == FileFormat::exr ? 0.0 : 1e-3);
    }
}

TEST_F(Io, ExrHalfIsWithinHalfPrecision) {
    Image img = randomImage(64, 32, 3, 0.0f, 1.0f);
    // Magnitudes from 1e-3 to 6e4, both signs: all in half's normal range.
    for (std::size_t k = 0; k < img.pixels.size(); ++k)
        img.pixels[k] = (k % 2 ? -1.0f : 1.0f) * std::pow(10.0f, -3.0f + 7.7f * img.pixels[k]);
    WriteOptions o;
    o.format = FileFormat::exrHalf;
    auto w = writeImage(path("h.exr"), img, o);
    ASSERT_TRUE(w) << w.error().message;
    EXPECT_EQ(w->halfOverflow, 0u);
    auto r = readImage(path("h.exr"));
    ASSERT_TRUE(r) << r.error().message;
    EXPECT_EQ(r->bitsPerChannel, 16);
    // Round to nearest with a 10-bit mantissa: relative error <= 2^-11.
    for (std::size_t k = 0; k < img.pixels.size(); ++k)
        ASSERT_LE(std::fabs(r->image.pixels[k] - img.pixels[k]), std::ldexp(std::fabs(img.pixels[k]), -11)) << k;
}

TEST_F(Io, HalfOverflowIsClampedAndCounted) {
    Image img(4, 2, 3, 1.0f);  // 24 values, sum of |v| = 24 before the changes below
    img.pixels[0] = 1e5f;
    img.pixels[5] = -7e4f;
    img.pixels[9] = 65504.0f;  // the largest half: not an overflow
    img.pixels[13] = 3e38f;
    WriteOptions o;
    o.format = FileFormat::exrHalf;
    auto w = writeImage(path("o.exr"), img, o);
    ASSERT_TRUE(w) << w.error().message;
    EXPECT_EQ(w->halfOverflow, 3u);
    const double total = 1e5 + 7e4 + 65504.0 + 3e38 + 20.0;
    const double removed = (1e5 - 65504.0) + (7e4 - 65504.0) + (3e38 - 65504.0);
    EXPECT_NEAR(w->clippedEnergyFraction, removed / total, 1e-12);
    auto r = readImage(path("o.exr"));
    ASSERT_TRUE(r) << r.error().message;
    for (float v : r->image.pixels) EXPECT_TRUE(std::isfinite(v));
    EXPECT_EQ(r->image.pixels[0], 65504.0f);
    EXPECT_EQ(r->image.pixels[5], -65504.0f);
    EXPECT_EQ(r->image.pixels[13], 65504.0f);
    EXPECT_EQ(r->image.pixels[1], 1.0f);
}

TEST_F(Io, HdrRoundTripWithinOnePercent) {
    // RGBE shares one exponent per pixel: the largest channel has an 8-bit
    // mantissa >= 128, so every channel is within 1/128 < 1% of that
    // channel's value (the precision of the format is relative to it).
    Image img(16, 8, 3);
    std::mt19937 rng(3);
    std::uniform_real_distribution<float> mag(-2.0f, 3.0f), ratio(0.5f, 1.0f);
    for (std::size_t p = 0; p < img.pixelCount(); ++p) {
        const float m = std::pow(10.0f, mag(rng));
        for (int c = 0; c < 3; ++c) img.pixels[3 * p + c] = m * ratio(rng);
    }
    auto w = writeImage(path("a.hdr"), img);
    ASSERT_TRUE(w) << w.error().message;
    EXPECT_FALSE(w->alphaDropped);
    auto r = readImage(path("a.hdr"));
    ASSERT_TRUE(r) << r.error().message;
    EXPECT_EQ(r->format, "hdr");
    for (std::size_t p = 0; p < img.pixelCount(); ++p) {
        const float* px = img.pixels.data() + 3 * p;
        const float largest = std::max({px[0], px[1], px[2]});
        for (int c = 0; c < 3; ++c) ASSERT_NEAR(r->image.pixels[3 * p + c], px[c], 0.01 * largest) << p;
    }
}

TEST_F(Io, HdrReportsDroppedAlpha) {
    Image img(4, 2, 4, 0.5f);
    auto w = writeImage(path("a.hdr"), img);
    ASSERT_TRUE(w) << w.error().message;
    EXPECT_TRUE(w->alphaDropped);
    auto r = readImage(path("a.hdr"));
    ASSERT_TRUE(r) << r.error().message;
    EXPECT_EQ(r->image.channels, 3);
    EXPECT_NEAR(r->image.pixels[0], 0.5f, 0.005f);
}

TEST_F(Io, PngSrgbRoundTripWithinOneCode) {
    // Every linear value in [0, 1] comes back within half an 8-bit code of
    // its exact sRGB encoding (the quantisation step), measured encoded.
    Image img(256, 4, 3);
    for (std::size_t k = 0; k < img.pixels.size(); ++k) img.pixels[k] = float(k % 1021) / 1020.0f;
    auto w = writeImage(path("a.png"), img);
    ASSERT_TRUE(w) << w.error().message;
    EXPECT_EQ(w->ldrClipped, 0u);
    auto r = readImage(path("a.png"));
    ASSERT_TRUE(r) << r.error().message;
    EXPECT_EQ(r->format, "png");
    EXPECT_EQ(r->bitsPerChannel, 8);
    EXPECT_TRUE(r->linearised);
    for (std::size_t k = 0; k < img.pixels.size(); ++k) {
        const double back = srgbEncode(r->image.pixels[k]);
        ASSERT_NEAR(back, srgbEncode(img.pixels[k]), 0.5 / 255 + 1e-5) << k;
        // And the value read is a decoded code value (to the 0.003-code toe
        // difference of OpenColorIO's sRGB, see Color.SrgbMatchesClosedForm).
        ASSERT_NEAR(back * 255, std::round(back * 255), 4e-3) << k;
    }
}

TEST_F(Io, PngExposureAndClipCount) {
    Image img(2, 1, 3);
    img.pixels = {0.25f, 0.5f, 0.1f, 2.0f, 0.0f, -1.0f};
    WriteOptions o;
    o.exposure = 1.0;  // x2: 0.5, 1.0, 0.2 | 4.0 (clipped), 0.0, -2.0 (clipped)
    auto w = writeImage(path("e.png"), img, o);
    ASSERT_TRUE(w) << w.error().message;
    EXPECT_EQ(w->ldrClipped, 2u);
    ReadOptions lin;
    lin.colorspace = "sRGB";
    auto r = readImage(path("e.png"), lin);
    ASSERT_TRUE(r) << r.error().message;
    EXPECT_NEAR(srgbEncode(r->image.pixels[0]), srgbEncode(0.5), 0.5 / 255 + 1e-5);
    EXPECT_FLOAT_EQ(r->image.pixels[1], 1.0f);
    EXPECT_FLOAT_EQ(r->image.pixels[3], 1.0f);
    EXPECT_FLOAT_EQ(r->image.pixels[5], 0.0f);
}

TEST_F(Io, PngAlphaIsPreservedUnassociated) {
    Image img(3, 1, 4);
    img.pixels = {0.5f, 0.5f, 0.5f, 0.0f, 0.5f, 0.5f, 0.5f, 128 / 255.0f, 0.5f, 0.5f, 0.5f, 1.0f};
    ASSERT_TRUE(writeImage(path("a.png"), img));
    auto r = readImage(path("a.png"));
    ASSERT_TRUE(r) << r.error().message;
    ASSERT_EQ(r->image.channels, 4);
    for (int p = 0; p < 3; ++p) {
        EXPECT_FLOAT_EQ(r->image.pixels[4 * p + 3], img.pixels[4 * p + 3]);
        // Colour is not multiplied by alpha, even where alpha is 0.
        EXPECT_NEAR(r->image.pixels[4 * p], 0.5f, 0.01f);
    }
}

TEST_F(Io, IntegerDataFollowReadColorspace) {
    Image img(2, 1, 3, 0.5f);
    ASSERT_TRUE(writeImage(path("a.png"), img));
    const double code = std::round(srgbEncode(0.5) * 255) / 255;  // the stored 8-bit value
    ReadOptions raw;
    raw.colorspace = "linear";  // take the codes as linear values
    auto r = readImage(path("a.png"), raw);
    ASSERT_TRUE(r) << r.error().message;
    EXPECT_NEAR(r->image.pixels[0], code, 1e-6);
    ReadOptions bogus;
    bogus.colorspace = "no-such-space";
    auto bad = readImage(path("a.png"), bogus);
    ASSERT_FALSE(bad);
    EXPECT_NE(bad.error().message.find(path("a.png")), std::string::npos) << bad.error().message;
    EXPECT_NE(bad.error().message.find("no-such-space"), std::string::npos) << bad.error().message;
    EXPECT_NE(bad.error().message.find("sRGB"), std::string::npos) << bad.error().message;
}

// ---- channels ----------------------------------------------------------------

TEST_F(Io, ChannelsAreTakenByName) {
    // Channel order A, B, G, R in the file: R must still land in channel 0.
    std::vector<float> v = {0.4f, 0.3f, 0.2f, 0.1f, 0.8f, 0.7f, 0.6f, 0.5f};
    writeRaw(path("abgr.exr"), 2, 1, {"A", "B", "G", "R"}, OIIO::TypeFloat, v);
    auto r = readImage(path("abgr.exr"));
    ASSERT_TRUE(r) << r.error().message;
    ASSERT_EQ(r->image.channels, 4);
    const PixelBuffer want = {0.1f, 0.2f, 0.3f, 0.4f, 0.5f, 0.6f, 0.7f, 0.8f};
    EXPECT_EQ(r->image.pixels, want);
}

TEST_F(Io, LuminanceIsReplicated) {
    writeRaw(path("y.exr"), 2, 1, {"Y"}, OIIO::TypeFloat, {0.25f, 3.0f});
    auto r = readImage(path("y.exr"));
    ASSERT_TRUE(r) << r.error().message;
    ASSERT_EQ(r->image.channels, 3);
    EXPECT_EQ(r->image.pixels, (PixelBuffer{0.25f, 0.25f, 0.25f, 3.0f, 3.0f, 3.0f}));
    // Grey + alpha PNG: luminance decoded, alpha kept.
    writeRaw(path("ya.png"), 1, 1, {"Y", "A"}, OIIO::TypeUInt8, {1.0f, 0.0f});
    auto g = readImage(path("ya.png"));
    ASSERT_TRUE(g) << g.error().message;
    ASSERT_EQ(g->image.channels, 4);
    EXPECT_EQ(g->image.pixels, (PixelBuffer{1.0f, 1.0f, 1.0f, 0.0f}));
}

TEST_F(Io, MissingColourChannelsAreAnError) {
    writeRaw(path("xyz.exr"), 1, 1, {"X", "Yy", "Z"}, OIIO::TypeFloat, {1, 2, 3});
    auto r = readImage(path("xyz.exr"));
    ASSERT_FALSE(r);
    EXPECT_NE(r.error().message.find("xyz.exr"), std::string::npos);
    for (const char* name : {"X", "Yy", "Z"}) EXPECT_NE(r.error().message.find(name), std::string::npos);
}

// ---- metadata and envmap -----------------------------------------------------

TEST_F(Io, LatlongMetadataAndEnvmapAttribute) {
    Image img(16, 8, 3, 0.5f);
    WriteOptions o;
    o.layout = Layout::latlong;
    o.metadata = {{"ibl:source", "unit test"}, {"Copyright", "CC0"}, {"compression", "none"}};
    auto w = writeImage(path("ll.exr"), img, o);
    ASSERT_TRUE(w) << w.error().message;
    EXPECT_EQ(exrEnvmapAttribute(readBytes(path("ll.exr"))), 0);
    auto in = OIIO::ImageInput::open(path("ll.exr"));
    ASSERT_TRUE(in);
    const OIIO::ImageSpec& spec = in->spec();
    EXPECT_EQ(spec.get_string_attribute("ibl:source"), "unit test");
    EXPECT_EQ(spec.get_string_attribute("Copyright"), "CC0");
    EXPECT_EQ(spec.get_string_attribute("ibl:layout"), "latlong");
    EXPECT_EQ(spec.get_string_attribute("ibl:conventions"), kConventionsVersion);
    // Source-encoding attributes in the metadata do not override the writer.
    EXPECT_NE(spec.get_string_attribute("compression"), "none");
    in.reset();
    auto r = readImage(path("ll.exr"));
    ASSERT_TRUE(r) << r.error().message;
    EXPECT_EQ(r->envmapLayout, Layout::latlong);
    EXPECT_EQ(r->iblLayout, Layout::latlong);
    EXPECT_EQ(r->metadata["ibl:source"], "unit test");
}

TEST_F(Io, VstripIsAnOpenExrCubeMap) {
    Image img(8, 48, 3, 0.5f);
    WriteOptions o;
    o.layout = Layout::vstrip;
    o.format = FileFormat::exrHalf;
    auto w = writeImage(path("cube.exr"), img, o);
    ASSERT_TRUE(w) << w.error().message;
    EXPECT_EQ(exrEnvmapAttribute(readBytes(path("cube.exr"))), 1);
    auto r = readImage(path("cube.exr"));
    ASSERT_TRUE(r) << r.error().message;
    EXPECT_EQ(r->envmapLayout, Layout::vstrip);
    EXPECT_EQ(r->iblLayout, Layout::vstrip);
    EXPECT_EQ(r->metadata["ibl:faceSize"], "8");
    EXPECT_EQ(r->image.pixels, img.pixels);  // 0.5 is exact in half
}

TEST_F(Io, LayoutSizeIsChecked) {
    WriteOptions o;
    o.layout = Layout::vstrip;
    auto w = writeImage(path("bad.exr"), Image(8, 40, 3), o);
    ASSERT_FALSE(w);
    EXPECT_NE(w.error().message.find("bad.exr"), std::string::npos);
    EXPECT_TRUE(listing().empty());
}

// ---- bad inputs ----------------------------------------------------------------

void expectReadError(const std::string& p, const char* what) {
    auto r = readImage(p);
    ASSERT_FALSE(r) << what;
    EXPECT_NE(r.error().message.find(p), std::string::npos) << what << ": " << r.error().message;
    EXPECT_EQ(r.error().message.rfind(p, 0), 0u) << "starts with the file name: " << r.error().message;
    EXPECT_TRUE(isOneLine(r.error().message)) << r.error().message;
}

TEST_F(Io, ReadErrorsNameTheFile) {
    expectReadError(path("missing.exr"), "missing");
    writeBytes(path("empty.exr"), "");
    expectReadError(path("empty.exr"), "empty");
    EXPECT_NE(readImage(path("empty.exr")).error().message.find("empty"), std::string::npos);
    writeBytes(path("text.exr"), "this is not an image\nbut a text file\n");
    expectReadError(path("text.exr"), "text");
    fs::create_directory(path("folder.exr"));
    expectReadError(path("folder.exr"), "folder");
}

TEST_F(Io, TruncatedFilesAreErrors) {
    // Half of a valid file must give an error, never a partly filled image.
    const Image img = randomImage(256, 128, 3, 0.0f, 1.0f);
    std::vector<std::string> names;
    for (auto [name, fmt] : {std::pair{"f.exr", FileFormat::exr}, {"h.exr", FileFormat::exrHalf},
                             {"a.png", FileFormat::png}, {"a.hdr", FileFormat::hdr}}) {
        WriteOptions o;
        o.format = fmt;
        ASSERT_TRUE(writeImage(path(name), img, o)) << name;
        names.push_back(name);
    }
    // JPEG and TIFF readers report truncation only as a message.
    writeRaw(path("a.jpg"), img.width, img.height, {"R", "G", "B"}, OIIO::TypeUInt8,
             std::vector<float>(img.pixels.begin(), img.pixels.end()));
    names.push_back("a.jpg");
    for (const std::string& name : names) {
        const std::string bytes = readBytes(path(name));
        ASSERT_GT(bytes.size(), 1000u) << name;
        const std::string cut = path("cut_" + name);
        writeBytes(cut, bytes.substr(0, bytes.size() / 2));
        expectReadError(cut, name.c_str());
    }
}

TEST_F(Io, MissingOutputFolderIsAnError) {
    const std::string p = path("no/such/folder/out.exr");
    auto w = writeImage(p, Image(4, 2, 3, 1.0f));
    ASSERT_FALSE(w);
    EXPECT_EQ(w.error().message.rfind(p, 0), 0u) << w.error().message;
    EXPECT_NE(w.error().message.find(path("no/such/folder")), std::string::npos) << w.error().message;
    EXPECT_TRUE(listing().empty());
}

TEST_F(Io, FailedWritesLeaveExistingFileAndNoTemporary) {
    const std::string p = path("keep.png");
    ASSERT_TRUE(writeImage(p, Image(4, 2, 3, 0.5f)));
    const std::string before = readBytes(p);
    // Rejected before any file is made: unknown display space, exposure on EXR.
    WriteOptions bad;
    bad.displayColorspace = "nope";
    auto w1 = writeImage(p, Image(4, 2, 3, 0.1f), bad);
    ASSERT_FALSE(w1);
    EXPECT_NE(w1.error().message.find("nope"), std::string::npos);
    // Fails inside the PNG writer, after the temporary file exists: libpng
    // refuses widths above 1,000,000.
    auto w2 = writeImage(p, Image(1000001, 1, 3, 0.1f));
    ASSERT_FALSE(w2);
    EXPECT_EQ(w2.error().message.rfind(p, 0), 0u) << w2.error().message;
    EXPECT_TRUE(isOneLine(w2.error().message));
    EXPECT_EQ(readBytes(p), before);
    EXPECT_EQ(listing(), std::set<std::string>{"keep.png"});
    WriteOptions exposed;
    exposed.exposure = 1.0;
    EXPECT_FALSE(writeImage(path("x.exr"), Image(4, 2, 3), exposed));
    EXPECT_FALSE(writeImage(path("x.tga"), Image(4, 2, 3)));
    EXPECT_FALSE(writeImage(path("x.exr"), Image()));
    EXPECT_EQ(listing(), std::set<std::string>{"keep.png"});
}

TEST_F(Io, OutputOverAFolderIsAnError) {
    fs::create_directory(path("taken.exr"));
    auto w = writeImage(path("taken.exr"), Image(4, 2, 3));
    ASSERT_FALSE(w);
    EXPECT_EQ(w.error().message.rfind(path("taken.exr"), 0), 0u);
    EXPECT_TRUE(fs::is_directory(path("taken.exr")));
}

// ---- faces -------------------------------------------------------------------

Image facesStrip(int n) {
    Image img(n, 6 * n, 3);
    for (int j = 0; j < 6 * n; ++j)
        for (int i = 0; i < n; ++i)
            for (int c = 0; c < 3; ++c) img.at(i, j)[c] = float(j / n) + 0.01f * i + 0.1f * c;
    return img;
}

TEST_F(Io, FacesRoundTrip) {
    const Image strip = facesStrip(8);
    const std::string pattern = path("sky_%s.exr");
    auto w = writeProbe(pattern, strip, Layout::faces);
    ASSERT_TRUE(w) << w.error().message;
    EXPECT_EQ(listing(), (std::set<std::string>{"sky_px.exr", "sky_nx.exr", "sky_py.exr", "sky_ny.exr",
                                                "sky_pz.exr", "sky_nz.exr"}));
    auto pz = readImage(path("sky_pz.exr"));
    ASSERT_TRUE(pz) << pz.error().message;
    ASSERT_EQ(pz->image.width, 8);
    ASSERT_EQ(pz->image.height, 8);
    EXPECT_EQ(pz->image.at(0, 0)[0], 4.0f);  // face 4 is +Z
    EXPECT_EQ(pz->metadata["ibl:face"], "pz");
    EXPECT_EQ(pz->iblLayout, Layout::faces);
    EXPECT_FALSE(pz->envmapLayout);
    auto r = readProbe(pattern, Layout::faces);
    ASSERT_TRUE(r) << r.error().message;
    EXPECT_EQ(r->image.width, 8);
    EXPECT_EQ(r->image.height, 48);
    EXPECT_EQ(r->image.pixels, strip.pixels);
}

TEST_F(Io, FacesPatternNeedsPercentS) {
    auto w = writeProbe(path("sky.exr"), facesStrip(4), Layout::faces);
    ASSERT_FALSE(w);
    EXPECT_NE(w.error().message.find("sky.exr"), std::string::npos);
    EXPECT_NE(w.error().message.find("%s"), std::string::npos);
    auto r = readProbe(path("sky.exr"), Layout::faces);
    ASSERT_FALSE(r);
    EXPECT_NE(r.error().message.find("%s"), std::string::npos);
    EXPECT_TRUE(listing().empty());
}

TEST_F(Io, FacesAreAllOrNothing) {
    fs::create_directory(path("sky_nz.exr"));  // the last face cannot be placed
    auto w = writeProbe(path("sky_%s.exr"), facesStrip(4), Layout::faces);
    ASSERT_FALSE(w);
    EXPECT_NE(w.error().message.find("sky_nz.exr"), std::string::npos) << w.error().message;
    EXPECT_EQ(listing(), std::set<std::string>{"sky_nz.exr"});
}

TEST_F(Io, FacesOfUnequalSizeAreRejected) {
    ASSERT_TRUE(writeProbe(path("sky_%s.exr"), facesStrip(4), Layout::faces));
    ASSERT_TRUE(writeImage(path("sky_py.exr"), Image(5, 5, 3)));
    auto r = readProbe(path("sky_%s.exr"), Layout::faces);
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().message.rfind(path("sky_py.exr"), 0), 0u) << r.error().message;
    ASSERT_TRUE(writeImage(path("sky_py.exr"), Image(4, 3, 3)));
    r = readProbe(path("sky_%s.exr"), Layout::faces);
    ASSERT_FALSE(r);
    EXPECT_NE(r.error().message.find("not square"), std::string::npos) << r.error().message;
}

// ---- output safety (io.h, "Outputs") -----------------------------------------

namespace {
bool isFifo(const std::string& p) { return fs::is_fifo(fs::symlink_status(p)); }

// A pid no process has: above the kernel's pid_max.
long deadPid() {
    std::ifstream f("/proc/sys/kernel/pid_max");
    long maxPid = 4194304;
    f >> maxPid;
    return maxPid + 1;
}

// A noise image (poor compression): w x h RGB, > 1 byte per pixel in every format.
Image noiseImage(int w, int h) { return randomImage(w, h, 3, 0.0f, 1.0f, 7); }
}  // namespace

TEST_F(Io, SpecialFilesAreNeverReplaced) {
    const std::string fifo = path("fifo.exr");
    ASSERT_EQ(::mkfifo(fifo.c_str(), 0666), 0);
    auto w = writeImage(fifo, Image(4, 2, 3, 1.0f));
    ASSERT_FALSE(w);
    EXPECT_EQ(w.error().message, fifo + ": is a FIFO, not a regular file; only regular files are replaced");
    EXPECT_TRUE(isFifo(fifo));
    // A faces set with one special face writes none of them.
    const std::string face = path("sky_py.exr");
    ASSERT_EQ(::mkfifo(face.c_str(), 0666), 0);
    auto f = writeProbe(path("sky_%s.exr"), facesStrip(4), Layout::faces);
    ASSERT_FALSE(f);
    EXPECT_EQ(f.error().message.rfind(face + ": is a FIFO", 0), 0u) << f.error().message;
    EXPECT_EQ(listing(), (std::set<std::string>{"fifo.exr", "sky_py.exr"}));
    // A character device made here when allowed (root): /dev/null's numbers.
    const std::string dev = path("dev.exr");
    if (::mknod(dev.c_str(), S_IFCHR | 0666, makedev(1, 3)) == 0) {
        auto d = writeImage(dev, Image(4, 2, 3, 1.0f));
        ASSERT_FALSE(d);
        EXPECT_NE(d.error().message.find("is a character device"), std::string::npos) << d.error().message;
        EXPECT_TRUE(fs::is_character_file(fs::symlink_status(dev)));
    }
    auto t = outputTarget(fifo);
    ASSERT_FALSE(t);
    EXPECT_EQ(t.error().message, w.error().message);
}

TEST_F(Io, SymbolicLinksAreFollowedToARegularFile) {
    fs::create_directory(path("sub"));
    const std::string target = path("sub/target.exr");
    ASSERT_TRUE(writeImage(target, Image(4, 2, 3, 1.0f)));
    fs::create_symlink("sub/target.exr", path("link.exr"));
    auto t = outputTarget(path("link.exr"));
    ASSERT_TRUE(t);
    EXPECT_EQ(fs::path(*t), fs::canonical(target));
    ASSERT_TRUE(writeImage(path("link.exr"), Image(4, 2, 3, 2.0f)));
    EXPECT_TRUE(fs::is_symlink(path("link.exr")));
    EXPECT_EQ(fs::read_symlink(path("link.exr")), fs::path("sub/target.exr"));
    auto back = readImage(target);
    ASSERT_TRUE(back);
    EXPECT_EQ(back->image.pixels[0], 2.0f);
    for (const auto& e : fs::recursive_directory_iterator(dir_))  // the temporary was in sub/, and is gone
        EXPECT_EQ(e.path().filename().string().find(".tmp."), std::string::npos) << e.path();
    // Links to a missing file, to a FIFO and to a folder are refused, and stay.
    ASSERT_EQ(::mkfifo(path("fifo").c_str(), 0666), 0);
    fs::create_symlink("fifo", path("fifolink.exr"));
    fs::create_symlink("missing.exr", path("dangling.exr"));
    fs::create_symlink("sub", path("dirlink.exr"));
    auto a = writeImage(path("fifolink.exr"), Image(4, 2, 3));
    ASSERT_FALSE(a);
    EXPECT_EQ(a.error().message.rfind(path("fifolink.exr") + ": is a symbolic link to ", 0), 0u) << a.error().message;
    EXPECT_NE(a.error().message.find("a FIFO"), std::string::npos) << a.error().message;
    auto b = writeImage(path("dangling.exr"), Image(4, 2, 3));
    ASSERT_FALSE(b);
    EXPECT_NE(b.error().message.find("symbolic link to a missing file"), std::string::npos) << b.error().message;
    auto c = writeImage(path("dirlink.exr"), Image(4, 2, 3));
    ASSERT_FALSE(c);
    EXPECT_NE(c.error().message.find("a folder"), std::string::npos) << c.error().message;
    EXPECT_TRUE(isFifo(path("fifo")));
    EXPECT_TRUE(fs::is_symlink(path("dangling.exr")));
    EXPECT_FALSE(fs::exists(path("missing.exr")));
    EXPECT_EQ(listing(), (std::set<std::string>{"sub", "link.exr", "fifo", "fifolink.exr", "dangling.exr", "dirlink.exr"}));
}

TEST_F(Io, EmptyNamesAndBadPatternsAreRefused) {
    auto e = writeImage("", Image(4, 2, 3));
    ASSERT_FALSE(e);
    EXPECT_EQ(e.error().message, "the output file name is empty");
    EXPECT_FALSE(writeProbe("", facesStrip(4), Layout::vstrip));
    // Faces: "%%s" was written as "%px"...; mips: "%5d" and "%05d" were literal names.
    auto f = writeProbe(path("f_%%s.exr"), facesStrip(4), Layout::faces);
    ASSERT_FALSE(f);
    EXPECT_EQ(f.error().message.rfind(path("f_%%s.exr") + ": unsupported '%%'", 0), 0u) << f.error().message;
    const std::vector<Image> chain{Image(8, 4, 3, 1.0f), Image(4, 2, 3, 1.0f)};
    for (const char* bad : {"m%5d.exr", "m%05d.exr", "m%x.exr", "m%.exr", "m%"}) {
        auto m = writeProbeMips(path(bad), chain, Layout::latlong);
        ASSERT_FALSE(m) << bad;
        EXPECT_EQ(m.error().message.rfind(path(bad) + ": unsupported '%", 0), 0u) << m.error().message;
    }
    EXPECT_TRUE(listing().empty());
    EXPECT_TRUE(checkOutputPattern("a_%s_%d.exr", true, true));
    EXPECT_TRUE(checkOutputPattern("plain.exr", false, false));
    EXPECT_FALSE(checkOutputPattern("a_%s.exr", false, true));
    EXPECT_FALSE(checkOutputPattern("a_%d.exr", true, false));
    EXPECT_FALSE(checkOutputPattern("a_%s%%.exr", true, false));
}

// A file size limit of `bytes` (RLIMIT_FSIZE, SIGXFSZ ignored) while in
// scope: writes past it fail with EFBIG, like a full disk.
struct FileSizeLimit {
    explicit FileSizeLimit(rlim_t bytes) {
        if (::getrlimit(RLIMIT_FSIZE, &saved) != 0) return;
        oldHandler = std::signal(SIGXFSZ, SIG_IGN);
        rlimit limited = saved;
        limited.rlim_cur = bytes;
        set = ::setrlimit(RLIMIT_FSIZE, &limited) == 0;
    }
    ~FileSizeLimit() {
        if (set) ::setrlimit(RLIMIT_FSIZE, &saved);
        if (oldHandler != SIG_ERR) std::signal(SIGXFSZ, oldHandler);
    }
    FileSizeLimit(const FileSizeLimit&) = delete;
    FileSizeLimit& operator=(const FileSizeLimit&) = delete;
    rlimit saved{};
    void (*oldHandler)(int) = SIG_ERR;
    bool set = false;
};

// A file size limit (RLIMIT_FSIZE, SIGXFSZ ignored) fails writes with
// EFBIG like a full disk: every format's write fails, names the file, keeps
// the old file and leaves no temporary. (OpenImageIO's PNG writer ignored
// this: a truncated PNG was renamed over the old one.)
TEST_F(Io, WriteErrorsFailAndKeepTheOldFile) {
    const Image small(8, 4, 3, 0.5f);
    const Image big = noiseImage(512, 256);
    struct {
        const char* name;
        FileFormat format;
    } const kFiles[] = {{"old.png", FileFormat::png}, {"old.exr", FileFormat::exr},
                        {"old_half.exr", FileFormat::exrHalf}, {"old.hdr", FileFormat::hdr}};
    for (const auto& f : kFiles) {
        WriteOptions o;
        o.format = f.format;
        ASSERT_TRUE(writeImage(path(f.name), small, o));
    }
    std::vector<std::string> before;
    for (const auto& f : kFiles) before.push_back(readBytes(path(f.name)));

    std::vector<std::string> errors;
    std::optional<Result<WriteReport>> m;
    {
        FileSizeLimit limit(64 * 1024);  // the noise image is >= 256 KB in every format
        ASSERT_TRUE(limit.set);
        for (const auto& f : kFiles) {
            WriteOptions o;
            o.format = f.format;
            auto w = writeImage(path(f.name), big, o);
            errors.push_back(w ? std::string("(written)") : w.error().message);
        }
        m = writeProbeMips(path("chain.exr"), {big, noiseImage(256, 128)}, Layout::latlong);
    }

    for (std::size_t k = 0; k < std::size(kFiles); ++k) {
        EXPECT_EQ(errors[k], path(kFiles[k].name) + ": cannot write (File too large)");
        EXPECT_EQ(readBytes(path(kFiles[k].name)), before[k]) << kFiles[k].name;
    }
    // A multi-part EXR is written by OpenEXR itself (OpenImageIO 2.4): its message.
    ASSERT_FALSE(*m);
    EXPECT_EQ(m->error().message.rfind(path("chain.exr") + ": ", 0), 0u) << m->error().message;
    EXPECT_NE(m->error().message.find("File too large"), std::string::npos) << m->error().message;
    EXPECT_EQ(m->error().message.find(".tmp."), std::string::npos) << m->error().message;
    EXPECT_EQ(listing(), (std::set<std::string>{"old.png", "old.exr", "old_half.exr", "old.hdr"}));
}

// The EXR writer gathers OpenEXR's small writes in a buffer of 1 MB
// (exr_codec.cpp, FdOStream): a file smaller than that reaches the disk
// only when the writer ends, and a failure there is still an error.
TEST_F(Io, ExrWriteFailingInItsLastBufferFails) {
    const Image small(8, 4, 3, 0.5f);
    const Image mid = noiseImage(256, 128);  // 393 KB of floats: above the limit, below the buffer
    ASSERT_TRUE(writeImage(path("old.exr"), small));
    ASSERT_TRUE(writeProbeMips(path("chain.exr"), {small, Image(4, 2, 3, 0.5f)}, Layout::latlong));
    const std::string before = readBytes(path("old.exr")), chainBefore = readBytes(path("chain.exr"));

    std::optional<Result<WriteReport>> w, m;
    {
        FileSizeLimit limit(64 * 1024);
        ASSERT_TRUE(limit.set);
        w = writeImage(path("old.exr"), mid);
        m = writeProbeMips(path("chain.exr"), {mid, noiseImage(128, 64)}, Layout::latlong);
    }

    ASSERT_FALSE(*w);
    EXPECT_EQ(w->error().message, path("old.exr") + ": cannot write (File too large)");
    ASSERT_FALSE(*m);
    EXPECT_NE(m->error().message.find("File too large"), std::string::npos) << m->error().message;
    EXPECT_EQ(readBytes(path("old.exr")), before);
    EXPECT_EQ(readBytes(path("chain.exr")), chainBefore);
    EXPECT_EQ(listing(), (std::set<std::string>{"old.exr", "chain.exr"}));
}

TEST_F(Io, StaleTemporariesOfDeadWritersAreRemoved) {
    const std::string dead = std::to_string(deadPid());
    const std::string live = std::to_string(::getpid());
    const std::vector<std::string> kept = {
        ".out.exr.tmp." + live + ".abc123",    // a live process (this one)
        ".out.exr.tmp.abc123",                 // no pid: owner unknown (older versions)
        ".other.exr.tmp." + dead + ".abc123",  // another output's
        ".out.exr.tmp." + dead + ".locked",    // locked: a writer elsewhere holds it
    };
    const std::string stale = ".out.exr.tmp." + dead + ".def456";
    for (const std::string& n : kept) writeBytes(path(n), "x");
    writeBytes(path(stale), "x");
    const int lockFd = ::open(path(kept.back()).c_str(), O_RDONLY);
    ASSERT_GE(lockFd, 0);
    ASSERT_EQ(::flock(lockFd, LOCK_EX), 0);
    ASSERT_TRUE(writeImage(path("out.exr"), Image(4, 2, 3, 1.0f)));
    ::close(lockFd);
    EXPECT_FALSE(fs::exists(path(stale)));
    std::set<std::string> want(kept.begin(), kept.end());
    want.insert("out.exr");
    EXPECT_EQ(listing(), want);
    for (const std::string& n : kept) fs::remove(path(n));  // the fixture refuses leftover temporaries
}

// Float EXR: ZIP where it pays (a smooth image shrinks), none where it does
// not (noisy mantissas); the pixels read back bit for bit either way, and
// the file size follows the choice (exr_codec.cpp kZipWorthIt).
TEST_F(Io, FloatExrIsZipOnlyWhereItPays) {
    Image smoothImage(256, 128, 3);
    for (int j = 0; j < smoothImage.height; ++j)
        for (int i = 0; i < smoothImage.width; ++i)
            for (int c = 0; c < 3; ++c) smoothImage.at(i, j)[c] = float(j / 8) * 0.25f + float(c);  // bands of 8 rows
    const Image noisy = randomImage(256, 128, 3, 0.0f, 1.0f, 11);
    const Image& smooth = smoothImage;
    const std::uintmax_t raw = std::uintmax_t(256) * 128 * 3 * sizeof(float);
    for (const auto& [name, img, want] : {std::tuple{"smooth.exr", &smooth, "zip"}, std::tuple{"noisy.exr", &noisy, "none"}}) {
        auto w = writeImage(path(name), *img);
        ASSERT_TRUE(w) << w.error().message;
        auto in = OIIO::ImageInput::open(path(name));
        ASSERT_TRUE(in);
        EXPECT_EQ(in->spec().get_string_attribute("compression"), want) << name;
        in.reset();
        const std::uintmax_t size = fs::file_size(path(name));
        if (std::string(want) == "zip") EXPECT_LT(size, raw / 2) << name;
        else EXPECT_GT(size, raw) << name;
        auto r = readImage(path(name));
        ASSERT_TRUE(r) << r.error().message;
        ASSERT_EQ(r->image.pixels.size(), img->pixels.size());
        EXPECT_EQ(std::memcmp(r->image.pixels.data(), img->pixels.data(), img->pixels.size() * sizeof(float)), 0) << name;
        // an uncompressed file is written by the calling thread (exr_codec.cpp
        // writeThreads), a compressed one by OpenEXR's workers: the same bytes
        // as a serial write (threads = 1), as a multi-part chain and tiled
        WriteOptions serial;
        serial.threads = 1;
        ASSERT_TRUE(writeImage(path(std::string("serial_") + name), *img, serial));
        EXPECT_EQ(readBytes(path(name)), readBytes(path(std::string("serial_") + name))) << name;
        const Image second = convert(*img, Layout::latlong, Layout::latlong, 128).value();
        WriteOptions tiled, tiledSerial = serial;
        tiled.exrTiled = tiledSerial.exrTiled = true;
        for (const auto& [kind, all, one] : {std::tuple{"chain_", WriteOptions{}, serial}, std::tuple{"tiled_", tiled, tiledSerial}}) {
            const std::string a = path(kind + std::string(name)), b = path(kind + std::string("serial_") + name);
            ASSERT_TRUE(writeProbeMips(a, {*img, second}, Layout::latlong, all)) << kind << name;
            ASSERT_TRUE(writeProbeMips(b, {*img, second}, Layout::latlong, one)) << kind << name;
            EXPECT_EQ(readBytes(a), readBytes(b)) << kind << name;
        }
    }
}
