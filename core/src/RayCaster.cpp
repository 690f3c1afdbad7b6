// Exact ray casting of the two-triangles-per-cell height field surface.
//
// Traversals: the 2-D DDA of Amanatides & Woo, "A Fast Voxel Traversal Algorithm
// for Ray Tracing" (Eurographics 1987), and the maximum-mipmap walk of Tevs, Ihrke
// & Seidel, "Maximum Mipmaps for Fast, Accurate, and Scalable Dynamic Height Field
// Rendering" (I3D 2008), here over a min/max pyramid whose leaves are tiles of
// cells. Start distances from the GPU (Balciunas, Dulley & Zuffo, "GPU-Assisted Ray
// Casting of Large Scenes", RT 2006) enter as tStart.
//
// Exactness across modes: every mode walks the same cell sequence. The cell
// holding the ray at distance t is defined by the grid-line crossing distances
// tx(k) = (k - ox) / dx and ty(k) (a cell is entered when its entry line's
// crossing is <= t; simultaneous crossings step diagonally). The DDA steps by
// exactly those crossings, and a walk that jumps (a pyramid skip, a GPU start)
// re-derives its cell from the same crossings, so it lands on a cell of the same
// sequence. Cells are only skipped when conservative bounds exclude a hit, and
// the hit test is a pure function of (ray, cell): the first hit is the same.

#include <terracast/core/RayCaster.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <optional>

#include <terracast/core/Check.h>
#include <terracast/core/EarthRays.h>

namespace terracast {

namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();
// Tolerance of the in-triangle test, in cell units: closes cracks between
// neighbouring triangles that float rounding would otherwise open.
constexpr double kEdgeTolerance = 1e-6;

/// The crossings of one axis: distance at which the ray crosses grid line k.
struct Axis {
    float origin;
    float invDir;  // 1 / dir, ±inf for dir == 0
    int step;      // +1, -1 or 0
    int cells;     // cell count along this axis

    float crossing(int line) const { return (float(line) - origin) * invDir; }
    /// Distance at which the ray leaves cell c along this axis (+inf if never).
    float exitOf(int c) const {
        if (step > 0) return crossing(c + 1);
        if (step < 0) return crossing(c);
        return kInf;
    }
    /// The cell holding the ray at distance t, consistent with exitOf.
    int cellAt(float t, float position) const {
        // floor(position) clamped to [-1, cells] before the conversion: far off the
        // grid a float exceeds int's range (found by fuzz_dem_loader). On [0, cells)
        // the truncation is the floor (std::floor is a libm call without SSE4.1).
        int c = cells;
        if (!(position >= 0.0f))
            c = -1;
        else if (position < float(cells))
            c = int(position);
        if (step == 0) return c;
        if (step > 0) {
            while (c < cells && crossing(c + 1) <= t) ++c;
            while (c > -1 && crossing(c) > t) --c;
        } else {
            while (c > -1 && crossing(c) <= t) --c;
            while (c < cells && crossing(c + 1) > t) ++c;
        }
        return c;
    }
};

Axis makeAxis(float origin, float dir, int cells) {
    Axis a;
    a.origin = origin;
    a.cells = cells;
    if (dir > 0) {
        a.step = 1;
        a.invDir = 1.0f / dir;
    } else if (dir < 0) {
        a.step = -1;
        a.invDir = 1.0f / dir;
    } else {
        a.step = 0;
        a.invDir = kInf;
    }
    return a;
}

/// Everything a walk needs about one ray, computed once.
struct RayState {
    GridRay ray;
    Axis ax, ay;
    float tEnter = 0, tExit = -1;
    /// Hits beyond this are not on the ray (a round-Earth segment's end; +inf for a
    /// whole ray): a cell the ray enters before it may hold a crossing after it.
    float tLimit = kInf;
    float epsZ = 0;  // slack of the "ray above/below the box" tests, grid z units

