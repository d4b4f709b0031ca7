// Private to the integrators (integrate.cpp, integrate_reference.cpp): the
// probe's texel table, a query's frame, and the exhaustive reference
// quadrature over the table.
#pragma once
#include <cstddef>
#include <vector>

#include "ibl/integrate.h"
#include "ibl/sampling.h"
#include "maps.h"

namespace ibl::detail {

// Every valid texel with a non-zero value: centre direction and L * Omega, SoA.
inline constexpr int kTexelTableBytes = 7 * sizeof(double) + 2 * sizeof(int);  // per entry

struct TexelTable {
    std::vector<double> x, y, z, r, g, b;  // centre direction, L * Omega
    std::vector<double> sr;                // Omega
    std::vector<int> i, j;                 // the texel
    double maxTexelLen = 0.0;              // largest sqrt(Omega)
    std::size_t size() const { return x.size(); }
};

// A query normalised, with its frames.
struct QueryCtx {
    std::size_t index = 0;  // in the queries of the run (IntegrateOptions::visibility)
    dvec3 n, v, r;
    double nv = 1.0;
    Frame frame;   // around n
    Frame rFrame;  // around r (phong)
    dvec3 vLocal;  // v in frame
};

QueryCtx makeCtx(const Query& q);

// The reference quadrature (integrate.h "reference"): every texel of the
// table, weighted by the BRDF lobe; referenceQuery also refines texels
// wider than the lobe allows (kReferenceSubPerWidth), referenceSum does not
// (the sun caps' own texels).
Rgb referenceSum(const TexelTable& t, const Brdf& brdf, const QueryCtx& q);
Rgb referenceQuery(const TexelTable& t, const LayoutMap& map, const Brdf& brdf, const QueryCtx& q);

}  // namespace ibl::detail
