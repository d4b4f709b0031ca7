// Conversions that map texels onto texels are copies, bit for bit
// (libibl/src/convert_exact.h): a test per case, each on a float image and
// on one of half values (whose half encoding must come back unchanged), each
// against an oracle written here from CONVENTIONS.md (the latlong and cube
// formulas and the cube arrangements' cells), not through LayoutMap.
#include <gtest/gtest.h>

#include <Imath/half.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <optional>
#include <random>
#include <vector>

#include "convert_exact.h"
#include "ibl/convert.h"
#include "ibl/orient.h"
#include "test_util.h"

using namespace ibl;
using namespace ibl::test;

namespace {

// ---------------------------------------------------------------- the oracle

// CONVENTIONS.md "cube": face order +X -X +Y -Y +Z -Z, axis, right, down.
const dvec3 kAxis[6] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
const dvec3 kRight[6] = {{0, 0, 1}, {0, 0, -1}, {1, 0, 0}, {1, 0, 0}, {-1, 0, 0}, {1, 0, 0}};
const dvec3 kDown[6] = {{0, -1, 0}, {0, -1, 0}, {0, 0, -1}, {0, 0, 1}, {0, -1, 0}, {0, -1, 0}};

// A face as placed in a cube arrangement: its grid cell and the directions
// of the cell's image right and down (CONVENTIONS.md "Cube file arrangements").
struct Cell {
    int col, row, face;
    dvec3 right, down;
};

std::vector<Cell> cells(Layout l) {
    std::vector<Cell> c;
    auto table = [&](int col, int row, int f) { c.push_back({col, row, f, kRight[f], kDown[f]}); };
    const dvec3 X(1, 0, 0), Y(0, 1, 0), Z(0, 0, 1);
    switch (l) {
        case Layout::faces:
        case Layout::vstrip:
            for (int f = 0; f < 6; ++f) table(0, f, f);
            break;
        case Layout::hstrip:
            for (int f = 0; f < 6; ++f) table(f, 0, f);
            break;
        case Layout::hcross:
            table(0, 1, 0), table(1, 1, 4), table(2, 1, 1), table(3, 1, 5);
            c.push_back({1, 0, 2, -X, Z});   // +Y: right -X, down +Z
            c.push_back({1, 2, 3, -X, -Z});  // -Y: right -X, down -Z
            break;
        case Layout::vcross:
            table(0, 1, 0), table(1, 1, 4), table(2, 1, 1);
            c.push_back({1, 0, 2, -X, Z});   // +Y
            c.push_back({1, 2, 3, -X, -Z});  // -Y
            c.push_back({1, 3, 5, -X, Y});   // -Z: right -X, down +Y
            break;
        default: ADD_FAILURE() << "not a cube layout";
    }
    return c;
}

int gridCols(Layout l) { return l == Layout::hstrip ? 6 : l == Layout::hcross ? 4 : l == Layout::vcross ? 3 : 1; }

// Direction through the centre of texel (i, j); nullopt for an empty cell.
std::optional<dvec3> oracleDirection(Layout l, int W, int H, int i, int j) {
    if (l == Layout::latlong) {
        const double u = (i + 0.5) / W, v = (j + 0.5) / H;
        const double lambda = 2 * kPi * (0.5 - u), beta = kPi * (0.5 - v);
        return dvec3(std::sin(lambda) * std::cos(beta), std::sin(beta), std::cos(lambda) * std::cos(beta));
    }
    const int N = W / gridCols(l);
    for (const Cell& c : cells(l))
        if (i / N == c.col && j / N == c.row) {
            const double a = 2.0 * (i % N + 0.5) / N - 1, b = 2.0 * (j % N + 0.5) / N - 1;
            return kAxis[c.face] + a * c.right + b * c.down;  // not normalised: only its direction counts
        }
    return std::nullopt;
}

// The texel holding direction d (the oracle's inverse map).
void oracleTexel(Layout l, int W, int H, const dvec3& d, int& i, int& j) {
    if (l == Layout::latlong) {
        const double lambda = std::atan2(d.x, d.z), beta = std::atan2(d.y, std::hypot(d.x, d.z));
        const double u = 0.5 - lambda / (2 * kPi), v = 0.5 - beta / kPi;
        i = ((static_cast<int>(std::floor(u * W)) % W) + W) % W;
        j = std::clamp(static_cast<int>(std::floor(v * H)), 0, H - 1);
        return;
    }
    const int N = W / gridCols(l);
    const std::vector<Cell> cs = cells(l);
    const Cell* best = &cs[0];
    for (const Cell& c : cs)
        if (glm::dot(d, kAxis[c.face]) > glm::dot(d, kAxis[best->face])) best = &c;
    const double t = glm::dot(d, kAxis[best->face]);
    const double a = glm::dot(d, best->right) / t, b = glm::dot(d, best->down) / t;
    i = best->col * N + std::clamp(static_cast<int>(std::floor((a + 1) / 2 * N)), 0, N - 1);
    j = best->row * N + std::clamp(static_cast<int>(std::floor((b + 1) / 2 * N)), 0, N - 1);
}

// What a copy must give: each output texel with data is the source texel
// at fileFromWorld times its direction (CONVENTIONS: the output shows the
// environment at w, which the file holds at worldFromFile^T w); empty
// texels 0 (alpha 0).
Image oracleCopy(const Image& src, Layout from, Layout to, int W, int H, const dmat3& worldFromFile) {
    Image out(W, H, hasEmptyTexels(to) ? 4 : 3);
    const dmat3 fileFromWorld = glm::transpose(worldFromFile);
    for (int j = 0; j < H; ++j)
        for (int i = 0; i < W; ++i) {
            const std::optional<dvec3> w = oracleDirection(to, W, H, i, j);
            if (!w) continue;
            int si, sj;
            oracleTexel(from, src.width, src.height, fileFromWorld * *w, si, sj);
            for (int c = 0; c < 3; ++c) out.at(i, j)[c] = src.at(si, sj)[c];
            if (out.channels == 4) out.at(i, j)[3] = 1.0f;
        }
    return out;
}

// ---------------------------------------------------------------- helpers

// Random texels of a layout image, as floats or as values a half holds.
enum class Values { floats, halves };
Image randomImage(Layout l, long long n, std::uint64_t seed, Values values) {
    const ImageSize sz = layoutImageSize(l, n).value();
    Image img(sz.width, sz.height, 3);
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<float> u(-2.0f, 1000.0f);
    for (float& v : img.pixels) v = values == Values::halves ? float(Imath::half(u(rng))) : u(rng);
    return img;
}

bool bitEqual(const Image& a, const Image& b) {
    return a.width == b.width && a.height == b.height && a.channels == b.channels &&
           std::memcmp(a.pixels.data(), b.pixels.data(), a.pixels.size() * sizeof(float)) == 0;
}

std::vector<std::uint16_t> halfBits(const Image& img) {
    std::vector<std::uint16_t> bits;
    for (float v : img.pixels) bits.push_back(Imath::half(v).bits());
    return bits;
}

Image convertWith(const Image& src, Layout from, Layout to, long long n, const dmat3& worldFromFile) {
    ConvertOptions o;
    o.worldFromFile = worldFromFile;
    Result<Image> r = convert(src, from, to, n, o);
    EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.error().message);
    return r.ok() ? std::move(r).value() : Image();
}

