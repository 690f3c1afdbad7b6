// The round Earth against an independent reference (RoundEarthReference.h): the
// rendered distance of each pixel equals the straight-ray march over WGS84 through
// the DEM read by GDAL, within DESIGN.md's max(2 m, 0.1 % of the distance); and what
// refraction and a view from space must show.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>
#include <tuple>
#include <vector>

#include <gdal_utils.h>
#include <catch2/catch.hpp>

#include "CliSupport.h"
#include "ImageSupport.h"
#include "RasterSupport.h"
#include "RoundEarthReference.h"
#include "io/IoTestSupport.h"

using namespace terracast::test;

namespace {

/// The DEM a list of files forms, as one raster for the reference (a VRT of them).
std::string demFor(const std::vector<std::string>& files, const TempDir& dir) {
    if (files.size() == 1) return files.front();
    const std::string vrt = dir.file("mosaic.vrt");
    std::vector<const char*> names;
    for (const auto& f : files) names.push_back(f.c_str());
    GDALAllRegister();
    GDALDatasetH ds =
        GDALBuildVRT(vrt.c_str(), int(names.size()), nullptr, names.data(), nullptr, nullptr);
    REQUIRE(ds);
    GDALClose(ds);
    return vrt;
}

std::string cameraArgs(const ReferencePose& p) {
    char buf[256];
    std::snprintf(buf, sizeof buf,
                  "--camera %.10f,%.10f,%.4f,%.6f,%.6f,%.6f --fov %.4f --size %dx%d", p.latDeg,
                  p.lonDeg, p.heightMeters, p.headingDeg, p.pitchDeg, p.rollDeg, p.fovYDeg, p.width,
                  p.height);
    return buf;
}

struct Agreement {
    int pixels = 0, sameClass = 0, bothHit = 0, closeEnough = 0;
    double worstRelative = 0;
};

/// Renders `files` from `pose` with `extra` options and compares `samples` random
/// pixels' --depth with the reference march (RoundEarthReference::hitDistance, `fine`).
Agreement compareWithReference(const std::vector<std::string>& files, const ReferencePose& pose,
                               const std::string& extra, int samples, double tMax,
                               bool fine = false) {
    TempDir dir;
    std::string fileArgs;
    for (const auto& f : files) fileArgs += quote(f) + " ";
    const auto png = dir.file("view.png"), exr = dir.file("depth.exr");
    const auto r = runTerracast("render " + fileArgs + "--cache-dir " + quote(dir.file("cache")) +
                                " " + cameraArgs(pose) + " " + extra + " -o " + quote(png) +
                                " --depth " + quote(exr));
    INFO(r.output);
    REQUIRE(r.exitCode == 0);
    const std::vector<float> depth = readDepth(exr, pose.width, pose.height);
    const RoundEarthReference ref(demFor(files, dir));
    std::mt19937 rng(2026);
    Agreement a;
    for (int k = 0; k < samples; ++k) {
        const int x = int(rng() % unsigned(pose.width)), y = int(rng() % unsigned(pose.height));
        glm::dvec3 o, d;
        ref.pixelRay(pose, x + 0.5, y + 0.5, o, d);
        const double want = ref.hitDistance(o, d, tMax, fine);
        const double got = depth[std::size_t(y * pose.width + x)];
        ++a.pixels;
        if (std::isfinite(want) != std::isfinite(got)) {
            UNSCOPED_INFO("class differs at pixel " << x << "," << y << ": reference " << want
                                                    << ", terracast " << got);
            continue;
        }
        ++a.sameClass;
        if (!std::isfinite(want)) continue;
        ++a.bothHit;
        const double err = std::abs(got - want);
        a.worstRelative = std::max(a.worstRelative, err / want);
        if (err <= std::max(2.0, 1e-3 * want))
            ++a.closeEnough;
        else
            UNSCOPED_INFO("distance at pixel " << x << "," << y << ": reference " << want
                                               << " m, terracast " << got << " m");
    }
    return a;
}

void requireAgreement(const Agreement& a, int minHits) {
    INFO(a.sameClass << " of " << a.pixels << " pixels agree on hit or sky; " << a.closeEnough
                     << " of " << a.bothHit << " hits within max(2 m, 0.1 %); worst "
                     << 100.0 * a.worstRelative << " %");
    REQUIRE(a.sameClass >= 0.995 * a.pixels);
    REQUIRE(a.closeEnough >= 0.99 * a.bothHit);
    REQUIRE(a.bothHit >= minHits);
}

std::vector<std::string> alpsTiles() {
    std::vector<std::string> files;
    for (const char* t : {"N43E007", "N44E006", "N44E007", "N44E008", "N45E006", "N45E007"}) {
        const auto f = dataFile(std::string("hgt/alps/") + t + ".hgt");
        if (f.empty()) return {};
        files.push_back(f);
    }
    return files;
}

}  // namespace

