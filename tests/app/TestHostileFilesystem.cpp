// Hostile filesystems and failing writes (issue 16), through the real binary: links
// planted at temporary and final names, shared and foreign cache directories,
// same-pid builders, file size limits for every output format, a full stdout,
// signals mid-write, caches truncated or rewritten while mapped, stale sources of
// every kind, damaged cache bodies, grids at the size limits, header bombs, FIFOs and
// devices for every input, read-only and broken cache directories, a thousand tiles
// under `ulimit -n 1024`. Every run is time-bounded.

#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include <cpl_conv.h>
#include <gdal_utils.h>
#include <ogr_srs_api.h>
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <terracast/core/MinMaxPyramid.h>
#include <terracast/io/CacheFile.h>
#include <terracast/io/Limits.h>

#include "CliSupport.h"
#include "HostileSupport.h"
#include "ImageSupport.h"
#include "io/IoTestSupport.h"

using namespace terracast::test;
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

const double kUtm[6] = {500000, 30, 0, 5000000, 0, -30};

/// `info --json ARGS`: exit code 0 required, the JSON it printed.
json infoJson(const std::string& args, const std::string& environment = "",
              const std::string& wrapper = "") {
    const auto r = runBounded("info --json " + args, environment, wrapper);
    INFO(r.output);
    REQUIRE(r.exitCode == 0);
    const auto start = r.output.find('{');
    REQUIRE(start != std::string::npos);
    return json::parse(r.output.substr(start));
}

/// Lines of `output` that are warnings.
int warnings(const std::string& output) { return countOf(output, "terracast: warning:"); }

/// The cache file terracast uses for `dem` in `cacheDir` (default tile size).
fs::path cacheFileFor(const fs::path& cacheDir, const std::string& dem) {
    return terracast::io::cacheFilePath(cacheDir, {fs::canonical(dem).string()},
                                        terracast::kDefaultPyramidTileLog2);
}

bool isLink(const fs::path& p) {
    std::error_code ec;
    return fs::is_symlink(fs::symlink_status(p, ec));
}

/// The mtime of `path` set back to `when` (what `touch -r` does).
void restoreMtime(const fs::path& path, fs::file_time_type when) {
    fs::last_write_time(path, when);
}

/// A camera path of `n` orbit cameras over the sample DEM.
void writeOrbitPath(const std::string& path, int n) {
    json cams = json::array();
    for (int k = 0; k < n; ++k)
        cams.push_back({{"look_at", {{"lat", 45.85}, {"lon", 7.0}}},
                        {"range", 16000 + 10 * k},
                        {"heading", k},
                        {"pitch", -30}});
    std::ofstream(path) << cams.dump();
}

}  // namespace

TEST_CASE("hostile fs: links planted at temporary and final names never redirect a write",
          "[cli][hostile][fs]") {
    TempDir dir;
    const fs::path cache = dir.path() / "cache";
    fs::create_directories(cache);
    const std::string victim = dir.file("victim");
    std::ofstream(victim) << "secret\n";
    fs::permissions(victim, fs::perms::owner_read | fs::perms::owner_write,
                    fs::perm_options::replace);
    const std::string dem = dir.file("dem.tif");
    writeGeoTiff(dem, 64, 48, hill(), 32632, kUtm);
    const fs::path cacheFile = cacheFileFor(cache, dem);

    // The names an attacker could predict before (NAME.tmp.PID for the pids around
    // ours), and the final names themselves, all pointing at the victim.
    const pid_t pid = ::getpid();
    std::vector<fs::path> planted;
    auto plant = [&](const fs::path& at) {
        fs::create_symlink(victim, at);
        planted.push_back(at);
    };
    for (pid_t p = pid; p < pid + 300; ++p) {
        plant(cacheFile.string() + ".tmp." + std::to_string(p));
        plant(dir.file("out.tmp." + std::to_string(p) + ".png"));
    }
    plant(cacheFile);
    const std::vector<std::string> outputs = {"out.png", "out.exr", "out.georef.tif",
                                              "out.camera.json", "out.kml"};
    for (const auto& name : outputs) plant(dir.file(name));

    const auto r =
        runBounded("render " + quote(dem) + " --size 64x36 --cache-dir " + quote(cache.string()) +
                   " -o " + quote(dir.file("out.png")) + " --depth " + quote(dir.file("out.exr")) +
                   " --georef --kml " + quote(dir.file("out.kml")));
    INFO(r.output);
    REQUIRE(r.exitCode == 0);
    CHECK(fileText(victim) == "secret\n");
    // The links at the final names were replaced by the new files, not followed.
    for (const auto& name : outputs) {
        INFO(name);
        CHECK_FALSE(isLink(dir.file(name)));
        CHECK(fs::is_regular_file(dir.file(name)));
    }
    CHECK_FALSE(isLink(cacheFile));
    CHECK(fs::is_regular_file(cacheFile));
    REQUIRE(readImage8(dir.file("out.png")).width == 64);
    // The planted temporaries beside the cache were swept (links, never opened);
    // those beside the image are still links to the untouched victim.
    CHECK_FALSE(hasTempFiles(cache));
    CHECK(isLink(dir.file("out.tmp." + std::to_string(pid) + ".png")));
    CHECK(fileText(victim) == "secret\n");
    CHECK(infoJson(quote(dem) + " --cache-dir " + quote(cache.string()))["cache_hit"] == true);
}

