// Hostile inputs through the real binary: broken and odd DEMs, malformed camera,
// path and ramp files, and a cache under stress (full disk, unwritable, two
// builders, kill -9). Each run is time-bounded; a failure must be one error line
// naming the file, exit 1, no output file, and a cache directory that still works.

#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <thread>

#include <catch2/catch.hpp>

#include "CliSupport.h"
#include "HostileSupport.h"
#include "io/IoTestSupport.h"

using namespace terracast::test;
namespace fs = std::filesystem;

namespace {

/// The cache directory holds no temporary leftovers and still serves a good open:
/// the sample is built (or mapped) and then mapped.
void requireCacheStillGood(const fs::path& cacheDir) {
    INFO("cache dir " << cacheDir);
    CHECK_FALSE(hasTempFiles(cacheDir));
    const std::string args =
        "info --json " + quote(samplePath()) + " --cache-dir " + quote(cacheDir.string());
    const auto first = runBounded(args);
    INFO(first.output);
    REQUIRE(first.exitCode == 0);
    const auto second = runBounded(args);
    INFO(second.output);
    REQUIRE(second.exitCode == 0);
    REQUIRE(second.output.find("\"cache_hit\": true") != std::string::npos);
    CHECK_FALSE(hasTempFiles(cacheDir));
}

}  // namespace

