// The round Earth's rays (EarthRays.h, PrimaryEarthRays.h): the knot schedule, the
// Globe's maps against GeographicLib, and castPath against brute force over each
// segment's cells.
#include <cmath>
#include <cstdio>
#include <random>

#include <GeographicLib/Geocentric.hpp>
#include <catch2/catch.hpp>

#include <terracast/core/Camera.h>
#include <terracast/core/EarthRays.h>
#include <terracast/core/FrameCast.h>
#include <terracast/core/PrimaryEarthRays.h>
#include <terracast/core/Wgs84.h>

#include "TerrainFixtures.h"

using namespace terracast;

TEST_CASE("KnotSchedule: segmentOf finds the segment holding a depth, segments grow like sqrt",
          "[round]") {
    const LonLatGridGeography geography({7.0, 0.001, 46.0, -0.001}, 100);
    const auto globe = Globe::create(geography, 100, 100);
    for (const auto& [maxDir, use] :
         {std::pair{1.0, KnotSchedule::Use::View}, std::pair{1.4, KnotSchedule::Use::View},
          std::pair{6.0, KnotSchedule::Use::View}, std::pair{1.0, KnotSchedule::Use::Sight},
          std::pair{6.0, KnotSchedule::Use::Sight}}) {
        const KnotSchedule s = KnotSchedule::make(*globe, maxDir, use);
        REQUIRE(s.depth(0) == 0.0);
        for (const double z : {0.0, 1e-9, 1.0, 700.0, 712.0, 5e3, 1e5, 3e5, 1.2e7, 4e7}) {
            const int k = s.segmentOf(z);
            INFO("z " << z << " k " << k);
            REQUIRE(s.depth(k) <= z);
            REQUIRE(z < s.depth(k + 1));
        }
        // The sag of a segment at depth z: L² / (8 R_min) within the stated bound.
        for (const double z : {0.0, 1e3, 1e5, 3e5}) {
            const int k = s.segmentOf(z);
            const double length = (s.depth(k + 1) - s.depth(k)) * maxDir;  // world metres
            const double sag = length * length / (8.0 * 6335439.0);
            REQUIRE(sag <= s.sagBound(s.depth(k + 1), maxDir));
        }
    }
}

TEST_CASE(
    "KnotSchedule: a polyline through exact knots stays within sagBound of its ray, on lon/lat "
    "grids from the equator to 75 degrees, any heading and elevation",
    "[round]") {
    // What every walk relies on (EarthRays.h): at each depth z of segment k, the point
    // of the chord between the exact knots k and k + 1 lies within sagBound of the
    // ray's own point at z, in metres. Measured on ECEF points, so the grid's own
    // distortions (the meridians' convergence, the metres per column shrinking with
    // latitude) count as they do for the walk.
    double worstShare = 0.0;
    for (const double lat : {0.5, 30.0, 46.0, 60.0, 75.0}) {
        double worstHere = 0.0;
        // 3° square grids of 0.01° cells, their north edge at `lat` + 1.5°.
        const auto round = test::makeRoundTerrain(300, 300, 5, 0.0, 7.0, lat + 1.5, 0.01);
        const Terrain terrain = round->terrain();
        const Globe& globe = *round->globe;
        for (const auto& [refraction, use] :
             {std::pair{0.0, KnotSchedule::Use::View}, std::pair{0.13, KnotSchedule::Use::View},
              std::pair{0.13, KnotSchedule::Use::Sight}}) {
            for (const double heading : {0.0, 45.0, 90.0, 135.0, 200.0, 290.0}) {
                for (const double elevation : {-60.0, -2.0, -0.3, 0.0, 1.0}) {
                    const glm::dvec2 ll = round->lonLatAt(150.0, 150.0);
                    const glm::dvec3 origin =
                        wgs84::ecefFromLonLatHeight(glm::dvec3(ll, elevation < -10.0 ? 90e3 : 3e3));
                    const wgs84::Enu enu = wgs84::enuAt(ll.x, ll.y);
                    const double h = glm::radians(heading), e = glm::radians(elevation);
                    // Directions up to 1.4 long, as a wide view's corner rays are.
                    const glm::dvec3 dir =
                        1.4 * (enu.east * (std::sin(h) * std::cos(e)) +
                               enu.north * (std::cos(h) * std::cos(e)) + enu.up * std::sin(e));
                    const CurvedRay ray = CurvedRay::make(origin, dir, enu.up, refraction);
                    const KnotSchedule s = KnotSchedule::make(globe, ray.dirLength, use);
                    const double nearI = 150.0;
                    // Out to 300 km, or the grid's edge.
                    for (int k = 0; s.depth(k) * ray.dirLength < 300e3; ++k) {
                        const glm::dvec3 a = gridPointOf(terrain, ray, s.depth(k), nearI);
                        const glm::dvec3 b = gridPointOf(terrain, ray, s.depth(k + 1), nearI);
                        if (!(a.x > 0.0 && a.x < 299.0 && a.y > 0.0 && a.y < 299.0 && b.x > 0.0 &&
                              b.x < 299.0 && b.y > 0.0 && b.y < 299.0))
                            continue;
                        for (int q = 1; q < 16; ++q) {
                            const double f = q / 16.0;
                            const double z = s.depth(k) + f * (s.depth(k + 1) - s.depth(k));
                            const glm::dvec3 chord = a + f * (b - a);
                            const double off =
                                glm::length(globe.ecefAt(glm::dvec2(chord), chord.z) - ray.at(z));
                            const double share = off / s.sagBound(z, ray.dirLength);
                            INFO("lat " << lat << " heading " << heading << " elevation "
                                        << elevation << " k " << refraction << " depth "
                                        << z * ray.dirLength << " m: " << off << " m off");
                            REQUIRE(share <= 1.0);
                            worstShare = std::max(worstShare, share);
                            worstHere = std::max(worstHere, share);
                        }
                    }
                }
            }
        }
        std::printf("polyline at %.1f: worst sag %.2f of sagBound\n", lat, worstHere);
    }
    // The bound is not loose by more than a factor of 3 somewhere (it sets the cost).
    std::printf("polyline: worst sag %.2f of sagBound\n", worstShare);
    CHECK(worstShare > 0.33);
}

