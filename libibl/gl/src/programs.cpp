// Shader assembly and texture uploads (programs.h).
#include "programs.h"

#include <cstring>

#include "ibl/layout.h"

namespace ibl::gl::detail {

struct EmbeddedShader {
    const char* name;
    const char* source;
};
extern const EmbeddedShader kEmbeddedShaders[];
extern const int kEmbeddedShaderCount;

const char* shaderSource(const std::string& name) {
    for (int k = 0; k < kEmbeddedShaderCount; ++k)
        if (name == kEmbeddedShaders[k].name) return kEmbeddedShaders[k].source;
    return nullptr;
}

namespace {

std::string oneLine(std::string s) {
    for (char& c : s)
        if (c == '\n' || c == '\r') c = ' ';
    while (!s.empty() && s.back() == ' ') s.pop_back();
    return s;
}

std::string joined(const std::vector<std::string>& files) {
    std::string s;
    for (const auto& f : files) s += (s.empty() ? "" : "+") + f;
    return s;
}

Result<GLuint> compile(GLenum stage, const std::vector<std::string>& files, const std::string& defines = {}) {
    std::string src;
    for (const auto& f : files) {
        const char* s = shaderSource(f);
        if (!s) return makeError("OpenGL: no embedded shader '" + f + "'");
        src += s;
        src += "\n";
    }
    if (!defines.empty()) {
        const std::size_t v = src.find("#version");
        const std::size_t eol = v == std::string::npos ? std::string::npos : src.find('\n', v);
        if (eol == std::string::npos) return makeError("OpenGL: shader " + joined(files) + " has no #version line");
        src.insert(eol + 1, defines);
    }
    GLuint sh = glCreateShader(stage);
    const char* p = src.c_str();
    glShaderSource(sh, 1, &p, nullptr);
    glCompileShader(sh);
    GLint ok = 0;
    glGetShaderiv(sh, GL_COMPILE_STATUS, &ok);
    if (!ok) {
        char log[4096] = {0};
        glGetShaderInfoLog(sh, sizeof log - 1, nullptr, log);
        glDeleteShader(sh);
        return makeError("OpenGL: shader " + joined(files) + " does not compile: " + oneLine(log));
    }
    return sh;
}

Result<Program> link(const std::vector<GLuint>& shaders, const std::string& what) {
    Program p;
    p.id = glCreateProgram();
    for (GLuint s : shaders) glAttachShader(p.id, s);
    glLinkProgram(p.id);
    for (GLuint s : shaders) glDeleteShader(s);
    GLint ok = 0;
    glGetProgramiv(p.id, GL_LINK_STATUS, &ok);
    if (!ok) {
        char log[4096] = {0};
        glGetProgramInfoLog(p.id, sizeof log - 1, nullptr, log);
        glDeleteProgram(p.id);
        return makeError("OpenGL: program " + what + " does not link: " + oneLine(log));
    }
    return p;
}

}  // namespace

Result<Program> buildProgram(const std::vector<std::string>& vertexFiles, const std::vector<std::string>& fragmentFiles,
                             const std::string& defines) {
    auto v = compile(GL_VERTEX_SHADER, vertexFiles, defines);
    if (!v) return v.error();
    auto f = compile(GL_FRAGMENT_SHADER, fragmentFiles, defines);
    if (!f) {
        glDeleteShader(*v);
        return f.error();
    }
    return link({*v, *f}, joined(fragmentFiles));
}

Result<Program> buildComputeProgram(const std::vector<std::string>& files) {
    auto c = compile(GL_COMPUTE_SHADER, files);
    if (!c) return c.error();
    return link({*c}, joined(files));
}

GLuint uploadCube(const std::vector<const Image*>& levels, bool nearest) {
    GLuint tex = 0;
    glGenTextures(1, &tex);
    glBindTexture(GL_TEXTURE_CUBE_MAP, tex);
    const int n0 = levels[0]->width;
    const bool rgba = levels[0]->channels == 4;
    glTexStorage2D(GL_TEXTURE_CUBE_MAP, static_cast<GLsizei>(levels.size()), rgba ? GL_RGBA32F : GL_RGB32F, n0, n0);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 4);
    for (std::size_t k = 0; k < levels.size(); ++k) {
        const Image& img = *levels[k];
        const int n = img.width;
        for (int slot = 0; slot < 6; ++slot) {
            // Our +Z (4) goes to GL's -Z slot (5) and our -Z (5) to +Z (4) (layout.h).
            glTexSubImage2D(GL_TEXTURE_CUBE_MAP_POSITIVE_X + slot, static_cast<GLint>(k), 0, 0, n, n,
                            img.channels == 4 ? GL_RGBA : GL_RGB, GL_FLOAT, img.row(cubeFaceOfGlSlot(slot) * n));
        }
    }
    const bool mips = levels.size() > 1;
    glTexParameteri(GL_TEXTURE_CUBE_MAP, GL_TEXTURE_MIN_FILTER,
                    nearest ? GL_NEAREST : mips ? GL_LINEAR_MIPMAP_LINEAR : GL_LINEAR);
    glTexParameteri(GL_TEXTURE_CUBE_MAP, GL_TEXTURE_MAG_FILTER, nearest ? GL_NEAREST : GL_LINEAR);
    glTexParameteri(GL_TEXTURE_CUBE_MAP, GL_TEXTURE_BASE_LEVEL, 0);
    glTexParameteri(GL_TEXTURE_CUBE_MAP, GL_TEXTURE_MAX_LEVEL, static_cast<GLint>(levels.size()) - 1);
    for (GLenum w : {GL_TEXTURE_WRAP_S, GL_TEXTURE_WRAP_T, GL_TEXTURE_WRAP_R})
        glTexParameteri(GL_TEXTURE_CUBE_MAP, w, GL_CLAMP_TO_EDGE);
    return tex;
}

GLuint uploadTexture2D(const Image& img, bool mipmaps, bool repeat) {
    GLuint tex = 0;
    glGenTextures(1, &tex);
    glBindTexture(GL_TEXTURE_2D, tex);
    int levels = 1;
    if (mipmaps)
        for (int s = std::max(img.width, img.height); s > 1; s /= 2) ++levels;
    const GLenum fmt = img.channels == 4 ? GL_RGBA : img.channels == 2 ? GL_RG : GL_RGB;
    const GLenum ifmt = img.channels == 4 ? GL_RGBA32F : img.channels == 2 ? GL_RG32F : GL_RGB32F;
    glTexStorage2D(GL_TEXTURE_2D, levels, ifmt, img.width, img.height);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 4);
    glTexSubImage2D(GL_TEXTURE_2D, 0, 0, 0, img.width, img.height, fmt, GL_FLOAT, img.pixels.data());
    if (mipmaps) glGenerateMipmap(GL_TEXTURE_2D);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, mipmaps ? GL_LINEAR_MIPMAP_LINEAR : GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    const GLint wrap = repeat ? GL_REPEAT : GL_CLAMP_TO_EDGE;
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, wrap);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, wrap);
    return tex;
}

}  // namespace ibl::gl::detail
