// Strong downsampling by splatting: see convert_splat.h for the estimate.
//
// Determinism: the source rows are cut into a fixed number of bands (from
// the sizes only, never from the thread count), each band summed in row
// order into its own accumulator, the bands added in order: the result is
// the same bits for any thread count.
#include "convert_splat.h"

#include <algorithm>
#include <atomic>
#include <cassert>
#include <cmath>
#include <limits>

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "maps.h"
#include "parallel.h"

namespace ibl::detail {
namespace {

// The image neighbour (i + di, j + dj) of texel (i, j) when a footprint
// straddling their shared edge continues there (latlong's wrap in u, inside
// the image and the same paraboloid disc for the other layouts); -1
// otherwise (the part past the edge stays with (i, j)).
struct Neighbours {
    Layout to;
    int W, H;
    long long index(int i, int j, int di, int dj) const {
        int ni = i + di, nj = j + dj;
        if (nj < 0 || nj >= H) return -1;  // latlong: across a pole, kept
        if (to == Layout::latlong) {
            if (ni < 0 || ni >= W) ni = ((ni % W) + W) % W;
        } else {
            if (ni < 0 || ni >= W) return -1;
            if (to == Layout::paraboloid && (ni >= H) != (i >= H)) return -1;  // the two hemispheres
        }
        return static_cast<long long>(nj) * W + ni;
    }
};

// A footprint's part past an edge below this fraction is a rounding sliver
// (nested grids put a footprint's edges on the texel's, up to rounding).
constexpr double kSliver = 1e-9;
// A footprint up to this many texels from its centre per axis is shared
// among the texels it reaches (sphere and angular maps near their rim,
// latlong outputs near their poles); wider ones are gathered.
constexpr double kWideSplit = 2.0;
constexpr int kWideSplitSpan = 2;  // texels a footprint of half-width kWideSplit reaches on each side, at most
// A footprint wider than that flags the texels within this many of its own
// (it shares among them unmodelled): farther ones, where such a footprint
// is a long arc (a sphere map's rim direction, a latlong output's pole),
// would each miss under 1/16 of one source texel.
constexpr double kFlagReach = 16.0;

// The source intervals one output interval overlaps along an axis: the
// first source index, and the overlap weights of that index and the next.
struct Overlaps {
    std::vector<int> first, begin;  // per output index; begin: into w (size n + 1)
    std::vector<double> w;
};

// Output interval k of n over source intervals of m (m >= n), both of [0, 1],
// weighted by measure(lo, hi) of the overlap (in source units).
template <class Measure>
Overlaps overlaps(int n, int m, Measure measure) {
    Overlaps o;
    o.first.resize(n);
    o.begin.resize(n + 1);
    const double scale = double(m) / n;
    for (int k = 0; k < n; ++k) {
        const double lo = k * scale, hi = (k + 1) * scale;  // exact for nested sizes
        const int i0 = std::clamp(static_cast<int>(std::floor(lo)), 0, m - 1);
        const int i1 = std::clamp(static_cast<int>(std::ceil(hi)), i0 + 1, m);
        o.first[k] = i0;
        o.begin[k] = static_cast<int>(o.w.size());
        for (int i = i0; i < i1; ++i) {
            const double a = std::max(lo, double(i)), b = std::min(hi, double(i + 1));
            o.w.push_back(b > a ? measure(a, b) : 0.0);
        }
    }
    o.begin[n] = static_cast<int>(o.w.size());
    return o;
}

}  // namespace

void boxLatlong(const Image& src, Image& dst, const ExecOptions& exec) {
    const int SW = src.width, SH = src.height, W = dst.width, H = dst.height;
    const int sc = src.channels, dc = dst.channels;
    // azimuth: overlap lengths; colatitude: cos a - cos b, theta = pi y / SH
    const Overlaps cols = overlaps(W, SW, [](double a, double b) { return b - a; });
    const Overlaps rows = overlaps(H, SH, [SH](double a, double b) {
        return 2.0 * std::sin(kPi * 0.5 * (a + b) / SH) * std::sin(kPi * 0.5 * (b - a) / SH);
    });
    parallelRows(H, double(SW) * SH / H, exec, [&](int J0, int J1) {
        std::vector<double> acc(std::size_t(SW) * 3);
        for (int J = J0; J < J1; ++J) {
            std::fill(acc.begin(), acc.end(), 0.0);
            double rowWeight = 0.0;
            for (int k = rows.begin[J]; k < rows.begin[J + 1]; ++k) {
                const double wv = rows.w[k];
                if (wv == 0.0) continue;
                rowWeight += wv;
                const float* p = src.row(rows.first[J] + (k - rows.begin[J]));
                double* a = acc.data();
                for (int i = 0; i < SW; ++i, p += sc, a += 3) {
                    a[0] += wv * p[0];
                    a[1] += wv * p[1];
                    a[2] += wv * p[2];
                }
            }
            float* out = dst.row(J);
            for (int I = 0; I < W; ++I, out += dc) {
                double r = 0, g = 0, b = 0, weight = 0;
                const double* a = acc.data() + std::size_t(cols.first[I]) * 3;
                for (int k = cols.begin[I]; k < cols.begin[I + 1]; ++k, a += 3) {
                    const double wu = cols.w[k];
                    r += wu * a[0];
                    g += wu * a[1];
                    b += wu * a[2];
                    weight += wu;
                }
                const double inv = 1.0 / (weight * rowWeight);
                out[0] = static_cast<float>(r * inv);
                out[1] = static_cast<float>(g * inv);
                out[2] = static_cast<float>(b * inv);
                if (dc == 4) out[3] = 1.0f;
            }
        }
    });
}

std::vector<double> outputSolidAngles(Layout to, int W, int H) {
    const LayoutMap dm(to, W, H);
    std::vector<double> sr(std::size_t(W) * H);
    for (int j = 0; j < H; ++j)
        for (int i = 0; i < W; ++i) sr[std::size_t(j) * W + i] = dm.texelSolidAngle(i, j);
    return sr;
}

namespace {

// A direction's position in output texels (the layout's toUv times the
// size), inlined per output family: the splat's inner loop calls it for
// every source texel.
struct LatlongPixel {
    double W, H;
    void operator()(const dvec3& w, double& x, double& y) const {
        // the polynomial atan2 (maps.h, 2e-8 rad: 1e-5 of a 4096 texel)
        x = (0.5 - fastAtan2(w.x, w.z) / kTwoPi) * W;
        y = (0.5 - fastAtan2(w.y, std::sqrt(w.x * w.x + w.z * w.z)) / kPi) * H;
    }
};
struct OctaPixel {
    double W, H;
    // the polynomial atan (2e-8 rad: 1e-5 of a texel of a 512 octahedral)
    void operator()(const dvec3& w, double& x, double& y) const {
        const dvec2 uv = dirToOcta(w, FastAtanRatio{});
        x = uv.x * W;
        y = uv.y * H;
    }
};
struct MapPixel {
    const LayoutMap* dm;
    double W, H;
    void operator()(const dvec3& w, double& x, double& y) const {
        const dvec2 uv = dm->toUv(w);
        x = uv.x * W;
        y = uv.y * H;
    }
};

// What the splat's inner loop needs of one source texel: its position in
// output texels (x, y) and its solid angle sr. A source mapper
// gives them row by row: row(j) once per row, then texel(row, i, ...),
// false for a texel without data.
struct SourceTexel {
    double x = 0, y = 0, sr = 0;
};

// A latlong source: directions separably (a row's height and radius, a
// column's horizontal unit vector), mapped through toPixel.
template <class ToPixel>
struct LatlongSource {
    const std::vector<double>&rowY, &rowR, &rowSr, &colX, &colZ;
    const dmat3& worldFromFile;
    bool rotate;
    ToPixel toPixel;
    static constexpr bool kWrapsU = true;
    struct Row {
        double y, r, sr;
    };
    Row row(int j) const { return {rowY[j], rowR[j], rowSr[j]}; }
    bool texel(const Row& r, int i, SourceTexel& s) const {
        dvec3 w(r.r * colX[i], r.y, r.r * colZ[i]);
        if (rotate) w = worldFromFile * w;
        toPixel(w, s.x, s.y);
        s.sr = r.sr;
        return true;
    }
};

// Any other source: through its LayoutMap.
template <class ToPixel>
struct MapSource {
    const LayoutMap& sm;
    const dmat3& worldFromFile;
    bool rotate;
    ToPixel toPixel;
    static constexpr bool kWrapsU = false;
    struct Row {
        int j;
    };
    Row row(int j) const { return {j}; }
    bool texel(const Row& r, int i, SourceTexel& s) const {
        dvec3 w;
        s.sr = sm.texelSolidAngle(i, r.j);
        if (!(s.sr > 0.0) || !sm.texelDirection(i, r.j, w)) return false;
        if (rotate) w = worldFromFile * w;
        toPixel(w, s.x, s.y);
        return true;
    }
};

// Everything one band's loop reads besides the source mapper.
struct SplatContext {
    const Image& level;
    int W, H;
    const Neighbours& nb;
    const std::vector<double>& solidAngles;  // per output texel, 0 where empty
    const HotMask* sun;  // null: no sun flags
    const std::vector<int>&rowBlock, &colBlock;
};

// P(X < t) for X = U1 + U2, U1 uniform on [-a, a], U2 on [-b, b]: the
// share of a parallelogram footprint below a line at offset t from its
// centre, along an axis where its two half-edges project to a and b (a
// trapezoid density, flat over |t| < |a - b|, with quadratic tails).
inline double trapezoidCdf(double t, double a, double b) {
    const double A = std::max(a, b), B = std::min(a, b);
    if (t <= -(A + B)) return 0.0;
    if (t >= A + B) return 1.0;  // (also A = B = 0)
    if (t <= B - A) {
        const double u = A + B + t;
        return u * u / (8.0 * A * B);
    }
    if (t >= A - B) {
        const double u = A + B - t;
        return 1.0 - u * u / (8.0 * A * B);
    }
    return 0.5 + t / (2.0 * A);
}

// A texel's step to its neighbours along a row (or a column), in output
// texels: the central difference of the neighbours' positions where both
// steps are short (inside one output region), else the shorter one (the
// other crosses a seam of the output: a latlong's wrap, an octahedral
// fold, the line between a paraboloid's two discs). prev / next: null or
// NaN x where there is no neighbour. False when there is none.
inline bool stepTo(const double* prev, const double* at, const double* next, double& ex, double& ey) {
    const bool hp = prev && !std::isnan(prev[0]), hn = next && !std::isnan(next[0]);
    if (!hp && !hn) return false;
    const double mx = hp ? at[0] - prev[0] : 0.0, my = hp ? at[1] - prev[1] : 0.0;
    const double px = hn ? next[0] - at[0] : 0.0, py = hn ? next[1] - at[1] : 0.0;
    const double lm = hp ? std::max(std::fabs(mx), std::fabs(my)) : HUGE_VAL;
    const double lp = hn ? std::max(std::fabs(px), std::fabs(py)) : HUGE_VAL;
    if (lm < 1.0 && lp < 1.0) {
        ex = 0.5 * (mx + px);
        ey = 0.5 * (my + py);
    } else if (lm <= lp) {
        ex = mx, ey = my;
    } else {
        ex = px, ey = py;
    }
    return true;
}

// The share of the parallelogram with centre (px, py) and edges E1, E2 that
// lies in the box [x0, x1] x [y0, y1] (bounds may be infinite): the
// parallelogram clipped by the box's four lines (Sutherland-Hodgman, at most
// 8 vertices), its area by the shoelace formula, over |E1 x E2|.
inline double clippedShare(double px, double py, double e1x, double e1y, double e2x, double e2y, double x0,
                           double y0, double x1, double y1) {
    const double full = std::fabs(e1x * e2y - e1y * e2x);
    if (!(full > 0.0)) return 0.0;
    double vx[8], vy[8], wx[8], wy[8];
    const double hx1 = 0.5 * e1x, hy1 = 0.5 * e1y, hx2 = 0.5 * e2x, hy2 = 0.5 * e2y;
    vx[0] = px - hx1 - hx2, vy[0] = py - hy1 - hy2;
    vx[1] = px + hx1 - hx2, vy[1] = py + hy1 - hy2;
    vx[2] = px + hx1 + hx2, vy[2] = py + hy1 + hy2;
    vx[3] = px - hx1 + hx2, vy[3] = py - hy1 + hy2;
    int n = 4;
    // keeps the side of the line (coordinate `axis` = bound) where sign * (c - bound) >= 0
    auto clip = [&](int axis, double bound, double sign) {
        int m = 0;
        for (int k = 0; k < n; ++k) {
            const int l = k + 1 < n ? k + 1 : 0;
            const double a = sign * ((axis ? vy[k] : vx[k]) - bound), b = sign * ((axis ? vy[l] : vx[l]) - bound);
            if (a >= 0.0) wx[m] = vx[k], wy[m] = vy[k], ++m;
            if ((a >= 0.0) != (b >= 0.0)) {
                const double t = a / (a - b);
                wx[m] = vx[k] + t * (vx[l] - vx[k]), wy[m] = vy[k] + t * (vy[l] - vy[k]), ++m;
            }
        }
        n = m;
        for (int k = 0; k < n; ++k) vx[k] = wx[k], vy[k] = wy[k];
    };
    if (std::isfinite(x0)) clip(0, x0, 1.0);
    if (std::isfinite(x1)) clip(0, x1, -1.0);
    if (std::isfinite(y0)) clip(1, y0, 1.0);
    if (std::isfinite(y1)) clip(1, y1, -1.0);
    double area = 0.0;
    for (int k = 0; k < n; ++k) {
        const int l = k + 1 < n ? k + 1 : 0;
        area += vx[k] * vy[l] - vx[l] * vy[k];
    }
    return std::min(1.0, std::fabs(0.5 * area) / full);
}

// Splats source rows [j0, j1) into sums (SplatSums layout).
// A source texel's footprint in the output image is the parallelogram
// spanned by its steps to the next column and the next row (stepTo), E1 and
// E2, around the image position of its centre: a piecewise-constant source
// texel covers that parallelogram to first order in its size (its edges are
// the images of its own edges, straight to second order). An output
// texel's edge at offset t along x takes the share trapezoidCdf(t,
// |E1.x| / 2, |E2.x| / 2) of it; past a corner, the part is the
// parallelogram clipped by that quadrant (clippedShare).
template <class Source>
void splatRows(const SplatContext& ctx, const Source& src, int j0, int j1, std::vector<double>& sums) {
    constexpr int S = SplatSums::kStride;
    const int W = ctx.W, H = ctx.H, SW = ctx.level.width, SH = ctx.level.height, channels = ctx.level.channels;
    double* const q0 = sums.data();
    const double* const outSr = ctx.solidAngles.data();
    const unsigned char* const sunHot = ctx.sun ? ctx.sun->hot.data() : nullptr;
    const int* const colB = ctx.colBlock.data();
    // Positions (x, y) of rows j - 1, j, j + 1 (a ring of three slots; NaN x
    // where a texel holds no data or the row is outside the image) and the
    // texels' solid angles.
    std::vector<double> pos(std::size_t(6) * SW), srs(std::size_t(3) * SW);
    auto slot = [](int jj) { return ((jj % 3) + 3) % 3; };
    auto fill = [&](int jj) {
        double* p = pos.data() + std::size_t(2) * SW * slot(jj);
        double* a = srs.data() + std::size_t(SW) * slot(jj);
        if (jj < 0 || jj >= SH) {
            for (int i = 0; i < SW; ++i) p[2 * i] = std::numeric_limits<double>::quiet_NaN();
            return;
        }
        const typename Source::Row r = src.row(jj);
        for (int i = 0; i < SW; ++i) {
            SourceTexel st;
            if (src.texel(r, i, st)) {
                p[2 * i] = st.x;
                p[2 * i + 1] = st.y;
                a[i] = st.sr;
            } else {
                p[2 * i] = std::numeric_limits<double>::quiet_NaN();
            }
        }
    };
    // Footprints inside one texel are summed here while consecutive texels
    // land in the same output texel (a run), then added at once.
    std::size_t runT = 0;
    double run[4] = {0, 0, 0, 0};
    bool inRun = false;
    auto flush = [&] {
        if (!inRun) return;
        double* q = q0 + runT * S;
        for (int c = 0; c < 4; ++c) q[c] += run[c];
        run[0] = run[1] = run[2] = run[3] = 0.0;
        inRun = false;
    };
    std::size_t lastT = ~std::size_t(0);
    bool lastHasData = false;
    fill(j0 - 1);
    fill(j0);
    for (int j = j0; j < j1; ++j) {
        fill(j + 1);
        const float* row = ctx.level.row(j);
        const double* pc = pos.data() + std::size_t(2) * SW * slot(j);
        const double* pp = pos.data() + std::size_t(2) * SW * slot(j - 1);
        const double* pn = pos.data() + std::size_t(2) * SW * slot(j + 1);
        const double* sc = srs.data() + std::size_t(SW) * slot(j);
        const unsigned char* sunRow = sunHot ? sunHot + ctx.rowBlock[j] : nullptr;
        for (int i = 0; i < SW; ++i) {
            const double x = pc[2 * i], y = pc[2 * i + 1];
            if (std::isnan(x)) continue;
            const double sr = sc[i];
            const int ti = std::clamp(static_cast<int>(x), 0, W - 1), tj = std::clamp(static_cast<int>(y), 0, H - 1);
            const std::size_t t = std::size_t(tj) * W + ti;
            if (t != lastT) {  // consecutive texels mostly land in the same output texel: one load per run
                lastT = t;
                lastHasData = outSr[t] > 0.0;
            }
            if (!lastHasData) continue;  // landed on an empty texel (rounding at a disc's rim)
            // the steps to the neighbouring column and row
            int il = i - 1, ir = i + 1;
            if constexpr (Source::kWrapsU) {
                if (il < 0) il += SW;
                if (ir >= SW) ir -= SW;
            }
            double e1x = 0, e1y = 0, e2x = 0, e2y = 0;
            const bool s1 = stepTo(il >= 0 ? pc + 2 * il : nullptr, pc + 2 * i, ir < SW ? pc + 2 * ir : nullptr, e1x, e1y);
            const bool s2 = stepTo(pp + 2 * i, pc + 2 * i, pn + 2 * i, e2x, e2y);
            // Footprint half-extents in output texels, per axis: |E1| / 2 and |E2| / 2 projected.
            const double ax = 0.5 * std::fabs(e1x), bx = 0.5 * std::fabs(e2x);
            const double ay = 0.5 * std::fabs(e1y), by = 0.5 * std::fabs(e2y);
            const double hx = (s1 && s2) ? ax + bx : HUGE_VAL, hy = (s1 && s2) ? ay + by : HUGE_VAL;
            const float* p = row + std::size_t(i) * channels;
            const bool sunHit = sunRow && sunRow[colB[i]];
            const double cx = std::floor(x), cy = std::floor(y);
            // the part of a footprint in its own texel joins the run
            auto addToRun = [&](double w) {
                if (!inRun || t != runT) {
                    flush();
                    runT = t;
                    inRun = true;
                }
                run[0] += w * p[0];
                run[1] += w * p[1];
                run[2] += w * p[2];
                run[3] += w;
            };
            if (!sunHit && hx <= 0.5 && hy <= 0.5 && x - hx >= cx && x + hx <= cx + 1 && y - hy >= cy &&
                y + hy <= cy + 1) {
                addToRun(sr);  // inside the texel (most footprints)
                continue;
            }
            if (sunHit) q0[t * S + 4] += 1.0;
            if (hx > 0.5 || hy > 0.5) {
                // Wider than a texel: shared among the texels it reaches (up
                // to kWideSplit per side) by the same shares per axis; past
                // that, or across an edge, kept here and flagged with the
                // texels it reaches.
                const int x0 = floorToInt(x - hx), x1 = floorToInt(x + hx), y0 = floorToInt(y - hy), y1 = floorToInt(y + hy);
                bool split = hx <= kWideSplit && hy <= kWideSplit;
                constexpr int kSpan = 2 * kWideSplitSpan + 1;
                double wx[kSpan], wy[kSpan];
                long long cell[kSpan][kSpan];  // the texel of each cell, or t for a rounding sliver past an edge
                if (split) {
                    for (int c = x0; c <= x1; ++c)
                        wx[c - x0] = trapezoidCdf(c + 1 - x, ax, bx) - trapezoidCdf(c - x, ax, bx);
                    for (int r = y0; r <= y1; ++r)
                        wy[r - y0] = trapezoidCdf(r + 1 - y, ay, by) - trapezoidCdf(r - y, ay, by);
                    for (int r = y0; r <= y1 && split; ++r)
                        for (int c = x0; c <= x1 && split; ++c) {
                            long long n = ctx.nb.index(ti, tj, c - ti, r - tj);
                            const bool valid = n >= 0 && outSr[std::size_t(n)] > 0.0;
                            split = valid || !(wx[c - x0] * wy[r - y0] > kSliver);
                            cell[r - y0][c - x0] = valid ? n : static_cast<long long>(t);
                        }
                }
                if (split) {
                    for (int r = y0; r <= y1; ++r)
                        for (int c = x0; c <= x1; ++c) {
                            if (!(wx[c - x0] * wy[r - y0] > 0.0)) continue;  // the parallelogram misses the cell's row or column
                            const double f = clippedShare(x, y, e1x, e1y, e2x, e2y, c, r, c + 1, r + 1);
                            if (!(f > 0.0)) continue;
                            double* q = q0 + std::size_t(cell[r - y0][c - x0]) * S;
                            for (int k = 0; k < 3; ++k) q[k] += sr * f * p[k];
                            q[3] += sr * f;
                        }
                    continue;
                }
                double* q = q0 + t * S;
                for (int c = 0; c < 3; ++c) q[c] += sr * p[c];
                q[3] += sr;
                q[4] += 1.0;
                // the texels it reaches (image neighbours)
                const int rx = static_cast<int>(std::min({double(W), kFlagReach, std::ceil(hx)}));
                const int ry = static_cast<int>(std::min({double(H), kFlagReach, std::ceil(hy)}));
                for (int dj = -ry; dj <= ry; ++dj)
                    for (int di = -rx; di <= rx; ++di) {
                        const long long n = ctx.nb.index(ti, tj, di, dj);
                        if (n >= 0) q0[std::size_t(n) * S + 4] += 1.0;
                    }
                continue;
            }
            // A footprint no wider than the texel reaches past at most one edge
            // per axis: parts (0, 0), (sx, 0), (0, sy), (sx, sy).
            double fx[3], fy[3];
            fx[0] = trapezoidCdf(cx - x, ax, bx);
            fx[2] = 1.0 - trapezoidCdf(cx + 1 - x, ax, bx);
            fx[1] = 1.0 - fx[0] - fx[2];
            fy[0] = trapezoidCdf(cy - y, ay, by);
            fy[2] = 1.0 - trapezoidCdf(cy + 1 - y, ay, by);
            fy[1] = 1.0 - fy[0] - fy[2];
            const int sx = fx[0] > 0.0 ? -1 : (fx[2] > 0.0 ? 1 : 0), sy = fy[0] > 0.0 ? -1 : (fy[2] > 0.0 ? 1 : 0);
            // The shares past one edge are exact (trapezoidCdf); past a
            // corner the part is the parallelogram clipped by that quadrant,
            // and the parts beside it are the edge shares less it.
            const double fxs = sx ? fx[sx + 1] : 0.0, fys = sy ? fy[sy + 1] : 0.0;
            double corner = 0.0;
            if (sx && sy) {
                const double inf = HUGE_VAL;
                corner = std::min({fxs, fys, clippedShare(x, y, e1x, e1y, e2x, e2y, sx < 0 ? -inf : cx + 1, sy < 0 ? -inf : cy + 1,
                                                          sx < 0 ? cx : inf, sy < 0 ? cy : inf)});
            }
            auto add = [&](int di, int dj, double f) {
                long long n = ctx.nb.index(ti, tj, di, dj);
                if (n < 0 || !(outSr[std::size_t(n)] > 0.0)) {
                    // past a pole, the image's edge, the other paraboloid
                    // disc or onto an empty texel: kept here, and the texel
                    // flagged unless the part is a rounding sliver
                    n = static_cast<long long>(t);
                    if (f > kSliver) q0[t * S + 4] += 1.0;
                }
                const double wgt = sr * f;
                double* q = q0 + std::size_t(n) * S;
                for (int c = 0; c < 3; ++c) q[c] += wgt * p[c];
                q[3] += wgt;
            };
            addToRun(sr * std::max(0.0, 1.0 - fxs - fys + corner));
            if (sx) add(sx, 0, fxs - corner);
            if (sy) add(0, sy, fys - corner);
            if (sx && sy) add(sx, sy, corner);
        }
    }
    flush();
}

}  // namespace

SplatSums splatTexels(const Image& level, Layout from, Layout to, int W, int H, const dmat3& worldFromFile,
                      const HotMask* sun, int levelScale, const ExecOptions& exec) {
    constexpr int S = SplatSums::kStride;
    SplatSums out;
    out.width = W;
    out.height = H;
    const std::size_t texels = std::size_t(W) * H;
    const LayoutMap sm(from, level.width, level.height), dm(to, W, H);
    const bool rotate = worldFromFile != dmat3(1.0);
    assert(!isCubeLayout(to));
    const Neighbours nb{to, W, H};
    const bool sunFlags = sun && sun->any && from == Layout::latlong;

    out.solidAngles = outputSolidAngles(to, W, H);

    // Latlong sources: a row's height, radius and solid angle, a column's
    // horizontal unit vector, and the sun mask's block of each.
    const int SW = level.width, SH = level.height;
    std::vector<double> rowY, rowR, rowSr, colX, colZ;
    std::vector<int> rowBlock, colBlock;
    if (from == Layout::latlong) {
        rowY.resize(SH), rowR.resize(SH), rowSr.resize(SH), colX.resize(SW), colZ.resize(SW);
        for (int j = 0; j < SH; ++j) {
            dvec3 w;
            sm.texelDirection(0, j, w);
            rowY[j] = w.y;
            rowR[j] = std::sqrt(std::max(0.0, 1.0 - w.y * w.y));
            rowSr[j] = sm.texelSolidAngle(0, j);
        }
        for (int i = 0; i < SW; ++i) {
            dvec3 w;
            sm.texelDirection(i, SH / 2, w);
            const double r = std::sqrt(w.x * w.x + w.z * w.z);
            colX[i] = w.x / r;
            colZ[i] = w.z / r;
        }
        if (sunFlags) {
            const int B = HotMask::kHotBlock;
            rowBlock.resize(SH), colBlock.resize(SW);
            for (int j = 0; j < SH; ++j)
                rowBlock[j] = std::clamp(floorToInt((j + 0.5) * levelScale) / B, 0, sun->bh - 1) * sun->bw;
            for (int i = 0; i < SW; ++i) colBlock[i] = std::clamp(floorToInt((i + 0.5) * levelScale) / B, 0, sun->bw - 1);
        }
    }
    const SplatContext ctx{level, W, H, nb, out.solidAngles, sunFlags ? sun : nullptr, rowBlock, colBlock};

    // Bands: a fixed count from the sizes (at most 4, and at most 32 MB of
    // accumulators: each is fresh memory the kernel zeroes, 8 ms per 60 MB),
    // each summed in row order.
    const double bandBytes = double(texels) * S * sizeof(double);
    const int bands = std::clamp(static_cast<int>(std::min(4.0, (32.0 * (1 << 20)) / bandBytes)), 1, std::max(1, SH));
    std::vector<std::vector<double>> acc(bands);

    auto splatBand = [&](int b) {
        std::vector<double>& sums = acc[b];
        sums.assign(texels * S, 0.0);
        const int j0 = static_cast<int>(static_cast<long long>(SH) * b / bands);
        const int j1 = static_cast<int>(static_cast<long long>(SH) * (b + 1) / bands);
        auto withPixel = [&](auto&& body) {
            if (to == Layout::latlong)
                body(LatlongPixel{double(W), double(H)});
            else if (to == Layout::octahedral)
                body(OctaPixel{double(W), double(H)});
            else
                body(MapPixel{&dm, double(W), double(H)});
        };
        if (from == Layout::latlong) {
            withPixel([&](const auto& px) {
                using P = std::decay_t<decltype(px)>;
                splatRows(ctx, LatlongSource<P>{rowY, rowR, rowSr, colX, colZ, worldFromFile, rotate, px},
                          j0, j1, sums);
            });
        } else {
            withPixel([&](const auto& px) {
                using P = std::decay_t<decltype(px)>;
                splatRows(ctx, MapSource<P>{sm, worldFromFile, rotate, px}, j0, j1, sums);
            });
        }
    };
    std::atomic<int> done{0};
    auto band = [&](int b) {
        splatBand(b);
        if (exec.progress) exec.progress(0.9 * (done.fetch_add(1) + 1) / bands);  // the gather of flagged texels: the rest
    };
    auto run = [&] {
        if (exec.threads == 1 || bands == 1) {
            for (int b = 0; b < bands; ++b) band(b);
        } else {
            tbb::parallel_for(0, bands, band);
        }
    };
    if (exec.threads > 1) {
        tbb::task_arena arena(exec.threads);
        arena.execute(run);
    } else {
        run();
    }
    out.sums = std::move(acc[0]);
    for (int b = 1; b < bands; ++b)
        for (std::size_t k = 0; k < out.sums.size(); ++k) out.sums[k] += acc[b][k];
    return out;
}

}  // namespace ibl::detail
