// The split-sum DFG terms and their table (definition in ibl/dfg.h).
//
// Estimator. Frame: n = +z, v = (sv, 0, cv) with cv = NoV, sv = sqrt(1 - cv^2);
// the half vector h = (s cos(phi), s sin(phi), c) at elevation theta
// (s = sin(theta), c = cos(theta) = NoH), l = 2 (v.h) h - v. The map h -> l has
// |d omega_l / d omega_h| = 4 VoH (Walter et al. 2007, eq. 14), i.e. the
// Jacobian from h to l is d omega_h = d omega_l / (4 VoH), so
//     A = integral D G (1 - Fc) / (4 NoV) d omega_l
//       = integral [D(h) NoH d omega_h] * G (1 - Fc) VoH / (NoV NoH)
// over the h whose l lies above the horizon (NoL > 0 implies VoH > 0), and B
// the same with Fc in place of 1 - Fc. D(h) NoH d omega_h is the GGX pdf of
// h: with t = tan^2(theta) it is d P(theta) d phi / (2 pi), where
//     P(theta) = t / (alpha^2 + t)
// is the GGX CDF of theta. So with u = P(theta), i.e. t = alpha^2 u / (1 - u),
// the pdf is uniform in (u, phi) and, folding phi -> -phi (the integrand is
// even in phi),
//     A = (1 / pi) integral_0^1 du integral_0^pi d phi  g_A,
//     g_A = G (1 - Fc) VoH / (NoV NoH) [NoL > 0],  g_B = G Fc VoH / (NoV NoH) [NoL > 0].
// Height-correlated Smith (Heitz 2014, "Understanding the Masking-Shadowing
// Function") with S_x = sqrt(1 + alpha^2 tan^2(theta_x)), Lambda = (S - 1) / 2:
// G = 1 / (1 + Lambda_v + Lambda_l) = 2 / (S_v + S_l), written
//     G = 2 NoL NoV / (NoL sqrt(NoV^2 + alpha^2 sv^2) + NoV sqrt(NoL^2 + alpha^2 (1 - NoL^2)))
// which stays finite at the horizon (G -> 0 linearly in NoL).
//
// Horizon. NoL = 2 VoH c - cv = sv sin(2 theta) cos(phi) + cv cos(2 theta), so
// l is above the horizon iff cos(phi) > kappa = -cv cos(2 theta) / (sv sin(2 theta)):
// the whole circle for theta <= theta1 = pi/4 - theta_v/2, phi < phi_c =
// acos(kappa) for theta1 < theta < theta2 = pi/4 + theta_v/2, nothing beyond.
// The inner phi integral runs over [0, phi_c] only.
//
// Quadrature (Gauss-Legendre, kNodes points per panel, in both variables).
// The uniform u is right where the D peak is (small t), but for small alpha
// every theta of order one is squeezed into 1 - u ~ alpha^2, and that is where
// the horizon cuts. So the outer variable is
//     w = sqrt(u)                     for u <= 1/2 (sqrt: the partial-circle
//                                     integrand has odd powers of s ~ sqrt(u)),
//     x = log(u / (1 - u)) = log(t / alpha^2), du = u (1 - u) dx,  for u >= 1/2,
// split at x = 0 and at the horizon breakpoints x1 = x(theta1), x2 = x(theta2),
// x segments in panels of at most kMaxPanel. At x1 and x2 the phi-integrated
// integrand has algebraic end-point singularities (like (x - x1)^{3/2} and
// (x2 - x)^{1/2}); the smoothstep x = a + (b - a)(3 tau^2 - 2 tau^3) has
// x - a ~ tau^2 at the ends, so with its Jacobian they become tau^4 and tau^2,
// smooth for Gauss-Legendre. G has a feature of width ~alpha in NoL at the
// horizon, so the last kHorizonPanel * alpha of a segment that ends at x1 or
// x2 is a panel of its own, and a partial phi range is clustered at phi_c by
// phi = phi_c (1 - (1 - tau)^2).
// Every node count and breakpoint depends on (NoV, p) only: deterministic.
// Convergence (against 2x and 4x the nodes and 2x, 4x shorter panels) and the
// oracles it was checked with are in docs/dfg.md.
#include "ibl/dfg.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstddef>
#include <iterator>
#include <limits>
#include <numbers>
#include <string>

#include "ibl/layout.h"
#include "parallel.h"

