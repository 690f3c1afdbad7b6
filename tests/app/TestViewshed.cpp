// terracast viewshed and los on real DEMs: against the independent straight-ray
// march over WGS84 (RoundEarthReference.h), against each other, and on bad input.
#include <cmath>
#include <fstream>
#include <map>
#include <random>

#include <gdal_priv.h>
#include <ogr_spatialref.h>
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <GeographicLib/Geocentric.hpp>

#include "CliSupport.h"
#include "RasterSupport.h"
#include "RoundEarthReference.h"
#include "io/IoTestSupport.h"

using namespace terracast::test;

namespace {

const char* kHood = "dem/projected/lf_elev_220_mt_hood_utm.tif";

/// The summit sample of Mt Hood's DEM (its highest).
struct Summit {
    int i = 0, j = 0;
};
Summit highestSample(const Raster& dem) {
    Summit s;
    double best = -1e9;
    for (int j = 0; j < dem.height; ++j)
        for (int i = 0; i < dem.width; ++i) {
            const double v = dem.at(i, j);
            if (dem.hasNodata && v == dem.nodata) continue;
            if (v > best) best = v, s = {i, j};
        }
    return s;
}

}  // namespace

TEST_CASE("viewshed on the round Earth sees what a straight ray over WGS84 sees",
          "[viewshed][realdata]") {
    const std::string hood = dataFile(kHood);
    if (hood.empty()) return;
    const Raster dem = readRaster(hood);
    const Summit s = highestSample(dem);
    const glm::dvec2 eye = latLonOf(dem, s.i, s.j);
    TempDir dir;
    const std::string out = dir.file("vs.tif");
    const auto r = runTerracast("viewshed " + quote(hood) + " --cache-dir " +
                                quote(dir.file("cache")) + " --refraction 0 --observer " +
                                latLon(eye, 2.0) + " --max-distance 8000 -o " + quote(out));
    INFO(r.output);
    REQUIRE(r.exitCode == 0);
    const Raster vs = readRaster(out);
    // On the DEM's grid, in its CRS, with the documented encoding.
    CHECK(vs.width == dem.width);
    CHECK(vs.height == dem.height);
    for (int k = 0; k < 6; ++k) CHECK(vs.gt[k] == Approx(dem.gt[k]));
    OGRSpatialReference a, b;
    a.importFromWkt(vs.crsWkt.c_str());
    b.importFromWkt(dem.crsWkt.c_str());
    CHECK(a.IsSame(&b));
    CHECK(vs.type == GDT_Byte);
    CHECK(vs.hasNodata);
    CHECK(vs.nodata == 128);
    CHECK(vs.metadata("TERRACAST_EARTH") == "round");

    const RoundEarthReference ref(hood);
    const auto& earth = GeographicLib::Geocentric::WGS84();
    const auto groundEye = ref.terrainAt(eye.y, eye.x);
    REQUIRE(groundEye);
    glm::dvec3 a0;
    earth.Forward(eye.x, eye.y, *groundEye + 2.0, a0.x, a0.y, a0.z);
    std::mt19937 rng(14);
    int tested = 0, agree = 0, seen = 0, beyond = 0;
    while (tested < 300) {
        const int i = int(rng() % unsigned(dem.width)), j = int(rng() % unsigned(dem.height));
        const double v = vs.at(i, j);
        const glm::dvec2 p = latLonOf(dem, i, j);
        const auto ground = ref.terrainAt(p.y, p.x);
        if (v == 128) {  // nodata: a hole, or beyond 8 km
            if (ground) {
                glm::dvec3 bGround;
                earth.Forward(p.x, p.y, 0.0, bGround.x, bGround.y, bGround.z);
                glm::dvec3 aGround;
                earth.Forward(eye.x, eye.y, 0.0, aGround.x, aGround.y, aGround.z);
                CHECK(glm::length(bGround - aGround) > 7990.0);
                ++beyond;
            }
            continue;
        }
        REQUIRE(ground);
        ++tested;
        glm::dvec3 b0;
        earth.Forward(p.x, p.y, *ground, b0.x, b0.y, b0.z);
        const double length = glm::length(b0 - a0);
        const double hit = ref.hitDistance(a0, (b0 - a0) / length, length);
        const bool refVisible = !(hit < length - 1.0);
        seen += refVisible;
        if (refVisible == (v == 255))
            ++agree;
        else
            UNSCOPED_INFO("sample " << i << "," << j << ": reference "
                                    << (refVisible ? "visible" : "hidden") << " (hit " << hit
                                    << " of " << length << " m), viewshed " << v);
    }
    INFO(agree << " of " << tested << " agree; " << seen << " visible by the reference");
    CHECK(agree >= 297);  // the reference marches in steps and can miss a grazing line
    CHECK(seen > 30);
    CHECK(seen < 290);
    CHECK(beyond > 0);
}

