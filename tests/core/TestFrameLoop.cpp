#include <deque>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include <catch2/catch.hpp>

#include <terracast/core/FrameLoop.h>

#include "CoreTestSupport.h"
#include "TerrainFixtures.h"

using namespace terracast;
using terracast::test::requireSameHits;

namespace {

/// A start-distance source that records what the loop asks of it and answers with
/// start distances no ray can overshoot: 0 (at the camera) everywhere.
class RecordingSource final : public StartDistanceSource {
  public:
    std::vector<std::string> calls;  ///< "request 0", "wait 0", ...
    std::map<std::uint64_t, Camera> requested;
    std::optional<std::uint64_t> failAt;  ///< wait() fails for this frame

    void request(std::uint64_t k, const Camera& camera) override {
        calls.push_back("request " + std::to_string(k));
        requested.emplace(k, camera);
    }
    Result<StartDistances> wait(std::uint64_t k) override {
        calls.push_back("wait " + std::to_string(k));
        if (failAt && *failAt == k) return Result<StartDistances>::failure("lost the context");
        const Camera& c = requested.at(k);
        StartDistances d;
        d.distance.assign(std::size_t(c.width) * std::size_t(c.height), 0.0f);
        d.boxes = 7;
        d.gpuMs = 1.5;
        return d;
    }
    std::string summary() const override { return "recording"; }
};

/// Cameras 600 m above the terrain's highest sample looking north and down.
std::vector<Camera> cameras(const Terrain& terrain, const World& world, int count) {
    std::vector<Camera> out;
    const double top = terrain.pyramid.root().max;
    for (int k = 0; k < count; ++k) {
        const GeodeticPose pose{-400.0 + 20.0 * k, 10.0 * k, top + 600.0, 5.0 * k, -30.0, 0.0};
        out.push_back(cameraFromPose(world, pose, 50.0, 40, 24));
    }
    return out;
}


}  // namespace

TEST_CASE("FrameLoop: modes parse by their --traversal names and map to their CPU walk",
          "[frameloop]") {
    for (TraversalMode m : {TraversalMode::Grid, TraversalMode::Pyramid, TraversalMode::Raster,
                            TraversalMode::RasterPyramid})
        REQUIRE(parseTraversalMode(toString(m)) == m);
    REQUIRE_FALSE(parseTraversalMode("raster-pyramid"));
    REQUIRE_FALSE(parseTraversalMode(""));
    REQUIRE(cpuWalk(TraversalMode::Raster) == Traversal::Grid);
    REQUIRE(cpuWalk(TraversalMode::RasterPyramid) == Traversal::Pyramid);
    REQUIRE(usesStartDistances(TraversalMode::Raster));
    REQUIRE_FALSE(usesStartDistances(TraversalMode::Pyramid));
}

TEST_CASE("FrameLoop: frame k+1's start distances are requested before frame k is cast",
          "[frameloop]") {
    const auto owned = test::makeRandomTerrain(64, 48, 5, 0.02);
    const Terrain terrain = owned.terrain();
    const PlainGeoReference geo;
    const World world = World::flat(geo, terrain.frame);
    const auto path = cameras(terrain, world, 4);

    auto source = std::make_unique<RecordingSource>();
    RecordingSource* recorder = source.get();
    FrameLoop loop(terrain, TraversalMode::RasterPyramid, std::move(source));
    REQUIRE(loop.gpuSummary() == "recording");
    std::vector<HitBuffer> piped;
    std::vector<std::size_t> order;
    REQUIRE(loop.run(
        path, [&](std::size_t k, const Camera&, const HitBuffer& hits, const FrameStats& stats) {
            order.push_back(k);
            piped.push_back(hits);
            REQUIRE(stats.boxes == 7);
            REQUIRE(stats.gpuMs == 1.5);
            REQUIRE(stats.startDistance.size() == hits.hits.size());
            // The source already works on the next frame while this one is consumed.
            if (k + 1 < path.size()) REQUIRE(recorder->requested.count(k + 1) == 1);
        }));
    REQUIRE(order == std::vector<std::size_t>{0, 1, 2, 3});
    REQUIRE(recorder->calls == std::vector<std::string>{"request 0", "request 1", "wait 0",
                                                        "request 2", "wait 1", "request 3",
                                                        "wait 2", "wait 3"});

    // Start distances change no hit: the same frames without a source, one by one.
    FrameLoop cpu(terrain, TraversalMode::Pyramid);
    REQUIRE(cpu.gpuSummary().empty());
    for (std::size_t k = 0; k < path.size(); ++k) {
        const auto alone = cpu.castOne(path[k]);
        REQUIRE(alone);
        requireSameHits(piped[k], alone.value());
    }
}

TEST_CASE("FrameLoop: a camera source that is not ready yet gets its frame cast when it is",
          "[frameloop]") {
    const auto owned = test::makeRandomTerrain(48, 40, 9, 0.0);
    const Terrain terrain = owned.terrain();
    const PlainGeoReference geo;
    const World world = World::flat(geo, terrain.frame);
    const auto path = cameras(terrain, world, 3);

    auto source = std::make_unique<RecordingSource>();
    RecordingSource* recorder = source.get();
    FrameLoop loop(terrain, TraversalMode::Raster, std::move(source));
    // The viewer's case: nothing is ready when asked without waiting, so every
    // frame is requested only once the loop waits for it.
    std::deque<Camera> queue(path.begin(), path.end());
    std::size_t consumed = 0;
    REQUIRE(loop.stream(
        [&](bool wait) -> std::optional<Camera> {
            if (!wait || queue.empty()) return std::nullopt;
            Camera c = queue.front();
            queue.pop_front();
            return c;
        },
        [&](std::size_t k, const Camera& camera, const HitBuffer&, const FrameStats&) {
            REQUIRE(k == consumed++);
            REQUIRE(camera.position == path[k].position);
        }));
    REQUIRE(consumed == 3);
    REQUIRE(recorder->calls == std::vector<std::string>{"request 0", "wait 0", "request 1",
                                                        "wait 1", "request 2", "wait 2"});
}

TEST_CASE("FrameLoop: a failing source stops the loop with its message", "[frameloop]") {
    const auto owned = test::makeRandomTerrain(32, 32, 2, 0.0);
    const Terrain terrain = owned.terrain();
    const PlainGeoReference geo;
    const World world = World::flat(geo, terrain.frame);
    auto source = std::make_unique<RecordingSource>();
    source->failAt = 1;
    FrameLoop loop(terrain, TraversalMode::RasterPyramid, std::move(source));
    std::size_t consumed = 0;
    const Status ok = loop.run(
        cameras(terrain, world, 3),
        [&](std::size_t, const Camera&, const HitBuffer&, const FrameStats&) { ++consumed; });
    REQUIRE_FALSE(ok);
    REQUIRE(ok.error() == "GPU start-point pass failed: lost the context");
    REQUIRE(consumed == 1);
}
