// Conversion benchmarks. Each prints its time next to a memcpy of the same
// bytes measured in the same run (the memory-bandwidth limit of a
// conversion that reads the source once and writes the output once).
//   make bench   (or build/bench/ibl_bench --benchmark_filter=Convert)
#include <benchmark/benchmark.h>

#include <cstring>
#include <vector>

#include "ibl/convert.h"
#include "ibl/synth.h"

using namespace ibl;

namespace {

const Image& sunProbe4k() {
    static Image img = [] {
        SynthParams p = synthDefaults(SynthKind::sunsky);
        auto r = synthesize(SynthKind::sunsky, p, Layout::latlong, 4096);
        return std::move(r).value();
    }();
    return img;
}

// The bytes a conversion must at least move: read the source, write the output.
void BM_MemcpyBaseline(benchmark::State& state) {
    const Image& src = sunProbe4k();
    std::size_t outBytes = std::size_t(1024) * 1024 * 6 * 3 * sizeof(float);
    std::vector<float> dst(outBytes / sizeof(float));
    std::vector<float> sink(src.pixels.size());
    for (auto _ : state) {
        std::memcpy(sink.data(), src.pixels.data(), src.pixels.size() * sizeof(float));
        std::memcpy(dst.data(), src.pixels.data(), outBytes);
        benchmark::DoNotOptimize(sink.data());
        benchmark::DoNotOptimize(dst.data());
    }
    state.SetBytesProcessed(int64_t(state.iterations()) * int64_t(src.pixels.size() * sizeof(float) + outBytes));
}
BENCHMARK(BM_MemcpyBaseline)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_Convert(benchmark::State& state, Layout to, long long n, int threads) {
    const Image& src = sunProbe4k();
    auto size = layoutImageSize(to, n);
    Image dst(size->width, size->height, hasEmptyTexels(to) ? 4 : 3);
    ConvertOptions opt;
    opt.exec.threads = threads;
    for (auto _ : state) {
        Status st = convertInto(src, Layout::latlong, dst, to, opt);
        if (!st) state.SkipWithError(st.error().message.c_str());
        benchmark::DoNotOptimize(dst.pixels.data());
    }
    state.SetBytesProcessed(int64_t(state.iterations()) *
                            int64_t((src.pixels.size() + dst.pixels.size()) * sizeof(float)));
}
BENCHMARK_CAPTURE(BM_Convert, latlong4k_to_vstrip1024_1thread, Layout::vstrip, 1024, 1)
    ->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_Convert, latlong4k_to_vstrip1024, Layout::vstrip, 1024, 0)
    ->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_Convert, latlong4k_to_vstrip128, Layout::vstrip, 128, 0)
    ->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_Convert, latlong4k_to_vstrip32, Layout::vstrip, 32, 0)
    ->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_Convert, latlong4k_to_latlong256, Layout::latlong, 256, 0)
    ->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_Convert, latlong4k_to_octahedral512, Layout::octahedral, 512, 0)
    ->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_Convert, latlong4k_to_sphere512, Layout::sphere, 512, 0)
    ->Unit(benchmark::kMillisecond)->UseRealTime();

// Prints the ratio of the main conversion to the memcpy baseline.
class RatioReporter : public benchmark::ConsoleReporter {
public:
    void ReportRuns(const std::vector<Run>& runs) override {
        ConsoleReporter::ReportRuns(runs);
        for (const Run& r : runs) {
            double t = r.GetAdjustedRealTime();
            const std::string name = r.benchmark_name();
            if (name.rfind("BM_MemcpyBaseline", 0) == 0) memcpyMs_ = t;
            if (name.rfind("BM_ShMemcpyBaseline1k", 0) == 0) shMemcpyMs_ = t;
            if (name.find("latlong4k_to_vstrip1024") != std::string::npos && memcpyMs_ > 0)
                std::printf("  -> %s is %.1fx the memcpy of the same bytes (%.2f ms)\n", name.c_str(),
                            t / memcpyMs_, memcpyMs_);
            // the benchmarks run in milliseconds (Unit above)
            if (name.find("BM_ShProject/latlong1024x512_order2") != std::string::npos && shMemcpyMs_ > 0)
                std::printf("  -> %s: %.2f ms (target < 5 ms: %s), %.1fx the memcpy of the probe (%.3f ms)\n",
                            name.c_str(), t, t < 5.0 ? "met" : "NOT met", t / shMemcpyMs_, shMemcpyMs_);
        }
    }

private:
    double memcpyMs_ = 0, shMemcpyMs_ = 0;
};

}  // namespace

int main(int argc, char** argv) {
    benchmark::Initialize(&argc, argv);
    RatioReporter reporter;
    benchmark::RunSpecifiedBenchmarks(&reporter);
    benchmark::Shutdown();
    return 0;
}
