#pragma once
// What the sight lines (Visibility.cpp) and the viewshed's filter (Viewshed.cpp)
// share: the round Earth's sight line as a curve, and where a visibility test stops.
// Internal to core.

#include <glm/glm.hpp>

#include <terracast/core/EarthRays.h>
#include <terracast/core/Visibility.h>

namespace terracast::detail {

/// The round Earth's sight line from `origin` to `to` as a curve with depth 0 at A
/// and 1 at B, dirLength its length: the chord, or with refraction the arc through
/// A and B of curvature κ = k cos(e) / R. The arc leaves A tilted up from the chord
/// by half the angle it turns through, and its "down" turns with it (CurvedRay
/// needs it across the tangent).
CurvedRay sightArc(const SightOrigin& origin, glm::dvec3 to);

/// The fraction of a sight line of `lengthMeters` where its visibility test stops:
/// the end's last 1e-6 of the length, and 1 cm (Visibility.h).
double endFractionOf(double lengthMeters);

}  // namespace terracast::detail
