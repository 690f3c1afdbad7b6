// GdalGeoReference: the world frame of geographic and projected DEMs.

#include <cmath>
#include <random>

#include <ogr_spatialref.h>
#include <GeographicLib/Geocentric.hpp>
#include <GeographicLib/TransverseMercator.hpp>
#include <catch2/catch.hpp>

#include <TestData.h>
#include <io/IoTestSupport.h>
#include <terracast/core/Globe.h>
#include <terracast/io/Dataset.h>
#include <terracast/io/GdalGeoReference.h>

using terracast::io::Dataset;
using terracast::io::GdalGeoReference;
using terracast::io::OpenOptions;
using namespace terracast::test;

namespace {

constexpr double kPi = 3.14159265358979323846;

Dataset openInMemory(const std::string& file) {
    OpenOptions o;
    o.useCache = false;
    o.showProgress = false;
    auto ds = Dataset::open({file}, o);
    REQUIRE(ds.ok());
    return std::move(ds).value();
}

/// Ground distance in metres between two nearby lon/lat points (local flat approximation).
double metresBetween(glm::dvec2 a, glm::dvec2 b) {
    const double lat = a.y * kPi / 180;
    const double dx = (a.x - b.x) * 111320.0 * std::cos(lat), dy = (a.y - b.y) * 110574.0;
    return std::hypot(dx, dy);
}

void checkRoundTrips(const Dataset& ds) {
    const auto& e = ds.info().extentLonLat;
    for (int a = 0; a <= 8; ++a)
        for (int b = 0; b <= 8; ++b) {
            const glm::dvec3 p(e[0] + (e[2] - e[0]) * a / 8.0, e[1] + (e[3] - e[1]) * b / 8.0,
                               1234.5);
            const glm::dvec3 world = ds.geo().worldFromLonLatHeight(p);
            const glm::dvec3 back = ds.geo().lonLatHeightFromWorld(world);
            INFO("lon " << p.x << " lat " << p.y);
            CHECK(metresBetween(glm::dvec2(p), glm::dvec2(back)) < 1e-3);
            CHECK(back.z == p.z);
        }
}

}  // namespace

TEST_CASE("GeoReference: lon/lat -> world -> lon/lat round-trips within 1 mm", "[realdata]") {
    SECTION("geographic SRTM tile") {
        const std::string file = dataFile("hgt/alps/N44E006.hgt");
        if (file.empty()) return;
        checkRoundTrips(openInMemory(file));
    }
    SECTION("UTM DEM (Mt Hood, NAD83 / UTM 10N)") {
        const std::string file = dataFile("dem/projected/lf_elev_220_mt_hood_utm.tif");
        if (file.empty()) return;
        checkRoundTrips(openInMemory(file));
    }
}

TEST_CASE("GeoReference: the world origin is the grid centre and world units are metres",
          "[realdata]") {
    const std::string file = dataFile("hgt/alps/N44E006.hgt");
    if (file.empty()) return;
    const Dataset ds = openInMemory(file);
    // The grid centre (6.5E, 44.5N) is the world origin.
    const glm::dvec3 o = ds.geo().worldFromLonLatHeight(glm::dvec3(6.5, 44.5, 0));
    CHECK(o.x == Approx(0).margin(1e-6));
    CHECK(o.y == Approx(0).margin(1e-6));
    // kx, ky: metres per degree at 44.5N on WGS84 (N cos(lat)·π/180 and M·π/180 from a = 6378137, f
    // = 1/298.257223563).
    const glm::dvec3 east = ds.geo().worldFromLonLatHeight(glm::dvec3(6.501, 44.5, 0));
    const glm::dvec3 north = ds.geo().worldFromLonLatHeight(glm::dvec3(6.5, 44.501, 0));
    CHECK(east.x / 0.001 == Approx(79529.56).epsilon(1e-6));
    CHECK(north.y / 0.001 == Approx(111122.01).epsilon(1e-6));
    // The grid frame is the exact affine composition of geotransform and world map.
    const terracast::GridFrame frame = ds.gridFrame(2.0);
    for (const auto& ij :
         {glm::dvec2(0, 0), glm::dvec2(1200, 0), glm::dvec2(333, 777), glm::dvec2(1200, 1200)}) {
        const glm::dvec3 lonLat(6.0 + ij.x / 1200.0, 45.0 - ij.y / 1200.0, 100.0);
        const glm::dvec3 viaGeo = ds.geo().worldFromLonLatHeight(lonLat);
        const glm::dvec3 viaFrame = frame.worldFromGrid(glm::dvec3(ij.x, ij.y, 100.0));
        CHECK(viaFrame.x == Approx(viaGeo.x).margin(1e-6));
        CHECK(viaFrame.y == Approx(viaGeo.y).margin(1e-6));
        CHECK(viaFrame.z == 200.0);  // exaggerated
        const glm::dvec3 back = frame.gridFromWorld(viaFrame);
        CHECK(back.x == Approx(ij.x).margin(1e-9));
        CHECK(back.y == Approx(ij.y).margin(1e-9));
    }
}

