#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <random>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

#include <unistd.h>

#include <GeographicLib/Constants.hpp>
#include <GeographicLib/GeodesicExact.hpp>
#include <catch2/catch.hpp>

#include <terracast/core/Measurement.h>

#include "TerrainFixtures.h"
#include "TestData.h"

using namespace terracast;
using terracast::test::makePlaneTerrain;
using terracast::test::makeRandomTerrain;

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

/// A geographic reference for tests: east/north metres around (lat0, lon0) at the
/// WGS84 meridian and parallel scales there (as DESIGN.md maps a geographic DEM),
/// turned counterclockwise by `convergenceDeg` in the world frame, like a projected
/// CRS whose grid north is not true north.
class LocalGeoReference final : public GeoReference {
  public:
    LocalGeoReference(double lat0, double lon0, double convergenceDeg = 0.0)
        : _lat0(lat0),
          _lon0(lon0),
          _c(std::cos(convergenceDeg * kDeg)),
          _s(std::sin(convergenceDeg * kDeg)) {
        const double a = GeographicLib::Constants::WGS84_a();
        const double f = GeographicLib::Constants::WGS84_f();
        const double e2 = f * (2 - f), sin0 = std::sin(lat0 * kDeg);
        const double w = 1 - e2 * sin0 * sin0;
        _mLat = a * (1 - e2) / (w * std::sqrt(w)) * kDeg;
        _mLon = a / std::sqrt(w) * std::cos(lat0 * kDeg) * kDeg;
    }
    glm::dvec3 worldFromLonLatHeight(glm::dvec3 p) const override {
        const double e = (p.x - _lon0) * _mLon, n = (p.y - _lat0) * _mLat;
        return {_c * e - _s * n, _s * e + _c * n, p.z};
    }
    glm::dvec3 lonLatHeightFromWorld(glm::dvec3 w) const override {
        const double e = _c * w.x + _s * w.y, n = -_s * w.x + _c * w.y;
        return {_lon0 + e / _mLon, _lat0 + n / _mLat, w.z};
    }

  private:
    double _lat0, _lon0, _c, _s, _mLat = 0, _mLon = 0;
};

/// The surface point at grid position g of a terrain, built by hand: its cell and
/// triangle (DESIGN.md's diagonal), the height of that triangle, every frame.
SurfacePoint pointAt(const Terrain& terrain, const GeoReference& geo, glm::dvec2 g) {
    const HeightField& hf = terrain.heights;
    SurfacePoint s;
    s.grid = g;
    s.cellI = std::min(int(g.x), hf.cellsX() - 1);
    s.cellJ = std::min(int(g.y), hf.cellsY() - 1);
    const double u = g.x - s.cellI, v = g.y - s.cellJ;
    s.triangle = u >= v ? 0 : 1;
    const double h00 = hf.at(s.cellI, s.cellJ), h10 = hf.at(s.cellI + 1, s.cellJ);
    const double h01 = hf.at(s.cellI, s.cellJ + 1), h11 = hf.at(s.cellI + 1, s.cellJ + 1);
    s.elevation = s.triangle == 0 ? h00 + (h10 - h00) * u + (h11 - h10) * v
                                  : h00 + (h11 - h01) * u + (h01 - h00) * v;
    const glm::dvec3 w = terrain.frame.worldFromGrid(glm::dvec3(g, 0.0));
    s.world = glm::dvec3(w.x, w.y, s.elevation);
    const glm::dvec3 ll = geo.lonLatHeightFromWorld(s.world);
    s.lonDeg = ll.x;
    s.latDeg = ll.y;
    s.crs = geo.crsFromWorld(glm::dvec2(w));
    return s;
}

/// The grid position of a profile sample, back through the GeoReference and frame.
glm::dvec2 gridOf(const Terrain& terrain, const GeoReference& geo, const ProfileSample& s) {
    const glm::dvec3 w = geo.worldFromLonLatHeight({s.lonDeg, s.latDeg, 0.0});
    return glm::dvec2(terrain.frame.gridFromWorld(w));
}

