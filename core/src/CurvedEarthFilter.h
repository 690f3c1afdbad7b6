#pragma once
// The round Earth viewshed's filter (viewshed(), Viewshed.cpp): each target's sight
// line decided on a flat copy of the grid lowered by the curvature drop, bracketed by
// a bound on its distance from the exact arc; whole blocks of targets hidden by one
// obstruction. Internal to core: included by Viewshed.cpp only.

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <span>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <glm/glm.hpp>

#include <terracast/core/EarthRays.h>
#include <terracast/core/Globe.h>
#include <terracast/core/HeightField.h>
#include <terracast/core/MinMaxPyramid.h>
#include <terracast/core/RayCaster.h>
#include <terracast/core/SightHorizon.h>
#include <terracast/core/Terrain.h>
#include <terracast/core/Visibility.h>
#include <terracast/core/Wgs84.h>
#include <terracast/core/World.h>

#include "SightArc.h"

namespace terracast::detail {

inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// The z of the cross product of a and b (as 3-vectors in the plane).
inline double cross2(glm::dvec2 a, glm::dvec2 b) { return a.x * b.y - a.y * b.x; }

/// The round Earth's viewshed decided mostly on a flat grid.
///
/// Over a grid of heights h'(i, j) = h(i, j) − c d(i, j)², c = (1 − k) / 2R, d the
/// distance from the observer's foot to sample (i, j) on the ellipsoid (the
/// second-order drop of DESIGN.md), the straight grid segment from (A, h_A) to
/// (B, h'_B) stands in for the exact sight line: put back as z(t) + c d(q(t))² over
/// the true surface it is the exact line up to a deviation D(t) that vanishes at
/// both ends. D is a property of the geometry alone (not of the terrain) and
/// smooth: to the order that matters (L/R ≤ 2 % at 100 km) it is a parabola, so
/// its size at one point near the middle bounds it everywhere. That point: the
/// exact arc's midpoint M (CurvedRay::at(½), one geodetic inverse per line; the
/// exact walk needs one per knot; viewshed() takes E per block of targets from its
/// corners' lines, blockBound), taken at the segment's point q(t_m) nearest to
/// M's trace (so a mere reparametrisation along the line costs nothing). Its
/// height difference e_z and horizontal offset δ (cells) become a clearance bound
/// through the surface's steepest rise per cell along i and j (S_i, S_j: between
/// two points δ apart the two-triangle surface differs by at most S_i|δ_i| + S_j|δ_j|):
///
///   E = 1.5 (|e_z| + S_i |δ_i| + S_j |δ_j|) / (4 t_m (1 − t_m))  (the parabola's peak,
///       with half again for what is not parabolic)
///     + sag (1 + S_i / s_i + S_j / s_j)  (the exact walk's knot polyline strays from the
///       arc by KnotSchedule::sagBound for Use::Sight; s the metres per cell)
///     + c (s_i² + s_j²) / 2  (h' is linear on a cell, c d² is not: twice its error)
///     + 5 cm (float rounding, the terms of higher order).
///
/// The parabola lies under E min(4t, 1, 4(1 − t)) (its tangents at the ends and
/// its peak). The segment lowered by that envelope is under the exact line
/// everywhere: clear, the target is visible. Raised by it (and by the sag, by which
/// the polyline rides above the arc even at B, the height's curve being convex), it
/// is above: blocked, the target is hidden. Otherwise, or when anything is not
/// finite, the exact SightLine decides. Both walks stop where the exact one does
/// (endFractionOf: 0.35 cells before the target, past which its own triangle
/// cannot hide it), so no line ends on the surface: the lowered one clears it there
/// by its rise over those 0.35 cells, the raised one by the sag at least, and a
/// verdict is not the float rounding's (tests/core/TestVisibility.cpp checks every
/// target's verdict against its exact line's).
///
/// Most of a segment is not walked: the lowered one lies above the straight line
/// from A of slope (h'_B − h_A − 4E) / |B − A|, the raised one above that of slope
/// (h'_B − h_A) / |B − A|, and a horizon of the filled grid around A (SightHorizon:
/// per narrow wedge and one-cell ring, a bound on the slope at which the surface
/// rises from A) has the surface under such a line over most of its length, where
/// neither can cross it; only the rest (the first cells, what follows the span) is
/// walked, and a raised walk finds the same first crossing.
///
/// Holes: the flat grid has none. They are filled by the steepest-descent extension
/// of their border (a hole sample is the highest of its neighbours' heights less
/// S per cell, found by sweeps as a distance transform is), and S is measured over
/// the filled grid. The filled surface is continuous and equals the true one on
/// every cell without a hole corner, so a lowered segment clear of it is above the
/// true surface wherever there is one: what the exact line's test asks, holes or
/// not. A raised segment's first crossing only decides where its cell has no hole.
class CurvedEarthFilter {
  public:
    enum class Verdict { Visible, Hidden, Undecided };
    /// Cells past a raised line's crossing searched for its deepest point (test()).
    static constexpr int kWitnessSearch = 16;

