// The scene file of `ibl render`: JSON text -> validated Scene (docs/scene.md).
//
// Validation walks the document once, key by key, in a fixed order (at each
// object: unknown keys first, then every known key in schema order), and
// stops at the first problem: a SceneError carrying the finished one-line
// message, thrown inside this file only and turned into an ibl::Error at the
// two entry points.
#include "ibl/scene/scene.h"
#include "ibl/enum_names.h"
#include "ibl/text.h"

#include <algorithm>
#include <array>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>
#include <span>
#include <string>
#include <system_error>
#include <vector>

#include <glm/geometric.hpp>
#include <nlohmann/json.hpp>

#include "ibl/orient.h"

namespace ibl::scene {
namespace {

using json = nlohmann::json;
using Keys = std::span<const std::string_view>;
namespace fs = std::filesystem;

// ---------------------------------------------------------------- tables
// One row per value of each enum, in enum order (checked below).

struct MaterialTypeRow {
    MaterialType type;
    std::string_view name;
    Keys keys;  // every key of the type ("glossy" and "diffuse" add the key of their sub-choice)
};
constexpr std::string_view kTintKeys[] = {"type", "tint", "opacity"};
constexpr std::string_view kGlossyKeys[] = {"type", "tint", "kernel", "opacity"};
constexpr std::string_view kDiffuseKeys[] = {"type", "albedo", "irradiance", "opacity"};
constexpr std::string_view kPbrKeys[] = {"type",         "base_color", "metallic", "roughness",
                                         "multiscatter", "specular",   "opacity"};
constexpr std::string_view kFlatKeys[] = {"type", "color", "opacity"};
constexpr std::array<MaterialTypeRow, kMaterialTypeCount> kMaterialTypes{{
    {MaterialType::mirror, "mirror", kTintKeys},
    {MaterialType::spheremap, "spheremap", kTintKeys},
    {MaterialType::glossy, "glossy", kGlossyKeys},
    {MaterialType::chrome, "chrome", kTintKeys},
    {MaterialType::diffuse, "diffuse", kDiffuseKeys},
    {MaterialType::pbr, "pbr", kPbrKeys},
    {MaterialType::flat, "flat", kFlatKeys},
}};

struct GlossyKernelRow {
    GlossyKernel kernel;
    std::string_view name;
    std::string_view parameterKey;  // the kernel's width parameter
};
constexpr std::array<GlossyKernelRow, kGlossyKernelCount> kGlossyKernels{{
    {GlossyKernel::phong, "phong", "exponent"},
    {GlossyKernel::gauss, "gauss", "sharpness"},
    {GlossyKernel::ggx, "ggx", "roughness"},
}};

// A material's sub-choice (diffuse irradiance, pbr specular) and the key it adds.
template <class Mode>
struct SubChoiceRow {
    Mode mode;
    std::string_view name;
    std::string_view extraKey;  // "" = none
};
using IrradianceModeRow = SubChoiceRow<IrradianceMode>;
using PbrSpecularRow = SubChoiceRow<PbrSpecular>;
constexpr std::array<IrradianceModeRow, kIrradianceModeCount> kIrradianceModes{{
    {IrradianceMode::sh, "sh", "sh_order"},
    {IrradianceMode::map, "map", ""},
}};

constexpr std::array<PbrSpecularRow, kPbrSpecularCount> kPbrSpeculars{{
    {PbrSpecular::splitSum, "split_sum", ""},
    {PbrSpecular::fis, "fis", "fis_samples"},
}};

struct ShapeRow {
    ShapeKind shape;
    std::string_view name;
    Keys keys;  // the shape's own keys (besides kObjectKeys)
};
constexpr std::string_view kObjectKeys[] = {"shape",    "position",    "rotate",  "scale",
                                            "material", "cast_shadow", "lightmap"};
constexpr std::string_view kSphereKeys[] = {"radius"};
constexpr std::string_view kTeapotKeys[] = {"subdivisions"};
constexpr std::string_view kTorusKeys[] = {"major", "minor"};
constexpr std::string_view kSizeKeys[] = {"size"};
constexpr std::string_view kMeshKeys[] = {"path"};
constexpr std::array<ShapeRow, kShapeKindCount> kShapes{{
    {ShapeKind::sphere, "sphere", kSphereKeys},
    {ShapeKind::teapot, "teapot", kTeapotKeys},
    {ShapeKind::torus, "torus", kTorusKeys},
    {ShapeKind::plane, "plane", kSizeKeys},
    {ShapeKind::cube, "cube", kSizeKeys},
    {ShapeKind::mesh, "mesh", kMeshKeys},
}};

template <class Rows, class Field>
constexpr bool inEnumOrder(const Rows& rows, Field field) {
    for (std::size_t k = 0; k < rows.size(); ++k)
        if (static_cast<std::size_t>(rows[k].*field) != k) return false;
    return true;
}
static_assert(inEnumOrder(kMaterialTypes, &MaterialTypeRow::type));
static_assert(inEnumOrder(kGlossyKernels, &GlossyKernelRow::kernel));
static_assert(inEnumOrder(kIrradianceModes, &IrradianceModeRow::mode));
static_assert(inEnumOrder(kPbrSpeculars, &PbrSpecularRow::mode));
static_assert(inEnumOrder(kShapes, &ShapeRow::shape));

constexpr auto kLightTypes = std::to_array<EnumName<LightType>>({
    {LightType::directional, "directional"},
    {LightType::point, "point"},
    {LightType::spot, "spot"},
});
constexpr auto kShadowTechniques = std::to_array<EnumName<ShadowTechnique>>({
    {ShadowTechnique::none, "none"},
    {ShadowTechnique::planar, "planar"},
    {ShadowTechnique::map, "map"},
    {ShadowTechnique::volume, "volume"},
});
constexpr auto kTransparencyModes = std::to_array<EnumName<TransparencyMode>>({
    {TransparencyMode::sorted, "sorted"},
    {TransparencyMode::oit, "oit"},
});
static_assert(kLightTypes.size() == kLightTypeCount && kShadowTechniques.size() == kShadowTechniqueCount &&
              kTransparencyModes.size() == kTransparencyModeCount);
// A light's keys: common, then its type's.
constexpr std::string_view kLightCommonKeys[] = {"type", "color", "intensity", "shadow", "map_size", "pcf"};
constexpr std::string_view kDirectionalKeys[] = {"direction", "sun"};
constexpr std::string_view kPointKeys[] = {"position"};
constexpr std::string_view kSpotKeys[] = {"position", "direction", "inner_angle", "outer_angle"};
constexpr Keys kLightTypeKeys[kLightTypeCount] = {kDirectionalKeys, kPointKeys, kSpotKeys};

constexpr std::string_view kTopKeys[] = {"version",   "probe",   "camera", "image",       "background",
                                         "materials", "objects", "lights", "transparency"};
constexpr std::string_view kProbeKeys[] = {"path", "from", "convention", "rotate", "exposure"};
constexpr std::string_view kCameraKeys[] = {"position", "target", "up", "fov_y"};
constexpr std::string_view kImageKeys[] = {"width", "height", "samples"};
constexpr std::string_view kBlurredKeys[] = {"blurred"};

constexpr int kMaxImageSide = 16384;
constexpr double kMaxExposureStops = 64.0;  // 2^64 keeps float radiance finite

template <class Rows>
std::vector<std::string_view> rowNames(const Rows& rows) {
    std::vector<std::string_view> v;
    for (const auto& r : rows) v.push_back(r.name);
    return v;
}

// ---------------------------------------------------------------- text helpers

std::string join(const std::vector<std::string_view>& items) {
    std::string s;
    for (std::string_view i : items) (s.empty() ? s : s += ", ") += i;
    return s;
}
std::vector<std::string_view> toVector(Keys k) { return {k.begin(), k.end()}; }

// A user's text made safe for a one-line message: control characters
// escaped, long text cut.
std::string escaped(std::string_view s) {
    constexpr std::size_t kMaxShown = 4096;  // PATH_MAX: paths are shown whole
    std::string out;
    for (std::size_t k = 0; k < s.size() && k < kMaxShown; ++k) {
        unsigned char c = static_cast<unsigned char>(s[k]);
        if (c == '\n') out += "\\n";
        else if (c == '\t') out += "\\t";
        else if (c == '\r') out += "\\r";
        else if (c < 0x20 || c == 0x7f) {
            char buf[8];
            std::snprintf(buf, sizeof buf, "\\x%02x", c);
            out += buf;
        } else out += static_cast<char>(c);
    }
    if (s.size() > kMaxShown) out += "...";
    return out;
}
std::string inQuotes(std::string_view s) { return "'" + escaped(s) + "'"; }

// Shortest text that reads back as the same double.
std::string numberText(double v) {
    if (std::isnan(v)) return "nan";
    if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
    char buf[64];
    auto [end, ec] = std::to_chars(buf, buf + sizeof buf, v);
    return ec == std::errc() ? std::string(buf, end) : std::to_string(v);
}

// " (did you mean 'x'?)" for the nearest candidate within 2 edits (and
// fewer edits than the word has characters), else "".
std::string didYouMean(std::string_view word, const std::vector<std::string_view>& candidates) {
    const auto best = nearestName(word, candidates);
    return best ? " (did you mean " + inQuotes(*best) + "?)" : "";
}

// "a.b" for identifier-like keys, a["odd key"] otherwise.
std::string keyPath(const std::string& parent, std::string_view key) {
    bool plain = !key.empty() && !(key[0] >= '0' && key[0] <= '9');
    for (char c : key)
        plain = plain && ((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                          c == '_' || c == '-');
    if (!plain) return parent + "[\"" + escaped(key) + "\"]";
    return parent.empty() ? std::string(key) : parent + "." + std::string(key);
}
std::string indexPath(const std::string& parent, std::size_t index) {
    return parent + "[" + std::to_string(index) + "]";
}

const char* jsonTypeName(const json& j) {
    switch (j.type()) {
        case json::value_t::null: return "null";
        case json::value_t::object: return "an object";
        case json::value_t::array: return "an array";
        case json::value_t::string: return "a string";
        case json::value_t::boolean: return "a boolean";
        case json::value_t::number_integer:
        case json::value_t::number_unsigned:
        case json::value_t::number_float: return "a number";
        case json::value_t::binary: return "binary data";
        case json::value_t::discarded: return "nothing";
    }
    return "?";
}

// ---------------------------------------------------------------- the reader

struct SceneError {
    std::string message;
};

// A number within a range; an open bound excludes its end, an infinite
// bound is no bound.
struct Range {
    double lo = -std::numeric_limits<double>::infinity();
    double hi = std::numeric_limits<double>::infinity();
    bool loOpen = false, hiOpen = false;
    std::string text() const {
        bool hasLo = std::isfinite(lo), hasHi = std::isfinite(hi);
        if (hasLo && !hasHi) return (loOpen ? "> " : ">= ") + numberText(lo);
        if (!hasLo && hasHi) return (hiOpen ? "< " : "<= ") + numberText(hi);
        return "in " + std::string(loOpen ? "(" : "[") + numberText(lo) + ", " + numberText(hi) +
               (hiOpen ? ")" : "]");
    }
    bool contains(double v) const {
        return (loOpen ? v > lo : v >= lo) && (hiOpen ? v < hi : v <= hi);
    }
};

// Where a rule of the schema applies: the scene file and a JSON path.
class Reader {
public:
    Reader(std::string file) : file_(std::move(file)) {}

    [[noreturn]] void fail(const std::string& path, const std::string& problem) const {
        throw SceneError{file_ + ": " + (path.empty() ? "" : path + ": ") + problem};
    }

    void expectType(const json& j, const std::string& path, bool ok, const char* expected) const {
        if (!ok) fail(path, std::string("expected ") + expected + ", got " + jsonTypeName(j));
    }
    const json& object(const json& j, const std::string& path) const {
        expectType(j, path, j.is_object(), "an object");
        return j;
    }
    std::string string(const json& j, const std::string& path) const {
        expectType(j, path, j.is_string(), "a string");
        return j.get<std::string>();
    }
    bool boolean(const json& j, const std::string& path) const {
        expectType(j, path, j.is_boolean(), "a boolean (true or false)");
        return j.get<bool>();
    }
    // Any finite number (JSON cannot hold NaN or Inf, but 1e999 reads as inf).
    double number(const json& j, const std::string& path) const {
        expectType(j, path, j.is_number(), "a number");
        double v = j.get<double>();
        if (!std::isfinite(v)) fail(path, "number out of range (overflows a double, read as " + numberText(v) + ")");
        return v;
    }

    double number(const json& j, const std::string& path, const Range& r) const {
        double v = number(j, path);
        if (!r.contains(v)) fail(path, numberText(v) + " out of range (must be " + r.text() + ")");
        return v;
    }
    int integer(const json& j, const std::string& path, int lo, int hi) const {
        expectType(j, path, j.is_number(), "an integer");
        std::string shown;
        bool inRange = false;
        long long v = 0;
        if (j.is_number_unsigned()) {
            auto u = j.get<std::uint64_t>();
            shown = std::to_string(u);
            inRange = u <= static_cast<std::uint64_t>(hi) && static_cast<long long>(u) >= lo;
            v = inRange ? static_cast<long long>(u) : 0;
        } else if (j.is_number_integer()) {
            v = j.get<std::int64_t>();
            shown = std::to_string(v);
            inRange = v >= lo && v <= hi;
        } else {
            double d = number(j, path);
            if (d != std::floor(d)) fail(path, numberText(d) + " is not an integer");
            shown = numberText(d);
            inRange = d >= lo && d <= hi;
            v = inRange ? static_cast<long long>(d) : 0;
        }
        if (!inRange)
            fail(path, shown + " out of range (must be an integer in [" + std::to_string(lo) + ", " +
                           std::to_string(hi) + "])");
        return static_cast<int>(v);
    }
    template <std::size_t N>
    std::array<double, N> numbers(const json& j, const std::string& path, const Range& r) const {
        std::string expected = "an array of " + std::to_string(N) + " numbers";
        expectType(j, path, j.is_array(), expected.c_str());
        if (j.size() != N) fail(path, "expected " + expected + ", got " + std::to_string(j.size()));
        std::array<double, N> v{};
        for (std::size_t k = 0; k < N; ++k) v[k] = number(j[k], indexPath(path, k), r);
        return v;
    }
    dvec3 vec3(const json& j, const std::string& path, const Range& r = {}) const {
        auto a = numbers<3>(j, path, r);
        return {a[0], a[1], a[2]};
    }
    Rgb rgb(const json& j, const std::string& path, const Range& r) const { return numbers<3>(j, path, r); }

    // Unknown keys of an object: near misses get a suggestion, others the list.
    void checkKeys(const json& obj, const std::string& path, const std::vector<std::string_view>& known) const {
        for (const auto& [key, value] : obj.items()) {
            if (std::find(known.begin(), known.end(), key) != known.end()) continue;
            std::string hint = didYouMean(key, known);
            fail(keyPath(path, key), "unknown key" + (hint.empty() ? " (keys: " + join(known) + ")" : hint));
        }
    }
    // As checkKeys, where some keys belong to other variants (a material's
    // type, an object's shape): those are named as such.
    void checkVariantKeys(const json& obj, const std::string& path, const std::vector<std::string_view>& known,
                          const std::vector<std::string_view>& allVariants, const std::string& variant) const {
        for (const auto& [key, value] : obj.items()) {
            if (std::find(known.begin(), known.end(), key) != known.end()) continue;
            if (std::find(allVariants.begin(), allVariants.end(), key) != allVariants.end())
                fail(keyPath(path, key), "not a key of " + variant + " (keys: " + join(known) + ")");
            std::string hint = didYouMean(key, known);
            fail(keyPath(path, key), "unknown key" + (hint.empty() ? " (keys: " + join(known) + ")" : hint));
        }
    }
    const json* find(const json& obj, std::string_view key) const {
        auto it = obj.find(key);
        return it == obj.end() ? nullptr : &*it;
    }
    const json& require(const json& obj, const std::string& path, std::string_view key,
                        const std::string& hint = "") const {
        const json* j = find(obj, key);
        if (!j) fail(keyPath(path, key), "required key missing" + hint);
        return *j;
    }
    // A name from a list (with aliases accepted by `parse`).
    template <class T, class Parse>
    T choice(const json& j, const std::string& path, const char* what, const std::vector<std::string_view>& names,
             Parse parse) const {
        std::string s = string(j, path);
        std::optional<T> v = parse(s);
        if (!v) {
            std::string hint = didYouMean(s, names);
            fail(path, std::string("unknown ") + what + " " + inQuotes(s) +
                           (hint.empty() ? " (known: " + join(names) + ")" : hint));
        }
        return *v;
    }

    // A file named by the scene: relative to the scene's folder, made
    // absolute and lexically normalised; it must exist and be a regular file.
    std::string file(const json& j, const std::string& path) const {
        std::string given = string(j, path);
        if (given.empty()) fail(path, "empty path");
        fs::path p(given);
        std::error_code ec;
        if (p.is_relative()) p = fs::absolute(fs::path(file_).parent_path() / p, ec);
        if (ec) fail(path, inQuotes(given) + ": cannot resolve (" + ec.message() + ")");
        p = p.lexically_normal();
        const std::string resolved = p.string();
        fs::file_status st = fs::status(p, ec);
        if (st.type() == fs::file_type::not_found)
            fail(path, inQuotes(given) + " not found (resolved to " + escaped(resolved) + ")");
        if (ec) fail(path, inQuotes(given) + ": cannot check (" + ec.message() + "; resolved to " + escaped(resolved) + ")");
        if (st.type() != fs::file_type::regular) {
            const char* kind = st.type() == fs::file_type::directory ? "a directory" : "a special file";
            fail(path, inQuotes(given) + " is not a regular file (" + kind + ", resolved to " + escaped(resolved) + ")");
        }
        return resolved;
    }

private:
    std::string file_;
};

const Range kPositive{0.0, std::numeric_limits<double>::infinity(), true, false};
const Range kNonNegative{0.0, std::numeric_limits<double>::infinity(), false, false};
const Range kUnit{0.0, 1.0, false, false};
const Range kUnitOpenLow{0.0, 1.0, true, false};

// ---------------------------------------------------------------- sections

ProbeSpec readProbe(const Reader& r, const json& j) {
    const std::string path = "probe";
    r.object(j, path);
    r.checkKeys(j, path, toVector(kProbeKeys));
    ProbeSpec p;
    p.path = r.file(r.require(j, path, "path"), "probe.path");
    if (const json* v = r.find(j, "from")) {
        std::vector<std::string_view> names;
        for (Layout l : kAllLayouts) names.push_back(layoutName(l));
        p.from = r.choice<Layout>(*v, "probe.from", "layout", names, [](const std::string& s) { return parseLayout(s); });
    }
    if (const json* v = r.find(j, "convention")) {
        std::string name = r.string(*v, "probe.convention");
        Result<Convention> c = findConvention(name);
        if (!c) {
            std::vector<std::string_view> names;
            for (const Convention& k : conventions()) names.push_back(k.name);
            std::string hint = didYouMean(name, names);
            r.fail("probe.convention",
                   "unknown convention " + inQuotes(name) + (hint.empty() ? " (known: " + join(names) + ")" : hint));
        }
        if (c->cubeOnly && p.from && !isCubeLayout(*p.from))
            r.fail("probe.convention", inQuotes(c->name) + " applies to cube layouts only, but probe.from is " +
                                           inQuotes(layoutName(*p.from)));
        p.convention = c->name;
    }
    if (const json* v = r.find(j, "rotate")) p.rotateDeg = r.vec3(*v, "probe.rotate");
    if (const json* v = r.find(j, "exposure"))
        p.exposure = r.number(*v, "probe.exposure", Range{-kMaxExposureStops, kMaxExposureStops});
    return p;
}

Camera readCamera(const Reader& r, const json& j) {
    const std::string path = "camera";
    r.object(j, path);
    r.checkKeys(j, path, toVector(kCameraKeys));
    Camera c;
    if (const json* v = r.find(j, "position")) c.position = r.vec3(*v, "camera.position");
    if (const json* v = r.find(j, "target")) c.target = r.vec3(*v, "camera.target");
    if (const json* v = r.find(j, "up")) c.up = r.vec3(*v, "camera.up");
    if (const json* v = r.find(j, "fov_y")) c.fovYDeg = r.number(*v, "camera.fov_y", Range{0.0, 180.0, true, true});
    const dvec3 view = c.target - c.position;
    const double dist = glm::length(view);
    if (c.position == c.target)
        r.fail("camera.target", "equals camera.position (the camera has no view direction)");
    if (!std::isfinite(dist) || dist == 0.0)
        r.fail("camera.target", "distance to camera.position is not a finite positive number");
    const double upLength = glm::length(c.up);
    if (upLength == 0.0) r.fail("camera.up", "zero vector");
    if (!std::isfinite(upLength)) r.fail("camera.up", "length overflows a double");
    // sin of the angle between up and the view direction
    const double s = glm::length(glm::cross(c.up / upLength, view / dist));
    if (!(s > 1e-9)) r.fail("camera.up", "parallel to the view direction (camera.target - camera.position)");
    return c;
}

ImageSpec readImage(const Reader& r, const json& j) {
    const std::string path = "image";
    r.object(j, path);
    r.checkKeys(j, path, toVector(kImageKeys));
    ImageSpec im;
    if (const json* v = r.find(j, "width")) im.width = r.integer(*v, "image.width", 1, kMaxImageSide);
    if (const json* v = r.find(j, "height")) im.height = r.integer(*v, "image.height", 1, kMaxImageSide);
    if (const json* v = r.find(j, "samples")) im.samples = r.integer(*v, "image.samples", 1, 16);
    return im;
}

Background readBackground(const Reader& r, const json& j) {
    const std::string path = "background";
    Background b;
    const char* expected = "'probe', 'transparent', [r, g, b] or {\"blurred\": roughness}";
    if (j.is_string()) {
        std::string s = j.get<std::string>();
        if (s == "probe") b.kind = BackgroundKind::probe;
        else if (s == "transparent") b.kind = BackgroundKind::transparent;
        else if (editDistance(s, "blurred") <= 2)
            r.fail(path, inQuotes(s) + " is not a background; a blurred probe is written {\"blurred\": roughness}");
        else
            r.fail(path, "unknown background " + inQuotes(s) + didYouMean(s, {"probe", "transparent"}) +
                             " (expected " + expected + ")");
    } else if (j.is_array()) {
        b.kind = BackgroundKind::color;
        b.color = r.rgb(j, path, kNonNegative);
    } else if (j.is_object()) {
        r.checkKeys(j, path, toVector(kBlurredKeys));
        b.kind = BackgroundKind::blurred;
        b.roughness = r.number(r.require(j, path, "blurred"), "background.blurred", kUnitOpenLow);
    } else {
        r.fail(path, std::string("expected ") + expected + ", got " + jsonTypeName(j));
    }
    return b;
}

std::vector<std::string_view> allMaterialKeys() {
    std::vector<std::string_view> v;
    auto add = [&](std::string_view k) {
        if (!k.empty() && std::find(v.begin(), v.end(), k) == v.end()) v.push_back(k);
    };
    for (const auto& row : kMaterialTypes)
        for (std::string_view k : row.keys) add(k);
    for (const auto& row : kGlossyKernels) add(row.parameterKey);
    for (const auto& row : kIrradianceModes) add(row.extraKey);
    for (const auto& row : kPbrSpeculars) add(row.extraKey);
    return v;
}

Material readMaterial(const Reader& r, const json& j, const std::string& name, const std::string& path) {
    r.object(j, path);
    Material m;
    m.name = name;
    const std::vector<std::string_view> typeNames = rowNames(kMaterialTypes);
    m.type = r.choice<MaterialType>(r.require(j, path, "type", " (one of " + join(typeNames) + ")"),
                                    keyPath(path, "type"), "material type", typeNames,
                                    [](const std::string& s) { return parseMaterialType(s); });
    const MaterialTypeRow& row = kMaterialTypes[static_cast<std::size_t>(m.type)];
    std::vector<std::string_view> keys = toVector(row.keys);
    std::string variant = "a " + inQuotes(row.name) + " material";
    auto at = [&](std::string_view key) { return keyPath(path, key); };

    // The sub-choice that adds a key (glossy kernel, diffuse irradiance mode).
    switch (m.type) {
        case MaterialType::glossy:
            if (const json* v = r.find(j, "kernel")) {
                m.kernel = r.choice<GlossyKernel>(*v, at("kernel"), "kernel", rowNames(kGlossyKernels),
                                                  [](const std::string& s) { return parseGlossyKernel(s); });
            }
            keys.push_back(kGlossyKernels[static_cast<std::size_t>(m.kernel)].parameterKey);
            variant += " with kernel " + inQuotes(glossyKernelName(m.kernel));
            break;
        case MaterialType::diffuse:
            if (const json* v = r.find(j, "irradiance")) {
                m.irradiance = r.choice<IrradianceMode>(*v, at("irradiance"), "irradiance mode",
                                                        rowNames(kIrradianceModes),
                                                        [](const std::string& s) { return parseIrradianceMode(s); });
            }
            if (std::string_view extra = kIrradianceModes[static_cast<std::size_t>(m.irradiance)].extraKey;
                !extra.empty())
                keys.push_back(extra);
            variant += " with irradiance " + inQuotes(irradianceModeName(m.irradiance));
            break;
        case MaterialType::pbr:
            if (const json* v = r.find(j, "specular")) {
                m.specular = r.choice<PbrSpecular>(*v, at("specular"), "specular mode", rowNames(kPbrSpeculars),
                                                   [](const std::string& s) { return parsePbrSpecular(s); });
            }
            if (std::string_view extra = kPbrSpeculars[static_cast<std::size_t>(m.specular)].extraKey; !extra.empty())
                keys.push_back(extra);
            variant += " with specular " + inQuotes(pbrSpecularName(m.specular));
            break;
        case MaterialType::mirror:
        case MaterialType::spheremap:
        case MaterialType::chrome:
        case MaterialType::flat: break;
    }
    r.checkVariantKeys(j, path, keys, allMaterialKeys(), variant);

    switch (m.type) {
        case MaterialType::mirror:
        case MaterialType::spheremap:
        case MaterialType::chrome:
            if (const json* v = r.find(j, "tint")) m.tint = r.rgb(*v, at("tint"), kNonNegative);
            break;
        case MaterialType::glossy:
            if (const json* v = r.find(j, "tint")) m.tint = r.rgb(*v, at("tint"), kNonNegative);
            switch (m.kernel) {
                case GlossyKernel::phong:
                    if (const json* v = r.find(j, "exponent")) m.exponent = r.number(*v, at("exponent"), kPositive);
                    break;
                case GlossyKernel::gauss:
                    if (const json* v = r.find(j, "sharpness")) m.sharpness = r.number(*v, at("sharpness"), kPositive);
                    break;
                case GlossyKernel::ggx:
                    m.roughness = 0.3;
                    if (const json* v = r.find(j, "roughness")) m.roughness = r.number(*v, at("roughness"), kUnitOpenLow);
                    break;
            }
            break;
        case MaterialType::diffuse:
            if (const json* v = r.find(j, "albedo")) m.albedo = r.rgb(*v, at("albedo"), kUnit);
            if (const json* v = r.find(j, "sh_order")) m.shOrder = r.integer(*v, at("sh_order"), 0, 16);
            break;
        case MaterialType::pbr:
            if (const json* v = r.find(j, "base_color")) m.baseColor = r.rgb(*v, at("base_color"), kUnit);
            if (const json* v = r.find(j, "metallic")) m.metallic = r.number(*v, at("metallic"), kUnit);
            m.roughness = 0.5;
            if (const json* v = r.find(j, "roughness")) m.roughness = r.number(*v, at("roughness"), kUnit);
            if (const json* v = r.find(j, "multiscatter")) m.multiscatter = r.boolean(*v, at("multiscatter"));
            if (const json* v = r.find(j, "fis_samples"))
                m.fisSamples = r.integer(*v, at("fis_samples"), 1, kMaxFisSamples);
            break;
        case MaterialType::flat:
            if (const json* v = r.find(j, "color")) m.color = r.rgb(*v, at("color"), kNonNegative);
            break;
    }
    if (const json* v = r.find(j, "opacity")) m.opacity = r.number(*v, at("opacity"), kUnit);
    return m;
}

std::map<std::string, Material> readMaterials(const Reader& r, const json& j) {
    r.object(j, "materials");
    std::map<std::string, Material> out;
    for (const auto& [name, value] : j.items()) {
        const std::string path = keyPath("materials", name);
        if (name.empty()) r.fail(path, "empty material name");
        out.emplace(name, readMaterial(r, value, name, path));
    }
    return out;
}

std::vector<std::string_view> allObjectKeys() {
    std::vector<std::string_view> v(std::begin(kObjectKeys), std::end(kObjectKeys));
    for (const auto& row : kShapes)
        for (std::string_view k : row.keys)
            if (std::find(v.begin(), v.end(), k) == v.end()) v.push_back(k);
    return v;
}

bool hasMeshExtension(const std::string& path) {
    std::string ext = fs::path(path).extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
    return ext == ".gltf" || ext == ".glb" || ext == ".obj";
}

Object readObject(const Reader& r, const json& j, const std::string& path,
                  const std::map<std::string, Material>& materials) {
    r.object(j, path);
    Object o;
    const std::vector<std::string_view> shapeNames = rowNames(kShapes);
    o.shape = r.choice<ShapeKind>(r.require(j, path, "shape", " (one of " + join(shapeNames) + ")"),
                                  keyPath(path, "shape"), "shape", shapeNames,
                                  [](const std::string& s) { return parseShapeKind(s); });
    const ShapeRow& row = kShapes[static_cast<std::size_t>(o.shape)];
    std::vector<std::string_view> keys(std::begin(kObjectKeys), std::end(kObjectKeys));
    keys.insert(keys.end(), row.keys.begin(), row.keys.end());
    r.checkVariantKeys(j, path, keys, allObjectKeys(), "a " + inQuotes(row.name) + " object");
    auto at = [&](std::string_view key) { return keyPath(path, key); };

    switch (o.shape) {
        case ShapeKind::sphere:
            if (const json* v = r.find(j, "radius")) o.radius = r.number(*v, at("radius"), kPositive);
            break;
        case ShapeKind::teapot:
            if (const json* v = r.find(j, "subdivisions")) o.subdivisions = r.integer(*v, at("subdivisions"), 1, 128);
            break;
        case ShapeKind::torus:
            if (const json* v = r.find(j, "major")) o.major = r.number(*v, at("major"), kPositive);
            if (const json* v = r.find(j, "minor")) o.minor = r.number(*v, at("minor"), kPositive);
            if (!(o.minor < o.major))
                r.fail(at("minor"), numberText(o.minor) + " must be less than major (" + numberText(o.major) + ")");
            break;
        case ShapeKind::plane:
            o.size = 10.0;
            if (const json* v = r.find(j, "size")) o.size = r.number(*v, at("size"), kPositive);
            break;
        case ShapeKind::cube:
            o.size = 1.0;
            if (const json* v = r.find(j, "size")) o.size = r.number(*v, at("size"), kPositive);
            break;
        case ShapeKind::mesh: {
            o.meshPath = r.file(r.require(j, path, "path"), at("path"));
            if (!hasMeshExtension(o.meshPath))
                r.fail(at("path"), inQuotes(j["path"].get<std::string>()) + " is not a .gltf, .glb or .obj file");
            break;
        }
    }
    if (const json* v = r.find(j, "position")) o.position = r.vec3(*v, at("position"));
    if (const json* v = r.find(j, "rotate")) o.rotateDeg = r.vec3(*v, at("rotate"));
    if (const json* v = r.find(j, "scale")) {
        if (v->is_number()) {
            double s = r.number(*v, at("scale"), kPositive);
            o.scale = dvec3(s);
        } else if (v->is_array()) {
            o.scale = r.vec3(*v, at("scale"), kPositive);
        } else {
            r.fail(at("scale"), std::string("expected a number or an array of 3 numbers, got ") + jsonTypeName(*v));
        }
    }
    if (const json* v = r.find(j, "cast_shadow")) o.castShadow = r.boolean(*v, at("cast_shadow"));
    const json* mat = r.find(j, "material");
    if (!mat && o.shape != ShapeKind::mesh)
        r.fail(at("material"), "required key missing (only a mesh may use its file's own materials)");
    if (mat) {
        o.material = r.string(*mat, at("material"));
        if (!materials.count(o.material)) {
            std::vector<std::string_view> names;
            for (const auto& [name, m] : materials) names.push_back(name);
            std::string hint = didYouMean(o.material, names);
            r.fail(at("material"), "unknown material " + inQuotes(o.material) +
                                       (!hint.empty()    ? hint
                                        : names.empty() ? " (the scene has no materials)"
                                                        : " (materials: " + join(names) + ")"));
        }
    }
    if (const json* v = r.find(j, "lightmap")) {
        o.lightmapPath = r.file(*v, at("lightmap"));
        const Material* m = o.material.empty() ? nullptr : &materials.at(o.material);
        if (!m || m->type != MaterialType::diffuse)
            r.fail(at("lightmap"), "only an object with a 'diffuse' material reads a light map (this one's is " +
                                       (m ? inQuotes(materialTypeName(m->type)) : std::string("the mesh's own")) + ")");
    }
    return o;
}

template <class E, std::size_t N>
std::vector<std::string_view> tableNames(const std::array<EnumName<E>, N>& table) {
    std::vector<std::string_view> v;
    for (const auto& row : table)
        if (row.listed) v.push_back(row.name);
    return v;
}

template <class E, std::size_t N>
E enumChoice(const Reader& r, const json& j, const std::string& path, const char* what,
             const std::array<EnumName<E>, N>& table) {
    return r.choice<E>(j, path, what, tableNames(table), [&](const std::string& s) { return parseEnum(table, s); });
}

std::vector<std::string_view> allLightKeys() {
    std::vector<std::string_view> v(std::begin(kLightCommonKeys), std::end(kLightCommonKeys));
    for (Keys keys : kLightTypeKeys)
        for (std::string_view k : keys)
            if (std::find(v.begin(), v.end(), k) == v.end()) v.push_back(k);
    return v;
}

Light readLight(const Reader& r, const json& j, const std::string& path) {
    r.object(j, path);
    Light l;
    auto at = [&](std::string_view key) { return keyPath(path, key); };
    l.type = enumChoice(r, r.require(j, path, "type", " (one of " + enumNameList(kLightTypes) + ")"), at("type"),
                        "light type", kLightTypes);
    std::vector<std::string_view> keys(std::begin(kLightCommonKeys), std::end(kLightCommonKeys));
    const Keys own = kLightTypeKeys[static_cast<std::size_t>(l.type)];
    keys.insert(keys.end(), own.begin(), own.end());
    if (const json* v = r.find(j, "shadow")) l.shadow = enumChoice(r, *v, at("shadow"), "shadow technique", kShadowTechniques);
    // map_size and pcf belong to shadow maps only
    if (l.shadow != ShadowTechnique::map)
        for (const char* k : {"map_size", "pcf"})
            if (r.find(j, k))
                r.fail(at(k), std::string("only with \"shadow\": \"map\" (this light's shadow is ") +
                                  inQuotes(shadowTechniqueName(l.shadow)) + ")");
    r.checkVariantKeys(j, path, keys, allLightKeys(), "a " + inQuotes(lightTypeName(l.type)) + " light");
    if (const json* v = r.find(j, "sun")) {
        const std::string mode = r.string(*v, at("sun"));
        if (mode != "auto") r.fail(at("sun"), inQuotes(mode) + " is not a sun mode (the only one is 'auto')");
        l.sunAuto = true;
        for (const char* k : {"direction", "color", "intensity"})
            if (r.find(j, k)) r.fail(at(k), "not with \"sun\": \"auto\" (the probe's sun gives it)");
    }
    if (const json* v = r.find(j, "color")) l.color = r.rgb(*v, at("color"), kNonNegative);
    if (const json* v = r.find(j, "intensity")) l.intensity = r.number(*v, at("intensity"), kNonNegative);
    if (const json* v = r.find(j, "position")) l.position = r.vec3(*v, at("position"));
    if (l.type != LightType::point) {
        if (const json* v = r.find(j, "direction")) l.direction = r.vec3(*v, at("direction"));
        const double len = glm::length(l.direction);
        if (!(len > 0.0) || !std::isfinite(len)) r.fail(at("direction"), "not a direction (zero or too long)");
        l.direction /= len;
    }
    if (l.type == LightType::spot) {
        if (const json* v = r.find(j, "inner_angle")) l.innerDeg = r.number(*v, at("inner_angle"), Range{0.0, 90.0});
        if (const json* v = r.find(j, "outer_angle"))
            l.outerDeg = r.number(*v, at("outer_angle"), Range{0.0, 90.0, true, false});
        if (!(l.innerDeg < l.outerDeg))
            r.fail(at("inner_angle"), numberText(l.innerDeg) + " must be less than outer_angle (" +
                                          numberText(l.outerDeg) + ")");
        if (l.shadow == ShadowTechnique::map && l.outerDeg > 80.0)
            r.fail(at("outer_angle"), numberText(l.outerDeg) +
                                          " is too wide for a spot's shadow map (at most 80 degrees; a point "
                                          "light's cube map covers every direction)");
    }
    if (const json* v = r.find(j, "map_size")) l.mapSize = r.integer(*v, at("map_size"), 16, 8192);
    if (const json* v = r.find(j, "pcf")) {
        l.pcf = r.integer(*v, at("pcf"), 1, 9);
        if (l.pcf % 2 == 0) r.fail(at("pcf"), std::to_string(l.pcf) + " is even (the filter is centred: 1, 3, 5, 7 or 9)");
    }
    return l;
}

Scene readScene(const Reader& r, const json& root, const std::string& path) {
    if (!root.is_object()) r.fail("", std::string("a scene is a JSON object, got ") + jsonTypeName(root));
    r.checkKeys(root, "", toVector(kTopKeys));
    Scene s;
    s.path = path;
    if (const json* v = r.find(root, "version")) {
        s.version = r.integer(*v, "version", std::numeric_limits<int>::min(), std::numeric_limits<int>::max());
        if (s.version != 1) r.fail("version", std::to_string(s.version) + " is not supported (this reader knows version 1)");
    }
    s.probe = readProbe(r, r.require(root, "", "probe"));
    if (const json* v = r.find(root, "camera")) s.camera = readCamera(r, *v);
    if (const json* v = r.find(root, "image")) s.image = readImage(r, *v);
    if (const json* v = r.find(root, "background")) s.background = readBackground(r, *v);
    if (const json* v = r.find(root, "materials")) s.materials = readMaterials(r, *v);
    const json& objects = r.require(root, "", "objects");
    r.expectType(objects, "objects", objects.is_array(), "an array of objects");
    if (objects.empty()) r.fail("objects", "empty (a scene needs at least one object)");
    for (std::size_t k = 0; k < objects.size(); ++k)
        s.objects.push_back(readObject(r, objects[k], indexPath("objects", k), s.materials));
    if (const json* v = r.find(root, "lights")) {
        r.expectType(*v, "lights", v->is_array(), "an array of lights");
        if (v->size() > static_cast<std::size_t>(kMaxLights))
            r.fail("lights", std::to_string(v->size()) + " lights (at most " + std::to_string(kMaxLights) + ")");
        for (std::size_t k = 0; k < v->size(); ++k) {
            s.lights.push_back(readLight(r, (*v)[k], indexPath("lights", k)));
            if (s.lights.back().sunAuto &&
                std::count_if(s.lights.begin(), s.lights.end(), [](const Light& l) { return l.sunAuto; }) > 1)
                r.fail(indexPath("lights", k) + ".sun", "a second \"sun\": \"auto\" light (the probe gives one)");
        }
    }
    if (const json* v = r.find(root, "transparency"))
        s.transparency = enumChoice(r, *v, "transparency", "transparency mode", kTransparencyModes);
    return s;
}

// ---------------------------------------------------------------- JSON text

// Builds the document like nlohmann's own DOM parser, and also refuses a
// key an object already has (the parser would keep the last value
// silently), naming its JSON path.
class DomBuilder : public nlohmann::json_sax<json> {
public:
    json root;
    std::string duplicatePath;  // set when a duplicate key stopped the parse
    std::string syntaxError;    // set by parse_error
    std::optional<std::string> overflowPath;  // set when a number overflowing a double stopped the parse
    std::string overflowText;

    bool null() override { return put(nullptr); }
    bool boolean(bool v) override { return put(v); }
    bool number_integer(number_integer_t v) override { return put(v); }
    bool number_unsigned(number_unsigned_t v) override { return put(v); }
    bool number_float(number_float_t v, const string_t&) override { return put(v); }
    bool string(string_t& v) override { return put(std::move(v)); }
    bool binary(binary_t& v) override { return put(json::binary(std::move(v))); }
    bool start_object(std::size_t) override { return open(json::object()); }
    bool start_array(std::size_t) override { return open(json::array()); }
    bool end_object() override { return close(); }
    bool end_array() override { return close(); }
    bool key(string_t& k) override {
        Frame& f = stack_.back();
        if (f.node->contains(k)) {
            duplicatePath = keyPath(f.path, k);
            return false;
        }
        key_ = std::move(k);
        return true;
    }
    bool parse_error(std::size_t position, const std::string& lastToken,
                     const nlohmann::detail::exception& e) override {
        // The parser refuses numbers that overflow a double (out_of_range.406,
        // "1e999"): name the JSON path the number stands at.
        if (e.id == 406) {
            overflowPath = stack_.empty()                 ? std::string()
                           : stack_.back().node->is_array() ? indexPath(stack_.back().path, stack_.back().node->size())
                                                            : keyPath(stack_.back().path, key_);
            overflowText = lastToken;
        }
        syntaxError = e.what();
        position_ = position;
        return false;
    }
    std::size_t position() const { return position_; }

private:
    struct Frame {
        json* node;
        std::string path;
    };
    // Adds a value where the parser is; returns it and the path it has.
    json* insert(json v, std::string& path) {
        if (stack_.empty()) {
            root = std::move(v);
            path.clear();
            return &root;
        }
        Frame& f = stack_.back();
        if (f.node->is_array()) {
            path = indexPath(f.path, f.node->size());
            f.node->push_back(std::move(v));
            return &f.node->back();
        }
        path = keyPath(f.path, key_);
        return &((*f.node)[key_] = std::move(v));
    }
    bool put(json v) {
        std::string path;
        insert(std::move(v), path);
        return true;
    }
    bool open(json v) {
        std::string path;
        json* node = insert(std::move(v), path);
        stack_.push_back({node, std::move(path)});
        return true;
    }
    bool close() {
        stack_.pop_back();
        return true;
    }
    std::vector<Frame> stack_;
    std::string key_;
    std::size_t position_ = 0;
};

// "JSON syntax error at line L, column C: what" from nlohmann's message
// ("[json.exception.parse_error.101] parse error at line 3, column 5: ...").
std::string syntaxMessage(const std::string& what, std::string_view text, std::size_t position) {
    std::string detail = what;
    std::size_t at = what.find(" at line ");
    std::size_t colon = at == std::string::npos ? std::string::npos : what.find(": ", at);
    std::string where;
    if (colon != std::string::npos) {
        where = what.substr(at + 4, colon - at - 4);  // "line 3, column 5"
        detail = what.substr(colon + 2);
    } else {
        std::size_t line = 1, column = 0;
        for (std::size_t k = 0; k < position && k < text.size(); ++k) {
            if (text[k] == '\n') ++line, column = 0;
            else ++column;
        }
        where = "line " + std::to_string(line) + ", column " + std::to_string(column);
        if (std::size_t b = what.find("] "); b != std::string::npos) detail = what.substr(b + 2);
    }
    return "JSON syntax error at " + where + ": " + escaped(detail);
}

}  // namespace

// ---------------------------------------------------------------- names

const char* materialTypeName(MaterialType t) { return kMaterialTypes[static_cast<std::size_t>(t)].name.data(); }
std::optional<MaterialType> parseMaterialType(std::string_view name) {
    for (const auto& row : kMaterialTypes)
        if (row.name == name) return row.type;
    return std::nullopt;
}
const char* glossyKernelName(GlossyKernel k) { return kGlossyKernels[static_cast<std::size_t>(k)].name.data(); }
std::optional<GlossyKernel> parseGlossyKernel(std::string_view name) {
    for (const auto& row : kGlossyKernels)
        if (row.name == name) return row.kernel;
    return std::nullopt;
}
const char* irradianceModeName(IrradianceMode m) { return kIrradianceModes[static_cast<std::size_t>(m)].name.data(); }
std::optional<IrradianceMode> parseIrradianceMode(std::string_view name) {
    for (const auto& row : kIrradianceModes)
        if (row.name == name) return row.mode;
    return std::nullopt;
}
const char* pbrSpecularName(PbrSpecular m) { return kPbrSpeculars[static_cast<std::size_t>(m)].name.data(); }
std::optional<PbrSpecular> parsePbrSpecular(std::string_view name) {
    for (const auto& row : kPbrSpeculars)
        if (row.name == name) return row.mode;
    return std::nullopt;
}
const char* lightTypeName(LightType t) { return enumName(kLightTypes, t); }
std::optional<LightType> parseLightType(std::string_view name) { return parseEnum(kLightTypes, name); }
const char* shadowTechniqueName(ShadowTechnique t) { return enumName(kShadowTechniques, t); }
std::optional<ShadowTechnique> parseShadowTechnique(std::string_view name) {
    return parseEnum(kShadowTechniques, name);
}
const char* transparencyModeName(TransparencyMode m) { return enumName(kTransparencyModes, m); }
std::optional<TransparencyMode> parseTransparencyMode(std::string_view name) {
    return parseEnum(kTransparencyModes, name);
}

const char* shapeKindName(ShapeKind k) { return kShapes[static_cast<std::size_t>(k)].name.data(); }
std::optional<ShapeKind> parseShapeKind(std::string_view name) {
    for (const auto& row : kShapes)
        if (row.name == name) return row.shape;
    return std::nullopt;
}

// ---------------------------------------------------------------- entry points

Result<Scene> parseScene(std::string_view jsonText, const std::string& path) {
    DomBuilder dom;
    bool parsed = false;
    try {
        parsed = json::sax_parse(jsonText.begin(), jsonText.end(), &dom, json::input_format_t::json, true, false);
    } catch (const std::exception& e) {
        return makeError(path + ": JSON syntax error: " + escaped(e.what()));
    }
    if (!dom.duplicatePath.empty())
        return makeError(path + ": " + dom.duplicatePath + ": duplicate key (an object may name a key once)");
    if (dom.overflowPath)
        return makeError(path + ": " + (dom.overflowPath->empty() ? "" : *dom.overflowPath + ": ") +
                         "number out of range (overflows a double: " + escaped(dom.overflowText) + ")");
    if (!parsed || !dom.syntaxError.empty())
        return makeError(path + ": " + syntaxMessage(dom.syntaxError, jsonText, dom.position()));
    try {
        return readScene(Reader(path), dom.root, path);
    } catch (const SceneError& e) {
        return makeError(e.message);
    }
}

Result<Scene> loadScene(const std::string& path) {
    std::error_code ec;
    if (fs::is_directory(path, ec)) return makeError(path + ": cannot read (a directory)");
    std::FILE* f = std::fopen(path.c_str(), "rb");
    if (!f) return makeError(path + ": cannot read (" + std::strerror(errno) + ")");
    std::string text;
    char buf[65536];
    std::size_t n;
    while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) text.append(buf, n);
    bool failed = std::ferror(f) != 0;
    int err = errno;
    std::fclose(f);
    if (failed) return makeError(path + ": cannot read (" + std::strerror(err) + ")");
    return parseScene(text, path);
}

glm::dmat4 objectWorldFromObject(const Object& o) {
    const glm::dmat3 R = rotationYawPitchRollDeg(o.rotateDeg.x, o.rotateDeg.y, o.rotateDeg.z);
    glm::dmat4 M(1.0);
    for (int c = 0; c < 3; ++c)
        for (int r = 0; r < 3; ++r) M[c][r] = R[c][r] * o.scale[c];
    M[3] = glm::dvec4(o.position, 1.0);
    return M;
}

}  // namespace ibl::scene
