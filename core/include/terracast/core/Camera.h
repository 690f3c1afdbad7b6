#pragma once

#include <optional>
#include <string>

#include <glm/glm.hpp>

#include <terracast/core/World.h>

namespace terracast {

/// A ray in the world frame: origin in metres, unit direction; distances t in metres.
struct WorldRay {
    glm::dvec3 origin;
    glm::dvec3 dir;
};

/// A pinhole camera in the world frame (World.h: the flat map frame or ECEF, heights
/// exaggerated), the one both the CPU ray caster and the GPU box pass use.
///
/// Pixel (x, y) has its origin at the top-left; its primary ray passes through the
/// pixel centre (x + ½, y + ½). The field of view is vertical.
struct Camera {
    glm::dvec3 position{0.0};  ///< world metres
    glm::dvec3 forward{0.0, 1.0, 0.0};
    glm::dvec3 right{1.0, 0.0, 0.0};
    glm::dvec3 up{0.0, 0.0, 1.0};
    double fovYDeg = 45.0;
    int width = 1280;
    int height = 720;

    double tanHalfFovY() const;
    double aspect() const { return double(width) / double(height); }
    /// Unnormalised direction through image-plane point (px, py) in pixels.
    glm::dvec3 dirThrough(double px, double py) const;
    /// dirThrough with the field-of-view tangents given (tanY = tanHalfFovY(),
    /// tanX = tanY · aspect()), for loops over many pixels; the same arithmetic.
    glm::dvec3 dirThrough(double px, double py, double tanX, double tanY) const {
        const double sx = (2.0 * px / double(width) - 1.0) * tanX;
        const double sy = (1.0 - 2.0 * py / double(height)) * tanY;
        return forward + sx * right + sy * up;
    }
    /// The primary ray of pixel (x, y), through its centre; unit direction.
    WorldRay primaryRay(int x, int y) const;
};

/// A geodetic camera pose (DESIGN.md): position and orientation.
struct GeodeticPose {
    double latDeg = 0;
    double lonDeg = 0;
    double heightMeters = 0;  ///< in the DEM's height reference, not exaggerated
    double headingDeg = 0;    ///< clockwise from true north
    double pitchDeg = 0;      ///< 0 level, -90 straight down
    double rollDeg = 0;       ///< clockwise as seen from behind the camera
};

/// An orbit viewpoint (as in Cesium / osgEarth): looking at a focus point from
/// `rangeMeters` away, with the given heading and pitch (pitch < 0 looks down).
struct OrbitPose {
    double latDeg = 0;
    double lonDeg = 0;
    std::optional<double> heightMeters;  ///< focus height; default: the terrain there
    double rangeMeters = 1000;
    double headingDeg = 0;
    double pitchDeg = -35;
};

/// World direction for a heading/pitch in a local frame (unit vector).
glm::dvec3 directionFromHeadingPitch(const LocalAxes& axes, double headingDeg, double pitchDeg);

/// Builds the camera for a geodetic pose: heading from true north and pitch from the
/// local horizontal at the camera's position (on the round Earth: its east-north-up
/// frame on WGS84).
Camera cameraFromPose(const World& world, const GeodeticPose& pose, double fovYDeg, int width,
                      int height);

/// Converts an orbit viewpoint (focus height resolved) to a geodetic pose: the
/// camera `rangeMeters` (in the exaggerated world) from the focus, looking at it
/// with the heading and pitch of the focus's local frame.
GeodeticPose poseFromOrbit(const World& world, const OrbitPose& orbit, double focusHeightMeters);

/// The geodetic pose of a camera (inverse of cameraFromPose, up to float rounding).
GeodeticPose poseFromCamera(const World& world, const Camera& camera);

}  // namespace terracast