TEST_CASE(
    "GeoReference: UTM positions agree with PROJ and north is rotated by the grid convergence",
    "[realdata]") {
    const std::string file = dataFile("dem/projected/lf_elev_220_mt_hood_utm.tif");
    if (file.empty()) return;
    const Dataset ds = openInMemory(file);
    const auto& geo = dynamic_cast<const GdalGeoReference&>(ds.geo());
    const double lon = -121.7, lat = 45.37;
    // echo "-121.7 45.37" | gdaltransform -s_srs EPSG:4326 -t_srs EPSG:26910 -output_xy
    //   -> 601798.204997741 5024875.98643289
    const glm::dvec2 utm = geo.crsFromLonLat(glm::dvec2(lon, lat));
    CHECK(utm.x == Approx(601798.204997741).margin(1e-3));
    CHECK(utm.y == Approx(5024875.98643289).margin(1e-3));
    // World = UTM metres minus the grid centre.
    const glm::dvec3 w = ds.geo().worldFromLonLatHeight(glm::dvec3(lon, lat, 0));
    CHECK(w.x == Approx(utm.x - geo.originCrs().x).margin(1e-6));
    CHECK(w.y == Approx(utm.y - geo.originCrs().y).margin(1e-6));

    // True north in world (grid) coordinates, against GeographicLib's meridian
    // convergence gamma (the bearing of grid north clockwise from true north).
    const glm::dvec3 n = ds.geo().worldFromLonLatHeight(glm::dvec3(lon, lat + 1e-5, 0)) - w;
    const double northDeg = std::atan2(n.x, n.y) * 180 / kPi;  // clockwise from grid north
    double x = 0, y = 0, gamma = 0, k = 0;
    GeographicLib::TransverseMercator::UTM().Forward(-123.0, lat, lon, x, y, gamma, k);
    CHECK(gamma > 0.8);  // east of the central meridian: about 0.93 degrees
    CHECK(northDeg == Approx(-gamma).margin(1e-4));
    CHECK_FALSE(ds.info().geographicCrs);
    CHECK(ds.geo().isGeographic());
}

TEST_CASE("GeoReference: a CRS with a datum other than WGS84 still round-trips (dem-hills)",
          "[realdata]") {
    const std::string file = dataFile("dem/geographic/dem-hills.tiff");
    if (file.empty()) return;
    const Dataset ds = openInMemory(file);
    CHECK(ds.info().geographicCrs);
    CHECK(ds.info().crsName == "unknown");
    checkRoundTrips(ds);
    // README: 39.412-39.432N, 87.509-87.478W.
    CHECK(ds.info().extentLonLat[0] == Approx(-87.509).margin(2e-3));
    CHECK(ds.info().extentLonLat[3] == Approx(39.432).margin(2e-3));
}

TEST_CASE("GeoReference: Olinda's BOUNDCRS is identified and its extent matches the README",
          "[realdata]") {
    const std::string file = dataFile("drape/olinda/olinda_dem_utm25s.tif");
    if (file.empty()) return;
    const Dataset ds = openInMemory(file);
    CHECK(ds.info().epsg == 31985);
    CHECK(ds.info().epsgConfidence >= 70);
    // README: 7.950-8.041S, 34.916-34.826W; upper-left corner (288776.25, 9120760.75).
    CHECK(ds.info().extentCrs[0] == Approx(288776.25));
    CHECK(ds.info().extentCrs[3] == Approx(9120760.75));
    CHECK(ds.info().extentLonLat[0] == Approx(-34.916).margin(2e-3));
    CHECK(ds.info().extentLonLat[1] == Approx(-8.041).margin(2e-3));
    CHECK(ds.info().extentLonLat[2] == Approx(-34.826).margin(2e-3));
    CHECK(ds.info().extentLonLat[3] == Approx(-7.950).margin(2e-3));
}

namespace {
const char* const kWgs84Wkt =
    "GEOGCS[\"WGS 84\",DATUM[\"WGS_1984\",SPHEROID[\"WGS 84\",6378137,298.257223563]],"
    "PRIMEM[\"Greenwich\",0],UNIT[\"degree\",0.0174532925199433]]";
}  // namespace

