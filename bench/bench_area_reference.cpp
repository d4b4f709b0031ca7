// The exact box average of the filter report's conversion reference
// (libibl/src/area_reference.h): time per output texel, one thread, over
// every texel of the output (its counter "us_per_texel").
//   build/bench/ibl_bench --benchmark_filter=AreaReference
#include <benchmark/benchmark.h>

#include "area_reference.h"
#include "ibl/layout.h"

using namespace ibl;

namespace {

void BM_AreaReference(benchmark::State& state, Layout from, long long sourceSize, long long face) {
    const auto ss = layoutImageSize(from, sourceSize).value();
    const auto os = layoutImageSize(Layout::vstrip, face).value();
    Image src(ss.width, ss.height, 3, 0.5f);
    long long texels = 0;
    for (auto _ : state) {
        double sum = 0;
        for (int j = 0; j < os.height; ++j)
            for (int i = 0; i < os.width; ++i) {
                double rgb[3];
                detail::exactBoxTexelAverage(src, from, Layout::vstrip, os.width, os.height, dmat3(1.0), i, j, rgb);
                sum += rgb[0];
            }
        benchmark::DoNotOptimize(sum);
        texels += static_cast<long long>(os.width) * os.height;
    }
    state.counters["us_per_texel"] =
        benchmark::Counter(static_cast<double>(texels) * 1e-6, benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
// the report's largest exhaustive case (every texel of a 64^2-face cube) from
// a 1024 x 512 probe, ~1:1 (256^2), and a cube source (6 x 256^2)
BENCHMARK_CAPTURE(BM_AreaReference, latlong1024_to_vstrip64, Layout::latlong, 1024, 64)
    ->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_AreaReference, latlong1024_to_vstrip16, Layout::latlong, 1024, 16)
    ->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_AreaReference, latlong1024_to_vstrip256, Layout::latlong, 1024, 256)
    ->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_AreaReference, vstrip256_to_vstrip64, Layout::vstrip, 256, 64)
    ->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
