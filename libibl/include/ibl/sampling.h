// Monte Carlo building blocks of the integrators (integrate.h): random and
// low-discrepancy point sets, local frames, microfacet (GGX) terms, and the
// direction samplers with their densities.
//
// Common to this header
//   * Densities are per unit solid angle (sr^-1) unless a name says "Half"
//     (per unit solid angle of the half vector). A sampler returns the
//     direction; its *Pdf twin returns the density of any direction, so that
//     an estimator can weigh a direction drawn by another technique (MIS).
//   * Local frames have the normal along +z; sampling functions work in the
//     local frame, Frame maps to and from world directions.
//   * Points u are in [0, 1)^2. Every sampler maps u to a direction with a
//     measure-preserving warp (no rejection), so stratified or
//     low-discrepancy points stay well distributed after warping.
//   * GGX uses alpha = roughness^2 (CONVENTIONS.md "GGX"); functions take
//     alpha and clamp it to >= kMinGgxAlpha so that roughness 0 stays finite.
#pragma once
#include <cstdint>
#include <optional>
#include <string_view>
#include <vector>

#include "ibl/enum_names.h"
#include "ibl/error.h"
#include "ibl/exec.h"
#include "ibl/image.h"
#include "ibl/layout.h"

namespace ibl {

// ------------------------------------------------------------------ points
// PCG32 (O'Neill 2014, XSH-RR 64/32): small, fast, statistically good.
class Pcg32 {
public:
    explicit Pcg32(std::uint64_t seed = 0x853c49e6748fea9bULL, std::uint64_t stream = 0xda3e39cb94b95bdbULL);
    std::uint32_t nextU32();
    double next01();  // uniform in [0, 1) with 53 random bits; never 1.0
private:
    std::uint64_t state_ = 0, inc_ = 1;
};

// Point set kinds of an MC estimate.
//   random  independent uniform points (PCG32).
//   sobol   the first two dimensions of the Sobol sequence (a (0,2)-sequence)
//           with hash-based Owen scrambling (nested uniform scrambling,
//           Burley 2020 "Practical Hash-based Owen Scrambling") of each
//           dimension and of the index, keyed by (seed, stream): each key is
//           an independent randomisation, unbiased by construction.
enum class SamplerKind { random, sobol };
inline constexpr auto kSamplerKindNames =
    std::to_array<EnumName<SamplerKind>>({{SamplerKind::random, "random"}, {SamplerKind::sobol, "sobol"}});
std::optional<SamplerKind> parseSamplerKind(std::string_view name);
const char* samplerKindName(SamplerKind kind);

// n points of the kind, keyed by (seed, stream); deterministic. Distinct
// streams give independent point sets (used for independent replicates of a
// scrambled estimate and for the two techniques of MIS). out receives n
// points in [0, 1)^2.
void generatePoints2D(SamplerKind kind, std::uint64_t seed, std::uint32_t stream, int n, dvec2* out);
std::vector<dvec2> generatePoints2D(SamplerKind kind, std::uint64_t seed, std::uint32_t stream, int n);

// ------------------------------------------------------------------ frames
// Orthonormal basis around a unit normal (Duff et al. 2017, branchless).
struct Frame {
    dvec3 t{1, 0, 0}, b{0, 1, 0}, n{0, 0, 1};
    static Frame fromNormal(const dvec3& n);
    dvec3 toWorld(const dvec3& local) const { return local.x * t + local.y * b + local.z * n; }
    dvec3 toLocal(const dvec3& w) const { return {glm::dot(w, t), glm::dot(w, b), glm::dot(w, n)}; }
};

// Reflection of v (towards the viewer) about unit n: 2 (n.v) n - v.
inline dvec3 reflectDir(const dvec3& v, const dvec3& n) { return 2.0 * glm::dot(n, v) * n - v; }

// ------------------------------------------------------------------ hemisphere
// Uniform over the hemisphere z >= 0: pdf 1 / (2 pi).
dvec3 sampleUniformHemisphere(const dvec2& u);
double uniformHemispherePdf(const dvec3& local);  // 1/(2pi) for z > 0, else 0
// Cosine-weighted (Malley; concentric disc of Shirley-Chiu): pdf z / pi.
dvec3 sampleCosineHemisphere(const dvec2& u);
double cosineHemispherePdf(const dvec3& local);  // max(0, z) / pi
// Normalised Phong lobe around +z of exponent e >= 0: pdf (e+1)/(2pi) z^e
// for z > 0 (CONVENTIONS P_e). Stable for e up to 1e7 (cos computed as
// u^(1/(e+1)) through exp/log1p).
dvec3 samplePhongLobe(const dvec2& u, double exponent);
double phongLobePdf(const dvec3& local, double exponent);

// ------------------------------------------------------------------ GGX
inline constexpr double kMinGgxAlpha = 1e-7;
// D(h) = alpha^2 / (pi ((h.z)^2 (alpha^2 - 1) + 1)^2) for h.z > 0, else 0,
// evaluated as alpha^2 |h|^4 / (pi (h.x^2 + h.y^2 + alpha^2 h.z^2)^2) so
// that near-mirror lobes keep full precision (h need not be normalised: the
// value is D of h / |h|).
double ggxD(const dvec3& hLocal, double alpha);
// Smith Lambda of direction w (local): (-1 + sqrt(1 + alpha^2 tan^2)) / 2.
double ggxLambda(const dvec3& wLocal, double alpha);
double ggxG1(const dvec3& wLocal, double alpha);  // 1 / (1 + Lambda)
// Height-correlated Smith G2 = 1 / (1 + Lambda(v) + Lambda(l)) (0 below either horizon).
double ggxG2(const dvec3& vLocal, const dvec3& lLocal, double alpha);

// NDF sampling: half vector h with density D(h) h.z (per solid angle of h).
dvec3 sampleGgxNdf(const dvec2& u, double alpha);
double ggxNdfPdfHalf(const dvec3& hLocal, double alpha);
// Visible-normal sampling (Heitz 2018, "Sampling the GGX Distribution of
// Visible Normals"): h with density G1(v) max(0, v.h) D(h) / v.z. v.z > 0.
dvec3 sampleGgxVndf(const dvec3& vLocal, const dvec2& u, double alpha);
double ggxVndfPdfHalf(const dvec3& vLocal, const dvec3& hLocal, double alpha);
// Reflected-direction densities: l = reflect(v, h), p(l) = p(h) / (4 |v.h|).
// These take (v, l) and return the density of l (0 when l.z <= 0).
double ggxNdfPdf(const dvec3& vLocal, const dvec3& lLocal, double alpha);
double ggxVndfPdf(const dvec3& vLocal, const dvec3& lLocal, double alpha);

// ------------------------------------------------------------------ environment
// Piecewise-constant 2-D distribution over a probe's texels, for
// environment importance sampling (pbrt's Distribution2D over rows, then
// columns). Texel (i, j) has weight Y(|r|, |g|, |b|) * Omega_ij (Rec.709
// luminance of the absolute values times the exact texel solid angle), so
// every texel with a non-zero value has a non-zero probability (the
// estimator stays unbiased on negative pixels); empty texels and texels with
// a NaN/Inf value weigh 0. Inside the chosen texel the point is uniform in
// image (u, v), so the density per solid angle of a direction w is
//   pdf(w) = P(texel) * W * H / jacobian(u, v)
// with (u, v) = toUv(w) (layout.h). A texel that straddles the rim of a disc
// layout (sphere, angular, paraboloid) holds data on part of its area only:
// the point is uniform over that part and the density is divided by its
// fraction of the texel's (u, v) area. A probe of zero total weight gets the
// uniform-in-(u,v) distribution over texels with data.
class EnvDistribution {
public:
    static Result<EnvDistribution> build(const Image& img, Layout layout, const ExecOptions& exec = {});