TEST_CASE("GeoReference: a geographic DEM across the antimeridian is one grid") {
    // lon 179.5 .. 180.78: lon -179.9 (= 180.1) lies inside it, not 360 degrees away.
    const std::array<double, 6> gt{179.5, 0.02, 0, -16.0, 0, -0.02};
    auto geo = GdalGeoReference::create("fiji.tif", kWgs84Wkt, gt, 64, 48);
    REQUIRE(geo.ok());
    const glm::dvec3 east = geo.value()->worldFromLonLatHeight({180.1, -16.4, 0});
    const glm::dvec3 west = geo.value()->worldFromLonLatHeight({-179.9, -16.4, 0});
    CHECK(west.x == Approx(east.x).margin(1e-6));
    CHECK(west.y == Approx(east.y).margin(1e-6));
    CHECK(std::abs(east.x) < 100e3);  // near the grid's centre (lon 180.14)
    const glm::dvec3 back = geo.value()->lonLatHeightFromWorld(west);
    CHECK(back.x == Approx(180.1));
}

TEST_CASE("GeoReference: a geographic grid past a pole is an error naming the file") {
    const std::array<double, 6> gt{0, 0.1, 0, 95, 0, -0.1};  // lat 95 .. 90.2
    auto geo = GdalGeoReference::create("beyond.tif", kWgs84Wkt, gt, 64, 48);
    REQUIRE_FALSE(geo.ok());
    CHECK(geo.error().find("beyond.tif") != std::string::npos);
    CHECK(geo.error().find("beyond the poles") != std::string::npos);
    // Up to the pole itself is fine.
    const std::array<double, 6> polar{-180, 5.625, 0, 90, 0, -0.25};
    CHECK(GdalGeoReference::create("pole.tif", kWgs84Wkt, polar, 64, 48).ok() == true);
}

TEST_CASE(
    "GeoReference: the round Earth's lattices map a projected grid within millimetres, "
    "one of 25 km cells within decimetres",
    "[round]") {
    // The Globe's lattices (grid -> normal, stereographic plane -> grid) against the
    // exact maps (PROJ, GeographicLib) at random points of the grid. On 25 km cells
    // (an EEA tile in LAEA Europe) their nodes lay at the samples, and points inside
    // the cells strayed by up to 6 m.
    struct Case {
        int epsg;
        std::array<double, 6> gt;
        int width, height;
        double tolerance;  // metres
    };
    for (const Case& c :
         {Case{3035, {2975000.0, 25000.0, 0.0, 3025000.0, 0.0, -25000.0}, 42, 42, 0.25},
          Case{26910, {586000.0, 30.0, 0.0, 5036000.0, 0.0, -30.0}, 1013, 799, 0.002}}) {
        OGRSpatialReference crs;
        REQUIRE(crs.importFromEPSG(c.epsg) == OGRERR_NONE);
        char* wkt = nullptr;
        crs.exportToWkt(&wkt);
        const std::string crsWkt = wkt;
        CPLFree(wkt);
        auto geo = GdalGeoReference::create("grid.tif", crsWkt, c.gt, c.width, c.height);
        REQUIRE(geo.ok());
        const auto globe = terracast::Globe::create(*geo.value(), c.width, c.height);
        std::mt19937 rng(12);
        std::uniform_real_distribution<double> ux(0.0, c.width - 1.0), uy(0.0, c.height - 1.0);
        double forward = 0.0, back = 0.0;
        for (int k = 0; k < 2000; ++k) {
            const glm::dvec2 g(ux(rng), uy(rng));
            const double h = 3000.0 * double(k) / 2000.0;
            const glm::dvec2 ll = geo.value()->lonLatFromGrid(g);
            glm::dvec3 want;
            GeographicLib::Geocentric::WGS84().Forward(ll.y, ll.x, h, want.x, want.y, want.z);
            forward = std::max(forward, glm::length(globe->ecefAt(g, h) - want));
            const glm::dvec3 b = globe->gridFromEcef(want, g.x);
            back = std::max(back, glm::length(globe->ecefAt(glm::dvec2(b), h) - want));
            REQUIRE(b.z == Approx(h).margin(1e-6));
        }
        INFO("EPSG:" << c.epsg << ": grid -> ECEF off by up to " << forward
                     << " m, ECEF -> grid -> ECEF by " << back << " m; map error "
                     << globe->mapErrorMeters() << " m");
        CHECK(forward < c.tolerance);
        CHECK(back < c.tolerance);
        CHECK(globe->mapErrorMeters() < 2.0 * c.tolerance);
    }
}
