#include <terracast/gpu/StartPointPipeline.h>

#include <condition_variable>
#include <deque>
#include <future>
#include <map>
#include <mutex>
#include <set>
#include <thread>

#include <terracast/core/Check.h>

namespace terracast::gpu {

struct StartPointPipeline::Impl {
    struct Request {
        std::uint64_t frameIndex;
        Camera camera;
    };

    Terrain terrain;
    PipelineOptions options;
    std::unique_ptr<GlContext> context;
    std::string summary;

    std::mutex mutex;
    std::condition_variable wake;  // GL thread: new request or stop
    std::condition_variable done;  // callers: a frame finished
    std::deque<Request> queue;
    std::set<std::uint64_t> inFlight;  // requested, not yet finished
    std::map<std::uint64_t, Result<DistanceFrame>> results;
    std::vector<std::vector<float>> spare;  // recycled distance buffers
    std::optional<BoxCut> newCut;
    bool stop = false;
    std::thread thread;

    void finish(std::uint64_t frameIndex, Result<DistanceFrame> r) {
        std::lock_guard lock(mutex);
        inFlight.erase(frameIndex);
        results.insert_or_assign(frameIndex, std::move(r));
        done.notify_all();
    }

    /// The GL thread: the only one that touches GL.
    void run(std::promise<Status> ready) {
        if (auto st = context->makeCurrent(); !st) {
            ready.set_value(st);
            return;
        }
        auto created = DistancePass::create(terrain, options.cut);
        if (!created) {
            context->releaseCurrent();
            ready.set_value(Status::failure(created.error()));
            return;
        }
        std::unique_ptr<DistancePass> pass = std::move(created.value());
        ready.set_value(success());
        std::deque<std::uint64_t> submitted;
        for (;;) {
            std::optional<Request> next;
            {
                std::unique_lock lock(mutex);
                wake.wait(lock, [&] { return stop || !queue.empty() || !submitted.empty(); });
                if (newCut) {
                    pass->setCut(*newCut);
                    newCut.reset();
                }
                if (stop && submitted.empty()) break;
                if (!stop && !queue.empty() && pass->pending() < DistancePass::kRingSize) {
                    next = std::move(queue.front());
                    queue.pop_front();
                }
            }
            if (next) {  // keep the GPU busy: submit before fetching older frames
                if (auto st = pass->submit(next->camera, next->frameIndex); st) {
                    submitted.push_back(next->frameIndex);
                } else {
                    // A failed submit may still have taken a ring slot: drain it.
                    if (pass->pending() > int(submitted.size())) (void)pass->fetch();
                    finish(next->frameIndex, Result<DistanceFrame>::failure(st.error()));
                }
                continue;
            }
            const std::uint64_t index = submitted.front();
            submitted.pop_front();
            std::vector<float> reuse;
            {
                std::lock_guard lock(mutex);
                if (!spare.empty()) {
                    reuse = std::move(spare.back());
                    spare.pop_back();
                }
            }
            finish(index, pass->fetch(std::move(reuse)));
        }
        pass.reset();
        context->releaseCurrent();
    }
};

StartPointPipeline::StartPointPipeline(std::unique_ptr<Impl> impl) : _impl(std::move(impl)) {}

StartPointPipeline::~StartPointPipeline() {
    {
        std::lock_guard lock(_impl->mutex);
        _impl->stop = true;
        for (const auto& r : _impl->queue)
            _impl->results.insert_or_assign(
                r.frameIndex, Result<DistanceFrame>::failure("StartPointPipeline: shut down"));
        _impl->queue.clear();
        _impl->wake.notify_all();
    }
    if (_impl->thread.joinable()) _impl->thread.join();
}

Result<std::unique_ptr<StartPointPipeline>> StartPointPipeline::create(
    const Terrain& terrain, const PipelineOptions& options) {
    auto context = GlContext::createHeadless(options.context);
    if (!context) return Result<std::unique_ptr<StartPointPipeline>>::failure(context.error());
    return create(terrain, std::move(context.value()), options);
}

Result<std::unique_ptr<StartPointPipeline>> StartPointPipeline::create(
    const Terrain& terrain, std::unique_ptr<GlContext> context, const PipelineOptions& options) {
    using R = Result<std::unique_ptr<StartPointPipeline>>;
    TERRACAST_CHECK(context != nullptr);
    auto impl = std::make_unique<Impl>();
    impl->terrain = terrain;
    impl->options = options;
    impl->summary = context->info().summary();
    impl->context = std::move(context);
    std::promise<Status> ready;
    auto readyFuture = ready.get_future();
    Impl* raw = impl.get();
    impl->thread = std::thread([raw, p = std::move(ready)]() mutable { raw->run(std::move(p)); });
    Status st = readyFuture.get();
    if (!st) {
        impl->thread.join();
        return R::failure(st.error());
    }
    return std::unique_ptr<StartPointPipeline>(new StartPointPipeline(std::move(impl)));
}

void StartPointPipeline::request(std::uint64_t frameIndex, const Camera& camera) {
    std::lock_guard lock(_impl->mutex);
    TERRACAST_CHECK(!_impl->inFlight.count(frameIndex) && !_impl->results.count(frameIndex));
    _impl->inFlight.insert(frameIndex);
    _impl->queue.push_back({frameIndex, camera});
    _impl->wake.notify_all();
}

Result<DistanceFrame> StartPointPipeline::wait(std::uint64_t frameIndex) {
    std::unique_lock lock(_impl->mutex);
    if (!_impl->inFlight.count(frameIndex) && !_impl->results.count(frameIndex))
        return Result<DistanceFrame>::failure("StartPointPipeline: frame " +
                                              std::to_string(frameIndex) + " was never requested");
    _impl->done.wait(lock, [&] { return _impl->results.count(frameIndex) > 0; });
    auto it = _impl->results.find(frameIndex);
    Result<DistanceFrame> r = std::move(it->second);
    _impl->results.erase(it);
    return r;
}

void StartPointPipeline::recycle(std::vector<float> distances) {
    std::lock_guard lock(_impl->mutex);
    if (_impl->spare.size() < std::size_t(DistancePass::kRingSize) && distances.capacity() > 0)
        _impl->spare.push_back(std::move(distances));
}

void StartPointPipeline::setCut(const BoxCut& cut) {
    std::lock_guard lock(_impl->mutex);
    _impl->newCut = cut;
    _impl->wake.notify_all();
}

const std::string& StartPointPipeline::contextSummary() const { return _impl->summary; }

}  // namespace terracast::gpu
