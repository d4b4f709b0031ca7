// Reading GPU containers (readImage on .ktx, .ktx2, .dds): every level of
// every texel format written comes back as the vstrip it was written from
// (rgba32f bit for bit, rgba16f as OpenEXR's half rounding of it, the others
// within the precision docs/cli.md states), with the container's
// description and key/value data; truncated and corrupted files (fixtures
// made here by cutting and flipping bytes of written files) are one-line
// errors naming the file. And DDS orientation, from Microsoft's DDS and
// Direct3D documentation: faces in D3DCUBEMAP_FACES order (+X, -X, +Y, -Y,
// +Z, -Z), each face with its main image then its mip levels ("DDS File
// Layout for Cubic Environment Maps"), texel (x, y) of a face at texture
// coordinates u = (x + 0.5) / n, v = (y + 0.5) / n with v = 0 the first row
// (Direct3D texture coordinates: origin at the top left), and the face's
// direction at (u, v) by the Direct3D cube-map table (the "Cubic Environment
// Mapping" figures: +X face sc = -z, tc = -y, ...; the table
// docs/conventions.md gives for GL and D3D alike). The D3D world is
// left-handed (x right, y up, z forward); a DDS of ours holds our direction
// (x, y, z) at its direction (x, y, -z), as KTX does for GL.
#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <random>

#include <Imath/half.h>

#include "ibl/io.h"
#include "test_bytes.h"
#include "test_scratch.h"

