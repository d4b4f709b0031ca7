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
#include "ibl/sh_engines.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>
#include <numbers>

#include <nlohmann/json.hpp>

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

// ---------------------------------------------------------------- evaluation

namespace {
constexpr double kPi = std::numbers::pi;
void checkSize(const ShRgb& c, int order) {
    assert(order >= 0 && order <= kShMaxOrder && c.size() >= static_cast<size_t>(shCount(order)));
    (void)c;
    (void)order;
}
}  // namespace

Rgb shEvaluateRadiance(const ShRgb& c, int order, const dvec3& w) {
    checkSize(c, order);
    double y[shCount(kShMaxOrder)];
    shEvaluate(order, w, y);
    Rgb r{0, 0, 0};
    for (int k = 0; k < shCount(order); ++k)
        for (int ch = 0; ch < 3; ++ch) r[ch] += c[k][ch] * y[k];
    return r;
}

double shZonalBandScale(int l, double kl) { return std::sqrt(4.0 * kPi / (2.0 * l + 1.0)) * kl; }

ShRgb shConvolveZonal(const ShRgb& c, int order, const std::vector<double>& zonal) {
    checkSize(c, order);
    assert(zonal.size() >= static_cast<size_t>(order + 1));
    ShRgb r(c.begin(), c.begin() + shCount(order));
    for (int l = 0; l <= order; ++l) {
        const double s = shZonalBandScale(l, zonal[l]);
        for (int m = -l; m <= l; ++m)
            for (double& v : r[shIndex(l, m)]) v *= s;
    }
    return r;
}

std::vector<double> shLambertZonal(int order) {
    std::vector<double> k(order + 1);
    for (int l = 0; l <= order; ++l) k[l] = shLambertA(l) / shZonalBandScale(l, 1.0);
    return k;
}

ShRgb shIrradiance(const ShRgb& radiance, int order) {
    return shConvolveZonal(radiance, order, shLambertZonal(order));
}

Rgb shEvaluateIrradiance(const ShRgb& radiance, int order, const dvec3& n) {
    return shEvaluateRadiance(shIrradiance(radiance, order), order, n);
}

// ---------------------------------------------------------------- zonal kernels
//
// Funk-Hecke: for K(m.w), (K*Y_lm)(m) = Lambda_l Y_lm(m) with
//   Lambda_l = 2 pi integral_{-1}^{1} K(t) P_l(t) dt = sqrt(4pi/(2l+1)) k_l,
// since k_l = integral K(w.z) Y_l0(w) dw = 2 pi sqrt((2l+1)/(4pi)) int K P_l.
// So each helper computes Lambda_l and returns k_l = Lambda_l / sqrt(4pi/(2l+1)).
//
// Phong, K(t) = (e+1)/(2pi) max(0, t)^e:  Lambda_l = (e+1) I_l(e) with
//   I_l(e) = integral_0^1 t^e P_l(t) dt
//          = sqrt(pi) 2^(-e-1) Gamma(e+1) / (Gamma(1 + e/2 - l/2) Gamma(e/2 + l/2 + 3/2))
// (Gradshteyn & Ryzhik 7.126.2, Re e > -1). The ratio of consecutive even
// or odd l is exact and free of Gamma functions:
//   I_l / I_{l-2} = Gamma(2 + e/2 - l/2) / Gamma(1 + e/2 - l/2)
//                 * Gamma(e/2 + l/2 + 1/2) / Gamma(e/2 + l/2 + 3/2)
//                 = (e - l + 2) / (e + l + 1),
// with I_0 = 1/(e+1), I_1 = 1/(e+2). (At e = 1: I_2 = 1/8, I_3 = 0,
// I_4 = -1/48, i.e. 2 pi I_l = A_l, the Lambert coefficients.) For integer
// e the factor (e - l + 2) vanishes at l = e + 2 and every higher band of
// that parity is exactly 0 (t^e is a polynomial of degree e).
//
// vMF, K(t) = k / (2pi (1 - exp(-2k))) exp(k (t - 1)): with
// integral_{-1}^{1} exp(k t) P_l(t) dt = 2 i_l(k) (modified spherical Bessel
// function of the first kind, DLMF 10.54.2),
//   Lambda_l = k exp(-k) 2 i_l(k) / (1 - exp(-2k)) = k i_l(k) / sinh(k),
// Lambda_0 = 1 (i_0 = sinh(k)/k). Ratios rho_l = i_l / i_{l-1} follow from
// the recurrence i_{l-1} - i_{l+1} = (2l+1)/k i_l (DLMF 10.51.4):
//   rho_l = 1 / ((2l+1)/k + rho_{l+1}),
// a continued fraction evaluated downwards from rho ~ 0 at l_start (stable,
// unlike the upward recurrence, and free of the overflow of sinh); then
// Lambda_l = rho_1 ... rho_l. The tail error is damped by the product of
// rho^2 over the levels passed, ~exp(-(l_start^2 - l^2)/k) for l << k, so
// l_start = order + 40 + sqrt(60 k) leaves it below 1e-25.

