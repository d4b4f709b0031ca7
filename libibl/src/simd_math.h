// Private: exp and log of four doubles at a time (GCC vector extensions),
// for the quadrature weights of filter_quadrature.cpp.
#pragma once
#include <cstddef>
#include <cstring>

namespace ibl::detail {

using v4d = double __attribute__((vector_size(32)));
using v4l = long long __attribute__((vector_size(32)));

// exp and log four lanes at a time (always inlined, so they are compiled
// for whichever clone of cellSumsSelect calls them). Relative error < 5e-16
// (exp: Taylor to r^12 on |r| <= ln 2 / 2 after n ln 2 is taken out, two-part
// ln 2; log: 2 atanh((m - 1) / (m + 1)) to s^21 with m in [sqrt 1/2, sqrt 2)),
// tested against std::exp / std::log in test_filter.cpp (SimdMath; -Wno-psabi
// in CMakeLists.txt silences GCC's ABI note on their 32-byte arguments).
// sum c[k] x^(N-1-k) by Horner's rule (c from the highest power down)
template <std::size_t N>
__attribute__((always_inline)) inline v4d horner(v4d x, const double (&c)[N]) {
    v4d p = x * c[0] + c[1];
    for (std::size_t k = 2; k < N; ++k) p = p * x + c[k];
    return p;
}

// vexp: x < -708 gives 0 (weights far below their peak), x is at most ~0.
__attribute__((always_inline)) inline v4d vexp(v4d x) {
    const v4d lo = {-708.0, -708.0, -708.0, -708.0}, hi = {708.0, 708.0, 708.0, 708.0};
    v4d xc = x < lo ? lo : x;
    xc = xc > hi ? hi : xc;
    // round(x / ln 2) by the 1.5 * 2^52 shifter: its low mantissa bits hold n
    const double shifter = 6755399441055744.0;
    const v4d sh = {shifter, shifter, shifter, shifter};
    const v4d t = xc * 1.4426950408889634 + sh;
    const v4d nd = t - sh;
    v4l tb, sb;
    std::memcpy(&tb, &t, sizeof tb);
    std::memcpy(&sb, &sh, sizeof sb);
    const v4l n = tb - sb;
    const v4d r = (xc - nd * 0.693145751953125) - nd * 1.42860682030941723212e-6;
    // 1 / k!, k = 12 down to 0
    static constexpr double kExp[] = {1.0 / 479001600.0, 1.0 / 39916800.0, 1.0 / 3628800.0, 1.0 / 362880.0,
                                      1.0 / 40320.0,     1.0 / 5040.0,     1.0 / 720.0,     1.0 / 120.0,
                                      1.0 / 24.0,        1.0 / 6.0,        0.5,             1.0,
                                      1.0};
    const v4d p = horner(r, kExp);
    const v4l bits = (n + 1023) << 52;
    v4d scale;
    std::memcpy(&scale, &bits, sizeof scale);
    const v4d zero = {0, 0, 0, 0};
    return x < lo ? zero : p * scale;
}
// vlog: natural log of positive normal x.
__attribute__((always_inline)) inline v4d vlog(v4d x) {
    v4l b;
    std::memcpy(&b, &x, sizeof b);
    const v4l mantissaMask = {0x000FFFFFFFFFFFFFLL, 0x000FFFFFFFFFFFFFLL, 0x000FFFFFFFFFFFFFLL, 0x000FFFFFFFFFFFFFLL};
    const v4l one = {0x3FF0000000000000LL, 0x3FF0000000000000LL, 0x3FF0000000000000LL, 0x3FF0000000000000LL};
    const v4l two52 = {0x4330000000000000LL, 0x4330000000000000LL, 0x4330000000000000LL, 0x4330000000000000LL};
    const v4l mb = (b & mantissaMask) | one;
    const v4l eb = ((b >> 52) & 0x7FF) | two52;  // 2^52 + biased exponent
    v4d m, ed;
    std::memcpy(&m, &mb, sizeof m);
    std::memcpy(&ed, &eb, sizeof ed);
    v4d ex = ed - (4503599627370496.0 + 1023.0);
    const v4l up = m > 1.4142135623730951;
    m = up ? m * 0.5 : m;
    ex = up ? ex + 1.0 : ex;
    const v4d s = (m - 1.0) / (m + 1.0), s2 = s * s;
    // 1 / (2k + 1), k = 10 down to 0
    static constexpr double kAtanh[] = {1.0 / 21.0, 1.0 / 19.0, 1.0 / 17.0, 1.0 / 15.0, 1.0 / 13.0, 1.0 / 11.0,
                                        1.0 / 9.0,  1.0 / 7.0,  1.0 / 5.0,  1.0 / 3.0,  1.0};
    const v4d q = horner(s2, kAtanh);
    return ex * 0.6931471805599453 + 2.0 * s * q;
}

}  // namespace ibl::detail
