// Which points a camera sees and where their labels go (Labels.h), and the viewshed
// tint of a rendered view (ViewshedOverlay.h).
#include <cmath>
#include <random>

#include <catch2/catch.hpp>

#include <terracast/core/FrameCast.h>
#include <terracast/core/HeightField.h>
#include <terracast/core/Labels.h>
#include <terracast/core/ViewshedOverlay.h>

#include "TerrainFixtures.h"

using namespace terracast;
using namespace terracast::test;

namespace {

/// A plain at 100 with a ridge (300 high) across row 30 and two summits: one
/// in front of the ridge (row 45, 400 high) and one behind it (row 10, 320 high, below
/// the sight line over the ridge from southCamera). Rows run south.
OwnedTerrain ridgeTerrain() {
    OwnedTerrain t = makePlaneTerrain(64, 64, 100.0, 0.0, 0.0);
    for (int i = 0; i < 64; ++i)
        for (int j = 29; j <= 31; ++j) t.grid.set(i, j, 300.0f);
    t.grid.set(20, 45, 400.0f);
    t.grid.set(40, 10, 320.0f);
    t.pyramid = OwnedPyramid(t.grid.view(), 2);
    return t;
}

/// South of the terrain, low, looking north at the ridge.
Camera southCamera(const Terrain& terrain) {
    Camera c;
    c.width = 320;
    c.height = 200;
    c.fovYDeg = 50.0;
    const glm::dvec3 target = terrain.frame.worldFromGrid({32.0, 30.0, 250.0});
    c.position = terrain.frame.worldFromGrid({32.0, 90.0, 200.0});
    c.forward = glm::normalize(target - c.position);
    c.right = glm::normalize(glm::cross(c.forward, glm::dvec3(0, 0, 1)));
    c.up = glm::cross(c.right, c.forward);
    return c;
}

}  // namespace

TEST_CASE("a summit in front of a ridge is seen, one behind it is not", "[labels]") {
    const OwnedTerrain owned = ridgeTerrain();
    const Terrain terrain = owned.terrain();
    const PlainGeoReference geo;
    const World world = World::flat(geo, terrain.frame);
    const Camera camera = southCamera(terrain);
    const HoleTiles holes(terrain.heights);
    const std::vector<glm::dvec3> points = {world.worldFromGrid({20.0, 45.0, 400.0}),
                                            world.worldFromGrid({40.0, 10.0, 320.0}),
                                            world.worldFromGrid({32.0, 30.0, 300.0})};
    const std::vector<SeenPoint> seen = pointsInView(terrain, holes, world, camera, points);
    REQUIRE(seen.size() == 2);
    CHECK(seen[0].index == 0);
    CHECK(seen[1].index == 2);  // the ridge itself
    // Where it lands: the ray through that pixel hits the summit's own cells.
    CHECK(seen[0].pixel.x > 0);
    CHECK(seen[0].distanceMeters == Approx(glm::length(points[0] - camera.position)));
}

TEST_CASE("labels never overlap, stay in the image and cover no other anchor", "[labels]") {
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> ux(0.0, 640.0), uy(0.0, 360.0);
    std::vector<LabelRequest> requests;
    for (std::size_t k = 0; k < 120; ++k)
        requests.push_back({k, {ux(rng), uy(rng)}, 40 + int(k % 50), 12});
    const std::vector<LabelBox> boxes = placeLabels(requests, 640, 360);
    CHECK(boxes.size() > 20);
    CHECK(boxes.size() < requests.size());  // 120 labels do not all fit
    for (std::size_t a = 0; a < boxes.size(); ++a) {
        const LabelBox& b = boxes[a];
        CHECK(b.x0 >= 0);
        CHECK(b.y0 >= 0);
        CHECK(b.x1 <= 640);
        CHECK(b.y1 <= b.anchor.y);  // above its anchor
        for (std::size_t c = a + 1; c < boxes.size(); ++c) {
            const LabelBox& o = boxes[c];
            CHECK_FALSE((b.x0 < o.x1 && o.x0 < b.x1 && b.y0 < o.y1 && o.y0 < b.y1));
        }
        for (const LabelRequest& r : requests)
            if (r.index != b.index)
                CHECK_FALSE((r.anchor.x >= b.x0 && r.anchor.x < b.x1 && r.anchor.y >= b.y0 &&
                             r.anchor.y < b.y1));
    }
    // The first (most important) label always gets its place when it fits.
    CHECK(boxes.front().index == 0);
}

TEST_CASE("the viewshed tint warms what the observer sees and dims the rest", "[labels]") {
    const OwnedTerrain owned = ridgeTerrain();
    const Terrain terrain = owned.terrain();
    const PlainGeoReference geo;
    const World world = World::flat(geo, terrain.frame);
    const Camera camera = southCamera(terrain);
    const HitBuffer hits = castFrame(terrain, camera, CastOptions{});
    RgbImage image;
    image.width = camera.width;
    image.height = camera.height;
    image.rgb.assign(std::size_t(image.width * image.height) * 3, 200);
    // The observer stands south of the ridge: the plain behind the ridge is hidden.
    const glm::dvec3 observer = world.worldFromGrid({32.0, 50.0, 102.0});
    const ViewshedTintStats stats = tintViewshed(image, terrain, camera, hits, terrain, world, observer);
    CHECK(stats.pixels > 1000);
    CHECK(stats.visible > 100);
    CHECK(stats.visible < stats.pixels);
    const PrimaryGridRays rays(camera, terrain.frame);
    const HoleTiles holes(terrain.heights);
    TraversalStats unused;
    int checked = 0;
    for (int y = 0; y < camera.height; y += 7)
        for (int x = 0; x < camera.width; x += 7) {
            const std::size_t p = std::size_t(y * camera.width + x);
            const std::uint8_t* c = &image.rgb[p * 3];
            if (!hits.hits[p].valid()) {
                CHECK(c[0] == 200);  // sky untouched
                continue;
            }
            const glm::dvec3 g = hitPointGrid(rays(x, y), hits.hits[p]);
            const bool seen =
                SightLine(terrain, holes, world, observer, world.worldFromGrid(g)).clear(unused);
            if (seen) {
                CHECK(c[0] > c[2]);  // amber
            } else {
                CHECK(c[0] == c[2]);  // dimmed grey
                CHECK(c[0] < 100);
            }
            ++checked;
        }
    CHECK(checked > 100);
}
