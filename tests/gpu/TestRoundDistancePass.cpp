// The round Earth's GPU pass (BoxCut.h, the oriented boxes around shell sectors):
// for random cameras of every kind over real DEMs and the global ETOPO, a start
// distance never exceeds the first hit, a pixel the GPU calls sky is sky, and the
// raster modes return the CPU walks' hits bit for bit.

#include <cmath>
#include <cstring>
#include <random>
#include <string>

#include <catch2/catch.hpp>

#include <terracast/core/EarthRays.h>
#include <terracast/core/FrameCast.h>
#include <terracast/core/Globe.h>
#include <terracast/core/World.h>
#include <terracast/gpu/DistancePass.h>
#include <terracast/io/Dataset.h>

#include "TestData.h"
#include "gpu/GlTestSupport.h"
#include "gpu/StartDistanceCheck.h"

using namespace terracast;
using namespace terracast::gpu;
using terracast::test::Tally;

namespace {

std::optional<io::Dataset> openReal(const std::string& relative) {
    const std::string path = test::dataFile(relative);
    if (path.empty()) return std::nullopt;
    io::OpenOptions options;
    options.useCache = false;
    options.showProgress = false;
    auto ds = io::Dataset::open({path}, options);
    INFO((ds.ok() ? std::string() : ds.error()));
    REQUIRE(ds.ok());
    return std::move(ds).value();
}

/// Random geodetic cameras of every kind over a dataset on the round Earth.
struct RoundCameraMaker {
    const io::Dataset& ds;
    const Terrain& terrain;
    const World& world;
    std::mt19937 rng;
    std::uniform_real_distribution<double> u{0.0, 1.0};

    double uniform(double a, double b) { return a + (b - a) * u(rng); }
    /// A random grid position with a valid sample, its lon/lat and height.
    glm::dvec3 validPoint() {
        const HeightField& hf = terrain.heights;
        for (;;) {
            const double gi = u(rng) * hf.cellsX(), gj = u(rng) * hf.cellsY();
            const auto h = surfaceHeight(hf, gi, gj);
            if (!h) continue;
            const glm::dvec3 llh = world.lonLatHeightFromWorld(world.worldFromGrid({gi, gj, *h}));
            return {llh.x, llh.y, *h};
        }
    }
    double extent() const {
        const HeightField& hf = terrain.heights;
        return glm::length(world.worldFromGrid({double(hf.cellsX()), double(hf.cellsY()), 0.0}) -
                           world.worldFromGrid({0.0, 0.0, 0.0}));
    }
    double top() const { return terrain.pyramid.root().max; }
    int sizeIndex = 0;
    void size(int& w, int& h) {
        static const int sizes[][2] = {{64, 48}, {97, 31}, {40, 64}};
        w = sizes[sizeIndex % 3][0];
        h = sizes[sizeIndex % 3][1];
        ++sizeIndex;
    }
    double fov() {
        static const double fovs[] = {1, 10, 30, 45, 60, 90, 120, 150};
        return fovs[std::size_t(u(rng) * 8) % 8];
    }
    Camera pose(const GeodeticPose& p, double fovDeg, int w, int h) {
        return cameraFromPose(world, p, fovDeg, w, h);
    }

