// The product plan and its computation (products.h).
#include "ibl/scene/products.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

#include <glm/geometric.hpp>

#include "ibl/convert.h"
#include "ibl/sh.h"
#include "parallel.h"
#include "sampler.h"

namespace ibl::scene {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr int kMinCube = 16;
constexpr int kMaxMirrorCube = 1024;
constexpr int kChainBaseMax = 256;
constexpr int kRadianceChainBaseMax = 512;  // FIS: level 0 of the radiance chain
constexpr int kChainLevelsMax = 6;  // 256 .. 8: roughness 1 on 8^2 faces (its lobe is ~2.6 rad wide)
constexpr int kIrradianceCube = 32;
constexpr int kShBakeCube = 64;
constexpr int kDfgSize = 64;

int nextPow2(int n) {
    int p = 1;
    while (p < n) p *= 2;
    return p;
}

// A cube face whose texel (2 / N rad at the face centre, the largest) is at
// most a third of the kernel's angular width w: N >= 6 / w.
int filteredCubeSize(double widthRad, int mirrorSize) {
    const int n = nextPow2(static_cast<int>(std::ceil(6.0 / std::max(widthRad, 1e-6))));
    return std::clamp(n, kMinCube, std::max(kMinCube, mirrorSize));
}

FilterOptions filterOptionsOf(const ProductKey& k) {
    FilterOptions o;
    switch (k.kind) {
        case ProductKind::filteredCube:
            o.kernel = k.kernel;
            if (k.kernel == FilterKernel::phong) o.exponent = k.parameter;
            if (k.kernel == FilterKernel::gauss) o.sharpness = k.parameter;
            if (k.kernel == FilterKernel::ggx) o.roughness = k.parameter;
            break;
        case ProductKind::chromeCube:
            o.kernel = FilterKernel::chrome;
            o.sharpness = kChromeSharpness;
            break;
        case ProductKind::ggxChain: o.kernel = FilterKernel::ggx; break;
        case ProductKind::irradianceCube: o.kernel = FilterKernel::irradiance; break;
        case ProductKind::radianceCube:
        case ProductKind::radianceChain:
        case ProductKind::sphereMap:
        case ProductKind::irradianceSh:
        case ProductKind::dfg: break;
    }
    return o;
}

}  // namespace

const char* productKindName(ProductKind k) {
    switch (k) {
        case ProductKind::radianceCube: return "radiance cube";
        case ProductKind::radianceChain: return "radiance chain";
        case ProductKind::sphereMap: return "sphere map";
        case ProductKind::filteredCube: return "filtered cube";
        case ProductKind::chromeCube: return "chrome cube";
        case ProductKind::ggxChain: return "ggx chain";
        case ProductKind::irradianceCube: return "irradiance cube";
        case ProductKind::irradianceSh: return "irradiance sh";
        case ProductKind::dfg: return "dfg table";
    }
    return "?";
}

std::string PlannedProduct::label() const {
    std::string s = productKindName(key.kind);
    switch (key.kind) {
        case ProductKind::filteredCube:
            s += std::string(" ") + filterKernelName(key.kernel) + " " + filterParameterText(filterOptionsOf(key));
            break;
        case ProductKind::irradianceSh: s += " order " + std::to_string(key.shOrder); break;
        case ProductKind::ggxChain:
        case ProductKind::radianceChain: s += " " + std::to_string(levels) + " levels"; break;
        case ProductKind::radianceCube:
        case ProductKind::sphereMap:
        case ProductKind::chromeCube:
        case ProductKind::irradianceCube:
        case ProductKind::dfg: break;
    }
    if (size > 0) s += " " + std::to_string(size) + "^2";
    return s;
}

int ProductPlan::find(const ProductKey& key) const {
    for (std::size_t k = 0; k < products.size(); ++k)
        if (products[k].key == key) return static_cast<int>(k);
    return -1;
}

const Product* Products::find(const ProductKey& key) const {
    for (const Product& p : items)
        if (p.plan.key == key) return &p;
    return nullptr;
}