TEST_CASE("hostile: broken files fail with one line naming the file and the cache survives",
          "[cli][hostile]") {
    TempDir dir;
    const fs::path cache = dir.path() / "cache";
    const fs::path out = dir.path() / "out.png";
    const std::string o =
        " --size 64x36 --cache-dir " + quote(cache.string()) + " -o " + quote(out.string());
    const double gt[6] = {500000, 30, 0, 5000000, 0, -30};
    const std::string good = dir.file("good.tif");
    writeGeoTiff(good, 64, 48, hill(), 32632, gt);
    const auto goodBytes = fileBytes(good);

    SECTION("truncated GeoTIFFs, cut anywhere") {
        for (std::size_t cut : {std::size_t(1), std::size_t(7), std::size_t(64), std::size_t(300),
                                goodBytes.size() / 3, goodBytes.size() - 100}) {
            INFO("cut at " << cut);
            const std::string file = dir.file("cut.tif");
            writeBytes(file, std::vector<unsigned char>(goodBytes.begin(),
                                                        goodBytes.begin() + std::ptrdiff_t(cut)));
            requireCleanFailure(runBounded("render " + quote(file) + o), "cut.tif", out, cache);
        }
        requireCacheStillGood(cache);
    }
    SECTION("bit-flipped GeoTIFFs (compressed and plain): an error or an image, never a crash") {
        const std::string deflated = dir.file("deflated.tif");
        {
            terracast::io::ensureGdalRegistered();
            GDALDatasetH src = GDALOpen(good.c_str(), GA_ReadOnly);
            REQUIRE(src);
            const char* options[] = {"COMPRESS=DEFLATE", "TILED=YES", "BLOCKXSIZE=16",
                                     "BLOCKYSIZE=16", nullptr};
            GDALDatasetH copy =
                GDALCreateCopy(GDALGetDriverByName("GTiff"), deflated.c_str(), src, FALSE,
                               const_cast<char**>(options), nullptr, nullptr);
            REQUIRE(copy);
            GDALClose(copy);
            GDALClose(src);
        }
        std::mt19937 rng(7);
        for (const std::string& base : {good, deflated}) {
            const auto bytes = fileBytes(base);
            for (int trial = 0; trial < 6; ++trial) {
                auto flipped = bytes;
                // The header and directories hold the interesting fields: flip there
                // more often than in the samples.
                const std::size_t span =
                    trial % 2 ? flipped.size() : std::min<std::size_t>(flipped.size(), 512);
                for (int k = 0; k < 8; ++k) {
                    const std::size_t at = std::size_t(rng()) % span;
                    flipped[at] = std::uint8_t(flipped[at] ^ (1u << (rng() % 8)));
                }
                const std::string file = dir.file("flipped.tif");
                writeBytes(file, flipped);
                const auto r = runBounded("render " + quote(file) + o);
                INFO(base << " trial " << trial << ":\n" << r.output);
                REQUIRE((r.exitCode == 0 || r.exitCode == 1));
                if (r.exitCode == 1) {
                    REQUIRE(countOf(r.output, "terracast: error:") == 1);
                    REQUIRE(r.output.find("flipped.tif") != std::string::npos);
                    REQUIRE_FALSE(fs::exists(out));
                } else {
                    REQUIRE(fs::exists(out));
                    fs::remove(out);
                }
                CHECK_FALSE(hasTempFiles(cache));
            }
        }
        requireCacheStillGood(cache);
    }
    SECTION("a tiny file whose header declares 1,000,000 x 1,000,000 pixels") {
        const std::string file = dir.file("huge.tif");
        writeBytes(file, tinyTiffClaiming(1000000, 1000000));
        requireCleanFailure(runBounded("render " + quote(file) + o), "huge.tif", out, cache);
        requireCleanFailure(
            runBounded("info " + quote(file) + " --cache-dir " + quote(cache.string())), "huge.tif",
            out, cache);
        // Small enough to pass the size limit, but the data are not there.
        writeBytes(file, tinyTiffClaiming(40000, 40000));
        requireCleanFailure(runBounded("render " + quote(file) + o), "huge.tif", out, cache);
        requireCacheStillGood(cache);
    }
    SECTION("a zero-size file") {
        const std::string file = dir.file("zero.tif");
        writeBytes(file, {});
        requireCleanFailure(runBounded("render " + quote(file) + o), "zero.tif", out, cache);
    }
    SECTION("a directory passed as a file") {
        const fs::path sub = dir.path() / "tiles.tif";
        fs::create_directories(sub);
        requireCleanFailure(runBounded("render " + quote(sub.string()) + o), "tiles.tif", out,
                            cache);
    }
    SECTION("a named pipe passed as a file does not hang") {
        const std::string fifo = dir.file("pipe.tif");
        REQUIRE(::mkfifo(fifo.c_str(), 0644) == 0);
        requireCleanFailure(runBounded("render " + quote(fifo) + o), "pipe.tif", out, cache);
    }
    SECTION("an unreadable file") {
        if (runningAsRoot() && !fs::exists("/usr/bin/setpriv")) {
            WARN("SKIPPED: root without setpriv cannot make a file unreadable");
            return;
        }
        const std::string file = dir.file("secret.tif");
        fs::copy_file(good, file);
        fs::permissions(file, fs::perms::none, fs::perm_options::replace);
        openUp(dir.path());
        fs::create_directories(cache);
        openUp(cache);
        requireCleanFailure(runBounded("render " + quote(file) + o, "", unprivileged()),
                            "secret.tif", out, cache);
        openUp(file);
    }
}