std::vector<double> shPhongZonal(double e, int order) {
    assert(e >= 0.0);
    std::vector<double> lambda(order + 1, 0.0);
    for (int l = 0; l <= order; ++l) {
        if (l == 0)
            lambda[l] = 1.0;                  // (e+1) I_0
        else if (l == 1)
            lambda[l] = (e + 1.0) / (e + 2.0);  // (e+1) I_1
        else
            lambda[l] = lambda[l - 2] * (e - l + 2.0) / (e + l + 1.0);
    }
    for (int l = 0; l <= order; ++l) lambda[l] /= shZonalBandScale(l, 1.0);
    return lambda;
}

std::vector<double> shVmfZonal(double k, int order) {
    assert(k >= 0.0);
    std::vector<double> lambda(order + 1, 0.0);
    lambda[0] = 1.0;
    if (k > 0.0 && order > 0) {
        const int start = order + 40 + static_cast<int>(std::ceil(std::sqrt(60.0 * k)));
        std::vector<double> rho(order + 2, 0.0);
        double r = 0.0;
        for (int l = start; l >= 1; --l) {
            r = 1.0 / ((2.0 * l + 1.0) / k + r);
            if (l <= order) rho[l] = r;
        }
        for (int l = 1; l <= order; ++l) lambda[l] = lambda[l - 1] * rho[l];
    }
    for (int l = 0; l <= order; ++l) lambda[l] /= shZonalBandScale(l, 1.0);
    return lambda;
}

// ---------------------------------------------------------------- windows
//
// Ringing: truncating at band L convolves L with the kernel sum_l<=L
// (2l+1)/(4pi) P_l, whose negative side lobes make a bright small source
// produce negative radiance and irradiance away from it. A window h_l that
// decays to 0 at l = w smooths the truncation (Sloan, "Stupid Spherical
// Harmonics (SH) Tricks", GDC 2008, section on windowing / deringing);
// hanning and lanczos are the classic choices there:
//   hanning  h_l = (1 + cos(pi l / w)) / 2,  lanczos  h_l = sin(pi l / w) / (pi l / w),
// both h_0 = 1 and 0 for l >= w. w is the window's width in bands.

std::optional<ShWindowKind> parseShWindowKind(std::string_view name) { return parseEnum(kShWindowKindNames, name); }
const char* shWindowName(ShWindowKind kind) { return enumName(kShWindowKindNames, kind); }

double shWindowFactor(const ShWindow& window, int order, int l) {
    const double w = window.width > 0.0 ? window.width : order + 1.0;
    if (window.kind == ShWindowKind::none || window.kind == ShWindowKind::automatic || l == 0) return 1.0;
    if (l >= w) return 0.0;
    const double x = kPi * l / w;
    return window.kind == ShWindowKind::hanning ? 0.5 * (1.0 + std::cos(x)) : std::sin(x) / x;
}

ShRgb shApplyWindow(const ShRgb& c, int order, const ShWindow& window) {
    std::vector<double> h(order + 1);
    for (int l = 0; l <= order; ++l) h[l] = shWindowFactor(window, order, l) / shZonalBandScale(l, 1.0);
    return shConvolveZonal(c, order, h);
}

// ---------------------------------------------------------------- minimum irradiance

