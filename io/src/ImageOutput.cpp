#include <terracast/io/ImageOutput.h>

#include <unistd.h>

#include <OpenImageIO/imageio.h>

namespace terracast::io {

namespace fs = std::filesystem;

namespace {

std::string lower(std::string s) {
    for (char& c : s) c = char(std::tolower(static_cast<unsigned char>(c)));
    return s;
}

/// `dir/name.tmp.<pid>.ext`: keeps the extension so OpenImageIO picks the format.
fs::path temporaryBeside(const fs::path& path) {
    fs::path tmp = path;
    tmp.replace_extension();
    tmp += ".tmp." + std::to_string(::getpid()) + path.extension().string();
    return tmp;
}

Status writeWith(const fs::path& path, const OIIO::ImageSpec& spec, const void* pixels,
                 OIIO::TypeDesc format) {
    if (auto status = checkImagePath(path); !status) return status;
    const fs::path tmp = temporaryBeside(path);
    auto out = OIIO::ImageOutput::create(path.string());
    if (!out) return Status::failure(path.string() + ": cannot write this image format");
    if (!out->open(tmp.string(), spec) || !out->write_image(format, pixels) || !out->close()) {
        const std::string why = out->geterror();
        std::error_code ec;
        fs::remove(tmp, ec);
        return Status::failure(path.string() + ": cannot write image: " + why);
    }
    std::error_code ec;
    fs::rename(tmp, path, ec);
    if (ec) {
        fs::remove(tmp, ec);
        return Status::failure(path.string() + ": cannot write image: " + ec.message());
    }
    return success();
}

}  // namespace

Status checkImagePath(const fs::path& path) {
    const std::string ext = lower(path.extension().string());
    if (ext.empty())
        return Status::failure(path.string() + ": no file extension; use .png, .jpg, .tif or .exr");
    if (!OIIO::ImageOutput::create(path.string()))
        return Status::failure(path.string() + ": '" + ext +
                               "' is not an image format terracast can write");
    const fs::path dir = path.has_parent_path() ? path.parent_path() : fs::path(".");
    std::error_code ec;
    if (!fs::is_directory(dir, ec))
        return Status::failure(path.string() + ": directory " + dir.string() + " does not exist");
    if (fs::is_directory(path, ec)) return Status::failure(path.string() + ": is a directory");
    if (::access(dir.c_str(), W_OK) != 0)
        return Status::failure(path.string() + ": directory " + dir.string() + " is not writable");
    return success();
}

Status writeRgbImage(const fs::path& path, const RgbImage& image,
                     const std::map<std::string, std::string>& metadata) {
    OIIO::ImageSpec spec(image.width, image.height, 3, OIIO::TypeDesc::UINT8);
    for (const auto& [key, value] : metadata) spec.attribute(key, value);
    spec.attribute("Software", "terracast");
    return writeWith(path, spec, image.rgb.data(), OIIO::TypeDesc::UINT8);
}

Status writeFloatImage(const fs::path& path, int width, int height,
                       const std::vector<float>& values, const std::string& channelName) {
    OIIO::ImageSpec spec(width, height, 1, OIIO::TypeDesc::FLOAT);
    spec.channelnames = {channelName};
    spec.attribute("Software", "terracast");
    return writeWith(path, spec, values.data(), OIIO::TypeDesc::FLOAT);
}

}  // namespace terracast::io
