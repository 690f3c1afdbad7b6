#pragma once
// How terracast creates every file it writes (caches, images, rasters, KML, JSON,
// CSV): never through a name someone else could have planted.
//
//  1. The directory of the target must exist and be writable; a target that exists
//     and is not a regular file or a symbolic link (a directory, FIFO or device) is
//     refused.
//  2. The temporary beside the target has a name no other process can predict or
//     share: `NAME.tmp.HOST.PID.RANDOM[.EXT]` (64 random bits, so two builders with
//     the same pid in different PID namespaces differ), created with
//     O_CREAT | O_EXCL | O_NOFOLLOW, mode 0600, and locked (flock) for as long as it
//     is written: a planted link or file at that name makes the create fail, never
//     followed. Writers that insist on a path (GDAL) get a private directory
//     instead (mkdtemp, mode 0700) with the file inside it.
//  3. The temporary is registered for removal on SIGINT/SIGTERM (TempRegistry.h).
//  4. finish() checks what was written: fsync without error, the size on disk as
//     expected, then the final mode (0666 or 0644 less the umask).
//  5. commit() renames it over the target: rename(2) replaces a symbolic link at the
//     target rather than following it.

#include <sys/types.h>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

#include <terracast/core/Result.h>
#include <terracast/io/TempRegistry.h>
#include <terracast/io/UniqueFd.h>

namespace terracast::io {

/// The process's umask (read once).
mode_t processUmask();

/// A file being created at `target()`, by a temporary beside it. Move-only; a
/// StagedFile destroyed before commit() removes its temporary.
class StagedFile {
  public:
    enum class Kind {
        Descriptor,        ///< a temporary file, written through fd()
        PrivateDirectory,  ///< a 0700 directory; the writer creates writePath() in it
    };

    /// Creates the temporary for `target`. `what` names the file in messages
    /// ("the image"); `finalMode` is applied (less the umask) by finish().
    /// `keepExtension`: the temporary ends in the target's extension (writers pick
    /// the format by it), else it is `TARGET.tmp.HOST.PID.RANDOM`, the form
    /// removeStaleTemporaries(target) finds.
    static Result<StagedFile> create(const std::filesystem::path& target, Kind kind,
                                     const std::string& what, mode_t finalMode = 0666,
                                     bool keepExtension = true);

    StagedFile(StagedFile&& other) noexcept;
    StagedFile& operator=(StagedFile&& other) noexcept;
    ~StagedFile();

    const std::filesystem::path& target() const { return _target; }
    /// The temporary file (Descriptor), or DIR/NAME inside the private directory.
    const std::filesystem::path& writePath() const { return _writePath; }
    /// Descriptor only: the open, locked temporary (-1 after finish()).
    int fd() const { return _fd.get(); }
    const std::string& what() const { return _what; }

    /// Descriptor only: writes all of `bytes` at the current offset; EINTR and short
    /// writes are retried, anything else fails with "<target>: cannot write <what>: <why>".
    Status write(const void* data, std::size_t bytes);

    /// Checks what was written: fsync, the size (when `expectedBytes` is given), the
    /// final mode; closes the descriptor. PrivateDirectory: the file at writePath()
    /// must exist as a regular file (and have that size).
    Status finish(std::optional<std::uint64_t> expectedBytes = std::nullopt);

    /// Renames the finished temporary over the target (and, for a private
    /// directory, removes the directory). The StagedFile is empty afterwards.
    Status commit();

    /// Removes the temporary now (what the destructor does).
    void discard();

    /// "<target>: cannot write <what>: <why>", the form of every write error.
    std::string failureText(const std::string& why) const;

  private:
    StagedFile() = default;
    std::filesystem::path _target;
    std::filesystem::path _temp;  ///< the temporary file, or the private directory
    std::filesystem::path _writePath;
    std::string _what;
    Kind _kind = Kind::Descriptor;
    mode_t _finalMode = 0666;
    UniqueFd _fd;
    TempRegistration _registration;
    bool _finished = false;
};

/// Checks that `target` can be created: its directory exists and is writable, and
/// it is not an existing directory, FIFO, socket or device. Messages name the path.
Status checkWritableTarget(const std::filesystem::path& target);

/// Removes temporaries `<path>.tmp.*` that writers killed before their commit
/// (kill -9, power loss) left beside `path`: a temporary is stale when no process
/// holds its lock (live writers always do, so the check holds across PID
/// namespaces; the `NAME.tmp.PID` files of older versions go when that process is
/// gone). Links and other non-files at such names are removed too; directories are
/// left alone. Returns how many it removed.
int removeStaleTemporaries(const std::filesystem::path& path);

}  // namespace terracast::io
