// Orientation: rotations, mirrors and convention presets.
//
// The preset checks are oracles written from each tool's own formula (cited
// beside each lambda; docs/conventions.md gives the sources in full), never
// from libibl's tables: for a tool-world direction t, the tool's formula
// gives the texel (u, v) that holds L(t); our latlong formula at (u, v) gives
// the file direction d; the preset must send d to axes(t), t's direction in
// our world. Cube presets are checked the same way, texel for texel, from
// the tool's cube face table, after applyCubeFaceOrder.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "ibl/convert.h"
#include "ibl/layout.h"
#include "ibl/orient.h"

using namespace ibl;

namespace {

constexpr double kPi = std::numbers::pi;

dvec3 mul(const dmat3& m, const dvec3& v) { return m * v; }
double maxAbsDiff(const dmat3& a, const dmat3& b) {
    double e = 0;
    for (int c = 0; c < 3; ++c)
        for (int r = 0; r < 3; ++r) e = std::max(e, std::fabs(a[c][r] - b[c][r]));
    return e;
}
double dist(const dvec3& a, const dvec3& b) { return glm::length(a - b); }
double det(const dmat3& m) { return glm::determinant(m); }

// Our latlong map, written from CONVENTIONS.md (not from libibl).
dvec3 oursLatlong(double u, double v) {
    double lambda = 2 * kPi * (0.5 - u), beta = kPi * (0.5 - v);
    return {std::sin(lambda) * std::cos(beta), std::sin(beta), std::cos(lambda) * std::cos(beta)};
}

Convention preset(const std::string& name) {
    auto r = findConvention(name);
    EXPECT_TRUE(r.ok()) << name;
    return r.ok() ? r.value() : Convention{};
}

// ---------------------------------------------------------------------------
// Each tool: its direction -> image (u, v) formula, with v measured from the
// TOP row (tools whose texture v grows upwards are converted: v = 1 - v'),
// and its world axes -> ours.
struct ToolLatlong {
    std::string preset;
    std::function<dvec2(const dvec3&)> uvOf;    // tool direction -> (u, v top-down)
    std::function<dvec3(const dvec3&)> toOurs;  // tool world -> our world
    std::vector<std::pair<dvec3, dvec3>> landmarks;  // (tool direction, expected ours)
};

dvec3 zUpToOurs(const dvec3& t) { return {t.x, t.z, -t.y}; }  // Blender glTF exporter swizzle
dvec3 leftYUpToOurs(const dvec3& t) { return {-t.x, t.y, t.z}; }  // UnityGLTF: x -> -x
dvec3 unrealToOurs(const dvec3& e) { return {e.x, e.z, e.y}; }  // FBX/glTF import, inverted

std::vector<ToolLatlong> tools() {
    std::vector<ToolLatlong> t;
    // OpenImageIO vector_to_latlong, y_is_up: s = atan2(-x, z)/2pi + 0.5,
    // t = 0.5 - atan2(y, hypot(z, -x))/pi. Same world as ours.
    t.push_back({"openexr",
                 [](const dvec3& d) {
                     return dvec2(std::atan2(-d.x, d.z) / (2 * kPi) + 0.5,
                                  0.5 - std::atan2(d.y, std::hypot(d.z, -d.x)) / kPi);
                 },
                 [](const dvec3& d) { return d; },
                 {{{0, 0, 1}, {0, 0, 1}}, {{1, 0, 0}, {1, 0, 0}}, {{0, 1, 0}, {0, 1, 0}}}});
    // Mitsuba 3 envmap.cpp direction_to_uv: (atan2(x, -z)/2pi, acos(y)/pi), v from the top row.
    t.push_back({"mitsuba",
                 [](const dvec3& d) {
                     return dvec2(std::atan2(d.x, -d.z) / (2 * kPi), std::acos(std::clamp(d.y, -1.0, 1.0)) / kPi);
                 },
                 [](const dvec3& d) { return d; },
                 {{{0, 0, -1}, {0, 0, -1}}, {{1, 0, 0}, {1, 0, 0}}, {{0, 1, 0}, {0, 1, 0}}}});
    // OpenImageIO vector_to_latlong, z up: s = atan2(y, x)/2pi + 0.5,
    // t = 0.5 - atan2(z, hypot(x, y))/pi; right-handed Z-up world.
    t.push_back({"oiio-zup",
                 [](const dvec3& d) {
                     return dvec2(std::atan2(d.y, d.x) / (2 * kPi) + 0.5,
                                  0.5 - std::atan2(d.z, std::hypot(d.x, d.y)) / kPi);
                 },
                 zUpToOurs,
                 // image centre is oiio +X = our +X; oiio +Y (u = 0.75) = our -Z
                 {{{1, 0, 0}, {1, 0, 0}}, {{0, 1, 0}, {0, 0, -1}}, {{0, 0, 1}, {0, 1, 0}}}});
    // Blender node_tex_environment_equirectangular: u = -atan2(y, x)/2pi + 0.5,
    // v' = atan2(z, hypot(x, y))/pi + 0.5 with v' = 1 at the top row.
    t.push_back({"blender",
                 [](const dvec3& d) {
                     return dvec2(-std::atan2(d.y, d.x) / (2 * kPi) + 0.5,
                                  1.0 - (std::atan2(d.z, std::hypot(d.x, d.y)) / kPi + 0.5));
                 },
                 zUpToOurs,
                 // Blender's sun at +X: our +X (latlong u = 0.25); Blender +Y (back of front view): our -Z
                 {{{1, 0, 0}, {1, 0, 0}}, {{0, 1, 0}, {0, 0, -1}}, {{0, 0, 1}, {0, 1, 0}}}});
    // three.js equirectUv: u = atan(z, x)/2pi + 0.5, v' = asin(y)/pi + 0.5, flipY
    // textures put the top row at v' = 1.
    t.push_back({"gltf",
                 [](const dvec3& d) {
                     return dvec2(std::atan2(d.z, d.x) / (2 * kPi) + 0.5,
                                  1.0 - (std::asin(std::clamp(d.y, -1.0, 1.0)) / kPi + 0.5));
                 },
                 [](const dvec3& d) { return d; },
                 {{{1, 0, 0}, {1, 0, 0}}, {{0, 0, 1}, {0, 0, 1}}, {{0, 1, 0}, {0, 1, 0}}}});
    // pbrt-v3 InfiniteAreaLight::Le: st = (SphericalPhi(w)/2pi, SphericalTheta(w)/pi),
    // phi = atan2(y, x) in [0, 2pi), theta = acos(z); t = 0 is the first (top) row.
    t.push_back({"pbrt-v3",
                 [](const dvec3& d) {
                     double phi = std::atan2(d.y, d.x);
                     if (phi < 0) phi += 2 * kPi;
                     return dvec2(phi / (2 * kPi), std::acos(std::clamp(d.z, -1.0, 1.0)) / kPi);
                 },
                 zUpToOurs,
                 // u = 0 is pbrt +X = our +X; image centre is pbrt -X = our -X
                 {{{1, 0, 0}, {1, 0, 0}}, {{-1, 0, 0}, {-1, 0, 0}}, {{0, 0, 1}, {0, 1, 0}}}});
    // Unity Skybox-Panoramic ToRadialCoords: uv = (0.5, 1) - (atan2(z, x)/2pi, acos(y)/pi),
    // Unity's v' = 1 is the top row.
    t.push_back({"unity",
                 [](const dvec3& d) {
                     double vp = 1.0 - std::acos(std::clamp(d.y, -1.0, 1.0)) / kPi;
                     return dvec2(0.5 - std::atan2(d.z, d.x) / (2 * kPi), 1.0 - vp);
                 },
                 leftYUpToOurs,
                 // image centre is Unity +X = our -X; Unity forward +Z = our +Z
                 {{{1, 0, 0}, {-1, 0, 0}}, {{0, 0, 1}, {0, 0, 1}}, {{0, 1, 0}, {0, 1, 0}}}});
    // Unreal TextureCompressorModule LookupLongLat on L = (X, Z, Y) of the UE direction
    // (TransformSideToWorldSpace's "Unreal way"): u = (1 + atan2(L.x, -L.z)/pi)/2, v = acos(L.y)/pi.
    t.push_back({"unreal",
                 [](const dvec3& e) {
                     dvec3 l(e.x, e.z, e.y);
                     return dvec2((1 + std::atan2(l.x, -l.z) / kPi) / 2, std::acos(std::clamp(l.y, -1.0, 1.0)) / kPi);
                 },
                 unrealToOurs,
                 // image centre is UE -Y = our -Z; UE forward +X = our +X; UE up +Z = our +Y
                 {{{0, -1, 0}, {0, 0, -1}}, {{1, 0, 0}, {1, 0, 0}}, {{0, 0, 1}, {0, 1, 0}}}});
    // "three" names three.js, whose equirectUv the gltf row above is
    for (const ToolLatlong& tool : std::vector<ToolLatlong>(t))
        if (tool.preset == "gltf") {
            t.push_back(tool);
            t.back().preset = "three";
        }
    return t;
}

// ---------------------------------------------------------------------------
// Cube face tables. The GL / D3D / RenderMan table (OpenGL spec, "Cube Map
// Texture Selection"; D3D "Cube map coordinate system"): for the major axis
// face, (sc, tc), s = (sc/|ma| + 1)/2, t = (tc/|ma| + 1)/2, t = 0 the first
// (top) row. Inverted here: the sampling direction g of face-plane (a, b).
dvec3 glFaceDir(int face, double a, double b) {
    switch (face) {
        case 0: return {1, -b, -a};   // +X: sc = -z, tc = -y
        case 1: return {-1, -b, a};   // -X: sc = +z, tc = -y
        case 2: return {a, 1, b};     // +Y: sc = +x, tc = +z
        case 3: return {a, -1, -b};   // -Y: sc = +x, tc = -z
        case 4: return {a, -b, 1};    // +Z: sc = +x, tc = -y
        default: return {-a, -b, -1}; // -Z: sc = -x, tc = -y
    }
}

struct ToolCube {
    std::string preset;
    // Slot k, face-plane (a, b) -> the direction in OUR world it shows.
    std::function<dvec3(int, double, double)> slotDirOurs;
};

std::vector<ToolCube> cubeTools() {
    std::vector<ToolCube> t;
    // Raw GL / D3D: the table's world is left-handed x right, y up, z forward.
    auto lh = [](int k, double a, double b) { return leftYUpToOurs(glFaceDir(k, a, b)); };
    t.push_back({"gl-cube", lh});
    t.push_back({"dx-cube", lh});
    // three.js CubeTexture: textureCube(envMap, vec3(flipEnvMap * r.x, r.yz)), flipEnvMap = -1:
    // world direction r samples g = (-r.x, r.y, r.z); three's world is ours.
    for (const char* name : {"gltf", "three"})
        t.push_back({name, [](int k, double a, double b) {
                         dvec3 g = glFaceDir(k, a, b);
                         return dvec3(-g.x, g.y, g.z);
                     }});
    // Unity: texCUBE with Unity world directions (D3D table), left-handed Y-up.
    t.push_back({"unity", lh});
    // Unreal: the D3D table sampled with UE world vectors (the long-lat import
    // fills hardware direction g from L = (g.x, g.z, g.y)); UE world -> ours.
    t.push_back({"unreal", [](int k, double a, double b) { return unrealToOurs(glFaceDir(k, a, b)); }});
    // Every other preset stores our own table.
    for (const char* n : {"openexr", "mitsuba", "oiio-zup", "blender", "pbrt-v3"}) {
        std::string name = n;
        t.push_back({name, [name](int k, double a, double b) {
                         return preset(name).worldFromFile * cubeFaceToDirection(k, a, b);
                     }});
    }
    return t;
}

// Fills slot k of a cube-layout image (the cell cubeGrid gives index k, in
// table orientation) by f(k, a, b); empty cross cells get a sentinel.
Image makeCube(Layout layout, int n, const std::function<dvec3(int, double, double)>& f) {
    const CubeGrid& g = cubeGrid(layout);
    Image img(g.cols * n, g.rows * n, 4, -7.0f);
    for (int k = 0; k < 6; ++k)
        for (int j = 0; j < n; ++j)
            for (int i = 0; i < n; ++i) {
                double a = 2 * (i + 0.5) / n - 1, b = 2 * (j + 0.5) / n - 1;
                dvec3 w = glm::normalize(f(k, a, b));
                int ci = g.cells[k].rotated180 ? n - 1 - i : i, cj = g.cells[k].rotated180 ? n - 1 - j : j;
                float* p = img.at(g.cells[k].col * n + ci, g.cells[k].row * n + cj);
                p[0] = float(w.x), p[1] = float(w.y), p[2] = float(w.z), p[3] = float(k);
            }
    return img;
}

}  // namespace

