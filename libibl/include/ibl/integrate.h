// Outgoing radiance straight from the probe (CONVENTIONS.md "Integrals"):
//   Lo(n, v) = integral over the sphere of L(w) f(w, v) max(0, n.w) dw
// with no occlusion and no recursion: the probe is the incident radiance.
//
// Common to this header
//   * Directions are world (= file) directions of the probe, unit vectors;
//     n is the surface normal, v points towards the viewer; n.v must be > 0.
//   * L(w) is the probe as a piecewise-constant function: the value of the
//     texel that contains w (LayoutMap::toUv, then floor). Every Monte Carlo
//     method estimates the integral of that function, and `reference` is its
//     midpoint quadrature: sum over texels s of L_s f(w_s, v) max(0, n.w_s)
//     Omega_s with exact texel solid angles, in double. Texels with no data or
//     a non-finite value count as 0 everywhere.
//   * BRDFs (f, per unit solid angle):
//       lambert  rho / pi                                      (rho = albedo)
//       phong    rho (e + 2) / (2 pi) max(0, r.l)^e, r = 2 (n.v) n - v
//                (modified Phong, Lewis 1994: energy-normalised with the
//                cosine, so rho = 1, r = n reflects at most all the light)
//       ggx      D G2 F / (4 (n.l)(n.v)): D of CONVENTIONS with
//                alpha = roughness^2, Smith height-correlated G2, Schlick
//                F = F0 + (1 - F0) (1 - v.h)^5
//   * Methods
//       reference    exhaustive quadrature over every texel (threaded over
//                    texel blocks); the oracle of every other method. A
//                    lobe narrower than the texels would make the midpoint
//                    rule miss the integral of f cos over a texel (1.8% at
//                    ggx 0.1 on a 1024 x 512 latlong), so for phong and ggx
//                    with s = ceil(kReferenceSubPerWidth * sqrt(Omega_s) /
//                    referenceLobeWidth) > 1 (at most kReferenceMaxSub),
//                    every texel whose midpoint weight f cos (F = 1) is >=
//                    kReferenceCandidate times the largest has its term
//                    replaced by L_s Omega_s sum_ab J_ab (f cos)(w_ab) /
//                    sum_ab J_ab over s x s sub-texel centres (u, v) with
//                    data (J = jacobian(u, v)): the integral of the
//                    piecewise-constant probe the MC methods estimate.
//       uniform      uniform hemisphere sampling around n.
//       cosine       cosine-weighted hemisphere sampling around n.
//       brdf         BRDF importance sampling: lambert cosine, phong the
//                    lobe around r, ggx visible normals (Heitz 2018).
//       env          environment importance sampling (EnvDistribution).
//       mis          samples/2 brdf + samples/2 env, multi-sample MIS with
//                    the balance or power (beta = 2) heuristic (Veach 1997).
//       product      product importance sampling of BRDF x environment,
//                    MIS-combined (heuristic) with BRDF sampling: 15% of
//                    the points brdf, the rest drawn from the environment
//                    distribution reweighted per cell by f cos (cells of
//                    32 x 32 texels, split into B x B cells, B a power of
//                    two <= 16 from the lobe width, where the lobe is), with
//                    a defensive floor above the horizon. Per-probe cell
//                    tables are built once per B; each query builds its cell
//                    distribution once for all its replicates.
//       sh           order-`shOrder` SH of the probe: lambert is the exact
//                    Lambert convolution of the truncated expansion;
//                    phong and ggx are zonal approximations around r (the
//                    lobe as a Phong lobe, ggx exponent 2/alpha^2 - 2, times
//                    the DFG term of `prefiltered`); the truncated
//                    expansion rings below 0 near sharp light, so sh
//                    clamps its reconstruction at 0.
//       prefiltered  split-sum: a GGX-prefiltered cube (filter.h, S_p) read
//                    bilinearly at r, times F0 A + B from a DFG table
//                    (dfgLookup below); phong: the Phong-filtered cube at r;
//                    lambert: the irradiance cube at n.
//   * Samplers: sobol (default: Owen-scrambled, sampling.h) or random
//     (independent).
//     Standard error: random, the sample standard deviation over sqrt(N)
//     (for mis and product, the two techniques' variances added); sobol, the spread of
//     R = min(replicates, N) independently scrambled replicates of N/R points each
//     (the only honest error estimate for randomised QMC). Too few points
//     for an estimate (random: a technique with one sample; sobol: one
//     replicate, N = 1) give NaN: unknown, never 0.
//   * Sun handling (SunMode): detected hot regions become cap lights
//     (SunCap): the texels are removed from the probe the MC part sees and
//     cap is integrated without noise: lambert in closed form, with the
//     cap clipped by the horizon of n (Snyder 1996); phong and ggx by the
//     reference sum over the cap's own texels (a glossy lobe can be narrower
//     than the cap, where a uniform cap would misplace the light). auto =
//     on for env, mis and product; on = every method but reference.
//   * Errors: Result with a one-line message: view below the horizon (names
//     the query index), bad parameters, empty probe.
#pragma once
#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "ibl/enum_names.h"
#include "ibl/error.h"
#include "ibl/exec.h"
#include "ibl/image.h"
#include "ibl/layout.h"
#include "ibl/sampling.h"

