#include <cmath>

#include <catch2/catch.hpp>

#include <terracast/core/CameraControls.h>
#include <terracast/core/HeightField.h>
#include <terracast/core/Picking.h>

#include "TerrainFixtures.h"

using namespace terracast;
using terracast::test::makeRandomTerrain;

namespace {

constexpr int kW = 320, kH = 180;

/// Over a 128² random terrain (120 m cells), south of its centre, looking
/// north and down: the centre of the image sees terrain.
GeodeticPose startPose(const Terrain& terrain) {
    const double top = terrain.pyramid.root().max;
    // PlainGeoReference: "lat" is world y, "lon" world x.
    return GeodeticPose{-900.0, 100.0, top + 600.0, 10.0, -30.0, 0.0};
}

double surfaceUnderCamera(const Terrain& t, const GeoReference& geo, const GeodeticPose& p) {
    const glm::dvec3 w = geo.worldFromLonLatHeight({p.lonDeg, p.latDeg, p.heightMeters});
    const glm::dvec3 g = t.frame.gridFromWorld(w);
    return surfaceHeight(t.heights, g.x, g.y).value_or(NAN);
}

glm::dvec3 exaggeratedWorld(const Terrain& t, const SurfacePoint& s) {
    return {s.world.x, s.world.y, s.world.z * t.frame.exaggeration};
}

}  // namespace

TEST_CASE("CameraControls: orbit keeps the pivot at its image point and turns the heading",
          "[controls]") {
    for (const double exaggeration : {1.0, 3.0}) {
        auto owned = makeRandomTerrain(128, 128, 5, 0.0, 2, 120.0);
        owned.frame.exaggeration = exaggeration;
        const Terrain terrain = owned.terrain();
        const PlainGeoReference geo;
        CameraControls controls(terrain, geo, startPose(terrain), 50.0);
        const auto pivot =
            pickImagePoint(terrain, geo, controls.camera(kW, kH), 0.6 * kW, 0.55 * kH);
        REQUIRE(pivot);
        const glm::dvec3 p = exaggeratedWorld(terrain, *pivot);
        const double heading0 = controls.pose().headingDeg;
        const double pitch0 = controls.pose().pitchDeg;
        controls.orbit(p, 25.0, -10.0);
        const auto image = imagePointFromWorld(controls.camera(kW, kH), p);
        REQUIRE(image);
        CHECK(image->x == Approx(0.6 * kW).margin(1e-6));
        CHECK(image->y == Approx(0.55 * kH).margin(1e-6));
        CHECK(controls.pose().headingDeg == Approx(heading0 + 25.0).margin(1e-9));
        CHECK(controls.pose().pitchDeg == Approx(pitch0 - 10.0).margin(1e-9));
        CHECK(controls.pose().rollDeg == Approx(0.0).margin(1e-9));
        // The distance to the pivot is unchanged: a rigid rotation about it.
        const Camera before = cameraFromPose(geo, startPose(terrain), exaggeration, 50.0, kW, kH);
        CHECK(glm::length(controls.camera(kW, kH).position - p) ==
              Approx(glm::length(before.position - p)).epsilon(1e-12));
    }
}

TEST_CASE("CameraControls: pitch stays within limits however far the orbit goes", "[controls]") {
    auto owned = makeRandomTerrain(128, 128, 6, 0.0, 2, 120.0);
    const Terrain terrain = owned.terrain();
    const PlainGeoReference geo;
    CameraControls controls(terrain, geo, startPose(terrain), 50.0);
    const auto pivot = pickImagePoint(terrain, geo, controls.camera(kW, kH), kW / 2.0, kH / 2.0);
    REQUIRE(pivot);
    for (int k = 0; k < 20; ++k) controls.orbit(exaggeratedWorld(terrain, *pivot), 0.0, -30.0);
    CHECK(controls.pose().pitchDeg == Approx(-CameraControls::kMaxPitchDeg).margin(1e-6));
    for (int k = 0; k < 40; ++k) controls.orbit(exaggeratedWorld(terrain, *pivot), 7.0, 30.0);
    CHECK(controls.pose().pitchDeg <= CameraControls::kMaxPitchDeg + 1e-9);
    CHECK(controls.pose().heightMeters >= surfaceUnderCamera(terrain, geo, controls.pose()) +
                                              CameraControls::kClearanceMeters - 1e-6);
}

TEST_CASE("CameraControls: zoom moves towards the target, which keeps its image point",
          "[controls]") {
    auto owned = makeRandomTerrain(128, 128, 7, 0.0, 2, 120.0);
    owned.frame.exaggeration = 2.0;
    const Terrain terrain = owned.terrain();
    const PlainGeoReference geo;
    CameraControls controls(terrain, geo, startPose(terrain), 50.0);
    const Camera before = controls.camera(kW, kH);
    const auto hit = pickImagePoint(terrain, geo, before, 0.3 * kW, 0.6 * kH);
    REQUIRE(hit);
    const glm::dvec3 target = exaggeratedWorld(terrain, *hit);
    const double d0 = glm::length(before.position - target);
    controls.zoom(target, 0.5);
    const Camera after = controls.camera(kW, kH);
    CHECK(glm::length(after.position - target) == Approx(0.5 * d0).epsilon(1e-9));
    const auto image = imagePointFromWorld(after, target);
    REQUIRE(image);
    CHECK(image->x == Approx(0.3 * kW).margin(1e-6));
    CHECK(image->y == Approx(0.6 * kH).margin(1e-6));
    // Zooming in without end stops at 1 m from the target, above the surface.
    for (int k = 0; k < 100; ++k) controls.zoom(target, 0.5);
    CHECK(controls.pose().heightMeters >= surfaceUnderCamera(terrain, geo, controls.pose()) +
                                              CameraControls::kClearanceMeters - 1e-6);
}

