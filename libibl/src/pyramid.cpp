// Source mip pyramid (sampler.h): exact solid-angle-weighted 2 x 2 averages.
#include "parallel.h"
#include "sampler.h"

namespace ibl::detail {

namespace {

bool halves(Layout l, int W, int H) {
    if (isCubeLayout(l)) return cubeFaceSize(l, W, H) % 2 == 0 && cubeFaceSize(l, W, H) >= 2;
    if (l == Layout::latlong || l == Layout::paraboloid) return H % 2 == 0 && H >= 2;
    return W % 2 == 0 && W >= 2;
}

Image halve(const Image& src, Layout l, const ExecOptions& exec) {
    const int W = src.width / 2, H = src.height / 2;
    Image dst(W, H, src.channels);
    LayoutMap fine(l, src.width, src.height);
    const bool disc = l == Layout::sphere || l == Layout::angular || l == Layout::paraboloid;
    parallelRows(H, 4.0 * W, exec, [&](int j0, int j1) {
        for (int j = j0; j < j1; ++j)
            for (int i = 0; i < W; ++i) {
                double acc[3] = {0, 0, 0}, wsum = 0;
                for (int k = 0; k < 4; ++k) {
                    int ci = 2 * i + (k & 1), cj = 2 * j + (k >> 1);
                    double sr = fine.texelSolidAngle(ci, cj);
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
