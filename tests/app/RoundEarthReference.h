#pragma once
// An independent reference for the round Earth (issue 12's check, written apart from
// the caster): a pixel's ray built from the README's camera convention in the
// camera's east-north-up frame (GeographicLib's own), marched as a straight line in
// ECEF over WGS84 through the DEM as GDAL reads it, samples and CRS. At a point of
// geodetic longitude, latitude and height h the DEM's height is the two-triangle
// interpolation (DESIGN.md) at the grid position of that longitude and latitude
// (GDAL pixel centres, PROJ for a projected CRS); the ray is in the terrain where h
// is below it. None of terracast's geometry is used.

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <gdal_priv.h>
#include <ogr_spatialref.h>
#include <GeographicLib/Geocentric.hpp>
#include <catch2/catch.hpp>
#include <glm/glm.hpp>

namespace terracast::test {

struct ReferencePose {
    double latDeg, lonDeg, heightMeters, headingDeg, pitchDeg, rollDeg;
    double fovYDeg;
    int width, height;
};

class RoundEarthReference {
  public:
    /// `dem`: one raster GDAL opens (a VRT for several files).
    explicit RoundEarthReference(const std::string& dem) {
        GDALAllRegister();
        std::unique_ptr<GDALDataset> ds(GDALDataset::Open(dem.c_str(), GDAL_OF_RASTER));
        REQUIRE(ds);
        _w = ds->GetRasterXSize();
        _h = ds->GetRasterYSize();
        REQUIRE(ds->GetGeoTransform(_gt) == CE_None);
        GDALRasterBand* band = ds->GetRasterBand(1);
        _samples.resize(std::size_t(_w) * std::size_t(_h));
        REQUIRE(band->RasterIO(GF_Read, 0, 0, _w, _h, _samples.data(), _w, _h, GDT_Float32, 0, 0) ==
                CE_None);
        int hasNodata = 0;
        const double nodata = band->GetNoDataValue(&hasNodata);
        _hMin = std::numeric_limits<double>::infinity();
        _hMax = -_hMin;
        for (float& v : _samples) {
            if (!std::isfinite(v) || (hasNodata && v == float(nodata)) || std::abs(v) > 1e8) {
                v = std::numeric_limits<float>::quiet_NaN();
                continue;
            }
            _hMin = std::min(_hMin, double(v));
            _hMax = std::max(_hMax, double(v));
        }
        const OGRSpatialReference* crs = ds->GetSpatialRef();
        REQUIRE(crs);
        _geographic = crs->IsGeographic() != 0;
        OGRSpatialReference wgs84;
        wgs84.SetWellKnownGeogCS("WGS84");
        wgs84.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
        OGRSpatialReference target(*crs);
        target.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
        if (!_geographic) {
            _toCrs.reset(OGRCreateCoordinateTransformation(&wgs84, &target));
            REQUIRE(_toCrs);
        }
        // The march's step: a quarter of the smaller cell side on the ground.
        const double det = _gt[1] * _gt[5] - _gt[2] * _gt[4];
        _inv[0] = _gt[5] / det;
        _inv[1] = -_gt[2] / det;
        _inv[2] = -_gt[4] / det;
        _inv[3] = _gt[1] / det;
        double side = std::min(std::hypot(_gt[1], _gt[4]), std::hypot(_gt[2], _gt[5]));
        if (_geographic) {
            const double latC = _gt[3] + _gt[5] * 0.5 * _h;
            side *= 111e3 * std::max(0.05, std::cos(latC * M_PI / 180.0));
        }
        _step = std::clamp(0.25 * side, 1.0, 200.0);
    }

    double minHeight() const { return _hMin; }
    double maxHeight() const { return _hMax; }

    /// The ECEF ray of image-plane point (px, py) (the README's convention).
    void pixelRay(const ReferencePose& p, double px, double py, glm::dvec3& origin,
                  glm::dvec3& dir) const {
        const auto& earth = GeographicLib::Geocentric::WGS84();
        std::vector<double> m(9);
        earth.Forward(p.latDeg, p.lonDeg, p.heightMeters, origin.x, origin.y, origin.z, m);
        // m: rotation from (east, north, up) to ECEF, row-major.
        const glm::dvec3 east(m[0], m[3], m[6]), north(m[1], m[4], m[7]), up(m[2], m[5], m[8]);
        const double h = p.headingDeg * M_PI / 180.0, pitch = p.pitchDeg * M_PI / 180.0;
        const double roll = p.rollDeg * M_PI / 180.0;
        const glm::dvec3 forward =
            std::cos(pitch) * (std::cos(h) * north + std::sin(h) * east) + std::sin(pitch) * up;
        const glm::dvec3 right0 = std::cos(h) * east - std::sin(h) * north;
        const glm::dvec3 up0 = glm::normalize(glm::cross(right0, forward));
        const glm::dvec3 right = std::cos(roll) * right0 - std::sin(roll) * up0;
        const glm::dvec3 upv = std::sin(roll) * right0 + std::cos(roll) * up0;
        const double tanY = std::tan(p.fovYDeg * M_PI / 360.0);
        const double tanX = tanY * double(p.width) / double(p.height);
        const double sx = (2.0 * px / p.width - 1.0) * tanX,
                     sy = (1.0 - 2.0 * py / p.height) * tanY;
        dir = glm::normalize(forward + sx * right + sy * upv);
    }

