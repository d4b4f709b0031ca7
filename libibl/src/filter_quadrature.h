// Private: the quadrature of the prefilters (filter_quadrature.cpp), exhaustive (reference)
// and over a pyramid level restricted to the kernel's support (fast). See
// ibl/filter.h; the split GGX path is in filter_fast.h / filter_split.cpp.
// The measured errors and times of each part, and of the alternatives to
// its constants: docs/filtering.md.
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
// s/8 rule falls just short of the next level.)
//
// Cost. Texels are stored per level in structure-of-arrays (double), sorted
// into cells and each cell into 2 x 2 sub-cells with bounding cones (a ring
// visits the sub-cells its annulus meets); every weight runs four texels at
// a time (cellSumsSelect: GCC vector extensions, an AVX2 and a baseline
// clone; phong and gauss through simd_math.h's exp and log).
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
// Each ring costs ~ pi (2^2 - 1) 8^2 ~ 600 texels, against (support / h0)^2
// for one level. Each level is stored once, sorted into cells (a grid on
// each face of the cube around the centre) with their bounding cones; a
// ring visits only the cells its annulus meets.
//
// Split (ggx; phong and gauss on large outputs, filter.cpp). The rings still cost ~600 texels an octave at every output
// texel, though the parts of the lobe beyond a few widths vary with m only on
// their own scale. So W is split into a core and smooth bands (filter.h):
// with T_R the C1 continuation of W inside R by its tangent in c,
//     W = (W - T_R0) + sum_k (T_R(k-1) - T_Rk) + T_Rlast,
// each part zero beyond its outer split, convex W keeps every part >= 0.
// A band split at R has a filtered function that varies on the scale R, so
// it is computed on a cube of texels R/6 and read with Catmull-Rom weights
// (4 x 4 taps): the part's weight is C1 with jumps in its second derivative
// at the split radii, so over a bounded L (no lights, below) the filtered
// function is C2 with a bounded third derivative, which the cubic read
// follows to ~ (h/R)^3 (filter_split.cpp PartGrid; bilinear erred by
// ~ (h/R)^2 / 8 times the second derivative). The core needs the fine
// source only out to 2 widths. A light is not smooth on the scale R where a part's weight is
// not (the tangent's C1 seam at R, the max(0, c) kink at the horizon), so the
// coarse parts hold none: they sum over levels whose light entries hold 0,
// and the lights' share of them (the parts from the first coarse split Rc on
// telescope to T_Rc) is summed at each output texel, exact there.
// Cost per output texel: the core (~pi (2 s / (s/4))^2 = 200
// texels) plus one 4 x 4 read per part and the merged lights. Runs of 8 texels of a row share
// their candidate cells.
//
// Stability: on the rings, phong and gauss weights are computed relative to
// the texel nearest to m (log-domain difference), so e = 1e5 or k = 1e6 do
// not underflow to 0 / 0; the split's parts use the absolute weight
// (cRef = 1), so filter.cpp sends phong and gauss there only from probes
// whose texels are at most half the lobe wide.
#pragma once
#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>
#include <span>
#include <vector>

#include "ibl/exec.h"
#include "ibl/filter.h"
#include "ibl/image.h"
#include "ibl/layout.h"
#include "maps.h"
#include "simd_math.h"

namespace ibl::fq {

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
    // per texel on levels with light entries: 1 for a light entry (a level-0
    // texel of its own), 0 for the rest of its coarse texel; empty elsewhere
    std::vector<unsigned char> light;
    // the texels' half-edge vectors for the horizon band's texel averages
    // (Ring::halfEdges): ux[count + kPad], uy, uz, vx, vy, vz; built by
    // LevelCache
    std::vector<double> halfEdges;
    std::size_t stride() const { return count + kPad; }
    std::size_t size() const { return count; }
    int pyramidLevel = 0;
};

int cellOf(const dvec3& w, int grid);

// sin and cos of the longitude of every column of a latlong of width W
// (maps.h latlongToDir: directions are separable in column and row).
void latlongColumns(int W, std::vector<double>& sinLon, std::vector<double>& cosLon);

