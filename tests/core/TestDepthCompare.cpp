#include <limits>

#include <catch2/catch.hpp>

#include <terracast/core/DepthCompare.h>

using namespace terracast;

TEST_CASE("DepthCompare: counts class and distance mismatches separately", "[depth]") {
    const float inf = std::numeric_limits<float>::infinity();
    const std::vector<float> a{100.0f, 100.0f, inf, inf, 5000.0f, 1.0f};
    const std::vector<float> b{100.005f, 100.02f, inf, 7.0f, 5000.4f, 1.0f};
    const DepthAgreement d = compareDepths(a, b);
    CHECK(d.pixels == 6);
    CHECK(d.classMismatch == 1);  // pixel 3: sky against a hit
    CHECK(d.bothHit == 4);
    CHECK(d.distanceMismatch == 1);  // pixel 1: 2e-4 relative; pixel 4 is 8e-5
    CHECK(d.fraction() == Approx(4.0 / 6.0));
    CHECK(compareDepths(a, a).fraction() == 1.0);
}
