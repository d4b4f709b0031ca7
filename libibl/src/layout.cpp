// Layout names, sizes, cube grids and the public LayoutMap (CONVENTIONS.md).
#include <algorithm>
#include <climits>
#include <cmath>
#include <string>

#include "ibl/layout.h"
#include "maps.h"

namespace ibl {
using namespace detail;

namespace {
constexpr const char* kFaceNames[6] = {"px", "nx", "py", "ny", "pz", "nz"};
// Largest image libibl creates: 2^30 texels (12 GiB as float RGB).
constexpr long long kMaxTexels = 1LL << 30;

constexpr CubeGrid kVstrip{1, 6, {{{0, 0, false}, {0, 1, false}, {0, 2, false}, {0, 3, false}, {0, 4, false}, {0, 5, false}}}};
constexpr CubeGrid kHstrip{6, 1, {{{0, 0, false}, {1, 0, false}, {2, 0, false}, {3, 0, false}, {4, 0, false}, {5, 0, false}}}};
constexpr CubeGrid kHcross{4, 3, {{{0, 1, false}, {2, 1, false}, {1, 0, true}, {1, 2, true}, {1, 1, false}, {3, 1, false}}}};
constexpr CubeGrid kVcross{3, 4, {{{0, 1, false}, {2, 1, false}, {1, 0, true}, {1, 2, true}, {1, 1, false}, {1, 3, true}}}};

// The grid of a cube layout; vstrip's for the other layouts (they have none).
constexpr const CubeGrid& gridOf(Layout l) {
    switch (l) {
        case Layout::faces:
        case Layout::vstrip: return kVstrip;
        case Layout::hstrip: return kHstrip;
        case Layout::hcross: return kHcross;
        case Layout::vcross: return kVcross;
        case Layout::latlong:
        case Layout::sphere:
        case Layout::angular:
        case Layout::octahedral:
        case Layout::paraboloid: return kVstrip;
    }
    return kVstrip;
}

// The table's aspect of a cube layout is its grid; other layouts are 1:1 or 2:1.
constexpr bool aspectsMatchGrids() {
    for (const LayoutInfo& row : kLayouts) {
        const bool ok = row.family == LayoutFamily::cube
                            ? row.aspectWidth == gridOf(row.layout).cols && row.aspectHeight == gridOf(row.layout).rows
                            : row.aspectHeight == 1 && (row.aspectWidth == 1 || row.aspectWidth == 2);
        if (!ok) return false;
    }
    return true;
}
static_assert(aspectsMatchGrids(), "kLayouts: a cube layout's aspect is its grid, other layouts are 1:1 or 2:1");

int cellFace(const CubeGrid& g, int col, int row) { return detail::cubeCellFaces(g).face[row][col]; }
}  // namespace

namespace detail {
const CubeCellFaces& cubeCellFaces(const CubeGrid& g) {
    static const CubeCellFaces tv(kVstrip), th(kHstrip), thc(kHcross), tvc(kVcross);
    return &g == &kHstrip ? th : &g == &kHcross ? thc : &g == &kVcross ? tvc : tv;
}
}  // namespace detail

const char* layoutName(Layout layout) { return layoutInfo(layout).name; }
std::optional<Layout> parseLayout(std::string_view name) { return parseEnum(kLayoutNames, name); }
std::string layoutNameList() { return enumNameList(kLayoutNames); }

const char* cubeFaceName(int face) { return kFaceNames[face]; }
int cubeFaceOfGlSlot(int glSlot) { return glSlot == 4 ? 5 : glSlot == 5 ? 4 : glSlot; }
std::optional<dvec3> normalizeDirection(const dvec3& w) {
    const double m = std::max({std::fabs(w.x), std::fabs(w.y), std::fabs(w.z)});
    if (!(m > 0.0) || !std::isfinite(m)) return std::nullopt;
    const dvec3 s = w / m;  // largest component +-1: the length is in [1, sqrt(3)]
    return s / std::sqrt(s.x * s.x + s.y * s.y + s.z * s.z);
}

dvec3 cubeFaceToDirection(int face, double a, double b) { return faceToDir(face, a, b); }
int cubeDirectionToFace(const dvec3& w, double& a, double& b) { return dirToFace(w, a, b); }

const CubeGrid& cubeGrid(Layout l) { return gridOf(l); }

Result<ImageSize> layoutImageSize(Layout layout, long long n) {
    std::string what = isCubeLayout(layout) ? "cube face size" : "width";
    if (n <= 0) return makeError("size " + std::to_string(n) + " is not a positive " + what);
    if (n > INT_MAX)
        return makeError("size " + std::to_string(n) + " is over the limit of 2^30 texels for a " + layoutName(layout));
    long long w = n, h = n;
    if (isCubeLayout(layout)) {
        const CubeGrid& g = cubeGrid(layout);
        w = n * g.cols;
        h = n * g.rows;
    } else if (hasHalfHeight(layout)) {
        if (n % 2 != 0 || n < 2)
            return makeError("size " + std::to_string(n) + ": a " + layoutName(layout) +
                             " width must be even (height = width / 2)");
        h = n / 2;
    }
    if (w > INT_MAX || h > INT_MAX || w * h > kMaxTexels)
        return makeError("size " + std::to_string(n) + " gives a " + std::to_string(w) + "x" +
                         std::to_string(h) + " image, over the limit of 2^30 texels");
    return ImageSize{static_cast<int>(w), static_cast<int>(h)};
}

Status checkLayoutSize(Layout layout, int width, int height) {
    auto bad = [&](const std::string& why) {
        return makeError("a " + std::to_string(width) + "x" + std::to_string(height) + " image cannot hold layout " +
                         layoutName(layout) + ": " + why);
    };
    if (width <= 0 || height <= 0) return bad("empty image");
    if (isCubeLayout(layout)) {
        const CubeGrid& g = cubeGrid(layout);
        if (width % g.cols != 0 || height % g.rows != 0 || width / g.cols != height / g.rows)
            return bad("needs " + std::to_string(g.cols) + ":" + std::to_string(g.rows) + " square faces");
    } else if (hasHalfHeight(layout)) {
        if (width != 2 * height) return bad("needs width = 2 x height");
    } else if (width != height) {
        return bad("needs a square image");
    }
    return okStatus();
}

int cubeFaceSize(Layout l, int width, int /*height*/) { return width / cubeGrid(l).cols; }

long long layoutSizeParameter(Layout l, int width, int height) {
    return isCubeLayout(l) ? cubeFaceSize(l, width, height) : width;
}

LayoutMap::LayoutMap(Layout layout, int width, int height) : layout_(layout), width_(width), height_(height) {}

bool LayoutMap::toDirection(double u, double v, dvec3& w) const {
    switch (layout_) {
        case Layout::latlong: w = latlongToDir(u, v); return true;
        case Layout::sphere: return sphereToDir(2 * u - 1, 1 - 2 * v, w);
        case Layout::angular: return angularToDir(2 * u - 1, 1 - 2 * v, w);
        case Layout::octahedral: w = octaToDir(2 * u - 1, 2 * v - 1); return true;
        case Layout::paraboloid: {
            bool back = u >= 0.5;
            double x = back ? 4 * u - 3 : 4 * u - 1;
            return paraboloidToDir(x, 1 - 2 * v, back, w);
        }
        case Layout::faces:
        case Layout::vstrip:
        case Layout::hstrip:
        case Layout::hcross:
        case Layout::vcross: {
            const CubeGrid& g = cubeGrid(layout_);
            double cu = u * g.cols, cv = v * g.rows;
            int col = std::clamp(static_cast<int>(std::floor(cu)), 0, g.cols - 1);
            int row = std::clamp(static_cast<int>(std::floor(cv)), 0, g.rows - 1);
            int f = cellFace(g, col, row);
            if (f < 0) return false;
            double s = cu - col, t = cv - row;
            if (g.cells[f].rotated180) {
                s = 1 - s;
                t = 1 - t;
            }
            w = faceToDir(f, 2 * s - 1, 2 * t - 1);
            return true;
        }
    }
    return false;  // not a Layout value
}

dvec2 LayoutMap::toUv(const dvec3& w) const {
    switch (layout_) {
        case Layout::latlong: return dirToLatlong(w);
        case Layout::sphere: {
            dvec2 p = dirToSphere(w);
            return {0.5 * (p.x + 1), 0.5 * (1 - p.y)};
        }
        case Layout::angular: {
            dvec2 p = dirToAngular(w);
            return {0.5 * (p.x + 1), 0.5 * (1 - p.y)};
        }
        case Layout::octahedral: return dirToOcta(w);
        case Layout::paraboloid: {
            double x, y;
            bool back = dirToParaboloid(w, x, y);
            return {(x + 1) * 0.25 + (back ? 0.5 : 0.0), 0.5 * (1 - y)};
        }
        case Layout::faces:
        case Layout::vstrip:
        case Layout::hstrip:
        case Layout::hcross:
        case Layout::vcross: {
            const CubeGrid& g = cubeGrid(layout_);
            double a, b;
            int f = dirToFace(w, a, b);
            double s = 0.5 * (a + 1), t = 0.5 * (b + 1);
            if (g.cells[f].rotated180) {
                s = 1 - s;
                t = 1 - t;
            }
            return {(g.cells[f].col + s) / g.cols, (g.cells[f].row + t) / g.rows};
        }
    }
    return {};  // not a Layout value
}

double LayoutMap::jacobian(double u, double v) const {
    switch (layout_) {
        case Layout::latlong: return latlongJacobian(u, v);
        case Layout::sphere: {
            double x = 2 * u - 1, y = 1 - 2 * v;
            return x * x + y * y <= 1 ? 16.0 : 0.0;
        }
        case Layout::angular: {
            double x = 2 * u - 1, y = 1 - 2 * v, r2 = x * x + y * y;
            return r2 <= 1 ? 4.0 * angularDensity(std::sqrt(r2)) : 0.0;
        }
        case Layout::octahedral: return 4.0 * kPi;
        case Layout::paraboloid: {
            double x = u >= 0.5 ? 4 * u - 3 : 4 * u - 1, y = 1 - 2 * v, r2 = x * x + y * y;
            return r2 <= 1 ? 8.0 * paraboloidDensity(r2) : 0.0;
        }
        case Layout::faces:
        case Layout::vstrip:
        case Layout::hstrip:
        case Layout::hcross:
        case Layout::vcross: {
            const CubeGrid& g = cubeGrid(layout_);
            double cu = u * g.cols, cv = v * g.rows;
            int col = std::clamp(static_cast<int>(std::floor(cu)), 0, g.cols - 1);
            int row = std::clamp(static_cast<int>(std::floor(cv)), 0, g.rows - 1);
            if (cellFace(g, col, row) < 0) return 0.0;
            double a = 2 * (cu - col) - 1, b = 2 * (cv - row) - 1;
            return faceJacobian(a, b) * 4.0 * g.cols * g.rows;
        }
    }
    return 0.0;  // not a Layout value
}

bool LayoutMap::texelDirection(int i, int j, dvec3& w) const {
    return toDirection(texelCentre(i, width_), texelCentre(j, height_), w);
}

double LayoutMap::texelSolidAngle(int i, int j) const {
    const int W = width_, H = height_;
    switch (layout_) {
        case Layout::latlong: return latlongRowSolidAngle(j, W, H);
        case Layout::octahedral: return 4.0 * kPi / (static_cast<double>(W) * H);
        case Layout::sphere:
        case Layout::angular: {
            double x0 = 2.0 * i / W - 1, x1 = 2.0 * (i + 1) / W - 1;
            double y0 = 1 - 2.0 * (j + 1) / H, y1 = 1 - 2.0 * j / H;
            if (layout_ == Layout::sphere) return discRectSolidAngle(x0, y0, x1, y1, sphereHOverR2, 2.0);
            return discRectSolidAngle(x0, y0, x1, y1, angularHOverR2, 2.0);
        }
        case Layout::paraboloid: {
            int N = W / 2;
            int ii = i >= N ? i - N : i;
            double x0 = 2.0 * ii / N - 1, x1 = 2.0 * (ii + 1) / N - 1;
            double y0 = 1 - 2.0 * (j + 1) / H, y1 = 1 - 2.0 * j / H;
            return discRectSolidAngle(x0, y0, x1, y1, paraboloidHOverR2, 1.0);
        }
        case Layout::faces:
        case Layout::vstrip:
        case Layout::hstrip:
        case Layout::hcross:
        case Layout::vcross: {
            const CubeGrid& g = cubeGrid(layout_);
            int N = W / g.cols;
            int col = i / N, row = j / N;
            int f = cellFace(g, col, row);
            if (f < 0) return 0.0;
            int li = i - col * N, lj = j - row * N;
            double a0 = 2.0 * li / N - 1, a1 = 2.0 * (li + 1) / N - 1;
            double b0 = 2.0 * lj / N - 1, b1 = 2.0 * (lj + 1) / N - 1;
            return faceRectSolidAngle(a0, b0, a1, b1);  // symmetric under the 180-degree cell rotation
        }
    }
    return 0.0;  // not a Layout value
}

}  // namespace ibl