namespace {

// Per-band irradiance at a dense direction set: B[d][l][c] = A_l sum_m
// L_lm Y_lm(n_d), so any window costs N (L+1) 3 multiply-adds to apply.
class IrradianceField {
public:
    IrradianceField(const ShRgb& c, int order) : c_(c), order_(order) {
        const int n = std::max(4096, 64 * (order + 1) * (order + 1));
        dirs_.resize(n);
        table_.assign(static_cast<size_t>(n) * (order + 1) * 3, 0.0);
        const double golden = kPi * (3.0 - std::sqrt(5.0));
        std::vector<double> y(shCount(order));
        for (int d = 0; d < n; ++d) {
            double z = 1.0 - (2.0 * d + 1.0) / n, s = std::sqrt(std::max(0.0, 1.0 - z * z)), phi = golden * d;
            dirs_[d] = {s * std::cos(phi), s * std::sin(phi), z};
            bands(dirs_[d], y, &table_[static_cast<size_t>(d) * (order + 1) * 3]);
        }
        spacing_ = std::sqrt(4.0 * kPi / n);
    }

    ShMinimum minimum(const std::vector<double>& h) const {
        const int nb = order_ + 1, n = static_cast<int>(dirs_.size());
        ShMinimum m{std::numeric_limits<double>::infinity(), dirs_[0], 0};
        std::vector<std::pair<double, int>> e(n);
        std::vector<double> y(shCount(order_));
        for (int ch = 0; ch < 3; ++ch) {
            for (int d = 0; d < n; ++d) {
                const double* t = &table_[static_cast<size_t>(d) * nb * 3];
                double v = 0.0;
                for (int l = 0; l < nb; ++l) v += h[l] * t[3 * l + ch];
                e[d] = {v, d};
            }
            for (int d : seeds(e)) {
                dvec3 w = dirs_[d];
                double v = refine(h, ch, w, e[d].first, y);
                if (v < m.value) m = {v, w, ch};
            }
        }
        return m;
    }

private:
    void bands(const dvec3& w, std::vector<double>& y, double* out) const {
        shEvaluate(order_, w, y.data());
        for (int l = 0; l <= order_; ++l) {
            const double a = shLambertA(l);
            for (int m = -l; m <= l; ++m)
                for (int ch = 0; ch < 3; ++ch) out[3 * l + ch] += a * c_[shIndex(l, m)][ch] * y[shIndex(l, m)];
        }
    }

    double eval(const std::vector<double>& h, int ch, const dvec3& w, std::vector<double>& y) const {
        shEvaluate(order_, w, y.data());
        double e = 0.0;
        for (int l = 0; l <= order_; ++l) {
            double b = 0.0;
            for (int m = -l; m <= l; ++m) b += c_[shIndex(l, m)][ch] * y[shIndex(l, m)];
            e += h[l] * shLambertA(l) * b;
        }
        return e;
    }

    // Start points of the local search: among the 64 lowest points, up to
    // four that are more than three spacings apart (separate basins, e.g.
    // two dips along the ring-shaped minimum around a sun).
    std::vector<int> seeds(std::vector<std::pair<double, int>> e) const {
        const size_t k = std::min<size_t>(64, e.size());
        std::partial_sort(e.begin(), e.begin() + k, e.end());
        std::vector<int> out;
        const double minCos = std::cos(3.0 * spacing_);
        for (size_t i = 0; i < k && out.size() < 4; ++i) {
            bool apart = true;
            for (int s : out) apart = apart && glm::dot(dirs_[s], dirs_[e[i].second]) < minCos;
            if (apart) out.push_back(e[i].second);
        }
        return out;
    }

    // Compass search on the sphere: try the four tangent moves of the current
    // step; on improvement move and double the step (up to the set spacing:
    // fast along flat valleys, e.g. the ring-shaped minimum around a sun),
    // else halve it, down to 1e-8 rad.
    double refine(const std::vector<double>& h, int ch, dvec3& w, double e, std::vector<double>& y) const {
        double step = spacing_;
        for (int it = 0; it < 2000 && step > 1e-8; ++it) {
            dvec3 t1 = glm::normalize(glm::cross(w, std::fabs(w.x) < 0.9 ? dvec3(1, 0, 0) : dvec3(0, 1, 0)));
            dvec3 t2 = glm::cross(w, t1);
            bool moved = false;
            for (const dvec3& t : {t1, -t1, t2, -t2}) {
                dvec3 cand = glm::normalize(w + step * t);
                double v = eval(h, ch, cand, y);
                if (v < e) {
                    e = v;
                    w = cand;
                    moved = true;
                    step = std::min(2.0 * step, spacing_);
                    break;
                }
            }
            if (!moved) step *= 0.5;
        }
        return e;
    }

