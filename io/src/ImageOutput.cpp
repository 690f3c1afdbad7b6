#include <terracast/io/ImageOutput.h>

#include "ImageBackend.h"
#include "IoSupport.h"

#include <terracast/io/GdalError.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <optional>

#include <unistd.h>

namespace terracast::io {

namespace fs = std::filesystem;

namespace {

std::string lower(std::string s) {
    for (char& c : s) c = char(std::tolower(static_cast<unsigned char>(c)));
    return s;
}

/// The first line of an OpenImageIO error (its PNG writer repeats one per block).
std::string firstLine(const std::string& text) {
    const std::string line = text.substr(0, text.find('\n'));
    return line.size() > 200 ? line.substr(0, 200) + "..." : line;
}

/// The image's bytes through our own descriptor (the module's IOProxy writes here):
/// every short or failed write is remembered, because OpenImageIO 2.4's PNG and JPEG
/// writers report success after ENOSPC or EFBIG.
class DescriptorSink final : public detail::ByteSink {
  public:
    explicit DescriptorSink(int fd) : _fd(fd) {}
    std::size_t pwrite(const void* buf, std::size_t size, std::uint64_t offset) override {
        std::size_t done = 0;
        while (done < size) {
            const ssize_t n = ::pwrite(_fd, static_cast<const char*>(buf) + done, size - done,
                                       off_t(offset) + off_t(done));
            if (n < 0 && errno == EINTR) continue;
            if (n <= 0) {
                if (_errno == 0) _errno = n < 0 ? errno : EIO;
                break;
            }
            done += std::size_t(n);
        }
        _size = std::max(_size, offset + done);
        return done;
    }
    std::uint64_t size() const override { return _size; }
    int error() const { return _errno; }