// ---------------------------------------------------------------------------
TEST(Orient, RotationIsOrthonormalWithDetOne) {
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> ang(-720, 720);
    for (int t = 0; t < 100; ++t) {
        dmat3 r = rotationYawPitchRollDeg(ang(rng), ang(rng), ang(rng));
        EXPECT_LT(maxAbsDiff(glm::transpose(r) * r, dmat3(1.0)), 1e-14);
        EXPECT_NEAR(det(r), 1.0, 1e-14);
    }
}

TEST(Orient, YawNinetyMovesForwardToPlusX) {
    dvec3 w = mul(rotationYawPitchRollDeg(90, 0, 0), {0, 0, 1});
    EXPECT_LT(dist(w, {1, 0, 0}), 1e-15);
    // the latlong centre (u = 0.5) moves to u = 0.25: the image shifts left by a quarter
    EXPECT_LT(dist(w, oursLatlong(0.25, 0.5)), 1e-15);
    // pitch 90 about +X takes +Y to +Z, roll 90 about +Z takes +X to +Y (right-handed)
    EXPECT_LT(dist(mul(rotationYawPitchRollDeg(0, 90, 0), {0, 1, 0}), {0, 0, 1}), 1e-15);
    EXPECT_LT(dist(mul(rotationYawPitchRollDeg(0, 0, 90), {1, 0, 0}), {0, 1, 0}), 1e-15);
}

