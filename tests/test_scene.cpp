// The scene file (docs/scene.md): a full scene reads back as written,
// defaults per type, path resolution, and every bad input as one error line
// "FILE: JSON.PATH: problem" (the exact prefix is the oracle).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "ibl/scene/scene.h"

#ifndef IBL_TEST_TMP  // standalone builds without the test CMakeLists
#define IBL_TEST_TMP (std::filesystem::temp_directory_path() / "ibl-tests").string()
#endif
#include "test_scratch.h"

using namespace ibl;
using namespace ibl::scene;
using nlohmann::json;
namespace fs = std::filesystem;

namespace {

class SceneFile : public test::ScratchDirTest {
protected:
    SceneFile() : ScratchDirTest("scene") {}
    void SetUp() override {
        ScratchDirTest::SetUp();
        scene_ = path("scene.json");
        touch("probe.exr");
    }
    // An empty regular file (existence is all the scene reader checks).
    std::string touch(const std::string& name) {
        fs::path p = dir_ / name;
        fs::create_directories(p.parent_path());
        std::ofstream(p).put('\n');
        return p.lexically_normal().string();
    }
    // The smallest valid scene, to patch.
    static json minimal() {
        return {{"probe", {{"path", "probe.exr"}}},
                {"materials", {{"m", {{"type", "diffuse"}}}}},
                {"objects", json::array({{{"shape", "sphere"}, {"material", "m"}}})}};
    }
    Scene mustParse(const json& doc) {
        Result<Scene> s = parseScene(doc.dump(), scene_);
        EXPECT_TRUE(s.ok()) << s.error().message;
        return s.ok() ? s.value() : Scene{};
    }
    // The text of doc with the value at `ptr` replaced by raw JSON text
    // (numbers that json::dump cannot write, such as 1e999).
    static std::string withRaw(json doc, const std::string& ptr, const std::string& raw) {
        doc[json::json_pointer(ptr)] = "@RAW@";
        std::string text = doc.dump();
        text.replace(text.find("\"@RAW@\""), 7, raw);
        return text;
    }
    // The error of a text that must be refused, checked to be one line.
    std::string errorOf(const std::string& text) {
        Result<Scene> s = parseScene(text, scene_);
        if (s.ok()) {
            ADD_FAILURE() << "accepted: " << text;
            return "";
        }
        const std::string& msg = s.error().message;
        EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
        EXPECT_EQ(msg.find('\r'), std::string::npos) << msg;
        return msg;
    }
    // The error starts with "SCENE: " + expected (JSON path and the start of the problem).
    void expectErrorText(const std::string& text, const std::string& expected) {
        std::string msg = errorOf(text);
        EXPECT_EQ(msg.rfind(scene_ + ": " + expected, 0), 0u) << "message: " << msg << "\nexpected: " << expected;
    }
    void expectError(const json& doc, const std::string& expected) { expectErrorText(doc.dump(), expected); }
    std::string scene_;
};

json materialDoc(const json& material) {
    json d = {{"probe", {{"path", "probe.exr"}}},
              {"materials", {{"x", material}}},
              {"objects", json::array({{{"shape", "sphere"}, {"material", "x"}}})}};
    return d;
}


TEST_F(SceneFile, LightsAndTransparencyAreReadAndChecked) {
    json d = minimal();
    d["lights"] = json::parse(R"([{"type": "spot", "position": [0, 3, 0], "direction": [0, -2, 0],
        "inner_angle": 10, "outer_angle": 20, "shadow": "map", "map_size": 512, "pcf": 5},
        {"type": "point", "position": [1, 2, 3], "color": [1, 0.5, 0.2], "intensity": 7, "shadow": "volume"}])");
    d["transparency"] = "oit";
    d["materials"]["m"]["opacity"] = 0.25;
    d["objects"][0]["cast_shadow"] = false;
    const Scene s = mustParse(d);
    ASSERT_EQ(s.lights.size(), 2u);
    EXPECT_EQ(s.lights[0].type, LightType::spot);
    EXPECT_EQ(s.lights[0].direction, dvec3(0, -1, 0));
    EXPECT_EQ(s.lights[0].mapSize, 512);
    EXPECT_EQ(s.lights[0].pcf, 5);
    EXPECT_EQ(s.lights[1].shadow, ShadowTechnique::volume);
    EXPECT_EQ(s.lights[1].intensity, 7.0);
    EXPECT_EQ(s.transparency, TransparencyMode::oit);
    EXPECT_EQ(s.materials.at("m").opacity, 0.25);
    EXPECT_FALSE(s.objects[0].castShadow);
    struct Bad {
        const char* lights;
        const char* expected;
    };
    const Bad bad[] = {
        {R"([{"type": "sun"}])", "lights[0].type: unknown light type 'sun'"},
        {R"([{"direction": [0, 1, 0]}])", "lights[0].type: required key missing"},
        {R"([{"type": "point", "direction": [0, 1, 0]}])", "lights[0].direction: not a key of a 'point' light"},
        {R"([{"type": "directional", "direction": [0, 0, 0]}])", "lights[0].direction: not a direction"},
        {R"([{"type": "directional", "pcf": 3}])", "lights[0].pcf: only with \"shadow\": \"map\""},
        {R"([{"type": "directional", "shadow": "map", "pcf": 4}])", "lights[0].pcf: 4 is even"},
        {R"([{"type": "directional", "intensity": -1}])", "lights[0].intensity: -1 out of range"},
        {R"([{"type": "spot", "inner_angle": 30, "outer_angle": 20}])",
         "lights[0].inner_angle: 30 must be less than outer_angle"},
        {R"([{"type": "spot", "outer_angle": 85, "shadow": "map"}])",
         "lights[0].outer_angle: 85 is too wide for a spot's shadow map"},
        {R"([{"type": "point", "shadow": "stencil"}])", "lights[0].shadow: unknown shadow technique 'stencil'"},
        {R"([{"type": "point"}, {"type": "point"}, {"type": "point"}, {"type": "point"}, {"type": "point"}])",
         "lights: 5 lights (at most 4)"},
        {R"({"type": "point"})", "lights: expected an array of lights"},
        {R"([{"type": "directional", "sun": "auto", "intensity": 2}])",
         "lights[0].intensity: not with \"sun\": \"auto\""},
        {R"([{"type": "directional", "sun": "on"}])", "lights[0].sun: 'on' is not a sun mode"},
        {R"([{"type": "point", "sun": "auto"}])", "lights[0].sun: not a key of a 'point' light"},
        {R"([{"type": "directional", "sun": "auto"}, {"type": "directional", "sun": "auto"}])",
         "lights[1].sun: a second \"sun\": \"auto\" light"},
    };
    for (const Bad& b : bad) {
        json e = minimal();
        e["lights"] = json::parse(b.lights);
        expectError(e, b.expected);
    }
    json t = minimal();
    t["transparency"] = "depth";
    expectError(t, "transparency: unknown transparency mode 'depth'");
    json o = minimal();
    o["materials"]["m"]["opacity"] = 1.5;
    expectError(o, "materials.m.opacity: 1.5 out of range");
    json lm = minimal();
    lm["materials"]["f"] = {{"type", "flat"}};
    lm["objects"][0] = {{"shape", "sphere"}, {"material", "f"}, {"lightmap", "probe.exr"}};
    expectError(lm, "objects[0].lightmap: only an object with a 'diffuse' material reads a light map (this one's is 'flat')");
    lm["objects"][0]["material"] = "m";  // diffuse
    EXPECT_EQ(mustParse(lm).objects[0].lightmapPath, path("probe.exr"));
    lm["objects"][0]["lightmap"] = "missing.exr";
    expectError(lm, "objects[0].lightmap: 'missing.exr' not found");
}

}  // namespace

