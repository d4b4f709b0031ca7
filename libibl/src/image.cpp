// Image allocation (image.h).
#include "ibl/image.h"

#include <sys/mman.h>

#include <cstdint>

namespace ibl {

void Image::allocate(int w, int h, int c, float fill) {
    width = w;
    height = h;
    channels = c;
    const std::size_t n = static_cast<std::size_t>(w) * h * c;
    pixels.clear();
    pixels.shrink_to_fit();
    pixels.reserve(n);  // large: a fresh, untouched mmap
    constexpr std::uintptr_t kHuge = std::uintptr_t(2) << 20;
    const auto begin = (reinterpret_cast<std::uintptr_t>(pixels.data()) + kHuge - 1) & ~(kHuge - 1);
    const auto end = reinterpret_cast<std::uintptr_t>(pixels.data() + n) & ~(kHuge - 1);
    if (end > begin) ::madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);  // a hint only
    pixels.resize(n, fill);
}

}  // namespace ibl