    /// Samples [i0, i1] × [j0, j1] of the terrain's grid.
    struct Window {
        int i0, j0, i1, j1;
    };
    /// The samples within `maxDistanceMeters` of the observer's foot lie within that
    /// distance over the grid's least sample spacing (1 % and 2 cells to spare), and
    /// so does every sight line between them (the box is convex, a line's trace bends
    /// by less than a cell).
    static Window windowOf(const Terrain& terrain, glm::dvec2 observer, double maxDistanceMeters);

    /// The grid it builds covers the samples within `maxDistanceMeters` (0: all).
    CurvedEarthFilter(const Terrain& terrain, const HoleTiles& holes, const World& world,
                      const SightOrigin& origin, glm::dvec2 observerGrid, double observerHeight,
                      double maxDistanceMeters);

    /// The samples the filter's grid covers.
    const Window& window() const { return _window; }

    /// Whether sample (i, j) lies in the grid the filter built: every sample within
    /// the distance limit does.
    bool covers(int i, int j) const {
        return i >= _window.i0 && i <= _window.i1 && j >= _window.j0 && j <= _window.j1;
    }

    /// What decides a target's line: the envelope E of the class comment, the
    /// polyline's sag, and where the walks stop. The exact walk stops at
    /// detail::endFractionOf; the lowered line is walked to tEndLow (no earlier) and the
    /// raised one to tEndHigh (no later), so a verdict holds for the exact stop.
    struct Bound {
        double e = 0, sag = 0, tEndLow = 1, tEndHigh = 1;
        double length = 0;  ///< of the line (boundAt), metres
    };

    /// The bound of one target's line, from its own arc (one geodetic inverse at its
    /// midpoint); nullopt where the parabola does not apply (see test()).
    std::optional<Bound> boundAt(glm::dvec2 grid, double z, glm::dvec3 to) const;

    /// One bound for every target over samples [i0, i1] × [j0, j1] at heights (ground
    /// plus target height) in [zLo, zHi], from the exact bounds of its four corners
    /// at both heights: E the largest of the eight, plus their spread and a
    /// centimetre (E is a smooth function of the target, nearly affine over a block a
    /// few hundred metres wide: the spread covers what a corner's value misses in the
    /// interior). The lengths of the interior lines lie within the corners' lengths
    /// widened by the way from a corner to the block's centre (half its diagonal, 5 %
    /// to spare, and half the height range). nullopt where a corner's line has no
    /// bound (near the observer, across a wrapping grid) or where the corners'
    /// bounds differ by more than a quarter and 2 cm (there each target's own is
    /// worth its inverse).
    std::optional<Bound> blockBound(int i0, int j0, int i1, int j1, double zLo, double zHi) const;

    /// The lines to grid sample (i, j) at heights zLo and zHi, as a corner of a block
    /// (blockBound): their envelopes and lengths (NaN where boundAt has none).
    struct CornerLines {
        double e[2] = {kNaN, kNaN}, length[2] = {kNaN, kNaN};
        double zLo = kNaN, zHi = kNaN;
    };
    CornerLines cornerLines(int i, int j, double zLo, double zHi) const;

    /// blockBound from the lines of its corners, (i0, j0), (i1, j0), (i0, j1), (i1, j1)
    /// in that order, each taken at heights [zLo, zHi] that span the block's: blocks
    /// that meet at a corner share its lines, taken over all their heights. An affine
    /// function's largest value over the wider heights is no less than over the
    /// block's, and the corners' spread no narrower; the lines' lengths are widened
    /// by half the widest corner's heights.
    std::optional<Bound> blockBound(int i0, int j0, int i1, int j1,
                                    const std::array<const CornerLines*, 4>& corners) const;

    /// How far on the ellipsoid a sample of [i0, i1] × [j0, j1] may lie from the
    /// block's nearest corner, metres: half its longer diagonal, 5 % to spare.
    double blockReachMeters(int i0, int j0, int i1, int j1) const;

    /// The verdict for the target at grid sample `grid`, height `z` (its ground plus
    /// the target height), world position `to`. `hiddenLikely`: walk the raised line
    /// first (the previous target was hidden). `witness` (grid i, j; NaN: none; may
    /// be null): where a raised line last met the surface, tried first as a point
    /// of this one under the surface, and updated when a walk finds another or one
    /// of `also` (the obstructions of other nearby targets, tried next) serves.
    Verdict test(glm::dvec2 grid, double z, glm::dvec3 to, bool hiddenLikely, TraversalStats& stats,
                 glm::dvec2* witness = nullptr, std::span<const glm::dvec2> also = {}) const {
        const auto bound = boundAt(grid, z, to);
        if (!bound) return Verdict::Undecided;
        return decide(grid, z, *bound, hiddenLikely, stats, witness, also);
    }