// ---------------------------------------------------------------- valid scenes

TEST_F(SceneFile, FullSceneReadsBackAsWritten) {
    const std::string mesh = touch("meshes/duck.glb");
    json doc = json::parse(R"({
      "version": 1,
      "probe": {"path": "probe.exr", "from": "latlong", "convention": "blender",
                "rotate": [10, -20, 30], "exposure": -1.5},
      "camera": {"position": [1, 2, 5], "target": [0, 0.5, 0], "up": [0, 1, 0], "fov_y": 45},
      "image": {"width": 640, "height": 360, "samples": 4},
      "background": {"blurred": 0.25},
      "materials": {
        "chrome": {"type": "mirror", "tint": [0.9, 0.8, 0.7]},
        "ball":   {"type": "spheremap"},
        "phong":  {"type": "glossy", "kernel": "phong", "exponent": 32, "tint": [1, 0.5, 0.25]},
        "gauss":  {"type": "glossy", "kernel": "gauss", "sharpness": 250},
        "ggx":    {"type": "glossy", "kernel": "ggx", "roughness": 0.6},
        "cm":     {"type": "chrome", "tint": [2, 2, 2]},
        "white":  {"type": "diffuse", "albedo": [1, 1, 1], "irradiance": "sh", "sh_order": 4},
        "wmap":   {"type": "diffuse", "irradiance": "map"},
        "gold":   {"type": "pbr", "base_color": [1, 0.78, 0.34], "metallic": 1, "roughness": 0.2,
                   "multiscatter": false},
        "fis":    {"type": "pbr", "specular": "fis", "fis_samples": 256},
        "base":   {"type": "flat", "color": [0.1, 0.2, 0.3]}
      },
      "objects": [
        {"shape": "sphere", "radius": 0.5, "position": [1, 0, 0], "material": "chrome"},
        {"shape": "teapot", "subdivisions": 40, "rotate": [90, 0, 0], "scale": 2, "material": "gold"},
        {"shape": "torus", "major": 2, "minor": 0.5, "material": "white"},
        {"shape": "plane", "size": 20, "position": [0, -1, 0], "material": "base"},
        {"shape": "cube", "size": 0.3, "scale": [1, 2, 3], "material": "phong"},
        {"shape": "mesh", "path": "meshes/duck.glb"}
      ]
    })");
    Scene s = mustParse(doc);
    EXPECT_EQ(s.path, scene_);
    EXPECT_EQ(s.version, 1);
    EXPECT_EQ(s.probe.path, fs::path(path("probe.exr")).lexically_normal().string());
    ASSERT_TRUE(s.probe.from.has_value());
    EXPECT_EQ(*s.probe.from, Layout::latlong);
    EXPECT_EQ(s.probe.convention, "blender");
    EXPECT_EQ(s.probe.rotateDeg, dvec3(10, -20, 30));
    EXPECT_EQ(s.probe.exposure, -1.5);
    EXPECT_EQ(s.camera.position, dvec3(1, 2, 5));
    EXPECT_EQ(s.camera.target, dvec3(0, 0.5, 0));
    EXPECT_EQ(s.camera.up, dvec3(0, 1, 0));
    EXPECT_EQ(s.camera.fovYDeg, 45.0);
    EXPECT_EQ(s.image.width, 640);
    EXPECT_EQ(s.image.height, 360);
    EXPECT_EQ(s.image.samples, 4);
    EXPECT_EQ(s.background.kind, BackgroundKind::blurred);
    EXPECT_EQ(s.background.roughness, 0.25);

    ASSERT_EQ(s.materials.size(), 11u);
    const Material& chrome = s.materials.at("chrome");
    EXPECT_EQ(chrome.name, "chrome");
    EXPECT_EQ(chrome.type, MaterialType::mirror);
    EXPECT_EQ(chrome.tint, (Rgb{0.9, 0.8, 0.7}));
    EXPECT_EQ(s.materials.at("ball").type, MaterialType::spheremap);
    const Material& phong = s.materials.at("phong");
    EXPECT_EQ(phong.type, MaterialType::glossy);
    EXPECT_EQ(phong.kernel, GlossyKernel::phong);
    EXPECT_EQ(phong.exponent, 32.0);
    EXPECT_EQ(phong.tint, (Rgb{1, 0.5, 0.25}));
    EXPECT_EQ(s.materials.at("gauss").kernel, GlossyKernel::gauss);
    EXPECT_EQ(s.materials.at("gauss").sharpness, 250.0);
    EXPECT_EQ(s.materials.at("ggx").kernel, GlossyKernel::ggx);
    EXPECT_EQ(s.materials.at("ggx").roughness, 0.6);
    EXPECT_EQ(s.materials.at("cm").type, MaterialType::chrome);
    EXPECT_EQ(s.materials.at("cm").tint, (Rgb{2, 2, 2}));
    const Material& white = s.materials.at("white");
    EXPECT_EQ(white.type, MaterialType::diffuse);
    EXPECT_EQ(white.albedo, (Rgb{1, 1, 1}));
    EXPECT_EQ(white.irradiance, IrradianceMode::sh);
    EXPECT_EQ(white.shOrder, 4);
    EXPECT_EQ(s.materials.at("wmap").irradiance, IrradianceMode::map);
    const Material& gold = s.materials.at("gold");
    EXPECT_EQ(gold.type, MaterialType::pbr);
    EXPECT_EQ(gold.baseColor, (Rgb{1, 0.78, 0.34}));
    EXPECT_EQ(gold.metallic, 1.0);
    EXPECT_EQ(gold.roughness, 0.2);
    EXPECT_FALSE(gold.multiscatter);
    EXPECT_EQ(gold.specular, scene::PbrSpecular::splitSum);
    EXPECT_EQ(s.materials.at("fis").specular, scene::PbrSpecular::fis);
    EXPECT_EQ(s.materials.at("fis").fisSamples, 256);
    EXPECT_EQ(s.materials.at("base").type, MaterialType::flat);
    EXPECT_EQ(s.materials.at("base").color, (Rgb{0.1, 0.2, 0.3}));

    ASSERT_EQ(s.objects.size(), 6u);
    EXPECT_EQ(s.objects[0].shape, ShapeKind::sphere);
    EXPECT_EQ(s.objects[0].radius, 0.5);
    EXPECT_EQ(s.objects[0].position, dvec3(1, 0, 0));
    EXPECT_EQ(s.objects[0].material, "chrome");
    EXPECT_EQ(s.objects[1].shape, ShapeKind::teapot);
    EXPECT_EQ(s.objects[1].subdivisions, 40);
    EXPECT_EQ(s.objects[1].rotateDeg, dvec3(90, 0, 0));
    EXPECT_EQ(s.objects[1].scale, dvec3(2, 2, 2));
    EXPECT_EQ(s.objects[2].shape, ShapeKind::torus);
    EXPECT_EQ(s.objects[2].major, 2.0);
    EXPECT_EQ(s.objects[2].minor, 0.5);
    EXPECT_EQ(s.objects[3].shape, ShapeKind::plane);
    EXPECT_EQ(s.objects[3].size, 20.0);
    EXPECT_EQ(s.objects[3].position, dvec3(0, -1, 0));
    EXPECT_EQ(s.objects[4].shape, ShapeKind::cube);
    EXPECT_EQ(s.objects[4].size, 0.3);
    EXPECT_EQ(s.objects[4].scale, dvec3(1, 2, 3));
    EXPECT_EQ(s.objects[5].shape, ShapeKind::mesh);
    EXPECT_EQ(s.objects[5].meshPath, mesh);
    EXPECT_EQ(s.objects[5].material, "");
}

