#include <cmath>
#include <string>

#include <catch2/catch.hpp>

#include <terracast/core/CameraPlacement.h>
#include <terracast/core/Picking.h>

#include "TerrainFixtures.h"

using namespace terracast;

namespace {

/// The range of the terrain's valid heights, as DatasetInfo reports it.
std::pair<double, double> heightRange(const Terrain& terrain) {
    return {terrain.pyramid.root().min, terrain.pyramid.root().max};
}

/// Whether every valid sample, at its own height, projects into the image of
/// `camera`; `rows` (when given) gets the image rows of the highest and lowest.
bool seesEverySample(const Terrain& terrain, const World& world, const Camera& camera,
                     std::pair<double, double>* rows = nullptr) {
    double top = 1e300, bottom = -1e300;
    for (int j = 0; j < terrain.heights.height(); ++j)
        for (int i = 0; i < terrain.heights.width(); ++i) {
            const float z = terrain.heights.at(i, j);
            if (!std::isfinite(z)) continue;
            const auto p = imagePointFromWorld(camera, world.worldFromGrid({i, j, z}));
            if (!p || p->x < 0 || p->y < 0 || p->x > camera.width || p->y > camera.height)
                return false;
            top = std::min(top, p->y);
            bottom = std::max(bottom, p->y);
        }
    if (rows) *rows = {top, bottom};
    return true;
}

std::string failureOf(const Result<GeodeticPose>& r) { return r ? std::string() : r.error(); }

}  // namespace

TEST_CASE("CameraPlacement: the default view and a rangeless orbit fit every sample, centred",
          "[placement]") {
    const auto flat = test::makeRandomTerrain(120, 90, 3, 0.0);
    const PlainGeoReference geo;
    {
        const Terrain terrain = flat.terrain();
        const World world = World::flat(geo, terrain.frame);
        const auto [lo, hi] = heightRange(terrain);
        const PlacementSite site{terrain, world, lo, hi};
        for (const double headingDeg : {0.0, 70.0}) {
            CameraSpec spec;
            if (headingDeg != 0.0) {
                OrbitPose orbit;
                orbit.latDeg = NAN;  // the dataset's centre
                orbit.headingDeg = headingDeg;
                orbit.pitchDeg = -50.0;
                orbit.rangeMeters = 0.0;  // fit
                spec.orbit = orbit;
            }
            const auto pose = placeCamera(site, spec, 320, 180);
            INFO(failureOf(pose));
            REQUIRE(pose);
            const Camera cam = cameraFromPose(world, pose.value(), spec.fovDeg, 320, 180);
            std::pair<double, double> rows;
            REQUIRE(seesEverySample(terrain, world, cam, &rows));
            // The default focus slides along the heading to centre the data (the
            // boxes that bound it, which reach a little beyond the samples).
            CHECK(std::abs(0.5 * (rows.first + rows.second) - 90.0) < 0.1 * 180);
            // The fitting range is the smallest that fits: 20 % closer does not.
            OrbitPose closer;
            const Footprint fp =
                gridFootprint(terrain.heights.width(), terrain.heights.height(), world.mapFrame());
            const glm::dvec3 centre =
                world.geo().lonLatHeightFromWorld({fp.centre.x, fp.centre.y, 0.0});
            closer.lonDeg = centre.x;
            closer.latDeg = centre.y;
            closer.headingDeg = headingDeg;
            closer.pitchDeg = headingDeg != 0.0 ? -50.0 : -35.0;
            const double focus = 0.5 * (lo + hi);
            const double range = fittingRange(site, closer, focus, 45.0, 320, 180);
            closer.rangeMeters = 0.8 * range;
            const Camera near =
                cameraFromPose(world, poseFromOrbit(world, closer, focus), 45.0, 320, 180);
            REQUIRE_FALSE(seesEverySample(terrain, world, near));
        }
    }
}

TEST_CASE("CameraPlacement: a valid pose is kept as given", "[placement]") {
    const auto owned = test::makeRandomTerrain(64, 64, 8, 0.0);
    const Terrain terrain = owned.terrain();
    const PlainGeoReference geo;
    const World world = World::flat(geo, terrain.frame);
    const auto [lo, hi] = heightRange(terrain);
    CameraSpec spec;
    spec.pose = GeodeticPose{-300.0, 200.0, hi + 500.0, 33.0, -20.0, 4.0};
    const auto pose = placeCamera({terrain, world, lo, hi}, spec, 64, 36);
    REQUIRE(pose);
    REQUIRE(pose->latDeg == spec.pose->latDeg);
    REQUIRE(pose->lonDeg == spec.pose->lonDeg);
    REQUIRE(pose->heightMeters == spec.pose->heightMeters);
    REQUIRE(pose->headingDeg == spec.pose->headingDeg);
    REQUIRE(pose->pitchDeg == spec.pose->pitchDeg);
    REQUIRE(pose->rollDeg == spec.pose->rollDeg);
}

TEST_CASE("CameraPlacement: cameras below the terrain, far away or out of range are one line",
          "[placement]") {
    const auto owned = test::makeRandomTerrain(64, 64, 8, 0.0);
    const Terrain terrain = owned.terrain();
    const PlainGeoReference geo;
    const World world = World::flat(geo, terrain.frame);
    const auto [lo, hi] = heightRange(terrain);
    const PlacementSite site{terrain, world, lo, hi};
    auto withPose = [&](GeodeticPose p, double fov = 45.0) {
        CameraSpec spec;
        spec.pose = p;
        spec.fovDeg = fov;
        return failureOf(placeCamera(site, spec, 64, 36));
    };
    const double ground = *surfaceHeightAt(terrain.heights, world, 100.0, -50.0);
    CHECK_THAT(withPose({-50.0, 100.0, ground - 1.0, 0, -10, 0}),
               Catch::Contains("is below the terrain"));
    CHECK(withPose({-50.0, 100.0, ground + 1.0, 0, -10, 0}).empty());
    CHECK_THAT(withPose({-5e6, 100.0, hi + 10, 0, -10, 0}),
               Catch::Contains("km from the dataset's centre: outside any sensible range"));
    CHECK_THAT(withPose({0, 0, hi + 10, 0, -95, 0}), Catch::Contains("pitch"));
    CHECK_THAT(withPose({0, 0, hi + 10, 0, -10, 200}),
               Catch::Contains("roll must be in -180..180"));
    CHECK_THAT(withPose({0, 0, hi + 10, NAN, -10, 0}), Catch::Contains("heading"));
    CHECK_THAT(withPose({NAN, 0, hi + 10, 0, -10, 0}), Catch::Contains("finite"));
    CHECK_THAT(withPose({0, 0, 2e8, 0, -10, 0}), Catch::Contains("sensible range"));
    CHECK_THAT(withPose({0, 0, hi + 10, 0, -10, 0}, 0.01), Catch::Contains("--fov"));
    CameraSpec orbit;
    orbit.orbit = OrbitPose{NAN, NAN, std::nullopt, 2e8, 0.0, -30.0};
    CHECK_THAT(failureOf(placeCamera(site, orbit, 64, 36)), Catch::Contains("--range"));
}
