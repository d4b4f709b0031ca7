// The exact area average into cube layouts (convert.cpp): every source
// texel's region is clipped against the output's faces and texels, so an
// output texel T gets
//     L_T = sum_s L_s |s n T| / sum_s |s n T|
// with the overlaps |s n T| measured, not sampled, at any ratio of the two
// resolutions from 1 up (CONVENTIONS: a converted texel is the average of L,
// the source's piecewise-constant texels, over T's solid angle).
//
// Geometry. A cube face's gnomonic plane (a, b) = (d.right, d.down) / d.axis
// maps great circles to straight lines. A cube texel (source or output) is
// bounded by great circles, so in any face's plane it is a convex polygon
// whose vertices are the projections of its corners: exact. A latlong texel
// is bounded by two meridians (great circles: exact) and two parallels
// (small circles): its polygon takes the parallels' great-circle chords,
// and each chord's lens, the region between chord and arc, is added as a
// signed term: between two points at colatitude theta, d phi apart, the
// chord bows d theta ~ sin(theta) cos(theta) d phi^2 / 8 towards the pole;
// projected, the arc is a parabola through its midpoint M to O(d phi^4),
// so the lens has 4/3 of the area of the triangle P0 M P1 (Archimedes),
// spread along the chord as 6 t (1 - t) dt and shared among the texels the
// chord crosses (each share at the density of its midpoint). Left: where
// an output texel's edge runs along a chord within the lens's thickness
// (sin cos d phi / 8 of a source texel's height, under 1e-4 at 4096 x 2048), the lens goes whole
// to one side (a 512 x 256 random probe to a 128^2 cube: within 1.1e-5 of
// the exact average; 9.7e-4 with bare chords; tests/test_convert_area.cpp).
// The shared corners make neighbouring texels' polygons tile the sphere,
// and a lens is added to one row and taken from the other: no gap, no
// overlap, whatever the faces' and the texels' edges do.
//
// Measure. |s n T| is the integral of the gnomonic density
// rho = (1 + a^2 + b^2)^(-3/2) over the part P of s's polygon inside T
// (the same constant per face for every face), with rho quadratic about
// a point o of s: rho0 (|P| + g . M_P + (H : I_P) / 2), M_P and I_P the
// part's first and second moments about o, so the measures of a texel's
// parts are additive like their areas (2 x 2 parts from three clips by
// inclusion-exclusion) and off by rho's third-order term (2.2e-6 of a
// value from a rotated 96^2 cube into 80^2 faces). A texel inside one
// output texel adds its exact solid angle; one inside a face has its parts
// scaled to it (energy kept per texel). Normalising by the same weights
// makes a constant exact.
//
// A texel whose corners all lie on face F (the largest component of each
// is F's axis) and whose box stays inside F's square by a margin lies
// inside F (a face is convex on the sphere; the margin covers the
// parallels' bow); another texel is clipped by F's square in the plane of
// every face F whose axis has a positive dot product with all its vertices
// (its polygon is valid there).
//
// Symmetry. The 16 signed permutations that keep the y axis (quarter
// turns about it, mirrors through it, y -> -y) map a W x H latlong's grid
// onto itself when W % 4 == 0 and a cube's always, and an overlap is a
// measure: |g s n g T| = |s n T|. So for an unrotated latlong the texel
// loop runs over the source texels that reach one fundamental domain
// (azimuth 45-90 degrees, y >= 0: a quarter of face +X, an eighth of +Y),
// recording each part as (source texel, output texel, weight), runs of a
// row with one weight as one record; every output texel T = g T0 is then
// T0's weights over the texels g s, summed in T0's source order. The
// texels of the domain's mirror lines are their own images under some g;
// each output texel is written once.
//
// Work. Each output face is one task with its own accumulators (N^2 x 4
// doubles, one set per worker, reused), summing the source texels that
// reach it (a per-face mask of the source from its corners' faces) in
// source order: the same bits for any thread count, and memory of one face
// per thread.
#pragma once
#include <cstdint>
#include <vector>

#include "ibl/exec.h"
#include "ibl/image.h"
#include "ibl/layout.h"
#include "ibl/orient.h"

namespace ibl::detail {

// The output grid's linear resolution over the source's from which the
// area average is used (below it, texels smaller than the source's are
// bilinear: CONVENTIONS' upsampling).
inline constexpr double kAreaMinRatio = 1.0;


// Sources the exact area average takes into cube layouts: latlong (from
// 16 x 8) and cube layouts (from 4^2 faces), texels under 30 degrees: a
// texel meeting a face (within 55 degrees of its axis) then lies in front
// of it, where its polygon projects.
bool areaAverageSupported(Layout from, int srcWidth, int srcHeight, Layout to);

// dst (a cube layout `to`) = the exact area average of src (layout `from`,
// any of its pyramid levels) rotated by worldFromFile. Texels no source
// texel reached (none, barring rounding) are set in `unfilled` (dst's
// texel count, or empty when there are none) for the caller's gather;
// empty texels of crosses are zero.
// bySymmetry: an unrotated latlong source (W % 4 == 0) takes the
// weights of one sixteenth of the texels, mapped by the symmetries (false:
// every output face's own texel loop, for the tests).
void areaAverageToCube(const Image& src, Layout from, Image& dst, Layout to, const dmat3& worldFromFile,
                       const ExecOptions& exec, std::vector<std::uint8_t>& unfilled, bool bySymmetry = true);

}  // namespace ibl::detail
