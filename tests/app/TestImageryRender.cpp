// render --imagery: what the CLI writes, compared with the imagery sampled by GDAL at
// each hit's position (the hit rebuilt from the image's camera metadata and --depth).
#include <cmath>
#include <filesystem>
#include <fstream>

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

int countOf(const std::string& text, const std::string& needle) {
    int n = 0;
    for (auto p = text.find(needle); p != std::string::npos; p = text.find(needle, p + 1)) ++n;
    return n;
}

io::Dataset openDataset(const std::string& file, const TempDir& cache) {
    io::OpenOptions options;
    options.cacheDir = cache.path();
    options.showProgress = false;
    auto ds = io::Dataset::open({file}, options);
    REQUIRE(ds);
    return std::move(ds).value();
}

}  // namespace

TEST_CASE("render --imagery: with shading off each hit shows the imagery at its lon/lat",
          "[cli][imagery][realdata]") {
    const std::string dem = dataFile("drape/olinda/olinda_dem_utm25s.tif");
    const std::string landsat = dataFile("drape/olinda/L7_ETMs.tif");
    if (dem.empty() || landsat.empty()) return;
    TempDir dir;
    const auto png = dir.file("drape.png"), exr = dir.file("depth.exr");
    const std::string common = "render " + quote(dem) + " --cache-dir " + quote(dir.file("cache")) +
                               " --size 320x200 --exaggeration 3 --look-at -8.0,-34.87 --range "
                               "9000 --heading 30 --pitch -40 --haze 0";
    const auto r = runTerracast(common + " --imagery " + quote(landsat) +
                                " --bands 3,2,1 --shade-imagery 0 -o " + quote(png) + " --depth " +
                                quote(exr));
    INFO(r.output);
    REQUIRE(r.exitCode == 0);
    const Image8 img = readImage8(png);
    const std::vector<float> depth = readDepth(exr, img.width, img.height);

    // The camera as the image records it, on the same DEM.
    TempDir cache;
    const io::Dataset dataset = openDataset(dem, cache);
    const Terrain terrain = dataset.terrain(3.0);  // the render's: round Earth
    const World world = dataset.world(terrain);
    const Camera camera =
        cameraFromPose(world, parsePose(img.camera), img.fovDeg, img.width, img.height);
    const ReferenceSampler ref(landsat);
    int hits = 0, compared = 0, maxDiff = 0;
    for (int y = 0; y < img.height; ++y)
        for (int x = 0; x < img.width; ++x) {
            const float t = depth[std::size_t(y * img.width + x)];
            if (!std::isfinite(t)) continue;
            ++hits;
            const WorldRay ray = camera.primaryRay(x, y);
            // Along the straight ray: at 9 km the refraction bend is centimetres.
            const glm::dvec3 ll = world.lonLatHeightFromWorld(ray.origin + double(t) * ray.dir);
            const int bands[3] = {3, 2, 1};
            for (int k = 0; k < 3; ++k) {
                const auto want = ref.bilinearLonLat(bands[k], ll.x, ll.y);
                if (!want) break;  // beyond the imagery's edge: the tint
                const int diff = std::abs(int(img.at(x, y)[k]) - int(std::lround(*want)));
                INFO("pixel " << x << ", " << y << " lon " << ll.x << " lat " << ll.y);
                REQUIRE(diff <= 3);
                maxDiff = std::max(maxDiff, diff);
                if (k == 2) ++compared;
            }
        }
    REQUIRE(hits > 320 * 200 / 3);
    REQUIRE(compared > hits * 9 / 10);
    WARN("imagery alignment: " << compared << " pixels, max difference " << maxDiff << " levels");

    SECTION("--shade-imagery 1 applies the hillshade over the same imagery") {
        const auto shadedPng = dir.file("shaded.png");
        const auto s = runTerracast(common + " --imagery " + quote(landsat) +
                                    " --bands 3,2,1 --shade-imagery 1 -o " + quote(shadedPng));
        REQUIRE(s.exitCode == 0);
        const Image8 shaded = readImage8(shadedPng);
        long darker = 0, brighter = 0;
        for (int y = 0; y < img.height; ++y)
            for (int x = 0; x < img.width; ++x) {
                if (!std::isfinite(depth[std::size_t(y * img.width + x)])) continue;
                const int d = int(shaded.at(x, y)[0]) - int(img.at(x, y)[0]);
                (d < 0 ? darker : brighter) += d != 0;
            }
        REQUIRE(darker > 10 * (brighter + 1));
    }
}

