#include <cmath>
#include <vector>

#include <catch2/catch.hpp>

#include <terracast/core/ImageryLayer.h>
#include <terracast/core/Shading.h>

#include "core/CoreTestSupport.h"
#include "core/TerrainFixtures.h"

using namespace terracast;
using namespace terracast::test;

namespace {


// 10 m pixels, rows running south, sample (0, 0) at world (100, 200).
const glm::dmat2 kXyFromSample(glm::dvec2(10.0, 0.0), glm::dvec2(0.0, -10.0));
const glm::dvec2 kOffset(100.0, 200.0);

glm::dvec2 worldOf(double c, double r) { return kXyFromSample * glm::dvec2(c, r) + kOffset; }

}  // namespace

TEST_CASE("Imagery: bilinear returns the samples at their centres and is exact on affine colours",
          "[imagery]") {
    // R and G are affine in (c, r): bilinear interpolation must reproduce them exactly.
    const auto px = makePixels(6, 5, [](int c, int r) {
        return glm::u8vec4(std::uint8_t(10 + 30 * c), std::uint8_t(200 - 40 * r),
                           std::uint8_t((c * 7 + r * 13) % 256), 255);
    });
    const ImageryLayer layer(6, 5, px.data(), kXyFromSample, kOffset);
    for (int r = 0; r < 5; ++r)
        for (int c = 0; c < 6; ++c) {
            const auto s = layer.bilinear(worldOf(c, r));
            REQUIRE(s);
            REQUIRE(s->x * 255.0f == Approx(10 + 30 * c).margin(1e-3));
            REQUIRE(s->z * 255.0f == Approx((c * 7 + r * 13) % 256).margin(1e-3));
            REQUIRE(s->w == Approx(1.0f));
        }
    for (double c : {0.25, 1.5, 3.8, 4.99})
        for (double r : {0.1, 2.5, 3.75}) {
            const auto s = layer.bilinear(worldOf(c, r));
            REQUIRE(s);
            REQUIRE(s->x * 255.0f == Approx(10 + 30 * c).margin(1e-3));
            REQUIRE(s->y * 255.0f == Approx(200 - 40 * r).margin(1e-3));
        }
}

TEST_CASE("Imagery: transparent samples do not bleed, and outside the image there is none",
          "[imagery]") {
    // Left column transparent red, the rest opaque blue.
    const auto px = makePixels(4, 3, [](int c, int) {
        return c == 0 ? glm::u8vec4(255, 0, 0, 0) : glm::u8vec4(0, 0, 255, 255);
    });
    const ImageryLayer layer(4, 3, px.data(), kXyFromSample, kOffset);
    REQUIRE_FALSE(layer.bilinear(worldOf(0.0, 1.0)));  // alpha 0 exactly on the sample
    const auto between = layer.bilinear(worldOf(0.25, 1.0));
    REQUIRE(between);
    REQUIRE(between->x == 0.0f);  // no red from the transparent sample
    REQUIRE(between->z == Approx(1.0f));
    REQUIRE(between->w == Approx(0.25f));
    // Outside the samples the image fades out over half a pixel, then ends.
    const auto edge = layer.bilinear(worldOf(3.5, 1.0));
    REQUIRE(edge);
    REQUIRE(edge->w == Approx(0.5f));
    REQUIRE_FALSE(layer.bilinear(worldOf(4.0, 1.0)));
    REQUIRE_FALSE(layer.bilinear(worldOf(2.0, -1.0)));
    REQUIRE_FALSE(ImageryLayer().bilinear(worldOf(1, 1)));
}

TEST_CASE("Imagery: later layers lie on top, where none covers, alpha is 0", "[imagery]") {
    const auto red = makePixels(4, 4, [](int, int) { return glm::u8vec4(255, 0, 0, 255); });
    const auto halfGreen = makePixels(2, 2, [](int, int) { return glm::u8vec4(0, 255, 0, 128); });
    const ImageryLayer below(4, 4, red.data(), kXyFromSample, kOffset);
    const ImageryLayer above(2, 2, halfGreen.data(), kXyFromSample, kOffset);
    const glm::vec4 both = compositeImagery({below, above}, worldOf(0.5, 0.5));
    REQUIRE(both.w == Approx(1.0f));
    REQUIRE(both.y == Approx(128.0f / 255.0f).margin(1e-3));
    REQUIRE(both.x == Approx(1.0f - 128.0f / 255.0f).margin(1e-3));
    const glm::vec4 onlyBelow = compositeImagery({below, above}, worldOf(3.0, 3.0));
    REQUIRE(onlyBelow.x == Approx(1.0f));
    REQUIRE(compositeImagery({below, above}, worldOf(20.0, 20.0)).w == 0.0f);
    REQUIRE(compositeImagery({}, worldOf(1.0, 1.0)).w == 0.0f);
}
