// The GPU start distances are an acceleration, never an approximation (DESIGN.md):
// for every pixel of many random cameras, start <= the reference first hit, a
// pixel the GPU calls sky is sky, and casting from the starts gives bit-identical
// hits.

#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <sstream>
#include <utility>

#include <catch2/catch.hpp>

#include <terracast/core/FrameCast.h>
#include <terracast/gpu/BoxCut.h>
#include <terracast/gpu/DistancePass.h>

#include "TestData.h"
#include "gpu/GlTestSupport.h"
#include "gpu/StartDistanceCheck.h"
#include "gpu/TerrainGen.h"

#include <optional>

#include <terracast/io/Dataset.h>

using namespace terracast;
using namespace terracast::gpu;
using terracast::test::checkCamera;
using terracast::test::GpuTestTerrain;
using terracast::test::Tally;

namespace {
constexpr float kInf = std::numeric_limits<float>::infinity();
}  // namespace

namespace {

Camera lookCamera(glm::dvec3 position, glm::dvec3 forward, double fovYDeg, int width, int height,
                  double rollDeg = 0) {
    Camera c;
    c.position = position;
    c.forward = glm::normalize(forward);
    glm::dvec3 worldUp(0.0, 0.0, 1.0);
    if (glm::length(glm::cross(c.forward, worldUp)) < 1e-9) worldUp = glm::dvec3(0.0, 1.0, 0.0);
    glm::dvec3 right = glm::normalize(glm::cross(c.forward, worldUp));
    glm::dvec3 up = glm::cross(right, c.forward);
    const double r = glm::radians(rollDeg);
    c.right = std::cos(r) * right + std::sin(r) * up;
    c.up = glm::cross(c.right, c.forward);
    c.fovYDeg = fovYDeg;
    c.width = width;
    c.height = height;
    return c;
}

std::string describe(const Camera& c, const std::string& kind) {
    std::ostringstream s;
    s.precision(10);
    s << kind << " camera pos (" << c.position.x << ", " << c.position.y << ", " << c.position.z
      << ") fwd (" << c.forward.x << ", " << c.forward.y << ", " << c.forward.z << ") fov "
      << c.fovYDeg << " " << c.width << "x" << c.height;
    return s.str();
}

/// Random cameras of every kind the brief lists, over one terrain.
struct CameraMaker {
    const GpuTestTerrain& t;
    std::mt19937 rng;
    std::uniform_real_distribution<double> u{0.0, 1.0};

    double uniform(double a, double b) { return a + (b - a) * u(rng); }
    glm::dvec3 world(double i, double j, double h) const {
        return t.frame.worldFromGrid(glm::dvec3(i, j, h));
    }
    glm::dvec3 validSamplePoint() {
        const HeightField hf = t.grid.view();
        for (;;) {
            const int i = int(u(rng) * hf.width()), j = int(u(rng) * hf.height());
            const float h = hf.at(std::min(i, hf.width() - 1), std::min(j, hf.height() - 1));
            if (!std::isnan(h)) return world(i, j, h);
        }
    }
    double extent() const {
        const HeightField hf = t.grid.view();
        return glm::length(world(hf.cellsX(), hf.cellsY(), 0) - world(0, 0, 0));
    }
    glm::dvec3 randomDir() {
        for (;;) {
            glm::dvec3 d(uniform(-1, 1), uniform(-1, 1), uniform(-1, 1));
            if (glm::length(d) > 0.1 && glm::length(d) < 1) return glm::normalize(d);
        }
    }
    glm::dvec3 horizontal(double pitchDeg) {
        const double a = uniform(0, 6.283185307179586), p = glm::radians(pitchDeg);
        return {std::cos(a) * std::cos(p), std::sin(a) * std::cos(p), std::sin(p)};
    }
    int sizeIndex = 0;
    void size(int& w, int& h) {
        static const int sizes[][2] = {{64, 48}, {97, 31}, {40, 64}, {64, 48}};
        w = sizes[sizeIndex % 4][0];
        h = sizes[sizeIndex % 4][1];
        ++sizeIndex;
    }
    double fov() {
        static const double fovs[] = {1, 10, 30, 45, 60, 90, 120, 150};
        return fovs[std::size_t(u(rng) * 8) % 8];
    }

