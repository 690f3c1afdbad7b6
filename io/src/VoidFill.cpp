#include "VoidFill.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include <gdal.h>
#include <gdal_alg.h>

#include <terracast/core/HeightField.h>
#include <terracast/io/GdalError.h>
#include <terracast/io/Progress.h>

namespace terracast::io::detail {

Result<FillStats> fillVoids(float* tiled, int width, int height, double maxSearchCells,
                            bool showProgress, const std::string& name) {
    using R = Result<FillStats>;
    GdalErrorCapture errors;
    const int tilesX = HeightField::tilesAcross(width);
    std::vector<float> rows;
    try {
        rows.resize(std::size_t(width) * std::size_t(height));
    } catch (const std::bad_alloc&) {
        return R::failure(name + ": --fill-voids needs " +
                          std::to_string(std::size_t(width) * std::size_t(height) * 4 >> 20) +
                          " MiB more memory for a row-major copy of the samples");
    }
    std::uint64_t before = 0;
    for (int j = 0; j < height; ++j)
        for (int i = 0; i < width; ++i) {
            const float v = tiled[HeightField::tiledIndex(i, j, tilesX)];
            rows[std::size_t(j) * std::size_t(width) + std::size_t(i)] = v;
            before += std::isnan(v);
        }
    FillStats stats;
    if (before > 0) {
        GDALDriverH mem = GDALGetDriverByName("MEM");
        if (!mem) return R::failure("GDAL has no MEM driver, needed by --fill-voids");
        GDALDatasetH ds = GDALCreate(mem, "", width, height, 0, GDT_Float32, nullptr);
        if (!ds) return R::failure(name + ": --fill-voids: cannot create a GDAL memory raster" +
                                   errors.detail());
        char pointer[64];
        std::snprintf(pointer, sizeof pointer, "DATAPOINTER=%p", static_cast<void*>(rows.data()));
        char* options[] = {pointer, nullptr};
        if (GDALAddBand(ds, GDT_Float32, options) != CE_None) {
            GDALClose(ds);
            return R::failure(name + ": --fill-voids: cannot wrap the samples" + errors.detail());
        }
        GDALRasterBandH band = GDALGetRasterBand(ds, 1);
        GDALSetRasterNoDataValue(band, std::numeric_limits<double>::quiet_NaN());
        Progress progress("terracast: filling voids of " + name, showProgress);
        const CPLErr err = GDALFillNodata(band, nullptr, maxSearchCells, 0, 0, nullptr,
                                          Progress::gdalCallback, &progress);
        GDALClose(ds);
        if (err != CE_None)
            return R::failure(name + ": --fill-voids failed" + errors.detail());
    }
    stats.min = std::numeric_limits<double>::infinity();
    stats.max = -std::numeric_limits<double>::infinity();
    std::uint64_t after = 0;
    for (int j = 0; j < height; ++j)
        for (int i = 0; i < width; ++i) {
            const float v = rows[std::size_t(j) * std::size_t(width) + std::size_t(i)];
            tiled[HeightField::tiledIndex(i, j, tilesX)] = v;
            if (std::isnan(v)) {
                ++after;
            } else {
                ++stats.valid;
                stats.min = std::min(stats.min, double(v));
                stats.max = std::max(stats.max, double(v));
            }
        }
    stats.filled = before - after;
    stats.remaining = after;
    return R(stats);
}

}  // namespace terracast::io::detail
