// How a dataset's inputs are given, through the real binary: directories, quoted
// globs and --file-list name the same dataset as the files listed; far-apart files
// are refused before anything is cached; GDAL virtual paths (/vsizip/, /vsicurl/
// from a local nginx) are sources like files, cached and made stale as files are.

#include <arpa/inet.h>
#include <netinet/in.h>
#include <signal.h>
#include <spawn.h>
#include <sys/socket.h>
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

#include <nlohmann/json.hpp>

#include <catch2/catch.hpp>

#include <io/IoTestSupport.h>
#include <terracast/io/Dataset.h>
#include <terracast/io/Mosaic.h>

#include "HostileSupport.h"

extern char** environ;

using namespace terracast;
using namespace terracast::test;
using Json = nlohmann::json;
namespace fs = std::filesystem;

namespace {

/// The JSON `info --json` printed (warnings go to stderr, before it).
Json infoJson(const CommandResult& r) {
    INFO(r.output);
    REQUIRE(r.exitCode == 0);
    const auto a = r.output.find('{'), b = r.output.rfind('}');
    REQUIRE(a != std::string::npos);
    return Json::parse(r.output.substr(a, b - a + 1));
}

/// What makes two `info --json` answers the same dataset: grid, georeference,
/// heights, and the cache (named after the sources' canonical paths).
void requireSameDataset(const Json& a, const Json& b) {
    for (const char* key : {"width", "height", "geotransform", "epsg", "min_height", "max_height",
                            "nodata_fraction", "cache"}) {
        INFO(key);
        CHECK(a[key] == b[key]);
    }
}

/// The regular files in `dir` and below it.
std::vector<std::string> filesIn(const fs::path& dir) {
    std::vector<std::string> files;
    std::error_code ec;
    for (const auto& e : fs::recursive_directory_iterator(dir, ec))
        if (e.is_regular_file()) files.push_back(e.path().string());
    return files;
}

const char* const kAlps[] = {"N43E007", "N44E006", "N44E007", "N44E008", "N45E006", "N45E007"};

/// nginx serving `root` on 127.0.0.1 (a free port, tried at random), in the
/// foreground as one process that the destructor ends. `ok()` is false, after a loud
/// SKIPPED, where nginx is not installed (scripts/setup installs it).
class LocalWebServer {
  public:
    LocalWebServer(const TempDir& dir, const fs::path& root) {
        const std::string nginx = fs::exists("/usr/sbin/nginx") ? "/usr/sbin/nginx" : "nginx";
        if (std::system(("command -v " + nginx + " >/dev/null 2>&1").c_str()) != 0) {
            ++skippedDataCount();
            WARN("SKIPPED: nginx is not installed (scripts/setup installs it): no /vsicurl/ test");
            std::fprintf(stderr, "SKIPPED: nginx is not installed: no /vsicurl/ test\n");
            return;
        }
        std::mt19937 random(std::random_device{}());
        for (int attempt = 0; attempt < 20 && !_pid; ++attempt) {
            const int port = 20000 + int(random() % 40000);
            const std::string conf = dir.file("nginx-" + std::to_string(port) + ".conf");
            std::ofstream(conf) << "daemon off; master_process off; worker_processes 1;\n"
                                << "pid " << dir.file("nginx.pid") << ";\n"
                                << "error_log " << dir.file("nginx-error.log") << ";\n"
                                << "events {}\n"
                                << "http { access_log " << dir.file("nginx-access.log") << ";\n"
                                << "  client_body_temp_path " << dir.file("nginx-body") << ";\n"
                                << "  server { listen 127.0.0.1:" << port << "; root "
                                << root.string() << "; } }\n";
            const std::string prefix = dir.path().string();
            std::vector<std::string> args = {
                nginx, "-p", prefix, "-c", conf, "-e", dir.file("nginx-error.log")};
            std::vector<char*> argv;
            for (auto& a : args) argv.push_back(a.data());
            argv.push_back(nullptr);
            pid_t pid = 0;
            if (posix_spawnp(&pid, nginx.c_str(), nullptr, nullptr, argv.data(), environ) != 0)
                continue;
            if (waitUntilListening(pid, port)) {
                _pid = pid;
                _port = port;
            } else {
                ::kill(pid, SIGKILL);
                ::waitpid(pid, nullptr, 0);
            }
        }
        REQUIRE(_pid);
    }
    ~LocalWebServer() {
        if (!_pid) return;
        ::kill(_pid, SIGTERM);
        ::waitpid(_pid, nullptr, 0);
    }
    LocalWebServer(const LocalWebServer&) = delete;
    LocalWebServer& operator=(const LocalWebServer&) = delete;

