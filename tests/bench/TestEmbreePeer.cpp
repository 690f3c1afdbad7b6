// The Embree peer of the benchmark must cast the same surface as terracast, or its
// timings compare different work.
#include <random>

#include <catch2/catch.hpp>

#include <terracast/bench/EmbreePeer.h>
#include <terracast/core/DepthCompare.h>
#include <terracast/core/Shading.h>

#include "core/TerrainFixtures.h"

using namespace terracast;

namespace {

Camera lookingAt(glm::dvec3 from, glm::dvec3 to, double fovDeg, int w, int h) {
    Camera cam;
    cam.position = from;
    cam.forward = glm::normalize(to - from);
    cam.right = glm::normalize(glm::cross(cam.forward, glm::dvec3(0, 0, 1)));
    cam.up = glm::cross(cam.right, cam.forward);
    cam.fovYDeg = fovDeg;
    cam.width = w;
    cam.height = h;
    return cam;
}

}  // namespace

TEST_CASE("EmbreePeer: grid and triangle scenes hit what terracast hits", "[bench][embree]") {
    // A few holes: some tiles of the grid scene go to its triangle mesh.
    const auto owned = test::makeRandomTerrain(300, 220, 21, 0.003, 4);
    const Terrain terrain = owned.terrain();
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    std::vector<Camera> cameras;
    for (int k = 0; k < 6; ++k) {
        const int ti = 30 + int(240 * u(rng)), tj = 30 + int(160 * u(rng));
        const float th = terrain.heights.at(ti, tj);
        const glm::dvec3 target =
            owned.frame.worldFromGrid({double(ti), double(tj), std::isfinite(th) ? th : 0.0});
        const double az = 6.283 * u(rng), dist = 2000 + 6000 * u(rng);
        const glm::dvec3 from =
            target + glm::dvec3(dist * std::cos(az), dist * std::sin(az), 300 + 3000 * u(rng));
        cameras.push_back(lookingAt(from, target, 20 + 60 * u(rng), 96 + 32 * k, 72));
    }
    std::size_t hits = 0, pixels = 0;
    for (auto geometry : {bench::EmbreeGeometry::Grid, bench::EmbreeGeometry::Triangles}) {
        auto scene = bench::EmbreeScene::build(terrain, geometry);
        REQUIRE(scene.ok());
        if (geometry == bench::EmbreeGeometry::Grid) {
            CHECK(scene.value()->gridPrimitives() > 0);
            CHECK(scene.value()->triangles() > 0);  // tiles with holes
        }
        for (const Camera& cam : cameras) {
            CastOptions options;
            options.traversal = Traversal::Pyramid;
            const std::vector<float> reference = castFrame(terrain, cam, options).distance();
            for (auto query : {bench::EmbreeQuery::Single, bench::EmbreeQuery::Packet8}) {
                INFO(bench::toString(geometry) << " " << bench::toString(query));
                const auto peer = scene.value()->castFrame(cam, query);
                const DepthAgreement a = compareDepths(reference, peer);
                hits += a.bothHit;
                pixels += a.pixels;
                // Single-precision Embree against terracast's double-precision cell
                // test: only rays grazing an edge may fall on the other side.
                CHECK(a.fraction() >= 0.998);
            }
        }
    }
    CHECK(hits > pixels / 4);  // the cameras look at terrain, not only sky
}
