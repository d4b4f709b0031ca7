// Mesh files (mesh.h): glTF 2.0 and OBJ.
//
// Libraries, as Debian ships them:
//   * libtinygltf-dev 2.7 is a shared library (README.Debian): the header is
//     included WITHOUT TINYGLTF_IMPLEMENTATION and the code links
//     -ltinygltf. The library was built with its defaults: image decoding
//     through Debian's stb (libstb.so: PNG, JPEG, BMP... to 8 or 16 bits,
//     4 channels unless preserve-channels is set) and JSON through Debian's
//     nlohmann-json. No TINYGLTF_* define is needed by users (the public
//     classes' layout does not depend on them).
//   * libtinyobjloader-dev: libtinyobjloader.so is the float build (real_t
//     = float); the _double library would need TINYOBJLOADER_USE_DOUBLE.
//
// Every error here is one line without the file name; loadMesh prefixes
// "FILE: ".
#include <algorithm>
#include <array>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>
#include <string>
#include <unordered_map>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/gtc/quaternion.hpp>
#include <glm/gtc/type_ptr.hpp>
#include <glm/mat3x3.hpp>
#include <glm/mat4x4.hpp>
#include <glm/matrix.hpp>

#include <tiny_gltf.h>
#include <tiny_obj_loader.h>

#include "ibl/scene/mesh.h"
#include "ibl/tonemap.h"

namespace ibl::scene {
namespace {

namespace fs = std::filesystem;
using dvec3 = glm::dvec3;
using dmat4 = glm::dmat4;

// Library messages may span lines: one line, separated by "; ".
std::string oneLine(const std::string& text) {
    std::string out;
    std::istringstream in(text);
    for (std::string line; std::getline(in, line);) {
        while (!line.empty() && (line.back() == '\r' || line.back() == ' ' || line.back() == '\t')) line.pop_back();
        const auto b = line.find_first_not_of(" \t");
        if (b == std::string::npos) continue;
        if (!out.empty()) out += "; ";
        out += line.substr(b);
    }
    return out.empty() ? "unknown error" : out;
}

Result<std::string> readFile(const std::string& path) {
    std::error_code ec;
    if (fs::is_directory(path, ec)) return makeError("cannot read (a directory)");
    std::ifstream in(path, std::ios::binary);
    if (!in) return makeError(std::string("cannot open (") + std::strerror(errno) + ")");
    std::ostringstream text;
    text << in.rdbuf();
    if (in.bad()) return makeError("read error");
    return text.str();
}

dvec3 unitOr(const dvec3& v, const dvec3& fallback) {
    const double len = glm::length(v);
    return std::isfinite(len) && len > 1e-30 ? v / len : fallback;
}

// Area-weighted vertex normals: each triangle adds cross(e1, e2) (twice its
// area along its normal) to its three vertices.
std::vector<dvec3> areaWeightedNormals(const std::vector<dvec3>& p, const std::vector<std::uint32_t>& tri) {
    std::vector<dvec3> n(p.size(), dvec3(0.0));
    for (std::size_t k = 0; k + 2 < tri.size(); k += 3) {
        const dvec3 c = glm::cross(p[tri[k + 1]] - p[tri[k]], p[tri[k + 2]] - p[tri[k]]);
        for (int j = 0; j < 3; ++j) n[tri[k + j]] += c;
    }
    for (auto& v : n) v = unitOr(v, dvec3(0, 1, 0));  // unreferenced or degenerate only: any unit vector
    return n;
}

// ---------------------------------------------------------------------------
// glTF

constexpr std::size_t kMaxAccessorCount = std::size_t(1) << 28;

std::string componentTypeName(int t) {
    switch (t) {
        case TINYGLTF_COMPONENT_TYPE_BYTE: return "BYTE";
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return "UNSIGNED_BYTE";
        case TINYGLTF_COMPONENT_TYPE_SHORT: return "SHORT";
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: return "UNSIGNED_SHORT";
        case TINYGLTF_COMPONENT_TYPE_INT: return "INT";
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: return "UNSIGNED_INT";
        case TINYGLTF_COMPONENT_TYPE_FLOAT: return "FLOAT";
        default: return "component type " + std::to_string(t);
    }
}

bool supportedComponent(int t) {
    return t == TINYGLTF_COMPONENT_TYPE_BYTE || t == TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE ||
           t == TINYGLTF_COMPONENT_TYPE_SHORT || t == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT ||
           t == TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT || t == TINYGLTF_COMPONENT_TYPE_FLOAT;
}

// One component at p; normalized integers map to [0, 1] or [-1, 1] (glTF 2.0
// section 3.11). Returns false for a type glTF does not allow here.
bool readComponent(const unsigned char* p, int type, bool normalized, double& out) {
    switch (type) {
        case TINYGLTF_COMPONENT_TYPE_FLOAT: {
            float f;
            std::memcpy(&f, p, 4);
            out = f;
            return true;
        }
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: out = normalized ? p[0] / 255.0 : p[0]; return true;
        case TINYGLTF_COMPONENT_TYPE_BYTE: {
            const auto v = static_cast<std::int8_t>(p[0]);
            out = normalized ? std::max(v / 127.0, -1.0) : v;
            return true;
        }
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
            std::uint16_t v;
            std::memcpy(&v, p, 2);
            out = normalized ? v / 65535.0 : v;
            return true;
        }
        case TINYGLTF_COMPONENT_TYPE_SHORT: {
            std::int16_t v;
            std::memcpy(&v, p, 2);
            out = normalized ? std::max(v / 32767.0, -1.0) : v;
            return true;
        }
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: {
            std::uint32_t v;
            std::memcpy(&v, p, 4);
            out = v;
            return true;
        }
        default: return false;
    }
}

class GltfReader {
public:
    explicit GltfReader(const tinygltf::Model& model) : model_(model) {}
    Result<Mesh> read();

private:
    Status readAccessor(int index, int components, const std::string& what, std::vector<double>& out) const;
    Status readView(int view, std::size_t offset, std::size_t stride, std::size_t count, std::size_t elementSize,
                    const std::string& what, const unsigned char*& data) const;
    Status visit(int node, const dmat4& parent, std::vector<char>& onPath, int depth);
    Status addPrimitive(int meshIndex, int primIndex, const dmat4& world);
    Status convertMaterials();
    Result<int> texture(int textureIndex, int texCoord, bool srgb, const std::string& what);

