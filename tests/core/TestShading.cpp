#include <cmath>
#include <vector>

#include <catch2/catch.hpp>

#include <terracast/core/FrameCast.h>
#include <terracast/core/ImageryLayer.h>
#include <terracast/core/Shading.h>
#include <terracast/core/World.h>

#include "core/CoreTestSupport.h"
#include "core/TerrainFixtures.h"

using namespace terracast;
using namespace terracast::test;

namespace {


}  // namespace

TEST_CASE("Shading: gdaldem color-relief files parse", "[shading]") {
    std::string error;
    const auto ramp = ColorRamp::parse(
        "# comment\n"
        "2000 255 255 255\n"
        "0,0,0,255\n"
        "50% 255:0:0\n"
        "nv 0 0 0 0\n"
        "3000 red\n",
        0.0, 1000.0, error);
    REQUIRE(ramp);
    REQUIRE(ramp->entries().size() == 4);
    REQUIRE(ramp->entries()[0].height == 0.0);
    REQUIRE(ramp->entries()[1].height == 500.0);  // 50% of [0, 1000]
    const glm::vec3 mid = ramp->colorAt(250.0);   // halfway between blue and red
    REQUIRE(mid.x == Approx(0.5f));
    REQUIRE(mid.z == Approx(0.5f));
    REQUIRE(ramp->colorAt(-10.0).z == Approx(1.0f));  // clamped below
    REQUIRE(ramp->colorAt(1e9).x == Approx(1.0f));    // clamped above
}

TEST_CASE("Shading: bad colour ramps name the line", "[shading]") {
    std::string error;
    REQUIRE_FALSE(ColorRamp::parse("100 1 2\n", 0, 1, error));
    REQUIRE(error.find("line 1") != std::string::npos);
    REQUIRE_FALSE(ColorRamp::parse("0 0 0 0\nabc 1 2 3\n", 0, 1, error));
    REQUIRE(error.find("line 2") != std::string::npos);
    REQUIRE_FALSE(ColorRamp::parse("0 0 0 300\n", 0, 1, error));
    REQUIRE_FALSE(ColorRamp::parse("# nothing\n", 0, 1, error));
    REQUIRE_FALSE(ColorRamp::parse("0 purple\n", 0, 1, error));
}

TEST_CASE("Shading: the built-in tint uses blues below sea level only when both exist",
          "[shading]") {
    const ColorRamp land = ColorRamp::hypsometric(100.0, 2000.0);
    const ColorRamp topo = ColorRamp::hypsometric(-4000.0, 3000.0);
    const glm::vec3 sea = topo.colorAt(-2000.0);
    REQUIRE(sea.z > sea.x);
    REQUIRE(land.colorAt(100.0).y > land.colorAt(100.0).z);         // lowland green
    REQUIRE(land.colorAt(2000.0).x > 0.95f);                        // snow
    const ColorRamp coast = ColorRamp::hypsometric(-11.0, 2000.0);  // SRTM sea noise
    REQUIRE(coast.colorAt(-5.0).y > coast.colorAt(-5.0).z);         // not a sea blue
}

