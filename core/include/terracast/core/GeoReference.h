#pragma once

#include <glm/glm.hpp>

namespace terracast {

/// Maps geodetic positions to the world frame and back.
///
/// Geodetic: longitude and latitude in degrees on WGS84, height in metres in the
/// DEM's height reference (not exaggerated). World: see GridFrame.
/// Implementations live where the CRS machinery lives (io/ uses GDAL/PROJ); core
/// only needs this interface.
class GeoReference {
  public:
    virtual ~GeoReference() = default;
    /// (lonDeg, latDeg, heightMeters) → world position (z not exaggerated).
    virtual glm::dvec3 worldFromLonLatHeight(glm::dvec3 lonLatHeight) const = 0;
    /// World position (z not exaggerated) → (lonDeg, latDeg, heightMeters).
    virtual glm::dvec3 lonLatHeightFromWorld(glm::dvec3 world) const = 0;
    /// True when positions are real geography; false for a DEM without CRS, where
    /// "longitude/latitude" are world x/y in pixel units.
    virtual bool isGeographic() const { return true; }
    /// World x, y (metres) → coordinates in the DEM's own CRS (x = easting or
    /// longitude, in CRS units). Default: the x, y of lonLatHeightFromWorld.
    virtual glm::dvec2 crsFromWorld(glm::dvec2 worldXY) const {
        const glm::dvec3 p = lonLatHeightFromWorld(glm::dvec3(worldXY, 0.0));
        return {p.x, p.y};
    }
};

/// A GeoReference for tests and DEMs without CRS: world x = lon · metersPerUnitX,
/// world y = lat · metersPerUnitY (a plain scale, no geodesy).
class PlainGeoReference final : public GeoReference {
  public:
    PlainGeoReference(double metersPerUnitX = 1.0, double metersPerUnitY = 1.0,
                      bool geographic = false)
        : _sx(metersPerUnitX), _sy(metersPerUnitY), _geographic(geographic) {}
    glm::dvec3 worldFromLonLatHeight(glm::dvec3 p) const override {
        return {p.x * _sx, p.y * _sy, p.z};
    }
    glm::dvec3 lonLatHeightFromWorld(glm::dvec3 w) const override {
        return {w.x / _sx, w.y / _sy, w.z};
    }
    bool isGeographic() const override { return _geographic; }

  private:
    double _sx, _sy;
    bool _geographic;
};

}  // namespace terracast
