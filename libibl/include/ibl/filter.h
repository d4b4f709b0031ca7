// Prefiltered probes: Phong, spherical-Gaussian and GGX lobes, and Lambertian
// irradiance (CONVENTIONS.md, "Integrals" and "Filtering and resampling").
// The measured accuracy and speed of each path, and the reasons for its
// constants: docs/filtering.md.
//
// Common principles
//   * Directions are file directions of the source (no reorientation).
//   * Output texel (i, j) holds the filtered function averaged over it
//     (CONVENTIONS): with h the mean output texel size sqrt(4 pi / valid
//     texels) and w = filterKernelWidthRad, the value at its centre
//     direction m when w >= 2 h (it differs from the average by ~
//     (h / w)^2 / 24 of the curvature term), the average over S x S
//     sub-texels of spacing <= w / 2 (S <= 4, Jacobian-weighted) when
//     h <= w < 2 h, both methods. fast only: w < h is plain conversion
//     (convert.h), the texel's area average, the zero-width limit, with
//     every texel wider than half a source texel averaged on 4 sub-samples
//     per source texel (ConvertOptions singleTap, smoothSingleTap,
//     oversample); a chain's level 0, p = 0, is plain conversion with
//     convert's defaults: see below.
//   * fast: the quadrature over the coarsest source-pyramid level whose
//     largest texel is <= levelFraction (1/7) of the kernel width out to 2
//     widths, then over rings of doubling radius theta on levels of texels
//     <= theta / 8, over the texels whose weight is >= supportCutoff (1e-6)
//     of the peak (see libibl/src/filter_quadrature.h for the error argument). A coarse texel
//     is evaluated at its luminance centroid (exact for a light that is one
//     texel, a sun), and the rings partition the sphere exactly (each
//     boundary tested at the coarser level's nodes).
//     Level-0 texels >= 50x the mean luminance (at most 8192, not for disc
//     layouts) are also kept as entries of their own on the coarse levels
//     of this path, so a light inside a coarse texel, or straddling the
//     horizon of a wide lobe (the kink of max(0, m.w)), is summed texel by
//     texel (test_filter_ggx.cpp).
//   * fast ggx (the split path), when 2 widths R0 = 2 s (s = kernel width)
//     is <= 0.7 rad (phong and gauss too on outputs of more than 6 x 64^2
//     quadratures from probes whose texels are <= s/2, with grids of R/10
//     and levels of R/8: filter.cpp splitPaysForPhongGauss): W is split at
//     the angles R_0 < R_1 = 2 R_0 < ... (R_k <= 0.7 rad) into parts that
//     sum to W exactly. With T_R(c) = W(c) for c <= cos R and W's tangent in
//     c above (C1, smooth on the scale R):
//       core   W - T_{R0}, zero beyond R0: at every output texel, over the
//              level of texels <= s/3;
//       band k T_{R(k-1)} - T_{Rk}, zero beyond R_k, and the tail T_{Rlast}
//              (out to the support): each over the level of texels <= R/4
//              (then the rings), on a cube of texels R/6 (R its inner
//              split) read by Catmull-Rom (seamless) at each texel when R/6 >=
//              2 output texels, else summed at each output texel like the
//              core (a grid finer than the output would cost more).
//     With texel averages (w < 2 h), the core and the bands with R < 4 h
//     are averaged over the S x S sub-texels; wider bands vary too little
//     across a texel (~ (h / R)^2 / 24 of their curvature) and are taken at
//     the centre.
//     S = (core + bands + tail numerators) / (the same denominators), so a
//     constant stays exact. GGX support: the angle 2 theta_h beyond which
//     the lobe holds < 1e-4 of its mass (tan theta_h = alpha sqrt(1e4 - 1)),
//     at most the hemisphere (supportCutoff is for phong and gauss; the
//     GGX tail beyond a 1e-6 peak cutoff holds 1e-3 of the lobe).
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
//   * Source texels with NaN/Inf values or no data are skipped; a source
//     with no finite value is an error (the CLI refuses any NaN/Inf first:
//     --bad-pixels).
//   * Threads and progress through FilterOptions::exec (rows of the output).
//   * Errors: a Result with a one-line message (bad parameters, sizes).
#pragma once
#include <array>
#include <functional>
#include <iterator>
#include <limits>
#include <memory>
#include <optional>
#include <utility>
#include <string>
#include <string_view>
#include <vector>