ProductPlan planProducts(const Scene& scene, const ProbeShape& probe, bool meshMaterialsUsed) {
    ProductPlan plan;
    const int mirror = std::clamp(
        static_cast<int>(defaultSizeParameter(probe.layout, probe.width, probe.height, Layout::vstrip)), kMinCube,
        kMaxMirrorCube);
    auto add = [&](ProductKey key, int size, int levels, const std::string& reader) {
        int k = plan.find(key);
        if (k < 0) {
            PlannedProduct p;
            p.key = key;
            p.size = size;
            p.levels = levels;
            plan.products.push_back(p);
            k = static_cast<int>(plan.products.size()) - 1;
        }
        auto& r = plan.products[k].readers;
        if (std::find(r.begin(), r.end(), reader) == r.end()) r.push_back(reader);
    };
    auto addFiltered = [&](FilterKernel kernel, double parameter, const std::string& reader) {
        ProductKey key{ProductKind::filteredCube, kernel, parameter, 0};
        add(key, filteredCubeSize(filterKernelWidthRad(filterOptionsOf(key)), mirror), 1, reader);
    };
    auto addPbr = [&](PbrSpecular specular, const std::string& reader) {
        if (specular == PbrSpecular::fis) {
            const int base = std::min(mirror, kRadianceChainBaseMax);
            add({ProductKind::radianceChain}, base, maxMipLevels(Layout::vstrip, base), reader);
        } else {
            const int base = std::min(mirror, kChainBaseMax);
            add({ProductKind::ggxChain, FilterKernel::ggx, 0, 0}, base,
                std::min(kChainLevelsMax, maxMipLevels(Layout::vstrip, base)), reader);
        }
        add({ProductKind::irradianceSh, FilterKernel::ggx, 0, 2}, 0, 1, reader);
        add({ProductKind::dfg, FilterKernel::ggx, 0, 0}, kDfgSize, 1, reader);
    };
    // Only materials some object draws are planned.
    std::vector<std::string> used;
    // (an object drawn from its light map reads no product)
    for (const Object& o : scene.objects)
        if (!o.material.empty() && o.lightmapPath.empty() &&
            std::find(used.begin(), used.end(), o.material) == used.end())
            used.push_back(o.material);
    for (const std::string& name : used) {
        auto it = scene.materials.find(name);
        if (it == scene.materials.end()) continue;  // parseScene refuses these
        const Material& m = it->second;
        switch (m.type) {
            case MaterialType::mirror: add({ProductKind::radianceCube}, mirror, 1, name); break;
            case MaterialType::spheremap:
                add({ProductKind::sphereMap}, std::min(2 * mirror, kMaxMirrorCube), 1, name);
                break;
            case MaterialType::glossy: {
                const FilterKernel k = m.kernel == GlossyKernel::phong   ? FilterKernel::phong
                                       : m.kernel == GlossyKernel::gauss ? FilterKernel::gauss
                                                                         : FilterKernel::ggx;
                const double p = k == FilterKernel::phong ? m.exponent
                                 : k == FilterKernel::gauss ? m.sharpness
                                                            : m.roughness;
                addFiltered(k, p, name);
                break;
            }
            case MaterialType::chrome:
                add({ProductKind::chromeCube},
                    filteredCubeSize(filterKernelWidthRad(filterOptionsOf({ProductKind::chromeCube})), mirror), 1,
                    name);
                break;
            case MaterialType::diffuse:
                if (m.irradiance == IrradianceMode::map)
                    add({ProductKind::irradianceCube}, kIrradianceCube, 1, name);
                else
                    add({ProductKind::irradianceSh, FilterKernel::ggx, 0, m.shOrder}, m.shOrder <= 2 ? 0 : kShBakeCube,
                        1, name);
                break;
            case MaterialType::pbr: addPbr(m.specular, name); break;
            case MaterialType::flat: break;
        }
    }
    if (meshMaterialsUsed) addPbr(PbrSpecular::splitSum, "glTF materials");
    switch (scene.background.kind) {
        case BackgroundKind::probe: add({ProductKind::radianceCube}, mirror, 1, "background"); break;
        case BackgroundKind::blurred: addFiltered(FilterKernel::ggx, scene.background.roughness, "background"); break;
        case BackgroundKind::color:
        case BackgroundKind::transparent: break;
    }
    return plan;
}

dmat3 sphereMapWorldFromFile(const Camera& c) {
    const dvec3 f = glm::normalize(c.target - c.position);
    const dvec3 r = glm::normalize(glm::cross(f, c.up));
    const dvec3 u = glm::cross(r, f);
    const dmat3 worldFromEye(r, u, -f);  // columns: eye x, y, z in world
    return worldFromEye * dmat3(dvec3(-1, 0, 0), dvec3(0, 1, 0), dvec3(0, 0, -1));
}

