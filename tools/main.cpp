// ibl: the command line. A table of thin subcommands, one file each
// (cmd_*.cpp); this file parses, dispatches and maps every failure to an exit
// code and one line on stderr.
#include <algorithm>
#include <cstdio>
#include <exception>
#include <new>
#include <string>
#include <string_view>
#include <vector>

#include "cli_common.h"
#include "ibl/io.h"
#include "ibl/text.h"

#ifndef IBL_VERSION
#define IBL_VERSION "unknown"
#endif

namespace ibl::cli {
namespace {

const Subcommand kSubcommands[] = {
    {"convert", "convert a probe to another layout, orientation, size or file format", setupConvert},
    {"info", "describe a probe: layout, statistics, bad pixels, brightest region", setupInfo},
    {"synth", "synthesize an analytic probe (constant, linear, cap, sunsky, checker, sh, axes, chrome)", setupSynth},
    {"sh", "spherical harmonics of a probe (JSON, three.js, shader forms)", setupSh},
    {"dfg", "the split-sum DFG table of GGX as an image, KTX or C/C++ header (glTF, Filament layouts)", setupDfg},
    {"filter", "prefilter a probe: Phong, spherical Gaussian, GGX or irradiance", setupFilter},
    {"bake", "everything a renderer needs for a probe: filament, three, gltf, unity or generic (and batches)", setupBake},
    {"integrate", "outgoing radiance Lo(n, v) from the probe: reference, Monte Carlo, SH, split-sum", setupIntegrate},
    {"compare", "error metrics of an image or probe against a reference: RMSE, relMSE, PSNR, SSIM, FLIP", setupCompare},
    {"bench", "benchmarks: integrate (integrators), render (GL against the reference): error vs time", setupBench},
#ifdef IBL_HAVE_GL
    {"render", "render a scene's objects lit by its probe (OpenGL front end, scene file)", setupRender},
    {"lightmap", "bake light maps of a scene's diffuse objects (probe and lights, with occlusion)", setupLightmap},
#endif
};

// One line: newlines in library or parser messages become "; ".
std::string oneLine(std::string s) {
    while (!s.empty() && (s.back() == '\n' || s.back() == '\r')) s.pop_back();
    for (std::size_t k = 0; (k = s.find('\n', k)) != std::string::npos;) s.replace(k, 1, "; ");
    return s;
}

int fail(int code, const std::string& message) {
    std::fprintf(stderr, "%s: %s\n", commandName().c_str(), oneLine(message).c_str());
    return code;
}

struct Entry {
    CLI::App* app;
    Action action;
};

// The deepest subcommand the parser recognised ("bench render"), or root.
const CLI::App* deepestParsed(const CLI::App& root) {
    const CLI::App* app = &root;
    for (bool found = true; found;) {
        found = false;
        for (const CLI::App* sub : app->get_subcommands())
            if (sub->parsed()) {
                app = sub;
                found = true;
                break;
            }
    }
    return app;
}

// The name for messages: "ibl bench render" once its subcommands were recognised.
void nameFromParsed(const CLI::App& root) {
    std::string name;
    for (const CLI::App* app = deepestParsed(root); app && app != &root; app = app->get_parent())
        name = " " + app->get_name() + name;
    if (!name.empty()) setCommandName("ibl" + name);
}

// A parser error in the project's words. Extra arguments: the first one in
// command-line order, an unknown option with the nearest known name (CLI11
// lists extras in reverse and says "were not expected"); an option given
// twice says so (CLI11: "At Most 1 required but received 2").
std::string parseMessage(const CLI::App& root, const CLI::ParseError& e, int argc, char** argv) {
    const CLI::App* app = deepestParsed(root);
    // an unknown option explains the other errors it causes ("--out is required" after "--ot x")
    {
        const std::vector<std::string> extras = app->remaining();
        std::vector<std::string> names;
        for (const CLI::Option* o : app->get_options()) {
            for (const std::string& l : o->get_lnames()) names.push_back("--" + l);
            for (const std::string& sn : o->get_snames()) names.push_back("-" + sn);
        }
        const std::vector<std::string_view> views(names.begin(), names.end());
        for (int k = 1; k < argc; ++k) {
            const std::string token = argv[k];
            if (std::find(extras.begin(), extras.end(), token) == extras.end()) continue;
            if (token.size() > 1 && token[0] == '-') {
                const std::string name = token.substr(0, token.find('='));
                const auto near = nearestName(name, views);
                return "unknown option '" + name + "'" + (near ? " (did you mean " + std::string(*near) + "?)" : "") +
                       " (see --help)";
            }
            if (dynamic_cast<const CLI::ExtrasError*>(&e)) return "unexpected argument '" + token + "' (see --help)";
        }
    }
    const std::string what = e.what();
    if (dynamic_cast<const CLI::ArgumentMismatch*>(&e)) {
        constexpr std::string_view kAtMost = ": At Most 1 required but received ";
        const std::size_t at = what.find(kAtMost);
        if (at != std::string::npos)
            return what.substr(0, at) + ": given " + what.substr(at + kAtMost.size()) +
                   " times (it takes one value; see --help)";
    }
    return what + " (see --help)";
}

// CLI11 reports an unknown first word only as "a subcommand is required".
void checkSubcommandName(int argc, char** argv) {
    if (argc < 2 || argv[1][0] == '-') return;
    std::string names;
    for (const Subcommand& s : kSubcommands) {
        if (argv[1] == std::string_view(s.name)) return;
        names += names.empty() ? s.name : std::string(", ") + s.name;
    }
    usageError("unknown subcommand '" + std::string(argv[1]) + "' (expected one of: " + names + ")");
}

int parseAndRun(int argc, char** argv) {
    checkSubcommandName(argc, argv);
    CLI::App root{"ibl: image-based lighting toolkit (light probes)", "ibl"};
    root.set_version_flag("--version", std::string("ibl ") + IBL_VERSION + " (" + kConventionsVersion + ")");
    root.require_subcommand(1);
    root.footer("Run 'ibl SUBCOMMAND --help' for the options of a subcommand.");
    std::vector<Entry> entries;
    for (const Subcommand& s : kSubcommands) {
        CLI::App* sub = root.add_subcommand(s.name, s.summary);
        sub->footer("");
        entries.push_back({sub, s.setup(*sub)});
    }
    try {
        root.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        nameFromParsed(root);
        if (e.get_exit_code() == 0) {  // --help, --version
            const int code = root.exit(e);
            flushStdout();
            return code;
        }
        return fail(kExitUsage, parseMessage(root, e, argc, argv));
    }
    nameFromParsed(root);
    for (const Entry& e : entries)
        if (e.app->parsed()) {
            const int code = e.action();
            flushStdout();  // what a subcommand printed is part of its result
            return code;
        }
    return fail(kExitUsage, "no subcommand given (see --help)");
}

}  // namespace
}  // namespace ibl::cli

int main(int argc, char** argv) {
    using namespace ibl::cli;
    setCommandLine(argc, argv);
    installSignalCleanup();
    try {
        return parseAndRun(argc, argv);
    } catch (const CliError& e) {
        return fail(e.exitCode(), e.what());
    } catch (const std::bad_alloc&) {
        return fail(kExitFailure, "out of memory");
    } catch (const std::exception& e) {
        return fail(kExitFailure, std::string("internal error: ") + e.what());
    } catch (...) {
        return fail(kExitFailure, "internal error: unknown exception");
    }
}
