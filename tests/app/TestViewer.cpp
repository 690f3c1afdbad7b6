// terracast view, driven by --script under Xvfb: the controls move the camera as
// they should, clicks measure what `terracast pick` and GeographicLib say, the
// camera stays above the terrain, screenshots show something, labels and the
// observer's eye are render's.
#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include <GeographicLib/Geodesic.hpp>
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <terracast/core/GeoCoordinates.h>
#include <terracast/io/Dataset.h>

#include "CliSupport.h"
#include "ImageSupport.h"
#include "RasterSupport.h"
#include "RidgeSupport.h"
#include "io/IoTestSupport.h"

using namespace terracast;
using namespace terracast::test;
using Json = nlohmann::json;

namespace {

/// True when Xvfb is installed; otherwise false after a loud SKIPPED (ctest then
/// lists the case as skipped).
bool haveXvfb() {
    if (std::system("command -v Xvfb >/dev/null 2>&1") == 0) return true;
    ++skippedDataCount();
    WARN("SKIPPED: Xvfb is not installed (scripts/setup installs xvfb)");
    std::fprintf(stderr, "SKIPPED: Xvfb is not installed\n");
    return false;
}

/// Runs `terracast view DEM --script SCRIPT` (script text given) on a private Xvfb
/// server. Xvfb picks a free display itself (-displayfd), so parallel ctest
/// processes never race for one. The display file is removed before each start:
/// a second call in the same directory would otherwise read the number of the
/// previous, killed server before the new one has truncated the file.
CommandResult runViewer(const TempDir& dir, const std::string& dem, const std::string& script,
                        const std::string& extra = "", const std::string& wrapper = "") {
    const std::string path = dir.file("view.script");
    std::ofstream(path) << script;
    const std::string display = dir.file("display");
    const std::string cmd =
        "rm -f " + quote(display) +
        "; Xvfb -displayfd 3 -screen 0 1600x1200x24 -nolisten tcp 3>" + quote(display) +
        " >/dev/null 2>&1 & x=$!; "
        "for i in $(seq 100); do [ -s " +
        quote(display) +
        " ] && break; sleep 0.1; done; "
        "DISPLAY=:$(cat " +
        quote(display) + ") timeout 300 " + wrapper + " '" + terracastBinary() + "' view " +
        quote(dem) + " --cache-dir " + quote(dir.file("cache")) + " --script " + quote(path) + " " +
        extra + " 2>&1; rc=$?; kill $x; wait $x 2>/dev/null; exit $rc";
    const std::string runner = dir.file("run.sh");
    std::ofstream(runner) << cmd << "\n";
    CommandResult r;
    FILE* pipe = popen(("sh " + quote(runner)).c_str(), "r");
    REQUIRE(pipe);
    char buf[4096];
    while (std::fgets(buf, sizeof buf, pipe)) r.output += buf;
    const int status = pclose(pipe);
    r.exitCode = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    return r;
}

Json readJson(const std::string& path) {
    std::ifstream f(path);
    REQUIRE(f);
    return Json::parse(f);
}

/// `terracast pick` of one pixel with a camera file: its JSON object.
Json pick(const std::string& dem, const TempDir& dir, const std::string& cameraFile, int x, int y) {
    const auto r = runTerracast("pick " + quote(dem) + " --cache-dir " + quote(dir.file("cache")) +
                                " --camera-file " + quote(cameraFile) + " --pixel " +
                                std::to_string(x) + "," + std::to_string(y));
    INFO(r.output);
    REQUIRE(r.exitCode == 0);
    const Json j = Json::parse(r.output.substr(r.output.find('[')));
    REQUIRE(j.size() == 1);
    return j[0];
}

double geodesic(const Json& a, const Json& b) {
    double s12 = 0;
    GeographicLib::Geodesic::WGS84().Inverse(a["lat"].get<double>(), a["lon"].get<double>(),
                                             b["lat"].get<double>(), b["lon"].get<double>(), s12);
    return s12;
}

io::Dataset openDataset(const std::string& dem, const TempDir& dir) {
    io::OpenOptions options;
    options.cacheDir = dir.file("cache");
    options.showProgress = false;
    auto d = io::Dataset::open({dem}, options);
    REQUIRE(d);
    return std::move(d).value();
}

}  // namespace

