#pragma once
// The property every start-distance test checks (DESIGN.md): for every pixel of a
// camera, start <= the first hit of a walk from the camera, a pixel the GPU calls
// sky is sky, and casting from the starts gives bit-identical hits.

#include <cstring>
#include <limits>
#include <sstream>
#include <string>

#include <terracast/core/FrameCast.h>
#include <terracast/gpu/DistancePass.h>

namespace terracast::test {

/// Pixel p of the two frames: the same triangle at the same distance (and, on the
/// round Earth, on the same segment of the curved ray).
inline bool sameHit(const HitBuffer& a, const HitBuffer& b, std::size_t p) {
    const Hit &ha = a.hits[p], &hb = b.hits[p];
    if (!(std::memcmp(&ha.t, &hb.t, sizeof(float)) == 0 && ha.i == hb.i && ha.j == hb.j &&
          ha.triangle == hb.triangle))
        return false;
    if (a.hitRays.empty() != b.hitRays.empty()) return false;
    return a.hitRays.empty() || !ha.valid() || a.hitRays[p].segment == b.hitRays[p].segment;
}

/// Totals over cameras, so the test can also show the starts are useful.
struct Tally {
    std::size_t cameras = 0, pixels = 0, hitPixels = 0, gpuSky = 0, fullscreenFrames = 0;
    double sumStart = 0, sumHit = 0;
};

/// Checks one camera; returns a description of the first failure, or empty.
inline std::string checkCamera(const Terrain& terrain, gpu::DistancePass& pass, const Camera& cam,
                               Traversal traversal, Tally& tally) {
    constexpr float kInf = std::numeric_limits<float>::infinity();
    auto frame = pass.render(cam);
    if (!frame) return "render failed: " + frame.error();
    const gpu::DistanceFrame& f = frame.value();
    if (f.width != cam.width || f.height != cam.height ||
        f.startDistance.size() != std::size_t(cam.width) * std::size_t(cam.height))
        return "bad frame size";
    CastOptions refOptions;
    refOptions.traversal = traversal;
    const HitBuffer ref = castFrame(terrain, cam, refOptions);
    CastOptions startOptions = refOptions;
    startOptions.startDistance = f.startDistance;
    const HitBuffer fast = castFrame(terrain, cam, startOptions);
    ++tally.cameras;
    if (f.stats.fullscreenBoxes > 0) ++tally.fullscreenFrames;
    for (int y = 0; y < cam.height; ++y)
        for (int x = 0; x < cam.width; ++x) {
            const std::size_t p = std::size_t(y) * std::size_t(cam.width) + std::size_t(x);
            const float start = f.startDistance[p];
            const Hit& r = ref.hits[p];
            ++tally.pixels;
            std::ostringstream where;
            where.precision(9);
            where << "pixel (" << x << ", " << y << ") start " << start << " ref t " << r.t
                  << " cell (" << r.i << ", " << r.j << ") fast t " << fast.hits[p].t << " boxes "
                  << f.stats.boxesDrawn << " fullscreen " << f.stats.fullscreenBoxes;
            if (!(start >= 0.0f)) return "negative/NaN start at " + where.str();
            if (start == kInf) {
                ++tally.gpuSky;
                if (r.valid()) return "GPU sky but reference hit at " + where.str();
            }
            if (r.valid()) {
                if (!(start <= r.t)) return "start beyond first hit at " + where.str();
                ++tally.hitPixels;
                tally.sumStart += start;
                tally.sumHit += r.t;
            }
            if (!sameHit(ref, fast, p)) return "hit differs with start points at " + where.str();
        }
    return {};
}

}  // namespace terracast::test
