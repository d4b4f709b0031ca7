// Image and probe comparison: error metrics of a test image A against a
// reference image B (`ibl compare A B`).
//
// Common principles
//   * B is the reference. Pixel values are linear (CONVENTIONS.md); only RGB
//     is compared, alpha only selects pixels (coverage). Sums are double,
//     per row, combined in row order: results do not depend on the thread
//     count.
//   * Coverage: a per-pixel flag (nonzero = compared). Every metric is
//     restricted to covered pixels; SSIM and FLIP maps are computed on the
//     whole image (their windows see uncovered neighbours) and only their
//     average is taken over covered pixels. coverageFromAlpha: alpha > 0.5.
//   * Inputs are validated at the boundary: both images the same size and
//     channel count, every RGB value finite; errors are one line naming the
//     files (CompareOptions::nameA / nameB).
//   * A metric that is not computed (switched off, or meaningless for
//     probes) is NaN; an identical pair gives PSNR = +inf.
//
// Metrics (N = covered pixels, c over the 3 channels, d = a - b):
//   rmse          sqrt(sum d^2 / 3N)
//   relmse        sum d^2 / (b^2 + eps) / 3N, eps = relmseEpsilon (1e-2).
//                 Rousselle, Knaus, Zwicker 2011, "Adaptive sampling and
//                 reconstruction using greedy error minimization" (their eps
//                 is 1e-3 on [0, 1] renders; 1e-2 keeps dark HDR pixels of
//                 probes from dominating).
//   psnr          10 log10(peak^2 / MSE) on the HDR values, peak = max over
//                 covered pixels and channels of B (reported as psnrPeak);
//                 +inf when MSE = 0 (even for a black B), else NaN when
//                 the peak is <= 0.
//   psnr_ldr      the same on display-encoded values: sRGB OETF (IEC
//                 61966-2-1) of clamp(x, 0, 1), peak 1.
//   ssim          Wang, Bovik, Sheikh, Simoncelli 2004, "Image quality
//                 assessment: from error visibility to structural
//                 similarity", eq. 13 with their constants: 11 x 11 Gaussian
//                 window, sigma 1.5, K1 = 0.01, K2 = 0.03, L = 1, on the
//                 Rec.709 luminance Y' = 0.2126 R' + 0.7152 G' + 0.0722 B'
//                 of the sRGB-encoded images:
//                   SSIM = (2 mx my + C1)(2 sxy + C2) /
//                          ((mx^2 + my^2 + C1)(sx^2 + sy^2 + C2)),
//                   C1 = (K1 L)^2, C2 = (K2 L)^2, m, s weighted moments.
//                 Borders: the window is cut at the image edge and its
//                 weights renormalised to sum 1 (a map for every pixel, also
//                 for images smaller than 11 x 11; Wang's code keeps only
//                 windows entirely inside, which differs in the 5-pixel rim).
//   flip          LDR-FLIP mean, Andersson, Nilsson, Akenine-Moller,
//                 Oskarsson, Astrom, Fairchild, HPG 2020 "FLIP: A Difference
//                 Evaluator for Alternating Images", on clamp(x, 0, 1) (the
//                 image as displayed without tone mapping). flip.cpp holds
//                 the pipeline with its constants.
//   hdrflip       HDR-FLIP mean, Andersson, Nilsson, Shirley, Akenine-Moller,
//                 EG 2021 "Visualizing Errors in Rendered High Dynamic Range
//                 Images": per pixel the maximum of LDR-FLIP over exposures
//                 c_k from start = log2(x85 / Ymax) to stop = log2(x85 /
//                 Ymedian) of B's luminance (x85: the ACES curve of
//                 tonemap.h reaches 0.85), max(2, ceil(stop - start))
//                 exposures, each image 2^c_k x, ACES-tone-mapped, clamped.
//   mean_abs      sum |d| / 3N;  max_abs  max |d|
//   rel_mean_abs  sum |d| / sum |b| (relative L1; 0.01 for A = 1.01 B)
//   over_threshold share of covered pixels with max_c |d| > threshold
//                 (default 0.01).
//
// Probes (compareProbes): A and B are functions on the sphere. A is
// converted to B's layout and size by convert.h (B is not resampled; with
// the same layout and size nothing is converted), and every texel is
// weighted by its exact solid angle (layout.h): N becomes the total solid
// angle and every sum above a solid-angle-weighted sum; over_threshold is
// a share of the sphere; max_abs is over texels holding data. SSIM and
// FLIP model a viewer looking at a flat image and are not computed (NaN).
#pragma once
#include <cstdint>
#include <numbers>
#include <string>
#include <vector>

#include "ibl/convert.h"
#include "ibl/error.h"
#include "ibl/exec.h"
#include "ibl/image.h"
#include "ibl/tonemap.h"
#include "ibl/layout.h"

