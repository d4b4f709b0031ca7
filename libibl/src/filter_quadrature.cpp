// The quadrature of the prefilters: levels, kernels, rings and their sums
// (see filter_quadrature.h).
#include "filter_quadrature.h"

#include <type_traits>

#include "parallel.h"

namespace ibl::fq {

void latlongColumns(int W, std::vector<double>& sinLon, std::vector<double>& cosLon) {
    sinLon.resize(std::size_t(W)), cosLon.resize(std::size_t(W));
    for (int i = 0; i < W; ++i) {
        const double lambda = 2.0 * kPiD * (0.5 - (i + 0.5) / W);
        sinLon[std::size_t(i)] = std::sin(lambda), cosLon[std::size_t(i)] = std::cos(lambda);
    }
}

int cellOf(const dvec3& w, int grid) {
    const double ax = std::fabs(w.x), ay = std::fabs(w.y), az = std::fabs(w.z);
    int face;
    double a, b, d;
    if (ax >= ay && ax >= az) face = w.x > 0 ? 0 : 1, a = w.y, b = w.z, d = ax;
    else if (ay >= az) face = w.y > 0 ? 2 : 3, a = w.x, b = w.z, d = ay;
    else face = w.z > 0 ? 4 : 5, a = w.x, b = w.y, d = az;
    auto index = [&](double t) { return std::clamp(static_cast<int>((t / d + 1.0) * 0.5 * grid), 0, grid - 1); };
    return (face * grid + index(b)) * grid + index(a);
}

double maxTexelRad(const Image& img, Layout layout) {
    LayoutMap map(layout, img.width, img.height);
    double maxSr = 0.0;
    if (layout == Layout::latlong) {  // a texel's solid angle depends on its row only
        for (int j = 0; j < img.height; ++j) maxSr = std::max(maxSr, map.texelSolidAngle(0, j));
        return std::sqrt(maxSr);
    }
    for (int j = 0; j < img.height; ++j)
        for (int i = 0; i < img.width; ++i) maxSr = std::max(maxSr, map.texelSolidAngle(i, j));
    return std::sqrt(maxSr);
}

namespace {

// One quadrature entry of a level before sorting: w its membership node, wn
// its weight node, key its (sub-)cell, light whether it is a light entry.
struct Entry {
    int key;
    dvec3 w;
    double sr;
    float p[3];
    int index;
    dvec3 wn;
    bool light = false;
};

// The entries (in rows, merged in row order) sorted into a Level's cells.
Level sortedLevel(std::vector<std::vector<Entry>>& rows, bool cells, int width, bool separateNodes,
                  const ExecOptions& quiet, double texelsPerCell = kTexelsPerCell);

}  // namespace

Level buildLevel(const Image& img, Layout layout, bool cells, const ExecOptions& exec,
                 const std::vector<dvec3>* centroids, const LightSplit* lights, bool darkLights,
                 double texelsPerCell) {
    LayoutMap map(layout, img.width, img.height);
    ExecOptions quiet = exec;
    quiet.progress = nullptr;
    using T = Entry;
    const bool split = lights && !lights->byTexel.empty();
    // latlong directions are separable: per-column sin / cos of the
    // longitude, per-row of the latitude (maps.h latlongToDir)
    std::vector<double> sl, cl;
    const bool latlong = layout == Layout::latlong;
    if (latlong) latlongColumns(img.width, sl, cl);
    // rows in parallel, each into its own list (merged in row order below)
    std::vector<std::vector<T>> rows(std::size_t(img.height));
    detail::parallelEachRow(img.height, quiet, [&](int j) {
        std::vector<T>& ts = rows[std::size_t(j)];
        ts.reserve(std::size_t(img.width));
        const double beta = kPiD * (0.5 - (j + 0.5) / img.height);
        const double sb = std::sin(beta), cb = std::cos(beta);
        const double rowSr = latlong ? map.texelSolidAngle(0, j) : 0.0;
        for (int i = 0; i < img.width; ++i) {
            const double sr = latlong ? rowSr : map.texelSolidAngle(i, j);
            dvec3 w;
            if (latlong) w = dvec3(sl[std::size_t(i)] * cb, sb, cl[std::size_t(i)] * cb);
            else if (!(sr > 0) || !map.texelDirection(i, j, w)) continue;
            if (!(sr > 0)) continue;
            const float* p = img.at(i, j);
            if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2])) continue;
            const int index = j * img.width + i;
            if (centroids) {
                const dvec3& c = (*centroids)[std::size_t(index)];
                if (glm::length(c) > 0) w = c;
            }
            w = glm::normalize(w);
            const std::vector<LightTexel>* mine = nullptr;
            if (split)
                if (auto it = lights->byTexel.find(index); it != lights->byTexel.end()) mine = &it->second;
            if (!mine) {
                ts.push_back({0, w, sr, {p[0], p[1], p[2]}, index, w});
                continue;
            }
            // the lights, then the rest: energy E = p sr less theirs, at the
            // centroid of the rest (the texel's moment less theirs)
            // (level 0: the texel is its one light, no rest)
            double e[3] = {p[0] * sr, p[1] * sr, p[2] * sr}, restSr = sr;
            const dvec3 texelMoment = centroids ? (*centroids)[std::size_t(index)] : dvec3(0.0);
            dvec3 moment = glm::length(texelMoment) > 0 ? texelMoment : dvec3(0.0);
            for (const LightTexel& l : *mine) {
                if (darkLights) ts.push_back({0, w, l.sr, {0, 0, 0}, index, l.w, true});
                else ts.push_back({0, w, l.sr, {l.rgb[0], l.rgb[1], l.rgb[2]}, index, l.w, true});
                for (int c = 0; c < 3; ++c) e[c] -= double(l.rgb[c]) * l.sr;
                restSr -= l.sr;
                moment -= (std::max(0.0, detail::luminance(l.rgb)) * l.sr) * l.w;
            }
            if (!(restSr > 1e-9 * sr)) continue;
            const dvec3 wn = glm::length(moment) > 1e-12 * glm::length(texelMoment)
                                 ? glm::normalize(moment)
                                 : w;
            T rest{0, w, restSr, {0, 0, 0}, index, wn};
            for (int c = 0; c < 3; ++c) rest.p[c] = static_cast<float>(std::max(0.0, e[c] / restSr));
            ts.push_back(rest);
        }
    });
    return sortedLevel(rows, cells, img.width, split, quiet, texelsPerCell);
}

