// The renderer (renderer.h): programs per material type, uploads, the frame.
#include "ibl/gl/renderer.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <map>

#include <glm/gtc/matrix_inverse.hpp>
#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/type_ptr.hpp>

#include "gl_api.h"
#include "ibl/orient.h"
#include "programs.h"

namespace ibl::gl {

using detail::Program;
using scene::MaterialType;
using scene::ProductKind;
using scene::ProductKey;

// The shader program of a draw: the material's formula file(s).
enum class ProgramKind { mirror, spheremap, glossy, chrome, diffuseSh, diffuseMap, pbr, pbrFis, flat };

namespace {

std::vector<std::string> fragmentFiles(ProgramKind k) {
    switch (k) {
        case ProgramKind::mirror: return {"common.glsl", "mat_mirror.glsl", "surface_main.glsl"};
        case ProgramKind::spheremap: return {"common.glsl", "mat_spheremap.glsl", "surface_main.glsl"};
        case ProgramKind::glossy: return {"common.glsl", "mat_glossy.glsl", "surface_main.glsl"};
        case ProgramKind::chrome: return {"common.glsl", "mat_chrome.glsl", "surface_main.glsl"};
        case ProgramKind::diffuseSh:
            return {"common.glsl", "sh_irradiance.glsl", "mat_diffuse_sh.glsl", "surface_main.glsl"};
        case ProgramKind::diffuseMap: return {"common.glsl", "mat_diffuse_map.glsl", "surface_main.glsl"};
        case ProgramKind::pbr:
        case ProgramKind::pbrFis: return {"common.glsl", "sh_irradiance.glsl", "mat_pbr.glsl", "surface_main.glsl"};
        case ProgramKind::flat: return {"common.glsl", "mat_flat.glsl", "surface_main.glsl"};
    }
    return {};
}

FilterKernel kernelOf(scene::GlossyKernel k) {
    switch (k) {
        case scene::GlossyKernel::phong: return FilterKernel::phong;
        case scene::GlossyKernel::gauss: return FilterKernel::gauss;
        case scene::GlossyKernel::ggx: return FilterKernel::ggx;
    }
    return FilterKernel::ggx;
}

double kernelParameter(const scene::Material& m) {
    switch (m.kernel) {
        case scene::GlossyKernel::phong: return m.exponent;
        case scene::GlossyKernel::gauss: return m.sharpness;
        case scene::GlossyKernel::ggx: return m.roughness;
    }
    return 0.0;
}

glm::mat4 toF(const glm::dmat4& m) { return glm::mat4(m); }
glm::mat3 toF(const glm::dmat3& m) { return glm::mat3(m); }

void setMat4(const Program& p, const char* n, const glm::dmat4& m) {
    const glm::mat4 f = toF(m);
    glUniformMatrix4fv(p.uniform(n), 1, GL_FALSE, glm::value_ptr(f));
}
void setMat3(const Program& p, const char* n, const glm::dmat3& m) {
    const glm::mat3 f = toF(m);
    glUniformMatrix3fv(p.uniform(n), 1, GL_FALSE, glm::value_ptr(f));
}
void setVec3(const Program& p, const char* n, const std::array<double, 3>& v) {
    glUniform3f(p.uniform(n), float(v[0]), float(v[1]), float(v[2]));
}

struct GpuMesh {
    GLuint vao = 0, vbo = 0, ebo = 0;
    std::vector<GLuint> textures;  // the mesh's own (glTF) textures
};

struct Target {
    GLuint fbo = 0;
    GLuint color = 0, normalMask = 0, depthAov = 0, depth = 0;
    int width = 0, height = 0;
};

GLuint makeTarget2D(int w, int h, GLenum fmt) {
    GLuint t = 0;
    glGenTextures(1, &t);
    glBindTexture(GL_TEXTURE_2D, t);
    glTexStorage2D(GL_TEXTURE_2D, 1, fmt, w, h);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    return t;
}

Target makeTarget(int w, int h, bool aovs, bool withDepth) {
    Target t;
    t.width = w;
    t.height = h;
    glGenFramebuffers(1, &t.fbo);
    glBindFramebuffer(GL_FRAMEBUFFER, t.fbo);
    t.color = makeTarget2D(w, h, GL_RGBA32F);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, t.color, 0);
    if (aovs) {
        t.normalMask = makeTarget2D(w, h, GL_RGBA32F);
        t.depthAov = makeTarget2D(w, h, GL_R32F);
        glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT1, GL_TEXTURE_2D, t.normalMask, 0);
        glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT2, GL_TEXTURE_2D, t.depthAov, 0);
        const GLenum bufs[3] = {GL_COLOR_ATTACHMENT0, GL_COLOR_ATTACHMENT1, GL_COLOR_ATTACHMENT2};
        glDrawBuffers(3, bufs);
    } else {
        const GLenum bufs[1] = {GL_COLOR_ATTACHMENT0};
        glDrawBuffers(1, bufs);
    }
    if (withDepth) {
        glGenRenderbuffers(1, &t.depth);
        glBindRenderbuffer(GL_RENDERBUFFER, t.depth);
        glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT32F, w, h);
        glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, t.depth);
    }
    return t;
}

