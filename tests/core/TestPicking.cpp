#include <cmath>

#include <catch2/catch.hpp>

#include <terracast/core/Picking.h>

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
Camera obliqueCamera(const Terrain& terrain, const GeoReference& geo, double exaggeration,
                     int width, int height) {
    const double top = terrain.pyramid.root().max;
    const double southEdge = terrain.frame.worldFromGrid({0.0, terrain.heights.cellsY(), 0.0}).y;
    // PlainGeoReference: "lat" is world y, "lon" world x.
    const GeodeticPose pose{southEdge - 300.0, 150.0, top + 700.0 / exaggeration, 8.0, -35.0, 3.0};
    return cameraFromPose(geo, pose, exaggeration, 50.0, width, height);
}

}  // namespace

TEST_CASE("Picking: surface points lie on the surface and project back to their pixel centre",
          "[picking]") {
    const auto owned = makeRandomTerrain(96, 80, 11, 0.03);
    const PlainGeoReference geo;
    for (double exaggeration : {1.0, 2.5}) {
        Terrain terrain = owned.terrain();
        terrain.frame.exaggeration = exaggeration;
        const Camera camera = obliqueCamera(terrain, geo, exaggeration, 64, 48);
        const HitBuffer hits = castFrame(terrain, camera, CastOptions{});
        int ground = 0, sky = 0;
        for (int y = 0; y < camera.height; ++y)
            for (int x = 0; x < camera.width; ++x) {
                const Hit& hit = hits.hits[std::size_t(y * camera.width + x)];
                const auto s = surfacePoint(terrain, geo, camera, x + 0.5, y + 0.5, hit);
                REQUIRE(s.has_value() == hit.valid());
                if (!s) {
                    ++sky;
                    continue;
                }
                ++ground;
                INFO("pixel " << x << "," << y << " exaggeration " << exaggeration);
                REQUIRE(s->cellI == hit.i);
                REQUIRE(s->cellJ == hit.j);
                // Elevation: the DEM's surface at the point, not exaggerated.
                REQUIRE(s->elevation ==
                        Approx(surfaceAt(terrain.heights, s->grid.x, s->grid.y)).margin(1e-6));
                // Back through the camera to the pixel centre.
                glm::dvec3 w = geo.worldFromLonLatHeight({s->lonDeg, s->latDeg, s->elevation});
                w.z *= exaggeration;
                const auto p = imagePointFromWorld(camera, w);
                REQUIRE(p);
                REQUIRE(p->x == Approx(x + 0.5).margin(1e-6));
                REQUIRE(p->y == Approx(y + 0.5).margin(1e-6));
                // Distance: unexaggerated, so the ray distance only when exaggeration is 1.
                glm::dvec3 eye = camera.position;
                eye.z /= exaggeration;
                REQUIRE(s->distanceMeters == Approx(glm::length(s->world - eye)).epsilon(1e-12));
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
    const PlainGeoReference geo(1.0, 1.0);
    const Terrain terrain = owned.terrain();
    const Camera camera = obliqueCamera(terrain, geo, 1.0, 48, 36);
    const HitBuffer hits = castFrame(terrain, camera, CastOptions{});
    const GeorefBands bands = georefBands(terrain, geo, camera, hits);
    REQUIRE(bands.width == camera.width);
    REQUIRE(bands.height == camera.height);
    for (int y = 0; y < camera.height; ++y)
        for (int x = 0; x < camera.width; ++x) {
            const std::size_t p = std::size_t(y * camera.width + x);
            const auto grid =
                pickImagePoint(terrain, geo, camera, x + 0.5, y + 0.5, Traversal::Grid);
            const auto pyr =
                pickImagePoint(terrain, geo, camera, x + 0.5, y + 0.5, Traversal::Pyramid);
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
