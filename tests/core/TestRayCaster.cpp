#include <limits>
#include <random>

#include <catch2/catch.hpp>

#include <terracast/core/RayCaster.h>

#include "TerrainFixtures.h"

using namespace terracast;

namespace {

/// A random ray that starts above the terrain's highest sample and looks at a
/// random point of its footprint (so most rays hit, some graze, some miss).
GridRay randomRay(const Terrain& terrain, std::mt19937& rng) {
    std::uniform_real_distribution<double> u(0.0, 1.0);
    const double w = terrain.heights.cellsX(), h = terrain.heights.cellsY();
    const MinMax root = terrain.pyramid.root();
    const glm::dvec3 target(u(rng) * w, u(rng) * h, root.min + u(rng) * (root.max - root.min));
    glm::dvec3 origin(-0.5 * w + 2.0 * w * u(rng), -0.5 * h + 2.0 * h * u(rng),
                      root.max + (u(rng) < 0.3 ? 1.0 : 500.0) * u(rng));
    const glm::dvec3 wo = terrain.frame.worldFromGrid(origin);
    const glm::dvec3 wd = glm::normalize(terrain.frame.worldFromGrid(target) - wo);
    return gridRayFromWorld(terrain.frame, WorldRay{wo, wd});
}

}  // namespace

TEST_CASE("RayCaster: grid and pyramid walks equal brute force over every triangle",
          "[raycaster]") {
    int checked = 0, hits = 0;
    for (unsigned seed = 1; seed <= 12; ++seed) {
        const int w = 8 + int(seed * 7 % 41), h = 8 + int(seed * 13 % 37);
        const double holes = seed % 3 == 0 ? 0.0 : 0.15;
        const auto owned = test::makeRandomTerrain(w, h, seed, holes, int(seed % 4));
        const Terrain terrain = owned.terrain();
        if (terrain.pyramid.root().empty()) continue;
        std::mt19937 rng(seed * 7919u);
        for (int k = 0; k < 400; ++k) {
            const GridRay ray = randomRay(terrain, rng);
            TraversalStats stats;
            const Hit brute = castBruteForce(terrain.heights, ray);
            const Hit grid = castRay(terrain, ray, Traversal::Grid, 0.0f, stats);
            const Hit pyr = castRay(terrain, ray, Traversal::Pyramid, 0.0f, stats);
            INFO("seed " << seed << " ray " << k);
            // The two walks are the same sequence of cell tests: bit-identical hits.
            REQUIRE(grid.valid() == pyr.valid());
            REQUIRE(grid.t == pyr.t);
            REQUIRE(grid.i == pyr.i);
            REQUIRE(grid.j == pyr.j);
            REQUIRE(grid.triangle == pyr.triangle);
            // Brute force may pick the twin of an edge hit in the neighbouring cell.
            REQUIRE(grid.valid() == brute.valid());
            if (brute.valid()) {
                REQUIRE(grid.t == Approx(brute.t).epsilon(1e-5).margin(1e-3));
                ++hits;
            }
            ++checked;
        }
    }
    REQUIRE(checked > 4000);
    REQUIRE(hits > checked / 4);
}

TEST_CASE("RayCaster: a start distance at or before the first hit gives the same hit",
          "[raycaster]") {
    const auto owned = test::makeRandomTerrain(70, 50, 99, 0.1, 3);
    const Terrain terrain = owned.terrain();
    std::mt19937 rng(4242);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    int compared = 0;
    for (int k = 0; k < 3000; ++k) {
        const GridRay ray = randomRay(terrain, rng);
        TraversalStats stats;
        const Hit ref = castRay(terrain, ray, Traversal::Grid, 0.0f, stats);
        if (!ref.valid()) continue;
        const float start = ref.t * u(rng) * 0.9999f;
        for (Traversal mode : {Traversal::Grid, Traversal::Pyramid}) {
            const Hit h = castRay(terrain, ray, mode, start, stats);
            REQUIRE(h.valid());
            REQUIRE(h.t == ref.t);
            REQUIRE(h.i == ref.i);
            REQUIRE(h.j == ref.j);
            REQUIRE(h.triangle == ref.triangle);
        }
        ++compared;
    }
    REQUIRE(compared > 1000);
}

TEST_CASE("RayCaster: straight-down and horizontal rays", "[raycaster]") {
    const auto owned = test::makeRandomTerrain(33, 33, 5, 0.0, 2, 10.0);
    const Terrain terrain = owned.terrain();
    TraversalStats stats;
    SECTION("straight down hits the surface under the ray") {
        for (double gx : {0.25, 3.5, 17.75, 31.9}) {
            for (double gy : {0.1, 8.6, 30.3}) {
                GridRay ray;
                ray.origin = glm::vec3(float(gx), float(gy), 5000.0f);
                ray.dir = glm::vec3(terrain.frame.gridDirFromWorld({0, 0, -1}));
                for (Traversal mode : {Traversal::Grid, Traversal::Pyramid}) {
                    const Hit hit = castRay(terrain, ray, mode, 0.0f, stats);
                    REQUIRE(hit.valid());
                    REQUIRE(hit.i == int(gx));
                    REQUIRE(hit.j == int(gy));
                    const Hit brute = castBruteForce(terrain.heights, ray);
                    REQUIRE(hit.t == Approx(brute.t).epsilon(1e-6));
                }
            }
        }
    }
    SECTION("a level ray above every sample misses; below the lowest one it hits nothing") {
        GridRay ray;
        ray.origin = glm::vec3(-5.0f, 10.0f, terrain.pyramid.root().max + 1.0f);
        ray.dir = glm::vec3(terrain.frame.gridDirFromWorld({1, 0, 0}));
        REQUIRE_FALSE(castRay(terrain, ray, Traversal::Grid, 0.0f, stats).valid());
        REQUIRE_FALSE(castRay(terrain, ray, Traversal::Pyramid, 0.0f, stats).valid());
        REQUIRE_FALSE(castBruteForce(terrain.heights, ray).valid());
    }
}

