// Analytic probes (`ibl synth`), each with a closed form (CONVENTIONS.md,
// "Analytic probes"). Every texel holds the average of the analytic L over
// the texel (adaptive supersampling where L is discontinuous), not a point
// sample, so integrals of a synthesized image match the closed forms.
#pragma once
#include <array>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "ibl/error.h"
#include "ibl/exec.h"
#include "ibl/image.h"
#include "ibl/layout.h"

namespace ibl {

using Rgb = std::array<double, 3>;

enum class SynthKind { constant, linear, cap, sunsky, checker, sh, axes };
std::optional<SynthKind> parseSynthKind(std::string_view name);
const char* synthKindName(SynthKind k);

struct SynthParams {
    Rgb value{1, 1, 1};          // constant: L; linear: a; checker: the bright cells
    Rgb gradient{0, 0.5, 0};     // linear: b in L = a + b.w (per channel b = gradient[c] * direction)
    dvec3 direction{0, 1, 0};    // linear gradient axis, cap / sun centre (normalised)
    double halfAngleDeg = 10.0;  // cap half-angle; sun: 0.135 (a 0.27-degree disc)
    Rgb radiance{1, 1, 1};       // cap / sun radiance
    Rgb sky{0, 0, 0};            // cap: value outside; sunsky: zenith sky radiance
    int checkerCells = 256;      // checker: cells around the equator (latlong cells of W / cells px)
    Rgb checkerDark{0, 0, 0};
    std::vector<Rgb> sh;         // sh: coefficients in index order
    int supersample = 0;         // 0 = automatic
};

// The analytic radiance at direction w (no texel averaging).
Rgb synthRadiance(SynthKind kind, const SynthParams& p, const dvec3& w);
// The probe image, n = size parameter as for convert.
Result<Image> synthesize(SynthKind kind, const SynthParams& p, Layout layout, long long n, const ExecOptions& exec = {});

}  // namespace ibl
