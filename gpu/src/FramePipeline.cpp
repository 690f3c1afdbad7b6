#include <terracast/gpu/FramePipeline.h>

namespace terracast::gpu {

FrameLoop openFrameLoop(const Terrain& terrain, TraversalMode mode, const BoxChoice& boxes,
                        const std::function<void(const std::string&)>& warn) {
    if (!usesStartDistances(mode)) return FrameLoop(terrain, mode);
    auto source = openGpuStartDistances(terrain, boxes);
    if (source) return FrameLoop(terrain, mode, std::move(source).value());
    if (warn) warn(source.error() + "; using the CPU pyramid walk, images are the same");
    return FrameLoop(terrain, TraversalMode::Pyramid);
}

}  // namespace terracast::gpu