TEST_CASE("Shading: imagery replaces the tint where it covers, --shade-imagery 0 keeps its colours",
          "[shading][imagery]") {
    const auto owned = test::makeRandomTerrain(33, 33, 3, 0.0, 2, 25.0);
    const Terrain terrain = owned.terrain();
    const int n = 33;
    // Imagery over the western half only: 12.5 m pixels, sample (0, 0) at sample (0, 0).
    const int iw = 33, ih = 65;
    const auto px = makePixels(iw, ih, [](int c, int r) {
        return glm::u8vec4(std::uint8_t(c * 7), std::uint8_t(r * 3), std::uint8_t(90 + (c ^ r)),
                           255);
    });
    const glm::dvec2 origin(terrain.frame.worldFromGrid({0.0, 0.0, 0.0}));
    const ImageryLayer layer(iw, ih, px.data(),
                             glm::dmat2(glm::dvec2(12.5, 0.0), glm::dvec2(0.0, -12.5)), origin);
    const HitBuffer hits =
        castOrtho(terrain, n, n, [](int x, int y) { return glm::dvec2(x + 0.3, y + 0.6); });
    const PixelRays rays{[&](int x, int y) {
                             return orthoRay(terrain, {x + 0.3, y + 0.6});
                         },
                         [](int, int) { return glm::dvec3(0, 0, -1); }, 0.0, {}};
    ShadingOptions options;
    options.minHeight = -1000;
    options.maxHeight = 2000;
    options.imageryLayers = {layer};
    options.imageryShade = 0.0;
    const RgbImage raw = shadeHits(terrain, rays, hits, options);
    options.imageryShade = 1.0;
    const RgbImage shaded = shadeHits(terrain, rays, hits, options);
    options.imageryLayers.clear();
    const RgbImage tint = shadeHits(terrain, rays, hits, options);
    int covered = 0, darker = 0;
    for (int y = 0; y < n - 1; ++y)
        for (int x = 0; x < n - 1; ++x) {
            const std::size_t p = std::size_t(y * n + x);
            const glm::dvec2 w = glm::dvec2(terrain.frame.worldFromGrid({x + 0.3, y + 0.6, 0.0}));
            const auto sample = layer.bilinear(w);
            if (x + 0.3 < 16.0) {  // inside the imagery, away from its edge
                REQUIRE(sample);
                ++covered;
                for (int k = 0; k < 3; ++k)
                    REQUIRE(int(raw.rgb[3 * p + std::size_t(k)]) ==
                            int(std::lround((*sample)[k] * 255.0f)));
                if (shaded.rgb[3 * p] < raw.rgb[3 * p]) ++darker;
            } else if (x + 0.3 > 17.0) {  // beyond it: the tint
                REQUIRE_FALSE(sample);
                for (int k = 0; k < 3; ++k)
                    REQUIRE(raw.rgb[3 * p + std::size_t(k)] == tint.rgb[3 * p + std::size_t(k)]);
            }
        }
    REQUIRE(covered > 100);
    REQUIRE(darker > covered / 2);  // hillshade (0.3 .. 1) darkens nearly every pixel
}

namespace {

/// A cone (the peak at the grid's centre, `rise` height units per cell of radius) on
/// 30 m cells: every triangle of it has a normal of its own.
OwnedTerrain makeCone(int n, double rise) {
    OwnedTerrain t = makePlaneTerrain(n, n, 0.0, 0.0, 0.0);
    const double c = 0.5 * (n - 1);
    for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i)
            t.grid.set(i, j, float(1000.0 - rise * std::hypot(i - c + 0.31, j - c + 0.17)));
    t.pyramid = OwnedPyramid(t.grid.view(), 2);
    return t;
}

/// The hit of the straight-down ray at grid position (x, y), with its grid point.
std::pair<Hit, glm::dvec3> hitBelow(const Terrain& terrain, double x, double y) {
    TraversalStats stats;
    const GridRay ray = orthoRay(terrain, {x, y});
    const Hit hit = castRay(terrain, ray, Traversal::Pyramid, 0.0f, stats);
    REQUIRE(hit.valid());
    return {hit, hitPointGrid(ray, hit)};
}

/// One grey for every height: the shade alone.
ColorRamp greyRamp() {
    std::string error;
    auto ramp = ColorRamp::parse("0 255 255 255\n", 0, 1, error);
    REQUIRE(ramp);
    return *ramp;
}

}  // namespace

TEST_CASE("Shading: Horn's gradient is exact on a plane, at every stride and at the border",
          "[shading]") {
    const auto owned = makePlaneTerrain(20, 17, 100.0, 0.75, -1.25);
    const HeightField& hf = owned.grid.view();
    for (int stride : {1, 2, 4, 8})
        for (int j = 0; j < 17; ++j)
            for (int i = 0; i < 20; ++i) {
                const auto g = hornGradient(hf, i, j, stride);
                REQUIRE(g);
                REQUIRE(g->x == Approx(0.75).margin(1e-9));
                REQUIRE(g->y == Approx(-1.25).margin(1e-9));
            }
    REQUIRE_FALSE(hornGradient(hf, -1, 0, 1));
    // On a plane the smooth normal is the facets' at any footprint.
    const Terrain terrain = owned.terrain();
    for (double footprint : {0.0, 30.0, 100.0, 1000.0}) {
        const auto [hit, g] = hitBelow(terrain, 7.3, 9.6);
        const glm::dvec3 smooth = shadingNormal(terrain, hit, g, footprint, false);
        const glm::dvec3 flat = shadingNormal(terrain, hit, g, footprint, true);
        REQUIRE(glm::length(smooth - flat) < 1e-9);
    }
}