    bool ok() const { return _pid != 0; }
    /// GDAL's name of the file `name` under the root.
    std::string vsicurl(const std::string& name) const {
        std::string path = "/vsicurl/http://127.0.0.1:";
        path += std::to_string(_port);
        path += "/";
        path += name;
        return path;
    }

  private:
    /// True once `port` accepts a connection; false when nginx exits (a port taken)
    /// or after 10 s.
    static bool waitUntilListening(pid_t pid, int port) {
        for (int k = 0; k < 200; ++k) {
            if (::waitpid(pid, nullptr, WNOHANG) == pid) return false;
            const int s = ::socket(AF_INET, SOCK_STREAM, 0);
            sockaddr_in address{};
            address.sin_family = AF_INET;
            address.sin_port = htons(std::uint16_t(port));
            address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
            const bool connected =
                ::connect(s, reinterpret_cast<sockaddr*>(&address), sizeof address) == 0;
            ::close(s);
            if (connected) return true;
            std::this_thread::sleep_for(std::chrono::milliseconds(50));
        }
        return false;
    }
    pid_t _pid = 0;
    int _port = 0;
};

}  // namespace

TEST_CASE("inputs: --file-list, a directory and a quoted glob give the dataset the files give",
          "[cli][inputs][realdata]") {
    std::vector<std::string> files;
    for (const char* name : kAlps) {
        files.push_back(dataFile(std::string("hgt/alps/") + name + ".hgt"));
        if (files.back().empty()) return;
    }
    const fs::path alps = fs::path(files.front()).parent_path();
    TempDir dir;
    const std::string info = "info --json --cache-dir " + quote(dir.file("cache")) + " ";
    std::string listed;
    for (const auto& f : files) listed += quote(f) + " ";
    const Json byFiles = infoJson(runBounded(info + listed));
    CHECK(byFiles["sources"] == Json(files));
    CHECK(byFiles["width"] == 3601);

    SECTION("a directory") {
        const Json j = infoJson(runBounded(info + quote(alps.string())));
        requireSameDataset(j, byFiles);
        CHECK(j["sources"] == Json(files));
        CHECK(j["cache_hit"] == true);
    }
    SECTION("a quoted glob") {
        const Json j = infoJson(runBounded(info + quote((alps / "N4*.hgt").string())));
        requireSameDataset(j, byFiles);
        CHECK(j["sources"] == Json(files));
    }
    SECTION("a file list, relative to its own directory") {
        fs::create_symlink(alps, dir.path() / "alps");
        std::ofstream list(dir.file("tiles.txt"));
        list << "# the Alps, one tile per line\n";
        for (const char* name : kAlps) list << "alps/" << name << ".hgt\n\n";
        list.close();
        // Run from elsewhere: the list's paths do not depend on the working directory.
        const Json j =
            infoJson(runBounded(info + "--file-list " + quote(dir.file("tiles.txt")), "cd / &&"));
        requireSameDataset(j, byFiles);
        REQUIRE(j["sources"].size() == 6);
        CHECK(j["sources"][0] == (dir.path() / "alps/N43E007.hgt").string());
    }
    SECTION("the six tiles of a 3 x 3 block are a legitimate mosaic: no warning") {
        const auto r = runBounded(info + listed);
        INFO(r.output);
        CHECK(r.exitCode == 0);
        CHECK(r.output.find("warning") == std::string::npos);
    }
}