// The conversion is detected as a copy, equals `want` bit for bit, and, on
// half values, its half encoding is want's.
void expectCopy(const Image& src, Layout from, Layout to, long long n, const dmat3& worldFromFile, const Image& want,
                const std::string& what) {
    SCOPED_TRACE(what);
    EXPECT_TRUE(isExactCopy(from, src.width, src.height, to, want.width, want.height, worldFromFile));
    const Image got = convertWith(src, from, to, n, worldFromFile);
    EXPECT_TRUE(bitEqual(got, want));
    EXPECT_EQ(halfBits(got), halfBits(want));
}

// expectCopy against the geometric oracle, for float and half values.
void expectOracleCopy(Layout from, long long nFrom, Layout to, long long nTo, const dmat3& worldFromFile,
                      const std::string& what, std::uint64_t seed = 1) {
    for (Values v : {Values::floats, Values::halves}) {
        const Image src = randomImage(from, nFrom, seed, v);
        const ImageSize sz = layoutImageSize(to, nTo).value();
        expectCopy(src, from, to, nTo, worldFromFile, oracleCopy(src, from, to, sz.width, sz.height, worldFromFile),
                   what + (v == Values::halves ? " (half values)" : " (floats)"));
    }
}

// out(x, y) = in(mapX(x), mapY(y)) on a latlong, written by the test.
template <class MapX, class MapY>
Image movedLatlong(const Image& in, MapX mapX, MapY mapY) {
    Image out(in.width, in.height, 3);
    for (int j = 0; j < in.height; ++j)
        for (int i = 0; i < in.width; ++i)
            for (int c = 0; c < 3; ++c) out.at(i, j)[c] = in.at(mapX(i), mapY(j))[c];
    return out;
}

