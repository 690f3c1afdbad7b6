#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <terracast/core/Shading.h>
#include <terracast/core/Result.h>
#include <terracast/io/OutputSet.h>

namespace terracast::io {

/// Checks, before any work, that `path` can be written as an image: a format
/// OpenImageIO knows by its extension, in a directory that exists and is writable,
/// and no directory, FIFO or device at `path`.
Status checkImagePath(const std::filesystem::path& path);

/// Writes an 8-bit RGB image (PNG, JPEG, TIFF, EXR, ... by extension) through
/// OpenImageIO. `metadata` becomes text attributes (e.g. "terracast:camera").
/// Stages it (stageRgbImage) and commits: no half-written file.
Status writeRgbImage(const std::filesystem::path& path, const RgbImage& image,
                     const std::map<std::string, std::string>& metadata = {});

/// Where an image was taken from, for the EXIF GPS tags of formats that carry them
/// (JPEG; OpenImageIO 2.4 writes no GPS tags to PNG or TIFF).
struct ImageGeotag {
    double latDeg = 0;
    double lonDeg = 0;
    double altitudeMeters = 0;  ///< the DEM's height reference
    double headingDeg = 0;      ///< view direction, clockwise from true north
};

/// writeRgbImage with the GPS position and view direction as EXIF GPS tags
/// (GPS:Latitude/Longitude/Altitude/ImgDirection with their Ref tags) where the
/// format has them.
Status writeRgbImage(const std::filesystem::path& path, const RgbImage& image,
                     const std::map<std::string, std::string>& metadata, const ImageGeotag& geotag);

/// Writes one float channel per pixel (row-major, width × height), e.g. the ray
/// distance in metres with +inf for sky, typically as OpenEXR.
Status writeFloatImage(const std::filesystem::path& path, int width, int height,
                       const std::vector<float>& values, const std::string& channelName);

/// Adds the image to `outputs`, written and checked but not in place until
/// outputs.commit(): OpenImageIO writes through our own descriptor (its IOProxy, for
/// every format that has one; a private directory otherwise), every write error is
/// caught even where OpenImageIO reports success (its PNG writer after ENOSPC or
/// EFBIG), the file is synced and its size checked, and it is re-opened and decoded
/// in full. `geotag` as in writeRgbImage. "<path>: cannot write the image: <why>".
Status stageRgbImage(OutputSet& outputs, const std::filesystem::path& path, const RgbImage& image,
                     const std::map<std::string, std::string>& metadata,
                     const ImageGeotag* geotag = nullptr);

/// writeFloatImage into `outputs` (see stageRgbImage).
Status stageFloatImage(OutputSet& outputs, const std::filesystem::path& path, int width, int height,
                       const std::vector<float>& values, const std::string& channelName);

}  // namespace terracast::io
