#include <algorithm>
#include <filesystem>
#include <fstream>

#include <catch2/catch.hpp>

#include <terracast/core/Shading.h>
#include <terracast/io/Dataset.h>
#include <terracast/io/DrapedImagery.h>

#include "TestData.h"
#include "io/ImageryTestSupport.h"
#include "io/IoTestSupport.h"

using namespace terracast;
using namespace terracast::test;
namespace fs = std::filesystem;

namespace {

/// A geographic DEM (EPSG:4326): 61 x 51 samples of 0.002 degrees from lon 10.0,
/// lat 45.1 (pixel edges), smooth hills.
std::string writeGeographicDem(const TempDir& dir) {
    const std::string path = dir.file("dem4326.tif");
    const int w = 61, h = 51;
    std::vector<float> v(std::size_t(w * h));
    for (int j = 0; j < h; ++j)
        for (int i = 0; i < w; ++i)
            v[std::size_t(j * w + i)] = float(300.0 + 80.0 * std::sin(i / 7.0) * std::cos(j / 5.0));
    const double gt[6] = {10.0, 0.002, 0.0, 45.1, 0.0, -0.002};
    writeGeoTiff(path, w, h, v, 4326, gt);
    return path;
}

io::Dataset openDem(const std::string& path, const TempDir& cache) {
    io::OpenOptions options;
    options.cacheDir = cache.path();
    options.showProgress = false;
    auto ds = io::Dataset::open({path}, options);
    REQUIRE(ds);
    return std::move(ds).value();
}

io::ImageryLoadOptions quietOptions(Warnings& warnings) {
    io::ImageryLoadOptions options;
    options.showProgress = false;
    options.warn = warnings.sink();
    return options;
}

/// World position and lon/lat of DEM sample (i, j).
struct SamplePoint {
    glm::dvec2 world;
    double lon, lat;
};
SamplePoint samplePoint(const io::Dataset& dem, double i, double j) {
    const glm::dvec3 w = dem.gridFrame(1.0).worldFromGrid({i, j, 0.0});
    const glm::dvec3 ll = dem.geo().lonLatHeightFromWorld(w);
    return {glm::dvec2(w.x, w.y), ll.x, ll.y};
}

/// Compares the layers' colours with the reference at a grid of DEM positions;
/// returns how many were compared (all within `tolerance` levels).
int compareWithReference(const io::Dataset& dem, const io::DrapedImagery& imagery,
                         const ReferenceSampler& ref, const std::array<int, 3>& bands,
                         double tolerance,
                         const std::function<double(int, double)>& expected = nullptr) {
    int compared = 0;
    for (double j = 0.0; j <= 50.0; j += 1.7)
        for (double i = 0.0; i <= 60.0; i += 1.3) {
            const SamplePoint p = samplePoint(dem, i, j);
            std::array<double, 3> want{};
            bool inside = true;
            for (int k = 0; k < 3; ++k) {
                const auto v = ref.bilinearLonLat(bands[std::size_t(k)], p.lon, p.lat);
                if (!v)
                    inside = false;
                else
                    want[std::size_t(k)] = expected ? expected(k, *v) : *v;
            }
            if (!inside) continue;
            const glm::vec4 got = compositeImagery(imagery.layers(), p.world);
            INFO("DEM position " << i << ", " << j << " lon " << p.lon << " lat " << p.lat);
            REQUIRE(got.w == Approx(1.0f));
            for (int k = 0; k < 3; ++k)
                REQUIRE(std::abs(got[k] * 255.0 - want[std::size_t(k)]) <= tolerance);
            ++compared;
        }
    return compared;
}

}  // namespace

TEST_CASE("ImageryLoader: imagery in another CRS is warped onto the DEM where it lies",
          "[imagery]") {
    TempDir dir, cache;
    const io::Dataset dem = openDem(writeGeographicDem(dir), cache);
    // Web Mercator, 100 m pixels, covering the DEM (lon 10.0..10.12, lat 45.0..45.1).
    const std::string img = dir.file("mercator.tif");
    writeRaster(img, 200, 220, 3, GDT_Byte, {1110000.0, 100.0, 0.0, 5640000.0, 0.0, -100.0}, 3857,
                [](int c, int r, int b) { return testPattern(c, r, b); });
    Warnings warnings;
    auto imagery = io::DrapedImagery::load({img}, dem, quietOptions(warnings));
    REQUIRE(imagery);
    REQUIRE(imagery->layers().size() == 1);
    const io::ImagerySourceInfo& info = imagery->sources().front();
    REQUIRE(info.overlaps);
    // Its own resolution (100 m of Mercator is ~70.7 m on the ground at 45 deg, about
    // 0.00090 deg of longitude and 0.00064 of latitude; square pixels of equal area),
    // not the DEM's 0.002 deg.
    REQUIRE(info.geoTransform[1] == Approx(std::sqrt(0.000898 * 0.000636)).epsilon(0.05));
    const ReferenceSampler ref(img);
    REQUIRE(compareWithReference(dem, imagery.value(), ref, {1, 2, 3}, 4.0) > 1000);
}

