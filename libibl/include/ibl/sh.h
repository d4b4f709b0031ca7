// Real spherical harmonics in the world coordinates of CONVENTIONS.md
// ("Spherical harmonics"): orthonormal on the unit sphere, index
// k = l*(l+1) + m, basis tag "real-orthonormal-yup-v1".
//
// Definition (the one the CONVENTIONS table writes out for bands 0-2):
// with z = w.z, phi = atan2(w.y, w.x), sin(theta) = sqrt(x^2 + y^2),
//   K_lm  = sqrt((2l+1)/(4 pi) * (l-|m|)! / (l+|m|)!)
//   Y_l0  = K_l0 P_l(z)
//   Y_lm  = sqrt(2) K_lm P_l^m(z) cos(m phi)        m > 0
//   Y_l-m = sqrt(2) K_lm P_l^m(z) sin(m phi)        m > 0
// where P_l^m is the associated Legendre function WITHOUT the
// Condon-Shortley phase (P_1^1 = +sin(theta)), so that Y1-1 = +0.488603 y,
// Y11 = +0.488603 x, Y2-1 = +1.092548 y z, ... exactly as the table says.
// The polar axis is +Z (the table's Y10 = 0.488603 z), although +Y is up.
//
// Common to this header: coefficients are RGB in double, in index order
// (std::vector<Rgb> of at least shCount(order) entries; functions taking an
// `order` use the first shCount(order) entries and assert the size). Heavy
// calls take ExecOptions; results do not depend on the thread count.
#pragma once
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <glm/mat3x3.hpp>

#include "ibl/enum_names.h"
#include "ibl/error.h"
#include "ibl/exec.h"
#include "ibl/image.h"
#include "ibl/layout.h"

