#include <terracast/core/GridGeography.h>

#include <cmath>

namespace terracast {

glm::dvec2 LonLatGridGeography::gridFromLonLat(glm::dvec2 ll) const {
    const double lon = ll.x + 360.0 * std::round((_centreLonDeg - ll.x) / 360.0);
    return {(lon - _axes.lon0Deg) / _axes.dLonDeg, (ll.y - _axes.lat0Deg) / _axes.dLatDeg};
}

}  // namespace terracast
