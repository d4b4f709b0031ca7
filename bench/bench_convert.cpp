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
// Every output layout at three sizes from the 4096 x 2048 source: the size
// of the same resolution (1024 faces, 4096 wide), a quarter of it and a
// sixteenth (per axis).
#define IBL_CONVERT_SIZES(name, layout, n)                                                                    \
    BENCHMARK_CAPTURE(BM_Convert, latlong4k_to_##name##_full, layout, n, 0)->Unit(benchmark::kMillisecond)->UseRealTime(); \
    BENCHMARK_CAPTURE(BM_Convert, latlong4k_to_##name##_quarter, layout, n / 4, 0)                           \
        ->Unit(benchmark::kMillisecond)->UseRealTime();                                                       \
    BENCHMARK_CAPTURE(BM_Convert, latlong4k_to_##name##_sixteenth, layout, n / 16, 0)                        \
        ->Unit(benchmark::kMillisecond)->UseRealTime();
IBL_CONVERT_SIZES(vstrip, Layout::vstrip, 1024)
IBL_CONVERT_SIZES(hcross, Layout::hcross, 1024)
IBL_CONVERT_SIZES(latlong, Layout::latlong, 4096)
IBL_CONVERT_SIZES(octahedral, Layout::octahedral, 2048)
IBL_CONVERT_SIZES(sphere, Layout::sphere, 2048)
IBL_CONVERT_SIZES(angular, Layout::angular, 2048)
IBL_CONVERT_SIZES(paraboloid, Layout::paraboloid, 4096)
#undef IBL_CONVERT_SIZES

// Prints each conversion's time over a memcpy of its own bytes (source +
// output), at the bandwidth the baseline measured in the same run, against
// the goals: 10x, and 5x for outputs of a quarter of the source's
// resolution or less.
class RatioReporter : public benchmark::ConsoleReporter {
public:
    void ReportRuns(const std::vector<Run>& runs) override {
        ConsoleReporter::ReportRuns(runs);
        for (const Run& r : runs) {
            double t = r.GetAdjustedRealTime();  // ms (Unit above)
            const std::string name = r.benchmark_name();
            if (name.rfind("BM_MemcpyBaseline", 0) == 0) {
                memcpyMs_ = t;
                bytesPerMs_ = r.counters.count("bytes_per_second") ? r.counters.at("bytes_per_second") / 1e3 : 0.0;
            }
            if (name.rfind("BM_ShMemcpyBaseline1k", 0) == 0) shMemcpyMs_ = t;
            if (name.rfind("BM_Convert/", 0) == 0 && bytesPerMs_ > 0 && r.counters.count("bytes_per_second")) {
                // SetBytesProcessed gave the case's own bytes per iteration
                const double bytes = r.counters.at("bytes_per_second") * t / 1e3;
                const double ratio = t / (bytes / bytesPerMs_);
                const bool small = name.find("quarter") != std::string::npos || name.find("sixteenth") != std::string::npos ||
                                   name.find("vstrip128") != std::string::npos || name.find("vstrip32") != std::string::npos;
                const double goal = small ? 5.0 : 10.0;
                std::printf("  -> %-52s %6.1fx the memcpy of its source + output (goal %.0fx: %s)\n", name.c_str(), ratio,
                            goal, ratio <= goal ? "met" : "NOT met");
            }
            if (name.find("BM_ShProject/latlong1024x512_order2") != std::string::npos && shMemcpyMs_ > 0)
                std::printf("  -> %s: %.2f ms (target < 5 ms: %s), %.1fx the memcpy of the probe (%.3f ms)\n",
                            name.c_str(), t, t < 5.0 ? "met" : "NOT met", t / shMemcpyMs_, shMemcpyMs_);
        }
    }

private:
    double memcpyMs_ = 0, shMemcpyMs_ = 0, bytesPerMs_ = 0;
};

}  // namespace

int main(int argc, char** argv) {
    benchmark::Initialize(&argc, argv);
    RatioReporter reporter;
    benchmark::RunSpecifiedBenchmarks(&reporter);
    benchmark::Shutdown();
    return 0;
}
