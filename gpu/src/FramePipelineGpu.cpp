// The GPU implementation of openGpuStartDistances (TERRACAST_WITH_GPU=ON).
#include <terracast/gpu/FramePipeline.h>
#include <terracast/gpu/StartPointPipeline.h>

namespace terracast::gpu {

namespace {

/// StartPointPipeline as FrameLoop's source.
class GpuStartDistances final : public StartDistanceSource {
  public:
    explicit GpuStartDistances(std::unique_ptr<StartPointPipeline> pipeline)
        : _pipeline(std::move(pipeline)) {}
    void request(std::uint64_t frameIndex, const Camera& camera) override {
        _pipeline->request(frameIndex, camera);
    }
    Result<StartDistances> wait(std::uint64_t frameIndex) override {
        auto frame = _pipeline->wait(frameIndex);
        if (!frame) return Result<StartDistances>::failure(frame.error());
        StartDistances d;
        d.distance = std::move(frame->startDistance);
        d.gpuMs = frame->stats.gpuMs;
        d.cutMs = frame->stats.cutMs;
        d.readbackMs = frame->stats.readbackMs;
        d.boxes = frame->stats.boxesDrawn;
        return d;
    }
    void recycle(std::vector<float> distances) override {
        _pipeline->recycle(std::move(distances));
    }
    std::string summary() const override { return _pipeline->contextSummary(); }

  private:
    std::unique_ptr<StartPointPipeline> _pipeline;
};

}  // namespace

Result<std::unique_ptr<StartDistanceSource>> openGpuStartDistances(const Terrain& terrain,
                                                                   const BoxChoice& boxes) {
    using R = Result<std::unique_ptr<StartDistanceSource>>;
    PipelineOptions options;
    options.cut.mode = boxes.automatic ? BoxCut::Mode::Auto : BoxCut::Mode::Fixed;
    options.cut.level = boxes.level;
    auto pipeline = StartPointPipeline::create(terrain, options);
    if (!pipeline)
        return R::failure("no OpenGL context for the GPU start points (" + pipeline.error() + ")");
    return R(std::make_unique<GpuStartDistances>(std::move(pipeline).value()));
}

}  // namespace terracast::gpu