constexpr int kW = 64;  // latlong width of the small cases (64 x 32)
constexpr int kN = 16;  // cube face size of the small cases

int wrap(int x, int w) { return ((x % w) + w) % w; }

}  // namespace

// ---------------------------------------------------------------- latlong

TEST(ConvertExact, LatlongIdentity) {
    for (Values v : {Values::floats, Values::halves}) {
        const Image ll = randomImage(Layout::latlong, kW, 3, v);
        expectCopy(ll, Layout::latlong, Layout::latlong, kW, dmat3(1.0), ll, "identity");
    }
}

// Yaw 360 k / W: CONVENTIONS.md's yaw moves the content at +Z (the centre)
// to +X (u = 0.25), so the image shifts left by k columns:
// out(x, y) = in((x + k) mod W, y). (ConvertExact.LatlongYawSignAgreesWithResampling
// checks that sign on the resampling path.)
TEST(ConvertExact, LatlongYawByWholeColumnsIsAColumnShift) {
    for (Values v : {Values::floats, Values::halves}) {
        const Image ll = randomImage(Layout::latlong, kW, 4, v);
        for (int k : {16, -1, -5, -32, 7, 63}) {
            const double yaw = 360.0 * k / kW;  // 16 columns: yaw 90
            const Image want = movedLatlong(ll, [&](int x) { return wrap(x + k, kW); }, [](int y) { return y; });
            expectCopy(ll, Layout::latlong, Layout::latlong, kW, rotationYawPitchRollDeg(yaw, 0, 0), want,
                       "yaw " + std::to_string(yaw));
        }
    }
    expectOracleCopy(Layout::latlong, kW, Layout::latlong, kW, rotationYawPitchRollDeg(90, 0, 0), "yaw 90, oracle");
    expectOracleCopy(Layout::latlong, 1024, Layout::latlong, 1024, rotationYawPitchRollDeg(-360.0 * 3 / 1024, 0, 0),
                     "1024 wide, yaw -3 columns, oracle");
}

// The shift's sign, through the resampling path: a yaw a thousandth of a
// texel past k columns on a smooth 512 x 256 probe is resampled (not a copy)
// and lands within 1e-3 of the image shifted by +k columns, far from -k.
TEST(ConvertExact, LatlongYawSignAgreesWithResampling) {
    const int W = 512, H = 256, k = 32;
    const Image ll = pointSampled(Layout::latlong, W, H, [](const dvec3& w, double* v) {
        v[0] = 1.0 + 0.5 * w.x + 0.3 * w.z;
        v[1] = 1.0 + 0.4 * w.x * w.z;
        v[2] = 1.0 - 0.3 * w.x + 0.2 * w.y;
    });
    const dmat3 R = rotationYawPitchRollDeg(360.0 * (k + 1e-3) / W, 0, 0);
    EXPECT_FALSE(isExactCopy(Layout::latlong, W, H, Layout::latlong, W, H, R));
    const Image got = convertWith(ll, Layout::latlong, Layout::latlong, W, R);
    double plus = 0, minus = 0;
    for (int j = 0; j < H; ++j)
        for (int i = 0; i < W; ++i)
            for (int c = 0; c < 3; ++c) {
                plus = std::max(plus, double(std::fabs(got.at(i, j)[c] - ll.at(wrap(i + k, W), j)[c])));
                minus = std::max(minus, double(std::fabs(got.at(i, j)[c] - ll.at(wrap(i - k, W), j)[c])));
            }
    EXPECT_LT(plus, 1e-3);
    EXPECT_GT(minus, 0.05);
}

