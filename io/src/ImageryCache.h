#pragma once
// The imagery cache (DrapedImagery.h): a source's warped RGBA8 grid, beside the DEM's
// cache, written, checked and mapped by MappedCache.h as the DEM cache is.
//
//   header   magic "TRCIMAGE", u32 version, u32 header bytes, i32 width, i32 height,
//            f64 geotransform[6], u64 pixel offset, u64 checksum offset, u64 file
//            bytes, string fingerprint (u32 length + bytes), u64 XXH3 of the checksum
//            table, u64 XXH3 of the header bytes before it
//   pixels   at a 4096-aligned offset: RGBA8, row-major, row 0 at the top
//   checksums at a 4096-aligned offset: u64 XXH3 of each 1 MiB block of the pixels

#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <terracast/core/Result.h>
#include <terracast/io/MappedCache.h>
#include <terracast/io/MappedFile.h>

namespace terracast::io::detail {

inline constexpr std::uint32_t kImageryFormatVersion = 2;

/// What an imagery cache must hold to be used: the warped grid and the identity of
/// everything it was made from (the source's fingerprint, bands, stretch, warp).
struct ImageryCacheKey {
    std::string fingerprint;
    int width = 0;  ///< pixels
    int height = 0;
    std::array<double, 6> geoTransform{};  ///< in the DEM's CRS
};

/// `<the DEM cache's directory>/<16 hex>.timagery`: the name hashes the source's
/// identity (its canonical path; for band files "band files" and each one's, in
/// order), the DEM cache's name, the bands asked for and the stretch.
std::filesystem::path imageryCachePath(const std::string& canonicalSource,
                                       const std::string& demCachePath,
                                       const std::vector<int>& bands, double stretchLowPercent,
                                       double stretchHighPercent);

/// A mapped imagery cache: the mapping and its pixels (4 · width · height bytes).
struct MappedImagery {
    MappedFile mapping;
    const std::uint8_t* pixels = nullptr;
};

/// Maps the imagery cache at `path` when its header is `key`'s and every checksum
/// checks out; nullopt otherwise (missing, stale, truncated, corrupt: rebuilt).
std::optional<MappedImagery> mapImageryCache(const std::filesystem::path& path,
                                             const ImageryCacheKey& key);

/// An imagery cache being written: its pixels are filled in place (the warp writes
/// into the reserved, mapped temporary), then committed. Move-only.
class ImageryCacheWriter {
  public:
    /// CacheFileWriter::create for `key`'s grid.
    static Result<ImageryCacheWriter> create(const std::filesystem::path& path,
                                             const ImageryCacheKey& key);
    /// 4 · width · height bytes to fill.
    std::uint8_t* pixels();
    Status checkIntact() const { return _file.checkIntact(); }
    /// Checksums, header, sync and rename (CacheFileWriter::commit); the pixels stay
    /// mapped read-only, saved or (a failed rename) in the unlinked temporary.
    Result<CacheFileWriter::Committed> commit() &&;
    /// The pixels inside a committed mapping.
    const std::uint8_t* pixelsOf(const MappedFile& mapping) const;

  private:
    ImageryCacheWriter(CacheFileWriter file, ImageryCacheKey key);
    CacheFileWriter _file;
    ImageryCacheKey _key;
};

}  // namespace terracast::io::detail
