#pragma once
// All outputs of one command, committed together or not at all: render's image,
// --depth, --georef's GeoTIFF and camera file, --kml; the viewer's snapshot.

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <terracast/core/Result.h>
#include <terracast/io/StagedFile.h>

namespace terracast::io {

/// Outputs staged (StagedFile: safe temporaries, each finished and checked by its
/// writer), then renamed into place by commit(). commit() first links every file it
/// is about to replace to a backup name, so that when a rename fails the targets
/// already renamed get their old contents back: either every output is new, or
/// every output is as it was. Destroyed without commit, it removes its temporaries
/// and leaves the targets untouched. Move-only.
class OutputSet {
  public:
    OutputSet() = default;
    OutputSet(OutputSet&&) noexcept = default;
    OutputSet& operator=(OutputSet&&) noexcept = default;
    ~OutputSet() = default;

    /// Stages one more output (see StagedFile::create). The pointer stays valid
    /// until commit().
    Result<StagedFile*> stage(const std::filesystem::path& target, StagedFile::Kind kind,
                              const std::string& what);

    /// Renames every staged file into place; each must be finished. On failure
    /// nothing changed at any target.
    Status commit();

    bool empty() const { return _files.empty(); }

  private:
    std::vector<std::unique_ptr<StagedFile>> _files;
};

}  // namespace terracast::io