    float zAt(float t) const { return ray.origin.z + t * ray.dir.z; }
    /// True when the ray over [t0, t1] may touch heights in [lo, hi].
    bool mayTouch(float t0, float t1, float lo, float hi) const {
        const float za = zAt(t0), zb = zAt(t1);
        return std::min(za, zb) <= hi + epsZ && std::max(za, zb) >= lo - epsZ;
    }
};

/// Clips the ray to the grid's box, the height range and [tStart, tEnd]; false when
/// it misses.
bool setup(const Terrain& terrain, const GridRay& ray, float tStart, float tEnd, RayState& s) {
    const HeightField& hf = terrain.heights;
    const MinMax root = terrain.pyramid.root();
    if (root.empty()) return false;
    // A ray with a NaN or infinite component (a degenerate camera or grid frame)
    // hits nothing; the walks below assume finite cell coordinates.
    if (!std::isfinite(ray.origin.x) || !std::isfinite(ray.origin.y) ||
        !std::isfinite(ray.origin.z) || !std::isfinite(ray.dir.x) || !std::isfinite(ray.dir.y) ||
        !std::isfinite(ray.dir.z) || std::isnan(tStart))
        return false;
    s.ray = ray;
    s.tLimit = tEnd;
    s.ax = makeAxis(ray.origin.x, ray.dir.x, hf.cellsX());
    s.ay = makeAxis(ray.origin.y, ray.dir.y, hf.cellsY());
    float t0 = std::max(tStart, 0.0f), t1 = tEnd;
    auto clipAxis = [&](const Axis& a) {
        if (a.step == 0) {
            if (!(a.origin >= 0.0f && a.origin <= float(a.cells))) t1 = -1.0f;
            return;
        }
        const float ta = a.crossing(a.step > 0 ? 0 : a.cells);
        const float tb = a.crossing(a.step > 0 ? a.cells : 0);
        t0 = std::max(t0, ta);
        t1 = std::min(t1, tb);
    };
    clipAxis(s.ax);
    clipAxis(s.ay);
    // The height range: a hit lies between the lowest and highest sample.
    const float maxAbs = std::max(std::abs(root.min), std::abs(root.max));
    const float zSlack = 1e-3f + 4e-6f * maxAbs;
    const float lo = root.min - zSlack, hi = root.max + zSlack;
    if (ray.dir.z == 0.0f) {
        if (!(ray.origin.z >= lo && ray.origin.z <= hi)) return false;
    } else {
        const float inv = 1.0f / ray.dir.z;
        const float ta = (lo - ray.origin.z) * inv, tb = (hi - ray.origin.z) * inv;
        t0 = std::max(t0, std::min(ta, tb));
        t1 = std::min(t1, std::max(ta, tb));
    }
    if (!(t0 <= t1) || !std::isfinite(t1)) return false;  // NaN tEnd: no segment
    s.tEnter = t0;
    s.tExit = t1;
    // The box tests compare the ray's height at cell or box boundaries with the box;
    // allow for rounding of heights and of distances (relative 4e-6 of the far end).
    s.epsZ = zSlack + std::abs(ray.dir.z) * 4e-6f * (1.0f + t1);
    return true;
}

bool hasHole(float a, float b, float c, float d) {
    return std::isnan(a) || std::isnan(b) || std::isnan(c) || std::isnan(d);
}

/// The four samples of a cell: h00 = (i, j), h10 = (i+1, j), h01 = (i, j+1), h11.
struct CellCorners {
    float h00, h10, h01, h11;
    bool hole() const { return hasHole(h00, h10, h01, h11); }
};

CellCorners cornersOf(const HeightField& hf, int i, int j) {
    return {hf.at(i, j), hf.at(i + 1, j), hf.at(i, j + 1), hf.at(i + 1, j + 1)};
}

Hit intersectCorners(const GridRay& ray, int i, int j, const CellCorners& c);

/// After a step by `step` to cell c along one axis: the offsets (lo, hi) of the
/// cell's two lines c and c + 1; the line shared with the previous cell carries over.
template <typename OffsetOf>
void stepLines(std::size_t& lo, std::size_t& hi, int step, int c, OffsetOf offsetOf) {
    if (step > 0) {
        lo = hi;
        hi = offsetOf(c + 1);
    } else {
        hi = lo;
        lo = offsetOf(c);
    }
}

/// Walks cells from (i, j) at distance t until a hit, the end of the ray, or the
/// cell leaves [iLo, iHi) × [jLo, jHi). Updates i, j, t to where it stopped.
/// Incremental but exact: each crossing is still computed from its grid line
/// (Axis::exitOf), only for the axis that stepped; the samples shared with the
/// previous cell, their tiled offsets and the ray's height at the shared boundary
/// are carried over.
Hit walkCells(const HeightField& hf, const RayState& s, int& iInOut, int& jInOut, float& tInOut,
              int iLo, int iHi, int jLo, int jHi, TraversalStats& stats) {
    // Locals, not the references: stores through them could alias the ray state and
    // would keep every field in memory.
    int i = iInOut, j = jInOut;
    float t = tInOut;
    if (!(i >= iLo && i < iHi && j >= jLo && j < jHi && t <= s.tExit)) return {};
    const Axis ax = s.ax, ay = s.ay;
    const float oz = s.ray.origin.z, dz = s.ray.dir.z, epsZ = s.epsZ, tExit = s.tExit;
    // A walk only moves in its step direction, so it leaves the range at one end.
    const int iStop = ax.step > 0 ? iHi : iLo - 1, jStop = ay.step > 0 ? jHi : jLo - 1;
    // The line each axis leaves its cell by, relative to the cell (exitOf).
    const int exitX = ax.step > 0 ? 1 : 0, exitY = ay.step > 0 ? 1 : 0;
    const float* samples = hf.data();
    std::size_t col0 = hf.columnOffset(i), col1 = hf.columnOffset(i + 1);
    std::size_t row0 = hf.rowOffset(j), row1 = hf.rowOffset(j + 1);
    float nx = ax.exitOf(i), ny = ay.exitOf(j);
    float za = oz + t * dz;
    CellCorners c{samples[col0 + row0], samples[col1 + row0], samples[col0 + row1],
                  samples[col1 + row1]};
    std::uint64_t visited = 0, tested = 0;
    Hit hit;
    for (;;) {
        const float tNext = std::min(nx, ny);
        ++visited;
        const float zb = oz + std::min(tNext, tExit) * dz;  // RayState::zAt
        // A hole's NaN corners make lo/hi arbitrary; intersectCorners refuses holes.
        const float lo = std::min(std::min(c.h00, c.h10), std::min(c.h01, c.h11));
        const float hi = std::max(std::max(c.h00, c.h10), std::max(c.h01, c.h11));
        if (std::min(za, zb) <= hi + epsZ && std::max(za, zb) >= lo - epsZ && !c.hole()) {
            ++tested;
            hit = intersectCorners(s.ray, i, j, c);
            if (hit.valid()) {
                if (hit.t <= s.tLimit) break;
                hit = {};
            }
        }
        if (!(tNext < kInf)) {  // a vertical ray never leaves its cell
            t = kInf;
            break;
        }
        // A stepping axis has a non-zero step: its exit crossing was finite.
        const bool stepX = nx == tNext, stepY = ny == tNext;
        if (stepX) i += ax.step;
        if (stepY) j += ay.step;
        t = tNext;
        if ((stepX && i == iStop) || (stepY && j == jStop) || !(t <= tExit)) break;
        za = zb;  // zAt(t): t = tNext <= tExit here
        if (stepX) {
            nx = ax.crossing(i + exitX);
            stepLines(col0, col1, ax.step, i, [&](int k) { return hf.columnOffset(k); });
        }
        if (stepY) {
            ny = ay.crossing(j + exitY);
            stepLines(row0, row1, ay.step, j, [&](int k) { return hf.rowOffset(k); });
        }
        if (stepX && stepY) {
            c = {samples[col0 + row0], samples[col1 + row0], samples[col0 + row1],
                 samples[col1 + row1]};
        } else if (stepX) {
            if (ax.step > 0)
                c = {c.h10, samples[col1 + row0], c.h11, samples[col1 + row1]};
            else
                c = {samples[col0 + row0], c.h00, samples[col0 + row1], c.h01};
        } else {
            if (ay.step > 0)
                c = {c.h01, c.h11, samples[col0 + row1], samples[col1 + row1]};
            else
                c = {samples[col0 + row0], samples[col1 + row0], c.h00, c.h10};
        }
    }
    iInOut = i;
    jInOut = j;
    tInOut = t;
    stats.cellsVisited += visited;
    stats.cellsTested += tested;
    return hit;
}

Hit walkGrid(const Terrain& terrain, const RayState& s, TraversalStats& stats) {
    const HeightField& hf = terrain.heights;
    float t = s.tEnter;
    const glm::vec3 p = s.ray.origin + t * s.ray.dir;
    int i = std::clamp(s.ax.cellAt(t, p.x), 0, hf.cellsX() - 1);
    int j = std::clamp(s.ay.cellAt(t, p.y), 0, hf.cellsY() - 1);
    return walkCells(hf, s, i, j, t, 0, hf.cellsX(), 0, hf.cellsY(), stats);
}

Hit walkPyramid(const Terrain& terrain, const RayState& s, int startLevel, TraversalStats& stats) {
    const HeightField& hf = terrain.heights;
    const MinMaxPyramid& pyr = terrain.pyramid;
    const int top = pyr.topLevel();
    const int cellsX = hf.cellsX(), cellsY = hf.cellsY();
    float t = s.tEnter;
    glm::vec3 p = s.ray.origin + t * s.ray.dir;
    int i = std::clamp(s.ax.cellAt(t, p.x), 0, cellsX - 1);
    int j = std::clamp(s.ay.cellAt(t, p.y), 0, cellsY - 1);
    int level = startLevel < 0 ? top : std::min(startLevel, top);
    while (i >= 0 && i < cellsX && j >= 0 && j < cellsY && t <= s.tExit) {
        const int shift = pyr.layout().cellLog2(level);
        const int nx = i >> shift, ny = j >> shift;
        const MinMax& box = pyr.node(level, nx, ny);
        ++stats.nodesVisited;
        // Box bounds in cells; the ray leaves the box at the first crossing of them.
        const int bx0 = nx << shift, by0 = ny << shift;
        const int bx1 = std::min(bx0 + (1 << shift), cellsX);
        const int by1 = std::min(by0 + (1 << shift), cellsY);
        const float exitX = s.ax.step > 0   ? s.ax.crossing(bx1)
                            : s.ax.step < 0 ? s.ax.crossing(bx0)
                                            : kInf;
        const float exitY = s.ay.step > 0   ? s.ay.crossing(by1)
                            : s.ay.step < 0 ? s.ay.crossing(by0)
                                            : kInf;
        const float tBoxExit = std::min(exitX, exitY);
        if (box.empty() || !s.mayTouch(t, std::min(tBoxExit, s.tExit), box.min, box.max)) {
            ++stats.nodesSkipped;
            if (!(tBoxExit < kInf)) break;
            t = tBoxExit;
            p = s.ray.origin + t * s.ray.dir;
            // Re-derive the cell from the crossings (the same sequence as the DDA).
            i = s.ax.cellAt(t, exitX == tBoxExit ? float(s.ax.step > 0 ? bx1 : bx0 - 1) : p.x);
            j = s.ay.cellAt(t, exitY == tBoxExit ? float(s.ay.step > 0 ? by1 : by0 - 1) : p.y);
            level = std::min(level + 1, top);
            continue;
        }
        if (level > 0) {
            --level;
            continue;
        }
        const Hit hit = walkCells(hf, s, i, j, t, bx0, bx1, by0, by1, stats);
        if (hit.valid()) return hit;
        level = std::min(1, top);
    }
    return {};
}

}  // namespace