TEST(Orient, FullTurnsAreIdentity) {
    EXPECT_LT(maxAbsDiff(rotationYawPitchRollDeg(360, 0, 0), dmat3(1.0)), 1e-12);
    EXPECT_LT(maxAbsDiff(rotationYawPitchRollDeg(0, -360, 720), dmat3(1.0)), 1e-12);
    EXPECT_LT(maxAbsDiff(rotationYawPitchRollDeg(360.0, 360.0, 360.0), dmat3(1.0)), 1e-12);
}

TEST(Orient, CompositionOrderIsYawPitchRoll) {
    // R = Ry(yaw) Rx(pitch) Rz(roll): roll first, yaw last on the vector.
    dmat3 r = rotationYawPitchRollDeg(90, 90, 0);
    // Rx(90) +Z = -Y, then Ry(90) leaves -Y: -Y. (Ry first would give Rx(90) +X = +X.)
    EXPECT_LT(dist(mul(r, {0, 0, 1}), {0, -1, 0}), 1e-15);
    dmat3 ry = rotationYawPitchRollDeg(30, 0, 0), rx = rotationYawPitchRollDeg(0, 40, 0),
          rz = rotationYawPitchRollDeg(0, 0, 50);
    EXPECT_LT(maxAbsDiff(rotationYawPitchRollDeg(30, 40, 50), ry * rx * rz), 1e-15);
    EXPECT_GT(maxAbsDiff(rotationYawPitchRollDeg(30, 40, 50), rz * rx * ry), 0.1);
}