TEST_F(SceneFile, DefaultsWhenKeysAreAbsent) {
    json doc = json::parse(R"({
      "probe": {"path": "probe.exr"},
      "materials": {
        "mi": {"type": "mirror"}, "g": {"type": "glossy"}, "ph": {"type": "glossy", "kernel": "phong"},
        "ga": {"type": "glossy", "kernel": "gauss"}, "d": {"type": "diffuse"}, "p": {"type": "pbr"},
        "f": {"type": "flat"}
      },
      "objects": [
        {"shape": "sphere", "material": "mi"}, {"shape": "teapot", "material": "mi"},
        {"shape": "torus", "material": "mi"}, {"shape": "plane", "material": "mi"},
        {"shape": "cube", "material": "mi"}
      ]
    })");
    Scene s = mustParse(doc);
    EXPECT_EQ(s.version, 1);
    EXPECT_FALSE(s.probe.from.has_value());
    EXPECT_EQ(s.probe.convention, "");
    EXPECT_EQ(s.probe.rotateDeg, dvec3(0, 0, 0));
    EXPECT_EQ(s.probe.exposure, 0.0);
    EXPECT_EQ(s.camera.position, dvec3(0, 0, 4));
    EXPECT_EQ(s.camera.target, dvec3(0, 0, 0));
    EXPECT_EQ(s.camera.up, dvec3(0, 1, 0));
    EXPECT_EQ(s.camera.fovYDeg, 30.0);
    EXPECT_EQ(s.image.width, 512);
    EXPECT_EQ(s.image.height, 512);
    EXPECT_EQ(s.image.samples, 1);
    EXPECT_EQ(s.background.kind, BackgroundKind::probe);

    ASSERT_EQ(s.materials.size(), 7u);
    EXPECT_EQ(s.materials.at("mi").tint, (Rgb{1, 1, 1}));
    EXPECT_EQ(s.materials.at("g").kernel, GlossyKernel::ggx);
    EXPECT_EQ(s.materials.at("g").roughness, 0.3);
    EXPECT_EQ(s.materials.at("g").tint, (Rgb{1, 1, 1}));
    EXPECT_EQ(s.materials.at("ph").exponent, 64.0);
    EXPECT_EQ(s.materials.at("ga").sharpness, 100.0);
    EXPECT_EQ(s.materials.at("d").albedo, (Rgb{0.8, 0.8, 0.8}));
    EXPECT_EQ(s.materials.at("d").irradiance, IrradianceMode::sh);
    EXPECT_EQ(s.materials.at("d").shOrder, 2);
    EXPECT_EQ(s.materials.at("p").baseColor, (Rgb{1, 1, 1}));
    EXPECT_EQ(s.materials.at("p").metallic, 0.0);
    EXPECT_EQ(s.materials.at("p").roughness, 0.5);
    EXPECT_TRUE(s.materials.at("p").multiscatter);
    EXPECT_EQ(s.materials.at("p").specular, scene::PbrSpecular::splitSum);
    EXPECT_EQ(s.materials.at("p").fisSamples, 64);
    EXPECT_EQ(s.materials.at("f").color, (Rgb{1, 1, 1}));

    ASSERT_EQ(s.objects.size(), 5u);
    EXPECT_EQ(s.objects[0].radius, 1.0);
    EXPECT_EQ(s.objects[1].subdivisions, 10);
    EXPECT_EQ(s.objects[2].major, 1.0);
    EXPECT_EQ(s.objects[2].minor, 0.25);
    EXPECT_EQ(s.objects[3].size, 10.0);
    EXPECT_EQ(s.objects[4].size, 1.0);
    for (const Object& o : s.objects) {
        EXPECT_EQ(o.position, dvec3(0, 0, 0));
        EXPECT_EQ(o.rotateDeg, dvec3(0, 0, 0));
        EXPECT_EQ(o.scale, dvec3(1, 1, 1));
    }
}

