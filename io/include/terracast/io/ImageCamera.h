#pragma once

#include <filesystem>
#include <string>

#include <terracast/core/Result.h>

namespace terracast::io {

/// The camera text a terracast render stored in an image's metadata (the
/// "terracast:camera" attribute where the format keeps it, else ImageDescription),
/// read with OpenImageIO. Fails, naming the file, when it is not an image or carries
/// no camera (text that is not a JSON object).
Result<std::string> readImageCamera(const std::filesystem::path& path);

}  // namespace terracast::io