    std::pair<Camera, std::string> make(int k) {
        int w, h;
        size(w, h);
        const double ext = extent();
        switch (k % 8) {
            case 0: {  // an orbit about a surface point
                const glm::dvec3 f = validPoint();
                OrbitPose orbit;
                orbit.lonDeg = f.x;
                orbit.latDeg = f.y;
                orbit.rangeMeters = uniform(0.05, 1.5) * ext;
                orbit.headingDeg = uniform(0, 360);
                orbit.pitchDeg = uniform(-85, -5);
                return {pose(poseFromOrbit(world, orbit, f.z), fov(), w, h), "orbit"};
            }
            case 1: {  // straight down
                const glm::dvec3 p = validPoint();
                return {pose({p.y, p.x, top() + uniform(1, 0.3 * ext), uniform(0, 360), -90, 0},
                             fov(), w, h),
                        "straight-down"};
            }
            case 2: {  // just above the surface, near-horizontal (near plane cuts boxes)
                const glm::dvec3 p = validPoint();
                return {pose({p.y, p.x, p.z + uniform(0.01, 2.0), uniform(0, 360), uniform(-10, 4),
                              uniform(-20, 20)},
                             fov(), w, h),
                        "just-above-surface"};
            }
            case 3: {  // anywhere in the height range, possibly inside the terrain
                const glm::dvec3 p = validPoint();
                const MinMax root = terrain.pyramid.root();
                return {pose({p.y, p.x, root.min + u(rng) * (root.max - root.min), uniform(0, 360),
                              uniform(-90, 90), 0},
                             fov(), w, h),
                        "inside-range"};
            }
            case 4: {  // grazing: level rays just over the highest sample
                const glm::dvec3 p = validPoint();
                return {pose({p.y, p.x, top() + uniform(-2.0, 0.5), uniform(0, 360),
                              uniform(-0.2, 0.2), uniform(-5, 5)},
                             fov(), w, h),
                        "grazing"};
            }
            case 5: {  // far away, narrow field of view
                const glm::dvec3 f = validPoint();
                OrbitPose orbit;
                orbit.lonDeg = f.x;
                orbit.latDeg = f.y;
                orbit.rangeMeters = uniform(2, 10) * ext;
                orbit.headingDeg = uniform(0, 360);
                orbit.pitchDeg = uniform(-80, -3);
                return {pose(poseFromOrbit(world, orbit, f.z), uniform(0.5, 3), w, h),
                        "far-narrow"};
            }
            case 6: {  // very wide, low over the terrain
                const glm::dvec3 p = validPoint();
                return {
                    pose({p.y, p.x, p.z + uniform(5, 200), uniform(0, 360), uniform(-60, 10), 0},
                         150, w, h),
                    "wide-150"};
            }
            default: {  // a panorama from a high point, the horizon in view
                const glm::dvec3 p = validPoint();
                return {
                    pose({p.y, p.x, top() + uniform(10, 3000), uniform(0, 360), uniform(-8, 2), 0},
                         uniform(20, 90), w, h),
                    "panorama"};
            }
        }
    }
};

/// `count` random cameras, then the `extra` poses (`extraFov` degrees, extraWidth ×
/// extraHeight pixels).
void runRoundCameras(const io::Dataset& ds, double exaggeration, double refraction, unsigned seed,
                     int count, Tally& tally, const std::vector<GeodeticPose>& extra = {},
                     double extraFov = 50.0, int extraWidth = 64, int extraHeight = 48) {
    auto ctx = test::headlessContextOrSkip();
    if (!ctx) return;
    const Terrain terrain = ds.terrain(exaggeration, EarthModel{true, refraction});
    REQUIRE(terrain.round());
    const World world = ds.world(terrain);
    auto created = DistancePass::create(terrain);
    INFO((created ? std::string("pass created") : created.error()));
    REQUIRE(created.ok());
    DistancePass& pass = *created.value();
    RoundCameraMaker maker{ds, terrain, world, std::mt19937(seed)};
    auto check = [&](const Camera& cam, const std::string& kind, int k) {
        BoxCut cut;
        if (k % 5 == 4) {  // a fixed level now and then, sub-tile levels (4 cells) included
            // (single-cell boxes in a 150° view would cost llvmpipe minutes)
            const int finest = -2;
            cut.mode = BoxCut::Mode::Fixed;
            cut.level = finest + (k / 5) % (terrain.pyramid.levelCount() + 1 - finest);
        }
        pass.setCut(cut);
        const Traversal traversal = (k % 3 == 2) ? Traversal::Grid : Traversal::Pyramid;
        const std::string failure = test::checkCamera(terrain, pass, cam, traversal, tally);
        const GeodeticPose p = poseFromCamera(world, cam);
        INFO("camera " << k << " " << kind << ": lat " << p.latDeg << " lon " << p.lonDeg
                       << " height " << p.heightMeters << " heading " << p.headingDeg << " pitch "
                       << p.pitchDeg << " fov " << cam.fovYDeg << " " << cam.width << "x"
                       << cam.height << " cut "
                       << (cut.mode == BoxCut::Mode::Fixed ? std::to_string(cut.level) : "auto"));
        REQUIRE(failure == "");
    };
    for (int k = 0; k < count; ++k) {
        const auto [cam, kind] = maker.make(k);
        check(cam, kind, k);
    }
    for (std::size_t k = 0; k < extra.size(); ++k)
        check(cameraFromPose(world, extra[k], extraFov, extraWidth, extraHeight), "given", int(k));
    ctx->releaseCurrent();
}

}  // namespace

