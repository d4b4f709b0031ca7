// The GPU containers (KTX 2, KTX 1, DDS) read back by readers that share no
// code with the writer: KTX 2 by the npm package ktx-parse under node
// (tests/ktx2_dump.mjs; and ktx-parse's writer, tests/ktx2_make.mjs, makes a
// file for the library's reader), KTX 1 and DDS by the structural readers below,
// written from the specifications. Every level of every face is decoded
// and compared texel by texel with the in-memory level, faces in the GL
// order: GL slot s holds our face kOurFaceOfGlSlot[s] (our +Z is GL's -Z),
// the mapping the GL front end's cube upload is tested with (test_gl.cpp).
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <map>
#include <numeric>
#include <optional>
#include <random>

#include <glm/geometric.hpp>

#include <nlohmann/json.hpp>

#include "ibl/io.h"
#include "ibl/layout.h"
#include "ibl/pixel_format.h"
#include "test_bytes.h"
#include "test_scratch.h"

#ifndef IBL_TESTS_DIR
#define IBL_TESTS_DIR "tests"
#endif

namespace ibl {
namespace {

using test::fileBytes;
using test::u32;

constexpr int kOurFaceOfGlSlot[6] = {0, 1, 2, 3, 5, 4};

// A cube chain of `levels` levels from face size n, every texel distinct.
std::vector<Image> testChain(int n, int levels) {
    std::vector<Image> out;
    for (int k = 0; k < levels; ++k) {
        const int m = n >> k;
        Image img(m, 6 * m, 4, 0.0f);
        for (int y = 0; y < 6 * m; ++y)
            for (int x = 0; x < m; ++x)
                for (int c = 0; c < 4; ++c)
                    img.row(y)[4 * x + c] = c == 3 ? 0.25f * (1 + (x + y) % 4)
                                                   : (k + 1) * (0.5f * (y / m + 1) + 0.03125f * x +
                                                                0.0078125f * (y % m) + 0.25f * c);
        out.push_back(std::move(img));
    }
    return out;
}



// Compares one face's texels (bytes of the file) with our face of the level:
// the decoded file texel equals the codec's round trip of our texel.
void expectFace(PixelFormat f, const std::uint8_t* bytes, const Image& level, int glSlot, const std::string& what) {
    const int n = level.width;
    const std::size_t count = std::size_t(n) * n;
    std::vector<float> fromFile(4 * count), expected(4 * count);
    unpackPixels(f, bytes, count, fromFile.data());
    std::vector<std::uint8_t> packed(count * pixelFormatRow(f).bytesPerTexel);
    PackStats s;
    packPixels(f, level.row(kOurFaceOfGlSlot[glSlot] * n), level.channels, count, packed.data(), s);
    unpackPixels(f, packed.data(), count, expected.data());
    int bad = 0;
    for (std::size_t k = 0; k < 4 * count && bad < 5; ++k)
        if (fromFile[k] != expected[k]) {
            ADD_FAILURE() << what << " slot " << glSlot << " value " << k << ": " << fromFile[k] << " != " << expected[k];
            ++bad;
        }
    // and the texels are those of our face, within the format's precision
    const float* ours = level.row(kOurFaceOfGlSlot[glSlot] * n);
    for (std::size_t t = 0; t < count; ++t)
        for (int c = 0; c < 3; ++c)
            ASSERT_NEAR(fromFile[4 * t + c], ours[4 * t + c], 0.02 * ours[4 * t + c]) << what << " slot " << glSlot;
}

struct FormatCase {
    PixelFormat format;
    std::uint32_t vkFormat, typeSize;  // from the Vulkan specification's VkFormat values
    int bytes;
    // DFD samples: bit offset, bit length, channel id (R 0, G 1, B 2, A 15), qualifier bits
    std::vector<std::array<std::uint32_t, 4>> samples;
};

const std::vector<FormatCase>& formatCases() {
    static const std::vector<FormatCase> cases = {
        {PixelFormat::rgba16f, 97, 2, 8, {{0, 16, 0, 0xC0}, {16, 16, 1, 0xC0}, {32, 16, 2, 0xC0}, {48, 16, 15, 0xC0}}},
        {PixelFormat::rgba32f, 109, 4, 16, {{0, 32, 0, 0xC0}, {32, 32, 1, 0xC0}, {64, 32, 2, 0xC0}, {96, 32, 15, 0xC0}}},
        {PixelFormat::r11g11b10f, 122, 4, 4, {{0, 11, 0, 0x80}, {11, 11, 1, 0x80}, {22, 10, 2, 0x80}}},
        {PixelFormat::rgb9e5, 123, 4, 4,
         {{0, 9, 0, 0}, {27, 5, 0, 0x20}, {9, 9, 1, 0}, {27, 5, 1, 0x20}, {18, 9, 2, 0}, {27, 5, 2, 0x20}}},
        {PixelFormat::rgbm, 37, 1, 4, {{0, 8, 0, 0}, {8, 8, 1, 0}, {16, 8, 2, 0}, {24, 8, 15, 0}}},
        {PixelFormat::rgbd, 37, 1, 4, {{0, 8, 0, 0}, {8, 8, 1, 0}, {16, 8, 2, 0}, {24, 8, 15, 0}}},
    };
    return cases;
}

class GpuContainers : public test::ScratchDirTest {
protected:
    GpuContainers() : ScratchDirTest("gpu_containers") {}
    // Writes the 3-level test chain of face size 8 as `name` in `f`.
    std::vector<Image> write(const std::string& name, PixelFormat f) {
        std::vector<Image> chain = testChain(8, 3);
        WriteOptions o;
        o.pixelFormat = f;
        o.metadata["ibl:source"] = "test.exr";
        std::vector<Metadata> perLevel(3);
        for (int k = 0; k < 3; ++k) perLevel[k]["ibl:roughness"] = std::to_string(k * 0.5);
        auto r = writeProbeMips(path(name), chain, Layout::vstrip, o, perLevel);
        EXPECT_TRUE(r) << (r ? "" : r.error().message);
        return chain;
    }
};

std::string ktxParseModule() {
    if (const char* env = std::getenv("IBL_KTX_PARSE"); env && *env) return env;
    return "/usr/local/lib/ibl-node/node_modules/ktx-parse/dist/index.mjs";
}

// The command that dumps `file` with ktx-parse into `outDir` (created).
std::string ktx2DumpCommand(const std::string& file, const std::string& outDir) {
    std::filesystem::create_directories(outDir);
    return "node " IBL_TESTS_DIR "/ktx2_dump.mjs '" + ktxParseModule() + "' '" + file + "' '" + outDir + "'";
}

// Runs a ktx2DumpCommand and returns what it printed (its JSON), nullopt
// when it failed.
std::optional<std::string> runKtx2Dump(const std::string& cmd) {
    FILE* pipe = ::popen(cmd.c_str(), "r");
    if (!pipe) return std::nullopt;
    std::string text;
    char buf[4096];
    for (std::size_t got; (got = std::fread(buf, 1, sizeof buf, pipe)) > 0;) text.append(buf, got);
    if (::pclose(pipe) != 0) return std::nullopt;
    return text;
}

// One policy for a missing reader: the test is skipped, naming what is
// missing (`if (auto why = missingKtxParse()) GTEST_SKIP() << *why;`).
std::optional<std::string> missingKtxParse() {
    if (std::filesystem::exists(ktxParseModule()) && std::system("node --version > /dev/null 2>&1") == 0)
        return std::nullopt;
    return ktxParseModule() + " or node is missing (`make setup` installs ktx-parse with npm)";
}

TEST_F(GpuContainers, Ktx2ReadBackByKtxParse) {
    if (auto why = missingKtxParse()) GTEST_SKIP() << *why;
    for (const FormatCase& fc : formatCases()) {
        const std::string name = enumName(kPixelFormatNames, fc.format);
        SCOPED_TRACE(name);
        const std::vector<Image> chain = write(name + ".ktx2", fc.format);
        const std::string outDir = path(name + "_levels");
        const std::string cmd = ktx2DumpCommand(path(name + ".ktx2"), outDir);
        const std::optional<std::string> text = runKtx2Dump(cmd);
        ASSERT_TRUE(text) << cmd;
        const nlohmann::json j = nlohmann::json::parse(*text);
        EXPECT_EQ(j["vkFormat"], fc.vkFormat);
        EXPECT_EQ(j["typeSize"], fc.typeSize);
        EXPECT_EQ(j["pixelWidth"], 8);
        EXPECT_EQ(j["pixelHeight"], 8);
        EXPECT_EQ(j["pixelDepth"], 0);
        EXPECT_EQ(j["layerCount"], 0);
        EXPECT_EQ(j["faceCount"], 6);
        EXPECT_EQ(j["levelCount"], 3);
        EXPECT_EQ(j["supercompressionScheme"], 0);
        const auto& dfd = j["dfd"];
        EXPECT_EQ(dfd["vendorId"], 0);
        EXPECT_EQ(dfd["descriptorType"], 0);
        EXPECT_EQ(dfd["versionNumber"], 2);
        EXPECT_EQ(dfd["colorModel"], 1);        // KHR_DF_MODEL_RGBSDA
        EXPECT_EQ(dfd["colorPrimaries"], 1);    // KHR_DF_PRIMARIES_BT709
        EXPECT_EQ(dfd["transferFunction"], 1);  // KHR_DF_TRANSFER_LINEAR
        EXPECT_EQ(dfd["flags"], 0);             // straight alpha
        EXPECT_EQ(dfd["texelBlockDimension"], nlohmann::json::array({0, 0, 0, 0}));
        EXPECT_EQ(dfd["bytesPlane"][0], fc.bytes);
        ASSERT_EQ(dfd["samples"].size(), fc.samples.size());
        for (std::size_t s = 0; s < fc.samples.size(); ++s) {
            const auto& sj = dfd["samples"][s];
            EXPECT_EQ(sj["bitOffset"], fc.samples[s][0]) << s;
            EXPECT_EQ(std::uint32_t(sj["bitLength"]) + 1, fc.samples[s][1]) << s;
            EXPECT_EQ(sj["channelType"], fc.samples[s][2] | fc.samples[s][3]) << s;
        }
        // float formats: the [-1, 1] (signed) or [0, 1] range as float bits
        if (fc.format == PixelFormat::rgba16f || fc.format == PixelFormat::rgba32f) {
            EXPECT_EQ(dfd["samples"][0]["sampleLower"], 0xBF800000u);
            EXPECT_EQ(dfd["samples"][0]["sampleUpper"], 0x3F800000u);
        }
        // (the values Khronos' dfdutils writes for these VkFormats: UNORM
        // 0 .. 2^bits - 1; UFLOAT 0.0f .. 1.0f; E5B9G9R9's mantissas 0 .. 8448,
        // its exponent samples bias 15 .. 31)
        if (fc.format == PixelFormat::rgbm) {
            EXPECT_EQ(dfd["samples"][0]["sampleUpper"], 255u);
        }
        if (fc.format == PixelFormat::r11g11b10f) {
            EXPECT_EQ(dfd["samples"][2]["sampleLower"], 0u);
            EXPECT_EQ(dfd["samples"][2]["sampleUpper"], 0x3F800000u);
        }
        if (fc.format == PixelFormat::rgb9e5) {
            for (int k : {0, 2, 4}) {
                EXPECT_EQ(dfd["samples"][k]["sampleLower"], 0u);
                EXPECT_EQ(dfd["samples"][k]["sampleUpper"], 8448u);
                EXPECT_EQ(dfd["samples"][k + 1]["sampleLower"], 15u);
                EXPECT_EQ(dfd["samples"][k + 1]["sampleUpper"], 31u);
            }
        }
        const auto& kv = j["keyValue"];
        EXPECT_EQ(std::string(kv["KTXwriter"]).rfind("ibl ", 0), 0u) << kv.dump();
        EXPECT_EQ(kv["KTXorientation"], "rd");
        EXPECT_EQ(kv["ibl:source"], "test.exr");
        EXPECT_EQ(kv["ibl:roughness[2]"], std::to_string(1.0));
        EXPECT_NE(std::string(kv["ibl:pixelFormat"]).find(name), std::string::npos);
        // the level index (KTX 2.0, 3.9): level 0 first in the index, the
        // data smallest level first in the file, each level at a multiple of
        // lcm(texel size, 4), level 0 ending the file
        const std::vector<std::uint8_t> file = fileBytes(path(name + ".ktx2"));
        const std::size_t align = std::lcm(std::size_t(fc.bytes), std::size_t(4));
        auto u64 = [&](std::size_t at) { return u32(file, at) | std::uint64_t(u32(file, at + 4)) << 32; };
        for (int k = 0; k < 3; ++k) {
            const std::uint64_t offset = u64(80 + 24 * k), length = u64(88 + 24 * k);
            EXPECT_EQ(offset % align, 0u) << k;
            if (k > 0) {
                EXPECT_LE(offset + length, u64(80 + 24 * (k - 1))) << k;  // before the larger level
            } else {
                EXPECT_EQ(offset + length, file.size());
            }
        }
        for (int k = 0; k < 3; ++k) {
            const int n = 8 >> k;
            const std::size_t faceBytes = std::size_t(n) * n * fc.bytes;
            EXPECT_EQ(j["levels"][k]["byteLength"], 6 * faceBytes);
            EXPECT_EQ(j["levels"][k]["uncompressedByteLength"], 6 * faceBytes);
            const std::vector<std::uint8_t> level = fileBytes(outDir + "/level" + std::to_string(k) + ".bin");
            ASSERT_EQ(level.size(), 6 * faceBytes);
            for (int slot = 0; slot < 6; ++slot)
                expectFace(fc.format, level.data() + slot * faceBytes, chain[k], slot, "level " + std::to_string(k));
        }
    }
}

TEST_F(GpuContainers, Ktx2LevelsEqualTheExrLevels) {
    // The same chain written as a float multi-part EXR and as an RGBA32F
    // KTX 2: ktx-parse's level k, face slot s, is the EXR part k's face
    // kOurFaceOfGlSlot[s], bit for bit.
    if (auto why = missingKtxParse()) GTEST_SKIP() << *why;
    const std::vector<Image> chain = write("chain.ktx2", PixelFormat::rgba32f);
    ASSERT_TRUE(writeProbeMips(path("chain.exr"), chain, Layout::vstrip, {}));
    const std::string outDir = path("levels");
    const std::string cmd = ktx2DumpCommand(path("chain.ktx2"), outDir) + " > /dev/null";
    ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
    for (int k = 0; k < 3; ++k) {
        auto exr = readImage(path("chain.exr"), ReadOptions{.part = k});
        ASSERT_TRUE(exr) << exr.error().message;
        const Image& img = exr->image;
        const int n = 8 >> k;
        ASSERT_EQ(img.width, n);
        const std::vector<std::uint8_t> level = fileBytes(outDir + "/level" + std::to_string(k) + ".bin");
        ASSERT_EQ(level.size(), std::size_t(6 * n * n * 16));
        std::vector<float> texels(level.size() / 4);
        std::memcpy(texels.data(), level.data(), level.size());
        for (int slot = 0; slot < 6; ++slot)
            for (int t = 0; t < n * n; ++t)
                for (int c = 0; c < img.channels; ++c)
                    ASSERT_EQ(texels[(slot * n * n + t) * 4 + c], img.row(kOurFaceOfGlSlot[slot] * n)[t * img.channels + c])
                        << "level " << k << " slot " << slot << " texel " << t;
    }
}

// GL's cube-map face selection (OpenGL 4.6 core, table 8.19): the slot of
// the major axis of d and the face coordinates (s, t) in [0, 1], t = 0 the
// first row of the face's data.
int glCubeLookup(const dvec3& d, double& s, double& t) {
    const double ax = std::fabs(d.x), ay = std::fabs(d.y), az = std::fabs(d.z);
    int slot;
    double sc, tc, ma;
    if (ax >= ay && ax >= az) {
        slot = d.x > 0 ? 0 : 1, sc = d.x > 0 ? -d.z : d.z, tc = -d.y, ma = ax;
    } else if (ay >= az) {
        slot = d.y > 0 ? 2 : 3, sc = d.x, tc = d.y > 0 ? d.z : -d.z, ma = ay;
    } else {
        slot = d.z > 0 ? 4 : 5, sc = d.z > 0 ? d.x : -d.x, tc = -d.y, ma = az;
    }
    s = (sc / ma + 1) / 2;
    t = (tc / ma + 1) / 2;
    return slot;
}

// An image written without a layout is one 2D texture (the DFG table of
// `ibl dfg`): ktx-parse reads faceCount 1, the image's own height and one
// level holding the texels row by row, first row first, alpha 1.
TEST_F(GpuContainers, Ktx2TextureWithoutLayoutReadBackByKtxParse) {
    if (auto why = missingKtxParse()) GTEST_SKIP() << *why;
    Image img(5, 3, 3);
    for (std::size_t k = 0; k < img.pixels.size(); ++k) img.pixels[k] = 0.25f * static_cast<float>(k);
    WriteOptions opt;
    opt.pixelFormat = PixelFormat::rgba32f;
    ASSERT_TRUE(writeImage(path("table.ktx2"), img, opt));
    const std::string outDir = path("table_levels");
    const std::string cmd = ktx2DumpCommand(path("table.ktx2"), outDir);
    const std::optional<std::string> text = runKtx2Dump(cmd);
    ASSERT_TRUE(text) << cmd;
    const nlohmann::json j = nlohmann::json::parse(*text);
    EXPECT_EQ(j["pixelWidth"], 5);
    EXPECT_EQ(j["pixelHeight"], 3);
    EXPECT_EQ(j["faceCount"], 1);
    EXPECT_EQ(j["levelCount"], 1);
    const std::vector<std::uint8_t> level = fileBytes(outDir + "/level0.bin");
    ASSERT_EQ(level.size(), std::size_t(5 * 3 * 16));
    for (int p = 0; p < 15; ++p)
        for (int c = 0; c < 4; ++c) {
            float v;
            std::memcpy(&v, level.data() + 16 * p + 4 * c, 4);
            ASSERT_EQ(v, c < 3 ? img.pixels[3 * p + c] : 1.0f) << "texel " << p << " channel " << c;
        }
}

TEST_F(GpuContainers, Ktx2SampledTheGlWayGivesOurTexel) {
    // A GL application binds the file's faces to GL_TEXTURE_CUBE_MAP_POSITIVE_X
    // + slot in file order and looks up our direction w at GL's (w.x, w.y,
    // -w.z) (CONVENTIONS.md): the texel it selects by GL's table must be
    // our texel at w. CPU-only: GL's selection rule written from its spec.
    if (auto why = missingKtxParse()) GTEST_SKIP() << *why;
    const std::vector<Image> chain = write("gl.ktx2", PixelFormat::rgba32f);
    const std::string outDir = path("levels");
    const std::string cmd = ktx2DumpCommand(path("gl.ktx2"), outDir) + " > /dev/null";
    ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
    const std::vector<std::uint8_t> level = fileBytes(outDir + "/level0.bin");
    const int n = 8;
    ASSERT_EQ(level.size(), std::size_t(6 * n * n * 16));
    std::mt19937 rng(19);
    std::normal_distribution<double> g;
    int checked = 0;
    for (int k = 0; k < 5000; ++k) {
        const dvec3 w = glm::normalize(dvec3(g(rng), g(rng), g(rng)));
        double a, b, s, t;
        const int face = cubeDirectionToFace(w, a, b);
        const int slot = glCubeLookup(dvec3(w.x, w.y, -w.z), s, t);
        const double ui = (a + 1) / 2 * n, vj = (b + 1) / 2 * n;
        if (std::fabs(ui - std::round(ui)) < 1e-6 || std::fabs(vj - std::round(vj)) < 1e-6) continue;
        const int i = std::min(n - 1, int(ui)), j = std::min(n - 1, int(vj));
        const int col = std::min(n - 1, int(s * n)), row = std::min(n - 1, int(t * n));
        float texel[4];
        std::memcpy(texel, level.data() + ((std::size_t(slot) * n + row) * n + col) * 16, 16);
        for (int c = 0; c < 4; ++c)
            ASSERT_EQ(texel[c], chain[0].at(i, face * n + j)[c]) << "direction " << w.x << "," << w.y << "," << w.z;
        ++checked;
    }
    EXPECT_GT(checked, 4900);
}

TEST_F(GpuContainers, ReadsAKtx2WrittenByKtxParse) {
    // The other direction: a cube written by ktx-parse's write()
    // (tests/ktx2_make.mjs) read by readImage. GL slot s of level k must
    // become our face kOurFaceOfGlSlot[s] of the vstrip, rows as they are.
    if (auto why = missingKtxParse()) GTEST_SKIP() << *why;
    const std::string cmd = "node " IBL_TESTS_DIR "/ktx2_make.mjs '" + ktxParseModule() + "' '" + path("made.ktx2") + "'";
    ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
    for (int k = 0; k < 2; ++k) {
        auto r = readImage(path("made.ktx2"), ReadOptions{.part = k});
        ASSERT_TRUE(r) << r.error().message;
        const int n = 4 >> k;
        ASSERT_EQ(r->image.width, n);
        ASSERT_EQ(r->image.height, 6 * n);
        ASSERT_EQ(r->image.channels, 4);
        EXPECT_EQ(r->metadata["KTXorientation"], "rd");
        for (int s = 0; s < 6; ++s)
            for (int y = 0; y < n; ++y)
                for (int x = 0; x < n; ++x) {
                    const float* p = r->image.at(x, kOurFaceOfGlSlot[s] * n + y);
                    const float want[4] = {1.0f + s + 0.125f * x, 2.0f + 0.0625f * y, 3.0f + 10.0f * k, 0.5f};
                    for (int c = 0; c < 4; ++c)
                        ASSERT_EQ(p[c], want[c]) << "level " << k << " slot " << s << " texel " << x << "," << y;
                }
    }
}

TEST_F(GpuContainers, Ktx1StructureFromTheSpecification) {
    // KTX 1.1: 12-byte identifier, endianness, glType, glTypeSize, glFormat,
    // glInternalFormat, glBaseInternalFormat, width, height, depth, array
    // elements, faces, levels, key/value bytes; per level imageSize (one
    // face) and six faces, each padded to 4 bytes.
    struct Gl {
        PixelFormat f;
        std::uint32_t type, typeSize, format, internal;  // from the GL 4.6 enums
        int bytes;
    };
    const Gl cases[] = {{PixelFormat::rgba16f, 0x140B, 2, 0x1908, 0x881A, 8},
                        {PixelFormat::rgba32f, 0x1406, 4, 0x1908, 0x8814, 16},
                        {PixelFormat::r11g11b10f, 0x8C3B, 4, 0x1907, 0x8C3A, 4},
                        {PixelFormat::rgb9e5, 0x8C3E, 4, 0x1907, 0x8C3D, 4},
                        {PixelFormat::rgbm, 0x1401, 1, 0x1908, 0x8058, 4}};
    const std::uint8_t id[12] = {0xAB, 'K', 'T', 'X', ' ', '1', '1', 0xBB, '\r', '\n', 0x1A, '\n'};
    for (const Gl& g : cases) {
        const std::string name = std::string(enumName(kPixelFormatNames, g.f)) + ".ktx";
        SCOPED_TRACE(name);
        const std::vector<Image> chain = write(name, g.f);
        const std::vector<std::uint8_t> b = fileBytes(path(name));
        ASSERT_GE(b.size(), 64u);
        EXPECT_EQ(std::memcmp(b.data(), id, 12), 0);
        EXPECT_EQ(u32(b, 12), 0x04030201u);
        EXPECT_EQ(u32(b, 16), g.type);
        EXPECT_EQ(u32(b, 20), g.typeSize);
        EXPECT_EQ(u32(b, 24), g.format);
        EXPECT_EQ(u32(b, 28), g.internal);
        EXPECT_EQ(u32(b, 32), g.format);
        EXPECT_EQ(u32(b, 36), 8u);
        EXPECT_EQ(u32(b, 40), 8u);
        EXPECT_EQ(u32(b, 44), 0u);
        EXPECT_EQ(u32(b, 48), 0u);
        EXPECT_EQ(u32(b, 52), 6u);
        EXPECT_EQ(u32(b, 56), 3u);
        const std::uint32_t kvBytes = u32(b, 60);
        EXPECT_EQ(kvBytes % 4, 0u);
        // key/value pairs: length, "key\0value\0", padding to 4
        std::map<std::string, std::string> kv;
        for (std::size_t at = 64; at < 64 + kvBytes;) {
            const std::uint32_t len = u32(b, at);
            const std::string entry(reinterpret_cast<const char*>(b.data() + at + 4), len);
            const std::size_t nul = entry.find('\0');
            ASSERT_NE(nul, std::string::npos);
            kv[entry.substr(0, nul)] = std::string(entry.c_str() + nul + 1);
            at += 4 + (len + 3) / 4 * 4;
        }
        EXPECT_EQ(kv["KTXorientation"], "S=r,T=d");
        EXPECT_EQ(kv["ibl:source"], "test.exr");
        EXPECT_EQ(kv["KTXwriter"].rfind("ibl ", 0), 0u);
        std::size_t at = 64 + kvBytes;
        for (int k = 0; k < 3; ++k) {
            const int n = 8 >> k;
            const std::uint32_t imageSize = u32(b, at);
            EXPECT_EQ(imageSize, std::uint32_t(n * n * g.bytes));  // one face of a non-array cube map
            at += 4;
            for (int slot = 0; slot < 6; ++slot) {
                ASSERT_LE(at + imageSize, b.size());
                expectFace(g.f, b.data() + at, chain[k], slot, "level " + std::to_string(k));
                at += (imageSize + 3) / 4 * 4;  // cubePadding
            }
            at = (at + 3) / 4 * 4;  // mipPadding
        }
        EXPECT_EQ(at, b.size());  // the imageSizes account for every byte
    }
}

TEST_F(GpuContainers, DdsStructureFromTheSpecification) {
    // DDS: "DDS ", DDS_HEADER (124 bytes), DDS_HEADER_DXT10 (20 bytes), then
    // each face (array slice) with its mip chain, largest first.
    struct Dx {
        PixelFormat f;
        std::uint32_t dxgi;  // dxgiformat.h
        int bytes;
    };
    for (const Dx& d : {Dx{PixelFormat::rgba16f, 10, 8}, Dx{PixelFormat::rgba32f, 2, 16}, Dx{PixelFormat::r11g11b10f, 26, 4}}) {
        const std::string name = std::string(enumName(kPixelFormatNames, d.f)) + ".dds";
        SCOPED_TRACE(name);
        const std::vector<Image> chain = write(name, d.f);
        const std::vector<std::uint8_t> b = fileBytes(path(name));
        ASSERT_GE(b.size(), 148u);
        EXPECT_EQ(std::memcmp(b.data(), "DDS ", 4), 0);
        EXPECT_EQ(u32(b, 4), 124u);
        EXPECT_EQ(u32(b, 8) & 0x1007u, 0x1007u);  // CAPS | HEIGHT | WIDTH | PIXELFORMAT
        EXPECT_EQ(u32(b, 8) & 0x20000u, 0x20000u);  // MIPMAPCOUNT
        EXPECT_EQ(u32(b, 12), 8u);
        EXPECT_EQ(u32(b, 16), 8u);
        EXPECT_EQ(u32(b, 28), 3u);
        EXPECT_EQ(u32(b, 76), 32u);   // DDS_PIXELFORMAT size
        EXPECT_EQ(u32(b, 80), 0x4u);  // DDPF_FOURCC
        EXPECT_EQ(std::memcmp(b.data() + 84, "DX10", 4), 0);
        EXPECT_EQ(u32(b, 108) & 0x401008u, 0x401008u);  // TEXTURE | COMPLEX | MIPMAP
        EXPECT_EQ(u32(b, 112), 0xFE00u);                // CUBEMAP and all six faces
        EXPECT_EQ(u32(b, 128), d.dxgi);
        EXPECT_EQ(u32(b, 132), 3u);    // TEXTURE2D
        EXPECT_EQ(u32(b, 136), 0x4u);  // TEXTURECUBE
        EXPECT_EQ(u32(b, 140), 1u);    // one cube
        std::size_t at = 148;
        for (int slot = 0; slot < 6; ++slot)
            for (int k = 0; k < 3; ++k) {
                const std::size_t face = std::size_t(8 >> k) * (8 >> k) * d.bytes;
                ASSERT_LE(at + face, b.size());
                expectFace(d.f, b.data() + at, chain[k], slot, "level " + std::to_string(k));
                at += face;
            }
        EXPECT_EQ(at, b.size());
    }
}

TEST_F(GpuContainers, RefusalsLeaveNoFile) {
    std::vector<Image> chain = testChain(8, 2);
    WriteOptions o;
    o.pixelFormat = PixelFormat::rgb9e5;
    auto r = writeProbeMips(path("a.dds"), chain, Layout::vstrip, o);  // DDS has no RGB9E5
    ASSERT_FALSE(r);
    EXPECT_NE(r.error().message.find("a.dds"), std::string::npos) << r.error().message;
    auto wrongLayout = writeProbe(path("b.ktx2"), Image(16, 8, 3, 1.0f), Layout::latlong);
    ASSERT_FALSE(wrongLayout);
    EXPECT_NE(wrongLayout.error().message.find("cube map"), std::string::npos) << wrongLayout.error().message;
    chain[1] = Image(3, 18, 4, 1.0f);  // level 1 of faces 3, not 4
    auto badChain = writeProbeMips(path("c.ktx"), chain, Layout::vstrip, {});
    ASSERT_FALSE(badChain);
    EXPECT_NE(badChain.error().message.find("mip level 1"), std::string::npos) << badChain.error().message;
    WriteOptions conflict;
    conflict.format = FileFormat::exr;
    auto mismatch = writeProbe(path("d.ktx2"), testChain(4, 1)[0], Layout::vstrip, conflict);
    ASSERT_FALSE(mismatch);
    EXPECT_NE(mismatch.error().message.find("contradicts"), std::string::npos) << mismatch.error().message;
    for (const char* name : {"a.dds", "b.ktx2", "c.ktx", "d.ktx2"}) EXPECT_FALSE(std::filesystem::exists(path(name))) << name;
}

TEST_F(GpuContainers, ClampedValuesAreReported) {
    std::vector<Image> chain = testChain(4, 1);
    chain[0].row(0)[0] = 1e6f;   // above every 16-bit float's range
    chain[0].row(0)[1] = -1.0f;  // negative: clamped by the unsigned formats
    WriteOptions o;
    o.pixelFormat = PixelFormat::r11g11b10f;
    auto r = writeProbe(path("a.ktx2"), chain[0], Layout::vstrip, o);
    ASSERT_TRUE(r) << r.error().message;
    EXPECT_EQ(r->halfOverflow, 1u);
    EXPECT_EQ(r->overflowLimit, 65024.0);
    EXPECT_EQ(r->negativeClamped, 1u);
    EXPECT_TRUE(r->alphaDropped);
    o.pixelFormat = PixelFormat::rgba16f;
    auto h = writeProbe(path("b.ktx2"), chain[0], Layout::vstrip, o);
    ASSERT_TRUE(h) << h.error().message;
    EXPECT_EQ(h->halfOverflow, 1u);
    EXPECT_EQ(h->negativeClamped, 0u);  // half is signed
    EXPECT_FALSE(h->alphaDropped);
}

}  // namespace
}  // namespace ibl