TEST_CASE("ImageryLoader: same-CRS imagery is copied pixel for pixel at its resolution",
          "[imagery]") {
    TempDir dir, cache;
    const io::Dataset dem = openDem(writeGeographicDem(dir), cache);
    const std::string img = dir.file("fine.tif");
    writeRaster(img, 300, 260, 3, GDT_Byte, {9.99, 0.0005, 0.0, 45.11, 0.0, -0.0005}, 4326,
                [](int c, int r, int b) { return testPattern(c, r, b); });
    Warnings warnings;
    auto imagery = io::DrapedImagery::load({img}, dem, quietOptions(warnings));
    REQUIRE(imagery);
    const auto& gt = imagery->sources().front().geoTransform;
    REQUIRE(gt[1] == 0.0005);
    // The warped grid is the source's own: its origin lies on the source's pixel edges.
    const double offset = (gt[0] - 9.99) / 0.0005;
    REQUIRE(std::abs(offset - std::round(offset)) < 1e-6);
    const ReferenceSampler ref(img);
    REQUIRE(compareWithReference(dem, imagery.value(), ref, {1, 2, 3}, 1.0) > 1000);
}

TEST_CASE("ImageryLoader: partial, missing and later imagery", "[imagery]") {
    TempDir dir, cache;
    const io::Dataset dem = openDem(writeGeographicDem(dir), cache);
    // Covers the western half of the DEM (lon 10.00..10.06), pure red.
    const std::string west = dir.file("west.tif");
    writeRaster(west, 60, 120, 3, GDT_Byte, {9.99, 0.001, 0.0, 45.11, 0.0, -0.001}, 4326,
                [](int, int, int b) { return b == 0 ? 255.0 : 0.0; });
    // Far away: Greece.
    const std::string away = dir.file("away.tif");
    writeRaster(away, 50, 50, 3, GDT_Byte, {21.0, 0.01, 0.0, 39.0, 0.0, -0.01}, 4326,
                [](int, int, int) { return 100.0; });
    Warnings warnings;
    SECTION("partly covering: colour in the west, nothing in the east") {
        auto imagery = io::DrapedImagery::load({west}, dem, quietOptions(warnings));
        REQUIRE(imagery);
        REQUIRE(warnings.lines.empty());
        for (double j : {0.0, 20.0, 50.0}) {
            const auto inWest = compositeImagery(imagery->layers(), samplePoint(dem, 5.0, j).world);
            REQUIRE(inWest.w == Approx(1.0f));
            REQUIRE(inWest.x == Approx(1.0f));
            REQUIRE(compositeImagery(imagery->layers(), samplePoint(dem, 40.0, j).world).w == 0.0f);
        }
    }
    SECTION("not covering: one warning naming the file, no layer") {
        auto imagery = io::DrapedImagery::load({away}, dem, quietOptions(warnings));
        REQUIRE(imagery);
        REQUIRE(imagery->layers().empty());
        REQUIRE(warnings.lines.size() == 1);
        REQUIRE(warnings.contains("away.tif does not overlap the DEM"));
    }
    SECTION("later files lie on top") {
        const std::string blue = dir.file("blue.tif");
        writeRaster(blue, 200, 200, 3, GDT_Byte, {9.9, 0.002, 0.0, 45.2, 0.0, -0.002}, 4326,
                    [](int, int, int b) { return b == 2 ? 255.0 : 0.0; });
        auto redOnTop = io::DrapedImagery::load({blue, away, west}, dem, quietOptions(warnings));
        REQUIRE(redOnTop);
        REQUIRE(redOnTop->layers().size() == 2);
        const glm::dvec2 p = samplePoint(dem, 10.0, 10.0).world;
        REQUIRE(compositeImagery(redOnTop->layers(), p).x == Approx(1.0f));
        auto blueOnTop = io::DrapedImagery::load({west, blue}, dem, quietOptions(warnings));
        REQUIRE(blueOnTop);
        REQUIRE(compositeImagery(blueOnTop->layers(), p).z == Approx(1.0f));
    }
}

TEST_CASE("ImageryLoader: a paletted image shows its palette's colours", "[imagery]") {
    TempDir dir, cache;
    const io::Dataset dem = openDem(writeGeographicDem(dir), cache);
    const std::string img = dir.file("palette.tif");
    GDALColorTableH table = GDALCreateColorTable(GPI_RGB);
    const GDALColorEntry colors[4] = {
        {200, 30, 40, 255}, {20, 180, 60, 255}, {10, 20, 230, 255}, {250, 240, 10, 255}};
    for (int k = 0; k < 4; ++k) GDALSetColorEntry(table, k, &colors[k]);
    auto index = [](int c, int r) { return ((c / 10) + (r / 10)) % 4; };
    writeRaster(
        img, 140, 120, 1, GDT_Byte, {9.99, 0.001, 0.0, 45.11, 0.0, -0.001}, 4326,
        [&](int c, int r, int) { return double(index(c, r)); }, std::nullopt, table);
    GDALDestroyColorTable(table);
    Warnings warnings;
    auto imagery = io::DrapedImagery::load({img}, dem, quietOptions(warnings));
    REQUIRE(imagery);
    REQUIRE(imagery->layers().size() == 1);
    const ReferenceSampler ref(img);
    int checked = 0;
    for (double j = 0.0; j <= 50.0; j += 2.3)
        for (double i = 0.0; i <= 60.0; i += 1.9) {
            const SamplePoint p = samplePoint(dem, i, j);
            const auto px = ref.pixelOf(p.lon, p.lat);
            const int c = int(px[0]), r = int(px[1]);
            // Away from the blocks' edges the colour is the palette entry itself.
            if (std::abs(std::fmod(px[0], 10.0) - 5.0) > 3.5 ||
                std::abs(std::fmod(px[1], 10.0) - 5.0) > 3.5)
                continue;
            const GDALColorEntry& e = colors[index(c, r)];
            const glm::vec4 got = compositeImagery(imagery->layers(), p.world);
            REQUIRE(std::lround(got.x * 255) == e.c1);
            REQUIRE(std::lround(got.y * 255) == e.c2);
            REQUIRE(std::lround(got.z * 255) == e.c3);
            ++checked;
        }
    REQUIRE(checked > 50);
}