    /// Camera number k: cycles through the kinds.
    std::pair<Camera, std::string> make(int k) {
        const MinMax root = t.pyramid.view().root();
        const double zMax = double(root.max) * t.frame.exaggeration;
        const double ext = extent();
        int w, h;
        size(w, h);
        const HeightField hf = t.grid.view();
        switch (k % 7) {
            case 0: {  // overview, looking at a surface point
                const glm::dvec3 target = validSamplePoint();
                const glm::dvec3 c =
                    world(hf.cellsX() * uniform(-0.3, 1.3), hf.cellsY() * uniform(-0.3, 1.3), 0);
                const glm::dvec3 pos(c.x, c.y, zMax + uniform(0.02, 0.6) * ext);
                return {lookCamera(pos, target - pos, fov(), w, h, uniform(-30, 30)), "overview"};
            }
            case 1: {  // straight down
                const glm::dvec3 c = world(hf.cellsX() * u(rng), hf.cellsY() * u(rng), 0);
                const glm::dvec3 pos(c.x, c.y, zMax + uniform(1, 0.3 * ext));
                return {lookCamera(pos, {0, 0, -1}, fov(), w, h), "straight-down"};
            }
            case 2: {  // just above the surface, near-horizontal (near plane cuts boxes)
                const glm::dvec3 s = validSamplePoint();
                const glm::dvec3 pos = s + glm::dvec3(0, 0, uniform(0.01, 2.0));
                return {lookCamera(pos, horizontal(uniform(-10, 4)), fov(), w, h),
                        "just-above-surface"};
            }
            case 3: {  // inside a pyramid box (possibly under the surface)
                const MinMaxPyramid pyr = t.pyramid.view();
                const int level = std::min(int(u(rng) * 3), pyr.topLevel());
                for (;;) {
                    const int x = int(u(rng) * pyr.nodesX(level)) % pyr.nodesX(level);
                    const int y = int(u(rng) * pyr.nodesY(level)) % pyr.nodesY(level);
                    const MinMax& mm = pyr.node(level, x, y);
                    if (mm.empty()) continue;
                    const int s = pyr.layout().cellLog2(level);
                    const double gx =
                        std::min(double((x << s)) + u(rng) * (1 << s), double(hf.cellsX()));
                    const double gy =
                        std::min(double((y << s)) + u(rng) * (1 << s), double(hf.cellsY()));
                    const double gz = mm.min + u(rng) * (mm.max - mm.min);
                    return {lookCamera(world(gx, gy, gz), randomDir(), fov(), w, h), "inside-box"};
                }
            }
            case 4: {  // grazing: level rays just over the highest box
                const glm::dvec3 c = world(hf.cellsX() * u(rng), hf.cellsY() * u(rng), 0);
                const glm::dvec3 pos(c.x, c.y, zMax + uniform(-2.0, 0.5));
                return {
                    lookCamera(pos, horizontal(uniform(-0.2, 0.2)), fov(), w, h, uniform(-5, 5)),
                    "grazing"};
            }
            case 5: {  // far away, narrow field of view
                const glm::dvec3 target = validSamplePoint();
                const glm::dvec3 dir =
                    glm::normalize(glm::dvec3(uniform(-1, 1), uniform(-1, 1), uniform(0.05, 0.8)));
                const glm::dvec3 pos = target + dir * ext * uniform(2, 10);
                return {lookCamera(pos, target - pos, uniform(0.5, 3), w, h), "far-narrow"};
            }
            default: {  // very wide, low over the terrain
                const glm::dvec3 s = validSamplePoint();
                const glm::dvec3 pos = s + glm::dvec3(0, 0, uniform(5, 200));
                return {lookCamera(pos, horizontal(uniform(-60, 10)), 150, w, h), "wide-150"};
            }
        }
    }
};

void runCameras(const GpuTestTerrain& gen, unsigned seed, int count, Tally& tally) {
    auto ctx = test::headlessContextOrSkip();
    if (!ctx) return;
    const Terrain terrain = gen.terrain();
    auto created = DistancePass::create(terrain);
    INFO((created ? std::string("pass created") : created.error()));
    REQUIRE(created.ok());
    DistancePass& pass = *created.value();
    CameraMaker maker{gen, std::mt19937(seed)};
    for (int k = 0; k < count; ++k) {
        auto [cam, kind] = maker.make(k);
        BoxCut cut;
        if (k % 5 == 4) {  // every fifth camera: a fixed level, sub-tile levels included
            const int finest = -terrain.pyramid.tileLog2();
            cut.mode = BoxCut::Mode::Fixed;
            cut.level = finest + (k / 5) % (terrain.pyramid.levelCount() + 1 - finest);
        } else if (k % 5 == 3) {  // the auto cut stopping at the pyramid's tiles
            cut.finestLevel = 0;
        }
        pass.setCut(cut);
        const Traversal traversal = (k % 3 == 2) ? Traversal::Grid : Traversal::Pyramid;
        const std::string failure = checkCamera(terrain, pass, cam, traversal, tally);
        INFO("camera " << k << ": " << describe(cam, kind) << " cut "
                       << (cut.mode == BoxCut::Mode::Fixed ? "fixed " + std::to_string(cut.level)
                                                           : std::string("auto")));
        REQUIRE(failure == "");
    }
    ctx->releaseCurrent();
}

}  // namespace