TEST_CASE("Globe: a lon/lat grid's ECEF equals GeographicLib's, and the inverse returns it",
          "[round]") {
    const LonLatGridGeography geography({-180.0, 1.0, 90.0, -1.0}, 361);  // a global grid
    const auto globe = Globe::create(geography, 361, 181);
    REQUIRE(globe->columnsPerTurn() == 360.0);
    REQUIRE(globe->maxAbsLatDeg() == Approx(90.0));
    REQUIRE(globe->mapErrorMeters() == 0.0);
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    for (int k = 0; k < 2000; ++k) {
        const glm::dvec2 g(u(rng) * 360.0, 0.5 + u(rng) * 179.0);
        const double h = -11000.0 + u(rng) * 20000.0;
        const glm::dvec3 p = globe->ecefAt(g, h);
        glm::dvec3 want;
        GeographicLib::Geocentric::WGS84().Forward(90.0 - g.y, -180.0 + g.x, h, want.x, want.y,
                                                   want.z);
        REQUIRE(glm::length(p - want) < 1e-6);
        const glm::dvec3 back = globe->gridFromEcef(p, g.x);
        REQUIRE(back.x == Approx(g.x).margin(1e-9));
        REQUIRE(back.y == Approx(g.y).margin(1e-9));
        REQUIRE(back.z == Approx(h).margin(1e-6));
    }
    // Across the antimeridian the column follows the reference column.
    const glm::dvec3 east = globe->ecefAt({359.9, 90.0}, 0.0);
    REQUIRE(globe->gridFromEcef(east, 1.0).x == Approx(-0.1).margin(1e-9));
    REQUIRE(globe->gridFromEcef(east, 359.0).x == Approx(359.9).margin(1e-9));
}

namespace {

/// A grid that is not a plain lon/lat grid (the Globe then builds its lattices):
/// rows and columns skewed and bent across a few degrees.
class BentGeography final : public GridGeography {
  public:
    glm::dvec2 lonLatFromGrid(glm::dvec2 g) const override {
        return {10.0 + 0.01 * g.x + 0.002 * g.y, 47.0 - 0.008 * g.y + 1e-5 * g.x * g.x};
    }
    glm::dvec2 gridFromLonLat(glm::dvec2) const override { return glm::dvec2(NAN); }
};

}  // namespace

