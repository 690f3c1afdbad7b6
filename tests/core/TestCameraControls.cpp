#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include <catch2/catch.hpp>

#include <terracast/core/CameraControls.h>
#include <terracast/core/HeightField.h>
#include <terracast/core/Picking.h>
#include <terracast/core/Wgs84.h>

#include "TerrainFixtures.h"

using namespace terracast;
using terracast::test::makeRandomTerrain;
using terracast::test::makeRoundTerrain;

namespace {

constexpr int kW = 320, kH = 180;

/// A terrain, its world and a start pose south of its centre looking north and
/// down (the centre of the image sees terrain): a 128² random terrain of 120 m
/// cells on the flat Earth, or its heights on a lon/lat grid of 0.001° (about
/// 111 × 78 m) in the Alps on the round Earth. Not movable: the World points into it.
struct Scene {
    std::string name;
    std::optional<test::OwnedTerrain> flat;
    std::unique_ptr<test::OwnedRoundTerrain> round;
    PlainGeoReference plainGeo;
    Terrain terrain;
    std::optional<World> world;
    GeodeticPose start;

    /// Ground metres between two poses' positions (not exaggerated).
    double metersBetween(const GeodeticPose& a, const GeodeticPose& b) const {
        if (!round) return std::hypot(b.latDeg - a.latDeg, b.lonDeg - a.lonDeg);  // plain geo
        return glm::length(wgs84::ecefFromLonLatHeight({b.lonDeg, b.latDeg, b.heightMeters}) -
                           wgs84::ecefFromLonLatHeight({a.lonDeg, a.latDeg, a.heightMeters}));
    }
};

std::vector<std::unique_ptr<Scene>> scenes(int size, unsigned seed, double exaggeration) {
    std::vector<std::unique_ptr<Scene>> out;
    {
        auto s = std::make_unique<Scene>();
        s->name = "flat Earth";
        s->flat.emplace(makeRandomTerrain(size, size, seed, 0.0, 2, 120.0));
        s->flat->frame.exaggeration = exaggeration;
        s->terrain = s->flat->terrain();
        s->world = World::flat(s->plainGeo, s->terrain.frame);
        // PlainGeoReference: "lat" is world y, "lon" world x.
        s->start =
            GeodeticPose{-900.0, 100.0, s->terrain.pyramid.root().max + 600.0, 10.0, -30.0, 0.0};
        out.push_back(std::move(s));
    }
    {
        auto s = std::make_unique<Scene>();
        s->name = "round Earth";
        s->round = makeRoundTerrain(size, size, seed, 0.0, 7.0, 46.0, 0.001);
        s->terrain = s->round->terrain(exaggeration, 0.13);
        s->world = s->round->world(s->terrain);
        const glm::dvec2 centre = s->round->lonLatAt(0.5 * (size - 1), 0.5 * (size - 1));
        s->start = GeodeticPose{centre.y - 0.0081,
                                centre.x + 0.0013,
                                s->terrain.pyramid.root().max + 600.0,
                                10.0,
                                -30.0,
                                0.0};
        out.push_back(std::move(s));
    }
    return out;
}

double surfaceUnderCamera(const Scene& s, const GeodeticPose& p) {
    const glm::dvec3 g =
        s.world->gridFromWorld(s.world->worldFromLonLatHeight({p.lonDeg, p.latDeg, 0.0}));
    return surfaceHeight(s.terrain.heights, g.x, g.y).value_or(NAN);
}

}  // namespace