TEST_CASE("Shading: smooth normals are continuous across triangle and cell edges, flat ones jump",
          "[shading]") {
    const auto owned = makeCone(33, 12.0);
    const Terrain terrain = owned.terrain();
    const double eps = 1e-4;
    double smoothJump = 0, flatJump = 0;
    int edges = 0;
    for (int j = 2; j < 30; ++j)
        for (int i = 2; i < 30; ++i) {
            // The diagonal of cell (i, j), and the edge between cells (i, j) and (i + 1, j).
            const glm::dvec2 across[2][2] = {
                {{i + 0.4 + eps, j + 0.4 - eps}, {i + 0.4 - eps, j + 0.4 + eps}},
                {{i + 1.0 - eps, j + 0.3}, {i + 1.0 + eps, j + 0.3}}};
            for (const auto& pair : across) {
                const auto [ha, ga] = hitBelow(terrain, pair[0].x, pair[0].y);
                const auto [hb, gb] = hitBelow(terrain, pair[1].x, pair[1].y);
                REQUIRE((ha.i != hb.i || ha.triangle != hb.triangle));  // two triangles
                smoothJump =
                    std::max(smoothJump, glm::length(shadingNormal(terrain, ha, ga, 0, false) -
                                                     shadingNormal(terrain, hb, gb, 0, false)));
                flatJump = std::max(flatJump, glm::length(shadingNormal(terrain, ha, ga, 0, true) -
                                                          shadingNormal(terrain, hb, gb, 0, true)));
                ++edges;
            }
        }
    INFO("largest jump of the normal across " << edges << " edges: smooth " << smoothJump
                                              << ", flat " << flatJump);
    REQUIRE(smoothJump < 1e-3);  // O(eps) · curvature
    REQUIRE(flatJump > 0.02);
}

TEST_CASE("Shading: --flat-shading shades each triangle with its own normal, as before",
          "[shading]") {
    const auto owned = makeCone(33, 12.0);
    const Terrain terrain = owned.terrain();
    // 4 × 4 rays per cell, none on an edge.
    const int n = 32 * 4;
    auto at = [](int x, int y) { return glm::dvec2((x + 0.5) / 4.0, (y + 0.5) / 4.0); };
    const HitBuffer hits = castOrtho(terrain, n, n, at);
    const PixelRays rays{[&](int x, int y) { return orthoRay(terrain, at(x, y)); },
                         [](int, int) { return glm::dvec3(0, 0, -1); }, 0.0, {}};
    ShadingOptions options;
    options.ramp = greyRamp();
    options.flatShading = true;
    const RgbImage flat = shadeHits(terrain, rays, hits, options);
    options.flatShading = false;
    const RgbImage smooth = shadeHits(terrain, rays, hits, options);
    // The sun as shadeHits places it (azimuth 315°, altitude 45°; north is +y).
    const double az = glm::radians(315.0), alt = glm::radians(45.0);
    const glm::dvec3 sun(std::cos(alt) * std::sin(az), std::cos(alt) * std::cos(az), std::sin(alt));
    int varying = 0;
    for (int y = 0; y < n; ++y)
        for (int x = 0; x < n; ++x) {
            const std::size_t p = std::size_t(y * n + x);
            const Hit& hit = hits.hits[p];
            REQUIRE(hit.valid());
            // The facet's normal from its three corners in the world frame.
            auto corner = [&](int di, int dj) {
                return terrain.frame.worldFromGrid(
                    {double(hit.i + di), double(hit.j + dj),
                     double(owned.grid.view().at(hit.i + di, hit.j + dj))});
            };
            glm::dvec3 facet =
                glm::cross((hit.triangle == 0 ? corner(1, 0) : corner(0, 1)) - corner(0, 0),
                           corner(1, 1) - corner(0, 0));
            facet = glm::normalize(facet.z < 0 ? -facet : facet);
            const double shade = 0.30 + 0.70 * std::max(0.0, glm::dot(facet, sun));
            REQUIRE(int(flat.rgb[3 * p]) == int(std::lround(shade * 255.0)));
            // Within one cell the smooth shade varies from ray to ray.
            if (x % 4 != 0 && smooth.rgb[3 * p] != smooth.rgb[3 * p - 3]) ++varying;
        }
    REQUIRE(varying > n * n / 4 / 2);
}

