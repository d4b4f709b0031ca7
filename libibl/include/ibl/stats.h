// Pixel validation and repair, and probe statistics (`ibl info`).
#pragma once
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "ibl/enum_names.h"
#include "ibl/error.h"
#include "ibl/exec.h"
#include "ibl/image.h"
#include "ibl/layout.h"

namespace ibl {

// Common to every function here: only the RGB channels are examined (alpha
// is left alone); rows are processed in parallel (ExecOptions overloads;
// the others use all threads) with per-row double partial sums combined in
// row order, so results do not depend on the thread count.

// Counts: nan, inf (either sign), negative (finite x < 0; -0 is not
// negative), denormal (subnormal floats of either sign, also counted as
// negative when below 0). First NaN/Inf pixel in row-major order
// (i column, j row); mostNegative is the smallest finite value, or 0.
struct PixelScan {
    std::uint64_t nan = 0, inf = 0, negative = 0, denormal = 0;  // counted per value (RGB)
    int firstNonFiniteI = -1, firstNonFiniteJ = -1;              // first NaN/Inf pixel
    double mostNegative = 0.0;
    bool clean() const { return nan == 0 && inf == 0; }
};
PixelScan scanPixels(const Image& img);
PixelScan scanPixels(const Image& img, const ExecOptions& exec);

enum class BadPixelPolicy {
    error,  // refuse NaN/Inf (default); keep small negatives, report them
    black,  // NaN/Inf and negatives become 0
    abs,    // negatives become |x|, NaN becomes 0, Inf becomes the largest finite value of the image
    box3,   // every bad value (NaN/Inf/negative) becomes the mean of the good values of its 3x3 neighbourhood
};
inline constexpr auto kBadPixelPolicyNames = std::to_array<EnumName<BadPixelPolicy>>({
    {BadPixelPolicy::error, "error"},
    {BadPixelPolicy::black, "black"},
    {BadPixelPolicy::abs, "abs"},
    {BadPixelPolicy::box3, "box3"},
});
std::optional<BadPixelPolicy> parseBadPixelPolicy(std::string_view name);
// Applies the policy; scan must be scanPixels(img). For `error`, fails with
// "N NaN and M Inf values, first at pixel (i, j)" when the image holds any;
// the caller prefixes the file name. box3 reads the neighbourhood from the
// unrepaired image, clamps at the image border (no wrap: the layout is not
// known) and writes 0 when none of the eight neighbours is good. Denormals
// are kept by every policy.
Status repairPixels(Image& img, BadPixelPolicy policy, const PixelScan& scan);
Status repairPixels(Image& img, BadPixelPolicy policy, const PixelScan& scan, const ExecOptions& exec);

// Statistics over "data texels": texels with texelSolidAngle > 0 whose RGB
// values are all finite (non-finite texels are counted in scan, skipped
// here). mean is solid-angle weighted (integral / solidAngleSum), the
// average radiance over the sphere, independent of the layout. The
// brightest region is every data texel with luminance >= half the peak;
// its direction is the normalised sum of texelSolidAngle * centre direction.
// An image whose size does not fit the layout gives NaN statistics.
struct ProbeInfo {
    std::array<double, 3> min{}, max{}, mean{};  // per channel over texels holding data
    std::array<double, 3> integral{};            // integral of L over the sphere (sr-weighted)
    double luminanceIntegral = 0.0;              // Rec.709 Y
    double solidAngleSum = 0.0;                  // should be 4 pi
    PixelScan scan;
    double dynamicRange = 0.0;                   // max / min positive luminance
    dvec3 brightestDirection{0, 0, 1};           // centroid of the brightest region
    double brightestSolidAngle = 0.0;            // sr, texels over half the peak luminance
    double brightestEnergyFraction = 0.0;        // their share of the luminance integral
};
ProbeInfo analyzeProbe(const Image& img, Layout layout);
ProbeInfo analyzeProbe(const Image& img, Layout layout, const ExecOptions& exec);

// Integral of L over the sphere per channel, exact texel solid angles, in
// double. NaN/Inf propagate (scan first); NaN if the size does not fit the layout.
std::array<double, 3> sphereIntegral(const Image& img, Layout layout);
std::array<double, 3> sphereIntegral(const Image& img, Layout layout, const ExecOptions& exec);

}  // namespace ibl
