#pragma once
// One band of values on a DEM's own grid (same size, geotransform and CRS) as a
// GeoTIFF: what `terracast viewshed` writes.

#include <array>
#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <terracast/core/Result.h>

namespace terracast::io {

/// The band's type and how a value goes into it.
enum class GridRasterType {
    Byte,     ///< values rounded and clamped to 0..255
    UInt16,   ///< values rounded and clamped to 0..65535
    Float32,  ///< values as they are
};

struct GridRasterSpec {
    int width = 0, height = 0;
    std::array<double, 6> geoTransform{0, 1, 0, 0, 0, -1};
    std::string crsWkt;  ///< empty: no CRS
    GridRasterType type = GridRasterType::Byte;
    double nodata = 0;  ///< written where a value is NaN; declared as the band's nodata
    std::string description;  ///< the band's description
    std::string unit;         ///< the band's unit type ("m"), may be empty
    std::map<std::string, std::string> metadata;
};

/// Writes `values` (row-major, width × height; NaN = nodata) as a tiled, DEFLATE
/// compressed GeoTIFF at `path`, created safely and checked (StagedFile.h) before it
/// is renamed into place. The error names the file.
Status writeGridRaster(const std::filesystem::path& path, const GridRasterSpec& spec,
                       const std::vector<float>& values);
/// The same, with the values already in the band's type (Byte, UInt16): written as
/// they are, `spec.nodata` marking nodata among them.
Status writeGridRaster(const std::filesystem::path& path, const GridRasterSpec& spec,
                       const std::vector<std::uint8_t>& values);
Status writeGridRaster(const std::filesystem::path& path, const GridRasterSpec& spec,
                       const std::vector<std::uint16_t>& values);

}  // namespace terracast::io
