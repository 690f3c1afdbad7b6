#include <catch2/catch.hpp>

#include <terracast/core/Shading.h>

using namespace terracast;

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