namespace ibl {
namespace {

using test::fileBytes;
using test::put32;
using test::u32;
using test::writeBytes;


// A vstrip chain of 3 levels from face size 8, positive values below 4.
std::vector<Image> chain3() {
    std::mt19937 rng(21);
    std::uniform_real_distribution<float> u(0.01f, 4.0f), a(0.0f, 1.0f);
    std::vector<Image> out;
    for (int k = 0; k < 3; ++k) {
        const int n = 8 >> k;
        Image img(n, 6 * n, 4, 0.0f);
        for (std::size_t p = 0; p < img.pixelCount(); ++p) {
            for (int c = 0; c < 3; ++c) img.pixels[4 * p + c] = u(rng);
            img.pixels[4 * p + 3] = a(rng);
        }
        out.push_back(std::move(img));
    }
    return out;
}

// The largest error docs/cli.md allows for a value of the texel (rgb).
double allowedError(PixelFormat f, const float* rgb, int c) {
    const double v = rgb[c], m = std::max({rgb[0], rgb[1], rgb[2]});
    switch (f) {
        case PixelFormat::rgba32f:
        case PixelFormat::rgba16f: return 0.0;  // compared exactly
        case PixelFormat::r11g11b10f: return v * (c == 2 ? 0x1p-6 : 0x1p-7);
        case PixelFormat::rgb9e5: return m / 511;
        case PixelFormat::rgbm: {
            const double a = std::ceil(m / 16 * 255) / 255;  // the multiplier's step holds the largest channel
            return 0.5 * a * 16 / 255 + 1e-6;
        }
        case PixelFormat::rgbd: return 0.5 / std::min(255.0, std::floor(255 / m)) + 1e-6;  // the divisor k <= 255
    }
    return 0.0;
}

class GpuRead : public test::ScratchDirTest {
protected:
    GpuRead() : ScratchDirTest("gpu_read") {}
    std::string write(const std::string& name, PixelFormat f, const std::vector<Image>& chain) {
        WriteOptions o;
        o.pixelFormat = f;
        o.metadata["ibl:source"] = "test.exr";
        std::vector<Metadata> perLevel(chain.size());
        for (std::size_t k = 0; k < chain.size(); ++k) perLevel[k]["ibl:roughness"] = std::to_string(k);
        auto r = writeProbeMips(path(name), chain, Layout::vstrip, o, perLevel);
        EXPECT_TRUE(r) << (r ? "" : r.error().message);
        return path(name);
    }
    // readImage fails with one line that starts with the file's name and holds `text`.
    void expectRefused(const std::string& file, const std::string& text) {
        auto r = readImage(file);
        ASSERT_FALSE(r) << file << " was read";
        const std::string& m = r.error().message;
        EXPECT_EQ(m.rfind(file + ": ", 0), 0u) << m;
        EXPECT_EQ(m.find('\n'), std::string::npos) << m;
        EXPECT_NE(m.find(text), std::string::npos) << m;
    }
};

TEST_F(GpuRead, EveryLevelOfEveryFormatComesBack) {
    const std::vector<Image> chain = chain3();
    for (const auto& container : {std::string("ktx2"), std::string("ktx"), std::string("dds")})
        for (const auto& fn : kPixelFormatNames) {
            const PixelFormat f = fn.value;
            if (container == "dds" && !pixelFormatRow(f).dds) continue;
            const std::string file = write(std::string(fn.name) + "." + container, f, chain);
            SCOPED_TRACE(file);
            for (int k = 0; k < 3; ++k) {
                auto r = readImage(file, ReadOptions{.part = k});
                ASSERT_TRUE(r) << r.error().message;
                const Image& got = r->image;
                const Image& want = chain[k];
                ASSERT_EQ(got.width, want.width);
                ASSERT_EQ(got.height, want.height);
                const bool alpha = pixelFormatRow(f).hasAlpha;
                ASSERT_EQ(got.channels, alpha ? 4 : 3);
                EXPECT_TRUE(r->partsAreMipLevels);
                ASSERT_EQ(r->parts.size(), 3u);
                EXPECT_EQ(r->parts[k].width, want.width);
                EXPECT_EQ(r->iblLayout, Layout::vstrip);
                ASSERT_TRUE(r->gpuTexture);
                EXPECT_EQ(r->gpuTexture->faces, 6);
                EXPECT_EQ(r->gpuTexture->levels, 3);
                EXPECT_EQ(r->gpuTexture->width, 8);
                EXPECT_EQ(r->gpuTexture->pixelFormat, f);
                if (container != "dds") {
                    EXPECT_EQ(r->metadata["ibl:roughness"], std::to_string(k));
                    EXPECT_EQ(r->metadata["ibl:source"], "test.exr");
                    EXPECT_EQ(r->metadata["KTXorientation"], container == "ktx2" ? "rd" : "S=r,T=d");
                }
                for (std::size_t p = 0; p < want.pixelCount(); ++p)
                    for (int c = 0; c < got.channels; ++c) {
                        const float g = got.pixels[p * got.channels + c], w = want.pixels[4 * p + c];
                        if (f == PixelFormat::rgba32f) ASSERT_EQ(g, w) << "value " << p << "." << c;
                        else if (f == PixelFormat::rgba16f) ASSERT_EQ(g, float(Imath::half(w))) << "value " << p << "." << c;
                        else ASSERT_LE(std::fabs(g - w), allowedError(f, &want.pixels[4 * p], c)) << "value " << p << "." << c;
                    }
            }
        }
}

TEST_F(GpuRead, TruncatedAndCorruptFilesAreOneLineErrors) {
    const std::vector<Image> chain = chain3();
    const std::string ktx2 = write("a.ktx2", PixelFormat::rgba16f, chain);
    const std::string ktx1 = write("a.ktx", PixelFormat::rgba16f, chain);
    const std::string dds = write("a.dds", PixelFormat::rgba16f, chain);
    auto variant = [&](const std::string& from, const std::string& name, auto edit) {
        std::vector<std::uint8_t> b = fileBytes(from);
        edit(b);
        writeBytes(path(name), b);
        return path(name);
    };
    auto cut = [&](const std::string& from, const std::string& name, std::size_t size) {
        return variant(from, name, [&](std::vector<std::uint8_t>& b) { b.resize(std::min(size, b.size())); });
    };
    auto set = [&](const std::string& from, const std::string& name, std::size_t at, std::uint32_t v) {
        return variant(from, name, [&](std::vector<std::uint8_t>& b) { put32(b, at, v); });
    };
    const std::size_t ktx2Size = fileBytes(ktx2).size(), ktx1Size = fileBytes(ktx1).size(), ddsSize = fileBytes(dds).size();
    // KTX 2
    expectRefused(cut(ktx2, "k2_header.ktx2", 40), "the KTX 2 header is truncated");
    expectRefused(cut(ktx2, "k2_index.ktx2", 90), "truncated");
    expectRefused(cut(ktx2, "k2_data.ktx2", ktx2Size - 1), "runs past the end of the");
    expectRefused(set(ktx2, "k2_faces.ktx2", 36, 5), "5 faces");
    expectRefused(set(ktx2, "k2_levels.ktx2", 40, 99), "99 mip levels");
    expectRefused(set(ktx2, "k2_format.ktx2", 12, 0), "vkFormat 0 is not one of the formats read");
    expectRefused(set(ktx2, "k2_super.ktx2", 44, 1), "supercompressed");
    expectRefused(set(ktx2, "k2_kvd.ktx2", 60, 0x7FFFFFF0u), "key/value data");
    expectRefused(set(ktx2, "k2_width.ktx2", 20, 0x40000000u), "are not square");
    expectRefused(set(ktx2, "k2_offset.ktx2", 80, 0xFFFFFF00u), "level 0");
    // KTX 1
    expectRefused(cut(ktx1, "k1_header.ktx", 30), "the KTX header is truncated");
    expectRefused(cut(ktx1, "k1_data.ktx", ktx1Size - 3), "truncated");
    expectRefused(set(ktx1, "k1_endian.ktx", 12, 0x01020304u), "big-endian");
    expectRefused(set(ktx1, "k1_format.ktx", 28, 0x1908), "glInternalFormat 6408");
    expectRefused(set(ktx1, "k1_kvd.ktx", 60, 0x7FFFFFF0u), "key/value data");
    // DDS
    expectRefused(cut(dds, "d_header.dds", 100), "the DDS header is truncated");
    expectRefused(cut(dds, "d_dx10.dds", 130), "DX10 header is truncated");
    expectRefused(cut(dds, "d_data.dds", ddsSize - 8), "truncated");
    expectRefused(set(dds, "d_size.dds", 4, 100), "dwSize is 100");
    expectRefused(set(dds, "d_array.dds", 140, 2), "arraySize 2");
    expectRefused(set(dds, "d_dxgi.dds", 128, 71), "DXGI format 71");
    expectRefused(set(dds, "d_faces.dds", 112, 0x0600u), "without all six faces");
    // a flipped byte anywhere in the header is refused or read, never a crash
    const std::vector<std::uint8_t> good = fileBytes(ktx2);
    for (std::size_t at = 12; at < 200; ++at) {
        std::vector<std::uint8_t> b = good;
        b[at] ^= 0xFF;
        writeBytes(path("flip.ktx2"), b);
        auto r = readImage(path("flip.ktx2"));
        if (!r) {
            EXPECT_EQ(r.error().message.find('\n'), std::string::npos) << r.error().message;
        }
    }
}

// The Direct3D cube-map table (sc, tc, ma by the major axis of d; face
// (u, v) = ((sc / |ma| + 1) / 2, (tc / |ma| + 1) / 2), v = 0 the top row).
int d3dFace(const dvec3& d, double& u, double& v) {
    const double ax = std::fabs(d.x), ay = std::fabs(d.y), az = std::fabs(d.z);
    int face;
    double sc, tc, ma;
    if (ax >= ay && ax >= az) {
        face = d.x > 0 ? 0 : 1, ma = ax, sc = d.x > 0 ? -d.z : d.z, tc = -d.y;
    } else if (ay >= az) {
        face = d.y > 0 ? 2 : 3, ma = ay, sc = d.x, tc = d.y > 0 ? d.z : -d.z;
    } else {
        face = d.z > 0 ? 4 : 5, ma = az, sc = d.z > 0 ? d.x : -d.x, tc = -d.y;
    }
    u = (sc / ma + 1) / 2;
    v = (tc / ma + 1) / 2;
    return face;
}

// CONVENTIONS.md's cube table, inverted: our face and (a, b) of direction w.
int ourFace(const dvec3& w, double& a, double& b) {
    static const double kRightDown[6][2][3] = {
        {{0, 0, 1}, {0, -1, 0}}, {{0, 0, -1}, {0, -1, 0}}, {{1, 0, 0}, {0, 0, -1}},
        {{1, 0, 0}, {0, 0, 1}},  {{-1, 0, 0}, {0, -1, 0}}, {{1, 0, 0}, {0, -1, 0}},
    };
    const double ax = std::fabs(w.x), ay = std::fabs(w.y), az = std::fabs(w.z);
    const int face = ax >= ay && ax >= az ? (w.x > 0 ? 0 : 1) : ay >= az ? (w.y > 0 ? 2 : 3) : (w.z > 0 ? 4 : 5);
    const double ma = std::max({ax, ay, az});
    const double* r = kRightDown[face][0];
    const double* d = kRightDown[face][1];
    a = (r[0] * w.x + r[1] * w.y + r[2] * w.z) / ma;
    b = (d[0] * w.x + d[1] * w.y + d[2] * w.z) / ma;
    return face;
}

TEST_F(GpuRead, DdsFacesAreTheDirect3dCubeFacesOfOurDirections) {
    // Every texel (x, y) of every face s and level k of the file, parsed here
    // by the DDS layout (header 128 + DX10 20 bytes, face-major), sits at the
    // D3D direction d of face s at its centre; it must hold our texel at
    // w = (d.x, d.y, -d.z). The test uses rgba32f and distinct texels.
    const std::vector<Image> chain = chain3();
    const std::string dds = write("o.dds", PixelFormat::rgba32f, chain);
    const std::vector<std::uint8_t> b = fileBytes(dds);
    ASSERT_EQ(u32(b, 128), 2u);  // DXGI_FORMAT_R32G32B32A32_FLOAT
    std::size_t at = 148;
    int checked = 0;
    for (int s = 0; s < 6; ++s)
        for (int k = 0; k < 3; ++k) {
            const int n = 8 >> k;
            for (int y = 0; y < n; ++y)
                for (int x = 0; x < n; ++x, at += 16) {
                    const double u = (x + 0.5) / n, v = (y + 0.5) / n, sc = 2 * u - 1, tc = 2 * v - 1;
                    // the direction of face s at (sc, tc): the table above solved for d (|ma| = 1)
                    const dvec3 d[6] = {{1, -tc, -sc}, {-1, -tc, sc}, {sc, 1, tc}, {sc, -1, -tc}, {sc, -tc, 1}, {-sc, -tc, -1}};
                    double uu, vv;
                    ASSERT_EQ(d3dFace(d[s], uu, vv), s);  // the table and its inverse agree
                    ASSERT_NEAR(uu, u, 1e-12);
                    ASSERT_NEAR(vv, v, 1e-12);
                    const dvec3 w(d[s].x, d[s].y, -d[s].z);
                    double a, bb;
                    const int f = ourFace(w, a, bb);
                    const int i = int((a + 1) / 2 * n), j = int((bb + 1) / 2 * n);
                    float texel[4];
                    ASSERT_LE(at + 16, b.size());
                    std::memcpy(texel, b.data() + at, 16);
                    for (int c = 0; c < 4; ++c)
                        ASSERT_EQ(texel[c], chain[k].at(i, f * n + j)[c])
                            << "D3D face " << s << " level " << k << " texel (" << x << ", " << y << ")";
                    ++checked;
                }
        }
    EXPECT_EQ(at, b.size());
    EXPECT_EQ(checked, 6 * (64 + 16 + 4));
}

}  // namespace
}  // namespace ibl
