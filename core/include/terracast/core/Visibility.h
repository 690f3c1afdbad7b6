#pragma once
// What can be seen from where (issue 14): lines of sight over the exact surface,
// through the same walks as `render` (RayCaster.cpp, the round Earth's curves of
// EarthRays.h), and viewsheds on the DEM's grid.
//
// A sight line runs from a point A to a point B of the world frame (World.h:
// ECEF on the round Earth, the map frame on the flat one; use a terrain with
// exaggeration 1, heights are real). It is straight, or, with the terrain's
// refraction coefficient k, the arc from A through B bent towards the Earth with
// curvature k cos(e) / R (e its elevation at A, the render's model: the arc
// bulges above the chord by k L² / 8R, so refraction lets one see further). B is
// visible from A when the line meets the surface nowhere before B. The test leaves
// out the line's last stretch over the triangle that holds B (half the way to the
// nearest cell edge or diagonal not through B: 0.35 cells before a sample; at least
// 1e-6 of the length and 1 cm). Nothing is lost: there the surface is a plane and
// the line straight, so the line's height over it is linear, no less than the
// smaller of its values at the stretch's ends, the walk's stop and B (the target
// height, ≥ 0). What is gained: a line to a target on the ground no longer ends on
// the surface, where its float rounding made a line that meets it at a grazing
// angle a toss-up (between the viewshed's filter and the exact walk, too).

#include <cstdint>
#include <functional>
#include <optional>
#include <vector>

#include <glm/glm.hpp>

#include <terracast/core/EarthRays.h>
#include <terracast/core/RayCaster.h>
#include <terracast/core/SightHorizon.h>
#include <terracast/core/Terrain.h>
#include <terracast/core/World.h>

namespace terracast {

/// Where the DEM's holes are, by tiles of 16 × 16 cells: a sight line that passes
/// over a hole may come out of it below the surface, which the walk (a search for
/// crossings of the cells' triangles) does not see; the lines that pass near one are
/// checked along their profile too. Build once per terrain.
class HoleTiles {
  public:
    static constexpr int kTileLog2 = 4;
    explicit HoleTiles(const HeightField& heights);
    /// Only samples [i0, i1] × [j0, j1] read: the cells outside count as holes (a
    /// line near them takes the careful way), for lines that stay inside the box.
    HoleTiles(const HeightField& heights, int i0, int j0, int i1, int j1);
    bool empty() const { return _count == 0; }
    /// The samples in holes among those read.
    std::uint64_t holeSamples() const { return _samples; }
    /// True when a cell with a hole corner lies in the box spanned by grid points a
    /// and b, widened by `margin` cells.
    bool near(glm::dvec2 a, glm::dvec2 b, double margin) const;
    /// True when such a cell lies near the straight segment from a to b: the segment
    /// in pieces of about a tile, each tested by its box widened by `margin` cells.
    bool nearSegment(glm::dvec2 a, glm::dvec2 b, double margin) const;

