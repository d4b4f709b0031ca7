// Prefiltering by exhaustive quadrature (reference) and over a pyramid level
// restricted to the kernel's support (fast). See ibl/filter.h.
//
// Fast path, the level rule. Level k of the source pyramid (sampler.h) is the
// exact solid-angle box average of level 0, so it holds the same energy, and
// the quadrature over it computes the kernel applied to L blurred by a box of
// the level's texel size h. For a lobe of angular width s (filterKernelWidthRad)
// that adds a variance of ~h^2/12 to the lobe's s^2, and the midpoint rule of
// the weight over a texel errs by O((h/s)^2 / 24) relatively: with the
// coarsest level whose largest texel has h <= s/7 both are ~1e-3 of the
// lobe's curvature term, i.e. a relative error well under 1e-3 on smooth
// probes; a light inside a texel is placed at its luminance centroid (see
// LevelCache). (s/7 rather than s/8: the levels halve, and at GGX 0.75 the
// s/8 rule fell just short of the next level; the chain's level 3 went from
// 0.033 s to 0.008 s, rms 0.06% -> 0.10% on forest, 0.16% -> 0.24% studio.)
//
// Cost. Texels are stored per level in structure-of-arrays (double), sorted
// into cells and each cell into 2 x 2 sub-cells with bounding cones (a ring
// visits the sub-cells its annulus meets: 2.9x fewer texels than cells
// alone); the GGX and irradiance weights run four texels at a time
// (cellSumsSelect: GCC vector extensions, an AVX2 and a baseline clone),
// phong and gauss (exp, log) one at a time.
// Support: texels whose weight is under supportCutoff (1e-6) of the peak are
// skipped; they hold under 1e-6 * (4 pi / lobe solid angle) of the weight.
//
// Rings. Lobe tails are wide (GGX: D ~ theta^-4, its 1e-6 support at p =
// 0.25 reaches ~120 degrees), but far from m the weight varies on the scale
// of the angle theta itself, not of s: the midpoint rule over a texel h errs
// by ~(h / theta)^2 there. So the quadrature is split into rings around m:
// [0, 2 s] over the level above, then rings of doubling radius
// (theta, 2 theta], each over the coarsest level whose largest texel is <=
// theta / 8, up to the support angle. The rings partition the sphere
// exactly (Ring: each boundary is tested at the coarser level's nodes) and
// coarse texels are evaluated at their luminance centroids (LevelCache).
// (First ring to 4 s: the same error on the Blender probes at 2.2x the
// time for phong 64, 1.6x for ggx 0.3.) Each ring costs ~ pi (2^2 - 1) 8^2 ~ 600 texels, against
// (support / h0)^2 for one level (p = 0.25 from a 1024 x 512 latlong to a
// 32^2 cube: 19 s -> 1.6 s, relative RMS on forest.exr 9e-4 -> 7e-4).
// Measured on forest.exr (32^2 cube): rms 7e-4 (ggx 0.25), 2e-3 (ggx 0.5,
// 1), 2.5e-4 (phong 64), 3.7e-4 (gauss 100). Each level is stored once,
// sorted into cells (a grid on each face of the cube around the centre) with
// their bounding cones; a ring visits only the cells its annulus meets.
//
// Split (ggx). The rings still cost ~600 texels an octave at every output
// texel, though the parts of the lobe beyond a few widths vary with m only on
// their own scale. So W is split into a core and smooth bands (filter.h):
// with T_R the C1 continuation of W inside R by its tangent in c,
//     W = (W - T_R0) + sum_k (T_R(k-1) - T_Rk) + T_Rlast,
// each part zero beyond its outer split, convex W keeps every part >= 0.
// A band split at R has a filtered function that varies on the scale R, so
// it is computed on a cube of texels R/6 and read bilinearly: the error of
// interpolating a C1 function with a jump in its second derivative is
// ~ (h/R)^2 / 8 times that jump, measured 3e-3 at forest p = 0.5 (R/4:
// 7e-3). The core needs the fine source only out to 2 widths. Cost per
// output texel: the core (~pi (2 s / (s/4))^2 = 200 texels) plus one
// bilinear read per part; forest chain level 1 (p = 0.25, 128^2 cube):
// 8.8 s -> 1.2 s CPU. Runs of 8 texels of a row share their candidate cells.
//
// Stability: phong and gauss weights are computed relative to the texel
// nearest to m (log-domain difference), so e = 1e5 or k = 1e6 do not
// underflow to 0 / 0.
#include "ibl/filter.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
#include <random>
#include <span>
#include <vector>

#include "ibl/convert.h"
#include "ibl/stats.h"
#include "maps.h"
#include "parallel.h"
#include "sampler.h"
#include "simd_math.h"

namespace ibl {

namespace {

constexpr double kPiD = 3.14159265358979323846;

// The valid texels of one image (one pyramid level), sorted into cells: a
// G x G grid on each of the six faces of the cube around the origin (by the
// dominant axis of the texel's centre direction), each cell with the cone
// (centre, radius) that holds its texel centres. A query visits only the
// cells whose cone meets its ring.
constexpr std::size_t kPad = 4;

struct Level {
    struct Cell {
        std::size_t begin = 0, end = 0;
        dvec3 centre{0, 0, 1};
        double radius = kPiD;  // rad
        double cosRadius = -1.0, sinRadius = 0.0;
        int subBegin = 0, subEnd = 0;  // its sub-cells in `subs`
    };
    // per texel, each padded with kPad zeros (whole SIMD blocks, ringSums):
    // the weight node (x, y, z), solid angle, value; and, on levels with
    // light entries (LightSplit), the ring-membership node (nx, ny, nz: the
    // whole coarse texel's, which its descendants' ancestor tests use;
    // empty = the weight node)
    std::vector<double> x, y, z, sr, r, g, b, nx, ny, nz;
    std::size_t count = 0;
    std::vector<int> index;  // per texel, its image index j * width + i
    int width = 0;
    std::vector<Cell> cells;
    // each cell's 2 x 2 sub-cells (the grid twice as fine), texels sorted by
    // cell then sub-cell: ringSums tests a cell, then its sub-cells
    std::vector<Cell> subs;
    // per coarser pyramid level k: the quadrature node of each texel's
    // ancestor there (see Ring), as x[count + kPad], y[...], z[...]; built
    // by LevelCache.
    std::map<int, std::vector<double>> ancestors;
    std::size_t stride() const { return count + kPad; }
    std::size_t size() const { return count; }
    int pyramidLevel = 0;
};

int cellOf(const dvec3& w, int grid) {
    const double ax = std::fabs(w.x), ay = std::fabs(w.y), az = std::fabs(w.z);
    int face;
    double a, b, d;
    if (ax >= ay && ax >= az) face = w.x > 0 ? 0 : 1, a = w.y, b = w.z, d = ax;
    else if (ay >= az) face = w.y > 0 ? 2 : 3, a = w.x, b = w.z, d = ay;
    else face = w.z > 0 ? 4 : 5, a = w.x, b = w.y, d = az;
    auto index = [&](double t) { return std::clamp(static_cast<int>((t / d + 1.0) * 0.5 * grid), 0, grid - 1); };
    return (face * grid + index(b)) * grid + index(a);
}

double maxTexelRad(const Image& img, Layout layout) {
    LayoutMap map(layout, img.width, img.height);
    double maxSr = 0.0;
    if (layout == Layout::latlong) {  // a texel's solid angle depends on its row only
        for (int j = 0; j < img.height; ++j) maxSr = std::max(maxSr, map.texelSolidAngle(0, j));
        return std::sqrt(maxSr);
    }
    for (int j = 0; j < img.height; ++j)
        for (int i = 0; i < img.width; ++i) maxSr = std::max(maxSr, map.texelSolidAngle(i, j));
    return std::sqrt(maxSr);
}

constexpr double kTexelsPerCell = 128.0;

// Directions, solid angles and values of every valid texel of img, sorted by
// cell; cells = false puts every texel in one cell (the reference).
// centroids (a coarse pyramid level, optional): per texel (row-major) the
// sum over its level-0 texels of max(Y, 0) Omega w; a texel whose sum is
// non-zero takes its direction (the luminance centroid) as its quadrature
// node instead of its centre, see LevelCache.
// Light entries of a coarse level (LevelCache): per coarse texel holding
// level-0 light texels, those texels (direction, solid angle, value), each
// its own quadrature entry, and the remainder of the coarse texel as one
// more (its solid angle and energy less the lights', at its own centroid).
struct LightTexel {
    dvec3 w;
    double sr;
    float rgb[3];
};
struct LightSplit {
    std::map<int, std::vector<LightTexel>> byTexel;  // image index at the level -> its lights
};

Level buildLevel(const Image& img, Layout layout, bool cells, const ExecOptions& exec,
                 const std::vector<dvec3>* centroids = nullptr, const LightSplit* lights = nullptr) {
    LayoutMap map(layout, img.width, img.height);
    ExecOptions quiet = exec;
    quiet.progress = nullptr;
    // w: membership node, wn: weight node
    struct T { int key; dvec3 w; double sr; float p[3]; int index; dvec3 wn; };
    const bool split = lights && !lights->byTexel.empty();
    // latlong directions are separable: per-column sin / cos of the
    // longitude, per-row of the latitude (maps.h latlongToDir)
    std::vector<double> sl, cl;
    const bool latlong = layout == Layout::latlong;
    if (latlong) {
        sl.resize(std::size_t(img.width)), cl.resize(sl.size());
        for (int i = 0; i < img.width; ++i) {
            const double lambda = 2.0 * kPiD * (0.5 - (i + 0.5) / img.width);
            sl[std::size_t(i)] = std::sin(lambda), cl[std::size_t(i)] = std::cos(lambda);
        }
    }
    // rows in parallel, each into its own list (merged in row order below)
    std::vector<std::vector<T>> rows(std::size_t(img.height));
    detail::parallelEachRow(img.height, quiet, [&](int j) {
        std::vector<T>& ts = rows[std::size_t(j)];
        ts.reserve(std::size_t(img.width));
        const double beta = kPiD * (0.5 - (j + 0.5) / img.height);
        const double sb = std::sin(beta), cb = std::cos(beta);
        const double rowSr = latlong ? map.texelSolidAngle(0, j) : 0.0;
        for (int i = 0; i < img.width; ++i) {
            const double sr = latlong ? rowSr : map.texelSolidAngle(i, j);
            dvec3 w;
            if (latlong) w = dvec3(sl[std::size_t(i)] * cb, sb, cl[std::size_t(i)] * cb);
            else if (!(sr > 0) || !map.texelDirection(i, j, w)) continue;
            if (!(sr > 0)) continue;
            const float* p = img.at(i, j);
            if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2])) continue;
            const int index = j * img.width + i;
            if (centroids) {
                const dvec3& c = (*centroids)[std::size_t(index)];
                if (glm::length(c) > 0) w = c;
            }
            w = glm::normalize(w);
            const std::vector<LightTexel>* mine = nullptr;
            if (split)
                if (auto it = lights->byTexel.find(index); it != lights->byTexel.end()) mine = &it->second;
            if (!mine) {
                ts.push_back({0, w, sr, {p[0], p[1], p[2]}, index, w});
                continue;
            }
            // the lights, then the rest: energy E = p sr less theirs, at the
            // centroid of the rest (the texel's moment less theirs)
            double e[3] = {p[0] * sr, p[1] * sr, p[2] * sr}, restSr = sr;
            dvec3 moment = glm::length((*centroids)[std::size_t(index)]) > 0 ? (*centroids)[std::size_t(index)]
                                                                                : dvec3(0.0);
            for (const LightTexel& l : *mine) {
                ts.push_back({0, w, l.sr, {l.rgb[0], l.rgb[1], l.rgb[2]}, index, l.w});
                for (int c = 0; c < 3; ++c) e[c] -= double(l.rgb[c]) * l.sr;
                restSr -= l.sr;
                moment -= (std::max(0.0, detail::luminance(l.rgb)) * l.sr) * l.w;
            }
            if (!(restSr > 1e-9 * sr)) continue;
            const dvec3 wn = glm::length(moment) > 1e-12 * glm::length((*centroids)[std::size_t(index)])
                                 ? glm::normalize(moment)
                                 : w;
            T rest{0, w, restSr, {0, 0, 0}, index, wn};
            for (int c = 0; c < 3; ++c) rest.p[c] = static_cast<float>(std::max(0.0, e[c] / restSr));
            ts.push_back(rest);
        }
    });
    std::size_t total = 0;
    for (const std::vector<T>& r : rows) total += r.size();
    // ~kTexelsPerCell texels a cell, at most 32 x 32 cells a face
    const int grid = cells ? std::clamp(static_cast<int>(std::sqrt(total / (6.0 * kTexelsPerCell))), 1, 32) : 0;
    // Sort key: the texel's cell, then its sub-cell in the cell. Sub-cell
    // (face, row, column) on the grid 2G, its cell (face, row / 2, column / 2)
    // on G; 4 cell + (row & 1) 2 + (column & 1) orders the sub-cells of a
    // cell as their grid index does. Counting sort, stable (row order),
    // scattered straight into the level's arrays.
    Level lv;
    lv.count = total;
    for (auto* v : {&lv.x, &lv.y, &lv.z, &lv.sr, &lv.r, &lv.g, &lv.b}) v->assign(lv.stride(), 0.0);
    if (split)
        for (auto* v : {&lv.nx, &lv.ny, &lv.nz}) v->assign(lv.stride(), 0.0);
    lv.index.resize(total);
    lv.width = img.width;
    std::vector<int> keys(total, 0);  // in sorted order
    // row j's first texel in sorted order (grid 0: rows in order)
    std::vector<std::size_t> start;
    if (grid > 0) {
        const int g2 = 2 * grid;
        detail::parallelEachRow(img.height, quiet, [&](int j) {
            for (T& t : rows[std::size_t(j)]) {
                const int sub = cellOf(t.w, g2), face = sub / (g2 * g2);
                const int row = (sub / g2) % g2, col = sub % g2;
                t.key = 4 * ((face * grid + row / 2) * grid + col / 2) + 2 * (row & 1) + (col & 1);
            }
        });
        start.assign(std::size_t(24) * grid * grid + 1, 0);
        for (const std::vector<T>& r : rows)
            for (const T& t : r) ++start[std::size_t(t.key) + 1];
        for (std::size_t k = 1; k < start.size(); ++k) start[k] += start[k - 1];
    }
    std::size_t next = 0;
    for (const std::vector<T>& r : rows)
        for (const T& t : r) {
            const std::size_t q = grid > 0 ? start[std::size_t(t.key)]++ : next++;
            keys[q] = t.key;
            lv.x[q] = t.wn.x, lv.y[q] = t.wn.y, lv.z[q] = t.wn.z, lv.sr[q] = t.sr;
            if (split) lv.nx[q] = t.w.x, lv.ny[q] = t.w.y, lv.nz[q] = t.w.z;
            lv.index[q] = t.index;
            lv.r[q] = t.p[0], lv.g[q] = t.p[1], lv.b[q] = t.p[2];
        }
    rows = {};
    // membership nodes (cells bound these)
    const double* MX = split ? lv.nx.data() : lv.x.data();
    const double* MY = split ? lv.ny.data() : lv.y.data();
    const double* MZ = split ? lv.nz.data() : lv.z.data();
    auto member = [&](std::size_t t) { return dvec3(MX[t], MY[t], MZ[t]); };
    if (grid == 0) lv.cells.push_back({0, total, dvec3(0, 0, 1), kPiD});
    else
        for (std::size_t t = 0; t < total; ++t) {
            const bool newCell = lv.cells.empty() || keys[t - 1] / 4 != keys[t] / 4;
            if (newCell) {
                lv.cells.push_back({t, t, dvec3(0.0), 0.0});
                lv.cells.back().subBegin = lv.cells.back().subEnd = static_cast<int>(lv.subs.size());
            }
            if (newCell || keys[t - 1] != keys[t]) {
                lv.subs.push_back({t, t, dvec3(0.0), 0.0});
                lv.cells.back().subEnd = static_cast<int>(lv.subs.size());
            }
            lv.cells.back().end = lv.subs.back().end = t + 1;
            lv.cells.back().centre += member(t);
            lv.subs.back().centre += member(t);
        }
    auto bound = [&](Level::Cell& c) {
        c.centre = glm::length(c.centre) > 0 ? glm::normalize(c.centre) : member(c.begin);
        double minCos = 1.0;
        for (std::size_t t = c.begin; t < c.end; ++t) minCos = std::min(minCos, glm::dot(c.centre, member(t)));
        c.radius = std::acos(std::clamp(minCos, -1.0, 1.0)) + 1e-9;
        c.cosRadius = std::cos(c.radius), c.sinRadius = std::sin(c.radius);
    };
    if (grid > 0) {
        for (Level::Cell& c : lv.cells) bound(c);
        for (Level::Cell& c : lv.subs) bound(c);
    }
    return lv;
}