Level buildLightLevel(const std::vector<LightTexel>& lights, const std::vector<int>& index, int width,
                      const ExecOptions& exec) {
    ExecOptions quiet = exec;
    quiet.progress = nullptr;
    std::vector<std::vector<Entry>> rows(1);
    for (std::size_t q = 0; q < lights.size(); ++q) {
        const LightTexel& l = lights[q];
        rows[0].push_back({0, l.w, l.sr, {l.rgb[0], l.rgb[1], l.rgb[2]}, index[q], l.w});
    }
    return sortedLevel(rows, false, width, false, quiet);
}

namespace {

Level sortedLevel(std::vector<std::vector<Entry>>& rows, bool cells, int width, bool split,
                  const ExecOptions& quiet, double texelsPerCell) {
    using T = Entry;
    std::size_t total = 0;
    for (const std::vector<T>& r : rows) total += r.size();
    // ~texelsPerCell texels a cell, at most 32 x 32 cells a face
    const int grid = cells ? std::clamp(static_cast<int>(std::sqrt(total / (6.0 * texelsPerCell))), 1, 32) : 0;
    // Sort key: the texel's cell, then its sub-cell in the cell. Sub-cell
    // (face, row, column) on the grid 2G, its cell (face, row / 2, column / 2)
    // on G; 4 cell + (row & 1) 2 + (column & 1) orders the sub-cells of a
    // cell as their grid index does. Counting sort, stable (row order),
    // scattered straight into the level's arrays.
    Level lv;
    lv.count = total;
    for (auto* v : {&lv.x, &lv.y, &lv.z, &lv.sr, &lv.r, &lv.g, &lv.b}) v->assign(lv.stride(), 0.0);
    if (split) {
        for (auto* v : {&lv.nx, &lv.ny, &lv.nz}) v->assign(lv.stride(), 0.0);
        lv.light.assign(total, 0);
    }
    lv.index.resize(total);
    lv.width = width;
    std::vector<int> keys(total, 0);  // in sorted order
    // row j's first texel in sorted order (grid 0: rows in order)
    std::vector<std::size_t> start;
    if (grid > 0) {
        const int g2 = 2 * grid;
        detail::parallelEachRow(static_cast<int>(rows.size()), quiet, [&](int j) {
            for (T& t : rows[std::size_t(j)]) {
                const int sub = cellOf(t.w, g2), face = sub / (g2 * g2);
                const int row = (sub / g2) % g2, col = sub % g2;
                t.key = 4 * ((face * grid + row / 2) * grid + col / 2) + 2 * (row & 1) + (col & 1);
            }
        });
        start.assign(std::size_t(24) * grid * grid + 1, 0);
        for (const std::vector<T>& r : rows)
            for (const T& t : r) ++start[std::size_t(t.key) + 1];
        for (std::size_t k = 1; k < start.size(); ++k) start[k] += start[k - 1];
    }
    std::size_t next = 0;
    for (const std::vector<T>& r : rows)
        for (const T& t : r) {
            const std::size_t q = grid > 0 ? start[std::size_t(t.key)]++ : next++;
            keys[q] = t.key;
            lv.x[q] = t.wn.x, lv.y[q] = t.wn.y, lv.z[q] = t.wn.z, lv.sr[q] = t.sr;
            if (split) lv.nx[q] = t.w.x, lv.ny[q] = t.w.y, lv.nz[q] = t.w.z, lv.light[q] = t.light;
            lv.index[q] = t.index;
            lv.r[q] = t.p[0], lv.g[q] = t.p[1], lv.b[q] = t.p[2];
        }
    rows = {};
    // membership nodes (cells bound these)
    const double* MX = split ? lv.nx.data() : lv.x.data();
    const double* MY = split ? lv.ny.data() : lv.y.data();
    const double* MZ = split ? lv.nz.data() : lv.z.data();
    auto member = [&](std::size_t t) { return dvec3(MX[t], MY[t], MZ[t]); };
    if (grid == 0) lv.cells.push_back({0, total, dvec3(0, 0, 1), kPiD});
    else
        for (std::size_t t = 0; t < total; ++t) {
            const bool newCell = lv.cells.empty() || keys[t - 1] / 4 != keys[t] / 4;
            if (newCell) {
                lv.cells.push_back({t, t, dvec3(0.0), 0.0});
                lv.cells.back().subBegin = lv.cells.back().subEnd = static_cast<int>(lv.subs.size());
            }
            if (newCell || keys[t - 1] != keys[t]) {
                lv.subs.push_back({t, t, dvec3(0.0), 0.0});
                lv.cells.back().subEnd = static_cast<int>(lv.subs.size());
            }
            lv.cells.back().end = lv.subs.back().end = t + 1;
            lv.cells.back().centre += member(t);
            lv.subs.back().centre += member(t);
        }
    auto bound = [&](Level::Cell& c) {
        c.centre = glm::length(c.centre) > 0 ? glm::normalize(c.centre) : member(c.begin);
        double minCos = 1.0;
        for (std::size_t t = c.begin; t < c.end; ++t) minCos = std::min(minCos, glm::dot(c.centre, member(t)));
        c.radius = std::acos(std::clamp(minCos, -1.0, 1.0)) + 1e-9;
        c.cosRadius = std::cos(c.radius), c.sinRadius = std::sin(c.radius);
    };
    if (grid > 0) {
        for (Level::Cell& c : lv.cells) bound(c);
        for (Level::Cell& c : lv.subs) bound(c);
    }
    return lv;
}

}  // namespace

