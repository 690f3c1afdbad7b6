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
    constexpr double a2 = kSemiMajorMeters * kSemiMajorMeters;
    constexpr double b2 = kSemiMinorMeters * kSemiMinorMeters;
    auto gradientNormal = [&](glm::dvec3 p) {
        return glm::normalize(glm::dvec3(p.x / a2, p.y / a2, p.z / b2));
    };
    glm::dvec3 n = gradientNormal(x);
    double h = glm::dot(x - ellipsoidPointFromNormal(n), n);
    if (std::abs(h) < 2e4) {  // NaN (x at the centre) too goes the long way
        for (int k = 0; k < 3; ++k) {
            n = gradientNormal(x - h * n);
            h = glm::dot(x - ellipsoidPointFromNormal(n), n);
        }
        return {n, h};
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