TEST_F(SceneFile, OtherAcceptedForms) {
    json doc = minimal();
    doc["background"] = "transparent";
    doc["image"] = {{"width", 512.0}, {"height", 1}, {"samples", 16}};  // an integral number is an integer
    doc["probe"]["from"] = "equirect";                                   // parseLayout's aliases
    doc["materials"] = json::object();
    doc["objects"] = json::array({{{"shape", "mesh"}, {"path", "a.OBJ"}}});
    touch("a.OBJ");
    Scene s = mustParse(doc);
    EXPECT_EQ(s.background.kind, BackgroundKind::transparent);
    EXPECT_EQ(s.image.width, 512);
    EXPECT_EQ(s.image.height, 1);
    EXPECT_EQ(*s.probe.from, Layout::latlong);
    EXPECT_TRUE(s.materials.empty());

    doc = minimal();
    doc["background"] = {0.5, 0, 2};
    s = mustParse(doc);
    EXPECT_EQ(s.background.kind, BackgroundKind::color);
    EXPECT_EQ(s.background.color, (Rgb{0.5, 0, 2}));
    doc["background"] = "probe";
    EXPECT_EQ(mustParse(doc).background.kind, BackgroundKind::probe);
    doc["probe"]["from"] = "hcross";
    doc["probe"]["convention"] = "gl-cube";  // cube-only preset on a cube layout
    EXPECT_EQ(mustParse(doc).probe.convention, "gl-cube");
}

// Relative paths are relative to the scene file's folder, normalised;
// absolute paths are kept (normalised); a relative scene path goes through
// the current directory.
TEST_F(SceneFile, PathsResolveAgainstTheSceneFolder) {
    const std::string probe = touch("probes/p.exr");
    const std::string mesh = touch("sub/m.gltf");
    json doc = minimal();
    doc["probe"]["path"] = "../probes/./p.exr";
    doc["objects"] = json::array({{{"shape", "mesh"}, {"path", "m.gltf"}}});
    const std::string nested = path("sub/scene.json");
    Result<Scene> s = parseScene(doc.dump(), nested);
    ASSERT_TRUE(s.ok()) << s.error().message;
    EXPECT_EQ(s->path, nested);
    EXPECT_EQ(s->probe.path, probe);
    EXPECT_EQ(s->objects[0].meshPath, mesh);
    EXPECT_TRUE(fs::path(s->probe.path).is_absolute());

    doc["probe"]["path"] = (dir_ / "probes" / ".." / "probes" / "p.exr").string();  // absolute
    s = parseScene(doc.dump(), nested);
    ASSERT_TRUE(s.ok()) << s.error().message;
    EXPECT_EQ(s->probe.path, probe);

    std::error_code ec;
    fs::path rel = fs::relative(dir_ / "sub" / "scene.json", fs::current_path(), ec);
    ASSERT_FALSE(ec) << ec.message();
    doc["probe"]["path"] = "../probes/p.exr";
    s = parseScene(doc.dump(), rel.string());
    ASSERT_TRUE(s.ok()) << s.error().message;
    EXPECT_EQ(s->path, rel.string());
    EXPECT_EQ(fs::path(s->probe.path), fs::absolute(probe).lexically_normal());
}

TEST_F(SceneFile, LoadSceneReadsTheFile) {
    std::ofstream(scene_) << minimal().dump(2);
    Result<Scene> s = loadScene(scene_);
    ASSERT_TRUE(s.ok()) << s.error().message;
    EXPECT_EQ(s->objects.size(), 1u);
    EXPECT_EQ(s->probe.path, fs::path(path("probe.exr")).lexically_normal().string());
}

TEST(SceneNames, EveryNameRoundTrips) {
    for (int k = 0; k < kMaterialTypeCount; ++k) {
        auto t = static_cast<MaterialType>(k);
        EXPECT_EQ(parseMaterialType(materialTypeName(t)), t) << k;
    }
    for (int k = 0; k < kGlossyKernelCount; ++k) {
        auto g = static_cast<GlossyKernel>(k);
        EXPECT_EQ(parseGlossyKernel(glossyKernelName(g)), g) << k;
    }
    for (int k = 0; k < kIrradianceModeCount; ++k) {
        auto m = static_cast<IrradianceMode>(k);
        EXPECT_EQ(parseIrradianceMode(irradianceModeName(m)), m) << k;
    }
    for (int k = 0; k < scene::kPbrSpecularCount; ++k) {
        auto m = static_cast<scene::PbrSpecular>(k);
        EXPECT_EQ(scene::parsePbrSpecular(scene::pbrSpecularName(m)), m) << k;
    }
    for (int k = 0; k < kShapeKindCount; ++k) {
        auto s = static_cast<ShapeKind>(k);
        EXPECT_EQ(parseShapeKind(shapeKindName(s)), s) << k;
    }
    EXPECT_STREQ(materialTypeName(MaterialType::spheremap), "spheremap");
    EXPECT_STREQ(glossyKernelName(GlossyKernel::gauss), "gauss");
    EXPECT_STREQ(shapeKindName(ShapeKind::teapot), "teapot");
    EXPECT_FALSE(parseMaterialType("Mirror").has_value());
    EXPECT_FALSE(parseShapeKind("").has_value());
    EXPECT_FALSE(parseGlossyKernel("blinn").has_value());
}

// ---------------------------------------------------------------- bad input

TEST_F(SceneFile, UnreadableFile) {
    const std::string missing = path("nope.json");
    Result<Scene> s = loadScene(missing);
    ASSERT_FALSE(s.ok());
    EXPECT_EQ(s.error().message, missing + ": cannot read (No such file or directory)");
    s = loadScene(dir_.string());
    ASSERT_FALSE(s.ok());
    EXPECT_EQ(s.error().message, dir_.string() + ": cannot read (a directory)");
}

TEST_F(SceneFile, JsonSyntaxErrorNamesLineAndColumn) {
    expectErrorText("{\n  \"probe\": {\"path\": \"probe.exr\"},\n  \"objects\": [,]\n}",
                "JSON syntax error at line 3, column 15: ");
    expectErrorText("", "JSON syntax error at line 1, column 1: ");
    expectErrorText("{\"probe\": {\"path\": \"probe.exr\"}", "JSON syntax error at line 1, column 32: ");
    expectErrorText("{} trailing", "JSON syntax error at line 1, column 6: ");
    expectErrorText("{\"a\": NaN}", "JSON syntax error at line 1, column 7: ");
}

