// A real GL upload of the files the library writes for GL: a KTX 2 cube
// chain parsed here from the KTX 2.0 specification (not by the library's
// reader or writer: header fields, the level index, faces in order inside a
// level), every face of every level handed to glTexImage2D(
// GL_TEXTURE_CUBE_MAP_POSITIVE_X + slot, level, ...) exactly as the bytes
// come, then sampled by GL itself (textureLod in a compute shader, seamless
// cube maps on, nearest filtering) at a few thousand directions per level.
// The oracle is the EXR chain of the same levels: GL's texel at the GL
// direction of our w must be the EXR level's texel at w, where w is a point
// of that texel computed from CONVENTIONS.md's face table, and the GL
// direction of our (x, y, z) is (x, y, -z) (docs/cli.md, GPU containers).
// Texel formats: rgba32f and rgba16f bit for bit (GL decodes the bytes),
// r11g11b10f and rgb9e5 within their precision. Also the --to-convention
// gl-cube layout: its slots uploaded as they are and sampled at (-x, y, z)
// (docs/conventions.md, "In GL").
#define GL_GLEXT_PROTOTYPES 1
#include <GL/osmesa.h>
#include <GL/gl.h>
#include <GL/glext.h>

#include <gtest/gtest.h>

#include <cmath>
#include <algorithm>
#include <cstring>
#include <fstream>
#include <iterator>
#include <random>

#include "ibl/convert.h"
#include "ibl/io.h"
#include "ibl/layout.h"
#include "ibl/orient.h"
#include "test_gl_context.h"
#include "test_bytes.h"
#include "test_scratch.h"

namespace ibl {
namespace {

using test::fileBytes;
using test::u32;
using test::u64;

// CONVENTIONS.md, "cube": face f's axis, right and down.
const int kAxes[6][3][3] = {
    {{1, 0, 0}, {0, 0, 1}, {0, -1, 0}},   // +X
    {{-1, 0, 0}, {0, 0, -1}, {0, -1, 0}}, // -X
    {{0, 1, 0}, {1, 0, 0}, {0, 0, -1}},   // +Y
    {{0, -1, 0}, {1, 0, 0}, {0, 0, 1}},   // -Y
    {{0, 0, 1}, {-1, 0, 0}, {0, -1, 0}},  // +Z
    {{0, 0, -1}, {1, 0, 0}, {0, -1, 0}},  // -Z
};
glm::dvec3 ourDirection(int face, double a, double b) {
    glm::dvec3 w;
    for (int c = 0; c < 3; ++c) w[c] = kAxes[face][0][c] + a * kAxes[face][1][c] + b * kAxes[face][2][c];
    return glm::normalize(w);
}


// GL's upload parameters of each VkFormat written (OpenGL 4.5 core, table 8.2
// / 8.13; VkFormat values from the Vulkan specification).
struct GlFormat {
    std::uint32_t vkFormat;
    GLenum internal, format, type;
    int bytes;
};
const GlFormat kGlFormats[] = {
    {109, GL_RGBA32F, GL_RGBA, GL_FLOAT, 16},
    {97, GL_RGBA16F, GL_RGBA, GL_HALF_FLOAT, 8},
    {122, GL_R11F_G11F_B10F, GL_RGB, GL_UNSIGNED_INT_10F_11F_11F_REV, 4},
    {123, GL_RGB9_E5, GL_RGB, GL_UNSIGNED_INT_5_9_9_9_REV, 4},
};

// The KTX 2 file's cube, uploaded slot by slot, level by level: the texture
// name and the level count. A malformed file is a test failure.
GLuint uploadKtx2(const std::string& path, int& levels) {
    const std::vector<std::uint8_t> b = fileBytes(path);
    EXPECT_GE(b.size(), 80u);
    if (b.size() < 80) return 0;
    // KTX 2.0 section 3: identifier, then vkFormat, typeSize, pixelWidth,
    // pixelHeight, pixelDepth, layerCount, faceCount, levelCount,
    // supercompressionScheme; the index; the level index at byte 80.
    const std::uint32_t vkFormat = u32(b, 12), width = u32(b, 20), faces = u32(b, 36);
    levels = int(u32(b, 40));
    EXPECT_EQ(faces, 6u);
    EXPECT_EQ(u32(b, 44), 0u);  // no supercompression
    const GlFormat* f = nullptr;
    for (const GlFormat& g : kGlFormats)
        if (g.vkFormat == vkFormat) f = &g;
    EXPECT_NE(f, nullptr) << "vkFormat " << vkFormat;
    if (!f || faces != 6) return 0;
    (void)test::glContext();  // made current on first use
    GLuint tex = 0;
    glGenTextures(1, &tex);
    glBindTexture(GL_TEXTURE_CUBE_MAP, tex);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 4);
    for (int k = 0; k < levels; ++k) {
        const std::uint64_t offset = u64(b, 80 + 24 * k), length = u64(b, 80 + 24 * k + 8);
        const int n = std::max(1, int(width) >> k);
        const std::uint64_t face = std::uint64_t(n) * n * f->bytes;
        EXPECT_EQ(length, 6 * face) << "level " << k;
        EXPECT_LE(offset + length, b.size()) << "level " << k;
        if (length != 6 * face || offset + length > b.size()) return tex;
        // Level data of a non-array cube map: the six faces in order.
        for (int slot = 0; slot < 6; ++slot)
            glTexImage2D(GL_TEXTURE_CUBE_MAP_POSITIVE_X + slot, k, GLint(f->internal), n, n, 0, f->format, f->type,
                         b.data() + offset + slot * face);
    }
    return tex;
}

// The vstrip levels' faces (RGB or RGBA floats) uploaded to GL slots as they
// are (slot k = the image's face k, rows top down).
GLuint uploadVstripSlots(const std::vector<Image>& levels) {
    (void)test::glContext();  // made current on first use
    GLuint tex = 0;
    glGenTextures(1, &tex);
    glBindTexture(GL_TEXTURE_CUBE_MAP, tex);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 4);
    for (std::size_t k = 0; k < levels.size(); ++k) {
        const Image& img = levels[k];
        const int n = img.width;
        for (int slot = 0; slot < 6; ++slot)
            glTexImage2D(GL_TEXTURE_CUBE_MAP_POSITIVE_X + slot, int(k), GL_RGBA32F, n, n, 0,
                         img.channels == 4 ? GL_RGBA : GL_RGB, GL_FLOAT, img.row(slot * n));
    }
    return tex;
}