TEST_CASE("hostile fs: a cache directory others can write to, or someone else's, is not used",
          "[cli][hostile][fs]") {
    TempDir dir;
    openUp(dir.path());
    const std::string dem = dir.file("dem.tif");
    writeGeoTiff(dem, 64, 48, hill(), 32632, kUtm);
    const std::string noHome = "env -u HOME -u XDG_CACHE_HOME TMPDIR=" + dir.file("tmp");
    const fs::path ownFallback =
        dir.path() / "tmp" / ("terracast-cache-" + std::to_string(::geteuid()));

    SECTION("a world-writable --cache-dir") {
        const fs::path shared = dir.path() / "shared";
        fs::create_directories(shared);
        openUp(shared);
        const auto r =
            runBounded("info --json " + quote(dem) + " --cache-dir " + quote(shared.string()));
        INFO(r.output);
        REQUIRE(r.exitCode == 0);
        CHECK(warnings(r.output) == 1);
        CHECK(r.output.find("writable by other users") != std::string::npos);
        CHECK(r.output.find("\"cache\": null") != std::string::npos);
        CHECK(fs::is_empty(shared));
    }
    SECTION("a --cache-dir that belongs to another user") {
        if (!runningAsRoot()) {
            WARN("SKIPPED: only root can hand a directory to another user");
            return;
        }
        const fs::path foreign = dir.path() / "foreign";
        fs::create_directories(foreign);
        REQUIRE(::chown(foreign.c_str(), 65534, 65534) == 0);
        const auto r =
            runBounded("info --json " + quote(dem) + " --cache-dir " + quote(foreign.string()));
        INFO(r.output);
        REQUIRE(r.exitCode == 0);
        CHECK(r.output.find("belongs to user 65534") != std::string::npos);
        CHECK(fs::is_empty(foreign));
    }
    SECTION("HOME and XDG_CACHE_HOME unset: $TMPDIR/terracast-cache-<uid>, mode 0700") {
        fs::create_directories(dir.path() / "tmp");
        openUp(dir.path() / "tmp");  // shared, like /tmp
        const json info = infoJson(quote(dem), noHome);
        REQUIRE(info["cache"].is_string());
        CHECK(fs::path(info["cache"].get<std::string>()).parent_path() == ownFallback);
        struct stat st {};
        REQUIRE(::lstat(ownFallback.c_str(), &st) == 0);
        CHECK(S_ISDIR(st.st_mode));
        CHECK((st.st_mode & 0777) == 0700);
        CHECK(st.st_uid == ::geteuid());
        CHECK(infoJson(quote(dem), noHome)["cache_hit"] == true);
    }
    SECTION("HOME unset and the fallback planted as a link or by another user") {
        fs::create_directories(dir.path() / "tmp");
        openUp(dir.path() / "tmp");
        const fs::path elsewhere = dir.path() / "elsewhere";
        fs::create_directories(elsewhere);
        fs::create_directory_symlink(elsewhere, ownFallback);
        auto r = runBounded("info --json " + quote(dem), noHome);
        INFO(r.output);
        REQUIRE(r.exitCode == 0);
        CHECK(warnings(r.output) == 1);
        CHECK(r.output.find("symbolic link") != std::string::npos);
        CHECK(fs::is_empty(elsewhere));
        if (runningAsRoot()) {
            fs::remove(ownFallback);
            fs::create_directories(ownFallback);
            openUp(ownFallback);
            REQUIRE(::chown(ownFallback.c_str(), 65534, 65534) == 0);
            r = runBounded("info --json " + quote(dem), noHome);
            INFO(r.output);
            REQUIRE(r.exitCode == 0);
            CHECK(r.output.find("belongs to user 65534") != std::string::npos);
            CHECK(fs::is_empty(ownFallback));
        }
    }
    SECTION("HOME unset and a TMPDIR that is not a directory: memory, one warning") {
        std::ofstream(dir.file("not-a-dir")) << "x";
        for (const std::string& tmp : {dir.file("not-a-dir"), dir.file("missing")}) {
            const auto r =
                runBounded("render " + quote(dem) + " --size 32x18 -o " + quote(dir.file("o.png")),
                           "env -u HOME -u XDG_CACHE_HOME TMPDIR=" + tmp);
            requireRendered(r, dir.file("o.png"));
            CHECK(warnings(r.output) == 1);
            CHECK(r.output.find("keeping the data in memory") != std::string::npos);
        }
    }
}