namespace {
glm::vec3 originToGrid(const glm::dmat2& gridFromXY, const GridFrame& frame,
                       const glm::dvec3& origin) {
    const glm::dvec2 o = gridFromXY * (glm::dvec2(origin.x, origin.y) - frame.xyOffset);
    return glm::vec3(float(o.x), float(o.y), float(origin.z / frame.exaggeration));
}
glm::vec3 dirToGrid(const glm::dmat2& gridFromXY, const GridFrame& frame, const glm::dvec3& dir) {
    const glm::dvec2 d = gridFromXY * glm::dvec2(dir.x, dir.y);
    return glm::vec3(float(d.x), float(d.y), float(dir.z / frame.exaggeration));
}
}  // namespace

GridRay gridRayFromWorld(const GridFrame& frame, const WorldRay& ray) {
    const glm::dmat2 gridFromXY = glm::inverse(frame.xyFromGrid);
    return {originToGrid(gridFromXY, frame, ray.origin), dirToGrid(gridFromXY, frame, ray.dir)};
}

PrimaryGridRays::PrimaryGridRays(const Camera& camera, const GridFrame& frame)
    : _camera(camera),
      _tanY(camera.tanHalfFovY()),
      _tanX(_tanY * camera.aspect()),
      _gridFromXY(glm::inverse(frame.xyFromGrid)),
      _frame(frame),
      _gridOrigin(originToGrid(_gridFromXY, frame, camera.position)) {}