TEST_CASE("render --imagery: imagery that misses the DEM warns once and leaves the tint",
          "[cli][imagery][realdata]") {
    const std::string dem = dataFile("drape/olinda/olinda_dem_utm25s.tif");
    const std::string naip = dataFile("imagery/regional/m_3607824_se_17_1_20160620_sub.tif");
    const std::string bahamas = dataFile("imagery/regional/RGB.byte.tif");
    if (dem.empty() || naip.empty() || bahamas.empty()) return;
    TempDir dir;
    const std::string common =
        "render " + quote(dem) + " --cache-dir " + quote(dir.file("cache")) + " --size 160x100";
    const auto tintPng = dir.file("tint.png"), drapedPng = dir.file("missed.png");
    REQUIRE(runTerracast(common + " -o " + quote(tintPng)).exitCode == 0);
    const auto r = runTerracast(common + " --imagery " + quote(naip) + " " + quote(bahamas) +
                                " -o " + quote(drapedPng));
    INFO(r.output);
    REQUIRE(r.exitCode == 0);
    REQUIRE(countOf(r.output, "does not overlap the DEM") == 2);
    REQUIRE(countOf(r.output, "m_3607824_se_17_1_20160620_sub.tif does not overlap") == 1);
    REQUIRE(countOf(r.output, "RGB.byte.tif does not overlap") == 1);
    REQUIRE(readImage8(tintPng).pixels == readImage8(drapedPng).pixels);
}

TEST_CASE("render --imagery: the global images drape over any DEM", "[cli][imagery][realdata]") {
    const std::string dem = dataFile("drape/olinda/olinda_dem_utm25s.tif");
    const std::string world = dataFile("imagery/global/world.tif");
    if (dem.empty() || world.empty()) return;
    TempDir dir;
    const std::string common = "render " + quote(dem) + " --cache-dir " + quote(dir.file("cache")) +
                               " --size 160x100 --haze 0";
    const auto tintPng = dir.file("tint.png"), drapedPng = dir.file("world.png");
    REQUIRE(runTerracast(common + " -o " + quote(tintPng)).exitCode == 0);
    const auto r = runTerracast(common + " --imagery " + quote(world) + " --shade-imagery 0 -o " +
                                quote(drapedPng));
    INFO(r.output);
    REQUIRE(r.exitCode == 0);
    REQUIRE(r.output.find("warning") == std::string::npos);
    REQUIRE(readImage8(tintPng).pixels != readImage8(drapedPng).pixels);
}

TEST_CASE("render --imagery: unreadable imagery is one error naming it, and no image",
          "[cli][imagery]") {
    TempDir dir;
    const fs::path out = dir.path() / "out.png";
    std::string bad;
    SECTION("not a raster") {
        bad = dir.file("broken.tif");
        std::ofstream(bad) << "II*\0garbage";
    }
    SECTION("truncated") {
        bad = dir.file("broken.tif");
        writeRaster(bad, 300, 300, 3, GDT_Byte, {6.7, 0.002, 0.0, 46.1, 0.0, -0.002}, 4326,
                    [](int c, int r, int b) { return testPattern(c, r, b); });
        fs::resize_file(bad, fs::file_size(bad) / 3);
    }
    SECTION("missing") { bad = dir.file("broken.tif"); }
    const auto r = runTerracast("render " + quote(samplePath()) +
                                " --no-cache --size 64x36 "
                                "--imagery " +
                                quote(bad) + " -o " + quote(out.string()));
    INFO(r.output);
    REQUIRE(r.exitCode == 1);
    REQUIRE(countOf(r.output, "terracast: error:") == 1);
    REQUIRE(r.output.find("broken.tif") != std::string::npos);
    REQUIRE_FALSE(fs::exists(out));
}

