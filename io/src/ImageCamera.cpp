#include <terracast/io/ImageCamera.h>

#include <terracast/io/InputFile.h>

#include "ImageBackend.h"

namespace terracast::io {

Result<std::string> readImageCamera(const std::filesystem::path& path) {
    using R = Result<std::string>;
    // OpenImageIO opens by name: make sure first that it is a regular file.
    if (auto ok = checkRegularInput(path, "an image"); !ok) return R::failure(ok.error());
    const auto backend = detail::imageBackend();
    if (!backend) return R::failure(path.string() + ": " + backend.error());
    std::string openError;  // consumed: OpenImageIO's pending message is cleared
    auto in = backend.value()->open(path.string(), openError);
    if (!in) return R::failure(path.string() + ": not an image OpenImageIO can read");
    std::string text = in->textAttribute("terracast:camera");
    if (text.empty()) text = in->textAttribute("ImageDescription");
    in->close();
    const auto start = text.find_first_not_of(" \t\r\n");
    if (start == std::string::npos || text[start] != '{')
        return R::failure(path.string() + ": the image carries no terracast camera");
    return R(std::move(text));
}

}  // namespace terracast::io
