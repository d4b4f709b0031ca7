// Monte Carlo building blocks (ibl/sampling.h): PCG32, scrambled Sobol
// points, local frames, hemisphere and GGX samplers with their densities, and
// the piecewise-constant environment distribution.
#include "ibl/sampling.h"
#include "sobol_keys.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <string>

#include "maps.h"
#include "parallel.h"

namespace ibl {
using detail::kPi;
using detail::kTwoPi;

namespace {

constexpr double kBelowOne = 0x1.fffffffffffffp-1;  // largest double < 1
constexpr double kInf = std::numeric_limits<double>::infinity();

// u clamped into [0, 1) (NaN -> 0), so that a warp never sees 1 or garbage.
inline double clampUnit(double u) { return u >= 0.0 ? std::min(u, kBelowOne) : 0.0; }
inline double clampAlpha(double alpha) { return alpha >= kMinGgxAlpha ? alpha : kMinGgxAlpha; }  // NaN -> min

// ---- keys ------------------------------------------------------------------
// splitmix64 (Steele, Lea, Flood 2014): a strong 64-bit finaliser; used as a
// counter-based generator to derive independent scrambling keys.
inline std::uint64_t splitmix64(std::uint64_t& state) {
    std::uint64_t z = (state += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
}

// Every (seed, stream) pair gets its own splitmix64 state: the stream is
// mixed first, then added to the seed and mixed again, so that neighbouring
// seeds and neighbouring streams land far apart.
inline std::uint64_t keyState(std::uint64_t seed, std::uint32_t stream) {
    std::uint64_t s = stream;
    std::uint64_t streamHash = splitmix64(s);
    std::uint64_t k = seed ^ streamHash;
    return splitmix64(k);
}

// ---- Sobol (0,2)-sequence and hash-based Owen scrambling --------------------
inline std::uint32_t reverseBits(std::uint32_t x) {
    x = ((x >> 1) & 0x55555555u) | ((x & 0x55555555u) << 1);
    x = ((x >> 2) & 0x33333333u) | ((x & 0x33333333u) << 2);
    x = ((x >> 4) & 0x0f0f0f0fu) | ((x & 0x0f0f0f0fu) << 4);
    x = ((x >> 8) & 0x00ff00ffu) | ((x & 0x00ff00ffu) << 8);
    return (x >> 16) | (x << 16);
}

// Second Sobol dimension: direction numbers v_0 = 2^31, v_{k+1} = v_k ^ (v_k >> 1)
// (the Pascal matrix mod 2); the point is the XOR of v_k over the set bits k.
inline std::uint32_t sobolSecond(std::uint32_t index) {
    std::uint32_t v = 1u << 31, x = 0;
    for (; index != 0; index >>= 1, v ^= v >> 1)
        if (index & 1u) x ^= v;
    return x;
}

// Laine-Karras style hash permutation in the improved form of Burley 2020
// (section 3). Each step changes bit k only as a function of bits <= k
// (adding, multiplying by an odd number, xor with a multiple by an even
// number), so on the bit-reversed value it is a nested uniform (Owen)
// scramble: the binary digit k of the point is flipped by a hash of the
// digits before it.
inline std::uint32_t laineKarras(std::uint32_t x, std::uint32_t seed) {
    x ^= x * 0x3d20adeau;
    x += seed;
    x *= (seed >> 16) | 1u;
    x ^= x * 0x05526c56u;
    x ^= x * 0x53a22864u;
    return x;
}
inline std::uint32_t owenScramble(std::uint32_t x, std::uint32_t seed) {
    return reverseBits(laineKarras(reverseBits(x), seed));
}

}  // namespace

detail::SobolKeys detail::sobolKeys(std::uint64_t seed, std::uint32_t stream) {
    std::uint64_t state = keyState(seed, stream);
    const std::uint64_t k0 = splitmix64(state), k1 = splitmix64(state);
    return {static_cast<std::uint32_t>(k0), static_cast<std::uint32_t>(k0 >> 32), static_cast<std::uint32_t>(k1)};
}

namespace {

// Scrambled 2-D Sobol (Burley 2020, section 4): the index is Owen-scrambled
// too, which for the first 2^k indices selects a random aligned block of
// 2^k sequence points in a random order (still a (0,k,2)-net), then each
// dimension is Owen-scrambled with its own key.
void sobolPoints(std::uint64_t seed, std::uint32_t stream, int n, dvec2* out) {
    const detail::SobolKeys keys = detail::sobolKeys(seed, stream);
    for (int k = 0; k < n; ++k) {
        const std::uint32_t index = owenScramble(static_cast<std::uint32_t>(k), keys.index);
        const std::uint32_t a = owenScramble(reverseBits(index), keys.dim0);  // van der Corput
        const std::uint32_t b = owenScramble(sobolSecond(index), keys.dim1);
        out[k] = dvec2(a * 0x1p-32, b * 0x1p-32);
    }
}

void randomPoints(std::uint64_t seed, std::uint32_t stream, int n, dvec2* out) {
    std::uint64_t state = keyState(seed, stream);
    const std::uint64_t s = splitmix64(state), st = splitmix64(state);
    Pcg32 rng(s, st);
    for (int k = 0; k < n; ++k) {
        const double x = rng.next01();
        out[k] = dvec2(x, rng.next01());
    }
}

// ---- disc layouts: the part of a rim texel that holds data ------------------
// Texels of sphere, angular and paraboloid images that straddle the disc rim
// hold data only on their in-disc part. The distribution places its point
// uniformly in (u, v) over that part (not over the whole texel, whose
// outside part has no direction), so the density carries the in-disc
// fraction of the texel's (u, v) area:
//   pdf(w) = P(texel) * W * H / (fraction * jacobian(u, v)).
// In disc coordinates (x, y) (CONVENTIONS: x = 2u - 1, y = 1 - 2v per disc)
// the in-disc part of the rectangle [x0,x1] x [y0,y1] is convex, so each
// abscissa t gives one chord [max(y0, -s), min(y1, s)], s = sqrt(1 - t^2).
// Its area is the integral of the chord length, exact in closed form on the
// pieces between the abscissae where an arc meets y0 or y1, with
//   integral sqrt(1 - t^2) dt = (t sqrt(1 - t^2) + asin t) / 2.
// A point is drawn by inverting that area in x (bisection; the area is
// monotone in x) and placing y uniformly on the chord: measure-preserving,
// no rejection.
using detail::isDiscLayout;

struct DiscRect {
    double x0 = 0, x1 = 0, y0 = 0, y1 = 0;
    bool back = false;  // paraboloid: right half
    bool rim = false;   // reaches outside the unit disc
};

DiscRect discRect(Layout l, int W, int H, int i, int j) {
    DiscRect r;
    const int n = l == Layout::paraboloid ? W / 2 : W;
    r.back = l == Layout::paraboloid && i >= n;
    const int ii = r.back ? i - n : i;
    r.x0 = 2.0 * ii / n - 1.0;
    r.x1 = 2.0 * (ii + 1) / n - 1.0;
    r.y0 = 1.0 - 2.0 * (j + 1) / H;
    r.y1 = 1.0 - 2.0 * j / H;
    const double fx = std::max(std::fabs(r.x0), std::fabs(r.x1)), fy = std::max(std::fabs(r.y0), std::fabs(r.y1));
    r.rim = fx * fx + fy * fy > 1.0;
    return r;
}

inline dvec2 discToUv(Layout l, const DiscRect& r, double x, double y) {
    const double u = l == Layout::paraboloid ? 0.25 * (x + 1.0) + (r.back ? 0.5 : 0.0) : 0.5 * (x + 1.0);
    return {u, 0.5 * (1.0 - y)};
}

inline double arcPrimitive(double t) {
    t = std::clamp(t, -1.0, 1.0);
    return 0.5 * (t * std::sqrt(std::max(0.0, 1.0 - t * t)) + std::asin(t));
}

// Area of {(t, y): a <= t <= b, y0 <= y <= y1, t^2 + y^2 <= 1}.
double discStripArea(double a, double b, double y0, double y1) {
    a = std::max(a, -1.0);
    b = std::min(b, 1.0);
    if (!(b > a)) return 0.0;
    double cuts[6];
    int n = 0;
    cuts[n++] = a;
    for (double y : {y0, y1}) {
        if (!(std::fabs(y) < 1.0)) continue;
        const double c = std::sqrt(1.0 - y * y);
        if (-c > a && -c < b) cuts[n++] = -c;
        if (c > a && c < b) cuts[n++] = c;
    }
    cuts[n++] = b;
    for (int k = 1; k < n; ++k)  // insertion sort of at most 6 values
        for (int m = k; m > 0 && cuts[m - 1] > cuts[m]; --m) std::swap(cuts[m - 1], cuts[m]);
    double sum = 0.0;
    for (int k = 0; k + 1 < n; ++k) {
        const double p = cuts[k], q = cuts[k + 1];
        if (!(q > p)) continue;
        const double m = 0.5 * (p + q), sm = std::sqrt(std::max(0.0, 1.0 - m * m));
        const bool topArc = sm < y1, bottomArc = -sm > y0;
        if ((topArc ? sm : y1) <= (bottomArc ? -sm : y0)) continue;  // chord empty on this piece
        const double arc = arcPrimitive(q) - arcPrimitive(p);
        sum += (topArc ? arc : y1 * (q - p)) - (bottomArc ? -arc : y0 * (q - p));
    }
    return sum;
}

// In-data fraction of the (u, v) area of texel (i, j): 1 except for disc rim texels.
double dataFraction(const LayoutMap& m, int i, int j) {
    if (!isDiscLayout(m.layout())) return 1.0;
    const DiscRect r = discRect(m.layout(), m.width(), m.height(), i, j);
    if (!r.rim) return 1.0;
    return discStripArea(r.x0, r.x1, r.y0, r.y1) / ((r.x1 - r.x0) * (r.y1 - r.y0));
}
// Rim slivers below this fraction are dropped (weight 0): their points could
// not be placed reliably and they hold under 1e-12 of one texel.
constexpr double kMinDataFraction = 1e-12;

// The point of the in-disc part of r for (fu, fv) in [0, 1)^2 (see above).
dvec2 sampleRimTexel(Layout l, const DiscRect& r, double fu, double fv) {
    const double area = discStripArea(r.x0, r.x1, r.y0, r.y1);
    const double target = fu * area;
    auto chord = [&](double t, double& ya, double& yb) {
        const double s = std::sqrt(std::max(0.0, 1.0 - t * t));
        ya = std::max(r.y0, -s);
        yb = std::max(ya, std::min(r.y1, s));
        return yb - ya;
    };
    // Newton on F(x) = area up to x (F' = chord length), kept inside a
    // bisection bracket: converges in a few steps where plain bisection takes ~50
    double lo = std::max(r.x0, -1.0), hi = std::min(r.x1, 1.0), x = 0.5 * (lo + hi), ya, yb;
    for (int it = 0; it < 64; ++it) {
        const double err = discStripArea(r.x0, x, r.y0, r.y1) - target;
        if (std::fabs(err) <= 1e-15 * area || hi - lo <= 1e-16) break;
        (err < 0 ? lo : hi) = x;
        const double slope = chord(x, ya, yb);
        const double next = slope > 0 ? x - err / slope : lo - 1.0;
        x = next > lo && next < hi ? next : 0.5 * (lo + hi);
    }
    chord(x, ya, yb);
    double y = ya + fv * (yb - ya);
    // keep the point inside the disc through the rounding of u and v
    if (const double r2 = x * x + y * y; r2 > 1.0 - 1e-15) {
        const double scale = (1.0 - 1e-15) / std::sqrt(r2);
        x *= scale;
        y *= scale;
    }
    return discToUv(l, r, x, y);
}

// dOmega / (du dv) at a direction of the layout. Latlong and angular take it
// from w (cos(beta) = |w.xz|; sin(theta) = |w.xy|): recomputing it from a
// (u, v) that came back through asin/acos loses up to half the digits near
// the poles and the angular rim, and pdf(w) must reproduce a sample's pdf.
double jacobianAt(const LayoutMap& m, const dvec3& w, const dvec2& uv) {
    switch (m.layout()) {
        case Layout::latlong: return 2.0 * kPi * kPi * std::sqrt(w.x * w.x + w.z * w.z);
        case Layout::angular: {
            const double s = std::sqrt(w.x * w.x + w.y * w.y);
            const double r = std::atan2(s, w.z) / kPi;
            return r > 1e-12 ? 4.0 * kPi * s / r : 4.0 * kPi * kPi;
        }
        case Layout::faces:
        case Layout::vstrip:
        case Layout::hstrip:
        case Layout::hcross:
        case Layout::vcross:
        case Layout::sphere:
        case Layout::octahedral:
        case Layout::paraboloid: break;
    }
    return m.jacobian(uv.x, uv.y);
}

// Density per solid angle of direction w inside texel (i, j) of probability p.
// The Jacobian is floored (it is 0 only at the latlong poles, a set of
// measure zero) so that the density stays finite.
double texelDensity(const LayoutMap& m, double p, int i, int j, const dvec3& w, const dvec2& uv) {
    if (!(p > 0.0)) return 0.0;
    const double frac = dataFraction(m, i, j);
    if (!(frac >= kMinDataFraction)) return 0.0;
    const double jac = std::max(jacobianAt(m, w, uv), 1e-12);
    return p * (static_cast<double>(m.width()) * m.height()) / (frac * jac);
}

// Index k of [0, n) with cdf[k] <= u < cdf[k + 1] (cdf has n + 1 entries,
// cdf[n] = 1 and trailing zero-probability entries set to 1), never one of
// probability 0; rem receives the position of u inside the entry in [0, 1).
int searchCdf(const double* cdf, const double* prob, int n, double u, double& rem) {
    int k = static_cast<int>(std::upper_bound(cdf, cdf + n + 1, u) - cdf) - 1;
    k = std::clamp(k, 0, n - 1);
    if (!(prob[k] > 0.0)) {  // only through rounding: take the nearest entry with probability
        int best = -1;
        for (int d = 1; d < n && best < 0; ++d) {
            if (k + d < n && prob[k + d] > 0.0) best = k + d;
            else if (k - d >= 0 && prob[k - d] > 0.0) best = k - d;
        }
        k = best < 0 ? k : best;
        rem = 0.5;
        return k;
    }
    const double width = cdf[k + 1] - cdf[k];
    rem = width > 0.0 ? std::clamp((u - cdf[k]) / width, 0.0, kBelowOne) : 0.5;
    return k;
}

// Normalises n weights (in place into prob) into prob and cdf (n + 1 entries).
void normaliseRow(const double* weight, double sum, int n, double* prob, double* cdf) {
    if (!(sum > 0.0)) {
        for (int i = 0; i < n; ++i) {
            prob[i] = 0.0;
            cdf[i] = static_cast<double>(i) / n;
        }
        cdf[n] = 1.0;
        return;
    }
    double acc = 0.0;
    int last = 0;
    for (int i = 0; i < n; ++i) {
        const double wi = weight[i];  // read before writing: weight may alias cdf
        cdf[i] = acc / sum;
        prob[i] = wi / sum;
        acc += wi;
        if (wi > 0.0) last = i;
    }
    for (int i = last + 1; i <= n; ++i) cdf[i] = 1.0;
}

inline double luminanceAbs(const float* p) {
    const double r = std::fabs(p[0]), g = std::fabs(p[1]), b = std::fabs(p[2]);
    if (!std::isfinite(r) || !std::isfinite(g) || !std::isfinite(b)) return 0.0;
    const double a[3] = {r, g, b};
    return detail::luminance(a);
}

}  // namespace

// ------------------------------------------------------------------ points
Pcg32::Pcg32(std::uint64_t seed, std::uint64_t stream) {
    state_ = 0;
    inc_ = (stream << 1u) | 1u;
    nextU32();
    state_ += seed;
    nextU32();
}

std::uint32_t Pcg32::nextU32() {
    const std::uint64_t old = state_;
    state_ = old * 6364136223846793005ULL + inc_;
    const auto xorshifted = static_cast<std::uint32_t>(((old >> 18u) ^ old) >> 27u);
    const auto rot = static_cast<int>(old >> 59u);
    return std::rotr(xorshifted, rot);
}

double Pcg32::next01() {
    const std::uint64_t hi = nextU32() >> 5, lo = nextU32() >> 6;  // 27 + 26 bits
    return static_cast<double>((hi << 26) | lo) * 0x1p-53;
}

std::optional<SamplerKind> parseSamplerKind(std::string_view name) { return parseEnum(kSamplerKindNames, name); }
const char* samplerKindName(SamplerKind kind) { return enumName(kSamplerKindNames, kind); }

void generatePoints2D(SamplerKind kind, std::uint64_t seed, std::uint32_t stream, int n, dvec2* out) {
    if (n <= 0) return;
    if (kind == SamplerKind::sobol)
        sobolPoints(seed, stream, n, out);
    else
        randomPoints(seed, stream, n, out);
}

std::vector<dvec2> generatePoints2D(SamplerKind kind, std::uint64_t seed, std::uint32_t stream, int n) {
    std::vector<dvec2> pts(static_cast<std::size_t>(std::max(0, n)));
    generatePoints2D(kind, seed, stream, n, pts.data());
    return pts;
}

// ------------------------------------------------------------------ frames
// Duff et al. 2017, "Building an Orthonormal Basis, Revisited": with
// s = sign(n.z) and a = -1 / (s + n.z), b = n.x n.y a,
//   t = (1 + s n.x^2 a, s b, -s n.x),  b = (b, s + n.y^2 a, -n.y);
// no branch on n.z and no loss of orthogonality near n.z = -1.
Frame Frame::fromNormal(const dvec3& n) {
    const double s = std::copysign(1.0, n.z);
    const double a = -1.0 / (s + n.z);
    const double b = n.x * n.y * a;
    Frame f;
    f.n = n;
    f.t = dvec3(1.0 + s * n.x * n.x * a, s * b, -s * n.x);
    f.b = dvec3(b, s + n.y * n.y * a, -n.y);
    return f;
}

// ------------------------------------------------------------------ hemisphere
// Uniform: z = 1 - u.x is uniform in (0, 1] (Archimedes), so 1 - z^2 =
// u.x (2 - u.x) without cancellation; phi = 2 pi u.y.
dvec3 sampleUniformHemisphere(const dvec2& u) {
    const double ux = clampUnit(u.x), phi = kTwoPi * clampUnit(u.y);
    const double z = 1.0 - ux, r = std::sqrt(ux * (2.0 - ux));
    return {r * std::cos(phi), r * std::sin(phi), z};
}
double uniformHemispherePdf(const dvec3& local) { return local.z > 0.0 ? 1.0 / kTwoPi : 0.0; }

// Cosine (Malley): a uniform point of the unit disc lifted to the
// hemisphere has density z / pi. The disc point comes from Shirley-Chiu's
// concentric map of [-1, 1]^2 (area-preserving, low distortion).
dvec3 sampleCosineHemisphere(const dvec2& u) {
    const double a = 2.0 * clampUnit(u.x) - 1.0, b = 2.0 * clampUnit(u.y) - 1.0;
    if (a == 0.0 && b == 0.0) return {0.0, 0.0, 1.0};
    double r, phi;
    if (std::fabs(a) > std::fabs(b)) {
        r = a;
        phi = (kPi / 4.0) * (b / a);
    } else {
        r = b;
        phi = kPi / 2.0 - (kPi / 4.0) * (a / b);
    }
    const double x = r * std::cos(phi), y = r * std::sin(phi);
    return {x, y, std::sqrt(std::max(0.0, 1.0 - x * x - y * y))};
}
double cosineHemispherePdf(const dvec3& local) { return std::max(0.0, local.z) / kPi; }

// Phong lobe: the marginal of z = cos(theta) under (e+1)/(2pi) z^e dw is
// (e+1) z^e dz, with CDF z^(e+1); so z = q^(1/(e+1)) for q = 1 - u.x uniform
// in (0, 1]. With L = log1p(-u.x): z = exp(L/(e+1)) and
// sin^2 = 1 - z^2 = -expm1(2L/(e+1)), both exact to rounding for any e (the
// naive 1 - z^2 cancels completely once e ~ 1e16 u.x).
dvec3 samplePhongLobe(const dvec2& u, double exponent) {
    const double e = exponent > 0.0 ? exponent : 0.0;
    const double logQ = std::log1p(-clampUnit(u.x));
    const double z = std::exp(logQ / (e + 1.0));
    const double sinT = std::sqrt(std::max(0.0, -std::expm1(2.0 * logQ / (e + 1.0))));
    const double phi = kTwoPi * clampUnit(u.y);
    return {sinT * std::cos(phi), sinT * std::sin(phi), z};
}
double phongLobePdf(const dvec3& local, double exponent) {
    if (!(local.z > 0.0)) return 0.0;
    const double e = exponent > 0.0 ? exponent : 0.0;
    return (e + 1.0) / kTwoPi * std::pow(std::min(local.z, 1.0), e);
}

// ------------------------------------------------------------------ GGX
// For unit h, (h.z)^2 (alpha^2 - 1) + 1 = h.x^2 + h.y^2 + alpha^2 h.z^2 =: d,
// which has no cancellation when alpha -> 0 and h -> n. For any h, d scales
// with |h|^2, so D of the direction h / |h| is alpha^2 (|h|^2 / d)^2 / pi.
double ggxD(const dvec3& h, double alpha) {
    if (!(h.z > 0.0)) return 0.0;
    alpha = clampAlpha(alpha);
    const double a2 = alpha * alpha;
    const double xy2 = h.x * h.x + h.y * h.y;
    const double d = xy2 + a2 * h.z * h.z;
    if (!(d > 0.0)) return 0.0;
    const double q = (xy2 + h.z * h.z) / d;
    return a2 * q * q / kPi;
}

// Lambda = (-1 + sqrt(1 + a)) / 2 with a = alpha^2 tan^2 = alpha^2 (x^2 + y^2) / z^2,
// evaluated as a / (2 (1 + sqrt(1 + a))) (no cancellation for small a).
// Symmetric in the sign of z; infinite on the horizon.
double ggxLambda(const dvec3& w, double alpha) {
    alpha = clampAlpha(alpha);
    const double xy2 = w.x * w.x + w.y * w.y, z2 = w.z * w.z;
    if (xy2 == 0.0) return 0.0;
    if (z2 == 0.0) return kInf;
    const double a = alpha * alpha * xy2 / z2;
    if (!std::isfinite(a)) return kInf;
    return a / (2.0 * (1.0 + std::sqrt(1.0 + a)));
}

double ggxG1(const dvec3& w, double alpha) {
    if (!(w.z > 0.0)) return 0.0;
    return 1.0 / (1.0 + ggxLambda(w, alpha));
}

double ggxG2(const dvec3& v, const dvec3& l, double alpha) {
    if (!(v.z > 0.0) || !(l.z > 0.0)) return 0.0;
    return 1.0 / (1.0 + ggxLambda(v, alpha) + ggxLambda(l, alpha));
}

// NDF sampling: the marginal of theta under D(h) cos(theta) dh has CDF
// tan^2 / (alpha^2 + tan^2), so tan^2(theta) = alpha^2 u / (1 - u);
// cos = 1 / sqrt(1 + tan^2), sin = tan cos (no 1 - cos^2).
dvec3 sampleGgxNdf(const dvec2& u, double alpha) {
    alpha = clampAlpha(alpha);
    const double ux = clampUnit(u.x);
    const double tan2 = alpha * alpha * ux / (1.0 - ux);
    const double cosT = 1.0 / std::sqrt(1.0 + tan2);
    const double sinT = std::sqrt(tan2) * cosT;
    const double phi = kTwoPi * clampUnit(u.y);
    return {sinT * std::cos(phi), sinT * std::sin(phi), cosT};
}
double ggxNdfPdfHalf(const dvec3& h, double alpha) {
    const double len = glm::length(h);
    return len > 0.0 ? ggxD(h, alpha) * h.z / len : 0.0;
}

// VNDF sampling (Heitz 2018, in the spherical-cap form of Dupuy & Benyoub
// 2023, "Sound and Fast Sampling of the GGX Distribution of Visible
// Normals"): stretch v to the alpha = 1 configuration, vs = normalize(alpha
// v.x, alpha v.y, v.z); there the visible normals are c + vs with c uniform
// on the spherical cap z >= -vs.z of the unit sphere; unstretch
// h = normalize(alpha h.x, alpha h.y, h.z). For the cap, z = 1 - k with
// k = u.y (1 + vs.z) and 1 - z^2 = k (2 - k). The density of h is
// G1(v) max(0, v.h) D(h) / v.z.
dvec3 sampleGgxVndf(const dvec3& v, const dvec2& u, double alpha) {
    alpha = clampAlpha(alpha);
    const double vz = std::max(v.z, 0.0);  // below the horizon: sampled as grazing (its pdf is 0)
    const dvec3 vs = detail::normalizeSafe(dvec3(alpha * v.x, alpha * v.y, vz));
    const double phi = kTwoPi * clampUnit(u.x);
    const double k = clampUnit(u.y) * (1.0 + vs.z);
    const double sinT = std::sqrt(std::max(0.0, k * (2.0 - k)));
    const dvec3 hs = dvec3(sinT * std::cos(phi), sinT * std::sin(phi), 1.0 - k) + vs;
    return detail::normalizeSafe(dvec3(alpha * hs.x, alpha * hs.y, std::max(hs.z, 0.0)));
}
double ggxVndfPdfHalf(const dvec3& v, const dvec3& h, double alpha) {
    if (!(v.z > 0.0) || !(h.z > 0.0)) return 0.0;
    const double vh = glm::dot(v, h) / glm::length(h);
    if (!(vh > 0.0)) return 0.0;
    return ggxG1(v, alpha) * vh * ggxD(h, alpha) / v.z;
}

// Reflected densities: l = 2 (v.h) h - v has dl/dh = 4 |v.h|, and
// h = normalize(v + l) (v.h >= 0 for every l). For VNDF the v.h factors
// cancel: p(l) = G1(v) D(h) / (4 v.z).
double ggxNdfPdf(const dvec3& v, const dvec3& l, double alpha) {
    if (!(l.z > 0.0)) return 0.0;
    const dvec3 s = v + l;
    const double len = glm::length(s);
    if (!(len > 0.0)) return 0.0;
    const dvec3 h = s / len;
    const double vh = glm::dot(v, h);
    if (!(vh > 0.0)) return 0.0;
    return ggxD(h, alpha) * h.z / (4.0 * vh);
}
double ggxVndfPdf(const dvec3& v, const dvec3& l, double alpha) {
    if (!(l.z > 0.0) || !(v.z > 0.0)) return 0.0;
    const dvec3 s = v + l;
    const double len = glm::length(s);
    if (!(len > 0.0)) return 0.0;
    const dvec3 h = s / len;
    if (!(glm::dot(v, h) > 0.0)) return 0.0;
    return ggxG1(v, alpha) * ggxD(h, alpha) / (4.0 * v.z);
}

// ------------------------------------------------------------------ environment
// Build: one parallel pass over rows computes the texel weights
// Y(|rgb|) * Omega (into colProb_) and the fallback weights, the in-data
// (u, v) area fraction of each texel (into colCdf_), each row summed in
// double in column order; a second pass normalises every row from the chosen
// weights into its conditional probabilities and CDF. The marginal over rows
// is then one serial prefix sum. Every sum runs in a fixed order, so the
// result does not depend on the thread count.
Result<EnvDistribution> EnvDistribution::build(const Image& img, Layout layout, const ExecOptions& exec) {
    const std::string what = "environment distribution: ";
    if (img.empty())
        return makeError(what + "empty image (" + std::to_string(img.width) + "x" + std::to_string(img.height) + ")");
    if (img.channels < 3)
        return makeError(what + "image has " + std::to_string(img.channels) + " channel(s), needs RGB");
    if (img.pixels.size() < img.pixelCount() * static_cast<std::size_t>(img.channels))
        return makeError(what + "pixel buffer holds " + std::to_string(img.pixels.size()) + " values, " +
                         std::to_string(img.width) + "x" + std::to_string(img.height) + "x" +
                         std::to_string(img.channels) + " needs " +
                         std::to_string(img.pixelCount() * img.channels));
    if (Status s = checkLayoutSize(layout, img.width, img.height); !s) return makeError(what + s.error().message);

    const int W = img.width, H = img.height;
    const std::size_t stride = static_cast<std::size_t>(W) + 1;
    EnvDistribution d(layout, W, H);
    d.colProb_.assign(static_cast<std::size_t>(W) * H, 0.0);
    d.colCdf_.assign(stride * H, 0.0);
    d.rowProb_.assign(H, 0.0);
    d.rowCdf_.assign(static_cast<std::size_t>(H) + 1, 0.0);
    std::vector<double> rowWeight(H, 0.0), rowArea(H, 0.0);
    const LayoutMap& map = d.map_;
    const bool disc = isDiscLayout(layout);

    detail::parallelRows(H, disc ? 8.0 * W : 2.0 * W, exec, [&](int b, int e) {
        for (int j = b; j < e; ++j) {
            double* weight = d.colProb_.data() + static_cast<std::size_t>(j) * W;
            double* area = d.colCdf_.data() + stride * j;
            double sumW = 0.0, sumA = 0.0;
            for (int i = 0; i < W; ++i) {
                const double omega = map.texelSolidAngle(i, j);
                double frac = omega > 0.0 ? dataFraction(map, i, j) : 0.0;
                if (!(frac >= kMinDataFraction)) frac = 0.0;
                weight[i] = frac > 0.0 ? luminanceAbs(img.at(i, j)) * omega : 0.0;
                area[i] = frac;
                sumW += weight[i];
                sumA += frac;
            }
            rowWeight[j] = sumW;
            rowArea[j] = sumA;
        }
    });

    double total = 0.0;
    for (double w : rowWeight) total += w;
    d.total_ = total;
    const bool fallback = !(total > 0.0) || !std::isfinite(total);
    if (fallback) {
        d.total_ = 0.0;
        total = 0.0;
        for (double a : rowArea) total += a;
    }
    const std::vector<double>& rowSum = fallback ? rowArea : rowWeight;

    ExecOptions quiet;
    quiet.threads = exec.threads;
    detail::parallelRows(H, W, quiet, [&](int b, int e) {
        for (int j = b; j < e; ++j) {
            double* prob = d.colProb_.data() + static_cast<std::size_t>(j) * W;
            double* cdf = d.colCdf_.data() + stride * j;
            normaliseRow(fallback ? cdf : prob, rowSum[j], W, prob, cdf);
        }
    });
    normaliseRow(rowSum.data(), total, H, d.rowProb_.data(), d.rowCdf_.data());
    return d;
}

EnvDistribution::Sample EnvDistribution::sample(const dvec2& u) const {
    const std::size_t stride = static_cast<std::size_t>(width_) + 1;
    double fv = 0.5, fu = 0.5;
    const int j = searchCdf(rowCdf_.data(), rowProb_.data(), height_, clampUnit(u.x), fv);
    const std::size_t row = static_cast<std::size_t>(j);
    const int i = searchCdf(colCdf_.data() + stride * row, colProb_.data() + row * width_, width_, clampUnit(u.y), fu);
    return sampleInTexel(i, j, {fu, fv}, texelProbability(i, j));
}

EnvDistribution::Sample EnvDistribution::sampleInTexel(int i, int j, const dvec2& f, double p) const {
    Sample s;
    s.i = i;
    s.j = j;
    dvec2 uv((i + f.x) / width_, (j + f.y) / height_);
    if (isDiscLayout(map_.layout())) {
        const DiscRect r = discRect(map_.layout(), width_, height_, i, j);
        if (r.rim) uv = sampleRimTexel(map_.layout(), r, f.x, f.y);
    }
    if (!map_.toDirection(uv.x, uv.y, s.w)) {
        s.pdf = 0.0;  // not reached for texels with data; a zero-weight sample if it were
        return s;
    }
    s.pdf = texelDensity(map_, p, i, j, s.w, uv);
    return s;
}

std::optional<EnvDistribution::Located> EnvDistribution::locate(const dvec3& wIn) const {
    if (!std::isfinite(wIn.x) || !std::isfinite(wIn.y) || !std::isfinite(wIn.z)) return std::nullopt;
    Located at;
    at.w = detail::normalizeSafe(wIn);
    at.uv = map_.toUv(at.w);
    at.i = std::clamp(static_cast<int>(std::floor(at.uv.x * width_)), 0, width_ - 1);
    at.j = std::clamp(static_cast<int>(std::floor(at.uv.y * height_)), 0, height_ - 1);
    return at;
}

double EnvDistribution::densityAt(const Located& at, double p) const {
    return texelDensity(map_, p, at.i, at.j, at.w, at.uv);
}

double EnvDistribution::pdf(const dvec3& wIn) const {
    const std::optional<Located> at = locate(wIn);
    return at ? densityAt(*at, texelProbability(at->i, at->j)) : 0.0;
}

double EnvDistribution::texelProbability(int i, int j) const {
    if (i < 0 || j < 0 || i >= width_ || j >= height_) return 0.0;
    return rowProb_[j] * colProb_[static_cast<std::size_t>(j) * width_ + i];
}

}  // namespace ibl