TEST_CASE(
    "viewer: clicks measure what pick, the DEM and GeographicLib say, orbit and zoom keep "
    "their point",
    "[cli][viewer]") {
    if (!haveXvfb()) return;
    TempDir dir;
    const std::string dem = samplePath();
    const auto f = [&](const char* name) { return dir.file(name); };
    std::ostringstream script;
    script << "size 960 540\n"
           << "wait-refined\n"
           << "save-camera " << f("cam0.json") << "\n"
           << "click 400 300\n"
           << "click 640 380\n"
           << "save-measurements " << f("measure.json") << "\n"
           << "save-profile " << f("profile.csv") << "\n"
           << "drag left 480 270 576 270 8   # 96 px of 960: -18 degrees of heading\n"
           << "wait-refined\n"
           << "save-camera " << f("cam1.json") << "\n"
           << "scroll 520 300 3\n"
           << "wait-refined\n"
           << "save-camera " << f("cam2.json") << "\n"
           << "screenshot " << f("shot.png") << "\n";
    // Straight rays: the controls turn and move the camera rigidly, so a point keeps
    // its place exactly only for straight lines of sight (a refracted one moves with
    // its bend, a few metres at these 20 km).
    const auto r = runViewer(dir, dem, script.str(), "--refraction 0");
    INFO(r.output);
    REQUIRE(r.exitCode == 0);

    SECTION("the clicked points are pick's, on the DEM, a GeographicLib geodesic apart") {
        const Json m = readJson(f("measure.json"));
        REQUIRE(m["points"].size() == 2);
        const io::Dataset dataset = openDataset(dem, dir);
        std::vector<Json> picked;
        for (const Json& p : m["points"]) {
            const int x = p["pixel"][0].get<int>(), y = p["pixel"][1].get<int>();
            const Json q = pick(dem, dir, f("cam0.json"), x, y);
            CHECK(p["lat"].get<double>() == q["lat"].get<double>());
            CHECK(p["lon"].get<double>() == q["lon"].get<double>());
            CHECK(p["elevation"].get<double>() == q["elevation"].get<double>());
            const auto h = dataset.heightAt(p["lon"].get<double>(), p["lat"].get<double>());
            REQUIRE(h);
            CHECK(p["elevation"].get<double>() == Approx(*h).margin(1e-6));
            // The readout's other forms name the same place.
            const auto fromMgrs = parseCoordinate(p["mgrs"].get<std::string>());
            REQUIRE(fromMgrs);
            CHECK(fromMgrs->latDeg == Approx(p["lat"].get<double>()).margin(2e-5));
            CHECK(fromMgrs->lonDeg == Approx(p["lon"].get<double>()).margin(2e-5));
            picked.push_back(q);
        }
        CHECK(m["points"][0]["pixel"] == Json::array({400, 300}));
        CHECK(m["points"][1]["pixel"] == Json::array({640, 380}));
        const double s = geodesic(picked[0], picked[1]);
        REQUIRE(m["segments"].size() == 1);
        CHECK(m["segments"][0]["geodesic_m"].get<double>() == Approx(s).margin(1e-6));
        CHECK(m["total_geodesic_m"].get<double>() == Approx(s).margin(1e-6));
        CHECK(m["segments"][0]["height_difference"].get<double>() ==
              Approx(picked[1]["elevation"].get<double>() - picked[0]["elevation"].get<double>())
                  .margin(1e-9));
        CHECK(m["segments"][0]["slant_m"].get<double>() >= s - 1.0);

        // The profile runs from the first point to the second along the DEM.
        std::ifstream csv(f("profile.csv"));
        std::string line;
        std::getline(csv, line);
        CHECK(line == "distance_m,lon,lat,x,y,elevation");
        std::vector<std::vector<double>> rows;
        while (std::getline(csv, line)) {
            std::vector<double> row;
            std::stringstream cells(line);
            for (std::string c; std::getline(cells, c, ',');) row.push_back(std::stod(c));
            REQUIRE(row.size() == 6);
            rows.push_back(row);
        }
        REQUIRE(rows.size() > 10);
        CHECK(rows.front()[0] == 0.0);
        CHECK(rows.front()[5] == Approx(picked[0]["elevation"].get<double>()).margin(1e-6));
        CHECK(rows.back()[5] == Approx(picked[1]["elevation"].get<double>()).margin(1e-6));
        CHECK(rows.back()[0] == Approx(s).epsilon(1e-4));
        for (std::size_t k = 1; k < rows.size(); ++k) CHECK(rows[k][0] > rows[k - 1][0]);
    }

    SECTION("orbit turns the heading and keeps the pivot under the press point") {
        const Json c0 = readJson(f("cam0.json")), c1 = readJson(f("cam1.json"));
        const double turn =
            std::fmod(c1["heading"].get<double>() - c0["heading"].get<double>() + 540.0, 360.0) -
            180.0;
        // The orbit turns about the map's vertical; true north turns a little with
        // the camera's move (UTM grid convergence, ~0.01 degree per km here).
        CHECK(turn == Approx(-18.0).margin(0.2));
        CHECK(c1["pitch"].get<double>() == Approx(c0["pitch"].get<double>()).margin(1e-6));
        const Json before = pick(dem, dir, f("cam0.json"), 480, 270);
        const Json after = pick(dem, dir, f("cam1.json"), 480, 270);
        CHECK(geodesic(before, after) < 0.5);
    }

    SECTION("zoom moves towards the point under the cursor, which stays there") {
        const Json before = pick(dem, dir, f("cam1.json"), 520, 300);
        const Json after = pick(dem, dir, f("cam2.json"), 520, 300);
        CHECK(geodesic(before, after) < 0.5);
        CHECK(after["distance"].get<double>() ==
              Approx(std::pow(0.8, 3) * before["distance"].get<double>()).epsilon(1e-4));
    }

    SECTION("the screenshot shows the terrain and the HUD") {
        const Image8 shot = readImage8(f("shot.png"));
        CHECK(shot.width == 960);
        CHECK(shot.height == 540);
        std::set<int> colours;
        for (int y = 0; y < shot.height; y += 3)
            for (int x = 0; x < shot.width; x += 3) {
                const unsigned char* p = shot.at(x, y);
                colours.insert(p[0] << 16 | p[1] << 8 | p[2]);
            }
        CHECK(colours.size() > 2000);
    }
}