TEST_CASE("hostile: odd but valid DEMs render and degenerate ones are clear errors",
          "[cli][hostile]") {
    TempDir dir;
    const fs::path cache = dir.path() / "cache";
    const fs::path out = dir.path() / "out.png";
    const std::string o =
        " --size 64x36 --cache-dir " + quote(cache.string()) + " -o " + quote(out.string());
    const double utm[6] = {500000, 30, 0, 5000000, 0, -30};
    const float nan = std::numeric_limits<float>::quiet_NaN();
    const float inf = std::numeric_limits<float>::infinity();
    auto render = [&](const std::string& file, const std::string& extra = "") {
        return runBounded("render " + quote(file) + extra + o);
    };

    SECTION("NaN and +-inf heights are holes") {
        auto v = hill();
        for (std::size_t k = 0; k < v.size(); k += 7) v[k] = nan;
        for (std::size_t k = 3; k < v.size(); k += 11) v[k] = inf;
        for (std::size_t k = 5; k < v.size(); k += 13) v[k] = -inf;
        const std::string file = dir.file("holes.tif");
        writeGeoTiff(file, 64, 48, v, 32632, utm);
        requireRendered(render(file), out);
    }
    SECTION("all NaN, all inf, all nodata") {
        const std::string file = dir.file("void.tif");
        for (float fill : {nan, inf, -inf}) {
            writeGeoTiff(file, 64, 48, std::vector<float>(64 * 48, fill), 32632, utm);
            requireCleanFailure(render(file), "void.tif", out, cache);
        }
        const double nodata = -32768;
        writeGeoTiff(file, 64, 48, std::vector<float>(64 * 48, -32768.0f), 32632, utm, &nodata);
        requireCleanFailure(render(file), "void.tif", out, cache);
    }
    SECTION("one valid sample among nodata") {
        std::vector<float> v(64 * 48, nan);
        v[100] = 10.0f;
        const std::string file = dir.file("lonely.tif");
        writeGeoTiff(file, 64, 48, v, 32632, utm);
        const auto r = render(file);
        // A single sample forms no cell: nothing to see, but no crash.
        INFO(r.output);
        REQUIRE((r.exitCode == 0 || r.exitCode == 1));
        if (r.exitCode == 1) requireCleanFailure(r, "lonely.tif", out, cache);
    }
    SECTION("1x1, 1xN and Nx1 DEMs are errors; 2xN strips render") {
        const std::string file = dir.file("strip.tif");
        for (auto [w, h] : {std::pair{1, 1}, std::pair{1, 300}, std::pair{300, 1}}) {
            INFO(w << "x" << h);
            writeGeoTiff(file, w, h, std::vector<float>(std::size_t(w * h), 100.0f), 32632, utm);
            requireCleanFailure(render(file), "strip.tif", out, cache);
        }
        for (auto [w, h] : {std::pair{2, 300}, std::pair{300, 2}, std::pair{2, 2}}) {
            INFO(w << "x" << h);
            std::vector<float> v(std::size_t(w * h));
            for (std::size_t k = 0; k < v.size(); ++k) v[k] = float(100 + k % 17);
            writeGeoTiff(file, w, h, v, 32632, utm);
            requireRendered(render(file), out);
            fs::remove(out);
        }
    }
    SECTION("non-square pixels") {
        const double gt[6] = {500000, 30, 0, 5000000, 0, -90};
        const std::string file = dir.file("tall.tif");
        writeGeoTiff(file, 64, 48, hill(), 32632, gt);
        requireRendered(render(file), out);
    }
    SECTION("rotated and sheared geotransforms") {
        const double rotated[6] = {500000, 21.2, 21.2, 5000000, 21.2, -21.2};
        const double sheared[6] = {500000, 30, 10, 5000000, 0, -30};
        const std::string file = dir.file("skew.tif");
        for (const double* gt : {rotated, sheared}) {
            writeGeoTiff(file, 64, 48, hill(), 32632, gt);
            requireRendered(render(file), out);
            fs::remove(out);
        }
    }
    SECTION("a geographic DEM crossing the antimeridian") {
        const double gt[6] = {179.5, 0.02, 0, -16.0, 0, -0.02};  // lon 179.5 .. 180.78
        const std::string file = dir.file("fiji.tif");
        writeGeoTiff(file, 64, 48, hill(), 4326, gt);
        requireRendered(render(file), out);
        fs::remove(out);
        requireRendered(render(file, " --look-at -16.4,180.2 --range 150000"), out);
        fs::remove(out);
        requireRendered(render(file, " --look-at -16.4,-179.8 --range 150000"), out);
    }
    SECTION("polar DEMs: geographic up to the pole, and polar stereographic") {
        const double geographic[6] = {-180, 5.625, 0, 90, 0, -0.25};  // 64 x 48: lat 78 .. 90
        const std::string file = dir.file("pole.tif");
        writeGeoTiff(file, 64, 48, hill(), 4326, geographic);
        requireRendered(render(file), out);
        fs::remove(out);
        const double stereo[6] = {-32000, 1000, 0, 24000, 0, -1000};  // around the North Pole
        writeGeoTiff(file, 64, 48, hill(), 3413, stereo);
        requireRendered(render(file), out);
    }
    SECTION("a geographic DEM beyond the poles is an error or renders, never a crash") {
        const double gt[6] = {0, 0.1, 0, 95, 0, -0.1};  // lat 95 .. 90.2: not on Earth
        const std::string file = dir.file("beyond.tif");
        writeGeoTiff(file, 64, 48, hill(), 4326, gt);
        const auto r = render(file);
        INFO(r.output);
        REQUIRE((r.exitCode == 0 || r.exitCode == 1));
        if (r.exitCode == 1) requireCleanFailure(r, "beyond.tif", out, cache);
    }
    SECTION("a DEM with no CRS and no geotransform, with odd sizes") {
        const std::string file = dir.file("plain.tif");
        writeGeoTiff(file, 64, 48, hill(), 0, nullptr);
        requireRendered(render(file), out);
    }
    SECTION("heights of +-1e30 are implausible: they become holes, with a warning") {
        auto v = hill();
        for (std::size_t k = 0; k < v.size(); k += 9) v[k] = 1e30f;
        for (std::size_t k = 4; k < v.size(); k += 9) v[k] = -1e30f;
        const std::string file = dir.file("wild.tif");
        writeGeoTiff(file, 64, 48, v, 32632, utm);
        const auto r = render(file);
        requireRendered(r, out);
        REQUIRE(r.output.find("wild.tif") != std::string::npos);
        REQUIRE(r.output.find("implausible") != std::string::npos);
        fs::remove(out);
        writeGeoTiff(file, 64, 48, std::vector<float>(64 * 48, 1e30f), 32632, utm);
        requireCleanFailure(render(file), "wild.tif", out, cache);
    }
    requireCacheStillGood(cache);
}