TEST_CASE("ImageryLoader: 16-bit multi-band imagery gets --bands and a 2-98 % stretch",
          "[imagery]") {
    TempDir dir, cache;
    const io::Dataset dem = openDem(writeGeographicDem(dir), cache);
    const std::string img = dir.file("uint16x4.tif");
    const int w = 140, h = 120;
    // Band b: 1000 + 12 * pattern (1000..4060), with bright outliers (1.2 %) the stretch
    // ignores, in columns west of the DEM (so no compared position interpolates them).
    auto value = [](int c, int r, int b) {
        if (c < 5 && r % 3 == 0) return 60000.0;
        return 1000.0 + 12.0 * testPattern(c, r, b) + 100.0 * b;
    };
    writeRaster(img, w, h, 4, GDT_UInt16, {9.99, 0.001, 0.0, 45.11, 0.0, -0.001}, 4326, value);
    // The exact 2nd and 98th percentiles of each band (independent of GDAL's histogram).
    std::array<std::array<double, 2>, 4> range{};
    for (int b = 0; b < 4; ++b) {
        std::vector<double> v;
        for (int r = 0; r < h; ++r)
            for (int c = 0; c < w; ++c) v.push_back(value(c, r, b));
        std::sort(v.begin(), v.end());
        range[std::size_t(b)] = {v[std::size_t(0.02 * double(v.size()))],
                                 v[std::size_t(0.98 * double(v.size()))]};
    }
    Warnings warnings;
    io::ImageryLoadOptions options = quietOptions(warnings);
    options.bands = {3, 2, 1};
    auto imagery = io::DrapedImagery::load({img}, dem, options);
    REQUIRE(imagery);
    const ReferenceSampler ref(img);
    const std::array<int, 3> bands{3, 2, 1};
    INFO(imagery->sources().front().description << "; exact band 3 " << range[2][0] << ".."
                                                << range[2][1]);
    // Expected: the reference bilinear value through the exact percentile stretch (the
    // tolerance covers the histogram's bucket width and the stretch-then-interpolate order).
    const int compared =
        compareWithReference(dem, imagery.value(), ref, bands, 4.0, [&](int k, double v) {
            const auto& rg = range[std::size_t(bands[std::size_t(k)] - 1)];
            return std::clamp(255.0 * (v - rg[0]) / (rg[1] - rg[0]), 0.0, 255.0);
        });
    REQUIRE(compared > 500);
    REQUIRE(imagery->sources().front().description.find("stretched") != std::string::npos);

    SECTION("bad --bands name the file") {
        options.bands = {5, 2, 1};
        auto bad = io::DrapedImagery::load({img}, dem, options);
        REQUIRE_FALSE(bad);
        REQUIRE(bad.error().find("uint16x4.tif") != std::string::npos);
        REQUIRE(bad.error().find("4 bands") != std::string::npos);
    }
}

TEST_CASE(
    "ImageryLoader: the warped imagery is cached beside the DEM's cache and rebuilt "
    "when it does not check out",
    "[imagery]") {
    TempDir dir, cache;
    const io::Dataset dem = openDem(writeGeographicDem(dir), cache);
    const std::string img = dir.file("rgb.tif");
    writeRaster(img, 200, 220, 3, GDT_Byte, {1110000.0, 100.0, 0.0, 5640000.0, 0.0, -100.0}, 3857,
                [](int c, int r, int b) { return testPattern(c, r, b); });
    Warnings warnings;
    auto first = io::DrapedImagery::load({img}, dem, quietOptions(warnings));
    REQUIRE(first);
    const io::ImagerySourceInfo a = first->sources().front();
    REQUIRE_FALSE(a.cacheHit);
    REQUIRE(fs::path(a.cachePath).parent_path() == fs::path(dem.info().cachePath).parent_path());
    const std::size_t bytes = std::size_t(4 * a.width * a.height);
    const std::vector<std::uint8_t> pixels(first->layers().front().data(),
                                           first->layers().front().data() + bytes);
    auto second = io::DrapedImagery::load({img}, dem, quietOptions(warnings));
    REQUIRE(second);
    REQUIRE(second->sources().front().cacheHit);
    REQUIRE(std::equal(pixels.begin(), pixels.end(), second->layers().front().data()));
    second = io::DrapedImagery();
    first = io::DrapedImagery();
    {
        std::fstream f(a.cachePath, std::ios::in | std::ios::out | std::ios::binary);
        f.seekp(30);
        f.put('\x7f');
    }
    auto third = io::DrapedImagery::load({img}, dem, quietOptions(warnings));
    REQUIRE(third);
    REQUIRE_FALSE(third->sources().front().cacheHit);
    REQUIRE(std::equal(pixels.begin(), pixels.end(), third->layers().front().data()));
}

