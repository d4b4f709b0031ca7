// `ibl synth KIND OUT ...`: analytic probes with closed forms (synth.h).
#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>

#include <nlohmann/json.hpp>

#include "cli_common.h"
#include "cli_probe.h"
#include "ibl/memory.h"
#include "ibl/synth.h"

namespace ibl::cli {
namespace {

using nlohmann::json;

struct SynthArgs {
    std::string kind, out, to, size = "512", format, pixelFormat;
    std::string value, gradient, direction, halfAngle, radiance, sky, cells, sh;
    std::string seed, count, sharpness, ground, horizonWidth, exposure, toConvention;
    bool quiet = false;
    bool tiled = false;
};

// Which kinds read which option: an option a kind ignores is a usage error
// rather than a silently ignored parameter.
struct KindOption {
    const char* name;
    std::string SynthArgs::*field;
    std::vector<SynthKind> kinds;
};
const std::vector<KindOption>& kindOptions() {
    using K = SynthKind;
    static const std::vector<KindOption> table = {
        {"--value", &SynthArgs::value, {K::constant, K::linear, K::checker}},
        {"--gradient", &SynthArgs::gradient, {K::linear}},
        {"--direction", &SynthArgs::direction, {K::linear, K::cap, K::sunsky}},
        {"--half-angle", &SynthArgs::halfAngle, {K::cap, K::sunsky}},
        {"--radiance", &SynthArgs::radiance, {K::cap, K::sunsky, K::chrome}},
        {"--sky", &SynthArgs::sky, {K::cap, K::sunsky, K::chrome}},
        {"--cells", &SynthArgs::cells, {K::checker}},
        {"--sh", &SynthArgs::sh, {K::sh}},
        {"--seed", &SynthArgs::seed, {K::chrome}},
        {"--count", &SynthArgs::count, {K::chrome}},
        {"--sharpness", &SynthArgs::sharpness, {K::chrome}},
        {"--ground", &SynthArgs::ground, {K::chrome}},
        {"--horizon-width", &SynthArgs::horizonWidth, {K::chrome}},
    };
    return table;
}

void checkOptionsApply(const SynthArgs& a, SynthKind kind) {
    for (const KindOption& o : kindOptions()) {
        if ((a.*o.field).empty()) continue;
        bool applies = false;
        for (SynthKind k : o.kinds) applies = applies || k == kind;
        if (!applies) usageError(std::string(o.name) + " does not apply to kind " + synthKindName(kind));
    }
}

bool isSquare(std::size_t n) {
    auto r = static_cast<std::size_t>(std::llround(std::sqrt(static_cast<double>(n))));
    return r * r == n;
}

std::vector<Rgb> shFromList(const std::string& text) {
    std::vector<double> v = parseNumberList("--sh", text);
    std::vector<Rgb> c;
    if (isSquare(v.size())) {  // one grey value per coefficient
        for (double x : v) c.push_back({x, x, x});
    } else if (v.size() % 3 == 0 && isSquare(v.size() / 3)) {  // r,g,b per coefficient
        for (std::size_t k = 0; k < v.size(); k += 3) c.push_back({v[k], v[k + 1], v[k + 2]});
    } else {
        usageError("--sh: " + std::to_string(v.size()) +
                   " numbers are neither (L+1)^2 grey coefficients nor 3 (L+1)^2 r,g,b values");
    }
    return c;
}

Rgb shCoefficient(const std::string& path, const json& e) {
    if (e.is_number()) return {e.get<double>(), e.get<double>(), e.get<double>()};
    if (e.is_array() && e.size() == 3 && e[0].is_number() && e[1].is_number() && e[2].is_number())
        return {e[0].get<double>(), e[1].get<double>(), e[2].get<double>()};
    inputError(path + ": each SH coefficient must be a number or [r, g, b]");
}

// The JSON of CONVENTIONS.md: {"order": L, "basis": "real-orthonormal-yup-v1",
// "coefficients": [[r,g,b], ...]}, or just the coefficient array.
std::vector<Rgb> shFromFile(const std::string& path) {
    std::ifstream f(path);
    if (!f) inputError(path + ": cannot open the SH file");
    json j = json::parse(f, nullptr, false);
    if (j.is_discarded()) inputError(path + ": not a valid JSON file");
    if (j.is_object()) {
        if (j.contains("basis") && j["basis"] != "real-orthonormal-yup-v1")
            inputError(path + ": SH basis " + j["basis"].dump() + " is not real-orthonormal-yup-v1");
        j = j.value("coefficients", json());
    }
    if (!j.is_array() || j.empty() || !isSquare(j.size()))
        inputError(path + ": expected a list of (L+1)^2 SH coefficients");
    std::vector<Rgb> c;
    for (const json& e : j) c.push_back(shCoefficient(path, e));
    return c;
}

std::vector<Rgb> parseShOption(const std::string& text) {
    std::error_code ec;
    bool looksLikeFile = text.size() > 5 && text.substr(text.size() - 5) == ".json";
    if (looksLikeFile || std::filesystem::is_regular_file(text, ec)) return shFromFile(text);
    return shFromList(text);
}

SynthParams synthParams(const SynthArgs& a, SynthKind kind) {
    SynthParams p = synthDefaults(kind);  // per-kind defaults (sunsky: 0.27-degree sun of 1e5)
    if (!a.value.empty()) p.value = parseRgbOption("--value", a.value);
    if (!a.gradient.empty()) p.gradient = parseRgbOption("--gradient", a.gradient);
    if (!a.direction.empty()) p.direction = parseVec3Option("--direction", a.direction);
    if (!a.halfAngle.empty()) {
        p.halfAngleDeg = parseNumberOption("--half-angle", a.halfAngle);
        if (p.halfAngleDeg <= 0 || p.halfAngleDeg > 180) usageError("--half-angle must be in (0, 180] degrees");
    }
    if (!a.radiance.empty()) p.radiance = parseRgbOption("--radiance", a.radiance);
    if (!a.sky.empty()) p.sky = parseRgbOption("--sky", a.sky);
    if (!a.cells.empty()) {
        long long cells = parseSizeOption("--cells", a.cells);
        if (cells < 1 || cells > (1 << 20)) usageError("--cells must be between 1 and 1048576");
        p.checkerCells = static_cast<int>(cells);
    }
    if (!a.seed.empty()) p.seed = static_cast<unsigned long long>(parseSizeOption("--seed", a.seed));
    if (!a.count.empty()) {
        long long count = parseSizeOption("--count", a.count);
        if (count < 0 || count > 1000) usageError("--count must be between 0 and 1000");
        p.blotchCount = static_cast<int>(count);
    }
    if (!a.sharpness.empty()) {
        p.blotchSharpness = parseNumberOption("--sharpness", a.sharpness);
        if (!(p.blotchSharpness > 0)) usageError("--sharpness must be > 0");
    }
    if (!a.ground.empty()) p.ground = parseRgbOption("--ground", a.ground);
    if (!a.horizonWidth.empty()) {
        p.horizonWidthDeg = parseNumberOption("--horizon-width", a.horizonWidth);
        if (!(p.horizonWidthDeg > 0 && p.horizonWidthDeg <= 90)) usageError("--horizon-width must be in (0, 90] degrees");
    }
    if (kind == SynthKind::sh) {
        if (a.sh.empty()) usageError("kind sh needs --sh FILE.json or a comma list of coefficients");
        p.sh = parseShOption(a.sh);
    }
    return p;
}

Metadata synthMetadata(const SynthArgs& a, SynthKind kind) {
    Metadata md;
    md["ibl:commandLine"] = commandLine();
    md["ibl:synth"] = synthKindName(kind);
    if (kind == SynthKind::axes) md["ibl:synthAxes"] = kSynthAxesLegend;
    for (const KindOption& o : kindOptions())
        if (!(a.*o.field).empty()) md[std::string("ibl:synth") + (o.name + 1)] = a.*o.field;  // "ibl:synth-value"
    return md;
}

// Size policy: an output above the memory budget (memory.h) is refused with
// its size before any work (synthesize() checks it too); above
// kLargeOutputBytes in memory a warning gives the size, and for a constant
// (the same value at every size) the size that holds the same probe.
constexpr double kLargeOutputBytes = 1e9;
void checkOutputSize(SynthKind kind, Layout to, long long n) {
    const ImageSize size = unwrap(layoutImageSize(to, n), kExitUsage, "--size");
    const double bytes = double(size.width) * size.height * (hasEmptyTexels(to) ? 4 : 3) * sizeof(float);
    check(checkAllocation(bytes, "the " + std::to_string(size.width) + " x " + std::to_string(size.height) + " " +
                                     layoutName(to) + " output",
                          "a smaller --size lowers it"));
    if (bytes <= kLargeOutputBytes) return;
    std::string m = "--size " + std::to_string(n) + ": the " + std::to_string(size.width) + " x " +
                    std::to_string(size.height) + " " + layoutName(to) + " output is " + byteSizeText(bytes) +
                    " in memory (about as much as a float EXR file)";
    if (kind == SynthKind::constant) m += "; a constant probe is exact at any size (--size 8 holds the same values)";
    warn(m);
}

int runSynth(const SynthArgs& a) {
    auto kind = parseSynthKind(a.kind);
    if (!kind)
        usageError("unknown kind '" + a.kind + "' (expected " + enumNameList(kSynthKindNames, ", ", " or ") + ")");
    FileFormat format = outputFormat(a.out, a.format);
    Layout to = outputLayoutOption(a.out, format, a.to, Layout::latlong);
    const PixelFormat pixelFormat = parsePixelFormatOption(a.pixelFormat, format);
    long long n = parseSizeOption("--size", a.size);
    (void)unwrap(layoutImageSize(to, n), kExitUsage, "--size");
    const double exposure = parseExposureOption(a.exposure, format);
    const std::optional<Convention> toConv = parseToConventionOption(a.toConvention, to, format);
    checkTiledOption(a.tiled, a.out, format, to);
    checkOptionsApply(a, *kind);
    SynthParams params = synthParams(a, *kind);
    check(checkSynthParams(*kind, params), kExitUsage);
    checkOutputFolder(a.out, to);
    checkOutputSize(*kind, to, n);

    Progress progress("ibl synth: " + a.out, a.quiet);
    ExecOptions exec;
    exec.progress = progress.callback();
    // Parameters were checked above; what synthesize refuses now is the
    // output itself (float overflow): exit 1.
    Image img = unwrap(synthesize(*kind, params, to, n, exec), kExitFailure);
    progress.finish();

    OutputProbe out;
    out.path = a.out;
    out.layout = to;
    out.format = format;
    out.pixelFormat = pixelFormat;
    out.exposure = exposure;
    out.metadata = synthMetadata(a, *kind);
    out.toConvention = toConv;
    out.exrTiled = a.tiled;
    out.quiet = a.quiet;
    writeOutputProbe(toConv ? toOutputConvention(img, to, *toConv, a.out, a.quiet) : img, out);
    return kExitOk;
}

}  // namespace

Action setupSynth(CLI::App& sub) {
    auto a = std::make_shared<SynthArgs>();
    sub.add_option("KIND", a->kind,
                   enumNameList(kSynthKindNames, ", ", " or ") + " (axes: " + kSynthAxesLegend + ")")
        ->required();
    sub.add_option("OUT", a->out, "output probe (a pattern with %s for --to faces)")->required();
    sub.add_option("--to", a->to, "layout (default latlong): " + layoutNameList())->type_name("LAYOUT");
    sub.add_option("--size", a->size, "cube face edge for cube layouts, image width otherwise (default 512)")
        ->type_name("N");
    sub.add_option("--value", a->value, "constant: L; linear: a in L = a + b.w; checker: bright cells")
        ->type_name("R,G,B");
    sub.add_option("--gradient", a->gradient, "linear: b = gradient * direction, per channel")->type_name("R,G,B");
    sub.add_option("--direction", a->direction, "linear axis, cap or sun centre (default 0,1,0)")->type_name("X,Y,Z");
    sub.add_option("--half-angle", a->halfAngle, "cap or sun half-angle in degrees (default 10; sun 0.135)")
        ->type_name("DEG");
    sub.add_option("--radiance", a->radiance, "cap or sun radiance; chrome: blotch energy scale (default 0.5)")
        ->type_name("R,G,B");
    sub.add_option("--sky", a->sky, "cap: value outside; sunsky: zenith sky radiance; chrome: gradient above")
        ->type_name("R,G,B");
    sub.add_option("--seed", a->seed, "chrome: random seed of the blotches (default 1)")->type_name("S");
    sub.add_option("--count", a->count, "chrome: number of blotches (default 6)")->type_name("N");
    sub.add_option("--sharpness", a->sharpness, "chrome: blotch vMF sharpness scale (default 8: ~20 degrees)")
        ->type_name("K");
    sub.add_option("--ground", a->ground, "chrome: gradient colour below the horizon (default 0.02)")
        ->type_name("R,G,B");
    sub.add_option("--horizon-width", a->horizonWidth, "chrome: gradient band half-width in degrees (default 15)")
        ->type_name("DEG");
    sub.add_option("--cells", a->cells, "checker: cells around the equator (default 256)")->type_name("N");
    sub.add_option("--sh", a->sh, "sh: coefficients, a JSON file or a comma list (grey or r,g,b each)")
        ->type_name("FILE|LIST");
    sub.add_option("--exposure", a->exposure, "exposure in stops for PNG output")->type_name("EV");
    sub.add_option("--format", a->format, "output format: " + enumNameList(kFileFormatNames, ", ", " or ") + " (default: from the extension)")
        ->type_name("FORMAT");
    addPixelFormatOption(sub, a->pixelFormat);
    addToConventionOption(sub, a->toConvention);
    addTiledOption(sub, a->tiled);
    sub.add_flag("--quiet,-q", a->quiet, "no progress line and no notes");
    return [a] { return runSynth(*a); };
}

}  // namespace ibl::cli