void deleteTarget(Target& t) {
    GLuint tex[3] = {t.color, t.normalMask, t.depthAov};
    glDeleteTextures(3, tex);
    if (t.depth) glDeleteRenderbuffers(1, &t.depth);
    if (t.fbo) glDeleteFramebuffers(1, &t.fbo);
    t = Target{};
}

GLuint uploadDfg(const DfgTable& t) {
    GLuint tex = 0;
    glGenTextures(1, &tex);
    glBindTexture(GL_TEXTURE_2D, tex);
    glTexStorage2D(GL_TEXTURE_2D, 1, GL_RG32F, t.size, t.size);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 4);
    glTexSubImage2D(GL_TEXTURE_2D, 0, 0, 0, t.size, t.size, GL_RG, GL_FLOAT, t.ab.data());
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    return tex;
}

// The world-space box enclosing a mesh: its object box's eight corners
// transformed (conservative: it encloses the transformed mesh), one pass over
// the positions.
struct WorldBox {
    glm::dvec3 lo{1e300}, hi{-1e300};
    glm::dvec3 centre() const { return 0.5 * (lo + hi); }
    double radius() const { return 0.5 * glm::length(hi - lo); }
    double distanceTo(const glm::dvec3& p) const {  // 0 inside
        return glm::length(glm::max(glm::max(lo - p, p - hi), glm::dvec3(0.0)));
    }
};
WorldBox worldBox(const scene::Mesh& m, const glm::dmat4& M) {
    glm::dvec3 lo(1e300), hi(-1e300);
    for (const auto& p : m.positions) {
        lo = glm::min(lo, glm::dvec3(p));
        hi = glm::max(hi, glm::dvec3(p));
    }
    WorldBox w;
    for (int k = 0; k < 8; ++k) {
        const glm::dvec3 q((k & 1) ? hi.x : lo.x, (k & 2) ? hi.y : lo.y, (k & 4) ? hi.z : lo.z);
        const glm::dvec3 t(M * glm::dvec4(q, 1.0));
        w.lo = glm::min(w.lo, t);
        w.hi = glm::max(w.hi, t);
    }
    return w;
}

}  // namespace


struct Renderer::Impl {
    Context* ctx = nullptr;
    RenderSetup setup;
    const scene::Products* products = nullptr;
    std::vector<DrawItem> items;
    std::map<const scene::Mesh*, GpuMesh> meshes;
    // (material, analytic sphere, glTF texture mask)
    std::map<std::tuple<ProgramKind, bool, int>, Program> programs;
    Program background, resolve;
    bool hasBackground = false;
    std::map<int, GLuint> productTextures;  // product index -> texture
    std::map<int, int> productUnits;        // product index -> texture unit
    int meshUnit0 = 0;                      // the five glTF textures: meshUnit0 .. meshUnit0 + 4
    int resolveUnit0 = 0;                   // the resolve's three inputs
    Target ss, out;
    GLuint emptyVao = 0;
    glm::dmat4 view{1.0}, proj{1.0}, viewProj{1.0};
    std::size_t triangles = 0;
    double uploadSeconds = 0.0;

    int productIndex(const ProductKey& key) const {
        const scene::Product* p = products->find(key);
        return p ? static_cast<int>(p - products->items.data()) : -1;
    }

    Result<int> unitOf(const ProductKey& key) {
        const int k = productIndex(key);
        if (k < 0)
            return makeError(std::string("renderer: the product plan has no ") + scene::productKindName(key.kind) +
                             " (a material needs it)");
        return productUnits.at(k);
    }

    static ProgramKind programOf(const scene::Material* m) {
        if (!m) return ProgramKind::pbr;
        switch (m->type) {
            case MaterialType::mirror: return ProgramKind::mirror;
            case MaterialType::spheremap: return ProgramKind::spheremap;
            case MaterialType::glossy: return ProgramKind::glossy;
            case MaterialType::chrome: return ProgramKind::chrome;
            case MaterialType::diffuse:
                return m->irradiance == scene::IrradianceMode::sh && m->shOrder <= 2 ? ProgramKind::diffuseSh
                                                                                      : ProgramKind::diffuseMap;
            case MaterialType::pbr:
                return m->specular == scene::PbrSpecular::fis ? ProgramKind::pbrFis : ProgramKind::pbr;
            case MaterialType::flat: return ProgramKind::flat;
        }
        return ProgramKind::flat;
    }

