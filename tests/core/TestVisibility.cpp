// Sight lines and viewsheds (Visibility.h) against a brute-force oracle: the line
// sampled densely over the surface (the cells' two triangles, surfaceHeight), on
// the flat Earth's grid and along the round Earth's straight ECEF chord.
#include <cmath>
#include <cstdio>
#include <random>

#include <catch2/catch.hpp>

#include <terracast/core/HeightField.h>
#include <terracast/core/Visibility.h>

#include "TerrainFixtures.h"

using namespace terracast;
using namespace terracast::test;

namespace {

/// The least height of the line from A to B (world points) above the surface over
/// its interior, sampled `samples` times (the end's last 1e-6 left out, as the
/// sight line does). NaN-free: samples over holes are skipped.
double denseClearance(const Terrain& terrain, const World& world, glm::dvec3 a, glm::dvec3 b,
                      int samples = 20000) {
    double least = std::numeric_limits<double>::infinity();
    for (int k = 1; k < samples; ++k) {
        const double f = double(k) / samples;
        if (f > 1.0 - 1e-6) break;
        const glm::dvec3 grid = world.gridFromWorld(a + f * (b - a));
        const auto ground = surfaceHeight(terrain.heights, grid.x, grid.y);
        if (!ground) continue;
        least = std::min(least, grid.z - *ground);
    }
    return least;
}

glm::dvec3 above(const Terrain& terrain, const World& world, glm::dvec2 grid, double h) {
    const auto p = pointAboveGround(terrain, world, grid, h);
    REQUIRE(p.has_value());
    return *p;
}

struct Tally {
    int lines = 0, decided = 0, agree = 0;
};

/// Random sight lines from eyes 2 m over the surface to points on it: where the
/// dense oracle is clear of grazing (|clearance| > 5 cm), SightLine must agree.
Tally compareWithOracle(const Terrain& terrain, const World& world, unsigned seed, int count) {
    const int w = terrain.heights.width(), h = terrain.heights.height();
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> ui(0.0, w - 1.0), uj(0.0, h - 1.0);
    const HoleTiles holes(terrain.heights);
    Tally t;
    while (t.lines < count) {
        const glm::dvec2 ga(ui(rng), uj(rng)), gb(std::round(ui(rng)), std::round(uj(rng)));
        if (!surfaceHeight(terrain.heights, ga.x, ga.y) ||
            !surfaceHeight(terrain.heights, gb.x, gb.y))
            continue;
        ++t.lines;
        const glm::dvec3 a = above(terrain, world, ga, 2.0), b = above(terrain, world, gb, 0.0);
        const double oracle = denseClearance(terrain, world, a, b);
        if (std::abs(oracle) < 0.05) continue;
        ++t.decided;
        TraversalStats stats;
        const bool clear = SightLine(terrain, holes, world, a, b).clear(stats);
        if (clear == (oracle > 0.0))
            ++t.agree;
        else
            std::fprintf(stderr,
                         "line %.3f,%.3f -> %.0f,%.0f: oracle clearance %.3f, SightLine %s\n", ga.x,
                         ga.y, gb.x, gb.y, oracle, clear ? "clear" : "blocked");
    }
    return t;
}

}  // namespace

TEST_CASE("a sight line is blocked exactly where the dense oracle says, on the flat Earth",
          "[visibility]") {
    const OwnedTerrain owned = makeRandomTerrain(96, 80, 7, 0.03);
    const Terrain terrain = owned.terrain();
    const PlainGeoReference geo;
    const World world = World::flat(geo, terrain.frame);
    const Tally t = compareWithOracle(terrain, world, 11, 400);
    CHECK(t.decided > 300);
    CHECK(t.agree == t.decided);
}