// textureLod(cube, dir.xyz, dir.w) for every dir, nearest filtering, seamless.
std::vector<glm::vec4> sampleLod(GLuint tex, int levels, const std::vector<glm::vec4>& dirs) {
    static const char* kSource = R"(#version 450 core
layout(local_size_x = 64) in;
layout(std430, binding = 0) readonly buffer Dirs { vec4 dirs[]; };
layout(std430, binding = 1) writeonly buffer Values { vec4 values[]; };
uniform samplerCube uCube;
uniform int uCount;
void main() {
    uint k = gl_GlobalInvocationID.x;
    if (k >= uint(uCount)) return;
    values[k] = textureLod(uCube, dirs[k].xyz, dirs[k].w);
})";
    (void)test::glContext();
    glEnable(GL_TEXTURE_CUBE_MAP_SEAMLESS);
    glBindTexture(GL_TEXTURE_CUBE_MAP, tex);
    glTexParameteri(GL_TEXTURE_CUBE_MAP, GL_TEXTURE_BASE_LEVEL, 0);
    glTexParameteri(GL_TEXTURE_CUBE_MAP, GL_TEXTURE_MAX_LEVEL, levels - 1);
    glTexParameteri(GL_TEXTURE_CUBE_MAP, GL_TEXTURE_MIN_FILTER, GL_NEAREST_MIPMAP_NEAREST);
    glTexParameteri(GL_TEXTURE_CUBE_MAP, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    const GLuint shader = glCreateShader(GL_COMPUTE_SHADER);
    glShaderSource(shader, 1, &kSource, nullptr);
    glCompileShader(shader);
    GLint ok = 0;
    glGetShaderiv(shader, GL_COMPILE_STATUS, &ok);
    EXPECT_TRUE(ok);
    const GLuint prog = glCreateProgram();
    glAttachShader(prog, shader);
    glLinkProgram(prog);
    glGetProgramiv(prog, GL_LINK_STATUS, &ok);
    EXPECT_TRUE(ok);
    GLuint bufs[2];
    glGenBuffers(2, bufs);
    const GLsizeiptr bytes = GLsizeiptr(dirs.size() * sizeof(glm::vec4));
    glBindBuffer(GL_SHADER_STORAGE_BUFFER, bufs[0]);
    glBufferData(GL_SHADER_STORAGE_BUFFER, bytes, dirs.data(), GL_STATIC_DRAW);
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 0, bufs[0]);
    glBindBuffer(GL_SHADER_STORAGE_BUFFER, bufs[1]);
    glBufferData(GL_SHADER_STORAGE_BUFFER, bytes, nullptr, GL_STATIC_READ);
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 1, bufs[1]);
    glUseProgram(prog);
    glActiveTexture(GL_TEXTURE0);
    glBindTexture(GL_TEXTURE_CUBE_MAP, tex);
    glUniform1i(glGetUniformLocation(prog, "uCube"), 0);
    glUniform1i(glGetUniformLocation(prog, "uCount"), GLint(dirs.size()));
    glDispatchCompute(GLuint((dirs.size() + 63) / 64), 1, 1);
    glMemoryBarrier(GL_BUFFER_UPDATE_BARRIER_BIT);
    std::vector<glm::vec4> out(dirs.size());
    glGetBufferSubData(GL_SHADER_STORAGE_BUFFER, 0, bytes, out.data());
    glDeleteBuffers(2, bufs);
    glDeleteProgram(prog);
    glDeleteShader(shader);
    EXPECT_TRUE(test::glContext().checkErrors("sampleLod").ok());
    return out;
}

