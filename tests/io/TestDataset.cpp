// Dataset: loading every DEM family, mosaics, nodata and bad files.

#include <cmath>
#include <fstream>
#include <limits>
#include <optional>
#include <vector>

#include <gdal.h>
#include <gdal_utils.h>
#include <sys/stat.h>

#include <catch2/catch.hpp>

#include <TestData.h>
#include <io/IoTestSupport.h>
#include <terracast/io/Dataset.h>
#include <terracast/io/GdalGeoReference.h>

using terracast::io::Dataset;
using terracast::io::OpenOptions;
using namespace terracast::test;

namespace {

constexpr float kNoData = std::numeric_limits<float>::quiet_NaN();

OpenOptions inMemory(Warnings* warnings = nullptr) {
    OpenOptions o;
    o.useCache = false;
    o.showProgress = false;
    if (warnings) o.warn = warnings->sink();
    return o;
}

/// WGS84 lon/lat of sample (i, j), through the dataset's own world frame.
glm::dvec2 lonLatOfSample(const Dataset& ds, int i, int j) {
    const glm::dvec3 world = ds.gridFrame(1.0).worldFromGrid(glm::dvec3(i, j, 0.0));
    const glm::dvec3 ll = ds.geo().lonLatHeightFromWorld(world);
    return {ll.x, ll.y};
}

struct Pixel {
    int x, y;
    float value;  ///< NaN: nodata
};

struct Family {
    const char* file;
    int width, height;
    std::optional<int> epsg;
    bool geographic;
    std::vector<Pixel> pixels;
};

}  // namespace