TEST_CASE(
    "Shading: far away the smooth normal follows the footprint, so a fine ripple shades "
    "without stripes while the hits stay the same",
    "[shading]") {
    // A fine ripple (periods 3.3 and 4.8 cells) on 10 m cells, 10 km wide and 41 km
    // deep, seen from its southern edge 800 m up: pixels far away cover many cells.
    const int w = 1024, h = 4096;
    OwnedTerrain owned = makePlaneTerrain(w, h, 0.0, 0.0, 0.0, 10.0, 3);
    for (int j = 0; j < h; ++j)
        for (int i = 0; i < w; ++i)
            owned.grid.set(i, j, float(6.0 * std::sin(1.9 * i) * std::cos(1.3 * j)));
    owned.pyramid = OwnedPyramid(owned.grid.view(), 3);
    const Terrain terrain = owned.terrain();
    Camera camera;
    camera.width = 320;
    camera.height = 160;
    camera.fovYDeg = 30;
    camera.position = terrain.frame.worldFromGrid({w / 2.0, h + 10.0, 800.0});
    camera.forward = glm::normalize(glm::dvec3(0.0, 1.0, -0.05));  // north (rows run south)
    camera.right = glm::normalize(glm::cross(camera.forward, glm::dvec3(0, 0, 1)));
    camera.up = glm::cross(camera.right, camera.forward);
    const HitBuffer hits = castFrame(terrain, camera, {});
    ShadingOptions options;
    options.ramp = greyRamp();
    options.north = {0, 1, 0};
    options.flatShading = true;
    const RgbImage flat = shadeFrame(terrain, camera, hits, options);
    options.flatShading = false;
    const RgbImage smooth = shadeFrame(terrain, camera, hits, options);
    // Stripe energy: the mean difference between horizontal neighbours beyond 15 km
    // (a pixel there spans 5 cells and more).
    auto stripes = [&](const RgbImage& img) {
        double sum = 0;
        int n = 0;
        for (int y = 0; y < camera.height; ++y)
            for (int x = 0; x + 1 < camera.width; ++x) {
                const std::size_t p = std::size_t(y * camera.width + x);
                if (!(hits.hits[p].t > 15e3f && hits.hits[p + 1].t > 15e3f)) continue;
                if (!std::isfinite(hits.hits[p].t) || !std::isfinite(hits.hits[p + 1].t)) continue;
                sum += std::abs(int(img.rgb[3 * p]) - int(img.rgb[3 * p + 3]));
                ++n;
            }
        REQUIRE(n > 1000);
        return sum / n;
    };
    const double flatStripes = stripes(flat), smoothStripes = stripes(smooth);
    INFO("mean horizontal neighbour difference far away: flat " << flatStripes << ", smooth "
                                                                << smoothStripes << " levels");
    REQUIRE(flatStripes > 20.0);
    REQUIRE(smoothStripes < 0.2 * flatStripes);
}

TEST_CASE("Shading: sub-pixel samples are stratified, inside their pixel and deterministic",
          "[shading][samples]") {
    REQUIRE(validSampleCount(1));
    REQUIRE(validSampleCount(4));
    REQUIRE(validSampleCount(64));
    REQUIRE_FALSE(validSampleCount(0));
    REQUIRE_FALSE(validSampleCount(3));
    REQUIRE_FALSE(validSampleCount(81));
    REQUIRE(subpixelPoint(7, 3, 0, 1) == glm::dvec2(7.5, 3.5));
    for (int samples : {4, 9, 16}) {
        const int side = int(std::lround(std::sqrt(samples)));
        for (int y = 0; y < 5; ++y)
            for (int x = 0; x < 5; ++x)
                for (int k = 0; k < samples; ++k) {
                    const glm::dvec2 p = subpixelPoint(x, y, k, samples);
                    REQUIRE(p == subpixelPoint(x, y, k, samples));
                    REQUIRE(int(std::floor((p.x - x) * side)) == k % side);
                    REQUIRE(int(std::floor((p.y - y) * side)) == k / side);
                }
        // The jitter differs between pixels (no shared pattern to alias with).
        REQUIRE(subpixelPoint(0, 0, 1, samples).x - 0.0 != subpixelPoint(1, 0, 1, samples).x - 1.0);
    }
}

