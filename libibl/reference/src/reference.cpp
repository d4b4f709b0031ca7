// The CPU reference renderer (reference.h has the model and its formulas).
#include "ibl/reference/reference.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <numbers>
#include <optional>
#include <tuple>

#include <embree3/rtcore.h>
#include <glm/geometric.hpp>
#include <glm/trigonometric.hpp>
#include <glm/mat3x3.hpp>
#include <glm/matrix.hpp>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "ibl/convert.h"
#include "ibl/scene/lightmap.h"
#include "ibl/scene/shadows.h"
#include "ibl/dfg.h"
#include "ibl/filter.h"

namespace ibl::reference {
namespace {

using glm::dvec2;
using glm::dvec3;
using glm::dvec4;
using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }
constexpr int kTile = 16;
// Sobol replicates per integral: the standard error then has 31 degrees of
// freedom (0.5% of pixels beyond 3 standard errors; integrate.h's 8 give 2%).
constexpr int kReplicates = 32;
// Kernel quadratures over the pyramid level with texels <= 1/16 of the
// kernel's width (filter.h FilterReference; measured within 2.5e-3 of every
// texel on sunrise, test ReferenceRender.CoarseKernelQuadratureIsCloseToEveryTexel).
constexpr double kKernelTexelFraction = 1.0 / 16.0;

std::uint64_t mix64(std::uint64_t x) {  // splitmix64's finaliser
    x += 0x9e3779b97f4a7c15ull;
    x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
    x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
    return x ^ (x >> 31);
}

// ---- Embree ------------------------------------------------------------------

// One Embree geometry per object: the triangles in world space, or the exact
// sphere where the GL ray-casts it.
struct Geometry {
    const Object* object = nullptr;
    bool sphere = false;
    dvec3 centre{0.0};
    double radius = 0.0;
    std::vector<dvec3> P, N;  // world positions and unit normals, per vertex
    std::vector<dvec4> T;     // world tangents (w = handedness), per vertex, or empty
    std::vector<int> triangleMaterial;  // MeshPart::material of each triangle
};

struct EmbreeScene {
    RTCDevice device = nullptr;
    RTCScene scene = nullptr;
    ~EmbreeScene() {
        if (scene) rtcReleaseScene(scene);
        if (device) rtcReleaseDevice(device);
    }
    std::string error(const char* what) const {
        const RTCError e = device ? rtcGetDeviceError(device) : RTC_ERROR_UNKNOWN;
        return std::string("reference: Embree ") + what + " failed (error " + std::to_string(int(e)) + ")";
    }
};

Status buildScene(const std::vector<Object>& objects, EmbreeScene& es, std::vector<Geometry>& geoms) {
    es.device = rtcNewDevice("threads=0");
    if (!es.device) return makeError("reference: cannot create the Embree device");
    es.scene = rtcNewScene(es.device);
    rtcSetSceneBuildQuality(es.scene, RTC_BUILD_QUALITY_HIGH);
    geoms.resize(objects.size());
    for (std::size_t k = 0; k < objects.size(); ++k) {
        const Object& o = objects[k];
        Geometry& g = geoms[k];
        g.object = &o;
        RTCGeometry geom;
        if (const auto ws = scene::analyticWorldSphere(*o.mesh, o.worldFromObject)) {
            g.sphere = true;
            g.centre = ws->centre;
            g.radius = ws->radius;
            geom = rtcNewGeometry(es.device, RTC_GEOMETRY_TYPE_SPHERE_POINT);
            auto* v = static_cast<float*>(
                rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT4, 4 * sizeof(float), 1));
            if (!v) return makeError(es.error("sphere buffer"));
            // Embree's float sphere, a hair larger so that it never misses
            // a ray the exact sphere takes (the hit is refined in double).
            v[0] = float(g.centre.x), v[1] = float(g.centre.y), v[2] = float(g.centre.z);
            v[3] = float(g.radius * (1.0 + 1e-5));
        } else {
            const scene::Mesh& m = *o.mesh;
            const glm::dmat3 L(o.worldFromObject);
            const glm::dmat3 nrm = glm::transpose(glm::inverse(L));
            const double det = glm::determinant(L);
            g.P.resize(m.positions.size());
            g.N.resize(m.positions.size());
            for (std::size_t i = 0; i < m.positions.size(); ++i) {
                g.P[i] = dvec3(o.worldFromObject * dvec4(dvec3(m.positions[i]), 1.0));
                g.N[i] = glm::normalize(nrm * dvec3(m.normals[i]));
            }
            if (!m.tangents.empty()) {
                g.T.resize(m.tangents.size());
                for (std::size_t i = 0; i < m.tangents.size(); ++i)
                    g.T[i] = dvec4(L * dvec3(m.tangents[i]), det < 0 ? -m.tangents[i].w : m.tangents[i].w);
            }
            g.triangleMaterial.assign(m.triangleCount(), -1);
            for (const scene::MeshPart& part : m.parts)
                for (std::uint32_t t = part.firstIndex / 3; t < (part.firstIndex + part.indexCount) / 3; ++t)
                    g.triangleMaterial[t] = part.material;
            geom = rtcNewGeometry(es.device, RTC_GEOMETRY_TYPE_TRIANGLE);
            auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                                  3 * sizeof(float), g.P.size()));
            auto* idx = static_cast<unsigned*>(rtcSetNewGeometryBuffer(
                geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned), m.triangleCount()));
            if (!v || !idx) return makeError(es.error("mesh buffers"));
            for (std::size_t i = 0; i < g.P.size(); ++i)
                for (int c = 0; c < 3; ++c) v[3 * i + c] = float(g.P[i][c]);
            std::copy(m.indices.begin(), m.indices.end(), idx);
        }
        rtcCommitGeometry(geom);
        rtcAttachGeometryByID(es.scene, geom, static_cast<unsigned>(k));
        rtcReleaseGeometry(geom);
    }
    rtcCommitScene(es.scene);
    if (rtcGetDeviceError(es.device) != RTC_ERROR_NONE) return makeError(es.error("scene build"));
    return okStatus();
}