TEST_CASE("inputs: no inputs, an empty directory, an unmatched glob or a bad list fail clearly",
          "[cli][inputs]") {
    TempDir dir;
    fs::create_directories(dir.path() / "empty");
    std::ofstream(dir.file("comments.txt")) << "# nothing yet\n";
    const std::string cache = " --cache-dir " + quote(dir.file("cache"));
    struct Case {
        std::string args, message;
    };
    const Case cases[] = {
        {"", "no DEM files given: name them, a directory of them, or --file-list FILE"},
        {quote(dir.file("empty")), dir.file("empty") + ": is a directory that holds no raster"},
        {quote(dir.file("tiles/*.hgt")), dir.file("tiles/*.hgt") + ": no file matches it"},
        {"--file-list " + quote(dir.file("none.txt")), dir.file("none.txt") + ": no such file"},
        {"--file-list " + quote(dir.file("comments.txt")),
         dir.file("comments.txt") + ": names no files"},
    };
    for (const Case& c : cases) {
        const auto r = runBounded("info " + c.args + cache);
        INFO(c.args << "\n" << r.output);
        CHECK(r.exitCode == 1);
        CHECK(countOf(r.output, "terracast: error: " + c.message) == 1);
    }
    // Every other command that opens a DEM (with the options it requires besides)
    // takes the inputs the same way: one DatasetOptions.
    const std::string out = " -o " + quote(dir.file("out.tif"));
    const std::string commands[] = {
        "bench",          "render" + out,     "ortho" + out,
        "viewshed" + out, "pick --pixel 1,1", "los --from 0,0 --to 1,1"};
    for (const std::string& command : commands) {
        const auto r = runBounded(command + " " + cases[4].args + cache);
        INFO(command << "\n" << r.output);
        CHECK(r.exitCode == 1);
        CHECK(countOf(r.output, "terracast: error: " + cases[4].message) == 1);
    }
    CHECK(filesIn(dir.file("cache")).empty());
    CHECK_FALSE(fs::exists(dir.file("out.tif")));
}

TEST_CASE("inputs: far-apart files are refused before any cache is written",
          "[cli][inputs][realdata]") {
    const std::string alps = dataFile("hgt/alps/N45E006.hgt");
    const std::string hood = dataFile("dem/projected/lf_elev_220_mt_hood_utm.tif");
    if (alps.empty() || hood.empty()) return;
    TempDir dir;
    const std::string cache = dir.file("cache");
    // 128 degrees apart: a 154669 x 1201 mosaic, 99 % of it outside both files.
    const auto r =
        runBounded("info --cache-dir " + quote(cache) + " " + quote(alps) + " " + quote(hood));
    INFO(r.output);
    CHECK(r.exitCode == 1);
    CHECK(countOf(r.output, "terracast: error:") == 1);
    CHECK(r.output.find("the files cover only 0.") != std::string::npos);
    CHECK(r.output.find("of its 154669 x 1201 samples would be empty (the limit is 90 %)") !=
          std::string::npos);
    CHECK(r.output.find(alps + ": lon 5.9996..7.0004, lat 44.9996..46.0004") != std::string::npos);
    CHECK(r.output.find(hood + ": lon -121.8") != std::string::npos);
    CHECK(r.output.find("run terracast once per group of neighbouring files") != std::string::npos);
    CHECK(filesIn(cache).empty());
}

TEST_CASE("inputs: a mosaic less than half covered warns with the files' extents, cached too",
          "[cli][inputs][realdata]") {
    // N43E007 and N45E006: two tiles of a 2 x 3 degree box, a third of it covered.
    const std::string south = dataFile("hgt/alps/N43E007.hgt");
    const std::string north = dataFile("hgt/alps/N45E006.hgt");
    if (south.empty() || north.empty()) return;
    TempDir dir;
    const std::string args =
        "info --cache-dir " + quote(dir.file("cache")) + " " + quote(south) + " " + quote(north);
    for (const char* run : {"built", "mapped"}) {
        const auto r = runBounded(args);
        INFO(run << "\n" << r.output);
        REQUIRE(r.exitCode == 0);
        CHECK(r.output.find(std::string("cache ")) != std::string::npos);
        CHECK(r.output.find(std::string("(") + run + ")") != std::string::npos);
        CHECK(countOf(r.output, "terracast: warning: ") == 1);
        CHECK(r.output.find("the files cover only 33.") != std::string::npos);
        CHECK(r.output.find(south + ": lon 6.9996..8.0004, lat 42.9996..44.0004; " + north +
                            ": lon 5.9996..7.0004, lat 44.9996..46.0004") != std::string::npos);
    }
}

