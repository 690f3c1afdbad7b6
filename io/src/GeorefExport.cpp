#include <terracast/io/GeorefExport.h>

#include <array>
#include <limits>
#include <vector>

#include <cpl_string.h>
#include <gdal_priv.h>
#include <ogr_spatialref.h>

#include <terracast/io/GdalError.h>

#include "IoSupport.h"

namespace terracast::io {

namespace fs = std::filesystem;

fs::path besideImage(const fs::path& image, const std::string& suffix) {
    fs::path p = image;
    p.replace_extension();
    p += suffix;
    return p;
}

namespace {

std::string wgs84Wkt() {
    OGRSpatialReference srs;
    srs.importFromEPSG(4326);
    char* wkt = nullptr;
    const char* const options[] = {"FORMAT=WKT2_2019", nullptr};
    srs.exportToWkt(&wkt, options);
    std::string s = wkt ? wkt : "";
    CPLFree(wkt);
    return s;
}

}  // namespace

Status stageGeorefRaster(OutputSet& outputs, const fs::path& path, const GeorefBands& bands,
                         const std::map<std::string, std::string>& metadata,
                         const std::string& elevationUnit, bool wgs84) {
    ensureGdalRegistered();
    GdalErrorCapture errors;
    const std::size_t n = std::size_t(bands.width) * std::size_t(bands.height);
    if (bands.width <= 0 || bands.height <= 0 || bands.lonDeg.size() != n ||
        bands.latDeg.size() != n || bands.elevation.size() != n || bands.distanceMeters.size() != n)
        return Status::failure(path.string() + ": georeference bands do not match the image size");
    GDALDriver* driver = GetGDALDriverManager()->GetDriverByName("GTiff");
    if (!driver) return Status::failure(path.string() + ": GDAL has no GTiff driver");
    // GDAL writes by path: into a private directory of ours (StagedFile.h).
    auto staged =
        outputs.stage(path, StagedFile::Kind::PrivateDirectory, "the georeferenced raster");
    if (!staged) return Status::failure(staged.error());
    StagedFile& file = *staged.value();
    CPLStringList options;
    options.SetNameValue("COMPRESS", "DEFLATE");
    options.SetNameValue("PREDICTOR", "3");
    options.SetNameValue("TILED", "YES");
    options.SetNameValue("INTERLEAVE", "BAND");
    options.SetNameValue("BIGTIFF", "IF_SAFER");
    auto fail = [&](const std::string& what) {
        return Status::failure(file.failureText(what + errors.detail()));
    };
    GDALDataset* ds = driver->Create(file.writePath().c_str(), bands.width, bands.height, 4,
                                     GDT_Float64, options.List());
    if (!ds) return fail("cannot create it");

    if (wgs84) {
        ds->SetMetadataItem("LONLAT_CRS", "EPSG:4326");
        ds->SetMetadataItem("LONLAT_CRS_WKT", wgs84Wkt().c_str());
        ds->SetMetadataItem("LONLAT_AXIS_ORDER", "band 1 longitude, band 2 latitude (GIS order)");
    } else {
        ds->SetMetadataItem("LONLAT_CRS", "none: the DEM has no CRS; bands 1-2 are world x/y");
    }
    ds->SetMetadataItem(
        "PIXEL_CONVENTION",
        "pixel (x, y) from the top-left; its ray passes through (x + 0.5, y + 0.5)");
    for (const auto& [key, value] : metadata) ds->SetMetadataItem(key.c_str(), value.c_str());
    struct BandSpec {
        const char* name;
        const std::vector<double>* values;
        std::string unit;
        const char* crs;
    };
    const std::array<BandSpec, 4> specs{{{"longitude", &bands.lonDeg, "deg", "EPSG:4326"},
                                         {"latitude", &bands.latDeg, "deg", "EPSG:4326"},
                                         {"elevation", &bands.elevation, elevationUnit, nullptr},
                                         {"distance", &bands.distanceMeters, "m", nullptr}}};
    bool ok = true;
    for (int b = 0; b < 4 && ok; ++b) {
        GDALRasterBand* band = ds->GetRasterBand(b + 1);
        band->SetDescription(specs[b].name);
        band->SetUnitType(specs[b].unit.c_str());
        if (specs[b].crs && wgs84) band->SetMetadataItem("CRS", specs[b].crs);
        ok = band->SetNoDataValue(std::numeric_limits<double>::quiet_NaN()) == CE_None &&
             band->RasterIO(GF_Write, 0, 0, bands.width, bands.height,
                            const_cast<double*>(specs[b].values->data()), bands.width, bands.height,
                            GDT_Float64, 0, 0, nullptr) == CE_None;
    }
    GDALClose(ds);  // flushes; a failure shows up as a captured error
    if (!errors.lastError().empty()) ok = false;
    if (!ok) return fail("GDAL failed");
    if (auto done = file.finish(); !done) return done;
    return detail::verifyGdalRaster(file, bands.width, bands.height, 4);
}

Status writeGeorefRaster(const fs::path& path, const GeorefBands& bands,
                         const std::map<std::string, std::string>& metadata,
                         const std::string& elevationUnit, bool wgs84) {
    OutputSet outputs;
    if (auto ok = stageGeorefRaster(outputs, path, bands, metadata, elevationUnit, wgs84); !ok)
        return ok;
    return outputs.commit();
}

}  // namespace terracast::io