TEST_CASE(
    "Round Earth: rendered distances equal a straight-ray march over WGS84 through GDAL's DEM",
    "[round][realdata]") {
    SECTION("the Alps mosaic, a panorama from the summit of Mont Blanc (170 km to the horizon)") {
        const auto alps = alpsTiles();
        if (alps.empty()) return;
        const ReferencePose pose{45.8326, 6.8652, 4815.0, 100.0, -1.5, 0.0, 40.0, 320, 120};
        requireAgreement(compareWithReference(alps, pose, "--refraction 0", 300, 400e3), 100);
    }
    SECTION("the Alps mosaic from near its northern edge, looking south (30 km)") {
        const auto alps = alpsTiles();
        if (alps.empty()) return;
        const ReferencePose pose{45.97, 7.6, 4500.0, 175.0, -6.0, 4.0, 50.0, 320, 180};
        requireAgreement(compareWithReference(alps, pose, "--refraction 0", 300, 400e3), 150);
    }
    SECTION("the Alps mosaic from its south-west corner, across 3 degrees") {
        const auto alps = alpsTiles();
        if (alps.empty()) return;
        const ReferencePose pose{44.02, 6.02, 3500.0, 45.0, -2.0, 0.0, 60.0, 320, 180};
        requireAgreement(compareWithReference(alps, pose, "--refraction 0", 300, 500e3), 150);
    }
    SECTION("Mount Hood (NAD83 / UTM 10N), a grazing view from 18 km") {
        const auto hood = dataFile("dem/projected/lf_elev_220_mt_hood_utm.tif");
        if (hood.empty()) return;
        const ReferencePose pose{45.272, -121.875, 1600.0, 52.0, 1.5, 0.0, 30.0, 320, 180};
        requireAgreement(compareWithReference({hood}, pose, "--refraction 0", 300, 100e3), 150);
    }
    SECTION("an EEA tile of 25 km cells (LAEA Europe), from 40 m above the Pyrenees") {
        // With lattice nodes 25 km apart (before 430dec8) 10 of its 167 hits lay outside.
        const auto laea = dataFile("dem/projected/N2000000E3000000.TIF");
        if (laea.empty()) return;
        const ReferencePose pose{42.6206755609, 1.0126261523, 2030.5494, 250.0, -3.0,
                                 0.0,           30.0,         320,       120};
        requireAgreement(compareWithReference({laea}, pose, "--refraction 0", 300, 100e3), 100);
    }
    SECTION("ETOPO1 (global, 1 degree) from 12 000 km, straight down: a globe with its limb") {
        const auto etopo = dataFile("dem/geographic/ETOPO1_Ice_g_geotiff.resampled-1deg.tif");
        if (etopo.empty()) return;
        const ReferencePose pose{20.0, 30.0, 12e6, 0.0, -90.0, 0.0, 60.0, 240, 240};
        requireAgreement(compareWithReference({etopo}, pose, "--refraction 0", 300, 40e6), 60);
    }
}

TEST_CASE("Round Earth: the same check fails on the flat Earth (the reference can tell)",
          "[round][realdata]") {
    const auto alps = alpsTiles();
    if (alps.empty()) return;
    const ReferencePose pose{45.8326, 6.8652, 4815.0, 100.0, -1.5, 0.0, 40.0, 320, 120};
    const Agreement flat = compareWithReference(alps, pose, "--earth flat", 300, 400e3);
    INFO(flat.closeEnough << " of " << flat.bothHit << " flat-Earth hits within tolerance, "
                          << flat.sameClass << " of " << flat.pixels << " same class");
    // Distant ranges stand hundreds of metres too high on a flat Earth: most far
    // pixels see other terrain at other distances.
    REQUIRE(flat.closeEnough < 0.8 * flat.bothHit);
}

namespace {

/// Pixels of a --depth image that see terrain, and of those the ones farther than
/// `farMeters`.
std::pair<int, int> hitCounts(const std::vector<float>& depth, double farMeters) {
    int hits = 0, far = 0;
    for (float d : depth) {
        if (!std::isfinite(d)) continue;
        ++hits;
        far += d > farMeters;
    }
    return {hits, far};
}

std::vector<float> renderDepth(const std::vector<std::string>& files, const ReferencePose& pose,
                               const std::string& extra, const TempDir& dir) {
    std::string fileArgs;
    for (const auto& f : files) fileArgs += quote(f) + " ";
    const auto png = dir.file("v.png"), exr = dir.file("d.exr");
    const auto r = runTerracast("render " + fileArgs + "--cache-dir " + quote(dir.file("cache")) +
                                " " + cameraArgs(pose) + " " + extra + " -o " + quote(png) +
                                " --depth " + quote(exr));
    INFO(r.output);
    REQUIRE(r.exitCode == 0);
    return readDepth(exr, pose.width, pose.height);
}

}  // namespace

