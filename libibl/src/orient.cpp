// Orientation: rotations, mirrors, convention presets and cube face orders.
// The facts behind every preset (each tool's formula, its source, its world
// axes) are in docs/conventions.md; tests/test_orient.cpp checks each preset
// against the tool's own formula.
#include "ibl/orient.h"

#include <algorithm>
#include <cassert>
#include <charconv>
#include <cmath>
#include <cstring>
#include <initializer_list>
#include <string>
#include <system_error>

#include <glm/geometric.hpp>
#include <glm/matrix.hpp>

#include "maps.h"

namespace ibl {
namespace {

using detail::kPi;

// GLM is column-major (m[col][row]); presets are written as rows.
dmat3 fromRows(double r00, double r01, double r02, double r10, double r11, double r12, double r20,
               double r21, double r22) {
    dmat3 m(1.0);
    m[0][0] = r00, m[1][0] = r01, m[2][0] = r02;
    m[0][1] = r10, m[1][1] = r11, m[2][1] = r12;
    m[0][2] = r20, m[1][2] = r21, m[2][2] = r22;
    return m;
}

// sin and cos of an angle in degrees, exact at multiples of 90 degrees so that
// quarter turns are exact signed permutations and 360 is exactly identity.
void sinCosDeg(double deg, double& s, double& c) {
    double r = std::fmod(deg, 360.0);
    if (r < 0) r += 360.0;
    if (r == 0.0) {
        s = 0.0, c = 1.0;
    } else if (r == 90.0) {
        s = 1.0, c = 0.0;
    } else if (r == 180.0) {
        s = 0.0, c = -1.0;
    } else if (r == 270.0) {
        s = -1.0, c = 0.0;
    } else {
        double rad = r * (kPi / 180.0);
        s = std::sin(rad);
        c = std::cos(rad);
    }
}

std::string_view trim(std::string_view s) {
    while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
    while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
    return s;
}

using FO = FaceOrient;
constexpr std::array<FO, 6> kNoTurn{};

std::vector<Convention> makeConventions() {
    const dmat3 I(1.0);
    const dmat3 ry90 = fromRows(0, 0, 1, 0, 1, 0, -1, 0, 0);    // Ry(+90): +Z -> +X
    const dmat3 ryM90 = fromRows(0, 0, -1, 0, 1, 0, 1, 0, 0);   // Ry(-90): +Z -> -X
    const dmat3 ry180 = fromRows(-1, 0, 0, 0, 1, 0, 0, 0, -1);  // Ry(180): +Z -> -Z
    // The GL / Direct3D (RenderMan) face table in a left-handed world
    // (x right, y up, z forward), taken physically into ours by x -> -x:
    // slot +X is our -X (both the viewer's right), +/-Y turn by 180 degrees.
    const std::array<int, 6> glOrder{1, 0, 2, 3, 4, 5};
    const std::array<FO, 6> glTurn{FO::identity,  FO::identity, FO::rotate180,
                                   FO::rotate180, FO::identity, FO::identity};
    std::vector<Convention> v;
    v.push_back({"openexr", "OpenEXR envmap / OIIO updirection=y: right-handed, +Y up, latlong centre +Z; ours", I,
                 {0, 1, 2, 3, 4, 5}, kNoTurn, false});
    v.push_back({"mitsuba",
                 "Mitsuba 3 envmap (to_world identity): right-handed +Y up, u=0.5 at +Z, u=0.25 at +X; identity", I,
                 {0, 1, 2, 3, 4, 5}, kNoTurn, false});
    v.push_back({"oiio-zup",
                 "OpenImageIO updirection=z latlong, s=atan2(y,x)/2pi+0.5, in a right-handed Z-up world "
                 "(x,y,z)->(x,z,-y); a mirror",
                 fromRows(0, 0, 1, 0, 1, 0, 1, 0, 0), {0, 1, 2, 3, 4, 5}, kNoTurn, false});
    v.push_back({"blender",
                 "Blender world equirect, u=-atan2(y,x)/2pi+0.5, right-handed Z-up, glTF-exporter axes "
                 "(x,y,z)->(x,z,-y); centre +X",
                 ry90, {0, 1, 2, 3, 4, 5}, kNoTurn, false});
    v.push_back({"gltf",
                 "glTF/three.js: equirectUv u=atan(z,x)/2pi+0.5 (centre +X); CubeTexture = GL table sampled at "
                 "(-x,y,z); right-handed +Y up",
                 ry90, {5, 4, 2, 3, 1, 0},
                 {FO::identity, FO::identity, FO::rotate90cw, FO::rotate90ccw, FO::identity, FO::identity}, false});
    // three.js is where the gltf preset's formulas come from: the same preset under its own name
    assert(v.back().name == "gltf");
    v.push_back(v.back());
    v.back().name = "three";
    v.back().description = "three.js (WebGLRenderer): equirectUv (centre +X) and CubeTexture sampled at (-x,y,z); "
                           "the same as gltf";
    v.push_back({"pbrt-v3",
                 "pbrt-v3 infinite light, u=phi/2pi (atan2(y,x)), v=theta/pi, Z-up scene with Blender's axes "
                 "(x,y,z)->(x,z,-y); a mirror",
                 fromRows(0, 0, -1, 0, 1, 0, -1, 0, 0), {0, 1, 2, 3, 4, 5}, kNoTurn, false});
    v.push_back({"unity",
                 "Unity Skybox/Panoramic u=0.5-atan2(z,x)/2pi (centre +X) and D3D cube table; left-handed +Y up, "
                 "x -> -x",
                 ryM90, {4, 5, 2, 3, 0, 1},
                 {FO::identity, FO::identity, FO::rotate90ccw, FO::rotate90cw, FO::identity, FO::identity}, false});
    v.push_back({"unreal",
                 "Unreal long-lat import u=(1+atan2(x,-z)/pi)/2 in (X,Z,Y), D3D cube table; left-handed Z-up, "
                 "(X,Y,Z)->(X,Z,Y); centre -Y",
                 ry180, {1, 0, 5, 4, 2, 3},
                 {FO::rotate90cw, FO::rotate90ccw, FO::rotate180, FO::identity, FO::rotate180, FO::identity},
                 false});
    v.push_back({"gl-cube",
                 "raw OpenGL cube faces (RenderMan table, left-handed x right y up z forward), x -> -x: "
                 "swap +/-X, turn +/-Y 180",
                 I, glOrder, glTurn, true});
    v.push_back({"dx-cube",
                 "raw Direct3D cube faces (same table as GL, left-handed x right y up z forward), x -> -x: "
                 "swap +/-X, turn +/-Y 180",
                 I, glOrder, glTurn, true});
    return v;
}

bool isPermutation(const std::array<int, 6>& p) {
    bool seen[6] = {};
    for (int f : p) {
        if (f < 0 || f >= 6 || seen[f]) return false;
        seen[f] = true;
    }
    return true;
}

struct Turn {
    bool swap, negA, negB;
};
Turn turnOf(FaceOrient o) {
    switch (o) {
        case FO::identity: return {false, false, false};
        case FO::rotate90cw: return {true, true, false};
        case FO::rotate180: return {false, true, true};
        case FO::rotate90ccw: return {true, false, true};
        case FO::flipH: return {false, true, false};
        case FO::flipV: return {false, false, true};
        case FO::transpose: return {true, false, false};
        case FO::antitranspose: return {true, true, true};
    }
    return {false, false, false};
}

}  // namespace

dvec2 orientFacePoint(FaceOrient o, dvec2 ab) {
    Turn t = turnOf(o);
    double p = t.swap ? ab.y : ab.x, q = t.swap ? ab.x : ab.y;
    return {t.negA ? -p : p, t.negB ? -q : q};
}

dmat3 rotationYawPitchRollDeg(double yawDeg, double pitchDeg, double rollDeg) {
    double sy, cy, sp, cp, sr, cr;
    sinCosDeg(yawDeg, sy, cy);
    sinCosDeg(pitchDeg, sp, cp);
    sinCosDeg(rollDeg, sr, cr);
    dmat3 ry = fromRows(cy, 0, sy, 0, 1, 0, -sy, 0, cy);
    dmat3 rx = fromRows(1, 0, 0, 0, cp, -sp, 0, sp, cp);
    dmat3 rz = fromRows(cr, -sr, 0, sr, cr, 0, 0, 0, 1);
    return ry * rx * rz;
}

Result<dmat3> mirrorMatrix(std::string_view axis) {
    std::string_view a = trim(axis);
    dmat3 m(1.0);
    if (a == "x" || a == "X") {
        m[0][0] = -1.0;
    } else if (a == "y" || a == "Y") {
        m[1][1] = -1.0;
    } else if (a == "z" || a == "Z") {
        m[2][2] = -1.0;
    } else {
        return makeError("mirror axis \"" + std::string(axis) + "\": expected x, y or z");
    }
    return m;
}

namespace {
// Comma-separated finite numbers, as many as `counts` allows; the error says
// what is wrong ("found 2 values", "value 3 \"x\" is not a number").
Result<std::vector<double>> parseNumbers(std::string_view text, std::initializer_list<int> counts) {
    std::vector<double> v;
    std::string_view rest = text;
    for (;;) {
        const size_t comma = rest.find(',');
        std::string_view item = trim(rest.substr(0, comma));
        const std::string k = std::to_string(v.size() + 1);
        if (item.empty()) return makeError("value " + k + " is empty");
        if (item.front() == '+') item.remove_prefix(1);  // from_chars rejects a leading '+'
        const char* end = item.data() + item.size();
        double x = 0;
        auto [ptr, ec] = std::from_chars(item.data(), end, x);
        if (ec != std::errc() || ptr != end) return makeError("value " + k + " \"" + std::string(item) + "\" is not a number");
        if (!std::isfinite(x)) return makeError("value " + k + " is not finite");
        v.push_back(x);
        if (comma == std::string_view::npos) break;
        rest = rest.substr(comma + 1);
    }
    for (int n : counts)
        if (static_cast<int>(v.size()) == n) return v;
    return makeError("found " + std::to_string(v.size()) + " value" + (v.size() == 1 ? "" : "s"));
}
}  // namespace

Result<dmat3> parseRotation(std::string_view text) {
    auto v = parseNumbers(text, {3});
    if (!v)
        return makeError("rotation \"" + std::string(text) + "\": " + v.error().message +
                         " (expected yaw,pitch,roll: three finite numbers in degrees)");
    return rotationYawPitchRollDeg((*v)[0], (*v)[1], (*v)[2]);
}

Result<dvec3> parseDirection(std::string_view text) {
    auto fail = [&](const std::string& why) {
        return makeError("direction \"" + std::string(text) + "\": " + why +
                         " (expected x,y,z or azimuth,elevation in degrees)");
    };
    auto v = parseNumbers(text, {2, 3});
    if (!v) return fail(v.error().message);
    if (v->size() == 2) {
        double sa, ca, se, ce;
        sinCosDeg((*v)[0], sa, ca);
        sinCosDeg((*v)[1], se, ce);
        return dvec3(sa * ce, se, ca * ce);
    }
    dvec3 d((*v)[0], (*v)[1], (*v)[2]);
    const double m = std::max({std::fabs(d.x), std::fabs(d.y), std::fabs(d.z)});
    if (m == 0) return fail("a zero vector has no direction");
    d /= m;  // no overflow in the length
    return d / glm::length(d);
}

dmat3 rotationBetween(const dvec3& from, const dvec3& to) {
    const dvec3 a = glm::normalize(from), b = glm::normalize(to);
    const dvec3 v = glm::cross(a, b);
    const double s = glm::length(v), c = glm::dot(a, b);
    if (s < 1e-15 && c > 0) return dmat3(1.0);
    dvec3 k;
    if (s < 1e-15) {  // opposite: any perpendicular axis
        const dvec3 e = std::fabs(a.x) <= std::fabs(a.y) && std::fabs(a.x) <= std::fabs(a.z) ? dvec3(1, 0, 0)
                        : std::fabs(a.y) <= std::fabs(a.z)                                 ? dvec3(0, 1, 0)
                                                                                           : dvec3(0, 0, 1);
        k = glm::normalize(glm::cross(a, e));
    } else {
        k = v / s;
    }
    // Rodrigues: R = I + sin t K + (1 - cos t) K^2, K the cross-product matrix of k
    const double t = std::atan2(s, c), st = std::sin(t), ct = std::cos(t);
    const dmat3 K = fromRows(0, -k.z, k.y, k.z, 0, -k.x, -k.y, k.x, 0);
    return dmat3(1.0) + st * K + (1 - ct) * (K * K);
}

const std::vector<Convention>& conventions() {
    static const std::vector<Convention> kConventions = makeConventions();
    return kConventions;
}

Result<Convention> findConvention(std::string_view name) {
    std::string_view n = trim(name);
    for (const Convention& c : conventions())
        if (c.name == n) return c;
    std::string list;
    for (const Convention& c : conventions()) list += (list.empty() ? "" : ", ") + c.name;
    return makeError("unknown convention \"" + std::string(name) + "\" (known: " + list + ")");
}

namespace {
bool hasIdentityFaceOrder(const Convention& c) {
    for (int k = 0; k < 6; ++k)
        if (c.faceInSlot[k] != k || c.faceOrientInSlot[k] != FaceOrient::identity) return false;
    return true;
}
}  // namespace

dmat3 fileFromWorld(const Convention& c) { return glm::transpose(c.worldFromFile); }

bool isIdentityConvention(const Convention& c) {
    return c.worldFromFile == dmat3(1.0) && hasIdentityFaceOrder(c);
}

void applyCubeFaceOrder(Image& img, Layout layout, const Convention& c, FaceOrder order) {
    if (!isCubeLayout(layout)) return;
    if (hasIdentityFaceOrder(c)) return;
    assert(isPermutation(c.faceInSlot));
    if (!isPermutation(c.faceInSlot)) return;
    if (!checkLayoutSize(layout, img.width, img.height).ok()) return;

    const CubeGrid& g = cubeGrid(layout);
    const int n = cubeFaceSize(layout, img.width, img.height);
    const int ch = img.channels;
    // Texel (i, j) of face/slot k in table orientation -> pointer into a cube image.
    auto texel = [&](Image& im, int k, int i, int j) {
        const CubeCell& cell = g.cells[k];
        if (cell.rotated180) i = n - 1 - i, j = n - 1 - j;
        return im.at(cell.col * n + i, cell.row * n + j);
    };
    Image src = img;  // read from the copy, written in place
    for (int k = 0; k < 6; ++k) {
        const int f = c.faceInSlot[k];
        const Turn t = turnOf(c.faceOrientInSlot[k]);
        for (int j = 0; j < n; ++j) {
            for (int i = 0; i < n; ++i) {
                // a <-> i and -a <-> n-1-i (texel centres are symmetric about 0)
                int p = t.swap ? j : i, q = t.swap ? i : j;
                int di = t.negA ? n - 1 - p : p, dj = t.negB ? n - 1 - q : q;
                if (order == FaceOrder::fileToOurs)
                    std::memcpy(texel(img, f, di, dj), texel(src, k, i, j), sizeof(float) * ch);
                else
                    std::memcpy(texel(img, k, i, j), texel(src, f, di, dj), sizeof(float) * ch);
            }
        }
    }
}

}  // namespace ibl
