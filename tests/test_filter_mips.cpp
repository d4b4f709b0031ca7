// Prefiltered mip chains (ibl/filter.h "mip chains") and their files
// (writeProbeMips in ibl/io.h): per-level sizes and roughness for each
// mapping, level 0 = plain conversion, constants and energy kept at every
// level, the multi-part EXR and the %d files as read back by OpenImageIO.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <mutex>
#include <string>

#include <OpenImageIO/imageio.h>

#include "ibl/convert.h"
#include "ibl/filter.h"
#include "ibl/io.h"
#include "ibl/synth.h"
#include "test_scratch.h"
#include "test_util.h"

namespace ibl {
namespace {

namespace fs = std::filesystem;
using test::kPi;

FilterOptions kernelOf(FilterKernel k) {
    FilterOptions o;
    o.kernel = k;
    return o;
}

std::vector<Image> mustChain(const Image& src, Layout from, Layout to, long long n, int levels, MipMapping m,
                             const FilterOptions& o) {
    auto r = filterMipChain(src, from, to, n, levels, m, o);
    EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.error().message);
    return r.ok() ? std::move(r).value() : std::vector<Image>{};
}

// linear: p = k / (M - 1). filament (cmgen): k / (M - 1) = p (2 - p), checked
// through that forward form, and one value by hand: M = 5, k = 2 gives
// 1 - sqrt(1/2).
TEST(FilterMips, RoughnessPerMapping) {
    for (int M : {2, 5, 9})
        for (int k = 0; k < M; ++k) {
            const double t = double(k) / (M - 1);
            EXPECT_NEAR(mipRoughness(k, M, MipMapping::linear), t, 1e-15);
            const double p = mipRoughness(k, M, MipMapping::filament);
            EXPECT_NEAR(p * (2 - p), t, 1e-12) << M << " " << k;
            EXPECT_GE(p, 0.0);
            EXPECT_LE(p, 1.0);
            // Unity's forward map, perceptualRoughnessToMipmapLevel / LOD_STEPS
            const double u = mipRoughness(k, M, MipMapping::unity);
            EXPECT_NEAR(u * (1.7 - 0.7 * u), t, 1e-12) << M << " " << k;
            EXPECT_GE(u, 0.0);
            EXPECT_LE(u, 1.0);
        }
    EXPECT_NEAR(mipRoughness(2, 5, MipMapping::filament), 1 - std::sqrt(0.5), 1e-12);
    EXPECT_EQ(mipRoughness(0, 1, MipMapping::linear), 0.0);
    EXPECT_EQ(mipLevelOptions(kernelOf(FilterKernel::ggx), 0.4).roughness, 0.4);
    // phong / gauss: the lobe of the GGX width, e = k = 1 / w^2, w the GGX
    // lobe's half width at half maximum in the reflected direction, written
    // out: D(h) = a^2 / (pi ((n.h)^2 (a^2 - 1) + 1)^2) halves where
    // tan^2(theta_h) = a^2 (sqrt(2) - 1) (small angles), and the reflected
    // direction turns twice as fast: w = 2 a sqrt(sqrt(2) - 1), a = p^2.
    const double a = 0.4 * 0.4, w = 2.0 * a * std::sqrt(std::sqrt(2.0) - 1.0);
    {
        // the same half width found numerically from D itself (bisection)
        double lo = 0, hi = 1;
        auto D = [&](double t) { const double c = std::cos(t), d = c * c * (a * a - 1) + 1; return a * a / (d * d); };
        for (int k = 0; k < 80; ++k) (D(0.5 * (lo + hi)) > 0.5 * D(0) ? lo : hi) = 0.5 * (lo + hi);
        EXPECT_NEAR(2 * lo, w, 0.02 * w);  // small-angle form within 2% at a = 0.16
    }
    EXPECT_NEAR(mipLevelOptions(kernelOf(FilterKernel::phong), 0.4).exponent, 1 / (w * w), 1e-9);
    EXPECT_NEAR(mipLevelOptions(kernelOf(FilterKernel::gauss), 0.4).sharpness, 1 / (w * w), 1e-9);
    EXPECT_EQ(parseMipMapping("filament"), MipMapping::filament);
    EXPECT_FALSE(parseMipMapping("cmft").has_value());
}

TEST(FilterMips, MaxLevels) {
    EXPECT_EQ(maxMipLevels(Layout::vstrip, 256), 9);   // 256 .. 1
    EXPECT_EQ(maxMipLevels(Layout::hcross, 48), 6);    // 48, 24, 12, 6, 3, 1
    EXPECT_EQ(maxMipLevels(Layout::latlong, 256), 8);  // 256 x 128 .. 2 x 1
    EXPECT_EQ(maxMipLevels(Layout::vstrip, 0), 0);
}

// Sizes N >> k, level 0 bit-identical to convert, every level of a constant
// probe equal to the constant (each kernel, each mapping, both methods).
TEST(FilterMips, SizesLevelZeroAndConstant) {
    SynthParams c;
    c.value = {0.3, 0.6, 1.2};
    Image src = synthesize(SynthKind::constant, c, Layout::latlong, 64).value();
    for (FilterKernel k : {FilterKernel::ggx, FilterKernel::phong, FilterKernel::gauss})
        for (MipMapping m : {MipMapping::linear, MipMapping::filament})
            for (FilterMethod method : {FilterMethod::fast, FilterMethod::reference}) {
                FilterOptions o = kernelOf(k);
                o.method = method;
                std::vector<Image> chain = mustChain(src, Layout::latlong, Layout::vstrip, 12, 4, m, o);
                ASSERT_EQ(chain.size(), 4u);
                for (int l = 0; l < 4; ++l) {
                    EXPECT_EQ(chain[l].width, 12 >> l);
                    EXPECT_EQ(chain[l].height, 6 * (12 >> l));
                    double worst = 0;
                    for (std::size_t t = 0; t < chain[l].pixelCount(); ++t)
                        for (int ch = 0; ch < 3; ++ch)
                            worst = std::max(worst, std::abs(chain[l].pixels[3 * t + ch] / c.value[ch] - 1));
                    EXPECT_LT(worst, 1e-5) << filterKernelName(k) << " " << mipMappingName(m) << " level " << l;
                }
            }
    SynthParams sun = synthDefaults(SynthKind::sunsky);
    Image sky = synthesize(SynthKind::sunsky, sun, Layout::latlong, 64).value();
    std::vector<Image> chain = mustChain(sky, Layout::latlong, Layout::hcross, 8, 3, MipMapping::linear,
                                         kernelOf(FilterKernel::ggx));
    ASSERT_EQ(chain.size(), 3u);
    Image plain = convert(sky, Layout::latlong, Layout::hcross, 8).value();
    ASSERT_EQ(chain[0].pixels.size(), plain.pixels.size());
    EXPECT_EQ(chain[0].pixels, plain.pixels);
    EXPECT_EQ(chain[2].width, 4 * 2);
}

// A normalised zonal lobe keeps band 0: the mean radiance of every level
// equals the probe's. Forest at 256 x 128 into a 32^2 cube chain of 5
// levels (32 .. 2), GGX with both mappings, and phong: within 0.5%.
TEST(FilterMips, EnergyKeptEveryLevel) {
    const std::string forest = test::probePath("forest");
    if (forest.empty()) return;
    Image src = convert(readImage(forest).value().image, Layout::latlong, Layout::latlong, 256).value();
    const double srcMean = test::energy(src, Layout::latlong, 1) / (4 * kPi);
    ASSERT_GT(srcMean, 0);
    const std::pair<FilterKernel, MipMapping> cases[] = {{FilterKernel::ggx, MipMapping::linear},
                                                         {FilterKernel::ggx, MipMapping::filament},
                                                         {FilterKernel::phong, MipMapping::linear}};
    for (auto [k, m] : cases) {
        std::vector<Image> chain = mustChain(src, Layout::latlong, Layout::vstrip, 32, 5, m, kernelOf(k));
        ASSERT_EQ(chain.size(), 5u);
        for (int l = 0; l < 5; ++l) {
            const double mean = test::energy(chain[l], Layout::vstrip, 1) / (4 * kPi);
            EXPECT_NEAR(mean / srcMean, 1.0, 5e-3) << filterKernelName(k) << " " << mipMappingName(m) << " level " << l;
        }
    }
}

// Level 0 runs beside the levels after it (filter.cpp): the chain is the
// same bit for bit serially (threads = 1) and on every core, and the chain's
// progress is one fraction in [0, 1] that ends at 1. A sunsky at 128 x 64
// into a 32^2 cube chain of 4 levels, large enough for parallel loops.
TEST(FilterMips, ChainDoesNotDependOnTheSchedule) {
    Image src = synthesize(SynthKind::sunsky, synthDefaults(SynthKind::sunsky), Layout::latlong, 128).value();
    FilterOptions serial = kernelOf(FilterKernel::ggx);
    serial.exec.threads = 1;
    const std::vector<Image> one = mustChain(src, Layout::latlong, Layout::vstrip, 32, 4, MipMapping::linear, serial);
    ASSERT_EQ(one.size(), 4u);
    FilterOptions all = kernelOf(FilterKernel::ggx);
    std::mutex m;
    std::vector<double> fractions;
    all.exec.progress = [&](double f) {
        std::lock_guard<std::mutex> lock(m);
        fractions.push_back(f);
    };
    for (int run = 0; run < 3; ++run) {
        const std::vector<Image> many = mustChain(src, Layout::latlong, Layout::vstrip, 32, 4, MipMapping::linear, all);
        ASSERT_EQ(many.size(), one.size());
        for (std::size_t l = 0; l < one.size(); ++l) EXPECT_EQ(many[l].pixels, one[l].pixels) << "run " << run << " level " << l;
    }
    ASSERT_FALSE(fractions.empty());
    for (double f : fractions) {
        EXPECT_GE(f, 0.0);
        EXPECT_LE(f, 1.0 + 1e-12);
    }
    EXPECT_NEAR(*std::max_element(fractions.begin(), fractions.end()), 1.0, 1e-12);
}

// Per-level report: one per level, level 0 the conversion, mip fields set.
TEST(FilterMips, ReportPerLevel) {
    Image src = synthesize(SynthKind::sunsky, synthDefaults(SynthKind::sunsky), Layout::latlong, 64).value();
    auto r = filterMipChainMeasured(src, Layout::latlong, Layout::vstrip, 8, 3, MipMapping::filament,
                                    kernelOf(FilterKernel::ggx), true, 8);
    ASSERT_TRUE(r.ok()) << r.error().message;
    ASSERT_EQ(r->size(), 3u);
    for (int l = 0; l < 3; ++l) {
        ASSERT_TRUE((*r)[l].report.has_value());
        const FilterReport& rep = *(*r)[l].report;
        EXPECT_EQ(rep.mipLevel, l);
        EXPECT_EQ(rep.roughness, mipRoughness(l, 3, MipMapping::filament));
        const int face = 8 >> l;
        EXPECT_EQ(rep.directions, 6 * face * face);  // small maps: every texel
        EXPECT_NE(rep.toJson().find("\"mip_level\": " + std::to_string(l)), std::string::npos);
    }
    EXPECT_EQ((*r)[0].report->path, "convert");
    // the conversion against the exact area average of the source texels
    // (a bilinear reconstruction, spreading the sun of one 64 x 32 texel
    // into the dark texels beside it on 8^2 faces, was 108% rms)
    EXPECT_EQ((*r)[0].report->reference, "exact area average of the source texels");
    EXPECT_LT((*r)[0].report->rmsRelError, 1e-3);
}

TEST(FilterMips, Errors) {
    Image src = synthesize(SynthKind::constant, SynthParams{}, Layout::latlong, 32).value();
    const FilterOptions ggx = kernelOf(FilterKernel::ggx);
    EXPECT_FALSE(filterMipChain(src, Layout::latlong, Layout::vstrip, 16, 0, MipMapping::linear, ggx).ok());
    EXPECT_TRUE(filterMipChain(src, Layout::latlong, Layout::vstrip, 16, 5, MipMapping::linear, ggx).ok());
    auto tooMany = filterMipChain(src, Layout::latlong, Layout::vstrip, 16, 6, MipMapping::linear, ggx);
    ASSERT_FALSE(tooMany.ok());
    EXPECT_NE(tooMany.error().message.find("1 to 5"), std::string::npos) << tooMany.error().message;
    EXPECT_FALSE(filterMipChain(src, Layout::latlong, Layout::vstrip, 16, 2, MipMapping::linear,
                                kernelOf(FilterKernel::irradiance))
                     .ok());
}

class FilterMipsIo : public test::ScratchDirTest {
protected:
    FilterMipsIo() : ScratchDirTest("mips") {}
    static std::vector<Metadata> levelTags(int levels) {
        std::vector<Metadata> md(levels);
        for (int k = 0; k < levels; ++k) {
            md[k]["ibl:mipLevel"] = std::to_string(k);
            md[k]["ibl:roughness"] = std::to_string(mipRoughness(k, levels, MipMapping::linear));
        }
        return md;
    }
};

// One multi-part EXR: M parts of the level sizes, each part's own metadata
// and pixels, read back through OpenImageIO itself.
TEST_F(FilterMipsIo, MultiPartExrHoldsEveryLevel) {
    SynthParams c;
    c.value = {0.5, 0.5, 0.5};
    Image src = synthesize(SynthKind::sunsky, synthDefaults(SynthKind::sunsky), Layout::latlong, 64).value();
    std::vector<Image> chain =
        mustChain(src, Layout::latlong, Layout::vstrip, 16, 4, MipMapping::linear, kernelOf(FilterKernel::ggx));
    ASSERT_EQ(chain.size(), 4u);
    WriteOptions w;
    w.metadata["ibl:mipMapping"] = "linear";
    auto rep = writeProbeMips(path("chain.exr"), chain, Layout::vstrip, w, levelTags(4));
    ASSERT_TRUE(rep.ok()) << rep.error().message;
    auto in = OIIO::ImageInput::open(path("chain.exr"));
    ASSERT_TRUE(in);
    int parts = 0;
    while (in->seek_subimage(parts, 0)) {
        const OIIO::ImageSpec& s = in->spec();
        ASSERT_LT(parts, 4);
        EXPECT_EQ(s.width, 16 >> parts);
        EXPECT_EQ(s.height, 6 * (16 >> parts));
        EXPECT_EQ(s.get_string_attribute("ibl:mipLevel"), std::to_string(parts));
        EXPECT_EQ(s.get_string_attribute("ibl:roughness"), std::to_string(mipRoughness(parts, 4, MipMapping::linear)));
        EXPECT_EQ(s.get_string_attribute("ibl:mipMapping"), "linear");
        EXPECT_EQ(s.get_string_attribute("ibl:layout"), "vstrip");
        PixelBuffer px(s.image_pixels() * 3);
        ASSERT_TRUE(in->read_image(parts, 0, 0, 3, OIIO::TypeFloat, px.data()));
        EXPECT_EQ(px, chain[parts].pixels) << "part " << parts;
        ++parts;
    }
    EXPECT_EQ(parts, 4);
    // readImage reads the first part: level 0
    EXPECT_EQ(readImage(path("chain.exr")).value().image.pixels, chain[0].pixels);
}

// %d: one file per level; faces with %d and %s: six per level. PNG or faces
// without %d are refused and leave nothing.
TEST_F(FilterMipsIo, PatternWritesOneFilePerLevel) {
    Image src = synthesize(SynthKind::sunsky, synthDefaults(SynthKind::sunsky), Layout::latlong, 64).value();
    std::vector<Image> chain =
        mustChain(src, Layout::latlong, Layout::vstrip, 8, 3, MipMapping::filament, kernelOf(FilterKernel::ggx));
    ASSERT_TRUE(writeProbeMips(path("m%d.exr"), chain, Layout::vstrip, {}, levelTags(3)).ok());
    for (int k = 0; k < 3; ++k) {
        auto r = readImage(path("m" + std::to_string(k) + ".exr"));
        ASSERT_TRUE(r.ok()) << k;
        EXPECT_EQ(r->image.width, 8 >> k);
        EXPECT_EQ(r->metadata["ibl:mipLevel"], std::to_string(k));
    }
    EXPECT_FALSE(fs::exists(path("m3.exr")));
    ASSERT_TRUE(writeProbeMips(path("f%d_%s.exr"), chain, Layout::faces, {}, levelTags(3)).ok());
    for (int k = 0; k < 3; ++k)
        for (const char* f : {"px", "nx", "py", "ny", "pz", "nz"})
            EXPECT_TRUE(fs::exists(path("f" + std::to_string(k) + "_" + f + ".exr"))) << k << f;
    const auto before = std::distance(fs::directory_iterator(dir_), fs::directory_iterator());
    EXPECT_FALSE(writeProbeMips(path("one.png"), chain, Layout::vstrip).ok());
    EXPECT_FALSE(writeProbeMips(path("one_%s.exr"), chain, Layout::faces).ok());
    EXPECT_FALSE(writeProbeMips(path("missing/m%d.exr"), chain, Layout::vstrip).ok());
    EXPECT_EQ(std::distance(fs::directory_iterator(dir_), fs::directory_iterator()), before);
}

}  // namespace
}  // namespace ibl
