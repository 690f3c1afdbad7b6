// Issue 15, voids: holes show a void colour (the ramp's nv, else a neutral grey)
// instead of the sky; --look-at over a hole focuses at the nearest valid surface
// and says so; info says how many voids and where; --fill-voids fills them with
// GDAL's FillNodata, in a cache of its own.

#include <cmath>
#include <filesystem>
#include <fstream>
#include <vector>

#include <gdal.h>
#include <gdal_alg.h>
#include <nlohmann/json.hpp>
#include <catch2/catch.hpp>

#include <terracast/io/Dataset.h>

#include "CliSupport.h"
#include "ImageSupport.h"
#include "io/IoTestSupport.h"

using namespace terracast;
using namespace terracast::test;
namespace fs = std::filesystem;

namespace {

constexpr int kW = 64, kH = 48;
constexpr double kNodata = -9999.0;
// A lon/lat grid of 0.0005° (about 40 x 55 m) cells near 46° N.
const double kGeoTransform[6] = {7.0, 0.0005, 0.0, 46.0, 0.0, -0.0005};
// The hole: samples 27..36 x 19..28, around sample (32, 24).
constexpr int kHoleI0 = 27, kHoleI1 = 36, kHoleJ0 = 19, kHoleJ1 = 28;

bool inHole(int i, int j) { return i >= kHoleI0 && i <= kHoleI1 && j >= kHoleJ0 && j <= kHoleJ1; }

std::vector<float> hillWithHole() {
    std::vector<float> v(std::size_t(kW * kH));
    for (int j = 0; j < kH; ++j)
        for (int i = 0; i < kW; ++i) {
            const double dx = (i - 20) / 12.0, dy = (j - 30) / 10.0;
            v[std::size_t(j * kW + i)] =
                inHole(i, j) ? float(kNodata) : float(800.0 + 300.0 * std::exp(-(dx * dx + dy * dy)));
        }
    return v;
}

std::string writeHoleDem(const TempDir& dir) {
    const auto path = dir.file("hole.tif");
    writeGeoTiff(path, kW, kH, hillWithHole(), 4326, kGeoTransform, &kNodata);
    return path;
}

// lat,lon of sample (i, j) (GDAL's pixel-is-area: the centre of pixel i, j).
std::string latLonOfSample(double i, double j) {
    char text[64];
    std::snprintf(text, sizeof text, "%.7f,%.7f", kGeoTransform[3] + (j + 0.5) * kGeoTransform[5],
                  kGeoTransform[0] + (i + 0.5) * kGeoTransform[1]);
    return text;
}

const std::string kHoleCentre = latLonOfSample(32, 24);

}  // namespace

TEST_CASE("render: through a hole the void colour shows, not the sky", "[cli][voids]") {
    TempDir dir;
    const auto dem = writeHoleDem(dir);
    const auto ramp = dir.file("ramp.txt");
    std::ofstream(ramp) << "nv 255 0 255\n0 40 90 40\n1200 240 240 240\n";
    for (const std::string earth : {"flat", "round"}) {
        const auto down = "render " + quote(dem) + " --no-cache --earth " + earth +
                          " --look-at " + kHoleCentre + ",800 --range 900 --pitch -90 " +
                          "--size 64x64 --haze 0 ";
        const auto png = dir.file("nv_" + earth + ".png");
        auto r = runTerracast(down + "--color-ramp " + quote(ramp) + " -o " + quote(png));
        INFO(earth << ": " << r.output);
        REQUIRE(r.exitCode == 0);
        const Image8 withNv = readImage8(png);
        const unsigned char* c = withNv.at(32, 32);
        CHECK(int(c[0]) == 255);
        CHECK(int(c[1]) == 0);
        CHECK(int(c[2]) == 255);
        // A corner of the view is terrain, in the ramp's colours, not magenta.
        const unsigned char* corner = withNv.at(1, 1);
        CHECK_FALSE((corner[0] == 255 && corner[1] == 0 && corner[2] == 255));

        const auto grey = dir.file("grey_" + earth + ".png");
        r = runTerracast(down + "-o " + quote(grey));
        REQUIRE(r.exitCode == 0);
        const unsigned char* g = readImage8(grey).at(32, 32);
        // The default void colour: a neutral dark grey, neither sky (pale blue) nor snow.
        CHECK(std::abs(int(g[0]) - int(g[2])) <= 8);
        CHECK(int(g[0]) < 128);
        CHECK(int(g[2]) < 128);
    }
}