    // The glTF textures of a part's own material, as a mask of kTextureDefines.
    static constexpr const char* kTextureDefines[5] = {"IBL_BASE_COLOR_TEX", "IBL_METAL_ROUGH_TEX", "IBL_NORMAL_TEX",
                                                       "IBL_OCCLUSION_TEX", "IBL_EMISSIVE_TEX"};
    static int textureMask(const scene::Material* m, const scene::Mesh& mesh, int meshMaterial) {
        if (m || meshMaterial < 0 || meshMaterial >= static_cast<int>(mesh.materials.size())) return 0;
        const scene::MeshMaterial& mm = mesh.materials[meshMaterial];
        const int n = static_cast<int>(mesh.textures.size());
        const int idx[5] = {mm.baseColorTexture, mm.metallicRoughnessTexture, mm.normalTexture, mm.occlusionTexture,
                            mm.emissiveTexture};
        int mask = 0;
        for (int k = 0; k < 5; ++k)
            if (idx[k] >= 0 && idx[k] < n) mask |= 1 << k;
        return mask;
    }

    Result<Program*> program(ProgramKind k, bool analytic, int texMask) {
        auto it = programs.find({k, analytic, texMask});
        if (it != programs.end()) return &it->second;
        std::string defines = analytic ? "#define IBL_ANALYTIC_SPHERE 1\n" : "";
        if (k == ProgramKind::pbrFis) defines += "#define IBL_PBR_FIS 1\n";
        for (int b = 0; b < 5; ++b)
            if (texMask & (1 << b)) defines += std::string("#define ") + kTextureDefines[b] + " 1\n";
        if (texMask) defines += "#define IBL_UV 1\n";
        if (texMask & 4) defines += "#define IBL_TANGENT 1\n";  // the normal map
        auto p = detail::buildProgram({"mesh_vert.glsl"}, fragmentFiles(k), defines);
        if (!p) return p.error();
        return &programs.emplace(std::make_tuple(k, analytic, texMask), *p).first->second;
    }

    // The exact sphere when the mesh is a sphere's hull and the transform scales uniformly.
    static bool analyticSphere(const DrawItem& it) {
        return scene::analyticWorldSphere(*it.mesh, it.worldFromObject).has_value();
    }

    Status setShUniforms(const Program& p, int order) {
        const int k = productIndex({ProductKind::irradianceSh, FilterKernel::ggx, 0, order});
        if (k < 0) return makeError("renderer: the product plan has no SH irradiance of order " + std::to_string(order));
        const auto& s = products->items[k].shShader;
        float v[27];
        for (int i = 0; i < 9; ++i)
            for (int c = 0; c < 3; ++c) v[3 * i + c] = static_cast<float>(s[i][c]);
        glUniform3fv(p.uniform("uSh"), 9, v);
        return okStatus();
    }

    Status setPbrUniforms(ProgramKind kind, const Program& p, const scene::Material* m, const GpuMesh& gm,
                          const scene::Mesh& mesh, int meshMaterial) {
        const bool fis = kind == ProgramKind::pbrFis;  // programOf chose it from the material
        const ProductKey chainKey = fis ? ProductKey{ProductKind::radianceChain}
                                        : ProductKey{ProductKind::ggxChain, FilterKernel::ggx, 0, 0};
        auto chain = unitOf(chainKey);
        auto dfg = unitOf({ProductKind::dfg, FilterKernel::ggx, 0, 0});
        if (!chain) return chain.error();
        if (!dfg) return dfg.error();
        glUniform1i(p.uniform("uDfg"), *dfg);
        const scene::Product& cp = products->items[productIndex(chainKey)];
        const float maxLod = float(cp.levels.size() - 1);
        if (fis) {
            const double n0 = cp.levels[0].width;  // vstrip: face edge
            glUniform1i(p.uniform("uRadianceChain"), *chain);
            glUniform1f(p.uniform("uRadianceMaxLod"), maxLod);
            glUniform1f(p.uniform("uTexelSolidAngle"), float(4.0 * 3.14159265358979323846 / (6.0 * n0 * n0)));
            glUniform1i(p.uniform("uFisSamples"), m->fisSamples);
        } else {
            glUniform1i(p.uniform("uGgxChain"), *chain);
            glUniform1f(p.uniform("uChainMaxLod"), maxLod);
        }
        if (auto s = setShUniforms(p, 2); !s) return s;
        // Texture units meshUnit0.. for the mesh's own textures.
        auto tex = [&](const char* sampler, int index, int unit) {
            const bool has = index >= 0 && index < static_cast<int>(gm.textures.size());
            glUniform1i(p.uniform(sampler), unit);
            glActiveTexture(GL_TEXTURE0 + unit);
            glBindTexture(GL_TEXTURE_2D, has ? gm.textures[index] : 0);
        };
        if (m) {
            setVec3(p, "uBaseColor", m->baseColor);
            glUniform1f(p.uniform("uMetallic"), float(m->metallic));
            glUniform1f(p.uniform("uRoughness"), float(m->roughness));
            glUniform1i(p.uniform("uMultiscatter"), m->multiscatter ? 1 : 0);
            setVec3(p, "uEmissive", {0, 0, 0});
            glUniform1f(p.uniform("uNormalScale"), 1.0f);
            glUniform1f(p.uniform("uOcclusionStrength"), 1.0f);
            tex("uBaseColorTex", -1, meshUnit0 + 0);
            tex("uMetalRoughTex", -1, meshUnit0 + 1);
            tex("uNormalTex", -1, meshUnit0 + 2);
            tex("uOcclusionTex", -1, meshUnit0 + 3);
            tex("uEmissiveTex", -1, meshUnit0 + 4);
        } else {
            scene::MeshMaterial def;  // glTF's default material
            const scene::MeshMaterial& mm =
                meshMaterial >= 0 && meshMaterial < static_cast<int>(mesh.materials.size()) ? mesh.materials[meshMaterial]
                                                                                            : def;
            setVec3(p, "uBaseColor", {mm.baseColorFactor[0], mm.baseColorFactor[1], mm.baseColorFactor[2]});
            glUniform1f(p.uniform("uMetallic"), float(mm.metallicFactor));
            glUniform1f(p.uniform("uRoughness"), float(mm.roughnessFactor));
            glUniform1i(p.uniform("uMultiscatter"), 1);
            setVec3(p, "uEmissive", mm.emissiveFactor);
            glUniform1f(p.uniform("uNormalScale"), float(mm.normalScale));
            glUniform1f(p.uniform("uOcclusionStrength"), float(mm.occlusionStrength));
            tex("uBaseColorTex", mm.baseColorTexture, meshUnit0 + 0);
            tex("uMetalRoughTex", mm.metallicRoughnessTexture, meshUnit0 + 1);
            tex("uNormalTex", mm.normalTexture, meshUnit0 + 2);
            tex("uOcclusionTex", mm.occlusionTexture, meshUnit0 + 3);
            tex("uEmissiveTex", mm.emissiveTexture, meshUnit0 + 4);
        }
        return okStatus();
    }

