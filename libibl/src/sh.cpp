// Real orthonormal spherical harmonics (definition in ibl/sh.h).
//
// Evaluation without trigonometry (Sloan, "Efficient Spherical Harmonic
// Evaluation", JCGT 2013, section 2; Holmes & Featherstone, J. Geodesy 2002,
// for the normalised recurrence):
//
// Write P_l^m(z) = sin(theta)^m Q_l^m(z) with Q a polynomial in z, and
// sin(theta)^m cos(m phi) = C_m, sin(theta)^m sin(m phi) = S_m, which are
// the real and imaginary parts of (x + i y)^m:
//   C_m = x C_{m-1} - y S_{m-1},   S_m = x S_{m-1} + y C_{m-1},  C_0 = 1, S_0 = 0.
// The normalised N_l^m = K_lm Q_l^m stays O(sqrt(l)) for every l, m, where the
// unnormalised Q_m^m = (2m-1)!! overflows near l = 150; its recurrences are
//   N_0^0     = sqrt(1 / (4 pi))
//   N_m^m     = sqrt((2m+1) / (2m)) N_{m-1}^{m-1}
//   N_{m+1}^m = sqrt(2m+3) z N_m^m
//   N_l^m     = a_lm (z N_{l-1}^m - b_lm N_{l-2}^m),
//               a_lm = sqrt((4l^2 - 1) / (l^2 - m^2)),
//               b_lm = sqrt(((l-1)^2 - m^2) / (4(l-1)^2 - 1)).
// (From Q_m^m = (2m-1) Q_{m-1}^{m-1}, Q_{m+1}^m = (2m+1) z Q_m^m and
// (l-m) Q_l^m = (2l-1) z Q_{l-1}^m - (l+m-1) Q_{l-2}^m, times the ratios of
// K_lm.) Without the Condon-Shortley phase every Q_m^m is positive, which is
// the sign convention of the CONVENTIONS table. Then
//   Y_l0 = N_l^0,  Y_lm = sqrt(2) N_l^m C_m,  Y_l-m = sqrt(2) N_l^m S_m.
#include "ibl/sh.h"

#include <cassert>
#include <cmath>
#include <numbers>

namespace ibl {

void shEvaluate(int order, const dvec3& w, double* out) {
    assert(order >= 0 && order <= kShMaxOrder);
    const double x = w.x, y = w.y, z = w.z;
    const double sqrt2 = std::numbers::sqrt2;
    double nmm = 0.5 / std::sqrt(std::numbers::pi);  // N_m^m, starting at m = 0
    double cm = 1.0, sm = 0.0;                       // C_m, S_m
    for (int m = 0; m <= order; ++m) {
        if (m > 0) {
            nmm *= std::sqrt((2.0 * m + 1.0) / (2.0 * m));
            double c = x * cm - y * sm;
            sm = x * sm + y * cm;
            cm = c;
        }
        // Walk l = m .. order along the column m with the three-term recurrence.
        double prev = 0.0, cur = nmm;  // N_{l-1}^m, N_l^m
        for (int l = m; l <= order; ++l) {
            if (l == m + 1) {
                prev = cur;
                cur = std::sqrt(2.0 * m + 3.0) * z * nmm;
            } else if (l > m + 1) {
                double l2 = double(l) * l, m2 = double(m) * m, lm1 = l - 1.0;
                double a = std::sqrt((4.0 * l2 - 1.0) / (l2 - m2));
                double b = std::sqrt((lm1 * lm1 - m2) / (4.0 * lm1 * lm1 - 1.0));
                double next = a * (z * cur - b * prev);
                prev = cur;
                cur = next;
            }
            if (m == 0) {
                out[shIndex(l, 0)] = cur;
            } else {
                out[shIndex(l, m)] = sqrt2 * cur * cm;
                out[shIndex(l, -m)] = sqrt2 * cur * sm;
            }
        }
    }
}

std::vector<double> shEvaluate(int order, const dvec3& w) {
    std::vector<double> y(static_cast<size_t>(shCount(order)));
    shEvaluate(order, w, y.data());
    return y;
}

// CONVENTIONS.md: A_l = 2 pi (-1)^(l/2 - 1) / ((l + 2)(l - 1)) * l! / (2^l ((l/2)!)^2)
// for even l >= 2. The last factor is binomial(l, l/2) / 2^l =
// prod_{k=1}^{l/2} (2k - 1) / (2k), computed as that product (no overflow).
double shLambertA(int l) {
    const double pi = std::numbers::pi;
    if (l < 0) return 0.0;
    if (l == 0) return pi;
    if (l == 1) return 2.0 * pi / 3.0;
    if (l % 2 != 0) return 0.0;
    double central = 1.0;
    for (int k = 1; k <= l / 2; ++k) central *= (2.0 * k - 1.0) / (2.0 * k);
    double sign = (l / 2 - 1) % 2 == 0 ? 1.0 : -1.0;
    return 2.0 * pi * sign / ((l + 2.0) * (l - 1.0)) * central;
}

}  // namespace ibl