namespace ibl {

namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kMinNoV = 1e-4;  // NoV is clamped to [kMinNoV, 1]
// Below this alpha the mirror limit is returned: the lobe departs from it by
// ~(alpha / NoV)^2 / 2 (measured down to alpha = 1e-8), < 1e-16 at NoV >= kMinNoV.
constexpr double kMirrorAlpha = 1e-12;
constexpr int kNodes = 12;             // Gauss-Legendre points per panel
constexpr double kMaxPanel = 3.0;      // longest panel in x = log(t / alpha^2)
constexpr double kHorizonPanel = 3.0;  // last panel before a horizon breakpoint, in units of alpha

// tau in [0, 1] -> s in [0, 1] with ds/dtau, clustered at both ends
// (smoothstep) or at the right end only.
struct Warp {
    double s, ds;
};
Warp clusterBoth(double t) { return {t * t * (3.0 - 2.0 * t), 6.0 * t * (1.0 - t)}; }
Warp clusterRight(double t) { return {1.0 - (1.0 - t) * (1.0 - t), 2.0 * (1.0 - t)}; }

// N-point Gauss-Legendre rule on [0, 1] (Newton on P_N), with cos(pi x) for
// the full-circle phi range and the right-clustered nodes and weights
// (clusterRight) for the partial one.
template <int N>
struct GaussRule {
    std::array<double, N> x{}, w{}, cosPiX{}, xRight{}, wRight{};
    GaussRule() {
        for (int i = 0; i < N; ++i) {
            double t = std::cos(kPi * (i + 0.75) / (N + 0.5)), dp = 1.0;
            for (int it = 0; it < 100; ++it) {
                double p0 = 1.0, p1 = t;
                for (int k = 2; k <= N; ++k) {
                    const double p2 = ((2.0 * k - 1.0) * t * p1 - (k - 1.0) * p0) / k;
                    p0 = p1;
                    p1 = p2;
                }
                dp = N * (t * p1 - p0) / (t * t - 1.0);
                const double dt = p1 / dp;
                t -= dt;
                if (std::fabs(dt) < 1e-16) break;
            }
            x[i] = 0.5 * (1.0 - t);
            w[i] = 1.0 / ((1.0 - t * t) * dp * dp);  // 2 / ((1 - t^2) P'^2), halved for [0, 1]
            cosPiX[i] = std::cos(kPi * x[i]);
            const Warp q = clusterRight(x[i]);
            xRight[i] = q.s;
            wRight[i] = q.ds * w[i];
        }
    }
};

template <int N>
const GaussRule<N>& gaussRule() {
    static const GaussRule<N> rule;
    return rule;
}

// cos(x) for x in [0, pi] as -sin(x - pi/2), Taylor to z^21 on |z| <= pi/2
// (truncation < 2e-18, 3e-16 from std::cos over [0, pi] with rounding): the
// inner loop's one transcendental, cheaper than std::cos and vectorisable.
double cosOnZeroPi(double x) {
    const double z = x - 0.5 * kPi, z2 = z * z;
    // 1 / (2k + 1)! with alternating signs, k = 10 down to 0
    static constexpr double c[] = {1.0 / 51090942171709440000.0, -1.0 / 121645100408832000.0,
                                   1.0 / 355687428096000.0,      -1.0 / 1307674368000.0,
                                   1.0 / 6227020800.0,           -1.0 / 39916800.0,
                                   1.0 / 362880.0,               -1.0 / 5040.0,
                                   1.0 / 120.0,                  -1.0 / 6.0,
                                   1.0};
    double p = c[0];
    for (std::size_t k = 1; k < std::size(c); ++k) p = p * z2 + c[k];
    return -z * p;
}

double logisticOf(double x) { return 1.0 / (1.0 + std::exp(-x)); }  // u of x; 0 at -inf

// The quadrature of the file comment for one (NoV, alpha); N, maxPanel and
// horizonPanel are parameters only so that a convergence study can refine them.
template <int N>
class DfgQuadrature {
public:
    DfgQuadrature(double NoV, double alpha, double maxPanel, double horizonPanel)
        : cv_(NoV),
          sv_(std::sqrt(std::max(0.0, 1.0 - NoV * NoV))),
          alpha_(alpha),
          a2_(alpha * alpha),
          viewTerm_(std::sqrt(NoV * NoV + alpha * alpha * (1.0 - NoV * NoV))),
          maxPanel_(maxPanel),
          horizonPanel_(horizonPanel) {}