Kernel makeKernel(const FilterOptions& o) {
    Kernel k;
    k.weight = filterKernelRow(o.kernel).weight;
    k.e = o.exponent;
    k.k = o.sharpness;
    double alpha = o.roughness * o.roughness;
    k.a2 = alpha * alpha;
    return k;
}

Kernel::Tangent splitTangent(const Kernel& k, double splitRad) {
    Kernel::Tangent t;
    t.c = std::cos(splitRad);
    t.w = k.whole(t.c);
    switch (k.weight) {
        case KernelWeight::ggx: {
            const double d = 0.5 * (1.0 + t.c) * (k.a2 - 1.0) + 1.0;
            t.slope = t.w * (1.0 / t.c - (k.a2 - 1.0) / d);
            break;
        }
        case KernelWeight::power: t.slope = t.c > 0 ? k.e * t.w / t.c : 0.0; break;  // d/dc c^e
        case KernelWeight::cosine: t.slope = t.c > 0 ? 1.0 : 0.0; break;            // d/dc max(c, 0)
        case KernelWeight::exponential: t.slope = k.k * t.w; break;                  // d/dc e^(k c)
    }
    return t;
}

Kernel splitKernel(const FilterOptions& o, double innerRad, double outerRad, KernelPart part) {
    Kernel k = makeKernel(o);
    k.inner = splitTangent(k, innerRad);
    k.outer = splitTangent(k, outerRad);
    k.part = part;
    return k;
}