TEST_CASE("hostile: malformed camera path and ramp files and absurd camera values",
          "[cli][hostile]") {
    TempDir dir;
    const fs::path cache = dir.path() / "cache";
    const fs::path out = dir.path() / "out.png";
    const fs::path frame0 = dir.path() / "f_000.png";
    const std::string base =
        "render " + quote(samplePath()) + " --size 64x36 --cache-dir " + quote(cache.string());
    const std::string o = " -o " + quote(out.string());
    const std::string path = dir.file("path.json");
    const std::string withPath =
        base + " --path " + quote(path) + " -o " + quote(dir.file("f_%03d.png"));

    SECTION("camera path files") {
        const char* bad[] = {
            "",
            "   ",
            "\xff\xfe\x00\x01garbage",
            "[",
            "[{\"lat\": 45.8, \"lon\": 6.9, \"height\": 4000",
            "{\"cameras\": 5}",
            "{\"cameras\": []}",
            "[]",
            "[5]",
            "[null]",
            "[[45.8, 6.9, 4000]]",
            "[{\"lat\": \"45.8\", \"lon\": 6.9, \"height\": 4000}]",
            "[{\"lat\": 45.8, \"lon\": 6.9, \"height\": null}]",
            "[{\"lat\": 45.8, \"lon\": 6.9, \"height\": 1e400}]",
            "[{\"lat\": NaN, \"lon\": 6.9, \"height\": 4000}]",
            "[{\"lat\": 45.8, \"lon\": 6.9, \"height\": 4000, \"pitch\": 500}]",
            "[{\"lat\": 45.8, \"lon\": 6.9, \"height\": -1e9}]",
            "[{\"lat\": 45.8, \"lon\": 6.9, \"height\": 4000, \"fov\": 0}]",
            "[{\"lat\": 45.8, \"lon\": 6.9, \"height\": 4000, \"fov\": 180}]",
            "[{\"lat\": 45.8, \"lon\": 6.9, \"height\": 4000, \"roll\": 1e308}]",
            "[{\"lat\": 95, \"lon\": 6.9, \"height\": 4000}]",
            "[{\"look_at\": 7, \"range\": 1000}]",
            "[{\"look_at\": {\"lat\": 45.8, \"lon\": 6.9}, \"range\": -5}]",
            "[{\"look_at\": {\"lat\": 45.8, \"lon\": 6.9}, \"range\": 1e300}]",
            "[{\"look_at\": {\"lat\": 45.8, \"lon\": 6.9, \"height\": 1e300}, \"range\": 1000}]",
            "[{\"look_at\": {\"lat\": 45.8, \"lon\": 6.9}, \"range\": 1000, \"pitch\": -500}]",
        };
        for (const char* text : bad) {
            INFO("path file: " << text);
            std::ofstream(path, std::ios::trunc) << text;
            requireCleanFailure(runBounded(withPath), "path.json", frame0, cache);
        }
        // Deep nesting must not overflow the stack.
        std::ofstream(path, std::ios::trunc)
            << std::string(200000, '[') << std::string(200000, ']');
        requireCleanFailure(runBounded(withPath), "path.json", frame0, cache);
        requireCleanFailure(runBounded(base + " --path " + quote(dir.file("missing.json")) +
                                       " -o " + quote(dir.file("f_%03d.png"))),
                            "missing.json", frame0, cache);
        requireCleanFailure(runBounded(base + " --path " + quote(dir.path().string()) + " -o " +
                                       quote(dir.file("f_%03d.png"))),
                            dir.path().string(), frame0, cache);
    }
    SECTION("absurd command-line cameras") {
        const char* bad[] = {
            " --camera nan,6.9,4000,0,-10",
            " --camera 45.8,6.9,4000,0,500",
            " --camera 45.8,6.9,-1e9,0,-10",
            " --camera 45.8,6.9,4000,inf,-10",
            " --camera 45.8,6.9,4000,0,-10,1e9",
            " --camera 45.8,6.9",
            " --camera ,,,,",
            " --fov 0",
            " --fov 180",
            " --fov nan",
            " --fov -30",
            " --look-at 45.8,6.9 --range 0",
            " --look-at 45.8,6.9 --range nan",
            " --look-at 45.8,6.9 --range 1e300",
            " --look-at 45.8,6.9 --pitch 500",
            " --look-at 45.8,6.9,nan",
            " --exaggeration 0",
            " --exaggeration nan",
            " --exaggeration 1e300",
            " --sun-azimuth nan",
            " --sun-altitude 500",
            " --haze nan",
            " --haze -5",
        };
        for (const char* args : bad) {
            INFO(args);
            const auto r = runBounded(base + args + o);
            INFO(r.output);
            REQUIRE(r.exitCode == 1);
            REQUIRE(countOf(r.output, "terracast: error:") == 1);
            REQUIRE_FALSE(fs::exists(out));
        }
    }
    SECTION("colour ramps") {
        const std::string ramp = dir.file("ramp.txt");
        const char* bad[] = {"",
                             "# only a comment\n",
                             "\xff\xfe\x00\x01\x02",
                             "0 0 0\n",
                             "nan 0 0 0\n",
                             "inf 0 0 0\n",
                             "1e400 0 0 0\n",
                             "0 256 0 0\n",
                             "0 -1 0 0\n",
                             "0 nan 0 0\n",
                             "150% 0 0 0\n",
                             "-5% 0 0 0\n",
                             "%% 0 0 0\n",
                             "0 puce\n",
                             "0 1 2 3 4 5 6\n"};
        for (const char* text : bad) {
            INFO("ramp: " << text);
            std::ofstream(ramp, std::ios::trunc) << text;
            requireCleanFailure(runBounded(base + " --color-ramp " + quote(ramp) + o), "ramp.txt",
                                out, cache);
        }
        requireCleanFailure(runBounded(base + " --color-ramp " + quote(dir.path().string()) + o),
                            dir.path().string(), out, cache);
        // A ramp of one entry, or of duplicate heights, is odd but valid.
        std::ofstream(ramp, std::ios::trunc) << "1000 255 0 0\n1000 0 0 255\n";
        requireRendered(runBounded(base + " --color-ramp " + quote(ramp) + o), out);
    }
    requireCacheStillGood(cache);
}

