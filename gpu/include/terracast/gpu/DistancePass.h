#pragma once
// The GPU bounding-box pass (Balciunas, Dulley & Zuffo, "GPU-Assisted Ray Casting
// of Large Scenes", RT 2006): a cut through the min/max pyramid drawn as boxes with
// the ray caster's own camera; per pixel the smallest distance along the unit
// primary ray (through the pixel centre) to any box. Those distances start the
// CPU traversal (CastOptions::startDistance).
//
// Target: R32F, cleared to +inf, MIN blending. The value written is not a depth
// conversion: the fragment shader computes the analytic ray–box entry distance
// with a slab test for the pixel centre's ray, so it is independent of
// rasterization rounding; rasterization only decides which boxes a pixel tests,
// and the rasterized cubes are dilated so it never drops one (see BoxCut.h for
// the precision margins and the near-plane rule). Sky (no box) stays +inf.
//
// Readback: a ring of kRingSize pixel-pack buffers; submit() issues the draw and
// an asynchronous glReadPixels with a fence, fetch() waits for the oldest fence.

#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include <terracast/core/Camera.h>
#include <terracast/core/Result.h>
#include <terracast/core/Terrain.h>
#include <terracast/gpu/BoxCut.h>

namespace terracast::gpu {

/// Counters and times of one frame of the pass.
struct DistanceStats {
    double cutMs = 0;                 ///< CPU time of the GL thread: cut selection, upload
    double gpuMs = 0;                 ///< GPU: clear + draws (GL_TIME_ELAPSED query)
    double readbackMs = 0;            ///< CPU: fence wait, map and row flip in fetch()
    std::size_t boxesDrawn = 0;       ///< all boxes of the cut
    std::size_t fullscreenBoxes = 0;  ///< of which drawn full screen (near the camera)
    int levelMin = 0, levelMax = 0;   ///< pyramid levels the cut used
};

/// Start distances of one frame.
struct DistanceFrame {
    std::uint64_t frameIndex = 0;
    int width = 0;
    int height = 0;
    /// World metres along each pixel's unit primary ray, row-major, row 0 at the
    /// top (as Camera's pixels); +inf where no box covers the pixel (sky).
    std::vector<float> startDistance;
    DistanceStats stats;
};

/// The box pass over one terrain. Owns GL objects.
/// @attention create it, call it and destroy it on one thread with a GlContext
/// current there (StartPointPipeline does this on its GL thread). The Terrain is a
/// view: its memory must outlive the pass.
class DistancePass {
  public:
    static constexpr int kRingSize = 2;

    /// Compiles the embedded shaders and creates the buffers. Fails with one line
    /// (shader log or GL error), never aborts.
    static Result<std::unique_ptr<DistancePass>> create(const Terrain& terrain,
                                                        const BoxCut& cut = {});
    ~DistancePass();
    DistancePass(const DistancePass&) = delete;
    DistancePass& operator=(const DistancePass&) = delete;

    void setCut(const BoxCut& cut);
    const BoxCut& cut() const;

    /// Issues the pass and its readback for `camera`; returns at once.
    /// @attention pending() < kRingSize (fetch first).
    Status submit(const Camera& camera, std::uint64_t frameIndex = 0);
    /// Waits for the oldest submitted frame and returns it, its distances in the
    /// storage of `reuse` (a frame's distances handed back: no fresh pages per
    /// frame). Fails if none is pending, on a GL error, or if the GPU does not
    /// finish within 60 s.
    Result<DistanceFrame> fetch(std::vector<float> reuse = {});
    /// Frames submitted and not yet fetched.
    int pending() const;
    /// submit() then fetch(). @attention pending() == 0.
    Result<DistanceFrame> render(const Camera& camera, std::uint64_t frameIndex = 0);

  private:
    struct Impl;
    explicit DistancePass(std::unique_ptr<Impl> impl);
    std::unique_ptr<Impl> _impl;
};

}  // namespace terracast::gpu
