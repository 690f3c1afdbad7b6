#pragma once
// Degrees and radians, defined once: every conversion in terracast rounds the same
// way (deg · π / 180), so a pose converted in two places gives the same bits.

#include <glm/gtc/constants.hpp>

namespace terracast {

/// Radians of `deg` degrees.
inline double radians(double deg) { return deg * glm::pi<double>() / 180.0; }

/// Degrees of `rad` radians.
inline double degrees(double rad) { return rad * 180.0 / glm::pi<double>(); }

}  // namespace terracast
