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
#include "ibl/scene/lightmap.h"
#include "ibl/scene/shadows.h"
#include "programs.h"

namespace ibl::gl {

using detail::Program;
using scene::MaterialType;
using scene::ProductKind;
using scene::ProductKey;

// The shader program of a draw: the material's formula file(s).
enum class ProgramKind { mirror, spheremap, glossy, chrome, diffuseSh, diffuseMap, pbr, pbrFis, flat, lightmap };

namespace {

// The material's files, then the lights (its direct term), then the main.
std::vector<std::string> fragmentFiles(ProgramKind k);
std::vector<std::string> surfaceFiles(ProgramKind k) {
    std::vector<std::string> f = fragmentFiles(k);
    f.insert(f.end() - 1, "lights.glsl");
    return f;
}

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
        case ProgramKind::lightmap: return {"common.glsl", "mat_lightmap.glsl", "surface_main.glsl"};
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
    std::vector<GLuint> masked;  // the stencil-masked lights' targets (attachments 3 ..)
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

Target makeTarget(int w, int h, bool aovs, bool withDepth, int maskedLights = 0, bool stencil = false) {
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
    for (int k = 0; k < maskedLights; ++k) {
        t.masked.push_back(makeTarget2D(w, h, GL_RGBA32F));
        glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT3 + k, GL_TEXTURE_2D, t.masked.back(), 0);
    }
    if (maskedLights) {
        GLenum bufs[8] = {GL_COLOR_ATTACHMENT0, GL_NONE, GL_NONE, GL_NONE, GL_NONE, GL_NONE, GL_NONE, GL_NONE};
        if (aovs) bufs[1] = GL_COLOR_ATTACHMENT1, bufs[2] = GL_COLOR_ATTACHMENT2;
        for (int k = 0; k < maskedLights; ++k) bufs[3 + k] = GL_COLOR_ATTACHMENT3 + k;
        glDrawBuffers(3 + maskedLights, bufs);
    }
    if (withDepth) {
        glGenRenderbuffers(1, &t.depth);
        glBindRenderbuffer(GL_RENDERBUFFER, t.depth);
        glRenderbufferStorage(GL_RENDERBUFFER, stencil ? GL_DEPTH32F_STENCIL8 : GL_DEPTH_COMPONENT32F, w, h);
        glFramebufferRenderbuffer(GL_FRAMEBUFFER, stencil ? GL_DEPTH_STENCIL_ATTACHMENT : GL_DEPTH_ATTACHMENT,
                                  GL_RENDERBUFFER, t.depth);
    }
    return t;
}

void deleteTarget(Target& t) {
    GLuint tex[3] = {t.color, t.normalMask, t.depthAov};
    glDeleteTextures(3, tex);
    if (!t.masked.empty()) glDeleteTextures(static_cast<GLsizei>(t.masked.size()), t.masked.data());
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


// The pass a surface program is built for.
enum class SurfacePass { opaque, sorted, oit };

struct ShadowMap {
    GLuint fbo = 0, tex = 0, depth = 0;
    int size = 0;
    scene::ShadowMapFrame frame;
    int unit = 0, slot = 0;  // texture unit; index in uShadow2D / uShadowCube
};

struct VolumeMesh {
    GLuint vao = 0, vbo = 0;
    GLsizei count = 0;  // vertices
};

VolumeMesh uploadPoints(const std::vector<glm::vec4>& v) {
    VolumeMesh m;
    m.count = static_cast<GLsizei>(v.size());
    glGenVertexArrays(1, &m.vao);
    glBindVertexArray(m.vao);
    glGenBuffers(1, &m.vbo);
    glBindBuffer(GL_ARRAY_BUFFER, m.vbo);
    glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(v.size() * sizeof(glm::vec4)), v.data(), GL_STATIC_DRAW);
    glEnableVertexAttribArray(0);
    glVertexAttribPointer(0, 4, GL_FLOAT, GL_FALSE, sizeof(glm::vec4), nullptr);
    glBindVertexArray(0);
    return m;
}

void deleteVolume(VolumeMesh& m) {
    if (m.vbo) glDeleteBuffers(1, &m.vbo);
    if (m.vao) glDeleteVertexArrays(1, &m.vao);
    m = VolumeMesh{};
}

struct OitTarget {
    GLuint fbo = 0, accum = 0, reveal = 0;
};

double opacityOf(const DrawItem& it) { return it.material ? it.material->opacity : 1.0; }

}  // namespace


struct Renderer::Impl {
    Context* ctx = nullptr;
    RenderSetup setup;
    const scene::Products* products = nullptr;
    std::vector<DrawItem> items;
    std::map<const scene::Mesh*, GpuMesh> meshes;
    // (material, analytic sphere, glTF texture mask, pass)
    std::map<std::tuple<ProgramKind, bool, int, SurfacePass>, Program> programs;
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

    // Lights, the stencil-masked ones (planar, volume) first; lightIndex[i]
    // is light i's index in the scene.
    std::vector<scene::Light> lights;
    std::vector<int> lightIndex;
    int maskedLights = 0;
    std::vector<std::optional<ShadowMap>> maps;  // per light
    int maps2D = 0, mapsCube = 0;
    std::vector<VolumeMesh> volumes, wireframes;  // per light (volume lights; wireframes with showVolumes)
    std::vector<std::size_t> volumeTriangles;
    std::map<const scene::Mesh*, scene::EdgeMesh> edgeMeshes;
    Program depthProgram, stencilProgram, compositeProgram, oitProgram;
    OitTarget oit;
    int shadowUnit0 = 0, compositeUnit = 0;
    std::vector<std::size_t> opaqueItems, transparentItems;
    std::map<const Image*, GLuint> lightmapTextures;
    std::vector<scene::Bounds> itemBounds;  // each item's world box (worldBounds), once
    std::vector<std::string> passes;

