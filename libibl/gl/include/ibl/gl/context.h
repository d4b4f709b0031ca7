// An offscreen OpenGL 4.5 core context (OSMesa; llvmpipe on the project's
// machines). Renders go to the front end's own framebuffers; the context's
// default buffer is a 1 x 1 placeholder.
//
// GL errors are never silent: the context enables KHR_debug output with a
// callback that records every message of type error (and high severity),
// and checkErrors(pass) turns them, and glGetError, into an ibl::Error
// naming the pass. Every pass of the renderer calls it.
#pragma once
#include <memory>
#include <string>
#include <vector>

#include "ibl/error.h"

namespace ibl::gl {

class Context {
public:
    // Creates the context and makes it current on the calling thread.
    static Result<std::unique_ptr<Context>> create();
    ~Context();
    Context(const Context&) = delete;
    Context& operator=(const Context&) = delete;

    const std::string& renderer() const { return renderer_; }  // GL_RENDERER, e.g. "llvmpipe (LLVM 15.0.6, 256 bits)"
    const std::string& version() const { return version_; }    // GL_VERSION
    // An error naming `pass` when GL reported one since the last call.
    Status checkErrors(const char* pass);
    // Every debug message of type error seen so far (for tests).
    const std::vector<std::string>& errorLog() const { return errorLog_; }
    void clearErrorLog() { errorLog_.clear(); }

    struct Impl;

private:
    Context() = default;
    std::unique_ptr<Impl> impl_;
    std::string renderer_, version_;
    std::vector<std::string> errorLog_;
    std::vector<std::string> pending_;
    friend struct Impl;
};

}  // namespace ibl::gl
