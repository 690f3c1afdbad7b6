#include "BlockChecksum.h"

#include <algorithm>
#include <atomic>

#include <tbb/parallel_for.h>
#include <xxhash.h>

namespace terracast::io::detail {

std::uint64_t hash64(const void* data, std::size_t bytes) { return XXH3_64bits(data, bytes); }

namespace {
std::size_t blockBytes(std::uint64_t total, std::uint64_t block) {
    return std::size_t(std::min(kChecksumBlockBytes, total - block * kChecksumBlockBytes));
}
}  // namespace

std::vector<std::uint64_t> blockChecksums(const unsigned char* data, std::uint64_t bytes) {
    std::vector<std::uint64_t> sums(checksumBlockCount(bytes));
    tbb::parallel_for(std::size_t(0), sums.size(), [&](std::size_t b) {
        sums[b] = hash64(data + b * kChecksumBlockBytes, blockBytes(bytes, b));
    });
    return sums;
}

bool blocksMatch(const unsigned char* data, std::uint64_t bytes, const std::uint64_t* sums) {
    std::atomic<bool> ok{true};
    tbb::parallel_for(std::size_t(0), std::size_t(checksumBlockCount(bytes)), [&](std::size_t b) {
        if (ok.load(std::memory_order_relaxed) &&
            hash64(data + b * kChecksumBlockBytes, blockBytes(bytes, b)) != sums[b])
            ok.store(false, std::memory_order_relaxed);
    });
    return ok.load();
}

}  // namespace terracast::io::detail
