// Viewsheds (Visibility.h): every target's sight line on the DEM's grid, on the
// round Earth decided mostly by a filter on a flat grid lowered by the curvature
// drop (CurvedEarthFilter), the rest by the exact SightLine.
#include <terracast/core/Visibility.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <span>
#include <mutex>

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <terracast/core/Check.h>
#include <terracast/core/Globe.h>
#include <terracast/core/LargeBuffer.h>
#include <terracast/core/Wgs84.h>

#include "SightArc.h"

namespace terracast {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// The z of the cross product of a and b (as 3-vectors in the plane).
double cross2(glm::dvec2 a, glm::dvec2 b) { return a.x * b.y - a.y * b.x; }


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
///       arc by KnotSchedule::sagBound; s the metres per cell)
///     + c (s_i² + s_j²) / 2  (h' is linear on a cell, c d² is not: twice its error)
///     + 5 cm (float rounding, the terms of higher order).
///
/// The parabola lies under E min(4t, 1, 4(1 − t)) (its tangents at the ends and
/// its peak). The segment lowered by that envelope is under the exact line
/// everywhere: clear, the target is visible. Raised by it (and by the sag, by which
/// the polyline rides above the arc even at B, the height's curve being convex), it
/// is above: blocked, the target is hidden. Otherwise, or when anything is not
/// finite, the exact SightLine decides. Both walks stop where the exact one does
/// (endFractionOf). What is left, a line whose clearance at its last centimetres
/// is within the polyline's sag, is the exact walk's own grazing tie.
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
    static Window windowOf(const Terrain& terrain, glm::dvec2 observer, double maxDistanceMeters) {
        const int w = terrain.heights.width(), h = terrain.heights.height();
        const double spacing = terrain.globe->minSampleSpacingMeters();
        if (!(maxDistanceMeters > 0.0) || !(spacing > 0.0)) return {0, 0, w - 1, h - 1};
        const double cells = std::min(1.01 * maxDistanceMeters / spacing + 2.0, 1e9);
        auto span = [&](double centre, int samples, int& lo, int& hi) {
            lo = std::clamp(int(std::floor(centre - cells)), 0, samples - 2);
            hi = std::clamp(int(std::ceil(centre + cells)), lo + 1, samples - 1);
        };
        Window window{};
        span(observer.x, w, window.i0, window.i1);
        span(observer.y, h, window.j0, window.j1);
        return window;
    }

    /// The grid it builds covers the samples within `maxDistanceMeters` (0: all).
    CurvedEarthFilter(const Terrain& terrain, const HoleTiles& holes, const World& world,
                      const SightOrigin& origin, glm::dvec2 observerGrid, double observerHeight,
                      double maxDistanceMeters)
        : _window(windowOf(terrain, observerGrid, maxDistanceMeters)),
          _holes(holes),
          _globe(*terrain.globe),
          _world(world),
          _true(terrain.heights),
          _origin(origin),
          _gridA(observerGrid),
          _zA(observerHeight),
          _foot(world.worldFromGrid(glm::dvec3(observerGrid, 0.0))),
          _drop((1.0 - origin.refraction) / (2.0 * wgs84::kMeanRadiusMeters)),
          _heights(correctedHeights(terrain.heights)),
          _pyramid(_heights.view(), terrain.pyramid.tileLog2()) {
        _flat.heights = _heights.view();
        _flat.pyramid = _pyramid.view();
        _flat.frame = terrain.frame;
        auto metersTo = [&](glm::dvec2 step) {
            return glm::length(world.worldFromGrid(glm::dvec3(observerGrid + step, 0.0)) - _foot);
        };
        _cellMeters = {metersTo({1.0, 0.0}), metersTo({0.0, 1.0})};
    }

    /// The samples the filter's grid covers.
    const Window& window() const { return _window; }

    /// Whether sample (i, j) lies in the grid the filter built: every sample within
    /// the distance limit does.
    bool covers(int i, int j) const {
        return i >= _window.i0 && i <= _window.i1 && j >= _window.j0 && j <= _window.j1;
    }

    /// What decides a target's line: the envelope E of the class comment, the
    /// polyline's sag, and where the walks stop. The exact walk stops at
    /// detail::endFractionOf(L); the lowered line is walked to tEndLow (no earlier) and the
    /// raised one to tEndHigh (no later), so a verdict holds for the exact stop.
    struct Bound {
        double e = 0, sag = 0, tEndLow = 1, tEndHigh = 1;
        double length = 0;  ///< of the line (boundAt), metres
    };

