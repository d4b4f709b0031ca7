// The CPU reference renderer of `ibl render --reference`: the scene the GL
// front end draws, rendered as ground truth.
//
// The model is the GL front end's, with every approximation it makes
// replaced by the integral it stands for:
//   * Pixels: the same camera (glm::lookAt + perspective of the scene's
//     camera, pixel (0, 0) top-left) and the same pixel definition: the box
//     average over the pixel of samples x samples regular supersamples at
//     ((x + (i + 1/2) / S), (y + (j + 1/2) / S)).
//   * Visibility: camera rays against the scene's triangles through Embree 3
//     (Debian's libembree-dev: its BVH, not a home-made one), the exact
//     sphere for shapes the GL ray-casts (mesh.h analyticSphere with a
//     uniform scale: Embree's sphere primitive, then the hit refined in double
//     with the GL's formula). Shading normals are the vertex normals
//     interpolated with the hit's barycentrics, flipped on back faces (the
//     GL's gl_FrontFacing rule); the probe is the incident radiance, with no
//     occlusion and no recursion (as integrate.h).
//   * Materials (n the shading normal, v towards the eye, r = 2 (n.v) n - v,
//     L the probe after rotate/convention/exposure; "MC" marks the integrals
//     computed with integrate.h's method, the others are deterministic):
//       mirror, spheremap  tint L(r), L the probe's bilinear reconstruction
//                          (convert.h sampleBilinear): the exact reflection
//                          the cube map and the sphere map approximate
//       glossy phong e     tint P_e(r) (CONVENTIONS "Integrals"); for e >= 1
//                          MC as integrate.h's phong of exponent e - 1 at
//                          n = v = r (its f cos is then exactly the P_e
//                          weight (e+1)/(2 pi) (r.l)^e); e < 1: the quadrature
//       glossy gauss, ggx  tint G_k(r), tint S_p(r): filter.h's reference
//                          quadrature (FilterReference) over the pyramid
//                          level with texels <= 1/16 of the kernel's width
//       chrome             tint times the chrome kernel's reference quadrature
//                          (its lights' gauss blur plus the horizon gradient)
//       diffuse            albedo E(n)/pi, MC (lambert, albedo 1)
//       pbr                the GL's energy split with each term exact:
//                          spec = integral L f_ggx(F0) (n.l) dl, MC (not the
//                          split sum); E(n)/pi MC; A, B = dfgIntegrate (ibl/
//                          dfg.h quadrature, not the table); then as the
//                          shader: FssEss = F0 A + B; multiscatter:
//                          Lo = spec + (Fms Ems + c_diff (1 - FssEss - Fms Ems)) E/pi,
//                          off: Lo = spec + c_diff (1 - FssEss) E/pi;
//                          glTF textures sampled bilinearly (repeat) at the
//                          hit's uv, level 0 (the GL uses mipmaps)
//       flat               color
//     With Options::occlusion the MC integrals see the probe only where a
//     shadow ray escapes the scene.
//     n.v below 1e-4 (interpolated normals at silhouettes) is bent towards v
//     to 1e-4, the clamp of the GL's pbr shader.
//   * Background: probe L(d) (bilinear), blurred S_p(d) (the same quadrature), colour,
//     transparent (alpha = covered fraction, colour premultiplied as the GL's).
//
// Error: every MC integral returns its standard error (integrate.h, Sobol
// with 32 replicates: 31 degrees of freedom, so 3 standard errors cover
// 99.5% of a t distribution, where integrate.h's default 8 cover 98%); a
// pixel's is sqrt(sum over its supersamples and integrals of (weight se)^2)
// / S^2. With targetError > 0, pixels whose relative standard error (the
// largest over channels with a value above 1e-6 of the pixel's largest)
// exceeds it get further rounds of twice the samples of the last, each
// combined with the earlier ones by sample count, up to maxSamples per
// integral. The deterministic terms have error 0 (to their quadrature).
//
// Threads over 16 x 16 tiles; a tile's integrals are seeded from (seed,
// tile, round, group), so the image is the same for a seed whatever the
// thread count.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include <glm/mat3x3.hpp>
#include <glm/mat4x4.hpp>

#include "ibl/error.h"
#include "ibl/exec.h"
#include "ibl/image.h"
#include "ibl/integrate.h"
#include "ibl/layout.h"
#include "ibl/scene/mesh.h"
#include "ibl/scene/scene.h"

