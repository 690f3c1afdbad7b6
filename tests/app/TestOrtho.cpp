// terracast ortho: the GeoTIFF opened with GDAL, compared with the DEM's grid, the
// imagery sampled by GDAL at each pixel's place, and the perspective render.
#include <cmath>
#include <filesystem>
#include <fstream>

#include <gdal.h>
#include <gdal_utils.h>
#include <ogr_spatialref.h>
#include <catch2/catch.hpp>

#include <terracast/io/Dataset.h>

#include "CliSupport.h"
#include "app/ImageSupport.h"
#include "io/ImageryTestSupport.h"
#include "io/IoTestSupport.h"

using namespace terracast;
using namespace terracast::test;
namespace fs = std::filesystem;

namespace {

/// An ortho GeoTIFF read back with GDAL.
struct OrthoMap {
    int width = 0, height = 0, bands = 0;
    std::array<double, 6> gt{};
    std::string wkt;
    std::vector<std::uint8_t> rgba;  ///< pixel-interleaved
    bool alphaBand = false;
    const std::uint8_t* at(int x, int y) const {
        return rgba.data() + 4 * (std::size_t(y) * std::size_t(width) + std::size_t(x));
    }
};

OrthoMap readOrtho(const std::string& path) {
    io::ensureGdalRegistered();
    GDALDatasetH ds = GDALOpen(path.c_str(), GA_ReadOnly);
    REQUIRE(ds);
    OrthoMap m;
    m.width = GDALGetRasterXSize(ds);
    m.height = GDALGetRasterYSize(ds);
    m.bands = GDALGetRasterCount(ds);
    REQUIRE(m.bands == 4);
    REQUIRE(GDALGetGeoTransform(ds, m.gt.data()) == CE_None);
    m.wkt = GDALGetProjectionRef(ds);
    m.alphaBand = GDALGetRasterColorInterpretation(GDALGetRasterBand(ds, 4)) == GCI_AlphaBand;
    m.rgba.resize(std::size_t(4 * m.width * m.height));
    REQUIRE(GDALDatasetRasterIO(ds, GF_Read, 0, 0, m.width, m.height, m.rgba.data(), m.width,
                                m.height, GDT_Byte, 4, nullptr, 4, 4 * m.width, 1) == CE_None);
    GDALClose(ds);
    return m;
}

struct DemFile {
    int width = 0, height = 0;
    std::array<double, 6> gt{};
    std::string wkt;
};

DemFile readDem(const std::string& path) {
    io::ensureGdalRegistered();
    GDALDatasetH ds = GDALOpen(path.c_str(), GA_ReadOnly);
    REQUIRE(ds);
    DemFile d;
    d.width = GDALGetRasterXSize(ds);
    d.height = GDALGetRasterYSize(ds);
    REQUIRE(GDALGetGeoTransform(ds, d.gt.data()) == CE_None);
    d.wkt = GDALGetProjectionRef(ds);
    GDALClose(ds);
    return d;
}

bool sameCrs(const std::string& a, const std::string& b) {
    OGRSpatialReference sa, sb;
    REQUIRE(sa.importFromWkt(a.c_str()) == OGRERR_NONE);
    REQUIRE(sb.importFromWkt(b.c_str()) == OGRERR_NONE);
    return sa.IsSame(&sb) != 0;
}

}  // namespace

