// SH projection benchmarks (issue: order 2 of a 1024 x 512 probe in under
// 5 ms in the library), next to a memcpy of the probe's bytes measured in
// the same run (the memory-bandwidth floor of any projection that reads
// the probe once).
//   build/bench/ibl_bench --benchmark_filter=Sh
#include <benchmark/benchmark.h>

#include <cstring>
#include <vector>

#include "ibl/sh.h"
#include "ibl/synth.h"

using namespace ibl;

namespace {

const Image& sunProbe1k() {
    static Image img = [] {
        auto r = synthesize(SynthKind::sunsky, synthDefaults(SynthKind::sunsky), Layout::latlong, 1024);
        return std::move(r).value();
    }();
    return img;
}

void BM_ShMemcpyBaseline1k(benchmark::State& state) {
    const Image& src = sunProbe1k();
    std::vector<float> sink(src.pixels.size());
    for (auto _ : state) {
        std::memcpy(sink.data(), src.pixels.data(), src.pixels.size() * sizeof(float));
        benchmark::DoNotOptimize(sink.data());
    }
}
BENCHMARK(BM_ShMemcpyBaseline1k)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_ShProject(benchmark::State& state, int order, int threads) {
    const Image& src = sunProbe1k();
    ExecOptions exec;
    exec.threads = threads;
    for (auto _ : state) {
        auto p = shProject(src, Layout::latlong, order, exec);
        if (!p) state.SkipWithError(p.error().message.c_str());
        benchmark::DoNotOptimize(p);
    }
}
BENCHMARK_CAPTURE(BM_ShProject, latlong1024x512_order2, 2, 0)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_ShProject, latlong1024x512_order2_1thread, 2, 1)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_ShProject, latlong1024x512_order8, 8, 0)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