/// How many open cells the open segment a-b passes through (slab test per cell,
/// independent of elevationProfile's walk). @attention not along a grid line.
int cellsCrossed(glm::dvec2 a, glm::dvec2 b) {
    const glm::dvec2 d = b - a;
    int n = 0;
    const int i0 = int(std::floor(std::min(a.x, b.x))), i1 = int(std::floor(std::max(a.x, b.x)));
    const int j0 = int(std::floor(std::min(a.y, b.y))), j1 = int(std::floor(std::max(a.y, b.y)));
    for (int j = j0; j <= j1; ++j)
        for (int i = i0; i <= i1; ++i) {
            double lo = 0.0, hi = 1.0;
            for (int axis = 0; axis < 2; ++axis) {
                const double cell = axis == 0 ? i : j;
                if (d[axis] == 0.0) {
                    if (!(a[axis] > cell && a[axis] < cell + 1)) hi = -1.0;
                    continue;
                }
                const double t0 = (cell - a[axis]) / d[axis], t1 = (cell + 1 - a[axis]) / d[axis];
                lo = std::max(lo, std::min(t0, t1));
                hi = std::min(hi, std::max(t0, t1));
            }
            if (hi - lo > 1e-12) ++n;
        }
    return n;
}

/// Angular difference a − b in (−180, 180].
double angleDiff(double a, double b) { return std::remainder(a - b, 360.0); }

MeasuredPoint gridPoint(const Terrain& terrain, const GeoReference& geo, glm::dvec2 g) {
    return measuredPoint(pointAt(terrain, geo, g));
}

/// Independent ECEF (the closed form of the geodetic-to-geocentric conversion).
glm::dvec3 ecef(double latDeg, double lonDeg, double h) {
    const double a = GeographicLib::Constants::WGS84_a();
    const double f = GeographicLib::Constants::WGS84_f();
    const double e2 = f * (2 - f);
    const double sp = std::sin(latDeg * kDeg), cp = std::cos(latDeg * kDeg);
    const double n = a / std::sqrt(1 - e2 * sp * sp);
    return {(n + h) * cp * std::cos(lonDeg * kDeg), (n + h) * cp * std::sin(lonDeg * kDeg),
            (n * (1 - e2) + h) * sp};
}

MeasuredPoint geoPoint(double latDeg, double lonDeg, double elevation) {
    MeasuredPoint p;
    p.latDeg = latDeg;
    p.lonDeg = lonDeg;
    p.elevation = elevation;
    return p;
}

/// Pairs of points for segment checks: short and long, every direction, the
/// antimeridian, nearly antipodal, one above the other.
std::vector<std::pair<MeasuredPoint, MeasuredPoint>> segmentCases() {
    std::vector<std::pair<MeasuredPoint, MeasuredPoint>> cases = {
        {geoPoint(45.83, 6.86, 1035.0), geoPoint(45.8326, 6.8650, 4808.7)},  // Chamonix, Mont Blanc
        {geoPoint(45.83, 6.86, 1035.0), geoPoint(46.1, 7.2, 400.0)},
        {geoPoint(10.0, 20.0, 0.0), geoPoint(10.1, 19.5, 0.0)},    // west-north-west
        {geoPoint(10.0, 20.0, 100.0), geoPoint(9.5, 19.9, 50.0)},  // south-south-west
        {geoPoint(-33.9, 151.2, 20.0), geoPoint(51.5, -0.12, 10.0)},
        {geoPoint(12.0, 179.9, 5.0), geoPoint(12.1, -179.9, 5.0)},  // across the antimeridian
        {geoPoint(0.0, 0.0, 0.0), geoPoint(0.5, 179.7, 0.0)},       // nearly antipodal
        {geoPoint(27.98, 86.92, 0.0), geoPoint(27.98, 86.92, 8848.0)}};
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> lat(-89.0, 89.0), lon(-180.0, 180.0), h(0.0, 5000.0);
    for (int k = 0; k < 40; ++k) {
        const double la = lat(rng), lo = lon(rng);
        const double spread = k < 20 ? 0.05 : 30.0;
        cases.push_back({geoPoint(la, lo, h(rng)),
                         geoPoint(std::clamp(la + spread * (lat(rng) / 89.0), -89.9, 89.9),
                                  lo + spread * (lon(rng) / 180.0), h(rng))});
    }
    return cases;
}

}  // namespace