TEST(Orient, MirrorsHaveDetMinusOne) {
    for (const char* a : {"x", "y", "z"}) {
        auto m = mirrorMatrix(a);
        ASSERT_TRUE(m.ok()) << a;
        EXPECT_EQ(det(*m), -1.0);
        EXPECT_LT(maxAbsDiff(*m * *m, dmat3(1.0)), 0.0 + 1e-300);
    }
    EXPECT_EQ(mul(mirrorMatrix("x").value(), {1, 2, 3}), dvec3(-1, 2, 3));
    EXPECT_EQ(mul(mirrorMatrix("z").value(), {1, 2, 3}), dvec3(1, 2, -3));
    for (const char* bad : {"", "w", "xy", "-x"}) {
        auto m = mirrorMatrix(bad);
        ASSERT_FALSE(m.ok()) << bad;
        EXPECT_EQ(m.error().message.find('\n'), std::string::npos);
    }
}

TEST(Orient, ParseRotation) {
    auto r = parseRotation("90,0,0");
    ASSERT_TRUE(r.ok());
    EXPECT_LT(maxAbsDiff(*r, rotationYawPitchRollDeg(90, 0, 0)), 0.0 + 1e-300);
    auto s = parseRotation(" 12.5, -40 ,+7e1");
    ASSERT_TRUE(s.ok()) << s.error().message;
    EXPECT_LT(maxAbsDiff(*s, rotationYawPitchRollDeg(12.5, -40, 70)), 1e-15);
    for (const char* bad : {"1,2", "a,b,c", "1,2,3,4", "nan,0,0", "inf,0,0", "", "1,,3", "1,2,3x", "1 2 3"}) {
        auto e = parseRotation(bad);
        ASSERT_FALSE(e.ok()) << bad;
        EXPECT_FALSE(e.error().message.empty());
        EXPECT_EQ(e.error().message.find('\n'), std::string::npos) << e.error().message;
    }
}

TEST(Orient, PresetsExistAndAreSignedPermutations) {
    const std::vector<std::string> required = {"openexr", "mitsuba", "oiio-zup", "blender", "gltf",   "three",
                                               "pbrt-v3", "unity",   "unreal",   "gl-cube", "dx-cube"};
    ASSERT_GE(conventions().size(), required.size());
    for (const std::string& n : required) {
        auto c = findConvention(n);
        ASSERT_TRUE(c.ok()) << n;
        EXPECT_EQ(c->name, n);
        EXPECT_FALSE(c->description.empty());
        EXPECT_EQ(c->description.find('\n'), std::string::npos);
        EXPECT_EQ(c->cubeOnly, n == "gl-cube" || n == "dx-cube") << n;
    }
    for (const Convention& c : conventions()) {
        const dmat3& m = c.worldFromFile;
        EXPECT_LT(maxAbsDiff(glm::transpose(m) * m, dmat3(1.0)), 1e-15) << c.name;
        EXPECT_EQ(std::fabs(det(m)), 1.0) << c.name;
        EXPECT_LT(maxAbsDiff(glm::inverse(m) * m, dmat3(1.0)), 1e-15) << c.name;
        for (int col = 0; col < 3; ++col)
            for (int row = 0; row < 3; ++row) {
                double e = m[col][row];
                EXPECT_TRUE(e == 0.0 || e == 1.0 || e == -1.0) << c.name;
            }
        std::array<bool, 6> seen{};
        for (int f : c.faceInSlot) {
            ASSERT_TRUE(f >= 0 && f < 6) << c.name;
            EXPECT_FALSE(seen[f]) << c.name;
            seen[f] = true;
        }
    }
    auto bad = findConvention("maya");
    ASSERT_FALSE(bad.ok());
    EXPECT_NE(bad.error().message.find("blender"), std::string::npos);  // lists the known names
}

TEST(Orient, PresetDeterminants) {
    // Mirrored tools (their u runs anticlockwise seen from above in a right-handed Z-up world).
    EXPECT_EQ(det(preset("oiio-zup").worldFromFile), -1.0);
    EXPECT_EQ(det(preset("pbrt-v3").worldFromFile), -1.0);
    for (const char* n : {"openexr", "mitsuba", "blender", "gltf", "three", "unity", "unreal", "gl-cube", "dx-cube"})
        EXPECT_EQ(det(preset(n).worldFromFile), 1.0) << n;
}