// A shadow ray from o along unit d up to tmax.
bool occludedWithin(const EmbreeScene& es, const dvec3& o, const dvec3& d, double tmax) {
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    RTCRay ray{};
    ray.org_x = float(o.x), ray.org_y = float(o.y), ray.org_z = float(o.z);
    ray.dir_x = float(d.x), ray.dir_y = float(d.y), ray.dir_z = float(d.z);
    ray.tnear = 0.0f;
    ray.tfar = std::isfinite(tmax) ? float(tmax) : std::numeric_limits<float>::infinity();
    ray.mask = ~0u;
    rtcOccluded1(es.scene, &ctx, &ray);
    return ray.tfar < 0.0f;  // Embree sets tfar = -inf on a hit
}

// ---- surfaces ----------------------------------------------------------------

struct Surface {
    const Geometry* geom = nullptr;
    int triangle = -1;
    dvec3 P{0.0}, N{0, 1, 0}, V{0, 0, 1};
    dvec2 uv{0.0};
    dvec3 T{0.0}, B{0.0};  // zero when the mesh has no tangents
};

// The nearest hit of the ray, as the GL shades it.
bool trace(const EmbreeScene& es, const std::vector<Geometry>& geoms, const dvec3& o, const dvec3& d, Surface& s) {
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    RTCRayHit rh{};
    rh.ray.org_x = float(o.x), rh.ray.org_y = float(o.y), rh.ray.org_z = float(o.z);
    rh.ray.dir_x = float(d.x), rh.ray.dir_y = float(d.y), rh.ray.dir_z = float(d.z);
    rh.ray.tnear = 0.0f;
    rh.ray.tfar = std::numeric_limits<float>::infinity();
    rh.ray.mask = ~0u;
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(es.scene, &ctx, &rh);
    if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return false;
    const Geometry& g = geoms[rh.hit.geomID];
    s.geom = &g;
    if (g.sphere) {
        // The GL's intersection (surface_main.glsl), in double.
        const dvec3 oc = o - g.centre;
        const double b = glm::dot(oc, d);
        const dvec3 q = oc - b * d;
        const double h = g.radius * g.radius - glm::dot(q, q);
        if (h < 0.0) return false;  // Embree's enlarged sphere only
        double t = -b - std::sqrt(h);
        if (t < 0.0) t = -b + std::sqrt(h);
        if (t < 0.0) return false;
        s.P = o + t * d;
        s.N = glm::normalize(s.P - g.centre);
        if (glm::dot(s.N, d) > 0.0) s.N = -s.N;
        s.triangle = -1;
    } else {
        const std::uint32_t t = rh.hit.primID;
        const std::uint32_t* tri = &g.object->mesh->indices[3 * t];
        const double u = rh.hit.u, v = rh.hit.v, w = 1.0 - u - v;
        s.triangle = static_cast<int>(t);
        s.P = w * g.P[tri[0]] + u * g.P[tri[1]] + v * g.P[tri[2]];
        s.N = glm::normalize(w * g.N[tri[0]] + u * g.N[tri[1]] + v * g.N[tri[2]]);
        const dvec3 ng = glm::cross(g.P[tri[1]] - g.P[tri[0]], g.P[tri[2]] - g.P[tri[0]]);
        const bool front = glm::dot(ng, d) < 0.0;  // counter-clockwise seen from the eye
        if (!front) s.N = -s.N;
        const scene::Mesh& m = *g.object->mesh;
        if (!m.uv0.empty())
            s.uv = w * dvec2(m.uv0[tri[0]]) + u * dvec2(m.uv0[tri[1]]) + v * dvec2(m.uv0[tri[2]]);
        if (!g.T.empty()) {
            const dvec4 tw = w * g.T[tri[0]] + u * g.T[tri[1]] + v * g.T[tri[2]];
            const dvec3 tt = dvec3(tw) - s.N * glm::dot(s.N, dvec3(tw));
            const double tl = glm::length(tt);
            s.T = tl > 1e-8 ? tt / tl : dvec3(0.0);
            s.B = (tw.w < 0.0 ? -1.0 : 1.0) * glm::cross(s.N, s.T);
        }
    }
    s.V = -d;
    return true;
}

