#include <terracast/core/CameraFlight.h>

#include <algorithm>
#include <cmath>

namespace terracast {

CameraFlight CameraFlight::between(const GeodeticPose& from, const GeodeticPose& to) {
    CameraFlight flight;
    flight.from = from;
    flight.to = to;
    // Longer flights take longer, 1..4 s.
    const double hop = std::hypot(to.latDeg - from.latDeg, to.lonDeg - from.lonDeg);
    flight.seconds = std::clamp(1.0 + std::log10(1.0 + hop * 100.0), 1.0, 4.0);
    return flight;
}

CameraFlight CameraFlight::towards(const World& world, const GeodeticPose& from, double latDeg,
                                   double lonDeg, double groundHeightMeters,
                                   double heightAboveTerrainMeters) {
    // Look at the point from the current distance to the ground (bounded), keeping
    // the heading, at least 30° down.
    OrbitPose orbit;
    orbit.latDeg = latDeg;
    orbit.lonDeg = lonDeg;
    orbit.headingDeg = from.headingDeg;
    orbit.pitchDeg = std::min(-30.0, from.pitchDeg);
    orbit.rangeMeters = std::clamp(heightAboveTerrainMeters * 2.0, 500.0, 50e3);
    return between(from, poseFromOrbit(world, orbit, groundHeightMeters));
}

bool CameraFlight::arrived(double elapsedSeconds) const {
    return !(std::min(1.0, elapsedSeconds / seconds) < 1.0);
}

GeodeticPose CameraFlight::at(double elapsedSeconds) const {
    const double u = std::min(1.0, elapsedSeconds / seconds);
    if (!(u < 1.0)) return to;
    const double s = u * u * (3.0 - 2.0 * u);  // smoothstep: ease in and out
    auto lerp = [s](double a, double b) { return a + (b - a) * s; };
    GeodeticPose p = to;
    p.latDeg = lerp(from.latDeg, to.latDeg);
    p.lonDeg = lerp(from.lonDeg, to.lonDeg);
    // Rise in the middle of a long flight so the view overlooks the way.
    const double rise = 4.0 * s * (1.0 - s) * 0.25 * std::abs(to.heightMeters - from.heightMeters);
    p.heightMeters = lerp(from.heightMeters, to.heightMeters) + rise;
    const double dh = std::fmod(to.headingDeg - from.headingDeg + 540.0, 360.0) - 180.0;
    p.headingDeg = from.headingDeg + dh * s;
    p.pitchDeg = lerp(from.pitchDeg, to.pitchDeg);
    return p;
}

}  // namespace terracast
