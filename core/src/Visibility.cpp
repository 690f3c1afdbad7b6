// Sight lines (Visibility.h): over the exact surface, through the same walks as
// render's rays; viewsheds are in Viewshed.cpp.
#include <terracast/core/Visibility.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>

#include <tbb/parallel_for.h>

#include <terracast/core/Globe.h>
#include <terracast/core/PrimaryEarthRays.h>
#include <terracast/core/Wgs84.h>

#include "SightArc.h"

namespace terracast {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// Where a straight grid-space segment (t in [t0, t1]) crosses cell edges and
/// diagonals: the t of every crossing of an integer x, y or x − y, sorted (each
/// family of lines comes sorted, and is merged into those before).
void breakpoints(const GridRay& seg, double t0, double t1, std::vector<double>& out) {
    out.clear();
    out.push_back(t0);
    std::size_t sorted = out.size();
    detail::forEachCellCrossing(
        glm::dvec2(seg.origin), glm::dvec2(seg.dir), t0, t1, [&](double t) { out.push_back(t); },
        [&] {
            std::inplace_merge(out.begin(), out.begin() + std::ptrdiff_t(sorted), out.end());
            sorted = out.size();
        });
    out.push_back(t1);
    std::inplace_merge(out.begin(), out.begin() + std::ptrdiff_t(sorted), out.end());
}

}  // namespace

namespace detail {

// SightArc.h
CurvedRay sightArc(const SightOrigin& origin, glm::dvec3 to) {
    const glm::dvec3 chord = to - origin.point;
    const double length = glm::length(chord);
    CurvedRay c;
    c.origin = origin.point;
    c.dir = chord;
    c.dirLength = length;
    const double k = origin.refraction;
    if (!(length > 0.0) || k == 0.0) return c;
    const glm::dvec3 u = chord / length;
    const glm::dvec3 across = -(origin.up - glm::dot(origin.up, u) * u);
    const double cosE = glm::length(across);
    if (!(cosE > 1e-12)) return c;
    const glm::dvec3 down = across / cosE;
    const double kappa = k * cosE / wgs84::kMeanRadiusMeters;
    const double half = std::asin(std::clamp(0.5 * kappa * length, -1.0, 1.0));
    const double arc = 2.0 * half / kappa;
    const glm::dvec3 tangent = std::cos(half) * u - std::sin(half) * down;
    c.down = std::cos(half) * down + std::sin(half) * u;
    c.curvature = kappa;
    c.dirLength = arc;
    c.dir = tangent * arc;
    return c;
}

double ownTriangleCells(glm::dvec2 gridB) {
    // The distance from v to the nearest integer that v is not on, in units of the
    // family's spacing.
    auto away = [](double v) {
        const double f = v - std::floor(v), d = std::min(f, 1.0 - f);
        return d < 1e-7 ? 1.0 : d;
    };
    return 0.5 * std::min({away(gridB.x), away(gridB.y), away(gridB.x - gridB.y) / std::sqrt(2.0)});
}

double endFractionOf(double lengthMeters, double cells, double ownCells) {
    return 1.0 - std::max({1e-6, 0.01 / std::max(lengthMeters, 1e-9),
                           ownCells / std::max(cells, 1e-300)});
}
}  // namespace detail

HoleTiles::HoleTiles(const HeightField& hf)
    : HoleTiles(hf, 0, 0, hf.width() - 1, hf.height() - 1) {}

