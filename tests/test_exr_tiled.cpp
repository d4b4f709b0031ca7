// Tiled MIP-mapped EXR output (WriteOptions::exrTiled) read back by readers
// that share no code with the writer: OpenEXR's own tiled API
// (TiledInputFile: tile description, level sizes, every level's pixels)
// and OpenImageIO (subimage 0, miplevel k). The chain's levels must come
// back bit for bit; the levels OpenEXR adds below the chain are checked
// against solid-angle averages computed here from CONVENTIONS.md's exact
// texel solid angles (cube: A(x, y) = atan2(xy, sqrt(x^2 + y^2 + 1));
// latlong: (2 pi / W)(cos(pi j / H) - cos(pi (j + 1) / H))).
#include <cmath>
#include <cstring>
#include <filesystem>
#include <random>

#include <Imath/half.h>
#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfEnvmapAttribute.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfStandardAttributes.h>
#include <OpenEXR/ImfStringAttribute.h>
#include <OpenEXR/ImfTiledInputFile.h>
#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/imageio.h>

#include "ibl/io.h"
#include "test_scratch.h"

namespace ibl {
namespace {

constexpr double kPi = 3.14159265358979323846;

// A vstrip chain: level k of face size n >> k, random RGBA values.
std::vector<Image> randomChain(int n, int levels, unsigned seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(0.0f, 4.0f);
    std::vector<Image> out;
    for (int k = 0; k < levels; ++k) {
        const int m = n >> k;
        Image img(m, 6 * m, 4, 0.0f);
        for (float& v : img.pixels) v = u(rng);
        out.push_back(std::move(img));
    }
    return out;
}

// CONVENTIONS.md: the solid angle of cube texel (i, j) of face size n.
double cubeTexelSr(int i, int j, int n) {
    auto a = [](double x, double y) { return std::atan2(x * y, std::sqrt(x * x + y * y + 1)); };
    const double x0 = 2.0 * i / n - 1, x1 = 2.0 * (i + 1) / n - 1, y0 = 2.0 * j / n - 1, y1 = 2.0 * (j + 1) / n - 1;
    return a(x0, y0) - a(x0, y1) - a(x1, y0) + a(x1, y1);
}
double latlongRowSr(int j, int w, int h) { return 2 * kPi / w * (std::cos(kPi * j / h) - std::cos(kPi * (j + 1) / h)); }

// Level `level` of a tiled file through OpenEXR's own tiled API, RGBA floats.
Image readExrLevel(const std::string& path, int level) {
    Imf::TiledInputFile in(path.c_str());
    const Imath::Box2i dw = in.dataWindowForLevel(level);
    const int w = dw.max.x - dw.min.x + 1, h = dw.max.y - dw.min.y + 1;
    Image img(w, h, 4, 0.0f);
    Imf::FrameBuffer fb;
    const char* names[4] = {"R", "G", "B", "A"};
    for (int c = 0; c < 4; ++c)
        fb.insert(names[c], Imf::Slice::Make(Imf::FLOAT, img.pixels.data() + c, dw, 16, 16 * std::size_t(w)));
    in.setFrameBuffer(fb);
    in.readTiles(0, in.numXTiles(level) - 1, 0, in.numYTiles(level) - 1, level);
    return img;
}

// Level k through OpenImageIO (subimage 0, miplevel k), RGBA floats.
Image readOiioLevel(const std::string& path, int level) {
    auto in = OIIO::ImageInput::open(path);
    if (!in) {
        ADD_FAILURE() << OIIO::geterror();
        return {};
    }
    if (!in->seek_subimage(0, level)) {
        ADD_FAILURE() << path << ": OpenImageIO has no miplevel " << level;
        return {};
    }
    const OIIO::ImageSpec& spec = in->spec();
    Image img(spec.width, spec.height, spec.nchannels, 0.0f);
    EXPECT_TRUE(in->read_image(0, level, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, img.pixels.data()));
    return img;
}

void expectBitIdentical(const Image& a, const Image& b, const std::string& what) {
    ASSERT_EQ(a.width, b.width) << what;
    ASSERT_EQ(a.height, b.height) << what;
    ASSERT_EQ(a.channels, b.channels) << what;
    EXPECT_EQ(std::memcmp(a.pixels.data(), b.pixels.data(), a.pixels.size() * sizeof(float)), 0) << what;
}

class ExrTiled : public test::ScratchDirTest {
protected:
    ExrTiled() : ScratchDirTest("exr_tiled") {}
    std::vector<Metadata> roughness(int levels) {
        std::vector<Metadata> md(levels);
        for (int k = 0; k < levels; ++k) md[k]["ibl:roughness"] = std::to_string(k) + "/" + std::to_string(levels - 1);
        return md;
    }
};

TEST_F(ExrTiled, ChainLevelsComeBackBitForBitThroughOpenExrAndOpenImageIo) {
    const std::vector<Image> chain = randomChain(16, 3, 7);
    WriteOptions o;
    o.exrTiled = true;
    o.metadata["ibl:source"] = "test";
    ASSERT_TRUE(writeProbeMips(path("t.exr"), chain, Layout::vstrip, o, roughness(3)));
    WriteOptions multi = o;
    multi.exrTiled = false;
    ASSERT_TRUE(writeProbeMips(path("m.exr"), chain, Layout::vstrip, multi, roughness(3)));

    Imf::TiledInputFile in(path("t.exr").c_str());
    const Imf::TileDescription& td = in.header().tileDescription();
    EXPECT_EQ(td.mode, Imf::MIPMAP_LEVELS);
    EXPECT_EQ(td.roundingMode, Imf::ROUND_DOWN);
    EXPECT_EQ(td.xSize, 64u);
    EXPECT_EQ(td.ySize, 64u);
    EXPECT_EQ(in.numLevels(), 7);  // floor(log2(96)) + 1
    ASSERT_TRUE(Imf::hasEnvmap(in.header()));
    EXPECT_EQ(Imf::envmap(in.header()), Imf::ENVMAP_CUBE);
    const auto* r2 = in.header().findTypedAttribute<Imf::StringAttribute>("ibl:roughness[2]");
    ASSERT_NE(r2, nullptr);
    EXPECT_EQ(r2->value(), "2/2");
    ASSERT_NE(in.header().findTypedAttribute<Imf::StringAttribute>("ibl:mipTail"), nullptr);
    for (int k = 0; k < 7; ++k) {
        EXPECT_EQ(in.levelWidth(k), std::max(1, 16 >> k)) << k;
        EXPECT_EQ(in.levelHeight(k), std::max(1, 96 >> k)) << k;
    }
    for (int k = 0; k < 3; ++k) {
        const std::string what = "level " + std::to_string(k);
        expectBitIdentical(readExrLevel(path("t.exr"), k), chain[k], what + " (OpenEXR)");
        expectBitIdentical(readOiioLevel(path("t.exr"), k), chain[k], what + " (OpenImageIO)");
        auto tiled = readImage(path("t.exr"), ReadOptions{.part = k});
        auto part = readImage(path("m.exr"), ReadOptions{.part = k});
        ASSERT_TRUE(tiled) << tiled.error().message;
        ASSERT_TRUE(part) << part.error().message;
        expectBitIdentical(tiled->image, part->image, what + " (ibl: tiled level against multi-part part)");
        EXPECT_TRUE(tiled->partsAreMipLevels);
        EXPECT_EQ(tiled->parts.size(), 7u);
        EXPECT_EQ(tiled->metadata["ibl:roughness"], part->metadata["ibl:roughness"]) << what;
        EXPECT_EQ(tiled->envmapLayout, Layout::vstrip);
    }
    // the tail levels are the same through both readers
    for (int k = 3; k < 7; ++k) expectBitIdentical(readOiioLevel(path("t.exr"), k), readExrLevel(path("t.exr"), k), "tail");
    auto missing = readImage(path("t.exr"), ReadOptions{.part = 7});
    ASSERT_FALSE(missing);
    EXPECT_NE(missing.error().message.find("has 7 parts"), std::string::npos) << missing.error().message;
}

TEST_F(ExrTiled, LevelsBelowTheChainAreSolidAngleAverages) {
    const int n = 8;
    const std::vector<Image> chain = randomChain(n, 2, 11);  // levels 8 and 4; OpenEXR adds 2, 1 x 6, 1 x 3, 1 x 1
    WriteOptions o;
    o.exrTiled = true;
    ASSERT_TRUE(writeProbeMips(path("t.exr"), chain, Layout::vstrip, o));
    const Image& last = chain[1];
    const int m = 4;
    // level 2 (2 x 12): each texel the solid-angle mean of its 2 x 2 block of level 1
    const Image l2 = readExrLevel(path("t.exr"), 2);
    ASSERT_EQ(l2.width, 2);
    ASSERT_EQ(l2.height, 12);
    for (int y = 0; y < 12; ++y)
        for (int x = 0; x < 2; ++x)
            for (int c = 0; c < 4; ++c) {
                double sum = 0, sr = 0;
                for (int dy = 0; dy < 2; ++dy)
                    for (int dx = 0; dx < 2; ++dx) {
                        const int i = 2 * x + dx, j = 2 * y + dy;
                        const double w = cubeTexelSr(i, j % m, m);
                        sum += w * last.at(i, j)[c];
                        sr += w;
                    }
                EXPECT_NEAR(l2.at(x, y)[c], sum / sr, 1e-6 * sum / sr) << x << "," << y;
            }
    // level 3 (1 x 6): the face means; level 4 (1 x 3): pairs of faces; level 5: the whole sphere
    double faceMean[6][4] = {};
    for (int f = 0; f < 6; ++f)
        for (int c = 0; c < 4; ++c) {
            double sum = 0, sr = 0;
            for (int j = 0; j < m; ++j)
                for (int i = 0; i < m; ++i) {
                    sum += cubeTexelSr(i, j, m) * last.at(i, f * m + j)[c];
                    sr += cubeTexelSr(i, j, m);
                }
            EXPECT_NEAR(sr, 4 * kPi / 6, 1e-12);
            faceMean[f][c] = sum / sr;
        }
    const Image l3 = readExrLevel(path("t.exr"), 3), l4 = readExrLevel(path("t.exr"), 4), l5 = readExrLevel(path("t.exr"), 5);
    ASSERT_EQ(l3.height, 6);
    ASSERT_EQ(l4.height, 3);
    ASSERT_EQ(l5.height, 1);
    for (int c = 0; c < 4; ++c) {
        double all = 0;
        for (int f = 0; f < 6; ++f) {
            EXPECT_NEAR(l3.at(0, f)[c], faceMean[f][c], 1e-6 * faceMean[f][c]);
            all += faceMean[f][c] / 6;
        }
        for (int p = 0; p < 3; ++p) {
            const double pair = (faceMean[2 * p][c] + faceMean[2 * p + 1][c]) / 2;
            EXPECT_NEAR(l4.at(0, p)[c], pair, 1e-6 * pair);
        }
        EXPECT_NEAR(l5.at(0, 0)[c], all, 1e-6 * all);
    }
}

TEST_F(ExrTiled, LatlongPyramidOfOneImage) {
    // writeProbe with exrTiled: level 0 the image, the rest averages; a
    // constant stays exactly constant, the mean is the integral over 4 pi.
    Image img(32, 16, 3, 0.0f);
    std::mt19937 rng(3);
    std::uniform_real_distribution<float> u(0.0f, 2.0f);
    for (float& v : img.pixels) v = u(rng);
    WriteOptions o;
    o.exrTiled = true;
    ASSERT_TRUE(writeProbe(path("l.exr"), img, Layout::latlong, o));
    Imf::TiledInputFile in(path("l.exr").c_str());
    EXPECT_EQ(in.numLevels(), 6);
    EXPECT_EQ(Imf::envmap(in.header()), Imf::ENVMAP_LATLONG);
    auto top = readImage(path("l.exr"));
    ASSERT_TRUE(top);
    expectBitIdentical(top->image, img, "level 0");
    auto last = readImage(path("l.exr"), ReadOptions{.part = 5});
    ASSERT_TRUE(last) << last.error().message;
    ASSERT_EQ(last->image.width, 1);
    for (int c = 0; c < 3; ++c) {
        double integral = 0;
        for (int j = 0; j < 16; ++j)
            for (int i = 0; i < 32; ++i) integral += latlongRowSr(j, 32, 16) * img.at(i, j)[c];
        EXPECT_NEAR(last->image.pixels[c], integral / (4 * kPi), 1e-6 * integral);
    }
    const Image constant(32, 16, 3, 0.7f);
    ASSERT_TRUE(writeProbe(path("c.exr"), constant, Layout::latlong, o));
    for (int k = 0; k < 6; ++k) {
        auto level = readImage(path("c.exr"), ReadOptions{.part = k});
        ASSERT_TRUE(level);
        for (float v : level->image.pixels) ASSERT_EQ(v, 0.7f) << "level " << k;
    }
}

TEST_F(ExrTiled, HalfLevelsAreTheHalfRoundingOfTheChain) {
    const std::vector<Image> chain = randomChain(8, 4, 5);
    WriteOptions o;
    o.exrTiled = true;
    o.format = FileFormat::exrHalf;
    ASSERT_TRUE(writeProbeMips(path("h.exr"), chain, Layout::vstrip, o));
    for (int k = 0; k < 4; ++k) {
        const Image back = readOiioLevel(path("h.exr"), k);
        ASSERT_EQ(back.pixels.size(), chain[k].pixels.size());
        for (std::size_t p = 0; p < back.pixels.size(); ++p)
            ASSERT_EQ(back.pixels[p], float(Imath::half(chain[k].pixels[p]))) << "level " << k << " value " << p;
    }
}

TEST_F(ExrTiled, ReadsTheLevelsOfAnotherWritersFile) {
    // OpenImageIO's make_texture (maketx) writes a tiled MIP-mapped EXR;
    // readImage of level k must give OpenImageIO's own miplevel k.
    OIIO::ImageBuf src(OIIO::ImageSpec(32, 16, 3, OIIO::TypeDesc::FLOAT));
    std::mt19937 rng(17);
    std::uniform_real_distribution<float> u(0.0f, 3.0f);
    for (int y = 0; y < 16; ++y)
        for (int x = 0; x < 32; ++x) {
            const float v[3] = {u(rng), u(rng), u(rng)};
            src.setpixel(x, y, v);
        }
    OIIO::ImageSpec config;
    config.attribute("maketx:filtername", "box");
    ASSERT_TRUE(OIIO::ImageBufAlgo::make_texture(OIIO::ImageBufAlgo::MakeTxEnvLatl, src, path("tx.exr"), config))
        << OIIO::geterror();
    auto first = readImage(path("tx.exr"));
    ASSERT_TRUE(first) << first.error().message;
    ASSERT_TRUE(first->partsAreMipLevels);
    ASSERT_EQ(first->parts.size(), 6u);
    for (int k = 0; k < 6; ++k) {
        auto level = readImage(path("tx.exr"), ReadOptions{.part = k});
        ASSERT_TRUE(level) << level.error().message;
        const Image oiio = readOiioLevel(path("tx.exr"), k);
        ASSERT_EQ(oiio.channels, level->image.channels) << k;
        expectBitIdentical(level->image, oiio, "maketx level " + std::to_string(k));
    }
}

TEST_F(ExrTiled, RefusalsNameTheFileAndWriteNothing) {
    WriteOptions o;
    o.exrTiled = true;
    // 12 >> 3 = 1 but OpenEXR's level 3 of 12 x 72 is 1 x 9: not a halving chain
    std::vector<Image> chain;
    for (int k = 0; k < 4; ++k) chain.emplace_back(std::max(1, 12 >> k), 6 * std::max(1, 12 >> k), 3, 1.0f);
    auto r = writeProbeMips(path("odd.exr"), chain, Layout::vstrip, o);
    ASSERT_FALSE(r);
    EXPECT_NE(r.error().message.find("odd.exr: mip level 3 is 1 x 6, but OpenEXR's ROUND_DOWN level 3 of 12 x 72 is 1 x 9"),
              std::string::npos) << r.error().message;
    const Image img(16, 16, 3, 1.0f);
    auto sphere = writeProbe(path("s.exr"), img, Layout::sphere, o);
    ASSERT_FALSE(sphere);
    EXPECT_NE(sphere.error().message.find("s.exr: a tiled MIP-mapped EXR holds a latlong or a vstrip"), std::string::npos)
        << sphere.error().message;
    WriteOptions png = o;
    png.format = FileFormat::png;
    EXPECT_FALSE(writeProbe(path("p.png"), Image(32, 16, 3, 0.5f), Layout::latlong, png));
    EXPECT_FALSE(writeProbeMips(path("l%d.exr"), chain, Layout::vstrip, o));
    for (const char* name : {"odd.exr", "s.exr", "p.png", "l0.exr"}) EXPECT_FALSE(std::filesystem::exists(path(name))) << name;
}

}  // namespace
}  // namespace ibl
