#include <terracast/core/VoidFloor.h>

#include <cmath>
#include <limits>

#include <terracast/core/Globe.h>
#include <terracast/core/Wgs84.h>

namespace terracast {

namespace {

constexpr float kNone = std::numeric_limits<float>::quiet_NaN();

bool insideGrid(const HeightField& heights, double i, double j) {
    return i >= 0.0 && j >= 0.0 && i <= double(heights.width() - 1) &&
           j <= double(heights.height() - 1);
}

}  // namespace

float flatVoidFloorMeters(const HeightField& heights, const GridRay& ray, double floorHeight) {
    if (!(ray.dir.z < 0.0f)) return kNone;
    const double t = (floorHeight - double(ray.origin.z)) / double(ray.dir.z);
    if (!(t >= 0.0)) return kNone;
    const double i = double(ray.origin.x) + t * double(ray.dir.x);
    const double j = double(ray.origin.y) + t * double(ray.dir.y);
    return insideGrid(heights, i, j) ? float(t) : kNone;
}

float roundVoidFloorMeters(const Globe& globe, glm::dvec3 origin, glm::dvec3 dir,
                           double floorHeightMeters) {
    // Scaled so that the raised ellipsoid is the unit sphere: |o + t d|² = 1.
    const double a = wgs84::kSemiMajorMeters + floorHeightMeters;
    const double b = wgs84::kSemiMinorMeters + floorHeightMeters;
    const glm::dvec3 scale(1.0 / a, 1.0 / a, 1.0 / b);
    const glm::dvec3 o = origin * scale, d = dir * scale;
    const double qa = glm::dot(d, d), qb = glm::dot(o, d), qc = glm::dot(o, o) - 1.0;
    const double disc = qb * qb - qa * qc;
    if (!(disc >= 0.0)) return kNone;
    const double root = std::sqrt(disc);
    double t = (-qb - root) / qa;  // entering the shell
    if (t < 0.0) t = (-qb + root) / qa;  // a camera below the floor: where it leaves
    if (!(t >= 0.0)) return kNone;
    const glm::dvec3 g = globe.gridFromEcef(origin + t * dir);
    if (!std::isfinite(g.x) || !std::isfinite(g.y)) return kNone;
    const double w = globe.width() - 1, h = globe.height() - 1;
    const bool wraps = globe.columnsPerTurn() > 0;
    const bool inside = (wraps || (g.x >= 0.0 && g.x <= w)) && g.y >= 0.0 && g.y <= h;
    return inside ? float(t) : kNone;
}

}  // namespace terracast
