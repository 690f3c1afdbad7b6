#pragma once
// The GPU/CPU pipeline of a sequence of frames (Balciunas et al. 2006, section 6):
// while the worker pool casts frame N, a start-distance source (the GPU box pass on
// its own thread: gpu/FramePipeline.h) rasterizes frame N+1's start distances.
// Without a source the CPU walks cast alone; the images are the same either way
// (DESIGN.md: start distances are an acceleration, never an approximation).

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <terracast/core/Camera.h>
#include <terracast/core/FrameCast.h>
#include <terracast/core/Result.h>
#include <terracast/core/Terrain.h>

namespace terracast {

/// How a frame's primary rays are cast (--traversal).
enum class TraversalMode {
    Grid,           ///< CPU grid walk from the camera
    Pyramid,        ///< CPU pyramid walk from the camera
    Raster,         ///< GPU start distances + grid walk (the paper's method)
    RasterPyramid,  ///< GPU start distances + pyramid walk (default with GL)
};
/// "grid", "pyramid", "raster" or "raster+pyramid"; nullopt for anything else.
std::optional<TraversalMode> parseTraversalMode(std::string_view name);
const char* toString(TraversalMode mode);
/// Whether the mode starts its rays at a start-distance source's distances.
bool usesStartDistances(TraversalMode mode);
/// The CPU walk of a mode: the grid DDA for grid and raster, else the pyramid walk.
Traversal cpuWalk(TraversalMode mode);

/// One frame's start distances from a source, with what they cost.
struct StartDistances {
    /// World metres along each pixel's unit primary ray, row-major; +inf: sky.
    std::vector<float> distance;
    double gpuMs = 0;       ///< the pass itself (a GPU timer query)
    double cutMs = 0;       ///< CPU time choosing and uploading its boxes
    double readbackMs = 0;  ///< fence wait + map of the distance buffer
    std::size_t boxes = 0;  ///< boxes drawn
};

/// Computes start distances on a thread of its own: request(k) returns at once,
/// wait(k) blocks for frame k. The GPU box pass is one (gpu/FramePipeline.h).
class StartDistanceSource {
  public:
    virtual ~StartDistanceSource() = default;
    /// Queues frame `frameIndex` for `camera`. @attention each index once.
    virtual void request(std::uint64_t frameIndex, const Camera& camera) = 0;
    /// Frame `frameIndex`'s distances (once), or why the source failed.
    virtual Result<StartDistances> wait(std::uint64_t frameIndex) = 0;
    /// Takes back a frame's distances, done with, for a later frame to fill.
    virtual void recycle(std::vector<float> /*distances*/) {}
    /// One line for logs ("OpenGL 4.5 core, llvmpipe ..., EGL surfaceless").
    virtual std::string summary() const = 0;
};

/// Times and counters of one frame.
struct FrameStats {
    double gpuMs = 0;       ///< GPU pass (timer query on the GL thread)
    double cutMs = 0;       ///< CPU time of the GL thread choosing and uploading the boxes
    double readbackMs = 0;  ///< fence wait + map of the distance buffer
    double waitMs = 0;      ///< time the CPU waited for the GPU result
    double castMs = 0;      ///< CPU cast of all primary rays
    double frameMs = 0;     ///< wall time of the frame in the loop (cast + wait + consumer)
    std::size_t boxes = 0;  ///< boxes drawn by the GPU pass
    CastStats cast;
    /// The GPU pass's start distances of this frame (empty without it); valid
    /// during the consumer call.
    std::span<const float> startDistance;
    double skyFraction() const;
    double cellsPerRay() const;
};

/// Casts a sequence of cameras, overlapping the start distances of frame N+1 with
/// the CPU cast of frame N. Move-only; the Terrain view outlives it.
class FrameLoop {
  public:
    /// @attention a mode that usesStartDistances needs a source; the other modes
    /// take none.
    FrameLoop(const Terrain& terrain, TraversalMode mode,
              std::unique_ptr<StartDistanceSource> source = nullptr);
    FrameLoop(FrameLoop&&) noexcept;
    FrameLoop& operator=(FrameLoop&&) noexcept;
    ~FrameLoop();

    TraversalMode mode() const { return _mode; }
    /// The source's summary, or "" without one.
    const std::string& gpuSummary() const { return _gpuSummary; }

    using Consumer =
        std::function<void(std::size_t index, const Camera&, const HitBuffer&, const FrameStats&)>;
    /// Casts every camera in order and hands each frame to `consume` (on this
    /// thread). The HitBuffer is the loop's own, valid during the call: the next
    /// frame is cast into the same buffers (a consumer that keeps a frame copies it).
    /// Fails when the source fails ("GPU start-point pass failed: ..."); what
    /// `consume` throws passes through.
    Status run(const std::vector<Camera>& cameras, const Consumer& consume);

    /// The interactive form of run (the viewer): `next(wait)` gives the camera to cast
    /// next. With wait false it must return at once (nullopt: none ready yet); with
    /// wait true it may block until there is one (nullopt: stop). Whenever the next
    /// camera is ready before frame k is cast, its start distances are requested
    /// first, so the source works on frame k+1 while the CPU casts frame k.
    using CameraSource = std::function<std::optional<Camera>(bool wait)>;
    Status stream(const CameraSource& next, const Consumer& consume);

    /// Casts one frame (no overlap).
    Result<HitBuffer> castOne(const Camera& camera, FrameStats* stats = nullptr);

  private:
    const Terrain* _terrain;
    TraversalMode _mode;
    std::unique_ptr<StartDistanceSource> _source;
    std::string _gpuSummary;
};

}  // namespace terracast
