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
    _bounds = terrainBounds(terrain);
    const glm::dvec3 llh = wgs84::lonLatHeightFromEcef(camera.position);
    _up = wgs84::normalAt(llh.x, llh.y);
    _refraction = effectiveRefraction(terrain.refraction, llh.z);
    _nearI = terrain.globe->gridFromEcef(camera.position).x;
    if (!std::isfinite(_nearI)) _nearI = 0.0;
}

CurvedRay PrimaryEarthRays::ray(double px, double py) const {
    return CurvedRay::make(_camera.position, _camera.dirThrough(px, py, _tanX, _tanY), _up,
                           _refraction);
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
    _schedule = KnotSchedule::make(*rays._terrain.globe, longest);
}

PrimaryEarthRays::Cell::Knot PrimaryEarthRays::Cell::compute(int k) const {
    const Terrain& terrain = _rays._terrain;
    const double z = _schedule.depth(k);
    Knot knot;
    for (int c = 0; c < 4; ++c) knot.corner[c] = gridPointOf(terrain, _corners[c], z, _rays._nearI);
    const glm::dvec3 blend =
        0.25 * (knot.corner[0] + knot.corner[1] + knot.corner[2] + knot.corner[3]);
    const glm::dvec3 exact = gridPointOf(terrain, _centre, z, _rays._nearI);
    if (!finite(blend) || !finite(exact)) {
        knot.exact = true;
        return knot;
    }
    // The blend's error at the centre, in world metres.
    const Globe& globe = *terrain.globe;
    const double zx = terrain.frame.exaggeration;
    const double err = glm::length(globe.ecefAt(glm::dvec2(blend), blend.z * zx) -
                                   globe.ecefAt(glm::dvec2(exact), exact.z * zx));
    const double t = z * _centre.dirLength;
    knot.exact = !(err <= 0.02 + 4e-6 * t);
    return knot;
}

const PrimaryEarthRays::Cell::Knot& PrimaryEarthRays::Cell::knot(int k) {
    if (_knots.empty()) {
        _kBase = k;
        _knots.push_back(compute(k));
    } else if (k < _kBase) {
        std::vector<Knot> front;
        for (int n = k; n < _kBase; ++n) front.push_back(compute(n));
        _knots.insert(_knots.begin(), front.begin(), front.end());
        _kBase = k;
    } else {
        while (k - _kBase >= int(_knots.size()))
            _knots.push_back(compute(_kBase + int(_knots.size())));
    }
    return _knots[std::size_t(k - _kBase)];
}

PrimaryEarthRays::Segments::Segments(const PrimaryEarthRays& rays, Cell& cell, double px, double py)
    : _rays(rays),
      _cell(cell),
      _wx(px / kStep - double(cell.cellX())),
      _wy(py / kStep - double(cell.cellY())),
      _ray(rays.ray(px, py)) {}

glm::dvec3 PrimaryEarthRays::Segments::knotAt(int k) const {
    const Cell::Knot& knot = _cell.knot(k);
    if (knot.exact)
        return gridPointOf(_rays._terrain, _ray, _cell.schedule().depth(k), _rays._nearI);
    const glm::dvec3 top = knot.corner[0] * (1.0 - _wx) + knot.corner[1] * _wx;
    const glm::dvec3 bottom = knot.corner[2] * (1.0 - _wx) + knot.corner[3] * _wx;
    return top * (1.0 - _wy) + bottom * _wy;
}

bool PrimaryEarthRays::Segments::segment(int k, GridRay& out) const {
    const glm::dvec3 a = knotAt(k), b = knotAt(k + 1);
    if (!finite(a) || !finite(b)) return false;
    const KnotSchedule& schedule = _cell.schedule();
    out = segmentRay(a, b, schedule.depth(k + 1) - schedule.depth(k));
    return true;
}

PathHit PrimaryEarthRays::cast(Cell& cell, double px, double py, double tStart, Traversal traversal,
                               TraversalStats& stats, int startLevel) const {
    const Segments segments(*this, cell, px, py);
    const double zStart = tStart / segments.ray().dirLength;
    double zIn = 0, zOut = 0;
    if (!_bounds.clip(segments.ray(), cell.schedule(), zIn, zOut)) {
        ++stats.rays;
        return {};
    }
    return castPath(_terrain, segments, cell.schedule(), segments.ray().dirLength,
                    std::max(zStart, zIn), zOut, traversal, stats, startLevel);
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
