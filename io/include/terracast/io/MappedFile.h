#pragma once
// A file mapped into memory that another program may truncate, rewrite or replace
// while it is mapped (`truncate -s 0 cache`, `cp other cache`). Reading a page
// past a truncation raises SIGBUS, which by default kills the process; here it
// does not:
//
//  - Readers hold a shared flock(2) on the file for as long as it is mapped, so a
//    cooperating program that takes the exclusive lock (`flock -x FILE CMD`) waits
//    for them. terracast itself never writes into an existing file: it writes a
//    new one and renames it, which leaves existing mappings intact.
//  - For everyone else, a SIGBUS handler covers every live mapping: a fault inside
//    one replaces the whole mapping with anonymous zero pages (the reader goes on
//    and reads zeros) and marks it faulted. checkMappedFiles() then fails, and the
//    command discards what it computed from the mapping and stops with
//    "cache FILE changed while in use (...); rerun".
//  - checkIntact() also compares the file's size, modification and change times
//    with those at mapping time, so a rewrite in place that raised no fault (same
//    size, e.g. `cp` of another cache over it) is caught the same way.
//
// A fault outside every registered mapping keeps its usual meaning (the handler
// that was installed before, or the default action). The handler's table holds 256
// live mappings (a DEM cache and one per imagery file); a mapping past that is not
// covered: a SIGBUS in it ends the process as it would without terracast.

#include <cstddef>
#include <filesystem>
#include <memory>
#include <string>

#include <terracast/core/Result.h>

namespace terracast::io {

/// One mapping of a whole file (MAP_SHARED), registered with the SIGBUS handler.
/// Move-only; unmapped and its descriptor closed on destruction.
class MappedFile {
  public:
    enum class Access {
        ReadOnly,   ///< a reader: PROT_READ, shared lock, changes detected
        ReadWrite,  ///< a writer filling its own temporary: PROT_READ | PROT_WRITE
    };

    /// Maps `bytes` of the file open on `fd` (duplicated: the caller keeps its own
    /// descriptor). `path` names the file in messages. ReadOnly takes the shared
    /// lock without waiting and fails when someone holds the exclusive one.
    static Result<MappedFile> map(int fd, const std::filesystem::path& path, std::size_t bytes,
                                  Access access);

    MappedFile();
    MappedFile(MappedFile&& other) noexcept;
    MappedFile& operator=(MappedFile&& other) noexcept;
    ~MappedFile();

    const unsigned char* data() const;
    /// ReadWrite only.
    unsigned char* writableData();
    std::size_t size() const;
    const std::filesystem::path& path() const;
    bool faulted() const;

    /// A writer's mapping becomes a reader's (after its file was renamed into place,
    /// or unlinked when it could not be): PROT_READ, shared lock, and the file's
    /// state now is the one later changes are measured against.
    Status makeReadOnly(const std::filesystem::path& path);

    /// Fails with "cache FILE changed while in use (...); rerun" when a fault hit the
    /// mapping or (ReadOnly) the file's size, mtime or ctime moved since it was mapped.
    Status checkIntact() const;

    struct State;

  private:
    std::unique_ptr<State> _state;
};

/// checkIntact() of every live mapping in the process: the first failure, if any.
/// Commands call it after computing a frame and before writing what they computed.
Status checkMappedFiles();

}  // namespace terracast::io