TEST_CASE("DistancePass: start distances never exceed the first hit and change no hit") {
    Tally tally;
    SECTION("north-up 30 m grid, holes, exaggeration 1") {
        const auto gen =
            test::makeFbmTerrain(129, 97, 11, 0.08, 3, test::northUpFrame(129, 97, 30.0, 1.0));
        runCameras(gen, 101, 105, tally);
    }
    SECTION("rotated anisotropic grid, exaggeration 2.5, more holes") {
        const auto gen = test::makeFbmTerrain(
            150, 110, 23, 0.15, 2, test::rotatedFrame(25.0, 40.0, 33.0, 2.5), 1500, -300);
        runCameras(gen, 202, 105, tally);
    }
    SECTION("terraced plateaus: hits lie exactly on box faces, exaggeration 1.7") {
        const auto gen = test::makeFbmTerrain(
            120, 90, 41, 0.05, 2, test::rotatedFrame(30.0, 30.0, -12.0, 1.7), 900, 1000, 60.0);
        runCameras(gen, 404, 70, tally);
    }
    SECTION("tiny grid, one tile, 1 m cells") {
        const auto gen =
            test::makeFbmTerrain(33, 17, 5, 0.0, 4, test::northUpFrame(33, 17, 1.0, 1.0), 20, 5);
        runCameras(gen, 303, 35, tally);
    }
    if (tally.cameras == 0) return;  // TERRACAST_NO_GL=1
    // The property above holds trivially for start = 0 everywhere: show the starts
    // do real work (most of the way to the hit on average) and sky is found.
    INFO("cameras " << tally.cameras << " hit pixels " << tally.hitPixels << " GPU sky "
                    << tally.gpuSky << " of " << tally.pixels << " start/hit "
                    << tally.sumStart / tally.sumHit << " frames with full-screen boxes "
                    << tally.fullscreenFrames);
    CHECK(tally.hitPixels > 0);
    CHECK(tally.gpuSky > 0);
    CHECK(tally.sumStart > 0.5 * tally.sumHit);
    CHECK(tally.fullscreenFrames > 0);  // the near-plane / inside-box path ran
}

