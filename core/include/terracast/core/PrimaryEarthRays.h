#pragma once
// The primary rays of a camera on the round Earth, as the walk needs them: for
// each pixel its curved ray, the depths at which it can meet the terrain, and its
// grid-space segments (EarthRays.h).
//
// A knot costs a geodetic conversion (GeographicLib's Geocentric::Reverse, about
// 0.1 µs): too much to pay twice per ray when a ray that starts on a GPU box costs
// about as much in all. So knots are computed exactly only on a screen lattice,
// every kStep pixels, and a pixel's knot is the bilinear blend of its lattice
// cell's four corner knots at the same depth. The parametrisation by depth along
// the image-plane direction D makes the rays' points at one depth an affine
// function of the image position; what is left to interpolate is the map from
// the world to grid space over the cell's extent at that depth (kStep pixels of
// angle), whose curvature is the Earth's. Each cell checks its blend at its centre
// against the exact knot there; where they differ by more than
// 2 cm + 4e-6 · t (a seam, a pole, the limb of the globe), its pixels compute that
// knot exactly instead. The blend, the check and the fallback are pure functions
// of the camera and the pixel, so every mode and `pick` see the same segments.

#include <vector>

#include <terracast/core/Camera.h>
#include <terracast/core/EarthRays.h>
#include <terracast/core/RayCaster.h>

namespace terracast {

class PrimaryEarthRays {
  public:
    static constexpr int kStep = 32;  ///< lattice step, pixels

    /// @attention terrain.globe is set; `terrain` outlives this.
    PrimaryEarthRays(const Terrain& terrain, const Camera& camera);

    const TerrainBounds& bounds() const { return _bounds; }
    const Camera& camera() const { return _camera; }
    /// The longest image-plane direction of the frame (its corners).
    double maxDirLength() const { return _maxDirLength; }
    /// The curved ray through image-plane point (px, py) (pixels from the top-left;
    /// pixel (x, y)'s centre is (x + ½, y + ½)).
    CurvedRay ray(double px, double py) const;

    /// The knots of one lattice cell, computed as rays ask for them. Not shared
    /// between threads: one per task. The cell's knot schedule is made for its
    /// longest direction (a corner's): wide fields of view get short segments only
    /// where their rays need them.
    class Cell {
      public:
        Cell(const PrimaryEarthRays& rays, int cellX, int cellY);
        int cellX() const { return _cx; }
        int cellY() const { return _cy; }
        const KnotSchedule& schedule() const { return _schedule; }
        /// Corner knots (top-left, top-right, bottom-left, bottom-right) at knot k,
        /// and whether the cell's pixels compute knot k exactly.
        struct Knot {
            glm::dvec3 corner[4];
            bool exact = false;
        };
        const Knot& knot(int k);

      private:
        Knot compute(int k) const;
        const PrimaryEarthRays& _rays;
        int _cx, _cy;
        CurvedRay _corners[4], _centre;
        KnotSchedule _schedule;
        int _kBase = 0;
        std::vector<Knot> _knots;
    };

    /// The segments of the ray through (px, py), which must lie in `cell`.
    class Segments final : public RaySegments {
      public:
        Segments(const PrimaryEarthRays& rays, Cell& cell, double px, double py);
        bool segment(int k, GridRay& out) const override;
        const CurvedRay& ray() const { return _ray; }

      private:
        glm::dvec3 knotAt(int k) const;
        const PrimaryEarthRays& _rays;
        Cell& _cell;
        double _wx, _wy;
        CurvedRay _ray;
    };

    /// The lattice cell holding image-plane point (px, py).
    static int cellOf(double p) { return int(std::floor(p / kStep)); }

    /// Casts the ray through (px, py) from `tStart` world metres along it (a GPU start
    /// distance; 0: from the camera), or its entry into the terrain's bounds if
    /// later, with `traversal` (castPath). `cell` holds (px, py).
    PathHit cast(Cell& cell, double px, double py, double tStart, Traversal traversal,
                 TraversalStats& stats, int startLevel = -1) const;

  private:
    const Terrain& _terrain;
    Camera _camera;
    TerrainBounds _bounds;
    glm::dvec3 _up;          ///< local vertical at the camera
    double _refraction = 0;  ///< effectiveRefraction at the camera's height
    double _nearI = 0;       ///< the camera's grid column (wrapping grids)
    double _maxDirLength = 1;
    double _tanX = 1, _tanY = 1;
};

/// A ray of the round Earth whose knots are all computed exactly (secondary rays:
/// shadows, lines of sight). Remembers the last knot asked for.
class ExactEarthSegments final : public RaySegments {
  public:
    ExactEarthSegments(const Terrain& terrain, const CurvedRay& ray, const KnotSchedule& schedule,
                       double nearI);
    bool segment(int k, GridRay& out) const override;

  private:
    glm::dvec3 knotAt(int k) const;
    const Terrain& _terrain;
    CurvedRay _ray;
    KnotSchedule _schedule;
    double _nearI;
    mutable int _lastK = -1;
    mutable glm::dvec3 _last{0.0};
};

/// What secondary rays of one terrain share (compute once per frame): the
/// schedule of unit-direction rays and the terrain's bounds.
struct EarthRayContext {
    KnotSchedule schedule;
    TerrainBounds bounds;
};
/// @attention terrain.globe is set.
EarthRayContext earthRayContext(const Terrain& terrain);

/// First hit of a round-Earth secondary ray with unit direction (exact knots) from
/// depth `zStart`; `nearI`: a grid column near its origin (wrapping grids).
PathHit castEarthRay(const Terrain& terrain, const EarthRayContext& context, const CurvedRay& ray,
                     double nearI, double zStart, Traversal traversal, TraversalStats& stats);

}  // namespace terracast