// Weight as a function of c = m.w, relative to its value at cRef (phong,
// gauss) so narrow lobes do not underflow; callers pass cRef = the largest c.
enum class KernelPart { whole, core, band, tail };

struct Kernel {
    FilterKernel kind = FilterKernel::phong;
    double e = 1, k = 1, a2 = 1;
    double cRef = 1.0, logRef = 0.0;
    // ggx split at c = cSplit (see splitKernel): tail = W for c <= cSplit and
    // its tangent in c above; core = W - tail.
    KernelPart part = KernelPart::whole;
    struct Tangent {
        double c = 1.0, w = 0.0, slope = 0.0;
    } inner, outer;
    void setRef(double c) {
        cRef = c;
        logRef = kind == FilterKernel::phong && c > 0 ? std::log(c) : 0.0;
    }
    double smooth(const Tangent& t, double c) const { return c <= t.c ? whole(c) : t.w + t.slope * (c - t.c); }
    double operator()(double c) const {
        switch (part) {
            case KernelPart::whole: return whole(c);
            case KernelPart::core: return c <= inner.c ? 0.0 : whole(c) - smooth(inner, c);
            case KernelPart::band: return c <= outer.c ? 0.0 : smooth(inner, c) - smooth(outer, c);
            case KernelPart::tail: return smooth(inner, c);
        }
        return 0.0;
    }
    double whole(double c) const {
        switch (kind) {
            case FilterKernel::phong: return c > 0 ? std::exp(e * (std::log(c) - logRef)) : 0.0;
            case FilterKernel::gauss:
            case FilterKernel::chrome: return std::exp(k * (c - cRef));
            case FilterKernel::ggx: {
                if (c <= 0) return 0.0;
                double nh2 = 0.5 * (1.0 + c), d = nh2 * (a2 - 1.0) + 1.0;
                return a2 / (kPiD * d * d) * 0.25 * c;
            }
            case FilterKernel::irradiance: return c > 0 ? c : 0.0;
        }
        return 0.0;
    }
    bool needsRef() const { return kind != FilterKernel::ggx && kind != FilterKernel::irradiance; }
};

Kernel makeKernel(const FilterOptions& o) {
    Kernel k;
    k.kind = o.kernel;
    k.e = o.exponent;
    k.k = o.sharpness;
    double alpha = o.roughness * o.roughness;
    k.a2 = alpha * alpha;
    return k;
}

// The ggx weight split at angle R from m into a tail that is C1 and smooth
// on the scale R (W beyond R, W's tangent in c = m.w inside) and the core
// W - tail, zero beyond R. dW/dc = W (1/c - (a2 - 1) / d) with
// d = (1 + c)/2 (a2 - 1) + 1.
Kernel::Tangent ggxTangent(const Kernel& k, double splitRad) {
    Kernel::Tangent t;
    t.c = std::cos(splitRad);
    t.w = k.whole(t.c);
    const double d = 0.5 * (1.0 + t.c) * (k.a2 - 1.0) + 1.0;
    t.slope = t.w * (1.0 / t.c - (k.a2 - 1.0) / d);
    return t;
}

// inner split at innerRad (core, band, tail), outer at outerRad (band).
Kernel splitKernel(const FilterOptions& o, double innerRad, double outerRad, KernelPart part) {
    Kernel k = makeKernel(o);
    k.inner = ggxTangent(k, innerRad);
    k.outer = ggxTangent(k, outerRad);
    k.part = part;
    return k;
}

// Smallest c with W(c) >= cutoff * W(1) (W increases with c for every kernel).
// ggx: its tail is heavy (D ~ alpha^2 / theta_h^4): beyond the 1e-6 peak
// cutoff it still holds ~1e-3 of the lobe at every alpha, which put dark
// texels next to a bright sky 1-2% low at p = 0.05. So its support is set by
// the lobe's mass instead: the sampling CDF of theta_h leaves
// 1 - u = alpha^2 / (alpha^2 + tan^2 theta_h) beyond theta_h (the weight
// D/4 (n.l) has at most that), kGgxTailMass = 1e-4 of it: tan theta_h =
// alpha sqrt(1/kGgxTailMass - 1), theta = 2 theta_h, at most the hemisphere.
constexpr double kGgxTailMass = 1e-4;
double supportCos(const FilterOptions& o) {
    if (o.kernel == FilterKernel::irradiance) return 0.0;
    if (o.kernel == FilterKernel::ggx) {
        const double alpha = o.roughness * o.roughness;
        const double thetaH = std::atan(alpha * std::sqrt(1.0 / kGgxTailMass - 1.0));
        return std::max(0.0, std::cos(2.0 * thetaH));
    }
    Kernel k = makeKernel(o);
    k.setRef(1.0);
    const double peak = k(1.0), target = o.supportCutoff * peak;
    double lo = -1.0, hi = 1.0;
    if (k(0.0) >= target && o.kernel != FilterKernel::gauss) return 0.0;
    if (k(-1.0) >= target) return -1.0;
    for (int it = 0; it < 100; ++it) {
        double mid = 0.5 * (lo + hi);
        (k(mid) >= target ? hi : lo) = mid;
    }
    return lo;
}

// One ring of the quadrature: the texels of `level` whose node (centre or
// centroid) is at an angle in (inner, outer] from m (the first ring:
// [0, outer]). The rings of one quadrature partition the sphere exactly, as
// a quadtree descent: the outer test of a ring that is not the last is made
// on each texel's ancestor at the next ring's level (`ancestor`, 3 per
// texel: that ancestor's node), the very test that level's own texels pass
// as its inner one. (Testing each texel's own node instead leaves a band
// ~ half a coarse texel wide along every ring boundary counted twice or
// not at all: a light on it was up to 30% off.) ancestorMargin: the most
// an ancestor's node lies from its descendants' (for cell culling).
struct Ring {
    const Level* level;
    double inner, outer;  // rad
    const double* ancestor = nullptr;
    double ancestorMargin = 0.0;
    // false for a last ring whose weight is exactly 0 beyond `outer` (a GGX
    // core or band, max(0, c) at the horizon): no per-texel outer test, so a
    // coarse texel whose membership node lies just beyond still counts its
    // light entries inside (cells are still culled, ancestorMargin wider)
    bool testOuter = true;
};

// Whether cell may hold texel centres at an angle in (inner, outer] from m:
// with d = angle(m, centre), rho = cell radius, not when d > outer + rho
// (cell beyond the ring) or d <= inner - rho (inside it).
// The cone test of a cell against an annulus (inner, outer] around m, its
// cosines and sines computed once: with d = angle(m, centre), rho = cell
// radius, the cell is outside when d > outer + rho or d <= inner - rho.
struct Annulus {
    double inner, outer, cosInner, sinInner, cosOuter, sinOuter;
    Annulus(double in, double out)
        : inner(in), outer(out), cosInner(in > 0 ? std::cos(in) : 2.0), sinInner(std::sin(in)),
          cosOuter(out >= kPiD ? -2.0 : std::cos(out)), sinOuter(std::sin(out)) {}
    bool outside(const Level::Cell& cell, const dvec3& m) const {
        const double cd = glm::dot(m, cell.centre);
        if (outer + cell.radius < kPiD && cd < cosOuter * cell.cosRadius - sinOuter * cell.sinRadius) return true;
        return inner > cell.radius && cd >= cosInner * cell.cosRadius + sinInner * cell.sinRadius;
    }
};
// A ring's culling annulus (its outer bound widened by ancestorMargin) and
// its per-texel bounds: cosOuter -2 when the ring tests no outer bound.
struct RingBounds {
    Annulus cull;
    double cosInner, cosOuter;
    explicit RingBounds(const Ring& r)
        : cull(r.inner, r.outer + r.ancestorMargin), cosInner(cull.cosInner),
          cosOuter(r.outer >= kPiD || !r.testOuter ? -2.0 : std::cos(r.outer)) {}
};

