#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>

#include <terracast/core/Result.h>
#include <terracast/io/Mosaic.h>

namespace terracast::io {

/// Checks, before any work, that `path` can be written as a GeoTIFF: a .tif/.tiff
/// name in a directory that exists and is writable.
Status checkGeoTiffPath(const std::filesystem::path& path);

/// Writes an RGBA8 GeoTIFF (band 4 an unassociated alpha: 0 = no data there), tiled
/// and DEFLATE-compressed, with a geotransform and CRS, in row strips. The file is
/// written to `<name>.tmp.<pid>.tif` and renamed by commit(); a writer destroyed
/// without commit removes it. Move-only.
class RgbaGeoTiffWriter {
  public:
    static Result<RgbaGeoTiffWriter> create(const std::filesystem::path& path, int width,
                                            int height, const std::array<double, 6>& geoTransform,
                                            const std::string& crsWkt);
    RgbaGeoTiffWriter(RgbaGeoTiffWriter&&) noexcept;
    RgbaGeoTiffWriter& operator=(RgbaGeoTiffWriter&&) = delete;
    ~RgbaGeoTiffWriter();

    /// Rows [row0, row0 + rows), pixel-interleaved RGBA, `width` pixels per row.
    Status writeRows(int row0, int rows, const std::uint8_t* rgba);
    /// Closes the file (GDAL flushes it) and renames it to the final path.
    Status commit();

  private:
    RgbaGeoTiffWriter() = default;
    std::filesystem::path _path, _tmp;
    int _width = 0;
    GdalDatasetPtr _dataset;
};

}  // namespace terracast::io
