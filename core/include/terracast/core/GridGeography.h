#pragma once

#include <optional>

#include <glm/glm.hpp>

namespace terracast {

/// A grid whose sample columns are meridians and rows parallels on WGS84:
/// longitude = lon0Deg + dLonDeg · i, latitude = lat0Deg + dLatDeg · j at grid
/// position (i, j) (sample (i, j) at (i, j)), exactly.
struct LonLatAxes {
    double lon0Deg = 0;
    double dLonDeg = 1;
    double lat0Deg = 0;
    double dLatDeg = -1;
};

/// Where a grid lies on the Earth: grid position ↔ WGS84 longitude and latitude,
/// the exact maps of the DEM's CRS and geotransform (io implements them with
/// PROJ). What the round Earth (Globe) builds its fast maps from.
/// @attention Implementations are thread-safe.
class GridGeography {
  public:
    virtual ~GridGeography() = default;
    /// WGS84 (lonDeg, latDeg) of grid position (i, j); NaN where the CRS has none.
    virtual glm::dvec2 lonLatFromGrid(glm::dvec2 grid) const = 0;
    /// Grid position of WGS84 (lonDeg, latDeg); NaN where the CRS has none. For a
    /// geographic grid the longitude is taken within half a turn of the grid's.
    virtual glm::dvec2 gridFromLonLat(glm::dvec2 lonLatDeg) const = 0;
    /// The grid's axes when it is a plain longitude/latitude grid on WGS84 (the maps
    /// above are then this affine map, and the round Earth needs no lattice).
    virtual std::optional<LonLatAxes> lonLatAxes() const { return std::nullopt; }
};

/// A GridGeography that is a plain longitude/latitude grid (tests; io uses it for
/// EPSG:4326-like DEMs, SRTM among them).
class LonLatGridGeography final : public GridGeography {
  public:
    /// `width`: samples per row (longitudes are unwrapped about the grid's centre).
    LonLatGridGeography(const LonLatAxes& axes, int width)
        : _axes(axes), _centreLonDeg(axes.lon0Deg + axes.dLonDeg * 0.5 * double(width - 1)) {}
    glm::dvec2 lonLatFromGrid(glm::dvec2 g) const override {
        return {_axes.lon0Deg + _axes.dLonDeg * g.x, _axes.lat0Deg + _axes.dLatDeg * g.y};
    }
    glm::dvec2 gridFromLonLat(glm::dvec2 ll) const override;
    std::optional<LonLatAxes> lonLatAxes() const override { return _axes; }

  private:
    LonLatAxes _axes;
    double _centreLonDeg;
};

}  // namespace terracast
