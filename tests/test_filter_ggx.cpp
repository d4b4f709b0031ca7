// The fast GGX path against the reference quadrature on a captured probe
// (forest.exr, reduced): relative RMS <= 1% (the accuracy target) at
// p = 0.05, 0.3 and 1, each on an output fine enough that the fast path
// filters rather than converts (a lobe narrower than the output texel is
// the texel's area average by definition, not the value the reference
// gives at its centre). p = 0.3 at a 128^2 cube takes the split path (core
// at every texel, smooth bands on coarse cubes), the others the rings.
// Measured by the report at 48 random texels against filterReferenceAt.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>

#include "ibl/convert.h"
#include "ibl/filter.h"
#include "ibl/io.h"

namespace ibl {
namespace {

Image forestAt(int width) {
    const char* forest = "/usr/share/blender/datafiles/studiolights/world/forest.exr";
    EXPECT_TRUE(std::filesystem::exists(forest)) << forest;
    auto loaded = readImage(forest);
    EXPECT_TRUE(loaded.ok());
    if (!loaded.ok()) return Image();
    auto small = convert(loaded->image, Layout::latlong, Layout::latlong, width);
    EXPECT_TRUE(small.ok());
    return small.ok() ? std::move(small).value() : Image();
}

struct Case {
    double roughness;
    int sourceWidth;  // latlong
    int face;         // vstrip output
    const char* path;
};

TEST(FilterGgxFast, WithinOnePercentOfReference) {
    const Case cases[] = {{0.05, 128, 460, "quadrature"}, {0.3, 256, 128, "split"}, {1.0, 256, 32, "quadrature"}};
    for (const Case& c : cases) {
        Image src = forestAt(c.sourceWidth);
        ASSERT_FALSE(src.empty());
        FilterOptions o;
        o.kernel = FilterKernel::ggx;
        o.roughness = c.roughness;
        auto r = filterProbeMeasured(src, Layout::latlong, Layout::vstrip, c.face, o, true, 48);
        ASSERT_TRUE(r.ok()) << r.error().message;
        ASSERT_TRUE(r->report.has_value());
        const FilterReport& rep = *r->report;
        std::printf("ggx p=%g %dx%d -> %d^2: %s\n", c.roughness, src.width, src.height, c.face, rep.toJson().c_str());
        EXPECT_EQ(rep.path, c.path) << c.roughness;
        EXPECT_EQ(rep.directions, 48);
        EXPECT_LE(rep.rmsRelError, 1e-2) << "p=" << c.roughness;
        int bad = 0;
        for (std::size_t k = 0; k < r->image.pixelCount() * r->image.channels; ++k)
            bad += !(std::isfinite(r->image.pixels[k]) && r->image.pixels[k] >= 0);
        EXPECT_EQ(bad, 0);
    }
}

}  // namespace
}  // namespace ibl
