// Colour-space conversion through OpenColorIO (see color.h).
#include "color.h"

#include <cstdlib>
#include <mutex>

#include <OpenColorIO/OpenColorIO.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

namespace OCIO = OCIO_NAMESPACE;

namespace ibl::detail {

struct ColorTransform::Impl {
    OCIO::ConstCPUProcessorRcPtr cpu;
    bool identity = false;
};

namespace {

constexpr const char* kLinearRec709 = "Linear Rec.709";

// Adds a colour space defined by its transform *to* the reference space
// (Linear Rec.709). A null transform means "is the reference".
void addSpace(OCIO::ConfigRcPtr& config, const char* name, const char* description,
              OCIO::ConstTransformRcPtr toReference, std::initializer_list<const char*> aliases,
              bool isData = false) {
    auto cs = OCIO::ColorSpace::Create(OCIO::REFERENCE_SPACE_SCENE);
    cs->setName(name);
    cs->setDescription(description);
    cs->setIsData(isData);
    for (const char* alias : aliases) cs->addAlias(alias);
    if (toReference) cs->setTransform(toReference, OCIO::COLORSPACE_DIR_TO_REFERENCE);
    config->addColorSpace(cs);
}

// pow((x + offset) / (1 + offset), gamma) with a linear toe: encoded -> linear.
OCIO::ConstTransformRcPtr piecewiseGamma(double gamma, double offset) {
    auto t = OCIO::ExponentWithLinearTransform::Create();
    const double g[4] = {gamma, gamma, gamma, 1.0};
    const double o[4] = {offset, offset, offset, 0.0};
    t->setGamma(g);
    t->setOffset(o);
    return t;
}

OCIO::ConstTransformRcPtr builtin(const char* style, OCIO::TransformDirection dir = OCIO::TRANSFORM_DIR_FORWARD) {
    auto t = OCIO::BuiltinTransform::Create();
    t->setStyle(style);
    t->setDirection(dir);
    return t;
}

// The built-in configuration. Reference space: scene-linear Rec.709
// primaries, D65 (the library's pixel convention). Curves use OpenColorIO's
// exact analytic transforms rather than LUTs: ExponentWithLinearTransform
// with gamma 2.4, offset 0.055 is the IEC 61966-2-1 sRGB power segment, and
// gamma 1/0.45, offset 0.099 the BT.709 camera curve. (OpenColorIO derives
// the linear toe from continuity: slope 12.9232 below 0.03929 instead of the
// standard's 12.92 below 0.04045; the curves differ by at most 7.6e-7
// linear, 0.003 of an 8-bit code. Tests bound this.) ACES primaries use the
// Bradford-adapted built-in matrices.
OCIO::ConstConfigRcPtr makeBuiltinConfig() {
    OCIO::ConfigRcPtr config = OCIO::Config::Create();
    config->setMajorVersion(2);
    config->setMinorVersion(1);
    addSpace(config, kLinearRec709, "scene-linear, Rec.709 primaries, D65", nullptr,
             {"linear", "lin_rec709", "lin_srgb"});
    addSpace(config, "sRGB", "sRGB IEC 61966-2-1 curve, Rec.709 primaries", piecewiseGamma(2.4, 0.055),
             {"srgb_texture", "sRGB - Texture"});
    addSpace(config, "Rec.709", "BT.709 camera curve, Rec.709 primaries", piecewiseGamma(1.0 / 0.45, 0.099),
             {"rec709", "bt709"});
    auto g22 = OCIO::ExponentTransform::Create();
    const double g22v[4] = {2.2, 2.2, 2.2, 1.0};
    g22->setValue(g22v);
    addSpace(config, "Gamma 2.2 Rec.709", "pure 2.2 power curve, Rec.709 primaries", g22, {"gamma22"});
    addSpace(config, "ACEScg", "ACES AP1 primaries, scene-linear",
             builtin("UTILITY - ACES-AP1_to_LINEAR-REC709_BFD"), {"lin_ap1"});
    auto ap0 = OCIO::GroupTransform::Create();
    ap0->appendTransform(builtin("ACEScg_to_ACES2065-1", OCIO::TRANSFORM_DIR_INVERSE)->createEditableCopy());
    ap0->appendTransform(builtin("UTILITY - ACES-AP1_to_LINEAR-REC709_BFD")->createEditableCopy());
    addSpace(config, "ACES2065-1", "ACES AP0 primaries, scene-linear", ap0, {"lin_ap0", "aces"});
    addSpace(config, "raw", "data, never converted", nullptr, {"none"}, true);
    // OpenColorIO requires a display; one sRGB monitor, for PNG previews.
    config->addDisplayView("sRGB", "Standard", "sRGB", nullptr);
    config->addDisplayView("sRGB", "Raw", "raw", nullptr);
    config->setRole(OCIO::ROLE_SCENE_LINEAR, kLinearRec709);
    config->setRole(OCIO::ROLE_DEFAULT, kLinearRec709);
    config->setRole(OCIO::ROLE_REFERENCE, kLinearRec709);
    config->setRole(OCIO::ROLE_DATA, "raw");
    config->validate();  // throws on a mistake above; caught by activeConfig()
    return config;
}

struct ActiveConfig {
    OCIO::ConstConfigRcPtr config;
    std::string error;  // non-empty when the config could not be created
};

// $OCIO when set (the OpenColorIO convention), else the built-in config.
// Created once; OpenColorIO configs are immutable and thread-safe to query.
const ActiveConfig& activeConfig() {
    static const ActiveConfig active = [] {
        ActiveConfig a;
        try {
            const char* env = std::getenv("OCIO");
            a.config = (env && *env) ? OCIO::Config::CreateFromEnv() : makeBuiltinConfig();
        } catch (const std::exception& e) {
            const char* env = std::getenv("OCIO");
            a.error = std::string("OpenColorIO config") + (env && *env ? " ($OCIO=" + std::string(env) + ")" : "") +
                      ": " + e.what();
        }
        return a;
    }();
    return active;
}

}  // namespace

std::string colorspaceNameList() {
    const auto& active = activeConfig();
    if (!active.config) return active.error;
    std::string list;
    const int n = active.config->getNumColorSpaces();
    for (int i = 0; i < n; ++i) {
        if (i) list += ", ";
        list += active.config->getColorSpaceNameByIndex(i);
    }
    return list;
}

std::string sceneLinearColorspace() {
    const auto& active = activeConfig();
    if (!active.config) return kLinearRec709;
    auto cs = active.config->getColorSpace(OCIO::ROLE_SCENE_LINEAR);
    return cs ? cs->getName() : kLinearRec709;
}

Result<ColorTransform> ColorTransform::create(const std::string& from, const std::string& to) {
    const auto& active = activeConfig();
    if (!active.config) return makeError(active.error);
    for (const std::string* name : {&from, &to}) {
        if (!active.config->getColorSpace(name->c_str()))
            return makeError("unknown colour space '" + *name + "' (known: " + colorspaceNameList() + ")");
    }
    try {
        auto processor = active.config->getProcessor(from.c_str(), to.c_str());
        auto impl = std::make_shared<Impl>();
        impl->identity = processor->isNoOp();
        // LOSSLESS: the default optimisation replaces pow/log by fast
        // approximations; an exact curve costs little next to file I/O.
        impl->cpu = processor->getOptimizedCPUProcessor(OCIO::BIT_DEPTH_F32, OCIO::BIT_DEPTH_F32,
                                                        OCIO::OPTIMIZATION_LOSSLESS);
        return ColorTransform(std::move(impl));
    } catch (const std::exception& e) {
        return makeError("colour conversion '" + from + "' -> '" + to + "': " + e.what());
    }
}

bool ColorTransform::isIdentity() const { return impl_->identity; }

void ColorTransform::apply(float* pixels, std::size_t pixelCount, int channels) const {
    if (impl_->identity || pixelCount == 0) return;
    // Blocks of 16k pixels: large enough to amortise the call, small enough
    // to balance two to many cores.
    constexpr std::size_t kBlock = 16384;
    const auto& cpu = *impl_->cpu;
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, (pixelCount + kBlock - 1) / kBlock),
                      [&](const tbb::blocked_range<std::size_t>& r) {
                          for (std::size_t b = r.begin(); b != r.end(); ++b) {
                              const std::size_t first = b * kBlock;
                              const std::size_t n = std::min(kBlock, pixelCount - first);
                              OCIO::PackedImageDesc desc(pixels + first * channels, static_cast<long>(n), 1,
                                                         channels);
                              cpu.apply(desc);
                          }
                      });
}

}  // namespace ibl::detail