TEST_CASE("a sight line on the round Earth without refraction is the straight ECEF chord",
          "[visibility]") {
    // 0.01° cells (about 1.1 km): lines of up to 100 km, where the chord sags
    // hundreds of metres below a flat-Earth line.
    const auto owned = makeRoundTerrain(96, 80, 5, 0.02, 7.0, 46.0, 0.01);
    const Terrain terrain = owned->terrain(1.0, 0.0);
    const World world = owned->world(terrain);
    const Tally t = compareWithOracle(terrain, world, 3, 300);
    CHECK(t.decided > 200);
    CHECK(t.agree == t.decided);
}

TEST_CASE("refraction only lifts a sight line: what is seen without it is seen with it",
          "[visibility]") {
    const auto owned = makeRoundTerrain(96, 80, 9, 0.0, 7.0, 46.0, 0.01);
    const Terrain geometric = owned->terrain(1.0, 0.0), refracted = owned->terrain(1.0, 0.13);
    const World wg = owned->world(geometric), wr = owned->world(refracted);
    ViewshedRequest request;
    request.observerGrid = {20.5, 30.25};
    request.observerHeightMeters = 5.0;
    const std::vector<float> g = viewshed(geometric, wg, request);
    const std::vector<float> r = viewshed(refracted, wr, request);
    int seenG = 0, seenR = 0, lost = 0;
    for (std::size_t p = 0; p < g.size(); ++p) {
        seenG += g[p] == 1.0f;
        seenR += r[p] == 1.0f;
        lost += g[p] == 1.0f && r[p] != 1.0f;
    }
    CHECK(lost == 0);
    CHECK(seenR > seenG);  // at 1 km cells refraction shows more
}

TEST_CASE("a sight line's profile holds its least clearance", "[visibility]") {
    const OwnedTerrain owned = makeRandomTerrain(64, 64, 21, 0.0);
    const Terrain terrain = owned.terrain();
    const PlainGeoReference geo;
    const World world = World::flat(geo, terrain.frame);
    std::mt19937 rng(4);
    std::uniform_real_distribution<double> u(0.0, 63.0);
    const HoleTiles holes(terrain.heights);
    for (int k = 0; k < 40; ++k) {
        const glm::dvec3 a = above(terrain, world, {u(rng), u(rng)}, 30.0);
        const glm::dvec3 b = above(terrain, world, {u(rng), u(rng)}, 10.0);
        const std::vector<SightProfilePoint> profile =
            SightLine(terrain, holes, world, a, b).profile();
        REQUIRE(profile.size() >= 2);
        CHECK(profile.front().fraction == 0.0);
        CHECK(profile.back().fraction == Approx(1.0));
        double least = std::numeric_limits<double>::infinity();
        for (std::size_t q = 0; q < profile.size(); ++q) {
            if (q > 0) CHECK(profile[q].fraction > profile[q - 1].fraction);
            if (profile[q].fraction > 0.0)
                least = std::min(least, profile[q].lineHeight - profile[q].terrainHeight);
        }
        // The dense samples never find less than the breakpoints (the surface is
        // straight between them), and find about as little.
        const double dense = denseClearance(terrain, world, a, b, 50000);
        CHECK(dense >= least - 1e-4);
        CHECK(dense <= least + 0.05);
    }
}

TEST_CASE("over a plane every sample is visible, and beyond --max-distance none is tested",
          "[visibility]") {
    const OwnedTerrain owned = makePlaneTerrain(40, 30, 100.0, 0.5, -0.25);
    const Terrain terrain = owned.terrain();
    const PlainGeoReference geo;
    const World world = World::flat(geo, terrain.frame);
    ViewshedRequest request;
    request.observerGrid = {10, 10};
    ViewshedStats stats;
    const std::vector<float> all = viewshed(terrain, world, request, &stats);
    CHECK(stats.targets == 40u * 30u);
    CHECK(stats.visible == stats.targets);
    request.maxDistanceMeters = 300.0;  // 10 cells of 30 m
    const std::vector<float> near = viewshed(terrain, world, request, &stats);
    for (int j = 0; j < 30; ++j)
        for (int i = 0; i < 40; ++i) {
            const double d = 30.0 * std::hypot(i - 10.0, j - 10.0);
            const float v = near[std::size_t(j) * 40 + std::size_t(i)];
            if (d < 299.0) CHECK(v == 1.0f);
            if (d > 301.0) CHECK(std::isnan(v));
        }
}

