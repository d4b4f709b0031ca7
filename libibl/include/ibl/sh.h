// Real spherical harmonics in the world coordinates of CONVENTIONS.md
// ("Spherical harmonics"): orthonormal on the unit sphere, index
// k = l*(l+1) + m, basis tag "real-orthonormal-yup-v1".
//
// Definition (the one the CONVENTIONS table writes out for bands 0-2):
// with z = w.z, phi = atan2(w.y, w.x), sin(theta) = sqrt(x^2 + y^2),
//   K_lm  = sqrt((2l+1)/(4 pi) * (l-|m|)! / (l+|m|)!)
//   Y_l0  = K_l0 P_l(z)
//   Y_lm  = sqrt(2) K_lm P_l^m(z) cos(m phi)        m > 0
//   Y_l-m = sqrt(2) K_lm P_l^m(z) sin(m phi)        m > 0
// where P_l^m is the associated Legendre function WITHOUT the
// Condon-Shortley phase (P_1^1 = +sin(theta)), so that Y1-1 = +0.488603 y,
// Y11 = +0.488603 x, Y2-1 = +1.092548 y z, ... exactly as the table says.
// The polar axis is +Z (the table's Y10 = 0.488603 z), although +Y is up.
#pragma once
#include <vector>

#include "ibl/layout.h"

namespace ibl {

// Highest order shEvaluate supports (the recurrence is stable far beyond).
inline constexpr int kShMaxOrder = 32;

// Number of coefficients of an order-L expansion (bands 0..L): (L+1)^2.
constexpr int shCount(int order) { return (order + 1) * (order + 1); }
inline constexpr int shIndex(int l, int m) { return l * (l + 1) + m; }

// Writes Y_k(w), k = 0 .. shCount(order) - 1, to out. w must be a unit
// vector; 0 <= order <= kShMaxOrder.
void shEvaluate(int order, const dvec3& w, double* out);
std::vector<double> shEvaluate(int order, const dvec3& w);

// The zonal coefficient A_l of the clamped-cosine (Lambert) kernel, so that
// E(n) = sum A_l L_lm Y_lm(n): A_0 = pi, A_1 = 2 pi / 3, 0 for odd l > 1.
double shLambertA(int l);

}  // namespace ibl
