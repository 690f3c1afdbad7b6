#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <terracast/core/HeightField.h>
#include <terracast/core/MinMaxPyramid.h>
#include <terracast/core/Result.h>

namespace terracast::io {

/// Cache file format (DESIGN.md "Cache file"), all little-endian, one file:
///
///   header   magic "TRCCACHE", u32 format version, u32 header bytes,
///            i32 width, i32 height, i32 HeightField::kTileLog2, i32 pyramid tileLog2,
///            u64 pyramid node count, f64 geotransform[6], u32 has nodata, u32 0,
///            f64 nodata, u64 valid samples, f64 min height, f64 max height,
///            u64 sample block offset, u64 pyramid block offset, u64 file bytes,
///            4 strings (u32 length + bytes): CRS WKT, source fingerprint, height
///            unit, notes; u64 FNV-1a of every header byte before it.
///   samples  at a 4096-aligned offset: float32 in HeightField's tiled layout
///            (NaN for nodata and edge padding).
///   pyramid  at a 4096-aligned offset: MinMax nodes in PyramidLayout order.
inline constexpr char kCacheMagic[8] = {'T', 'R', 'C', 'C', 'A', 'C', 'H', 'E'};
inline constexpr std::uint32_t kCacheFormatVersion = 1;
inline constexpr std::uint64_t kCacheAlignment = 4096;
inline constexpr const char* kCacheExtension = ".tcache";

/// What a cache header describes.
struct CacheMetadata {
    int width = 0;   ///< samples
    int height = 0;  ///< samples
    int pyramidTileLog2 = kDefaultPyramidTileLog2;
    std::array<double, 6> geoTransform{0, 1, 0, 0, 0, -1};
    std::optional<double> nodata;  ///< declared nodata of the first source
    std::uint64_t validCount = 0;  ///< samples that are not NaN
    double minHeight = 0;
    double maxHeight = 0;
    std::string crsWkt;       ///< empty: no CRS
    std::string fingerprint;  ///< SourceFingerprint::text
    std::string heightUnit;
    std::string notes;  ///< warnings from preparing the data, one per line
};

/// Byte positions of a cache file's blocks.
struct CacheLayout {
    std::uint64_t headerBytes = 0;
    std::uint64_t samplesOffset = 0;
    std::uint64_t sampleCount = 0;  ///< HeightField::tiledSampleCount
    std::uint64_t pyramidOffset = 0;
    std::uint64_t nodeCount = 0;
    std::uint64_t fileBytes = 0;
    static CacheLayout make(const CacheMetadata& meta);
};

/// `<cacheDir>/<16 hex>.tcache`: the hash covers the sources' canonical paths, the
/// tile sizes and the format version, so a changed source maps to the same name
/// (and is detected as stale by its fingerprint, then replaced).
std::filesystem::path cacheFilePath(const std::filesystem::path& cacheDir,
                                    const std::vector<std::string>& canonicalPaths,
                                    int pyramidTileLog2);

/// A cache file mapped read-only (MAP_SHARED, PROT_READ). Move-only.
class CacheFile {
  public:
    /// Maps `path` after checking its size, magic, version, header checksum, layout,
    /// tile sizes and that its fingerprint equals `expectedFingerprint`. The error
    /// says why the file cannot be used (missing, truncated, corrupt, stale).
    static Result<CacheFile> map(const std::filesystem::path& path,
                                 const std::string& expectedFingerprint, int pyramidTileLog2);

    CacheFile(CacheFile&& other) noexcept;
    CacheFile& operator=(CacheFile&& other) noexcept;
    ~CacheFile();

    const CacheMetadata& metadata() const { return _meta; }
    const std::filesystem::path& path() const { return _path; }
    /// Views into the mapping; valid while this object lives.
    HeightField heights() const;
    MinMaxPyramid pyramid() const;

  private:
    CacheFile() = default;
    std::filesystem::path _path;
    CacheMetadata _meta;
    CacheLayout _layout;
    PyramidLayout _pyramidLayout;
    void* _base = nullptr;
    std::size_t _bytes = 0;
};

/// Removes the temporary files `<path>.tmp.<pid>` that writers killed before their
/// commit (kill -9, power loss) left beside `path`: those whose process no longer
/// exists. Returns how many it removed; errors are ignored (the files are harmless).
int removeStaleTemporaries(const std::filesystem::path& path);

/// Writes a cache file: a temporary `<path>.tmp.<pid>` beside it, mapped read-write,
/// filled by the caller, then committed (header, fsync, rename). A writer destroyed
/// without commit removes its temporary file. Move-only.
class CacheWriter {
  public:
    /// Creates and sizes the temporary file for `meta`'s grid and strings (the
    /// statistics may still change before commit). Fails when the directory is not
    /// writable or the disk is too small.
    static Result<CacheWriter> create(const std::filesystem::path& path, const CacheMetadata& meta);

    CacheWriter(CacheWriter&& other) noexcept;
    CacheWriter& operator=(CacheWriter&& other) noexcept;
    ~CacheWriter();

    /// HeightField::tiledSampleCount(width, height) floats to fill.
    float* samples();
    /// PyramidLayout::nodeCount MinMax nodes to fill.
    MinMax* nodes();
    const CacheLayout& layout() const { return _layout; }
    const std::filesystem::path& tempPath() const { return _tempPath; }

    /// Writes the header for `meta` (same grid and strings as at create), syncs and
    /// renames to the final path. The writer is empty afterwards.
    Status commit(const CacheMetadata& meta);

  private:
    CacheWriter() = default;
    void discard();
    std::filesystem::path _path;
    std::filesystem::path _tempPath;
    CacheLayout _layout;
    int _fd = -1;
    void* _base = nullptr;
    std::size_t _bytes = 0;
};

}  // namespace terracast::io