TEST_CASE("RayCaster: a cell with a nodata corner is a hole", "[raycaster]") {
    HeightGrid grid(3, 3);
    for (int j = 0; j < 3; ++j)
        for (int i = 0; i < 3; ++i) grid.set(i, j, 10.0f);
    grid.set(0, 0, NAN);  // only cell (0,0) touches sample (0,0)
    const OwnedPyramid pyramid(grid.view(), 0);
    const Terrain terrain{grid.view(), pyramid.view(), GridFrame{}};
    TraversalStats stats;
    GridRay ray;
    ray.dir = glm::vec3(0, 0, -1);
    ray.origin = glm::vec3(0.5f, 0.5f, 100.0f);
    REQUIRE_FALSE(castRay(terrain, ray, Traversal::Pyramid, 0.0f, stats).valid());
    REQUIRE_FALSE(castRay(terrain, ray, Traversal::Grid, 0.0f, stats).valid());
    ray.origin = glm::vec3(1.5f, 0.5f, 100.0f);
    const Hit hit = castRay(terrain, ray, Traversal::Pyramid, 0.0f, stats);
    REQUIRE(hit.valid());
    REQUIRE(hit.t == Approx(90.0f));
    REQUIRE(hit.i == 1);
}

TEST_CASE("RayCaster: the pyramid walk tests fewer cells than the grid walk", "[raycaster]") {
    const auto owned = test::makeRandomTerrain(256, 256, 3, 0.0, 3);
    const Terrain terrain = owned.terrain();
    std::mt19937 rng(17);
    TraversalStats grid, pyr;
    for (int k = 0; k < 500; ++k) {
        const GridRay ray = randomRay(terrain, rng);
        castRay(terrain, ray, Traversal::Grid, 0.0f, grid);
        castRay(terrain, ray, Traversal::Pyramid, 0.0f, pyr);
    }
    REQUIRE(pyr.cellsVisited < grid.cellsVisited);
    REQUIRE(pyr.nodesSkipped > 0);
}

TEST_CASE("RayCaster: PrimaryGridRays equals gridRayFromWorld of Camera::primaryRay",
          "[raycaster]") {
    const auto owned = test::makeRandomTerrain(20, 20, 8, 0.0, 2);
    Camera cam;
    cam.position = glm::dvec3(123.0, -456.0, 789.0);
    cam.forward = glm::normalize(glm::dvec3(0.3, 0.9, -0.3));
    cam.right = glm::normalize(glm::cross(cam.forward, glm::dvec3(0, 0, 1)));
    cam.up = glm::cross(cam.right, cam.forward);
    cam.width = 37;
    cam.height = 23;
    cam.fovYDeg = 61.0;
    const PrimaryGridRays rays(cam, owned.frame);
    for (int y = 0; y < cam.height; ++y)
        for (int x = 0; x < cam.width; ++x) {
            const GridRay a = rays(x, y);
            const GridRay b = gridRayFromWorld(owned.frame, cam.primaryRay(x, y));
            REQUIRE(a.origin == b.origin);
            REQUIRE(a.dir == b.dir);
        }
}

TEST_CASE("RayCaster: a ray with NaN or infinite components hits nothing", "[raycaster]") {
    // Found by fuzz_dem_loader: a GeoTIFF whose origin is NaN gave NaN rays, and the
    // grid walk converted NaN to int (undefined behaviour).
    const auto owned = test::makeRandomTerrain(17, 17, 3, 0.0, 2, 10.0);
    const Terrain terrain = owned.terrain();
    TraversalStats stats;
    const float nan = std::numeric_limits<float>::quiet_NaN();
    const float inf = std::numeric_limits<float>::infinity();
    for (const float bad : {nan, inf, -inf}) {
        for (int component = 0; component < 6; ++component) {
            GridRay ray;
            ray.origin = glm::vec3(8.0f, 8.0f, 500.0f);
            ray.dir = glm::vec3(0.1f, 0.2f, -1.0f);
            (component < 3 ? ray.origin : ray.dir)[component % 3] = bad;
            for (Traversal mode : {Traversal::Grid, Traversal::Pyramid})
                CHECK_FALSE(castRay(terrain, ray, mode, 0.0f, stats).valid());
        }
    }
}
