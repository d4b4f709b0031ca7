// Prefiltered probes: Phong, spherical-Gaussian and GGX lobes, and Lambertian
// irradiance (CONVENTIONS.md, "Integrals" and "Filtering and resampling").
//
// Common principles
//   * Directions are file directions of the source (no reorientation).
//   * Output texel (i, j) holds the filtered function at its centre
//     direction m. fast only: a kernel narrower than an output texel
//     (filterKernelWidthRad below the mean output texel size
//     sqrt(4 pi / valid texels)) is replaced by plain conversion
//     (convert.h): the texel's area average, the zero-width limit
//     CONVENTIONS asks for. reference always does the quadrature.
//   * fast: the quadrature over the coarsest source-pyramid level whose
//     largest texel is <= levelFraction (1/8) of the kernel width, over the
//     texels whose weight is >= supportCutoff (1e-6) of the peak (see
//     filter.cpp for the error argument). Measured on forest.exr (512 x 256
//     -> 32^2 cube): relative RMS against reference ~2e-6 for phong 64,
//     gauss 100, ggx 0.3 (level 0), 2e-3 for irradiance (level 3).
//   * Quadrature: sum over source texels s of L_s W(m, w_s) Omega_s with exact
//     texel solid angles Omega_s, accumulated in double, divided by
//     sum W(m, w_s) Omega_s (a constant probe is returned exactly). Irradiance
//     is the cosine lobe scaled to its exact integral pi:
//     E = pi * sum L_s max(0, m.w_s) Omega_s / sum max(0, m.w_s) Omega_s, so
//     a constant c gives pi c exactly.
//   * Weights (c = m.w), each up to a constant that cancels in the ratio:
//       phong       max(0, c)^e                           (P_e)
//       gauss       exp(k (c - 1))                        (G_k, vMF)
//       ggx         D(h) / 4 max(0, c), h = normalize(m + w), n = v = m,
//                   (n.h)^2 = (1 + c) / 2                 (S_p, alpha = p^2)
//       irradiance  max(0, c)                             (E, not normalised)
//   * Source texels with NaN/Inf values or no data are skipped.
//   * Threads and progress through FilterOptions::exec (rows of the output).
//   * Errors: a Result with a one-line message (bad parameters, sizes).
#pragma once
#include <optional>
#include <string>
#include <string_view>

#include "ibl/error.h"
#include "ibl/exec.h"
#include "ibl/image.h"
#include "ibl/layout.h"

namespace ibl {

enum class FilterKernel { phong, gauss, ggx, irradiance };
enum class FilterMethod { fast, reference };

std::optional<FilterKernel> parseFilterKernel(std::string_view name);
const char* filterKernelName(FilterKernel k);
std::optional<FilterMethod> parseFilterMethod(std::string_view name);
const char* filterMethodName(FilterMethod m);

struct FilterOptions {
    FilterKernel kernel = FilterKernel::phong;
    double exponent = 64.0;    // phong e > 0
    double sharpness = 100.0;  // gauss k > 0
    double roughness = 0.3;    // ggx perceptual roughness p in (0, 1] (alpha = p^2)
    FilterMethod method = FilterMethod::fast;
    // fast: largest source-pyramid texel (its angular size, sqrt of its solid
    // angle) as a fraction of the kernel's angular width.
    double levelFraction = 1.0 / 8.0;
    // fast: relative weight below which a source texel is outside the kernel's support.
    double supportCutoff = 1e-6;
    ExecOptions exec;
};

// The kernel's angular width in radians (the scale the fast path compares
// texels against): phong 1/sqrt(e), gauss 1/sqrt(k) (the standard deviation
// of the lobe's small-angle Gaussian), ggx 2 alpha sqrt(sqrt(2) - 1) (the
// half width at half maximum of D in the reflected direction, ~1.29 alpha),
// irradiance 1.
double filterKernelWidthRad(const FilterOptions& opt);
// "e=64", "k=100", "p=0.3" or "" (irradiance): the kernel's parameter for metadata.
std::string filterParameterText(const FilterOptions& opt);

// What the fast path did and how far it is from the reference.
struct FilterReport {
    FilterKernel kernel = FilterKernel::phong;
    FilterMethod method = FilterMethod::fast;
    std::string path;          // "quadrature" or "convert" (kernel narrower than an output texel)
    int level = 0;             // source pyramid level used by the quadrature
    double rmsRelError = 0.0;  // over the sampled directions, |result - reference| / |reference| (RGB norms)
    double maxRelError = 0.0;
    int directions = 0;        // output texels measured
    double seconds = 0.0;      // time of the filtering (not of the measurement)
    double referenceSeconds = 0.0;  // time of the reference at the measured texels
    // {"kernel": ..., "rms_rel_error": x, "max_rel_error": y, "directions": k, "seconds": t, "method": ..., ...}
    std::string toJson() const;
};

struct FilterResult {
    Image image;
    std::optional<FilterReport> report;
};

// Filters src (layout `from`) into layout `to` of size parameter n (0 =
// defaultSizeParameter of convert.h). Output has 3 channels, or 4 when `to`
// has empty texels (alpha 1 on texels with data).
Result<Image> filterProbe(const Image& src, Layout from, Layout to, long long n, const FilterOptions& opt);
// ... and with report = true also measures the result against the reference
// quadrature at `directions` random output texels (fixed seed).
Result<FilterResult> filterProbeMeasured(const Image& src, Layout from, Layout to, long long n,
                                         const FilterOptions& opt, bool report, int directions = 32);

// The reference quadrature at one direction m (file directions), every source
// texel, double precision: for tests and the report. rgb receives 3 values.
Status filterReferenceAt(const Image& src, Layout from, const dvec3& m, const FilterOptions& opt, double* rgb);

}  // namespace ibl