TEST_CASE("ImageryLoader: unreadable imagery is one error naming the file", "[imagery]") {
    TempDir dir, cache;
    const io::Dataset dem = openDem(writeGeographicDem(dir), cache);
    Warnings warnings;
    SECTION("missing") {
        auto r = io::DrapedImagery::load({dir.file("nope.tif")}, dem, quietOptions(warnings));
        REQUIRE_FALSE(r);
        REQUIRE(r.error().find("nope.tif") != std::string::npos);
    }
    SECTION("not a raster") {
        const std::string txt = dir.file("notes.tif");
        std::ofstream(txt) << "not an image\n";
        auto r = io::DrapedImagery::load({txt}, dem, quietOptions(warnings));
        REQUIRE_FALSE(r);
        REQUIRE(r.error().find("notes.tif") != std::string::npos);
    }
    SECTION("truncated") {
        const std::string img = dir.file("cut.tif");
        writeRaster(img, 200, 220, 3, GDT_Byte, {9.99, 0.0005, 0.0, 45.11, 0.0, -0.0005}, 4326,
                    [](int c, int r, int b) { return testPattern(c, r, b); });
        fs::resize_file(img, fs::file_size(img) / 2);
        auto r = io::DrapedImagery::load({img}, dem, quietOptions(warnings));
        REQUIRE_FALSE(r);
        REQUIRE(r.error().find("cut.tif") != std::string::npos);
    }
}

TEST_CASE("ImageryLoader: two bands are shown as grey with a warning, an alien CRS is an error",
          "[imagery]") {
    TempDir dir, cache;
    const io::Dataset dem = openDem(writeGeographicDem(dir), cache);
    Warnings warnings;
    SECTION("2 bands, no colour interpretation: band 1 as grey, said once") {
        const std::string img = dir.file("two.tif");
        writeRaster(img, 200, 220, 2, GDT_Byte, {9.99, 0.0005, 0.0, 45.11, 0.0, -0.0005}, 4326,
                    [](int, int, int b) { return b == 0 ? 200.0 : 50.0; });
        auto imagery = io::DrapedImagery::load({img}, dem, quietOptions(warnings));
        REQUIRE(imagery);
        REQUIRE(warnings.lines.size() == 1);
        REQUIRE(warnings.contains("two.tif: 2 bands"));
        const auto c = compositeImagery(imagery->layers(), samplePoint(dem, 20.0, 20.0).world);
        REQUIRE(c.w == Approx(1.0f));
        REQUIRE(c.x == Approx(200.0f / 255.0f));
        REQUIRE(c.y == Approx(c.x));
    }
    SECTION("a CRS with no transformation to the DEM's (a Mars ellipsoid)") {
        const std::string img = dir.file("mars.tif");
        writeRaster(img, 50, 50, 3, GDT_Byte, {10.0, 0.001, 0.0, 45.1, 0.0, -0.001}, 0,
                    [](int, int, int) { return 100.0; });
        GDALDatasetH ds = GDALOpen(img.c_str(), GA_Update);
        REQUIRE(ds);
        OGRSpatialReference mars;
        REQUIRE(mars.SetFromUserInput("+proj=longlat +a=3396190 +b=3376200 +no_defs") ==
                OGRERR_NONE);
        REQUIRE(GDALSetSpatialRef(ds, OGRSpatialReference::ToHandle(&mars)) == CE_None);
        GDALClose(ds);
        auto r = io::DrapedImagery::load({img}, dem, quietOptions(warnings));
        REQUIRE_FALSE(r);
        REQUIRE(r.error().find("mars.tif: no transformation") != std::string::npos);
        REQUIRE(r.error().size() < 300);  // one readable line, not GDAL's WKT dump
    }
}

TEST_CASE("ImageryLoader: a PNG with a world file and no CRS is placed in the DEM's CRS",
          "[imagery]") {
    TempDir dir, cache;
    const io::Dataset dem = openDem(writeGeographicDem(dir), cache);
    const std::string tif = dir.file("source.tif"), png = dir.file("photo.png");
    writeRaster(tif, 150, 130, 3, GDT_Byte, {9.99, 0.001, 0.0, 45.11, 0.0, -0.001}, 0,
                [](int c, int r, int b) { return testPattern(c, r, b); });
    {
        GDALDatasetH src = GDALOpen(tif.c_str(), GA_ReadOnly);
        REQUIRE(src);
        const char* const options[] = {"WORLDFILE=YES", nullptr};
        GDALDatasetH out = GDALCreateCopy(GDALGetDriverByName("PNG"), png.c_str(), src, FALSE,
                                          const_cast<char**>(options), nullptr, nullptr);
        REQUIRE(out);
        GDALClose(out);
        GDALClose(src);
    }
    REQUIRE(fs::exists(dir.file("photo.wld")));
    Warnings warnings;
    auto imagery = io::DrapedImagery::load({png}, dem, quietOptions(warnings));
    REQUIRE(imagery);
    REQUIRE(warnings.contains("photo.png has no CRS: assuming the DEM's (EPSG:4326)"));
    REQUIRE(imagery->layers().size() == 1);
    // The reference reads the same pixels from the GeoTIFF, placed in EPSG:4326.
    const std::string placed = dir.file("placed.tif");
    writeRaster(placed, 150, 130, 3, GDT_Byte, {9.99, 0.001, 0.0, 45.11, 0.0, -0.001}, 4326,
                [](int c, int r, int b) { return testPattern(c, r, b); });
    const ReferenceSampler ref(placed);
    REQUIRE(compareWithReference(dem, imagery.value(), ref, {1, 2, 3}, 1.0) > 1000);
}

