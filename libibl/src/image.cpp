// Image allocation (image.h).
#include "ibl/image.h"

#include "huge_pages.h"

#include <sys/mman.h>

#include <algorithm>
#include <cstdint>

namespace ibl {

void detail::adviseHugePages(const void* p, std::size_t bytes) {
    constexpr std::uintptr_t kHuge = std::uintptr_t(2) << 20;
    const auto begin = (reinterpret_cast<std::uintptr_t>(p) + kHuge - 1) & ~(kHuge - 1);
    const auto end = (reinterpret_cast<std::uintptr_t>(p) + bytes) & ~(kHuge - 1);
    if (end > begin) ::madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);  // a hint only
}

namespace {
// Reserves w x h x c floats as a fresh mapping with the huge-page hint.
void reserveHuge(PixelBuffer& pixels, std::size_t n) {
    pixels.clear();
    pixels.shrink_to_fit();
    pixels.reserve(n);  // large: a fresh, untouched mmap
    detail::adviseHugePages(pixels.data(), n * sizeof(float));
}
}  // namespace

void Image::allocate(int w, int h, int c, float fill) {
    allocateForOverwrite(w, h, c);
    std::fill(pixels.begin(), pixels.end(), fill);
}

void Image::allocateForOverwrite(int w, int h, int c) {
    width = w;
    height = h;
    channels = c;
    const std::size_t n = static_cast<std::size_t>(w) * h * c;
    reserveHuge(pixels, n);
    pixels.resize(n);  // default-initialised: nothing written, no page touched
}

}  // namespace ibl
