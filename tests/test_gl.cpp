// The GL front end against the library (oracles, not snapshots): cube-face
// conventions, the exact mirror sphere, diffuse irradiance, the white
// furnace with and without multiscatter, seams, determinism, GL errors.
// Images are small (llvmpipe renders them in milliseconds).
#define GL_GLEXT_PROTOTYPES 1
#include <GL/osmesa.h>
#include <GL/gl.h>

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>

#include <glm/geometric.hpp>

#include "ibl/convert.h"
#include "ibl/dfg.h"
#include "ibl/filter.h"
#include "ibl/gl/context.h"
#include "ibl/gl/renderer.h"
#include "ibl/orient.h"
#include "ibl/scene/mesh.h"
#include "ibl/scene/products.h"
#include "ibl/sh.h"
#include "ibl/synth.h"
#include "test_gl_context.h"
#include "test_util.h"

namespace ibl::test {
namespace {

using scene::Material;
using scene::MaterialType;

gl::Context& context() { return glContext(); }

// A smooth, coloured probe with a distinct value in every direction:
// L(w) = a + b.w per channel (CONVENTIONS "Linear" probe), latlong.
void linearRadiance(const dvec3& w, double* v) {
    v[0] = 1.0 + 0.6 * w.x + 0.2 * w.y;
    v[1] = 1.0 + 0.5 * w.y - 0.3 * w.z;
    v[2] = 1.0 + 0.7 * w.z + 0.1 * w.x;
}
Image linearProbe(int width) { return pointSampled(Layout::latlong, width, width / 2, linearRadiance); }

// The linear probe plus band-2 content (xy, yz, 3z^2 - 1, xz, x^2 - y^2):
// every coefficient of the SH shader form is exercised.
Image quadraticProbe(int width) {
    return pointSampled(Layout::latlong, width, width / 2, [](const dvec3& w, double* v) {
        v[0] = 1.2 + 0.6 * w.x + 0.3 * w.x * w.y + 0.2 * (3 * w.z * w.z - 1);
        v[1] = 1.2 + 0.5 * w.y + 0.3 * w.y * w.z + 0.2 * (w.x * w.x - w.y * w.y);
        v[2] = 1.2 + 0.7 * w.z + 0.3 * w.x * w.z - 0.2 * w.x * w.y;
    });
}

Image constantProbe(double c) {
    return pointSampled(Layout::latlong, 64, 32, [c](const dvec3&, double* v) { v[0] = v[1] = v[2] = c; });
}

struct SceneCase {
    scene::Scene scene;
    Image probe;
    Layout probeLayout = Layout::latlong;
    dmat3 worldFromFile{1.0};
    bool aovs = true;
};

// One sphere of radius 1 at the origin, camera on +Z at distance 4.
SceneCase sphereScene(const Material& m, const Image& probe, int size = 64, int samples = 1) {
    SceneCase s;
    s.scene.camera.position = {0, 0, 4};
    s.scene.image = {size, size, samples};
    s.scene.background.kind = scene::BackgroundKind::color;
    s.scene.materials[m.name] = m;
    scene::Object o;
    o.shape = scene::ShapeKind::sphere;
    o.material = m.name;
    s.scene.objects.push_back(o);
    s.probe = probe;
    return s;
}

// A pbr material named "m".
Material pbrMaterial(const Rgb& base, double metallic, double roughness) {
    Material m;
    m.name = "m";
    m.type = MaterialType::pbr;
    m.baseColor = base;
    m.metallic = metallic;
    m.roughness = roughness;
    return m;
}

struct Rendered {
    gl::Frame frame;
    scene::Products products;
};

Rendered render(const SceneCase& s) {
    Rendered out;
    const scene::ProductPlan plan =
        scene::planProducts(s.scene, {s.probeLayout, s.probe.width, s.probe.height}, false);
    auto prods = scene::computeProducts(plan, s.probe, s.probeLayout, s.worldFromFile, s.scene.camera, {});
    if (!prods) {
        ADD_FAILURE() << prods.error().message;
        return out;
    }
    out.products = std::move(prods.value());
    scene::Mesh sphere = scene::makeSphere(1.0);
    std::vector<gl::DrawItem> items;
    for (const auto& o : s.scene.objects) {
        gl::DrawItem it;
        it.mesh = &sphere;
        it.worldFromObject = scene::objectWorldFromObject(o);
        it.material = &s.scene.materials.at(o.material);
        items.push_back(it);
    }
    gl::RenderSetup rs;
    rs.camera = s.scene.camera;
    rs.width = s.scene.image.width;
    rs.height = s.scene.image.height;
    rs.samples = s.scene.image.samples;
    rs.background = s.scene.background;
    rs.fileFromWorld = glm::transpose(s.worldFromFile);
    rs.aovs = s.aovs;
    out.frame = renderFrame(rs, out.products, items);
    if (out.frame.color.empty()) return out;
    EXPECT_TRUE(context().errorLog().empty()) << context().errorLog().front();
    return out;
}

// The camera ray through pixel (i, j) (at the point (i + du, j + dv)) of the
// scene's pinhole camera, and its hit with the unit sphere at the origin.
struct Hit {
    bool hit = false;
    dvec3 p, n, v;           // point, normal, towards the viewer
    double edgeDistancePx;   // distance of the pixel centre from the silhouette, in pixels
};
Hit cameraHit(const scene::Camera& c, int W, int H, double x, double y) {
    const dvec3 f = glm::normalize(c.target - c.position);
    const dvec3 r = glm::normalize(glm::cross(f, c.up));
    const dvec3 u = glm::cross(r, f);
    const double t = std::tan(c.fovYDeg * kPi / 360.0);
    const double ndcX = 2.0 * x / W - 1.0, ndcY = 1.0 - 2.0 * y / H;
    const dvec3 d = glm::normalize(f + r * (ndcX * t * W / H) + u * (ndcY * t));
    Hit h;
    const dvec3 oc = c.position;
    const double b = glm::dot(oc, d);
    const dvec3 q = oc - b * d;
    const double disc = 1.0 - glm::dot(q, q);
    // Angular distance of the ray from the silhouette cone, in pixels.
    const double dist = glm::length(c.position);
    const double silhouette = std::asin(1.0 / dist);
    const double angle = std::acos(std::clamp(glm::dot(d, -glm::normalize(c.position)), -1.0, 1.0));
    const double radPerPx = 2.0 * t / H;  // at the centre; the sphere is small in the view
    h.edgeDistancePx = std::fabs(silhouette - angle) / radPerPx;
    if (disc < 0) return h;
    const double tt = -b - std::sqrt(disc);
    h.hit = true;
    h.p = c.position + tt * d;
    h.n = glm::normalize(h.p);
    h.v = -d;
    return h;
}

// Calls fn(i, j, hit) for each pixel of a size x size sphere scene whose
// centre hits the sphere more than 2 pixels inside its silhouette; returns
// how many.
template <class Fn>
int forInteriorPixels(const SceneCase& s, int size, Fn&& fn) {
    int n = 0;
    for (int j = 0; j < size; ++j)
        for (int i = 0; i < size; ++i) {
            const Hit h = cameraHit(s.scene.camera, size, size, i + 0.5, j + 0.5);
            if (!h.hit || h.edgeDistancePx <= 2.0) continue;
            fn(i, j, h);
            ++n;
        }
    return n;
}

double relErr(const float* a, const double* b) {
    double num = 0, den = 0;
    for (int c = 0; c < 3; ++c) {
        num += (a[c] - b[c]) * (a[c] - b[c]);
        den += b[c] * b[c];
    }
    return std::sqrt(num / den);
}

// ---------------------------------------------------------------- cube faces

// GL's seamless cube filtering written from the specification (OpenGL 4.5
// core, 8.13.1 "Cube Map Texture Selection" and 8.14.2 "Coordinate
// Wrapping"; TEXTURE_CUBE_MAP_SEAMLESS): the 2 x 2 bilinear footprint is
// taken in the texel grid of the face the direction selects; a texel past
// one edge is the texel of the adjacent face that touches it across that
// edge, and a texel past a corner (outside in both i and j) is the average
// of the three texels that meet at the corner. Independent of both the
// library's sampler and GL, it is the CPU half of the GL tests.
void texelBeyond(const Image& cube, int face, int i, int j, float* rgb) {
    const int n = cube.width;
    const double a = 2.0 * (i + 0.5) / n - 1.0, b = 2.0 * (j + 0.5) / n - 1.0;
    double fa, fb;
    const int f = cubeDirectionToFace(cubeFaceToDirection(face, a, b), fa, fb);
    const int ti = std::clamp(int(std::floor((fa + 1) / 2 * n)), 0, n - 1);
    const int tj = std::clamp(int(std::floor((fb + 1) / 2 * n)), 0, n - 1);
    const float* p = cube.at(ti, f * n + tj);
    for (int c = 0; c < 3; ++c) rgb[c] = p[c];
}

void glSeamlessBilinear(const Image& cube, const dvec3& w, float* rgb) {
    const int n = cube.width;
    double a, b;
    const int face = cubeDirectionToFace(w, a, b);
    const double s = (a + 1) / 2 * n - 0.5, t = (b + 1) / 2 * n - 0.5;
    const int i0 = int(std::floor(s)), j0 = int(std::floor(t));
    const double fs = s - i0, ft = t - j0;
    double acc[3] = {0, 0, 0};
    for (int dj = 0; dj < 2; ++dj)
        for (int di = 0; di < 2; ++di) {
            const int i = i0 + di, j = j0 + dj;
            const double wgt = (di ? fs : 1 - fs) * (dj ? ft : 1 - ft);
            float v[3];
            const bool outI = i < 0 || i >= n, outJ = j < 0 || j >= n;
            if (!outI && !outJ) {
                const float* p = cube.at(i, face * n + j);
                for (int c = 0; c < 3; ++c) v[c] = p[c];
            } else if (outI != outJ) {
                texelBeyond(cube, face, i, j, v);
            } else {
                // The corner: the face's own corner texel and its two neighbours across the edges.
                const int ci = std::clamp(i, 0, n - 1), cj = std::clamp(j, 0, n - 1);
                float x[3], y[3];
                texelBeyond(cube, face, i, cj, x);
                texelBeyond(cube, face, ci, j, y);
                const float* p = cube.at(ci, face * n + cj);
                for (int c = 0; c < 3; ++c) v[c] = (p[c] + x[c] + y[c]) / 3.0f;
            }
            for (int c = 0; c < 3; ++c) acc[c] += wgt * v[c];
        }
    for (int c = 0; c < 3; ++c) rgb[c] = float(acc[c]);
}

// A cube with a distinct value in every texel: R = face, G and B the texel's
// column and row, plus an off-axis marker (one texel of +X at (3, 1) is hot).
Image markedCube(int n) {
    Image cube(n, 6 * n, 3);
    for (int f = 0; f < 6; ++f)
        for (int j = 0; j < n; ++j)
            for (int i = 0; i < n; ++i) {
                float* p = cube.at(i, f * n + j);
                p[0] = float(f + 1);
                p[1] = float(i) / n;
                p[2] = float(j) / n;
            }
    cube.at(3, 1)[0] = 100.0f;
    return cube;
}

TEST(GlCube, NearestSamplesPickTheLibrarysTexel) {
    const int n = 16;
    const Image cube = markedCube(n);
    std::mt19937 rng(7);
    std::normal_distribution<double> g;
    std::vector<glm::vec3> dirs;
    std::vector<dvec3> exact;
    while (dirs.size() < 10000) {
        dvec3 w(g(rng), g(rng), g(rng));
        w = glm::normalize(w);
        double a, b;
        cubeDirectionToFace(w, a, b);
        // Away from texel boundaries (float rounding of the direction decides there).
        const double ua = (a + 1) / 2 * n, vb = (b + 1) / 2 * n;
        if (std::fabs(ua - std::round(ua)) < 1e-3 || std::fabs(vb - std::round(vb)) < 1e-3) continue;
        dirs.push_back(glm::vec3(w));
        exact.push_back(w);
    }
    dirs.push_back(glm::vec3(glm::normalize(cubeFaceToDirection(0, 2.0 * 3.5 / n - 1, 2.0 * 1.5 / n - 1))));
    exact.push_back(glm::normalize(cubeFaceToDirection(0, 2.0 * 3.5 / n - 1, 2.0 * 1.5 / n - 1)));
    auto got = gl::sampleCube(context(), cube, dirs, true);
    ASSERT_TRUE(got.ok()) << got.error().message;
    int bad = 0;
    for (std::size_t k = 0; k < dirs.size(); ++k) {
        double a, b;
        const int f = cubeDirectionToFace(exact[k], a, b);
        const int i = std::min(n - 1, int((a + 1) / 2 * n)), j = std::min(n - 1, int((b + 1) / 2 * n));
        const float* want = cube.at(i, f * n + j);
        if (got.value()[k].x != want[0] || got.value()[k].y != want[1] || got.value()[k].z != want[2]) ++bad;
    }
    EXPECT_EQ(bad, 0);
    EXPECT_EQ(got.value().back().x, 100.0f);  // the marker: face +X, column 3, row 1
}

TEST(GlCube, LinearSamplesMatchTheLibrarysBilinear) {
    const int n = 16;
    Image cube(n, 6 * n, 3);
    // A smooth field (seamless by construction): the linear probe at texel centres.
    const LayoutMap map(Layout::vstrip, n, 6 * n);
    for (int j = 0; j < 6 * n; ++j)
        for (int i = 0; i < n; ++i) {
            dvec3 w;
            map.texelDirection(i, j, w);
            float* p = cube.at(i, j);
            p[0] = float(1 + 0.6 * w.x), p[1] = float(1 + 0.5 * w.y), p[2] = float(1 + 0.7 * w.z);
        }
    std::mt19937 rng(11);
    std::normal_distribution<double> g;
    std::vector<glm::vec3> dirs;
    for (int k = 0; k < 10000; ++k) dirs.push_back(glm::vec3(glm::normalize(dvec3(g(rng), g(rng), g(rng)))));
    auto got = gl::sampleCube(context(), cube, dirs, false);
    ASSERT_TRUE(got.ok()) << got.error().message;
    double worst = 0, worstInside = 0;
    std::size_t worstK = 0;
    int inside = 0;
    for (std::size_t k = 0; k < dirs.size(); ++k) {
        float spec[3], lib[3];
        glSeamlessBilinear(cube, dvec3(dirs[k]), spec);
        sampleBilinear(cube, Layout::vstrip, dvec3(dirs[k]), lib);
        double a, b;
        cubeDirectionToFace(dvec3(dirs[k]), a, b);
        const double s = (a + 1) / 2 * n - 0.5, t = (b + 1) / 2 * n - 0.5;
        const bool footprintInFace = s >= 0 && s <= n - 1 && t >= 0 && t <= n - 1;
        inside += footprintInFace;
        for (int c = 0; c < 3; ++c) {
            const double d = std::fabs(got.value()[k][c] - spec[c]);
            if (d > worst) worst = d, worstK = k;
            // Inside a face the library's bilinear is the same filter.
            if (footprintInFace) worstInside = std::max(worstInside, double(std::fabs(got.value()[k][c] - lib[c])));
        }
    }
    EXPECT_GT(inside, 8000);
    EXPECT_LT(worstInside, 3e-4);
    double wa, wb;
    const int wf = cubeDirectionToFace(dvec3(dirs[worstK]), wa, wb);
    // The field's step between texels is <= 0.07; 3e-4 allows the GPU's
    // bilinear weights a rounding of 1/256 of a texel (an assumed bound on
    // llvmpipe's filter precision, which is not documented).
    EXPECT_LT(worst, 3e-4) << "face " << wf << " texel (" << (wa + 1) / 2 * n - 0.5 << ", " << (wb + 1) / 2 * n - 0.5
                           << ")";
}

// ---------------------------------------------------------------- mirror

// The largest relative difference between the rendered mirror sphere and the
// CPU reflection (exact ray-sphere hit, r = 2 (n.v) n - v, the GL rule's
// bilinear lookup in the same cube at fileFromWorld * r) over the pixels more
// than 2 pixels from the silhouette; `checked` counts them.
double mirrorError(const SceneCase& s, const Rendered& r, int& checked) {
    const Image& cube = r.products.items.at(0).levels.at(0);
    const int W = s.scene.image.width, H = s.scene.image.height;
    checked = 0;
    double worst = 0;
    for (int j = 0; j < H; ++j)
        for (int i = 0; i < W; ++i) {
            const Hit h = cameraHit(s.scene.camera, W, H, i + 0.5, j + 0.5);
            if (!h.hit || h.edgeDistancePx <= 2.0) continue;
            const dvec3 refl = 2.0 * glm::dot(h.n, h.v) * h.n - h.v;
            float want[3];
            glSeamlessBilinear(cube, glm::transpose(s.worldFromFile) * refl, want);
            const double wd[3] = {want[0], want[1], want[2]};
            worst = std::max(worst, relErr(r.frame.color.at(i, j), wd));
            ++checked;
        }
    return worst;
}

TEST(GlRender, MirrorSphereIsTheExactReflection) {
    Material m;
    m.name = "chrome";
    m.type = MaterialType::mirror;
    const SceneCase s = sphereScene(m, linearProbe(512), 96);
    const Rendered r = render(s);
    int checked = 0;
    const double worst = mirrorError(s, r, checked);
    EXPECT_GT(checked, 2000);
    EXPECT_LT(worst, 1e-3);
    // The centre pixel reflects the view straight back: the probe at +Z.
    const Hit c = cameraHit(s.scene.camera, 96, 96, 48.0, 48.0);
    ASSERT_TRUE(c.hit);
    const float* px = r.frame.color.at(48, 48);  // centre (48.5, 48.5): 0.5 px off axis
    EXPECT_NEAR(px[0], 1.0, 0.02);
    EXPECT_NEAR(px[1], 1.0 - 0.3, 0.02);
    EXPECT_NEAR(px[2], 1.0 + 0.7, 0.02);
}

TEST(GlRender, MirrorSphereFollowsTheProbeRotation) {
    Material m;
    m.name = "chrome";
    m.type = MaterialType::mirror;
    SceneCase s = sphereScene(m, linearProbe(256), 48);
    s.worldFromFile = rotationYawPitchRollDeg(90, 0, 0);  // file +Z is world +X
    const Rendered r = render(s);
    int checked = 0;
    const double worst = mirrorError(s, r, checked);
    EXPECT_GT(checked, 400);
    EXPECT_LT(worst, 1e-3);
}

// ---------------------------------------------------------------- diffuse

TEST(GlRender, DiffuseSphereIsTheLibrarysIrradiance) {
    const Image probe = quadraticProbe(256);
    for (int rotated = 0; rotated < 2; ++rotated)
    for (auto mode : {scene::IrradianceMode::map, scene::IrradianceMode::sh}) {
        Material m;
        m.name = "white";
        m.type = MaterialType::diffuse;
        m.albedo = {1, 1, 1};
        m.irradiance = mode;
        SceneCase s = sphereScene(m, probe, 48);
        if (rotated) s.worldFromFile = rotationYawPitchRollDeg(70, 25, -10);
        const Rendered r = render(s);
        ASSERT_FALSE(r.frame.color.empty());
        const dmat3 fileFromWorld = glm::transpose(s.worldFromFile);
        FilterOptions fo;
        fo.kernel = FilterKernel::irradiance;
        const auto sh = shProject(probe, Layout::latlong, 2);
        ASSERT_TRUE(sh.ok());
        double worst = 0;
        int checked = 0;
        for (int j = 0; j < 48; j += 3)
            for (int i = 0; i < 48; i += 3) {
                const Hit h = cameraHit(s.scene.camera, 48, 48, i + 0.5, j + 0.5);
                if (!h.hit || h.edgeDistancePx <= 2.0) continue;
                double e[3];
                const dvec3 nFile = fileFromWorld * h.n;
                if (mode == scene::IrradianceMode::map) {
                    ASSERT_TRUE(filterReferenceAt(probe, Layout::latlong, nFile, fo, e).ok());
                } else {
                    const Rgb v = shEvaluateIrradiance(sh->coefficients, 2, nFile);
                    for (int c = 0; c < 3; ++c) e[c] = v[c];
                }
                for (double& x : e) x /= kPi;
                worst = std::max(worst, relErr(r.frame.color.at(i, j), e));
                ++checked;
            }
        EXPECT_GT(checked, 100);
        // map: the exhaustive reference against the fast filter (~1e-4 on a
        // smooth probe) read bilinearly from a 32^2 cube: E has curvature
        // ~|band 2| / E ~ 0.3 per rad^2, the texel ~0.06 rad: h^2/8 f'' ~
        // 1.4e-4, plus the face projection's: < 2e-3. sh: float rounding
        // of the 9-term polynomial only (1e-5).
        EXPECT_LT(worst, mode == scene::IrradianceMode::map ? 2e-3 : 1e-5) << int(mode) << " rotated " << rotated;
    }
}

// ---------------------------------------------------------------- furnace

TEST(GlRender, WhiteFurnace) {
    const Image probe = constantProbe(1.0);
    {
        Material m;
        m.name = "white";
        m.type = MaterialType::diffuse;
        m.albedo = {1, 1, 1};
        const Rendered r = render(sphereScene(m, probe, 32));
        ASSERT_FALSE(r.frame.color.empty());
        int covered = 0;
        for (int j = 0; j < 32; ++j)
            for (int i = 0; i < 32; ++i)
                if (r.frame.mask.at(i, j)[0] == 1.0f) {
                    ++covered;
                    // The SH projection of the 64 x 32 point-sampled constant by
                    // texel-centre quadrature leaves |L_2m| ~ 1e-4 L_00 (the
                    // midpoint rule in latitude): E within 1e-3 (asked: 0.5%).
                    for (int c = 0; c < 3; ++c) ASSERT_NEAR(r.frame.color.at(i, j)[c], 1.0, 1e-3);
                }
        // The sphere subtends asin(1/4) = 14.5 of the 15 degrees of half
        // height: a disc of radius ~15.5 px, ~750 px; 400 leaves the rim out.
        EXPECT_GT(covered, 400);
    }
    // The white metal (F0 = 1): 1 with multiscatter (the prefiltered chain
    // and the SH of a constant are exact, so 0.5% is the DFG table's
    // bilinear error, <= 4.5e-3, which cancels here: FssEss + Fms Ems = 1
    // for any A, B); without it the loss is 1 - (A + B) of the exact
    // integral, within 1% (the table's bilinear error at grazing NoV).
    for (double p : {0.0, 0.25, 0.5, 0.75, 1.0}) {
        for (bool ms : {true, false}) {
            Material m;
            m.name = "metal";
            m.type = MaterialType::pbr;
            m.baseColor = {1, 1, 1};
            m.metallic = 1.0;
            m.roughness = p;
            m.multiscatter = ms;
            const SceneCase s = sphereScene(m, probe, 32);
            const Rendered r = render(s);
            ASSERT_FALSE(r.frame.color.empty());
            int checked = 0;
            double worst = 0, meanLoss = 0, meanWant = 0;
            for (int j = 0; j < 32; ++j)
                for (int i = 0; i < 32; ++i) {
                    const Hit h = cameraHit(s.scene.camera, 32, 32, i + 0.5, j + 0.5);
                    if (!h.hit || h.edgeDistancePx <= 2.0) continue;
                    const float v = r.frame.color.at(i, j)[1];
                    const auto ab = dfgIntegrate(std::max(glm::dot(h.n, h.v), 1e-4), p);
                    if (ms) {
                        ASSERT_NEAR(v, 1.0, 0.005) << "p " << p << " pixel " << i << "," << j;
                        worst = std::max(worst, std::fabs(v - 1.0));
                    } else {
                        ASSERT_NEAR(1.0 - v, 1.0 - (ab[0] + ab[1]), 0.01) << "p " << p << " pixel " << i << "," << j;
                        worst = std::max(worst, std::fabs(v - (ab[0] + ab[1])));
                    }
                    meanLoss += 1.0 - v;
                    meanWant += 1.0 - (ab[0] + ab[1]);
                    ++checked;
                }
            EXPECT_GT(checked, 300);
            // The figures the issue asks for (README, issue note).
            std::printf("furnace white metal p=%.2f multiscatter %-3s: mean loss %.4f (1 - E_ss %.4f), max |error| %.1e over %d px\n",
                        p, ms ? "on" : "off", meanLoss / checked, meanWant / checked, worst, checked);
        }
    }
}

// A white dielectric (c_diff = 1, F0 = 0.04) keeps L = 1 with and without
// multiscatter (the diffuse takes what the specular does not), and a
// coloured metal (F0 = 0.9, 0.5, 0.2) follows Fdez-Aguera's formula
// evaluated here with the exact A, B: these depend on the DFG table, which
// the white metal's furnace cannot see.
TEST(GlRender, FurnaceDielectricAndColouredMetal) {
    const Image probe = constantProbe(1.0);
    for (double p : {0.1, 0.5, 0.9}) {
        for (int metal = 0; metal < 2; ++metal) {
            const Material m = pbrMaterial(metal ? Rgb{0.9, 0.5, 0.2} : Rgb{1, 1, 1}, metal, p);
            const SceneCase s = sphereScene(m, probe, 32);
            const Rendered r = render(s);
            ASSERT_FALSE(r.frame.color.empty());
            int checked = 0;
            for (int j = 0; j < 32; ++j)
                for (int i = 0; i < 32; ++i) {
                    const Hit h = cameraHit(s.scene.camera, 32, 32, i + 0.5, j + 0.5);
                    if (!h.hit || h.edgeDistancePx <= 2.0) continue;
                    const auto ab = dfgIntegrate(std::max(glm::dot(h.n, h.v), 1e-4), p);
                    const double ess = ab[0] + ab[1], ems = 1 - ess;
                    for (int c = 0; c < 3; ++c) {
                        double want = 1.0;
                        if (metal) {
                            const double f0 = m.baseColor[c], fss = f0 * ab[0] + ab[1];
                            const double favg = f0 + (1 - f0) / 21, fms = fss * favg / (1 - ems * favg);
                            want = fss + fms * ems;
                        }
                        // dielectric: the table's error cancels (c_diff = 1), the
                        // SH quadrature's (1e-3, WhiteFurnace) stays; metal:
                        // the table's bilinear error (<= 4.5e-3) through FssEss.
                        ASSERT_NEAR(r.frame.color.at(i, j)[c], want, metal ? 6e-3 : 1e-3)
                            << "p " << p << " metal " << metal << " pixel " << i << "," << j << " channel " << c;
                    }
                    ++checked;
                }
            EXPECT_GT(checked, 300);
        }
    }
}

// specular "fis" in a constant probe: every level of the radiance chain is
// 1, so the estimate is the Hammersley quadrature of the single-scattering
// albedo, F0 A + B with the exact A, B of dfgIntegrate (the oracle; the GL
// reads no DFG table for it with multiscatter off and a metal). Its error
// falls as N grows. Measured (max relative error over the pixels and
// channels): p = 0.1: 1.9e-3 at N = 16; p = 0.5: 5.1e-2 at 16, 2.5e-3 at
// 1024; p = 0.9: 1.2e-1 at 16 (a wide lobe loses many of 16 samples below
// the horizon), 1.4e-3 at 1024. Bounds: 0.15 at 16, 0.004 at 1024, and the
// mean error at 1024 under a quarter of that at 16.
TEST(GlRender, FisIsTheQuadratureOfTheSingleScatteringAlbedo) {
    const Image probe = constantProbe(1.0);
    for (double p : {0.1, 0.5, 0.9}) {
        double meanErr[2] = {0, 0}, maxErr[2] = {0, 0};
        for (int run = 0; run < 2; ++run) {
            const int n = run == 0 ? 16 : 1024;
            Material m = pbrMaterial({0.9, 0.5, 0.2}, 1.0, p);
            m.multiscatter = false;
            m.specular = scene::PbrSpecular::fis;
            m.fisSamples = n;
            const SceneCase s = sphereScene(m, probe, 32);
            const Rendered r = render(s);
            ASSERT_FALSE(r.frame.color.empty());
            const int checked = forInteriorPixels(s, 32, [&](int i, int j, const Hit& h) {
                const auto ab = dfgIntegrate(std::max(glm::dot(h.n, h.v), 1e-4), p);
                for (int c = 0; c < 3; ++c) {
                    const double want = m.baseColor[c] * ab[0] + ab[1];
                    const double err = std::fabs(r.frame.color.at(i, j)[c] - want) / want;
                    maxErr[run] = std::max(maxErr[run], err);
                    meanErr[run] += err;
                }
            });
            EXPECT_GT(checked, 300);
            meanErr[run] /= 3.0 * checked;
        }
        EXPECT_LT(maxErr[0], 0.15) << "p " << p;
        EXPECT_LT(maxErr[1], 0.004) << "p " << p;
        EXPECT_LT(meanErr[1], 0.25 * meanErr[0]) << "p " << p;
        std::printf("fis furnace p=%.1f: relative error mean %.2e max %.2e at N=16, mean %.2e max %.2e at N=1024\n",
                    p, meanErr[0], maxErr[0], meanErr[1], maxErr[1]);
    }
}

// ---------------------------------------------------------------- other lookups

// glossy (phong, gauss, ggx) and chrome read their prefiltered cube at r
// exactly as mirror reads the radiance cube (product 0 of each plan).
TEST(GlRender, GlossyAndChromeReadTheirMapsAtTheReflection) {
    struct Case {
        MaterialType type;
        scene::GlossyKernel kernel;
    };
    for (const Case& c : {Case{MaterialType::glossy, scene::GlossyKernel::phong},
                          Case{MaterialType::glossy, scene::GlossyKernel::gauss},
                          Case{MaterialType::glossy, scene::GlossyKernel::ggx},
                          Case{MaterialType::chrome, scene::GlossyKernel::ggx}}) {
        Material m;
        m.name = "g";
        m.type = c.type;
        m.kernel = c.kernel;
        m.exponent = 16;
        m.sharpness = 20;
        m.roughness = 0.4;
        const SceneCase s = sphereScene(m, quadraticProbe(128), 48);
        const Rendered r = render(s);
        ASSERT_FALSE(r.frame.color.empty());
        ASSERT_EQ(r.products.items.size(), 1u);
        int checked = 0;
        EXPECT_LT(mirrorError(s, r, checked), 1e-3) << scene::glossyKernelName(c.kernel) << " " << int(c.type);
        EXPECT_GT(checked, 600);
    }
}

// GL's plain bilinear of a 2D texture stored top row first, clamp to edge.
void bilinear2D(const Image& img, double u, double v, float* rgb) {
    const double x = u * img.width - 0.5, y = v * img.height - 0.5;
    const int x0 = int(std::floor(x)), y0 = int(std::floor(y));
    const double fx = x - x0, fy = y - y0;
    double acc[3] = {0, 0, 0};
    for (int dy = 0; dy < 2; ++dy)
        for (int dx = 0; dx < 2; ++dx) {
            const float* p = img.at(std::clamp(x0 + dx, 0, img.width - 1), std::clamp(y0 + dy, 0, img.height - 1));
            const double w = (dx ? fx : 1 - fx) * (dy ? fy : 1 - fy);
            for (int c = 0; c < 3; ++c) acc[c] += w * p[c];
        }
    for (int c = 0; c < 3; ++c) rgb[c] = float(acc[c]);
}

// spheremap: GL_SPHERE_MAP's (s, t) of the eye-space reflection, read from
// the library's mirror-ball map made for this camera (u = s, v = 1 - t).
TEST(GlRender, SphereMapIsGlSphereMapOfTheCamerasMap) {
    Material m;
    m.name = "ball";
    m.type = MaterialType::spheremap;
    SceneCase s = sphereScene(m, quadraticProbe(256), 64);
    s.scene.camera.position = {1.5, 1.0, 3.5};  // off-axis: the eye frame is not the world's
    const Rendered r = render(s);
    ASSERT_FALSE(r.frame.color.empty());
    const Image& ball = r.products.items.at(0).levels.at(0);
    const auto& c = s.scene.camera;
    const dvec3 f = glm::normalize(c.target - c.position), rt = glm::normalize(glm::cross(f, c.up)),
                up = glm::cross(rt, f);
    double worst = 0;
    int checked = 0;
    for (int j = 0; j < 64; ++j)
        for (int i = 0; i < 64; ++i) {
            const Hit h = cameraHit(c, 64, 64, i + 0.5, j + 0.5);
            if (!h.hit || h.edgeDistancePx <= 2.0) continue;
            const dvec3 refl = 2.0 * glm::dot(h.n, h.v) * h.n - h.v;
            const dvec3 re(glm::dot(refl, rt), glm::dot(refl, up), glm::dot(refl, -f));  // eye space
            const double mm = 2.0 * std::sqrt(re.x * re.x + re.y * re.y + (re.z + 1) * (re.z + 1));
            float want[3];
            bilinear2D(ball, re.x / mm + 0.5, 1.0 - (re.y / mm + 0.5), want);
            const double wd[3] = {want[0], want[1], want[2]};
            // Near the rim the map holds black outside the disc: skip texels
            // whose footprint reaches it (r_e pointing away from the camera).
            if (re.z < -0.8) continue;
            worst = std::max(worst, relErr(r.frame.color.at(i, j), wd));
            ++checked;
        }
    EXPECT_GT(checked, 1000);
    EXPECT_LT(worst, 1e-3);
}

// ---------------------------------------------------------------- background, pixels

// background "probe": every pixel off the object is L(camera ray) from the
// radiance cube; "transparent": alpha is the covered fraction.
TEST(GlRender, BackgroundIsTheProbeThroughTheCamera) {
    Material m;
    m.name = "f";
    m.type = MaterialType::flat;
    m.color = {0, 0, 0};
    SceneCase s = sphereScene(m, quadraticProbe(256), 64);
    s.scene.background.kind = scene::BackgroundKind::probe;
    s.scene.camera.position = {0.5, 0.3, 4};
    s.worldFromFile = rotationYawPitchRollDeg(40, 0, 0);
    const Rendered r = render(s);
    ASSERT_FALSE(r.frame.color.empty());
    const Image& cube = r.products.items.at(0).levels.at(0);
    const auto& c = s.scene.camera;
    const dvec3 f = glm::normalize(c.target - c.position), rt = glm::normalize(glm::cross(f, c.up)),
                up = glm::cross(rt, f);
    const double t = std::tan(c.fovYDeg * kPi / 360.0);
    double worst = 0;
    int checked = 0;
    for (int j = 0; j < 64; ++j)
        for (int i = 0; i < 64; ++i) {
            const Hit h = cameraHit(c, 64, 64, i + 0.5, j + 0.5);
            if (h.hit || h.edgeDistancePx <= 2.0) continue;
            const double x = 2.0 * (i + 0.5) / 64 - 1, y = 1 - 2.0 * (j + 0.5) / 64;
            const dvec3 d = glm::normalize(f + rt * (x * t) + up * (y * t));
            float want[3];
            glSeamlessBilinear(cube, glm::transpose(s.worldFromFile) * d, want);
            const double wd[3] = {want[0], want[1], want[2]};
            worst = std::max(worst, relErr(r.frame.color.at(i, j), wd));
            EXPECT_EQ(r.frame.color.at(i, j)[3], 1.0f);
            ++checked;
        }
    EXPECT_GT(checked, 500);  // the sphere (14.5 of the 15 degrees half-height) leaves the corners
    EXPECT_LT(worst, 1e-3);

    s.scene.background.kind = scene::BackgroundKind::transparent;
    const Rendered tr = render(s);
    ASSERT_FALSE(tr.frame.color.empty());
    for (int j = 0; j < 64; ++j)
        for (int i = 0; i < 64; ++i) {
            const Hit h = cameraHit(c, 64, 64, i + 0.5, j + 0.5);
            if (h.edgeDistancePx <= 2.0) continue;
            ASSERT_EQ(tr.frame.color.at(i, j)[3], h.hit ? 1.0f : 0.0f) << i << "," << j;
            ASSERT_EQ(tr.frame.mask.at(i, j)[0], h.hit ? 1.0f : 0.0f) << i << "," << j;
        }
}

// image.samples = S: each pixel is the mean of the S x S regular
// supersamples (the box filter): the mirror sphere at S = 3, without AOVs,
// against the CPU mean of the 9 sub-pixel reflections.
TEST(GlRender, PixelIsTheBoxAverageOfItsSupersamples) {
    Material m;
    m.name = "chrome";
    m.type = MaterialType::mirror;
    SceneCase s = sphereScene(m, quadraticProbe(256), 40, 3);
    s.aovs = false;
    const Rendered r = render(s);
    ASSERT_FALSE(r.frame.color.empty());
    const Image& cube = r.products.items.at(0).levels.at(0);
    double worst = 0;
    int checked = 0;
    for (int j = 0; j < 40; ++j)
        for (int i = 0; i < 40; ++i) {
            const Hit centre = cameraHit(s.scene.camera, 40, 40, i + 0.5, j + 0.5);
            if (!centre.hit || centre.edgeDistancePx <= 2.0) continue;
            double want[3] = {0, 0, 0};
            for (int b = 0; b < 3; ++b)
                for (int a = 0; a < 3; ++a) {
                    const Hit h = cameraHit(s.scene.camera, 40, 40, i + (a + 0.5) / 3, j + (b + 0.5) / 3);
                    const dvec3 refl = 2.0 * glm::dot(h.n, h.v) * h.n - h.v;
                    float v[3];
                    glSeamlessBilinear(cube, refl, v);
                    for (int c = 0; c < 3; ++c) want[c] += v[c] / 9.0;
                }
            worst = std::max(worst, relErr(r.frame.color.at(i, j), want));
            ++checked;
        }
    EXPECT_GT(checked, 300);
    EXPECT_LT(worst, 1e-3);
    // A single-sample render differs from it (the test can tell them apart).
    SceneCase one = s;
    one.scene.image.samples = 1;
    const Rendered r1 = render(one);
    double diff = 0;
    for (std::size_t k = 0; k < r1.frame.color.pixels.size(); ++k)
        diff = std::max(diff, double(std::fabs(r1.frame.color.pixels[k] - r.frame.color.pixels[k])));
    EXPECT_GT(diff, 1e-3);
}

// ---------------------------------------------------------------- glTF materials

// A mesh's own metallic-roughness material with textures (as loadMesh gives
// them: linear RGBA): base colour red | green, metallic (B of the
// metal-rough texture) 0 | 1, in a white furnace. Left: a red dielectric,
// R = E_spec + 1 (1 - E_spec) = 1 and G = B = E_spec (the specular's share,
// small); right: a green metal, G = 1 (the white-metal furnace) and R = B =
// the F0 = 0 metal's few percent. This pins the texture units, the
// compile-time texture variants and glTF's channel assignment.
TEST(GlRender, GltfMaterialTexturesAreRead) {
    scene::Mesh quad = scene::makePlane(2.0);
    scene::MeshMaterial mm;
    mm.baseColorFactor = {1, 1, 1, 1};
    mm.metallicFactor = 1.0;
    mm.roughnessFactor = 0.5;
    mm.baseColorTexture = 0;
    mm.metallicRoughnessTexture = 1;
    quad.materials.push_back(mm);
    quad.parts.at(0).material = 0;
    Image base(4, 1, 4), mr(4, 1, 4);
    for (int i = 0; i < 4; ++i) {
        float* b = base.at(i, 0);
        b[0] = i < 2 ? 1.0f : 0.0f, b[1] = i < 2 ? 0.0f : 1.0f, b[2] = 0.0f, b[3] = 1.0f;
        float* m = mr.at(i, 0);
        m[0] = 0.0f, m[1] = 1.0f, m[2] = i < 2 ? 0.0f : 1.0f, m[3] = 1.0f;
    }
    quad.textures = {base, mr};

    scene::Scene sc;
    sc.camera.position = {0, 0, 4};
    sc.background.kind = scene::BackgroundKind::color;
    const Image probe = constantProbe(1.0);
    const scene::ProductPlan plan = scene::planProducts(sc, {Layout::latlong, probe.width, probe.height}, true);
    auto prods = scene::computeProducts(plan, probe, Layout::latlong, dmat3(1.0), sc.camera, {});
    ASSERT_TRUE(prods.ok()) << prods.error().message;
    gl::DrawItem it;
    it.mesh = &quad;
    it.worldFromObject = glm::dmat4(rotationYawPitchRollDeg(0, 90, 0));  // y = 0 plane -> facing +Z
    it.material = nullptr;
    it.cullBackFaces = false;
    gl::RenderSetup rs;
    rs.camera = sc.camera;
    rs.width = rs.height = 64;
    rs.background = sc.background;
    auto r = gl::Renderer::create(context(), rs, prods.value(), {it});
    ASSERT_TRUE(r.ok()) << r.error().message;
    auto f = r.value()->render();
    ASSERT_TRUE(f.ok()) << f.error().message;
    EXPECT_TRUE(context().errorLog().empty());
    // The quad spans x in [-1, 1] at distance 4 (fov 30: +-1.07 at the
    // centre row): columns near 25% and 75% of its width read one texel pair.
    const Image& img = f.value().color;
    for (int j = 28; j < 36; ++j) {
        const float* left = img.at(32 - 15, j);
        const float* right = img.at(32 + 15, j);
        EXPECT_NEAR(left[0], 1.0, 2e-3) << j;
        EXPECT_NEAR(left[1], left[2], 1e-4);
        EXPECT_GT(left[1], 0.01);
        EXPECT_LT(left[1], 0.2);
        EXPECT_NEAR(right[1], 1.0, 2e-3) << j;
        EXPECT_NEAR(right[0], right[2], 1e-4);
        EXPECT_LT(right[0], 0.1);
    }
}

// ---------------------------------------------------------------- seams

TEST(GlRender, NoSeamsAcrossCubeFaces) {
    Material m;
    m.name = "chrome";
    m.type = MaterialType::mirror;
    // A 16^2 vstrip of the linear probe sampled at texel centres (used as it
    // is: an exact copy, so its texels are the linear function's, with no
    // resampling of their own): a texel (~0.12 rad) spans ~4 pixels'
    // reflections, so a lookup that clamps at face edges (not seamless) jumps
    // by half a texel's step there (checked: without seamless filtering this
    // test fails).
    SceneCase s = sphereScene(m, pointSampled(Layout::vstrip, 16, 96, linearRadiance), 128);
    s.probeLayout = Layout::vstrip;
    const Rendered r = render(s);
    ASSERT_FALSE(r.frame.color.empty());
    ASSERT_EQ(r.products.items.at(0).levels.at(0).width, 16);
    // The jump between horizontal neighbours per radian of their reflection
    // directions: a directional derivative of the smooth probe; at face
    // edges it must be no larger than inside faces.
    double edgeMax = 0, insideMax = 0;
    int edgePairs = 0;
    for (int j = 0; j < 128; ++j)
        for (int i = 0; i + 1 < 128; ++i) {
            const Hit a = cameraHit(s.scene.camera, 128, 128, i + 0.5, j + 0.5);
            const Hit b = cameraHit(s.scene.camera, 128, 128, i + 1.5, j + 0.5);
            if (!a.hit || !b.hit || a.edgeDistancePx < 4 || b.edgeDistancePx < 4) continue;
            const dvec3 ra = 2.0 * glm::dot(a.n, a.v) * a.n - a.v, rb = 2.0 * glm::dot(b.n, b.v) * b.n - b.v;
            double ua, va, ub, vb;
            const bool crosses = cubeDirectionToFace(ra, ua, va) != cubeDirectionToFace(rb, ub, vb);
            const double angle = std::acos(std::clamp(glm::dot(ra, rb), -1.0, 1.0));
            double jump = 0;
            for (int c = 0; c < 3; ++c)
                jump = std::max(jump, double(std::fabs(r.frame.color.at(i + 1, j)[c] - r.frame.color.at(i, j)[c])));
            const double rate = jump / angle;
            if (crosses) {
                edgeMax = std::max(edgeMax, rate);
                ++edgePairs;
            } else {
                insideMax = std::max(insideMax, rate);
            }
        }
    EXPECT_GT(edgePairs, 20);
    EXPECT_LE(edgeMax, insideMax);
}

// ---------------------------------------------------------------- determinism, errors

TEST(GlRender, Deterministic) {
    Material m;
    m.name = "metal";
    m.type = MaterialType::pbr;
    m.roughness = 0.4;
    const SceneCase s = sphereScene(m, linearProbe(128), 40, 2);
    const Rendered a = render(s), b = render(s);
    ASSERT_EQ(a.frame.color.pixels.size(), b.frame.color.pixels.size());
    EXPECT_EQ(0, std::memcmp(a.frame.color.pixels.data(), b.frame.color.pixels.data(),
                             a.frame.color.pixels.size() * sizeof(float)));
}

TEST(GlContext, ReportsGlErrors) {
    gl::Context& c = context();
    ASSERT_TRUE(c.checkErrors("before").ok());
    const std::size_t logged = c.errorLog().size();
    glEnable(0x7fff);  // not a capability: GL_INVALID_ENUM
    const Status s = c.checkErrors("deliberate");
    ASSERT_FALSE(s.ok());
    EXPECT_NE(s.error().message.find("deliberate"), std::string::npos) << s.error().message;
    EXPECT_EQ(s.error().message.find('\n'), std::string::npos);
    EXPECT_TRUE(c.checkErrors("after").ok());
    // The debug log keeps it (the other tests assert an empty log).
    EXPECT_GT(c.errorLog().size(), logged);
    c.clearErrorLog();
}

}  // namespace
}  // namespace ibl::test