TEST_CASE("hostile: the cache under stress", "[cli][hostile][cache]") {
    TempDir dir;
    const fs::path cache = dir.path() / "cache";
    const double gt[6] = {500000, 30, 0, 5000000, 0, -30};

    SECTION("a file size limit (a full disk) while the cache is written: memory, or one error") {
        const std::string dem = dir.file("dem.tif");
        writeGeoTiff(dem, 300, 300, hill(300, 300), 32632, gt);  // a ~360 KB cache
        const fs::path out = dir.path() / "out.png";
        // 100 blocks of 512 bytes: enough for the image, not for the cache.
        const auto r = runBounded("render " + quote(dem) + " --size 64x36 --cache-dir " +
                                      quote(cache.string()) + " -o " + quote(out.string()),
                                  "", "bash -c 'ulimit -f 100; exec \"$0\" \"$@\"'");
        INFO(r.output);
        REQUIRE(r.exitCode == 0);
        REQUIRE(r.output.find("keeping the data in memory") != std::string::npos);
        REQUIRE(fs::exists(out));
        CHECK_FALSE(hasTempFiles(cache));
        CHECK_FALSE(hasTempFiles(dir.path()));
        // The image itself does not fit: one error, no half-written image.
        const fs::path big = dir.path() / "big.tif";
        const auto r2 = runBounded(
            "render " + quote(dem) + " --size 2000x2000 --no-cache -o " + quote(big.string()), "",
            "bash -c 'ulimit -f 100; exec \"$0\" \"$@\"'");
        requireCleanFailure(r2, "big.tif", big, cache);
        requireCacheStillGood(cache);
    }
    SECTION("an unwritable cache directory: memory with a warning") {
        if (runningAsRoot() && !fs::exists("/usr/bin/setpriv")) {
            WARN("SKIPPED: root without setpriv cannot make a directory unwritable");
            return;
        }
        fs::create_directories(cache);
        fs::permissions(cache,
                        fs::perms::owner_read | fs::perms::owner_exec | fs::perms::group_read |
                            fs::perms::group_exec | fs::perms::others_read | fs::perms::others_exec,
                        fs::perm_options::replace);
        openUp(dir.path());
        const fs::path outDir = dir.path() / "out";
        fs::create_directories(outDir);
        openUp(outDir);
        const fs::path out = outDir / "out.png";
        const auto r = runBounded("render " + quote(samplePath()) + " --size 64x36 --cache-dir " +
                                      quote(cache.string()) + " -o " + quote(out.string()),
                                  "", unprivileged());
        requireRendered(r, out);
        REQUIRE(r.output.find("not writable") != std::string::npos);
        REQUIRE(fs::is_empty(cache));
        openUp(cache);
    }
    SECTION("two processes build the same cache at once; both succeed and it stays valid") {
        const std::string dem = dir.file("dem.tif");
        writeGeoTiff(dem, 1500, 1500, hill(1500, 1500), 32632, gt);
        const std::string info = "'" + terracastBinary() + "' info --json " + quote(dem) +
                                 " --cache-dir " + quote(cache.string());
        const std::string both =
            "timeout -k 5 " + std::to_string(kTimeLimitSeconds) + " bash -c " +
            quote("(" + info + " > " + dir.file("a.txt") + " 2>&1; echo $? >> " +
                  dir.file("a.txt") + ") & (" + info + " > " + dir.file("b.txt") +
                  " 2>&1; echo $? >> " + dir.file("b.txt") + ") & wait");
        REQUIRE(std::system(both.c_str()) == 0);
        for (const char* name : {"a.txt", "b.txt"}) {
            const std::string text = fileText(dir.file(name));
            INFO(name << ": " << text);
            REQUIRE(text.find("\"width\": 1500") != std::string::npos);
            REQUIRE(text.size() > 3);
            REQUIRE(text.compare(text.size() - 3, 3, "\n0\n") == 0);  // exit code 0
        }
        const auto again =
            runBounded("info --json " + quote(dem) + " --cache-dir " + quote(cache.string()));
        INFO(again.output);
        REQUIRE(again.exitCode == 0);
        REQUIRE(again.output.find("\"cache_hit\": true") != std::string::npos);
        CHECK_FALSE(hasTempFiles(cache));
        std::size_t caches = 0;
        for (const auto& e : fs::directory_iterator(cache)) caches += e.is_regular_file();
        CHECK(caches == 1);
    }
    SECTION("a cache build killed with SIGKILL mid-write is rebuilt, and its temp file goes") {
        const std::string dem = dir.file("big.tif");
        writeGeoTiff(dem, 3000, 3000, hill(3000, 3000), 32632, gt);  // a ~36 MB cache
        fs::create_directories(cache);
        const pid_t child = ::fork();
        REQUIRE(child >= 0);
        if (child == 0) {
            const std::string bin = terracastBinary();
            ::execl(bin.c_str(), bin.c_str(), "info", dem.c_str(), "--cache-dir", cache.c_str(),
                    static_cast<char*>(nullptr));
            ::_exit(127);
        }
        // Wait for the temporary cache file to appear, then kill the builder.
        const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
        bool sawTemp = false;
        while (!sawTemp && std::chrono::steady_clock::now() < deadline) {
            sawTemp = hasTempFiles(cache);
            if (!sawTemp) std::this_thread::sleep_for(std::chrono::milliseconds(2));
        }
        ::kill(child, SIGKILL);
        // Reopen while the killed builder is still a zombie (not reaped yet), as
        // after `kill -9` from a shell: its temporary file must go all the same.
        siginfo_t killed{};
        ::waitid(P_PID, id_t(child), &killed, WEXITED | WNOWAIT);
        const auto r =
            runBounded("info --json " + quote(dem) + " --cache-dir " + quote(cache.string()));
        int status = 0;
        ::waitpid(child, &status, 0);
        if (!sawTemp || !WIFSIGNALED(status)) {
            WARN("the builder finished before it could be killed; nothing to check");
        }
        INFO(r.output);
        REQUIRE(r.exitCode == 0);
        REQUIRE(r.output.find("\"width\": 3000") != std::string::npos);
        CHECK_FALSE(hasTempFiles(cache));
        const auto hit =
            runBounded("info --json " + quote(dem) + " --cache-dir " + quote(cache.string()));
        REQUIRE(hit.exitCode == 0);
        REQUIRE(hit.output.find("\"cache_hit\": true") != std::string::npos);
    }
    SECTION("a cache file damaged behind terracast's back is rebuilt, never trusted") {
        const auto first = runBounded("info --json " + quote(samplePath()) + " --cache-dir " +
                                      quote(cache.string()));
        REQUIRE(first.exitCode == 0);
        fs::path file;
        for (const auto& e : fs::directory_iterator(cache)) file = e.path();
        REQUIRE(!file.empty());
        std::mt19937 rng(11);
        for (int trial = 0; trial < 4; ++trial) {
            auto bytes = fileBytes(file.string());
            if (trial == 0) bytes.resize(bytes.size() / 2);
            if (trial == 1) bytes.resize(10);
            if (trial >= 2)
                for (int k = 0; k < 16; ++k) {
                    const std::size_t at =
                        std::size_t(rng()) % std::min<std::size_t>(bytes.size(), 4096);
                    bytes[at] = std::uint8_t(bytes[at] ^ (1u << (rng() % 8)));
                }
            writeBytes(file.string(), bytes);
            const auto r =
                runBounded("render " + quote(samplePath()) + " --size 64x36 --cache-dir " +
                           quote(cache.string()) + " -o " + quote(dir.file("out.png")));
            requireRendered(r, dir.file("out.png"));
            fs::remove(dir.file("out.png"));
        }
        requireCacheStillGood(cache);
    }
}