TEST_CASE("viewer: a dive and zoom into the ground leave the camera above it", "[cli][viewer]") {
    if (!haveXvfb()) return;
    TempDir dir;
    const std::string dem = samplePath();
    const io::Dataset dataset = openDataset(dem, dir);
    const auto& e = dataset.info().extentLonLat;
    // 3 km above the middle of the DEM, looking north and down.
    char camera[128];
    std::snprintf(camera, sizeof camera, "--camera %.6f,%.6f,4000,0,-50", 0.5 * (e[1] + e[3]),
                  0.5 * (e[0] + e[2]));
    std::ostringstream script;
    script << "size 640 360\n";
    for (int k = 0; k < 15; ++k) script << "key Down\n";  // straight down (the limit)
    script << "hold W 5\n";                               // falls towards the ground
    for (int k = 0; k < 15; ++k) script << "key Up\n";    // 45 degrees down again
    script << "hold W 5\nhold Q 3\nscroll 320 180 60\nhold D 1\nhold Q 2\n"
           << "save-camera " << dir.file("dive.json") << "\n"
           << "export " << dir.file("dive.png") << "\n";
    const auto r = runViewer(dir, dem, script.str(), camera);
    INFO(r.output);
    REQUIRE(r.exitCode == 0);
    const Json c = readJson(dir.file("dive.json"));
    const auto ground = dataset.heightAt(c["lon"].get<double>(), c["lat"].get<double>());
    REQUIRE(ground);
    INFO("camera " << c["height"].get<double>() << " m over ground " << *ground << " m");
    CHECK(c["height"].get<double>() >= *ground + 1.9);
    CHECK(c["height"].get<double>() < *ground + 500.0);  // the dive did get close
    // The snapshot is what render --georef writes.
    CHECK(std::filesystem::exists(dir.file("dive.georef.tif")));
    CHECK(std::filesystem::exists(dir.file("dive.camera.json")));
    CHECK(readImage8(dir.file("dive.png")).width == 640);
}