double maxTexelRad(const Image& img, Layout layout);

constexpr double kTexelsPerCell = 128.0;
// The horizon band's copy of its level (fastRingsAt): a ring ~ 3 of its
// texels wide visits every (sub-)cell it meets, so its cells are 4x smaller.
constexpr double kBandTexelsPerCell = 32.0;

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

// darkLights: the light entries hold value 0 (their solid angle and nodes
// kept, so a quadrature's denominator is unchanged): the split's coarse
// parts, whose lights are summed at each output texel instead (filterSplit).
// On level 0 (centroids null) a light's split is the texel itself.
// texelsPerCell: the cells' mean size (cells = true).
Level buildLevel(const Image& img, Layout layout, bool cells, const ExecOptions& exec,
                 const std::vector<dvec3>* centroids = nullptr, const LightSplit* lights = nullptr,
                 bool darkLights = false, double texelsPerCell = kTexelsPerCell);

// The light texels alone as a level, one cell (they are few, and a lobe's
// support holds most of them: culling cost more than it saved); index[q]
// the image index of lights[q], width the image's.
Level buildLightLevel(const std::vector<LightTexel>& lights, const std::vector<int>& index, int width,
                      const ExecOptions& exec);

// Weight as a function of c = m.w, relative to its value at cRef (phong,
// gauss) so narrow lobes do not underflow; the rings' callers pass cRef =
// the largest c (quadrature), split parts keep cRef = 1.
enum class KernelPart { whole, core, band, tail };

struct Kernel {
    KernelWeight weight = KernelWeight::power;  // the form of the kernel's row (kFilterKernels)
    double e = 1, k = 1, a2 = 1;
    double cRef = 1.0, logRef = 0.0;
    // split at c = inner.c (and outer.c for a band; see splitKernel): tail =
    // W for c <= inner.c and its tangent in c above; core = W - tail.
    KernelPart part = KernelPart::whole;
    struct Tangent {
        double c = 1.0, w = 0.0, slope = 0.0;
    } inner, outer;
    void setRef(double c) {
        cRef = c;
        logRef = weight == KernelWeight::power && c > 0 ? std::log(c) : 0.0;
    }
    // the whole weight at c (the parts are evaluated by SelectWeight)
    double whole(double c) const {
        switch (weight) {
            case KernelWeight::power: return c > 0 ? std::exp(e * (std::log(c) - logRef)) : 0.0;
            case KernelWeight::exponential: return std::exp(k * (c - cRef));
            case KernelWeight::ggx: {
                if (c <= 0) return 0.0;
                double nh2 = 0.5 * (1.0 + c), d = nh2 * (a2 - 1.0) + 1.0;
                return a2 / (kPiD * d * d) * 0.25 * c;
            }
            case KernelWeight::cosine: return c > 0 ? c : 0.0;
        }
        return 0.0;
    }
    bool needsRef() const { return weight == KernelWeight::power || weight == KernelWeight::exponential; }
};

Kernel makeKernel(const FilterOptions& o);

// The weight (ggx, phong, gauss) split at angle R from m into a tail that
// is C1 and smooth on the scale R (W beyond R, W's tangent in c = m.w
// inside) and the core W - tail, zero beyond R. dW/dc = W (1/c - (a2 - 1)
// / d) with d = (1 + c)/2 (a2 - 1) + 1 (ggx), e W / c (phong), k W (gauss).
// W is convex in c for all three, so every part is >= 0.
Kernel::Tangent splitTangent(const Kernel& k, double splitRad);

// inner split at innerRad (core, band, tail), outer at outerRad (band).
Kernel splitKernel(const FilterOptions& o, double innerRad, double outerRad, KernelPart part);