TEST_CASE("a viewshed is its sight lines, and min-height is the least height that is seen",
          "[visibility]") {
    const OwnedTerrain owned = makeRandomTerrain(48, 40, 13, 0.02);
    const Terrain terrain = owned.terrain();
    const PlainGeoReference geo;
    const World world = World::flat(geo, terrain.frame);
    ViewshedRequest request;
    request.observerGrid = {30.5, 12.5};
    request.observerHeightMeters = 3.0;
    REQUIRE(surfaceHeight(terrain.heights, 30.5, 12.5));
    const std::vector<float> visible = viewshed(terrain, world, request);
    request.mode = ViewshedMode::MinHeight;
    const std::vector<float> need = viewshed(terrain, world, request);
    const glm::dvec3 eye = above(terrain, world, request.observerGrid, 3.0);
    const HoleTiles holes(terrain.heights);
    int hidden = 0;
    TraversalStats stats;
    for (int j = 0; j < 40; ++j)
        for (int i = 0; i < 48; ++i) {
            const std::size_t p = std::size_t(j) * 48 + std::size_t(i);
            if (std::isnan(terrain.heights.at(i, j))) {
                CHECK(std::isnan(visible[p]));
                CHECK(std::isnan(need[p]));
                continue;
            }
            const auto target = [&](double h) {
                return world.worldFromGrid(glm::dvec3(i, j, terrain.heights.at(i, j) + h));
            };
            const bool seen = SightLine(terrain, holes, world, eye, target(0.0)).clear(stats);
            CHECK(visible[p] == (seen ? 1.0f : 0.0f));
            CHECK((need[p] == 0.0f) == seen);
            if (seen) continue;
            ++hidden;
            REQUIRE(std::isfinite(need[p]));
            const auto at = [&](double h) {
                return SightLine(terrain, holes, world, eye, target(h)).clear(stats);
            };
            CHECK(at(double(need[p]) + 1e-4));
            CHECK_FALSE(at(double(need[p]) - 0.006));
        }
    CHECK(hidden > 100);
}