namespace ibl {

using Rgb = std::array<double, 3>;  // the same type as sh.h / synth.h

// ------------------------------------------------------------------ BRDFs
enum class BrdfKind { lambert, phong, ggx };
inline constexpr auto kBrdfKindNames = std::to_array<EnumName<BrdfKind>>(
    {{BrdfKind::lambert, "lambert"}, {BrdfKind::phong, "phong"}, {BrdfKind::ggx, "ggx"}});
std::optional<BrdfKind> parseBrdfKind(std::string_view name);
const char* brdfKindName(BrdfKind kind);

struct Brdf {
    BrdfKind kind = BrdfKind::lambert;
    Rgb albedo{1, 1, 1};          // lambert, phong: rho in [0, 1]
    double exponent = 64.0;       // phong: e >= 0
    double roughness = 0.3;       // ggx: perceptual p in [0, 1], alpha = p^2
    Rgb f0{0.04, 0.04, 0.04};     // ggx: Schlick F0 in [0, 1]
    double alpha() const;         // max(kMinGgxAlpha, p^2)
};
Status validateBrdf(const Brdf& brdf);
// "lambert albedo=1,1,1", "ggx p=0.3 f0=0.04,...": for reports.
std::string brdfDescription(const Brdf& brdf);
// f(l, v) max(0, n.l) per channel (world directions; 0 when n.l <= 0 or n.v <= 0).
Rgb brdfEvalCos(const Brdf& brdf, const dvec3& n, const dvec3& v, const dvec3& l);

// Split-sum DFG terms (Karis 2013) for height-correlated Smith GGX:
//   A = integral f/F (1 - (1 - v.h)^5) (n.l) dl,  B = integral f/F (1 - v.h)^5 (n.l) dl
// (so integral f (n.l) dl = F0 A + B for Schlick F), tabulated over
// (n.v, roughness) on a 64 x 64 grid (n.v = k/63, the first at 1e-3) by
// dfgIntegrate with 1024 points per node, built once on first use (~0.1 s),
// read bilinearly: within ~1e-3 of the integral between nodes.
struct Dfg {
    double a = 0.0, b = 0.0;
};
Dfg dfgLookup(double nDotV, double roughness);
// The same integral computed directly (no table) with `samples` VNDF points
// of an Owen-scrambled Sobol set: the oracle of the table.
Dfg dfgIntegrate(double nDotV, double roughness, int samples);

// ------------------------------------------------------------------ options
enum class IntegrateMethod { reference, uniform, cosine, brdf, env, mis, product, sh, prefiltered };
inline constexpr auto kIntegrateMethodNames = std::to_array<EnumName<IntegrateMethod>>({
    {IntegrateMethod::reference, "reference"},
    {IntegrateMethod::uniform, "uniform"},
    {IntegrateMethod::cosine, "cosine"},
    {IntegrateMethod::brdf, "brdf"},
    {IntegrateMethod::env, "env"},
    {IntegrateMethod::mis, "mis"},
    {IntegrateMethod::product, "product"},
    {IntegrateMethod::sh, "sh"},
    {IntegrateMethod::prefiltered, "prefiltered"},
});
inline constexpr auto kAllIntegrateMethods =
    listedValues<listedCount(kIntegrateMethodNames)>(kIntegrateMethodNames);
std::optional<IntegrateMethod> parseIntegrateMethod(std::string_view name);
const char* integrateMethodName(IntegrateMethod m);
bool isMonteCarlo(IntegrateMethod m);  // uniform, cosine, brdf, env, mis, product

enum class MisHeuristic { balance, power };
inline constexpr auto kMisHeuristicNames =
    std::to_array<EnumName<MisHeuristic>>({{MisHeuristic::balance, "balance"}, {MisHeuristic::power, "power"}});
std::optional<MisHeuristic> parseMisHeuristic(std::string_view name);
const char* misHeuristicName(MisHeuristic h);
// The MIS weight of a sample of one technique (Veach 1997, eqs. 9.4, 9.5):
// a = n_this pdf_this(l), b = n_other pdf_other(l); balance a / (a + b),
// power (beta = 2) a^2 / (a^2 + b^2). The two techniques' weights at one
// direction sum to 1. a + b > 0 is the caller's (a sample with pdf 0 is
// never weighted).
inline double misWeight(MisHeuristic h, double a, double b) {
    return h == MisHeuristic::power ? a * a / (a * a + b * b) : a / (a + b);
}

enum class SunMode { automatic, on, off };
inline constexpr auto kSunModeNames =
    std::to_array<EnumName<SunMode>>({{SunMode::automatic, "auto"}, {SunMode::on, "on"}, {SunMode::off, "off"}});
std::optional<SunMode> parseSunMode(std::string_view name);
const char* sunModeName(SunMode m);

struct SunOptions {
    // A texel is hot when its luminance exceeds `threshold` times the
    // probe's solid-angle-weighted mean luminance.
    double threshold = 100.0;
    // 8-connected clusters of hot texels whose directions all lie within
    // this angle of the cluster's centre become caps; wider clusters stay in
    // the probe (they are not a sun).
    double maxHalfAngleDeg = 3.0;
    int maxCaps = 8;  // the brightest clusters first
};

struct IntegrateOptions {
    IntegrateMethod method = IntegrateMethod::product;  // the lowest error at equal time on the bench probes
    int samples = 256;                 // MC: samples per query (>= 1)
    std::uint64_t seed = 1;
    SamplerKind sampler = SamplerKind::sobol;  // lower error at equal time in every bench case but a few
    // sobol: independently scrambled replicates R (the standard error has
    // R - 1 degrees of freedom: with 8, 2.0% of estimates fall beyond 3 of
    // their standard errors (Student t, 7 dof); with 32, 0.5%). [2, 64].
    int replicates = 8;
    MisHeuristic heuristic = MisHeuristic::power;
    SunMode sun = SunMode::automatic;
    int shOrder = 8;                   // sh: 0 .. kShMaxOrder
    int prefilteredSize = 0;           // prefiltered: cube face; 0 = chosen from the lobe width
    // Optional visibility V(query index, l) in [0, 1] of the probe in
    // direction l (file directions) from the query's point, multiplying the
    // integrand of the Monte Carlo methods (the reference renderer's shadow
    // rays; the probe stays the only light). Called once per sample with
    // f cos > 0, from worker threads (must be thread-safe). Only with a Monte
    // Carlo method and sun handling off (caps are integrated without samples).
    std::function<double(std::size_t, const dvec3&)> visibility;
    ExecOptions exec;
};
bool sunEnabled(const IntegrateOptions& opt);  // resolves automatic

// The reference's refinement of narrow lobes (see "reference" above): the
// lobe width in radians is 0 for lambert (never refined), 1 / sqrt(e + 1)
// for phong, 2.6 alpha (n.v) for ggx (the half width at half maximum of D
// in the reflected direction is ~2.6 alpha, squeezed by n.v out of the plane
// of incidence at grazing views).
inline constexpr double kReferenceSubPerWidth = 16.0;
inline constexpr int kReferenceMaxSub = 32;
inline constexpr double kReferenceCandidate = 1e-5;
double referenceLobeWidth(const Brdf& brdf, double nDotV);

// ------------------------------------------------------------------ probe
// A detected sun (or any small, very bright region) as a cap light: the
// cluster's texels, their energy kept exactly: solidAngle = sum of the
// texels' Omega, radiance = sum L Omega / solidAngle per channel, direction
// = the normalised luminance-weighted mean direction.
struct SunCap {
    dvec3 direction{0, 1, 0};
    double halfAngle = 0.0;      // radians: 1 - cos(halfAngle) = solidAngle / (2 pi)
    double solidAngle = 0.0;     // sr
    Rgb radiance{0, 0, 0};
    int texels = 0;
    double energyFraction = 0.0; // of the probe's total luminance * solid angle
};

// Lambertian irradiance from a cap of unit radiance, half-angle t, whose
// centre makes angle theta with n (cosTheta = n.d), the part below the
// horizon clipped: pi sin^2 t cos(theta) when the cap is wholly above,
// 0 when wholly below, Snyder's closed form in between.
double capIrradiance(double cosTheta, double halfAngle);

// A probe prepared for integration. It holds one cleaned copy of the image
// (non-finite values and texels without data set to 0: what every method
// integrates), not the image given; the
// tables each method needs (texel table, environment distribution, sun
// caps, SH, prefiltered maps) are built on first use, once, thread-safely,
// so a run computes only what its methods need. Copies share the tables.
class PreparedProbe {
public:
    static Result<PreparedProbe> create(const Image& img, Layout layout, const SunOptions& sun = {});
    Layout layout() const;
    int width() const;
    int height() const;
    // Detected caps (builds them on first call).
    const std::vector<SunCap>& suns() const;