TEST_CASE("Measurement: slope and aspect of tilted planes, true north and no exaggeration",
          "[measurement]") {
    struct Plane {
        double riseI, riseJ;  // metres per 30 m cell, east and south
        double aspectDeg;     // the direction the plane faces (downhill)
    };
    const Plane planes[] = {{3.0, 0.0, 270.0},   // rises east, faces west
                            {-3.0, 0.0, 90.0},   // rises west, faces east
                            {0.0, 3.0, 0.0},     // rises south, faces north
                            {0.0, -3.0, 180.0},  // rises north, faces south
                            {3.0, -3.0, 225.0},  // rises north-east, faces south-west
                            {30.0, 0.0, 270.0},  // 45°
                            {-0.125, 0.125, 45.0}};
    const std::vector<glm::dvec2> positions = {{10.25, 7.75}, {10.75, 7.25}, {3.5, 3.5},
                                               {0.0, 0.0},    {31.0, 23.0},  {17.9, 0.1}};
    const PlainGeoReference plain;
    const LocalGeoReference local(45.83, 6.86), turned(45.83, 6.86, 7.0);
    const std::pair<const GeoReference*, double> geos[] = {
        {&plain, 0.0}, {&local, 0.0}, {&turned, 7.0}};  // with its convergence
    for (const Plane& plane : planes) {
        const auto owned = makePlaneTerrain(32, 24, 500.0, plane.riseI, plane.riseJ, 30.0);
        const double slope = std::atan(std::hypot(plane.riseI, plane.riseJ) / 30.0) / kDeg;
        for (const auto& [geo, convergenceDeg] : geos) {
            std::vector<SurfaceReadout> first;
            for (const double exaggeration : {1.0, 3.0}) {
                Terrain terrain = owned.terrain();
                terrain.frame.exaggeration = exaggeration;
                for (std::size_t k = 0; k < positions.size(); ++k) {
                    SurfacePoint p = pointAt(terrain, *geo, positions[k]);
                    INFO("plane " << plane.riseI << "," << plane.riseJ << " at " << positions[k].x
                                  << "," << positions[k].y << " convergence " << convergenceDeg
                                  << " exaggeration " << exaggeration);
                    const SurfaceReadout r =
                        surfaceReadout(terrain, World::flat(*geo, (terrain).frame), p);
                    REQUIRE(r.slopeDeg == Approx(slope).margin(1e-9));
                    REQUIRE(std::abs(angleDiff(r.aspectDeg, plane.aspectDeg + convergenceDeg)) <
                            1e-9);
                    REQUIRE(r.aspectDeg >= 0.0);
                    REQUIRE(r.aspectDeg < 360.0);
                    // A point that did not come from a hit finds its own triangle.
                    p.cellI = p.cellJ = p.triangle = -1;
                    const SurfaceReadout own =
                        surfaceReadout(terrain, World::flat(*geo, (terrain).frame), p);
                    REQUIRE(own.slopeDeg == r.slopeDeg);
                    REQUIRE(own.aspectDeg == r.aspectDeg);
                    // Exaggeration changes nothing.
                    if (exaggeration == 1.0) {
                        first.push_back(r);
                    } else {
                        REQUIRE(r.slopeDeg == first[k].slopeDeg);
                        REQUIRE(r.aspectDeg == first[k].aspectDeg);
                    }
                }
            }
        }
    }

    SECTION("picked points through an exaggerated frame read the same slope") {
        const auto owned = makePlaneTerrain(32, 24, 500.0, 3.0, -3.0, 30.0);
        for (const double exaggeration : {1.0, 3.0}) {
            Terrain terrain = owned.terrain();
            terrain.frame.exaggeration = exaggeration;
            const GeodeticPose pose{45.83, 6.86, 900.0, 20.0, -90.0, 0.0};
            const Camera camera =
                cameraFromPose(World::flat(local, terrain.frame), pose, 40.0, 16, 12);
            int picked = 0;
            for (int y = 0; y < camera.height; ++y)
                for (int x = 0; x < camera.width; ++x) {
                    const auto s = pickImagePoint(terrain, World::flat(local, terrain.frame),
                                                  camera, x + 0.5, y + 0.5);
                    if (!s) continue;
                    ++picked;
                    const SurfaceReadout r =
                        surfaceReadout(terrain, World::flat(local, terrain.frame), *s);
                    REQUIRE(r.slopeDeg == Approx(std::atan(std::sqrt(18.0) / 30.0) / kDeg));
                    REQUIRE(std::abs(angleDiff(r.aspectDeg, 225.0)) < 1e-9);
                }
            REQUIRE(picked > 50);
        }
    }
}