TEST_CASE("Shading: sub-pixel rays hit what every traversal hits, the centres are castFrame's",
          "[shading][samples]") {
    const auto owned = makeRandomTerrain(65, 65, 11, 0.05);
    const auto round = makeRoundTerrain(65, 65, 12, 0.05, 7.0, 46.0, 0.001);
    const PlainGeoReference geo;
    for (const bool isRound : {false, true}) {
        const Terrain terrain = isRound ? round->terrain() : owned.terrain();
        const World world = isRound ? round->world(terrain) : World::flat(geo, terrain.frame);
        GeodeticPose pose{0.0, 0.0, terrain.pyramid.root().max + 700.0, 8.0, -35.0, 3.0};
        if (isRound) {  // 300 m south of the grid's southern edge, a fifth of the way across
            const glm::dvec3 edge = world.lonLatHeightFromWorld(world.worldFromGrid(
                {0.2 * terrain.heights.cellsX(), terrain.heights.cellsY(), 0.0}));
            pose.latDeg = edge.y - 300.0 / 111e3;
            pose.lonDeg = edge.x;
        } else {  // PlainGeoReference: "lat" is world y, "lon" world x
            pose.latDeg =
                terrain.frame.worldFromGrid({0.0, terrain.heights.cellsY(), 0.0}).y - 300.0;
            pose.lonDeg = 150.0;
        }
        const Camera camera = cameraFromPose(world, pose, 50.0, 64, 48);
        INFO((isRound ? "round" : "flat"));
        requireSameHits(castFrameSample(terrain, camera, 0, 1, Traversal::Pyramid),
                        castFrame(terrain, camera, {}));
        int hit = 0;
        for (int k : {0, 3}) {
            const HitBuffer grid = castFrameSample(terrain, camera, k, 4, Traversal::Grid);
            requireSameHits(grid, castFrameSample(terrain, camera, k, 4, Traversal::Pyramid));
            for (const Hit& h : grid.hits) hit += h.valid();
        }
        REQUIRE(hit > 64 * 48 / 2);
    }
}

TEST_CASE("Shading: 4 samples per pixel come closer to a 64-sample reference at edges than one",
          "[shading][samples]") {
    // A cone against the sky, seen from the side: its silhouette and shading edges.
    const auto owned = makeCone(65, 40.0);
    const Terrain terrain = owned.terrain();
    Camera camera;
    camera.width = 96;
    camera.height = 64;
    camera.fovYDeg = 40;
    camera.position = terrain.frame.worldFromGrid({32.0, 120.0, 700.0});
    camera.forward = glm::normalize(glm::dvec3(0.0, 1.0, 0.08));
    camera.right = glm::normalize(glm::cross(camera.forward, glm::dvec3(0, 0, 1)));
    camera.up = glm::cross(camera.right, camera.forward);
    const HitBuffer hits = castFrame(terrain, camera, {});
    ShadingOptions options;
    options.minHeight = -500;
    options.maxHeight = 1000;
    options.flatShading = true;  // facets: hard edges inside the cone as well
    const RgbImage reference =
        shadeFrameSampled(terrain, camera, hits, options, 64, Traversal::Pyramid);
    // The stair steps: pixels whose 3 × 3 neighbourhood holds sky and terrain.
    std::vector<std::size_t> edge;
    for (int y = 1; y + 1 < camera.height; ++y)
        for (int x = 1; x + 1 < camera.width; ++x) {
            int ground = 0;
            for (int dy = -1; dy <= 1; ++dy)
                for (int dx = -1; dx <= 1; ++dx)
                    ground += hits.hits[std::size_t((y + dy) * camera.width + x + dx)].valid();
            if (ground > 0 && ground < 9) edge.push_back(std::size_t(y * camera.width + x));
        }
    REQUIRE(edge.size() > 100);
    auto error = [&](int samples) {
        const RgbImage img =
            shadeFrameSampled(terrain, camera, hits, options, samples, Traversal::Pyramid);
        double sum = 0;
        for (std::size_t p : edge)
            for (std::size_t c = 3 * p; c < 3 * p + 3; ++c)
                sum += std::abs(int(img.rgb[c]) - int(reference.rgb[c]));
        return sum / double(3 * edge.size());
    };
    REQUIRE(shadeFrameSampled(terrain, camera, hits, options, 1, Traversal::Pyramid).rgb ==
            shadeFrame(terrain, camera, hits, options).rgb);
    const double one = error(1), four = error(4);
    INFO("mean difference from 64 samples: 1 sample " << one << ", 4 samples " << four);
    REQUIRE(one > 5.0);
    REQUIRE(four < 0.7 * one);  // 4 stratified rays: about half (0.54 here)
}