// The cells of the ring's level that meet the ring around any direction
// within `spreadRad` of m (the ring widened by spreadRad): a candidate list
// shared by a run of neighbouring output texels.
void ringCells(const Ring& r, const dvec3& m, double spreadRad, std::vector<int>& out) {
    out.clear();
    const Level& lv = *r.level;
    const Annulus wide(std::max(0.0, r.inner - spreadRad), r.outer + spreadRad + r.ancestorMargin);
    for (std::size_t k = 0; k < lv.cells.size(); ++k)
        if (lv.cells.size() == 1 ||
            !wide.outside(lv.cells[k], m))
            out.push_back(static_cast<int>(k));
}

// Calls fn(t, c) for every texel t of the ring around m, c = m.w_t; only
// the cells in `cells` when given (ringCells of a nearby direction).
template <class Fn>
void eachRingTexel(const Ring& r, const dvec3& m, Fn&& fn, const std::vector<int>* cells = nullptr) {
    const Level& lv = *r.level;
    const RingBounds rb(r);
    const double cosInner = rb.cosInner, cosOuter = rb.cosOuter;
    const double* X = lv.x.data();
    const double* Y = lv.y.data();
    const double* Z = lv.z.data();
    const double* A = r.ancestor;
    const bool cull = lv.cells.size() > 1;
    auto visit = [&](const Level::Cell& cell) {
        if (cull && rb.cull.outside(cell, m)) return;
        const bool sep = !lv.nx.empty();
        const std::size_t st = lv.stride();
        for (std::size_t t = cell.begin; t < cell.end; ++t) {
            const double c = m.x * X[t] + m.y * Y[t] + m.z * Z[t];
            const double cm = sep ? m.x * lv.nx[t] + m.y * lv.ny[t] + m.z * lv.nz[t] : c;
            const bool in = A ? (cm < cosInner && m.x * A[t] + m.y * A[st + t] + m.z * A[2 * st + t] >= cosOuter)
                              : (cm >= cosOuter && cm < cosInner);
            if (in) fn(t, c);
        }
    };
    if (cells)
        for (int k : *cells) visit(lv.cells[k]);
    else
        for (const Level::Cell& cell : lv.cells) visit(cell);
}

// One output direction: sum over the rings of L W sr / sum W sr
// (irradiance times pi). phong and gauss weights are taken relative to the
// texel of the first ring nearest to m.
// The unnormalised sums: num[c] = sum L W sr, returns sum W sr.
// cells: per ring, its ringCells around a nearby direction (or null).
// The GGX parts and irradiance as one weight of c = m.w (selects, no
// branches): with G = k4 max(c, 0) / ((1 + c) h + 1)^2,
// Ti = G for c <= inC else inW + inS (c - inC), To likewise at outC,
//     W = a G + b Ti + d To:
// whole (1, 0, 0), core (1, -1, 0), band (0, 1, -1), tail (0, 1, 0);
// irradiance is k4 = 1, h = 0 (G = max(c, 0)).
// kind 1 is exp(k (c - cRef)) (gauss, chrome), kind 2 exp(e (log c -
// logRef)) for c > 0, else 0 (phong): the whole kernels relative to their
// reference texel (Kernel::setRef).
struct SelectWeight {
    double k4 = 1, h = 0, inC = 2, inW = 0, inS = 0, outC = 2, outW = 0, outS = 0, a = 1, b = 0, d = 0;
    int kind = 0;
    double k = 0, cRef = 1, e = 1, logRef = 0;
};

// The texel ranges of one ring's visited (sub-)cells, contiguous ones
// merged, for one cellSumsSelect call.
struct Span {
    std::size_t begin, end;
};
constexpr std::size_t kMaxSpans = 64;

// The texels of one ring in the spans: acc[0..3] += sum over texels of the
// spans that lie in the ring of W(c) Omega (R, G, B, 1). Four texels at a
// time in double (GCC vector extensions; an AVX2 clone and a baseline one,
// chosen at load time), the sums in registers across all the spans (one
// call per ring and batch of spans: a call per sub-cell, ~9 blocks each,
// spent more on filling and draining the pipeline than on the blocks).
// Level arrays are padded with kPad zeros so the last block of a span
// reads in bounds, its lanes past `end` masked off. AX: the ancestors
// (Ring) or null.
using detail::v4d;
using detail::v4l;
using detail::vexp;
using detail::vlog;


__attribute__((target_clones("avx2", "default"))) void cellSumsSelect(
    const SelectWeight& W, const double* X, const double* Y, const double* Z, const double* NX, const double* NY,
    const double* NZ, const double* SR, const double* R, const double* G, const double* B, const double* AX,
    const double* AY, const double* AZ, const Span* spans, std::size_t spanCount, double mx, double my, double mz,
    double cosInner, double cosOuter, double* acc) {
    // no helper functions: they would be compiled for the baseline target and
    // not inlined into the AVX2 clone
#define IBL_ALL(v) (v4d{(v), (v), (v), (v)})
#define IBL_LOAD(p) (__extension__({ v4d v_; std::memcpy(&v_, (p), sizeof v_); v_; }))
    const v4d vmx = IBL_ALL(mx), vmy = IBL_ALL(my), vmz = IBL_ALL(mz), ci = IBL_ALL(cosInner), co = IBL_ALL(cosOuter);
    const v4d zero = IBL_ALL(0.0), one = IBL_ALL(1.0), k4 = IBL_ALL(W.k4), h = IBL_ALL(W.h), inC = IBL_ALL(W.inC);
    const v4d inW = IBL_ALL(W.inW), inS = IBL_ALL(W.inS), outC = IBL_ALL(W.outC), outW = IBL_ALL(W.outW);
    const v4d outS = IBL_ALL(W.outS), wa = IBL_ALL(W.a), wb = IBL_ALL(W.b), wd = IBL_ALL(W.d);
    const v4d gk = IBL_ALL(W.k), cRef = IBL_ALL(W.cRef), pe = IBL_ALL(W.e), logRef = IBL_ALL(W.logRef);
    const v4d tiny = IBL_ALL(1e-300);
    const int kind = W.kind;
    v4d s0 = zero, s1 = zero, s2 = zero, sd = zero;
    for (std::size_t k = 0; k < spanCount; ++k) {
        const std::size_t begin = spans[k].begin, end = spans[k].end;
        const long long e = static_cast<long long>(end);
        for (std::size_t t = begin; t < end; t += 4) {
            const long long l = static_cast<long long>(t);
            const v4l lane = v4l{l, l + 1, l + 2, l + 3};
            const v4d c = vmx * IBL_LOAD(X + t) + vmy * IBL_LOAD(Y + t) + vmz * IBL_LOAD(Z + t);
            const v4d cm = NX ? vmx * IBL_LOAD(NX + t) + vmy * IBL_LOAD(NY + t) + vmz * IBL_LOAD(NZ + t) : c;
            v4l in = lane < v4l{e, e, e, e};
            if (AX) {
                const v4d ca = vmx * IBL_LOAD(AX + t) + vmy * IBL_LOAD(AY + t) + vmz * IBL_LOAD(AZ + t);
                in &= (cm < ci) & (ca >= co);
            } else {
                in &= (cm >= co) & (cm < ci);
            }
            v4d w;
            if (kind == 0) {
                const v4d dd = (one + c) * h + one;
                const v4d g = k4 * (c > zero ? c : zero) / (dd * dd);
                const v4d ti = c <= inC ? g : inW + inS * (c - inC);
                const v4d to = c <= outC ? g : outW + outS * (c - outC);
                w = wa * g + wb * ti + wd * to;
            } else if (kind == 1) {
                w = vexp(gk * (c - cRef));
            } else {
                const v4l pos = c > tiny;
                w = vexp(pe * (vlog(pos ? c : one) - logRef));
                w = pos ? w : zero;
            }
            w = in ? w * IBL_LOAD(SR + t) : zero;
            s0 += w * IBL_LOAD(R + t), s1 += w * IBL_LOAD(G + t), s2 += w * IBL_LOAD(B + t), sd += w;
        }
    }
    acc[0] += (s0[0] + s0[1]) + (s0[2] + s0[3]);
    acc[1] += (s1[0] + s1[1]) + (s1[2] + s1[3]);
    acc[2] += (s2[0] + s2[1]) + (s2[2] + s2[3]);
    acc[3] += (sd[0] + sd[1]) + (sd[2] + sd[3]);
#undef IBL_ALL
#undef IBL_LOAD
}

// The hot loop: eachRingTexel's tests, with the sums of each cell in locals
// (accumulating through references kept them in memory: ~2x slower).
// With a SelectWeight (select != null) the visited sub-cells are gathered
// into spans and summed by cellSumsSelect.
template <class WeightFn>
void ringSums(const Ring& r, const dvec3& m, WeightFn&& weight, const std::vector<int>* cells, double* acc,
              const SelectWeight* select = nullptr) {
    const Level& lv = *r.level;
    const RingBounds rb(r);
    const double cosInner = rb.cosInner, cosOuter = rb.cosOuter;
    const double* X = lv.x.data();
    const double* Y = lv.y.data();
    const double* Z = lv.z.data();
    const double* SR = lv.sr.data();
    const double *R = lv.r.data(), *G = lv.g.data(), *B = lv.b.data();
    const double* A = r.ancestor;
    const std::size_t st = lv.stride();
    const double* NX = lv.nx.empty() ? nullptr : lv.nx.data();
    const double* NY = lv.ny.empty() ? nullptr : lv.ny.data();
    const double* NZ = lv.nz.empty() ? nullptr : lv.nz.data();
    const double mx = m.x, my = m.y, mz = m.z;
    const bool cull = lv.cells.size() > 1;
    double s0 = 0, s1 = 0, s2 = 0, sd = 0;
    Span spans[kMaxSpans];
    std::size_t spanCount = 0;
    auto flush = [&] {
        if (spanCount == 0) return;
        double part[4] = {0, 0, 0, 0};
        cellSumsSelect(*select, X, Y, Z, NX, NY, NZ, SR, R, G, B, A, A ? A + st : nullptr, A ? A + 2 * st : nullptr,
                       spans, spanCount, mx, my, mz, cosInner, cosOuter, part);
        s0 += part[0], s1 += part[1], s2 += part[2], sd += part[3];
        spanCount = 0;
    };
    auto outside = [&](const Level::Cell& cell) { return rb.cull.outside(cell, m); };
    auto visitRange = [&](const Level::Cell& cell) {
        if (select) {
            if (spanCount > 0 && spans[spanCount - 1].end == cell.begin) {
                spans[spanCount - 1].end = cell.end;
                return;
            }
            if (spanCount == kMaxSpans) flush();
            spans[spanCount++] = {cell.begin, cell.end};
            return;
        }
        double a0 = 0, a1 = 0, a2 = 0, d = 0;
        for (std::size_t t = cell.begin; t < cell.end; ++t) {
            const double c = mx * X[t] + my * Y[t] + mz * Z[t];
            const double cm = NX ? mx * NX[t] + my * NY[t] + mz * NZ[t] : c;
            const bool in = A ? (cm < cosInner && mx * A[t] + my * A[st + t] + mz * A[2 * st + t] >= cosOuter)
                              : (cm >= cosOuter && cm < cosInner);
            if (!in) continue;
            const double w = weight(c) * SR[t];
            a0 += w * R[t], a1 += w * G[t], a2 += w * B[t], d += w;
        }
        s0 += a0, s1 += a1, s2 += a2, sd += d;
    };
    auto visit = [&](const Level::Cell& cell) {
        if (!cull) return visitRange(cell);
        if (outside(cell)) return;
        for (int k = cell.subBegin; k < cell.subEnd; ++k)
            if (!outside(lv.subs[std::size_t(k)])) visitRange(lv.subs[std::size_t(k)]);
    };
    if (cells)
        for (int k : *cells) visit(lv.cells[k]);
    else
        for (const Level::Cell& cell : lv.cells) visit(cell);
    if (select) flush();
    acc[0] += s0, acc[1] += s1, acc[2] += s2, acc[3] += sd;
}

