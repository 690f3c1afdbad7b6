#pragma once

#include <cstdint>
#include <limits>

#include <glm/glm.hpp>

#include <terracast/core/Camera.h>
#include <terracast/core/Terrain.h>

namespace terracast {

/// How a ray walks the height field from its start point.
enum class Traversal {
    Grid,     ///< 2-D DDA over cells (Amanatides & Woo 1987)
    Pyramid,  ///< maximum-mipmap walk over the min/max pyramid (Tevs, Ihrke & Seidel 2008)
};

/// A ray in grid space (see GridFrame): t is the world distance in metres.
struct GridRay {
    glm::vec3 origin{0.0f};
    glm::vec3 dir{0.0f};
};
GridRay gridRayFromWorld(const GridFrame& frame, const WorldRay& ray);

/// The grid-space primary rays of a camera, with the per-frame constants (field
/// of view, grid inverse) computed once: ray(x, y) equals
/// gridRayFromWorld(frame, camera.primaryRay(x, y)) bit for bit.
class PrimaryGridRays {
  public:
    PrimaryGridRays(const Camera& camera, const GridFrame& frame);
    GridRay operator()(int x, int y) const;
    /// The unit world direction of pixel (x, y)'s ray.
    glm::dvec3 worldDir(int x, int y) const;

