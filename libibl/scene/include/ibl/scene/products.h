// The product plan: the maps a scene's materials read, derived from the
// materials (never all at once), and computed through the library's public
// API (ibl::ibl). The GL front end uploads and samples them; it computes
// none of them.
//
// Common principles
//   * Every product is in the probe's FILE directions (no resampling for
//     rotations or conventions: a renderer looks up fileFromWorld * w), except
//     the sphere map, which is made for the camera (its directions are the
//     eye frame of GL_SPHERE_MAP, see sphereMapWorldFromFile).
//   * Cube products are vstrip images (CONVENTIONS.md face order); the GGX
//     chain is one vstrip per level, level k of M at perceptual roughness
//     k / (M - 1) (MipMapping::linear, the glTF convention).
//   * Sizes follow the kernel (docs/render.md, "Products"): a filtered cube's
//     texel is at most a third of its kernel's angular width, so bilinear
//     reconstruction adds under ~0.1% to the filter's own error.
//   * Products are keyed: materials that read the same map share it; the
//     plan lists each once with the materials that read it.
#pragma once
#include <optional>
#include <string>
#include <vector>

#include "ibl/dfg.h"
#include "ibl/error.h"
#include "ibl/exec.h"
#include "ibl/filter.h"
#include "ibl/image.h"
#include "ibl/layout.h"
#include "ibl/orient.h"
#include "ibl/sh.h"
#include "ibl/scene/scene.h"

namespace ibl::scene {

enum class ProductKind {
    radianceCube,    // the probe converted to a cube (mirror, background "probe")
    radianceChain,   // the same with its mip chain (the library's pyramid of it) (pbr "fis")
    sphereMap,       // mirror-ball map for the camera (spheremap)
    filteredCube,    // phong / gauss / ggx prefiltered cube (glossy, background "blurred")
    chromeCube,      // the chrome kernel's map (chrome)
    ggxChain,        // GGX mip chain (pbr specular)
    irradianceCube,  // the irradiance filter (diffuse "map")
    irradianceSh,    // SH irradiance: order <= 2 as coefficients (shader form), higher baked to a cube
    dfg,             // the DFG table (pbr)
};
const char* productKindName(ProductKind k);

struct ProductKey {
    ProductKind kind = ProductKind::radianceCube;
    FilterKernel kernel = FilterKernel::ggx;  // filteredCube
    double parameter = 0.0;                   // filteredCube: exponent, sharpness or roughness
    int shOrder = 2;                          // irradianceSh
    bool operator==(const ProductKey& o) const {
        return kind == o.kind && kernel == o.kernel && parameter == o.parameter && shOrder == o.shOrder;
    }
};

struct PlannedProduct {
    ProductKey key;
    int size = 0;   // cube face edge, sphere-map width, table size, chain level-0 face; 0 for SH coefficients
    int levels = 1; // ggxChain, radianceChain
    std::vector<std::string> readers;  // materials (and "background") that read it
    std::string label() const;         // "filtered cube ggx p=0.3 64^2", for --json and metadata
};

struct ProductPlan {
    std::vector<PlannedProduct> products;
    int find(const ProductKey& key) const;  // index or -1
};

// What a probe of `probeSize` (its layout and width x height) gives the plan
// for sizes: the mirror cube keeps the probe's resolution
// (defaultSizeParameter, at most 1024).
struct ProbeShape {
    Layout layout = Layout::latlong;
    int width = 0, height = 0;
};

// The plan of a scene: one product per distinct map its materials and
// background read. meshMaterialsUsed: some object draws a mesh with its own
// glTF materials (they read the pbr products).
ProductPlan planProducts(const Scene& scene, const ProbeShape& probe, bool meshMaterialsUsed);

struct Product {
    PlannedProduct plan;
    std::vector<Image> levels;  // cube maps: vstrip images (one, or the chain's levels); sphereMap: one image
    ShRgb sh;                   // irradianceSh: radiance coefficients (order plan.key.shOrder)
    std::array<Rgb, 9> shShader{};  // irradianceSh order <= 2: shToShader(irradiance = true)
    DfgTable dfg;               // dfg
    double seconds = 0.0;       // time to compute it
};

struct Products {
    std::vector<Product> items;  // in plan order
    const Product* find(const ProductKey& key) const;
};

// The eye frame of the sphere map: its file direction d (CONVENTIONS.md
// sphere layout, camera looking along +Z) is world direction
// worldFromEye * diag(-1, 1, -1) * d, where worldFromEye is the camera's
// rotation (GL eye space looks along -Z, x right, y up).
dmat3 sphereMapWorldFromFile(const Camera& camera);

// Computes every product of the plan from the probe (file directions;
// worldFromFile only enters the sphere map, which is resampled for the
// camera anyway). progress covers the whole plan.
// withoutSun: when the scene draws the probe's sun as a light ("sun":
// "auto"), the probe without it (splitSun's remainder, same layout and
// size): the maps of materials with a direct term (filtered cubes, the GGX
// and radiance chains, irradiance) are made from it, so the sun is not
// counted twice; the radiance cube, sphere map and chrome map (mirror-like
// materials, the background) keep the whole probe.
Result<Products> computeProducts(const ProductPlan& plan, const Image& probe, Layout layout,
                                 const dmat3& worldFromFile, const Camera& camera, const ExecOptions& exec,
                                 const Image* withoutSun = nullptr);

}  // namespace ibl::scene