TEST_F(SceneFile, NotAnObject) {
    expectErrorText("[1, 2]", "a scene is a JSON object, got an array");
    expectErrorText("\"scene\"", "a scene is a JSON object, got a string");
}

TEST_F(SceneFile, DuplicateKey) {
    expectErrorText(R"({"probe": {"path": "probe.exr", "path": "probe.exr"}})", "probe.path: duplicate key");
    expectErrorText(R"({"objects": [{}, {"shape": "cube", "shape": "cube"}]})", "objects[1].shape: duplicate key");
}

TEST_F(SceneFile, UnknownKeysWithSuggestions) {
    json doc = minimal();
    doc["materails"] = json::object();
    expectError(doc, "materails: unknown key (did you mean 'materials'?)");

    doc = minimal();
    doc["camera"] = {{"zoom", 2}};
    expectError(doc, "camera.zoom: unknown key (keys: position, target, up, fov_y)");
    doc["camera"] = {{"fovy", 2}};
    expectError(doc, "camera.fovy: unknown key (did you mean 'fov_y'?)");

    doc = minimal();
    doc["probe"]["pth"] = "x";
    expectError(doc, "probe.pth: unknown key (did you mean 'path'?)");
    doc = minimal();
    doc["image"] = {{"widht", 4}};
    expectError(doc, "image.widht: unknown key (did you mean 'width'?)");
    expectError(materialDoc({{"type", "mirror"}, {"tnit", {1, 1, 1}}}),
                "materials.x.tnit: unknown key (did you mean 'tint'?)");
    doc = minimal();
    doc["objects"][0]["positon"] = {0, 0, 0};
    expectError(doc, "objects[0].positon: unknown key (did you mean 'position'?)");
    doc = minimal();
    doc["background"] = {{"blured", 0.5}};
    expectError(doc, "background.blured: unknown key (did you mean 'blurred'?)");
}

TEST_F(SceneFile, KeysOfAnotherTypeOrShape) {
    std::string msg = errorOf(materialDoc({{"type", "mirror"}, {"exponent", 8}}).dump());
    EXPECT_EQ(msg, scene_ + ": materials.x.exponent: not a key of a 'mirror' material (keys: type, tint, opacity)");
    expectError(materialDoc({{"type", "glossy"}, {"kernel", "ggx"}, {"exponent", 8}}),
                "materials.x.exponent: not a key of a 'glossy' material with kernel 'ggx' "
                "(keys: type, tint, kernel, opacity, roughness)");
    expectError(materialDoc({{"type", "glossy"}, {"roughness", 0.5}, {"kernel", "phong"}}),
                "materials.x.roughness: not a key of a 'glossy' material with kernel 'phong'");
    expectError(materialDoc({{"type", "diffuse"}, {"irradiance", "map"}, {"sh_order", 3}}),
                "materials.x.sh_order: not a key of a 'diffuse' material with irradiance 'map'");
    expectError(materialDoc({{"type", "pbr"}, {"albedo", {1, 1, 1}}}),
                "materials.x.albedo: not a key of a 'pbr' material with specular 'split_sum' (keys: type, "
                "base_color, metallic, roughness, multiscatter, specular, opacity)");
    expectError(materialDoc({{"type", "pbr"}, {"fis_samples", 64}}),
                "materials.x.fis_samples: not a key of a 'pbr' material with specular 'split_sum'");
    expectError(materialDoc({{"type", "flat"}, {"tint", {1, 1, 1}}}), "materials.x.tint: not a key of a 'flat' material");

    json doc = minimal();
    doc["objects"][0] = {{"shape", "cube"}, {"radius", 1}, {"material", "m"}};
    expectError(doc, "objects[0].radius: not a key of a 'cube' object (keys: shape, position, rotate, scale, "
                     "material, cast_shadow, lightmap, size)");
    doc["objects"][0] = {{"shape", "sphere"}, {"path", "probe.exr"}, {"material", "m"}};
    expectError(doc, "objects[0].path: not a key of a 'sphere' object");
}

TEST_F(SceneFile, WrongTypes) {
    json doc = minimal();
    doc["probe"] = "probe.exr";
    expectError(doc, "probe: expected an object, got a string");
    doc = minimal();
    doc["probe"]["path"] = 3;
    expectError(doc, "probe.path: expected a string, got a number");
    doc = minimal();
    doc["image"] = {{"width", "512"}};
    expectError(doc, "image.width: expected an integer, got a string");
    doc = minimal();
    doc["camera"] = {{"position", {0, 0}}};
    expectError(doc, "camera.position: expected an array of 3 numbers, got 2");
    doc["camera"] = {{"position", {0, "1", 4}}};
    expectError(doc, "camera.position[1]: expected a number, got a string");
    doc["camera"] = {{"fov_y", true}};
    expectError(doc, "camera.fov_y: expected a number, got a boolean");
    doc = minimal();
    doc["objects"] = json::object();
    expectError(doc, "objects: expected an array of objects, got an object");
    doc = minimal();
    doc["objects"][0] = "sphere";
    expectError(doc, "objects[0]: expected an object, got a string");
    doc = minimal();
    doc["materials"] = json::array();
    expectError(doc, "materials: expected an object, got an array");
    expectError(materialDoc({{"type", "pbr"}, {"multiscatter", 1}}),
                "materials.x.multiscatter: expected a boolean (true or false), got a number");
    expectError(materialDoc({{"type", 1}}), "materials.x.type: expected a string, got a number");
    doc = minimal();
    doc["objects"][0]["scale"] = "big";
    expectError(doc, "objects[0].scale: expected a number or an array of 3 numbers, got a string");
    doc = minimal();
    doc["objects"][0]["material"] = nullptr;
    expectError(doc, "objects[0].material: expected a string, got null");
    doc = minimal();
    doc["background"] = 1;
    expectError(doc, "background: expected 'probe', 'transparent', [r, g, b] or {\"blurred\": roughness}, got a number");
}

