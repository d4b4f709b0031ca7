// Strong downsampling by splatting: see convert_splat.h for the estimate.
//
// Determinism: the source rows are cut into a fixed number of bands (from
// the sizes only, never from the thread count), each band summed in row
// order into its own accumulator, the bands added in order: the result is
// the same bits for any thread count.
#include "convert_splat.h"

#include <algorithm>
#include <atomic>
#include <cmath>

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "maps.h"

namespace ibl::detail {
namespace {

// The image neighbour (i + di, j + dj) of texel (i, j) when a footprint
// straddling their shared edge continues there (same cube face, latlong's
// wrap in u, inside the image for the other layouts); -1 otherwise (the
// part past the edge stays with (i, j)).
struct Neighbours {
    Layout to;
    int W, H, face;  // face: cube face edge, 0 for other layouts
    long long index(int i, int j, int di, int dj) const {
        int ni = i + di, nj = j + dj;
        if (to == Layout::latlong) {
            if (nj < 0 || nj >= H) return -1;  // across a pole: kept
            if (ni < 0) ni += W;
            if (ni >= W) ni -= W;
        } else if (face > 0) {
            if (ni < 0 || nj < 0 || ni >= W || nj >= H || ni / face != i / face || nj / face != j / face) return -1;
        } else {
            if (ni < 0 || nj < 0 || ni >= W || nj >= H) return -1;
            if (to == Layout::paraboloid && (ni >= H) != (i >= H)) return -1;  // the two hemispheres
        }
        return static_cast<long long>(nj) * W + ni;
    }
};

// Splits a footprint [x - h, x + h] of texel column c = floor(x) into the
// parts left of c, in c, right of c (fractions summing to 1); false when it
// is wider than the texel (h > 1/2).
// A footprint's part past an edge below this fraction is a rounding sliver
// (nested grids put a footprint's edges on the texel's, up to rounding).
constexpr double kSliver = 1e-9;

bool splitFootprint(double x, double h, double& left, double& mid, double& right) {
    if (h > 0.5) return false;
    const double c = std::floor(x);
    left = std::max(0.0, c - (x - h)) / (2 * h);
    right = std::max(0.0, (x + h) - (c + 1)) / (2 * h);
    mid = 1.0 - left - right;
    return true;
}

}  // namespace

SplatSums splatTexels(const Image& level, Layout from, Layout to, int W, int H, const dmat3& worldFromFile,
                      const HotMask* sun, int levelScale, const ExecOptions& exec) {
    constexpr int S = SplatSums::kStride;
    SplatSums out;
    out.width = W;
    out.height = H;
    const std::size_t texels = std::size_t(W) * H;
    const LayoutMap sm(from, level.width, level.height), dm(to, W, H);
    const bool rotate = worldFromFile != dmat3(1.0);
    const bool latlongPair = from == Layout::latlong && to == Layout::latlong && !rotate;
    const Neighbours nb{to, W, H, isCubeLayout(to) ? cubeFaceSize(to, W, H) : 0};
    const bool sunFlags = sun && sun->any && from == Layout::latlong && !latlongPair;

    // Output texels: solid angle (isotropic extent), and for latlong the
    // extent along v (pi / H) and the azimuthal one per radian of sin(theta).
    std::vector<double> outSr(texels);
    for (int j = 0; j < H; ++j)
        for (int i = 0; i < W; ++i) outSr[std::size_t(j) * W + i] = dm.texelSolidAngle(i, j);
    const double outLenV = kPi / H, outLenUPerSin = kTwoPi / W;

    // Source texel directions: latlong separably (a row's height and radius,
    // a column's horizontal unit vector), other layouts through LayoutMap.
    const int SW = level.width, SH = level.height;
    std::vector<double> rowY, rowR, rowSr, colX, colZ;
    if (from == Layout::latlong) {
        rowY.resize(SH), rowR.resize(SH), rowSr.resize(SH), colX.resize(SW), colZ.resize(SW);
        for (int j = 0; j < SH; ++j) {
            dvec3 w;
            sm.texelDirection(0, j, w);
            rowY[j] = w.y;
            rowR[j] = std::sqrt(std::max(0.0, 1.0 - w.y * w.y));
            rowSr[j] = sm.texelSolidAngle(0, j);
        }
        for (int i = 0; i < SW; ++i) {
            dvec3 w;
            sm.texelDirection(i, SH / 2, w);
            const double r = std::sqrt(w.x * w.x + w.z * w.z);
            colX[i] = w.x / r;
            colZ[i] = w.z / r;
        }
    }

    // Bands: a fixed count from the sizes (at most 4, and at most 128 MB of
    // accumulators), each summed in row order.
    const double bandBytes = double(texels) * S * sizeof(double);
    const int bands = std::clamp(static_cast<int>(std::min(4.0, (128.0 * (1 << 20)) / bandBytes)), 1, std::max(1, SH));
    std::vector<std::vector<double>> acc(bands);

    auto splatBand = [&](int b) {
        std::vector<double>& sums = acc[b];
        sums.assign(texels * S, 0.0);
        const int j0 = static_cast<int>(static_cast<long long>(SH) * b / bands);
        const int j1 = static_cast<int>(static_cast<long long>(SH) * (b + 1) / bands);
        for (int j = j0; j < j1; ++j) {
            const float* row = level.row(j);
            for (int i = 0; i < SW; ++i) {
                dvec3 w;
                double sr;
                if (from == Layout::latlong) {
                    w = dvec3(rowR[j] * colX[i], rowY[j], rowR[j] * colZ[i]);
                    sr = rowSr[j];
                } else {
                    sr = sm.texelSolidAngle(i, j);
                    if (!(sr > 0.0) || !sm.texelDirection(i, j, w)) continue;
                }
                if (rotate) w = worldFromFile * w;
                // latlong outputs: the texel's own grid position (nested
                // latlongs) or the polynomial atan2 (maps.h, 2e-8 rad: 1e-5
                // of a 4096 texel); others through the layout's inverse map
                dvec2 uv;
                if (latlongPair)
                    uv = dvec2((i + 0.5) / SW, (j + 0.5) / SH);
                else if (to == Layout::latlong)
                    uv = dvec2(0.5 - fastAtan2(w.x, w.z) / kTwoPi,
                               0.5 - fastAtan2(w.y, std::sqrt(w.x * w.x + w.z * w.z)) / kPi);
                else
                    uv = dm.toUv(w);
                const double x = uv.x * W, y = uv.y * H;
                const int ti = std::clamp(static_cast<int>(x), 0, W - 1), tj = std::clamp(static_cast<int>(y), 0, H - 1);
                const std::size_t t = std::size_t(tj) * W + ti;
                if (!(outSr[t] > 0.0)) continue;  // landed on an empty texel (rounding at a disc's rim)
                // Footprint half-widths in output texels.
                double hx, hy;
                if (latlongPair) {  // same latitude: the sines of both extents cancel
                    hx = 0.5 * double(W) / SW;
                    hy = 0.5 * double(H) / SH;
                } else if (to == Layout::latlong) {
                    const double len = std::sqrt(sr);
                    const double sinTheta = std::sqrt(std::max(0.0, 1.0 - w.y * w.y));
                    hx = 0.5 * len / std::max(outLenUPerSin * sinTheta, 1e-300);
                    hy = 0.5 * len / outLenV;
                } else {
                    hx = hy = 0.5 * std::sqrt(sr / outSr[t]);
                }
                const float* p = row + std::size_t(i) * level.channels;
                if (sunFlags && sun->at((i + 0.5) * levelScale, (j + 0.5) * levelScale)) sums[t * S + 4] += 1.0;
                double fx[3], fy[3];
                if (!splitFootprint(x, hx, fx[0], fx[1], fx[2]) || !splitFootprint(y, hy, fy[0], fy[1], fy[2])) {
                    double* q = sums.data() + t * S;  // too wide: kept here, and the texel flagged
                    for (int c = 0; c < 3; ++c) q[c] += sr * p[c];
                    q[3] += sr;
                    q[4] += 1.0;
                    continue;
                }
                if (fx[1] == 1.0 && fy[1] == 1.0) {  // inside the texel (most footprints)
                    double* q = sums.data() + t * S;
                    for (int c = 0; c < 3; ++c) q[c] += sr * p[c];
                    q[3] += sr;
                    continue;
                }
                for (int dj = -1; dj <= 1; ++dj) {
                    if (fy[dj + 1] <= 0.0) continue;
                    for (int di = -1; di <= 1; ++di) {
                        if (fx[di + 1] <= 0.0) continue;
                        long long n = (di == 0 && dj == 0) ? static_cast<long long>(t) : nb.index(ti, tj, di, dj);
                        const double wgt = sr * fx[di + 1] * fy[dj + 1];
                        if (n < 0 || !(outSr[std::size_t(n)] > 0.0)) {
                            // past a cube face's edge or a pole: kept here, and
                            // the texel flagged unless the part is a rounding
                            // sliver (its neighbour there misses the part, and
                            // is flagged by its own footprints)
                            n = static_cast<long long>(t);
                            if (fx[di + 1] * fy[dj + 1] > kSliver) sums[t * S + 4] += 1.0;
                        }
                        double* q = sums.data() + std::size_t(n) * S;
                        for (int c = 0; c < 3; ++c) q[c] += wgt * p[c];
                        q[3] += wgt;
                    }
                }
            }
        }
    };
    std::atomic<int> done{0};
    auto band = [&](int b) {
        splatBand(b);
        if (exec.progress) exec.progress(0.9 * (done.fetch_add(1) + 1) / bands);  // the gather of flagged texels: the rest
    };
    auto run = [&] {
        if (exec.threads == 1 || bands == 1) {
            for (int b = 0; b < bands; ++b) band(b);
        } else {
            tbb::parallel_for(0, bands, band);
        }
    };
    if (exec.threads > 1) {
        tbb::task_arena arena(exec.threads);
        arena.execute(run);
    } else {
        run();
    }
    out.sums = std::move(acc[0]);
    for (int b = 1; b < bands; ++b)
        for (std::size_t k = 0; k < out.sums.size(); ++k) out.sums[k] += acc[b][k];
    return out;
}

}  // namespace ibl::detail