glm::dvec3 PrimaryGridRays::worldDir(int x, int y) const {
    return glm::normalize(_camera.dirThrough(double(x) + 0.5, double(y) + 0.5, _tanX, _tanY));
}

GridRay PrimaryGridRays::operator()(int x, int y) const {
    return {_gridOrigin, dirToGrid(_gridFromXY, _frame, worldDir(x, y))};
}

namespace {
Hit intersectCorners(const GridRay& ray, int i, int j, const CellCorners& c) {
    if (c.hole()) return {};
    const float h00 = c.h00, h10 = c.h10, h01 = c.h01, h11 = c.h11;
    // In double: the ray's float origin may lie thousands of cells away, and float
    // rounding of u(t) there would open cracks between neighbouring cells. Local
    // cell coordinates u = x - i, v = y - j of the ray: u(t) = pu + t·du.
    const double pu = double(ray.origin.x) - double(i), pv = double(ray.origin.y) - double(j);
    const double du = ray.dir.x, dv = ray.dir.y, dz = ray.dir.z, oz = ray.origin.z;
    double bestT = std::numeric_limits<double>::infinity();
    int bestTriangle = -1;
    // Each triangle is a plane z = h00 + a·u + b·v; solve z_ray(t) = plane(u(t), v(t)).
    auto tryPlane = [&](double a, double b, int triangle) {
        const double denom = dz - a * du - b * dv;
        if (denom == 0.0) return;
        const double t = (double(h00) + a * pu + b * pv - oz) / denom;
        if (!(t >= 0.0) || !(t < bestT)) return;
        const double u = pu + t * du, v = pv + t * dv;
        constexpr double e = kEdgeTolerance;
        const bool inside = triangle == 0 ? (v >= -e && u <= 1.0 + e && v <= u + e)   // 00, 10, 11
                                          : (u >= -e && v <= 1.0 + e && u <= v + e);  // 00, 11, 01
        if (!inside) return;
        bestT = t;
        bestTriangle = triangle;
    };
    tryPlane(double(h10) - double(h00), double(h11) - double(h10), 0);
    tryPlane(double(h11) - double(h01), double(h01) - double(h00), 1);
    if (bestTriangle < 0) return {};
    return {float(bestT), i, j, bestTriangle};
}
}  // namespace

