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
// Δ²/8R, 2 m for 10 km) it makes the blend the biquadratic through the exact
// knots at the corners, the edge midpoints and the centre, and checks it at the
// four points where the cubic terms it leaves show most; where that fails too
// (from space, where a cell spans hundreds of kilometres) its sub-cells of
// kSubStep pixels do the same, and where theirs fails (a seam, a pole, the limb
// of the globe) the pixel computes that knot exactly. The GPU pass pads its
// boxes by 1.5 times that tolerance, which holds between the checked points
// (TestEarthRays; a quadratic checked at the centre alone was 25 tolerances off
// elsewhere from space, and started rays past their hits). The blend, the checks,
// the sub-cells and the fallback are pure
// functions of the camera and the pixel, so every mode and `pick` see the same
// segments.

#include <memory>
#include <optional>
#include <vector>

#include <terracast/core/Camera.h>
#include <terracast/core/EarthRays.h>
#include <terracast/core/RayCaster.h>

namespace terracast {

class PrimaryEarthRays {
  public:
    static constexpr int kStep = 64;     ///< lattice step, pixels
    static constexpr int kSubStep = 16;  ///< the side of a lattice cell's sub-cells, pixels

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
        /// Lattice cell (cellX, cellY): image points [cellX, cellX + 1) · kStep ×
        /// [cellY, cellY + 1) · kStep.
        Cell(const PrimaryEarthRays& rays, int cellX, int cellY);
        const KnotSchedule& schedule() const { return _schedule; }
        /// Position (u, v) of image point (px, py) in the cell, [0, 1]² inside it.
        glm::dvec2 weights(double px, double py) const {
            return {(px - _x0) * _invSize, (py - _y0) * _invSize};
        }
        /// The sub-cell (kSubStep pixels a side) of a lattice cell that holds image
        /// point (px, py), with the cell's schedule, made when first asked for: where
        /// the cell's blend of a knot errs too much, its sub-cells' may not (a quarter
        /// of the size, a sixty-fourth of the cubic terms). Null for a sub-cell.
        Cell* subCell(double px, double py);
        /// The segment the cell's last ray started in (a guess for the next).
        int lastSegment = -1;
        /// A point of each of the cell's rays, as a blend over the cell: the bilinear
        /// blend of the points at its corners, with the quadratic terms that make it
        /// the biquadratic through the points at the corners, the edge midpoints and
        /// the centre (all zero: bilinear).
        struct Blend {
            /// The bilinear part, base + u · du + v · dv + uv · duv: the corners'
            /// point, and their differences along the top edge, the left edge and
            /// across (set by setCorners).
            glm::dvec3 base{0.0}, du{0.0}, dv{0.0}, duv{0.0};
            /// The bulges of the top and left edges (the midpoint less the corners'
            /// mean), their growth to the bottom and right edges, and what the centre
            /// needs beyond them.
            glm::dvec3 bulgeU{0.0}, bulgeUGrowth{0.0}, bulgeV{0.0}, bulgeVGrowth{0.0}, centre{0.0};
            /// Whether the quadratic terms are all zero.
            bool bilinear = true;
            /// Makes the bilinear part the one through the points at the corners
            /// (top-left, top-right, bottom-left, bottom-right).
            void setCorners(const glm::dvec3 (&c)[4]) {
                base = c[0];
                du = c[1] - c[0];
                dv = c[2] - c[0];
                duv = (c[3] - c[2]) - du;
            }
            /// At cell position (u, v) in [0, 1]², with qu = 4u(1 − u), qv = 4v(1 − v).
            glm::dvec3 at(double u, double v, double qu, double qv) const {
                const glm::dvec3 linear = base + u * du + v * dv + (u * v) * duv;
                if (bilinear) return linear;
                return linear + qu * (bulgeU + v * bulgeUGrowth) +
                       qv * (bulgeV + u * bulgeVGrowth) + (qu * qv) * centre;
            }
            glm::dvec3 at(glm::dvec2 uv) const {
                return at(uv.x, uv.y, 4.0 * uv.x * (1.0 - uv.x), 4.0 * uv.y * (1.0 - uv.y));
            }
        };
        /// Knot k over the cell: the blend of the exact knots, or (`exact`) that it errs
        /// too much and the cell's pixels take knot k from their sub-cell, else
        /// compute it exactly (Segments::knotAt).
        struct Knot {
            Blend blend;
            bool exact = false;
            bool computed = false;
        };
        const Knot& knot(int k) {
            const int n = k - _kBase;
            if (n >= 0 && n < int(_knots.size()) && _knots[std::size_t(n)].computed)
                return _knots[std::size_t(n)];
            return knotSlow(k);
        }
        /// Segment k over the cell: the blends of its rays' origins (knot k) and
        /// directions per unit depth (to knot k + 1), so that a pixel's segment is
        /// their blend (linear in the knots: the same as blending the knots first);
        /// or, where either knot is `exact`, that its pixels make it from their own
        /// knots (Segments::knotAt).
        struct Segment {
            Blend origin, dir;
            bool exact = false;
            bool computed = false;
            GridRay at(double u, double v, double qu, double qv) const {
                return {glm::vec3(origin.at(u, v, qu, qv)), glm::vec3(dir.at(u, v, qu, qv))};
            }
        };
        const Segment& segment(int k) {
            const int n = k - _sBase;
            if (n >= 0 && n < int(_segments.size()) && _segments[std::size_t(n)].computed)
                return _segments[std::size_t(n)];
            return segmentSlow(k);
        }

      private:
        /// Image points [x0, x0 + size) × [y0, y0 + size), knots at `schedule`'s depths.
        Cell(const PrimaryEarthRays& rays, double x0, double y0, double size,
             const KnotSchedule& schedule);
        Knot compute(int k) const;
        const Knot& knotSlow(int k);
        const Segment& segmentSlow(int k);
        const PrimaryEarthRays& _rays;
        double _x0, _y0, _size, _invSize;
        /// Cell position q (0 to 3) at which a biquadratic knot is checked: (a, a),
        /// (1 − a, a), (a, 1 − a), (1 − a, 1 − a), a = ½ − 1/(2√3), where u(u − ½)(u − 1),
        /// the error of a quadratic through 0, ½ and 1 that a cubic term leaves, is
        /// largest.
        static glm::dvec2 cubicCheckPoint(int q) {
            constexpr double a = 0.21132486540518713;  // ½ − 1/(2√3)
            return {q & 1 ? 1.0 - a : a, q & 2 ? 1.0 - a : a};
        }
        CurvedRay _corners[4], _centre, _edges[4];  ///< edges: top, bottom, left, right midpoints
        CurvedRay _checks[4];                       ///< at the cubicCheckPoints
        KnotSchedule _schedule;
        int _kBase = 0, _sBase = 0;
        std::vector<Knot> _knots;
        std::vector<Segment> _segments;
        std::unique_ptr<Cell> _subCells[(kStep / kSubStep) * (kStep / kSubStep)];  ///< row-major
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

        /// Knot k of the ray as its segments have it: its lattice cell's blend, else
        /// its sub-cell's (Cell::subCell), where one fits, else computed exactly
        /// (`blended`, when given, says which).
        glm::dvec3 knotAt(int k, bool* blended = nullptr) const;

      private:
        const PrimaryEarthRays& _rays;
        Cell& _cell;
        double _px, _py;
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
