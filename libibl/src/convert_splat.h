// Strong downsampling by splatting (convert.cpp): the source is read once,
// each source texel adding its radiance times its solid angle to the output
// texels its footprint overlaps, instead of every output texel gathering a
// grid of sub-samples (whose count grows with the output texel's area in
// source texels).
//
// Which outputs: latlong (rotated), octahedral, sphere, angular and
// paraboloid layouts. Cube outputs take the exact area average
// (convert_area.h), or the gather where it does not serve (latlong sources
// under 16 x 8).
//
// The estimate. An output texel T averages L over its solid angle:
//     L_T = integral_T L dOmega / Omega_T.
// With the source piecewise constant over its texels s (value L_s, solid
// angle Omega_s), integral_T L dOmega = sum_s L_s |s n T|. The overlap
// |s n T| is Omega_s times the share of s's footprint in T's image
// coordinates that falls in T. The footprint is the parallelogram spanned
// by the steps E1, E2 from s's image position to those of its neighbours
// in the next column and the next row (central differences, or the shorter
// side where one crosses a seam of the output): the image of s's own edges,
// straight to second order, whatever the output's anisotropy or shear (a
// latlong's rows, an octahedral fold, a sphere map's radial squeeze). An
// edge of T at offset t along x takes the share trapezoidCdf(t, |E1.x| / 2,
// |E2.x| / 2) (the parallelogram's projection on x is a trapezoid), and the
// same along y; past a corner, the part is the parallelogram clipped by
// that quadrant (its exact area), and the parts beside it are the edge
// shares less it. A footprint up to 2 texels from its centre per axis is
// shared among the texels it reaches by its clipped areas. The sum is normalised by
// the same weights (sum_s w_s), so a constant stays exact and energy is
// kept. Latlong to latlong (no rotation) does not splat: it is exact and
// separable (boxLatlong below).
// Against the dense integral of a 4096 x 2048 checker of 16-texel cells
// (the source's own piecewise-constant function), an octahedral 512 (5.7x)
// is within 3.6% of the contrast (rms 0.21%), 256 (11x) 1.6% (rms 0.18%);
// an octahedral 32 and a paraboloid 64 within 1%, rim texels included
// (docs/performance.md, conversion). Below 16x the source is read at level
// 0; beyond, at the pyramid level whose texels are 1/16 to 1/32 of the
// output texel (pyramid levels are exact nested solid-angle means, so the
// error there is that of the level's texels straddling T's edges). A disc
// layout's level follows its smallest texel off the rim (an angular map's
// outer ring is ~20x smaller in solid angle than its centre). A sun keeps
// its energy whatever its size: it is never split among taps.
//
// What it cannot do is flagged for the caller's gather path: an output
// texel a footprint wider than 2 texels lands in (and the texels that
// footprint reaches, up to 16 away: they miss its share), one whose
// weights sum to less than 3/4 of its solid angle (rim slivers of disc
// layouts, seams), one a footprint straddles out of across a latlong's
// pole, the image's edge, the line between a paraboloid's two discs or a
// disc's rim (the part past it would be misplaced: it is kept in the
// texel), one a sun block's footprint lands in (a sun filling about one
// output texel would move its energy by the footprint model's error:
// gathered, the gather refines hot texels), and by the caller every rim
// texel of a disc layout.
#pragma once
#include <cstdint>
#include <vector>

#include "ibl/exec.h"
#include "ibl/image.h"
#include "ibl/layout.h"
#include "ibl/orient.h"
#include "sampler.h"

namespace ibl::detail {

struct SplatSums {
    int width = 0, height = 0;
    // Per output texel: sum of w L (r, g, b), sum of w (sr), and the count of
    // footprints too wide for the estimate (> 0: the texel must be gathered).
    std::vector<double> sums;
    std::vector<double> solidAngles;  // per output texel (outputSolidAngles)
    static constexpr int kStride = 5;
    const double* at(int i, int j) const { return sums.data() + (std::size_t(j) * width + i) * kStride; }
};

// The output grid's linear resolution over the source's at which splatting
// is used: the output has at most 1 / ratio of the source's texels per axis.
// Below 16 the source is splatted at level 0 with fewer than 16 texels per
// output texel. Every splatted output keeps a sun's energy within 0.01% from
// 4 (a 4096 latlong to a 512 sphere, angular, paraboloid or octahedral map:
// Convert.EnergyKeptWithRealSizeSun).
inline constexpr double kSplatMinRatio = 4.0;
// Source pyramid level: the deepest whose texels stay at most
// 1 / kSplatLevelRatio of the output texel (linear). At 16 a checker of
// one-texel cells at that level stays within 1% of its contrast (4: 7%).
inline constexpr double kSplatLevelRatio = 16.0;
// Sources whose texels the footprint model describes: latlong and cube
// layouts (near-isotropic texels, straight edges). Octahedral and disc
// sources fold or stretch their texels: gathered instead. Every output
// layout but the cube layouts is served (the footprint follows the output's
// own metric); those take the area average (convert_area.h) or the gather.
inline bool splatSupported(Layout from, Layout to) {
    return (from == Layout::latlong || isCubeLayout(from)) && !isCubeLayout(to);
}

// Every output texel's solid angle (LayoutMap::texelSolidAngle, 0 where
// empty).
std::vector<double> outputSolidAngles(Layout to, int W, int H);

// Latlong to latlong, unrotated, downsampling (W <= SW, H <= SH): the exact
// area average of the piecewise-constant source over every output texel.
// A latlong texel is a product of an azimuth interval and a band of
// colatitude, so the overlap of a source texel s with an output texel T is
//     |s n T| = |u_s n u_T| * (cos a - cos b),  [a, b] = theta_s n theta_T,
// and L_T = sum_s L_s |s n T| / sum_s |s n T| runs separably: each output
// row sums its source rows weighted by their band overlaps (cos a - cos b
// as 2 sin((a+b)/2) sin((b-a)/2), without cancellation), then each output
// texel sums its source columns weighted by their azimuth overlaps. One
// read of the source; every texel exact (nested grids: the same average as
// the pyramid's). Accumulated in double; rows in parallel, each output texel
// summed in a fixed order (the same bits for any thread count).
void boxLatlong(const Image& src, Image& dst, const ExecOptions& exec);

// Splats every texel with data of `level` (a source of layout `from`, or one
// of its pyramid levels) into a W x H grid of layout `to`
// (splatSupported(from, to)). worldFromFile takes the source's directions
// to the output's.
// sun (a latlong source's sun-block mask at level 0, or null): output
// texels a footprint from a sun block lands in are flagged, unless the pair
// is latlong to latlong unrotated (nested grids: exact). levelScale: the
// level's texel size in level-0 texels (2^level).
SplatSums splatTexels(const Image& level, Layout from, Layout to, int W, int H, const dmat3& worldFromFile,
                      const HotMask* sun, int levelScale, const ExecOptions& exec);

}  // namespace ibl::detail