// cells: per ring, its candidate cells (ringCells around a nearby
// direction; cells[k] for rings[k]), or null.
template <class WeightFn>
double quadratureSumsWith(std::span<const Ring> rings, const dvec3& m, WeightFn&& weight, double* num,
                          const std::vector<int>* cells, const SelectWeight* select = nullptr) {
    double acc[4] = {0, 0, 0, 0};
    for (std::size_t k = 0; k < rings.size(); ++k)
        ringSums(rings[k], m, weight, cells ? cells + k : nullptr, acc, select);
    num[0] = acc[0], num[1] = acc[1], num[2] = acc[2];
    return acc[3];
}

double quadratureSumsSelect(std::span<const Ring> rings, const dvec3& m, const SelectWeight& w, double* num,
                            const std::vector<int>* cells) {
    return quadratureSumsWith(rings, m, [](double) { return 0.0; }, num, cells, &w);
}

// The ggx parts with their case chosen once per query, not per texel.
double quadratureSums(std::span<const Ring> rings, const dvec3& m, const Kernel& kern, double* num,
                      const std::vector<int>* cells = nullptr) {
    if (kern.kind == FilterKernel::ggx) {
        SelectWeight w;
        w.k4 = kern.a2 / (4.0 * kPiD), w.h = 0.5 * (kern.a2 - 1.0);
        w.inC = kern.inner.c, w.inW = kern.inner.w, w.inS = kern.inner.slope;
        w.outC = kern.outer.c, w.outW = kern.outer.w, w.outS = kern.outer.slope;
        switch (kern.part) {
            case KernelPart::whole: w.a = 1, w.b = 0, w.d = 0; break;
            case KernelPart::core: w.a = 1, w.b = -1, w.d = 0; break;
            case KernelPart::band: w.a = 0, w.b = 1, w.d = -1; break;
            case KernelPart::tail: w.a = 0, w.b = 1, w.d = 0; break;
        }
        return quadratureSumsSelect(rings, m, w, num, cells);
    }
    if (kern.kind == FilterKernel::irradiance && kern.part == KernelPart::whole)
        return quadratureSumsSelect(rings, m, SelectWeight{}, num, cells);
    if (kern.part == KernelPart::whole) switch (kern.kind) {
            case FilterKernel::gauss:
            case FilterKernel::chrome: {
                SelectWeight w;
                w.kind = 1, w.k = kern.k, w.cRef = kern.cRef;
                return quadratureSumsSelect(rings, m, w, num, cells);
            }
            case FilterKernel::phong: {
                SelectWeight w;
                w.kind = 2, w.e = kern.e, w.logRef = kern.logRef;
                return quadratureSumsSelect(rings, m, w, num, cells);
            }
            default: break;
        }
    return quadratureSumsWith(rings, m, [&](double c) { return kern(c); }, num, cells);
}

// Runs of kRunTexels output texels of a row share their candidate cells.
constexpr int kRunTexels = 8;

// Calls fn(i, m, cells) for every valid texel (i, j) of row j of `map`
// (m its unit direction), with the candidate cells of each ring for its run
// (cells[k] for rings[k], or null). wholeTexels: the candidates hold for
// every direction inside the run's texels (their corners bound the run),
// not only their centres (texel averages); a run with a corner outside the
// layout's data shares no list.
template <class Fn>
void eachRowTexelWithCells(const LayoutMap& map, int j, const std::vector<Ring>& rings, Fn&& fn,
                           bool wholeTexels = false) {
    std::vector<std::vector<int>> cells(rings.size());
    for (int i0 = 0; i0 < map.width(); i0 += kRunTexels) {
        const int i1 = std::min(map.width(), i0 + kRunTexels);
        dvec3 dirs[kRunTexels];
        bool ok[kRunTexels];
        dvec3 sum(0.0);
        for (int i = i0; i < i1; ++i) {
            ok[i - i0] = map.texelValid(i, j) && map.texelDirection(i, j, dirs[i - i0]);
            if (ok[i - i0]) dirs[i - i0] = glm::normalize(dirs[i - i0]), sum += dirs[i - i0];
        }
        if (!(glm::length(sum) > 0)) continue;
        const dvec3 centre = glm::normalize(sum);
        double spread = 0;
        bool cornersOk = true;
        auto cover = [&](const dvec3& w) {
            spread = std::max(spread, std::acos(std::clamp(glm::dot(centre, glm::normalize(w)), -1.0, 1.0)));
        };
        for (int i = i0; i < i1; ++i) {
            if (!ok[i - i0]) continue;
            cover(dirs[i - i0]);
            for (int k = 0; k < 4 && wholeTexels; ++k) {
                dvec3 w;
                const double u = double(i + (k & 1)) / map.width(), v = double(j + (k >> 1)) / map.height();
                // corners pulled a hair inside the texel (a face edge belongs to one face)
                const double e = 1e-7;
                if (map.toDirection(u + ((k & 1) ? -e : e), v + ((k >> 1) ? -e : e), w) && glm::length(w) > 0) cover(w);
                else cornersOk = false;
            }
        }
        // a run that wraps round a face edge may be wide: then no shared list
        const bool share = spread < 0.5 && cornersOk;
        for (std::size_t k = 0; k < rings.size() && share; ++k) ringCells(rings[k], centre, spread + 1e-9, cells[k]);
        for (int i = i0; i < i1; ++i)
            if (ok[i - i0]) fn(i, dirs[i - i0], share ? cells.data() : nullptr);
    }
}

void quadrature(const std::vector<Ring>& rings, const dvec3& m, Kernel kern, double* out) {
    if (kern.needsRef()) {
        double best = -2.0;
        eachRingTexel(rings.front(), m, [&](std::size_t, double c) { best = std::max(best, c); });
        kern.setRef(best);
    }
    double num[3];
    const double den = quadratureSums(rings, m, kern, num);
    const double scale = kern.kind == FilterKernel::irradiance ? kPiD : 1.0;
    for (int c = 0; c < 3; ++c) out[c] = den > 0 ? scale * num[c] / den : 0.0;
}

// The reference: every texel of the source, one ring.
std::vector<Ring> referenceRings(const Level& all) { return {Ring{&all, 0.0, kPiD}}; }

Status validate(const Image& src, Layout from, const FilterOptions& o) {
    if (src.empty() || src.channels < 3) return makeError("filter: empty source image");
    if (auto s = checkLayoutSize(from, src.width, src.height); !s) return s.error();
    auto bad = [](const char* what, double v) {
        char buf[160];
        std::snprintf(buf, sizeof buf, "filter: %s %.9g is out of range", what, v);
        return makeError(buf);
    };
    switch (o.kernel) {
        case FilterKernel::phong:
            if (!(o.exponent > 0 && std::isfinite(o.exponent))) return bad("exponent (> 0)", o.exponent);
            break;
        case FilterKernel::gauss:
            if (!(o.sharpness > 0 && std::isfinite(o.sharpness))) return bad("sharpness (> 0)", o.sharpness);
            break;
        case FilterKernel::ggx:
            if (!(o.roughness > 0 && o.roughness <= 1)) return bad("roughness (0, 1]", o.roughness);
            break;
        case FilterKernel::irradiance: break;
        case FilterKernel::chrome: {
            if (!(o.sharpness > 0 && std::isfinite(o.sharpness))) return bad("chrome blur sharpness (> 0)", o.sharpness);
            const ChromeOptions& c = o.chrome;
            if (!(c.lightThreshold > 0 && std::isfinite(c.lightThreshold)))
                return bad("chrome light threshold (> 0)", c.lightThreshold);
            if (!(c.horizon.widthDeg > 0 && c.horizon.widthDeg <= 90))
                return bad("chrome horizon width (0, 90] degrees", c.horizon.widthDeg);
            for (double v : {c.horizon.sky[0], c.horizon.sky[1], c.horizon.sky[2], c.horizon.ground[0],
                             c.horizon.ground[1], c.horizon.ground[2]})
                if (!(v >= 0 && std::isfinite(v))) return bad("chrome horizon colour value (>= 0)", v);
            break;
        }
    }
    if (!(o.levelFraction > 0)) return bad("levelFraction", o.levelFraction);
    return okStatus();
}

