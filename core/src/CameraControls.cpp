#include <terracast/core/CameraControls.h>

#include <algorithm>
#include <cmath>

#include <glm/gtc/constants.hpp>

#include <terracast/core/HeightField.h>

namespace terracast {

namespace {

double radians(double deg) { return deg * glm::pi<double>() / 180.0; }

/// Rotates `v` by `angleRad` about the unit axis `axis` (Rodrigues).
glm::dvec3 rotate(glm::dvec3 v, glm::dvec3 axis, double angleRad) {
    const double c = std::cos(angleRad), s = std::sin(angleRad);
    return v * c + glm::cross(axis, v) * s + axis * glm::dot(axis, v) * (1.0 - c);
}

/// Applies one rotation about an axis through `pivot` to a camera's position and axes.
void rotateCamera(Camera& cam, glm::dvec3 pivot, glm::dvec3 axis, double angleRad) {
    cam.position = pivot + rotate(cam.position - pivot, axis, angleRad);
    cam.forward = rotate(cam.forward, axis, angleRad);
    cam.right = rotate(cam.right, axis, angleRad);
    cam.up = rotate(cam.up, axis, angleRad);
}

double pitchOf(const Camera& cam) {
    return std::asin(std::clamp(glm::normalize(cam.forward).z, -1.0, 1.0)) * 180.0 /
           glm::pi<double>();
}

/// The world-frame footprint of the grid: half its diagonal, metres.
double gridRadiusMeters(const Terrain& t) {
    const glm::dvec3 a = t.frame.worldFromGrid({0.0, 0.0, 0.0});
    const glm::dvec3 b =
        t.frame.worldFromGrid({double(t.heights.cellsX()), double(t.heights.cellsY()), 0.0});
    return 0.5 * glm::length(glm::dvec2(b.x - a.x, b.y - a.y));
}

/// The lowest and highest sample (not exaggerated); 0..0 for a grid without samples.
MinMax heightRange(const Terrain& t) {
    if (t.pyramid.levelCount() == 0 || t.pyramid.root().empty()) return {0.0f, 0.0f};
    return t.pyramid.root();
}

}  // namespace

CameraControls::CameraControls(const Terrain& terrain, const GeoReference& geo,
                               const GeodeticPose& home, double fovYDeg)
    : _terrain(terrain), _geo(geo), _home(home), _pose(home), _fovYDeg(fovYDeg) {
    // Far enough to see the whole dataset from any angle, near enough that the
    // terrain never shrinks to nothing (the same bound resolveCamera uses).
    _maxHeightMeters = std::max(1e4, 20.0 * gridRadiusMeters(terrain));
    clamp(_home);
    _pose = _home;
}

Camera CameraControls::camera(int width, int height) const {
    return cameraFromPose(_geo, _pose, _terrain.frame.exaggeration, _fovYDeg, width, height);
}

void CameraControls::setPose(const GeodeticPose& pose) {
    GeodeticPose p = pose;
    clamp(p);
    _pose = p;
}

void CameraControls::setFov(double fovYDeg) { _fovYDeg = std::clamp(fovYDeg, 5.0, 120.0); }

std::optional<double> CameraControls::groundBelow(glm::dvec2 worldXY) const {
    const glm::dvec3 g = _terrain.frame.gridFromWorld({worldXY.x, worldXY.y, 0.0});
    return surfaceHeight(_terrain.heights, g.x, g.y);
}

double CameraControls::heightAboveTerrainMeters() const {
    const glm::dvec3 world =
        _geo.worldFromLonLatHeight({_pose.lonDeg, _pose.latDeg, _pose.heightMeters});
    if (const auto ground = groundBelow({world.x, world.y})) return _pose.heightMeters - *ground;
    return _pose.heightMeters - heightRange(_terrain).min;
}

void CameraControls::clamp(GeodeticPose& p) const {
    if (!std::isfinite(p.headingDeg)) p.headingDeg = 0;
    p.headingDeg = std::fmod(p.headingDeg, 360.0);
    if (p.headingDeg < 0) p.headingDeg += 360.0;
    if (!std::isfinite(p.pitchDeg)) p.pitchDeg = -35;
    p.pitchDeg = std::clamp(p.pitchDeg, -kMaxPitchDeg, kMaxPitchDeg);
    if (!std::isfinite(p.rollDeg)) p.rollDeg = 0;
    const glm::dvec3 world = _geo.worldFromLonLatHeight({p.lonDeg, p.latDeg, p.heightMeters});
    if (const auto ground = groundBelow({world.x, world.y}))
        p.heightMeters = std::max(p.heightMeters, *ground + kClearanceMeters);
    p.heightMeters = std::min(p.heightMeters, heightRange(_terrain).max + _maxHeightMeters);
}

void CameraControls::setFromCamera(const Camera& cam) {
    GeodeticPose p = poseFromCamera(_geo, cam, _terrain.frame.exaggeration);
    if (!(std::isfinite(p.latDeg) && std::isfinite(p.lonDeg) && std::isfinite(p.heightMeters)))
        return;  // a motion that leaves the CRS's domain is ignored
    clamp(p);
    _pose = p;
}

void CameraControls::orbit(glm::dvec3 pivot, double dHeadingDeg, double dPitchDeg) {
    Camera cam = camera(2, 2);
    // Heading clockwise seen from above is a negative turn about +z.
    rotateCamera(cam, pivot, {0.0, 0.0, 1.0}, -radians(dHeadingDeg));
    const double pitch = pitchOf(cam);
    const double target = std::clamp(pitch + dPitchDeg, -kMaxPitchDeg, kMaxPitchDeg);
    const glm::dvec3 horizontalRight =
        glm::length(glm::dvec2(cam.right)) > 0.0
            ? glm::normalize(glm::dvec3(cam.right.x, cam.right.y, 0.0))
            : glm::dvec3(1.0, 0.0, 0.0);
    // Positive about the right axis tilts the forward vector up (right-handed).
    rotateCamera(cam, pivot, horizontalRight, radians(target - pitch));
    setFromCamera(cam);
}

void CameraControls::pan(glm::dvec3 anchor, const WorldRay& ray) {
    if (!(std::abs(ray.dir.z) > 1e-9)) return;
    const double t = (anchor.z - ray.origin.z) / ray.dir.z;
    if (!(t > 0.0) || !std::isfinite(t)) return;
    const glm::dvec3 under = ray.origin + t * ray.dir;
    Camera cam = camera(2, 2);
    const glm::dvec3 move(anchor.x - under.x, anchor.y - under.y, 0.0);
    // A pan that would throw the camera past the dataset's reach (a ray grazing
    // the horizon) is ignored rather than taken.
    if (glm::length(move) > 4.0 * _maxHeightMeters) return;
    cam.position += move;
    setFromCamera(cam);
}

void CameraControls::zoom(glm::dvec3 target, double factor) {
    if (!(factor > 0.0) || !std::isfinite(factor)) return;
    Camera cam = camera(2, 2);
    const glm::dvec3 offset = cam.position - target;
    const double distance = glm::length(offset);
    if (!(distance > 0.0)) return;
    const double scaled = std::max(1.0, distance * factor);
    cam.position = target + offset * (scaled / distance);
    setFromCamera(cam);
}

void CameraControls::look(double dHeadingDeg, double dPitchDeg) {
    GeodeticPose p = _pose;
    p.headingDeg += dHeadingDeg;
    p.pitchDeg += dPitchDeg;
    setPose(p);
}

void CameraControls::fly(glm::dvec3 axes, double seconds) {
    if (!(seconds > 0.0)) return;
    axes = glm::clamp(axes, glm::dvec3(-1.0), glm::dvec3(1.0));
    const double speed = std::max(10.0, heightAboveTerrainMeters());  // metres per second
    Camera cam = camera(2, 2);
    const glm::dvec3 forward = glm::normalize(cam.forward);
    const glm::dvec3 right = glm::normalize(cam.right);
    // Along the view as seen (the exaggerated frame); up in real metres.
    cam.position += (axes.x * forward + axes.y * right) * speed * seconds;
    cam.position.z += axes.z * speed * seconds * _terrain.frame.exaggeration;
    setFromCamera(cam);
}

}  // namespace terracast