namespace {

// The SH irradiance of order > 2 baked into a cube (texel centres).
Image bakeShIrradiance(const ShRgb& c, int order, int n, const ExecOptions& exec) {
    Image cube(n, 6 * n, 3);
    const LayoutMap map(Layout::vstrip, n, 6 * n);
    const ShRgb irr = shIrradiance(c, order);
    detail::parallelEachRow(6 * n, exec, [&](int j) {
        std::vector<double> y(shCount(order));
        for (int i = 0; i < n; ++i) {
            dvec3 w;
            map.texelDirection(i, j, w);
            shEvaluate(order, w, y.data());
            double e[3] = {0, 0, 0};
            for (int k = 0; k < shCount(order); ++k)
                for (int ch = 0; ch < 3; ++ch) e[ch] += irr[k][ch] * y[k];
            float* px = cube.at(i, j);
            for (int ch = 0; ch < 3; ++ch) px[ch] = static_cast<float>(e[ch]);
        }
    });
    return cube;
}

Result<Product> computeOne(const PlannedProduct& p, const Image& probe, Layout layout, const dmat3& worldFromFile,
                           const Camera& camera, const ExecOptions& exec) {
    Product out;
    out.plan = p;
    FilterOptions fo = filterOptionsOf(p.key);
    fo.exec = exec;
    switch (p.key.kind) {
        case ProductKind::radianceCube: {
            auto r = convert(probe, layout, Layout::vstrip, p.size);
            if (!r) return r.error();
            out.levels.push_back(std::move(r.value()));
            break;
        }
        case ProductKind::radianceChain: {
            // Level 0: the probe area-averaged over the cube's texels; level
            // k + 1 the solid-angle-weighted mean of the 2 x 2 texels of level
            // k it covers (the library's pyramid: cube texels nest, so this is
            // the probe's area average over the coarser texel, exactly).
            ConvertOptions co;
            co.exec = exec;
            co.exec.progress = nullptr;
            auto r = convert(probe, layout, Layout::vstrip, p.size, co);
            if (!r) return r.error();
            out.levels.push_back(std::move(r.value()));
            const detail::Pyramid pyr = detail::buildPyramid(out.levels[0], Layout::vstrip, p.levels - 1, co.exec);
            if (pyr.levels() != p.levels)
                return makeError("radiance chain: " + std::to_string(p.size) + "^2 does not halve into " +
                                 std::to_string(p.levels) + " levels");
            for (int k = 1; k < pyr.levels(); ++k) out.levels.push_back(pyr.level(k));
            break;
        }
        case ProductKind::sphereMap: {
            ConvertOptions co;
            co.worldFromFile = glm::transpose(sphereMapWorldFromFile(camera)) * worldFromFile;
            co.exec = exec;
            auto r = convert(probe, layout, Layout::sphere, p.size, co);
            if (!r) return r.error();
            out.levels.push_back(std::move(r.value()));
            break;
        }
        case ProductKind::filteredCube:
        case ProductKind::chromeCube:
        case ProductKind::irradianceCube: {
            auto r = filterProbe(probe, layout, Layout::vstrip, p.size, fo);
            if (!r) return r.error();
            out.levels.push_back(std::move(r.value()));
            break;
        }
        case ProductKind::ggxChain: {
            auto r = filterMipChain(probe, layout, Layout::vstrip, p.size, p.levels, MipMapping::linear, fo);
            if (!r) return r.error();
            out.levels = std::move(r.value());
            break;
        }
        case ProductKind::irradianceSh: {
            auto r = shProject(probe, layout, p.key.shOrder, exec);
            if (!r) return r.error();
            out.sh = std::move(r->coefficients);
            if (p.key.shOrder <= 2)
                out.shShader = shToShader(out.sh, p.key.shOrder, true);
            else
                out.levels.push_back(bakeShIrradiance(out.sh, p.key.shOrder, p.size, exec));
            break;
        }
        case ProductKind::dfg: {
            auto r = dfgTable(p.size, exec);
            if (!r) return r.error();
            out.dfg = std::move(r.value());
            break;
        }
    }
    return out;
}

}  // namespace

// The products of materials with a direct term (lights.glsl): made from the
// probe without its sun when the sun is a light.
bool litByLights(ProductKind k) {
    switch (k) {
        case ProductKind::filteredCube:
        case ProductKind::ggxChain:
        case ProductKind::radianceChain:
        case ProductKind::irradianceCube:
        case ProductKind::irradianceSh: return true;
        case ProductKind::radianceCube:
        case ProductKind::sphereMap:
        case ProductKind::chromeCube:
        case ProductKind::dfg: return false;
    }
    return false;
}

Result<Products> computeProducts(const ProductPlan& plan, const Image& probe, Layout layout,
                                 const dmat3& worldFromFile, const Camera& camera, const ExecOptions& exec,
                                 const Image* withoutSun) {
    if (withoutSun && (withoutSun->width != probe.width || withoutSun->height != probe.height))
        return makeError("computeProducts: the probe without its sun is not the probe's size");
    Products out;
    const int n = static_cast<int>(plan.products.size());
    for (int k = 0; k < n; ++k) {
        ExecOptions e = exec;
        if (exec.progress) e.progress = [&, k](double f) { exec.progress((k + f) / n); };
        const auto t0 = std::chrono::steady_clock::now();
        const Image& source = withoutSun && litByLights(plan.products[k].key.kind) ? *withoutSun : probe;
        auto r = computeOne(plan.products[k], source, layout, worldFromFile, camera, e);
        if (!r) return makeError(plan.products[k].label() + ": " + r.error().message);
        r->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        out.items.push_back(std::move(r.value()));
    }
    if (exec.progress) exec.progress(1.0);
    return out;
}

}  // namespace ibl::scene