TEST_CASE("Dataset: every file family in shared/data opens with the right size and CRS",
          "[realdata]") {
    // Values from `gdallocationinfo -valonly FILE X Y` (GDAL 3.6.2), run in shared/data;
    // a printed nodata value (e.g. -32768) is expected as a hole (NaN).
    const std::vector<Family> families = {
        // gdallocationinfo -valonly hgt/alps/N44E006.hgt 0 0 / 100 50 / 200 150
        {"hgt/alps/N44E006.hgt",
         1201,
         1201,
         4326,
         true,
         {{0, 0, 2404}, {100, 50, 2464}, {200, 150, 2223}}},
        // gdallocationinfo -valonly hgt/gabon/N00E011.hgt.zip 0 0 / 47 43
        {"hgt/gabon/N00E011.hgt.zip", 1201, 1201, 4326, true, {{0, 0, 505}, {47, 43, 511}}},
        // gdallocationinfo -valonly hgt/australia/S35E145.tif 100 50 / 200 150
        {"hgt/australia/S35E145.tif", 1201, 1201, 4326, true, {{100, 50, 94}, {200, 150, 97}}},
        // gdallocationinfo -valonly hgt/single/N44W072.hgt 47 43
        {"hgt/single/N44W072.hgt", 1201, 1201, 4326, true, {{47, 43, 551}}},
        // gdallocationinfo -valonly hgt/single/N48W125.hgt.zip 0 0 (-32768) / 1800 1800
        {"hgt/single/N48W125.hgt.zip", 3601, 3601, 4326, true, {{0, 0, kNoData}, {1800, 1800, 0}}},
        // gdallocationinfo -valonly dted/n00_e006_3arc_v2.dt1 700 900 / 620 1000 / 0 0
        {"dted/n00_e006_3arc_v2.dt1",
         1201,
         1201,
         4326,
         true,
         {{700, 900, 883}, {620, 1000, 145}, {0, 0, 0}}},
        // gdallocationinfo -valonly dem/geographic/mt_rainier_90m.tif 100 50
        {"dem/geographic/mt_rainier_90m.tif", 1201, 1201, 4326, true, {{100, 50, 1156}}},
        // gdallocationinfo -valonly dem/geographic/mt_fuji_90m.tif 600 600
        {"dem/geographic/mt_fuji_90m.tif", 1201, 1201, 4326, true, {{600, 600, 525}}},
        // gdallocationinfo -valonly dem/geographic/elev.tif 47 43 / 0 0 (-32768)
        {"dem/geographic/elev.tif", 95, 90, 4326, true, {{47, 43, 329}, {0, 0, kNoData}}},
        // gdallocationinfo -valonly dem/geographic/dem-hills.tiff 100 50 / 0 0 (-999999)
        {"dem/geographic/dem-hills.tiff",
         333,
         218,
         std::nullopt,
         true,
         {{100, 50, float(153.275039672852)}, {47, 43, float(166.505416870117)}, {0, 0, kNoData}}},
        // gdallocationinfo -valonly dem/geographic/ETOPO1_Ice_g_geotiff.resampled-1deg.tif 0 0 /
        // 100 50
        {"dem/geographic/ETOPO1_Ice_g_geotiff.resampled-1deg.tif",
         361,
         181,
         4326,
         true,
         {{0, 0, -4228}, {100, 50, 281}}},
        // gdallocationinfo -valonly dem/projected/lf_elev_220_mt_hood_utm.tif 0 0 (32767) / 100 50
        {"dem/projected/lf_elev_220_mt_hood_utm.tif",
         1013,
         799,
         26910,
         false,
         {{0, 0, kNoData}, {100, 50, 1022}, {200, 150, 1172}}},
        // gdallocationinfo -valonly dem/projected/dtm.tif 100 50 / 47 43
        {"dem/projected/dtm.tif",
         283,
         259,
         26918,
         false,
         {{100, 50, 9.5f}, {47, 43, float(7.62796831130981)}}},
        // gdallocationinfo -valonly dem/projected/dsm.tif 100 100
        {"dem/projected/dsm.tif", 283, 259, 26918, false, {{100, 100, float(13.5488538742065)}}},
        // gdallocationinfo -valonly dem/projected/N2000000E3000000.TIF 0 0 (-3.40282346638529e+38)
        // / 30 10
        {"dem/projected/N2000000E3000000.TIF",
         42,
         42,
         3035,
         false,
         {{0, 0, kNoData}, {30, 10, float(129.239761352539)}, {20, 35, float(337.578033447266)}}},
        // gdallocationinfo -valonly drape/olinda/olinda_dem_utm25s.tif 0 0 / 47 43 / 110 110
        {"drape/olinda/olinda_dem_utm25s.tif",
         111,
         111,
         31985,
         false,
         {{0, 0, 38}, {47, 43, 19}, {110, 110, 0}}},
    };
    for (const auto& family : families) {
        SECTION(family.file) {
            const std::string file = dataFile(family.file);
            if (file.empty()) return;
            auto ds = Dataset::open({file}, inMemory());
            REQUIRE(ds.ok());
            const auto& info = ds->info();
            CHECK(info.width == family.width);
            CHECK(info.height == family.height);
            CHECK(ds->heights().width() == family.width);
            CHECK(ds->heights().height() == family.height);
            CHECK(info.hasCrs);
            CHECK(info.epsg == family.epsg);
            CHECK(info.geographicCrs == family.geographic);
            CHECK(!info.crsName.empty());
            CHECK(info.minHeight <= info.maxHeight);
            CHECK(info.cachePath.empty());
            CHECK(ds->pyramid().root().min == float(info.minHeight));
            CHECK(ds->pyramid().root().max == float(info.maxHeight));
            for (const Pixel& p : family.pixels) {
                INFO("pixel " << p.x << " " << p.y);
                const float h = ds->heights().at(p.x, p.y);
                if (std::isnan(p.value)) {
                    CHECK(std::isnan(h));
                } else {
                    CHECK(h == p.value);
                    // The surface passes through every sample.
                    const glm::dvec2 ll = lonLatOfSample(ds.value(), p.x, p.y);
                    const auto surface = ds->heightAt(ll.x, ll.y);
                    if (p.x + 1 < family.width && p.y + 1 < family.height &&
                        !std::isnan(ds->heights().at(p.x + 1, p.y + 1)) &&
                        !std::isnan(ds->heights().at(p.x + 1, p.y)) &&
                        !std::isnan(ds->heights().at(p.x, p.y + 1))) {
                        REQUIRE(surface.has_value());
                        CHECK(*surface == Approx(p.value).margin(1e-3));
                    }
                }
            }
        }
    }
}

