#include <terracast/core/FrameLoop.h>

#include <terracast/core/Check.h>
#include <terracast/core/Timing.h>

namespace terracast {

std::optional<TraversalMode> parseTraversalMode(std::string_view name) {
    if (name == "grid") return TraversalMode::Grid;
    if (name == "pyramid") return TraversalMode::Pyramid;
    if (name == "raster") return TraversalMode::Raster;
    if (name == "raster+pyramid") return TraversalMode::RasterPyramid;
    return std::nullopt;
}

const char* toString(TraversalMode mode) {
    switch (mode) {
        case TraversalMode::Grid:
            return "grid";
        case TraversalMode::Pyramid:
            return "pyramid";
        case TraversalMode::Raster:
            return "raster";
        case TraversalMode::RasterPyramid:
            return "raster+pyramid";
    }
    return "?";
}

bool usesStartDistances(TraversalMode mode) {
    return mode == TraversalMode::Raster || mode == TraversalMode::RasterPyramid;
}

Traversal cpuWalk(TraversalMode mode) {
    return mode == TraversalMode::Grid || mode == TraversalMode::Raster ? Traversal::Grid
                                                                        : Traversal::Pyramid;
}

double FrameStats::skyFraction() const {
    const double pixels = double(cast.traversal.rays + cast.skyPixelsSkipped);
    return pixels > 0 ? double(cast.skyPixelsSkipped) / pixels : 0.0;
}

double FrameStats::cellsPerRay() const {
    return cast.traversal.rays ? double(cast.traversal.cellsVisited) / double(cast.traversal.rays)
                               : 0.0;
}

FrameLoop::FrameLoop(const Terrain& terrain, TraversalMode mode,
                     std::unique_ptr<StartDistanceSource> source)
    : _terrain(&terrain), _mode(mode), _source(std::move(source)) {
    TERRACAST_CHECK(usesStartDistances(mode) == (_source != nullptr));
    if (_source) _gpuSummary = _source->summary();
}

FrameLoop::FrameLoop(FrameLoop&&) noexcept = default;
FrameLoop& FrameLoop::operator=(FrameLoop&&) noexcept = default;
FrameLoop::~FrameLoop() = default;

Result<HitBuffer> FrameLoop::castOne(const Camera& camera, FrameStats* stats) {
    HitBuffer result;
    auto ok =
        run({camera}, [&](std::size_t, const Camera&, const HitBuffer& hits, const FrameStats& s) {
            result = hits;
            if (stats) *stats = s;
        });
    if (!ok) return Result<HitBuffer>::failure(ok.error());
    return result;
}

Status FrameLoop::run(const std::vector<Camera>& cameras, const Consumer& consume) {
    std::size_t k = 0;
    return stream(
        [&](bool) -> std::optional<Camera> {
            if (k == cameras.size()) return std::nullopt;
            return cameras[k++];
        },
        consume);
}

Status FrameLoop::stream(const CameraSource& next, const Consumer& consume) {
    CastOptions options;
    options.traversal = cpuWalk(_mode);
    auto request = [&](std::size_t k, const std::optional<Camera>& camera) {
        if (_source && camera) _source->request(k, *camera);
    };
    std::optional<Camera> current = next(true);
    request(0, current);
    HitBuffer hits;  // every frame's, its buffers kept from frame to frame
    for (std::size_t k = 0; current; ++k) {
        const auto frameStart = SteadyClock::now();
        // Frame k+1's start distances are requested before frame k is cast.
        std::optional<Camera> following = next(false);
        request(k + 1, following);
        FrameStats stats;
        std::vector<float> startDistance;
        if (_source) {
            const auto waitStart = SteadyClock::now();
            auto frame = _source->wait(k);
            stats.waitMs = msSince(waitStart);
            if (!frame) return Status::failure("GPU start-point pass failed: " + frame.error());
            stats.gpuMs = frame->gpuMs;
            stats.cutMs = frame->cutMs;
            stats.readbackMs = frame->readbackMs;
            stats.boxes = frame->boxes;
            startDistance = std::move(frame->distance);
            options.startDistance = startDistance;
            stats.startDistance = startDistance;
            castFrame(*_terrain, *current, options, hits, &stats.cast);
            options.startDistance = {};
        } else {
            castFrame(*_terrain, *current, options, hits, &stats.cast);
        }
        stats.castMs = stats.cast.castMs;
        stats.frameMs = msSince(frameStart);
        consume(k, *current, hits, stats);
        if (_source && !startDistance.empty()) _source->recycle(std::move(startDistance));
        if (!following) {
            following = next(true);
            request(k + 1, following);
        }
        current = std::move(following);
    }
    return success();
}

}  // namespace terracast
