#include <terracast/core/PrimaryEarthRays.h>

#include <algorithm>
#include <cmath>

#include <terracast/core/Check.h>
#include <terracast/core/Globe.h>
#include <terracast/core/Wgs84.h>

namespace terracast {

namespace {
bool finite(glm::dvec3 v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

GridRay segmentRay(glm::dvec3 a, glm::dvec3 b, double length) {
    return {glm::vec3(a), glm::vec3((b - a) / length)};
}
}  // namespace

PrimaryEarthRays::PrimaryEarthRays(const Terrain& terrain, const Camera& camera)
    : _terrain(terrain), _camera(camera) {
    TERRACAST_CHECK(terrain.globe != nullptr);
    _tanY = camera.tanHalfFovY();
    _tanX = _tanY * camera.aspect();
    _maxDirLength = std::sqrt(1.0 + _tanX * _tanX + _tanY * _tanY);
    _dirPerX = camera.right * (2.0 * _tanX / double(camera.width));
    _dirPerY = camera.up * (-2.0 * _tanY / double(camera.height));
    _dirBase = camera.forward - _tanX * camera.right + _tanY * camera.up;
    _bounds = terrainBounds(terrain);
    const glm::dvec3 llh = wgs84::lonLatHeightFromEcef(camera.position);
    _up = wgs84::normalAt(llh.x, llh.y);
    _refraction = effectiveRefraction(terrain.refraction, llh.z);
    _nearI = terrain.globe->gridFromEcef(camera.position).x;
    _path = PathWalk::of(terrain);
    if (!std::isfinite(_nearI)) _nearI = 0.0;
}

CurvedRay PrimaryEarthRays::ray(double px, double py) const {
    return CurvedRay::make(_camera.position, dirThrough(px, py), _up, _refraction);
}

PrimaryEarthRays::Cell::Cell(const PrimaryEarthRays& rays, int cellX, int cellY)
    : _rays(rays), _cx(cellX), _cy(cellY) {
    const double s = kStep;
    double longest = 1.0;
    for (int c = 0; c < 4; ++c) {
        _corners[c] = rays.ray(s * double(cellX + (c & 1)), s * double(cellY + (c >> 1)));
        longest = std::max(longest, _corners[c].dirLength);
    }
    _centre = rays.ray(s * (double(cellX) + 0.5), s * (double(cellY) + 0.5));
    _edges[0] = rays.ray(s * (double(cellX) + 0.5), s * double(cellY));
    _edges[1] = rays.ray(s * (double(cellX) + 0.5), s * double(cellY + 1));
    _edges[2] = rays.ray(s * double(cellX), s * (double(cellY) + 0.5));
    _edges[3] = rays.ray(s * double(cellX + 1), s * (double(cellY) + 0.5));
    _schedule = KnotSchedule::make(*rays._terrain.globe, longest);
}

PrimaryEarthRays::Cell::Knot PrimaryEarthRays::Cell::compute(int k) const {
    const Terrain& terrain = _rays._terrain;
    const double z = _schedule.depth(k);
    Knot knot;
    knot.computed = true;
    for (int c = 0; c < 4; ++c) knot.corner[c] = gridPointOf(terrain, _corners[c], z, _rays._nearI);
    const glm::dvec3 exact = gridPointOf(terrain, _centre, z, _rays._nearI);
    const Globe& globe = *terrain.globe;
    const double zx = terrain.frame.exaggeration;
    const double tolerance = 0.02 + 4e-6 * z * _centre.dirLength;
    // The blend's error at the centre, in world metres.
    auto fits = [&](const Knot& candidate) {
        const glm::dvec3 blend = candidate.at(0.5, 0.5, 1.0, 1.0);
        if (!finite(blend) || !finite(exact)) return false;
        const double err = glm::length(globe.ecefAt(glm::dvec2(blend), blend.z * zx) -
                                       globe.ecefAt(glm::dvec2(exact), exact.z * zx));
        return err <= tolerance;
    };
    if (fits(knot)) return knot;
    // Far away the map's curvature across the cell (the Earth's drop, the meridians'
    // convergence) outgrows the tolerance: add the quadratic terms, measured at the
    // edge midpoints, and check again.
    glm::dvec3 edge[4];
    for (int e = 0; e < 4; ++e) edge[e] = gridPointOf(terrain, _edges[e], z, _rays._nearI);
    const glm::dvec3* c = knot.corner;
    knot.bulgeU = 0.5 * ((edge[0] - 0.5 * (c[0] + c[1])) + (edge[1] - 0.5 * (c[2] + c[3])));
    knot.bulgeV = 0.5 * ((edge[2] - 0.5 * (c[0] + c[2])) + (edge[3] - 0.5 * (c[1] + c[3])));
    knot.exact = !(finite(knot.bulgeU) && finite(knot.bulgeV) && fits(knot));
    return knot;
}

const PrimaryEarthRays::Cell::Knot& PrimaryEarthRays::Cell::knotSlow(int k) {
    // Only the knots rays ask for: a tile's rays start at depths far apart (a near
    // slope and the far horizon), and the knots between them are never needed.
    if (_knots.empty()) {
        _kBase = k;
        _knots.resize(1);
    } else if (k < _kBase) {
        _knots.insert(_knots.begin(), std::size_t(_kBase - k), Knot{});
        _kBase = k;
    } else if (k - _kBase >= int(_knots.size())) {
        _knots.resize(std::size_t(k - _kBase + 1));
    }
    Knot& knot = _knots[std::size_t(k - _kBase)];
    if (!knot.computed) knot = compute(k);
    return knot;
}

const PrimaryEarthRays::Cell::Segment& PrimaryEarthRays::Cell::segmentSlow(int k) {
    if (_segments.empty()) {
        _sBase = k;
        _segments.resize(1);
    } else if (k < _sBase) {
        _segments.insert(_segments.begin(), std::size_t(_sBase - k), Segment{});
        _sBase = k;
    } else if (k - _sBase >= int(_segments.size())) {
        _segments.resize(std::size_t(k - _sBase + 1));
    }
    Segment& sg = _segments[std::size_t(k - _sBase)];
    const Knot a = knot(k);  // copies: knot() may grow the vector it returns from
    const Knot& b = knot(k + 1);
    sg.computed = true;
    sg.exact = a.exact || b.exact;
    const double inv = 1.0 / (_schedule.depth(k + 1) - _schedule.depth(k));
    for (int c = 0; c < 4; ++c) {
        sg.origin[c] = a.corner[c];
        sg.dir[c] = (b.corner[c] - a.corner[c]) * inv;
    }
    sg.originU = a.bulgeU;
    sg.originV = a.bulgeV;
    sg.dirU = (b.bulgeU - a.bulgeU) * inv;
    sg.dirV = (b.bulgeV - a.bulgeV) * inv;
    return sg;
}

PrimaryEarthRays::Segments::Segments(const PrimaryEarthRays& rays, Cell& cell, double px, double py)
    : _rays(rays),
      _cell(cell),
      _wx(px * (1.0 / kStep) - double(cell.cellX())),
      _wy(py * (1.0 / kStep) - double(cell.cellY())),
      _qx(4.0 * _wx * (1.0 - _wx)),
      _qy(4.0 * _wy * (1.0 - _wy)),
      _dir(rays.dirThrough(px, py)),
      _dirLength(glm::length(_dir)) {}

const CurvedRay& PrimaryEarthRays::Segments::ray() const {
    if (!_ray) _ray = CurvedRay::make(_rays._camera.position, _dir, _rays._up, _rays._refraction);
    return *_ray;
}

glm::dvec3 PrimaryEarthRays::Segments::knotAt(int k) const {
    const Cell::Knot& knot = _cell.knot(k);
    if (knot.exact)
        return gridPointOf(_rays._terrain, ray(), _cell.schedule().depth(k), _rays._nearI);
    return knot.at(_wx, _wy, _qx, _qy);
}

bool PrimaryEarthRays::Segments::segment(int k, GridRay& out) const {
    const Cell::Segment& sg = _cell.segment(k);
    if (!sg.exact) {
        out = sg.at(_wx, _wy, _qx, _qy);
        return true;
    }
    const glm::dvec3 a = knotAt(k), b = knotAt(k + 1);
    if (!finite(a) || !finite(b)) return false;
    const KnotSchedule& schedule = _cell.schedule();
    out = segmentRay(a, b, schedule.depth(k + 1) - schedule.depth(k));
    return true;
}

bool PrimaryEarthRays::cast(Cell& cell, double px, double py, double tStart, Traversal traversal,
                            TraversalStats& stats, PathHitOut out, int startLevel) const {
    const Segments segments(*this, cell, px, py);
    const KnotSchedule& schedule = cell.schedule();
    const double dirLength = segments.dirLength();
    const double zStart = tStart / dirLength;
    if (tStart > 0.0) {
        // A start on a GPU box is close to the terrain: most rays hit in the segment
        // they start in or the next, and need the terrain's bounds only when they do
        // not. (A hit lies inside the bounds, so walking a segment past them finds
        // nothing more.)
        const int first = schedule.segmentNear(zStart, cell.lastSegment);
        cell.lastSegment = first;
        const double zFirst = schedule.depth(first + 1);
        ++stats.rays;
        if (_path.empty) return false;
        GridRay seg;
        bool walked = false;
        if (segments.segment(first, seg)) {
            bool leaving = false, above = false;
            if (_path.segment(seg, first, schedule, dirLength, zStart, zFirst, traversal, stats,
                              startLevel, leaving, out, &above))
                return true;
            if (leaving) return false;
            walked = !above;
        }
        --stats.rays;  // the same ray, continued
        // Most rays that pass over the terrain of the segment they start in hit in
        // the next: it is walked before the terrain's bounds are clipped
        // (Segments::extendEnd), from the start's pyramid level (the ray is still close
        // to the terrain). The knot after the segment walked is checked with it
        // (castPath's `before`).
        return _path.cast(segments, schedule, dirLength, zFirst, schedule.depth(first + 2),
                          traversal, stats, out, startLevel, first + 1, walked ? &seg : nullptr,
                          true);
    }
    double zIn = 0, zOut = 0;
    if (!_bounds.clip(segments.ray(), schedule, zIn, zOut)) {
        ++stats.rays;
        return false;
    }
    return _path.cast(segments, schedule, dirLength, std::max(zStart, zIn), zOut, traversal, stats,
                      out, startLevel);
}

bool PrimaryEarthRays::Segments::extendEnd(double& zEnd) const {
    double zIn = 0, zOut = 0;
    if (!_rays._bounds.clip(ray(), _cell.schedule(), zIn, zOut) || !(zOut > zEnd)) return false;
    zEnd = zOut;
    return true;
}

ExactEarthSegments::ExactEarthSegments(const Terrain& terrain, const CurvedRay& ray,
                                       const KnotSchedule& schedule, double nearI)
    : _terrain(terrain), _ray(ray), _schedule(schedule), _nearI(nearI) {}

glm::dvec3 ExactEarthSegments::knotAt(int k) const {
    if (k == _lastK) return _last;
    _lastK = k;
    _last = gridPointOf(_terrain, _ray, _schedule.depth(k), _nearI);
    return _last;
}

bool ExactEarthSegments::segment(int k, GridRay& out) const {
    const glm::dvec3 a = knotAt(k), b = knotAt(k + 1);
    if (!finite(a) || !finite(b)) return false;
    out = segmentRay(a, b, _schedule.depth(k + 1) - _schedule.depth(k));
    return true;
}

EarthRayContext earthRayContext(const Terrain& terrain) {
    TERRACAST_CHECK(terrain.globe != nullptr);
    return {KnotSchedule::make(*terrain.globe, 1.0), terrainBounds(terrain)};
}

PathHit castEarthRay(const Terrain& terrain, const EarthRayContext& context, const CurvedRay& ray,
                     double nearI, double zStart, Traversal traversal, TraversalStats& stats) {
    double zIn = 0, zOut = 0;
    if (!context.bounds.clip(ray, context.schedule, zIn, zOut)) {
        ++stats.rays;
        return {};
    }
    const ExactEarthSegments segments(terrain, ray, context.schedule, nearI);
    return castPath(terrain, segments, context.schedule, ray.dirLength, std::max(zStart, zIn), zOut,
                    traversal, stats);
}

}  // namespace terracast