TEST_CASE("hostile fs: builders with the same pid (PID namespaces) share a cache directory",
          "[cli][hostile][fs]") {
    TempDir dir;
    const fs::path shared = dir.path() / "shared";
    fs::create_directories(shared);
    const std::string dem = dir.file("dem.tif");
    writeGeoTiff(dem, 1500, 1500, hill(1500, 1500), 32632, kUtm);
    if (std::system("unshare --pid --fork --mount-proc true >/dev/null 2>&1") != 0) {
        // Two processes of one namespace never share a pid: the temporaries' random
        // part is then proven in-process ("StagedFile: two temporaries ..." in
        // TestSafeFiles.cpp), and concurrent builders in TestHostileInputs.cpp.
        WARN("SKIPPED: unshare --pid needs root here; same-pid builders not run as processes");
        return;
    }
    for (int round = 0; round < 3; ++round) {
        fs::remove_all(shared);
        fs::create_directories(shared);
        // Both see themselves as pid 1 of their own namespace.
        const std::string one = "unshare --pid --fork --mount-proc '" + terracastBinary() +
                                "' info --json " + quote(dem) + " --cache-dir " +
                                quote(shared.string());
        const std::string both =
            "timeout -k 5 " + std::to_string(kTimeLimitSeconds) + " bash -c " +
            quote("(" + one + " > " + dir.file("a.txt") + " 2>&1; echo $? >> " + dir.file("a.txt") +
                  ") & (" + one + " > " + dir.file("b.txt") + " 2>&1; echo $? >> " +
                  dir.file("b.txt") + ") & wait");
        REQUIRE(std::system(both.c_str()) == 0);
        for (const char* name : {"a.txt", "b.txt"}) {
            const std::string text = fileText(dir.file(name));
            INFO("round " << round << ", " << name << ": " << text);
            REQUIRE(text.find("\"width\": 1500") != std::string::npos);
            REQUIRE(text.size() > 3);
            REQUIRE(text.compare(text.size() - 3, 3, "\n0\n") == 0);
        }
        CHECK_FALSE(hasTempFiles(shared));
        CHECK(infoJson(quote(dem) + " --cache-dir " + quote(shared.string()))["cache_hit"] == true);
    }
}

TEST_CASE("hostile fs: a file size limit fails every output format cleanly, all or none",
          "[cli][hostile][fs]") {
    TempDir dir;
    const fs::path cache = dir.path() / "cache";
    const std::string dem = samplePath();
    const std::string base = "render " + quote(dem) + " --cache-dir " + quote(cache.string());
    // Built once, without a limit: the runs below only write their outputs.
    REQUIRE(runBounded("info " + quote(dem) + " --cache-dir " + quote(cache.string())).exitCode ==
            0);

    SECTION("PNG, JPEG, TIFF, EXR and PPM images") {
        for (const char* ext : {"png", "jpg", "tif", "exr", "ppm"}) {
            INFO(ext);
            const fs::path out = dir.path() / (std::string("big.") + ext);
            const auto r =
                runBounded(base + " --size 640x480 -o " + quote(out.string()), "", ulimit("-f 20"));
            requireCleanFailure(r, out.filename().string(), out, cache);
            CHECK(r.output.find("File too large") != std::string::npos);
        }
    }
    SECTION("--georef: the GeoTIFF does not fit, so neither image nor camera file appears") {
        const fs::path out = dir.path() / "view.ppm";  // 6.9 kB: fits in 8 kB
        std::ofstream(out) << "the image of an earlier run\n";
        const auto r = runBounded(base + " --size 64x36 -o " + quote(out.string()) + " --georef",
                                  "", ulimit("-f 16"));
        INFO(r.output);
        REQUIRE(r.exitCode == 1);
        REQUIRE(countOf(r.output, "terracast: error:") == 1);
        CHECK(r.output.find("view.georef.tif") != std::string::npos);
        CHECK(fileText(out.string()) == "the image of an earlier run\n");
        CHECK_FALSE(fs::exists(dir.file("view.georef.tif")));
        CHECK_FALSE(fs::exists(dir.file("view.camera.json")));
        CHECK_FALSE(hasTempFiles(dir.path()));
    }
    SECTION("--kml: the KML does not fit, so the image is not kept either") {
        // A 2x2 PPM is a few bytes; the KML names the image twice (name and href), so
        // a long image name takes it past bash's 1024-byte blocks of `ulimit -f 1`.
        const fs::path out = dir.path() / (std::string(180, 'v') + ".ppm");
        const fs::path kml = dir.path() / "tiny.kml";
        const auto r = runBounded(
            base + " --size 2x2 -o " + quote(out.string()) + " --kml " + quote(kml.string()), "",
            ulimit("-f 1"));
        requireCleanFailure(r, "tiny.kml", kml, cache);
        CHECK_FALSE(fs::exists(out));
        // Without the limit both are written, and the KML is the larger one.
        requireRendered(runBounded(base + " --size 2x2 -o " + quote(out.string()) + " --kml " +
                                   quote(kml.string())),
                        kml);
        CHECK(fs::file_size(kml) > 1024);
        CHECK(fs::file_size(out) < 1024);
    }
    SECTION("ortho's GeoTIFF and synth's DEM") {
        const fs::path ortho = dir.path() / "map.tif";
        requireCleanFailure(runBounded("ortho " + quote(dem) + " --cache-dir " +
                                           quote(cache.string()) + " -o " + quote(ortho.string()),
                                       "", ulimit("-f 20")),
                            "map.tif", ortho, cache);
        const fs::path synth = dir.path() / "synth.tif";
        requireCleanFailure(
            runBounded("synth --size 512 -o " + quote(synth.string()), "", ulimit("-f 20")),
            "synth.tif", synth, cache);
    }
}