HoleTiles::HoleTiles(const HeightField& hf, int i0, int j0, int i1, int j1) {
    const int cellsX = std::max(hf.width() - 1, 1), cellsY = std::max(hf.height() - 1, 1);
    i0 = std::clamp(i0, 0, hf.width() - 1), i1 = std::clamp(i1, i0, hf.width() - 1);
    j0 = std::clamp(j0, 0, hf.height() - 1), j1 = std::clamp(j1, j0, hf.height() - 1);
    _tilesX = ((cellsX - 1) >> kTileLog2) + 1;
    _tilesY = ((cellsY - 1) >> kTileLog2) + 1;
    std::vector<std::uint8_t> tile(std::size_t(_tilesX) * std::size_t(_tilesY), 0);
    auto mark = [&](int ci, int cj) {  // from any thread (a byte set, never cleared)
        std::atomic_ref<std::uint8_t>(
            tile[std::size_t(cj >> kTileLog2) * std::size_t(_tilesX) + std::size_t(ci >> kTileLog2)])
            .store(1, std::memory_order_relaxed);
    };
    // A sample in a hole makes the (up to four) cells around it holes. The height
    // field's storage tiles (kTileSize² samples, contiguous) in parallel: one pass
    // over its memory finds most without a NaN; the others are read sample by sample.
    constexpr int kStore = HeightField::kTileSize;
    const int storeX = HeightField::tilesAcross(hf.width());
    std::atomic<std::uint64_t> samples{0};
    tbb::parallel_for(j0 / kStore, j1 / kStore + 1, [&](int ty) {
        std::uint64_t found = 0;
        const int sj0 = std::max(ty * kStore, j0), sj1 = std::min(ty * kStore + kStore - 1, j1);
        for (int tx = i0 / kStore; tx <= i1 / kStore && tx < storeX; ++tx) {
            const float* stored = hf.data() + hf.columnOffset(tx * kStore) + hf.rowOffset(ty * kStore);
            bool any = false;
            for (int k = 0; k < kStore * kStore; ++k) any |= std::isnan(stored[k]);
            if (!any) continue;
            const int si0 = std::max(tx * kStore, i0), si1 = std::min(tx * kStore + kStore - 1, i1);
            for (int j = sj0; j <= sj1; ++j)
                for (int i = si0; i <= si1; ++i) {
                    if (!std::isnan(hf.at(i, j))) continue;
                    ++found;
                    for (int cj = std::max(j - 1, 0); cj <= std::min(j, cellsY - 1); ++cj)
                        for (int ci = std::max(i - 1, 0); ci <= std::min(i, cellsX - 1); ++ci)
                            mark(ci, cj);
                }
        }
        samples += found;
    });
    _samples = samples;
    _count = _samples;
    // The cells beyond the box: every tile holding one.
    const bool whole = i0 == 0 && j0 == 0 && i1 == hf.width() - 1 && j1 == hf.height() - 1;
    if (!whole) {
        ++_count;
        for (int ty = 0; ty < _tilesY; ++ty)
            for (int tx = 0; tx < _tilesX; ++tx) {
                const int ci0 = tx << kTileLog2, cj0 = ty << kTileLog2;
                const int ci1 = std::min(ci0 + (1 << kTileLog2), cellsX) - 1,
                          cj1 = std::min(cj0 + (1 << kTileLog2), cellsY) - 1;
                if (ci0 < i0 || cj0 < j0 || ci1 >= i1 || cj1 >= j1) mark(ci0, cj0);
            }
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

bool HoleTiles::nearSegment(glm::dvec2 a, glm::dvec2 b, double margin) const {
    if (!near(a, b, margin)) return false;  // none in the whole box
    const glm::dvec2 d = b - a;
    const int n = std::clamp(int((std::abs(d.x) + std::abs(d.y)) / 16.0) + 1, 1, 1 << 20);
    for (int k = 0; k < n; ++k)
        if (near(a + (double(k) / n) * d, a + (double(k + 1) / n) * d, margin)) return true;
    return false;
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
                     const SightOrigin& origin, glm::dvec3 to, std::optional<glm::dvec2> toGrid)
    : _terrain(terrain), _holes(holes) {
    _lengthMeters = glm::length(to - origin.point);
    _gridA = origin.grid;
    if (terrain.round()) {
        _gridB = toGrid ? *toGrid : glm::dvec2(world.gridFromWorld(to));
        _curve = detail::sightArc(origin, to);
        _lengthMeters = _curve.dirLength;
        _schedule = KnotSchedule::make(*terrain.globe, std::max(1.0, _curve.dirLength),
                                       KnotSchedule::Use::Sight);
        _nearI = origin.nearI;
    } else {
        const glm::dvec3 a = world.gridFromWorld(origin.point), b = world.gridFromWorld(to);
        _flat = {glm::vec3(a), glm::vec3(b - a)};
        _gridB = toGrid ? *toGrid : glm::dvec2(b);
    }
    _endFraction = detail::endFractionOf(_lengthMeters, glm::length(_gridB - _gridA),
                                         detail::ownTriangleCells(_gridB));
}

bool SightLine::nearHoles(double f0, double f1) const {
    if (_holes.empty()) return false;
    if (!_terrain.round()) {
        const glm::dvec2 a(glm::dvec3(_flat.origin)), d(glm::dvec3(_flat.dir));
        return _holes.nearSegment(a + f0 * d, a + f1 * d, 1.0);
    }
    // On the round Earth the line's trace over the grid bends away from the straight
    // segment between its ends by at most about L² (1 + tan φ) / 8R (the projection's
    // curvature, φ the grid's highest latitude): widen the boxes by twice that.
    const glm::dvec2 d = _gridB - _gridA;
    const double cells = std::abs(d.x) + std::abs(d.y);
    const double phi = glm::radians(std::min(_terrain.globe->maxAbsLatDeg(), 89.0));
    const double bendCells = cells * _lengthMeters * (1.0 + std::tan(phi)) /
                             (8.0 * wgs84::kMeanRadiusMeters);
    const glm::dvec2 a(double(float(_gridA.x)), double(float(_gridA.y)));
    const glm::dvec2 da(double(float(d.x)), double(float(d.y)));
    return _holes.nearSegment(a, a + da, 1.0 + 2.0 * bendCells);
}

SightHorizon::Span SightLine::knownClear(const SightHorizon* horizon, TraversalStats& stats) const {
    if (!horizon || _terrain.round()) return {};
    const double length = flatCells();
    if (!(length > 4.0 * SightHorizon::kNear)) return {};
    const auto span = horizon->clearSpan(glm::dvec2(glm::dvec3(_flat.dir)),
                                         double(_flat.dir.z) / length, _endFraction * length);
    if (!(span.to > span.from)) return {};
    ++stats.horizonSpans;
    return span;
}

std::optional<SightObstruction> SightLine::obstruction(TraversalStats& stats,
                                                       const SightHorizon* horizon) const {
    const SightHorizon::Span known = knownClear(horizon, stats);
    auto found = crossing(stats, known);
    if (found) return found;
    // Clear of the triangles, but near a hole: below the surface anywhere? (Not
    // where the horizon has the line above the surface: a line that comes out of a
    // hole below the surface is under the edge of a cell with a surface there.)
    auto belowIn = [&](double f0, double f1) -> std::optional<SightObstruction> {
        if (!(f1 > f0) || !nearHoles(f0, f1)) return std::nullopt;
        for (const SightProfilePoint& p : profile(f0, f1)) {
            if (p.fraction >= _endFraction) break;
            if (std::isnan(p.terrainHeight) || !(p.lineHeight < p.terrainHeight)) continue;
            SightObstruction o;
            o.fraction = p.fraction;
            o.distanceMeters = p.distanceMeters;
            o.grid = glm::dvec3(p.grid, p.terrainHeight);
            return o;
        }
        return std::nullopt;
    };
    if (!(known.to > known.from)) return belowIn(0.0, 1.0);
    if (auto o = belowIn(0.0, known.from / flatCells())) return o;
    return belowIn(known.to / flatCells(), 1.0);
}

std::optional<SightObstruction> SightLine::crossing(TraversalStats& stats,
                                                    SightHorizon::Span known) const {
    if (!(_endFraction > 0.0)) return std::nullopt;  // A and B within a centimetre
    if (_terrain.round()) {
        const ExactEarthSegments segments(_terrain, _curve, _schedule, _nearI);
        const PathHit hit = castPath(_terrain, segments, _schedule, _curve.dirLength, 0.0,
                                     _endFraction, Traversal::Pyramid, stats);
        if (!hit.hit.valid()) return std::nullopt;
        SightObstruction o;
        o.distanceMeters = double(hit.hit.t);
        o.fraction = o.distanceMeters / _curve.dirLength;
        o.grid = hit.on.gridPoint();
        return o;
    }
    // Over the span the horizon has clear the line is above the surface by a
    // millimetre (more than its float rounding): only the rest is walked, in order.
    auto walk = [&](double t0, double t1, int level) {
        return castRay(_terrain, _flat, Traversal::Pyramid, float(t0), stats, level, float(t1));
    };
    const Hit hit = known.to > known.from
                        ? SightHorizon::walkOutside(known, flatCells(), _endFraction, walk)
                        : walk(0.0, _endFraction, -1);
    if (!hit.valid()) return std::nullopt;
    SightObstruction o;
    o.fraction = double(hit.t);
    o.distanceMeters = o.fraction * _lengthMeters;
    o.grid = hitPointGrid(_flat, hit);
    return o;
}

std::vector<SightProfilePoint> SightLine::profile(double f0, double f1) const {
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
        breakpoints(_flat, f0, f1, ts);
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

SightClearance sightClearance(const std::vector<SightProfilePoint>& profile,
                              double lengthMeters, double wavelengthMeters) {
    SightClearance c;
    c.meters = c.fresnelFraction = std::numeric_limits<double>::infinity();
    for (const SightProfilePoint& p : profile) {
        if (!(p.fraction > 0.0 && p.fraction < 1.0) || std::isnan(p.terrainHeight)) continue;
        const double above = p.lineHeight - p.terrainHeight;
        if (above < c.meters) c.meters = above, c.atMeters = p.distanceMeters;
        if (wavelengthMeters > 0.0) {
            const double d1 = p.distanceMeters, d2 = lengthMeters - p.distanceMeters;
            const double r1 = std::sqrt(wavelengthMeters * d1 * d2 / lengthMeters);
            if (r1 > 0.0 && above / r1 < c.fresnelFraction)
                c.fresnelFraction = above / r1, c.fresnelAtMeters = p.distanceMeters;
        }
    }
    return c;
}

std::optional<glm::dvec3> pointAboveGround(const Terrain& terrain, const World& world,
                                           glm::dvec2 grid, double heightAboveGround) {
    const auto ground = surfaceHeight(terrain.heights, grid.x, grid.y);
    if (!ground) return std::nullopt;
    return world.worldFromGrid(glm::dvec3(grid, *ground + heightAboveGround));
}

}  // namespace terracast
