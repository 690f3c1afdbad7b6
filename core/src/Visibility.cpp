#include <terracast/core/Visibility.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <mutex>

#include <tbb/parallel_for.h>

#include <terracast/core/Check.h>
#include <terracast/core/Globe.h>
#include <terracast/core/PrimaryEarthRays.h>
#include <terracast/core/Wgs84.h>

namespace terracast {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// Where a straight grid-space segment (t in [t0, t1]) crosses cell edges and
/// diagonals: the t of every crossing of an integer x, y or x − y, sorted.
void breakpoints(const GridRay& seg, double t0, double t1, std::vector<double>& out) {
    out.clear();
    out.push_back(t0);
    const double ox = seg.origin.x, oy = seg.origin.y, dx = seg.dir.x, dy = seg.dir.y;
    auto crossings = [&](double o, double d) {
        if (d == 0.0) return;
        const double a = o + t0 * d, b = o + t1 * d;
        const double lo = std::min(a, b), hi = std::max(a, b);
        // At most a million crossings: a segment longer than that is no sight line.
        if (!(hi - lo < 1e6)) return;
        for (double line = std::floor(lo) + 1.0; line < hi; line += 1.0)
            out.push_back((line - o) / d);
    };
    crossings(ox, dx);
    crossings(oy, dy);
    crossings(ox - oy, dx - dy);
    out.push_back(t1);
    std::sort(out.begin(), out.end());
}
}  // namespace

HoleTiles::HoleTiles(const HeightField& hf) {
    const int cellsX = std::max(hf.width() - 1, 1), cellsY = std::max(hf.height() - 1, 1);
    _tilesX = ((cellsX - 1) >> kTileLog2) + 1;
    _tilesY = ((cellsY - 1) >> kTileLog2) + 1;
    std::vector<std::uint8_t> tile(std::size_t(_tilesX) * std::size_t(_tilesY), 0);
    // A sample in a hole makes the (up to four) cells around it holes.
    for (int j = 0; j < hf.height(); ++j)
        for (int i = 0; i < hf.width(); ++i) {
            if (!std::isnan(hf.at(i, j))) continue;
            ++_count;
            for (int cj = std::max(j - 1, 0); cj <= std::min(j, cellsY - 1); ++cj)
                for (int ci = std::max(i - 1, 0); ci <= std::min(i, cellsX - 1); ++ci)
                    tile[std::size_t(cj >> kTileLog2) * std::size_t(_tilesX) +
                         std::size_t(ci >> kTileLog2)] = 1;
        }
    _sums.assign(std::size_t(_tilesX + 1) * std::size_t(_tilesY + 1), 0);
    const std::size_t stride = std::size_t(_tilesX) + 1;
    for (int y = 0; y < _tilesY; ++y)
        for (int x = 0; x < _tilesX; ++x)
            _sums[std::size_t(y + 1) * stride + std::size_t(x + 1)] =
                tile[std::size_t(y) * std::size_t(_tilesX) + std::size_t(x)] +
                _sums[std::size_t(y) * stride + std::size_t(x + 1)] +
                _sums[std::size_t(y + 1) * stride + std::size_t(x)] -
                _sums[std::size_t(y) * stride + std::size_t(x)];
}

bool HoleTiles::near(glm::dvec2 a, glm::dvec2 b, double margin) const {
    if (_count == 0) return false;
    auto tileOf = [](double v, int tiles) {
        if (!(v > 0.0)) return 0;
        return std::min(int(std::min(v, 1e9)) >> kTileLog2, tiles - 1);
    };
    const int x0 = tileOf(std::min(a.x, b.x) - margin, _tilesX),
              x1 = tileOf(std::max(a.x, b.x) + margin, _tilesX);
    const int y0 = tileOf(std::min(a.y, b.y) - margin, _tilesY),
              y1 = tileOf(std::max(a.y, b.y) + margin, _tilesY);
    const std::size_t stride = std::size_t(_tilesX) + 1;
    auto at = [&](int x, int y) { return _sums[std::size_t(y) * stride + std::size_t(x)]; };
    return at(x1 + 1, y1 + 1) - at(x0, y1 + 1) - at(x1 + 1, y0) + at(x0, y0) > 0;
}