TEST_CASE("hostile fs: a full disk fails every output format cleanly", "[cli][hostile][fs]") {
    TempDir dir;
    const fs::path full = dir.path() / "full";
    fs::create_directories(full);
    // A 48 KiB tmpfs, mounted in a mount namespace of its own (gone when it ends):
    // each run reports its exit code and what it left on the disk.
    const std::string bin = terracastBinary();
    std::string script =
        "set -u; mount -t tmpfs -o size=48k none " + quote(full.string()) + " || exit 77\n";
    for (const char* ext : {"png", "jpg", "tif", "exr"})
        script += "'" + bin + "' render " + quote(samplePath()) + " --size 1280x960 --cache-dir " +
                  quote((full / "cache").string()) + " -o " + quote((full / "o.").string()) + ext +
                  " 2>&1; echo \"rc=$? left=$(ls -A " + quote(full.string()) +
                  " | tr '\\n' ' ')$(ls -A " + quote((full / "cache").string()) + ")\"\n";
    std::ofstream(dir.file("full.sh")) << script;
    const auto r = runScript(dir.file("full.sh"), "unshare -m");
    INFO(r.output);
    if (r.exitCode == 77) {
        WARN("SKIPPED: cannot mount a tmpfs in a private mount namespace here");
        return;
    }
    REQUIRE(r.exitCode == 0);
    CHECK(countOf(r.output, "rc=1 left=cache \n") == 4);
    CHECK(countOf(r.output, "terracast: error:") == 4);
    CHECK(countOf(r.output, "No space left on device") == 4);
}

TEST_CASE("hostile fs: stdout that cannot be written is an error", "[cli][hostile][fs]") {
    TempDir dir;
    const auto r = runBounded(
        "info --json " + quote(samplePath()) + " --cache-dir " + quote(dir.file("cache")), "",
        "bash -c 'exec \"$0\" \"$@\" > /dev/full'");
    INFO(r.output);
    CHECK(r.exitCode == 1);
    CHECK(countOf(r.output, "terracast: error:") == 1);
    CHECK(r.output.find("stdout") != std::string::npos);
}

TEST_CASE("hostile fs: SIGTERM and SIGINT mid-write leave no temporaries", "[cli][hostile][fs]") {
    TempDir dir;
    const fs::path cache = dir.path() / "cache";
    const std::string dem = dir.file("dem.tif");
    writeGeoTiff(dem, 600, 600, hill(600, 600), 32632, kUtm);

    SECTION("ortho, while GDAL writes the GeoTIFF") {
        REQUIRE(
            runBounded("info " + quote(dem) + " --cache-dir " + quote(cache.string())).exitCode ==
            0);
        for (int signal : {SIGTERM, SIGINT}) {
            const pid_t pid = spawn({"ortho", dem, "--cache-dir", cache.string(), "--resolution",
                                     "3", "-o", dir.file("map.tif")},
                                    dir.file("log.txt"));
            const bool sawTemp = pollFor([&] { return hasTempFiles(dir.path()); });
            ::kill(pid, signal);
            const int status = waitFor(pid);
            INFO("signal " << signal << ": " << fileText(dir.file("log.txt")));
            REQUIRE(sawTemp);
            CHECK(WIFSIGNALED(status));
            if (WIFSIGNALED(status)) CHECK(WTERMSIG(status) == signal);
            CHECK_FALSE(hasTempFiles(dir.path()));
            CHECK_FALSE(fs::exists(dir.file("map.tif")));
        }
    }
    SECTION("render, while the cache or the image is written") {
        for (int signal : {SIGTERM, SIGINT}) {
            fs::remove_all(cache);
            const pid_t pid = spawn({"render", dem, "--cache-dir", cache.string(), "--size",
                                     "6000x6000", "-o", dir.file("big.png")},
                                    dir.file("log.txt"));
            const bool sawTemp = pollFor([&] { return hasTempFiles(dir.path()); });
            ::kill(pid, signal);
            const int status = waitFor(pid);
            INFO("signal " << signal << ": " << fileText(dir.file("log.txt")));
            REQUIRE(sawTemp);
            CHECK(WIFSIGNALED(status));
            CHECK_FALSE(hasTempFiles(dir.path()));
            CHECK_FALSE(fs::exists(dir.file("big.png")));
        }
    }
}