// Random points of texels of every level, away from texel edges (within 0.4
// texel of a centre): level k, face, texel (i, j), and our direction there.
struct Probe {
    int level, face, i, j;
    glm::dvec3 w;
};
std::vector<Probe> texelPoints(int n0, int levels, int perLevel, unsigned seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> jitter(-0.4, 0.4);
    std::vector<Probe> out;
    for (int k = 0; k < levels; ++k) {
        const int n = std::max(1, n0 >> k);
        std::uniform_int_distribution<int> face(0, 5), texel(0, n - 1);
        for (int s = 0; s < perLevel; ++s) {
            Probe p{k, face(rng), texel(rng), texel(rng), {}};
            const double a = 2.0 * (p.i + 0.5 + jitter(rng)) / n - 1, b = 2.0 * (p.j + 0.5 + jitter(rng)) / n - 1;
            p.w = ourDirection(p.face, a, b);
            out.push_back(p);
        }
    }
    return out;
}

class GlContainers : public test::ScratchDirTest {
protected:
    GlContainers() : ScratchDirTest("gl_containers") {}
};

// A chain of 4 levels from face size 16, smooth and distinct per texel.
std::vector<Image> testChain() {
    std::vector<Image> chain;
    for (int k = 0; k < 4; ++k) {
        const int n = 16 >> k;
        Image img(n, 6 * n, 4, 1.0f);
        for (int f = 0; f < 6; ++f)
            for (int j = 0; j < n; ++j)
                for (int i = 0; i < n; ++i) {
                    float* p = img.at(i, f * n + j);
                    p[0] = float(f + 1) + 0.01f * k;
                    p[1] = (i + 0.5f) / n + 0.1f;
                    p[2] = (j + 0.5f) / n + 0.2f;
                    p[3] = 0.5f + 0.03f * (i + j);
                }
        chain.push_back(std::move(img));
    }
    return chain;
}