TEST(Orient, LatlongLandmarksFromEachToolsFormula) {
    std::mt19937 rng(11);
    std::normal_distribution<double> nd;
    for (const ToolLatlong& tool : tools()) {
        const Convention c = preset(tool.preset);
        auto check = [&](const dvec3& toolDir, const dvec3& expectOurs, bool named) {
            dvec3 t = glm::normalize(toolDir);
            dvec2 uv = tool.uvOf(t);
            dvec3 d = oursLatlong(uv.x, uv.y);
            dvec3 w = c.worldFromFile * d;
            EXPECT_LT(dist(w, tool.toOurs(t)), 1e-12) << tool.preset << " t=" << t.x << "," << t.y << "," << t.z;
            if (named) {
                EXPECT_LT(dist(w, expectOurs), 1e-12) << tool.preset << " landmark";
                // and libibl's own latlong map agrees with the formula used here
                dvec3 lib;
                ASSERT_TRUE(LayoutMap(Layout::latlong, 64, 32).toDirection(uv.x, uv.y, lib));
                EXPECT_LT(dist(lib, d), 1e-12);
            }
        };
        ASSERT_GE(tool.landmarks.size(), 2u);
        for (auto& [t, ours] : tool.landmarks) check(t, ours, true);
        for (int k = 0; k < 200; ++k) check({nd(rng), nd(rng), nd(rng)}, {}, false);
    }
}

TEST(Orient, CubePresetsMatchToolFaceTables) {
    const int n = 4;
    for (const ToolCube& tool : cubeTools()) {
        const Convention c = preset(tool.preset);
        for (Layout layout : {Layout::vstrip, Layout::faces, Layout::hstrip, Layout::hcross, Layout::vcross}) {
            Image img = makeCube(layout, n, tool.slotDirOurs);
            Image before = img;
            applyCubeFaceOrder(img, layout, c);
            LayoutMap map(layout, img.width, img.height);
            for (int y = 0; y < img.height; ++y)
                for (int x = 0; x < img.width; ++x) {
                    const float* p = img.at(x, y);
                    dvec3 d;
                    if (!map.texelDirection(x, y, d)) {  // empty cross cell: untouched
                        EXPECT_EQ(p[0], before.at(x, y)[0]);
                        continue;
                    }
                    dvec3 stored(p[0], p[1], p[2]);
                    ASSERT_LT(dist(c.worldFromFile * d, stored), 1e-6)
                        << tool.preset << " " << layoutName(layout) << " texel " << x << "," << y;
                }
        }
    }
}

TEST(Orient, CubeLandmarks) {
    // gl-cube / dx-cube: the file's +X face ("px", the right-hand view of a
    // left-handed viewer facing +Z) becomes our -X face (our right, R = -X), unturned;
    // +Z ("pz", the front) stays our +Z; the +Y face is turned by 180 degrees.
    for (const char* n : {"gl-cube", "dx-cube"}) {
        const Convention c = preset(n);
        EXPECT_EQ(c.faceInSlot[0], 1);
        EXPECT_EQ(c.faceInSlot[4], 4);
        EXPECT_EQ(c.faceOrientInSlot[2], FaceOrient::rotate180);
        EXPECT_EQ(c.worldFromFile, dmat3(1.0));
    }
    // GL's +X face centre is sampled at g = +X; in gl-cube that is our -X, and our
    // -X face centre is cubeFaceToDirection(1, 0, 0).
    EXPECT_LT(dist(leftYUpToOurs(glFaceDir(0, 0, 0)), cubeFaceToDirection(1, 0, 0)), 1e-15);
    // GL +X face, top-left texel corner (a, b) = (-1, -1): g = (1, 1, 1) -> ours (-1, 1, 1),
    // our -X face at (a, b) = (-1, -1): -X + (-1)(-Z) + (-1)(-Y) = (-1, 1, 1) as well.
    EXPECT_LT(dist(leftYUpToOurs(glFaceDir(0, -1, -1)), cubeFaceToDirection(1, -1, -1) * std::sqrt(3.0)), 1e-12);
    // Unreal: the D3D +Z face is UE up (+Z) = our +Y.
    EXPECT_LT(dist(unrealToOurs(glFaceDir(4, 0, 0)), {0, 1, 0}), 1e-15);
}