// Bilinear, repeat, level 0 (glTF textures are RGBA float, row 0 at v = 0).
std::array<double, 4> textureAt(const Image& img, dvec2 uv) {
    const double x = uv.x * img.width - 0.5, y = uv.y * img.height - 0.5;
    const double fx = std::floor(x), fy = std::floor(y);
    const double ax = x - fx, ay = y - fy;
    auto wrap = [](long long i, int n) { return static_cast<int>(((i % n) + n) % n); };
    std::array<double, 4> out{0, 0, 0, 0};
    for (int dy = 0; dy < 2; ++dy)
        for (int dx = 0; dx < 2; ++dx) {
            const float* p = img.at(wrap(static_cast<long long>(fx) + dx, img.width),
                                    wrap(static_cast<long long>(fy) + dy, img.height));
            const double wgt = (dx ? ax : 1 - ax) * (dy ? ay : 1 - ay);
            for (int c = 0; c < 4; ++c) out[c] += wgt * p[c];
        }
    return out;
}

// ---- the integrals of a tile ----------------------------------------------------

// A Monte Carlo integral a supersample needs: Lo += weight * integrate(brdf, q).
struct Integral {
    int group = 0;
    int sub = 0;  // supersample index within the tile
    Query q;
    dvec3 origin{0.0};  // occlusion: the shadow rays' origin (world)
    Rgb weight{0, 0, 0};
    Rgb mean{0, 0, 0}, var{0, 0, 0};  // var: the squared standard error of mean
    long long n = 0;
};

struct GroupKey {
    int kind;
    double exponent, roughness, f0r, f0g, f0b;
    bool operator<(const GroupKey& o) const {
        return std::tie(kind, exponent, roughness, f0r, f0g, f0b) <
               std::tie(o.kind, o.exponent, o.roughness, o.f0r, o.f0g, o.f0b);
    }
};

struct TileWork {
    std::vector<Rgb> det;          // deterministic part per supersample
    std::vector<float> covered;    // 1 where an object was hit
    std::vector<int> pixelOfSub;   // tile-local pixel index
    std::vector<Integral> integrals;
    std::vector<Brdf> groups;
    std::map<GroupKey, int> groupIndex;
    int addGroup(const Brdf& b) {
        const GroupKey k{int(b.kind), b.exponent, b.roughness, b.f0[0], b.f0[1], b.f0[2]};
        auto [it, fresh] = groupIndex.emplace(k, int(groups.size()));
        if (fresh) groups.push_back(b);
        return it->second;
    }
    void clear() {
        det.clear(), covered.clear(), pixelOfSub.clear(), integrals.clear(), groups.clear(), groupIndex.clear();
    }
};

struct Renderer {
    const Setup& S;
    const Options& opt;
    Layout layout;
    Image probe;  // scaled by probeScale
    std::optional<PreparedProbe> prepared;
    EmbreeScene es;
    std::vector<Geometry> geoms;
    std::map<const scene::Material*, FilterReference> glossyRefs;
    std::optional<FilterReference> blurredBackground;

    Renderer(const Setup& s, const Options& o) : S(s), opt(o) {}

    Rgb radiance(const dvec3& world) const {
        float px[3];
        sampleBilinear(probe, layout, S.fileFromWorld * world, px);
        return {px[0], px[1], px[2]};
    }
    dvec3 file(const dvec3& world) const { return glm::normalize(S.fileFromWorld * world); }

    Rgb background(const dvec3& d) const {
        switch (S.background.kind) {
            case scene::BackgroundKind::probe: return radiance(d);
            case scene::BackgroundKind::blurred: {
                Rgb v;
                blurredBackground->at(file(d), v.data());
                return v;
            }
            case scene::BackgroundKind::color: return S.background.color;
            case scene::BackgroundKind::transparent: return {0, 0, 0};
        }
        return {0, 0, 0};
    }

    static FilterOptions glossyOptions(const scene::Material& m) {
        FilterOptions f;
        if (m.type == scene::MaterialType::chrome) {
            f.kernel = FilterKernel::chrome;
            f.sharpness = kChromeSharpness;
            return f;
        }
        switch (m.kernel) {
            case scene::GlossyKernel::phong: f.kernel = FilterKernel::phong, f.exponent = m.exponent; break;
            case scene::GlossyKernel::gauss: f.kernel = FilterKernel::gauss, f.sharpness = m.sharpness; break;
            case scene::GlossyKernel::ggx: f.kernel = FilterKernel::ggx, f.roughness = m.roughness; break;
        }
        return f;
    }
    static bool glossyByIntegrate(const scene::Material& m) {
        return m.type == scene::MaterialType::glossy && m.kernel == scene::GlossyKernel::phong && m.exponent >= 1.0;
    }

