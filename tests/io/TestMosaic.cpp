// Mosaic: several DEM files become one raster, in the first file's CRS and grid.
#include <cmath>
#include <fstream>

#include <catch2/catch.hpp>

#include <terracast/io/Mosaic.h>

#include "IoTestSupport.h"

using namespace terracast;
using terracast::test::TempDir;
using terracast::test::writeGeoTiff;

namespace {

/// Band 1 of the mosaic, row-major.
std::vector<float> readBand(const io::Mosaic& m) {
    std::vector<float> v(std::size_t(m.width) * std::size_t(m.height));
    GDALRasterBandH band = GDALGetRasterBand(m.dataset.get(), 1);
    REQUIRE(band);
    REQUIRE(GDALRasterIO(band, GF_Read, 0, 0, m.width, m.height, v.data(), m.width, m.height,
                         GDT_Float32, 0, 0) == CE_None);
    return v;
}

}  // namespace

TEST_CASE("Mosaic: one file is itself, two side by side are one grid of both", "[io][mosaic]") {
    TempDir dir;
    // Two 4 x 3 tiles in UTM 32N, 30 m cells, the second east of the first.
    std::vector<float> west(12), east(12);
    for (int k = 0; k < 12; ++k)
        west[std::size_t(k)] = float(k), east[std::size_t(k)] = 100.0f + float(k);
    const double gtWest[6] = {330000, 30, 0, 5100000, 0, -30};
    const double gtEast[6] = {330000 + 4 * 30, 30, 0, 5100000, 0, -30};
    writeGeoTiff(dir.file("w.tif"), 4, 3, west, 32632, gtWest);
    writeGeoTiff(dir.file("e.tif"), 4, 3, east, 32632, gtEast);

    SECTION("one file") {
        auto m = io::openMosaic({dir.file("w.tif")});
        REQUIRE(m);
        CHECK(m->width == 4);
        CHECK(m->height == 3);
        CHECK(m->geoTransform[0] == 330000);
        CHECK(m->geoTransform[1] == 30);
        CHECK(io::crsLabel(m->crsWkt) == "EPSG:32632");
        CHECK(readBand(m.value()) == west);
        CHECK(m->notes.empty());
    }
    SECTION("two files") {
        auto m = io::openMosaic({dir.file("w.tif"), dir.file("e.tif")});
        REQUIRE(m);
        CHECK(m->width == 8);
        CHECK(m->height == 3);
        CHECK(m->name.find("mosaic of 2 files") != std::string::npos);
        const auto v = readBand(m.value());
        for (int j = 0; j < 3; ++j)
            for (int i = 0; i < 4; ++i) {
                CHECK(v[std::size_t(j * 8 + i)] == west[std::size_t(j * 4 + i)]);
                CHECK(v[std::size_t(j * 8 + 4 + i)] == east[std::size_t(j * 4 + i)]);
            }
    }
}

TEST_CASE("Mosaic: a missing or non-raster file is an error naming it", "[io][mosaic]") {
    TempDir dir;
    { std::ofstream(dir.file("notes.txt")) << "not a raster\n"; }
    auto missing = io::openMosaic({dir.file("absent.tif")});
    REQUIRE_FALSE(missing);
    CHECK_THAT(missing.error(), Catch::Contains("absent.tif"));
    auto text = io::openMosaic({dir.file("notes.txt")});
    REQUIRE_FALSE(text);
    CHECK_THAT(text.error(), Catch::Contains("notes.txt"));
}

TEST_CASE("Mosaic: zip archives open through /vsizip/, other names unchanged", "[io][mosaic]") {
    CHECK(io::gdalPathFor("/data/a.tif") == "/data/a.tif");
    CHECK(io::gdalPathFor("/data/N45E007.hgt.zip").rfind("/vsizip/", 0) == 0);
    CHECK(io::crsLabel("") == "an unknown CRS");
}
