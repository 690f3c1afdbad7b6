#pragma once
// The one mechanism behind every cache file terracast maps (the DEM cache,
// CacheFile.h, and the imagery cache): a header, then a body at a page-aligned
// offset, then a table of the body's checksums. Each format only says what its
// header holds and where its body lies; everything that makes a cache safe is here:
//
//  writing  the stale temporaries killed writers left are removed, a temporary is
//           created beside the target (StagedFile: unique name, O_EXCL, locked),
//           the whole file is reserved (posix_fallocate: a full disk fails before
//           any byte is filled, never as a SIGBUS while filling) and mapped; the
//           caller fills it; the body's checksums go into the table, the header
//           (closed by the table's hash and its own) at offset 0; then msync,
//           fsync, the size checked, rename over the target and the directory
//           synced. The data then stay mapped read-only.
//  reading  only a regular file is opened (a FIFO or device never), its header is
//           the format's to check, its size must be what the header says, and every
//           block checksum of the body is verified before a byte of it is used;
//           the mapping is a reader's (MappedFile: shared lock, SIGBUS caught).
//
// Headers are fixed-width little-endian fields (the host is little-endian: x86-64,
// arm64) and strings as u32 length + bytes, ending in u64 XXH3 of the checksum
// table and u64 XXH3 of every header byte before it.

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <terracast/core/Result.h>
#include <terracast/io/MappedFile.h>
#include <terracast/io/StagedFile.h>

namespace terracast::io {

/// Offsets of a cache file's body and checksum table are multiples of this.
inline constexpr std::uint64_t kCacheAlignment = 4096;
/// `bytes` rounded up to kCacheAlignment.
std::uint64_t alignToCachePage(std::uint64_t bytes);

/// The 64-bit hash of the cache formats' checksums (XXH3-64).
std::uint64_t cacheHash64(const void* data, std::size_t bytes);

/// 64-bit FNV-1a (http://www.isthe.com/chongo/tech/comp/fnv/), chainable via `seed`:
/// the cache file names hash the identity of what they cache with it.
inline constexpr std::uint64_t kFnvOffsetBasis = 0xcbf29ce484222325ull;
std::uint64_t fnv1a64(const void* data, std::size_t bytes, std::uint64_t seed = kFnvOffsetBasis);
inline std::uint64_t fnv1a64(std::string_view text, std::uint64_t seed = kFnvOffsetBasis) {
    return fnv1a64(text.data(), text.size(), seed);
}

/// Where a cache file's checksummed body and the table of its checksums lie.
struct CacheBody {
    std::uint64_t offset = 0;          ///< first byte of the body (aligned)
    std::uint64_t bytes = 0;           ///< length of the body
    std::uint64_t checksumOffset = 0;  ///< the table: u64 XXH3 per 1 MiB block (aligned)
    std::uint64_t checksumCount = 0;   ///< blocks of the body (the last may be shorter)
    std::uint64_t fileBytes = 0;       ///< the whole file: checksumOffset + 8 · checksumCount
    /// A body of `bytes` at the first aligned offset at or after `start`, its table at
    /// the first aligned offset after the body.
    static CacheBody at(std::uint64_t start, std::uint64_t bytes);
};

/// Builds a cache header (see the file comment for the encoding).
class CacheHeaderWriter {
  public:
    template <typename T>
    void put(const T& v) {
        putBytes(&v, sizeof(T));
    }
    void putBytes(const void* data, std::size_t bytes);
    void putString(const std::string& s);
    std::size_t size() const { return _bytes.size(); }
    /// The header: the fields, then `tableHash`, then the hash of all bytes before it.
    std::vector<unsigned char> finish(std::uint64_t tableHash) &&;

  private:
    std::vector<unsigned char> _bytes;
};

/// Reads a header's fields in the order a CacheHeaderWriter put them.
class CacheHeaderReader {
  public:
    CacheHeaderReader(const unsigned char* data, std::size_t size) : _data(data), _size(size) {}
    template <typename T>
    bool get(T& v) {
        if (_size - _at < sizeof(T)) return false;
        std::memcpy(&v, _data + _at, sizeof(T));
        _at += sizeof(T);
        return true;
    }
    bool getString(std::string& s);
    std::size_t position() const { return _at; }

