// Conversions that map texels onto texels: see convert_exact.h.
#include "convert_exact.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "parallel.h"

namespace ibl::detail {
namespace {

// An output texel centre must land this close to a source texel centre, in
// source texels, for the map to be a copy.
constexpr double kTexelTolerance = 1e-6;
// Matrix entries this close to 0 or +-1 are taken as exactly that.
constexpr double kEntryTolerance = 1e-12;
// The check runs along about this many full rows and columns per block.
constexpr int kCheckLines = 16;

// The map from output texel centres to source texel coordinates (texel
// centres at integers), through the layouts' own maps.
struct TexelGeometry {
    LayoutMap out, src;
    dmat3 fileFromWorld;
    bool wrapX;  // latlong source: columns wrap modulo the width

    // Source coordinates of output texel (i, j)'s centre; false when that
    // centre holds no data.
    bool sourceOf(int i, int j, dvec2& xy) const {
        dvec3 w;
        if (!out.texelDirection(i, j, w)) return false;
        const dvec2 uv = src.toUv(fileFromWorld * w);
        xy = {uv.x * src.width() - 0.5, uv.y * src.height() - 0.5};
        return true;
    }
    // x - y for source columns, taken into [-W/2, W/2] when they wrap.
    double columnDelta(double x, double y) const {
        double d = x - y;
        if (wrapX) d -= src.width() * std::round(d / src.width());
        return d;
    }
    int wrapColumn(long long x) const {
        if (!wrapX) return static_cast<int>(x);
        const long long w = src.width();
        return static_cast<int>(((x % w) + w) % w);
    }
};

bool nearInteger(double x, int& k) {
    const double r = std::round(x);
    k = static_cast<int>(r);
    return std::fabs(x - r) <= kTexelTolerance;
}

bool isUnitStep(const int s[2]) { return std::abs(s[0]) + std::abs(s[1]) == 1; }

// Source texel of block texel (a, b) by the block's affine prediction.
void predict(const TexelGeometry& g, const TexelBlock& blk, int a, int b, int& px, int& py) {
    px = g.wrapColumn(static_cast<long long>(blk.sx) + static_cast<long long>(a) * blk.stepX[0] +
                      static_cast<long long>(b) * blk.stepY[0]);
    py = blk.sy + a * blk.stepX[1] + b * blk.stepY[1];
}

// Origin and steps of the block from its centre texel and two neighbours.
bool deriveBlock(const TexelGeometry& g, TexelBlock& blk) {
    const int ci = blk.x0 + blk.width / 2, cj = blk.y0 + blk.height / 2;
    dvec2 c;
    int cx, cy;
    if (!g.sourceOf(ci, cj, c) || !nearInteger(c.x, cx) || !nearInteger(c.y, cy)) return false;
    // the source step per output step (di, dj), from the neighbour inside the block
    auto stepAlong = [&](int di, int dj, int step[2]) {
        const bool ahead = ci + di < blk.x0 + blk.width && cj + dj < blk.y0 + blk.height;
        const int sign = ahead ? 1 : -1;
        dvec2 n;
        int nx, ny;
        if (!g.sourceOf(ci + sign * di, cj + sign * dj, n)) return false;
        if (!nearInteger(cx + g.columnDelta(n.x, cx), nx) || !nearInteger(n.y, ny)) return false;
        step[0] = sign * (nx - cx);
        step[1] = sign * (ny - cy);
        return isUnitStep(step);
    };
    if (blk.width > 1 && !stepAlong(1, 0, blk.stepX)) return false;
    if (blk.height > 1 && !stepAlong(0, 1, blk.stepY)) return false;
    if (blk.width > 1 && blk.height > 1 && blk.stepX[0] * blk.stepY[0] + blk.stepX[1] * blk.stepY[1] != 0)
        return false;
    const int a = ci - blk.x0, b = cj - blk.y0;
    blk.sx = g.wrapColumn(static_cast<long long>(cx) - static_cast<long long>(a) * blk.stepX[0] -
                          static_cast<long long>(b) * blk.stepY[0]);
    blk.sy = cy - a * blk.stepX[1] - b * blk.stepY[1];
    return true;
}

// Is block texel (a, b) where the prediction says, through the layouts' maps?
bool texelAgrees(const TexelGeometry& g, const TexelBlock& blk, int a, int b) {
    int px, py;
    predict(g, blk, a, b, px, py);
    if (px < 0 || py < 0 || px >= g.src.width() || py >= g.src.height()) return false;
    const int i = blk.x0 + a, j = blk.y0 + b;
    dvec2 xy;
    if (g.sourceOf(i, j, xy))
        return std::fabs(g.columnDelta(xy.x, px)) <= kTexelTolerance && std::fabs(xy.y - py) <= kTexelTolerance;
    // no data at the centre: a disc's rim texel must read a rim texel
    return !g.out.texelValid(i, j) || g.src.texelValid(px, py);
}

// Indices 0, s, 2s, ... and n - 1 with s about n / kCheckLines (all of 0..n-1 when n <= kCheckLines).
std::vector<int> checkLines(int n) {
    const int s = std::max(1, (n - 1) / kCheckLines);
    std::vector<int> v;
    for (int k = 0; k < n; k += s) v.push_back(k);
    if (v.back() != n - 1) v.push_back(n - 1);
    return v;
}

bool blockAgrees(const TexelGeometry& g, const TexelBlock& blk) {
    for (int b : checkLines(blk.height))
        for (int a = 0; a < blk.width; ++a)
            if (!texelAgrees(g, blk, a, b)) return false;
    for (int a : checkLines(blk.width))
        for (int b = 0; b < blk.height; ++b)
            if (!texelAgrees(g, blk, a, b)) return false;
    return true;
}

// Disc layouts: the columns of each block row that hold data. In a row of a
// disc they are one run around the disc's centre column, so each end is a
// binary search for where validity starts.
void findDataSpans(const LayoutMap& out, TexelBlock& blk) {
    const int mid = blk.width / 2;
    blk.dataBegin.assign(blk.height, 0);
    blk.dataEnd.assign(blk.height, 0);
    for (int b = 0; b < blk.height; ++b) {
        const int j = blk.y0 + b;
        auto valid = [&](int a) { return out.texelValid(blk.x0 + a, j); };
        if (!valid(mid)) continue;  // the row misses the disc
        int lo = 0, hi = mid;  // first valid column in [0, mid]
        while (lo < hi) {
            const int m = (lo + hi) / 2;
            if (valid(m)) hi = m; else lo = m + 1;
        }
        blk.dataBegin[b] = lo;
        lo = mid, hi = blk.width - 1;  // last valid column in [mid, width - 1]
        while (lo < hi) {
            const int m = (lo + hi + 1) / 2;
            if (valid(m)) lo = m; else hi = m - 1;
        }
        blk.dataEnd[b] = lo + 1;
    }
}

// A latlong block whose source columns wrap, cut into blocks that do not
// (rows go onto rows there: stepX is (+-1, 0), stepY (0, +-1)).
void splitAtWrap(const TexelBlock& blk, int srcWidth, std::vector<TexelBlock>& outBlocks) {
    int a = 0, sx = blk.sx;
    while (a < blk.width) {
        const int run = std::min(blk.width - a, blk.stepX[0] > 0 ? srcWidth - sx : sx + 1);
        TexelBlock part = blk;
        part.x0 = blk.x0 + a;
        part.width = run;
        part.sx = sx;
        outBlocks.push_back(part);
        a += run;
        sx = ((sx + run * blk.stepX[0]) % srcWidth + srcWidth) % srcWidth;
    }
}

// The matrix the blocks need, or nullopt when no texel map is possible.
std::optional<dmat3> admissibleMatrix(Layout from, Layout to, const dmat3& m) {
    if (from == Layout::latlong && to == Layout::latlong) {
        // rows onto rows: source y = +-y, x and z not mixed with y
        // (GLM is column-major: m[col][row])
        dmat3 r = m;
        for (int k = 0; k < 3; ++k) {
            if (k == 1) continue;
            if (std::fabs(r[k][1]) > kEntryTolerance || std::fabs(r[1][k]) > kEntryTolerance) return std::nullopt;
            r[k][1] = r[1][k] = 0.0;
        }
        if (std::fabs(std::fabs(r[1][1]) - 1.0) > kEntryTolerance) return std::nullopt;
        r[1][1] = r[1][1] > 0 ? 1.0 : -1.0;
        return r;
    }
    return snapSignedPermutation(m);
}

}  // namespace

std::optional<dmat3> snapSignedPermutation(const dmat3& m) {
    dmat3 r(0.0);
    int rowUsed[3] = {0, 0, 0};
    for (int col = 0; col < 3; ++col) {
        int nonzero = 0;
        for (int row = 0; row < 3; ++row) {
            const double x = m[col][row];
            if (std::fabs(x) <= kEntryTolerance) continue;
            if (!(std::fabs(std::fabs(x) - 1.0) <= kEntryTolerance)) return std::nullopt;  // also NaN
            r[col][row] = x > 0 ? 1.0 : -1.0;
            ++nonzero;
            ++rowUsed[row];
        }
        if (nonzero != 1) return std::nullopt;
    }
    for (int used : rowUsed)
        if (used != 1) return std::nullopt;
    return r;
}

std::optional<TexelPermutation> findTexelPermutation(Layout from, int srcWidth, int srcHeight, Layout to,
                                                     int dstWidth, int dstHeight, const dmat3& fileFromWorld) {
    if (!checkLayoutSize(from, srcWidth, srcHeight).ok() || !checkLayoutSize(to, dstWidth, dstHeight).ok())
        return std::nullopt;
    const bool cubes = isCubeLayout(from) && isCubeLayout(to);
    if (cubes ? cubeFaceSize(from, srcWidth, srcHeight) != cubeFaceSize(to, dstWidth, dstHeight)
              : (from != to || srcWidth != dstWidth || srcHeight != dstHeight))
        return std::nullopt;
    const std::optional<dmat3> m = admissibleMatrix(from, to, fileFromWorld);
    if (!m) return std::nullopt;
    const TexelGeometry g{LayoutMap(to, dstWidth, dstHeight), LayoutMap(from, srcWidth, srcHeight), *m,
                          from == Layout::latlong};

    // the blocks on which a texel map is affine
    TexelPermutation p;
    std::vector<TexelBlock> blocks;
    auto block = [&](int x0, int y0, int w, int h) {
        TexelBlock b;
        b.x0 = x0, b.y0 = y0, b.width = w, b.height = h;
        blocks.push_back(b);
    };
    if (isCubeLayout(to)) {
        const CubeGrid& grid = cubeGrid(to);
        const int n = cubeFaceSize(to, dstWidth, dstHeight);
        bool used[6][6] = {};
        for (const CubeCell& cell : grid.cells) {
            block(cell.col * n, cell.row * n, n, n);
            used[cell.row][cell.col] = true;
        }
        for (int row = 0; row < grid.rows; ++row)
            for (int col = 0; col < grid.cols; ++col)
                if (!used[row][col]) p.emptyRects.push_back({col * n, row * n, n, n});
    } else if (to == Layout::paraboloid) {
        block(0, 0, dstHeight, dstHeight);
        block(dstHeight, 0, dstHeight, dstHeight);
    } else {
        block(0, 0, dstWidth, dstHeight);
    }

    const bool discs = hasEmptyTexels(to) && !isCubeLayout(to);
    for (TexelBlock& b : blocks) {
        if (!deriveBlock(g, b) || !blockAgrees(g, b)) return std::nullopt;
        if (discs) findDataSpans(g.out, b);
        if (g.wrapX) {
            if (b.stepX[1] != 0 || b.stepY[0] != 0) return std::nullopt;  // rows go onto rows
            splitAtWrap(b, srcWidth, p.blocks);
        } else {
            p.blocks.push_back(std::move(b));
        }
    }
    return p;
}

void copyTexelPermutation(const TexelPermutation& p, const Image& src, Image& dst, const ExecOptions& exec) {
    // one task per band of kBand rows of a block or empty rectangle
    constexpr int kBand = 16;
    struct Task {
        int item, b0, b1;  // item < blocks: a block, else an empty rectangle
    };
    std::vector<Task> tasks;
    const int nBlocks = static_cast<int>(p.blocks.size());
    auto addBands = [&](int item, int height) {
        for (int b = 0; b < height; b += kBand) tasks.push_back({item, b, std::min(height, b + kBand)});
    };
    for (int k = 0; k < nBlocks; ++k) addBands(k, p.blocks[k].height);
    for (int k = 0; k < static_cast<int>(p.emptyRects.size()); ++k) addBands(nBlocks + k, p.emptyRects[k].height);

    const int sc = src.channels, dc = dst.channels;
    auto clear = [&](float* out, int count) { std::fill(out, out + std::size_t(count) * dc, 0.0f); };
    auto copyRow = [&](const TexelBlock& blk, int b) {
        const int begin = blk.dataBegin.empty() ? 0 : blk.dataBegin[b];
        const int end = blk.dataEnd.empty() ? blk.width : blk.dataEnd[b];
        float* out = dst.at(blk.x0, blk.y0 + b);
        if (end <= begin) {
            clear(out, blk.width);
            return;
        }
        clear(out, begin);
        clear(out + std::size_t(end) * dc, blk.width - end);
        const int sx = blk.sx + begin * blk.stepX[0] + b * blk.stepY[0];
        const int sy = blk.sy + begin * blk.stepX[1] + b * blk.stepY[1];
        const float* in = src.at(sx, sy);
        out += std::size_t(begin) * dc;
        const int n = end - begin;
        if (sc == 3 && dc == 3 && blk.stepX[0] == 1 && blk.stepX[1] == 0) {
            std::memcpy(out, in, sizeof(float) * 3 * std::size_t(n));
            return;
        }
        // source texels along the step: +-1 texel in x, or +-1 row in y
        const std::ptrdiff_t step = (std::ptrdiff_t(blk.stepX[1]) * src.width + blk.stepX[0]) * sc;
        for (int a = 0; a < n; ++a, out += dc) {
            const float* t = in + a * step;
            out[0] = t[0], out[1] = t[1], out[2] = t[2];
            if (dc == 4) out[3] = 1.0f;
        }
    };
    parallelRows(static_cast<int>(tasks.size()), double(kBand) * dst.width, exec, [&](int t0, int t1) {
        for (int t = t0; t < t1; ++t) {
            const Task& task = tasks[t];
            for (int b = task.b0; b < task.b1; ++b) {
                if (task.item < nBlocks) {
                    copyRow(p.blocks[task.item], b);
                } else {
                    const TexelRect& r = p.emptyRects[task.item - nBlocks];
                    clear(dst.at(r.x0, r.y0 + b), r.width);
                }
            }
        }
    });
}

}  // namespace ibl::detail
