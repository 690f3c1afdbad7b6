// FrameCast: castFrame and castOrtho, the frame-wide casts over the ray caster.
#include <cmath>
#include <limits>
#include <vector>

#include <catch2/catch.hpp>

#include <terracast/core/Camera.h>
#include <terracast/core/FrameCast.h>
#include <terracast/core/GeoReference.h>
#include <terracast/core/RayCaster.h>
#include <terracast/core/World.h>

#include "core/CoreTestSupport.h"
#include "core/TerrainFixtures.h"

using namespace terracast;

namespace {

/// A camera above the terrain's south-west corner looking north-east and down,
/// with the horizon in view.
Camera obliqueCamera(const Terrain& terrain, int width, int height) {
    const glm::dvec3 corner = terrain.frame.worldFromGrid(
        {0.0, double(terrain.heights.cellsY()), terrain.pyramid.root().max + 200.0});
    const glm::dvec3 target =
        terrain.frame.worldFromGrid({0.6 * terrain.heights.cellsX(), 0.4 * terrain.heights.cellsY(),
                                     terrain.pyramid.root().min});
    Camera cam;
    cam.position = corner;
    cam.forward = glm::normalize(target - corner);
    cam.right = glm::normalize(glm::cross(cam.forward, glm::dvec3(0, 0, 1)));
    cam.up = glm::cross(cam.right, cam.forward);
    cam.fovYDeg = 60.0;
    cam.width = width;
    cam.height = height;
    return cam;
}

}  // namespace

TEST_CASE("castFrame: every pixel's hit is its primary ray's brute-force hit, in every walk",
          "[framecast]") {
    const auto owned = test::makeRandomTerrain(64, 48, 5, 0.03, 2, 25.0);
    const Terrain terrain = owned.terrain();
    const Camera camera = obliqueCamera(terrain, 48, 32);
    CastOptions gridWalk, pyramidWalk;
    gridWalk.traversal = Traversal::Grid;
    pyramidWalk.traversal = Traversal::Pyramid;
    const HitBuffer grid = castFrame(terrain, camera, gridWalk);
    CastStats stats;
    const HitBuffer pyramid = castFrame(terrain, camera, pyramidWalk, &stats);
    REQUIRE(grid.width == 48);
    REQUIRE(grid.height == 32);
    REQUIRE(grid.hits.size() == 48u * 32u);
    CHECK(stats.traversal.rays == 48u * 32u);
    int hits = 0, sky = 0;
    for (int y = 0; y < camera.height; ++y)
        for (int x = 0; x < camera.width; ++x) {
            const std::size_t k = std::size_t(y * camera.width + x);
            const GridRay ray = gridRayFromWorld(terrain.frame, camera.primaryRay(x, y));
            const Hit brute = castBruteForce(terrain.heights, ray);
            INFO("pixel " << x << ", " << y);
            REQUIRE(grid.hits[k].valid() == brute.valid());
            REQUIRE(pyramid.hits[k].valid() == brute.valid());
            if (!brute.valid()) {
                ++sky;
                continue;
            }
            ++hits;
            REQUIRE(grid.distance()[k] == Approx(pyramid.distance()[k]).epsilon(1e-5));
        }
    CHECK(hits > 100);
    CHECK(sky > 10);
}

TEST_CASE("castFrame: a start distance of +inf is sky, cast no further", "[framecast]") {
    const auto owned = test::makeRandomTerrain(32, 32, 9, 0.0, 2, 25.0);
    const Terrain terrain = owned.terrain();
    const Camera camera = obliqueCamera(terrain, 16, 12);
    const std::vector<float> start(16 * 12, std::numeric_limits<float>::infinity());
    CastOptions options;
    options.startDistance = start;
    CastStats stats;
    const HitBuffer hits = castFrame(terrain, camera, options, &stats);
    for (const Hit& h : hits.hits) REQUIRE_FALSE(h.valid());
    CHECK(stats.skyPixelsSkipped == 16u * 12u);
}