TEST_CASE(
    "DistancePass: sky is +inf, rows are top first, a box above gives the analytic distance") {
    auto ctx = test::headlessContextOrSkip();
    if (!ctx) return;
    // A flat plane at height 100 over 64 × 64 cells of 1 m: one box z in [100, 100].
    HeightGrid grid(65, 65);
    for (int j = 0; j < 65; ++j)
        for (int i = 0; i < 65; ++i) grid.set(i, j, 100.0f);
    OwnedPyramid pyramid(grid.view(), 4);
    GridFrame frame;  // identity: grid = world
    const Terrain terrain{grid.view(), pyramid.view(), frame};
    auto pass = DistancePass::create(terrain);
    REQUIRE(pass.ok());
    // Level look north from the middle at height 110: top half sky, bottom half plane.
    const Camera cam = lookCamera({32.0, 2.0, 110.0}, {0.0, 1.0, 0.0}, 90, 32, 24);
    auto f = pass.value()->render(cam);
    REQUIRE(f.ok());
    const auto& d = f.value().startDistance;
    for (int x = 0; x < 32; ++x) {
        CHECK(d[std::size_t(x)] == kInf);           // row 0: top, looking up
        CHECK(d[std::size_t(23 * 32 + x)] < kInf);  // last row: down at the plane
    }
    // Pixel (16, 23): exact entry into the plane z = 100 along the unit ray.
    const WorldRay ray = cam.primaryRay(16, 23);
    const double tPlane = (100.0 - 110.0) / ray.dir.z;
    const double got = d[std::size_t(23 * 32 + 16)];
    CHECK(got <= tPlane);
    CHECK(got > tPlane * (1 - 1e-4) - 1e-2);
    const auto& stats = f.value().stats;
    CHECK(stats.boxesDrawn >= 1);
    CHECK(stats.gpuMs >= 0);
    CHECK(stats.readbackMs >= 0);
    // The cut's CPU time (a thread clock's difference): never negative, and for one
    // box far below a second.
    CHECK(stats.cutMs >= 0);
    CHECK(stats.cutMs < 1e3);
    ctx->releaseCurrent();
}

TEST_CASE("DistancePass: the PBO ring returns frames in order") {
    auto ctx = test::headlessContextOrSkip();
    if (!ctx) return;
    const auto gen = test::makeFbmTerrain(65, 65, 3, 0.05, 3, test::northUpFrame(65, 65, 10, 1));
    const Terrain terrain = gen.terrain();
    auto created = DistancePass::create(terrain);
    REQUIRE(created.ok());
    DistancePass& pass = *created.value();
    const Camera a = lookCamera({0, -400, 1500}, {0, 1, -1}, 60, 64, 48);
    const Camera b = lookCamera({100, 300, 1200}, {-1, -1, -0.5}, 45, 97, 31);
    auto refA = pass.render(a, 1), refB = pass.render(b, 2);
    REQUIRE((refA.ok() && refB.ok()));
    REQUIRE(pass.submit(a, 10).ok());
    REQUIRE(pass.submit(b, 11).ok());
    CHECK(pass.pending() == 2);
    auto fa = pass.fetch();
    auto fb = pass.fetch();
    REQUIRE((fa.ok() && fb.ok()));
    CHECK(fa.value().frameIndex == 10);
    CHECK(fb.value().frameIndex == 11);
    CHECK(fa.value().startDistance == refA.value().startDistance);
    CHECK(fb.value().startDistance == refB.value().startDistance);
    CHECK(!pass.fetch().ok());  // nothing pending is an error value

    // A frame fetched into a buffer handed back: that storage (alive until fetch
    // returns, so a fresh one could not share its address), every element written,
    // whether the buffer was larger or smaller than the frame.
    for (const std::size_t size : {std::size_t(10), std::size_t(97 * 31 * 2)}) {
        std::vector<float> reuse(size, -12345.0f);
        reuse.reserve(std::size_t(97) * 31);
        const float* storage = reuse.data();
        REQUIRE(pass.submit(b, 12).ok());
        auto fc = pass.fetch(std::move(reuse));
        REQUIRE(fc.ok());
        CHECK(fc.value().startDistance.data() == storage);
        CHECK(fc.value().startDistance == refB.value().startDistance);
    }
    ctx->releaseCurrent();
}