SightOrigin SightOrigin::at(const Terrain& terrain, const World& world, glm::dvec3 point) {
    SightOrigin o;
    o.point = point;
    o.grid = glm::dvec2(world.gridFromWorld(point));
    if (!terrain.round()) return o;
    o.up = world.upAt(point);
    o.refraction = effectiveRefraction(terrain.refraction, world.heightOf(point));
    const double nearI = terrain.globe->gridFromEcef(point).x;
    o.nearI = std::isfinite(nearI) ? nearI : 0.0;
    return o;
}

SightLine::SightLine(const Terrain& terrain, const HoleTiles& holes, const World& world,
                     const SightOrigin& origin, glm::dvec3 to)
    : _terrain(terrain), _holes(holes) {
    const glm::dvec3 from = origin.point;
    const glm::dvec3 chord = to - from;
    const double length = glm::length(chord);
    _lengthMeters = length;
    _gridA = origin.grid;
    if (!holes.empty()) _gridB = glm::dvec2(world.gridFromWorld(to));
    if (terrain.round()) {
        const Globe& globe = *terrain.globe;
        const glm::dvec3 up = origin.up;
        const double k = origin.refraction;
        CurvedRay c;
        c.origin = from;
        c.dir = chord;
        c.dirLength = length;
        if (length > 0.0 && k != 0.0) {
            const glm::dvec3 u = chord / length;
            const glm::dvec3 across = -(up - glm::dot(up, u) * u);
            const double cosE = glm::length(across);
            if (cosE > 1e-12) {
                // The arc through A and B of curvature κ = k cos(e) / R: it leaves A
                // tilted up from the chord by half the angle it turns through, and
                // its "down" turns with it (CurvedRay needs it across the tangent).
                const glm::dvec3 down = across / cosE;
                const double kappa = k * cosE / wgs84::kMeanRadiusMeters;
                const double half = std::asin(std::clamp(0.5 * kappa * length, -1.0, 1.0));
                const double arc = 2.0 * half / kappa;
                const glm::dvec3 tangent = std::cos(half) * u - std::sin(half) * down;
                c.down = std::cos(half) * down + std::sin(half) * u;
                c.curvature = kappa;
                c.dirLength = arc;
                c.dir = tangent * arc;
                _lengthMeters = arc;
            }
        }
        _curve = c;
        _schedule = KnotSchedule::make(globe, std::max(1.0, c.dirLength));
        _nearI = origin.nearI;
    } else {
        const glm::dvec3 a = world.gridFromWorld(from), b = world.gridFromWorld(to);
        _flat = {glm::vec3(a), glm::vec3(b - a)};
    }
    _endFraction = 1.0 - std::max(1e-6, 0.01 / std::max(_lengthMeters, 1e-9));
}

bool SightLine::nearHoles() const {
    if (_holes.empty()) return false;
    // The line in pieces of about a tile, each tested by its box.
    auto pieces = [&](const GridRay& seg, double t1, double margin) {
        const glm::dvec3 o(seg.origin), d(seg.dir);
        const double cells = std::abs(d.x * t1) + std::abs(d.y * t1);
        const int n = std::clamp(int(cells / 16.0) + 1, 1, 1 << 20);
        for (int k = 0; k < n; ++k) {
            const glm::dvec3 a = o + (t1 * k / n) * d, b = o + (t1 * (k + 1) / n) * d;
            if (_holes.near(glm::dvec2(a), glm::dvec2(b), margin)) return true;
        }
        return false;
    };
    if (!_terrain.round()) return pieces(_flat, 1.0, 1.0);
    // On the round Earth the line's trace over the grid bends away from the straight
    // segment between its ends by at most about L² (1 + tan φ) / 8R (the projection's
    // curvature, φ the grid's highest latitude): widen the boxes by twice that.
    const glm::dvec2 d = _gridB - _gridA;
    const double cells = std::abs(d.x) + std::abs(d.y);
    const double phi = glm::radians(std::min(_terrain.globe->maxAbsLatDeg(), 89.0));
    const double bendCells = cells * _lengthMeters * (1.0 + std::tan(phi)) /
                             (8.0 * wgs84::kMeanRadiusMeters);
    GridRay straight{glm::vec3(float(_gridA.x), float(_gridA.y), 0.0f),
                     glm::vec3(float(d.x), float(d.y), 0.0f)};
    return pieces(straight, 1.0, 1.0 + 2.0 * bendCells);
}