    struct Sample {
        dvec3 w{0, 0, 1};
        double pdf = 0.0;  // per solid angle
        int i = 0, j = 0;  // the texel
    };
    Sample sample(const dvec2& u) const;
    double pdf(const dvec3& w) const;
    // The building blocks of sample() and pdf() for another distribution
    // over the same texels (a product of this one with a BRDF): the point
    // sample() places in texel (i, j) for f in [0, 1)^2 (uniform over the
    // texel's in-data (u, v) area), with the density per solid angle of a
    // distribution that chooses the texel with probability p; and the texel
    // of a direction with that density. Sample::pdf 0: no data there.
    Sample sampleInTexel(int i, int j, const dvec2& f, double p) const;
    struct Located {
        dvec3 w{0, 0, 1};  // normalised
        dvec2 uv{0, 0};
        int i = 0, j = 0;
    };
    std::optional<Located> locate(const dvec3& w) const;  // nullopt for a non-finite w
    double densityAt(const Located& at, double p) const;
    // Probability of choosing texel (i, j).
    double texelProbability(int i, int j) const;
    double totalWeight() const { return total_; }
    int width() const { return width_; }
    int height() const { return height_; }

private:
    EnvDistribution(Layout layout, int width, int height) : map_(layout, width, height), width_(width), height_(height) {}
    LayoutMap map_;
    int width_ = 0, height_ = 0;
    double total_ = 0.0;
    std::vector<double> rowCdf_;  // height + 1 entries, normalised
    std::vector<double> colCdf_;  // height * (width + 1), each row normalised
    std::vector<double> rowProb_; // height
    std::vector<double> colProb_; // height * width (conditional)
};

}  // namespace ibl