#include "ibl/enum_names.h"
#include "ibl/error.h"
#include "ibl/exec.h"
#include "ibl/image.h"
#include "ibl/layout.h"

namespace ibl {

enum class FilterKernel { phong, gauss, ggx, irradiance, chrome };
enum class FilterMethod { fast, reference };
inline constexpr auto kFilterMethodNames =
    std::to_array<EnumName<FilterMethod>>({{FilterMethod::fast, "fast"}, {FilterMethod::reference, "reference"}});

// From kFilterKernels below: the row's name, and the kernel of a name.
std::optional<FilterKernel> parseFilterKernel(std::string_view name);
const char* filterKernelName(FilterKernel k);
std::optional<FilterMethod> parseFilterMethod(std::string_view name);
const char* filterMethodName(FilterMethod m);

// The soft horizon gradient of chrome maps (the chrome kernel and `ibl synth
// chrome`): with s = smoothstep(-1, 1, w.y / sin(widthDeg)) (0 below the
// band, 1 above, 3t^2 - 2t^3 in between),
//     G(w) = ground + (sky - ground) s.
// sky = ground = 0 (the default) is no gradient.
struct ChromeHorizon {
    std::array<double, 3> sky{0, 0, 0}, ground{0, 0, 0};
    double widthDeg = 15.0;  // half-width of the band around the horizon, (0, 90]
};
std::array<double, 3> chromeHorizonRadiance(const ChromeHorizon& h, const dvec3& w);

// The chrome kernel ("chrome mapping": an environment of very blurred light
// blotches, unrelated to the scene, that makes a surface read as chrome):
//   1. lights: the texels whose luminance (Rec.709 Y) is >= lightThreshold
//      times the probe's mean luminance (exact solid angles); every other
//      texel is set to 0;
//   2. blotches: the lights blurred by the gauss (vMF) kernel of sharpness
//      FilterOptions::sharpness (set it for chrome: the CLI's default is
//      kChromeSharpness = 8, a lobe of standard deviation 1/sqrt(8) = 20
//      degrees). The kernel is normalised, so the blotches hold the lights'
//      energy (to the fast path's error). Over the whole sphere (no
//      supportCutoff): a blotch map is mostly the tails of a few lobes;
//   3. plus the horizon gradient G(w) at each texel centre.
// --report measures step 2 against the reference quadrature of the same
// blur (step 3 is analytic).
inline constexpr double kChromeSharpness = 8.0;
struct ChromeOptions {
    double lightThreshold = 8.0;  // > 0, times the mean luminance
    ChromeHorizon horizon;
};

struct FilterOptions {
    FilterKernel kernel = FilterKernel::phong;
    double exponent = 64.0;    // phong e > 0
    double sharpness = 100.0;  // gauss k > 0
    double roughness = 0.3;    // ggx perceptual roughness p in (0, 1] (alpha = p^2)
    FilterMethod method = FilterMethod::fast;
    // fast: largest source-pyramid texel (its angular size, sqrt of its solid
    // angle) as a fraction of the kernel's angular width.
    double levelFraction = 1.0 / 7.0;
    // fast, phong and gauss: relative weight below which a source texel is
    // outside the kernel's support (ggx: by its mass, see above).
    double supportCutoff = 1e-6;
    ChromeOptions chrome;  // kernel chrome (its blur sharpness is `sharpness`)
    ExecOptions exec;
};

// ---- the kernels: one row each
//
// The form of a kernel's weight in c = m.w ("Weights" above). It sets the
// quadrature's evaluation, the angular width (filterKernelWidthRad) and the
// support (filter_quadrature.h supportCos).
enum class KernelWeight {
    power,        // max(0, c)^e                     width 1/sqrt(e)
    exponential,  // exp(k (c - 1))                  width 1/sqrt(k)
    ggx,          // D(h) / 4 max(0, c)              width 2 alpha sqrt(sqrt(2) - 1)
    cosine,       // max(0, c)                       width 1
};
// A kernel's parameter at mip level k > 0 of roughness p_k (mipLevelOptions):
// none (no chain), the roughness itself, or the value of the same angular
// width as GGX at p_k (1 / w^2 for a power or exponential weight).
enum class KernelMip { none, roughness, matchedWidth };

struct FilterKernelRow {
    FilterKernel kernel;
    const char* name;                  // --kernel, ibl:filterKernel
    KernelWeight weight;
    double FilterOptions::*parameter;  // its field, or null (no parameter)
    const char* parameterText;         // the field's name: the CLI option --exponent ...; "" none
    const char* parameterKey;          // filterParameterText's "e=64"
    double parameterMax;               // valid parameters: (0, max], finite
    KernelMip mip;
};
inline constexpr double kUnboundedParameter = std::numeric_limits<double>::infinity();
inline constexpr FilterKernelRow kFilterKernels[] = {
    {FilterKernel::phong, "phong", KernelWeight::power, &FilterOptions::exponent, "exponent", "e", kUnboundedParameter,
     KernelMip::matchedWidth},
    {FilterKernel::gauss, "gauss", KernelWeight::exponential, &FilterOptions::sharpness, "sharpness", "k",
     kUnboundedParameter, KernelMip::matchedWidth},
    {FilterKernel::ggx, "ggx", KernelWeight::ggx, &FilterOptions::roughness, "roughness", "p", 1.0,
     KernelMip::roughness},
    {FilterKernel::irradiance, "irradiance", KernelWeight::cosine, nullptr, "", "", kUnboundedParameter,
     KernelMip::none},
    // the blur of the lights (ChromeOptions has the rest)
    {FilterKernel::chrome, "chrome", KernelWeight::exponential, &FilterOptions::sharpness, "sharpness", "k",
     kUnboundedParameter, KernelMip::none},
};
static_assert([] {
    for (std::size_t k = 0; k < std::size(kFilterKernels); ++k)
        if (static_cast<std::size_t>(kFilterKernels[k].kernel) != k) return false;
    return true;
}(), "kFilterKernels: one row per FilterKernel, in the enum's order");
constexpr const FilterKernelRow& filterKernelRow(FilterKernel k) { return kFilterKernels[static_cast<int>(k)]; }
// Whether v is a valid parameter of the kernel: finite, in (0, parameterMax].
bool filterParameterInRange(const FilterKernelRow& row, double v);
// "> 0" or "(0, 1]": the row's range for messages.
std::string filterParameterRangeText(const FilterKernelRow& row);
// The names of the rows that `keep` accepts (every row by default), as
// "a, b or c".
std::string filterKernelNameList(const std::function<bool(const FilterKernelRow&)>& keep = {});
// The kernels with a mip chain, the chain's own (roughness) first:
// "ggx, phong or gauss".
std::string mipChainKernelList();

// The kernel's angular width in radians (the scale the fast path compares
// texels against): phong 1/sqrt(e), gauss 1/sqrt(k) (the standard deviation
// of the lobe's small-angle Gaussian), ggx 2 alpha sqrt(sqrt(2) - 1) (the
// half width at half maximum of D in the reflected direction, ~1.29 alpha),
// irradiance 1, chrome as gauss.
double filterKernelWidthRad(const FilterOptions& opt);
// The smallest Phong exponent the CLI's fast method takes for a single map.
// Below it a lobe is steep at the horizon (max(0, c)^e, infinite slope at
// c = 0 for e < 1), which the rings resolve with the hemisphere as the
// support and a band of texel averages along the horizon (filter_quadrature.h
// supportCos and horizonTexelAverage, filter_fast.h horizonBandTexel),
// measured on the probes at a mip chain's last level, e = 0.60 (p = 1),
// which the chain passes on (docs/filtering.md).
inline constexpr double kPhongFastMinExponent = 1.0;
// "e=64", "k=100", "p=0.3", "" (irradiance) or "k=8 threshold=8" (chrome;
// with a gradient also "sky=r,g,b ground=r,g,b width=15"): the kernel's
// parameter for metadata.
std::string filterParameterText(const FilterOptions& opt);

// What the fast path did and how far it is from the reference.
struct FilterReport {
    FilterKernel kernel = FilterKernel::phong;
    FilterMethod method = FilterMethod::fast;
    std::string path;          // "quadrature" or "convert" (kernel narrower than an output texel)
    int level = 0;             // source pyramid level used by the quadrature
    // Over the measured texels: |result - reference| / max(|reference|, floor)
    // (RGB norms; floor = 1e-4 of the rms |reference| over them, so texels
    // where the reference is ~0 do not count an absolute error of almost
    // nothing as 100%), its rms and max, where the max is (texel i, j), and
    // the largest channel error relative to the texel's luminance (floored at
    // 1e-4 of the mean luminance): a dark blue ground off by 25% in blue
    // shows there.
    double rmsRelError = 0.0;
    double maxRelError = 0.0;
    std::pair<int, int> maxAt{0, 0};
    double maxChannelRelError = 0.0;
    int directions = 0;        // output texels measured
    // Which texels: "every texel" (maps up to 6 x 64^2 texels) or "random,
    // stratified and hardest texels" (larger maps: `directions` random ones,
    // a grid of ~2048, the 128 brightest and the 128 of largest relative
    // step to a neighbour in the result).
    std::string sampling;
    double seconds = 0.0;      // time of the filtering (not of the measurement)
    double referenceSeconds = 0.0;  // time of the reference at the measured texels
    int rings = 1;             // fast quadrature: rings of growing texel size (filter_quadrature.h)
    // What the result was measured against: "quadrature at texel centres"
    // (kernel >= 2 output texels wide), "texel average of the quadrature,
    // SxS" (narrower: S x S sub-texels of spacing <= width / 2), and for a
    // conversion (path convert, mip level 0) the area average of the
    // piecewise-constant source (each source texel constant over its solid
    // angle): "exact area average of the source texels" (cube outputs from
    // latlong or cube sources: the overlaps in closed form) or "area
    // average, NxN midpoint grid" (other layouts: N = 16 to 128 sub-samples
    // per axis, each taking the source texel that holds its direction).
    std::string reference;
    // Mip chains only (mipLevel >= 0): the level, its perceptual roughness
    // and the kernel parameter it gave (filterParameterText, "" at level 0).
    int mipLevel = -1;
    double roughness = 0.0;
    std::string parameter;
    // {"kernel": ..., "rms_rel_error": x, "max_rel_error": y, "directions": k, "seconds": t, "method": ...,
    //  ..., and for a mip level "mip_level": k, "roughness": p, "parameter": "..."}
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
// quadrature at the report's texels (FilterReport::sampling): its texel
// average as above (FilterReport::reference says which), and for path
// convert the area average of the source texels (exact for cube outputs from
// latlong or cube sources, area_reference.h; else a 16 x 16 to 128 x 128
// midpoint grid of the nearest source texel).
Result<FilterResult> filterProbeMeasured(const Image& src, Layout from, Layout to, long long n,
                                         const FilterOptions& opt, bool report, int directions = 32);

// ---- mip chains (CONVENTIONS.md, "Mip levels of a prefiltered specular cube")
//
// Level k of M has size parameter n >> k (cube layouts: face size) and
// perceptual roughness p_k = mipRoughness(k, M, mapping), t = k / (M - 1):
//   linear    p = t, as glTF (KHR_materials / the sample viewer's
//             roughness * (mips - 1) lookup).
//   filament  p = 1 - sqrt(1 - t): the level-to-roughness map of Filament's
//             cmgen (tools/cmgen/src/cmgen.cpp, iblRoughnessPrefilter:
//             lod = level / (numLevels - 1), perceptualRoughness =
//             lodToPerceptualRoughness(lod) = (sqrt(a^2 + 4 b lod) - a) / (2 b)
//             with a = 2, b = -1), the inverse of the renderer's
//             perceptualRoughnessToLod: lod / (M - 1) = p (2 - p). (Older
//             cmgen versions used p = t, i.e. linear.)
//   unity     p = (1.7 - sqrt(1.7^2 - 2.8 t)) / 1.4: the inverse of Unity's
//             perceptualRoughnessToMipmapLevel (UnityImageBasedLighting.cginc:
//             mip = p (1.7 - 0.7 p) UNITY_SPECCUBE_LOD_STEPS, 6 steps: 7
//             levels), so t = p (1.7 - 0.7 p).
// Level 0 has p = 0 and is plain conversion with convert.h's defaults
// (what `ibl convert` writes: into a cube layout the exact area average of
// the source texels), with either method; its --report measures against
// the area average of the source texels as above (docs/filtering.md).
// The kernel parameter of level k > 0 (mipLevelOptions):
//   ggx    roughness p_k;
//   phong  exponent e = 1 / w^2 and gauss sharpness k = 1 / w^2, with w =
//          filterKernelWidthRad of GGX at p_k: the lobe of the same angular
//          width as the GGX lobe of the level (p = 1: e = k = 0.60);
//   irradiance (and chrome) have no chain: an error.
enum class MipMapping { linear, filament, unity };
inline constexpr auto kMipMappingNames = std::to_array<EnumName<MipMapping>>(
    {{MipMapping::linear, "linear"}, {MipMapping::filament, "filament"}, {MipMapping::unity, "unity"}});
std::optional<MipMapping> parseMipMapping(std::string_view name);
const char* mipMappingName(MipMapping m);
double mipRoughness(int level, int levels, MipMapping mapping);
// The largest number of levels of layout `to` at size parameter n:
// 1 + floor(log2 n), less any trailing level whose size the layout refuses
// (latlong stops at 2 x 1). 0 when n itself is refused.
int maxMipLevels(Layout to, long long n);
// The options of a level of perceptual roughness p > 0 (see above).
FilterOptions mipLevelOptions(const FilterOptions& opt, double roughness);

// Lights of the chrome kernel (step 1 above): src with every texel under the
// threshold set to 0. energyFraction receives their share of the probe's
// luminance integral (may be null).
Result<Image> chromeLights(const Image& src, Layout from, double threshold, double* energyFraction = nullptr);

// The chain, levels from 0 (largest). n = 0: defaultSizeParameter.
// opt.exec: level 0 is computed beside the other levels (threads == 1: in
// order), the same texels either way; progress is one fraction for the
// chain (each level weighted by its texel count).
Result<std::vector<Image>> filterMipChain(const Image& src, Layout from, Layout to, long long n, int levels,
                                          MipMapping mapping, const FilterOptions& opt);
// ... and with report = true one FilterReport per level (mipLevel set):
// levels > 0 against the reference quadrature as filterProbeMeasured;
// level 0 (conversion) against a 16 x 16 (up to 128 x 128) Jacobian-weighted average of the
// bilinear source over each measured texel (the area average it stands for).
Result<std::vector<FilterResult>> filterMipChainMeasured(const Image& src, Layout from, Layout to, long long n,
                                                         int levels, MipMapping mapping, const FilterOptions& opt,
                                                         bool report, int directions = 32);

// The reference quadrature at one direction m (file directions), every source
// texel, double precision: for tests and the report. rgb receives 3 values.
// Chrome: the gauss blur (sharpness) of chromeLights plus the horizon
// gradient at m, as the chrome map's report measures it.
Status filterReferenceAt(const Image& src, Layout from, const dvec3& m, const FilterOptions& opt, double* rgb);

// The same quadrature prepared once for many directions (the CPU reference
// renderer evaluates it per pixel): create() validates and builds the texel
// table, at() is const and thread-safe, one pass over the table per call.
// texelFraction = 0: every source texel (filterReferenceAt). texelFraction
// = f > 0: the coarsest level of the source's area-averaged pyramid whose
// largest texel is at most f times the kernel's width
// (filterKernelWidthRad), its texels evaluated at their luminance centroids
// (filter_fast.h): each coarse texel holds its texels' exact integral, and
// the kernel's variation across it is what this leaves, for 4^level times
// fewer terms (its error against every texel for f = 1/16, 1/8, 1/4:
// docs/filtering.md).
class FilterReference {
public:
    static Result<FilterReference> create(const Image& src, Layout from, const FilterOptions& opt,
                                          double texelFraction = 0.0);
    void at(const dvec3& m, double* rgb) const;
    int level() const;  // the pyramid level used (0: every texel)
    struct Impl;

private:
    std::shared_ptr<const Impl> impl_;
};

}  // namespace ibl