TEST_CASE("Measurement: flat ground has slope 0 and no aspect", "[measurement]") {
    const auto owned = makePlaneTerrain(8, 8, 1200.0, 0.0, 0.0);
    const PlainGeoReference geo;
    const SurfaceReadout r =
        surfaceReadout(owned.terrain(), World::flat(geo, owned.terrain().frame),
                       pointAt(owned.terrain(), geo, {2.3, 4.6}));
    REQUIRE(r.slopeDeg == 0.0);
    REQUIRE(std::isnan(r.aspectDeg));
}

TEST_CASE("Measurement: the readout's sample is the nearest one, clamped to the grid",
          "[measurement]") {
    auto owned = makePlaneTerrain(16, 12, 100.0, 1.0, 16.0);  // sample (i, j) is 100 + i + 16 j
    const PlainGeoReference geo;
    const Terrain terrain = owned.terrain();
    struct Case {
        glm::dvec2 grid;
        int i, j;
    };
    for (const Case& c : {Case{{3.4, 5.6}, 3, 6}, Case{{3.6, 5.4}, 4, 5}, Case{{0.0, 0.0}, 0, 0},
                          Case{{15.0, 11.0}, 15, 11}, Case{{14.51, 0.49}, 15, 0},
                          Case{{-0.3, 11.7}, 0, 11}, Case{{15.2, 12.4}, 15, 11}}) {
        SurfacePoint p;
        p.grid = c.grid;
        const SurfaceReadout r = surfaceReadout(terrain, World::flat(geo, terrain.frame), p);
        INFO("grid " << c.grid.x << "," << c.grid.y);
        REQUIRE(r.sampleI == c.i);
        REQUIRE(r.sampleJ == c.j);
        REQUIRE(r.sampleHeight == 100.0 + c.i + 16.0 * c.j);
    }
    owned.grid.set(7, 4, NAN);
    SurfacePoint p;
    p.grid = {7.2, 3.8};
    REQUIRE(std::isnan(
        surfaceReadout(owned.terrain(), World::flat(geo, owned.terrain().frame), p).sampleHeight));
}

TEST_CASE("Measurement: segments equal GeographicLib's exact geodesic, slant is bounded",
          "[measurement]") {
    for (const auto& [p, q] : segmentCases()) {
        Measurement m;
        m.add(p);
        m.add(q);
        REQUIRE(m.segments().size() == 1);
        const MeasuredSegment& s = m.segments().front();
        INFO(p.latDeg << "," << p.lonDeg << " -> " << q.latDeg << "," << q.lonDeg);
        // GeodesicExact: elliptic integrals, not the series Geodesic uses.
        double s12 = 0, azi1 = 0, azi2 = 0;
        GeographicLib::GeodesicExact::WGS84().Inverse(p.latDeg, p.lonDeg, q.latDeg, q.lonDeg, s12,
                                                      azi1, azi2);
        REQUIRE(s.geodesicMeters == Approx(s12).margin(1e-6));
        REQUIRE(s.azimuthDeg >= 0.0);
        REQUIRE(s.azimuthDeg < 360.0);
        if (s12 > 0.0) REQUIRE(std::abs(angleDiff(s.azimuthDeg, azi1)) < 1e-9);
        REQUIRE(s.heightDifference == q.elevation - p.elevation);
        // Slant: the closed-form ECEF chord; never shorter than the height
        // difference, nor (heights >= 0) than the chord of the ellipsoid points.
        const double slant = glm::length(ecef(q.latDeg, q.lonDeg, q.elevation) -
                                         ecef(p.latDeg, p.lonDeg, p.elevation));
        REQUIRE(s.slantMeters == Approx(slant).margin(1e-6));
        const double chord =
            glm::length(ecef(q.latDeg, q.lonDeg, 0.0) - ecef(p.latDeg, p.lonDeg, 0.0));
        REQUIRE(s.slantMeters >= std::abs(s.heightDifference) - 1e-9);
        REQUIRE(s.slantMeters >= chord - 1e-9);
        REQUIRE(chord <= s.geodesicMeters + 1e-9);  // a chord is the shortest path
        if (s12 == 0.0) REQUIRE(s.slantMeters == Approx(std::abs(s.heightDifference)).margin(1e-6));
    }
}

