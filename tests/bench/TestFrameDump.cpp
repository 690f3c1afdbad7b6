// A frame dumped by `terracast bench --dump-frames` must come back to castcost as it
// was written, or castcost's counts describe another frame.
#include <fstream>

#include <catch2/catch.hpp>

#include <terracast/bench/FrameDump.h>

#include "io/IoTestSupport.h"

using namespace terracast;

TEST_CASE("FrameDump: a dump round-trips bit-exactly", "[bench]") {
    test::TempDir dir;
    bench::FrameDump dump;
    dump.cachePath = "/some/where/cache.tcache";
    dump.frame.xyFromGrid = glm::dmat2(30.1, 0.25, -0.5, -29.9);
    dump.frame.xyOffset = glm::dvec2(-1234.5, 6789.25);
    dump.frame.exaggeration = 2.5;
    dump.camera.position = glm::dvec3(0.1, -2.0 / 3.0, 1e5 + 0.3);
    dump.camera.forward = glm::dvec3(0, 1, 0);
    dump.camera.right = glm::dvec3(1, 0, 0);
    dump.camera.up = glm::dvec3(0, 0, 1);
    dump.camera.fovYDeg = 45.0 / 7.0;
    dump.camera.width = 3;
    dump.camera.height = 2;
    dump.startDistance = {0.5f, 1.0f / 3.0f, 7.0f, 1e9f, 0.0f, 2.25f};
    REQUIRE(bench::writeFrameDump(dir.path().string(), "cam", dump));

    SECTION("with the start distances") {
        auto back = bench::readFrameDump(dir.path().string(), "cam", true);
        REQUIRE(back);
        CHECK(back->cachePath == dump.cachePath);
        CHECK(back->frame.xyFromGrid == dump.frame.xyFromGrid);
        CHECK(back->frame.xyOffset == dump.frame.xyOffset);
        CHECK(back->frame.exaggeration == dump.frame.exaggeration);
        CHECK(back->camera.position == dump.camera.position);
        CHECK(back->camera.forward == dump.camera.forward);
        CHECK(back->camera.fovYDeg == dump.camera.fovYDeg);
        CHECK(back->camera.width == 3);
        CHECK(back->camera.height == 2);
        CHECK(back->startDistance == dump.startDistance);
    }
    SECTION("without them") {
        auto back = bench::readFrameDump(dir.path().string(), "cam", false);
        REQUIRE(back);
        CHECK(back->startDistance.empty());
    }
}

TEST_CASE("FrameDump: a missing, foreign or short dump is an error naming the file", "[bench]") {
    test::TempDir dir;
    const std::string base = dir.file("cam");
    SECTION("missing") {
        auto r = bench::readFrameDump(dir.path().string(), "cam", false);
        REQUIRE_FALSE(r);
        CHECK_THAT(r.error(), Catch::Contains("cam.json"));
    }
    SECTION("not a dump") {
        std::ofstream(base + ".json") << "{\"cache\": 3}";
        auto r = bench::readFrameDump(dir.path().string(), "cam", false);
        REQUIRE_FALSE(r);
        CHECK_THAT(r.error(), Catch::Contains("not a frame dump"));
    }
    SECTION("start distances short") {
        bench::FrameDump dump;
        dump.camera.width = 4;
        dump.camera.height = 4;
        REQUIRE(bench::writeFrameDump(dir.path().string(), "cam", dump));
        std::ofstream(base + ".start.f32", std::ios::binary) << "abcd";
        auto r = bench::readFrameDump(dir.path().string(), "cam", true);
        REQUIRE_FALSE(r);
        CHECK_THAT(r.error(), Catch::Contains("cam.start.f32"));
    }
}