namespace {

/// The RGBA bytes of a layer.
std::vector<std::uint8_t> layerBytes(const ImageryLayer& layer) {
    return {layer.data(),
            layer.data() + 4 * std::size_t(layer.width()) * std::size_t(layer.height())};
}

io::ImagerySource bandFiles(std::vector<std::string> files) {
    return io::ImagerySource{std::move(files), true};
}

/// `source` warped by GDAL (-r `resampling`, exact transformation) onto `gt`'s grid of
/// `width` x `height` in `dstWkt`: Float32 bands, then an alpha band.
std::vector<float> gdalWarpReference(const std::string& source, const std::string& dstWkt,
                                     const std::array<double, 6>& gt, int width, int height,
                                     const char* resampling, int& bandsOut) {
    GDALDatasetH src = GDALOpen(source.c_str(), GA_ReadOnly);
    REQUIRE(src);
    char buf[4][64];
    std::snprintf(buf[0], 64, "%.17g", gt[0]);
    std::snprintf(buf[1], 64, "%.17g", gt[3] + height * gt[5]);
    std::snprintf(buf[2], 64, "%.17g", gt[0] + width * gt[1]);
    std::snprintf(buf[3], 64, "%.17g", gt[3]);
    const std::string w = std::to_string(width), h = std::to_string(height);
    const char* const args[] = {"-of",     "MEM",     "-t_srs",  dstWkt.c_str(), "-te",
                                buf[0],    buf[1],    buf[2],    buf[3],         "-ts",
                                w.c_str(), h.c_str(), "-r",      resampling,     "-et",
                                "0",       "-ot",     "Float32", "-dstalpha",    nullptr};
    GDALWarpAppOptions* options = GDALWarpAppOptionsNew(const_cast<char**>(args), nullptr);
    REQUIRE(options);
    GDALDatasetH out = GDALWarp("", nullptr, 1, &src, options, nullptr);
    GDALWarpAppOptionsFree(options);
    REQUIRE(out);
    bandsOut = GDALGetRasterCount(out);
    std::vector<float> v(std::size_t(width) * std::size_t(height) * std::size_t(bandsOut));
    REQUIRE(GDALDatasetRasterIO(out, GF_Read, 0, 0, width, height, v.data(), width, height,
                                GDT_Float32, bandsOut, nullptr, 0, 0, 0) == CE_None);
    GDALClose(out);
    GDALClose(src);
    return v;  // band-sequential
}

}  // namespace

TEST_CASE("ImageryLoader: band files make the layer of the RGB file they were split from",
          "[imagery][realdata]") {
    const std::string demFile = dataFile("drape/olinda/olinda_dem_utm25s.tif");
    const std::string landsat = dataFile("drape/olinda/L7_ETMs.tif");
    if (demFile.empty() || landsat.empty()) return;
    TempDir dir, cache;
    const io::Dataset dem = openDem(demFile, cache);
    const std::string r = dir.file("b3.tif"), g = dir.file("b2.tif"), b = dir.file("b1.tif");
    writeBandFile(landsat, 3, r);
    writeBandFile(landsat, 2, g);
    writeBandFile(landsat, 1, b);
    Warnings warnings;
    io::ImageryLoadOptions options = quietOptions(warnings);
    options.bands = {3, 2, 1};
    auto whole = io::DrapedImagery::load({landsat}, dem, options);
    REQUIRE(whole);
    REQUIRE(whole->layers().size() == 1);
    // --bands is for --imagery files: band files are taken in order whatever it says.
    auto split = io::DrapedImagery::load(std::vector{bandFiles({r, g, b})}, dem, options);
    REQUIRE(split);
    REQUIRE(split->layers().size() == 1);
    const io::ImagerySourceInfo& info = split->sources().front();
    INFO(info.description);
    REQUIRE(info.file == r + "+" + g + "+" + b);
    REQUIRE(info.description.find("bands 1,2,3 (one per file)") != std::string::npos);
    REQUIRE(info.geoTransform == whole->sources().front().geoTransform);
    REQUIRE(layerBytes(split->layers().front()) == layerBytes(whole->layers().front()));
    REQUIRE(warnings.lines.empty());

    SECTION("one band file is grey") {
        options.bands = {2};
        auto grey = io::DrapedImagery::load({landsat}, dem, options);
        auto one = io::DrapedImagery::load(std::vector{bandFiles({g})}, dem, options);
        REQUIRE(grey);
        REQUIRE(one);
        REQUIRE(layerBytes(one->layers().front()) == layerBytes(grey->layers().front()));
    }
    SECTION("the cache holds the composition and goes stale when any band file changes") {
        REQUIRE_FALSE(info.cachePath.empty());
        REQUIRE(info.cachePath != whole->sources().front().cachePath);
        auto again = io::DrapedImagery::load(std::vector{bandFiles({r, g, b})}, dem, options);
        REQUIRE(again);
        REQUIRE(again->sources().front().cacheHit);
        REQUIRE(again->sources().front().cachePath == info.cachePath);
        // Another order is another image, with a cache of its own.
        auto swapped = io::DrapedImagery::load(std::vector{bandFiles({b, g, r})}, dem, options);
        REQUIRE(swapped);
        REQUIRE_FALSE(swapped->sources().front().cacheHit);
        REQUIRE(swapped->sources().front().cachePath != info.cachePath);
        // The blue file rewritten (band 4 now): the cache does not check out.
        const auto bytes = layerBytes(split->layers().front());
        fs::remove(b);
        writeBandFile(landsat, 4, b);
        auto changed = io::DrapedImagery::load(std::vector{bandFiles({r, g, b})}, dem, options);
        REQUIRE(changed);
        REQUIRE_FALSE(changed->sources().front().cacheHit);
        REQUIRE(layerBytes(changed->layers().front()) != bytes);
    }
}