TEST_CASE("Globe: ecefRow is ecefAt, row by row, on lon/lat grids and lattice grids", "[round]") {
    const LonLatGridGeography lonLat({-30.0, 0.25, 60.0, -0.25}, 300);
    const BentGeography bent;
    for (const GridGeography* geography :
         {static_cast<const GridGeography*>(&lonLat), static_cast<const GridGeography*>(&bent)}) {
        const auto globe = Globe::create(*geography, 300, 240);
        INFO((geography == &lonLat ? "lon/lat grid" : "lattice grid"));
        std::vector<glm::dvec3> row(300);
        for (const int j : {0, 1, 77, 120, 239}) {
            for (const auto& [i0, count] : {std::pair{0, 300}, std::pair{13, 101}}) {
                globe->ecefRow(j, i0, count, row.data());
                for (int k = 0; k < count; ++k)
                    REQUIRE(glm::length(row[std::size_t(k)] -
                                        globe->ecefAt(glm::dvec2(i0 + k, j), 0.0)) < 1e-6);
            }
        }
    }
}

namespace {

/// A fine grid that is not a lon/lat grid: 30 m cells or so, skewed and bent, as
/// wide as the 16384² DEM.
class FineBentGeography final : public GridGeography {
  public:
    glm::dvec2 lonLatFromGrid(glm::dvec2 g) const override {
        return {8.0 + 3.7e-4 * g.x + 2e-5 * g.y, 46.0 - 2.7e-4 * g.y + 1e-10 * g.x * g.x};
    }
    glm::dvec2 gridFromLonLat(glm::dvec2) const override { return glm::dvec2(NAN); }
};

}  // namespace

TEST_CASE(
    "Globe: squaredDistanceRow is ecefRow's squared distances to a fraction of a square "
    "metre, across a wide fine grid",
    "[round]") {
    const FineBentGeography fine;
    const LonLatGridGeography lonLat({-30.0, 0.25, 60.0, -0.25}, 300);
    struct Case {
        const GridGeography* geography;
        int width, height;
        double tolerance;  // square metres
    };
    // 10 m² is 0.7 µm of the viewshed filter's drop (1 − k) d² / 2R, whose grid is floats
    // rounded by up to 0.5 mm.
    for (const Case c : {Case{&fine, 16384, 16384, 10.0}, Case{&lonLat, 300, 240, 1e-3}}) {
        const auto globe = Globe::create(*c.geography, c.width, c.height);
        INFO((c.geography == &fine ? "fine lattice grid" : "lon/lat grid"));
        std::vector<glm::dvec3> row(std::size_t(c.width));
        std::vector<double> squared(std::size_t(c.width));
        double worst = 0.0;
        for (const glm::dvec2 fromGrid :
             {glm::dvec2(0.5 * c.width, 0.5 * c.height), glm::dvec2(3.0, c.height - 2.0)}) {
            const glm::dvec3 from = globe->ecefAt(fromGrid, 0.0);
            for (const int j : {0, 1, c.height / 3, c.height / 2, c.height - 1}) {
                for (const auto& [i0, count] :
                     {std::pair{0, c.width}, std::pair{13, c.width / 3}}) {
                    globe->ecefRow(j, i0, count, row.data());
                    globe->squaredDistanceRow(j, i0, count, from, squared.data());
                    for (int k = 0; k < count; ++k) {
                        const glm::dvec3 d = row[std::size_t(k)] - from;
                        worst = std::max(worst, std::abs(squared[std::size_t(k)] - glm::dot(d, d)));
                    }
                }
            }
        }
        INFO("largest difference " << worst << " m²");
        CHECK(worst < c.tolerance);
    }
}