TEST_CASE("Dataset: extents and pixel sizes follow GDAL's pixel-is-area geotransform",
          "[realdata]") {
    const std::string file = dataFile("hgt/alps/N44E006.hgt");
    if (file.empty()) return;
    auto ds = Dataset::open({file}, inMemory());
    REQUIRE(ds.ok());
    const auto& info = ds->info();
    // .hgt is pixel-is-point: GDAL shifts the geotransform so pixel edges run half a
    // pixel past the whole degrees (gdalinfo: Origin = (5.999583333333334,45.000416666666666)).
    CHECK(info.geoTransform[0] == Approx(5.999583333333334).epsilon(1e-12));
    CHECK(info.geoTransform[3] == Approx(45.000416666666666).epsilon(1e-12));
    CHECK(info.pixelSizeX == Approx(1.0 / 1200));
    CHECK(info.pixelSizeY == Approx(1.0 / 1200));
    CHECK(info.extentCrs[0] == Approx(6 - 0.5 / 1200));
    CHECK(info.extentCrs[3] == Approx(45 + 0.5 / 1200));
    CHECK(info.extentLonLat[1] == Approx(44 - 0.5 / 1200));
    CHECK(info.extentLonLat[2] == Approx(7 + 0.5 / 1200));
    // Sample (0, 0) is the centre of the top-left pixel: 6E 45N exactly.
    const glm::dvec2 ll = lonLatOfSample(ds.value(), 0, 0);
    CHECK(ll.x == Approx(6.0).margin(1e-12));
    CHECK(ll.y == Approx(45.0).margin(1e-12));
    CHECK(ds->info().nodataFraction == 0.0);
    CHECK(ds->info().nodata == -32768.0);
    CHECK(ds->info().minHeight == 405);  // README: valid range 405 .. 3997
    CHECK(ds->info().maxHeight == 3997);
}

TEST_CASE("Dataset: the six Alps SRTM tiles form one seamless 3601x3601 grid", "[realdata]") {
    const char* names[] = {"N43E007", "N44E006", "N44E007", "N44E008", "N45E006", "N45E007"};
    std::vector<std::string> files;
    for (const char* n : names) {
        files.push_back(dataFile(std::string("hgt/alps/") + n + ".hgt"));
        if (files.back().empty()) return;
    }
    TempDir cache;
    OpenOptions options;
    options.cacheDir = cache.path();
    options.showProgress = false;
    auto ds = Dataset::open(files, options);
    REQUIRE(ds.ok());
    const auto& hf = ds->heights();
    // `gdalbuildvrt alps.vrt hgt/alps/*.hgt` gives Size is 3601, 3601 and
    // Origin = (5.999583333333334,46.000416666666666): 3 tiles of 1200 cells per side.
    REQUIRE(hf.width() == 3601);
    REQUIRE(hf.height() == 3601);
    CHECK(ds->info().geoTransform[0] == Approx(5.999583333333334).epsilon(1e-12));
    CHECK(ds->info().geoTransform[3] == Approx(46.000416666666666).epsilon(1e-12));

    // Every mosaic sample is a value of a tile covering it (NaN where none has one),
    // and it is exact wherever the covering tiles agree (all seams between the otb tiles).
    std::vector<std::vector<float>> covering(std::size_t(3601) * 3601);
    for (std::size_t k = 0; k < files.size(); ++k) {
        const int lon = std::stoi(std::string(names[k]).substr(4, 3));
        const int lat = std::stoi(std::string(names[k]).substr(1, 2));
        const int i0 = (lon - 6) * 1200, j0 = (46 - (lat + 1)) * 1200;
        auto tile = Dataset::open({files[k]}, inMemory());
        REQUIRE(tile.ok());
        for (int j = 0; j < 1201; ++j)
            for (int i = 0; i < 1201; ++i)
                if (const float v = tile->heights().at(i, j); !std::isnan(v))
                    covering[std::size_t(j0 + j) * 3601 + std::size_t(i0 + i)].push_back(v);
    }
    std::size_t mismatches = 0, disagreeing = 0, holes = 0;
    for (int j = 0; j < 3601; ++j)
        for (int i = 0; i < 3601; ++i) {
            const auto& c = covering[std::size_t(j) * 3601 + std::size_t(i)];
            const float v = hf.at(i, j);
            if (c.empty()) {
                holes += std::isnan(v) ? 1 : 0;
                mismatches += std::isnan(v) ? 0 : 1;
                continue;
            }
            const bool agree = std::all_of(c.begin(), c.end(), [&](float x) { return x == c[0]; });
            disagreeing += agree ? 0 : 1;
            const bool isCandidate = std::find(c.begin(), c.end(), v) != c.end();
            mismatches += (isCandidate && (!agree || v == c[0])) ? 0 : 1;
        }
    CHECK(mismatches == 0);
    // Only the N43E007 seams (another SRTM source) disagree: at most 2 edges of 1201.
    CHECK(disagreeing <= 2 * 1201);
    // 3 missing 1-degree tiles (N43E006, N43E008, and none north of 46N) plus voids.
    CHECK(holes > std::size_t(3) * 1200 * 1200);
    // Seams between the otb tiles, from gdallocationinfo: N44E006 1200 0 = 2411
    // = N44E007 0 0 = N45E006 1200 1200 = N45E007 0 1200.
    CHECK(hf.at(1200, 1200) == 2411);
    // N44E007 1200 0 = 230 = N44E008 0 0; N45E006 1200 0 = 3162 = N45E007 0 0.
    CHECK(hf.at(2400, 1200) == 230);
    CHECK(hf.at(1200, 0) == 3162);
    CHECK(std::isnan(hf.at(100, 3000)));  // N43E006 is not in the set
}