// Mirrors (CONVENTIONS.md / docs/conventions.md): x flips left-right
// (u -> 1 - u), y top-bottom, z reflects about the u = 0.25 and 0.75
// columns (u -> 0.5 - u: column x -> W/2 - 1 - x mod W).
TEST(ConvertExact, LatlongMirrors) {
    const int H = kW / 2;
    for (Values v : {Values::floats, Values::halves}) {
        const Image ll = randomImage(Layout::latlong, kW, 5, v);
        auto same = [](int q) { return q; };
        expectCopy(ll, Layout::latlong, Layout::latlong, kW, mirrorMatrix("x").value(),
                   movedLatlong(ll, [&](int x) { return kW - 1 - x; }, same), "mirror x");
        expectCopy(ll, Layout::latlong, Layout::latlong, kW, mirrorMatrix("y").value(),
                   movedLatlong(ll, same, [&](int y) { return H - 1 - y; }), "mirror y");
        expectCopy(ll, Layout::latlong, Layout::latlong, kW, mirrorMatrix("z").value(),
                   movedLatlong(ll, [&](int x) { return wrap(kW / 2 - 1 - x, kW); }, same), "mirror z");
    }
    for (const char* axis : {"x", "y", "z"})
        expectOracleCopy(Layout::latlong, kW, Layout::latlong, kW, mirrorMatrix(axis).value(),
                         std::string("mirror ") + axis + ", oracle");
}

// Every latlong preset keeps +Y on the Y axis (a yaw or a mirror): a copy.
TEST(ConvertExact, LatlongConventionPresets) {
    for (const Convention& c : conventions()) {
        if (c.cubeOnly) continue;
        expectOracleCopy(Layout::latlong, kW, Layout::latlong, kW, c.worldFromFile, c.name);
    }
}

// A yaw of 1 degree on a 1024-wide latlong is 2.84 columns: resampled.
TEST(ConvertExact, LatlongYawOfOneDegreeIsResampled) {
    const Image ll = randomImage(Layout::latlong, 1024, 6, Values::floats);
    const dmat3 R = rotationYawPitchRollDeg(1.0, 0, 0);
    EXPECT_FALSE(isExactCopy(Layout::latlong, 1024, 512, Layout::latlong, 1024, 512, R));
    EXPECT_FALSE(detail::findTexelPermutation(Layout::latlong, 1024, 512, Layout::latlong, 1024, 512,
                                              glm::transpose(R)));
    const Image got = convertWith(ll, Layout::latlong, Layout::latlong, 1024, R);
    for (int k : {2, 3}) {
        const Image shifted = movedLatlong(ll, [&](int x) { return wrap(x + k, 1024); }, [](int y) { return y; });
        EXPECT_FALSE(bitEqual(got, shifted)) << k << " columns";
    }
    // and sizes or layouts that differ are never copies
    EXPECT_FALSE(isExactCopy(Layout::latlong, 1024, 512, Layout::latlong, 512, 256, dmat3(1.0)));
    EXPECT_FALSE(isExactCopy(Layout::latlong, 1024, 512, Layout::vstrip, 256, 1536, dmat3(1.0)));
    // a tilt of +Y is not a texel map of a latlong
    EXPECT_FALSE(isExactCopy(Layout::latlong, 64, 32, Layout::latlong, 64, 32, rotationYawPitchRollDeg(0, 90, 0)));
}