TEST_CASE(
    "PrimaryEarthRays: every blended knot a walk can use lies within 1.5 tolerances of the "
    "exact one, from space too",
    "[round]") {
    // The GPU pass pads its boxes by 1.5 times the knots' tolerance, 2 cm + 4e-6 t
    // (BoxCut.cpp): a blend further off can start a ray past its hit. From space a
    // lattice cell spans hundreds of kilometres; a quadratic blend checked at its
    // centre alone was 25 tolerances off between (the bench's views of the globe).
    const auto r = test::makeRoundTerrain(361, 181, 11u, 0.0, -180.0, 90.0, 1.0);
    const Terrain terrain = r->terrain(1.0, 0.13);
    const World world = r->world(terrain);
    const Globe& globe = *terrain.globe;
    const MinMax root = terrain.pyramid.root();
    struct View {
        GeodeticPose pose;
        double fov;
    };
    const View views[] = {{{0.0, 0.0, 12.05e6, 0.0, -90.0, 0.0}, 45.0},
                          {{0.0, 0.0, 26.87e6, 0.0, -90.0, 0.0}, 45.0},
                          {{40.0, 20.0, 3e6, 30.0, -40.0, 0.0}, 60.0},
                          {{-70.0, 170.0, 400e3, 200.0, -10.0, 0.0}, 90.0}};
    constexpr int kStride = 5;  // pixels
    for (const View& v : views) {
        const Camera cam = cameraFromPose(world, v.pose, v.fov, 1280, 720);
        const PrimaryEarthRays rays(terrain, cam);
        const double nearI = globe.gridFromEcef(cam.position).x;
        const int step = PrimaryEarthRays::kStep;
        std::size_t checked = 0, exact = 0;
        double worst = 0;
        for (int cy = 0; cy * step < cam.height; ++cy)
            for (int cx = 0; cx * step < cam.width; ++cx) {
                PrimaryEarthRays::Cell cell(rays, cx, cy);
                const KnotSchedule& s = cell.schedule();
                for (int y = cy * step; y < std::min(cam.height, (cy + 1) * step); y += kStride)
                    for (int x = cx * step; x < std::min(cam.width, (cx + 1) * step);
                         x += kStride) {
                        const CurvedRay ray = rays.ray(x + 0.5, y + 0.5);
                        const PrimaryEarthRays::Segments segments(rays, cell, x + 0.5, y + 0.5);
                        double zIn = 0, zOut = 0;
                        if (!rays.bounds().clip(ray, s, zIn, zOut)) continue;
                        for (int k = s.segmentOf(zIn); s.depth(k) <= zOut; ++k) {
                            const glm::dvec3 e = gridPointOf(terrain, ray, s.depth(k), nearI);
                            // Knots over the grid, in its heights' shell: where walks go.
                            if (!(e.z > root.min - 100.0 && e.z < root.max + 100.0 && e.y > 0.0 &&
                                  e.y < 180.0))
                                continue;
                            bool blended = false;
                            const glm::dvec3 b = segments.knotAt(k, &blended);
                            if (!blended) {
                                ++exact;
                                continue;
                            }
                            const double err = glm::length(globe.ecefAt(glm::dvec2(b), b.z) -
                                                           globe.ecefAt(glm::dvec2(e), e.z));
                            const double tolerance = 0.02 + 4e-6 * s.depth(k) * ray.dirLength;
                            worst = std::max(worst, err / tolerance);
                            ++checked;
                        }
                    }
            }
        INFO("camera at " << v.pose.heightMeters << " m: " << checked << " blended knots, " << exact
                          << " exact; worst " << worst << " tolerances");
        CHECK(checked + exact > 500);
        CHECK(worst <= 1.5);
    }
}

namespace {

/// The first hit along a round-Earth ray by brute force: for each segment in
/// order, every cell's triangles against the segment's grid ray over its depth
/// range (and every copy of a wrapping grid).
struct BruteHit {
    Hit hit;
    int segment = -1;
};
BruteHit bruteForcePath(const Terrain& terrain, const RaySegments& segments, const KnotSchedule& s,
                        double zStart, double zEnd, double dirLength) {
    const double period = terrain.globe->columnsPerTurn();
    for (int k = s.segmentOf(zStart); s.depth(k) <= zEnd; ++k) {
        GridRay seg;
        if (!segments.segment(k, seg)) continue;
        const double t0 = std::max(zStart - s.depth(k), 0.0);
        const double t1 = std::min(s.depth(k + 1), zEnd) - s.depth(k);
        Hit best;
        for (int n = -1; n <= (period > 0 ? 1 : -1) + 1; ++n) {
            if (period <= 0 && n != 0) continue;
            GridRay copy = seg;
            copy.origin.x = float(double(seg.origin.x) - double(n) * period);
            for (int j = 0; j < terrain.heights.cellsY(); ++j)
                for (int i = 0; i < terrain.heights.cellsX(); ++i) {
                    const Hit h = intersectCell(terrain.heights, copy, i, j);
                    if (h.valid() && h.t >= float(t0) && h.t <= float(t1) && h.t < best.t) best = h;
                }
        }
        if (best.valid()) {
            best.t = float((s.depth(k) + double(best.t)) * dirLength);
            return {best, k};
        }
    }
    return {};
}

}  // namespace

