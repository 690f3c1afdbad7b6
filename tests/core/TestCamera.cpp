#include <cmath>

#include <catch2/catch.hpp>

#include <terracast/core/Camera.h>
#include <terracast/core/GridGeography.h>
#include <terracast/core/Wgs84.h>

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

World flatWorld(const GeoReference& geo, double exaggeration) {
    GridFrame frame;
    frame.exaggeration = exaggeration;
    return World::flat(geo, frame);
}

}  // namespace

TEST_CASE("Camera: heading 0 looks along true north, 90 east, pitch -90 down", "[camera]") {
    const RotatedGeo geo(2.5);  // 2.5° of grid convergence
    const World world = flatWorld(geo, 1.0);
    GeodeticPose pose{45.0, 7.0, 3000.0, 0.0, 0.0, 0.0};
    const Camera north = cameraFromPose(world, pose, 45.0, 640, 480);
    const glm::dvec3 trueNorth = glm::normalize(geo.worldFromLonLatHeight({7.0, 45.001, 3000.0}) -
                                                geo.worldFromLonLatHeight({7.0, 45.0, 3000.0}));
    REQUIRE(glm::dot(north.forward, trueNorth) == Approx(1.0).epsilon(1e-9));
    pose.headingDeg = 90.0;
    const Camera east = cameraFromPose(world, pose, 45.0, 640, 480);
    const glm::dvec3 trueEast = glm::normalize(geo.worldFromLonLatHeight({7.001, 45.0, 3000.0}) -
                                               geo.worldFromLonLatHeight({7.0, 45.0, 3000.0}));
    REQUIRE(glm::dot(east.forward, trueEast) == Approx(1.0).epsilon(1e-9));
    pose.pitchDeg = -90.0;
    const Camera down = cameraFromPose(world, pose, 45.0, 640, 480);
    REQUIRE(down.forward.z == Approx(-1.0));
    // Looking down with heading east, the top of the image points east.
    REQUIRE(glm::dot(down.up, trueEast) == Approx(1.0).epsilon(1e-9));
}

TEST_CASE("Camera: pose → camera → pose round trip", "[camera]") {
    const RotatedGeo geo(-1.7);
    const World world = flatWorld(geo, 2.0);
    for (double heading : {0.0, 33.0, 179.0, -120.0})
        for (double pitch : {-89.0, -35.0, 0.0, 20.0})
            for (double roll : {0.0, 12.0}) {
                const GeodeticPose in{-33.5, 146.2, 812.0, heading, pitch, roll};
                const Camera cam = cameraFromPose(world, in, 60.0, 100, 50);
                const GeodeticPose out = poseFromCamera(world, cam);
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
    const World world = flatWorld(geo, 1.0);
    OrbitPose orbit;
    orbit.latDeg = 46.85;
    orbit.lonDeg = -121.76;
    orbit.rangeMeters = 5000.0;
    orbit.headingDeg = 30.0;
    orbit.pitchDeg = -40.0;
    const GeodeticPose pose = poseFromOrbit(world, orbit, 4000.0);
    const Camera cam = cameraFromPose(world, pose, 45.0, 64, 64);
    const glm::dvec3 focus = geo.worldFromLonLatHeight({orbit.lonDeg, orbit.latDeg, 4000.0});
    REQUIRE(glm::length(focus - cam.position) == Approx(5000.0).epsilon(1e-9));
    REQUIRE(glm::dot(glm::normalize(focus - cam.position), cam.forward) ==
            Approx(1.0).epsilon(1e-12));
    REQUIRE(pose.pitchDeg == Approx(-40.0).margin(1e-6));
}

TEST_CASE("Camera: on the round Earth heading and pitch are those of the WGS84 east-north-up frame",
          "[camera][round]") {
    // A lon/lat grid over the Alps; the camera's frame comes from the ellipsoid
    // normal at its position, independently of the grid.
    const LonLatGridGeography geography({6.0, 0.001, 47.0, -0.001}, 1001);
    const auto globe = Globe::create(geography, 1001, 1001);
    const PlainGeoReference geo(1.0, 1.0, true);
    const World world = World::round(geo, *globe, GridFrame{});
    for (const double lat : {45.8, -60.0, 89.9})
        for (const double heading : {0.0, 90.0, 217.0})
            for (const double pitch : {-90.0, -20.0, 0.0, 35.0}) {
                const GeodeticPose in{lat, 6.86, 4810.0, heading, pitch, 7.0};
                const Camera cam = cameraFromPose(world, in, 50.0, 64, 48);
                // Position: GeographicLib's ECEF of the pose.
                const glm::dvec3 ecef = wgs84::ecefFromLonLatHeight({6.86, lat, 4810.0});
                REQUIRE(glm::length(cam.position - ecef) < 1e-6);
                // Forward: from the local east, north and up (the ellipsoid normal).
                const wgs84::Enu enu = wgs84::enuAt(6.86, lat);
                const double h = glm::radians(heading), p = glm::radians(pitch);
                const glm::dvec3 expected =
                    std::cos(p) * (std::cos(h) * enu.north + std::sin(h) * enu.east) +
                    std::sin(p) * enu.up;
                REQUIRE(glm::length(cam.forward - expected) < 1e-12);
                const GeodeticPose out = poseFromCamera(world, cam);
                REQUIRE(out.latDeg == Approx(lat).margin(1e-9));
                REQUIRE(out.heightMeters == Approx(4810.0).margin(1e-6));
                REQUIRE(out.pitchDeg == Approx(pitch).margin(1e-6));
                // Straight down, heading and roll turn the same way: not separable.
                if (std::abs(pitch) < 90.0) {
                    REQUIRE(out.rollDeg == Approx(7.0).margin(1e-6));
                    REQUIRE(out.headingDeg ==
                            Approx(heading > 180.0 ? heading - 360.0 : heading).margin(1e-6));
                }
            }
}

TEST_CASE("Camera: a round-Earth orbit looks at its focus from its range, pitch at the focus",
          "[camera][round]") {
    const LonLatGridGeography geography({6.0, 0.001, 47.0, -0.001}, 1001);
    const auto globe = Globe::create(geography, 1001, 1001);
    const PlainGeoReference geo(1.0, 1.0, true);
    for (const double range : {5000.0, 400e3}) {
        GridFrame frame;
        frame.exaggeration = 2.0;
        const World world = World::round(geo, *globe, frame);
        OrbitPose orbit;
        orbit.latDeg = 46.5;
        orbit.lonDeg = 6.5;
        orbit.rangeMeters = range;
        orbit.headingDeg = 30.0;
        orbit.pitchDeg = -40.0;
        const GeodeticPose pose = poseFromOrbit(world, orbit, 2000.0);
        const Camera cam = cameraFromPose(world, pose, 45.0, 64, 64);
        const glm::dvec3 focus = wgs84::ecefFromLonLatHeight({6.5, 46.5, 2000.0 * 2.0});
        REQUIRE(glm::length(focus - cam.position) == Approx(range).epsilon(1e-9));
        REQUIRE(glm::dot(glm::normalize(focus - cam.position), cam.forward) ==
                Approx(1.0).epsilon(1e-12));
        // Seen from the focus the camera is 40° up; at the camera the focus lies below
        // its own horizon by 40° plus the angle between the two verticals.
        const double between = glm::degrees(std::acos(
            glm::dot(wgs84::normalAt(6.5, 46.5), wgs84::normalAt(pose.lonDeg, pose.latDeg))));
        REQUIRE(pose.pitchDeg == Approx(-40.0 - between).margin(1e-6));
    }
}
