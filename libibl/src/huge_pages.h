// Private: the huge-page hint for large fresh allocations (image.cpp; the
// area average's records, convert_area.cpp). A fresh mapping faults one
// page at a time; on the project's VM a 4 KiB fault costs ~1 us, so 100 MB
// touched costs ~25 ms, and 2 MiB pages cut the faults 512-fold.
#pragma once
#include <cstddef>

namespace ibl::detail {

// Hints the kernel to back the whole 2 MiB pages inside [p, p + bytes) with
// huge pages (madvise MADV_HUGEPAGE; a hint only, ignored where unsupported).
void adviseHugePages(const void* p, std::size_t bytes);

}  // namespace ibl::detail
