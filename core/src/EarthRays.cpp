#include <terracast/core/EarthRays.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include <glm/gtc/constants.hpp>

#include <terracast/core/Check.h>
#include <terracast/core/Wgs84.h>

namespace terracast {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
/// The least radius of curvature of WGS84 (meridian at the equator), b² / a.
constexpr double kMinRadiusMeters =
    wgs84::kSemiMinorMeters * wgs84::kSemiMinorMeters / wgs84::kSemiMajorMeters;
/// The polyline's sag budget: kSagFloorMeters + ε · t, ε per KnotSchedule::Use
/// (header comment).
constexpr double kSagFloorMeters = 0.005;
double sagPerMeter(KnotSchedule::Use use) { return use == KnotSchedule::Use::View ? 4e-6 : 2e-6; }
constexpr double kMaxLatitudeForScheduleDeg = 75.0;
}  // namespace

double effectiveRefraction(double refraction, double heightMeters) {
    constexpr double kFull = 10e3, kNone = 100e3;
    if (!(heightMeters > kFull)) return refraction;
    if (!(heightMeters < kNone)) return 0.0;
    const double u = (heightMeters - kFull) / (kNone - kFull);
    return refraction * (1.0 - u * u * (3.0 - 2.0 * u));
}

CurvedRay CurvedRay::make(glm::dvec3 origin, glm::dvec3 dir, glm::dvec3 up, double refraction) {
    CurvedRay r;
    r.origin = origin;
    r.dir = dir;
    r.dirLength = glm::length(dir);
    if (refraction != 0.0 && r.dirLength > 0.0) {
        const glm::dvec3 u = dir / r.dirLength;
        const glm::dvec3 across = -(up - glm::dot(up, u) * u);
        const double len = glm::length(across);  // cos(elevation)
        // A ray bends with the vertical gradient of the refractive index across it:
        // k / R for a level ray, k cos(e) / R at elevation e, nothing straight up or down.
        if (len > 1e-12) {
            r.down = across / len;
            r.curvature = refraction / wgs84::kMeanRadiusMeters * len;
        }
    }
    return r;
}

glm::dvec3 CurvedRay::at(double z) const {
    if (curvature == 0.0) return origin + z * dir;
    const double t = z * dirLength, x = curvature * t;
    const double along = std::sin(x) / curvature;
    const double s = std::sin(0.5 * x);
    const double across = 2.0 * s * s / curvature;
    return origin + (along / dirLength) * dir + across * down;
}

double CurvedRay::bendAt(double z) const {
    if (curvature == 0.0) return 0.0;
    const double t = z * dirLength, x = curvature * t;
    const double s = std::sin(0.5 * x);
    // Across the line, plus the arc's shortfall along it (third order).
    return std::abs(2.0 * s * s / curvature) + std::abs(t - std::sin(x) / curvature);
}

int KnotSchedule::segmentOf(double z) const {
    if (!(z > 0.0)) return 0;
    double k = std::floor((-a + std::sqrt(a * a + 4.0 * b * z)) / (2.0 * b));
    k = std::clamp(k, 0.0, 1e9);
    int n = int(k);
    while (depth(n + 1) <= z) ++n;
    while (n > 0 && depth(n) > z) --n;
    return n;
}

KnotSchedule KnotSchedule::make(const Globe& globe, double maxDirLength, Use use) {
    const double phi = glm::radians(std::min(globe.maxAbsLatDeg(), kMaxLatitudeForScheduleDeg));
    const double spread = 1.0 + std::tan(phi);
    const double d = std::max(maxDirLength, 1.0);
    KnotSchedule s;
    s.use = use;
    // Segment length L(t) = sqrt(8 R (δ0 + ε t) / Φ) in world metres, in depth units.
    s.a = std::sqrt(8.0 * kMinRadiusMeters * kSagFloorMeters / spread) / d;
    s.b = 2.0 * kMinRadiusMeters * sagPerMeter(use) / (spread * d);
    return s;
}

