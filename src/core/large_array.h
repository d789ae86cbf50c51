// Uninitialised arrays of tens of megabytes (per-voxel maps) in transparent huge pages where
// the kernel gives them on request (its "madvise" mode, as on these machines). Writing a
// fresh 4 KiB page costs a fault each, and on a virtual machine those faults cost more
// than computing what goes in them: the normal map of a 512 x 512 x 200 volume took 377 ms
// in 4 KiB pages and 100 ms in 2 MiB ones (bench/render_bench, BM_NormalMap).
#pragma once

#include <cstddef>
#include <cstdlib>
#include <memory>

namespace cbr {

struct FreeDeleter {
    void operator()(void* p) const { std::free(p); }
};

template <class T>
using LargeArray = std::unique_ptr<T[], FreeDeleter>;

// `bytes` rounded up to whole 2 MiB pages, aligned to them, advised as huge pages; throws
// std::bad_alloc when there is no memory.
void* allocateLarge(std::size_t bytes);

template <class T>
LargeArray<T> largeArray(std::size_t count) {
    return LargeArray<T>(static_cast<T*>(allocateLarge(count * sizeof(T))));
}

}  // namespace cbr
