// The split-sum DFG table of GGX (Karis 2013, "Real Shading in Unreal Engine
// 4"; Filament's DFG LUT) with height-correlated Smith visibility
// (Heitz 2014) and Schlick's Fresnel, CONVENTIONS.md "Full GGX BRDF".
//
// For perceptual roughness p (alpha = p^2), view direction v at angle
// arccos(NoV) from the normal n, and f = D G F / (4 NoL NoV), Schlick
// F = F0 + (1 - F0) Fc, Fc = (1 - VoH)^5, the directional albedo splits into
//     integral f NoL dl = F0 * A(NoV, p) + B(NoV, p)
// (scale and bias of F0), with
//     A = integral D G (1 - Fc) / (4 NoV) dl,   B = integral D G Fc / (4 NoV) dl
// over the hemisphere of l around n (G height-correlated Smith:
//     G = 1 / (1 + Lambda(v) + Lambda(l)),
//     Lambda(x) = (-1 + sqrt(1 + alpha^2 tan^2 theta_x)) / 2),
// so A + B is the albedo of a white (F0 = 1) single-scattering GGX
// surface, E_ss(NoV, p) <= 1: the energy multiple scattering would return
// (Fdez-Aguera 2019, "A Multiple-Scattering Microfacet Model for Real-Time
// Image-based Lighting") is 1 - (A + B). docs/dfg.md has the shader's use
// of the table (single and multiple scattering) and the measured accuracy.
//
// Inputs are never refused: NoV is clamped to [1e-4, 1] (NoV < 1e-4, the
// grazing limit, returns the values at 1e-4; a table of size <= 1024 never
// samples below 1 / 2048), roughness to [0, 1]; a NaN input gives NaN A, B.
#pragma once
#include <array>
#include <cstddef>
#include <vector>

#include "ibl/error.h"
#include "ibl/exec.h"

namespace ibl {

// A and B at one (NoV, p), NoV in (0, 1], p in [0, 1], by a deterministic
// quadrature in double precision accurate to ~1e-6 absolute (Gauss-Legendre
// over the half vector, derived in src/dfg.cpp; a fixed rule, so the result
// depends on (NoV, p) only). p = 0 is the mirror limit: A = 1 - Fc(NoV),
// B = Fc(NoV) with VoH = NoV, exactly; so is p < 1e-6 (alpha < 1e-12, where
// the lobe's departure from the mirror is below 1e-16). No allocation.
std::array<double, 2> dfgIntegrate(double NoV, double roughness);

// The table: texel (i, j) of size x size holds A, B at its centre,
// NoV = (i + 0.5) / size (column, left to right) and p = (j + 0.5) / size
// (row, top row first), the texel-centre convention of CONVENTIONS.md
// "Pixel coordinates", so a bilinear lookup at (u, v) = (NoV, p) with clamp
// to edge reads the table as a GPU does.
struct DfgTable {
    int size = 0;
    std::vector<float> ab;  // size * size * 2: (A, B) of texel (i, j) at 2 (j size + i)
    std::array<float, 2> at(int i, int j) const {
        const float* t = ab.data() + 2 * (static_cast<std::size_t>(j) * size + i);
        return {t[0], t[1]};
    }
    // Bilinear lookup with clamp to edge (GL_LINEAR, GL_CLAMP_TO_EDGE), for CPU
    // shading and tests: (NoV, p) -> texel coordinates (NoV size - 0.5,
    // p size - 0.5), clamped to [0, size - 1], interpolated in double. A
    // coordinate within 1e-9 texel of a centre returns that texel exactly
    // (the float value, widened). NaN coordinates read the first texel.
    std::array<double, 2> sample(double NoV, double roughness) const;
};
// The table by dfgIntegrate at every texel centre (then rounded to float).
// size in [2, 1024], else an Error "dfg table: size N outside [2, 1024]";
// rows in parallel through exec (threads, progress); every texel is computed
// alone, so the bytes do not depend on the thread count.
Result<DfgTable> dfgTable(int size, const ExecOptions& exec = {});

}  // namespace ibl
