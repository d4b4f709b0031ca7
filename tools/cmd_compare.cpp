// `ibl compare A B`: error metrics of a test image A against a reference B
// (compare.h), as a table or one JSON object, an optional heatmap, and
// --fail-above limits for an exit status (like idiff).
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>

#include <nlohmann/json.hpp>

#include "cli_common.h"
#include "cli_probe.h"
#include "ibl/compare.h"
#include "ibl/enum_names.h"

namespace ibl::cli {
namespace {

using nlohmann::ordered_json;

// One row per metric: its key (JSON, table, --fail-above), where it is held,
// and whether larger means worse (only those take --fail-above).
struct MetricRow {
    const char* key;
    double CompareMetrics::*field;
    bool largerIsWorse;
    bool imagesOnly;  // not defined for --probe
    const char* help;
};
constexpr MetricRow kMetrics[] = {
    {"rmse", &CompareMetrics::rmse, true, false, "sqrt(mean over pixels and channels of (A-B)^2)"},
    {"relmse", &CompareMetrics::relmse, true, false, "mean of (A-B)^2 / (B^2 + eps) (Rousselle et al. 2011)"},
    {"psnr", &CompareMetrics::psnr, false, false, "10 log10(peak^2 / MSE) on HDR values, peak = max of B (dB)"},
    {"psnr_ldr", &CompareMetrics::psnrLdr, false, false, "PSNR of sRGB(clamp(x, 0, 1)), peak 1 (dB)"},
    {"ssim", &CompareMetrics::ssim, false, true, "SSIM (Wang et al. 2004) of the sRGB-encoded luminance"},
    {"flip", &CompareMetrics::flip, true, true, "mean LDR-FLIP (Andersson et al. 2020) of clamp(x, 0, 1)"},
    {"hdrflip", &CompareMetrics::hdrflip, true, true, "mean HDR-FLIP (Andersson et al. 2021), ACES exposures"},
    {"mean_abs", &CompareMetrics::meanAbs, true, false, "mean |A-B| over pixels and channels"},
    {"max_abs", &CompareMetrics::maxAbs, true, false, "max |A-B|"},
    {"rel_mean_abs", &CompareMetrics::relMeanAbs, true, false, "sum |A-B| / sum |B|"},
    {"over_threshold", &CompareMetrics::overThreshold, true, false, "share of pixels with max |A-B| > threshold"},
};

const MetricRow* findMetric(std::string_view key) {
    for (const MetricRow& r : kMetrics)
        if (key == r.key) return &r;
    return nullptr;
}

std::string metricKeys(bool largerIsWorseOnly) {
    std::string s;
    for (const MetricRow& r : kMetrics)
        if (!largerIsWorseOnly || r.largerIsWorse) s += (s.empty() ? "" : ", ") + std::string(r.key);
    return s;
}

enum class HeatmapMetric { flip, hdrflip, abs };
constexpr auto kHeatmapMetricNames = std::to_array<EnumName<HeatmapMetric>>(
    {{HeatmapMetric::flip, "flip"}, {HeatmapMetric::hdrflip, "hdrflip"}, {HeatmapMetric::abs, "abs"}});

struct CompareArgs {
    std::string a, b, mask = "auto", fromA, fromB, heatmap, heatmapMetric, heatmapMax;
    std::string threshold, epsilon, ppd;
    std::vector<std::string> failAbove;
    bool probe = false, json = false;
};

struct Limit {
    const MetricRow* metric;
    double value;
};

// Everything the command line says, checked before any file is read.
struct ComparePlan {
    CompareOptions opt;
    std::vector<Limit> limits;
    std::optional<Layout> fromA, fromB;
    std::optional<HeatmapMetric> heatmap;
    std::optional<double> heatmapMax;
};

ComparePlan planCompare(const CompareArgs& a) {
    ComparePlan p;
    if (!a.threshold.empty()) p.opt.threshold = parseNumberOption("--threshold", a.threshold);
    if (p.opt.threshold < 0) usageError("--threshold must be >= 0");
    if (!a.epsilon.empty()) p.opt.relmseEpsilon = parseNumberOption("--epsilon", a.epsilon);
    if (!(p.opt.relmseEpsilon > 0)) usageError("--epsilon must be > 0");
    if (!a.ppd.empty()) p.opt.ppd = parseNumberOption("--ppd", a.ppd);
    if (!(p.opt.ppd > 0)) usageError("--ppd must be > 0");
    if (!a.probe && (!a.fromA.empty() || !a.fromB.empty())) usageError("--from-a and --from-b need --probe");
    if (!a.fromA.empty()) p.fromA = parseLayoutOption("--from-a", a.fromA);
    if (!a.fromB.empty()) p.fromB = parseLayoutOption("--from-b", a.fromB);
    for (const std::string& f : a.failAbove) {
        const std::size_t eq = f.find('=');
        if (eq == std::string::npos) usageError("--fail-above: '" + f + "' is not METRIC=VALUE");
        const MetricRow* m = findMetric(f.substr(0, eq));
        if (!m || !m->largerIsWorse)
            usageError("--fail-above: '" + f.substr(0, eq) + "' is not one of " + metricKeys(true));
        if (a.probe && m->imagesOnly)
            usageError("--fail-above: " + std::string(m->key) + " is not computed with --probe");
        p.limits.push_back({m, parseNumberOption("--fail-above " + std::string(m->key), f.substr(eq + 1))});
    }
    if (!a.heatmap.empty()) {
        const std::string name = a.heatmapMetric.empty() ? (a.probe ? "abs" : "flip") : a.heatmapMetric;
        p.heatmap = parseEnum(kHeatmapMetricNames, name);
        if (!p.heatmap)
            usageError("--heatmap-metric: '" + name + "' is not one of " + enumNameList(kHeatmapMetricNames));
        if (a.probe && *p.heatmap != HeatmapMetric::abs)
            usageError("--heatmap-metric " + name + ": FLIP is not computed with --probe (use abs)");
        if (!a.heatmapMax.empty()) {
            p.heatmapMax = parseNumberOption("--heatmap-max", a.heatmapMax);
            if (!(*p.heatmapMax > 0)) usageError("--heatmap-max must be > 0");
        }
        checkOutputFolder(a.heatmap, Layout::latlong);
        checkNotSameFile(a.a, p.fromA.value_or(Layout::latlong), a.heatmap, Layout::latlong);
        checkNotSameFile(a.b, p.fromB.value_or(Layout::latlong), a.heatmap, Layout::latlong);
    } else if (!a.heatmapMetric.empty() || !a.heatmapMax.empty()) {
        usageError("--heatmap-metric and --heatmap-max need --heatmap");
    }
    p.opt.nameA = a.a;
    p.opt.nameB = a.b;
    return p;
}

struct Inputs {
    Image a, b;
    Layout layoutA = Layout::latlong, layoutB = Layout::latlong;
    std::string maskText = "none";
};

Inputs readInputs(const CompareArgs& args, ComparePlan& p) {
    Inputs in;
    if (args.probe) {
        InputProbe a = readInputProbe(args.a, p.fromA, ReadOptions{});
        InputProbe b = readInputProbe(args.b, p.fromB, ReadOptions{});
        in.layoutA = a.layout;
        in.layoutB = b.layout;
        in.a = std::move(a.loaded.image);
        in.b = std::move(b.loaded.image);
    } else {
        in.a = readImageFile(args.a).image;
        in.b = readImageFile(args.b).image;
    }
    if (args.mask == "none") return in;
    if (args.mask == "auto") {
        if (args.probe) return in;  // texels without data have no solid angle
        p.opt.coverage = intersectCoverage(coverageFromAlpha(in.a), coverageFromAlpha(in.b));
        if (!p.opt.coverage.empty()) in.maskText = "alpha > 0.5";
        return in;
    }
    const Image mask = readImageFile(args.mask).image;
    p.opt.coverage = unwrap(coverageFromMask(mask, in.b.width, in.b.height, args.mask));
    in.maskText = args.mask + (mask.hasAlpha() ? " (alpha > 0.5)" : " (first channel > 0.5)");
    return in;
}

// JSON has no infinity: +inf is the string "inf", a metric not computed is null.
ordered_json number(double v) {
    if (std::isnan(v)) return nullptr;
    if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
    return v;
}

ordered_json resultJson(const CompareArgs& args, const ComparePlan& p, const Inputs& in, const CompareMetrics& m) {
    ordered_json j;
    j["a"] = args.a;
    j["b"] = args.b;
    j["mode"] = args.probe ? "probe" : "image";
    if (args.probe) {
        j["layout_a"] = layoutName(in.layoutA);
        j["layout_b"] = layoutName(in.layoutB);
        j["solid_angle_sr"] = m.weight;
    }
    j["width"] = in.b.width;
    j["height"] = in.b.height;
    j["pixels"] = m.pixels;
    j["mask"] = in.maskText;
    for (const MetricRow& r : kMetrics) j[r.key] = number(m.*r.field);
    j["psnr_peak"] = number(m.psnrPeak);
    j["relmse_epsilon"] = p.opt.relmseEpsilon;
    j["threshold"] = p.opt.threshold;
    if (!args.probe) {
        j["ppd"] = p.opt.ppd;
        j["hdrflip_exposures"] = {{"start", m.hdrflipStart}, {"stop", m.hdrflipStop}, {"count", m.hdrflipExposures}};
    }
    return j;
}

std::string valueText(double v) {
    if (std::isnan(v)) return "n/a";
    if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.6g", v);
    return buf;
}

void printTable(const CompareArgs& args, const ComparePlan& p, const Inputs& in, const CompareMetrics& m) {
    std::printf("A (test):       %s (%dx%d, %d channels%s%s)\n", args.a.c_str(), in.a.width, in.a.height,
                in.a.channels, args.probe ? ", " : "", args.probe ? layoutName(in.layoutA) : "");
    std::printf("B (reference):  %s (%dx%d, %d channels%s%s)\n", args.b.c_str(), in.b.width, in.b.height,
                in.b.channels, args.probe ? ", " : "", args.probe ? layoutName(in.layoutB) : "");
    if (args.probe)
        std::printf("compared:       %llu texels of B's layout, %.6g sr (A converted to B's layout), mask %s\n",
                    static_cast<unsigned long long>(m.pixels), m.weight, in.maskText.c_str());
    else
        std::printf("compared:       %llu of %zu pixels, mask %s\n", static_cast<unsigned long long>(m.pixels),
                    in.b.pixelCount(), in.maskText.c_str());
    for (const MetricRow& r : kMetrics) {
        const double v = m.*r.field;
        std::string note;
        const std::string key = r.key;
        if (key == "relmse") note = "eps " + valueText(p.opt.relmseEpsilon);
        if (key == "psnr") note = "dB, peak " + valueText(m.psnrPeak) + " = max of B";
        if (key == "psnr_ldr") note = "dB, sRGB of clamp(x, 0, 1), peak 1";
        if (key == "flip" && !args.probe) note = valueText(p.opt.ppd) + " pixels per degree";
        if (key == "hdrflip" && !args.probe)
            note = std::to_string(m.hdrflipExposures) + " exposures, " + valueText(m.hdrflipStart) + " to " +
                   valueText(m.hdrflipStop) + " stops";
        if (key == "over_threshold") note = "max |A-B| > " + valueText(p.opt.threshold);
        if (std::isnan(v) && args.probe && r.imagesOnly) note = "not defined for probes";
        std::printf("  %-15s %-12s %s\n", r.key, valueText(v).c_str(), note.empty() ? "" : ("(" + note + ")").c_str());
    }
}

void writeHeatmap(const CompareArgs& args, const ComparePlan& p, const CompareMaps& maps, const CompareMetrics& m) {
    const std::vector<float>* values = &maps.absDiff;
    double maxValue = 1.0;
    std::string title;
    switch (*p.heatmap) {
        case HeatmapMetric::flip:
            values = &maps.flip;
            title = "LDR-FLIP, mean " + valueText(m.flip);
            break;
        case HeatmapMetric::hdrflip:
            values = &maps.hdrflip;
            title = "HDR-FLIP, mean " + valueText(m.hdrflip);
            break;
        case HeatmapMetric::abs:
            maxValue = m.maxAbs > 0 ? m.maxAbs : 1.0;
            title = "max over channels of |A-B|, max " + valueText(m.maxAbs);
            break;
    }
    if (p.heatmapMax) maxValue = *p.heatmapMax;  // every metric (FLIP's default top is 1)
    std::vector<TextLabel> labels;
    Image img = heatmapImage(*values, maps.width, maps.height, maxValue, title, p.opt.coverage, &labels);
    drawLabels(img, labels);
    WriteOptions w;
    w.metadata["ibl:commandLine"] = commandLine();
    w.metadata["ibl:heatmap"] = title + ", colour map magma over [0, " + valueText(maxValue) + "]";
    (void)unwrap(writeImage(args.heatmap, img, w));
}

int runCompare(const CompareArgs& args) {
    ComparePlan p = planCompare(args);
    PhaseTimes times("compare");
    Inputs in = readInputs(args, p);
    times.mark("read");
    CompareMaps maps;
    CompareMaps* mapsOut = p.heatmap ? &maps : nullptr;
    const CompareMetrics m = args.probe ? unwrap(compareProbes(in.a, in.layoutA, in.b, in.layoutB, p.opt, mapsOut))
                                        : unwrap(compareImages(in.a, in.b, p.opt, mapsOut));
    times.mark("compare");
    if (args.json)
        std::printf("%s\n",
                    resultJson(args, p, in, m).dump(-1, ' ', false, nlohmann::json::error_handler_t::replace).c_str());
    else
        printTable(args, p, in, m);
    if (p.heatmap) {
        writeHeatmap(args, p, maps, m);
        times.mark("heatmap");
    }
    std::string exceeded;
    for (const Limit& l : p.limits) {
        const double v = m.*(l.metric->field);
        if (v > l.value || std::isnan(v))
            exceeded += (exceeded.empty() ? "" : ", ") + std::string(l.metric->key) + " " + valueText(v) + " > " +
                        valueText(l.value);
    }
    if (!exceeded.empty()) {
        flushStdout();
        throw CliError(kExitFailure, "above the limit: " + exceeded);
    }
    return kExitOk;
}

std::string helpText() {
    std::string s =
        "Compares a test image A with a reference B (every metric treats B as the reference).\n"
        "Metrics (over covered pixels, the 3 channels; d = A - B):\n";
    for (const MetricRow& r : kMetrics) s += "  " + std::string(r.key) + ": " + r.help + "\n";
    s += "SSIM: 11x11 Gaussian window, sigma 1.5, K1 0.01, K2 0.03, L 1, windows cut at the border.\n"
         "FLIP: default 67 pixels per degree (0.7 m from a 0.7 m wide 3840-pixel monitor).\n"
         "--probe: A is converted to B's layout and size, texels weighted by solid angle; SSIM and FLIP\n"
         "are not defined there. JSON: +inf is \"inf\", a metric not computed is null.\n"
         "Exit status: 0, 1 for bad input or a --fail-above limit passed, 2 for usage errors.";
    return s;
}

}  // namespace

Action setupCompare(CLI::App& sub) {
    auto a = std::make_shared<CompareArgs>();
    sub.footer(helpText());
    sub.add_option("A", a->a, "test image (or probe with --probe)")->required();
    sub.add_option("B", a->b, "reference image (or probe with --probe)")->required();
    sub.add_option("--mask", a->mask,
                   "auto (alpha > 0.5 where A or B has alpha), none, or a mask image (its alpha, else its first "
                   "channel, > 0.5)")
        ->type_name("auto|none|FILE");
    sub.add_flag("--probe", a->probe, "compare probes as functions on the sphere (any two layouts)");
    sub.add_option("--from-a", a->fromA, "layout of A with --probe (default: detected)")->type_name("LAYOUT");
    sub.add_option("--from-b", a->fromB, "layout of B with --probe (default: detected)")->type_name("LAYOUT");
    sub.add_flag("--json", a->json, "print one JSON object instead of the table");
    sub.add_option("--heatmap", a->heatmap, "write a colour-mapped error image with a legend bar")
        ->type_name("OUT.png");
    sub.add_option("--heatmap-metric", a->heatmapMetric,
                   "flip (LDR-FLIP, default for images), hdrflip, or abs (max |A-B|, default for --probe)")
        ->type_name(enumNameList(kHeatmapMetricNames, "|"));
    sub.add_option("--heatmap-max", a->heatmapMax, "value at the top of the colour map (abs: default max |A-B|)")
        ->type_name("X");
    sub.add_option("--threshold", a->threshold, "over_threshold counts pixels with max |A-B| > T (default 0.01)")
        ->type_name("T");
    sub.add_option("--epsilon", a->epsilon, "relmse's eps in (A-B)^2 / (B^2 + eps) (default 0.01)")->type_name("E");
    sub.add_option("--ppd", a->ppd, "FLIP viewing condition, pixels per degree (default 67.02)")->type_name("X");
    sub.add_option("--fail-above", a->failAbove,
                   "exit 1 when METRIC exceeds VALUE (repeatable; " + metricKeys(true) + ")")
        ->type_name("METRIC=VALUE")
        ->expected(1)
        ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
    return [a] { return runCompare(*a); };
}

}  // namespace ibl::cli