namespace {

/// The round-Earth viewshed from `observer` (`eyeHeight` over the ground) on a
/// width × height grid against every target's exact SightLine; returns its stats,
/// checks as it goes.
ViewshedStats checkViewshedAgainstSightLines(double cellDeg, double holeFraction, double k,
                                             glm::dvec2 observer, int width = 96, int height = 80,
                                             double eyeHeight = 150.0) {
    INFO("cell " << cellDeg << "°, holes " << holeFraction << ", k " << k << ", observer "
                 << observer.x << "," << observer.y << ", " << width << " × " << height);
    const auto owned = makeRoundTerrain(width, height, 17, holeFraction, 7.0, 46.0, cellDeg);
    const Terrain terrain = owned->terrain(1.0, k);
    const World world = owned->world(terrain);
    ViewshedRequest request;
    request.observerGrid = observer;
    request.observerHeightMeters = eyeHeight;
    REQUIRE(surfaceHeight(terrain.heights, observer.x, observer.y));
    ViewshedStats stats;
    const std::vector<float> fast = viewshed(terrain, world, request, &stats);
    // The byte per sample of visibleViewshed is the same raster.
    const std::vector<std::uint8_t> bytes = visibleViewshed(terrain, world, request);
    REQUIRE(bytes.size() == fast.size());
    for (std::size_t p = 0; p < fast.size(); ++p)
        REQUIRE(bytes[p] == (std::isnan(fast[p]) ? VisibleCodes::kNone
                             : fast[p] > 0.0f    ? VisibleCodes::kVisible
                                                 : VisibleCodes::kHidden));
    const HoleTiles holes(terrain.heights);
    const SightOrigin eye =
        SightOrigin::at(terrain, world, above(terrain, world, observer, eyeHeight));
    int disagree = 0, hidden = 0;
    TraversalStats traversal;
    for (int j = 0; j < height; ++j)
        for (int i = 0; i < width; ++i) {
            const float v = fast[std::size_t(j) * std::size_t(width) + std::size_t(i)];
            if (std::isnan(terrain.heights.at(i, j))) {
                CHECK(std::isnan(v));
                continue;
            }
            const SightLine line(terrain, holes, world, eye,
                                 world.worldFromGrid(glm::dvec3(i, j, terrain.heights.at(i, j))),
                                 glm::dvec2(i, j));
            const bool clear = line.clear(traversal);
            hidden += !clear;
            if (v == (clear ? 1.0f : 0.0f)) continue;
            ++disagree;
            // Where it does not, what the line's profile says (the least clearance
            // before its last 5 cm).
            double least = std::numeric_limits<double>::infinity();
            for (const SightProfilePoint& p : line.profile())
                if (p.fraction > 0.0 && !std::isnan(p.terrainHeight) &&
                    p.distanceMeters < line.lengthMeters() - 0.05)
                    least = std::min(least, p.lineHeight - p.terrainHeight);
            std::fprintf(stderr, "target %d,%d: exact %s over %.1f m, least clearance %.4f m\n", i,
                         j, clear ? "clear" : "blocked", line.lengthMeters(), least);
        }
    std::fprintf(stderr,
                 "cell %g, holes %g, k %g, observer %g,%g: %llu targets, %d hidden, "
                 "%llu on the exact line, %llu by block bounds, %d disagree\n",
                 cellDeg, holeFraction, k, observer.x, observer.y,
                 static_cast<unsigned long long>(stats.targets), hidden,
                 static_cast<unsigned long long>(stats.exactFallbacks),
                 static_cast<unsigned long long>(stats.blockBounded), disagree);
    CHECK(disagree == 0);
    CHECK(hidden > 500);
    CHECK(hidden < int(stats.targets) - 500);
    CHECK(stats.exactFallbacks < stats.targets / 20);  // the filter decides
    // On cells of tens of metres most bounds are their block's (on 1.1 km cells the
    // blocks are too wide, and those bounds per target).
    if (cellDeg < 0.001) CHECK(stats.blockBounded > stats.targets / 2);
    if (cellDeg >= 0.01) CHECK(stats.blockBounded < stats.targets / 2);
    return stats;
}

}  // namespace

TEST_CASE("on the round Earth a viewshed decides every target as its exact sight line does",
          "[visibility]") {
    // The viewshed's flat-grid filter against the exact walk, target by target, on
    // 1.1 km, 110 m and 33 m cells (lines of up to 120 km, 12 km and 4 km), with and
    // without holes and refraction; the bounds per target and per block. Not one
    // target may differ: the filter's margins hold from the observer to the exact
    // walk's stop, and past it, over the target's own triangle, the line is not
    // tested (while every line ended on the surface, its float rounding there made
    // grazing ones a toss-up between the two).
    for (const double cellDeg : {0.01, 0.001, 0.0003})
        for (const double holeFraction : {0.0, 0.03})
            for (const double k : {0.0, 0.13}) {
                checkViewshedAgainstSightLines(cellDeg, holeFraction, k, {40.5, 30.25});
                checkViewshedAgainstSightLines(cellDeg, holeFraction, k, {4.5, 74.75});
            }
}