Hit intersectCell(const HeightField& hf, const GridRay& ray, int i, int j) {
    return intersectCorners(ray, i, j, cornersOf(hf, i, j));
}

namespace {
Hit walk(const Terrain& terrain, const GridRay& ray, Traversal traversal, float tStart, float tEnd,
         TraversalStats& stats, int startLevel) {
    RayState s;
    if (!setup(terrain, ray, tStart, tEnd, s)) return {};
    return traversal == Traversal::Grid ? walkGrid(terrain, s, stats)
                                        : walkPyramid(terrain, s, startLevel, stats);
}
}  // namespace

Hit castRay(const Terrain& terrain, const GridRay& ray, Traversal traversal, float tStart,
            TraversalStats& stats, int startLevel, float tEnd) {
    ++stats.rays;
    return walk(terrain, ray, traversal, tStart, tEnd, stats, startLevel);
}

glm::dvec2 PathWalk::runMargin(const KnotSchedule& schedule, int k, int n, double dirLength,
                               double tFar) const {
    // The curve's sag over the run (curvature at most (1 + tan φ) / R_min, φ the grid's
    // highest latitude, uncapped here), the knots' errors (a knot between and the
    // chord's two ends, each within 1.5 × the lattice check's tolerance; the maps), in
    // metres; in cells by the smallest sample spacing.
    const double length = (schedule.depth(k + n) - schedule.depth(k)) * dirLength;
    const double metres = length * length * curvature / 8.0 + 4.5 * (0.02 + 4e-6 * tFar) +
                          mapError + 1e-6 * tFar + 0.01;
    return {metres / minSpacing, metres * invExaggeration};
}

PathWalk PathWalk::of(const Terrain& terrain) {
    TERRACAST_DCHECK(terrain.globe != nullptr);
    PathWalk w;
    const Globe& globe = *terrain.globe;
    const double phi = std::min(globe.maxAbsLatDeg(), 89.9) * 3.14159265358979323846 / 180.0;
    constexpr double kMinRadius = 6356752.314245 * 6356752.314245 / 6378137.0;
    w.curvature = (1.0 + std::tan(phi)) / kMinRadius;
    w.mapError = globe.mapErrorMeters();
    w.minSpacing = globe.minSampleSpacingMeters();
    w.terrain = &terrain;
    w.period = terrain.globe->columnsPerTurn();
    const MinMax root = terrain.pyramid.root();
    w.empty = root.empty();
    w.rootMax = double(root.max);
    w.top = terrain.pyramid.topLevel();
    w.tileCells = double(1 << terrain.pyramid.tileLog2());
    w.invExaggeration = 1.0 / terrain.frame.exaggeration;
    return w;
}