double seconds(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

struct Plan {
    std::string path = "quadrature";
    int level = 0;
    int rings = 1;
    int subsamples = 1;  // per axis, per output texel
};

// The rings of the fast path (see the top of this file): the first, up to
// kFirstRingWidths kernel widths, over the coarsest pyramid level whose
// largest texel is <= levelFraction of the width; then rings of doubling
// radius, each over the coarsest level whose largest texel is <=
// kRingTexelFraction of the ring's inner radius, up to the support angle.
// Consecutive rings over the same level are merged. levels receives the
// pyramid levels (the rings point into it).
constexpr double kFirstRingWidths = 2.0;
constexpr double kRingTexelFraction = 1.0 / 8.0;

// The source pyramid and its Levels, built on first use (the rings point into it).
//
// Quadrature nodes of coarse levels: a texel of level k >= 1 stands for its
// 4^k level-0 texels, but evaluating the weight at its centre puts a light
// inside it (a sun, a lamp: one hot level-0 texel) at the wrong angle from
// m, a first-order error of ~ (h / 2) |d log W / d theta| in that light's
// contribution (irradiance, level 4 of a 1024 x 512 latlong, h = 0.1 rad:
// ~5% at 45 degrees; measured 2.5% rms on sunrise). So each coarse texel is
// evaluated at its luminance centroid, the direction of
// sum max(Y, 0) Omega w over its level-0 texels: exact for a texel whose
// light is one point, the solid-angle centroid (exact for a linear weight)
// for a uniform one, and in between the light-weighted node. Sums are
// built once, level 0 up, by the pyramid's 2 x 2 blocks (pyramid.cpp).
struct LevelCache {
    const Image* src;
    Layout from;
    const ExecOptions* exec;
    detail::Pyramid pyr;
    std::vector<double> texelRad;  // largest texel of each level
    std::vector<Level> levels;
    std::vector<Level> lit;  // the same with light entries, built on first use
    std::vector<std::vector<dvec3>> centroids;  // per level >= 1 (index k - 1), built on first use
    std::vector<std::vector<dvec3>> nodeCache;  // per level, built on first use
    LevelCache(const Image& s, Layout f, const ExecOptions& e)
        : src(&s), from(f), exec(&e), pyr(detail::buildPyramid(s, f, 30, e)) {
        // largest texels, on first use (level 0's is never needed by pick)
        texelRad.assign(std::size_t(pyr.levels()), -1.0);
        levels.resize(texelRad.size());
        lit.resize(texelRad.size());
        centroids.resize(texelRad.size() > 0 ? texelRad.size() - 1 : 0);
    }
    // the coarsest level whose texels are at most `texel` (level 0 if none);
    // withLights: with light entries (LightSplit; level 0 is its own)
    const Level* pick(double texel, bool withLights = false) {
        std::size_t k = 0;
        while (k + 1 < texelRad.size() && texelRadOf(k + 1) <= texel) ++k;
        const bool split = withLights && k > 0;
        std::vector<Level>& set = split ? lit : levels;
        if (set[k].size() == 0) {
            const LightSplit lights = split ? lightsAt(int(k)) : LightSplit{};
            set[k] = buildLevel(pyr.level(static_cast<int>(k)), from, true, *exec,
                                k > 0 ? &centroidsOf(int(k)) : nullptr, &lights);
            set[k].pyramidLevel = static_cast<int>(k);
        }
        return &set[k];
    }
    int indexOf(const Level* lv) const { return lv->pyramidLevel; }
    // the cache's own (mutable) copy of a level it handed out
    Level& own(const Level* lv) {
        for (std::vector<Level>* set : {&levels, &lit})
            if (lv >= set->data() && lv < set->data() + set->size()) return (*set)[std::size_t(lv - set->data())];
        return levels.front();  // not reached: every ring level comes from pick
    }
    double texelRadOf(std::size_t k) {
        if (texelRad[k] < 0) texelRad[k] = maxTexelRad(pyr.level(static_cast<int>(k)), from);
        return texelRad[k];
    }
    // the quadrature node of every texel of level k (row-major): the
    // centroid (k >= 1, when the texel has light) or the centre direction
    const std::vector<dvec3>& nodes(int k) {
        if (nodeCache.size() < levels.size()) nodeCache.resize(levels.size());
        std::vector<dvec3>& out = nodeCache[std::size_t(k)];
        if (!out.empty()) return out;
        const Image& img = pyr.level(k);
        LayoutMap map(from, img.width, img.height);
        out.assign(std::size_t(img.width) * img.height, dvec3(0, 0, 1));
        const std::vector<dvec3>* cen = k > 0 ? &centroidsOf(k) : nullptr;
        for (int j = 0; j < img.height; ++j)
            for (int i = 0; i < img.width; ++i) {
                const std::size_t q = std::size_t(j) * img.width + i;
                dvec3 w;
                if (cen && glm::length((*cen)[q]) > 0) out[q] = glm::normalize((*cen)[q]);
                else if (map.texelDirection(i, j, w) && glm::length(w) > 0) out[q] = glm::normalize(w);
            }
        return out;
    }
    // Links ring r to the next ring's level (see Ring).
    void linkAncestor(Ring& r, const Level* next) {
        const int k = indexOf(r.level), kn = indexOf(next);
        if (kn <= k) return;
        Level& lv = own(r.level);
        std::vector<double>& a = lv.ancestors[kn];
        if (a.empty()) {
            const std::vector<dvec3>& up = nodes(kn);
            const int d = kn - k, wn = pyr.level(kn).width;
            const std::size_t st = lv.stride();
            a.assign(3 * st, 0.0);
            for (std::size_t t = 0; t < lv.size(); ++t) {
                const int i = lv.index[t] % lv.width, j = lv.index[t] / lv.width;
                const dvec3& w = up[std::size_t(j >> d) * wn + (i >> d)];
                a[t] = w.x, a[st + t] = w.y, a[2 * st + t] = w.z;
            }
        }
        r.ancestor = a.data();
        // a descendant's node and its ancestor's lie within the ancestor texel
        r.ancestorMargin = 2.0 * texelRadOf(std::size_t(kn)) + 1e-9;
    }
    // Light texels: level-0 texels of luminance >= kLightRatio times the
    // probe's mean (at most kMaxLights, the brightest), each kept as its own
    // entry on every coarse level (LightSplit): a light inside a coarse
    // texel is then evaluated where each of its texels is, not at one
    // centroid, which also keeps a light straddling a lobe's horizon (the
    // kink of max(0, c)) right texel by texel. Not for disc layouts (their
    // pyramid drops children without data).
    static constexpr double kLightRatio = 50.0;
    static constexpr std::size_t kMaxLights = 8192;
    std::vector<LightTexel> lights;
    std::vector<int> lightAt;  // level-0 image index of each
    bool lightsFound = false;
    void findLights() {
        lightsFound = true;
        if (detail::isDiscLayout(from)) return;
        const Image& base = *src;
        LayoutMap map(from, base.width, base.height);
        ExecOptions quiet = *exec;
        quiet.progress = nullptr;
        // per-row sums and candidates (rows in parallel, merged in row order)
        std::vector<double> rowSum(std::size_t(base.height), 0.0), rowArea(rowSum.size(), 0.0);
        std::vector<float> rowMax(rowSum.size(), 0.0f);
        const bool latlong = from == Layout::latlong;
        detail::parallelEachRow(base.height, quiet, [&](int j) {
            double sum = 0, area = 0;
            float mx = 0;
            const double rowSr = latlong ? map.texelSolidAngle(0, j) : 0.0;
            for (int i = 0; i < base.width; ++i) {
                const double sr = latlong ? rowSr : map.texelSolidAngle(i, j), y = detail::luminance(base.at(i, j));
                if (!(sr > 0 && std::isfinite(y))) continue;
                sum += y * sr, area += sr, mx = std::max(mx, static_cast<float>(y));
            }
            rowSum[std::size_t(j)] = sum, rowArea[std::size_t(j)] = area, rowMax[std::size_t(j)] = mx;
        });
        double sum = 0, area = 0;
        for (std::size_t j = 0; j < rowSum.size(); ++j) sum += rowSum[j], area += rowArea[j];
        if (!(sum > 0 && area > 0)) return;
        const double threshold = kLightRatio * sum / area;
        std::vector<std::pair<double, int>> hot;
        for (int j = 0; j < base.height; ++j) {
            if (!(rowMax[std::size_t(j)] >= threshold)) continue;
            for (int i = 0; i < base.width; ++i) {
                const double y = detail::luminance(base.at(i, j));
                if (std::isfinite(y) && y >= threshold) hot.push_back({y, j * base.width + i});
            }
        }
        if (hot.size() > kMaxLights) {
            std::nth_element(hot.begin(), hot.begin() + kMaxLights, hot.end(), std::greater<>());
            hot.resize(kMaxLights);
        }
        for (auto [y, index] : hot) {
            const int i = index % base.width, j = index / base.width;
            const float* p = base.at(i, j);
            dvec3 w;
            const double sr = map.texelSolidAngle(i, j);
            if (!(sr > 0) || !map.texelDirection(i, j, w) || !std::isfinite(p[0]) || !std::isfinite(p[1]) ||
                !std::isfinite(p[2]))
                continue;
            lights.push_back({glm::normalize(w), sr, {p[0], p[1], p[2]}});
            lightAt.push_back(index);
        }
    }
    LightSplit lightsAt(int k) {
        if (!lightsFound) findLights();
        LightSplit split;
        const int W0 = src->width, Wk = pyr.level(k).width;
        for (std::size_t q = 0; q < lights.size(); ++q) {
            const int i = lightAt[q] % W0, j = lightAt[q] / W0;
            split.byTexel[(j >> k) * Wk + (i >> k)].push_back(lights[q]);
        }
        return split;
    }
    // Level k's centroid sums, built on first use from the finest level
    // already built below it (or level 0) by 2^d x 2^d blocks: levels no ring
    // uses are never stored (level 1 of a 1024 x 512 probe is 3 MB of fresh
    // memory, ~8 ms of page faults on the project VM).
    const std::vector<dvec3>& centroidsOf(int k) {
        std::vector<dvec3>& out = centroids[std::size_t(k) - 1];
        if (out.empty()) buildCentroids(k, out);
        return out;
    }
    void buildCentroids(int k, std::vector<dvec3>& out) {
        const Image& base = *src;
        int from0 = k - 1;
        while (from0 >= 1 && centroids[std::size_t(from0) - 1].empty()) --from0;
        const int d = k - from0, B = 1 << d;
        const Image& lk = pyr.level(k);
        out.assign(std::size_t(lk.width) * lk.height, dvec3(0.0));
        ExecOptions quiet = *exec;
        quiet.progress = nullptr;
        if (from0 >= 1) {
            const std::vector<dvec3>& prev = centroids[std::size_t(from0) - 1];
            const int W = pyr.level(from0).width;
            detail::parallelEachRow(lk.height, quiet, [&](int J) {
                dvec3* row = out.data() + std::size_t(J) * lk.width;
                for (int b = 0; b < B; ++b) {
                    const dvec3* fine = prev.data() + std::size_t(J * B + b) * W;
                    for (int I = 0; I < lk.width; ++I)
                        for (int a = 0; a < B; ++a) row[I] += fine[I * B + a];
                }
            });
            return;
        }
        // from level 0 (no level-0 buffer: page faults cost more than the
        // arithmetic); latlong separable: per-column sin / cos of the
        // longitude, per-row of the latitude and the row's solid angle
        // (maps.h latlongToDir)
        LayoutMap map(from, base.width, base.height);
        std::vector<double> sl, cl;
        const bool latlong = from == Layout::latlong;
        if (latlong) {
            sl.resize(std::size_t(base.width)), cl.resize(sl.size());
            for (int i = 0; i < base.width; ++i) {
                const double lambda = 2.0 * kPiD * (0.5 - (i + 0.5) / base.width);
                sl[std::size_t(i)] = std::sin(lambda), cl[std::size_t(i)] = std::cos(lambda);
            }
        }
        detail::parallelEachRow(lk.height, quiet, [&](int J) {
            dvec3* row = out.data() + std::size_t(J) * lk.width;
            for (int b = 0; b < B; ++b) {
                const int j = J * B + b;
                const double beta = kPiD * (0.5 - (j + 0.5) / base.height);
                const double srRow = latlong ? map.texelSolidAngle(0, j) : 0.0;
                const double sb = std::sin(beta), cb = std::cos(beta);
                for (int I = 0; I < lk.width; ++I)
                    for (int a = 0; a < B; ++a) {
                        const int i = I * B + a;
                        const double y = detail::luminance(base.at(i, j));
                        if (!(std::isfinite(y) && y > 0)) continue;
                        if (latlong) {
                            row[I] += (y * srRow) * dvec3(sl[std::size_t(i)] * cb, sb, cl[std::size_t(i)] * cb);
                            continue;
                        }
                        const double sr = map.texelSolidAngle(i, j);
                        dvec3 w;
                        if (!(sr > 0) || !map.texelDirection(i, j, w)) continue;
                        row[I] += (y * sr) * glm::normalize(w);
                    }
            }
        });
    }

};

// Rings: the first, [0, firstOuter], over the level of firstTexel, then
// doubling radii over levels of kRingTexelFraction of the inner radius.
// openEnd: the weight is exactly 0 beyond `support` (Ring::testOuter).
// lights: over levels with light entries (LevelCache::lightsAt).
std::vector<Ring> fastRingsAt(LevelCache& cache, double firstTexel, double firstOuter, double support,
                              bool openEnd = false, bool lights = false) {
    std::vector<Ring> rings;
    double inner = 0.0, outer = std::min(support, firstOuter);
    rings.push_back({cache.pick(firstTexel, lights), 0.0, outer});
    while (outer < support) {
        inner = outer;
        outer = std::min(support, 2.0 * inner);
        const Level* lv = cache.pick(std::max(firstTexel, kRingTexelFraction * inner), lights);
        if (lv == rings.back().level) rings.back().outer = outer;
        else rings.push_back({lv, inner, outer});
    }
    for (std::size_t k = 0; k + 1 < rings.size(); ++k) cache.linkAncestor(rings[k], rings[k + 1].level);
    if (openEnd) {
        // weight nodes lie within their texel of the membership node
        rings.back().testOuter = false;
        rings.back().ancestorMargin = 2.0 * cache.texelRadOf(std::size_t(cache.indexOf(rings.back().level))) + 1e-9;
    }
    return rings;
}

// Whether the kernel's weight is exactly 0 beyond its support angle: the
// max(0, c) kernels when the support is the hemisphere.
bool vanishesBeyond(const FilterOptions& o, double support) {
    return o.kernel != FilterKernel::gauss && o.kernel != FilterKernel::chrome && support >= 0.5 * kPiD - 1e-12;
}

std::vector<Ring> fastRings(LevelCache& cache, double width, double support, const FilterOptions& o) {
    return fastRingsAt(cache, o.levelFraction * width, kFirstRingWidths * width, support, vanishesBeyond(o, support),
                       true);
}

// The split ggx path (see the top of this file): core radius R0 in kernel
// widths and its level (largest texel as a fraction of the width), grid
// spacing of a band split at R as a fraction of R, a band's level as a
// fraction of R, and the largest split radius.
constexpr double kCoreWidths = 2.0;
constexpr double kCoreLevelFraction = 1.0 / 3.0;
constexpr double kBandGridFraction = 1.0 / 6.0;
constexpr double kBandLevelFraction = 1.0 / 4.0;
constexpr double kMaxSplitRad = 0.7;
// (Until the quadrature nodes became luminance centroids and the rings an
// exact partition (LevelCache, Ring), probes with a compact light holding
// >= 10% of the luminance kept the rings: next to a point light the bands
// erred by 1-5% at chain levels 1-2. Now every probe takes the split:
// studio 0.62% / 0.56%, night 0.35% / 0.59%, sunrise 0.26% / 0.55%.)

// One smooth part of the split: its sums (r, g, b numerators and the
// denominator) on a cube of face nc, stored by face (dirToFace's index and
// plane coordinates) with a one-texel border on every side that holds the
// bilinear value across the face edge (what CubeSampler::fetchAcross
// returns), so a bilinear read is one face lookup for all parts and four
// taps, never an edge case.
struct PartGrid {
    int n = 0;
    std::vector<float> v;  // [face][n + 2 rows][n + 2 columns][4]
    float* at(int f, int i, int j) { return &v[((std::size_t(f) * (n + 2) + (j + 1)) * (n + 2) + (i + 1)) * 4]; }
    const float* at(int f, int i, int j) const {
        return &v[((std::size_t(f) * (n + 2) + (j + 1)) * (n + 2) + (i + 1)) * 4];
    }
    // acc[0..3] += the bilinear value at face-plane point (a, b) of face f
    void read(int f, double a, double b, double* acc) const {
        const double x = (a + 1.0) * 0.5 * n - 0.5, y = (b + 1.0) * 0.5 * n - 0.5;
        const int i0 = std::clamp(detail::floorToInt(x), -1, n - 1), j0 = std::clamp(detail::floorToInt(y), -1, n - 1);
        const double fx = x - i0, fy = y - j0;
        const float* p0 = at(f, i0, j0);
        const float* p1 = p0 + std::size_t(n + 2) * 4;  // the row below
        const double w00 = (1 - fx) * (1 - fy), w10 = fx * (1 - fy), w01 = (1 - fx) * fy, w11 = fx * fy;
        for (int c = 0; c < 4; ++c) acc[c] += w00 * p0[c] + w10 * p0[4 + c] + w01 * p1[c] + w11 * p1[4 + c];
    }
};

PartGrid coarseSums(const std::vector<Ring>& rings, const Kernel& kern, int nc, const ExecOptions& exec) {
    Image sums(nc, 6 * nc, 4, 0.0f);
    LayoutMap coarse(Layout::vstrip, nc, 6 * nc);
    ExecOptions quiet = exec;
    quiet.progress = nullptr;
    detail::parallelEachRow(6 * nc, quiet, [&](int j) {
        eachRowTexelWithCells(coarse, j, rings, [&](int i, const dvec3& m, const std::vector<int>* cells) {
            double num[3];
            float* p = sums.at(i, j);
            p[3] = static_cast<float>(quadratureSums(rings, m, kern, num, cells));
            for (int c = 0; c < 3; ++c) p[c] = static_cast<float>(num[c]);
        });
    });
    const detail::CubeSampler cs(sums, Layout::vstrip);
    PartGrid grid;
    grid.n = nc;
    grid.v.assign(std::size_t(6) * (nc + 2) * (nc + 2) * 4, 0.0f);
    for (int f = 0; f < 6; ++f)
        for (int j = -1; j <= nc; ++j)
            for (int i = -1; i <= nc; ++i) {
                float* out = grid.at(f, i, j);
                if (i >= 0 && i < nc && j >= 0 && j < nc) {
                    std::memcpy(out, cs.texel(f, i, j), 4 * sizeof(float));
                    continue;
                }
                // beyond the edge: bilinear on the neighbouring face at the
                // virtual texel centre's direction, taps clamped to that face
                double a, b;
                const int g = detail::dirToFace(detail::faceToDir(f, 2.0 * (i + 0.5) / nc - 1.0, 2.0 * (j + 0.5) / nc - 1.0), a, b);
                const double x = std::clamp((a + 1) * 0.5 * nc - 0.5, 0.0, nc - 1.0);
                const double y = std::clamp((b + 1) * 0.5 * nc - 0.5, 0.0, nc - 1.0);
                const int i0 = std::min(detail::floorToInt(x), std::max(nc - 2, 0));
                const int j0 = std::min(detail::floorToInt(y), std::max(nc - 2, 0));
                const int i1 = std::min(i0 + 1, nc - 1), j1 = std::min(j0 + 1, nc - 1);
                const double fx = x - i0, fy = y - j0;
                const float* p[4] = {cs.texel(g, i0, j0), cs.texel(g, i1, j0), cs.texel(g, i0, j1), cs.texel(g, i1, j1)};
                const double wt[4] = {(1 - fx) * (1 - fy), fx * (1 - fy), (1 - fx) * fy, fx * fy};
                for (int c = 0; c < 4; ++c)
                    out[c] = static_cast<float>(wt[0] * p[0][c] + wt[1] * p[1][c] + wt[2] * p[2][c] + wt[3] * p[3][c]);
            }
    return grid;
}

int coarseFace(double spacingRad) { return std::max(2, static_cast<int>(std::ceil(2.0 / spacingRad))); }

// The split (see the top of this file). A band whose grid (R / 6) would be
// finer than 2 output texels is cheaper at the output texels themselves, so
// it is summed there ("near" parts, with the core); the rest on coarse
// grids. sub > 1: the output texels hold texel averages (sub x sub
// sub-samples, referenceSubsamples) of the core and of the near bands
// narrower than 4 output texels; wider parts vary too slowly across a
// texel to need them (the centre errs by ~ (h / R)^2 / 24 of the part's
// curvature, R >= 4 h: < 0.3%; at 2 h the rms error of ggx 0.125 at 128^2
// rose from 0.05% to 0.12% on forest, 0.21% to 0.37% night, for 1.45x
// less time).
constexpr double kNearAverage = 4.0;
Image filterSplit(LevelCache& cache, const LayoutMap& outMap, int outChannels, const FilterOptions& o, double width,
                  double outTexelRad, int sub, Plan& plan) {
    const double support = std::acos(std::clamp(supportCos(o), -1.0, 1.0));
    double split = kCoreWidths * width;
    // parts summed at each output texel: rings[first, first + count)
    struct NearPart {
        Kernel kern;
        std::size_t first, count;
        bool average;  // texel average (sub x sub)
    };
    std::vector<Ring> perTexel = fastRingsAt(cache, kCoreLevelFraction * width, split, std::min(split, support));
    std::vector<NearPart> nearParts{{splitKernel(o, split, split, KernelPart::core), 0, perTexel.size(), true}};
    plan.path = "split";
    plan.level = cache.indexOf(perTexel.front().level);
    plan.rings = static_cast<int>(perTexel.size());
    if (sub > 1) plan.subsamples = sub;
    std::vector<PartGrid> parts;
    // a part over rings from level texel t, first ring to fo, out to sup; near
    // parts over the levels with light entries (LevelCache::lightsAt: ggx 0.2
    // at 32^2 on studio 0.65% -> 0.35% rms; on the coarse grids they made
    // the bands worse, and the core gains nothing)
    auto add = [&](double t, double fo, double sup, const Kernel& kern, double radius, double spacing) {
        const bool coarse = spacing >= 2.0 * outTexelRad;
        const std::vector<Ring> rings = fastRingsAt(cache, t, fo, sup, false, !coarse);
        plan.rings += static_cast<int>(rings.size());
        if (coarse) {
            parts.push_back(coarseSums(rings, kern, coarseFace(spacing), o.exec));
            return;
        }
        nearParts.push_back({kern, perTexel.size(), rings.size(), sub > 1 && radius < kNearAverage * outTexelRad});
        perTexel.insert(perTexel.end(), rings.begin(), rings.end());
    };
    // bands T(R) - T(2R) while 2R <= kMaxSplitRad and the band's grid has
    // more than 2 texels a face, then the tail T(R)
    while (2.0 * split <= std::min(kMaxSplitRad, support) && coarseFace(2.0 * split * kBandGridFraction) > 2) {
        add(split * kBandLevelFraction, 2.0 * split, 2.0 * split,
            splitKernel(o, split, 2.0 * split, KernelPart::band), split, split * kBandGridFraction);
        split *= 2.0;
    }
    add(split * kBandLevelFraction, split, support, splitKernel(o, split, split, KernelPart::tail),
        split, split * kBandGridFraction);
    const bool averaging = sub > 1;
    Image dst(outMap.width(), outMap.height(), outChannels);
    detail::parallelEachRow(dst.height, o.exec, [&](int j) {
        auto each = [&](int i, const dvec3& m, const std::vector<int>* cells) {
            // sums: r, g, b numerators and the denominator, near parts then grids
            double sums[4] = {0, 0, 0, 0};
            for (const NearPart& np : nearParts) {
                const std::span<const Ring> rings(perTexel.data() + np.first, np.count);
                const std::vector<int>* c = cells ? cells + np.first : nullptr;
                double num[3];
                if (!np.average) {
                    sums[3] += quadratureSums(rings, m, np.kern, num, c);
                    for (int k = 0; k < 3; ++k) sums[k] += num[k];
                    continue;
                }
                // the texel average of the part's sums (its denominator too:
                // the ratio of averages keeps the energy)
                double acc[4] = {0, 0, 0, 0}, jsum = 0;
                for (int bb = 0; bb < sub; ++bb)
                    for (int aa = 0; aa < sub; ++aa) {
                        const double u = (i + (aa + 0.5) / sub) / outMap.width();
                        const double v = (j + (bb + 0.5) / sub) / outMap.height();
                        dvec3 w;
                        if (!outMap.toDirection(u, v, w)) continue;
                        const double jw = outMap.jacobian(u, v);
                        if (!(jw > 0)) continue;
                        acc[3] += jw * quadratureSums(rings, glm::normalize(w), np.kern, num, c);
                        for (int k = 0; k < 3; ++k) acc[k] += jw * num[k];
                        jsum += jw;
                    }
                if (jsum > 0)
                    for (int k = 0; k < 4; ++k) sums[k] += acc[k] / jsum;
            }
            double a, b;
            const int f = detail::dirToFace(m, a, b);
            for (const PartGrid& part : parts) part.read(f, a, b, sums);
            const double* num = sums;
            const double den = sums[3];
            float* p = dst.at(i, j);
            for (int c = 0; c < 3; ++c) p[c] = den > 0 ? static_cast<float>(std::max(0.0, num[c] / den)) : 0.0f;
            if (dst.channels == 4) p[3] = 1.0f;
        };
        eachRowTexelWithCells(outMap, j, perTexel, each, averaging);
    });
    return dst;
}

// The zero-width limit (a kernel narrower than the output texel): the area
// average of every downsampled texel, no single-tap shortcut over smooth
// source (ConvertOptions::smoothSingleTap; with it, ggx 0.07 at 128^2 from
// a 1024 x 512 probe erred by 2-5% rms from the area average, 24% max).
ConvertOptions zeroWidthConvertOptions(const ExecOptions& exec) {
    ConvertOptions co;
    co.exec = exec;
    co.smoothSingleTap = 1.0;
    return co;
}

// The texel average the report measures against (CONVENTIONS.md: a texel
// holds the filtered function averaged over it): the centre value when the
// kernel is at least 2 mean output texels wide (the average then differs
// from it by ~ (h / w)^2 / 24 of the curvature term), else the average over
// sub x sub sub-texels of spacing <= w / 2 (at most 4 x 4).
int referenceSubsamples(double widthRad, double texelRad) {
    if (widthRad >= 2.0 * texelRad) return 1;
    return std::clamp(static_cast<int>(std::ceil(2.0 * texelRad / widthRad)), 2, 4);
}

double meanTexelRad(const LayoutMap& map) {
    long long valid = 0;
    if (!hasEmptyTexels(map.layout())) {  // every texel holds data (cubes, latlong, octahedral)
        valid = static_cast<long long>(map.width()) * map.height();
    } else {
        for (int j = 0; j < map.height(); ++j)
            for (int i = 0; i < map.width(); ++i) valid += map.texelValid(i, j) ? 1 : 0;
    }
    return std::sqrt(4.0 * kPiD / static_cast<double>(std::max<long long>(valid, 1)));
}

// The average of f (f(w, rgb): 3 values at unit direction w) over output
// texel (i, j): sub x sub midpoints weighted by the layout's Jacobian.
template <class Fn>
void texelAverage(const LayoutMap& out, int i, int j, int sub, Fn&& f, double* rgb) {
    double num[3] = {0, 0, 0}, den = 0;
    for (int b = 0; b < sub; ++b)
        for (int a = 0; a < sub; ++a) {
            const double u = (i + (a + 0.5) / sub) / out.width(), v = (j + (b + 0.5) / sub) / out.height();
            dvec3 w;
            if (!out.toDirection(u, v, w)) continue;
            const double jw = out.jacobian(u, v);
            if (!(jw > 0)) continue;
            double value[3];
            f(glm::normalize(w), value);
            for (int c = 0; c < 3; ++c) num[c] += jw * value[c];
            den += jw;
        }
    for (int c = 0; c < 3; ++c) rgb[c] = den > 0 ? num[c] / den : 0.0;
}

// The quadrature averaged over output texel (i, j).
void quadratureTexelAverage(const std::vector<Ring>& rings, const LayoutMap& out, int i, int j, int sub,
                            const Kernel& kern, double* rgb) {
    texelAverage(out, i, j, sub, [&](const dvec3& w, double* f) { quadrature(rings, w, kern, f); }, rgb);
}

// shared: the source's pyramid cache (fast method; null = a local one), so
// the levels of a mip chain build it once.
Result<Image> filterImpl(const Image& src, Layout from, Layout to, long long n, const FilterOptions& o, Plan& plan,
                         LevelCache* shared = nullptr) {
    if (auto s = validate(src, from, o); !s) return s.error();
    if (n == 0) n = defaultSizeParameter(from, src.width, src.height, to);
    auto size = layoutImageSize(to, n);
    if (!size) return size.error();
    LayoutMap outMap(to, size->width, size->height);
    const double width = filterKernelWidthRad(o);
    const double outTexelRad = meanTexelRad(outMap);
    if (o.method == FilterMethod::fast) {
        // kernel narrower than the output texel (mean angular size): area average
        if (width < outTexelRad) {
            plan.path = "convert";
            return convert(src, from, to, n, zeroWidthConvertOptions(o.exec));
        }
    }
    if (o.method == FilterMethod::fast && o.kernel == FilterKernel::ggx && kCoreWidths * width <= kMaxSplitRad) {
        std::optional<LevelCache> local;
        LevelCache& cache = shared ? *shared : local.emplace(src, from, o.exec);
        return filterSplit(cache, outMap, hasEmptyTexels(to) ? 4 : 3, o, width, outTexelRad,
                           referenceSubsamples(width, outTexelRad), plan);
    }
    std::vector<Level> levels;
    std::optional<LevelCache> local;
    std::vector<Ring> rings;
    const Kernel kern = makeKernel(o);
    if (o.method == FilterMethod::fast) {
        const double support = std::acos(std::clamp(supportCos(o), -1.0, 1.0));
        LevelCache& cache = shared ? *shared : local.emplace(src, from, o.exec);
        rings = fastRings(cache, width, support, o);
        plan.level = cache.indexOf(rings.front().level);
        plan.rings = static_cast<int>(rings.size());
    } else {
        levels.push_back(buildLevel(src, from, false, o.exec));
        rings = referenceRings(levels.front());
    }
    // a kernel under 2 output texels wide: texel averages (referenceSubsamples)
    const int sub = referenceSubsamples(width, outTexelRad);
    if (sub > 1) plan.subsamples = sub;
    Image dst(size->width, size->height, hasEmptyTexels(to) ? 4 : 3);
    detail::parallelEachRow(size->height, o.exec, [&](int j) {
        for (int i = 0; i < size->width; ++i) {
            dvec3 m;
            float* p = dst.at(i, j);
            if (!outMap.texelValid(i, j) || !outMap.texelDirection(i, j, m)) continue;
            double v[3];
            if (sub == 1) quadrature(rings, glm::normalize(m), kern, v);
            else quadratureTexelAverage(rings, outMap, i, j, sub, kern, v);
            for (int c = 0; c < 3; ++c) p[c] = static_cast<float>(v[c]);
            if (dst.channels == 4) p[3] = 1.0f;
        }
    });
    return dst;
}

FilterReport startReport(const FilterOptions& opt, const Plan& plan, double filterSeconds) {
    FilterReport rep;
    rep.kernel = opt.kernel;
    rep.method = opt.method;
    rep.path = plan.path;
    rep.level = plan.level;
    rep.rings = plan.rings;
    rep.seconds = filterSeconds;
    return rep;
}

// Relative RGB errors of img at `directions` random valid texels (fixed
// seed) against ref(i, j, m, rgb); fills the error fields of rep.
template <class RefFn>
void measure(const Image& img, Layout to, int directions, FilterReport& rep, RefFn&& ref) {
    const auto t1 = std::chrono::steady_clock::now();
    LayoutMap outMap(to, img.width, img.height);
    std::mt19937_64 rng(0x1b1f17e5ULL);
    std::uniform_int_distribution<int> ui(0, img.width - 1), uj(0, img.height - 1);
    double sum2 = 0;
    int got = 0;
    for (int tries = 0; got < directions && tries < directions * 1000; ++tries) {
        int i = ui(rng), j = uj(rng);
        dvec3 m;
        if (!outMap.texelValid(i, j) || !outMap.texelDirection(i, j, m)) continue;
        double want[3];
        ref(i, j, glm::normalize(m), want);
        const float* p = img.at(i, j);
        double dn = 0, rn = 0;
        for (int c = 0; c < 3; ++c) {
            dn += (p[c] - want[c]) * (p[c] - want[c]);
            rn += want[c] * want[c];
        }
        const double rel = rn > 0 ? std::sqrt(dn / rn) : (dn > 0 ? 1.0 : 0.0);
        sum2 += rel * rel;
        rep.maxRelError = std::max(rep.maxRelError, rel);
        ++got;
    }
    rep.directions = got;
    rep.rmsRelError = got > 0 ? std::sqrt(sum2 / got) : 0.0;
    rep.referenceSeconds = seconds(t1);
}

// The area average of the bilinear source over output texel (i, j): a
// 16 x 16 midpoint rule weighted by the output layout's Jacobian.
void bilinearTexelAverage(const Image& src, Layout from, const LayoutMap& out, int i, int j, double* rgb) {
    // sub-samples at most half a mean source texel apart, at least 16 x 16
    // and at most 128 x 128 (a 16^2 cube texel from a 1024 x 512 latlong
    // spans ~24 source texels: a fixed 16 x 16 grid aliased the reference)
    const LayoutMap in(from, src.width, src.height);
    const double ratio = meanTexelRad(out) / meanTexelRad(in);
    const int grid = std::clamp(static_cast<int>(std::ceil(2.0 * ratio)), 16, 128);
    texelAverage(
        out, i, j, grid,
        [&](const dvec3& w, double* v) {
            float L[3];
            sampleBilinear(src, from, w, L);
            for (int c = 0; c < 3; ++c) v[c] = L[c];
        },
        rgb);
}

}  // namespace