TEST_CASE("viewer: fly-to goes to a typed coordinate, Home comes back", "[cli][viewer]") {
    if (!haveXvfb()) return;
    TempDir dir;
    const std::string dem = samplePath();
    const io::Dataset dataset = openDataset(dem, dir);
    const auto& e = dataset.info().extentLonLat;
    const double lat = e[1] + 0.3 * (e[3] - e[1]), lon = e[0] + 0.6 * (e[2] - e[0]);
    const CoordinateText target = formatCoordinate(lat, lon);
    std::ostringstream script;
    script << "size 640 360\nwait-refined\nsave-camera " << dir.file("home.json") << "\n"
           << "fly-to " << target.mgrs << "\nwait 4.5\nwait-refined\n"
           << "save-camera " << dir.file("there.json") << "\n"
           << "fly-to " << target.dms << "\nwait 4.5\n"
           << "save-camera " << dir.file("there-dms.json") << "\n"
           << "key Home\nwait-refined\nsave-camera " << dir.file("back.json") << "\n";
    const auto r = runViewer(dir, dem, script.str());
    INFO(r.output);
    REQUIRE(r.exitCode == 0);
    // The view centre looks at the target (pixel 320,180 is half a pixel off centre).
    const Json centre = pick(dem, dir, dir.file("there.json"), 320, 180);
    const Json want = {{"lat", lat}, {"lon", lon}};
    CHECK(geodesic(centre, want) < 0.01 * centre["distance"].get<double>());
    // The same place written as DMS.
    const Json dms = pick(dem, dir, dir.file("there-dms.json"), 320, 180);
    CHECK(geodesic(dms, want) < 0.01 * dms["distance"].get<double>());
    const Json home = readJson(dir.file("home.json")), back = readJson(dir.file("back.json"));
    for (const char* k : {"lat", "lon", "height", "heading", "pitch"})
        CHECK(back[k].get<double>() == home[k].get<double>());
}