    /// The bound of one target's line, from its own arc (one geodetic inverse at its
    /// midpoint); nullopt where the parabola does not apply (see test()).
    std::optional<Bound> boundAt(glm::dvec2 grid, double z, glm::dvec3 to) const {
        const CurvedRay arc = detail::sightArc(_origin, to);
        const double length = arc.dirLength;
        if (!(length > 1.0) || !covers(int(grid.x), int(grid.y))) return std::nullopt;
        const glm::dvec2 ab = grid - _gridA;
        const glm::dvec3 mid = _globe.gridFromEcef(arc.at(0.5), _origin.nearI);
        const glm::dvec2 abMeters = ab * _cellMeters;
        const double tm = glm::dot((glm::dvec2(mid) - _gridA) * _cellMeters, abMeters) /
                          glm::dot(abMeters, abMeters);
        if (!(tm > 0.25 && tm < 0.75)) return std::nullopt;  // NaN too
        const glm::dvec2 q = _gridA + tm * ab;
        const glm::dvec2 off = glm::abs(glm::dvec2(mid) - q);
        // Far off the segment (the other way round a wrapping grid): no parabola.
        if (!(off.x + off.y < 1.0 + 0.01 * (std::abs(ab.x) + std::abs(ab.y)))) return std::nullopt;
        const double ez = mid.z - (_zA + tm * (zBOf(grid, z) - _zA) + dropAt(q));
        Bound b;
        b.sag = KnotSchedule::sagBound(1.0, length);
        b.e = 1.5 * (std::abs(ez) + _slope.x * off.x + _slope.y * off.y) / (4.0 * tm * (1.0 - tm)) +
              b.sag * (1.0 + _slope.x / _cellMeters.x + _slope.y / _cellMeters.y) +
              _drop * glm::dot(_cellMeters, _cellMeters) * 0.5 + 0.05;
        b.tEndLow = b.tEndHigh = detail::endFractionOf(length);
        b.length = length;
        if (!std::isfinite(b.e)) return std::nullopt;
        return b;
    }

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
    std::optional<Bound> blockBound(int i0, int j0, int i1, int j1, double zLo, double zHi) const {
        double eLo = std::numeric_limits<double>::infinity(), eHi = -eLo, lLo = eLo, lHi = -eLo;
        for (const int j : {j0, j1})
            for (const int i : {i0, i1})
                for (const double z : {zLo, zHi}) {
                    const glm::dvec2 g(i, j);
                    const auto b = boundAt(g, z, _world.worldFromGrid(glm::dvec3(g, z)));
                    if (!b) return std::nullopt;
                    eLo = std::min(eLo, b->e), eHi = std::max(eHi, b->e);
                    lLo = std::min(lLo, b->length), lHi = std::max(lHi, b->length);
                }
        // Widely spread corners (large cells, lines of similar length): each target's
        // own bound is tighter, and the undecided lines would cost more than it.
        if (!(eHi - eLo < 0.25 * eLo + 0.02)) return std::nullopt;
        const double reach = blockReachMeters(i0, j0, i1, j1) + 0.5 * (zHi - zLo) + 1.0;
        lLo -= reach, lHi += reach;
        if (!(lLo > 1.0) || !std::isfinite(lHi)) return std::nullopt;
        Bound b;
        b.sag = KnotSchedule::sagBound(1.0, lHi);
        b.e = eHi + (eHi - eLo) + 0.01;
        b.tEndLow = detail::endFractionOf(lHi);
        b.tEndHigh = detail::endFractionOf(lLo);
        return b;
    }

    /// How far on the ellipsoid a sample of [i0, i1] × [j0, j1] may lie from the
    /// block's nearest corner, metres: half its longer diagonal, 5 % to spare.
    double blockReachMeters(int i0, int j0, int i1, int j1) const {
        auto at = [&](int i, int j) { return _world.worldFromGrid(glm::dvec3(i, j, 0.0)); };
        return 1.05 * 0.5 *
               std::max(glm::length(at(i1, j1) - at(i0, j0)), glm::length(at(i0, j1) - at(i1, j0)));
    }

    /// The verdict for the target at grid sample `grid`, height `z` (its ground plus
    /// the target height), world position `to`. `hiddenLikely`: walk the raised line
    /// first (the previous target was hidden). `witness` (grid i, j; NaN: none; may
    /// be null): where a raised line last met the surface, tried first as a point
    /// of this one under the surface, and updated when a walk finds another or one
    /// of `also` (the obstructions of other nearby targets, tried next) serves.
    Verdict test(glm::dvec2 grid, double z, glm::dvec3 to, bool hiddenLikely,
                 TraversalStats& stats, glm::dvec2* witness = nullptr,
                 std::span<const glm::dvec2> also = {}) const {
        const auto bound = boundAt(grid, z, to);
        if (!bound) return Verdict::Undecided;
        return decide(grid, z, *bound, hiddenLikely, stats, witness, also);
    }