    std::string lightDefines(SurfacePass pass) const {
        if (lights.empty()) return {};
        const int masked = pass == SurfacePass::opaque ? maskedLights : 0;
        return "#define IBL_LIGHTS " + std::to_string(lights.size()) + "\n#define IBL_MASKED " +
               std::to_string(masked) + "\n#define IBL_MAPS_2D " + std::to_string(maps2D) +
               "\n#define IBL_MAPS_CUBE " + std::to_string(mapsCube) + "\n";
    }

    // The lights' uniform arrays (lights.glsl), filled once by setupLights.
    struct LightUniforms {
        std::vector<GLint> type, kind, slot, units2D, unitsCube;
        std::vector<glm::vec3> pos, dir, e, param;
        std::vector<glm::vec2> cone;
        std::vector<glm::mat4> clip;
    } lu;

    void fillLightUniforms() {
        const std::size_t n = lights.size();
        lu.type.assign(n, 0), lu.kind.assign(n, 0), lu.slot.assign(n, 0);
        lu.pos.assign(n, {}), lu.dir.assign(n, {}), lu.e.assign(n, {}), lu.param.assign(n, {});
        lu.cone.assign(n, {});
        lu.clip.assign(n, glm::mat4(1.0f));
        for (std::size_t i = 0; i < n; ++i) {
            const scene::Light& l = lights[i];
            lu.type[i] = static_cast<GLint>(l.type);
            lu.pos[i] = glm::vec3(l.position);
            lu.dir[i] = glm::vec3(l.direction);
            lu.e[i] = glm::vec3(l.color[0], l.color[1], l.color[2]) * float(l.intensity);
            const double co = std::cos(glm::radians(l.outerDeg)), ci = std::cos(glm::radians(l.innerDeg));
            lu.cone[i] = glm::vec2(float(co), float(1.0 / std::max(ci - co, 1e-9)));
            if (maps[i]) {
                const ShadowMap& m = *maps[i];
                lu.kind[i] = m.frame.cube ? 2 : 1;
                lu.slot[i] = m.slot;
                lu.clip[i] = glm::mat4(m.frame.clipFromWorld);
                lu.param[i] = glm::vec3(float(m.frame.texelAt1), float((l.pcf - 1) / 2), float(m.size));
                (m.frame.cube ? lu.unitsCube : lu.units2D).push_back(m.unit);
            }
        }
    }

    void setLightUniforms(const Program& p) const {
        const GLsizei n = static_cast<GLsizei>(lights.size());
        if (!n) return;
        const auto& [type, kind, slot, units2D, unitsCube, pos, dir, e, param, cone, clip] = lu;
        glUniform1iv(p.uniform("uLightType"), n, type.data());
        glUniform3fv(p.uniform("uLightPos"), n, glm::value_ptr(pos[0]));
        glUniform3fv(p.uniform("uLightDir"), n, glm::value_ptr(dir[0]));
        glUniform3fv(p.uniform("uLightE"), n, glm::value_ptr(e[0]));
        glUniform2fv(p.uniform("uLightCone"), n, glm::value_ptr(cone[0]));
        glUniform1iv(p.uniform("uShadowKind"), n, kind.data());
        glUniform1iv(p.uniform("uShadowSlot"), n, slot.data());
        glUniformMatrix4fv(p.uniform("uShadowClip"), n, GL_FALSE, glm::value_ptr(clip[0]));
        glUniform3fv(p.uniform("uShadowParam"), n, glm::value_ptr(param[0]));
        if (!units2D.empty()) glUniform1iv(p.uniform("uShadow2D"), GLsizei(units2D.size()), units2D.data());
        if (!unitsCube.empty()) glUniform1iv(p.uniform("uShadowCube"), GLsizei(unitsCube.size()), unitsCube.data());
    }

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

    static ProgramKind programOf(const DrawItem& it) {
        return it.lightmap ? ProgramKind::lightmap : programOf(it.material);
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

    Result<Program*> program(ProgramKind k, bool analytic, int texMask, SurfacePass pass) {
        auto it = programs.find({k, analytic, texMask, pass});
        if (it != programs.end()) return &it->second;
        std::string defines = analytic ? "#define IBL_ANALYTIC_SPHERE 1\n" : "";
        defines += lightDefines(pass);
        if (pass == SurfacePass::oit) defines += "#define IBL_OIT 1\n";
        if (k == ProgramKind::pbrFis) defines += "#define IBL_PBR_FIS 1\n";
        if (k == ProgramKind::lightmap) defines += "#define IBL_LIGHTMAP 1\n";
        for (int b = 0; b < 5; ++b)
            if (texMask & (1 << b)) defines += std::string("#define ") + kTextureDefines[b] + " 1\n";
        if (texMask) defines += "#define IBL_UV 1\n";
        if (texMask & 4) defines += "#define IBL_TANGENT 1\n";  // the normal map
        auto p = detail::buildProgram({"mesh_vert.glsl"}, surfaceFiles(k), defines);
        if (!p) return p.error();
        return &programs.emplace(std::make_tuple(k, analytic, texMask, pass), *p).first->second;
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
            case ProgramKind::glossy: {
                // the lights' lobe (mat_glossy.glsl direct)
                const double q = kernelParameter(*m);
                const double kPi = 3.14159265358979323846;
                double norm = 0.0, param = q;
                switch (m->kernel) {
                    case scene::GlossyKernel::phong: norm = (q + 1.0) / (2.0 * kPi); break;
                    case scene::GlossyKernel::gauss: norm = q / (2.0 * kPi * -std::expm1(-2.0 * q)); break;
                    case scene::GlossyKernel::ggx:
                        norm = 1.0 / scene::ggxLobeIntegral(q);
                        param = std::max(q * q, 1e-3);
                        break;
                }
                glUniform1i(p.uniform("uKernel"), static_cast<GLint>(m->kernel));
                glUniform1f(p.uniform("uKernelParam"), float(param));
                glUniform1f(p.uniform("uKernelNorm"), float(norm));
                return bindTinted(p, {ProductKind::filteredCube, kernelOf(m->kernel), q, 0}, "uFiltered", m->tint);
            }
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
            case ProgramKind::lightmap:
                setVec3(p, "uAlbedo", m->albedo);
                glUniform1i(p.uniform("uLightmap"), compositeUnit + 2);
                return okStatus();
        }
        return okStatus();
    }

