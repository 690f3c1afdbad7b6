#pragma once
// A GL thread that owns a headless context and a DistancePass, so the app can
// have the GPU compute frame N+1's start distances while worker threads cast
// frame N: request(N + 1, camera) returns at once, wait(N) blocks for frame N.
// The GL thread is the only thread that touches GL.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <terracast/core/Camera.h>
#include <terracast/core/Result.h>
#include <terracast/core/Terrain.h>
#include <terracast/gpu/BoxCut.h>
#include <terracast/gpu/DistancePass.h>
#include <terracast/gpu/GlContext.h>

namespace terracast::gpu {

struct PipelineOptions {
    BoxCut cut;
    GlContextOptions context;
};

class StartPointPipeline {
  public:
    /// Starts the GL thread with a new headless context (GlContext::createHeadless).
    /// Fails with one line if no context or pass can be created (the app then
    /// falls back to CPU-only casting). The Terrain view's memory must outlive
    /// the pipeline.
    static Result<std::unique_ptr<StartPointPipeline>> create(const Terrain& terrain,
                                                              const PipelineOptions& options = {});
    /// Same with a given context (current on no thread; the GL thread takes it).
    static Result<std::unique_ptr<StartPointPipeline>> create(const Terrain& terrain,
                                                              std::unique_ptr<GlContext> context,
                                                              const PipelineOptions& options = {});
    /// Drops queued requests, finishes the GPU work in flight and joins the thread.
    ~StartPointPipeline();
    StartPointPipeline(const StartPointPipeline&) = delete;
    StartPointPipeline& operator=(const StartPointPipeline&) = delete;

    /// Queues the pass for `camera` under `frameIndex`; returns at once.
    /// @attention frameIndex is not queued or unclaimed already.
    void request(std::uint64_t frameIndex, const Camera& camera);
    /// Blocks until frame `frameIndex` is done and hands it over (once). Fails at
    /// once for a frame never requested, or with the GL error that stopped it.
    Result<DistanceFrame> wait(std::uint64_t frameIndex);
    /// Hands a frame's start distances back once they are no longer read: a later
    /// frame's are written into that storage (a few are kept).
    void recycle(std::vector<float> distances);
    /// Changes the cut for requests processed from now on.
    void setCut(const BoxCut& cut);
    /// The context's GlInfo::summary(), for the log.
    const std::string& contextSummary() const;

    struct Impl;

  private:
    explicit StartPointPipeline(std::unique_ptr<Impl> impl);
    std::unique_ptr<Impl> _impl;
};

}  // namespace terracast::gpu