    /// test() with the line's bound given (boundAt, or blockBound of a block that
    /// holds the target).
    Verdict decide(glm::dvec2 grid, double z, const Bound& bound, bool hiddenLikely,
                   TraversalStats& stats, glm::dvec2* witness = nullptr,
                   std::span<const glm::dvec2> also = {}) const {
        if (!covers(int(grid.x), int(grid.y))) return Verdict::Undecided;
        const glm::dvec2 ab = grid - _gridA;
        const double zB = zBOf(grid, z), e = bound.e, sag = bound.sag;
        if (!std::isfinite(zB)) return Verdict::Undecided;
        auto lowClear = [&] {
            return !crossing(grid, zB, -e, 0.0, bound.tEndLow, stats).valid();
        };
        // The raised line's height (crossing()'s three pieces) and its depth under
        // the filled surface at fraction t.
        auto raisedAt = [&](double t) {
            return _zA + sag + e * std::min({4.0 * t, 1.0, 4.0 * (1.0 - t)}) + t * (zB - _zA);
        };
        auto depthAt = [&](double t) {
            const glm::dvec2 at = _gridA + t * ab - glm::dvec2(_window.i0, _window.j0);
            return filledHeight(at) - raisedAt(t);
        };
        auto highBlocked = [&] {
            const Hit hit = crossing(grid, zB, e, sag, bound.tEndHigh, stats);
            const bool blocked = hit.valid() && !holeCell(hit.i + _window.i0, hit.j + _window.j0);
            if (blocked && witness) {
                // The obstruction the next targets try first: the deepest point of
                // the line's next cells under the surface (a deeper one serves more
                // of them), else the crossing itself.
                double best = double(hit.t), deepest = depthAt(best);
                const double step = 1.0 / std::max(glm::length(ab), 1.0);
                for (int k = 1; k <= kWitnessSearch; ++k) {
                    const double t = double(hit.t) + k * step;
                    if (!(t < bound.tEndHigh)) break;
                    const double depth = depthAt(t);
                    if (depth > deepest) best = t, deepest = depth;
                }
                *witness = _gridA + best * ab;
            }
            return blocked;
        };
        // A neighbour's obstruction: where the raised line passes it, is it under the
        // surface (by a millimetre more than the walk's float rounding)? Then the
        // raised line crosses the surface before it, the first time in a cell without
        // a hole when no hole lies along the way: the walk's verdict, without the walk.
        auto witnessBlocks = [&](glm::dvec2 point) {
            if (!std::isfinite(point.x)) return false;
            const double tw = glm::dot(point - _gridA, ab) / glm::dot(ab, ab);
            if (!(tw > 0.0 && tw < bound.tEndHigh)) return false;
            return depthAt(tw) > 1e-3 && !_holes.nearSegment(_gridA, _gridA + tw * ab, 1.0);
        };
        if (witness) {
            if (witnessBlocks(*witness)) return Verdict::Hidden;
            for (const glm::dvec2 other : also)
                if (witnessBlocks(other)) {
                    *witness = other;
                    return Verdict::Hidden;
                }
        }
        if (hiddenLikely) {
            if (highBlocked()) return Verdict::Hidden;
            if (lowClear()) return Verdict::Visible;
        } else {
            if (lowClear()) return Verdict::Visible;
            if (highBlocked()) return Verdict::Hidden;
        }
        return Verdict::Undecided;
    }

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
                     glm::dvec2 w) const {
        if (!std::isfinite(w.x) || !covers(i0, j0) || !covers(i1, j1)) return false;
        const double r = glm::length(w - _gridA);
        const glm::dvec2 off(std::max({double(i0) - _gridA.x, 0.0, _gridA.x - double(i1)}),
                             std::max({double(j0) - _gridA.y, 0.0, _gridA.y - double(j1)}));
        const double dMin = glm::length(off);
        if (!(r > 0.0 && r < dMin * bound.tEndHigh)) return false;
        // The corners' lines at radius r: the extreme directions of the block's.
        glm::dvec2 at[4];
        for (int c = 0; c < 4; ++c) {
            const glm::dvec2 corner(c % 2 ? i1 : i0, c / 2 ? j1 : j0);
            at[c] = _gridA + (r / glm::length(corner - _gridA)) * (corner - _gridA);
        }
        // The extreme crossings: the farthest apart.
        glm::dvec2 p = at[0], q = at[0];
        for (int a = 0; a < 4; ++a)
            for (int b = a + 1; b < 4; ++b)
                if (glm::length(at[a] - at[b]) > glm::length(p - q)) p = at[a], q = at[b];
        const double chord = glm::length(p - q);
        if (!(chord < std::min(0.5 * r, 64.0))) return false;  // near the observer: a wide arc
        // The arc from p to q in n pieces, each straying from its chord by at most
        // a thousandth of a cell (its sagitta). Along a chord the surface is linear
        // between its crossings of the cells' edges and diagonals: its least value is
        // at one of them or at an end. Over the sagitta the surface changes by at most
        // S_i + S_j per cell.
        const double turn = std::atan2(cross2(p - _gridA, q - _gridA), glm::dot(p - _gridA, q - _gridA));
        const double sagitta = r * (1.0 - std::cos(0.5 * turn));
        const int pieces = std::clamp(int(std::ceil(std::sqrt(sagitta / 1e-3))), 1, 64);
        const double pieceSagitta = r * (1.0 - std::cos(0.5 * turn / pieces));
        const glm::dvec2 origin(_window.i0, _window.j0);
        auto onArc = [&](int k) {  // in the window's grid
            const double a = turn * k / pieces, c = std::cos(a), sn = std::sin(a);
            const glm::dvec2 u = p - _gridA;
            return _gridA + glm::dvec2(c * u.x - sn * u.y, sn * u.x + c * u.y) - origin;
        };
        double ground = std::numeric_limits<double>::infinity();
        glm::dvec2 from = onArc(0);
        for (int k = 1; k <= pieces; ++k) {
            const glm::dvec2 to = onArc(k), d = to - from;
            const double hFrom = filledHeight(from), hTo = filledHeight(to);
            if (std::isnan(hFrom) || std::isnan(hTo)) return false;  // off the grid
            ground = std::min({ground, hFrom, hTo});
            detail::forEachCellCrossing(from, d, 0.0, 1.0, [&](double t) {
                ground = std::min(ground, filledHeight(from + t * d));
            });
            from = to;
        }
        ground -= (_slope.x + _slope.y) * (pieceSagitta + 1e-9);
        const double line = _zA + bound.sag + bound.e + r * slope;
        // Every crossing lies within an arc's length (under 1.6 chords) of at[0]'s.
        return line < ground - 1e-3 && !_holes.nearSegment(_gridA, at[0], 1.0 + 1.6 * chord);
    }

    /// The steepest rise (z_B − z_A) / |B − A| (height per cell) of the lines to the
    /// targets over samples [i0, i1] of row j, `targetHeight` above the ground.
    double steepestLine(int i0, int i1, int j, double targetHeight) const {
        double slope = -std::numeric_limits<double>::infinity();
        for (int i = i0; i <= i1; ++i) {
            const double rise =
                double(_flat.heights.at(i - _window.i0, j - _window.j0)) + targetHeight - _zA;
            slope = std::max(slope, rise / glm::length(glm::dvec2(i, j) - _gridA));
        }
        return slope;
    }

  private:
    /// B's h': its sample of the corrected grid plus the target's height (the line
    /// ends on that surface).
    double zBOf(glm::dvec2 grid, double z) const {
        const int i = int(grid.x), j = int(grid.y);
        return double(_flat.heights.at(i - _window.i0, j - _window.j0)) + (z - double(_true.at(i, j)));
    }

    /// The filled grid's surface at window grid point g (as surfaceHeight, which
    /// this inlines: the filled grid has no holes); NaN off the grid.
    double filledHeight(glm::dvec2 g) const {
        const HeightField& f = _flat.heights;
        if (!(g.x >= 0.0 && g.y >= 0.0 && g.x <= f.cellsX() && g.y <= f.cellsY())) return kNaN;
        const int i = std::min(int(g.x), f.cellsX() - 1), j = std::min(int(g.y), f.cellsY() - 1);
        const double u = g.x - i, v = g.y - j;
        const double h00 = f.at(i, j), h10 = f.at(i + 1, j), h01 = f.at(i, j + 1),
                     h11 = f.at(i + 1, j + 1);
        return u >= v ? h00 + u * (h10 - h00) + v * (h11 - h10)   // triangle 00, 10, 11
                      : h00 + u * (h11 - h01) + v * (h01 - h00);  // triangle 00, 11, 01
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
    static glm::dvec2 steepest(const Get& get, int w, int rows) {
        std::vector<glm::dvec2> perRow(std::size_t(rows), glm::dvec2(0.0));
        tbb::parallel_for(0, rows, [&](int j) {
            glm::dvec2 m(0.0);
            for (int i = 0; i < w; ++i) {
                const double here = double(get(i, j));
                if (i + 1 < w) m.x = std::max(m.x, std::abs(double(get(i + 1, j)) - here));
                if (j + 1 < rows) m.y = std::max(m.y, std::abs(double(get(i, j + 1)) - here));
            }
            perRow[std::size_t(j)] = m;
        });
        glm::dvec2 s(0.0);
        for (const glm::dvec2& m : perRow) s = glm::max(s, m);
        return s;
    }

    /// The holes' fill (see the class comment), in place: row-major samples, NaN in
    /// the holes.
    static void fillHoles(std::vector<float>& h, int w, int rows) {
        const glm::dvec2 s = steepest(  // over the true neighbours
            [&](int i, int j) { return h[std::size_t(j) * std::size_t(w) + std::size_t(i)]; }, w,
            rows);
        std::vector<std::uint8_t> hole(h.size());
        for (std::size_t p = 0; p < h.size(); ++p) {
            hole[p] = std::isnan(h[p]);
            if (hole[p]) h[p] = -std::numeric_limits<float>::infinity();
        }
        auto relax = [&](std::size_t p, std::size_t from, double step) {
            h[p] = std::max(h[p], float(double(h[from]) - step));
        };
        // A pair of sweeps fills every hole sample with a monotone path to the border;
        // a winding hole takes more.
        for (bool unfilled = true; unfilled;) {
            for (int j = 0; j < rows; ++j)
                for (int i = 0; i < w; ++i) {
                    const std::size_t p = std::size_t(j) * std::size_t(w) + std::size_t(i);
                    if (!hole[p]) continue;
                    if (i > 0) relax(p, p - 1, s.x);
                    if (j > 0) relax(p, p - std::size_t(w), s.y);
                }
            unfilled = false;
            for (int j = rows - 1; j >= 0; --j)
                for (int i = w - 1; i >= 0; --i) {
                    const std::size_t p = std::size_t(j) * std::size_t(w) + std::size_t(i);
                    if (!hole[p]) continue;
                    if (i + 1 < w) relax(p, p + 1, s.x);
                    if (j + 1 < rows) relax(p, p + std::size_t(w), s.y);
                    unfilled = unfilled || std::isinf(h[p]);
                }
        }
    }

    /// The filled grid's h' over the window (and its S in _slope). The samples are
    /// copied only when the window has holes to fill (_holes, built over the
    /// window, counts them).
    HeightGrid correctedHeights(const HeightField& hf) {
        const int i0 = _window.i0, j0 = _window.j0;
        const int w = _window.i1 - i0 + 1, rows = _window.j1 - j0 + 1;
        std::vector<float> filled;
        if (_holes.holeSamples() > 0) {
            filled.resize(std::size_t(w) * std::size_t(rows));
            for (int j = 0; j < rows; ++j)
                for (int i = 0; i < w; ++i)
                    filled[std::size_t(j) * std::size_t(w) + std::size_t(i)] = hf.at(i0 + i, j0 + j);
            fillHoles(filled, w, rows);
        }
        auto sample = [&](int i, int j) {
            return filled.empty() ? hf.at(i0 + i, j0 + j)
                                  : filled[std::size_t(j) * std::size_t(w) + std::size_t(i)];
        };
        HeightGrid out(w, rows);
        // S (steepest() over the filled samples) in the same pass: each row's rises.
        std::vector<glm::dvec2> rises(std::size_t(rows), glm::dvec2(0.0));
        tbb::parallel_for(tbb::blocked_range<int>(0, rows), [&](const tbb::blocked_range<int>& js) {
            std::vector<glm::dvec3> row(static_cast<std::size_t>(w));  // one per range
            for (int j = js.begin(); j < js.end(); ++j) {
                _globe.ecefRow(j0 + j, i0, w, row.data());
                glm::dvec2 rise(0.0);
                for (int i = 0; i < w; ++i) {
                    const double here = double(sample(i, j));
                    if (i + 1 < w)
                        rise.x = std::max(rise.x, std::abs(double(sample(i + 1, j)) - here));
                    if (j + 1 < rows)
                        rise.y = std::max(rise.y, std::abs(double(sample(i, j + 1)) - here));
                    const glm::dvec3 d = row[std::size_t(i)] - _foot;
                    out.set(i, j, float(here - _drop * glm::dot(d, d)));
                }
                rises[std::size_t(j)] = rise;
            }
        });
        for (const glm::dvec2& rise : rises) _slope = glm::max(_slope, rise);
        return out;
    }

    /// The first crossing with the filled grid, before tEnd, of the segment to
    /// (grid, zB) moved by `side` · min(4t, 1, 4(1 − t)) and by `lift`: three
    /// straight pieces.
    Hit crossing(glm::dvec2 grid, double zB, double side, double lift, double tEnd,
                 TraversalStats& stats) const {
        const glm::dvec2 ab = grid - _gridA;
        const glm::dvec2 a = _gridA - glm::dvec2(_window.i0, _window.j0);  // the window's grid
        const double dz = zB - _zA;
        const double z0 = _zA + lift;
        struct Piece {
            double originZ, dirZ, t0, t1;
        };
        const Piece pieces[] = {{z0, dz + 4.0 * side, 0.0, 0.25},
                                {z0 + side, dz, 0.25, 0.75},
                                {z0 + 4.0 * side, dz - 4.0 * side, 0.75, tEnd}};
        for (std::size_t n = 0; n < 3; ++n) {
            const Piece& p = pieces[n];
            const GridRay ray{glm::vec3(float(a.x), float(a.y), float(p.originZ)),
                              glm::vec3(float(ab.x), float(ab.y), float(p.dirZ))};
            // The joint with the piece before: a crossing there can fall between the
            // two pieces' float roundings (PathWalk::crossingAtKnot).
            if (n > 0) {
                const glm::dvec3 q = glm::dvec3(ray.origin) + p.t0 * glm::dvec3(ray.dir);
                const double before = double(float(pieces[n - 1].originZ)) +
                                      p.t0 * double(float(pieces[n - 1].dirZ));
                const auto ground = surfaceHeight(_flat.heights, q.x, q.y);
                if (ground && q.z <= *ground && before > *ground) {
                    const int i = std::min(int(q.x), _flat.heights.cellsX() - 1),
                              j = std::min(int(q.y), _flat.heights.cellsY() - 1);
                    return {float(p.t0), i, j, 0, -1};
                }
            }
            const Hit hit =
                castRay(_flat, ray, Traversal::Pyramid, float(p.t0), stats, -1, float(p.t1));
            if (hit.valid()) return hit;
        }
        return {};
    }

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
    Terrain _flat;
    glm::dvec2 _cellMeters{1.0};
};