std::optional<FilterKernel> parseFilterKernel(std::string_view s) {
    if (s == "phong") return FilterKernel::phong;
    if (s == "gauss") return FilterKernel::gauss;
    if (s == "ggx") return FilterKernel::ggx;
    if (s == "irradiance") return FilterKernel::irradiance;
    if (s == "chrome") return FilterKernel::chrome;
    return std::nullopt;
}
const char* filterKernelName(FilterKernel k) {
    switch (k) {
        case FilterKernel::phong: return "phong";
        case FilterKernel::gauss: return "gauss";
        case FilterKernel::ggx: return "ggx";
        case FilterKernel::irradiance: return "irradiance";
        case FilterKernel::chrome: return "chrome";
    }
    return "?";
}
std::optional<FilterMethod> parseFilterMethod(std::string_view s) {
    if (s == "fast") return FilterMethod::fast;
    if (s == "reference") return FilterMethod::reference;
    return std::nullopt;
}
const char* filterMethodName(FilterMethod m) { return m == FilterMethod::fast ? "fast" : "reference"; }

double filterKernelWidthRad(const FilterOptions& o) {
    switch (o.kernel) {
        case FilterKernel::phong: return 1.0 / std::sqrt(o.exponent);
        case FilterKernel::gauss:
        case FilterKernel::chrome: return 1.0 / std::sqrt(o.sharpness);
        case FilterKernel::ggx: return 2.0 * o.roughness * o.roughness * std::sqrt(std::sqrt(2.0) - 1.0);
        case FilterKernel::irradiance: return 1.0;
    }
    return 1.0;
}