TEST_CASE("CameraControls: grab-pan puts the grabbed point under the cursor", "[controls]") {
    auto owned = makeRandomTerrain(128, 128, 8, 0.0, 2, 120.0);
    const Terrain terrain = owned.terrain();
    const PlainGeoReference geo;
    CameraControls controls(terrain, geo, startPose(terrain), 50.0);
    const auto grabbed = pickImagePoint(terrain, geo, controls.camera(kW, kH), 100.0, 100.0);
    REQUIRE(grabbed);
    const glm::dvec3 anchor = exaggeratedWorld(terrain, *grabbed);
    const double height0 = controls.pose().heightMeters;
    const Camera cam = controls.camera(kW, kH);
    const WorldRay cursor{cam.position, glm::normalize(cam.dirThrough(180.0, 120.0))};
    controls.pan(anchor, cursor);
    const auto image = imagePointFromWorld(controls.camera(kW, kH), anchor);
    REQUIRE(image);
    CHECK(image->x == Approx(180.0).margin(1e-6));
    CHECK(image->y == Approx(120.0).margin(1e-6));
    CHECK(controls.pose().heightMeters == Approx(height0).margin(1e-9));  // horizontal
    // A ray that points above the horizon does not meet the plane: no move.
    const GeodeticPose p = controls.pose();
    controls.pan(anchor, WorldRay{cam.position, {0.0, 0.6, 0.8}});
    CHECK(controls.pose().latDeg == p.latDeg);
    CHECK(controls.pose().lonDeg == p.lonDeg);
}

TEST_CASE("CameraControls: no motion puts the camera below the terrain", "[controls]") {
    auto owned = makeRandomTerrain(128, 128, 9, 0.0, 2, 120.0);
    owned.frame.exaggeration = 4.0;
    const Terrain terrain = owned.terrain();
    const PlainGeoReference geo;
    CameraControls controls(terrain, geo, startPose(terrain), 50.0);
    auto above = [&] {
        const double ground = surfaceUnderCamera(terrain, geo, controls.pose());
        return std::isnan(ground) ||
               controls.pose().heightMeters >= ground + CameraControls::kClearanceMeters - 1e-6;
    };
    // A dive: straight down and forward for a long time.
    controls.look(0.0, -40.0);
    for (int k = 0; k < 200; ++k) {
        controls.fly({1.0, 0.3, -1.0}, 0.1);
        REQUIRE(above());
    }
    // A pose set below the ground is raised onto it.
    GeodeticPose under = controls.pose();
    under.heightMeters = -1e6;
    controls.setPose(under);
    CHECK(above());
    CHECK(controls.heightAboveTerrainMeters() ==
          Approx(CameraControls::kClearanceMeters).margin(1e-6));
    // Nonsense numbers do not propagate.
    GeodeticPose bad = controls.pose();
    bad.pitchDeg = NAN;
    bad.headingDeg = 1e9;
    controls.setPose(bad);
    CHECK(std::isfinite(controls.pose().pitchDeg));
    CHECK(controls.pose().headingDeg >= 0.0);
    CHECK(controls.pose().headingDeg < 360.0);
}

TEST_CASE("CameraControls: fly speed scales with the height above the terrain", "[controls]") {
    auto owned = makeRandomTerrain(128, 128, 10, 0.0, 2, 120.0);
    const Terrain terrain = owned.terrain();
    const PlainGeoReference geo;
    auto flown = [&](double heightAbove) {
        GeodeticPose p = startPose(terrain);
        p.pitchDeg = 0.0;
        CameraControls controls(terrain, geo, p, 50.0);
        p.heightMeters = surfaceUnderCamera(terrain, geo, p) + heightAbove;
        controls.setPose(p);
        const GeodeticPose a = controls.pose();
        controls.fly({1.0, 0.0, 0.0}, 0.01);
        const GeodeticPose b = controls.pose();
        return std::hypot(b.latDeg - a.latDeg, b.lonDeg - a.lonDeg);  // metres (plain geo)
    };
    const double low = flown(200.0), high = flown(2000.0);
    CHECK(low == Approx(2.0).epsilon(1e-6));  // 200 m/s for 0.01 s
    CHECK(high / low == Approx(10.0).epsilon(1e-6));
}

TEST_CASE("CameraControls: reset returns home, look turns in place", "[controls]") {
    auto owned = makeRandomTerrain(64, 64, 11, 0.0, 2, 120.0);
    const Terrain terrain = owned.terrain();
    const PlainGeoReference geo;
    CameraControls controls(terrain, geo, startPose(terrain), 50.0);
    const GeodeticPose home = controls.pose();
    controls.look(350.0, 5.0);
    CHECK(controls.pose().headingDeg == Approx(0.0).margin(1e-9));  // 10 + 350 wraps
    CHECK(controls.pose().latDeg == home.latDeg);
    CHECK(controls.pose().heightMeters == home.heightMeters);
    controls.zoom({0.0, 0.0, 0.0}, 0.5);
    controls.reset();
    CHECK(controls.pose().latDeg == home.latDeg);
    CHECK(controls.pose().lonDeg == home.lonDeg);
    CHECK(controls.pose().heightMeters == home.heightMeters);
    CHECK(controls.pose().headingDeg == home.headingDeg);
}