// ---------------------------------------------------------------- cubes

// Every preset's matrix is a signed permutation: on cube layouts a copy,
// alone and after the preset's face order (the CLI's composition).
TEST(ConvertExact, CubeConventionPresets) {
    for (const Convention& c : conventions()) {
        expectOracleCopy(Layout::vstrip, kN, Layout::vstrip, kN, c.worldFromFile, c.name + ", vstrip");
        expectOracleCopy(Layout::hcross, kN, Layout::vcross, kN, c.worldFromFile, c.name + ", hcross to vcross");
        Image file = randomImage(Layout::hstrip, kN, 7, Values::halves);
        applyCubeFaceOrder(file, Layout::hstrip, c);
        const ImageSize sz = layoutImageSize(Layout::vstrip, kN).value();
        expectCopy(file, Layout::hstrip, Layout::vstrip, kN, c.worldFromFile,
                   oracleCopy(file, Layout::hstrip, Layout::vstrip, sz.width, sz.height, c.worldFromFile),
                   c.name + ", face order then matrix, hstrip to vstrip");
    }
}

// vstrip -> hcross -> faces -> vstrip: each step a copy (against the
// oracle), and the chain gives back the vstrip bit for bit.
TEST(ConvertExact, CubeArrangementChain) {
    for (Values v : {Values::floats, Values::halves}) {
        const Image vs = randomImage(Layout::vstrip, kN, 8, v);
        const Layout chain[] = {Layout::vstrip, Layout::hcross, Layout::faces, Layout::vstrip};
        Image cur = vs;
        for (int k = 1; k < 4; ++k) {
            const ImageSize sz = layoutImageSize(chain[k], kN).value();
            const Image want = oracleCopy(cur, chain[k - 1], chain[k], sz.width, sz.height, dmat3(1.0));
            expectCopy(cur, chain[k - 1], chain[k], kN, dmat3(1.0), want,
                       std::string(layoutName(chain[k - 1])) + " to " + layoutName(chain[k]));
            cur = want;
        }
        EXPECT_TRUE(bitEqual(cur, vs)) << "vstrip -> hcross -> faces -> vstrip";
    }
    for (Layout a : {Layout::vstrip, Layout::hstrip, Layout::hcross, Layout::vcross})
        for (Layout b : {Layout::faces, Layout::hstrip, Layout::hcross, Layout::vcross})
            expectOracleCopy(a, kN, b, kN, dmat3(1.0), std::string(layoutName(a)) + " to " + layoutName(b));
}

// Quarter turns (yaw 90 and others) move faces onto faces with a turn.
TEST(ConvertExact, CubeQuarterTurns) {
    for (const dvec3& ypr : {dvec3(90, 0, 0), dvec3(-90, 0, 0), dvec3(180, 0, 0), dvec3(0, 90, 0), dvec3(0, 0, 90),
                             dvec3(90, 90, -90), dvec3(270, 180, 90)}) {
        const dmat3 R = rotationYawPitchRollDeg(ypr.x, ypr.y, ypr.z);
        const std::string name = "yaw/pitch/roll " + std::to_string(int(ypr.x)) + "," + std::to_string(int(ypr.y)) +
                                 "," + std::to_string(int(ypr.z));
        expectOracleCopy(Layout::vstrip, kN, Layout::vstrip, kN, R, name);
        expectOracleCopy(Layout::vcross, kN, Layout::hcross, kN, R, name + ", vcross to hcross");
    }
    // cos(pi/2) = 6e-17 from radians: snapped to the signed permutation
    const double c = std::cos(kPi / 2), s = std::sin(kPi / 2);
    dmat3 R(1.0);
    R[0][0] = c, R[2][0] = s, R[0][2] = -s, R[2][2] = c;  // Ry(90), column-major
    EXPECT_NE(c, 0.0);
    expectOracleCopy(Layout::vstrip, kN, Layout::faces, kN, R, "yaw 90 from radians");
    // a degree off is not a copy
    EXPECT_FALSE(isExactCopy(Layout::vstrip, kN, 6 * kN, Layout::vstrip, kN, 6 * kN,
                             rotationYawPitchRollDeg(91, 0, 0)));
}

