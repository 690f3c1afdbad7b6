// render --peaks, --labels, --labels-out and --viewshed-from: what the user gets in
// the image and the GeoJSON, and the errors.
#include <cmath>
#include <fstream>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "CliSupport.h"
#include "ImageSupport.h"
#include "RasterSupport.h"
#include "RidgeSupport.h"
#include "io/IoTestSupport.h"

using namespace terracast::test;

TEST_CASE("render --peaks labels the summit in view and not the one behind the ridge",
          "[labels]") {
    TempDir dir;
    const std::string dem = ridgeDem(dir);
    const Raster r = readRaster(dem);
    const std::string out = dir.file("view.png"), list = dir.file("labels.geojson");
    const auto res = runTerracast("render " + quote(dem) + " --cache-dir " +
                                  quote(dir.file("cache")) + " " + ridgeCameraArgs(r) +
                                  " --peaks 200 --labels-out " + quote(list) + " -o " + quote(out));
    INFO(res.output);
    REQUIRE(res.exitCode == 0);
    std::ifstream f(list);
    REQUIRE(f);
    const auto js = nlohmann::json::parse(f);
    CHECK(js.at("type") == "FeatureCollection");
    std::vector<double> elevations;
    for (const auto& feature : js.at("features")) {
        const auto& p = feature.at("properties");
        elevations.push_back(p.at("elevation_m").get<double>());
        CHECK(p.at("distance_m").get<double>() > 0.0);
        const double az = p.at("azimuth_deg").get<double>();
        CHECK((az < 45.0 || az > 315.0));  // north of the camera
        const auto pixel = p.at("pixel");
        CHECK(pixel[0].get<double>() >= 0.0);
        CHECK(pixel[0].get<double>() < 480.0);
    }
    // The 1400 m summit is listed; the 1050 m one behind the ridge is not (the ridge's
    // flat top is a summit of its own, at 1000 m).
    CHECK(std::count_if(elevations.begin(), elevations.end(),
                        [](double e) { return std::abs(e - 1400.0) < 1.0; }) == 1);
    CHECK(std::count_if(elevations.begin(), elevations.end(),
                        [](double e) { return std::abs(e - 1050.0) < 1.0; }) == 0);
}

TEST_CASE("render --labels names the points of a file, and refuses a missing field", "[labels]") {
    TempDir dir;
    const std::string dem = ridgeDem(dir);
    const Raster r = readRaster(dem);
    const std::string csv = ridgePeaksCsv(dir, r, "peaks.csv");
    const std::string common = "render " + quote(dem) + " --cache-dir " + quote(dir.file("cache")) +
                               " " + ridgeCameraArgs(r) + " ";
    const std::string list = dir.file("labels.geojson"), out = dir.file("view.png");
    const auto res = runTerracast(common + "--labels " + quote(csv) + " --labels-out " +
                                  quote(list) + " -o " + quote(out));
    INFO(res.output);
    REQUIRE(res.exitCode == 0);
    std::ifstream f(list);
    const auto js = nlohmann::json::parse(f);
    REQUIRE(js.at("features").size() == 1);
    CHECK(js["features"][0]["properties"]["name"] == "Front Peak");
    CHECK(js["features"][0]["properties"]["labelled"] == true);
    // The label is drawn: the image differs from one without it.
    const std::string plain = dir.file("plain.png");
    REQUIRE(runTerracast(common + "-o " + quote(plain)).exitCode == 0);
    CHECK(readImage8(out).pixels != readImage8(plain).pixels);

    const std::string bad = dir.file("bad.png");
    const auto missing =
        runTerracast(common + "--labels " + quote(csv) + " --label-field title -o " + quote(bad));
    CHECK(missing.exitCode == 1);
    CHECK(missing.output.find("title") != std::string::npos);
    CHECK_FALSE(std::filesystem::exists(bad));
}

TEST_CASE("render --viewshed-from tints the view, and an observer off the DEM is an error",
          "[labels][viewshed]") {
    TempDir dir;
    const std::string dem = ridgeDem(dir);
    const Raster r = readRaster(dem);
    const std::string common = "render " + quote(dem) + " --cache-dir " + quote(dir.file("cache")) +
                               " " + ridgeCameraArgs(r) + " ";
    const std::string tinted = dir.file("tinted.png"), plain = dir.file("plain.png");
    const auto res = runTerracast(common + "--viewshed-from " + latLon(latLonOf(r, 64, 110), 2.0) +
                                  " -o " + quote(tinted));
    INFO(res.output);
    REQUIRE(res.exitCode == 0);
    CHECK(res.output.find("of the terrain in view is seen") != std::string::npos);
    REQUIRE(runTerracast(common + "-o " + quote(plain)).exitCode == 0);
    CHECK(readImage8(tinted).pixels != readImage8(plain).pixels);
    const std::string bad = dir.file("bad.png");
    const auto off = runTerracast(common + "--viewshed-from 10,10 -o " + quote(bad));
    CHECK(off.exitCode == 1);
    CHECK(off.output.find("outside the DEM") != std::string::npos);
    CHECK_FALSE(std::filesystem::exists(bad));
}