    /// test() with the line's bound given (boundAt, or blockBound of a block that
    /// holds the target).
    Verdict decide(glm::dvec2 grid, double z, const Bound& bound, bool hiddenLikely,
                   TraversalStats& stats, glm::dvec2* witness = nullptr,
                   std::span<const glm::dvec2> also = {}) const;

    /// Whether every target over samples [i0, i1] × [j0, j1], all of whose lines
    /// have `bound` and rise at most `slope` (height per cell, steepestLine) from
    /// A's height to their end, is hidden by the obstruction `w` (grid i, j):
    /// decide()'s test of a neighbour's obstruction for all of them at once. Each
    /// target T's raised line passes the circle of radius r = |w − A| around A at
    /// fraction r / |T − A| (before tEndHigh when r is less than the block's least
    /// distance by that factor), at a height of at most z_A + sag + E + r · slope
    /// (the envelope at most E). Where the circle crosses the block's lines, its arc
    /// strays from the chord between the extreme crossings by its sagitta; the
    /// surface there is no lower than its least value along the chord less what the
    /// steepest rise gives over the sagitta. A line under that by a millimetre is
    /// under the surface at its crossing, in a cell without a hole when none is near
    /// the way to it: every target is hidden.
    bool blockHidden(int i0, int j0, int i1, int j1, double slope, const Bound& bound,
                     glm::dvec2 w) const;

    /// The steepest rise (z_B − z_A) / |B − A| (height per cell) of the lines to the
    /// targets over samples [i0, i1] of row j, `targetHeight` above the ground.
    double steepestLine(int i0, int i1, int j, double targetHeight) const;

  private:
    /// B's h': its sample of the corrected grid plus the target's height (the line
    /// ends on that surface).
    double zBOf(glm::dvec2 grid, double z) const {
        const int i = int(grid.x), j = int(grid.y);
        return double(_flat.heights.at(i - _window.i0, j - _window.j0)) +
               (z - double(_true.at(i, j)));
    }

    /// The filled grid's surface at window grid point g (surfaceHeight without its
    /// holes' cases, inline: the filled grid has none); NaN off the grid.
    double filledHeight(glm::dvec2 g) const {
        const HeightField& f = _flat.heights;
        if (!(g.x >= 0.0 && g.y >= 0.0 && g.x <= f.cellsX() && g.y <= f.cellsY())) return kNaN;
        const int i = std::min(int(g.x), f.cellsX() - 1), j = std::min(int(g.y), f.cellsY() - 1);
        const double u = g.x - i, v = g.y - j;
        return trianglePlane(f, i, j, u >= v ? 0 : 1).heightAt(u, v);
    }

    /// c d², d the distance of grid point g's foot from the observer's.
    double dropAt(glm::dvec2 g) const {
        const glm::dvec3 p = _world.worldFromGrid(glm::dvec3(g, 0.0)) - _foot;
        return _drop * glm::dot(p, p);
    }

    bool holeCell(int i, int j) const {
        return std::isnan(_true.at(i, j)) || std::isnan(_true.at(i + 1, j)) ||
               std::isnan(_true.at(i, j + 1)) || std::isnan(_true.at(i + 1, j + 1));
    }

    /// S_i, S_j of w × rows samples get(i, j): the largest rise between neighbours
    /// along i and j (pairs with a NaN left out: std::max keeps its first argument).
    template <class Get>
    static glm::dvec2 steepest(const Get& get, int w, int rows);

    /// The holes' fill (see the class comment), in place: row-major samples, NaN in
    /// the holes.
    static void fillHoles(std::vector<float>& h, int w, int rows);

    /// The filled grid's h' over the window (and its S in _slope). The samples are
    /// copied only when the window has holes to fill (_holes, built over the
    /// window, counts them).
    HeightGrid correctedHeights(const HeightField& hf);

    /// The first crossing with the filled grid, before tEnd, of the segment to
    /// (grid, zB) moved by `side` · min(4t, 1, 4(1 − t)) and by `lift`: three
    /// straight pieces, walked over [tStart, tEnd] from pyramid level `startLevel`
    /// (-1: the top; 0 for a piece near the surface, as castRay's).
    Hit crossing(glm::dvec2 grid, double zB, double side, double lift, double tEnd,
                 TraversalStats& stats, double tStart = 0.0, int startLevel = -1) const;

    Window _window;
    const HoleTiles& _holes;
    const Globe& _globe;
    const World& _world;
    HeightField _true;
    const SightOrigin& _origin;
    glm::dvec2 _gridA;
    double _zA;
    glm::dvec3 _foot;
    double _drop;
    glm::dvec2 _slope{0.0};  ///< S_i, S_j of the filled grid (set by correctedHeights)
    HeightGrid _heights;
    OwnedPyramid _pyramid;
    SightHorizon _horizon;
    Terrain _flat;
    glm::dvec2 _cellMeters{1.0};
};

}  // namespace terracast::detail