TEST_CASE("hostile fs: a cache truncated or overwritten while a --path run maps it",
          "[cli][hostile][fs]") {
    TempDir dir;
    const fs::path cache = dir.path() / "cache";
    const std::string dem = samplePath();
    REQUIRE(runBounded("info " + quote(dem) + " --cache-dir " + quote(cache.string())).exitCode ==
            0);
    const fs::path cacheFile = cacheFileFor(cache, dem);
    REQUIRE(fs::exists(cacheFile));
    const std::string copy = dir.file("copy.tcache");
    fs::copy_file(cacheFile, copy);
    const std::string path = dir.file("path.json");
    writeOrbitPath(path, 300);
    const fs::path frames = dir.path() / "frames";

    for (const std::string how : {"truncate", "cp"}) {
        INFO(how);
        fs::remove_all(frames);
        fs::create_directories(frames);
        const pid_t pid = spawn({"render", dem, "--cache-dir", cache.string(), "--size", "160x90",
                                 "--path", path, "-o", (frames / "f_%04d.png").string()},
                                dir.file("log.txt"));
        REQUIRE(pollFor([&] { return fs::exists(frames / "f_0002.png"); }));
        if (how == "truncate")
            fs::resize_file(cacheFile, 1000);
        else  // cp of an identical valid cache over it: truncate, then rewrite in place
            REQUIRE(std::system(("cp " + quote(copy) + " " + quote(cacheFile.string())).c_str()) ==
                    0);
        const int status = waitFor(pid);
        const std::string log = fileText(dir.file("log.txt"));
        INFO(log);
        REQUIRE(WIFEXITED(status));  // no SIGBUS
        const int code = WEXITSTATUS(status);
        REQUIRE((code == 0 || code == 1));
        if (code == 1) {
            CHECK(countOf(log, "terracast: error:") == 1);
            CHECK(log.find("the cache changed while in use") != std::string::npos);
        } else {
            CHECK(fs::exists(frames / "f_0299.png"));
        }
        // Every frame that was written is a whole image; nothing half-written.
        for (const auto& e : fs::directory_iterator(frames)) {
            INFO(e.path());
            CHECK(readImage8(e.path().string()).width == 160);
        }
        CHECK_FALSE(hasTempFiles(dir.path()));
        fs::copy_file(copy, cacheFile, fs::copy_options::overwrite_existing);
    }
    // A damaged cache is never trusted afterwards: rebuilt or, when intact, reused.
    fs::resize_file(cacheFile, 1000);
    const auto again = runBounded("render " + quote(dem) + " --size 64x36 --cache-dir " +
                                  quote(cache.string()) + " -o " + quote(dir.file("again.png")));
    requireRendered(again, dir.file("again.png"));
    CHECK(again.output.find("corrupt/stale, rebuilding") != std::string::npos);
}

TEST_CASE("hostile fs: stale sources of every kind rebuild the cache", "[cli][hostile][fs]") {
    TempDir dir;
    const fs::path cache = dir.path() / "cache";
    const std::string cached = " --cache-dir " + quote(cache.string());

    SECTION("an edited VRT member, same size, its mtime restored") {
        const std::string a = dir.file("a.tif"), b = dir.file("b.tif");
        writeGeoTiff(a, 64, 48, hill(), 32632, kUtm);
        const double right[6] = {500000 + 64 * 30, 30, 0, 5000000, 0, -30};
        writeGeoTiff(b, 64, 48, hill(), 32632, right);
        const std::string vrt = dir.file("m.vrt");
        terracast::io::ensureGdalRegistered();
        const char* names[] = {a.c_str(), b.c_str()};
        GDALDatasetH built = GDALBuildVRT(vrt.c_str(), 2, nullptr, names, nullptr, nullptr);
        REQUIRE(built);
        GDALClose(built);
        const json first = infoJson(quote(vrt) + cached);
        CHECK(first["cache_hit"] == false);
        CHECK(infoJson(quote(vrt) + cached)["cache_hit"] == true);
        const auto when = fs::last_write_time(b);
        const auto size = fs::file_size(b);
        writeGeoTiff(b, 64, 48, hill(64, 48, 1500.0), 32632, right);
        restoreMtime(b, when);
        REQUIRE(fs::file_size(b) == size);
        const json second = infoJson(quote(vrt) + cached);
        CHECK(second["cache_hit"] == false);
        CHECK(second["max_height"].get<double>() > first["max_height"].get<double>() + 900);
    }
    SECTION("an .asc grid's .prj sidecar changed, its mtime restored") {
        const std::string asc = dir.file("g.asc");
        {
            std::ofstream out(asc);
            out << "ncols 16\nnrows 12\nxllcorner 500000\nyllcorner 5000000\ncellsize 30\n";
            for (int j = 0; j < 12; ++j) {
                for (int i = 0; i < 16; ++i) out << 100 + i + j << " ";
                out << "\n";
            }
        }
        auto prjFor = [](int epsg) {
            OGRSpatialReferenceH srs = OSRNewSpatialReference(nullptr);
            OSRImportFromEPSG(srs, epsg);
            OSRMorphToESRI(srs);
            char* wkt = nullptr;
            OSRExportToWkt(srs, &wkt);
            std::string text = wkt;
            CPLFree(wkt);
            OSRDestroySpatialReference(srs);
            return text;
        };
        const std::string prj = dir.file("g.prj");
        std::ofstream(prj) << prjFor(32632);
        CHECK(infoJson(quote(asc) + cached)["epsg"] == 32632);
        CHECK(infoJson(quote(asc) + cached)["cache_hit"] == true);
        const auto when = fs::last_write_time(prj);
        std::ofstream(prj, std::ios::trunc) << prjFor(32633);
        restoreMtime(prj, when);
        const json changed = infoJson(quote(asc) + cached);
        CHECK(changed["cache_hit"] == false);
        CHECK(changed["epsg"] == 32633);
    }
    SECTION("a GeoTIFF's .aux.xml sidecar appears, then changes with its mtime restored") {
        const std::string tif = dir.file("t.tif");
        writeGeoTiff(tif, 64, 48, hill(), 32632, kUtm);
        CHECK(infoJson(quote(tif) + cached)["nodata"].is_null());
        auto aux = [&](int nodata) {
            std::ofstream(tif + ".aux.xml", std::ios::trunc)
                << "<PAMDataset><PAMRasterBand band=\"1\"><NoDataValue>" << nodata
                << "</NoDataValue></PAMRasterBand></PAMDataset>\n";
        };
        aux(700);
        const json appeared = infoJson(quote(tif) + cached);
        CHECK(appeared["cache_hit"] == false);
        CHECK(appeared["nodata"] == 700.0);
        const auto when = fs::last_write_time(tif + ".aux.xml");
        aux(800);
        restoreMtime(tif + ".aux.xml", when);
        const json changed = infoJson(quote(tif) + cached);
        CHECK(changed["cache_hit"] == false);
        CHECK(changed["nodata"] == 800.0);
    }
    SECTION("a source replaced by a file of the same size, its mtime restored") {
        const std::string tif = dir.file("s.tif");
        writeGeoTiff(tif, 64, 48, hill(), 32632, kUtm);
        const json first = infoJson(quote(tif) + cached);
        const auto when = fs::last_write_time(tif);
        const auto size = fs::file_size(tif);
        // In place (same inode), then by rename (a new inode).
        writeGeoTiff(tif, 64, 48, hill(64, 48, 2000.0), 32632, kUtm);
        restoreMtime(tif, when);
        REQUIRE(fs::file_size(tif) == size);
        const json inPlace = infoJson(quote(tif) + cached);
        CHECK(inPlace["cache_hit"] == false);
        CHECK(inPlace["min_height"].get<double>() > first["min_height"].get<double>() + 1000);
        const std::string other = dir.file("other.tif");
        writeGeoTiff(other, 64, 48, hill(64, 48, 3000.0), 32632, kUtm);
        restoreMtime(other, when);
        fs::rename(other, tif);
        const json renamed = infoJson(quote(tif) + cached);
        CHECK(renamed["cache_hit"] == false);
        CHECK(renamed["min_height"].get<double>() > inPlace["min_height"].get<double>() + 900);
    }
}

