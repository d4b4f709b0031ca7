// Image: the float probe image of libibl.
//
// Memory layout: one contiguous std::vector<float>, row-major, top row first
// (row j = 0 is v = 0, the top of the image), pixels interleaved: the
// channel c of pixel (i, j) is at index (j * width + i) * channels + c.
// channels is 3 (RGB) or 4 (RGB + alpha). Interleaved RGB keeps the three
// values a bilinear tap needs in one cache line, which is what resampling
// and filtering read; rows are contiguous so work splits by rows across
// threads without false sharing.
#pragma once
#include <cstddef>
#include <map>
#include <string>
#include <vector>

namespace ibl {

struct Image {
    int width = 0;
    int height = 0;
    int channels = 3;  // 3 = RGB, 4 = RGBA
    std::vector<float> pixels;

    Image() = default;
    // Large images ask the kernel for transparent huge pages before the
    // first touch (a 4 KB page fault costs ~20 us on the project's VMs: the
    // first touch of a 100 MB image took 0.5 s with 4 KB pages, 0.03 s with
    // 2 MB pages).
    Image(int w, int h, int c = 3, float fill = 0.0f) { allocate(w, h, c, fill); }
    void allocate(int w, int h, int c, float fill = 0.0f);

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

}  // namespace ibl
