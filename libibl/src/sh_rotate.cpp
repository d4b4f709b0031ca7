// Rotation of real SH coefficients (ibl/sh.h) by the Ivanic-Ruedenberg
// recurrence: J. Ivanic, K. Ruedenberg, "Rotation Matrices for Real
// Spherical Harmonics. Direct Determination by Recursion", J. Phys. Chem.
// 100 (1996) 6342, with the corrections of J. Phys. Chem. A 102 (1998) 9099,
// and the sqrt(1 + delta(m,-1)) factor of V for m < 0 (the printed
// 1 - delta makes the matrices fail to be a representation).
//
// Band 1 is (Y1-1, Y10, Y11) = c1 (y, z, x) = c1 P w with P the permutation
// (x, y, z) -> (y, z, x). For L'(w) = L(R^T w) the band-1 coefficients are
// c' = P R P^T c, i.e. M1(a, b) = R(p(a), p(b)) with p(-1) = y, p(0) = z,
// p(1) = x. Higher bands are built from M1 and the band below:
//   M^l(m, n) = u U + v V + w W
// with, for d = (l + n)(l - n) if |n| < l else 2l (2l - 1),
//   u = sqrt((l + m)(l - m) / d)
//   v = 1/2 sqrt((1 + delta(m,0)) (l + |m| - 1)(l + |m|) / d) (1 - 2 delta(m,0))
//   w = -1/2 sqrt((l - |m| - 1)(l - |m|) / d) (1 - delta(m,0))
// and, with P_i(a, b) = M1(i, 0) M^{l-1}(a, b) for |b| < l,
//   P_i(a, l)  = M1(i, 1) M^{l-1}(a, l-1) - M1(i, -1) M^{l-1}(a, 1-l),
//   P_i(a, -l) = M1(i, 1) M^{l-1}(a, 1-l) + M1(i, -1) M^{l-1}(a, l-1):
//   U = P_0(m, n)
//   V = P_1(1, n) + P_-1(-1, n)                                          m = 0
//       P_1(m-1, n) sqrt(1 + delta(m,1)) - P_-1(1-m, n) (1 - delta(m,1))   m > 0
//       P_1(m+1, n) (1 - delta(m,-1)) + P_-1(-m-1, n) sqrt(1 + delta(m,-1)) m < 0
//   W = P_1(m+1, n) + P_-1(-m-1, n)   m > 0;   P_1(m-1, n) - P_-1(1-m, n)   m < 0
// (u and w vanish exactly where U and W would read outside band l - 1.)
// The recurrence is a representation of SO(3) in our basis (the sign
// convention without Condon-Shortley phase makes band 1 the plain permuted
// matrix), so M^l(R1 R2) = M^l(R1) M^l(R2); the tests check this and the
// agreement with evaluation at rotated directions.
//
// Improper R (det -1): R = -Q with Q a rotation, and L(R^T w) = L(-Q^T w);
// Y_lm(-w) = (-1)^l Y_lm(w), so odd bands change sign and Q rotates.
#include <cassert>
#include <cmath>
#include <vector>

#include "ibl/sh.h"

namespace ibl {
namespace {

// A (2l+1) x (2l+1) band matrix indexed by m, n in [-l, l].
class BandMatrix {
public:
    explicit BandMatrix(int l) : l_(l), n_(2 * l + 1), v_(static_cast<size_t>(n_) * n_, 0.0) {}
    double operator()(int m, int n) const { return v_[(m + l_) * n_ + (n + l_)]; }
    double& operator()(int m, int n) { return v_[(m + l_) * n_ + (n + l_)]; }
    int band() const { return l_; }

private:
    int l_, n_;
    std::vector<double> v_;
};

struct Recurrence {
    const BandMatrix& m1;
    const BandMatrix& prev;  // band l - 1
    int l;