TEST_CASE("hostile fs: random bytes in the cache body are found and never rendered",
          "[cli][hostile][fs]") {
    TempDir dir;
    const fs::path cache = dir.path() / "cache";
    const std::string dem = samplePath();
    const std::string render =
        "render " + quote(dem) + " --size 96x54 --cache-dir " + quote(cache.string()) + " -o ";
    requireRendered(runBounded(render + quote(dir.file("before.png"))), dir.file("before.png"));
    const fs::path cacheFile = cacheFileFor(cache, dem);
    std::mt19937 rng(16);
    for (int trial = 0; trial < 3; ++trial) {
        INFO("trial " << trial);
        auto bytes = fileBytes(cacheFile.string());
        // Past the header: samples, pyramid or checksums, 4 KiB of noise.
        const std::size_t at = 4096 + std::size_t(rng()) % (bytes.size() - 8192);
        for (std::size_t k = at; k < at + 4096; ++k) bytes[k] = std::uint8_t(rng());
        writeBytes(cacheFile.string(), bytes);
        const auto r = runBounded(render + quote(dir.file("after.png")));
        requireRendered(r, dir.file("after.png"));
        CHECK(r.output.find("corrupt") != std::string::npos);
        // The image is the one an intact cache gives, bit for bit.
        CHECK(readImage8(dir.file("after.png")).pixels ==
              readImage8(dir.file("before.png")).pixels);
        fs::remove(dir.file("after.png"));
    }
}

TEST_CASE("hostile fs: grids at the size limits, and headers that lie about them",
          "[cli][hostile][fs]") {
    TempDir dir;
    const fs::path cache = dir.path() / "cache";
    const std::string cached = " --cache-dir " + quote(cache.string());

    SECTION("70000 x 40 (wider than 65536): built, mapped back, rendered") {
        const std::string wide = dir.file("wide.tif");
        writeGeoTiff(wide, 70000, 40, hill(70000, 40), 32632, kUtm);
        const json built = infoJson(quote(wide) + cached);
        CHECK(built["width"] == 70000);
        CHECK(built["cache_hit"] == false);
        CHECK(infoJson(quote(wide) + cached)["cache_hit"] == true);
        requireRendered(runBounded("render " + quote(wide) + cached + " --size 64x36 -o " +
                                   quote(dir.file("wide.png"))),
                        dir.file("wide.png"));
    }
    SECTION("2^20 samples a side is the limit; one more is refused") {
        const std::string edge = dir.file("edge.tif");
        const int side = terracast::io::kMaxGridSide;
        std::vector<float> v(std::size_t(side) * 2);
        for (std::size_t k = 0; k < v.size(); ++k) v[k] = float(100 + k % 1000);
        writeGeoTiff(edge, side, 2, v, 32632, kUtm);
        CHECK(infoJson(quote(edge) + " --no-cache")["width"] == side);
        const std::string past = dir.file("past.tif");
        v.resize(v.size() + 2, 100.0f);
        writeGeoTiff(past, side + 1, 2, v, 32632, kUtm);
        requireCleanFailure(runBounded("info " + quote(past) + " --no-cache"), "too large",
                            dir.path() / "none", cache);
    }
    SECTION("65536 x 65536 samples pass the limit but not the file; 65536 x 65537 do not") {
        const std::string file = dir.file("claims.tif");
        writeBytes(file, tinyTiffClaiming(65536, 65536));
        const auto atLimit = runBounded("info " + quote(file) + " --no-cache", "", "", 20);
        requireCleanFailure(atLimit, "claims.tif", dir.path() / "none", cache);
        CHECK(atLimit.output.find("declares 65536x65536 samples") != std::string::npos);
        writeBytes(file, tinyTiffClaiming(65536, 65537));
        const auto past = runBounded("info " + quote(file) + " --no-cache", "", "", 20);
        requireCleanFailure(past, "claims.tif", dir.path() / "none", cache);
        CHECK(past.output.find("too large") != std::string::npos);
    }
    SECTION("a 60-byte .asc declaring 65536 x 65536 fails at once in bounded memory") {
        const std::string bomb = dir.file("bomb.asc");
        std::ofstream(bomb) << "ncols 65536\nnrows 65536\nxllcorner 0\nyllcorner 0\n"
                               "cellsize 1\n0 0\n";
        REQUIRE(fs::file_size(bomb) <= 64);
        for (const std::string& where : {std::string(" --no-cache"), cached}) {
            const auto start = std::chrono::steady_clock::now();
            const auto r = runBounded("info " + quote(bomb) + where, "", ulimit("-v 2000000"), 30);
            const double seconds =
                std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
            requireCleanFailure(r, "bomb.asc", dir.path() / "none", cache);
            CHECK(r.output.find("declares 65536x65536 samples") != std::string::npos);
            CHECK(seconds < 10);
        }
    }
}

