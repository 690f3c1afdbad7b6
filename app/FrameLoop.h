#pragma once
// The GPU/CPU pipeline of the app (Balciunas et al. 2006, section 6): the GL thread
// rasterizes frame N+1's start distances while the worker pool casts frame N.

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <terracast/core/FrameCast.h>

namespace terracast::app {

/// What the user picks with --traversal.
enum class Mode {
    Grid,           ///< CPU grid walk from the camera
    Pyramid,        ///< CPU pyramid walk from the camera
    Raster,         ///< GPU start distances + grid walk (the paper's method)
    RasterPyramid,  ///< GPU start distances + pyramid walk (default with GL)
};
Mode parseMode(const std::string& name);
const char* toString(Mode mode);
bool usesGpu(Mode mode);
/// The CPU walk of a mode: the grid DDA for grid and raster, else the pyramid walk.
Traversal cpuWalk(Mode mode);

/// Which pyramid boxes the GPU draws: --boxes LEVEL or auto.
struct BoxChoice {
    bool automatic = true;
    int level = 0;
};
BoxChoice parseBoxes(const std::string& text);

/// Times and counters of one frame.
struct FrameStats {
    double gpuMs = 0;       ///< GPU pass (timer query on the GL thread)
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

/// Casts a sequence of cameras, overlapping the GPU pass of frame N+1 with the CPU
/// cast of frame N. Falls back to the CPU pyramid walk with one warning when no GL
/// context can be made; images are the same.
class FrameLoop {
  public:
    FrameLoop(const Terrain& terrain, Mode mode, BoxChoice boxes);
    ~FrameLoop();
    FrameLoop(const FrameLoop&) = delete;
    FrameLoop& operator=(const FrameLoop&) = delete;

    /// The mode actually used (after a fallback).
    Mode mode() const { return _mode; }
    /// "OpenGL 4.5 core, llvmpipe ..., EGL surfaceless" or "" without GPU.
    const std::string& gpuSummary() const { return _gpuSummary; }

    using Consumer =
        std::function<void(std::size_t index, const Camera&, const HitBuffer&, const FrameStats&)>;
    /// Casts every camera in order and hands each frame to `consume` (on this thread).
    void run(const std::vector<Camera>& cameras, const Consumer& consume);

    /// The interactive form of run (the viewer): `next(wait)` gives the camera to cast
    /// next. With wait false it must return at once (nullopt: none ready yet); with
    /// wait true it may block until there is one (nullopt: stop). Whenever the next
    /// camera is ready before frame k is cast, its GPU pass is requested first, so
    /// the GL thread rasterizes frame k+1 while the CPU casts frame k.
    using CameraSource = std::function<std::optional<Camera>(bool wait)>;
    void stream(const CameraSource& next, const Consumer& consume);

    /// Casts one frame (no overlap).
    HitBuffer castOne(const Camera& camera, FrameStats* stats = nullptr);

  private:
    struct Gpu;
    const Terrain& _terrain;
    Mode _mode;
    std::string _gpuSummary;
    std::unique_ptr<Gpu> _gpu;
};

}  // namespace terracast::app
