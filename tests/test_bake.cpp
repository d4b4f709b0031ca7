// The engine recipes of ibl bake (ibl/bake.h): each plan against the rules
// its engine states (docs/bake.md), the RGBD encoding against Babylon.js'
// decoder written from its shader (fromRGBD: pow(rgb, 2.2) / a), and the
// EXT_lights_image_based document against the extension's README shapes.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>

#include <nlohmann/json.hpp>

#include "ibl/bake.h"
#include "ibl/sh_engines.h"

using namespace ibl;

namespace {

const BakeProduct* find(const std::vector<BakeProduct>& plan, BakeProductKind k) {
    for (const BakeProduct& p : plan)
        if (p.kind == k) return &p;
    return nullptr;
}

std::set<BakeProductKind> kinds(const std::vector<BakeProduct>& plan) {
    std::set<BakeProductKind> s;
    for (const BakeProduct& p : plan) s.insert(p.kind);
    return s;
}

}  // namespace

TEST(Bake, EngineNamesRoundTrip) {
    for (const auto& row : kBakeEngineNames) {
        ASSERT_TRUE(parseBakeEngine(row.name));
        EXPECT_EQ(*parseBakeEngine(row.name), row.value);
        EXPECT_STREQ(bakeEngineRow(row.value).name, row.name);
    }
    EXPECT_FALSE(parseBakeEngine("filamnet"));
}

// Every engine's products, as docs/bake.md lists them.
TEST(Bake, EachEngineMakesItsProducts) {
    using K = BakeProductKind;
    const std::pair<BakeEngine, std::set<K>> want[] = {
        {BakeEngine::filament, {K::skybox, K::specular, K::sh, K::dfg}},
        {BakeEngine::three, {K::skybox, K::sh}},
        {BakeEngine::gltf, {K::specular, K::dfg, K::gltf}},
        {BakeEngine::unity, {K::skybox, K::specular, K::sh}},
        {BakeEngine::generic, {K::skybox, K::specular, K::irradiance, K::sh, K::dfg}},
    };
    for (const auto& [engine, products] : want) {
        auto plan = bakePlan(engine);
        ASSERT_TRUE(plan) << plan.error().message;
        EXPECT_EQ(kinds(*plan), products) << bakeEngineName(engine);
        std::set<std::string> files;
        for (const BakeProduct& p : *plan) EXPECT_TRUE(files.insert(p.file).second) << p.file;  // distinct names
        EXPECT_FALSE(files.count("manifest.json"));
    }
}

// The level rules: Filament's full chain (1 + log2 N, down to 1 x 1), the
// extension's lowest mip of 16 x 16, Unity's 7 levels; level k's roughness
// is mipRoughness of the engine's mapping, 0 at level 0 and 1 at the last.
TEST(Bake, SpecularLevelsFollowEachEnginesRule) {
    struct Case {
        BakeEngine engine;
        long long size;
        int levels;
        MipMapping mapping;
    };
    const Case cases[] = {{BakeEngine::filament, 256, 9, MipMapping::filament},
                          {BakeEngine::filament, 64, 7, MipMapping::filament},
                          {BakeEngine::gltf, 256, 5, MipMapping::linear},
                          {BakeEngine::gltf, 16, 1, MipMapping::linear},
                          {BakeEngine::unity, 128, 7, MipMapping::unity},
                          {BakeEngine::unity, 64, 7, MipMapping::unity},
                          {BakeEngine::generic, 32, 6, MipMapping::linear}};
    for (const Case& c : cases) {
        BakeOptions o;
        o.specularSize = c.size;
        auto plan = bakePlan(c.engine, o);
        ASSERT_TRUE(plan) << plan.error().message;
        const BakeProduct* s = find(*plan, BakeProductKind::specular);
        ASSERT_NE(s, nullptr);
        EXPECT_EQ(s->size, c.size);
        EXPECT_EQ(s->mipLevels, c.levels) << bakeEngineName(c.engine) << " " << c.size;
        EXPECT_EQ(s->mapping, c.mapping);
        ASSERT_EQ(static_cast<int>(s->roughness.size()), c.levels);
        for (int k = 0; k < c.levels; ++k) EXPECT_EQ(s->roughness[k], mipRoughness(k, c.levels, c.mapping));
        EXPECT_EQ(s->roughness.front(), 0.0);
        if (c.levels > 1) {
            EXPECT_NEAR(s->roughness.back(), 1.0, 1e-12);
        }
        EXPECT_GE(c.size >> (c.levels - 1), 1);
        if (c.engine == BakeEngine::gltf) {
            EXPECT_EQ(c.size >> (c.levels - 1), 16);
        }
    }
}

TEST(Bake, FormatsAndConventionsPerEngine) {
    const auto filament = bakePlan(BakeEngine::filament).value();
    EXPECT_EQ(find(filament, BakeProductKind::specular)->format, FileFormat::ktx);
    EXPECT_EQ(find(filament, BakeProductKind::specular)->pixelFormat, PixelFormat::r11g11b10f);
    EXPECT_EQ(find(filament, BakeProductKind::dfg)->dfgChannels, DfgChannels::multiscatter);
    const auto gltf = bakePlan(BakeEngine::gltf).value();
    const BakeProduct* s = find(gltf, BakeProductKind::specular);
    EXPECT_TRUE(s->rgbd);
    EXPECT_EQ(s->format, FileFormat::png);
    EXPECT_EQ(s->layout, Layout::faces);
    EXPECT_EQ(s->convention, "gltf");
    EXPECT_EQ(find(gltf, BakeProductKind::dfg)->format, FileFormat::png16);
    const auto unity = bakePlan(BakeEngine::unity).value();
    EXPECT_EQ(find(unity, BakeProductKind::skybox)->convention, "unity");
    EXPECT_EQ(find(unity, BakeProductKind::skybox)->layout, Layout::latlong);
    EXPECT_EQ(find(unity, BakeProductKind::specular)->format, FileFormat::dds);
    EXPECT_EQ(find(unity, BakeProductKind::sh)->shForm, BakeShForm::unity);
    EXPECT_EQ(find(bakePlan(BakeEngine::three).value(), BakeProductKind::sh)->shForm, BakeShForm::three);
}

