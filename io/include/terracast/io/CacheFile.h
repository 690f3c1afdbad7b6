#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <terracast/core/HeightField.h>
#include <terracast/core/MinMaxPyramid.h>
#include <terracast/core/Result.h>
#include <terracast/io/Limits.h>
#include <terracast/io/MappedCache.h>
#include <terracast/io/MappedFile.h>

namespace terracast::io {

/// Cache file format (DESIGN.md "Cache file"), all little-endian, one file:
///
///   header     magic "TRCCACHE", u32 format version, u32 header bytes,
///              i32 width, i32 height, i32 HeightField::kTileLog2, i32 pyramid tileLog2,
///              u64 pyramid node count, f64 geotransform[6], u32 has nodata, u32 0,
///              f64 nodata, u64 valid samples, f64 min height, f64 max height,
///              u64 sample block offset, u64 pyramid block offset, u64 checksum block
///              offset, u64 checksum block size, u64 file bytes,
///              4 strings (u32 length + bytes): CRS WKT, source fingerprint, height
///              unit, notes; u64 XXH3 of the checksum table; u64 XXH3 of every header
///              byte before it (MappedCache.h's header convention).
///   samples    at a 4096-aligned offset: float32 in HeightField's tiled layout
///              (NaN for nodata and edge padding).
///   pyramid    at a 4096-aligned offset: MinMax nodes in PyramidLayout order.
///   checksums  at a 4096-aligned offset: u64 XXH3 of each 1 MiB block of the body
///              (samples, pyramid and the padding between them; the last block may
///              be shorter), all verified before a sample is used.
///
///
/// Written, checked and mapped by MappedCache.h, as the imagery cache is. Version 2
/// added the body checksums and the wider fingerprint (every file GDAL reads, with
/// size, mtime, ctime and inode).
inline constexpr char kCacheMagic[8] = {'T', 'R', 'C', 'C', 'A', 'C', 'H', 'E'};
inline constexpr std::uint32_t kCacheFormatVersion = 2;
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
    std::uint64_t checksumOffset = 0;  ///< the body is [samplesOffset, checksumOffset)
    std::uint64_t checksumCount = 0;
    std::uint64_t fileBytes = 0;
    /// @attention meta's grid must pass checkGridSize (see Limits.h).
    static CacheLayout make(const CacheMetadata& meta);
};

/// `<cacheDir>/<16 hex>.tcache`: the hash covers the sources' canonical paths, the
/// tile sizes and the format version, so a changed source maps to the same name
/// (and is detected as stale by its fingerprint, then replaced).
std::filesystem::path cacheFilePath(const std::filesystem::path& cacheDir,
                                    const std::vector<std::string>& canonicalPaths,
                                    int pyramidTileLog2);

/// A cache file mapped read-only (MAP_SHARED, PROT_READ) through MappedFile: a
/// shared lock while mapped, and a SIGBUS from another program truncating it is
/// caught (see MappedFile.h). Move-only.
class CacheFile {
  public:
    /// Maps `path` after checking that it is a regular file (a FIFO or device there
    /// is never opened), its size, magic, version, header checksum, layout, grid
    /// limits, tile sizes, that its fingerprint equals `expectedFingerprint`, and
    /// every block checksum of its body. The error says why the file cannot be used
    /// (missing, truncated, corrupt, stale).
    static Result<CacheFile> map(const std::filesystem::path& path,
                                 const std::string& expectedFingerprint, int pyramidTileLog2);
    /// map() without the fingerprint and pyramid tile checks: a cache whatever it
    /// was built from, for a tool that is handed the file (terracast_castcost).
    static Result<CacheFile> mapAnySources(const std::filesystem::path& path);

    CacheFile(CacheFile&& other) noexcept = default;
    CacheFile& operator=(CacheFile&& other) noexcept = default;
    ~CacheFile() = default;

    const CacheMetadata& metadata() const { return _meta; }
    const std::filesystem::path& path() const { return _path; }
    /// Empty for a cache file in place; otherwise why the freshly built data could
    /// not be saved (they then live in an unlinked temporary, for this run only).
    const std::string& unsavedReason() const { return _unsavedReason; }
    /// Views into the mapping; valid while this object lives.
    HeightField heights() const;
    MinMaxPyramid pyramid() const;
    /// See MappedFile::checkIntact.
    Status checkIntact() const { return _mapping.checkIntact(); }

  private:
    friend class CacheWriter;
    CacheFile() = default;
    static Result<CacheFile> map(const std::filesystem::path& path,
                                 const std::optional<std::string>& expectedFingerprint,
                                 std::optional<int> pyramidTileLog2);
    std::filesystem::path _path;
    std::string _unsavedReason;
    CacheMetadata _meta;
    CacheLayout _layout;
    PyramidLayout _pyramidLayout;
    MappedFile _mapping;
};

/// Writes a cache file through CacheFileWriter (MappedCache.h): a temporary beside
/// it, reserved and mapped read-write, filled by the caller, then committed
/// (checksums, header, fsync, rename, directory sync). A writer destroyed without
/// commit removes its temporary file. Move-only.
class CacheWriter {
  public:
    /// Removes the temporaries that killed writers left (removeStaleTemporaries),
    /// then creates and sizes the temporary file for `meta`'s grid and strings (the
    /// statistics may still change before commit). Fails when the grid breaks the
    /// limits, the directory is not writable or the disk is too small.
    static Result<CacheWriter> create(const std::filesystem::path& path, const CacheMetadata& meta);

    CacheWriter(CacheWriter&& other) noexcept = default;
    CacheWriter& operator=(CacheWriter&& other) noexcept = default;
    ~CacheWriter() = default;

    /// HeightField::tiledSampleCount(width, height) floats to fill.
    float* samples();
    /// PyramidLayout::nodeCount MinMax nodes to fill.
    MinMax* nodes();
    const CacheLayout& layout() const { return _layout; }
    const std::filesystem::path& tempPath() const { return _tempPath; }
    /// Fails when the temporary was truncated or removed under the writer while
    /// it was filled (then the data cannot be used).
    Status checkIntact() const;

    /// Writes the header for `meta` (same grid and strings as at create) and the
    /// checksums, syncs and renames to the final path, and returns the data as a
    /// read-only CacheFile: in place, or (when only the rename failed: a directory
    /// at the path, the temporary deleted meanwhile) unsaved, with the reason. The
    /// writer is empty afterwards.
    Result<CacheFile> commit(const CacheMetadata& meta);

  private:
    CacheWriter() = default;
    std::filesystem::path _path;
    std::filesystem::path _tempPath;
    CacheLayout _layout;
    std::optional<CacheFileWriter> _file;
};

}  // namespace terracast::io
