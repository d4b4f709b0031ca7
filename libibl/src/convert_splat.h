// Strong downsampling by splatting (convert.cpp): the source is read once,
// each source texel adding its radiance times its solid angle to the output
// texels its footprint overlaps, instead of every output texel gathering a
// grid of sub-samples (whose count grows with the output texel's area in
// source texels).
//
// Which outputs: latlong (rotated), octahedral, sphere, angular and
// paraboloid layouts. Cube outputs take the exact area average
// (convert_area.h) from every source it supports; they reach the splat only
// from latlong sources under 16 x 8 (a 1-texel cube from a 14 x 7 latlong).
// The cube figures below (a 4096 x 2048 checker to vstrip 256) measure the
// footprint model itself.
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
// (the source's own piecewise-constant function), splatted texels are within
// 0.53% of the contrast at a quarter of the source's resolution (vstrip 256,
// rms 0.12%; with the product of the two shares at a corner: 1.7%, rms
// 0.21%; an isotropic box of the texel's solid angle: 4.6%, rms 0.54%). Below 16x the source is read at level 0; beyond, at the
// pyramid level whose texels are 1/16 to 1/32 of the output texel (pyramid
// levels are exact nested solid-angle means, so the error there is that of
// the level's texels straddling T's edges). A disc layout's level follows
// its smallest texel off the rim (an angular map's outer ring is ~20x
// smaller in solid angle than its centre). A sun keeps its energy whatever
// its size: it is never split among taps.
//
// What it cannot do is flagged for the caller's gather path: an output
// texel a footprint wider than 2 texels lands in (and the texels that
// footprint reaches, up to 16 away: they miss its share), one whose weights sum to less
// than 3/4 of its solid angle (rim slivers of disc layouts, seams), one a
// footprint straddles out of across a cube face's edge or a latlong's pole
// (the part past the edge would be misplaced: -0.46% of a sun's energy at a
// cube edge at ratio 4.6), with the texel across the face's edge the part
// falls in (its own footprints may all stay inside it: a checker's edge
// along the face's edge lost 12% of the contrast there), one a sun block's
// footprint lands in (a sun filling about one output texel moves its energy
// by the footprint model's error, -0.18% at ratio 4.6: gathered, the gather
// refines hot texels), and by the caller every rim texel of a disc layout.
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
// output texel. Every output keeps a sun's energy within 0.01% from 4 (a
// 4096 latlong to a 256^2 cube, a 1024 latlong, a 512 sphere, angular,
// paraboloid or octahedral map: Convert.EnergyKeptWithRealSizeSun).
inline constexpr double kSplatMinRatio = 4.0;
// Source pyramid level: the deepest whose texels stay at most
// 1 / kSplatLevelRatio of the output texel (linear). At 16 a checker of
// one-texel cells at that level stays within 1% of its contrast (4: 7%).
inline constexpr double kSplatLevelRatio = 16.0;
// Sources whose texels the footprint model describes: latlong and cube
// layouts (near-isotropic texels, straight edges). Octahedral and disc
// sources fold or stretch their texels: gathered instead. Every output
// layout is served (the footprint follows the output's own metric).
inline bool splatSourceSupported(Layout from) { return from == Layout::latlong || isCubeLayout(from); }

// Every output texel's solid angle (LayoutMap::texelSolidAngle, 0 where
// empty), a cube layout's faces from one face's table.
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
// of its pyramid levels) into a W x H grid of layout `to`. worldFromFile
// takes the source's directions to the output's.
// sun (a latlong source's sun-block mask at level 0, or null): output
// texels a footprint from a sun block lands in are flagged, unless the pair
// is latlong to latlong unrotated (nested grids: exact). levelScale: the
// level's texel size in level-0 texels (2^level).
SplatSums splatTexels(const Image& level, Layout from, Layout to, int W, int H, const dmat3& worldFromFile,
                      const HotMask* sun, int levelScale, const ExecOptions& exec);

}  // namespace ibl::detail
