// The viewer's fly-to (CameraFlight): where it starts, where it ends, how it gets
// there, and the pose it aims at.
#include <cmath>

#include <catch2/catch.hpp>

#include <terracast/core/CameraFlight.h>

#include "TerrainFixtures.h"

using namespace terracast;

namespace {

bool samePose(const GeodeticPose& a, const GeodeticPose& b) {
    return a.latDeg == b.latDeg && a.lonDeg == b.lonDeg && a.heightMeters == b.heightMeters &&
           a.headingDeg == b.headingDeg && a.pitchDeg == b.pitchDeg && a.rollDeg == b.rollDeg;
}

}  // namespace

TEST_CASE("CameraFlight: starts at the current pose and lands exactly on the goal", "[flight]") {
    const GeodeticPose from{45.0, 7.0, 3000.0, 350.0, -20.0, 0.0};
    const GeodeticPose to{45.2, 7.1, 1500.0, 10.0, -40.0, 0.0};
    const CameraFlight flight = CameraFlight::between(from, to);
    CHECK(samePose(flight.at(0.0), from));
    CHECK_FALSE(flight.arrived(0.0));
    CHECK_FALSE(flight.arrived(0.999 * flight.seconds));
    CHECK(flight.arrived(flight.seconds));
    CHECK(samePose(flight.at(flight.seconds), to));
    CHECK(samePose(flight.at(10.0 * flight.seconds), to));
}

TEST_CASE("CameraFlight: longer hops take longer, 1 to 4 seconds", "[flight]") {
    const GeodeticPose here{45.0, 7.0, 3000.0, 0.0, -30.0, 0.0};
    GeodeticPose near = here, far = here, antipode = here;
    near.lonDeg += 0.01;
    far.lonDeg += 1.0;
    antipode.lonDeg += 180.0;
    CHECK(CameraFlight::between(here, here).seconds == 1.0);
    const double a = CameraFlight::between(here, near).seconds;
    const double b = CameraFlight::between(here, far).seconds;
    CHECK(a > 1.0);
    CHECK(b > a);
    CHECK(CameraFlight::between(here, antipode).seconds == 4.0);
    // 1 + log10(1 + 100·hop): a 1° hop takes log10(101) s more than none.
    CHECK(b == Approx(1.0 + std::log10(101.0)));
}

TEST_CASE("CameraFlight: eases in and out, rises mid-way and turns the short way round",
          "[flight]") {
    const GeodeticPose from{45.0, 7.0, 1000.0, 350.0, -20.0, 0.0};
    const GeodeticPose to{46.0, 8.0, 3000.0, 10.0, -60.0, 0.0};
    const CameraFlight flight = CameraFlight::between(from, to);
    const double t = flight.seconds;
    // Smoothstep: a tenth of the time covers less than a tenth of the way.
    const GeodeticPose early = flight.at(0.1 * t);
    CHECK(early.latDeg - from.latDeg < 0.1 * (to.latDeg - from.latDeg));
    CHECK(early.latDeg > from.latDeg);
    // Half-way: the mean of the ends, plus a rise of a quarter of the height change.
    const GeodeticPose mid = flight.at(0.5 * t);
    CHECK(mid.latDeg == Approx(45.5));
    CHECK(mid.lonDeg == Approx(7.5));
    CHECK(mid.pitchDeg == Approx(-40.0));
    CHECK(mid.heightMeters == Approx(2000.0 + 0.25 * 2000.0));
    // 350° → 10° turns 20° through north, not 340° back through south.
    CHECK(std::fmod(mid.headingDeg + 360.0, 360.0) == Approx(0.0).margin(1e-9));
    for (double u = 0.0; u < 1.0; u += 0.05) {
        const double h = flight.at(u * t).headingDeg;
        CHECK((h >= 350.0 - 1e-9 || h <= 10.0 + 1e-9 || (h >= 350.0 && h <= 370.0)));
    }
}

TEST_CASE("CameraFlight: towards a point looks down at it from a bounded range", "[flight]") {
    const PlainGeoReference geo(1.0, 1.0, false);
    GridFrame frame;
    const World world = World::flat(geo, frame);
    const GeodeticPose from{0.0, 0.0, 5000.0, 30.0, -10.0, 0.0};
    const double ground = 100.0;
    SECTION("a high camera: range 50 km at most") {
        const CameraFlight f = CameraFlight::towards(world, from, 2000.0, 1000.0, ground, 1e6);
        CHECK(f.to.pitchDeg == Approx(-30.0));
        CHECK(f.to.headingDeg == Approx(30.0));
        CHECK(f.to.heightMeters == Approx(ground + 50e3 * std::sin(glm::radians(30.0))));
    }
    SECTION("a low camera: range 500 m at least, and a steeper pitch is kept") {
        GeodeticPose steep = from;
        steep.pitchDeg = -70.0;
        const CameraFlight f = CameraFlight::towards(world, steep, 2000.0, 1000.0, ground, 10.0);
        CHECK(f.to.pitchDeg == Approx(-70.0));
        CHECK(f.to.heightMeters == Approx(ground + 500.0 * std::sin(glm::radians(70.0))));
    }
}