TEST_CASE("hostile fs: FIFOs, devices and oversized files as inputs never block or stream",
          "[cli][hostile][fs]") {
    TempDir dir;
    const fs::path cache = dir.path() / "cache";
    const std::string dem = samplePath();
    const fs::path out = dir.path() / "out.png";
    const std::string base =
        "render " + quote(dem) + " --size 32x18 --cache-dir " + quote(cache.string());
    const std::string o = " -o " + quote(out.string());
    const std::string fifo = dir.file("pipe");
    REQUIRE(::mkfifo(fifo.c_str(), 0644) == 0);
    auto bounded = [](const std::string& args, const std::string& env = "") {
        return runBounded(args, env, "", 30);
    };

    SECTION("as camera path, camera file, ramp, imagery, DEM, pick camera, --t_srs, script") {
        for (const std::string& input : {fifo, std::string("/dev/zero")}) {
            INFO(input);
            requireCleanFailure(
                bounded(base + " --path " + quote(input) + " -o " + quote(dir.file("f_%02d.png"))),
                input, dir.file("f_00.png"), cache);
            requireCleanFailure(bounded(base + " --camera-file " + quote(input) + o), input, out,
                                cache);
            requireCleanFailure(bounded(base + " --color-ramp " + quote(input) + o), input, out,
                                cache);
            requireCleanFailure(bounded(base + " --imagery " + quote(input) + o), input, out,
                                cache);
            requireCleanFailure(bounded("render " + quote(input) + " --size 32x18" + o), input, out,
                                cache);
            requireCleanFailure(
                bounded("pick " + quote(dem) + " --camera-file " + quote(input) + " --pixel 1,1"),
                input, out, cache);
            const std::string map = dir.file("map.tif");
            requireCleanFailure(
                bounded("ortho " + quote(dem) + " --cache-dir " + quote(cache.string()) +
                        " --t_srs " + quote(input) + " -o " + quote(map)),
                input, map, cache);
            const auto script =
                bounded("view " + quote(dem) + " --script " + quote(input), "DISPLAY=");
            INFO(script.output);
            CHECK(script.exitCode == 1);
            CHECK(script.output.find(input + ": is not a regular file") != std::string::npos);
        }
    }
    SECTION("a FIFO as a VRT member or as a sidecar beside a source") {
        const std::string tif = dir.file("t.tif");
        writeGeoTiff(tif, 64, 48, hill(), 32632, kUtm);
        const std::string vrt = dir.file("m.vrt");
        std::ofstream(vrt) << "<VRTDataset rasterXSize=\"64\" rasterYSize=\"48\">"
                              "<VRTRasterBand dataType=\"Float32\" band=\"1\"><SimpleSource>"
                              "<SourceFilename relativeToVRT=\"1\">pipe</SourceFilename>"
                              "<SourceBand>1</SourceBand></SimpleSource></VRTRasterBand>"
                              "</VRTDataset>\n";
        requireCleanFailure(bounded("render " + quote(vrt) + " --size 32x18" + o), "pipe", out,
                            cache);
        REQUIRE(::mkfifo((tif + ".aux.xml").c_str(), 0644) == 0);
        requireCleanFailure(bounded("render " + quote(tif) + " --size 32x18" + o), "aux.xml", out,
                            cache);
        // Beyond the known sidecars: any FIFO named after the source (_rpc.txt, ...).
        fs::remove(tif + ".aux.xml");
        REQUIRE(::mkfifo(dir.file("t_rpc.txt").c_str(), 0644) == 0);
        requireCleanFailure(bounded("render " + quote(tif) + " --size 32x18" + o), "t_rpc.txt", out,
                            cache);
    }
    SECTION("a FIFO or device at the cache path is not opened: memory, one warning") {
        fs::create_directories(cache);
        const fs::path cacheFile = cacheFileFor(cache, dem);
        fs::remove(cacheFile);
        REQUIRE(::mkfifo(cacheFile.c_str(), 0644) == 0);
        auto r = bounded(base + o);
        requireRendered(r, out);
        CHECK(warnings(r.output) == 1);
        fs::remove(cacheFile);
        fs::remove(out);
        fs::create_symlink("/dev/zero", cacheFile);
        r = bounded(base + o);
        requireRendered(r, out);
        CHECK(warnings(r.output) == 1);
    }
    SECTION("text inputs are capped: at the limit read, one byte past refused") {
        const std::string ramp = dir.file("ramp.txt");
        const std::string entry = "1000 200 100 50\n";
        std::string text(terracast::io::kMaxTextInputBytes - entry.size(), '#');
        for (std::size_t k = 1000; k < text.size(); k += 1000) text[k] = '\n';
        text.back() = '\n';
        text += entry;
        REQUIRE(text.size() == terracast::io::kMaxTextInputBytes);
        std::ofstream(ramp, std::ios::binary) << text;
        requireRendered(bounded(base + " --color-ramp " + quote(ramp) + o), out);
        std::ofstream(ramp, std::ios::binary | std::ios::app) << "\n";
        fs::remove(out);
        const auto r = bounded(base + " --color-ramp " + quote(ramp) + o);
        requireCleanFailure(r, "ramp.txt", out, cache);
        CHECK(r.output.find("limit") != std::string::npos);
    }
}