double supportCos(const FilterOptions& o) {
    const KernelWeight form = filterKernelRow(o.kernel).weight;
    if (form == KernelWeight::cosine) return 0.0;
    if (form == KernelWeight::ggx) {
        const double alpha = o.roughness * o.roughness;
        const double thetaH = std::atan(alpha * std::sqrt(1.0 / kGgxTailMass - 1.0));
        return std::max(0.0, std::cos(2.0 * thetaH));
    }
    Kernel k = makeKernel(o);
    k.setRef(1.0);
    const double peak = k.whole(1.0), target = o.supportCutoff * peak;
    double lo = -1.0, hi = 1.0;
    if (k.whole(0.0) >= target && form != KernelWeight::exponential) return 0.0;
    if (k.whole(-1.0) >= target) return -1.0;
    for (int it = 0; it < 100; ++it) {
        double mid = 0.5 * (lo + hi);
        (k.whole(mid) >= target ? hi : lo) = mid;
    }
    // a power weight's cutoff this close to the horizon: the hemisphere
    // (kPowerHemisphereCos)
    if (form == KernelWeight::power && lo < kPowerHemisphereCos) return 0.0;
    return lo;
}

void ringCells(const Ring& r, const dvec3& m, double spreadRad, std::vector<int>& out) {
    out.clear();
    const Level& lv = *r.level;
    const Annulus wide(std::max(0.0, r.inner - spreadRad), r.outer + spreadRad + r.ancestorMargin);
    for (std::size_t k = 0; k < lv.cells.size(); ++k)
        if (lv.cells.size() == 1 ||
            !wide.outside(lv.cells[k], m))
            out.push_back(static_cast<int>(k));
}

