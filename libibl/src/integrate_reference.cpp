// The reference quadrature of integrate.h: the exhaustive texel sum of
// L(l) f(l, v) (n.l) Omega over the probe's texel table, with texels wider
// than the BRDF lobe refined into sub-texels (integrate_internal.h).
#include <algorithm>
#include <cmath>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "integrate_internal.h"
#include "parallel.h"

namespace ibl::detail {
namespace {

constexpr std::size_t kRefBlock = 4096;

// The quadrature weight of one direction l without L: w0, and for ggx also
// w1 = w0 (1 - v.h)^5 (the Schlick part); combineSums applies rho, F0 and
// the constant factors. lambert max(0, n.l); phong (r.l)^e (n.l);
// ggx D G2 / (4 n.v) for n.l > 0 with unnormalised h = v + l:
// D = a^2 |h|^4 / (pi (|n x h|^2 + a^2 (n.h)^2)^2), Lambda(l) from
// tan^2 = (1 - nl^2) / nl^2.
struct LobeWeight {
    BrdfKind kind;
    double nx, ny, nz, rx, ry, rz, vx, vy, vz, e = 0, a2 = 0, k0 = 0, lamV = 0;
    LobeWeight(const Brdf& brdf, const QueryCtx& q)
        : kind(brdf.kind), nx(q.n.x), ny(q.n.y), nz(q.n.z), rx(q.r.x), ry(q.r.y), rz(q.r.z), vx(q.v.x), vy(q.v.y),
          vz(q.v.z) {
        e = brdf.exponent;
        const double a = brdf.alpha();
        a2 = a * a;
        k0 = a2 / (kPi * 4.0 * q.nv);
        if (kind == BrdfKind::ggx) lamV = ggxLambda(q.vLocal, a);
    }
    void operator()(double lx, double ly, double lz, double& w0, double& w1) const {
        w0 = w1 = 0.0;
        const double nl = nx * lx + ny * ly + nz * lz;
        if (nl <= 0.0) return;
        if (kind == BrdfKind::lambert) {
            w0 = nl;
            return;
        }
        if (kind == BrdfKind::phong) {
            const double rl = rx * lx + ry * ly + rz * lz;
            if (rl > 0.0) w0 = std::pow(rl, e) * nl;
            return;
        }
        const double hx = vx + lx, hy = vy + ly, hz = vz + lz;
        const double nh = nx * hx + ny * hy + nz * hz;
        if (nh <= 0.0) return;
        const double cx = ny * hz - nz * hy, cy = nz * hx - nx * hz, cz = nx * hy - ny * hx;
        const double s2 = cx * cx + cy * cy + cz * cz;
        const double h2 = hx * hx + hy * hy + hz * hz;
        const double den = s2 + a2 * nh * nh;
        const double d = k0 * h2 * h2 / (den * den);  // D / (4 n.v)
        const double tan2 = std::max(0.0, 1.0 - nl * nl) / (nl * nl);
        const double lamL = 0.5 * (std::sqrt(1.0 + a2 * tan2) - 1.0);
        w0 = d / (1.0 + lamV + lamL);
        const double vh = std::clamp((vx * hx + vy * hy + vz * hz) / std::sqrt(h2), 0.0, 1.0);
        const double m = 1.0 - vh, m2 = m * m;
        w1 = w0 * m2 * m2 * m;
    }
};

// Sums over texels [b, e) of L Omega times the weights, and the largest w0.
struct RefSums {
    double s[2][3] = {{0, 0, 0}, {0, 0, 0}};
    double maxWeight = 0.0;
};

RefSums referenceBlock(const TexelTable& t, std::size_t b, std::size_t e, const LobeWeight& lw) {
    RefSums out;
    const double* X = t.x.data();
    const double* Y = t.y.data();
    const double* Z = t.z.data();
    const double* R = t.r.data();
    const double* G = t.g.data();
    const double* B = t.b.data();
    double a0 = 0, a1 = 0, a2 = 0, f0 = 0, f1 = 0, f2 = 0, mx = 0;
    for (std::size_t k = b; k < e; ++k) {
        double w0, w1;
        lw(X[k], Y[k], Z[k], w0, w1);
        a0 += w0 * R[k], a1 += w0 * G[k], a2 += w0 * B[k];
        f0 += w1 * R[k], f1 += w1 * G[k], f2 += w1 * B[k];
        mx = std::max(mx, w0);
    }
    out.s[0][0] = a0, out.s[0][1] = a1, out.s[0][2] = a2;
    out.s[1][0] = f0, out.s[1][1] = f1, out.s[1][2] = f2;
    out.maxWeight = mx;
    return out;
}

Rgb combineSums(const RefSums& tot, const Brdf& brdf) {
    Rgb out;
    for (int c = 0; c < 3; ++c) {
        switch (brdf.kind) {
            case BrdfKind::lambert: out[c] = brdf.albedo[c] / kPi * tot.s[0][c]; break;
            case BrdfKind::phong: out[c] = brdf.albedo[c] * (brdf.exponent + 2.0) / kTwoPi * tot.s[0][c]; break;
            case BrdfKind::ggx: out[c] = brdf.f0[c] * tot.s[0][c] + (1.0 - brdf.f0[c]) * tot.s[1][c]; break;
        }
    }
    return out;
}

}  // namespace

// Serial sum over a small table (the texels of a cap).
Rgb referenceSum(const TexelTable& t, const Brdf& brdf, const QueryCtx& q) {
    return combineSums(referenceBlock(t, 0, t.size(), LobeWeight(brdf, q)), brdf);
}

namespace {

// Sub-samples per texel side for a lobe of angular width `width` (integrate.h).
int refineCount(double texelLen, double width) {
    if (!(width > 0.0)) return 1;
    return std::clamp(static_cast<int>(std::ceil(kReferenceSubPerWidth * texelLen / width)), 1, kReferenceMaxSub);
}

}  // namespace

// The whole table: fixed blocks of kRefBlock texels summed in parallel, then
// added in block order (the result does not depend on the thread count).
// Narrow lobes then replace the midpoint term of every texel whose weight is
// >= kReferenceCandidate of the largest by the s x s sub-sampled integral of the
// weight over the texel (integrate.h, "reference").
Rgb referenceQuery(const TexelTable& t, const LayoutMap& map, const Brdf& brdf, const QueryCtx& q) {
    const LobeWeight lw(brdf, q);
    const std::size_t blocks = (t.size() + kRefBlock - 1) / kRefBlock;
    std::vector<RefSums> sums(blocks);
    auto blockRange = [&](std::size_t k) { return std::make_pair(k * kRefBlock, std::min(t.size(), (k + 1) * kRefBlock)); };
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, blocks, 1), [&](const tbb::blocked_range<std::size_t>& r) {
        for (std::size_t k = r.begin(); k < r.end(); ++k) {
            auto [b, e] = blockRange(k);
            sums[k] = referenceBlock(t, b, e, lw);
        }
    });
    RefSums tot;
    for (const RefSums& s : sums) {
        for (int a = 0; a < 2; ++a)
            for (int c = 0; c < 3; ++c) tot.s[a][c] += s.s[a][c];
        tot.maxWeight = std::max(tot.maxWeight, s.maxWeight);
    }
    const double width = referenceLobeWidth(brdf, q.nv);
    if (brdf.kind != BrdfKind::lambert && refineCount(t.maxTexelLen, width) > 1 && tot.maxWeight > 0.0) {
        const double cut = kReferenceCandidate * tot.maxWeight;
        std::vector<std::vector<std::size_t>> cand(blocks);
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, blocks, 1), [&](const tbb::blocked_range<std::size_t>& r) {
            for (std::size_t k = r.begin(); k < r.end(); ++k) {
                if (sums[k].maxWeight < cut) continue;
                auto [b, e] = blockRange(k);
                for (std::size_t m = b; m < e; ++m) {
                    double w0, w1;
                    lw(t.x[m], t.y[m], t.z[m], w0, w1);
                    if (w0 >= cut && refineCount(std::sqrt(t.sr[m]), width) > 1) cand[k].push_back(m);
                }
            }
        });
        std::vector<std::size_t> all;
        for (const auto& c : cand) all.insert(all.end(), c.begin(), c.end());
        std::vector<RefSums> delta(all.size());
        const double W = map.width(), H = map.height();
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, all.size(), 1), [&](const tbb::blocked_range<std::size_t>& r) {
            for (std::size_t k = r.begin(); k < r.end(); ++k) {
                const std::size_t m = all[k];
                const int n = refineCount(std::sqrt(t.sr[m]), width);
                double sw0 = 0.0, sw1 = 0.0, sj = 0.0;
                for (int b = 0; b < n; ++b)
                    for (int a = 0; a < n; ++a) {
                        const double u = (t.i[m] + (a + 0.5) / n) / W, v = (t.j[m] + (b + 0.5) / n) / H;
                        dvec3 w;
                        if (!map.toDirection(u, v, w)) continue;
                        const double jac = map.jacobian(u, v);
                        double w0, w1;
                        lw(w.x, w.y, w.z, w0, w1);
                        sw0 += jac * w0, sw1 += jac * w1, sj += jac;
                    }
                if (!(sj > 0.0)) continue;
                double c0, c1;
                lw(t.x[m], t.y[m], t.z[m], c0, c1);
                const double d0 = sw0 / sj - c0, d1 = sw1 / sj - c1;  // refined minus midpoint weight
                const double L[3] = {t.r[m], t.g[m], t.b[m]};
                for (int c = 0; c < 3; ++c) {
                    delta[k].s[0][c] = d0 * L[c];
                    delta[k].s[1][c] = d1 * L[c];
                }
            }
        });
        for (const RefSums& d : delta)
            for (int a = 0; a < 2; ++a)
                for (int c = 0; c < 3; ++c) tot.s[a][c] += d.s[a][c];
    }
    return combineSums(tot, brdf);
}

}  // namespace ibl::detail