    const ShRgb& c_;
    int order_;
    std::vector<dvec3> dirs_;
    std::vector<double> table_;
    double spacing_ = 0.0;
};

std::vector<double> windowFactors(const ShWindow& w, int order) {
    std::vector<double> h(order + 1);
    for (int l = 0; l <= order; ++l) h[l] = shWindowFactor(w, order, l);
    return h;
}

// L2 change of the irradiance over the sphere caused by the window.
double irradianceChange(const ShRgb& c, int order, const std::vector<double>& h) {
    double sum = 0.0;
    for (int l = 0; l <= order; ++l) {
        double band = 0.0;
        for (int m = -l; m <= l; ++m)
            for (double v : c[shIndex(l, m)]) band += v * v;
        double a = (1.0 - h[l]) * shLambertA(l);
        sum += a * a * band;
    }
    return sum;
}

struct FamilyResult {
    ShWindow window;
    ShMinimum min;
    bool ok = false;
};

// Largest width (smallest s = 1/w) of one family with a minimum >= tol:
// bisection on s in (0, 1]; s = 1 (w = 1) keeps band 0 only.
FamilyResult searchFamily(const IrradianceField& field, ShWindowKind kind, int order, double tol) {
    auto at = [&](double s) {
        ShWindow w{kind, 1.0 / s};
        return std::make_pair(w, field.minimum(windowFactors(w, order)));
    };
    auto [wHi, mHi] = at(1.0);
    if (mHi.value < tol) return {wHi, mHi, false};
    double lo = 0.0, hi = 1.0;
    for (int it = 0; it < 40; ++it) {
        double mid = 0.5 * (lo + hi);
        auto [w, m] = at(mid);
        if (m.value >= tol) {
            hi = mid;
            wHi = w;
            mHi = m;
        } else {
            lo = mid;
        }
    }
    return {wHi, mHi, true};
}

}  // namespace

ShMinimum shMinIrradiance(const ShRgb& c, int order) {
    checkSize(c, order);
    return IrradianceField(c, order).minimum(std::vector<double>(order + 1, 1.0));
}

ShWindowChoice shChooseWindow(const ShRgb& c, int order) {
    checkSize(c, order);
    IrradianceField field(c, order);
    ShWindowChoice r;
    r.minIrradianceBefore = field.minimum(std::vector<double>(order + 1, 1.0)).value;
    // A relative margin for rounding: the refined minimum is accurate to ~1e-14.
    double scale = 0.0;
    for (double v : c[0]) scale = std::max(scale, std::fabs(v) * kPi * 0.5 / std::sqrt(kPi));
    const double tol = 1e-9 * scale;
    r.window = {ShWindowKind::none, 0.0};
    r.minIrradianceAfter = r.minIrradianceBefore;
    if (r.minIrradianceBefore >= tol) return r;
    FamilyResult best;
    double bestChange = std::numeric_limits<double>::infinity();
    for (ShWindowKind kind : {ShWindowKind::hanning, ShWindowKind::lanczos}) {
        FamilyResult f = searchFamily(field, kind, order, tol);
        double change = irradianceChange(c, order, windowFactors(f.window, order));
        bool better = f.ok != best.ok ? f.ok : change < bestChange;
        if (better || bestChange == std::numeric_limits<double>::infinity()) {
            best = f;
            bestChange = change;
        }
    }
    r.window = best.window;
    r.minIrradianceAfter = best.min.value;
    r.nonNegative = best.ok;
    return r;
}

ShWindowChoice shResolveWindow(const ShRgb& c, int order, const ShWindow& requested) {
    if (requested.kind == ShWindowKind::automatic) return shChooseWindow(c, order);
    ShWindowChoice r;
    r.window = requested;
    if (r.window.kind != ShWindowKind::none && r.window.width <= 0.0) r.window.width = order + 1.0;
    r.minIrradianceBefore = shMinIrradiance(c, order).value;
    r.minIrradianceAfter = shMinIrradiance(shApplyWindow(c, order, r.window), order).value;
    r.nonNegative = r.minIrradianceAfter >= 0.0;
    return r;
}

// ---------------------------------------------------------------- JSON

