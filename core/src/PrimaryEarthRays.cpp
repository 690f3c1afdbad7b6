#include <terracast/core/PrimaryEarthRays.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include <terracast/core/Check.h>
#include <terracast/core/Globe.h>
#include <terracast/core/Wgs84.h>

namespace terracast {

namespace {
/// A bilinear blend this many tolerances off is not tried as a biquadratic (compute).
constexpr double kHopelessBilinear = 256.0;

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
    : Cell(rays, double(cellX) * kStep, double(cellY) * kStep, kStep, KnotSchedule{}) {
    double longest = 1.0;
    for (const CurvedRay& corner : _corners) longest = std::max(longest, corner.dirLength);
    _schedule = KnotSchedule::make(*rays._terrain.globe, longest, KnotSchedule::Use::View);
}

PrimaryEarthRays::Cell::Cell(const PrimaryEarthRays& rays, double x0, double y0, double size,
                             const KnotSchedule& schedule)
    : _rays(rays), _x0(x0), _y0(y0), _size(size), _invSize(1.0 / size), _schedule(schedule) {
    auto rayAt = [&](double u, double v) { return rays.ray(x0 + size * u, y0 + size * v); };
    for (int c = 0; c < 4; ++c) _corners[c] = rayAt(double(c & 1), double(c >> 1));
    _centre = rayAt(0.5, 0.5);
    _edges[0] = rayAt(0.5, 0.0);
    _edges[1] = rayAt(0.5, 1.0);
    _edges[2] = rayAt(0.0, 0.5);
    _edges[3] = rayAt(1.0, 0.5);
    for (int q = 0; q < 4; ++q) {
        const glm::dvec2 at = cubicCheckPoint(q);
        _checks[q] = rayAt(at.x, at.y);
    }
}

PrimaryEarthRays::Cell* PrimaryEarthRays::Cell::subCell(double px, double py) {
    if (!(_size > kSubStep)) return nullptr;
    constexpr int n = kStep / kSubStep;
    const int sx = std::clamp(int((px - _x0) * (1.0 / kSubStep)), 0, n - 1);
    const int sy = std::clamp(int((py - _y0) * (1.0 / kSubStep)), 0, n - 1);
    std::unique_ptr<Cell>& sub = _subCells[n * sy + sx];
    if (!sub)
        sub.reset(new Cell(_rays, _x0 + double(kSubStep * sx), _y0 + double(kSubStep * sy),
                           kSubStep, _schedule));
    return sub.get();
}

PrimaryEarthRays::Cell::Knot PrimaryEarthRays::Cell::compute(int k) const {
    const Terrain& terrain = _rays._terrain;
    const double z = _schedule.depth(k);
    Knot knot;
    knot.computed = true;
    Blend& b = knot.blend;
    glm::dvec3 c[4];
    for (int n = 0; n < 4; ++n) c[n] = gridPointOf(terrain, _corners[n], z, _rays._nearI);
    b.setCorners(c);
    const Globe& globe = *terrain.globe;
    const double zx = terrain.frame.exaggeration;
    const double tolerance = 0.02 + 4e-6 * z * _centre.dirLength;
    // The blend's error at cell position `uv`, whose exact knot is `exact`, in world
    // metres (+inf where either is not finite).
    auto errorAt = [&](glm::dvec2 uv, glm::dvec3 exact) {
        const glm::dvec3 blend = b.at(uv);
        if (!finite(blend) || !finite(exact)) return std::numeric_limits<double>::infinity();
        return glm::length(globe.ecefAt(glm::dvec2(blend), blend.z * zx) -
                           globe.ecefAt(glm::dvec2(exact), exact.z * zx));
    };
    // The bilinear blend errs most at the centre when the map is close to quadratic
    // there (its error u(1 − u) + v(1 − v) times the second derivatives).
    const glm::dvec3 centre = gridPointOf(terrain, _centre, z, _rays._nearI);
    const double bilinearError = errorAt({0.5, 0.5}, centre);
    if (bilinearError <= tolerance) return knot;
    // Far away the map's curvature across the cell (the Earth's drop, the meridians'
    // convergence) outgrows the tolerance: make the blend the biquadratic through the
    // edge midpoints and the centre too, and check it where the cubic terms it leaves
    // are largest (cubicCheckPoint). From space, where a cell spans hundreds of
    // kilometres, those fail, and the cell's sub-cells blend the knot (Segments::knotAt).
    // They always did where the bilinear blend was 256 tolerances off or more (the
    // bench's views of the globe; under 32 they never did): such a knot is left to the
    // sub-cells at once.
    knot.exact = !(bilinearError < kHopelessBilinear * tolerance);
    if (knot.exact) return knot;
    glm::dvec3 edge[4];
    for (int e = 0; e < 4; ++e) edge[e] = gridPointOf(terrain, _edges[e], z, _rays._nearI);
    b.bulgeU = edge[0] - 0.5 * (c[0] + c[1]);
    b.bulgeUGrowth = (edge[1] - 0.5 * (c[2] + c[3])) - b.bulgeU;
    b.bulgeV = edge[2] - 0.5 * (c[0] + c[2]);
    b.bulgeVGrowth = (edge[3] - 0.5 * (c[1] + c[3])) - b.bulgeV;
    b.bilinear = false;
    b.centre = centre - b.at(0.5, 0.5, 1.0, 1.0);
    knot.exact = !(finite(b.bulgeU) && finite(b.bulgeUGrowth) && finite(b.bulgeV) &&
                   finite(b.bulgeVGrowth) && finite(b.centre));
    for (int q = 0; q < 4 && !knot.exact; ++q)
        knot.exact = !(errorAt(cubicCheckPoint(q),
                               gridPointOf(terrain, _checks[q], z, _rays._nearI)) <= tolerance);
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
    const Blend &from = a.blend, &to = b.blend;
    sg.origin = from;
    Blend& d = sg.dir;
    d.bilinear = from.bilinear && to.bilinear;
    d.base = (to.base - from.base) * inv;
    d.du = (to.du - from.du) * inv;
    d.dv = (to.dv - from.dv) * inv;
    d.duv = (to.duv - from.duv) * inv;
    d.bulgeU = (to.bulgeU - from.bulgeU) * inv;
    d.bulgeUGrowth = (to.bulgeUGrowth - from.bulgeUGrowth) * inv;
    d.bulgeV = (to.bulgeV - from.bulgeV) * inv;
    d.bulgeVGrowth = (to.bulgeVGrowth - from.bulgeVGrowth) * inv;
    d.centre = (to.centre - from.centre) * inv;
    return sg;
}

PrimaryEarthRays::Segments::Segments(const PrimaryEarthRays& rays, Cell& cell, double px, double py)
    : _rays(rays),
      _cell(cell),
      _px(px),
      _py(py),
      _wx(cell.weights(px, py).x),
      _wy(cell.weights(px, py).y),
      _qx(4.0 * _wx * (1.0 - _wx)),
      _qy(4.0 * _wy * (1.0 - _wy)),
      _dir(rays.dirThrough(px, py)),
      _dirLength(glm::length(_dir)) {}

const CurvedRay& PrimaryEarthRays::Segments::ray() const {
    if (!_ray) _ray = CurvedRay::make(_rays._camera.position, _dir, _rays._up, _rays._refraction);
    return *_ray;
}

glm::dvec3 PrimaryEarthRays::Segments::knotAt(int k, bool* blended) const {
    if (blended) *blended = true;
    const Cell::Knot& knot = _cell.knot(k);
    if (!knot.exact) return knot.blend.at(_wx, _wy, _qx, _qy);
    if (Cell* sub = _cell.subCell(_px, _py)) {
        const Cell::Knot& fine = sub->knot(k);
        if (!fine.exact) return fine.blend.at(sub->weights(_px, _py));
    }
    if (blended) *blended = false;
    return gridPointOf(_rays._terrain, ray(), _cell.schedule().depth(k), _rays._nearI);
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
    return {KnotSchedule::make(*terrain.globe, 1.0, KnotSchedule::Use::View),
            terrainBounds(terrain)};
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