TEST_F(GlContainers, Ktx2CubeChainUploadedAsTheBytesComeSamplesOurTexels) {
    const std::vector<Image> chain = testChain();
    ASSERT_TRUE(writeProbeMips(path("chain.exr"), chain, Layout::vstrip));
    struct Case {
        PixelFormat format;
        // 0: bit for bit against the EXR chain in the same precision; else
        // docs/cli.md's precision: relative per channel (r11g11b10f: 2^-6,
        // the blue channel's), of the largest channel (rgb9e5: 1/511)
        double relTolerance;
        FileFormat exr;
    };
    for (const Case& c : {Case{PixelFormat::rgba32f, 0, FileFormat::exr}, Case{PixelFormat::rgba16f, 0, FileFormat::exrHalf},
                          Case{PixelFormat::r11g11b10f, 1.0 / 64, FileFormat::exr},
                          Case{PixelFormat::rgb9e5, 1.0 / 511, FileFormat::exr}}) {
        const std::string name = std::string(enumName(kPixelFormatNames, c.format));
        SCOPED_TRACE(name);
        WriteOptions o;
        o.pixelFormat = c.format;
        ASSERT_TRUE(writeProbeMips(path(name + ".ktx2"), chain, Layout::vstrip, o));
        WriteOptions e;
        e.format = c.exr;
        ASSERT_TRUE(writeProbeMips(path(name + ".exr"), chain, Layout::vstrip, e));
        int levels = 0;
        const GLuint tex = uploadKtx2(path(name + ".ktx2"), levels);
        ASSERT_NE(tex, 0u);
        ASSERT_EQ(levels, 4);
        const std::vector<Probe> points = texelPoints(16, levels, 3000, 5);
        std::vector<glm::vec4> dirs;
        for (const Probe& p : points) dirs.emplace_back(float(p.w.x), float(p.w.y), float(-p.w.z), float(p.level));
        const std::vector<glm::vec4> got = sampleLod(tex, levels, dirs);
        glDeleteTextures(1, &tex);
        std::vector<Image> exrLevels;
        for (int k = 0; k < levels; ++k) {
            auto r = readImage(path(name + ".exr"), ReadOptions{.part = k});
            ASSERT_TRUE(r) << r.error().message;
            exrLevels.push_back(std::move(r->image));
        }
        int bad = 0;
        for (std::size_t s = 0; s < points.size() && bad < 5; ++s) {
            const Probe& p = points[s];
            const Image& level = exrLevels[p.level];
            // the library's own lookup of w in the EXR level (its vstrip
            // inverse map) must find the texel the table gave
            const int n = level.width;
            const glm::dvec2 uv = LayoutMap(Layout::vstrip, n, 6 * n).toUv(p.w);
            const int li = std::min(n - 1, int(uv.x * n)), lj = std::min(6 * n - 1, int(uv.y * 6 * n));
            ASSERT_EQ(li, p.i);
            ASSERT_EQ(lj, p.face * n + p.j);
            const float* want = level.at(li, lj);
            const double scale = c.format == PixelFormat::rgb9e5 ? std::max({want[0], want[1], want[2]}) : 0.0;
            for (int ch = 0; ch < 3; ++ch) {
                const double tol = c.relTolerance * (scale > 0 ? scale : std::fabs(want[ch]));
                if (std::fabs(got[s][ch] - want[ch]) > tol) {
                    ADD_FAILURE() << "level " << p.level << " face " << p.face << " texel (" << p.i << ", " << p.j
                                  << ") channel " << ch << ": GL " << got[s][ch] << ", EXR " << want[ch];
                    ++bad;
                }
            }
            if (pixelFormatRow(c.format).hasAlpha && got[s][3] != want[3]) {
                ADD_FAILURE() << "alpha at level " << p.level << ": GL " << got[s][3] << ", EXR " << want[3];
                ++bad;
            }
        }
        EXPECT_EQ(bad, 0);
    }
}

TEST_F(GlContainers, GlCubeConventionSlotsSampledAtMirroredX) {
    // docs/conventions.md, "In GL": a renderer that uploads a gl-cube file's
    // slots as they are and samples with (-x, y, z) shows our probe.
    const std::vector<Image> chain = testChain();
    auto gl = findConvention("gl-cube");
    ASSERT_TRUE(gl);
    std::vector<Image> slots;
    for (const Image& level : chain) {
        auto laid = toConvention(level, Layout::vstrip, *gl);
        ASSERT_TRUE(laid) << laid.error().message;
        slots.push_back(std::move(*laid));
    }
    const GLuint tex = uploadVstripSlots(slots);
    const std::vector<Probe> points = texelPoints(16, 4, 3000, 9);
    std::vector<glm::vec4> dirs;
    for (const Probe& p : points) dirs.emplace_back(float(-p.w.x), float(p.w.y), float(p.w.z), float(p.level));
    const std::vector<glm::vec4> got = sampleLod(tex, 4, dirs);
    glDeleteTextures(1, &tex);
    int bad = 0;
    for (std::size_t s = 0; s < points.size() && bad < 5; ++s) {
        const Probe& p = points[s];
        const Image& level = chain[p.level];
        const float* want = level.at(p.i, p.face * level.width + p.j);
        for (int ch = 0; ch < 3; ++ch)  // toConvention's copy keeps RGB bit for bit (and no alpha)
            if (got[s][ch] != want[ch]) {
                ADD_FAILURE() << "level " << p.level << " face " << p.face << " texel (" << p.i << ", " << p.j
                              << ") channel " << ch << ": GL " << got[s][ch] << ", ours " << want[ch];
                ++bad;
            }
    }
    EXPECT_EQ(bad, 0);
}

}  // namespace
}  // namespace ibl
