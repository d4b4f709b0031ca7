// Run-time loading of OSMesa and the GL entry points (gl_api.h).
#include "gl_api.h"

#include <dlfcn.h>

#include <mutex>

namespace ibl::gl {
namespace {

struct Entry {
    const char* name;
    void** slot;
};

template <class F>
Entry entry(const char* name, F& pointer) {
    return {name, reinterpret_cast<void**>(&pointer)};
}

Status loadOnce() {
    // The soname of Debian 12's libosmesa6 (libOSMesa.so.8); the unversioned
    // name comes with the -dev package only.
    void* lib = nullptr;
    std::string tried;
    for (const char* name : {"libOSMesa.so.8", "libOSMesa.so"}) {
        lib = dlopen(name, RTLD_NOW | RTLD_LOCAL);
        if (lib) break;
        const char* e = dlerror();
        tried += std::string(tried.empty() ? "" : "; ") + (e ? e : name);
    }
    if (!lib) return makeError("OpenGL: cannot load OSMesa (Debian package libosmesa6): " + tried);
    const Entry osmesa[] = {
        entry("OSMesaCreateContextAttribs", OSMesaCreateContextAttribs),
        entry("OSMesaMakeCurrent", OSMesaMakeCurrent),
        entry("OSMesaDestroyContext", OSMesaDestroyContext),
        entry("OSMesaGetProcAddress", OSMesaGetProcAddress),
    };
    for (const Entry& e : osmesa) {
        *e.slot = dlsym(lib, e.name);
        if (!*e.slot) return makeError(std::string("OpenGL: OSMesa has no ") + e.name);
    }
    const Entry gl[] = {
        entry("glActiveTexture", glActiveTexture),
        entry("glAttachShader", glAttachShader),
        entry("glBindBuffer", glBindBuffer),
        entry("glBindBufferBase", glBindBufferBase),
        entry("glBindFramebuffer", glBindFramebuffer),
        entry("glBindRenderbuffer", glBindRenderbuffer),
        entry("glBindTexture", glBindTexture),
        entry("glBindVertexArray", glBindVertexArray),
        entry("glBlendFunc", glBlendFunc),
        entry("glBlendFuncSeparate", glBlendFuncSeparate),
        entry("glBlendFunci", glBlendFunci),
        entry("glBufferData", glBufferData),
        entry("glCheckFramebufferStatus", glCheckFramebufferStatus),
        entry("glClear", glClear),
        entry("glClearBufferfv", glClearBufferfv),
        entry("glClearColor", glClearColor),
        entry("glClearDepth", glClearDepth),
        entry("glClearStencil", glClearStencil),
        entry("glColorMask", glColorMask),
        entry("glCompileShader", glCompileShader),
        entry("glCreateProgram", glCreateProgram),
        entry("glCreateShader", glCreateShader),
        entry("glCullFace", glCullFace),
        entry("glDebugMessageCallback", glDebugMessageCallback),
        entry("glDebugMessageControl", glDebugMessageControl),
        entry("glDeleteBuffers", glDeleteBuffers),
        entry("glDeleteFramebuffers", glDeleteFramebuffers),
        entry("glDeleteProgram", glDeleteProgram),
        entry("glDeleteRenderbuffers", glDeleteRenderbuffers),
        entry("glDeleteShader", glDeleteShader),
        entry("glDeleteTextures", glDeleteTextures),
        entry("glDeleteVertexArrays", glDeleteVertexArrays),
        entry("glDepthFunc", glDepthFunc),
        entry("glDepthMask", glDepthMask),
        entry("glDisable", glDisable),
        entry("glDispatchCompute", glDispatchCompute),
        entry("glDrawArrays", glDrawArrays),
        entry("glDrawBuffers", glDrawBuffers),
        entry("glDrawElements", glDrawElements),
        entry("glEnable", glEnable),
        entry("glEnableVertexAttribArray", glEnableVertexAttribArray),
        entry("glFinish", glFinish),
        entry("glFramebufferRenderbuffer", glFramebufferRenderbuffer),
        entry("glFramebufferTexture2D", glFramebufferTexture2D),
        entry("glGenBuffers", glGenBuffers),
        entry("glGenFramebuffers", glGenFramebuffers),
        entry("glGenRenderbuffers", glGenRenderbuffers),
        entry("glGenTextures", glGenTextures),
        entry("glGenVertexArrays", glGenVertexArrays),
        entry("glGenerateMipmap", glGenerateMipmap),
        entry("glGetBufferSubData", glGetBufferSubData),
        entry("glGetError", glGetError),
        entry("glGetIntegerv", glGetIntegerv),
        entry("glGetProgramInfoLog", glGetProgramInfoLog),
        entry("glGetProgramiv", glGetProgramiv),
        entry("glGetShaderInfoLog", glGetShaderInfoLog),
        entry("glGetShaderiv", glGetShaderiv),
        entry("glGetString", glGetString),
        entry("glGetUniformLocation", glGetUniformLocation),
        entry("glLinkProgram", glLinkProgram),
        entry("glMemoryBarrier", glMemoryBarrier),
        entry("glPixelStorei", glPixelStorei),
        entry("glPolygonMode", glPolygonMode),
        entry("glReadBuffer", glReadBuffer),
        entry("glReadPixels", glReadPixels),
        entry("glRenderbufferStorage", glRenderbufferStorage),
        entry("glShaderSource", glShaderSource),
        entry("glStencilFunc", glStencilFunc),
        entry("glStencilMask", glStencilMask),
        entry("glStencilOp", glStencilOp),
        entry("glStencilOpSeparate", glStencilOpSeparate),
        entry("glTexParameteri", glTexParameteri),
        entry("glTexStorage2D", glTexStorage2D),
        entry("glTexSubImage2D", glTexSubImage2D),
        entry("glUniform1f", glUniform1f),
        entry("glUniform1i", glUniform1i),
        entry("glUniform1iv", glUniform1iv),
        entry("glUniform2f", glUniform2f),
        entry("glUniform2fv", glUniform2fv),
        entry("glUniform3f", glUniform3f),
        entry("glUniform3fv", glUniform3fv),
        entry("glUniform4f", glUniform4f),
        entry("glUniform4fv", glUniform4fv),
        entry("glUniformMatrix3fv", glUniformMatrix3fv),
        entry("glUniformMatrix4fv", glUniformMatrix4fv),
        entry("glUseProgram", glUseProgram),
        entry("glVertexAttribPointer", glVertexAttribPointer),
        entry("glViewport", glViewport),
    };
    for (const Entry& e : gl) {
        *e.slot = reinterpret_cast<void*>(OSMesaGetProcAddress(e.name));
        if (!*e.slot) *e.slot = dlsym(lib, e.name);
        if (!*e.slot) return makeError(std::string("OpenGL: OSMesa has no entry point ") + e.name);
    }
    return okStatus();
}

}  // namespace

Status loadGl() {
    static std::once_flag once;
    static Status status = okStatus();
    std::call_once(once, [] { status = loadOnce(); });
    return status;
}

}  // namespace ibl::gl