  private:
    int _tilesX = 0, _tilesY = 0;
    std::uint64_t _count = 0;    ///< hole samples, plus one for cells beyond the box
    std::uint64_t _samples = 0;  ///< hole samples read
    std::vector<std::uint32_t> _sums;  ///< (tilesX + 1) × (tilesY + 1) prefix sums
};

/// Where a sight line first meets the terrain.
struct SightObstruction {
    double fraction = 0;        ///< of the line's length, from A
    double distanceMeters = 0;  ///< along the line from A (the arc's length on the round Earth)
    glm::dvec3 grid{0.0};       ///< (i, j, surface height): the point hit
};

/// The line's height over the surface at one breakpoint of the surface along it.
struct SightProfilePoint {
    double fraction = 0;        ///< of the line's length, from A
    double distanceMeters = 0;  ///< along the line
    glm::dvec2 grid{0.0};       ///< where the line passes over (fractional i, j)
    double lineHeight = 0;      ///< the line's height (above the ellipsoid; flat: map z)
    double terrainHeight = 0;   ///< the surface's height there; NaN over a hole
};

/// What the sight lines from one point share (compute once per observer).
struct SightOrigin {
    glm::dvec3 point{0.0};
    glm::dvec3 up{0.0, 0.0, 1.0};  ///< the local vertical there
    double refraction = 0;         ///< round Earth: the effective k there
    double nearI = 0;              ///< round Earth: its grid column (the globe's unwrap)
    glm::dvec2 grid{0.0};          ///< where it stands over the grid (fractional i, j)
    static SightOrigin at(const Terrain& terrain, const World& world, glm::dvec3 point);
};

class SightLine {
  public:
    /// @attention `terrain` and `holes` (its HoleTiles) outlive the line; its
    /// exaggeration is 1.
    SightLine(const Terrain& terrain, const HoleTiles& holes, const World& world, glm::dvec3 from,
              glm::dvec3 to)
        : SightLine(terrain, holes, world, SightOrigin::at(terrain, world, from), to) {}
    /// `toGrid`: B over the grid, where the caller has it exactly (a sample's i, j;
    /// else taken from `to`).
    SightLine(const Terrain& terrain, const HoleTiles& holes, const World& world,
              const SightOrigin& from, glm::dvec3 to,
              std::optional<glm::dvec2> toGrid = std::nullopt);

    double lengthMeters() const { return _lengthMeters; }
    /// The first point where the line meets the surface before its end, or nullopt
    /// when the line is clear (B is visible from A): nowhere below the surface where
    /// there is one (a line that comes out of a hole below the surface is blocked
    /// where it does).
    ///
    /// `horizon` (flat Earth; ignored on the round one): a SightHorizon of the
    /// terrain's heights around this line's A (its grid position and height): the
    /// span over which it has the surface under the line is not walked (the first
    /// crossing is the same).
    std::optional<SightObstruction> obstruction(TraversalStats& stats,
                                                const SightHorizon* horizon = nullptr) const;
    bool clear(TraversalStats& stats, const SightHorizon* horizon = nullptr) const {
        return !obstruction(stats, horizon);
    }
    /// The line over the surface at A, at B and at every point between where the
    /// surface's slope can change under it (the cell edges and diagonals it crosses):
    /// between two such points both are straight, so the least clearance of the line
    /// over the surface is the least over these points.
    std::vector<SightProfilePoint> profile() const { return profile(0.0, 1.0); }

