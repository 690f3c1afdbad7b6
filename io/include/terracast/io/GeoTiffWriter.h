#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

#include <terracast/core/Result.h>
#include <terracast/io/Mosaic.h>
#include <terracast/io/StagedFile.h>

namespace terracast::io {

/// Checks, before any work, that `path` can be written as a GeoTIFF: a .tif/.tiff
/// name in a directory that exists and is writable, and no directory, FIFO or
/// device at `path`.
Status checkGeoTiffPath(const std::filesystem::path& path);

/// Writes an RGBA8 GeoTIFF (band 4 an unassociated alpha: 0 = no data there), tiled
/// and DEFLATE-compressed, with a geotransform and CRS, in row strips. GDAL writes
/// it in a private temporary directory beside the target (StagedFile.h); commit()
/// checks it (GDAL's errors, fsync, re-opened and read back) and renames it into
/// place; a writer destroyed without commit (or a SIGINT/SIGTERM) removes it.
/// Move-only.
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
    /// Closes the file (GDAL flushes it), checks it and renames it to the final path.
    Status commit();

  private:
    RgbaGeoTiffWriter() = default;
    std::filesystem::path _path;
    int _width = 0;
    int _height = 0;
    std::optional<StagedFile> _staged;
    GdalDatasetPtr _dataset;
};

}  // namespace terracast::io