TEST(Bake, BadSizesAreErrors) {
    auto with = [](BakeEngine e, long long spec, long long sky, int dfg) {
        BakeOptions o;
        o.specularSize = spec;
        o.skyboxSize = sky;
        o.dfgSize = dfg;
        return bakePlan(e, o);
    };
    EXPECT_FALSE(with(BakeEngine::filament, 100, 0, 0));
    EXPECT_FALSE(with(BakeEngine::unity, 32, 0, 0));  // 7 levels need 64
    EXPECT_FALSE(with(BakeEngine::gltf, 8, 0, 0));    // the lowest mip is 16
    EXPECT_FALSE(with(BakeEngine::unity, 0, 1001, 0));  // latlong width must be even
    EXPECT_FALSE(with(BakeEngine::generic, 0, 0, 2000));
    EXPECT_TRUE(with(BakeEngine::unity, 0, 1000, 0));
    const auto e = with(BakeEngine::filament, 100, 0, 0);
    EXPECT_NE(e.error().message.find("100"), std::string::npos) << e.error().message;
}

// Encoded, rounded to bytes as the PNG stores them, decoded as Babylon's
// fromRGBD does: alpha is k / 255 with k = floor(255 / max) clamped to
// [1, 255]; the colour comes back within the byte rounding of the stored
// value s = (c D)^(1/2.2): |dc| / c <= 2.2 (0.5 / 255) / s to first order.
TEST(Bake, RgbdRoundTripsThroughBytes) {
    Image img(7, 1, 3);
    const double values[7] = {0.01, 0.2, 1.0, 3.7, 40.0, 200.0, 255.0};
    for (int i = 0; i < 7; ++i) {
        img.at(i, 0)[0] = static_cast<float>(values[i]);
        img.at(i, 0)[1] = static_cast<float>(values[i] * 0.5);
        img.at(i, 0)[2] = static_cast<float>(values[i] * 0.1);
    }
    PackStats stats;
    Image rgbd = bakeRgbdEncode(img, stats);
    EXPECT_EQ(stats.overflow, 0u);
    ASSERT_EQ(rgbd.channels, 4);
    for (int i = 0; i < 7; ++i) {
        float* t = rgbd.at(i, 0);
        const double k = std::clamp(std::floor(255.0 / values[i]), 1.0, 255.0);
        EXPECT_EQ(std::lround(t[3] * 255.0f), static_cast<long>(k)) << values[i];
        for (int ch = 0; ch < 4; ++ch) t[ch] = std::round(t[ch] * 255.0f) / 255.0f;  // the PNG's bytes
    }
    const Image back = bakeRgbdDecode(rgbd);
    for (int i = 0; i < 7; ++i)
        for (int ch = 0; ch < 3; ++ch) {
            const double want = img.at(i, 0)[ch];
            const double s = std::pow(want * rgbd.at(i, 0)[3], 1.0 / 2.2);
            EXPECT_NEAR(back.at(i, 0)[ch], want, want * (2.2 * (0.5 / 255.0) / s * 1.05 + 1e-6))
                << values[i] << " channel " << ch;
        }
    // above 255: clamped and counted
    Image hot(1, 1, 3, 1000.0f);
    PackStats hotStats;
    (void)bakeRgbdEncode(hot, hotStats);
    EXPECT_EQ(hotStats.overflow, 3u);
}

TEST(Bake, GltfDocumentHasTheExtensionsShapes) {
    const auto plan = bakePlan(BakeEngine::gltf).value();
    const BakeProduct* s = find(plan, BakeProductKind::specular);
    std::array<Rgb, 9> g{};
    for (int k = 0; k < 9; ++k) g[k] = {0.1 * k, 0.2 * k, -0.05 * k};
    const nlohmann::json j = nlohmann::json::parse(bakeGltfJson(*s, g, "forest"));
    EXPECT_EQ(j["asset"]["version"], "2.0");
    EXPECT_EQ(j["extensionsUsed"][0], "EXT_lights_image_based");
    const auto& light = j["extensions"]["EXT_lights_image_based"]["lights"][0];
    EXPECT_EQ(light["specularImageSize"], 256);
    ASSERT_EQ(light["specularImages"].size(), 5u);
    ASSERT_EQ(light["irradianceCoefficients"].size(), 9u);
    EXPECT_EQ(light["irradianceCoefficients"][4][1].get<double>(), g[4][1]);
    EXPECT_EQ(light["rotation"], nlohmann::json({0.0, 0.0, 0.0, 1.0}));
    ASSERT_EQ(j["images"].size(), 30u);
    // level 2, face -Y (index 3): image 2 * 6 + 3, named by the file pattern
    EXPECT_EQ(light["specularImages"][2][3], 15);
    EXPECT_EQ(j["images"][15]["uri"], "specular_2_ny.png");
    EXPECT_EQ(j["scenes"][0]["extensions"]["EXT_lights_image_based"]["light"], 0);
}
