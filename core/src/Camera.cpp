#include <terracast/core/Camera.h>

#include <cmath>

#include <terracast/core/Angles.h>

namespace terracast {

double Camera::tanHalfFovY() const { return std::tan(radians(fovYDeg) * 0.5); }

glm::dvec3 Camera::dirThrough(double px, double py) const {
    const double tanY = tanHalfFovY();
    return dirThrough(px, py, tanY * aspect(), tanY);
}

WorldRay Camera::primaryRay(int x, int y) const {
    return {position, glm::normalize(dirThrough(double(x) + 0.5, double(y) + 0.5))};
}

glm::dvec3 directionFromHeadingPitch(const LocalAxes& axes, double headingDeg, double pitchDeg) {
    const double h = radians(headingDeg), p = radians(pitchDeg);
    const glm::dvec3 horizontal = std::cos(h) * axes.north + std::sin(h) * axes.east;
    return glm::normalize(std::cos(p) * horizontal + std::sin(p) * axes.up);
}

Camera cameraFromPose(const World& world, const GeodeticPose& pose, double fovYDeg, int width,
                      int height) {
    const glm::dvec3 llh(pose.lonDeg, pose.latDeg, pose.heightMeters);
    const LocalAxes axes = world.axesAt(llh);
    Camera cam;
    cam.position = world.worldFromLonLatHeight(llh);
    cam.forward = directionFromHeadingPitch(axes, pose.headingDeg, pose.pitchDeg);
    const double h = radians(pose.headingDeg);
    // Right of the heading; well defined even looking straight up or down.
    const glm::dvec3 right = std::cos(h) * axes.east - std::sin(h) * axes.north;
    const glm::dvec3 up = glm::normalize(glm::cross(right, cam.forward));
    const double r = radians(pose.rollDeg);
    cam.right = std::cos(r) * right - std::sin(r) * up;
    cam.up = std::sin(r) * right + std::cos(r) * up;
    cam.fovYDeg = fovYDeg;
    cam.width = width;
    cam.height = height;
    return cam;
}

GeodeticPose poseFromOrbit(const World& world, const OrbitPose& orbit, double focusHeightMeters) {
    const glm::dvec3 focusLlh(orbit.lonDeg, orbit.latDeg, focusHeightMeters);
    const glm::dvec3 focus = world.worldFromLonLatHeight(focusLlh);
    const glm::dvec3 dir =
        directionFromHeadingPitch(world.axesAt(focusLlh), orbit.headingDeg, orbit.pitchDeg);
    const glm::dvec3 eyeLlh = world.lonLatHeightFromWorld(focus - dir * orbit.rangeMeters);
    // Heading and pitch at the eye: its local frame differs slightly from the focus's
    // (grid convergence; on the round Earth, the curvature between them).
    const LocalAxes axes = world.axesAt(eyeLlh);
    GeodeticPose pose;
    pose.lonDeg = eyeLlh.x;
    pose.latDeg = eyeLlh.y;
    pose.heightMeters = eyeLlh.z;
    pose.headingDeg = degrees(std::atan2(glm::dot(dir, axes.east), glm::dot(dir, axes.north)));
    pose.pitchDeg = degrees(std::asin(glm::clamp(glm::dot(dir, axes.up), -1.0, 1.0)));
    return pose;
}

GeodeticPose poseFromCamera(const World& world, const Camera& camera) {
    const glm::dvec3 llh = world.lonLatHeightFromWorld(camera.position);
    const LocalAxes axes = world.axesAt(llh);
    const glm::dvec3 f = glm::normalize(camera.forward);
    const double fUp = glm::dot(f, axes.up);
    GeodeticPose pose;
    pose.lonDeg = llh.x;
    pose.latDeg = llh.y;
    pose.heightMeters = llh.z;
    pose.pitchDeg = degrees(std::asin(glm::clamp(fUp, -1.0, 1.0)));
    const bool vertical = std::abs(fUp) > 0.999999;
    // Looking straight up or down, the heading is the one of the image's "up" side.
    const glm::dvec3 h = vertical ? (fUp < 0 ? camera.up : -camera.up) : f;
    pose.headingDeg = degrees(std::atan2(glm::dot(h, axes.east), glm::dot(h, axes.north)));
    const double hr = radians(pose.headingDeg);
    const glm::dvec3 right0 = std::cos(hr) * axes.east - std::sin(hr) * axes.north;
    const glm::dvec3 up0 = glm::normalize(glm::cross(right0, f));
    pose.rollDeg =
        degrees(std::atan2(-glm::dot(camera.right, up0), glm::dot(camera.right, right0)));
    return pose;
}

}  // namespace terracast