    struct Impl;
    const std::shared_ptr<Impl>& impl() const { return impl_; }

private:
    std::shared_ptr<Impl> impl_;
};

// The brightest cap as a light, and the probe without it (for renderers
// that draw the sun as a directional light, docs/render.md "sun auto"):
// the cap's texels are replaced by `fill`, the solid-angle-weighted mean
// radiance of their surroundings (the texels, in no cap, within
// 2 (halfAngle + one texel's angular size) of the cap's centre), lowered per
// channel to the cap's dimmest texel where that is less (a red sunset sun
// in a blue sky), and the light carries what they held above it,
//   irradiance = sum over the cap's texels of (L - fill) Omega >= 0,
// so remainder + light holds the probe's energy exactly, per channel; it is
// the irradiance the light gives a surface facing it. Directions are file directions.
// nullopt when the probe has no cap (SunOptions: no isolated cluster of
// texels brighter than threshold x the mean within maxHalfAngle).
struct SunSplit {
    Image remainder;  // the cleaned probe (integrate's copy) with the cap's texels set to fill
    SunCap cap;
    Rgb fill{0, 0, 0};
    Rgb irradiance{0, 0, 0};
};
std::optional<SunSplit> splitSun(const PreparedProbe& probe);

// ------------------------------------------------------------------ queries
struct Query {
    dvec3 n{0, 1, 0};
    dvec3 v{0, 1, 0};
};
struct QueryResult {
    Rgb value{0, 0, 0};
    Rgb stderror{0, 0, 0};  // standard error estimate; 0 for deterministic methods, NaN when unknown
};
struct IntegrateRun {
    std::vector<QueryResult> results;  // one per query, in order
    double setupSeconds = 0.0;         // tables built for this run (0 when already built)
    double querySeconds = 0.0;         // the queries themselves (wall clock)
    std::vector<SunCap> suns;          // the caps used (empty when sun handling is off)
    std::string detail;                // e.g. "mis power, 128 brdf + 128 env, sobol x8 replicates"
};

// Integrates every query (threads over queries, and for reference over
// texel blocks of one query). Queries are normalised (normalizeDirection:
// any finite non-zero vector); a query with
// n.v <= 0 fails with "query K: view below the horizon (n.v = x)".
Result<IntegrateRun> integrate(const PreparedProbe& probe, const Brdf& brdf, const IntegrateOptions& opt,
                               const std::vector<Query>& queries);

}  // namespace ibl