std::string filterParameterText(const FilterOptions& o) {
    char buf[64] = "";
    switch (o.kernel) {
        case FilterKernel::phong: std::snprintf(buf, sizeof buf, "e=%.9g", o.exponent); break;
        case FilterKernel::gauss: std::snprintf(buf, sizeof buf, "k=%.9g", o.sharpness); break;
        case FilterKernel::ggx: std::snprintf(buf, sizeof buf, "p=%.9g", o.roughness); break;
        case FilterKernel::irradiance: break;
        case FilterKernel::chrome: {
            const ChromeHorizon& h = o.chrome.horizon;
            std::snprintf(buf, sizeof buf, "k=%.9g threshold=%.9g", o.sharpness, o.chrome.lightThreshold);
            std::string text = buf;
            if (h.sky != h.ground || h.sky != std::array<double, 3>{0, 0, 0}) {
                char more[160];
                std::snprintf(more, sizeof more, " sky=%g,%g,%g ground=%g,%g,%g width=%g", h.sky[0], h.sky[1], h.sky[2],
                              h.ground[0], h.ground[1], h.ground[2], h.widthDeg);
                text += more;
            }
            return text;
        }
    }
    return buf;
}

std::string FilterReport::toJson() const {
    char buf[512];
    std::snprintf(buf, sizeof buf,
                  "{\"kernel\": \"%s\", \"rms_rel_error\": %.6g, \"max_rel_error\": %.6g, \"directions\": %d, "
                  "\"seconds\": %.6g, \"method\": \"%s\", \"path\": \"%s\", \"level\": %d, "
                  "\"reference_seconds\": %.6g, \"rings\": %d",
                  filterKernelName(kernel), rmsRelError, maxRelError, directions, seconds, filterMethodName(method),
                  path.c_str(), level, referenceSeconds, rings);
    std::string json = buf;
    if (!reference.empty()) json += ", \"reference\": \"" + reference + "\"";
    if (mipLevel >= 0) {
        std::snprintf(buf, sizeof buf, ", \"mip_level\": %d, \"roughness\": %.9g, \"parameter\": \"%s\"", mipLevel,
                      roughness, parameter.c_str());
        json += buf;
    }
    return json + "}";
}

Status filterReferenceAt(const Image& src, Layout from, const dvec3& m, const FilterOptions& opt, double* rgb) {
    if (auto s = validate(src, from, opt); !s) return s;
    const Level all = buildLevel(src, from, false, opt.exec);
    quadrature(referenceRings(all), glm::normalize(m), makeKernel(opt), rgb);
    return okStatus();
}

// ---- chrome -----------------------------------------------------------------

std::array<double, 3> chromeHorizonRadiance(const ChromeHorizon& h, const dvec3& w) {
    const double y = glm::length(w) > 0 ? w.y / glm::length(w) : 0.0;
    const double t = std::clamp(0.5 + 0.5 * y / std::sin(h.widthDeg * kPiD / 180.0), 0.0, 1.0);
    const double s = t * t * (3.0 - 2.0 * t);
    return {h.ground[0] + (h.sky[0] - h.ground[0]) * s, h.ground[1] + (h.sky[1] - h.ground[1]) * s,
            h.ground[2] + (h.sky[2] - h.ground[2]) * s};
}

