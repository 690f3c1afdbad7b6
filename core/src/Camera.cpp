#include <terracast/core/Camera.h>

#include <cmath>

#include <glm/gtc/constants.hpp>

namespace terracast {

namespace {
double radians(double deg) { return deg * glm::pi<double>() / 180.0; }
double degrees(double rad) { return rad * 180.0 / glm::pi<double>(); }
}  // namespace

double Camera::tanHalfFovY() const { return std::tan(radians(fovYDeg) * 0.5); }

glm::dvec3 Camera::dirThrough(double px, double py) const {
    const double tanY = tanHalfFovY();
    return dirThrough(px, py, tanY * aspect(), tanY);
}

WorldRay Camera::primaryRay(int x, int y) const {
    return {position, glm::normalize(dirThrough(double(x) + 0.5, double(y) + 0.5))};
}

LocalAxes localAxesAt(const GeoReference& geo, glm::dvec3 lonLatHeight) {
    if (!geo.isGeographic()) return {{0.0, 1.0, 0.0}, {1.0, 0.0, 0.0}};
    // True north is the world direction of a small step in latitude; this is where
    // the grid convergence of a projected CRS enters.
    const double step = lonLatHeight.y > 89.0 ? -1e-5 : 1e-5;
    const glm::dvec3 a = geo.worldFromLonLatHeight(lonLatHeight);
    const glm::dvec3 b =
        geo.worldFromLonLatHeight({lonLatHeight.x, lonLatHeight.y + step, lonLatHeight.z});
    glm::dvec2 n(b.x - a.x, b.y - a.y);
    if (step < 0) n = -n;
    const double len = glm::length(n);
    if (!(len > 0.0)) return {{0.0, 1.0, 0.0}, {1.0, 0.0, 0.0}};
    n /= len;
    return {{n.x, n.y, 0.0}, {n.y, -n.x, 0.0}};
}

glm::dvec3 directionFromHeadingPitch(const LocalAxes& axes, double headingDeg, double pitchDeg) {
    const double h = radians(headingDeg), p = radians(pitchDeg);
    const glm::dvec3 horizontal = std::cos(h) * axes.north + std::sin(h) * axes.east;
    return glm::normalize(std::cos(p) * horizontal + std::sin(p) * glm::dvec3(0.0, 0.0, 1.0));
}

Camera cameraFromPose(const GeoReference& geo, const GeodeticPose& pose, double exaggeration,
                      double fovYDeg, int width, int height) {
    const glm::dvec3 llh(pose.lonDeg, pose.latDeg, pose.heightMeters);
    const LocalAxes axes = localAxesAt(geo, llh);
    Camera cam;
    cam.position = geo.worldFromLonLatHeight(llh);
    cam.position.z *= exaggeration;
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

GeodeticPose poseFromOrbit(const GeoReference& geo, const OrbitPose& orbit,
                           double focusHeightMeters, double exaggeration) {
    const glm::dvec3 focusLlh(orbit.lonDeg, orbit.latDeg, focusHeightMeters);
    glm::dvec3 focus = geo.worldFromLonLatHeight(focusLlh);
    focus.z *= exaggeration;
    const glm::dvec3 dir =
        directionFromHeadingPitch(localAxesAt(geo, focusLlh), orbit.headingDeg, orbit.pitchDeg);
    glm::dvec3 eye = focus - dir * orbit.rangeMeters;
    eye.z /= exaggeration;
    const glm::dvec3 eyeLlh = geo.lonLatHeightFromWorld(eye);
    // Heading at the eye: the convergence there differs slightly from the focus.
    const LocalAxes axes = localAxesAt(geo, eyeLlh);
    GeodeticPose pose;
    pose.lonDeg = eyeLlh.x;
    pose.latDeg = eyeLlh.y;
    pose.heightMeters = eyeLlh.z;
    pose.headingDeg = degrees(std::atan2(glm::dot(dir, axes.east), glm::dot(dir, axes.north)));
    pose.pitchDeg = degrees(std::asin(glm::clamp(dir.z, -1.0, 1.0)));
    return pose;
}

GeodeticPose poseFromCamera(const GeoReference& geo, const Camera& camera, double exaggeration) {
    glm::dvec3 p = camera.position;
    p.z /= exaggeration;
    const glm::dvec3 llh = geo.lonLatHeightFromWorld(p);
    const LocalAxes axes = localAxesAt(geo, llh);
    const glm::dvec3 f = glm::normalize(camera.forward);
    GeodeticPose pose;
    pose.lonDeg = llh.x;
    pose.latDeg = llh.y;
    pose.heightMeters = llh.z;
    pose.pitchDeg = degrees(std::asin(glm::clamp(f.z, -1.0, 1.0)));
    const bool vertical = std::abs(f.z) > 0.999999;
    // Looking straight up or down, the heading is the one of the image's "up" side.
    const glm::dvec3 h = vertical ? (f.z < 0 ? camera.up : -camera.up) : f;
    pose.headingDeg = degrees(std::atan2(glm::dot(h, axes.east), glm::dot(h, axes.north)));
    const double hr = radians(pose.headingDeg);
    const glm::dvec3 right0 = std::cos(hr) * axes.east - std::sin(hr) * axes.north;
    const glm::dvec3 up0 = glm::normalize(glm::cross(right0, f));
    pose.rollDeg =
        degrees(std::atan2(-glm::dot(camera.right, up0), glm::dot(camera.right, right0)));
    return pose;
}

}  // namespace terracast
