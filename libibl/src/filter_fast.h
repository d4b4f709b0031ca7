// Private: the fast path's source pyramid cache (LevelCache), its rings,
// and the split path (GGX; phong and gauss on large outputs;
// filter_split.cpp). See filter_quadrature.h for the design.
#pragma once
#include <chrono>
#include <optional>
#include <string>
#include <vector>

#include "filter_quadrature.h"
#include "parallel.h"
#include "sampler.h"

namespace ibl::fq {

double seconds(std::chrono::steady_clock::time_point t0);

struct Plan {
    std::string path = "quadrature";
    int level = 0;
    int rings = 1;
    int subsamples = 1;  // per axis, per output texel
};

// The rings of the fast path (see the top of filter_quadrature.h): the first, up to
// kFirstRingWidths kernel widths, over the coarsest pyramid level whose
// largest texel is <= levelFraction of the width; then rings of doubling
// radius, each over the coarsest level whose largest texel is <=
// kRingTexelFraction of the ring's inner radius, up to the support angle.
// Consecutive rings over the same level are merged. levels receives the
// pyramid levels (the rings point into it).
constexpr double kFirstRingWidths = 2.0;
constexpr double kRingTexelFraction = 1.0 / 8.0;

// The entries of a level (LevelCache::pick).
enum class Entries { plain, lights, darkLights };

// The source pyramid and its Levels, built on first use (the rings point into it).
//
// Quadrature nodes of coarse levels: a texel of level k >= 1 stands for its
// 4^k level-0 texels, but evaluating the weight at its centre puts a light
// inside it (a sun, a lamp: one hot level-0 texel) at the wrong angle from
// m, a first-order error of ~ (h / 2) |d log W / d theta| in that light's
// contribution (irradiance, level 4 of a 1024 x 512 latlong, h = 0.1 rad:
// ~5% at 45 degrees; measured 2.5% rms on sunrise). So each coarse texel is
// evaluated at its luminance centroid, the direction of
// sum max(Y, 0) Omega w over its level-0 texels: exact for a texel whose
// light is one point, the solid-angle centroid (exact for a linear weight)
// for a uniform one, and in between the light-weighted node. Sums are
// built per level on first use (centroidsOf), from the finest built level
// below by 2^d x 2^d blocks.
struct LevelCache {
    const Image* src;
    Layout from;
    const ExecOptions* exec;
    detail::Pyramid pyr;
    std::vector<double> texelRad;  // largest texel of each level
    std::vector<Level> levels;
    std::vector<Level> lit;   // the same with light entries, built on first use
    std::vector<Level> dark;  // with light entries of value 0 (Entries::darkLights)
    std::vector<Level> band;  // with light entries, kBandTexelsPerCell (bandCells)
    std::vector<std::vector<dvec3>> centroids;  // per level >= 1 (index k - 1), built on first use
    std::vector<std::vector<dvec3>> nodeCache;  // per level, built on first use
    LevelCache(const Image& s, Layout f, const ExecOptions& e)
        : src(&s), from(f), exec(&e), pyr(detail::buildPyramid(s, f, 30, e)) {
        // largest texels, on first use (level 0's is never needed by pick)
        texelRad.assign(std::size_t(pyr.levels()), -1.0);
        levels.resize(texelRad.size());
        lit.resize(texelRad.size());
        dark.resize(texelRad.size());
        band.resize(texelRad.size());
        centroids.resize(texelRad.size() > 0 ? texelRad.size() - 1 : 0);
    }
    // the coarsest level whose texels are at most `texel` (level 0 if none),
    // its texels as they are (plain), with light entries (lights; LightSplit,
    // level 0 is its own), or with light entries of value 0 (darkLights:
    // every level, level 0's lights zeroed; buildLevel); bandCells: the
    // same entries on smaller cells (kBandTexelsPerCell, the horizon band)
    const Level* pick(double texel, Entries entries = Entries::plain, bool bandCells = false) {
        std::size_t k = 0;
        while (k + 1 < texelRad.size() && texelRadOf(k + 1) <= texel) ++k;
        if (bandCells) entries = Entries::lights;  // the band set holds light entries only
        if (entries == Entries::lights && k == 0) entries = Entries::plain;
        std::vector<Level>& set = bandCells                     ? band
                                  : entries == Entries::plain  ? levels
                                  : entries == Entries::lights ? lit
                                                               : dark;
        if (set[k].size() == 0) {
            const LightSplit lights = entries == Entries::plain ? LightSplit{} : lightsAt(int(k));
            set[k] = buildLevel(pyr.level(static_cast<int>(k)), from, true, *exec,
                                k > 0 ? &centroidsOf(int(k)) : nullptr, &lights, entries == Entries::darkLights,
                                bandCells ? kBandTexelsPerCell : kTexelsPerCell);
            set[k].pyramidLevel = static_cast<int>(k);
        }
        return &set[k];
    }
    // The light texels alone (findLights): what the dark levels leave out,
    // merged per texel of the coarsest pyramid level whose texels are at
    // most `mergeTexel` into one entry with their solid angle and energy at
    // their luminance centroid (as a coarse texel's node, see above). A
    // merged entry's weight errs by ~ (rho / R)^2 / 8 of the part's
    // curvature term (rho <= mergeTexel / 2, R its split radius) and is
    // exact for a weight linear in c, the lobe's side of its horizon kink.
    // Built per level on first use; empty when the probe has no lights.
    const Level& lightLevel(double mergeTexel) {
        if (!lightsFound) findLights();
        std::size_t k = 0;
        while (k + 1 < texelRad.size() && texelRadOf(k + 1) <= mergeTexel) ++k;
        auto [it, fresh] = lightOnly.try_emplace(int(k));
        if (!fresh || lights.empty()) return it->second;
        const int W0 = src->width, Wk = pyr.level(int(k)).width;
        struct Sum {
            double sr = 0, e[3] = {0, 0, 0};
            dvec3 moment{0.0}, area{0.0};
        };
        std::map<int, Sum> byTexel;  // level-k image index -> its lights' sums
        for (std::size_t q = 0; q < lights.size(); ++q) {
            const LightTexel& l = lights[q];
            Sum& s = byTexel[(lightAt[q] / W0 >> k) * Wk + (lightAt[q] % W0 >> k)];
            s.sr += l.sr;
            for (int c = 0; c < 3; ++c) s.e[c] += double(l.rgb[c]) * l.sr;
            s.moment += (std::max(0.0, detail::luminance(l.rgb)) * l.sr) * l.w;
            s.area += l.sr * l.w;
        }
        std::vector<LightTexel> merged;
        std::vector<int> index;
        for (const auto& [q, s] : byTexel) {
            const dvec3 node = glm::length(s.moment) > 0 ? s.moment : s.area;
            if (!(s.sr > 0) || !(glm::length(node) > 0)) continue;
            LightTexel l{glm::normalize(node), s.sr, {}};
            for (int c = 0; c < 3; ++c) l.rgb[c] = static_cast<float>(s.e[c] / s.sr);
            merged.push_back(l);
            index.push_back(q);
        }
        it->second = buildLightLevel(merged, index, Wk, *exec);
        return it->second;
    }
    std::map<int, Level> lightOnly;  // per merge level
    int indexOf(const Level* lv) const { return lv->pyramidLevel; }
    // the cache's own (mutable) copy of a level it handed out
    Level& own(const Level* lv) {
        for (std::vector<Level>* set : {&levels, &lit, &dark, &band})
            if (lv >= set->data() && lv < set->data() + set->size()) return (*set)[std::size_t(lv - set->data())];
        return levels.front();  // not reached: every ring level comes from pick
    }
    double texelRadOf(std::size_t k) {
        if (texelRad[k] < 0) texelRad[k] = maxTexelRad(pyr.level(static_cast<int>(k)), from);
        return texelRad[k];
    }
    // the quadrature node of every texel of level k (row-major): the
    // centroid (k >= 1, when the texel has light) or the centre direction
    const std::vector<dvec3>& nodes(int k) {
        if (nodeCache.size() < levels.size()) nodeCache.resize(levels.size());
        std::vector<dvec3>& out = nodeCache[std::size_t(k)];
        if (!out.empty()) return out;
        const Image& img = pyr.level(k);
        LayoutMap map(from, img.width, img.height);
        out.assign(std::size_t(img.width) * img.height, dvec3(0, 0, 1));
        const std::vector<dvec3>* cen = k > 0 ? &centroidsOf(k) : nullptr;
        for (int j = 0; j < img.height; ++j)
            for (int i = 0; i < img.width; ++i) {
                const std::size_t q = std::size_t(j) * img.width + i;
                dvec3 w;
                if (cen && glm::length((*cen)[q]) > 0) out[q] = glm::normalize((*cen)[q]);
                else if (map.texelDirection(i, j, w) && glm::length(w) > 0) out[q] = glm::normalize(w);
            }
        return out;
    }
    // Links ring r to the next ring's level (see Ring).
    void linkAncestor(Ring& r, const Level* next) {
        if (indexOf(next) <= indexOf(r.level)) return;
        r.ancestor = ancestorNodes(r.level, indexOf(next));
        // a descendant's node and its ancestor's lie within the ancestor texel
        r.ancestorMargin = 2.0 * texelRadOf(std::size_t(indexOf(next))) + 1e-9;
    }
    // The half-edge vectors of every texel of a level (Level::halfEdges,
    // the horizon band's texel averages), built on first use. The texel's
    // radiance is taken as uniform over a box about its weight node (the
    // luminance centroid, LevelCache) with the same luminance-weighted second
    // moments along the texel's axes: along the unit axis a of a half-edge
    // (p(right) - p(left)) / 2 or (p(top) - p(bottom)) / 2, from the unit
    // directions at the midpoints of the texel's edges (pulled 1e-6 of a
    // texel inside, so a face edge belongs to the texel's face), the box's
    // half-edge is a sqrt(3 M) with M = sum max(Y, 0) Omega ((w - node).a)^2
    // / sum max(Y, 0) Omega over its level-0 texels w (a uniform box of
    // half-edge r has M = r^2 / 3). So a uniform texel keeps its own extent,
    // a point-like source in it shrinks the box to the midpoint at the
    // source (exact), and a texel lit on one half (sky over ground, the
    // horizon along its middle) gets that half exactly (centred on the
    // texel: half its sum). The rest of a texel with light entries takes
    // the moments of its level-0 texels that are not lights; light entries
    // (a level-0 texel of their own: the midpoint at their node is exact to
    // ~ (h0 / 2)^(1+e)) and texels without luminance keep 0 and the
    // texel's half-edges.
    const double* halfEdgesOf(const Level* level) {
        Level& lv = own(level);
        if (!lv.halfEdges.empty()) return lv.halfEdges.data();
        const int k = indexOf(level), B = 1 << k;
        const Image& img = pyr.level(k);
        const Image& base = *src;
        LayoutMap map(from, img.width, img.height), map0(from, base.width, base.height);
        const std::size_t st = lv.stride();
        lv.halfEdges.assign(6 * st, 0.0);
        std::vector<unsigned char> isLight0;
        if (!lv.light.empty()) {
            if (!lightsFound) findLights();
            isLight0.assign(std::size_t(base.width) * base.height, 0);
            for (int q : lightAt) isLight0[std::size_t(q)] = 1;
        }
        auto dirAt = [&](double i, double j) {
            dvec3 w(0.0);
            if (!map.toDirection(i / img.width, j / img.height, w) || !(glm::length(w) > 0)) return dvec3(0.0);
            return glm::normalize(w);
        };
        constexpr double kIn = 1e-6;
        ExecOptions quiet = *exec;
        quiet.progress = nullptr;
        // per entry, in rows of the level's stride (each entry writes its own)
        const int perRow = 64, rows = static_cast<int>((lv.size() + perRow - 1) / perRow);
        detail::parallelEachRow(rows, quiet, [&](int row) {
          for (std::size_t t = std::size_t(row) * perRow; t < std::min(lv.size(), std::size_t(row + 1) * perRow); ++t) {
            if (!lv.light.empty() && lv.light[t]) continue;
            const int i = lv.index[t] % lv.width, j = lv.index[t] / lv.width;
            const dvec3 l = dirAt(i + kIn, j + 0.5), r = dirAt(i + 1 - kIn, j + 0.5);
            const dvec3 b = dirAt(i + 0.5, j + kIn), tp = dirAt(i + 0.5, j + 1 - kIn);
            if (glm::length(l) == 0 || glm::length(r) == 0 || glm::length(b) == 0 || glm::length(tp) == 0) continue;
            dvec3 u = 0.5 / (1 - 2 * kIn) * (r - l), v = 0.5 / (1 - 2 * kIn) * (tp - b);
            if (k > 0 && glm::length(u) > 0 && glm::length(v) > 0) {
                const dvec3 node(lv.x[t], lv.y[t], lv.z[t]), au = glm::normalize(u), av = glm::normalize(v);
                double sum = 0, muu = 0, mvv = 0;
                for (int jj = j * B; jj < (j + 1) * B; ++jj)
                    for (int ii = i * B; ii < (i + 1) * B; ++ii) {
                        if (!isLight0.empty() && isLight0[std::size_t(jj) * base.width + ii]) continue;
                        const double y = detail::luminance(base.at(ii, jj));
                        if (!(std::isfinite(y) && y > 0)) continue;
                        const double sr = map0.texelSolidAngle(ii, jj);
                        dvec3 w;
                        if (!(sr > 0) || !map0.texelDirection(ii, jj, w)) continue;
                        const dvec3 d = glm::normalize(w) - node;
                        const double du = glm::dot(d, au), dv = glm::dot(d, av);
                        sum += y * sr, muu += y * sr * du * du, mvv += y * sr * dv * dv;
                    }
                if (sum > 0) u = std::sqrt(3.0 * muu / sum) * au, v = std::sqrt(3.0 * mvv / sum) * av;
            }
            for (int c = 0; c < 3; ++c) lv.halfEdges[std::size_t(c) * st + t] = u[c];
            for (int c = 0; c < 3; ++c) lv.halfEdges[std::size_t(3 + c) * st + t] = v[c];
          }
        });
        return lv.halfEdges.data();
    }
    // The node of each texel's ancestor at pyramid level kn (x, y, z arrays
    // of the level's stride), built on first use.
    const double* ancestorNodes(const Level* level, int kn) {
        const int k = indexOf(level);
        Level& lv = own(level);
        std::vector<double>& a = lv.ancestors[kn];
        if (a.empty()) {
            const std::vector<dvec3>& up = nodes(kn);
            const int d = kn - k, wn = pyr.level(kn).width;
            const std::size_t st = lv.stride();
            a.assign(3 * st, 0.0);
            for (std::size_t t = 0; t < lv.size(); ++t) {
                const int i = lv.index[t] % lv.width, j = lv.index[t] / lv.width;
                const dvec3& w = up[std::size_t(j >> d) * wn + (i >> d)];
                a[t] = w.x, a[st + t] = w.y, a[2 * st + t] = w.z;
            }
        }
        return a.data();
    }
    // Light texels: level-0 texels of luminance >= kLightRatio times the
    // probe's mean (at most kMaxLights, the brightest), each kept as its own
    // entry on every coarse level (LightSplit): a light inside a coarse
    // texel is then evaluated where each of its texels is, not at one
    // centroid, which also keeps a light straddling a lobe's horizon (the
    // kink of max(0, c)) right texel by texel. Not for disc layouts (their
    // pyramid drops children without data).
    static constexpr double kLightRatio = 50.0;
    static constexpr std::size_t kMaxLights = 8192;
    std::vector<LightTexel> lights;
    std::vector<int> lightAt;  // level-0 image index of each
    bool lightsFound = false;
    void findLights() {
        lightsFound = true;
        if (detail::isDiscLayout(from)) return;
        const Image& base = *src;
        LayoutMap map(from, base.width, base.height);
        ExecOptions quiet = *exec;
        quiet.progress = nullptr;
        // per-row sums and candidates (rows in parallel, merged in row order)
        std::vector<double> rowSum(std::size_t(base.height), 0.0), rowArea(rowSum.size(), 0.0);
        std::vector<float> rowMax(rowSum.size(), 0.0f);
        const bool latlong = from == Layout::latlong;
        detail::parallelEachRow(base.height, quiet, [&](int j) {
            double sum = 0, area = 0;
            float mx = 0;
            const double rowSr = latlong ? map.texelSolidAngle(0, j) : 0.0;
            for (int i = 0; i < base.width; ++i) {
                const double sr = latlong ? rowSr : map.texelSolidAngle(i, j), y = detail::luminance(base.at(i, j));
                if (!(sr > 0 && std::isfinite(y))) continue;
                sum += y * sr, area += sr, mx = std::max(mx, static_cast<float>(y));
            }
            rowSum[std::size_t(j)] = sum, rowArea[std::size_t(j)] = area, rowMax[std::size_t(j)] = mx;
        });
        double sum = 0, area = 0;
        for (std::size_t j = 0; j < rowSum.size(); ++j) sum += rowSum[j], area += rowArea[j];
        if (!(sum > 0 && area > 0)) return;
        const double threshold = kLightRatio * sum / area;
        std::vector<std::pair<double, int>> hot;
        for (int j = 0; j < base.height; ++j) {
            if (!(rowMax[std::size_t(j)] >= threshold)) continue;
            for (int i = 0; i < base.width; ++i) {
                const double y = detail::luminance(base.at(i, j));
                if (std::isfinite(y) && y >= threshold) hot.push_back({y, j * base.width + i});
            }
        }
        if (hot.size() > kMaxLights) {
            std::nth_element(hot.begin(), hot.begin() + kMaxLights, hot.end(), std::greater<>());
            hot.resize(kMaxLights);
        }
        for (auto [y, index] : hot) {
            const int i = index % base.width, j = index / base.width;
            const float* p = base.at(i, j);
            dvec3 w;
            const double sr = map.texelSolidAngle(i, j);
            if (!(sr > 0) || !map.texelDirection(i, j, w) || !std::isfinite(p[0]) || !std::isfinite(p[1]) ||
                !std::isfinite(p[2]))
                continue;
            lights.push_back({glm::normalize(w), sr, {p[0], p[1], p[2]}});
            lightAt.push_back(index);
        }
    }
    LightSplit lightsAt(int k) {
        if (!lightsFound) findLights();
        LightSplit split;
        const int W0 = src->width, Wk = pyr.level(k).width;
        for (std::size_t q = 0; q < lights.size(); ++q) {
            const int i = lightAt[q] % W0, j = lightAt[q] / W0;
            split.byTexel[(j >> k) * Wk + (i >> k)].push_back(lights[q]);
        }
        return split;
    }
    // Level k's centroid sums, built on first use from the finest level
    // already built below it (or level 0) by 2^d x 2^d blocks: levels no ring
    // uses are never stored (level 1 of a 1024 x 512 probe is 3 MB of fresh
    // memory, ~8 ms of page faults on the project VM).
    const std::vector<dvec3>& centroidsOf(int k) {
        std::vector<dvec3>& out = centroids[std::size_t(k) - 1];
        if (out.empty()) buildCentroids(k, out);
        return out;
    }
    void buildCentroids(int k, std::vector<dvec3>& out) {
        const Image& base = *src;
        int from0 = k - 1;
        while (from0 >= 1 && centroids[std::size_t(from0) - 1].empty()) --from0;
        const int d = k - from0, B = 1 << d;
        const Image& lk = pyr.level(k);
        out.assign(std::size_t(lk.width) * lk.height, dvec3(0.0));
        ExecOptions quiet = *exec;
        quiet.progress = nullptr;
        if (from0 >= 1) {
            const std::vector<dvec3>& prev = centroids[std::size_t(from0) - 1];
            const int W = pyr.level(from0).width;
            detail::parallelEachRow(lk.height, quiet, [&](int J) {
                dvec3* row = out.data() + std::size_t(J) * lk.width;
                for (int b = 0; b < B; ++b) {
                    const dvec3* fine = prev.data() + std::size_t(J * B + b) * W;
                    for (int I = 0; I < lk.width; ++I)
                        for (int a = 0; a < B; ++a) row[I] += fine[I * B + a];
                }
            });
            return;
        }
        // from level 0 (no level-0 buffer: page faults cost more than the
        // arithmetic); latlong separable: per-column sin / cos of the
        // longitude, per-row of the latitude and the row's solid angle
        // (maps.h latlongToDir)
        LayoutMap map(from, base.width, base.height);
        std::vector<double> sl, cl;
        const bool latlong = from == Layout::latlong;
        if (latlong) latlongColumns(base.width, sl, cl);
        detail::parallelEachRow(lk.height, quiet, [&](int J) {
            dvec3* row = out.data() + std::size_t(J) * lk.width;
            for (int b = 0; b < B; ++b) {
                const int j = J * B + b;
                const double beta = kPiD * (0.5 - (j + 0.5) / base.height);
                const double srRow = latlong ? map.texelSolidAngle(0, j) : 0.0;
                const double sb = std::sin(beta), cb = std::cos(beta);
                for (int I = 0; I < lk.width; ++I)
                    for (int a = 0; a < B; ++a) {
                        const int i = I * B + a;
                        const double y = detail::luminance(base.at(i, j));
                        if (!(std::isfinite(y) && y > 0)) continue;
                        if (latlong) {
                            row[I] += (y * srRow) * dvec3(sl[std::size_t(i)] * cb, sb, cl[std::size_t(i)] * cb);
                            continue;
                        }
                        const double sr = map.texelSolidAngle(i, j);
                        dvec3 w;
                        if (!(sr > 0) || !map.texelDirection(i, j, w)) continue;
                        row[I] += (y * sr) * glm::normalize(w);
                    }
            }
        });
    }

};

// Rings: the first, [0, firstOuter], over the level of firstTexel, then
// doubling radii over levels of kRingTexelFraction of the inner radius.
// openEnd: the weight is exactly 0 beyond `support` (Ring::testOuter).
// entries: the levels' entries (LevelCache::pick). horizonTexel > 0 (an open
// end at the hemisphere, horizonBandTexel): when the last ring's texels are
// larger, its texels whose node lies within one of its texels of the
// horizon or beyond are a last ring of their own on the same level, each
// weighted by its texel average (Ring::halfEdges, horizonTexelAverage).
std::vector<Ring> fastRingsAt(LevelCache& cache, double firstTexel, double firstOuter, double support,
                              bool openEnd = false, Entries entries = Entries::plain, double horizonTexel = 0.0);

// The horizon band of a power weight max(0, c)^e whose support is the
// hemisphere. The midpoint rule over a texel of size h that straddles the
// horizon misplaces the weight there: the texel's mean weight is
// ~ (h/2)^e / (2 (1 + e)) of the peak where its centre has 0, and the
// ~ 2 pi / h texels along the horizon hold ~ (h/2)^(1 + e) of the lobe's
// integral 2 pi / (1 + e) (steep at small e: infinite slope at c = 0).
// Texels up to h = 2 kHorizonWeight^(1 / (1 + e)) keep it under
// kHorizonWeight; a last ring of larger texels gets the band, whose texel
// averages (horizonTexelAverage) are exact for a linear c and a uniform
// texel. 0 (no band) for other kernels and supports.
constexpr double kHorizonWeight = 3e-3;
double horizonBandTexel(const FilterOptions& o, double support);

// Whether the kernel's weight is exactly 0 beyond its support angle: the
// max(0, c) kernels when the support is the hemisphere.
bool vanishesBeyond(const FilterOptions& o, double support);

std::vector<Ring> fastRings(LevelCache& cache, double width, double support, const FilterOptions& o);

// The split ggx path (see the top of filter_quadrature.h): core radius R0
// in kernel widths and its level (largest texel as a fraction of the width), grid
// spacing of a band split at R as a fraction of R, a band's level as a
// fraction of R, and the largest split radius.
constexpr double kCoreWidths = 2.0;
constexpr double kCoreLevelFraction = 1.0 / 3.0;
constexpr double kBandGridFraction = 1.0 / 6.0;
constexpr double kBandLevelFraction = 1.0 / 4.0;
constexpr double kMaxSplitRad = 0.7;
// A part goes on a coarse cube when its grid spacing is at least this many
// mean output texels, else it is summed at the output texels: at 2, the
// bilinear read of the tail (GGX 0.5 at 32^2, 2.4 texels) put courtyard's
// +Y centre 2.8% of its luminance off (its sky's edges are not lights);
// at 3 it is summed there, 1.5%. A 256 chain's levels 1-2 are at 4.7.
constexpr double kCoarseMinOutputTexels = 3.0;
// The lights of the coarse parts are merged per pyramid texel of at most
// this fraction of the first coarse part's split radius (LevelCache::lightLevel).
constexpr double kLightMergeFraction = 1.0 / 16.0;
// The same for phong and gauss (filter.cpp splitPaysForPhongGauss): at R/6
// and R/4, phong 16 at 128^2 was 1.76% rms on studio, phong 64 0.79% on
// night; at R/10 and R/8 0.51% and 0.22% (0.4% studio) for 1.3-1.9x time.
constexpr double kPhongBandGridFraction = 1.0 / 10.0;
constexpr double kPhongBandLevelFraction = 1.0 / 8.0;
// (Until the quadrature nodes became luminance centroids and the rings an
// exact partition (LevelCache, Ring), probes with a compact light holding
// >= 10% of the luminance kept the rings: next to a point light the bands
// erred by 1-5% at chain levels 1-2. Now every probe takes the split:
// studio 0.62% / 0.56%, night 0.35% / 0.59%, sunrise 0.26% / 0.55%.)

// The split (see the top of filter_quadrature.h). A band whose grid (R / 6)
// would be finer than kCoarseMinOutputTexels output texels is cheaper at
// the output texels themselves, so it is summed there ("near" parts, with
// the core); the rest on coarse grids. sub > 1: the output texels hold
// texel averages (sub x sub sub-samples, referenceSubsamples) of the core
// and of the near bands
// narrower than 4 output texels; wider parts vary too slowly across a
// texel to need them (the centre errs by ~ (h / R)^2 / 24 of the part's
// curvature, R >= 4 h: < 0.3%; at 2 h the rms error of ggx 0.125 at 128^2
// rose from 0.05% to 0.12% on forest, 0.21% to 0.37% night, for 1.45x
// less time).
Image filterSplit(LevelCache& cache, const LayoutMap& outMap, int outChannels, const FilterOptions& o, double width,
                  double outTexelRad, int sub, Plan& plan);

}  // namespace ibl::fq