TEST_CASE("castFrame: into a buffer kept from another frame, every pixel is a fresh cast's",
          "[framecast][round]") {
    const auto owned = test::makeRandomTerrain(96, 80, 11, 0.03);
    const auto round = test::makeRoundTerrain(96, 80, 11, 0.03, 7.0, 46.0, 0.001);
    const PlainGeoReference geo;
    for (const bool isRound : {false, true}) {
        INFO((isRound ? "round" : "flat"));
        const Terrain terrain = isRound ? round->terrain(1.0, 0.0) : owned.terrain();
        const World world = isRound ? round->world(terrain) : World::flat(geo, terrain.frame);
        // Frame A looks down onto the terrain; frame B, the same size, from beside it
        // towards the horizon, with half its pixels' starts +inf (sky): A's hits lie
        // under B's misses, where the kept buffer must not show them.
        const glm::dvec3 centre = world.lonLatHeightFromWorld(world.worldFromGrid(
            {0.5 * terrain.heights.cellsX(), 0.5 * terrain.heights.cellsY(), 0.0}));
        const double top = terrain.pyramid.root().max;
        const Camera a = cameraFromPose(
            world, GeodeticPose{centre.y, centre.x, top + 3000.0, 0.0, -89.0, 0.0}, 50.0, 48, 40);
        const Camera b = cameraFromPose(
            world, GeodeticPose{centre.y, centre.x, top + 50.0, 30.0, -4.0, 0.0}, 50.0, 48, 40);
        const HitBuffer freshB = castFrame(terrain, b, CastOptions{});
        std::vector<float> start = freshB.distance();
        for (std::size_t p = 0; p < start.size(); p += 2)
            start[p] = std::numeric_limits<float>::infinity();
        CastOptions withStart;
        withStart.startDistance = start;
        const HitBuffer freshStarted = castFrame(terrain, b, withStart);

        HitBuffer kept;
        castFrame(terrain, a, CastOptions{}, kept);
        const std::vector<Hit> hitsOfA = kept.hits;
        castFrame(terrain, b, CastOptions{}, kept);
        test::requireSameHits(kept, freshB);
        std::size_t underMisses = 0;
        for (std::size_t p = 0; p < hitsOfA.size(); ++p)
            underMisses += hitsOfA[p].valid() && !freshStarted.hits[p].valid();
        castFrame(terrain, a, CastOptions{}, kept);
        castFrame(terrain, b, withStart, kept);
        test::requireSameHits(kept, freshStarted);
        REQUIRE(underMisses > hitsOfA.size() / 4);
    }
}

TEST_CASE("castOrtho: straight-down rays hit every sample that lies on the surface",
          "[framecast]") {
    const auto owned = test::makeRandomTerrain(41, 37, 11, 0.08, 2, 25.0);
    const Terrain terrain = owned.terrain();
    const HeightField& hf = terrain.heights;
    const HitBuffer hits = castOrtho(terrain, hf.width(), hf.height(),
                                     [](int x, int y) { return glm::dvec2(double(x), double(y)); });
    auto completeCell = [&](int i, int j) {
        if (i < 0 || j < 0 || i >= hf.cellsX() || j >= hf.cellsY()) return false;
        return !std::isnan(hf.at(i, j)) && !std::isnan(hf.at(i + 1, j)) &&
               !std::isnan(hf.at(i, j + 1)) && !std::isnan(hf.at(i + 1, j + 1));
    };
    int onSurface = 0, holes = 0;
    for (int j = 0; j < hf.height(); ++j)
        for (int i = 0; i < hf.width(); ++i) {
            const bool expected = completeCell(i, j) || completeCell(i - 1, j) ||
                                  completeCell(i, j - 1) || completeCell(i - 1, j - 1);
            const Hit& hit = hits.hits[std::size_t(j * hf.width() + i)];
            INFO("sample " << i << ", " << j);
            REQUIRE(hit.valid() == expected);
            (expected ? onSurface : holes)++;
            if (!expected) continue;
            const glm::dvec3 g = hitPointGrid(orthoRay(terrain, {double(i), double(j)}), hit);
            REQUIRE(g.z == Approx(hf.at(i, j)).margin(1e-3));
        }
    REQUIRE(onSurface > 0);
    REQUIRE(holes > 0);  // the fixture's holes make the neighbour fallback matter
}
