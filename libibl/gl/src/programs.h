// Private: GLSL programs assembled from the embedded shader files, and GL
// object uploads shared by the renderer and the diagnostics.
#pragma once
#include <string>
#include <vector>

#include "gl_api.h"
#include "ibl/error.h"
#include "ibl/image.h"

namespace ibl::gl::detail {

// The source of an embedded shader file (libibl/gl/shaders/NAME), or null.
const char* shaderSource(const std::string& name);

// A linked program; its uniforms by name (-1 when absent or unused).
struct Program {
    GLuint id = 0;
    GLint uniform(const char* name) const { return glGetUniformLocation(id, name); }
};

// Compiles and links: each stage is the concatenation of the named files;
// `defines` ("#define X\n" lines) go right after the #version line of
// both stages.
// Errors carry the compiler's log (one line) and the file names.
Result<Program> buildProgram(const std::vector<std::string>& vertexFiles, const std::vector<std::string>& fragmentFiles,
                             const std::string& defines = {});
Result<Program> buildComputeProgram(const std::vector<std::string>& files);

// Cube texture from vstrip images (level k = mip k; 3 or 4 channels),
// faces uploaded with our +Z and -Z swapped (CONVENTIONS.md, common.glsl).
GLuint uploadCube(const std::vector<const Image*>& levels, bool nearest);
// 2D texture of an image stored top row first (row 0 at t = 0), RGB or RGBA float.
GLuint uploadTexture2D(const Image& img, bool mipmaps, bool repeat);

}  // namespace ibl::gl::detail