glm::dvec3 HitRay::gridPoint() const {
    return glm::dvec3(ray.origin) + double(t) * glm::dvec3(ray.dir);
}

bool PathWalk::segment(const GridRay& seg, int k, const KnotSchedule& schedule, double dirLength,
                       double zStart, double zEnd, Traversal traversal, TraversalStats& stats,
                       int startLevel, bool& leaving, PathHitOut out, bool* above) const {
    ++stats.segments;
    const double z0 = schedule.depth(k), z1 = schedule.depth(k + 1);
    const double length = z1 - z0;
    const float t0 = float(std::max(zStart - z0, 0.0));
    const float t1 = float(std::min(z1, zEnd) - z0);
    // A ray's height over the ellipsoid is convex in its length (straight, or bent
    // less than the Earth: |k| <= 1), so once it rises above the highest sample it
    // never comes down again. The slack covers the knots' errors (their lattice
    // blend and the maps, PrimaryEarthRays.h) in grid heights.
    const double startZ = double(seg.origin.z), endZ = startZ + length * double(seg.dir.z);
    const double slack = (0.05 + 1e-5 * z1 * dirLength) * invExaggeration;
    leaving = endZ > rootMax + slack && endZ - startZ > slack;
    // The pyramid walk starts at the level of a box about the segment's length (any
    // start level gives the same hit; the top would be a descent per segment).
    int level = startLevel;
    if (level < 0) {
        const double dx = double(seg.dir.x), dy = double(seg.dir.y);
        const double boxes = length * std::sqrt(dx * dx + dy * dy) / tileCells;
        level = boxes >= 2.0
                    ? std::min(top, int(std::bit_width(unsigned(std::min(boxes, 1e9)))) - 1)
                    : 0;
    }
    auto found = [&](const GridRay& ray, const Hit& hit) {
        out.hit = {float((z0 + double(hit.t)) * dirLength), hit.i, hit.j, hit.triangle};
        out.on = {ray, hit.t, k};
        return true;
    };
    if (period <= 0.0) {
        // Most segments of a ray from the camera pass far above the terrain beneath
        // them: a pyramid box or four over the segment's footprint say so before the
        // walk's setup. (Conservative: the segment is straight, its lowest point one
        // of its ends, its cells inside the footprint's box.)
        if (startLevel < 0) {
            const float zA = seg.origin.z + t0 * seg.dir.z, zB = seg.origin.z + t1 * seg.dir.z;
            if (aboveFootprint(seg, t0, t1, double(std::min(zA, zB)), 0.0, 0.0)) {
                if (above) *above = true;
                return false;
            }
        }
        const Hit hit = walk(*terrain, seg, traversal, t0, t1, stats, level);
        return hit.valid() && found(seg, hit);
    }
    // Copy n of a wrapping grid holds x in [n·P, (n + 1)·P]; walk the copies the
    // segment crosses in the order it meets them.
    const double xa = double(seg.origin.x) + double(t0) * double(seg.dir.x);
    const double xb = double(seg.origin.x) + double(t1) * double(seg.dir.x);
    const int nLo = int(std::floor(std::min(xa, xb) / period));
    const int nHi = int(std::floor(std::max(xa, xb) / period));
    if (nHi - nLo > 3) return false;  // a segment this long in i is not a ray of this grid
    for (int c = 0; c <= nHi - nLo; ++c) {
        const int n = seg.dir.x >= 0.0f ? nLo + c : nHi - c;
        GridRay copy = seg;
        copy.origin.x = float(double(seg.origin.x) - double(n) * period);
        const Hit hit = walk(*terrain, copy, traversal, t0, t1, stats, level);
        if (hit.valid()) return found(copy, hit);
    }
    return false;
}

