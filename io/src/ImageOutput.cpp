#include <terracast/io/ImageOutput.h>

#include "IoSupport.h"

#include <unistd.h>

#include <array>
#include <cmath>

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
    return detail::moveIntoPlace(tmp, path, "image");
}

}  // namespace

Status checkImagePath(const fs::path& path) {
    const std::string ext = lower(path.extension().string());
    if (ext.empty())
        return Status::failure(path.string() + ": no file extension; use .png, .jpg, .tif or .exr");
    if (!OIIO::ImageOutput::create(path.string()))
        return Status::failure(path.string() + ": '" + ext +
                               "' is not an image format terracast can write");
    return detail::checkWritableFile(path);
}

Status writeRgbImage(const fs::path& path, const RgbImage& image,
                     const std::map<std::string, std::string>& metadata) {
    OIIO::ImageSpec spec(image.width, image.height, 3, OIIO::TypeDesc::UINT8);
    for (const auto& [key, value] : metadata) spec.attribute(key, value);
    spec.attribute("Software", "terracast");
    return writeWith(path, spec, image.rgb.data(), OIIO::TypeDesc::UINT8);
}

namespace {
/// Degrees, minutes, seconds of |deg| (EXIF GPS rational triples).
std::array<float, 3> dms(double deg) {
    deg = std::abs(deg);
    const double d = std::floor(deg), m = std::floor((deg - d) * 60.0);
    const double sec = ((deg - d) * 60.0 - m) * 60.0;
    return {float(d), float(m), float(sec)};
}
}  // namespace

Status writeRgbImage(const fs::path& path, const RgbImage& image,
                     const std::map<std::string, std::string>& metadata,
                     const ImageGeotag& geotag) {
    OIIO::ImageSpec spec(image.width, image.height, 3, OIIO::TypeDesc::UINT8);
    for (const auto& [key, value] : metadata) spec.attribute(key, value);
    spec.attribute("Software", "terracast");
    const OIIO::TypeDesc triple(OIIO::TypeDesc::FLOAT, 3);
    const auto lat = dms(geotag.latDeg), lon = dms(geotag.lonDeg);
    spec.attribute("GPS:LatitudeRef", geotag.latDeg < 0 ? "S" : "N");
    spec.attribute("GPS:Latitude", triple, lat.data());
    spec.attribute("GPS:LongitudeRef", geotag.lonDeg < 0 ? "W" : "E");
    spec.attribute("GPS:Longitude", triple, lon.data());
    spec.attribute("GPS:AltitudeRef", geotag.altitudeMeters < 0 ? 1 : 0);
    spec.attribute("GPS:Altitude", float(std::abs(geotag.altitudeMeters)));
    double heading = std::fmod(geotag.headingDeg, 360.0);
    if (heading < 0) heading += 360.0;
    spec.attribute("GPS:ImgDirectionRef", "T");
    spec.attribute("GPS:ImgDirection", float(heading));
    spec.attribute("GPS:MapDatum", "WGS-84");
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
