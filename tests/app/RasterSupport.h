#pragma once
// Reading a test's output raster whole, and where its samples are on the Earth.
#include <cstdio>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <gdal_priv.h>
#include <ogr_spatialref.h>
#include <catch2/catch.hpp>
#include <glm/glm.hpp>

namespace terracast::test {

/// A single-band raster read whole, with its georeferencing.
struct Raster {
    int width = 0, height = 0;
    double gt[6] = {};
    std::string crsWkt;
    std::vector<double> values;
    double nodata = 0;
    bool hasNodata = false;
    GDALDataType type = GDT_Unknown;
    std::string metadata(const char* key) const { return meta.count(key) ? meta.at(key) : ""; }
    std::map<std::string, std::string> meta;
    double at(int i, int j) const { return values[std::size_t(j) * std::size_t(width) + i]; }
};

inline Raster readRaster(const std::string& path) {
    GDALAllRegister();
    std::unique_ptr<GDALDataset> ds(GDALDataset::Open(path.c_str(), GDAL_OF_RASTER));
    REQUIRE(ds);
    Raster r;
    r.width = ds->GetRasterXSize();
    r.height = ds->GetRasterYSize();
    ds->GetGeoTransform(r.gt);
    if (const OGRSpatialReference* crs = ds->GetSpatialRef()) {
        char* wkt = nullptr;
        crs->exportToWkt(&wkt);
        r.crsWkt = wkt;
        CPLFree(wkt);
    }
    GDALRasterBand* band = ds->GetRasterBand(1);
    r.type = band->GetRasterDataType();
    int has = 0;
    r.nodata = band->GetNoDataValue(&has);
    r.hasNodata = has != 0;
    r.values.resize(std::size_t(r.width) * std::size_t(r.height));
    REQUIRE(band->RasterIO(GF_Read, 0, 0, r.width, r.height, r.values.data(), r.width, r.height,
                           GDT_Float64, 0, 0) == CE_None);
    if (char** md = ds->GetMetadata())
        for (int k = 0; md[k]; ++k) {
            const std::string kv = md[k];
            const auto eq = kv.find('=');
            if (eq != std::string::npos) r.meta[kv.substr(0, eq)] = kv.substr(eq + 1);
        }
    return r;
}

/// Latitude and longitude of pixel position (px, py) of a raster (GDAL's: sample
/// (i, j)'s centre is (i + ½, j + ½)).
inline glm::dvec2 latLonAt(const Raster& r, double px, double py) {
    double x = r.gt[0] + px * r.gt[1] + py * r.gt[2];
    double y = r.gt[3] + px * r.gt[4] + py * r.gt[5];
    OGRSpatialReference crs, wgs84;
    crs.importFromWkt(r.crsWkt.c_str());
    crs.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
    wgs84.SetWellKnownGeogCS("WGS84");
    wgs84.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
    std::unique_ptr<OGRCoordinateTransformation> t(OGRCreateCoordinateTransformation(&crs, &wgs84));
    REQUIRE(t);
    REQUIRE(t->Transform(1, &x, &y));
    return {y, x};
}

/// Latitude and longitude of the centre of sample (i, j) of a raster.
inline glm::dvec2 latLonOf(const Raster& r, int i, int j) { return latLonAt(r, i + 0.5, j + 0.5); }

/// "LAT,LON" or "LAT,LON,H" for the command line.
inline std::string latLon(glm::dvec2 p, double h = -1) {
    char buf[96];
    if (h >= 0)
        std::snprintf(buf, sizeof buf, "%.9f,%.9f,%.4f", p.x, p.y, h);
    else
        std::snprintf(buf, sizeof buf, "%.9f,%.9f", p.x, p.y);
    return buf;
}

}  // namespace terracast::test
