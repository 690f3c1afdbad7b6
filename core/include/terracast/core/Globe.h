#pragma once
// The round Earth of one grid (DESIGN.md "Geometry: the round Earth").
//
// Sample (i, j) with height h (metres above the WGS84 ellipsoid) is the ECEF point
// E(i, j) + h · n(i, j): E the ellipsoid point of the sample's longitude and
// latitude, n the unit normal there. The terrain surface is the two-triangle
// height field over grid space (i, j, h), so a point belongs to the surface when
// its geodetic height equals the triangles' height at its grid position: what a
// straight-ray march over the ellipsoid through the DEM finds. Between samples
// this differs from flat ECEF triangles through the same vertices by the chord's
// sag, cell² / 8R (0.2 mm for a 90 m cell, 0.24 km for ETOPO's 1° cells).
//
// The maps grid ↔ ECEF are fast (no PROJ per call):
// - a longitude/latitude grid on WGS84 (SRTM, ETOPO, EPSG:4326 GeoTIFFs) maps
//   exactly, by its affine axes;
// - any other CRS maps through two lattices sampled with the exact maps of its
//   GridGeography (PROJ) when the Globe is built: grid → unit normal, and a
//   stereographic plane about the grid's centre → grid (smooth over poles and the
//   antimeridian). Their bilinear error is measured at build and reported by
//   mapErrorMeters() (typically millimetres), which every bound that needs it adds.

#include <memory>
#include <optional>
#include <vector>

#include <glm/glm.hpp>

#include <terracast/core/GridGeography.h>

namespace terracast {

class Globe {
  public:
    /// The round Earth of a `width` × `height`-sample grid placed by `geography`
    /// (which need not outlive the Globe). For a grid that is not a plain lon/lat
    /// grid this samples the exact maps at a few thousand points (milliseconds).
    /// @attention width, height >= 2.
    static std::shared_ptr<const Globe> create(const GridGeography& geography, int width,
                                               int height);

    int width() const { return _width; }
    int height() const { return _height; }

    /// Unit ellipsoid normal (local up) at grid position (i, j).
    glm::dvec3 normalAt(glm::dvec2 grid) const;
    /// ECEF metres of grid position (i, j) at `heightMeters` above the ellipsoid.
    glm::dvec3 ecefAt(glm::dvec2 grid, double heightMeters) const;
    /// ecefAt((i0 + k, j), 0) for k in [0, count) into out[k], equal to it up to
    /// rounding but cheaper per point: one latitude's trigonometry per row and a
    /// table of the columns' on a lon/lat grid, one interpolation setup per lattice
    /// cell on the others.
    void ecefRow(int j, int i0, int count, glm::dvec3* out) const;
    /// |p_k − from|² for the points p_k of ecefRow(j, i0, count), into out[k]: on a
    /// lattice grid exact at three points of each lattice cell's run of the row and
    /// quadratic between them (the run's points are a smooth curve: the error, of
    /// the order of its third derivative, is under 5 m² on a 16384-column 30 m grid,
    /// TestEarthRays), a few operations per point where ecefRow takes a root and a
    /// division; exact (ecefRow's) on a lon/lat grid.
    void squaredDistanceRow(int j, int i0, int count, glm::dvec3 from, double* out) const;
    /// (i, j, heightMeters) of an ECEF point. On a grid that wraps around the Earth
    /// (columnsPerTurn() > 0) i is taken within half a turn of `nearI`; elsewhere it
    /// may lie outside the grid (the walk clips it). NaN components where the map
    /// has no value (outside a projected CRS's domain).
    glm::dvec3 gridFromEcef(glm::dvec3 ecef, double nearI = 0.0) const;
    /// WGS84 (lonDeg, latDeg) of grid position (i, j) by the fast maps.
    glm::dvec2 lonLatAt(glm::dvec2 grid) const;

    /// Columns per 360° of longitude for a lon/lat grid whose first and last
    /// columns are the same meridian (a global DEM such as ETOPO: cell
    /// columnsPerTurn() - 1 borders cell 0); 0 for every other grid.
    double columnsPerTurn() const { return _columnsPerTurn; }
    /// Upper bound, metres on the ground, of the fast maps' error against the exact
    /// maps (0 for a lon/lat grid).
    double mapErrorMeters() const { return _mapErrorMeters; }
    /// The largest |latitude| the grid reaches, degrees.
    double maxAbsLatDeg() const { return _maxAbsLatDeg; }
    /// The smallest distance between neighbouring samples on the ground, metres
    /// (over the grid's corners and centre): a cell's size for tolerances.
    double minSampleSpacingMeters() const { return _minSpacingMeters; }
    /// The lon/lat axes when the grid is a plain lon/lat grid.
    const std::optional<LonLatAxes>& lonLatAxes() const { return _axes; }

  private:
    struct Lattice {
        int nx = 0, ny = 0;
        glm::dvec2 origin{0.0}, step{1.0};  ///< node (a, b) at origin + (a, b) · step
        std::vector<glm::dvec3> values;     ///< row-major
        glm::dvec3 at(glm::dvec2 p) const;  ///< bilinear, clamped to the lattice
    };

    Globe() = default;
    void buildLattices(const GridGeography& geography);
    glm::dvec2 stereographic(glm::dvec3 normal) const;
    glm::dvec3 normalFromStereographic(glm::dvec2 s) const;

    int _width = 0, _height = 0;
    std::optional<LonLatAxes> _axes;
    std::vector<glm::dvec2> _columnTrig;  ///< lon/lat grid: (cos, sin) of each column's longitude
    double _columnsPerTurn = 0;
    double _mapErrorMeters = 0;
    double _maxAbsLatDeg = 0;
    double _minSpacingMeters = 0;
    // Lattice maps (grids that are not plain lon/lat grids).
    Lattice _normals;  ///< grid (i, j) → unit normal (renormalised after interpolation)
    Lattice _gridOf;   ///< stereographic (sx, sy) → (i, j, 0)
    glm::dvec3 _centreNormal{0.0, 0.0, 1.0}, _east{1.0, 0.0, 0.0}, _north{0.0, 1.0, 0.0};
};

}  // namespace terracast