    // A material that reads one map through `sampler`, tinted.
    Status bindTinted(const Program& p, const ProductKey& key, const char* sampler, const scene::Rgb& tint) {
        auto u = unitOf(key);
        if (!u) return u.error();
        glUniform1i(p.uniform(sampler), *u);
        setVec3(p, "uTint", tint);
        return okStatus();
    }

    Status setMaterialUniforms(ProgramKind kind, const Program& p, const scene::Material* m, const GpuMesh& gm,
                               const scene::Mesh& mesh, int meshMaterial) {
        switch (kind) {
            case ProgramKind::mirror: return bindTinted(p, {ProductKind::radianceCube}, "uRadiance", m->tint);
            case ProgramKind::spheremap:
                setMat3(p, "uEyeFromWorld", glm::dmat3(view));
                return bindTinted(p, {ProductKind::sphereMap}, "uSphereMap", m->tint);
            case ProgramKind::glossy:
                return bindTinted(p, {ProductKind::filteredCube, kernelOf(m->kernel), kernelParameter(*m), 0},
                                  "uFiltered", m->tint);
            case ProgramKind::chrome: return bindTinted(p, {ProductKind::chromeCube}, "uChrome", m->tint);
            case ProgramKind::diffuseSh:
                setVec3(p, "uAlbedo", m->albedo);
                return setShUniforms(p, m->shOrder);
            case ProgramKind::diffuseMap: {
                const ProductKey key = m->irradiance == scene::IrradianceMode::map
                                           ? ProductKey{ProductKind::irradianceCube}
                                           : ProductKey{ProductKind::irradianceSh, FilterKernel::ggx, 0, m->shOrder};
                auto u = unitOf(key);
                if (!u) return u.error();
                glUniform1i(p.uniform("uIrradiance"), *u);
                setVec3(p, "uAlbedo", m->albedo);
                return okStatus();
            }
            case ProgramKind::pbr:
            case ProgramKind::pbrFis: return setPbrUniforms(kind, p, m, gm, mesh, meshMaterial);
            case ProgramKind::flat: setVec3(p, "uColor", m->color); return okStatus();
        }
        return okStatus();
    }

    void camera() {
        const auto& c = setup.camera;
        view = glm::lookAt(c.position, c.target, c.up);
        const double aspect = double(setup.width) / setup.height;
        const double tanHalf = std::tan(glm::radians(c.fovYDeg) / 2.0);
        // Far: the farthest bounding sphere. Near: a visible point at
        // distance d from the camera lies at view depth >= d cos(corner
        // angle), so the nearest box distance times that cosine (0.9 of it),
        // at least 1e-3 of far (the camera inside a box): D32F then resolves
        // depth to ~1e-7 d^2 / near.
        double nearD = 1e300, farD = 0.0;
        for (const DrawItem& it : items) {
            const WorldBox box = worldBox(*it.mesh, it.worldFromObject);
            farD = std::max(farD, -(view * glm::dvec4(box.centre(), 1.0)).z + box.radius());
            nearD = std::min(nearD, box.distanceTo(c.position));
        }
        if (!(farD > 0.0)) farD = 1.0;
        farD *= 1.01;
        const double cosCorner = 1.0 / std::sqrt(1.0 + tanHalf * tanHalf * (1.0 + aspect * aspect));
        nearD = std::max(0.9 * cosCorner * nearD, farD * 1e-3);
        proj = glm::perspective(glm::radians(c.fovYDeg), aspect, nearD, farD);
        viewProj = proj * view;
    }
};