namespace ibl {

// Pixels per degree of a display `widthM` metres wide showing `resolutionX`
// pixels, seen from `distanceM` metres (FLIP, HPG 2020, and its default
// viewing setup: 0.7 m from a 0.7 m wide 3840-pixel monitor).
constexpr double flipPixelsPerDegree(double distanceM, double resolutionX, double widthM) {
    return distanceM * (resolutionX / widthM) * (std::numbers::pi / 180.0);
}
inline constexpr double kFlipDefaultPpd = flipPixelsPerDegree(0.7, 3840.0, 0.7);  // 67.02

// One flag per pixel, row-major; nonzero = compared. Empty = every pixel.
using Coverage = std::vector<std::uint8_t>;

struct CompareOptions {
    double relmseEpsilon = 1e-2;
    double threshold = 0.01;       // over_threshold: max_c |a - b| > threshold
    double ppd = kFlipDefaultPpd;  // FLIP viewing condition, pixels per degree
    bool ssim = true;              // compute SSIM (compareImages only)
    bool flip = true;              // compute LDR-FLIP
    bool hdrflip = true;           // compute HDR-FLIP
    Coverage coverage;             // empty: every pixel (probes: of B's layout)
    std::string nameA = "A", nameB = "B";  // file names for messages
    ConvertOptions convert;        // compareProbes: the conversion of A
    ExecOptions exec;
};

struct CompareMetrics {
    std::uint64_t pixels = 0;  // covered pixels (probes: texels with data)
    double weight = 0.0;       // N of the formulas: pixels, or steradians for probes
    double rmse = 0, relmse = 0, psnr = 0, psnrPeak = 0, psnrLdr = 0;
    double ssim = 0, flip = 0, hdrflip = 0;
    double meanAbs = 0, maxAbs = 0, relMeanAbs = 0, overThreshold = 0;
    // HDR-FLIP's exposure range (stops) and count.
    double hdrflipStart = 0, hdrflipStop = 0;
    int hdrflipExposures = 0;
};

// Per-pixel maps for heatmaps (width * height, row-major); filled when
// CompareMaps is passed. absDiff = max_c |a - b|; flip / hdrflip in [0, 1]
// (empty when not computed).
struct CompareMaps {
    int width = 0, height = 0;
    std::vector<float> absDiff, flip, hdrflip;
};

// Same size and channel count, finite RGB in both.
Result<CompareMetrics> compareImages(const Image& a, const Image& b, const CompareOptions& opt = {},
                                     CompareMaps* maps = nullptr);
// Probes in any two layouts (see above). Channel counts may differ (alpha
// of disc and cross layouts is implied by the solid angles).
Result<CompareMetrics> compareProbes(const Image& a, Layout layoutA, const Image& b, Layout layoutB,
                                     const CompareOptions& opt = {}, CompareMaps* maps = nullptr);

// ---- coverage ----
// alpha > 0.5 for RGBA images; empty (every pixel) for RGB.
Coverage coverageFromAlpha(const Image& img);
// Pixels covered in both (an empty coverage covers everything).
Coverage intersectCoverage(const Coverage& a, const Coverage& b);
// A mask image: its alpha when it has one, else its first channel, > 0.5.
// Must be width x height; the error names `name`.
Result<Coverage> coverageFromMask(const Image& mask, int width, int height, const std::string& name);

// ---- building blocks (per-pixel maps of the whole image) ----
// (srgbEncode / srgbDecode: tonemap.h)
// SSIM map of the luminance of the sRGB-encoded images (see above).
std::vector<float> ssimMap(const Image& a, const Image& b, const ExecOptions& exec = {});
// LDR-FLIP map of test against reference, both linear RGB clamped to [0, 1].
std::vector<float> flipMap(const Image& test, const Image& reference, double ppd, const ExecOptions& exec = {});
struct HdrFlipExposures {
    double start = 0, stop = 0;  // stops
    int count = 2;
};
// The exposure range of HDR-FLIP from the reference's luminance over the
// covered pixels (a black reference gives 0 .. 0; a median of 0 uses the
// smallest nonzero luminance instead).
HdrFlipExposures hdrFlipExposures(const Image& reference, const Coverage& coverage = {});
std::vector<float> hdrFlipMap(const Image& test, const Image& reference, double ppd, const HdrFlipExposures& e,
                              const ExecOptions& exec = {});

// ---- heatmaps ----
// FLIP's colour map: matplotlib's magma (van der Walt, Smith, CC0),
// sampled at 17 knots and interpolated; t in [0, 1] -> sRGB-encoded RGB.
void magmaColor(double t, float rgb[3]);
// A colour-mapped image of `values` (width x height) over [0, maxValue],
// with a legend bar below it (ticks at 0, 1/4 .. 1 of maxValue) and room
// for the tick labels and `title` below the bar, which are returned in
// `labels` (when given) for drawLabels. Returned linear (sRGB decoded),
// ready for writeImage's display encoding. Uncovered pixels (coverage 0)
// are drawn grey.
Image heatmapImage(const std::vector<float>& values, int width, int height, double maxValue,
                   const std::string& title, const Coverage& coverage = {}, std::vector<TextLabel>* labels = nullptr);

}  // namespace ibl