TEST_CASE("Round Earth: refraction k = 0.13 shows more terrain near a far horizon than k = 0",
          "[round][realdata]") {
    const auto alps = alpsTiles();
    if (alps.empty()) return;
    TempDir dir;
    // From Mont Blanc towards the Po plain and the Apennines, the horizon 200+ km off.
    const ReferencePose pose{45.8326, 6.8652, 4815.0, 120.0, -0.5, 0.0, 30.0, 320, 120};
    const auto [hits0, far0] = hitCounts(renderDepth(alps, pose, "--refraction 0", dir), 100e3);
    const auto [hits13, far13] =
        hitCounts(renderDepth(alps, pose, "--refraction 0.13", dir), 100e3);
    INFO("k = 0: " << hits0 << " terrain pixels, " << far0 << " beyond 100 km; k = 0.13: " << hits13
                   << ", " << far13);
    // The bent rays stay lower over the curving Earth: the horizon rises, and more
    // of the far terrain shows.
    REQUIRE(hits13 > hits0);
    REQUIRE(far13 > far0);
    // Negative k (rays bending up) sees less.
    const auto [hitsUp, farUp] =
        hitCounts(renderDepth(alps, pose, "--refraction -0.3", dir), 100e3);
    REQUIRE(hitsUp < hits0);
    REQUIRE(farUp <= far0);
}

TEST_CASE("Round Earth: the globe's limb, the poles and the antimeridian of a global DEM",
          "[round][realdata]") {
    const auto etopo = dataFile("dem/geographic/ETOPO1_Ice_g_geotiff.resampled-1deg.tif");
    if (etopo.empty()) return;
    TempDir dir;
    const RoundEarthReference ref(etopo);
    struct View {
        const char* name;
        ReferencePose pose;
    };
    for (const View& v :
         {View{"over the Atlantic", {20.0, -30.0, 12e6, 0.0, -90.0, 0.0, 60, 200, 200}},
          View{"the north pole", {90.0, 0.0, 8e6, 0.0, -90.0, 0.0, 70, 200, 200}},
          View{"the south pole", {-89.5, 45.0, 8e6, 0.0, -90.0, 0.0, 70, 200, 200}},
          View{"the antimeridian", {0.0, 180.0, 12e6, 0.0, -90.0, 0.0, 60, 200, 200}}}) {
        INFO(v.name);
        const ReferencePose& pose = v.pose;
        const std::vector<float> depth = renderDepth({etopo}, pose, "--refraction 0", dir);
        // Along the middle row and column: where the disc begins and ends, both sides
        // of each edge agree with the reference march (the limb follows the ellipsoid).
        int edges = 0;
        for (int axis = 0; axis < 2; ++axis)
            for (int k = 0; k + 1 < pose.width; ++k) {
                const int x0 = axis == 0 ? k : pose.width / 2, y0 = axis == 0 ? pose.height / 2 : k;
                const int x1 = axis == 0 ? k + 1 : x0, y1 = axis == 0 ? y0 : k + 1;
                const bool a = std::isfinite(depth[std::size_t(y0 * pose.width + x0)]);
                const bool b = std::isfinite(depth[std::size_t(y1 * pose.width + x1)]);
                if (a == b) continue;
                ++edges;
                for (const auto& [x, y, hit] : {std::tuple{x0, y0, a}, std::tuple{x1, y1, b}}) {
                    glm::dvec3 o, d;
                    ref.pixelRay(pose, x + 0.5, y + 0.5, o, d);
                    INFO("limb pixel " << x << "," << y);
                    REQUIRE(std::isfinite(ref.hitDistance(o, d, 40e6)) == hit);
                }
            }
        REQUIRE(edges == 4);  // a disc: in and out along each line
        // Inside the disc no pixel is sky: no crack at the antimeridian, no hole at a pole.
        const double cx = pose.width / 2.0, cy = pose.height / 2.0;
        double radius = 0;  // the disc's radius along the middle row
        for (int x = 0; x < pose.width; ++x)
            if (std::isfinite(depth[std::size_t(int(cy) * pose.width + x)]))
                radius = std::max(radius, std::abs(x + 0.5 - cx));
        REQUIRE(radius > 20);
        for (int y = 0; y < pose.height; ++y)
            for (int x = 0; x < pose.width; ++x)
                if (std::hypot(x + 0.5 - cx, y + 0.5 - cy) < 0.97 * radius) {
                    INFO("pixel " << x << "," << y);
                    REQUIRE(std::isfinite(depth[std::size_t(y * pose.width + x)]));
                }
    }
}

