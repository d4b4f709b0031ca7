// The exact box average of a piecewise-constant source over a cube texel:
// see area_reference.h.
//
// Regions as cones. A cube texel [a0, a1] x [b0, b1] of face f (axis X,
// right R, down D; a = w.R / w.X, b = w.D / w.X) is the set of directions w
// with
//     w.(R - a0 X) >= 0,  w.(a1 X - R) >= 0,  w.(D - b0 X) >= 0,  w.(b1 X - D) >= 0
// (the first two add up to (a1 - a0) w.X >= 0, so w.X > 0 follows): four
// half-spaces through the origin, a spherical quadrilateral with
// great-circle edges. A latlong column [lambda_a, lambda_b] (longitude
// lambda = atan2(w.x, w.z), width < pi) is the lune
//     w.t(lambda_a) >= 0,  -w.t(lambda_b) >= 0,   t(l) = (cos l, 0, -sin l)
// (w.t(l) = cos(beta) sin(lambda - l)), two half-spaces. So T n s for a
// cube source texel and T n lune for a latlong column are convex spherical
// polygons, cut from T exactly by Sutherland-Hodgman clipping on the cone
// (a vertex where edge p -> q crosses plane n is p + (q - p) dp / (dp - dq),
// dp = n.p: a point of the plane, on the great-circle arc p -> q; vertices
// keep any positive length). Neighbouring texels share their planes bit for
// bit (the same function of the grid index), so the pieces of T partition it.
//
// Area of a polygon with great-circle edges: a fan of triangles from v0,
// each by Van Oosterom & Strackee (1983), for unit a, b, c:
//     tan(E / 2) = a.(b x c) / (1 + a.b + a.c + b.c),
// with a.(b x c) = a.((b - a) x (c - a)) (exact in exact arithmetic; in
// floating point the differences keep its relative error at ~eps for a
// triangle of any size) and E = 2 atan2(num, den) (any triangle in a
// hemisphere). Positive for a counter-clockwise polygon seen from outside
// the sphere, a.(b x c) > 0; T is put in that order.
//
// A latlong texel is the lune times the colatitude band theta in
// [theta_j, theta_j+1] (theta = acos(w.y), theta_k = pi k / H). With
// P = T n lune (a polygon as above) and A(c) = |P n {theta <= c}|,
//     |s n T| = A(theta_j+1) - A(theta_j).
// A(c) by Stokes: the area form sin(theta) dtheta dphi is d of
// (1 - cos(min(theta, c))) dphi restricted to theta <= c, i.e. of the
// 1-form h_c(theta) dphi with h_c = 1 - cos(min(theta, c)) (Lipschitz, so
// Stokes holds; h_c ~ theta^2 / 2 near the north pole, where the form is
// smooth; at the south pole it is singular unless c = pi). For P not
// holding the south pole, counter-clockwise,
//     A(c) = sum over P's edges of integral of h_c(theta(phi)) dphi,
// which is the region's boundary integral without tracing the parallel
// theta = c (where theta > c the form is constant, (1 - cos c) dphi, and
// its exact part integrates to 0 around P). A vertex at the north pole
// costs nothing (h_c(0) = 0 times its jump in phi); meridian edges (planes
// through the Y axis, n.y = 0 exactly: the lune's, and the vertical edges
// of the side faces) have dphi = 0. T (at most a face) never holds both
// poles: when its centre has y < 0 the whole geometry is mirrored in y
// (theta -> pi - theta, row j -> H - 1 - j, orientation reversed) so that
// P never holds the south pole.
//
// Along a great circle with unit normal m, m.y > 0 (flip m if not; m.y = 0
// is a meridian), rho = |(m.x, m.z)| = sqrt(1 - m.y^2): w.m = 0 with
// w = (sin theta sin phi, cos theta, sin theta cos phi) gives
//     cot theta = (rho / m.y) cos(psi),   psi = phi - phi0,
// phi0 the longitude of the circle's highest point (theta_min,
// cot theta_min = rho / m.y). With A = rho / m.y, cos theta = cot theta /
// sqrt(1 + cot^2 theta) (sin theta > 0 off the poles, which such a circle
// misses):
//     cos theta = A cos psi / sqrt(1 + A^2 cos^2 psi)
//               = rho cos psi / sqrt(m.y^2 + rho^2 cos^2 psi)
//               = rho cos psi / sqrt(1 - rho^2 sin^2 psi),
// and with s = sin psi, ds = cos psi dpsi:
//     integral cos theta dphi = integral rho ds / sqrt(1 - rho^2 s^2)
//                             = asin(rho sin psi) =: alpha(psi)
// (the brief's asin(A sin psi / sqrt(1 + A^2)): A / sqrt(1 + A^2) = rho).
// alpha is 2 pi periodic (rho < 1), so it integrates over any psi interval
// without branches. Evaluated as atan2(rho sin psi, sqrt(m.y^2 +
// rho^2 cos^2 psi)), well conditioned where asin is not (near +-1): for an
// end p (r^2 = p.x^2 + p.z^2), X = m.x p.z - m.z p.x = r rho sin psi and
// Y = -(m.x p.x + m.z p.z) = r rho cos psi give psi = atan2(X, Y) and
// alpha = atan2(X, sqrt(m.y^2 r^2 + Y^2)).
// Crossing the parallel theta = c: theta <= c <=> cot theta >= cot c <=>
// cos psi >= kappa = cot(c) m.y / rho, i.e. |psi| <= beta = acos(kappa)
// (beta = 0 for kappa >= 1, pi for kappa <= -1). An antiderivative of
// cos(min(theta, c)) in psi on (-pi, pi] is then
//     F(psi) = alpha(psi)                        |psi| <= beta
//              +-alpha(beta) + cos c (psi -+ beta)   psi > beta / psi < -beta
// with alpha(beta) = atan2(rho sin c sin beta, m.y) (there cos psi = kappa,
// so sqrt(m.y^2 + rho^2 kappa^2) = m.y / sin c), and a period's increment
// F(psi + 2 pi) - F(psi) = 2 alpha(beta) + cos c (2 pi - 2 beta). F is C^1
// at +-beta (both sides' slopes are cos c there), so the ill-conditioned
// acos near tangency (kappa ~ +-1) costs second order only: ~eps. An edge
// from psi_s over dphi then gives
//     integral h_c dphi = dphi - (F(psi_s + dphi) - F(psi_s)).
// The equator (rho = 0, theta = pi / 2): dphi (1 - max(cos c, 0)).
// Every term is O(1) with absolute rounding ~1e-16, so |s n T| is exact to
// ~1e-16 sr per edge (a 64^2 face texel is 6e-4 sr, a 1024 x 512 texel at
// the equator 3.8e-5 sr).
#include "area_reference.h"