namespace {
using nlohmann::ordered_json;

ordered_json rgbArray(const Rgb* c, int count) {
    ordered_json a = ordered_json::array();
    for (int k = 0; k < count; ++k) a.push_back({c[k][0], c[k][1], c[k][2]});
    return a;
}
}  // namespace

std::string shToJson(const ShRgb& c, int order, int indent) {
    checkSize(c, order);
    ordered_json j;
    j["order"] = order;
    j["basis"] = kShBasisTag;
    j["coefficients"] = rgbArray(c.data(), shCount(order));
    return j.dump(indent);
}

Result<ShJson> shFromJson(std::string_view text) {
    ordered_json j = ordered_json::parse(text.begin(), text.end(), nullptr, false);
    if (j.is_discarded() || !j.is_object()) return makeError("SH JSON: not a JSON object");
    if (!j.contains("basis") || j["basis"] != kShBasisTag)
        return makeError(std::string("SH JSON: basis is not \"") + kShBasisTag + "\"");
    if (!j.contains("order") || !j["order"].is_number_integer()) return makeError("SH JSON: no integer \"order\"");
    ShJson r;
    r.order = j["order"].get<int>();
    if (r.order < 0 || r.order > kShMaxOrder)
        return makeError("SH JSON: order " + std::to_string(r.order) + " outside [0, " + std::to_string(kShMaxOrder) + "]");
    const ordered_json& a = j.contains("coefficients") ? j["coefficients"] : ordered_json();
    if (!a.is_array() || a.size() != static_cast<size_t>(shCount(r.order)))
        return makeError("SH JSON: \"coefficients\" must hold " + std::to_string(shCount(r.order)) + " [r,g,b] entries");
    for (const auto& e : a) {
        if (!e.is_array() || e.size() != 3 || !e[0].is_number() || !e[1].is_number() || !e[2].is_number())
            return makeError("SH JSON: a coefficient is not [r,g,b] numbers");
        r.coefficients.push_back({e[0].get<double>(), e[1].get<double>(), e[2].get<double>()});
    }
    return r;
}

// ---------------------------------------------------------------- three.js

glm::dmat3 threeJsFromOurs(ThreeJsFrame frame) {
    if (frame == ThreeJsFrame::world) return glm::dmat3(1.0);
    // d = (w.z, w.y, -w.x); glm is column-major: columns are the images of x, y, z.
    return glm::dmat3(dvec3(0, 0, -1), dvec3(0, 1, 0), dvec3(1, 0, 0));
}

std::array<Rgb, 9> shToThreeJs(const ShRgb& c, int order, ThreeJsFrame frame) {
    checkSize(c, order);
    const int o = std::min(order, 2);
    ShRgb band(c.begin(), c.begin() + shCount(o));
    ShRgb rotated = shRotate(band, o, threeJsFromOurs(frame));
    std::array<Rgb, 9> r{};
    for (int k = 0; k < shCount(o); ++k) r[k] = rotated[k];
    return r;
}

std::string shToThreeJsJson(const ShRgb& c, int order, ThreeJsFrame frame, int indent) {
    std::array<Rgb, 9> t = shToThreeJs(c, order, frame);
    ordered_json sh = ordered_json::array();
    for (const Rgb& v : t)
        for (double x : v) sh.push_back(x);
    ordered_json j;
    j["type"] = "LightProbe";
    j["intensity"] = 1;
    j["sh"] = sh;
    return j.dump(indent);
}

// ---------------------------------------------------------------- shader form

std::array<Rgb, 9> shToShader(const ShRgb& c, int order, bool irradiance) {
    checkSize(c, order);
    const double y00 = 0.5 / std::sqrt(kPi), k1 = std::sqrt(3.0 / (4.0 * kPi)), k2 = std::sqrt(15.0 / (4.0 * kPi));
    const double k20 = std::sqrt(5.0 / (16.0 * kPi)), k22 = std::sqrt(15.0 / (16.0 * kPi));
    const double a0 = irradiance ? shLambertA(0) : 1.0, a1 = irradiance ? shLambertA(1) : 1.0;
    const double a2 = irradiance ? shLambertA(2) : 1.0;
    auto get = [&](int k) { return k < shCount(order) ? c[k] : Rgb{0, 0, 0}; };
    std::array<Rgb, 9> s{};
    for (int ch = 0; ch < 3; ++ch) {
        s[0][ch] = a0 * y00 * get(0)[ch] - a2 * k20 * get(6)[ch];
        for (int k = 1; k <= 3; ++k) s[k][ch] = a1 * k1 * get(k)[ch];
        s[4][ch] = a2 * k2 * get(4)[ch];
        s[5][ch] = a2 * k2 * get(5)[ch];
        s[6][ch] = 3.0 * a2 * k20 * get(6)[ch];
        s[7][ch] = a2 * k2 * get(7)[ch];
        s[8][ch] = a2 * k22 * get(8)[ch];
    }
    return s;
}