// The composition of a preset, a mirror, a rotation and a new arrangement.
TEST(ConvertExact, CombinedTransforms) {
    const Convention gltf = findConvention("gltf").value(), unity = findConvention("unity").value();
    const dmat3 cube = rotationYawPitchRollDeg(270, 0, 90) * mirrorMatrix("y").value() * gltf.worldFromFile;
    expectOracleCopy(Layout::vstrip, kN, Layout::hcross, kN, cube, "gltf, mirror y, yaw 270 roll 90, to hcross");
    const dmat3 ll = rotationYawPitchRollDeg(360.0 * 5 / kW, 0, 0) * mirrorMatrix("x").value() * unity.worldFromFile;
    expectOracleCopy(Layout::latlong, kW, Layout::latlong, kW, ll, "unity, mirror x, yaw 5 columns");
}

// ---------------------------------------------------------------- other layouts

// Identity on the disc and octahedral layouts: texels with data (those whose
// square meets the disc, CONVENTIONS' x = 2u - 1, y = 1 - 2v) copied, others
// 0 with alpha 0; the sphere's x mirror flips columns (w.x -> -w.x is
// x -> -x on the disc).
TEST(ConvertExact, DiscAndOctahedralLayouts) {
    for (Layout l : {Layout::sphere, Layout::angular, Layout::paraboloid, Layout::octahedral}) {
        const Image src = randomImage(l, 64, 9, Values::halves);
        auto hasData = [&](int i, int j) {
            if (l == Layout::octahedral) return true;
            const int D = src.height;  // disc diameter in texels
            const int ii = i % D;
            const double x0 = 2.0 * ii / D - 1, x1 = 2.0 * (ii + 1) / D - 1;
            const double y0 = 2.0 * j / D - 1, y1 = 2.0 * (j + 1) / D - 1;
            const double x = std::clamp(0.0, x0, x1), y = std::clamp(0.0, y0, y1);
            return x * x + y * y < 1.0;
        };
        for (bool mirror : {false, true}) {
            if (mirror && l != Layout::sphere) continue;
            Image want(src.width, src.height, hasEmptyTexels(l) ? 4 : 3);
            for (int j = 0; j < src.height; ++j)
                for (int i = 0; i < src.width; ++i) {
                    if (!hasData(i, j)) continue;
                    const float* in = src.at(mirror ? src.width - 1 - i : i, j);
                    for (int c = 0; c < 3; ++c) want.at(i, j)[c] = in[c];
                    if (want.channels == 4) want.at(i, j)[3] = 1.0f;
                }
            expectCopy(src, l, l, 64, mirror ? mirrorMatrix("x").value() : dmat3(1.0), want,
                       std::string(layoutName(l)) + (mirror ? " mirror x" : " identity"));
        }
    }
}

// ---------------------------------------------------------------- the pieces

TEST(ConvertExact, SignedPermutationsAreSnappedWithinTolerance) {
    dmat3 m(0.0);
    m[2][0] = 1.0 - 1e-13, m[1][1] = -1.0, m[0][2] = 6e-17 + 1.0;  // a signed permutation up to 1e-13
    m[0][0] = 6e-17;
    const std::optional<dmat3> s = detail::snapSignedPermutation(m);
    ASSERT_TRUE(s);
    EXPECT_EQ((*s)[2][0], 1.0);
    EXPECT_EQ((*s)[0][0], 0.0);
    EXPECT_EQ((*s)[1][1], -1.0);
    m[0][0] = 1e-9;  // beyond 1e-12
    EXPECT_FALSE(detail::snapSignedPermutation(m));
    EXPECT_FALSE(detail::snapSignedPermutation(dmat3(0.0)));
    dmat3 twice(0.0);  // two entries in one row
    twice[0][0] = twice[1][0] = twice[2][2] = 1.0;
    EXPECT_FALSE(detail::snapSignedPermutation(twice));
}