TEST_CASE("ortho: the default grid is the DEM's, with shading off a pixel is the imagery there",
          "[cli][ortho][realdata]") {
    const std::string dem = dataFile("drape/olinda/olinda_dem_utm25s.tif");
    const std::string landsat = dataFile("drape/olinda/L7_ETMs.tif");
    if (dem.empty() || landsat.empty()) return;
    TempDir dir;
    const auto tif = dir.file("map.tif");
    const auto r = runTerracast("ortho " + quote(dem) + " --cache-dir " + quote(dir.file("cache")) +
                                " --imagery " + quote(landsat) +
                                " --bands 3,2,1 --shade-imagery 0 --shadows -o " + quote(tif));
    INFO(r.output);
    REQUIRE(r.exitCode == 0);
    const OrthoMap map = readOrtho(tif);
    const DemFile d = readDem(dem);
    REQUIRE(map.width == d.width);
    REQUIRE(map.height == d.height);
    REQUIRE(map.gt == d.gt);
    REQUIRE(sameCrs(map.wkt, d.wkt));
    REQUIRE(map.alphaBand);
    const ReferenceSampler ref(landsat);
    int compared = 0, maxDiff = 0;
    for (int j = 0; j < map.height; ++j)
        for (int i = 0; i < map.width; ++i) {
            REQUIRE(int(map.at(i, j)[3]) == 255);  // the Olinda DEM has no holes
            // Sample (i, j) of the DEM: the centre of GDAL pixel (i + 0.5, j + 0.5).
            const double x = d.gt[0] + (i + 0.5) * d.gt[1], y = d.gt[3] + (j + 0.5) * d.gt[5];
            const int bands[3] = {3, 2, 1};
            for (int k = 0; k < 3; ++k) {
                const auto want = ref.bilinearFrom(d.wkt, bands[k], x, y);
                if (!want) break;
                const int diff = std::abs(int(map.at(i, j)[k]) - int(std::lround(*want)));
                INFO("pixel " << i << ", " << j);
                REQUIRE(diff <= 2);
                maxDiff = std::max(maxDiff, diff);
                compared += k == 2;
            }
        }
    REQUIRE(compared > 111 * 111 * 9 / 10);
    WARN("ortho vs GDAL-sampled imagery: " << compared << " pixels, max difference " << maxDiff);
}

TEST_CASE(
    "ortho: real imagery in another CRS (Landsat in EPSG:4326 over a UTM DEM) lands "
    "where GDAL samples it",
    "[cli][ortho][imagery][realdata]") {
    const std::string dem = dataFile("drape/olinda/olinda_dem_utm25s.tif");
    const std::string landsat = dataFile("drape/olinda/L7_ETMs.tif");
    if (dem.empty() || landsat.empty()) return;
    TempDir dir;
    // Bands 3, 2, 1 of the Landsat scene, reprojected to lon/lat by GDAL.
    const std::string img = dir.file("l7_4326.tif");
    {
        io::ensureGdalRegistered();
        GDALDatasetH src = GDALOpen(landsat.c_str(), GA_ReadOnly);
        REQUIRE(src);
        const char* const tArgs[] = {"-of", "VRT", "-b", "3", "-b", "2", "-b", "1", nullptr};
        GDALTranslateOptions* t = GDALTranslateOptionsNew(const_cast<char**>(tArgs), nullptr);
        GDALDatasetH rgb = GDALTranslate("", src, t, nullptr);
        GDALTranslateOptionsFree(t);
        REQUIRE(rgb);
        const char* const wArgs[] = {"-t_srs", "EPSG:4326", "-r", "bilinear", nullptr};
        GDALWarpAppOptions* w = GDALWarpAppOptionsNew(const_cast<char**>(wArgs), nullptr);
        GDALDatasetH out = GDALWarp(img.c_str(), nullptr, 1, &rgb, w, nullptr);
        GDALWarpAppOptionsFree(w);
        REQUIRE(out);
        GDALClose(out);
        GDALClose(rgb);
        GDALClose(src);
    }
    const auto tif = dir.file("map.tif");
    const auto r = runTerracast("ortho " + quote(dem) + " --no-cache --imagery " + quote(img) +
                                " --shade-imagery 0 -o " + quote(tif));
    INFO(r.output);
    REQUIRE(r.exitCode == 0);
    const OrthoMap map = readOrtho(tif);
    const DemFile d = readDem(dem);
    const ReferenceSampler ref(img);
    // Warped once more to the DEM's CRS at its own resolution, then sampled: a few
    // levels off a direct bilinear sample at sharp edges, well under one on average.
    double sum = 0;
    int n = 0, far = 0;
    for (int j = 0; j < map.height; ++j)
        for (int i = 0; i < map.width; ++i) {
            const double x = d.gt[0] + (i + 0.5) * d.gt[1], y = d.gt[3] + (j + 0.5) * d.gt[5];
            for (int k = 0; k < 3; ++k) {
                const auto want = ref.bilinearFrom(d.wkt, k + 1, x, y);
                if (!want) break;
                const int diff = std::abs(int(map.at(i, j)[k]) - int(std::lround(*want)));
                sum += diff;
                ++n;
                far += diff > 8;
            }
        }
    REQUIRE(n > 3 * 111 * 111 * 9 / 10);
    REQUIRE(sum / n < 1.0);
    REQUIRE(far < n / 100);
    WARN("reprojected imagery vs GDAL: mean " << sum / n << " levels, " << far << " of " << n
                                              << " samples more than 8 off");
}