TEST_CASE("on the round Earth whole blocks hidden by one obstruction are what their lines say",
          "[visibility]") {
    // A low observer on 33 m cells: most targets lie behind ridges, and many of
    // those are found hidden a block at a time (CurvedEarthFilter::blockHidden);
    // every target is still checked against its exact line, with and without holes
    // (near holes, which are on nearly every line here, blocks are not tried).
    for (const double holeFraction : {0.0, 0.03}) {
        const ViewshedStats stats = checkViewshedAgainstSightLines(0.0003, holeFraction, 0.13,
                                                                   {100.5, 90.25}, 224, 192, 10.0);
        if (holeFraction == 0.0) CHECK(stats.blockHidden > stats.targets / 10);
    }
}

TEST_CASE("on the round Earth the horizon's spans change no verdict, from a corner and a low eye",
          "[visibility]") {
    // The horizon (SightHorizon) has most of each line walked in part only: from
    // the highest samples near two corners of the grid (its wedges cut by the
    // grid's edges) and with eyes 5 cm and 10 m over the ground, every target is
    // still its exact line's (checkViewshedAgainstSightLines).
    const auto owned = makeRoundTerrain(224, 192, 17, 0.0, 7.0, 46.0, 0.0003);
    const HeightField& hf = owned->owned.grid.view();
    auto highestIn = [&](int i0, int j0, int i1, int j1) {
        glm::dvec2 best(i0, j0);
        for (int j = j0; j < j1; ++j)
            for (int i = i0; i < i1; ++i)
                if (hf.at(i, j) > hf.at(int(best.x), int(best.y))) best = glm::dvec2(i, j);
        return best;
    };
    for (const glm::dvec2 observer : {highestIn(0, 0, 24, 24), highestIn(200, 168, 224, 192)})
        for (const double eye : {0.05, 10.0}) {
            const ViewshedStats stats =
                checkViewshedAgainstSightLines(0.0003, 0.0, 0.13, observer, 224, 192, eye);
            CHECK(stats.traversal.horizonSpans > 1000);  // walked in part: thousands
        }
}

TEST_CASE("on the flat Earth the horizon's spans change no verdict, with holes", "[visibility]") {
    // The flat Earth's viewshed walks each exact straight line only outside the
    // span its horizon (SightHorizon) has clear: every target is still what its
    // line, walked whole and profiled near holes, says.
    for (const double holes : {0.0, 0.02}) {
        const OwnedTerrain owned = makeRandomTerrain(160, 140, 29, holes);
        const Terrain terrain = owned.terrain();
        const PlainGeoReference geo;
        const World world = World::flat(geo, terrain.frame);
        const HoleTiles holeTiles(terrain.heights);
        for (const glm::dvec2 observer : {glm::dvec2(80.5, 70.25), glm::dvec2(3.25, 2.5)}) {
            if (!surfaceHeight(terrain.heights, observer.x, observer.y)) continue;
            ViewshedRequest request;
            request.observerGrid = observer;
            request.observerHeightMeters = 30.0;
            ViewshedStats stats;
            const std::vector<float> v = viewshed(terrain, world, request, &stats);
            const glm::dvec3 eye = above(terrain, world, observer, 30.0);
            TraversalStats traversal;
            int seen = 0, disagree = 0;
            for (int j = 0; j < 140; ++j)
                for (int i = 0; i < 160; ++i) {
                    const float ground = terrain.heights.at(i, j);
                    if (std::isnan(ground)) continue;
                    const bool clear =
                        SightLine(terrain, holeTiles, world, eye,
                                  world.worldFromGrid(glm::dvec3(i, j, double(ground))))
                            .clear(traversal);
                    seen += clear;
                    disagree += v[std::size_t(j) * 160 + std::size_t(i)] != (clear ? 1.0f : 0.0f);
                }
            INFO("holes " << holes << ", observer " << observer.x << "," << observer.y << ": "
                          << seen << " seen of " << stats.targets << ", "
                          << stats.traversal.horizonSpans << " walks in part");
            CHECK(disagree == 0);
            CHECK(seen > 300);
            CHECK(seen < int(stats.targets) - 1000);
            CHECK(stats.traversal.horizonSpans > stats.targets / 4);
        }
    }
}
