// Private to the integrators (integrate.cpp, integrate_reference.cpp,
// integrate_product.cpp): the probe's texel table, a query's frame, the
// exhaustive reference quadrature over the table, the BRDF sampling
// technique, the replicated Monte Carlo estimate and the product sampler's
// cell tables.
#pragma once
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include "ibl/integrate.h"
#include "ibl/sampling.h"
#include "maps.h"

namespace ibl::detail {

// Every valid texel with a non-zero value: centre direction and L * Omega, SoA.
inline constexpr int kTexelTableBytes = 7 * sizeof(double) + 2 * sizeof(int);  // per entry

struct TexelTable {
    std::vector<double> x, y, z, r, g, b;  // centre direction, L * Omega
    std::vector<double> sr;                // Omega
    std::vector<int> i, j;                 // the texel
    double maxTexelLen = 0.0;              // largest sqrt(Omega)
    std::size_t size() const { return x.size(); }
};

// A query normalised, with its frames.
struct QueryCtx {
    std::size_t index = 0;  // in the queries of the run (IntegrateOptions::visibility)
    dvec3 n, v, r;
    double nv = 1.0;
    Frame frame;   // around n
    Frame rFrame;  // around r (phong)
    dvec3 vLocal;  // v in frame
};

QueryCtx makeCtx(const Query& q);

// The reference quadrature (integrate.h "reference"): every texel of the
// table, weighted by the BRDF lobe; referenceQuery also refines texels
// wider than the lobe allows (kReferenceSubPerWidth), referenceSum does not
// (the sun caps' own texels).
Rgb referenceSum(const TexelTable& t, const Brdf& brdf, const QueryCtx& q);
Rgb referenceQuery(const TexelTable& t, const LayoutMap& map, const Brdf& brdf, const QueryCtx& q);

// ------------------------------------------------------------------ Monte Carlo
inline std::uint64_t mix64(std::uint64_t z) {
    z += 0x9e3779b97f4a7c15ULL;
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
}

// The probe's value at w: the texel that contains it (integrate.h: L is piecewise constant).
inline Rgb texelValue(const Image& img, const LayoutMap& map, const dvec3& w) {
    const dvec2 uv = map.toUv(w);
    const int W = img.width, H = img.height;
    const int i = std::clamp(static_cast<int>(uv.x * W), 0, W - 1);
    const int j = std::clamp(static_cast<int>(uv.y * H), 0, H - 1);
    const float* p = img.at(i, j);
    return {p[0], p[1], p[2]};
}

// The BRDF technique of integrate.h ("brdf"): lambert cosine, phong the lobe
// around r, ggx visible normals. pdf per unit solid angle; a sample with
// pdf 0 is wasted (zero).
dvec3 sampleBrdf(const Brdf& b, const QueryCtx& q, const dvec2& u, double& pdf);
double brdfPdf(const Brdf& b, const QueryCtx& q, const dvec3& l);

// Sums of one technique's weighted samples y: mean and variance of the mean.
struct Moments {
    double sum[3] = {0, 0, 0}, sq[3] = {0, 0, 0};
    int n = 0;
    void add(const Rgb& y) {
        for (int c = 0; c < 3; ++c) {
            sum[c] += y[c];
            sq[c] += y[c] * y[c];
        }
    }
    double mean(int c) const { return n > 0 ? sum[c] / n : 0.0; }
    double varOfMean(int c) const {
        if (n < 2) return std::numeric_limits<double>::quiet_NaN();  // unknown, not 0
        const double m = sum[c] / n;
        return std::max(0.0, (sq[c] - n * m * m) / (double(n) * (n - 1)));
    }
};

// One estimate (one replicate): the techniques' means added, and their
// variances of the mean added (independent point sets).
struct McEstimate {
    Rgb value{0, 0, 0};
    Rgb varOfMean{0, 0, 0};
    void add(const Moments& m) {
        for (int c = 0; c < 3; ++c) {
            value[c] += m.mean(c);
            varOfMean[c] += m.varOfMean(c);
        }
    }
};

// The estimate of a query and its standard error (integrate.h "Samplers"):
// random, one estimate of `samples` points and its sample variance; sobol,
// R = min(replicates, samples) independently scrambled replicates and their
// spread. once(n, streamBase) is one estimate with n points whose point sets
// are keyed by streamBase.
template <class Once>
QueryResult replicatedEstimate(const IntegrateOptions& opt, std::size_t queryIndex, Once&& once) {
    QueryResult r;
    const std::uint64_t base = mix64(queryIndex) * 64;
    if (opt.sampler == SamplerKind::random) {
        const McEstimate e = once(opt.samples, base);
        for (int c = 0; c < 3; ++c) {
            r.value[c] = e.value[c];
            r.stderror[c] = std::sqrt(e.varOfMean[c]);
        }
        return r;
    }
    const int R = std::min(opt.replicates, opt.samples);
    double sum[3] = {0, 0, 0}, sq[3] = {0, 0, 0};
    for (int k = 0; k < R; ++k) {
        const int n = opt.samples / R + (k < opt.samples % R ? 1 : 0);
        const McEstimate e = once(n, base + 1 + k);
        for (int c = 0; c < 3; ++c) {
            sum[c] += e.value[c];
            sq[c] += e.value[c] * e.value[c];
        }
    }
    for (int c = 0; c < 3; ++c) {
        const double m = sum[c] / R;
        r.value[c] = m;
        r.stderror[c] = R > 1 ? std::sqrt(std::max(0.0, (sq[c] - R * m * m) / (double(R) * (R - 1))))
                              : std::numeric_limits<double>::quiet_NaN();  // one replicate: unknown
    }
    return r;
}

// The point set of technique `tech` of one estimate (streamBase as above).
inline const dvec2* techniquePoints(const IntegrateOptions& opt, std::uint64_t streamBase, std::uint32_t tech, int n,
                                    std::vector<dvec2>& buf) {
    buf.resize(static_cast<std::size_t>(std::max(n, 1)));
    generatePoints2D(opt.sampler, opt.seed, static_cast<std::uint32_t>(mix64(streamBase * 4 + tech)), n, buf.data());
    return buf.data();
}


// ------------------------------------------------------------------ product sampling
// The cells of the product sampler (integrate.h "product"): the probe's
// texel grid cut into blocks of B x B texels (B a power of two), each with
// the environment distribution's probability mass and a cone that holds its
// texels. Built once per probe, per B, from the EnvDistribution of the
// texels the Monte Carlo part sees.
inline constexpr int kProductCoarseLog2 = 5;  // the coarse cells, 32 x 32 texels, cull the fine ones
inline constexpr int kProductLevels = kProductCoarseLog2 + 1;  // B = 1 .. 32
inline constexpr double kProductBrdfShare = 0.15;  // of an estimate's points, for BRDF sampling
// The defensive floor (Hesterberg 1995): every cell reaching above the
// horizon gets P_c times this fraction of the mean g above the horizon.
inline constexpr double kProductDefensive = 0.03;
struct CellLevel {
    int block = 1;       // B
    int cw = 0, ch = 0;  // cells across and down
    std::vector<double> prob;        // per cell: sum of EnvDistribution::texelProbability over its texels
    std::vector<dvec3> dir;          // per cell: the probability-weighted mean texel direction, normalised
    std::vector<double> cosR, sinR;  // per cell: radius R of a cone around dir holding its texels
    std::vector<double> rowProb;     // per (texel row j, cell column ci), j * cw + ci: that row's part of prob
    int cellOf(int i, int j) const { return (j / block) * cw + i / block; }
};
CellLevel buildCellLevel(const EnvDistribution& env, const LayoutMap& map, int block, const ExecOptions& exec);
// log2 of the product sampler's B for a BRDF on a W x H probe (integrate.h "product").
int productLevel(const Brdf& brdf, int width, int height);

// One query of the product method: `fine` at productLevel, `coarse` at kProductCoarseLog2.
struct ProductInputs {
    const Image* img = nullptr;  // what the Monte Carlo part integrates
    const LayoutMap* map = nullptr;
    const EnvDistribution* env = nullptr;
    const CellLevel* fine = nullptr;
    const CellLevel* coarse = nullptr;
    const Brdf* brdf = nullptr;
    const IntegrateOptions* opt = nullptr;
};
QueryResult productQuery(const ProductInputs& in, const QueryCtx& q);

// The lobe's cone around its axis: the coarse cells it reaches are split into fine cells.
struct LobeCone {
    dvec3 axis{0, 0, 1};
    double cosMax = -1.0, sinMax = 0.0;  // the cone's half-angle theta
    // a cell of radius R around d can reach the cone: angle(axis, d) <= theta + R
    bool reaches(const dvec3& d, double cosR, double sinR) const {
        if (cosR <= -cosMax) return true;  // theta + R >= pi
        return glm::dot(axis, d) >= cosMax * cosR - sinMax * sinR;
    }
};
LobeCone lobeCone(const Brdf& b, const QueryCtx& q);

// f cos of the query averaged over RGB (brdfEvalCos's formulas with the
// mean albedo / F0): the product sampler's cell weight g, evaluated per
// cell, so its per-query constants (frame, Lambda(v)) are computed once.
struct ScalarLobe {
    BrdfKind kind = BrdfKind::lambert;
    dvec3 n{0, 0, 1}, r{0, 0, 1};
    Frame frame;
    dvec3 vLocal{0, 0, 1};
    double scale = 0.0;  // lambert 1/pi; phong (e+2)/(2 pi); ggx 1/(4 n.v)
    double exponent = 0.0, a2 = 0.0, lambdaV = 0.0;
    Rgb tint{0, 0, 0};   // lambert and phong rho, ggx F0
    double meanTint = 0.0;
    ScalarLobe(const Brdf& b, const QueryCtx& q);
    // f cos without its colour: f cos = base (tint) for lambert and phong,
    // base (F0 + (1 - F0) s) for ggx, s = (1 - v.h)^5 (0 for the others).
    double base(const dvec3& l, double& s) const {
        s = 0.0;
        const double nl = glm::dot(n, l);
        if (!(nl > 0.0)) return 0.0;
        switch (kind) {
            case BrdfKind::lambert: return scale * nl;
            case BrdfKind::phong: {
                const double rl = glm::dot(r, l);
                return rl > 0.0 ? scale * std::exp(exponent * std::log(rl)) * nl : 0.0;
            }
            case BrdfKind::ggx: {
                const dvec3 ll = frame.toLocal(l), h = vLocal + ll;
                const double xy2 = h.x * h.x + h.y * h.y, z2 = h.z * h.z, d = xy2 + a2 * z2;
                if (!(h.z > 0.0) || !(d > 0.0) || !(ll.z > 0.0)) return 0.0;
                const double q = (xy2 + z2) / d;
                const double t2 = (ll.x * ll.x + ll.y * ll.y) / (ll.z * ll.z) * a2;
                const double lambdaL = t2 / (2.0 * (1.0 + std::sqrt(1.0 + t2)));
                const double vh = std::clamp(glm::dot(vLocal, h) / std::sqrt(xy2 + z2), 0.0, 1.0);
                const double c = 1.0 - vh, c2 = c * c;
                s = c2 * c2 * c;
                return scale * a2 * q * q / kPi / (1.0 + lambdaV + lambdaL);
            }
        }
        return 0.0;
    }
    double operator()(const dvec3& l) const {  // g: the mean over RGB
        double s;
        const double k = base(l, s);
        return kind == BrdfKind::ggx ? k * (meanTint + (1.0 - meanTint) * s) : k * meanTint;
    }
    Rgb rgb(const dvec3& l) const {  // = brdfEvalCos
        double s;
        const double k = base(l, s);
        if (kind != BrdfKind::ggx) return {k * tint[0], k * tint[1], k * tint[2]};
        return {k * (tint[0] + (1.0 - tint[0]) * s), k * (tint[1] + (1.0 - tint[1]) * s),
                k * (tint[2] + (1.0 - tint[2]) * s)};
    }
};

// The product technique of one query (integrate_product.cpp): the cell
// distribution Q_c over a cut of the two levels (the fine cells of the
// coarse cells the lobe's cone reaches, the other coarse cells whole; cells
// and their running sums in the caller's buffers), sample() and its density
// pdf() at any direction.
struct ProductBuffers {
    std::vector<int> cells;     // the entries of the cut with Q > 0 (a coarse cell as -(index + 1))
    std::vector<double> cdf;      // their running sums of weights
    std::vector<double> weights;  // their weights (construction: g_c)
    std::vector<char> reach;      // construction: the cell reaches above the horizon
    std::vector<double> coarse;   // per coarse cell: its entry's weight, 0 without one, -1 when split
};
class ProductDistribution {
public:
    ProductDistribution(const ProductInputs& in, const QueryCtx& q, ProductBuffers& buffers);
    double total() const { return total_; }  // 0: the technique is empty (no sample())
    // pdf 0: no sample; (i, j) receives the texel
    dvec3 sample(const dvec2& u, double& pdf, int& i, int& j) const;
    double pdf(const EnvDistribution::Located& at) const;
    double pdf(const dvec3& l) const;

private:
    bool split(int coarseCell) const;                      // into its fine cells
    double cellG(const CellLevel& level, int cell, bool coarse) const;
    bool aboveHorizon(const CellLevel& level, int cell) const;
    double weight(const CellLevel& level, int cell, bool coarse) const;
    const ProductInputs& in_;
    const QueryCtx& q_;
    LobeCone lobe_;
    ScalarLobe g_;
    double floor_ = 0.0;  // the defensive part of the weights, eps g-bar
    const std::vector<int>& cells_;
    const std::vector<double>& cdf_;
    const std::vector<double>& weights_;
    const std::vector<double>& coarseWeight_;
    double total_ = 0.0;
};

}  // namespace ibl::detail