namespace {

using detail::v4d;
using detail::v4l;
using detail::vexp;
using detail::vlog;

// Helpers of the loop, always inlined (vexp, vlog too): others would be
// compiled for the baseline target and not inlined into the AVX2 clone.
__attribute__((always_inline)) inline v4d splat(double v) { return v4d{v, v, v, v}; }
__attribute__((always_inline)) inline v4d load4(const double* p) {
    v4d v;
    std::memcpy(&v, p, sizeof v);
    return v;
}

// The lanes of a block at texel t whose texels lie in the ring (Ring):
// c the weight nodes' cosines, `valid` the lanes before the span's end.
__attribute__((always_inline)) inline v4l inRing(v4d c, const double* NX, const double* NY, const double* NZ,
                                                 const double* AX, const double* AY, const double* AZ, std::size_t t,
                                                 v4d vmx, v4d vmy, v4d vmz, v4d ci, v4d co, v4l valid) {
    const v4d cm = NX ? vmx * load4(NX + t) + vmy * load4(NY + t) + vmz * load4(NZ + t) : c;
    if (AX) {
        const v4d ca = vmx * load4(AX + t) + vmy * load4(AY + t) + vmz * load4(AZ + t);
        return valid & (cm < ci) & (ca >= co);
    }
    return valid & (cm >= co) & (cm < ci);
}

// The horizon band's texel averages (horizonTexelAverage) summed by their
// corner powers. A texel's average is a signed sum of powers of c at its
// corners, [G(c0+hi+lo) - G(c0+hi-lo) - G(c0-hi+lo) + G(c0-hi-lo)] / (4 hi lo)
// (or the 1-D form's two, or the midpoint's one), so its share W Omega L of
// the sums is the same signed sum with each power's coefficient times
// Omega L: every corner is a term of its own, (x, q, coefficient, L), with
// P(x) = exp(q log x - e logRef) (lanePowerRel). A corner at or below the
// horizon has P = 0 and is not stored: a texel straddling the horizon keeps
// one to three of its four, a texel wholly below none. The terms are
// gathered into a buffer and their powers taken four at a time when it
// fills and at the end of the call, full blocks of one exp and one log each
// instead of four powers a texel in blocks of texels (which is what lets
// the corners beyond the horizon drop out). The sums are those of
// horizonTexelAverage up to rounding: the same corner powers and forms,
// added term by term instead of per texel.
struct BandCorners {
    static constexpr int kTerms = 256;
    double e, logRef, g;
    int n = 0;
    alignas(32) double x[kTerms], q[kTerms], w[kTerms], r[kTerms], gr[kTerms], bl[kTerms];
    BandCorners(double e_, double logRef_) : e(e_), logRef(logRef_), g(1.0 / ((e_ + 1.0) * (e_ + 2.0))) {}
    __attribute__((always_inline)) void term(double xc, double qc, double wc, double rc, double gc, double bc) {
        if (!(xc > 1e-300)) return;  // lanePowerRel's 0
        x[n] = xc, q[n] = qc, w[n] = wc, r[n] = rc, gr[n] = gc, bl[n] = bc;
        ++n;
    }
    // the live lanes of a block: c0 = c, |A| = aa, |B| = ab, solid angle sr
    __attribute__((always_inline)) void add(v4l live, v4d c, v4d aa, v4d ab, v4d sr, const double* R,
                                            const double* G, const double* B) {
        for (int l = 0; l < 4; ++l) {
            if (!live[l]) continue;
            const double c0 = c[l], hi = std::max(aa[l], ab[l]), lo = std::min(aa[l], ab[l]);
            const double s = std::fabs(c0) + hi + lo;
            if (lo > kHorizonFormRel * s) {  // horizonTexelAverage's forms
                const double k = sr[l] * g / (4.0 * (hi * lo));
                term(c0 + hi + lo, e + 2.0, k, R[l], G[l], B[l]);
                term(c0 + hi - lo, e + 2.0, -k, R[l], G[l], B[l]);
                term(c0 - hi + lo, e + 2.0, -k, R[l], G[l], B[l]);
                term(c0 - hi - lo, e + 2.0, k, R[l], G[l], B[l]);
            } else if (hi > kHorizonFormRel * s) {
                const double k = sr[l] / ((e + 1.0) * 2.0 * hi);
                term(c0 + hi, e + 1.0, k, R[l], G[l], B[l]);
                term(c0 - hi, e + 1.0, -k, R[l], G[l], B[l]);
            } else {
                term(c0, e, sr[l], R[l], G[l], B[l]);
            }
        }
    }
    // the stored terms' powers, four at a time, into the sums
    __attribute__((always_inline)) void drain(v4d& s0, v4d& s1, v4d& s2, v4d& sd) {
        for (; n % 4 != 0; ++n) x[n] = 1.0, q[n] = 0.0, w[n] = 0.0, r[n] = gr[n] = bl[n] = 0.0;
        for (int k = 0; k < n; k += 4) {
            const v4d p = vexp(load4(q + k) * vlog(load4(x + k)) - e * logRef) * load4(w + k);
            s0 += p * load4(r + k), s1 += p * load4(gr + k), s2 += p * load4(bl + k), sd += p;
        }
        n = 0;
    }
    // room for a block's 16 terms
    __attribute__((always_inline)) bool full() const { return n > kTerms - 16; }
};

// SelectWeight's (a, b, d) of the split's parts (splitKernel), each with a
// loop of its own that skips the terms with a zero coefficient: a G + b Ti +
// d To with the zero products dropped and the unit ones taken as they are,
// the same doubles bit for bit (x + 0 = x, 1 x = x, x + (-1) y = x - y).
enum class WeightParts { general, whole, core, band, tail };

WeightParts weightParts(const SelectWeight& W) {
    if (W.b == 0 && W.d == 0 && W.a == 1) return WeightParts::whole;
    if (W.a == 1 && W.b == -1 && W.d == 0) return WeightParts::core;
    if (W.a == 0 && W.b == 1 && W.d == -1) return WeightParts::band;
    if (W.a == 0 && W.b == 1 && W.d == 0) return WeightParts::tail;
    return WeightParts::general;
}

// The loop of cellSumsSelect for one weight form F (SelectWeight) and part
// P; Band: power weights as texel averages over the half-edges HE
// (Ring::halfEdges, horizonTexelAverage).
template <KernelWeight F, bool Band = false, WeightParts P = WeightParts::general>
__attribute__((always_inline)) inline void cellSumsOf(
    const SelectWeight& W, const double* X, const double* Y, const double* Z, const double* NX, const double* NY,
    const double* NZ, const double* SR, const double* R, const double* G, const double* B, const double* AX,
    const double* AY, const double* AZ, const double* HE, std::size_t heStride, const Span* spans,
    std::size_t spanCount, double mx, double my, double mz, double cosInner, double cosOuter, double* acc) {
    const v4d vmx = splat(mx), vmy = splat(my), vmz = splat(mz), ci = splat(cosInner), co = splat(cosOuter);
    const v4d zero = splat(0.0), one = splat(1.0), k4 = splat(W.k4), h = splat(W.h), inC = splat(W.inC);
    const v4d inW = splat(W.inW), inS = splat(W.inS), outC = splat(W.outC), outW = splat(W.outW);
    const v4d outS = splat(W.outS), wa = splat(W.a), wb = splat(W.b), wd = splat(W.d);
    const v4d gk = splat(W.k), cRef = splat(W.cRef), pe = splat(W.e), logRef = splat(W.logRef);
    const v4d tiny = splat(1e-300);
    v4d s0 = zero, s1 = zero, s2 = zero, sd = zero;
    // the band's texel averages as their corner powers (BandCorners); the
    // band holds whole weights only (fastRingsAt), so W = G there
    struct NoCorners {
        NoCorners(double, double) {}
    };
    std::conditional_t<Band, BandCorners, NoCorners> corners(W.e, W.logRef);
    for (std::size_t k = 0; k < spanCount; ++k) {
        const std::size_t begin = spans[k].begin, end = spans[k].end;
        const long long e = static_cast<long long>(end);
        for (std::size_t t = begin; t < end; t += 4) {
            const long long l = static_cast<long long>(t);
            const v4l lane = v4l{l, l + 1, l + 2, l + 3};
            const v4d c = vmx * load4(X + t) + vmy * load4(Y + t) + vmz * load4(Z + t);
            const v4l in = inRing(c, NX, NY, NZ, AX, AY, AZ, t, vmx, vmy, vmz, ci, co, lane < v4l{e, e, e, e});
            // a block with no texel in the ring adds nothing: skip its
            // exp and log (the ring's cells hold texels beyond it)
            if constexpr (F == KernelWeight::power || F == KernelWeight::exponential)
                if (!anyLane(in)) continue;
            v4d g;
            if constexpr (F == KernelWeight::ggx || F == KernelWeight::cosine) {
                const v4d dd = (one + c) * h + one;
                g = k4 * (c > zero ? c : zero) / (dd * dd);
            } else if constexpr (F == KernelWeight::exponential) {
                g = vexp(gk * (c - cRef));
            } else if constexpr (Band) {
                const double *U = HE + t, *V = HE + 3 * heStride + t;
                const v4d a = vmx * load4(U) + vmy * load4(U + heStride) + vmz * load4(U + 2 * heStride);
                const v4d b = vmx * load4(V) + vmy * load4(V + heStride) + vmz * load4(V + 2 * heStride);
                // a texel wholly below the horizon (or outside the ring)
                // weighs 0: the band visits the lower hemisphere of its
                // cells too (no outer test)
                const v4d aa = a < zero ? -a : a, ab = b < zero ? -b : b;
                const v4l live = in & (c + aa + ab > zero);
                if (!anyLane(live)) continue;
                corners.add(live, c, aa, ab, load4(SR + t), R + t, G + t, B + t);
                if (corners.full()) corners.drain(s0, s1, s2, sd);
                continue;
            } else {
                const v4l pos = c > tiny;
                g = vexp(pe * (vlog(pos ? c : one) - logRef));
                g = pos ? g : zero;
            }
            auto taperIn = [&] { return c <= inC ? g : inW + inS * (c - inC); };
            auto taperOut = [&] { return c <= outC ? g : outW + outS * (c - outC); };
            v4d w;
            if constexpr (P == WeightParts::whole) w = g;
            else if constexpr (P == WeightParts::core) w = g - taperIn();
            else if constexpr (P == WeightParts::band) w = taperIn() - taperOut();
            else if constexpr (P == WeightParts::tail) w = taperIn();
            else w = wa * g + wb * taperIn() + wd * taperOut();
            w = in ? w * load4(SR + t) : zero;
            s0 += w * load4(R + t), s1 += w * load4(G + t), s2 += w * load4(B + t), sd += w;
        }
    }
    if constexpr (Band) corners.drain(s0, s1, s2, sd);
    acc[0] += (s0[0] + s0[1]) + (s0[2] + s0[3]);
    acc[1] += (s1[0] + s1[1]) + (s1[2] + s1[3]);
    acc[2] += (s2[0] + s2[1]) + (s2[2] + s2[3]);
    acc[3] += (sd[0] + sd[1]) + (sd[2] + sd[3]);
}

}  // namespace