TEST_CASE("count is the sum of single viewsheds, visible their union, min-height their least",
          "[viewshed][realdata]") {
    const std::string hood = dataFile(kHood);
    if (hood.empty()) return;
    const Raster dem = readRaster(hood);
    TempDir dir;
    const std::string common =
        quote(hood) + " --cache-dir " + quote(dir.file("cache")) + " --max-distance 3500 ";
    const std::string o1 = latLon(latLonOf(dem, 480, 420), 10.0),
                      o2 = latLon(latLonOf(dem, 430, 450), 3.0);
    auto run = [&](const std::string& args, const std::string& name) {
        const auto r = runTerracast("viewshed " + common + args + " -o " + quote(dir.file(name)));
        INFO(r.output);
        REQUIRE(r.exitCode == 0);
        return readRaster(dir.file(name));
    };
    const Raster v1 = run("--observer " + o1, "v1.tif"), v2 = run("--observer " + o2, "v2.tif");
    const Raster count = run("--mode count --observer " + o1 + " --observer " + o2, "count.tif");
    const Raster both = run("--observer " + o1 + " --observer " + o2, "both.tif");
    const Raster m1 = run("--mode min-height --observer " + o1, "m1.tif");
    const Raster m2 = run("--mode min-height --observer " + o2, "m2.tif");
    const Raster mBoth =
        run("--mode min-height --observer " + o1 + " --observer " + o2, "mboth.tif");
    CHECK(count.type == GDT_UInt16);
    CHECK(mBoth.type == GDT_Float32);
    std::size_t cells = 0, twice = 0, mismatches = 0;
    for (std::size_t p = 0; p < v1.values.size(); ++p) {
        const double a = v1.values[p], b = v2.values[p];
        const bool in1 = a != 128, in2 = b != 128;
        if (!in1 && !in2) {
            mismatches +=
                count.values[p] != 65535 || both.values[p] != 128 || !std::isnan(mBoth.values[p]);
            continue;
        }
        ++cells;
        const int c = (a == 255) + (b == 255);
        twice += c == 2;
        mismatches += count.values[p] != c;
        mismatches += both.values[p] != (c > 0 ? 255 : 0);
        // Seen at the ground exactly where visible; min-height the least of the two.
        mismatches += in1 && ((m1.values[p] == 0) != (a == 255));
        double least = std::numeric_limits<double>::infinity();
        if (in1) least = std::min(least, m1.values[p]);
        if (in2) least = std::min(least, m2.values[p]);
        mismatches += mBoth.values[p] != least;
    }
    CHECK(mismatches == 0);
    CHECK(cells > 10000);
    CHECK(twice > 100);
}

TEST_CASE("los agrees with viewshed, and min-height is the height los needs",
          "[viewshed][los][realdata]") {
    const std::string hood = dataFile(kHood);
    if (hood.empty()) return;
    const Raster dem = readRaster(hood);
    TempDir dir;
    const std::string common = quote(hood) + " --cache-dir " + quote(dir.file("cache")) + " ";
    const glm::dvec2 eye = latLonOf(dem, 500, 400);
    const std::string observer = latLon(eye, 2.0);
    const std::string vsPath = dir.file("vs.tif"), mhPath = dir.file("mh.tif");
    REQUIRE(runTerracast("viewshed " + common + "--max-distance 4000 --observer " + observer +
                         " -o " + quote(vsPath))
                .exitCode == 0);
    REQUIRE(runTerracast("viewshed " + common +
                         "--max-distance 4000 --mode min-height "
                         "--observer " +
                         observer + " -o " + quote(mhPath))
                .exitCode == 0);
    const Raster vs = readRaster(vsPath), mh = readRaster(mhPath);
    auto los = [&](int i, int j, double h) {
        const auto r = runTerracast("los " + common + "--json --from " + observer + " --to " +
                                    latLon(latLonOf(dem, i, j), h));
        INFO(r.output);
        REQUIRE(r.exitCode == 0);
        const auto js = nlohmann::json::parse(r.output);
        return js.at("visible").get<bool>();
    };
    std::mt19937 rng(3);
    int visibleChecked = 0, hiddenChecked = 0;
    while (visibleChecked < 4 || hiddenChecked < 6) {
        const int i = 500 + int(rng() % 200) - 100, j = 400 + int(rng() % 200) - 100;
        const double v = vs.at(i, j);
        if (v == 128) continue;
        if (v == 255) {
            if (visibleChecked >= 4) continue;
            ++visibleChecked;
            CHECK(los(i, j, 0.0));
            CHECK(mh.at(i, j) == 0.0);
            continue;
        }
        if (hiddenChecked >= 6) continue;
        ++hiddenChecked;
        const double need = mh.at(i, j);
        INFO("sample " << i << "," << j << " needs " << need << " m");
        REQUIRE(need > 0.0);
        CHECK_FALSE(los(i, j, 0.0));
        CHECK(los(i, j, need + 0.001));
        CHECK_FALSE(los(i, j, std::max(0.0, need - 0.01)));
    }
}

