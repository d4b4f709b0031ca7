// The levels of a tiled MIP-mapped EXR beyond a given chain (codec.h):
// OpenEXR's ROUND_DOWN pyramid and the solid-angle averages that fill it.
//
// Derivation: level k+1 texel (i, j) of a W' x H' level covers the source
// texels of columns [floor(i W / W'), floor((i + 1) W / W')) and rows
// likewise (W = 2 W' or 2 W' + 1 under ROUND_DOWN: 2 or 3 texels a side).
// Each source texel s has a weight w_s, its solid angle in sr (exact, from
// LayoutMap::texelSolidAngle, at the last level of the chain); the average
// of L over the union of the covered texels is sum(w_s L_s) / sum(w_s), and
// the new texel's weight is sum(w_s), so every level keeps the exact solid
// angles of what it covers (also once the level is no longer a layout
// image, e.g. a 1 x 3 level of a 1 x 6 cube). Sums in double.
#include <algorithm>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "codec.h"
#include "ibl/layout.h"

namespace ibl::detail {

int exrMipLevelCount(int width, int height) {
    int levels = 1;
    for (int m = std::max(width, height); m > 1; m >>= 1) ++levels;  // floor(log2(max)) + 1
    return levels;
}

std::pair<int, int> exrMipLevelSize(int width, int height, int level) {
    return {std::max(1, width >> level), std::max(1, height >> level)};
}

namespace {

// The source range [first, last) of destination index i of n, from m.
std::pair<int, int> covered(int i, int n, int m) {
    return {static_cast<int>(std::int64_t(i) * m / n), static_cast<int>(std::int64_t(i + 1) * m / n)};
}

Image reduce(const Image& src, const std::vector<double>& srcWeight, int width, int height, std::vector<double>& dstWeight) {
    Image dst(width, height, src.channels);
    dstWeight.assign(std::size_t(width) * height, 0.0);
    tbb::parallel_for(tbb::blocked_range<int>(0, height), [&](const tbb::blocked_range<int>& rows) {
        for (int j = rows.begin(); j != rows.end(); ++j) {
            const auto [j0, j1] = covered(j, height, src.height);
            for (int i = 0; i < width; ++i) {
                const auto [i0, i1] = covered(i, width, src.width);
                double acc[4] = {0, 0, 0, 0}, wsum = 0;
                for (int y = j0; y < j1; ++y)
                    for (int x = i0; x < i1; ++x) {
                        const double w = srcWeight[std::size_t(y) * src.width + x];
                        const float* p = src.at(x, y);
                        for (int c = 0; c < src.channels; ++c) acc[c] += w * p[c];
                        wsum += w;
                    }
                float* q = dst.at(i, j);
                for (int c = 0; c < src.channels; ++c) q[c] = wsum > 0 ? static_cast<float>(acc[c] / wsum) : 0.0f;
                dstWeight[std::size_t(j) * width + i] = wsum;
            }
        }
    });
    return dst;
}

}  // namespace

std::vector<Image> exrMipTail(const Image& last, Layout layout, int lastLevel, int width0, int height0) {
    std::vector<double> weight(last.pixelCount());
    const LayoutMap map(layout, last.width, last.height);
    for (int j = 0; j < last.height; ++j)
        for (int i = 0; i < last.width; ++i) weight[std::size_t(j) * last.width + i] = map.texelSolidAngle(i, j);
    std::vector<Image> tail;
    std::vector<double> next;
    const int count = exrMipLevelCount(width0, height0);
    for (int k = lastLevel + 1; k < count; ++k) {
        const auto [w, h] = exrMipLevelSize(width0, height0, k);
        tail.push_back(reduce(tail.empty() ? last : tail.back(), weight, w, h, next));
        weight.swap(next);
    }
    return tail;
}

}  // namespace ibl::detail