TEST_CASE("DistancePass: on the round Earth, starts never pass the first hit (real DEMs)",
          "[round][realdata]") {
    Tally tally;
    struct Case {
        const char* file;
        double exaggeration, refraction;
    };
    for (const Case& c : {Case{"hgt/alps/N45E006.hgt", 1.0, 0.13},  // SRTM, Mont Blanc
                          Case{"hgt/alps/N44E008.hgt", 2.0, 0.0},   // sea voids, exaggerated
                          Case{"dem/projected/lf_elev_220_mt_hood_utm.tif", 1.0, 0.25}}) {
        const auto ds = openReal(c.file);
        if (!ds) continue;
        INFO(c.file);
        runRoundCameras(*ds, c.exaggeration, c.refraction, 11u + unsigned(tally.cameras), 48,
                        tally);
    }
    if (tally.cameras == 0) return;  // data absent (SKIPPED above) or TERRACAST_NO_GL=1
    INFO("cameras " << tally.cameras << " hit pixels " << tally.hitPixels << " start/hit "
                    << tally.sumStart / tally.sumHit);
    CHECK(tally.hitPixels > tally.pixels / 5);
    // The starts are useful: most of the way to the hit.
    CHECK(tally.sumStart > 0.5 * tally.sumHit);
    CHECK(tally.fullscreenFrames > 0);
}

TEST_CASE(
    "DistancePass: on the round Earth, the global DEM from space, over the poles and the "
    "antimeridian",
    "[round][realdata]") {
    const auto ds = openReal("dem/geographic/ETOPO1_Ice_g_geotiff.resampled-1deg.tif");
    if (!ds) return;
    const std::vector<GeodeticPose> space = {
        {0.0, 0.0, 12e6, 0.0, -90.0, 0.0},       {89.0, 40.0, 8e6, 0.0, -90.0, 0.0},
        {-88.0, 179.0, 3e6, 90.0, -60.0, 0.0},   {10.0, 179.9, 5e5, 270.0, -20.0, 0.0},
        {0.0, -179.95, 20e3, 90.0, -5.0, 0.0},   {90.0, 0.0, 2e7, 0.0, -90.0, 0.0},
        {60.0, -150.0, 40e6, 45.0, -89.0, 10.0}, {-30.0, 100.0, 1e6, 10.0, -30.0, 0.0}};
    Tally tally;
    runRoundCameras(*ds, 1.0, 0.13, 5u, 24, tally, space);
    if (tally.cameras == 0) return;
    INFO("cameras " << tally.cameras << " hit pixels " << tally.hitPixels);
    CHECK(tally.hitPixels > tally.pixels / 5);
}

TEST_CASE("DistancePass: on the round Earth, the global DEM from space at full size",
          "[round][realdata]") {
    // The bench's views of the globe (1280 x 720, 45°): from 26 870 km each lattice cell
    // spans about 1000 km, and a knot blend checked at the cell's centre alone was
    // 25 tolerances off elsewhere; 31 starts lay past their hits and 12 pixels
    // changed with them (PrimaryEarthRays.h).
    const auto ds = openReal("dem/geographic/ETOPO1_Ice_g_geotiff.resampled-1deg.tif");
    if (!ds) return;
    Tally tally;
    runRoundCameras(*ds, 1.0, 0.13, 5u, 0, tally,
                    {{0.0, 0.0, 12.05e6, 0.0, -90.0, 0.0},
                     {0.0, 0.0, 26.87e6, 0.0, -90.0, 0.0},
                     {35.0, 140.0, 8e6, 20.0, -70.0, 0.0}},
                    45.0, 1280, 720);
    if (tally.cameras == 0) return;
    CHECK(tally.hitPixels > tally.pixels / 5);
}

