#include <terracast/core/Wgs84.h>

#include <cmath>

#include <GeographicLib/Geocentric.hpp>
#include <glm/gtc/constants.hpp>

namespace terracast::wgs84 {

glm::dvec3 ecefFromLonLatHeight(glm::dvec3 p) {
    glm::dvec3 x;
    GeographicLib::Geocentric::WGS84().Forward(p.y, p.x, p.z, x.x, x.y, x.z);
    return x;
}

glm::dvec3 lonLatHeightFromEcef(glm::dvec3 x) {
    double lat = 0, lon = 0, h = 0;
    GeographicLib::Geocentric::WGS84().Reverse(x.x, x.y, x.z, lat, lon, h);
    return {lon, lat, h};
}

NormalHeight normalHeightFromEcef(glm::dvec3 x) {
    constexpr double a = kSemiMajorMeters, a2 = a * a, b2 = kSemiMinorMeters * kSemiMinorMeters;
    glm::dvec3 n = glm::normalize(glm::dvec3(x.x / a2, x.y / a2, x.z / b2));
    double h = glm::dot(x - ellipsoidPointFromNormal(n), n);
    if (std::abs(h) < 2e4) {  // NaN (x at the centre) too goes the long way
        const double lambdaH = a * std::sqrt(1.0 - kEccentricitySquared * n.z * n.z) * h;
        n = glm::normalize(
            glm::dvec3(x.x / (a2 + lambdaH), x.y / (a2 + lambdaH), x.z / (b2 + lambdaH)));
        return {n, glm::dot(x - ellipsoidPointFromNormal(n), n)};
    }
    const glm::dvec3 llh = lonLatHeightFromEcef(x);
    return {normalAt(llh.x, llh.y), llh.z};
}

Enu enuAt(double lonDeg, double latDeg) {
    const double lam = glm::radians(lonDeg), phi = glm::radians(latDeg);
    const double sl = std::sin(lam), cl = std::cos(lam), sp = std::sin(phi), cp = std::cos(phi);
    return {{-sl, cl, 0.0}, {-sp * cl, -sp * sl, cp}, {cp * cl, cp * sl, sp}};
}

glm::dvec3 normalAt(double lonDeg, double latDeg) { return enuAt(lonDeg, latDeg).up; }

glm::dvec2 lonLatFromNormal(glm::dvec3 n) {
    return {glm::degrees(std::atan2(n.y, n.x)),
            glm::degrees(std::atan2(n.z, std::hypot(n.x, n.y)))};
}

}  // namespace terracast::wgs84