TEST_CASE("ImageryLoader: 16-bit band files are stretched per band, as the multi-band file is",
          "[imagery]") {
    TempDir dir, cache;
    const io::Dataset dem = openDem(writeGeographicDem(dir), cache);
    // Reflectance-like UInt16 bands of different ranges, with nodata 0 in a corner.
    const std::string img = dir.file("sr.tif");
    writeRaster(
        img, 140, 120, 3, GDT_UInt16, {9.99, 0.001, 0.0, 45.11, 0.0, -0.001}, 4326,
        [](int c, int r, int b) {
            return c < 10 && r < 10 ? 0.0 : 7000.0 + 40.0 * testPattern(c, r, b) * (b + 1);
        },
        0.0);
    std::vector<std::string> files;
    for (int band : {3, 2, 1}) {
        files.push_back(dir.file("sr_b" + std::to_string(band) + ".tif"));
        writeBandFile(img, band, files.back());
    }
    Warnings warnings;
    io::ImageryLoadOptions options = quietOptions(warnings);
    options.bands = {3, 2, 1};
    auto whole = io::DrapedImagery::load({img}, dem, options);
    auto split = io::DrapedImagery::load(std::vector{bandFiles(files)}, dem, options);
    REQUIRE(whole);
    REQUIRE(split);
    const std::string& d = split->sources().front().description;
    INFO(d << " / " << whole->sources().front().description);
    REQUIRE(d.find("stretched 2-98 %") != std::string::npos);
    // The same per-band ranges (band k of the composition is file k) and the same pixels.
    const auto ranges = [](const std::string& description) {
        std::vector<std::string> found;
        for (auto p = description.find("; band "); p != std::string::npos;
             p = description.find("; band ", p + 1)) {
            const auto from = description.find(": ", p) + 2;
            found.push_back(description.substr(from, description.find(';', from) - from));
        }
        return found;
    };
    REQUIRE(ranges(d).size() == 3);
    REQUIRE(ranges(d) == ranges(whole->sources().front().description));
    REQUIRE(layerBytes(split->layers().front()) == layerBytes(whole->layers().front()));
}

TEST_CASE("ImageryLoader: band files of different grids are refused, naming the file",
          "[imagery]") {
    TempDir dir, cache;
    const io::Dataset dem = openDem(writeGeographicDem(dir), cache);
    auto band = [&](const std::string& name, int w, int h, const std::array<double, 6>& gt,
                    int epsg, int count = 1) {
        const std::string path = dir.file(name);
        writeRaster(path, w, h, count, GDT_Byte, gt, epsg,
                    [](int c, int r, int b) { return testPattern(c, r, b); });
        return path;
    };
    const std::array<double, 6> gt{9.99, 0.001, 0.0, 45.11, 0.0, -0.001};
    const std::string r = band("r.tif", 140, 120, gt, 4326), b = band("b.tif", 140, 120, gt, 4326);
    Warnings warnings;
    auto refused = [&](const std::vector<std::string>& files) {
        auto result =
            io::DrapedImagery::load(std::vector{bandFiles(files)}, dem, quietOptions(warnings));
        REQUIRE_FALSE(result);
        return result.error();
    };
    SECTION("offset by one pixel") {
        const auto e =
            refused({r, band("g.tif", 140, 120, {9.991, 0.001, 0, 45.11, 0, -0.001}, 4326), b});
        REQUIRE(e.find(dir.file("g.tif") +
                       ": its grid (140x120 pixels of 0.001 x 0.001 from 9.991, 45.11) is not ") ==
                0);
        REQUIRE(e.find("r.tif's") != std::string::npos);
    }
    SECTION("another size") {
        const auto e = refused({r, b, band("g.tif", 141, 120, gt, 4326)});
        REQUIRE(e.find(dir.file("g.tif") + ": its grid (141x120") == 0);
    }
    SECTION("another CRS") {
        const auto e = refused({r, band("g.tif", 140, 120, gt, 4269), b});
        REQUIRE(e.find(dir.file("g.tif") + ": its CRS (EPSG:4269) is not ") == 0);
    }
    SECTION("a multi-band file") {
        const auto e = refused({r, band("g.tif", 140, 120, gt, 4326, 3), b});
        REQUIRE(e.find(dir.file("g.tif") +
                       ": has 3 bands; --imagery-bands takes one band per file") == 0);
    }
    SECTION("two files") {
        const auto e = refused({r, b});
        REQUIRE(e.find("give 3 single-band files (R G B) or 1 (grey), not 2") != std::string::npos);
    }
    SECTION("a missing file") {
        const auto e = refused({r, dir.file("nope.tif"), b});
        REQUIRE(e.find("nope.tif") != std::string::npos);
    }
}