    Status prepare(const Image& src, const std::vector<Object>& objects) {
        // One RGB copy scaled by 2^exposure (alpha, the texels with no data,
        // is the layout's business).
        probe.allocate(src.width, src.height, 3);
        for (std::size_t k = 0; k < src.pixelCount(); ++k)
            for (int c = 0; c < 3; ++c)
                probe.pixels[3 * k + c] = static_cast<float>(src.pixels[src.channels * k + c] * S.probeScale);
        auto pp = PreparedProbe::create(probe, layout);
        if (!pp) return pp.error();
        prepared = std::move(pp.value());
        for (const Object& o : objects) {
            const scene::Material* m = o.material;
            if (!m || glossyRefs.count(m)) continue;
            if ((m->type == scene::MaterialType::glossy && !glossyByIntegrate(*m)) ||
                m->type == scene::MaterialType::chrome) {
                FilterOptions f = glossyOptions(*m);
                f.exec = opt.exec;
                f.exec.progress = nullptr;
                auto r = FilterReference::create(probe, layout, f, kKernelTexelFraction);
                if (!r) return r.error();
                glossyRefs.emplace(m, std::move(r.value()));
            }
        }
        if (S.background.kind == scene::BackgroundKind::blurred) {
            FilterOptions f;
            f.kernel = FilterKernel::ggx;
            f.roughness = S.background.roughness;
            auto r = FilterReference::create(probe, layout, f, kKernelTexelFraction);
            if (!r) return r.error();
            blurredBackground = std::move(r.value());
        }
        return buildScene(objects, es, geoms);
    }

    bool occluded(const dvec3& o, const dvec3& d) const {
        return occludedWithin(es, o, d, std::numeric_limits<double>::infinity());
    }

    // n bent towards v until n.v >= 1e-4 (the pbr shader's clamp).
    static dvec3 bend(dvec3 n, const dvec3& v) {
        const double nv = glm::dot(n, v);
        if (nv >= 1e-4) return n;
        return glm::normalize(n + (2e-4 - nv) * v);
    }

    // The supersample's deterministic part and its integrals.
    void shade(const Surface& s, int sub, TileWork& w) const {
        Rgb& det = w.det[sub];
        const scene::Material* m = s.geom->object->material;
        // shadow rays start off the surface on the viewer's side
        const dvec3 origin = s.P + (1e-4 * std::max(1.0, glm::length(s.P))) * s.N;
        auto add = [&](const Brdf& b, const dvec3& n, const dvec3& v, const Rgb& weight) {
            Integral in;
            in.group = w.addGroup(b);
            in.sub = sub;
            in.q = Query{file(n), file(v)};
            in.origin = origin;
            in.weight = weight;
            w.integrals.push_back(in);
        };
        const dvec3 r = 2.0 * glm::dot(s.N, s.V) * s.N - s.V;
        if (m) {
            switch (m->type) {
                case scene::MaterialType::mirror:
                case scene::MaterialType::spheremap: {
                    const Rgb L = radiance(r);
                    for (int c = 0; c < 3; ++c) det[c] = m->tint[c] * L[c];
                    return;
                }
                case scene::MaterialType::glossy:
                case scene::MaterialType::chrome: {
                    if (glossyByIntegrate(*m)) {
                        Brdf b;
                        b.kind = BrdfKind::phong;
                        b.exponent = m->exponent - 1.0;
                        const dvec3 rn = glm::normalize(r);
                        add(b, rn, rn, m->tint);
                        return;
                    }
                    Rgb k;
                    glossyRefs.at(m).at(file(r), k.data());
                    for (int c = 0; c < 3; ++c) det[c] = m->tint[c] * k[c];
                    return;
                }
                case scene::MaterialType::diffuse: {
                    Brdf b;  // lambert, albedo 1: E(n) / pi
                    add(b, s.N, s.N, m->albedo);
                    return;
                }
                case scene::MaterialType::pbr:
                    pbr(s, m->baseColor, m->metallic, m->roughness, m->multiscatter, {0, 0, 0}, 1.0, 1.0, det, add);
                    return;
                case scene::MaterialType::flat: det = m->color; return;
            }
            return;
        }
        // The mesh's own glTF material (glTF's default where a part has none).
        const scene::Mesh& mesh = *s.geom->object->mesh;
        const int mi = s.triangle >= 0 ? s.geom->triangleMaterial[s.triangle] : -1;
        static const scene::MeshMaterial kDefault;
        const scene::MeshMaterial& mm = mi >= 0 ? mesh.materials[mi] : kDefault;
        Rgb base{mm.baseColorFactor[0], mm.baseColorFactor[1], mm.baseColorFactor[2]};
        double metallic = mm.metallicFactor, p = mm.roughnessFactor, ao = 1.0;
        Rgb emissive = mm.emissiveFactor;
        Surface t = s;
        if (mm.baseColorTexture >= 0) {
            const auto tx = textureAt(mesh.textures[mm.baseColorTexture], s.uv);
            for (int c = 0; c < 3; ++c) base[c] *= tx[c];
        }
        if (mm.metallicRoughnessTexture >= 0) {
            const auto tx = textureAt(mesh.textures[mm.metallicRoughnessTexture], s.uv);
            p *= tx[1];
            metallic *= tx[2];
        }
        if (mm.normalTexture >= 0 && s.T != dvec3(0.0)) {
            const auto tx = textureAt(mesh.textures[mm.normalTexture], s.uv);
            dvec3 tn(tx[0] * 2 - 1, tx[1] * 2 - 1, tx[2] * 2 - 1);
            tn.x *= mm.normalScale, tn.y *= mm.normalScale;
            t.N = glm::normalize(s.T * tn.x + s.B * tn.y + s.N * tn.z);
        }
        if (mm.occlusionTexture >= 0) ao = textureAt(mesh.textures[mm.occlusionTexture], s.uv)[0];
        if (mm.emissiveTexture >= 0) {
            const auto tx = textureAt(mesh.textures[mm.emissiveTexture], s.uv);
            for (int c = 0; c < 3; ++c) emissive[c] *= tx[c];
        }
        pbr(t, base, metallic, p, true, emissive, ao, mm.occlusionStrength, det, add);
    }