// The copy's result does not depend on the thread count, and the texels of
// cross cells without a face are written (0, alpha 0) over whatever dst held.
TEST(ConvertExact, WritesEveryTexelWithAnyThreadCount) {
    const Image vs = randomImage(Layout::vstrip, 33, 10, Values::floats);
    const ImageSize sz = layoutImageSize(Layout::hcross, 33).value();
    const Image want = oracleCopy(vs, Layout::vstrip, Layout::hcross, sz.width, sz.height, dmat3(1.0));
    for (int threads : {1, 2, 0}) {
        Image dst(sz.width, sz.height, 4, 7.0f);
        ConvertOptions o;
        o.exec.threads = threads;
        ASSERT_TRUE(convertInto(vs, Layout::vstrip, dst, Layout::hcross, o).ok());
        EXPECT_TRUE(bitEqual(dst, want)) << threads << " threads";
    }
}

// ---------------------------------------------------------------- output conventions

// toConvention (writing for a tool) then reading back as --convention does
// (applyCubeFaceOrder, then worldFromFile) gives the probe back bit for
// bit, for every preset, on latlongs and every cube arrangement, float and
// half values: both steps are texel copies at one size. Where the preset
// is not ours the file differs from the probe (the write is not a no-op).
// The geometry of the written files is checked against each tool's own
// formula in test_orient.cpp (Orient.ToConvention*).
TEST(ConvertExact, ToConventionRoundTripsEveryPreset) {
    const std::pair<Layout, long long> cases[] = {{Layout::latlong, kW}, {Layout::vstrip, kN}, {Layout::hstrip, kN},
                                                  {Layout::hcross, kN},  {Layout::vcross, kN}, {Layout::faces, kN}};
    ASSERT_GE(conventions().size(), 10u);
    for (const Convention& c : conventions())
        for (auto [layout, n] : cases)
            for (Values v : {Values::floats, Values::halves}) {
                SCOPED_TRACE(c.name + " " + layoutName(layout) + (v == Values::halves ? " (half values)" : " (floats)"));
                const Image src = randomImage(layout, n, 7, v);
                bool exact = false;
                Result<Image> file = toConvention(src, layout, c, {}, &exact);
                if (c.cubeOnly && !isCubeLayout(layout)) {
                    EXPECT_FALSE(file.ok());
                    continue;
                }
                ASSERT_TRUE(file.ok()) << file.error().message;
                EXPECT_TRUE(exact);
                // the probe as our reader keeps it: data texels, alpha 1 on crosses, empty cells 0
                const Image want = convertWith(src, layout, layout, n, dmat3(1.0));
                if (!isIdentityConvention(c)) {
                    EXPECT_FALSE(bitEqual(*file, want));
                }
                Image read = *file;
                applyCubeFaceOrder(read, layout, c, FaceOrder::fileToOurs);
                EXPECT_TRUE(isExactCopy(layout, read.width, read.height, layout, read.width, read.height, c.worldFromFile));
                const Image back = convertWith(read, layout, layout, n, c.worldFromFile);
                EXPECT_TRUE(bitEqual(back, want));
                EXPECT_EQ(halfBits(back), halfBits(want));
            }
}

// A latlong whose width is not a multiple of 4 cannot take a quarter yaw
// (gltf, blender, unity) as a copy: toConvention says it resampled.
TEST(ConvertExact, ToConventionSaysWhenItResamples) {
    const Image src = randomImage(Layout::latlong, 30, 3, Values::floats);  // 30 x 15
    bool exact = true;
    ASSERT_TRUE(toConvention(src, Layout::latlong, findConvention("gltf").value(), {}, &exact).ok());
    EXPECT_FALSE(exact);
    ASSERT_TRUE(toConvention(src, Layout::latlong, findConvention("unreal").value(), {}, &exact).ok());
    EXPECT_TRUE(exact);  // a half turn: 15 columns
}