TEST_CASE("BoxCut: fixed levels, the auto budget, and boxes around the camera", "[realdata]") {
    const auto gen = test::makeFbmTerrain(257, 257, 9, 0.0, 2, test::northUpFrame(257, 257, 30, 1));
    const Terrain terrain = gen.terrain();
    const Camera over = lookCamera({0, -6000, 3000}, {0, 1, -0.5}, 60, 640, 480);
    for (int level = 0; level < terrain.pyramid.levelCount(); ++level) {
        const CutFrame cut = buildCut(terrain, over, {BoxCut::Mode::Fixed, level, 0, 0});
        CHECK(cut.levelsUsedMin == level);
        CHECK(cut.levelsUsedMax == level);
        CHECK(cut.boxCount() > 0);
    }
    BoxCut autoCut;
    autoCut.maxBoxes = 300;
    const CutFrame small = buildCut(terrain, over, autoCut);
    CHECK(small.boxCount() <= 300);
    CHECK(small.boxCount() > 10);
    autoCut.maxBoxes = 65536;
    const CutFrame big = buildCut(terrain, over, autoCut);
    CHECK(big.boxCount() >= small.boxCount());
    // Refined below the pyramid's tiles near the camera.
    CHECK(big.levelsUsedMin < 0);
    CHECK(big.levelsUsedMin >= -terrain.pyramid.tileLog2());
    autoCut.finestLevel = 0;
    CHECK(buildCut(terrain, over, autoCut).levelsUsedMin == 0);
    for (int level = -terrain.pyramid.tileLog2(); level < 0; ++level) {
        const CutFrame cut = buildCut(terrain, over, {BoxCut::Mode::Fixed, level, 0, 0});
        CHECK(cut.levelsUsedMin == level);
        CHECK(cut.levelsUsedMax == level);
        // Each sub-tile box is that small and bounds every sample its cells touch.
        const HeightField& hf = terrain.heights;
        const int size = 1 << (terrain.pyramid.tileLog2() + level);
        int tooBig = 0, outside = 0;
        for (const BoxInstance& b : cut.rasterBoxes) {
            const int x0 = int(b.gridXY.x), y0 = int(b.gridXY.y);
            const int x1 = int(b.gridXY.z), y1 = int(b.gridXY.w);
            tooBig += (x1 - x0 > size || y1 - y0 > size) ? 1 : 0;
            for (int j = y0; j <= y1; ++j)
                for (int i = x0; i <= x1; ++i) {
                    const float h = hf.at(i, j);
                    outside += (h < b.zRange.x || h > b.zRange.y) ? 1 : 0;  // NaN: false
                }
        }
        CHECK(cut.rasterBoxes.size() > 0);
        CHECK(tooBig == 0);
        CHECK(outside == 0);
    }

    // A camera inside the root box sees that box full screen; looking away from
    // the terrain culls everything.
    const MinMax root = terrain.pyramid.root();
    const glm::dvec3 inside =
        terrain.frame.worldFromGrid({128.5, 128.5, 0.5 * (root.min + root.max)});
    const CutFrame top = buildCut(terrain, lookCamera(inside, {1, 0, 0}, 45, 64, 48),
                                  {BoxCut::Mode::Fixed, terrain.pyramid.topLevel(), 0, 0});
    CHECK(top.rasterBoxes.empty());
    CHECK(top.fullscreenBoxes.size() == 1);
    const glm::dvec3 high = terrain.frame.worldFromGrid({128.5, 128.5, root.max + 100.0});
    const CutFrame none = buildCut(terrain, lookCamera(high, {0, 0, 1}, 45, 64, 48), autoCut);
    CHECK(none.boxCount() == 0);

    // Lists and boxes kept from the cut before, as DistancePass keeps them, change no
    // box: cuts of several sizes and modes in turn, the last an empty one.
    CutFrame kept;
    CutScratch scratch;
    BoxCut small300;
    small300.maxBoxes = 300;
    const std::pair<Camera, BoxCut> turns[] = {
        {over, BoxCut{}},
        {over, small300},
        {over, BoxCut{BoxCut::Mode::Fixed, -1, 0, 0}},
        {lookCamera(inside, {1, 0, 0}, 45, 64, 48),
         BoxCut{BoxCut::Mode::Fixed, terrain.pyramid.topLevel(), 0, 0}},
        {over, BoxCut{}},
        {lookCamera(high, {0, 0, 1}, 45, 64, 48), BoxCut{}}};
    auto same = [](const std::vector<BoxInstance>& a, const std::vector<BoxInstance>& b) {
        return a.size() == b.size() &&
               (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(BoxInstance)) == 0);
    };
    for (const auto& [camera, boxCut] : turns) {
        buildCut(terrain, camera, boxCut, kept, scratch);
        const CutFrame fresh = buildCut(terrain, camera, boxCut);
        REQUIRE(same(kept.rasterBoxes, fresh.rasterBoxes));
        REQUIRE(same(kept.fullscreenBoxes, fresh.fullscreenBoxes));
        CHECK(kept.levelsUsedMin == fresh.levelsUsedMin);
        CHECK(kept.levelsUsedMax == fresh.levelsUsedMax);
    }
    CHECK(kept.boxCount() == 0);
}

