// The engine recipes of `ibl bake` (bake.h) and the encodings only bake uses
// (RGBD PNG, the EXT_lights_image_based document).
#include "ibl/bake.h"

#include <algorithm>
#include <cmath>
#include <iterator>

#include <nlohmann/json.hpp>

#include "color.h"

namespace ibl {

std::optional<BakeEngine> parseBakeEngine(std::string_view name) { return parseEnum(kBakeEngineNames, name); }
const char* bakeEngineName(BakeEngine e) { return enumName(kBakeEngineNames, e); }
const char* bakeProductName(BakeProductKind k) { return enumName(kBakeProductNames, k); }
std::string bakeEngineNameList() { return enumNameList(kBakeEngineNames, ", ", " or "); }

namespace {

constexpr BakeRecipeProduct kNone{BakeProductKind::skybox, "", FileFormat::exr, PixelFormat::rgba16f, Layout::vstrip, "", 0};
constexpr BakeRecipeProduct none(BakeProductKind k) {
    BakeRecipeProduct p = kNone;
    p.kind = k;
    return p;
}
using K = BakeProductKind;
using F = FileFormat;
using P = PixelFormat;

// One row per engine (docs/bake.md gives each choice's source).
constexpr BakeEngineRow kBakeEngines[] = {
    // Filament: cmgen --deploy writes <name>_skybox.ktx and <name>_ibl.ktx
    // (KTX 1 cube maps, GL face order) and sh.txt; the renderer's
    // perceptualRoughnessToLod (lod / (levels - 1) = p (2 - p)) over the
    // texture's levels; the DFG in its multiscatter form (DFV_Multiscatter).
    {BakeEngine::filament, "filament",
     "Filament: skybox.ktx and ibl.ktx (KTX 1, R11F_G11F_B10F, GL face order; ibl.ktx with the \"sh\" key "
     "KTX1Loader reads), sh.json (cmgen --sh-shader form), dfg.ktx (multiscatter, 128)",
     {K::skybox, "skybox.ktx", F::ktx, P::r11g11b10f, Layout::vstrip, "", 256},
     {K::specular, "ibl.ktx", F::ktx, P::r11g11b10f, Layout::vstrip, "", 256},
     none(K::irradiance),
     {K::sh, "sh.json", F::exr, P::rgba16f, Layout::vstrip, "", 0},
     {K::dfg, "dfg.ktx", F::ktx, P::rgba16f, Layout::latlong, "", 128},
     none(K::gltf), BakeLevels::full, MipMapping::filament, BakeShForm::filament, DfgChannels::multiscatter,
     DfgRowOrder::gltf,
     "Filament: cmgen --deploy outputs (skybox and ibl KTX, sh), perceptualRoughnessToLod = p (2 - p) of the last "
     "level, DFV_Multiscatter; KTX cube faces in GL order"},
    // three.js: PMREMGenerator prefilters the environment itself (a
    // prefiltered chain would be blurred again), so three gets the skybox
    // (KTX2Loader, RGBA16F) and the LightProbe SH; its BRDF is DFGApprox.
    {BakeEngine::three, "three",
     "three.js: skybox.ktx2 (KTX 2, RGBA16F cube for KTX2Loader; PMREMGenerator prefilters it), sh.json "
     "(LightProbe / SphericalHarmonics3.fromArray)",
     {K::skybox, "skybox.ktx2", F::ktx2, P::rgba16f, Layout::vstrip, "", 256},
     none(K::specular), none(K::irradiance),
     {K::sh, "sh.json", F::exr, P::rgba16f, Layout::vstrip, "", 0},
     none(K::dfg), none(K::gltf), BakeLevels::full, MipMapping::linear, BakeShForm::three, DfgChannels::scaleBias,
     DfgRowOrder::gltf,
     "three.js: scene.environment/background from a KTX2 cube (PMREMGenerator does the GGX prefiltering at load), "
     "LightProbe SH in three.js world axes (ours), DFGApprox in the shader (no table)"},
    // EXT_lights_image_based: specular faces per level as RGBD PNGs (4
    // channels), levels mapping roughness 0..1 evenly down to 16 x 16,
    // irradianceCoefficients; the DFG as the glTF Sample Viewer's lut_ggx.png.
    {BakeEngine::gltf, "gltf",
     "glTF EXT_lights_image_based: ibl.gltf (irradianceCoefficients, specularImages), specular_<level>_<face>.png "
     "(RGBD, levels down to 16 x 16, roughness linear), lut_ggx.png (16-bit DFG, glTF Sample Viewer rows)",
     none(K::skybox),
     {K::specular, "specular_%d_%s.png", F::png, P::rgbd, Layout::faces, "gltf", 256},
     none(K::irradiance), none(K::sh),
     {K::dfg, "lut_ggx.png", F::png16, P::rgba16f, Layout::latlong, "", 128},
     {K::gltf, "ibl.gltf", F::exr, P::rgba16f, Layout::vstrip, "", 0}, BakeLevels::downTo16, MipMapping::linear,
     BakeShForm::gltf, DfgChannels::scaleBias, DfgRowOrder::gltf,
     "glTF EXT_lights_image_based README: cube faces +X -X +Y -Y +Z -Z as separate images, 4-channel PNG = RGBD, "
     "mips map roughness 0..1 evenly, lowest mip ~16x16; irradianceCoefficients as Babylon.js reads them "
     "(sh_engines.h shToGltf); faces in the gltf preset (docs/conventions.md)"},
    // Unity: Skybox/Panoramic reads a latlong (the unity preset); a DDS cube
    // with mips imports as is; perceptualRoughnessToMipmapLevel over 6
    // steps; SH as the seven shader constants; the BRDF is analytic.
    {BakeEngine::unity, "unity",
     "Unity: skybox.exr (latlong, half, Skybox/Panoramic axes), specular.dds (RGBA16F cube, 7 levels, "
     "perceptualRoughnessToMipmapLevel), sh.json (unity_SHAr..unity_SHC)",
     {K::skybox, "skybox.exr", F::exrHalf, P::rgba16f, Layout::latlong, "unity", 1024},
     {K::specular, "specular.dds", F::dds, P::rgba16f, Layout::vstrip, "", 128},
     none(K::irradiance),
     {K::sh, "sh.json", F::exr, P::rgba16f, Layout::vstrip, "", 0},
     none(K::dfg), none(K::gltf), BakeLevels::unity7, MipMapping::unity, BakeShForm::unity, DfgChannels::scaleBias,
     DfgRowOrder::gltf,
     "Unity: Skybox-Panoramic.shader ToRadialCoords (unity preset), UnityImageBasedLighting.cginc "
     "perceptualRoughnessToMipmapLevel (6 LOD steps), SphericalHarmonicsL2 shader constants (ShadeSH9); DDS faces "
     "in D3D order"},
    // Ours: float EXR vstrips (OpenEXR envmap = cube), every product.
    {BakeEngine::generic, "generic",
     "generic: skybox.exr, specular.exr (multi-part, a part per level, roughness linear), irradiance.exr (vstrips, "
     "float), sh.json (ibl's basis, radiance), dfg.exr (A, B; first row roughness 0)",
     {K::skybox, "skybox.exr", F::exr, P::rgba16f, Layout::vstrip, "", 256},
     {K::specular, "specular.exr", F::exr, P::rgba16f, Layout::vstrip, "", 256},
     {K::irradiance, "irradiance.exr", F::exr, P::rgba16f, Layout::vstrip, "", 32},
     {K::sh, "sh.json", F::exr, P::rgba16f, Layout::vstrip, "", 0},
     {K::dfg, "dfg.exr", F::exr, P::rgba16f, Layout::latlong, "", 128},
     none(K::gltf), BakeLevels::full, MipMapping::linear, BakeShForm::ours, DfgChannels::scaleBias, DfgRowOrder::gltf,
     "ibl's conventions (CONVENTIONS.md): OpenEXR cube vstrips, level k of M at roughness k / (M - 1), SH in the "
     "real orthonormal +Y-up basis"},
};
static_assert([] {
    for (std::size_t k = 0; k < std::size(kBakeEngines); ++k)
        if (static_cast<std::size_t>(kBakeEngines[k].engine) != k) return false;
    return std::size(kBakeEngines) == kBakeEngineNames.size();
}(), "kBakeEngines: one row per BakeEngine, in the enum's order");

bool isPowerOfTwo(long long n) { return n >= 1 && (n & (n - 1)) == 0; }
int log2Exact(long long n) {
    int k = 0;
    while ((1LL << (k + 1)) <= n) ++k;
    return k;
}

int specularLevels(BakeLevels rule, long long n) {
    switch (rule) {
        case BakeLevels::full: return log2Exact(n) + 1;
        case BakeLevels::downTo16: return std::max(1, log2Exact(n) - 4 + 1);
        case BakeLevels::unity7: return 7;
    }
    return 1;
}

}  // namespace

const BakeEngineRow& bakeEngineRow(BakeEngine e) { return kBakeEngines[static_cast<int>(e)]; }

Result<std::vector<BakeProduct>> bakePlan(BakeEngine engine, const BakeOptions& opt) {
    const BakeEngineRow& row = bakeEngineRow(engine);
    std::vector<BakeProduct> plan;
    auto add = [&](const BakeRecipeProduct& r, long long override) -> Status {
        if (r.file[0] == '\0') return okStatus();
        BakeProduct p;
        p.kind = r.kind;
        p.file = r.file;
        p.format = r.format;
        p.pixelFormat = r.pixelFormat;
        p.rgbd = r.pixelFormat == PixelFormat::rgbd && r.format == FileFormat::png;
        p.layout = r.layout;
        p.convention = r.convention;
        p.size = override > 0 ? override : r.size;
        const std::string what = std::string(row.name) + " " + bakeProductName(r.kind);
        switch (r.kind) {
            case BakeProductKind::skybox:
            case BakeProductKind::irradiance:
                if (p.layout == Layout::latlong ? (p.size < 2 || p.size % 2 != 0) : !isPowerOfTwo(p.size))
                    return makeError(what + ": size " + std::to_string(p.size) +
                                     (p.layout == Layout::latlong ? " is not an even width >= 2"
                                                                  : " is not a power of two"));
                break;
            case BakeProductKind::specular: {
                if (!isPowerOfTwo(p.size))
                    return makeError(what + ": size " + std::to_string(p.size) + " is not a power of two");
                if (row.levels == BakeLevels::unity7 && p.size < 64)
                    return makeError(what + ": size " + std::to_string(p.size) +
                                     " is below 64 (Unity's 7 levels end at size / 64)");
                if (row.levels == BakeLevels::downTo16 && p.size < 16)
                    return makeError(what + ": size " + std::to_string(p.size) +
                                     " is below 16 (the extension's lowest mip, roughness 1, is ~16 x 16)");
                p.mipLevels = specularLevels(row.levels, p.size);
                p.mapping = row.mapping;
                for (int k = 0; k < p.mipLevels; ++k) p.roughness.push_back(mipRoughness(k, p.mipLevels, p.mapping));
                break;
            }
            case BakeProductKind::sh: p.shForm = row.shForm; break;
            case BakeProductKind::dfg:
                if (p.size < 2 || p.size > 1024)
                    return makeError(what + ": size " + std::to_string(p.size) + " is outside [2, 1024]");
                p.dfgChannels = row.dfgChannels;
                p.dfgRows = row.dfgRows;
                break;
            case BakeProductKind::gltf: p.shForm = row.shForm; break;
        }
        plan.push_back(std::move(p));
        return okStatus();
    };
    const std::pair<const BakeRecipeProduct*, long long> products[] = {
        {&row.skybox, opt.skyboxSize}, {&row.specular, opt.specularSize}, {&row.irradiance, opt.irradianceSize},
        {&row.sh, 0},  {&row.dfg, opt.dfgSize},          {&row.gltf, 0}};
    for (const auto& [r, size] : products)
        if (auto s = add(*r, size); !s) return s.error();
    return plan;
}

// ---------------------------------------------------------------- RGBD

namespace {
constexpr double kRgbdGamma = 2.2;  // Babylon's LinearEncodePowerApprox / GammaEncodePowerApprox
}

Image bakeRgbdEncode(const Image& linear, PackStats& stats) {
    Image out(linear.width, linear.height, 4);
    for (std::size_t k = 0; k < linear.pixelCount(); ++k) {
        const float* in = linear.pixels.data() + k * linear.channels;
        float* o = out.pixels.data() + k * 4;
        double c[3];
        for (int ch = 0; ch < 3; ++ch) {
            double v = in[ch];
            stats.totalAbs += std::abs(v);
            if (!(v >= 0)) {
                ++stats.negative;
                stats.removedAbs += std::abs(v);
                v = 0;
            } else if (v > kRgbdRange) {
                ++stats.overflow;
                stats.removedAbs += v - kRgbdRange;
                v = kRgbdRange;
            }
            c[ch] = v;
        }
        const double maxRgb = std::max({c[0], c[1], c[2], 1e-7});
        // D = k / 255 with k = floor(255 / maxRGB) in [1, 255]: the byte of alpha
        const double d = std::clamp(std::floor(std::max(kRgbdRange / maxRgb, 1.0)), 1.0, 255.0) / 255.0;
        for (int ch = 0; ch < 3; ++ch)
            o[ch] = static_cast<float>(std::pow(std::min(1.0, c[ch] * d), 1.0 / kRgbdGamma));
        o[3] = static_cast<float>(d);
    }
    return out;
}

Image bakeRgbdDecode(const Image& rgbd) {
    Image out(rgbd.width, rgbd.height, 3);
    for (std::size_t k = 0; k < rgbd.pixelCount(); ++k) {
        const float* in = rgbd.pixels.data() + k * rgbd.channels;
        const double a = rgbd.channels == 4 ? in[3] : 1.0;
        for (int ch = 0; ch < 3; ++ch)
            out.pixels[k * 3 + ch] = a > 0 ? static_cast<float>(std::pow(double(in[ch]), kRgbdGamma) / a) : 0.0f;
    }
    return out;
}

WriteOptions bakeRgbdWriteOptions() {
    WriteOptions w;
    w.format = FileFormat::png;
    w.displayColorspace = detail::sceneLinearColorspace();  // no display transform: the bytes are the code
    return w;
}

// ---------------------------------------------------------------- glTF

std::string bakeGltfJson(const BakeProduct& specular, const std::array<Rgb, 9>& g, const std::string& lightName) {
    using nlohmann::ordered_json;
    ordered_json j;
    j["asset"] = {{"version", "2.0"}, {"generator", "ibl bake"}};
    j["extensionsUsed"] = {"EXT_lights_image_based"};
    ordered_json images = ordered_json::array(), levels = ordered_json::array();
    for (int k = 0; k < specular.mipLevels; ++k) {
        ordered_json faces = ordered_json::array();
        for (int f = 0; f < 6; ++f) {
            std::string uri = mipLevelPath(specular.file, k);
            const std::size_t at = uri.find("%s");
            if (at != std::string::npos) uri.replace(at, 2, cubeFaceName(f));
            faces.push_back(images.size());
            images.push_back({{"uri", uri}, {"mimeType", "image/png"}});
        }
        levels.push_back(faces);
    }
    ordered_json coefficients = ordered_json::array();
    for (const Rgb& c : g) coefficients.push_back({c[0], c[1], c[2]});
    ordered_json light;
    light["name"] = lightName;
    light["rotation"] = {0.0, 0.0, 0.0, 1.0};
    light["intensity"] = 1.0;
    light["irradianceCoefficients"] = coefficients;
    light["specularImageSize"] = specular.size;
    light["specularImages"] = levels;
    j["extensions"]["EXT_lights_image_based"]["lights"] = ordered_json::array({light});
    j["images"] = images;
    j["scenes"] = ordered_json::array({{{"nodes", ordered_json::array()},
                                        {"extensions", {{"EXT_lights_image_based", {{"light", 0}}}}}}});
    j["scene"] = 0;
    return j.dump(2) + "\n";
}

}  // namespace ibl