Result<std::unique_ptr<Renderer>> Renderer::create(Context& ctx, const RenderSetup& setup,
                                                   const scene::Products& products, std::vector<DrawItem> items) {
    const auto t0 = std::chrono::steady_clock::now();
    std::unique_ptr<Renderer> r(new Renderer());
    r->impl_ = std::make_unique<Impl>();
    Impl& I = *r->impl_;
    I.ctx = &ctx;
    I.setup = setup;
    I.products = &products;
    I.items = std::move(items);
    if (setup.width < 1 || setup.height < 1 || setup.samples < 1)
        return makeError("renderer: image size and samples must be >= 1");
    GLint maxSize = 0;
    glGetIntegerv(GL_MAX_RENDERBUFFER_SIZE, &maxSize);
    if (static_cast<long long>(setup.width) * setup.samples > maxSize ||
        static_cast<long long>(setup.height) * setup.samples > maxSize)
        return makeError("renderer: " + std::to_string(setup.width) + "x" + std::to_string(setup.height) + " at " +
                         std::to_string(setup.samples) + " samples per axis exceeds the GL limit of " +
                         std::to_string(maxSize) + " pixels per side");
    glEnable(GL_TEXTURE_CUBE_MAP_SEAMLESS);

    // Products: one texture unit each (cubes, sphere map, DFG; SH are uniforms).
    int unit = 0;
    for (std::size_t k = 0; k < products.items.size(); ++k) {
        const scene::Product& p = products.items[k];
        GLuint tex = 0;
        switch (p.plan.key.kind) {
            case ProductKind::radianceCube:
            case ProductKind::radianceChain:
            case ProductKind::filteredCube:
            case ProductKind::chromeCube:
            case ProductKind::ggxChain:
            case ProductKind::irradianceCube: {
                std::vector<const Image*> lv;
                for (const Image& im : p.levels) lv.push_back(&im);
                tex = detail::uploadCube(lv, false);
                break;
            }
            case ProductKind::irradianceSh:
                if (!p.levels.empty()) tex = detail::uploadCube({&p.levels[0]}, false);
                break;
            case ProductKind::sphereMap: tex = detail::uploadTexture2D(p.levels[0], false, false); break;
            case ProductKind::dfg: tex = uploadDfg(p.dfg); break;
        }
        if (!tex) continue;
        I.productTextures[static_cast<int>(k)] = tex;
        I.productUnits[static_cast<int>(k)] = unit++;
    }
    I.meshUnit0 = unit;
    I.resolveUnit0 = unit + 5;
    GLint maxUnits = 0;
    glGetIntegerv(GL_MAX_COMBINED_TEXTURE_IMAGE_UNITS, &maxUnits);
    if (I.resolveUnit0 + 3 > maxUnits)
        return makeError("renderer: " + std::to_string(products.items.size()) + " maps need more texture units than " +
                         "the GL's " + std::to_string(maxUnits));
    if (auto s = ctx.checkErrors("product upload"); !s) return s.error();

    // Meshes.
    for (const DrawItem& it : I.items) {
        if (!it.mesh) return makeError("renderer: a draw item has no mesh");
        I.triangles += it.mesh->triangleCount();
        if (I.meshes.count(it.mesh)) continue;
        const scene::Mesh& m = *it.mesh;
        std::vector<float> v(m.positions.size() * 12);
        for (std::size_t i = 0; i < m.positions.size(); ++i) {
            float* d = &v[i * 12];
            d[0] = m.positions[i].x, d[1] = m.positions[i].y, d[2] = m.positions[i].z;
            d[3] = m.normals[i].x, d[4] = m.normals[i].y, d[5] = m.normals[i].z;
            if (!m.uv0.empty()) d[6] = m.uv0[i].x, d[7] = m.uv0[i].y;
            if (!m.tangents.empty())
                d[8] = m.tangents[i].x, d[9] = m.tangents[i].y, d[10] = m.tangents[i].z, d[11] = m.tangents[i].w;
        }
        GpuMesh g;
        glGenVertexArrays(1, &g.vao);
        glBindVertexArray(g.vao);
        glGenBuffers(1, &g.vbo);
        glBindBuffer(GL_ARRAY_BUFFER, g.vbo);
        glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(v.size() * sizeof(float)), v.data(), GL_STATIC_DRAW);
        glGenBuffers(1, &g.ebo);
        glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, g.ebo);
        glBufferData(GL_ELEMENT_ARRAY_BUFFER, static_cast<GLsizeiptr>(m.indices.size() * sizeof(std::uint32_t)),
                     m.indices.data(), GL_STATIC_DRAW);
        const GLsizei stride = 12 * sizeof(float);
        const int sizes[4] = {3, 3, 2, 4}, offs[4] = {0, 3, 6, 8};
        for (int a = 0; a < 4; ++a) {
            glEnableVertexAttribArray(a);
            glVertexAttribPointer(a, sizes[a], GL_FLOAT, GL_FALSE, stride,
                                  reinterpret_cast<const void*>(static_cast<std::uintptr_t>(offs[a] * sizeof(float))));
        }
        glBindVertexArray(0);
        for (const Image& t : m.textures) g.textures.push_back(detail::uploadTexture2D(t, true, true));
        I.meshes.emplace(it.mesh, g);
    }
    if (auto s = ctx.checkErrors("mesh upload"); !s) return s.error();

    // Programs the draws need.
    for (const DrawItem& it : I.items) {
        for (const scene::MeshPart& part : it.mesh->parts) {
            auto p = I.program(Impl::programOf(it.material), Impl::analyticSphere(it),
                               Impl::textureMask(it.material, *it.mesh, part.material));
            if (!p) return p.error();
        }
    }
    I.hasBackground = setup.background.kind == scene::BackgroundKind::probe ||
                      setup.background.kind == scene::BackgroundKind::blurred;
    if (I.hasBackground) {
        auto p = detail::buildProgram({"fullscreen_vert.glsl"}, {"common.glsl", "background_frag.glsl"});
        if (!p) return p.error();
        I.background = *p;
    }
    auto rp = detail::buildProgram({"fullscreen_vert.glsl"}, {"resolve_frag.glsl"});
    if (!rp) return rp.error();
    I.resolve = *rp;
    glGenVertexArrays(1, &I.emptyVao);

    I.ss = makeTarget(setup.width * setup.samples, setup.height * setup.samples, setup.aovs, true);
    if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
        return makeError("renderer: the supersampled framebuffer is incomplete");
    I.out = makeTarget(setup.width, setup.height, setup.aovs, false);
    if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
        return makeError("renderer: the output framebuffer is incomplete");
    if (auto s = ctx.checkErrors("programs and framebuffers"); !s) return s.error();
    I.camera();
    glFinish();
    I.uploadSeconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return r;
}