// Smallest c with W(c) >= cutoff * W(1) (W increases with c for every kernel).
// ggx: its tail is heavy (D ~ alpha^2 / theta_h^4): beyond the 1e-6 peak
// cutoff it still holds ~1e-3 of the lobe at every alpha, which put dark
// texels next to a bright sky 1-2% low at p = 0.05. So its support is set by
// the lobe's mass instead: the sampling CDF of theta_h leaves
// 1 - u = alpha^2 / (alpha^2 + tan^2 theta_h) beyond theta_h (the weight
// D/4 (n.l) has at most that), kGgxTailMass = 1e-4 of it: tan theta_h =
// alpha sqrt(1/kGgxTailMass - 1), theta = 2 theta_h, at most the hemisphere.
// phong: when its cutoff c0 = supportCutoff^(1/e) lies under
// kPowerHemisphereCos (e < 3 at 1e-6) the support is the hemisphere, c = 0,
// where max(0, c)^e is exactly 0, so the last ring tests no outer bound
// (fastRingsAt's openEnd). Tested at c0, a coarse texel straddling the
// cutoff also straddles the horizon: its node beyond c0 drops it, and its
// light entries with it, though its part inside weighs up to ~ (c0 + 2 h)^e
// of the peak (h its size, ~0.1 rad on the last ring: 20% at e = 1, 4% at
// e = 2, 1% at e = 3). The hemisphere adds under 1% of the support's solid
// angle there (docs/filtering.md has the errors before and after).
constexpr double kGgxTailMass = 1e-4;
constexpr double kPowerHemisphereCos = 0.01;
double supportCos(const FilterOptions& o);

// One ring of the quadrature: the texels of `level` whose node (centre or
// centroid) is at an angle in (inner, outer] from m (the first ring:
// [0, outer]). The rings of one quadrature partition the sphere exactly, as
// a quadtree descent: the outer test of a ring that is not the last is made
// on each texel's ancestor at the next ring's level (`ancestor`, 3 per
// texel: that ancestor's node), the very test that level's own texels pass
// as its inner one. (Testing each texel's own node instead leaves a band
// ~ half a coarse texel wide along every ring boundary counted twice or
// not at all: a light on it comes out up to 30% off.) ancestorMargin: the most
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
    // The horizon band of a power weight (fastRingsAt): the level's
    // half-edge vectors (Level::halfEdges), each texel weighted by the
    // average of max(0, c)^e over it (horizonTexelAverage) instead of its
    // value at the node. Null elsewhere.
    const double* halfEdges = nullptr;
};