    template <class Add>
    static void pbr(const Surface& s, const Rgb& base, double metallic, double p, bool multiscatter,
                    const Rgb& emissive, double ao, double aoStrength, Rgb& det, Add&& add) {
        p = std::clamp(p, 0.0, 1.0);
        const dvec3 n = bend(s.N, s.V);
        const double nv = std::clamp(glm::dot(n, s.V), 1e-4, 1.0);
        const auto ab = dfgIntegrate(nv, p);
        const double occ = 1.0 + aoStrength * (ao - 1.0);  // mix(lo, lo ao, strength)
        Brdf spec;
        spec.kind = BrdfKind::ggx;
        spec.roughness = p;
        Rgb diffuseWeight, specWeight;
        for (int c = 0; c < 3; ++c) {
            const double f0 = 0.04 + (base[c] - 0.04) * metallic;
            const double cDiff = base[c] * (1.0 - metallic);
            spec.f0[c] = f0;
            const double fssEss = f0 * ab[0] + ab[1];
            if (multiscatter) {
                const double ess = ab[0] + ab[1], ems = 1.0 - ess;
                const double favg = f0 + (1.0 - f0) / 21.0;
                const double fms = fssEss * favg / (1.0 - ems * favg);
                diffuseWeight[c] = fms * ems + cDiff * (1.0 - fssEss - fms * ems);
            } else {
                diffuseWeight[c] = cDiff * (1.0 - fssEss);
            }
            diffuseWeight[c] *= occ;
            specWeight[c] = occ;
            det[c] = emissive[c];
        }
        add(spec, n, s.V, specWeight);
        add(Brdf{}, n, n, diffuseWeight);
    }

    // Evaluates the listed integrals with `samples` each (seeded by tile,
    // round and group), combining with their earlier rounds.
    Status evaluate(TileWork& w, const std::vector<int>& which, int samples, std::uint64_t tile, int round,
                    long long& integrals, long long& mcSamples) const {
        std::vector<std::vector<int>> byGroup(w.groups.size());
        for (int i : which) byGroup[w.integrals[i].group].push_back(i);
        for (std::size_t g = 0; g < byGroup.size(); ++g) {
            if (byGroup[g].empty()) continue;
            std::vector<Query> qs;
            qs.reserve(byGroup[g].size());
            for (int i : byGroup[g]) qs.push_back(w.integrals[i].q);
            IntegrateOptions io;
            io.method = opt.method;
            io.samples = samples;
            io.sun = opt.sun;
            io.replicates = kReplicates;
            io.seed = mix64(opt.seed ^ mix64(tile * 0x100000001b3ull + std::uint64_t(round) * 0x9e37u + g));
            io.exec.threads = 0;  // nested in the tile loop: TBB composes
            if (opt.occlusion) {
                io.sun = SunMode::off;
                const std::vector<int>& members = byGroup[g];
                const glm::dmat3 worldFromFile = glm::transpose(S.fileFromWorld);
                io.visibility = [&, worldFromFile](std::size_t k, const dvec3& l) {
                    return occluded(w.integrals[members[k]].origin, worldFromFile * l) ? 0.0 : 1.0;
                };
            }
            auto run = integrate(*prepared, w.groups[g], io, qs);
            if (!run) return run.error();
            const bool mc = isMonteCarlo(opt.method);
            for (std::size_t k = 0; k < qs.size(); ++k) {
                Integral& in = w.integrals[byGroup[g][k]];
                const QueryResult& r = run.value().results[k];
                const double n1 = double(in.n), n2 = mc ? samples : 1.0, nt = n1 + n2;
                for (int c = 0; c < 3; ++c) {
                    const double v2 = mc ? r.stderror[c] * r.stderror[c] : 0.0;
                    in.mean[c] = (n1 * in.mean[c] + n2 * r.value[c]) / nt;
                    in.var[c] = (n1 * n1 * in.var[c] + n2 * n2 * v2) / (nt * nt);
                }
                in.n += static_cast<long long>(n2);
            }
            integrals += static_cast<long long>(qs.size());
            if (mc) mcSamples += static_cast<long long>(qs.size()) * samples;
        }
        return okStatus();
    }
};

}  // namespace