TEST_CASE("Measurement: segment distances and azimuths equal GeodSolve -i", "[measurement]") {
    if (std::system("command -v GeodSolve >/dev/null 2>&1") != 0) {
        ++terracast::test::skippedDataCount();
        WARN("SKIPPED: GeodSolve is not installed (apt install geographiclib-tools)");
        std::fprintf(stderr,
                     "SKIPPED: GeodSolve is not installed (apt install geographiclib-tools)\n");
        return;
    }
    const auto cases = segmentCases();
    const auto input = std::filesystem::temp_directory_path() /
                       ("terracast-geodsolve-" + std::to_string(::getpid()) + ".txt");
    {
        std::ofstream out(input);
        out.precision(17);
        for (const auto& [p, q] : cases)
            out << p.latDeg << ' ' << p.lonDeg << ' ' << q.latDeg << ' ' << q.lonDeg << '\n';
    }
    const std::string cmd = "GeodSolve -i -p 9 < '" + input.string() + "'";
    FILE* pipe = popen(cmd.c_str(), "r");
    REQUIRE(pipe);
    std::string output;
    char buf[4096];
    while (std::fgets(buf, sizeof buf, pipe)) output += buf;
    REQUIRE(pclose(pipe) == 0);
    std::filesystem::remove(input);

    std::istringstream lines(output);
    std::size_t k = 0;
    for (std::string line; std::getline(lines, line); ++k) {
        REQUIRE(k < cases.size());
        double azi1 = 0, azi2 = 0, s12 = 0;
        std::istringstream(line) >> azi1 >> azi2 >> s12;
        const auto& [p, q] = cases[k];
        Measurement m;
        m.add(p);
        m.add(q);
        const MeasuredSegment& s = m.segments().front();
        INFO("GeodSolve: " << line);
        REQUIRE(s.geodesicMeters == Approx(s12).margin(1e-6));
        if (s12 > 0.0) REQUIRE(std::abs(angleDiff(s.azimuthDeg, azi1)) < 1e-9);
    }
    REQUIRE(k == cases.size());
}

