#include <terracast/io/GridRaster.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <type_traits>

#include <cpl_string.h>
#include <gdal_priv.h>
#include <ogr_spatialref.h>

#include <terracast/io/GdalError.h>
#include <terracast/io/OutputSet.h>

#include "IoSupport.h"

namespace terracast::io {

namespace {

/// writeGridRaster() for values of type V: floats converted to the band's type,
/// integers written as they are (in a band of their own type).
template <class V>
Status writeValues(const std::filesystem::path& path, const GridRasterSpec& spec,
                   const std::vector<V>& values) {
    ensureGdalRegistered();
    GdalErrorCapture errors;
    const std::size_t n = std::size_t(spec.width) * std::size_t(spec.height);
    if (spec.width <= 0 || spec.height <= 0 || values.size() != n)
        return Status::failure(path.string() + ": the raster's values do not match its size");
    GDALDriver* driver = GetGDALDriverManager()->GetDriverByName("GTiff");
    if (!driver) return Status::failure(path.string() + ": GDAL has no GTiff driver");
    OutputSet outputs;
    auto staged = outputs.stage(path, StagedFile::Kind::PrivateDirectory, "the raster");
    if (!staged) return Status::failure(staged.error());
    StagedFile& file = *staged.value();
    const GDALDataType type = spec.type == GridRasterType::Byte     ? GDT_Byte
                              : spec.type == GridRasterType::UInt16 ? GDT_UInt16
                                                                    : GDT_Float32;
    CPLStringList options;
    options.SetNameValue("COMPRESS", "DEFLATE");
    options.SetNameValue("TILED", "YES");
    options.SetNameValue("BIGTIFF", "IF_SAFER");
    auto fail = [&](const std::string& what) {
        return Status::failure(file.failureText(what + errors.detail()));
    };
    GDALDataset* ds =
        driver->Create(file.writePath().c_str(), spec.width, spec.height, 1, type, options.List());
    if (!ds) return fail("cannot create it");
    bool ok = ds->SetGeoTransform(const_cast<double*>(spec.geoTransform.data())) == CE_None;
    if (!spec.crsWkt.empty()) {
        OGRSpatialReference srs;
        ok = ok && srs.importFromWkt(spec.crsWkt.c_str()) == OGRERR_NONE &&
             ds->SetSpatialRef(&srs) == CE_None;
    }
    for (const auto& [key, value] : spec.metadata) ds->SetMetadataItem(key.c_str(), value.c_str());
    GDALRasterBand* band = ds->GetRasterBand(1);
    band->SetDescription(spec.description.c_str());
    if (!spec.unit.empty()) band->SetUnitType(spec.unit.c_str());
    ok = ok && band->SetNoDataValue(spec.nodata) == CE_None;
    // A row of blocks at a time, in the band's type (NaN becomes the nodata value),
    // each flushed when written: GDAL then reuses the blocks' memory rather than
    // caching a new block for every tile of the raster (page faults, half the time).
    int blockW = 0, blockH = 0;
    band->GetBlockSize(&blockW, &blockH);
    const int chunkRows = std::clamp(blockH, 1, spec.height);
    const std::size_t w = std::size_t(spec.width);
    auto writeRows = [&](auto zero) {
        using T = decltype(zero);
        std::vector<T> chunk(w * std::size_t(chunkRows));
        for (int j0 = 0; j0 < spec.height && ok; j0 += chunkRows) {
            const int rows = std::min(chunkRows, spec.height - j0);
            const V* from = values.data() + std::size_t(j0) * w;
            if constexpr (std::is_same_v<V, T> && std::is_integral_v<V>) {  // as they are
                std::copy(from, from + w * std::size_t(rows), chunk.begin());
            } else {
                const double hi = double(std::numeric_limits<T>::max());  // integers from 0
                for (std::size_t p = 0; p < w * std::size_t(rows); ++p) {
                    const float v = from[p];
                    if (std::isnan(v))
                        chunk[p] = T(spec.nodata);
                    else if constexpr (std::is_floating_point_v<T>)
                        chunk[p] = v;
                    else
                        chunk[p] = T(std::clamp(std::round(double(v)), 0.0, hi));
                }
            }
            ok = band->RasterIO(GF_Write, 0, j0, spec.width, rows, chunk.data(), spec.width, rows,
                                type, 0, 0, nullptr) == CE_None &&
                 band->FlushCache(false) == CE_None;
        }
    };
    if constexpr (std::is_same_v<V, float>) {
        if (spec.type == GridRasterType::Byte)
            writeRows(std::uint8_t{});
        else if (spec.type == GridRasterType::UInt16)
            writeRows(std::uint16_t{});
        else
            writeRows(float{});
    } else {
        writeRows(V{});
    }
    GDALClose(ds);  // flushes; a failure shows up as a captured error
    if (!errors.lastError().empty()) ok = false;
    if (!ok) return fail("GDAL failed");
    if (auto done = file.finish(); !done) return done;
    if (auto checked = detail::verifyGdalRaster(file, spec.width, spec.height, 1); !checked)
        return checked;
    return outputs.commit();
}

}  // namespace

Status writeGridRaster(const std::filesystem::path& path, const GridRasterSpec& spec,
                       const std::vector<float>& values) {
    return writeValues(path, spec, values);
}

Status writeGridRaster(const std::filesystem::path& path, const GridRasterSpec& spec,
                       const std::vector<std::uint8_t>& values) {
    if (spec.type != GridRasterType::Byte)
        return Status::failure(path.string() + ": bytes are written to a Byte band only");
    return writeValues(path, spec, values);
}

Status writeGridRaster(const std::filesystem::path& path, const GridRasterSpec& spec,
                       const std::vector<std::uint16_t>& values) {
    if (spec.type != GridRasterType::UInt16)
        return Status::failure(path.string() + ": UInt16 values are written to a UInt16 band only");
    return writeValues(path, spec, values);
}

}  // namespace terracast::io