TEST_CASE("inputs: the coverage check on generated tiles, and --allow-sparse-mosaic",
          "[cli][inputs]") {
    TempDir dir;
    // One-degree tiles of 10 x 10 cells along a row, placed by their western edge.
    auto tile = [&](const std::string& name, double lon) {
        const double gt[6] = {lon, 0.1, 0, 10, 0, -0.1};
        writeGeoTiff(dir.file(name), 10, 10, std::vector<float>(100, 5.0f), 4326, gt);
        return dir.file(name);
    };
    const std::string a = tile("a.tif", 0), b = tile("b.tif", 1), c = tile("c.tif", 4),
                      d = tile("d.tif", 30);
    SECTION("side by side: no note") {
        auto m = io::openMosaic({a, b});
        REQUIRE(m);
        CHECK(m->notes.empty());
    }
    SECTION("two of five tiles' width (40 %): a note") {
        auto m = io::openMosaic({a, c});
        REQUIRE(m);
        REQUIRE(m->notes.size() == 1);
        CHECK_THAT(m->notes[0],
                   Catch::Contains("the files cover only 40.0 % of the mosaic's extent"));
        CHECK_THAT(m->notes[0], Catch::Contains(a + ": lon 0.0000..1.0000, lat 9.0000..10.0000; " +
                                                c + ": lon 4.0000..5.0000"));
    }
    SECTION("two of 31 tiles' width (6.5 %): an error, or a note when allowed") {
        auto refused = io::openMosaic({a, d});
        REQUIRE_FALSE(refused);
        CHECK_THAT(refused.error(), Catch::Contains("cover only 6.5 %"));
        CHECK_THAT(refused.error(), Catch::Contains("--allow-sparse-mosaic"));
        auto allowed = io::openMosaic({a, d}, {true});
        REQUIRE(allowed);
        REQUIRE(allowed->notes.size() == 1);
        CHECK_THAT(allowed->notes[0], Catch::Contains("cover only 6.5 %"));
        Warnings warnings;
        io::OpenOptions options;
        options.useCache = false;
        options.showProgress = false;
        options.warn = warnings.sink();
        options.allowSparseMosaic = true;
        auto ds = io::Dataset::open({a, d}, options);
        REQUIRE(ds);
        CHECK(warnings.contains("cover only 6.5 %"));
    }
    SECTION("through the command line") {
        const std::string both = " --no-cache " + quote(a) + " " + quote(d);
        const auto refused = runBounded("info" + both);
        INFO(refused.output);
        CHECK(refused.exitCode == 1);
        CHECK(countOf(refused.output, "terracast: error: " + a +
                                          " (mosaic of 2 files): the "
                                          "files cover only 6.5 %") == 1);
        const auto allowed = runBounded("info --allow-sparse-mosaic" + both);
        INFO(allowed.output);
        CHECK(allowed.exitCode == 0);
        CHECK(countOf(allowed.output, "terracast: warning: " + a +
                                          " (mosaic of 2 files): the "
                                          "files cover only 6.5 %") == 1);
        CHECK(allowed.output.find("size         310 x 10 samples") != std::string::npos);
    }
    SECTION("many tiles list the first eight extents") {
        std::vector<std::string> many;
        for (int k = 0; k < 10; ++k) {
            char name[16];
            std::snprintf(name, sizeof name, "t%d.tif", k);
            many.push_back(tile(name, 3.0 * k));
        }
        auto m = io::openMosaic(many);
        REQUIRE(m);  // 10 of 28 tiles' width: 36 %
        REQUIRE(m->notes.size() == 1);
        CHECK_THAT(m->notes[0], Catch::Contains(many[7] + ": lon"));
        CHECK_THAT(m->notes[0], !Catch::Contains(many[8] + ": lon"));
        CHECK_THAT(m->notes[0], Catch::EndsWith("; and 2 more files"));
    }
}

