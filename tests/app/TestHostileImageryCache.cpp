// The imagery cache kept to the README's cache promises, as the DEM cache is (both are
// MappedCache.h files): a file size limit or a full disk while it is written means
// memory and the same image; a builder killed with SIGKILL leaves a temporary that
// the next build removes; stale and linked temporaries are swept without following
// a link; damage of any kind is found and the cache rebuilt, never shown. Each runs
// the real binary with a time limit.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <random>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "CliSupport.h"
#include "HostileSupport.h"
#include "app/ImageSupport.h"
#include "io/ImageryTestSupport.h"
#include "io/IoTestSupport.h"

using namespace terracast::test;
namespace fs = std::filesystem;

namespace {

const double kUtm[6] = {500000, 30, 0, 5000000, 0, -30};

/// A 64 x 48 UTM hill (a cache of about 30 KB) and an RGB image over it in
/// EPSG:4326 at 1e-5 degrees (about 1 m), which warps with cubic resampling to a
/// cache of about 12 MB: long enough to be caught while it is written.
struct Scene {
    TempDir dir;
    std::string dem, imagery;
    fs::path cache;
    Scene() {
        dem = dir.file("dem.tif");
        writeGeoTiff(dem, 64, 48, hill(), 32632, kUtm);
        cache = dir.path() / "cache";
        const auto info = runBounded("info --json " + quote(dem) + " --no-cache");
        INFO(info.output);
        REQUIRE(info.exitCode == 0);
        const auto e = nlohmann::json::parse(info.output)["extent_lonlat"];
        const double cell = 1e-5, margin = 0.001;
        const double lon0 = e[0].get<double>() - margin, lat1 = e[3].get<double>() + margin;
        const int w = int((e[2].get<double>() - e[0].get<double>() + 2 * margin) / cell);
        const int h = int((e[3].get<double>() - e[1].get<double>() + 2 * margin) / cell);
        imagery = dir.file("image.tif");
        writeRaster(imagery, w, h, 3, GDT_Byte, {lon0, cell, 0, lat1, 0, -cell}, 4326,
                    [](int c, int r, int b) { return testPattern(c / 20, r / 20, b); });
    }
    /// render with the imagery into `cacheDir`, --stats on (the imagery's cache line).
    CommandResult render(const fs::path& out, const std::string& wrapper = "",
                         const fs::path& cacheDir = {}) const {
        return runBounded("render " + quote(dem) + " --size 64x36 --stats --cache-dir " +
                              quote((cacheDir.empty() ? cache : cacheDir).string()) +
                              " --imagery " + quote(imagery) + " -o " + quote(out.string()),
                          "", wrapper);
    }
};

/// The imagery caches in `dir` (*.timagery).
std::vector<fs::path> imageryCaches(const fs::path& dir) {
    std::vector<fs::path> out;
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(dir, ec))
        if (e.path().extension() == ".timagery") out.push_back(e.path());
    return out;
}

bool hasImageryTemp(const fs::path& dir) {
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(dir, ec))
        if (e.path().filename().string().find(".timagery.tmp.") != std::string::npos) return true;
    return false;
}

/// The imagery's cache line of --stats: "cache written", "cache hit" or "cache none".
void requireImageryCache(const CommandResult& r, const std::string& state) {
    INFO(r.output);
    REQUIRE(r.exitCode == 0);
    REQUIRE(countOf(r.output, "terracast: error:") == 0);
    REQUIRE(r.output.find("image.tif: bands 1,2,3") != std::string::npos);
    REQUIRE(r.output.find(", cache " + state + "\n") != std::string::npos);
}

void requireSameImage(const fs::path& a, const fs::path& b) {
    const Image8 x = readImage8(a.string()), y = readImage8(b.string());
    REQUIRE(x.width == y.width);
    REQUIRE(x.height == y.height);
    REQUIRE(x.pixels == y.pixels);
}

}  // namespace

TEST_CASE(
    "hostile imagery cache: a file size limit while it is written means memory, the same "
    "image",
    "[cli][hostile][imagery]") {
    Scene s;
    const fs::path reference = s.dir.path() / "reference.png";
    requireImageryCache(s.render(reference, "", s.dir.path() / "other"), "written");

    // 100 blocks of 512 bytes: the DEM's cache and the image fit, the imagery's does not.
    const fs::path limited = s.dir.path() / "limited.png";
    const auto r = s.render(limited, ulimit("-f 100"));
    requireImageryCache(r, "none");
    CHECK(r.output.find("cannot write imagery cache") != std::string::npos);
    CHECK(r.output.find("File too large") != std::string::npos);
    CHECK(imageryCaches(s.cache).empty());
    CHECK_FALSE(hasTempFiles(s.cache));
    requireSameImage(limited, reference);

    // Without the limit it is written, then mapped: the same image each time.
    const fs::path again = s.dir.path() / "again.png";
    requireImageryCache(s.render(again), "written");
    requireSameImage(again, reference);
    requireImageryCache(s.render(again), "hit");
    requireSameImage(again, reference);
    CHECK_FALSE(hasTempFiles(s.cache));
}