  private:
    Camera _camera;
    double _tanY, _tanX;
    glm::dmat2 _gridFromXY;
    GridFrame _frame;
    glm::vec3 _gridOrigin;  ///< the camera position in grid space, shared by every ray
};

/// The first hit of a ray with the terrain surface (DESIGN.md: two triangles per
/// cell along the diagonal from sample (i, j) to (i+1, j+1)).
struct Hit {
    float t = std::numeric_limits<float>::infinity();  ///< world metres along the ray
    int i = -1;                                        ///< cell column
    int j = -1;                                        ///< cell row
    int triangle = -1;  ///< 0: u >= v half (samples 00,10,11); 1: u < v half (00,11,01)
    bool valid() const { return triangle >= 0; }
};
// Sixteen bytes, so that a walk returns it in two registers: as a 20-byte struct (it
// held the round Earth's segment, now HitRay::segment) it went through memory, and
// its reader stalled on the walk's just-written stores (3–7 % of the round Earth's
// cast, BENCHMARKS.md).
static_assert(sizeof(Hit) == 16);

/// Work counters of a traversal, summed over rays.
struct TraversalStats {
    std::uint64_t rays = 0;
    std::uint64_t cellsTested = 0;   ///< cells whose triangles were intersected
    std::uint64_t cellsVisited = 0;  ///< cells stepped through (tested or z-rejected)
    std::uint64_t nodesVisited = 0;  ///< pyramid boxes examined
    std::uint64_t nodesSkipped = 0;  ///< pyramid boxes the ray passed above or below
    std::uint64_t segments = 0;      ///< round Earth: grid-space segments walked
    std::uint64_t horizonSpans = 0;  ///< viewshed: lines walked in part only (SightHorizon)
    TraversalStats& operator+=(const TraversalStats& o) {
        segments += o.segments;
        horizonSpans += o.horizonSpans;
        rays += o.rays;
        cellsTested += o.cellsTested;
        cellsVisited += o.cellsVisited;
        nodesVisited += o.nodesVisited;
        nodesSkipped += o.nodesSkipped;
        return *this;
    }
};

/// Intersects the ray with the two triangles of cell (i, j); hits with t < 0 and
/// cells with a nodata corner are ignored. A pure function of (ray, cell): every
/// traversal mode calls it, which is what makes their hits identical.
Hit intersectCell(const HeightField& heights, const GridRay& ray, int i, int j);

/// First hit along the ray at or after world distance `tStart` (>= 0), walking with
/// `traversal`. Rays are clipped to the grid's bounds first. Every mode visits the
/// same sequence of cells (it only skips cells whose bounds exclude a hit), so
/// every mode returns the same Hit for a ray whose true first hit is >= tStart.
/// `startLevel` is the pyramid level the walk starts at (-1: the top); a ray that
/// starts on a box of the GPU pass is already near the surface and starts at 0.
/// Hits beyond `tEnd` are not looked for (the end of a round-Earth segment).
Hit castRay(const Terrain& terrain, const GridRay& ray, Traversal traversal, float tStart,
            TraversalStats& stats, int startLevel = -1,
            float tEnd = std::numeric_limits<float>::infinity());

struct KnotSchedule;

/// A ray of the round Earth as straight grid-space segments (EarthRays.h): segment
/// k runs from depth schedule.depth(k) to depth(k + 1).
class RaySegments {
  public:
    virtual ~RaySegments() = default;
    /// Segment k as a grid-space ray: t = 0 at knot k, t = depth(k + 1) − depth(k)
    /// at knot k + 1 (the direction per unit of depth). False where the curve has
    /// no grid position (outside a projected CRS's domain): the segment is skipped.
    virtual bool segment(int k, GridRay& ray) const = 0;
    /// For a cast whose end was left open (castPath's `openEnd`): the depth past
    /// which the ray can meet no terrain, if later than `zEnd` (then true and zEnd
    /// is set to it). The default: no terrain past `zEnd`.
    virtual bool extendEnd(double& zEnd) const {
        (void)zEnd;
        return false;
    }
};

/// Where on its ray a round-Earth hit lies: the segment's grid ray (on a wrapping
/// grid, the copy hit) and the hit's t along it.
struct HitRay {
    GridRay ray;
    float t = 0;
    int segment = -1;  ///< the ray's segment holding the hit (castPath)
    /// The hit's grid point, origin + t · dir in double.
    glm::dvec3 gridPoint() const;
};

/// A hit of castPath with where on its segment it lies.
struct PathHit {
    Hit hit;  ///< t: world metres along the ray (depth × dirLength)
    HitRay on;
};

/// Where a round-Earth walk writes the hit it finds (nothing on a miss): a PathHit,
/// or a frame's two hit buffers. A frame's rays write their hits once, where they
/// are kept: a 48-byte result returned through three calls was read back while its
/// stores were in flight (a failed store-to-load forward per copy), which cost a
/// fifth of what the round Earth's primary rays cost beyond the flat Earth's.
struct PathHitOut {
    Hit& hit;
    HitRay& on;
    explicit PathHitOut(PathHit& h) : hit(h.hit), on(h.on) {}
    PathHitOut(Hit& h, HitRay& o) : hit(h), on(o) {}
};

/// One segment of a round-Earth ray walked as castPath walks it (for callers that
/// find the segment themselves, PrimaryEarthRays' start on a GPU box). The
/// terrain's constants are computed once by of().
struct PathWalk {
    const Terrain* terrain = nullptr;
    double period = 0, rootMax = 0, tileCells = 1, invExaggeration = 1;
    double curvature = 0, mapError = 0, minSpacing = 1;
    int top = 0;
    bool empty = true;
    static PathWalk of(const Terrain& terrain);
    /// How far (cells, grid heights) a run of n segments from knot k may stray from
    /// the chord between its end knots.
    glm::dvec2 runMargin(const KnotSchedule& schedule, int k, int n, double dirLength,
                         double tFar) const;
    /// True when the segment over [t0, t1], whose lowest height is `low`, passes at
    /// least the margins above every sample of the pyramid boxes over its
    /// footprint (or misses the grid).
    bool aboveFootprint(const GridRay& seg, float t0, float t1, double low, double marginCells,
                        double marginZ) const;
    /// Knot k as a hit when the ray crosses the surface there, between segments:
    /// they are rounded to float apart, so a crossing within that rounding of a knot
    /// can fall between two of them (`before`, segment k − 1, ends a hair above the
    /// surface, `seg`, segment k, starts a hair below) and neither walk sees it
    /// (the ray would tunnel through): then true, and the hit written to `out`. (A
    /// ray that is under the surface at both sides of the knot came there through a
    /// hole or the grid's side, not by a crossing.)
    bool crossingAtKnot(const GridRay& before, const GridRay& seg, int k,
                        const KnotSchedule& schedule, double dirLength, PathHitOut out) const;
    /// Segment k of a ray (`seg`, see RaySegments) over depths [zStart, zEnd];
    /// `startLevel` -1: a pyramid level fit for the segment's length. `leaving`: the
    /// ray ends above the highest sample and rising (no later segment can hit).
    /// `above` (optional): set when the segment passed above every box of its
    /// footprint (so its far knot is above the surface: no crossingAtKnot there).
    /// True and the hit written to `out` on a hit.
    bool segment(const GridRay& seg, int k, const KnotSchedule& schedule, double dirLength,
                 double zStart, double zEnd, Traversal traversal, TraversalStats& stats,
                 int startLevel, bool& leaving, PathHitOut out, bool* above = nullptr) const;
    /// castPath with this walk's constants, writing its hit to `out`: true on a hit.
    bool cast(const RaySegments& segments, const KnotSchedule& schedule, double dirLength,
              double zStart, double zEnd, Traversal traversal, TraversalStats& stats,
              PathHitOut out, int startLevel = -1, int firstSegment = -1,
              const GridRay* before = nullptr, bool openEnd = false) const;
};

/// First hit of a round-Earth ray at a depth in [zStart, zEnd], walking its
/// segments in order with `traversal` (see castRay; each segment is walked as a
/// ray of its own from where the previous one ended). On a grid that wraps around
/// the Earth (Globe::columnsPerTurn) a segment is walked in every copy of the grid
/// it crosses. Same hit for every traversal and every zStart up to the hit.
/// `firstSegment`: schedule.segmentOf(zStart) when the caller knows it (-1: computed).
/// `before`: segment firstSegment − 1 when the caller walked it up to zStart (the
/// knot between is checked with it; null: taken from `segments` when zStart is that
/// knot). `openEnd`: zEnd is a knot's depth the caller expects the hit before,
/// not the ray's end; reaching it, the walk asks segments.extendEnd for the end
/// (most rays that start on a GPU box hit within a segment or two, and never need
/// the terrain bounds' clip). @attention terrain.globe is set.
PathHit castPath(const Terrain& terrain, const RaySegments& segments, const KnotSchedule& schedule,
                 double dirLength, double zStart, double zEnd, Traversal traversal,
                 TraversalStats& stats, int startLevel = -1, int firstSegment = -1,
                 const GridRay* before = nullptr);

/// Reference: the nearest hit over every triangle of the grid (O(cells); tests only).
Hit castBruteForce(const HeightField& heights, const GridRay& ray);

/// The world position of a hit on `ray` (grid space).
glm::dvec3 hitPointGrid(const GridRay& ray, const Hit& hit);

}  // namespace terracast