TEST_CASE(
    "los takes a point a rounding error off a sample as the sample: on the DEM's border "
    "and beside a hole, it agrees with the viewshed's cell",
    "[viewshed][los][realdata]") {
    // A viewshed cell's centre passed to los comes back from PROJ a little off the
    // sample (another tool's transformation: 3e-6 cells). Off the border, or into a
    // hole cell beside it, los refused it ("outside the DEM", "over a hole").
    struct Case {
        const char* dem;
        std::string observer;
        int i, j;
        double di, dj;  // the offset from the sample, cells
    };
    for (const Case& c : {Case{"dem/projected/N2000000E3000000.TIF", "42.62067,1.01263,2", 41, 1,
                               2e-6, 0.0},  // the last column
                          Case{"dem/projected/N2000000E3000000.TIF", "42.62067,1.01263,2", 16, 4,
                               2e-6, -2e-6},  // towards cell (16, 3), a hole
                          Case{"drape/olinda/olinda_dem_utm25s.tif", "-7.99,-34.87,10", 37, 110,
                               0.0, 2e-6}}) {  // the last row
        const std::string path = dataFile(c.dem);
        if (path.empty()) return;
        const Raster dem = readRaster(path);
        TempDir dir;
        const std::string common = quote(path) + " --cache-dir " + quote(dir.file("cache")) + " ";
        const std::string vsPath = dir.file("vs.tif");
        REQUIRE(
            runTerracast("viewshed " + common + "--observer " + c.observer + " -o " + quote(vsPath))
                .exitCode == 0);
        const Raster vs = readRaster(vsPath);
        INFO(c.dem << " sample " << c.i << "," << c.j);
        REQUIRE(vs.at(c.i, c.j) != 128);  // on the surface: a target of the viewshed
        const glm::dvec2 p = latLonAt(dem, c.i + 0.5 + c.di, c.j + 0.5 + c.dj);
        char to[96];
        std::snprintf(to, sizeof to, "%.12f,%.12f,0", p.x, p.y);
        const auto r =
            runTerracast("los " + common + "--json --from " + c.observer + " --to " + to);
        INFO(r.output);
        REQUIRE(r.exitCode == 0);
        CHECK(nlohmann::json::parse(r.output).at("visible").get<bool>() ==
              (vs.at(c.i, c.j) == 255));
    }
}

TEST_CASE("los reports the obstruction, the clearance and the Fresnel zone", "[los]") {
    TempDir dir;
    // Two points on the sample DEM (EPSG:32632) with a ridge between or not.
    const Raster dem = readRaster(samplePath());
    const std::string common =
        "los " + quote(samplePath()) + " --cache-dir " + quote(dir.file("cache")) + " --json ";
    const std::string a = latLon(latLonOf(dem, 100, 100), 2.0);
    const std::string profile = dir.file("profile.csv");
    const auto r =
        runTerracast(common + "--from " + a + " --to " + latLon(latLonOf(dem, 400, 380), 2.0) +
                     " --frequency 2400 --profile " + quote(profile));
    INFO(r.output);
    REQUIRE(r.exitCode == 0);
    const auto js = nlohmann::json::parse(r.output);
    const double distance = js.at("distance").get<double>();
    CHECK(distance > 1000.0);
    const double clearance = js.at("clearance").get<double>();
    // The least clearance is negative exactly when the line is blocked.
    CHECK(js.at("visible").get<bool>() == (clearance > 0.0));
    if (!js.at("visible").get<bool>()) {
        const auto& o = js.at("obstruction");
        CHECK(o.at("distance").get<double>() > 0.0);
        CHECK(o.at("distance").get<double>() < distance);
    }
    // A blocked line has a negative Fresnel clearance; a clear one a positive.
    CHECK((js.at("fresnel_clear_percent").get<double>() > 0.0) == (clearance > 0.0));
    // The profile: one row per breakpoint, its least clearance the reported one.
    std::ifstream csv(profile);
    REQUIRE(csv);
    std::string line;
    std::getline(csv, line);
    CHECK(line == "distance,lon,lat,line_height,terrain_height,clearance");
    int rows = 0;
    double least = std::numeric_limits<double>::infinity();
    while (std::getline(csv, line)) {
        ++rows;
        const auto last = line.rfind(',');
        if (last + 1 < line.size()) {
            const double c = std::stod(line.substr(last + 1));
            const double d = std::stod(line.substr(0, line.find(',')));
            if (d > 0.0 && d < distance) least = std::min(least, c);
        }
    }
    CHECK(rows > 300);  // a 300-cell line crosses more than 300 cell edges
    CHECK(least == Approx(clearance).margin(1e-3));
}

