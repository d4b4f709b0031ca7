// OSMesa context and GL error reporting (context.h).
#include "ibl/gl/context.h"

#include <cstdio>
#include <string>

#include "gl_api.h"

namespace ibl::gl {

struct Context::Impl {
    OSMesaContext ctx = nullptr;
    unsigned char placeholder[4] = {0, 0, 0, 0};
    Context* owner = nullptr;

    static void GLAPIENTRY onDebug(GLenum source, GLenum type, GLuint id, GLenum severity, GLsizei length,
                                   const GLchar* message, const void* user) {
        (void)source;
        (void)id;
        (void)length;
        auto* self = static_cast<const Impl*>(user);
        if (type == GL_DEBUG_TYPE_ERROR || severity == GL_DEBUG_SEVERITY_HIGH) {
            std::string m = message ? message : "";
            for (char& c : m)
                if (c == '\n' || c == '\r') c = ' ';
            self->owner->pending_.push_back(m);
            self->owner->errorLog_.push_back(m);
        }
    }
};

Result<std::unique_ptr<Context>> Context::create() {
    if (Status s = loadGl(); !s) return s.error();
    std::unique_ptr<Context> c(new Context());
    c->impl_ = std::make_unique<Impl>();
    c->impl_->owner = c.get();
    const int attribs[] = {OSMESA_FORMAT,
                           OSMESA_RGBA,
                           OSMESA_DEPTH_BITS,
                           0,
                           OSMESA_STENCIL_BITS,
                           0,
                           OSMESA_PROFILE,
                           OSMESA_CORE_PROFILE,
                           OSMESA_CONTEXT_MAJOR_VERSION,
                           4,
                           OSMESA_CONTEXT_MINOR_VERSION,
                           5,
                           0};
    c->impl_->ctx = OSMesaCreateContextAttribs(attribs, nullptr);
    if (!c->impl_->ctx) return makeError("OpenGL: cannot create an OSMesa GL 4.5 core context");
    if (!OSMesaMakeCurrent(c->impl_->ctx, c->impl_->placeholder, GL_UNSIGNED_BYTE, 1, 1))
        return makeError("OpenGL: cannot make the OSMesa context current");
    const char* r = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
    const char* v = reinterpret_cast<const char*>(glGetString(GL_VERSION));
    c->renderer_ = r ? r : "unknown";
    c->version_ = v ? v : "unknown";
    glEnable(GL_DEBUG_OUTPUT);
    glEnable(GL_DEBUG_OUTPUT_SYNCHRONOUS);
    glDebugMessageCallback(&Impl::onDebug, c->impl_.get());
    glDebugMessageControl(GL_DONT_CARE, GL_DONT_CARE, GL_DONT_CARE, 0, nullptr, GL_TRUE);
    while (glGetError() != GL_NO_ERROR) {
    }
    return c;
}

Context::~Context() {
    if (impl_ && impl_->ctx) {
        glDebugMessageCallback(nullptr, nullptr);
        OSMesaDestroyContext(impl_->ctx);
    }
}

Status Context::checkErrors(const char* pass) {
    std::string msg;
    for (GLenum e; (e = glGetError()) != GL_NO_ERROR;) {
        char b[32];
        std::snprintf(b, sizeof b, "glGetError 0x%04x", e);
        msg += msg.empty() ? b : std::string("; ") + b;
    }
    for (const std::string& m : pending_) msg += msg.empty() ? m : "; " + m;
    pending_.clear();
    if (msg.empty()) return okStatus();
    return makeError(std::string("OpenGL error in ") + pass + ": " + msg);
}

}  // namespace ibl::gl