#include <algorithm>
#include <cassert>
#include <cmath>

#include "maps.h"

namespace ibl::detail {
namespace {

// T has 4 vertices; a clip adds at most one to a convex polygon (4 face
// planes, 2 lune or column planes, 2 row planes: at most 12).
constexpr int kMaxVertices = 24;

struct HalfSpace {
    dvec3 n;        // n.w >= 0
    bool meridian;  // the plane holds the Y axis (dphi = 0 along it)
};

// A convex spherical polygon, counter-clockwise seen from outside: vertex
// k, and the plane that holds edge k -> k + 1.
struct Polygon {
    int n = 0;
    dvec3 v[kMaxVertices];
    HalfSpace edge[kMaxVertices];
};

double dot3(const dvec3& a, const dvec3& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
dvec3 cross3(const dvec3& a, const dvec3& b) {
    return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}

// out = in n {h.n . w >= 0} (Sutherland-Hodgman; out must not be in).
void clip(const Polygon& in, const HalfSpace& h, Polygon& out) {
    assert(&in != &out);
    out.n = 0;
    double d[kMaxVertices];
    bool allIn = true, allOut = true;
    for (int k = 0; k < in.n; ++k) {
        d[k] = dot3(h.n, in.v[k]);
        allIn = allIn && d[k] >= 0;
        allOut = allOut && d[k] < 0;
    }
    if (allOut) return;
    if (allIn) {
        out.n = in.n;
        std::copy_n(in.v, in.n, out.v);
        std::copy_n(in.edge, in.n, out.edge);
        return;
    }
    auto emit = [&](const dvec3& v, const HalfSpace& e) {
        assert(out.n < kMaxVertices);
        if (out.n == kMaxVertices) return;
        out.v[out.n] = v;
        out.edge[out.n] = e;
        ++out.n;
    };
    for (int k = 0; k < in.n; ++k) {
        const int l = k + 1 == in.n ? 0 : k + 1;
        const bool pIn = d[k] >= 0, qIn = d[l] >= 0;
        if (pIn) emit(in.v[k], in.edge[k]);
        if (pIn != qIn) {
            const double t = d[k] / (d[k] - d[l]);
            const dvec3 x = in.v[k] + (in.v[l] - in.v[k]) * t;
            // leaving: the edge from x runs along the clip plane to where
            // the polygon re-enters; entering: along the rest of edge k
            emit(x, pIn ? h : in.edge[k]);
        }
    }
}

// Van Oosterom-Strackee, unit a, b, c (see the top of the file).
double triangleArea(const dvec3& a, const dvec3& b, const dvec3& c) {
    const double num = dot3(a, cross3(b - a, c - a));
    const double den = 1.0 + dot3(a, b) + dot3(a, c) + dot3(b, c);
    return 2.0 * std::atan2(num, den);
}

double polygonArea(const Polygon& p) {
    if (p.n < 3) return 0.0;
    dvec3 u[kMaxVertices];
    for (int k = 0; k < p.n; ++k) u[k] = p.v[k] * (1.0 / std::sqrt(dot3(p.v[k], p.v[k])));
    double sum = 0.0;
    for (int k = 1; k + 1 < p.n; ++k) sum += triangleArea(u[0], u[k], u[k + 1]);
    return sum;
}

// ---- the output texel ---------------------------------------------------------

// Plane of a cube grid line: a = 2k / N - 1 (the same expression for both
// texels that share it).
double gridLine(int k, int N) { return 2.0 * k / N - 1.0; }

struct OutputTexel {
    Polygon poly;  // file frame, counter-clockwise
    dvec3 centre;  // file frame (any length)
};

// Output texel (i, j) of a cube layout as a polygon in the source's file
// frame (d = fileFromWorld w); false for an empty cell.
bool cubeTexelPolygon(Layout to, int N, int i, int j, const dmat3& fileFromWorld, OutputTexel& t) {
    const CubeGrid& g = cubeGrid(to);
    const int col = i / N, row = j / N;
    const int f = cubeCellFaces(g).face[row][col];
    if (f < 0) return false;
    int fi = i - col * N, fj = j - row * N;
    if (g.cells[f].rotated180) {
        fi = N - 1 - fi;
        fj = N - 1 - fj;
    }
    const FaceBasis& fb = kFaceBasis[f];
    const double a0 = gridLine(fi, N), a1 = gridLine(fi + 1, N);
    const double b0 = gridLine(fj, N), b1 = gridLine(fj + 1, N);
    auto corner = [&](double a, double b) { return fileFromWorld * (fb.axis + a * fb.right + b * fb.down); };
    auto plane = [&](const dvec3& nWorld) {
        const dvec3 n = fileFromWorld * nWorld;
        return HalfSpace{n, n.y == 0.0};
    };
    const dvec3 c[4] = {corner(a0, b0), corner(a1, b0), corner(a1, b1), corner(a0, b1)};
    // edge k -> k + 1 in that order: b = b0, a = a1, b = b1, a = a0
    const HalfSpace e[4] = {plane(fb.down - b0 * fb.axis), plane(a1 * fb.axis - fb.right),
                            plane(b1 * fb.axis - fb.down), plane(fb.right - a0 * fb.axis)};
    Polygon& p = t.poly;
    p.n = 4;
    if (dot3(c[0], cross3(c[1], c[2])) > 0) {
        for (int k = 0; k < 4; ++k) p.v[k] = c[k], p.edge[k] = e[k];
    } else {  // reversed: c0 c3 c2 c1, edges a = a0, b = b1, a = a1, b = b0
        for (int k = 0; k < 4; ++k) p.v[k] = c[(4 - k) & 3], p.edge[k] = e[3 - k];
    }
    t.centre = corner(0.5 * (a0 + a1), 0.5 * (b0 + b1));
    return true;
}

// ---- cube source -----------------------------------------------------------------

void cubeSourceAreas(const OutputTexel& t, Layout from, int N, AreaVisitor visit) {
    const CubeGrid& g = cubeGrid(from);
    Polygon a, b, faceCut, column, rowCut, texel;
    for (int f = 0; f < kCubeFaceCount; ++f) {
        const FaceBasis& fb = kFaceBasis[f];
        // the face's cone: a >= -1, a <= 1, b >= -1, b <= 1
        clip(t.poly, {fb.right - gridLine(0, N) * fb.axis, false}, a);
        clip(a, {gridLine(N, N) * fb.axis - fb.right, false}, b);
        clip(b, {fb.down - gridLine(0, N) * fb.axis, false}, a);
        clip(a, {gridLine(N, N) * fb.axis - fb.down, false}, faceCut);
        if (faceCut.n < 3) continue;
        // the texels its face-plane image covers (great circles are lines there)
        double amin = 1, amax = -1, bmin = 1, bmax = -1;
        for (int k = 0; k < faceCut.n; ++k) {
            const double x = dot3(faceCut.v[k], fb.axis);
            const double fa = dot3(faceCut.v[k], fb.right) / x, fbb = dot3(faceCut.v[k], fb.down) / x;
            amin = std::min(amin, fa), amax = std::max(amax, fa);
            bmin = std::min(bmin, fbb), bmax = std::max(bmax, fbb);
        }
        auto index = [&](double x) { return std::clamp(static_cast<int>(std::floor((x + 1.0) * 0.5 * N)), 0, N - 1); };
        const int i0 = index(amin - 1e-12), i1 = index(amax + 1e-12);
        const int j0 = index(bmin - 1e-12), j1 = index(bmax + 1e-12);
        const CubeCell& cell = g.cells[f];
        for (int fi = i0; fi <= i1; ++fi) {
            clip(faceCut, {fb.right - gridLine(fi, N) * fb.axis, false}, a);
            clip(a, {gridLine(fi + 1, N) * fb.axis - fb.right, false}, column);
            if (column.n < 3) continue;
            for (int fj = j0; fj <= j1; ++fj) {
                clip(column, {fb.down - gridLine(fj, N) * fb.axis, false}, rowCut);
                clip(rowCut, {gridLine(fj + 1, N) * fb.axis - fb.down, false}, texel);
                if (texel.n < 3) continue;
                const int li = cell.rotated180 ? N - 1 - fi : fi, lj = cell.rotated180 ? N - 1 - fj : fj;
                visit(cell.col * N + li, cell.row * N + lj, polygonArea(texel));
            }
        }
    }
}

// ---- latlong source ----------------------------------------------------------------

// One edge of P for the boundary integral (see the top of the file).
struct Arc {
    bool skip = true;      // a meridian, or no change of longitude
    bool equator = false;  // rho = 0: the circle theta = pi / 2
    double dphi = 0, my = 0, rho = 0;
    double psiS = 0, psiE = 0, alphaS = 0, alphaE = 0;
    int wraps = 0;  // psiS + dphi = psiE + 2 pi wraps
    double thetaMin = 0, thetaMax = kPi;  // the arc's colatitude range
};

// Colatitude of a direction (well conditioned at the poles).
double colatitude(const dvec3& v) { return std::atan2(std::sqrt(v.x * v.x + v.z * v.z), v.y); }

// The arc p -> q on plane h, whose ends have colatitudes thP, thQ.
Arc makeArc(const dvec3& p, const dvec3& q, double thP, double thQ, const HalfSpace& h) {
    Arc a;
    a.thetaMin = std::min(thP, thQ), a.thetaMax = std::max(thP, thQ);
    if (h.meridian) {
        // dphi = 0, but the arc may pass a pole (ends on opposite meridians)
        if (p.x * q.x + p.z * q.z < 0) {
            if (p.y / std::sqrt(dot3(p, p)) + q.y / std::sqrt(dot3(q, q)) > 0) a.thetaMin = 0;
            else a.thetaMax = kPi;
        }
        return a;
    }
    a.dphi = std::atan2(p.z * q.x - p.x * q.z, p.x * q.x + p.z * q.z);
    if (a.dphi == 0.0) return a;
    a.skip = false;
    dvec3 m = h.n * (1.0 / std::sqrt(dot3(h.n, h.n)));
    if (m.y < 0) m = -m;
    a.my = m.y;
    a.rho = std::sqrt(m.x * m.x + m.z * m.z);
    if (a.rho == 0.0) {
        a.equator = true;
        return a;
    }
    auto end = [&](const dvec3& v, double& psi, double& alpha) {
        const double X = m.x * v.z - m.z * v.x, Y = -(m.x * v.x + m.z * v.z);
        psi = std::atan2(X, Y);
        alpha = std::atan2(X, std::sqrt(m.y * m.y * (v.x * v.x + v.z * v.z) + Y * Y));
    };
    end(p, a.psiS, a.alphaS);
    end(q, a.psiE, a.alphaE);
    a.wraps = static_cast<int>(std::lround((a.psiS + a.dphi - a.psiE) / kTwoPi));
    // the circle's highest point (psi = 0) and lowest (psi = +-pi) when on the arc
    const double lo = std::min(a.psiS, a.psiS + a.dphi), hi = std::max(a.psiS, a.psiS + a.dphi);
    const double top = std::atan2(a.my, a.rho);
    if (lo <= 0 && hi >= 0) a.thetaMin = std::min(a.thetaMin, top);
    if ((lo <= kPi && hi >= kPi) || (lo <= -kPi && hi >= -kPi)) a.thetaMax = std::max(a.thetaMax, kPi - top);
    return a;
}

// integral over the arc of (1 - cos(min(theta, c))) dphi, theta = c given
// by its cosine and sine
double capIntegral(const Arc& a, double c, double cosC, double sinC) {
    if (a.skip) return 0.0;
    if (a.equator) return a.dphi * (1.0 - std::max(cosC, 0.0));
    // wholly outside the cap: cos(min) = cos c; wholly inside: the arc is
    // all |psi| <= beta, or the whole circle is (beta = pi) when it wraps
    if (a.thetaMin >= c) return a.dphi * (1.0 - cosC);
    if (a.thetaMax <= c) return a.dphi - (a.alphaE - a.alphaS);
    const double num = cosC * a.my, den = sinC * a.rho;
    double beta = 0.0, alphaB = 0.0;
    if (num <= -den) {
        beta = kPi;  // the whole circle is within the cap
    } else if (num < den) {
        const double kappa = num / den;
        beta = std::acos(kappa);
        alphaB = std::atan2(a.rho * sinC * std::sqrt((1.0 - kappa) * (1.0 + kappa)), a.my);
    }  // else beta = 0: the whole circle is outside
    auto F = [&](double psi, double alpha) {
        if (psi > beta) return alphaB + cosC * (psi - beta);
        if (psi < -beta) return -alphaB + cosC * (psi + beta);
        return alpha;
    };
    const double period = 2.0 * alphaB + cosC * (kTwoPi - 2.0 * beta);
    const double I = F(a.psiE, a.alphaE) - F(a.psiS, a.alphaS) + a.wraps * period;
    return a.dphi - I;
}

// Longitude boundary k of a W-column latlong (column c spans [lambda(c + 1),
// lambda(c)]), k taken mod W so that the seam is one plane.
double columnBoundary(int k, int W) {
    k %= W;
    return kPi * (1.0 - 2.0 * k / W);
}

void latlongSourceAreas(const OutputTexel& t, int W, int H, AreaVisitor visit) {
    // mirrored in y when T lies mostly south (so that P never holds the south pole)
    const bool mirror = t.centre.y < 0;
    Polygon tp = t.poly;
    dvec3 centre = t.centre;
    if (mirror) {
        for (int k = 0; k < tp.n; ++k) tp.v[k].y = -tp.v[k].y, tp.edge[k].n.y = -tp.edge[k].n.y;
        centre.y = -centre.y;
    }
    const double orientation = mirror ? -1.0 : 1.0;

    // candidate columns: all when T holds or touches a pole, else T's
    // longitude range (that of its vertices: longitude is monotonic along a
    // great-circle arc that misses the poles, and T, convex without a pole,
    // does not reach the meridian opposite its centre)
    bool pole = false;
    for (double s : {1.0, -1.0}) {
        bool inside = true;
        for (int k = 0; k < tp.n; ++k)
            inside = inside && s * tp.edge[k].n.y >= -1e-12 * std::sqrt(dot3(tp.edge[k].n, tp.edge[k].n));
        pole = pole || inside;
    }
    int c0 = 0, count = W;
    if (!pole) {
        const double phiC = std::atan2(centre.x, centre.z);
        double lo = 0, hi = 0;
        for (int k = 0; k < tp.n; ++k) {
            const dvec3& v = tp.v[k];
            const double d = std::atan2(centre.z * v.x - centre.x * v.z, centre.x * v.x + centre.z * v.z);
            lo = std::min(lo, d), hi = std::max(hi, d);
        }
        // column x = W (0.5 - lambda / 2 pi)
        const double xmin = W * (0.5 - (phiC + hi) / kTwoPi), xmax = W * (0.5 - (phiC + lo) / kTwoPi);
        c0 = static_cast<int>(std::floor(xmin - 1e-9));
        count = std::min(W, static_cast<int>(std::floor(xmax + 1e-9)) - c0 + 1);
    }

    Polygon half, P;
    Arc arcs[kMaxVertices];
    for (int n = 0; n < count; ++n) {
        const int c = ((c0 + n) % W + W) % W;
        const double la = columnBoundary(c + 1, W), lb = columnBoundary(c, W);
        clip(tp, {{std::cos(la), 0.0, -std::sin(la)}, true}, half);
        clip(half, {{-std::cos(lb), 0.0, std::sin(lb)}, true}, P);
        if (P.n < 3) continue;
        // the edges, and P's colatitude range (that of its arcs: their
        // ends, highest and lowest points, a pole a meridian edge passes)
        double th[kMaxVertices];
        for (int k = 0; k < P.n; ++k) th[k] = colatitude(P.v[k]);
        double thMin = kPi, thMax = 0;
        for (int k = 0; k < P.n; ++k) {
            const int l = k + 1 == P.n ? 0 : k + 1;
            arcs[k] = makeArc(P.v[k], P.v[l], th[k], th[l], P.edge[k]);
            thMin = std::min(thMin, arcs[k].thetaMin), thMax = std::max(thMax, arcs[k].thetaMax);
        }
        const int r0 = std::clamp(static_cast<int>(std::floor(thMin * H / kPi - 1e-9)), 0, H - 1);
        const int r1 = std::clamp(static_cast<int>(std::floor(thMax * H / kPi + 1e-9)), 0, H - 1);
        // A(theta_k) for the parallels k = r0 .. r1 + 1; row r is A(r + 1) - A(r)
        auto capArea = [&](int k) {
            if (k == 0) return 0.0;  // the cap is the pole: no area
            const double thetaC = kPi * k / H, cosC = std::cos(thetaC), sinC = std::sin(thetaC);
            double sum = 0.0;
            for (int e = 0; e < P.n; ++e) sum += capIntegral(arcs[e], thetaC, cosC, sinC);
            return sum;
        };
        double prev = capArea(r0);
        for (int r = r0; r <= r1; ++r) {
            const double next = capArea(r + 1);
            visit(c, mirror ? H - 1 - r : r, orientation * (next - prev));
            prev = next;
        }
    }
}

bool orthogonal(const dmat3& m) {
    const dmat3 g = glm::transpose(m) * m;
    for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b)
            if (!(std::fabs(g[a][b] - (a == b ? 1.0 : 0.0)) <= 1e-9)) return false;
    return true;
}

}  // namespace

bool exactBoxSupported(Layout from, Layout to) {
    return isCubeLayout(to) && (from == Layout::latlong || isCubeLayout(from));
}

bool exactBoxTexelAreas(Layout from, int srcWidth, int srcHeight, Layout to, int width, int height,
                        const dmat3& worldFromFile, int i, int j, AreaVisitor visit) {
    if (!exactBoxSupported(from, to) || !checkLayoutSize(from, srcWidth, srcHeight) ||
        !checkLayoutSize(to, width, height) || !orthogonal(worldFromFile))
        return false;
    if (from == Layout::latlong && srcWidth < 4) return false;  // a lune must be narrower than pi
    assert(i >= 0 && i < width && j >= 0 && j < height);
    if (i < 0 || i >= width || j < 0 || j >= height) return false;
    OutputTexel t;
    if (!cubeTexelPolygon(to, cubeFaceSize(to, width, height), i, j, glm::transpose(worldFromFile), t)) return true;
    if (from == Layout::latlong) latlongSourceAreas(t, srcWidth, srcHeight, visit);
    else cubeSourceAreas(t, from, cubeFaceSize(from, srcWidth, srcHeight), visit);
    return true;
}

bool exactBoxTexelAverage(const Image& src, Layout from, Layout to, int width, int height,
                          const dmat3& worldFromFile, int i, int j, double rgb[3]) {
    if (src.empty() || src.channels < 3) return false;
    double sum[3] = {0, 0, 0}, area = 0;
    auto add = [&](int x, int y, double sr) {
        const float* p = src.at(x, y);
        if (!(std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]))) return;
        for (int c = 0; c < 3; ++c) sum[c] += sr * p[c];
        area += sr;
    };
    if (!exactBoxTexelAreas(from, src.width, src.height, to, width, height, worldFromFile, i, j,
                            makeAreaVisitor(add)))
        return false;
    for (int c = 0; c < 3; ++c) rgb[c] = area > 0 ? sum[c] / area : 0.0;
    return true;
}

}  // namespace ibl::detail