TEST(Orient, ApplyCubeFaceOrderMovesDistinctFaces) {
    // vstrip, N = 2: channel 0 = slot index, channel 1 = texel index in the slot.
    const int n = 2;
    Image img(n, 6 * n, 3, 0.0f);
    for (int k = 0; k < 6; ++k)
        for (int j = 0; j < n; ++j)
            for (int i = 0; i < n; ++i) {
                float* p = img.at(i, k * n + j);
                p[0] = float(k), p[1] = float(j * n + i), p[2] = 0.5f;
            }
    const Image orig = img;

    applyCubeFaceOrder(img, Layout::vstrip, preset("openexr"));
    EXPECT_EQ(img.pixels, orig.pixels);  // identity order: untouched
    applyCubeFaceOrder(img, Layout::latlong, preset("gl-cube"));
    EXPECT_EQ(img.pixels, orig.pixels);  // not a cube layout: untouched

    applyCubeFaceOrder(img, Layout::vstrip, preset("gl-cube"));
    auto at = [&](int face, int i, int j) { return img.at(i, face * n + j); };
    // our +X <- slot 1 (GL -X) unturned; our -X <- slot 0 (GL +X)
    EXPECT_EQ(at(0, 0, 0)[0], 1.0f);
    EXPECT_EQ(at(0, 1, 0)[1], 1.0f);
    EXPECT_EQ(at(1, 0, 0)[0], 0.0f);
    // our +Y <- slot 2 turned 180: our texel (0,0) is slot texel (1,1) = index 3
    EXPECT_EQ(at(2, 0, 0)[0], 2.0f);
    EXPECT_EQ(at(2, 0, 0)[1], 3.0f);
    EXPECT_EQ(at(3, 1, 1)[1], 0.0f);
    EXPECT_EQ(at(4, 1, 0)[0], 4.0f);
    EXPECT_EQ(at(4, 1, 0)[1], 1.0f);
    EXPECT_EQ(at(5, 0, 1)[1], 2.0f);

    // unity: our +X <- slot 4 (Unity +Z); our +Y <- slot 2 turned 90 ccw:
    // slot (a, b) lands at (b, -a): slot texel (i, j) -> our (j, n-1-i); our (0,0) <- slot (1,0) = index 1
    img = orig;
    applyCubeFaceOrder(img, Layout::vstrip, preset("unity"));
    EXPECT_EQ(at(0, 0, 0)[0], 4.0f);
    EXPECT_EQ(at(2, 0, 0)[0], 2.0f);
    EXPECT_EQ(at(2, 0, 0)[1], 1.0f);
    EXPECT_EQ(at(2, 0, 1)[1], 0.0f);
    EXPECT_EQ(at(3, 1, 1)[2], 0.5f);  // the other channels travel along
}

TEST(Orient, OrientFacePointTable) {
    const dvec2 p(0.25, -0.75);
    EXPECT_EQ(orientFacePoint(FaceOrient::identity, p), dvec2(0.25, -0.75));
    EXPECT_EQ(orientFacePoint(FaceOrient::rotate90cw, p), dvec2(0.75, 0.25));
    EXPECT_EQ(orientFacePoint(FaceOrient::rotate180, p), dvec2(-0.25, 0.75));
    EXPECT_EQ(orientFacePoint(FaceOrient::rotate90ccw, p), dvec2(-0.75, -0.25));
    EXPECT_EQ(orientFacePoint(FaceOrient::flipH, p), dvec2(-0.25, -0.75));
    EXPECT_EQ(orientFacePoint(FaceOrient::flipV, p), dvec2(0.25, 0.75));
    EXPECT_EQ(orientFacePoint(FaceOrient::transpose, p), dvec2(-0.75, 0.25));
    EXPECT_EQ(orientFacePoint(FaceOrient::antitranspose, p), dvec2(0.75, -0.25));
    // clockwise as displayed (b down): the top-left corner goes to the top-right
    EXPECT_EQ(orientFacePoint(FaceOrient::rotate90cw, {-1, -1}), dvec2(1, -1));
}

// ---------------------------------------------------------------------------
// Output conventions (toConvention, `--to-convention`): a file written for a
// tool, read with that tool's own formula, shows our environment. The probe
// stores at each texel its own direction (from CONVENTIONS.md's formulas,
// written here); in the written file, the texel the tool's formula picks
// for a tool direction t must hold toOurs(t).
namespace {

// CONVENTIONS.md "cube": axis, right, down of our faces.
dvec3 oursCubeFace(int f, double a, double b) {
    static const dvec3 axis[6] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
    static const dvec3 right[6] = {{0, 0, 1}, {0, 0, -1}, {1, 0, 0}, {1, 0, 0}, {-1, 0, 0}, {1, 0, 0}};
    static const dvec3 down[6] = {{0, -1, 0}, {0, -1, 0}, {0, 0, -1}, {0, 0, 1}, {0, -1, 0}, {0, -1, 0}};
    return axis[f] + a * right[f] + b * down[f];
}

Image written(const Image& probe, Layout layout, const Convention& c) {
    bool exact = false;
    Result<Image> r = toConvention(probe, layout, c, {}, &exact);
    EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.error().message);
    EXPECT_TRUE(exact) << c.name;
    return r.ok() ? std::move(r).value() : Image();
}

double angle(const dvec3& a, const dvec3& b) {
    return std::acos(std::clamp(glm::dot(glm::normalize(a), glm::normalize(b)), -1.0, 1.0));
}

}  // namespace

