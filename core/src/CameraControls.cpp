#include <terracast/core/CameraControls.h>

#include <algorithm>
#include <cmath>

#include <terracast/core/Angles.h>
#include <terracast/core/HeightField.h>

namespace terracast {

namespace {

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

double pitchOf(const Camera& cam, glm::dvec3 up) {
    return std::asin(std::clamp(glm::dot(glm::normalize(cam.forward), up), -1.0, 1.0)) * 180.0 /
           glm::pi<double>();
}

/// `v` without its part along the unit vector `up`.
glm::dvec3 horizontalPart(glm::dvec3 v, glm::dvec3 up) { return v - glm::dot(v, up) * up; }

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

CameraControls::CameraControls(const Terrain& terrain, const World& world, const GeodeticPose& home,
                               double fovYDeg)
    : _terrain(terrain), _world(world), _home(home), _pose(home), _fovYDeg(fovYDeg) {
    // Far enough to see the whole dataset from any angle, near enough that the
    // terrain never shrinks to nothing (the same bound resolveCamera uses).
    _maxHeightMeters = std::max(1e4, 20.0 * gridRadiusMeters(terrain));
    clamp(_home);
    _pose = _home;
}

Camera CameraControls::camera(int width, int height) const {
    return cameraFromPose(_world, _pose, _fovYDeg, width, height);
}

void CameraControls::setPose(const GeodeticPose& pose) {
    GeodeticPose p = pose;
    clamp(p);
    _pose = p;
}

void CameraControls::setFov(double fovYDeg) { _fovYDeg = std::clamp(fovYDeg, 5.0, 120.0); }

std::optional<double> CameraControls::groundBelow(double lonDeg, double latDeg) const {
    const glm::dvec3 g = _world.gridFromWorld(_world.worldFromLonLatHeight({lonDeg, latDeg, 0.0}));
    return surfaceHeight(_terrain.heights, g.x, g.y);
}

double CameraControls::heightAboveTerrainMeters() const {
    if (const auto ground = groundBelow(_pose.lonDeg, _pose.latDeg))
        return _pose.heightMeters - *ground;
    return _pose.heightMeters - heightRange(_terrain).min;
}

void CameraControls::clamp(GeodeticPose& p) const {
    if (!std::isfinite(p.headingDeg)) p.headingDeg = 0;
    p.headingDeg = std::fmod(p.headingDeg, 360.0);
    if (p.headingDeg < 0) p.headingDeg += 360.0;
    // -1e-14 + 360 rounds to 360: keep [0, 360) so that clamping is idempotent.
    if (p.headingDeg >= 360.0) p.headingDeg = 0.0;
    if (!std::isfinite(p.pitchDeg)) p.pitchDeg = -35;
    p.pitchDeg = std::clamp(p.pitchDeg, -kMaxPitchDeg, kMaxPitchDeg);
    if (!std::isfinite(p.rollDeg)) p.rollDeg = 0;
    if (const auto ground = groundBelow(p.lonDeg, p.latDeg))
        p.heightMeters = std::max(p.heightMeters, *ground + kClearanceMeters);
    p.heightMeters = std::min(p.heightMeters, heightRange(_terrain).max + _maxHeightMeters);
}

void CameraControls::setFromCamera(const Camera& cam) {
    GeodeticPose p = poseFromCamera(_world, cam);
    if (!(std::isfinite(p.latDeg) && std::isfinite(p.lonDeg) && std::isfinite(p.heightMeters)))
        return;  // a motion that leaves the CRS's domain is ignored
    clamp(p);
    _pose = p;
}

void CameraControls::orbit(glm::dvec3 pivot, double dHeadingDeg, double dPitchDeg) {
    Camera cam = camera(2, 2);
    // Heading clockwise seen from above is a negative turn about the pivot's up.
    rotateCamera(cam, pivot, _world.upAt(pivot), -radians(dHeadingDeg));
    const glm::dvec3 up = _world.upAt(cam.position);
    const double pitch = pitchOf(cam, up);
    const double target = std::clamp(pitch + dPitchDeg, -kMaxPitchDeg, kMaxPitchDeg);
    const glm::dvec3 right = horizontalPart(cam.right, up);
    const glm::dvec3 horizontalRight = glm::length(right) > 0.0
                                           ? glm::normalize(right)
                                           : glm::normalize(horizontalPart({1.0, 0.0, 0.0}, up));
    // Positive about the right axis tilts the forward vector up (right-handed).
    rotateCamera(cam, pivot, horizontalRight, radians(target - pitch));
    setFromCamera(cam);
}

void CameraControls::pan(glm::dvec3 anchor, const WorldRay& ray) {
    const glm::dvec3 up = _world.upAt(anchor);
    const double along = glm::dot(ray.dir, up);
    if (!(std::abs(along) > 1e-9)) return;
    const double t = glm::dot(anchor - ray.origin, up) / along;
    if (!(t > 0.0) || !std::isfinite(t)) return;
    const glm::dvec3 under = ray.origin + t * ray.dir;
    Camera cam = camera(2, 2);
    const glm::dvec3 move = horizontalPart(anchor - under, up);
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
    const glm::dvec3 up = _world.upAt(cam.position);
    cam.position += (axes.x * forward + axes.y * right) * speed * seconds;
    cam.position += up * (axes.z * speed * seconds * _world.exaggeration());
    setFromCamera(cam);
}

}  // namespace terracast
