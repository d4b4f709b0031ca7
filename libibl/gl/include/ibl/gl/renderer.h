// The GL front end's renderer: draws a scene's objects with their materials
// and its background, lit by the products the library computed
// (ibl/scene/products.h), to a float image.
//
// Common principles
//   * Pixel (i, j): column i from the left, row j from the top (the scene
//     file's definition); its value is the box average of radiance over the
//     pixel, taken as the mean of S x S supersamples on a regular grid
//     (S = image.samples), resolved on the GPU and read back as float.
//   * Radiance is linear, in the probe's units times 2^probe.exposure.
//   * The renderer draws; it computes no map. Each material's GLSL (in
//     libibl/gl/shaders/mat_*.glsl) states the formula it evaluates.
//   * Only the programs and products the scene uses are built and uploaded.
//   * Lights (scene "lights") add their direct term in the objects pass;
//     shadows: maps are drawn per frame from the light, planar shadows and
//     shadow volumes mask a light's own target through the stencil buffer
//     (docs/render.md "Lights and shadows"). Transparent objects (opacity
//     < 1) come after the opaque ones and the background, sorted back to
//     front or order-independent.
//   * Errors: every pass checks GL errors (Context::checkErrors); the first
//     one fails the call with a message naming the pass.
#pragma once
#include <memory>
#include <string>
#include <vector>

#include <glm/mat3x3.hpp>
#include <glm/mat4x4.hpp>

#include "ibl/error.h"
#include "ibl/gl/context.h"
#include "ibl/image.h"
#include "ibl/scene/mesh.h"
#include "ibl/scene/products.h"
#include "ibl/scene/scene.h"

namespace ibl::gl {

struct DrawItem {
    const scene::Mesh* mesh = nullptr;
    glm::dmat4 worldFromObject{1.0};
    const scene::Material* material = nullptr;  // null: the mesh's own (glTF) materials
    bool cullBackFaces = true;                   // closed shapes; planes and double-sided meshes: false
    bool castShadow = true;                      // the object's "cast_shadow"
    bool receiverPlane = false;                  // a "plane" object: receives planar shadows
    // A light map (baked irradiance E over the mesh's atlas, ibl/scene/
    // lightmap.h; square): the object is drawn Lo = albedo E(uv1) / pi
    // (material "diffuse"), the probe and the lights being in the map.
    const Image* lightmap = nullptr;
};

struct RenderSetup {
    scene::Camera camera;
    int width = 512, height = 512, samples = 1;
    scene::Background background;
    glm::dmat3 fileFromWorld{1.0};  // transpose of the probe's worldFromFile
    double probeScale = 1.0;        // 2^probe.exposure
    bool aovs = false;              // also resolve and read normal, depth and mask
    std::vector<scene::Light> lights;  // at most scene::kMaxLights
    scene::TransparencyMode transparency = scene::TransparencyMode::sorted;
    bool showVolumes = false;       // draw the shadow volumes as a wireframe (finite length) over the image
    bool lightmapNearest = false;   // read light maps with GL_NEAREST (the unfiltered map, for figures)
};

struct Frame {
    Image color;   // RGBA: linear radiance; alpha 1 except where a transparent background shows (coverage)
    Image normal;  // aovs: world normal, averaged over the covered samples (0 where none)
    Image depth;   // aovs: distance along the view axis, averaged over the covered samples (0 where none), R=G=B
    Image mask;    // aovs: covered fraction of the pixel, R=G=B
};

class Renderer {
public:
    // Compiles the programs the items' materials need, uploads the meshes
    // and the products. The context must stay current on this thread.
    static Result<std::unique_ptr<Renderer>> create(Context& ctx, const RenderSetup& setup,
                                                    const scene::Products& products, std::vector<DrawItem> items);
    ~Renderer();
    Renderer(const Renderer&) = delete;
    Renderer& operator=(const Renderer&) = delete;

    // Draws one frame and reads it back (blocks until the GPU is done).
    Result<Frame> render();

    std::size_t triangles() const;
    double uploadSeconds() const;
    // The passes the last frame drew, in order ("objects", "shadow map
    // light 0 1024^2", "shadow volume light 1 (N triangles)", "background",
    // "transparent sorted (2 objects)", "resolve", ...): what a scene does
    // not ask for is not drawn.
    const std::vector<std::string>& passes() const;

    struct Impl;

private:
    Renderer() = default;
    std::unique_ptr<Impl> impl_;
};

// Reads a cube product (a vstrip image in file directions, uploaded exactly
// as the renderer uploads cube products) through GL at world directions,
// with fileFromWorld identity: GL_NEAREST or GL_LINEAR (seamless). For the
// test that pins GL's cube-face conventions against the library's.
Result<std::vector<glm::vec3>> sampleCube(Context& ctx, const Image& vstrip, const std::vector<glm::vec3>& dirs,
                                          bool nearest);

}  // namespace ibl::gl