TEST_CASE("render --imagery-bands: Landsat split into band files renders as the RGB file does",
          "[cli][imagery][realdata]") {
    const std::string dem = dataFile("drape/olinda/olinda_dem_utm25s.tif");
    const std::string landsat = dataFile("drape/olinda/L7_ETMs.tif");
    if (dem.empty() || landsat.empty()) return;
    TempDir dir;
    std::vector<std::string> bands;  // true colour: bands 3, 2, 1
    for (int b : {3, 2, 1}) {
        bands.push_back(dir.file("L7_B" + std::to_string(b) + ".tif"));
        writeBandFile(landsat, b, bands.back());
    }
    const std::string bandArgs = quote(bands[0]) + " " + quote(bands[1]) + " " + quote(bands[2]);
    const std::string common = "render " + quote(dem) + " --cache-dir " + quote(dir.file("cache")) +
                               " --size 200x120 --exaggeration 3 --look-at -8.0,-34.87 --range "
                               "9000 --heading 30 --pitch -40";
    const auto wholePng = dir.file("whole.png"), splitPng = dir.file("split.png");
    const auto whole = runTerracast(common + " --imagery " + quote(landsat) + " --bands 3,2,1 -o " +
                                    quote(wholePng));
    REQUIRE(whole.exitCode == 0);
    const auto split =
        runTerracast(common + " --imagery-bands " + bandArgs + " --stats -o " + quote(splitPng));
    INFO(split.output);
    REQUIRE(split.exitCode == 0);
    REQUIRE(split.output.find("warning") == std::string::npos);
    REQUIRE(split.output.find("imagery " + bands[0] + "+" + bands[1] + "+" + bands[2] +
                              ": bands 1,2,3 (one per file), copied to ") != std::string::npos);
    REQUIRE(split.output.find("(same CRS: its own pixels, no resampling), cache written") !=
            std::string::npos);
    const Image8 a = readImage8(wholePng), b = readImage8(splitPng);
    REQUIRE(a.pixels == b.pixels);

    SECTION("the same files as --imagery: the last hides the others, and the warning says how") {
        const auto r =
            runTerracast(common + " --imagery " + bandArgs + " -o " + quote(dir.file("grey.png")));
        INFO(r.output);
        REQUIRE(r.exitCode == 0);
        REQUIRE(countOf(r.output, "terracast: warning: " + bands[2] + " hides " + bands[0] + ", " +
                                      bands[1] + " completely over the DEM") == 1);
        REQUIRE(countOf(r.output,
                        "--imagery-bands " + bands[0] + " " + bands[1] + " " + bands[2]) == 1);
    }
    SECTION("refused: band files of two grids, --bands with them, --bands 3,2") {
        const fs::path out = dir.path() / "refused.png";
        const std::string dem2 = dir.file("dem_b1.tif");
        writeBandFile(dem, 1, dem2);  // one band, but the DEM's 90 m grid
        for (const auto& [args, message] : std::vector<std::pair<std::string, std::string>>{
                 {"--imagery-bands " + quote(bands[0]) + " " + quote(dem2) + " " + quote(bands[2]),
                  dem2 + ": its grid (111x111 pixels of "},
                 {"--imagery-bands " + bandArgs + " --bands 3,2,1",
                  "--bands '3,2,1' chooses the bands of --imagery files"},
                 {"--imagery " + quote(landsat) + " --bands 3,2",
                  landsat + ": --bands 3,2 would show band 3 as grey with band 2 as alpha"}}) {
            const auto r = runTerracast(common + " " + args + " -o " + quote(out.string()));
            INFO(r.output);
            REQUIRE(r.exitCode == 1);
            REQUIRE(countOf(r.output, "terracast: error:") == 1);
            REQUIRE(r.output.find(message) != std::string::npos);
            REQUIRE_FALSE(fs::exists(out));
        }
    }
}