TEST_CASE("Measurement: add, undo and clear keep one segment per consecutive pair",
          "[measurement]") {
    const MeasuredPoint a = geoPoint(45.83, 6.86, 1035.0), b = geoPoint(45.84, 6.87, 1500.0);
    const MeasuredPoint c = geoPoint(45.85, 6.85, 2100.0), d = geoPoint(45.86, 6.90, 900.0);
    auto segment = [](const MeasuredPoint& p, const MeasuredPoint& q) {
        Measurement pair;
        pair.add(p);
        pair.add(q);
        return pair.segments().front();
    };
    Measurement m;
    m.undo();  // empty: nothing happens
    REQUIRE(m.points().empty());
    REQUIRE(m.totalGeodesicMeters() == 0.0);
    m.add(a);
    REQUIRE(m.segments().empty());
    for (const MeasuredPoint& p : {b, c, d}) m.add(p);
    REQUIRE(m.points().size() == 4);
    REQUIRE(m.segments().size() == 3);
    const double total =
        segment(a, b).geodesicMeters + segment(b, c).geodesicMeters + segment(c, d).geodesicMeters;
    REQUIRE(m.totalGeodesicMeters() == Approx(total).epsilon(1e-15));
    REQUIRE(m.segments()[2].heightDifference == d.elevation - c.elevation);

    const std::string text = m.text();
    REQUIRE(std::count(text.begin(), text.end(), '\n') == 4 + 3 + 1);
    REQUIRE(text.find("total") != std::string::npos);

    m.undo();
    REQUIRE(m.points().size() == 3);
    REQUIRE(m.segments().size() == 2);
    m.add(a);  // the new last leg runs from c to a
    REQUIRE(m.segments().back().geodesicMeters == segment(c, a).geodesicMeters);
    REQUIRE(m.segments().back().azimuthDeg == segment(c, a).azimuthDeg);
    m.clear();
    REQUIRE(m.points().empty());
    REQUIRE(m.segments().empty());
    REQUIRE(m.totalGeodesicMeters() == 0.0);
    m.add(b);
    m.undo();
    REQUIRE(m.points().empty());
}

TEST_CASE("Measurement: a plane's profile is exact, with one sample per cell crossed",
          "[measurement]") {
    // 1000 + 2.5 i − 1.25 j: every sample a float exactly.
    const auto owned = makePlaneTerrain(64, 48, 1000.0, 2.5, -1.25, 30.0);
    const Terrain terrain = owned.terrain();
    auto plane = [](glm::dvec2 g) { return 1000.0 + 2.5 * g.x - 1.25 * g.y; };
    const LocalGeoReference geo(45.83, 6.86);
    const std::vector<glm::dvec2> grid = {{0.5, 0.5},   {3.5, 3.5},  {3.7, 3.9},  {40.25, 17.6},
                                          {12.3, 45.9}, {62.9, 0.1}, {63.0, 47.0}};
    std::vector<MeasuredPoint> points;
    for (const glm::dvec2 g : grid) points.push_back(gridPoint(terrain, geo, g));

    REQUIRE(elevationProfile(terrain, geo, {}).empty());
    REQUIRE(elevationProfile(terrain, geo, {points.front()}).empty());

    const std::vector<ProfileSample> profile = elevationProfile(terrain, geo, points);
    // The diagonal through grid corners crosses 4 cells, the leg inside one cell 1.
    REQUIRE(cellsCrossed(grid[0], grid[1]) == 4);
    REQUIRE(cellsCrossed(grid[1], grid[2]) == 1);
    std::vector<std::size_t> legEnds = {0};
    for (std::size_t k = 0; k + 1 < grid.size(); ++k)
        legEnds.push_back(legEnds.back() + std::size_t(cellsCrossed(grid[k], grid[k + 1])));
    REQUIRE(profile.size() == legEnds.back() + 1);

    for (std::size_t k = 0; k + 1 < grid.size(); ++k) {
        const glm::dvec2 a = grid[k], d = grid[k + 1] - grid[k];
        double lastT = -1.0;
        for (std::size_t n = legEnds[k]; n <= legEnds[k + 1]; ++n) {
            const glm::dvec2 g = gridOf(terrain, geo, profile[n]);
            INFO("leg " << k << " sample " << n << " at " << g.x << "," << g.y);
            // On the leg, in order, and the plane's height there.
            const double t = glm::dot(g - a, d) / glm::dot(d, d);
            REQUIRE(glm::length(a + t * d - g) < 1e-9);
            REQUIRE(t > lastT);
            lastT = t;
            REQUIRE(profile[n].elevation == Approx(plane(g)).margin(1e-9));
            // Interior samples lie on grid lines.
            if (n != legEnds[k] && n != legEnds[k + 1])
                REQUIRE(std::min(std::abs(g.x - std::round(g.x)), std::abs(g.y - std::round(g.y))) <
                        1e-9);
        }
        // The leg's end sample is the measured point.
        REQUIRE(profile[legEnds[k + 1]].elevation == Approx(points[k + 1].elevation).margin(1e-9));
        REQUIRE(profile[legEnds[k + 1]].lonDeg == Approx(points[k + 1].lonDeg).margin(1e-12));
        REQUIRE(profile[legEnds[k + 1]].latDeg == Approx(points[k + 1].latDeg).margin(1e-12));
    }
    REQUIRE(profile.front().elevation == Approx(points.front().elevation).margin(1e-9));

    // Distances: the exact geodesic between consecutive samples, accumulated; in sum
    // the measured legs' (the grid line is all but a geodesic over 2 km).
    REQUIRE(profile.front().distanceMeters == 0.0);
    for (std::size_t n = 1; n < profile.size(); ++n) {
        double s12 = 0;
        GeographicLib::GeodesicExact::WGS84().Inverse(profile[n - 1].latDeg, profile[n - 1].lonDeg,
                                                      profile[n].latDeg, profile[n].lonDeg, s12);
        REQUIRE(profile[n].distanceMeters - profile[n - 1].distanceMeters ==
                Approx(s12).margin(1e-6));
    }
    Measurement m;
    for (const MeasuredPoint& p : points) m.add(p);
    REQUIRE(profile.back().distanceMeters == Approx(m.totalGeodesicMeters()).epsilon(1e-6));

    SECTION("without geography, distances are world metres") {
        const PlainGeoReference plain;
        std::vector<MeasuredPoint> flat;
        for (const glm::dvec2 g : grid) flat.push_back(gridPoint(terrain, plain, g));
        const std::vector<ProfileSample> p = elevationProfile(terrain, plain, flat);
        REQUIRE(p.size() == profile.size());
        double meters = 0;
        for (std::size_t k = 0; k + 1 < grid.size(); ++k) {
            meters += 30.0 * glm::length(grid[k + 1] - grid[k]);
            REQUIRE(p[legEnds[k + 1]].distanceMeters == Approx(meters).epsilon(1e-12));
        }
        for (std::size_t n = 0; n < p.size(); ++n) REQUIRE(p[n].elevation == profile[n].elevation);
    }
}

