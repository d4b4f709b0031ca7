// `ibl sh IN --order L [--from LAYOUT] [--window W[:WIDTH]] [--irradiance]
//  [--json] [--format ours|threejs|three|shader|filament|unity|gltf] [--threejs-frame world|equirect]`:
// spherical-harmonic coefficients of a probe (library: ibl/sh.h).
//
// Registration (the subcommand table of main.cpp): declare
//   Action setupSh(CLI::App& sub);
// in cli_common.h next to setupInfo, and add to kSubcommands
//   {"sh", "spherical harmonics of a probe (JSON, three.js, shader forms)", setupSh},
//
// Output goes to stdout: the coefficients as JSON (--json) or as a table;
// the window choice and warnings go to stderr, so `--json > probe.json` is
// pure JSON.
#include <array>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>

#include "cli_common.h"
#include "cli_probe.h"
#include "ibl/sh.h"
#include "ibl/sh_engines.h"

namespace ibl::cli {

Action setupSh(CLI::App& sub);

namespace {

struct ShArgs {
    std::string in, from, window = "none", format = "ours", frame = "world", badPixels = "error";
    int order = 2, part = 0;
    bool irradiance = false, json = false, quiet = false;
};

// "hanning" or "hanning:3.5" (width in bands; default order + 1).
ShWindow parseWindowOption(const std::string& text) {
    const std::size_t colon = text.find(':');
    const std::string name = text.substr(0, colon);
    auto kind = parseShWindowKind(name);
    if (!kind) usageError("--window: unknown window '" + name + "' (expected " + enumNameList(kShWindowKindNames, ", ", " or ") + ")");
    ShWindow w{*kind, 0.0};
    if (colon != std::string::npos) {
        if (*kind != ShWindowKind::hanning && *kind != ShWindowKind::lanczos)
            usageError("--window: only hanning and lanczos take a width");
        w.width = parseNumberOption("--window", text.substr(colon + 1));
        if (w.width <= 0.0) usageError("--window: the width must be > 0");
    }
    return w;
}

void reportWindow(const ShWindowChoice& c, bool quiet) {
    if (!c.nonNegative)
        warn("no window keeps the irradiance non-negative (band 0 alone is negative: min " +
             std::to_string(c.minIrradianceAfter) + ")");
    if (quiet) return;
    std::fprintf(stderr, "%s: window %s", commandName().c_str(), shWindowName(c.window.kind));
    if (c.window.kind != ShWindowKind::none) std::fprintf(stderr, " width %.6g", c.window.width);
    std::fprintf(stderr, "; min irradiance %.6g before, %.6g after\n", c.minIrradianceBefore, c.minIrradianceAfter);
}

void printTable(const ShRgb& c, int count, const char* what) {
    std::printf("%s\n  %4s %4s %4s %16s %16s %16s\n", what, "k", "l", "m", "r", "g", "b");
    for (int k = 0; k < count; ++k) {
        int l = 0;
        while (shCount(l) <= k) ++l;
        std::printf("  %4d %4d %4d %16.9g %16.9g %16.9g\n", k, l, k - l * (l + 1), c[k][0], c[k][1], c[k][2]);
    }
}

int runSh(const ShArgs& a) {
    if (a.order < 0 || a.order > kShMaxOrder)
        usageError("--order: " + std::to_string(a.order) + " is outside [0, " + std::to_string(kShMaxOrder) + "]");
    const std::string format = a.format == "three" ? "threejs" : a.format;  // three: the engine's name
    if (format != "ours" && format != "threejs" && format != "shader" && format != "filament" && format != "unity" &&
        format != "gltf")
        usageError("--format: unknown form '" + a.format +
                   "' (expected ours, threejs (or three), shader, filament, unity or gltf)");
    if (format == "gltf" && a.irradiance)
        usageError("--irradiance with --format gltf: irradianceCoefficients are the irradiance already; leave "
                   "--irradiance out");
    if ((format == "filament" || format == "unity") && a.irradiance)
        usageError("--irradiance with --format " + format + ": the " + format +
                   " form is the irradiance divided by pi already; leave --irradiance out");
    if (a.frame != "world" && format != "threejs")
        usageError("--threejs-frame applies to --format threejs only");
    if (a.frame != "world" && a.frame != "equirect")
        usageError("--threejs-frame: '" + a.frame + "' (expected world or equirect)");
    if (format == "threejs" && a.irradiance)
        usageError("--irradiance with --format threejs: three.js applies the Lambert factors itself "
                   "(getIrradianceAt); export radiance");
    const ShWindow requested = parseWindowOption(a.window);
    std::optional<Layout> from;
    if (!a.from.empty()) from = parseLayoutOption("--from", a.from);
    const BadPixelPolicy policy = parseBadPixelsOption(a.badPixels);
    InputProbe in = readCheckedProbe(a.in, from, ReadOptions{.part = a.part}, policy, a.quiet);
    Progress progress("ibl sh: " + a.in, a.quiet);
    ShProjection p = unwrap(shProject(in.loaded.image, in.layout, a.order, ExecOptions{0, progress.callback()}),
                            kExitFailure, a.in);
    progress.finish();
    if (p.skippedTexels > 0)
        warn(a.in + ": skipped " + std::to_string(p.skippedTexels) + " texels with NaN/Inf values (" +
             std::to_string(p.solidAngleSr) + " of 4 pi sr used)");
    ShWindowChoice choice = shResolveWindow(p.coefficients, a.order, requested);
    if (requested.kind != ShWindowKind::none) reportWindow(choice, a.quiet);
    const ShRgb radiance = shApplyWindow(p.coefficients, a.order, choice.window);
    if (format != "ours" && a.order > 2 && !a.quiet)
        warn("--format " + a.format + " holds bands 0-2 only; bands 3-" + std::to_string(a.order) + " are dropped");
    if (format == "filament") {
        if (a.json) {
            std::printf("%s\n", shToFilamentJson(radiance, a.order).c_str());
        } else {
            std::array<Rgb, 9> f = shToFilament(radiance, a.order);
            printTable(ShRgb(f.begin(), f.end()), 9,
                       "Filament (cmgen --sh-shader): E(n)/pi = f0 + f1 y + f2 z + f3 x + f4 yx + f5 yz + "
                       "f6 (3z^2 - 1) + f7 zx + f8 (x^2 - y^2)");
        }
    } else if (format == "unity") {
        if (a.json) {
            std::printf("%s\n", shToUnityJson(radiance, a.order).c_str());
        } else {
            const UnitySh u = shToUnity(radiance, a.order);
            std::printf("Unity shader constants (ShadeSH9 = E/pi; Unity axes: d = (-x, y, z) of ours)\n");
            const std::pair<const char*, const std::array<double, 4>*> rows[] = {
                {"unity_SHAr", &u.SHAr}, {"unity_SHAg", &u.SHAg}, {"unity_SHAb", &u.SHAb}, {"unity_SHBr", &u.SHBr},
                {"unity_SHBg", &u.SHBg}, {"unity_SHBb", &u.SHBb}, {"unity_SHC", &u.SHC}};
            for (const auto& [name, v] : rows)
                std::printf("  %-10s %16.9g %16.9g %16.9g %16.9g\n", name, (*v)[0], (*v)[1], (*v)[2], (*v)[3]);
        }
    } else if (format == "gltf") {
        if (a.json) {
            std::printf("%s\n", shToGltfJson(radiance, a.order).c_str());
        } else {
            std::array<Rgb, 9> g = shToGltf(radiance, a.order);
            printTable(ShRgb(g.begin(), g.end()), 9,
                       "glTF EXT_lights_image_based irradianceCoefficients (irradiance E_lm, Babylon.js' signed basis; "
                       "diffuse = intensity E(n) / pi)");
        }
    } else if (format == "ours") {
        const ShRgb out = a.irradiance ? shIrradiance(radiance, a.order) : radiance;
        if (a.json)
            std::printf("%s\n", shToJson(out, a.order).c_str());
        else
            printTable(out, shCount(a.order), a.irradiance ? "irradiance coefficients (A_l L_lm), basis real-orthonormal-yup-v1"
                                                           : "radiance coefficients L_lm, basis real-orthonormal-yup-v1");
    } else if (format == "threejs") {
        const ThreeJsFrame frame = a.frame == "world" ? ThreeJsFrame::world : ThreeJsFrame::equirect;
        if (a.json) {
            std::printf("%s\n", shToThreeJsJson(radiance, a.order, frame).c_str());
        } else {
            std::array<Rgb, 9> t = shToThreeJs(radiance, a.order, frame);
            printTable(ShRgb(t.begin(), t.end()), 9, "three.js SphericalHarmonics3 coefficients (radiance)");
        }
    } else {
        if (a.json) {
            std::printf("%s\n", shToShaderJson(radiance, a.order, a.irradiance).c_str());
        } else {
            std::array<Rgb, 9> s = shToShader(radiance, a.order, a.irradiance);
            printTable(ShRgb(s.begin(), s.end()), 9,
                       "shader form: f(n) = s0 + s1 y + s2 z + s3 x + s4 xy + s5 yz + s6 z^2 + s7 xz + s8 (x^2 - y^2)");
        }
    }
    return kExitOk;
}

}  // namespace

Action setupSh(CLI::App& sub) {
    auto a = std::make_shared<ShArgs>();
    sub.add_option("IN", a->in, "probe file (a pattern with %s for --from faces)")->required();
    sub.add_option("--order", a->order, "highest SH band L (0-32; default 2)")->type_name("L");
    sub.add_option("--from", a->from, "layout (default: from the file's attributes, else its aspect ratio)")
        ->type_name("LAYOUT");
    sub.add_option("--window", a->window,
                   "deringing window: none (default), hanning[:WIDTH], lanczos[:WIDTH] or auto (mildest window "
                   "keeping the irradiance non-negative)")
        ->type_name("W");
    sub.add_flag("--irradiance", a->irradiance, "output Lambertian irradiance (bands times A_l) instead of radiance");
    sub.add_flag("--json", a->json, "print JSON (CONVENTIONS form for --format ours)");
    sub.add_option("--format", a->format,
                   "ours (default), threejs or three (LightProbe / SphericalHarmonics3), shader, filament (cmgen "
                   "--sh-shader: E/pi, Filament's constants), unity (unity_SHAr..unity_SHC, Unity's left-handed "
                   "axes) or gltf (EXT_lights_image_based irradianceCoefficients: irradiance in Babylon.js' signed "
                   "basis)")
        ->type_name("FORM");
    sub.add_option("--threejs-frame", a->frame,
                   "world (default: three.js world axes are ours, both right-handed +Y up) or equirect (the frame three.js gives this image loaded as an equirectangular texture: Ry(90 deg))")
        ->type_name("FRAME");
    addBadPixelsOption(sub, a->badPixels);
    addPartOption(sub, a->part);
    sub.add_flag("--quiet,-q", a->quiet, "no progress line and no notes");
    return [a] { return runSh(*a); };
}

}  // namespace ibl::cli

