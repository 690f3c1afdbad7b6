#include <cmath>

#include <catch2/catch.hpp>

#include <terracast/core/Camera.h>

using namespace terracast;

namespace {

/// A GeoReference whose grid north is rotated from true north (like a UTM zone
/// away from its central meridian): world = R(angle) · (lon·s, lat·s).
class RotatedGeo final : public GeoReference {
  public:
    explicit RotatedGeo(double angleDeg) : _a(glm::radians(angleDeg)) {}
    glm::dvec3 worldFromLonLatHeight(glm::dvec3 p) const override {
        const double x = p.x * kScale, y = p.y * kScale;
        return {std::cos(_a) * x - std::sin(_a) * y, std::sin(_a) * x + std::cos(_a) * y, p.z};
    }
    glm::dvec3 lonLatHeightFromWorld(glm::dvec3 w) const override {
        const double x = std::cos(_a) * w.x + std::sin(_a) * w.y;
        const double y = -std::sin(_a) * w.x + std::cos(_a) * w.y;
        return {x / kScale, y / kScale, w.z};
    }
    static constexpr double kScale = 111000.0;

  private:
    double _a;
};

}  // namespace

TEST_CASE("Camera: heading 0 looks along true north, 90 east, pitch -90 down", "[camera]") {
    const RotatedGeo geo(2.5);  // 2.5° of grid convergence
    GeodeticPose pose{45.0, 7.0, 3000.0, 0.0, 0.0, 0.0};
    const Camera north = cameraFromPose(geo, pose, 1.0, 45.0, 640, 480);
    const glm::dvec3 trueNorth = glm::normalize(geo.worldFromLonLatHeight({7.0, 45.001, 3000.0}) -
                                                geo.worldFromLonLatHeight({7.0, 45.0, 3000.0}));
    REQUIRE(glm::dot(north.forward, trueNorth) == Approx(1.0).epsilon(1e-9));
    pose.headingDeg = 90.0;
    const Camera east = cameraFromPose(geo, pose, 1.0, 45.0, 640, 480);
    const glm::dvec3 trueEast = glm::normalize(geo.worldFromLonLatHeight({7.001, 45.0, 3000.0}) -
                                               geo.worldFromLonLatHeight({7.0, 45.0, 3000.0}));
    REQUIRE(glm::dot(east.forward, trueEast) == Approx(1.0).epsilon(1e-9));
    pose.pitchDeg = -90.0;
    const Camera down = cameraFromPose(geo, pose, 1.0, 45.0, 640, 480);
    REQUIRE(down.forward.z == Approx(-1.0));
    // Looking down with heading east, the top of the image points east.
    REQUIRE(glm::dot(down.up, trueEast) == Approx(1.0).epsilon(1e-9));
}

TEST_CASE("Camera: pose → camera → pose round trip", "[camera]") {
    const RotatedGeo geo(-1.7);
    for (double heading : {0.0, 33.0, 179.0, -120.0})
        for (double pitch : {-89.0, -35.0, 0.0, 20.0})
            for (double roll : {0.0, 12.0}) {
                const GeodeticPose in{-33.5, 146.2, 812.0, heading, pitch, roll};
                const Camera cam = cameraFromPose(geo, in, 2.0, 60.0, 100, 50);
                const GeodeticPose out = poseFromCamera(geo, cam, 2.0);
                REQUIRE(out.latDeg == Approx(in.latDeg).margin(1e-9));
                REQUIRE(out.lonDeg == Approx(in.lonDeg).margin(1e-9));
                REQUIRE(out.heightMeters == Approx(in.heightMeters).margin(1e-6));
                REQUIRE(out.headingDeg == Approx(in.headingDeg).margin(1e-6));
                REQUIRE(out.pitchDeg == Approx(in.pitchDeg).margin(1e-6));
                REQUIRE(out.rollDeg == Approx(in.rollDeg).margin(1e-6));
            }
}

TEST_CASE("Camera: primary rays pass through pixel centres with a vertical FOV", "[camera]") {
    Camera cam;
    cam.width = 4;
    cam.height = 2;
    cam.fovYDeg = 90.0;
    // The image plane at distance 1 spans y in [-1, 1] and x in [-2, 2] (aspect 2).
    const WorldRay topLeft = cam.primaryRay(0, 0);
    const glm::dvec3 expected = glm::normalize(glm::dvec3(-1.5, 1.0, 0.5));  // right, fwd, up
    REQUIRE(topLeft.dir.x == Approx(expected.x));
    REQUIRE(topLeft.dir.y == Approx(expected.y));
    REQUIRE(topLeft.dir.z == Approx(expected.z));
    const WorldRay bottomRight = cam.primaryRay(3, 1);
    REQUIRE(bottomRight.dir.x == Approx(-topLeft.dir.x));
    REQUIRE(bottomRight.dir.z == Approx(-topLeft.dir.z));
}

TEST_CASE("Camera: an orbit viewpoint looks at its focus from its range", "[camera]") {
    const RotatedGeo geo(0.8);
    OrbitPose orbit;
    orbit.latDeg = 46.85;
    orbit.lonDeg = -121.76;
    orbit.rangeMeters = 5000.0;
    orbit.headingDeg = 30.0;
    orbit.pitchDeg = -40.0;
    const GeodeticPose pose = poseFromOrbit(geo, orbit, 4000.0, 1.0);
    const Camera cam = cameraFromPose(geo, pose, 1.0, 45.0, 64, 64);
    const glm::dvec3 focus = geo.worldFromLonLatHeight({orbit.lonDeg, orbit.latDeg, 4000.0});
    REQUIRE(glm::length(focus - cam.position) == Approx(5000.0).epsilon(1e-9));
    REQUIRE(glm::dot(glm::normalize(focus - cam.position), cam.forward) ==
            Approx(1.0).epsilon(1e-12));
    REQUIRE(pose.pitchDeg == Approx(-40.0).margin(1e-6));
}