TEST_CASE("Measurement: profile samples in holes are NaN, and leg ends equal picked points",
          "[measurement]") {
    const auto owned = makeRandomTerrain(96, 80, 11, 0.05);
    const Terrain terrain = owned.terrain();
    const HeightField& hf = terrain.heights;
    const LocalGeoReference geo(-8.01, -34.85, 3.0);
    auto hole = [&](int i, int j) {
        return std::isnan(hf.at(i, j)) || std::isnan(hf.at(i + 1, j)) ||
               std::isnan(hf.at(i, j + 1)) || std::isnan(hf.at(i + 1, j + 1));
    };
    // The points: pixels of a camera looking down on the terrain.
    const GeodeticPose pose{-8.01, -34.85, terrain.pyramid.root().max + 1500.0, 30.0, -90.0, 0.0};
    const Camera camera = cameraFromPose(World::flat(geo, terrain.frame), pose, 60.0, 40, 30);
    std::vector<MeasuredPoint> points;
    for (const glm::ivec2 px : {glm::ivec2{3, 4}, glm::ivec2{35, 26}, glm::ivec2{20, 2},
                                glm::ivec2{5, 28}, glm::ivec2{37, 3}, glm::ivec2{21, 15}}) {
        const auto s = pickImagePoint(terrain, World::flat(geo, terrain.frame), camera, px.x + 0.5,
                                      px.y + 0.5);
        if (s) points.push_back(measuredPoint(*s));
    }
    REQUIRE(points.size() >= 4);
    const std::vector<ProfileSample> profile = elevationProfile(terrain, geo, points);

    std::size_t end = 0;
    for (std::size_t k = 0; k + 1 < points.size(); ++k) {
        end += std::size_t(cellsCrossed(points[k].grid, points[k + 1].grid));
        REQUIRE(end < profile.size());
        INFO("leg " << k);
        REQUIRE(profile[end].elevation == Approx(points[k + 1].elevation).margin(1e-6));
    }
    REQUIRE(profile.size() == end + 1);

    int nan = 0, finite = 0;
    for (const ProfileSample& s : profile) {
        const glm::dvec2 g = gridOf(terrain, geo, s);
        // The cells the sample touches: one, two on an edge, four at a corner.
        std::vector<int> is, js;
        for (const auto& [x, cells, out] :
             {std::tuple{g.x, hf.cellsX(), &is}, {g.y, hf.cellsY(), &js}}) {
            const double r = std::round(x);
            if (std::abs(x - r) < 1e-7) {
                for (const int c : {int(r) - 1, int(r)})
                    if (c >= 0 && c < cells) out->push_back(c);
            } else {
                out->push_back(std::min(int(std::floor(x)), cells - 1));
            }
        }
        bool anyValid = false;
        for (const int i : is)
            for (const int j : js) {
                if (hole(i, j)) continue;
                anyValid = true;
                const double u = g.x - i, v = g.y - j;
                const double h00 = hf.at(i, j), h10 = hf.at(i + 1, j);
                const double h01 = hf.at(i, j + 1), h11 = hf.at(i + 1, j + 1);
                const double h = u >= v ? h00 + (h10 - h00) * u + (h11 - h10) * v
                                        : h00 + (h11 - h01) * u + (h01 - h00) * v;
                INFO("sample at " << g.x << "," << g.y << " in cell " << i << "," << j);
                REQUIRE(s.elevation == Approx(h).margin(1e-4));
            }
        if (anyValid) {
            ++finite;
        } else {
            REQUIRE(std::isnan(s.elevation));
            ++nan;
        }
    }
    REQUIRE(nan > 0);  // the path crosses holes
    REQUIRE(finite > nan);
}