TEST(Orient, ToConventionLatlongFromEachToolsFormula) {
    const int W = 64, H = 32;
    Image probe(W, H, 3);
    for (int j = 0; j < H; ++j)
        for (int i = 0; i < W; ++i) {
            const dvec3 w = oursLatlong((i + 0.5) / W, (j + 0.5) / H);
            for (int k = 0; k < 3; ++k) probe.at(i, j)[k] = float(w[k]);
        }
    // The texel containing the tool's (u, v) is a copy of one of ours, whose
    // centre is within half a texel of (u, v) in u and in v: at most
    // hypot(pi/W, pi/(2H)) = 0.71 pi/H away; pi/H allows for that and float storage.
    const double tol = kPi / H;
    std::mt19937 rng(5);
    std::normal_distribution<double> nd;
    for (const ToolLatlong& tool : tools()) {
        const Image file = written(probe, Layout::latlong, preset(tool.preset));
        ASSERT_EQ(file.width, W);
        auto check = [&](const dvec3& toolDir, const char* what) {
            const dvec3 t = glm::normalize(toolDir);
            const dvec2 uv = tool.uvOf(t);
            const int i = ((int(std::floor(uv.x * W)) % W) + W) % W, j = std::clamp(int(std::floor(uv.y * H)), 0, H - 1);
            const float* p = file.at(i, j);
            EXPECT_LT(angle({p[0], p[1], p[2]}, tool.toOurs(t)), tol)
                << tool.preset << " " << what << " t=" << t.x << "," << t.y << "," << t.z;
        };
        for (auto& [t, ours] : tool.landmarks) {
            EXPECT_LT(dist(tool.toOurs(glm::normalize(t)), ours), 1e-12) << tool.preset;
            check(t, "landmark");
        }
        for (int k = 0; k < 300; ++k) check({nd(rng), nd(rng), nd(rng)}, "random");
    }
}

TEST(Orient, ToConventionCubeFromToolFaceTables) {
    const int n = 4;
    for (const ToolCube& tool : cubeTools()) {
        const Convention c = preset(tool.preset);
        for (Layout layout : {Layout::vstrip, Layout::faces, Layout::hstrip, Layout::hcross, Layout::vcross}) {
            const Image probe = makeCube(layout, n, oursCubeFace);  // slot k = our face k here
            const Image file = written(probe, layout, c);
            const CubeGrid& g = cubeGrid(layout);
            ASSERT_EQ(file.width, g.cols * n);
            // slot k, texel (i, j) in table orientation: the tool shows slotDirOurs there
            for (int k = 0; k < 6; ++k)
                for (int j = 0; j < n; ++j)
                    for (int i = 0; i < n; ++i) {
                        const double a = 2 * (i + 0.5) / n - 1, b = 2 * (j + 0.5) / n - 1;
                        const int ci = g.cells[k].rotated180 ? n - 1 - i : i, cj = g.cells[k].rotated180 ? n - 1 - j : j;
                        const float* p = file.at(g.cells[k].col * n + ci, g.cells[k].row * n + cj);
                        ASSERT_LT(dist(dvec3(p[0], p[1], p[2]), glm::normalize(tool.slotDirOurs(k, a, b))), 1e-6)
                            << tool.preset << " " << layoutName(layout) << " slot " << k << " texel " << i << "," << j;
                    }
        }
    }
}

// The landmarks docs/conventions.md names, in written files: three.js's px
// image centre shows our -X (its CubeTexture reads world r at GL (-r.x, r.y,
// r.z)); GL's px is the right-hand view, our -X; Unity's +Z slot (front) is
// our +Z; Unreal's +Z slot (up) is our +Y; a glTF / Blender panorama's centre
// is our +X, a Unity one's our -X, an Unreal one's our -Z.
TEST(Orient, ToConventionDocumentedLandmarks) {
    const int n = 3;  // odd: a texel at each face centre
    const Image cube = makeCube(Layout::vstrip, n, oursCubeFace);
    auto slotCentre = [&](const char* name, int slot) {
        const Image f = written(cube, Layout::vstrip, preset(name));
        const float* p = f.at(1, slot * n + 1);
        return dvec3(p[0], p[1], p[2]);
    };
    EXPECT_LT(dist(slotCentre("gltf", 0), {-1, 0, 0}), 1e-6);
    EXPECT_LT(dist(slotCentre("gl-cube", 0), {-1, 0, 0}), 1e-6);
    EXPECT_LT(dist(slotCentre("dx-cube", 4), {0, 0, 1}), 1e-6);
    EXPECT_LT(dist(slotCentre("unity", 4), {0, 0, 1}), 1e-6);
    EXPECT_LT(dist(slotCentre("unreal", 4), {0, 1, 0}), 1e-6);
    EXPECT_LT(dist(slotCentre("openexr", 0), {1, 0, 0}), 1e-6);

    const int W = 8, H = 4;  // the centre is the corner of texels (3..4, 1..2): average their directions
    Image ll(W, H, 3);
    for (int j = 0; j < H; ++j)
        for (int i = 0; i < W; ++i) {
            const dvec3 w = oursLatlong((i + 0.5) / W, (j + 0.5) / H);
            for (int k = 0; k < 3; ++k) ll.at(i, j)[k] = float(w[k]);
        }
    auto centre = [&](const char* name) {
        const Image f = written(ll, Layout::latlong, preset(name));
        dvec3 s(0);
        for (int j : {1, 2})
            for (int i : {3, 4}) s += dvec3(f.at(i, j)[0], f.at(i, j)[1], f.at(i, j)[2]);
        return glm::normalize(s);
    };
    EXPECT_LT(dist(centre("gltf"), {1, 0, 0}), 1e-6);
    EXPECT_LT(dist(centre("blender"), {1, 0, 0}), 1e-6);
    EXPECT_LT(dist(centre("unity"), {-1, 0, 0}), 1e-6);
    EXPECT_LT(dist(centre("unreal"), {0, 0, -1}), 1e-6);
    EXPECT_LT(dist(centre("pbrt-v3"), {-1, 0, 0}), 1e-6);
    EXPECT_LT(dist(centre("openexr"), {0, 0, 1}), 1e-6);
}

