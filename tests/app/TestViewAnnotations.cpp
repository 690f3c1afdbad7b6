// render --peaks, --labels, --labels-out and --viewshed-from: what the user gets in
// the image and the GeoJSON, and the errors.
#include <cmath>
#include <fstream>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "CliSupport.h"
#include "ImageSupport.h"
#include "RasterSupport.h"
#include "io/IoTestSupport.h"

using namespace terracast::test;

namespace {

/// A 30 m UTM 32N DEM: a plain at 500 m, a ridge 1000 m high across rows 60..63,
/// a summit of 1400 m in front of it (row 100) and one of 1050 m behind it (row 20):
/// from cameraArgs' camera the line to that one passes 26 m below the ridge's top.
std::string ridgeDem(const TempDir& dir) {
    const int w = 128, h = 128;
    std::vector<float> v(std::size_t(w * h), 500.0f);
    auto bump = [&](int ci, int cj, double top, double radius) {
        for (int j = 0; j < h; ++j)
            for (int i = 0; i < w; ++i) {
                const double r2 = (i - ci) * (i - ci) + (j - cj) * (j - cj);
                float& s = v[std::size_t(j * w + i)];
                s = std::max(s, float(500.0 + (top - 500.0) * std::exp(-r2 / (radius * radius))));
            }
    };
    for (int j = 60; j <= 63; ++j)
        for (int i = 0; i < w; ++i) v[std::size_t(j * w + i)] = 1000.0f;
    bump(40, 100, 1400.0, 6.0);
    bump(90, 20, 1050.0, 6.0);
    const double gt[6] = {500000.0, 30.0, 0.0, 5000000.0, 0.0, -30.0};
    const std::string path = dir.file("ridge.tif");
    writeGeoTiff(path, w, h, v, 32632, gt);
    return path;
}

/// A camera south of the DEM, 700 m up, looking north.
std::string cameraArgs(const Raster& dem) {
    const glm::dvec2 south = latLonOf(dem, 64, 200);
    return "--camera " + latLon(south, 700.0) + ",0,-4,0 --fov 50 --size 480x300";
}

}  // namespace

TEST_CASE("render --peaks labels the summit in view and not the one behind the ridge",
          "[labels]") {
    TempDir dir;
    const std::string dem = ridgeDem(dir);
    const Raster r = readRaster(dem);
    const std::string out = dir.file("view.png"), list = dir.file("labels.geojson");
    const auto res = runTerracast("render " + quote(dem) + " --cache-dir " +
                                  quote(dir.file("cache")) + " " + cameraArgs(r) +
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

TEST_CASE("render --labels names the points of a file, and refuses a missing field",
          "[labels]") {
    TempDir dir;
    const std::string dem = ridgeDem(dir);
    const Raster r = readRaster(dem);
    const glm::dvec2 front = latLonOf(r, 40, 100), behind = latLonOf(r, 90, 20);
    const std::string csv = dir.file("peaks.csv");
    {
        std::ofstream f(csv);
        f.precision(12);
        f << "name,lon,lat\nFront Peak," << front.y << "," << front.x << "\nHidden Peak,"
          << behind.y << "," << behind.x << "\n";
    }
    const std::string common = "render " + quote(dem) + " --cache-dir " +
                               quote(dir.file("cache")) + " " + cameraArgs(r) + " ";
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
    const auto missing = runTerracast(common + "--labels " + quote(csv) +
                                      " --label-field title -o " + quote(bad));
    CHECK(missing.exitCode == 1);
    CHECK(missing.output.find("title") != std::string::npos);
    CHECK_FALSE(std::filesystem::exists(bad));
}

TEST_CASE("render --viewshed-from tints the view, and an observer off the DEM is an error",
          "[labels][viewshed]") {
    TempDir dir;
    const std::string dem = ridgeDem(dir);
    const Raster r = readRaster(dem);
    const std::string common = "render " + quote(dem) + " --cache-dir " +
                               quote(dir.file("cache")) + " " + cameraArgs(r) + " ";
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