__attribute__((target_clones("avx2", "default"))) void cellSumsSelect(
    const SelectWeight& W, const double* X, const double* Y, const double* Z, const double* NX, const double* NY,
    const double* NZ, const double* SR, const double* R, const double* G, const double* B, const double* AX,
    const double* AY, const double* AZ, const double* HE, std::size_t heStride, const Span* spans,
    std::size_t spanCount, double mx, double my, double mz, double cosInner, double cosOuter, double* acc) {
    switch (W.form) {
        case KernelWeight::power:
            if (HE)
                return cellSumsOf<KernelWeight::power, true>(W, X, Y, Z, NX, NY, NZ, SR, R, G, B, AX, AY, AZ, HE,
                                                             heStride, spans, spanCount, mx, my, mz, cosInner,
                                                             cosOuter, acc);
            return cellSumsOf<KernelWeight::power>(W, X, Y, Z, NX, NY, NZ, SR, R, G, B, AX, AY, AZ, HE, heStride,
                                                   spans, spanCount, mx, my, mz, cosInner, cosOuter, acc);
        case KernelWeight::exponential:
            return cellSumsOf<KernelWeight::exponential>(W, X, Y, Z, NX, NY, NZ, SR, R, G, B, AX, AY, AZ, HE,
                                                         heStride, spans, spanCount, mx, my, mz, cosInner, cosOuter,
                                                         acc);
        case KernelWeight::ggx:
        case KernelWeight::cosine: {
            // the split's parts of the ggx path, one loop each (inlined:
            // an outlined lambda is compiled for the baseline target, not
            // for this clone's)
            auto run = [&]<WeightParts P>() __attribute__((always_inline)) {
                cellSumsOf<KernelWeight::ggx, false, P>(W, X, Y, Z, NX, NY, NZ, SR, R, G, B, AX, AY, AZ, HE, heStride,
                                                        spans, spanCount, mx, my, mz, cosInner, cosOuter, acc);
            };
            switch (weightParts(W)) {
                case WeightParts::general: return run.template operator()<WeightParts::general>();
                case WeightParts::whole: return run.template operator()<WeightParts::whole>();
                case WeightParts::core: return run.template operator()<WeightParts::core>();
                case WeightParts::band: return run.template operator()<WeightParts::band>();
                case WeightParts::tail: return run.template operator()<WeightParts::tail>();
            }
        }
    }
}