TEST_CASE("hostile imagery cache: a full disk while it is written means memory, the same image",
          "[cli][hostile][imagery]") {
    Scene s;
    const fs::path reference = s.dir.path() / "reference.png";
    requireImageryCache(s.render(reference, "", s.dir.path() / "other"), "written");
    // A 100 MB tmpfs in a mount namespace of its own: the DEM's cache is built there
    // (it wants 64 MB free), then a filler takes the rest, then the imagery comes.
    const fs::path full = s.dir.path() / "full";
    fs::create_directories(full);
    const fs::path out = s.dir.path() / "full.png";
    const std::string bin = terracastBinary();
    const std::string cache = quote((full / "cache").string());
    std::ofstream(s.dir.file("full.sh"))
        << "set -u; mount -t tmpfs -o size=100m none " << quote(full.string()) << " || exit 77\n"
        << "'" << bin << "' info " << quote(s.dem) << " --cache-dir " << cache << " > /dev/null\n"
        << "dd if=/dev/zero of=" << quote((full / "filler").string())
        << " bs=1M count=200 2> /dev/null\n"
        << "'" << bin << "' render " << quote(s.dem) << " --size 64x36 --stats --cache-dir "
        << cache << " --imagery " << quote(s.imagery) << " -o " << quote(out.string())
        << " 2>&1; echo \"rc=$? left=$(ls -A " << cache
        << " | sed 's/^[0-9a-f]*//' | tr '\\n' ' ')\"\n";
    const auto r = runScript(s.dir.file("full.sh"), "unshare -m");
    INFO(r.output);
    if (r.exitCode == 77) {
        WARN("SKIPPED: cannot mount a tmpfs in a private mount namespace here");
        return;
    }
    REQUIRE(r.exitCode == 0);
    CHECK(r.output.find("cannot write imagery cache") != std::string::npos);
    CHECK(r.output.find("No space left on device") != std::string::npos);
    CHECK(r.output.find(", cache none\n") != std::string::npos);
    CHECK(r.output.find("rc=0 left=.tcache \n") != std::string::npos);  // no imagery, no temp
    requireSameImage(out, reference);
}

TEST_CASE(
    "hostile imagery cache: a build killed with SIGKILL mid-write is rebuilt, its temporary "
    "goes",
    "[cli][hostile][imagery]") {
    Scene s;
    const fs::path reference = s.dir.path() / "reference.png";
    requireImageryCache(s.render(reference, "", s.dir.path() / "other"), "written");
    REQUIRE(
        runBounded("info " + quote(s.dem) + " --cache-dir " + quote(s.cache.string())).exitCode ==
        0);  // the DEM's cache is there: only the imagery is written

    const fs::path out = s.dir.path() / "out.png";
    const pid_t child = spawn({"render", s.dem, "--size", "64x36", "--cache-dir", s.cache.string(),
                               "--imagery", s.imagery, "-o", out.string()},
                              s.dir.file("log.txt"));
    const bool sawTemp = pollFor([&] { return hasImageryTemp(s.cache); });
    ::kill(child, SIGKILL);
    // Rebuild while the killed builder is still a zombie (not reaped yet), as after
    // `kill -9` from a shell: its temporary must go all the same.
    siginfo_t killed{};
    ::waitid(P_PID, id_t(child), &killed, WEXITED | WNOWAIT);
    const auto r = s.render(out);
    const int status = waitFor(child);
    if (!sawTemp || !WIFSIGNALED(status))
        WARN("the builder finished before it could be killed; nothing to check");
    requireImageryCache(r, sawTemp ? "written" : "hit");
    CHECK_FALSE(hasTempFiles(s.cache));
    requireSameImage(out, reference);
    requireImageryCache(s.render(out), "hit");
    requireSameImage(out, reference);
}

