#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include <terracast/core/Result.h>

namespace terracast::io {

/// 64-bit FNV-1a hash (http://www.isthe.com/chongo/tech/comp/fnv/), chainable via `seed`.
inline constexpr std::uint64_t kFnvOffsetBasis = 0xcbf29ce484222325ull;
std::uint64_t fnv1a64(const void* data, std::size_t bytes, std::uint64_t seed = kFnvOffsetBasis);
inline std::uint64_t fnv1a64(std::string_view text, std::uint64_t seed = kFnvOffsetBasis) {
    return fnv1a64(text.data(), text.size(), seed);
}

/// The identity of the files a dataset is made of, as a cache file records it.
struct SourceFingerprint {
    /// Canonical absolute paths, in the order given.
    std::vector<std::string> canonicalPaths;
    /// One line per source: "path<TAB>size bytes<TAB>mtime ns", then "GDAL <version>".
    /// Changes whenever a source is rewritten or touched, or GDAL is upgraded.
    std::string text;
};

/// Fingerprints `files` (stat only, no GDAL open). Fails naming the file when one
/// is missing or is a directory.
Result<SourceFingerprint> fingerprintSources(const std::vector<std::string>& files);

}  // namespace terracast::io