    double p(int i, int a, int b) const {
        if (b == l) return m1(i, 1) * prev(a, l - 1) - m1(i, -1) * prev(a, 1 - l);
        if (b == -l) return m1(i, 1) * prev(a, 1 - l) + m1(i, -1) * prev(a, l - 1);
        return m1(i, 0) * prev(a, b);
    }

    double entry(int m, int n) const {
        const double d = std::abs(n) < l ? double(l + n) * (l - n) : 2.0 * l * (2.0 * l - 1.0);
        const int am = std::abs(m);
        const double dm0 = m == 0 ? 1.0 : 0.0;
        const double u = std::sqrt(double(l + m) * (l - m) / d);
        const double v = 0.5 * std::sqrt((1.0 + dm0) * (l + am - 1.0) * (l + am) / d) * (1.0 - 2.0 * dm0);
        const double w = -0.5 * std::sqrt(double(l - am - 1) * (l - am) / d) * (1.0 - dm0);
        double r = 0.0;
        if (u != 0.0) r += u * p(0, m, n);
        if (v != 0.0) r += v * termV(m, n);
        if (w != 0.0) r += w * termW(m, n);
        return r;
    }

    double termV(int m, int n) const {
        if (m == 0) return p(1, 1, n) + p(-1, -1, n);
        if (m > 0) {
            const double d1 = m == 1 ? 1.0 : 0.0;
            return p(1, m - 1, n) * std::sqrt(1.0 + d1) - p(-1, 1 - m, n) * (1.0 - d1);
        }
        const double d1 = m == -1 ? 1.0 : 0.0;
        return p(1, m + 1, n) * (1.0 - d1) + p(-1, -m - 1, n) * std::sqrt(1.0 + d1);
    }

    double termW(int m, int n) const {
        if (m > 0) return p(1, m + 1, n) + p(-1, -m - 1, n);
        return p(1, m - 1, n) - p(-1, 1 - m, n);
    }
};

BandMatrix bandOne(const glm::dmat3& q) {
    // glm is column-major: q[col][row]. Axis of m: -1 -> y, 0 -> z, 1 -> x.
    auto axis = [](int m) { return m == -1 ? 1 : (m == 0 ? 2 : 0); };
    BandMatrix b(1);
    for (int m = -1; m <= 1; ++m)
        for (int n = -1; n <= 1; ++n) b(m, n) = q[axis(n)][axis(m)];
    return b;
}

void applyBand(const BandMatrix& mat, const ShRgb& in, ShRgb& out) {
    const int l = mat.band();
    for (int m = -l; m <= l; ++m) {
        Rgb s{0, 0, 0};
        for (int n = -l; n <= l; ++n)
            for (int ch = 0; ch < 3; ++ch) s[ch] += mat(m, n) * in[shIndex(l, n)][ch];
        out[shIndex(l, m)] = s;
    }
}

}  // namespace

ShRgb shRotate(const ShRgb& c, int order, const glm::dmat3& R) {
    assert(order >= 0 && order <= kShMaxOrder && c.size() >= static_cast<size_t>(shCount(order)));
    const bool improper = glm::determinant(R) < 0.0;
    const glm::dmat3 q = improper ? -R : R;
    ShRgb in(c.begin(), c.begin() + shCount(order));
    if (improper)
        for (int l = 1; l <= order; l += 2)
            for (int m = -l; m <= l; ++m)
                for (double& v : in[shIndex(l, m)]) v = -v;
    ShRgb out(in.size());
    out[0] = in[0];
    if (order == 0) return out;
    const BandMatrix m1 = bandOne(q);
    applyBand(m1, in, out);
    BandMatrix prev = m1;
    for (int l = 2; l <= order; ++l) {
        BandMatrix cur(l);
        const Recurrence rec{m1, prev, l};
        for (int m = -l; m <= l; ++m)
            for (int n = -l; n <= l; ++n) cur(m, n) = rec.entry(m, n);
        applyBand(cur, in, out);
        prev = std::move(cur);
    }
    return out;
}

}  // namespace ibl
