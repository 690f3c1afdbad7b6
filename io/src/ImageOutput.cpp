#include <terracast/io/ImageOutput.h>

#include "IoSupport.h"

#include <terracast/io/GdalError.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <optional>

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>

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

/// OpenImageIO's output through our own descriptor: every short or failed write is
/// remembered, because OpenImageIO 2.4's PNG and JPEG writers report success after
/// ENOSPC or EFBIG.
class DescriptorProxy final : public OIIO::Filesystem::IOProxy {
  public:
    DescriptorProxy(int fd, const std::string& name) : IOProxy(name, Write), _fd(fd) {}
    const char* proxytype() const override { return "terracast-fd"; }
    size_t write(const void* buf, size_t size) override {
        const size_t n = pwrite(buf, size, m_pos);
        m_pos += int64_t(n);
        return n;
    }
    size_t pwrite(const void* buf, size_t size, int64_t offset) override {
        size_t done = 0;
        while (done < size) {
            const ssize_t n = ::pwrite(_fd, static_cast<const char*>(buf) + done, size - done,
                                       off_t(offset) + off_t(done));
            if (n < 0 && errno == EINTR) continue;
            if (n <= 0) {
                if (_errno == 0) _errno = n < 0 ? errno : EIO;
                break;
            }
            done += size_t(n);
        }
        _size = std::max(_size, std::uint64_t(offset) + done);
        return done;
    }
    size_t read(void*, size_t) override { return 0; }
    size_t pread(void*, size_t, int64_t) override { return 0; }
    size_t size() const override { return size_t(_size); }
    int error() const { return _errno; }
    std::uint64_t bytes() const { return _size; }

  private:
    int _fd;
    int _errno = 0;
    std::uint64_t _size = 0;
};

/// Re-opens what was written and decodes all of it: a header that reads back with
/// the size and channels written, and pixels that decode.
Status verifyImage(const StagedFile& staged, const OIIO::ImageSpec& spec) {
    // GDAL routes libtiff's messages (OpenImageIO's TIFF goes through the same
    // libtiff) to CPLError: keep them off stderr.
    GdalErrorCapture quiet;
    auto in = OIIO::ImageInput::open(staged.writePath().string());
    if (!in) {
        const std::string why = firstLine(OIIO::geterror());
        return Status::failure(
            staged.failureText("what was written does not read back (" + why + ")"));
    }
    const OIIO::ImageSpec& got = in->spec();
    if (got.width != spec.width || got.height != spec.height || got.nchannels != spec.nchannels)
        return Status::failure(staged.failureText("what was written reads back as another image"));
    // Every scanline, in strips (a 16384-pixel-square image needs no 3 GiB buffer).
    constexpr int kStrip = 64;
    std::vector<float> strip(std::size_t(got.width) * std::size_t(got.nchannels) * kStrip);
    for (int y = 0; y < got.height; y += kStrip) {
        const int end = std::min(got.height, y + kStrip);
        if (!in->read_scanlines(0, 0, y, end, 0, 0, got.nchannels, OIIO::TypeDesc::FLOAT,
                                strip.data()))
            return Status::failure(staged.failureText("what was written does not decode (" +
                                                      firstLine(in->geterror()) + ")"));
    }
    in->close();
    return success();
}

Status stageWith(OutputSet& outputs, const fs::path& path, const OIIO::ImageSpec& spec,
                 const void* pixels, OIIO::TypeDesc format) {
    if (auto status = checkImagePath(path); !status) return status;
    GdalErrorCapture quiet;  // libtiff's messages, see verifyImage
    auto out = OIIO::ImageOutput::create(path.string());
    if (!out) return Status::failure(path.string() + ": cannot write this image format");
    const bool proxy = out->supports("ioproxy");
    auto staged = outputs.stage(
        path, proxy ? StagedFile::Kind::Descriptor : StagedFile::Kind::PrivateDirectory,
        "the image");
    if (!staged) return Status::failure(staged.error());
    StagedFile& file = *staged.value();
    std::optional<DescriptorProxy> io;
    if (proxy) {
        io.emplace(file.fd(), file.writePath().string());
        out->set_ioproxy(&*io);
    }
    const bool written =
        out->open(file.writePath().string(), spec) && out->write_image(format, pixels);
    const bool closed = out->close();
    const std::string oiioError = firstLine(out->geterror());
    out.reset();
    if (io && io->error() != 0)
        return Status::failure(file.failureText(std::strerror(io->error())));
    if (!written || !closed) return Status::failure(file.failureText(oiioError));
    if (auto ok = file.finish(io ? std::optional<std::uint64_t>(io->bytes()) : std::nullopt); !ok)
        return ok;
    return verifyImage(file, spec);
}

OIIO::ImageSpec rgbSpec(const RgbImage& image, const std::map<std::string, std::string>& metadata) {
    OIIO::ImageSpec spec(image.width, image.height, 3, OIIO::TypeDesc::UINT8);
    for (const auto& [key, value] : metadata) spec.attribute(key, value);
    spec.attribute("Software", "terracast");
    return spec;
}

/// Degrees, minutes, seconds of |deg| (EXIF GPS rational triples).
std::array<float, 3> dms(double deg) {
    deg = std::abs(deg);
    const double d = std::floor(deg), m = std::floor((deg - d) * 60.0);
    const double sec = ((deg - d) * 60.0 - m) * 60.0;
    return {float(d), float(m), float(sec)};
}

void addGeotag(OIIO::ImageSpec& spec, const ImageGeotag& geotag) {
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
}

}  // namespace

Status checkImagePath(const fs::path& path) {
    const std::string ext = lower(path.extension().string());
    if (ext.empty())
        return Status::failure(path.string() + ": no file extension; use .png, .jpg, .tif or .exr");
    if (!OIIO::ImageOutput::create(path.string()))
        return Status::failure(path.string() + ": '" + ext +
                               "' is not an image format terracast can write");
    return checkWritableTarget(path);
}

Status stageRgbImage(OutputSet& outputs, const fs::path& path, const RgbImage& image,
                     const std::map<std::string, std::string>& metadata,
                     const ImageGeotag* geotag) {
    OIIO::ImageSpec spec = rgbSpec(image, metadata);
    if (geotag) addGeotag(spec, *geotag);
    return stageWith(outputs, path, spec, image.rgb.data(), OIIO::TypeDesc::UINT8);
}

Status stageFloatImage(OutputSet& outputs, const fs::path& path, int width, int height,
                       const std::vector<float>& values, const std::string& channelName) {
    OIIO::ImageSpec spec(width, height, 1, OIIO::TypeDesc::FLOAT);
    spec.channelnames = {channelName};
    spec.attribute("Software", "terracast");
    return stageWith(outputs, path, spec, values.data(), OIIO::TypeDesc::FLOAT);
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
