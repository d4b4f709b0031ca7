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

#include <string>

#include "ibl/error.h"
#include "ibl/exec.h"
#include "ibl/image.h"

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

// ---------------------------------------------------------------- engine forms (ibl dfg)
// The two channels a shader reads, ab = texture(dfg, vec2(NoV, p)).rg:
//   scaleBias     R = A, G = B: F0 A + B = F0 * ab.r + ab.g (Karis 2013; the
//                 glTF Sample Viewer's lut_ggx.png, `specularColor * brdf.x +
//                 brdf.y`; Filament's cmgen --ibl-dfg, DFV).
//   multiscatter  R = B, G = A + B (Filament's cmgen --ibl-dfg-multiscatter,
//                 DFV_Multiscatter): F0 A + B = mix(ab.r, ab.g, F0) and the
//                 single-scattering albedo E_ss = ab.g, the 1 / E_ss energy
//                 compensation of Filament's shading (docs/dfg.md).
enum class DfgChannels { scaleBias, multiscatter };
// Row order of an image file of the table (the axes are always NoV on x,
// left to right, and p on y):
//   gltf      the first (top) row is p = 0.5 / size, as DfgTable: the glTF
//             IBL Sampler's lut_ggx.png (rendered with row 0 at v = 0), what a
//             loader that uploads the first row at t = 0 (GL, Vulkan, WebGL
//             without UNPACK_FLIP_Y) samples at vec2(NoV, p).
//   filament  the rows flipped, the top row is p = 1 - 0.5 / size: the image
//             cmgen --ibl-dfg=out.exr|png writes (its row y holds
//             p = (size - y + 0.5) / size, clamped to 1: its centres sit one
//             texel above these). cmgen's .h/.inc output is in GL order, i.e.
//             gltf's rows, and so are dfgHeader's.
enum class DfgRowOrder { gltf, filament };
// The table as an RGB image of size x size: R, G as `channels`, B = 0.
Image dfgImage(const DfgTable& t, DfgChannels channels, DfgRowOrder order);
// A C/C++ header holding the table in GL order: `static const int
// kIblDfgSize` and `static const float kIblDfg[size * size * 2]`, texel (i, j)
// at [2 (j size + i)], with a comment stating the layout, the axes, the
// formula and the size; `generatedBy` (a command line) goes in the first
// comment line. Values are printed with 9 significant digits and an f
// suffix, so the compiled floats equal t.ab's (or A + B rounded to float).
std::string dfgHeader(const DfgTable& t, DfgChannels channels, const std::string& generatedBy);

}  // namespace ibl