    // The scene's bounds (every object: the receivers of shadow maps).
    scene::Bounds sceneBounds() const {
        scene::Bounds b;
        for (const scene::Bounds& ib : itemBounds) b.add(ib);
        return b;
    }

    Status setupLights() {
        using scene::ShadowTechnique;
        if (setup.lights.size() > static_cast<std::size_t>(scene::kMaxLights))
            return makeError("renderer: " + std::to_string(setup.lights.size()) + " lights (at most " +
                             std::to_string(scene::kMaxLights) + ")");
        for (int pass = 0; pass < 2; ++pass)
            for (std::size_t k = 0; k < setup.lights.size(); ++k) {
                const ShadowTechnique t = setup.lights[k].shadow;
                const bool masked = t == ShadowTechnique::planar || t == ShadowTechnique::volume;
                if (masked != (pass == 0)) continue;
                lights.push_back(setup.lights[k]);
                lightIndex.push_back(static_cast<int>(k));
                maskedLights += masked ? 1 : 0;
            }
        maps.resize(lights.size());
        volumes.resize(lights.size());
        wireframes.resize(lights.size());
        volumeTriangles.assign(lights.size(), 0);
        const scene::Bounds bounds = sceneBounds();
        const double diagonal = bounds.empty() ? 1.0 : glm::length(bounds.hi - bounds.lo);
        bool needStencil = setup.showVolumes;
        for (std::size_t i = 0; i < lights.size(); ++i) {
            const scene::Light& l = lights[i];
            if (l.shadow == ShadowTechnique::map) {
                ShadowMap m;
                m.size = l.mapSize;
                m.frame = scene::shadowMapFrame(l, bounds, m.size);
                m.unit = shadowUnit0 + static_cast<int>(i);
                m.slot = m.frame.cube ? mapsCube++ : maps2D++;
                const GLenum target = m.frame.cube ? GL_TEXTURE_CUBE_MAP : GL_TEXTURE_2D;
                glGenTextures(1, &m.tex);
                glBindTexture(target, m.tex);
                glTexStorage2D(target, 1, GL_R32F, m.size, m.size);
                glTexParameteri(target, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
                glTexParameteri(target, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
                glTexParameteri(target, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
                glTexParameteri(target, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
                glGenRenderbuffers(1, &m.depth);
                glBindRenderbuffer(GL_RENDERBUFFER, m.depth);
                glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT32F, m.size, m.size);
                glGenFramebuffers(1, &m.fbo);
                glBindFramebuffer(GL_FRAMEBUFFER, m.fbo);
                glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, m.depth);
                glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0,
                                       m.frame.cube ? GL_TEXTURE_CUBE_MAP_POSITIVE_X : GL_TEXTURE_2D, m.tex, 0);
                if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
                    return makeError("renderer: light " + std::to_string(lightIndex[i]) +
                                     ": the shadow map's framebuffer is incomplete");
                maps[i] = m;
            } else if (l.shadow == ShadowTechnique::volume) {
                std::vector<glm::vec4> all, wire;
                for (std::size_t k = 0; k < items.size(); ++k) {
                    const DrawItem& it = items[k];
                    if (!it.castShadow) continue;
                    auto e = edgeMeshes.find(it.mesh);
                    if (e == edgeMeshes.end()) e = edgeMeshes.emplace(it.mesh, scene::buildEdgeMesh(*it.mesh)).first;
                    const double own = 2.0 * itemBounds[k].radius();
                    const scene::ShadowVolume v =
                        scene::shadowVolume(*it.mesh, e->second, it.worldFromObject, l, 1e-3 * own);
                    all.insert(all.end(), v.vertices.begin(), v.vertices.end());
                    if (setup.showVolumes) {
                        const scene::ShadowVolume w =
                            scene::shadowVolume(*it.mesh, e->second, it.worldFromObject, l, 1e-3 * own, diagonal);
                        wire.insert(wire.end(), w.vertices.begin(), w.vertices.end());
                    }
                }
                volumes[i] = uploadPoints(all);
                volumeTriangles[i] = all.size() / 3;
                if (setup.showVolumes) wireframes[i] = uploadPoints(wire);
            }
            if (l.shadow == ShadowTechnique::planar || l.shadow == ShadowTechnique::volume) needStencil = true;
        }
        if (maps2D + mapsCube > 0) {
            auto p = detail::buildProgram({"mesh_vert.glsl"}, {"shadow_depth_frag.glsl"});
            if (!p) return p.error();
            depthProgram = *p;
        }
        if (needStencil) {
            auto p = detail::buildProgram({"volume_vert.glsl"}, {"stencil_frag.glsl"});
            if (!p) return p.error();
            stencilProgram = *p;
        }
        if (maskedLights) {
            auto p = detail::buildProgram({"fullscreen_vert.glsl"}, {"light_composite_frag.glsl"});
            if (!p) return p.error();
            compositeProgram = *p;
        }
        fillLightUniforms();
        return ctx->checkErrors("lights and shadows");
    }

    Status drawItems(const std::vector<std::size_t>& which, SurfacePass pass, GLenum cullFaces, bool farHit);
    Status drawShadowMaps();
    Status maskLight(std::size_t i);
    Status drawTransparent();
    Status drawWireframes();
    void restoreDrawBuffers();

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
        for (const scene::Bounds& box : itemBounds) {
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
    I.shadowUnit0 = I.resolveUnit0 + 3;
    I.compositeUnit = I.shadowUnit0 + scene::kMaxLights;
    GLint maxUnits = 0;
    glGetIntegerv(GL_MAX_COMBINED_TEXTURE_IMAGE_UNITS, &maxUnits);
    if (I.compositeUnit + 3 > maxUnits)
        return makeError("renderer: " + std::to_string(products.items.size()) + " maps need more texture units than " +
                         "the GL's " + std::to_string(maxUnits));
    if (auto s = ctx.checkErrors("product upload"); !s) return s.error();

    // Meshes.
    for (const DrawItem& it : I.items) {
        if (!it.mesh) return makeError("renderer: a draw item has no mesh");
        I.triangles += it.mesh->triangleCount();
        if (I.meshes.count(it.mesh)) continue;
        const scene::Mesh& m = *it.mesh;
        // the light-map atlas of the first item with a map (ibl/scene/lightmap.h)
        std::vector<glm::vec2> uv1;
        for (const DrawItem& other : I.items)
            if (other.mesh == it.mesh && other.lightmap) {
                if (other.lightmap->width != other.lightmap->height)
                    return makeError("renderer: a light map is not square");
                auto atlas = scene::lightmapAtlas(m, other.lightmap->width);
                if (!atlas) return atlas.error();
                uv1 = std::move(atlas->uv);
                break;
            }
        constexpr int kStride = 14;
        std::vector<float> v(m.positions.size() * kStride, 0.0f);
        for (std::size_t i = 0; i < m.positions.size(); ++i) {
            float* d = &v[i * kStride];
            d[0] = m.positions[i].x, d[1] = m.positions[i].y, d[2] = m.positions[i].z;
            d[3] = m.normals[i].x, d[4] = m.normals[i].y, d[5] = m.normals[i].z;
            if (!m.uv0.empty()) d[6] = m.uv0[i].x, d[7] = m.uv0[i].y;
            if (!m.tangents.empty())
                d[8] = m.tangents[i].x, d[9] = m.tangents[i].y, d[10] = m.tangents[i].z, d[11] = m.tangents[i].w;
            if (!uv1.empty()) d[12] = uv1[i].x, d[13] = uv1[i].y;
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
        const GLsizei stride = kStride * sizeof(float);
        const int sizes[5] = {3, 3, 2, 4, 2}, offs[5] = {0, 3, 6, 8, 12};
        for (int a = 0; a < 5; ++a) {
            glEnableVertexAttribArray(a);
            glVertexAttribPointer(a, sizes[a], GL_FLOAT, GL_FALSE, stride,
                                  reinterpret_cast<const void*>(static_cast<std::uintptr_t>(offs[a] * sizeof(float))));
        }
        glBindVertexArray(0);
        for (const Image& t : m.textures) g.textures.push_back(detail::uploadTexture2D(t, true, true));
        I.meshes.emplace(it.mesh, g);
    }
    for (const DrawItem& it : I.items)
        if (it.lightmap && !I.lightmapTextures.count(it.lightmap))
            I.lightmapTextures[it.lightmap] = detail::uploadTexture2D(*it.lightmap, false, false);
    if (setup.lightmapNearest)
        for (const auto& [img, tex] : I.lightmapTextures) {
            glBindTexture(GL_TEXTURE_2D, tex);
            glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
            glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
        }
    if (auto s = ctx.checkErrors("mesh upload"); !s) return s.error();

    for (const DrawItem& it : I.items) I.itemBounds.push_back(scene::worldBounds(*it.mesh, it.worldFromObject));
    // Lights and shadows (before the programs: their defines follow the lights).
    if (auto s = I.setupLights(); !s) return s.error();

    // Programs the draws need.
    for (std::size_t k = 0; k < I.items.size(); ++k) {
        const DrawItem& it = I.items[k];
        const bool transparent = opacityOf(it) < 1.0;
        (transparent ? I.transparentItems : I.opaqueItems).push_back(k);
        const SurfacePass pass = !transparent ? SurfacePass::opaque
                                 : setup.transparency == scene::TransparencyMode::oit ? SurfacePass::oit
                                                                                      : SurfacePass::sorted;
        for (const scene::MeshPart& part : it.mesh->parts) {
            auto p = I.program(Impl::programOf(it), Impl::analyticSphere(it),
                               Impl::textureMask(it.material, *it.mesh, part.material), pass);
            if (!p) return p.error();
        }
    }
    if (!I.transparentItems.empty() && setup.transparency == scene::TransparencyMode::oit) {
        auto p = detail::buildProgram({"fullscreen_vert.glsl"}, {"oit_composite_frag.glsl"});
        if (!p) return p.error();
        I.oitProgram = *p;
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

    I.ss = makeTarget(setup.width * setup.samples, setup.height * setup.samples, setup.aovs, true, I.maskedLights,
                      I.maskedLights > 0);
    if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
        return makeError("renderer: the supersampled framebuffer is incomplete");
    if (I.oitProgram.id) {
        glGenFramebuffers(1, &I.oit.fbo);
        glBindFramebuffer(GL_FRAMEBUFFER, I.oit.fbo);
        I.oit.accum = makeTarget2D(I.ss.width, I.ss.height, GL_RGBA32F);
        I.oit.reveal = makeTarget2D(I.ss.width, I.ss.height, GL_R32F);
        glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, I.oit.accum, 0);
        glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT1, GL_TEXTURE_2D, I.oit.reveal, 0);
        glFramebufferRenderbuffer(GL_FRAMEBUFFER, I.maskedLights ? GL_DEPTH_STENCIL_ATTACHMENT : GL_DEPTH_ATTACHMENT,
                                  GL_RENDERBUFFER, I.ss.depth);
        const GLenum bufs[2] = {GL_COLOR_ATTACHMENT0, GL_COLOR_ATTACHMENT1};
        glDrawBuffers(2, bufs);
        if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
            return makeError("renderer: the transparency framebuffer is incomplete");
    }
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
    for (auto& [k, t] : I.lightmapTextures) glDeleteTextures(1, &t);
    for (auto& [k, p] : I.programs) glDeleteProgram(p.id);
    if (I.background.id) glDeleteProgram(I.background.id);
    if (I.resolve.id) glDeleteProgram(I.resolve.id);
    if (I.emptyVao) glDeleteVertexArrays(1, &I.emptyVao);
    deleteTarget(I.ss);
    deleteTarget(I.out);
    for (auto& m : I.maps)
        if (m) {
            glDeleteFramebuffers(1, &m->fbo);
            glDeleteTextures(1, &m->tex);
            glDeleteRenderbuffers(1, &m->depth);
        }
    for (auto& v : I.volumes) deleteVolume(v);
    for (auto& v : I.wireframes) deleteVolume(v);
    for (const Program* p : {&I.depthProgram, &I.stencilProgram, &I.compositeProgram, &I.oitProgram})
        if (p->id) glDeleteProgram(p->id);
    if (I.oit.fbo) {
        glDeleteFramebuffers(1, &I.oit.fbo);
        GLuint t[2] = {I.oit.accum, I.oit.reveal};
        glDeleteTextures(2, t);
    }
}

std::size_t Renderer::triangles() const { return impl_->triangles; }
const std::vector<std::string>& Renderer::passes() const { return impl_->passes; }
double Renderer::uploadSeconds() const { return impl_->uploadSeconds; }

// Draws items' parts with their programs. cull: 0 = the item's own rule,
// GL_FRONT / GL_BACK = cull those faces (transparent objects: back faces,
// then front faces); farHit: analytic spheres shade their far hit (the
// back-face pass of a transparent sphere).
Status Renderer::Impl::drawItems(const std::vector<std::size_t>& which, SurfacePass pass, GLenum cullFaces,
                                 bool farHit) {
    const RenderSetup& S = setup;
    for (std::size_t k : which) {
        const DrawItem& it = items[k];
        const GpuMesh& gm = meshes.at(it.mesh);
        const scene::Mesh& mesh = *it.mesh;
        const ProgramKind kind = programOf(it);
        if (it.lightmap) {
            glActiveTexture(GL_TEXTURE0 + compositeUnit + 2);
            glBindTexture(GL_TEXTURE_2D, lightmapTextures.at(it.lightmap));
        }
        const std::optional<scene::WorldSphere> sphere = scene::analyticWorldSphere(mesh, it.worldFromObject);
        const bool analytic = sphere.has_value();
        glBindVertexArray(gm.vao);
        for (const scene::MeshPart& part : mesh.parts) {
            auto pp = program(kind, analytic, textureMask(it.material, mesh, part.material), pass);
            if (!pp) return pp.error();
            const Program& p = **pp;
            glUseProgram(p.id);
            setMat4(p, "uViewProj", viewProj);
            setMat4(p, "uView", view);
            setMat4(p, "uWorldFromObject", it.worldFromObject);
            setMat3(p, "uNormalWorldFromObject", glm::inverseTranspose(glm::dmat3(it.worldFromObject)));
            setMat3(p, "uFileFromWorld", S.fileFromWorld);
            glUniform1f(p.uniform("uProbeScale"), float(S.probeScale));
            glUniform1f(p.uniform("uOpacity"), float(opacityOf(it)));
            glUniform1i(p.uniform("uFarHit"), farHit ? 1 : 0);
            glUniform3f(p.uniform("uCameraPos"), float(S.camera.position.x), float(S.camera.position.y),
                        float(S.camera.position.z));
            if (analytic)
                glUniform4f(p.uniform("uSphere"), float(sphere->centre.x), float(sphere->centre.y),
                            float(sphere->centre.z), float(sphere->radius));
            setLightUniforms(p);
            if (auto s = setMaterialUniforms(kind, p, it.material, gm, mesh, part.material); !s) return s;
            bool cull = it.cullBackFaces && !analytic;
            if (!it.material && part.material >= 0 && part.material < int(mesh.materials.size()) &&
                mesh.materials[part.material].doubleSided)
                cull = false;
            if (cullFaces) {
                glEnable(GL_CULL_FACE);
                glCullFace(cullFaces);
            } else if (cull) {
                glEnable(GL_CULL_FACE);
                glCullFace(GL_BACK);
            } else {
                glDisable(GL_CULL_FACE);
            }
            glDrawElements(GL_TRIANGLES, static_cast<GLsizei>(part.indexCount), GL_UNSIGNED_INT,
                           reinterpret_cast<const void*>(static_cast<std::uintptr_t>(part.firstIndex) * 4));
        }
    }
    glDisable(GL_CULL_FACE);
    glCullFace(GL_BACK);
    return okStatus();
}

// Shadow maps: the casters' light-space distance from each light (all
// faces drawn, so open meshes cast too), nearest kept by the depth test.
Status Renderer::Impl::drawShadowMaps() {
    for (std::size_t i = 0; i < lights.size(); ++i) {
        if (!maps[i]) continue;
        const ShadowMap& m = *maps[i];
        const scene::Light& l = lights[i];
        glBindFramebuffer(GL_FRAMEBUFFER, m.fbo);
        glViewport(0, 0, m.size, m.size);
        glUseProgram(depthProgram.id);
        glUniform1i(depthProgram.uniform("uKind"), l.type == scene::LightType::directional ? 0 : 1);
        glUniform3f(depthProgram.uniform("uLightPos"), float(l.position.x), float(l.position.y), float(l.position.z));
        glUniform3f(depthProgram.uniform("uLightDir"), float(l.direction.x), float(l.direction.y),
                    float(l.direction.z));
        glEnable(GL_DEPTH_TEST);
        glDepthFunc(GL_LESS);
        glDepthMask(GL_TRUE);
        glDisable(GL_CULL_FACE);
        const int faces = m.frame.cube ? 6 : 1;
        for (int f = 0; f < faces; ++f) {
            if (m.frame.cube)
                glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_CUBE_MAP_POSITIVE_X + f, m.tex,
                                       0);
            const float far[4] = {3.0e38f, 0, 0, 0};
            glClearBufferfv(GL_COLOR, 0, far);
            glClear(GL_DEPTH_BUFFER_BIT);
            setMat4(depthProgram, "uViewProj", m.frame.cube ? m.frame.faceClipFromWorld[f] : m.frame.clipFromWorld);
            for (const DrawItem& it : items) {
                if (!it.castShadow) continue;
                setMat4(depthProgram, "uWorldFromObject", it.worldFromObject);
                glBindVertexArray(meshes.at(it.mesh).vao);
                glDrawElements(GL_TRIANGLES, static_cast<GLsizei>(it.mesh->indices.size()), GL_UNSIGNED_INT, nullptr);
            }
        }
        char name[96];
        std::snprintf(name, sizeof name, "shadow map light %d %d^2%s", lightIndex[i], m.size, faces == 6 ? " x6" : "");
        passes.push_back(name);
        if (auto s = ctx->checkErrors("shadow map"); !s) return s;
    }
    return okStatus();
}

// The stencil mask of masked light i (after the opaque objects; the depth
// buffer holds what the camera sees). Planar: each receiver plane's visible
// pixels are marked with its number (the plane redrawn with GL_LEQUAL:
// invariant positions give the same depth), then every other caster,
// projected onto that plane from the light, sets bit 7 of the pixels
// marked with that number (once however many triangles overlap; no depth
// test, so no z-fighting with the plane). Lit: bit 7 clear. Volume: z-fail counting (Carmack's
// reverse; Everitt & Kilgard 2002): back faces of the volumes increment,
// front faces decrement where they lie behind the visible surface; depth
// clamping keeps the far caps at infinity; lit: stencil == 0.
Status Renderer::Impl::maskLight(std::size_t i) {
    const scene::Light& l = lights[i];
    glClearStencil(0);
    glStencilMask(0xFF);
    glClear(GL_STENCIL_BUFFER_BIT);
    glEnable(GL_STENCIL_TEST);
    glColorMask(GL_FALSE, GL_FALSE, GL_FALSE, GL_FALSE);
    glDepthMask(GL_FALSE);
    glDisable(GL_CULL_FACE);
    const Program& p = stencilProgram;
    glUseProgram(p.id);
    setMat4(p, "uViewProj", viewProj);
    const glm::vec4 off(0, 0, 0, 1);
    glUniform4fv(p.uniform("uClip0"), 1, glm::value_ptr(off));
    glUniform4fv(p.uniform("uClip1"), 1, glm::value_ptr(off));
    char name[96];
    if (l.shadow == scene::ShadowTechnique::planar) {
        int receiver = 0, projected = 0;
        for (std::size_t r = 0; r < items.size(); ++r) {
            const DrawItem& rit = items[r];
            if (!rit.receiverPlane || opacityOf(rit) < 1.0) continue;
            const GLint id = 1 + (receiver++ % 127);
            glEnable(GL_DEPTH_TEST);
            glDepthFunc(GL_LEQUAL);
            glStencilFunc(GL_ALWAYS, id, 0xFF);
            glStencilOp(GL_KEEP, GL_KEEP, GL_REPLACE);
            setMat4(p, "uWorldFromObject", rit.worldFromObject);
            setMat4(p, "uCasterWorld", rit.worldFromObject);
            glBindVertexArray(meshes.at(rit.mesh).vao);
            glDrawElements(GL_TRIANGLES, static_cast<GLsizei>(rit.mesh->indices.size()), GL_UNSIGNED_INT, nullptr);
            // the casters, flattened onto it
            const glm::dvec4 plane = scene::worldPlane(rit.worldFromObject);
            const glm::dmat4 flatten = scene::planarShadowMatrix(plane, l);
            const scene::PlanarClip clip = scene::planarClip(plane, l);
            const glm::vec4 c0(clip.side), c1(clip.light);
            glUniform4fv(p.uniform("uClip0"), 1, glm::value_ptr(c0));
            glUniform4fv(p.uniform("uClip1"), 1, glm::value_ptr(c1));
            glEnable(GL_CLIP_DISTANCE0);
            glEnable(GL_CLIP_DISTANCE1);
            glDisable(GL_DEPTH_TEST);
            // the test compares the low 7 bits with the id, the write sets bit 7 only
            glStencilFunc(GL_EQUAL, id | 0x80, 0x7F);
            glStencilMask(0x80);
            glStencilOp(GL_KEEP, GL_KEEP, GL_REPLACE);
            for (std::size_t c = 0; c < items.size(); ++c) {
                const DrawItem& cit = items[c];
                if (c == r || !cit.castShadow) continue;
                setMat4(p, "uWorldFromObject", flatten * cit.worldFromObject);
                setMat4(p, "uCasterWorld", cit.worldFromObject);
                glBindVertexArray(meshes.at(cit.mesh).vao);
                glDrawElements(GL_TRIANGLES, static_cast<GLsizei>(cit.mesh->indices.size()), GL_UNSIGNED_INT,
                               nullptr);
                ++projected;
            }
            glDisable(GL_CLIP_DISTANCE0);
            glDisable(GL_CLIP_DISTANCE1);
            glStencilMask(0xFF);
            glUniform4fv(p.uniform("uClip0"), 1, glm::value_ptr(off));
            glUniform4fv(p.uniform("uClip1"), 1, glm::value_ptr(off));
        }
        glStencilFunc(GL_EQUAL, 0, 0x80);  // lit: bit 7 clear
        std::snprintf(name, sizeof name, "planar shadow light %d (%d receivers, %d projections)", lightIndex[i],
                      receiver, projected);
    } else {
        const glm::dmat4 id(1.0);
        setMat4(p, "uWorldFromObject", id);
        setMat4(p, "uCasterWorld", id);
        glEnable(GL_DEPTH_TEST);
        glDepthFunc(GL_LESS);
        glEnable(GL_DEPTH_CLAMP);
        glStencilFunc(GL_ALWAYS, 0, 0xFF);
        glStencilOpSeparate(GL_BACK, GL_KEEP, GL_INCR_WRAP, GL_KEEP);
        glStencilOpSeparate(GL_FRONT, GL_KEEP, GL_DECR_WRAP, GL_KEEP);
        glBindVertexArray(volumes[i].vao);
        glDrawArrays(GL_TRIANGLES, 0, volumes[i].count);
        glDisable(GL_DEPTH_CLAMP);
        glStencilFunc(GL_EQUAL, 0, 0xFF);
        std::snprintf(name, sizeof name, "shadow volume light %d (%zu triangles)", lightIndex[i], volumeTriangles[i]);
    }
    passes.push_back(name);
    glStencilOp(GL_KEEP, GL_KEEP, GL_KEEP);
    glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
    // The light's own target added where the stencil test passes.
    const GLenum bufs[1] = {GL_COLOR_ATTACHMENT0};
    glDrawBuffers(1, bufs);
    glDisable(GL_DEPTH_TEST);
    glEnable(GL_BLEND);
    glBlendFunc(GL_ONE, GL_ONE);
    glUseProgram(compositeProgram.id);
    glActiveTexture(GL_TEXTURE0 + compositeUnit);
    glBindTexture(GL_TEXTURE_2D, ss.masked[i]);
    glUniform1i(compositeProgram.uniform("uLight"), compositeUnit);
    glBindVertexArray(emptyVao);
    glDrawArrays(GL_TRIANGLES, 0, 3);
    glDisable(GL_BLEND);
    glDisable(GL_STENCIL_TEST);
    restoreDrawBuffers();
    return ctx->checkErrors("stencil-masked light");
}

void Renderer::Impl::restoreDrawBuffers() {
    GLenum bufs[8] = {GL_COLOR_ATTACHMENT0, GL_NONE, GL_NONE, GL_NONE, GL_NONE, GL_NONE, GL_NONE, GL_NONE};
    if (setup.aovs) bufs[1] = GL_COLOR_ATTACHMENT1, bufs[2] = GL_COLOR_ATTACHMENT2;
    for (int k = 0; k < maskedLights; ++k) bufs[3 + k] = GL_COLOR_ATTACHMENT3 + k;
    glDrawBuffers(maskedLights ? 3 + maskedLights : setup.aovs ? 3 : 1, bufs);
}

// Transparent objects over the opaque image (depth test on, no depth
// writes). Sorted: back to front by the view depth of their bounds' centre,
// closed ones back faces first; blended C = k C_object + (1 - k) C_behind.
// OIT: every transparent surface accumulated once in any order, then one
// composite (oit_composite_frag.glsl).
Status Renderer::Impl::drawTransparent() {
    if (transparentItems.empty()) return okStatus();
    const bool oitMode = setup.transparency == scene::TransparencyMode::oit;
    std::vector<std::pair<double, std::size_t>> order;
    for (std::size_t k : transparentItems) {
        order.push_back({(view * glm::dvec4(itemBounds[k].centre(), 1.0)).z, k});  // more negative = farther
    }
    std::stable_sort(order.begin(), order.end());
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LESS);
    glDepthMask(GL_FALSE);
    glEnable(GL_BLEND);
    if (oitMode) {
        glBindFramebuffer(GL_FRAMEBUFFER, oit.fbo);
        const float zero[4] = {0, 0, 0, 0}, one[4] = {1, 1, 1, 1};
        glClearBufferfv(GL_COLOR, 0, zero);
        glClearBufferfv(GL_COLOR, 1, one);
        glBlendFunci(0, GL_ONE, GL_ONE);
        glBlendFunci(1, GL_ZERO, GL_ONE_MINUS_SRC_COLOR);
    } else {
        const GLenum bufs[1] = {GL_COLOR_ATTACHMENT0};
        glDrawBuffers(1, bufs);
        glBlendFuncSeparate(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA, GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
    }
    const SurfacePass pass = oitMode ? SurfacePass::oit : SurfacePass::sorted;
    for (const auto& [z, k] : order) {
        const DrawItem& it = items[k];
        const bool closed = it.cullBackFaces || scene::analyticWorldSphere(*it.mesh, it.worldFromObject).has_value();
        if (closed) {
            if (auto s = drawItems({k}, pass, GL_FRONT, true); !s) return s;
            if (auto s = drawItems({k}, pass, GL_BACK, false); !s) return s;
        } else if (auto s = drawItems({k}, pass, 0, false); !s) {
            return s;
        }
    }
    if (oitMode) {
        glBindFramebuffer(GL_FRAMEBUFFER, ss.fbo);
        const GLenum bufs[1] = {GL_COLOR_ATTACHMENT0};
        glDrawBuffers(1, bufs);
        glDisable(GL_DEPTH_TEST);
        glBlendFuncSeparate(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA, GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
        glUseProgram(oitProgram.id);
        glActiveTexture(GL_TEXTURE0 + compositeUnit);
        glBindTexture(GL_TEXTURE_2D, oit.accum);
        glActiveTexture(GL_TEXTURE0 + compositeUnit + 1);
        glBindTexture(GL_TEXTURE_2D, oit.reveal);
        glUniform1i(oitProgram.uniform("uAccum"), compositeUnit);
        glUniform1i(oitProgram.uniform("uReveal"), compositeUnit + 1);
        glBindVertexArray(emptyVao);
        glDrawArrays(GL_TRIANGLES, 0, 3);
    }
    glDisable(GL_BLEND);
    glDepthMask(GL_TRUE);
    restoreDrawBuffers();
    passes.push_back(std::string(oitMode ? "transparent oit (" : "transparent sorted (") +
                     std::to_string(transparentItems.size()) + " objects)");
    return ctx->checkErrors(oitMode ? "transparent objects (oit)" : "transparent objects");
}

// The shadow volumes as lines (finite length), over the image.
Status Renderer::Impl::drawWireframes() {
    const Program& p = stencilProgram;
    glUseProgram(p.id);
    setMat4(p, "uViewProj", viewProj);
    const glm::dmat4 id(1.0);
    setMat4(p, "uWorldFromObject", id);
    setMat4(p, "uCasterWorld", id);
    const glm::vec4 off(0, 0, 0, 1), colour(1.0f, 0.55f, 0.1f, 1.0f);
    glUniform4fv(p.uniform("uClip0"), 1, glm::value_ptr(off));
    glUniform4fv(p.uniform("uClip1"), 1, glm::value_ptr(off));
    glUniform4fv(p.uniform("uColor"), 1, glm::value_ptr(colour));
    const GLenum bufs[1] = {GL_COLOR_ATTACHMENT0};
    glDrawBuffers(1, bufs);
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LEQUAL);
    glDepthMask(GL_FALSE);
    glPolygonMode(GL_FRONT_AND_BACK, GL_LINE);
    bool any = false;
    for (std::size_t i = 0; i < lights.size(); ++i) {
        if (!wireframes[i].count) continue;
        glBindVertexArray(wireframes[i].vao);
        glDrawArrays(GL_TRIANGLES, 0, wireframes[i].count);
        any = true;
    }
    glPolygonMode(GL_FRONT_AND_BACK, GL_FILL);
    glDepthMask(GL_TRUE);
    restoreDrawBuffers();
    if (any) passes.push_back("shadow volume wireframes");
    return ctx->checkErrors("shadow volume wireframes");
}

Result<Frame> Renderer::render() {
    Impl& I = *impl_;
    const RenderSetup& S = I.setup;
    I.passes.clear();
    // Bind every product once.
    for (auto& [k, tex] : I.productTextures) {
        glActiveTexture(GL_TEXTURE0 + I.productUnits[k]);
        const ProductKind kind = I.products->items[k].plan.key.kind;
        glBindTexture(kind == ProductKind::sphereMap || kind == ProductKind::dfg ? GL_TEXTURE_2D : GL_TEXTURE_CUBE_MAP,
                      tex);
    }
    if (auto s = I.drawShadowMaps(); !s) return s.error();
    for (std::size_t i = 0; i < I.lights.size(); ++i) {
        if (!I.maps[i]) continue;
        glActiveTexture(GL_TEXTURE0 + I.maps[i]->unit);
        glBindTexture(I.maps[i]->frame.cube ? GL_TEXTURE_CUBE_MAP : GL_TEXTURE_2D, I.maps[i]->tex);
    }
    glBindFramebuffer(GL_FRAMEBUFFER, I.ss.fbo);
    glViewport(0, 0, I.ss.width, I.ss.height);
    I.restoreDrawBuffers();
    const auto& bg = S.background;
    if (bg.kind == scene::BackgroundKind::color)
        glClearColor(float(bg.color[0]), float(bg.color[1]), float(bg.color[2]), 1.0f);
    else
        glClearColor(0, 0, 0, 0);
    glClearDepth(1.0);
    glDepthMask(GL_TRUE);
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT | (I.maskedLights ? GL_STENCIL_BUFFER_BIT : 0));
    {
        const float zero[4] = {0, 0, 0, 0};
        if (S.aovs) {
            glClearBufferfv(GL_COLOR, 1, zero);
            glClearBufferfv(GL_COLOR, 2, zero);
        }
        for (int k = 0; k < I.maskedLights; ++k) glClearBufferfv(GL_COLOR, 3 + k, zero);
    }
    if (auto s = I.ctx->checkErrors("clear"); !s) return s.error();

