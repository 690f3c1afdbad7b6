#include <terracast/core/LargeBuffer.h>

#include <algorithm>
#include <cstdint>

#include <sys/mman.h>
#include <tbb/parallel_for.h>

namespace terracast::detail {

void prepareLargeBuffer(void* data, std::size_t bytes) {
    constexpr std::uintptr_t kHuge = std::uintptr_t(2) << 20;
    if (bytes < 2 * kHuge) return;  // not worth a system call
    const std::uintptr_t begin = (reinterpret_cast<std::uintptr_t>(data) + kHuge - 1) & ~(kHuge - 1);
    const std::uintptr_t end = (reinterpret_cast<std::uintptr_t>(data) + bytes) & ~(kHuge - 1);
    if (end <= begin) return;
    ::madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);
#ifdef MADV_POPULATE_WRITE
    // Faulting pages in is the kernel's (and a virtual machine's host's) work, and
    // it scales with cores where one thread's writes would take each fault in turn.
    // Linux 5.14 and later; an older kernel refuses the advice and the writes fault.
    constexpr std::uintptr_t kPiece = 32 * kHuge;
    const std::size_t pieces = (end - begin + kPiece - 1) / kPiece;
    tbb::parallel_for(std::size_t(0), pieces, [&](std::size_t k) {
        const std::uintptr_t from = begin + k * kPiece, to = std::min(from + kPiece, end);
        ::madvise(reinterpret_cast<void*>(from), to - from, MADV_POPULATE_WRITE);
    });
#endif
}

}  // namespace terracast::detail