TEST_CASE("ortho: colours equal the perspective render's at the same place",
          "[cli][ortho][realdata]") {
    const std::string dem = dataFile("drape/olinda/olinda_dem_utm25s.tif");
    if (dem.empty()) return;
    TempDir dir;
    const std::string cache = " --cache-dir " + quote(dir.file("cache"));
    const auto tif = dir.file("map.tif"), png = dir.file("view.png"), exr = dir.file("d.exr");
    REQUIRE(runTerracast("ortho " + quote(dem) + cache + " --exaggeration 3 -o " + quote(tif))
                .exitCode == 0);
    const auto r = runTerracast("render " + quote(dem) + cache +
                                " --exaggeration 3 --haze 0 --size 640x400 --look-at -8.0,-34.87 "
                                "--range 8000 --pitch -60 --earth flat -o " +
                                quote(png) + " --depth " + quote(exr));
    INFO(r.output);
    REQUIRE(r.exitCode == 0);
    const OrthoMap map = readOrtho(tif);
    const Image8 img = readImage8(png);
    const std::vector<float> depth = readDepth(exr, img.width, img.height);
    TempDir cacheDir;
    io::OpenOptions options;
    options.cacheDir = cacheDir.path();
    auto dataset = io::Dataset::open({dem}, options);
    REQUIRE(dataset);
    // The map frame's shading, as ortho's (a round-Earth render lights each point in
    // ECEF: a level apart here and there).
    const Terrain terrain = dataset->terrain(3.0, EarthModel{false, 0.0});
    const World world = dataset->world(terrain);
    const Camera camera =
        cameraFromPose(world, parsePose(img.camera), img.fovDeg, img.width, img.height);
    int compared = 0, maxDiff = 0;
    for (int y = 0; y < img.height; ++y)
        for (int x = 0; x < img.width; ++x) {
            const float t = depth[std::size_t(y * img.width + x)];
            if (!std::isfinite(t)) continue;
            const WorldRay ray = camera.primaryRay(x, y);
            const glm::dvec3 g = world.gridFromWorld(ray.origin + double(t) * ray.dir);
            const int i = int(std::lround(g.x)), j = int(std::lround(g.y));
            const double u = g.x - i, v = g.y - j;
            // Near sample (i, j), inside the triangle the ortho ray there hits (cell (i, j),
            // the u >= v half), so both shade the same triangle at nearly the same height.
            if (!(v >= 0.0 && u >= v && u < 0.03)) continue;
            if (i < 0 || j < 0 || i >= map.width - 1 || j >= map.height - 1) continue;
            for (int k = 0; k < 3; ++k) {
                const int diff = std::abs(int(map.at(i, j)[k]) - int(img.at(x, y)[k]));
                INFO("render pixel " << x << ", " << y << " near sample " << i << ", " << j);
                REQUIRE(diff <= 3);
                maxDiff = std::max(maxDiff, diff);
            }
            ++compared;
        }
    REQUIRE(compared > 50);
    WARN("ortho vs render: " << compared << " pixels, max difference " << maxDiff);
}

