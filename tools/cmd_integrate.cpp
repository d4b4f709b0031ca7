// `ibl integrate PROBE --brdf B [params] --method M [--samples N] [--seed S]
//  [--sampler S] (--normal x,y,z [--view x,y,z] [--json] | --queries FILE.csv)`:
// outgoing radiance straight from the probe (library: ibl/integrate.h).
//
// One query prints a human-readable block (or one JSON object with --json)
// on stdout; --queries prints a CSV `r,g,b,stderr_r,stderr_g,stderr_b`, one
// row per query in order. Notes (method detail, suns, timing) go to stderr.
#include <algorithm>
#include <initializer_list>
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli_common.h"
#include "cli_probe.h"
#include "ibl/integrate.h"
#include "query_file.h"

namespace ibl::cli {

Action setupIntegrate(CLI::App& sub);

namespace {

struct IntegrateArgs {
    std::string probe, from, brdf = "lambert", method = "product", sampler = "sobol", heuristic = "power", sun = "auto";
    // BRDF parameters as given ("" = not given: the default, and no check)
    std::string albedo, f0, exponent, roughness, normal, view, queries, badPixels = "error";
    int part = 0;
    long long samples = 256;
    std::uint64_t seed = 1;
    int shOrder = 8, prefilteredSize = 0, threads = 0;
    bool json = false, quiet = false;
};

nlohmann::json rgbJson(const Rgb& c) { return nlohmann::json::array({c[0], c[1], c[2]}); }

nlohmann::json sunsJson(const std::vector<SunCap>& suns) {
    nlohmann::json a = nlohmann::json::array();
    for (const SunCap& s : suns)
        a.push_back({{"direction", {s.direction.x, s.direction.y, s.direction.z}},
                     {"half_angle_deg", s.halfAngle * 180.0 / 3.14159265358979323846},
                     {"solid_angle_sr", s.solidAngle},
                     {"radiance", rgbJson(s.radiance)},
                     {"texels", s.texels},
                     {"energy_fraction", s.energyFraction}});
    return a;
}

void printSuns(const std::vector<SunCap>& suns) {
    for (const SunCap& s : suns)
        std::fprintf(stderr,
                     "%s: sun cap at (%.4f, %.4f, %.4f), half-angle %.4g deg, %d texels, radiance %.6g %.6g %.6g, "
                     "%.3g%% of the probe's light, integrated without noise\n",
                     commandName().c_str(), s.direction.x, s.direction.y, s.direction.z,
                     s.halfAngle * 180.0 / 3.14159265358979323846, s.texels, s.radiance[0], s.radiance[1],
                     s.radiance[2], 100.0 * s.energyFraction);
}

int runIntegrate(const IntegrateArgs& a) {
    // Everything the command line says is checked before the probe is read.
    Brdf brdf;
    auto kind = parseBrdfKind(a.brdf);
    if (!kind) usageError("--brdf: unknown BRDF '" + a.brdf + "' (expected " + enumNameList(kBrdfKindNames, ", ", " or ") + ")");
    brdf.kind = *kind;
    // a parameter of another BRDF is a usage error (it would be ignored)
    auto applies = [&](const char* name, const std::string& text, std::initializer_list<BrdfKind> owners,
                       const char* ownerNames) {
        if (text.empty()) return false;
        if (std::find(owners.begin(), owners.end(), brdf.kind) == owners.end())
            usageError(std::string(name) + " applies only to --brdf " + ownerNames + " (not " + a.brdf + ")");
        return true;
    };
    brdf.albedo = parseRgbOption("--albedo", applies("--albedo", a.albedo, {BrdfKind::lambert, BrdfKind::phong},
                                                     "lambert or phong") ? a.albedo : "1");
    brdf.f0 = parseRgbOption("--f0", applies("--f0", a.f0, {BrdfKind::ggx}, "ggx") ? a.f0 : "0.04");
    brdf.exponent = applies("--exponent", a.exponent, {BrdfKind::phong}, "phong")
                        ? parseNumberOption("--exponent", a.exponent) : 64.0;
    brdf.roughness = applies("--roughness", a.roughness, {BrdfKind::ggx}, "ggx")
                         ? parseNumberOption("--roughness", a.roughness) : 0.3;
    check(validateBrdf(brdf), kExitUsage);
    IntegrateOptions opt;
    auto method = parseIntegrateMethod(a.method);
    if (!method)
        usageError("--method: unknown method '" + a.method +
                   "' (expected " + enumNameList(kIntegrateMethodNames, ", ", " or ") + ")");
    opt.method = *method;
    if (a.samples < 1 || a.samples > (1 << 26)) usageError("--samples: must be in [1, 67108864]");
    opt.samples = static_cast<int>(a.samples);
    opt.seed = a.seed;
    auto sampler = parseSamplerKind(a.sampler);
    if (!sampler) usageError("--sampler: unknown sampler '" + a.sampler + "' (expected " + enumNameList(kSamplerKindNames, ", ", " or ") + ")");
    opt.sampler = *sampler;
    auto heuristic = parseMisHeuristic(a.heuristic);
    if (!heuristic) usageError("--heuristic: '" + a.heuristic + "' (expected " + enumNameList(kMisHeuristicNames, ", ", " or ") + ")");
    opt.heuristic = *heuristic;
    auto sun = parseSunMode(a.sun);
    if (!sun) usageError("--sun: '" + a.sun + "' (expected " + enumNameList(kSunModeNames, ", ", " or ") + ")");
    opt.sun = *sun;
    if (a.shOrder < 0 || a.shOrder > 32) usageError("--sh-order: must be in [0, 32]");
    opt.shOrder = a.shOrder;
    if (a.prefilteredSize < 0 || a.prefilteredSize > 4096) usageError("--prefiltered-size: must be in [0, 4096]");
    opt.prefilteredSize = a.prefilteredSize;
    if (a.threads < 0) usageError("--threads: must be >= 0");
    opt.exec.threads = a.threads;
    if (a.queries.empty() == a.normal.empty())
        usageError(a.queries.empty() ? "give --normal x,y,z (one query) or --queries FILE.csv"
                                     : "--normal and --queries exclude each other");
    if (!a.view.empty() && a.normal.empty()) usageError("--view needs --normal");
    if (a.json && !a.queries.empty()) usageError("--json is for one query; --queries prints CSV");
    const BadPixelPolicy policy = parseBadPixelsOption(a.badPixels);
    std::optional<Layout> from;
    if (!a.from.empty()) from = parseLayoutOption("--from", a.from);

    QueryFile qf;
    if (!a.normal.empty()) {
        const dvec3 n = parseVec3Option("--normal", a.normal);
        const dvec3 v = a.view.empty() ? n : parseVec3Option("--view", a.view);
        qf.queries.push_back(checkedQuery({n, v}, "--normal/--view", kExitUsage));
    } else {
        qf = readQueries(a.queries);
        for (std::size_t k = 0; k < qf.queries.size(); ++k)
            qf.queries[k] = checkedQuery(qf.queries[k], a.queries + " line " + std::to_string(qf.lines[k]) +
                                                            " (query " + std::to_string(k + 1) + ")",
                                           kExitFailure);
    }

    InputProbe in = readCheckedProbe(a.probe, from, ReadOptions{.part = a.part}, policy, a.quiet);
    PreparedProbe probe = unwrap(PreparedProbe::create(in.loaded.image, in.layout), kExitFailure, a.probe);
    Progress progress("ibl integrate: " + a.probe, a.quiet);
    opt.exec.progress = progress.callback();
    IntegrateRun run = unwrap(integrate(probe, brdf, opt, qf.queries), kExitFailure, a.probe);
    progress.finish();
    const double perQuery = run.querySeconds / std::max<std::size_t>(1, qf.queries.size());
    const bool unknownError = std::any_of(run.results.begin(), run.results.end(), [](const QueryResult& r) {
        return std::isnan(r.stderror[0]) || std::isnan(r.stderror[1]) || std::isnan(r.stderror[2]);
    });
    if (unknownError)
        warn("standard error unknown (printed as nan" + std::string(a.json ? ", null in JSON" : "") +
             "): " + std::to_string(opt.samples) +
             (opt.sampler == SamplerKind::random ? " random samples leave a technique with one sample"
                                                 : " sobol sample(s) make a single replicate") +
             "; use --samples 16 or more for an error estimate");
    if (!a.quiet) {
        std::fprintf(stderr, "%s: %s, %s (%s); setup %.3g s, %.3g s per query\n", commandName().c_str(),
                     brdfDescription(brdf).c_str(), run.detail.c_str(), layoutName(in.layout), run.setupSeconds,
                     perQuery);
        printSuns(run.suns);
    }

    if (!a.normal.empty()) {
        const QueryResult& r = run.results[0];
        if (a.json) {
            nlohmann::json j = {{"probe", a.probe},
                                {"layout", layoutName(in.layout)},
                                {"brdf", brdfDescription(brdf)},
                                {"method", integrateMethodName(opt.method)},
                                {"samples", isMonteCarlo(opt.method) ? opt.samples : 0},
                                {"sampler", samplerKindName(opt.sampler)},
                                {"seed", opt.seed},
                                {"normal", {qf.queries[0].n.x, qf.queries[0].n.y, qf.queries[0].n.z}},
                                {"view", {qf.queries[0].v.x, qf.queries[0].v.y, qf.queries[0].v.z}},
                                {"value", rgbJson(r.value)},
                                {"stderr", rgbJson(r.stderror)},
                                {"detail", run.detail},
                                {"suns", sunsJson(run.suns)},
                                {"setup_seconds", run.setupSeconds},
                                {"seconds", run.querySeconds}};
            std::printf("%s\n", j.dump().c_str());
        } else {
            std::printf("Lo      %.9g %.9g %.9g\n", r.value[0], r.value[1], r.value[2]);
            std::printf("stderr  %.3g %.3g %.3g\n", r.stderror[0], r.stderror[1], r.stderror[2]);
        }
        return kExitOk;
    }
    std::printf("r,g,b,stderr_r,stderr_g,stderr_b\n");
    for (const QueryResult& r : run.results)
        std::printf("%.9g,%.9g,%.9g,%.6g,%.6g,%.6g\n", r.value[0], r.value[1], r.value[2], r.stderror[0],
                    r.stderror[1], r.stderror[2]);
    return kExitOk;
}

}  // namespace

Action setupIntegrate(CLI::App& sub) {
    auto a = std::make_shared<IntegrateArgs>();
    sub.add_option("PROBE", a->probe, "probe file (a pattern with %s for --from faces)")->required();
    sub.add_option("--from", a->from, "layout (default: from the file's attributes, else its aspect ratio)")
        ->type_name("LAYOUT");
    sub.add_option("--brdf", a->brdf, "lambert (default), phong or ggx")->type_name("B");
    sub.add_option("--albedo", a->albedo, "lambert / phong albedo rho, r,g,b or grey (default 1)")->type_name("RGB");
    sub.add_option("--exponent", a->exponent, "phong exponent e (default 64)")->type_name("E");
    sub.add_option("--roughness", a->roughness, "ggx perceptual roughness p, alpha = p^2 (default 0.3)")
        ->type_name("P");
    sub.add_option("--f0", a->f0, "ggx Schlick F0, r,g,b or grey (default 0.04)")->type_name("RGB");
    sub.add_option("--method", a->method,
                   "reference, uniform, cosine, brdf, env, mis, product (default: BRDF x environment product "
                   "sampling with BRDF sampling, MIS-weighted), sh or prefiltered")
        ->type_name("M");
    sub.add_option("--samples", a->samples, "Monte Carlo samples per query (default 256)")->type_name("N");
    sub.add_option("--seed", a->seed, "seed of the sample points (default 1)")->type_name("S");
    sub.add_option("--sampler", a->sampler, "sobol (default: Owen-scrambled, error from 8 replicates) or random")
        ->type_name("S");
    sub.add_option("--heuristic", a->heuristic, "mis and product weights: power (default) or balance")
        ->type_name("H");
    sub.add_option("--sun", a->sun,
                   "sun handling: auto (default: on for env, mis and product), on or off; suns become cap lights "
                   "integrated without noise")
        ->type_name("MODE");
    sub.add_option("--sh-order", a->shOrder, "sh method: SH order (default 8)")->type_name("L");
    sub.add_option("--prefiltered-size", a->prefilteredSize,
                   "prefiltered method: cube face size (default: from the lobe width)")
        ->type_name("N");
    sub.add_option("--normal", a->normal, "one query: surface normal x,y,z (normalised)")->type_name("XYZ");
    sub.add_option("--view", a->view, "one query: direction towards the viewer x,y,z (default: the normal)")
        ->type_name("XYZ");
    sub.add_option("--queries", a->queries, "CSV of queries with the header nx,ny,nz,vx,vy,vz")->type_name("FILE");
    sub.add_flag("--json", a->json, "one query: print one JSON object");
    addBadPixelsOption(sub, a->badPixels);
    addPartOption(sub, a->part);
    sub.add_option("--threads", a->threads, "worker threads (default 0 = all cores)")->type_name("N");
    sub.add_flag("--quiet,-q", a->quiet, "no progress and no notes on stderr");
    sub.footer(
        "Examples:\n"
        "  ibl integrate forest.exr --brdf lambert --method reference --normal 0,1,0\n"
        "  ibl integrate sunrise.exr --brdf ggx --roughness 0.3 --method mis --samples 256 --normal 0,1,0 "
        "--view 0.6,0.8,0 --json\n"
        "  ibl integrate probe.exr --brdf ggx --roughness 0.1 --samples 1024 --queries q.csv > lo.csv");
    return [a] { return runIntegrate(*a); };
}

}  // namespace ibl::cli