TEST_CASE("ImageryLoader: a file that a later one hides completely is named in a warning",
          "[imagery]") {
    TempDir dir, cache;
    const io::Dataset dem = openDem(writeGeographicDem(dir), cache);
    const std::array<double, 6> gt{9.99, 0.001, 0.0, 45.11, 0.0, -0.001};
    std::vector<std::string> bands;
    for (const char* name : {"sr_b6.tif", "sr_b5.tif", "sr_b4.tif"}) {
        bands.push_back(dir.file(name));
        writeRaster(bands.back(), 140, 120, 1, GDT_Byte, gt, 4326,
                    [](int c, int r, int) { return testPattern(c, r, 0); });
    }
    Warnings warnings;
    SECTION("single-band files of one grid: the last hides the others; --imagery-bands") {
        auto imagery = io::DrapedImagery::load(bands, dem, quietOptions(warnings));
        REQUIRE(imagery);
        INFO(warnings.lines.front());
        REQUIRE(warnings.lines.size() == 1);
        REQUIRE(warnings.contains(bands[2] + " hides " + bands[0] + ", " + bands[1] +
                                  " completely over the DEM"));
        REQUIRE(warnings.contains("--imagery-bands " + bands[0] + " " + bands[1] + " " + bands[2]));
    }
    SECTION("--bands 1,2,3 on them points at --imagery-bands") {
        io::ImageryLoadOptions options = quietOptions(warnings);
        options.bands = {1, 2, 3};
        auto imagery = io::DrapedImagery::load(bands, dem, options);
        REQUIRE_FALSE(imagery);
        REQUIRE(imagery.error() == bands[0] +
                                       ": --bands 1,2,3: it has 1 band (for one band per file: "
                                       "--imagery-bands R.tif G.tif B.tif)");
    }
    SECTION("an RGB file over a partial one: warned without the hint; the other way round not") {
        const std::string west = dir.file("west.tif"), all = dir.file("all.tif");
        writeRaster(west, 60, 120, 3, GDT_Byte, gt, 4326, [](int, int, int) { return 200.0; });
        writeRaster(all, 200, 200, 3, GDT_Byte, {9.9, 0.002, 0.0, 45.2, 0.0, -0.002}, 4326,
                    [](int, int, int) { return 50.0; });
        auto hidden = io::DrapedImagery::load({west, all}, dem, quietOptions(warnings));
        REQUIRE(hidden);
        REQUIRE(warnings.lines ==
                std::vector<std::string>{all + " hides " + west +
                                         " completely over the DEM (later imagery lies on top)"});
        warnings.lines.clear();
        auto shown = io::DrapedImagery::load({all, west}, dem, quietOptions(warnings));
        REQUIRE(shown);
        REQUIRE(warnings.lines.empty());
    }
    SECTION("a later file with nodata where the earlier shows hides nothing") {
        const std::string holes = dir.file("holes.tif");
        writeRaster(
            holes, 200, 200, 3, GDT_Byte, {9.9, 0.002, 0.0, 45.2, 0.0, -0.002}, 4326,
            [](int c, int r, int) { return c == 70 && r == 60 ? 0.0 : 50.0; }, 0.0);
        auto imagery = io::DrapedImagery::load({bands[0], holes}, dem, quietOptions(warnings));
        REQUIRE(imagery);
        REQUIRE(warnings.lines.empty());
    }
}

TEST_CASE("ImageryLoader: --bands with 2 or 4 values needs an alpha band last", "[imagery]") {
    TempDir dir, cache;
    const io::Dataset dem = openDem(writeGeographicDem(dir), cache);
    const std::string img = dir.file("four.tif");
    writeRaster(img, 140, 120, 4, GDT_Byte, {9.99, 0.001, 0.0, 45.11, 0.0, -0.001}, 4326,
                [](int, int, int b) { return 60.0 * (b + 1); });
    Warnings warnings;
    io::ImageryLoadOptions options = quietOptions(warnings);
    SECTION("3,2: not grey under an alpha the file does not declare") {
        options.bands = {3, 2};
        auto r = io::DrapedImagery::load({img}, dem, options);
        REQUIRE_FALSE(r);
        REQUIRE(r.error() ==
                img +
                    ": --bands 3,2 would show band 3 as grey with band 2 as alpha, but band 2 "
                    "is not an alpha band (give 1 band: grey, 2: grey + alpha, 3: R,G,B, 4: "
                    "R,G,B + alpha)");
    }
    SECTION("4,3,2,1") {
        options.bands = {4, 3, 2, 1};
        auto r = io::DrapedImagery::load({img}, dem, options);
        REQUIRE_FALSE(r);
        REQUIRE(r.error().find("would show bands 4,3,2 as R,G,B with band 1 as alpha") !=
                std::string::npos);
    }
    SECTION("3,4 where band 4 is alpha: grey with its alpha") {
        GDALDatasetH ds = GDALOpen(img.c_str(), GA_Update);
        REQUIRE(ds);
        REQUIRE(GDALSetRasterColorInterpretation(GDALGetRasterBand(ds, 4), GCI_AlphaBand) ==
                CE_None);
        GDALClose(ds);
        options.bands = {3, 4};
        auto r = io::DrapedImagery::load({img}, dem, options);
        REQUIRE(r);
        const auto c = compositeImagery(r->layers(), samplePoint(dem, 20.0, 20.0).world);
        REQUIRE(c.w == Approx(240.0f / 255.0f));
        REQUIRE(std::lround(c.x * 255) == 180);
        REQUIRE(c.y == c.x);
    }
}