TEST_CASE("viewshed and los refuse bad input with one line and write nothing", "[viewshed]") {
    TempDir dir;
    const Raster dem = readRaster(samplePath());
    const std::string common = quote(samplePath()) + " --cache-dir " + quote(dir.file("cache"));
    const std::string out = dir.file("vs.tif");
    const std::string inside = latLon(latLonOf(dem, 256, 256));
    struct Case {
        std::string args, message;
    };
    const std::vector<Case> cases = {
        {"viewshed " + common + " --observer 10,10 -o " + quote(out), "outside the DEM"},
        {"viewshed " + common + " -o " + quote(out), "no observer"},
        {"viewshed " + common + " --observer " + inside + " --mode sideways -o " + quote(out),
         "--mode"},
        {"viewshed " + common + " --observer " + inside + ",-3 -o " + quote(out), "height"},
        {"viewshed " + common + " --observer " + inside + " -o " +
             quote(dir.file("missing/vs.tif")),
         "missing"},
        {"viewshed " + common + " --observers " + quote(dir.file("none.csv")) + " -o " + quote(out),
         "none.csv"},
        {"los " + common + " --from " + inside + " --to " + inside, "same point"},
        {"los " + common + " --from " + inside + " --to 80,80", "outside the DEM"},
    };
    for (const Case& c : cases) {
        const auto r = runTerracast(c.args);
        INFO(c.args << "\n" << r.output);
        CHECK(r.exitCode == 1);
        CHECK(r.output.find(c.message) != std::string::npos);
        CHECK(std::count(r.output.begin(), r.output.end(), '\n') == 1);
        CHECK_FALSE(std::filesystem::exists(out));
    }
}

TEST_CASE("viewshed reads observers from a point file with heights and names", "[viewshed]") {
    TempDir dir;
    const Raster dem = readRaster(samplePath());
    const glm::dvec2 p = latLonOf(dem, 200, 300), q = latLonOf(dem, 300, 200);
    const std::string csv = dir.file("towers.csv");
    {
        std::ofstream f(csv);
        f.precision(12);
        f << "name,lon,lat,mast\n"
          << "north," << p.y << "," << p.x << ",30\n"
          << "south," << q.y << "," << q.x << ",12\n";
    }
    const std::string common = quote(samplePath()) + " --cache-dir " + quote(dir.file("cache"));
    const auto fromFile =
        runTerracast("viewshed " + common + " --mode count --observers " + quote(csv) +
                     " --height-field mast -o " + quote(dir.file("file.tif")));
    INFO(fromFile.output);
    REQUIRE(fromFile.exitCode == 0);
    const auto fromFlags =
        runTerracast("viewshed " + common + " --mode count --observer " + latLon(p, 30) +
                     " --observer " + latLon(q, 12) + " -o " + quote(dir.file("flags.tif")));
    REQUIRE(fromFlags.exitCode == 0);
    const Raster a = readRaster(dir.file("file.tif")), b = readRaster(dir.file("flags.tif"));
    CHECK(a.values == b.values);
    CHECK(a.metadata("TERRACAST_OBSERVERS") == "2");
    // A missing field is named.
    const auto bad = runTerracast("viewshed " + common + " --observers " + quote(csv) +
                                  " --height-field height -o " + quote(dir.file("bad.tif")));
    CHECK(bad.exitCode == 1);
    CHECK(bad.output.find("height") != std::string::npos);
    CHECK_FALSE(std::filesystem::exists(dir.file("bad.tif")));
}