namespace {

/// The longitude and latitude span of a raster GDAL opens (its corners, edge
/// midpoints and centre, each 2 % inside the grid).
struct LonLatBox {
    double lon0, lat0, lon1, lat1;
};
LonLatBox lonLatBoxOf(const std::string& dem) {
    const Raster r = readRaster(dem);
    LonLatBox box{1e9, 1e9, -1e9, -1e9};
    for (const double fx : {0.02, 0.5, 0.98})
        for (const double fy : {0.02, 0.5, 0.98}) {
            const glm::dvec2 latLon = latLonAt(r, fx * r.width, fy * r.height);
            box = {std::min(box.lon0, latLon.y), std::min(box.lat0, latLon.x),
                   std::max(box.lon1, latLon.y), std::max(box.lat1, latLon.x)};
        }
    return box;
}

}  // namespace

// Opt-in, hidden from ctest: the accuracy sweep of BENCHMARKS.md ("eighth stop"),
//   TERRACAST_SWEEP=DEM[,DEM...] build/tests/terracast_tests "[sweep]"
// Eight views per DEM (its south edge, its north-east corner, high above, 2 m above
// its highest point at −0.5° and −2°, and three panoramas from there), 500 pixels
// each, against the reference's finer march; each view must meet the thresholds.
TEST_CASE("Round Earth: the accuracy sweep over the DEMs of TERRACAST_SWEEP (opt-in)",
          "[.][sweep]") {
    const char* list = std::getenv("TERRACAST_SWEEP");
    // Run only when asked for: without DEMs to sweep, the request is wrong.
    if (!list || !*list) FAIL("TERRACAST_SWEEP names no DEM (TERRACAST_SWEEP=a.tif,b.vrt)");
    std::vector<std::string> dems;
    for (std::string rest = list; !rest.empty();) {
        const auto comma = rest.find(',');
        dems.push_back(rest.substr(0, comma));
        rest = comma == std::string::npos ? "" : rest.substr(comma + 1);
    }
    for (const std::string& dem : dems) {
        const RoundEarthReference ref(dem);
        const LonLatBox box = lonLatBoxOf(dem);
        // The highest point on a 200 × 200 lattice of the box.
        double top = -1e9, topLon = 0, topLat = 0;
        for (int a = 0; a < 200; ++a)
            for (int b = 0; b < 200; ++b) {
                const double lon = box.lon0 + (box.lon1 - box.lon0) * (a + 0.5) / 200;
                const double lat = box.lat0 + (box.lat1 - box.lat0) * (b + 0.5) / 200;
                if (const auto h = ref.terrainAt(lon, lat); h && *h > top)
                    top = *h, topLon = lon, topLat = lat;
            }
        const double midLon = 0.5 * (box.lon0 + box.lon1), midLat = 0.5 * (box.lat0 + box.lat1);
        const double span =
            std::max((box.lat1 - box.lat0) * 111e3,
                     (box.lon1 - box.lon0) * 111e3 * std::cos(glm::radians(midLat)));
        const double relief = std::max(ref.maxHeight() - ref.minHeight(), 10.0);
        const double dLat = box.lat1 - box.lat0, dLon = box.lon1 - box.lon0;
        const std::vector<ReferencePose> poses = {
            {box.lat0 + 0.03 * dLat, midLon, top + 0.3 * relief, 0.0, -8.0, 0.0, 50.0, 320, 180},
            {box.lat1 - 0.01 * dLat, box.lon1 - 0.01 * dLon, top + 0.05 * relief + 20, 225.0, -3.0,
             2.0, 60.0, 320, 180},
            {midLat, midLon, top + 0.8 * span, 30.0, -60.0, 0.0, 45.0, 240, 240},
            {topLat, topLon, top + 2.0, 77.0, -0.5, 0.0, 90.0, 360, 120},
            {topLat, topLon, top + 2.0, 250.0, -2.0, 0.0, 30.0, 320, 120},
            {topLat, topLon, top + 2.0, 110.0, -1.0, 0.0, 40.0, 360, 120},
            {topLat, topLon, top + 2.0, 135.0, 0.0, 0.0, 30.0, 360, 120},
            {topLat, topLon, top + 2.0, 20.0, -0.3, 0.0, 60.0, 360, 120},
        };
        for (const ReferencePose& pose : poses) {
            const Agreement a =
                compareWithReference({dem}, pose, "--refraction 0", 500, 5e6, /*fine=*/true);
            std::printf("sweep %s %s: class %d/%d, within %d/%d, worst %.3g %%\n",
                        dem.substr(dem.rfind('/') + 1).c_str(), cameraArgs(pose).c_str(),
                        a.sameClass, a.pixels, a.closeEnough, a.bothHit, 100.0 * a.worstRelative);
            std::fflush(stdout);
            INFO(dem << " " << cameraArgs(pose));
            CHECK(a.sameClass >= 0.995 * a.pixels);
            CHECK(a.closeEnough >= 0.99 * a.bothHit);
        }
    }
}
