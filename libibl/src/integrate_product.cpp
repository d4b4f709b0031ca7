// Product importance sampling of BRDF x environment (integrate.h "product"),
// MIS-combined with BRDF sampling.
//
// Derivation. The environment distribution (sampling.h) picks texel s with
// probability P_s proportional to Y(|L_s|) Omega_s and places the point
// uniformly in the texel's (u, v) area. The product sampler reweights it by
// the BRDF, one cell at a time (a two-level version of Clarberg et al.
// 2005's hierarchical warping over the env's pyramid): the cells are a cut
// of two levels of the texel grid, coarse cells of 32 x 32 texels, split
// into fine cells of B x B texels where the lobe is (the coarse cells that
// the lobe's cone reaches); then
//   cell c:         Q_c proportional to P_c (g_c + phi_c),  P_c = sum_{s in c} P_s,
//                   g = the mean over RGB of f cos, g_c its value at the
//                   cell's probability-weighted mean direction d_c and
//                   phi_c the defensive floor (both below)
//   texel s in c:   P_s / P_c (rows of the cell by their mass, then columns)
//   point in s:     as EnvDistribution (sampleInTexel)
// so the density per solid angle of l in texel s of cell c is the env's
// in-texel density for the texel probability Q_c P_s / P_c. Where f cos is
// nearly constant over a cell (B small against the lobe near it, coarse
// cells in its smooth tail) f L / p is nearly Y-normalised L times a
// constant: the variance left is the BRDF's variation inside cells and the
// colour of L.
//
// g_c (fine cells: g at d_c; coarse cells: the largest of g at d_c and at
// the points of the cell's cone nearest the lobe's axis and nearest n) can
// undersell part of a cell, so every cell reaching above the horizon also
// gets a defensive floor phi_c = kProductDefensive g-bar (g-bar the P-weighted
// mean g above the horizon; Hesterberg 1995). Cells wholly below the
// horizon weigh 0, so the product technique alone does not cover the
// integrand everywhere; BRDF sampling does (its density is > 0 wherever
// f cos > 0), and the two are combined by multi-sample MIS (Veach 1997,
// eq. 9.3): with n_p product and n_b BRDF points,
//   Lo ~ sum_t 1/n_t sum_i w_t(l_ti) f cos L / p_t(l_ti),
//   w_t = misWeight(n_t p_t, n_o p_o),
// unbiased because w_p + w_b = 1 wherever f cos L != 0 and p_b > 0 there.
// A query whose lobe sees no environment mass (sum_c = 0) or an estimate of
// one point uses BRDF sampling alone (w_b = 1).
//
// B: the largest power of two with B texels <= lobe width / 8 (texel
// angle sqrt(4 pi / (W H)); width pi/2 lambert, 1/sqrt(e + 1) phong, 2.6
// alpha ggx), in [1, 16], and at least the B that keeps the cells under
// 2^19. The lobe's cone (where the fine cells are): lambert the hemisphere
// of n; phong the angle from r where (r.l)^e = 1e-2; ggx 2 atan(4 alpha) +
// 0.02 around r (D falls to 1/289 of its peak at tan(theta_h) = 4 alpha);
// beyond it the coarse cells carry the lobe's tail. The shares
// (kProductBrdfShare, kProductDefensive), the divisor 8 and the cones were
// chosen on forest, interior and courtyard at 512-1024 samples
// (docs/performance.md).
#include <algorithm>
#include <cmath>
#include <vector>

#include "ibl/integrate.h"
#include "integrate_internal.h"
#include "maps.h"
#include "parallel.h"

