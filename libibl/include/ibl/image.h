// Image: the float probe image of libibl.
//
// Memory layout: one contiguous float vector (PixelBuffer), row-major, top row first
// (row j = 0 is v = 0, the top of the image), pixels interleaved: the
// channel c of pixel (i, j) is at index (j * width + i) * channels + c.
// channels is 3 (RGB) or 4 (RGB + alpha). Interleaved RGB keeps the three
// values a bilinear tap needs in one cache line, which is what resampling
// and filtering read; rows are contiguous so work splits by rows across
// threads without false sharing.
#pragma once
#include <cstddef>
#include <map>
#include <memory>
#include <new>
#include <string>
#include <utility>
#include <vector>

namespace ibl {

// An allocator whose value-less construct() default-initialises: resize(n)
// of a float vector leaves the new elements unwritten (no zero fill, so no
// page is touched before the data are written); resize(n, x) still fills.
template <class T>
struct DefaultInitAllocator : std::allocator<T> {
    using std::allocator<T>::allocator;
    template <class U>
    struct rebind {
        using other = DefaultInitAllocator<U>;
    };
    template <class U>
    void construct(U* p) noexcept {
        ::new (static_cast<void*>(p)) U;
    }
    template <class U, class... Args>
    void construct(U* p, Args&&... args) {
        ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
    }
};
using PixelBuffer = std::vector<float, DefaultInitAllocator<float>>;

struct Image {
    int width = 0;
    int height = 0;
    int channels = 3;  // 3 = RGB, 4 = RGBA
    PixelBuffer pixels;

    Image() = default;
    // Large images ask the kernel for transparent huge pages before the
    // first touch (a 4 KB page fault costs ~20 us on the project's VMs: the
    // first touch of a 100 MB image took 0.5 s with 4 KB pages, 0.03 s with
    // 2 MB pages).
    Image(int w, int h, int c = 3, float fill = 0.0f) { allocate(w, h, c, fill); }
    void allocate(int w, int h, int c, float fill = 0.0f);
    // The same without the fill: the values are indeterminate until written
    // (for buffers a reader or a kernel overwrites entirely).
    void allocateForOverwrite(int w, int h, int c);

    bool empty() const { return width <= 0 || height <= 0; }
    bool hasAlpha() const { return channels == 4; }
    std::size_t pixelCount() const { return static_cast<std::size_t>(width) * height; }
    std::size_t index(int i, int j) const {
        return (static_cast<std::size_t>(j) * width + i) * channels;
    }
    float* at(int i, int j) { return pixels.data() + index(i, j); }
    const float* at(int i, int j) const { return pixels.data() + index(i, j); }
    float* row(int j) { return at(0, j); }
    const float* row(int j) const { return at(0, j); }
};

// Free-form string metadata carried from reading to writing (source file,
// layout, command line...). Keys use the "ibl:" prefix when they are ours.
using Metadata = std::map<std::string, std::string>;

// A line of text to draw into an image: its anchor (x, the baseline y) in
// pixels, its height in pixels and its horizontal alignment on x. ibl::core
// says where text goes; ibl::io draws it (drawLabels, io.h: it needs fonts).
struct TextLabel {
    enum class Align { left, center, right };
    int x = 0, y = 0;
    std::string text;
    int size = 13;
    Align align = Align::left;
};

}  // namespace ibl
