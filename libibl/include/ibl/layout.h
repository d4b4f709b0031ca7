// Layouts: the maps between image coordinates and directions, exactly as
// CONVENTIONS.md defines them, with their inverses and exact texel solid
// angles.
//
// Every layout is three pure functions of normalised image coordinates
// (u, v) in [0, 1]^2 (u to the right, v down, over the whole image):
//   toDirection(u, v) -> unit w        (false where the image holds no data)
//   toUv(w)           -> (u, v)        (the inverse; total on the sphere)
//   jacobian(u, v)    -> dOmega / (du dv), steradians per unit (u, v) area
// plus texelSolidAngle(i, j), the exact solid angle of texel (i, j) in
// steradians (0 for texels with no data), which sums to 4*pi over an image.
#pragma once
#include <array>
#include <numbers>
#include <optional>
#include <string>
#include <string_view>

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>
#include <glm/geometric.hpp>

#include "ibl/enum_names.h"
#include "ibl/error.h"

namespace ibl {

using dvec2 = glm::dvec2;
using dvec3 = glm::dvec3;

enum class Layout : int {
    latlong = 0,
    faces,      // six files; in memory held exactly as vstrip
    vstrip,     // N x 6N, faces top to bottom in face order (OpenEXR envmap=cube)
    hstrip,     // 6N x N
    hcross,     // 4N x 3N
    vcross,     // 3N x 4N
    sphere,     // mirror ball, square
    angular,    // Debevec angular map, square
    octahedral, // equal-area octahedral (Clarberg), square
    paraboloid, // dual paraboloid, 2N x N
};

// Which map of CONVENTIONS.md a layout's image holds.
enum class LayoutFamily { latlong, cube, disc, octahedral };

// What is known of a layout, one row per layout in enum order (kLayouts):
// the enum's list, names, parsing, image shapes and resolutions derive from
// these rows. A new layout is a row here plus a case in every switch over
// Layout (-Werror=switch names them).
struct LayoutInfo {
    Layout layout;
    const char* name;
    std::array<const char*, 3> aliases;  // other names parseLayout accepts (nullptr: none)
    LayoutFamily family;
    // Image width : height; for cube layouts the grid of faces, columns : rows.
    // The size parameter n is the face edge of a cube layout, else the width.
    int aspectWidth, aspectHeight;
    bool emptyTexels;  // texels that hold no data (cross empty cells, outside discs)
    // Angular resolution in radians per texel, times n: near the map's
    // centre (latlong: along the equator; octahedral, equal-area: the square
    // root of a texel's solid angle).
    double resolution;
};

inline constexpr LayoutInfo kLayouts[] = {
    {Layout::latlong, "latlong", {"equirect", "equirectangular", "latlon"}, LayoutFamily::latlong, 2, 1, false,
     2.0 * std::numbers::pi},
    {Layout::faces, "faces", {}, LayoutFamily::cube, 1, 6, false, std::numbers::pi / 2},
    {Layout::vstrip, "vstrip", {"cube"}, LayoutFamily::cube, 1, 6, false, std::numbers::pi / 2},
    {Layout::hstrip, "hstrip", {}, LayoutFamily::cube, 6, 1, false, std::numbers::pi / 2},
    {Layout::hcross, "hcross", {}, LayoutFamily::cube, 4, 3, true, std::numbers::pi / 2},
    {Layout::vcross, "vcross", {}, LayoutFamily::cube, 3, 4, true, std::numbers::pi / 2},
    {Layout::sphere, "sphere", {"mirrorball", "chrome-ball"}, LayoutFamily::disc, 1, 1, true, 4.0},
    {Layout::angular, "angular", {}, LayoutFamily::disc, 1, 1, true, 2.0 * std::numbers::pi},
    // 0x1.c5bf891b4ef6ap+1 is std::sqrt(4.0 * pi) as a double (std::sqrt is not constexpr)
    {Layout::octahedral, "octahedral", {"octa", "octahedron"}, LayoutFamily::octahedral, 1, 1, false,
     0x1.c5bf891b4ef6ap+1},
    {Layout::paraboloid, "paraboloid", {}, LayoutFamily::disc, 2, 1, true, 8.0},
};
inline constexpr int kLayoutCount = static_cast<int>(std::size(kLayouts));

constexpr const LayoutInfo& layoutInfo(Layout layout) { return kLayouts[static_cast<int>(layout)]; }

namespace detail {
constexpr bool layoutRowsInEnumOrder() {
    for (int k = 0; k < kLayoutCount; ++k)
        if (static_cast<int>(kLayouts[k].layout) != k) return false;
    return true;
}
constexpr std::size_t layoutNameCount() {
    std::size_t n = 0;
    for (const LayoutInfo& row : kLayouts) {
        ++n;
        for (const char* alias : row.aliases) n += alias ? 1 : 0;
    }
    return n;
}
}  // namespace detail
static_assert(detail::layoutRowsInEnumOrder(), "kLayouts: one row per layout, in enum order");

inline constexpr std::array<Layout, kLayoutCount> kAllLayouts = [] {
    std::array<Layout, kLayoutCount> all{};
    for (int k = 0; k < kLayoutCount; ++k) all[k] = kLayouts[k].layout;
    return all;
}();
// Every name parseLayout accepts: each layout's name, then its aliases (not listed).
inline constexpr auto kLayoutNames = [] {
    std::array<EnumName<Layout>, detail::layoutNameCount()> names{};
    std::size_t n = 0;
    for (const LayoutInfo& row : kLayouts) {
        names[n++] = {row.layout, row.name, true};
        for (const char* alias : row.aliases)
            if (alias) names[n++] = {row.layout, alias, false};
    }
    return names;
}();

const char* layoutName(Layout layout);
std::optional<Layout> parseLayout(std::string_view name);
std::string layoutNameList();  // "latlong, faces, ..." for messages
constexpr bool isCubeLayout(Layout layout) { return layoutInfo(layout).family == LayoutFamily::cube; }
// Layouts with texels that hold no data (cross empty cells, outside discs).
constexpr bool hasEmptyTexels(Layout layout) { return layoutInfo(layout).emptyTexels; }
// Layouts whose image is twice as wide as high and not a grid of faces
// (latlong, paraboloid): their width is even, their height width / 2.
constexpr bool hasHalfHeight(Layout layout) {
    const LayoutInfo& info = layoutInfo(layout);
    return info.family != LayoutFamily::cube && info.aspectWidth == 2 * info.aspectHeight;
}

// w / |w| without overflow or underflow in |w| (the components are scaled
// by the largest magnitude first: (1e300, 1e300, 0) and (1e-320, 0, 0)
// normalise); nullopt for a zero or non-finite vector.
std::optional<dvec3> normalizeDirection(const dvec3& w);

// Cube faces, in the order used everywhere: 0 +X, 1 -X, 2 +Y, 3 -Y, 4 +Z, 5 -Z.
inline constexpr int kCubeFaceCount = 6;
const char* cubeFaceName(int face);  // "px", "nx", "py", "ny", "pz", "nz"
// Unit direction of face-plane point (a, b) in [-1, 1]^2 (a right, b down).
dvec3 cubeFaceToDirection(int face, double a, double b);
// Face and face-plane coordinates of a direction (|a|, |b| <= 1).
int cubeDirectionToFace(const dvec3& w, double& a, double& b);
// The GL / Vulkan / D3D cube-map convention (KTX, KTX 2 and DDS files, the
// GL front end's textures): GL's face slot s (0..5: +X, -X, +Y, -Y, +Z, -Z
// of GL) holds our face cubeFaceOfGlSlot(s) as it is (rows top to bottom,
// unmirrored). Our +Z and -Z trade places, and GL samples our direction w
// at (w.x, w.y, -w.z): GL's cube maps are left-handed (RenderMan's table).
int cubeFaceOfGlSlot(int glSlot);

// Placement of a face inside a cube layout image: grid cell (col, row) and
// whether the cell shows the face rotated by 180 degrees (the crosses' +Y,
// -Y and vcross -Z cells).
struct CubeCell {
    int col = 0;
    int row = 0;
    bool rotated180 = false;
};
struct CubeGrid {
    int cols = 1;
    int rows = 6;
    std::array<CubeCell, kCubeFaceCount> cells{};
};
const CubeGrid& cubeGrid(Layout cubeLayout);

struct ImageSize {
    int width = 0;
    int height = 0;
};
// Image size of a layout for size parameter n: the cube face edge for cube
// layouts, the image width for every other layout (latlong height = n / 2,
// paraboloid height = n / 2). Rejects n <= 0, odd widths where the layout
// needs them even, and images over 2^31 texels.
Result<ImageSize> layoutImageSize(Layout layout, long long n);
// Checks that W x H can hold the layout. For cube layouts also gives the face size.
Status checkLayoutSize(Layout layout, int width, int height);
int cubeFaceSize(Layout cubeLayout, int width, int height);
// The size parameter n of an existing image of that layout (inverse of layoutImageSize).
long long layoutSizeParameter(Layout layout, int width, int height);

// The map of one layout at one image size.
class LayoutMap {
public:
    LayoutMap(Layout layout, int width, int height);

    Layout layout() const { return layout_; }
    int width() const { return width_; }
    int height() const { return height_; }

    bool toDirection(double u, double v, dvec3& w) const;
    dvec2 toUv(const dvec3& w) const;
    double jacobian(double u, double v) const;

    // Direction through the centre of texel (i, j); false for empty texels.
    bool texelDirection(int i, int j, dvec3& w) const;
    // Exact solid angle of the part of texel (i, j) that holds data, in sr.
    double texelSolidAngle(int i, int j) const;
    bool texelValid(int i, int j) const { return texelSolidAngle(i, j) > 0.0; }

private:
    Layout layout_;
    int width_, height_;
};

// Pixel-centre convention as a named helper: centre of texel i of n, in [0, 1].
inline double texelCentre(int i, int n) { return (i + 0.5) / n; }

}  // namespace ibl
