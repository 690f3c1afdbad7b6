#pragma once
// The frame pipeline of the commands and the viewer: core's FrameLoop with the GPU
// box pass (StartPointPipeline on a headless context) as its start-distance source
// for the raster modes. A build without the GPU pass (TERRACAST_WITH_GPU=OFF) links
// this library's CPU-only implementation instead: no source, the CPU walks alone.
// Either way the images are the same.

#include <functional>
#include <memory>
#include <string>

#include <terracast/core/FrameLoop.h>
#include <terracast/core/Result.h>
#include <terracast/core/Terrain.h>

namespace terracast::gpu {

/// Which pyramid boxes the GPU draws: --boxes LEVEL or auto (BoxCut's modes).
struct BoxChoice {
    bool automatic = true;
    int level = 0;  ///< the fixed level when not automatic
    bool operator==(const BoxChoice&) const = default;
};

/// The GPU box pass over `terrain` as a start-distance source, or why there is
/// none: "no OpenGL context for the GPU start points (...)", or "this build has no
/// GPU pass". The Terrain view's memory outlives the source.
Result<std::unique_ptr<StartDistanceSource>> openGpuStartDistances(const Terrain& terrain,
                                                                   const BoxChoice& boxes);

/// The FrameLoop for `mode`: the raster modes with the GPU's start distances; where
/// there are none, one `warn`ing ("...; using the CPU pyramid walk, images are the
/// same") and the CPU pyramid walk.
FrameLoop openFrameLoop(const Terrain& terrain, TraversalMode mode, const BoxChoice& boxes,
                        const std::function<void(const std::string&)>& warn);

}  // namespace terracast::gpu