TEST_CASE("viewer: bad scripts, bad coordinates and no display are one clear error",
          "[cli][viewer]") {
    TempDir dir;
    const std::string dem = samplePath();
    SECTION("a malformed line names the file and line, before any window opens") {
        const std::string path = dir.file("bad.script");
        std::ofstream(path) << "size 640 360\n# fine\ndrag up 1 2 3 4\n";
        const auto r = runTerracast("view " + quote(dem) + " --cache-dir " +
                                        quote(dir.file("cache")) + " --script " + quote(path),
                                    "DISPLAY=");
        INFO(r.output);
        CHECK(r.exitCode == 1);
        CHECK(r.output.find("bad.script:3: drag: expected left, right or middle") !=
              std::string::npos);
    }
    SECTION("a missing script") {
        const auto r =
            runTerracast("view " + quote(dem) + " --script " + quote(dir.file("none.script")));
        CHECK(r.exitCode == 1);
        CHECK(r.output.find("none.script: no such file") != std::string::npos);
    }
    SECTION("no display: says how to run headless") {
        const auto r =
            runTerracast("view " + quote(dem) + " --cache-dir " + quote(dir.file("cache")),
                         "DISPLAY= WAYLAND_DISPLAY=");
        INFO(r.output);
        CHECK(r.exitCode == 1);
        CHECK(r.output.find("xvfb-run") != std::string::npos);
        CHECK(std::count(r.output.begin(), r.output.end(), '\n') == 1);
    }
    SECTION("load-camera from a FIFO or a device: one error, no hang") {
        if (!haveXvfb()) {
            WARN("SKIPPED: no Xvfb, the viewer cannot run");
            return;
        }
        const std::string fifo = dir.file("cam.pipe");
        REQUIRE(::mkfifo(fifo.c_str(), 0644) == 0);
        for (const std::string& input : {fifo, std::string("/dev/zero")}) {
            const auto r = runViewer(dir, dem, "size 320 180\nload-camera " + input + "\n");
            INFO(r.output);
            CHECK(r.exitCode == 1);
            CHECK(r.output.find(input + ": is not a regular file") != std::string::npos);
        }
    }
    SECTION("save-camera past a file size limit: one error, no file, no temporary") {
        if (!haveXvfb()) {
            WARN("SKIPPED: no Xvfb, the viewer cannot run");
            return;
        }
        // The cache first, without the limit; the camera file (~1.7 kB with the CRS
        // WKT) does not fit in bash's one 1024-byte block.
        REQUIRE(runTerracast("info " + quote(dem) + " --cache-dir " + quote(dir.file("cache")))
                    .exitCode == 0);
        const std::string cam = dir.file("cam.json");
        const auto r = runViewer(dir, dem, "size 320 180\nsave-camera " + cam + "\n", "",
                                 "bash -c 'ulimit -f 1; exec \"$0\" \"$@\"'");
        INFO(r.output);
        CHECK(r.exitCode == 1);
        CHECK(r.output.find("cam.json: cannot write the camera file: File too large") !=
              std::string::npos);
        CHECK_FALSE(std::filesystem::exists(cam));
        for (const auto& e : std::filesystem::directory_iterator(dir.path()))
            CHECK(e.path().filename().string().find(".tmp.") == std::string::npos);
    }
    SECTION("a fly-to off the dataset, an export into a missing directory") {
        if (!haveXvfb()) return;
        for (const std::string& bad :
             {std::string("fly-to 10 10\n"), std::string("fly-to not a place\n"),
              "export " + dir.file("no/such/dir/x.png") + "\n"}) {
            const auto r = runViewer(dir, dem, "size 320 180\n" + bad);
            INFO(r.output);
            CHECK(r.exitCode == 1);
            CHECK(r.output.find("view.script:2: ") != std::string::npos);
            CHECK(!std::filesystem::exists(dir.file("no")));
        }
    }
}

