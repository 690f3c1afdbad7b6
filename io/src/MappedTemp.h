#pragma once
// A cache file being built: a StagedFile of a fixed size, reserved on disk and
// mapped read-write, that becomes the read-only mapping of the committed file.

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

#include <terracast/core/Result.h>
#include <terracast/io/MappedFile.h>
#include <terracast/io/StagedFile.h>

namespace terracast::io::detail {

class MappedTemp {
  public:
    /// Creates the temporary beside `target`, reserves `bytes` (posix_fallocate, so
    /// a full disk fails here and never as a SIGBUS while filling) and maps it.
    static Result<MappedTemp> create(const std::filesystem::path& target, std::uint64_t bytes,
                                     const std::string& what);

    unsigned char* data() { return _mapping.writableData(); }
    std::uint64_t size() const { return _mapping.size(); }
    const std::filesystem::path& tempPath() const { return _staged->writePath(); }
    /// Fails when the temporary was truncated or a fault hit its mapping.
    Status checkIntact() const { return _mapping.checkIntact(); }

    /// What commit() leaves: the data, mapped read-only, and whether they were saved.
    struct Committed {
        MappedFile mapping;
        bool saved = false;
        std::string whyNotSaved;  ///< when !saved: the rename's error
    };
    /// msync, fsync and size check, then the rename over the target. A failure
    /// before the rename means the data cannot be trusted (an error); a failed rename
    /// (a directory at the target, the temporary deleted meanwhile) leaves them
    /// usable but unsaved: the temporary is then unlinked and stays mapped.
    Result<Committed> commit();

  private:
    MappedTemp() = default;
    std::optional<StagedFile> _staged;
    MappedFile _mapping;
};

}  // namespace terracast::io::detail