TEST_CASE("Dataset: the EU-DEM neighbours overlapping by 2 columns mosaic to 82 columns",
          "[realdata]") {
    const std::string west = dataFile("dem/projected/N2000000E3000000.TIF");
    const std::string east = dataFile("dem/projected/N2000000E4000000.TIF");
    if (west.empty() || east.empty()) return;
    auto ds = Dataset::open({west, east}, inMemory());
    REQUIRE(ds.ok());
    CHECK(ds->heights().width() == 82);
    CHECK(ds->heights().height() == 42);
    CHECK(ds->info().epsg == 3035);
    // gdallocationinfo -valonly N2000000E3000000.TIF 40 20 = 427.962371826172
    //   = gdallocationinfo -valonly N2000000E4000000.TIF 0 20
    CHECK(ds->heights().at(40, 20) == float(427.962371826172));
    // gdallocationinfo -valonly N2000000E3000000.TIF 41 20 = 827.117980957031
    CHECK(ds->heights().at(41, 20) == float(827.117980957031));
    // gdallocationinfo -valonly N2000000E4000000.TIF 10 20 = 326.277069091797
    CHECK(ds->heights().at(50, 20) == float(326.277069091797));
    CHECK(std::isnan(ds->heights().at(0, 0)));  // -3.4028235e+38 nodata
}

TEST_CASE("Dataset: side-by-side tiles of mixed formats mosaic along their shared column",
          "[realdata]") {
    SECTION("Australia: a GeoTIFF and an .hgt") {
        const std::string west = dataFile("hgt/australia/S35E145.tif");
        const std::string east = dataFile("hgt/australia/S35E146.hgt");
        if (west.empty() || east.empty()) return;
        auto ds = Dataset::open({west, east}, inMemory());
        REQUIRE(ds.ok());
        CHECK(ds->heights().width() == 2401);
        CHECK(ds->heights().height() == 1201);
        // gdallocationinfo -valonly S35E145.tif 1200 600 = 123 = ... S35E146.hgt 0 600
        CHECK(ds->heights().at(1200, 600) == 123);
        // gdallocationinfo -valonly S35E146.hgt 500 500 = 260
        CHECK(ds->heights().at(1700, 500) == 260);
    }
    SECTION("Gabon: an .hgt and an .hgt.zip") {
        const std::string west = dataFile("hgt/gabon/N00E010.hgt");
        const std::string east = dataFile("hgt/gabon/N00E011.hgt.zip");
        if (west.empty() || east.empty()) return;
        auto ds = Dataset::open({west, east}, inMemory());
        REQUIRE(ds.ok());
        CHECK(ds->heights().width() == 2401);
        CHECK(ds->heights().height() == 1201);
        // gdallocationinfo -valonly N00E010.hgt 1200 300 = 472 = ... N00E011.hgt.zip 0 300
        CHECK(ds->heights().at(1200, 300) == 472);
        // gdallocationinfo -valonly N00E011.hgt.zip 600 600 = 413
        CHECK(ds->heights().at(1800, 600) == 413);
    }
}

