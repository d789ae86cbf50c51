#include "core/large_array.h"

#include <new>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace cbr {

void* allocateLarge(std::size_t bytes) {
    constexpr std::size_t kHugePage = std::size_t(2) << 20;
    bytes = (bytes / kHugePage + 1) * kHugePage;  // never 0, which aligned_alloc may refuse
    void* p = std::aligned_alloc(kHugePage, bytes);
    if (!p) throw std::bad_alloc();
#if defined(__linux__)
    madvise(p, bytes, MADV_HUGEPAGE);  // advice: without it (or refused) the pages are small, no worse
#endif
    return p;
}

}  // namespace cbr