std::optional<SightObstruction> SightLine::obstruction(TraversalStats& stats) const {
    auto found = crossing(stats);
    if (found || !nearHoles()) return found;
    // Clear of the triangles, but near a hole: below the surface anywhere?
    for (const SightProfilePoint& p : profile()) {
        if (p.fraction >= _endFraction) break;
        if (std::isnan(p.terrainHeight) || !(p.lineHeight < p.terrainHeight)) continue;
        SightObstruction o;
        o.fraction = p.fraction;
        o.distanceMeters = p.distanceMeters;
        o.grid = glm::dvec3(p.grid, p.terrainHeight);
        return o;
    }
    return std::nullopt;
}

std::optional<SightObstruction> SightLine::crossing(TraversalStats& stats) const {
    if (!(_endFraction > 0.0)) return std::nullopt;  // A and B within a centimetre
    if (_terrain.round()) {
        const ExactEarthSegments segments(_terrain, _curve, _schedule, _nearI);
        const PathHit hit = castPath(_terrain, segments, _schedule, _curve.dirLength, 0.0,
                                     _endFraction, Traversal::Pyramid, stats);
        if (!hit.hit.valid()) return std::nullopt;
        SightObstruction o;
        o.distanceMeters = double(hit.hit.t);
        o.fraction = o.distanceMeters / _curve.dirLength;
        o.grid = glm::dvec3(hit.ray.origin) + double(hit.rayT) * glm::dvec3(hit.ray.dir);
        return o;
    }
    const Hit hit =
        castRay(_terrain, _flat, Traversal::Pyramid, 0.0f, stats, -1, float(_endFraction));
    if (!hit.valid()) return std::nullopt;
    SightObstruction o;
    o.fraction = double(hit.t);
    o.distanceMeters = o.fraction * _lengthMeters;
    o.grid = hitPointGrid(_flat, hit);
    return o;
}

std::vector<SightProfilePoint> SightLine::profile() const {
    std::vector<SightProfilePoint> out;
    std::vector<double> ts;
    auto emit = [&](const GridRay& seg, double fraction0, double fractionPerT, double t) {
        const glm::dvec3 p = glm::dvec3(seg.origin) + t * glm::dvec3(seg.dir);
        SightProfilePoint q;
        q.fraction = fraction0 + t * fractionPerT;
        q.distanceMeters = q.fraction * _lengthMeters;
        q.grid = glm::dvec2(p);
        q.lineHeight = p.z;
        q.terrainHeight = surfaceHeight(_terrain.heights, p.x, p.y).value_or(kNaN);
        if (!out.empty() && q.fraction <= out.back().fraction) return;  // a shared knot
        out.push_back(q);
    };
    if (!_terrain.round()) {
        breakpoints(_flat, 0.0, 1.0, ts);
        for (const double t : ts) emit(_flat, 0.0, 1.0, t);
        return out;
    }
    const ExactEarthSegments segments(_terrain, _curve, _schedule, _nearI);
    for (int k = 0; _schedule.depth(k) < 1.0; ++k) {
        GridRay seg;
        if (!segments.segment(k, seg)) continue;
        const double z0 = _schedule.depth(k), z1 = std::min(_schedule.depth(k + 1), 1.0);
        breakpoints(seg, 0.0, z1 - z0, ts);
        for (const double t : ts) emit(seg, z0, 1.0, t);
    }
    return out;
}

