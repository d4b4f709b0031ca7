// Analytic probes (`ibl synth`), each with a closed form (CONVENTIONS.md,
// "Analytic probes"). Every texel holds the average of the analytic L over
// the texel (adaptive supersampling where L is discontinuous), not a point
// sample, so integrals of a synthesized image match the closed forms.
//
// The kinds (d = normalize(direction), t = halfAngleDeg in radians):
//   constant  L = value
//   linear    L_c = value_c + gradient_c (d.w)        (needs value_c >= |gradient_c|)
//   cap       L = radiance inside the cone angle(w, d) <= t, sky outside
//   sunsky    L = sky(w) + (angle(w, d) <= t ? radiance : 0), with
//             sky(w) = sky * (0.5 + 0.5 max(0, w.y) + 0.25 (1 - |w.y|)^8):
//             `sky` at the zenith, 0.75 sky at the horizon, 0.5 sky below.
//             Integral over the sphere: sky (2 pi + pi/2 + pi/9)
//             + radiance 2 pi (1 - cos t).
//   checker   cells of the latlong parameterisation (u, v) = toUv(w):
//             checkerCells cells in u, checkerCells / 2 in v, cell (a, b)
//             is value when a + b is even, checkerDark when odd.
//   sh        L = sum_k sh[k] Y_k(w) (ibl/sh.h), order from the count.
//   axes      orientation probe on the background `sky`: caps of 25 degrees
//             around +X red (1,0,0), -X cyan (0,1,1), +Y green (0,1,0),
//             -Y magenta (1,0,1), +Z blue (0,0,1), -Z yellow (1,1,0), and a
//             white (1,1,1) marker cap of 6 degrees around normalize(1,2,3).
//             Any rotation or mirror moves a colour.
//   chrome    a chrome map (filter.h, kernel chrome) without a probe:
//             blotchCount normalised vMF lobes plus the horizon gradient
//             G(w) from `ground` to `sky` (chromeHorizonRadiance, band
//             +-horizonWidthDeg):
//               L(w) = sum_i E_i k_i / (2 pi (1 - exp(-2 k_i))) exp(k_i (d_i.w - 1)) + G(w).
//             From std::mt19937_64(seed), four uniforms u1..u4 in [0, 1) a
//             blotch (53-bit doubles from the raw output, the same on every
//             platform): d_i uniform over the upper hemisphere (y = u1,
//             azimuth 2 pi u2), E_i = radiance * (0.5 + u3) (its energy,
//             radiance x sr), k_i = blotchSharpness * 2^(u4 - 0.5).
//             Integral over the sphere: sum_i E_i + integral of G.
// Images have 3 channels, or 4 when the layout has empty texels (alpha 1 on
// texels with data, 0 and black RGB elsewhere); Layout::faces gives the
// vstrip image.
#pragma once
#include <array>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "ibl/enum_names.h"
#include "ibl/error.h"
#include "ibl/exec.h"
#include "ibl/image.h"
#include "ibl/layout.h"

namespace ibl {

using Rgb = std::array<double, 3>;

enum class SynthKind { constant, linear, cap, sunsky, checker, sh, axes, chrome };
inline constexpr auto kSynthKindNames = std::to_array<EnumName<SynthKind>>({
    {SynthKind::constant, "constant"},
    {SynthKind::linear, "linear"},
    {SynthKind::cap, "cap"},
    {SynthKind::sunsky, "sunsky"},
    {SynthKind::checker, "checker"},
    {SynthKind::sh, "sh"},
    {SynthKind::axes, "axes"},
    {SynthKind::chrome, "chrome"},
});
// Which colour marks which axis in the axes probe (for help texts and metadata).
inline constexpr const char* kSynthAxesLegend =
    "+X red (1,0,0), -X cyan (0,1,1), +Y green (0,1,0), -Y magenta (1,0,1), +Z blue (0,0,1), -Z yellow (1,1,0): "
    "25-degree caps; a white 6-degree cap at normalize(1,2,3)";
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
    unsigned long long seed = 1;  // chrome: the blotches' random stream
    int blotchCount = 6;          // chrome: blotches, 0 .. 1000
    double blotchSharpness = 8.0; // chrome: vMF sharpness scale (1/sqrt(8) = 20 degrees)
    Rgb ground{0, 0, 0};          // chrome: gradient colour below the horizon (sky: above)
    double horizonWidthDeg = 15.0;  // chrome: gradient band half-width, (0, 90]
    int supersample = 0;         // 0 = automatic
};

// Parameters with the defaults of a kind: sunsky gets a 0.27-degree sun
// (halfAngleDeg 0.135) of radiance 1e5 at 30 degrees elevation over a sky of
// (0.4, 0.6, 1.0); chrome blotches of radiance 0.5 over a gradient from
// ground 0.02 to sky (0.2, 0.25, 0.35); the other kinds the SynthParams
// defaults.
SynthParams synthDefaults(SynthKind kind);

// The analytic radiance at direction w (no texel averaging). sh uses the
// largest complete order of the coefficients given.
Rgb synthRadiance(SynthKind kind, const SynthParams& p, const dvec3& w);
// The parameters' ranges: radiances finite, >= 0 and at most FLT_MAX (a
// float holds them), a finite non-zero direction (any length), per-kind
// limits.
Status checkSynthParams(SynthKind kind, const SynthParams& p);
// The probe image, n = size parameter as for convert. Fails (one line) on
// a size the layout cannot take, parameters out of range
// (checkSynthParams), an image above the memory budget (memory.h, with its
// size) or values that overflow a float. supersample > 0 replaces the
// adaptive integration by a plain n x n average in every texel.
Result<Image> synthesize(SynthKind kind, const SynthParams& p, Layout layout, long long n, const ExecOptions& exec = {});

}  // namespace ibl
