// Private: the GL API of the front end, loaded at run time.
//
// libOSMesa pulls in LLVM (libLLVM-15, ~100 MB): linked into the `ibl`
// binary it cost every subcommand ~0.1 s of start-up (`ibl --help` 0.56-0.58 s
// linked, 0.45-0.52 s without, on the project VM: the loader relocating
// it). So ibl::gl does not link it: loadGl() opens libOSMesa with dlopen on
// the first Context::create and fills the function pointers below through
// OSMesaGetProcAddress. Inside namespace ibl::gl the names glFoo are these
// pointers (they hide the global prototypes, which only give their types),
// so the renderer's code reads as plain GL. Add a function here and in the
// table of gl_api.cpp when the renderer needs a new one.
#pragma once
#define GL_GLEXT_PROTOTYPES 1
#include <GL/osmesa.h>
#include <GL/gl.h>
#include <GL/glext.h>

#include <string>

#include "ibl/error.h"

namespace ibl::gl {

inline decltype(&::OSMesaCreateContextAttribs) OSMesaCreateContextAttribs = nullptr;
inline decltype(&::OSMesaMakeCurrent) OSMesaMakeCurrent = nullptr;
inline decltype(&::OSMesaDestroyContext) OSMesaDestroyContext = nullptr;
inline decltype(&::OSMesaGetProcAddress) OSMesaGetProcAddress = nullptr;

inline decltype(&::glActiveTexture) glActiveTexture = nullptr;
inline decltype(&::glAttachShader) glAttachShader = nullptr;
inline decltype(&::glBindBuffer) glBindBuffer = nullptr;
inline decltype(&::glBindBufferBase) glBindBufferBase = nullptr;
inline decltype(&::glBindFramebuffer) glBindFramebuffer = nullptr;
inline decltype(&::glBindRenderbuffer) glBindRenderbuffer = nullptr;
inline decltype(&::glBindTexture) glBindTexture = nullptr;
inline decltype(&::glBindVertexArray) glBindVertexArray = nullptr;
inline decltype(&::glBlendFunc) glBlendFunc = nullptr;
inline decltype(&::glBlendFuncSeparate) glBlendFuncSeparate = nullptr;
inline decltype(&::glBlendFunci) glBlendFunci = nullptr;
inline decltype(&::glBufferData) glBufferData = nullptr;
inline decltype(&::glCheckFramebufferStatus) glCheckFramebufferStatus = nullptr;
inline decltype(&::glClear) glClear = nullptr;
inline decltype(&::glClearBufferfv) glClearBufferfv = nullptr;
inline decltype(&::glClearColor) glClearColor = nullptr;
inline decltype(&::glClearDepth) glClearDepth = nullptr;
inline decltype(&::glClearStencil) glClearStencil = nullptr;
inline decltype(&::glColorMask) glColorMask = nullptr;
inline decltype(&::glCompileShader) glCompileShader = nullptr;
inline decltype(&::glCreateProgram) glCreateProgram = nullptr;
inline decltype(&::glCreateShader) glCreateShader = nullptr;
inline decltype(&::glCullFace) glCullFace = nullptr;
inline decltype(&::glDebugMessageCallback) glDebugMessageCallback = nullptr;
inline decltype(&::glDebugMessageControl) glDebugMessageControl = nullptr;
inline decltype(&::glDeleteBuffers) glDeleteBuffers = nullptr;
inline decltype(&::glDeleteFramebuffers) glDeleteFramebuffers = nullptr;
inline decltype(&::glDeleteProgram) glDeleteProgram = nullptr;
inline decltype(&::glDeleteRenderbuffers) glDeleteRenderbuffers = nullptr;
inline decltype(&::glDeleteShader) glDeleteShader = nullptr;
inline decltype(&::glDeleteTextures) glDeleteTextures = nullptr;
inline decltype(&::glDeleteVertexArrays) glDeleteVertexArrays = nullptr;
inline decltype(&::glDepthFunc) glDepthFunc = nullptr;
inline decltype(&::glDepthMask) glDepthMask = nullptr;
inline decltype(&::glDisable) glDisable = nullptr;
inline decltype(&::glDispatchCompute) glDispatchCompute = nullptr;
inline decltype(&::glDrawArrays) glDrawArrays = nullptr;
inline decltype(&::glDrawBuffers) glDrawBuffers = nullptr;
inline decltype(&::glDrawElements) glDrawElements = nullptr;
inline decltype(&::glEnable) glEnable = nullptr;
inline decltype(&::glEnableVertexAttribArray) glEnableVertexAttribArray = nullptr;
inline decltype(&::glFinish) glFinish = nullptr;
inline decltype(&::glFramebufferRenderbuffer) glFramebufferRenderbuffer = nullptr;
inline decltype(&::glFramebufferTexture2D) glFramebufferTexture2D = nullptr;
inline decltype(&::glGenBuffers) glGenBuffers = nullptr;
inline decltype(&::glGenFramebuffers) glGenFramebuffers = nullptr;
inline decltype(&::glGenRenderbuffers) glGenRenderbuffers = nullptr;
inline decltype(&::glGenTextures) glGenTextures = nullptr;
inline decltype(&::glGenVertexArrays) glGenVertexArrays = nullptr;
inline decltype(&::glGenerateMipmap) glGenerateMipmap = nullptr;
inline decltype(&::glGetBufferSubData) glGetBufferSubData = nullptr;
inline decltype(&::glGetError) glGetError = nullptr;
inline decltype(&::glGetIntegerv) glGetIntegerv = nullptr;
inline decltype(&::glGetProgramInfoLog) glGetProgramInfoLog = nullptr;
inline decltype(&::glGetProgramiv) glGetProgramiv = nullptr;
inline decltype(&::glGetShaderInfoLog) glGetShaderInfoLog = nullptr;
inline decltype(&::glGetShaderiv) glGetShaderiv = nullptr;
inline decltype(&::glGetString) glGetString = nullptr;
inline decltype(&::glGetUniformLocation) glGetUniformLocation = nullptr;
inline decltype(&::glLinkProgram) glLinkProgram = nullptr;
inline decltype(&::glMemoryBarrier) glMemoryBarrier = nullptr;
inline decltype(&::glPixelStorei) glPixelStorei = nullptr;
inline decltype(&::glPolygonMode) glPolygonMode = nullptr;
inline decltype(&::glReadBuffer) glReadBuffer = nullptr;
inline decltype(&::glReadPixels) glReadPixels = nullptr;
inline decltype(&::glRenderbufferStorage) glRenderbufferStorage = nullptr;
inline decltype(&::glShaderSource) glShaderSource = nullptr;
inline decltype(&::glStencilFunc) glStencilFunc = nullptr;
inline decltype(&::glStencilMask) glStencilMask = nullptr;
inline decltype(&::glStencilOp) glStencilOp = nullptr;
inline decltype(&::glStencilOpSeparate) glStencilOpSeparate = nullptr;
inline decltype(&::glTexParameteri) glTexParameteri = nullptr;
inline decltype(&::glTexStorage2D) glTexStorage2D = nullptr;
inline decltype(&::glTexSubImage2D) glTexSubImage2D = nullptr;
inline decltype(&::glUniform1f) glUniform1f = nullptr;
inline decltype(&::glUniform1i) glUniform1i = nullptr;
inline decltype(&::glUniform1iv) glUniform1iv = nullptr;
inline decltype(&::glUniform2f) glUniform2f = nullptr;
inline decltype(&::glUniform2fv) glUniform2fv = nullptr;
inline decltype(&::glUniform3f) glUniform3f = nullptr;
inline decltype(&::glUniform3fv) glUniform3fv = nullptr;
inline decltype(&::glUniform4f) glUniform4f = nullptr;
inline decltype(&::glUniform4fv) glUniform4fv = nullptr;
inline decltype(&::glUniformMatrix3fv) glUniformMatrix3fv = nullptr;
inline decltype(&::glUniformMatrix4fv) glUniformMatrix4fv = nullptr;
inline decltype(&::glUseProgram) glUseProgram = nullptr;
inline decltype(&::glVertexAttribPointer) glVertexAttribPointer = nullptr;
inline decltype(&::glViewport) glViewport = nullptr;

// Opens libOSMesa (once; thread-safe) and resolves every pointer above.
// Errors name the library or the missing entry point.
Status loadGl();

}  // namespace ibl::gl