TEST_F(SceneFile, OutOfRangeValues) {
    struct Case {
        std::string ptr;
        json value;
        std::string expected;
    };
    const std::vector<Case> cases = {
        {"/camera/fov_y", 180, "camera.fov_y: 180 out of range (must be in (0, 180))"},
        {"/camera/fov_y", 0, "camera.fov_y: 0 out of range"},
        {"/image/samples", 17, "image.samples: 17 out of range (must be an integer in [1, 16])"},
        {"/image/samples", 0, "image.samples: 0 out of range"},
        {"/image/width", 16385, "image.width: 16385 out of range (must be an integer in [1, 16384])"},
        {"/image/height", -4, "image.height: -4 out of range"},
        {"/image/width", 1e20, "image.width: 1e+20 out of range"},
        {"/probe/exposure", 65, "probe.exposure: 65 out of range (must be in [-64, 64])"},
        {"/background", json({0.5, -1, 0}), "background[1]: -1 out of range (must be >= 0)"},
        {"/background", json({{"blurred", 0}}), "background.blurred: 0 out of range (must be in (0, 1])"},
        {"/background", json({{"blurred", 1.5}}), "background.blurred: 1.5 out of range"},
        {"/objects/0/scale", 0, "objects[0].scale: 0 out of range (must be > 0)"},
        {"/objects/0/scale", json({1, -2, 1}), "objects[0].scale[1]: -2 out of range (must be > 0)"},
        {"/objects/0/radius", -1, "objects[0].radius: -1 out of range (must be > 0)"},
        {"/version", 2, "version: 2 is not supported (this reader knows version 1)"},
    };
    for (const Case& c : cases) {
        json doc = minimal();
        doc[json::json_pointer(c.ptr)] = c.value;
        SCOPED_TRACE(c.ptr);
        expectError(doc, c.expected);
    }
    struct MatCase {
        json material;
        std::string expected;
    };
    const std::vector<MatCase> mats = {
        {{{"type", "diffuse"}, {"albedo", {1, 1.5, 0}}}, "materials.x.albedo[1]: 1.5 out of range (must be in [0, 1])"},
        {{{"type", "diffuse"}, {"sh_order", 17}}, "materials.x.sh_order: 17 out of range (must be an integer in [0, 16])"},
        {{{"type", "mirror"}, {"tint", {-0.1, 0, 0}}}, "materials.x.tint[0]: -0.1 out of range (must be >= 0)"},
        {{{"type", "pbr"}, {"roughness", 1.5}}, "materials.x.roughness: 1.5 out of range (must be in [0, 1])"},
        {{{"type", "pbr"}, {"metallic", -0.5}}, "materials.x.metallic: -0.5 out of range"},
        {{{"type", "pbr"}, {"base_color", {1, 1, 2}}}, "materials.x.base_color[2]: 2 out of range"},
        {{{"type", "glossy"}, {"roughness", 0}}, "materials.x.roughness: 0 out of range (must be in (0, 1])"},
        {{{"type", "glossy"}, {"kernel", "phong"}, {"exponent", 0}}, "materials.x.exponent: 0 out of range (must be > 0)"},
        {{{"type", "glossy"}, {"kernel", "gauss"}, {"sharpness", -3}}, "materials.x.sharpness: -3 out of range"},
        {{{"type", "flat"}, {"color", {0, 0, -1}}}, "materials.x.color[2]: -1 out of range"},
        {{{"type", "pbr"}, {"specular", "fis"}, {"fis_samples", 0}},
         "materials.x.fis_samples: 0 out of range (must be an integer in [1, 4096])"},
        {{{"type", "pbr"}, {"specular", "fis"}, {"fis_samples", 4097}}, "materials.x.fis_samples: 4097 out of range"},
    };
    for (const MatCase& c : mats) {
        SCOPED_TRACE(c.material.dump());
        expectError(materialDoc(c.material), c.expected);
    }
    json doc = minimal();
    doc["objects"][0] = {{"shape", "teapot"}, {"subdivisions", 0}, {"material", "m"}};
    expectError(doc, "objects[0].subdivisions: 0 out of range (must be an integer in [1, 128])");
    doc["objects"][0] = {{"shape", "torus"}, {"minor", 1}, {"material", "m"}};
    expectError(doc, "objects[0].minor: 1 must be less than major (1)");
    doc["objects"][0] = {{"shape", "plane"}, {"size", 0}, {"material", "m"}};
    expectError(doc, "objects[0].size: 0 out of range (must be > 0)");
}

TEST_F(SceneFile, MissingRequiredKeys) {
    json doc = minimal();
    doc.erase("probe");
    expectError(doc, "probe: required key missing");
    doc = minimal();
    doc["probe"].erase("path");
    expectError(doc, "probe.path: required key missing");
    doc = minimal();
    doc.erase("objects");
    expectError(doc, "objects: required key missing");
    doc = minimal();
    doc["objects"] = json::array();
    expectError(doc, "objects: empty (a scene needs at least one object)");
    doc = minimal();
    doc["objects"][0].erase("shape");
    expectError(doc, "objects[0].shape: required key missing (one of sphere, teapot, torus, plane, cube, mesh)");
    doc = minimal();
    doc["objects"][0].erase("material");
    expectError(doc, "objects[0].material: required key missing");
    doc = minimal();
    doc["objects"][0] = {{"shape", "mesh"}};
    expectError(doc, "objects[0].path: required key missing");
    expectError(materialDoc({{"tint", {1, 1, 1}}}), "materials.x.type: required key missing (one of mirror, ");
}

TEST_F(SceneFile, UnknownMaterialReference) {
    json doc = minimal();
    doc["materials"] = {{"mirror", {{"type", "mirror"}}}, {"white", {{"type", "diffuse"}}}};
    doc["objects"] = json::array({{{"shape", "sphere"}, {"material", "white"}},
                                  {{"shape", "cube"}, {"material", "mirror"}},
                                  {{"shape", "sphere"}, {"material", "mirorr"}}});
    std::string msg = errorOf(doc.dump());
    EXPECT_EQ(msg, scene_ + ": objects[2].material: unknown material 'mirorr' (did you mean 'mirror'?)");
    doc["objects"][2]["material"] = "gold";
    expectError(doc, "objects[2].material: unknown material 'gold' (materials: mirror, white)");
    doc.erase("materials");
    expectError(doc, "objects[0].material: unknown material 'white' (the scene has no materials)");
}

TEST_F(SceneFile, UnknownMaterialType) {
    expectError(materialDoc({{"type", "mirorr"}}), "materials.x.type: unknown material type 'mirorr' (did you mean 'mirror'?)");
    expectError(materialDoc({{"type", "velvet"}}),
                "materials.x.type: unknown material type 'velvet' (known: mirror, spheremap, glossy, chrome, "
                "diffuse, pbr, flat)");
}