glm::dvec3 cameraRay(const scene::Camera& c, int width, int height, double px, double py) {
    const dvec3 f = glm::normalize(c.target - c.position);
    const dvec3 s = glm::normalize(glm::cross(f, c.up));
    const dvec3 u = glm::cross(s, f);
    const double t = std::tan(0.5 * c.fovYDeg * 3.14159265358979323846 / 180.0);
    const double aspect = double(width) / double(height);
    const double x = (2.0 * px / width - 1.0) * t * aspect, y = (1.0 - 2.0 * py / height) * t;
    return glm::normalize(f + x * s + y * u);
}

Result<Frame> render(const Setup& S, const Image& probe, Layout layout, const std::vector<Object>& objects,
                     const Options& opt) {
    const auto t0 = Clock::now();
    if (S.width < 1 || S.height < 1 || S.samples < 1) return makeError("reference: bad image size");
    if (opt.method != IntegrateMethod::reference && !isMonteCarlo(opt.method))
        return makeError(std::string("reference: method ") + integrateMethodName(opt.method) +
                         " is not an integral (use reference or a Monte Carlo method)");
    if (opt.samples < 1 || opt.maxSamples < opt.samples) return makeError("reference: samples must be in [1, maxSamples]");
    if (opt.occlusion && !isMonteCarlo(opt.method))
        return makeError("reference: occlusion needs a Monte Carlo method (shadow rays per sample)");
    if (!(opt.targetError >= 0.0) || !std::isfinite(opt.targetError))
        return makeError("reference: target error must be >= 0");
    for (const Object& o : objects)
        if (!o.mesh) return makeError("reference: an object without a mesh");
    Renderer R(S, opt);
    R.layout = layout;
    if (auto st = R.prepare(probe, objects); !st) return st.error();

    Frame fr;
    fr.color.allocate(S.width, S.height, 4, 0.0f);
    fr.stderror.allocate(S.width, S.height, 3, 0.0f);
    const int tilesX = (S.width + kTile - 1) / kTile, tilesY = (S.height + kTile - 1) / kTile;
    const int ss = S.samples;
    const bool mc = isMonteCarlo(opt.method);
    const bool transparent = S.background.kind == scene::BackgroundKind::transparent;
    fr.stats.setupSeconds = since(t0);

    std::atomic<long long> pixelsDone{0}, integrals{0}, mcSamples{0}, over{0};
    std::atomic<int> rounds{1};
    std::mutex failMutex;
    std::optional<Error> failure;
    std::vector<double> relErr(static_cast<std::size_t>(S.width) * S.height, 0.0);
    const long long total = static_cast<long long>(S.width) * S.height;

    auto body = [&] {
        tbb::parallel_for(tbb::blocked_range<int>(0, tilesX * tilesY, 1), [&](const tbb::blocked_range<int>& rg) {
            TileWork w;
            for (int tIndex = rg.begin(); tIndex < rg.end(); ++tIndex) {
                w.clear();
                const int tx0 = (tIndex % tilesX) * kTile, ty0 = (tIndex / tilesX) * kTile;
                const int tx1 = std::min(S.width, tx0 + kTile), ty1 = std::min(S.height, ty0 + kTile);
                const int tw = tx1 - tx0, np = tw * (ty1 - ty0);
                for (int y = ty0; y < ty1; ++y)
                    for (int x = tx0; x < tx1; ++x)
                        for (int j = 0; j < ss; ++j)
                            for (int i = 0; i < ss; ++i) {
                                const int sub = static_cast<int>(w.det.size());
                                w.det.push_back({0, 0, 0});
                                w.covered.push_back(0.0f);
                                w.pixelOfSub.push_back((y - ty0) * tw + (x - tx0));
                                const dvec3 d = cameraRay(S.camera, S.width, S.height, x + (i + 0.5) / ss,
                                                          y + (j + 0.5) / ss);
                                Surface s;
                                if (trace(R.es, R.geoms, S.camera.position, d, s)) {
                                    w.covered[sub] = 1.0f;
                                    R.shade(s, sub, w);
                                } else {
                                    w.det[sub] = R.background(d);
                                }
                            }
                long long nInt = 0, nSamp = 0;
                std::vector<int> which(w.integrals.size());
                for (std::size_t k = 0; k < which.size(); ++k) which[k] = static_cast<int>(k);
                int samples = opt.samples, round = 0;
                long long spent = 0;
                std::vector<Rgb> value(np), var(np);
                std::vector<double> rel(np, 0.0);
                while (true) {
                    if (!which.empty()) {
                        if (auto st = R.evaluate(w, which, samples, std::uint64_t(tIndex), round, nInt, nSamp); !st) {
                            std::lock_guard<std::mutex> lock(failMutex);
                            if (!failure) failure = st.error();
                            return;
                        }
                    }
                    spent += samples;
                    // pixel values and errors
                    std::fill(value.begin(), value.end(), Rgb{0, 0, 0});
                    std::fill(var.begin(), var.end(), Rgb{0, 0, 0});
                    for (std::size_t sub = 0; sub < w.det.size(); ++sub)
                        for (int c = 0; c < 3; ++c) value[w.pixelOfSub[sub]][c] += w.det[sub][c];
                    for (const Integral& in : w.integrals)
                        for (int c = 0; c < 3; ++c) {
                            value[w.pixelOfSub[in.sub]][c] += in.weight[c] * in.mean[c];
                            var[w.pixelOfSub[in.sub]][c] += in.weight[c] * in.weight[c] * in.var[c];
                        }
                    const double inv = 1.0 / (ss * ss);
                    for (int p = 0; p < np; ++p) {
                        double top = 0, worst = 0;
                        for (int c = 0; c < 3; ++c) top = std::max(top, std::abs(value[p][c]) * inv);
                        for (int c = 0; c < 3; ++c) {
                            const double v = std::abs(value[p][c]) * inv, se = std::sqrt(var[p][c]) * inv;
                            if (v > 1e-6 * top && v > 0) worst = std::max(worst, se / v);
                        }
                        rel[p] = worst;
                    }
                    if (!mc || !(opt.targetError > 0)) break;
                    const int next = samples * 2;
                    if (spent + next > opt.maxSamples) break;
                    std::vector<char> again(np, 0);
                    bool any = false;
                    for (int p = 0; p < np; ++p)
                        if (rel[p] > opt.targetError) again[p] = 1, any = true;
                    if (!any) break;
                    which.clear();
                    for (std::size_t k = 0; k < w.integrals.size(); ++k)
                        if (again[w.pixelOfSub[w.integrals[k].sub]]) which.push_back(static_cast<int>(k));
                    samples = next;
                    ++round;
                    int cur = rounds.load();
                    while (round + 1 > cur && !rounds.compare_exchange_weak(cur, round + 1)) {}
                }
                // write the tile
                const double inv = 1.0 / (ss * ss);
                std::vector<double> cover(np, 0.0);
                for (std::size_t sub = 0; sub < w.det.size(); ++sub) cover[w.pixelOfSub[sub]] += w.covered[sub];
                long long overHere = 0;
                for (int p = 0; p < np; ++p) {
                    const int x = tx0 + p % tw, y = ty0 + p / tw;
                    float* c = fr.color.at(x, y);
                    float* e = fr.stderror.at(x, y);
                    for (int k = 0; k < 3; ++k) {
                        c[k] = static_cast<float>(value[p][k] * inv);
                        e[k] = static_cast<float>(std::sqrt(var[p][k]) * inv);
                    }
                    c[3] = transparent ? static_cast<float>(cover[p] * inv) : 1.0f;
                    relErr[static_cast<std::size_t>(y) * S.width + x] = rel[p];
                    if (opt.targetError > 0 && rel[p] > opt.targetError) ++overHere;
                }
                over += overHere;
                integrals += nInt;
                mcSamples += nSamp;
                const long long d = pixelsDone.fetch_add(np) + np;
                if (opt.exec.progress) opt.exec.progress(double(d) / double(total));
            }
        });
    };
    if (opt.exec.threads > 0) {
        tbb::task_arena arena(opt.exec.threads);
        arena.execute(body);
    } else {
        body();
    }
    if (failure) return *failure;
    Stats& st = fr.stats;
    st.rays = total * ss * ss;
    st.integrals = integrals.load();
    st.mcSamples = mcSamples.load();
    st.rounds = rounds.load();
    st.pixelsOverTarget = over.load();
    double sum = 0;
    long long cnt = 0;
    for (double r : relErr) {
        st.maxRelError = std::max(st.maxRelError, r);
        if (r > 0) sum += r, ++cnt;
    }
    st.meanRelError = cnt ? sum / cnt : 0.0;
    st.detail = integrateMethodName(opt.method);
    if (mc) st.detail += " " + std::to_string(opt.samples) + " samples first round";
    if (opt.occlusion) st.detail += ", occlusion on";
    st.detail += std::string("; embree ") + RTC_VERSION_STRING;
    st.seconds = since(t0);
    return fr;
}