// The texel average of f(c) = max(0, c)^e (relative to exp(e logRef), as
// Kernel::whole) when c is linear over the texel: c = c0 + A x + B y, x, y
// uniform on [-1, 1]^2, with c0 = m.p at the texel's node p and A = m.u,
// B = m.v for its half-edge vectors u, v. f has an infinite slope at the
// horizon c = 0 (e < 1), where the midpoint rule f(c0) over a texel of
// size h misplaces ~ (h/2)^(1+e) of the lobe along it. With
// F(c) = max(0, c)^(e+1) / (e+1) and G(c) = max(0, c)^(e+2) / ((e+1)(e+2)),
// F' = f and G'' = f, so integrating over x then y,
//   int_{-1}^{1} int_{-1}^{1} f(c0 + A x + B y) dx dy
//     = [G(c0+A+B) - G(c0+A-B) - G(c0-A+B) + G(c0-A-B)] / (A B),
// and the average is a quarter of that; for B -> 0 it tends to the 1-D
// form [F(c0+A) - F(c0-A)] / (2A), for A, B -> 0 to f(c0). It is even in A
// and in B (the square is symmetric), so with hi = max(|A|, |B|), lo = min and
// s = |c0| + hi + lo: the second difference cancels to a relative
// eps s^2 / (hi lo) (eps ~ 5e-16 with vexp / vlog), so it is taken while
// lo > 1e-4 s (<= 1e-8); under that the 1-D form (it errs by ~ (lo / s)^2
// where f is smooth on the texel, <= ~ (lo / hi)^(1+e) ~ 4e-7 where the
// horizon crosses it), and under hi <= 1e-4 s the midpoint (c0 then
// dominates: ~ (hi / s)^2; kHorizonFormRel). T is double or v4d (four
// lanes; the 1-D and midpoint forms are computed only when a lane needs
// them). The band's loop sums the same forms corner by corner
// (filter_quadrature.cpp BandCorners: each corner power is a term of the
// sums of its own, and corners at or beyond the horizon, whose power is 0,
// are dropped before any exp or log is taken).
constexpr double kHorizonFormRel = 1e-4;
inline double lanePowerRel(double c, double q, double e, double logRef) {
    return c > 1e-300 ? std::exp(q * std::log(c) - e * logRef) : 0.0;
}
__attribute__((always_inline)) inline detail::v4d lanePowerRel(detail::v4d c, double q, double e, double logRef) {
    const detail::v4d one = detail::v4d{} + 1.0, zero = detail::v4d{};
    const detail::v4l pos = c > zero + 1e-300;
    const detail::v4d p = detail::vexp(q * detail::vlog(pos ? c : one) - e * logRef);
    return pos ? p : zero;
}
inline bool anyLane(bool m) { return m; }
template <class M>
__attribute__((always_inline)) inline bool anyLane(M m) {
    return (m[0] | m[1] | m[2] | m[3]) != 0;
}
template <class T>
__attribute__((always_inline)) inline T horizonTexelAverage(T c0, T A, T B, double e, double logRef = 0.0) {
    const T zero = T{};
    const T a = A < zero ? -A : A, b = B < zero ? -B : B;
    const T hi = a > b ? a : b, lo = a > b ? b : a;
    const T s = (c0 < zero ? -c0 : c0) + hi + lo;
    const auto twoD = lo > kHorizonFormRel * s, oneD = hi > kHorizonFormRel * s, other = lo <= kHorizonFormRel * s;
    // 2-D: the second difference of G (lanes that take another form
    // divide by a small or zero lo here; the select drops them)
    const double g = 1.0 / ((e + 1.0) * (e + 2.0));
    const T d2 = (lanePowerRel(c0 + hi + lo, e + 2.0, e, logRef) - lanePowerRel(c0 + hi - lo, e + 2.0, e, logRef)) -
                 (lanePowerRel(c0 - hi + lo, e + 2.0, e, logRef) - lanePowerRel(c0 - hi - lo, e + 2.0, e, logRef));
    T avg = d2 * g / (4.0 * (twoD ? hi * lo : zero + 1.0));
    if (anyLane(other)) {
        const T d1 = lanePowerRel(c0 + hi, e + 1.0, e, logRef) - lanePowerRel(c0 - hi, e + 1.0, e, logRef);
        const T avg1 = d1 / ((e + 1.0) * 2.0 * (oneD ? hi : zero + 1.0));
        const T mid = lanePowerRel(c0, e, e, logRef);
        avg = twoD ? avg : oneD ? avg1 : mid;
    }
    return avg;
}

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
// its per-texel bounds: cosInner 2 for the first ring, cosOuter -2 when the
// ring tests no outer bound.
struct RingBounds {
    Annulus cull;
    double cosInner, cosOuter;
    explicit RingBounds(const Ring& r)
        : cull(r.inner, r.outer + r.ancestorMargin),
          cosInner(r.inner > 0 ? std::cos(r.inner) : 2.0),
          cosOuter(r.outer >= kPiD || !r.testOuter ? -2.0 : std::cos(r.outer)) {}
};

// A ring's level, bounds and node arrays as the per-texel loops read them
// (ringSums, ringMaxCos): cull = the level has more than one cell.
struct RingView {
    const Level& lv;
    RingBounds rb;
    double cosInner, cosOuter;
    const double *X, *Y, *Z, *A;
    bool cull;
    explicit RingView(const Ring& r)
        : lv(*r.level), rb(r), cosInner(rb.cosInner), cosOuter(rb.cosOuter), X(lv.x.data()), Y(lv.y.data()),
          Z(lv.z.data()), A(r.ancestor), cull(lv.cells.size() > 1) {}
};

// The cells of the ring's level that meet the ring around any direction
// within `spreadRad` of m (the ring widened by spreadRad): a candidate list
// shared by a run of neighbouring output texels.
void ringCells(const Ring& r, const dvec3& m, double spreadRad, std::vector<int>& out);

