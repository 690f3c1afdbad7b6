// Issue 15, cameras: every camera terracast writes reads back (a global DEM's
// default view once sat at latitude -272.6°), and the default view fills the
// image with the data: the globe seen from above for a global DEM, the data's
// pyramid boxes (not the grid's bounding box) centred for a regional one.

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>
#include <catch2/catch.hpp>

#include "CliSupport.h"
#include "ImageSupport.h"
#include "io/IoTestSupport.h"

using namespace terracast::test;
namespace fs = std::filesystem;

namespace {

nlohmann::json readJson(const std::string& path) {
    std::ifstream in(path);
    std::stringstream text;
    text << in.rdbuf();
    return nlohmann::json::parse(text.str());
}

struct Coverage {
    double fraction = 0;  ///< pixels with terrain
    int rows = 0;         ///< rows with any terrain
};

Coverage coverage(const std::string& exr, int w, int h) {
    const auto d = readDepth(exr, w, h);
    Coverage c;
    int ground = 0;
    for (int y = 0; y < h; ++y) {
        bool any = false;
        for (int x = 0; x < w; ++x)
            if (std::isfinite(d[std::size_t(y * w + x)])) ++ground, any = true;
        c.rows += any;
    }
    c.fraction = double(ground) / double(w * h);
    return c;
}

}  // namespace

TEST_CASE("the default camera of a global DEM reads back, and the globe fills the image",
          "[cli][camera][realdata]") {
    const auto etopo = dataFile("dem/geographic/ETOPO1_Ice_g_geotiff.resampled-1deg.tif");
    if (etopo.empty()) return;
    TempDir dir;
    for (const std::string earth : {"round", "flat"}) {
        const auto png = dir.file(earth + ".png"), kml = dir.file(earth + ".kml"),
                   exr = dir.file(earth + ".exr");
        auto r = runTerracast("render " + quote(etopo) + " --no-cache --earth " + earth +
                              " --size 320x180 --georef --kml " + quote(kml) + " --depth " +
                              quote(exr) + " -o " + quote(png));
        INFO(earth << ": " << r.output);
        REQUIRE(r.exitCode == 0);
        const auto camera = readJson(dir.file(earth + ".camera.json"));
        CHECK(std::abs(camera.at("lat").get<double>()) <= 90.0);
        CHECK(std::abs(camera.at("lon").get<double>()) <= 180.0);
        // The KML view holds the same position.
        std::ifstream kmlIn(kml);
        std::stringstream kmlText;
        kmlText << kmlIn.rdbuf();
        const std::string k = kmlText.str();
        const auto lat = k.find("<latitude>");
        REQUIRE(lat != std::string::npos);
        CHECK(std::abs(std::stod(k.substr(lat + 10))) <= 90.0);
        // The camera file and the image each read back.
        for (const std::string& from : {dir.file(earth + ".camera.json"), png}) {
            const auto again = dir.file(earth + "_again.png");
            r = runTerracast("render " + quote(etopo) + " --no-cache --earth " + earth +
                             " --camera-file " + quote(from) + " -o " + quote(again));
            INFO(from << ": " << r.output);
            CHECK(r.exitCode == 0);
            if (r.exitCode == 0)
                CHECK(readImage8(again).pixels == readImage8(png).pixels);
        }
        const Coverage c = coverage(exr, 320, 180);
        if (earth == "round") {
            // The whole disc, 90 % of the image's height: pi 0.45² h² / (w h).
            CHECK(c.rows >= int(0.85 * 180));
            CHECK(c.rows <= int(0.95 * 180));
            CHECK(c.fraction > 0.30);
        } else {
            CHECK(c.fraction > 0.5);  // the whole flat map
        }
    }
}

TEST_CASE("a regional default view fills the image with the data, not the grid's box",
          "[cli][camera][realdata]") {
    // Six of the nine tiles of a 3 x 3 degree box: the old fit framed the box and
    // the data filled 17 % of the image.
    std::string tiles;
    for (const char* t : {"N43E007", "N44E006", "N44E007", "N44E008", "N45E006", "N45E007"}) {
        const auto f = dataFile(std::string("hgt/alps/") + t + ".hgt");
        if (f.empty()) return;
        tiles += quote(f) + " ";
    }
    TempDir dir;
    const auto exr = dir.file("alps.exr");
    const auto r = runTerracast("render " + tiles + "--cache-dir " + quote(dir.file("cache")) +
                                " --size 320x180 --depth " + quote(exr) + " -o " +
                                quote(dir.file("alps.png")));
    INFO(r.output);
    REQUIRE(r.exitCode == 0);
    CHECK(coverage(exr, 320, 180).fraction > 0.35);
}

TEST_CASE("an orbit past a pole of the flat map is refused, not written", "[cli][camera]") {
    TempDir dir;
    const double gt[6] = {-180.0, 1.0, 0.0, 90.0, 0.0, -1.0};
    std::vector<float> v(360 * 180, 100.0f);
    const auto dem = dir.file("world.tif");
    writeGeoTiff(dem, 360, 180, v, 4326, gt);
    const auto png = dir.file("past.png");
    const auto r = runTerracast("render " + quote(dem) + " --no-cache --earth flat --look-at " +
                                "-80,0 --range 20000000 --pitch -20 -o " + quote(png));
    INFO(r.output);
    CHECK(r.exitCode == 1);
    CHECK(r.output.find("past a pole") != std::string::npos);
    CHECK_FALSE(fs::exists(png));
}