bool PathWalk::crossingAtKnot(const GridRay& before, const GridRay& seg, int k,
                              const KnotSchedule& schedule, double dirLength,
                              PathHitOut out) const {
    const HeightField& hf = terrain->heights;
    // Where a point of the grid lies: its cell and triangle (in the copy of a wrapping
    // grid that holds it) and the surface's height there; none over a hole or off it.
    struct Under {
        double x, y, ground;
        int i, j, triangle;
    };
    auto under = [&](glm::dvec3 p) -> std::optional<Under> {
        if (period > 0.0) p.x -= std::floor(p.x / period) * period;
        if (!(p.x >= 0.0 && p.y >= 0.0 && p.x < double(hf.cellsX()) && p.y < double(hf.cellsY())))
            return std::nullopt;
        const int i = int(p.x), j = int(p.y);
        const CellCorners c = cornersOf(hf, i, j);  // read once, for the hole and the plane
        if (c.hole()) return std::nullopt;
        const double u = p.x - i, v = p.y - j;
        const int triangle = u >= v ? 0 : 1;
        const double ground = trianglePlane(c.h00, c.h10, c.h01, c.h11, triangle).heightAt(u, v);
        return Under{p.x, p.y, ground, i, j, triangle};
    };
    const glm::dvec3 start(seg.origin);
    // Most knots lie far above the ground: the level-0 box over the knot's cell says
    // so from the pyramid, in cache, where the cell's samples were a cache miss (a
    // plane's height inside its triangle is within rounding of its highest corner).
    if (const double x = period > 0.0 ? start.x - std::floor(start.x / period) * period : start.x;
        x >= 0.0 && start.y >= 0.0 && x < double(hf.cellsX()) && start.y < double(hf.cellsY())) {
        const MinMaxPyramid& pyr = terrain->pyramid;
        const int shift = pyr.tileLog2();
        const double highest = double(pyr.node(0, int(x) >> shift, int(start.y) >> shift).max);
        if (start.z > highest + 1e-6 * (1.0 + std::abs(highest))) return false;
    }
    const auto here = under(start);
    if (!here || !(start.z <= here->ground)) return false;
    const double length = schedule.depth(k) - schedule.depth(k - 1);
    const glm::dvec3 end = glm::dvec3(before.origin) + length * glm::dvec3(before.dir);
    const auto there = under(end);
    if (!there || !(end.z > there->ground)) return false;
    out.hit = {float(schedule.depth(k) * dirLength), here->i, here->j, here->triangle};
    GridRay at = seg;
    at.origin.x = float(here->x);
    out.on = {at, 0.0f, k};
    return true;
}

bool PathWalk::aboveFootprint(const GridRay& seg, float t0, float t1, double low,
                              double marginCells, double marginZ) const {
    const HeightField& hf = terrain->heights;
    const MinMaxPyramid& pyr = terrain->pyramid;
    const double ox = seg.origin.x, oy = seg.origin.y;
    const double xa = ox + double(t0) * double(seg.dir.x), xb = ox + double(t1) * double(seg.dir.x);
    const double ya = oy + double(t0) * double(seg.dir.y), yb = oy + double(t1) * double(seg.dir.y);
    // The cells the segment can touch, a cell of slack on each side.
    const double m = 1.0 + marginCells;
    const double iLo = std::floor(std::min(xa, xb) - m), iHi = std::floor(std::max(xa, xb) + m);
    const double jLo = std::floor(std::min(ya, yb) - m), jHi = std::floor(std::max(ya, yb) + m);
    if (!(iHi >= 0.0 && jHi >= 0.0 && iLo < double(hf.cellsX()) && jLo < double(hf.cellsY())))
        return true;  // off the grid: nothing to hit (NaN: never)
    const int i0 = int(std::max(iLo, 0.0)), i1 = int(std::min(iHi, double(hf.cellsX() - 1)));
    const int j0 = int(std::max(jLo, 0.0)), j1 = int(std::min(jHi, double(hf.cellsY() - 1)));
    // The level whose boxes are at least as wide as the footprint: it overlaps at
    // most 2 × 2 of them.
    const int span = std::max(i1 - i0, j1 - j0) + 1;
    const int level = std::clamp(int(std::bit_width(unsigned(span - 1))) - pyr.tileLog2(), 0, top);
    const int shift = pyr.layout().cellLog2(level);
    float highest = -std::numeric_limits<float>::infinity();
    for (int ny = j0 >> shift; ny <= (j1 >> shift); ++ny)
        for (int nx = i0 >> shift; nx <= (i1 >> shift); ++nx)
            highest = std::max(highest, pyr.node(level, nx, ny).max);
    return low - marginZ > double(highest) + 1e-3 + 1e-6 * std::abs(low);
}

