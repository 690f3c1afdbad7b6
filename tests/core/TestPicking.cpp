#include <cmath>

#include <catch2/catch.hpp>

#include <terracast/core/Picking.h>
#include <terracast/core/Wgs84.h>

#include "TerrainFixtures.h"

using namespace terracast;
using terracast::test::makeRandomTerrain;

namespace {

/// The surface height at grid point (x, y), computed from the samples alone (the
/// two triangles of DESIGN.md); NaN in holes or outside.
double surfaceAt(const HeightField& hf, double x, double y) {
    const int i = std::clamp(int(std::floor(x)), 0, hf.cellsX() - 1);
    const int j = std::clamp(int(std::floor(y)), 0, hf.cellsY() - 1);
    const double u = x - i, v = y - j;
    const double h00 = hf.at(i, j), h10 = hf.at(i + 1, j);
    const double h01 = hf.at(i, j + 1), h11 = hf.at(i + 1, j + 1);
    if (u >= v) return h00 + (h10 - h00) * u + (h11 - h10) * v;
    return h00 + (h11 - h01) * u + (h01 - h00) * v;
}

/// A camera 700 m above the highest sample, south of the terrain looking north and
/// down, with sky beyond the terrain's far edge in view.
Camera obliqueCamera(const Terrain& terrain, const World& world, int width, int height) {
    const double top = terrain.pyramid.root().max;
    const double exaggeration = terrain.frame.exaggeration;
    GeodeticPose pose{0.0, 0.0, top + 700.0 / exaggeration, 8.0, -35.0, 3.0};
    if (world.isRound()) {
        // 300 m south of the grid's southern edge, a fifth of the way across.
        const glm::dvec3 edge = world.lonLatHeightFromWorld(
            world.worldFromGrid({0.2 * terrain.heights.cellsX(), terrain.heights.cellsY(), 0.0}));
        pose.latDeg = edge.y - 300.0 / 111e3;
        pose.lonDeg = edge.x;
    } else {
        const double southEdge =
            terrain.frame.worldFromGrid({0.0, terrain.heights.cellsY(), 0.0}).y;
        // PlainGeoReference: "lat" is world y, "lon" world x.
        pose.latDeg = southEdge - 300.0;
        pose.lonDeg = 150.0;
    }
    return cameraFromPose(world, pose, 50.0, width, height);
}

}  // namespace

TEST_CASE("Picking: surface points lie on the surface and project back to their pixel centre",
          "[picking]") {
    const auto owned = makeRandomTerrain(96, 80, 11, 0.03);
    const auto round = test::makeRoundTerrain(96, 80, 11, 0.03, 7.0, 46.0, 0.001);
    const PlainGeoReference geo;
    for (const bool isRound : {false, true})
        for (double exaggeration : {1.0, 2.5}) {
            Terrain terrain = isRound ? round->terrain(exaggeration, 0.0) : owned.terrain();
            terrain.frame.exaggeration = exaggeration;
            const World world = isRound ? round->world(terrain) : World::flat(geo, terrain.frame);
            const Camera camera = obliqueCamera(terrain, world, 64, 48);
            const HitBuffer hits = castFrame(terrain, camera, CastOptions{});
            int ground = 0, sky = 0;
            for (int y = 0; y < camera.height; ++y)
                for (int x = 0; x < camera.width; ++x) {
                    const std::size_t k = std::size_t(y * camera.width + x);
                    const Hit& hit = hits.hits[k];
                    const auto s = surfacePoint(terrain, world, camera, x + 0.5, y + 0.5, hit,
                                                isRound ? &hits.hitRays[k] : nullptr);
                    REQUIRE(s.has_value() == hit.valid());
                    if (!s) {
                        ++sky;
                        continue;
                    }
                    ++ground;
                    INFO("pixel " << x << "," << y << " exaggeration " << exaggeration
                                  << (isRound ? " round" : " flat"));
                    REQUIRE(s->cellI == hit.i);
                    REQUIRE(s->cellJ == hit.j);
                    // Elevation: the DEM's surface at the point, not exaggerated.
                    REQUIRE(s->elevation ==
                            Approx(surfaceAt(terrain.heights, s->grid.x, s->grid.y)).margin(1e-6));
                    // Back through the camera to the pixel centre; on the round Earth the
                    // polyline's sag (EarthRays.h) and the lattice blend keep it within
                    // about 1e-5 of the distance, a thousandth of a pixel here.
                    const glm::dvec3 w =
                        world.worldFromLonLatHeight({s->lonDeg, s->latDeg, s->elevation});
                    const auto p = imagePointFromWorld(camera, w);
                    REQUIRE(p);
                    const double margin = isRound ? 2e-3 : 1e-6;
                    REQUIRE(p->x == Approx(x + 0.5).margin(margin));
                    REQUIRE(p->y == Approx(y + 0.5).margin(margin));
                    REQUIRE(glm::length(s->view - w) < (isRound ? 1e-3 : 1e-9));
                    // Distance: unexaggerated, so the ray distance only when exaggeration is 1.
                    const glm::dvec3 eyeLlh = world.lonLatHeightFromWorld(camera.position);
                    const glm::dvec3 eye =
                        isRound ? wgs84::ecefFromLonLatHeight(eyeLlh)
                                : glm::dvec3(camera.position.x, camera.position.y, eyeLlh.z);
                    REQUIRE(s->distanceMeters ==
                            Approx(glm::length(s->world - eye)).epsilon(1e-12));
                    if (exaggeration == 1.0)
                        REQUIRE(s->distanceMeters == Approx(double(hit.t)).epsilon(1e-5));
                    // Without a CRS, CRS x/y are the plain "lon/lat".
                    REQUIRE(s->crs.x == s->lonDeg);
                    REQUIRE(s->crs.y == s->latDeg);
                }
            REQUIRE(ground > camera.width * camera.height / 4);
            REQUIRE(sky > 0);
        }
}

