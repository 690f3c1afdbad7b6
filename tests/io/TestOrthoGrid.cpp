// OrthoGrid: the ortho map's grid is the DEM's own by default; --t_srs, --extent
// and --resolution change it, and the mapper puts pixel centres on DEM samples.
#include <cmath>

#include <catch2/catch.hpp>

#include <terracast/io/Dataset.h>
#include <terracast/io/OrthoGrid.h>

#include "IoTestSupport.h"

using namespace terracast;
using terracast::test::TempDir;

namespace {

/// A 40 x 30 UTM 32N DEM with 30 m cells, opened in memory.
io::Dataset utmDem(const TempDir& dir) {
    std::vector<float> v(40 * 30);
    for (std::size_t k = 0; k < v.size(); ++k) v[k] = float(500 + k % 40);
    const double gt[6] = {330000, 30, 0, 5100000, 0, -30};
    test::writeGeoTiff(dir.file("dem.tif"), 40, 30, v, 32632, gt);
    io::OpenOptions o;
    o.useCache = false;
    o.showProgress = false;
    auto ds = io::Dataset::open({dir.file("dem.tif")}, o);
    REQUIRE(ds);
    return std::move(ds).value();
}

}  // namespace

TEST_CASE("OrthoGrid: by default the DEM's own grid, each pixel centre on its sample",
          "[io][ortho]") {
    TempDir dir;
    const io::Dataset dem = utmDem(dir);
    auto grid = io::orthoGridFor(dem, {});
    REQUIRE(grid);
    CHECK(grid->demGrid);
    CHECK(grid->width == 40);
    CHECK(grid->height == 30);
    CHECK(grid->geoTransform == dem.info().geoTransform);
    auto mapper = io::OrthoMapper::create(dem, grid.value());
    REQUIRE(mapper);
    std::vector<glm::dvec2> row;
    mapper->demGridOfRow(7, row);
    REQUIRE(row.size() == 40u);
    for (int i = 0; i < 40; ++i) {
        CHECK(row[std::size_t(i)].x == Approx(double(i)).margin(1e-9));
        CHECK(row[std::size_t(i)].y == Approx(7.0).margin(1e-9));
    }
}

TEST_CASE("OrthoGrid: --extent and --resolution cut and resample the grid", "[io][ortho]") {
    TempDir dir;
    const io::Dataset dem = utmDem(dir);
    io::OrthoGridRequest request;
    request.extent = std::array<double, 4>{330300, 5099400, 330900, 5099700};
    request.crsUnitsPerPixel = 15.0;
    auto grid = io::orthoGridFor(dem, request);
    REQUIRE(grid);
    CHECK_FALSE(grid->demGrid);
    CHECK(grid->width == 40);   // 600 m / 15 m
    CHECK(grid->height == 20);  // 300 m / 15 m
    CHECK(grid->geoTransform[0] == 330300);
    CHECK(grid->geoTransform[3] == 5099700);
    CHECK(grid->geoTransform[1] == 15.0);
    CHECK(grid->geoTransform[5] == -15.0);
    auto mapper = io::OrthoMapper::create(dem, grid.value());
    REQUIRE(mapper);
    std::vector<glm::dvec2> row;
    mapper->demGridOfRow(0, row);
    // Pixel (0, 0)'s centre (330307.5, 5099692.5) is 9.75 samples east and 9.75
    // rows south of sample (0, 0), whose centre is at (330015, 5099985).
    CHECK(row[0].x == Approx(9.75));
    CHECK(row[0].y == Approx(9.75));
    CHECK(row[1].x - row[0].x == Approx(0.5));  // 15 m pixels over 30 m samples
}

TEST_CASE("OrthoGrid: --t_srs reprojects the extent, and bad requests are errors", "[io][ortho]") {
    TempDir dir;
    const io::Dataset dem = utmDem(dir);
    io::OrthoGridRequest geographic;
    geographic.targetCrs = "EPSG:4326";
    auto grid = io::orthoGridFor(dem, geographic);
    REQUIRE(grid);
    CHECK_FALSE(grid->demGrid);
    // UTM 32N near 46°N, 7.8°E: the grid covers about 1.2 km x 0.9 km in degrees.
    CHECK(grid->geoTransform[0] == Approx(6.8).margin(1.5));
    CHECK(grid->geoTransform[3] == Approx(46.0).margin(1.0));
    CHECK(grid->geoTransform[1] > 0.0);
    CHECK(grid->geoTransform[1] < 0.01);
    CHECK(grid->width > 10);
    CHECK(grid->height > 10);

    io::OrthoGridRequest badCrs;
    badCrs.targetCrs = "EPSG:not-a-code";
    CHECK_FALSE(io::orthoGridFor(dem, badCrs));
    io::OrthoGridRequest badResolution;
    badResolution.crsUnitsPerPixel = -1.0;
    CHECK_FALSE(io::orthoGridFor(dem, badResolution));
    io::OrthoGridRequest emptyExtent;
    emptyExtent.extent = std::array<double, 4>{1, 1, 1, 2};
    CHECK_FALSE(io::orthoGridFor(dem, emptyExtent));
    io::OrthoGridRequest huge;
    huge.crsUnitsPerPixel = 1e-3;
    const auto r = io::orthoGridFor(dem, huge);
    REQUIRE_FALSE(r);
    CHECK_THAT(r.error(), Catch::Contains("65536"));
}