namespace {

// A light's irradiance at p on a surface facing it, and the unit direction
// towards it with the distance (infinite for directional lights).
Rgb lightIrradiance(const scene::Light& l, const dvec3& p, dvec3& toLight, double& dist) {
    Rgb e{l.color[0] * l.intensity, l.color[1] * l.intensity, l.color[2] * l.intensity};
    if (l.type == scene::LightType::directional) {
        toLight = -l.direction;
        dist = std::numeric_limits<double>::infinity();
        return e;
    }
    const dvec3 d = l.position - p;
    dist = glm::length(d);
    toLight = d / std::max(dist, 1e-300);
    double k = 1.0 / std::max(dist * dist, 1e-20);
    if (l.type == scene::LightType::spot) {
        const double co = std::cos(glm::radians(l.outerDeg)), ci = std::cos(glm::radians(l.innerDeg));
        const double f = std::clamp((glm::dot(-toLight, l.direction) - co) / std::max(ci - co, 1e-9), 0.0, 1.0);
        k *= f * f;
    }
    for (double& c : e) c *= k;
    return e;
}

}  // namespace

Result<Lightmap> bakeLightmap(const Setup& S, const Image& probe, Layout layout, const std::vector<Object>& objects,
                              const std::vector<scene::Light>& lights, std::size_t target, const LightmapOptions& opt) {
    const auto t0 = Clock::now();
    if (target >= objects.size() || !objects[target].mesh) return makeError("light map: no such object");
    if (!isMonteCarlo(opt.method)) return makeError("light map: the method must be a Monte Carlo one (shadow rays)");
    if (opt.samples < 1) return makeError("light map: samples must be >= 1");
    const Object& obj = objects[target];
    auto atlas = scene::lightmapAtlas(*obj.mesh, opt.size);
    if (!atlas) return atlas.error();
    const std::vector<scene::LightmapTexel> texels = scene::lightmapTexels(*obj.mesh, *atlas, obj.worldFromObject);
    EmbreeScene es;
    std::vector<Geometry> geoms;
    if (auto st = buildScene(objects, es, geoms); !st) return st.error();
    auto prepared = PreparedProbe::create(probe, layout);
    if (!prepared) return prepared.error();
    const glm::dmat3 worldFromFile = glm::transpose(S.fileFromWorld);

    std::vector<Query> queries(texels.size());
    std::vector<dvec3> origins(texels.size());
    for (std::size_t k = 0; k < texels.size(); ++k) {
        queries[k] = {S.fileFromWorld * texels[k].n, S.fileFromWorld * texels[k].n};
        origins[k] = texels[k].p + (1e-4 * std::max(1.0, glm::length(texels[k].p))) * texels[k].n;
    }
    IntegrateOptions io;
    io.method = opt.method;
    io.samples = opt.samples;
    io.seed = opt.seed;
    io.sun = SunMode::off;
    io.replicates = 32;
    io.exec = opt.exec;
    io.visibility = [&](std::size_t k, const dvec3& l) {
        return occludedWithin(es, origins[k], worldFromFile * l, std::numeric_limits<double>::infinity()) ? 0.0 : 1.0;
    };
    Brdf lambert;  // albedo 1: Lo = E / pi
    auto run = integrate(prepared.value(), lambert, io, queries);
    if (!run) return run.error();

    Lightmap out;
    out.irradiance.allocate(opt.size, opt.size, 3, 0.0f);
    out.stderror.allocate(opt.size, opt.size, 3, 0.0f);
    out.charts = atlas->charts;
    out.texels = static_cast<int>(texels.size());
    std::vector<char> covered(static_cast<std::size_t>(opt.size) * opt.size, 0);
    for (std::size_t k = 0; k < texels.size(); ++k) {
        const scene::LightmapTexel& t = texels[k];
        Rgb e;
        for (int c = 0; c < 3; ++c) e[c] = std::numbers::pi * S.probeScale * run->results[k].value[c];
        for (const scene::Light& l : lights) {
            dvec3 toLight;
            double dist;
            const Rgb el = lightIrradiance(l, t.p, toLight, dist);
            const double cosT = glm::dot(t.n, toLight);
            if (cosT <= 0.0 || (el[0] == 0 && el[1] == 0 && el[2] == 0)) continue;
            if (l.shadow != scene::ShadowTechnique::none && occludedWithin(es, origins[k], toLight, dist)) continue;
            for (int c = 0; c < 3; ++c) e[c] += el[c] * cosT;
        }
        float* d = out.irradiance.at(t.i, t.j);
        float* se = out.stderror.at(t.i, t.j);
        for (int c = 0; c < 3; ++c) {
            d[c] = static_cast<float>(e[c]);
            se[c] = static_cast<float>(std::numbers::pi * S.probeScale * run->results[k].stderror[c]);
        }
        covered[static_cast<std::size_t>(t.j) * opt.size + t.i] = 1;
    }
    scene::dilateLightmap(out.irradiance, covered, 2 * scene::kLightmapGutter);
    out.seconds = since(t0);
    return out;
}

}  // namespace ibl::reference