  private:
    int _fd;
    int _errno = 0;
    std::uint64_t _size = 0;
};

/// Re-opens what was written and decodes all of it: a header that reads back with
/// the size and channels written, and pixels that decode.
Status verifyImage(const detail::ImageBackend& backend, const StagedFile& staged,
                   const detail::ImageLayout& layout) {
    // GDAL routes libtiff's messages (OpenImageIO's TIFF goes through the same
    // libtiff) to CPLError: keep them off stderr.
    GdalErrorCapture quiet;
    std::string openError;
    auto in = backend.open(staged.writePath().string(), openError);
    if (!in) {
        return Status::failure(staged.failureText("what was written does not read back (" +
                                                  firstLine(openError) + ")"));
    }
    if (in->width() != layout.width || in->height() != layout.height ||
        in->channels() != layout.channels)
        return Status::failure(staged.failureText("what was written reads back as another image"));
    // Every scanline, in strips (a 16384-pixel-square image needs no 3 GiB buffer).
    constexpr int kStrip = 64;
    std::vector<float> strip(std::size_t(in->width()) * std::size_t(in->channels()) * kStrip);
    for (int y = 0; y < in->height(); y += kStrip) {
        const int end = std::min(in->height(), y + kStrip);
        if (!in->readRowsAsFloat(y, end, strip.data()))
            return Status::failure(staged.failureText("what was written does not decode (" +
                                                      firstLine(in->error()) + ")"));
    }
    in->close();
    return success();
}

Status stageWith(OutputSet& outputs, const fs::path& path, const detail::ImageLayout& layout,
                 const void* pixels) {
    if (auto status = checkImagePath(path); !status) return status;
    // checkImagePath has loaded the backend.
    const detail::ImageBackend& backend = *detail::imageBackend().value();
    GdalErrorCapture quiet;  // libtiff's messages, see verifyImage
    auto out = backend.createWriter(path.string());
    if (!out) return Status::failure(path.string() + ": cannot write this image format");
    const bool proxy = out->supportsByteSink();
    auto staged = outputs.stage(
        path, proxy ? StagedFile::Kind::Descriptor : StagedFile::Kind::PrivateDirectory,
        "the image");
    if (!staged) return Status::failure(staged.error());
    StagedFile& file = *staged.value();
    std::optional<DescriptorSink> sink;
    if (proxy) sink.emplace(file.fd());
    const detail::ImageOutcome written =
        out->write(file.writePath().string(), layout, pixels, sink ? &*sink : nullptr);
    out.reset();
    if (sink && sink->error() != 0)
        return Status::failure(file.failureText(std::strerror(sink->error())));
    if (!written.ok) return Status::failure(file.failureText(firstLine(written.error)));
    if (auto ok = file.finish(sink ? std::optional<std::uint64_t>(sink->size()) : std::nullopt);
        !ok)
        return ok;
    return verifyImage(backend, file, layout);
}

detail::ImageAttribute textAttribute(std::string name, std::string text) {
    detail::ImageAttribute a;
    a.name = std::move(name);
    a.text = std::move(text);
    return a;
}

detail::ImageAttribute floatsAttribute(std::string name, std::vector<float> values) {
    detail::ImageAttribute a;
    a.name = std::move(name);
    a.type = detail::ImageAttribute::Type::Floats;
    a.floats = std::move(values);
    return a;
}

detail::ImageLayout rgbLayout(const RgbImage& image,
                              const std::map<std::string, std::string>& metadata) {
    detail::ImageLayout layout{image.width, image.height, 3, false, {}, {}};
    for (const auto& [key, value] : metadata)
        layout.attributes.push_back(textAttribute(key, value));
    layout.attributes.push_back(textAttribute("Software", "terracast"));
    return layout;
}

/// Degrees, minutes, seconds of |deg| (EXIF GPS rational triples).
std::vector<float> dms(double deg) {
    deg = std::abs(deg);
    const double d = std::floor(deg), m = std::floor((deg - d) * 60.0);
    const double sec = ((deg - d) * 60.0 - m) * 60.0;
    return {float(d), float(m), float(sec)};
}

void addGeotag(detail::ImageLayout& layout, const ImageGeotag& geotag) {
    auto& a = layout.attributes;
    a.push_back(textAttribute("GPS:LatitudeRef", geotag.latDeg < 0 ? "S" : "N"));
    a.push_back(floatsAttribute("GPS:Latitude", dms(geotag.latDeg)));
    a.push_back(textAttribute("GPS:LongitudeRef", geotag.lonDeg < 0 ? "W" : "E"));
    a.push_back(floatsAttribute("GPS:Longitude", dms(geotag.lonDeg)));
    detail::ImageAttribute altitudeRef;
    altitudeRef.name = "GPS:AltitudeRef";
    altitudeRef.type = detail::ImageAttribute::Type::Int;
    altitudeRef.intValue = geotag.altitudeMeters < 0 ? 1 : 0;
    a.push_back(std::move(altitudeRef));
    a.push_back(floatsAttribute("GPS:Altitude", {float(std::abs(geotag.altitudeMeters))}));
    double heading = std::fmod(geotag.headingDeg, 360.0);
    if (heading < 0) heading += 360.0;
    a.push_back(textAttribute("GPS:ImgDirectionRef", "T"));
    a.push_back(floatsAttribute("GPS:ImgDirection", {float(heading)}));
    a.push_back(textAttribute("GPS:MapDatum", "WGS-84"));
}

}  // namespace

Status checkImagePath(const fs::path& path) {
    const std::string ext = lower(path.extension().string());
    if (ext.empty())
        return Status::failure(path.string() + ": no file extension; use .png, .jpg, .tif or .exr");
    const auto backend = detail::imageBackend();
    if (!backend) return Status::failure(path.string() + ": " + backend.error());
    if (!backend.value()->canWrite(path.string()))
        return Status::failure(path.string() + ": '" + ext +
                               "' is not an image format terracast can write");
    return checkWritableTarget(path);
}

Status stageRgbImage(OutputSet& outputs, const fs::path& path, const RgbImage& image,
                     const std::map<std::string, std::string>& metadata,
                     const ImageGeotag* geotag) {
    detail::ImageLayout layout = rgbLayout(image, metadata);
    if (geotag) addGeotag(layout, *geotag);
    return stageWith(outputs, path, layout, image.rgb.data());
}

Status stageFloatImage(OutputSet& outputs, const fs::path& path, int width, int height,
                       const std::vector<float>& values, const std::string& channelName) {
    detail::ImageLayout layout{width, height, 1, true, {channelName}, {}};
    layout.attributes.push_back(textAttribute("Software", "terracast"));
    return stageWith(outputs, path, layout, values.data());
}

Status writeRgbImage(const fs::path& path, const RgbImage& image,
                     const std::map<std::string, std::string>& metadata) {
    OutputSet outputs;
    if (auto ok = stageRgbImage(outputs, path, image, metadata); !ok) return ok;
    return outputs.commit();
}

Status writeRgbImage(const fs::path& path, const RgbImage& image,
                     const std::map<std::string, std::string>& metadata,
                     const ImageGeotag& geotag) {
    OutputSet outputs;
    if (auto ok = stageRgbImage(outputs, path, image, metadata, &geotag); !ok) return ok;
    return outputs.commit();
}

Status writeFloatImage(const fs::path& path, int width, int height,
                       const std::vector<float>& values, const std::string& channelName) {
    OutputSet outputs;
    if (auto ok = stageFloatImage(outputs, path, width, height, values, channelName); !ok)
        return ok;
    return outputs.commit();
}

}  // namespace terracast::io