namespace ibl {

// Highest order shEvaluate supports (the recurrence is stable far beyond).
inline constexpr int kShMaxOrder = 32;

// Number of coefficients of an order-L expansion (bands 0..L): (L+1)^2.
constexpr int shCount(int order) { return (order + 1) * (order + 1); }
inline constexpr int shIndex(int l, int m) { return l * (l + 1) + m; }

// Writes Y_k(w), k = 0 .. shCount(order) - 1, to out. w must be a unit
// vector; 0 <= order <= kShMaxOrder.
void shEvaluate(int order, const dvec3& w, double* out);
std::vector<double> shEvaluate(int order, const dvec3& w);

// The zonal coefficient A_l of the clamped-cosine (Lambert) kernel, so that
// E(n) = sum A_l L_lm Y_lm(n): A_0 = pi, A_1 = 2 pi / 3, 0 for odd l > 1.
double shLambertA(int l);

// ---------------------------------------------------------------- projection
using Rgb = std::array<double, 3>;  // the same type as ibl/synth.h's Rgb
using ShRgb = std::vector<Rgb>;     // coefficients in index order

struct ShProjection {
    int order = 0;
    ShRgb coefficients;               // L_lm = integral L(w) Y_lm(w) dw, per channel
    std::uint64_t skippedTexels = 0;  // texels with data but a non-finite RGB value
    double solidAngleSr = 0.0;        // solid angle of the texels used (4 pi when none skipped)
};

// Projects a probe onto bands 0..order straight from its layout: the sum over
// texels with data of L(texel) Y(texel centre) texelSolidAngle, accumulated
// in double per row and reduced in row order (deterministic for any thread
// count). Texels without data (solid angle 0) and texels with a NaN/Inf RGB
// value are skipped (counted in skippedTexels). Fails when every texel with
// data is skipped (an all-NaN probe is not a black one), on an empty image, a
// size the layout cannot take, fewer than 3 channels or order outside
// [0, kShMaxOrder].
Result<ShProjection> shProject(const Image& img, Layout layout, int order, const ExecOptions& exec = {});

// ---------------------------------------------------------------- evaluation
// sum_k c[k] Y_k(w), k < shCount(order); w unit.
Rgb shEvaluateRadiance(const ShRgb& c, int order, const dvec3& w);
// Irradiance coefficients: band l of the radiance coefficients times A_l
// (shLambertA), so shEvaluateRadiance(shIrradiance(c), n) = E(n).
ShRgb shIrradiance(const ShRgb& radiance, int order);
Rgb shEvaluateIrradiance(const ShRgb& radiance, int order, const dvec3& n);

// ---------------------------------------------------------------- zonal kernels
// A radially symmetric kernel K(m.w) has zonal coefficients
// k_l = integral K(w.z) Y_l0(w) dw; convolving f by it, (K*f)(m) =
// integral K(m.w) f(w) dw, scales band l by sqrt(4 pi / (2l+1)) k_l
// (Funk-Hecke). The helpers return k_l, l = 0..order.
ShRgb shConvolveZonal(const ShRgb& c, int order, const std::vector<double>& zonal);
// Scale factor of band l for zonal coefficient kl: sqrt(4 pi / (2l+1)) kl.
double shZonalBandScale(int l, double kl);
// Clamped cosine max(0, cos): k_l with sqrt(4pi/(2l+1)) k_l = A_l.
std::vector<double> shLambertZonal(int order);
// Phong lobe of exponent e >= 0, (e+1)/(2 pi) max(0, cos)^e (CONVENTIONS P_e).
std::vector<double> shPhongZonal(double exponent, int order);
// von Mises-Fisher lobe of sharpness k >= 0, k/(2 pi (1 - exp(-2k))) exp(k (cos - 1)).
std::vector<double> shVmfZonal(double sharpness, int order);

// ---------------------------------------------------------------- rotation
// Coefficients of the rotated probe L'(w) = L(R^T w) (the environment turned
// by R, as ibl/orient.h's matrices), any order <= kShMaxOrder, without
// re-projection (Ivanic-Ruedenberg recurrence). R must be orthogonal; an
// improper R (det -1, a mirror) is handled as -R times the inversion.
ShRgb shRotate(const ShRgb& c, int order, const glm::dmat3& R);

// ---------------------------------------------------------------- windows
// Windows against ringing scale band l by h_l (applied to radiance before
// any convolution). `width` w is in bands, h_l = 0 for l >= w:
//   none     h_l = 1
//   hanning  h_l = (1 + cos(pi l / w)) / 2               (l < w)
//   lanczos  h_l = sinc(l / w) = sin(pi l / w) / (pi l / w)  (l < w, h_0 = 1)
// Smaller w is stronger; w = order + 1 keeps every band (the default).
// auto searches the strength of both families (see shChooseWindow).
enum class ShWindowKind { none, hanning, lanczos, automatic };
inline constexpr auto kShWindowKindNames = std::to_array<EnumName<ShWindowKind>>({
    {ShWindowKind::none, "none"},
    {ShWindowKind::hanning, "hanning"},
    {ShWindowKind::lanczos, "lanczos"},
    {ShWindowKind::automatic, "auto"},
});
std::optional<ShWindowKind> parseShWindowKind(std::string_view name);
const char* shWindowName(ShWindowKind kind);

struct ShWindow {
    ShWindowKind kind = ShWindowKind::none;
    double width = 0.0;  // bands; <= 0 means order + 1
};
double shWindowFactor(const ShWindow& window, int order, int l);
ShRgb shApplyWindow(const ShRgb& c, int order, const ShWindow& window);

// Minimum over directions and channels of the irradiance of radiance
// coefficients c: a dense spherical Fibonacci set, then a local pattern
// search from the lowest points (so it is the continuous minimum to ~1e-9).
struct ShMinimum {
    double value = 0.0;
    dvec3 direction{0, 0, 1};
    int channel = 0;
};
ShMinimum shMinIrradiance(const ShRgb& c, int order);

// auto: `none` when the irradiance is already non-negative, else, for each
// of hanning and lanczos, the largest width w (bisection on 1/w) whose
// irradiance minimum is >= 0; of the two, the one that changes the
// irradiance least in L2 over the sphere, sum_l (1 - h_l)^2 A_l^2 sum_m |L_lm|^2.
struct ShWindowChoice {
    ShWindow window;                   // kind none, hanning or lanczos, and its width
    double minIrradianceBefore = 0.0;  // without window
    double minIrradianceAfter = 0.0;   // with the chosen window
    bool nonNegative = true;           // false when even w = 1 (band 0 only) is negative
};
ShWindowChoice shChooseWindow(const ShRgb& c, int order);
// Resolves `automatic` through shChooseWindow, other kinds as given.
ShWindowChoice shResolveWindow(const ShRgb& c, int order, const ShWindow& requested);

// ---------------------------------------------------------------- JSON and exports
inline constexpr const char* kShBasisTag = "real-orthonormal-yup-v1";

// CONVENTIONS.md: {"order": L, "basis": "real-orthonormal-yup-v1",
// "coefficients": [[r,g,b], ...]} in index order (exactly these keys).
// Numbers are written with 17 significant digits (exact round trip).
std::string shToJson(const ShRgb& c, int order, int indent = -1);
struct ShJson {
    int order = 0;
    ShRgb coefficients;
};
// Parses the form above; fails on another basis, a missing key or a
// coefficient count that is not (order+1)^2.
Result<ShJson> shFromJson(std::string_view text);

// three.js (src/math/SphericalHarmonics3.js): 9 Vector3 coefficients,
// basis constants 0.282095, 0.488603 y|z|x, 1.092548 xy|yz, 0.315392
// (3z^2 - 1), 1.092548 xz, 0.546274 (x^2 - y^2), i.e. exactly our bands
// 0-2 (same order, same signs, polar axis z) rounded to 6 digits. The
// coefficients are plain radiance projections, not pre-multiplied:
// getAt(n) is radiance, getIrradianceAt(n) multiplies by pi, 2pi/3, pi/4
// itself (and the shader's shGetIrradianceAt does the same), and the
// renderer applies BRDF_Lambert = albedo / pi to it. So our coefficients go
// over unchanged up to the frame:
//   world     three.js world directions are ours (both right-handed, +Y up):
//             use for probes authored in our world.
//   equirect  the SH three.js sees when our latlong image is loaded as an
//             equirectangular texture: three.js reads direction d at
//             u = atan2(d.z, d.x) / 2pi + 0.5, v = asin(d.y) / pi + 0.5
//             (shader equirectUv), so its image centre is +X where ours is
//             +Z: d = Ry(90 deg) w, (x, y, z) -> (z, y, -x), and the
//             coefficients are shRotate(c, Ry(90 deg)).
enum class ThreeJsFrame { world, equirect };
glm::dmat3 threeJsFromOurs(ThreeJsFrame frame);
// 9 coefficients (higher bands dropped, missing ones zero) in the frame.
std::array<Rgb, 9> shToThreeJs(const ShRgb& c, int order, ThreeJsFrame frame);
// {"type": "LightProbe", "intensity": 1, "sh": [27 numbers]}: the `sh` array is
// SphericalHarmonics3.toArray() order (coefficient-major, r g b); the object
// is what LightProbe.fromJSON reads (intensity, sh).
std::string shToThreeJsJson(const ShRgb& c, int order, ThreeJsFrame frame, int indent = -1);

// Shader-ready bands 0-2 with every basis constant (and optionally the
// Lambert A_l) folded in, so a shader evaluates, with n = (x, y, z) unit,
//   f(n) = s0 + s1 y + s2 z + s3 x + s4 x y + s5 y z + s6 z^2 + s7 x z
//          + s8 (x^2 - y^2)
// where, with a_l = A_l for irradiance and 1 for radiance,
//   s0 = a0 Y00 c0 - a2 K20 c6,  s1..s3 = a1 K1 c1..c3,
//   s4 = a2 K2 c4,  s5 = a2 K2 c5,  s6 = 3 a2 K20 c6,  s7 = a2 K2 c7,
//   s8 = a2 K22 c8,
// Y00 = 1/(2 sqrt(pi)), K1 = sqrt(3/(4pi)), K2 = sqrt(15/(4pi)),
// K20 = sqrt(5/(16pi)), K22 = sqrt(15/(16pi)). f is E(n) for irradiance
// (diffuse radiance = albedo * E / pi).
std::array<Rgb, 9> shToShader(const ShRgb& c, int order, bool irradiance);
Rgb shEvaluateShader(const std::array<Rgb, 9>& s, const dvec3& n);
// {"format": "ibl-sh-shader-v1", "quantity": "irradiance"|"radiance",
//  "evaluates": "<the formula above>", "coefficients": [[r,g,b] x 9],
//  "glsl": "<a GLSL function of the formula>"}
std::string shToShaderJson(const ShRgb& c, int order, bool irradiance, int indent = -1);

}  // namespace ibl