// rotationBetween: a rotation (orthonormal, det 1) taking a to b, about
// cross(a, b) (the axis is fixed), by the angle between them (the smallest:
// trace = 1 + 2 cos(angle)); opposite and equal directions included.
TEST(Orient, RotationBetweenIsTheSmallestRotation) {
    std::mt19937 rng(9);
    std::normal_distribution<double> nd;
    std::vector<std::pair<dvec3, dvec3>> cases = {{{1, 0, 0}, {0, 1, 0}}, {{0, 0, 1}, {0, 0, 1}},
                                                  {{0, 0, 1}, {0, 0, -1}}, {{1, 2, 3}, {-1, -2, -3}},
                                                  {{1, 0, 0}, {-1, 1e-9, 0}}};
    for (int k = 0; k < 100; ++k) cases.push_back({{nd(rng), nd(rng), nd(rng)}, {nd(rng), nd(rng), nd(rng)}});
    for (auto [a, b] : cases) {
        const dmat3 r = rotationBetween(a, b);
        const dvec3 na = glm::normalize(a), nb = glm::normalize(b);
        EXPECT_LT(dist(r * na, nb), 1e-12);
        EXPECT_LT(maxAbsDiff(glm::transpose(r) * r, dmat3(1.0)), 1e-12);
        EXPECT_NEAR(det(r), 1.0, 1e-12);
        const double angle = std::acos(std::clamp(glm::dot(na, nb), -1.0, 1.0));
        EXPECT_NEAR(r[0][0] + r[1][1] + r[2][2], 1 + 2 * std::cos(angle), 1e-9);
        const dvec3 axis = glm::cross(na, nb);
        if (glm::length(axis) > 1e-6) {
            EXPECT_LT(dist(r * axis, axis), 1e-12);
        }
    }
    EXPECT_EQ(rotationBetween({0, 1, 0}, {0, 2, 0}), dmat3(1.0));
}

TEST(Orient, ParseDirection) {
    auto ok = [](const char* text, dvec3 want) {
        auto r = parseDirection(text);
        ASSERT_TRUE(r.ok()) << text << ": " << r.error().message;
        EXPECT_LT(dist(r.value(), want), 1e-12) << text;
    };
    ok("0,1,0", {0, 1, 0});
    ok("0, 3, 4", {0, 0.6, 0.8});
    ok("1e300,1e300,0", {std::sqrt(0.5), std::sqrt(0.5), 0});
    // azimuth, elevation as `ibl info` prints them: 0 at +Z, 90 at +X; elevation 90 at +Y
    ok("0,0", {0, 0, 1});
    ok("90,0", {1, 0, 0});
    ok("-90,0", {-1, 0, 0});
    ok("+45,90", {0, 1, 0});
    ok("180,-30", {0, -0.5, -std::sqrt(0.75)});
    for (const char* bad : {"", "1", "1,2,3,4", "0,0,0", "a,b", "1,,2", "nan,0", "inf,0,0"}) {
        auto r = parseDirection(bad);
        EXPECT_FALSE(r.ok()) << bad;
        if (!r.ok()) {
            EXPECT_NE(r.error().message.find("expected x,y,z or azimuth,elevation"), std::string::npos);
        }
    }
}

// The GL front end and the GPU containers (KTX, KTX 2, DDS) upload our face
// cubeFaceOfGlSlot(s) into GL slot s and sample our w at (x, y, -z); a
// gl-cube file is sampled at (-x, y, z). The two differ by the half turn
// about +Y taking (x, y, z) to (-x, y, -z): a probe turned by yaw 180 and
// written for gl-cube has, slot for slot, the faces the GL upload uses, bit
// for bit. So the GL front end's tests (GL sampling against the CPU) cover
// what a GL renderer shows of a gl-cube file.
TEST(Orient, GlCubeFileIsTheGlUploadAfterAHalfTurn) {
    const int n = 5;
    Image probe(n, 6 * n, 3);
    std::mt19937 rng(3);
    std::uniform_real_distribution<float> u(0.0f, 10.0f);
    for (float& v : probe.pixels) v = u(rng);
    ConvertOptions yaw180;
    yaw180.worldFromFile = rotationYawPitchRollDeg(180, 0, 0);
    Result<Image> turned = convert(probe, Layout::vstrip, Layout::vstrip, n, yaw180);
    ASSERT_TRUE(turned.ok());
    const Image file = written(*turned, Layout::vstrip, preset("gl-cube"));
    for (int s = 0; s < 6; ++s) {
        const int f = cubeFaceOfGlSlot(s);
        for (int j = 0; j < n; ++j)
            for (int i = 0; i < n; ++i)
                for (int c = 0; c < 3; ++c)
                    ASSERT_EQ(file.at(i, s * n + j)[c], probe.at(i, f * n + j)[c])
                        << "GL slot " << s << " (our face " << f << ") texel " << i << "," << j;
    }
}