TEST_F(SceneFile, UnknownKernelOrIrradianceMode) {
    expectError(materialDoc({{"type", "glossy"}, {"kernel", "gaus"}}),
                "materials.x.kernel: unknown kernel 'gaus' (did you mean 'gauss'?)");
    expectError(materialDoc({{"type", "glossy"}, {"kernel", "beckmann"}}),
                "materials.x.kernel: unknown kernel 'beckmann' (known: phong, gauss, ggx)");
    expectError(materialDoc({{"type", "diffuse"}, {"irradiance", "spherical"}}),
                "materials.x.irradiance: unknown irradiance mode 'spherical' (known: sh, map)");
    expectError(materialDoc({{"type", "pbr"}, {"specular", "fsi"}}),
                "materials.x.specular: unknown specular mode 'fsi' (did you mean 'fis'?)");
}

TEST_F(SceneFile, UnknownShape) {
    json doc = minimal();
    doc["objects"][0]["shape"] = "shpere";
    expectError(doc, "objects[0].shape: unknown shape 'shpere' (did you mean 'sphere'?)");
    doc["objects"][0]["shape"] = "pyramid";
    expectError(doc, "objects[0].shape: unknown shape 'pyramid' (known: sphere, teapot, torus, plane, cube, mesh)");
}

TEST_F(SceneFile, UnknownLayout) {
    json doc = minimal();
    doc["probe"]["from"] = "latlon g";
    expectError(doc, "probe.from: unknown layout 'latlon g' (did you mean 'latlong'?)");
    doc["probe"]["from"] = "cylindrical";
    expectError(doc, "probe.from: unknown layout 'cylindrical' (known: latlong, faces, vstrip, ");
}

TEST_F(SceneFile, UnknownConvention) {
    json doc = minimal();
    doc["probe"]["convention"] = "blendr";
    expectError(doc, "probe.convention: unknown convention 'blendr' (did you mean 'blender'?)");
    doc["probe"]["convention"] = "maya";
    expectError(doc, "probe.convention: unknown convention 'maya' (known: openexr, mitsuba, ");
    doc["probe"]["convention"] = "gl-cube";
    doc["probe"]["from"] = "latlong";
    expectError(doc, "probe.convention: 'gl-cube' applies to cube layouts only, but probe.from is 'latlong'");
}

TEST_F(SceneFile, UnknownBackground) {
    json doc = minimal();
    doc["background"] = "blurred";
    expectError(doc, "background: 'blurred' is not a background; a blurred probe is written {\"blurred\": roughness}");
    doc["background"] = "prob";
    expectError(doc, "background: unknown background 'prob' (did you mean 'probe'?)");
    doc["background"] = "black";
    expectError(doc, "background: unknown background 'black' (expected 'probe', 'transparent', [r, g, b] or ");
}

TEST_F(SceneFile, CameraPositionEqualsTarget) {
    json doc = minimal();
    doc["camera"] = {{"position", {1, 2, 3}}, {"target", {1, 2, 3}}};
    expectError(doc, "camera.target: equals camera.position");
    doc["camera"] = {{"position", {0, 0, 0}}};  // target defaults to the origin
    expectError(doc, "camera.target: equals camera.position");
    doc["camera"] = {{"position", {1e308, 0, 0}}, {"target", {-1e308, 0, 0}}};
    expectError(doc, "camera.target: distance to camera.position is not a finite positive number");
}

TEST_F(SceneFile, CameraUpParallelToView) {
    json doc = minimal();
    doc["camera"] = {{"position", {0, 5, 0}}, {"target", {0, 0, 0}}};  // up defaults to +Y
    expectError(doc, "camera.up: parallel to the view direction");
    doc["camera"] = {{"position", {0, 0, 4}}, {"up", {0, 0, -2}}};
    expectError(doc, "camera.up: parallel to the view direction");
    doc["camera"] = {{"up", {0, 0, 0}}};
    expectError(doc, "camera.up: zero vector");
    doc["camera"] = {{"position", {0, 5, 0}}, {"up", {0, 0, 1}}};  // looking down is fine with another up
    EXPECT_TRUE(parseScene(doc.dump(), scene_).ok());
}

TEST_F(SceneFile, ZeroSizeImage) {
    json doc = minimal();
    doc["image"] = {{"width", 0}};
    expectError(doc, "image.width: 0 out of range (must be an integer in [1, 16384])");
    doc["image"] = {{"width", 16}, {"height", 0}};
    expectError(doc, "image.height: 0 out of range (must be an integer in [1, 16384])");
}

