// The exact area average into cube layouts: see convert_area.h.
#include "convert_area.h"

#include <algorithm>
#include <atomic>
#include <cassert>
#include <cmath>
#include <cstring>

#include <memory>

#include <tbb/enumerable_thread_specific.h>
#include <tbb/task_arena.h>

#include "huge_pages.h"
#include "maps.h"
#include "parallel.h"

namespace ibl::detail {
namespace {

// A polygon in a face's texel coordinates (x, y in [0, N] on the face).
// Sources give 4 vertices; each clip by a line adds at most one.
constexpr int kMaxVerts = 24;
struct Poly {
    int n = 0;
    double x[kMaxVerts], y[kMaxVerts];
};

// out = the part of `in` where sign * (coordinate `axis` - bound) >= 0
// (Sutherland-Hodgman against one line; right for concave polygons too:
// the bridges it leaves have no area).
inline void clipLine(const Poly& in, Poly& out, int axis, double bound, double sign) {
    const double* c = axis ? in.y : in.x;
    int m = 0;
    for (int k = 0; k < in.n; ++k) {
        const int l = k + 1 < in.n ? k + 1 : 0;
        const double a = sign * (c[k] - bound), b = sign * (c[l] - bound);
        if (a >= 0.0 && m < kMaxVerts) out.x[m] = in.x[k], out.y[m] = in.y[k], ++m;
        if ((a >= 0.0) != (b >= 0.0) && m < kMaxVerts) {
            const double t = a / (a - b);
            out.x[m] = in.x[k] + t * (in.x[l] - in.x[k]);
            out.y[m] = in.y[k] + t * (in.y[l] - in.y[k]);
            if (axis) out.y[m] = bound;
            else out.x[m] = bound;
            ++m;
        }
    }
    out.n = m;
}

// lo / hi = the parts of `in` below / above the line coordinate `axis` =
// bound, in one pass (clipLine's two sides).
inline void clipBoth(const Poly& in, Poly& lo, Poly& hi, int axis, double bound) {
    const double* c = axis ? in.y : in.x;
    int nl = 0, nh = 0;
    for (int k = 0; k < in.n; ++k) {
        const int l = k + 1 < in.n ? k + 1 : 0;
        const double a = c[k] - bound, b = c[l] - bound;
        if (a <= 0.0 && nl < kMaxVerts) lo.x[nl] = in.x[k], lo.y[nl] = in.y[k], ++nl;
        if (a >= 0.0 && nh < kMaxVerts) hi.x[nh] = in.x[k], hi.y[nh] = in.y[k], ++nh;
        if ((a < 0.0 && b > 0.0) || (a > 0.0 && b < 0.0)) {
            const double t = a / (a - b);
            double px = in.x[k] + t * (in.x[l] - in.x[k]), py = in.y[k] + t * (in.y[l] - in.y[k]);
            if (axis) py = bound;
            else px = bound;
            if (nl < kMaxVerts) lo.x[nl] = px, lo.y[nl] = py, ++nl;
            if (nh < kMaxVerts) hi.x[nh] = px, hi.y[nh] = py, ++nh;
        }
    }
    lo.n = nl;
    hi.n = nh;
}

// A polygon's area and first and second moments about (ox, oy), signed by
// its orientation (shoelace and its moment forms, relative to the point:
// no cancellation): a = integral 1, mx = integral x, ixx = integral x^2,
// ixy = integral x y over the polygon (x, y relative to the point).
struct Moments {
    double a = 0, mx = 0, my = 0, ixx = 0, ixy = 0, iyy = 0;
    Moments operator-(const Moments& o) const {
        return {a - o.a, mx - o.mx, my - o.my, ixx - o.ixx, ixy - o.ixy, iyy - o.iyy};
    }
    Moments operator+(const Moments& o) const {
        return {a + o.a, mx + o.mx, my + o.my, ixx + o.ixx, ixy + o.ixy, iyy + o.iyy};
    }
};
inline Moments moments(const Poly& p, double ox, double oy) {
    double a2 = 0, sx = 0, sy = 0, sxx = 0, sxy = 0, syy = 0;
    for (int k = 0; k < p.n; ++k) {
        const int l = k + 1 < p.n ? k + 1 : 0;
        const double x1 = p.x[k] - ox, y1 = p.y[k] - oy, x2 = p.x[l] - ox, y2 = p.y[l] - oy;
        const double cr = x1 * y2 - x2 * y1;
        a2 += cr;
        sx += cr * (x1 + x2);
        sy += cr * (y1 + y2);
        sxx += cr * (x1 * x1 + x1 * x2 + x2 * x2);
        syy += cr * (y1 * y1 + y1 * y2 + y2 * y2);
        sxy += cr * (x1 * y2 + 2.0 * (x1 * y1 + x2 * y2) + x2 * y1);
    }
    return {0.5 * a2, sx / 6.0, sy / 6.0, sxx / 12.0, sxy / 24.0, syy / 12.0};
}

// A face's axis, right and down vectors as signed components (kFaceBasis
// holds signed unit axes).
struct FaceAxes {
    int ai, ri, di;
    double as, rs, ds;
};
FaceAxes faceAxes(int f) {
    auto pick = [](const dvec3& v, int& i, double& s) {
        i = v.x != 0 ? 0 : v.y != 0 ? 1 : 2;
        s = v[i];
    };
    FaceAxes fa{};
    pick(kFaceBasis[f].axis, fa.ai, fa.as);
    pick(kFaceBasis[f].right, fa.ri, fa.rs);
    pick(kFaceBasis[f].down, fa.di, fa.ds);
    return fa;
}

constexpr int kMaxSrcVerts = 4;

// A latlong source: one patch wrapping in x. Directions from separable
// tables: w = (r cx, y, r cz) with (y, r) per row of corners and (cx, cz)
// per column of corners and of the parallels' midpoints.
struct LatlongPatch {
    static constexpr bool kLens = true;  // its parallels are arcs: lens terms (FaceSums)
    int w, h;
    std::vector<double> rowY, rowR, rowSr;  // h + 1 corner rows; rowSr: h texel rows
    std::vector<double> colX, colZ;         // 2 w: column x's corner, then its midpoint
    const Image* img;
    explicit LatlongPatch(const Image& src) : w(src.width), h(src.height), img(&src) {
        const LayoutMap sm(Layout::latlong, w, h);
        rowY.resize(h + 1), rowR.resize(h + 1), rowSr.resize(h);
        for (int y = 0; y <= h; ++y) {
            dvec3 d;
            sm.toDirection(0.5 / w, double(y) / h, d);
            const double yy = y == 0 ? 1.0 : y == h ? -1.0 : d.y;  // the poles exact
            rowY[y] = yy;
            rowR[y] = (y == 0 || y == h) ? 0.0 : std::sqrt(std::max(0.0, 1.0 - yy * yy));
            if (y < h) rowSr[y] = sm.texelSolidAngle(0, y);
        }
        colX.resize(std::size_t(w) * 2), colZ.resize(colX.size());
        for (int x = 0; x < w; ++x)
            for (int k = 0; k <= 1; ++k) {
                dvec3 d;
                sm.toDirection((x + 0.5 * k) / w, 0.5, d);
                const double r = std::sqrt(d.x * d.x + d.z * d.z);
                colX[std::size_t(x) * 2 + k] = d.x / r;
                colZ[std::size_t(x) * 2 + k] = d.z / r;
            }
    }
    int patches() const { return 1; }
    int width(int) const { return w; }
    int height(int) const { return h; }
    bool wraps() const { return true; }
    dvec3 at(int y, std::size_t c) const { return {rowR[y] * colX[c], rowY[y], rowR[y] * colZ[c]}; }
    dvec3 corner(int, int x, int y) const { return at(y, std::size_t(x == w ? 0 : x) * 2); }
    // the corners of texel (x, y) in order around it: the top edge left to
    // right, the bottom edge right to left (its parallels as chords)
    int vertices(int, int x, int y, dvec3* v) const {
        const std::size_t c0 = std::size_t(x) * 2, c1 = std::size_t(x + 1 == w ? 0 : x + 1) * 2;
        v[0] = at(y, c0), v[1] = at(y, c1), v[2] = at(y + 1, c1), v[3] = at(y + 1, c0);
        return 4;
    }
    // the midpoints of its parallels (top, bottom): the arcs' points
    // between the chords' ends v[0] -> v[1] and v[2] -> v[3]
    void midpoints(int, int x, int y, dvec3& top, dvec3& bottom) const {
        const std::size_t c = std::size_t(x) * 2 + 1;
        top = at(y, c), bottom = at(y + 1, c);
    }
    double solidAngle(int, int, int y) const { return rowSr[y]; }
    const float* value(int, int x, int y) const { return img->at(x, y); }
};

// A cube source: one patch per face, in the face's own texel coordinates
// (the cell's rotation applied when reading the value).
struct CubePatch {
    static constexpr bool kLens = false;  // great-circle edges: its polygons are exact
    int N;
    const Image* img;
    const CubeGrid* grid;
    std::vector<double> sr;  // N x N: a face texel's solid angle (every face the same)
    CubePatch(const Image& src, Layout from)
        : N(cubeFaceSize(from, src.width, src.height)), img(&src), grid(&cubeGrid(from)), sr(faceTexelSolidAngles(N)) {}
    int patches() const { return 6; }
    int width(int) const { return N; }
    int height(int) const { return N; }
    bool wraps() const { return false; }
    dvec3 corner(int f, int x, int y) const {
        const FaceBasis& fb = kFaceBasis[f];
        return fb.axis + (2.0 * x / N - 1.0) * fb.right + (2.0 * y / N - 1.0) * fb.down;
    }
    int vertices(int f, int x, int y, dvec3* v) const {
        v[0] = corner(f, x, y);
        v[1] = corner(f, x + 1, y);
        v[2] = corner(f, x + 1, y + 1);
        v[3] = corner(f, x, y + 1);
        return 4;
    }
    void midpoints(int, int, int, dvec3&, dvec3&) const {}
    double solidAngle(int, int x, int y) const { return sr[std::size_t(y) * N + x]; }
    const float* value(int f, int x, int y) const {
        const CubeCell& c = grid->cells[f];
        const int i = c.rotated180 ? N - 1 - x : x, j = c.rotated180 ? N - 1 - y : y;
        return img->at(c.col * N + i, c.row * N + j);
    }
};

// Runs body(k) for k in [0, n) on exec's threads (parallel.h), without
// its progress (each pass reports its own).
template <class Body>
void forEach(int n, const ExecOptions& exec, Body&& body) {
    ExecOptions quiet;
    quiet.threads = exec.threads;
    parallelEachRow(n, quiet, body);
}

// Per patch texel: the faces it may reach (bit f), from its own and its
// neighbours' corners (a texel reaching face F has a vertex in F or shares
// an edge with one that has; the labels of its 3 x 3 neighbourhood cover
// both). A patch's border texels (and a latlong's polar rows) may reach any
// face past the border: all faces.
template <class Src>
std::vector<std::uint8_t> faceMasks(const Src& s, int p, const dmat3& M, bool rotate, const ExecOptions& exec) {
    const int w = s.width(p), h = s.height(p);
    const int cw = s.wraps() ? w : w + 1;  // corner columns
    std::vector<std::uint8_t> corner(std::size_t(cw) * (h + 1)), own(std::size_t(w) * h), mask(std::size_t(w) * h);
    auto rows = [&](int n, auto&& body) { forEach(n, exec, body); };
    rows(h + 1, [&](int y) {
        for (int x = 0; x < cw; ++x) {
            dvec3 d = s.corner(p, x, y);
            if (rotate) d = M * d;
            corner[std::size_t(y) * cw + x] = static_cast<std::uint8_t>(1u << dirFace(d));
        }
    });
    // own: the texel's four corners; then the OR over its 3 x 3 neighbourhood
    // (rows, then columns; a latlong wraps in x)
    rows(h, [&](int y) {
        const std::uint8_t* c0 = corner.data() + std::size_t(y) * cw;
        const std::uint8_t* c1 = c0 + cw;
        std::uint8_t* o = own.data() + std::size_t(y) * w;
        for (int x = 0; x + 1 < cw; ++x) o[x] = c0[x] | c0[x + 1] | c1[x] | c1[x + 1];
        if (s.wraps()) o[w - 1] = c0[w - 1] | c0[0] | c1[w - 1] | c1[0];
    });
    rows(h, [&](int y) {
        std::uint8_t* m = mask.data() + std::size_t(y) * w;
        if (y == 0 || y == h - 1) {  // the border rows: every face
            std::fill(m, m + w, std::uint8_t(0x3f));
            return;
        }
        const std::uint8_t* a = own.data() + std::size_t(y - 1) * w;
        const std::uint8_t* b = a + w;
        const std::uint8_t* c = b + w;
        for (int x = 0; x < w; ++x) m[x] = a[x] | b[x] | c[x];  // the rows
        const std::uint8_t first = m[0], last = m[w - 1];
        std::uint8_t left = s.wraps() ? last : 0;
        for (int x = 0; x < w; ++x) {  // the columns
            const std::uint8_t here = m[x];
            const std::uint8_t right = x + 1 < w ? m[x + 1] : (s.wraps() ? first : 0);
            m[x] = left | here | right;
            left = here;
        }
        if (!s.wraps()) m[0] = m[w - 1] = 0x3f;  // the border columns
    });
    return mask;
}

// One output face's accumulators and the texel loop's scratch.
struct FaceSums {
    int N;
    double half, invHalf, unit;  // unit: solid angle per texel^2 at the face centre, (2 / N)^2
    std::vector<double> acc;     // N x N x (r, g, b, w)
    // parts of the current texel: cell index and weight
    static constexpr int kMaxParts = 64;
    int parts = 0;
    std::size_t cellOf[kMaxParts];
    double weightOf[kMaxParts];
    // accumulators: N x N x 4 when summing, none when recording
    FaceSums(int n, bool summing)
        : N(n), half(0.5 * n), invHalf(2.0 / n), unit(4.0 / (double(n) * n)),
          acc(summing ? std::size_t(n) * n * 4 : 0, 0.0) {}
    // Recording (the symmetric path): the parts landing in the cells `idOf`
    // marks go to `rec` as (source texel, cell, weight) instead of the sums.
    // A run of n texels of one row with one weight each (the texels wholly
    // inside one output texel weigh their row's solid angle) makes one record.
    // The row is the caller's: records from rowFirst on are of the row being
    // scanned (FaceScan::row).
    struct Record {
        std::int32_t id;  // the cell's
        std::uint32_t xn;  // the texels x .. x + n - 1 of the row: x | n << 16
        double w;
    };
    std::vector<Record>* rec = nullptr;
    const std::int32_t* idOf = nullptr;  // per cell: its id, or -1 (not recorded)
    std::size_t rowFirst = 0;
    std::int32_t curX = 0;  // the texel being cut
    void add(std::size_t cell, double wgt, const float* L) {
        if (rec) {
            const std::int32_t id = idOf[cell];
            if (id < 0) return;
            if (rec->size() > rowFirst) {
                Record& last = rec->back();
                const std::uint32_t x = last.xn & 0xffff, n = last.xn >> 16;
                if (last.id == id && x + n == std::uint32_t(curX) && last.w == wgt && n < 0xffff) {
                    last.xn += 1u << 16;
                    return;
                }
            }
            rec->push_back({id, std::uint32_t(curX) | 1u << 16, wgt});
            return;
        }
        double* o = acc.data() + cell * 4;
        o[0] += wgt * L[0];
        o[1] += wgt * L[1];
        o[2] += wgt * L[2];
        o[3] += wgt;
    }
    // The current texel's density, quadratic about a point o near it (the
    // vertices' mean): rho(c) ~= rho0 (1 + g . d + d^T H d / 2), d = c - o,
    // so a part's measure integral_P rho = rho0 (|P| + g . M_P + (H : I_P) / 2)
    // from its first and second moments about o: additive over parts like
    // the area. The model's error is rho's third-order term, ~1e-6 of a
    // part at 128^2 faces (the linear model's second-order term was 1e-4
    // there, at face corners).
    double ox = 0, oy = 0, rho0 = 0, gx = 0, gy = 0, hxx = 0, hxy = 0, hyy = 0, sign = 1;
    Moments begin(const Poly& q) {
        double sx = 0, sy = 0;
        for (int k = 0; k < q.n; ++k) sx += q.x[k], sy += q.y[k];
        ox = sx / q.n, oy = sy / q.n;
        // rho = g^(-3/2), g = 1 + a^2 + b^2, a = x s - 1: rho_a / rho = -3a / g,
        // rho_aa / rho = (15 a^2 - 3 g) / g^2, rho_ab / rho = 15 a b / g^2
        const double s = invHalf, a = ox * s - 1.0, b = oy * s - 1.0, g = 1.0 + a * a + b * b;
        rho0 = unit / (g * std::sqrt(g));
        gx = -3.0 * a * s / g;
        gy = -3.0 * b * s / g;
        const double s2 = s * s / (g * g);
        hxx = (15.0 * a * a - 3.0 * g) * s2;
        hyy = (15.0 * b * b - 3.0 * g) * s2;
        hxy = 15.0 * a * b * s2;
        Moments m = moments(q, ox, oy);
        sign = m.a < 0 ? -1.0 : 1.0;
        return m;
    }
    double weight(const Moments& m) const {
        return sign * rho0 *
               (m.a + gx * m.mx + gy * m.my + 0.5 * (hxx * m.ixx + 2.0 * hxy * m.ixy + hyy * m.iyy));
    }
    // Lens terms (a latlong source): a parallel edge of the polygon is the
    // chord P0 -> P1 of an arc through M (the arc's midpoint). The region
    // between them is, to O(d phi^4), a parabolic segment of signed area
    // (2/3) cross(M - P0, P1 - P0) against the polygon's orientation (4/3 of
    // the triangle P0 M P1: Archimedes), spread along the chord as
    // 6 t (1 - t) dt; its share between the chord's crossings with the
    // texel lines goes to the cell there, measured by the density at the
    // share's midpoint. The lens is ~1e-4 of a texel thick (the bow
    // sin(theta) cos(theta) d phi^2 / 8 over d theta), so which side of a
    // line it lies on does not matter.
    static constexpr int kMaxCross = 16;
    int lenses = 0;
    double lp0x[2], lp0y[2], lp1x[2], lp1y[2], lmx[2], lmy[2];
    double densityWeight(double area, double cx, double cy) const {
        const double x = cx - ox, y = cy - oy;
        return sign * rho0 * area * (1.0 + gx * x + gy * y + 0.5 * (hxx * x * x + 2.0 * hxy * x * y + hyy * y * y));
    }
    // put(i, j, w) for each share: the chord cut at its crossings with the
    // texel lines inside [i0, i1] x [j0, j1] and with the face's edges (a
    // texel across them: partOnFace), each share's cell the one of its
    // midpoint; shares past the face's square are left to the face they
    // lie on
    template <class Put>
    void lensParts(int i0, int i1, int j0, int j1, Put&& put) const {
        for (int e = 0; e < lenses; ++e) {
            const double x0 = lp0x[e], y0 = lp0y[e], dx = lp1x[e] - x0, dy = lp1y[e] - y0;
            const double area = (2.0 / 3.0) * ((lmx[e] - x0) * dy - (lmy[e] - y0) * dx);
            if (area == 0.0) continue;
            double t[kMaxCross];
            int nt = 1;
            t[0] = 0.0;
            auto cross = [&](double a, double d, double line) {  // a + t d = line, 0 < t < 1
                if ((a - line) * (a + d - line) < 0.0 && nt < kMaxCross - 1) {
                    const double v = (line - a) / d;
                    int k = nt++;
                    for (; t[k - 1] > v; --k) t[k] = t[k - 1];  // insertion: t stays sorted
                    t[k] = v;
                }
            };
            for (int i = i0 + 1; i <= i1; ++i) cross(x0, dx, i);
            for (int j = j0 + 1; j <= j1; ++j) cross(y0, dy, j);
            cross(x0, dx, 0.0), cross(x0, dx, N), cross(y0, dy, 0.0), cross(y0, dy, N);
            t[nt++] = 1.0;
            for (int k = 0; k + 1 < nt; ++k) {
                const double ta = t[k], tb = t[k + 1];
                const double share = tb * tb * (3.0 - 2.0 * tb) - ta * ta * (3.0 - 2.0 * ta);
                const double tm = 0.5 * (ta + tb), cx = x0 + tm * dx, cy = y0 + tm * dy;
                if (!(cx >= 0.0 && cy >= 0.0 && cx <= double(N) && cy <= double(N))) continue;
                const int i = std::clamp(static_cast<int>(std::floor(cx)), i0, i1);
                const int j = std::clamp(static_cast<int>(std::floor(cy)), j0, j1);
                put(i, j, densityWeight(area * share, cx, cy));
            }
        }
    }
    void part(const Poly& q, int i, int j, const float* L, bool keep) {
        const double wgt = weight(moments(q, ox, oy));
        if (!(wgt > 0.0)) return;
        const std::size_t cell = std::size_t(j) * N + i;
        if (keep && parts < kMaxParts) {
            cellOf[parts] = cell;
            weightOf[parts++] = wgt;
        } else {
            add(cell, wgt, L);
        }
    }
    // The polygon (after begin) cut among the texels of columns [i0, i1]
    // and rows [j0, j1], with its lenses. sr > 0: the texel lies on this
    // face, its parts scaled to its solid angle sr; else the parts' own
    // measures. Up to 2 x 2 texels by inclusion-exclusion of the parts left
    // of the column line (Lm), above the row line (Tm) and both (Qm);
    // larger spans by split. `poly` is used as scratch.
    void cut(Poly& poly, const Moments& whole, int i0, int i1, int j0, int j1, const float* L, double sr) {
        if (i1 - i0 <= 1 && j1 - j0 <= 1) {
            double w4[4] = {0.0, 0.0, 0.0, 0.0};  // (i0, j0), (i1, j0), (i0, j1), (i1, j1)
            const double X = i0 + 1, Y = j0 + 1;
            if (i1 == i0 && j1 == j0) {
                w4[0] = weight(whole);
            } else if (j1 == j0) {
                clipLine(poly, colBuf, 0, X, -1.0);
                const Moments l = moments(colBuf, ox, oy);
                w4[0] = weight(l), w4[1] = weight(whole - l);
            } else if (i1 == i0) {
                clipLine(poly, colBuf, 1, Y, -1.0);
                const Moments t = moments(colBuf, ox, oy);
                w4[0] = weight(t), w4[2] = weight(whole - t);
            } else {
                clipLine(poly, colBuf, 0, X, -1.0);
                clipLine(colBuf, cellBuf, 1, Y, -1.0);
                clipLine(poly, bufA, 1, Y, -1.0);
                const Moments l = moments(colBuf, ox, oy), q = moments(cellBuf, ox, oy), t = moments(bufA, ox, oy);
                w4[0] = weight(q), w4[1] = weight(t - q), w4[2] = weight(l - q), w4[3] = weight(whole - l - t + q);
            }
            lensParts(i0, i1, j0, j1, [&](int i, int j, double w) { w4[(i - i0) + 2 * (j - j0)] += w; });
            // a lens share larger than its cell's sliver (a texel line between
            // chord and arc) leaves the cell nothing: the kept parts carry sr
            const double total = std::max(w4[0], 0.0) + std::max(w4[1], 0.0) + std::max(w4[2], 0.0) + std::max(w4[3], 0.0);
            const double scale = sr > 0.0 ? (total > 0.0 ? sr / total : 0.0) : 1.0;
            for (int k = 0; k < 4; ++k) {
                const double wgt = w4[k] * scale;
                if (wgt > 0.0) add(std::size_t(k < 2 ? j0 : j1) * N + (k & 1 ? i1 : i0), wgt, L);
            }
            return;
        }
        const bool keep = sr > 0.0;
        split(poly, i0, i1, j0, j1, L, keep);
        lensParts(i0, i1, j0, j1, [&](int i, int j, double w) {
            const std::size_t cell = std::size_t(j) * N + i;
            if (keep) {  // into the cell's held part (one record a cell)
                for (int k = 0; k < parts; ++k)
                    if (cellOf[k] == cell) {
                        weightOf[k] += w;
                        return;
                    }
                if (parts < kMaxParts) {
                    cellOf[parts] = cell;
                    weightOf[parts++] = w;
                    return;
                }
            }
            add(cell, w, L);
        });
        if (keep) flushParts(sr, L);
    }
    // The polygon (within the face) cut into the texels of columns
    // [i0, i1] and rows [j0, j1] it spans: column strips, then each strip's
    // rows. keep: the parts are held (then scaled to the texel's own solid
    // angle by flushParts). `poly` is used as scratch.
    void split(Poly& poly, int i0, int i1, int j0, int j1, const float* L, bool keep) {
        Poly* rest = &poly;  // the polygon's part right of the strips done
        Poly* other = &bufA;
        for (int i = i0; i <= i1 && rest->n >= 3; ++i) {
            Poly* strip;
            if (i < i1) {
                clipBoth(*rest, colBuf, *other, 0, double(i + 1));
                std::swap(rest, other);
                strip = &colBuf;
            } else {
                strip = rest;
            }
            if (strip->n < 3) continue;
            // the strip's rows: the part below each row's line is the cell
            Poly* up = strip;
            Poly* spare = strip == &colBuf ? &bufB : &bufC;
            Poly* spare2 = &bufD;
            for (int j = j0; j <= j1 && up->n >= 3; ++j) {
                if (j == j1) {
                    part(*up, i, j, L, keep);
                    break;
                }
                clipBoth(*up, cellBuf, *spare, 1, double(j + 1));
                if (cellBuf.n >= 3) part(cellBuf, i, j, L, keep);
                up = spare;
                std::swap(spare, spare2);
                if (spare == up) spare = spare2;
            }
        }
    }
    Poly bufA, bufB, bufC, bufD, colBuf, cellBuf;  // split's scratch
    // The held parts, scaled so they sum to the texel's solid angle sr.
    void flushParts(double sr, const float* L) {
        double total = 0.0;
        for (int k = 0; k < parts; ++k) total += weightOf[k];
        const double scale = total > 0.0 ? sr / total : 0.0;
        for (int k = 0; k < parts; ++k) add(cellOf[k], weightOf[k] * scale, L);
        parts = 0;
    }
};

// The per-texel work into one face's sums.
template <class Src>
struct TexelWork {
    const Src& s;
    const dmat3& M;
    bool rotate;
    int N;
    dvec3 v[kMaxSrcVerts];
    int nv = 0;
    Poly poly, tmp;
    // a direction's position on F's plane (in F's texels); d.axis > 0
    void project(const FaceAxes& fa, const dvec3& d, double& x, double& y) const {
        const double inv = 1.0 / (d[fa.ai] * fa.as), half = 0.5 * N;
        x = (d[fa.ri] * fa.rs * inv + 1.0) * half;
        y = (d[fa.di] * fa.ds * inv + 1.0) * half;
    }
    // the texel's polygon, rotated, into v / nv
    void vertices(int p, int x, int y) {
        nv = s.vertices(p, x, y, v);
        if (rotate)
            for (int k = 0; k < nv; ++k) v[k] = M * v[k];
    }
    // The polygon projected on F into poly, and its lenses (a latlong's
    // parallels: the chords poly 0 -> 1 and 2 -> 3) into sums.
    void projectPolygon(FaceSums& sums, const FaceAxes& fa, int p, int x, int y) {
        poly.n = nv;
        for (int k = 0; k < nv; ++k) project(fa, v[k], poly.x[k], poly.y[k]);
        sums.lenses = 0;
        if constexpr (Src::kLens) {
            dvec3 m[2];
            s.midpoints(p, x, y, m[0], m[1]);
            for (int e = 0; e < 2; ++e) {
                if (rotate) m[e] = M * m[e];
                if (!(m[e][fa.ai] * fa.as > 0.0)) continue;
                const int k0 = 2 * e, k1 = 2 * e + 1;
                sums.lp0x[sums.lenses] = poly.x[k0], sums.lp0y[sums.lenses] = poly.y[k0];
                sums.lp1x[sums.lenses] = poly.x[k1], sums.lp1y[sums.lenses] = poly.y[k1];
                project(fa, m[e], sums.lmx[sums.lenses], sums.lmy[sums.lenses]);
                ++sums.lenses;
            }
        }
    }
    // A texel whose corners all lie on F (projected: cx, cy): inside one
    // output texel, all of it; inside F, its polygon cut among the texels
    // and the parts scaled to its solid angle; near F's edge (its parallels
    // may bow past it), F's part.
    void onFace(FaceSums& sums, const FaceAxes& fa, int p, int x, int y, const double* cx, const double* cy,
                const float* L) {
        const double x0 = std::min(std::min(cx[0], cx[1]), std::min(cx[2], cx[3]));
        const double x1 = std::max(std::max(cx[0], cx[1]), std::max(cx[2], cx[3]));
        const double y0 = std::min(std::min(cy[0], cy[1]), std::min(cy[2], cy[3]));
        const double y1 = std::max(std::max(cy[0], cy[1]), std::max(cy[2], cy[3]));
        // the parallel edges bow out of the corners' box by far less than this margin
        const double m = 0.01 * std::max(x1 - x0, y1 - y0);
        const double fx0 = std::floor(x0 - m), fy0 = std::floor(y0 - m);
        if (!(fx0 >= 0.0 && fy0 >= 0.0 && x1 + m < double(N) && y1 + m < double(N))) {
            vertices(p, x, y);
            partOnFace(sums, fa, p, x, y, L);
            return;
        }
        const int i0 = static_cast<int>(fx0), j0 = static_cast<int>(fy0);
        const int i1 = static_cast<int>(std::floor(x1 + m)), j1 = static_cast<int>(std::floor(y1 + m));
        if (i0 == i1 && j0 == j1) {
            sums.add(std::size_t(j0) * N + i0, s.solidAngle(p, x, y), L);
            return;
        }
        vertices(p, x, y);
        projectPolygon(sums, fa, p, x, y);
        const Moments whole = sums.begin(poly);
        sums.cut(poly, whole, i0, std::min(i1, N - 1), j0, std::min(j1, N - 1), L, s.solidAngle(p, x, y));
    }
    // F's part of the texel whose vertices are in v (clipped by F's square,
    // measured by its own density): nothing unless every vertex is in
    // front of F (a texel under 30 degrees reaching past F's hemisphere
    // cannot meet F).
    void partOnFace(FaceSums& sums, const FaceAxes& fa, int p, int x, int y, const float* L) {
        for (int k = 0; k < nv; ++k)
            if (!(v[k][fa.ai] * fa.as > 0.0)) return;
        projectPolygon(sums, fa, p, x, y);
        clipLine(poly, tmp, 0, 0.0, 1.0);
        clipLine(tmp, poly, 0, double(N), -1.0);
        clipLine(poly, tmp, 1, 0.0, 1.0);
        clipLine(tmp, poly, 1, double(N), -1.0);
        if (poly.n < 3) return;
        double x0 = poly.x[0], x1 = x0, y0 = poly.y[0], y1 = y0;
        for (int k = 1; k < poly.n; ++k) {
            x0 = std::min(x0, poly.x[k]), x1 = std::max(x1, poly.x[k]);
            y0 = std::min(y0, poly.y[k]), y1 = std::max(y1, poly.y[k]);
        }
        const Moments whole = sums.begin(poly);
        sums.cut(poly, whole, std::clamp(static_cast<int>(std::floor(x0)), 0, N - 1),
                 std::clamp(static_cast<int>(std::floor(x1)), 0, N - 1),
                 std::clamp(static_cast<int>(std::floor(y0)), 0, N - 1),
                 std::clamp(static_cast<int>(std::floor(y1)), 0, N - 1), L, -1.0);
    }
};

// One output face's pass over source texels in source order: texel(p, x, y)
// cuts texel (x, y) of patch p into the face's sums (row() before each row:
// consecutive texels of a row share their corners).
template <class Src>
struct FaceScan {
    TexelWork<Src> tw;  // the source, its rotation and the texel's polygon
    int F;
    FaceAxes fa;
    FaceSums& sums;
    // corners of the texel: 0 (x, y), 1 (x + 1, y), 2 (x + 1, y + 1), 3 (x, y + 1)
    double cx[4] = {}, cy[4] = {};
    int cf[4] = {-1, -1, -1, -1};
    int prev = -2;  // the last texel whose corners are at hand
    FaceScan(const Src& src, const dmat3& m, bool rot, int face, const FaceAxes& axes, FaceSums& su)
        : tw{src, m, rot, su.N, {}, 0, {}, {}}, F(face), fa(axes), sums(su) {}
    void cornerAt(int p, int x, int y, int k) {
        dvec3 d = tw.s.corner(p, x, y);
        if (tw.rotate) d = tw.M * d;
        cf[k] = dirFace(d);
        if (cf[k] == F) tw.project(fa, d, cx[k], cy[k]);
    }
    void row() {
        prev = -2;
        if (sums.rec) sums.rowFirst = sums.rec->size();
    }
    void texel(int p, int x, int y) {
        if (x == prev + 1) {  // its right corners are this texel's left ones
            cx[0] = cx[1], cy[0] = cy[1], cf[0] = cf[1];
            cx[3] = cx[2], cy[3] = cy[2], cf[3] = cf[2];
        } else {
            cornerAt(p, x, y, 0);
            cornerAt(p, x, y + 1, 3);
        }
        cornerAt(p, x + 1, y, 1);
        cornerAt(p, x + 1, y + 1, 2);
        prev = x;
        const bool onF = cf[0] == F && cf[1] == F && cf[2] == F && cf[3] == F;
        if (!onF && cf[0] == cf[1] && cf[1] == cf[2] && cf[2] == cf[3]) return;  // wholly on another face
        const float* L = tw.s.value(p, x, y);
        sums.curX = x;
        if (onF) {
            tw.onFace(sums, fa, p, x, y, cx, cy, L);
        } else {
            tw.vertices(p, x, y);
            tw.partOnFace(sums, fa, p, x, y, L);
        }
    }
};

// The empty cells of a cross (face size N): zero.
void zeroEmptyCells(Image& dst, const CubeGrid& grid, int N) {
    const CubeCellFaces& cells = cubeCellFaces(grid);
    for (int row = 0; row < grid.rows; ++row)
        for (int col = 0; col < grid.cols; ++col)
            if (cells.face[row][col] < 0)
                for (int j = row * N; j < (row + 1) * N; ++j)
                    std::memset(dst.at(col * N, j), 0, sizeof(float) * dst.channels * N);
}

template <class Src>
void averageInto(const Src& s, Layout to, Image& dst, const dmat3& M, const ExecOptions& exec,
                 std::vector<std::uint8_t>& unfilled) {
    const int N = cubeFaceSize(to, dst.width, dst.height);
    const bool rotate = M != dmat3(1.0);
    const CubeGrid& grid = cubeGrid(to);
    unfilled.assign(dst.pixelCount(), 0);
    FaceAxes axes[6];
    for (int f = 0; f < 6; ++f) axes[f] = faceAxes(f);
    // face F's sums into the image (the cell's rotation)
    auto write = [&](int F, const std::vector<double>& acc) {
        const CubeCell& c = grid.cells[F];
        for (int lj = 0; lj < N; ++lj)
            for (int li = 0; li < N; ++li) {
                const int i = c.col * N + (c.rotated180 ? N - 1 - li : li);
                const int j = c.row * N + (c.rotated180 ? N - 1 - lj : lj);
                const double* a = acc.data() + (std::size_t(lj) * N + li) * 4;
                float* out = dst.at(i, j);
                if (!(a[3] > 0.0)) {
                    unfilled[std::size_t(j) * dst.width + i] = 1;
                    continue;
                }
                const double inv = 1.0 / a[3];
                for (int k = 0; k < 3; ++k) out[k] = static_cast<float>(a[k] * inv);
                if (dst.channels == 4) out[3] = 1.0f;
            }
    };
    zeroEmptyCells(dst, grid, N);

    // A task per face: the texels its mask marks, in source order.
    std::vector<std::vector<std::uint8_t>> masks(s.patches());
    for (int p = 0; p < s.patches(); ++p) masks[p] = faceMasks(s, p, M, rotate, exec);
    tbb::enumerable_thread_specific<std::unique_ptr<FaceSums>> perWorker;
    auto face = [&](int F) {
        const FaceAxes& fa = axes[F];
        const std::uint8_t bit = static_cast<std::uint8_t>(1u << F);
        // one face's accumulators per worker, reused (fresh pages cost a
        // fault each: 8192 per 1024^2 face)
        std::unique_ptr<FaceSums>& mine = perWorker.local();
        if (mine) std::fill(mine->acc.begin(), mine->acc.end(), 0.0);
        else mine = std::make_unique<FaceSums>(N, true);
        FaceSums& sums = *mine;
        FaceScan<Src> scan(s, M, rotate, F, fa, sums);
        for (int p = 0; p < s.patches(); ++p) {
            const int w = s.width(p), h = s.height(p);
            const std::uint8_t* mask = masks[p].data();
            for (int y = 0; y < h; ++y) {
                scan.row();
                for (int x = 0; x < w; ++x)
                    if (mask[std::size_t(y) * w + x] & bit) scan.texel(p, x, y);
            }
        }
        write(F, sums.acc);
    };
    // the polar faces hold most of a latlong's texels: first
    static constexpr int kOrder[6] = {2, 3, 0, 1, 4, 5};
    std::atomic<int> done{0};
    forEach(6, exec, [&](int k) {
        face(kOrder[k]);
        if (exec.progress) exec.progress((done.fetch_add(1) + 1) / 6.0);
    });
}

// The unrotated latlong source's symmetries (convert_area.h): the 16 signed
// permutations that keep the y axis (the quarter turns about it, the
// mirrors through it, and y -> -y) map the latlong grid onto itself when
// W % 4 == 0 (u -> u + 1/4, u -> 1/2 - u, u -> 1 - u, v -> 1 - v) and the
// cube grid onto itself always, and an overlap |s n T| is a measure of two
// regions: |g s n g T| = |s n T|. So the weights of the output texels in
// one fundamental domain (azimuth from 45 to 90 degrees, y >= 0: a quarter
// of face +X's and an eighth of face +Y's texels) give every texel's.
struct LatlongSymmetry {
    std::vector<int> col, row;  // the source texel (x, y) goes to (col[x], row[y])
    int step = 1;               // col[x + 1] = col[x] + step (mod W)
    int face[6];                // cube face F goes to face[F] ...
    bool swap[6], flipI[6], flipJ[6];  // ... texel (i, j) to (i, j) or (j, i), each N - 1 - c if flipped
    void image(int F, int i, int j, int N, int& F2, int& i2, int& j2) const {
        F2 = face[F];
        int a = swap[F] ? j : i, b = swap[F] ? i : j;
        i2 = flipI[F] ? N - 1 - a : a;
        j2 = flipJ[F] ? N - 1 - b : b;
    }
};

// The 16 symmetries of a W x H latlong, or none when W % 4 != 0.
std::vector<LatlongSymmetry> latlongSymmetries(int W, int H) {
    std::vector<LatlongSymmetry> out;
    if (W % 4 != 0) return out;
    // (x, z) -> P (x, z): the dihedral group of the square; y -> sy y
    static constexpr int kP[8][4] = {{1, 0, 0, 1},  {0, 1, -1, 0}, {-1, 0, 0, -1}, {0, -1, 1, 0},
                                     {-1, 0, 0, 1}, {1, 0, 0, -1}, {0, 1, 1, 0},   {0, -1, -1, 0}};
    auto apply = [](const int* P, int sy, const dvec3& d) {
        return dvec3(P[0] * d.x + P[1] * d.z, sy * d.y, P[2] * d.x + P[3] * d.z);
    };
    auto axisIndex = [](const dvec3& v) { return v.x != 0 ? 0 : v.y != 0 ? 1 : 2; };
    for (int sy = 1; sy >= -1; sy -= 2)
        for (const auto& P : kP) {
            LatlongSymmetry g;
            // a column centre's azimuth lambda = 2 pi (0.5 - u) goes to that of
            // another column centre (W % 4 == 0), x -> x0 +- x (mod W): read
            // back from the image of two columns, checked on three more
            g.col.resize(W), g.row.resize(H);
            auto image = [&](int x, int& to) {
                const double lam = 2.0 * kPi * (0.5 - (x + 0.5) / W);
                const dvec3 d = apply(P, sy, dvec3(std::sin(lam), 0.0, std::cos(lam)));
                double u = 0.5 - std::atan2(d.x, d.z) / (2.0 * kPi);
                u -= std::floor(u);
                const double c = u * W - 0.5;
                to = (static_cast<int>(std::lround(c)) % W + W) % W;
                return std::fabs(c - std::lround(c)) < 1e-6;
            };
            int x0, x1;
            if (!image(0, x0) || !image(1, x1)) return {};
            const int step = (x1 - x0 + W) % W == 1 ? 1 : -1;
            g.step = step;
            for (int x = 0; x < W; ++x) g.col[x] = ((x0 + step * x) % W + W) % W;
            for (int x : {W / 4 + 3, W / 2 + 1, W - 1}) {
                int to;
                if (!image(x % W, to) || to != g.col[x % W]) return {};
            }
            for (int y = 0; y < H; ++y) g.row[y] = sy > 0 ? y : H - 1 - y;
            for (int F = 0; F < 6; ++F) {
                const FaceBasis& fb = kFaceBasis[F];
                const dvec3 ax = apply(P, sy, fb.axis), r = apply(P, sy, fb.right), dn = apply(P, sy, fb.down);
                int F2 = 0;
                while (kFaceBasis[F2].axis != ax) ++F2;
                const FaceBasis& fb2 = kFaceBasis[F2];
                g.face[F] = F2;
                // right goes to +-right' (no swap) or +-down' (swap)
                g.swap[F] = axisIndex(r) != axisIndex(fb2.right);
                const dvec3& toRight = g.swap[F] ? dn : r;  // what becomes the new right
                const dvec3& toDown = g.swap[F] ? r : dn;
                g.flipI[F] = dot(toRight, fb2.right) < 0;
                g.flipJ[F] = dot(toDown, fb2.down) < 0;
            }
            out.push_back(std::move(g));
        }
    return out;
}

// dst (a cube layout, face size N) = the exact area average of an unrotated
// W x H latlong by its symmetries: the fundamental domain's weights from
// the texel loop (records in source order per cell), then every output
// texel as its representative's weighted sum over the mapped source texels.
// false (nothing written) when the latlong has no such symmetries.
bool averageBySymmetry(const LatlongPatch& s, Layout to, Image& dst, const ExecOptions& exec,
                       std::vector<std::uint8_t>& unfilled) {
    const int W = s.w, H = s.h;
    if (W > 65535) return false;  // a run packs its column and length in 16 bits each
    const std::vector<LatlongSymmetry> G = latlongSymmetries(W, H);
    if (G.size() != 16) return false;
    const int N = cubeFaceSize(to, dst.width, dst.height);
    const std::size_t NN = std::size_t(N) * N;

    // The representatives: texels of faces +X (0) and +Y (2) whose centre
    // lies in the closed domain (exact integer forms of the azimuth and
    // y >= 0), the lowest (face, index) of each orbit's members in it.
    auto inDomain = [N](int F, int i, int j) {
        if (F == 0) return 2 * i + 1 >= N && 2 * j + 1 <= N;
        if (F == 2) return 2 * j + 1 <= N && i + j + 1 >= N;
        return false;
    };
    auto key = [&](int F, int i, int j) { return (F == 0 ? 0 : NN) + std::size_t(j) * N + i; };
    struct Rep {
        std::int32_t F, i, j;
        std::uint32_t first;  // the symmetries whose image no earlier one gave (bit g)
        std::int32_t row;     // the source row of its centre
    };
    auto sourceRow = [&](int F, int i, int j) {
        const double a = (2.0 * i + 1) / N - 1.0, b = (2.0 * j + 1) / N - 1.0;
        const double y = (F == 0 ? -b : 1.0) / std::sqrt(1.0 + a * a + b * b);
        return std::clamp(static_cast<int>(std::acos(std::clamp(y, -1.0, 1.0)) / kPi * H), 0, H - 1);
    };
    // per face row (rows of +X, then of +Y): its representatives, in order
    std::vector<std::vector<Rep>> rowReps(2 * std::size_t(N));
    forEach(2 * N, exec, [&](int t) {
        const int F = t < N ? 0 : 2, j = t % N;
        std::vector<Rep>& out = rowReps[t];
        for (int i = 0; i < N; ++i) {
            if (!inDomain(F, i, j)) continue;
            // Off the domain's boundary lines (the centre column and row of
            // +X, the centre column and diagonal of +Y) every symmetry but
            // the identity moves a texel, and off the domain.
            const bool boundary = 2 * i + 1 == N || 2 * j + 1 == N || (F == 2 && i + j + 1 == N);
            std::uint32_t first = 0xffff;
            if (boundary) {
                const std::size_t mine = key(F, i, j);
                std::size_t images[16];
                bool rep = true;
                first = 0;
                for (int g = 0; g < 16 && rep; ++g) {
                    int F2, i2, j2;
                    G[g].image(F, i, j, N, F2, i2, j2);
                    images[g] = std::size_t(F2) * NN + std::size_t(j2) * N + i2;
                    if (inDomain(F2, i2, j2) && key(F2, i2, j2) < mine) rep = false;
                    bool seen = false;
                    for (int h = 0; h < g; ++h) seen |= images[h] == images[g];
                    if (!seen) first |= 1u << g;
                }
                if (!rep) continue;
            }
            out.push_back({F, i, j, first, sourceRow(F, i, j)});
        }
    });
    // Numbered by the source row of their centre (a stable counting sort):
    // a band of source rows then reaches a narrow range of them, so the
    // records' sort and the sums below stay in cache.
    std::vector<int> perRow(std::size_t(H) + 1, 0);
    for (const auto& row : rowReps)
        for (const Rep& r : row) ++perRow[r.row + 1];
    for (int y = 0; y < H; ++y) perRow[y + 1] += perRow[y];
    std::vector<Rep> reps(perRow[H]);
    std::vector<std::int32_t> repOf[2];  // per cell of faces 0 and 2: its representative's index, or -1
    for (auto& r : repOf) r.assign(NN, -1);
    for (const auto& row : rowReps)
        for (const Rep& r : row) {
            const int k = perRow[r.row]++;
            repOf[r.F == 0 ? 0 : 1][std::size_t(r.j) * N + r.i] = k;
            reps[k] = r;
        }
    std::vector<std::vector<Rep>>().swap(rowReps);
    const int n = static_cast<int>(reps.size());

    // The source texels that may reach a representative: a texel of row y
    // meeting texel T has a point p within a chord D of T's centre c, whose
    // azimuth is in [pi/4, pi/2] (D = 1.5 / N: T's plane square has a
    // half-diagonal of sqrt 2 / N, and the radial projection onto the
    // sphere shortens distances); with r = min sin(colatitude) over the
    // row, |c_xz| >= r - D, and two vectors of lengths >= r - D > D at a
    // distance <= D differ in azimuth by at most asin(D / (r - D)). Rows
    // from the pole to D below the equator; +X's representatives lie at
    // colatitudes from 45 degrees, +Y's up to acos(1 / sqrt 3) (its
    // corners), each within D. (A texel's chord polygon dips towards the
    // pole by the bow, sin cos d phi^2 / 8: far less than the column
    // either side kept below.)
    const double D = 1.5 / N;
    const int yEnd = std::min(H, static_cast<int>(std::floor((0.5 + D / kPi) * H)) + 2);
    const int yBegin0 = std::max(0, static_cast<int>(std::floor((0.25 - D / kPi) * H)) - 2);
    const int yEnd2 = std::min(yEnd, static_cast<int>(std::floor((std::acos(1.0 / std::sqrt(3.0)) + D) / kPi * H)) + 2);
    std::vector<int> colBegin(yEnd), colEnd(yEnd);
    for (int y = 0; y < yEnd; ++y) {
        const double r = std::min(std::sin(kPi * y / H), std::sin(kPi * (y + 1) / H)) - D;
        colBegin[y] = 0, colEnd[y] = W;
        if (!(r > 1.4143 * D)) continue;  // the whole row; below, dl < pi / 4: no wrap
        const double dl = std::asin(D / r) + 1e-9;
        // u = 0.5 - lambda / (2 pi) over [pi/4 - dl, pi/2 + dl], a column either side
        const int x0 = static_cast<int>(std::floor((0.25 - dl / (2.0 * kPi)) * W)) - 1;
        const int x1 = static_cast<int>(std::floor((0.375 + dl / (2.0 * kPi)) * W)) + 2;
        colBegin[y] = std::max(0, x0), colEnd[y] = std::min(W, x1);
    }
    // Records per (face, band of rows), in source order within each.
    using Record = FaceSums::Record;
    constexpr int kBand = 16;
    const int bands = (yEnd + kBand - 1) / kBand;
    std::vector<std::vector<Record>> recs(2 * std::size_t(bands));
    struct BandRows {
        int y0 = 0;
        std::vector<std::size_t> end;  // per row from y0: its records end there
    };
    std::vector<BandRows> rowsOf(recs.size());
    const dmat3 I(1.0);
    forEach(2 * bands, exec, [&](int t) {
        const int k = t / bands, band = t % bands, F = k == 0 ? 0 : 2;
        const int y0 = std::max(band * kBand, k == 0 ? yBegin0 : 0);
        const int y1 = std::min(std::min(yEnd, (band + 1) * kBand), k == 0 ? yEnd : yEnd2);
        FaceSums sums(N, false);
        std::vector<Record>& out = recs[t];
        // ~5 parts per texel near 1:1 at most (where the face's corner
        // texels are smaller than the source's: up to 3 x 3); pages are
        // touched as used
        std::size_t texels = 0;
        for (int y = y0; y < y1; ++y) texels += colEnd[y] - colBegin[y];
        out.reserve(8 * texels + 64);
        adviseHugePages(out.data(), out.capacity() * sizeof(Record));
        sums.rec = &out;
        sums.idOf = repOf[k].data();
        FaceScan<LatlongPatch> scan(s, I, false, F, faceAxes(F), sums);
        rowsOf[t].y0 = y0;
        for (int y = y0; y < y1; ++y) {
            scan.row();
            for (int x = colBegin[y]; x < colEnd[y]; ++x) scan.texel(0, x, y);
            rowsOf[t].end.push_back(out.size());
        }
    });

    // Grouped by representative (a counting sort: each keeps source order).
    // Representatives are numbered by source row, so a band's records reach
    // a narrow range of them: each band counts its own (in parallel), the
    // offsets follow band by band, and each band fills its own slots.
    struct Weight {
        std::uint32_t xn;  // column | run length << 16
        std::int32_t y;
        double w;
    };
    struct BandIds {
        std::int32_t lo = 0;               // the band's lowest id
        std::vector<std::size_t> at;       // per id from lo: its count, then its first slot
    };
    std::vector<BandIds> ids(recs.size());
    forEach(static_cast<int>(recs.size()), exec, [&](int t) {
        if (recs[t].empty()) return;
        std::int32_t lo = recs[t][0].id, hi = lo;
        for (const Record& r : recs[t]) lo = std::min(lo, r.id), hi = std::max(hi, r.id);
        ids[t].lo = lo;
        ids[t].at.assign(std::size_t(hi - lo) + 1, 0);
        for (const Record& r : recs[t]) ++ids[t].at[std::size_t(r.id - lo)];
    });
    std::vector<std::size_t> start(std::size_t(n) + 1, 0);
    for (const BandIds& b : ids)
        for (std::size_t k = 0; k < b.at.size(); ++k) start[b.lo + k + 1] += b.at[k];
    for (int k = 0; k < n; ++k) start[k + 1] += start[k];
    {
        std::vector<std::size_t> next(start.begin(), start.end() - 1);
        for (BandIds& b : ids)  // in band order: each id's records in source order
            for (std::size_t k = 0; k < b.at.size(); ++k) {
                const std::size_t c = b.at[k];
                b.at[k] = next[b.lo + k];
                next[b.lo + k] += c;
            }
    }
    std::unique_ptr<Weight[]> weights(new Weight[start.back()]);  // every entry written below
    adviseHugePages(weights.get(), start.back() * sizeof(Weight));
    forEach(static_cast<int>(recs.size()), exec, [&](int t) {
        std::size_t b = 0;
        for (std::size_t row = 0; row < rowsOf[t].end.size(); ++row) {
            const std::int32_t y = rowsOf[t].y0 + static_cast<std::int32_t>(row);
            for (const std::size_t e = rowsOf[t].end[row]; b < e; ++b) {
                const Record& r = recs[t][b];
                weights[ids[t].at[std::size_t(r.id - ids[t].lo)]++] = {r.xn, y, r.w};
            }
        }
    });
    std::vector<std::vector<Record>>().swap(recs);

    // Every output texel: its representative's weights over the mapped
    // texels; a chunk of representatives at a time, symmetry by symmetry
    // (the chunk's weights stay in cache).
    const CubeGrid& grid = cubeGrid(to);
    unfilled.clear();
    std::vector<std::vector<std::size_t>> missed;  // per chunk: texels no weight reached (none, barring rounding)
    zeroEmptyCells(dst, grid, N);
    const Image& img = *s.img;
    const int chans = img.channels;
    std::atomic<int> done{0};
    constexpr int kChunk = 64;
    const int chunks = (n + kChunk - 1) / kChunk;
    missed.resize(chunks);
    forEach(chunks, exec, [&](int c) {
        const int r0 = c * kChunk, r1 = std::min(n, (c + 1) * kChunk);
        for (int g = 0; g < 16; ++g) {
            const LatlongSymmetry& sym = G[g];
            const int* col = sym.col.data();
            const int* rowm = sym.row.data();
            for (int r = r0; r < r1; ++r) {
                const Rep& rp = reps[r];
                if (!(rp.first >> g & 1)) continue;
                double a0 = 0, a1 = 0, a2 = 0, aw = 0;
                for (const Weight *q = weights.get() + start[r], *qe = weights.get() + start[r + 1]; q != qe; ++q) {
                    const float* line = img.pixels.data() + std::size_t(rowm[q->y]) * W * chans;
                    const int x = q->xn & 0xffff, len = q->xn >> 16;
                    const int c0 = col[x];
                    const float* L = line + std::size_t(c0) * chans;
                    double s0 = L[0], s1 = L[1], s2 = L[2];
                    if (len > 1) {
                        const int c1 = col[x + len - 1];
                        if (c1 - c0 == sym.step * (len - 1)) {  // one span of the row, either way
                            const float* p = line + std::size_t(std::min(c0, c1)) * chans;
                            s0 = s1 = s2 = 0;
                            for (int k = 0; k < len; ++k, p += chans) s0 += p[0], s1 += p[1], s2 += p[2];
                        } else {  // across the seam
                            for (int k = 1; k < len; ++k) {
                                L = line + std::size_t(col[x + k]) * chans;
                                s0 += L[0], s1 += L[1], s2 += L[2];
                            }
                        }
                    }
                    a0 += q->w * s0, a1 += q->w * s1, a2 += q->w * s2, aw += q->w * len;
                }
                int F2, li, lj;
                sym.image(rp.F, rp.i, rp.j, N, F2, li, lj);
                const CubeCell& cc = grid.cells[F2];
                const int i = cc.col * N + (cc.rotated180 ? N - 1 - li : li);
                const int j = cc.row * N + (cc.rotated180 ? N - 1 - lj : lj);
                float* o = dst.at(i, j);
                if (!(aw > 0.0)) {
                    missed[c].push_back(std::size_t(j) * dst.width + i);
                    continue;
                }
                const double inv = 1.0 / aw;
                o[0] = static_cast<float>(a0 * inv), o[1] = static_cast<float>(a1 * inv),
                o[2] = static_cast<float>(a2 * inv);
                if (dst.channels == 4) o[3] = 1.0f;
            }
        }
        if (exec.progress) exec.progress((done.fetch_add(1) + 1) / double(chunks));
    });
    for (const auto& m : missed)
        for (std::size_t k : m) {
            if (unfilled.empty()) unfilled.assign(dst.pixelCount(), 0);
            unfilled[k] = 1;
        }
    return true;
}

}  // namespace

bool areaAverageSupported(Layout from, int srcWidth, int srcHeight, Layout to) {
    if (!isCubeLayout(to)) return false;
    if (from == Layout::latlong) return srcWidth >= 16 && srcHeight >= 8;
    if (isCubeLayout(from)) return cubeFaceSize(from, srcWidth, srcHeight) >= 4;
    return false;
}

void areaAverageToCube(const Image& src, Layout from, Image& dst, Layout to, const dmat3& worldFromFile,
                       const ExecOptions& exec, std::vector<std::uint8_t>& unfilled, bool bySymmetry) {
    assert(areaAverageSupported(from, src.width, src.height, to));
    if (from == Layout::latlong) {
        const LatlongPatch patch(src);
        if (bySymmetry && worldFromFile == dmat3(1.0) && averageBySymmetry(patch, to, dst, exec, unfilled)) return;
        averageInto(patch, to, dst, worldFromFile, exec, unfilled);
    }
    else averageInto(CubePatch(src, from), to, dst, worldFromFile, exec, unfilled);
}

}  // namespace ibl::detail