TEST_CASE(
    "hostile imagery cache: stale and linked temporaries beside it are swept, links not "
    "followed",
    "[cli][hostile][imagery]") {
    Scene s;
    const fs::path out = s.dir.path() / "out.png";
    requireImageryCache(s.render(out), "written");
    const auto caches = imageryCaches(s.cache);
    REQUIRE(caches.size() == 1);
    const fs::path cache = caches.front();
    fs::remove(cache);
    const fs::path killed = cache.string() + ".tmp.otherhost.4242.0123456789abcdef";
    std::ofstream(killed) << "left by a builder killed with -9";
    const fs::path victim = s.dir.path() / "victim";
    std::ofstream(victim) << "secret";
    const fs::path link = cache.string() + ".tmp.host.1.fedcba9876543210";
    fs::create_symlink(victim, link);

    requireImageryCache(s.render(out), "written");
    CHECK_FALSE(fs::exists(killed));
    CHECK_FALSE(fs::exists(fs::symlink_status(link)));
    CHECK(fileText(victim.string()) == "secret");
    CHECK_FALSE(hasTempFiles(s.cache));
    requireImageryCache(s.render(out), "hit");
}

TEST_CASE("hostile imagery cache: a damaged cache is found and rebuilt, never shown",
          "[cli][hostile][imagery]") {
    Scene s;
    const fs::path reference = s.dir.path() / "reference.png";
    requireImageryCache(s.render(reference), "written");
    const auto caches = imageryCaches(s.cache);
    REQUIRE(caches.size() == 1);
    const fs::path cache = caches.front();
    const auto good = fileBytes(cache.string());
    fs::path demCache;
    for (const auto& e : fs::directory_iterator(s.cache))
        if (e.path().extension() == ".tcache") demCache = e.path();
    REQUIRE(!demCache.empty());
    std::mt19937 rng(17);
    for (int trial = 0; trial < 6; ++trial) {
        INFO("trial " << trial);
        auto bytes = good;
        if (trial == 0) bytes.resize(bytes.size() / 2);
        if (trial == 1) bytes.resize(10);
        if (trial == 2) bytes = fileBytes(demCache.string());  // another cache's bytes
        if (trial == 3) bytes[100] ^= 0x20;                    // the header (its fingerprint)
        if (trial >= 4)                                        // random bytes in the pixels
            for (int k = 0; k < 16; ++k) {
                const std::size_t at = 4096 + std::size_t(rng()) % (bytes.size() - 8192);
                bytes[at] = std::uint8_t(bytes[at] ^ (1u << (rng() % 8)));
            }
        writeBytes(cache.string(), bytes);
        const fs::path out = s.dir.path() / "out.png";
        requireImageryCache(s.render(out), "written");
        requireSameImage(out, reference);
        CHECK(fileBytes(cache.string()) == good);
    }
    CHECK_FALSE(hasTempFiles(s.cache));
}

TEST_CASE("hostile imagery cache: two renders build it (and the DEM's) at once, both succeed",
          "[cli][hostile][imagery]") {
    // The last rename wins; the first builder's mapping of the file it replaced stays
    // intact (only unlinked), so neither render reports a changed cache.
    Scene s;
    const std::string one = "'" + terracastBinary() + "' render " + quote(s.dem) +
                            " --size 64x36 --cache-dir " + quote(s.cache.string()) + " --imagery " +
                            quote(s.imagery) + " -o ";
    auto run = [&](const std::string& name) {
        return "(" + one + s.dir.file(name + ".png") + " > " + s.dir.file(name + ".log") +
               " 2>&1; echo $? >> " + s.dir.file(name + ".log") + ")";
    };
    const std::string both = "timeout -k 5 " + std::to_string(kTimeLimitSeconds) + " bash -c " +
                             quote(run("a") + " & " + run("b") + " & wait");
    REQUIRE(std::system(both.c_str()) == 0);
    for (const char* name : {"a", "b"}) {
        const std::string log = fileText(s.dir.file(std::string(name) + ".log"));
        INFO(name << ": " << log);
        REQUIRE(log.size() >= 2);
        REQUIRE(log.compare(log.size() - 2, 2, "0\n") == 0);  // exit code 0
        CHECK(countOf(log, "terracast: warning:") == 0);
    }
    requireSameImage(s.dir.path() / "a.png", s.dir.path() / "b.png");
    CHECK(imageryCaches(s.cache).size() == 1);
    CHECK_FALSE(hasTempFiles(s.cache));
    const auto info =
        runBounded("info --json " + quote(s.dem) + " --cache-dir " + quote(s.cache.string()));
    CHECK(info.output.find("\"cache_hit\": true") != std::string::npos);
    const fs::path out = s.dir.path() / "out.png";
    requireImageryCache(s.render(out), "hit");
    requireSameImage(out, s.dir.path() / "a.png");
}
