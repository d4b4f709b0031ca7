// Conversion between layouts.
//
// An output texel is the average of L over its solid angle (CONVENTIONS.md,
// "Filtering and resampling"). Design:
//   * Source reconstruction: bilinear, seamless (latlong wraps in longitude
//     and crosses the poles, cube taps cross face edges, disc layouts weight
//     only texels inside the disc, octahedral folds across its edges).
//   * Each output texel is split into nu x nv sub-texels, chosen from its
//     footprint measured against the local source texel size so that the
//     sub-texel spacing is at most 1 / kOversample source texels along
//     each axis (capped at kMaxSubsamples per axis). Each sub-sample is
//     weighted by the output layout's exact Jacobian, and the texel value
//     is sum(L w_s) / sum(w_s): constants convert exactly, and by the
//     partition of unity of bilinear reconstruction sampled at sub-texel
//     spacing, energy is conserved and downsampling does not alias.
//   * A texel at most one source texel wide (upsampling) is one bilinear
//     tap at its centre; so is a texel up to smoothSingleTap (2) source
//     texels wide over smooth source (no "hot" 8 x 8 source block, i.e. none whose peak
//     exceeds 4x the surrounding mean; polar latlong blocks are compared
//     with a window ~1/cos(latitude) blocks wide). Texels over hot blocks
//     take the sub-sample path, and those whose largest tap exceeds 8x their
//     mean are redone at the true source texel size (bounded budget). Over
//     a "sun" block (peak over 24x the surrounding mean; latlong sources)
//     texels from half a source texel wide are averaged too, on sub-samples
//     twice as dense: near 1:1 one tap, or two per source texel, at a
//     spacing that is no fraction of a texel gains or loses up to 9% of a
//     one-texel sun's energy.
//   * Strong downsampling reads a source pyramid level (exact solid-angle
//     2 x 2 averages) whose texels are ~1/16 of the output texel.
//   * Into a cube layout from a latlong (from 16 x 8) or cube source (from
//     4^2 faces), whenever the output has at most as many texels per axis
//     as the source (any rotation): the exact area average of the source's
//     piecewise-constant texels (smaller sources: the gather above).
//     Each source texel's polygon (cube texels and latlong meridians are
//     great circles, straight in a face's gnomonic plane; a latlong's
//     parallels through 3 points per edge below a ratio of 4) is clipped by
//     the faces and cut among the output texels, each part measured by the
//     face's density; from 16x per axis it reads the pyramid level of
//     texels 1/16 to 1/32 of the output's. Details and error:
//     libibl/src/convert_area.h.
//   * From 4x per axis into the other layouts (a latlong or cube source)
//     the texels are splatted instead of gathered: each texel of the
//     pyramid level adds its radiance times its solid angle to the output
//     texels its parallelogram footprint overlaps, the sum normalised by
//     the same weights. Texels the splat cannot estimate (rim slivers, low
//     coverage, footprints across a seam) are gathered as above. Details
//     and error: libibl/src/convert_splat.h. Latlong to latlong unrotated,
//     downsampled, is the exact separable box (boxLatlong).
//   * Before any of this: when every output texel centre lands on a source
//     texel centre (congruent grids; identity, latlong yaws by multiples of
//     360 / W and mirrors, cube face permutations, quarter turns and
//     arrangements, signed-permutation presets, their products), the box
//     average of each output texel is a source texel, and the conversion is
//     a copy, bit for bit (isExactCopy; libibl/src/convert_exact.h).
#pragma once
#include "ibl/error.h"
#include "ibl/exec.h"
#include "ibl/image.h"
#include "ibl/layout.h"
#include "ibl/orient.h"

namespace ibl {

struct ConvertOptions {
    dmat3 worldFromFile{1.0};  // see orient.h; applied to the source
    double oversample = 2.0;   // sub-samples per source texel, per axis
    int maxSubsamples = 256;   // cap per axis per output texel
    // The gather's sampling (outputs the exact area average does not serve:
    // upsampling, and mild downsampling into sphere, angular, paraboloid,
    // octahedral and latlong layouts). Up to singleTap source texels wide
    // (in (0, 1]), an output texel takes one bilinear tap (over a sun block
    // only up to half a texel, see above) (its tent spans two source texels:
    // no aliasing, and taps at most a texel apart keep the energy); up to
    // smoothSingleTap (>= singleTap) over smooth source too (see above). The
    // defaults, 1 and 2, trade a few percent of texel-scale detail for speed
    // (near 1:1 a tap differs from the area average by up to 9% rms on a
    // detailed probe); prefiltering's zero-width limit uses 0.5 and 0.5 (and
    // oversample 4): every texel wider than half a source texel averaged.
    double singleTap = 1.0;
    double smoothSingleTap = 2.0;
    ExecOptions exec;
};

// Size parameter (cube face edge, or width) that keeps the source's angular
// resolution at its reference point (equator, face centre, disc centre):
// a latlong of width W gives a cube face of W / 4 and a latlong of W.
long long defaultSizeParameter(Layout from, int width, int height, Layout to);

// Converts src (layout `from`) into dst, which must already have the size of
// layout `to` (3 channels, or 4 when `to` has empty texels: alpha = 1 where
// the texel holds data, 0 elsewhere).
Status convertInto(const Image& src, Layout from, Image& dst, Layout to, const ConvertOptions& opt = {});
// By value: size parameter n (0 = defaultSizeParameter).
Result<Image> convert(const Image& src, Layout from, Layout to, long long n = 0, const ConvertOptions& opt = {});

// Whether converting a srcWidth x srcHeight image of layout `from` into a
// dstWidth x dstHeight image of layout `to` with worldFromFile maps every
// output texel onto a source texel: then convertInto copies the texels (RGB
// bit for bit; alpha 1 where the output has data, 0 on empty texels).
bool isExactCopy(Layout from, int srcWidth, int srcHeight, Layout to, int dstWidth, int dstHeight,
                 const dmat3& worldFromFile);

// Our probe img (layout `layout`, any size) as a file of convention c holds
// it: the same layout and size, converted with worldFromFile =
// fileFromWorld(c) (a copy, bit for bit, whenever isExactCopy says so) and,
// for cube layouts, our faces moved into c's slots (applyCubeFaceOrder,
// oursToFile). Reading the result with convention c gives img back, bit for
// bit when the copy is exact. An error for a cube-only convention (gl-cube,
// dx-cube) on another layout. *exactCopy, when given, says whether it was a copy.
Result<Image> toConvention(const Image& img, Layout layout, const Convention& c, const ExecOptions& exec = {},
                           bool* exactCopy = nullptr);

// Bilinear sample of the source probe at direction w (in file directions),
// seamless as above: the reconstruction conversion uses. rgb must hold 3.
void sampleBilinear(const Image& src, Layout from, const dvec3& w, float* rgb);

}  // namespace ibl