TEST_CASE("ortho: alpha is 0 off the DEM's surface: outside it and in its holes", "[cli][ortho]") {
    TempDir dir;
    // A geographic DEM with a nodata block in the middle.
    const int w = 40, h = 30;
    std::vector<float> v(std::size_t(w * h));
    for (int j = 0; j < h; ++j)
        for (int i = 0; i < w; ++i)
            v[std::size_t(j * w + i)] = (i >= 10 && i < 15 && j >= 8 && j < 12)
                                            ? -9999.0f
                                            : float(100.0 + 30.0 * std::sin(i / 4.0 + j / 6.0));
    const double gt[6] = {10.0, 0.001, 0.0, 45.0, 0.0, -0.001};
    const double nodata = -9999.0;
    const auto dem = dir.file("holes.tif");
    writeGeoTiff(dem, w, h, v, 4326, gt, &nodata);
    const auto tif = dir.file("map.tif");
    // One pixel of margin on every side: the extent grows by a DEM pixel.
    const auto r = runTerracast("ortho " + quote(dem) +
                                " --no-cache --extent 9.999,44.969,10.041,45.001 -o " + quote(tif));
    INFO(r.output);
    REQUIRE(r.exitCode == 0);
    const OrthoMap map = readOrtho(tif);
    REQUIRE(map.width == w + 2);
    REQUIRE(map.height == h + 2);
    REQUIRE(map.gt[0] == Approx(9.999));
    REQUIRE(map.gt[1] == Approx(0.001));
    auto valid = [&](int i, int j) {
        return i >= 0 && j >= 0 && i < w && j < h && v[std::size_t(j * w + i)] != -9999.0f;
    };
    auto completeCell = [&](int i, int j) {
        return valid(i, j) && valid(i + 1, j) && valid(i, j + 1) && valid(i + 1, j + 1);
    };
    for (int y = 0; y < map.height; ++y)
        for (int x = 0; x < map.width; ++x) {
            const int i = x - 1, j = y - 1;  // the DEM sample under this pixel's centre
            const bool onSurface = completeCell(i, j) || completeCell(i - 1, j) ||
                                   completeCell(i, j - 1) || completeCell(i - 1, j - 1);
            INFO("pixel " << x << ", " << y);
            REQUIRE(int(map.at(x, y)[3]) == (onSurface ? 255 : 0));
            if (!onSurface) REQUIRE(int(map.at(x, y)[0]) == 0);
        }
}

TEST_CASE("ortho: --t_srs and --resolution set the grid, colours follow the imagery there",
          "[cli][ortho][realdata]") {
    const std::string dem = dataFile("drape/olinda/olinda_dem_utm25s.tif");
    const std::string landsat = dataFile("drape/olinda/L7_ETMs.tif");
    if (dem.empty() || landsat.empty()) return;
    TempDir dir;
    const auto tif = dir.file("map4326.tif");
    const auto r = runTerracast("ortho " + quote(dem) + " --cache-dir " + quote(dir.file("cache")) +
                                " --imagery " + quote(landsat) +
                                " --bands 3,2,1 --shade-imagery 0 --t_srs EPSG:4326 "
                                "--resolution 0.0005 -o " +
                                quote(tif));
    INFO(r.output);
    REQUIRE(r.exitCode == 0);
    const OrthoMap map = readOrtho(tif);
    OGRSpatialReference wgs84;
    wgs84.importFromEPSG(4326);
    OGRSpatialReference out;
    REQUIRE(out.importFromWkt(map.wkt.c_str()) == OGRERR_NONE);
    REQUIRE(out.IsSame(&wgs84));
    REQUIRE(map.gt[1] == 0.0005);
    REQUIRE(map.gt[5] == -0.0005);
    // The DEM spans about 0.09 degrees each way.
    REQUIRE(map.width == Approx(0.0905 / 0.0005).margin(3));
    const ReferenceSampler ref(landsat);
    int compared = 0, transparent = 0;
    for (int y = 0; y < map.height; ++y)
        for (int x = 0; x < map.width; ++x) {
            if (map.at(x, y)[3] == 0) {
                ++transparent;  // corners of the lon/lat box outside the UTM grid
                continue;
            }
            const double lon = map.gt[0] + (x + 0.5) * map.gt[1];
            const double lat = map.gt[3] + (y + 0.5) * map.gt[5];
            const int bands[3] = {3, 2, 1};
            for (int k = 0; k < 3; ++k) {
                const auto want = ref.bilinearLonLat(bands[k], lon, lat);
                if (!want) break;
                INFO("pixel " << x << ", " << y);
                REQUIRE(std::abs(int(map.at(x, y)[k]) - int(std::lround(*want))) <= 2);
                compared += k == 2;
            }
        }
    REQUIRE(compared > map.width * map.height * 8 / 10);
    REQUIRE(transparent > 0);
}

