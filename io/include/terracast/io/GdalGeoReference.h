#pragma once

#include <array>
#include <memory>
#include <mutex>
#include <optional>
#include <string>

#include <glm/glm.hpp>

#include <terracast/core/GeoReference.h>
#include <terracast/core/GridFrame.h>
#include <terracast/core/GridGeography.h>
#include <terracast/core/Result.h>

class OGRSpatialReference;
class OGRCoordinateTransformation;

namespace terracast::io {

/// What a CRS is called and which EPSG code identifies it.
struct CrsDescription {
    std::string name;         ///< OGRSpatialReference::GetName; empty without CRS
    std::optional<int> epsg;  ///< declared, else the best FindMatches candidate (>= 70 %)
    int epsgConfidence = 0;   ///< 100 when declared; FindMatches' confidence otherwise
    bool geographic = false;  ///< degrees (vs projected)
};

/// Describes `crsWkt` (empty: no CRS). A CRS with no declared code (e.g. a BOUNDCRS
/// with +towgs84) is matched against the EPSG database; ties between equally good
/// candidates go to the lowest code.
CrsDescription describeCrs(const std::string& crsWkt);

/// The world frame of a GDAL raster (DESIGN.md "World frame and geodesy").
///
/// - Projected CRS: world x, y = CRS coordinates × the linear unit (metres) minus
///   the CRS coordinates of the grid centre.
/// - Geographic CRS: world x = (lon − lon0)·kx, y = (lat − lat0)·ky, with kx, ky the
///   metres per degree at the centre latitude on the WGS84 ellipsoid (GeographicLib).
///   Earth curvature is ignored.
/// - No CRS: world = geotransform coordinates minus the grid centre, "lon/lat" are
///   these world coordinates (pixel units when there is no geotransform either).
/// WGS84 lon/lat reach the DEM's CRS through OGRCoordinateTransformation
/// (traditional GIS axis order: x = lon, y = lat). Thread-safe.
///
/// It is also the grid's GridGeography (grid ↔ WGS84 lon/lat through the
/// geotransform and PROJ), from which the round Earth's Globe is built.
class GdalGeoReference final : public GeoReference, public GridGeography {
  public:
    /// `crsWkt` empty: no CRS. `geoTransform` is GDAL's (pixel-is-area) for the
    /// `width` × `height` samples. Fails (naming `name`) when the CRS cannot be
    /// parsed or transformed to/from WGS84.
    static Result<std::shared_ptr<GdalGeoReference>> create(
        const std::string& name, const std::string& crsWkt,
        const std::array<double, 6>& geoTransform, int width, int height);
    ~GdalGeoReference() override;

    glm::dvec3 worldFromLonLatHeight(glm::dvec3 lonLatHeight) const override;
    glm::dvec3 lonLatHeightFromWorld(glm::dvec3 world) const override;
    bool isGeographic() const override { return _hasCrs; }

    bool hasCrs() const { return _hasCrs; }
    /// True when the DEM's CRS is geographic (degrees).
    bool geographicCrs() const { return _geographicCrs; }

    /// CRS coordinates (CRS units, x = easting or longitude) ↔ world metres.
    glm::dvec2 worldFromCrs(glm::dvec2 crs) const;
    glm::dvec2 crsFromWorld(glm::dvec2 world) const override;
    /// WGS84 (lonDeg, latDeg) ↔ CRS coordinates; NaN where PROJ cannot transform.
    /// Without CRS both are the identity on world coordinates.
    glm::dvec2 crsFromLonLat(glm::dvec2 lonLatDeg) const;
    glm::dvec2 lonLatFromCrs(glm::dvec2 crs) const;
    /// CRS coordinates of grid space (i, j) (sample (i, j) at i, j), and back.
    glm::dvec2 crsFromGrid(glm::dvec2 ij) const;
    glm::dvec2 gridFromCrs(glm::dvec2 crs) const;

    // GridGeography (meaningful with a CRS only).
    glm::dvec2 lonLatFromGrid(glm::dvec2 grid) const override;
    glm::dvec2 gridFromLonLat(glm::dvec2 lonLatDeg) const override;
    /// A north-up geographic grid whose CRS's lon/lat are WGS84's (to 1e-9°).
    std::optional<LonLatAxes> lonLatAxes() const override { return _lonLatAxes; }

    /// Grid ↔ world map: exact affine composition of the geotransform (pixel
    /// centres) and the world mapping above.
    GridFrame gridFrame(double exaggeration) const;

    /// World metres per CRS unit along x and y (kx, ky for geographic CRSs).
    glm::dvec2 metersPerUnit() const { return _scale; }
    /// CRS coordinates of the world origin (the grid centre).
    glm::dvec2 originCrs() const { return _origin; }

  private:
    GdalGeoReference() = default;

    bool _hasCrs = false;
    bool _geographicCrs = false;
    std::array<double, 6> _gt{};
    glm::dvec2 _origin{0.0};
    glm::dvec2 _scale{1.0};
    /// Geographic CRS: CRS units in a full turn of longitude (360 for degrees);
    /// longitudes are unwrapped to within half a turn of the origin's.
    double _unitsPerTurn = 0;
    std::optional<LonLatAxes> _lonLatAxes;
    std::unique_ptr<OGRSpatialReference> _crs;
    std::unique_ptr<OGRSpatialReference> _wgs84;
    std::unique_ptr<OGRCoordinateTransformation> _toCrs;    ///< null: identity
    std::unique_ptr<OGRCoordinateTransformation> _fromCrs;  ///< null: identity
    mutable std::mutex _mutex;  ///< OGRCoordinateTransformation is not thread-safe
};

}  // namespace terracast::io