TEST_CASE("inputs: a /vsizip/ member renders, caches, goes stale and names what is missing",
          "[cli][inputs][realdata]") {
    TempDir dir;
    const auto tile = copyZippedTile(dir);
    if (!tile) return;
    const fs::path& zip = tile->zip;
    const std::string& member = tile->member;
    const std::string cache = " --cache-dir " + quote(dir.file("cache"));

    const Json built = infoJson(runBounded("info --json" + cache + " " + quote(member)));
    CHECK(built["width"] == 1201);
    CHECK(built["cache_hit"] == false);
    REQUIRE(built["cache"].is_string());
    const Json plain = infoJson(runBounded("info --json --no-cache " + quote(zip.string())));
    CHECK(built["min_height"] == plain["min_height"]);
    CHECK(built["max_height"] == plain["max_height"]);
    // A relative path from the archive's directory is the same source, the same cache.
    const Json relative =
        infoJson(runBounded("info --json" + cache + " /vsizip/tiles.zip/N00E011.hgt",
                            "cd " + quote(dir.path().string()) + " &&"));
    CHECK(relative["cache"] == built["cache"]);
    CHECK(relative["cache_hit"] == true);

    // Imagery goes through the same check: the tile draped over itself, grey.
    const std::string png = dir.file("tile.png");
    for (const char* imageryCache : {"cache written", "cache hit"}) {
        const auto r = runBounded("render" + cache + " " + quote(member) + " --imagery " +
                                  quote(member) + " --stats --size 96x54 -o " + quote(png));
        requireRendered(r, png);
        CHECK(countOf(r.output, "imagery " + member + ": bands 1,") == 1);
        CHECK(countOf(r.output, imageryCache) == 1);
    }
    // The archive rewritten (same bytes, new times): the cache is stale and rebuilt.
    const std::string bytes = fileText(zip);
    std::ofstream(zip, std::ios::binary | std::ios::trunc) << bytes;
    CHECK(infoJson(runBounded("info --json" + cache + " " + quote(member)))["cache_hit"] == false);

    const std::string absent = "/vsizip/" + zip.string() + "/N00E012.hgt";
    const auto r = runBounded("info" + cache + " " + quote(absent));
    INFO(r.output);
    CHECK(r.exitCode == 1);
    CHECK(countOf(r.output, "terracast: error: " + absent + ": no such file") == 1);
}

TEST_CASE("inputs: /vsicurl/ sources from a local web server, made stale by their ETag",
          "[cli][inputs][realdata]") {
    const std::string hgt = dataFile("hgt/gabon/N00E010.hgt");
    const std::string zipped = dataFile("hgt/gabon/N00E011.hgt.zip");
    if (hgt.empty() || zipped.empty()) return;
    TempDir dir;
    const fs::path www = dir.path() / "www";
    fs::create_directories(www);
    fs::copy_file(hgt, www / "N00E010.hgt");
    fs::copy_file(zipped, www / "N00E011.hgt.zip");
    LocalWebServer server(dir, www);
    if (!server.ok()) return;
    // No proxy for the local server, and no directory listing asked of it.
    const std::string env =
        "NO_PROXY=127.0.0.1 no_proxy=127.0.0.1 "
        "GDAL_DISABLE_READDIR_ON_OPEN=EMPTY_DIR";
    const std::string cache = " --cache-dir " + quote(dir.file("cache"));
    const std::string url = server.vsicurl("N00E010.hgt");

    const Json built = infoJson(runBounded("info --json" + cache + " " + quote(url), env));
    CHECK(built["width"] == 1201);
    CHECK(built["cache_hit"] == false);
    const Json local = infoJson(runBounded("info --json --no-cache " + quote(hgt)));
    CHECK(built["min_height"] == local["min_height"]);
    CHECK(built["max_height"] == local["max_height"]);
    CHECK(infoJson(runBounded("info --json" + cache + " " + quote(url), env))["cache_hit"] == true);
    // The file changed on the server (nginx's ETag is its mtime and size): stale.
    fs::last_write_time(www / "N00E010.hgt",
                        fs::last_write_time(www / "N00E010.hgt") - std::chrono::hours(24));
    CHECK(infoJson(runBounded("info --json" + cache + " " + quote(url), env))["cache_hit"] ==
          false);

    SECTION("a zipped tile over HTTP, beside the plain one") {
        const Json both = infoJson(runBounded("info --json" + cache + " " + quote(url) + " " +
                                                  quote(server.vsicurl("N00E011.hgt.zip")),
                                              env));
        CHECK(both["width"] == 2401);
    }
    SECTION("a missing URL is no such file") {
        const std::string missing = server.vsicurl("N00E012.hgt");
        const auto r = runBounded("info" + cache + " " + quote(missing), env);
        INFO(r.output);
        CHECK(r.exitCode == 1);
        CHECK(countOf(r.output, "terracast: error: " + missing + ": no such file") == 1);
    }
}