namespace {

// The texel ranges of the (sub-)cells of ring r around m (cells: its
// candidate cells, or null for all), contiguous ones merged, passed to
// flush(spans, count, view) in batches of at most kMaxSpans.
template <class Flush>
void eachRingSpans(const Ring& r, const dvec3& m, const std::vector<int>* cells, Flush&& flush) {
    const RingView view(r);
    // Named references, not a structured binding: clang before 16 cannot
    // capture a structured binding in a lambda (the fuzz build uses clang).
    const Level& lv = view.lv;
    const RingBounds& rb = view.rb;
    const bool cull = view.cull;
    Span spans[kMaxSpans];
    std::size_t spanCount = 0;
    auto visitRange = [&](const Level::Cell& cell) {
        if (spanCount > 0 && spans[spanCount - 1].end == cell.begin) {
            spans[spanCount - 1].end = cell.end;
            return;
        }
        if (spanCount == kMaxSpans) flush(spans, spanCount, view), spanCount = 0;
        spans[spanCount++] = {cell.begin, cell.end};
    };
    auto outside = [&](const Level::Cell& cell) { return rb.cull.outside(cell, m); };
    auto visit = [&](const Level::Cell& cell) {
        if (!cull) return visitRange(cell);
        if (outside(cell)) return;
        for (int k = cell.subBegin; k < cell.subEnd; ++k)
            if (!outside(lv.subs[std::size_t(k)])) visitRange(lv.subs[std::size_t(k)]);
    };
    if (cells)
        for (int k : *cells) visit(lv.cells[k]);
    else
        for (const Level::Cell& cell : lv.cells) visit(cell);
    if (spanCount > 0) flush(spans, spanCount, view);
}

// A level's membership-node arrays (nx, ny, nz), null when they are the weight nodes'.
const double* orNull(const std::vector<double>& v) { return v.empty() ? nullptr : v.data(); }

}  // namespace

void ringSums(const Ring& r, const dvec3& m, const SelectWeight& w, const std::vector<int>* cells, double* acc) {
    eachRingSpans(r, m, cells, [&](const Span* spans, std::size_t spanCount, const RingView& view) {
        const Level& lv = view.lv;
        const std::size_t st = lv.stride();
        const double* A = view.A;
        cellSumsSelect(w, view.X, view.Y, view.Z, orNull(lv.nx), orNull(lv.ny), orNull(lv.nz), lv.sr.data(),
                       lv.r.data(), lv.g.data(), lv.b.data(), A, A ? A + st : nullptr, A ? A + 2 * st : nullptr,
                       r.halfEdges, st, spans, spanCount, m.x, m.y, m.z, view.cosInner, view.cosOuter, acc);
    });
}