TEST_CASE("viewer: the measure panel's line of sight is los's, and O tints what the last "
          "point sees",
          "[cli][viewer][viewshed]") {
    if (!haveXvfb()) return;
    TempDir dir;
    const std::string dem = samplePath();
    const auto f = [&](const char* name) { return dir.file(name); };
    std::ostringstream script;
    script << "size 640 360\n"
           << "wait-refined\n"
           << "click 200 220\n"
           << "click 450 160\n"
           << "save-measurements " << f("measure.json") << "\n"
           << "screenshot " << f("plain.png") << "\n"
           << "key o\n"
           << "wait-refined\n"
           << "screenshot " << f("observer.png") << "\n";
    const auto r = runViewer(dir, dem, script.str());
    INFO(r.output);
    REQUIRE(r.exitCode == 0);
    const Json m = readJson(f("measure.json"));
    REQUIRE(m["points"].size() == 2);
    REQUIRE(m.contains("line_of_sight"));
    const Json& a = m["points"][0];
    const Json& b = m["points"][1];
    char from[96], to[96];
    std::snprintf(from, sizeof from, "%.10f,%.10f,1.7", a["lat"].get<double>(),
                  a["lon"].get<double>());
    std::snprintf(to, sizeof to, "%.10f,%.10f,0", b["lat"].get<double>(), b["lon"].get<double>());
    const auto los = runTerracast("los " + quote(dem) + " --cache-dir " + quote(f("cache")) +
                                  " --json --from " + from + " --to " + to);
    INFO(los.output);
    REQUIRE(los.exitCode == 0);
    const Json l = Json::parse(los.output);
    CHECK(m["line_of_sight"]["visible"] == l["visible"]);
    CHECK(m["line_of_sight"]["clearance_m"].get<double>() ==
          Approx(l["clearance"].get<double>()).margin(0.05));
    // The overlay changes the picture.
    CHECK(readImage8(f("plain.png")).pixels != readImage8(f("observer.png")).pixels);
}

TEST_CASE("viewer: a snapshot shows the measured points and legs the window shows",
          "[cli][viewer]") {
    if (!haveXvfb()) return;
    TempDir dir;
    const auto f = [&](const char* name) { return dir.file(name); };
    std::ostringstream script;
    script << "size 640 360\n"
           << "wait-refined\n"
           << "export " << f("before.png") << "\n"
           << "click 200 220\n"
           << "click 450 160\n"
           << "wait-refined\n"
           << "export " << f("after.png") << "\n";
    const auto r = runViewer(dir, samplePath(), script.str());
    INFO(r.output);
    REQUIRE(r.exitCode == 0);
    const Image8 before = readImage8(f("before.png")), after = readImage8(f("after.png"));
    REQUIRE(before.width == after.width);
    const double s = double(after.width) / 640.0;
    auto isMarkerRed = [](const unsigned char* c) {
        return c[0] == 230 && c[1] == 40 && c[2] == 40;
    };
    // Each clicked point is a red marker in the snapshot, not in the one before.
    for (const auto& [x, y] : {std::pair{200, 220}, std::pair{450, 160}}) {
        const int px = int(x * s), py = int(y * s);
        CHECK(isMarkerRed(after.at(px, py)));
        CHECK_FALSE(isMarkerRed(before.at(px, py)));
    }
    // The leg between them: yellow at its middle (within a pixel).
    bool yellow = false;
    for (int dy = -2; dy <= 2; ++dy)
        for (int dx = -2; dx <= 2; ++dx) {
            const unsigned char* c = after.at(int(325 * s) + dx, int(190 * s) + dy);
            yellow = yellow || (c[0] == 255 && c[1] == 220 && c[2] == 40);
        }
    CHECK(yellow);
}

TEST_CASE("viewer: the measure panel moves off the points it would cover", "[cli][viewer]") {
    if (!haveXvfb()) return;
    TempDir dir;
    const auto f = [&](const char* name) { return dir.file(name); };
    // Two points in the bottom-right corner, where the panel used to open.
    std::ostringstream script;
    script << "size 1280 720\n"
           << "wait-refined\n"
           << "click 1000 500\n"
           << "click 1100 480\n"
           << "save-measurements " << f("m.json") << "\n"
           << "wait-refined\n"
           << "screenshot " << f("shot.png") << "\n";
    const auto r = runViewer(dir, samplePath(), script.str());
    INFO(r.output);
    REQUIRE(r.exitCode == 0);
    REQUIRE(readJson(f("m.json"))["points"].size() == 2);
    const Image8 shot = readImage8(f("shot.png"));
    const double s = double(shot.width) / 1280.0;
    auto near = [](int a, int b) { return std::abs(a - b) <= 12; };
    // Both markers are seen: nothing is drawn over them.
    for (const auto& [x, y] : {std::pair{1000, 500}, std::pair{1100, 480}}) {
        const unsigned char* c = shot.at(int(x * s), int(y * s));
        INFO("pixel " << x << "," << y << ": " << int(c[0]) << " " << int(c[1]) << " "
                      << int(c[2]));
        CHECK((near(c[0], 230) && near(c[1], 40) && near(c[2], 40)));
    }
}

