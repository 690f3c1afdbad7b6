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
// against the exact knot there; where they differ by more than 2 cm + 4e-6 · t
// (far away, where a cell spans kilometres: the Earth's drop across it is
// Δ²/8R, 2 m for 10 km) it adds the quadratic terms, measured as the blend's
// error at the four edge midpoints (exact for a quadratic map), and checks
// again; where that fails too (a seam, a pole, the limb of the globe) its pixels
// compute that knot exactly. The blend, the checks and the fallback are pure
// functions of the camera and the pixel, so every mode and `pick` see the same
// segments.

#include <optional>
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
        /// The segment the cell's last ray started in (a guess for the next).
        int lastSegment = -1;
        /// Knot k over the cell: the exact knots at its corners (top-left, top-right,
        /// bottom-left, bottom-right) and, where the bilinear blend alone errs too
        /// much, its bulges along u and v (the blend's error at the edge midpoints,
        /// for the quadratic terms); or that the cell's pixels compute knot k exactly.
        struct Knot {
            glm::dvec3 corner[4];
            glm::dvec3 bulgeU{0.0}, bulgeV{0.0};
            bool exact = false;
            bool computed = false;
            /// The knot at cell position (u, v) in [0, 1]², with qu = 4u(1 − u),
            /// qv = 4v(1 − v).
            glm::dvec3 at(double u, double v, double qu, double qv) const {
                const glm::dvec3 top = corner[0] + u * (corner[1] - corner[0]);
                const glm::dvec3 bottom = corner[2] + u * (corner[3] - corner[2]);
                return top + v * (bottom - top) + qu * bulgeU + qv * bulgeV;
            }
        };
        const Knot& knot(int k) {
            const int n = k - _kBase;
            if (n >= 0 && n < int(_knots.size()) && _knots[std::size_t(n)].computed)
                return _knots[std::size_t(n)];
            return knotSlow(k);
        }
        /// Segment k over the cell: the corners' segment rays (origin at knot k,
        /// direction per unit depth to knot k + 1) and bulges, so that a pixel's
        /// segment is their blend (linear in the knots: the same as blending the
        /// knots first); or that its pixels compute it from exact knots.
        struct Segment {
            glm::dvec3 origin[4], dir[4];
            glm::dvec3 originU{0.0}, originV{0.0}, dirU{0.0}, dirV{0.0};
            bool exact = false;
            bool computed = false;
            GridRay at(double u, double v, double qu, double qv) const {
                const glm::dvec3 ot = origin[0] + u * (origin[1] - origin[0]);
                const glm::dvec3 ob = origin[2] + u * (origin[3] - origin[2]);
                const glm::dvec3 dt = dir[0] + u * (dir[1] - dir[0]);
                const glm::dvec3 db = dir[2] + u * (dir[3] - dir[2]);
                return {glm::vec3(ot + v * (ob - ot) + qu * originU + qv * originV),
                        glm::vec3(dt + v * (db - dt) + qu * dirU + qv * dirV)};
            }
        };
        const Segment& segment(int k) {
            const int n = k - _sBase;
            if (n >= 0 && n < int(_segments.size()) && _segments[std::size_t(n)].computed)
                return _segments[std::size_t(n)];
            return segmentSlow(k);
        }

      private:
        Knot compute(int k) const;
        const Knot& knotSlow(int k);
        const Segment& segmentSlow(int k);
        const PrimaryEarthRays& _rays;
        int _cx, _cy;
        CurvedRay _corners[4], _centre, _edges[4];  ///< edges: top, bottom, left, right midpoints
        KnotSchedule _schedule;
        int _kBase = 0, _sBase = 0;
        std::vector<Knot> _knots;
        std::vector<Segment> _segments;
    };

    /// The segments of the ray through (px, py), which must lie in `cell`.
    class Segments final : public RaySegments {
      public:
        Segments(const PrimaryEarthRays& rays, Cell& cell, double px, double py);
        bool segment(int k, GridRay& out) const override;
        /// The terrain bounds' exit (TerrainBounds::clip).
        bool extendEnd(double& zEnd) const override;
        /// |D| of the ray (CurvedRay::dirLength, the same arithmetic).
        double dirLength() const { return _dirLength; }
        /// The curved ray, built when first asked for (exact knots, the bounds):
        /// most rays that start on a GPU box never need it.
        const CurvedRay& ray() const;

      private:
        glm::dvec3 knotAt(int k) const;
        const PrimaryEarthRays& _rays;
        Cell& _cell;
        double _wx, _wy, _qx, _qy;
        glm::dvec3 _dir;
        double _dirLength;
        mutable std::optional<CurvedRay> _ray;
    };

    /// The lattice cell holding image-plane point (px, py).
    static int cellOf(double p) { return int(std::floor(p / kStep)); }

    /// Casts the ray through (px, py) from `tStart` world metres along it (a GPU start
    /// distance; 0: from the camera), or its entry into the terrain's bounds if
    /// later, with `traversal` (castPath). `cell` holds (px, py). True and the hit
    /// written to `out` on a hit (nothing written on a miss).
    bool cast(Cell& cell, double px, double py, double tStart, Traversal traversal,
              TraversalStats& stats, PathHitOut out, int startLevel = -1) const;
    /// The same, returning the hit (one ray: a pick).
    PathHit cast(Cell& cell, double px, double py, double tStart, Traversal traversal,
                 TraversalStats& stats, int startLevel = -1) const {
        PathHit hit;
        cast(cell, px, py, tStart, traversal, stats, PathHitOut(hit), startLevel);
        return hit;
    }

  private:
    const Terrain& _terrain;
    Camera _camera;
    TerrainBounds _bounds;
    glm::dvec3 _up;          ///< local vertical at the camera
    double _refraction = 0;  ///< effectiveRefraction at the camera's height
    PathWalk _path;
    double _nearI = 0;  ///< the camera's grid column (wrapping grids)
    double _maxDirLength = 1;
    double _tanX = 1, _tanY = 1;
    /// The image-plane direction D(px, py) = _dirBase + px · _dirPerX + py · _dirPerY
    /// (Camera::dirThrough's plane, with the divisions taken once per frame).
    glm::dvec3 _dirBase{0.0}, _dirPerX{0.0}, _dirPerY{0.0};
    glm::dvec3 dirThrough(double px, double py) const {
        return _dirBase + px * _dirPerX + py * _dirPerY;
    }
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