__attribute__((target_clones("avx2", "default"))) double cellMaxCos(
    const double* X, const double* Y, const double* Z, const double* NX, const double* NY, const double* NZ,
    const double* AX, const double* AY, const double* AZ, const Span* spans, std::size_t spanCount, double mx,
    double my, double mz, double cosInner, double cosOuter, double best) {
    const v4d vmx = splat(mx), vmy = splat(my), vmz = splat(mz), ci = splat(cosInner), co = splat(cosOuter);
    v4d top = splat(best);
    for (std::size_t k = 0; k < spanCount; ++k) {
        const long long e = static_cast<long long>(spans[k].end);
        for (std::size_t t = spans[k].begin; t < spans[k].end; t += 4) {
            const long long l = static_cast<long long>(t);
            const v4d c = vmx * load4(X + t) + vmy * load4(Y + t) + vmz * load4(Z + t);
            const v4l in = inRing(c, NX, NY, NZ, AX, AY, AZ, t, vmx, vmy, vmz, ci, co,
                                  v4l{l, l + 1, l + 2, l + 3} < v4l{e, e, e, e});
            top = in & (c > top) ? c : top;
        }
    }
    return std::max(std::max(top[0], top[1]), std::max(top[2], top[3]));
}

double ringMaxCos(const Ring& r, const dvec3& m) {
    double best = -2.0;
    eachRingSpans(r, m, nullptr, [&](const Span* spans, std::size_t spanCount, const RingView& view) {
        const Level& lv = view.lv;
        const std::size_t st = lv.stride();
        const double* A = view.A;
        best = cellMaxCos(view.X, view.Y, view.Z, orNull(lv.nx), orNull(lv.ny), orNull(lv.nz), A,
                          A ? A + st : nullptr, A ? A + 2 * st : nullptr, spans, spanCount, m.x, m.y, m.z,
                          view.cosInner, view.cosOuter, best);
    });
    return best;
}

double quadratureSumsSelect(std::span<const Ring> rings, const dvec3& m, const SelectWeight& w, double* num,
                            const std::vector<int>* cells) {
    double acc[4] = {0, 0, 0, 0};
    for (std::size_t k = 0; k < rings.size(); ++k) ringSums(rings[k], m, w, cells ? cells + k : nullptr, acc);
    num[0] = acc[0], num[1] = acc[1], num[2] = acc[2];
    return acc[3];
}

double quadratureSums(std::span<const Ring> rings, const dvec3& m, const Kernel& kern, double* num,
                      const std::vector<int>* cells) {
    // every kernel: the whole weight g four lanes at a time (ggx and
    // irradiance, k4 = 1 and h = 0, in closed form; gauss and phong through
    // vexp / vlog), and its split parts by the tangents' selects
    SelectWeight w;
    w.form = kern.weight;
    switch (kern.weight) {
        case KernelWeight::ggx: w.k4 = kern.a2 / (4.0 * kPiD), w.h = 0.5 * (kern.a2 - 1.0); break;
        case KernelWeight::cosine: w.k4 = 1.0, w.h = 0.0; break;  // max(c, 0)
        case KernelWeight::exponential: w.k = kern.k, w.cRef = kern.cRef; break;
        case KernelWeight::power: w.e = kern.e, w.logRef = kern.logRef; break;
    }
    if (kern.part != KernelPart::whole) {
        w.inC = kern.inner.c, w.inW = kern.inner.w, w.inS = kern.inner.slope;
        w.outC = kern.outer.c, w.outW = kern.outer.w, w.outS = kern.outer.slope;
    }
    switch (kern.part) {
        case KernelPart::whole: w.a = 1, w.b = 0, w.d = 0; break;
        case KernelPart::core: w.a = 1, w.b = -1, w.d = 0; break;
        case KernelPart::band: w.a = 0, w.b = 1, w.d = -1; break;
        case KernelPart::tail: w.a = 0, w.b = 1, w.d = 0; break;
    }
    return quadratureSumsSelect(rings, m, w, num, cells);
}

void quadrature(const std::vector<Ring>& rings, const dvec3& m, Kernel kern, double* out) {
    if (kern.needsRef()) {
        kern.setRef(ringMaxCos(rings.front(), m));
    }
    double num[3];
    const double den = quadratureSums(rings, m, kern, num);
    const double scale = kern.weight == KernelWeight::cosine ? kPiD : 1.0;
    for (int c = 0; c < 3; ++c) out[c] = den > 0 ? scale * num[c] / den : 0.0;
}

std::vector<Ring> referenceRings(const Level& all) { return {Ring{&all, 0.0, kPiD}}; }

}  // namespace ibl::fq
