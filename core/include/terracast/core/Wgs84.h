#pragma once
// WGS84 positions for the round Earth (DESIGN.md "Geometry: the round Earth"):
// geodetic longitude, latitude and height ↔ Earth-centred, Earth-fixed (ECEF)
// metres, and the local east-north-up frame. The conversions are GeographicLib's
// Geocentric (Karney's exact closed form); the helpers on normals are the
// ellipsoid's own formulas, exact up to rounding.

#include <cmath>

#include <glm/glm.hpp>

namespace terracast::wgs84 {

inline constexpr double kSemiMajorMeters = 6378137.0;
inline constexpr double kFlattening = 1.0 / 298.257223563;
inline constexpr double kEccentricitySquared = kFlattening * (2.0 - kFlattening);
inline constexpr double kSemiMinorMeters = kSemiMajorMeters * (1.0 - kFlattening);
/// The mean Earth radius R1 = (2a + b) / 3, metres: the R of the refraction model
/// (a ray bent with curvature k / R; gdal_viewshed and r.viewshed use the same model).
inline constexpr double kMeanRadiusMeters = (2.0 * kSemiMajorMeters + kSemiMinorMeters) / 3.0;

/// ECEF metres of (lonDeg, latDeg, heightMeters above the ellipsoid).
glm::dvec3 ecefFromLonLatHeight(glm::dvec3 lonLatHeight);
/// (lonDeg in (-180, 180], latDeg, heightMeters) of an ECEF point.
glm::dvec3 lonLatHeightFromEcef(glm::dvec3 ecef);

/// An ECEF point as its ellipsoid normal (unit, ECEF) and height above the ellipsoid.
struct NormalHeight {
    glm::dvec3 normal{0.0};
    double heightMeters = 0;
};
/// The same inverse as lonLatHeightFromEcef, as a normal, for the hot loops (sight
/// lines, ray knots). Within 20 km of the ellipsoid it is one step of the foot point's
/// own equation: the foot p = x − h n has normal n = λ ∇(p), ∇(p) = (px/a², py/a²,
/// pz/b²) and λ = a²/N = a √(1 − e² nz²), so n ∝ (x/(a² + λh), y/(a² + λh),
/// z/(b² + λh)) exactly. λ and h are taken from the gradient normal at x, which is
/// within δ = e² |h| / 2a ≤ 1.1e-5 rad (h = (x − E(n))·n is stationary in n, so it is
/// within δh = 0.4 mm); their errors tilt the normal by under e² (|h| e² δ + δh) / a
/// ≈ 4e-13 rad (2.6 µm; 5.6e-13 measured against GeographicLib, and tested). (A fixed-point
/// iteration n ← ∇ at x − h n needs three steps for the same, at 2.6 times the cost.) Elsewhere
/// GeographicLib's closed form.
NormalHeight normalHeightFromEcef(glm::dvec3 ecef);

/// The local frame at a place: unit east, north and up (the ellipsoid normal) in
/// ECEF. At a pole "north" is the direction of longitude + 180° and "east" that of
/// longitude + 90°, the limits of the frame approaching the pole along `lonDeg`.
struct Enu {
    glm::dvec3 east, north, up;
};
Enu enuAt(double lonDeg, double latDeg);

/// The unit ellipsoid normal at geodetic (lonDeg, latDeg): (cosφ cosλ, cosφ sinλ, sinφ).
glm::dvec3 normalAt(double lonDeg, double latDeg);
/// The point of the ellipsoid whose unit normal is `n`: N(φ) · (nx, ny, (1 − e²) nz),
/// with N the prime-vertical radius of curvature. @attention n is a unit vector.
inline glm::dvec3 ellipsoidPointFromNormal(glm::dvec3 n) {
    const double primeVertical =
        kSemiMajorMeters / std::sqrt(1.0 - kEccentricitySquared * n.z * n.z);
    return primeVertical * glm::dvec3(n.x, n.y, (1.0 - kEccentricitySquared) * n.z);
}
/// (lonDeg, latDeg) of a unit normal.
glm::dvec2 lonLatFromNormal(glm::dvec3 n);

}  // namespace terracast::wgs84