// Numbers that overflow a double (1e999 reads as inf) are refused wherever
// a number may stand.
TEST_F(SceneFile, NonFiniteNumbersEverywhere) {
    json doc = minimal();
    doc["materials"] = {{"mi", {{"type", "mirror"}, {"tint", {1, 1, 1}}}},
                        {"g", {{"type", "glossy"}, {"kernel", "phong"}, {"exponent", 1}}},
                        {"ga", {{"type", "glossy"}, {"kernel", "gauss"}, {"sharpness", 1}}},
                        {"gg", {{"type", "glossy"}, {"roughness", 0.5}}},
                        {"d", {{"type", "diffuse"}, {"albedo", {1, 1, 1}}, {"sh_order", 2}}},
                        {"p", {{"type", "pbr"}, {"base_color", {1, 1, 1}}, {"metallic", 0}, {"roughness", 0}}},
                        {"f", {{"type", "flat"}, {"color", {1, 1, 1}}}}};
    doc["objects"] = json::array({{{"shape", "sphere"}, {"radius", 1}, {"position", {0, 0, 0}},
                                   {"rotate", {0, 0, 0}}, {"scale", 1}, {"material", "mi"}},
                                  {{"shape", "torus"}, {"major", 1}, {"minor", 0.5}, {"scale", {1, 1, 1}},
                                   {"material", "mi"}},
                                  {{"shape", "teapot"}, {"subdivisions", 4}, {"material", "mi"}},
                                  {{"shape", "cube"}, {"size", 1}, {"material", "mi"}}});
    doc["probe"]["rotate"] = {0, 0, 0};
    doc["probe"]["exposure"] = 0;
    doc["camera"] = {{"position", {0, 0, 4}}, {"target", {0, 0, 0}}, {"up", {0, 1, 0}}, {"fov_y", 30}};
    doc["image"] = {{"width", 8}, {"height", 8}, {"samples", 1}};
    doc["version"] = 1;
    ASSERT_TRUE(parseScene(doc.dump(), scene_).ok()) << parseScene(doc.dump(), scene_).error().message;

    const std::vector<std::pair<std::string, std::string>> places = {
        {"/version", "version"},
        {"/probe/rotate/1", "probe.rotate[1]"},
        {"/probe/exposure", "probe.exposure"},
        {"/camera/position/0", "camera.position[0]"},
        {"/camera/target/2", "camera.target[2]"},
        {"/camera/up/1", "camera.up[1]"},
        {"/camera/fov_y", "camera.fov_y"},
        {"/image/width", "image.width"},
        {"/image/height", "image.height"},
        {"/image/samples", "image.samples"},
        {"/materials/mi/tint/0", "materials.mi.tint[0]"},
        {"/materials/g/exponent", "materials.g.exponent"},
        {"/materials/ga/sharpness", "materials.ga.sharpness"},
        {"/materials/gg/roughness", "materials.gg.roughness"},
        {"/materials/d/albedo/2", "materials.d.albedo[2]"},
        {"/materials/d/sh_order", "materials.d.sh_order"},
        {"/materials/p/base_color/1", "materials.p.base_color[1]"},
        {"/materials/p/metallic", "materials.p.metallic"},
        {"/materials/p/roughness", "materials.p.roughness"},
        {"/materials/f/color/0", "materials.f.color[0]"},
        {"/objects/0/radius", "objects[0].radius"},
        {"/objects/0/position/1", "objects[0].position[1]"},
        {"/objects/0/rotate/2", "objects[0].rotate[2]"},
        {"/objects/0/scale", "objects[0].scale"},
        {"/objects/1/major", "objects[1].major"},
        {"/objects/1/minor", "objects[1].minor"},
        {"/objects/1/scale/0", "objects[1].scale[0]"},
        {"/objects/2/subdivisions", "objects[2].subdivisions"},
        {"/objects/3/size", "objects[3].size"},
    };
    for (const auto& [ptr, jsonPath] : places) {
        for (const char* raw : {"1e999", "-1e999"}) {
            SCOPED_TRACE(ptr + " = " + raw);
            expectErrorText(withRaw(doc, ptr, raw), jsonPath + ": number out of range (overflows a double");
        }
    }
    json bg = minimal();
    expectErrorText(withRaw(bg, "/background", "[0, 1e999, 0]"), "background[1]: number out of range");
    expectErrorText(withRaw(bg, "/background", "{\"blurred\": 1e999}"), "background.blurred: number out of range");
}

TEST_F(SceneFile, IntegersWhereIntegersAreRequired) {
    json doc = minimal();
    doc["image"] = {{"width", 512.5}};
    expectError(doc, "image.width: 512.5 is not an integer");
    doc["image"] = {{"samples", 2.25}};
    expectError(doc, "image.samples: 2.25 is not an integer");
    doc = minimal();
    doc["version"] = 1.5;
    expectError(doc, "version: 1.5 is not an integer");
    expectError(materialDoc({{"type", "diffuse"}, {"sh_order", 2.5}}), "materials.x.sh_order: 2.5 is not an integer");
    doc = minimal();
    doc["objects"][0] = {{"shape", "teapot"}, {"subdivisions", 10.5}, {"material", "m"}};
    expectError(doc, "objects[0].subdivisions: 10.5 is not an integer");
    // beyond 64 bits the parser gives a float: still out of range, not wrapped
    expectErrorText(withRaw(minimal(), "/image", "{\"width\": 99999999999999999999}"),
                "image.width: 1e+20 out of range");
    expectErrorText(withRaw(minimal(), "/image", "{\"width\": 18446744073709551615}"),
                "image.width: 18446744073709551615 out of range");
}

TEST_F(SceneFile, ProbeFileMissingOrNotRegular) {
    json doc = minimal();
    doc["probe"]["path"] = "x.exr";
    std::string msg = errorOf(doc.dump());
    const std::string resolved = (dir_ / "x.exr").lexically_normal().string();
    EXPECT_EQ(msg, scene_ + ": probe.path: 'x.exr' not found (resolved to " + resolved + ")");

    fs::create_directories(dir_ / "folder.exr");
    doc["probe"]["path"] = "folder.exr";
    expectError(doc, "probe.path: 'folder.exr' is not a regular file (a directory, resolved to ");
    doc["probe"]["path"] = "";
    expectError(doc, "probe.path: empty path");
}

TEST_F(SceneFile, MeshFileMissingOrNotRegular) {
    json doc = minimal();
    doc["objects"].push_back({{"shape", "mesh"}, {"path", "meshes/teapot.glb"}});
    expectError(doc, "objects[1].path: 'meshes/teapot.glb' not found (resolved to " +
                         (dir_ / "meshes/teapot.glb").lexically_normal().string() + ")");
    fs::create_directories(dir_ / "d.obj");
    doc["objects"][1]["path"] = "d.obj";
    expectError(doc, "objects[1].path: 'd.obj' is not a regular file");
    touch("model.ply");
    doc["objects"][1]["path"] = "model.ply";
    expectError(doc, "objects[1].path: 'model.ply' is not a .gltf, .glb or .obj file");
}

TEST_F(SceneFile, OtherStructuralErrors) {
    json doc = minimal();
    doc["materials"][""] = {{"type", "mirror"}};
    expectError(doc, "materials[\"\"]: empty material name");
    doc = minimal();
    doc["materials"]["my mat"] = {{"type", "lambert"}};
    expectError(doc, "materials[\"my mat\"].type: unknown material type 'lambert'");
    doc = minimal();
    doc["background"] = {{"blurred", 0.5}, {"color", {1, 1, 1}}};
    expectError(doc, "background.color: unknown key (keys: blurred)");
    doc["background"] = json::object();
    expectError(doc, "background.blurred: required key missing");
}

// User text echoed in a message cannot break it into lines.
TEST_F(SceneFile, MessagesStayOneLine) {
    json doc = minimal();
    doc["objects"][0]["material"] = "two\nlines";
    expectError(doc, "objects[0].material: unknown material 'two\\nlines'");
    doc = minimal();
    doc["camera"] = {{"bad\nkey", 1}};
    expectError(doc, "camera[\"bad\\nkey\"]: unknown key");
    doc = minimal();
    doc["probe"]["path"] = "a\rb\tc.exr";
    expectError(doc, "probe.path: 'a\\rb\\tc.exr' not found");
    expectErrorText("{\n\"probe\": \"\x01\"}", "JSON syntax error at line 2, column ");
}