TEST_CASE("Measurement: the profile CSV reads back to the samples bit for bit", "[measurement]") {
    auto owned = makeRandomTerrain(40, 30, 5, 0.0);
    // A hole across the first leg.
    for (int j = 12; j <= 17; ++j)
        for (int i = 18; i <= 22; ++i) owned.grid.set(i, j, NAN);
    owned.pyramid = OwnedPyramid(owned.grid.view(), 2);
    const Terrain terrain = owned.terrain();
    const LocalGeoReference geo(45.83, 6.86);
    std::vector<MeasuredPoint> points;
    for (const glm::dvec2 g : {glm::dvec2{0.3, 0.7}, glm::dvec2{38.6, 28.1}, glm::dvec2{2.2, 27.9}})
        points.push_back(gridPoint(terrain, geo, g));
    const std::vector<ProfileSample> profile = elevationProfile(terrain, geo, points);
    REQUIRE(profile.size() > 60);
    REQUIRE(profileCsv({}) == "distance_m,lon,lat,x,y,elevation\n");

    std::istringstream csv(profileCsv(profile));
    std::string line;
    REQUIRE(std::getline(csv, line));
    REQUIRE(line == "distance_m,lon,lat,x,y,elevation");
    std::size_t n = 0, empty = 0;
    for (; std::getline(csv, line); ++n) {
        REQUIRE(n < profile.size());
        const ProfileSample& s = profile[n];
        const double expected[] = {s.distanceMeters, s.lonDeg, s.latDeg,
                                   s.crs.x,          s.crs.y,  s.elevation};
        std::size_t start = 0;
        for (std::size_t f = 0; f < 6; ++f) {
            const std::size_t comma = f < 5 ? line.find(',', start) : line.size();
            REQUIRE(comma != std::string::npos);
            const std::string field = line.substr(start, comma - start);
            INFO("row " << n << " field " << f << ": '" << field << "'");
            if (std::isnan(expected[f])) {
                REQUIRE(field.empty());
                ++empty;
            } else {
                double x = 0;
                const auto r = std::from_chars(field.data(), field.data() + field.size(), x);
                REQUIRE(r.ec == std::errc());
                REQUIRE(r.ptr == field.data() + field.size());
                REQUIRE(x == expected[f]);
            }
            start = comma + 1;
        }
    }
    REQUIRE(n == profile.size());
    REQUIRE(empty > 0);  // holes were written as empty fields
}