    /// The DEM's surface height at a longitude and latitude; nullopt off the grid or
    /// in a hole.
    std::optional<double> terrainAt(double lonDeg, double latDeg) const {
        double x = lonDeg, y = latDeg;
        if (_toCrs && !_toCrs->Transform(1, &x, &y)) return std::nullopt;
        if (_geographic) {
            // Longitudes within half a turn of the grid's centre.
            const double centre = _gt[0] + _gt[1] * 0.5 * _w;
            x += 360.0 * std::round((centre - x) / 360.0);
        }
        const double dx = x - _gt[0], dy = y - _gt[3];
        const double gi = _inv[0] * dx + _inv[1] * dy - 0.5, gj = _inv[2] * dx + _inv[3] * dy - 0.5;
        if (!(gi >= 0.0 && gj >= 0.0 && gi <= _w - 1 && gj <= _h - 1)) return std::nullopt;
        const int i = std::min(int(gi), _w - 2), j = std::min(int(gj), _h - 2);
        const double u = gi - i, v = gj - j;
        auto at = [&](int a, int b) { return double(_samples[std::size_t(b) * _w + a]); };
        const double h00 = at(i, j), h10 = at(i + 1, j), h01 = at(i, j + 1), h11 = at(i + 1, j + 1);
        if (std::isnan(h00 + h10 + h01 + h11)) return std::nullopt;
        if (u >= v) return h00 + (h10 - h00) * u + (h11 - h10) * v;
        return h00 + (h11 - h01) * u + (h01 - h00) * v;
    }

    /// Distance along the unit ray to where it first crosses the surface (the
    /// union of the cells' triangles: from above, or from below after passing under
    /// it through a hole), or +inf. A ray that enters valid terrain from a hole
    /// while below its height has not crossed the surface there. `fine`: steps of
    /// 0.05 % of the distance (1 cm to 10 m) instead of 0.2 % (5 cm to a quarter
    /// cell), for thin grazes (the opt-in sweep of TestRoundEarth.cpp).
    double hitDistance(glm::dvec3 origin, glm::dvec3 dir, double tMax, bool fine = false) const {
        const auto& earth = GeographicLib::Geocentric::WGS84();
        struct State {
            bool valid = false, above = false;
            double margin = 0;  // height above the highest sample
        };
        auto stateAt = [&](double t) {
            const glm::dvec3 p = origin + t * dir;
            double lat = 0, lon = 0, h = 0;
            earth.Reverse(p.x, p.y, p.z, lat, lon, h);
            State s;
            s.margin = h - _hMax;
            const auto ground = terrainAt(lon, lat);
            s.valid = ground.has_value();
            s.above = s.valid && h > *ground;
            return s;
        };
        // Start where the ray enters the sphere through the highest point.
        const double r = earth.EquatorialRadius() + _hMax + 10.0;
        const double b = glm::dot(origin, dir), c = glm::dot(origin, origin) - r * r;
        const double disc = b * b - c;
        if (disc < 0.0) return std::numeric_limits<double>::infinity();
        double t = std::max(0.0, -b - std::sqrt(disc));
        const double tOut = std::min(tMax, -b + std::sqrt(disc));
        double prevT = t;
        State prev = stateAt(t);
        while (t <= tOut) {
            // Height changes at most a metre per metre along a line: far above the
            // highest sample the ray may skip ahead. Near the camera the step is a
            // fifth of a percent of the distance (at least 5 cm): a grazing ray from
            // just above the ground dips under it for centimetres to metres, which a
            // quarter cell steps over.
            const double step = fine ? std::clamp(5e-4 * t, 0.01, std::min(_step, 10.0))
                                     : std::min(_step, std::max(0.05, 2e-3 * t));
            t += std::max(step, prev.margin > 0.0 ? prev.margin : 0.0);
            const State s = stateAt(t);
            if (s.valid && prev.valid && s.above != prev.above) {
                // The crossing lies in (prevT, t]: bisect on the side of the surface.
                double lo = prevT, hi = t;
                for (int k = 0; k < 40 && hi - lo > 1e-4; ++k) {
                    const double mid = 0.5 * (lo + hi);
                    const State m = stateAt(mid);
                    (m.valid && m.above == prev.above ? lo : hi) = mid;
                }
                return hi;
            }
            prevT = t;
            prev = s;
        }
        return std::numeric_limits<double>::infinity();
    }

  private:
    int _w = 0, _h = 0;
    double _gt[6] = {};
    double _inv[4] = {};
    std::vector<float> _samples;
    double _hMin = 0, _hMax = 0, _step = 10;
    bool _geographic = false;
    std::unique_ptr<OGRCoordinateTransformation> _toCrs;
};

}  // namespace terracast::test
