#include <cmath>
#include <vector>

#include <catch2/catch.hpp>

#include <terracast/core/FrameCast.h>
#include <terracast/core/ImageryLayer.h>
#include <terracast/core/Shading.h>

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
                         [](int, int) { return glm::dvec3(0, 0, -1); }, {}};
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