TEST_CASE("castPath: grid and pyramid walks equal brute force over each segment's cells",
          "[round]") {
    // A small random terrain with holes on a lon/lat grid in the Alps, exaggerated so
    // that rays cross many segments over it; and a wrapping global grid.
    for (const bool global : {false, true}) {
        INFO((global ? "global grid" : "Alps grid"));
        const auto owned = global ? test::makeRoundTerrain(37, 19, 3, 0.05, -180.0, 90.0, 10.0)
                                  : test::makeRoundTerrain(40, 30, 4, 0.05, 7.0, 46.0, 0.01);
        const Terrain terrain = owned->terrain(global ? 20.0 : 5.0, 0.13);
        const World world = owned->world(terrain);
        std::mt19937 rng(17);
        std::uniform_real_distribution<double> u(0.0, 1.0);
        int hits = 0;
        for (int k = 0; k < 40; ++k) {
            const glm::dvec2 ll = owned->lonLatAt(u(rng) * 39, u(rng) * 18);
            const double high =
                global ? 2e6 + 1e7 * u(rng) : terrain.pyramid.root().max * 5 + 3000 * u(rng);
            // Heights in the exaggerated world: the pose's height is before exaggeration.
            const GeodeticPose pose{ll.y,
                                    ll.x,
                                    high / terrain.frame.exaggeration,
                                    360 * u(rng),
                                    global ? -90 + 40 * u(rng) : -3 - 30 * u(rng),
                                    0.0};
            const Camera cam = cameraFromPose(world, pose, global ? 60.0 : 40.0, 8, 6);
            const PrimaryEarthRays rays(terrain, cam);
            for (int y = 0; y < cam.height; ++y)
                for (int x = 0; x < cam.width; ++x) {
                    PrimaryEarthRays::Cell cell(rays, PrimaryEarthRays::cellOf(x + 0.5),
                                                PrimaryEarthRays::cellOf(y + 0.5));
                    TraversalStats stats;
                    const PathHit g =
                        rays.cast(cell, x + 0.5, y + 0.5, 0.0, Traversal::Grid, stats);
                    const PathHit p =
                        rays.cast(cell, x + 0.5, y + 0.5, 0.0, Traversal::Pyramid, stats);
                    const PrimaryEarthRays::Segments segs(rays, cell, x + 0.5, y + 0.5);
                    double zIn = 0, zOut = 0;
                    BruteHit brute;
                    if (rays.bounds().clip(segs.ray(), cell.schedule(), zIn, zOut))
                        brute = bruteForcePath(terrain, segs, cell.schedule(), zIn, zOut,
                                               segs.ray().dirLength);
                    INFO("camera " << k << " pixel " << x << "," << y);
                    REQUIRE(g.hit.valid() == brute.hit.valid());
                    REQUIRE(p.hit.valid() == brute.hit.valid());
                    if (!brute.hit.valid()) continue;
                    ++hits;
                    REQUIRE(g.on.segment == brute.segment);
                    REQUIRE(p.on.segment == brute.segment);
                    REQUIRE(g.hit.i == brute.hit.i);
                    REQUIRE(g.hit.j == brute.hit.j);
                    REQUIRE(g.hit.triangle == brute.hit.triangle);
                    REQUIRE(g.hit.t == Approx(brute.hit.t).epsilon(1e-6));
                    REQUIRE(p.hit.t == g.hit.t);
                    // Starting from any depth up to the hit gives the same hit.
                    const double tStart = u(rng) * double(g.hit.t);
                    const PathHit late =
                        rays.cast(cell, x + 0.5, y + 0.5, tStart, Traversal::Pyramid, stats, 0);
                    REQUIRE(late.hit.t == g.hit.t);
                    REQUIRE(late.on.segment == g.on.segment);
                }
        }
        REQUIRE(hits > 150);
    }
}

namespace {
/// Two straight segments meeting at a knot over grid point `q`, the first ending
/// `gap` metres above the surface there and the second starting `gap` below it: the
/// float rounding of two real segments at a crossing within their rounding of a knot.
class CrackedSegments : public RaySegments {
  public:
    CrackedSegments(const KnotSchedule& schedule, glm::dvec2 q, double ground, double gap)
        : _schedule(schedule), _q(q), _ground(ground), _gap(gap) {}
    bool segment(int k, GridRay& ray) const override {
        if (k > 1) return false;
        // Steep, so each segment alone stays on its side of the surface near q.
        const double length = _schedule.depth(k + 1) - _schedule.depth(k);
        const glm::dvec3 dir = glm::dvec3(0.2, 0.1, -2000.0) / length;
        const glm::dvec3 knot(_q, _ground + (k == 0 ? _gap : -_gap));
        const glm::dvec3 origin = k == 0 ? knot - length * dir : knot;
        ray = {glm::vec3(origin), glm::vec3(dir)};
        return true;
    }

