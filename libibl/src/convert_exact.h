// Private: conversions that map texels onto texels, done as copies.
//
// When the output grid is congruent with the source grid (one cube face
// size among the cube layouts, else one layout at one size) and the total
// map from output texel centres to source directions, fileFromWorld, sends
// every output texel centre onto a source texel centre, the box average
// of an output texel (CONVENTIONS.md, "Filtering and resampling") is that
// source texel's value: the conversion is a permutation of texels and is
// done as a gather, bit for bit. Examples: the identity; latlong yaws by a
// multiple of 360 / W (a column shift) and mirrors (column or row
// reversals); cube face permutations and quarter turns, and the cube
// arrangements (faces, strips, crosses) among themselves; the convention
// presets that are signed permutations of axes (on latlongs those that keep
// +Y on the Y axis); any product of these.
//
// Derivation. The output is split into blocks on which the map is affine
// in texel indices when it is a texel map at all: each cube face cell, each
// paraboloid half, the whole image otherwise. For a cube output the matrix
// must be a signed permutation (entries within 1e-12 of 0 or +-1, snapped):
// each face goes onto one face with a quarter turn or flip. For a latlong it
// must keep the Y axis (row j goes onto row j or H - 1 - j); the yaw part is
// then a column shift exactly when it is a multiple of 2 pi / W, which the
// check below decides. Other layouts need a signed permutation too. In each
// block the source texel of the block's centre texel and of its two
// neighbours, found with the layouts' own maps (output LayoutMap::
// texelDirection, fileFromWorld, source LayoutMap::toUv), give the origin
// and two integer unit steps (orthogonal). The prediction is then checked
// through the same maps on a sample: 17 full rows and 17 full columns of
// every block (every texel of blocks up to 16 texels a side), each within
// 1e-6 texels of a source texel centre. So the copy cannot disagree with the
// geometry of the resampling path. Latlong column indices wrap (mod W); such
// a block is split at the wrap into blocks that do not.
//
// Texels with no data (cross cells without a face, outside a disc) are
// written as the resampling path writes them: 0, alpha 0. Texels with data
// get the source RGB and alpha 1 when the output has alpha.
#pragma once
#include <optional>
#include <vector>

#include "ibl/exec.h"
#include "ibl/image.h"
#include "ibl/layout.h"
#include "ibl/orient.h"

namespace ibl::detail {

// A rectangle of output texels read from source texels along integer steps:
// output texel (x0 + a, y0 + b) is source texel
// (sx + a * stepX[0] + b * stepY[0], sy + a * stepX[1] + b * stepY[1]).
struct TexelBlock {
    int x0 = 0, y0 = 0, width = 0, height = 0;  // in the output image
    int sx = 0, sy = 0;                          // source texel of output texel (x0, y0)
    int stepX[2] = {1, 0};                       // source step per output column
    int stepY[2] = {0, 1};                       // source step per output row
    // Disc layouts: output row y0 + b holds data in columns
    // [x0 + dataBegin[b], x0 + dataEnd[b]); the rest of the row is empty.
    // Empty vectors: every texel of the block holds data.
    std::vector<int> dataBegin, dataEnd;
};

struct TexelRect {
    int x0 = 0, y0 = 0, width = 0, height = 0;
};

// The texel permutation of a conversion: blocks (disjoint) cover every output
// texel with data; emptyRects the texels of no block (cross cells without a
// face).
struct TexelPermutation {
    std::vector<TexelBlock> blocks;
    std::vector<TexelRect> emptyRects;
};

// A signed permutation matrix when every entry of m is within 1e-12 of 0 or
// +-1 and each row and column has one nonzero entry (the snapped matrix);
// nullopt otherwise. Rotations built from degrees (cos 90 = 6e-17) pass.
std::optional<dmat3> snapSignedPermutation(const dmat3& m);

// The texel permutation converting a srcWidth x srcHeight image of layout
// `from` into a dstWidth x dstHeight image of layout `to`, when the map
// (output direction w -> source direction fileFromWorld * w) is one (see
// above); nullopt otherwise. Pure: no image is read.
std::optional<TexelPermutation> findTexelPermutation(Layout from, int srcWidth, int srcHeight, Layout to,
                                                     int dstWidth, int dstHeight, const dmat3& fileFromWorld);

// dst (sized for the permutation's output, 3 or 4 channels) from src (3 or 4
// channels) by the permutation: RGB copied bit for bit, alpha 1 on texels
// with data, 0 (alpha 0) elsewhere. Rows in parallel (exec).
void copyTexelPermutation(const TexelPermutation& p, const Image& src, Image& dst, const ExecOptions& exec);

}  // namespace ibl::detail