/// The least height above the ground at which a target over sample (i, j) is seen
/// from `observer`: 0 when it is visible there; else found from the line's profile
/// (the height that clears its worst point, a straight line's raise being
/// proportional to the fraction along it), then made exact to 5 mm by bisection
/// on the sight lines themselves (at the ground through `filter` where it decides,
/// as the visible mode does).
double minimumTargetHeight(const Terrain& terrain, const HoleTiles& holes, const World& world,
                           const SightOrigin& observer, const CurvedEarthFilter* filter,
                           glm::dvec2 grid, double ground, bool& exactAtGround,
                           TraversalStats& stats) {
    bool exact = false;
    auto seen = [&](double h) {
        const glm::dvec3 to = world.worldFromGrid(glm::dvec3(grid, ground + h));
        exact = true;
        // The filter at the ground only: near the least height the bisection's lines
        // graze, which the filter leaves undecided after two walks of its own.
        if (filter && h == 0.0) {
            const auto verdict = filter->test(grid, ground + h, to, false, stats);
            exact = verdict == CurvedEarthFilter::Verdict::Undecided;
            if (!exact) return verdict == CurvedEarthFilter::Verdict::Visible;
        }
        return SightLine(terrain, holes, world, observer, to).clear(stats);
    };
    const bool atGround = seen(0.0);
    exactAtGround = exact;
    if (atGround) return 0.0;
    const SightLine line(terrain, holes, world, observer,
                         world.worldFromGrid(glm::dvec3(grid, ground)));
    double estimate = 0.0;
    for (const SightProfilePoint& p : line.profile()) {
        if (!(p.fraction > 1e-9 && p.fraction < 1.0 - 1e-9) || std::isnan(p.terrainHeight))
            continue;
        estimate = std::max(estimate, (p.terrainHeight - p.lineHeight) / p.fraction);
    }
    double lo = 0.0, hi = estimate + 0.05;
    while (!seen(hi)) {
        lo = hi;
        hi = 2.0 * hi + 1.0;
        if (hi > 1e7) return std::numeric_limits<double>::infinity();
    }
    while (hi - lo > 0.005) {
        const double mid = 0.5 * (lo + hi);
        (seen(mid) ? hi : lo) = mid;
    }
    return hi;
}

}  // namespace

