#pragma once

#include <filesystem>
#include <string>

#include <terracast/core/Result.h>
#include <terracast/io/OutputSet.h>

namespace terracast::io {

/// Writes `text` to `path` through a safe temporary beside it (StagedFile.h), synced
/// and size-checked, then renamed, so a failure (missing directory, full disk, a file
/// size limit) leaves no half-written file. The error reads
/// "<path>: cannot write <what>[: reason]", e.g. what = "the camera file".
Status writeTextFile(const std::filesystem::path& path, const std::string& text,
                     const std::string& what);

/// writeTextFile into `outputs`: written and checked, in place at outputs.commit().
Status stageTextFile(OutputSet& outputs, const std::filesystem::path& path, const std::string& text,
                     const std::string& what);

}  // namespace terracast::io