  private:
    /// Flat Earth: the segment's length over the grid, cells.
    double flatCells() const { return glm::length(glm::dvec2(glm::dvec3(_flat.dir))); }
    /// Flat Earth: the span (cells from A) the horizon has clear; empty without one.
    SightHorizon::Span knownClear(const SightHorizon* horizon, TraversalStats& stats) const;
    /// Whether the line passes near a hole (then obstruction checks its profile);
    /// flat Earth: its part between fractions f0 and f1 (round Earth: the whole).
    bool nearHoles(double f0 = 0.0, double f1 = 1.0) const;
    /// The first crossing of the cells' triangles before the end, walked outside
    /// the span `known` clear (knownClear).
    std::optional<SightObstruction> crossing(TraversalStats& stats, SightHorizon::Span known) const;
    /// profile(); flat Earth: its part between fractions f0 and f1 (both ends
    /// included as points); round Earth: the whole line.
    std::vector<SightProfilePoint> profile(double f0, double f1) const;
    const Terrain& _terrain;
    const HoleTiles& _holes;
    double _lengthMeters = 0;
    double _endFraction = 1;  ///< where the visibility test stops (the margin before B)
    // Flat Earth: one grid-space segment, t in [0, 1].
    GridRay _flat;
    // Round Earth: the curve and its knots.
    CurvedRay _curve;
    KnotSchedule _schedule;
    double _nearI = 0;
    glm::dvec2 _gridA{0.0}, _gridB{0.0};  ///< the ends over the grid
};

/// How far a sight line stays above the ground between its ends (the interior
/// points of its profile, not over holes); `meters` is +inf when it has none.
struct SightClearance {
    double meters = 0;     ///< least height of the line over the surface (< 0: blocked)
    double atMeters = 0;   ///< where, along the line
    /// With a wavelength: the least of the clearance over the first Fresnel zone's
    /// radius sqrt(λ d1 d2 / (d1 + d2)) (1: the zone just clear), and where.
    double fresnelFraction = 0;
    double fresnelAtMeters = 0;
};
SightClearance sightClearance(const std::vector<SightProfilePoint>& profile,
                              double lengthMeters, double wavelengthMeters = 0.0);

/// What a viewshed computes per sample of the grid.
enum class ViewshedMode {
    Visible,    ///< 1 where the target there is visible, 0 where it is not
    MinHeight,  ///< the height above the ground a target needs to be seen (0: visible)
};

struct ViewshedRequest {
    glm::dvec2 observerGrid{0.0};    ///< where the observer stands (fractional i, j)
    double observerHeightMeters = 1.7;  ///< above the surface there
    double targetHeightMeters = 0.0;    ///< above the surface at each sample
    double maxDistanceMeters = 0.0;     ///< 0: no limit (horizontal distance, on the ellipsoid)
    ViewshedMode mode = ViewshedMode::Visible;
};

/// Counters of a viewshed computation.
struct ViewshedStats {
    std::uint64_t targets = 0;  ///< samples tested
    std::uint64_t visible = 0;
    /// Targets whose visibility at the ground was walked along their exact sight
    /// line (all of them on the flat Earth; on the round Earth those the
    /// curvature-corrected filter left undecided, see viewshed()).
    std::uint64_t exactFallbacks = 0;
    /// Round Earth, visible mode: targets whose filter bound was their block's
    /// (no geodetic inverse of their own; see viewshed()).
    std::uint64_t blockBounded = 0;
    /// Of those, targets found hidden with the rest of their block, by one
    /// obstruction for all (no test of their own; see viewshed()).
    std::uint64_t blockHidden = 0;
    double seconds = 0;
    TraversalStats traversal;
};

/// Per sample (i, j) of the grid (row-major, width × height): the mode's value,
/// NaN where there is nothing to see (a hole, beyond the distance limit). Rows in
/// parallel. `progress(done fraction)` is called now and then (may be empty).
/// Every value is its SightLines' (on the round Earth most are decided by a
/// conservative flat-grid filter that brackets the exact line; the rest walk it:
/// ViewshedStats::exactFallbacks). The filter's bound on how far the exact line
/// strays from its flat stand-in is taken per block of 16 × 16 samples where the
/// block's corners agree on it (ViewshedStats::blockBounded), else per target.
/// @attention the observer's grid position is on the surface (surfaceHeight has
/// a value there); the terrain's exaggeration is 1.
std::vector<float> viewshed(const Terrain& terrain, const World& world,
                            const ViewshedRequest& request, ViewshedStats* stats = nullptr,
                            const std::function<void(double)>& progress = {});

/// visibleViewshed()'s byte per sample.
struct VisibleCodes {
    static constexpr std::uint8_t kHidden = 0, kVisible = 1, kNone = 255;  ///< none: NaN's
};
/// viewshed() in the visible mode (`request.mode` must be Visible), a byte per
/// sample instead of a float: a quarter of the memory on a large grid.
std::vector<std::uint8_t> visibleViewshed(const Terrain& terrain, const World& world,
                                          const ViewshedRequest& request,
                                          ViewshedStats* stats = nullptr,
                                          const std::function<void(double)>& progress = {});

/// The world position of a point `heightAboveGround` over the surface at grid
/// position `grid`; nullopt off the grid or over a hole.
std::optional<glm::dvec3> pointAboveGround(const Terrain& terrain, const World& world,
                                           glm::dvec2 grid, double heightAboveGround);

}  // namespace terracast