// One output direction: sum over the rings of L W sr / sum W sr
// (irradiance times pi). phong and gauss weights are taken relative to the
// texel of the first ring nearest to m.
// The unnormalised sums: num[c] = sum L W sr, returns sum W sr.
// cells: per ring, its ringCells around a nearby direction (or null).
// Every weight and split part as one function of c = m.w (selects, no
// branches per texel): with G the whole weight of the form,
//   ggx, cosine  G = k4 max(c, 0) / ((1 + c) h + 1)^2 (cosine: k4 = 1, h = 0);
//   exponential  G = exp(k (c - cRef));
//   power        G = exp(e (log c - logRef)) for c > 0, else 0
// (the last two relative to their reference texel, Kernel::setRef), and
// Ti = G for c <= inC else inW + inS (c - inC), To likewise at outC,
//     W = a G + b Ti + d To:
// whole (1, 0, 0), core (1, -1, 0), band (0, 1, -1), tail (0, 1, 0).
struct SelectWeight {
    double k4 = 1, h = 0, inC = 2, inW = 0, inS = 0, outC = 2, outW = 0, outS = 0, a = 1, b = 0, d = 0;
    KernelWeight form = KernelWeight::ggx;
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
// (Ring) or null. HE: the horizon band's half-edge vectors (Ring::halfEdges,
// ux at HE, uy at HE + heStride, ...; power weights only) or null. The form
// is chosen once per call: each has its own instance of the loop (cellSumsOf
// in filter_quadrature.cpp), and ggx / cosine one for each split part's
// (a, b, d) (WeightParts), the same sums bit for bit.
__attribute__((target_clones("avx2", "default"))) void cellSumsSelect(
    const SelectWeight& W, const double* X, const double* Y, const double* Z, const double* NX, const double* NY,
    const double* NZ, const double* SR, const double* R, const double* G, const double* B, const double* AX,
    const double* AY, const double* AZ, const double* HE, std::size_t heStride, const Span* spans,
    std::size_t spanCount, double mx, double my, double mz, double cosInner, double cosOuter, double* acc);

// The hot loop: the sums of one ring around m, acc[0..3] += sum over its
// texels of W Omega (R, G, B, 1) with W given by `w`: the (sub-)cells the
// ring meets are gathered into spans (contiguous ones merged) and summed by
// cellSumsSelect. cells: the ring's candidate cells (ringCells of a nearby
// direction), or null for all.
void ringSums(const Ring& r, const dvec3& m, const SelectWeight& w, const std::vector<int>* cells, double* acc);

// The largest c = m.w over the texels of ring r around m (-2 for none):
// the reference of phong and gauss weights (Kernel::setRef, quadrature).
// Its spans as ringSums's, four texels at a time by cellMaxCos (an AVX2
// and a baseline clone); best: the largest so far.
__attribute__((target_clones("avx2", "default"))) double cellMaxCos(
    const double* X, const double* Y, const double* Z, const double* NX, const double* NY, const double* NZ,
    const double* AX, const double* AY, const double* AZ, const Span* spans, std::size_t spanCount, double mx,
    double my, double mz, double cosInner, double cosOuter, double best);
double ringMaxCos(const Ring& r, const dvec3& m);

// The sums over all rings: num[0..2] = sum L W Omega, returns sum W Omega.
// cells: per ring, its candidate cells (cells[k] for rings[k]), or null.
double quadratureSumsSelect(std::span<const Ring> rings, const dvec3& m, const SelectWeight& w, double* num,
                            const std::vector<int>* cells);

// Every kernel's whole weight and split parts as one SelectWeight (the case
// chosen once per query, not per texel).
double quadratureSums(std::span<const Ring> rings, const dvec3& m, const Kernel& kern, double* num,
                      const std::vector<int>* cells = nullptr);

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

void quadrature(const std::vector<Ring>& rings, const dvec3& m, Kernel kern, double* out);

// The reference: every texel of the source, one ring.
std::vector<Ring> referenceRings(const Level& all);

}  // namespace ibl::fq