    // Opaque objects.
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LESS);
    if (auto s = I.drawItems(I.opaqueItems, SurfacePass::opaque, 0, false); !s) return s.error();
    I.passes.push_back("objects (" + std::to_string(I.opaqueItems.size()) + ")");
    if (auto s = I.ctx->checkErrors("objects"); !s) return s.error();
    for (int i = 0; i < I.maskedLights; ++i)
        if (auto s = I.maskLight(static_cast<std::size_t>(i)); !s) return s.error();

    // Background: at the far plane, only where no object is.
    if (I.hasBackground) {
        const ProductKey key = bg.kind == scene::BackgroundKind::probe
                                   ? ProductKey{ProductKind::radianceCube}
                                   : ProductKey{ProductKind::filteredCube, FilterKernel::ggx, bg.roughness, 0};
        auto u = I.unitOf(key);
        if (!u) return u.error();
        const Program& p = I.background;
        const GLenum bufs[1] = {GL_COLOR_ATTACHMENT0};
        glDrawBuffers(1, bufs);
        glUseProgram(p.id);
        glUniform1i(p.uniform("uBackground"), *u);
        setMat4(p, "uWorldFromClip", glm::inverse(I.viewProj));
        setMat3(p, "uFileFromWorld", S.fileFromWorld);
        glUniform1f(p.uniform("uProbeScale"), float(S.probeScale));
        glUniform3f(p.uniform("uCameraPos"), float(S.camera.position.x), float(S.camera.position.y),
                    float(S.camera.position.z));
        glUniform2f(p.uniform("uViewport"), float(I.ss.width), float(I.ss.height));
        glEnable(GL_DEPTH_TEST);
        glDepthFunc(GL_LEQUAL);
        glDepthMask(GL_FALSE);
        glBindVertexArray(I.emptyVao);
        glDrawArrays(GL_TRIANGLES, 0, 3);
        glDepthMask(GL_TRUE);
        I.restoreDrawBuffers();
        I.passes.push_back("background");
        if (auto s = I.ctx->checkErrors("background"); !s) return s.error();
    }
    if (S.showVolumes)
        if (auto s = I.drawWireframes(); !s) return s.error();
    if (auto s = I.drawTransparent(); !s) return s.error();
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
        I.passes.push_back("resolve " + std::to_string(S.samples) + "x" + std::to_string(S.samples));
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
