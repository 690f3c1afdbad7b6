#pragma once
// Generated imagery for the imagery and ortho tests, and an independent reference:
// bilinear sampling of a source raster with GDAL at a WGS84 lon/lat or CRS point.

#include <array>
#include <cmath>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <gdal.h>
#include <gdal_utils.h>
#include <ogr_spatialref.h>

#include <catch2/catch.hpp>

#include <terracast/io/GdalError.h>

namespace terracast::test {

/// Writes a GeoTIFF with `bands` bands of `type`; value(c, r, band) gives each
/// sample (band 0-based). `epsg` 0: no CRS.
inline void writeRaster(const std::string& path, int width, int height, int bands,
                        GDALDataType type, const std::array<double, 6>& gt, int epsg,
                        const std::function<double(int, int, int)>& value,
                        std::optional<double> nodata = std::nullopt,
                        GDALColorTableH palette = nullptr) {
    io::ensureGdalRegistered();
    GDALDriverH driver = GDALGetDriverByName("GTiff");
    REQUIRE(driver);
    GDALDatasetH ds = GDALCreate(driver, path.c_str(), width, height, bands, type, nullptr);
    REQUIRE(ds);
    GDALSetGeoTransform(ds, const_cast<double*>(gt.data()));
    if (epsg) {
        OGRSpatialReference srs;
        srs.importFromEPSG(epsg);
        GDALSetSpatialRef(ds, OGRSpatialReference::ToHandle(&srs));
    }
    std::vector<double> row(static_cast<std::size_t>(width));
    for (int b = 0; b < bands; ++b) {
        GDALRasterBandH band = GDALGetRasterBand(ds, b + 1);
        if (nodata) GDALSetRasterNoDataValue(band, *nodata);
        if (palette && b == 0) {
            GDALSetRasterColorTable(band, palette);
            GDALSetRasterColorInterpretation(band, GCI_PaletteIndex);
        }
        for (int r = 0; r < height; ++r) {
            for (int c = 0; c < width; ++c) row[std::size_t(c)] = value(c, r, b);
            REQUIRE(GDALRasterIO(band, GF_Write, 0, r, width, 1, row.data(), width, 1, GDT_Float64,
                                 0, 0) == CE_None);
        }
    }
    GDALClose(ds);
}

/// Writes band `band` (1-based) of `source` as a single-band GeoTIFF `path` with the
/// same grid, CRS and data type (gdal_translate -b), as Landsat ships its bands.
inline void writeBandFile(const std::string& source, int band, const std::string& path) {
    io::ensureGdalRegistered();
    GDALDatasetH src = GDALOpen(source.c_str(), GA_ReadOnly);
    REQUIRE(src);
    const std::string b = std::to_string(band);
    const char* const args[] = {"-of", "GTiff", "-b", b.c_str(), nullptr};
    GDALTranslateOptions* options = GDALTranslateOptionsNew(const_cast<char**>(args), nullptr);
    REQUIRE(options);
    GDALDatasetH out = GDALTranslate(path.c_str(), src, options, nullptr);
    GDALTranslateOptionsFree(options);
    REQUIRE(out);
    GDALClose(out);
    GDALClose(src);
}

/// A raster opened read-only and sampled bilinearly in its own pixel space, with
/// positions given in WGS84 lon/lat or its own CRS: the reference the tests compare
/// terracast's draped colours with. Samples are the centres of GDAL pixels.
class ReferenceSampler {
  public:
    explicit ReferenceSampler(const std::string& path) {
        io::ensureGdalRegistered();
        _ds = GDALOpen(path.c_str(), GA_ReadOnly);
        REQUIRE(_ds);
        _w = GDALGetRasterXSize(_ds);
        _h = GDALGetRasterYSize(_ds);
        REQUIRE(GDALGetGeoTransform(_ds, _gt.data()) == CE_None);
        REQUIRE(GDALInvGeoTransform(_gt.data(), _inv.data()));
        _srs.importFromWkt(GDALGetProjectionRef(_ds));
        _srs.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
        _wgs84.SetWellKnownGeogCS("WGS84");
        _wgs84.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
        _fromLonLat.reset(OGRCreateCoordinateTransformation(&_wgs84, &_srs));
        REQUIRE(_fromLonLat);
    }
    ~ReferenceSampler() { GDALClose(_ds); }
    ReferenceSampler(const ReferenceSampler&) = delete;
    ReferenceSampler& operator=(const ReferenceSampler&) = delete;

