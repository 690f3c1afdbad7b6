#include <terracast/core/Picking.h>

#include <cmath>
#include <limits>

#include <tbb/parallel_for.h>

#include <terracast/core/Check.h>
#include <terracast/core/PrimaryEarthRays.h>
#include <terracast/core/Wgs84.h>

namespace terracast {

namespace {

/// Where the double-precision grid-space ray o + t·d meets the plane of the hit
/// triangle; `tFound` is the caster's t on the same ray. Returns (u, v, t) in the
/// cell's coordinates.
glm::dvec3 intersectHitPlane(const TrianglePlane& plane, int i, int j, glm::dvec3 o, glm::dvec3 d,
                             double tFound) {
    // The hit triangle is the plane z = h00 + a·u + b·v over local cell coordinates
    // (u, v) = (x − i, y − j), as in intersectCell.
    const double h00 = plane.h00, a = plane.a, b = plane.b;
    const double pu = o.x - double(i), pv = o.y - double(j);
    const double denom = d.z - a * d.x - b * d.y;
    double t = denom != 0.0 ? (h00 + a * pu + b * pv - o.z) / denom : tFound;
    // A ray grazing the triangle's plane: the double intersection is ill-conditioned
    // and may land far from the float hit; keep the hit the caster found.
    if (!(std::abs(t - tFound) <= 1e-3 * (1.0 + tFound))) t = tFound;
    return {pu + t * d.x, pv + t * d.y, t};
}

}  // namespace

std::optional<SurfacePoint> surfacePoint(const Terrain& terrain, const World& world,
                                         const Camera& camera, double px, double py, const Hit& hit,
                                         const HitRay* hitRay) {
    if (!hit.valid()) return std::nullopt;
    const GridFrame& frame = terrain.frame;
    const HeightField& hf = terrain.heights;
    const int i = hit.i, j = hit.j;
    TERRACAST_CHECK(i >= 0 && j >= 0 && i < hf.cellsX() && j < hf.cellsY());
    const TrianglePlane plane = trianglePlane(hf, i, j, hit.triangle);
    glm::dvec3 uvt;
    if (terrain.round()) {
        TERRACAST_CHECK(hitRay != nullptr);
        // The segment's grid ray (its float coordinates are the polyline itself).
        uvt = intersectHitPlane(plane, i, j, glm::dvec3(hitRay->ray.origin),
                                glm::dvec3(hitRay->ray.dir), double(hitRay->t));
        // A segment walked in a copy of a wrapping grid is already shifted onto it.
    } else {
        const glm::dvec3 dir = glm::normalize(camera.dirThrough(px, py));
        // The ray in grid space (distances stay world metres, see GridFrame).
        uvt = intersectHitPlane(plane, i, j, frame.gridFromWorld(camera.position),
                                frame.gridDirFromWorld(dir), double(hit.t));
    }
    const double u = uvt.x, v = uvt.y;

    SurfacePoint s;
    s.cellI = i;
    s.cellJ = j;
    s.triangle = hit.triangle;
    s.grid = glm::dvec2(double(i) + u, double(j) + v);
    s.elevation = plane.h00 + plane.a * u + plane.b * v;
    const GeoReference& geo = world.geo();
    // Longitude and latitude through the map frame and the CRS: the exact maps.
    const glm::dvec3 map = frame.worldFromGrid(glm::dvec3(s.grid, s.elevation));
    const glm::dvec3 lonLat = geo.lonLatHeightFromWorld(glm::dvec3(map.x, map.y, s.elevation));
    s.lonDeg = lonLat.x;
    s.latDeg = lonLat.y;
    s.crs = geo.crsFromWorld(glm::dvec2(map));
    s.view = world.worldFromGrid(glm::dvec3(s.grid, s.elevation));
    if (const Globe* globe = world.globe()) {
        s.world = globe->ecefAt(s.grid, s.elevation);
        const glm::dvec3 eye =
            wgs84::ecefFromLonLatHeight(world.lonLatHeightFromWorld(camera.position));
        s.distanceMeters = glm::length(s.world - eye);
    } else {
        s.world = glm::dvec3(map.x, map.y, s.elevation);
        glm::dvec3 eye = camera.position;
        eye.z /= frame.exaggeration;
        s.distanceMeters = glm::length(s.world - eye);
    }
    return s;
}

std::optional<SurfacePoint> pickImagePoint(const Terrain& terrain, const World& world,
                                           const Camera& camera, double px, double py,
                                           Traversal traversal) {
    TraversalStats stats;
    if (terrain.round()) {
        const PrimaryEarthRays rays(terrain, camera);
        PrimaryEarthRays::Cell cell(rays, PrimaryEarthRays::cellOf(px),
                                    PrimaryEarthRays::cellOf(py));
        const PathHit hit = rays.cast(cell, px, py, 0.0, traversal, stats);
        return surfacePoint(terrain, world, camera, px, py, hit.hit, &hit.on);
    }
    // The arithmetic of Camera::primaryRay, so pixel centres match castFrame.
    const WorldRay ray{camera.position, glm::normalize(camera.dirThrough(px, py))};
    const Hit hit = castRay(terrain, gridRayFromWorld(terrain.frame, ray), traversal, 0.0f, stats);
    return surfacePoint(terrain, world, camera, px, py, hit);
}

std::optional<glm::dvec2> imagePointFromWorld(const Camera& camera, glm::dvec3 world) {
    const glm::dvec3 v = world - camera.position;
    const double z = glm::dot(v, camera.forward);
    if (!(z > 0.0)) return std::nullopt;
    const double tanY = camera.tanHalfFovY(), tanX = tanY * camera.aspect();
    // Inverse of Camera::dirThrough (forward, right and up are orthonormal).
    const double sx = glm::dot(v, camera.right) / z, sy = glm::dot(v, camera.up) / z;
    return glm::dvec2((sx / tanX + 1.0) * 0.5 * double(camera.width),
                      (1.0 - sy / tanY) * 0.5 * double(camera.height));
}

GeorefBands georefBands(const Terrain& terrain, const World& world, const Camera& camera,
                        const HitBuffer& hits) {
    TERRACAST_CHECK_EQ(hits.width, camera.width);
    TERRACAST_CHECK_EQ(hits.height, camera.height);
    constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
    GeorefBands bands;
    bands.width = hits.width;
    bands.height = hits.height;
    const std::size_t n = std::size_t(hits.width) * std::size_t(hits.height);
    for (auto* band : {&bands.lonDeg, &bands.latDeg, &bands.elevation, &bands.distanceMeters})
        band->assign(n, kNaN);
    const bool round = !hits.hitRays.empty();
    tbb::parallel_for(0, hits.height, [&](int y) {
        for (int x = 0; x < hits.width; ++x) {
            const std::size_t p = std::size_t(y) * std::size_t(hits.width) + std::size_t(x);
            const auto s = surfacePoint(terrain, world, camera, double(x) + 0.5, double(y) + 0.5,
                                        hits.hits[p], round ? &hits.hitRays[p] : nullptr);
            if (!s) continue;
            bands.lonDeg[p] = s->lonDeg;
            bands.latDeg[p] = s->latDeg;
            bands.elevation[p] = s->elevation;
            bands.distanceMeters[p] = s->distanceMeters;
        }
    });
    return bands;
}

}  // namespace terracast
