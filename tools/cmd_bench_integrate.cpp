// `ibl bench integrate [--probes A.exr,B.exr,synth:sunsky,...] [--quick] --out DIR
//  [--brdfs lambert,ggx:0.3,...] [--methods ...] [--samplers random,sobol]
//  [--samples 4,16,...] [--sh-orders ...] [--cube-sizes ...] [--queries N]
//  [--call-limit S] [--threads T] [--seed S] [--quiet]`:
// error against the `reference` quadrature versus time per query of every
// integrator of ibl/integrate.h, over a sweep of sample counts (SH orders and
// cube sizes for the two table-based methods). Writes DIR/results.csv,
// DIR/error_vs_time.png (through gnuplot, pngcairo terminal) and
// DIR/summary.md, each to a hidden temporary name renamed into place.
// (`ibl bench` itself, the list of benches: cmd_bench.cpp.)
//
// Measurement rules (also written into summary.md):
//   * Queries: query k of Q has its normal at point k of a Q-point spherical
//     Fibonacci set, and its view tilted from the normal by 0, 45 or 75
//     degrees (k mod 3) at azimuth k times the golden angle, so n.v >= 0.26.
//   * rel_rms = sqrt(mean over queries of |Lo - Lref|^2 / |Lref|^2), |.| the
//     Euclidean norm of the RGB triple, Lref from method `reference`.
//   * seconds_per_query = wall clock of one integrate() call on the whole
//     batch / Q (the median over repeats for calls shorter than kMinTimedSeconds).
//     The Monte Carlo methods run on one PreparedProbe per probe whose
//     per-probe tables (texel table, environment distribution, sun caps) a
//     warm-up call built before timing; sh and prefiltered run on a fresh
//     PreparedProbe, so building their table (SH projection, prefiltered
//     cube) is inside the timed call: amortised over the Q queries.
//   * cpu_seconds_per_query = the process CPU time (every thread) of the
//     same call / Q, the median over the same repeats; divided by the
//     threads, the wall time with the cores to itself.
//   * A sweep (one method, one BRDF, one probe) stops when the next call is
//     predicted to take over --call-limit seconds (predictNextCall); the
//     settings left out are listed.
#include <algorithm>
#include <array>
#include <chrono>
#include <ctime>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <unistd.h>

#include "bench_common.h"
#include "bench_plot.h"
#include "cli_common.h"
#include "cli_probe.h"
#include "ibl/integrate.h"
#include "ibl/sh.h"
#include "ibl/synth.h"