    std::array<double, 2> run() {
        const double thetaV = std::acos(cv_);
        const double theta1 = 0.25 * kPi - 0.5 * thetaV, theta2 = 0.25 * kPi + 0.5 * thetaV;
        const double x1 = xOfTheta(theta1), x2 = xOfTheta(theta2);
        assert(x1 <= x2);
        // u in [0, u(min(0, x1))]: the whole circle, up to the horizon if x1 < 0.
        wSegment(0.0, std::sqrt(logisticOf(std::min(0.0, x1))), false);
        // The rest of u <= 1/2 (x2 < 0 only by rounding, at alpha = 1, NoV = 1).
        const double xMid = std::min(0.0, x2);
        if (x1 < xMid) wSegment(std::sqrt(logisticOf(x1)), std::sqrt(logisticOf(xMid)), true);
        // u >= 1/2: the whole circle up to x1, then partial up to x2.
        if (x1 > 0.0) xSegment(0.0, x1);
        if (x2 > std::max(0.0, x1)) xSegment(std::max(0.0, x1), x2);
        return {sumA_ / kPi, sumB_ / kPi};
    }

private:
    double xOfTheta(double theta) const {
        const double t = std::tan(theta);
        return theta > 0.0 ? std::log(t * t / a2_) : -std::numeric_limits<double>::infinity();
    }

    // w = sqrt(u) over [w0, w1]; du = 2 w dw. Clustered at both ends when w0
    // is a horizon breakpoint, else at w1 only (u = 0 is a regular end).
    void wSegment(double w0, double w1, bool fromHorizon) {
        const GaussRule<N>& r = gaussRule<N>();
        const double len = w1 - w0;
        for (int i = 0; i < N; ++i) {
            const Warp q = fromHorizon ? clusterBoth(r.x[i]) : clusterRight(r.x[i]);
            const double w = w0 + len * q.s, u = w * w, omu = 1.0 - u, d = omu + a2_ * u;
            addElevation(a2_ * u / d, omu / d, 2.0 * w * len * q.ds * r.w[i]);
        }
    }

    // x over [x0, x1], which ends at a horizon breakpoint (x1 or x2): smoothstep
    // over the segment, ceil(length / maxPanel) equal panels in tau, and a
    // last panel of horizonPanel * alpha before the end.
    void xSegment(double x0, double x1) {
        const double d = horizonPanel_ * alpha_;
        if (x1 - x0 > 2.0 * d) {
            xPanels(x0, x1 - d);
            xPanels(x1 - d, x1);
        } else {
            xPanels(x0, x1);
        }
    }

    void xPanels(double x0, double x1) {
        const GaussRule<N>& r = gaussRule<N>();
        const double len = x1 - x0;
        const int panels = std::max(1, static_cast<int>(std::ceil(len / maxPanel_)));
        for (int k = 0; k < panels; ++k)
            for (int i = 0; i < N; ++i) {
                const Warp q = clusterBoth((k + r.x[i]) / panels);
                const double x = x0 + len * q.s, e = std::exp(-x);  // e = (1 - u) / u = alpha^2 / t
                const double pdf = e / ((1.0 + e) * (1.0 + e));      // du / dx = u (1 - u)
                addElevation(a2_ / (e + a2_), e / (e + a2_), len * q.ds * r.w[i] / panels * pdf);
            }
    }

    // Adds weight * integral_0^phi_c (g_A, g_B) d phi at sin^2, cos^2 of theta.
    void addElevation(double s2, double c2, double weight) {
        const GaussRule<N>& r = gaussRule<N>();
        const double s = std::sqrt(s2), c = std::sqrt(c2);
        // NoL > 0 iff cos(phi) den > num (den >= 0).
        const double den = 2.0 * sv_ * s * c, num = -cv_ * (c2 - s2);
        if (num >= den) return;  // no phi above the horizon (kappa >= 1)
        const bool partial = num > -den;
        const double phiC = partial ? std::acos(num / den) : kPi;
        // Branch-free over the nodes (NoL <= 0 gives G = 0), in arrays so that
        // the compiler may vectorise; the sums stay in node order.
        const double* wq = partial ? r.wRight.data() : r.w.data();
        std::array<double, N> cosPhi, termA, termB;
        if (partial)
            for (int i = 0; i < N; ++i) cosPhi[i] = cosOnZeroPi(phiC * r.xRight[i]);
        else
            cosPhi = r.cosPiX;
        // G VoH / (NoV NoH) = (2 / c) NoL VoH / (NoL viewTerm + NoV lightTerm)
        const double svS = sv_ * s, cvC = cv_ * c, toGv = 2.0 / c;
        for (int i = 0; i < N; ++i) {
            const double voh = svS * cosPhi[i] + cvC, nol = std::max(0.0, 2.0 * voh * c - cv_);
            const double lightTerm = std::sqrt(nol * nol + a2_ * (1.0 - nol * nol));
            const double gv = toGv * nol * voh / (nol * viewTerm_ + cv_ * lightTerm);
            const double o = std::max(0.0, 1.0 - voh), o2 = o * o, fc = o2 * o2 * o;
            termA[i] = wq[i] * (gv - fc * gv);
            termB[i] = wq[i] * fc * gv;
        }
        double a = 0.0, b = 0.0;
        for (int i = 0; i < N; ++i) {
            a += termA[i];
            b += termB[i];
        }
        sumA_ += weight * phiC * a;
        sumB_ += weight * phiC * b;
    }