Rgb shEvaluateShader(const std::array<Rgb, 9>& s, const dvec3& n) {
    const double x = n.x, y = n.y, z = n.z;
    const double b[9] = {1.0, y, z, x, x * y, y * z, z * z, x * z, x * x - y * y};
    Rgb r{0, 0, 0};
    for (int k = 0; k < 9; ++k)
        for (int ch = 0; ch < 3; ++ch) r[ch] += s[k][ch] * b[k];
    return r;
}

namespace {
constexpr const char* kShaderFormula =
    "f(n) = s0 + s1*n.y + s2*n.z + s3*n.x + s4*n.x*n.y + s5*n.y*n.z + s6*n.z*n.z + s7*n.x*n.z "
    "+ s8*(n.x*n.x - n.y*n.y), n unit, world axes of ibl (right-handed, +Y up)";
constexpr const char* kShaderGlsl =
    "vec3 iblSh9(vec3 n, vec3 s[9]) {\n"
    "    return s[0] + s[1] * n.y + s[2] * n.z + s[3] * n.x + s[4] * (n.x * n.y) + s[5] * (n.y * n.z)\n"
    "         + s[6] * (n.z * n.z) + s[7] * (n.x * n.z) + s[8] * (n.x * n.x - n.y * n.y);\n"
    "}\n";
}  // namespace

std::string shToShaderJson(const ShRgb& c, int order, bool irradiance, int indent) {
    std::array<Rgb, 9> s = shToShader(c, order, irradiance);
    ordered_json j;
    j["format"] = "ibl-sh-shader-v1";
    j["quantity"] = irradiance ? "irradiance" : "radiance";
    j["evaluates"] = kShaderFormula;
    j["coefficients"] = rgbArray(s.data(), 9);
    j["glsl"] = kShaderGlsl;
    return j.dump(indent);
}

}  // namespace ibl

// ---------------------------------------------------------------- engine forms (sh_engines.h)