  private:
    const unsigned char* _data;
    std::size_t _size;
    std::size_t _at = 0;
};

/// Whether the last 8 bytes of `header` are the hash of all bytes before them.
bool cacheHeaderSumMatches(const std::vector<unsigned char>& header);
/// The checksum table's hash a header stores (its 8 bytes before the header's own).
/// @attention header.size() >= 16.
std::uint64_t cacheHeaderTableHash(const std::vector<unsigned char>& header);

/// A cache file being built: a reserved, mapped temporary beside its target.
/// Destroyed before commit, it removes the temporary. Move-only.
class CacheFileWriter {
  public:
    /// Removes the stale temporaries beside `target` (removeStaleTemporaries), then
    /// creates the temporary for a file of `body.fileBytes`, reserves it on disk and
    /// maps it read-write. `what` names it in messages ("the cache"). Fails when the
    /// directory is not writable or the disk (or the file size limit) is too small.
    static Result<CacheFileWriter> create(const std::filesystem::path& target,
                                          const CacheBody& body, const std::string& what);

    CacheFileWriter(CacheFileWriter&&) noexcept;
    CacheFileWriter& operator=(CacheFileWriter&&) noexcept;
    ~CacheFileWriter();

    /// The whole file, to be filled between the header and the checksum table.
    unsigned char* data();
    const CacheBody& body() const { return _body; }
    const std::filesystem::path& tempPath() const { return _tempPath; }
    /// Fails when the temporary was truncated or removed under the writer while it
    /// was filled (a fault then hit its mapping): the data cannot be used.
    Status checkIntact() const;

    /// Checksums the body into the table and returns the table's hash, which the
    /// header stores (CacheHeaderWriter::finish).
    std::uint64_t sealBody();

    /// What commit() leaves: the file mapped read-only, and whether it was saved.
    struct Committed {
        MappedFile mapping;
        bool saved = false;
        std::string whyNotSaved;  ///< when !saved: the rename's error
    };
    /// Writes `header` at offset 0 (it must end before the body), then msync, fsync,
    /// the size check, the rename over the target and the directory sync. A failure
    /// before the rename means the data cannot be trusted (an error); a failed rename
    /// (a directory at the target, the temporary deleted meanwhile) leaves them usable
    /// but unsaved, in the unlinked temporary. The writer is empty afterwards.
    Result<Committed> commit(const std::vector<unsigned char>& header);

  private:
    CacheFileWriter();
    CacheBody _body;
    std::filesystem::path _tempPath;
    struct Temp;
    std::unique_ptr<Temp> _temp;
};

/// A cache file opened for reading, before it is mapped: what a format's header
/// check works with.
class CacheFileSource {
  public:
    CacheFileSource(int fd, std::filesystem::path path, std::uint64_t size)
        : _fd(fd), _path(std::move(path)), _size(size) {}
    /// The file's size in bytes.
    std::uint64_t size() const { return _size; }
    const std::filesystem::path& path() const { return _path; }
    /// `bytes` bytes at `offset`, or "PATH: cannot read its header: <why>".
    Result<std::vector<unsigned char>> read(std::uint64_t offset, std::size_t bytes) const;
    /// Fails with "PATH: truncated or padded (N bytes, header says M)" unless the
    /// file has `fileBytes` bytes.
    Status requireSize(std::uint64_t fileBytes) const;

  private:
    int _fd;
    std::filesystem::path _path;
    std::uint64_t _size;
};

/// What a format's header check found: where the body lies, and the table hash the
/// header stores.
struct CheckedCacheHeader {
    CacheBody body;
    std::uint64_t tableHash = 0;
};

/// Maps the cache file at `path` read-only once it checks out: a regular file (a
/// FIFO or device there is never opened) of at most kMaxCacheBytes, whose header
/// `checkHeader` accepts, of the size its header says, every block checksum of its
/// body matching. `what` names it ("a cache file"). The error says why the file
/// cannot be used: missing, truncated, corrupt, or what checkHeader says.
using CacheHeaderCheck = std::function<Result<CheckedCacheHeader>(const CacheFileSource&)>;
Result<MappedFile> mapCacheFile(const std::filesystem::path& path, const std::string& what,
                                const CacheHeaderCheck& checkHeader);

}  // namespace terracast::io
