#include "FrameLoop.h"

#include <chrono>

#include "Options.h"

#ifdef TERRACAST_HAVE_GPU
#include <terracast/gpu/StartPointPipeline.h>
#endif

namespace terracast::app {

namespace {
double msSince(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}
}  // namespace

Mode parseMode(const std::string& name) {
    if (name == "grid") return Mode::Grid;
    if (name == "pyramid") return Mode::Pyramid;
    if (name == "raster") return Mode::Raster;
    if (name == "raster+pyramid") return Mode::RasterPyramid;
    throw UserError{"--traversal '" + name + "': expected grid, pyramid, raster or raster+pyramid"};
}

const char* toString(Mode mode) {
    switch (mode) {
        case Mode::Grid:
            return "grid";
        case Mode::Pyramid:
            return "pyramid";
        case Mode::Raster:
            return "raster";
        case Mode::RasterPyramid:
            return "raster+pyramid";
    }
    return "?";
}

bool usesGpu(Mode mode) { return mode == Mode::Raster || mode == Mode::RasterPyramid; }

Traversal cpuWalk(Mode mode) {
    return mode == Mode::Grid || mode == Mode::Raster ? Traversal::Grid : Traversal::Pyramid;
}

BoxChoice parseBoxes(const std::string& text) {
    if (text == "auto") return {};
    const auto v = parseNumbers(text, "--boxes");
    if (v.size() != 1 || v[0] < 0 || v[0] > 30 || v[0] != double(int(v[0])))
        throw UserError{"--boxes '" + text + "': expected auto or a pyramid level 0..30"};
    return {false, int(v[0])};
}

double FrameStats::skyFraction() const {
    const double pixels = double(cast.traversal.rays + cast.skyPixelsSkipped);
    return pixels > 0 ? double(cast.skyPixelsSkipped) / pixels : 0.0;
}

double FrameStats::cellsPerRay() const {
    return cast.traversal.rays ? double(cast.traversal.cellsVisited) / double(cast.traversal.rays)
                               : 0.0;
}

#ifdef TERRACAST_HAVE_GPU
struct FrameLoop::Gpu {
    std::unique_ptr<gpu::StartPointPipeline> pipeline;
};
#else
struct FrameLoop::Gpu {};
#endif

FrameLoop::FrameLoop(const Terrain& terrain, Mode mode, BoxChoice boxes)
    : _terrain(terrain), _mode(mode) {
    if (!usesGpu(mode)) return;
#ifdef TERRACAST_HAVE_GPU
    gpu::PipelineOptions options;
    options.cut.mode = boxes.automatic ? gpu::BoxCut::Mode::Auto : gpu::BoxCut::Mode::Fixed;
    options.cut.level = boxes.level;
    auto pipeline = gpu::StartPointPipeline::create(terrain, options);
    if (pipeline) {
        _gpu = std::make_unique<Gpu>();
        _gpu->pipeline = std::move(pipeline).value();
        _gpuSummary = _gpu->pipeline->contextSummary();
        return;
    }
    warn("no OpenGL context for the GPU start points (" + pipeline.error() +
         "); using the CPU pyramid walk, images are the same");
#else
    (void)boxes;
    warn("this build has no GPU pass; using the CPU pyramid walk, images are the same");
#endif
    _mode = Mode::Pyramid;
}

FrameLoop::~FrameLoop() = default;

HitBuffer FrameLoop::castOne(const Camera& camera, FrameStats* stats) {
    HitBuffer result;
    run({camera}, [&](std::size_t, const Camera&, const HitBuffer& hits, const FrameStats& s) {
        result = hits;
        if (stats) *stats = s;
    });
    return result;
}

void FrameLoop::run(const std::vector<Camera>& cameras, const Consumer& consume) {
    std::size_t k = 0;
    stream(
        [&](bool) -> std::optional<Camera> {
            if (k == cameras.size()) return std::nullopt;
            return cameras[k++];
        },
        consume);
}

void FrameLoop::stream(const CameraSource& next, const Consumer& consume) {
    CastOptions options;
    options.traversal = cpuWalk(_mode);
#ifdef TERRACAST_HAVE_GPU
    gpu::StartPointPipeline* pipeline = _gpu ? _gpu->pipeline.get() : nullptr;
#endif
    auto request = [&](std::size_t k, const std::optional<Camera>& camera) {
#ifdef TERRACAST_HAVE_GPU
        if (pipeline && camera) pipeline->request(k, *camera);
#else
        (void)k;
        (void)camera;
#endif
    };
    std::optional<Camera> current = next(true);
    request(0, current);
    for (std::size_t k = 0; current; ++k) {
        const auto frameStart = std::chrono::steady_clock::now();
        // Frame k+1's boxes go to the GL thread before frame k is cast.
        std::optional<Camera> following = next(false);
        request(k + 1, following);
        FrameStats stats;
        HitBuffer hits;
        std::vector<float> startDistance;
#ifdef TERRACAST_HAVE_GPU
        if (pipeline) {
            const auto waitStart = std::chrono::steady_clock::now();
            auto frame = pipeline->wait(k);
            stats.waitMs = msSince(waitStart);
            if (!frame) throw UserError{"GPU start-point pass failed: " + frame.error()};
            stats.gpuMs = frame->stats.gpuMs;
            stats.readbackMs = frame->stats.readbackMs;
            stats.boxes = frame->stats.boxesDrawn;
            startDistance = std::move(frame->startDistance);
            options.startDistance = startDistance;
            stats.startDistance = startDistance;
            hits = castFrame(_terrain, *current, options, &stats.cast);
            options.startDistance = {};
        } else
#endif
        {
            hits = castFrame(_terrain, *current, options, &stats.cast);
        }
        stats.castMs = stats.cast.castMs;
        stats.frameMs = msSince(frameStart);
        consume(k, *current, hits, stats);
        if (!following) {
            following = next(true);
            request(k + 1, following);
        }
        current = std::move(following);
    }
}

}  // namespace terracast::app