PathHit castPath(const Terrain& terrain, const RaySegments& segments, const KnotSchedule& schedule,
                 double dirLength, double zStart, double zEnd, Traversal traversal,
                 TraversalStats& stats, int startLevel, int firstSegment, const GridRay* before) {
    PathHit hit;
    PathWalk::of(terrain).cast(segments, schedule, dirLength, zStart, zEnd, traversal, stats,
                               PathHitOut(hit), startLevel, firstSegment, before);
    return hit;
}

bool PathWalk::cast(const RaySegments& segments, const KnotSchedule& schedule, double dirLength,
                    double zStart, double zEnd, Traversal traversal, TraversalStats& stats,
                    PathHitOut out, int startLevel, int firstSegment, const GridRay* before,
                    bool openEnd) const {
    ++stats.rays;
    if (!(zStart <= zEnd) || !std::isfinite(zEnd)) return false;
    if (empty) return false;
    const int first = firstSegment >= 0 ? firstSegment : schedule.segmentOf(std::max(zStart, 0.0));
    int retry16 = 0, retry4 = 0;
    GridRay previous;  // the last segment walked, number `walked`, not above its footprint
    int walked = -1;
    if (before) previous = *before, walked = first - 1;
    for (int k = first;; ++k) {
        const double z0 = schedule.depth(k);
        if (!(z0 < zEnd) && !(k == first && z0 <= zEnd)) {
            // An open end reached: ask for the real one, once.
            if (!openEnd || !segments.extendEnd(zEnd) || !(z0 < zEnd)) break;
            openEnd = false;
        }
        // Past the first segment, runs of 16, then 4, segments far above the terrain
        // are passed over as one: the chord from the run's first knot to its last
        // lies within the curve's sag over the run plus the knots' errors of every
        // knot between (PathWalk::runMargin), so if it clears the terrain under its
        // footprint with that margin, so does every segment of the run.
        // A run that failed is not tried again until the walk has passed it.
        if (k > first && period <= 0.0) {
            bool skipped = false;
            for (int n = 16; n >= 4 && !skipped; n /= 4) {
                int& retry = n == 16 ? retry16 : retry4;
                if (k < retry || !(schedule.depth(k + n) <= zEnd)) continue;
                GridRay a, b;
                if (!segments.segment(k, a) || !segments.segment(k + n, b)) continue;
                const glm::vec3 d = b.origin - a.origin;
                const GridRay chord{a.origin, d};
                const double low = double(std::min(a.origin.z, b.origin.z));
                const double tFar = schedule.depth(k + n) * dirLength;
                const glm::dvec2 margin = runMargin(schedule, k, n, dirLength, tFar);
                if (aboveFootprint(chord, 0.0f, 1.0f, low, margin.x, margin.y)) {
                    stats.segments += std::uint64_t(n);
                    k += n - 1;
                    skipped = true;
                } else {
                    retry = k + n;
                }
            }
            if (skipped) continue;
        }
        GridRay seg;
        if (!segments.segment(k, seg)) continue;
        // The knot before it, from any walk that starts up to it (the segment before
        // walked; passed over in a run or above its footprint, it ends above the surface).
        if (k > 0 && zStart <= schedule.depth(k)) {
            const GridRay* last = walked == k - 1 ? &previous : nullptr;
            GridRay fetched;  // a walk that starts at knot k itself, without `before`
            if (!last && k == first && !before && segments.segment(k - 1, fetched)) last = &fetched;
            if (last && crossingAtKnot(*last, seg, k, schedule, dirLength, out)) return true;
        }
        bool leaving = false, above = false;
        if (segment(seg, k, schedule, dirLength, zStart, zEnd, traversal, stats,
                    k == first ? startLevel : -1, leaving, out, &above))
            return true;
        if (leaving) break;
        previous = seg;
        walked = above ? -1 : k;
    }
    return false;
}

Hit castBruteForce(const HeightField& hf, const GridRay& ray) {
    Hit best;
    for (int j = 0; j < hf.cellsY(); ++j)
        for (int i = 0; i < hf.cellsX(); ++i) {
            const Hit h = intersectCell(hf, ray, i, j);
            if (h.valid() && h.t < best.t) best = h;
        }
    return best;
}

glm::dvec3 hitPointGrid(const GridRay& ray, const Hit& hit) {
    return glm::dvec3(ray.origin) + double(hit.t) * glm::dvec3(ray.dir);
}

}  // namespace terracast