  private:
    const KnotSchedule& _schedule;
    glm::dvec2 _q;
    double _ground, _gap;
};
}  // namespace

TEST_CASE("castPath: a crossing between two segments at their knot is a hit there, not a tunnel",
          "[round]") {
    const auto owned = test::makeRoundTerrain(40, 30, 4, 0.0, 7.0, 46.0, 0.01);
    const Terrain terrain = owned->terrain(1.0, 0.13);
    const double dirLength = 1000.0;
    const KnotSchedule schedule =
        KnotSchedule::make(*terrain.globe, dirLength, KnotSchedule::Use::View);
    const glm::dvec2 q(20.3, 15.6);
    const double ground = *surfaceHeight(terrain.heights, q.x, q.y);
    const CrackedSegments cracked(schedule, q, ground, 5e-4);
    for (const Traversal traversal : {Traversal::Grid, Traversal::Pyramid}) {
        TraversalStats stats;
        // Neither segment crosses the surface by itself...
        for (int k = 0; k < 2; ++k) {
            GridRay seg;
            REQUIRE(cracked.segment(k, seg));
            const float length = float(schedule.depth(k + 1) - schedule.depth(k));
            REQUIRE_FALSE(castRay(terrain, seg, traversal, 0.0f, stats, -1, length).valid());
        }
        // ... but the path does, at the knot.
        const PathHit hit = castPath(terrain, cracked, schedule, dirLength, 0.0, schedule.depth(2),
                                     traversal, stats);
        REQUIRE(hit.hit.valid());
        REQUIRE(hit.on.segment == 1);
        REQUIRE(hit.hit.t == float(schedule.depth(1) * dirLength));
        REQUIRE(hit.hit.i == 20);
        REQUIRE(hit.hit.j == 15);
        // The same from a start up to the knot; none from past it.
        REQUIRE(castPath(terrain, cracked, schedule, dirLength, schedule.depth(1),
                         schedule.depth(2), traversal, stats)
                    .hit.t == hit.hit.t);
        REQUIRE_FALSE(castPath(terrain, cracked, schedule, dirLength, 1.01 * schedule.depth(1),
                               schedule.depth(2), traversal, stats)
                          .hit.valid());
    }
}

TEST_CASE("wgs84: normalHeightFromEcef is GeographicLib's inverse, near the ground and far above",
          "[round]") {
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    double worstAngle = 0, worstHeight = 0;
    for (int k = 0; k < 20000; ++k) {
        const double lon = -180.0 + 360.0 * u(rng);
        // A tenth of the points at a pole or the equator exactly.
        const double lat = k % 10 == 0 ? (k % 20 == 0 ? 90.0 : 0.0) * (k % 40 == 0 ? -1 : 1)
                                       : -90.0 + 180.0 * u(rng);
        const double h = k % 3 == 0 ? 2e4 + 2e7 * u(rng) : -12000.0 + 31999.0 * u(rng);
        glm::dvec3 x;
        GeographicLib::Geocentric::WGS84().Forward(lat, lon, h, x.x, x.y, x.z);
        const wgs84::NormalHeight nh = wgs84::normalHeightFromEcef(x);
        const glm::dvec3 want = wgs84::normalAt(lon, lat);
        const double angle = glm::length(glm::cross(nh.normal, want));
        worstAngle = std::max(worstAngle, angle);
        worstHeight = std::max(worstHeight, std::abs(nh.heightMeters - h));
        INFO("lon " << lon << " lat " << lat << " h " << h);
        REQUIRE(std::abs(glm::length(nh.normal) - 1.0) < 1e-14);
        REQUIRE(angle < 1e-12);  // 6 µm on the ground
        REQUIRE(std::abs(nh.heightMeters - h) < 1e-6 * (1.0 + std::abs(h) / 1e6));
    }
    INFO("worst angle " << worstAngle << " rad, worst height " << worstHeight << " m");
    CHECK(worstAngle < 1e-12);
}
