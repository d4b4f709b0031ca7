// `ibl filter IN OUT --kernel phong|gauss|ggx|irradiance [--exponent E]
//  [--sharpness K] [--roughness R] [--to LAYOUT] [--size N]
//  [--method fast|reference] [--report] [--format F] [--quiet]`:
// a prefiltered probe (library: ibl/filter.h). --report prints one JSON line
// on stdout measuring the result against the reference quadrature at 32
// random output texels. --mips is not implemented yet (usage error).
#include <cstdio>
#include <memory>
#include <optional>
#include <string>

#include "cli_common.h"
#include "cli_probe.h"
#include "ibl/convert.h"
#include "ibl/filter.h"

namespace ibl::cli {

namespace {

struct FilterArgs {
    std::string in, out, kernel, to = "vstrip", from, size, method = "fast", format, mips;
    std::string exponent, sharpness, roughness;
    bool report = false, quiet = false;
};

int runFilter(const FilterArgs& a) {
    if (!a.mips.empty()) usageError("--mips: mip chains are not implemented yet");
    auto kernel = parseFilterKernel(a.kernel);
    if (!kernel) usageError("--kernel: unknown kernel '" + a.kernel + "' (expected phong, gauss, ggx or irradiance)");
    auto method = parseFilterMethod(a.method);
    if (!method) usageError("--method: unknown method '" + a.method + "' (expected fast or reference)");
    FilterOptions o;
    o.kernel = *kernel;
    o.method = *method;
    auto param = [&](const char* name, const std::string& text, FilterKernel owner, double& field) {
        if (text.empty()) return;
        if (*kernel != owner) usageError(std::string(name) + " applies only to --kernel " + filterKernelName(owner));
        field = parseNumberOption(name, text);
    };
    param("--exponent", a.exponent, FilterKernel::phong, o.exponent);
    param("--sharpness", a.sharpness, FilterKernel::gauss, o.sharpness);
    param("--roughness", a.roughness, FilterKernel::ggx, o.roughness);
    if (o.kernel == FilterKernel::phong && !(o.exponent > 0)) usageError("--exponent must be > 0");
    if (o.kernel == FilterKernel::gauss && !(o.sharpness > 0)) usageError("--sharpness must be > 0");
    if (o.kernel == FilterKernel::ggx && !(o.roughness > 0 && o.roughness <= 1))
        usageError("--roughness must be in (0, 1]");
    const Layout to = parseLayoutOption("--to", a.to);
    std::optional<Layout> from;
    if (!a.from.empty()) from = parseLayoutOption("--from", a.from);
    std::optional<long long> size;
    if (!a.size.empty()) {
        size = parseSizeOption("--size", a.size);
        (void)unwrap(layoutImageSize(to, *size), kExitUsage, "--size");
    }
    const FileFormat format = outputFormat(a.out, a.format);
    Layout inGuess = from.value_or(hasFacePattern(a.in) ? Layout::faces : Layout::latlong);
    checkOutputFolder(a.out, to);
    checkNotSameFile(a.in, inGuess, a.out, to);

    InputProbe in = readInputProbe(a.in, from, ReadOptions{});
    const Image& src = in.loaded.image;
    const long long n = size.value_or(defaultSizeParameter(in.layout, src.width, src.height, to));
    Progress progress("ibl filter: " + a.out, a.quiet);
    o.exec.progress = progress.callback();
    FilterResult r = unwrap(filterProbeMeasured(src, in.layout, to, n, o, a.report), kExitFailure, a.in);
    progress.finish();

    OutputProbe out;
    out.path = a.out;
    out.layout = to;
    out.format = format;
    out.quiet = a.quiet;
    out.metadata["ibl:source"] = a.in;
    out.metadata["ibl:sourceLayout"] = layoutName(in.layout);
    out.metadata["ibl:commandLine"] = commandLine();
    out.metadata["ibl:filterKernel"] = filterKernelName(o.kernel);
    out.metadata["ibl:filterParameter"] = o.kernel == FilterKernel::irradiance ? "none" : filterParameterText(o);
    out.metadata["ibl:filterMethod"] = filterMethodName(o.method);
    writeOutputProbe(r.image, out);
    if (r.report) std::printf("%s\n", r.report->toJson().c_str());
    return kExitOk;
}

}  // namespace

Action setupFilter(CLI::App& sub) {
    auto a = std::make_shared<FilterArgs>();
    sub.add_option("IN", a->in, "input probe (a pattern with %s for --from faces)")->required();
    sub.add_option("OUT", a->out, "output probe")->required();
    sub.add_option("--kernel", a->kernel, "phong, gauss, ggx or irradiance")->required()->type_name("KERNEL");
    sub.add_option("--exponent", a->exponent, "phong exponent e > 0 (default 64)")->type_name("E");
    sub.add_option("--sharpness", a->sharpness, "gauss (vMF) sharpness k > 0 (default 100)")->type_name("K");
    sub.add_option("--roughness", a->roughness, "ggx perceptual roughness in (0, 1] (default 0.3)")->type_name("R");
    sub.add_option("--to", a->to, "output layout (default vstrip): " + layoutNameList())->type_name("LAYOUT");
    sub.add_option("--from", a->from, "input layout (default: from the file's attributes, else its aspect ratio)")
        ->type_name("LAYOUT");
    sub.add_option("--size", a->size, "output size parameter (cube face edge, or width)")->type_name("N");
    sub.add_option("--method", a->method, "fast (default; pyramid level and support cone) or reference (exhaustive)")
        ->type_name("METHOD");
    sub.add_flag("--report", a->report, "print a JSON line: error against the reference at 32 texels, time");
    sub.add_option("--format", a->format, "output format: exr, exr-half, hdr or png (default: from the extension)")
        ->type_name("FORMAT");
    sub.add_option("--mips", a->mips, "mip chain (not implemented yet)")->type_name("M");
    sub.add_flag("--quiet,-q", a->quiet, "no progress line and no notes");
    return [a] { return runFilter(*a); };
}

}  // namespace ibl::cli
