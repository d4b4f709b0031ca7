// `ibl bake`: everything a renderer needs for one probe, per engine. Each
// engine's recipe is data (kBakeEngines, one row per engine) and bakePlan()
// turns a row and the size options into the list of products, each with
// every parameter its writer needs; the CLI executes the plan with the
// library's converters, filters, SH and DFG calls and the one output path.
// docs/bake.md has each engine's reasons (the engine's own source or spec).
//
// Products:
//   skybox     the probe as a cube (or latlong) map at `size`, no filtering
//              beyond conversion (convert.h).
//   specular   a GGX mip chain (filter.h filterMipChain): level k of size
//              size >> k and roughness mipRoughness(k, mipLevels, mapping).
//   irradiance a Lambertian irradiance cube (filter.h, kernel irradiance).
//   sh         order-2 SH in the engine's form (sh_engines.h, sh.h).
//   dfg        the split-sum DFG table (dfg.h) in the engine's channels/rows.
//   gltf       the EXT_lights_image_based glTF document (bakeGltfJson).
// File names are relative to the output folder; a specular product written
// one file per level and face has "%d" (level) and "%s" (px nx py ny pz nz)
// in its name (io.h writeProbeMips).
#pragma once
#include <array>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "ibl/dfg.h"
#include "ibl/enum_names.h"
#include "ibl/error.h"
#include "ibl/filter.h"
#include "ibl/image.h"
#include "ibl/io.h"
#include "ibl/layout.h"
#include "ibl/pixel_format.h"
#include "ibl/sh.h"

namespace ibl {

enum class BakeEngine { filament, three, gltf, unity, generic };
inline constexpr auto kBakeEngineNames = std::to_array<EnumName<BakeEngine>>({
    {BakeEngine::filament, "filament"},
    {BakeEngine::three, "three"},
    {BakeEngine::gltf, "gltf"},
    {BakeEngine::unity, "unity"},
    {BakeEngine::generic, "generic"},
});
std::optional<BakeEngine> parseBakeEngine(std::string_view name);
const char* bakeEngineName(BakeEngine e);

enum class BakeProductKind { skybox, specular, irradiance, sh, dfg, gltf };
inline constexpr auto kBakeProductNames = std::to_array<EnumName<BakeProductKind>>({
    {BakeProductKind::skybox, "skybox"},
    {BakeProductKind::specular, "specular"},
    {BakeProductKind::irradiance, "irradiance"},
    {BakeProductKind::sh, "sh"},
    {BakeProductKind::dfg, "dfg"},
    {BakeProductKind::gltf, "gltf"},
});
const char* bakeProductName(BakeProductKind k);

// The SH forms of sh.h / sh_engines.h.
enum class BakeShForm { ours, filament, three, unity, gltf };

// How the number of specular levels follows from the face size N.
enum class BakeLevels {
    full,      // 1 + log2 N, down to 1 x 1
    downTo16,  // down to 16 x 16: 1 + log2(N / 16) (at least 1)
    unity7,    // 7 (UNITY_SPECCUBE_LOD_STEPS 6 + 1); N >= 64
};

// One engine's recipe: a row per product; a product with file "" is not made.
struct BakeRecipeProduct {
    BakeProductKind kind;
    const char* file;        // relative name ("" = the engine has no such product)
    FileFormat format;
    PixelFormat pixelFormat;  // GPU containers; rgbd: RGBD-encoded PNG (bakeRgbdEncode)
    Layout layout;
    const char* convention;  // orient.h preset the file is laid out for, "" ours / the container's
    long long size;          // default: face size, latlong width, DFG table size
};
struct BakeEngineRow {
    BakeEngine engine;
    const char* name;
    const char* summary;      // one line for --help and the manifest
    BakeRecipeProduct skybox, specular, irradiance, sh, dfg, gltf;
    BakeLevels levels;
    MipMapping mapping;
    BakeShForm shForm;
    DfgChannels dfgChannels;
    DfgRowOrder dfgRows;
    const char* reason;       // the engine's source for the choices (manifest "conventions")
};
const BakeEngineRow& bakeEngineRow(BakeEngine e);
std::string bakeEngineNameList();  // "filament, three, gltf, unity or generic"

// Size overrides (0: the engine's default).
struct BakeOptions {
    long long specularSize = 0;  // face size of specular level 0 (a power of two)
    long long skyboxSize = 0;    // skybox face size (latlong: width)
    long long irradianceSize = 0;
    int dfgSize = 0;
};

struct BakeProduct {
    BakeProductKind kind = BakeProductKind::skybox;
    std::string file;
    FileFormat format = FileFormat::exr;
    PixelFormat pixelFormat = PixelFormat::rgba16f;
    bool rgbd = false;            // PNG texels RGBD-encoded (bakeRgbdEncode)
    Layout layout = Layout::vstrip;
    std::string convention;       // "" = ours (or the container's own face order)
    long long size = 0;
    int mipLevels = 0;            // specular
    MipMapping mapping = MipMapping::linear;
    std::vector<double> roughness;  // specular: per level
    BakeShForm shForm = BakeShForm::ours;
    DfgChannels dfgChannels = DfgChannels::scaleBias;
    DfgRowOrder dfgRows = DfgRowOrder::gltf;
};

// The products of `engine` with `opt`'s sizes, in the order they are made
// (the gltf document last but one, before the manifest the CLI writes).
// Errors: a size that is not a power of two >= 1 for cube maps (>= 64 for
// unity's 7 levels, >= 16 for gltf), a latlong width that is not even, a
// DFG size outside [2, 1024].
Result<std::vector<BakeProduct>> bakePlan(BakeEngine engine, const BakeOptions& opt = {});

// Babylon.js' RGBD (the EXT_lights_image_based PNG encoding; Babylon's
// rgbdEncode / rgbdDecode shaders, helperFunctions.fx toRGBD / fromRGBD):
//   D = clamp(floor(max(255 / maxRGB, 1)) / 255, 0, 1),
//   stored rgb = (color D)^(1 / 2.2), alpha = D;
//   decoded color = stored^2.2 / alpha.
// Input linear RGB(A) (alpha ignored); output 4 channels in [0, 1]
// (values above 255 are clamped: counted in stats, with the |value| lost;
// negatives clamped to 0 and counted). Written as an 8-bit PNG with
// bakeRgbdWriteOptions the file holds round(255 x) of these exactly.
Image bakeRgbdEncode(const Image& linear, PackStats& stats);
Image bakeRgbdDecode(const Image& rgbd);  // the inverse of the bytes' values (for tests)
// WriteOptions for an RGBD PNG: no display transform (the values are
// written as they are, round(255 x)), no exposure.
WriteOptions bakeRgbdWriteOptions();

// The glTF document: asset 2.0, extensionsUsed, the images (uri = the
// specular product's file names, level-major, faces in the extension's order
// +X -X +Y -Y +Z -Z), one light with intensity 1, rotation identity,
// irradianceCoefficients (shToGltf) and specularImageSize, and scene 0
// referencing it.
std::string bakeGltfJson(const BakeProduct& specular, const std::array<Rgb, 9>& irradianceCoefficients,
                         const std::string& lightName);

}  // namespace ibl