    const tinygltf::Model& model_;
    Mesh mesh_;
    std::vector<dvec3> positions_, normals_;
    std::vector<glm::dvec4> tangents_;
    std::vector<glm::dvec2> uv_;
    bool anyUv_ = false, allTangents_ = true;
    std::map<std::pair<int, bool>, int> textureOf_;  // (image, sRGB) -> index in mesh_.textures
};

std::string meshName(const tinygltf::Model& model, int meshIndex) {
    const std::string& name = model.meshes[meshIndex].name;
    return name.empty() ? "mesh " + std::to_string(meshIndex) : "mesh '" + name + "'";
}

Status GltfReader::readView(int view, std::size_t offset, std::size_t stride, std::size_t count,
                            std::size_t elementSize, const std::string& what, const unsigned char*& data) const {
    if (view < 0 || view >= static_cast<int>(model_.bufferViews.size()))
        return makeError(what + ": bufferView " + std::to_string(view) + " does not exist");
    const tinygltf::BufferView& bv = model_.bufferViews[view];
    if (bv.buffer < 0 || bv.buffer >= static_cast<int>(model_.buffers.size()))
        return makeError(what + ": bufferView " + std::to_string(view) + " names buffer " + std::to_string(bv.buffer) +
                         ", which does not exist");
    const std::vector<unsigned char>& buf = model_.buffers[bv.buffer].data;
    if (bv.byteOffset > buf.size() || bv.byteLength > buf.size() - bv.byteOffset)
        return makeError(what + ": bufferView " + std::to_string(view) + " (" + std::to_string(bv.byteLength) +
                         " bytes at " + std::to_string(bv.byteOffset) + ") is past the end of buffer " +
                         std::to_string(bv.buffer) + " (" + std::to_string(buf.size()) + " bytes)");
    const std::size_t need = count == 0 ? 0 : offset + stride * (count - 1) + elementSize;
    if (count > 0 && need > bv.byteLength)
        return makeError(what + ": " + std::to_string(count) + " elements need " + std::to_string(need) +
                         " bytes of bufferView " + std::to_string(view) + ", which has " +
                         std::to_string(bv.byteLength));
    data = buf.data() + bv.byteOffset + offset;
    return okStatus();
}

// Reads accessor `index` as count x components doubles (components: 1 for
// SCALAR, 2-4 for VECn), sparse substitution applied.
Status GltfReader::readAccessor(int index, int components, const std::string& what, std::vector<double>& out) const {
    if (index < 0 || index >= static_cast<int>(model_.accessors.size()))
        return makeError(what + ": accessor " + std::to_string(index) + " does not exist");
    const tinygltf::Accessor& a = model_.accessors[index];
    const std::string name = what + " (accessor " + std::to_string(index) + ")";
    const int have = tinygltf::GetNumComponentsInType(static_cast<std::uint32_t>(a.type));
    const bool typeOk = components == 1 ? a.type == TINYGLTF_TYPE_SCALAR : a.type == components;
    if (!typeOk)
        return makeError(name + " has " + std::to_string(have) + " components per element, expected " +
                         std::to_string(components));
    const int size = tinygltf::GetComponentSizeInBytes(static_cast<std::uint32_t>(a.componentType));
    if (size <= 0 || !supportedComponent(a.componentType))
        return makeError(name + " has unsupported " + componentTypeName(a.componentType));
    if (a.count > kMaxAccessorCount)
        return makeError(name + " has " + std::to_string(a.count) + " elements (more than 2^28)");
    const std::size_t element = static_cast<std::size_t>(size) * components;
    out.assign(a.count * components, 0.0);  // no bufferView: zeros (then sparse values)
    if (a.bufferView >= 0) {
        if (a.bufferView >= static_cast<int>(model_.bufferViews.size()))
            return makeError(name + ": bufferView " + std::to_string(a.bufferView) + " does not exist");
        const tinygltf::BufferView& bv = model_.bufferViews[a.bufferView];
        const int stride = a.ByteStride(bv);
        if (stride <= 0 || static_cast<std::size_t>(stride) < element)
            return makeError(name + ": invalid byteStride " + std::to_string(bv.byteStride));
        const unsigned char* data = nullptr;
        if (Status s = readView(a.bufferView, a.byteOffset, stride, a.count, element, name, data); !s) return s;
        for (std::size_t k = 0; k < a.count; ++k)
            for (int c = 0; c < components; ++c)
                readComponent(data + k * stride + c * size, a.componentType, a.normalized, out[k * components + c]);
    }
    if (a.sparse.isSparse) {
        const auto n = static_cast<std::size_t>(std::max(0, a.sparse.count));
        const int itype = a.sparse.indices.componentType;
        const int isize = tinygltf::GetComponentSizeInBytes(static_cast<std::uint32_t>(itype));
        if (itype != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE && itype != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
            itype != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT)
            return makeError(name + ": sparse indices have unsupported " + componentTypeName(itype));
        const unsigned char *idx = nullptr, *val = nullptr;
        if (Status s = readView(a.sparse.indices.bufferView, std::max(0, a.sparse.indices.byteOffset), isize, n, isize,
                                name + " sparse indices", idx);
            !s)
            return s;
        if (Status s = readView(a.sparse.values.bufferView, std::max(0, a.sparse.values.byteOffset), element, n,
                                element, name + " sparse values", val);
            !s)
            return s;
        for (std::size_t k = 0; k < n; ++k) {
            double target = 0;
            readComponent(idx + k * isize, itype, false, target);
            if (target >= static_cast<double>(a.count))
                return makeError(name + ": sparse index " + std::to_string(std::size_t(target)) + " is past its " +
                                 std::to_string(a.count) + " elements");
            for (int c = 0; c < components; ++c)
                readComponent(val + k * element + c * size, a.componentType, a.normalized,
                              out[std::size_t(target) * components + c]);
        }
    }
    for (double v : out)
        if (!std::isfinite(v)) return makeError(name + " holds a value that is not finite");
    return okStatus();
}

dmat4 localMatrix(const tinygltf::Node& n) {
    if (n.matrix.size() == 16) return glm::make_mat4(n.matrix.data());  // column-major, as GLM
    dmat4 t(1.0), s(1.0);
    if (n.translation.size() == 3) t[3] = glm::dvec4(n.translation[0], n.translation[1], n.translation[2], 1.0);
    if (n.scale.size() == 3)
        s = dmat4(glm::dvec4(n.scale[0], 0, 0, 0), glm::dvec4(0, n.scale[1], 0, 0), glm::dvec4(0, 0, n.scale[2], 0),
                  glm::dvec4(0, 0, 0, 1));
    dmat4 r(1.0);
    if (n.rotation.size() == 4)  // glTF: (x, y, z, w); glm::dquat(w, x, y, z)
        r = glm::mat4_cast(glm::normalize(glm::dquat(n.rotation[3], n.rotation[0], n.rotation[1], n.rotation[2])));
    return t * r * s;
}

Status GltfReader::visit(int node, const dmat4& parent, std::vector<char>& onPath, int depth) {
    constexpr int kMaxDepth = 256;  // bounds the recursion (glTF trees are shallow)
    if (depth > kMaxDepth) return makeError("node hierarchy deeper than " + std::to_string(kMaxDepth) + " levels");
    if (node < 0 || node >= static_cast<int>(model_.nodes.size()))
        return makeError("node " + std::to_string(node) + " does not exist");
    if (onPath[node]) return makeError("node " + std::to_string(node) + " is its own ancestor");
    const tinygltf::Node& n = model_.nodes[node];
    if (!(n.matrix.empty() || n.matrix.size() == 16) || !(n.translation.empty() || n.translation.size() == 3) ||
        !(n.rotation.empty() || n.rotation.size() == 4) || !(n.scale.empty() || n.scale.size() == 3))
        return makeError("node " + std::to_string(node) +
                         " has a matrix, translation, rotation or scale of the wrong size");
    const dmat4 world = parent * localMatrix(n);
    if (n.mesh >= 0) {
        if (n.mesh >= static_cast<int>(model_.meshes.size()))
            return makeError("node " + std::to_string(node) + " names mesh " + std::to_string(n.mesh) +
                             ", which does not exist");
        for (int p = 0; p < static_cast<int>(model_.meshes[n.mesh].primitives.size()); ++p)
            if (Status s = addPrimitive(n.mesh, p, world); !s) return s;
    }
    onPath[node] = 1;
    for (int child : n.children)
        if (Status s = visit(child, world, onPath, depth + 1); !s) return s;
    onPath[node] = 0;
    return okStatus();
}

Status GltfReader::addPrimitive(int meshIndex, int primIndex, const dmat4& world) {
    const tinygltf::Primitive& prim = model_.meshes[meshIndex].primitives[primIndex];
    const std::string what = meshName(model_, meshIndex) + " primitive " + std::to_string(primIndex);
    static constexpr const char* kModes[] = {"POINTS",    "LINES",          "LINE_LOOP",   "LINE_STRIP",
                                             "TRIANGLES", "TRIANGLE_STRIP", "TRIANGLE_FAN"};
    if (prim.mode != -1 && prim.mode != TINYGLTF_MODE_TRIANGLES)
        return makeError(
            what + " has mode " +
            (prim.mode >= 0 && prim.mode <= 6 ? std::string(kModes[prim.mode]) : std::to_string(prim.mode)) +
            " (only TRIANGLES is supported)");
    if (prim.material < -1 || prim.material >= static_cast<int>(model_.materials.size()))
        return makeError(what + " names material " + std::to_string(prim.material) + ", which does not exist");
    const auto attribute = [&](const char* key) {
        const auto it = prim.attributes.find(key);
        return it == prim.attributes.end() ? -1 : it->second;
    };
    std::vector<double> pos, nrm, tan, uv, idx;
    if (attribute("POSITION") < 0) return makeError(what + " has no POSITION");
    if (Status s = readAccessor(attribute("POSITION"), 3, what + " POSITION", pos); !s) return s;
    const std::size_t count = pos.size() / 3;
    const auto readOptional = [&](const char* key, int comps, std::vector<double>& out) -> Status {
        if (attribute(key) < 0) return okStatus();
        if (Status s = readAccessor(attribute(key), comps, what + " " + key, out); !s) return s;
        if (out.size() / comps != count)
            return makeError(what + " " + key + " has " + std::to_string(out.size() / comps) + " elements for " +
                             std::to_string(count) + " positions");
        return okStatus();
    };
    if (Status s = readOptional("NORMAL", 3, nrm); !s) return s;
    if (Status s = readOptional("TANGENT", 4, tan); !s) return s;
    if (Status s = readOptional("TEXCOORD_0", 2, uv); !s) return s;

    std::vector<std::uint32_t> tri;
    if (prim.indices >= 0) {
        if (Status s = readAccessor(prim.indices, 1, what + " indices", idx); !s) return s;
        const int ct = model_.accessors[prim.indices].componentType;
        if (ct != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE && ct != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
            ct != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT)
            return makeError(what + " indices have " + componentTypeName(ct) + " (expected an unsigned integer type)");
        tri.reserve(idx.size());
        for (double v : idx) {
            if (v >= static_cast<double>(count))
                return makeError(what + " index " + std::to_string(std::uint64_t(v)) + " is past its " +
                                 std::to_string(count) + " vertices");
            tri.push_back(static_cast<std::uint32_t>(v));
        }
    } else {
        for (std::size_t k = 0; k < count; ++k) tri.push_back(static_cast<std::uint32_t>(k));
    }
    if (tri.size() % 3 != 0)
        return makeError(what + " has " + std::to_string(tri.size()) + " indices (not a multiple of 3)");
    if (positions_.size() + count > std::numeric_limits<std::uint32_t>::max())
        return makeError("more than 2^32 vertices");

    // Node transform: positions by M, normals by the inverse transpose of
    // its 3 x 3 part, tangents by the 3 x 3 part with w times sign(det). A
    // mirroring transform (det < 0) reverses the winding (glTF 2.0 section
    // 3.7.4): swap two corners so triangles stay CCW seen from outside.
    const glm::dmat3 linear(world);
    const double det = glm::determinant(linear);
    if (!(std::fabs(det) > 0) || !std::isfinite(det))
        return makeError(what + ": its node transform is singular or not finite");
    const glm::dmat3 normalMatrix = glm::transpose(glm::inverse(linear));
    if (det < 0)
        for (std::size_t k = 0; k < tri.size(); k += 3) std::swap(tri[k + 1], tri[k + 2]);

    std::vector<dvec3> p(count);
    for (std::size_t k = 0; k < count; ++k)
        p[k] = dvec3(world * glm::dvec4(pos[3 * k], pos[3 * k + 1], pos[3 * k + 2], 1.0));
    // Missing (or zero) normals: area-weighted from the triangles.
    std::vector<dvec3> computed;
    const auto fallback = [&](std::size_t k) {
        if (computed.empty()) computed = areaWeightedNormals(p, tri);
        return computed[k];
    };
    const auto base = static_cast<std::uint32_t>(positions_.size());
    for (std::size_t k = 0; k < count; ++k) {
        positions_.push_back(p[k]);
        const dvec3 n = nrm.empty()
                            ? fallback(k)
                            : unitOr(normalMatrix * dvec3(nrm[3 * k], nrm[3 * k + 1], nrm[3 * k + 2]), dvec3(0.0));
        normals_.push_back(glm::length(n) > 0 ? n : fallback(k));
        uv_.push_back(uv.empty() ? glm::dvec2(0.0) : glm::dvec2(uv[2 * k], uv[2 * k + 1]));
        if (!tan.empty()) {
            const dvec3 t = linear * dvec3(tan[4 * k], tan[4 * k + 1], tan[4 * k + 2]);
            tangents_.emplace_back(unitOr(t, dvec3(1, 0, 0)), (tan[4 * k + 3] < 0 ? -1.0 : 1.0) * (det < 0 ? -1 : 1));
        } else {
            tangents_.emplace_back(1, 0, 0, 1);
        }
    }
    anyUv_ = anyUv_ || !uv.empty();
    allTangents_ = allTangents_ && !tan.empty();
    MeshPart part{static_cast<std::uint32_t>(mesh_.indices.size()), static_cast<std::uint32_t>(tri.size()),
                  prim.material};
    for (std::uint32_t v : tri) mesh_.indices.push_back(base + v);
    if (part.indexCount > 0) mesh_.parts.push_back(part);
    return okStatus();
}

// A glTF image as a 4-channel float Image: 8/16-bit or float components,
// 1-4 channels (grey, grey + alpha, RGB, RGBA); RGB decoded with the sRGB
// EOTF when `srgb`, alpha always linear.
Result<Image> toImage(const tinygltf::Image& im, bool srgb) {
    const int w = im.width, h = im.height, comps = im.component;
    const int bytes = im.pixel_type == TINYGLTF_COMPONENT_TYPE_FLOAT            ? 4
                      : im.pixel_type == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT ? 2
                      : im.pixel_type == TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE  ? 1
                                                                                : 0;
    if (w <= 0 || h <= 0 || comps < 1 || comps > 4 || bytes == 0 || im.image.empty())
        return makeError("was not decoded (" + (im.uri.empty() ? im.mimeType : im.uri) + ")");
    if (im.image.size() != static_cast<std::size_t>(w) * h * comps * bytes)
        return makeError("has " + std::to_string(im.image.size()) + " bytes of pixels for " + std::to_string(w) +
                         " x " + std::to_string(h) + " x " + std::to_string(comps));
    std::array<float, 256> lut8{};
    for (int k = 0; k < 256; ++k) lut8[k] = static_cast<float>(srgb ? srgbDecode(k / 255.0) : k / 255.0);
    const auto value = [&](std::size_t at, bool colour) -> float {
        const unsigned char* q = im.image.data() + at * bytes;
        if (bytes == 1) return colour ? lut8[q[0]] : q[0] / 255.0f;
        double v;
        if (bytes == 2) {
            std::uint16_t s;
            std::memcpy(&s, q, 2);
            v = s / 65535.0;
        } else {
            float f;
            std::memcpy(&f, q, 4);
            v = f;
        }
        return static_cast<float>(colour && srgb ? srgbDecode(v) : v);
    };
    Image out(w, h, 4, 1.0f);
    for (std::size_t i = 0, n = out.pixelCount(); i < n; ++i) {
        float* px = out.pixels.data() + 4 * i;
        const std::size_t at = i * comps;
        if (comps <= 2) {
            px[0] = px[1] = px[2] = value(at, srgb);
            if (comps == 2) px[3] = value(at + 1, false);
        } else {
            for (int c = 0; c < 3; ++c) px[c] = value(at + c, srgb);
            if (comps == 4) px[3] = value(at + 3, false);
        }
    }
    return out;
}

Result<int> GltfReader::texture(int textureIndex, int texCoord, bool srgb, const std::string& what) {
    if (textureIndex < 0) return -1;
    if (textureIndex >= static_cast<int>(model_.textures.size()))
        return makeError(what + " names texture " + std::to_string(textureIndex) + ", which does not exist");
    if (texCoord != 0)
        return makeError(what + " uses TEXCOORD_" + std::to_string(texCoord) + " (only TEXCOORD_0 is supported)");
    const int source = model_.textures[textureIndex].source;
    if (source < 0 || source >= static_cast<int>(model_.images.size()))
        return makeError(what + ": texture " + std::to_string(textureIndex) +
                         " has no image source (texture extensions such as KHR_texture_basisu are not supported)");
    const auto key = std::make_pair(source, srgb);
    if (auto it = textureOf_.find(key); it != textureOf_.end()) return it->second;
    Result<Image> img = toImage(model_.images[source], srgb);
    if (!img) return makeError(what + ": image " + std::to_string(source) + " " + img.error().message);
    mesh_.textures.push_back(std::move(img.value()));
    const int index = static_cast<int>(mesh_.textures.size()) - 1;
    textureOf_[key] = index;
    return index;
}

Status GltfReader::convertMaterials() {
    for (int k = 0; k < static_cast<int>(model_.materials.size()); ++k) {
        const tinygltf::Material& g = model_.materials[k];
        const std::string what = g.name.empty() ? "material " + std::to_string(k) : "material '" + g.name + "'";
        const tinygltf::PbrMetallicRoughness& pbr = g.pbrMetallicRoughness;
        if (pbr.baseColorFactor.size() != 4 || g.emissiveFactor.size() != 3)
            return makeError(what + ": baseColorFactor needs 4 numbers and emissiveFactor 3");
        MeshMaterial m;
        m.name = g.name;
        std::copy_n(pbr.baseColorFactor.begin(), 4, m.baseColorFactor.begin());
        std::copy_n(g.emissiveFactor.begin(), 3, m.emissiveFactor.begin());
        // KHR_materials_emissive_strength scales the emissive factor.
        if (auto it = g.extensions.find("KHR_materials_emissive_strength"); it != g.extensions.end()) {
            const tinygltf::Value& strength = it->second.Get("emissiveStrength");
            if (strength.IsNumber())
                for (double& e : m.emissiveFactor) e *= strength.GetNumberAsDouble();
        }
        m.metallicFactor = pbr.metallicFactor;
        m.roughnessFactor = pbr.roughnessFactor;
        m.normalScale = g.normalTexture.scale;
        m.occlusionStrength = g.occlusionTexture.strength;
        m.doubleSided = g.doubleSided;
        struct Slot {
            int& out;
            int index, texCoord;
            bool srgb;
            const char* name;
        };
        const Slot slots[] = {
            {m.baseColorTexture, pbr.baseColorTexture.index, pbr.baseColorTexture.texCoord, true, "baseColorTexture"},
            {m.metallicRoughnessTexture, pbr.metallicRoughnessTexture.index, pbr.metallicRoughnessTexture.texCoord,
             false, "metallicRoughnessTexture"},
            {m.normalTexture, g.normalTexture.index, g.normalTexture.texCoord, false, "normalTexture"},
            {m.occlusionTexture, g.occlusionTexture.index, g.occlusionTexture.texCoord, false, "occlusionTexture"},
            {m.emissiveTexture, g.emissiveTexture.index, g.emissiveTexture.texCoord, true, "emissiveTexture"},
        };
        for (const Slot& s : slots) {
            Result<int> t = texture(s.index, s.texCoord, s.srgb, what + " " + s.name);
            if (!t) return t.error();
            s.out = t.value();
        }
        mesh_.materials.push_back(std::move(m));
    }
    return okStatus();
}

Result<Mesh> GltfReader::read() {
    if (Status s = convertMaterials(); !s) return s.error();
    // Roots: the default scene's nodes; else every scene's; else (no
    // scenes) the nodes no node names as a child; else (no nodes) every
    // mesh untransformed.
    std::vector<int> roots;
    if (model_.defaultScene >= 0 && model_.defaultScene < static_cast<int>(model_.scenes.size())) {
        roots = model_.scenes[model_.defaultScene].nodes;
    } else if (!model_.scenes.empty()) {
        for (const auto& sc : model_.scenes) roots.insert(roots.end(), sc.nodes.begin(), sc.nodes.end());
    } else if (!model_.nodes.empty()) {
        std::vector<char> child(model_.nodes.size(), 0);
        for (const auto& n : model_.nodes)
            for (int c : n.children)
                if (c >= 0 && c < static_cast<int>(child.size())) child[c] = 1;
        for (int k = 0; k < static_cast<int>(child.size()); ++k)
            if (!child[k]) roots.push_back(k);
    } else {
        for (int k = 0; k < static_cast<int>(model_.meshes.size()); ++k)
            for (int p = 0; p < static_cast<int>(model_.meshes[k].primitives.size()); ++p)
                if (Status s = addPrimitive(k, p, dmat4(1.0)); !s) return s.error();
    }
    std::vector<char> onPath(model_.nodes.size(), 0);
    for (int r : roots)
        if (Status s = visit(r, dmat4(1.0), onPath, 0); !s) return s.error();
    if (mesh_.indices.empty()) return makeError("no triangles in the scene");

    mesh_.positions.assign(positions_.begin(), positions_.end());
    mesh_.normals.assign(normals_.begin(), normals_.end());
    if (anyUv_) mesh_.uv0.assign(uv_.begin(), uv_.end());
    if (allTangents_) mesh_.tangents.assign(tangents_.begin(), tangents_.end());
    return std::move(mesh_);
}

Result<Mesh> loadGltf(const std::string& path) {
    Result<std::string> bytes = readFile(path);
    if (!bytes) return bytes.error();
    const std::string& data = bytes.value();
    const bool binary = data.size() >= 4 && data.compare(0, 4, "glTF") == 0;
    if (data.size() > std::numeric_limits<unsigned int>::max()) return makeError("file too large");
    tinygltf::TinyGLTF loader;
    tinygltf::Model model;
    std::string err, warn;
    const std::string baseDir = fs::path(path).parent_path().string();
    const auto size = static_cast<unsigned int>(data.size());
    const bool ok = binary
                        ? loader.LoadBinaryFromMemory(
                              &model, &err, &warn, reinterpret_cast<const unsigned char*>(data.data()), size, baseDir)
                        : loader.LoadASCIIFromString(&model, &err, &warn, data.data(), size, baseDir);
    if (!ok) return makeError(oneLine(err.empty() ? warn : err));
    return GltfReader(model).read();
}

// ---------------------------------------------------------------------------
// OBJ

// Which materials of the .mtl text give Pr (roughness) and Pm (metallic):
// tinyobjloader reads both but defaults them to 0, which cannot be told
// from a given 0.
struct PbrGiven {
    bool roughness = false, metallic = false;
};
std::map<std::string, PbrGiven> scanPbrKeys(const std::string& mtl) {
    std::map<std::string, PbrGiven> out;
    std::istringstream in(mtl);
    std::string current;
    for (std::string line; std::getline(in, line);) {
        std::istringstream words(line);
        std::string key;
        words >> key;
        if (key == "newmtl") {
            std::getline(words >> std::ws, current);
            while (!current.empty() && std::isspace(static_cast<unsigned char>(current.back()))) current.pop_back();
            out[current];
        } else if (key == "Pr") {
            out[current].roughness = true;
        } else if (key == "Pm") {
            out[current].metallic = true;
        }
    }
    return out;
}

Result<Mesh> loadObj(const std::string& path) {
    Result<std::string> text = readFile(path);
    if (!text) return text.error();
    // The .mtl files named by mtllib, read here (next to the .obj) so that
    // their text can be scanned too; a missing one leaves its materials out.
    std::string mtl;
    {
        std::istringstream in(text.value());
        for (std::string line; std::getline(in, line);) {
            std::istringstream words(line);
            std::string key, name;
            words >> key;
            if (key != "mtllib") continue;
            while (words >> name) {
                Result<std::string> m = readFile((fs::path(path).parent_path() / name).string());
                if (m) mtl += m.value() + "\n";
            }
        }
    }
    tinyobj::ObjReaderConfig config;
    config.triangulate = true;
    config.vertex_color = false;
    tinyobj::ObjReader reader;
    if (!reader.ParseFromString(text.value(), mtl, config)) return makeError(oneLine(reader.Error()));
    const tinyobj::attrib_t& at = reader.GetAttrib();
    const auto& materials = reader.GetMaterials();
    const std::size_t nPos = at.vertices.size() / 3, nNrm = at.normals.size() / 3, nUv = at.texcoords.size() / 2;

    Mesh mesh;
    const std::map<std::string, PbrGiven> given = scanPbrKeys(mtl);
    for (const tinyobj::material_t& mt : materials) {
        MeshMaterial m;
        m.name = mt.name;
        m.baseColorFactor = {mt.diffuse[0], mt.diffuse[1], mt.diffuse[2], mt.dissolve};
        m.emissiveFactor = {mt.emission[0], mt.emission[1], mt.emission[2]};
        const auto g = given.find(mt.name);
        const PbrGiven pbr = g == given.end() ? PbrGiven{} : g->second;
        m.metallicFactor = pbr.metallic ? mt.metallic : 0.0;  // a Kd material is a dielectric
        m.roughnessFactor = pbr.roughness ? mt.roughness : 1.0;
        mesh.materials.push_back(std::move(m));
    }

    // Corners, checked, grouped by material in order of first use.
    struct Corner {
        int v, n, t;
    };
    std::vector<int> order;                         // material ids in order of first use
    std::map<int, std::vector<Corner>> byMaterial;  // material id (-1 = none) -> 3 corners per triangle
    bool allNormals = true, anyUv = false;
    for (const tinyobj::shape_t& shape : reader.GetShapes()) {
        const auto& ix = shape.mesh.indices;
        for (std::size_t f = 0; f < shape.mesh.num_face_vertices.size(); ++f) {
            if (shape.mesh.num_face_vertices[f] != 3 || 3 * f + 2 >= ix.size())
                return makeError("shape '" + shape.name + "' face " + std::to_string(f) + " is not a triangle");
            int mat = f < shape.mesh.material_ids.size() ? shape.mesh.material_ids[f] : -1;
            if (mat < 0 || mat >= static_cast<int>(materials.size())) mat = -1;
            if (!byMaterial.count(mat)) order.push_back(mat);
            auto& list = byMaterial[mat];
            for (int c = 0; c < 3; ++c) {
                const tinyobj::index_t& i = ix[3 * f + c];
                if (i.vertex_index < 0 || static_cast<std::size_t>(i.vertex_index) >= nPos)
                    return makeError("face " + std::to_string(f) + " of shape '" + shape.name + "' names vertex " +
                                     std::to_string(i.vertex_index + 1) + " of " + std::to_string(nPos));
                if (i.normal_index >= 0 && static_cast<std::size_t>(i.normal_index) >= nNrm)
                    return makeError("face " + std::to_string(f) + " of shape '" + shape.name + "' names normal " +
                                     std::to_string(i.normal_index + 1) + " of " + std::to_string(nNrm));
                if (i.texcoord_index >= 0 && static_cast<std::size_t>(i.texcoord_index) >= nUv)
                    return makeError("face " + std::to_string(f) + " of shape '" + shape.name +
                                     "' names texture coordinate " + std::to_string(i.texcoord_index + 1) + " of " +
                                     std::to_string(nUv));
                allNormals = allNormals && i.normal_index >= 0;
                anyUv = anyUv || i.texcoord_index >= 0;
                list.push_back({i.vertex_index, i.normal_index, i.texcoord_index});
            }
        }
    }
    if (byMaterial.empty()) return makeError("no faces");

    const auto position = [&](int v) {
        return dvec3(at.vertices[3 * v], at.vertices[3 * v + 1], at.vertices[3 * v + 2]);
    };
    // Computed normals: area-weighted over the triangles sharing a position.
    std::vector<dvec3> smooth;
    if (!allNormals) {
        smooth.assign(nPos, dvec3(0.0));
        for (const auto& [mat, list] : byMaterial)
            for (std::size_t k = 0; k < list.size(); k += 3) {
                const dvec3 p0 = position(list[k].v);
                const dvec3 c = glm::cross(position(list[k + 1].v) - p0, position(list[k + 2].v) - p0);
                for (int j = 0; j < 3; ++j) smooth[list[k + j].v] += c;
            }
        for (auto& n : smooth) n = unitOr(n, dvec3(0, 1, 0));
    }
    // One vertex per distinct (position, normal, uv) triple.
    struct Key {
        int v, n, t;
        bool operator==(const Key& o) const { return v == o.v && n == o.n && t == o.t; }
    };
    struct KeyHash {
        std::size_t operator()(const Key& k) const {
            return (std::size_t(std::uint32_t(k.v)) * 0x9E3779B97F4A7C15ull) ^
                   (std::size_t(std::uint32_t(k.n)) * 0xC2B2AE3D27D4EB4Full) ^ std::size_t(std::uint32_t(k.t));
        }
    };
    std::unordered_map<Key, std::uint32_t, KeyHash> vertexOf;
    for (int mat : order) {
        MeshPart part{static_cast<std::uint32_t>(mesh.indices.size()), 0, mat};
        for (const Corner& c : byMaterial[mat]) {
            const Key key{c.v, allNormals ? c.n : -1, c.t};
            auto [it, added] = vertexOf.try_emplace(key, static_cast<std::uint32_t>(mesh.positions.size()));
            if (added) {
                mesh.positions.emplace_back(position(c.v));
                const dvec3 n =
                    allNormals ? unitOr(dvec3(at.normals[3 * c.n], at.normals[3 * c.n + 1], at.normals[3 * c.n + 2]),
                                        dvec3(0.0))
                               : smooth[c.v];
                mesh.normals.emplace_back(glm::length(n) > 0 ? n : dvec3(0, 1, 0));
                if (anyUv)  // OBJ's v is up; glTF's (ours) is down
                    mesh.uv0.emplace_back(c.t < 0 ? glm::vec2(0.0f)
                                                  : glm::vec2(at.texcoords[2 * c.t], 1.0f - at.texcoords[2 * c.t + 1]));
            }
            mesh.indices.push_back(it->second);
        }
        part.indexCount = static_cast<std::uint32_t>(mesh.indices.size()) - part.firstIndex;
        mesh.parts.push_back(part);
    }
    return mesh;
}

// ---------------------------------------------------------------------------
// Formats: one row each; the "expected" list of the error derives from it.

struct MeshFormat {
    const char* extension;
    Result<Mesh> (*load)(const std::string& path);
};
constexpr MeshFormat kFormats[] = {{".gltf", loadGltf}, {".glb", loadGltf}, {".obj", loadObj}};

std::string expectedFormats() {
    std::string s;
    const std::size_t n = std::size(kFormats);
    for (std::size_t k = 0; k < n; ++k)
        s += std::string(k == 0 ? "" : k + 1 == n ? " or " : ", ") + kFormats[k].extension;
    return s;
}

}  // namespace

Result<Mesh> loadMesh(const std::string& path) {
    std::string ext = fs::path(path).extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
    const MeshFormat* format = nullptr;
    for (const MeshFormat& f : kFormats)
        if (ext == f.extension) format = &f;
    if (!format)
        return makeError(path + ": unsupported mesh format " + (ext.empty() ? "(no extension)" : "'" + ext + "'") +
                         " (expected " + expectedFormats() + ")");
    try {
        Result<Mesh> mesh = format->load(path);
        if (!mesh) return makeError(path + ": " + mesh.error().message);
        if (Status s = validateMesh(mesh.value()); !s) return makeError(path + ": " + s.error().message);
        return mesh;
    } catch (const std::exception& e) {  // the libraries' own (e.g. bad_alloc for absurd sizes)
        return makeError(path + ": " + oneLine(e.what()));
    }
}

}  // namespace ibl::scene
