// Pixel validation and repair, and probe statistics (`ibl info`).
#pragma once
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "ibl/error.h"
#include "ibl/image.h"
#include "ibl/layout.h"

namespace ibl {

struct PixelScan {
    std::uint64_t nan = 0, inf = 0, negative = 0, denormal = 0;  // counted per value (RGB)
    int firstNonFiniteI = -1, firstNonFiniteJ = -1;              // first NaN/Inf pixel
    double mostNegative = 0.0;
    bool clean() const { return nan == 0 && inf == 0; }
};
PixelScan scanPixels(const Image& img);

enum class BadPixelPolicy {
    error,  // refuse NaN/Inf (default); keep small negatives, report them
    black,  // NaN/Inf and negatives become 0
    abs,    // negatives become |x|, NaN becomes 0, Inf becomes the largest finite value of the image
    box3,   // every bad value (NaN/Inf/negative) becomes the mean of the good values of its 3x3 neighbourhood
};
std::optional<BadPixelPolicy> parseBadPixelPolicy(std::string_view name);
// Applies the policy. For `error`, fails with "N NaN and M Inf values, first at
// pixel (i, j)" when the image holds any; the caller prefixes the file name.
Status repairPixels(Image& img, BadPixelPolicy policy, const PixelScan& scan);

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

// Integral of L over the sphere per channel, exact texel solid angles, in double.
std::array<double, 3> sphereIntegral(const Image& img, Layout layout);

}  // namespace ibl
