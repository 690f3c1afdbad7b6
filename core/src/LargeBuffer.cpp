#include <terracast/core/LargeBuffer.h>

#include <algorithm>
#include <cstdint>

#include <sys/mman.h>
#include <tbb/parallel_for.h>

namespace terracast::detail {

void prepareLargeBuffer(void* data, std::size_t bytes) {
    constexpr std::uintptr_t kPage = 4096, kHuge = std::uintptr_t(2) << 20;
    const std::uintptr_t from = reinterpret_cast<std::uintptr_t>(data);
    const std::uintptr_t begin = (from + kPage - 1) & ~(kPage - 1);
    const std::uintptr_t end = (from + bytes) & ~(kPage - 1);
    if (end < begin + 16 * kPage) return;  // not worth a system call
    if (bytes >= 2 * kHuge) {
        const std::uintptr_t hugeBegin = (from + kHuge - 1) & ~(kHuge - 1);
        const std::uintptr_t hugeEnd = (from + bytes) & ~(kHuge - 1);
        if (hugeEnd > hugeBegin)
            ::madvise(reinterpret_cast<void*>(hugeBegin), hugeEnd - hugeBegin, MADV_HUGEPAGE);
    }
#ifdef MADV_POPULATE_WRITE
    // Faulting pages in is the kernel's (and a virtual machine's host's) work: in
    // one call it is several times cheaper than a fault per page (on the 2-core
    // virtual machines here, 0.8 against 8.7 µs per 4 KiB page), and in pieces it
    // scales with cores where one thread's writes would take each fault in turn.
    // Linux 5.14 and later; an older kernel refuses the advice and the writes fault.
    // The whole buffer's pages, not only the huge ones: a buffer's two ends outside
    // them are up to 2 MiB each.
    constexpr std::uintptr_t kPiece = 32 * kHuge;
    const std::size_t pieces = (end - begin + kPiece - 1) / kPiece;
    auto populate = [&](std::size_t k) {
        const std::uintptr_t a = begin + k * kPiece, b = std::min(a + kPiece, end);
        ::madvise(reinterpret_cast<void*>(a), b - a, MADV_POPULATE_WRITE);
    };
    if (pieces == 1)
        populate(0);
    else
        tbb::parallel_for(std::size_t(0), pieces, populate);
#endif
}

}  // namespace terracast::detail
