#include <terracast/io/ImageCamera.h>

#include <OpenImageIO/imageio.h>

#include <terracast/io/InputFile.h>

namespace terracast::io {

Result<std::string> readImageCamera(const std::filesystem::path& path) {
    using R = Result<std::string>;
    // OpenImageIO opens by name: make sure first that it is a regular file.
    if (auto ok = checkRegularInput(path, "an image"); !ok) return R::failure(ok.error());
    auto in = OIIO::ImageInput::open(path.string());
    if (!in) {
        (void)OIIO::geterror();  // clear OIIO's pending error message
        return R::failure(path.string() + ": not an image OpenImageIO can read");
    }
    const OIIO::ImageSpec& spec = in->spec();
    std::string text = spec.get_string_attribute("terracast:camera");
    if (text.empty()) text = spec.get_string_attribute("ImageDescription");
    in->close();
    const auto start = text.find_first_not_of(" \t\r\n");
    if (start == std::string::npos || text[start] != '{')
        return R::failure(path.string() + ": the image carries no terracast camera");
    return R(std::move(text));
}

}  // namespace terracast::io