Result<Image> chromeLights(const Image& src, Layout from, double threshold, double* energyFraction) {
    if (src.empty() || src.channels < 3) return makeError("filter: empty source image");
    if (auto s = checkLayoutSize(from, src.width, src.height); !s) return s.error();
    if (!(threshold > 0 && std::isfinite(threshold))) return makeError("filter: chrome light threshold must be > 0");
    LayoutMap map(from, src.width, src.height);
    using detail::luminance;
    auto usable = [](const float* p) { return std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]); };
    double total = 0, area = 0;
    for (int j = 0; j < src.height; ++j)
        for (int i = 0; i < src.width; ++i) {
            const double sr = map.texelSolidAngle(i, j);
            if (!(sr > 0) || !usable(src.at(i, j))) continue;
            total += sr * luminance(src.at(i, j));
            area += sr;
        }
    const double cut = threshold * (area > 0 ? total / area : 0.0);
    Image lights(src.width, src.height, src.channels, 0.0f);
    double kept = 0;
    for (int j = 0; j < src.height; ++j)
        for (int i = 0; i < src.width; ++i) {
            const float* p = src.at(i, j);
            const double sr = map.texelSolidAngle(i, j);
            if (src.channels == 4) lights.at(i, j)[3] = p[3];
            if (!(sr > 0) || !usable(p) || !(luminance(p) >= cut) || !(cut > 0)) continue;
            std::copy_n(p, 3, lights.at(i, j));
            kept += sr * luminance(p);
        }
    if (energyFraction) *energyFraction = total > 0 ? kept / total : 0.0;
    return lights;
}

namespace {

// The chrome kernel: the lights, blurred by the normalised vMF lobe, plus
// the horizon gradient at each texel centre (see filter.h). The lights are
// few (texels >= threshold x mean), so the blur is the exact sum over them
// at full resolution, with the lobe's analytic normalisation
//     B(m) = sum_s L_s Omega_s k / (2 pi (1 - exp(-2k))) exp(k (m.w_s - 1)),
// whose integral over the sphere is exactly the lights' energy sum L_s Omega_s
// (a pyramid level would move a hot texel by up to half a coarse texel,
// a relative error of k sin(theta) h / 2 in the lobe's tail). Cost: output
// texels x light texels.
Result<FilterResult> filterChrome(const Image& src, Layout from, Layout to, long long n, const FilterOptions& opt,
                                  bool report, int directions) {
    if (auto s = validate(src, from, opt); !s) return s.error();
    const auto t0 = std::chrono::steady_clock::now();
    auto lights = chromeLights(src, from, opt.chrome.lightThreshold);
    if (!lights) return lights.error();
    if (n == 0) n = defaultSizeParameter(from, src.width, src.height, to);
    auto size = layoutImageSize(to, n);
    if (!size) return size.error();
    struct Light {
        dvec3 w;
        double rgbSr[3];
    };
    std::vector<Light> list;
    LayoutMap srcMap(from, lights->width, lights->height);
    for (int j = 0; j < lights->height; ++j)
        for (int i = 0; i < lights->width; ++i) {
            const float* p = lights->at(i, j);
            const double sr = srcMap.texelSolidAngle(i, j);
            dvec3 w;
            if (!(p[0] > 0 || p[1] > 0 || p[2] > 0) || !(sr > 0) || !srcMap.texelDirection(i, j, w)) continue;
            list.push_back({glm::normalize(w), {p[0] * sr, p[1] * sr, p[2] * sr}});
        }
    const double k = opt.sharpness, norm = k / (2.0 * kPiD * -std::expm1(-2.0 * k));
    Image img(size->width, size->height, hasEmptyTexels(to) ? 4 : 3);
    LayoutMap map(to, img.width, img.height);
    detail::parallelEachRow(img.height, opt.exec, [&](int j) {
        for (int i = 0; i < img.width; ++i) {
            dvec3 m;
            if (!map.texelValid(i, j) || !map.texelDirection(i, j, m)) continue;
            m = glm::normalize(m);
            double sum[3] = {0, 0, 0};
            for (const Light& l : list) {
                const double w = std::exp(k * (glm::dot(m, l.w) - 1.0));
                for (int c = 0; c < 3; ++c) sum[c] += w * l.rgbSr[c];
            }
            const std::array<double, 3> g = chromeHorizonRadiance(opt.chrome.horizon, m);
            float* p = img.at(i, j);
            for (int c = 0; c < 3; ++c) p[c] = static_cast<float>(norm * sum[c] + g[c]);
            if (img.channels == 4) p[3] = 1.0f;
        }
    });
    FilterResult r{std::move(img), std::nullopt};
    if (!report) return r;
    Plan plan;
    plan.path = "lights";
    FilterReport rep = startReport(opt, plan, seconds(t0));
    // against the reference quadrature of the same blur over every texel of
    // the lights image (discrete normalisation), plus the same gradient
    FilterOptions blur = opt;
    blur.kernel = FilterKernel::gauss;
    const Level all = buildLevel(*lights, from, false, opt.exec);
    const std::vector<Ring> reference = referenceRings(all);
    const Kernel kern = makeKernel(blur);
    measure(r.image, to, directions, rep, [&](int, int, const dvec3& m, double* ref) {
        quadrature(reference, m, kern, ref);
        const std::array<double, 3> g = chromeHorizonRadiance(opt.chrome.horizon, m);
        for (int c = 0; c < 3; ++c) ref[c] += g[c];
    });
    r.report = rep;
    return r;
}

}  // namespace

Result<Image> filterProbe(const Image& src, Layout from, Layout to, long long n, const FilterOptions& opt) {
    if (opt.kernel == FilterKernel::chrome) {
        auto r = filterProbeMeasured(src, from, to, n, opt, false);
        if (!r) return r.error();
        return std::move(r->image);
    }
    Plan plan;
    return filterImpl(src, from, to, n, opt, plan);
}

namespace {

Result<FilterResult> measuredImpl(const Image& src, Layout from, Layout to, long long n, const FilterOptions& opt,
                                  bool report, int directions, LevelCache* cache) {
    Plan plan;
    const auto t0 = std::chrono::steady_clock::now();
    auto img = filterImpl(src, from, to, n, opt, plan, cache);
    if (!img) return img.error();
    FilterResult r{std::move(img).value(), std::nullopt};
    if (!report) return r;
    FilterReport rep = startReport(opt, plan, seconds(t0));
    const LayoutMap outMap(to, r.image.width, r.image.height);
    if (plan.path == "convert") {
        // the kernel is narrower than an output texel: its zero-width limit
        rep.reference = "area average (zero-width limit)";
        measure(r.image, to, directions, rep, [&](int i, int j, const dvec3&, double* ref) {
            bilinearTexelAverage(src, from, outMap, i, j, ref);
        });
        r.report = rep;
        return r;
    }
    const Level all = buildLevel(src, from, false, opt.exec);
    const std::vector<Ring> reference = referenceRings(all);
    const Kernel kern = makeKernel(opt);
    const int sub = referenceSubsamples(filterKernelWidthRad(opt), meanTexelRad(outMap));
    rep.reference = sub == 1 ? "quadrature at texel centres" : "texel average of the quadrature, " +
                                                                   std::to_string(sub) + "x" + std::to_string(sub);
    measure(r.image, to, directions, rep, [&](int i, int j, const dvec3& m, double* ref) {
        if (sub == 1) quadrature(reference, m, kern, ref);
        else quadratureTexelAverage(reference, outMap, i, j, sub, kern, ref);
    });
    r.report = rep;
    return r;
}

}  // namespace

Result<FilterResult> filterProbeMeasured(const Image& src, Layout from, Layout to, long long n,
                                         const FilterOptions& opt, bool report, int directions) {
    if (opt.kernel == FilterKernel::chrome) return filterChrome(src, from, to, n, opt, report, directions);
    return measuredImpl(src, from, to, n, opt, report, directions, nullptr);
}

// ---- mip chains -------------------------------------------------------------

std::optional<MipMapping> parseMipMapping(std::string_view s) {
    if (s == "linear") return MipMapping::linear;
    if (s == "filament") return MipMapping::filament;
    return std::nullopt;
}
const char* mipMappingName(MipMapping m) { return m == MipMapping::linear ? "linear" : "filament"; }

double mipRoughness(int level, int levels, MipMapping mapping) {
    if (levels <= 1 || level <= 0) return 0.0;
    const double t = std::min(1.0, static_cast<double>(level) / (levels - 1));
    return mapping == MipMapping::linear ? t : 1.0 - std::sqrt(1.0 - t);
}

int maxMipLevels(Layout to, long long n) {
    int levels = 0;
    while (levels < 63 && (n >> levels) >= 1 && layoutImageSize(to, n >> levels).ok()) ++levels;
    return levels;
}

FilterOptions mipLevelOptions(const FilterOptions& opt, double roughness) {
    FilterOptions o = opt;
    FilterOptions ggx = opt;
    ggx.kernel = FilterKernel::ggx;
    ggx.roughness = roughness;
    const double w = filterKernelWidthRad(ggx);
    if (o.kernel == FilterKernel::ggx) o.roughness = roughness;
    if (o.kernel == FilterKernel::phong) o.exponent = 1.0 / (w * w);
    if (o.kernel == FilterKernel::gauss) o.sharpness = 1.0 / (w * w);
    return o;
}

Result<std::vector<FilterResult>> filterMipChainMeasured(const Image& src, Layout from, Layout to, long long n,
                                                         int levels, MipMapping mapping, const FilterOptions& opt,
                                                         bool report, int directions) {
    if (opt.kernel != FilterKernel::ggx && opt.kernel != FilterKernel::phong && opt.kernel != FilterKernel::gauss)
        return makeError(std::string("filter: a mip chain needs kernel ggx, phong or gauss, not ") +
                         filterKernelName(opt.kernel));
    if (src.empty() || src.channels < 3) return makeError("filter: empty source image");
    if (n == 0) n = defaultSizeParameter(from, src.width, src.height, to);
    const int most = maxMipLevels(to, n);
    if (most == 0) return layoutImageSize(to, n).error();
    if (levels < 1 || levels > most)
        return makeError("filter: " + std::to_string(levels) + " mip levels for " + layoutName(to) + " size " +
                         std::to_string(n) + " (expected 1 to " + std::to_string(most) + ")");
    std::vector<FilterResult> chain;
    // one source pyramid (and its quadrature levels) for every level
    std::optional<LevelCache> cache;
    if (opt.method == FilterMethod::fast && levels > 1) cache.emplace(src, from, opt.exec);
    for (int k = 0; k < levels; ++k) {
        const double p = mipRoughness(k, levels, mapping);
        const long long nk = n >> k;
        if (p > 0) {
            const FilterOptions o = mipLevelOptions(opt, p);
            auto r = measuredImpl(src, from, to, nk, o, report, directions, cache ? &*cache : nullptr);
            if (!r) return r.error();
            chain.push_back(std::move(r).value());
            if (chain.back().report) chain.back().report->parameter = filterParameterText(o);
        } else {
            // p = 0: the zero-width limit, plain conversion
            const auto t0 = std::chrono::steady_clock::now();
            // p = 0: what `ibl convert` gives (its default sampling)
            ConvertOptions co;
            co.exec = opt.exec;
            auto img = convert(src, from, to, nk, co);
            if (!img) return img.error();
            FilterResult r{std::move(img).value(), std::nullopt};
            if (report) {
                Plan plan;
                plan.path = "convert";
                FilterReport rep = startReport(opt, plan, seconds(t0));
                rep.reference = "area average";
                measure(r.image, to, directions, rep, [&](int i, int j, const dvec3&, double* ref) {
                    bilinearTexelAverage(src, from, LayoutMap(to, r.image.width, r.image.height), i, j, ref);
                });
                r.report = rep;
            }
            if (r.report) r.report->parameter = "none (conversion)";
            chain.push_back(std::move(r));
        }
        if (chain.back().report) {
            chain.back().report->mipLevel = k;
            chain.back().report->roughness = p;
        }
    }
    return chain;
}

Result<std::vector<Image>> filterMipChain(const Image& src, Layout from, Layout to, long long n, int levels,
                                          MipMapping mapping, const FilterOptions& opt) {
    auto chain = filterMipChainMeasured(src, from, to, n, levels, mapping, opt, false);
    if (!chain) return chain.error();
    std::vector<Image> images;
    for (FilterResult& r : *chain) images.push_back(std::move(r.image));
    return images;
}

}  // namespace ibl