namespace ibl::detail {

namespace {

constexpr int kMaxProductCells = 1 << 19;

// A cone around dir holding every texel centre of the cell, widened by the
// largest texel's sqrt(Omega) (a texel reaches about that far past its centre).
void cellCone(const std::vector<dvec3>& dirs, double reach, const dvec3& dir, double& cosR, double& sinR) {
    double minCos = 1.0;
    for (const dvec3& w : dirs) minCos = std::min(minCos, glm::dot(w, dir));
    const double r = std::min(kPi, safeAcos(minCos) + reach);
    cosR = std::cos(r);
    sinR = std::sin(r);
}

}  // namespace

CellLevel buildCellLevel(const EnvDistribution& env, const LayoutMap& map, int block, const ExecOptions& exec) {
    CellLevel L;
    const int W = env.width(), H = env.height();
    L.block = block;
    L.cw = (W + block - 1) / block;
    L.ch = (H + block - 1) / block;
    const std::size_t cells = static_cast<std::size_t>(L.cw) * L.ch;
    L.prob.assign(cells, 0.0);
    L.dir.assign(cells, dvec3(0, 0, 1));
    L.cosR.assign(cells, -1.0);
    L.sinR.assign(cells, 0.0);
    L.rowProb.assign(static_cast<std::size_t>(H) * L.cw, 0.0);
    detail::parallelRows(L.ch, double(block) * W * 4.0, exec, [&](int b, int e) {
        std::vector<dvec3> dirs;
        for (int cj = b; cj < e; ++cj)
            for (int ci = 0; ci < L.cw; ++ci) {
                const std::size_t c = static_cast<std::size_t>(cj) * L.cw + ci;
                dvec3 mean(0.0);
                double reach = 0.0, prob = 0.0;
                dirs.clear();
                for (int j = cj * block; j < std::min(H, (cj + 1) * block); ++j) {
                    double row = 0.0;
                    for (int i = ci * block; i < std::min(W, (ci + 1) * block); ++i) {
                        const double p = env.texelProbability(i, j);
                        row += p;
                        dvec3 w;
                        const double sr = map.texelSolidAngle(i, j);
                        if (sr <= 0.0 || !map.texelDirection(i, j, w)) continue;
                        w = normalizeSafe(w);
                        dirs.push_back(w);
                        mean += p * w;
                        reach = std::max(reach, std::sqrt(sr));
                    }
                    L.rowProb[static_cast<std::size_t>(j) * L.cw + ci] = row;
                    prob += row;
                }
                L.prob[c] = prob;
                if (dirs.empty()) continue;
                if (!(glm::dot(mean, mean) > 0.0)) {  // no mass: the geometric mean
                    for (const dvec3& w : dirs) mean += w;
                }
                L.dir[c] = normalizeSafe(mean);
                cellCone(dirs, reach, L.dir[c], L.cosR[c], L.sinR[c]);
            }
    });
    return L;
}

int productLevel(const Brdf& brdf, int width, int height) {
    const double texel = std::sqrt(4.0 * kPi / (double(width) * height));
    double lobe = kPi / 2;
    switch (brdf.kind) {
        case BrdfKind::lambert: break;
        case BrdfKind::phong: lobe = 1.0 / std::sqrt(brdf.exponent + 1.0); break;
        case BrdfKind::ggx: lobe = 2.6 * brdf.alpha(); break;
    }
    const int maxLevel = kProductCoarseLog2 - 1;  // the fine cells are finer than the coarse ones
    int k = 0;
    while (k < maxLevel && double(2 << k) * texel <= lobe / 8.0) ++k;
    auto cells = [&](int b) { return double((width + (1 << b) - 1) >> b) * ((height + (1 << b) - 1) >> b); };
    while (k < maxLevel && cells(k) > kMaxProductCells) ++k;
    return k;
}

LobeCone lobeCone(const Brdf& b, const QueryCtx& q) {
    LobeCone lobe;
    double theta = kPi / 2;
    lobe.axis = q.n;
    switch (b.kind) {
        case BrdfKind::lambert: break;
        case BrdfKind::phong:
            lobe.axis = q.r;
            theta = b.exponent > 0.0 ? safeAcos(std::exp(std::log(1e-2) / b.exponent)) : kPi / 2;
            break;
        case BrdfKind::ggx:
            lobe.axis = q.r;
            theta = 2.0 * std::atan(4.0 * b.alpha()) + 0.02;
            break;
    }
    theta = std::min(theta, kPi);
    lobe.cosMax = std::cos(theta);
    lobe.sinMax = std::sin(theta);
    return lobe;
}

ScalarLobe::ScalarLobe(const Brdf& b, const QueryCtx& q)
    : kind(b.kind), n(q.n), r(q.r), frame(q.frame), vLocal(q.vLocal), exponent(b.exponent) {
    tint = b.kind == BrdfKind::ggx ? b.f0 : b.albedo;
    meanTint = (tint[0] + tint[1] + tint[2]) / 3.0;
    switch (b.kind) {
        case BrdfKind::lambert: scale = 1.0 / kPi; break;
        case BrdfKind::phong: scale = (b.exponent + 2.0) / kTwoPi; break;
        case BrdfKind::ggx:
            a2 = b.alpha() * b.alpha();
            lambdaV = ggxLambda(q.vLocal, b.alpha());
            scale = 1.0 / (4.0 * q.nv);
            break;
    }
}

// The cut of the two-level pyramid: a coarse cell the lobe's cone reaches is
// split into its fine cells, every other coarse cell is one entry. Entries
// with Q > 0 in raster order of the coarse cells (then of the fine cells
// inside each); a coarse entry is stored as -(index + 1). Two passes over
// the entries: P_c g_c and the mass above the horizon give the floor, then
// the weights.
ProductDistribution::ProductDistribution(const ProductInputs& in, const QueryCtx& q, ProductBuffers& buf)
    : in_(in), q_(q), lobe_(lobeCone(*in.brdf, q)), g_(*in.brdf, q), cells_(buf.cells), cdf_(buf.cdf),
      weights_(buf.weights), coarseWeight_(buf.coarse) {
    buf.cells.clear();
    buf.weights.clear();
    buf.reach.clear();
    const CellLevel& C = *in.coarse;
    buf.coarse.assign(C.prob.size(), 0.0);
    const CellLevel& F = *in.fine;
    const int per = C.block / F.block;
    double sumG = 0.0, sumMass = 0.0;
    auto add = [&](int entry, const CellLevel& L, int c, bool coarse) {
        const bool up = aboveHorizon(L, c);
        const double g = cellG(L, c, coarse);
        if (!up && !(g > 0.0)) return;
        buf.cells.push_back(entry);
        buf.weights.push_back(g);
        buf.reach.push_back(up ? 1 : 0);
        sumG += L.prob[c] * g;
        sumMass += up ? L.prob[c] : 0.0;
    };
    for (int cj = 0; cj < C.ch; ++cj)
        for (int ci = 0; ci < C.cw; ++ci) {
            const int c = cj * C.cw + ci;
            if (!(C.prob[c] > 0.0)) continue;
            if (!split(c)) {
                add(-(c + 1), C, c, true);
                continue;
            }
            buf.coarse[c] = -1.0;
            for (int fj = cj * per; fj < std::min(F.ch, (cj + 1) * per); ++fj)
                for (int fi = ci * per; fi < std::min(F.cw, (ci + 1) * per); ++fi) {
                    const int f = fj * F.cw + fi;
                    if (F.prob[f] > 0.0) add(f, F, f, false);
                }
        }
    floor_ = sumMass > 0.0 ? kProductDefensive * sumG / sumMass : 0.0;
    buf.cdf.resize(buf.cells.size());
    double sum = 0.0;
    std::size_t out = 0;
    for (std::size_t k = 0; k < buf.cells.size(); ++k) {
        const int e = buf.cells[k];
        const CellLevel& L = e < 0 ? C : F;
        const int c = e < 0 ? -e - 1 : e;
        const double w = L.prob[c] * (buf.weights[k] + (buf.reach[k] ? floor_ : 0.0));  // = weight(L, c, e < 0)
        if (!(w > 0.0)) continue;
        sum += w;
        if (e < 0) buf.coarse[c] = w;
        buf.cells[out] = e;
        buf.weights[out] = w;
        buf.cdf[out++] = sum;
    }
    buf.cells.resize(out);
    buf.weights.resize(out);
    buf.cdf.resize(out);
    total_ = sumG > 0.0 ? sum : 0.0;  // no BRDF weight anywhere: the technique is empty
}

bool ProductDistribution::split(int c) const {
    const CellLevel& C = *in_.coarse;
    return in_.fine->block < C.block && lobe_.reaches(C.dir[c], C.cosR[c], C.sinR[c]);
}

// A cell's cone reaches above the horizon of n: angle(n, d) < pi/2 + R.
bool ProductDistribution::aboveHorizon(const CellLevel& L, int c) const {
    return L.cosR[c] <= 0.0 || glm::dot(q_.n, L.dir[c]) > -L.sinR[c];
}

// g_c: a fine cell, g at d_c (B is small against the lobe); a coarse cell,
// the largest of g at d_c and at the points of its cone nearest the lobe's
// axis and nearest n (a coarse cell can straddle the peak or the horizon,
// where g(d_c) would undersell it).
double ProductDistribution::cellG(const CellLevel& L, int c, bool coarse) const {
    const dvec3& d = L.dir[c];
    double g = g_(d);
    if (!coarse) return g;
    auto toward = [&](const dvec3& a) {
        const double ct = std::clamp(glm::dot(d, a), -1.0, 1.0), st = std::sqrt(1.0 - ct * ct);
        if (L.cosR[c] <= ct || st < 1e-9) return a;  // a is inside the cone
        return normalizeSafe((st * L.cosR[c] - ct * L.sinR[c]) / st * d + L.sinR[c] / st * a);
    };
    g = std::max(g, g_(toward(lobe_.axis)));
    if (lobe_.axis != q_.n) g = std::max(g, g_(toward(q_.n)));
    return g;
}

// P_c (g_c + floor) above the horizon, P_c g_c below.
double ProductDistribution::weight(const CellLevel& L, int c, bool coarse) const {
    if (!(L.prob[c] > 0.0)) return 0.0;
    return L.prob[c] * (cellG(L, c, coarse) + (aboveHorizon(L, c) ? floor_ : 0.0));
}

dvec3 ProductDistribution::sample(const dvec2& u, double& pdf, int& i, int& j) const {
    const double tx = std::clamp(u.x, 0.0, 1.0) * total_;
    std::size_t k = static_cast<std::size_t>(std::upper_bound(cdf_.begin(), cdf_.end(), tx) - cdf_.begin());
    k = std::min(k, cells_.size() - 1);
    const double lo = k > 0 ? cdf_[k - 1] : 0.0, wc = weights_[k];  // as pdf() computes it
    const double ux = std::clamp((tx - lo) / (cdf_[k] - lo), 0.0, 1.0);
    const bool coarse = cells_[k] < 0;
    const CellLevel& L = coarse ? *in_.coarse : *in_.fine;
    const int c = coarse ? -cells_[k] - 1 : cells_[k], ci = c % L.cw, cj = c / L.cw;
    const int W = in_.env->width(), H = in_.env->height(), B = L.block;
    // the row: by its part of the cell's mass
    const int j0 = cj * B, j1 = std::min(H, j0 + B);
    double t = ux * L.prob[c], run = 0.0;
    j = -1;
    for (int r = j0; r < j1; ++r) {
        const double p = L.rowProb[static_cast<std::size_t>(r) * L.cw + ci];
        if (!(p > 0.0)) continue;
        j = r;
        if (t < run + p) break;
        run += p;
    }
    const double pj = L.rowProb[static_cast<std::size_t>(j) * L.cw + ci];
    const double fv = std::clamp((t - run) / pj, 0.0, 1.0 - 1e-16);
    // the column: by the texel's part of the row
    const int i0 = ci * B, i1 = std::min(W, i0 + B);
    t = std::clamp(u.y, 0.0, 1.0) * pj;
    run = 0.0;
    i = -1;
    for (int col = i0; col < i1; ++col) {
        const double p = in_.env->texelProbability(col, j);
        if (!(p > 0.0)) continue;
        i = col;
        if (t < run + p) break;
        run += p;
    }
    const double ps = in_.env->texelProbability(i, j);
    const double fu = std::clamp((t - run) / ps, 0.0, 1.0 - 1e-16);
    const EnvDistribution::Sample s = in_.env->sampleInTexel(i, j, {fu, fv}, wc / total_ * ps / L.prob[c]);
    pdf = s.pdf;
    return s.w;
}

// 0 in the cells it never picks.
double ProductDistribution::pdf(const EnvDistribution::Located& at) const {
    if (!(total_ > 0.0)) return 0.0;
    const int c = in_.coarse->cellOf(at.i, at.j);
    const double wc = coarseWeight_[c];
    const CellLevel& L = wc < 0.0 ? *in_.fine : *in_.coarse;
    const int e = wc < 0.0 ? in_.fine->cellOf(at.i, at.j) : c;
    const double w = wc < 0.0 ? weight(L, e, false) : wc;
    if (!(w > 0.0)) return 0.0;
    return in_.env->densityAt(at, w / total_ * in_.env->texelProbability(at.i, at.j) / L.prob[e]);
}

double ProductDistribution::pdf(const dvec3& l) const {
    const std::optional<EnvDistribution::Located> at = in_.env->locate(l);
    return at ? pdf(*at) : 0.0;
}

namespace {

// One estimate with n points: n_b = max(1, round(n kProductBrdfShare)) BRDF points (all n when
// the product technique is empty or n = 1), the rest product points.
McEstimate productOnce(const ProductInputs& in, const QueryCtx& q, const ProductDistribution& dist,
                       const ScalarLobe& f, int n, std::uint64_t streamBase, std::vector<dvec2>& buf) {
    const IntegrateOptions& opt = *in.opt;
    int nb = std::max(1, static_cast<int>(std::lround(n * kProductBrdfShare)));
    if (!(dist.total() > 0.0) || n < 2) nb = n;
    const int np = n - nb;
    // one sample: f cos L / pdf times its MIS weight (texel (i, j) holds L)
    auto shade = [&](const dvec3& l, int i, int j, double pdf, double otherPdf, int nThis, int nOther, Moments& m) {
        if (!(pdf > 0.0) || !std::isfinite(pdf)) return;
        const Rgb fc = f.rgb(l);
        if (fc[0] == 0.0 && fc[1] == 0.0 && fc[2] == 0.0) return;
        const float* L = in.img->at(i, j);
        if (L[0] == 0.0f && L[1] == 0.0f && L[2] == 0.0f) return;  // no light: no shadow ray either
        const double vis = opt.visibility ? opt.visibility(q.index, l) : 1.0;
        if (vis == 0.0) return;
        const double w = (nOther > 0 ? misWeight(opt.heuristic, nThis * pdf, nOther * otherPdf) : 1.0) / pdf * vis;
        m.add({L[0] * fc[0] * w, L[1] * fc[1] * w, L[2] * fc[2] * w});
    };
    McEstimate e;
    Moments mb, mp;
    mb.n = nb;
    mp.n = np;
    const dvec2* pts = techniquePoints(opt, streamBase, 0, nb, buf);
    for (int k = 0; k < nb; ++k) {
        double pdf = 0.0;
        const dvec3 l = sampleBrdf(*in.brdf, q, pts[k], pdf);
        const std::optional<EnvDistribution::Located> at = in.env->locate(l);
        if (!at) continue;
        shade(at->w, at->i, at->j, pdf, np > 0 ? dist.pdf(*at) : 0.0, nb, np, mb);
    }
    e.add(mb);
    if (np == 0) return e;
    pts = techniquePoints(opt, streamBase, 1, np, buf);
    for (int k = 0; k < np; ++k) {
        double pdf = 0.0;
        int i = 0, j = 0;
        const dvec3 l = dist.sample(pts[k], pdf, i, j);
        shade(l, i, j, pdf, pdf > 0.0 ? brdfPdf(*in.brdf, q, l) : 0.0, np, nb, mp);
    }
    e.add(mp);
    return e;
}

}  // namespace

QueryResult productQuery(const ProductInputs& in, const QueryCtx& q) {
    thread_local std::vector<dvec2> buf;
    thread_local ProductBuffers buffers;
    const ProductDistribution dist(in, q, buffers);
    const ScalarLobe f(*in.brdf, q);
    return replicatedEstimate(*in.opt, q.index,
                              [&](int n, std::uint64_t base) { return productOnce(in, q, dist, f, n, base, buf); });
}

}  // namespace ibl::detail