TEST_CASE("CameraControls: orbit keeps the pivot at its image point and turns the heading",
          "[controls]") {
    for (const double exaggeration : {1.0, 3.0})
        for (const auto& scene : scenes(128, 5, exaggeration)) {
            INFO(scene->name << ", exaggeration " << exaggeration);
            const Terrain& terrain = scene->terrain;
            const World& world = *scene->world;
            CameraControls controls(terrain, world, scene->start, 50.0);
            const auto pivot =
                pickImagePoint(terrain, world, controls.camera(kW, kH), 0.6 * kW, 0.55 * kH);
            REQUIRE(pivot);
            const glm::dvec3 p = pivot->view;
            // Where the camera sees the pivot: the pixel it was picked at (on the round
            // Earth a refracted ray's bend off the straight line, 0.005 px here, apart).
            const auto seen = imagePointFromWorld(controls.camera(kW, kH), p);
            REQUIRE(seen);
            CHECK(seen->x == Approx(0.6 * kW).margin(scene->round ? 0.02 : 1e-6));
            CHECK(seen->y == Approx(0.55 * kH).margin(scene->round ? 0.02 : 1e-6));
            const double heading0 = controls.pose().headingDeg;
            const double pitch0 = controls.pose().pitchDeg;
            controls.orbit(p, 25.0, -10.0);
            const auto image = imagePointFromWorld(controls.camera(kW, kH), p);
            REQUIRE(image);
            CHECK(image->x == Approx(seen->x).margin(1e-6));
            CHECK(image->y == Approx(seen->y).margin(1e-6));
            // On the round Earth the heading turns about the pivot's vertical and the
            // camera's own local frame moves with it: a few millidegrees apart at 1 km.
            const double turnSlack = scene->round ? 0.02 : 1e-9;
            CHECK(controls.pose().headingDeg == Approx(heading0 + 25.0).margin(turnSlack));
            CHECK(controls.pose().pitchDeg == Approx(pitch0 - 10.0).margin(turnSlack));
            CHECK(controls.pose().rollDeg == Approx(0.0).margin(turnSlack));
            // The distance to the pivot is unchanged: a rigid rotation about it.
            const Camera before = cameraFromPose(world, scene->start, 50.0, kW, kH);
            CHECK(glm::length(controls.camera(kW, kH).position - p) ==
                  Approx(glm::length(before.position - p)).epsilon(1e-9));
        }
}

TEST_CASE("CameraControls: pitch stays within limits however far the orbit goes", "[controls]") {
    for (const auto& scene : scenes(128, 6, 1.0)) {
        INFO(scene->name);
        CameraControls controls(scene->terrain, *scene->world, scene->start, 50.0);
        const auto pivot = pickImagePoint(scene->terrain, *scene->world, controls.camera(kW, kH),
                                          kW / 2.0, kH / 2.0);
        REQUIRE(pivot);
        for (int k = 0; k < 20; ++k) controls.orbit(pivot->view, 0.0, -30.0);
        CHECK(controls.pose().pitchDeg == Approx(-CameraControls::kMaxPitchDeg).margin(1e-6));
        for (int k = 0; k < 40; ++k) controls.orbit(pivot->view, 7.0, 30.0);
        CHECK(controls.pose().pitchDeg <= CameraControls::kMaxPitchDeg + 1e-9);
        CHECK(controls.pose().heightMeters >= surfaceUnderCamera(*scene, controls.pose()) +
                                                  CameraControls::kClearanceMeters - 1e-6);
    }
}

TEST_CASE("CameraControls: zoom moves towards the target, which keeps its image point",
          "[controls]") {
    for (const auto& scene : scenes(128, 7, 2.0)) {
        INFO(scene->name);
        CameraControls controls(scene->terrain, *scene->world, scene->start, 50.0);
        const Camera before = controls.camera(kW, kH);
        const auto hit = pickImagePoint(scene->terrain, *scene->world, before, 0.3 * kW, 0.6 * kH);
        REQUIRE(hit);
        const glm::dvec3 target = hit->view;
        const auto seen = imagePointFromWorld(before, target);  // the pixel (see orbit)
        REQUIRE(seen);
        CHECK(seen->x == Approx(0.3 * kW).margin(scene->round ? 0.02 : 1e-6));
        CHECK(seen->y == Approx(0.6 * kH).margin(scene->round ? 0.02 : 1e-6));
        const double d0 = glm::length(before.position - target);
        controls.zoom(target, 0.5);
        const Camera after = controls.camera(kW, kH);
        CHECK(glm::length(after.position - target) == Approx(0.5 * d0).epsilon(1e-9));
        const auto image = imagePointFromWorld(after, target);
        REQUIRE(image);
        CHECK(image->x == Approx(seen->x).margin(1e-6));
        CHECK(image->y == Approx(seen->y).margin(1e-6));
        // Zooming in without end stops at 1 m from the target, above the surface.
        for (int k = 0; k < 100; ++k) controls.zoom(target, 0.5);
        CHECK(controls.pose().heightMeters >= surfaceUnderCamera(*scene, controls.pose()) +
                                                  CameraControls::kClearanceMeters - 1e-6);
    }
}