TEST_CASE("render: --look-at over a hole focuses at the nearest valid surface and says so",
          "[cli][voids]") {
    TempDir dir;
    const auto dem = writeHoleDem(dir);
    const auto png = dir.file("v.png");
    const auto r = runTerracast("render " + quote(dem) + " --no-cache --earth flat --look-at " +
                                kHoleCentre + " --range 1000 --pitch -90 --size 32x32 -o " +
                                quote(png));
    INFO(r.output);
    REQUIRE(r.exitCode == 0);
    REQUIRE(r.output.find("is over a hole in the DEM") != std::string::npos);
    REQUIRE(r.output.find("nearest valid surface") != std::string::npos);
    // The nearest valid samples ring the hole: the focus is at one of their
    // heights, so the camera is 1000 m above it, not above the DEM's middle height.
    const auto values = hillWithHole();
    double lo = 1e9, hi = -1e9;
    for (int j = kHoleJ0 - 1; j <= kHoleJ1 + 1; ++j)
        for (int i = kHoleI0 - 1; i <= kHoleI1 + 1; ++i)
            if (!inHole(i, j)) {
                lo = std::min(lo, double(values[std::size_t(j * kW + i)]));
                hi = std::max(hi, double(values[std::size_t(j * kW + i)]));
            }
    const GeodeticPose pose = parsePose(readImage8(png).camera);
    CHECK(pose.heightMeters >= lo + 1000.0 - 1e-6);
    CHECK(pose.heightMeters <= hi + 1000.0 + 1e-6);
}

TEST_CASE("info: says how many voids there are and where", "[cli][voids]") {
    TempDir dir;
    const auto dem = writeHoleDem(dir);
    auto r = runTerracast("info " + quote(dem) + " --no-cache --json");
    INFO(r.output);
    REQUIRE(r.exitCode == 0);
    const auto j = nlohmann::json::parse(r.output.substr(r.output.find('{')));
    const auto& voids = j.at("voids");
    CHECK(voids.at("samples").get<int>() == 100);
    CHECK(voids.at("regions").get<int>() == 1);
    CHECK(voids.at("interior_regions").get<int>() == 1);
    const auto& largest = voids.at("largest").at(0);
    CHECK(largest.at("grid_box") == nlohmann::json({kHoleI0, kHoleJ0, kHoleI1, kHoleJ1}));
    CHECK(largest.at("centre_lon").get<double>() ==
          Approx(kGeoTransform[0] + 32.0 * kGeoTransform[1]).margin(1e-9));
    CHECK(largest.at("centre_lat").get<double>() ==
          Approx(kGeoTransform[3] + 24.0 * kGeoTransform[5]).margin(1e-9));
    r = runTerracast("info " + quote(dem) + " --no-cache");
    CHECK(r.output.find("voids        1 region, 100 samples (1 inside the data") !=
          std::string::npos);
}

TEST_CASE("render --fill-voids fills holes as GDAL FillNodata does, in a cache of its own",
          "[cli][voids]") {
    TempDir dir;
    const auto dem = writeHoleDem(dir);
    // GDAL's own FillNodata on the same samples, the reference.
    std::vector<float> expected = hillWithHole();
    {
        io::ensureGdalRegistered();
        GDALDatasetH mem =
            GDALCreate(GDALGetDriverByName("MEM"), "", kW, kH, 1, GDT_Float32, nullptr);
        GDALRasterBandH band = GDALGetRasterBand(mem, 1);
        REQUIRE(GDALRasterIO(band, GF_Write, 0, 0, kW, kH, expected.data(), kW, kH, GDT_Float32,
                             0, 0) == CE_None);
        GDALSetRasterNoDataValue(band, kNodata);
        REQUIRE(GDALFillNodata(band, nullptr, 100, 0, 0, nullptr, nullptr, nullptr) == CE_None);
        REQUIRE(GDALRasterIO(band, GF_Read, 0, 0, kW, kH, expected.data(), kW, kH, GDT_Float32,
                             0, 0) == CE_None);
        GDALClose(mem);
    }
    io::OpenOptions options;
    options.cacheDir = dir.file("cache");
    options.showProgress = false;
    options.fillVoidsCells = 100;
    Warnings warnings;
    options.warn = warnings.sink();
    for (int pass = 0; pass < 2; ++pass) {  // built, then mapped from its cache
        auto ds = io::Dataset::open({dem}, options);
        REQUIRE(ds);
        CHECK(ds->info().cacheHit == (pass == 1));
        int filled = 0;
        for (int j = 0; j < kH; ++j)
            for (int i = 0; i < kW; ++i) {
                const float v = ds->heights().at(i, j);
                REQUIRE(std::isfinite(v));
                REQUIRE(v == Approx(expected[std::size_t(j * kW + i)]).epsilon(1e-6));
                filled += inHole(i, j);
            }
        CHECK(filled == 100);
    }
    CHECK(warnings.contains("--fill-voids filled 100 void samples"));
    // Without --fill-voids the same files are another cache, holes and all.
    options.fillVoidsCells = 0;
    auto plain = io::Dataset::open({dem}, options);
    REQUIRE(plain);
    CHECK_FALSE(plain->info().cacheHit);
    CHECK(std::isnan(plain->heights().at(32, 24)));
    // A short search leaves the hole's middle empty, and says so.
    options.fillVoidsCells = 2;
    Warnings shortWarnings;
    options.warn = shortWarnings.sink();
    auto partial = io::Dataset::open({dem}, options);
    REQUIRE(partial);
    CHECK(std::isnan(partial->heights().at(32, 24)));
    CHECK(std::isfinite(partial->heights().at(kHoleI0, 24)));
    CHECK(shortWarnings.contains("remain"));
}