std::vector<float> viewshed(const Terrain& terrain, const World& world,
                            const ViewshedRequest& request, ViewshedStats* stats,
                            const std::function<void(double)>& progress) {
    const auto start = std::chrono::steady_clock::now();
    const HeightField& hf = terrain.heights;
    const int w = hf.width(), h = hf.height();
    std::vector<float> out =
        largeBuffer(std::size_t(w) * std::size_t(h), std::numeric_limits<float>::quiet_NaN());
    const auto observer =
        pointAboveGround(terrain, world, request.observerGrid, request.observerHeightMeters);
    TERRACAST_CHECK(observer.has_value());
    // Distances are horizontal: between the points on the height reference.
    const glm::dvec3 observerBase = world.worldFromGrid(glm::dvec3(request.observerGrid, 0.0));
    auto distanceOf = [&](glm::dvec2 grid) {
        return glm::length(world.worldFromGrid(glm::dvec3(grid, 0.0)) - observerBase);
    };
    const double maxDistance = request.maxDistanceMeters;
    // Every sight line lies in the round Earth's window (CurvedEarthFilter::windowOf).
    const HoleTiles holes = [&] {
        if (!terrain.round()) return HoleTiles(hf);
        const auto box = CurvedEarthFilter::windowOf(terrain, request.observerGrid, maxDistance);
        return HoleTiles(hf, box.i0, box.j0, box.i1, box.j1);
    }();
    const SightOrigin origin = SightOrigin::at(terrain, world, *observer);
    std::optional<CurvedEarthFilter> filter;
    if (terrain.round())
        filter.emplace(terrain, holes, world, origin, request.observerGrid,
                       *surfaceHeight(hf, request.observerGrid.x, request.observerGrid.y) +
                           request.observerHeightMeters,
                       maxDistance);
    std::atomic<std::uint64_t> targets{0}, visible{0}, exactFallbacks{0}, blockBounded{0},
        blockHidden{0};
    std::atomic<int> rowsDone{0};
    std::mutex statsMutex, progressMutex;
    TraversalStats total;
    // The visible mode of the round Earth takes its lines' bounds and the distance
    // limit per block of kBlock² samples (CurvedEarthFilter::blockBound), or per
    // quarter where the block's corners disagree: most of its targets then cost no
    // geometry of their own.
    constexpr int kBlock = 16, kHalf = kBlock / 2;
    const bool byBlocks = filter && request.mode == ViewshedMode::Visible;
    enum class Reach { Some, All, None };  // of a block's samples within the limit
    struct Block {
        /// The block's bound, else its quarters' (row-major: [j ≥ half][i ≥ half]).
        std::optional<CurvedEarthFilter::Bound> bound, quarters[4];
        Reach reach = Reach::Some;
        /// From this row on the block's targets are hidden by `witness`.
        int hiddenFrom = std::numeric_limits<int>::max();
        glm::dvec2 witness{kNaN, kNaN};
        /// The steepest line (CurvedEarthFilter::steepestLine) of rows j0 + n and below.
        std::array<double, kBlock> steepest;
        bool steepestKnown = false;
        /// A bound for all its targets: the block's, else its quarters' together
        /// (the largest envelope and sag, the earliest end of the raised walk).
        std::optional<CurvedEarthFilter::Bound> whole() const {
            if (bound) return bound;
            CurvedEarthFilter::Bound all;
            all.tEndHigh = 1.0;
            for (const auto& q : quarters) {
                if (!q) return std::nullopt;
                all.e = std::max(all.e, q->e), all.sag = std::max(all.sag, q->sag);
                all.tEndHigh = std::min(all.tEndHigh, q->tEndHigh);
            }
            return all;
        }
        const CurvedEarthFilter::Bound* at(int i, int j, int i0, int j0) const {
            if (bound) return &*bound;
            const auto& q = quarters[2 * int(j - j0 >= kHalf) + int(i - i0 >= kHalf)];
            return q ? &*q : nullptr;
        }
    };
    // Blocks [n·kBlock, n·kBlock + kBlock) × [j0, j1] of the filter's window.
    auto blocksOf = [&](int j0, int j1, std::vector<Block>& blocks) {
        const CurvedEarthFilter::Window win = filter->window();
        blocks.assign(std::size_t((w + kBlock - 1) / kBlock), Block{});
        // The bound over samples [i0, i1] × [j0, j1] clipped to the window.
        auto boundOver = [&](int i0, int bj0, int i1, int bj1)
            -> std::optional<CurvedEarthFilter::Bound> {
            i0 = std::max(i0, win.i0), i1 = std::min({i1, win.i1, w - 1});
            bj0 = std::max(bj0, win.j0), bj1 = std::min(bj1, win.j1);
            if (i0 >= i1 || bj0 >= bj1) return std::nullopt;  // per target
            double zLo = std::numeric_limits<double>::infinity(), zHi = -zLo;
            for (int j = bj0; j <= bj1; ++j)
                for (int i = i0; i <= i1; ++i) {
                    const double z = double(hf.at(i, j));
                    if (!std::isnan(z)) zLo = std::min(zLo, z), zHi = std::max(zHi, z);
                }
            if (!(zLo <= zHi)) return std::nullopt;
            return filter->blockBound(i0, bj0, i1, bj1, zLo + request.targetHeightMeters,
                                      zHi + request.targetHeightMeters);
        };
        for (std::size_t n = 0; n < blocks.size(); ++n) {
            Block& b = blocks[n];
            const int i0 = int(n) * kBlock, i1 = std::min(i0 + kBlock, w) - 1;
            if (maxDistance > 0.0) {
                const int ci0 = std::max(i0, win.i0), ci1 = std::min(i1, win.i1);
                const int cj0 = std::max(j0, win.j0), cj1 = std::min(j1, win.j1);
                if (ci0 > ci1 || cj0 > cj1) continue;
                const double reach = filter->blockReachMeters(ci0, cj0, ci1, cj1);
                double dLo = std::numeric_limits<double>::infinity(), dHi = 0.0;
                for (const int j : {cj0, cj1})
                    for (const int i : {ci0, ci1}) {
                        const double d = distanceOf(glm::dvec2(i, j));
                        dLo = std::min(dLo, d), dHi = std::max(dHi, d);
                    }
                if (dHi + reach < maxDistance) b.reach = Reach::All;
                if (dLo - reach > maxDistance) b.reach = Reach::None;
            } else {
                b.reach = Reach::All;
            }
            if (b.reach == Reach::None) continue;
            b.bound = boundOver(i0, j0, i1, j1);
            if (b.bound) continue;
            for (int q = 0; q < 4; ++q) {
                const int qi = i0 + (q % 2) * kHalf, qj = j0 + (q / 2) * kHalf;
                b.quarters[q] = boundOver(qi, qj, std::min(qi + kHalf - 1, i1),
                                          std::min(qj + kHalf - 1, j1));
            }
        }
    };
    // Each thread's blocks and witnesses, reused by its block rows (nothing in a
    // block row may run a TBB loop of its own: this thread could take another block
    // row there, and that row would reuse the scratch of the one it interrupted).
    struct Scratch {
        std::vector<Block> blocks;
        std::vector<glm::dvec2> columnWitness;
    };
    tbb::enumerable_thread_specific<Scratch> scratch;
    tbb::parallel_for(0, (h + kBlock - 1) / kBlock, [&](int blockRow) {
        const int j0 = blockRow * kBlock, j1 = std::min(j0 + kBlock, h) - 1;
        Scratch& mine = scratch.local();
        std::vector<Block>& blocks = mine.blocks;
        if (byBlocks) blocksOf(j0, j1, blocks);
        TraversalStats s;
        std::uint64_t tested = 0, seen = 0, fallbacks = 0, byBlock = 0, hiddenByBlock = 0;
        // What hid each column's target in the row before (NaN: visible, none):
        // the obstructions of the targets above and above-right, tried after the
        // row's last one (a ridge crosses neighbouring lines at nearly one point).
        std::vector<glm::dvec2>& columnWitness = mine.columnWitness;
        columnWitness.assign(std::size_t(w), glm::dvec2{kNaN, kNaN});
        for (int j = j0; j <= j1; ++j) {
            bool lastHidden = false;
            glm::dvec2 witness(kNaN);  // the row's last obstruction (CurvedEarthFilter::test)
            for (int i = 0; i < w; ++i) {
                // At a block's first column, on each row: does the row's obstruction
                // hide the block's rest (CurvedEarthFilter::blockHidden)?
                if (byBlocks && i % kBlock == 0) {
                    Block& b = blocks[std::size_t(i / kBlock)];
                    const int bi1 = std::min(i + kBlock, w) - 1;
                    const auto whole = b.reach == Reach::All && j < b.hiddenFrom &&
                                               std::isfinite(witness.x)
                                           ? b.whole()
                                           : std::nullopt;
                    if (whole && filter->covers(i, j) && filter->covers(bi1, j1)) {
                        if (!b.steepestKnown)  // each row's steepest line and those below
                            for (int r = j1; r >= j0; --r)
                                b.steepest[std::size_t(r - j0)] = std::max(
                                    filter->steepestLine(i, bi1, r, request.targetHeightMeters),
                                    r < j1 ? b.steepest[std::size_t(r - j0 + 1)]
                                           : -std::numeric_limits<double>::infinity());
                        b.steepestKnown = true;
                        if (filter->blockHidden(i, j, bi1, j1, b.steepest[std::size_t(j - j0)],
                                                *whole, witness)) {
                            b.hiddenFrom = j;
                            b.witness = witness;
                        }
                    }
                    if (j >= b.hiddenFrom) {  // the block's part of the row, at once
                        for (int k = i; k <= bi1; ++k) {
                            if (std::isnan(hf.at(k, j))) continue;
                            out[std::size_t(j) * std::size_t(w) + std::size_t(k)] = 0.0f;
                            columnWitness[std::size_t(k)] = b.witness;
                            ++tested, ++byBlock, ++hiddenByBlock;
                        }
                        witness = b.witness;
                        lastHidden = true;
                        i = bi1;
                        continue;
                    }
                }
                if (filter && !filter->covers(i, j)) continue;  // beyond the distance limit
                const float ground = hf.at(i, j);
                if (std::isnan(ground)) continue;
                const Block* block = byBlocks ? &blocks[std::size_t(i / kBlock)] : nullptr;
                if (block && block->reach == Reach::None) continue;
                const CurvedEarthFilter::Bound* bound =
                    block ? block->at(i, j, i - i % kBlock, j0) : nullptr;
                const glm::dvec2 grid(i, j);
                if (maxDistance > 0.0 && !(block && block->reach == Reach::All) &&
                    distanceOf(grid) > maxDistance)
                    continue;
                ++tested;
                const std::size_t p = std::size_t(j) * std::size_t(w) + std::size_t(i);
                if (request.mode == ViewshedMode::MinHeight) {
                    bool exact = true;
                    const double need = minimumTargetHeight(
                        terrain, holes, world, origin, filter ? &*filter : nullptr, grid,
                        double(ground) + request.targetHeightMeters, exact, s);
                    fallbacks += exact;
                    out[p] = float(need);
                    seen += need == 0.0;
                    continue;
                }
                const double z = double(ground) + request.targetHeightMeters;
                const std::span<const glm::dvec2> above(columnWitness.data() + i,
                                                        i + 1 < w ? 2 : 1);
                std::optional<glm::dvec3> target;
                auto verdict = CurvedEarthFilter::Verdict::Undecided;
                if (bound) {
                    verdict = filter->decide(grid, z, *bound, lastHidden, s, &witness, above);
                    ++byBlock;
                } else if (filter) {
                    target = world.worldFromGrid(glm::dvec3(grid, z));
                    verdict = filter->test(grid, z, *target, lastHidden, s, &witness, above);
                }
                bool clear = verdict == CurvedEarthFilter::Verdict::Visible;
                if (verdict == CurvedEarthFilter::Verdict::Undecided) {
                    if (!target) target = world.worldFromGrid(glm::dvec3(grid, z));
                    clear = SightLine(terrain, holes, world, origin, *target).clear(s);
                    ++fallbacks;
                }
                lastHidden = !clear;
                columnWitness[std::size_t(i)] =
                    verdict == CurvedEarthFilter::Verdict::Hidden ? witness : glm::dvec2(kNaN);
                out[p] = clear ? 1.0f : 0.0f;
                seen += clear;
            }
            const int done = ++rowsDone;
            if (progress && (done % 16 == 0 || done == h)) {
                std::lock_guard lock(progressMutex);
                progress(double(done) / double(h));
            }
        }
        targets += tested;
        visible += seen;
        exactFallbacks += fallbacks;
        blockBounded += byBlock;
        blockHidden += hiddenByBlock;
        std::lock_guard lock(statsMutex);
        total += s;
    });
    if (stats) {
        stats->targets = targets;
        stats->visible = visible;
        stats->exactFallbacks = exactFallbacks;
        stats->blockBounded = blockBounded;
        stats->blockHidden = blockHidden;
        stats->traversal = total;
        stats->seconds =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    }
    return out;
}

}  // namespace terracast