namespace {

/// The pixels where two images of one size differ.
std::vector<std::pair<int, int>> differingPixels(const Image8& a, const Image8& b) {
    REQUIRE(a.width == b.width);
    REQUIRE(a.height == b.height);
    std::vector<std::pair<int, int>> at;
    for (int y = 0; y < a.height; ++y)
        for (int x = 0; x < a.width; ++x)
            if (!std::equal(a.at(x, y), a.at(x, y) + 3, b.at(x, y))) at.push_back({x, y});
    return at;
}

}  // namespace

TEST_CASE(
    "viewer: --labels names the point in front of the ridge as render does and not the one "
    "behind it (L hides them)",
    "[cli][viewer][labels]") {
    if (!haveXvfb()) return;
    TempDir dir;
    const auto f = [&](const char* name) { return dir.file(name); };
    const std::string dem = ridgeDem(dir);
    const Raster r = readRaster(dem);
    const std::string csv = ridgePeaksCsv(dir, r, "peaks.csv");
    const std::string camera = ridgeCameraArgs(r);
    // Render's view of the same camera: where the seen point is, and which pixels its
    // label changes.
    const std::string render =
        "render " + quote(dem) + " --cache-dir " + quote(f("cache")) + " " + camera + " -o ";
    const auto labelled = runTerracast(render + quote(f("render.png")) + " --labels " + quote(csv) +
                                       " --labels-out " + quote(f("list.geojson")));
    INFO(labelled.output);
    REQUIRE(labelled.exitCode == 0);
    REQUIRE(runTerracast(render + quote(f("render-plain.png"))).exitCode == 0);
    const Json list = readJson(f("list.geojson"));
    REQUIRE(list["features"].size() == 1);
    REQUIRE(list["features"][0]["properties"]["name"] == "Front Peak");
    const double fx = list["features"][0]["properties"]["pixel"][0].get<double>();
    const double fy = list["features"][0]["properties"]["pixel"][1].get<double>();

    std::ostringstream script;
    script << "size 480 300\nwait-refined\n"
           << "export " << f("on.png") << "\n"
           << "key l\nwait-refined\n"
           << "export " << f("off.png") << "\n"
           << "key l\nwait-refined\n"
           << "export " << f("again.png") << "\n";
    const auto v = runViewer(dir, dem, script.str(), camera + " --labels " + quote(csv));
    INFO(v.output);
    REQUIRE(v.exitCode == 0);
    CHECK(v.output.find("view: labels off") != std::string::npos);
    const Image8 on = readImage8(f("on.png")), off = readImage8(f("off.png"));
    REQUIRE(on.width == 480);
    const auto changed = differingPixels(on, off);
    INFO("front peak at pixel " << fx << "," << fy << "; " << changed.size() << " pixels labelled");
    REQUIRE(changed.size() > 100);
    // One label: its box and leader above the front peak, its dot on it. The hidden
    // peak, ~120 px to the right behind the ridge, has none.
    std::size_t elsewhere = 0;
    bool dot = false;
    for (const auto& [x, y] : changed) {
        elsewhere += !(std::abs(x - fx) < 70 && y < fy + 6);
        dot = dot || std::hypot(x + 0.5 - fx, y + 0.5 - fy) < 3.0;
    }
    CHECK(elsewhere == 0);
    CHECK(dot);
    // The same pixels render's label changes, and L again brings the labels back.
    CHECK(changed ==
          differingPixels(readImage8(f("render.png")), readImage8(f("render-plain.png"))));
    CHECK(readImage8(f("again.png")).pixels == on.pixels);
}