TEST_CASE("CameraControls: grab-pan puts the grabbed point under the cursor", "[controls]") {
    for (const auto& scene : scenes(128, 8, 1.0)) {
        INFO(scene->name);
        const World& world = *scene->world;
        CameraControls controls(scene->terrain, world, scene->start, 50.0);
        const auto grabbed =
            pickImagePoint(scene->terrain, world, controls.camera(kW, kH), 100.0, 100.0);
        REQUIRE(grabbed);
        const glm::dvec3 anchor = grabbed->view;
        const double height0 = controls.pose().heightMeters;
        const Camera cam = controls.camera(kW, kH);
        const WorldRay cursor{cam.position, glm::normalize(cam.dirThrough(180.0, 120.0))};
        controls.pan(anchor, cursor);
        const auto image = imagePointFromWorld(controls.camera(kW, kH), anchor);
        REQUIRE(image);
        CHECK(image->x == Approx(180.0).margin(1e-6));
        CHECK(image->y == Approx(120.0).margin(1e-6));
        // Horizontal: in the anchor's tangent plane on the round Earth, which leaves the
        // ellipsoid by d² / 2R over the pan's few hundred metres (centimetres).
        CHECK(controls.pose().heightMeters == Approx(height0).margin(scene->round ? 0.5 : 1e-9));
        // A ray that points above the horizon does not meet the plane: no move.
        const GeodeticPose p = controls.pose();
        const LocalAxes axes = world.axesAt({p.lonDeg, p.latDeg, p.heightMeters});
        controls.pan(anchor, WorldRay{cam.position, 0.6 * axes.north + 0.8 * axes.up});
        CHECK(controls.pose().latDeg == p.latDeg);
        CHECK(controls.pose().lonDeg == p.lonDeg);
    }
}

TEST_CASE("CameraControls: no motion puts the camera below the terrain", "[controls]") {
    for (const auto& scene : scenes(128, 9, 4.0)) {
        INFO(scene->name);
        CameraControls controls(scene->terrain, *scene->world, scene->start, 50.0);
        auto above = [&] {
            const double ground = surfaceUnderCamera(*scene, controls.pose());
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
}

TEST_CASE("CameraControls: fly speed scales with the height above the terrain", "[controls]") {
    for (const auto& scene : scenes(128, 10, 1.0)) {
        INFO(scene->name);
        auto flown = [&](double heightAbove) {
            GeodeticPose p = scene->start;
            p.pitchDeg = 0.0;
            CameraControls controls(scene->terrain, *scene->world, p, 50.0);
            p.heightMeters = surfaceUnderCamera(*scene, p) + heightAbove;
            controls.setPose(p);
            const GeodeticPose a = controls.pose();
            controls.fly({1.0, 0.0, 0.0}, 0.01);
            return scene->metersBetween(a, controls.pose());
        };
        const double low = flown(200.0), high = flown(2000.0);
        CHECK(low == Approx(2.0).epsilon(1e-6));  // 200 m/s for 0.01 s
        CHECK(high / low == Approx(10.0).epsilon(1e-6));
    }
}

TEST_CASE("CameraControls: reset returns home, look turns in place", "[controls]") {
    for (const auto& scene : scenes(64, 11, 1.0)) {
        INFO(scene->name);
        CameraControls controls(scene->terrain, *scene->world, scene->start, 50.0);
        const GeodeticPose home = controls.pose();
        controls.look(350.0, 5.0);
        CHECK(controls.pose().headingDeg == Approx(0.0).margin(1e-9));  // 10 + 350 wraps
        CHECK(controls.pose().latDeg == home.latDeg);
        CHECK(controls.pose().heightMeters == home.heightMeters);
        controls.zoom(scene->world->worldFromLonLatHeight({home.lonDeg, home.latDeg, 0.0}), 0.5);
        controls.reset();
        CHECK(controls.pose().latDeg == home.latDeg);
        CHECK(controls.pose().lonDeg == home.lonDeg);
        CHECK(controls.pose().heightMeters == home.heightMeters);
        CHECK(controls.pose().headingDeg == home.headingDeg);
    }
}