TEST_CASE("ortho: bad arguments are one error line and no file", "[cli][ortho]") {
    TempDir dir;
    const fs::path out = dir.path() / "map.tif";
    const std::string base = "ortho " + quote(samplePath()) + " --no-cache ";
    std::string args, needle;
    SECTION("not a GeoTIFF name") {
        args = base + "-o " + quote(dir.file("map.png"));
        needle = "GeoTIFF";
    }
    SECTION("unknown CRS") {
        args = base + "--t_srs EPSG:999999 -o " + quote(out.string());
        needle = "--t_srs";
    }
    SECTION("empty extent") {
        args = base + "--extent 5,5,4,6 -o " + quote(out.string());
        needle = "--extent";
    }
    SECTION("absurd resolution") {
        args = base + "--resolution 0.00001 -o " + quote(out.string());
        needle = "65536";
    }
    const auto r = runTerracast(args);
    INFO(r.output);
    REQUIRE(r.exitCode == 1);
    REQUIRE(r.output.find(needle) != std::string::npos);
    REQUIRE_FALSE(fs::exists(out));
    for (const auto& e : fs::directory_iterator(dir.path()))
        REQUIRE(e.path().string().find(".tmp.") == std::string::npos);
}

TEST_CASE("ortho: the hillshade is gdaldem hillshade's in place, not a pixel off",
          "[cli][ortho][realdata]") {
    const std::string dem = dataFile("dem/projected/lf_elev_220_mt_hood_utm.tif");
    if (dem.empty()) return;
    TempDir dir;
    // One white for every height: the red channel is 255 · (0.3 + 0.7 · max(0, n · sun)).
    const std::string ramp = dir.file("white.txt");
    std::ofstream(ramp) << "0 255 255 255\n";
    const auto tif = dir.file("map.tif");
    const auto r = runTerracast("ortho " + quote(dem) + " --no-cache --color-ramp " + quote(ramp) +
                                " -o " + quote(tif));
    INFO(r.output);
    REQUIRE(r.exitCode == 0);
    const OrthoMap map = readOrtho(tif);
    // gdaldem hillshade (Horn's method, azimuth 315°, altitude 45°): 1..255, 0 at the edges.
    io::ensureGdalRegistered();
    GDALDatasetH src = GDALOpen(dem.c_str(), GA_ReadOnly);
    REQUIRE(src);
    GDALDEMProcessingOptions* options = GDALDEMProcessingOptionsNew(nullptr, nullptr);
    GDALDatasetH shade = GDALDEMProcessing(dir.file("hillshade.tif").c_str(), src, "hillshade",
                                           nullptr, options, nullptr);
    GDALDEMProcessingOptionsFree(options);
    REQUIRE(shade);
    REQUIRE(GDALGetRasterXSize(shade) == map.width);
    REQUIRE(GDALGetRasterYSize(shade) == map.height);
    std::vector<std::uint8_t> gdal(std::size_t(map.width) * std::size_t(map.height));
    REQUIRE(GDALRasterIO(GDALGetRasterBand(shade, 1), GF_Read, 0, 0, map.width, map.height,
                         gdal.data(), map.width, map.height, GDT_Byte, 0, 0) == CE_None);
    GDALClose(shade);
    GDALClose(src);
    // Pearson correlation of ortho's shade at (i, j) with gdaldem's at (i + dx, j).
    auto correlation = [&](int dx) {
        double n = 0, sa = 0, sb = 0, saa = 0, sbb = 0, sab = 0;
        for (int j = 2; j < map.height - 2; ++j)
            for (int i = 2; i < map.width - 3; ++i) {
                const std::uint8_t g =
                    gdal[std::size_t(j) * std::size_t(map.width) + std::size_t(i + dx)];
                if (g == 0 || map.at(i, j)[3] != 255) continue;  // gdaldem's nodata, holes
                const double a = map.at(i, j)[0], b = g;
                n += 1;
                sa += a;
                sb += b;
                saa += a * a;
                sbb += b * b;
                sab += a * b;
            }
        REQUIRE(n > 0.9 * (map.width - 5) * (map.height - 4));
        const double cov = sab / n - (sa / n) * (sb / n);
        return cov / std::sqrt((saa / n - (sa / n) * (sa / n)) * (sbb / n - (sb / n) * (sb / n)));
    };
    const double inPlace = correlation(0), shifted = correlation(1);
    WARN("ortho's shade vs gdaldem hillshade: correlation " << inPlace << " in place, " << shifted
                                                            << " one pixel east");
    REQUIRE(inPlace > shifted);
    REQUIRE(inPlace > 0.99);
}
