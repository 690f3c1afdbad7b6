#pragma once
// The world frame of a view (DESIGN.md): where cameras, rays and picked points
// live, for one Earth model and one vertical exaggeration.
//
// - Flat (--earth flat, and DEMs without a CRS): the grid's map frame (GridFrame:
//   x east, y north, z up, metres about the grid's centre, z = height ×
//   exaggeration); geodetic positions reach it through the dataset's GeoReference.
// - Round (the default): ECEF metres on WGS84 of (longitude, latitude, height ×
//   exaggeration); the grid lies on it through the Globe.

#include <optional>

#include <glm/glm.hpp>

#include <terracast/core/GeoReference.h>
#include <terracast/core/Globe.h>
#include <terracast/core/GridFrame.h>
#include <terracast/core/HeightField.h>

namespace terracast {

/// Which Earth a view is cast on (--earth, --refraction).
struct EarthModel {
    bool round = true;         ///< false: --earth flat
    double refraction = 0.13;  ///< k of the ray's bend k / R (round only; 0: straight)
};

/// The local frame at a place: unit true north, east and up in the world frame.
struct LocalAxes {
    glm::dvec3 north{0.0, 1.0, 0.0};
    glm::dvec3 east{1.0, 0.0, 0.0};
    glm::dvec3 up{0.0, 0.0, 1.0};
};

class World {
  public:
    /// The flat Earth of a grid: `frame` (with its exaggeration) and `geo`.
    /// @attention geo outlives the World.
    static World flat(const GeoReference& geo, const GridFrame& frame);
    /// The round Earth of `globe`, heights times `exaggeration`; `geo` gives CRS
    /// coordinates and `frame` the map frame (imagery). @attention both outlive it.
    static World round(const GeoReference& geo, const Globe& globe, const GridFrame& frame);

    bool isRound() const { return _globe != nullptr; }
    double exaggeration() const { return _frame.exaggeration; }
    const GeoReference& geo() const { return *_geo; }
    const Globe* globe() const { return _globe; }
    /// The grid's map frame (the flat Earth's world frame).
    const GridFrame& mapFrame() const { return _frame; }
    /// True when positions are real geography (see GeoReference::isGeographic).
    bool isGeographic() const { return _geo->isGeographic(); }

    /// World position of (lonDeg, latDeg, heightMeters); the height is not
    /// exaggerated, the world position is.
    glm::dvec3 worldFromLonLatHeight(glm::dvec3 lonLatHeight) const;
    /// (lonDeg, latDeg, heightMeters not exaggerated) of a world position.
    glm::dvec3 lonLatHeightFromWorld(glm::dvec3 world) const;
    /// World position of grid point (i, j, height in the DEM unit, not exaggerated).
    glm::dvec3 worldFromGrid(glm::dvec3 grid) const;
    /// Grid point (i, j, height not exaggerated) of a world position.
    glm::dvec3 gridFromWorld(glm::dvec3 world) const;
    /// North, east and up at a geodetic position. Flat: grid convergence corrected
    /// on projected DEMs, up = +z.
    LocalAxes axesAt(glm::dvec3 lonLatHeight) const;
    /// The unit local vertical at a world position.
    glm::dvec3 upAt(glm::dvec3 world) const;
    /// Height (metres, not exaggerated) of a world position above the height
    /// reference: the ellipsoid (round) or the frame's z = 0 (flat).
    double heightOf(glm::dvec3 world) const { return lonLatHeightFromWorld(world).z; }

  private:
    World() = default;
    const GeoReference* _geo = nullptr;
    const Globe* _globe = nullptr;
    GridFrame _frame;
};

/// Height of the surface of `heights` (the two triangles of each cell, DESIGN.md) at
/// a longitude and latitude, in the DEM unit (not exaggerated); nullopt outside the
/// grid, in a hole, or where the position does not map to the grid. `world` is any
/// world frame of the grid: only its geodetic mapping and map frame are used.
std::optional<double> surfaceHeightAt(const HeightField& heights, const World& world, double lonDeg,
                                      double latDeg);

/// The valid sample nearest a position over a hole of the grid.
struct NearestSurface {
    glm::dvec2 grid{0.0};  ///< the sample (i, j)
    double height = 0;     ///< its height, DEM unit
    double meters = 0;     ///< horizontal map-frame metres from the position to it
};
/// For a longitude and latitude inside the grid, the nearest valid sample within
/// `maxCells` cells (Euclidean in grid cells); nullopt outside the grid, where the
/// position does not map, or with none that near.
std::optional<NearestSurface> nearestSurfaceAt(const HeightField& heights, const World& world,
                                               double lonDeg, double latDeg, int maxCells);

}  // namespace terracast
