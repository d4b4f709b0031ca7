// Enum name tables (enum_names.h): parsing, names, aliases and the lists
// that messages and --help show.
#include <gtest/gtest.h>

#include "ibl/filter.h"
#include "ibl/integrate.h"
#include "ibl/io.h"
#include "ibl/layout.h"
#include "ibl/sampling.h"
#include "ibl/sh.h"
#include "ibl/stats.h"
#include "ibl/synth.h"
#include "ibl/tonemap.h"

using namespace ibl;

namespace {

// Every listed name parses back to its value, and that value's name is it.
template <class E, std::size_t N>
void expectRoundTrip(const std::array<EnumName<E>, N>& table) {
    for (const EnumName<E>& row : table) {
        auto v = parseEnum(table, row.name);
        ASSERT_TRUE(v.has_value()) << row.name;
        EXPECT_EQ(*v, row.value) << row.name;
        if (row.listed) {
            EXPECT_STREQ(enumName(table, row.value), row.name);
        }
    }
}

}  // namespace

TEST(EnumNames, EveryTableRoundTrips) {
    expectRoundTrip(kLayoutNames);
    expectRoundTrip(kFilterMethodNames);
    expectRoundTrip(kMipMappingNames);
    expectRoundTrip(kBrdfKindNames);
    expectRoundTrip(kIntegrateMethodNames);
    expectRoundTrip(kMisHeuristicNames);
    expectRoundTrip(kSunModeNames);
    expectRoundTrip(kFileFormatNames);
    expectRoundTrip(kSamplerKindNames);
    expectRoundTrip(kShWindowKindNames);
    expectRoundTrip(kBadPixelPolicyNames);
    expectRoundTrip(kSynthKindNames);
    expectRoundTrip(kTonemapNames);
}

TEST(EnumNames, ListsAndSeparators) {
    EXPECT_EQ(enumNameList(kSunModeNames, ", ", " or "), "auto, on or off");
    EXPECT_EQ(enumNameList(kMisHeuristicNames, ", ", " or "), "balance or power");
    EXPECT_EQ(enumNameList(kSamplerKindNames, ","), "random,sobol");
    // automatic is parsed but not offered
    EXPECT_EQ(enumNameList(kFileFormatNames, ", ", " or "), "exr, exr-half, hdr, png, png16, ktx, ktx2 or dds");
    EXPECT_EQ(parseFileFormat("EXR-Half"), FileFormat::exrHalf);  // any case
    EXPECT_EQ(parseFileFormat("automatic"), FileFormat::automatic);
    EXPECT_EQ(enumNameList(kIntegrateMethodNames, ", ", " or ", IntegrateMethod::reference),
              "uniform, cosine, brdf, env, mis, product, sh or prefiltered");
    EXPECT_FALSE(parseEnum(kTonemapNames, "filmic").has_value());
    EXPECT_STREQ(enumName(kTonemapNames, static_cast<Tonemap>(7)), "?");
}

TEST(EnumNames, ValueListsFollowTheTables) {
    ASSERT_EQ(kAllIntegrateMethods.size(), kIntegrateMethodNames.size());
    for (std::size_t k = 0; k < kAllIntegrateMethods.size(); ++k)
        EXPECT_EQ(kAllIntegrateMethods[k], kIntegrateMethodNames[k].value);
    ASSERT_EQ(kAllLayouts.size(), std::size(kLayouts));
    for (int k = 0; k < kLayoutCount; ++k) EXPECT_EQ(kAllLayouts[k], kLayouts[k].layout);
}