    double cv_, sv_, alpha_, a2_, viewTerm_, maxPanel_, horizonPanel_;
    double sumA_ = 0.0, sumB_ = 0.0;
};

template <int N>
std::array<double, 2> dfgQuadrature(double NoV, double roughness, double maxPanel, double horizonPanel) {
    if (std::isnan(NoV) || std::isnan(roughness)) {
        const double nan = std::numeric_limits<double>::quiet_NaN();
        return {nan, nan};
    }
    const double nv = std::clamp(NoV, kMinNoV, 1.0);
    const double p = std::clamp(roughness, 0.0, 1.0), alpha = p * p;
    if (alpha < kMirrorAlpha) {
        // Mirror: D is a delta at h = n, so l = reflect(v), VoH = NoV, G = 1.
        const double o = 1.0 - nv, o2 = o * o, fc = o2 * o2 * o;
        return {1.0 - fc, fc};
    }
    return DfgQuadrature<N>(nv, alpha, maxPanel, horizonPanel).run();
}

// Continuous texel coordinate of c in [0, 1] on an axis of n texels: integer
// at texel centres (the inverse of texelCentre).
double texelCoordinate(double c, int n) { return c * n - 0.5; }

}  // namespace

std::array<double, 2> dfgIntegrate(double NoV, double roughness) {
    return dfgQuadrature<kNodes>(NoV, roughness, kMaxPanel, kHorizonPanel);
}

std::array<double, 2> DfgTable::sample(double NoV, double roughness) const {
    assert(size >= 2 && ab.size() == 2 * static_cast<std::size_t>(size) * size);
    // One axis: the two texels and the weight of the second. A coordinate
    // within 1e-9 texel of a centre reads that texel alone (c * n - 0.5 is
    // not always exactly the integer at a centre c = (i + 0.5) / n).
    auto axis = [this](double c, int& i0, int& i1, double& f) {
        double x = texelCoordinate(c, size);
        x = std::isnan(x) ? 0.0 : std::clamp(x, 0.0, size - 1.0);
        const double nearest = std::round(x);
        if (std::fabs(x - nearest) <= 1e-9) x = nearest;
        i0 = std::min(static_cast<int>(x), size - 2);
        f = x - i0;
        i1 = i0 + 1;
    };
    int i0, i1, j0, j1;
    double fx, fy;
    axis(NoV, i0, i1, fx);
    axis(roughness, j0, j1, fy);
    // (1 - f) a + f b is exactly a at f = 0 and exactly b at f = 1.
    auto lerp = [](double a, double b, double f) { return (1.0 - f) * a + f * b; };
    std::array<double, 2> out;
    for (int c = 0; c < 2; ++c) {
        auto t = [&](int i, int j) { return double(ab[2 * (static_cast<std::size_t>(j) * size + i) + c]); };
        out[c] = lerp(lerp(t(i0, j0), t(i1, j0), fx), lerp(t(i0, j1), t(i1, j1), fx), fy);
    }
    return out;
}

Result<DfgTable> dfgTable(int size, const ExecOptions& exec) {
    if (size < 2 || size > 1024) return makeError("dfg table: size " + std::to_string(size) + " outside [2, 1024]");
    DfgTable table;
    table.size = size;
    table.ab.assign(2 * static_cast<std::size_t>(size) * size, 0.0f);
    // ~800 integrand evaluations per texel (mean over the table).
    detail::parallelRows(size, 800.0 * size, exec, [&](int rowBegin, int rowEnd) {
        for (int j = rowBegin; j < rowEnd; ++j)
            for (int i = 0; i < size; ++i) {
                const std::array<double, 2> r = dfgIntegrate(texelCentre(i, size), texelCentre(j, size));
                float* t = table.ab.data() + 2 * (static_cast<std::size_t>(j) * size + i);
                t[0] = static_cast<float>(r[0]);
                t[1] = static_cast<float>(r[1]);
            }
    });
    return table;
}

}  // namespace ibl
