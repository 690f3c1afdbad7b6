#pragma once
// Measuring by clicking: points on the surface, the geodesic between consecutive
// points (GeographicLib on WGS84), 3-D slant distance, height difference, and the
// elevation profile along the path sampled at the DEM's resolution.

#include <cstddef>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include <terracast/core/GeoReference.h>
#include <terracast/core/Picking.h>
#include <terracast/core/Terrain.h>
#include <terracast/core/World.h>

namespace terracast {

/// What the viewer shows for the surface point under the cursor, beyond SurfacePoint.
struct SurfaceReadout {
    int sampleI = -1, sampleJ = -1;  ///< the DEM sample nearest to the point
    double sampleHeight = 0;         ///< its height (DEM unit, not exaggerated); NaN in a hole
    /// Slope of the hit triangle, degrees from horizontal (0 flat .. 90 vertical),
    /// with heights not exaggerated.
    double slopeDeg = 0;
    /// Aspect: the compass direction the triangle faces (downhill), degrees
    /// clockwise from true north in [0, 360); NaN on flat ground.
    double aspectDeg = 0;
};

/// The readout for a surface point of `terrain` (as surfacePoint returns it), in
/// the metric of `world`'s Earth model. The exaggeration is undone: slope and aspect
/// are of the real surface.
SurfaceReadout surfaceReadout(const Terrain& terrain, const World& world,
                              const SurfacePoint& point);

/// A measured point: where a click hit the surface.
struct MeasuredPoint {
    double lonDeg = 0, latDeg = 0;  ///< WGS84
    double elevation = 0;           ///< surface height, DEM unit, not exaggerated
    glm::dvec2 crs{0.0};            ///< the DEM's CRS coordinates
    glm::dvec2 grid{0.0};           ///< grid space (fractional column, row)
};
/// The measured point of a picked surface point (its position in every frame).
MeasuredPoint measuredPoint(const SurfacePoint& point);

/// The leg between two consecutive measured points.
/// @attention Needs real WGS84 positions: for a DEM without CRS (GeoReference::
/// isGeographic() false) "lon/lat" are not degrees and the values mean nothing.
struct MeasuredSegment {
    double geodesicMeters = 0;  ///< on the WGS84 ellipsoid (GeographicLib Geodesic::Inverse)
    double azimuthDeg = 0;  ///< initial azimuth at the first point, clockwise from north, [0, 360)
    /// Straight-line 3-D distance between the two points (ECEF from lat, lon and
    /// elevation taken as ellipsoidal height; GeographicLib Geocentric).
    double slantMeters = 0;
    double heightDifference = 0;  ///< second elevation minus first
};

/// A polyline of measured points and its legs; what the viewer's panel lists.
class Measurement {
  public:
    void add(const MeasuredPoint& point);
    /// Removes the last point; no-op when empty.
    void undo();
    void clear();
    const std::vector<MeasuredPoint>& points() const { return _points; }
    /// One segment per consecutive pair (points().size() - 1 of them, or none).
    const std::vector<MeasuredSegment>& segments() const { return _segments; }
    /// Sum of the segments' geodesic lengths, metres.
    double totalGeodesicMeters() const;
    /// The panel as plain text (a line per point and per segment, then the total),
    /// for the clipboard.
    std::string text() const;

  private:
    std::vector<MeasuredPoint> _points;
    std::vector<MeasuredSegment> _segments;
};

/// One sample of an elevation profile.
struct ProfileSample {
    double distanceMeters = 0;  ///< geodesic distance along the path from its first point
    double lonDeg = 0, latDeg = 0;
    glm::dvec2 crs{0.0};   ///< the DEM's CRS coordinates (the CSV's x, y)
    double elevation = 0;  ///< the surface height (DESIGN.md's triangles); NaN in holes
};

/// The surface height along the measured path, sampled at the DEM's resolution:
/// on each leg, straight in grid space, one sample per cell crossed (at least the
/// two end points; each leg's end point once). The samples are where the leg crosses
/// grid lines (a corner counts once), so a leg crossing n cells adds n samples.
/// Distances accumulate the geodesic between consecutive samples (world metres when
/// `geo` is not geographic). A sample on the edge of a hole takes its height from
/// the cell beside it that is not one. Empty for fewer than two points.
std::vector<ProfileSample> elevationProfile(const Terrain& terrain, const GeoReference& geo,
                                            const std::vector<MeasuredPoint>& points);

/// The profile as CSV: header "distance_m,lon,lat,x,y,elevation" then one row per
/// sample, full precision ("nan" elevations left empty).
std::string profileCsv(const std::vector<ProfileSample>& profile);

}  // namespace terracast