double KnotSchedule::sagBound(double z, double maxDirLength, Use use) {
    // The closed form's segments are up to b longer than L(t): (1 + b / a)² ≤ 1.1.
    return 1.1 *
           (kSagFloorMeters + sagPerMeter(use) * std::max(z, 0.0) * std::max(maxDirLength, 1.0));
}

bool EarthBox::clip(glm::dvec3 o, glm::dvec3 d, double pad, double& zEnter, double& zExit) const {
    if (empty()) return false;
    const glm::dvec3 lo = glm::transpose(axes) * (o - centre);
    const glm::dvec3 ld = glm::transpose(axes) * d;
    double t0 = 0.0, t1 = kInf;
    for (int k = 0; k < 3; ++k) {
        const double h = halfExtent[k] + pad;
        if (ld[k] == 0.0) {
            if (std::abs(lo[k]) > h) return false;
            continue;
        }
        double a = (-h - lo[k]) / ld[k], b = (h - lo[k]) / ld[k];
        if (a > b) std::swap(a, b);
        t0 = std::max(t0, a);
        t1 = std::min(t1, b);
    }
    if (!(t0 <= t1)) return false;
    zEnter = t0;
    zExit = t1;
    return true;
}

double EarthBox::farthestFrom(glm::dvec3 p) const {
    const glm::dvec3 q = glm::abs(glm::transpose(axes) * (p - centre)) + halfExtent;
    return glm::length(q);
}

EarthBox earthBox(const Globe& globe, double x0, double y0, double x1, double y1, double lo,
                  double hi, double exaggeration) {
    EarthBox box;
    if (!(lo <= hi)) return box;
    const glm::dvec2 c(0.5 * (x0 + x1), 0.5 * (y0 + y1));
    const glm::dvec3 up = globe.normalAt(c);
    const glm::dvec3 e0 = globe.ecefAt(c, 0.0);
    const double spanI = glm::length(globe.ecefAt({x1, c.y}, 0.0) - globe.ecefAt({x0, c.y}, 0.0));
    const double spanJ = glm::length(globe.ecefAt({c.x, y1}, 0.0) - globe.ecefAt({c.x, y0}, 0.0));
    glm::dvec3 east = globe.ecefAt({x1, c.y}, 0.0) - globe.ecefAt({x0, c.y}, 0.0);
    east -= glm::dot(east, up) * up;
    if (!(glm::length(east) > 1e-9 * (1.0 + spanI))) {
        east = glm::cross(std::abs(up.z) < 0.9 ? glm::dvec3(0, 0, 1) : glm::dvec3(1, 0, 0), up);
    }
    east = glm::normalize(east);
    const glm::dvec3 north = glm::cross(up, east);
    box.axes = glm::dmat3(east, north, up);
    // Samples on an (m + 1)² lattice over the rect, at both heights; sub-rects at most
    // about 5 km so that the surface between samples sags little (1.4 m at most).
    const int m = std::clamp(int(std::ceil(std::max(spanI, spanJ) / 5e3)), 1, 16);
    glm::dvec3 mn(kInf), mx(-kInf);
    double cosMin = 1.0;
    const double hl = lo * exaggeration, hh = hi * exaggeration;
    // On a lon/lat grid the lattice's normals separate into m + 1 longitudes and m + 1
    // latitudes: 2 (m + 1) sines and cosines instead of 2 (m + 1)².
    double sinLon[17], cosLon[17], sinLat[17], cosLat[17];
    const auto& axes = globe.lonLatAxes();
    if (axes) {
        for (int a = 0; a <= m; ++a) {
            const double lon =
                glm::radians(axes->lon0Deg + axes->dLonDeg * (x0 + (x1 - x0) * double(a) / m));
            const double lat =
                glm::radians(axes->lat0Deg + axes->dLatDeg * (y0 + (y1 - y0) * double(a) / m));
            sinLon[a] = std::sin(lon);
            cosLon[a] = std::cos(lon);
            sinLat[a] = std::sin(lat);
            cosLat[a] = std::cos(lat);
        }
    }
    for (int b = 0; b <= m; ++b)
        for (int a = 0; a <= m; ++a) {
            const glm::dvec3 n =
                axes ? glm::dvec3(cosLat[b] * cosLon[a], cosLat[b] * sinLon[a], sinLat[b])
                     : globe.normalAt(
                           {x0 + (x1 - x0) * double(a) / m, y0 + (y1 - y0) * double(b) / m});
            const glm::dvec3 e = wgs84::ellipsoidPointFromNormal(n);
            cosMin = std::min(cosMin, std::hypot(n.x, n.y));
            for (const double h : {hl, hh}) {
                const glm::dvec3 p = glm::transpose(box.axes) * (e + h * n - e0);
                mn = glm::min(mn, p);
                mx = glm::max(mx, p);
            }
        }
    if (!(mn.x <= mx.x && mn.y <= mx.y && mn.z <= mx.z)) {
        // A sample outside the CRS's domain: the box is everything.
        box.centre = e0;
        box.halfExtent = glm::dvec3(kInf);
        return box;
    }
    // Between the lattice samples the surface bows out by at most l² / (8 ρ) for a
    // sub-rect of ground size l and radius of curvature ρ >= R_min · cos φ (a parallel
    // is a circle of radius R cos φ); plus the fast maps' error and rounding.
    const double li = spanI / m, lj = spanJ / m;
    const double sag = (li * li + lj * lj) / (8.0 * kMinRadiusMeters * std::max(cosMin, 0.02));
    const double margin = sag + globe.mapErrorMeters() + 1e-9 * glm::length(e0) +
                          1e-6 * (std::abs(hl) + std::abs(hh)) + 1e-3;
    box.centre = e0 + box.axes * (0.5 * (mn + mx));
    box.halfExtent = 0.5 * (mx - mn) + margin;
    return box;
}

