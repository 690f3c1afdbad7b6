#include "RenderWorker.h"

#include <deque>

#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>

#include <terracast/core/Timing.h>
#include <terracast/core/ViewshedOverlay.h>
#include <terracast/core/Visibility.h>

namespace terracast::app::viewer {

void RenderWorker::run() {
    try {
        loop();
    } catch (const UserError& e) {
        std::lock_guard lock(_mutex);
        _error = e.message;
    } catch (const std::exception& e) {
        std::lock_guard lock(_mutex);
        _error = e.what();
    }
    glfwPostEmptyEvent();
}

void RenderWorker::loop() {
    for (;;) {
        CastSettings settings;
        {
            std::unique_lock lock(_mutex);
            _wake.wait(lock, [&] { return _stop || _pending.has_value(); });
            if (_stop) return;
            settings = _pending->cast;
        }
        const Terrain terrain = _dataset.terrain(settings.exaggeration, _setup.view.earth.model());
        const World world = _dataset.world(terrain);
        FrameLoop frames = openFrameLoop(terrain, settings.mode, settings.boxes);
        {
            std::lock_guard lock(_mutex);
            _activeMode = frames.mode();
            _gpuSummary = frames.gpuSummary();
        }
        std::deque<Job> inFlight;  // jobs handed to the loop, in order
        const Status streamed = frames.stream(
            [&](bool wait) -> std::optional<Camera> {
                std::unique_lock lock(_mutex);
                if (wait) _wake.wait(lock, [&] { return _stop || _pending.has_value(); });
                // New cast settings end this loop; the next one takes the job.
                if (_stop || !_pending || !(_pending->cast == settings)) return std::nullopt;
                inFlight.push_back(*_pending);
                _pending.reset();
                ++_working;
                const Job& job = inFlight.back();
                return cameraFromPose(world, job.pose, job.fovDeg, job.width, job.height);
            },
            [&](std::size_t, const Camera& camera, const HitBuffer& hits, const FrameStats& stats) {
                Frame frame;
                frame.job = inFlight.front();
                inFlight.pop_front();
                const auto shadeStart = SteadyClock::now();
                frame.image = shadeFrame(terrain, camera, hits, shading(frame.job, world, camera));
                if (frame.job.shade.observerGrid)
                    tintObserver(frame.image, *frame.job.shade.observerGrid, terrain, camera, hits);
                // Labels here, not on the UI thread: a sight line to every place.
                if (_labels && frame.job.shade.labels) {
                    const ViewLabels::Drawn drawn =
                        _labels->draw(frame.image, terrain, world, camera, frame.job.scale);
                    frame.labelsSeen = drawn.seen.size();
                    frame.labelsDrawn = drawn.boxes.size();
                }
                frame.shadeMs = 1000.0 * secondsSince(shadeStart);
                frame.camera = camera;
                frame.hits = hits;
                frame.stats = stats;
                frame.stats.startDistance = {};  // valid only during this call
                {
                    std::lock_guard lock(_mutex);
                    _done = std::move(frame);
                    --_working;
                }
                glfwPostEmptyEvent();  // wakes the main loop
            });
        if (!streamed) throw UserError{streamed.error()};
    }
}

void RenderWorker::tintObserver(RgbImage& image, glm::dvec2 observerGrid, const Terrain& terrain,
                                const Camera& camera, const HitBuffer& hits) {
    // Sight lines are real geometry: the terrain and world without exaggeration.
    Terrain real = terrain;
    real.frame.exaggeration = 1.0;
    const World realWorld = _dataset.world(real);
    const auto eye = pointAboveGround(real, realWorld, observerGrid, _setup.observerHeightMeters);
    if (eye) tintViewshed(image, terrain, camera, hits, real, realWorld, *eye);
}

ShadingOptions RenderWorker::shading(const Job& job, const World& world, const Camera& camera) {
    if (!_shadeKey || !(*_shadeKey == job.shade)) {
        ShadingFlags flags = _setup.shading;
        flags.sunAzimuthDeg = job.shade.sunAzimuthDeg;
        flags.sunAltitudeDeg = job.shade.sunAltitudeDeg;
        flags.shadows = job.shade.shadows;
        if (!job.shade.colorRamp) flags.colorRamp.clear();
        static const io::DrapedImagery kNoImagery;
        _shadeBase =
            perspectiveShading(flags, _setup.imagery, job.shade.imagery ? _imagery : kNoImagery,
                               _dataset, _setup.haze);
        _shadeKey = job.shade;
    }
    ShadingOptions s = _shadeBase;
    orientShading(s, world, camera);
    return s;
}

}  // namespace terracast::app::viewer