namespace {

/// A real DEM from ../shared/data copied into an owned grid with the default
/// pyramid and its real world frame (exaggeration `z`), or nullopt when absent.
std::optional<GpuTestTerrain> realTerrain(const std::string& relative, double z) {
    const std::string path = test::dataFile(relative);
    if (path.empty()) return std::nullopt;
    io::OpenOptions options;
    options.useCache = false;
    options.showProgress = false;
    auto ds = io::Dataset::open({path}, options);
    INFO((ds.ok() ? std::string() : ds.error()));
    REQUIRE(ds.ok());
    const HeightField& hf = ds.value().heights();
    HeightGrid grid(hf.width(), hf.height());
    for (int j = 0; j < hf.height(); ++j)
        for (int i = 0; i < hf.width(); ++i) grid.set(i, j, hf.at(i, j));
    OwnedPyramid pyramid(grid.view(), kDefaultPyramidTileLog2);
    return GpuTestTerrain{std::move(grid), std::move(pyramid), ds.value().gridFrame(z)};
}

}  // namespace

TEST_CASE("DistancePass: on real DEMs, 200 cameras each, starts never pass the first hit",
          "[realdata]") {
    Tally tally;
    const std::pair<const char*, double> dems[] = {
        {"hgt/alps/N44E008.hgt", 1.0},                       // SRTM, 25 % sea voids
        {"hgt/alps/N45E006.hgt", 2.0},                       // Mont Blanc, exaggerated
        {"dem/projected/lf_elev_220_mt_hood_utm.tif", 1.0},  // UTM, nodata 32767
        {"dem/geographic/dem-hills.tiff", 3.0},              // Float32, 10 m, odd datum
    };
    for (const auto& [file, z] : dems) {
        const auto terrain = realTerrain(file, z);
        if (!terrain) continue;
        INFO(file);
        runCameras(*terrain, 7u + unsigned(tally.cameras), 200, tally);
    }
    if (tally.cameras == 0) return;  // data absent (SKIPPED above) or TERRACAST_NO_GL=1
    INFO("cameras " << tally.cameras << " hit pixels " << tally.hitPixels << " start/hit "
                    << tally.sumStart / tally.sumHit);
    CHECK(tally.hitPixels > tally.pixels / 4);
    CHECK(tally.sumStart > 0.5 * tally.sumHit);
    CHECK(tally.fullscreenFrames > 0);
}