namespace ibl::reference {

struct Object {
    const scene::Mesh* mesh = nullptr;
    glm::dmat4 worldFromObject{1.0};
    const scene::Material* material = nullptr;  // null: the mesh's own (glTF) materials
};

struct Setup {
    scene::Camera camera;
    int width = 512, height = 512, samples = 1;  // samples per pixel per axis
    scene::Background background;
    glm::dmat3 fileFromWorld{1.0};  // probe file directions from world
    double probeScale = 1.0;        // 2^probe.exposure
};

struct Options {
    IntegrateMethod method = IntegrateMethod::mis;  // reference, or a Monte Carlo method
    int samples = 256;            // MC samples per integral in the first round (>= 1)
    double targetError = 0.0;     // relative standard error per pixel; 0 = one round
    int maxSamples = 1 << 16;     // per integral, over all rounds
    std::uint64_t seed = 1;
    SunMode sun = SunMode::automatic;
    // Visibility of the probe: every Monte Carlo sample of a pixel's
    // integrals casts a shadow ray against the scene (Embree rtcOccluded1)
    // from the hit point (offset 1e-4 max(1, |P|) along the shading normal),
    // so objects shadow themselves and each other. Off (the default) is the
    // GL's model, so the default reference differs from the GL by the GL's
    // approximations alone. Needs a Monte Carlo method; sun caps are turned
    // off (their light is then sampled). The Monte Carlo integrals
    // (diffuse, pbr, glossy phong) are occluded; the deterministic terms
    // (mirror, the glossy quadratures, chrome, background) are not.
    bool occlusion = false;
    ExecOptions exec;             // threads; progress as the done fraction of pixels
};

struct Stats {
    double seconds = 0.0;         // the whole render (tables included)
    double setupSeconds = 0.0;    // Embree scene, probe tables
    long long rays = 0;           // camera rays
    long long integrals = 0;      // MC integral evaluations (queries, over all rounds)
    long long mcSamples = 0;      // their samples
    int rounds = 1;               // most rounds any pixel took
    long long pixelsOverTarget = 0;  // pixels still above targetError at maxSamples
    double maxRelError = 0.0;     // the largest pixel relative standard error
    double meanRelError = 0.0;    // over pixels with a non-zero value
    std::string detail;           // e.g. "mis power, sobol; embree 3.13.5"
};

struct Frame {
    Image color;     // RGBA, linear radiance; alpha 1 but where a transparent background shows
    Image stderror;  // RGB, the standard error of each pixel's colour (0 where deterministic)
    Stats stats;
};

// Renders the objects of a scene against `probe` (layout `layout`, file
// directions; the scale and rotation come from Setup). Errors: one line
// (Embree's, the probe's, or a material's parameters).
Result<Frame> render(const Setup& setup, const Image& probe, Layout layout, const std::vector<Object>& objects,
                     const Options& opt);

// ---------------------------------------------------------------- light maps
// Baking a light map (docs/render.md "Light maps"): at each texel of the
// target object's atlas (ibl/scene/lightmap.h), its world point p and
// normal n, the irradiance
//   E(p, n) = integral L(w) V(p, w) max(0, n.w) dw + sum over lights of E_l V_l(p) max(0, n.l)
// (V: a shadow ray from p, offset 1e-4 max(1, |p|) along n, against every
// object's triangles and exact spheres; E_l the light's irradiance at p, its
// spot cone and 1/d^2 included, lights.glsl's formulas). The probe integral is
// integrate.h's Monte Carlo estimate (lambert, albedo 1, times pi) with that
// visibility and its standard error; the lights' terms are exact. Texels no
// triangle covers are filled from their neighbours (dilateLightmap, 2 x the
// gutter rings). Threads over texels; the same image for a seed at any
// thread count.
struct LightmapOptions {
    int size = 64;                                 // texels per side
    IntegrateMethod method = IntegrateMethod::mis; // a Monte Carlo method
    int samples = 1024;                            // per texel
    std::uint64_t seed = 1;
    ExecOptions exec;
};
struct Lightmap {
    Image irradiance;  // RGB E, linear, dilated
    Image stderror;    // RGB, the standard error of E (0 in dilated texels)
    int charts = 0;
    int texels = 0;    // covered texels
    double seconds = 0.0;
};
Result<Lightmap> bakeLightmap(const Setup& setup, const Image& probe, Layout layout, const std::vector<Object>& objects,
                              const std::vector<scene::Light>& lights, std::size_t target, const LightmapOptions& opt);

// The camera ray through image point (px, py) (pixels, from the top-left
// corner): unit direction in world space; the origin is camera.position.
glm::dvec3 cameraRay(const scene::Camera& camera, int width, int height, double px, double py);

}  // namespace ibl::reference
