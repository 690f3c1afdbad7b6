// Exactness on real DEMs: every traversal mode returns the same hit for every pixel,
// and equals brute force on a real crop.
#include <random>

#include <catch2/catch.hpp>

#include <terracast/core/FrameCast.h>
#include <terracast/core/World.h>
#include <terracast/io/Dataset.h>

#include "core/CoreTestSupport.h"
#include "TestData.h"

using namespace terracast;
using terracast::test::requireSameHits;

namespace {

std::optional<io::Dataset> openReal(const std::vector<std::string>& relative) {
    std::vector<std::string> files;
    for (const auto& r : relative) {
        const std::string f = test::dataFile(r);
        if (f.empty()) return std::nullopt;
        files.push_back(f);
    }
    io::OpenOptions o;
    o.useCache = false;
    o.showProgress = false;
    auto ds = io::Dataset::open(files, o);
    INFO((ds.ok() ? std::string() : ds.error()));
    REQUIRE(ds);
    return std::move(ds).value();
}

/// Cameras around the dataset: overview, oblique low, nadir and grazing.
std::vector<Camera> camerasFor(const io::Dataset& ds, const World& world, unsigned seed,
                               int count) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    const auto& info = ds.info();
    std::vector<Camera> cams;
    const GridFrame frame = ds.gridFrame(1.0);
    const double w = ds.heights().width() - 1, h = ds.heights().height() - 1;
    for (int k = 0; k < count; ++k) {
        const glm::dvec3 g(u(rng) * w, u(rng) * h, 0.0);
        const glm::dvec3 llh = ds.geo().lonLatHeightFromWorld(frame.worldFromGrid(g));
        const double ground = ds.heightAt(llh.x, llh.y).value_or(info.maxHeight);
        const double above =
            (k % 4 == 0 ? 5.0 : 200.0) + u(rng) * (info.maxHeight - info.minHeight) * 2;
        GeodeticPose pose{
            llh.y, llh.x, ground + above, u(rng) * 360.0, k % 5 == 0 ? -90.0 : -60.0 * u(rng), 0.0};
        cams.push_back(cameraFromPose(world, pose, 20.0 + 100.0 * u(rng), 96 + k % 17, 54));
    }
    return cams;
}


}  // namespace

TEST_CASE("Traversal: grid and pyramid depth images are identical on real DEMs, flat and round",
          "[realdata]") {
    const std::vector<std::vector<std::string>> datasets = {
        {"hgt/alps/N44E008.hgt"},          {"dem/projected/lf_elev_220_mt_hood_utm.tif"},
        {"dem/geographic/dem-hills.tiff"}, {"dted/n00_e006_3arc_v2.dt1"},
        {"dem/geographic/elev.tif"},
    };
    for (const auto& files : datasets) {
        auto ds = openReal(files);
        if (!ds) continue;
        INFO(files.front());
        for (const bool round : {false, true}) {
            INFO((round ? "round Earth" : "flat Earth"));
            const Terrain terrain = ds->terrain(1.0, EarthModel{round, 0.13});
            const World world = ds->world(terrain);
            int hitPixels = 0;
            for (const Camera& cam : camerasFor(*ds, world, 7, 12)) {
                CastOptions grid, pyramid;
                grid.traversal = Traversal::Grid;
                pyramid.traversal = Traversal::Pyramid;
                const HitBuffer a = castFrame(terrain, cam, grid);
                const HitBuffer b = castFrame(terrain, cam, pyramid);
                requireSameHits(a, b);
                for (const Hit& hit : a.hits) hitPixels += hit.valid();
            }
            REQUIRE(hitPixels > 1000);
        }
    }
}

TEST_CASE("Traversal: both walks equal brute force on a real DEM crop", "[realdata]") {
    auto ds = openReal({"dem/geographic/mt_rainier_90m.tif"});
    if (!ds) return;
    // A 48x40 crop around Mount Rainier's summit, with a few real nodata holes nearby.
    const int i0 = 700, j0 = 150, w = 48, h = 40;
    HeightGrid crop(w, h);
    for (int j = 0; j < h; ++j)
        for (int i = 0; i < w; ++i) crop.set(i, j, ds->heights().at(i0 + i, j0 + j));
    const OwnedPyramid pyramid(crop.view(), 2);
    const Terrain terrain{crop.view(), pyramid.view(), ds->gridFrame(1.0)};
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    int hits = 0;
    for (int k = 0; k < 1500; ++k) {
        const glm::dvec3 target = terrain.frame.worldFromGrid(
            {u(rng) * (w - 1), u(rng) * (h - 1), terrain.pyramid.root().min});
        const glm::dvec3 origin =
            terrain.frame.worldFromGrid({-20 + u(rng) * (w + 40), -20 + u(rng) * (h + 40),
                                         terrain.pyramid.root().max + 1 + 2000 * u(rng)});
        const GridRay ray =
            gridRayFromWorld(terrain.frame, {origin, glm::normalize(target - origin)});
        TraversalStats stats;
        const Hit brute = castBruteForce(terrain.heights, ray);
        const Hit g = castRay(terrain, ray, Traversal::Grid, 0.0f, stats);
        const Hit p = castRay(terrain, ray, Traversal::Pyramid, 0.0f, stats);
        REQUIRE(g.valid() == brute.valid());
        REQUIRE(p.t == g.t);
        if (brute.valid()) {
            REQUIRE(g.t == Approx(brute.t).epsilon(1e-5));
            ++hits;
        }
    }
    REQUIRE(hits > 500);
}