    /// The raster's CRS coordinates of a WGS84 lon/lat.
    std::array<double, 2> crsFromLonLat(double lon, double lat) const {
        double x = lon, y = lat;
        REQUIRE(_fromLonLat->Transform(1, &x, &y));
        return {x, y};
    }
    /// Pixel-space position (GDAL: pixel edges at integers) of CRS coordinates.
    std::array<double, 2> pixelOf(double x, double y) const {
        return {_inv[0] + _inv[1] * x + _inv[2] * y, _inv[3] + _inv[4] * x + _inv[5] * y};
    }
    /// Band `band` (1-based) bilinear at CRS (x, y); nullopt within one pixel of
    /// the raster's edge (where the reference would need a convention).
    std::optional<double> bilinearCrs(int band, double x, double y) const {
        const auto p = pixelOf(x, y);
        const double sx = p[0] - 0.5, sy = p[1] - 0.5;  // sample space
        const int c0 = int(std::floor(sx)), r0 = int(std::floor(sy));
        if (c0 < 1 || r0 < 1 || c0 + 2 >= _w || r0 + 2 >= _h) return std::nullopt;
        double v[4];
        REQUIRE(GDALRasterIO(GDALGetRasterBand(_ds, band), GF_Read, c0, r0, 2, 2, v, 2, 2,
                             GDT_Float64, 0, 0) == CE_None);
        const double u = sx - c0, t = sy - r0;
        return (1 - u) * (1 - t) * v[0] + u * (1 - t) * v[1] + (1 - u) * t * v[2] + u * t * v[3];
    }
    std::optional<double> bilinearLonLat(int band, double lon, double lat) const {
        const auto p = crsFromLonLat(lon, lat);
        return bilinearCrs(band, p[0], p[1]);
    }
    /// Bilinear at (x, y) in another CRS (WKT), e.g. a DEM's.
    std::optional<double> bilinearFrom(const std::string& crsWkt, int band, double x,
                                       double y) const {
        if (crsWkt != _fromWkt) {
            OGRSpatialReference from;
            REQUIRE(from.importFromWkt(crsWkt.c_str()) == OGRERR_NONE);
            from.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
            _fromOther.reset(OGRCreateCoordinateTransformation(&from, &_srs));
            REQUIRE(_fromOther);
            _fromWkt = crsWkt;
        }
        REQUIRE(_fromOther->Transform(1, &x, &y));
        return bilinearCrs(band, x, y);
    }
    int width() const { return _w; }
    int height() const { return _h; }
    const std::array<double, 6>& geoTransform() const { return _gt; }
    GDALDatasetH dataset() const { return _ds; }

  private:
    GDALDatasetH _ds = nullptr;
    int _w = 0, _h = 0;
    std::array<double, 6> _gt{}, _inv{};
    OGRSpatialReference _srs, _wgs84;
    std::unique_ptr<OGRCoordinateTransformation> _fromLonLat;
    mutable std::string _fromWkt;
    mutable std::unique_ptr<OGRCoordinateTransformation> _fromOther;
};

/// A smooth, structured test colour (periods of 10+ pixels: bilinear resampling twice
/// stays within a few levels of resampling once).
inline double testPattern(int c, int r, int band) {
    const double x = c, y = r;
    switch (band % 3) {
        case 0:
            return 127.5 + 120.0 * std::sin(x / 9.0) * std::cos(y / 13.0);
        case 1:
            return 127.5 + 120.0 * std::sin((x + y) / 17.0);
        default:
            return 40.0 + 0.5 * x + 0.4 * y;
    }
}

}  // namespace terracast::test
