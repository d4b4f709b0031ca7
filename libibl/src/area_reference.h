// Private: the exact box average of a piecewise-constant source over one
// output texel, the reference `ibl filter --report` measures conversions
// against (filter.cpp). Closed forms only, independent of convert*.cpp.
//
// Definition (CONVENTIONS.md, "Filtering and resampling"): each source
// texel s holds its value L_s over its own solid angle, and output texel T
// (its set of directions) holds
//     L_T = sum_s L_s |s n T| / sum_s |s n T|
// (the denominator is |T|; the sum of the computed areas is used, so a
// constant source gives the constant to rounding). |s n T| is exact up to
// rounding: the error is ~1e-16 sr per edge, ~1e-12 of a texel of a 64^2
// face (area_reference.cpp derives the formulas).
//
// Supported: `to` any cube layout (faces, vstrip, hstrip, hcross, vcross),
// `from` latlong (width >= 4) or any cube layout, worldFromFile orthogonal
// (a rotation or a mirror, entries of M^T M within 1e-9 of the identity).
// Non-finite source texels are left out, their area too (as the filter
// skips them).
#pragma once
#include "ibl/image.h"
#include "ibl/layout.h"
#include "ibl/orient.h"

namespace ibl::detail {

// Whether the exact reference handles converting layout `from` into `to`.
bool exactBoxSupported(Layout from, Layout to);

// A non-owning callable (x, y, sr) for the source texels of one output
// texel: no allocation per call.
struct AreaVisitor {
    void* context;
    void (*call)(void* context, int x, int y, double sr);
    void operator()(int x, int y, double sr) const { call(context, x, y, sr); }
};
template <class F>
AreaVisitor makeAreaVisitor(F& f) {
    return {&f, [](void* c, int x, int y, double sr) { (*static_cast<F*>(c))(x, y, sr); }};
}

// Calls visit(x, y, |s n T|) (steradians) for the candidate source texels
// s = (x, y) of a srcWidth x srcHeight image of layout `from` and output
// texel T = (i, j) of a width x height image of layout `to`; the source is
// seen through worldFromFile (output direction w = worldFromFile * d for
// source direction d, as in ConvertOptions). Every texel with a nonzero
// overlap is visited once; candidates that only touch T are visited with
// an area of 0 (or +-1e-18 of rounding) or not at all. False when the pair
// or the sizes are not supported (nothing visited); an empty texel of a
// cross (no face in its cell) visits nothing and returns true.
bool exactBoxTexelAreas(Layout from, int srcWidth, int srcHeight, Layout to, int width, int height,
                        const dmat3& worldFromFile, int i, int j, AreaVisitor visit);

// rgb = L_T for output texel (i, j) of a width x height image of layout
// `to` converted from src (layout `from`): see above. False when not
// supported (then rgb is untouched and callers fall back); an empty texel
// gives 0 (what the conversion writes there).
bool exactBoxTexelAverage(const Image& src, Layout from, Layout to, int width, int height,
                          const dmat3& worldFromFile, int i, int j, double rgb[3]);

}  // namespace ibl::detail