TerrainBounds terrainBounds(const Terrain& terrain) {
    TERRACAST_CHECK(terrain.globe != nullptr);
    TerrainBounds b;
    const MinMax root = terrain.pyramid.root();
    if (root.empty()) return b;
    const double z = terrain.frame.exaggeration;
    b.box = earthBox(*terrain.globe, 0.0, 0.0, double(terrain.heights.cellsX()),
                     double(terrain.heights.cellsY()), double(root.min), double(root.max), z);
    b.outerRadius = wgs84::kSemiMajorMeters + std::max(0.0, double(root.max) * z) + 1.0;
    return b;
}

bool TerrainBounds::clip(const CurvedRay& ray, const KnotSchedule& schedule, double& zEnter,
                         double& zExit) const {
    if (box.empty()) return false;
    // The polyline lies within sag + bend of the straight ray at depth z; bound both
    // at the farthest depth the box allows.
    const double far = (box.farthestFrom(ray.origin) + 1.0) / ray.dirLength;
    if (!std::isfinite(far)) {
        zEnter = 0.0;
        zExit = kInf;
        return true;
    }
    const double pad =
        schedule.sagBound(far, ray.dirLength) + ray.bendAt(far) + 1e-6 * far * ray.dirLength;
    double a = 0, c = 0;
    if (!box.clip(ray.origin, ray.dir, pad, a, c)) return false;
    // The sphere through the highest point: |o + z d| <= r.
    const double r = outerRadius + pad;
    const double qa = glm::dot(ray.dir, ray.dir), qb = glm::dot(ray.origin, ray.dir);
    const double qc = glm::dot(ray.origin, ray.origin) - r * r;
    const double disc = qb * qb - qa * qc;
    if (disc < 0.0) return false;
    const double root = std::sqrt(disc);
    a = std::max(a, (-qb - root) / qa);
    c = std::min(c, (-qb + root) / qa);
    if (!(a <= c)) return false;
    zEnter = std::max(a, 0.0);
    zExit = c;
    return zEnter <= zExit;
}

glm::dvec3 gridPointOf(const Terrain& terrain, const CurvedRay& ray, double z, double nearI) {
    const glm::dvec3 g = terrain.globe->gridFromEcef(ray.at(z), nearI);
    return {g.x, g.y, g.z / terrain.frame.exaggeration};
}

}  // namespace terracast