TEST_CASE(
    "ImageryLoader: same-CRS imagery on an offset grid is copied, other CRSs are cubic, "
    "as --stats says",
    "[imagery]") {
    TempDir dir, cache;
    const io::Dataset dem = openDem(writeGeographicDem(dir), cache);
    Warnings warnings;
    SECTION("same CRS, offset by 0.37 of a DEM pixel, 0.0007 degree pixels: its own pixels") {
        const std::string img = dir.file("offset.tif");
        const std::array<double, 6> srcGt{9.98074, 0.0007, 0.0, 45.11074, 0.0, -0.0007};
        writeRaster(img, 200, 180, 3, GDT_Byte, srcGt, 4326,
                    [](int c, int r, int b) { return testPattern(3 * c, 2 * r, b); });
        auto imagery = io::DrapedImagery::load({img}, dem, quietOptions(warnings));
        REQUIRE(imagery);
        const io::ImagerySourceInfo& info = imagery->sources().front();
        INFO(info.description);
        REQUIRE(info.description.find(", copied to " + std::to_string(info.width) + "x" +
                                      std::to_string(info.height) +
                                      " (same CRS: its own pixels, no resampling)") !=
                std::string::npos);
        const ImageryLayer& layer = imagery->layers().front();
        // Sample (c, r) of the layer is source pixel (c + dc, r + dr), bit for bit.
        const double dc = (info.geoTransform[0] - srcGt[0]) / srcGt[1];
        const double dr = (info.geoTransform[3] - srcGt[3]) / srcGt[5];
        REQUIRE(std::abs(dc - std::round(dc)) < 1e-6);
        REQUIRE(std::abs(dr - std::round(dr)) < 1e-6);
        const ReferenceSampler ref(img);
        int bandsOut = 0;
        const auto cubic = gdalWarpReference(img, dem.info().crsWkt, info.geoTransform, info.width,
                                             info.height, "cubic", bandsOut);
        REQUIRE(bandsOut == 4);
        const std::size_t plane = std::size_t(info.width) * std::size_t(info.height);
        int compared = 0;
        for (int r = 0; r < info.height; ++r)
            for (int c = 0; c < info.width; ++c) {
                const glm::u8vec4 got = layer.at(c, r);
                const int sc = c + int(std::lround(dc)), sr = r + int(std::lround(dr));
                if (sc < 0 || sr < 0 || sc >= 200 || sr >= 180) {
                    REQUIRE(got.w == 0);
                    continue;
                }
                REQUIRE(got.w == 255);
                const std::size_t at = std::size_t(r) * std::size_t(info.width) + std::size_t(c);
                for (int k = 0; k < 3; ++k) {
                    double want = 0;
                    REQUIRE(GDALRasterIO(GDALGetRasterBand(ref.dataset(), k + 1), GF_Read, sc, sr,
                                         1, 1, &want, 1, 1, GDT_Float64, 0, 0) == CE_None);
                    REQUIRE(double(got[k]) == want);
                    // Cubic onto this grid is the same copy: its kernel is 1 at a sample.
                    REQUIRE(double(got[k]) ==
                            Approx(cubic[std::size_t(k) * plane + at]).margin(1e-3));
                }
                ++compared;
            }
        REQUIRE(compared > 10000);
    }
    SECTION("another CRS (Web Mercator): cubic, as gdalwarp -r cubic") {
        const std::string img = dir.file("mercator.tif");
        writeRaster(img, 200, 220, 3, GDT_Byte, {1110000.0, 100.0, 0.0, 5640000.0, 0.0, -100.0},
                    3857, [](int c, int r, int b) { return testPattern(c, r, b); });
        auto imagery = io::DrapedImagery::load({img}, dem, quietOptions(warnings));
        REQUIRE(imagery);
        const io::ImagerySourceInfo& info = imagery->sources().front();
        INFO(info.description);
        REQUIRE(info.description.find(", cubic to " + std::to_string(info.width) + "x" +
                                      std::to_string(info.height)) != std::string::npos);
        int bandsOut = 0;
        const auto cubic = gdalWarpReference(img, dem.info().crsWkt, info.geoTransform, info.width,
                                             info.height, "cubic", bandsOut);
        REQUIRE(bandsOut == 4);
        const std::size_t plane = std::size_t(info.width) * std::size_t(info.height);
        const ImageryLayer& layer = imagery->layers().front();
        int compared = 0;
        for (int r = 0; r < info.height; ++r)
            for (int c = 0; c < info.width; ++c) {
                const std::size_t at = std::size_t(r) * std::size_t(info.width) + std::size_t(c);
                if (layer.at(c, r).w != 255 || cubic[3 * plane + at] < 255.0f) continue;
                for (int k = 0; k < 3; ++k) {
                    const double want =
                        std::clamp(double(cubic[std::size_t(k) * plane + at]), 0.0, 255.0);
                    REQUIRE(std::abs(double(layer.at(c, r)[k]) - want) <= 1.0);
                }
                ++compared;
            }
        REQUIRE(compared > 10000);
    }
}

TEST_CASE("ImageryLoader: imagery coarser than the DEM is opaque up to the DEM's edges",
          "[imagery]") {
    TempDir dir, cache;
    const io::Dataset dem = openDem(writeGeographicDem(dir), cache);
    // 0.01 degree pixels (5 DEM pixels) well beyond the DEM on every side.
    const std::string img = dir.file("coarse.tif");
    writeRaster(img, 60, 60, 3, GDT_Byte, {9.8, 0.01, 0.0, 45.3, 0.0, -0.01}, 4326,
                [](int c, int r, int b) { return testPattern(10 * c, 10 * r, b); });
    Warnings warnings;
    auto imagery = io::DrapedImagery::load({img}, dem, quietOptions(warnings));
    REQUIRE(imagery);
    INFO(imagery->sources().front().description);
    // Bilinear sampling at the DEM's border samples needs the image pixels beyond it.
    for (double j = 0.0; j <= 50.0; j += 0.5)
        for (double i : {0.0, 0.25, 30.0, 59.75, 60.0}) {
            INFO("DEM sample " << i << ", " << j);
            REQUIRE(compositeImagery(imagery->layers(), samplePoint(dem, i, j).world).w == 1.0f);
            REQUIRE(compositeImagery(imagery->layers(),
                                     samplePoint(dem, j * 1.2, i * 50.0 / 60.0).world)
                        .w == 1.0f);
        }
}