TEST_CASE("hostile fs: a read-only cache directory is used, a broken cache path means memory",
          "[cli][hostile][fs]") {
    TempDir dir;
    const fs::path cache = dir.path() / "cache";
    const std::string dem = samplePath();
    const std::string cached = " --cache-dir " + quote(cache.string());
    const fs::path out = dir.path() / "out" / "o.png";

    SECTION("a valid cache in a read-only directory is mapped, with no warning") {
        REQUIRE(runBounded("info " + quote(dem) + cached).exitCode == 0);
        const fs::path cacheFile = cacheFileFor(cache, dem);
        const auto before = fs::last_write_time(cacheFile);
        fs::permissions(cache,
                        fs::perms::owner_read | fs::perms::owner_exec | fs::perms::group_read |
                            fs::perms::group_exec | fs::perms::others_read | fs::perms::others_exec,
                        fs::perm_options::replace);
        openUp(dir.path());
        fs::create_directories(out.parent_path());
        openUp(out.parent_path());
        // As another user when we are root (root may write anywhere).
        const auto r = runBounded("info --json " + quote(dem) + cached, "", unprivileged());
        INFO(r.output);
        REQUIRE(r.exitCode == 0);
        CHECK(r.output.find("\"cache_hit\": true") != std::string::npos);
        CHECK(warnings(r.output) == 0);
        const auto rendered =
            runBounded("render " + quote(dem) + cached + " --size 32x18 -o " + quote(out.string()),
                       "", unprivileged());
        requireRendered(rendered, out);
        CHECK(warnings(rendered.output) == 0);
        CHECK(fs::last_write_time(cacheFile) == before);
        openUp(cache);
    }
    SECTION("a directory at the cache path") {
        fs::create_directories(cacheFileFor(cache, dem));
        fs::create_directories(out.parent_path());
        const auto r =
            runBounded("render " + quote(dem) + cached + " --size 32x18 -o " + quote(out.string()));
        requireRendered(r, out);
        CHECK(warnings(r.output) == 1);
        CHECK(r.output.find("is a directory") != std::string::npos);
    }
    SECTION("the temporary deleted while the cache is built") {
        const std::string big = dir.file("big.tif");
        writeGeoTiff(big, 2000, 2000, hill(2000, 2000), 32632, kUtm);
        fs::create_directories(cache);
        const pid_t pid =
            spawn({"info", "--json", big, "--cache-dir", cache.string()}, dir.file("log.txt"));
        fs::path temp;
        pollFor([&] {
            std::error_code ec;
            for (const auto& e : fs::directory_iterator(cache, ec))
                if (e.path().filename().string().find(".tmp.") != std::string::npos)
                    temp = e.path();
            return !temp.empty();
        });
        const bool deleted = !temp.empty() && fs::remove(temp);
        const int status = waitFor(pid);
        const std::string log = fileText(dir.file("log.txt"));
        INFO(log);
        REQUIRE(WIFEXITED(status));
        CHECK(WEXITSTATUS(status) == 0);
        CHECK(log.find("\"width\": 2000") != std::string::npos);
        CHECK(warnings(log) <= 1);
        if (!deleted) WARN("the build finished before its temporary could be deleted");
        CHECK_FALSE(hasTempFiles(cache));
    }
}

TEST_CASE("hostile fs: a mosaic of 1122 tiles under ulimit -n 1024", "[cli][hostile][fs]") {
    TempDir dir;
    const int across = 34, down = 33, side = 8;
    std::string files;
    for (int ty = 0; ty < down; ++ty)
        for (int tx = 0; tx < across; ++tx) {
            const double gt[6] = {500000 + tx * side * 30.0,  30, 0,
                                  5000000 - ty * side * 30.0, 0,  -30};
            std::vector<float> v(side * side, float(100 + tx + ty));
            const std::string tile =
                dir.file("t_" + std::to_string(ty) + "_" + std::to_string(tx) + ".tif");
            writeGeoTiff(tile, side, side, v, 32632, gt);
            files.append(" '").append(tile).append("'");
        }
    const json info =
        infoJson(files + " --cache-dir " + quote(dir.file("cache")), "", ulimit("-n 1024"));
    CHECK(info["width"] == across * side);
    CHECK(info["height"] == down * side);
    CHECK(info["max_height"] == 100 + across - 1 + down - 1);
}
