// The CPU-only implementation of openGpuStartDistances (TERRACAST_WITH_GPU=OFF):
// there is no GPU pass to open.
#include <terracast/gpu/FramePipeline.h>

namespace terracast::gpu {

Result<std::unique_ptr<StartDistanceSource>> openGpuStartDistances(const Terrain&,
                                                                   const BoxChoice&) {
    return Result<std::unique_ptr<StartDistanceSource>>::failure("this build has no GPU pass");
}

}  // namespace terracast::gpu
