#pragma once

#include <filesystem>
#include <string>

#include <terracast/core/Result.h>

namespace terracast::io {

/// Writes `text` to `path` through a temporary name beside it, then renames, so a
/// failure (missing directory, full disk) leaves no half-written file. The error
/// reads "<path>: cannot write <what>[: reason]", e.g. what = "the camera file".
Status writeTextFile(const std::filesystem::path& path, const std::string& text,
                     const std::string& what);

}  // namespace terracast::io
