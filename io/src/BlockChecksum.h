#pragma once
// Checksums of a cache file's body, one per block, so that damage anywhere in it
// (random bytes, a partial copy) is found before any sample is used. XXH3-64
// (xxHash, libxxhash): at memory speed, and the blocks are hashed in parallel.

#include <cstddef>
#include <cstdint>
#include <vector>

namespace terracast::io::detail {

/// Bytes per checksummed block (the last block of a body may be shorter).
inline constexpr std::uint64_t kChecksumBlockBytes = std::uint64_t(1) << 20;

/// XXH3-64 of `bytes` bytes.
std::uint64_t hash64(const void* data, std::size_t bytes);

/// How many blocks a body of `bytes` bytes has.
inline std::uint64_t checksumBlockCount(std::uint64_t bytes) {
    return (bytes + kChecksumBlockBytes - 1) / kChecksumBlockBytes;
}

/// The checksum of every block of `data` (all cores).
std::vector<std::uint64_t> blockChecksums(const unsigned char* data, std::uint64_t bytes);

/// Whether every block of `data` has its checksum in `sums`
/// (checksumBlockCount(bytes) entries), checked on all cores.
bool blocksMatch(const unsigned char* data, std::uint64_t bytes, const std::uint64_t* sums);

}  // namespace terracast::io::detail