TEST_CASE("Picking: every traversal and the georef bands give the same point, bit for bit",
          "[picking]") {
    const auto owned = makeRandomTerrain(128, 96, 5, 0.05, 3);
    const auto round = test::makeRoundTerrain(128, 96, 5, 0.05, -121.8, 45.4, 0.0008, 3);
    const PlainGeoReference geo(1.0, 1.0);
    for (const bool isRound : {false, true}) {
        INFO((isRound ? "round" : "flat"));
        const Terrain terrain = isRound ? round->terrain(1.0, 0.13) : owned.terrain();
        const World world = isRound ? round->world(terrain) : World::flat(geo, terrain.frame);
        const Camera camera = obliqueCamera(terrain, world, 48, 36);
        const HitBuffer hits = castFrame(terrain, camera, CastOptions{});
        const GeorefBands bands = georefBands(terrain, world, camera, hits);
        REQUIRE(bands.width == camera.width);
        REQUIRE(bands.height == camera.height);
        for (int y = 0; y < camera.height; ++y)
            for (int x = 0; x < camera.width; ++x) {
                const std::size_t p = std::size_t(y * camera.width + x);
                const auto grid =
                    pickImagePoint(terrain, world, camera, x + 0.5, y + 0.5, Traversal::Grid);
                const auto pyr =
                    pickImagePoint(terrain, world, camera, x + 0.5, y + 0.5, Traversal::Pyramid);
                INFO("pixel " << x << "," << y);
                REQUIRE(grid.has_value() == pyr.has_value());
                REQUIRE(grid.has_value() == hits.hits[p].valid());
                if (!grid) {
                    REQUIRE(std::isnan(bands.lonDeg[p]));
                    REQUIRE(std::isnan(bands.latDeg[p]));
                    REQUIRE(std::isnan(bands.elevation[p]));
                    REQUIRE(std::isnan(bands.distanceMeters[p]));
                    continue;
                }
                REQUIRE(grid->lonDeg == pyr->lonDeg);
                REQUIRE(grid->latDeg == pyr->latDeg);
                REQUIRE(grid->elevation == pyr->elevation);
                REQUIRE(grid->distanceMeters == pyr->distanceMeters);
                REQUIRE(bands.lonDeg[p] == pyr->lonDeg);
                REQUIRE(bands.latDeg[p] == pyr->latDeg);
                REQUIRE(bands.elevation[p] == pyr->elevation);
                REQUIRE(bands.distanceMeters[p] == pyr->distanceMeters);
            }
    }
}

TEST_CASE("Picking: image points off the screen centre and behind the camera", "[picking]") {
    Camera camera;
    camera.width = 200;
    camera.height = 100;
    camera.fovYDeg = 90.0;
    camera.position = glm::dvec3(0.0);
    // Straight ahead is the image centre; 45° up is the top edge.
    auto centre = imagePointFromWorld(camera, {0.0, 10.0, 0.0});
    REQUIRE(centre);
    REQUIRE(centre->x == Approx(100.0));
    REQUIRE(centre->y == Approx(50.0));
    auto top = imagePointFromWorld(camera, {0.0, 10.0, 10.0});
    REQUIRE(top->y == Approx(0.0).margin(1e-9));
    REQUIRE_FALSE(imagePointFromWorld(camera, {0.0, -10.0, 0.0}));
}