TEST_CASE("BoxCut: on the round Earth, the node box cache and kept lists change no box",
          "[round][realdata]") {
    const auto ds = openReal("hgt/alps/N45E006.hgt");
    if (!ds) return;
    const Terrain terrain = ds->terrain(1.0, EarthModel{true, 0.13});
    REQUIRE(terrain.round());
    const World world = ds->world(terrain);
    RoundCameraMaker maker{*ds, terrain, world, std::mt19937(7u)};
    RoundBoxCache cache;  // warm from the second camera on: nodes shared between views
    // The lists and boxes kept from the camera before, as DistancePass keeps them.
    RoundCutFrame kept;
    CutScratch scratch;
    auto same = [](const std::vector<ObbInstance>& a, const std::vector<ObbInstance>& b) {
        return a.size() == b.size() &&
               (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(ObbInstance)) == 0);
    };
    std::size_t boxes = 0;
    for (int k = 0; k < 24; ++k) {
        const auto [cam, kind] = maker.make(k);
        BoxCut cut;
        if (k % 4 == 3) {
            cut.mode = BoxCut::Mode::Fixed;
            cut.level = -2 + k % 5;
        }
        INFO("camera " << k << " " << kind);
        const RoundCutFrame fresh = buildRoundCut(terrain, cam, cut);
        const RoundCutFrame cached = buildRoundCut(terrain, cam, cut, &cache);
        REQUIRE(same(fresh.rasterBoxes, cached.rasterBoxes));
        REQUIRE(same(fresh.fullscreenBoxes, cached.fullscreenBoxes));
        CHECK(fresh.levelsUsedMin == cached.levelsUsedMin);
        CHECK(fresh.levelsUsedMax == cached.levelsUsedMax);
        buildRoundCut(terrain, cam, cut, &cache, kept, scratch);
        REQUIRE(same(fresh.rasterBoxes, kept.rasterBoxes));
        REQUIRE(same(fresh.fullscreenBoxes, kept.fullscreenBoxes));
        CHECK(fresh.levelsUsedMin == kept.levelsUsedMin);
        CHECK(fresh.levelsUsedMax == kept.levelsUsedMax);
        boxes += fresh.boxCount();
    }
    CHECK(boxes > 1000);
    CHECK(cache.size() > 2048);  // its table grew past the first 4096 slots
    CHECK(cache.size() <= RoundBoxCache::kMaxNodes);
}

TEST_CASE("RoundBoxCache: a full cache starts again, and gives the same nodes",
          "[round][realdata]") {
    const auto ds = openReal("hgt/alps/N45E006.hgt");
    if (!ds) return;
    const Terrain terrain = ds->terrain(1.0, EarthModel{true, 0.13});
    REQUIRE(terrain.round());
    // The finest squares: one node per cell, more than the cache holds.
    const int level = -terrain.pyramid.tileLog2(), side = terrain.heights.cellsX();
    const std::size_t count = RoundBoxCache::kMaxNodes + 1000;
    REQUIRE(std::size_t(side) * std::size_t(terrain.heights.cellsY()) > count);
    auto same = [](const RoundBoxCache::Node& a, const RoundBoxCache::Node& b) {
        return a.range.min == b.range.min && a.range.max == b.range.max &&
               a.box.centre == b.box.centre && a.box.axes == b.box.axes &&
               a.box.halfExtent == b.box.halfExtent;
    };
    RoundBoxCache cache;
    for (std::size_t n = 0; n < count; ++n) {
        const int x = int(n % std::size_t(side)), y = int(n / std::size_t(side));
        const RoundBoxCache::Node& node = cache.node(terrain, level, x, y);
        // Every 997th node against a cache of its own, and again: found, not remade.
        if (n % 997 == 0) {
            RoundBoxCache fresh;
            REQUIRE(same(node, fresh.node(terrain, level, x, y)));
            REQUIRE(&cache.node(terrain, level, x, y) == &node);
            REQUIRE(cache.size() <= RoundBoxCache::kMaxNodes);
        }
    }
    CHECK(cache.size() == count - RoundBoxCache::kMaxNodes);  // emptied once, when full
    RoundBoxCache fresh;
    CHECK(same(cache.node(terrain, level, 5, 7), fresh.node(terrain, level, 5, 7)));
}