namespace ibl {

// From the shader form s (f = s0 + ... + s6 z^2 + ...): Filament keeps the
// (3 z^2 - 1) polynomial, so f6 = s6 / 3 and f0 = s0 + s6 / 3; all over pi.
std::array<Rgb, 9> shToFilament(const ShRgb& c, int order) {
    std::array<Rgb, 9> f = shToShader(c, order, true);
    for (int ch = 0; ch < 3; ++ch) {
        f[6][ch] /= 3.0;
        f[0][ch] += f[6][ch];
        for (Rgb& v : f) v[ch] /= kPi;
    }
    return f;
}

std::string shToFilamentJson(const ShRgb& c, int order, int indent) {
    const std::array<Rgb, 9> f = shToFilament(c, order);
    ordered_json j;
    j["format"] = "filament-sh-shader";
    j["quantity"] = "irradiance / pi (cmgen --sh-shader; IndirectLight::Builder::irradiance(3, sh))";
    j["evaluates"] = "E(n)/pi = f0 + f1*n.y + f2*n.z + f3*n.x + f4*n.y*n.x + f5*n.y*n.z + f6*(3*n.z*n.z - 1) "
                     "+ f7*n.z*n.x + f8*(n.x*n.x - n.y*n.y), n a unit Filament world normal (right-handed, +Y up, "
                     "the axes of ibl)";
    j["coefficients"] = rgbArray(f.data(), 9);
    return j.dump(indent);
}

glm::dmat3 unityFromOurs() { return glm::dmat3(-1, 0, 0, 0, 1, 0, 0, 0, 1); }

// Bands 0..2 of c (zeros where c's order is below 2): the engines' forms
// take exactly nine coefficients.
namespace {
ShRgb firstNine(const ShRgb& c, int order) {
    ShRgb nine(9, Rgb{0, 0, 0});
    for (int k = 0; k < std::min(9, shCount(order)); ++k) nine[k] = c[k];
    return nine;
}
}  // namespace

UnitySh shToUnity(const ShRgb& c, int order) {
    const ShRgb nine = firstNine(c, order);
    // Coefficients of L(M d) over Unity directions d (M is its own inverse).
    const std::array<Rgb, 9> s = shToShader(shRotate(nine, 2, unityFromOurs()), 2, true);
    UnitySh u{};
    std::array<double, 4>* a[3] = {&u.SHAr, &u.SHAg, &u.SHAb};
    std::array<double, 4>* b[3] = {&u.SHBr, &u.SHBg, &u.SHBb};
    for (int ch = 0; ch < 3; ++ch) {
        *a[ch] = {s[3][ch] / kPi, s[1][ch] / kPi, s[2][ch] / kPi, s[0][ch] / kPi};  // x, y, z, 1
        *b[ch] = {s[4][ch] / kPi, s[5][ch] / kPi, s[6][ch] / kPi, s[7][ch] / kPi};  // xy, yz, zz, zx
        u.SHC[ch] = s[8][ch] / kPi;                                                 // x^2 - y^2
    }
    u.SHC[3] = 1.0;
    return u;
}

std::string shToUnityJson(const ShRgb& c, int order, int indent) {
    const UnitySh u = shToUnity(c, order);
    ordered_json j;
    j["format"] = "unity-sh-constants";
    j["evaluates"] = "ShadeSH9(d).r = dot(unity_SHAr, float4(d, 1)) + dot(unity_SHBr, d.xyzz * d.yzzx) + "
                     "unity_SHC.r * (d.x*d.x - d.y*d.y) = E/pi (g, b alike)";
    j["axes"] = "Unity world (left-handed, +Y up, +Z forward, +X right): d = (-x, y, z) of ibl's direction (x, y, z)";
    const std::pair<const char*, const std::array<double, 4>*> rows[] = {
        {"unity_SHAr", &u.SHAr}, {"unity_SHAg", &u.SHAg}, {"unity_SHAb", &u.SHAb}, {"unity_SHBr", &u.SHBr},
        {"unity_SHBg", &u.SHBg}, {"unity_SHBb", &u.SHBb}, {"unity_SHC", &u.SHC}};
    for (const auto& [name, v] : rows) j[name] = {(*v)[0], (*v)[1], (*v)[2], (*v)[3]};
    return j.dump(indent);
}

// Irradiance E_lm = A_l L_lm, with the sign of Babylon's basis on the odd-m
// terms of bands 1 and 2 (sh_engines.h).
std::array<Rgb, 9> shToGltf(const ShRgb& c, int order) {
    const ShRgb e = shIrradiance(firstNine(c, order), 2);
    constexpr double kSign[9] = {1, -1, 1, -1, 1, -1, 1, -1, 1};
    std::array<Rgb, 9> g{};
    for (int k = 0; k < 9; ++k)
        for (int ch = 0; ch < 3; ++ch) g[k][ch] = kSign[k] * e[k][ch];
    return g;
}

std::string shToGltfJson(const ShRgb& c, int order, int indent) {
    const std::array<Rgb, 9> g = shToGltf(c, order);
    ordered_json j;
    j["format"] = "gltf-EXT_lights_image_based";
    j["quantity"] = "irradiance E_lm (Babylon.js: diffuse = intensity * E(n) / pi)";
    j["evaluates"] = "E(n) = g0/(2 sqrt(pi)) - g1 sqrt(3/(4pi)) y + g2 sqrt(3/(4pi)) z - g3 sqrt(3/(4pi)) x "
                     "+ g4 sqrt(15/(4pi)) x y - g5 sqrt(15/(4pi)) y z + g6 sqrt(5/(16pi)) (3 z^2 - 1) "
                     "- g7 sqrt(15/(4pi)) x z + g8 sqrt(15/(16pi)) (x^2 - y^2), n = (x, y, z) a unit glTF world "
                     "normal (right-handed, +Y up, the axes of ibl)";
    j["irradianceCoefficients"] = rgbArray(g.data(), 9);
    return j.dump(indent);
}

}  // namespace ibl