Renderer::~Renderer() {
    if (!impl_) return;
    Impl& I = *impl_;
    for (auto& [m, g] : I.meshes) {
        glDeleteVertexArrays(1, &g.vao);
        glDeleteBuffers(1, &g.vbo);
        glDeleteBuffers(1, &g.ebo);
        if (!g.textures.empty()) glDeleteTextures(static_cast<GLsizei>(g.textures.size()), g.textures.data());
    }
    for (auto& [k, t] : I.productTextures) glDeleteTextures(1, &t);
    for (auto& [k, p] : I.programs) glDeleteProgram(p.id);
    if (I.background.id) glDeleteProgram(I.background.id);
    if (I.resolve.id) glDeleteProgram(I.resolve.id);
    if (I.emptyVao) glDeleteVertexArrays(1, &I.emptyVao);
    deleteTarget(I.ss);
    deleteTarget(I.out);
}

std::size_t Renderer::triangles() const { return impl_->triangles; }
double Renderer::uploadSeconds() const { return impl_->uploadSeconds; }

Result<Frame> Renderer::render() {
    Impl& I = *impl_;
    const RenderSetup& S = I.setup;
    // Bind every product once.
    for (auto& [k, tex] : I.productTextures) {
        glActiveTexture(GL_TEXTURE0 + I.productUnits[k]);
        const ProductKind kind = I.products->items[k].plan.key.kind;
        glBindTexture(kind == ProductKind::sphereMap || kind == ProductKind::dfg ? GL_TEXTURE_2D : GL_TEXTURE_CUBE_MAP,
                      tex);
    }
    glBindFramebuffer(GL_FRAMEBUFFER, I.ss.fbo);
    glViewport(0, 0, I.ss.width, I.ss.height);
    const auto& bg = S.background;
    if (bg.kind == scene::BackgroundKind::color)
        glClearColor(float(bg.color[0]), float(bg.color[1]), float(bg.color[2]), 1.0f);
    else
        glClearColor(0, 0, 0, 0);
    glClearDepth(1.0);
    glDepthMask(GL_TRUE);
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    if (S.aovs) {
        const float zero[4] = {0, 0, 0, 0};
        glClearBufferfv(GL_COLOR, 1, zero);
        glClearBufferfv(GL_COLOR, 2, zero);
    }
    if (auto s = I.ctx->checkErrors("clear"); !s) return s.error();

    // Objects.
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LESS);
    const glm::dmat3 fileFromWorld = S.fileFromWorld;
    for (const DrawItem& it : I.items) {
        const GpuMesh& gm = I.meshes.at(it.mesh);
        const scene::Mesh& mesh = *it.mesh;
        const ProgramKind kind = Impl::programOf(it.material);
        const std::optional<scene::WorldSphere> sphere = scene::analyticWorldSphere(mesh, it.worldFromObject);
        const bool analytic = sphere.has_value();
        glBindVertexArray(gm.vao);
        for (const scene::MeshPart& part : mesh.parts) {
            auto pp = I.program(kind, analytic, Impl::textureMask(it.material, mesh, part.material));
            if (!pp) return pp.error();
            const Program& p = **pp;
            glUseProgram(p.id);
            setMat4(p, "uViewProj", I.viewProj);
            setMat4(p, "uView", I.view);
            setMat4(p, "uWorldFromObject", it.worldFromObject);
            setMat3(p, "uNormalWorldFromObject", glm::inverseTranspose(glm::dmat3(it.worldFromObject)));
            setMat3(p, "uFileFromWorld", fileFromWorld);
            glUniform1f(p.uniform("uProbeScale"), float(S.probeScale));
            glUniform3f(p.uniform("uCameraPos"), float(S.camera.position.x), float(S.camera.position.y),
                        float(S.camera.position.z));
            if (analytic)
                glUniform4f(p.uniform("uSphere"), float(sphere->centre.x), float(sphere->centre.y),
                            float(sphere->centre.z), float(sphere->radius));
            if (auto s = I.setMaterialUniforms(kind, p, it.material, gm, mesh, part.material); !s) return s.error();
            bool cull = it.cullBackFaces && !analytic;
            if (!it.material && part.material >= 0 && part.material < int(mesh.materials.size()) &&
                mesh.materials[part.material].doubleSided)
                cull = false;
            if (cull)
                glEnable(GL_CULL_FACE);
            else
                glDisable(GL_CULL_FACE);
            glDrawElements(GL_TRIANGLES, static_cast<GLsizei>(part.indexCount), GL_UNSIGNED_INT,
                           reinterpret_cast<const void*>(static_cast<std::uintptr_t>(part.firstIndex) * 4));
        }
    }
    glDisable(GL_CULL_FACE);
    if (auto s = I.ctx->checkErrors("objects"); !s) return s.error();

    // Background: at the far plane, only where no object is.
    if (I.hasBackground) {
        const ProductKey key = bg.kind == scene::BackgroundKind::probe
                                   ? ProductKey{ProductKind::radianceCube}
                                   : ProductKey{ProductKind::filteredCube, FilterKernel::ggx, bg.roughness, 0};
        auto u = I.unitOf(key);
        if (!u) return u.error();
        const Program& p = I.background;
        glUseProgram(p.id);
        glUniform1i(p.uniform("uBackground"), *u);
        setMat4(p, "uWorldFromClip", glm::inverse(I.viewProj));
        setMat3(p, "uFileFromWorld", fileFromWorld);
        glUniform1f(p.uniform("uProbeScale"), float(S.probeScale));
        glUniform3f(p.uniform("uCameraPos"), float(S.camera.position.x), float(S.camera.position.y),
                    float(S.camera.position.z));
        glUniform2f(p.uniform("uViewport"), float(I.ss.width), float(I.ss.height));
        glDepthFunc(GL_LEQUAL);
        glDepthMask(GL_FALSE);
        glBindVertexArray(I.emptyVao);
        glDrawArrays(GL_TRIANGLES, 0, 3);
        glDepthMask(GL_TRUE);
        if (auto s = I.ctx->checkErrors("background"); !s) return s.error();
    }
    glDisable(GL_DEPTH_TEST);

    // Resolve: the box average of each pixel's S x S samples (with one
    // sample per pixel the supersampled target is the image: read it directly).
    if (S.samples > 1) {
        glBindFramebuffer(GL_FRAMEBUFFER, I.out.fbo);
        glViewport(0, 0, I.out.width, I.out.height);
        glUseProgram(I.resolve.id);
        const int u0 = I.resolveUnit0;
        glActiveTexture(GL_TEXTURE0 + u0);
        glBindTexture(GL_TEXTURE_2D, I.ss.color);
        glActiveTexture(GL_TEXTURE0 + u0 + 1);
        glBindTexture(GL_TEXTURE_2D, I.ss.normalMask);
        glActiveTexture(GL_TEXTURE0 + u0 + 2);
        glBindTexture(GL_TEXTURE_2D, I.ss.depthAov);
        glUniform1i(I.resolve.uniform("uColor"), u0);
        glUniform1i(I.resolve.uniform("uNormalMask"), u0 + 1);
        glUniform1i(I.resolve.uniform("uDepth"), u0 + 2);
        glUniform1i(I.resolve.uniform("uSamples"), S.samples);
        glUniform1i(I.resolve.uniform("uAovs"), S.aovs ? 1 : 0);
        glBindVertexArray(I.emptyVao);
        glDrawArrays(GL_TRIANGLES, 0, 3);
        if (auto s = I.ctx->checkErrors("resolve"); !s) return s.error();
    }

    // Read back, top row first.
    Frame f;
    auto readInto = [&](GLenum attachment, GLenum format, int channels, Image& dst) {
        std::vector<float> buf(static_cast<std::size_t>(S.width) * S.height * channels);
        glReadBuffer(attachment);
        glPixelStorei(GL_PACK_ALIGNMENT, 4);
        glReadPixels(0, 0, S.width, S.height, format, GL_FLOAT, buf.data());
        dst.allocate(S.width, S.height, channels == 1 ? 3 : channels);
        for (int j = 0; j < S.height; ++j) {
            const float* src = buf.data() + static_cast<std::size_t>(S.height - 1 - j) * S.width * channels;
            float* d = dst.row(j);
            if (channels == 1)
                for (int i = 0; i < S.width; ++i) d[3 * i] = d[3 * i + 1] = d[3 * i + 2] = src[i];
            else
                std::copy(src, src + static_cast<std::size_t>(S.width) * channels, d);
        }
    };
    readInto(GL_COLOR_ATTACHMENT0, GL_RGBA, 4, f.color);
    if (S.aovs) {
        Image nm;
        readInto(GL_COLOR_ATTACHMENT1, GL_RGBA, 4, nm);
        readInto(GL_COLOR_ATTACHMENT2, GL_RED, 1, f.depth);
        f.normal.allocate(S.width, S.height, 3);
        f.mask.allocate(S.width, S.height, 3);
        for (std::size_t k = 0; k < nm.pixelCount(); ++k) {
            for (int c = 0; c < 3; ++c) f.normal.pixels[3 * k + c] = nm.pixels[4 * k + c];
            for (int c = 0; c < 3; ++c) f.mask.pixels[3 * k + c] = nm.pixels[4 * k + 3];
        }
    }
    if (auto s = I.ctx->checkErrors("readback"); !s) return s.error();
    return f;
}