namespace ibl::cli {

namespace fs = std::filesystem;

namespace {

using Clock = std::chrono::steady_clock;

const char* const kQuickRealProbes[] = {"forest", "sunrise"};
constexpr const char* kSynthPrefix = "synth:";
constexpr long long kSynthWidth = 1024;    // the size of the real probes (1024 x 512 latlong)
constexpr double kMinTimedSeconds = 0.01;  // shorter calls are repeated for the timing
constexpr int kMaxRepeats = 20;
constexpr double kTargets[] = {0.01, 0.02};

// ------------------------------------------------------------------ the plan

struct BrdfCase {
    std::string name;  // "lambert", "ggx:0.3", "phong:64"
    Brdf brdf;
};

// One curve of the plot: a method, and for MC methods a sampler.
struct Curve {
    IntegrateMethod method = IntegrateMethod::mis;
    SamplerKind sampler = SamplerKind::random;
    std::string name() const {
        std::string n = integrateMethodName(method);
        return isMonteCarlo(method) ? n + "/" + samplerKindName(sampler) : n;
    }
};

struct ProbeCase {
    std::string name;    // "forest", "sunsky"
    std::string source;  // the file, or "synth:sunsky"
    bool analytic = false;
    Image image;
    Layout layout = Layout::latlong;
};

struct Plan {
    std::vector<std::string> probeSpecs;
    std::vector<BrdfCase> brdfs;
    std::vector<Curve> curves;
    std::vector<int> samples, shOrders, cubeSizes;
    int queries = 96;
    int threads = 0;
    double callLimitSeconds = 30.0;  // a sweep stops before a call predicted to take longer
    std::uint64_t seed = 1;
    BadPixelPolicy badPixels = BadPixelPolicy::error;
    bool quiet = false;
};

struct BenchArgs {
    std::string out, probes, brdfs, methods, samplers, samples, shOrders, cubeSizes, badPixels = "error";
    int queries = 0, threads = 0;
    double callLimit = 0.0;
    std::uint64_t seed = 1;
    bool quick = false, quiet = false;
};

BrdfCase parseBrdfCase(const std::string& text) {
    const std::size_t colon = text.find(':');
    const std::string kindName = text.substr(0, colon);
    auto kind = parseBrdfKind(kindName);
    if (!kind)
        usageError("--brdfs: unknown BRDF '" + kindName + "' (expected lambert, ggx:ROUGHNESS or phong:EXPONENT)");
    BrdfCase c{text, Brdf{}};
    c.brdf.kind = *kind;
    if (*kind == BrdfKind::lambert) {
        if (colon != std::string::npos) usageError("--brdfs: lambert takes no parameter ('" + text + "')");
    } else {
        if (colon == std::string::npos)
            usageError("--brdfs: " + kindName + " needs a parameter, e.g. " +
                       (*kind == BrdfKind::ggx ? "ggx:0.3" : "phong:64"));
        const double x = parseNumberOption("--brdfs", text.substr(colon + 1));
        (*kind == BrdfKind::ggx ? c.brdf.roughness : c.brdf.exponent) = x;
    }
    check(validateBrdf(c.brdf), kExitUsage, "--brdfs " + text);
    return c;
}

Plan makePlan(const BenchArgs& a) {
    Plan p;
    p.threads = a.threads;
    p.seed = a.seed;
    p.badPixels = parseBadPixelsOption(a.badPixels);
    p.quiet = a.quiet;
    p.queries = a.queries > 0 ? a.queries : (a.quick ? 48 : 96);
    if (a.threads < 0) usageError("--threads: must be >= 0 (0 = all hardware threads)");
    if (a.queries < 0) usageError("--queries: must be >= 1");
    if (a.callLimit < 0) usageError("--call-limit: must be > 0 seconds");
    p.callLimitSeconds = a.callLimit > 0 ? a.callLimit : (a.quick ? 5.0 : 30.0);

    if (!a.probes.empty()) {
        p.probeSpecs = splitList(a.probes);
        if (p.probeSpecs.empty()) usageError("--probes: no probe in '" + a.probes + "'");
    } else {
        if (a.quick)
            for (const char* name : kQuickRealProbes)
                p.probeSpecs.push_back(std::string(kBenchProbeFolder) + "/" + name + ".exr");
        else
            for (const char* name : kBenchRealProbes)
                p.probeSpecs.push_back(std::string(kBenchProbeFolder) + "/" + name + ".exr");
        p.probeSpecs.push_back("synth:sunsky");
        if (!a.quick) p.probeSpecs.push_back("synth:linear");
    }

    for (const std::string& b : splitList(a.brdfs.empty() ? "lambert,ggx:0.1,ggx:0.3,ggx:0.7" : a.brdfs))
        if (std::none_of(p.brdfs.begin(), p.brdfs.end(), [&](const BrdfCase& c) { return c.name == b; }))
            p.brdfs.push_back(parseBrdfCase(b));
    if (p.brdfs.empty()) usageError("--brdfs: no BRDF given");

    std::vector<SamplerKind> samplers;
    for (const std::string& s : splitList(a.samplers.empty() ? enumNameList(kSamplerKindNames, ",") : a.samplers)) {
        auto kind = parseSamplerKind(s);
        if (!kind) usageError("--samplers: unknown sampler '" + s + "' (expected " + enumNameList(kSamplerKindNames, ", ", " or ") + ")");
        samplers.push_back(*kind);
    }
    if (samplers.empty()) usageError("--samplers: no sampler given");
    // every method but the reference, the oracle the others are measured against
    const std::string methods =
        a.methods.empty() ? enumNameList(kIntegrateMethodNames, ",", std::nullopt, IntegrateMethod::reference) : a.methods;
    for (const std::string& m : splitList(methods)) {
        auto method = parseIntegrateMethod(m);
        if (!method)
            usageError("--methods: unknown method '" + m + "' (expected " +
                       enumNameList(kIntegrateMethodNames, ", ", " or ", IntegrateMethod::reference) + ")");
        if (*method == IntegrateMethod::reference)
            usageError("--methods: reference is the oracle of the others, not a contender");
        std::vector<Curve> curves;
        if (isMonteCarlo(*method))
            for (SamplerKind s : samplers) curves.push_back({*method, s});
        else
            curves.push_back({*method, SamplerKind::random});
        for (const Curve& c : curves)
            if (std::none_of(p.curves.begin(), p.curves.end(), [&](const Curve& d) { return d.name() == c.name(); }))
                p.curves.push_back(c);
    }
    if (p.curves.empty()) usageError("--methods: no method given");

    p.samples = parseCountList("--samples",
                               a.samples.empty() ? (a.quick ? "4,16,64,256,1024" : "4,16,64,256,1024,4096") : a.samples,
                               1, 1 << 24);
    p.shOrders = parseCountList("--sh-orders", a.shOrders.empty() ? (a.quick ? "2,4,8" : "2,4,8,16") : a.shOrders, 0,
                                kShMaxOrder);
    p.cubeSizes = parseCountList("--cube-sizes",
                                 a.cubeSizes.empty() ? (a.quick ? "16,32" : "16,32,64,128") : a.cubeSizes, 1, 4096);
    return p;
}

// ------------------------------------------------------------------ inputs

constexpr double kPi = 3.14159265358979323846;
constexpr double kViewTiltsDeg[] = {0.0, 45.0, 75.0};

// The query set of the header comment: a spherical Fibonacci set of normals
// (+Y up, z_k = 1 - (2k + 1) / Q), each with a view tilted by 0, 45 or 75
// degrees at a golden-angle azimuth around the normal.
std::vector<Query> makeQueries(int count) {
    const double golden = kPi * (3.0 - std::sqrt(5.0));
    std::vector<Query> queries;
    for (int k = 0; k < count; ++k) {
        const double y = 1.0 - (2.0 * k + 1.0) / count;
        const double r = std::sqrt(std::max(0.0, 1.0 - y * y));
        const double phi = golden * k;
        const dvec3 n{r * std::cos(phi), y, r * std::sin(phi)};
        const double tilt = kViewTiltsDeg[k % 3] * kPi / 180.0;
        const dvec3 vLocal{std::sin(tilt) * std::cos(phi), std::sin(tilt) * std::sin(phi), std::cos(tilt)};
        queries.push_back({n, Frame::fromNormal(n).toWorld(vLocal)});
    }
    return queries;
}

// synth:sunsky: a 0.27-degree sun of 1e5 over a sky of 1 (zenith); synth:linear:
// L = 1 + 0.5 (w.y) in green, 1 in red and blue (the synth.h defaults).
ProbeCase makeAnalyticProbe(const std::string& spec, const ExecOptions& exec) {
    const std::string kindName = spec.substr(std::string(kSynthPrefix).size());
    ProbeCase p;
    p.name = kindName;
    p.source = spec;
    p.analytic = true;
    SynthKind kind = SynthKind::sunsky;
    if (kindName == "linear")
        kind = SynthKind::linear;
    else if (kindName != "sunsky")
        usageError("--probes: unknown analytic probe '" + spec + "' (expected synth:sunsky or synth:linear)");
    SynthParams params = synthDefaults(kind);
    if (kind == SynthKind::sunsky) {
        params.sky = {1.0, 1.0, 1.0};
        params.radiance = {1e5, 1e5, 1e5};
        params.halfAngleDeg = 0.135;
    }
    p.image = unwrap(synthesize(kind, params, Layout::latlong, kSynthWidth, exec), kExitFailure, spec);
    return p;
}

std::vector<ProbeCase> loadProbes(const Plan& plan, const ExecOptions& exec) {
    for (const std::string& spec : plan.probeSpecs)  // usage errors before any reading
        if (spec.rfind(kSynthPrefix, 0) == 0 && spec != "synth:sunsky" && spec != "synth:linear")
            usageError("--probes: unknown analytic probe '" + spec + "' (expected synth:sunsky or synth:linear)");
    std::vector<ProbeCase> probes;
    std::set<std::string> names;
    for (const std::string& spec : plan.probeSpecs) {
        ProbeCase p;
        if (spec.rfind(kSynthPrefix, 0) == 0) {
            p = makeAnalyticProbe(spec, exec);
        } else {
            InputProbe in = readCheckedProbe(spec, std::nullopt, ReadOptions{}, plan.badPixels, plan.quiet);
            p.name = fs::path(spec).stem().string();
            p.source = spec;
            p.image = std::move(in.loaded.image);
            p.layout = in.layout;
        }
        const std::string base = p.name;
        for (int k = 2; names.count(p.name); ++k) p.name = base + "-" + std::to_string(k);
        names.insert(p.name);
        probes.push_back(std::move(p));
    }
    return probes;
}

// ------------------------------------------------------------------ running

struct Measurement {
    std::string probe, brdf, curve;
    int setting = 0;  // samples; sh: the order; prefiltered: the cube face edge
    double secondsPerQuery = 0.0, relRms = 0.0, setupSeconds = 0.0, querySecondsPerQuery = 0.0;
    double cpuSecondsPerQuery = 0.0;  // process CPU time (every thread) per query
};

struct ReferenceTiming {
    std::string probe, brdf;
    double secondsPerQuery = 0.0;
};

struct ProbeSetup {
    std::string probe;
    double warmupSetupSeconds = 0.0;  // per-probe tables built before timing
    int width = 0, height = 0;
    Layout layout = Layout::latlong;
    std::string source;
};

struct Results {
    std::vector<Measurement> rows;
    std::vector<ReferenceTiming> references;
    std::vector<ProbeSetup> setups;
    std::vector<std::string> skipped;  // "forest ggx:0.3 prefiltered 128, 256 (a call took 31 s)"
};

double norm2(const Rgb& c) { return c[0] * c[0] + c[1] * c[1] + c[2] * c[2]; }

// rel_rms of the header comment over the queries with |Lref| > 0.
double relativeRms(const std::vector<QueryResult>& got, const std::vector<QueryResult>& ref) {
    double sum = 0.0;
    int n = 0;
    for (std::size_t k = 0; k < ref.size(); ++k) {
        const double r2 = norm2(ref[k].value);
        if (!(r2 > 0.0) || !std::isfinite(r2)) continue;
        const Rgb& g = got[k].value;
        const Rgb d{g[0] - ref[k].value[0], g[1] - ref[k].value[1], g[2] - ref[k].value[2]};
        sum += norm2(d) / r2;
        ++n;
    }
    return n > 0 ? std::sqrt(sum / n) : std::nan("");
}

bool anyNonZero(const std::vector<QueryResult>& results) {
    return std::any_of(results.begin(), results.end(), [](const QueryResult& r) { return norm2(r.value) > 0.0; });
}

// CPU time of the process, every thread (unlike the wall clock, it does not
// grow when other processes share the cores).
double processCpuSeconds() {
    timespec t{};
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
    return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

struct Timed {
    IntegrateRun run;
    double cpuSecondsPerCall = 0.0;  // the median over the calls
    double secondsPerCall = 0.0;  // the median over the calls
    double setupSeconds = 0.0;    // tables built, summed over the calls
    double querySeconds = 0.0;    // IntegrateRun::querySeconds, the median over the calls
};

// One call, or (repeat) calls until kMinTimedSeconds or kMaxRepeats; the
// results are those of the first call (every call is deterministic).
Timed timedIntegrate(const PreparedProbe& probe, const Brdf& brdf, const IntegrateOptions& o,
                     const std::vector<Query>& queries, bool repeat, const std::string& what) {
    Timed t;
    std::vector<double> wall, query, cpu;
    double total = 0.0;
    do {
        const Clock::time_point t0 = Clock::now();
        const double c0 = processCpuSeconds();
        IntegrateRun run = unwrap(integrate(probe, brdf, o, queries), kExitFailure, what);
        cpu.push_back(processCpuSeconds() - c0);
        wall.push_back(secondsSince(t0));
        total += wall.back();
        query.push_back(run.querySeconds);
        t.setupSeconds += run.setupSeconds;
        if (wall.size() == 1) t.run = std::move(run);
    } while (repeat && total < kMinTimedSeconds && static_cast<int>(wall.size()) < kMaxRepeats);
    t.secondsPerCall = median(wall);
    t.cpuSecondsPerCall = median(cpu);
    t.querySeconds = median(query);
    return t;
}

std::vector<int> curveSettings(const Plan& plan, const Curve& c) {
    if (c.method == IntegrateMethod::sh) return plan.shOrders;
    if (c.method == IntegrateMethod::prefiltered) return plan.cubeSizes;
    return plan.samples;
}

int runCount(const Plan& plan) {
    int perBrdf = 1;  // the reference
    for (const Curve& c : plan.curves) perBrdf += static_cast<int>(curveSettings(plan, c).size());
    return perBrdf * static_cast<int>(plan.brdfs.size());
}

// One timed call of a curve at one setting: Monte Carlo on the shared
// (warmed-up) probe, repeated when short; sh and prefiltered once on a fresh
// probe so that building their table is inside the call.
Timed measure(const ProbeCase& probe, const PreparedProbe& shared, const Brdf& brdf, const Curve& c, int setting,
              const IntegrateOptions& base, const std::vector<Query>& queries) {
    IntegrateOptions o = base;
    o.method = c.method;
    o.sampler = c.sampler;
    if (isMonteCarlo(c.method)) {
        o.samples = setting;
        return timedIntegrate(shared, brdf, o, queries, true, probe.source);
    }
    (c.method == IntegrateMethod::sh ? o.shOrder : o.prefilteredSize) = setting;
    const PreparedProbe cold = unwrap(PreparedProbe::create(probe.image, probe.layout), kExitFailure, probe.source);
    return timedIntegrate(cold, brdf, o, queries, false, probe.source);
}

// The time of the call at settings[k + 1]: the last call times its growth
// from the one before, capped at the square of the ratio of the settings
// (SH terms and cube texels grow with the square; MC samples linearly), and
// at least the last call.
double predictNextCall(const std::vector<int>& settings, std::size_t k, double last, double previous) {
    if (k + 1 >= settings.size()) return last;
    const double ratio = static_cast<double>(settings[k + 1]) / std::max(1, settings[k]);
    const double growth = previous > 0.0 ? std::min(last / previous, ratio * ratio) : 1.0;
    return last * std::max(1.0, growth);
}

void benchProbe(const ProbeCase& probe, const Plan& plan, const std::vector<Query>& queries, bool quiet,
                Results& results) {
    const std::string what = probe.source;
    const PreparedProbe shared = unwrap(PreparedProbe::create(probe.image, probe.layout), kExitFailure, what);
    IntegrateOptions base;
    base.seed = plan.seed;
    base.exec.threads = plan.threads;

    // Warm-up: one query of every method that uses the shared probe, for
    // every BRDF (product's cell tables depend on the lobe width), builds its
    // per-probe tables, so the timed calls measure the queries.
    ProbeSetup setup{probe.name, 0.0, probe.image.width, probe.image.height, probe.layout, probe.source};
    const std::vector<Query> one{queries.front()};
    std::vector<IntegrateMethod> warm{IntegrateMethod::reference};
    for (const Curve& c : plan.curves)
        if (isMonteCarlo(c.method)) warm.push_back(c.method);
    for (IntegrateMethod m : warm)
        for (const BrdfCase& b : plan.brdfs) {
            IntegrateOptions o = base;
            o.method = m;
            o.samples = 2;
            setup.warmupSetupSeconds += unwrap(integrate(shared, b.brdf, o, one), kExitFailure, what).setupSeconds;
            if (m == IntegrateMethod::reference) break;  // its table is the same for every BRDF
        }
    results.setups.push_back(setup);

    Progress progress("ibl bench integrate: " + probe.name, quiet);
    const double total = runCount(plan);
    int done = 0;
    for (const BrdfCase& b : plan.brdfs) {
        IntegrateOptions ro = base;
        ro.method = IntegrateMethod::reference;
        const Timed ref = timedIntegrate(shared, b.brdf, ro, queries, false, what);
        results.references.push_back({probe.name, b.name, ref.secondsPerCall / queries.size()});
        progress.update(++done / total);
        if (!anyNonZero(ref.run.results))
            inputError(what + ": the reference radiance is 0 for every query (" + b.name + ")");
        for (const Curve& c : plan.curves) {
            const std::vector<int> settings = curveSettings(plan, c);
            double previousCall = 0.0;
            for (std::size_t k = 0; k < settings.size(); ++k) {
                const Timed t = measure(probe, shared, b.brdf, c, settings[k], base, queries);
                const double q = static_cast<double>(queries.size());
                results.rows.push_back({probe.name, b.name, c.name(), settings[k], t.secondsPerCall / q,
                                        relativeRms(t.run.results, ref.run.results), t.setupSeconds,
                                        t.querySeconds / q, t.cpuSecondsPerCall / q});
                progress.update(++done / total);
                const double next = predictNextCall(settings, k, t.secondsPerCall, previousCall);
                previousCall = t.secondsPerCall;
                if (next > plan.callLimitSeconds && k + 1 < settings.size()) {
                    std::string rest;
                    for (std::size_t j = k + 1; j < settings.size(); ++j)
                        rest += (rest.empty() ? "" : ", ") + std::to_string(settings[j]);
                    results.skipped.push_back(probe.name + " " + b.name + " " + c.name() + " " + rest +
                                              " (the call at " + std::to_string(settings[k]) + " took " +
                                              format("%.3g", t.secondsPerCall) + " s, the next one predicted " +
                                              format("%.3g", next) + " s)");
                    done += static_cast<int>(settings.size() - k - 1);
                    break;
                }
            }
        }
    }
}

// ------------------------------------------------------------------ outputs

std::string csvText(const Results& r) {
    std::string s = "probe,brdf,method,samples,seconds_per_query,rel_rms_error,setup_seconds,query_seconds_per_query,"
                    "cpu_seconds_per_query\n";
    for (const Measurement& m : r.rows)
        s += m.probe + "," + m.brdf + "," + m.curve + "," + std::to_string(m.setting) + "," +
             format("%.6g", m.secondsPerQuery) + "," + format("%.6g", m.relRms) + "," + format("%.6g", m.setupSeconds) +
             "," + format("%.6g", m.querySecondsPerQuery) + "," + format("%.6g", m.cpuSecondsPerQuery) + "\n";
    return s;
}

// The fastest point reaching `target`: the cheapest (setting) of a curve
// whose error and the error of every larger setting of the curve are <= target.
const Measurement* fastestTo(const Results& r, const std::string& probe, const std::string& brdf, double target) {
    std::map<std::string, std::vector<const Measurement*>> byCurve;
    for (const Measurement& m : r.rows)
        if (m.probe == probe && m.brdf == brdf) byCurve[m.curve].push_back(&m);
    const Measurement* best = nullptr;
    for (auto& [curve, points] : byCurve) {
        std::sort(points.begin(), points.end(), [](auto* a, auto* b) { return a->setting < b->setting; });
        bool holds = true;  // every larger setting reaches the target
        for (auto it = points.rbegin(); it != points.rend() && holds; ++it) {
            holds = (*it)->relRms <= target;
            if (holds && (!best || (*it)->secondsPerQuery < best->secondsPerQuery)) best = *it;
        }
    }
    return best;
}

std::string settingText(const Measurement& m) {
    if (m.curve == "sh") return "order " + std::to_string(m.setting);
    if (m.curve == "prefiltered") return "face " + std::to_string(m.setting);
    return std::to_string(m.setting) + " spp";
}

std::string listText(const std::vector<int>& v) {
    std::string s;
    for (int x : v) s += (s.empty() ? "" : ", ") + std::to_string(x);
    return s;
}

struct RunInfo {
    double wallSeconds = 0.0;
    int threads = 0;
    int queries = 0;
};

std::string summaryText(const Results& r, const Plan& plan, const std::vector<ProbeCase>& probes, const RunInfo& info) {
    std::ostringstream s;
    s << "# ibl bench integrate\n\n";
    s << "Command: `" << commandLine() << "`  \n";
    s << "Wall time " << humanSeconds(info.wallSeconds) << ", " << info.threads << " threads ("
      << std::thread::hardware_concurrency() << " hardware threads).\n\n";

    s << "## Fastest method to 1% and 2% relative RMS error\n\n";
    s << "Per probe and BRDF: the cheapest point (method and setting) whose error, and the error of every "
         "larger setting of the same method, is at most the target; time is seconds per query as in "
         "results.csv; `-` when no method gets there. `reference` is the oracle's own time per query. "
         "cpu/T is the process CPU time per query over the T = "
      << info.threads
      << " threads (cpu_seconds_per_query / T): the wall time the call would take with the cores to itself "
         "(when other processes share them, the wall clock grows and this does not).\n\n";
    s << "| probe | brdf | reference | fastest to 1% | time | cpu/T | fastest to 2% | time | cpu/T |\n";
    s << "|---|---|---|---|---|---|---|---|---|\n";
    for (const ReferenceTiming& ref : r.references) {
        s << "| " << ref.probe << " | " << ref.brdf << " | " << humanSeconds(ref.secondsPerQuery);
        for (double target : kTargets) {
            const Measurement* m = fastestTo(r, ref.probe, ref.brdf, target);
            if (m)
                s << " | " << m->curve << " " << settingText(*m) << " (" << format("%.2g", m->relRms * 100) << "%) | "
                  << humanSeconds(m->secondsPerQuery) << " | "
                  << humanSeconds(m->cpuSecondsPerQuery / std::max(1, info.threads));
            else
                s << " | - | - | -";
        }
        s << " |\n";
    }

    s << "\n## Time to 1% by method\n\n";
    s << "Seconds per query of the cheapest setting of each method reaching 1% (same rule), `-` when none does.\n\n";
    for (const BrdfCase& b : plan.brdfs) {
        s << "**" << b.name << "**\n\n| method |";
        for (const ProbeCase& p : probes) s << " " << p.name << " |";
        s << "\n|---|";
        for (std::size_t k = 0; k < probes.size(); ++k) s << "---|";
        s << "\n";
        for (const Curve& c : plan.curves) {
            s << "| " << c.name() << " |";
            for (const ProbeCase& p : probes) {
                Results one;
                for (const Measurement& m : r.rows)
                    if (m.probe == p.name && m.brdf == b.name && m.curve == c.name()) one.rows.push_back(m);
                const Measurement* m = fastestTo(one, p.name, b.name, 0.01);
                s << " " << (m ? humanSeconds(m->secondsPerQuery) : "-") << " |";
            }
            s << "\n";
        }
        s << "\n";
    }

    s << "## What is measured\n\n";
    s << "- **Probes**:";
    for (const ProbeSetup& p : r.setups)
        s << " " << p.probe << " (" << p.source << ", " << layoutName(p.layout) << " " << p.width << "x" << p.height
          << ")" << (&p == &r.setups.back() ? ".\n" : ";");
    s << "  `synth:sunsky` is a 0.27-degree sun of radiance 1e5 at 30 degrees elevation over a sky of 1 at the "
         "zenith (synth.h), `synth:linear` is L = 1 + 0.5 w.y in green and 1 in red and blue; both 1024x512 latlong.\n";
    s << "- **BRDFs**:";
    for (const BrdfCase& b : plan.brdfs)
        s << " " << b.name << " = `" << brdfDescription(b.brdf) << "`" << (&b == &plan.brdfs.back() ? ".\n" : ";");
    s << "- **Queries** (" << info.queries
      << "): query k of Q has its normal at point k of a Q-point spherical "
         "Fibonacci set (y_k = 1 - (2k + 1)/Q, azimuth k times the golden angle, +Y up) and its view tilted from "
         "the normal by 0, 45 or 75 degrees (k mod 3) at azimuth k times the golden angle around the normal, so "
         "n.v >= cos 75 = 0.26 for every query. The same queries for every probe, BRDF and method.\n";
    s << "- **Error**: rel_rms = sqrt(mean over the queries of |Lo - Lref|^2 / |Lref|^2), where |.| is the "
         "Euclidean norm of the RGB triple and Lref the `reference` quadrature (exhaustive midpoint sum over "
         "texels, integrate.h); queries with |Lref| = 0 would be left out. One seed ("
      << plan.seed << ") per run: the Monte Carlo errors are one draw, not an average over seeds.\n";
    s << "- **Time**: seconds_per_query = the wall clock of one integrate() call on the whole batch of queries / "
         "number of queries (calls under "
      << kMinTimedSeconds * 1e3 << " ms are repeated, up to " << kMaxRepeats << " times, and the median is taken), "
      << info.threads << " threads.\n";
    s << "  - Monte Carlo methods (uniform, cosine, brdf, env, mis, product) and the reference share one "
         "PreparedProbe per probe; warm-up calls built its per-probe tables (texel table, environment "
         "distribution, sun caps, product's cell tables for each BRDF's cell size) before timing, so their time "
         "is the queries alone (product's per-query cell distribution included); the warm-up setup is listed "
         "below.\n";
    s << "  - **sh and prefiltered include their setup**: each of their calls runs on a fresh PreparedProbe, so the "
         "SH projection or the prefiltered cube is built inside the timed call and amortised over the "
      << info.queries
      << " queries. results.csv also gives that setup alone (setup_seconds, per call) and the "
         "time of the queries alone (query_seconds_per_query); with many more queries per table, their time per "
         "query tends to query_seconds_per_query.\n";
    s << "- **Settings** (column `samples` of results.csv): Monte Carlo methods, samples per query "
      << listText(plan.samples)
      << " (mis: half brdf, half env; product: a quarter brdf, the rest product); sh, the SH order "
      << listText(plan.shOrders)
      << "; prefiltered, the cube face edge " << listText(plan.cubeSizes)
      << ". Sampler random or sobol (Owen-scrambled) as separate methods `NAME/random`, `NAME/sobol`. Sun caps: "
         "the integrate.h default (auto: on for env, mis and product).\n";
    s << "- **Sweeps cut short**: a sweep stops when its next call is predicted to take over " << plan.callLimitSeconds
      << " s (--call-limit; the prediction is the last call times its growth from the call before, capped at "
         "the square of the ratio of the settings)";
    if (r.skipped.empty())
        s << "; none was.\n";
    else {
        s << "; skipped:\n";
        for (const std::string& k : r.skipped) s << "  - " << k << "\n";
    }
    s << "- **Per-probe tables** built by the warm-up (not in the times above):";
    for (const ProbeSetup& p : r.setups)
        s << " " << p.probe << " " << humanSeconds(p.warmupSetupSeconds) << (&p == &r.setups.back() ? ".\n" : ";");
    s << "- **error_vs_time.png**: log-log, rel_rms against seconds per query, one curve per method, one column "
         "of panels per BRDF; one row for the probe files (the geometric mean over them of the error and of the "
         "time at each setting measured on all of them) and one row per analytic probe (kept apart: a sun and a smooth "
         "probe are the two "
         "extremes). Dotted lines mark 1% and 2%; solid lines are the random sampler, dashed lines sobol.\n";
    return s.str();
}

// ------------------------------------------------------------------ plot

struct PlotGroup {
    std::string title;
    std::vector<std::string> probes;
};

std::vector<PlotGroup> plotGroups(const std::vector<ProbeCase>& probes) {
    std::vector<PlotGroup> groups;
    PlotGroup files;
    for (const ProbeCase& p : probes)
        if (!p.analytic) files.probes.push_back(p.name);
    if (files.probes.size() == 1)
        files.title = files.probes.front();
    else if (!files.probes.empty())
        files.title = std::to_string(files.probes.size()) + " probe files (geometric mean)";
    if (!files.probes.empty()) groups.push_back(files);
    for (const ProbeCase& p : probes)
        if (p.analytic) groups.push_back({p.name + " (analytic)", {p.name}});
    return groups;
}

// Colour per method (filled points: random or deterministic; open points
// and dashes: sobol).
struct CurveStyle {
    IntegrateMethod method;
    const char* colour;
    int point;  // gnuplot point type
};
constexpr CurveStyle kCurveStyles[] = {
    {IntegrateMethod::uniform, "#7f7f7f", 7}, {IntegrateMethod::cosine, "#8c564b", 7},
    {IntegrateMethod::brdf, "#1f77b4", 7},    {IntegrateMethod::env, "#2ca02c", 7},
    {IntegrateMethod::mis, "#d62728", 7},     {IntegrateMethod::product, "#e377c2", 7},
    {IntegrateMethod::sh, "#9467bd", 5},
    {IntegrateMethod::prefiltered, "#ff7f0e", 9},
};

CurveStyle curveStyle(const Curve& c) {
    for (const CurveStyle& st : kCurveStyles)
        if (st.method == c.method) return st;
    return {c.method, "#000000", 1};
}

// The gnuplot script: data as inline datablocks, one panel per (group, BRDF).
std::string plotScript(const Results& r, const Plan& plan, const std::vector<PlotGroup>& groups,
                       const std::string& png) {
    PlotGrid grid;
    grid.rows = static_cast<int>(groups.size());
    grid.cols = static_cast<int>(plan.brdfs.size());
    grid.panelW = 440;
    grid.panelH = 340;
    grid.right = 200;
    std::ostringstream s;
    std::map<std::string, std::string> blocks;  // "group|brdf|curve" -> datablock name
    int nBlock = 0;
    for (std::size_t g = 0; g < groups.size(); ++g)
        for (const BrdfCase& b : plan.brdfs)
            for (const Curve& c : plan.curves) {
                std::string text;
                for (int setting : curveSettings(plan, c)) {
                    double logT = 0.0, logE = 0.0;
                    int n = 0;
                    for (const Measurement& m : r.rows)
                        if (m.brdf == b.name && m.curve == c.name() && m.setting == setting &&
                            std::isfinite(m.relRms) &&
                            std::find(groups[g].probes.begin(), groups[g].probes.end(), m.probe) !=
                                groups[g].probes.end()) {
                            logT += std::log(std::max(m.secondsPerQuery, 1e-12));
                            logE += std::log(std::max(m.relRms, 1e-12));
                            ++n;
                        }
                    if (n == static_cast<int>(groups[g].probes.size()))
                        text += format("%.6g ", std::exp(logT / n)) + format("%.6g\n", std::exp(logE / n));
                }
                if (text.empty()) continue;
                const std::string name = "$d" + std::to_string(nBlock++);
                blocks[std::to_string(g) + "|" + b.name + "|" + c.name()] = name;
                s << name << " << EOD\n" << text << "EOD\n";
            }
    s << plotPreamble(grid, png, 0.04, 0.06) << "set xlabel 'seconds per query'\n"
      << multiplotLine(grid, "ibl bench integrate: relative RMS error against the reference vs seconds per query");
    bool keyShown = false;
    for (std::size_t g = 0; g < groups.size(); ++g)
        for (const BrdfCase& b : plan.brdfs) {
            s << "set title " << gpQuote(b.name + "  |  " + groups[g].title) << " noenhanced\n";
            s << (&b == &plan.brdfs.front() ? "set ylabel 'relative RMS error'\n" : "unset ylabel\n");
            if (!keyShown)
                s << "set key at screen " << grid.fx(grid.width() - grid.right + 15) << ", screen "
                  << grid.fy(grid.height() - grid.top)
                  << " top left noenhanced box opaque samplen 3 spacing 1.2\n";
            else
                s << "unset key\n";
            // The targets as constant functions (not arrows), so that the
            // autoscaled range always shows them.
            s << "unset label\n";
            std::string clauses;
            for (double t : kTargets) {
                s << "set label '" << format("%g", t * 100) << "%' at graph 0.01, first " << t * 1.15 << " font ',9'\n";
                clauses += std::string(clauses.empty() ? "" : ", ") + format("%g", t) +
                           " with lines dt 3 lc rgb '#444444' notitle";
            }
            for (const Curve& c : plan.curves) {
                auto it = blocks.find(std::to_string(g) + "|" + b.name + "|" + c.name());
                if (it == blocks.end()) continue;
                const CurveStyle st = curveStyle(c);
                const bool sobol = isMonteCarlo(c.method) && c.sampler == SamplerKind::sobol;
                clauses += std::string(clauses.empty() ? "" : ", ") + it->second +
                           " using 1:2 with linespoints lc rgb '" + st.colour + "' dt " + (sobol ? "2" : "1") + " pt " +
                           std::to_string(sobol ? st.point - 1 : st.point) + " ps 0.8 title " + gpQuote(c.name());
            }
            s << "plot " << clauses << "\n";
            keyShown = true;
        }
    s << "unset multiplot\nset output\n";
    return s.str();
}

// ------------------------------------------------------------------ the bench

int runBenchIntegrate(const BenchArgs& a) {
    setCommandName("ibl bench integrate");
    const Clock::time_point t0 = Clock::now();
    const Plan plan = makePlan(a);
    checkGnuplot();
    const ExecOptions exec{plan.threads, {}};
    const std::vector<ProbeCase> probes = loadProbes(plan, exec);
    const fs::path dir = makeOutputFolder(a.out);

    const std::vector<Query> queries = makeQueries(plan.queries);
    Results results;
    for (std::size_t k = 0; k < probes.size(); ++k) {
        const Clock::time_point tp = Clock::now();
        benchProbe(probes[k], plan, queries, a.quiet, results);
        if (!a.quiet)
            std::fprintf(stderr, "%s: %s done (%zu/%zu, %.1f s)\n", commandName().c_str(), probes[k].name.c_str(),
                         k + 1, probes.size(), secondsSince(tp));
    }
    RunInfo info{0.0,
                 plan.threads > 0 ? plan.threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency())),
                 plan.queries};
    writeTextFile(dir, "results.csv", csvText(results));
    const std::vector<PlotGroup> groups = plotGroups(probes);
    const fs::path pngTmp = dir / ".error_vs_time.png.tmp";
    writePlot(dir, plotScript(results, plan, groups, pngTmp.string()), pngTmp);
    info.wallSeconds = secondsSince(t0);
    writeTextFile(dir, "summary.md", summaryText(results, plan, probes, info));
    if (!a.quiet)
        std::fprintf(stderr, "%s: %zu runs in %.1f s; wrote %s/results.csv, error_vs_time.png, summary.md\n",
                     commandName().c_str(), results.rows.size() + results.references.size(), info.wallSeconds,
                     a.out.c_str());
    return kExitOk;
}

void addIntegrateOptions(CLI::App& app, BenchArgs& a) {
    app.add_option("--out", a.out, "output folder (created): results.csv, error_vs_time.png, summary.md")
        ->required()
        ->type_name("DIR");
    app.add_option("--probes", a.probes,
                   "comma-separated probe files and analytic probes synth:sunsky, synth:linear (default: the eight "
                   "Blender studio-light worlds in " +
                       std::string(kBenchProbeFolder) +
                       ", synth:sunsky, synth:linear; --quick: forest, sunrise, synth:sunsky)")
        ->type_name("LIST");
    app.add_flag("--quick", a.quick, "a short run (~1-2 min on 2 cores): 3 probes, 48 queries, up to 1024 samples");
    app.add_option("--brdfs", a.brdfs,
                   "comma-separated lambert, ggx:ROUGHNESS, phong:EXPONENT (default lambert,ggx:0.1,ggx:0.3,ggx:0.7)")
        ->type_name("LIST");
    app.add_option("--methods", a.methods, "comma-separated integrate methods except reference (default all of them)")
        ->type_name("LIST");
    app.add_option("--samplers", a.samplers, "Monte Carlo samplers, each its own curve (default random,sobol)")
        ->type_name("LIST");
    app.add_option("--samples", a.samples,
                   "Monte Carlo samples per query (default 4,16,64,256,1024,4096; --quick to 1024)")
        ->type_name("LIST");
    app.add_option("--sh-orders", a.shOrders, "SH orders of method sh (default 2,4,8,16; --quick 2,4,8)")
        ->type_name("LIST");
    app.add_option("--cube-sizes", a.cubeSizes, "prefiltered cube face edges (default 16,32,64,128; --quick 16,32)")
        ->type_name("LIST");
    app.add_option("--queries", a.queries, "number of (normal, view) queries (default 96; --quick 48)")->type_name("N");
    app.add_option("--call-limit", a.callLimit,
                   "a sweep stops before a call predicted to take over S seconds (default 30; --quick 5)")
        ->type_name("S");
    app.add_option("--threads", a.threads, "threads of integrate() (default 0 = all hardware threads)")->type_name("T");
    app.add_option("--seed", a.seed, "seed of the Monte Carlo methods (default 1)")->type_name("S");
    addBadPixelsOption(app, a.badPixels);
    app.add_flag("--quiet,-q", a.quiet, "no progress line and no notes");
}

}  // namespace

std::function<int()> addBenchIntegrate(CLI::App& bench) {
    auto a = std::make_shared<BenchArgs>();
    CLI::App* app = bench.add_subcommand("integrate",
                                         "error against the reference vs time per query of every integrator "
                                         "(results.csv, error_vs_time.png, summary.md)");
    app->footer("");
    addIntegrateOptions(*app, *a);
    return [a, app]() -> int { return app->parsed() ? runBenchIntegrate(*a) : -1; };
}

}  // namespace ibl::cli
