// The exact area average into cube layouts (convert_area.h) against the
// closed-form box reference of area_reference.h (spherical polygon areas,
// written independently of convert*.cpp), near 1:1 where every output texel
// straddles source texel edges, at a quarter, rotated, from a cube source,
// with hot texels; and its invariants (energy, thread count).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "area_reference.h"
#include "convert_area.h"
#include "ibl/convert.h"
#include "ibl/layout.h"
#include "ibl/orient.h"
#include "test_util.h"

namespace ibl {
namespace {

using test::randomTexels;

dmat3 tilted() { return rotationYawPitchRollDeg(23.0, 31.0, -17.0); }

// The largest |out - reference| over every texel and channel.
double againstReference(const Image& src, Layout from, Layout to, long long n, const dmat3& m) {
    ConvertOptions opt;
    opt.worldFromFile = m;
    auto out = convert(src, from, to, n, opt);
    EXPECT_TRUE(out.ok());
    if (!out.ok()) return HUGE_VAL;
    double worst = 0;
    for (int j = 0; j < out->height; ++j)
        for (int i = 0; i < out->width; ++i) {
            double ref[3];
            EXPECT_TRUE(detail::exactBoxTexelAverage(src, from, to, out->width, out->height, m, i, j, ref));
            for (int c = 0; c < 3; ++c) worst = std::max(worst, std::fabs(out->at(i, j)[c] - ref[c]));
        }
    return worst;
}

// The bounds, for texel values in [0, 1). A latlong texel's parallels are
// chords plus their lenses (convert_area.h); a lens (~7e-4 of a 256-row
// source texel's area at most) goes whole to one side of an output texel's
// edge that runs along its chord within its thickness: 1.1e-5 measured
// near 1:1 rotated, bound 5e-5 (the polyline through 3 points per parallel
// it replaced: 7.4e-5, bare chords 9.7e-4: both fail). The density's
// quadratic model: ~1e-6 (the linear one: 1.5e-4 at 80^2). Float output:
// 6e-8.
TEST(ConvertArea, IsTheExactAreaAverageNearOneToOne) {
    const Image src = randomTexels(Layout::latlong, 512, 256, 7, 0);
    for (bool rotated : {false, true}) {
        const double w = againstReference(src, Layout::latlong, Layout::vstrip, 128, rotated ? tilted() : dmat3(1.0));
        std::printf("  latlong 512 -> vstrip 128%s: max error %.2e\n", rotated ? " rotated" : "", w);
        EXPECT_LT(w, 5e-5);
    }
}

// A quarter of the source's resolution (the lenses ~1e-4 of a source
// texel's area: 3.1e-7 measured, bound 5e-6 for the density's model; bare
// chords: 6.6e-5, fail) and a cube source rotated into a cross
// (great-circle edges: exact polygons).
TEST(ConvertArea, IsTheExactAreaAverageAtAQuarterAndFromACube) {
    {
        const Image src = randomTexels(Layout::latlong, 1024, 512, 11, 0);
        const double w = againstReference(src, Layout::latlong, Layout::hcross, 64, tilted());
        std::printf("  latlong 1024 -> hcross 64 rotated: max error %.2e\n", w);
        EXPECT_LT(w, 5e-6);
    }
    {
        const int N = 96;
        const Image src = randomTexels(Layout::vstrip, N, 6 * N, 13, 0);
        const double w = againstReference(src, Layout::vstrip, Layout::hcross, 80, tilted());
        std::printf("  vstrip 96 -> hcross 80 rotated: max error %.2e\n", w);
        EXPECT_LT(w, 2e-5);  // only the density's model and float rounding
    }
}

// Energy: sum L_T Omega_T = sum L_s Omega_s (each source texel's parts
// carry its solid angle; the output texels' accumulated weights equal
// their solid angles up to the density's model).
TEST(ConvertArea, KeepsEnergy) {
    const Image src = randomTexels(Layout::latlong, 1024, 512, 17, 200);
    auto energy = [](const Image& img, Layout l) {
        const LayoutMap m(l, img.width, img.height);
        double e = 0;
        for (int j = 0; j < img.height; ++j)
            for (int i = 0; i < img.width; ++i) e += m.texelSolidAngle(i, j) * img.at(i, j)[0];
        return e;
    };
    const double e0 = energy(src, Layout::latlong);
    for (long long n : {256LL, 128LL, 48LL})
        for (bool rotated : {false, true}) {
            ConvertOptions opt;
            if (rotated) opt.worldFromFile = tilted();
            auto out = convert(src, Layout::latlong, Layout::vstrip, n, opt);
            ASSERT_TRUE(out.ok());
            const double rel = energy(*out, Layout::vstrip) / e0 - 1;
            std::printf("  vstrip %lld%s: energy %+.2e\n", n, rotated ? " rotated" : "", rel);
            EXPECT_LT(std::fabs(rel), 1e-6);
        }
}

TEST(ConvertArea, SameBitsForAnyThreadCount) {
    const Image src = randomTexels(Layout::latlong, 512, 256, 19, 10);
    for (Layout to : {Layout::vstrip, Layout::hcross})
        for (bool rotated : {false, true}) {  // the direct path and the symmetric one
            ConvertOptions one, two;
            one.exec.threads = 1;
            two.exec.threads = 2;
            if (rotated) one.worldFromFile = two.worldFromFile = tilted();
            auto a = convert(src, Layout::latlong, to, 100, one), b = convert(src, Layout::latlong, to, 100, two);
            ASSERT_TRUE(a.ok() && b.ok());
            EXPECT_TRUE(a->pixels == b->pixels) << layoutName(to) << (rotated ? " rotated" : "");
        }
}

// The symmetric path (an unrotated latlong: one sixteenth's weights,
// mapped) is the direct one, every face's own texel loop: the same weights
// up to the rounding of mirrored coordinates (~1e-15) and float output
// (6e-8 of values in [0, 1)), so within 2 float steps off the faces' edges.
// Within 2 texels of an edge the direct loop's choices are not mirror
// images (a corner exactly on an edge goes to the lower face index; the
// part measured from another point of the density), so there the two
// differ by the quadratic density model's error, 1e-6 of a part at most
// (convert_area.h). Odd faces put texels on every mirror line (their own
// images) and one on the pole. A column map one texel off, a mirrored face
// texel or a texel left unwritten is off by O(0.1) (each tried).
TEST(ConvertArea, SymmetricPathIsTheDirectOne) {
    const Image src = randomTexels(Layout::latlong, 512, 256, 23, 0);
    struct Case {
        Layout to;
        int N;
    };
    for (const Case& c : {Case{Layout::vstrip, 128}, Case{Layout::hcross, 37}, Case{Layout::vcross, 101},
                          Case{Layout::vstrip, 27}, Case{Layout::hstrip, 8}}) {
        const auto size = layoutImageSize(c.to, c.N);
        ASSERT_TRUE(size.ok());
        Image a(size->width, size->height, 4), b(size->width, size->height, 4);
        std::vector<std::uint8_t> ua, ub;
        ExecOptions exec;
        detail::areaAverageToCube(src, Layout::latlong, a, c.to, dmat3(1.0), exec, ua, true);
        detail::areaAverageToCube(src, Layout::latlong, b, c.to, dmat3(1.0), exec, ub, false);
        double worst = 0, inner = 0;  // inner: off the edges (strips: a face per N x N block)
        const bool strip = c.to == Layout::vstrip || c.to == Layout::hstrip;
        for (int j = 0; j < a.height; ++j)
            for (int i = 0; i < a.width; ++i) {
                const int li = i % c.N, lj = j % c.N;
                const bool edge = std::min(std::min(li, lj), std::min(c.N - 1 - li, c.N - 1 - lj)) < 2;
                for (int k = 0; k < 4; ++k) {
                    const double d = std::fabs(a.at(i, j)[k] - b.at(i, j)[k]);
                    worst = std::max(worst, d);
                    if (strip && !edge) inner = std::max(inner, d);
                }
            }
        std::printf("  latlong 512 -> %s %d: symmetric against direct %.2e (off the edges %.2e)\n", layoutName(c.to),
                    c.N, worst, inner);
        EXPECT_LT(worst, 2e-6);
        EXPECT_LE(inner, 1.2e-7);
        EXPECT_EQ(std::count(ua.begin(), ua.end(), 1), 0);
        EXPECT_EQ(std::count(ub.begin(), ub.end(), 1), 0);
    }
}

}  // namespace
}  // namespace ibl