TEST_CASE("Dataset: a file in another CRS is warped into the first file's CRS with a warning",
          "[realdata]") {
    const std::string west = dataFile("hgt/alps/N45E006.hgt");
    const std::string east = dataFile("hgt/alps/N45E007.hgt");
    if (west.empty() || east.empty()) return;
    TempDir dir;
    const std::string utm = dir.file("N45E007_utm32.tif");
    terracast::io::ensureGdalRegistered();
    {  // The east tile reprojected to UTM 32N (EPSG:32632) at 90 m.
        GDALDatasetH src = GDALOpen(east.c_str(), GA_ReadOnly);
        REQUIRE(src);
        const char* args[] = {"-t_srs", "EPSG:32632", "-tr", "90", "90", "-r", "bilinear", nullptr};
        GDALWarpAppOptions* options = GDALWarpAppOptionsNew(const_cast<char**>(args), nullptr);
        GDALDatasetH out = GDALWarp(utm.c_str(), nullptr, 1, &src, options, nullptr);
        GDALWarpAppOptionsFree(options);
        REQUIRE(out);
        GDALClose(out);
        GDALClose(src);
    }
    Warnings warnings;
    auto ds = Dataset::open({west, utm}, inMemory(&warnings));
    REQUIRE(ds.ok());
    CHECK(warnings.contains(utm + " is in EPSG:32632, warped to EPSG:4326"));
    CHECK(ds->info().epsg == 4326);
    // The warped tile lands on the west tile's 3" grid, one tile to the east.
    // (UTM 32N's extent spans a little more than one degree of longitude.)
    CHECK(ds->heights().width() >= 2401);
    CHECK(ds->heights().width() <= 2450);
    CHECK(ds->heights().height() >= 1201);
    CHECK(ds->info().geoTransform[0] == Approx(6.0 - 0.5 / 1200).epsilon(1e-12));
    auto original = Dataset::open({east}, inMemory());
    REQUIRE(original.ok());
    // After two bilinear resamplings the heights stay close to the original's.
    std::vector<double> errors;
    for (double lat = 45.1; lat < 45.9; lat += 0.1)
        for (double lon = 7.1; lon < 7.9; lon += 0.1) {
            const auto a = ds->heightAt(lon, lat), b = original->heightAt(lon, lat);
            REQUIRE(a.has_value());
            REQUIRE(b.has_value());
            errors.push_back(std::abs(*a - *b));
        }
    std::sort(errors.begin(), errors.end());
    CHECK(errors[errors.size() / 2] < 25.0);  // median, in steep Alpine terrain
}

TEST_CASE("Dataset: nodata values become holes", "[realdata]") {
    const std::string file = dataFile("dem/geographic/elev.tif");
    if (file.empty()) return;
    auto ds = Dataset::open({file}, inMemory());
    REQUIRE(ds.ok());
    // README: 3942 of 95x90 pixels are nodata (46%).
    CHECK(ds->info().nodataFraction == Approx(3942.0 / (95 * 90)));
    CHECK(ds->info().nodata == -32768.0);
    CHECK(ds->info().minHeight == 141);
    CHECK(ds->info().maxHeight == 547);
    // A hole has no surface height.
    const glm::dvec2 corner = lonLatOfSample(ds.value(), 0, 0);
    CHECK_FALSE(ds->heightAt(corner.x, corner.y).has_value());
    // Outside the grid there is no height either.
    CHECK_FALSE(ds->heightAt(corner.x - 1.0, corner.y).has_value());
}

TEST_CASE("Dataset: heightAt interpolates on the two triangles of each cell") {
    TempDir dir;
    const std::string file = dir.file("cell.tif");
    // 2x2 samples, 1-degree pixels near the equator; h00=0, h10=10, h01=20, h11=40.
    const double gt[6] = {0, 1, 0, 2, 0, -1};
    writeGeoTiff(file, 2, 2, {0, 10, 20, 40}, 4326, gt);
    auto ds = Dataset::open({file}, inMemory());
    REQUIRE(ds.ok());
    auto at = [&](double u, double v) {  // grid position in the cell → lon/lat
        return ds->heightAt(0.5 + u, 1.5 - v);
    };
    // u >= v: samples 00, 10, 11.
    CHECK(*at(0.75, 0.25) == Approx(0 + 10 * 0.75 + (40 - 10) * 0.25));
    // u < v: samples 00, 11, 01.
    CHECK(*at(0.25, 0.75) == Approx(0 + (40 - 20) * 0.25 + 20 * 0.75));
    CHECK(*at(1.0, 1.0) == Approx(40));
    CHECK(*at(0.5, 0.5) == Approx(20));  // the diagonal: mean of h00 and h11
}

