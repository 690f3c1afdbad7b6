#pragma once
// The viewer's render worker thread: the newest job the window asks for, cast and
// shaded through a FrameLoop (which overlaps the GPU pass of the next job with the
// CPU cast of this one, Balciunas et al. 2006).

#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include <terracast/core/Camera.h>
#include <terracast/core/FrameLoop.h>
#include <terracast/core/Shading.h>
#include <terracast/io/Dataset.h>
#include <terracast/io/DrapedImagery.h>

#include "Viewer.h"

namespace terracast::app::viewer {

/// What the cast depends on: a change rebuilds the worker's FrameLoop.
struct CastSettings {
    double exaggeration = 1;
    TraversalMode mode = TraversalMode::RasterPyramid;
    gpu::BoxChoice boxes;
    bool operator==(const CastSettings& o) const {
        return exaggeration == o.exaggeration && mode == o.mode &&
               boxes.automatic == o.boxes.automatic && boxes.level == o.boxes.level;
    }
};

/// What only the shading depends on.
struct ShadeSettings {
    double sunAzimuthDeg = 315;
    double sunAltitudeDeg = 45;
    bool shadows = false;
    bool imagery = true;
    bool colorRamp = true;  ///< the --color-ramp file when one was given, else the tint
    /// The viewshed overlay's observer (key O): where it stands over the grid, its
    /// eye --observer-height above the ground; none: no overlay.
    std::optional<glm::dvec2> observerGrid;
    bool labels = true;  ///< draw --labels / --peaks (key L)
    bool operator==(const ShadeSettings&) const = default;
};

/// One frame the main thread asks for.
struct Job {
    std::uint64_t id = 0;
    GeodeticPose pose;
    double fovDeg = 45;
    int width = 0, height = 0;
    bool full = false;  ///< full resolution (the refined frame)
    double scale = 1;   ///< its pixels per window framebuffer pixel (below 1 while moving)
    CastSettings cast;
    ShadeSettings shade;
};

/// One frame the worker finished.
struct Frame {
    Job job;
    Camera camera;
    HitBuffer hits;
    RgbImage image;
    FrameStats stats;
    double shadeMs = 0;                           ///< shading, overlay and labels
    std::size_t labelsSeen = 0, labelsDrawn = 0;  ///< places the camera sees, labelled
};

/// The render worker: casts and shades the newest job through a FrameLoop (which
/// overlaps the GPU pass of the next job with the CPU cast of this one).
class RenderWorker {
  public:
    /// @attention everything given outlives it; `labels` may be null (none).
    RenderWorker(const io::Dataset& dataset, const io::DrapedImagery& imagery,
                 const ViewerSetup& setup, const ViewLabels* labels)
        : _dataset(dataset), _imagery(imagery), _setup(setup), _labels(labels), _thread([this] {
              run();
          }) {}
    ~RenderWorker() {
        {
            std::lock_guard lock(_mutex);
            _stop = true;
        }
        _wake.notify_all();
        _thread.join();
    }
    RenderWorker(const RenderWorker&) = delete;
    RenderWorker& operator=(const RenderWorker&) = delete;

    /// Replaces any job not yet started.
    void submit(const Job& job) {
        {
            std::lock_guard lock(_mutex);
            _pending = job;
        }
        _wake.notify_all();
    }
    /// The newest finished frame, once.
    std::optional<Frame> take() {
        std::lock_guard lock(_mutex);
        std::optional<Frame> f = std::move(_done);
        _done.reset();
        return f;
    }
    /// True while a job waits or is being cast.
    bool busy() const {
        std::lock_guard lock(_mutex);
        return _pending.has_value() || _working > 0;
    }
    std::string error() const {
        std::lock_guard lock(_mutex);
        return _error;
    }
    std::string gpuSummary() const {
        std::lock_guard lock(_mutex);
        return _gpuSummary;
    }
    TraversalMode activeMode() const {
        std::lock_guard lock(_mutex);
        return _activeMode;
    }

  private:
    void run();
    void loop();
    /// The job's shading: the camera-independent part (which reads the ramp file)
    /// once per shade settings, oriented at each camera.
    ShadingOptions shading(const Job& job, const World& world, const Camera& camera);
    /// The viewshed overlay of an observer standing at `observerGrid`, its eye
    /// --observer-height above the ground.
    void tintObserver(RgbImage& image, glm::dvec2 observerGrid, const Terrain& terrain,
                      const Camera& camera, const HitBuffer& hits);

    const io::Dataset& _dataset;
    const io::DrapedImagery& _imagery;
    const ViewerSetup& _setup;
    const ViewLabels* _labels;  ///< drawn on every frame of a job with shade.labels
    mutable std::mutex _mutex;
    std::condition_variable _wake;
    std::optional<Job> _pending;
    std::optional<Frame> _done;
    std::optional<ShadeSettings> _shadeKey;  ///< what _shadeBase was made for (worker only)
    ShadingOptions _shadeBase;
    int _working = 0;
    bool _stop = false;
    std::string _error;
    std::string _gpuSummary;
    TraversalMode _activeMode = TraversalMode::Pyramid;
    std::thread _thread;  // last: started once everything above exists
};

}  // namespace terracast::app::viewer