TEST_CASE(
    "viewer: bad --labels and --observer-height are render's one-line errors before the "
    "window opens",
    "[cli][viewer][labels]") {
    TempDir dir;
    const std::string dem = ridgeDem(dir);
    const Raster r = readRaster(dem);
    const std::string csv = ridgePeaksCsv(dir, r, "peaks.csv");
    const std::string empty = dir.file("empty.csv");
    std::ofstream(empty) << "name,lon,lat\n";
    const std::string cache = " --cache-dir " + quote(dir.file("cache")) + " ";
    // No display: an error about it would mean the input was checked too late.
    for (const std::string& bad : {"--labels " + quote(csv) + " --label-field title",
                                   "--labels " + quote(empty), std::string("--peaks -5")}) {
        const auto v =
            runTerracast("view " + quote(dem) + cache + bad, "DISPLAY= WAYLAND_DISPLAY=");
        const auto rendered =
            runTerracast("render " + quote(dem) + cache + bad + " -o " + quote(dir.file("x.png")));
        INFO(bad << "\nview: " << v.output << "render: " << rendered.output);
        CHECK(v.exitCode == 1);
        CHECK(rendered.exitCode == 1);
        CHECK(std::count(v.output.begin(), v.output.end(), '\n') == 1);
        CHECK(v.output.find("xvfb-run") == std::string::npos);
        CHECK(rendered.output.find(v.output) != std::string::npos);
    }
    for (const char* height : {"-1", "inf", "nan"}) {
        const auto v = runTerracast("view " + quote(dem) + cache + "--observer-height=" + height,
                                    "DISPLAY= WAYLAND_DISPLAY=");
        INFO(height << ": " << v.output);
        CHECK(v.exitCode == 1);
        CHECK(v.output.find("--observer-height must be a height in metres, 0 or more") !=
              std::string::npos);
    }
}

TEST_CASE("viewer: --observer-height raises the overlay's eye: a higher one sees more",
          "[cli][viewer][viewshed]") {
    if (!haveXvfb()) return;
    TempDir dir;
    const std::string dem = samplePath();
    // The overlay's share of seen (amber) pixels, from its snapshot and the one without.
    auto seenPixels = [&](const std::string& extra, const std::string& eyeText) {
        const std::string plain = dir.file("plain.png"), tinted = dir.file("tinted.png");
        std::ostringstream script;
        script << "size 640 360\nwait-refined\nclick 200 220\nwait-refined\n"
               << "export " << plain << "\nkey o\nwait-refined\nexport " << tinted << "\n";
        const auto v = runViewer(dir, dem, script.str(), extra);
        INFO(v.output);
        REQUIRE(v.exitCode == 0);
        CHECK(v.output.find("view: viewshed overlay: what an eye " + eyeText +
                            " m above the last point sees") != std::string::npos);
        const Image8 a = readImage8(plain), b = readImage8(tinted);
        REQUIRE(a.width == b.width);
        std::size_t seen = 0;
        for (int y = 0; y < a.height; ++y)
            for (int x = 0; x < a.width; ++x) {
                const unsigned char *p = a.at(x, y), *t = b.at(x, y);
                // tintViewshed: seen pixels go 45 % towards amber (255, 176, 0).
                seen += std::abs(t[0] - int(0.55 * p[0] + 0.45 * 255.0)) <= 1 &&
                        std::abs(t[1] - int(0.55 * p[1] + 0.45 * 176.0)) <= 1 &&
                        std::abs(t[2] - int(0.55 * p[2])) <= 1;
            }
        return seen;
    };
    const std::size_t low = seenPixels("", "1.7");
    const std::size_t high = seenPixels("--observer-height 300", "300");
    INFO("seen pixels: eye 1.7 m " << low << ", eye 300 m " << high);
    CHECK(low > 100);
    CHECK(double(high) > 1.2 * double(low));
}
