// The exact area average into cube layouts: see convert_area.h.
#include "convert_area.h"

#include <algorithm>
#include <atomic>
#include <cassert>
#include <cmath>
#include <cstring>

#include <memory>

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "maps.h"

namespace ibl::detail {
namespace {

// A polygon in a face's texel coordinates (x, y in [0, N] on the face).
// Sources give at most 2 (kLatlongEdgePoints + 2) vertices; each clip by a
// line adds at most one per crossing pair.
constexpr int kMaxVerts = 40;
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

// The face of a direction (its largest component; dirToFace's ties).
inline int faceOf(const dvec3& w) {
    const double ax = std::fabs(w.x), ay = std::fabs(w.y), az = std::fabs(w.z);
    if (ax >= ay && ax >= az) return w.x >= 0 ? 0 : 1;
    if (ay >= az) return w.y >= 0 ? 2 : 3;
    return w.z >= 0 ? 4 : 5;
}

constexpr int kMaxSrcVerts = 2 * (kLatlongEdgePoints + 2);

// A latlong source: one patch wrapping in x. Directions from separable
// tables: w = (r cx, y, r cz) with (y, r) per row of corners and (cx, cz)
// per column of corners and of edge points.
struct LatlongPatch {
    int w, h, edge;  // edge: points per parallel edge beyond the corners
    std::vector<double> rowY, rowR, rowSr;  // h + 1 corner rows; rowSr: h texel rows
    std::vector<double> colX, colZ;         // w * (edge + 1): corner x, then its edge points
    const Image* img;
    LatlongPatch(const Image& src, int edgePoints) : w(src.width), h(src.height), edge(edgePoints), img(&src) {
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
        colX.resize(std::size_t(w) * (edge + 1)), colZ.resize(colX.size());
        for (int x = 0; x < w; ++x)
            for (int k = 0; k <= edge; ++k) {
                dvec3 d;
                sm.toDirection((x + double(k) / (edge + 1)) / w, 0.5, d);
                const double r = std::sqrt(d.x * d.x + d.z * d.z);
                colX[std::size_t(x) * (edge + 1) + k] = d.x / r;
                colZ[std::size_t(x) * (edge + 1) + k] = d.z / r;
            }
    }
    int patches() const { return 1; }
    int width(int) const { return w; }
    int height(int) const { return h; }
    bool wraps() const { return true; }
    dvec3 corner(int, int x, int y) const {
        const std::size_t c = std::size_t(x == w ? 0 : x) * (edge + 1);
        return {rowR[y] * colX[c], rowY[y], rowR[y] * colZ[c]};
    }
    // vertices of texel (x, y) in order around it: the top edge left to
    // right, the bottom edge right to left
    int vertices(int, int x, int y, dvec3* v) const {
        int n = 0;
        const std::size_t c0 = std::size_t(x) * (edge + 1), c1 = std::size_t(x + 1 == w ? 0 : x + 1) * (edge + 1);
        for (int k = 0; k <= edge; ++k) v[n++] = {rowR[y] * colX[c0 + k], rowY[y], rowR[y] * colZ[c0 + k]};
        v[n++] = {rowR[y] * colX[c1], rowY[y], rowR[y] * colZ[c1]};
        v[n++] = {rowR[y + 1] * colX[c1], rowY[y + 1], rowR[y + 1] * colZ[c1]};
        for (int k = edge; k >= 0; --k) v[n++] = {rowR[y + 1] * colX[c0 + k], rowY[y + 1], rowR[y + 1] * colZ[c0 + k]};
        return n;
    }
    double solidAngle(int, int, int y) const { return rowSr[y]; }
    const float* value(int, int x, int y) const { return img->at(x, y); }
};

// A cube source: one patch per face, in the face's own texel coordinates
// (the cell's rotation applied when reading the value).
struct CubePatch {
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
    double solidAngle(int, int x, int y) const { return sr[std::size_t(y) * N + x]; }
    const float* value(int f, int x, int y) const {
        const CubeCell& c = grid->cells[f];
        const int i = c.rotated180 ? N - 1 - x : x, j = c.rotated180 ? N - 1 - y : y;
        return img->at(c.col * N + i, c.row * N + j);
    }
};

// Runs body(k) for k in [0, n) on exec's threads.
template <class Body>
void forEach(int n, const ExecOptions& exec, Body&& body) {
    auto run = [&] { tbb::parallel_for(0, n, [&](int k) { body(k); }); };
    if (exec.threads == 1 || n == 1) {
        for (int k = 0; k < n; ++k) body(k);
    } else if (exec.threads > 1) {
        tbb::task_arena arena(exec.threads);
        arena.execute(run);
    } else {
        run();
    }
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
            corner[std::size_t(y) * cw + x] = static_cast<std::uint8_t>(1u << faceOf(d));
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
    explicit FaceSums(int n) : N(n), half(0.5 * n), invHalf(2.0 / n), unit(4.0 / (double(n) * n)), acc(std::size_t(n) * n * 4, 0.0) {}
    void add(std::size_t cell, double wgt, const float* L) {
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
    // and rows [j0, j1]. sr > 0: the texel lies on this face, its parts
    // scaled to its solid angle sr; else the parts' own measures. Up to
    // 2 x 2 texels by inclusion-exclusion of the parts left of the column
    // line (Lm), above the row line (Tm) and both (Qm); larger spans by
    // split. `poly` is used as scratch.
    void cut(Poly& poly, const Moments& whole, int i0, int i1, int j0, int j1, const float* L, double sr) {
        const double total = weight(whole);
        const double scale = sr > 0.0 ? (total > 0.0 ? sr / total : 0.0) : 1.0;
        auto put = [&](int i, int j, const Moments& m) {
            const double wgt = weight(m) * scale;
            if (wgt > 0.0) add(std::size_t(j) * N + i, wgt, L);
        };
        if (i1 == i0 && j1 == j0) {
            if (total > 0.0) add(std::size_t(j0) * N + i0, total * scale, L);
            return;
        }
        if (i1 - i0 <= 1 && j1 - j0 <= 1) {
            const double X = i0 + 1, Y = j0 + 1;
            if (j1 == j0) {
                clipLine(poly, colBuf, 0, X, -1.0);
                const Moments l = moments(colBuf, ox, oy);
                put(i0, j0, l);
                put(i1, j0, whole - l);
            } else if (i1 == i0) {
                clipLine(poly, colBuf, 1, Y, -1.0);
                const Moments t = moments(colBuf, ox, oy);
                put(i0, j0, t);
                put(i0, j1, whole - t);
            } else {
                clipLine(poly, colBuf, 0, X, -1.0);
                clipLine(colBuf, cellBuf, 1, Y, -1.0);
                clipLine(poly, bufA, 1, Y, -1.0);
                const Moments l = moments(colBuf, ox, oy), q = moments(cellBuf, ox, oy), t = moments(bufA, ox, oy);
                put(i0, j0, q);
                put(i1, j0, t - q);
                put(i0, j1, l - q);
                put(i1, j1, whole - l - t + q);
            }
            return;
        }
        split(poly, i0, i1, j0, j1, L, sr > 0.0);
        if (sr > 0.0) flushParts(sr, L);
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
            partOnFace(sums, fa, L);
            return;
        }
        const int i0 = static_cast<int>(fx0), j0 = static_cast<int>(fy0);
        const int i1 = static_cast<int>(std::floor(x1 + m)), j1 = static_cast<int>(std::floor(y1 + m));
        if (i0 == i1 && j0 == j1) {
            sums.add(std::size_t(j0) * N + i0, s.solidAngle(p, x, y), L);
            return;
        }
        vertices(p, x, y);
        poly.n = nv;
        for (int k = 0; k < nv; ++k) project(fa, v[k], poly.x[k], poly.y[k]);
        const Moments whole = sums.begin(poly);
        sums.cut(poly, whole, i0, std::min(i1, N - 1), j0, std::min(j1, N - 1), L, s.solidAngle(p, x, y));
    }
    // F's part of the texel whose vertices are in v (clipped by F's square,
    // measured by its own density): nothing unless every vertex is in
    // front of F (a texel under 30 degrees reaching past F's hemisphere
    // cannot meet F).
    void partOnFace(FaceSums& sums, const FaceAxes& fa, const float* L) {
        for (int k = 0; k < nv; ++k)
            if (!(v[k][fa.ai] * fa.as > 0.0)) return;
        poly.n = nv;
        for (int k = 0; k < nv; ++k) project(fa, v[k], poly.x[k], poly.y[k]);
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
    // empty cells of crosses
    const CubeCellFaces& cells = cubeCellFaces(grid);
    for (int row = 0; row < grid.rows; ++row)
        for (int col = 0; col < grid.cols; ++col)
            if (cells.face[row][col] < 0)
                for (int j = row * N; j < (row + 1) * N; ++j)
                    std::memset(dst.at(col * N, j), 0, sizeof(float) * dst.channels * N);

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
        else mine = std::make_unique<FaceSums>(N);
        FaceSums& sums = *mine;
        TexelWork<Src> tw{s, M, rotate, N, {}, 0, {}, {}};
        // corners of the texel: 0 (x, y), 1 (x + 1, y), 2 (x + 1, y + 1), 3 (x, y + 1)
        double cx[4] = {}, cy[4] = {};
        int cf[4] = {-1, -1, -1, -1};
        auto cornerAt = [&](int p, int x, int y, int k) {
            dvec3 d = s.corner(p, x, y);
            if (rotate) d = M * d;
            cf[k] = faceOf(d);
            if (cf[k] == F) tw.project(fa, d, cx[k], cy[k]);
        };
        for (int p = 0; p < s.patches(); ++p) {
            const int w = s.width(p), h = s.height(p);
            const std::uint8_t* mask = masks[p].data();
            for (int y = 0; y < h; ++y) {
                int prev = -2;  // the last texel whose corners are at hand
                for (int x = 0; x < w; ++x) {
                    if (!(mask[std::size_t(y) * w + x] & bit)) continue;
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
                    if (!onF && cf[0] == cf[1] && cf[1] == cf[2] && cf[2] == cf[3]) continue;  // wholly on another face
                    const float* L = s.value(p, x, y);
                    if (onF) {
                        tw.onFace(sums, fa, p, x, y, cx, cy, L);
                    } else {
                        tw.vertices(p, x, y);
                        tw.partOnFace(sums, fa, L);
                    }
                }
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

}  // namespace

bool areaAverageSupported(Layout from, int srcWidth, int srcHeight, Layout to) {
    if (!isCubeLayout(to)) return false;
    if (from == Layout::latlong) return srcWidth >= 16 && srcHeight >= 8;
    if (isCubeLayout(from)) return cubeFaceSize(from, srcWidth, srcHeight) >= 4;
    return false;
}

void areaAverageToCube(const Image& src, Layout from, Image& dst, Layout to, const dmat3& worldFromFile,
                       const ExecOptions& exec, std::vector<std::uint8_t>& unfilled) {
    assert(areaAverageSupported(from, src.width, src.height, to));
    if (from == Layout::latlong) {
        // The parallels' bow matters where a source texel is not small
        // against the output's: from kLatlongEdgeRatio up, chords.
        const double N = cubeFaceSize(to, dst.width, dst.height);
        const double ratio = std::sqrt(double(src.width) * src.height / (6.0 * N * N));
        const int edge = ratio < kLatlongEdgeRatio ? kLatlongEdgePoints : 0;
        averageInto(LatlongPatch(src, edge), to, dst, worldFromFile, exec, unfilled);
    }
    else averageInto(CubePatch(src, from), to, dst, worldFromFile, exec, unfilled);
}

}  // namespace ibl::detail
