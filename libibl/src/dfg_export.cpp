// The DFG table in the forms engines read (ibl/dfg.h, "engine forms"): an
// RGB image in either row order, and a C/C++ header in GL order.
#include <algorithm>
#include <cstdio>
#include <string>

#include "ibl/dfg.h"

namespace ibl {
namespace {

// The two stored channels of texel (i, j) in `channels` form.
std::array<float, 2> channelsOf(const DfgTable& t, int i, int j, DfgChannels channels) {
    const auto [a, b] = t.at(i, j);
    switch (channels) {
        case DfgChannels::scaleBias: return {a, b};
        case DfgChannels::multiscatter: return {b, a + b};
    }
    return {a, b};
}

const char* channelsText(DfgChannels channels) {
    switch (channels) {
        case DfgChannels::scaleBias:
            return "c = 0: A, c = 1: B; specular albedo F0 * A + B (glTF Sample Viewer: specularColor * brdf.x + "
                   "brdf.y)";
        case DfgChannels::multiscatter:
            return "c = 0: B, c = 1: A + B (Filament's multiscatter DFG); specular albedo F0 * A + B = "
                   "mix(dfg.x, dfg.y, F0), single-scattering albedo E_ss = dfg.y";
    }
    return "";
}

// A float as a C literal that reads back as the same float: 9 significant
// digits, a decimal point or exponent, and the f suffix.
std::string floatLiteral(float v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.9g", static_cast<double>(v));
    std::string s = buf;
    if (s.find_first_of(".e") == std::string::npos) s += ".0";
    return s + "f";
}

}  // namespace

Image dfgImage(const DfgTable& t, DfgChannels channels, DfgRowOrder order) {
    Image img(t.size, t.size, 3, 0.0f);
    for (int y = 0; y < t.size; ++y) {
        const int j = order == DfgRowOrder::gltf ? y : t.size - 1 - y;
        float* row = img.row(y);
        for (int i = 0; i < t.size; ++i) {
            const auto c = channelsOf(t, i, j, channels);
            row[3 * i] = c[0];
            row[3 * i + 1] = c[1];
        }
    }
    return img;
}

std::string dfgHeader(const DfgTable& t, DfgChannels channels, const std::string& generatedBy) {
    const int n = t.size;
    std::string s;
    s += "// Split-sum DFG table of GGX, written by " + generatedBy + "\n";
    s += "//\n";
    s += "// Formula (ibl docs/dfg.md, ibl/dfg.h): perceptual roughness p, alpha = p^2, GGX D,\n";
    s += "// height-correlated Smith G = 1 / (1 + Lambda(v) + Lambda(l)), Schlick Fc = (1 - VoH)^5:\n";
    s += "//   A = integral D G (1 - Fc) / (4 NoV) dl,  B = integral D G Fc / (4 NoV) dl\n";
    s += "// over the hemisphere of l, so the specular albedo is F0 A + B.\n";
    s += "// Channels: " + std::string(channelsText(channels)) + ".\n";
    s += "// Size: " + std::to_string(n) + " x " + std::to_string(n) + " texels, 2 floats each.\n";
    s += "// Layout: kIblDfg[2 * (j * kIblDfgSize + i) + c]; each value is the integral at the texel centre:\n";
    s += "//   x, column i: NoV = (i + 0.5) / kIblDfgSize, left to right;\n";
    s += "//   y, row j: p = (j + 0.5) / kIblDfgSize; row j = 0 (p smallest) comes first (GL order).\n";
    s += "// Upload unflipped (glTexImage2D(GL_TEXTURE_2D, 0, GL_RG32F, kIblDfgSize, kIblDfgSize, 0,\n";
    s += "// GL_RG, GL_FLOAT, kIblDfg)), GL_LINEAR, GL_CLAMP_TO_EDGE, and sample texture(dfg, vec2(NoV, p)).\n";
    s += "#pragma once\n\n";
    s += "static const int kIblDfgSize = " + std::to_string(n) + ";\n";
    s += "static const float kIblDfg[" + std::to_string(n) + " * " + std::to_string(n) + " * 2] = {\n";
    for (int j = 0; j < n; ++j) {
        s += "    // row " + std::to_string(j) + "\n";
        for (int i = 0; i < n; i += 4) {
            s += "   ";
            for (int k = i; k < std::min(n, i + 4); ++k) {
                const auto c = channelsOf(t, k, j, channels);
                s += " " + floatLiteral(c[0]) + ", " + floatLiteral(c[1]) + ",";
            }
            s += "\n";
        }
    }
    s += "};\n";
    return s;
}

}  // namespace ibl
