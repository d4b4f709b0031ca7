// Private: colour-space conversion through OpenColorIO for image I/O.
//
// The active configuration is $OCIO when that variable is set, else a small
// configuration built in code (OpenColorIO 2.1 has no built-in configs; see
// color.cpp for its colour spaces). It is created once and never changes: a
// process-wide cache of an immutable object, not mutable global state.
//
// Names are looked up by OpenColorIO, so they are case-insensitive and may
// be aliases or roles ("scene_linear").
#pragma once
#include <cstddef>
#include <memory>
#include <string>

#include "ibl/error.h"

namespace ibl::detail {

// "sRGB, Linear Rec.709, ..." for messages.
std::string colorspaceNameList();
// The name of the scene-linear space images are held in (the built-in
// config: "Linear Rec.709"; $OCIO: its scene_linear role).
std::string sceneLinearColorspace();

// A CPU conversion from one named colour space to another. Cheap to copy;
// apply() is thread-safe.
class ColorTransform {
public:
    // Error message: "unknown colour space 'x' (known: ...)"; no file name.
    static Result<ColorTransform> create(const std::string& from, const std::string& to);

    // Converts interleaved pixels in place. channels is 3 or 4; alpha is
    // never changed. Splits large buffers across threads.
    void apply(float* pixels, std::size_t pixelCount, int channels) const;
    bool isIdentity() const;

    struct Impl;

private:
    explicit ColorTransform(std::shared_ptr<const Impl> impl) : impl_(std::move(impl)) {}
    std::shared_ptr<const Impl> impl_;
};

}  // namespace ibl::detail
