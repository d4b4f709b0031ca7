// The GL tests' one context (OSMesa, llvmpipe), shared by every GL test
// file of the binary: made on first use, current on the test thread.
#pragma once
#include <gtest/gtest.h>

#include <memory>

#include "ibl/gl/context.h"
#include "ibl/gl/renderer.h"

namespace ibl::test {

inline gl::Context& glContext() {
    static std::unique_ptr<gl::Context> ctx = [] {
        auto c = gl::Context::create();
        if (!c) ADD_FAILURE() << c.error().message;
        return c ? std::move(c.value()) : nullptr;
    }();
    return *ctx;
}

// Creates a renderer and draws one frame; a failure is a test failure
// (and an empty frame). passes: the renderer's passes, when wanted.
inline gl::Frame renderFrame(const gl::RenderSetup& rs, const scene::Products& products,
                             std::vector<gl::DrawItem> items, std::vector<std::string>* passes = nullptr) {
    auto r = gl::Renderer::create(glContext(), rs, products, std::move(items));
    if (!r) {
        ADD_FAILURE() << r.error().message;
        return {};
    }
    auto f = r.value()->render();
    if (!f) {
        ADD_FAILURE() << f.error().message;
        return {};
    }
    if (passes) *passes = r.value()->passes();
    return std::move(f.value());
}

}  // namespace ibl::test
