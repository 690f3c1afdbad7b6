#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <terracast/core/Renderer.h>
#include <terracast/core/Result.h>

namespace terracast::io {

/// Checks, before any work, that `path` can be written as an image: a format
/// OpenImageIO knows by its extension, in a directory that exists and is writable.
Status checkImagePath(const std::filesystem::path& path);

/// Writes an 8-bit RGB image (PNG, JPEG, TIFF, EXR, ... by extension) through
/// OpenImageIO. `metadata` becomes text attributes (e.g. "terracast:camera").
/// Writes to a temporary name beside the target and renames: no half-written file.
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

}  // namespace terracast::io