std::optional<glm::dvec3> pointAboveGround(const Terrain& terrain, const World& world,
                                           glm::dvec2 grid, double heightAboveGround) {
    const auto ground = surfaceHeight(terrain.heights, grid.x, grid.y);
    if (!ground) return std::nullopt;
    return world.worldFromGrid(glm::dvec3(grid, *ground + heightAboveGround));
}

namespace {

/// The least height above the ground at which a target over sample (i, j) is seen
/// from `observer`: 0 when it is visible there; else found from the line's profile
/// (the height that clears its worst point, a straight line's raise being
/// proportional to the fraction along it), then made exact to 5 mm by bisection
/// on the sight lines themselves.
double minimumTargetHeight(const Terrain& terrain, const HoleTiles& holes, const World& world,
                           const SightOrigin& observer,
                           glm::dvec2 grid, double ground, TraversalStats& stats) {
    auto seen = [&](double h) {
        return SightLine(terrain, holes, world, observer,
                         world.worldFromGrid(glm::dvec3(grid, ground + h)))
            .clear(stats);
    };
    if (seen(0.0)) return 0.0;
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
    std::vector<float> out(std::size_t(w) * std::size_t(h), std::numeric_limits<float>::quiet_NaN());
    const auto observer =
        pointAboveGround(terrain, world, request.observerGrid, request.observerHeightMeters);
    TERRACAST_CHECK(observer.has_value());
    // Distances are horizontal: between the points on the height reference.
    const glm::dvec3 observerBase = world.worldFromGrid(glm::dvec3(request.observerGrid, 0.0));
    const double maxDistance = request.maxDistanceMeters;
    const HoleTiles holes(hf);
    const SightOrigin origin = SightOrigin::at(terrain, world, *observer);
    std::atomic<std::uint64_t> targets{0}, visible{0};
    std::atomic<int> rowsDone{0};
    std::mutex statsMutex, progressMutex;
    TraversalStats total;
    tbb::parallel_for(0, h, [&](int j) {
        TraversalStats s;
        std::uint64_t tested = 0, seen = 0;
        for (int i = 0; i < w; ++i) {
            const float ground = hf.at(i, j);
            if (std::isnan(ground)) continue;
            const glm::dvec2 grid(i, j);
            if (maxDistance > 0.0 &&
                glm::length(world.worldFromGrid(glm::dvec3(grid, 0.0)) - observerBase) > maxDistance)
                continue;
            ++tested;
            const std::size_t p = std::size_t(j) * std::size_t(w) + std::size_t(i);
            if (request.mode == ViewshedMode::MinHeight) {
                const double need = minimumTargetHeight(
                    terrain, holes, world, origin, grid, double(ground) + request.targetHeightMeters, s);
                out[p] = float(need);
                seen += need == 0.0;
                continue;
            }
            const glm::dvec3 target =
                world.worldFromGrid(glm::dvec3(grid, double(ground) + request.targetHeightMeters));
            const bool clear = SightLine(terrain, holes, world, origin, target).clear(s);
            out[p] = clear ? 1.0f : 0.0f;
            seen += clear;
        }
        targets += tested;
        visible += seen;
        {
            std::lock_guard lock(statsMutex);
            total += s;
        }
        const int done = ++rowsDone;
        if (progress && (done % 16 == 0 || done == h)) {
            std::lock_guard lock(progressMutex);
            progress(double(done) / double(h));
        }
    });
    if (stats) {
        stats->targets = targets;
        stats->visible = visible;
        stats->traversal = total;
        stats->seconds =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    }
    return out;
}

}  // namespace terracast