Result<std::vector<glm::vec3>> sampleCube(Context& ctx, const Image& vstrip, const std::vector<glm::vec3>& dirs,
                                          bool nearest) {
    if (vstrip.width <= 0 || vstrip.height != 6 * vstrip.width) return makeError("sampleCube: not a vstrip image");
    glEnable(GL_TEXTURE_CUBE_MAP_SEAMLESS);
    auto prog = detail::buildComputeProgram({"common.glsl", "sample_cube_comp.glsl"});
    if (!prog) return prog.error();
    const GLuint tex = detail::uploadCube({&vstrip}, nearest);
    std::vector<glm::vec4> in(dirs.size());
    for (std::size_t k = 0; k < dirs.size(); ++k) in[k] = glm::vec4(dirs[k], 0.0f);
    GLuint bufs[2];
    glGenBuffers(2, bufs);
    glBindBuffer(GL_SHADER_STORAGE_BUFFER, bufs[0]);
    glBufferData(GL_SHADER_STORAGE_BUFFER, static_cast<GLsizeiptr>(in.size() * sizeof(glm::vec4)), in.data(),
                 GL_STATIC_DRAW);
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 0, bufs[0]);
    glBindBuffer(GL_SHADER_STORAGE_BUFFER, bufs[1]);
    glBufferData(GL_SHADER_STORAGE_BUFFER, static_cast<GLsizeiptr>(in.size() * sizeof(glm::vec4)), nullptr,
                 GL_STATIC_READ);
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 1, bufs[1]);
    glUseProgram(prog->id);
    glActiveTexture(GL_TEXTURE0);
    glBindTexture(GL_TEXTURE_CUBE_MAP, tex);
    glUniform1i(prog->uniform("uCube"), 0);
    glUniform1i(prog->uniform("uCount"), static_cast<GLint>(dirs.size()));
    setMat3(*prog, "uFileFromWorld", glm::dmat3(1.0));
    glUniform1f(prog->uniform("uProbeScale"), 1.0f);
    glDispatchCompute(static_cast<GLuint>((dirs.size() + 63) / 64), 1, 1);
    glMemoryBarrier(GL_BUFFER_UPDATE_BARRIER_BIT);
    std::vector<glm::vec4> outv(dirs.size());
    glGetBufferSubData(GL_SHADER_STORAGE_BUFFER, 0, static_cast<GLsizeiptr>(outv.size() * sizeof(glm::vec4)),
                       outv.data());
    glDeleteBuffers(2, bufs);
    glDeleteTextures(1, &tex);
    glDeleteProgram(prog->id);
    if (auto s = ctx.checkErrors("sampleCube"); !s) return s.error();
    std::vector<glm::vec3> out(dirs.size());
    for (std::size_t k = 0; k < dirs.size(); ++k) out[k] = glm::vec3(outv[k]);
    return out;
}

}  // namespace ibl::gl
