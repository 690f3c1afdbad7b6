#include <terracast/io/GridRaster.h>

#include <algorithm>
#include <cmath>
#include <cstdint>

#include <cpl_string.h>
#include <gdal_priv.h>
#include <ogr_spatialref.h>

#include <terracast/io/GdalError.h>
#include <terracast/io/OutputSet.h>

#include "IoSupport.h"

namespace terracast::io {

Status writeGridRaster(const std::filesystem::path& path, const GridRasterSpec& spec,
                       const std::vector<float>& values) {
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
    // One row at a time in the band's type (NaN becomes the nodata value).
    const double lo = 0.0;
    const double hi = spec.type == GridRasterType::Byte     ? 255.0
                      : spec.type == GridRasterType::UInt16 ? 65535.0
                                                            : 0.0;
    std::vector<float> row(std::size_t(spec.width));
    for (int j = 0; j < spec.height && ok; ++j) {
        for (int i = 0; i < spec.width; ++i) {
            float v = values[std::size_t(j) * std::size_t(spec.width) + std::size_t(i)];
            if (std::isnan(v))
                v = float(spec.nodata);
            else if (spec.type != GridRasterType::Float32)
                v = float(std::clamp(std::round(double(v)), lo, hi));
            row[std::size_t(i)] = v;
        }
        ok = band->RasterIO(GF_Write, 0, j, spec.width, 1, row.data(), spec.width, 1, GDT_Float32,
                            0, 0, nullptr) == CE_None;
    }
    GDALClose(ds);  // flushes; a failure shows up as a captured error
    if (!errors.lastError().empty()) ok = false;
    if (!ok) return fail("GDAL failed");
    if (auto done = file.finish(); !done) return done;
    if (auto checked = detail::verifyGdalRaster(file, spec.width, spec.height, 1); !checked)
        return checked;
    return outputs.commit();
}

}  // namespace terracast::io
