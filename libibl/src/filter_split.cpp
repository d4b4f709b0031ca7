// The fast path's rings and the split GGX path (see filter_quadrature.h,
// "Split").
#include "filter_fast.h"

namespace ibl::fq {

double seconds(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

std::vector<Ring> fastRingsAt(LevelCache& cache, double firstTexel, double firstOuter, double support,
                              bool openEnd, Entries entries, double horizonTexel) {
    std::vector<Ring> rings;
    double inner = 0.0, outer = std::min(support, firstOuter);
    rings.push_back({cache.pick(firstTexel, entries), 0.0, outer});
    while (outer < support) {
        inner = outer;
        outer = std::min(support, 2.0 * inner);
        const Level* lv = cache.pick(std::max(firstTexel, kRingTexelFraction * inner), entries);
        if (lv == rings.back().level) rings.back().outer = outer;
        else rings.push_back({lv, inner, outer});
    }
    for (std::size_t k = 0; k + 1 < rings.size(); ++k) cache.linkAncestor(rings[k], rings[k + 1].level);
    // the horizon band: the last ring's texels with nodes within one of its
    // texels (rho) of the horizon or beyond, a ring of its own on the same
    // level (a copy on cells of kBandTexelsPerCell, the same entries and
    // nodes: the last ring's outer test and the band's inner one are made
    // at the same nodes, an exact partition) weighted by texel averages
    const Level* coarse = rings.back().level;
    const double rho = cache.texelRadOf(std::size_t(cache.indexOf(coarse)));
    if (openEnd && horizonTexel > 0 && rho > horizonTexel && support - rho > rings.back().inner) {
        const Level* copy = cache.pick(rho, entries, true);
        rings.back().outer = support - rho;
        Ring band{copy, support - rho, support};
        band.halfEdges = cache.halfEdgesOf(copy);
        rings.push_back(band);
    }
    if (openEnd) {
        // weight nodes lie within their texel of the membership node
        rings.back().testOuter = false;
        rings.back().ancestorMargin = 2.0 * cache.texelRadOf(std::size_t(cache.indexOf(rings.back().level))) + 1e-9;
    }
    return rings;
}

bool vanishesBeyond(const FilterOptions& o, double support) {
    return filterKernelRow(o.kernel).weight != KernelWeight::exponential && support >= 0.5 * kPiD - 1e-12;
}

double horizonBandTexel(const FilterOptions& o, double support) {
    if (filterKernelRow(o.kernel).weight != KernelWeight::power || !vanishesBeyond(o, support)) return 0.0;
    return 2.0 * std::pow(kHorizonWeight, 1.0 / (1.0 + o.exponent));
}

std::vector<Ring> fastRings(LevelCache& cache, double width, double support, const FilterOptions& o) {
    return fastRingsAt(cache, o.levelFraction * width, kFirstRingWidths * width, support, vanishesBeyond(o, support),
                       Entries::lights, horizonBandTexel(o, support));
}

namespace {

// One smooth part of the split: its sums (r, g, b numerators and the
// denominator) on a cube of face nc, stored by face (dirToFace's index and
// plane coordinates) with a two-texel border on every side that holds the
// bilinear value across the face edge (what CubeSampler::fetchAcross
// returns), so a read is one face lookup for all parts and 4 x 4 taps,
// never an edge case.
//
// The read is Catmull-Rom (cubic convolution, weights summing to 1, exact at
// the nodes), not bilinear: a part's filtered function is C2 with a bounded
// third derivative (its kernel is C1 with jumps in the second derivative at
// the split radii, and the convolution with any bounded L adds one order),
// so the cubic errs by ~h^3 times the third derivative where bilinear erred
// by ~h^2 / 8 times the second. Next to a bright extended region that is
// not a light (courtyard's sky seen from its dark +Y roof, ggx / phong /
// gauss p = 0.5 at 128^2) the bilinear read put a texel 2.4-3.5% of its
// luminance off.
struct PartGrid {
    static constexpr int kBorder = 2;
    int n = 0;
    std::vector<float> v;  // [face][n + 4 rows][n + 4 columns][4]
    std::size_t offset(int f, int i, int j) const {
        const std::size_t side = std::size_t(n) + 2 * kBorder;
        return ((std::size_t(f) * side + std::size_t(j + kBorder)) * side + std::size_t(i + kBorder)) * 4;
    }
    float* at(int f, int i, int j) { return &v[offset(f, i, j)]; }
    const float* at(int f, int i, int j) const { return &v[offset(f, i, j)]; }
    static void catmullRom(double t, double* w) {
        const double t2 = t * t, t3 = t2 * t;
        w[0] = 0.5 * (-t3 + 2.0 * t2 - t);
        w[1] = 0.5 * (3.0 * t3 - 5.0 * t2 + 2.0);
        w[2] = 0.5 * (-3.0 * t3 + 4.0 * t2 + t);
        w[3] = 0.5 * (t3 - t2);
    }
    // acc[0..3] += the cubic value at face-plane point (a, b) of face f
    void read(int f, double a, double b, double* acc) const {
        const double x = (a + 1.0) * 0.5 * n - 0.5, y = (b + 1.0) * 0.5 * n - 0.5;
        const int i0 = std::clamp(detail::floorToInt(x), -1, n - 1), j0 = std::clamp(detail::floorToInt(y), -1, n - 1);
        double wx[4], wy[4];
        catmullRom(x - i0, wx);
        catmullRom(y - j0, wy);
        const std::size_t rowStride = (std::size_t(n) + 2 * kBorder) * 4;
        const float* p = at(f, i0 - 1, j0 - 1);
        for (int r = 0; r < 4; ++r, p += rowStride) {
            double row[4] = {0, 0, 0, 0};
            for (int k = 0; k < 4; ++k)
                for (int c = 0; c < 4; ++c) row[c] += wx[k] * p[4 * k + c];
            for (int c = 0; c < 4; ++c) acc[c] += wy[r] * row[c];
        }
    }
};

// The texel averages of near parts narrower than kNearAverage output texels
// (filterSplit).
constexpr double kNearAverage = 4.0;


PartGrid coarseSums(const std::vector<Ring>& rings, const Kernel& kern, int nc, const ExecOptions& exec) {
    Image sums(nc, 6 * nc, 4, 0.0f);
    LayoutMap coarse(Layout::vstrip, nc, 6 * nc);
    ExecOptions quiet = exec;
    quiet.progress = nullptr;
    detail::parallelEachRow(6 * nc, quiet, [&](int j) {
        eachRowTexelWithCells(coarse, j, rings, [&](int i, const dvec3& m, const std::vector<int>* cells) {
            double num[3];
            float* p = sums.at(i, j);
            p[3] = static_cast<float>(quadratureSums(rings, m, kern, num, cells));
            for (int c = 0; c < 3; ++c) p[c] = static_cast<float>(num[c]);
        });
    });
    const detail::CubeSampler cs(sums, Layout::vstrip);
    PartGrid grid;
    grid.n = nc;
    constexpr int B = PartGrid::kBorder;
    grid.v.assign(std::size_t(6) * (nc + 2 * B) * (nc + 2 * B) * 4, 0.0f);
    for (int f = 0; f < 6; ++f)
        for (int j = -B; j < nc + B; ++j)
            for (int i = -B; i < nc + B; ++i) {
                float* out = grid.at(f, i, j);
                if (i >= 0 && i < nc && j >= 0 && j < nc) {
                    std::memcpy(out, cs.texel(f, i, j), 4 * sizeof(float));
                    continue;
                }
                // beyond the edge: bilinear on the neighbouring face at the
                // virtual texel centre's direction, taps clamped to that face
                double a, b;
                const int g = detail::dirToFace(detail::faceToDir(f, 2.0 * (i + 0.5) / nc - 1.0, 2.0 * (j + 0.5) / nc - 1.0), a, b);
                const double x = std::clamp((a + 1) * 0.5 * nc - 0.5, 0.0, nc - 1.0);
                const double y = std::clamp((b + 1) * 0.5 * nc - 0.5, 0.0, nc - 1.0);
                const int i0 = std::min(detail::floorToInt(x), std::max(nc - 2, 0));
                const int j0 = std::min(detail::floorToInt(y), std::max(nc - 2, 0));
                const int i1 = std::min(i0 + 1, nc - 1), j1 = std::min(j0 + 1, nc - 1);
                const double fx = x - i0, fy = y - j0;
                const float* p[4] = {cs.texel(g, i0, j0), cs.texel(g, i1, j0), cs.texel(g, i0, j1), cs.texel(g, i1, j1)};
                const double wt[4] = {(1 - fx) * (1 - fy), fx * (1 - fy), (1 - fx) * fy, fx * fy};
                for (int c = 0; c < 4; ++c)
                    out[c] = static_cast<float>(wt[0] * p[0][c] + wt[1] * p[1][c] + wt[2] * p[2][c] + wt[3] * p[3][c]);
            }
    return grid;
}

int coarseFace(double spacingRad) { return std::max(2, static_cast<int>(std::ceil(2.0 / spacingRad))); }

}  // namespace

Image filterSplit(LevelCache& cache, const LayoutMap& outMap, int outChannels, const FilterOptions& o, double width,
                  double outTexelRad, int sub, Plan& plan) {
    const double support = std::acos(std::clamp(supportCos(o), -1.0, 1.0));
    double split = kCoreWidths * width;
    // parts summed at each output texel: rings[first, first + count)
    struct NearPart {
        Kernel kern;
        std::size_t first, count;
        bool average;  // texel average (sub x sub)
        bool numeratorOnly = false;  // the lights of the coarse parts (their denominator is in the grids)
    };
    std::vector<Ring> perTexel = fastRingsAt(cache, kCoreLevelFraction * width, split, std::min(split, support));
    std::vector<NearPart> nearParts{{splitKernel(o, split, split, KernelPart::core), 0, perTexel.size(), sub > 1}};
    plan.path = "split";
    plan.level = cache.indexOf(perTexel.front().level);
    plan.rings = static_cast<int>(perTexel.size());
    if (sub > 1) plan.subsamples = sub;
    std::vector<PartGrid> parts;
    // a part over rings from level texel t, first ring to fo, out to sup; near
    // parts over the levels with light entries (LevelCache::lightsAt: ggx 0.2
    // at 32^2 on studio 0.65% -> 0.35% rms; on the coarse grids they made
    // the bands worse, and the core gains nothing)
    // coarse parts over the levels whose lights hold 0 (Entries::darkLights),
    // the lights' share of them summed at each output texel: the parts from
    // the first coarse one on telescope to the tail at its inner split,
    // T_Rc, so that one kernel over the light texels, exact at every texel
    // (the lights' weights vary on the scale of their own distance from m,
    // and the horizon kink of max(0, m.w) crosses a light: the grids'
    // bilinear read of them erred by up to 6% of a dark texel's luminance,
    // sunrise ggx 0.5 at 32^2)
    double firstCoarse = -1.0;  // Rc, rad
    auto add = [&](double t, double fo, double sup, const Kernel& kern, double radius, double spacing) {
        const bool coarse = spacing >= kCoarseMinOutputTexels * outTexelRad;
        const std::vector<Ring> rings =
            fastRingsAt(cache, t, fo, sup, false, coarse ? Entries::darkLights : Entries::lights);
        plan.rings += static_cast<int>(rings.size());
        if (coarse) {
            if (firstCoarse < 0) firstCoarse = radius;
            parts.push_back(coarseSums(rings, kern, coarseFace(spacing), o.exec));
            return;
        }
        nearParts.push_back({kern, perTexel.size(), rings.size(), sub > 1 && radius < kNearAverage * outTexelRad});
        perTexel.insert(perTexel.end(), rings.begin(), rings.end());
    };
    // bands T(R) - T(2R) while 2R <= kMaxSplitRad and the band's grid has
    // more than 2 texels a face, then the tail T(R)
    // phong and gauss: finer grids and levels (their parts' interpolation
    // error is larger than ggx's at the same width; see filter_fast.h)
    const bool ggx = filterKernelRow(o.kernel).weight == KernelWeight::ggx;
    const double gridF = ggx ? kBandGridFraction : kPhongBandGridFraction;
    const double levF = ggx ? kBandLevelFraction : kPhongBandLevelFraction;
    while (2.0 * split <= std::min(kMaxSplitRad, support) && coarseFace(2.0 * split * gridF) > 2) {
        add(split * levF, 2.0 * split, 2.0 * split,
            splitKernel(o, split, 2.0 * split, KernelPart::band), split, split * gridF);
        split *= 2.0;
    }
    add(split * levF, split, support, splitKernel(o, split, split, KernelPart::tail),
        split, split * gridF);
    if (const Level& lights = cache.lightLevel(kLightMergeFraction * firstCoarse);
        firstCoarse > 0 && lights.size() > 0) {
        NearPart np{splitKernel(o, firstCoarse, firstCoarse, KernelPart::tail), perTexel.size(), 1, false, true};
        nearParts.push_back(np);
        perTexel.push_back({&lights, 0.0, support});
        ++plan.rings;
    }
    const bool averaging = sub > 1;
    Image dst(outMap.width(), outMap.height(), outChannels);
    detail::parallelEachRow(dst.height, o.exec, [&](int j) {
        auto each = [&](int i, const dvec3& m, const std::vector<int>* cells) {
            // sums: r, g, b numerators and the denominator, near parts then grids
            double sums[4] = {0, 0, 0, 0};
            for (const NearPart& np : nearParts) {
                const std::span<const Ring> rings(perTexel.data() + np.first, np.count);
                const std::vector<int>* c = cells ? cells + np.first : nullptr;
                double num[3];
                if (!np.average) {
                    const double den = quadratureSums(rings, m, np.kern, num, c);
                    if (!np.numeratorOnly) sums[3] += den;
                    for (int k = 0; k < 3; ++k) sums[k] += num[k];
                    continue;
                }
                // the texel average of the part's sums (its denominator too:
                // the ratio of averages keeps the energy)
                double acc[4] = {0, 0, 0, 0}, jsum = 0;
                for (int bb = 0; bb < sub; ++bb)
                    for (int aa = 0; aa < sub; ++aa) {
                        const double u = (i + (aa + 0.5) / sub) / outMap.width();
                        const double v = (j + (bb + 0.5) / sub) / outMap.height();
                        dvec3 w;
                        if (!outMap.toDirection(u, v, w)) continue;
                        const double jw = outMap.jacobian(u, v);
                        if (!(jw > 0)) continue;
                        acc[3] += jw * quadratureSums(rings, glm::normalize(w), np.kern, num, c);
                        for (int k = 0; k < 3; ++k) acc[k] += jw * num[k];
                        jsum += jw;
                    }
                if (jsum > 0)
                    for (int k = 0; k < 4; ++k) sums[k] += acc[k] / jsum;
            }
            double a, b;
            const int f = detail::dirToFace(m, a, b);
            for (const PartGrid& part : parts) part.read(f, a, b, sums);
            const double* num = sums;
            const double den = sums[3];
            float* p = dst.at(i, j);
            for (int c = 0; c < 3; ++c) p[c] = den > 0 ? static_cast<float>(std::max(0.0, num[c] / den)) : 0.0f;
            if (dst.channels == 4) p[3] = 1.0f;
        };
        eachRowTexelWithCells(outMap, j, perTexel, each, averaging);
    });
    return dst;
}

}  // namespace ibl::fq
