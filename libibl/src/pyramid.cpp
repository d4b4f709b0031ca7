// Source mip pyramid (sampler.h): exact solid-angle-weighted 2 x 2 averages.
#include <algorithm>
#include <cmath>

#include "maps.h"
#include "parallel.h"
#include "sampler.h"

namespace ibl::detail {

namespace {

bool halves(Layout l, int W, int H) {
    if (isCubeLayout(l)) return cubeFaceSize(l, W, H) % 2 == 0 && cubeFaceSize(l, W, H) >= 2;
    if (hasHalfHeight(l)) return H % 2 == 0 && H >= 2;
    return W % 2 == 0 && W >= 2;
}

Image halve(const Image& src, Layout l, const ExecOptions& exec) {
    const int W = src.width / 2, H = src.height / 2;
    Image dst(W, H, src.channels);
    LayoutMap fine(l, src.width, src.height);
    const bool disc = isDiscLayout(l);
    // latlong: a texel's solid angle depends on its row only
    std::vector<double> rowSr;
    if (l == Layout::latlong)
        for (int j = 0; j < src.height; ++j) rowSr.push_back(fine.texelSolidAngle(0, j));
    parallelRows(H, 4.0 * W, exec, [&](int j0, int j1) {
        for (int j = j0; j < j1; ++j)
            for (int i = 0; i < W; ++i) {
                double acc[3] = {0, 0, 0}, wsum = 0;
                for (int k = 0; k < 4; ++k) {
                    int ci = 2 * i + (k & 1), cj = 2 * j + (k >> 1);
                    double sr = rowSr.empty() ? fine.texelSolidAngle(ci, cj) : rowSr[std::size_t(cj)];
                    if (!(sr > 0) || (disc && !discTexelHasData(ci % src.height, cj, src.height))) continue;
                    const float* p = src.at(ci, cj);
                    for (int c = 0; c < 3; ++c) acc[c] += sr * p[c];
                    wsum += sr;
                }
                float* q = dst.at(i, j);
                for (int c = 0; c < 3; ++c) q[c] = wsum > 0 ? static_cast<float>(acc[c] / wsum) : 0.0f;
                if (dst.channels == 4) q[3] = wsum > 0 ? 1.0f : 0.0f;
            }
    });
    return dst;
}

}  // namespace

BlockStats blockStats(const Image& src, const ExecOptions& exec) {
    BlockStats st;
    const int B = HotMask::kHotBlock;
    st.width = src.width, st.height = src.height;
    st.bw = (src.width + B - 1) / B;
    st.bh = (src.height + B - 1) / B;
    st.max.assign(std::size_t(st.bw) * st.bh, 0.0);
    st.mean.assign(st.max.size(), 0.0);
    std::vector<double>&blockMax = st.max, &blockMean = st.mean;
    ExecOptions quiet = exec;
    quiet.progress = nullptr;
    parallelEachRow(st.bh, quiet, [&](int bj) {
        for (int bi = 0; bi < st.bw; ++bi) {
            double sum = 0, mx = 0;
            int n = 0;
            for (int j = bj * B; j < std::min(src.height, (bj + 1) * B); ++j)
                for (int i = bi * B; i < std::min(src.width, (bi + 1) * B); ++i) {
                    const float* p = src.at(i, j);
                    double l = luminance(p);
                    if (!std::isfinite(l)) continue;
                    sum += l;
                    mx = std::max(mx, l);
                    ++n;
                }
            blockMax[std::size_t(bj) * st.bw + bi] = mx;
            blockMean[std::size_t(bj) * st.bw + bi] = n > 0 ? sum / n : 0.0;
        }
    });
    return st;
}

HotMask buildHotMask(const BlockStats& st, double hotRatio, bool latlong) {
    HotMask m;
    const int B = HotMask::kHotBlock;
    m.bw = st.bw;
    m.bh = st.bh;
    const std::vector<double>&blockMax = st.max, &blockMean = st.mean;
    // A block is hot when its peak exceeds hotRatio times the mean of the
    // blocks around it within about one block of solid-angle-equivalent
    // width: on a latlong, blocks near the poles are wedges, so the window
    // spans ~1 / cos(latitude) blocks in longitude.
    std::vector<unsigned char> raw(blockMax.size(), 0);
    for (int bj = 0; bj < m.bh; ++bj) {
        int k = 0;
        if (latlong) {
            double beta = kPi * (0.5 - (bj + 0.5) * B / double(st.height));
            k = std::min(m.bw / 2, static_cast<int>(std::ceil(0.5 / std::max(std::cos(beta), 1e-3))) - 1);
            k = std::max(k, 0);
        }
        for (int bi = 0; bi < m.bw; ++bi) {
            double sum = 0;
            for (int d = -k; d <= k; ++d) sum += blockMean[std::size_t(bj) * m.bw + ((bi + d) % m.bw + m.bw) % m.bw];
            double mean = sum / (2 * k + 1), mx = blockMax[std::size_t(bj) * m.bw + bi];
            raw[std::size_t(bj) * m.bw + bi] = mx > 0 && mx > hotRatio * mean;
        }
    }
    m.hot.assign(raw.size(), 0);
    for (int bj = 0; bj < m.bh; ++bj)
        for (int bi = 0; bi < m.bw; ++bi) {
            if (!raw[std::size_t(bj) * m.bw + bi]) continue;
            m.any = true;
            for (int dj = -1; dj <= 1; ++dj)
                for (int di = -1; di <= 1; ++di) {
                    int j = std::clamp(bj + dj, 0, m.bh - 1), i = (bi + di + m.bw) % m.bw;
                    m.hot[std::size_t(j) * m.bw + i] = 1;
                }
        }
    return m;
}

Pyramid buildPyramid(const Image& src, Layout layout, int maxLevel, const ExecOptions& exec) {
    Pyramid p{layout, &src, {}};
    ExecOptions quiet = exec;
    quiet.progress = nullptr;
    while (p.levels() <= maxLevel) {
        const Image& top = p.level(p.levels() - 1);
        if (!halves(layout, top.width, top.height)) break;
        p.upper.push_back(halve(top, layout, quiet));
    }
    return p;
}

}  // namespace ibl::detail