TEST_CASE("Dataset: bad inputs are errors that name the file", "[realdata]") {
    TempDir dir;
    auto expectError = [](const std::vector<std::string>& files, const std::string& path,
                          const std::string& what) {
        auto ds = Dataset::open(files, inMemory());
        REQUIRE_FALSE(ds.ok());
        INFO(ds.error());
        CHECK(ds.error().find(path) != std::string::npos);
        CHECK(ds.error().find(what) != std::string::npos);
        CHECK(ds.error().find('\n') == std::string::npos);
    };
    SECTION("a missing file") {
        const std::string missing = dir.file("nothing-here.tif");
        expectError({missing}, missing, "no such file");
    }
    SECTION("a directory") { expectError({dir.path().string()}, dir.path().string(), "directory"); }
    SECTION("a file that is not a raster") {
        const std::string text = dir.file("notes.tif");
        std::ofstream(text) << "this is not a GeoTIFF\n";
        expectError({text}, text, "not a raster");
    }
    SECTION("a truncated GeoTIFF") {
        const std::string tif = dir.file("truncated.tif");
        std::vector<float> values(512 * 512);
        for (std::size_t k = 0; k < values.size(); ++k) values[k] = float(k % 1000);
        const double gt[6] = {7, 0.001, 0, 45, 0, -0.001};
        writeGeoTiff(tif, 512, 512, values, 4326, gt);
        std::filesystem::resize_file(tif, std::filesystem::file_size(tif) / 2);
        expectError({tif}, tif, "truncated.tif");
    }
    SECTION("an all-nodata GeoTIFF") {
        const std::string tif = dir.file("empty.tif");
        const double gt[6] = {7, 0.001, 0, 45, 0, -0.001}, nodata = -9999;
        writeGeoTiff(tif, 40, 30, std::vector<float>(40 * 30, -9999.0f), 4326, gt, &nodata);
        expectError({tif}, tif, "every sample is nodata");
    }
    SECTION("a raster of a single row") {
        const std::string tif = dir.file("row.tif");
        const double gt[6] = {7, 0.001, 0, 45, 0, -0.001};
        writeGeoTiff(tif, 40, 1, std::vector<float>(40, 1.0f), 4326, gt);
        expectError({tif}, tif, "at least 2x2");
    }
    SECTION("an absurdly large raster") {
        const std::string vrt = dir.file("huge.vrt");
        std::ofstream(vrt) << "<VRTDataset rasterXSize=\"70000\" rasterYSize=\"70000\">"
                              "<VRTRasterBand dataType=\"Float32\" band=\"1\"/></VRTDataset>\n";
        expectError({vrt}, vrt, "too large");
    }
    SECTION("a GeoTIFF whose geotransform origin is NaN (found by fuzz_dem_loader)") {
        const std::string tif =
            sourceDir() + "/fuzz/corpus/fuzz_dem_loader/regression_nan_origin.tif";
        expectError({tif}, tif, "geotransform holds a non-finite number");
    }
    SECTION("a named pipe") {
        const std::string fifo = dir.file("pipe.tif");
        REQUIRE(::mkfifo(fifo.c_str(), 0644) == 0);
        expectError({fifo}, fifo, "not a regular file");
    }
    SECTION("a good file followed by a missing one") {
        const std::string good = dataFile("hgt/alps/N44E006.hgt");
        if (good.empty()) return;
        const std::string missing = dir.file("N44E007.hgt");
        expectError({good, missing}, missing, "no such file");
    }
}

TEST_CASE("Dataset: a DEM without CRS opens in pixel units with a warning") {
    TempDir dir;
    const std::string file = dir.file("plain.tif");
    std::vector<float> ramp(64 * 48);
    for (int j = 0; j < 48; ++j)
        for (int i = 0; i < 64; ++i) ramp[std::size_t(j * 64 + i)] = float(i + 100 * j);
    writeGeoTiff(file, 64, 48, ramp, 0, nullptr);
    Warnings warnings;
    auto ds = Dataset::open({file}, inMemory(&warnings));
    REQUIRE(ds.ok());
    CHECK(warnings.contains(file + " has no CRS: rendering in pixel units"));
    CHECK_FALSE(ds->info().hasCrs);
    CHECK_FALSE(ds->info().epsg.has_value());
    CHECK_FALSE(ds->geo().isGeographic());
    // One world unit per pixel, x east, y north (row 0 at the top), origin at the centre.
    const terracast::GridFrame frame = ds->gridFrame(1.0);
    const glm::dvec3 w00 = frame.worldFromGrid(glm::dvec3(0, 0, 0));
    const glm::dvec3 w11 = frame.worldFromGrid(glm::dvec3(1, 1, 0));
    CHECK(w11.x - w00.x == Approx(1.0));
    CHECK(w11.y - w00.y == Approx(-1.0));
    CHECK(w00.x == Approx(0.5 - 32));
    CHECK(w00.y == Approx(24 - 0.5));
    // "lon/lat" are world coordinates.
    const glm::dvec3 w = frame.worldFromGrid(glm::dvec3(10, 20, 0));
    CHECK(*ds->heightAt(w.x, w.y) == Approx(10 + 100 * 20));
}
